"""The learning architecture of Fig. 5.3 (replica.agent) and its trial runner."""

import math

import numpy as np
import pandas as pd
import pytest

from replica.agent import (
    LOG_COLUMNS,
    FixedPolicy,
    LearningPolicy,
    LocationRegions,
    Perception,
    QLearner,
    RandomPolicy,
    SOMFeatures,
    perception_for,
    run_trials,
    towards_hole,
    trial_streams,
)
from replica.learning.qlearning import temperatures
from replica.learning.som import SOM


def _som(dim=3, seed=0):
    cb = np.random.default_rng(seed).normal(size=(24, dim))
    return SOM(6, 4, topology="hexa").set_codebook(cb)


# ---------------------------------------------------------------------------- states
@pytest.mark.parametrize("peg, n_states", [("cylinder", 216), ("square", 648),
                                           ("triangle", 648)])
def test_state_index_is_a_bijection(peg, n_states):
    p = perception_for(_som(), peg)
    assert p.n_states == n_states
    units, regions = np.meshgrid(np.arange(24), np.arange(p.regions.n_regions), indexing="ij")
    states = p.index(units.ravel(), regions.ravel())
    assert sorted(states) == list(range(n_states))
    u, r = p.decode(states)
    assert np.array_equal(u, units.ravel()) and np.array_equal(r, regions.ravel())


def test_location_regions_follow_the_thesis_thresholds():
    reg = LocationRegions(n_angle_segments=3)
    assert reg.n_regions == 27
    mm = 1e-3
    assert reg([-2.5 * mm, -2.5 * mm, -10.0]) == 0
    assert reg([0.0, 0.0, 0.0]) == 9 + 4           # centre cell, middle angle segment
    assert reg([2.1 * mm, 0.0, 0.0]) == 9 + 5
    assert reg([0.0, 2.1 * mm, 13.0]) == 18 + 7
    # every region is reached
    xs = np.array([-3, 0, 3]) * mm
    hit = {reg([x, y, a]) for x in xs for y in xs for a in (-10, 0, 10)}
    assert hit == set(range(27))
    # a frame turned 90 degrees: base +x is the frame's -y
    turned = LocationRegions(frame_yaw_deg=90.0)
    assert turned([2.1 * mm, 0, 0]) == LocationRegions()([0, -2.1 * mm, 0])


def test_som_features_pick_the_nearest_unit():
    som = _som()
    f = SOMFeatures(som)
    x = som.codebook_[7] + 1e-4
    assert f(x) == 7 == som.winners(x[None])[0]


def test_perception_of_an_observation():
    som = _som()
    p = perception_for(som, "cylinder")
    obs = {"torque": som.codebook_[5], "location": np.array([0.0, 0.0, 0.0])}
    assert p(obs) == 5 * 9 + 4


# ---------------------------------------------------------------------------- learning
def test_q_update_matches_hand_computation():
    q = QLearner(4, 3)   # alpha0 0.5, tau 300, gamma 1 (chapter 3's values)
    q.Q_[2] = [-3.0, -1.5, -2.0]
    # first update of (0, 1): alpha = 0.5 * 300 / 301; target = -1 + max Q(2) = -2.5
    alpha = 0.5 * 300 / 301
    assert q.update(0, 1, -1.0, 2, terminal=False) == pytest.approx(alpha * -2.5)
    # second update of the pair, terminal: target = -1, no bootstrap
    q0 = q.Q_[0, 1]
    alpha2 = 0.5 * 300 / 302
    assert q.update(0, 1, -1.0, None, terminal=True) == pytest.approx(q0 + alpha2 * (-1 - q0))
    assert q.N_[0, 1] == 2
    with pytest.raises(ValueError, match="next_state"):
        q.update(0, 0, -1.0, None, terminal=False)


def test_boltzmann_choice_matches_hand_computation():
    q = QLearner(2, 3, t_max=75.0)
    q.Q_[1] = [-1.0, -2.0, -4.0]
    t = 2.0
    w = np.exp(np.array([-1.0, -2.0, -4.0]) / t)
    assert np.allclose(q.probabilities(1, t), w / w.sum())
    # one uniform number u picks the first action whose cumulative probability passes u
    cum = np.cumsum(w / w.sum())

    class U:
        def __init__(self, u):
            self.u = u

        def random(self):
            return self.u

    assert q.choose(1, U(cum[0] - 1e-9), t) == 0
    assert q.choose(1, U(cum[0] + 1e-9), t) == 1
    assert q.choose(1, U(0.999999), t) == 2


def test_temperature_schedule_is_eq_3_18():
    q = QLearner(1, 8)
    assert q.temperature(0) == 75.0
    assert np.allclose([q.temperature(k) for k in range(50)], temperatures(75.0, 0.5, 0.992, 50))
    assert q.temperature(1) == pytest.approx(0.5 + 0.992 * (75 - 0.5))


def test_learning_policy_counts_trials_only_when_learning():
    q = QLearner(3, 2)
    off = LearningPolicy(q, learn=False)
    off.observe(0, 1, -1.0, 1, False)
    off.end_trial()
    assert q.N_.sum() == 0 and q.trials_ == 0
    on = LearningPolicy(q)
    on.observe(0, 1, -1.0, 1, False)
    on.end_trial()
    assert q.N_.sum() == 1 and q.trials_ == 1


def test_trial_streams_depend_only_on_seed_and_trial():
    s1, r1 = trial_streams([3, 7], 5)
    s2, r2 = trial_streams([3, 7], 5)
    assert s1 == s2 and r1.random() == r2.random()
    assert trial_streams([3, 7], 6)[0] != s1


# ---------------------------------------------------------------------------- bad configuration
def test_bad_configuration_fails_clearly():
    with pytest.raises(ValueError, match=r"3 torques.*\(24, 6\)"):
        SOMFeatures(_som(dim=6))
    with pytest.raises(ValueError, match="no codebook"):
        SOMFeatures(SOM(6, 4))
    with pytest.raises(ValueError, match="unknown peg"):
        perception_for(_som(), "hexagon")
    with pytest.raises(ValueError, match="n_states"):
        QLearner(0, 8)
    with pytest.raises(ValueError, match="beta"):
        QLearner(10, 8, beta=1.5)
    with pytest.raises(ValueError, match="thresholds"):
        LocationRegions(thresholds=(0.002, -0.002))
    with pytest.raises(TypeError, match="features"):
        Perception(object(), LocationRegions())
    from replica.tasks.zebra import PegInHoleEnv, Scene
    with pytest.raises(ValueError, match="unknown peg"):
        Scene(peg="hexagon")
    with pytest.raises(ValueError, match="timeout"):
        PegInHoleEnv(Scene(), timeout=-1.0)
    env = PegInHoleEnv(Scene(), timeout=1.0)
    with pytest.raises(ValueError, match="n_trials"):
        run_trials(env, None, RandomPolicy(8), 0, progress=False)


# ---------------------------------------------------------------------------- in the simulator
@pytest.fixture(scope="module")
def cylinder_env():
    from replica.tasks.zebra import PegInHoleEnv, Scene
    return PegInHoleEnv(Scene(peg="cylinder"), timeout=12.0, action_frame="base")


def test_towards_the_hole_inserts_the_cylinder_from_2mm(cylinder_env):
    env = cylinder_env
    obs, info = env.reset(seed=1, options={"offset": (0.002, 0.0)})
    assert not info["success"]
    policy = FixedPolicy(towards_hole)
    rng = np.random.default_rng(0)
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.act(None, obs, env, rng))
        done = terminated or truncated
    assert info["success"], info
    assert info["steps"] <= 6


class _Interrupt(Exception):
    pass


class _Breaking(LearningPolicy):
    """Learns, and raises at the start of trial ``at`` (an interrupted run)."""

    def __init__(self, learner, at):
        super().__init__(learner)
        self.at = at

    def act(self, state, obs, env, rng):
        if self.learner.trials_ == self.at:
            raise _Interrupt
        return super().act(state, obs, env, rng)


def test_resume_after_interrupt_gives_the_same_log(tmp_path):
    from replica.tasks.zebra import PegInHoleEnv, Scene
    env = PegInHoleEnv(Scene(peg="cylinder"), timeout=2.5)
    p = perception_for(_som(), "cylinder")
    # a SOM whose units span the torques seen, so that states vary
    args = dict(seed=11, checkpoint_every=2, progress=False)
    ref_q = QLearner(p.n_states, 8)
    ref = run_trials(env, p, LearningPolicy(ref_q), 5, **args)
    assert list(ref.columns) == list(LOG_COLUMNS) and len(ref) == 5
    assert ref.trial.tolist() == list(range(5))

    q = QLearner(p.n_states, 8)
    with pytest.raises(_Interrupt):
        run_trials(env, p, _Breaking(q, at=3), 5, checkpoint_dir=tmp_path, **args)
    assert (tmp_path / "LATEST").read_text().strip() == "ckpt-2"  # the one before trial 3
    assert len(pd.read_csv(tmp_path / "ckpt-2" / "log.csv")) == 2
    q2 = QLearner(p.n_states, 8)
    resumed = run_trials(env, p, LearningPolicy(q2), 5, checkpoint_dir=tmp_path, **args)
    pd.testing.assert_frame_equal(resumed, ref)
    assert np.array_equal(q2.Q_, ref_q.Q_) and np.array_equal(q2.N_, ref_q.N_)
    assert q2.trials_ == ref_q.trials_ == 5
    # a finished run returns its log at once; another run's checkpoint is refused
    again = run_trials(env, p, LearningPolicy(QLearner(p.n_states, 8)), 5,
                       checkpoint_dir=tmp_path, **args)
    pd.testing.assert_frame_equal(again, ref)
    with pytest.raises(ValueError, match="another run"):
        run_trials(env, p, LearningPolicy(QLearner(p.n_states, 8)), 5, checkpoint_dir=tmp_path,
                   seed=12, checkpoint_every=2, progress=False)


def test_random_policy_needs_no_perception(cylinder_env):
    log = run_trials(cylinder_env, None, RandomPolicy(8), 1, seed=3, progress=False)
    assert len(log) == 1 and math.isinf(log.temperature[0])


# ---------------------------------------------------------------------------- checkpoints
class _ToyEnv:
    """A deterministic stand-in for the cell: 4 states, 3 actions; the goal action of a
    state is ``(state + seed) % 3``; the trial ends on the goal action or after 6 steps."""

    n_actions = 3
    timeout = 6.0
    action_frame = "base"

    class scene:
        @staticmethod
        def as_dict():
            return {"peg": "toy"}

    def reset(self, seed=None, options=None):
        rng = np.random.default_rng(seed)
        self.state, self.shift, self.steps = int(rng.integers(4)), int(rng.integers(3)), 0
        return {"s": self.state}, self._info(False)

    def _info(self, success):
        return {"success": success, "start_offset": np.zeros(2), "start_yaw_deg": 0.0,
                "steps": self.steps, "time": float(self.steps), "false_alarms": 0}

    def step(self, action):
        self.steps += 1
        success = action == (self.state + self.shift) % 3
        self.state = (self.state + 1) % 4
        return ({"s": self.state}, -1.0, success, (not success) and self.steps >= 6,
                self._info(success))


class _ToyPerception:
    n_states = 4

    def __call__(self, obs):
        return obs["s"]


class _Crash(Exception):
    pass


def _toy_run(folder, **kw):
    q = QLearner(4, 3)
    log = run_trials(_ToyEnv(), _ToyPerception(), LearningPolicy(q), 9, seed=5,
                     checkpoint_every=2, checkpoint_dir=folder, progress=False, **kw)
    return log, q


def _crash_at(monkeypatch, k):
    """Make the k-th file operation of a checkpoint save raise (a kill between writes)."""
    import os
    import shutil
    from pathlib import Path

    import replica.agent.runner as agent_mod
    count = [0]

    def wrap(fn):
        def inner(*args, **kwargs):
            count[0] += 1
            if count[0] == k:
                raise _Crash(f"killed before file operation {k}")
            return fn(*args, **kwargs)
        return inner

    monkeypatch.setattr(agent_mod.np, "savez", wrap(np.savez))
    monkeypatch.setattr(pd.DataFrame, "to_csv", wrap(pd.DataFrame.to_csv))
    monkeypatch.setattr(Path, "write_text", wrap(Path.write_text))
    monkeypatch.setattr(os, "replace", wrap(os.replace))
    monkeypatch.setattr(shutil, "rmtree", wrap(shutil.rmtree))
    return count


def test_a_kill_between_any_two_checkpoint_writes_resumes_to_the_same_result(tmp_path,
                                                                             monkeypatch):
    ref, ref_q = _toy_run(None)
    with monkeypatch.context() as m:
        n_ops = _crash_at(m, 0)  # count only
        _toy_run(tmp_path / "count")
    assert n_ops[0] >= 5 * 5  # 5 saves of at least 5 file operations each
    for k in range(1, n_ops[0] + 1):
        folder = tmp_path / f"k{k}"
        with monkeypatch.context() as m:
            _crash_at(m, k)
            with pytest.raises(_Crash):
                _toy_run(folder)
        log, q = _toy_run(folder)
        pd.testing.assert_frame_equal(log, ref)
        assert np.array_equal(q.Q_, ref_q.Q_) and q.trials_ == ref_q.trials_ == 9


def test_a_run_copied_mid_way_resumes_in_the_copy_to_the_same_result(tmp_path, monkeypatch):
    from replica.experiments import cache

    ref, ref_q = _toy_run(None)
    here, there = tmp_path / "here" / "run", tmp_path / "there"
    with monkeypatch.context() as m:
        _crash_at(m, 18)  # during the 3rd save: ckpt-4 is the latest whole one
        with pytest.raises(_Crash):
            _toy_run(here)
    report = cache.copy(here.parent, there)
    assert report["copied"] == [str(there / "run" / "ckpt-4")] and not report["damaged"]
    assert sorted(p.name for p in (there / "run").iterdir()) == ["LATEST", "ckpt-4"]
    log, q = _toy_run(there / "run")
    pd.testing.assert_frame_equal(log, ref)
    assert np.array_equal(q.Q_, ref_q.Q_) and q.trials_ == ref_q.trials_ == 9
    # the older checkpoint is not copied over the finished run
    report = cache.copy(here.parent, there)
    assert report["kept"] == [str(there / "run" / "ckpt-9")] and not report["copied"]
    pd.testing.assert_frame_equal(_toy_run(there / "run")[0], ref)


def test_a_resume_with_other_settings_is_refused(tmp_path):
    _toy_run(tmp_path)
    q = QLearner(4, 3, t_max=50.0)
    with pytest.raises(ValueError, match=r"policy_settings.learner.t_max: checkpoint 75.0, "
                                         r"this run 50.0"):
        run_trials(_ToyEnv(), _ToyPerception(), LearningPolicy(q), 9, seed=5,
                   checkpoint_every=2, checkpoint_dir=tmp_path, progress=False)
    with pytest.raises(ValueError, match="timeout_terminal: checkpoint False, this run True"):
        _toy_run(tmp_path, timeout_terminal=True)


def test_som_features_key_the_checkpoint():
    a = SOMFeatures(_som())
    b = SOMFeatures(_som(), scale=[2.0, 2.0, 2.0])
    assert a.settings() == SOMFeatures(_som()).settings()
    assert a.settings()["sha256"] != b.settings()["sha256"]


@pytest.mark.parametrize(("damage", "message"), [
    ("policy.npz", "checkpoint file .*policy.npz is damaged"),
    ("log.csv", "checkpoint file .*log.csv is damaged"),
    ("manifest.json", "checkpoint manifest .*manifest.json is damaged"),
    ("LATEST", "names 'garbage', which is not a complete checkpoint"),
])
def test_damaged_checkpoint_files_name_the_file(tmp_path, damage, message):
    _toy_run(tmp_path)
    target = tmp_path / "LATEST" if damage == "LATEST" else tmp_path / "ckpt-9" / damage
    target.write_text("garbage")
    with pytest.raises(ValueError, match=message):
        _toy_run(tmp_path)
