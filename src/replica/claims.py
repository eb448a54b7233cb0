"""The claims ledger: every quantitative claim of the thesis beside the replica's own value.

The thesis's claims are in ``data/thesis_claims.csv`` (id, artifact, kind, quantity, thesis,
tolerance, note). A notebook records its value for each claim it covers::

    replica.claims.record("c3.1-theory-easy-d2", 16.42, note="exact, by noncentral chi-square")
    replica.claims.assume("ch03", "SOM training schedules are not in the thesis: ...")

into ``<root>/claims/<notebook>.json``. :func:`build_ledger` then joins all records with the
thesis table and computes each verdict from the tolerance (never typed by hand):

* ``exact`` and ``stat`` claims: *reproduced* when ``|replica - thesis| <= tolerance``; where the
  thesis gives no tolerance, when the two agree in order of magnitude (within a factor of
  ``10**0.5``); *deviates* otherwise;
* ``order`` claims (a qualitative statement, thesis ``true``): *reproduced* when the replica's
  boolean equals the thesis's;
* *not-run* when no value was recorded.

The ledger goes to ``<root>/claims.csv`` and a generated summary, ``REPRODUCTION.md``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pandas as pd

from .figures import BookRun, current, project_root

__all__ = ["record", "assume", "control", "thesis_claims", "verdict", "build_ledger",
           "write_reproduction"]

VERDICTS = ("reproduced", "deviates", "not-run")
ORDER_OF_MAGNITUDE = 10**0.5


def thesis_claims(path: str | os.PathLike | None = None) -> pd.DataFrame:
    """The thesis's claims table (``data/thesis_claims.csv`` of the project by default)."""
    path = Path(path) if path is not None else project_root() / "data" / "thesis_claims.csv"
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    need = {"id", "artifact", "kind", "quantity", "thesis", "tolerance"}
    if not need <= set(df.columns):
        raise ValueError(f"{path} must have the columns {sorted(need)}, got {list(df.columns)}")
    if df["id"].duplicated().any():
        raise ValueError(f"{path} has duplicated claim ids: "
                         f"{sorted(df.loc[df['id'].duplicated(), 'id'])}")
    return df


def _records_path(run: BookRun) -> Path:
    return run.out / "claims" / f"{run.notebook}.json"


def _load(run: BookRun) -> dict:
    p = _records_path(run)
    return json.loads(p.read_text()) if p.exists() else {"claims": {}, "assumptions": []}


def _store(run: BookRun, data: dict) -> None:
    p = _records_path(run)
    p.parent.mkdir(parents=True, exist_ok=True)
    data["claims"] = dict(sorted(data["claims"].items()))
    p.write_text(json.dumps(data, indent=1) + "\n")


def record(claim_id: str, value, *, note: str = "", why: dict | None = None,
           run: BookRun | None = None) -> None:
    """Record the replica's value of one thesis claim in the open book run.

    ``value`` is a number for ``exact``/``stat`` claims and a bool for ``order`` claims; ``note``
    says how it was obtained; ``why`` (claim id -> text, the notebook's explanations of where
    and why the replica departs from the thesis) appends the explanation for this claim.
    """
    if why and claim_id in why:
        note = f"{note}; {why[claim_id]}" if note else why[claim_id]
    run = run or current()
    table = thesis_claims().set_index("id")
    if claim_id not in table.index:
        raise KeyError(f"unknown claim id {claim_id!r}: not in data/thesis_claims.csv")
    kind = table.loc[claim_id, "kind"]
    if kind == "order":
        if not isinstance(value, bool):
            raise TypeError(f"claim {claim_id} is an order claim: record a bool, got {value!r}")
    elif not _is_number(table.loc[claim_id, "thesis"]):
        if not isinstance(value, str):
            raise TypeError(f"claim {claim_id} has a textual thesis value: record a str, got "
                            f"{value!r}")
    else:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
                float(value)):
            raise TypeError(f"claim {claim_id} needs a finite number, got {value!r}")
        value = float(value)
    data = _load(run)
    data["claims"][claim_id] = {"value": value, "mode": run.mode, "seed": run.seed,
                                "note": note}
    _store(run, data)


def assume(text: str, *, run: BookRun | None = None) -> None:
    """Record an assumption of this notebook (listed in ``REPRODUCTION.md``)."""
    run = run or current()
    data = _load(run)
    if text not in data["assumptions"]:
        data["assumptions"].append(text)
    _store(run, data)


def control(name: str, value, *, note: str = "", run: BookRun | None = None) -> None:
    """Record a measurement beyond the thesis (a control experiment, such as an oracle
    policy's success rate): listed in ``REPRODUCTION.md`` under "Controls beyond the thesis",
    never joined with the thesis's claims and never given a verdict."""
    if not (isinstance(name, str) and name.strip()):
        raise ValueError(f"name must be a non-empty string, got {name!r}")
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise TypeError(f"control {name!r} needs a number or a string, got {value!r}")
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"control {name!r} has a non-finite value {value!r}")
    run = run or current()
    data = _load(run)
    data.setdefault("controls", {})[name] = {"value": value, "mode": run.mode,
                                             "seed": run.seed, "note": note}
    _store(run, data)


def _all_controls(root: Path) -> dict:
    out = {}
    for p in sorted((root / "claims").glob("*.json")):
        out.update(json.loads(p.read_text()).get("controls", {}))
    return out


def _is_number(text) -> bool:
    try:
        return math.isfinite(float(text))
    except (TypeError, ValueError):
        return False


def _canonical(text) -> str:
    return " ".join(str(text).replace(" ", "").split(";")).lower()


def verdict(kind: str, thesis: str, tolerance: str, replica) -> str:
    """The verdict of one claim, from its kind, thesis value, tolerance and replica value.

    A claim whose thesis value is text (a sign table, a formula, a state sequence) is
    reproduced when the replica's text is the same, spaces and case aside.
    """
    if replica is None or (isinstance(replica, float) and math.isnan(replica)):
        return "not-run"
    if kind == "order":
        expected = str(thesis).strip().lower() == "true"
        return "reproduced" if bool(replica) == expected else "deviates"
    if not _is_number(thesis):
        return "reproduced" if _canonical(replica) == _canonical(thesis) else "deviates"
    t, r = float(thesis), float(replica)
    if str(tolerance).strip() == "":
        if t == 0 or r == 0:
            return "reproduced" if t == r else "deviates"
        ok = t * r > 0 and max(abs(t), abs(r)) / min(abs(t), abs(r)) <= ORDER_OF_MAGNITUDE
        return "reproduced" if ok else "deviates"
    return "reproduced" if abs(r - t) <= float(tolerance) + 1e-12 else "deviates"


def _all_records(root: Path) -> tuple[dict, dict]:
    claims, assumptions = {}, {}
    for p in sorted((root / "claims").glob("*.json")):
        data = json.loads(p.read_text())
        claims.update(data.get("claims", {}))
        assumptions[p.stem] = data.get("assumptions", [])
    return claims, assumptions


def build_ledger(root: str | os.PathLike, thesis_path=None) -> pd.DataFrame:
    """Join the recorded values under ``root`` with the thesis claims; write ``claims.csv``."""
    root = Path(root)
    table = thesis_claims(thesis_path)
    recs, _ = _all_records(root)
    unknown = sorted(set(recs) - set(table["id"]))
    if unknown:
        raise KeyError(f"records for claims not in the thesis table: {unknown}")
    rows = []
    for c in table.itertuples(index=False):
        rec = recs.get(c.id)
        value = None if rec is None else rec["value"]
        rows.append({
            "id": c.id, "artifact": c.artifact, "kind": c.kind, "quantity": c.quantity,
            "thesis": c.thesis, "replica": _fmt(value), "tolerance": c.tolerance,
            "mode": "" if rec is None else rec["mode"],
            "verdict": verdict(c.kind, c.thesis, c.tolerance, value),
            "note": "" if rec is None else rec["note"],
        })
    ledger = pd.DataFrame(rows)
    ledger.to_csv(root / "claims.csv", index=False, lineterminator="\n")
    return ledger


def _fmt(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value
    return f"{value:.4g}"


def summary_table(ledger: pd.DataFrame) -> pd.DataFrame:
    """Counts of verdicts per chapter."""
    ch = ledger["id"].str.extract(r"^c(\d+)")[0].astype(int).rename("chapter")
    counts = pd.crosstab(ch, ledger["verdict"]).reindex(columns=list(VERDICTS), fill_value=0)
    counts["total"] = counts.sum(axis=1)
    return counts


def summary_markdown(ledger: pd.DataFrame) -> str:
    """A Markdown table of verdict counts per chapter."""
    counts = summary_table(ledger)
    lines = ["| chapter | reproduced | deviates | not run | claims |", "|---|---:|---:|---:|---:|"]
    for chap, r in counts.iterrows():
        lines.append(f"| {chap} | {r['reproduced']} | {r['deviates']} | {r['not-run']} | "
                     f"{r['total']} |")
    return "\n".join(lines)


def write_reproduction(root: str | os.PathLike, path: str | os.PathLike) -> str:
    """Write the generated ``REPRODUCTION.md`` from the ledger under ``root``; returns its text."""
    root = Path(root)
    ledger = pd.read_csv(root / "claims.csv", dtype=str, keep_default_na=False)
    _, assumptions = _all_records(root)
    modes = sorted({m for m in ledger["mode"] if m})
    out = [
        "# Reproduction report",
        "",
        "Generated by `nox -s reproduce` from `figures/claims.csv`; do not edit by hand.",
        f"Modes of the recorded values: {', '.join(modes) or 'none'}.",
        "",
        "Each claim of the thesis stands beside the replica's value. The verdict is computed from",
        "the tolerance of `data/thesis_claims.csv`: *reproduced* within it, *deviates* outside it,",
        "*not-run* where the replica has no value yet (a later chapter's work).",
        "",
        "## Summary",
        "",
        summary_markdown(ledger),
        "",
    ]
    ch = ledger["id"].str.extract(r"^c(\d+)")[0]
    for chap in sorted(ch.unique(), key=int):
        part = ledger[ch == chap]
        if (part["verdict"] == "not-run").all():
            out += [f"## Chapter {chap}", "", f"No claim of chapter {chap} has been run yet "
                    f"({len(part)} claims).", ""]
            continue
        out += [f"## Chapter {chap}", "", "| claim | quantity | thesis | replica | tol. | "
                "verdict | note |", "|---|---|---:|---:|---:|---|---|"]
        for r in part.itertuples(index=False):
            note = r.note.replace("|", "/").replace("\n", " ")
            out.append(f"| {r.id} | {r.quantity} | {r.thesis} | {r.replica} | {r.tolerance} | "
                       f"{r.verdict} | {note} |")
        dev = part[part["verdict"] == "deviates"]
        out += ["", f"Reproduced {int((part['verdict'] == 'reproduced').sum())}, deviates "
                f"{len(dev)}, not run {int((part['verdict'] == 'not-run').sum())}.", ""]
        if len(dev):
            out += ["What deviates and why:", ""]
            out += [f"- **{r.id}** (thesis {r.thesis}, replica {r.replica}): "
                    f"{r.note or 'no explanation recorded'}" for r in dev.itertuples()]
            out.append("")
    controls = _all_controls(root)
    if controls:
        out += ["## Controls beyond the thesis", "",
                "Measurements that bound what the replica's parts can do (not thesis claims, "
                "no verdict).", "", "| control | value | mode | note |", "|---|---:|---|---|"]
        for name, c in controls.items():
            note = str(c["note"]).replace("|", "/").replace("\n", " ")
            out.append(f"| {name} | {_fmt(c['value'])} | {c['mode']} | {note} |")
        out.append("")
    nb_assumptions = {k: v for k, v in assumptions.items() if v}
    if nb_assumptions:
        out += ["## Assumptions", ""]
        for nb, items in nb_assumptions.items():
            out += [f"`{nb}`:", ""] + [f"- {a}" for a in items] + [""]
    text = "\n".join(out).rstrip() + "\n"
    Path(path).write_text(text)
    return text


def update_readme_summary(readme: str | os.PathLike, ledger: pd.DataFrame) -> None:
    """Replace the block between the claims-summary markers of the README with the counts."""
    readme = Path(readme)
    start, end = "<!-- claims-summary:start -->", "<!-- claims-summary:end -->"
    text = readme.read_text()
    if start not in text or end not in text:
        raise ValueError(f"{readme} has no {start} ... {end} block")
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    readme.write_text(f"{head}{start}\n{summary_markdown(ledger)}\n{end}{tail}")
