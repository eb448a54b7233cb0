"""The motions of the qualitative model and its state graph (thesis Sects. 4.5.2-4.5.3): the
compliant motions allowed in a state, the first transition each one causes, and the graph of the
states reached from the initial regions (Fig. 4.34)."""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from dataclasses import dataclass

import numpy as np

from replica._validation import check_random_state
from replica.tasks.qualitative.model import (
    _FREE_TOL,
    _OFFSET,
    CONSTRAINTS,
    DEFAULT_TASK,
    INITIAL_REGIONS,
    KEEPABLE,
    REGION_CONSTRAINTS,
    TOL,
    VARIABLES,
    Pose,
    QualitativeTask,
    _check_tol,
    _contacts_of,
    _evaluate,
    _free_values,
    _positive,
    _region_of,
    _sign,
    check_pose,
    check_task,
    contact_pose,
    contacts,
    cos_sin_tan,
    derivatives,
    parse_state,
    region_values,
    state,
    state_name,
)

__all__ = ["Motion", "Transition", "motions", "first_transition", "sample_poses", "default_alphas",
           "state_graph"]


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
    ca, sa, _ = cos_sin_tan(a)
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
    ca, sa, ta = cos_sin_tan(a)
    r = region_values(task, x, y, ca, ta)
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
    check_task(task)
    pose = check_pose(pose)
    if not isinstance(motion, Motion):
        raise TypeError(f"motion must be a Motion, got {type(motion).__name__}")
    tol = _check_tol(tol)
    for name, v in (("max_travel", max_travel), ("substep", substep)):
        _positive(v, name)
    x0, y0, a0 = pose
    trig0 = cos_sin_tan(a0)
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
        return trig0 if a == a0 else cos_sin_tan(a)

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
    check_task(task)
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
    check_task(task)
    rng = check_random_state(random_state)
    hw = 0.5 * task.Wh
    out = []

    def add(p):
        if _free_values(task, p.x, p.y, math.cos(p.alpha), math.sin(p.alpha),
                        region_values(task, p.x, p.y, math.cos(p.alpha), math.tan(p.alpha)),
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
                        region_values(task, p.x, p.y, math.cos(alpha), math.tan(alpha)), TOL)) == 2:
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

    check_task(task)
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
