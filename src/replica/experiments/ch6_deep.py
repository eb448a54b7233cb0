"""Deep RL on the simulated cell (beyond the thesis, :mod:`replica.experiments.ch6`):
Stable-Baselines3's DQN and PPO with their documented defaults, observing the filtered wrench
and the location, on the starts of chapter 5's learning runs. Needs the ``[rl]`` extra."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pandas as pd

from replica.agent import LOG_COLUMNS, trial_streams

__all__ = ["deep_rl_available", "OBS_UNITS", "DeepRLObservation", "deep_run"]


def deep_rl_available() -> bool:
    """Whether Stable-Baselines3 (the ``[rl]`` extra) can be imported."""
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        return False
    return True


#: the units of the deep learners' inputs: force in N, torque in 0.01 N m, location in mm and
#: degrees, so that each input's typical size is of order one (an MLP's default initialisation
#: expects that; in SI units the torques would be about 0.01)
OBS_UNITS = np.array([1.0, 1.0, 1.0, 0.01, 0.01, 0.01, 1e-3, 1e-3, 1.0])


class DeepRLObservation(gymnasium.Wrapper):
    """A gymnasium wrapper for the deep learners: the observation is the filtered wrench and
    the location, ``(Fx, Fy, Fz, Mx, My, Mz, dx, dy, dyaw)`` in :data:`OBS_UNITS`; each reset
    starts the next trial of a run on the same starts as chapter 5's (the seed SB3 passes is
    not used), and each finished trial is a row of :attr:`rows` (the columns of
    :data:`replica.agent.LOG_COLUMNS`, temperature NaN)."""

    def __init__(self, env, seed_key):
        super().__init__(env)
        bound = np.concatenate([env.unwrapped.wrench_bound,
                                env.observation_space["location"].high]) / OBS_UNITS
        self.observation_space = gymnasium.spaces.Box(-bound, bound, dtype=np.float64)
        self.seed_key = seed_key
        self.rows: list = []
        self._trial = 0

    def _flat(self, obs):
        v = np.concatenate([obs["force"], obs["torque"], obs["location"]])
        return np.clip(v / OBS_UNITS, self.observation_space.low, self.observation_space.high)

    def reset(self, *, seed=None, options=None):
        env_seed, _ = trial_streams(self.seed_key, self._trial)
        obs, info = self.env.reset(seed=env_seed, options=options)
        return self._flat(obs), info

    def step(self, action):
        obs, r, term, trunc, info = self.env.step(int(action))
        if term or trunc:
            self.rows.append((self._trial, float(info["start_offset"][0]),
                              float(info["start_offset"][1]), float(info["start_yaw_deg"]),
                              int(info["steps"]), float(info["time"]), bool(info["success"]),
                              int(info["false_alarms"]), math.nan))
            self._trial += 1
        return self._flat(obs), r, term, trunc, info


def deep_run(algorithm: str, env, n: int, seed_key, seed: int) -> pd.DataFrame:
    """``n`` trials of SB3's ``DQN`` or ``PPO`` (``algorithm`` ``"dqn"`` or ``"ppo"``; the
    documented defaults, MlpPolicy, one CPU thread, ``seed`` for the library) learning in
    ``env`` (a :class:`replica.tasks.zebra.PegInHoleEnv` with its timeout), trial ``k`` starting
    from the reset seed of :func:`replica.agent.trial_streams` of ``(seed_key, k)``; the trial
    log (the columns of :data:`replica.agent.LOG_COLUMNS`, temperature NaN)."""
    if algorithm not in ("dqn", "ppo"):
        raise ValueError(f"algorithm must be 'dqn' or 'ppo', got {algorithm!r}")
    if not deep_rl_available():
        raise ImportError("the deep RL conditions need Stable-Baselines3 and torch: pip "
                          "install -e '.[rl]'")
    import torch
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.callbacks import StopTrainingOnMaxEpisodes

    torch.set_num_threads(1)
    timeout = env.timeout
    env = DeepRLObservation(env, seed_key)
    steps_per_s = env.unwrapped.metadata["render_fps"]     # one frame per step
    # an upper bound of the steps of n trials: DQN's exploration schedule is a fraction of it
    budget = int(n * (math.ceil(timeout * steps_per_s) + 2))
    algo = {"dqn": DQN, "ppo": PPO}[algorithm]
    model = algo("MlpPolicy", env, seed=int(seed), device="cpu", verbose=0)
    model.learn(total_timesteps=budget, callback=StopTrainingOnMaxEpisodes(n, verbose=0))
    rows = env.rows[:n]
    if len(rows) < n:
        raise RuntimeError(f"{algorithm} ran {len(rows)} trials of {n} within its step budget")
    return pd.DataFrame(rows, columns=list(LOG_COLUMNS))
