"""Regenerate the book: execute chapter notebooks with papermill, then build the claims ledger.

Usage (what ``nox -s reproduce -- [smoke|quick|full] [ch03 ...]`` calls)::

    python -m replica.book.reproduce [smoke|quick|full] [ch03 ch04 ch05] [--seed N]
                                [--scheduler tcp://host:8786]

The mode defaults to ``full`` and the chapters to every chapter notebook in ``book/``. The
notebooks' reviewed source is the jupytext percent file ``book/<name>.py``; it is converted in
memory, executed with the parameters ``mode`` and ``seed``, and the executed copy is written to
``build/book/<mode>/<name>.ipynb``. Full runs write ``figures/``, ``figures/claims.csv``,
``REPRODUCTION.md`` and the claims summary of ``README.md``; smoke and quick runs write the
same under ``build/<mode>/``. ``--ledger-only`` runs no notebook: it rebuilds the ledger,
``REPRODUCTION.md`` and the README summary from the values the last runs recorded (after a
change to the evidence tiers or to the report's layout, never to a result).
Chapters 5 and 6 declare their runs as one task graph
(:mod:`replica.experiments.chapters`); it runs first, with a progress bar per task, and their
notebooks then read its results from the cache. ``--scheduler tcp://host:8786`` sends that
graph to a running Dask cluster (the notebooks' kernel gets it as ``$REPLICA_SCHEDULER``);
without it the graph runs on a local cluster of two worker processes.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from replica._project import MODES, numeric_platform, project_root
from replica.book.claims import (
    build_ledger,
    summary_markdown,
    update_readme_summary,
    write_reproduction,
)
from replica.book.figures import figures_root, read_manifest, write_manifest
from replica.experiments import scheduler_address

__all__ = ["chapters", "run_notebook", "run_graph", "keep_notebook", "staging_dir", "promote",
           "log_run", "machine", "lock_difference", "main"]


def chapters(root: Path | None = None) -> dict[str, Path]:
    """``{"ch03": book/ch03_learning.py, ...}``: the chapter notebooks of the book."""
    root = root or project_root()
    out = {}
    for p in sorted((root / "book").glob("ch[0-9][0-9]_*.py")):
        out[p.name[:4]] = p
    return out


def run_notebook(source: Path, mode: str, seed: int = 0, root: Path | None = None,
                 scheduler: str | None = None) -> Path:
    """Execute one notebook source (``.py`` percent or ``.ipynb``); returns the executed copy.
    ``scheduler``: the address of a Dask scheduler, given to the kernel as
    ``$REPLICA_SCHEDULER`` (None: the kernel inherits this process's)."""
    try:
        import jupytext
        import papermill
    except ImportError as exc:  # the book tools are an extra
        raise ImportError("running the book needs the [book] extra: "
                          "pip install 'replica[book]' (papermill, jupytext, ipykernel)") from exc
    root = root or project_root()
    nb = jupytext.read(source)
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    out_dir = root / "build" / "book" / mode
    out_dir.mkdir(parents=True, exist_ok=True)
    src_ipynb = out_dir / f"{source.stem}.input.ipynb"
    jupytext.write(nb, src_ipynb)
    out = out_dir / f"{source.stem}.ipynb"
    stage = staging_dir(mode, source.stem, root)
    shutil.rmtree(stage, ignore_errors=True)
    stage.mkdir(parents=True)
    staged_nb = stage / out.name
    saved = {k: os.environ.get(k) for k in ("REPLICA_PROJECT_ROOT", "REPLICA_STAGING_DIR",
                                            "REPLICA_SCHEDULER")}
    os.environ["REPLICA_PROJECT_ROOT"] = str(root)
    os.environ["REPLICA_STAGING_DIR"] = str(stage / "figures")
    if scheduler is not None:
        os.environ["REPLICA_SCHEDULER"] = scheduler_address(scheduler)
    try:
        papermill.execute_notebook(str(src_ipynb), str(staged_nb), parameters={"mode": mode,
                                   "seed": seed}, cwd=str(root), kernel_name="python3",
                                   progress_bar={"desc": source.stem, "unit": "cell"},
                                   kernel_manager_class=_encrypted_kernel_manager())
    except BaseException as exc:
        raise RuntimeError(f"{source.name} failed in mode {mode}; the previous results and "
                           f"executed notebook are untouched, this run's partial output is in "
                           f"{stage}") from exc
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
        src_ipynb.unlink(missing_ok=True)
    promote(stage / "figures", figures_root(mode, root), source.stem)
    keep_notebook(staged_nb, figures_root(mode, root) / "notebooks" / out.name)
    os.replace(staged_nb, out)
    shutil.rmtree(stage, ignore_errors=True)
    return out


def _encrypted_kernel_manager():
    """A Jupyter kernel manager that asks the kernel for CurveZMQ encryption where it offers
    it (ipykernel 7.4 does): the kernel then starts without warning that it runs over TCP
    without encryption."""
    from jupyter_client import KernelManager
    from traitlets import default

    class EncryptedKernelManager(KernelManager):
        @default("transport_encryption")
        def _default_transport_encryption(self):
            return "auto"

    return EncryptedKernelManager


def keep_notebook(executed: Path, target: Path) -> Path:
    """Keep an executed notebook beside the figures it produced (``<figures root>/notebooks``;
    committed with ``figures/`` for full runs), the site's source, fit to be read where it is
    opened (GitHub, JupyterLab, nbconvert):

    - every figure that :func:`replica.book.figures.save` showed becomes a Markdown image link
      to its committed PNG by relative path (``../ch5/fig5.5.png``), so the PNG is not stored
      twice; :func:`replica.book.site.build_site` embeds it again;
    - stderr (warnings, progress bars) and widget outputs (live progress bars) are dropped;
    - papermill's record of the run's input and output paths (the build machine's) is
      dropped."""
    from replica.book.figures import ARTIFACT_KEY, reader_output, write_atomic
    target = Path(target)
    nb = json.loads(Path(executed).read_text())
    for cell in nb.get("cells", []):
        kept = []
        for out in cell.get("outputs", []):
            out = reader_output(out)
            if out is None:
                continue
            data = out.get("data", {})
            name = out.get("metadata", {}).get(ARTIFACT_KEY)
            if name and "image/png" in data:
                link = Path(os.path.relpath(target.parent.parent / name, target.parent))
                out["data"] = {"text/markdown": f"![{Path(name).stem}]({link.as_posix()})"}
            kept.append(out)
        if "outputs" in cell:
            cell["outputs"] = kept
    papermill = nb.get("metadata", {}).get("papermill", {})
    for key in ("input_path", "output_path", "cwd"):
        papermill.pop(key, None)
    target.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(target, json.dumps(nb, indent=1, ensure_ascii=False) + "\n")
    return target


def staging_dir(mode: str, notebook: str, root: Path | None = None) -> Path:
    """Where a run of ``notebook`` in ``mode`` writes until it has succeeded."""
    root = root or project_root()
    return root / "build" / "staging" / mode / notebook


def promote(staged: Path, froot: Path, notebook: str) -> None:
    """Replace ``notebook``'s results under ``froot`` by those of a successful staged run:
    its chapter folder, its claim records and its ``MANIFEST.json`` entries (other notebooks'
    entries stay)."""
    staged, froot = Path(staged), Path(froot)
    froot.mkdir(parents=True, exist_ok=True)
    entries = read_manifest(froot / "MANIFEST.json")
    new = read_manifest(staged / "MANIFEST.json")
    for chapter in sorted(p for p in staged.glob("ch[0-9]*") if p.is_dir()):
        target = froot / chapter.name
        old = froot / f".{chapter.name}.old"
        shutil.rmtree(old, ignore_errors=True)
        if target.exists():
            os.replace(target, old)
        shutil.move(str(chapter), str(target))
        shutil.rmtree(old, ignore_errors=True)
    records = staged / "claims" / f"{notebook}.json"
    if records.exists():
        (froot / "claims").mkdir(exist_ok=True)
        os.replace(records, froot / "claims" / records.name)
    kept = {k: v for k, v in entries.items() if v.get("notebook") != notebook}
    kept.update(new)
    write_manifest(froot / "MANIFEST.json", kept)


def lock_difference(lock: Path | None = None) -> dict | None:
    """The installed packages whose version differs from the lock (``constraints.txt`` at the
    project root, under which every nox session installs): ``{name: {"lock", "installed"}}``,
    empty when the environment is the lock's (local labels such as ``+cpu`` aside); None when
    there is no lock file. Packages of the lock that are not installed do not count."""
    from importlib import metadata

    lock = Path(lock) if lock is not None else project_root() / "constraints.txt"
    if not lock.is_file():
        return None
    out = {}
    for line in lock.read_text().splitlines():
        line = line.strip()
        if not line or line.startswith("#") or "==" not in line:
            continue
        name, version = line.split("==", 1)
        try:
            installed = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
        if installed.split("+")[0] != version:
            out[name] = {"lock": version, "installed": installed}
    return out


def machine() -> dict:
    """The machine a run ran on: CPU model, cores, memory (GiB), platform, and which of
    NumPy's kernels the run used (``numpy_simd``, ``numpy_kernels``:
    :func:`replica._project.numeric_platform`; the same seed gives the same numbers on the
    same kernels), and whether its packages were the lock's (``packages``: "the lock", or the
    installed versions of those that differ, :func:`lock_difference`)."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    except (ValueError, OSError, AttributeError):
        memory = float("nan")
    kernels = numeric_platform()
    off_lock = lock_difference()
    return {"cpu": cpu, "cores": os.cpu_count(), "memory_gib": round(memory, 1),
            "platform": platform.platform(), "numpy_simd": kernels["simd"],
            "numpy_kernels": kernels["key"],
            "packages": ("no lock" if off_lock is None else "the lock" if not off_lock
                         else {k: v["installed"] for k, v in off_lock.items()})}


def log_run(froot: Path, notebook: str, mode: str, seed: int, wall_s: float,
            scheduler: str | None = None, graph: dict | None = None) -> Path:
    """Add one notebook's run to ``RUN.json`` beside the figures: its wall time, when it
    finished, the commit and the machine (and the Dask scheduler its task graph went to, when
    one was given: the machine is then the one that ran the notebook; and ``graph``, what the
    log of its chapter's task graph says of the computing behind the cache it read,
    :func:`replica.experiments.chapters.run_record`). A log, not a result (it differs run to
    run); the report's run statement is built from it."""
    from replica.book.figures import _git_commit

    path = Path(froot) / "RUN.json"
    log = json.loads(path.read_text()) if path.exists() else {}
    log[notebook] = {"mode": mode, "seed": seed, "wall_s": round(wall_s, 1),
                     "finished": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
                     "commit": _git_commit(), "machine": machine()}
    if scheduler is not None:
        log[notebook]["scheduler"] = scheduler
    if graph is not None:
        log[notebook]["graph"] = graph
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(dict(sorted(log.items())), indent=1) + "\n")
    return path


def finish_ledger(mode: str, root: Path | None = None):
    """Build ``claims.csv`` and ``REPRODUCTION.md`` for the results of ``mode``."""
    root = root or project_root()
    froot = figures_root(mode, root)
    ledger = build_ledger(froot, root / "data" / "thesis_claims.csv")
    report = root / "REPRODUCTION.md" if mode == "full" else froot.parent / "REPRODUCTION.md"
    write_reproduction(froot, report)
    if mode == "full" and (root / "README.md").exists():
        update_readme_summary(root / "README.md", ledger)
    return ledger


def _seed_arg(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"the seed must be a non-negative int, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"the seed must be a non-negative int, got {value}")
    return value


def _scheduler_arg(text: str) -> str:
    try:
        return scheduler_address(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _check_data(parser, root: Path) -> None:
    """The benchmark files chapter 3 reads, found (or fetched) before any notebook starts."""
    from replica import datasets

    here = os.getcwd()
    os.chdir(root)  # the notebooks look for ../shared/data from the project folder
    try:
        for name in datasets.DATA_FILES:
            datasets.fetch_file(name)
    except (FileNotFoundError, ValueError, OSError) as exc:
        parser.error(f"chapter 3 needs the sonar and vowel data: {exc}")
    finally:
        os.chdir(here)


def run_graph(chosen, mode: str, seed: int = 0, scheduler: str | None = None):
    """Run the task graph of the chapters in ``chosen`` that declare one
    (:data:`replica.experiments.chapters.CHAPTERS`) as one graph, with a progress bar per task
    on the console, before their notebooks read the results from the cache; the table of
    tasks run (None when no chosen chapter has a graph)."""
    from replica.experiments import chapters as book_chapters

    graphed = _graphed(chosen)
    if not graphed:
        return None
    where = f" scheduler={scheduler}" if scheduler else ""
    print(f"[reproduce] the task graph of {'+'.join(graphed)} mode={mode} seed={seed}{where}",
          flush=True)
    t0 = time.perf_counter()
    table = book_chapters.run(graphed, mode, seed, scheduler=scheduler, progress=True)
    print(f"[reproduce] {len(table)} tasks done in {time.perf_counter() - t0:.0f} s", flush=True)
    return table


def _graphed(chosen) -> list[str]:
    """The chapters of ``chosen`` that declare a task graph."""
    from replica.experiments import chapters as book_chapters

    return [c for c in chosen if c in book_chapters.CHAPTERS]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m replica.book.reproduce", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("args", nargs="*", help="[smoke|quick|full] [chNN ...]")
    parser.add_argument("--seed", type=_seed_arg, default=0)
    parser.add_argument("--ledger-only", action="store_true",
                        help="rebuild the ledger and report from the recorded values")
    parser.add_argument("--allow-dirty", action="store_true",
                        help="run full mode on a tree with uncommitted changes to src/ or "
                             "book/ (the manifest then records the commit as +dirty)")
    parser.add_argument("--scheduler", type=_scheduler_arg, default=None,
                        metavar="tcp://HOST:PORT",
                        help="the address of a running Dask scheduler to send chapter 5's "
                             "task graph to (default: $REPLICA_SCHEDULER if set, else a local "
                             "cluster of two worker processes)")
    ns = parser.parse_args(argv)
    mode = "full"
    words = list(ns.args)
    if words and words[0] in MODES:
        mode = words.pop(0)
    root = project_root()
    if not (root / "pyproject.toml").is_file() or not (root / "book").is_dir():
        parser.error(f"{root} is not the replica project (no pyproject.toml and book/); "
                     "check REPLICA_PROJECT_ROOT or run from the project folder")
    known = chapters(root)
    chosen = words or list(known)
    bad = [c for c in chosen if c not in known]
    if bad:
        parser.error(f"unknown chapter(s) {bad}; the book has {sorted(known)} "
                     f"(and modes {list(MODES)} come first)")
    if ns.ledger_only:
        if words:
            parser.error("--ledger-only takes no chapters")
        chosen = []
    elif mode == "full" and not ns.allow_dirty:
        from replica.book.figures import _git_commit
        commit = _git_commit()
        if commit.endswith("+dirty"):
            parser.error("the full run's results are committed, so they must come from one "
                         "clean commit: src/ or book/ has uncommitted changes (commit them, or "
                         "pass --allow-dirty, which the manifest records as +dirty)")
    if "ch03" in chosen:
        _check_data(parser, root)
    graphed = _graphed(chosen)
    if graphed:
        from replica.experiments.ch5 import runs as ch5_runs
        from replica.experiments.chapters import kept_run

        kept = kept_run(mode)
        if kept is not None:
            print(f"[reproduce] {kept.relative_to(root)} holds a run of this code under way "
                  "(runs/README.md); this run starts on an empty cache instead. To resume "
                  "that one, stop here and run: python -m replica.experiments.cache copy "
                  f"{kept.relative_to(root)} {ch5_runs._cache_root()}", flush=True)
    run_graph(chosen, mode, ns.seed, ns.scheduler)
    from replica.experiments.chapters import run_record

    record = run_record(graphed, mode, ns.seed) if graphed else None
    for ch in chosen:
        t0 = time.perf_counter()
        where = f" scheduler={ns.scheduler}" if ns.scheduler else ""
        print(f"[reproduce] {ch} ({known[ch].name}) mode={mode} seed={ns.seed}{where}",
              flush=True)
        out = run_notebook(known[ch], mode, ns.seed, root, scheduler=ns.scheduler)
        wall = time.perf_counter() - t0
        log_run(figures_root(mode, root), known[ch].stem, mode, ns.seed, wall,
                scheduler=ns.scheduler, graph=record if ch in graphed else None)
        print(f"[reproduce] {ch} done in {wall:.0f} s -> {out.relative_to(root)}", flush=True)
    ledger = finish_ledger(mode, root)
    print(summary_markdown(ledger))
    return 0


if __name__ == "__main__":
    sys.exit(main())
