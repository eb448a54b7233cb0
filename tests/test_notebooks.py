"""Every chapter notebook executes end to end (smoke mode; quick mode on CI)."""

import json
import os

import pandas as pd
import pytest

from replica.book.reproduce import chapters, finish_ledger, run_notebook

from .conftest import PROJECT

MODE = "quick" if os.environ.get("CI") == "true" else "smoke"
BOOK = chapters(PROJECT)

#: Artifacts each notebook must write (thesis ids).
ARTIFACTS = {"ch03": ["fig3.2.png", "fig3.3.png", "tab3.1.csv", "tab3.1.png", "sonar.csv",
                      "tab3.2.csv"] + [f"fig3.{k}.png" for k in range(5, 18)]
             + ["ch3.5-conditions.csv", "ch3.5-automata.csv", "ch3.2-schedule-sensitivity.csv"],
             "ch04": [f"fig4.{k}.png" for k in (1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 14, 15, 16)]
             + [f"fig4.{k}.png" for k in range(23, 31)]
             + [f"fig4.{k}.png" for k in range(31, 41)]
             + [f"tab4.{k}.csv" for k in range(1, 16)] + ["ch4.3-rates.csv", "ch4.5-plans.csv"]
             + ["ch4.4-detection.csv", "ch4.4-unknown.csv", "ch4.4-seeds.csv",
                "ch4.5-sensitivity.csv"],
             "ch05": ["eq5.1.csv", "fig5.5.png", "fig5.6.png", "fig5.7.png", "figA.1.png",
                      "ch5.2-correlations.csv", "ch5.3-capture.csv", "ch5.3-capture.png"],
             "ch06": ["ch6.1-automata.csv", "ch6.2-learning.csv", "ch6.2-learning.png",
                      "ch6.3-summary.csv"]}

#: chapters with thesis claims (the others record controls beyond the thesis only)
THESIS_CLAIMS = ("ch03", "ch04", "ch05")

#: Pictures of the simulated cell, written where offscreen rendering works.
RENDERS = {"ch05": ["fig5.12.png", "fig5.13.png", "fig5.18.png", "fig5.21.png", "fig5.27.png"]}


@pytest.mark.parametrize("chapter", sorted(BOOK))
def test_notebook_runs_and_writes_its_artifacts(chapter, shared_dir, monkeypatch):
    monkeypatch.chdir(PROJECT)
    out = run_notebook(BOOK[chapter], MODE, seed=0, root=PROJECT)
    nb = json.loads(out.read_text())
    errors = [o for c in nb["cells"] for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors
    root = PROJECT / "build" / MODE / "figures"
    chdir = root / f"ch{int(chapter[2:])}"
    for name in ARTIFACTS.get(chapter, []):
        assert (chdir / name).stat().st_size > 0, name
    if chapter in RENDERS:
        from replica.tasks.zebra import render

        if render.available()[0]:
            for name in RENDERS[chapter]:
                assert (chdir / name).stat().st_size > 0, name
    manifest = json.loads((root / "MANIFEST.json").read_text())
    assert all(v["mode"] == MODE for k, v in manifest.items() if k.startswith(chdir.name + "/"))
    ledger = finish_ledger(MODE, PROJECT)
    mine = ledger[ledger["id"].str.startswith(f"c{int(chapter[2:])}.")]
    assert (mine["mode"].isin(["", MODE])).all()
    if chapter in THESIS_CLAIMS:
        assert (mine["verdict"] != "not-run").any()
    else:                                  # beyond the thesis: controls only, no verdicts
        assert mine.empty
        data = json.loads((root / "claims" / f"{BOOK[chapter].stem}.json").read_text())
        assert data.get("controls")


def test_the_committed_notebooks_have_no_outputs_and_match_their_source():
    import jupytext

    for py in BOOK.values():
        ipynb = py.with_suffix(".ipynb")
        assert ipynb.exists(), f"{ipynb.name} missing: run jupytext --sync {py}"
        nb = json.loads(ipynb.read_text())
        assert not any(c.get("outputs") for c in nb["cells"] if c["cell_type"] == "code")
        paired = [c.source for c in jupytext.read(ipynb).cells]
        assert paired == [c.source for c in jupytext.read(py).cells], (
            f"{ipynb.name} is out of sync with {py.name}: run jupytext --sync {py}")


def test_committed_ledger_is_a_full_run():
    path = PROJECT / "figures" / "claims.csv"
    if not path.exists():
        pytest.skip("no full run committed yet")
    ledger = pd.read_csv(path, dtype=str, keep_default_na=False)
    ran = ledger[ledger["verdict"] != "not-run"]
    assert (ran["mode"] == "full").all()


def test_runner_refuses_unknown_chapters_and_modes(capsys):
    from replica.book.reproduce import main

    with pytest.raises(SystemExit):
        main(["quick", "ch99"])
    assert "unknown chapter(s) ['ch99']" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["fast"])
    assert "unknown chapter(s) ['fast']" in capsys.readouterr().err


def test_full_runs_refuse_a_dirty_tree(capsys, monkeypatch):
    import replica.book.figures
    from replica.book.reproduce import main

    monkeypatch.setattr(replica.book.figures, "_git_commit", lambda: "abc123+dirty")
    with pytest.raises(SystemExit):
        main(["full", "ch03"])
    assert "one clean commit" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["full", "ch03", "--ledger-only"])
    assert "--ledger-only takes no chapters" in capsys.readouterr().err
