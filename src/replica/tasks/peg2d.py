"""The 2-D peg-in-hole task of thesis Sects. 4.2-4.3: contact states, sensed forces, figures.

A rectangular peg of width ``w`` (the unit of length) and height ``h = 2 w`` is to enter a
chamferless hole of width ``W`` and unbounded depth. The clearance ratio is
``c = (W - w) / W`` (1% in Sect. 4.3.1), so ``W = w / (1 - c)``.

Frames and poses
----------------
Hole frame: origin at the centre of the hole mouth, x to the right, y up. The hole corners are
``HL = (-W/2, 0)`` and ``HR = (W/2, 0)``; the material is the two quadrants
``{y < 0, |x| > W/2}``, bounded by the surfaces ``y = 0, |x| >= W/2`` and the walls
``x = -+W/2, y <= 0``. A peg pose is its tilt ``theta`` (counter-clockwise positive, the
angle ``alpha`` of Sect. 4.5.1) and the position of its bottom-left corner ``BL`` (the
coordinates ``(x_p, y_p)`` of Sect. 4.5.1). With the peg axes ``u = (cos t, sin t)`` along the
bottom edge and ``v = (-sin t, cos t)`` along the axis::

    BR = BL + w u,   TL = BL + h v,   TR = BR + h v,   S = BL + (w/2) u + h v

``S``, the middle of the top edge, is the virtual force sensor (Sect. 4.3.1). For a reaction
``F`` (hole frame) applied at ``P`` it reads ``fx = F.u``, ``fy = F.v`` and the torque
``m = (P - S) x F = r_x F_y - r_y F_x``. Forces are normalised to unit length (Sect. 4.3.1:
"only the orientation of the force vector depends on the surfaces in contact"); the torque is
that of the reactions themselves, of unit size for one contact (Sect. 4.3.2: "the two force
components, normalized to unit module, and the appropriate torque value").

Contact states (Fig. 4.2, Table 4.14), for ``theta > 0``
--------------------------------------------------------
With ``t* = arccos(w / W)`` (8.07 degrees at c = 1%), the tilt at which the peg's bottom edge
spans the hole exactly (``W cos t* = w``):

* ``p1`` ([S5, c1], constraint r1): ``HR`` on the bottom edge at ``s`` from ``BL``,
  ``BL = HR - s u``; reaction ``+v``. ``s`` is uniform in ``(w/2, min(w, W cos t))``: beyond
  ``W cos t`` the left side meets ``HL``; below ``w/2`` see *p1 reading* below.
* ``p2`` ([S4|S5|S6, c2], r2): ``HL`` on the left side at ``t_s`` from ``BL``,
  ``BL = HL - t_s v``; reaction ``+u``. ``t_s`` uniform in ``(0, min(h, t_max(t)))`` with
  ``t_max = (W - w cos t) / sin t`` for ``t <= t*`` (then ``BR`` reaches the right wall: p6)
  and ``t_max = W sin t`` for ``t >= t*`` (then the bottom edge reaches ``HR``: p3).
* ``p3`` ([S5, c1, c2], r1 and r2): bottom edge on ``HR`` and left side on ``HL``;
  ``BL, HR, HL`` form a right triangle, so ``s = W cos t``, ``t_s = W sin t``. Exists for
  ``t >= t*`` (``s <= w``) and ``W sin t <= h``.
* ``p4`` ([S0|S3, c0], r0): ``BL`` on the surface beside the hole, ``BL = (x, 0)`` with ``x``
  uniform over ``[-W/2 - w, -W/2) U (W/2, W/2 + w]``; reaction ``(0, 1)``.
* ``p5`` ([S6, c3], r3): ``BR = (W/2, -d)`` on the right wall, reaction ``(-1, 0)``, ``d``
  uniform in ``(0, min(h, d_max(t)))`` with ``d_max = (W cos t - w) / sin t``: the left side
  crosses ``y = 0`` at ``x = W/2 - w cos t - (d + w sin t) tan t``, which must stay
  ``>= -W/2``. Exists for ``t < t*``.
* ``p6`` ([S6, c2, c3], r2 and r3), jamming: ``HL`` on the left side and ``BR`` on the right
  wall: ``t_s = (W - w cos t) / sin t``, ``d = t_s cos t - w sin t``. Needs ``t_s <= h``, i.e.
  ``w cos t + h sin t >= W``, i.e. ``t >= atan2(h, w) - arccos(W / sqrt(w^2 + h^2))`` (0.29
  degrees at c = 1%), and ``d > 0``, i.e. ``t < t*``.

``p1*`` .. ``p6*`` are the mirror images (``x -> -x``, tilt ``-theta``): the same
construction at ``|theta|``, reflected, so ``(fx, fy, m) -> (-fx, fy, -m)``.

Tilts are uniform over each state's feasible part of ``(0, max_tilt]`` (15 degrees,
Sect. 4.3.1), the free position parameter uniform over its range at that tilt.

p1 reading
----------
Anywhere on the bottom edge (``s`` in ``(0, w)``) the torque ``m = s - w/2`` of p1 takes both
signs and p1, p1* would have the same distribution of ``(fx, fy, m) = (0, 1, +-(s - w/2))``.
The text says instead that p1 and p1* only overlap slightly, that p1 and p4 differ in the sign
of the torque and that p1 and p4* share it (Sect. 4.3.1). That holds when ``HR`` touches the
half of the bottom edge nearer ``BR`` (the peg's axis over the hole mouth), ``s > w/2``, which is
the default; ``p1_whole_face=True`` gives the whole edge.

Friction (Sect. 4.3.2)
----------------------
With Coulomb friction ``mu`` each reaction is its contact normal rotated by an angle uniform in
``[-atan(mu), atan(mu)]`` (uniform in the friction cone). Two-point states (p3, p6) combine
their two reactions with independent magnitudes uniform in ``(0, 1]``; the total force is
normalised and the torque is that of the combination. (Scaling the torque with the force
would blow it up where the two reactions of a jam nearly cancel: the thesis's p6 samples in
Table 4.12 have ``|m| < 0.7``.)

Example
-------
>>> from replica.tasks.peg2d import PegHole, sample
>>> X, y = sample(PegHole(clearance=0.01), ["p1", "p4"], 3, random_state=0)
>>> X.shape, y.tolist()
((6, 3), ['p1', 'p1', 'p1', 'p4', 'p4', 'p4'])
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np

from replica._validation import check_random_state

STATES = ("p1", "p2", "p3", "p4", "p5", "p6")
MIRRORED = tuple(s + "*" for s in STATES)
ALL_STATES = STATES + MIRRORED

#: Peg elements: corners, then edges (bottom BL-BR, right BR-TR, top TR-TL, left TL-BL).
PEG_CORNERS = ("BL", "BR", "TR", "TL")
PEG_EDGES = ("bottom", "right", "top", "left")
#: Hole elements: the two corners, the two surfaces beside the mouth and the two walls.
HOLE_ELEMENTS = ("HL", "HR", "surface_left", "surface_right", "wall_left", "wall_right")

#: The element pairs (peg element, hole element) each state touches; p4's surface is either.
STATE_CONTACTS = {
    "p1": (("bottom", "HR"),),
    "p2": (("left", "HL"),),
    "p3": (("bottom", "HR"), ("left", "HL")),
    "p4": (("BL", "surface_left|surface_right"),),
    "p5": (("BR", "wall_right"),),
    "p6": (("left", "HL"), ("BR", "wall_right")),
}

_MIRROR_NAMES = {"BL": "BR", "BR": "BL", "TL": "TR", "TR": "TL", "left": "right",
                 "right": "left", "bottom": "bottom", "top": "top", "HL": "HR", "HR": "HL",
                 "surface_left": "surface_right", "surface_right": "surface_left",
                 "wall_left": "wall_right", "wall_right": "wall_left"}

#: Fig. 4.1: an insertion from the left at a large tilt: p4 -> p2 -> p3, then (after a
#: back-step and a rotation below t*) p5 -> p6, as in the plan of Sect. 4.5.3.
#: Each entry: (state, tilt in degrees, position fraction or None).
FIG_4_1_SEQUENCE = (("p4", 11.0, 0.4), ("p2", 11.0, 0.5), ("p3", 11.0, None),
                    ("p5", 4.0, 0.5), ("p6", 4.0, None))

__all__ = ["STATES", "MIRRORED", "ALL_STATES", "PEG_CORNERS", "PEG_EDGES", "HOLE_ELEMENTS",
           "STATE_CONTACTS", "FIG_4_1_SEQUENCE", "PegHole", "tilt_range", "peg_corners",
           "sensor_point", "sensor_wrench", "configuration", "sample_configurations", "sample",
           "contacts", "penetration_area"]


@dataclass(frozen=True)
class PegHole:
    """The task geometry: clearance ratio ``c = (W - w) / W``, peg ``width`` ``w``, peg height
    ``height_ratio * w`` and the largest tilt, in degrees (Sect. 4.3.1: c = 1%, h = 2 w,
    15 degrees)."""

    clearance: float = 0.01
    width: float = 1.0
    height_ratio: float = 2.0
    max_tilt_deg: float = 15.0

    def __post_init__(self):
        c = self.clearance
        if not isinstance(c, Real) or isinstance(c, bool) or not np.isfinite(c) or not (
                0.0 < c < 1.0):
            raise ValueError(
                f"clearance must be > 0 and < 1 (the ratio (W - w) / W), got {c!r}")
        for name in ("width", "height_ratio"):
            v = getattr(self, name)
            if not isinstance(v, Real) or isinstance(v, bool) or not np.isfinite(v) or v <= 0:
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        t = self.max_tilt_deg
        if not isinstance(t, Real) or isinstance(t, bool) or not np.isfinite(t) or not (
                0.0 < t < 90.0):
            raise ValueError(f"max_tilt_deg must be in (0, 90) degrees, got {t!r}")

    @property
    def height(self) -> float:
        """Peg height ``h = height_ratio * w``."""
        return float(self.height_ratio * self.width)

    @property
    def hole_width(self) -> float:
        """Hole width ``W = w / (1 - c)``."""
        return float(self.width / (1.0 - self.clearance))

    @property
    def max_tilt(self) -> float:
        """Largest tilt in radians."""
        return float(np.deg2rad(self.max_tilt_deg))

    @property
    def critical_tilt(self) -> float:
        """``t* = arccos(w / W)`` (radians): the bottom edge spans the hole mouth exactly.

        p3 exists only at ``theta >= t*``, p5 and p6 only below it."""
        return float(np.arccos(self.width / self.hole_width))

    @property
    def jam_tilt(self) -> float:
        """Smallest tilt of p6 (radians): ``HL`` at the top of the left side while ``BR`` is on
        the right wall, ``w cos t + h sin t = W``; NaN if the peg is too short to jam."""
        w, h, W = self.width, self.height, self.hole_width
        R = np.hypot(w, h)
        if W > R:
            return float("nan")
        return float(max(0.0, np.arctan2(h, w) - np.arccos(W / R)))


# ---------------------------------------------------------------------------- checks
def check_task(task):
    """``task`` if it is a :class:`PegHole`, else a TypeError naming it."""
    if not isinstance(task, PegHole):
        raise TypeError(f"task must be a PegHole, got {type(task).__name__}")


def _check_state(state) -> str:
    if not isinstance(state, str) or state not in ALL_STATES:
        raise ValueError(f"unknown state {state!r}; expected one of {ALL_STATES}")
    return state


def check_states(states) -> list[str]:
    """``states`` (one name or several) as a list of known contact states, else a
    ValueError naming the unknown one."""
    if isinstance(states, str):
        states = [states]
    if not isinstance(states, Sequence) and not isinstance(states, np.ndarray):
        raise TypeError(f"states must be a state name or a sequence of them, got "
                        f"{type(states).__name__}")
    states = [str(s) if isinstance(s, np.str_) else s for s in states]
    if len(states) == 0:
        raise ValueError("states is empty; give at least one of " + ", ".join(ALL_STATES))
    return [_check_state(s) for s in states]


def check_count(n, name) -> int:
    """``n`` as a positive int, else a ValueError naming ``name``."""
    if not isinstance(n, Integral) or isinstance(n, bool) or n < 1:
        raise ValueError(f"{name} must be a positive integer, got {n!r}")
    return int(n)


def _check_mu(mu) -> float:
    if not isinstance(mu, Real) or isinstance(mu, bool) or not np.isfinite(mu) or mu < 0:
        raise ValueError(f"mu must be a finite number >= 0 (Coulomb friction), got {mu!r}")
    return float(mu)


def _base(state: str) -> tuple[str, bool]:
    return (state[:-1], True) if state.endswith("*") else (state, False)


# ---------------------------------------------------------------------------- geometry
def _axes(theta):
    t = np.asarray(theta, dtype=float)
    c, s = np.cos(t), np.sin(t)
    return np.stack([c, s], axis=-1), np.stack([-s, c], axis=-1)


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _check_pose(theta, BL) -> tuple[float, np.ndarray]:
    """One pose: a finite tilt (radians) and a finite bottom-left corner (2,)."""
    try:
        t = float(theta)
    except (TypeError, ValueError):
        raise TypeError(f"theta must be one number (radians), got {theta!r}") from None
    p = np.asarray(BL, dtype=float)
    if p.size != 2:
        raise ValueError(f"BL must be a point (x, y), got shape {p.shape}")
    if not (np.isfinite(t) and np.all(np.isfinite(p))):
        raise ValueError(f"the pose must be finite, got theta={theta!r}, BL={p.tolist()}")
    return t, p.reshape(2)


def peg_corners(task: PegHole, theta, BL) -> np.ndarray:
    """Corners ``BL, BR, TR, TL`` of the peg at tilt ``theta`` (radians) with bottom-left
    corner ``BL``; shape ``(..., 4, 2)`` for ``theta`` of shape ``(...)``."""
    check_task(task)
    u, v = _axes(theta)
    BL = np.asarray(BL, dtype=float)
    BR = BL + task.width * u
    return np.stack([BL, BR, BR + task.height * v, BL + task.height * v], axis=-2)


def sensor_point(task: PegHole, theta, BL) -> np.ndarray:
    """The sensor ``S = BL + (w/2) u + h v``, the middle of the top edge (Sect. 4.3.1)."""
    check_task(task)
    u, v = _axes(theta)
    return np.asarray(BL, dtype=float) + 0.5 * task.width * u + task.height * v


def sensor_wrench(task: PegHole, theta, BL, point, force) -> np.ndarray:
    """What the sensor reads for a force ``force`` (hole frame) on the peg at ``point``.

    Returns ``(..., 3)``: ``fx = F.u``, ``fy = F.v`` (peg frame) and the torque about the
    sensor, ``m = (P - S) x F``. The force is used as given (not normalised).
    """
    u, v = _axes(theta)
    F = np.asarray(force, dtype=float)
    r = np.asarray(point, dtype=float) - sensor_point(task, theta, BL)
    return np.stack([np.sum(F * u, axis=-1), np.sum(F * v, axis=-1), _cross(r, F)], axis=-1)


# ---------------------------------------------------------------------------- ranges
def _base_tilt_range(task: PegHole, base: str, p1_whole_face: bool) -> tuple[float, float]:
    """Feasible tilts ``(lo, hi)`` of an unmirrored state within ``(0, max_tilt]``; raises
    if empty."""
    w, h, W = task.width, task.height, task.hole_width
    top, tc = task.max_tilt, task.critical_tilt
    if base in ("p2", "p4"):
        lo, hi = 0.0, top
    elif base == "p1":
        # s must fit in (lo_s, W cos t): W cos t > w/2 unless the whole face is allowed
        lo, hi = 0.0, top if p1_whole_face else min(top, float(np.arccos(w / (2 * W))))
    elif base == "p3":
        lo, hi = tc, min(top, float(np.arcsin(min(1.0, h / W))))
    elif base == "p5":
        lo, hi = 0.0, min(top, tc)
    else:  # p6
        lo, hi = task.jam_tilt, min(top, tc)
        if not np.isfinite(lo):
            lo = hi = 0.0
    if not hi > lo:
        raise ValueError(
            f"state {base} is infeasible for {task}: its tilts would lie in "
            f"[{np.rad2deg(lo):.3f}, {np.rad2deg(hi):.3f}] degrees (t* = arccos(w/W) = "
            f"{np.rad2deg(tc):.3f} degrees)")
    return lo, hi


def tilt_range(task: PegHole, state: str, *, p1_whole_face: bool = False) -> tuple[float, float]:
    """The tilts ``(lo, hi)`` (radians) at which ``state`` exists within the task's tilt limit.

    Unmirrored states have ``0 <= lo < hi <= max_tilt``, mirrored ones ``(-hi, -lo)``. p3
    starts at ``t* = arccos(w/W)``, p5 and p6 end there, p6 starts at :attr:`PegHole.jam_tilt`.
    A ``ValueError`` if the state is infeasible (e.g. p3 when ``t* > max_tilt``).
    """
    check_task(task)
    base, mirrored = _base(_check_state(state))
    lo, hi = _base_tilt_range(task, base, p1_whole_face)
    return (-hi, -lo) if mirrored else (lo, hi)


def _p2_ts_max(task, t):
    w, h, W = task.width, task.height, task.hole_width
    s = np.sin(t)
    jam = (W - w * np.cos(t)) / np.where(s > 0, s, np.inf)
    return np.minimum(h, np.where(t <= task.critical_tilt, jam, W * s))


def _build(task: PegHole, base: str, t, q, p1_whole_face: bool) -> dict:
    """Poses of an unmirrored state at tilts ``t`` (n,) and position fractions ``q`` (n,)."""
    w, h, W = task.width, task.height, task.hole_width
    half = W / 2
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    n = t.shape[0]
    u, v = _axes(t)
    c, s_ = np.cos(t), np.sin(t)
    HL = np.broadcast_to([-half, 0.0], (n, 2))
    HR = np.broadcast_to([half, 0.0], (n, 2))
    up = np.broadcast_to([0.0, 1.0], (n, 2))
    left = np.broadcast_to([-1.0, 0.0], (n, 2))
    if base == "p1":
        lo = 0.0 if p1_whole_face else 0.5 * w
        hi = np.minimum(w, W * c)
        s = lo + q * (hi - lo)
        BL = HR - s[:, None] * u
        points, normals, elements = [HR], [v], [("bottom", "HR")]
    elif base == "p2":
        ts = q * _p2_ts_max(task, t)
        BL = HL - ts[:, None] * v
        points, normals, elements = [HL], [u], [("left", "HL")]
    elif base == "p3":
        BL = HR - (W * c)[:, None] * u
        points, normals, elements = [HR, HL], [v, u], [("bottom", "HR"), ("left", "HL")]
    elif base == "p4":
        x = np.where(q < 0.5, -half - w + 2 * q * w, half + (2 * q - 1) * w)
        BL = np.stack([x, np.zeros(n)], axis=-1)
        side = np.where(q < 0.5, "surface_left", "surface_right")
        points, normals, elements = [BL], [up], [None]
    elif base == "p5":
        d_max = np.where(s_ > 0, (W * c - w) / np.where(s_ > 0, s_, 1.0), np.inf)
        d = q * np.minimum(h, d_max)
        BR = np.stack([np.full(n, half), -d], axis=-1)
        BL = BR - w * u
        points, normals, elements = [BR], [left], [("BR", "wall_right")]
    elif base == "p6":
        ts = (W - w * c) / s_
        BL = HL - ts[:, None] * v
        BR = BL + w * u
        BR = np.stack([np.full(n, half), BR[:, 1]], axis=-1)  # exactly on the wall
        points, normals, elements = [HL, BR], [u, left], [("left", "HL"), ("BR", "wall_right")]
    else:  # pragma: no cover - checked by callers
        raise ValueError(f"unknown state {base!r}")
    el = np.empty((n, len(elements), 2), dtype="<U13")
    for k, pair in enumerate(elements):
        if pair is None:  # p4: BL on the surface of either side
            el[:, k, 0], el[:, k, 1] = "BL", side
        else:
            el[:, k, 0], el[:, k, 1] = pair
    return {"theta": t.copy(), "BL": np.array(BL, dtype=float),
            "points": np.stack([np.array(p, dtype=float) for p in points], axis=1),
            "normals": np.stack([np.array(nv, dtype=float) for nv in normals], axis=1),
            "elements": el}


def _mirror(task: PegHole, cfg: dict) -> dict:
    """Reflect poses in ``x -> -x``: the mirror of ``BR`` is the new ``BL``, tilt ``-theta``."""
    flip = np.array([-1.0, 1.0])
    t = cfg["theta"]
    u, _ = _axes(t)
    BR = cfg["BL"] + task.width * u
    el = np.vectorize(_MIRROR_NAMES.__getitem__, otypes=["<U13"])(cfg["elements"])
    return {"theta": -t, "BL": BR * flip, "points": cfg["points"] * flip,
            "normals": cfg["normals"] * flip, "elements": el}


def _open_uniform(rng, size):
    """Uniform draws in the open interval (0, 1)."""
    q = rng.random(size)
    q[q == 0.0] = 0.5
    return q


def _configurations(task, state, n, rng, p1_whole_face):
    base, mirrored = _base(state)
    lo, hi = _base_tilt_range(task, base, p1_whole_face)
    t = lo + _open_uniform(rng, n) * (hi - lo)
    q = _open_uniform(rng, n) if base not in ("p3", "p6") else np.full(n, np.nan)
    cfg = _build(task, base, t, q, p1_whole_face)
    if mirrored:
        cfg = _mirror(task, cfg)
    cfg["state"] = state
    cfg["mirrored"] = mirrored
    return cfg


def sample_configurations(task: PegHole, state: str, n: int, random_state=None, *,
                          p1_whole_face: bool = False) -> dict:
    """``n`` random poses of contact state ``state`` (Sect. 4.3.1), with their contacts.

    The tilt is uniform over :func:`tilt_range`, the free position parameter (``s`` for p1,
    ``t_s`` for p2, ``x`` for p4, ``d`` for p5; none for p3 and p6) uniform over its range at
    that tilt (see the module docstring for the ranges).

    Returns a dict: ``state``; ``mirrored`` (bool); ``theta`` (n,) radians; ``BL`` (n, 2) the
    bottom-left corner; ``points`` (n, k, 2) the contact points and ``normals`` (n, k, 2) the
    unit contact normals (the frictionless reaction directions on the peg), both in the hole
    frame; ``elements`` (n, k, 2) the (peg element, hole element) names of each contact, as
    :func:`contacts` writes them. ``k`` is 1, or 2 for p3 and p6.
    """
    check_task(task)
    state = _check_state(state)
    n = check_count(n, "n")
    return _configurations(task, state, n, check_random_state(random_state), p1_whole_face)


def configuration(task: PegHole, state: str, theta: float | None = None,
                  position: float | None = None, *, p1_whole_face: bool = False) -> dict:
    """One pose of ``state`` at tilt ``theta`` (radians; negative for mirrored states; default
    the middle of :func:`tilt_range`) and ``position`` in (0, 1), the fraction along the
    state's free parameter range (default 0.5; p4: 0.25, left of the hole; below 0.5 p4 lies
    left of the hole, above right; ignored by p3 and p6, whose pose the tilt fixes). Same keys
    as :func:`sample_configurations`, without the leading sample axis; a ``ValueError`` if
    ``theta`` lies outside the state's range.
    """
    check_task(task)
    state = _check_state(state)
    base, mirrored = _base(state)
    lo, hi = tilt_range(task, state, p1_whole_face=p1_whole_face)
    if theta is None:
        theta = 0.5 * (lo + hi)
    if not isinstance(theta, Real) or not np.isfinite(theta) or not (
            lo - 1e-12 <= theta <= hi + 1e-12) or theta == 0.0:
        raise ValueError(
            f"theta={theta!r} rad is outside the tilt range of state {state}: "
            f"[{lo:.6f}, {hi:.6f}] rad = [{np.rad2deg(lo):.3f}, {np.rad2deg(hi):.3f}] degrees")
    if position is None:
        position = 0.25 if base == "p4" else 0.5
    if not isinstance(position, Real) or not (0.0 <= position <= 1.0):
        raise ValueError(f"position must be a fraction in [0, 1], got {position!r}")
    cfg = _build(task, base, np.array([abs(float(theta))]), np.array([float(position)]),
                 p1_whole_face)
    if mirrored:
        cfg = _mirror(task, cfg)
    out = {k: v[0] for k, v in cfg.items()}
    out["theta"] = float(out["theta"])
    out["state"] = state
    out["mirrored"] = mirrored
    return out


# ---------------------------------------------------------------------------- forces
def _rotate(vec, angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * vec[..., 0] - s * vec[..., 1], s * vec[..., 0] + c * vec[..., 1]],
                    axis=-1)


def _wrenches(task, cfg, mu, rng):
    """Normalised sensor readings (n, 3) for configurations ``cfg`` (Sects. 4.3.1-4.3.2)."""
    n, k = cfg["normals"].shape[:2]
    a = float(np.arctan(mu))
    phi = rng.uniform(-a, a, size=(n, k))  # drawn even when mu = 0: same stream for every mu
    if cfg.get("mirrored", False):  # the mirror of a rotation by phi is a rotation by -phi
        phi = -phi
    directions = _rotate(cfg["normals"], phi)
    theta = cfg["theta"][:, None]
    BL = cfg["BL"][:, None, :]
    each = sensor_wrench(task, theta, BL, cfg["points"], directions)  # (n, k, 3)
    if k == 1:
        return each[:, 0, :]
    mags = 1.0 - rng.random((n, k))  # in (0, 1]: never all zero
    total = np.einsum("nk,nkj->nj", mags, each)
    norm = np.hypot(total[:, 0], total[:, 1])
    bad = norm < 1e-12
    while np.any(bad):  # forces that cancel exactly: draw those magnitudes again
        mags[bad] = 1.0 - rng.random((int(bad.sum()), k))
        total[bad] = np.einsum("nk,nkj->nj", mags[bad], each[bad])
        norm[bad] = np.hypot(total[bad, 0], total[bad, 1])
        bad = norm < 1e-12
    total[:, :2] /= norm[:, None]  # the force is normalised, the torque kept (module docstring)
    return total


def sample(task: PegHole, states, n_per_state: int, mu: float = 0.0, with_angle: bool = False,
           random_state=None, *, p1_whole_face: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Sensor samples of contact states (Sects. 4.3.1-4.3.2).

    Parameters
    ----------
    task : PegHole
    states : str or sequence of str
        Names from :data:`STATES` and :data:`MIRRORED`.
    n_per_state : int
        Rows per state.
    mu : float
        Coulomb friction coefficient; each reaction is its normal rotated by an angle uniform in
        ``[-atan(mu), atan(mu)]``. ``mu = 0`` is the frictionless case. The random stream does
        not depend on ``mu``: one seed gives the same poses for every ``mu``.
    with_angle : bool
        Append the tilt ``theta`` (radians) as a fourth column (Sect. 4.3.1, states p1-4).
    random_state : int, numpy.random.Generator or None
    p1_whole_face : bool
        p1's contact anywhere on the bottom edge instead of its outer half (module docstring).

    Returns
    -------
    X : ndarray, shape (len(states) * n_per_state, 3 or 4)
        Rows ``(fx, fy, m)`` or ``(fx, fy, m, theta)``; ``fx^2 + fy^2 = 1``.
    y : ndarray of str
        The state of each row. Rows come state by state in the given order, not shuffled:
        the caller shuffles.
    """
    check_task(task)
    names = check_states(states)
    n = check_count(n_per_state, "n_per_state")
    mu = _check_mu(mu)
    for s in names:  # fail before drawing anything
        tilt_range(task, s, p1_whole_face=p1_whole_face)
    rng = check_random_state(random_state)
    blocks = []
    for s in names:
        cfg = _configurations(task, s, n, rng, p1_whole_face)
        X = _wrenches(task, cfg, mu, rng)
        if with_angle:
            X = np.column_stack([X, cfg["theta"]])
        blocks.append(X)
    y = np.repeat(np.array(names, dtype="<U3"), n)
    return np.concatenate(blocks, axis=0), y


# ---------------------------------------------------------------------------- checks of poses
def _segment_distance(p, a, b):
    ab = b - a
    L2 = float(ab @ ab)
    x = 0.0 if L2 == 0.0 else min(1.0, max(0.0, float((p - a) @ ab) / L2))
    return float(np.hypot(*(a + x * ab - p)))


def contacts(task: PegHole, theta: float, BL, tol: float = 1e-9) -> list[tuple[str, str]]:
    """Which peg element touches which hole element, from the geometry alone.

    Pairs ``(peg element, hole element)``, sorted: a hole corner (``HL``, ``HR``) within
    ``tol * max(w, h)`` of a peg corner (``BL``, ``BR``, ``TR``, ``TL``; a vertex-vertex
    contact) or else of a peg edge (``bottom``, ``right``, ``top``, ``left``); a peg corner on a
    surface (``surface_left``: ``y = 0, x < -W/2``; ``surface_right``) or a wall
    (``wall_left``: ``x = -W/2, y < 0``; ``wall_right``) away from the hole corners. An
    edge lying along a surface shows as its two corners. Penetration is not checked here: see
    :func:`penetration_area`.
    """
    check_task(task)
    theta, BL = _check_pose(theta, BL)
    C = peg_corners(task, theta, BL)
    eps = tol * max(task.width, task.height)
    half = task.hole_width / 2
    found = set()
    edges = ((0, 1), (1, 2), (2, 3), (3, 0))
    for hname, H in (("HL", np.array([-half, 0.0])), ("HR", np.array([half, 0.0]))):
        dc = np.hypot(*(C - H).T)
        if dc.min() <= eps:
            found.add((PEG_CORNERS[int(np.argmin(dc))], hname))
            continue
        for ename, (i, j) in zip(PEG_EDGES, edges):
            if _segment_distance(H, C[i], C[j]) <= eps:
                found.add((ename, hname))
    for name, (x, y) in zip(PEG_CORNERS, C):
        if abs(y) <= eps and x < -half - eps:
            found.add((name, "surface_left"))
        if abs(y) <= eps and x > half + eps:
            found.add((name, "surface_right"))
        if abs(x + half) <= eps and y < -eps:
            found.add((name, "wall_left"))
        if abs(x - half) <= eps and y < -eps:
            found.add((name, "wall_right"))
    return sorted(found)


def _clip(poly, inside, intersect):
    out = []
    for i in range(len(poly)):
        cur, prev = poly[i], poly[i - 1]
        if inside(cur):
            if not inside(prev):
                out.append(intersect(prev, cur))
            out.append(cur)
        elif inside(prev):
            out.append(intersect(prev, cur))
    return out


def _area(poly):
    if len(poly) < 3:
        return 0.0
    P = np.asarray(poly)
    return 0.5 * abs(float(np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1)
                                  * P[:, 1])))


def penetration_area(task: PegHole, theta: float, BL) -> float:
    """Area of the peg inside the material ``{y < 0, |x| > W/2}`` (0 for a valid pose)."""
    check_task(task)
    theta, BL = _check_pose(theta, BL)
    C = [np.array(p) for p in peg_corners(task, theta, BL)]
    half = task.hole_width / 2

    def cut_y(a, b):  # with y = 0
        r = a[1] / (a[1] - b[1])
        return a + r * (b - a)

    def cut_x(x0):
        def f(a, b):
            r = (a[0] - x0) / (a[0] - b[0])
            return a + r * (b - a)
        return f

    below = _clip(C, lambda p: p[1] <= 0.0, cut_y)
    total = 0.0
    if below:
        total += _area(_clip(below, lambda p: p[0] >= half, cut_x(half)))
        total += _area(_clip(below, lambda p: p[0] <= -half, cut_x(-half)))
    return total


