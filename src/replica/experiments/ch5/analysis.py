"""The analysis of chapter 5's runs and one function per thesis figure of Sect. 5.3 (Figs.
5.14-5.35): insertion times, success per block and against time, policy maps, the seeds' curves,
the claims and the projection of the full run's time."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from replica.agent import (
    LOG_COLUMNS,
)
from replica.experiments.ch5.runs import (
    LEARNING,
    SEED_EVALS,
    SOMMap,
    _evaluations,
    _retrain_task,
    _timeout,
    evaluation,
    learning_run,
    scale,
    som_maps,
)
from replica.learning.qlearning import moving_average

__all__ = ["insertion_time", "success_per_block", "success_vs_time", "success_rate",
           "above_chance", "policy_map", "Transfer", "figure_5_14", "figure_5_15", "figure_5_16",
           "figure_5_17", "figure_5_19", "figure_5_20", "figure_5_22", "figure_5_23",
           "figure_5_24", "figure_5_25", "figure_5_26", "figure_5_28", "figure_5_29",
           "figure_5_30", "figure_5_31", "figure_5_32", "figure_5_33", "figure_5_34",
           "figure_5_35", "learning_seeds", "cylinder_seeds", "seed_evaluations", "trial_logs",
           "claims", "inconclusive_orders"]


# ---------------------------------------------------------------------------- analysis
def insertion_time(log: pd.DataFrame, rated: float | None = None,
                   window: int = 100) -> pd.DataFrame:
    """Insertion time per trial (failed trials rated at ``rated`` seconds, default their
    actual time) and its moving average over ``window`` trials (Figs. 5.16, 5.24, 5.30)."""
    t = log["time"].to_numpy(dtype=float)
    if rated is not None:
        t = np.where(log["success"].to_numpy(), t, rated)
    return pd.DataFrame({"trial": np.arange(1, len(t) + 1), "time": t,
                         "smoothed": moving_average(t, window)})


def success_per_block(log: pd.DataFrame, block: int = 100,
                      within: float | None = None) -> pd.DataFrame:
    """Per cent of successful insertions in consecutive blocks of ``block`` trials (Figs. 5.17,
    5.25, 5.31), counting only those within ``within`` seconds when given."""
    ok = log["success"].to_numpy(dtype=bool)
    if within is not None:
        ok = ok & (log["time"].to_numpy() <= within)
    n = len(ok) // block
    if n == 0:
        n, block = 1, len(ok)
    rate = ok[:n * block].reshape(n, block).mean(axis=1) * 100
    return pd.DataFrame({"first_trial": np.arange(n) * block + 1,
                         "last_trial": (np.arange(n) + 1) * block, "success": rate})


def success_vs_time(logs: dict, t_max: float, n_points: int = 211) -> pd.DataFrame:
    """Cumulative probability of insertion vs time (Figs. 5.20, 5.26, 5.32, 5.35): for each
    controller, the share of its trials that found the hole within ``time`` seconds."""
    grid = np.linspace(0.0, t_max, n_points)
    rows = []
    for name, log in logs.items():
        t = np.where(log["success"].to_numpy(), log["time"].to_numpy(), np.inf)
        p = (t[None, :] <= grid[:, None]).mean(axis=1)
        rows.append(pd.DataFrame({"controller": name, "time": grid, "probability": p}))
    return pd.concat(rows, ignore_index=True)


def success_rate(log, within=None, last=None, first=None) -> float:
    """Per cent of successful trials of a log, optionally only those within ``within``
    seconds, among the ``first`` or the ``last`` trials."""
    ok = log["success"].to_numpy(dtype=bool)
    if within is not None:
        ok = ok & (log["time"].to_numpy() <= within)
    if first is not None:
        ok = ok[:first]
    if last is not None:
        ok = ok[-last:]
    return float(100 * ok.mean())


def above_chance(log, chance_pct: float, within=None, z: float = 2.0) -> bool:
    """Whether a log's success rate lies above a chance rate (per cent, e.g. the random
    controller's) by more than ``z`` binomial standard errors of the log's own trials."""
    n = len(log)
    if n == 0:
        raise ValueError("an empty log has no success rate")
    p = chance_pct / 100
    se = math.sqrt(max(p * (1 - p), 1e-12) / n)
    return bool(success_rate(log, within=within) / 100 > p + z * se)


def policy_map(name: str, mode: str, seed: int = 0) -> pd.DataFrame:
    """The learnt policy of a learning run as a map: for every (SOM unit, location region)
    its best action, Q-value and number of updates. Regions are numbered
    ``(angle * 3 + iy) * 3 + ix`` with ``ix``, ``iy`` 0..2 from negative to positive; actions
    0-7 are the directions 0, 45, ..., 315 degrees, 8 and 9 the rotations."""
    r = learning_run(name, mode, seed, progress=False)
    p = r.perception
    states = np.arange(p.n_states)
    unit, region = p.decode(states)
    nc = p.regions.n_cells
    q, n = r.learner.Q_, r.learner.N_
    best = np.argmax(q, axis=1)
    return pd.DataFrame({"state": states, "unit": unit, "region": region, "ix": region % nc,
                         "iy": (region // nc) % nc, "angle_segment": region // (nc * nc),
                         "best_action": best, "q_best": q[states, best],
                         "visits": n.sum(axis=1)})


@dataclass
class Transfer:
    """Fig. 5.19 and the transfer tests: per cent of insertions of the learnt cylinder
    controller (learning off) at another location and with the hole turned 90 degrees, and the
    log and per-100 success of the further learning trials on the turned hole."""

    other_location: float
    rotated_before: float
    retrain_log: pd.DataFrame
    retrain_blocks: pd.DataFrame
    retrain_last100: float


# ---------------------------------------------------------------------------- figures
def figure_5_14(mode: str, seed: int = 0) -> SOMMap:
    """The cylinder's SOM in torque space."""
    return som_maps("cylinder", mode, seed)


def figure_5_15(mode: str, seed: int = 0) -> SOMMap:
    """The cylinder SOM's Voronoi cells on (Mx, My) (``.voronoi``)."""
    return som_maps("cylinder", mode, seed)


def figure_5_16(mode: str, seed: int = 0) -> pd.DataFrame:
    """Cylinder insertion time per learning trial (failed: the 20 s timeout), smoothed over 100."""
    sc = scale(mode)
    return insertion_time(learning_run("cylinder", mode, seed).log, rated=sc.cyl_timeout)


def figure_5_17(mode: str, seed: int = 0) -> pd.DataFrame:
    """Cylinder per cent of successful insertions per 100 learning trials."""
    return success_per_block(learning_run("cylinder", mode, seed).log)


def figure_5_19(mode: str, seed: int = 0) -> Transfer:
    """The learnt cylinder controller at another location and with the hole turned 90 degrees,
    then :attr:`Scale.cyl_retrain_trials` further learning trials on the turned hole."""
    retrain = _retrain_task(mode, seed, progress=True)
    blocks = success_per_block(retrain, block=min(100, len(retrain)))
    return Transfer(success_rate(evaluation("cyl_other", mode, seed)),
                    success_rate(evaluation("cyl_rotated", mode, seed)), retrain, blocks,
                    success_rate(retrain, last=min(100, len(retrain))))


def figure_5_20(mode: str, seed: int = 0) -> pd.DataFrame:
    """Cylinder: cumulative probability of insertion vs time, random and learnt (learning off)."""
    sc = scale(mode)
    return success_vs_time({"random": evaluation("cyl_random_long", mode, seed),
                            "learnt": evaluation("cyl_learnt_long", mode, seed)},
                           sc.cyl_long_timeout)


def figure_5_22(mode: str, seed: int = 0) -> SOMMap:
    """The square's SOM in torque space."""
    return som_maps("square", mode, seed)


def figure_5_23(mode: str, seed: int = 0) -> SOMMap:
    """The square SOM's Voronoi cells on (Mx, My)."""
    return som_maps("square", mode, seed)


def figure_5_24(mode: str, seed: int = 0) -> pd.DataFrame:
    """Square insertion time per learning trial (failed rated 30 s), smoothed over 100."""
    sc = scale(mode)
    return insertion_time(learning_run("square", mode, seed).log, rated=sc.poly_timeout)


def figure_5_25(mode: str, seed: int = 0) -> pd.DataFrame:
    """Square per cent of insertions within 30 s per 100 learning trials."""
    return success_per_block(learning_run("square", mode, seed).log)


def figure_5_26(mode: str, seed: int = 0) -> pd.DataFrame:
    """Square: cumulative probability of insertion vs time up to 210 s, random and learnt."""
    sc = scale(mode)
    return success_vs_time({"random": evaluation("sq_random_long", mode, seed),
                            "learnt": evaluation("sq_learnt_long", mode, seed)},
                           sc.long_timeout)


def figure_5_28(mode: str, seed: int = 0) -> SOMMap:
    """The triangle's SOM in torque space."""
    return som_maps("triangle", mode, seed)


def figure_5_29(mode: str, seed: int = 0) -> SOMMap:
    """The triangle SOM's Voronoi cells on (Mx, My)."""
    return som_maps("triangle", mode, seed)


def figure_5_30(mode: str, seed: int = 0) -> pd.DataFrame:
    """Triangle insertion time per learning trial (failed rated 30 s), smoothed over 100."""
    sc = scale(mode)
    return insertion_time(learning_run("triangle", mode, seed).log, rated=sc.poly_timeout)


def figure_5_31(mode: str, seed: int = 0) -> pd.DataFrame:
    """Triangle per cent of insertions per 100 learning trials."""
    return success_per_block(learning_run("triangle", mode, seed).log)


def figure_5_32(mode: str, seed: int = 0) -> pd.DataFrame:
    """Triangle: cumulative probability of insertion vs time up to 210 s, random and learnt."""
    sc = scale(mode)
    return success_vs_time({"random": evaluation("tri_random_long", mode, seed),
                            "learnt": evaluation("tri_learnt_long", mode, seed)},
                           sc.long_timeout)


def figure_5_33(mode: str, seed: int = 0) -> pd.DataFrame:
    """Triangle insertion time per learning trial with the square's SOM."""
    sc = scale(mode)
    return insertion_time(learning_run("triangle_square_som", mode, seed).log,
                          rated=sc.poly_timeout)


def figure_5_34(mode: str, seed: int = 0) -> pd.DataFrame:
    """Triangle per cent of insertions per 100 learning trials with the square's SOM."""
    return success_per_block(learning_run("triangle_square_som", mode, seed).log)


def figure_5_35(mode: str, seed: int = 0) -> pd.DataFrame:
    """Triangle: random, learnt with its own SOM and learnt with the square's SOM, up to 210 s."""
    sc = scale(mode)
    return success_vs_time({"random": evaluation("tri_random_long", mode, seed),
                            "learnt (triangle SOM)": evaluation("tri_learnt_long", mode, seed),
                            "learnt (square SOM)": evaluation("trisq_learnt_long", mode, seed)},
                           sc.long_timeout)


def learning_seeds(name: str, mode: str, seeds=None, block: int = 500,
                   within: float | None = None) -> pd.DataFrame:
    """The success per ``block`` learning trials of run ``name`` for several seeds (each with
    its own SOM data and map), with their mean and standard deviation: columns ``seed``
    (``"mean"``/``"std"`` rows after the seeds' own), ``first_trial``, ``last_trial``,
    ``success``. Seeds default to ``range(n_seeds)`` of the mode's scale."""
    if name not in LEARNING:
        raise ValueError(f"unknown learning run {name!r}; expected one of {sorted(LEARNING)}")
    seeds = range(scale(mode).n_seeds) if seeds is None else seeds
    out = []
    for s in seeds:
        log = learning_run(name, mode, int(s), progress=False).log
        b = success_per_block(log, block=min(block, len(log)), within=within)
        b.insert(0, "seed", str(int(s)))
        out.append(b)
    df = pd.concat(out, ignore_index=True)
    stats = df.groupby(["first_trial", "last_trial"])["success"].agg(["mean", "std"])
    for stat in ("mean", "std"):
        df = pd.concat([df, stats[stat].rename("success").reset_index().assign(seed=stat)],
                       ignore_index=True)
    return df[["seed", "first_trial", "last_trial", "success"]]


def cylinder_seeds(mode: str, seeds=None) -> pd.DataFrame:
    """The cylinder's success per 100 learning trials for several seeds: columns ``seed``,
    ``first_trial``, ``last_trial``, ``success`` (:func:`learning_seeds` without the
    summary rows)."""
    df = learning_seeds("cylinder", mode, seeds, block=100)
    return df[~df.seed.isin(["mean", "std"])].astype({"seed": int}).reset_index(drop=True)


def seed_evaluations(mode: str, seeds=None) -> pd.DataFrame:
    """Per seed, the learnt controllers' success (learning off) within the evaluation
    timeout and within the learning timeout, beside the random controller's (evaluated with
    the first seed; each seed draws its own starts): columns ``evaluation``, ``seed``,
    ``learnt``, ``learnt_short``, ``random``, ``random_short`` (per cent)."""
    sc = scale(mode)
    seeds = range(sc.n_seeds) if seeds is None else seeds
    rows = []
    for name in SEED_EVALS:
        peg, _, _, _, timeout, _, _ = _evaluations(sc)[name]
        short = _timeout(sc, peg)
        rnd = evaluation(name.replace("learnt", "random"), mode, 0)
        for s in seeds:
            ev = evaluation(name, mode, int(s))
            rows.append({"evaluation": name, "seed": int(s), "timeout": timeout,
                         "learnt": success_rate(ev), "learnt_short": success_rate(ev, short),
                         "random": success_rate(rnd),
                         "random_short": success_rate(rnd, short)})
    return pd.DataFrame(rows)


def trial_logs(mode: str, seed: int = 0) -> dict[str, pd.DataFrame]:
    """Every trial log of the chapter by name (learning runs, the rotated retraining and the
    evaluations), with a ``run`` column, to be saved beside the figures."""
    sc = scale(mode)
    logs = {f"learn_{n}": learning_run(n, mode, seed, progress=False).log for n in LEARNING}
    logs["retrain_rotated"] = _retrain_task(mode, seed)
    logs.update({f"eval_{n}": evaluation(n, mode, seed) for n in _evaluations(sc)})
    return {k: v.assign(run=k)[["run", *LOG_COLUMNS]] for k, v in logs.items()}


def claims(mode: str, seed: int = 0) -> dict:
    """The values of every c5.3 claim of ``claims.csv`` for this run (per cent, counts and the
    booleans of the order claims)."""
    sc = scale(mode)
    cyl = learning_run("cylinder", mode, seed, progress=False)
    sq = learning_run("square", mode, seed, progress=False)
    tri = learning_run("triangle", mode, seed, progress=False)
    trisq = learning_run("triangle_square_som", mode, seed, progress=False)
    tr = figure_5_19(mode, seed)
    n500 = min(500, len(cyl.log))
    ev = {n: evaluation(n, mode, seed) for n in _evaluations(sc)}
    f520 = figure_5_20(mode, seed)
    r = f520[f520.controller == "random"].probability.to_numpy()
    le = f520[f520.controller == "learnt"].probability.to_numpy()
    lt = sc.long_timeout
    tri_n = min(500, len(tri.log))
    sq_n = min(500, len(trisq.log))
    return {
        "c5.3-cyl-states": cyl.perception.n_states,
        "c5.3-cyl-success-first500": success_rate(cyl.log, first=n500),
        "c5.3-cyl-success-last500": success_rate(cyl.log, last=n500),
        "c5.3-cyl-other-location": tr.other_location,
        "c5.3-cyl-rotated-before": tr.rotated_before,
        "c5.3-cyl-rotated-500": tr.retrain_last100,
        # the learnt curve lies above the random one (2 points of slack for sampling), and the
        # random controller inserts most (80%) within the long timeout
        "c5.3-order-cyl-learned-faster": bool(np.all(le >= r - 0.02) and r[-1] >= 0.8),
        "c5.3-sq-states": sq.perception.n_states,
        "c5.3-sq-qtable": int(sq.learner.Q_.size),
        "c5.3-sq-random-20s": success_rate(ev["sq_random_long"], within=20.0),
        "c5.3-sq-learned-30s": success_rate(sq.log, within=30.0, last=min(500, len(sq.log))),
        "c5.3-sq-random-210s": success_rate(ev["sq_random_long"], within=lt),
        "c5.3-sq-learned-210s": success_rate(ev["sq_learnt_long"], within=lt),
        "c5.3-tri-learned": success_rate(tri.log, last=tri_n),
        "c5.3-order-tri-random-easier": bool(
            success_rate(ev["tri_random_long"]) > success_rate(ev["sq_random_long"])
            and success_rate(ev["tri_learnt_long"]) < success_rate(ev["sq_learnt_long"])),
        # at equal numbers of trials: the last 500 of each run of len(trisq.log) trials
        "c5.3-order-transfer": bool(success_rate(trisq.log, last=sq_n)
                                    >= success_rate(tri.log.iloc[:len(trisq.log)], last=sq_n)),
    }


def inconclusive_orders(mode: str, seed: int = 0) -> dict:
    """The order claims of :func:`claims` that cannot decide, with what was compared: those
    whose learnt sides both lie within two binomial standard errors of the random
    controller's rate (:func:`above_chance`), so that the order compares two random-like
    controllers. Claim id -> text; claims that can decide are left out."""
    sc = scale(mode)
    tri = learning_run("triangle", mode, seed, progress=False)
    trisq = learning_run("triangle_square_som", mode, seed, progress=False)
    ev = {n: evaluation(n, mode, seed) for n in ("sq_random_long", "sq_learnt_long",
                                                 "tri_random_long", "tri_learnt_long")}
    out = {}
    r_sq, r_tri = success_rate(ev["sq_random_long"]), success_rate(ev["tri_random_long"])
    if not (above_chance(ev["sq_learnt_long"], r_sq)
            or above_chance(ev["tri_learnt_long"], r_tri)):
        out["c5.3-order-tri-random-easier"] = (
            f"neither learnt controller beats its random one (square "
            f"{success_rate(ev['sq_learnt_long']):.0f}% vs {r_sq:.0f}%, triangle "
            f"{success_rate(ev['tri_learnt_long']):.0f}% vs {r_tri:.0f}% within "
            f"{sc.long_timeout:.0f} s)")
    n = min(500, len(trisq.log))
    r30 = success_rate(ev["tri_random_long"], within=sc.poly_timeout)
    a = trisq.log.iloc[-n:]
    b = tri.log.iloc[:len(trisq.log)].iloc[-n:]
    if not (above_chance(a, r30, within=sc.poly_timeout)
            or above_chance(b, r30, within=sc.poly_timeout)):
        out["c5.3-order-transfer"] = (
            f"both triangle runs sit at the random rate over their last {n} trials "
            f"({success_rate(a, within=sc.poly_timeout):.1f}% with the square's SOM, "
            f"{success_rate(b, within=sc.poly_timeout):.1f}% with the triangle's, random "
            f"{r30:.1f}% within {sc.poly_timeout:.0f} s)")
    return out
