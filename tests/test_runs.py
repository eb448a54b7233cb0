"""The cache of a run under way kept in ``runs/`` (runs/README.md): whole, so that a run
resumes from it, and named in its README."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from replica.agent.runner import latest_checkpoint
from replica.experiments import cache, graph

RUNS = Path(__file__).resolve().parents[1] / "runs"
CACHE = RUNS / "cache"

pytestmark = pytest.mark.skipif(not CACHE.is_dir(), reason="no run is kept in runs/")


def test_every_kept_file_is_whole():
    # the checkpoints' files have their manifest, a graph's log no hash
    sealed = [p for p in CACHE.rglob("*") if p.is_file() and p.suffix in cache.SEALED_SUFFIXES
              and not (p.parent.parent / "LATEST").is_file() and not graph.is_log(p)]
    assert sealed
    for p in sealed:
        assert cache.check(p), f"{p} does not match its hash"
    assert not [p for p in CACHE.rglob("*") if ".tmp" in p.name]
    for latest in CACHE.rglob("LATEST"):
        assert latest_checkpoint(latest.parent) is not None
        assert len(list(latest.parent.glob("ckpt-*"))) == 1, f"{latest.parent}: stale checkpoints"


def test_the_readme_names_the_key_of_every_kept_cache():
    readme = (RUNS / "README.md").read_text()
    for folder in CACHE.glob("ch5/*/*"):
        assert f"`{folder.name}`" in readme, f"runs/README.md does not name {folder.name}"
    assert re.search(r"^## Copied \d{4}-\d\d-\d\d \d\d:\d\d UTC$", readme, re.M)
