"""The book's runner (replica.experiments.graph) and the chapters' composition
(replica.experiments.chapters): any graph of tasks, a toy chapter plugged in by its own module."""

from __future__ import annotations

import json
import textwrap
import time

import pandas as pd
import pytest

from replica.experiments import chapters, graph
from replica.experiments.graph import Task


def _write(path, text):
    """A toy task: append ``text`` to the file at ``path``, after reading nothing."""
    with open(path, "a") as f:
        f.write(text)


def _fail(message):
    raise ValueError(message)


def test_a_graph_runs_each_task_after_its_dependencies(tmp_path):
    out = tmp_path / "order.txt"
    tasks = {("c",): Task(_write, (str(out), "c"), deps=(("a",), ("b",))),
             ("a",): Task(_write, (str(out), "a"), cost=5.0),
             ("b",): Task(_write, (str(out), "b"), deps=(("a",),))}
    table = graph.run(tasks, workers=1, progress=False, log=tmp_path / "log.csv")
    assert out.read_text() == "abc"
    assert list(table.task) == ["a", "b", "c"]
    assert list(table.columns) == ["task", "group", "wall_s", "finished_s"]
    assert table.wall_s.ge(0).all() and table.finished_s.is_monotonic_increasing
    assert pd.read_csv(tmp_path / "log.csv").task.tolist() == ["a", "b", "c"]


def test_the_log_keeps_each_task_as_it_finishes_and_the_runs_that_resume_add_to_it(tmp_path):
    out, log = tmp_path / "order.txt", tmp_path / "log.csv"
    tasks = {("a",): Task(_write, (str(out), "a")),
             ("b",): Task(_write, (str(out), "b"), deps=(("a",),)),
             ("c",): Task(_fail, ("c fails",), deps=(("b",),))}
    with pytest.raises(RuntimeError, match="task c failed"):
        graph.run(tasks, workers=1, progress=False, log=log)
    first = graph.read_log(log)
    assert first.task.tolist() == ["a", "b"] and first.run.nunique() == 1  # kept when c failed
    assert list(first.columns) == list(graph.LOG_COLUMNS)
    assert graph.is_log(log) and not graph.is_log(out) and not graph.is_log(tmp_path / "x.csv")
    time.sleep(1.1)  # the runs are told apart by their start, to the second
    tasks[("c",)] = Task(_write, (str(out), "c"), deps=(("b",),))
    graph.run(tasks, workers=1, progress=False, log=log)
    both = graph.read_log(log)
    assert both.task.tolist() == ["a", "b", "a", "b", "c"] and both.run.nunique() == 2
    # a line cut short by a kill is left out, and the next run's lines stand on their own
    log.write_text(log.read_text() + "2026-12-25T00:00:00Z,x,")
    graph.run({("d",): Task(_write, (str(out), "d"))}, workers=1, progress=False, log=log)
    assert graph.read_log(log).task.tolist() == ["a", "b", "a", "b", "c", "d"]


def test_a_log_of_the_earlier_layout_is_read_and_added_to(tmp_path):
    log = tmp_path / "log.csv"
    log.write_text("task,group,wall_s,finished_s\nold,g,1.5,2.0\n")
    assert graph.read_log(log).to_dict("records") == [
        {"run": "", "task": "old", "group": "g", "wall_s": 1.5, "finished_s": 2.0}]
    graph.run({("new",): Task(print, ("x",))}, workers=1, progress=False, log=log)
    table = graph.read_log(log)
    assert table.task.tolist() == ["old", "new"] and table.run.iloc[1].endswith("Z")
    assert table.run.iloc[0] == ""
    with pytest.raises(FileNotFoundError, match="no run log"):
        graph.read_log(tmp_path / "absent.csv")


def test_the_plan_ranks_by_the_longest_chain_of_work_and_only_pulls_in_dependencies():
    tasks = {"data": Task(print, cost=1.0), "map": Task(print, deps=("data",), cost=1.0),
             "learn": Task(print, deps=("map",), cost=100.0), "eval": Task(print, cost=50.0)}
    planned = graph.plan(tasks)
    prio = {k: p for k, (_, p) in planned.items()}
    assert prio == {"data": 102.0, "map": 101.0, "learn": 100.0, "eval": 50.0}
    assert list(graph.plan(tasks, only=["learn"])) == ["data", "map", "learn"]
    path = graph.critical_path(tasks)
    assert list(path.task) == ["data", "map", "learn"]
    assert path.cost_s.tolist() == [1.0, 1.0, 100.0] and path.total_s.iloc[-1] == 102.0


def test_bad_graphs_and_tasks_fail_clearly():
    with pytest.raises(ValueError, match="not in the graph: \\['b'\\]"):
        graph.plan({"a": Task(print, deps=("b",))})
    with pytest.raises(ValueError, match="cycle through"):
        graph.plan({"a": Task(print, deps=("b",)), "b": Task(print, deps=("a",))})
    with pytest.raises(TypeError, match="is a tuple, not a Task"):
        graph.plan({"a": (print, ())})
    with pytest.raises(TypeError, match="mapping of keys to Task"):
        graph.plan([Task(print)])
    with pytest.raises(ValueError, match="unknown task 'x' in only"):
        graph.plan({"a": Task(print)}, only=["x"])
    with pytest.raises(TypeError, match="only must be an iterable"):
        graph.plan({"a": Task(print)}, only="a")
    with pytest.raises(TypeError, match="Task.fn must be callable"):
        Task("print")
    with pytest.raises(TypeError, match="Task.args must be a tuple"):
        Task(print, ["a"])
    with pytest.raises(TypeError, match="Task.deps must be a tuple"):
        Task(print, deps="a")
    with pytest.raises(TypeError, match="hashable"):
        Task(print, deps=(["a"],))
    for cost in (-1.0, float("nan"), float("inf"), True, "1"):
        with pytest.raises(ValueError, match="Task.cost must be a finite number >= 0"):
            Task(print, cost=cost)
    with pytest.raises(ValueError, match="workers must be a positive integer, got 0"):
        graph.run({"a": Task(print)}, workers=0)
    with pytest.raises(ValueError, match="scheduler must be"):
        graph.run({"a": Task(print)}, scheduler="node01:8786")


def test_a_failing_task_is_named_and_stops_the_run(tmp_path):
    out = tmp_path / "done.txt"
    tasks = {("bad", 1): Task(_fail, ("broken input",)),
             ("after",): Task(_write, (str(out), "x"), deps=(("bad", 1),))}
    with pytest.raises(RuntimeError, match="task bad/1 failed: ValueError\\('broken input'\\)"):
        graph.run(tasks, workers=1, progress=False)
    assert not out.exists()


def test_progress_counts_tasks_per_group(capsys):
    tasks = {("som", p): Task(print, (p,)) for p in ("a", "b")}
    tasks[("learn", "a")] = Task(print, ("learn",), deps=(("som", "a"),), group="learning")
    graph.run(tasks, workers=1, progress=True, desc="toy")
    err = capsys.readouterr().err
    assert "toy" in err and "3/3" in err and "task/s" in err and "done " in err
    tasks[("learn", "a")] = Task(print, ("learn",), deps=(("som", "a"),), group="learning",
                                 cost=6.0)
    bar = graph._Progress(graph.plan(tasks), tasks, "toy", enabled=False)
    bar.update("som", "som/a", 1.0)
    # the share of the work by cost, the groups under way, then the task
    assert bar.text == "work 12%; som 1/2; done som/a"
    bar.update("som", "som/b", 1.0)
    assert bar.text == "work 25%; done som/b"
    bar.update("learning", "learn/a", 6.0)
    assert bar.done == {"som": 2, "learning": 1} and bar.text == "work 100%; done learn/a"


TOY = '''
"""A toy chapter: one task that writes a number."""
from replica.experiments.graph import Task


def compute(path, mode, seed):
    with open(path, "w") as f:
        f.write(f"{mode} {seed}")


def tasks(mode, seed=0):
    return {("toy", "number"): Task(compute, (PATH, mode, seed))}
'''


def test_a_toy_chapter_plugs_in_through_its_own_module(tmp_path, monkeypatch):
    result = tmp_path / "result.txt"
    toy = textwrap.dedent(TOY.replace("PATH", repr(str(result))))
    (tmp_path / "toy_chapter.py").write_text(toy)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setitem(chapters.CHAPTERS, "ch99", ("toy_chapter",))
    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path / "cache"))
    assert set(chapters.tasks("ch99", "smoke", 3)) == {("toy", "number")}
    table = chapters.run(["ch99"], "smoke", 3, workers=1, progress=False)
    assert table.task.tolist() == ["toy/number"] and result.read_text() == "smoke 3"
    assert list((tmp_path / "cache").rglob("run_ch99_s3.csv"))
    assert chapters.log_path("ch99", "smoke", 3).name == "run_ch99_s3.csv"
    record = chapters.run_record(["ch99"], "smoke", 3)
    assert record["tasks"] == 1 and record["runs"] == 1 and record["computed_h"] >= 0
    assert record["first"] == record["last"] and record["first"].endswith("Z")
    assert chapters.run_record(["ch99"], "smoke", 4) is None  # no log of that seed
    from replica._project import numeric_platform
    from replica.experiments import cache, ch5
    stamp = ch5.cache_dir("smoke") / cache.KERNELS_FILE          # the run stamped its cache
    assert json.loads(stamp.read_text()) == numeric_platform()
    with pytest.raises(ValueError, match="no task graph for chapter\\(s\\) \\['ch98'\\]"):
        chapters.tasks(["ch98"], "smoke")


def test_the_book_composes_chapters_5_and_6_into_one_graph():
    both = chapters.tasks(["ch05", "ch06"], "smoke")
    ch5 = chapters.tasks("ch05", "smoke")
    ch6 = chapters.tasks("ch06", "smoke")
    assert set(both) == set(ch5) | set(ch6)
    shared = set(ch5) & set(ch6)          # the maps and learning runs chapter 6 reads: once
    assert ("learn", "square") in shared and all(ch5[k] == ch6[k] for k in shared)
    assert {k[0] for k in ch5} >= {"som_data", "som", "learn", "eval", "retrain", "diag", "seed"}
    assert json.dumps(sorted(graph.task_name(k) for k in both))   # every key has a name


#: every dispatch target above NumPy's x86-64 baseline, off: the baseline kernels
_BASELINE_ONLY = "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"


def _kernels_under(disabled: str | None) -> dict:
    """:func:`numeric_platform` of a fresh interpreter with ``$NPY_DISABLE_CPU_FEATURES``."""
    import os
    import subprocess
    import sys
    env = {k: v for k, v in os.environ.items() if k != "NPY_DISABLE_CPU_FEATURES"}
    if disabled:
        env["NPY_DISABLE_CPU_FEATURES"] = disabled
    out = subprocess.run([sys.executable, "-c", "import json; from replica._project import "
                          "numeric_platform as n; print(json.dumps(n()))"],
                         env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def test_the_kernels_record_names_numpy_and_follows_the_disabled_instruction_sets():
    import numpy as np

    from replica._project import numeric_platform
    here = numeric_platform()
    assert here["numpy"] == np.__version__ and len(here["key"]) == 8
    assert numeric_platform() == here                 # the same process, the same kernels
    fresh = _kernels_under(None)
    assert fresh == here                              # the same environment, the same kernels
    if here["simd"] == "baseline(X86_V2)" or "X86" not in here["simd"]:
        pytest.skip(f"this machine's NumPy runs no kernel above its baseline ({here['simd']})")
    baseline = _kernels_under(_BASELINE_ONLY)
    assert baseline["simd"] == "baseline(X86_V2)" and baseline["key"] != here["key"]


def test_the_runner_refuses_workers_on_other_numpy_kernels():
    from replica._project import numeric_platform
    here = numeric_platform()
    graph._check_kernels({"tcp://a:1": here, "tcp://b:1": dict(here)})   # the same: runs
    other = {"numpy": here["numpy"], "simd": "baseline(X86_V2)", "key": "00000000"}
    with pytest.raises(RuntimeError, match=r"1 of 2 Dask workers run other NumPy kernels.*"
                                           r"tcp://b:1: baseline\(X86_V2\) \(kernels 00000000"
                                           r".*NPY_DISABLE_CPU_FEATURES"):
        graph._check_kernels({"tcp://a:1": here, "tcp://b:1": other})


def test_the_runner_uses_workers_on_other_kernels_when_allowed(monkeypatch):
    from replica._project import OtherKernelsWarning, numeric_platform
    other = {"numpy": "0", "simd": "baseline(X86_V2)", "key": "00000000"}
    monkeypatch.setenv("REPLICA_ALLOW_OTHER_KERNELS", "1")
    with pytest.warns(OtherKernelsWarning, match="1 of 2 Dask workers.*tcp://b:1: 00000000"):
        graph._check_kernels({"tcp://a:1": numeric_platform(), "tcp://b:1": other})


def test_a_cluster_whose_worker_runs_other_kernels_runs_no_task(tmp_path):
    import os
    dask = pytest.importorskip("dask")
    from distributed import LocalCluster

    from replica._project import numeric_platform
    simd = numeric_platform()["simd"]
    if simd == "baseline(X86_V2)" or "X86" not in simd:
        pytest.skip(f"this machine's NumPy runs no x86 kernel above its baseline ({simd})")
    out = tmp_path / "ran.txt"
    before = os.environ.get("NPY_DISABLE_CPU_FEATURES")
    try:
        with dask.config.set({"distributed.nanny.pre-spawn-environ.NPY_DISABLE_CPU_FEATURES":
                              _BASELINE_ONLY}), \
                LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                             dashboard_address=":0") as cluster:
            with pytest.raises(RuntimeError, match="run other NumPy kernels than this process"):
                graph.run({"a": Task(_write, (str(out), "a"))},
                          scheduler=cluster.scheduler_address, progress=False)
    finally:
        # the nanny leaves its pre-spawn environment in this process's os.environ, where the
        # clusters of later tests would inherit it
        if before is None:
            os.environ.pop("NPY_DISABLE_CPU_FEATURES", None)
        else:
            os.environ["NPY_DISABLE_CPU_FEATURES"] = before
    assert not out.exists()


def test_a_run_kept_in_the_repository_is_pointed_to_until_this_cache_has_its_own(
        tmp_path, monkeypatch):
    from replica.experiments import ch5

    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path / "cache"))
    kept = tmp_path / "kept"
    assert chapters.kept_run("smoke", root=kept) is None                 # nothing kept
    (kept / "ch5" / "smoke" / ch5._source_hash()).mkdir(parents=True)
    assert chapters.kept_run("smoke", root=kept) == kept
    assert chapters.kept_run("quick", root=kept) is None                 # kept of another mode
    ch5.cache_dir("smoke").mkdir(parents=True)
    assert chapters.kept_run("smoke", root=kept) is None                 # this cache has its own
