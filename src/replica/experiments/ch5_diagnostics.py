"""Why the chapter 5 learner learns, or does not: what the perception state says about the
correct action, measured on the simulated cell (Sect. 5.3).

The learner of Sect. 5.3 can only learn an action that its state tells apart. For the pegs
that are not round the correct action depends on two hidden facts: the direction of the true
offset from the hole (one of 8 octants) and the sign of the yaw error. This module measures
how much of each the perception carries, and runs the controls that bound what the learner
and the cell can do:

- :func:`sensing_samples`: one row per perception of random (or other) trials: the filtered
  torques the agent sees, its location estimate, and the hidden truth (offset, yaw error,
  active contacts);
- :func:`state_information`: the entropy of the octant and of the yaw sign, and what is left
  of it given the SOM winner, the winner x location region, and a classifier over the raw
  filtered torques (cross-validated, grouped by trial);
- :func:`angle_segment_occupancy`: the share of perceptions in each angle segment (a segment
  that never changes is a constant feature);
- :func:`torque_map`: the filtered torques at rest over a grid of offsets and yaw errors,
  with the number of contacts MuJoCo reports (the contact model's part in the signal);
- :func:`sensing_memory`: how much a reading after a step differs from the reading at the
  same pose with no motion before it (what the torques remember of the last action);
- :func:`reading_spread` and :func:`spread_summary`: how much readings at one pose differ
  from one sensor-noise stream to the next (how repeatable the torques are), and what the
  octant and the yaw sign are worth from single readings and from their averages;
- :func:`oracle_policy` and :class:`OracleState`: a policy that knows the true offset and yaw
  (what the actions and the physics allow), and a 27-state Markov state for the unchanged
  :class:`~replica.agent.QLearner` (what the learner does with a state that tells the
  correct action): both are controls, not thesis experiments;
- :class:`FactoredState` and :func:`ablation_run`: the thesis's state with its position part
  (SOM winner x xy region) or its yaw part (the angle segment) replaced by the truth, the
  2 x 2 ablation that tells which missing fact stops the learner;
- :func:`table_coverage`: updates per table entry and untried actions of a learnt table.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..agent import (
    FixedPolicy,
    LocationRegions,
    RandomPolicy,
    offset_octant,
    towards_hole,
    trial_streams,
)

__all__ = ["sensing_samples", "state_information", "entropy_bits", "conditional_entropy_bits",
           "angle_segment_occupancy", "unit_directions", "torque_map", "sensing_memory",
           "reading_spread", "spread_summary", "support_centroid",
           "uniform_pressure_torques",
           "oracle_policy",
           "OracleState", "FactoredState", "ABLATIONS", "ablation_run", "ablation_table",
           "table_coverage", "value_by_region", "central_and_outer_values", "drift_summary",
           "perceived_visits",
           "learnt_vs_random", "shuffled_actions",
           "offset_octant", "SAMPLE_COLUMNS", "Scale", "SCALES", "scale",
           "VARIANTS", "variant_samples", "variant_perception", "information_table",
           "oracle_rates", "oracle_log", "markov_run", "torque_maps", "success_by_start",
           "tasks", "run_task"]

SAMPLE_COLUMNS = ("trial", "step", "Mx", "My", "Mz", "Fz", "loc_x", "loc_y", "loc_yaw",
                  "dx", "dy", "yaw_error", "n_contacts", "success")


#: filtered Fz below this: the peg presses on the surface (the contact-lost threshold,
#: -0.05 kgf, of :class:`replica.zebra.ControlParams`)
CONTACT_FZ = -0.05 * 9.80665


def _peg_contact_positions(cell) -> list:
    """The (x, y) of every contact MuJoCo reports between the peg and the platform."""
    d = cell.data
    return [d.contact[i].pos[:2].copy() for i in range(d.ncon)
            if d.contact[i].geom1 in cell._peg_geoms or d.contact[i].geom2 in cell._peg_geoms]


def sensing_samples(env, n_trials: int, *, seed=0, policy=None, perception=None,
                    progress: bool = False) -> pd.DataFrame:
    """Run ``n_trials`` trials of ``env`` with ``policy`` (default: random actions) and return
    one row per perception (the observation after the approach and after every step that
    did not end the trial): the filtered torques ``Mx, My, Mz`` (N m) and force ``Fz`` (N),
    the location estimate ``loc_*`` (m, m, degrees), the true offset ``dx, dy`` (m, base
    frame) and yaw error (degrees), the number of peg contacts, and whether the trial
    succeeded. ``perception`` is passed to the policy (None for the random policy)."""
    if not (isinstance(n_trials, int) and n_trials >= 1):
        raise ValueError(f"n_trials must be a positive integer, got {n_trials!r}")
    policy = RandomPolicy(env.n_actions) if policy is None else policy
    rows = []
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=n_trials, desc="samples", leave=False)
    key = [int(s) for s in np.atleast_1d(seed)]
    for k in range(n_trials):
        env_seed, rng = trial_streams(key, k)
        obs, info = env.reset(seed=env_seed)
        done = info["success"]
        trial_rows = []
        step = 0
        while not done:
            c = env.cell
            off = c.peg_offset()
            t, loc = obs["torque"], obs["location"]
            trial_rows.append([k, step, t[0], t[1], t[2], obs["force"][2], loc[0], loc[1],
                               loc[2], off[0], off[1], c.true_yaw_error_deg(),
                               len(_peg_contact_positions(c))])
            s = None if perception is None else perception(obs)
            obs, _, term, trunc, info = env.step(policy.act(s, obs, env, rng))
            done = term or trunc
            step += 1
        rows.extend(r + [bool(info["success"])] for r in trial_rows)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return pd.DataFrame(rows, columns=list(SAMPLE_COLUMNS))


def entropy_bits(labels) -> float:
    """Plug-in entropy (bits) of a discrete variable."""
    _, n = np.unique(np.asarray(labels), return_counts=True)
    p = n / n.sum()
    return float(-(p * np.log2(p)).sum())


def conditional_entropy_bits(labels, given) -> float:
    """Plug-in conditional entropy H(labels | given) in bits."""
    labels, given = np.asarray(labels), np.asarray(given)
    if labels.shape != given.shape:
        raise ValueError("labels and given must have the same length")
    h = 0.0
    for g in np.unique(given):
        m = given == g
        h += m.mean() * entropy_bits(labels[m])
    return float(h)


def _classifier_accuracy(X, y, groups, random_state=0) -> float:
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.model_selection import GroupKFold, cross_val_score
    n_groups = len(np.unique(groups))
    if n_groups < 2 or len(np.unique(y)) < 2:
        return float("nan")
    cv = GroupKFold(n_splits=min(5, n_groups))
    clf = HistGradientBoostingClassifier(max_iter=40, max_leaf_nodes=15,
                                         random_state=random_state)
    return float(cross_val_score(clf, X, y, groups=groups, cv=cv).mean())


def state_information(samples: pd.DataFrame, perception=None, *, min_yaw_deg: float = 1.0,
                      action_frame_yaw_deg: float = 0.0, in_contact: bool = True,
                      random_state=0) -> pd.DataFrame:
    """What the perception tells about the correct action, from :func:`sensing_samples`.

    Targets: ``octant`` (the direction towards the hole, :func:`offset_octant`) and
    ``yaw_sign`` (the sign of the yaw error, among perceptions with ``|error| >
    min_yaw_deg``, where the rotation matters). For each target the table gives its entropy
    ``H`` (bits), the chance accuracy (the commonest class), and for each source of
    information the conditional entropy ``H_given`` and the information ``I = H - H_given``
    (plug-in estimates, biased upward for sources with many values: compare sources on the
    same data) or, for ``raw torques``, the accuracy of a gradient-boosting classifier over
    (Mx, My, Mz), 5-fold cross-validated with folds grouped by trial.

    Sources: ``SOM unit`` and ``unit x region`` when ``perception`` (a
    :class:`~replica.agent.Perception`) is given. ``in_contact`` keeps only perceptions
    with the peg pressing on the surface (filtered Fz below -0.05 kgf).
    """
    need = {"Mx", "My", "Mz", "Fz", "dx", "dy", "yaw_error", "trial", "loc_x", "loc_y",
            "loc_yaw"}
    missing = need - set(samples.columns)
    if missing:
        raise ValueError(f"samples lack columns {sorted(missing)}; use sensing_samples")
    df = samples
    if in_contact:
        df = df[df["Fz"] < CONTACT_FZ]
    if len(df) < 10:
        raise ValueError(f"only {len(df)} perceptions in contact: too few to measure")
    X = df[["Mx", "My", "Mz"]].to_numpy()
    oct_ = offset_octant(df["dx"], df["dy"], action_frame_yaw_deg)
    yaw_ok = np.abs(df["yaw_error"].to_numpy()) > min_yaw_deg
    sign = np.sign(df["yaw_error"].to_numpy())
    units = regions = None
    if perception is not None:
        units = np.array([perception.features(x) for x in X])
        locs = df[["loc_x", "loc_y", "loc_yaw"]].to_numpy()
        regions = np.array([perception.regions(v) for v in locs])
    rows = []
    for target, y, m in (("octant", oct_, np.ones(len(df), bool)),
                         ("yaw_sign", sign, yaw_ok)):
        if m.sum() < 10 or len(np.unique(y[m])) < 2:
            continue
        yy = y[m]
        h = entropy_bits(yy)
        chance = float(np.unique(yy, return_counts=True)[1].max() / len(yy))
        base = {"target": target, "n": int(m.sum()), "H": h, "chance": chance}
        if units is not None:
            for src, g in (("SOM unit", units[m]),
                           ("unit x region", units[m] * 1000 + regions[m])):
                hg = conditional_entropy_bits(yy, g)
                rows.append({**base, "source": src, "H_given": hg, "I": h - hg,
                             "accuracy": np.nan})
        acc = _classifier_accuracy(X[m], yy, df["trial"].to_numpy()[m], random_state)
        rows.append({**base, "source": "raw torques", "H_given": np.nan, "I": np.nan,
                     "accuracy": acc})
    return pd.DataFrame(rows)


def unit_directions(samples: pd.DataFrame, features, in_contact: bool = True) -> pd.DataFrame:
    """How each SOM unit is tied to the direction towards the hole, the ordering the thesis's
    maps show (Figs. 5.14/5.22/5.28): per unit, its hits, the circular mean of the direction
    towards the hole among them (degrees, base frame) and the resultant length ``R`` (1: all
    hits share one direction; 0: none preferred), and the share of its hits with a positive
    yaw error."""
    df = samples[samples["Fz"] < CONTACT_FZ] if in_contact else samples
    units = np.array([features(x) for x in df[["Mx", "My", "Mz"]].to_numpy()])
    ang = np.arctan2(-df["dy"].to_numpy(), -df["dx"].to_numpy())
    pos = (df["yaw_error"].to_numpy() > 0).astype(float)
    rows = []
    for u in range(features.n_features):
        m = units == u
        if not m.any():
            rows.append({"unit": u, "hits": 0, "direction": np.nan, "R": np.nan,
                         "yaw_positive": np.nan})
            continue
        z = np.exp(1j * ang[m]).mean()
        rows.append({"unit": u, "hits": int(m.sum()), "direction": float(np.degrees(np.angle(z))),
                     "R": float(abs(z)), "yaw_positive": float(pos[m].mean())})
    return pd.DataFrame(rows)


def angle_segment_occupancy(samples: pd.DataFrame,
                            regions: LocationRegions | None = None) -> pd.Series:
    """Share of perceptions in each angle segment of ``regions`` (default: the thesis's 3
    segments over +-14 degrees), from the location estimate's yaw."""
    regions = regions if regions is not None else LocationRegions(n_angle_segments=3)
    n = regions.n_angle_segments
    edges = np.linspace(-regions.angle_range_deg, regions.angle_range_deg, n + 1)[1:-1]
    seg = np.searchsorted(edges, samples["loc_yaw"].to_numpy(), side="right")
    return pd.Series(np.bincount(seg, minlength=n) / max(len(seg), 1),
                     index=pd.Index(range(n), name="angle segment"), name="share")


def _frame_yaw(env) -> float:
    """The yaw (degrees) of the frame ``env``'s motion directions are given in."""
    return env.scene.hole_yaw_deg if env.action_frame == "hole" else 0.0


def _pose_offset(env, r_mm: float, direction_deg: float) -> tuple[float, float]:
    """The base-frame offset (m) of a pose ``r_mm`` from the hole along ``direction_deg``
    (degrees in the hole frame)."""
    a = math.radians(direction_deg + env.scene.hole_yaw_deg)
    return (r_mm * 1e-3 * math.cos(a), r_mm * 1e-3 * math.sin(a))


def torque_map(peg: str, offsets_mm, yaws_deg, *, directions_deg=(0.0, 90.0, 180.0, 270.0),
               scene_kw: dict | None = None, control=None, seed: int = 0) -> pd.DataFrame:
    """The filtered torques at rest for static placements of ``peg``: for every offset
    radius (mm) along each direction (degrees, hole frame) and every yaw error, the peg is put
    at that pose, the guarded move brings it down, and one sensing phase reads the sensor.
    Columns: ``r_mm``, ``direction``, ``yaw``, ``inserted`` (fell in at once), ``Mx``, ``My``,
    ``Mz`` (N m), ``Fz`` (N), ``n_contacts`` and the mean contact position ``cx, cy`` (mm,
    relative to the hole axis)."""
    from ..zebra import PegInHoleEnv, Scene
    env = PegInHoleEnv(Scene(peg=peg, **(scene_kw or {})), control, timeout=5.0, seed=seed)
    rows = []
    for r in offsets_mm:
        for d in directions_deg:
            off = _pose_offset(env, r, d)
            for y in yaws_deg:
                obs, info = env.reset(seed=seed, options={"offset": off, "yaw_error_deg": y})
                c = env.cell
                pos = _peg_contact_positions(c)
                cxy = (np.mean(pos, axis=0) - c.hole_pos[:2]) * 1e3 if pos else (np.nan,) * 2
                t = obs["torque"]
                rows.append({"r_mm": r, "direction": d, "yaw": y,
                             "inserted": bool(info["success"]), "Mx": t[0], "My": t[1],
                             "Mz": t[2], "Fz": obs["force"][2], "n_contacts": len(pos),
                             "cx": cxy[0], "cy": cxy[1]})
    return pd.DataFrame(rows)


def sensing_memory(peg: str, offsets_mm=(2.0, 3.0), directions_deg=(0.0, 90.0, 180.0, 270.0),
                   *, scene_kw: dict | None = None, control=None, seed: int = 0) -> pd.DataFrame:
    """What a reading remembers of the motion before it.

    For every start pose (an offset radius, mm, along a direction, degrees in the hole frame;
    no yaw error) and every translation action, the peg is brought down at the pose and
    steps once, with the trial's pause and sensing after it; then it is brought straight down
    at the pose the step reached and sensed with no motion before. A reading that tells only
    where the peg is gives the same torques both times; the difference is what the reading
    keeps of the step (a tangential preload in the contact that the damping has not yet
    relieved). Columns: ``r_mm``, ``direction``, ``action``, ``Mx_after``, ``My_after``,
    ``Mx_static``, ``My_static`` and ``memory`` (the norm of the difference of (Mx, My)), all
    in N m, and the tangential force after the step and at rest, ``Ft_after`` and
    ``Ft_static`` (N). Steps that found the hole are left out."""
    from ..zebra import DIRECTIONS_DEG, PegInHoleEnv, Scene
    env = PegInHoleEnv(Scene(peg=peg, **(scene_kw or {})), control, timeout=5.0, seed=seed)
    frame_yaw = _frame_yaw(env)
    rows = []
    for r in offsets_mm:
        for d in directions_deg:
            off = _pose_offset(env, r, d)
            for action in range(8):
                obs, info = env.reset(seed=seed, options={"offset": off, "yaw_error_deg": 0.0})
                if info["success"]:
                    continue
                obs, _, term, _, info = env.step(action)
                if term:
                    continue
                after_t, after_f = obs["torque"].copy(), obs["force"].copy()
                reached = env.cell.peg_offset()
                yaw = env.cell.true_yaw_error_deg() if peg != "cylinder" else 0.0
                obs, info = env.reset(seed=seed, options={"offset": (reached[0], reached[1]),
                                                          "yaw_error_deg": yaw})
                if info["success"]:
                    continue
                st_t, st_f = obs["torque"], obs["force"]
                rows.append({"r_mm": r, "direction": d, "action": action,
                             "action_direction": (DIRECTIONS_DEG[action] + frame_yaw) % 360,
                             "Mx_after": after_t[0], "My_after": after_t[1],
                             "Mx_static": st_t[0], "My_static": st_t[1],
                             "memory": float(np.hypot(*(after_t[:2] - st_t[:2]))),
                             "Ft_after": float(np.hypot(*after_f[:2])),
                             "Ft_static": float(np.hypot(*st_f[:2]))})
    return pd.DataFrame(rows)


def reading_spread(peg: str, n_poses: int = 60, n_streams: int = 4, *,
                   max_offset_mm: float = 3.0, max_yaw_deg: float = 8.5,
                   scene_kw: dict | None = None, control=None, seed: int = 0) -> pd.DataFrame:
    """How repeatable a reading is: the peg is brought straight down at ``n_poses`` random
    poses (offset uniform on a disc of ``max_offset_mm``, yaw error uniform on
    +-``max_yaw_deg``; none for the cylinder) and sensed once with each of ``n_streams``
    sensor-noise streams. The pose is the same each time; what changes is the noise, which
    reaches the motion through the force loop, and with it the tangential load that friction
    holds at the tip when the peg comes to rest. Columns: ``pose``, ``stream``, ``dx``,
    ``dy`` (m, base frame), ``yaw`` (degrees), ``octant`` (towards the hole,
    :func:`replica.agent.offset_octant`),
    ``yaw_sign``, ``Mx``, ``My``, ``Mz`` (N m) and ``Fz`` (N); poses where the peg fell in
    are left out."""
    from ..zebra import PegInHoleEnv, Scene
    from .ch5 import _key
    for name, v in (("n_poses", n_poses), ("n_streams", n_streams)):
        if not (isinstance(v, int) and not isinstance(v, bool) and v >= 1):
            raise ValueError(f"{name} must be a positive integer, got {v!r}")
    env = PegInHoleEnv(Scene(peg=peg, **(scene_kw or {})), control, timeout=5.0, seed=seed)
    rng = np.random.default_rng(_key(f"spread_{peg}", seed))
    max_yaw = 0.0 if peg == "cylinder" else max_yaw_deg
    rows = []
    for k in range(n_poses):
        r = max_offset_mm * 1e-3 * math.sqrt(rng.random())
        a = 2 * math.pi * rng.random()
        dx, dy = r * math.cos(a), r * math.sin(a)
        yaw = float(rng.uniform(-max_yaw, max_yaw)) if max_yaw else 0.0
        streams = rng.integers(2**31, size=n_streams)
        pose = []
        for j, st in enumerate(streams):
            obs, info = env.reset(seed=int(st), options={"offset": (dx, dy),
                                                          "yaw_error_deg": yaw})
            if info["success"]:
                pose = []
                break
            t = obs["torque"]
            pose.append({"pose": k, "stream": j, "dx": dx, "dy": dy, "yaw": yaw,
                         "Mx": t[0], "My": t[1], "Mz": t[2], "Fz": obs["force"][2]})
        rows.extend(pose)
    df = pd.DataFrame(rows, columns=["pose", "stream", "dx", "dy", "yaw", "Mx", "My", "Mz",
                                     "Fz"])
    df.insert(5, "octant", offset_octant(df["dx"], df["dy"], _frame_yaw(env)).astype(int))
    df.insert(6, "yaw_sign", np.sign(df["yaw"]).astype(int))
    return df


@functools.lru_cache(maxsize=8)
def _flat_face(peg: str, resolution: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The grid points (m, peg frame) of ``peg``'s flat bottom face (its outline moved in by
    the edge break), and the outward normals and offsets of its hole's outline."""
    from ..zebra import Scene
    from ..zebra.scene import _polygon_edges
    scene = Scene(peg=peg)
    spec, e = scene.spec, scene.edge_break
    half = spec.peg_size / 2
    g = np.arange(-half + resolution / 2, half, resolution)
    X, Y = np.meshgrid(g, g)
    P = np.column_stack([X.ravel(), Y.ravel()])
    n_p, d_p = _polygon_edges(peg, spec.peg_size)
    n_h, d_h = _polygon_edges(peg, spec.hole_size)
    return P[np.all(P @ n_p.T <= d_p - e, axis=1)], n_h, d_h


def support_centroid(peg: str, dx: float, dy: float, yaw_deg: float = 0.0, *,
                     resolution: float = 1e-4) -> tuple[float, float, float]:
    """Where a uniform pressure over the peg's support would act: the centroid (m, hole
    frame, from the peg's axis) of the part of the peg's flat bottom face (its outline moved
    in by the edge break) that lies outside the hole, with the peg's axis at ``(dx, dy)``
    (m) from the hole's and turned by ``yaw_deg``, and that part's share of the face.
    (nan, nan, 0) when the whole face lies over the hole. The face is sampled on a grid of
    ``resolution`` (m). A reference for the contact model: a rigid flat face pressed on a
    flat rim by an evenly compliant layer bears the load in proportion to area."""
    P, n_h, d_h = _flat_face(peg, resolution)
    t = math.radians(yaw_deg)
    rot = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    Q = P @ rot.T + [dx, dy]                                # hole frame
    out = ~np.all(Q @ n_h.T < d_h, axis=1)
    if not out.any():
        return (float("nan"), float("nan"), 0.0)
    c = Q[out].mean(axis=0) - [dx, dy]
    return (float(c[0]), float(c[1]), float(out.mean()))


def uniform_pressure_torques(peg: str, poses: pd.DataFrame, fz: float = -0.15 * 9.80665,
                             lsb: float | None = None) -> pd.DataFrame:
    """The torques (Mx, My; N m, hole frame) that the set normal force ``fz`` (N) acting at
    :func:`support_centroid` would give at each row's pose (``dx``, ``dy``, ``yaw``), read
    through the sensor's torque resolution (``lsb``; default the model sensor's). Columns
    ``uMx``, ``uMy``; nan where the face lies wholly over the hole."""
    from ..zebra.sensor import ForceSensor
    lsb = ForceSensor().torque_lsb if lsb is None else lsb
    c = np.array([support_centroid(peg, r.dx, r.dy, r.yaw)[:2]
                  for r in poses[["dx", "dy", "yaw"]].itertuples(index=False)])
    return pd.DataFrame({"uMx": np.rint(c[:, 1] * fz / lsb) * lsb,
                         "uMy": np.rint(-c[:, 0] * fz / lsb) * lsb}, index=poses.index)


def spread_summary(readings: pd.DataFrame, peg: str | None = None) -> dict:
    """What :func:`reading_spread`'s readings say: the median over poses of the spread of
    (Mx, My) over the noise streams (RMS distance from the pose's mean) and of the pose
    mean's size (N m), and a classifier's accuracy (cross-validated over poses) for the
    octant and the yaw sign from single readings and from the pose means (the noise streams
    averaged out: what the physics would tell if the reading were repeatable), with the
    chance level (the commonest class). With ``peg``, also from the torques of a uniform
    pressure over the support at each pose (:func:`uniform_pressure_torques`,
    ``*_uniform``): what the geometry of the pose tells through (Mx, My)."""
    cols = ["Mx", "My", "Mz"]
    by_pose = readings.groupby("pose")
    means = by_pose[["dx", "dy", "yaw", "octant", "yaw_sign"]].first()
    means[cols] = by_pose[cols].mean()
    at = means.loc[readings["pose"], ["Mx", "My"]].to_numpy()
    d2 = ((readings[["Mx", "My"]].to_numpy() - at) ** 2).sum(axis=1)
    out = {"poses": int(by_pose.ngroups), "streams": int(by_pose.size().max()),
           "within_pose": float(np.median(np.sqrt(pd.Series(d2).groupby(
               readings["pose"].to_numpy()).mean()))),
           "pose_mean": float(np.median(np.hypot(means["Mx"], means["My"])))}
    targets = ["octant"] + (["yaw_sign"] if (readings["yaw"] != 0).any() else [])
    for t in targets:
        out[f"{t}_chance"] = float(readings[t].value_counts(normalize=True).max())
        out[f"{t}_single"] = _classifier_accuracy(readings[cols].to_numpy(),
                                                  readings[t].to_numpy(),
                                                  readings["pose"].to_numpy())
        out[f"{t}_pose_mean"] = _classifier_accuracy(means[cols].to_numpy(),
                                                     means[t].to_numpy(),
                                                     means.index.to_numpy())
    if peg is not None:
        u = uniform_pressure_torques(peg, means)
        ok = u["uMx"].notna().to_numpy()
        for t in targets:
            out[f"{t}_uniform"] = _classifier_accuracy(u.to_numpy()[ok], means[t].to_numpy()[ok],
                                                       means.index.to_numpy()[ok])
    return out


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


def learnt_vs_random(run, mode: str, seed: int = 0, progress: bool = False) -> pd.DataFrame:
    """The learnt controller of a chapter learning run (a :class:`~replica.experiments.ch5.
    LearningRun`; learning off, at its last temperature), the same with each state's action
    values shuffled (:func:`shuffled_actions`) and the random controller on the same
    :attr:`Scale.oracle_trials` starts (a stream of their own), in the chapter's cell within
    the run's timeout: one row per controller with :func:`drift_summary`'s columns and the
    median number of updates the run's table had given the states each controller perceived
    (its visits, :func:`perceived_visits`): a controller that seeks the least-updated states
    perceives states with fewer. Not cached: a few minutes in full mode."""
    from ..agent import LearningPolicy
    from . import ch5
    peg = run.peg
    env = _variant_env(peg, "model", run.timeout)
    n = scale(mode).oracle_trials
    key = ch5._key(f"drift_{peg}", seed)
    threshold = max(abs(v) for v in run.perception.regions.settings()["thresholds"])
    half = env.cell.control.explore_half_width
    rows = []
    twin = shuffled_actions(run.learner, ch5._key(f"shuffle_{peg}", seed))
    for name, policy, perception in (
            ("learnt, learning off", LearningPolicy(run.learner, learn=False), run.perception),
            ("learnt, actions shuffled", LearningPolicy(twin, learn=False), run.perception),
            ("random", RandomPolicy(env.n_actions), None)):
        s = sensing_samples(env, n, seed=key, policy=policy, perception=perception,
                            progress=progress)
        rows.append({"peg": peg, "controller": name, **drift_summary(s, half, threshold),
                     "median visits of the perceived states": float(np.median(
                         perceived_visits(s, run.perception, run.learner)))})
    return pd.DataFrame(rows)


def perceived_visits(samples: pd.DataFrame, perception, learner) -> np.ndarray:
    """For each perception of :func:`sensing_samples` rows, the number of updates
    ``learner``'s table holds for the state ``perception`` gives it (the sum over actions of
    ``learner.N_``)."""
    obs = ({"torque": np.array([r.Mx, r.My, r.Mz]),
            "location": np.array([r.loc_x, r.loc_y, r.loc_yaw])}
           for r in samples.itertuples(index=False))
    states = np.fromiter((perception(o) for o in obs), dtype=np.int64, count=len(samples))
    return np.asarray(learner.N_).sum(axis=1)[states]


# ---------------------------------------------------------------------------- experiments
@dataclass(frozen=True)
class Scale:
    """Sizes of the diagnostics of one mode: random trials per cell variant and peg for the
    information measures, oracle-policy trials per peg, Markov-state learning trials, the
    static torque-map grid and the SOM recipe fitted to each variant's samples."""

    info_trials: int
    oracle_trials: int
    markov_trials: int
    map_radii_mm: tuple
    map_yaws_deg: tuple
    som_phases: tuple
    spread_poses: int = 300             # poses of :func:`reading_spread`, 3 streams each


SCALES = {
    "smoke": Scale(2, 1, 2, (0.0, 0.4), (-2.0, 0.0, 2.0), ((500, 0.1, 4.0), (2000, 0.05, 2.0)),
                   spread_poses=3),
    "quick": Scale(6, 3, 20, (0.0, 0.4), (-3.0, 0.0, 3.0),
                   ((5000, 0.1, 4.0), (50_000, 0.05, 2.0)), spread_poses=20),
    "full": Scale(150, 100, 1500, (0.0, 0.2, 0.4, 0.6, 0.8), (-4.0, -2.0, -1.0, 0.0, 1.0, 2.0, 4.0),
                  ((150_000, 0.1, 4.0), (1_500_000, 0.05, 2.0))),
}

#: the cell variants compared: the chapter's model; the same with the compliant grasp of the
#: pads-and-backlash reading (1 N m/rad) and per-channel standardised torques into the map;
#: and the earlier cell (1-degree rotation steps, a +-2.5 mm exploration square). None: the
#: chapter's setting (the map's scaling: :data:`replica.experiments.ch5.SOM_SCALING`)
VARIANTS = {
    "model": {"grasp_stiffness": None, "step_angle_deg": None, "explore_half_width": None,
              "scaling": None},
    "compliant grasp, standardised map": {"grasp_stiffness": 1.0, "step_angle_deg": None,
                                          "explore_half_width": None,
                                          "scaling": "standardised"},
    "earlier cell: 1 degree, 2.5 mm": {"grasp_stiffness": 50.0, "step_angle_deg": 1.0,
                                       "explore_half_width": 0.0025, "scaling": "raw"},
}


def scale(mode: str) -> Scale:
    """The diagnostics' scale of ``mode`` (smoke, quick or full)."""
    from . import pick_scale
    return pick_scale(SCALES, mode)


def _variant_env(peg: str, variant: str, timeout: float):
    from ..zebra import ControlParams
    from .ch5 import _env
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; expected one of {sorted(VARIANTS)}")
    v = VARIANTS[variant]
    scene = {} if v["grasp_stiffness"] is None else {"grasp_stiffness": v["grasp_stiffness"]}
    ctl = {k: v[k] for k in ("step_angle_deg", "explore_half_width") if v[k] is not None}
    return _env(peg, timeout, control=ControlParams(**ctl), **scene)


def _diag_dir(mode: str):
    from .ch5 import cache_dir
    return cache_dir(mode) / "diagnostics"


def variant_samples(peg: str, variant: str, mode: str, seed: int = 0) -> pd.DataFrame:
    """:func:`sensing_samples` of random trials (20 s timeout, cached) of ``peg`` in a cell
    variant of :data:`VARIANTS`."""
    sc = scale(mode)
    from .ch5 import _tag
    tag = _tag(variant, sorted(VARIANTS[variant].items()), sc.info_trials, _computation_key())
    path = _diag_dir(mode) / f"samples_{peg}_{tag}_s{seed}.csv"
    if path.is_file():
        return pd.read_csv(path)
    env = _variant_env(peg, variant, 20.0)
    from .ch5 import _key
    df = sensing_samples(env, sc.info_trials, seed=_key(f"diag_{peg}_{variant}", seed))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.csv")
    df.to_csv(tmp, index=False)
    import os
    os.replace(tmp, path)
    return df


def variant_perception(peg: str, variant: str, samples: pd.DataFrame, mode: str,
                       seed: int = 0):
    """The thesis's perception with a 6x4 map fitted to the in-contact torques of
    ``samples``, scaled as the variant says (the mode's SOM recipe)."""
    from ..agent import Perception
    from ..agent import SOMFeatures as _F
    from ..som import SOM, Phase
    from .ch5 import _key
    sc = scale(mode)
    X = samples.loc[samples["Fz"] < CONTACT_FZ, ["Mx", "My", "Mz"]].to_numpy()
    from .ch5 import SOM_SCALING, _som_scaling
    center, spread = _som_scaling(X, VARIANTS[variant]["scaling"] or SOM_SCALING)
    som = SOM(6, 4, topology="hexa", neighborhood="bubble",
              phases=[Phase(int(n), a, r) for n, a, r in sc.som_phases], order="shuffle",
              random_state=np.random.default_rng(_key(f"diag_som_{peg}_{variant}", seed))).fit(
                  (X - center) / spread)
    return Perception(_F(som, center, spread),
                      LocationRegions(n_angle_segments=1 if peg == "cylinder" else 3))


def information_table(mode: str, seed: int = 0, pegs=("cylinder", "square", "triangle"),
                      variants=None) -> pd.DataFrame:
    """:func:`state_information` for every peg and cell variant, with the correlation of Mz
    with the yaw error, the share of perceptions in the middle angle segment and the random
    trials' success (within 20 s) beside it."""
    variants = list(VARIANTS) if variants is None else list(variants)
    out = []
    for peg in pegs:
        for v in variants:
            s = variant_samples(peg, v, mode, seed)
            p = variant_perception(peg, v, s, mode, seed)
            t = state_information(s, p, action_frame_yaw_deg=0.0)
            if peg == "cylinder":      # its rotation does not matter
                t = t[t["target"] != "yaw_sign"].reset_index(drop=True)
            inside = s[s["Fz"] < CONTACT_FZ]
            c = (float(np.corrcoef(inside["Mz"], inside["yaw_error"])[0, 1])
                 if peg != "cylinder" and inside["yaw_error"].std() > 0 else np.nan)
            occ = angle_segment_occupancy(s)
            t.insert(0, "variant", v)
            t.insert(0, "peg", peg)
            t["corr_Mz_yaw"] = c
            t["middle_segment"] = float(occ.iloc[1]) if peg != "cylinder" else np.nan
            t["random_success"] = float(s.groupby("trial")["success"].first().mean())
            out.append(t)
    return pd.concat(out, ignore_index=True)


def oracle_log(peg: str, mode: str, seed: int = 0) -> pd.DataFrame:
    """The trial log of the oracle policy (:func:`oracle_policy`) on ``peg`` in the
    chapter's cell (30 s timeout, :attr:`Scale.oracle_trials` trials). Cached."""
    from ..agent import run_trials
    from .ch5 import _key, cache_dir
    sc = scale(mode)
    env = _variant_env(peg, "model", 30.0)
    folder = cache_dir(mode) / f"oracle_{peg}_{sc.oracle_trials}_{_computation_key()}_s{seed}"
    return run_trials(env, None, oracle_policy(), sc.oracle_trials,
                      seed=_key(f"oracle_{peg}", seed), checkpoint_dir=folder, progress=False)


def oracle_rates(mode: str, seed: int = 0) -> pd.DataFrame:
    """Success of the oracle policy (:func:`oracle_policy`) per peg, within 20 s and 30 s,
    and its median time, from the chapter's cell."""
    rows = []
    for peg in ("cylinder", "square", "triangle"):
        log = oracle_log(peg, mode, seed)
        ok = log["success"].to_numpy()
        t = log["time"].to_numpy()
        rows.append({"peg": peg, "trials": len(log),
                     "within 20 s (%)": 100 * (ok & (t <= 20)).mean(),
                     "within 30 s (%)": 100 * ok.mean(), "median time (s)": float(np.median(t))})
    return pd.DataFrame(rows)


def markov_run(peg: str, mode: str, seed: int = 0, progress: bool = False):
    """The unchanged learner (the chapter's settings) on :class:`OracleState`, the Markov
    control state, in the chapter's cell: returns ``(log, learner)``; the learner's ceiling."""
    from . import ch5
    sc = scale(mode)
    timeout = 20.0 if peg == "cylinder" else 30.0
    env = _variant_env(peg, "model", timeout)
    tag = ch5._tag(peg, sc.markov_trials, sorted(ch5.LEARNER.items()), ch5.TIMEOUT_TERMINAL,
                   _computation_key())
    return _control_learning(env, OracleState(env), peg, f"markov_{peg}",
                             f"markov_{peg}_{tag}", mode, seed, progress, f"markov {peg}")


def _control_learning(env, state, peg, stream, folder, mode, seed, progress, desc):
    """The chapter's learner on a control state for :attr:`Scale.markov_trials` trials,
    checkpointed under the chapter's cache as ``folder``: ``(log, learner)``."""
    from ..agent import LearningPolicy, run_trials
    from . import ch5
    learner = ch5._learner(state, peg)
    log = run_trials(env, state, LearningPolicy(learner), scale(mode).markov_trials,
                     seed=ch5._key(stream, seed),
                     checkpoint_dir=ch5.cache_dir(mode) / f"{folder}_s{seed}",
                     progress=progress, desc=desc, timeout_terminal=ch5.TIMEOUT_TERMINAL)
    return log, learner


def ablation_run(peg: str, name: str, mode: str, seed: int = 0, progress: bool = False):
    """The unchanged learner on :class:`FactoredState` ``ABLATIONS[name]`` (the chapter's
    perception, one part replaced by the truth) in the chapter's cell, for as many trials as
    :func:`markov_run`: returns ``(log, learner)``. Cached."""
    from . import ch5
    if name not in ABLATIONS:
        raise ValueError(f"unknown ablation {name!r}; expected one of {sorted(ABLATIONS)}")
    if peg not in ("square", "triangle"):
        raise ValueError(f"ablations are for the square and the triangle, got {peg!r}")
    env = _variant_env(peg, "model", 30.0)
    state = FactoredState(env, ch5.state_perception(peg, peg, mode, seed), *ABLATIONS[name])
    tag = ch5._tag(peg, name, scale(mode).markov_trials, sorted(ch5.LEARNER.items()),
                   ch5.TIMEOUT_TERMINAL, ch5._som_tag(ch5.scale(mode), peg), _computation_key())
    return _control_learning(env, state, peg, f"ablation_{peg}_{name}",
                             f"ablation_{peg}_{name.replace(' ', '-')}_{tag}", mode, seed,
                             progress, f"{name} {peg}")


def ablation_table(peg: str, mode: str, seed: int = 0, within: float = 30.0,
                   last: int = 300) -> pd.DataFrame:
    """The 2 x 2 ablation of ``peg``'s state at equal trial counts: success within ``within``
    seconds over the last ``last`` of the Markov control's trial count, for the thesis's state
    (the chapter's learning run cut to that count), the two :data:`ABLATIONS` and the Markov
    state (:func:`markov_run`), with their state counts and table coverage."""
    from . import ch5
    n = scale(mode).markov_trials
    last = min(last, n)
    thesis = ch5.learning_run(peg, mode, seed, progress=False)
    runs = {("perceived", "perceived"): (thesis.log.iloc[:n], thesis.learner, "thesis state")}
    for name, parts in ABLATIONS.items():
        log, learner = ablation_run(peg, name, mode, seed)
        runs[parts] = (log, learner, name)
    log, learner = markov_run(peg, mode, seed)
    runs[("true", "true")] = (log, learner, "Markov state")
    rows = []
    for (position, yaw), (log, learner, label) in runs.items():
        k = len(log)
        rows.append({"state": label, "position": position, "yaw": yaw,
                     "states": learner.n_states, "trials": k,
                     "first (%)": ch5.success_rate(log, within=within, first=min(last, k)),
                     "last (%)": ch5.success_rate(log, within=within, last=min(last, k)),
                     "untried_share": table_coverage(learner)["untried_share"]
                     if label != "thesis state" else np.nan})
    return pd.DataFrame(rows)


def torque_maps(peg: str, mode: str, seed: int = 0) -> pd.DataFrame:
    """:func:`torque_map` of ``peg`` with the chapter's grasp and with the compliant one of
    the pads-and-backlash reading (column ``grasp``, N m/rad)."""
    from ..zebra import Scene
    sc = scale(mode)
    out = []
    for g in sorted({Scene().grasp_stiffness, 1.0}):
        m = torque_map(peg, sc.map_radii_mm, sc.map_yaws_deg if peg != "cylinder" else (0.0,),
                       scene_kw={"grasp_stiffness": g}, seed=seed)
        m.insert(0, "grasp", g)
        out.append(m)
    return pd.concat(out, ignore_index=True)


#: what the cached diagnostics compute with (beyond the chapter's learner and cell, which the
#: chapter's cache folder is keyed by): their code keys the cached files
_CACHED_CODE = ("sensing_samples", "_peg_contact_positions", "oracle_policy", "OracleState",
                "FactoredState", "ABLATIONS", "VARIANTS", "_variant_env", "_control_learning",
                "oracle_log", "variant_samples", "markov_run", "ablation_run")


@functools.lru_cache(maxsize=1)
def _computation_key() -> str:
    """A short hash of the code in :data:`_CACHED_CODE`, without docstrings and comments."""
    from .ch5 import _named_code_key
    return _named_code_key(__name__, _CACHED_CODE)


def tasks(mode: str) -> list[tuple]:
    """The diagnostics' cached computations as tasks of the chapter's graph
    (:func:`replica.experiments.ch5.tasks`): ``(key, dependencies, cost)``, keys starting
    with ``"diag"``, the cost in simulated seconds (failed trials at their timeout)."""
    sc = scale(mode)
    out = []
    for peg in ("cylinder", "square", "triangle"):
        for v in VARIANTS:
            out.append((("diag", "samples", peg, v), (), sc.info_trials * 20.0 * 0.9))
        out.append((("diag", "oracle", peg), (), sc.oracle_trials * 15.0))
    for peg in ("square", "triangle"):
        out.append((("diag", "markov", peg), (), sc.markov_trials * 30.0 * 0.6))
        for name in ABLATIONS:
            out.append((("diag", "ablation", peg, name), (("som", peg),),
                        sc.markov_trials * 30.0 * 0.9))
    return out


def run_task(key, mode: str, seed: int = 0) -> None:
    """Compute (or find in the cache) the diagnostic of a key of :func:`tasks`."""
    what, *args = key[1:]
    if what == "samples":
        variant_samples(*args, mode, seed)
    elif what == "oracle":
        oracle_log(*args, mode, seed)
    elif what == "markov":
        markov_run(*args, mode, seed)
    elif what == "ablation":
        ablation_run(*args, mode, seed)
    else:
        raise ValueError(f"unknown diagnostics task {key!r}")


def success_by_start(log: pd.DataFrame, column: str, edges, block: int) -> pd.DataFrame:
    """Per cent of successful trials of a log by the start's ``column`` (``"abs_yaw"``:
    ``|start_yaw|``, degrees; ``"radius"``: the start offset, mm) in bins ``edges``, per
    consecutive block of ``block`` trials: does learning help the easy starts and the hard
    ones alike?"""
    if column == "abs_yaw":
        x = log["start_yaw"].abs().to_numpy()
    elif column == "radius":
        x = 1e3 * np.hypot(log["start_dx"], log["start_dy"]).to_numpy()
    else:
        raise ValueError(f"column must be 'abs_yaw' or 'radius', got {column!r}")
    b = np.arange(len(log)) // block
    bins = pd.cut(x, edges, include_lowest=True)
    df = pd.DataFrame({"block": b * block + 1, "bin": bins,
                       "success": log["success"].to_numpy(dtype=float) * 100})
    return df.pivot_table(index="block", columns="bin", values="success", aggfunc="mean",
                          observed=False)
