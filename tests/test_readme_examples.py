"""The README's examples run as printed."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def readme_example(heading: str) -> str:
    """The first ``python`` code block under the README section ``heading``."""
    text = README.read_text()
    start = text.index(f"## {heading}\n")
    end = text.find("\n## ", start + 1)
    section = text[start:end if end >= 0 else None]
    match = re.search(r"```python\n(.*?)```", section, re.S)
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
