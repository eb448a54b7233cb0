"""One runner for the book's task graphs: it builds and runs any set of tasks, in this
process, on a local Dask cluster or on a running scheduler, and knows nothing about chapters.

A chapter declares its work as ``tasks(mode, seed) -> {key: Task}`` in its own module
(:mod:`replica.experiments.chapters` lists the chapters that do); a :class:`Task` is a call
``fn(*args)`` that computes one cached result, the keys of the tasks it reads, and a rough cost
that schedules the longest chains first. The cache is the source of truth: a task reads its
inputs from it and writes its result there, and a finished task finds its result and returns
at once, so a run that was interrupted resumes where it stopped. :func:`run` returns the table
of tasks run and can keep a log of them as CSV, one line per task as it finishes, that the
runs resuming one graph add to (:func:`read_log` reads it back).

Example, a toy graph run in this process::

    >>> from replica.experiments.graph import Task, run
    >>> graph = {("a",): Task(print, ("a",)), ("b",): Task(print, ("b",), deps=(("a",),))}
    >>> list(run(graph, workers=1, progress=False).task)
    a
    b
    ['a', 'b']
"""

from __future__ import annotations

import contextlib
import csv
import io
import logging
import math
import os
import time
import warnings
from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import pandas as pd

from replica._project import OtherKernelsWarning, numeric_platform, other_kernels_allowed
from replica.experiments import scheduler_address

__all__ = ["Task", "task_name", "subgraph", "plan", "critical_path", "run", "is_log",
           "read_log", "LOG_COLUMNS"]

#: the columns of a run's log file: when the run that did the task started (UTC), the task,
#: its group, its wall time on its worker (s) and when it finished, from that run's start (s)
LOG_COLUMNS = ("run", "task", "group", "wall_s", "finished_s")


@dataclass(frozen=True)
class Task:
    """One computation of a graph: ``fn(*args)``, run after the tasks whose keys are in
    ``deps``.

    ``fn`` must be importable by name (a module-level function) so that a worker process can
    run it; what it returns is not kept (it writes its result to a cache). ``cost`` is a rough
    estimate of its work in any unit shared by the graph (the chapters use simulated seconds);
    the runner starts first the task that unlocks the longest chain of work. ``group`` names
    the kind of task in the progress bar's counts (default: the key's first item)."""

    fn: Callable
    args: tuple = ()
    deps: tuple = ()
    cost: float = 1.0
    group: str | None = None

    def __post_init__(self):
        if not callable(self.fn):
            raise TypeError(f"Task.fn must be callable, got {self.fn!r}")
        for name in ("args", "deps"):
            if not isinstance(getattr(self, name), tuple):
                raise TypeError(f"Task.{name} must be a tuple, got "
                                f"{type(getattr(self, name)).__name__} {getattr(self, name)!r}")
        for d in self.deps:
            try:
                hash(d)
            except TypeError:
                raise TypeError(f"Task.deps must hold task keys (hashable), got {d!r}") from None
        if (isinstance(self.cost, bool) or not isinstance(self.cost, int | float)
                or not math.isfinite(self.cost) or self.cost < 0):
            raise ValueError(f"Task.cost must be a finite number >= 0, got {self.cost!r}")
        if self.group is not None and not isinstance(self.group, str):
            raise TypeError(f"Task.group must be a string or None, got {self.group!r}")


def task_name(key) -> str:
    """A task's name in the run's table and progress bar: its key's items joined by slashes
    (``("som", "cylinder")`` -> ``"som/cylinder"``)."""
    return "/".join(map(str, key)) if isinstance(key, tuple) else str(key)


def _group(key, task: Task) -> str:
    if task.group is not None:
        return task.group
    return str(key[0]) if isinstance(key, tuple) and key else str(key)


def _check_tasks(tasks) -> dict:
    if not isinstance(tasks, Mapping):
        raise TypeError(f"tasks must be a mapping of keys to Task, got {type(tasks).__name__}")
    for k, t in tasks.items():
        if not isinstance(t, Task):
            raise TypeError(f"the task {task_name(k)!r} is a {type(t).__name__}, not a Task")
    missing = {d for t in tasks.values() for d in t.deps} - set(tasks)
    if missing:
        raise ValueError(f"tasks depend on tasks that are not in the graph: "
                         f"{sorted(map(task_name, missing))}")
    return dict(tasks)


def subgraph(tasks: Mapping, only=None) -> dict:
    """The tasks of ``only`` (keys, or names as :func:`task_name` writes them, such as
    ``"som/cylinder"``) and every task they depend on, as a graph of its own (all of
    ``tasks`` when ``only`` is None), checked: every value a :class:`Task`, every dependency
    in the graph."""
    todo = _check_tasks(tasks)
    if only is not None:
        if isinstance(only, str | bytes):
            raise TypeError(f"only must be an iterable of task keys or names, got the string "
                            f"{only!r}")
        names = {task_name(k): k for k in todo}
        wanted = []
        for item in only:
            k = names.get(item) if isinstance(item, str) else item
            try:
                known = k in todo
            except TypeError:
                known = False
            if not known:
                some = ", ".join(repr(n) for n in list(names)[:3])
                raise ValueError(f"unknown task {item!r} in only; the graph's tasks are named "
                                 f"like {some}")
            wanted.append(k)
        keep: set = set()
        while wanted:
            k = wanted.pop()
            if k not in keep:
                keep.add(k)
                wanted.extend(todo[k].deps)
        todo = {k: v for k, v in todo.items() if k in keep}
    return todo


def plan(tasks: Mapping, only=None) -> dict:
    """The order and priorities of a run of ``tasks``: ``{key: (deps, priority)}``, every task
    after its dependencies.

    ``only`` keeps the given tasks (keys, or names as :func:`task_name` writes them, such as
    ``"som/cylinder"``) and every task they depend on. A task's priority is its cost plus
    that of the longest chain of tasks waiting on it (higher goes first), so that a cheap
    task that unlocks a long chain goes first. A cycle is a ValueError naming a task on it."""
    todo = subgraph(tasks, only)
    after: dict = {k: [] for k in todo}
    for k, t in todo.items():
        for d in t.deps:
            after[d].append(k)
    rank: dict = {}
    order: list = []
    state: dict = {}

    def visit(k):                       # depth first, in the graph's own order
        stack = [(k, iter(todo[k].deps))]
        state[k] = "open"
        while stack:
            node, deps = stack[-1]
            for d in deps:
                if state.get(d) == "open":
                    raise ValueError(f"the task graph has a cycle through {task_name(d)!r}")
                if d not in state:
                    state[d] = "open"
                    stack.append((d, iter(todo[d].deps)))
                    break
            else:
                stack.pop()
                state[node] = "done"
                order.append(node)

    for k in todo:
        if k not in state:
            visit(k)
    for k in reversed(order):           # every task waiting on k comes later in order
        rank[k] = float(todo[k].cost) + max((rank[j] for j in after[k]), default=0.0)
    return {k: (todo[k].deps, rank[k]) for k in order}


def critical_path(tasks: Mapping, only=None) -> pd.DataFrame:
    """The longest chain of a run of ``tasks``: the tasks one after another that bound the run
    however many workers it has, each with its cost (``cost_s``, in the tasks' unit) and the
    chain's total so far (``total_s``)."""
    graph = plan(tasks, only)
    if not graph:
        return pd.DataFrame(columns=["task", "cost_s", "total_s"])
    after: dict = {k: [] for k in graph}
    for k, (deps, _) in graph.items():
        for d in deps:
            after[d].append(k)
    roots = [k for k, (d, _) in graph.items() if not d]
    k = max(roots, key=lambda r: graph[r][1])
    rows = []
    while k is not None:
        nxt = max(after[k], key=lambda j: graph[j][1], default=None)
        rest = graph[nxt][1] if nxt is not None else 0.0
        rows.append({"task": task_name(k), "cost_s": graph[k][1] - rest})
        k = nxt
    out = pd.DataFrame(rows)
    out["total_s"] = out["cost_s"].cumsum()
    return out


def _call(fn, args, *upstream) -> float:
    """A task's work in a worker: ``fn(*args)``; its wall time. ``upstream`` holds the results
    of the task's dependencies, passed only so that the scheduler runs those first."""
    t0 = time.time()
    fn(*args)
    return time.time() - t0


class _Progress:
    """The run's progress: one bar over the tasks, with the share of the work done (by the
    tasks' costs: one learning run weighs as much as hundreds of small tasks), the counts done
    per group and the task that finished last."""

    def __init__(self, graph, tasks, desc, enabled):
        self.total = Counter(_group(k, tasks[k]) for k in graph)
        self.done: Counter = Counter()
        self.work = sum(tasks[k].cost for k in graph)
        self.work_done = 0.0
        self.text = ""
        self.bar = None
        if enabled:
            from tqdm.auto import tqdm
            self.bar = tqdm(total=len(graph), desc=desc, unit="task")

    def update(self, group, name, cost):
        self.done[group] += 1
        self.work_done += cost
        # the share of the work, the groups under way with their counts, the task just done
        share = f"work {100 * self.work_done / self.work:.0f}%" if self.work > 0 else ""
        counts = ", ".join(f"{g} {self.done[g]}/{n}" for g, n in self.total.items()
                           if 0 < self.done[g] < n)
        self.text = "; ".join(t for t in (share, counts, f"done {name}") if t)
        if self.bar is not None:
            self.bar.set_postfix_str(self.text, refresh=False)
            self.bar.update(1)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def run(tasks: Mapping, *, only=None, workers: int = 2, scheduler: str | None = None,
        progress: bool = True, desc: str = "tasks", check: Callable | None = None,
        log: str | os.PathLike | None = None) -> pd.DataFrame:
    """Run a graph of tasks (``{key: Task}``), each after its dependencies, the longest chain
    first (:func:`plan`; ``only`` runs some tasks and what they depend on).

    Where the tasks run:

    * ``scheduler=None`` (the default) and no ``$REPLICA_SCHEDULER``: on a
      ``distributed.LocalCluster`` of ``workers`` processes with one thread each, started and
      closed here; ``workers=1`` runs them in this process with Dask's synchronous scheduler.
      (With worker processes, a script that calls this needs the
      ``if __name__ == "__main__":`` guard.)
    * ``scheduler="synchronous"``: in this process.
    * ``scheduler="tcp://host:8786"`` (or ``$REPLICA_SCHEDULER`` when ``scheduler`` is None):
      on the workers of that running cluster, which is left running; ``workers`` is not used.

    ``check``, a module-level function, runs on every worker before any task (``client.run``);
    an error it raises stops the run before it starts (the chapters check that the workers
    run the same package sources). A cluster's workers must also run the NumPy kernels this
    process runs (:func:`replica._project.numeric_platform`), or the run stops before it
    starts, naming them (``$REPLICA_ALLOW_OTHER_KERNELS=1``: a warning instead). With a
    cluster, its dashboard address is logged (logger ``replica.experiments``, level INFO). A
    progress bar (``desc``) counts the tasks done, per group, and names the last one.

    Returns the table of tasks run (``task``, ``group``, ``wall_s``, ``finished_s`` from the
    start). ``log``: a CSV file that each task is added to as it finishes (:data:`LOG_COLUMNS`,
    ``run`` the UTC time this call started), so that an interrupted run keeps the record of
    what it did and the runs that resume a graph add up (:func:`read_log`); the log of the
    machine, not a result. A failing task stops the run: the tasks not yet done are cancelled
    and a RuntimeError names the task that failed."""
    graph = plan(tasks, only)
    if isinstance(workers, bool) or not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    if check is not None and not callable(check):
        raise TypeError(f"check must be callable or None, got {check!r}")
    origin = "scheduler"
    if scheduler is None and os.environ.get("REPLICA_SCHEDULER"):
        scheduler, origin = os.environ["REPLICA_SCHEDULER"], "$REPLICA_SCHEDULER"
    if scheduler is not None and scheduler != "synchronous":
        try:
            scheduler = scheduler_address(scheduler)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"{origin} must be None (a local cluster), 'synchronous' or a "
                            f"scheduler address such as 'tcp://node01:8786', got "
                            f"{scheduler!r}") from None
    from dask.base import tokenize

    token = tokenize(sorted((task_name(k), tasks[k].fn.__module__,
                             tasks[k].fn.__qualname__, repr(tasks[k].args)) for k in graph))[:8]
    names = {k: f"{task_name(k)}-{token}" for k in graph}
    rows: list = []
    t0 = time.time()
    started = datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    log_path = Path(log) if log is not None else None
    if log_path is not None:
        log_path.parent.mkdir(parents=True, exist_ok=True)
    bar = _Progress(graph, tasks, desc, progress)

    def finish(key, wall):
        group = _group(key, tasks[key])
        row = {"task": task_name(key), "group": group, "wall_s": wall,
               "finished_s": time.time() - t0}
        rows.append(row)
        if log_path is not None:
            _append_log(log_path, {"run": started, **row})
        bar.update(group, task_name(key), tasks[key].cost)

    try:
        if scheduler == "synchronous" or (scheduler is None and workers == 1):
            _run_synchronous(graph, tasks, names, finish)
        else:
            _run_on_cluster(graph, tasks, names, finish, scheduler, workers, desc, check)
    finally:
        bar.close()
    return pd.DataFrame(rows, columns=["task", "group", "wall_s", "finished_s"])


def _append_log(path: Path, row: dict) -> None:
    """One line of a run's log, written in one call (with the header when the file is new). A
    log of an earlier layout is rewritten in this one first, and a line a kill cut short is
    ended, so that the new line stands on its own."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=LOG_COLUMNS, lineterminator="\n")
    size = path.stat().st_size if path.is_file() else 0
    if not size:
        writer.writeheader()
    else:  # the header and the last byte only, not the whole log at every task
        with open(path, "rb") as fh:
            header = fh.readline().decode().rstrip("\n")
            fh.seek(size - 1)
            ended = fh.read(1) == b"\n"
        if header != ",".join(LOG_COLUMNS):
            read_log(path).to_csv(path, index=False, float_format="%.3f")
        elif not ended:
            buf.write("\n")
    writer.writerow({k: (f"{v:.3f}" if isinstance(v, float) else v) for k, v in row.items()})
    with open(path, "a") as f:
        f.write(buf.getvalue())


def is_log(path: str | os.PathLike) -> bool:
    """Whether ``path`` is the log of a graph's runs (:func:`run`'s ``log``; it has no hash:
    it grows as the tasks finish)."""
    path = Path(path)
    if path.suffix != ".csv" or not path.is_file():
        return False
    with open(path) as fh:
        return fh.readline().rstrip("\n") == ",".join(LOG_COLUMNS)


def read_log(path: str | os.PathLike) -> pd.DataFrame:
    """The log of the runs of a graph (:func:`run`'s ``log``): one row per task done, the
    runs that resumed it one after the other (:data:`LOG_COLUMNS`). A last line cut short by
    a kill is left out; a file in the layout of earlier versions (one run, no ``run``
    column) reads with an empty ``run``."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no run log at {path}")
    table = pd.read_csv(path, on_bad_lines="skip")
    if "run" not in table:
        table.insert(0, "run", "")
    table["run"] = table["run"].fillna("").astype(str)
    table = table.dropna(subset=["wall_s", "finished_s"])
    return table.loc[:, list(LOG_COLUMNS)].reset_index(drop=True)


def _run_synchronous(graph, tasks, names, finish) -> None:
    """The graph in this process, with Dask's synchronous scheduler."""
    import dask
    from dask.callbacks import Callback

    nodes: dict = {}
    for k, (deps, _) in graph.items():
        t = tasks[k]
        nodes[k] = dask.delayed(_call, pure=False)(t.fn, t.args, *(nodes[d] for d in deps),
                                                   dask_key_name=names[k])
    task_of = {v: k for k, v in names.items()}
    running: list = []

    def pretask(key, dsk, state):
        running[:] = [key]

    def posttask(key, result, dsk, state, worker_id):
        finish(task_of[key], result)

    try:
        with Callback(pretask=pretask, posttask=posttask):
            dask.compute(*nodes.values(), scheduler="synchronous", optimize_graph=False)
    except Exception as exc:
        failed = task_of.get(running[0]) if running else None
        if failed is None:
            raise
        raise RuntimeError(f"task {task_name(failed)} failed: {exc!r}") from exc


def _run_on_cluster(graph, tasks, names, finish, address, workers, desc, check) -> None:
    """The graph on a Dask cluster: a local one of ``workers`` processes (``address`` None;
    closed at the end, also after an error or an interruption) or the running one at
    ``address`` (left running; this run's tasks are cancelled if it stops)."""
    from distributed import Client, LocalCluster, as_completed

    with contextlib.ExitStack() as stack:
        if address is None:
            cluster = stack.enter_context(LocalCluster(n_workers=workers, threads_per_worker=1,
                                                       processes=True, dashboard_address=":0"))
            client = stack.enter_context(Client(cluster))
        else:
            try:
                client = stack.enter_context(Client(address))
            except OSError as exc:
                raise OSError(f"no Dask scheduler answers at {address}: {exc}") from exc
        logging.getLogger("replica.experiments").info("%s: Dask dashboard at %s", desc,
                                                      client.dashboard_link)
        _check_kernels(client.run(numeric_platform))
        if check is not None:
            try:
                client.run(check)
            except Exception as exc:
                raise RuntimeError(f"the Dask workers fail the graph's check "
                                   f"{getattr(check, '__name__', check)!r}: {exc}") from exc
        futures: dict = {}
        for k, (deps, priority) in graph.items():
            t = tasks[k]
            futures[k] = client.submit(_call, t.fn, t.args, *(futures[d] for d in deps),
                                       key=names[k], priority=priority, pure=False)
        task_of = {v: k for k, v in names.items()}
        try:
            for fut in as_completed(list(futures.values())):
                if fut.status == "finished":
                    finish(task_of[fut.key], fut.result())
                    continue
                failed = _failed_first(task_of[fut.key], graph, futures)
                try:
                    futures[failed].result()
                except Exception as exc:
                    raise RuntimeError(f"task {task_name(failed)} failed: {exc!r}") from exc
                raise RuntimeError(f"task {task_name(failed)} ended as "
                                   f"{futures[failed].status!r} on the cluster")
        except BaseException:
            client.cancel(list(futures.values()))
            raise


def _check_kernels(by_worker: dict) -> None:
    """A RuntimeError unless every worker runs the NumPy kernels this process runs
    (:func:`replica._project.numeric_platform`): on other kernels the same task can give
    other numbers, so a graph spread over both would depend on where its tasks ran."""
    here = numeric_platform()
    other = {w: k for w, k in by_worker.items() if k["key"] != here["key"]}
    if other and other_kernels_allowed():
        warnings.warn(f"{len(other)} of {len(by_worker)} Dask workers run other NumPy kernels "
                      f"than this process ({here['key']}): "
                      + ", ".join(f"{w}: {k['key']}" for w, k in sorted(other.items()))
                      + "; used as $REPLICA_ALLOW_OTHER_KERNELS allows", OtherKernelsWarning,
                      stacklevel=2)
    elif other:
        listed = "; ".join(f"{w}: {k['simd']} (kernels {k['key']}, numpy {k['numpy']})"
                           for w, k in sorted(other.items()))
        raise RuntimeError(
            f"{len(other)} of {len(by_worker)} Dask workers run other NumPy kernels than this "
            f"process ({here['simd']}, kernels {here['key']}, numpy {here['numpy']}): "
            f"{listed}. The same task gives other numbers there; start every worker on "
            "machines with the same instruction sets, or give them all and this process the "
            "same $NPY_DISABLE_CPU_FEATURES (for example 'X86_V4 AVX512_ICL AVX512_SPR' for "
            "AVX2 kernels everywhere), or set $REPLICA_ALLOW_OTHER_KERNELS=1 to use them anyway")


def _failed_first(key, graph, futures):
    """The task upstream of ``key`` (or ``key`` itself) whose failure failed ``key``."""
    for d in graph[key][0]:
        if futures[d].status == "error":
            return _failed_first(d, graph, futures)
    return key
