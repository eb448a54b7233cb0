"""The book's runner (replica.experiments.graph) and the chapters' composition
(replica.experiments.chapters): any graph of tasks, a toy chapter plugged in by its own module."""

from __future__ import annotations

import json
import textwrap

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
    bar = graph._Progress(graph.plan(tasks), tasks, "toy", enabled=False)
    bar.update("som", "som/a")
    assert bar.text == "som 1/2; done som/a"           # the groups under way, then the task
    bar.update("som", "som/b")
    assert bar.text == "done som/b"
    bar.update("learning", "learn/a")
    assert bar.done == {"som": 2, "learning": 1}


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
