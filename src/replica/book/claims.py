"""The claims ledger: every quantitative claim of the thesis beside the replica's own value.

The thesis's claims are in ``data/thesis_claims.csv`` (id, artifact, kind, quantity, thesis,
tolerance, note). A notebook records its value for each claim it covers::

    replica.book.claims.record("c3.1-theory-easy-d2", 16.42, note="exact, by noncentral chi-square")
    replica.book.claims.assume("ch03", "SOM training schedules are not in the thesis: ...")

into ``<root>/claims/<notebook>.json``. :func:`build_ledger` then joins all records with the
thesis table and computes each verdict from the tolerance (never typed by hand):

* ``exact`` and ``stat`` claims: *reproduced* when ``|replica - thesis| <= tolerance``; where the
  thesis gives no tolerance, when the two agree in order of magnitude (within a factor of
  ``10**0.5``); *deviates* otherwise;
* ``order`` claims (a qualitative statement, thesis ``true``): *reproduced* when the replica's
  boolean equals the thesis's;
* *inconclusive* when the notebook says the comparison cannot decide (an order claim whose
  two sides are both at chance, or tie exactly: ``record(..., inconclusive="what was
  compared")``);
* *not-run* when no value was recorded.

Each claim also carries an *evidence tier* from ``data/claim_tiers.csv`` (the project's own
reading, kept beside the copy of the thesis's table): *experiment* (the thesis's experiment
rerun and measured), *printed value* (a number of the thesis recomputed), *by construction*
(true by how the replica was built), *calibrated* (a model parameter was chosen with this
number in view) or *lenient rule* (judged by a loose rule: the order-of-magnitude rule where
the thesis gives no tolerance), with a one-line reason. A reason says what kind of evidence a
claim has, not what the run measured (the values and notes carry that), so it cannot go stale.
The headline count is the *experiment* tier's.

The ledger goes to ``<root>/claims.csv`` and a generated summary, ``REPRODUCTION.md``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pandas as pd

from replica._project import project_root
from replica.book.figures import BookRun, current, read_manifest

__all__ = ["record", "assume", "control", "thesis_claims", "claim_tiers", "verdict",
           "build_ledger", "write_reproduction", "tier_summary", "TIERS", "VERDICTS",
           "ledger_markdown"]

VERDICTS = ("reproduced", "deviates", "inconclusive", "not-run")
TIERS = ("experiment", "printed value", "by construction", "calibrated", "lenient rule")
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


def claim_tiers(path: str | os.PathLike | None = None) -> pd.DataFrame:
    """The evidence tier of every claim (``data/claim_tiers.csv``: id, tier, reason)."""
    path = Path(path) if path is not None else project_root() / "data" / "claim_tiers.csv"
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    if list(df.columns) != ["id", "tier", "reason"]:
        raise ValueError(f"{path} must have the columns id, tier, reason; got {list(df.columns)}")
    bad = sorted(set(df["tier"]) - set(TIERS))
    if bad:
        raise ValueError(f"{path}: unknown tiers {bad}; expected one of {list(TIERS)}")
    if df["id"].duplicated().any():
        raise ValueError(f"{path} has duplicated ids: {sorted(df.loc[df.id.duplicated(), 'id'])}")
    if (df["reason"].str.strip() == "").any():
        raise ValueError(f"{path}: every tier needs a reason; missing for "
                         f"{sorted(df.loc[df.reason.str.strip() == '', 'id'])}")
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
           inconclusive: str | None = None, run: BookRun | None = None) -> None:
    """Record the replica's value of one thesis claim in the open book run.

    ``value`` is a number for ``exact``/``stat`` claims and a bool for ``order`` claims; ``note``
    says how it was obtained; ``why`` (claim id -> text, the notebook's explanations of where
    and why the replica departs from the thesis) appends the explanation for this claim.
    ``inconclusive`` (order claims only) says why the comparison cannot decide, e.g. both
    sides at chance; the verdict is then *inconclusive* whatever the value.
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
    entry = {"value": value, "mode": run.mode, "seed": run.seed, "note": note}
    if inconclusive is not None:
        if kind != "order":
            raise ValueError(f"claim {claim_id} is not an order claim: only order claims can "
                             "be inconclusive")
        if not (isinstance(inconclusive, str) and inconclusive.strip()):
            raise ValueError("inconclusive must say what was compared (a non-empty string)")
        entry["inconclusive"] = inconclusive
        entry["note"] = f"{note}; inconclusive: {inconclusive}" if note else \
            f"inconclusive: {inconclusive}"
    data = _load(run)
    data["claims"][claim_id] = entry
    _store(run, data)


def assume(text: str, *more: str, run: BookRun | None = None):
    """Record one or more assumptions of this notebook (listed in ``REPRODUCTION.md``).

    Returns them as a Markdown list for the reader (``IPython.display.Markdown``; the plain
    text outside IPython), so that a notebook cell can show its assumptions as prose."""
    texts = (text, *more)
    for t in texts:
        if not (isinstance(t, str) and t.strip()):
            raise ValueError(f"an assumption must be a non-empty string, got {t!r}")
    run = run or current()
    data = _load(run)
    for t in texts:
        if t not in data["assumptions"]:
            data["assumptions"].append(t)
    _store(run, data)
    return _markdown("\n".join(f"- {t}" for t in texts))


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


def ledger_markdown(ledger: pd.DataFrame, prefix):
    """The claims whose ids start with ``prefix`` (a string such as ``"c3."`` or a tuple of
    them) as a Markdown table for the reader: quantity, thesis value, the replica's,
    tolerance, verdict and tier; then each deviation's explanation as a paragraph (an
    ``IPython.display.Markdown``; the plain text outside IPython)."""
    if isinstance(prefix, str):
        prefix = (prefix,)
    if not (isinstance(prefix, tuple) and prefix and all(isinstance(p, str) and p
                                                          for p in prefix)):
        raise TypeError(f"prefix must be a non-empty string or tuple of them, got {prefix!r}")
    part = ledger[ledger["id"].str.startswith(prefix)]
    if part.empty:
        raise ValueError(f"the ledger has no claims whose id starts with {prefix}")
    rows = ["| claim | quantity | thesis | replica | tol. | verdict | tier |",
            "|---|---|---:|---:|---:|---|---|"]
    for r in part.itertuples(index=False):
        cells = [r.id, r.quantity, _short(str(r.thesis)), _short(str(r.replica)),
                 str(r.tolerance), f"**{r.verdict}**", getattr(r, "tier", "")]
        rows.append("| " + " | ".join(str(c).replace("|", "/") for c in cells) + " |")
    explained = [f"- **{r.id}** ({r.verdict}): {r.note}" for r in part.itertuples(index=False)
                 if r.verdict in ("deviates", "inconclusive") and r.note]
    text = "\n".join(rows)
    if explained:
        text += "\n\nWhere the replica departs from the thesis, and why:\n\n" + \
            "\n".join(explained)
    return _markdown(text)


def _markdown(text: str):
    try:
        from IPython.display import Markdown
    except ImportError:
        return text
    return Markdown(text)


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


def _all_records(root: Path) -> tuple[dict, dict, dict]:
    """The claims, assumptions (per notebook) and controls recorded under ``root``."""
    claims, assumptions, controls = {}, {}, {}
    for p in sorted((root / "claims").glob("*.json")):
        data = json.loads(p.read_text())
        claims.update(data.get("claims", {}))
        assumptions[p.stem] = data.get("assumptions", [])
        controls.update(data.get("controls", {}))
    return claims, assumptions, controls


def build_ledger(root: str | os.PathLike, thesis_path=None, tiers_path=None) -> pd.DataFrame:
    """Join the recorded values under ``root`` with the thesis claims and their evidence
    tiers; write ``claims.csv``. ``tiers_path`` defaults to ``claim_tiers.csv`` beside the
    thesis table; without that file the tier columns stay empty."""
    root = Path(root)
    table = thesis_claims(thesis_path)
    if tiers_path is None:
        base = Path(thesis_path).parent if thesis_path is not None else \
            project_root() / "data"
        tiers_path = base / "claim_tiers.csv"
    tiers = {}
    if Path(tiers_path).is_file():
        t = claim_tiers(tiers_path)
        unknown = sorted(set(t["id"]) - set(table["id"]))
        missing = sorted(set(table["id"]) - set(t["id"]))
        if unknown or missing:
            raise ValueError(f"{tiers_path} does not match the claims: unknown ids {unknown}, "
                             f"ids without a tier {missing}")
        tiers = {r.id: (r.tier, r.reason) for r in t.itertuples(index=False)}
    recs, _, _ = _all_records(root)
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
            "verdict": ("inconclusive" if rec is not None and rec.get("inconclusive")
                        else verdict(c.kind, c.thesis, c.tolerance, value)),
            "note": "" if rec is None else rec["note"],
            "tier": tiers.get(c.id, ("", ""))[0],
            "tier_reason": tiers.get(c.id, ("", ""))[1],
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


def tier_summary(ledger: pd.DataFrame) -> pd.DataFrame:
    """Counts of verdicts per evidence tier."""
    tiers = ledger["tier"].replace("", "no tier")
    order = [t for t in (*TIERS, "no tier") if t in set(tiers)]
    counts = pd.crosstab(tiers, ledger["verdict"]).reindex(index=order, columns=list(VERDICTS),
                                                           fill_value=0)
    counts["total"] = counts.sum(axis=1)
    return counts


def summary_markdown(ledger: pd.DataFrame) -> str:
    """A Markdown table of verdict counts per chapter (and per evidence tier, with the
    headline count of the *experiment* tier, when the ledger has tiers)."""
    counts = summary_table(ledger)
    lines = ["| chapter | reproduced | deviates | inconclusive | not run | claims |",
             "|---|---:|---:|---:|---:|---:|"]
    for chap, r in counts.iterrows():
        lines.append(f"| {chap} | {r['reproduced']} | {r['deviates']} | {r['inconclusive']} | "
                     f"{r['not-run']} | {r['total']} |")
    if "tier" in ledger and (ledger["tier"] != "").any():
        tc = tier_summary(ledger)
        if "experiment" in tc.index:
            exp = tc.loc["experiment"]
            lines = [f"Thesis experiments rerun and reproduced: {exp['reproduced']} of "
                     f"{exp['total']} ({int(counts['reproduced'].sum())} of "
                     f"{int(counts['total'].sum())} claims over all tiers).", ""] + lines
        lines += ["", "| evidence tier | reproduced | deviates | inconclusive | "
                  "not run | claims |", "|---|---:|---:|---:|---:|---:|"]
        for tier, r in tc.iterrows():
            lines.append(f"| {tier} | {r['reproduced']} | {r['deviates']} | "
                         f"{r['inconclusive']} | {r['not-run']} | {r['total']} |")
    return "\n".join(lines)


def results_paragraph(ledger: pd.DataFrame) -> list[str]:
    """What was reproduced and what was not, chapter by chapter, counted on the *experiment*
    tier (the thesis's experiments rerun), with the claims that deviate; the causes are given
    claim by claim under each chapter's "What deviates and why"."""
    lines = []
    exp = ledger[ledger["tier"] == "experiment"] if "tier" in ledger else ledger
    chap = exp["id"].str.extract(r"^c(\d+)")[0]
    for c in sorted(chap.unique(), key=int):
        part = exp[chap == c]
        n_rep = int((part["verdict"] == "reproduced").sum())
        dev = part.loc[part["verdict"] == "deviates", "id"].tolist()
        inc = part.loc[part["verdict"] == "inconclusive", "id"].tolist()
        todo = int((part["verdict"] == "not-run").sum())
        text = (f"- **Chapter {c}**: {n_rep} of {len(part)} rerun experiments reproduced"
                + (f"; deviating: {', '.join(dev)}" if dev else "")
                + (f"; inconclusive: {', '.join(inc)}" if inc else "")
                + (f"; not run: {todo}" if todo else "") + ".")
        lines.append(text)
    lines += ["", "Each deviation's cause, as measured, is in its note (the chapter sections "
              "below, \"What deviates and why\"); a claim of another tier is not counted here."]
    return lines


def run_statement(root: Path) -> list[str]:
    """The run behind the values: per notebook its mode, seed, commit, wall time and machine
    (from ``RUN.json``), and the software versions (from ``MANIFEST.json``)."""
    log_path = root / "RUN.json"
    out = ["## The run", ""]
    log = json.loads(log_path.read_text()) if log_path.exists() else {}
    manifest = read_manifest(root / "MANIFEST.json")
    unlogged = {}
    for rec in manifest.values():
        if rec.get("notebook") not in log:
            unlogged.setdefault(rec.get("notebook"), set()).add(
                (rec.get("mode"), rec.get("seed"), rec.get("git_commit", "unknown")))

    def short(commit):
        return f"`{commit[:12]}{'+dirty' if commit.endswith('+dirty') else ''}`"

    out += ["| notebook | mode | seed | commit | wall time | finished | machine |",
            "|---|---|---:|---|---:|---|---|"]
    for nb, r in log.items():
        m = r.get("machine", {})
        mach = f"{m.get('cores', '?')} cores, {m.get('memory_gib', '?')} GiB, {m.get('cpu', '?')}"
        if m.get("numpy_kernels"):
            mach += f", NumPy kernels `{m['numpy_kernels']}`"
        out.append(f"| {nb} | {r['mode']} | {r['seed']} | {short(r['commit'])} | "
                   f"{r['wall_s'] / 60:.1f} min | {r['finished']} | {mach} |")
    for nb, runs in sorted(unlogged.items(), key=lambda kv: str(kv[0])):
        for mode, seed, commit in sorted(runs, key=str):
            out.append(f"| {nb} | {mode} | {seed} | {short(commit)} | not logged | | |")
    commits = {r["commit"] for r in log.values()} | {c for runs in unlogged.values()
                                                      for _, _, c in runs}
    out += ["", "The values come from one commit." if len(commits) == 1 else
            f"The values come from {len(commits)} commits (see the table)."]
    kernels = {(m.get("numpy_kernels"), m.get("numpy_simd"))
               for m in (r.get("machine", {}) for r in log.values())}
    if len(kernels) == 1 and None not in next(iter(kernels)):
        key, simd = next(iter(kernels))
        out.append(f"Every notebook ran on the same NumPy kernels, `{key}` ({simd}); the same "
                   "seed gives the same numbers on the same kernels (see the README's "
                   "Reliability).")
    elif len(kernels) > 1:
        out.append(f"The notebooks ran on {len(kernels)} sets of NumPy kernels (see the table; "
                   "unrecorded for runs logged before the kernels were): the same seed may "
                   "give other numbers on other kernels (see the README's Reliability).")
    graphs: dict = {}
    for nb, r in log.items():
        if r.get("graph"):
            graphs.setdefault(json.dumps(r["graph"], sort_keys=True), []).append(nb)
    for text, nbs in graphs.items():
        g = json.loads(text)
        when = (f", the first started {g['first']}, the last {g['last']}" if g.get("first")
                else "")
        out.append(f"The task graph that {' and '.join(nbs)} read from the cache: "
                   f"{g['tasks']} tasks, at least {g['computed_h']:.1f} core-hours on its "
                   f"workers, in {g['runs']} run{'s' if g['runs'] != 1 else ''} that resumed "
                   f"it{when} (the task calls that finished: a task resumed after an "
                   "interruption counts from its resume; the wall times above are the "
                   "notebooks' own, on the cache it left).")
    packages = [m.get("packages") for m in (r.get("machine", {}) for r in log.values())]
    if packages and all(p == "the lock" for p in packages):
        out.append("Every notebook ran on the packages of the lock (`constraints.txt`).")
    elif any(isinstance(p, dict) for p in packages):
        off = sorted({f"{k} {v}" for p in packages if isinstance(p, dict) for k, v in p.items()})
        out.append(f"Some notebooks ran on packages off the lock (`constraints.txt`): "
                   f"{', '.join(off)}.")
    if manifest:
        versions = {}
        for rec in manifest.values():
            for k, v in rec.get("versions", {}).items():
                versions.setdefault(k, set()).add(v)
        if versions:
            out.append("Software: " + ", ".join(f"{k} {'/'.join(sorted(v))}"
                                                for k, v in sorted(versions.items())) + ".")
    out += ["Where a mode cuts the thesis's protocol (fewer trials or seeds, shorter "
            "timeouts), its notebook's assumptions below say so.", ""]
    return out


#: values longer than this are shortened in the tables and given in full below them
LONG_VALUE = 80


def _short(text: str) -> str:
    return text if len(text) <= LONG_VALUE else text[:LONG_VALUE - 20] + " ... (in full below)"


#: chapter 5's claims as its full run on the rigid grasp (the cell before the
#: identification, commit ``ea65344``) gave them
RIGID_GRASP_LEDGER = Path("data") / "calibration" / "rigid-grasp-ledger.csv"


def sensitivity_table(ledger: pd.DataFrame, reference: pd.DataFrame) -> pd.DataFrame:
    """Chapter 5's claims on both cells: the thesis's value, the rigid grasp's (``reference``,
    :data:`RIGID_GRASP_LEDGER`) and the identified cell's (``ledger``), with each verdict and
    the claim's tier, for the claims either ledger ran."""
    ref = reference.set_index("id")
    rows = []
    for r in ledger[ledger["id"].str.startswith("c5.")].itertuples(index=False):
        old = ref.loc[r.id] if r.id in ref.index else None
        if r.verdict == "not-run" and (old is None or old["verdict"] == "not-run"):
            continue
        rows.append({"claim": r.id, "quantity": r.quantity, "thesis": r.thesis,
                     "rigid grasp": "" if old is None else old["replica"],
                     "verdict (rigid grasp)": "" if old is None else old["verdict"],
                     "identified cell": r.replica, "verdict (identified)": r.verdict,
                     "tier": getattr(r, "tier", "")})
    return pd.DataFrame(rows, columns=["claim", "quantity", "thesis", "rigid grasp",
                                       "verdict (rigid grasp)", "identified cell",
                                       "verdict (identified)", "tier"])


def _sensitivity_markdown(ledger: pd.DataFrame) -> list[str]:
    from replica._project import project_root
    try:
        path = project_root() / RIGID_GRASP_LEDGER
    except FileNotFoundError:
        return []
    if not path.is_file():
        return []
    t = sensitivity_table(ledger, pd.read_csv(path, dtype=str, keep_default_na=False))
    if t.empty:
        return []
    out = ["## Chapter 5 on both cells", "",
           "Each chapter 5 claim on the identified cell (these values) and on the rigid grasp, "
           "the cell before the identification (its full run at `ea65344`, "
           f"`{RIGID_GRASP_LEDGER.as_posix()}`). A tier of *calibrated* marks a claim the "
           "identification had in view; the learning claims were not.", "",
           "| claim | quantity | thesis | rigid grasp | identified cell | tier |",
           "|---|---|---:|---:|---:|---|"]
    for r in t.to_dict("records"):
        out.append(f"| {r['claim']} | {r['quantity']} | {_short(r['thesis'])} | "
                   f"{_short(r['rigid grasp'])} ({r['verdict (rigid grasp)']}) | "
                   f"{_short(r['identified cell'])} ({r['verdict (identified)']}) | "
                   f"{r['tier']} |")
    return out + [""]


def write_reproduction(root: str | os.PathLike, path: str | os.PathLike) -> str:
    """Write the generated ``REPRODUCTION.md`` from the ledger under ``root``; returns its text."""
    root = Path(root)
    ledger = pd.read_csv(root / "claims.csv", dtype=str, keep_default_na=False)
    _, assumptions, controls = _all_records(root)
    modes = sorted({m for m in ledger["mode"] if m})
    out = [
        "# Reproduction report",
        "",
        "Generated by `nox -s reproduce` from `figures/claims.csv`; do not edit by hand.",
        f"Modes of the recorded values: {', '.join(modes) or 'none'}.",
        "",
        "Each claim of the thesis stands beside the replica's value. The verdict is computed from",
        "the tolerance of `data/thesis_claims.csv`: *reproduced* within it, *deviates* outside it,",
        "*inconclusive* where the comparison cannot decide (both sides at chance),",
        "*not-run* where the replica has no value yet (a later chapter's work). The evidence tier",
        "(`data/claim_tiers.csv`) says what kind of evidence a value is: *experiment*, *printed",
        "value*, *by construction*, *calibrated* or *lenient rule*.",
        "",
        "## Results",
        "",
        *results_paragraph(ledger),
        "",
        "## Summary",
        "",
        summary_markdown(ledger),
        "",
        *run_statement(root),
    ]
    ch = ledger["id"].str.extract(r"^c(\d+)")[0]
    for chap in sorted(ch.unique(), key=int):
        part = ledger[ch == chap]
        if (part["verdict"] == "not-run").all():
            out += [f"## Chapter {chap}", "", f"No claim of chapter {chap} has been run yet "
                    f"({len(part)} claims).", ""]
            continue
        has_tier = "tier" in part and (part["tier"] != "").any()
        out += [f"## Chapter {chap}", "", "| claim | quantity | thesis | replica | tol. | "
                "verdict |" + (" tier |" if has_tier else "") + " note |",
                "|---|---|---:|---:|---:|---|" + ("---|" if has_tier else "") + "---|"]
        long_values = []
        for r in part.itertuples(index=False):
            note = r.note.replace("|", "/").replace("\n", " ")
            thesis, replica = r.thesis, r.replica
            if max(len(thesis), len(replica)) > LONG_VALUE:
                long_values.append(r)
                thesis, replica = _short(thesis), _short(replica)
            tier = f" {r.tier} |" if has_tier else ""
            out.append(f"| {r.id} | {r.quantity} | {thesis} | {replica} | {r.tolerance} | "
                       f"{r.verdict} |{tier} {note} |")
        if long_values:
            out += ["", "Values too long for the table, in full:", ""]
            for r in long_values:
                out += [f"- **{r.id}**", f"  - thesis: `{r.thesis}`", f"  - replica: `{r.replica}`"]
        dev = part[part["verdict"] == "deviates"]
        out += ["", f"Reproduced {int((part['verdict'] == 'reproduced').sum())}, deviates "
                f"{len(dev)}, inconclusive {int((part['verdict'] == 'inconclusive').sum())}, "
                f"not run {int((part['verdict'] == 'not-run').sum())}.", ""]
        if len(dev):
            out += ["What deviates and why:", ""]
            out += [f"- **{r.id}** (thesis {r.thesis}, replica {r.replica}): "
                    f"{r.note or 'no explanation recorded'}" for r in dev.itertuples()]
            out.append("")
    out += _sensitivity_markdown(ledger)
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
