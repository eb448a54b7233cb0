"""The seed loops of chapters 3 and 4 as Dask tasks (replica.experiments.map_tasks): the same
results as the serial loop, in order, on one worker or two."""

import functools

import pandas as pd
import pytest

from replica.experiments import ch3, ch4, map_tasks


def _square(x):
    return x * x


def _fails_on_three(x):
    if x == 3:
        raise ValueError("three")
    return x


def test_results_come_back_in_order_on_two_workers():
    assert map_tasks(_square, range(7), workers=2, progress=False) == [x * x for x in range(7)]
    assert map_tasks(_square, [], workers=2, progress=False) == []


def test_chapter_runs_are_the_same_serially_and_on_two_workers():
    """The Table 3.1 runs and the Table 4.15 maps of two seeds: identical numbers."""
    sc = ch3.scale("smoke")
    jobs = [("hard", 2, s, sc, False) for s in (0, 1)]
    serial = map_tasks(ch3._two_class_job, jobs, workers=1, progress=False)
    parallel = map_tasks(ch3._two_class_job, jobs, workers=2, progress=False)
    pd.testing.assert_frame_equal(pd.DataFrame([r for o in serial for r in o]),
                                  pd.DataFrame([r for o in parallel for r in o]))
    from replica.tasks.qualitative import sensor as qs
    jobs = [(s, qs.ForceSensor(), 30) for s in (0, 1)]
    a = map_tasks(ch4._table_4_15_seed, jobs, workers=1, progress=False)
    b = map_tasks(ch4._table_4_15_seed, jobs, workers=2, progress=False)
    for (_, conf_a, acc_a), (_, conf_b, acc_b) in zip(a, b):
        pd.testing.assert_frame_equal(conf_a, conf_b)
        assert acc_a == acc_b


def test_a_failing_run_is_named():
    with pytest.raises(RuntimeError, match="the run for 3 failed") as err:
        map_tasks(_fails_on_three, range(5), workers=2, desc="demo", progress=False)
    assert isinstance(err.value.__cause__, ValueError)
    with pytest.raises(ValueError, match="three"):            # serially: the error itself
        map_tasks(_fails_on_three, range(5), workers=1, progress=False)


def test_bad_worker_counts_are_refused(monkeypatch):
    with pytest.raises(ValueError, match="workers must be a positive integer"):
        map_tasks(_square, [1], workers=0, progress=False)
    monkeypatch.setenv("REPLICA_WORKERS", "two")
    with pytest.raises(ValueError, match=r"\$REPLICA_WORKERS must be a positive integer"):
        map_tasks(_square, [1], progress=False)
    monkeypatch.setenv("REPLICA_WORKERS", "1")
    assert map_tasks(functools.partial(pow, 2), [3], progress=False) == [8]
