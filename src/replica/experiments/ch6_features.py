"""The states of the beyond-the-thesis learners (:mod:`replica.experiments.ch6`): a uniform
grid and k-means over the torques in place of the SOM, and the state of an automaton that
reads the SOM winners of a trial, with a perception that remembers the trial's readings."""

from __future__ import annotations

import numpy as np

from replica.agent import N_UNITS, LocationRegions, SOMFeatures
from replica.learning import automata

__all__ = ["GRID_SHAPE", "GridFeatures", "KMeansFeatures", "AutomatonFeatures",
           "HistoryPerception", "ResettingEnv"]

#: cells of the uniform torque grid per channel (Mx, My, Mz): 4 x 3 x 2 = 24, the SOM's units;
#: Mz, the smallest and least informative channel of chapter 5's diagnostics, gets the fewest
GRID_SHAPE = (4, 3, 2)


class GridFeatures:
    """A uniform grid over the torques ``(Mx, My, Mz)``: ``shape[c]`` equal cells per channel
    between ``low[c]`` and ``high[c]``, the outer cells open-ended; feature
    ``(i_x * shape[1] + i_y) * shape[2] + i_z``.

    :meth:`fit` takes the range from the 1st and 99th percentiles of training torques."""

    def __init__(self, shape=GRID_SHAPE, low=None, high=None):
        shape = tuple(int(n) for n in shape)
        if len(shape) != 3 or min(shape) < 1:
            raise ValueError(f"shape must be 3 positive cell counts, got {shape!r}")
        self.shape = shape
        self.low = None if low is None else np.asarray(low, dtype=float)
        self.high = None if high is None else np.asarray(high, dtype=float)
        if self.low is not None:
            self._check_range()

    def _check_range(self):
        if (self.low.shape != (3,) or self.high.shape != (3,)
                or not np.all(np.isfinite(self.low)) or not np.all(self.high > self.low)):
            raise ValueError(f"low and high must be 3 finite numbers with high > low, got "
                             f"{self.low!r} and {self.high!r}")

    def fit(self, X) -> GridFeatures:
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != 3 or len(X) < 2 or not np.all(np.isfinite(X)):
            raise ValueError(f"X must be finite torques of shape (n >= 2, 3), got {X.shape}")
        self.low, self.high = np.percentile(X, 1, axis=0), np.percentile(X, 99, axis=0)
        self._check_range()
        return self

    @property
    def n_features(self) -> int:
        return int(np.prod(self.shape))

    def settings(self) -> dict:
        return {"kind": "grid", "shape": list(self.shape), "low": self.low.tolist(),
                "high": self.high.tolist()}

    def transform(self, torques) -> np.ndarray:
        """The cell of each row of ``torques`` (n, 3)."""
        if self.low is None:
            raise ValueError("the grid has no range: fit it or give low and high")
        t = np.asarray(torques, dtype=float)
        n = np.asarray(self.shape)
        idx = np.floor((t - self.low) / (self.high - self.low) * n).astype(np.int64)
        idx = np.clip(idx, 0, n - 1)
        return (idx[:, 0] * n[1] + idx[:, 1]) * n[2] + idx[:, 2]

    def __call__(self, torque) -> int:
        t = np.asarray(torque, dtype=float)
        if t.shape != (3,) or not np.isfinite(t).all():
            raise ValueError(f"torque must be 3 finite numbers (Mx, My, Mz), got {t.tolist()}")
        return int(self.transform(t[None, :])[0])


class KMeansFeatures:
    """The nearest of k centres found by scikit-learn's ``KMeans`` over training torques.

    The fit runs on one thread: KMeans sums over chunks in parallel, and a different thread
    count moves the centres in their last digits."""

    def __init__(self, n_clusters: int = N_UNITS, random_state=0):
        self.n_clusters = n_clusters
        self.random_state = random_state
        self.centres = None

    def fit(self, X) -> KMeansFeatures:
        from sklearn.cluster import KMeans
        from threadpoolctl import threadpool_limits

        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != 3 or not np.all(np.isfinite(X)):
            raise ValueError(f"X must be finite torques of shape (n, 3), got {X.shape}")
        with threadpool_limits(1):
            km = KMeans(self.n_clusters, n_init=10, random_state=self.random_state).fit(X)
        self.centres = km.cluster_centers_
        return self

    @property
    def n_features(self) -> int:
        return int(self.n_clusters)

    def settings(self) -> dict:
        return {"kind": "kmeans", "centres": None if self.centres is None
                else self.centres.tolist()}

    def __call__(self, torque) -> int:
        if self.centres is None:
            raise ValueError("fit the k-means features before using them")
        t = np.asarray(torque, dtype=float)
        if t.shape != (3,) or not np.isfinite(t).all():
            raise ValueError(f"torque must be 3 finite numbers (Mx, My, Mz), got {t.tolist()}")
        d = self.centres - t
        return int(np.argmin(np.einsum("ij,ij->i", d, d)))


class AutomatonFeatures:
    """The state of an automaton that reads the SOM winner of each reading of a trial.

    Before the first reading of a trial the automaton is in its initial state (:meth:`reset`);
    each reading's winner takes it along its transition. A transition the automaton has no
    entry for re-synchronises as if the trial had started at that winner, and failing that goes
    to an extra *unknown* state (:func:`replica.learning.automata.transition_table_for_learning`),
    so there are ``n_states + 1`` features. The feature is the state after the current reading: what
    the network's hidden state, partitioned, keeps of the winners so far.
    """

    def __init__(self, automaton: automata.Automaton, winner: SOMFeatures):
        if not isinstance(automaton, automata.Automaton):
            raise TypeError(f"automaton must be a replica.learning.Automaton, got "
                            f"{type(automaton).__name__}")
        if len(automaton.alphabet) != winner.n_features:
            raise ValueError(f"the automaton reads {len(automaton.alphabet)} symbols, the map "
                             f"has {winner.n_features} units")
        table, initial = automata.transition_table_for_learning(automaton, 1)
        self.automaton = automaton
        self.winner = winner
        self._table = table[:, :winner.n_features]
        self._initial = int(initial)
        self._q = self._initial

    @property
    def n_features(self) -> int:
        return int(self._table.shape[0])

    def settings(self) -> dict:
        return {"kind": "automaton", "n_states": int(self.automaton.n_states),
                "winner": self.winner.settings()}

    def reset(self) -> None:
        self._q = self._initial

    def __call__(self, torque) -> int:
        self._q = int(self._table[self._q, self.winner(torque)])
        return self._q


class HistoryPerception:
    """State identification with features that remember the trial's readings: ``features``
    state x location region, like :class:`replica.agent.Perception`.

    :func:`replica.agent.run_trials` asks for the state of an observation twice (as the next
    state of one step and the state of the next); the features read each observation once (an
    observation is known by its time, which grows within a trial). :meth:`reset` starts a
    trial; wrapped in :class:`ResettingEnv`, the environment calls it on every ``reset``.
    """

    def __init__(self, features, regions: LocationRegions):
        self.features = features
        self.regions = regions
        self._last = (None, None)

    @property
    def n_states(self) -> int:
        return self.features.n_features * self.regions.n_regions

    def settings(self) -> dict:
        from replica.agent import settings_of
        return {"features": settings_of(self.features), "regions": settings_of(self.regions)}

    def reset(self) -> None:
        self.features.reset()
        self._last = (None, None)

    def __call__(self, obs: dict) -> int:
        t = float(obs["time"])
        if self._last[0] != t:
            self._last = (t, self.features(obs["torque"]))
        return int(self._last[1] * self.regions.n_regions + self.regions(obs["location"]))


class ResettingEnv:
    """An environment whose ``reset`` also resets a perception's memory (everything else is
    the wrapped environment's)."""

    def __init__(self, env, perception: HistoryPerception):
        self._env = env
        self._perception = perception

    def reset(self, *args, **kwargs):
        self._perception.reset()
        return self._env.reset(*args, **kwargs)

    def __getattr__(self, name):
        return getattr(self._env, name)
