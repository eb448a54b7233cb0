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
>>> from replica.tasks.qualitative import QualitativeTask, Pose, state
>>> task = QualitativeTask(Wp=1.0, Hp=2.0, Wh=1.1)
>>> state(task, Pose(-1.0, 0.0, 0.3)), state(task, Pose(0.3, 0.2, 0.3))
('[S0,c0]', '[S2]')
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from numbers import Real

import numpy as np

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

__all__ = ["CONSTRAINTS", "CONTACTS", "REGIONS", "INITIAL_REGIONS", "VARIABLES", "CORNERS", "TOL",
           "REGION_CONSTRAINTS", "TABLE_4_14", "SECT_4_5_3_SEQUENCE", "PRINTED_TABLE_4_13",
           "PRINTED_ALPHA_ROW", "KEEPABLE", "QualitativeTask", "Pose", "DEFAULT_TASK", "corners",
           "constraints", "is_allowed", "is_free", "penetration_depth", "region",
           "region_membership", "contacts", "state", "state_name", "parse_state", "contact_pose",
           "derivatives", "derivative_signs", "table_4_13", "table_4_13_disagreements",
           "max_backstep", "check_backstep", "backstep_margin"]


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


def check_task(task) -> QualitativeTask:
    """``task`` if it is a :class:`QualitativeTask`, else a TypeError naming it."""
    if not isinstance(task, QualitativeTask):
        raise TypeError(f"task must be a QualitativeTask, got {type(task).__name__}")
    return task


def check_pose(pose) -> Pose:
    """``pose`` as a :class:`Pose` (a Pose or an ``(x, y, alpha)`` triple of finite
    numbers), else an error naming it."""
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
def cos_sin_tan(a):
    """``(cos a, sin a, tan a)``."""
    return math.cos(a), math.sin(a), math.tan(a)


def region_values(task, x, y, ca, ta):
    """r0..r6 (Sect. 4.5.1); ``x`` and ``y`` may be arrays (``alpha`` is one number)."""
    hw = 0.5 * task.Wh
    return (y, -x * ta + y + hw * ta, x + y * ta + hw, -x + hw - task.Wp * ca, x - hw, x + hw,
            y + task.goal_depth)


def corners(task: QualitativeTask, pose) -> np.ndarray:
    """The peg corners ``LL, LR, UR, UL`` (rows, counter-clockwise) of Fig. 4.31."""
    check_task(task)
    x, y, a = check_pose(pose)
    u = np.array([math.cos(a), math.sin(a)])
    v = np.array([-math.sin(a), math.cos(a)])
    LL = np.array([x, y])
    return np.array([LL, LL + task.Wp * u, LL + task.Wp * u + task.Hp * v, LL + task.Hp * v])


def constraints(task: QualitativeTask, pose) -> dict:
    """The values of the constraint equations ``r0 .. r6`` at ``pose`` (Sect. 4.5.1)."""
    check_task(task)
    x, y, a = check_pose(pose)
    ca, _, ta = cos_sin_tan(a)
    return dict(zip(CONSTRAINTS, (float(r) for r in region_values(task, x, y, ca, ta))))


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
    check_task(task)
    x, y, a = check_pose(pose)
    ca, sa, ta = cos_sin_tan(a)
    return _free_values(task, x, y, ca, sa, region_values(task, x, y, ca, ta), _check_tol(tol))


def penetration_depth(task: QualitativeTask, pose) -> float:
    """How deep the peg overlaps the material: the smallest separating-axis overlap of the peg
    polygon with either material quadrant (0 when they do not overlap)."""
    check_task(task)
    pose = check_pose(pose)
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
    ca, sa, ta = trig if trig is not None else cos_sin_tan(a)
    r = region_values(task, x, y, ca, ta)
    if not _free_values(task, x, y, ca, sa, r, _FREE_TOL):
        return False, None, None, r
    con = _contacts_of(task, x, y, ca, sa, r, tol)
    return True, _region_of(_zeroed(r, con)), con, r


def _checked_eval(task, pose, tol):
    check_task(task)
    x, y, a = check_pose(pose)
    tol = _check_tol(tol)
    ca, sa, ta = cos_sin_tan(a)
    r = region_values(task, x, y, ca, ta)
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
    check_task(task)
    if isinstance(alpha, bool) or not isinstance(alpha, Real) or not 0 < alpha < math.pi / 2:
        raise ValueError(f"alpha must lie in ]0, pi/2[, got {alpha!r}")
    ca, sa, ta = cos_sin_tan(alpha)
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
    check_task(task)
    x, y, a = check_pose(pose)
    ca, sa, ta = cos_sin_tan(a)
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
    check_task(task)
    if region_ is not None and region_ not in REGIONS:
        raise ValueError(f"region_ must be None or one of {REGIONS}, got {region_!r}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 3:
        raise ValueError(f"n must be an integer >= 3, got {n!r}")
    hw = 0.5 * task.Wh
    seen = {v: {r: set() for r in CONSTRAINTS} for v in VARIABLES}
    for a in np.linspace(0.02, math.pi / 2 - 0.02, 12):
        ca, sa, ta = cos_sin_tan(a)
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
    check_task(task)
    return math.sqrt(task.Wh ** 2 - task.Wp ** 2)


def backstep_margin(task: QualitativeTask, alpha: float) -> float:
    """The distance along the left side from ``LL`` to ``HL`` in the two-contact state at
    ``alpha``: [S5,c1,c2] for ``alpha >= t*``, [S6,c2,c3] below (Eq. 4.4)."""
    check_task(task)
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


