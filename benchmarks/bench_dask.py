"""Scaling of the Dask runs from one worker to two: a fixed set of simulated-cell tasks.

Eight tasks, each a run of random-policy square trials in the chapter 5 cell (physics-bound,
as chapter 5's learning and evaluation tasks are), run through
``replica.experiments.map_tasks`` with one worker (serially, in this process) and with two
(a LocalCluster of two processes, started before the timing). Prints both wall times and the
efficiency T1 / (2 T2); the results of both runs are checked equal. Nothing is asserted about
the times. Run it on an otherwise idle machine.

    nox -s bench             # or: python benchmarks/bench_dask.py [trials per task]
"""

import sys
import time

from replica.experiments import _client, map_tasks


def random_trials(job):
    """The trial log of ``trials`` random square trials from ``seed`` (the chapter's runner)."""
    from replica.agent import RandomPolicy, run_trials
    from replica.tasks.zebra import PegInHoleEnv, Scene
    seed, trials = job
    env = PegInHoleEnv(Scene(peg="square"), timeout=20.0, seed=seed)
    return run_trials(env, None, RandomPolicy(env.n_actions), trials, seed=seed,
                      progress=False)


def main():
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    jobs = [(s, trials) for s in range(8)]
    random_trials((99, 1))                         # compile and warm up outside the timing
    t0 = time.perf_counter()
    one = map_tasks(random_trials, jobs, workers=1, progress=False)
    t1 = time.perf_counter() - t0
    client, _ = _client(2)
    client.run(random_trials, (99, 1))             # warm the workers up too
    t0 = time.perf_counter()
    two = map_tasks(random_trials, jobs, workers=2, progress=False)
    t2 = time.perf_counter() - t0
    if not all(a.equals(b) for a, b in zip(one, two)):
        raise SystemExit("the trial logs differ between one and two workers")
    sim = sum(float(log["time"].sum()) for log in one)
    print(f"8 tasks x {trials} random square trials ({sim:.0f} simulated s): 1 worker "
          f"{t1:.1f} s, 2 workers {t2:.1f} s; efficiency T1 / (2 T2) = {t1 / (2 * t2):.2f}")
    # the full chapter 5 run's critical path, at the square's speed measured here
    from replica.experiments import chapters
    from replica.experiments.ch5 import projection
    path = chapters.critical_path("ch05", "full")
    speed = sim / t1
    total = float(path["total_s"].iloc[-1])
    print(f"chapter 5, full run: critical path {' -> '.join(path['task'])}, {total:,.0f} "
          f"simulated s, {total / speed / 60:.0f} min at the {speed:.0f} x real time measured "
          f"here on one worker (whatever the number of workers)")
    proj = projection("full", speed=speed, workers=2, of=chapters.tasks("ch05", "full"))
    print(f"chapter 5, full run: {proj['total_sim_s']:,.0f} simulated s, about "
          f"{proj['wall_s'] / 3600:.1f} h on 2 workers at that speed")


if __name__ == "__main__":
    main()
