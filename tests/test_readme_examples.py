"""The README's examples run as printed."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_example(heading: str, containing: str = "") -> str:
    """The first ``python`` code block under the README section ``heading`` (that holds the
    text ``containing``)."""
    text = README.read_text()
    start = text.index(f"## {heading}\n")
    end = text.find("\n## ", start + 1)
    section = text[start:end if end >= 0 else None]
    match = next((m for m in re.finditer(r"```python\n(.*?)```", section, re.S)
                  if containing in m.group(1)), None)
    if match is None:
        raise AssertionError(f"README section {heading!r} has no python example")
    return match.group(1)


def test_with_scikit_learn_example(capsys):
    namespace: dict = {}
    exec(compile(readme_example("With scikit-learn"), "README.md", "exec"), namespace)
    out = capsys.readouterr().out.splitlines()
    assert 0.6 < float(out[0]) < 0.8          # near the Bayes accuracy of 0.74
    assert out[1].startswith("{'multisomclassifier__xdim': ")
    assert namespace["search"].best_params_["multisomclassifier__xdim"] in (2, 4)
    assert out[2].endswith("(3, 24)")


def test_missing_section_says_so():
    with pytest.raises(ValueError):
        readme_example("No such section")


def test_sweep_example_runs_at_smoke_scale(tmp_path, monkeypatch):
    """The README's sweep, shrunk to the smoke mode (2 trials, 1 seed, in this process)."""
    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path))
    code = readme_example("Running on more cores or a cluster", "sweep")
    for full, small in (('mode="full"', 'mode="smoke"'), ("trials=2000", "trials=2"),
                        ("seeds=range(3)", "seeds=range(1)"), ("workers=2", "workers=1")):
        assert full in code
        code = code.replace(full, small)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    table = namespace["table"]
    assert sorted(table.value.unique()) == [0.5, 2.0, 5.0]
    assert set(table.columns) >= {"param", "value", "seed", "first_trial", "success"}


def test_chapters_example_runs_at_smoke_scale(tmp_path, monkeypatch):
    """The README's composed graph of chapters 5 and 6, in the smoke mode, in this process."""
    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path))
    code = readme_example("Running on more cores or a cluster", "chapters.run")
    for full, small in (('"quick"', '"smoke"'), ("workers=2", "workers=1")):
        assert full in code
        code = code.replace(full, small)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    table = namespace["table"]
    assert {"som/square", "learn/square", "diag/oracle/square", "ch6/grid/square"} <= set(
        table.task)
    assert (tmp_path / "ch5" / "smoke").is_dir()
