"""Chapter 3 experiments, second half: Q-learning in the sensor grid world with automata
(thesis Sects. 3.4-3.5, Figs. 3.5-3.17).

One function per thesis artifact or group of curves:

* :func:`figure_3_5` -- Boltzmann action probabilities for several temperatures;
* :func:`figure_3_6_walk` -- the example walk of Fig. 3.6 on mapping 1;
* :func:`topology_automata` -- the minimized topology FSAs of Figs. 3.8 and 3.9;
* :func:`extract_fsa` -- an Elman network trained on random walks and the FSA extracted from it
  by dynamic state partitioning (Figs. 3.12, 3.15), with its fidelity;
* :func:`learning_curves` -- steps to goal vs trials for one state tracker, 3 runs (Figs. 3.10,
  3.11, 3.13, 3.14, 3.16, 3.17);
* :func:`conditions_table` -- every condition over many seeds: last-100-trial mean and the
  greedy policy's mean steps from all 120 starts;
* :func:`automaton_sizes` -- NFA, DFA and minimal DFA sizes for 2..8 intervals.

Parameters are the thesis's (Sect. 3.5.3): alpha0 = 0.5, tau = 300, gamma = 1, Tmax = 75,
Tmin = 0.5, beta = 0.992, 1500 trials, 100-step limit, 3 runs, a moving average of 25; Elman
networks 6-2-6 and 4-2-4 trained 150 epochs (learning rate 0.04, momentum 0.7) on 100 random
walks shorter than 30 symbols, validated on 100 more; extraction on 100 random walks shorter
than 100 (mapping 1) or 30 (mapping 2) symbols.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from replica.experiments import pick_scale
from replica.learning import automata, elman, qlearning
from replica.tasks import grid_learning, gridworld

__all__ = ["Scale", "SCALES", "ELMAN", "figure_3_5", "figure_3_6_walk", "topology_automata",
           "extract_fsa", "ExtractedFSA", "tracker", "learning_curves", "conditions_table",
           "automaton_sizes", "random_policy_steps", "order_claims"]


@dataclass(frozen=True)
class Scale:
    """How much of an experiment a mode runs."""

    n_trials: int = 1500
    n_runs: int = 3  # curves per figure (Sect. 3.5.3: three independent runs)
    n_seeds: int = 10  # seeds of the conditions table
    elman_epochs: int = 150
    n_sequences: int = 100


SCALES = {
    "smoke": Scale(n_trials=150, n_runs=1, n_seeds=1, elman_epochs=10, n_sequences=20),
    "quick": Scale(n_seeds=3),
    "full": Scale(n_seeds=10),
}

#: Elman network and extraction per mapping (Sect. 3.5.3).
ELMAN = {
    "mapping1": dict(n_hidden=2, intervals=6, other_intervals=(5, 7), extract_len=100),
    "mapping2": dict(n_hidden=2, intervals=5, other_intervals=(4, 6), extract_len=30),
}


def scale(mode: str) -> Scale:
    """The scale of ``mode`` (smoke, quick or full)."""
    return pick_scale(SCALES, mode)


def params(mode: str) -> qlearning.QParams:
    return qlearning.QParams(n_trials=scale(mode).n_trials)


# ---------------------------------------------------------------------------- Fig. 3.5
def figure_3_5(q=(-4.0, -5.0, -6.0, -8.0, -10.0, -12.0, -14.0, -16.0),
               temperatures=(0.5, 1.0, 2.0, 5.0, 75.0)) -> pd.DataFrame:
    """Eq. 3.17 for a fixed vector of Q-values (one per action) at several temperatures."""
    rows = []
    for T in temperatures:
        for a, p in enumerate(qlearning.boltzmann_probabilities(np.asarray(q), T)):
            rows.append({"temperature": T, "action": a, "Q": q[a], "probability": p})
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------- Fig. 3.6
def figure_3_6_walk(mappings: dict) -> dict:
    """The walk of Fig. 3.6 (readings C A A B B D E D C F F F) found on the designed mapping 1."""
    m = mappings["mapping1"]
    readings = "CAABBDEDCFFF"
    walk = gridworld.find_walk(m, readings)
    if walk is None:
        raise RuntimeError("the designed mapping 1 admits no walk with the readings of Fig. 3.6")
    return {"mapping": m, "readings": readings, "cells": walk}


# ---------------------------------------------------------------------------- Figs. 3.8-3.9
def topology_automata(mappings: dict) -> dict:
    """The NFA and the minimized DFA of each mapping's topology FSA (Sect. 3.5.2)."""
    out = {}
    for name, m in mappings.items():
        nfa = automata.topology_fsa(m.grid, m.alphabet)
        out[name] = {"nfa": nfa, "dfa": nfa.determinize(), "min": nfa.minimize(),
                     "cell_nfa": automata.cell_fsa(m.grid, m.alphabet)}
    return out


# ---------------------------------------------------------------------------- Elman + FSA
@dataclass
class ExtractedFSA:
    """An Elman network trained on random walks and the automata extracted from it."""

    mapping: str
    n_intervals: int
    network: elman.ElmanNetwork
    nfa: automata.NFAutomaton
    dfa: automata.Automaton
    minimal: automata.Automaton
    mse_train: float
    mse_valid: float
    acceptance: float  # share of fresh random walks the minimal DFA accepts
    agreement: float  # share of steps whose predicted next symbol the DFA can read


def _fidelity(net, a: automata.Automaton, sequences) -> tuple[float, float]:
    accepted = np.mean([a.accepts(list(s)) for s in sequences])
    hits = total = 0
    for s in sequences:
        pred = net.predict_next(s).argmax(axis=1)
        state = a.initial
        for t in range(len(s) - 1):
            state = a.delta[state, s[t]]
            if state < 0:
                break
            total += 1
            hits += a.delta[state, pred[t]] >= 0
    return float(accepted), float(hits / total) if total else float("nan")


def train_elman(mapping: gridworld.SensorMapping, mode: str, seed: int, n_hidden: int = 2):
    """The Elman network of Sect. 3.5.3 trained on random walks: ``(net, train, valid)``."""
    sc = scale(mode)
    rng = np.random.default_rng(seed)
    train = gridworld.random_sequences(mapping, sc.n_sequences, 30, rng)
    valid = gridworld.random_sequences(mapping, sc.n_sequences, 30, rng)
    net = elman.ElmanNetwork(mapping.n_symbols, n_hidden=n_hidden, learning_rate=0.04,
                             momentum=0.7, n_epochs=sc.elman_epochs, random_state=rng)
    net.fit(train, validation=valid)
    return net, train, valid


def extract_fsa(mapping: gridworld.SensorMapping, net, n_intervals: int, mode: str, seed: int,
                mse=(np.nan, np.nan)) -> ExtractedFSA:
    """Dynamic state partitioning of ``net`` on random walks, determinised and minimized."""
    sc = scale(mode)
    rng = np.random.default_rng([seed, n_intervals])
    max_len = ELMAN[mapping.name]["extract_len"] if mapping.name in ELMAN else 100
    seqs = gridworld.random_sequences(mapping, sc.n_sequences, max_len, rng)
    initial, triples = elman.partition_transitions(net, seqs, n_intervals)
    nfa = automata.from_transitions(initial, triples, mapping.alphabet)
    dfa = nfa.determinize()
    minimal = automata.minimize(dfa)
    test = gridworld.random_sequences(mapping, sc.n_sequences, max_len, rng)
    acc, agree = _fidelity(net, minimal, test)
    return ExtractedFSA(mapping.name, n_intervals, net, nfa, dfa, minimal, mse[0], mse[1], acc,
                        agree)


def elman_automata(mappings: dict, mode: str, seed: int) -> dict:
    """For each mapping: the trained network and the FSAs extracted with each interval count."""
    out = {}
    for name, m in mappings.items():
        cfg = ELMAN[name]
        net, train, valid = train_elman(m, mode, seed, cfg["n_hidden"])
        mse = (net.mse(train), net.mse(valid))
        out[name] = {q: extract_fsa(m, net, q, mode, seed, mse)
                     for q in (cfg["intervals"], *cfg["other_intervals"])}
    return out


# ---------------------------------------------------------------------------- learning
def tracker(mapping: gridworld.SensorMapping, condition) -> dict:
    """Keyword arguments of :func:`replica.tasks.grid_learning.run_trials` for one condition.

    ``condition`` is ``"symbol"`` (the current symbol), ``("window", k)`` (the last k symbols
    and actions) or an :class:`replica.learning.automata.Automaton`. With an automaton the learner's
    state is (automaton state, current symbol): the state the earlier readings led to, paired
    with the reading now (:func:`replica.tasks.grid_learning.with_current_symbol`), so that merged
    states of a minimized automaton never hide the current reading.
    """
    if condition == "symbol":
        return {}
    if isinstance(condition, tuple) and condition[0] == "window":
        return {"window": int(condition[1])}
    if isinstance(condition, automata.Automaton):
        table, initial = automata.transition_table_for_learning(condition, grid_learning.N_ACTIONS)
        table, initial = grid_learning.with_current_symbol(table, initial, mapping.n_symbols)
        return {"table": table, "initial": initial}
    raise ValueError(f"unknown condition {condition!r}")


def learning_curves(mapping, condition, mode: str, seed: int, n_runs: int | None = None):
    """``n_runs`` independent learning runs (seeds ``seed``, ``seed + 1``, ...)."""
    kw = tracker(mapping, condition)
    n_runs = scale(mode).n_runs if n_runs is None else n_runs
    return [grid_learning.run_trials(mapping, params=params(mode), random_state=seed + k, **kw)
            for k in range(n_runs)]


def random_policy_steps(mapping, mode: str, seed: int, n_trials: int = 2000) -> float:
    """Mean steps of the uniformly random policy (Q-learning at an infinite temperature)."""
    p = qlearning.QParams(n_trials=n_trials, t_max=1e12, t_min=1e12)
    return float(grid_learning.run_trials(mapping, params=p, random_state=seed).steps.mean())


def conditions_table(mappings: dict, fsas: dict, topo: dict, mode: str, seed: int,
                     progress: bool = True) -> pd.DataFrame:
    """Every condition on both mappings, one row per (mapping, condition, seed)."""
    sc = scale(mode)
    jobs = []
    for name in mappings:
        conds = {"current symbol": "symbol", "topology FSA": topo[name]["min"]}
        for q, ex in fsas[name].items():
            conds[f"Elman FSA, {q} intervals"] = ex.minimal
        for k in (1, 2, 3):
            conds[f"last {k} symbols and actions"] = ("window", k)
        jobs += [(name, label, cond) for label, cond in conds.items()]
    rows = []
    for name, label, cond in tqdm(jobs, desc="conditions", disable=not progress):
        m = mappings[name]
        kw = tracker(m, cond)
        for s in range(seed, seed + sc.n_seeds):
            r = grid_learning.run_trials(m, params=params(mode), random_state=1000 + s, **kw)
            rows.append({"mapping": name, "condition": label, "seed": s,
                         "last100": float(r.steps[-100:].mean()),
                         "greedy": r.greedy_mean, "states": int(r.Q.shape[0])})
    return pd.DataFrame(rows)


def automaton_sizes(mappings: dict, fsas: dict, mode: str, seed: int,
                    intervals=range(2, 9)) -> pd.DataFrame:
    """States and transitions of the NFA, DFA and minimal DFA for each interval count."""
    rows = []
    for name, m in mappings.items():
        net = next(iter(fsas[name].values())).network
        for q in intervals:
            # the interval counts of the figures were extracted already (same seeds)
            ex = fsas[name].get(q) or extract_fsa(m, net, q, mode, seed)
            rows.append({"mapping": name, "intervals": q,
                         "nfa_states": ex.nfa.n_states, "nfa_transitions": ex.nfa.n_transitions,
                         "dfa_states": ex.dfa.n_states, "dfa_transitions": ex.dfa.n_transitions,
                         "min_states": ex.minimal.n_states,
                         "min_transitions": ex.minimal.n_transitions,
                         "acceptance": ex.acceptance, "agreement": ex.agreement})
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------- claims
def last_mean(results) -> float:
    """Mean over runs of the mean steps of the last 100 trials."""
    return float(np.mean([r.steps[-100:].mean() for r in results]))


def first_mean(results) -> float:
    return float(np.mean([r.steps[:100].mean() for r in results]))


def trials_to(results, level: float, window: int = 25) -> float:
    """Mean over runs of the first trial whose moving average falls to ``level`` (n if never)."""
    out = []
    for r in results:
        ma = qlearning.moving_average(r.steps, window)
        hit = np.flatnonzero(ma <= level)
        out.append(hit[0] if len(hit) else len(ma))
    return float(np.mean(out))


def order_claims(curves: dict, random_steps: dict) -> dict:
    """The qualitative claims of Sect. 3.5.3 judged on the replica's curves.

    ``curves[(mapping, condition)]`` holds the runs of a figure; ``random_steps[mapping]`` the
    random policy's mean steps. Returns ``{claim id: (bool, note)}``. Definitions:

    * *does not improve over random*: the last-100 mean is within 10% of the random policy's;
    * *improves*: the last-100 mean is more than 10% below the random policy's;
    * *far fewer / far below*: at most half;
    * *near* the topology curve: within 10 steps of its last-100 mean;
    * *converges*: every run's last-100 mean within 10 steps of the topology FSA's;
    * *slower / later*: more trials until the moving average of 25 first falls halfway from
      the random level to the topology FSA's final level.
    """
    L = {k: last_mean(v) for k, v in curves.items()}
    out = {}
    r1, r2 = random_steps["mapping1"], random_steps["mapping2"]
    s2, t2 = L[("mapping2", "symbol")], L[("mapping2", "topology")]
    out["c3.5-order-symbol-map2-flat"] = (
        bool(s2 >= 0.9 * r2), f"mapping 2, last 100 trials: current symbol {s2:.1f} steps, "
        f"random policy {r2:.1f}")
    s1, t1 = L[("mapping1", "symbol")], L[("mapping1", "topology")]
    out["c3.5-order-symbol-map1-partial"] = (
        bool(s1 < 0.9 * r1 and s1 > t1), f"mapping 1, last 100 trials: current symbol "
        f"{s1:.1f}, random {r1:.1f}, topology FSA {t1:.1f}")
    out["c3.5-order-topology-better"] = (
        bool(t1 <= 0.5 * s1 and t2 <= 0.5 * s2), f"last 100 trials, topology FSA vs current "
        f"symbol: mapping 1 {t1:.1f} vs {s1:.1f}, mapping 2 {t2:.1f} vs {s2:.1f}")
    e2 = L[("mapping2", "elman")]
    out["c3.5-order-elman-map2"] = (
        bool(e2 <= 0.5 * s2 and e2 <= t2 + 10), f"mapping 2, last 100 trials: Elman FSA "
        f"{e2:.1f}, current symbol {s2:.1f}, topology FSA {t2:.1f}")
    runs1 = [r.steps[-100:].mean() for r in curves[("mapping1", "elman")]]
    half1 = r1 - 0.5 * (r1 - t1)
    te, tt = trials_to(curves[("mapping1", "elman")], half1), trials_to(
        curves[("mapping1", "topology")], half1)
    out["c3.5-order-elman-map1"] = (
        bool(all(v <= t1 + 10 for v in runs1) and te > tt),
        "mapping 1: Elman FSA runs end at " + ", ".join(f"{v:.1f}" for v in runs1)
        + f" (topology FSA {t1:.1f}); trials to {half1:.0f} steps: Elman {te:.0f}, "
        f"topology {tt:.0f}")
    half2 = r2 - 0.5 * (r2 - t2)
    q = {k[1]: v for k, v in curves.items() if k[0] == "mapping2" and k[1].startswith("q")}
    T = {k: trials_to(v, half2) for k, v in q.items()}
    Lq = {k: last_mean(v) for k, v in q.items()}
    spread = {k: float(np.mean([r.steps[-300:].std() for r in v])) for k, v in q.items()}
    slower4 = T["q4"] > T["q5"] or spread["q4"] > spread["q5"]
    better6 = Lq["q6"] <= Lq["q5"] and T["q6"] >= T["q5"]
    out["c3.5-order-intervals"] = (
        bool(slower4 and better6), "mapping 2, trials to half level / last-100 mean / spread "
        "of the last 300: " + "; ".join(f"{k[1:]} intervals {T[k]:.0f} / {Lq[k]:.1f} / "
                                        f"{spread[k]:.1f}" for k in ("q4", "q5", "q6")))
    return out
