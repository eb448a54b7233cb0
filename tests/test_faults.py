"""Damaged state: a chapter 5 run killed with SIGKILL at random moments resumes from its cache
to the same outputs, byte for byte, as a run never interrupted."""

from __future__ import annotations

import filecmp
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

RUN = ("from replica.experiments import ch5; "
       "ch5.run_all('smoke', 0, workers=1, progress=False)")


def _run(cache: Path, kill_after: float | None = None) -> float:
    """Run chapter 5's smoke graph into ``cache`` in a fresh process; with ``kill_after``,
    SIGKILL its process group after that many seconds. Returns the wall time."""
    env = {**os.environ, "REPLICA_CACHE_DIR": str(cache)}
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-c", RUN], env=env, start_new_session=True)
    if kill_after is None:
        assert p.wait(timeout=900) == 0
    else:
        try:
            p.wait(timeout=kill_after)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    return time.perf_counter() - t0


def _outputs(cache: Path) -> set[Path]:
    # the run log (wall times) is not an output
    return {f.relative_to(cache) for f in cache.rglob("*")
            if f.is_file() and not f.name.startswith("run_all_s")}


@pytest.mark.skipif(not hasattr(os, "killpg"), reason="needs POSIX process groups")
def test_a_killed_chapter_5_run_resumes_to_the_same_bytes(tmp_path):
    whole = _run(tmp_path / "whole")
    rng = random.Random(20261224)
    killed = tmp_path / "killed"
    for _ in range(3):
        _run(killed, kill_after=rng.uniform(1.0, 0.8 * whole))
    _run(killed)
    a, b = _outputs(tmp_path / "whole"), _outputs(killed)
    assert a == b, (sorted(map(str, a - b))[:5], sorted(map(str, b - a))[:5])
    differ = sorted(str(f) for f in a if not filecmp.cmp(tmp_path / "whole" / f, killed / f,
                                                         shallow=False))
    assert not differ, differ
    assert not [f for f in b if ".tmp" in f.name]            # no half-written file left
