"""The qualitative model of the 2-D insertion task (thesis Sects. 4.5.1-4.5.2, Eq. 4.4).

A rectangular peg of width ``Wp`` and height ``Hp`` is to enter a chamferless hole of width
``Wh > Wp`` and unbounded depth (Fig. 4.31). The thesis gives no numbers; the default task is
``Wp = 1``, ``Hp = 2``, ``Wh = 1.1`` (10% clearance, so that the narrow states stay visible).

Frames and poses
----------------
Hole frame ``(O, xy)``: origin at the centre of the hole mouth, x right, y up. The material is
the two quadrants ``{y < 0, |x| > Wh/2}``: the surface ``y = 0, |x| >= Wh/2`` and the walls
``x = -+Wh/2, y <= 0``; the hole corners are ``HL = (-Wh/2, 0)`` and ``HR = (Wh/2, 0)``. A
pose is ``(x, y, alpha)``: the lower-left corner ``LL`` of the peg and the angle of its bottom
side with the X axis, ``alpha`` in ``]0, pi/2[`` (counter-clockwise; ``LL`` is the peg's lowest
point). With ``u = (cos a, sin a)`` and ``v = (-sin a, cos a)``::

    LR = LL + Wp u,   UL = LL + Hp v,   UR = LR + Hp v

Constraints (Sect. 4.5.1, exactly as printed)
---------------------------------------------
::

    r0 = y                                   LL corner and horizontal surface
    r1 = -x tan a + y + Wh tan(a) / 2        bottom side and right hole corner
    r2 = x + y tan a + Wh / 2                left side and left hole corner
    r3 = -x + Wh / 2 - Wp cos a              LR corner and right vertical wall
    r4 = x - Wh / 2                          hole interval ("left hole side")
    r5 = x + Wh / 2                          hole interval ("right hole side")
    r6 = y + Hp cos((Wh - Wp) / Hp)          goal: UL corner in the hole

``r1`` is the height of the bottom side's line at ``x = Wh/2``, ``r2`` (times ``-cos a``) the
signed distance of ``HL`` from the left side's line, ``r3`` the gap between ``LR`` and the
right wall. ``(Wh - Wp) / Hp`` is about the largest tilt at which the peg fits in the hole,
so ``r6 <= 0`` is "``UL`` below the surface" for every tilt the peg can have that deep.

Regions (Fig. 4.33; the text omits the expressions: reconstructed)
------------------------------------------------------------------
::

    S0: r0 >= 0, r5 <  0                     above the surface, left of the hole
    S1: r0 >= 0, r5 >= 0, r3 >= 0            the whole bottom side over the hole (narrow)
    S2: r0 >= 0, r3 <  0, r4 <  0            LL over the hole, LR beyond its right side
    S3: r0 >= 0, r4 >= 0                     above the surface, right of the hole
    S4: r0 <  0, r3 >= 0, r1 >  0, r6 > 0    LL in the hole, line of the bottom above HR
    S5: r0 <  0, r3 <  0, r1 >= 0, r6 > 0    LL in the hole, the bottom side over HR
    S6: r0 <  0, r3 >= 0, r1 <= 0, r6 > 0    LL in the hole, line of the bottom below HR
    D:  r6 <= 0                              the goal

The collision-free ("allowed") poses are the half-plane ``y >= 0`` and, below it (the shaded
zone of Fig. 4.32), ``r2 >= 0`` (``UL`` above the surface; else ``UL.x >= -Wh/2``) and
``r3 >= 0 or r1 >= 0``. On them the regions are a partition. S4 touches S5 along ``r3 = 0``
(``LR`` crossing the line ``x = Wh/2`` above the surface) and S6 along ``r1 = 0``; S5 and S6
meet only at the corner-corner point ``LR = HR``, where ``r1 = r3 = 0`` (on ``r3 = 0``,
``r1`` is the height of ``LR``). This reading agrees with every statement of Sects.
4.5.1-4.5.3: the initial states [S0]-[S3] (``y >= 0``); "[S1] is quite narrow" (its width is
``Wh - Wp cos a``); the singular [S0,c0] -> [S4,c2] (``r1 = Wh tan a > 0``, ``r3 = Wh -
Wp cos a > 0`` at ``LL = HL``); "from [S4,c2] ... fire r1, but not r3 ... leading to an
undesired state [S5,c2]"; the rotation from [S4,c2] through [S4] and [S6] to [S6,c3]; and the
positional states of Table 4.14 ([S5,c1], [S4|S5|S6,c2], [S5,c1,c2], [S0|S3,c0], [S6,c3],
[S6,c2,c3]).

Contact states (Sect. 4.5.2)
----------------------------
A contact ``ck`` (``k = 0..3``) is active when ``rk`` is zero within ``tol`` and the contact is
real: ``c0``: ``LL`` on the surface beside the hole; ``c1``: ``HR`` on the bottom side;
``c2``: ``HL`` on the left side; ``c3``: ``LR`` on the right wall below the surface. A state
is written ``[S5,c1,c2]``; the goal is ``[D]`` whatever touches there.

Motions and transitions
-----------------------
Only one variable changes at a time: a translation in ``x`` or ``y`` or a rotation about
``LL``. A translation may be *compliant*, keeping a contact ``ck`` (the other coordinate then
follows from ``rk = 0``, "calculated from the equations"): the plan's node ``([S6,c3], -Δy,
r3)``. A free motion is guarded: it stops on the first contact. From a contact it breaks the
contact when it increases ``rk``, is blocked when it decreases it and slides along it (kept)
when it leaves it unchanged. When a kept contact runs off the end of its edge, a peg corner
meets a hole corner: the compliant motion goes on along the next contact (*singularity*,
e.g. [S0,c0] -> [S4,c2], Sect. 4.5.2). :func:`state_graph` generates Fig. 4.34 from these
rules by simulating every motion from many sampled poses.

Example
-------
>>> from replica.qualitative import QualitativeTask, Pose, state
>>> task = QualitativeTask(Wp=1.0, Hp=2.0, Wh=1.1)
>>> state(task, Pose(-1.0, 0.0, 0.3)), state(task, Pose(0.3, 0.2, 0.3))
('[S0,c0]', '[S2]')
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from dataclasses import dataclass
from functools import cached_property
from numbers import Real

import numpy as np

from ._validation import check_random_state

CONSTRAINTS = ("r0", "r1", "r2", "r3", "r4", "r5", "r6")
CONTACTS = ("c0", "c1", "c2", "c3")
REGIONS = ("S0", "S1", "S2", "S3", "S4", "S5", "S6", "D")
INITIAL_REGIONS = ("S0", "S1", "S2", "S3")
VARIABLES = ("x", "y", "alpha")
#: Peg corners in counter-clockwise order, the rows of :func:`corners`.
CORNERS = ("LL", "LR", "UR", "UL")

#: Tolerance (length units) within which a contact constraint counts as zero.
TOL = 1e-9
_FREE_TOL = 1e-12  # rounding-level penetration accepted by the motion simulator
_OFFSET = 1e-7     # how far before/after an event the constraint signs are read

#: The constraints that bound each region or the allowed space inside it (Fig. 4.33).
REGION_CONSTRAINTS = {
    "S0": ("r0", "r5"), "S1": ("r0", "r3", "r5"), "S2": ("r0", "r3", "r4"),
    "S3": ("r0", "r4"), "S4": ("r0", "r1", "r2", "r3", "r6"),
    "S5": ("r0", "r1", "r2", "r3", "r6"), "S6": ("r0", "r1", "r2", "r3", "r6"), "D": ("r6",),
}

#: The positional states of Table 4.14, by perception state (P0: no contact).
TABLE_4_14 = {
    "P0": ("[S0]", "[S1]", "[S2]", "[S3]", "[S4]", "[S5]", "[S6]"),
    "P1": ("[S5,c1]",),
    "P2": ("[S4,c2]", "[S5,c2]", "[S6,c2]"),
    "P3": ("[S5,c1,c2]",),
    "P4": ("[S0,c0]", "[S3,c0]"),
    "P5": ("[S6,c3]",),
    "P6": ("[S6,c2,c3]",),
}

#: The state sequence of the simulation of Sect. 4.5.3 (the middle triple repeats 6 times).
SECT_4_5_3_SEQUENCE = ("[S0]", "[S0,c0]", "[S5,c1,c2]", "[S5,c2]", "[S5,c1]", "[S5,c1,c2]",
                       "[S5,c2]", "[S5,c1]", "[S6,c3]", "[S6,c2,c3]", "[S6,c2]", "[S6,c3]",
                       "[D]")

#: Table 4.13 as printed: the sign of d r_k / d v for v in (x, y, alpha). The alpha row is
#: garbled in the text ("0 +1 +1 +1 -1 +1 0 0 0", nine entries for seven columns); it reads
#: as 0, +1, "+1 +1 -1", +1, 0, 0, 0 with a stacked r2 cell, taken here as "+/-" (the sign of
#: y: +1 above the surface, -1 in the hole).
PRINTED_TABLE_4_13 = {
    "x": {"r0": "0", "r1": "-1", "r2": "+1", "r3": "-1", "r4": "+1", "r5": "+1", "r6": "0"},
    "y": {"r0": "+1", "r1": "+1", "r2": "+1", "r3": "0", "r4": "0", "r5": "0", "r6": "-1"},
    "alpha": {"r0": "0", "r1": "+1", "r2": "+/-", "r3": "+1", "r4": "0", "r5": "0",
              "r6": "0"},
}
PRINTED_ALPHA_ROW = "0 +1 +1 +1 -1 +1 0 0 0"

#: (variable, contact) pairs for which a compliant translation can keep the contact.
KEEPABLE = frozenset({("x", "c0"), ("x", "c1"), ("y", "c1"), ("x", "c2"), ("y", "c2"),
                      ("y", "c3")})

__all__ = ["CONSTRAINTS", "CONTACTS", "REGIONS", "INITIAL_REGIONS", "VARIABLES", "CORNERS",
           "TOL", "REGION_CONSTRAINTS", "TABLE_4_14", "SECT_4_5_3_SEQUENCE",
           "PRINTED_TABLE_4_13", "PRINTED_ALPHA_ROW", "KEEPABLE", "QualitativeTask", "Pose",
           "DEFAULT_TASK", "corners", "constraints", "is_allowed", "is_free",
           "penetration_depth", "region", "region_membership", "contacts", "state",
           "state_name", "parse_state", "contact_pose", "derivatives", "derivative_signs",
           "table_4_13", "table_4_13_disagreements", "max_backstep", "check_backstep",
           "backstep_margin", "Motion", "Transition", "motions", "first_transition",
           "sample_poses", "default_alphas", "state_graph", "draw_state_graph", "region_map",
           "figure_4_31", "figure_4_32", "figure_4_33", "figure_4_34", "snapshot_steps",
           "figure_4_36"]


def _positive(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value) \
            or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class QualitativeTask:
    """The task geometry of Fig. 4.31: peg width ``Wp``, peg height ``Hp``, hole width ``Wh``."""

    Wp: float = 1.0
    Hp: float = 2.0
    Wh: float = 1.1

    def __post_init__(self):
        for name in ("Wp", "Hp", "Wh"):
            object.__setattr__(self, name, _positive(getattr(self, name), name))
        if self.Wp >= self.Wh:
            raise ValueError(f"the peg must be narrower than the hole: Wp = {self.Wp!r} must be "
                             f"< Wh = {self.Wh!r}")

    @cached_property
    def goal_depth(self) -> float:
        """``Hp cos((Wh - Wp) / Hp)``: ``r6 = y + goal_depth`` (Sect. 4.5.1)."""
        return self.Hp * math.cos((self.Wh - self.Wp) / self.Hp)

    @cached_property
    def critical_angle(self) -> float:
        """``t* = arccos(Wp / Wh)``: the bottom side spans the mouth exactly (``Wh cos t* =
        Wp``). [S5,c1,c2] exists for ``alpha >= t*``, [S6,c3] for ``alpha < t*``."""
        return math.acos(self.Wp / self.Wh)

    @cached_property
    def fit_angle(self) -> float:
        """The largest tilt at which the whole peg fits between the walls,
        ``Wp cos a + Hp sin a = Wh`` (``pi/2`` when it always fits)."""
        R = math.hypot(self.Wp, self.Hp)
        if self.Wh >= R:
            return math.pi / 2
        return math.asin(self.Wh / R) - math.atan2(self.Wp, self.Hp)


DEFAULT_TASK = QualitativeTask()


@dataclass(frozen=True)
class Pose:
    """A configuration ``(x, y, alpha)``: the lower-left corner and the tilt in ``]0, pi/2[``."""

    x: float
    y: float
    alpha: float

    def __post_init__(self):
        for name in ("x", "y", "alpha"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, Real) or not math.isfinite(v):
                raise ValueError(f"Pose.{name} must be a finite number, got {v!r}")
            object.__setattr__(self, name, float(v))
        if not 0.0 < self.alpha < math.pi / 2:
            raise ValueError(f"Pose.alpha must lie in ]0, pi/2[ (Sect. 4.5.1: positive angles "
                             f"only), got {self.alpha!r}")

    def __iter__(self):
        return iter((self.x, self.y, self.alpha))


def _check_task(task) -> QualitativeTask:
    if not isinstance(task, QualitativeTask):
        raise TypeError(f"task must be a QualitativeTask, got {type(task).__name__}")
    return task


def _check_pose(pose) -> Pose:
    if isinstance(pose, Pose):
        return pose
    if isinstance(pose, (tuple, list, np.ndarray)) and len(pose) == 3:
        return Pose(*(float(v) for v in pose))
    raise TypeError(f"pose must be a Pose or an (x, y, alpha) triple, got {pose!r}")


def _check_tol(tol) -> float:
    if isinstance(tol, bool) or not isinstance(tol, Real) or not (0 <= tol < 1e-2):
        raise ValueError(f"tol must be a number in [0, 0.01), got {tol!r}")
    return float(tol)


# ------------------------------------------------------------------ geometry and constraints
def _trig(a):
    return math.cos(a), math.sin(a), math.tan(a)


def _values(task, x, y, ca, ta):
    """r0..r6 (Sect. 4.5.1); ``x`` and ``y`` may be arrays (``alpha`` is one number)."""
    hw = 0.5 * task.Wh
    return (y, -x * ta + y + hw * ta, x + y * ta + hw, -x + hw - task.Wp * ca, x - hw, x + hw,
            y + task.goal_depth)


def corners(task: QualitativeTask, pose) -> np.ndarray:
    """The peg corners ``LL, LR, UR, UL`` (rows, counter-clockwise) of Fig. 4.31."""
    _check_task(task)
    x, y, a = _check_pose(pose)
    u = np.array([math.cos(a), math.sin(a)])
    v = np.array([-math.sin(a), math.cos(a)])
    LL = np.array([x, y])
    return np.array([LL, LL + task.Wp * u, LL + task.Wp * u + task.Hp * v, LL + task.Hp * v])


def constraints(task: QualitativeTask, pose) -> dict:
    """The values of the constraint equations ``r0 .. r6`` at ``pose`` (Sect. 4.5.1)."""
    _check_task(task)
    x, y, a = _check_pose(pose)
    ca, _, ta = _trig(a)
    return dict(zip(CONSTRAINTS, (float(r) for r in _values(task, x, y, ca, ta))))


def _free_values(task, x, y, ca, sa, r, tol):
    """Exact analytic collision test (the allowed zone of Fig. 4.32), scalars only."""
    if y >= -tol:
        return True
    hw = 0.5 * task.Wh
    if y + task.Hp * ca >= 0:
        left = r[2] * ca >= -tol
    else:
        left = x - task.Hp * sa >= -hw - tol
    if y + task.Wp * sa >= 0:
        right = r[1] * ca >= -tol
    else:
        right = r[3] >= -tol
    return left and right


def is_allowed(task: QualitativeTask, pose, tol: float = TOL) -> bool:
    """The allowed peg motion space of Fig. 4.32 from the constraints.

    ``y >= 0`` (the Y-positive half-plane), or, with ``LL`` in the hole, the left side clear of
    ``HL`` (``r2 >= 0``; when ``UL`` too is below the surface, ``UL.x >= -Wh/2``) and the
    bottom side clear of ``HR`` (``r3 >= 0`` or ``r1 >= 0``), each within ``tol``.
    """
    _check_task(task)
    x, y, a = _check_pose(pose)
    ca, sa, ta = _trig(a)
    return _free_values(task, x, y, ca, sa, _values(task, x, y, ca, ta), _check_tol(tol))


def penetration_depth(task: QualitativeTask, pose) -> float:
    """How deep the peg overlaps the material: the smallest separating-axis overlap of the peg
    polygon with either material quadrant (0 when they do not overlap)."""
    _check_task(task)
    pose = _check_pose(pose)
    P = corners(task, pose)
    ca, sa = math.cos(pose.alpha), math.sin(pose.alpha)
    hw = 0.5 * task.Wh
    L = 10.0 * (task.Wp + task.Hp + task.Wh + abs(pose.x) + abs(pose.y))
    axes = np.array([[1.0, 0.0], [0.0, 1.0], [ca, sa], [-sa, ca]])
    depth = 0.0
    for x0, x1 in ((hw, hw + L), (-hw - L, -hw)):
        B = np.array([[x0, -L], [x1, -L], [x1, 0.0], [x0, 0.0]])
        pa, pb = P @ axes.T, B @ axes.T
        overlap = np.minimum(pa.max(0) - pb.min(0), pb.max(0) - pa.min(0)).min()
        depth = max(depth, float(overlap))
    return depth


def is_free(task: QualitativeTask, pose, tol: float = TOL) -> bool:
    """No penetration: the peg polygon overlaps neither material quadrant by more than ``tol``
    (separating axes; contact is allowed)."""
    return penetration_depth(task, pose) <= _check_tol(tol)


def _region_of(r):
    """The region from constraint values whose active contacts are already set to zero."""
    r0, r1, _, r3, r4, r5, r6 = r
    if r6 <= 0:
        return "D"
    if r5 < 0:
        return "S0"
    if r4 >= 0:
        return "S3"
    if r0 >= 0:
        return "S1" if r3 >= 0 else "S2"
    if r3 >= 0:
        return "S4" if r1 > 0 else "S6"
    return "S5"


def _zeroed(r, active):
    """``r`` with the constraint of each active contact set to exactly zero."""
    r = list(r)
    for c in active:
        r[int(c[1])] = 0.0
    return r


def _contacts_of(task, x, y, ca, sa, r, tol):
    hw = 0.5 * task.Wh
    out = []
    if abs(r[0]) <= tol and (x <= -hw + tol or x >= hw - tol):
        out.append("c0")
    if abs(r[1]) * ca <= tol and -tol <= (hw - x) * ca - y * sa <= task.Wp + tol:
        out.append("c1")
    if abs(r[2]) * ca <= tol and -tol <= (hw + x) * sa - y * ca <= task.Hp + tol:
        out.append("c2")
    if abs(r[3]) <= tol and y + task.Wp * sa <= tol:
        out.append("c3")
    return tuple(out)


def state_name(region_: str, contacts_=()) -> str:
    """``"[S5,c1,c2]"`` from ``"S5"`` and ``("c1", "c2")``; the goal is always ``"[D]"``."""
    if region_ not in REGIONS:
        raise ValueError(f"region must be one of {REGIONS}, got {region_!r}")
    bad = [c for c in contacts_ if c not in CONTACTS]
    if bad:
        raise ValueError(f"contacts must be among {CONTACTS}, got {bad}")
    if region_ == "D":
        return "[D]"
    return "[" + ",".join((region_, *sorted(contacts_))) + "]"


def parse_state(name: str) -> tuple[str, tuple[str, ...]]:
    """``("S5", ("c1", "c2"))`` from ``"[S5,c1,c2]"``."""
    if not (isinstance(name, str) and name.startswith("[") and name.endswith("]")):
        raise ValueError(f"a state name looks like '[S5,c1,c2]', got {name!r}")
    parts = [p.strip() for p in name[1:-1].split(",")]
    state_name(parts[0], parts[1:])  # validates
    return parts[0], tuple(parts[1:])


def _evaluate(task, x, y, a, tol, trig=None):
    """(free, region, contacts, r) of a pose, all scalar; region/contacts None when not free."""
    ca, sa, ta = trig if trig is not None else _trig(a)
    r = _values(task, x, y, ca, ta)
    if not _free_values(task, x, y, ca, sa, r, _FREE_TOL):
        return False, None, None, r
    con = _contacts_of(task, x, y, ca, sa, r, tol)
    return True, _region_of(_zeroed(r, con)), con, r


def _checked_eval(task, pose, tol):
    _check_task(task)
    x, y, a = _check_pose(pose)
    tol = _check_tol(tol)
    ca, sa, ta = _trig(a)
    r = _values(task, x, y, ca, ta)
    if not _free_values(task, x, y, ca, sa, r, max(tol, _FREE_TOL)):
        raise ValueError(f"pose {tuple(pose)} penetrates the hole (no state: the peg must not "
                         f"overlap the material)")
    return x, y, ca, sa, r, tol


def region(task: QualitativeTask, pose, tol: float = TOL) -> str:
    """The region ``"S0" .. "S6"`` or ``"D"`` of the partition (Fig. 4.33) holding ``pose``.

    The constraint of an active contact (:func:`contacts`, within ``tol``) counts as zero:
    contact poses lie on the region boundaries. A ``ValueError`` when the pose penetrates the
    material.
    """
    x, y, ca, sa, r, tol = _checked_eval(task, pose, tol)
    return _region_of(_zeroed(r, _contacts_of(task, x, y, ca, sa, r, tol)))


def region_membership(task: QualitativeTask, pose) -> dict:
    """Each region's defining inequalities (module docstring) evaluated at ``pose``: on an
    allowed pose exactly one is true. No tolerance: for checking the partition."""
    r0, r1, _, r3, r4, r5, r6 = constraints(task, pose).values()
    return {"S0": r0 >= 0 and r5 < 0,
            "S1": r0 >= 0 and r5 >= 0 and r3 >= 0,
            "S2": r0 >= 0 and r3 < 0 and r4 < 0,
            "S3": r0 >= 0 and r4 >= 0,
            "S4": r0 < 0 and r3 >= 0 and r1 > 0 and r6 > 0,
            "S5": r0 < 0 and r3 < 0 and r1 >= 0 and r6 > 0,
            "S6": r0 < 0 and r3 >= 0 and r1 <= 0 and r6 > 0,
            "D": r6 <= 0}


def contacts(task: QualitativeTask, pose, tol: float = TOL) -> tuple[str, ...]:
    """The active contacts among ``c0 .. c3``: ``rk`` zero within ``tol`` (perpendicular
    distance) and the contact real (module docstring). A ``ValueError`` on penetration."""
    x, y, ca, sa, r, tol = _checked_eval(task, pose, tol)
    return _contacts_of(task, x, y, ca, sa, r, tol)


def state(task: QualitativeTask, pose, tol: float = TOL) -> str:
    """The qualitative state of ``pose``, e.g. ``"[S5,c1,c2]"``, ``"[S0]"`` or ``"[D]"``."""
    x, y, ca, sa, r, tol = _checked_eval(task, pose, tol)
    con = _contacts_of(task, x, y, ca, sa, r, tol)
    return state_name(_region_of(_zeroed(r, con)), con)


def contact_pose(task: QualitativeTask, contact: str, alpha: float, param=None) -> Pose:
    """A pose with the contact(s) ``contact`` at tilt ``alpha``, built by construction.

    ``"c0"``: ``LL = (param, 0)``, ``|param| >= Wh/2``; ``"c1"``: ``HR`` on the bottom side at
    ``param`` in ``[0, Wp]`` from ``LL``; ``"c2"``: ``HL`` on the left side at ``param`` in
    ``[0, Hp]`` from ``LL``; ``"c3"``: ``LR = (Wh/2, -param)``, ``param >= 0``; ``"c1,c2"``
    ([S5,c1,c2], ``alpha >= t*``) and ``"c2,c3"`` ([S6,c2,c3]) take no parameter. Freeness is
    not checked (see :func:`is_free`).
    """
    _check_task(task)
    if isinstance(alpha, bool) or not isinstance(alpha, Real) or not 0 < alpha < math.pi / 2:
        raise ValueError(f"alpha must lie in ]0, pi/2[, got {alpha!r}")
    ca, sa, ta = _trig(alpha)
    hw = 0.5 * task.Wh
    ranges = {"c0": None, "c1": (0.0, task.Wp), "c2": (0.0, task.Hp), "c3": (0.0, math.inf)}
    if contact in ranges:
        if isinstance(param, bool) or not isinstance(param, Real) or not math.isfinite(param):
            raise ValueError(f"contact {contact!r} needs a finite param, got {param!r}")
        if contact == "c0":
            if abs(param) < hw:
                raise ValueError(f"c0 needs |param| >= Wh/2 = {hw} (LL beside the hole), "
                                 f"got {param!r}")
            return Pose(param, 0.0, alpha)
        lo, hi = ranges[contact]
        if not lo <= param <= hi:
            raise ValueError(f"{contact} needs param in [{lo}, {hi}], got {param!r}")
        if contact == "c1":
            return Pose(hw - param * ca, -param * sa, alpha)
        if contact == "c2":
            return Pose(-hw + param * sa, -param * ca, alpha)
        return Pose(hw - task.Wp * ca, -param - task.Wp * sa, alpha)
    if contact == "c1,c2":
        if task.Wh * ca > task.Wp:
            raise ValueError(f"[S5,c1,c2] needs alpha >= t* = {task.critical_angle:.6g}, got "
                             f"{alpha!r}")
        s = task.Wh * ca  # right triangle HL, LL, HR: s = Wh cos a, t = Wh sin a
        return Pose(hw - s * ca, -s * sa, alpha)
    if contact == "c2,c3":
        x = hw - task.Wp * ca
        return Pose(x, -(x + hw) / ta, alpha)
    raise ValueError(f"contact must be one of c0, c1, c2, c3, 'c1,c2', 'c2,c3', got {contact!r}")


# ------------------------------------------------------------------ Table 4.13
def derivatives(task: QualitativeTask, pose) -> dict:
    """The partial derivatives ``d r_k / d v`` at ``pose``, ``{v: {r_k: value}}`` (Table 4.13)::

        d/dx:     0, -tan a, 1, -1, 1, 1, 0
        d/dy:     1, 1, tan a, 0, 0, 0, 1
        d/dalpha: 0, (Wh/2 - x) / cos^2 a, y / cos^2 a, Wp sin a, 0, 0, 0
    """
    _check_task(task)
    x, y, a = _check_pose(pose)
    ca, sa, ta = _trig(a)
    sec2 = 1.0 / ca ** 2
    rows = {"x": (0.0, -ta, 1.0, -1.0, 1.0, 1.0, 0.0),
            "y": (1.0, 1.0, ta, 0.0, 0.0, 0.0, 1.0),
            "alpha": (0.0, (0.5 * task.Wh - x) * sec2, y * sec2, task.Wp * sa, 0.0, 0.0, 0.0)}
    return {v: dict(zip(CONSTRAINTS, row)) for v, row in rows.items()}


def _sign(v, eps=1e-12):
    return 0 if abs(v) <= eps else (1 if v > 0 else -1)


def derivative_signs(task: QualitativeTask, pose) -> dict:
    """The signs (-1, 0, +1) of :func:`derivatives`: the qualitative values of Table 4.13."""
    return {v: {r: _sign(d) for r, d in row.items()}
            for v, row in derivatives(task, pose).items()}


def _sign_text(signs: set) -> str:
    nonzero = signs - {0}
    if not nonzero:
        return "0"
    if nonzero == {1}:
        return "+1"
    if nonzero == {-1}:
        return "-1"
    return "+/-"


def table_4_13(task: QualitativeTask = DEFAULT_TASK, region_: str | None = None,
               n: int = 41) -> dict:
    """Table 4.13 derived: the signs each derivative takes over the allowed configuration space
    (or over one region ``region_``), sampled on an ``n x n`` grid of ``(x, y)`` at 12 tilts.

    Entries are ``"+1"``, ``"-1"``, ``"0"`` or ``"+/-"`` where the sign depends on the pose
    (``d r1 / d alpha`` has the sign of ``Wh/2 - x``, ``d r2 / d alpha`` that of ``y``); a
    derivative that vanishes only on a line is given its sign elsewhere.
    """
    _check_task(task)
    if region_ is not None and region_ not in REGIONS:
        raise ValueError(f"region_ must be None or one of {REGIONS}, got {region_!r}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 3:
        raise ValueError(f"n must be an integer >= 3, got {n!r}")
    hw = 0.5 * task.Wh
    seen = {v: {r: set() for r in CONSTRAINTS} for v in VARIABLES}
    for a in np.linspace(0.02, math.pi / 2 - 0.02, 12):
        ca, sa, ta = _trig(a)
        for x in np.linspace(-hw - 2 * task.Wp, hw + 2 * task.Wp, n):
            for y in np.linspace(-1.2 * task.goal_depth, task.Hp, n):
                x, y = float(x), float(y)
                ok, reg, _, _ = _evaluate(task, x, y, a, TOL, (ca, sa, ta))
                if not ok or (region_ is not None and reg != region_):
                    continue
                for v, row in derivative_signs(task, Pose(x, y, a)).items():
                    for r, s in row.items():
                        seen[v][r].add(s)
    return {v: {r: _sign_text(s) for r, s in row.items()} for v, row in seen.items()}


_TABLE_NOTES = {
    ("y", "r6"): "the printed r6 = y + Hp cos((Wh - Wp)/Hp) grows with y; the printed -1 fits "
                 "r6 with the opposite sign (goal where r6 >= 0)",
    ("alpha", "r1"): "d r1/d alpha = (Wh/2 - x)/cos^2 a is +1 wherever x < Wh/2, i.e. in every "
                     "region but S3, where it is -1",
    ("alpha", "r2"): "d r2/d alpha = y/cos^2 a: +1 above the surface, -1 in the hole",
}


def table_4_13_disagreements(task: QualitativeTask = DEFAULT_TASK) -> list[dict]:
    """Where the derived Table 4.13 differs from the printed one: a list of ``{"variable",
    "constraint", "derived", "printed", "note"}``."""
    derived = table_4_13(task)
    out = []
    for v in VARIABLES:
        for r in CONSTRAINTS:
            d, p = derived[v][r], PRINTED_TABLE_4_13[v][r]
            if d != p:
                out.append({"variable": v, "constraint": r, "derived": d, "printed": p,
                            "note": _TABLE_NOTES.get((v, r), "")})
    return out


# ------------------------------------------------------------------ Eq. 4.4
def max_backstep(task: QualitativeTask = DEFAULT_TASK) -> float:
    """The bound of Eq. 4.4, ``BackStep < sqrt(Wh^2 - Wp^2)``.

    A back-step from a two-contact state slides the left side up along ``HL``. There ``HL`` lies
    at ``Wh sin a`` from ``LL`` in [S5,c1,c2] (``a >= t*``) and at ``(Wh - Wp cos a) / sin a``
    in [S6,c2,c3] (``a < t*``), see :func:`backstep_margin`; both are smallest at ``t* =
    arccos(Wp/Wh)``, where they equal ``Wh sin t* = sqrt(Wh^2 - Wp^2)``. A shorter back-step
    keeps ``LL`` in the hole.
    """
    _check_task(task)
    return math.sqrt(task.Wh ** 2 - task.Wp ** 2)


def backstep_margin(task: QualitativeTask, alpha: float) -> float:
    """The distance along the left side from ``LL`` to ``HL`` in the two-contact state at
    ``alpha``: [S5,c1,c2] for ``alpha >= t*``, [S6,c2,c3] below (Eq. 4.4)."""
    _check_task(task)
    if isinstance(alpha, bool) or not isinstance(alpha, Real) or not 0 < alpha < math.pi / 2:
        raise ValueError(f"alpha must lie in ]0, pi/2[, got {alpha!r}")
    if alpha >= task.critical_angle:
        return task.Wh * math.sin(alpha)
    return (task.Wh - task.Wp * math.cos(alpha)) / math.sin(alpha)


def check_backstep(task: QualitativeTask, step: float) -> float:
    """``step`` if it satisfies Eq. 4.4, else a ``ValueError``."""
    bound = max_backstep(task)
    if isinstance(step, bool) or not isinstance(step, Real) or not math.isfinite(step) \
            or step <= 0:
        raise ValueError(f"BackStep must be a finite number > 0, got {step!r}")
    if step >= bound:
        raise ValueError(f"BackStep = {step!r} must be < sqrt(Wh^2 - Wp^2) = {bound:.6g} "
                         f"(Eq. 4.4; Wh = {task.Wh}, Wp = {task.Wp}), or the peg may leave the "
                         f"hole")
    return float(step)


# ------------------------------------------------------------------ motions
@dataclass(frozen=True)
class Motion:
    """A qualitative motion: ``variable`` (``"x"``, ``"y"``, ``"alpha"``) changed in
    ``direction`` (+1 or -1); ``keep`` a contact a compliant translation keeps (``None``: free,
    guarded motion). Written like the plan of Fig. 4.35: ``"-Δy, r3"``."""

    variable: str
    direction: int
    keep: str | None = None

    def __post_init__(self):
        if self.variable not in VARIABLES:
            raise ValueError(f"variable must be one of {VARIABLES}, got {self.variable!r}")
        if self.direction not in (1, -1) or isinstance(self.direction, bool):
            raise ValueError(f"direction must be +1 or -1, got {self.direction!r}")
        if self.keep is not None and (self.variable, self.keep) not in KEEPABLE:
            raise ValueError(f"a motion in {self.variable} cannot keep contact {self.keep!r}; "
                             f"keepable pairs: {sorted(KEEPABLE)}")

    @property
    def label(self) -> str:
        sym = {"x": "Δx", "y": "Δy", "alpha": "Δα"}[self.variable]
        text = ("+" if self.direction > 0 else "-") + sym
        return text + (f", r{self.keep[1]}" if self.keep else "")


@dataclass(frozen=True)
class Transition:
    """One transition: ``source`` -> ``target`` under ``motion``.

    ``event``: ``"crossing"`` (a free region boundary), ``"contact"`` (a guarded stop on a new
    contact), ``"break"`` (a contact lost), ``"double-break"`` (two contacts lost at once, read
    as a zero-time pass through a one-contact state, Sect. 4.5.2) or ``"corner"`` (a peg
    corner meets a hole corner during a compliant motion). ``constraint`` is the thesis's
    transition label (the contact made or broken, or the boundary crossed); ``changed`` every
    constraint whose qualitative sign changes; ``before`` / ``after`` poses either side.
    """

    source: str
    target: str
    motion: Motion
    event: str
    constraint: tuple[str, ...]
    changed: tuple[str, ...]
    before: Pose
    after: Pose

    @property
    def singular(self) -> bool:
        """More than one constraint changes sign (a corner-corner singularity)."""
        return self.event != "double-break" and len(self.changed) > 1


def motions(task: QualitativeTask, pose, tol: float = TOL) -> list[Motion]:
    """Every motion worth trying from ``pose``: each variable both ways, free and, for each
    active contact it can keep, compliant."""
    active = contacts(task, pose, tol)
    out = []
    for v in VARIABLES:
        for d in (1, -1):
            out.append(Motion(v, d))
            out.extend(Motion(v, d, c) for c in active if (v, c) in KEEPABLE)
    return out


def _path(task, x0, y0, a0, m, keep, h, ta):
    """The pose after travel ``h >= 0`` along motion ``m`` keeping contact ``keep``."""
    dh = m.direction * h
    if m.variable == "alpha":
        return x0, y0, a0 + dh
    hw = 0.5 * task.Wh
    if keep is None or keep == "c3":
        return (x0 + dh, y0, a0) if m.variable == "x" else (x0, y0 + dh, a0)
    if keep == "c0":
        return x0 + dh, 0.0, a0
    if keep == "c1":
        if m.variable == "x":
            x = x0 + dh
            return x, ta * (x - hw), a0
        y = y0 + dh
        return hw + y / ta, y, a0
    if m.variable == "x":  # c2
        x = x0 + dh
        return x, -(x + hw) / ta, a0
    y = y0 + dh
    return -hw - y * ta, y, a0


def _kept_real(task, x, y, a, keep, side, trig):
    """Whether the kept contact still lies on its edge (not its constraint's value)."""
    ca, sa, _ = trig
    hw = 0.5 * task.Wh
    if keep == "c0":
        return x <= -hw if side < 0 else x >= hw
    if keep == "c1":
        return 0.0 <= (hw - x) * ca - y * sa <= task.Wp
    if keep == "c2":
        return 0.0 <= (hw + x) * sa - y * ca <= task.Hp
    return y + task.Wp * sa <= 0.0  # c3


def _continuation(task, x, y, a, keep, eps):
    """Where a compliant motion goes on after its contact ran off its edge at a corner."""
    ca, sa, _ = _trig(a)
    hw = 0.5 * task.Wh
    if keep == "c0":
        if x < 0:  # LL reached HL: the left side slides down on HL
            return -hw + eps * sa, -eps * ca, a
        return hw - eps * ca, -eps * sa, a  # LL reached HR: the bottom slides on HR
    if keep == "c1":
        if (hw - x) * ca - y * sa < 0.5 * task.Wp:  # LL reached HR: onto the right surface
            return hw + eps, 0.0, a
        return hw - task.Wp * ca, -eps - task.Wp * sa, a  # LR reached HR: down the wall
    if keep == "c2":
        if (hw + x) * sa - y * ca < 0.5 * task.Hp:  # LL reached HL: onto the left surface
            return -hw - eps, 0.0, a
        return None  # UL reached HL: UL against the left wall, not modelled
    s = task.Wp - eps  # c3: LR reached HR: the bottom side slides on HR
    return hw - s * ca, -s * sa, a


def _signs(task, x, y, a, tol):
    ca, sa, ta = _trig(a)
    r = _values(task, x, y, ca, ta)
    active = _contacts_of(task, x, y, ca, sa, r, tol)
    s = {k: _sign(v, 0.0) for k, v in zip(CONSTRAINTS, r)}
    for c in active:
        s["r" + c[1]] = 0
    return s, active


def _bisect(ok, lo, hi, iters=60):
    """The boundary of ``ok`` between ``lo`` (ok) and ``hi`` (not ok): (lo, hi) within 1e-13."""
    for _ in range(iters):
        if hi - lo <= 1e-13:
            break
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi


def first_transition(task: QualitativeTask, pose, motion: Motion, *, max_travel: float = 0.5,
                     substep: float = 0.01, tol: float = TOL) -> Transition | None:
    """Simulate ``motion`` from ``pose`` until the qualitative state first changes.

    Marches in steps of ``substep`` (length, or radians for ``alpha``) up to ``max_travel``
    and locates the event by bisection. Returns the :class:`Transition`, or ``None`` when the
    motion is blocked (it would push into a contact it does not keep), nothing changes within
    ``max_travel``, the tilt leaves ``]0, pi/2[`` or the peg meets something the model has no
    contact for (``UL`` on the left wall).
    """
    _check_task(task)
    pose = _check_pose(pose)
    if not isinstance(motion, Motion):
        raise TypeError(f"motion must be a Motion, got {type(motion).__name__}")
    tol = _check_tol(tol)
    for name, v in (("max_travel", max_travel), ("substep", substep)):
        _positive(v, name)
    x0, y0, a0 = pose
    trig0 = _trig(a0)
    ok0, reg0, con0, _ = _evaluate(task, x0, y0, a0, tol, trig0)
    if not ok0:
        raise ValueError(f"pose {tuple(pose)} penetrates the hole")
    src = state_name(reg0, con0)
    keep = motion.keep
    if keep is not None and keep not in con0:
        raise ValueError(f"motion {motion.label} keeps {keep}, which is not active at "
                         f"{src} (active: {con0})")
    if keep is None and con0:  # a free motion from contact: break, slide along or blocked
        grad = derivatives(task, pose)[motion.variable]
        for c in con0:
            d = motion.direction * grad["r" + c[1]]
            if abs(d) <= 1e-12:
                if (motion.variable, c) in KEEPABLE:
                    keep = c
            elif d < 0:
                return None
    side = 1 if x0 >= 0 else -1
    ta0 = trig0[2]
    if motion.variable == "alpha":
        room = (math.pi / 2 - a0) if motion.direction > 0 else a0
        max_travel = min(max_travel, room - 1e-9)

    def at(h):
        return _path(task, x0, y0, a0, motion, keep, h, ta0)

    def trig_at(a):
        return trig0 if a == a0 else _trig(a)

    def real(h):
        if keep is None:
            return True
        x, y, a = at(h)
        return _kept_real(task, x, y, a, keep, side, trig_at(a))

    def same(h):
        x, y, a = at(h)
        ok, reg, con, _ = _evaluate(task, x, y, a, tol, trig_at(a))
        return ok and state_name(reg, con) == src

    h = 0.0
    while h < max_travel:
        h_new = min(h + substep, max_travel)
        good_real, good_same = real(h_new), same(h_new)
        if good_real and good_same:
            h = h_new
            continue
        h_end = _bisect(real, h, h_new)[1] if not good_real else math.inf
        _, hi = _bisect(lambda q: real(q) and same(q), h, h_new)
        if h_end - hi < 10 * _OFFSET:  # the kept contact ran off its edge: a corner
            ca, sa, _ = trig_at(at(h_end)[2])
            eps = max(_OFFSET, 100 * tol / min(ca, sa))
            after = _continuation(task, *at(h_end), keep, eps)
            before = at(max(h_end - eps, 0.0))
            corner = True
        else:
            after, before, corner = at(hi), at(max(hi - _OFFSET, 0.0)), False
        if after is None:
            return None
        ok, reg, con, _ = _evaluate(task, *after, tol)
        if not ok:
            return None
        dst = state_name(reg, con)
        if dst == src:
            return None
        made = tuple(c for c in con if c not in con0)
        if not corner and not made:  # read the signs clearly past a crossing or a break
            probe = at(hi + _OFFSET)
            okp, regp, conp, _ = _evaluate(task, *probe, tol)
            if okp and state_name(regp, conp) == dst:
                after = probe
        return _transition(task, src, dst, motion, before, after, corner, tol)
    return None


def _transition(task, src, dst, motion, before, after, corner, tol):
    """The :class:`Transition` between two poses either side of an event."""
    sb, cb = _signs(task, *before, tol)
    sa, ca = _signs(task, *after, tol)
    rb = _region_of([0.0 if s == 0 else s for s in sb.values()])
    ra = _region_of([0.0 if s == 0 else s for s in sa.values()])
    relevant = set(REGION_CONSTRAINTS[rb]) | set(REGION_CONSTRAINTS[ra])
    relevant |= {"r" + c[1] for c in (*cb, *ca)}
    changed = tuple(r for r in CONSTRAINTS if r in relevant and sb[r] != sa[r])
    made = tuple("r" + c[1] for c in ca if c not in cb)
    lost = tuple("r" + c[1] for c in cb if c not in ca)
    if corner:
        event = "corner"
    elif made:
        event = "contact"
    elif len(lost) > 1:
        event = "double-break"
    elif lost:
        event = "break"
    else:
        event = "crossing"
    return Transition(src, dst, motion, event, made or lost or changed, changed, Pose(*before),
                      Pose(*after))
    return None


# ------------------------------------------------------------------ the state graph
def default_alphas(task: QualitativeTask = DEFAULT_TASK) -> tuple[float, ...]:
    """Tilts at which :func:`state_graph` samples: three below ``(Wh - Wp) / Hp`` (where the
    peg can reach [D]), five around ``t*`` and four up to 80 degrees."""
    _check_task(task)
    c = (task.Wh - task.Wp) / task.Hp
    t = task.critical_angle
    out = [0.2 * c, 0.6 * c, 0.9 * c, 0.5 * t, 0.8 * t, 0.95 * t, 1.05 * t, 1.3 * t]
    out += list(np.radians([35.0, 50.0, 65.0, 80.0]))
    return tuple(sorted(float(a) for a in out if 0 < a < math.pi / 2))


def sample_poses(task: QualitativeTask, alpha: float, n_free: int = 30, n_contact: int = 8,
                 random_state=None) -> list[Pose]:
    """Allowed poses at tilt ``alpha``: ``n_free`` free poses above the surface near the hole,
    ``n_free`` in the hole, ``n_contact`` per contact ``c0`` (either side), ``c1``, ``c2``,
    ``c3`` by construction (uniform parameters, rejecting penetrating poses; fewer where
    the contact hardly exists at ``alpha``), and the two-contact pose that exists there."""
    _check_task(task)
    rng = check_random_state(random_state)
    hw = 0.5 * task.Wh
    out = []

    def add(p):
        if _free_values(task, p.x, p.y, math.cos(p.alpha), math.sin(p.alpha),
                        _values(task, p.x, p.y, math.cos(p.alpha), math.tan(p.alpha)),
                        _FREE_TOL):
            out.append(p)

    def draw(make, n):
        found = 0
        for _ in range(50 * n):
            if found == n:
                break
            n0 = len(out)
            add(make())
            found += len(out) - n0

    draw(lambda: Pose(rng.uniform(-hw - 1.5 * task.Wp, hw + task.Wp),
                      rng.uniform(0, 0.5 * task.Wp), alpha), n_free)
    draw(lambda: Pose(rng.uniform(-hw, hw), -rng.uniform(0, 1.1 * task.goal_depth), alpha),
         n_free)
    draw(lambda: contact_pose(task, "c0", alpha, -hw - rng.uniform(1e-3, 0.5 * task.Wp)),
         n_contact)
    draw(lambda: contact_pose(task, "c0", alpha, hw + rng.uniform(1e-3, 0.5 * task.Wp)),
         n_contact)
    draw(lambda: contact_pose(task, "c1", alpha, rng.uniform(1e-3, task.Wp - 1e-3)), n_contact)
    draw(lambda: contact_pose(task, "c2", alpha, rng.uniform(1e-3, task.Hp - 1e-3)), n_contact)
    draw(lambda: contact_pose(task, "c3", alpha, rng.uniform(1e-3, 1.1 * task.goal_depth)),
         n_contact)
    # a few contacts deep enough for the goal region, where the peg fits (tiny tilts only)
    n_deep = max(1, n_contact // 4)
    ca, sa = math.cos(alpha), math.sin(alpha)
    d0 = task.goal_depth - task.Wp * sa
    draw(lambda: contact_pose(task, "c3", alpha, d0 + rng.uniform(1e-3, 0.1 * task.Wp)), n_deep)
    if task.goal_depth / ca < task.Hp - 1e-6:
        draw(lambda: contact_pose(task, "c2", alpha, rng.uniform(task.goal_depth / ca, task.Hp)),
             n_deep)
    two = "c1,c2" if alpha >= task.critical_angle else "c2,c3"
    p = contact_pose(task, two, alpha)
    if len(_contacts_of(task, p.x, p.y, math.cos(alpha), math.sin(alpha),
                        _values(task, p.x, p.y, math.cos(alpha), math.tan(alpha)), TOL)) == 2:
        add(p)
    return out


def state_graph(task: QualitativeTask = DEFAULT_TASK, alphas=None, *, n_free: int = 30,
                n_contact: int = 8, max_travel: float = 0.5, substep: float = 0.01,
                random_state=0):
    """The state space diagram of Fig. 4.34, generated from the constraints.

    At each tilt of ``alphas`` (default :func:`default_alphas`) poses are drawn by
    :func:`sample_poses`; every :func:`motions` from each is simulated by
    :func:`first_transition`. Returns a ``networkx.DiGraph`` whose nodes are states (attributes
    ``region``, ``contacts``, ``kind`` in ``"free"``, ``"contact"``, ``"goal"``, ``initial``)
    and whose edges carry ``constraint`` (the transition's constraint, e.g. ``("r2",)``),
    ``changed`` (the constraints whose sign changes), ``changed_sets`` (every distinct
    ``changed`` seen), ``singular`` (more than one changes: a corner-corner event), ``events``,
    ``motions`` (labels such as ``"-Δy, r3"``), ``alphas`` (the tilts it was seen at) and
    ``count``. Two contacts lost at once are not edges (Sect. 4.5.2: the system goes through a
    one-contact state in zero time); they are listed in ``graph.graph["double_breaks"]``.
    """
    import networkx as nx

    _check_task(task)
    rng = check_random_state(random_state)
    alphas = default_alphas(task) if alphas is None else tuple(float(a) for a in alphas)
    found = defaultdict(list)
    double = set()
    nodes = set()
    for a in alphas:
        for p in sample_poses(task, a, n_free, n_contact, rng):
            nodes.add(state(task, p))
            for m in motions(task, p):
                tr = first_transition(task, p, m, max_travel=max_travel, substep=substep)
                if tr is None:
                    continue
                nodes.update((tr.source, tr.target))
                if tr.event == "double-break":
                    double.add((tr.source, tr.target, m.label))
                else:
                    found[tr.source, tr.target].append((tr, a))
    g = nx.DiGraph(task=task, alphas=alphas, double_breaks=sorted(double))
    for n in sorted(nodes):
        reg, con = parse_state(n)
        kind = "goal" if reg == "D" else ("contact" if con else "free")
        g.add_node(n, region=reg, contacts=con, kind=kind,
                   initial=(reg in INITIAL_REGIONS and not con))
    for (s, t), trs in sorted(found.items()):
        changed = Counter(tr.changed for tr, _ in trs).most_common(1)[0][0]
        g.add_edge(s, t,
                   constraint=Counter(tr.constraint for tr, _ in trs).most_common(1)[0][0],
                   changed=changed, changed_sets=tuple(sorted({tr.changed for tr, _ in trs})),
                   singular=len(changed) > 1, events=tuple(sorted({tr.event for tr, _ in trs})),
                   motions=tuple(sorted({tr.motion.label for tr, _ in trs})),
                   alphas=tuple(sorted({a for _, a in trs})), count=len(trs))
    return g


# ------------------------------------------------------------------ drawing
#: Positions of the states in Fig. 4.34 (initial states on top, the goal at the bottom).
GRAPH_LAYOUT = {
    "[S0]": (0.0, 9.0), "[S1]": (3.5, 9.0), "[S2]": (7.0, 9.0), "[S3]": (10.5, 9.0),
    "[S0,c0]": (0.0, 6.5), "[S4]": (3.5, 6.5), "[S5]": (7.0, 6.5), "[S3,c0]": (10.5, 6.5),
    "[S4,c2]": (1.2, 5.0), "[S5,c2]": (5.3, 5.0), "[S5,c1]": (9.6, 4.6),
    "[S5,c1,c2]": (7.4, 3.1), "[S6]": (3.5, 2.4), "[S6,c2]": (0.3, 1.2),
    "[S6,c3]": (8.8, 0.8), "[S6,c2,c3]": (2.0, -1.2), "[D]": (6.0, -2.0),
}

_KIND_COLOURS = {"free": "#ffffff", "contact": "#dbe9f6", "goal": "#c7e9c0"}


def draw_state_graph(graph, ax=None, pos=None, font_size: float = 8.0):
    """Draw a :func:`state_graph` like Fig. 4.34 on ``ax``: states as boxes (free white,
    contact blue, goal green, initial states bold); each transition an arrow labelled with its
    constraint, both directions of a pair sharing one double-headed arrow when they carry the
    same label; singular transitions as two separate red arrows (Sect. 4.5.2)."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(11, 9))
    pos = dict(GRAPH_LAYOUT if pos is None else pos)
    missing = sorted(n for n in graph.nodes if n not in pos)
    for k, n in enumerate(missing):  # states the layout does not know: a column on the right
        pos[n] = (13.0, 9.0 - 1.5 * k)
    done = set()
    for s, t, d in graph.edges(data=True):
        if (s, t) in done:
            continue
        back = graph.get_edge_data(t, s)
        label = ",".join(d["constraint"])
        both = (back is not None and not d["singular"] and not back["singular"]
                and back["constraint"] == d["constraint"])
        colour = "firebrick" if d["singular"] else "0.2"
        rad = 0.0 if both else (0.18 if d["singular"] else 0.08)
        ax.annotate("", xy=pos[t], xytext=pos[s],
                    arrowprops=dict(arrowstyle="<|-|>" if both else "-|>", color=colour,
                                    lw=1.6 if d["singular"] else 1.0, shrinkA=17, shrinkB=17,
                                    ls="--" if d["singular"] else "-",
                                    connectionstyle=f"arc3,rad={rad}"), zorder=1)
        p, q = np.asarray(pos[s], float), np.asarray(pos[t], float)
        mid = 0.5 * (p + q) + 0.5 * rad * np.array([q[1] - p[1], p[0] - q[0]])
        ax.text(*mid, label, fontsize=font_size - 1, color=colour, ha="center", va="center",
                zorder=3, bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.85))
        done.add((s, t))
        if both:
            done.add((t, s))
    for n, d in graph.nodes(data=True):
        ax.text(*pos[n], n, ha="center", va="center", fontsize=font_size, zorder=4,
                fontweight="bold" if d.get("initial") else "normal",
                bbox=dict(boxstyle="round,pad=0.35", fc=_KIND_COLOURS.get(d.get("kind"), "w"),
                          ec="black", lw=1.6 if d.get("initial") else 0.8))
    xs, ys = zip(*(pos[n] for n in graph.nodes))
    ax.set_xlim(min(xs) - 1.2, max(xs) + 1.2)
    ax.set_ylim(min(ys) - 0.8, max(ys) + 0.8)
    ax.set_axis_off()
    return ax


_REGION_COLOURS = {"S0": "#fde0c5", "S1": "#fbb4ae", "S2": "#b3cde3", "S3": "#ccebc5",
                   "S4": "#decbe4", "S5": "#fed9a6", "S6": "#e5d8bd", "D": "#a1d99b"}


def region_map(task: QualitativeTask, X, Y, alpha: float) -> np.ndarray:
    """The region index (into :data:`REGIONS`) of ``LL = (X, Y)`` at tilt ``alpha``, -1 where
    the peg would penetrate the material (arrays of any matching shape; Fig. 4.33)."""
    _check_task(task)
    X, Y = np.broadcast_arrays(np.asarray(X, float), np.asarray(Y, float))
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(Y))):
        raise ValueError("X and Y must be finite")
    if not (isinstance(alpha, int | float | np.floating) and math.isfinite(alpha)):
        raise ValueError(f"alpha must be a finite number (radians), got {alpha!r}")
    ca, sa, ta = _trig(alpha)
    hw = 0.5 * task.Wh
    r0, r1, r2, r3, r4, r5, r6 = _values(task, X, Y, ca, ta)
    left = np.where(Y + task.Hp * ca >= 0, r2 >= 0, X - task.Hp * sa >= -hw)
    right = np.where(Y + task.Wp * sa >= 0, r1 >= 0, r3 >= 0)
    allowed = (Y >= 0) | (left & right)
    idx = np.select([r6 <= 0, r5 < 0, r4 >= 0, (r0 >= 0) & (r3 >= 0), r0 >= 0,
                     (r3 >= 0) & (r1 > 0), r3 >= 0], [7, 0, 3, 1, 2, 4, 6], default=5)
    return np.where(allowed, idx, -1)


def _draw_hole(ax, task, xlim, ylim, colour="0.75"):
    hw = 0.5 * task.Wh
    for x0, x1 in ((xlim[0] - 10, -hw), (hw, xlim[1] + 10)):
        ax.fill([x0, x1, x1, x0], [ylim[0] - 10, ylim[0] - 10, 0, 0], color=colour, zorder=0,
                lw=0)
    ax.plot([xlim[0] - 10, -hw, -hw], [0, 0, ylim[0] - 10], color="k", lw=1.2, zorder=1)
    ax.plot([xlim[1] + 10, hw, hw], [0, 0, ylim[0] - 10], color="k", lw=1.2, zorder=1)


def _draw_peg(ax, task, pose, **kw):
    P = corners(task, pose)
    style = dict(fc="#9ecae1", ec="#08519c", lw=1.2, alpha=0.9, zorder=2)
    style.update(kw)
    ax.fill(P[:, 0], P[:, 1], **style)
    return P


def figure_4_31(task: QualitativeTask = DEFAULT_TASK, pose=None):
    """Fig. 4.31: the geometry of the task, with ``Wp``, ``Hp``, ``Wh``, ``alpha`` and the
    reference point ``(x_p, y_p)``."""
    import matplotlib.pyplot as plt

    _check_task(task)
    hw = 0.5 * task.Wh
    pose = Pose(-hw - 0.6 * task.Wp, 0.35 * task.Wp, math.radians(20)) if pose is None \
        else _check_pose(pose)
    fig, ax = plt.subplots(figsize=(7, 6))
    xlim = (-hw - 1.6 * task.Wp, hw + 1.2 * task.Wp)
    ylim = (-1.2 * task.Wp, pose.y + task.Hp + 0.5)
    _draw_hole(ax, task, xlim, ylim)
    P = _draw_peg(ax, task, pose)
    LL, LR, UR, UL = P
    a = pose.alpha
    u, v = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    off = 0.12

    def dim(p, q, text, normal, side="center"):
        p, q = p + off * normal, q + off * normal
        ax.annotate("", xy=q, xytext=p, arrowprops=dict(arrowstyle="<->", lw=0.9))
        m = 0.5 * (p + q) + 0.1 * normal
        ax.text(*m, text, ha=side, va="center", fontsize=12)

    dim(LL, LR, r"$W_p$", v)
    dim(LL, UL, r"$H_p$", -u, side="right")
    ax.annotate("", xy=(hw, -0.5), xytext=(-hw, -0.5), arrowprops=dict(arrowstyle="<->"))
    ax.text(0, -0.43, r"$W_h$", ha="center", va="bottom", fontsize=12)
    rr = 0.75 * task.Wp
    th = np.linspace(0, a, 30)
    ax.plot(LL[0] + rr * np.cos(th), LL[1] + rr * np.sin(th), color="k", lw=0.8)
    ax.plot([LL[0], LL[0] + 1.1 * rr], [LL[1], LL[1]], color="k", lw=0.6, ls=":")
    ax.text(LL[0] + 1.08 * rr * math.cos(a / 2), LL[1] + 1.08 * rr * math.sin(a / 2),
            r"$\alpha$", fontsize=12, va="center")
    ax.plot(*LL, "ko", ms=4, zorder=3)
    ax.text(LL[0] + 0.05, LL[1] - 0.08, r"LL $(x_p, y_p)$", ha="left", va="top", fontsize=11)
    ax.annotate("", xy=(0.5, 0), xytext=(0, 0), arrowprops=dict(arrowstyle="-|>", lw=1.2))
    ax.annotate("", xy=(0, 0.5), xytext=(0, 0), arrowprops=dict(arrowstyle="-|>", lw=1.2))
    ax.text(0.52, 0.02, "x", fontsize=11)
    ax.text(0.02, 0.52, "y", fontsize=11)
    ax.text(-0.05, 0.03, "O", ha="right", va="bottom", fontsize=11)
    for name, pt, dx in (("LR", LR, 0.06), ("UR", UR, 0.06), ("UL", UL, -0.08)):
        ax.text(pt[0] + dx, pt[1], name, fontsize=9, color="#08519c",
                ha="right" if dx < 0 else "left", va="center")
    ax.text(-hw - 0.04, -0.04, "HL", fontsize=9, ha="right", va="top")
    ax.text(hw + 0.04, -0.04, "HR", fontsize=9, ha="left", va="top")
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_title(f"Fig. 4.31: task geometry (Wp = {task.Wp:g}, Hp = {task.Hp:g}, "
                 f"Wh = {task.Wh:g})")
    ax.set_xticks([])
    ax.set_yticks([])
    fig.tight_layout()
    return fig


_LABEL_AT = {"r0": 0.88, "r1": 0.95, "r2": 0.08, "r3": 0.75, "r4": 0.93, "r5": 0.93,
             "r6": 0.88}


def _constraint_lines(ax, task, alpha, xlim, ylim, which=CONSTRAINTS, fontsize=8):
    """Draw the zero lines of the constraints in the (x, y) plane of LL at tilt alpha."""
    ca, sa, ta = _trig(alpha)
    hw = 0.5 * task.Wh
    xs = np.array(xlim, float)
    ys = np.array(ylim, float)
    lines = {"r0": (xs, np.zeros(2)), "r1": (xs, ta * (xs - hw)),
             "r2": (-hw - ys * ta, ys), "r3": (np.full(2, hw - task.Wp * ca), ys),
             "r4": (np.full(2, hw), ys), "r5": (np.full(2, -hw), ys),
             "r6": (xs, np.full(2, -task.goal_depth))}
    colours = dict(zip(CONSTRAINTS, ("k", "tab:red", "tab:blue", "tab:purple", "tab:olive",
                                     "tab:cyan", "tab:green")))
    for name in which:
        lx, ly = lines[name]
        ax.plot(lx, ly, color=colours[name], lw=1.0, ls="--" if name in ("r4", "r5") else "-",
                zorder=3)
        # label near the part of the line inside the view
        t = np.linspace(0, 1, 200)
        px, py = lx[0] + t * (lx[1] - lx[0]), ly[0] + t * (ly[1] - ly[0])
        inside = (px > xlim[0]) & (px < xlim[1]) & (py > ylim[0]) & (py < ylim[1])
        if inside.any():
            k = np.flatnonzero(inside)
            k = k[int(_LABEL_AT[name] * (len(k) - 1))]
            ax.text(px[k], py[k], name, color=colours[name], fontsize=fontsize, zorder=5,
                    bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.8))


def figure_4_32(task: QualitativeTask = DEFAULT_TASK, alphas=None):
    """Fig. 4.32: the constraint lines and the allowed region of ``LL`` (shaded below the
    surface; the half-plane ``y >= 0`` is allowed too) for three tilts, each with a peg drawn
    at one of its allowed poses. Default tilts: 2, 12 and 35 degrees (the peg can reach the
    goal; it can jam, [S6,c2,c3]; it can wedge, [S5,c1,c2])."""
    import matplotlib.pyplot as plt

    _check_task(task)
    alphas = tuple(np.radians([2.0, 12.0, 35.0])) if alphas is None else tuple(alphas)
    if len(alphas) != 3:
        raise ValueError(f"alphas must hold three tilts, got {len(alphas)}")
    hw = 0.5 * task.Wh
    fig, axes = plt.subplots(1, 3, figsize=(15, 6.8))
    for ax, a in zip(axes, alphas):
        if not 0 < a < math.pi / 2:
            raise ValueError(f"every tilt must lie in ]0, pi/2[, got {a!r}")
        grid_x = np.linspace(-hw, hw, 500)
        grid_y = np.linspace(-1.15 * task.goal_depth, 0, 700)
        X, Y = np.meshgrid(grid_x, grid_y)
        allowed = region_map(task, X, Y, a) >= 0
        ys = Y[allowed]
        ymin = max(-1.15 * task.goal_depth, ys.min() - 0.25 if ys.size else -0.5)
        xlim, ylim = (-hw - 0.7, hw + 0.7), (min(ymin, -0.6), 0.9 + 0.3 * math.sin(a))
        _draw_hole(ax, task, xlim, ylim, colour="0.85")
        ax.axhspan(0, ylim[1], color="#fff7bc", zorder=0)
        ax.contourf(X, Y, allowed.astype(float), levels=[0.5, 1.5], colors=["#f16913"],
                    alpha=0.75, zorder=2.5)
        if a >= task.critical_angle:
            p, tag = contact_pose(task, "c1,c2", a), "[S5,c1,c2]"
        else:
            p, tag = contact_pose(task, "c2,c3", a), "[S6,c2,c3]"
            if p.y + task.goal_depth <= 0 or p.y < ylim[0]:
                p, tag = contact_pose(task, "c3", a, 0.4 * task.goal_depth), None
                tag = state(task, p)
        _draw_peg(ax, task, p, fc="#c6dbef", alpha=0.5, ls="--", zorder=2)
        ax.plot(p.x, p.y, "ko", ms=4, zorder=6)
        ax.text(p.x + 0.04, p.y, f"LL {tag}", fontsize=8, va="top", zorder=6)
        _constraint_lines(ax, task, a, xlim, ylim)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.set_title(f"α = {math.degrees(a):.1f}°", fontsize=11)
        ax.set_xlabel("x of LL")
    axes[0].set_ylabel("y of LL")
    fig.suptitle("Fig. 4.32: constraint lines and the allowed region of the lower-left corner "
                 f"(orange; y ≥ 0 allowed too), Wp = {task.Wp:g}, Hp = {task.Hp:g}, "
                 f"Wh = {task.Wh:g}; the peg drawn at the pose of its LL dot", fontsize=11)
    fig.tight_layout(rect=(0, 0.04, 1, 0.95))
    return fig


def _shade_regions(ax, task, alpha, xlim, ylim, nx_=600, ny_=600, label=True, fontsize=10,
                   point_at=REGIONS):
    X, Y = np.meshgrid(np.linspace(*xlim, nx_), np.linspace(*ylim, ny_))
    idx = region_map(task, X, Y, alpha)
    from matplotlib.colors import ListedColormap

    cmap = ListedColormap(["0.55"] + [_REGION_COLOURS[r] for r in REGIONS])
    ax.pcolormesh(X, Y, idx + 1, cmap=cmap, vmin=-0.5, vmax=len(REGIONS) + 0.5,
                  shading="auto", zorder=0, rasterized=True)
    if label:
        from scipy.ndimage import distance_transform_edt

        for k, r in enumerate(REGIONS):
            # the cell of the region farthest from its border, if the region is big enough
            dist = distance_transform_edt(np.pad(idx == k, 1))[1:-1, 1:-1]
            if dist.max() == 0:
                continue
            i, j = np.unravel_index(np.argmax(dist), dist.shape)
            if dist.max() >= 8:
                ax.text(X[i, j], Y[i, j], r, ha="center", va="center", fontsize=fontsize,
                        fontweight="bold", zorder=6)
            elif r in point_at:  # too thin for a label inside: point at it
                where = (X[i, j] + 0.15 * (xlim[1] - xlim[0]), Y[i, j])
                ax.annotate(r, xy=(X[i, j], Y[i, j]), xytext=where, fontsize=fontsize,
                            fontweight="bold", va="center", zorder=6,
                            arrowprops=dict(arrowstyle="->", lw=0.8))


def figure_4_33(task: QualitativeTask = DEFAULT_TASK, alpha: float | None = None):
    """Fig. 4.33: the partition S0-S6, D of the ``(x, y)`` plane of ``LL`` at one tilt (grey:
    the peg would penetrate). Default tilt ``0.6 (Wh - Wp) / Hp``, small enough for the goal
    to be reachable, so that all eight regions appear. Left: the whole depth; right: the mouth
    of the hole (both with unequal axis scales)."""
    import matplotlib.pyplot as plt

    _check_task(task)
    alpha = 0.6 * (task.Wh - task.Wp) / task.Hp if alpha is None else float(alpha)
    if not 0 < alpha < math.pi / 2:
        raise ValueError(f"alpha must lie in ]0, pi/2[, got {alpha!r}")
    hw = 0.5 * task.Wh
    fig, axes = plt.subplots(1, 2, figsize=(14, 6.5), gridspec_kw=dict(width_ratios=[1, 1.2]))
    views = [((-hw - 0.6 * task.Wp, hw + 0.6 * task.Wp), (-1.15 * task.goal_depth, 0.5)),
             ((-hw - 0.15, hw + 0.15), (-max(0.12, 2.5 * task.Wh * math.tan(alpha)), 0.06))]
    for ax, (xlim, ylim), point_at in zip(axes, views, (("D",), REGIONS)):
        _shade_regions(ax, task, alpha, xlim, ylim, point_at=point_at)
        _constraint_lines(ax, task, alpha, xlim, ylim)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_xlabel("x of LL")
        ax.set_ylabel("y of LL")
    axes[0].set_title("the whole depth (x stretched)")
    axes[1].set_title("the mouth of the hole (y stretched)")
    fig.suptitle(f"Fig. 4.33: partition of the configuration space at α = "
                 f"{math.degrees(alpha):.2f}° (Wp = {task.Wp:g}, Hp = {task.Hp:g}, "
                 f"Wh = {task.Wh:g}; grey: penetration)", fontsize=11)
    fig.tight_layout()
    return fig


def figure_4_34(graph=None):
    """Fig. 4.34: the state space diagram (:func:`state_graph` of the default task when
    ``graph`` is None)."""
    import matplotlib.pyplot as plt

    graph = state_graph() if graph is None else graph
    fig, ax = plt.subplots(figsize=(12, 9.5))
    draw_state_graph(graph, ax)
    n_sing = sum(d["singular"] for *_, d in graph.edges(data=True))
    ax.set_title(f"Fig. 4.34: state space diagram, generated ({graph.number_of_nodes()} states, "
                 f"{graph.number_of_edges()} transitions, {n_sing} singular in red)")
    fig.tight_layout()
    return fig


def snapshot_steps(states, n: int = 8) -> list[int]:
    """The steps of a run drawn in Fig. 4.36: the start, the first contact, the first step in
    each region the run enters and the end, then the middle of the longest gap between
    chosen steps until there are ``n`` (if the key steps are more than ``n``, the one nearest
    its predecessor is dropped until ``n`` are left; start and end always stay)."""
    states = list(states)
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise ValueError(f"n must be an int >= 2, got {n!r}")
    if not states:
        raise ValueError("states is empty")
    last = len(states) - 1
    keys, seen = {0, last}, set()
    touched = False
    for k, name in enumerate(states):
        reg, cts = parse_state(name)
        if reg not in seen:
            seen.add(reg)
            keys.add(k)
        if cts and not touched:
            touched = True
            keys.add(k)
    steps = sorted(keys)
    while len(steps) > min(n, last + 1):
        gaps = [steps[i] - steps[i - 1] for i in range(1, len(steps) - 1)]
        del steps[1 + int(np.argmin(gaps))]
    while len(steps) < min(n, last + 1):
        gaps = np.diff(steps)
        i = int(np.argmax(gaps))
        steps.insert(i + 1, int(steps[i] + gaps[i] // 2))
    return steps


def figure_4_36(task: QualitativeTask, result, n_snapshots: int = 8, ncols: int = 4,
                title: str | None = None):
    """Fig. 4.36: a simulation without uncertainty guided by the qualitative plan, as
    ``n_snapshots`` labelled snapshots of the peg along the run (``result``: a
    :class:`replica.qualitative_plan.SimulationResult`, or anything with ``poses`` and
    ``states``; steps from :func:`snapshot_steps`). Each panel shows the peg at one step, the
    path of its lower-left corner so far (grey) and is titled with the step and the state;
    all panels share the same axes."""
    import matplotlib.pyplot as plt

    _check_task(task)
    poses, states = list(result.poses), list(result.states)
    if not poses or len(poses) != len(states):
        raise ValueError(f"result needs one state per pose, got {len(poses)} poses and "
                         f"{len(states)} states")
    steps = snapshot_steps(states, n_snapshots)
    ncols = max(1, min(int(ncols), len(steps)))
    nrows = -(-len(steps) // ncols)
    P = np.concatenate([corners(task, p) for p in poses])
    pad = 0.3 * task.Wp
    xlim = (min(P[:, 0].min(), -0.5 * task.Wh) - pad, max(P[:, 0].max(), 0.5 * task.Wh) + pad)
    ylim = (min(P[:, 1].min(), -0.5 * task.Wp) - pad, P[:, 1].max() + pad)
    width = xlim[1] - xlim[0]
    height = ylim[1] - ylim[0]
    panel = 2.3
    fig, axes = plt.subplots(nrows, ncols, figsize=(panel * ncols,
                                                     (panel * height / width + 0.45) * nrows),
                             squeeze=False, sharex=True, sharey=True)
    LL = np.array([[p.x, p.y] for p in poses])
    for ax, k in zip(axes.flat, steps):
        _draw_hole(ax, task, xlim, ylim)
        ax.plot(LL[:k + 1, 0], LL[:k + 1, 1], color="0.55", lw=0.8, zorder=1)
        _draw_peg(ax, task, poses[k])
        ax.plot(*LL[k], "o", color="#08519c", ms=3, zorder=3)
        ax.text(0.03, 0.97, f"α = {math.degrees(poses[k].alpha):.1f}°", transform=ax.transAxes,
                ha="left", va="top", fontsize=7)
        ax.set_title(f"step {k}: {states[k]}", fontsize=8)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    for ax in list(axes.flat)[len(steps):]:
        ax.axis("off")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
