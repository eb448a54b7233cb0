"""Saving the book's figures and tables, each with a provenance record.

A notebook opens a run with :func:`begin` (its name, mode, seed and parameters) and saves every
artifact by its thesis id::

    run = replica.book.figures.begin("ch03_learning", mode=mode, seed=seed, params={...})
    replica.book.figures.save(fig, "fig3.2")         # -> <root>/ch3/fig3.2.png
    replica.book.figures.save(table, "tab3.1")       # -> <root>/ch3/tab3.1.csv

``<root>`` is ``figures/`` of the project for full runs and ``build/<mode>/figures/`` for smoke
and quick runs, so that tests and CI never overwrite the committed results. Every save writes
the file and updates ``<root>/MANIFEST.json`` with its provenance: notebook, mode, seed,
parameters, git commit, package versions and the file's sha256. PNG files carry no
``Software`` or date metadata, so the same numbers give the same bytes.

Run inside a Jupyter kernel (a chapter notebook), :func:`save` also shows what it wrote, in
the cell, under a caption: the artifact's thesis id and the thesis's caption
(``data/thesis_captions.csv``) or the one passed. The figure is shown from the saved PNG and
then closed, so it appears once; a table shows its first :data:`SHOW_ROWS` rows.
"""

from __future__ import annotations

import json
import os
import platform
import re
import subprocess
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path

from replica._project import MODES, file_sha256, project_root

__all__ = ["BookRun", "begin", "current", "save", "project_root", "figures_root", "MODES"]

_current: BookRun | None = None


def figures_root(mode: str, root: str | os.PathLike | None = None) -> Path:
    """Where a run of ``mode`` writes: ``figures/`` for full, ``build/<mode>/figures/`` else."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    base = Path(root) if root is not None else project_root()
    return base / "figures" if mode == "full" else base / "build" / mode / "figures"


@dataclass
class BookRun:
    """One execution of a chapter notebook: where it writes and what it records."""

    notebook: str
    mode: str
    seed: int
    params: dict = field(default_factory=dict)
    out: Path | None = None

    def __post_init__(self):
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        m = re.match(r"ch0*(\d+)", self.notebook)
        if not m:
            raise ValueError(f"notebook name must start with chNN, got {self.notebook!r}")
        self.chapter = int(m.group(1))
        if self.out is None:
            # a run started by replica.book.reproduce writes into its staging folder first
            staged = os.environ.get("REPLICA_STAGING_DIR")
            self.out = Path(staged) if staged else figures_root(self.mode)
        self.out = Path(self.out)

    @property
    def chapter_dir(self) -> Path:
        return self.out / f"ch{self.chapter}"

    def provenance(self) -> dict:
        return {
            "notebook": self.notebook,
            "mode": self.mode,
            "seed": self.seed,
            "params": _jsonable(self.params),
            "git_commit": _git_commit(),
            "versions": _versions(),
        }


def begin(notebook: str, mode: str = "quick", seed: int = 0, params: dict | None = None,
          out: str | os.PathLike | None = None) -> BookRun:
    """Open the run that :func:`save` and :func:`replica.book.claims.record` write into.

    A run starts its records afresh: the claims, assumptions and controls an earlier run of
    ``notebook`` recorded in the same place are dropped, and so are its entries in
    ``MANIFEST.json`` (its files stay until this run writes them again), so nothing a
    superseded version recorded survives into the ledger.
    """
    global _current
    _current = BookRun(notebook, mode, int(seed), dict(params or {}), out)
    _current.chapter_dir.mkdir(parents=True, exist_ok=True)
    (_current.out / "claims" / f"{notebook}.json").unlink(missing_ok=True)
    manifest = _current.out / "MANIFEST.json"
    entries = read_manifest(manifest)
    kept = {k: v for k, v in entries.items() if v.get("notebook") != notebook}
    if len(kept) != len(entries):
        write_manifest(manifest, kept)
    return _current


def current() -> BookRun:
    """The run opened by :func:`begin`; a ``RuntimeError`` when there is none."""
    if _current is None:
        raise RuntimeError("no book run is open: call replica.book.figures.begin(...) first")
    return _current


class SavedPath(type(Path())):
    """The path :func:`save` wrote. A notebook shows nothing for it when it is a cell's last
    value: the artifact is shown already, and the path is the build machine's."""

    def _ipython_display_(self) -> None:
        pass


def save(obj, artifact_id: str, *, run: BookRun | None = None, index: bool = False,
         caption: str | None = None, show: bool = True) -> Path:
    """Write a matplotlib figure as ``<id>.png`` or a pandas DataFrame as ``<id>.csv``.

    ``artifact_id`` is the thesis id (``"fig3.2"``, ``"tab3.1"``, ``"sonar"``). Returns the
    path written; the provenance record goes into ``MANIFEST.json`` beside the chapter folders.
    In a Jupyter kernel and with ``show``, the artifact is also displayed under its id and
    ``caption`` (default: the thesis's caption of that id, if any), and a saved figure is
    closed.
    """
    run = run or current()
    if not re.fullmatch(r"[A-Za-z][\w.\-]*", artifact_id):
        raise ValueError(f"artifact_id must look like 'fig3.2' or 'tab3.1', got {artifact_id!r}")
    run.chapter_dir.mkdir(parents=True, exist_ok=True)
    if hasattr(obj, "savefig"):
        path = run.chapter_dir / f"{artifact_id}.png"
        obj.savefig(path, dpi=150, bbox_inches="tight", metadata={"Software": None})
    elif hasattr(obj, "to_csv"):
        path = run.chapter_dir / f"{artifact_id}.csv"
        obj.to_csv(path, index=index, float_format="%.6g", lineterminator="\n")
    else:
        raise TypeError(
            f"save() takes a matplotlib Figure or a pandas DataFrame, got {type(obj).__name__}")
    record = run.provenance()
    record["file"] = str(path.relative_to(run.out))
    record["sha256"] = file_sha256(path)
    _update_manifest(run.out / "MANIFEST.json", record["file"], record)
    if show and _in_kernel():
        _show(obj, path, artifact_id, caption, index, record["file"])
    return SavedPath(path)


#: the output metadata key naming the saved file a displayed figure shows
ARTIFACT_KEY = "replica_artifact"
#: the MIME type of a Jupyter widget (a live progress bar)
WIDGET_MIME = "application/vnd.jupyter.widget-view+json"


def reader_output(out: dict) -> dict | None:
    """An executed notebook's output as a reader should get it: None for a stderr stream
    (warnings, progress bars) or a widget with nothing else to show; a widget's other
    representations without the widget and its placeholder text; any other output as it is
    (in place)."""
    if out.get("output_type") == "stream" and out.get("name") == "stderr":
        return None
    data = out.get("data", {})
    if WIDGET_MIME in data:
        data = {k: v for k, v in data.items() if k not in (WIDGET_MIME, "text/plain")}
        if not data:
            return None
        out["data"] = data
    return out
#: rows of a saved table shown in the notebook (the CSV keeps them all)
SHOW_ROWS = 30
#: widest a saved figure is shown (CSS pixels; the PNG keeps its full resolution)
SHOW_WIDTH = 820


def _in_kernel() -> bool:
    """Whether this process is a Jupyter kernel (where display() reaches a notebook)."""
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    ip = get_ipython()
    return ip is not None and "IPKernelApp" in getattr(ip, "config", {})


def thesis_caption(artifact_id: str) -> str | None:
    """The thesis's caption of a figure or table id (``data/thesis_captions.csv``), if any."""
    return _captions().get(artifact_id)


def _captions() -> dict:
    global _CAPTIONS
    if _CAPTIONS is None:
        import csv
        path = project_root() / "data" / "thesis_captions.csv"
        # outside the project (a notebook of one's own) there are no thesis captions to add
        if not path.is_file():
            return {}
        with open(path, newline="") as f:
            _CAPTIONS = {r["id"]: r["caption"] for r in csv.DictReader(f)}
    return _CAPTIONS


_CAPTIONS: dict | None = None


def _label(artifact_id: str) -> str:
    m = re.fullmatch(r"(fig|tab|eq)(\w+\.\w+)", artifact_id)
    if m:
        return {"fig": "Fig.", "tab": "Table", "eq": "Eq."}[m.group(1)] + " " + m.group(2)
    return artifact_id


def _show(obj, path: Path, artifact_id: str, caption: str | None, index: bool,
          file: str) -> None:
    from IPython.display import HTML, Image, Markdown, display
    text = caption if caption is not None else thesis_caption(artifact_id)
    label = _label(artifact_id)
    head = f"**{label}**" + (f" ({artifact_id})" if label != artifact_id else "")
    display(Markdown(head + (f": {text}" if text else "")))
    if hasattr(obj, "savefig"):
        import matplotlib.pyplot as plt
        width_px = obj.get_size_inches()[0] * 100
        # the output names its file, so that a kept copy of the notebook can leave the image
        # out and the site put it back (replica.book.reproduce, replica.book.site)
        display(Image(filename=str(path), width=int(min(SHOW_WIDTH, width_px * 1.1))),
                metadata={ARTIFACT_KEY: file})
        plt.close(obj)
    else:
        shown = obj if index else obj.reset_index(drop=True)
        more = len(obj) - SHOW_ROWS
        html = shown.head(SHOW_ROWS).to_html(index=index, float_format="{:.4g}".format,
                                             border=0, classes="replica-table")
        display(HTML(html))
        if more > 0:
            display(Markdown(f"*First {SHOW_ROWS} of {len(obj)} rows; all of them in "
                             f"`{path.parent.name}/{path.name}`.*"))


def read_manifest(path: str | os.PathLike) -> dict:
    """The provenance records of ``MANIFEST.json`` (empty when there is none)."""
    path = Path(path)
    return json.loads(path.read_text()) if path.exists() else {}


def write_manifest(path: str | os.PathLike, entries: dict) -> None:
    """Write ``entries`` as ``MANIFEST.json``, sorted by file, in one rename."""
    write_atomic(path, json.dumps(dict(sorted(entries.items())), indent=1) + "\n")


def write_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and one rename, so that a reader
    never sees half a file."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _update_manifest(path: Path, key: str, record: dict) -> None:
    manifest = read_manifest(path)
    manifest[key] = record
    write_manifest(path, manifest)


def _jsonable(obj):
    return json.loads(json.dumps(obj, default=str))


def _git_commit() -> str:
    try:
        root = project_root()
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                             text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "src", "book"], cwd=root,
                               capture_output=True, text=True, check=True).stdout.strip()
        return sha + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError, FileNotFoundError):
        return "unknown"


def _versions() -> dict:
    out = {"python": platform.python_version()}
    for pkg in ("replica", "numpy", "scipy", "numba", "pandas", "matplotlib", "scikit-learn",
                "mujoco", "gymnasium"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out
