"""Controls of chapter 5's learner (Sect. 5.3 and the review of its runs): the oracle policy, the
Markov and factored states, the ablations, and the measures of what a learnt table holds
(coverage, values by region, the drift, the shuffled twin, the visits)."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from replica.agent import (
    FixedPolicy,
    offset_octant,
    towards_hole,
)

__all__ = ["oracle_policy", "OracleState", "FactoredState", "ABLATIONS", "table_coverage",
           "value_by_region", "central_and_outer_values", "drift_summary", "shuffled_actions",
           "perceived_visits"]


def oracle_policy() -> FixedPolicy:
    """A policy that knows the true offset and yaw error (:func:`replica.agent.towards_hole`):
    it rotates while the yaw error exceeds half a rotation step, then steps towards the hole.
    A control of what the actions and the physics allow."""
    return FixedPolicy(towards_hole)


class OracleState:
    """A Markov state from the simulation's truth, for the unchanged Q-learner: the octant of
    the direction towards the hole (or 8, "near": within ``near_mm`` of the axis), times the
    sign of the yaw error (3 values: below ``-tol_deg``, within, above) for the pegs that are
    not round: 27 states (9 for the cylinder). A control that tells what the learner does with
    a state that tells the correct action; not the thesis's perception."""

    def __init__(self, env, near_mm: float = 0.3, tol_deg: float | None = None):
        self.env = env
        self.near = near_mm * 1e-3
        self.tol = (0.5 * env.control.step_angle_deg) if tol_deg is None else tol_deg
        self.n_yaw = 1 if env.n_actions == 8 else 3
        self.n_states = 9 * self.n_yaw

    def __call__(self, obs) -> int:
        c = self.env.cell
        dx, dy, _ = c.peg_offset()
        frame = self.env.scene.hole_yaw_deg if self.env.action_frame == "hole" else 0.0
        o = 8 if math.hypot(dx, dy) < self.near else int(offset_octant(dx, dy, frame))
        if self.n_yaw == 1:
            return o
        e = c.true_yaw_error_deg()
        ys = 0 if e < -self.tol else (2 if e > self.tol else 1)
        return ys * 9 + o


class FactoredState:
    """The state as a position part times a yaw part, each either perceived (the thesis's)
    or true (from the simulation): the 2 x 2 ablation of the chapter's state.

    * ``position="perceived"``: the SOM winner x the xy region of the location estimate
      (24 x 9); ``"true"``: the octant towards the hole, or "near" within ``near_mm`` of the
      axis (9), as in :class:`OracleState`.
    * ``yaw="perceived"``: the thesis's angle segment of the accumulated rotation (3);
      ``"true"``: the sign of the true yaw error, within ``tol_deg`` counting as zero (3).

    ``("perceived", "perceived")`` is the thesis's state (the same partition, numbered
    differently); ``("true", "true")`` is :class:`OracleState`. A control, not the thesis's
    perception: it tells which hidden fact the learner lacks."""

    def __init__(self, env, perception, position: str = "perceived", yaw: str = "perceived",
                 near_mm: float = 0.3, tol_deg: float | None = None):
        for name, v in (("position", position), ("yaw", yaw)):
            if v not in ("perceived", "true"):
                raise ValueError(f"{name} must be 'perceived' or 'true', got {v!r}")
        if env.n_actions == 8:
            raise ValueError("FactoredState is for the pegs that are not round (10 actions): "
                             "the cylinder's state has no yaw part")
        regions = perception.regions
        if getattr(regions, "n_angle_segments", 1) < 2:
            raise ValueError("the perception's regions have no angle segments to replace")
        self.env, self.perception = env, perception
        self.position, self.yaw = position, yaw
        self._oracle = OracleState(env, near_mm=near_mm, tol_deg=tol_deg)
        self._n_xy = regions.n_cells ** 2
        self.n_position = (perception.features.n_features * self._n_xy
                           if position == "perceived" else 9)
        self.n_yaw = regions.n_angle_segments if yaw == "perceived" else 3
        self.n_states = self.n_position * self.n_yaw

    def __call__(self, obs) -> int:
        truth = self._oracle(obs)                  # ys * 9 + octant
        region = self.perception.regions(obs["location"])
        if self.position == "perceived":
            unit = self.perception.features(obs["torque"])
            pos = unit * self._n_xy + region % self._n_xy
        else:
            pos = truth % 9
        y = region // self._n_xy if self.yaw == "perceived" else truth // 9
        return int(y * self.n_position + pos)


#: the ablations run beside the chapter's learning run (perceived x perceived) and the
#: Markov control (true x true): name -> (position part, yaw part)
ABLATIONS = {"true yaw sign": ("perceived", "true"), "true octant": ("true", "perceived")}


def table_coverage(learner) -> dict:
    """How far a learnt table is from drained: visited states, updates per visited entry
    (mean and median), the share of actions never tried in visited states, the median best
    Q-value over visited states, and ``q_count_corr``, the mean over visited states of the
    correlation between an action's Q-value and its number of updates, and
    ``value_visits_corr``, the rank (Spearman) correlation over visited states between a
    state's best Q-value and its visits.

    With a zero start and a reward of -1 per action every update lowers a value, so while the
    table drains the most-tried actions look worst (``q_count_corr`` < 0); once values reflect
    the actions' worth, the best actions are the most tried (``q_count_corr`` > 0). The same
    holds between states: a state few updates have reached keeps a value near the zero start
    and draws the learner towards it (:func:`value_by_region`, :func:`learnt_vs_random`).
    Where no success anchors the values, an undiscounted table whose timeouts bootstrap never
    settles: each update lowers a value, and a state's best value is little more than a count
    of its updates (``value_visits_corr`` near -1). A table anchored by successes ranks its
    states by their distance to the goal instead; that, too, can correlate with the visits
    (states far from the goal are passed more often), so the number is read beside a control
    that learns."""
    from scipy.stats import spearmanr
    N = learner.N_
    visited = N.sum(axis=1) > 0
    if not visited.any():
        return {"states_visited": 0, "updates_per_entry_mean": 0.0,
                "updates_per_entry_median": 0.0, "untried_share": float("nan"),
                "median_max_q": float("nan"), "q_count_corr": float("nan"),
                "value_visits_corr": float("nan"), "updates": 0}
    Nv, Qv = N[visited], learner.Q_[visited]
    ok = (Nv.std(axis=1) > 0) & (Qv.std(axis=1) > 0)
    if ok.any():
        n = Nv[ok] - Nv[ok].mean(axis=1, keepdims=True)
        q = Qv[ok] - Qv[ok].mean(axis=1, keepdims=True)
        corr = float(np.mean((n * q).sum(axis=1)
                             / np.sqrt((n * n).sum(axis=1) * (q * q).sum(axis=1))))
    else:
        corr = float("nan")
    best, visits = Qv.max(axis=1), Nv.sum(axis=1)
    if len(best) >= 3 and np.ptp(best) > 0 and np.ptp(visits) > 0:
        value_visits = float(spearmanr(visits, best).statistic)
    else:
        value_visits = float("nan")
    return {"states_visited": int(visited.sum()),
            "updates_per_entry_mean": float(Nv.mean()),
            "updates_per_entry_median": float(np.median(Nv)),
            "untried_share": float((Nv == 0).mean()),
            "median_max_q": float(np.median(best)),
            "q_count_corr": corr,
            "value_visits_corr": value_visits,
            "updates": int(N.sum())}


def value_by_region(learner, regions) -> pd.DataFrame:
    """The learnt values by location region: one row per region of ``regions`` (a
    :class:`~replica.agent.LocationRegions`: x cell, y cell, angle segment) with the visits of
    its states (updates of any action), the SOM units seen there and ``V``, the
    visit-weighted best Q-value ``max_u Q(i, u)`` of its states. ``central`` marks the middle
    x and y cell (around the start, where the hole is expected).

    With a zero start and -1 per action a value stays near 0 where few updates have reached
    it, so a table whose outer regions look better than the central one draws its learner
    away from the hole, whatever the torques say."""
    Q, N = np.asarray(learner.Q_), np.asarray(learner.N_)
    n_reg, cells = int(regions.n_regions), int(regions.n_cells)
    if Q.shape[0] % n_reg:
        raise ValueError(f"the table has {Q.shape[0]} states, not a multiple of the "
                         f"{n_reg} regions")
    V = Q.max(axis=1).reshape(-1, n_reg)
    visits = N.sum(axis=1).reshape(-1, n_reg)
    mid = cells // 2 if cells % 2 else -1
    rows = []
    for r in range(n_reg):
        ix, iy, ia = r % cells, (r // cells) % cells, r // (cells * cells)
        w = visits[:, r]
        rows.append({"region": r, "x cell": ix, "y cell": iy, "angle segment": ia,
                     "central": ix == mid and iy == mid, "visits": int(w.sum()),
                     "units": int((w > 0).sum()),
                     "V": float((V[:, r] * w).sum() / w.sum()) if w.sum() else float("nan")})
    return pd.DataFrame(rows)


def central_and_outer_values(learner, regions) -> dict:
    """:func:`value_by_region` in two parts, the central region and the outer ones: the visits
    of each, its visited states (SOM unit x region), the visits per visited state and its
    visit-weighted best Q-value ``V`` (regions never visited left out). The outer regions are
    many (8 of 9 location cells), so they can hold more visits in all and still far fewer
    per state: the per-state count is the one that says how far a value has been pulled
    down. A part with no visited state has NaN values."""
    v = value_by_region(learner, regions)
    out = {}
    for part, sel in (("central", v.central), ("outer", ~v.central)):
        w = v[sel & (v.visits > 0)]
        seen = len(w) > 0
        out[f"visits, {part}"] = int(w.visits.sum())
        out[f"states, {part}"] = int(w.units.sum())
        out[f"visits per state, {part}"] = (float(w.visits.sum() / w.units.sum()) if seen
                                            else float("nan"))
        out[f"V, {part}"] = (float((w.V * w.visits).sum() / w.visits.sum()) if seen
                             else float("nan"))
    return out


def drift_summary(samples: pd.DataFrame, half_width: float, threshold: float,
                  capture_deg: float = 3.0) -> dict:
    """Where a controller's steps go, from :func:`sensing_samples` rows: the trials, the
    per cent that succeeded, perceptions per trial, the per cent of perceptions in the outer
    location regions (``|loc_x|`` or ``|loc_y|`` beyond ``threshold`` m) and at the border of
    the exploration square (within 0.1 mm of ``half_width`` m), the median true offset (mm),
    and the per cent of trials whose yaw error is beyond ``capture_deg`` at their first and at
    their last perception."""
    if len(samples) == 0:
        raise ValueError("samples is empty")
    for name, v in (("half_width", half_width), ("threshold", threshold)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a positive length in m, got {v!r}")
    trials = samples.groupby("trial")
    first, last = trials.first(), trials.last()
    edge = np.maximum(samples["loc_x"].abs(), samples["loc_y"].abs())
    return {"trials": int(trials.ngroups),
            "success (%)": 100 * float(first["success"].mean()),
            "perceptions per trial": float(trials.size().mean()),
            "in outer regions (%)": 100 * float((edge > threshold).mean()),
            "at the border (%)": 100 * float((edge >= half_width - 1e-4).mean()),
            "median offset (mm)": 1e3 * float(np.median(np.hypot(samples["dx"], samples["dy"]))),
            f"|yaw| > {capture_deg:g} deg at start (%)":
                100 * float((first["yaw_error"].abs() > capture_deg).mean()),
            f"|yaw| > {capture_deg:g} deg at end (%)":
                100 * float((last["yaw_error"].abs() > capture_deg).mean())}


def shuffled_actions(learner, seed=0):
    """A copy of ``learner`` (a :class:`~replica.agent.QLearner`) whose table holds each
    state's action values in a random order, one permutation per state drawn from ``seed``
    (the counts follow their values). In every state it is as decided as the learnt table
    (the same values, so the same Boltzmann probabilities up to their order) and it knows
    nothing of which action suits which state: the control of :func:`learnt_vs_random` that
    tells what a table learnt from how decided it is."""
    import copy
    twin = copy.deepcopy(learner)
    rng = np.random.default_rng(seed)
    order = rng.permuted(np.tile(np.arange(twin.n_actions), (twin.n_states, 1)), axis=1)
    twin.Q_ = np.take_along_axis(np.asarray(twin.Q_, dtype=float), order, axis=1)
    twin.N_ = np.take_along_axis(np.asarray(twin.N_), order, axis=1)
    return twin


def perceived_visits(samples: pd.DataFrame, perception, learner) -> np.ndarray:
    """For each perception of :func:`sensing_samples` rows, the number of updates
    ``learner``'s table holds for the state ``perception`` gives it (the sum over actions of
    ``learner.N_``)."""
    obs = ({"torque": np.array([r.Mx, r.My, r.Mz]),
            "location": np.array([r.loc_x, r.loc_y, r.loc_yaw])}
           for r in samples.itertuples(index=False))
    states = np.fromiter((perception(o) for o in obs), dtype=np.int64, count=len(samples))
    return np.asarray(learner.N_).sum(axis=1)[states]
