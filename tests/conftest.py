"""Shared fixtures: where the project's shared inputs (../shared beside the project) lie; the
longest test files first."""

import os
from pathlib import Path

import pytest

# before any test module imports mujoco: replica.tasks.zebra picks the offscreen OpenGL backend
# (MUJOCO_GL) when there is no display, and mujoco reads it once, at its first import
import replica.tasks.zebra  # noqa: F401

PROJECT = Path(__file__).resolve().parents[1]
SHARED = PROJECT.parent / "shared"


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """``../shared`` beside the project. Missing, its tests (the notebook runs among them) are
    skipped, except in CI (``CI=true``), where they fail: a green run there has run them."""
    if not SHARED.is_dir():
        message = (f"the shared inputs (the thesis text and the benchmark data) are not at "
                   f"{SHARED}; put them beside the project")
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(message + " (CI=true: their tests may not be skipped)")
        pytest.skip(message)
    return SHARED


@pytest.fixture(scope="session")
def sompak_ref(shared_dir) -> Path:
    path = shared_dir / "sompak-reference"
    if not path.is_dir():
        pytest.skip(f"SOM_PAK reference runs are not at {path}")
    return path


#: test files that take minutes, collected first: with the files spread over processes
#: (``nox -s tests``: pytest-xdist, ``--dist loadfile``) the longest then start at once
#: instead of ending the run alone
LONG_FILES = ("test_notebooks.py",)


def pytest_collection_modifyitems(config, items):
    items.sort(key=lambda item: item.path.name not in LONG_FILES)   # a stable sort
