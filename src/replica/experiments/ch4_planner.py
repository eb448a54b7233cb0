"""Chapter 4 experiments, the qualitative insertion planner (thesis Sect. 4.5).

* :func:`backstep_check` -- Eq. 4.4's bound against the geometry;
* :func:`sequence_search` -- the position-based plan run from a grid of starts and BackStep
  lengths, to find the state sequence of Sect. 4.5.3 (Fig. 4.36);
* :func:`perception_map` -- the 10x10 SOM of the planner's force sensor for the task's
  clearance, used to drive the perception-based plan;
* :func:`plan_comparison` -- success and actions of the position-based and the perception-based
  plans over a grid of starts and uncertainty levels (Figs. 4.39-4.40 and beyond);
* :func:`sensitivity` -- the quantities of the c4.5 claims over the choices the text leaves
  open: the hole's clearance and the cap on a run's actions.

What the text fixes and what it leaves open
-------------------------------------------
Sect. 4.5 prints no dimension of the planner's task: Fig. 4.31 names ``Wp``, ``Hp`` and ``Wh``
only, and no figure carries a scale. The peg is taken as 1 x 2 (Sect. 4.3's 2-D peg: "the
height of the peg is twice its width"); the clearance is the replica's choice, 9.1%
(``Wh = 1.1``; Sect. 4.3's 1% is the only clearance the chapter prints for its 2-D peg, and
the one the Table 4.15 sensor keeps). Nor does the text bound a run's length: the one
example (Sect. 4.5.3) passes 25 states (24 transitions); the replica stops a run after
:data:`MAX_ACTIONS` actions. Where the starts may lie the text does say: the perception-based
plan needs the peg "located at the left side of the hole at the beginning" (Sect. 4.5.6), and
[S0], the region left of the hole (``x0 < -Wh/2``), is where the example starts;
:func:`left_of_hole` marks such starts, on which the claims are judged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from replica._validation import check_random_state, check_seed
from replica.experiments import map_tasks, pick_scale
from replica.tasks import qualitative as q
from replica.tasks.qualitative import sensor as qs
from replica.tasks.qualitative.plan import (
    LOOP,
    PERCEPTION_PLAN,
    POSITION_PLAN,
    perception_observer,
    position_observer,
    simulate,
)

__all__ = ["TASK", "MAX_ACTIONS", "CLEARANCES", "CAPS", "Scale", "SCALES", "scale",
           "task_with_clearance", "clearance_of", "left_of_hole", "backstep_check",
           "sequence_search", "thesis_form", "example_run", "perception_map", "plan_comparison",
           "success_within", "sensitivity", "readings_along", "perception_run"]

#: The planner's task: the thesis gives no numbers (peg 1 x 2, hole 1.1, i.e. 9.1% clearance).
TASK = q.QualitativeTask(1.0, 2.0, 1.1)
#: The replica's cap on the actions of one simulated run (the thesis gives none).
MAX_ACTIONS = 80
#: The clearance ratios ``(Wh - Wp) / Wh`` of :func:`sensitivity`: Sect. 4.3's 1%, 5%, the
#: default 9.1% and 15%.
CLEARANCES = (0.01, 0.05, 1.0 - TASK.Wp / TASK.Wh, 0.15)
#: The action caps of :func:`sensitivity`.
CAPS = (MAX_ACTIONS, 150, 300)


@dataclass(frozen=True)
class Scale:
    n_seeds: int
    n_per_state: int = 300  # 2,100 readings per set (Sect. 4.5.4)
    starts: tuple = ((-2.0, -1.0, 0.2), (0.3, 0.5, 0.7, 0.9))  # x values, tilts (rad)
    errors: tuple = (0.0, 0.01, 0.03)
    # the starts of :func:`sensitivity`: those of ``starts`` left of the hole (None: ``starts``)
    sensitivity_starts: tuple | None = ((-2.0, -1.0), (0.3, 0.5, 0.7, 0.9))


SCALES = {
    "smoke": Scale(n_seeds=1, n_per_state=40, starts=((-2.0,), (0.5, 0.9)), errors=(0.0, 0.03),
                   sensitivity_starts=None),
    "quick": Scale(n_seeds=1),
    "full": Scale(n_seeds=3),
}


def scale(mode: str) -> Scale:
    """The scale of ``mode`` (smoke, quick or full)."""
    return pick_scale(SCALES, mode)


def task_with_clearance(clearance: float) -> q.QualitativeTask:
    """The planner's peg (:data:`TASK`'s ``Wp`` and ``Hp``) in a hole of clearance ratio
    ``clearance = (Wh - Wp) / Wh``, i.e. ``Wh = Wp / (1 - clearance)``."""
    if isinstance(clearance, bool) or not isinstance(clearance, (int, float)) \
            or not 0 < clearance < 1:
        raise ValueError(f"clearance must be a ratio in ]0, 1[, got {clearance!r}")
    return q.QualitativeTask(TASK.Wp, TASK.Hp, TASK.Wp / (1.0 - float(clearance)))


def clearance_of(task: q.QualitativeTask) -> float:
    """The clearance ratio ``(Wh - Wp) / Wh`` of ``task``."""
    return 1.0 - task.Wp / task.Wh


def left_of_hole(task: q.QualitativeTask, x0) -> bool | np.ndarray:
    """Whether a start with its lower-left corner at ``x0`` lies left of the hole: ``r5 < 0``,
    ``x0 < -Wh/2`` (above the surface, region S0, where Sect. 4.5.3's run starts)."""
    return np.asarray(x0, float) < -task.Wh / 2


def backstep_check(task: q.QualitativeTask = TASK, n: int = 2000) -> dict:
    """Eq. 4.4 against the geometry: the smallest distance along the left side from the peg's
    lower-left corner to the left hole corner over the two-contact states [S5,c1,c2] (which
    exist from the tilt arccos(Wp/Wh) up) and [S6,c2,c3]: a BackStep shorter than it keeps the
    corner in the hole."""
    alphas = np.linspace(1e-3, np.pi / 2 - 1e-3, n)
    dist = []
    for a in alphas:
        for which in ("c1,c2", "c2,c3"):
            try:
                p = q.contact_pose(task, which, float(a))
            except ValueError:
                continue
            dist.append(float(np.hypot(p.x + task.Wh / 2, p.y)))
    bound = q.max_backstep(task)
    return {"bound": bound, "min_distance": min(dist), "formula_holds": bool(
        abs(min(dist) - bound) < 1e-3 * bound)}


def sequence_search(task: q.QualitativeTask = TASK, alphas=(0.4, 0.5, 0.6, 0.7, 0.8, 0.9),
                    fractions=(0.05, 0.1, 0.2), x0: float = -2.0,
                    max_actions: int = MAX_ACTIONS) -> pd.DataFrame:
    """The exact position-based plan from ``(x0, 1, alpha)`` for each tilt and BackStep length
    (a fraction of Eq. 4.4's bound), at most ``max_actions`` actions: outcome, actions, loop
    repeats, jams on the right wall (``[S6,c2,c3]`` states; Sect. 4.5.3's run has one), whether
    the run has Sect. 4.5.3's form (:func:`thesis_form`) and the state sequence."""
    rows = []
    for a in alphas:
        for f in fractions:
            r = simulate(task, q.Pose(x0, 1.0, a), backstep=f * q.max_backstep(task),
                         max_actions=max_actions)
            rows.append({"alpha": a, "backstep_fraction": f, "success": r.success,
                         "actions": len(r.actions), "plan_actions": len(r.actions),
                         "max_actions": max_actions, "loop_repeats": r.loop_repeats(),
                         "jams": r.states.count("[S6,c2,c3]"), "thesis_form": thesis_form(r),
                         "sequence": r.sequence(), "result": r})
    return pd.DataFrame(rows)


def thesis_form(result) -> bool:
    """Whether a run's states have the form of Sect. 4.5.3's sequence: ``[S0] [S0,c0]``, the
    loop ``[S5,c1,c2] [S5,c2] [S5,c1]`` one or more times, then ``[S6,c3] [S6,c2,c3] [S6,c2]
    [S6,c3] [D]`` (the thesis's run repeats the loop 6 times)."""
    s, loop = list(result.states), list(LOOP)
    head, tail = list(q.SECT_4_5_3_SEQUENCE[:2]), list(q.SECT_4_5_3_SEQUENCE[-5:])
    middle = s[len(head):len(s) - len(tail)]
    return (s[:len(head)] == head and s[len(s) - len(tail):] == tail and len(middle) >= 3
            and len(middle) % 3 == 0 and middle == loop * (len(middle) // 3))


def example_run(search: pd.DataFrame, cap: int | None = None, repeats: int = 6):
    """The row of :func:`sequence_search` shown as Fig. 4.36: among the runs that insert the
    peg within ``cap`` actions (default: the search's own cap), the one whose loop count is
    nearest Sect. 4.5.3's ``repeats`` (the first such in the search's order); None if none
    inserts it."""
    ok = search[success_within(search, cap)]
    if ok.empty:
        return None
    return ok.iloc[(ok.loop_repeats - repeats).abs().argsort(kind="stable")].iloc[0]


def perception_map(task: q.QualitativeTask, mode: str, seed: int, min_reaction: float = 2.0):
    """A force sensor for ``task``'s clearance and the 10x10 SOM trained and labelled on it
    (Sect. 4.5.4); reactions from ``min_reaction`` to 5 kgf, as a force-controlled arm presses."""
    sc = scale(mode)
    sensor = qs.ForceSensor(clearance=1.0 - task.Wp / task.Wh, min_reaction=min_reaction)
    rng = np.random.default_rng([seed, 439])
    X, y = qs.sample(sensor, qs.PERCEPTION_STATES, sc.n_per_state, rng)
    Xl, yl = qs.sample(sensor, qs.PERCEPTION_STATES, sc.n_per_state, rng)
    som = qs.train_som(X, y, random_state=rng, label_X=Xl, label_y=yl)
    return sensor, som


def _plans_of_seed(job) -> list:
    """The runs of both plans for one seed of :func:`plan_comparison`."""
    s, task, mode, errors, xs, alphas, step, max_actions = job
    rows = []
    sensor, som = perception_map(task, mode, s)
    for e in errors:
        for i, x in enumerate(xs):
            for j, a in enumerate(alphas):
                # each plan its own draws, so that neither run depends on the other's length
                rs = np.random.default_rng([s, i, j, int(e * 1000)])
                rp = np.random.default_rng([s, i, j, int(e * 1000), 1])
                start = q.Pose(x, 1.0, a)
                pos = simulate(task, start, POSITION_PLAN,
                               position_observer(task, e, random_state=rs),
                               control_error=e, backstep=step, max_actions=max_actions,
                               random_state=rs)
                per = simulate(task, start, PERCEPTION_PLAN,
                               perception_observer(task, sensor, som, random_state=rp),
                               control_error=e, backstep=step, max_actions=max_actions,
                               initial_left=2 * task.Wh + 0.0123 + max(0.0, x),
                               random_state=rp)
                for plan, r, extra in (("position", pos, 0), ("perception", per, 1)):
                    rows.append({"seed": s, "error": e, "x0": x, "alpha0": a,
                                 "left_of_hole": bool(left_of_hole(task, x)),
                                 "plan": plan, "success": r.success,
                                 "actions": len(r.actions),
                                 "plan_actions": len(r.actions) - extra,
                                 "max_actions": max_actions})
    return rows


def plan_comparison(mode: str, seed: int, backstep_fraction: float = 0.1,
                    progress: bool = True, task: q.QualitativeTask = TASK,
                    max_actions: int = MAX_ACTIONS, starts=None, errors=None) -> pd.DataFrame:
    """Both plans over a grid of starts and uncertainty levels for ``task``, one row per run
    of at most ``max_actions`` plan actions (``starts``, ``(x values, tilts)``, and ``errors``
    default to the mode's scale).

    Position-based: the state computed from the measured pose (errors up to ``e`` in x, y
    and alpha, contacts detected within ``e``), control errors up to ``e`` after each action.
    Perception-based: the state is the SOM's reading of the force sensor; the same control
    errors; it first moves left beyond the uncertainty bound (twice the hole width; the odd
    extra 0.0123 keeps the later slide on the surface from landing exactly on the hole
    corner, a corner-corner pose the simulator's event search does not resolve).

    Columns: ``seed``, ``error``, the start ``x0`` and ``alpha0`` (``y0 = 1``), ``left_of_hole``
    (:func:`left_of_hole`), ``plan``, ``success``, ``actions`` (the perception plan's initial
    move included), ``plan_actions`` (the actions and waits the plan issued, which the cap
    bounds) and ``max_actions``.
    """
    seed = check_seed(seed)
    sc = scale(mode)
    xs, alphas = sc.starts if starts is None else starts
    step = backstep_fraction * q.max_backstep(task)
    seeds = list(range(seed, seed + sc.n_seeds))
    errs = sc.errors if errors is None else errors
    jobs = [(s, task, mode, errs, xs, alphas, step, max_actions) for s in seeds]
    rows = [r for out in map_tasks(_plans_of_seed, jobs, desc="plans", progress=progress)
            for r in out]
    return pd.DataFrame(rows)


def success_within(runs: pd.DataFrame, cap: int | None = None) -> pd.Series:
    """Whether each run of :func:`plan_comparison` or :func:`sequence_search` inserts the peg
    within ``cap`` plan actions (default: the cap it ran with).

    A run is the same up to any cap (the plan's random draws do not depend on it), so a run
    made with a larger cap reaches the goal within ``cap`` exactly when it needed at most
    ``cap`` actions; ``cap`` may not exceed the cap the runs were made with (ValueError).
    """
    made = int(runs["max_actions"].min())
    cap = made if cap is None else cap
    if isinstance(cap, bool) or not isinstance(cap, (int, np.integer)) or not 0 < cap <= made:
        raise ValueError(f"cap must be an integer in [1, {made}] (the runs' own cap), "
                         f"got {cap!r}")
    return runs["success"] & (runs["plan_actions"] <= cap)


def sensitivity(mode: str, seed: int, clearances=CLEARANCES, caps=CAPS,
                backstep_fraction: float = 0.1, progress: bool = True) -> pd.DataFrame:
    """The c4.5 claims' quantities over the choices the text leaves open, one row per
    clearance ratio (``clearances``) and action cap (``caps``).

    For each clearance, :func:`sequence_search` and :func:`plan_comparison` (over the scale's
    ``sensitivity_starts``, the starts left of the hole, and its errors) run once with the
    largest cap; :func:`success_within` gives every smaller cap. A start's random draws depend
    on its place in the grid only, so the row of :data:`TASK`'s clearance and the cap
    :data:`MAX_ACTIONS` holds the same runs as :func:`plan_comparison`'s left starts. Columns:

    * ``clearance (%)``, ``Wh``, ``BackStep bound`` (Eq. 4.4) and ``cap``;
    * the sequence (Fig. 4.36, exact plan from ``x0 = -2``): ``sequence runs inserting (%)``
      over the search's tilts and BackSteps, ``runs of the thesis's form`` (:func:`thesis_form`)
      among them, and, for the :func:`example_run`, its ``example loops``, ``example jams``
      (``[S6,c2,c3]`` states: the tail the thesis does not have beyond one), ``example
      actions`` and whether its sequence is the thesis's (``example is the thesis's``), and
      the ``fewest jams`` of any inserting run;
    * the plans over the starts left of the hole (:func:`left_of_hole`): ``position, no error
      (%)``, ``position, with errors (%)``, ``perception (%)``, ``perception claim`` (every
      perception-based run inserts the peg) and ``perception runs``.
    """
    seed = check_seed(seed)
    caps = sorted(int(c) for c in caps)
    sc = scale(mode)
    rows = []
    for c in tqdm(clearances, desc="Sect. 4.5 sensitivity", disable=not progress):
        task = task_with_clearance(c)
        search = sequence_search(task, max_actions=caps[-1])
        comp = plan_comparison(mode, seed, backstep_fraction, progress=False, task=task,
                               max_actions=caps[-1], starts=sc.sensitivity_starts)
        left = comp[comp.left_of_hole]
        for cap in caps:
            ok = success_within(search, cap)
            ex = example_run(search, cap)
            ok_left = success_within(left, cap)
            per_left = ok_left[left.plan == "perception"]
            rows.append({
                "clearance (%)": round(100 * c, 2), "Wh": task.Wh,
                "BackStep bound": q.max_backstep(task), "cap": cap,
                "sequence runs inserting (%)": 100.0 * float(ok.mean()),
                "runs of the thesis's form": int((ok & search.thesis_form).sum()),
                "example loops": np.nan if ex is None else int(ex.loop_repeats),
                "example jams": np.nan if ex is None else int(ex.jams),
                "example actions": np.nan if ex is None else int(ex.plan_actions),
                "example is the thesis's": bool(ex is not None and ex.thesis_form
                                                and ex.loop_repeats == 6),
                "fewest jams": int(search.jams[ok].min()) if ok.any() else np.nan,
                "position, no error (%)": _share(ok_left, left, "position", "none"),
                "position, with errors (%)": _share(ok_left, left, "position", "some"),
                "perception (%)": _share(ok_left, left, "perception"),
                "perception claim": bool(len(per_left) and per_left.all()),
                "perception runs": int(len(per_left)),
            })
    return pd.DataFrame(rows)


def _share(ok: pd.Series, runs: pd.DataFrame, plan: str, errors: str = "any") -> float:
    """The % of ``plan``'s runs in ``runs`` that ``ok`` marks, over the runs without an error
    (``"none"``), with one (``"some"``) or all (``"any"``); NaN when there are none."""
    m = runs.plan == plan
    if errors == "none":
        m &= runs.error == 0
    elif errors == "some":
        m &= runs.error > 0
    return 100.0 * float(ok[m].mean()) if m.any() else float("nan")


def readings_along(result, sensor, task: q.QualitativeTask = TASK, magnitude: float = 3.5):
    """The noise-free force sensor's readings (fx, fy, m) at each pose of a simulation, every
    reaction at ``magnitude`` kgf (what the plan sensed is :func:`perception_run`'s)."""
    rows = []
    for k, pose in enumerate(result.poses):
        st = q.state(task, pose)
        p = "P0" if st == "[D]" else qs.perception_state(st)  # in the goal: no contact
        n = qs.N_CONTACTS[p]
        w = qs.wrench(sensor, p, pose.alpha, np.full(n, magnitude) if n else None,
                      BL=(pose.x, pose.y))
        rows.append({"step": k, "state": st, "perception": p, "fx": w[0], "fy": w[1],
                     "m": w[2]})
    return pd.DataFrame(rows)


def perception_run(task: q.QualitativeTask, start, sensor, som, *, backstep: float,
                   initial_left: float | None = None, control_error: float = 0.0,
                   max_actions: int = MAX_ACTIONS, min_reaction: float = 2.0,
                   random_state=None):
    """One run of the perception-based plan from ``start`` and what its controller sensed
    (Fig. 4.40).

    Returns ``(result, readings)``: the :func:`simulate` result and one row per observation,
    in order: ``observation``, ``step`` (the index in ``result.poses`` of the pose sensed; a
    wait senses the same pose again), the positional ``state``, the true perception state
    ``true``, the sampled reading ``fx``, ``fy``, ``m`` (each reaction drawn uniformly in
    [``min_reaction``, 5] kgf), the map's ``answer`` (None where the winner unit has no
    label), whether it is ``correct``, and the ``action`` the plan took on it (``"wait"``
    when the answer has no plan node). One generator from ``random_state`` drives the
    readings and the control errors, as in :func:`plan_comparison`; keeping the record
    changes no draw.
    """
    rng = check_random_state(random_state)
    log: list = []
    observe = perception_observer(task, sensor, som, random_state=rng,
                                  min_reaction=min_reaction, log=log)
    result = simulate(task, start, PERCEPTION_PLAN, observe, control_error=control_error,
                      initial_left=initial_left, backstep=backstep, max_actions=max_actions,
                      random_state=rng)
    step = 1 if initial_left else 0
    rows = []
    for k, entry in enumerate(log):
        action = PERCEPTION_PLAN.get(entry["answer"])
        rows.append({"observation": k, "step": step, "state": entry["state"],
                     "true": entry["true"], "fx": entry["fx"], "fy": entry["fy"],
                     "m": entry["m"], "answer": entry["answer"],
                     "correct": entry["answer"] == entry["true"],
                     "action": "wait" if action is None else action.label})
        step += action is not None
    columns = ["observation", "step", "state", "true", "fx", "fy", "m", "answer", "correct",
               "action"]
    return result, pd.DataFrame(rows, columns=columns)
