"""Kohonen's self-organizing map (thesis Sect. 3.1.1), trained by the rules of SOM_PAK 3.1.

A map is a ``ydim x xdim`` lattice of units, each holding a codebook vector ``w_i``. Training is
sequential: each step takes one sample ``x``, finds the winner ``c`` (Eq. 3.1)::

    |w_c - x| <= |w_i - x|   for all i

and moves the units by ``Delta w_i = alpha(t) h_ci (x - w_i)`` (Eq. 3.2), with the bubble
neighbourhood ``h_ci = 1 if |r_c - r_i| <= r(t) else 0`` (Eq. 3.3) or the Gaussian
``h_ci = exp(-|r_c - r_i|^2 / (2 r(t)^2))`` (Eq. 3.4). In each training phase of ``T`` steps the
learning rate and radius fall linearly, ``alpha(t) = alpha0 (T - t) / T`` and
``r(t) = 1 + (r0 - 1) (T - t) / T``, exactly as in SOM_PAK.

Units are numbered row by row with x fastest: ``unit = y * xdim + x`` (SOM_PAK's order). On the
hexagonal lattice odd rows are shifted right by half a unit and rows lie ``sqrt(0.75)`` apart, so
every inner unit has six neighbours at distance 1.

Example
-------
>>> import numpy as np
>>> from replica.learning.som import SOM, Phase
>>> X = np.random.default_rng(0).normal(size=(500, 3))
>>> som = SOM(6, 4, topology="hexa", phases=[Phase(2000, 0.1, 4), Phase(20000, 0.05, 2)],
...           random_state=0).fit(X)
>>> som.codebook_.shape
(24, 3)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np
from sklearn.base import (
    BaseEstimator,
    ClassNamePrefixFeaturesOutMixin,
    ClusterMixin,
    TransformerMixin,
)
from sklearn.exceptions import NotFittedError
from sklearn.utils.validation import check_is_fitted, validate_data

import replica.learning._som_kernels as _k
from replica._validation import as_finite_2d, check_random_state
from replica.learning.sompak import NEIGHBORHOODS, TOPOLOGIES, read_codebook, vcal_hitlists

ORDERS = ("cyclic", "shuffle", "random")

__all__ = ["SOM", "Phase", "EpochSchedule", "default_phases", "lattice_positions", "read_cod"]


@dataclass(frozen=True)
class Phase:
    """One training phase: ``rlen`` steps, initial learning rate ``alpha``, initial ``radius``.

    ``alpha`` falls linearly to 0 and ``radius`` to 1 over the phase (SOM_PAK's linear rules).
    """

    rlen: int
    alpha: float
    radius: float

    def __post_init__(self):
        if not isinstance(self.rlen, Integral) or isinstance(self.rlen, bool) or self.rlen < 1:
            raise ValueError(f"Phase.rlen must be a positive integer, got {self.rlen!r}")
        if not isinstance(self.alpha, Real) or not (0.0 < float(self.alpha) <= 1.0):
            raise ValueError(f"Phase.alpha must be in (0, 1], got {self.alpha!r}")
        if not isinstance(self.radius, Real) or not np.isfinite(self.radius) or self.radius < 0:
            raise ValueError(f"Phase.radius must be a finite number >= 0, got {self.radius!r}")

    @classmethod
    def epochs(cls, n_epochs: float, n_samples: int, alpha: float, radius: float) -> Phase:
        """A phase of ``n_epochs`` presentations of a training set of ``n_samples`` vectors."""
        return cls(max(1, int(round(n_epochs * n_samples))), alpha, radius)

    def alpha_at(self, t):
        """Learning rate at step ``t`` (0-based): ``alpha0 (T - t) / T``."""
        t = np.asarray(t, dtype=float)
        return self.alpha * (self.rlen - t) / self.rlen

    def radius_at(self, t):
        """Neighbourhood radius at step ``t`` (0-based): ``1 + (r0 - 1) (T - t) / T``."""
        t = np.asarray(t, dtype=float)
        return 1.0 + (self.radius - 1.0) * (self.rlen - t) / self.rlen


@dataclass(frozen=True)
class EpochSchedule:
    """An ordering phase and a fine-tuning phase whose total length is given in epochs.

    The defaults follow the recipe the thesis prints for its own maps (Sect. 4.4: ordering
    4,000 steps with eta 0.2 and a radius equal to the map's shorter side, r_t = 8 on 14x8 and
    9 on 11x9; fine tuning 40,000 steps with eta 0.04 and r_t = 3; Sect. 5.2.3: 150,000 then
    1,500,000 steps): the first ``ordering_fraction`` = 1/11 of the ``epochs * n_samples``
    steps order the map (``ordering_alpha`` 0.2, ``ordering_radius`` by default the shorter
    side of the map), the rest fine-tune it (``tuning_alpha`` 0.04, ``tuning_radius`` by default
    a third of the shorter side, rounded, at least 1). The lengths are fixed when the training
    set is known, so one schedule serves maps trained on subsets of different sizes (MSOM).
    """

    epochs: float
    ordering_fraction: float = 1 / 11
    ordering_alpha: float = 0.2
    tuning_alpha: float = 0.04
    ordering_radius: float | None = None
    tuning_radius: float | None = None

    def __post_init__(self):
        if not (np.isfinite(self.epochs) and self.epochs > 0):
            raise ValueError(f"epochs must be a positive number, got {self.epochs!r}")
        if not (0.0 < self.ordering_fraction < 1.0):
            raise ValueError(
                f"ordering_fraction must lie in (0, 1), got {self.ordering_fraction!r}")

    def radii(self, xdim: int, ydim: int) -> tuple[float, float]:
        """Initial radii ``(ordering, tuning)`` for an ``xdim x ydim`` map."""
        short = min(xdim, ydim)
        r0 = float(short) if self.ordering_radius is None else self.ordering_radius
        r1 = float(max(1, round(short / 3))) if self.tuning_radius is None else self.tuning_radius
        return r0, r1

    def phases(self, n_samples: int, xdim: int, ydim: int) -> tuple[Phase, Phase]:
        """The two phases for a training set of ``n_samples`` vectors and an ``xdim x ydim`` map."""
        n_steps = max(2, int(round(self.epochs * n_samples)))
        r0, r1 = self.radii(xdim, ydim)
        n_order = min(n_steps - 1, max(1, int(round(self.ordering_fraction * n_steps))))
        return (Phase(n_order, self.ordering_alpha, r0),
                Phase(n_steps - n_order, self.tuning_alpha, r1))


def default_phases(xdim: int, ydim: int, n_steps: int | None = None) -> tuple[Phase, Phase]:
    """The two-phase schedule of :class:`EpochSchedule` over ``n_steps`` steps.

    Without ``n_steps`` the length follows Kohonen's rule of thumb, 500 steps per unit in fine
    tuning (and a tenth of that in ordering).
    """
    if n_steps is None:
        n_steps = 550 * xdim * ydim
    if n_steps < 2:
        raise ValueError(f"n_steps must be >= 2 for two phases, got {n_steps}")
    return EpochSchedule(1.0).phases(n_steps, xdim, ydim)


def lattice_positions(xdim: int, ydim: int, topology: str = "rect") -> np.ndarray:
    """Positions ``r_i`` of the units in the lattice plane, shape ``(xdim * ydim, 2)``.

    Rectangular: unit (x, y) sits at (x, y). Hexagonal: odd rows are shifted right by 0.5 and
    rows are ``sqrt(0.75)`` apart.
    """
    _check_lattice(xdim, ydim, topology)
    y, x = np.divmod(np.arange(xdim * ydim), xdim)
    pos = np.column_stack([x, y]).astype(float)
    if topology == "hexa":
        pos[:, 0] += 0.5 * (y % 2)
        pos[:, 1] *= np.sqrt(0.75)
    return pos


def _check_lattice(xdim, ydim, topology):
    for name, v in (("xdim", xdim), ("ydim", ydim)):
        if not isinstance(v, Integral) or isinstance(v, bool) or v < 1:
            raise ValueError(f"{name} must be a positive integer, got {v!r}")
    if topology not in TOPOLOGIES:
        raise ValueError(f"topology must be one of {TOPOLOGIES}, got {topology!r}")


class SOM(ClassNamePrefixFeaturesOutMixin, TransformerMixin, ClusterMixin, BaseEstimator):
    """A self-organizing map with SOM_PAK 3.1 training rules, as a scikit-learn estimator.

    Unsupervised, it is a clusterer and a transformer: :meth:`fit` trains the map,
    :meth:`predict` (and ``fit_predict``) gives every row's best-matching unit, as ``KMeans``
    gives its nearest centre, and :meth:`transform` its distances to every unit. Calibrated
    with :meth:`label` (Sect. 3.1.1, "Map labeling"), it classifies: :meth:`classify` (the
    winner's label) and :meth:`predict_label` (the nearest labelled unit's).

    Parameters
    ----------
    xdim, ydim : int, default 6 and 4
        Lattice size (columns, rows); ``xdim * ydim`` units (the default is the chapter 5 map).
        A unit that wins no sample leaves a gap in the cluster indices.
    topology : {"rect", "hexa"}
        Rectangular or hexagonal lattice.
    neighborhood : {"bubble", "gaussian"}
        Eq. 3.3 or Eq. 3.4.
    phases : sequence of Phase or (rlen, alpha, radius), or EpochSchedule, optional
        Training phases run in turn by :meth:`fit`; an :class:`EpochSchedule` sets their
        lengths from the training set's size; default :func:`default_phases`.
    order : {"shuffle", "cyclic", "random"}
        How samples are drawn: a new permutation each epoch, the data in their given order
        restarting at each phase (SOM_PAK without ``-rand``), or independent draws.
    dtype : {"float64", "float32"}
        Arithmetic of the codebook. ``"float32"`` with ``order="cyclic"`` follows SOM_PAK 3.1.
    random_state : int, numpy.random.Generator or None
        Seed of the initialisation and of the sample order.

    Attributes
    ----------
    codebook_ : ndarray, shape (xdim * ydim, n_features)
        Unit weights, row by row with x fastest.
    labels_ : ndarray of int, shape (n_samples,)
        The best-matching unit of every training row (scikit-learn's clusterer attribute).
    n_features_in_ : int
    classes_, label_index_, second_label_index_, hits_ : set by :meth:`label`
        The label values, the label index of every unit (-1: never won), the label with the
        second most hits (-1: none; Sect. 4.3.2 draws it to show overlaps) and the hit counts
        ``hits_[unit, label]``.
    """

    def __init__(
        self,
        xdim: int = 6,
        ydim: int = 4,
        *,
        topology: str = "rect",
        neighborhood: str = "bubble",
        phases: Sequence[Phase | tuple] | EpochSchedule | None = None,
        order: str = "shuffle",
        dtype: str = "float64",
        random_state=None,
    ):
        self.xdim = xdim
        self.ydim = ydim
        self.topology = topology
        self.neighborhood = neighborhood
        self.phases = phases
        self.order = order
        self.dtype = dtype
        self.random_state = random_state

    def _validate(self):
        _check_lattice(self.xdim, self.ydim, self.topology)
        if self.neighborhood not in NEIGHBORHOODS:
            raise ValueError(
                f"neighborhood must be one of {NEIGHBORHOODS}, got {self.neighborhood!r}")
        if self.order not in ORDERS:
            raise ValueError(f"order must be one of {ORDERS}, got {self.order!r}")
        try:
            ok = np.dtype(self.dtype) in (np.float32, np.float64)
        except TypeError:
            ok = False
        if not ok:
            raise ValueError(f"dtype must be 'float32' or 'float64', got {self.dtype!r}")

    def _phases(self, phases, n_samples):
        phases = self.phases if phases is None else phases
        if phases is None:
            return list(default_phases(self.xdim, self.ydim))
        if isinstance(phases, EpochSchedule):
            return list(phases.phases(n_samples, self.xdim, self.ydim))
        out = [p if isinstance(p, Phase) else Phase(*p) for p in phases]
        if not out:
            raise ValueError("phases must hold at least one training phase")
        return out

    @property
    def n_units(self) -> int:
        return self.xdim * self.ydim

    # ------------------------------------------------------------------ lattice
    def positions(self) -> np.ndarray:
        """Lattice positions ``r_i`` of the units, shape ``(n_units, 2)``."""
        return lattice_positions(self.xdim, self.ydim, self.topology)

    def unit_xy(self) -> np.ndarray:
        """Integer lattice indices ``(x, y)`` of every unit, shape ``(n_units, 2)``."""
        y, x = np.divmod(np.arange(self.n_units), self.xdim)
        return np.column_stack([x, y])

    def lattice_distances(self) -> np.ndarray:
        """Euclidean distances ``|r_c - r_i|`` between all pairs of units."""
        p = self.positions()
        return np.sqrt(((p[:, None, :] - p[None, :, :]) ** 2).sum(-1))

    # ------------------------------------------------------------------ training
    def _rng(self):
        if getattr(self, "_generator", None) is None:
            self._generator = check_random_state(self.random_state)
        return self._generator

    def init_codebook(self, X) -> SOM:
        """Random initial codebook, uniform in the bounding box of ``X`` (SOM_PAK ``randinit``)."""
        self._validate()
        X = validate_data(self, X, dtype=(np.float64, np.float32))
        lo, hi = X.min(axis=0), X.max(axis=0)
        u = self._rng().random((self.n_units, X.shape[1]))
        self.codebook_ = (lo + u * (hi - lo)).astype(self.dtype)
        return self

    def set_codebook(self, codebook) -> SOM:
        """Use ``codebook`` (shape ``(n_units, dim)``) as the current weights."""
        self._validate()
        cb = as_finite_2d(codebook, "codebook")
        if cb.shape[0] != self.n_units:
            raise ValueError(
                f"codebook must have {self.n_units} rows for a {self.xdim}x{self.ydim} map, "
                f"got shape {cb.shape}")
        self.codebook_ = np.array(cb, dtype=self.dtype)
        self.n_features_in_ = cb.shape[1]
        return self

    def fit(self, X, y=None) -> SOM:
        """Initialise the codebook at random from ``X`` and run every training phase.

        ``y`` is ignored (unsupervised); use :meth:`label` to calibrate the map. Sets
        ``labels_``, the winner of every training row.
        """
        self._generator = None
        self._validate()
        self._phases(None, 1)  # refuse a bad schedule before any work
        X = validate_data(self, X, dtype=(np.float64, np.float32))
        for name in ("classes_", "label_index_", "second_label_index_", "hits_"):
            self.__dict__.pop(name, None)  # a refit forgets an earlier calibration
        self.init_codebook(X)
        self.train(X)
        self.labels_ = self.winners(X)
        return self

    def train(self, X, phases=None) -> SOM:
        """Train from the current codebook (retraining), running ``phases`` or ``self.phases``."""
        self._check_fitted()
        X = self._check_X(X)
        data = np.ascontiguousarray(X, dtype=self.codebook_.dtype)
        dist = np.ascontiguousarray(self.lattice_distances(), dtype=self.codebook_.dtype)
        nb = _k.BUBBLE if self.neighborhood == "bubble" else _k.GAUSSIAN
        cb = np.ascontiguousarray(self.codebook_)
        phases = self._phases(phases, len(data))
        if self.neighborhood == "gaussian" and any(ph.radius <= 0 for ph in phases):
            raise ValueError("a Gaussian neighbourhood (Eq. 3.4) divides by the radius: every "
                             f"Phase.radius must be > 0, got {[ph.radius for ph in phases]}")
        for ph in phases:
            order = self._sample_order(len(data), ph.rlen)
            _k.train_phase(cb, data, order, dist, float(ph.alpha), float(ph.radius), nb)
        if not np.all(np.isfinite(cb)):
            raise FloatingPointError("SOM training produced non-finite weights")
        self.codebook_ = cb
        return self

    def _sample_order(self, n, rlen):
        if self.order == "cyclic":
            return np.arange(rlen, dtype=np.int64) % n
        rng = self._rng()
        if self.order == "random":
            return rng.integers(0, n, size=rlen, dtype=np.int64)
        n_epochs = -(-rlen // n)
        return np.concatenate([rng.permutation(n) for _ in range(n_epochs)])[:rlen].astype(
            np.int64)

    # ------------------------------------------------------------------ mapping
    def _check_fitted(self):
        check_is_fitted(self, "codebook_", msg="this SOM has no codebook yet: call fit() or "
                        "set_codebook() first")

    def _check_X(self, X):
        self._check_fitted()
        return validate_data(self, X, reset=False, dtype=(np.float64, np.float32))

    @property
    def _n_features_out(self) -> int:
        return self.n_units

    def predict(self, X) -> np.ndarray:
        """The best-matching unit of every row of ``X`` (the cluster index; see :meth:`winners`).

        For the label of a calibrated map use :meth:`classify` or :meth:`predict_label`.
        """
        return self.winners(X)

    def transform(self, X) -> np.ndarray:
        """Distances of every row of ``X`` to every unit, shape ``(n_samples, n_units)``."""
        return self.distances(X)

    def _best_two(self, X):
        X = self._check_X(X)
        n = len(X)
        first = np.empty(n, np.int64)
        second = np.empty(n, np.int64)
        dist = np.empty(n, np.float64)
        cb = np.ascontiguousarray(self.codebook_)
        _k.best_two(cb, np.ascontiguousarray(X, dtype=cb.dtype), first, dist, second)
        if not np.all(np.isfinite(dist)):
            raise ValueError(f"X is too large for the distance computation in "
                             f"{cb.dtype} (largest |x| {float(np.abs(X).max()):.3g}): scale "
                             "the data first")
        return first, dist, second

    def winners(self, X) -> np.ndarray:
        """Best-matching unit of every row of ``X`` (Eq. 3.1; ties go to the lowest index)."""
        return self._best_two(X)[0]

    def winner_distances(self, X) -> tuple[np.ndarray, np.ndarray]:
        """``(winners, distances)``: each row's best-matching unit and its Euclidean distance."""
        w, d, _ = self._best_two(X)
        return w, d

    def score(self, X, y=None) -> float:
        """Minus the quantization error of ``X`` (higher is better, as ``KMeans.score``);
        ``y`` is ignored."""
        return -self.quantization_error(X)

    def quantization_error(self, X) -> float:
        """Mean Euclidean distance from each row of ``X`` to its best-matching unit."""
        return float(self._best_two(X)[1].mean())

    def topographic_error(self, X) -> float:
        """Share of rows whose two best-matching units are not lattice neighbours (distance 1)."""
        first, _, second = self._best_two(X)
        if self.n_units < 2:
            return 0.0
        d = self.lattice_distances()[first, second]
        return float(np.mean(d > 1.0 + 1e-9))

    def distances(self, X) -> np.ndarray:
        """Euclidean distances ``|w_i - x|`` of every row of ``X`` to every unit, (n, n_units)."""
        X = self._check_X(X)
        cb = self.codebook_.astype(float)
        with np.errstate(over="ignore", invalid="ignore"):
            d2 = (X**2).sum(1)[:, None] - 2.0 * X @ cb.T + (cb**2).sum(1)[None, :]
        if not np.all(np.isfinite(d2)):
            raise ValueError(f"X is too large for the distance computation (largest |x| "
                             f"{float(np.abs(X).max()):.3g}): scale the data first")
        return np.sqrt(np.maximum(d2, 0.0))

    def activations(self, X, sigma: float = 0.5) -> np.ndarray:
        """Unit activations ``exp(-|w_i - x| / (2 sigma^2))`` (Eq. 4.1 as printed), (n, n_units)."""
        if not (isinstance(sigma, Real) and sigma > 0 and np.isfinite(sigma)):
            raise ValueError(f"sigma must be a positive finite number, got {sigma!r}")
        return np.exp(-self.distances(X) / (2.0 * sigma**2))

    # ------------------------------------------------------------------ labelling
    def label(self, X, y, ties: str = "auto") -> SOM:
        """Label every unit by the label that wins it most often (Sect. 3.1.1, "Map labeling").

        Hit counts are kept in ``hits_`` (shape ``(n_units, n_classes)``); units that never win
        get label index -1. ``ties`` says which of several labels with the same top count a
        unit takes:

        - ``"sompak"``: the one that reached that count first, the rows taken in the given
          order, as SOM_PAK 3.1's ``vcal`` does (:func:`replica.learning.sompak.vcal_labels`);
        - ``"sorted"``: the first in ``classes_`` (sorted);
        - ``"auto"`` (default): ``"sompak"`` for a map trained as SOM_PAK is
          (``order="cyclic"``), ``"sorted"`` otherwise.
        """
        if ties not in ("auto", "sompak", "sorted"):
            raise ValueError(f"ties must be 'auto', 'sompak' or 'sorted', got {ties!r}")
        if ties == "auto":
            ties = "sompak" if self.order == "cyclic" else "sorted"
        X = self._check_X(X)
        y = np.asarray(y)
        if y.ndim != 1 or len(y) != len(X):
            raise ValueError(f"y must be 1-D with {len(X)} entries, got shape {y.shape}")
        if y.dtype.kind == "f" and not np.all(np.isfinite(y)):
            raise ValueError("y contains NaN or infinite labels")
        if y.dtype.kind == "O" and any(v is None or (isinstance(v, float) and v != v)
                                       for v in y):
            raise ValueError("y contains missing labels (None or NaN)")
        classes, yi = np.unique(y, return_inverse=True)
        w = self.winners(X)
        hits = np.zeros((self.n_units, len(classes)), dtype=np.int64)
        np.add.at(hits, (w, yi), 1)
        if ties == "sompak":

            lists = vcal_hitlists(w, yi, len(classes), n_units=self.n_units)
            index = np.array([h[0] if len(h) else -1 for h in lists], dtype=np.int64)
            second = np.array([h[1] if len(h) > 1 else -1 for h in lists], dtype=np.int64)
        else:
            index = labels_from_hits(hits)
            second = second_labels_from_hits(hits)
        self.classes_, self.hits_ = classes, hits
        self.label_index_ = index
        self.second_label_index_ = second
        return self

    def hit_counts(self, X, y_index, n_classes: int) -> np.ndarray:
        """``hits[unit, k]``: how often a row of class index ``k`` has ``unit`` as its winner."""
        w = self.winners(X)
        hits = np.zeros((self.n_units, n_classes), dtype=np.int64)
        np.add.at(hits, (w, np.asarray(y_index)), 1)
        return hits

    @property
    def unit_labels_(self) -> np.ndarray:
        """The label value of every unit (``None`` where the unit never won), object array."""
        self._check_labelled()
        out = np.empty(self.n_units, dtype=object)
        ok = self.label_index_ >= 0
        out[ok] = self.classes_[self.label_index_[ok]]
        return out

    def _check_labelled(self):
        self._check_fitted()
        if getattr(self, "label_index_", None) is None:
            raise NotFittedError("this SOM is not labelled yet: call label(X, y) first")

    def predict_label(self, X) -> np.ndarray:
        """Label of the nearest *labelled* unit for every row of ``X`` (calibrated SOM)."""
        self._check_labelled()
        d = self.distances(X)
        ok = self.label_index_ >= 0
        if not ok.any():
            raise ValueError("no unit of this SOM carries a label: label(X, y) found no hits")
        d[:, ~ok] = np.inf
        return self.classes_[self.label_index_[np.argmin(d, axis=1)]]

    def classify(self, X, unknown=None) -> np.ndarray:
        """The winner's label for every row of ``X``, ``unknown`` where the winner has none.

        The winner-label rule of Sect. 4.3.2 ("an uncertain response occurs when that unit is
        unlabeled"), unlike :meth:`predict_label`, which falls back on the nearest labelled
        unit.
        """
        self._check_labelled()
        lab = self.label_index_[self.winners(X)]
        out = np.empty(len(lab), dtype=object)
        out[:] = unknown
        out[lab >= 0] = self.classes_[lab[lab >= 0]]
        return out

    def collective_output(self, X, sigma: float = 0.2) -> np.ndarray:
        """Eq. 4.2: ``sum_i hit_i exp(-|w_i - x| / (2 sigma^2))``, shape ``(n, n_classes)``.

        The hit vectors of all units weighted by their activations; its largest component
        gives the state and its size the confidence (Sect. 4.3.5).
        """
        self._check_labelled()
        return self.activations(X, sigma) @ self.hits_

    def predict_collective(self, X, sigma: float = 0.2) -> np.ndarray:
        """The state of the largest component of :meth:`collective_output` (never unknown)."""
        return self.classes_[np.argmax(self.collective_output(X, sigma), axis=1)]

    def unknown_state(self, X, threshold: float) -> np.ndarray:
        """Eq. 4.3: True where even the winner is farther than ``threshold`` from the input,
        ``min_i |x - w_i| > threshold`` (an *unknown state* warning)."""
        if not (isinstance(threshold, Real) and threshold >= 0):
            raise ValueError(f"threshold must be a number >= 0, got {threshold!r}")
        return self.winner_distances(X)[1] > threshold

    # ------------------------------------------------------------------ monitoring
    def mean_activation(self, X, y, sigma: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
        """``(classes, A)`` with ``A[k, i]`` the mean activation of unit ``i`` over class ``k``."""
        y = np.asarray(y)
        act = self.activations(X, sigma)
        if y.ndim != 1 or len(y) != len(act):
            raise ValueError(f"y must be 1-D with {len(act)} entries, got shape {y.shape}")
        classes, yi = np.unique(y, return_inverse=True)
        A = np.vstack([act[yi == k].mean(axis=0) for k in range(len(classes))])
        return classes, A

    def region_map(self, X, y, sigma: float = 0.5, tau: float = 0.7):
        """``(classes, R)``: ``R[k, i]`` is True where unit ``i``'s mean activation on class ``k``
        exceeds ``tau`` (Sect. 4.3.1); a unit in several regions is an overlapping unit."""
        if not (0.0 < tau < 1.0):
            raise ValueError(f"tau must lie in (0, 1), got {tau!r}")
        classes, A = self.mean_activation(X, y, sigma)
        return classes, A > tau

    def umatrix(self) -> np.ndarray:
        """U-matrix: mean codebook distance of each unit to its lattice neighbours, (ydim, xdim)."""
        self._check_fitted()
        nb = (self.lattice_distances() <= 1.0 + 1e-9) & ~np.eye(self.n_units, dtype=bool)
        cb = self.codebook_.astype(float)
        D = np.sqrt(((cb[:, None, :] - cb[None, :, :]) ** 2).sum(-1))
        u = np.array([D[i, nb[i]].mean() if nb[i].any() else 0.0 for i in range(self.n_units)])
        return u.reshape(self.ydim, self.xdim)


def second_labels_from_hits(hits: np.ndarray) -> np.ndarray:
    """The label index with the second most hits per unit; -1 where no second label has hits."""
    if hits.shape[1] < 2:
        return np.full(hits.shape[0], -1)
    order = np.argsort(-hits, axis=1, kind="stable")
    second = order[:, 1].copy()
    second[hits[np.arange(len(hits)), second] == 0] = -1
    return second


def labels_from_hits(hits: np.ndarray) -> np.ndarray:
    """Majority label index per unit from a hit-count matrix; -1 for units with no hits."""
    lab = np.argmax(hits, axis=1)
    lab[hits.sum(axis=1) == 0] = -1
    return lab


def read_cod(path, *, numeric_labels: bool = False) -> tuple[SOM, list | None]:
    """``(som, labels)`` from a SOM_PAK codebook file (:func:`replica.learning.sompak.
    read_codebook`): the map carries the codebook and is set up as SOM_PAK trains
    (``order="cyclic"``, float32), so that training on it and labelling it follow SOM_PAK
    (:meth:`SOM.label` breaks ties as ``vcal`` does). ``labels``: the units' labels in the
    file, None when it has none."""
    cod = read_codebook(path, numeric_labels=numeric_labels)
    som = SOM(cod.xdim, cod.ydim, topology=cod.topology, neighborhood=cod.neighborhood,
              order="cyclic", dtype="float32").set_codebook(cod.vectors)
    return som, cod.labels
