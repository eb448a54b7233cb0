"""Read and write SOM_PAK 3.1 data (``.dat``) and codebook (``.cod``) files.

``.dat``: first line the dimension, then one vector a line, optionally followed by a label.
``.cod``: first line ``dim topology xdim ydim neighbourhood`` (e.g. ``3 hexa 6 4 bubble``), then
one unit a line, row by row with x fastest, optionally followed by a label. Lines starting with
``#`` are comments.

:func:`read_codebook` reads a ``.cod`` file as it is (:class:`Codebook`);
:func:`replica.learning.read_cod` makes a map of it. :func:`vcal_labels` and
:func:`vcal_hitlists` label map units the way SOM_PAK's ``vcal`` does. The file format knows
nothing of the map (:mod:`replica.learning.som` imports it, not the other way).
"""

from __future__ import annotations

from dataclasses import dataclass
from numbers import Integral
from os import PathLike
from pathlib import Path

import numpy as np

__all__ = ["read_dat", "write_dat", "read_codebook", "Codebook", "write_cod", "vcal_labels",
           "vcal_hitlists", "TOPOLOGIES", "NEIGHBORHOODS"]

#: SOM_PAK's map topologies and neighbourhood functions, as its files name them
TOPOLOGIES = ("rect", "hexa")
NEIGHBORHOODS = ("bubble", "gaussian")


@dataclass(frozen=True)
class Codebook:
    """A SOM_PAK codebook file's contents: the header's map shape, topology and
    neighbourhood, the units' vectors (row by row, x fastest) and their labels (None where a
    unit has none; ``labels`` None when no unit has one)."""

    xdim: int
    ydim: int
    topology: str
    neighborhood: str
    vectors: np.ndarray
    labels: list | None


def _rows(path):
    """The non-blank, non-comment lines of ``path`` with their 1-based line numbers."""
    try:
        with open(path) as fh:
            lines = [(n, ln.strip()) for n, ln in enumerate(fh, start=1)]
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a text file ({exc})") from None
    return [(n, ln) for n, ln in lines if ln and not ln.startswith("#")]


def _header_int(path, line_no, text, value, name, minimum=1):
    try:
        v = int(value)
    except ValueError:
        raise ValueError(f"{path}: line {line_no}: {name} must be an integer, got {value!r} "
                         f"in {text!r}") from None
    if v < minimum:
        raise ValueError(f"{path}: line {line_no}: {name} must be >= {minimum}, got {v}")
    return v


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _parse_vectors(lines, dim, path, numeric_labels=False):
    X = np.empty((len(lines), dim))
    labels = []
    for i, (n, ln) in enumerate(lines):
        parts = ln.split()
        if len(parts) < dim:
            raise ValueError(f"{path}: line {n} has {len(parts)} fields, expected {dim}")
        try:
            X[i] = [float(v) for v in parts[:dim]]
        except ValueError:
            raise ValueError(f"{path}: line {n} has a non-numeric component: {ln!r}") from None
        if not np.all(np.isfinite(X[i])):
            raise ValueError(f"{path}: line {n} has a NaN or infinite component: {ln!r}")
        labels.append(" ".join(parts[dim:]) or None)
    if lines and not numeric_labels:
        extra = [ln.split()[dim:] for _, ln in lines]
        if all(extra) and len({len(e) for e in extra}) == 1 and all(
                _is_number(t) for e in extra for t in e):
            k = len(extra[0])
            raise ValueError(
                f"{path}: the header gives dimension {dim}, but every line has {dim + k} "
                f"numbers; the header is likely wrong (or, if the last {k} number(s) of every "
                f"line are labels, pass numeric_labels=True)")
    return X, labels


def read_dat(path: str | PathLike, *,
             numeric_labels: bool = False) -> tuple[np.ndarray, list | None]:
    """``(X, labels)`` from a SOM_PAK data file; ``labels`` is None when no line has one.

    SOM_PAK reads whatever follows the ``dim`` components of a line as its label. When every
    line has the same number of extra fields and all of them are numbers, the header's
    dimension is most likely too small, and a ``ValueError`` says so; pass
    ``numeric_labels=True`` to read such fields as labels.
    """
    lines = _rows(path)
    if not lines:
        raise ValueError(f"{path}: empty SOM_PAK data file")
    n, first = lines[0]
    dim = _header_int(path, n, first, first.split()[0], "the dimension")
    X, labels = _parse_vectors(lines[1:], dim, path, numeric_labels)
    if len(X) == 0:
        raise ValueError(f"{path}: no data vectors after the header")
    return X, (labels if any(lab is not None for lab in labels) else None)


def write_dat(path: str | PathLike, X, labels=None) -> None:
    """Write ``X`` (and optional per-row labels) as a SOM_PAK data file."""
    X = np.asarray(X, dtype=float)
    if X.ndim != 2 or X.shape[1] == 0:
        raise ValueError(f"X must be 2-D with at least one column, got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise ValueError("X contains NaN or infinite values, which SOM_PAK cannot read")
    _write_vectors(path, f"{X.shape[1]}", X, labels)


def read_codebook(path: str | PathLike, *, numeric_labels: bool = False) -> Codebook:
    """A SOM_PAK codebook file as it is (:class:`Codebook`), checked line by line;
    ``numeric_labels`` as for :func:`read_dat`. :func:`replica.learning.read_cod` makes a map
    of it."""
    lines = _rows(path)
    if not lines:
        raise ValueError(f"{path}: empty SOM_PAK codebook file")
    n, first = lines[0]
    head = first.split()
    if len(head) < 5:
        raise ValueError(f"{path}: line {n}: header must be 'dim topology xdim ydim "
                         f"neighbourhood', got {first!r}")
    dim = _header_int(path, n, first, head[0], "the dimension")
    xdim = _header_int(path, n, first, head[2], "xdim")
    ydim = _header_int(path, n, first, head[3], "ydim")
    topol, neigh = head[1], head[4]
    if topol not in TOPOLOGIES or neigh not in NEIGHBORHOODS:
        raise ValueError(f"{path}: line {n}: unknown topology/neighbourhood "
                         f"{topol!r}/{neigh!r}; expected one of {TOPOLOGIES} / {NEIGHBORHOODS}")
    X, labels = _parse_vectors(lines[1:], dim, path, numeric_labels)
    if len(X) != xdim * ydim:
        raise ValueError(f"{path}: a {xdim}x{ydim} map needs {xdim * ydim} codebook lines, "
                         f"the file has {len(X)}")
    return Codebook(xdim, ydim, topol, neigh, X,
                    labels if any(lab is not None for lab in labels) else None)


def write_cod(path: str | PathLike, som, labels=None) -> None:
    """Write ``som``'s codebook (a fitted :class:`replica.learning.SOM`) in SOM_PAK format
    (6 significant digits, like SOM_PAK)."""
    som._check_fitted()
    head = f"{som.codebook_.shape[1]} {som.topology} {som.xdim} {som.ydim} {som.neighborhood}"
    _write_vectors(path, head, som.codebook_, labels)


def _write_vectors(path, head, X, labels):
    if labels is not None and len(labels) != len(X):
        raise ValueError(f"labels must have {len(X)} entries, got {len(labels)}")
    for i, lab in enumerate(labels or []):
        if lab is not None and (not isinstance(lab, str) or not lab.strip()
                                or any(c in lab for c in "\n\r")):
            raise ValueError(f"labels[{i}] must be a non-empty string on one line (or None), "
                             f"got {lab!r}")
    out = [head]
    for i, row in enumerate(X):
        line = " ".join(f"{v:.6g}" for v in row)
        if labels is not None and labels[i] is not None:
            line += f" {labels[i]}"
        out.append(line)
    Path(path).write_text("\n".join(out) + "\n")


# ---------------------------------------------------------------------- vcal labelling
def _check_count(value, name, minimum):
    if isinstance(value, bool) or not isinstance(value, Integral) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _check_index_array(values, name, bound, bound_name):
    arr = np.asarray(values)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {arr.shape}")
    if arr.size == 0:
        return arr.astype(np.int64)
    if arr.dtype.kind not in "iu":
        raise ValueError(f"{name} must be an array of integers, got dtype {arr.dtype}")
    if arr.min() < 0:
        bad = int(np.flatnonzero(arr < 0)[0])
        raise ValueError(f"{name} must be non-negative, got {arr[bad]} at position {bad}")
    if arr.max() >= bound:
        bad = int(np.flatnonzero(arr >= bound)[0])
        raise ValueError(
            f"{name} must be < {bound_name} = {bound}, got {arr[bad]} at position {bad}")
    return arr.astype(np.int64)


def _vcal_tally(winners, y_index, n_classes, n_units):
    """Validated ``(hits, last)``: hit counts and position of the latest hit per (unit, class)."""
    n_classes = _check_count(n_classes, "n_classes", 1)
    n_units = _check_count(n_units, "n_units", 1)
    w = _check_index_array(winners, "winners", n_units, "n_units")
    y = _check_index_array(y_index, "y_index", n_classes, "n_classes")
    if len(w) != len(y):
        raise ValueError(
            f"winners and y_index must have the same length, got {len(w)} and {len(y)}")
    hits = np.zeros((n_units, n_classes), dtype=np.int64)
    np.add.at(hits, (w, y), 1)
    last = np.full((n_units, n_classes), -1, dtype=np.int64)
    np.maximum.at(last, (w, y), np.arange(len(w)))
    return hits, last


def vcal_labels(winners, y_index, n_classes: int, *, n_units: int) -> np.ndarray:
    """The label index SOM_PAK 3.1 ``vcal`` gives every unit; -1 for units no sample wins.

    ``winners[i]`` is the best-matching unit of the ``i``-th labelled sample and ``y_index[i]``
    its class index, samples in data-file order (the order ``vcal`` reads them).

    ``vcal`` keeps for every unit a hit list of (label, count) pairs, most hits first
    (``add_hit`` in SOM_PAK 3.1's ``labels.c``). A label seen for the first time joins the end
    of the list with count 1; a label that gains a hit moves ahead only past labels with
    strictly fewer hits, so it stops behind every label that already has its new count. The
    unit gets the label at the head of the list. Hence among labels tied on the most hits the
    one that reached that count first wins (the one whose latest hit comes earliest in the
    file), not the first in sorted order; a label that later gets strictly more hits overtakes
    it. A unit that no sample wins gets no label (-1 here; no label on its line in the
    ``.cod`` file ``vcal`` writes).

    Parameters
    ----------
    winners, y_index : 1-D integer arrays of equal length
        Winning unit (``0 <= winners < n_units``) and class index (``0 <= y_index <
        n_classes``) of every sample, in file order.
    n_classes, n_units : int
        Number of classes and of map units.

    Returns
    -------
    ndarray of int64, shape (n_units,)

    Notes
    -----
    ``vcal`` counts only samples that carry a label, and only the first label of a data line
    that has several. Its winner is the unit at the smallest Euclidean distance, computed in
    float32; ties go to the lowest unit index. By default (``-numlabs 1``) it writes one label
    a unit; :func:`vcal_hitlists` gives the whole ordered list.

    Examples
    --------
    Unit 0 sees classes 1, 0, 1, 0: two hits each, class 1 reached two first and keeps the
    head (``argmax`` of the counts would give class 0). Unit 2 sees 0, 0, 1, 1, 1: class 1
    overtakes with strictly more hits. Unit 1 is never a winner.

    >>> vcal_labels([0, 0, 0, 0, 2, 2, 2, 2, 2], [1, 0, 1, 0, 0, 0, 1, 1, 1], 2, n_units=3)
    array([ 1, -1,  1])
    """
    hits, last = _vcal_tally(winners, y_index, n_classes, n_units)
    top = hits.max(axis=1)
    # among the labels with the most hits, the one whose latest hit is earliest
    key = np.where((hits == top[:, None]) & (hits > 0), last, np.iinfo(np.int64).max)
    labels = key.argmin(axis=1)
    labels[top == 0] = -1
    return labels


def vcal_hitlists(winners, y_index, n_classes: int, *, n_units: int) -> list[np.ndarray]:
    """Every unit's SOM_PAK 3.1 hit list: the class indices with hits, in ``vcal``'s order.

    Arguments as in :func:`vcal_labels`. Each entry lists the classes that hit the unit, most
    hits first and, among equal counts, the class that reached its count first (the one with
    the earliest latest hit); its first element is :func:`vcal_labels`' label and the whole
    list is what ``vcal -numlabs 0`` writes on the unit's line (``-numlabs k``: its first
    ``k``). A unit no sample wins has an empty list.

    >>> [h.tolist() for h in vcal_hitlists([0, 0, 0, 1], [2, 0, 2, 1], 3, n_units=3)]
    [[2, 0], [1], []]
    """
    hits, last = _vcal_tally(winners, y_index, n_classes, n_units)
    out = []
    for h, t in zip(hits, last):
        k = np.flatnonzero(h)
        out.append(k[np.lexsort((t[k], -h[k]))])
    return out
