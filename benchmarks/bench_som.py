"""SOM training speed: replica's compiled kernel against MiniSom on the same task.

The task of the chapter 5 feature map: a 6x4 hexagonal bubble SOM on 3-D data, 1,500,000
sequential steps (alpha 0.05, radius 2). MiniSom trains the same lattice (hexagonal topology,
bubble neighbourhood) with ``train``; it runs a shorter run and is compared per step.
Prints seconds and steps per second; nothing is asserted.

    nox -s bench             # or: python benchmarks/bench_som.py [--minisom-steps N]
"""

import argparse
import platform
import time

import numpy as np

from replica.learning.som import SOM, Phase

STEPS = 1_500_000


def best_of(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--minisom-steps", type=int, default=150_000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    X = np.random.default_rng(0).normal(size=(70_000, 3))
    print(f"python {platform.python_version()} on {platform.machine()}, "
          f"{platform.processor() or 'cpu'}")
    for dtype in ("float64", "float32"):
        som = SOM(6, 4, topology="hexa", neighborhood="bubble", phases=[Phase(STEPS, 0.05, 2)],
                  dtype=dtype, random_state=0)
        som.fit(X[:100])  # compile (or load the cached kernel) outside the timing
        t = best_of(lambda som=som: som.fit(X), args.repeat)
        print(f"replica SOM ({dtype}): {STEPS:,} steps in {t:.3f} s "
              f"({STEPS / t / 1e6:.2f} M steps/s)")
        if dtype == "float64":
            t_replica = t
    try:
        from minisom import MiniSom
    except ImportError:
        print("MiniSom not installed (pip install 'replica[bench]'): no comparison")
        return
    n = args.minisom_steps
    ms = MiniSom(6, 4, 3, sigma=2.0, learning_rate=0.05, neighborhood_function="bubble",
                 topology="hexagonal", random_seed=0)
    t_ms = best_of(lambda: ms.train(X, n, random_order=True), 1)
    per_step_ms = t_ms / n
    print(f"MiniSom train: {n:,} steps in {t_ms:.3f} s ({n / t_ms / 1e6:.3f} M steps/s); "
          f"{STEPS:,} steps would take {per_step_ms * STEPS:.1f} s")
    print(f"ratio (MiniSom time / replica time, per step): "
          f"{per_step_ms / (t_replica / STEPS):.0f}x")


if __name__ == "__main__":
    main()
