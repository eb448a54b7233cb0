"""The perception-based learning architecture of thesis Fig. 5.3, as parts that can be swapped.

Each perception-action cycle of a trial (Sect. 5.3.1) goes through:

1. *signal processing*: the filtered, weight-compensated wrench the cell reports at the end of
   its sensing phase (:mod:`replica.zebra.sensor`, Eq. 5.1);
2. *feature extraction* (:class:`SOMFeatures`): the winner (Eq. 3.1) of a 6x4 hexagonal bubble
   SOM over the three filtered torques (Mx, My, Mz), optionally scaled per channel
   (Sect. 5.2.3);
3. *location features* (:class:`LocationRegions`): the accumulated-motion estimate of the
   position relative to the start, cut into 9 regions by thresholds at -2 and +2 mm in x and
   y, times 3 segments of the rotation over +-14 degrees for the square and the triangle
   (Sects. 5.3.1-5.3.2);
4. *state identification* (:class:`Perception`): the Cartesian product of the two, state
   ``unit * n_regions + region`` (24 x 9 = 216 states for the cylinder, 24 x 27 = 648 for the
   square and the triangle);
5. *state-action learning* (:class:`QLearner`): a look-up table of Q-values initialised to zero,
   updated by Eq. 3.13 with the action-penalty reward -1 and no discount, learning rate by
   Eq. 3.16 (or Eq. 3.18 per trial), Boltzmann choice (Eq. 3.17) at the temperature of
   Eq. 3.18 from Tmax = 75;
6. *control*: the compliant-motion primitives of :class:`replica.zebra.PegInHoleEnv` (8
   directions; plus 2 rotations for the square and the triangle).

A *policy* picks the action from the state: :class:`LearningPolicy` (the learner, learning on
or off), :class:`RandomPolicy` and :class:`FixedPolicy` (any callable), so the comparisons of
Figs. 5.20, 5.26 and 5.32 swap one part. :func:`run_trials` runs the programmed plan of Fig. 5.9
(the environment's ``reset`` is the move to the nominal goal and the guarded move) for a number
of trials, with checkpoints that make an interrupted run resume to the same result: the random
streams of trial ``k`` come from ``numpy.random.SeedSequence(seed, spawn_key=(k,))`` alone.

Chapter 5 prints Tmax = 75 but leaves the other schedule parameters open; they are chapter 3's
(:class:`replica.qlearning.QParams`: alpha0 = 0.5, tau = 300, Tmin = 0.5, beta = 0.992).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
from collections.abc import Callable
from numbers import Integral, Real
from pathlib import Path

import numpy as np
import pandas as pd

from ._validation import check_seed_key
from .qlearning import QParams, boltzmann_probabilities, learning_rate, temperatures
from .som import SOM

__all__ = ["SOMFeatures", "LocationRegions", "Perception", "QLearner", "LearningPolicy",
           "RandomPolicy", "FixedPolicy", "towards_hole", "offset_octant", "perception_for",
           "run_trials",
           "trial_streams", "LOG_COLUMNS", "N_UNITS", "PEG_ACTIONS"]

_CH3 = QParams()
#: the SOM of Sect. 5.3: 6 x 4 units
N_UNITS = 24
#: actions per peg: 8 directions, plus 2 rotations where the peg is not round
PEG_ACTIONS = {"cylinder": 8, "square": 10, "triangle": 10}
#: the columns of a trial log
LOG_COLUMNS = ("trial", "start_dx", "start_dy", "start_yaw", "steps", "time", "success",
               "false_alarms", "temperature")


def _check_positive(name, value, integer=False):
    if integer:
        ok = isinstance(value, Integral) and not isinstance(value, bool) and value >= 1
    else:
        ok = isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value) \
            and value > 0
    if not ok:
        kind = "a positive integer" if integer else "a positive number"
        raise ValueError(f"{name} must be {kind}, got {value!r}")


# ---------------------------------------------------------------------------- features
class SOMFeatures:
    """Feature extraction (Sect. 5.2.3): the winner unit of a trained SOM over the filtered
    torques ``(Mx, My, Mz)``, Eq. 3.1 ``c = argmin_i |w_i - z|``, with the torques scaled
    first, ``z = (x - center) / scale``.

    The thesis leaves the scaling of the map's inputs open. Unscaled, the Euclidean winner
    weighs each torque by its spread; in the cell Mz spreads about a tenth as much as Mx and
    My, so the map all but ignores it (the torque about the hole axis, the one that tells the
    yaw error). The chapter's maps are trained on per-channel standardised torques and keep
    the centre and scale with the codebook (:func:`replica.experiments.ch5.trained_som`).

    Parameters
    ----------
    som : replica.som.SOM
        A trained map whose codebook has 3 columns (the scaled torque space).
    center, scale : array-like (3,), optional
        The scaling of the inputs (default 0 and 1: raw torques in N m).
    """

    n_inputs = 3

    def __init__(self, som: SOM, center=None, scale=None):
        if not isinstance(som, SOM):
            raise TypeError(f"som must be a replica.som.SOM, got {type(som).__name__}")
        cb = getattr(som, "codebook_", None)
        if cb is None:
            raise ValueError("som has no codebook: train it (fit) before using it as a "
                             "feature extractor")
        if cb.ndim != 2 or cb.shape[1] != self.n_inputs:
            raise ValueError(f"som must map the {self.n_inputs} torques (Mx, My, Mz): its "
                             f"codebook has shape {cb.shape}, expected (n_units, 3)")
        c = np.zeros(3) if center is None else np.asarray(center, dtype=float)
        sc = np.ones(3) if scale is None else np.asarray(scale, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ValueError(f"center must be 3 finite numbers, got {center!r}")
        if sc.shape != (3,) or not np.all(np.isfinite(sc)) or np.any(sc <= 0):
            raise ValueError(f"scale must be 3 positive finite numbers, got {scale!r}")
        self.som = som
        self.center = c
        self.scale = sc
        self._cb = np.asarray(cb, dtype=float)

    @property
    def n_features(self) -> int:
        """Number of feature values (the map's units)."""
        return self._cb.shape[0]

    def settings(self) -> dict:
        """What the feature depends on: a hash of the codebook and the input scaling."""
        digest = hashlib.sha256()
        for a in (self._cb, self.center, self.scale):
            digest.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
        return {"kind": "som", "n_units": self.n_features, "sha256": digest.hexdigest()}

    def transform(self, torques) -> np.ndarray:
        """Torques (n, 3) or (3,) in the map's scaled space."""
        return (np.asarray(torques, dtype=float) - self.center) / self.scale

    def __call__(self, torque) -> int:
        """The winner unit of one torque vector (3,)."""
        t = np.asarray(torque, dtype=float)
        if t.shape != (3,) or not np.isfinite(t).all():
            raise ValueError(f"torque must be 3 finite numbers (Mx, My, Mz), got {t.tolist()}")
        d = self._cb - (t - self.center) / self.scale
        return int(np.argmin(np.einsum("ij,ij->i", d, d)))


class LocationRegions:
    """Location features (Sect. 5.3.1): the region of the exploration area the accumulated
    motion estimate lies in.

    The plane is cut at ``thresholds`` (m) on x and on y (thesis: -2 and +2 mm, 9 regions in
    the exploration square); for pegs that are not round the rotation is cut into
    ``n_angle_segments`` equal segments over ``+-angle_range_deg`` (thesis: 3 over +-14
    degrees). Region number ``(angle * ny + iy) * nx + ix``.

    Parameters
    ----------
    thresholds : sequence of float
        Increasing cut points in m, the same on x and y.
    n_angle_segments : int
        1 for the cylinder, 3 for the square and the triangle.
    angle_range_deg : float
        Half-range of the rotation covered by the segments.
    frame_yaw_deg : float
        The location is read in a frame turned by this angle about the vertical (the frame of
        the motion directions); 0 is the robot base frame.
    """

    def __init__(self, thresholds=(-0.002, 0.002), n_angle_segments: int = 1,
                 angle_range_deg: float = 14.0, frame_yaw_deg: float = 0.0):
        t = np.asarray(thresholds, dtype=float)
        if t.ndim != 1 or len(t) < 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise ValueError(f"thresholds must be increasing finite numbers (m), got "
                             f"{thresholds!r}")
        _check_positive("n_angle_segments", n_angle_segments, integer=True)
        _check_positive("angle_range_deg", angle_range_deg)
        if not (isinstance(frame_yaw_deg, Real) and math.isfinite(frame_yaw_deg)):
            raise ValueError(f"frame_yaw_deg must be a finite number, got {frame_yaw_deg!r}")
        self.thresholds = thresholds
        self.n_angle_segments = n_angle_segments
        self.angle_range_deg = angle_range_deg
        self.frame_yaw_deg = frame_yaw_deg
        self._t = t
        a = math.radians(frame_yaw_deg)
        self._rot = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
        self._edges = np.linspace(-angle_range_deg, angle_range_deg, n_angle_segments + 1)[1:-1]

    @property
    def n_cells(self) -> int:
        """Regions per axis of the plane."""
        return len(self._t) + 1

    @property
    def n_regions(self) -> int:
        return self.n_cells ** 2 * self.n_angle_segments

    def settings(self) -> dict:
        """The cut points, angle segments and frame (what the region depends on)."""
        return {"kind": "regions", "thresholds": [float(v) for v in self._t],
                "n_angle_segments": int(self.n_angle_segments),
                "angle_range_deg": float(self.angle_range_deg),
                "frame_yaw_deg": float(self.frame_yaw_deg)}

    def __call__(self, location) -> int:
        """The region of one location ``(dx m, dy m, dyaw degrees)``."""
        loc = np.asarray(location, dtype=float)
        if loc.shape != (3,) or not np.isfinite(loc).all():
            raise ValueError(f"location must be 3 finite numbers (dx m, dy m, dyaw degrees), "
                             f"got {loc.tolist()}")
        xy = self._rot @ loc[:2]
        ix = int(np.searchsorted(self._t, xy[0], side="right"))
        iy = int(np.searchsorted(self._t, xy[1], side="right"))
        ia = int(np.searchsorted(self._edges, loc[2], side="right"))
        return (ia * self.n_cells + iy) * self.n_cells + ix


class Perception:
    """State identification (Sect. 5.2.3): ``state = unit * n_regions + region``, the
    Cartesian product of the SOM winner and the location region.

    Parameters
    ----------
    features : SOMFeatures or any callable torque -> int with ``n_features``
    regions : LocationRegions or any callable location -> int with ``n_regions``
    """

    def __init__(self, features, regions):
        for name, obj, attr in (("features", features, "n_features"),
                                ("regions", regions, "n_regions")):
            if not callable(obj) or not isinstance(getattr(obj, attr, None), Integral):
                raise TypeError(f"{name} must be callable with an integer {attr}, got "
                                f"{type(obj).__name__}")
        self.features = features
        self.regions = regions

    @property
    def n_states(self) -> int:
        return self.features.n_features * self.regions.n_regions

    def settings(self) -> dict:
        """The settings of the features and the regions (see :func:`settings_of`)."""
        return {"features": settings_of(self.features), "regions": settings_of(self.regions)}

    def index(self, unit, region):
        """State of a (unit, region) pair (arrays allowed)."""
        return np.asarray(unit) * self.regions.n_regions + np.asarray(region)

    def decode(self, state):
        """(unit, region) of a state (arrays allowed): the inverse of :meth:`index`."""
        return np.divmod(np.asarray(state), self.regions.n_regions)

    def __call__(self, obs: dict) -> int:
        """The state of one observation of :class:`replica.zebra.PegInHoleEnv`."""
        return int(self.index(self.features(obs["torque"]), self.regions(obs["location"])))


def perception_for(som: SOM, peg: str, frame_yaw_deg: float = 0.0, center=None,
                   scale=None) -> Perception:
    """The thesis's perception for a peg: SOM winner x 9 regions (x 3 angle segments unless
    the peg is the cylinder); ``center`` and ``scale`` are the map's input scaling
    (:class:`SOMFeatures`)."""
    if peg not in PEG_ACTIONS:
        raise ValueError(f"unknown peg {peg!r}; expected one of {sorted(PEG_ACTIONS)}")
    n_seg = 1 if peg == "cylinder" else 3
    return Perception(SOMFeatures(som, center, scale),
                      LocationRegions(n_angle_segments=n_seg, frame_yaw_deg=frame_yaw_deg))


# ---------------------------------------------------------------------------- learning
class QLearner:
    """A look-up table of Q-values (Sect. 5.2.4), zero at the start.

    Update (Eq. 3.13) after taking ``a`` in ``s`` and reading ``s2``::

        Q(s, a) <- (1 - alpha) Q(s, a) + alpha (r + gamma max_v Q(s2, v))

    with no bootstrap when the step ended the task (the hole was found); whether a trial cut
    off by its timeout is terminal is the runner's choice (:func:`run_trials`). The learning
    rate follows ``alpha_rule``:

    - ``"pair"``: Eq. 3.16, ``alpha = alpha0 tau / (tau + n(s, a))`` with ``n`` counting the
      updates of the pair (1 at the first), chapter 3's rule;
    - ``"trial"``: Eq. 3.18 applied to the rate, as chapter 5 says ("the temperature value, as
      well as the learning rate, is updated in accordance to (3.18)"):
      ``alpha(k) = alpha_min + (alpha0 - alpha_min) beta^k`` at trial ``k``, with the
      temperature's ``beta``. The action is drawn with the Boltzmann probabilities of Eq. 3.17,
    ``p(a) ~ exp(Q(s, a) / T)``, at the temperature of trial ``k`` (Eq. 3.18, ``T(0) = Tmax``)::

        T(k) = Tmin + (Tmax - Tmin) beta^k

    Chapter 5 gives Tmax = 75 and leaves the rest open; the defaults of alpha0, tau, Tmin and
    beta are chapter 3's (:class:`replica.qlearning.QParams`).

    Parameters
    ----------
    n_states, n_actions : int
    alpha0, tau : float
        Eq. 3.16.
    gamma : float
        Discount (1: none, Sect. 5.2.4).
    t_max, t_min, beta : float
        Eq. 3.18.
    alpha_rule : {"pair", "trial"}
        The learning-rate schedule (see above).
    alpha_min : float
        The floor of the ``"trial"`` schedule (unused by ``"pair"``).
    reward : float
        The reward of every action (action penalty).

    Attributes
    ----------
    Q_ : ndarray (n_states, n_actions)
    N_ : ndarray (n_states, n_actions), int
        Updates of each pair.
    trials_ : int
        Trials learnt so far (sets the temperature).
    """

    def __init__(self, n_states: int, n_actions: int, *, alpha0: float = _CH3.alpha0,
                 tau: float = _CH3.tau, gamma: float = 1.0, t_max: float = 75.0,
                 t_min: float = _CH3.t_min, beta: float = _CH3.beta, reward: float = -1.0,
                 alpha_rule: str = "pair", alpha_min: float = 0.05):
        _check_positive("n_states", n_states, integer=True)
        if alpha_rule not in ("pair", "trial"):
            raise ValueError(f"alpha_rule must be 'pair' (Eq. 3.16) or 'trial' (Eq. 3.18), "
                             f"got {alpha_rule!r}")
        if not (isinstance(alpha_min, Real) and 0 < alpha_min <= alpha0):
            raise ValueError(f"alpha_min must lie in (0, alpha0 = {alpha0}], got {alpha_min!r}")
        _check_positive("n_actions", n_actions, integer=True)
        # QParams validates the ranges and names the argument
        QParams(alpha0=alpha0, tau=tau, gamma=gamma, t_max=t_max, t_min=t_min, beta=beta,
                reward=reward)
        self.n_states = n_states
        self.n_actions = n_actions
        self.alpha0 = alpha0
        self.tau = tau
        self.gamma = gamma
        self.t_max = t_max
        self.t_min = t_min
        self.beta = beta
        self.reward = reward
        self.alpha_rule = alpha_rule
        self.alpha_min = alpha_min
        self.reset()

    def settings(self) -> dict:
        """The hyperparameters the learning depends on."""
        return {"kind": "qlearner", "n_states": self.n_states, "n_actions": self.n_actions,
                "alpha0": self.alpha0, "tau": self.tau, "gamma": self.gamma,
                "t_max": self.t_max, "t_min": self.t_min, "beta": self.beta,
                "reward": self.reward, "alpha_rule": self.alpha_rule,
                "alpha_min": self.alpha_min}

    def reset(self) -> QLearner:
        """Zero the table, the counts and the trial counter."""
        self.Q_ = np.zeros((self.n_states, self.n_actions))
        self.N_ = np.zeros((self.n_states, self.n_actions), dtype=np.int64)
        self.trials_ = 0
        return self

    def temperature(self, trial: int | None = None) -> float:
        """Eq. 3.18: the temperature of trial ``trial`` (default: the current one)."""
        k = self.trials_ if trial is None else trial
        if k < 0:
            raise ValueError(f"trial must be >= 0, got {k}")
        return float(self.t_min + (self.t_max - self.t_min) * self.beta ** k)

    def learning_rate(self, state: int, action: int) -> float:
        """The rate of the next update of ``(state, action)`` (see ``alpha_rule``)."""
        if self.alpha_rule == "trial":
            return float(self.alpha_min
                         + (self.alpha0 - self.alpha_min) * self.beta ** self.trials_)
        return float(learning_rate(self.alpha0, self.tau, self.N_[state, action] + 1))

    def temperatures(self, n: int) -> np.ndarray:
        """Temperatures of trials 0..n-1 (Eq. 3.18)."""
        return temperatures(self.t_max, self.t_min, self.beta, n)

    @staticmethod
    def _check_index(name, value, n):
        if isinstance(value, bool) or not isinstance(value, Integral) or not 0 <= value < n:
            raise ValueError(f"{name} must be an int in [0, {n}), got {value!r}")

    def probabilities(self, state: int, temperature: float | None = None) -> np.ndarray:
        """Eq. 3.17: Boltzmann probabilities of the actions in ``state``."""
        self._check_index("state", state, self.n_states)
        t = self.temperature() if temperature is None else temperature
        return boltzmann_probabilities(self.Q_[state], t)

    def choose(self, state: int, rng: np.random.Generator,
               temperature: float | None = None) -> int:
        """Draw an action by Eq. 3.17 with one uniform number of ``rng``."""
        p = self.probabilities(state, temperature)
        u = rng.random()
        a = int(np.searchsorted(np.cumsum(p), u * p.sum(), side="right"))
        return min(a, self.n_actions - 1)

    def update(self, state: int, action: int, reward: float, next_state: int | None,
               terminal: bool) -> float:
        """Eq. 3.13 with the rate of ``alpha_rule``; returns the new Q(state, action)."""
        self._check_index("state", state, self.n_states)
        self._check_index("action", action, self.n_actions)
        if not (isinstance(reward, Real) and math.isfinite(reward)):
            raise ValueError(f"reward must be a finite number, got {reward!r}")
        if not terminal and next_state is not None:
            self._check_index("next_state", next_state, self.n_states)
        alpha = self.learning_rate(state, action)
        self.N_[state, action] += 1
        target = reward
        if not terminal:
            if next_state is None:
                raise ValueError("a step that did not end the task needs its next_state")
            target += self.gamma * self.Q_[next_state].max()
        q = self.Q_[state, action]
        self.Q_[state, action] = q + alpha * (target - q)
        return float(self.Q_[state, action])

    def greedy(self) -> np.ndarray:
        """The best action of every state (ties: the lowest action)."""
        return np.argmax(self.Q_, axis=1)

    # checkpoints
    def state_dict(self) -> dict:
        return {"Q": self.Q_.copy(), "N": self.N_.copy(), "trials": self.trials_}

    def load_state_dict(self, d: dict) -> QLearner:
        Q, N = np.asarray(d["Q"], dtype=float), np.asarray(d["N"], dtype=np.int64)
        if Q.shape != (self.n_states, self.n_actions) or N.shape != Q.shape:
            raise ValueError(f"checkpoint tables have shape {Q.shape}, expected "
                             f"{(self.n_states, self.n_actions)}")
        self.Q_, self.N_, self.trials_ = Q.copy(), N.copy(), int(d["trials"])
        return self


class LearningPolicy:
    """The learner as a policy: Boltzmann choice at its current temperature and, with
    ``learn=True``, the Eq. 3.13 update after every action and one trial counted per trial
    (which lowers the temperature). With ``learn=False`` the table, counts and temperature stay
    as they are (the "learnt controller, learning turned off" of Fig. 5.20)."""

    kind = "learning"

    def __init__(self, learner: QLearner, learn: bool = True):
        if not isinstance(learner, QLearner):
            raise TypeError(f"learner must be a QLearner, got {type(learner).__name__}")
        self.learner = learner
        self.learn = bool(learn)

    @property
    def temperature(self) -> float:
        return self.learner.temperature()

    def act(self, state, obs, env, rng) -> int:
        return self.learner.choose(state, rng)

    def observe(self, state, action, reward, next_state, terminal) -> None:
        if self.learn:
            self.learner.update(state, action, reward, next_state, terminal)

    def end_trial(self) -> None:
        if self.learn:
            self.learner.trials_ += 1

    def state_dict(self) -> dict:
        return self.learner.state_dict()

    def settings(self) -> dict:
        return {"learner": self.learner.settings(), "learn": self.learn}

    def load_state_dict(self, d) -> None:
        self.learner.load_state_dict(d)


class RandomPolicy:
    """Uniformly random actions (the thesis's random strategy)."""

    kind = "random"
    temperature = float("inf")

    def __init__(self, n_actions: int):
        _check_positive("n_actions", n_actions, integer=True)
        self.n_actions = n_actions

    def act(self, state, obs, env, rng) -> int:
        return int(rng.integers(self.n_actions))

    def settings(self) -> dict:
        return {"n_actions": int(self.n_actions)}

    def observe(self, *args) -> None:
        pass

    def end_trial(self) -> None:
        pass

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, d) -> None:
        pass


class FixedPolicy(RandomPolicy):
    """A fixed policy from a callable ``rule(state, obs, env) -> action``."""

    kind = "fixed"
    temperature = float("nan")

    def __init__(self, rule: Callable):
        if not callable(rule):
            raise TypeError(f"rule must be callable (state, obs, env) -> action, got "
                            f"{type(rule).__name__}")
        self.rule = rule

    def act(self, state, obs, env, rng) -> int:
        return int(self.rule(state, obs, env))

    def settings(self) -> dict:
        return {"rule": f"{getattr(self.rule, '__module__', '?')}."
                        f"{getattr(self.rule, '__qualname__', type(self.rule).__name__)}"}


def towards_hole(state, obs, env) -> int:
    """An oracle rule for tests: the direction of the 8 nearest to the true hole (or, for the
    square and triangle, the rotation that reduces a yaw error over half a step)."""
    cell = env.cell
    if env.n_actions > 8:
        e = cell.true_yaw_error_deg()
        if abs(e) > 0.5 * cell.control.step_angle_deg:
            return 9 if e > 0 else 8
    dx, dy, _ = cell.peg_offset()
    frame = env.scene.hole_yaw_deg if env.action_frame == "hole" else 0.0
    return int(offset_octant(dx, dy, frame))


def offset_octant(dx, dy, action_frame_yaw_deg: float = 0.0) -> np.ndarray:
    """The octant (0-7) of the direction *towards* the hole from a peg offset ``(dx, dy)``
    (m, base frame), in the frame of the motion directions: the index of the translation
    action that points closest to the hole."""
    ang = np.degrees(np.arctan2(-np.asarray(dy, float), -np.asarray(dx, float)))
    return (np.rint((ang - action_frame_yaw_deg) / 45.0).astype(int)) % 8


# ---------------------------------------------------------------------------- the runner
def trial_streams(seed, trial: int) -> tuple[int, np.random.Generator]:
    """The environment seed and the policy's generator of trial ``trial``: both from
    ``SeedSequence(seed, spawn_key=(trial,))``, so a trial's randomness depends on nothing
    else. ``seed`` is an int or a sequence of ints."""
    ss = np.random.SeedSequence(seed, spawn_key=(int(trial),))
    env_ss, pol_ss = ss.spawn(2)
    return int(env_ss.generate_state(1, np.uint64)[0] >> np.uint64(1)), np.random.default_rng(
        pol_ss)


def settings_of(obj) -> dict | str:
    """What a perception or policy's results depend on, for a checkpoint's key: its
    ``settings()`` when it has one, else its type's name."""
    fn = getattr(obj, "settings", None)
    return fn() if callable(fn) else type(obj).__qualname__


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


CHECKPOINT_FILES = ("policy.npz", "log.csv", "meta.json")


def _save_checkpoint(folder: Path, policy, rows, meta) -> None:
    """Write a checkpoint atomically: its files go into a new folder ``ckpt-<n>``, their
    hashes last (``manifest.json``), then the one-line pointer ``LATEST`` is replaced in one
    rename. A crash at any point leaves ``LATEST`` naming a complete checkpoint, the old one
    or the new."""
    folder.mkdir(parents=True, exist_ok=True)
    name = f"ckpt-{len(rows)}"
    new = folder / name
    if new.exists():
        shutil.rmtree(new)
    new.mkdir()
    sd = policy.state_dict()
    np.savez(new / "policy.npz", **{k: np.asarray(v) for k, v in sd.items()})
    pd.DataFrame(rows, columns=list(LOG_COLUMNS)).to_csv(new / "log.csv", index=False)
    (new / "meta.json").write_text(json.dumps({**meta, "n_done": len(rows)}, indent=1))
    (new / "manifest.json").write_text(json.dumps(
        {f: _sha256(new / f) for f in CHECKPOINT_FILES}, indent=1))
    pointer = folder / "LATEST.tmp"
    pointer.write_text(name + "\n")
    os.replace(pointer, folder / "LATEST")
    for old in folder.glob("ckpt-*"):
        if old.name != name:
            shutil.rmtree(old, ignore_errors=True)


def _checkpoint_files(folder: Path) -> Path | None:
    """The folder holding the latest complete checkpoint (None: there is none)."""
    latest = folder / "LATEST"
    if not latest.is_file():
        if (folder / "meta.json").is_file():  # the single-folder layout of earlier versions
            return folder
        return None
    name = latest.read_text().strip()
    cur = folder / name
    manifest = cur / "manifest.json"
    if not (name.startswith("ckpt-") and manifest.is_file()):
        raise ValueError(f"the checkpoint pointer {latest} names {name!r}, which is not a "
                         f"complete checkpoint (no {manifest}); delete {folder} to start over")
    try:
        hashes = json.loads(manifest.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"the checkpoint manifest {manifest} is damaged: {exc}") from None
    for f in CHECKPOINT_FILES:
        path = cur / f
        if not path.is_file():
            raise ValueError(f"the checkpoint file {path} is missing; delete {folder} to "
                             "start over")
        if _sha256(path) != hashes.get(f):
            raise ValueError(f"the checkpoint file {path} is damaged (its sha256 differs from "
                             f"{manifest}); delete {folder} to start over")
    return cur


def _meta_difference(old: dict, new: dict, prefix: str = "") -> list[str]:
    out = []
    for k in sorted(set(old) | set(new)):
        a, b = old.get(k, "<missing>"), new.get(k, "<missing>")
        if isinstance(a, dict) and isinstance(b, dict):
            out += _meta_difference(a, b, f"{prefix}{k}.")
        elif a != b:
            out.append(f"{prefix}{k}: checkpoint {a!r}, this run {b!r}")
    return out


def _load_checkpoint(folder: Path, policy, meta):
    cur = _checkpoint_files(folder)
    if cur is None:
        return []
    f = cur / "meta.json"
    try:
        old = json.loads(f.read_text())
        n_done = old.pop("n_done")
    except (json.JSONDecodeError, KeyError, AttributeError) as exc:
        raise ValueError(f"the checkpoint file {f} is damaged: {exc!r}") from None
    diff = _meta_difference(old, json.loads(json.dumps(meta)))
    if diff:
        raise ValueError(f"the checkpoint in {folder} belongs to another run; it differs in "
                         + "; ".join(diff))
    try:
        with np.load(cur / "policy.npz") as z:
            sd = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError) as exc:
        raise ValueError(f"the checkpoint file {cur / 'policy.npz'} is damaged: {exc}") from None
    if sd:
        sd["trials"] = int(sd["trials"])
        policy.load_state_dict(sd)
    try:
        log = pd.read_csv(cur / "log.csv")
    except (OSError, ValueError) as exc:
        raise ValueError(f"the checkpoint file {cur / 'log.csv'} is damaged: {exc}") from None
    if len(log) != n_done or list(log.columns) != list(LOG_COLUMNS):
        raise ValueError(f"the checkpoint in {cur} is inconsistent ({len(log)} log rows, "
                         f"{n_done} trials; columns {list(log.columns)})")
    return [tuple(r) for r in log.itertuples(index=False)]


def _typed(rows) -> pd.DataFrame:
    log = pd.DataFrame(rows, columns=list(LOG_COLUMNS))
    return log.astype({"trial": int, "steps": int, "success": bool, "false_alarms": int,
                       "start_dx": float, "start_dy": float, "start_yaw": float,
                       "time": float, "temperature": float})


def run_trials(env, perception, policy, n_trials: int, *, seed=0, first_trial: int = 0,
               checkpoint_dir: str | os.PathLike | None = None, checkpoint_every: int = 100,
               progress: bool = True, desc: str | None = None,
               timeout_terminal: bool = False) -> pd.DataFrame:
    """Run ``n_trials`` trials of the plan of Fig. 5.9 and return the trial log.

    ``perception`` maps an observation to a state (None for policies that need none, such as
    :class:`RandomPolicy`); ``policy`` has ``act``, ``observe``, ``end_trial``,
    ``temperature`` and ``state_dict``/``load_state_dict`` (the policies of this module).

    Trial ``first_trial + i`` resets ``env`` with a seed and draws the policy's numbers from
    :func:`trial_streams` of ``(seed, first_trial + i)``. Each step reads the state of the
    observation, lets the policy act and learn (reward -1 per action; terminal when the hole
    is found and, with ``timeout_terminal``, also when the trial times out: the thesis's
    argument for no discount is that the timeout bounds the return, Sect. 5.2.4; without it
    the last step of a timed-out trial bootstraps). With ``checkpoint_dir`` the policy's tables and
    the log are saved there every ``checkpoint_every`` trials and at the end; a later call
    with the same arguments resumes from the last checkpoint (or returns at once when the run
    is complete) and gives the same log as an uninterrupted run.

    Returns
    -------
    pandas.DataFrame
        One row per trial: ``trial``, ``start_dx``, ``start_dy`` (m, base frame),
        ``start_yaw`` (degrees), ``steps`` (actions), ``time`` (simulated seconds from the
        guarded move at the nominal goal to the end of the trial), ``success``,
        ``false_alarms``, ``temperature`` (of the policy during the trial).
    """
    _check_positive("n_trials", n_trials, integer=True)
    _check_positive("checkpoint_every", checkpoint_every, integer=True)
    if not (isinstance(first_trial, Integral) and first_trial >= 0):
        raise ValueError(f"first_trial must be a non-negative integer, got {first_trial!r}")
    if perception is not None and not callable(perception):
        raise TypeError(f"perception must be callable obs -> state or None, got "
                        f"{type(perception).__name__}")
    n_states = 0 if perception is None else int(perception.n_states)
    seed_key = check_seed_key(seed)
    meta = {"seed": seed_key, "first_trial": int(first_trial), "n_trials": int(n_trials),
            "policy": getattr(policy, "kind", type(policy).__name__), "n_states": n_states,
            "n_actions": int(env.n_actions), "timeout": env.timeout,
            "scene": {k: (list(v) if isinstance(v, tuple) else v)
                      for k, v in env.scene.as_dict().items()},
            "action_frame": env.action_frame, "timeout_terminal": bool(timeout_terminal),
            "policy_settings": settings_of(policy),
            "perception": None if perception is None else settings_of(perception)}
    folder = Path(checkpoint_dir) if checkpoint_dir is not None else None
    rows = _load_checkpoint(folder, policy, meta) if folder is not None else []
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=n_trials, initial=len(rows), desc=desc or "trials", leave=False)
    try:
        for i in range(len(rows), n_trials):
            k = first_trial + i
            env_seed, rng = trial_streams(seed_key, k)
            temperature = policy.temperature
            obs, info = env.reset(seed=env_seed)
            done = info["success"]
            while not done:
                s = None if perception is None else perception(obs)
                a = policy.act(s, obs, env, rng)
                obs, r, terminated, truncated, info = env.step(a)
                end = terminated or (timeout_terminal and truncated)
                s2 = None if (end or perception is None) else perception(obs)
                policy.observe(s, a, r, s2, end)
                done = terminated or truncated
            policy.end_trial()
            rows.append((k, float(info["start_offset"][0]), float(info["start_offset"][1]),
                         float(info["start_yaw_deg"]), int(info["steps"]), float(info["time"]),
                         bool(info["success"]), int(info["false_alarms"]), float(temperature)))
            if bar is not None:
                bar.update(1)
            if folder is not None and ((i + 1) % checkpoint_every == 0 or i + 1 == n_trials):
                _save_checkpoint(folder, policy, rows, meta)
    finally:
        if bar is not None:
            bar.close()
    return _typed(rows)
