"""Cached result files that carry their content hash, checked on every read.

A cached file ``f`` is written whole under a temporary name and moved into place, then its
sha256 goes into ``f.sha256`` beside it (:func:`write`). :func:`check` reads it back: a file
whose bytes no longer match its hash (truncated, overwritten or damaged from outside) is
reported with a :class:`DamagedCacheWarning` and counts as absent, so the caller computes it
again; a file without a hash is an error that says how to proceed, because the file may be
the result of hours of work. The learning runs' checkpoints keep their hashes in their own
manifest (:mod:`replica.agent.runner`).

Caches made before files carried hashes are adopted with ``seal``, once, by someone who
trusts them (every writer of this package moved whole files into place)::

    python -m replica.experiments.cache seal build/cache/ch5/full/<source hash>

A run's cache moves to another machine, or into a folder that outlives this one, with
``copy``: only whole files go (each checked against its hash, each checkpoint against its
manifest), and what is already there is never replaced by something older or other::

    python -m replica.experiments.cache copy build/cache runs/cache --max-bytes 1000000
"""

from __future__ import annotations

import argparse
import filecmp
import json
import os
import shutil
import sys
import uuid
import warnings
from collections.abc import Callable
from pathlib import Path

from replica._project import (
    OtherKernelsWarning,
    file_sha256,
    numeric_platform,
    other_kernels_allowed,
)

__all__ = ["DamagedCacheWarning", "UnsealedCacheError", "digest_path", "write", "check",
           "seal", "SEALED_SUFFIXES", "KERNELS_FILE", "stamp_kernels", "copy", "main"]

#: the kinds of single cached files that carry a hash (the checkpoints have a manifest; .pkl:
#: the values of memoized notebook computations; .csv: the diagnostics' and chapter 6's
#: recorded samples and deep-learning logs)
SEALED_SUFFIXES = (".npy", ".npz", ".pkl", ".csv")


class DamagedCacheWarning(RuntimeWarning):
    """A cached file's bytes differ from its recorded hash: it is computed again."""


class UnsealedCacheError(RuntimeError):
    """A cached file has no recorded hash: it is neither used nor overwritten unasked."""


def digest_path(path: str | os.PathLike) -> Path:
    """Where the hash of the cached file ``path`` is kept: ``<path>.sha256``."""
    path = Path(path)
    return path.with_name(path.name + ".sha256")


def _tmp(path: Path) -> Path:
    """A temporary name beside ``path`` with its suffix, of this process and call only (two
    processes may write the same cached file at once)."""
    return path.with_name(f"{path.stem}.tmp-{os.getpid()}-{uuid.uuid4().hex[:8]}{path.suffix}")


def _put(path: Path, text: str) -> None:
    tmp = _tmp(path)
    tmp.write_text(text)
    os.replace(tmp, path)


def write(path: str | os.PathLike, writer: Callable[[Path], object]) -> Path:
    """Write a cached file: ``writer(tmp)`` writes it under a temporary name of this call with
    the same suffix (removed if the writer fails), which is then moved to ``path``, and its
    hash is recorded (:func:`digest_path`). An interruption leaves the file as it was
    (absent, or its old bytes, which then differ from the new hash and are computed again),
    never part of a file under ``path`` and never a file without its hash. Two processes may
    write one file at once: each has its own temporary name. Returns ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _tmp(path)
    try:
        writer(tmp)
        if not tmp.is_file():
            raise RuntimeError(f"the writer of {path} wrote nothing at {tmp}")
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    # the hash goes first: an interruption before the move leaves the hash of bytes that are
    # not there (the file is absent, or differs and is computed again), never a file without
    # its hash
    _put(digest_path(path), file_sha256(tmp) + "\n")
    os.replace(tmp, path)
    return path


def check(path: str | os.PathLike) -> bool:
    """Whether the cached file ``path`` is there and whole: True when its bytes match its
    recorded hash; False when there is no file, or when the bytes differ from the hash (a
    :class:`DamagedCacheWarning` names the file, and the caller computes it again). A file
    with no hash raises :class:`UnsealedCacheError`, which says how to adopt or drop it."""
    path = Path(path)
    if not path.is_file():
        return False
    dp = digest_path(path)
    if not dp.is_file():
        raise UnsealedCacheError(
            f"the cached file {path} has no recorded hash ({dp.name}): it was written before "
            "cached files carried hashes, or by something else than this package. If you "
            f"trust it, run `python -m replica.experiments.cache seal {path.parent}`; "
            "otherwise delete it, and it is computed again")
    recorded = dp.read_text().strip()
    found = file_sha256(path)
    if found != recorded:
        warnings.warn(f"the cached file {path} is damaged (its sha256 {found[:12]}... differs "
                      f"from the recorded {recorded[:12]}...): computing it again",
                      DamagedCacheWarning, stacklevel=2)
        return False
    return True


def _cached_files(folder: Path, suffixes=SEALED_SUFFIXES) -> list[Path]:
    return [p for p in sorted(folder.iterdir())
            if p.is_file() and p.suffix in suffixes and ".tmp" not in p.name]


def seal(folder: str | os.PathLike, suffixes=SEALED_SUFFIXES) -> list[Path]:
    """Record the hash of every file in ``folder`` (not its subfolders: the checkpoints there
    have their own manifests) with one of ``suffixes`` that has none, adopting a cache made
    before files carried hashes; returns the files sealed. Files that have a hash are left
    alone (:func:`check` them instead)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"no cache folder at {folder}")
    done = []
    for p in _cached_files(folder, suffixes):
        if not digest_path(p).is_file():
            _put(digest_path(p), file_sha256(p) + "\n")
            done.append(p)
    return done


#: the file in a chapter cache folder that names the NumPy kernels its results were computed
#: on (:func:`replica._project.numeric_platform`)
KERNELS_FILE = "KERNELS.json"
#: the folders this process has stamped or checked, with their stamps (the kernels of a
#: process do not change once NumPy is imported)
_KERNELS_CHECKED: dict = {}


def stamp_kernels(folder: str | os.PathLike) -> dict:
    """The NumPy kernels of the chapter cache ``folder``: stamped with this process's when it has
    none (a new folder, or one made before the stamps: the run that resumes it adopts it), else
    checked against them. The same task can give other numbers on other kernels, so a folder
    computed on some is refused, with a RuntimeError, by a process on others; with
    ``$REPLICA_ALLOW_OTHER_KERNELS=1`` it is resumed with an ``OtherKernelsWarning`` and the
    process's kernels are added to the stamp's ``also``. Returns the stamp."""
    folder = Path(folder)
    if str(folder) in _KERNELS_CHECKED:
        return _KERNELS_CHECKED[str(folder)]
    here = numeric_platform()
    path = folder / KERNELS_FILE
    if path.is_file():
        try:
            stamp = json.loads(path.read_text())
            key = stamp["key"]
        except (ValueError, KeyError, TypeError) as exc:
            raise RuntimeError(f"{path} is not a kernels stamp ({exc}); delete it to adopt "
                               "the folder") from None
        seen = {key} | {k.get("key") for k in stamp.get("also", [])}
        if here["key"] not in seen and other_kernels_allowed():
            warnings.warn(f"the cache {folder} was computed on other NumPy kernels "
                          f"({stamp.get('simd')}, kernels {key}); resumed on {here['simd']} "
                          f"(kernels {here['key']}) as $REPLICA_ALLOW_OTHER_KERNELS allows, "
                          "and recorded in its stamp", OtherKernelsWarning, stacklevel=2)
            stamp = {**stamp, "also": [*stamp.get("also", []), here]}
            _write_stamp(path, stamp)
        elif here["key"] not in seen:
            raise RuntimeError(
                f"the cache {folder} was computed on other NumPy kernels ({stamp.get('simd')}, "
                f"kernels {key}) than this process runs ({here['simd']}, kernels "
                f"{here['key']}): the same task can give other numbers here, so its results "
                "and new ones would not be one run's. Run on a machine with those kernels (set "
                "$NPY_DISABLE_CPU_FEATURES before Python starts until "
                "replica._project.numeric_platform() gives that key), point "
                "$REPLICA_CACHE_DIR at another folder, or set $REPLICA_ALLOW_OTHER_KERNELS=1 "
                "to resume it anyway (recorded in the stamp)")
    else:
        stamp = here
        _write_stamp(path, stamp)
    _KERNELS_CHECKED[str(folder)] = stamp
    return stamp


def _write_stamp(path: Path, stamp: dict) -> None:
    """The stamp moved into place from a temporary name of this call (:func:`_put`), so two
    workers may stamp one folder."""
    path.parent.mkdir(parents=True, exist_ok=True)
    _put(path, json.dumps(stamp, indent=1) + "\n")


def _quiet_check(path: Path) -> bool | None:
    """:func:`check` without its warning: None for a file with no hash."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DamagedCacheWarning)
            return check(path)
    except UnsealedCacheError:
        return None


def _copy_checkpoint(src: Path, dst: Path, report: dict, tries: int = 3) -> None:
    """The latest complete checkpoint of the run folder ``src`` into ``dst``, unless ``dst``
    has one at least as far on; the pointer goes last, then the older checkpoint there goes.
    A run still writing to ``src`` may replace its checkpoint during the copy: the copy is
    then made again from the new one."""
    from replica.agent.runner import latest_checkpoint

    for _ in range(tries):
        try:
            cur = latest_checkpoint(src)
        except ValueError as exc:
            report["damaged"].append(f"{src} ({exc})")
            return
        try:
            _copy_one_checkpoint(cur, dst, report)
            return
        except FileNotFoundError:  # the run replaced it meanwhile
            continue
    report["damaged"].append(f"{src} (replaced during each of {tries} copies)")


def _copy_one_checkpoint(cur: Path, dst: Path, report: dict) -> None:
    from replica.agent.runner import latest_checkpoint

    n_src = json.loads((cur / "meta.json").read_text())["n_done"]
    try:
        there = latest_checkpoint(dst) if dst.is_dir() else None
    except ValueError:
        there = None  # a damaged checkpoint there is replaced
    if there is not None and there != dst:
        n_dst = json.loads((there / "meta.json").read_text())["n_done"]
        if n_dst >= n_src:
            report["kept"].append(str(there))
            return
    new = dst / cur.name
    shutil.rmtree(new, ignore_errors=True)
    new.mkdir(parents=True)
    for f in sorted(cur.iterdir()):
        shutil.copyfile(f, new / f.name)
    pointer = dst / "LATEST"
    old_pointer = pointer.read_text() if pointer.is_file() else None
    _put(pointer, cur.name + "\n")
    try:
        latest_checkpoint(dst)  # the copy against its manifest
    except ValueError:
        if old_pointer is None:
            pointer.unlink()
        else:
            _put(pointer, old_pointer)
        shutil.rmtree(new, ignore_errors=True)
        raise FileNotFoundError(cur) from None
    for old in dst.glob("ckpt-*"):
        if old.name != cur.name:
            shutil.rmtree(old, ignore_errors=True)
    report["copied"].append(str(new))


def copy(src: str | os.PathLike, dst: str | os.PathLike, *,
         max_bytes: int | None = None) -> dict:
    """Copy the cache folder ``src`` (a cache root or any folder under it) into ``dst``,
    keeping its layout, so that a run resumes there: on another machine, or from a folder
    kept in version control while the run is under way. Only whole results go: a hashed file
    is checked (:func:`check`) and copied with its hash; of a learning run's checkpoint folder
    (one with a ``LATEST`` pointer) only the checkpoint it names, checked against its
    manifest; temporary files never. What ``dst`` has already is left alone when it is the
    same, or a checkpoint at least as far on; a hashed file or a stamp there that differs is a
    conflict, left as it is and reported. A task graph's log (no hash: it grows as tasks
    finish) goes line by line, the lines the copy lacks added to it, so that the logs of the
    runs in both places add up. ``max_bytes``: files larger than this stay behind
    (results a run recomputes in minutes, such as the SOMs' training data).

    Returns ``{"copied", "same", "kept", "large", "damaged", "unsealed", "conflict"}``, each a
    list of paths."""
    from replica.experiments.graph import is_log

    src, dst = Path(src), Path(dst)
    if not src.is_dir():
        raise FileNotFoundError(f"no cache folder at {src}")
    if max_bytes is not None and (not isinstance(max_bytes, int) or max_bytes < 0):
        raise ValueError(f"max_bytes must be a non-negative int or None, got {max_bytes!r}")
    if dst.resolve().is_relative_to(src.resolve()):
        raise ValueError(f"the copy {dst} lies inside the folder it copies, {src}")
    report = {k: [] for k in ("copied", "same", "kept", "large", "damaged", "unsealed",
                              "conflict")}

    def walk(s: Path, d: Path) -> None:
        if (s / "LATEST").is_file():
            _copy_checkpoint(s, d, report)
            return
        for f in sorted(s.iterdir()):
            if f.is_dir():
                walk(f, d / f.name)
            elif ".tmp" in f.name or f.suffix == ".sha256":
                continue  # a temporary; a hash goes with its file, if the file is whole
            elif max_bytes is not None and f.stat().st_size > max_bytes:
                report["large"].append(str(f))
            else:
                _copy_file(f, d / f.name)

    def _copy_file(f: Path, t: Path) -> None:
        if is_log(f):
            _merge_log(f, t)
            return
        sealed = f.suffix in SEALED_SUFFIXES
        if sealed:
            whole = _quiet_check(f)
            if not whole:
                report["unsealed" if whole is None else "damaged"].append(str(f))
                return
        if t.is_file():
            if sealed:
                whole = bool(_quiet_check(t))
                same = whole and digest_path(t).read_text() == digest_path(f).read_text()
            else:
                whole, same = True, filecmp.cmp(f, t, shallow=False)
            if whole:  # a damaged file there is replaced
                report["same" if same else "conflict"].append(str(t))
                return
        if sealed:
            write(t, lambda tmp: shutil.copyfile(f, tmp))
        else:
            t.parent.mkdir(parents=True, exist_ok=True)
            tmp = _tmp(t)
            shutil.copyfile(f, tmp)
            os.replace(tmp, t)
        report["copied"].append(str(t))

    def _merge_log(f: Path, t: Path) -> None:
        """A graph's log goes line by line: the lines ``t`` lacks are added to it (the runs
        that resumed the graph in either place)."""
        new = f.read_text().splitlines()
        old = t.read_text().splitlines() if t.is_file() else []
        if old and old[0] != new[0]:
            report["conflict"].append(str(t))
            return
        have = set(old)
        lines = (old or new[:1]) + [line for line in new[1:] if line not in have]
        if lines == old:
            report["same"].append(str(t))
            return
        t.parent.mkdir(parents=True, exist_ok=True)
        _put(t, "\n".join(lines) + "\n")
        report["copied"].append(str(t))

    walk(src, dst)
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m replica.experiments.cache",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("seal", help="record the hashes of a cache folder's unhashed files")
    p.add_argument("folder", type=Path)
    p = sub.add_parser("check", help="check every hashed file of a cache folder")
    p.add_argument("folder", type=Path)
    p = sub.add_parser("copy", help="copy a cache folder's whole results into another folder "
                       "(a run then resumes there)")
    p.add_argument("folder", type=Path)
    p.add_argument("to", type=Path)
    p.add_argument("--max-bytes", type=int, default=None,
                   help="leave files larger than this behind (the run recomputes them)")
    ns = parser.parse_args(argv)
    if not ns.folder.is_dir():
        parser.error(f"no cache folder at {ns.folder}")
    if ns.command == "copy":
        try:
            report = copy(ns.folder, ns.to, max_bytes=ns.max_bytes)
        except ValueError as exc:
            parser.error(str(exc))
        for kind in ("damaged", "unsealed", "conflict"):
            for f in report[kind]:
                print(f"{kind}: {f}")
        print(", ".join(f"{len(v)} {k}" for k, v in report.items()) + f" (into {ns.to})")
        return 1 if report["damaged"] or report["unsealed"] or report["conflict"] else 0
    if ns.command == "seal":
        done = seal(ns.folder)
        print(f"sealed {len(done)} file(s) under {ns.folder}")
        return 0
    bad = unsealed = 0
    files = _cached_files(ns.folder)
    for f in files:
        ok = _quiet_check(f)
        if ok is None:
            unsealed += 1
            print(f"no hash: {f}")
            continue
        if not ok:
            bad += 1
            print(f"damaged: {f}")
    print(f"{len(files)} file(s): {bad} damaged, {unsealed} without a hash")
    return 1 if bad or unsealed else 0


if __name__ == "__main__":
    sys.exit(main())
