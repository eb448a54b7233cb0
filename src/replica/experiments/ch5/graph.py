"""Chapter 5's runs as one task graph (Dask): the maps, the learning runs, the retraining and the
evaluation chunks, each a cached, resumable task, run on a local cluster, on a running scheduler
or in this process."""

from __future__ import annotations

import contextlib
import os
import time

import pandas as pd

from replica.experiments import scheduler_address
from replica.experiments.ch5.runs import (
    _TASK_CACHE_ROOT,
    _cache_root,
    _eval_chunk_task,
    _learning_task,
    _retrain_task,
    _som_data_task,
    _som_task,
    _source_hash,
    cache_dir,
    tasks,
)

__all__ = ["run_all", "critical_path"]


def _run_task(key, mode, seed):
    t0 = time.time()
    kind = key[0]
    if kind == "seed":
        _, wall = _run_task(tuple(key[2:]), mode, int(key[1]))
        return key, wall
    if kind == "som_data":
        _som_data_task(key[1], mode, seed)
    elif kind == "som":
        _som_task(key[1], mode, seed)
    elif kind == "learn":
        _learning_task(key[1], mode, seed)
    elif kind == "retrain":
        _retrain_task(mode, seed)
    elif kind == "eval":
        _eval_chunk_task(key[1], key[2], mode, seed)
    elif kind == "sweep":
        from replica.experiments.ch5.sweeps import _sweep_task
        _sweep_task(*key[1:], mode, seed)
    elif kind == "diag":
        from replica.experiments import ch5_diagnostics
        ch5_diagnostics.run_task(key, mode, seed)
    elif kind == "ch6":
        from replica.experiments import ch6
        ch6.run_task(key, mode, seed)
    else:
        raise ValueError(f"unknown task {key!r}")
    return key, time.time() - t0


def _task_name(key) -> str:
    """A task's name in :func:`run_all`'s table: its key joined by slashes."""
    return "/".join(map(str, key))


def _graph_task(key, mode, seed, where, *upstream):
    """One task of :func:`run_all`'s graph: :func:`_run_task` of ``key``, writing under the
    cache root of the process that started the run (``where``: that root and its source hash).
    ``upstream`` holds the results of the task's dependencies, passed only so that the
    scheduler runs those first; their results are read from the cache. A process whose package
    sources differ from the starter's refuses the task (its result would be filed under the
    other source hash)."""
    root, source = where
    here = _source_hash()
    if here != source:
        raise RuntimeError(f"this process's replica sources (hash {here}) differ from those "
                           f"of the process that started the run ({source}): start the "
                           "workers from the same checkout, and restart the Python session "
                           "that calls run_all after editing the package")
    token = _TASK_CACHE_ROOT.set(root)
    try:
        return _run_task(key, mode, seed)
    finally:
        _TASK_CACHE_ROOT.reset(token)


def _task_graph(mode: str, seed: int, only=None) -> dict:
    """The tasks :func:`run_all` computes, each after its dependencies:
    ``key -> (dependencies, priority)``.

    ``only`` keeps the given tasks (keys of :func:`tasks`, or their names as in run_all's
    table, ``"som/cylinder"``) and every task they depend on. The priority is the longest
    chain of work a task starts, in simulated seconds (its cost plus that of the longest chain
    of tasks waiting on it; higher goes first), so that a cheap task that unlocks a long one
    goes first."""
    todo = {k: (tuple(d), c) for k, d, c in tasks(mode, seed)}
    if only is not None:
        if isinstance(only, str | bytes):
            raise TypeError(f"only must be an iterable of task keys or names, got the string "
                            f"{only!r}")
        names = {_task_name(k): k for k in todo}
        wanted = []
        for item in only:
            k = names.get(item) if isinstance(item, str) else item
            if not isinstance(k, tuple) or k not in todo:
                raise ValueError(f"unknown task {item!r} in only; tasks are keys of "
                                 f"tasks({mode!r}, {seed}) such as ('som', 'cylinder') or "
                                 f"their names such as 'som/cylinder'")
            wanted.append(k)
        keep: set = set()
        while wanted:
            k = wanted.pop()
            if k not in keep:
                keep.add(k)
                wanted.extend(todo[k][0])
        todo = {k: v for k, v in todo.items() if k in keep}
    missing = {d for deps, _ in todo.values() for d in deps} - set(todo)
    if missing:
        raise RuntimeError(f"tasks depend on unknown tasks: {sorted(missing)}")
    after = {k: [j for j, (d, _) in todo.items() if k in d] for k in todo}
    rank: dict = {}

    def chain(k):
        if k not in rank:
            rank[k] = todo[k][1] + max((chain(j) for j in after[k]), default=0.0)
        return rank[k]

    order: list = []

    def visit(k):
        if k not in order:
            for d in todo[k][0]:
                visit(d)
            order.append(k)

    for k in todo:
        chain(k)
        visit(k)
    return {k: (todo[k][0], rank[k]) for k in order}


def critical_path(mode: str = "full", seed: int = 0) -> pd.DataFrame:
    """The longest chain of :func:`run_all`'s graph: the tasks one after another that bound the
    run however many workers it has, each with its estimated cost (simulated seconds, failed
    trials at their timeout, as the graph's priorities) and the chain's total so far.

    At a cell's speed of ``x`` times real time on one core, ``total.iloc[-1] / x`` seconds is
    the shortest a run can take."""
    graph = _task_graph(mode, seed)
    after = {k: [j for j, (d, _) in graph.items() if k in d] for k in graph}
    roots = [k for k, (d, _) in graph.items() if not d]
    k = max(roots, key=lambda r: graph[r][1])
    rows = []
    while k is not None:
        # a task's rank is its cost plus the longest chain waiting on it
        nxt = max(after[k], key=lambda j: graph[j][1], default=None)
        rest = graph[nxt][1] if nxt is not None else 0.0
        rows.append({"task": _task_name(k), "cost_s": graph[k][1] - rest})
        k = nxt
    out = pd.DataFrame(rows)
    out["total_s"] = out["cost_s"].cumsum()
    return out


def run_all(mode: str, seed: int = 0, workers: int = 2, progress: bool = True,
            scheduler: str | None = None, only=None) -> pd.DataFrame:
    """Compute every cached result of the chapter as a Dask task graph.

    One task per key of :func:`tasks`, after its dependencies, with the priority of the longest
    chain of work it starts (so that a cheap task that unlocks a long one goes first). A task
    reads its inputs from the cache and writes its result there (the cache is the source of
    truth; the graph only orders the work), and a finished one is read, not recomputed, so an
    interrupted run resumes where it stopped.

    Where the tasks run:

    * ``scheduler=None`` (the default) and no ``$REPLICA_SCHEDULER``: on a
      ``distributed.LocalCluster`` of ``workers`` processes with one thread each, started and
      closed here; ``workers=1`` runs them in this process with Dask's synchronous scheduler.
      (With worker processes, a script that calls this needs the
      ``if __name__ == "__main__":`` guard.)
    * ``scheduler="synchronous"``: in this process.
    * ``scheduler="tcp://host:8786"`` (or ``$REPLICA_SCHEDULER`` when ``scheduler`` is None):
      on the workers of that running cluster, which is left running; ``workers`` is not used.
      The workers must run the same package sources (checked: the source hash keys the
      cache) and see this process's cache directory at the same path (a shared filesystem,
      ``$REPLICA_CACHE_DIR``): every task writes under the cache of the process that started
      the run.

    With a cluster, its dashboard address is logged (logger ``replica.experiments``, level
    INFO). ``only`` (task keys of :func:`tasks` or their names as in the table, e.g.
    ``["som/cylinder"]``) computes those tasks and what they depend on instead of every
    task.

    Returns a table of the tasks run (``task``, ``wall_s``, ``finished_s`` from the start),
    also written as ``run_all_s<seed>.csv`` beside the cache (the run's log, not a result).
    A failing task stops the run: the tasks not yet done are cancelled and a RuntimeError
    names the task that failed."""
    graph = _task_graph(mode, seed, only)
    table = _execute(graph, mode, seed, workers, progress, scheduler, f"ch5 {mode}")
    path = cache_dir(mode) / f"run_all_s{seed}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(path, index=False)
    return table


def _execute(graph, mode, seed, workers, progress, scheduler, desc) -> pd.DataFrame:
    """Run a task graph (``key -> (dependencies, priority)``) as :func:`run_all` does: on a
    LocalCluster of ``workers``, in this process, or on the cluster at ``scheduler``; the
    table of tasks run with their wall times."""
    if isinstance(workers, bool) or not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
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
    # the starter's cache, fixed before any worker starts: every task writes under it, and
    # only processes with the same package sources (the same source hash) may run one
    where = (str(_cache_root()), _source_hash())
    from dask.base import tokenize

    token = tokenize(mode, seed, where)[:8]
    names = {k: f"{_task_name(k)}-{token}" for k in graph}
    rows: list = []
    t0 = time.time()
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(graph), desc=desc)

    def finish(key, wall):
        rows.append({"task": _task_name(key), "wall_s": wall, "finished_s": time.time() - t0})
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(rows[-1]["task"])

    try:
        if scheduler == "synchronous" or (scheduler is None and workers == 1):
            _run_synchronous(graph, names, (mode, seed, where), finish)
        else:
            _run_on_cluster(graph, names, (mode, seed, where), finish, scheduler, workers,
                            desc)
    finally:
        if bar is not None:
            bar.close()
    return pd.DataFrame(rows, columns=["task", "wall_s", "finished_s"])


def _run_synchronous(graph, names, args, finish) -> None:
    """:func:`run_all`'s graph in this process, with Dask's synchronous scheduler."""
    import dask
    from dask.callbacks import Callback

    nodes: dict = {}
    for k, (deps, _) in graph.items():
        nodes[k] = dask.delayed(_graph_task, pure=False)(
            k, *args, *(nodes[d] for d in deps), dask_key_name=names[k])
    task_of = {v: k for k, v in names.items()}
    running: list = []

    def pretask(key, dsk, state):
        running[:] = [key]

    def posttask(key, result, dsk, state, worker_id):
        finish(*result)

    try:
        with Callback(pretask=pretask, posttask=posttask):
            dask.compute(*nodes.values(), scheduler="synchronous", optimize_graph=False)
    except Exception as exc:
        failed = task_of.get(running[0]) if running else None
        if failed is None:
            raise
        raise RuntimeError(f"ch5 task {_task_name(failed)} failed: {exc!r}") from exc


def _run_on_cluster(graph, names, args, finish, address, workers, desc="ch5") -> None:
    """:func:`run_all`'s graph on a Dask cluster: a local one of ``workers`` processes
    (``address`` None; closed at the end, also after an error or an interruption) or the
    running one at ``address`` (left running; this run's tasks are cancelled if it stops)."""
    from distributed import Client, LocalCluster, as_completed

    with contextlib.ExitStack() as stack:
        if address is None:
            cluster = stack.enter_context(LocalCluster(n_workers=workers, threads_per_worker=1,
                                                       processes=True))
            client = stack.enter_context(Client(cluster))
        else:
            try:
                client = stack.enter_context(Client(address))
            except OSError as exc:
                raise OSError(f"no Dask scheduler answers at {address}: {exc}") from exc
        import logging
        logging.getLogger("replica.experiments").info("%s: Dask dashboard at %s", desc,
                                                      client.dashboard_link)
        _check_workers(client, args[2][1])
        futures: dict = {}
        for k, (deps, priority) in graph.items():
            futures[k] = client.submit(_graph_task, k, *args, *(futures[d] for d in deps),
                                       key=names[k], priority=priority, pure=False)
        task_of = {v: k for k, v in names.items()}
        try:
            for fut in as_completed(list(futures.values())):
                if fut.status == "finished":
                    finish(*fut.result())
                    continue
                failed = _failed_first(task_of[fut.key], graph, futures)
                try:
                    futures[failed].result()
                except Exception as exc:
                    raise RuntimeError(f"ch5 task {_task_name(failed)} failed: {exc!r}") from exc
                raise RuntimeError(f"ch5 task {_task_name(failed)} ended as "
                                   f"{futures[failed].status!r} on the cluster")
        except BaseException:
            client.cancel(list(futures.values()))
            raise


def _failed_first(key, graph, futures):
    """The task upstream of ``key`` (or ``key`` itself) whose failure failed ``key``."""
    for d in graph[key][0]:
        if futures[d].status == "error":
            return _failed_first(d, graph, futures)
    return key


def _check_workers(client, source: str) -> None:
    """A RuntimeError unless every worker of ``client`` can import replica and runs the same
    package sources as this process (source hash ``source``)."""
    try:
        found = client.run(_source_hash)
    except Exception as exc:
        raise RuntimeError(f"the Dask workers cannot run replica's code ({exc!r}); install "
                           "the project, from the same checkout, where they run") from exc
    odd = {w: h for w, h in found.items() if h != source}
    if odd:
        raise RuntimeError(f"Dask workers run other replica sources than this process "
                           f"(source hash {source}): {odd}; start them from the same checkout, "
                           "and restart this Python session after editing the package")
