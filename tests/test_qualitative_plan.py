"""The qualitative plans of Sect. 4.5 executed by the simulator, and the experiments on them
(replica.experiments.ch4_planner)."""

import numpy as np
import pytest

from replica.experiments import ch4_planner as ch45
from replica.tasks import qualitative as q
from replica.tasks.qualitative.plan import (
    LOOP,
    POSITION_PLAN,
    Action,
    SimulationResult,
    execute,
    position_observer,
    simulate,
)

TASK = q.QualitativeTask(1.0, 2.0, 1.1)
STEP = 0.1 * q.max_backstep(TASK)


def test_the_position_plan_inserts_the_peg_with_the_loop_of_sect_4_5_3():
    r = simulate(TASK, q.Pose(-2.0, 1.0, 0.6), backstep=STEP)
    assert r.success
    assert r.states[:3] == ["[S0]", "[S0,c0]", "[S5,c1,c2]"]
    assert r.loop_repeats() >= 2  # ([S5,c1,c2] [S5,c2] [S5,c1]) repeated, angle falling
    assert "[S6,c2,c3]" in r.states and r.states[-1] == "[D]"
    alphas = [p.alpha for p in r.poses]
    assert alphas[-1] < alphas[0]


@pytest.mark.parametrize("alpha", [0.3, 0.6, 1.0])
def test_the_simulator_never_lets_the_peg_penetrate(alpha):
    r = simulate(TASK, q.Pose(-2.0, 1.0, alpha), backstep=STEP)
    assert all(q.is_free(TASK, p) for p in r.poses)
    assert all(s in POSITION_PLAN or s == "[D]" for s in r.states)


def test_the_backstep_bound_is_enforced():
    r = simulate(TASK, q.Pose(-2.0, 1.0, 0.6), backstep=STEP, max_actions=2)
    pose = r.poses[-1]
    assert q.state(TASK, pose) == "[S5,c1,c2]"
    with pytest.raises(ValueError, match="BackStep"):
        execute(TASK, pose, POSITION_PLAN["[S5,c1,c2]"], backstep=q.max_backstep(TASK))


def test_a_blocked_motion_does_not_move():
    r = simulate(TASK, q.Pose(-2.0, 1.0, 0.6), backstep=STEP, max_actions=1)
    pose = r.poses[-1]  # on the surface, [S0,c0]
    new, _, outcome, travel = execute(TASK, pose, Action(q.Motion("y", -1)))
    assert outcome == "blocked" and travel == 0.0 and tuple(new) == tuple(pose)


def test_sensing_errors_make_the_position_plan_fail_on_some_starts():
    starts = [q.Pose(x, 1.0, a) for x in (-2.0, -1.0) for a in (0.4, 0.6, 0.8)]
    exact = [simulate(TASK, s, backstep=STEP, max_actions=60).success for s in starts]
    noisy = [simulate(TASK, s, observe=position_observer(TASK, 0.05, random_state=k),
                      backstep=STEP, max_actions=60).success for k, s in enumerate(starts)]
    assert np.mean(noisy) < np.mean(exact)


# ------------------------------------------------------------ the experiments of Sect. 4.5


def test_clearance_and_task_agree():
    assert ch45.task_with_clearance(ch45.clearance_of(ch45.TASK)).Wh == pytest.approx(1.1)
    assert ch45.clearance_of(ch45.task_with_clearance(0.01)) == pytest.approx(0.01)
    assert ch45.CLEARANCES[0] == 0.01 and ch45.CAPS[0] == ch45.MAX_ACTIONS
    for bad in (0, 1, -0.1, True, "5%"):
        with pytest.raises(ValueError, match="clearance"):
            ch45.task_with_clearance(bad)


def test_left_of_hole_is_region_s0():
    assert ch45.left_of_hole(TASK, -0.56) and not ch45.left_of_hole(TASK, -0.55)
    assert not ch45.left_of_hole(TASK, 0.2)
    for x in np.linspace(-2.5, 1.0, 36):
        assert bool(ch45.left_of_hole(TASK, x)) == (q.region(TASK, q.Pose(x, 1.0, 0.5)) == "S0")


def test_thesis_form():
    head, tail = list(q.SECT_4_5_3_SEQUENCE[:2]), list(q.SECT_4_5_3_SEQUENCE[-5:])
    assert ch45.thesis_form(SimulationResult(states=head + list(LOOP) * 6 + tail))
    assert ch45.thesis_form(SimulationResult(states=head + list(LOOP) + tail))
    assert not ch45.thesis_form(SimulationResult(states=head + tail))  # no loop
    jammed_twice = head + list(LOOP) * 6 + ["[S6,c3]", "[S6,c2,c3]", "[S6,c2]"] + tail
    assert not ch45.thesis_form(SimulationResult(states=jammed_twice))


def test_a_smaller_cap_keeps_the_runs_that_finish_within_it():
    kw = dict(alphas=(0.6, 0.9), fractions=(0.05, 0.2))
    long, short = (ch45.sequence_search(TASK, max_actions=m, **kw) for m in (120, 40))
    assert (ch45.success_within(long, 40) == short.success).all()
    assert (ch45.success_within(long) == long.success).all()
    assert ch45.success_within(long, 40).sum() < long.success.sum()  # the cap matters here
    with pytest.raises(ValueError, match="cap"):
        ch45.success_within(short, 41)
    best = ch45.example_run(long, 40)
    assert best.success and best.plan_actions <= 40
    assert ch45.example_run(long, 1) is None


def test_plans_with_a_longer_cap_repeat_the_shorter_runs():
    long = ch45.plan_comparison("smoke", 0, progress=False, max_actions=100)
    short = ch45.plan_comparison("smoke", 0, progress=False, max_actions=30)
    assert long.left_of_hole.all()  # smoke's starts: x0 = -2 only
    assert (ch45.success_within(long, 30) == short.success).all()
    per = long[long.plan == "perception"]
    assert (per.actions == per.plan_actions + 1).all()  # the move beyond the bound


def test_sensitivity_rows_agree_with_the_runs_they_summarise():
    c = ch45.clearance_of(TASK)
    sens = ch45.sensitivity("smoke", 0, clearances=(0.05, c), caps=(30, 80), progress=False)
    assert len(sens) == 4 and list(sens.cap) == [30, 80, 30, 80]
    assert np.allclose(sens["BackStep bound"], np.sqrt(sens.Wh ** 2 - 1.0))
    for _, g in sens.groupby("clearance (%)"):  # a longer cap never loses a run
        assert g["perception (%)"].is_monotonic_increasing
        assert g["sequence runs inserting (%)"].is_monotonic_increasing
    row = sens[(sens["clearance (%)"] == round(100 * c, 2)) & (sens.cap == 80)].iloc[0]
    comp = ch45.plan_comparison("smoke", 0, progress=False)
    per = comp[(comp.plan == "perception") & comp.left_of_hole]
    assert row["perception (%)"] == pytest.approx(100 * per.success.mean())
    assert row["perception claim"] == bool(per.success.all())
    search = ch45.sequence_search(TASK)
    assert row["sequence runs inserting (%)"] == pytest.approx(100 * search.success.mean())
    assert row["example loops"] == ch45.example_run(search).loop_repeats


def test_perception_run_keeps_the_readings_the_plan_sensed():
    from replica.tasks.qualitative import sensor as qs
    from replica.tasks.qualitative.plan import PERCEPTION_PLAN, perception_observer

    sensor, som = ch45.perception_map(TASK, "smoke", 0)
    kw = dict(backstep=STEP, initial_left=2 * TASK.Wh + 0.0123)
    start = q.Pose(-2.0, 1.0, 0.6)
    r, rd = ch45.perception_run(TASK, start, sensor, som, random_state=3, **kw)
    plain = simulate(TASK, start, PERCEPTION_PLAN,
                     perception_observer(TASK, sensor, som, random_state=3), **kw)
    assert r.states == plain.states  # keeping the record changes no draw
    assert list(rd.observation) == list(range(len(rd))) and len(rd) >= len(r.poses) - 2
    assert rd.step.is_monotonic_increasing and rd.step.iloc[0] == 1
    for _, row in rd.iterrows():  # each reading was taken at the pose of its step
        assert q.state(TASK, r.poses[row.step]) == row.state
        assert row.true == qs.perception_state(row.state)
        assert row.correct == (row.answer == row.true)
    waits = rd[rd.action == "wait"]
    assert (waits.answer.isna()).all()
    moved = rd.action != "wait"
    assert (np.diff(rd.step) == moved.iloc[:-1].astype(int).to_numpy()).all()
    # sampled readings: the same state reads differently from one observation to the next
    p3 = rd[rd.true == "P3"]
    assert len(p3) > 2 and p3.fx.std() > 0.1
    noise_free = ch45.readings_along(r, sensor)
    assert not np.allclose(p3.fx.to_numpy(), noise_free.fx.iloc[p3.step].to_numpy())
