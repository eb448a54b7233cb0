"""Speed of the simulated cell: simulated seconds per wall second, per peg, on one core.

For each peg, random sense-act-pause cycles from random starts within 3 mm (the chapter 5 trial
loop with a random policy, trials of up to 20 s), then the same number of bare ``mj_step``
calls on the same model, from a contact state, for the ratio of the whole loop to the physics
alone. The share of the loop spent outside MuJoCo is measured directly, from MuJoCo's own timer
of ``mj_step`` (``mjData.timer``) over the loop's steps. The sensing phase's rest skip
(``ControlParams.rest_skip``) is timed on and off. Nothing is asserted.

    nox -s bench             # or: python benchmarks/bench_zebra.py [trials]
"""

import sys
import time

import mujoco
import numpy as np

from replica.tasks.zebra import ControlParams, PegInHoleEnv, Scene


def run(peg: str, trials: int, rest_skip: bool = True):
    env = PegInHoleEnv(Scene(peg=peg), ControlParams(rest_skip=rest_skip), timeout=20.0, seed=0)
    rng = np.random.default_rng(0)
    env.reset(seed=10_000)       # compile and warm up outside the timing
    sim = physics = 0.0
    step_timer = env.cell.data.timer[mujoco.mjtTimer.mjTIMER_STEP]
    t0 = time.perf_counter()
    for trial in range(trials):
        _, info = env.reset(seed=trial)     # resetting the data clears its timers
        done = info["success"]
        while not done:
            _, _, term, trunc, info = env.step(int(rng.integers(env.n_actions)))
            done = term or trunc
        sim += env.cell.time
        physics += step_timer.duration
    wall = time.perf_counter() - t0
    return sim, wall, physics, env


def bare_steps(env, n: int) -> float:
    cell = env.cell
    cell.reset(offset=(0.002, 0.001))
    cell.approach()
    m, d = cell.model, cell.data
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=n)
    return time.perf_counter() - t0


def main():
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    print(f"mujoco {mujoco.__version__}; {trials} random trials per peg (20 s timeout)")
    for peg in ("cylinder", "square", "triangle"):
        for skip in (True, False):
            sim, wall, physics, env = run(peg, trials, skip)
            n = int(round(sim / env.cell.model.opt.timestep))
            bare = bare_steps(env, min(n, 200_000)) * n / min(n, 200_000)
            print(f"{peg:9s} rest_skip={skip!s:5s}: {sim / wall:6.1f} x real time "
                  f"({sim:7.1f} s simulated in {wall:6.1f} s); bare mj_step in contact "
                  f"{sim / bare:6.1f} x real time; loop / bare = {wall / bare:4.2f}; "
                  f"outside mj_step: {1 - physics / wall:4.0%} of the loop")


if __name__ == "__main__":
    main()
