"""Hybrid learning with multiple SOMs, MSOM (thesis Sect. 3.2).

One SOM is trained, unsupervised, on the training samples of each class (Sect. 3.2.2, steps 1-2).
The units are then labelled (step 3) either

* ``"separate"``: every unit of map ``M_i`` carries class ``i``, so a sample goes to the class
  whose map holds its best-matching unit (Eq. 3.6)::

      min_{u in M_i} |x - u| < min_{v in M_j} |x - v|   for all j != i

  (MSOM(1) in Table 3.1); or
* ``"joint"``: all maps together are labelled by hit counts with all the training data, the
  labelling of Sect. 3.1.1 (MSOM(2)). A unit that no training sample wins stays unlabelled and
  classification uses the nearest labelled unit.

Classification presents a sample to all maps together: the best-matching labelled unit of all
maps gives the class.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from replica._validation import check_classifier_fit, check_random_state
from replica.learning.som import SOM, labels_from_hits

LABELINGS = ("joint", "separate")

__all__ = ["MultiSOMClassifier"]


class MultiSOMClassifier(ClassifierMixin, BaseEstimator):
    """MSOM: one self-organizing map per class, labelled separately or jointly.

    Parameters
    ----------
    xdim, ydim : int
        Size of every class map.
    labeling : {"joint", "separate"}
        MSOM(2) or MSOM(1) of the thesis.
    topology, neighborhood, phases, order, dtype
        As for :class:`replica.learning.som.SOM`; an :class:`replica.learning.som.EpochSchedule`
        sets each map's training length from the size of its class subset.
    random_state : int, numpy.random.Generator or None
        Seeds the maps, one independent child stream per class.

    Attributes
    ----------
    classes_ : ndarray
        The class values, sorted.
    maps_ : list of SOM
        The trained map of each class, in the order of ``classes_``.
    codebook_ : ndarray, shape (n_classes * xdim * ydim, dim)
        All units of all maps, map by map.
    unit_map_ : ndarray of int
        Index into ``classes_`` of the map each unit belongs to.
    label_index_ : ndarray of int
        Label (index into ``classes_``) of each unit; -1 for a unit left unlabelled.
    labeling_ : str
        The labelling in force (see :meth:`relabel`).
    hits_ : ndarray, shape (n_units, n_classes)
        Hit counts of the joint labelling (all zeros for separate labelling).
    """

    def __init__(
        self,
        xdim: int = 6,
        ydim: int = 6,
        *,
        labeling: str = "joint",
        topology: str = "rect",
        neighborhood: str = "bubble",
        phases=None,
        order: str = "shuffle",
        dtype: str = "float64",
        random_state=None,
    ):
        self.xdim = xdim
        self.ydim = ydim
        self.labeling = labeling
        self.topology = topology
        self.neighborhood = neighborhood
        self.phases = phases
        self.order = order
        self.dtype = dtype
        self.random_state = random_state

    def _map(self, seed) -> SOM:
        return SOM(self.xdim, self.ydim, topology=self.topology, neighborhood=self.neighborhood,
                   phases=self.phases, order=self.order, dtype=self.dtype, random_state=seed)

    def fit(self, X, y) -> MultiSOMClassifier:
        """Split ``(X, y)`` by class, train one SOM on each subset, then label the units."""
        if self.labeling not in LABELINGS:
            raise ValueError(f"labeling must be one of {LABELINGS}, got {self.labeling!r}")
        X, y, classes, yi = check_classifier_fit(self, X, y)
        rng = check_random_state(self.random_state)
        seeds = rng.spawn(len(classes))
        self.classes_ = classes
        self.maps_ = [self._map(seeds[k]).fit(X[yi == k]) for k in range(len(classes))]
        self.codebook_ = np.vstack([m.codebook_ for m in self.maps_]).astype(float)
        n = self.xdim * self.ydim
        self.unit_map_ = np.repeat(np.arange(len(classes)), n)
        return self.relabel(X, y)

    def relabel(self, X, y, labeling: str | None = None) -> MultiSOMClassifier:
        """Label the trained units again, by ``labeling`` (default: ``self.labeling``).

        Lets one set of trained maps give both MSOM(1) and MSOM(2), as in Table 3.1; the
        labelling in force is kept in ``labeling_`` (the ``labeling`` parameter is unchanged).
        """
        self._check_fitted()
        labeling = self.labeling if labeling is None else labeling
        if labeling not in LABELINGS:
            raise ValueError(f"labeling must be one of {LABELINGS}, got {labeling!r}")
        self.labeling_ = labeling
        X = self._check_X(X)
        y = np.asarray(y)
        if y.ndim != 1 or len(y) != len(X):
            raise ValueError(f"y must be 1-D with {len(X)} entries, got shape {y.shape}")
        known = np.isin(y, self.classes_)
        if not known.all():
            raise ValueError(f"y holds classes the maps were not trained on: "
                             f"{sorted(set(y[~known].tolist()))}")
        yi = np.searchsorted(self.classes_, y)
        self.hits_ = np.zeros((len(self.codebook_), len(self.classes_)), dtype=np.int64)
        if labeling == "separate":
            self.label_index_ = self.unit_map_.copy()
        else:
            np.add.at(self.hits_, (self._nearest(X), yi), 1)
            self.label_index_ = labels_from_hits(self.hits_)
        return self

    def _check_fitted(self):
        check_is_fitted(self, "codebook_")

    def _check_X(self, X):
        self._check_fitted()
        return validate_data(self, X, reset=False, dtype=np.float64)

    def _nearest(self, X, mask=None):
        cb = self.codebook_
        d2 = (X**2).sum(1)[:, None] - 2.0 * X @ cb.T + (cb**2).sum(1)[None, :]
        if mask is not None:
            d2[:, ~mask] = np.inf
        return np.argmin(d2, axis=1)

    def winners(self, X) -> np.ndarray:
        """Index (into ``codebook_``) of the best-matching unit of all maps for each row."""
        return self._nearest(self._check_X(X))

    def predict(self, X) -> np.ndarray:
        """Class of the best-matching labelled unit of all maps for each row of ``X``."""
        X = self._check_X(X)
        ok = self.label_index_ >= 0
        return self.classes_[self.label_index_[self._nearest(X, ok)]]

