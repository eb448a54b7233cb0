"""Q-learning speed: every learning condition of chapter 3 x 3 runs x 1500 trials.

The conditions of Figs. 3.10-3.17 and of the conditions table (current symbol, topology FSA,
three extracted FSAs per mapping, windows of 1-3 symbols and actions), on both mappings: 16
conditions, 48 runs of 1500 trials of at most 100 steps. Prints the wall time of the learning
runs (automata built beforehand) and the steps per second; nothing is asserted.

    nox -s bench             # or: python benchmarks/bench_qlearning.py
"""

import time

from replica.experiments import ch3_automata as ch35
from replica.tasks import gridworld


def main():
    maps = gridworld.load_mappings()
    topo = ch35.topology_automata(maps)
    fsas = ch35.elman_automata(maps, "full", 0)
    conds = []
    for name, m in maps.items():
        conds += [(m, "symbol"), (m, topo[name]["min"])]
        conds += [(m, ex.minimal) for ex in fsas[name].values()]
        conds += [(m, ("window", k)) for k in (1, 2, 3)]
    ch35.learning_curves(maps["mapping1"], "symbol", "smoke", 0)  # compile outside the timing
    t0 = time.perf_counter()
    steps = 0
    for m, c in conds:
        steps += sum(int(r.steps.sum()) for r in ch35.learning_curves(m, c, "full", 0))
    t = time.perf_counter() - t0
    print(f"{len(conds)} conditions x 3 runs x 1500 trials: {t:.2f} s, "
          f"{steps:,} agent steps ({steps / t / 1e6:.1f} M steps/s)")
    t0 = time.perf_counter()
    for _ in range(3):
        gridworld.best_fixed_policy(maps["mapping1"])
    print(f"exhaustive search of 8**6 symbol policies (mapping 1): "
          f"{(time.perf_counter() - t0) / 3:.2f} s")


if __name__ == "__main__":
    main()
