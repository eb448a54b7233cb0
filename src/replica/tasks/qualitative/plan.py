"""The qualitative insertion plans of Sect. 4.5 and a simulator that executes them.

The position-based plan (Fig. 4.35) maps each qualitative state to a qualitative motion; the
perception-based plan (Fig. 4.39) maps each *perception* state P0-P6 (what a force sensor and a
SOM can tell, Table 4.14) to the same motions, with the merged node for
[S4,c2] [S5,c2] [S6,c2] and an initial move to the left beyond the uncertainty bound.
Neither figure is printed; the plans are read from the text (Sects. 4.5.2-4.5.5):

* free states above the surface: move left ([S1]-[S3], "-Δx") until the peg is left of the hole,
  then down ([S0], "-Δy") until it touches the surface;
* [S0,c0]: slide right on the surface ("+Δx, r0"); past the hole corner the compliant motion
  goes on (a singular transition) and stops at the next contact;
* [S4,c2], [S5,c2], [S6,c2]: rotate, reducing the tilt ("-Δα"), until a contact stops it;
* [S5,c1]: push down along the bottom face on the corner ("-Δy, r1");
* [S5,c1,c2] and [S6,c2,c3]: BackStep, slide back up along the left hole corner ("+Δy, r2")
  until a contact breaks, never further than Eq. 4.4's bound;
* [S6,c3]: slide down the right wall ("-Δy, r3") until the goal or a jam;
* free states inside the hole: move down ("-Δy").

An action ends when a new contact is made (force control stops a guarded or compliant motion
on contact), when the goal is reached, or, for a BackStep, when a contact breaks; crossings of
free region boundaries and corner singularities do not stop it (Sect. 4.5.2).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from replica._validation import check_random_state
from replica.tasks import qualitative as q

__all__ = ["Action", "POSITION_PLAN", "PERCEPTION_PLAN", "execute", "SimulationResult",
           "simulate", "position_observer", "perception_observer"]


@dataclass(frozen=True)
class Action:
    """A plan node's motion; ``backstep`` stops it at the first broken contact (Eq. 4.4)."""

    motion: q.Motion
    backstep: bool = False

    @property
    def label(self) -> str:
        return ("BackStep " if self.backstep else "") + self.motion.label


#: The loop of Sect. 4.5.3: back off, rotate, touch the right corner again.
LOOP = ("[S5,c1,c2]", "[S5,c2]", "[S5,c1]")

_LEFT, _DOWN = Action(q.Motion("x", -1)), Action(q.Motion("y", -1))
_ROTATE = Action(q.Motion("alpha", -1))
_BACK = Action(q.Motion("y", +1, "c2"), backstep=True)

#: Fig. 4.35 as read from the text: qualitative state -> action.
POSITION_PLAN = {
    "[S0]": _DOWN, "[S1]": _LEFT, "[S2]": _LEFT, "[S3]": _LEFT, "[S3,c0]": Action(
        q.Motion("x", -1, "c0")),
    "[S0,c0]": Action(q.Motion("x", +1, "c0")),
    "[S4]": _DOWN, "[S5]": _DOWN, "[S6]": _DOWN,
    "[S4,c2]": _ROTATE, "[S5,c2]": _ROTATE, "[S6,c2]": _ROTATE,
    "[S5,c1]": Action(q.Motion("y", -1, "c1")),
    "[S5,c1,c2]": _BACK, "[S6,c2,c3]": _BACK,
    "[S6,c3]": Action(q.Motion("y", -1, "c3")),
}

#: Fig. 4.39 as read from the text: perception state -> action. P0 (no contact) is only met
#: left of the hole, after the initial move beyond the uncertainty bound, so it means [S0].
PERCEPTION_PLAN = {
    "P0": _DOWN, "P4": Action(q.Motion("x", +1, "c0")), "P2": _ROTATE,
    "P1": Action(q.Motion("y", -1, "c1")), "P3": _BACK, "P6": _BACK,
    "P5": Action(q.Motion("y", -1, "c3")),
}


def _contact_set(state: str) -> set:
    return set(q.parse_state(state)[1])


def execute(task: q.QualitativeTask, pose, action: Action, *, backstep: float | None = None,
            max_events: int = 40, max_travel: float = 8.0):
    """Carry out one action from ``pose``: ``(pose, states passed, outcome, travel)``.

    A BackStep slides back along the left hole corner by ``backstep`` (default half of
    Eq. 4.4's bound; a ``ValueError`` when it is not below the bound), or less where the
    contact would be lost.

    ``outcome`` is ``"contact"``, ``"goal"``, ``"break"`` (a BackStep), ``"step"`` (a free
    motion that changed nothing), ``"blocked"`` (the motion pushes into a contact it does not
    keep, or keeps a contact the peg does not have)
    or ``"events"`` (more than ``max_events`` state changes).
    """
    motion, start = action.motion, tuple(pose)
    passed = []
    if motion.keep is not None and motion.keep not in q.contacts(task, pose):
        # the plan asks to keep a contact the peg does not have (a misread state): the force
        # controller finds nothing to comply with and the arm does not move
        return pose, passed, "blocked", 0.0
    for _ in range(max_events):
        tr = q.first_transition(task, pose, motion, max_travel=max_travel)
        if tr is None:
            moved = _free_step(task, pose, motion, max_travel)
            if moved is None:
                return pose, passed, "blocked", _travel(start, pose)
            return moved, passed, "step", _travel(start, moved)
        pose = tr.after
        passed.append(tr.target)
        if tr.target == "[D]":
            return pose, passed, "goal", _travel(start, pose)
        new = _contact_set(tr.target) - _contact_set(tr.source)
        lost = _contact_set(tr.source) - _contact_set(tr.target)
        if tr.event == "corner":  # the compliant motion goes on along the new contact
            keep = next((c for c in sorted(new) if (motion.variable, c) in q.KEEPABLE), None)
            motion = q.Motion(motion.variable, motion.direction, keep)
            continue
        if new:
            return pose, passed, "contact", _travel(start, pose)
        if lost and action.backstep:
            step = 0.5 * q.max_backstep(task) if backstep is None else backstep
            q.check_backstep(task, step)
            rest = step - _travel(start, pose)
            if rest > 0:  # the rest of the step along the left side, keeping HL on it
                a = pose.alpha
                further = q.Pose(pose.x - rest * np.sin(a), pose.y + rest * np.cos(a), a)
                if q.is_free(task, further) and "c2" in q.contacts(task, further, tol=1e-7):
                    pose = further
            return pose, passed, "break", _travel(start, pose)
        if motion.keep is not None and motion.keep not in _contact_set(tr.target):
            motion = q.Motion(motion.variable, motion.direction)
    return pose, passed, "events", _travel(start, pose)


def _free_step(task, pose, motion, max_travel):
    """The pose after a free motion that changes nothing: rotations go as far as they can
    towards upright (or ``max_travel`` radians), translations ``max_travel``; None when the
    motion is blocked (the moved pose would penetrate)."""
    if motion.keep is not None:
        return None
    x, y, a = tuple(pose)
    if motion.variable == "alpha":
        a2 = a - min(max_travel, a - 1e-4) if motion.direction < 0 else min(
            a + max_travel, np.pi / 2 - 1e-4)
        cand = (x, y, a2)
    else:
        d = motion.direction * max_travel
        cand = (x + d, y, a) if motion.variable == "x" else (x, y + d, a)
    try:
        cand = q.Pose(*cand)
    except ValueError:
        return None
    return cand if q.is_free(task, cand) and cand != pose else None


def _travel(a, b) -> float:
    (ax, ay, _), (bx, by, _) = tuple(a), tuple(b)
    return float(np.hypot(bx - ax, by - ay))


@dataclass
class SimulationResult:
    """One run of a plan: the states after each action, the poses, and how it ended."""

    states: list = field(default_factory=list)
    actions: list = field(default_factory=list)
    poses: list = field(default_factory=list)
    outcome: str = ""

    @property
    def success(self) -> bool:
        return self.outcome == "goal"

    def sequence(self) -> str:
        """The state sequence with runs of the [S5,c1,c2] [S5,c2] [S5,c1] loop counted."""
        s, out, loop = self.states, [], list(LOOP)
        i = 0
        while i < len(s):
            k = 0
            while s[i + 3 * k: i + 3 * k + 3] == loop:
                k += 1
            if k:
                out.append(f"({' '.join(loop)})x{k}")
                i += 3 * k
            else:
                out.append(s[i])
                i += 1
        return " ".join(out)

    def loop_repeats(self) -> int:
        """How many times the [S5,c1,c2] [S5,c2] [S5,c1] loop runs (Sect. 4.5.3: 6)."""
        s, loop = self.states, list(LOOP)
        return sum(1 for i in range(len(s) - 2) if s[i:i + 3] == loop)


def position_observer(task, sensing_error: float = 0.0, random_state=None):
    """The position-based controller's view: the state of the measured pose (the true pose
    plus uniform errors of up to ``sensing_error`` in x and y and ``sensing_error`` radians in
    alpha), contacts detected within that error; ``None`` when the measurement is not a
    possible pose."""
    rng = check_random_state(random_state)

    def observe(pose):
        if sensing_error == 0:
            return q.state(task, pose)
        noisy = np.array(tuple(pose)) + rng.uniform(-sensing_error, sensing_error, 3)
        if not 0 < noisy[2] < np.pi / 2:
            return None
        try:
            return q.state(task, q.Pose(*noisy), tol=sensing_error)
        except ValueError:
            return None

    return observe


def perception_observer(task, sensor, som, random_state=None, min_reaction: float = 2.0,
                        log: list | None = None):
    """The perception-based controller's view: the SOM's label of a force/torque reading of
    the true contact state (reactions uniform in [min_reaction, sensor.max_reaction]).

    With a list ``log``, every observation appends a dict of what was sensed: the ``pose``,
    the positional ``state``, the true perception state ``true``, the reading ``fx``, ``fy``,
    ``m`` and the map's ``answer`` (Fig. 4.40); the random draws are the same with or
    without it."""
    from replica.tasks.qualitative import sensor as qs

    rng = check_random_state(random_state)

    def observe(pose):
        st = q.state(task, pose)
        true = qs.perception_state(st)
        n = qs.N_CONTACTS[true]
        mags = rng.uniform(min_reaction, sensor.max_reaction, n) if n else None
        reading = qs.wrench(sensor, true, pose.alpha, mags, BL=(pose.x, pose.y))
        answer = som.classify(np.asarray(reading)[None, :])[0]
        if log is not None:
            fx, fy, m = (float(v) for v in reading)
            log.append({"pose": pose, "state": st, "true": true, "fx": fx, "fy": fy, "m": m,
                        "answer": answer})
        return answer

    return observe


def simulate(task: q.QualitativeTask, start, plan: dict = POSITION_PLAN, observe=None, *,
             control_error: float = 0.0, initial_left: float | None = None,
             backstep: float | None = None,
             max_actions: int = 80,
             random_state=None) -> SimulationResult:
    """Run ``plan`` from ``start`` until the goal, or ``max_actions`` actions.

    ``observe(pose) -> state`` is the controller's state estimate (default: the exact
    qualitative state); an estimate without a plan node makes the controller wait (re-sense).
    ``control_error`` perturbs the pose after every action by up to that amount (uniform, in
    x, y and alpha; kept only if the perturbed pose is possible). ``initial_left`` first moves
    the peg that far to the left (the perception plan's move beyond the uncertainty bound).
    The goal is the region D, detected geometrically. ``backstep`` is the BackStep length
    (see :func:`execute`).
    """
    rng = check_random_state(random_state)
    observe = observe or (lambda p: q.state(task, p))
    pose = q.Pose(*start)
    res = SimulationResult(states=[q.state(task, pose)], poses=[pose])
    if initial_left:
        pose = q.Pose(pose.x - initial_left, max(pose.y, 0.0) + 0.5, pose.alpha)
        if not q.is_free(task, pose):
            raise ValueError("the initial move to the left ends inside the material")
        res.states.append(q.state(task, pose))
        res.poses.append(pose)
        res.actions.append("move left beyond the uncertainty bound")
    for _ in range(max_actions):
        if q.state(task, pose) == "[D]":
            res.outcome = "goal"
            return res
        belief = observe(pose)
        action = plan.get(belief)
        if action is None:
            res.actions.append(f"wait ({belief})")
            continue
        pose, passed, outcome, _ = execute(task, pose, action, backstep=backstep)
        if control_error:
            trial = q.Pose(pose.x + rng.uniform(-control_error, control_error),
                           pose.y + rng.uniform(-control_error, control_error),
                           min(max(pose.alpha + rng.uniform(-control_error, control_error),
                                   1e-6), np.pi / 2 - 1e-6))
            if q.is_free(task, trial):
                pose = trial
        res.actions.append(action.label)
        res.states.append(q.state(task, pose))
        res.poses.append(pose)
    res.outcome = "goal" if q.state(task, pose) == "[D]" else "max actions"
    return res
