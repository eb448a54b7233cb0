"""The chapters that declare task graphs, and their composition into one graph.

Each module named in :data:`CHAPTERS` exposes ``tasks(mode, seed) -> {key: Task}`` (the
tasks of :mod:`replica.experiments.graph`), with the tasks of other chapters it reads taken
from their own public declaration. :func:`tasks` merges the declarations of the chapters asked
for into one graph and :func:`run` runs it, so that the book's reproduce runs chapters 5 and 6
as one graph, each task once, the longest chain first. Chapters 3 and 4 run their seed loops
inside their notebooks (:func:`replica.experiments.map_tasks`) and declare no graph.

To add a task to a chapter, edit only that chapter's ``tasks``; to add a chapter, give its
module a ``tasks(mode, seed)`` and name it here.
"""

from __future__ import annotations

import importlib

import pandas as pd

from replica._validation import check_seed
from replica.experiments import graph

__all__ = ["CHAPTERS", "tasks", "run", "critical_path", "log_path", "run_record",
           "kept_run"]

#: the book's chapters (as the notebooks are named, ``ch05``) and the modules that declare
#: their tasks
CHAPTERS = {
    "ch05": ("replica.experiments.ch5", "replica.experiments.ch5_diagnostics",
             "replica.experiments.ch5_cell"),
    "ch06": ("replica.experiments.ch6",),
}


def _chapters(chapters) -> list[str]:
    if isinstance(chapters, str):
        chapters = [chapters]
    chapters = list(chapters)
    bad = [c for c in chapters if c not in CHAPTERS]
    if bad:
        raise ValueError(f"no task graph for chapter(s) {bad}; the chapters with one are "
                         f"{sorted(CHAPTERS)}")
    return chapters


def tasks(chapters, mode: str, seed: int = 0) -> dict:
    """One graph of the tasks of ``chapters`` (a name such as ``"ch05"`` or a list of names)
    in ``mode``: the union of their modules' declarations. A key two declarations give
    different tasks is a ValueError (the same task read by two chapters is one task)."""
    out: dict = {}
    for ch in _chapters(chapters):
        for name in CHAPTERS[ch]:
            for key, task in importlib.import_module(name).tasks(mode, seed).items():
                if key in out and out[key] != task:
                    raise ValueError(f"{name} declares the task {graph.task_name(key)!r} "
                                     "differently from another chapter")
                out[key] = task
    return out


def critical_path(chapters, mode: str = "full", seed: int = 0) -> pd.DataFrame:
    """The longest chain of tasks of the run of ``chapters`` (:func:`graph.critical_path`)."""
    return graph.critical_path(tasks(chapters, mode, seed))


def run(chapters, mode: str, seed: int = 0, *, workers: int = 2, scheduler: str | None = None,
        progress: bool = True, only=None) -> pd.DataFrame:
    """Run the tasks of ``chapters`` as one graph with the book's runner
    (:func:`replica.experiments.graph.run`: a LocalCluster of ``workers`` processes, this
    process with ``workers=1``, or the cluster at ``scheduler``; progress per task). The
    workers must run the package sources and the NumPy kernels of this process, and the cache
    folder must have been computed on those kernels
    (:func:`replica.experiments.cache.stamp_kernels`: a new folder is stamped with them; all
    checked). Returns the table of tasks run, also written as ``run_<chapters>_s<seed>.csv``
    beside chapter 5's cache (the run's log, not a result)."""
    from replica.experiments import cache, ch5

    chosen = _chapters(chapters)
    graph_tasks = tasks(chosen, mode, seed)
    cache.stamp_kernels(ch5.cache_dir(mode))
    return ch5.run_tasks(graph_tasks, only=only, workers=workers, scheduler=scheduler,
                         progress=progress, desc=f"{'+'.join(chosen)} {mode}",
                         log=log_path(chosen, mode, seed))


def log_path(chapters, mode: str, seed: int = 0):
    """The log of the runs of the graph of ``chapters`` (:func:`graph.read_log`): beside
    chapter 5's cache, ``run_<chapters>_s<seed>.csv``; every run that resumes the graph adds
    the tasks it did."""
    from replica.experiments import ch5

    seed = check_seed(seed)
    return ch5.cache_dir(mode) / f"run_{'+'.join(_chapters(chapters))}_s{seed}.csv"


def run_record(chapters, mode: str, seed: int = 0) -> dict | None:
    """What the log of the graph of ``chapters`` says of the computing behind the cache
    (None: no log): ``tasks`` (the distinct tasks done), ``computed_h`` (their wall time on
    the workers, added up: core-hours, the workers having one thread each), ``runs`` (how
    many runs did some of them: an interrupted graph is resumed by the next) and ``first`` /
    ``last`` (when the first and the last of those runs started, UTC; empty for a log of the
    earlier layout). Only the task calls that finished count: the part of a task done before
    an interruption, which its resume does not repeat, is not in the log, so ``computed_h``
    is a lower bound."""
    path = log_path(chapters, mode, seed)
    if not path.is_file():
        return None
    log = graph.read_log(path)
    runs = sorted(r for r in log.run.unique() if r)
    return {"tasks": int(log.task.nunique()),
            "computed_h": round(float(log.wall_s.sum()) / 3600, 2),
            "runs": int(log.run.nunique()), "first": runs[0] if runs else "",
            "last": runs[-1] if runs else ""}


def kept_run(mode: str, root=None):
    """The cache of a run of this code under way kept in the repository (``runs/cache``, see
    ``runs/README.md``) when this machine's cache has none of its own yet: the folder to copy
    from (``python -m replica.experiments.cache copy runs/cache <cache root>``), else None."""
    from pathlib import Path

    from replica._project import project_root
    from replica.experiments import ch5

    here = ch5.cache_dir(mode)
    kept_root = Path(root) if root is not None else project_root() / "runs" / "cache"
    kept = kept_root / here.relative_to(ch5.runs._cache_root())
    return kept_root if kept.is_dir() and not here.is_dir() else None
