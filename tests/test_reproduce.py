"""The runner: a notebook run replaces its results only when it succeeds, and the runner
checks its inputs before it starts."""

from __future__ import annotations

import json
import os

import pytest

from replica.book import reproduce

NOTEBOOK = '''# %% tags=["parameters"]
mode = "smoke"
seed = 0

# %%
import pandas as pd

import replica.book.figures

run = replica.book.figures.begin("{name}", mode=mode, seed=seed)
replica.book.figures.save(pd.DataFrame({{"value": [{value}]}}), "tab{chapter}.1")
if {fail}:
    raise RuntimeError("this notebook fails on purpose")
'''


@pytest.fixture
def project(tmp_path, monkeypatch):
    (tmp_path / "pyproject.toml").write_text('[project]\nname = "replica"\n')
    (tmp_path / "book").mkdir()
    monkeypatch.setenv("REPLICA_PROJECT_ROOT", str(tmp_path))
    return tmp_path


def _notebook(project, name, value, fail):
    path = project / "book" / f"{name}.py"
    path.write_text(NOTEBOOK.format(name=name, chapter=int(name[2:4]), value=value, fail=fail))
    return path


def test_a_failed_run_leaves_the_previous_results_untouched(project):
    good = _notebook(project, "ch08_demo", 1, False)
    out = reproduce.run_notebook(good, "smoke", 0, project)
    froot = project / "build" / "smoke" / "figures"
    assert (froot / "ch8" / "tab8.1.csv").read_text() == "value\n1\n"
    manifest = json.loads((froot / "MANIFEST.json").read_text())
    assert list(manifest) == ["ch8/tab8.1.csv"] and out.exists()
    before_nb = out.read_bytes()
    before = {p.relative_to(froot): p.read_bytes() for p in froot.rglob("*") if p.is_file()}

    bad = _notebook(project, "ch08_demo", 2, True)  # the same notebook, now failing
    with pytest.raises(RuntimeError, match="previous results and executed notebook are "
                                           "untouched, this run's partial output is in"):
        reproduce.run_notebook(bad, "smoke", 0, project)
    after = {p.relative_to(froot): p.read_bytes() for p in froot.rglob("*") if p.is_file()}
    assert after == before and out.read_bytes() == before_nb
    stage = reproduce.staging_dir("smoke", "ch08_demo", project)
    assert (stage / "figures" / "ch8" / "tab8.1.csv").read_text() == "value\n2\n"

    again = _notebook(project, "ch08_demo", 3, False)
    reproduce.run_notebook(again, "smoke", 0, project)
    assert (froot / "ch8" / "tab8.1.csv").read_text() == "value\n3\n"
    assert not stage.exists()


def test_promote_keeps_other_notebooks_entries(tmp_path):
    froot, staged = tmp_path / "figures", tmp_path / "stage"
    (froot / "ch3").mkdir(parents=True)
    (froot / "ch4").mkdir()
    (froot / "ch3" / "old.csv").write_text("old")
    (froot / "ch4" / "keep.csv").write_text("keep")
    (froot / "MANIFEST.json").write_text(json.dumps({
        "ch3/old.csv": {"notebook": "ch03_x"}, "ch4/keep.csv": {"notebook": "ch04_y"}}))
    (staged / "ch3").mkdir(parents=True)
    (staged / "ch3" / "new.csv").write_text("new")
    (staged / "MANIFEST.json").write_text(json.dumps({"ch3/new.csv": {"notebook": "ch03_x"}}))
    reproduce.promote(staged, froot, "ch03_x")
    assert sorted(p.name for p in (froot / "ch3").iterdir()) == ["new.csv"]
    assert (froot / "ch4" / "keep.csv").read_text() == "keep"
    assert json.loads((froot / "MANIFEST.json").read_text()) == {
        "ch3/new.csv": {"notebook": "ch03_x"}, "ch4/keep.csv": {"notebook": "ch04_y"}}


def test_the_runner_checks_its_arguments_first(project, capsys):
    with pytest.raises(SystemExit):
        reproduce.main(["smoke", "--seed", "-1"])
    assert "the seed must be a non-negative int, got -1" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        reproduce.main(["smoke", "--seed", "1.5"])
    assert "got '1.5'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        reproduce.main(["smoke", "ch99"])
    assert "unknown chapter" in capsys.readouterr().err


def test_a_missing_project_root_is_named(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("REPLICA_PROJECT_ROOT", str(tmp_path / "nowhere"))
    with pytest.raises(SystemExit):
        reproduce.main(["smoke"])
    assert "is not the replica project" in capsys.readouterr().err


def test_the_scheduler_address_reaches_the_notebooks_kernel(project, monkeypatch, capsys):
    with pytest.raises(SystemExit):
        reproduce.main(["smoke", "--scheduler", "node01:8786"])
    assert "tcp://host:port" in capsys.readouterr().err
    monkeypatch.delenv("REPLICA_SCHEDULER", raising=False)
    monkeypatch.setattr(reproduce, "finish_ledger", lambda mode, root=None: None)
    monkeypatch.setattr(reproduce, "summary_markdown", lambda ledger: "")
    _notebook(project, "ch08_demo", '__import__("os").environ["REPLICA_SCHEDULER"]', False)
    assert reproduce.main(["smoke", "ch08", "--scheduler", "tcp://node01:8786"]) == 0
    froot = project / "build" / "smoke" / "figures"
    assert (froot / "ch8" / "tab8.1.csv").read_text() == "value\ntcp://node01:8786\n"
    assert json.loads((froot / "RUN.json").read_text())["ch08_demo"]["scheduler"] == \
        "tcp://node01:8786"
    assert "REPLICA_SCHEDULER" not in os.environ


def test_notebook_kernels_are_asked_for_transport_encryption():
    from replica.book.reproduce import _encrypted_kernel_manager
    assert _encrypted_kernel_manager()().transport_encryption == "auto"
