"""One function per thesis experiment, named after what it reproduces (``ch3.table_3_1``).

Each chapter module has a ``SCALES`` table, one entry per mode (smoke, quick, full), and a
``scale(mode)`` that picks it (:func:`pick_scale`). :func:`scheduler_address` checks the
address of a Dask scheduler the long runs may be sent to (:mod:`replica.experiments.graph`).
:func:`map_tasks` runs the independent runs of a seed loop (chapters 3 and 4) as Dask tasks,
on every core or a cluster, with the results of a serial loop.
"""

import atexit
import os
import re

from replica._project import MODES

_ADDRESS = re.compile(r"(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9][A-Za-z0-9._-]*):([0-9]{1,5})")


def pick_scale(scales: dict, mode: str):
    """The entry of ``scales`` for ``mode``; a ValueError naming the modes otherwise."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    return scales[mode]


def scheduler_address(address) -> str:
    """``address`` when it is a Dask scheduler address ``tcp://host:port`` (or ``tls://``;
    an IPv6 host in brackets); a ValueError saying the expected form otherwise (a TypeError
    for what is not a string)."""
    if not isinstance(address, str):
        raise TypeError(f"a scheduler address must be a string like 'tcp://host:8786', "
                         f"got {address!r}")
    m = _ADDRESS.fullmatch(address.strip())
    if m is None or not 0 < int(m.group(3)) < 65536:
        raise ValueError(f"a scheduler address has the form tcp://host:port (or tls://), "
                         f"e.g. 'tcp://node01:8786', got {address!r}")
    return address.strip()


# ---------------------------------------------------------------------------- seed loops
_CLIENT = None


def _workers(workers) -> int:
    if workers is None:
        env = os.environ.get("REPLICA_WORKERS")
        if env is not None:
            try:
                workers = int(env)
            except ValueError:
                raise ValueError(f"$REPLICA_WORKERS must be a positive integer, got "
                                 f"{env!r}") from None
        else:
            workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
                else (os.cpu_count() or 1)
    if isinstance(workers, bool) or not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    return workers


def _client(workers: int):
    """The Dask client the seed loops share: ``$REPLICA_SCHEDULER``'s cluster when set, else
    one LocalCluster of ``workers`` single-threaded processes per Python process, started on
    first use and closed at exit."""
    global _CLIENT
    from distributed import Client, LocalCluster
    address = os.environ.get("REPLICA_SCHEDULER")
    if address:
        return Client(scheduler_address(address), set_as_default=False), True
    if _CLIENT is None or len(_CLIENT.scheduler_info(n_workers=-1)["workers"]) != workers:
        if _CLIENT is not None:
            _close()
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
        _CLIENT = Client(cluster, set_as_default=False)
        atexit.register(_close)
    return _CLIENT, False


def _close():
    global _CLIENT
    if _CLIENT is not None:
        cluster = _CLIENT.cluster
        _CLIENT.close()
        if cluster is not None:
            cluster.close()
        _CLIENT = None


def map_tasks(fn, items, *, workers: int | None = None, desc: str | None = None,
              progress: bool = True) -> list:
    """``[fn(item) for item in items]``, each call a Dask task.

    The calls must be independent (each draws its random numbers from its own item, as the
    chapters' seed loops do); the results are those of the serial loop, in the order of
    ``items``. ``workers`` (default ``$REPLICA_WORKERS``, else the cores this process may use):
    one runs the loop here, serially; more run it on a LocalCluster of that many
    single-threaded worker processes, shared by every loop of this process; with
    ``$REPLICA_SCHEDULER`` (``tcp://host:port``) on that cluster's workers instead, which must
    import the same package. A progress bar (``desc``) counts finished calls; a failing call
    raises its error, naming the item.
    """
    items = list(items)
    n = _workers(workers)
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(items), desc=desc, leave=False)
    try:
        if n == 1 or len(items) <= 1:
            out = []
            for it in items:
                out.append(fn(it))
                if bar is not None:
                    bar.update(1)
            return out
        client, temporary = _client(n)
        try:
            return _gather(client, fn, items, desc, bar)
        finally:
            if temporary:
                client.close()
    finally:
        if bar is not None:
            bar.close()


def _gather(client, fn, items, desc, bar) -> list:
    from distributed import as_completed
    with client.as_current():
        futures = client.map(fn, items, pure=False)
        index = {f.key: k for k, f in enumerate(futures)}
        out = [None] * len(items)
        for fut in as_completed(futures):
            k = index[fut.key]
            if fut.status == "error":
                exc = fut.exception()
                for f in futures:
                    f.cancel()
                raise RuntimeError(f"{desc or getattr(fn, '__name__', 'task')}: the run for "
                                   f"{items[k]!r} failed") from exc
            out[k] = fut.result()
            if bar is not None:
                bar.update(1)
    return out
