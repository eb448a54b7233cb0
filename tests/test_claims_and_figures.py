"""The book pipeline: figure saving with provenance, claim records, verdicts and the ledger."""

import json
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

import replica.book.figures as figures  # noqa: E402
from replica.book import claims  # noqa: E402

THESIS = """id,artifact,kind,quantity,thesis,tolerance,note
c3.1-a,tab3.1,exact,a number,16.4,0.1,
c3.1-b,tab3.1,stat,another,20,3,
c3.5-c,fig3.12,stat,states,23,,order of magnitude
c3.1-o,tab3.1,order,a statement,true,,
c4.1-x,tab4.1,stat,later chapter,1,1,
c4.5-f,fig4.35,exact,a formula,sqrt(a^2-b^2),0,
"""


@pytest.fixture
def project(tmp_path, monkeypatch):
    (tmp_path / "pyproject.toml").write_text('[project]\nname = "replica"\n')
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "thesis_claims.csv").write_text(THESIS)
    (tmp_path / "README.md").write_text("# x\n<!-- claims-summary:start -->\nold\n"
                                        "<!-- claims-summary:end -->\nrest\n")
    monkeypatch.setenv("REPLICA_PROJECT_ROOT", str(tmp_path))
    return tmp_path


@pytest.mark.parametrize("kind, thesis, tol, replica, expected", [
    ("exact", "16.4", "0.1", 16.45, "reproduced"),
    ("exact", "16.4", "0.1", 16.55, "deviates"),
    ("stat", "20", "3", 23.0, "reproduced"),
    ("stat", "20", "3", 16.9, "deviates"),
    ("stat", "23", "", 60.0, "reproduced"),   # within a factor of 10**0.5
    ("stat", "23", "", 80.0, "deviates"),
    ("stat", "23", "", 5.0, "deviates"),
    ("order", "true", "", True, "reproduced"),
    ("order", "true", "", False, "deviates"),
    ("stat", "20", "3", None, "not-run"),
    ("exact", "sqrt(Wh^2-Wp^2)", "0", "sqrt(Wh^2 - Wp^2)", "reproduced"),
    ("exact", "dx: 0 -1; dy: +1", "0", "dx: 0 +1; dy: +1", "deviates"),
])
def test_verdicts_are_computed_from_the_tolerance(kind, thesis, tol, replica, expected):
    assert claims.verdict(kind, thesis, tol, replica) == expected


def test_modes_choose_where_results_go(project):
    assert figures.figures_root("full") == project / "figures"
    assert figures.figures_root("quick") == project / "build" / "quick" / "figures"
    with pytest.raises(ValueError, match="mode"):
        figures.figures_root("fast")


def test_save_writes_files_and_provenance(project):
    run = figures.begin("ch03_learning", mode="smoke", seed=7, params={"n": 3})
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    png = figures.save(fig, "fig3.2")
    csv = figures.save(pd.DataFrame({"a": [1.5, 2.0]}), "tab3.1")
    assert png == run.out / "ch3" / "fig3.2.png" and png.exists()
    assert csv.read_text() == "a\n1.5\n2\n"
    assert b"Software" not in png.read_bytes()[:2000]
    manifest = json.loads((run.out / "MANIFEST.json").read_text())
    rec = manifest["ch3/fig3.2.png"]
    assert rec["notebook"] == "ch03_learning" and rec["seed"] == 7 and rec["mode"] == "smoke"
    assert rec["params"] == {"n": 3} and len(rec["sha256"]) == 64
    assert set(rec["versions"]) >= {"numpy", "python", "replica"}
    with pytest.raises(TypeError, match="Figure or a pandas DataFrame"):
        figures.save([1, 2], "fig3.9")
    with pytest.raises(ValueError, match="artifact_id"):
        figures.save(fig, "../escape")
    plt.close(fig)


def test_same_figure_same_bytes(project):
    figures.begin("ch03_learning", mode="smoke", seed=0)
    out = []
    for _ in range(2):
        fig, ax = plt.subplots()
        ax.plot([0, 1, 2], [2, 0, 1])
        out.append(figures.save(fig, "fig3.3").read_bytes())
        plt.close(fig)
    assert out[0] == out[1]


def test_record_checks_ids_and_types(project):
    figures.begin("ch03_learning", mode="quick", seed=0)
    with pytest.raises(KeyError, match="unknown claim"):
        claims.record("c3.1-nope", 1.0)
    with pytest.raises(TypeError, match="bool"):
        claims.record("c3.1-o", 1.0)
    with pytest.raises(TypeError, match="finite number"):
        claims.record("c3.1-a", float("nan"))
    with pytest.raises(TypeError, match="finite number"):
        claims.record("c3.1-a", True)
    with pytest.raises(TypeError, match="textual"):
        claims.record("c4.5-f", 1.0)
    claims.record("c4.5-f", "sqrt(a^2 - b^2)")


def test_ledger_and_reproduction_report(project):
    run = figures.begin("ch03_learning", mode="full", seed=0)
    claims.record("c3.1-a", 16.42, note="exact")
    claims.record("c3.1-b", 30.0, note="too few units")
    claims.record("c3.1-o", True, note="holds", why={"c3.1-o": "unused", "c3.1-x": "other"})
    claims.assume("schedules are not printed")
    ledger = claims.build_ledger(run.out)
    v = dict(zip(ledger["id"], ledger["verdict"]))
    assert v == {"c3.1-a": "reproduced", "c3.1-b": "deviates", "c3.5-c": "not-run",
                 "c3.1-o": "reproduced", "c4.1-x": "not-run", "c4.5-f": "not-run"}
    on_disk = pd.read_csv(run.out / "claims.csv", dtype=str, keep_default_na=False)
    assert list(on_disk.columns[:8]) == ["id", "artifact", "kind", "quantity", "thesis",
                                         "replica", "tolerance", "mode"]
    assert on_disk.set_index("id").loc["c3.1-a", "mode"] == "full"
    assert on_disk.set_index("id").loc["c3.1-o", "note"] == "holds; unused"
    text = claims.write_reproduction(run.out, project / "REPRODUCTION.md")
    assert "| 3 | 2 | 1 | 0 | 1 | 4 |" in text
    assert "**c3.1-b** (thesis 20, replica 30): too few units" in text
    assert "schedules are not printed" in text
    assert "No claim of chapter 4 has been run yet" in text
    claims.update_readme_summary(project / "README.md", ledger)
    readme = (project / "README.md").read_text()
    assert "old" not in readme and "| 3 | 2 | 1 | 0 | 1 | 4 |" in readme
    assert readme.endswith("rest\n")


TIERS = """id,tier,reason
c3.1-a,printed value,"exact Bayes error, recomputed"
c3.1-b,experiment,the thesis's run repeated
c3.5-c,lenient rule,order of magnitude
c3.1-o,by construction,true by design
c4.1-x,experiment,later
c4.5-f,printed value,a formula
"""


def test_tiers_and_inconclusive_verdicts(project):
    (project / "data" / "claim_tiers.csv").write_text(TIERS)
    run = figures.begin("ch03_learning", mode="full", seed=0)
    claims.record("c3.1-a", 16.42)
    claims.record("c3.1-b", 21.0)
    claims.record("c3.1-o", True, inconclusive="both learners at the random rate (6.6 = 6.6)")
    long = "[S0] " * 40
    claims.record("c4.5-f", long.strip())
    with pytest.raises(ValueError, match="not an order claim"):
        claims.record("c3.1-b", 21.0, inconclusive="x")
    with pytest.raises(ValueError, match="what was compared"):
        claims.record("c3.1-o", True, inconclusive=" ")
    ledger = claims.build_ledger(run.out).set_index("id")
    assert ledger.loc["c3.1-o", "verdict"] == "inconclusive"
    assert "6.6 = 6.6" in ledger.loc["c3.1-o", "note"]
    assert ledger.loc["c3.1-a", "tier"] == "printed value"
    assert ledger.loc["c3.1-a", "tier_reason"] == "exact Bayes error, recomputed"
    counts = claims.tier_summary(ledger.reset_index())
    assert counts.loc["experiment", "reproduced"] == 1
    assert counts.loc["experiment", "not-run"] == 1
    assert counts.loc["by construction", "inconclusive"] == 1
    text = claims.write_reproduction(run.out, project / "REPRODUCTION.md")
    assert "Thesis experiments rerun and reproduced: 1 of 2 (2 of 6 claims over all" in text
    assert "| experiment | 1 | 0 | 0 | 1 | 2 |" in text
    assert "Values too long for the table, in full:" in text and f"`{long.strip()}`" in text
    # a tier file that misses a claim, or names an unknown tier, breaks the ledger
    (project / "data" / "claim_tiers.csv").write_text(TIERS.replace("c4.1-x,experiment,later\n",
                                                                    ""))
    with pytest.raises(ValueError, match="without a tier"):
        claims.build_ledger(run.out)
    (project / "data" / "claim_tiers.csv").write_text(TIERS.replace("lenient rule", "vibes"))
    with pytest.raises(ValueError, match="unknown tiers"):
        claims.build_ledger(run.out)


def test_controls_are_reported_apart_from_the_claims(project):
    run = figures.begin("ch05_architecture", mode="full", seed=0)
    claims.record("c3.1-a", 16.42)
    claims.control("oracle policy, square, 30 s (%)", 100.0, note="knows the offset | yaw")
    with pytest.raises(TypeError, match="number or a string"):
        claims.control("x", True)
    with pytest.raises(ValueError, match="non-finite"):
        claims.control("x", float("inf"))
    with pytest.raises(ValueError, match="non-empty"):
        claims.control(" ", 1.0)
    ledger = claims.build_ledger(run.out)
    assert "oracle" not in " ".join(ledger["id"])          # not a thesis claim
    text = claims.write_reproduction(run.out, project / "REPRODUCTION.md")
    assert "## Controls beyond the thesis" in text
    assert "| oracle policy, square, 30 s (%) | 100 | full | knows the offset / yaw |" in text


def test_records_of_an_unknown_claim_break_the_ledger(project):
    run = figures.begin("ch03_learning", mode="smoke", seed=0)
    (run.out / "claims").mkdir(parents=True, exist_ok=True)
    (run.out / "claims" / "x.json").write_text(json.dumps(
        {"claims": {"c9.9-ghost": {"value": 1, "mode": "smoke", "note": ""}}}))
    with pytest.raises(KeyError, match="c9.9-ghost"):
        claims.build_ledger(run.out)


def test_no_open_run():
    figures._current = None
    with pytest.raises(RuntimeError, match="begin"):
        figures.current()


def test_the_project_claims_table_is_the_thesis_ledger(shared_dir):
    """data/thesis_claims.csv is a verbatim copy of the shared thesis ledger: thesis values
    and tolerances are never edited in the project."""
    from .conftest import PROJECT
    ours = (PROJECT / "data" / "thesis_claims.csv").read_bytes()
    assert ours == (shared_dir / "thesis" / "claims.csv").read_bytes()


#: a number as it is written in prose: 8,000, 0.5, -1.7474 (not the digits inside p1 or 6x4)
_NUMBER = re.compile(r"(?<![\w.])-?\d{1,3}(?:,\d{3})+(?![\w,])|(?<![\w.])-?\d+(?:\.\d+)?(?!\w)")


def _numbers(text: str) -> set[str]:
    return {n.lstrip("-").replace(",", "").rstrip(".") for n in _NUMBER.findall(text)}


def test_tier_reasons_restate_no_result(shared_dir):
    """A tier's reason says what kind of evidence a claim has, never what the run measured: a
    number written there would go stale with the next run. Every number in a reason is one
    the thesis prints (its text, or the claim's own row of the thesis's table)."""
    from .conftest import PROJECT
    thesis = _numbers((shared_dir / "thesis" / "thesis.txt").read_text(errors="replace"))
    table = claims.thesis_claims(PROJECT / "data" / "thesis_claims.csv").set_index("id")
    tiers = claims.claim_tiers(PROJECT / "data" / "claim_tiers.csv")
    assert set(tiers["id"]) == set(table.index)
    stated = {}
    for row in tiers.itertuples(index=False):
        own = _numbers(" ".join(str(v) for v in table.loc[row.id]))
        extra = sorted(_numbers(row.reason) - thesis - own)
        if extra:
            stated[row.id] = extra
    assert not stated, f"tier reasons that state numbers the thesis does not print: {stated}"


def test_number_pattern_reads_prose_numbers():
    assert _numbers("8,000 trials, 0.5 mm, a1 = -1.7474, p1-p3 on a 6x4 map, Fig. 5.26.") == {
        "8000", "0.5", "1.7474", "5.26"}

def test_a_new_run_starts_its_records_afresh(project):
    """What a superseded run of a notebook recorded never reaches the next run's ledger."""
    run = figures.begin("ch03_learning", mode="full", seed=0)
    claims.record("c3.1-a", 16.4)
    claims.assume("an old SOM schedule")
    figures.save(pd.DataFrame({"a": [1]}), "tab3.old")
    other = figures.begin("ch04_contact", mode="full", seed=0)
    claims.record("c4.1-x", 1.0)
    figures.save(pd.DataFrame({"b": [2]}), "tab4.1")
    figures.begin("ch03_learning", mode="full", seed=0)
    claims.record("c3.1-b", 20.0)
    data = json.loads((run.out / "claims" / "ch03_learning.json").read_text())
    assert list(data["claims"]) == ["c3.1-b"] and data["assumptions"] == []
    manifest = json.loads((run.out / "MANIFEST.json").read_text())
    assert list(manifest) == ["ch4/tab4.1.csv"]  # the other notebook's entries stay
    assert (other.out / "claims" / "ch04_contact.json").exists()


def test_run_log_and_run_statement(project):
    from replica.book import reproduce

    run = figures.begin("ch03_learning", mode="full", seed=0)
    figures.save(pd.DataFrame({"a": [1]}), "tab3.1")
    figures.begin("ch04_contact", mode="full", seed=0)
    figures.save(pd.DataFrame({"b": [2]}), "tab4.1")
    log = reproduce.log_run(run.out, "ch03_learning", "full", 0, 754.3)
    entry = json.loads(log.read_text())["ch03_learning"]
    assert entry["wall_s"] == 754.3 and entry["mode"] == "full" and entry["seed"] == 0
    assert entry["machine"]["cores"] >= 1 and entry["machine"]["memory_gib"] > 0
    text = "\n".join(claims.run_statement(run.out))
    assert "| ch03_learning | full | 0 |" in text and "12.6 min" in text
    assert "| ch04_contact | full | 0 |" in text and "not logged" in text  # ran, not logged
    assert "Software: " in text and "numpy" in text
    assert "The run log" not in text
    kernels = entry["machine"]["numpy_kernels"]
    assert len(kernels) == 8 and entry["machine"]["numpy_simd"]
    assert f"NumPy kernels `{kernels}`" in text
    assert f"Every notebook ran on the same NumPy kernels, `{kernels}`" in text


def test_the_run_statement_says_when_notebooks_ran_on_other_numpy_kernels(project):
    from replica.book import reproduce

    run = figures.begin("ch03_learning", mode="full", seed=0)
    figures.save(pd.DataFrame({"a": [1]}), "tab3.1")
    log = reproduce.log_run(run.out, "ch03_learning", "full", 0, 60.0)
    record = json.loads(log.read_text())
    other = json.loads(json.dumps(record["ch03_learning"]))
    other["machine"].update(numpy_kernels="00000000", numpy_simd="baseline(X86_V2)")
    record["ch04_contact"] = other
    log.write_text(json.dumps(record))
    text = "\n".join(claims.run_statement(run.out))
    assert "NumPy kernels `00000000`" in text
    assert "The notebooks ran on 2 sets of NumPy kernels" in text
    assert "Every notebook ran on the same" not in text


def test_the_run_statement_gives_the_computing_behind_the_graphs_cache(project):
    from replica.book import reproduce

    run = figures.begin("ch05_architecture", mode="full", seed=0)
    figures.save(pd.DataFrame({"a": [1]}), "tab5.1")
    record = {"tasks": 161, "computed_h": 16.25, "runs": 3, "first": "2026-12-25T15:12:12Z",
              "last": "2026-12-26T09:00:00Z"}
    reproduce.log_run(run.out, "ch05_architecture", "full", 0, 120.0, graph=record)
    log = reproduce.log_run(run.out, "ch06_beyond", "full", 0, 60.0, graph=record)
    assert json.loads(log.read_text())["ch06_beyond"]["graph"] == record
    text = "\n".join(claims.run_statement(run.out))
    assert ("The task graph that ch05_architecture and ch06_beyond read from the cache: 161 "
            "tasks, at least 16.2 core-hours on its workers, in 3 runs that resumed it, the "
            "first started 2026-12-25T15:12:12Z, the last 2026-12-26T09:00:00Z") in text


def test_the_run_statement_says_whether_the_packages_were_the_locks(project):
    from replica.book import reproduce

    run = figures.begin("ch03_learning", mode="full", seed=0)
    figures.save(pd.DataFrame({"a": [1]}), "tab3.1")
    log = reproduce.log_run(run.out, "ch03_learning", "full", 0, 60.0)
    record = json.loads(log.read_text())
    assert record["ch03_learning"]["machine"]["packages"] == "no lock"  # none in this project
    record["ch03_learning"]["machine"]["packages"] = "the lock"
    log.write_text(json.dumps(record))
    text = "\n".join(claims.run_statement(run.out))
    assert "Every notebook ran on the packages of the lock (`constraints.txt`)." in text
    other = json.loads(json.dumps(record["ch03_learning"]))
    other["machine"]["packages"] = {"numpy": "2.5.0"}
    record["ch04_contact"] = other
    log.write_text(json.dumps(record))
    text = "\n".join(claims.run_statement(run.out))
    assert "ran on packages off the lock (`constraints.txt`): numpy 2.5.0." in text
    assert "Every notebook ran on the packages" not in text


def test_results_paragraph_counts_the_experiment_tier():
    ledger = pd.DataFrame({
        "id": ["c3.1-a", "c3.1-b", "c3.5-c", "c4.1-x"],
        "tier": ["experiment", "experiment", "by construction", "experiment"],
        "verdict": ["reproduced", "deviates", "reproduced", "not-run"]})
    lines = claims.results_paragraph(ledger)
    assert lines[0] == ("- **Chapter 3**: 1 of 2 rerun experiments reproduced; deviating: "
                        "c3.1-b.")
    assert lines[1] == "- **Chapter 4**: 0 of 1 rerun experiments reproduced; not run: 1."


def test_the_sensitivity_table_sets_chapter_5_on_both_cells_side_by_side():
    import pandas as pd

    from replica.book import claims
    cols = ["id", "quantity", "thesis", "replica", "tolerance", "mode", "verdict", "tier"]
    new = pd.DataFrame([["c5.3-sq-learned-30s", "square", "80", "40", "15", "full", "deviates",
                         "experiment"],
                        ["c5.3-x", "never run", "1", "", "", "", "not-run", "experiment"],
                        ["c3.1-y", "chapter 3", "1", "1", "0", "full", "reproduced", ""]],
                       columns=cols)
    old = pd.DataFrame([["c5.3-sq-learned-30s", "square", "80", "3.2", "15", "full",
                         "deviates"]], columns=cols[:-1])
    t = claims.sensitivity_table(new, old)
    assert list(t["claim"]) == ["c5.3-sq-learned-30s"]        # chapter 5, run on a cell
    row = t.iloc[0]
    assert (row["rigid grasp"], row["identified cell"], row["tier"]) == ("3.2", "40",
                                                                         "experiment")
    # the committed rigid-grasp ledger is chapter 5's full run
    from pathlib import Path
    path = Path(__file__).resolve().parents[1] / claims.RIGID_GRASP_LEDGER
    ref = pd.read_csv(path, dtype=str, keep_default_na=False)
    assert ref["id"].str.startswith("c5.").all() and set(ref["mode"]) <= {"full", ""}
    assert len(ref) == 20
