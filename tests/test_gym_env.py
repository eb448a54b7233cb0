"""The chapter 5 cell as a gymnasium environment: spaces, seeding, the checkers, vector
environments, rendering, Stable-Baselines3 and the README's example."""

import math
import re
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.wrappers import FlattenObservation

import replica
from replica.tasks.zebra import Cell, PegInHoleEnv, Scene
from replica.tasks.zebra import render as zrender

README = Path(__file__).resolve().parents[1] / "README.md"
IDS = {peg: env_id for peg, (env_id, _) in replica.GYM_IDS.items()}
KEYS = {"force": (3,), "torque": (3,), "location": (3,), "contact": (), "time": ()}


def _rendering() -> tuple[bool, str]:
    return zrender.available()


# ---------------------------------------------------------------------------- spaces
@pytest.mark.parametrize("peg, n_actions, timeout",
                         [("cylinder", 8, 20.0), ("square", 10, 30.0), ("triangle", 10, 30.0)])
def test_registered_ids_build_the_thesis_cells(peg, n_actions, timeout):
    env = gymnasium.make(IDS[peg], seed=3)
    u = env.unwrapped
    assert isinstance(u, PegInHoleEnv) and isinstance(u, gymnasium.Env)
    assert u.scene.peg == peg and u.timeout == timeout
    assert env.spec.max_episode_steps is None
    assert env.action_space == gymnasium.spaces.Discrete(n_actions) and u.n_actions == n_actions
    space = env.observation_space
    assert isinstance(space, gymnasium.spaces.Dict) and set(space.spaces) == set(KEYS)
    for key, shape in KEYS.items():
        box = space[key]
        assert box.shape == shape and box.dtype == np.float64
        assert np.all(np.isfinite(box.low)) and np.all(np.isfinite(box.high))
    assert space["time"].high == pytest.approx(timeout + 507 / 140)
    c = u.control       # the exploration area's border plus one step
    np.testing.assert_allclose(space["location"].high,
                               [c.explore_half_width + c.step_length] * 2
                               + [c.explore_half_angle_deg + c.step_angle_deg])
    # the sensor's 10-bit span (1023 LSBs of 15 g, or 15 g at 1 cm) times the filter's l1 gain
    np.testing.assert_allclose(space["force"].high, 1.09153 * 1023 * 0.015 * 9.80665, rtol=1e-5)
    np.testing.assert_allclose(space["torque"].high, space["force"].high / 100)
    obs, info = env.reset(seed=0)
    assert obs in space and set(obs) == set(KEYS)
    assert all(isinstance(v, np.ndarray) and v.shape == KEYS[k] for k, v in obs.items())
    env.close()


def test_make_passes_keywords_and_the_constructor_checks_them():
    env = gymnasium.make(IDS["square"], seed=5, timeout=2.5, max_offset=0.001,
                         action_frame="base")
    u = env.unwrapped
    assert (u.timeout, u.max_offset, u.action_frame, u.max_yaw_deg) == (2.5, 0.001, "base", 8.5)
    assert u.observation_space["time"].high == pytest.approx(2.5 + 507 / 140)
    _, info = env.reset()
    assert np.hypot(*info["start_offset"]) <= 0.001
    with pytest.raises(ValueError, match="scene or peg"):
        PegInHoleEnv(Scene(), peg="square")
    with pytest.raises(ValueError, match="render_mode"):
        PegInHoleEnv(render_mode="human")
    with pytest.raises(ValueError, match="render_view"):
        PegInHoleEnv(render_view="top")
    with pytest.raises(ValueError, match="render_width"):
        PegInHoleEnv(render_width=5000)
    with pytest.raises(TypeError, match="seed"):
        PegInHoleEnv(seed=1.5)
    with pytest.raises(ValueError, match="seed"):
        u.reset(seed=-1)
    with pytest.raises(TypeError, match="seed"):
        u.reset(seed=True)
    with pytest.raises(TypeError, match="seed"):
        u.reset(seed=np.random.default_rng(0))
    u.reset(seed=np.int64(5))      # numpy integers are seeds too
    assert u.np_random_seed == 5


def test_import_replica_registers_the_ids_without_loading_mujoco():
    code = ("import sys, gymnasium, replica; "
            f"assert all(i in gymnasium.registry for i in {sorted(IDS.values())!r}); "
            "assert 'mujoco' not in sys.modules and 'replica.tasks.zebra' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


# ---------------------------------------------------------------------------- seeding
#: start offsets (m) and yaw errors (degrees) of the square for reset(seed=0..4)
KNOWN_STARTS = [
    ((0.0015068766526464645, 0.00039674069312816736), -8.219030196015005),
    ((0.0018047788125493541, 0.002301509657747792), 7.627040601333146),
    ((0.000643611958837036, -0.0015073765080991092), -6.937428983703352),
    ((0.0004622361404435001, -0.001384786015900216), 1.3967546130942523),
    ((0.0021213616689397404, -0.00031901825164472097), -7.1257875937747635),
]


def _draw_start(rng, max_offset, max_yaw):
    r = max_offset * math.sqrt(rng.random())
    a = 2 * math.pi * rng.random()
    yaw = rng.uniform(-max_yaw, max_yaw) if max_yaw else 0.0
    return np.array([r * math.cos(a), r * math.sin(a)]), yaw


def _first_obs_by_hand(peg, sensor_seed, offset, yaw, cell_seed=0):
    cell = Cell(Scene(peg=peg), seed=cell_seed)
    if sensor_seed is not None:
        cell.sensor.reseed(sensor_seed)
    cell.reset(offset=offset, yaw_error_deg=yaw)
    if not cell.approach():
        cell.sense()
    return cell.signal.copy(), cell.location, float(cell.contact), cell.time


@pytest.mark.parametrize("peg", ["cylinder", "square"])
def test_seeded_reset_draws_from_default_rng_in_the_documented_order(peg):
    """reset(seed=s): numpy.random.default_rng(s) seeds the sensor (integers(2**63)), then
    gives the offset's radius and angle and, for the square, the yaw error; the first
    observation is the cell's after the guarded move and one sensing phase."""
    env = PegInHoleEnv(Scene(peg=peg), timeout=3.0)
    for s in range(5):
        obs, info = env.reset(seed=s)
        rng = np.random.default_rng(s)
        sensor_seed = rng.integers(2**63)
        offset, yaw = _draw_start(rng, 0.003, env.max_yaw_deg)
        known_offset, known_yaw = KNOWN_STARTS[s]
        np.testing.assert_array_equal(info["start_offset"], offset)
        np.testing.assert_allclose(offset, known_offset, rtol=1e-12)
        assert info["start_yaw_deg"] == yaw
        assert yaw == (pytest.approx(known_yaw, rel=1e-12) if peg == "square" else 0.0)
        w, loc, contact, t = _first_obs_by_hand(peg, sensor_seed, offset, yaw)
        np.testing.assert_array_equal(obs["force"], w[:3])
        np.testing.assert_array_equal(obs["torque"], w[3:])
        np.testing.assert_array_equal(obs["location"], loc)
        assert obs["contact"] == contact and obs["time"] == t and not info["success"]


def test_constructor_seed_gives_the_first_unseeded_trials():
    """Without a seed in reset, the start draws continue default_rng(seed) of the
    constructor and the sensor's noise continues ForceSensor(random_state=seed)'s."""
    env = PegInHoleEnv(Scene(peg="square"), timeout=3.0, seed=7)
    rng = np.random.default_rng(7)
    for _ in range(2):
        obs, info = env.reset()
        offset, yaw = _draw_start(rng, 0.003, 8.5)
        np.testing.assert_array_equal(info["start_offset"], offset)
        assert info["start_yaw_deg"] == yaw
    first = PegInHoleEnv(Scene(peg="square"), timeout=3.0, seed=7).reset()[0]
    offset, yaw = _draw_start(np.random.default_rng(7), 0.003, 8.5)
    w, *_ = _first_obs_by_hand("square", None, offset, yaw, cell_seed=7)
    np.testing.assert_array_equal(first["torque"], w[3:])
    assert env.np_random_seed == 7


def test_info_and_observations_never_share_arrays():
    env = PegInHoleEnv(Scene(), timeout=3.0)
    obs0, info0 = env.reset(seed=2)
    obs1, _, _, _, info1 = env.step(0)
    assert info0["start_offset"] is not info1["start_offset"]
    info0["start_offset"][:] = 1.0
    obs0["location"][:] = 1.0
    np.testing.assert_array_equal(info1["start_offset"], env.start_offset)
    assert np.all(env.start_offset != 1.0) and np.all(obs1["location"] != 1.0)


def test_step_after_an_insertion_in_reset_reports_the_end():
    env = PegInHoleEnv(Scene(), timeout=3.0)
    obs0, info = env.reset(options={"offset": (0.0, 0.0)})
    assert info["success"]
    with pytest.raises(ValueError, match="action"):
        env.step(8)
    obs, reward, terminated, truncated, info = env.step(np.int64(2))
    assert (reward, terminated, truncated, info["steps"], info["success"]) == (0.0, True, False,
                                                                                0, True)
    assert obs["time"] == obs0["time"]          # nothing moved
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)


def test_border_pushing_stays_inside_the_observation_space():
    """Pushing into a corner of the exploration area and turning past the rotation limit:
    the steps stop at the border, and the observations stay inside their bounds."""
    env = PegInHoleEnv(Scene(peg="square"), timeout=60.0)
    env.reset(seed=1, options={"offset": (0.002, 0.002), "yaw_error_deg": 5.0})
    lim = env.control.explore_half_width
    for k in range(22):
        obs, _, terminated, truncated, _ = env.step(8 if k % 2 else 1)
        assert obs in env.observation_space, obs
        assert not (terminated or truncated)
    assert np.all(np.abs(obs["location"]) >= [lim - 1e-4, lim - 1e-4, 13.9])


# ---------------------------------------------------------------------------- checkers
@pytest.mark.parametrize("peg", list(IDS))
def test_gymnasium_check_env_passes_without_warnings(peg):
    env = gymnasium.make(IDS[peg], seed=0, timeout=4.0)
    ok, _ = _rendering()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=not ok)
    env.close()


def test_gymnasium_check_env_on_the_wrapped_env_only_notes_the_wrappers():
    env = gymnasium.make(IDS["cylinder"], seed=0, timeout=4.0)
    ok, _ = _rendering()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=not ok)
    messages = [str(w.message) for w in caught]
    assert len(messages) == 1 and "different from the unwrapped" in messages[0], messages


@pytest.mark.parametrize("peg", list(IDS))
def test_sync_and_async_vector_envs_step_two_copies_alike(peg):
    """Two copies, timeout 2 s: the first step truncates both trials, the second resets them
    (gymnasium's next-step autoreset), the third steps again; the subprocesses of the
    asynchronous version give the same numbers."""
    runs = []
    for cls in (gymnasium.vector.SyncVectorEnv, gymnasium.vector.AsyncVectorEnv):
        envs = cls([lambda: gymnasium.make(IDS[peg], timeout=2.0)] * 2)
        obs, _ = envs.reset(seed=[10, 11])
        trace = [obs]
        flags = []
        for _ in range(3):
            obs, reward, terminated, truncated, _ = envs.step(np.array([1, 6]))
            assert obs in envs.observation_space
            trace.append(obs)
            flags.append((reward.tolist(), terminated.tolist(), truncated.tolist()))
        envs.close()
        assert flags[0] == ([-1.0, -1.0], [False, False], [True, True])
        assert flags[1] == ([0.0, 0.0], [False, False], [False, False])
        assert not np.array_equal(trace[0]["torque"][0], trace[0]["torque"][1])
        runs.append((trace, flags))
    for a, b in zip(runs[0][0], runs[1][0], strict=True):
        for key in KEYS:
            np.testing.assert_array_equal(a[key], b[key])
    assert runs[0][1] == runs[1][1]


# ---------------------------------------------------------------------------- rendering
def test_render_gives_rgb_frames_and_close_releases_the_renderer():
    env = gymnasium.make(IDS["cylinder"], timeout=3.0)
    env.reset(seed=0)
    assert env.render() is None                 # render_mode None
    assert env.metadata["render_fps"] == pytest.approx(140 / 170)
    ok, why = _rendering()
    if not ok:
        pytest.skip(f"no offscreen rendering here: {why}")
    env = gymnasium.make(IDS["square"], timeout=3.0, render_mode="rgb_array", render_width=160,
                         render_height=120)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8 and frame.std() > 0
    u = env.unwrapped
    renderer = u._renderer
    env.step(0)
    assert env.render().shape == (120, 160, 3) and u._renderer is renderer
    with pytest.raises(ValueError, match="renderer"):
        zrender.render(u.cell.model, u.cell.data, "gripper", 200, 120, renderer=renderer)
    env.close()
    assert u._renderer is None
    env.close()                                 # closing twice is harmless


# ---------------------------------------------------------------------------- Stable-Baselines3
@pytest.mark.parametrize("peg", list(IDS))
def test_stable_baselines3_check_env_passes_on_the_flattened_env(peg):
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker",
                                      reason="stable_baselines3 is not installed (extra [rl])")
    env = FlattenObservation(gymnasium.make(IDS[peg], seed=0, timeout=3.0))
    assert env.observation_space.shape == (11,)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(env)


def test_dqn_trains_on_the_cylinder():
    sb3 = pytest.importorskip("stable_baselines3",
                              reason="stable_baselines3 is not installed (extra [rl])")
    env = FlattenObservation(gymnasium.make(IDS["cylinder"], seed=0, timeout=8.0))
    model = sb3.DQN("MlpPolicy", env, learning_starts=40, buffer_size=500, batch_size=32,
                    train_freq=4, seed=0, device="cpu")
    before = [p.detach().clone() for p in model.q_net.parameters()]
    model.learn(total_timesteps=120)
    assert model.num_timesteps == 120 and model.replay_buffer.size() == 120
    # the Q-network learnt: the gradient steps after the first 40 transitions changed it
    assert any(not np.array_equal(b.numpy(), p.detach().numpy())
               for b, p in zip(before, model.q_net.parameters(), strict=True))
    stored = model.replay_buffer.observations[:120, 0]
    assert all(o in env.observation_space for o in stored)
    assert set(np.unique(model.replay_buffer.rewards[:120])) <= {-1.0, 0.0}
    obs, _ = env.reset(seed=123)
    for _ in range(3):
        action, _ = model.predict(obs, deterministic=True)
        assert env.action_space.contains(action)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            obs, _ = env.reset()


# ---------------------------------------------------------------------------- README
def _readme_examples(heading: str) -> list[str]:
    """The ``python`` code blocks under the README section ``heading`` (as
    ``tests/test_readme_examples.py`` reads the first one)."""
    text = README.read_text()
    start = text.index(f"## {heading}\n")
    end = text.find("\n## ", start + 1)
    return re.findall(r"```python\n(.*?)```", text[start:end if end >= 0 else None], re.S)


def test_readme_gymnasium_example_runs():
    examples = _readme_examples("With Gymnasium")
    assert len(examples) == 2
    namespace: dict = {}
    exec(compile(examples[0], "README.md", "exec"), namespace)
    assert namespace["obs"] in namespace["env"].observation_space


def test_readme_stable_baselines3_example_runs():
    pytest.importorskip("stable_baselines3",
                        reason="stable_baselines3 is not installed (extra [rl])")
    namespace: dict = {}
    exec(compile(_readme_examples("With Gymnasium")[1], "README.md", "exec"), namespace)
    assert namespace["model"].num_timesteps == 20
