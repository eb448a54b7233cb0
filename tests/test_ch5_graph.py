"""Chapter 5's tasks as a Dask graph (ch5.run_all): the same results wherever they run."""

from __future__ import annotations

import time

import numpy as np
import pandas as pd
import pytest

from replica.agent import QLearner
from replica.experiments import ch5, graph, scheduler_address

# a few cheap smoke tasks: the chain som_data -> som -> learning run of the square, and a
# random-controller evaluation chunk that depends on nothing
SMOKE_TASKS = [("learn", "square"), ("eval", "cyl_random_long", 0)]
SMOKE_NAMES = {"som_data/square", "som/square", "learn/square", "eval/cyl_random_long/0"}


def _outputs(root) -> dict:
    """Every file under a cache root by relative path, with its bytes; the run log left out."""
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and not p.name.startswith("run_all_s")}


@pytest.fixture(scope="module")
def one_worker_cluster():
    """A running cluster of one worker process, reached by address like a remote one."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster:
        yield cluster


def test_only_pulls_in_the_dependencies_and_ranks_by_the_chain_of_work():
    planned = graph.plan(ch5.tasks("smoke", 0), SMOKE_TASKS)
    assert {graph.task_name(k) for k in planned} == SMOKE_NAMES
    order = list(planned)
    for k, (deps, _) in planned.items():  # every task after its dependencies
        assert all(order.index(d) < order.index(k) for d in deps)
    prio = {graph.task_name(k): p for k, (_, p) in planned.items()}
    # the SOM data starts the longest chain; the cheap SOM unlocks the learning run
    assert prio["som_data/square"] > prio["som/square"] > prio["learn/square"]
    assert prio["som/square"] > prio["eval/cyl_random_long/0"]
    assert set(graph.plan(ch5.tasks("smoke", 0), ["som/square"])) == {("som_data", "square"),
                                                                      ("som", "square")}
    assert len(graph.plan(ch5.tasks("smoke", 0))) == len(ch5.tasks("smoke", 0))


def test_results_do_not_depend_on_the_scheduler(tmp_path, monkeypatch, one_worker_cluster):
    runs = {}
    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path / "serial"))
    table = ch5.run_all("smoke", 0, workers=1, progress=False, only=SMOKE_TASKS)
    assert set(table.task) == SMOKE_NAMES and list(table.columns) == ["task", "group", "wall_s",
                                                                      "finished_s"]
    runs["serial"] = _outputs(tmp_path / "serial")

    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path / "one"))
    address = one_worker_cluster.scheduler_address
    table = ch5.run_all("smoke", 0, progress=False, only=SMOKE_TASKS, scheduler=address)
    assert set(table.task) == SMOKE_NAMES
    runs["one worker"] = _outputs(tmp_path / "one")
    assert len(one_worker_cluster.scheduler_info["workers"]) == 1  # left running

    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path / "two"))
    table = ch5.run_all("smoke", 0, workers=2, progress=False, only=SMOKE_TASKS)
    assert set(table.task) == SMOKE_NAMES
    runs["two workers"] = _outputs(tmp_path / "two")
    assert len(list((tmp_path / "two").glob("ch5/smoke/*/run_all_s0.csv"))) == 1

    serial = runs.pop("serial")
    assert any(name.endswith(".npz") for name in serial) and len(serial) > 5
    for where, files in runs.items():
        assert sorted(files) == sorted(serial), where
        differ = [name for name in serial if files[name] != serial[name]]
        assert not differ, f"{where}: {differ}"

    # a second run reads everything from the cache
    again = ch5.run_all("smoke", 0, workers=1, progress=False, only=SMOKE_TASKS)
    assert set(again.task) == SMOKE_NAMES and _outputs(tmp_path / "two") == serial


def _broken_som_data(root, peg="triangle"):
    """A SOM data file in the cache under ``root`` that is whole (its hash recorded) but holds
    no array: the SOM task that reads it fails."""
    from replica.experiments import cache

    folder = root / "ch5" / "smoke" / ch5._source_hash()
    folder.mkdir(parents=True)
    sc = ch5.scale("smoke")
    (folder / f"som_data_{peg}_{ch5._som_data_tag(sc, peg)}_s0.npy").write_bytes(b"damaged")
    assert len(cache.seal(folder)) == 1


def test_a_failing_task_is_named(tmp_path, monkeypatch):
    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path))
    _broken_som_data(tmp_path)
    with pytest.raises(RuntimeError, match="task som/triangle failed") as err:
        ch5.run_all("smoke", 0, workers=1, progress=False, only=["learn/triangle"])
    assert isinstance(err.value.__cause__, ValueError)
    assert not list(tmp_path.rglob("learn_triangle_*"))


def test_a_failing_task_on_a_cluster_is_named_and_the_cluster_kept(tmp_path, monkeypatch,
                                                                   one_worker_cluster):
    from distributed import Client

    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path))
    _broken_som_data(tmp_path)
    address = one_worker_cluster.scheduler_address
    with pytest.raises(RuntimeError, match="task som/triangle failed"):
        ch5.run_all("smoke", 0, scheduler=address, progress=False,
                    only=[("learn", "triangle"), ("eval", "cyl_random_long", 0)])
    assert not list(tmp_path.rglob("learn_triangle_*"))
    with Client(address) as client:  # the cluster still runs, and lets go of the run's tasks
        assert client.submit(np.add, 1, 2).result() == 3
        left = None
        for _ in range(50):
            left = client.run_on_scheduler(
                lambda dask_scheduler: [str(k) for k in dask_scheduler.tasks if "/" in str(k)])
            if not left:
                break
            time.sleep(0.2)
        assert left == []


def test_workers_with_other_sources_are_refused(tmp_path):
    ch5.require_sources(ch5._source_hash())           # this process: the same sources
    with pytest.raises(RuntimeError, match="other replica sources.*0123456789"):
        ch5.require_sources("0123456789")
    task = ch5.cache_task(ch5.runs._som_data_task, ("square", "smoke", 0),
                          where=(str(tmp_path), "0123456789"))
    with pytest.raises(RuntimeError, match="sources .* differ"):
        task.fn(*task.args)
    assert not list(tmp_path.iterdir())


def test_bad_arguments_fail_clearly(monkeypatch):
    with pytest.raises(ValueError, match="workers must be a positive integer, got 0"):
        ch5.run_all("smoke", workers=0)
    with pytest.raises(ValueError, match="workers"):
        ch5.run_all("smoke", workers=True)
    with pytest.raises(ValueError, match=r"scheduler must be .*tcp://node01:8786.*'node01:8786'"):
        ch5.run_all("smoke", scheduler="node01:8786")
    with pytest.raises(TypeError, match="scheduler must be"):
        ch5.run_all("smoke", scheduler=8786)
    monkeypatch.setenv("REPLICA_SCHEDULER", "http://node01:8786")
    with pytest.raises(ValueError, match=r"\$REPLICA_SCHEDULER must be"):
        ch5.run_all("smoke")
    monkeypatch.delenv("REPLICA_SCHEDULER")
    with pytest.raises(ValueError, match="unknown task 'som/hexagon'"):
        ch5.run_all("smoke", only=["som/hexagon"])
    with pytest.raises(TypeError, match="only must be an iterable"):
        ch5.run_all("smoke", only="som/square")


@pytest.mark.parametrize("address", ["tcp://node01:8786", "tls://10.0.0.7:8786",
                                     "tcp://[::1]:8786", " tcp://node01.cluster:1234 "])
def test_scheduler_addresses(address):
    assert scheduler_address(address) == address.strip()


@pytest.mark.parametrize("address", ["node01:8786", "tcp://node01", "http://node01:8786",
                                     "tcp://node01:0", "tcp://node01:99999", "tcp://:8786",
                                     "tcp://node 01:8786", ""])
def test_bad_scheduler_addresses(address):
    with pytest.raises(ValueError, match="tcp://host:port"):
        scheduler_address(address)


def test_a_sweep_at_the_chapters_setting_is_the_chapters_run(tmp_path, monkeypatch):
    """sweep() runs each (value, seed) on the chapter's random stream: at the chapter's own
    value the log is the chapter's learning run, trial for trial; another value is another
    run from the same starts."""
    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path))
    sc = ch5.scale("smoke")
    base = ch5.learning_run("square", "smoke", 0, progress=False).log
    t_min = QLearner(2, 2).t_min
    table = ch5.sweep("square", "t_min", [t_min, 5.0], seeds=[0], mode="smoke", block=1,
                      workers=1, progress=False)
    assert list(table.columns) == ["param", "value", "seed", "first_trial", "last_trial",
                                   "success"]
    assert len(table) == 2 * sc.sq_trials
    same, _ = ch5._sweep_task("square", "t_min", t_min, sc.sq_trials, "smoke", 0)
    pd.testing.assert_frame_equal(same, base)
    other, _ = ch5._sweep_task("square", "t_min", 5.0, sc.sq_trials, "smoke", 0)
    pd.testing.assert_frame_equal(other[["start_dx", "start_dy", "start_yaw"]],
                                  base[["start_dx", "start_dy", "start_yaw"]])
    assert not other["temperature"].equals(base["temperature"])


def test_sweep_refuses_what_it_cannot_vary():
    with pytest.raises(ValueError, match="param must be one of"):
        ch5.sweep("square", "gamma", [0.9], mode="smoke", progress=False)
    with pytest.raises(ValueError, match="unknown peg"):
        ch5.sweep("hexagon", "t_min", [1.0], mode="smoke", progress=False)
    with pytest.raises(ValueError, match="values must not be empty"):
        ch5.sweep("square", "t_min", [], mode="smoke", progress=False)
    with pytest.raises(ValueError, match="t_min"):
        ch5.sweep("square", "t_min", [-1.0], mode="smoke", progress=False)
    with pytest.raises(ValueError, match="no rotations"):
        ch5.sweep("cylinder", "step_angle_deg", [2.0], mode="smoke", progress=False)


def test_the_cache_key_ignores_docstrings_and_comments_but_not_code(tmp_path):
    base = '"""Module."""\n\ndef f(x):\n    """Twice x."""\n    return 2 * x  # doubled\n'
    variants = {
        "same": base,
        "docs": '"""Another text."""\n\ndef f(x):\n    """Rewrapped,\n    longer."""\n'
                '    # a new comment\n    return 2 * x\n',
        "code": base.replace("2 * x", "3 * x"),
        "no_doc": base.replace('    """Twice x."""\n', ""),
    }
    keys = {}
    for name, text in variants.items():
        path = tmp_path / f"{name}.py"
        path.write_text(text)
        keys[name] = ch5._code_key(path)
    assert keys["same"] == keys["docs"] == keys["no_doc"]
    assert keys["code"] != keys["same"]
    xml = tmp_path / "model.xml"
    xml.write_text("<mujoco/>\n")
    assert ch5._code_key(xml) == b"<mujoco/>\n"
    (tmp_path / "broken.py").write_text("def f(:\n")
    with pytest.raises(SyntaxError):
        ch5._code_key(tmp_path / "broken.py")
    assert len(ch5._source_hash()) == 10


@pytest.mark.parametrize("mode", ["smoke", "full"])
def test_the_critical_path_is_the_longest_chain_of_dependent_tasks(mode):
    path = ch5.critical_path(mode)
    planned = graph.plan(ch5.tasks(mode, 0))
    names = {graph.task_name(k): k for k in planned}
    keys = [names[t] for t in path["task"]]
    assert not planned[keys[0]][0]                    # it starts at a task with no inputs
    for before, after in zip(keys, keys[1:]):
        assert before in planned[after][0]            # each task waits on the one before
    ends = [k for k in planned if not any(k in d for d, _ in planned.values())]
    assert keys[-1] in ends                           # and nothing waits on the last
    # its total is the highest priority in the graph: no chain is longer
    assert path["total_s"].iloc[-1] == pytest.approx(max(p for _, p in planned.values()))
    np.testing.assert_allclose(path["total_s"], np.cumsum(path["cost_s"]))
    if mode == "full":        # the square's map, its 8,000 learning trials, one evaluation
        assert list(path["task"][:3]) == ["som_data/square", "som/square", "learn/square"]


def test_the_cache_key_holds_while_code_moves_between_files(tmp_path):
    # two modules; then the same definitions moved across them, with other imports, another
    # order and __all__; then one renamed, and one changed
    def key(files: dict) -> str:
        folder = tmp_path / str(len(list(tmp_path.iterdir())))
        folder.mkdir()
        for name, text in files.items():
            (folder / name).write_text(text)
        return ch5._definitions_key(sorted(folder.iterdir()))

    f = "def f(x):\n    return 2 * x\n"
    g = "def g(x):\n    return f(x) + 1\n"
    k = "K = 3\n"
    before = key({"a.py": '"""A."""\nimport math\n' + f + k, "b.py": "from a import f\n" + g})
    moved = key({"a.py": '__all__ = ["K"]\n' + k, "b.py": "import math\n" + g + "\n" + f})
    split = key({"a.py": k, "b.py": g, "c.py": "from b import g\n" + f})
    assert before == moved == split
    assert key({"a.py": k + f.replace("def f", "def h"), "b.py": g}) != before
    assert key({"a.py": k + f.replace("2 * x", "2 * x + 0"), "b.py": g}) != before
    # a file that is not Python counts by its name and bytes
    assert key({"a.py": k + f + g, "m.xml": "<mujoco/>"}) != key({"a.py": k + f + g,
                                                                   "m.xml": "<mujoco />"})
