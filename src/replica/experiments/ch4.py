"""Chapter 4 experiments, contact identification with SOMs (thesis Sects. 4.2-4.3).

* Frictionless (Sect. 4.3.1): a 16x9 hexagonal bubble map trained on 10,000 normalised
  force/torque samples of the contact states and their mirror images (ordering 1,000 steps,
  eta 0.05, r 15; fine tuning 10,000 steps, eta 0.01, r 7): :func:`frictionless_map` gives the
  map, its quantization error and the mean activation of every state (Figs. 4.3-4.11).
* With friction (Sects. 4.3.2-4.3.5): a 15x10 hexagonal bubble map trained on 1,200 samples of
  p1-p6 (positive tilts) at mu = 0.2 and clearance 1% (ordering 3,000 steps, eta 0.02, r 12;
  tuning 60,000, eta 0.001, r 5), calibrated by hit counts on 600 samples and tested on 600:
  :func:`friction_experiments` runs Tables 4.1-4.11 for one seed and :func:`friction_runs`
  for several.

Every function takes ``mode`` (smoke / quick / full) and a ``seed``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pandas as pd

from replica._validation import check_seed
from replica.experiments import map_tasks, pick_scale
from replica.learning.metrics import UNKNOWN, confusion_percent, rates
from replica.learning.som import SOM, Phase
from replica.tasks import peg2d
from replica.tasks.peg2d import (
    FIG_4_1_SEQUENCE,
    STATES,
    PegHole,
    check_count,
    check_states,
    check_task,
    configuration,
    peg_corners,
    sensor_point,
)

__all__ = ["Scale", "SCALES", "FRICTIONLESS_PHASES", "FRICTION_PHASES", "frictionless_map",
           "winner_overlap", "friction_experiments", "friction_runs", "TEST_CONDITIONS",
           "RETRAIN_STEPS", "draw_state", "draw_states", "figure_4_1", "figure_4_2"]


@dataclass(frozen=True)
class Scale:
    n_seeds: int
    steps_factor: float = 1.0  # smoke runs shorten every training phase
    n_frictionless: int = 10_000
    n_train: int = 1200
    n_calib: int = 600
    n_test: int = 600
    n_perception: int = 300  # readings per state of each Table 4.15 set (2,100 in all)


SCALES = {
    "smoke": Scale(n_seeds=1, steps_factor=0.05, n_frictionless=1200, n_perception=60),
    "quick": Scale(n_seeds=2),
    "full": Scale(n_seeds=10),
}


def scale(mode: str) -> Scale:
    """The scale of ``mode`` (smoke, quick or full)."""
    return pick_scale(SCALES, mode)


#: Sect. 4.3.1: ordering 1,000 samples (eta 0.05, r 15), fine tuning 10,000 (eta 0.01, r 7).
FRICTIONLESS_PHASES = (Phase(1000, 0.05, 15), Phase(10_000, 0.01, 7))
#: Sect. 4.3.2: ordering 3,000 steps (eta 0.02, r 12), tuning 60,000 (eta 0.001, r 5).
FRICTION_PHASES = (Phase(3000, 0.02, 12), Phase(60_000, 0.001, 5))
#: Sect. 4.3.4: retraining at mu = 0.8 with eta 0.001 and radius 5, for these lengths.
RETRAIN_STEPS = (0, 5000, 10_000, 20_000, 40_000, 60_000)

#: The test conditions of Tables 4.1-4.8: (table id, mu, clearance) for the map of Table 4.1.
TEST_CONDITIONS = (("tab4.1", 0.2, 0.01), ("tab4.2", 0.2, 0.002), ("tab4.3", 0.2, 0.005),
                   ("tab4.4", 0.2, 0.02), ("tab4.5", 0.1, 0.01), ("tab4.6", 0.4, 0.01),
                   ("tab4.7", 0.8, 0.01), ("tab4.8", 0.4, 0.02))


def _scaled(phases, factor):
    return [Phase(max(2, int(round(p.rlen * factor))), p.alpha, p.radius) for p in phases]


def _shuffled(X, y, rng):
    idx = rng.permutation(len(y))
    return X[idx], y[idx]


# ---------------------------------------------------------------------------- Sect. 4.3.1
def frictionless_map(states, with_angle: bool, mode: str, seed: int) -> dict:
    """The 16x9 map of Sect. 4.3.1 trained on ``states`` and their mirror images.

    Returns the map, the training data (equal numbers per state, 10,000 in all), the mean
    quantization error and the mean activation (Eq. 4.1, sigma = 0.5) of every state.
    """
    seed = check_seed(seed)
    sc = scale(mode)
    rng = np.random.default_rng([seed, len(states), int(with_angle)])
    task = peg2d.PegHole(clearance=0.01)
    names = list(states) + [s + "*" for s in states]
    X, y = peg2d.sample(task, names, sc.n_frictionless // len(names), mu=0.0,
                        with_angle=with_angle, random_state=rng)
    X, y = _shuffled(X, y, rng)
    som = SOM(16, 9, topology="hexa", neighborhood="bubble",
              phases=_scaled(FRICTIONLESS_PHASES, sc.steps_factor), order="shuffle",
              random_state=rng).fit(X)
    classes, act = som.mean_activation(X, y, sigma=0.5)
    order = [list(classes).index(s) for s in names]
    return {"som": som, "X": X, "y": y, "states": names, "mean_activation": act[order],
            "qe": som.quantization_error(X)}


def winner_overlap(som: SOM, X, y, a: str, b: str) -> float:
    """How much two states share winners: the intersection of their winner histograms
    (sum over units of min(share of a's samples, share of b's samples)), 0 to 1."""
    w = som.winners(X)
    ha = np.bincount(w[y == a], minlength=som.n_units) / max(1, (y == a).sum())
    hb = np.bincount(w[y == b], minlength=som.n_units) / max(1, (y == b).sum())
    return float(np.minimum(ha, hb).sum())


# ---------------------------------------------------------------------------- Sects. 4.3.2-5
def _data(task_clearance, mu, n, rng):
    task = peg2d.PegHole(clearance=task_clearance)
    X, y = peg2d.sample(task, peg2d.STATES, n // len(peg2d.STATES), mu=mu, random_state=rng)
    return _shuffled(X, y, rng)


def _train(X, phases, rng, codebook=None):
    som = SOM(15, 10, topology="hexa", neighborhood="bubble", phases=phases, order="shuffle",
              random_state=rng)
    if codebook is None:
        return som.fit(X)
    return som.set_codebook(codebook).train(X)


def _evaluate(som, X, y, table, seed, how="winner", sigma=0.2):
    if how == "winner":
        pred = som.classify(X, unknown=UNKNOWN)
    else:
        pred = som.predict_collective(X, sigma)
    conf = confusion_percent(y, pred, peg2d.STATES)
    r = rates(y, pred, peg2d.STATES)
    return conf, {"table": table, "seed": seed, **r}


def friction_experiments(mode: str, seed: int) -> dict:
    """Tables 4.1-4.12 and the curves of Figs. 4.14-4.16 for one seed.

    Returns ``{"confusion": {table: DataFrame}, "rates": [rows], "retrain": [rows],
    "som": the map of Table 4.1, "som08": the new map of Table 4.9, "p6_outputs": DataFrame}``.
    """
    seed = check_seed(seed)
    sc = scale(mode)
    rng = np.random.default_rng([seed, 43])
    phases = _scaled(FRICTION_PHASES, sc.steps_factor)
    Xtr, _ = _data(0.01, 0.2, sc.n_train, rng)
    Xcal, ycal = _data(0.01, 0.2, sc.n_calib, rng)
    som = _train(Xtr, phases, rng).label(Xcal, ycal)
    confusion, rows = {}, []
    for table, mu, c in TEST_CONDITIONS:
        Xt, yt = _data(c, mu, sc.n_test, rng)
        conf, r = _evaluate(som, Xt, yt, table, seed)
        confusion[table] = conf
        rows.append({**r, "mu": mu, "clearance": c})
        if table == "tab4.1":
            _, rc = _evaluate(som, Xt, yt, "tab4.11-mu0.2", seed, how="collective")
            rows.append({**rc, "mu": mu, "clearance": c})
    # a new map at mu = 0.8 (Table 4.9) and its collective output (Tables 4.11, 4.12)
    X8, _ = _data(0.01, 0.8, sc.n_train, rng)
    X8cal, y8cal = _data(0.01, 0.8, sc.n_calib, rng)
    X8t, y8t = _data(0.01, 0.8, sc.n_test, rng)
    som08 = _train(X8, phases, rng).label(X8cal, y8cal)
    conf, r = _evaluate(som08, X8t, y8t, "tab4.9", seed)
    confusion["tab4.9"] = conf
    rows.append({**r, "mu": 0.8, "clearance": 0.01})
    conf, r = _evaluate(som08, X8t, y8t, "tab4.11", seed, how="collective")
    confusion["tab4.11"] = conf
    rows.append({**r, "mu": 0.8, "clearance": 0.01})
    # retraining the first map at mu = 0.8 (Table 4.10, Fig. 4.16)
    retrain = []
    for steps in RETRAIN_STEPS:
        n = int(round(steps * sc.steps_factor))
        if n:
            re = _train(X8, [Phase(n, 0.001, 5)], rng, som.codebook_)
        else:  # the first map as it is, calibrated at mu = 0.8
            re = SOM(15, 10, topology="hexa", neighborhood="bubble").set_codebook(som.codebook_)
        re.label(X8cal, y8cal)
        conf, r = _evaluate(re, X8t, y8t, f"retrain-{steps}", seed)
        retrain.append({**r, "steps": steps})
        if steps == 20_000:
            confusion["tab4.10"] = conf
            rows.append({**r, "table": "tab4.10", "mu": 0.8, "clearance": 0.01})
    p6 = X8t[y8t == "p6"][:4]
    out = som08.collective_output(p6, 0.2)
    p6_outputs = pd.DataFrame({"input": [tuple(np.round(x, 2)) for x in p6],
                               **{s: out[:, k] for k, s in enumerate(som08.classes_)}})
    return {"confusion": confusion, "rates": rows, "retrain": retrain, "som": som,
            "som08": som08, "p6_outputs": p6_outputs}


def friction_runs(mode: str, seed: int, progress: bool = True) -> dict:
    """:func:`friction_experiments` over the mode's seeds: mean and sd confusion matrices, a
    tidy table of rates per seed, the retraining curve per seed, and the first seed's maps."""
    seed = check_seed(seed)
    seeds = [seed + k for k in range(scale(mode).n_seeds)]
    runs = map_tasks(functools.partial(friction_experiments, mode), seeds,
                     desc="Tables 4.1-4.11", progress=progress)
    tables = runs[0]["confusion"].keys()
    mean = {t: sum(r["confusion"][t] for r in runs) / len(runs) for t in tables}
    sd = {t: pd.concat([r["confusion"][t] for r in runs]).groupby(level=0, sort=False).std(
        ddof=1 if len(runs) > 1 else 0).reindex(mean[t].index) for t in tables}
    rates_df = pd.DataFrame([row for r in runs for row in r["rates"]])
    retrain_df = pd.DataFrame([{**row, "seed": s} for r, s in zip(runs, seeds)
                               for row in r["retrain"]])
    return {"mean": mean, "sd": sd, "rates": rates_df, "retrain": retrain_df,
            "first": runs[0], "seeds": seeds}


# ---------------------------------------------------------------------------- Sect. 4.5.4
def _table_4_15_seed(job):
    from replica.tasks.qualitative import sensor as qs
    s, sensor, n = job
    rng = np.random.default_rng([s, 415])
    sets = [_shuffled(*qs.sample(sensor, qs.PERCEPTION_STATES, n, rng), rng) for _ in range(3)]
    som = qs.train_som(*sets[0], random_state=rng, label_X=sets[1][0], label_y=sets[1][1])
    conf = qs.confusion(som, *sets[2])
    return som, conf, float(np.mean(som.classify(sets[2][0]) == sets[2][1])) * 100.0


def table_4_15(mode: str, seed: int, min_reaction: float = 0.0, progress: bool = True) -> dict:
    """Table 4.15: a 10x10 SOM trained, labelled and tested on three sets of 2,100 readings of
    the perception states P0-P6 (Sect. 4.5.4: weight 2 kgf, reactions 0-5 kgf, tilts 0-45
    degrees, no friction), over the mode's seeds. ``min_reaction`` raises the lower end of
    the reaction range (a sensitivity check; the thesis states 0).

    Returns the mean and sd confusion matrices, the accuracy per seed and the first map.
    """
    from replica.tasks.qualitative import sensor as qs

    sc = scale(mode)
    n = sc.n_perception
    sensor = qs.ForceSensor(min_reaction=min_reaction)
    confs, acc, first = [], [], None
    runs = map_tasks(_table_4_15_seed, [(s, sensor, n) for s in range(seed, seed + sc.n_seeds)],
                     desc="Table 4.15", progress=progress)
    for s, (som, conf, accuracy) in zip(range(seed, seed + sc.n_seeds), runs):
        confs.append(conf)
        acc.append({"seed": s, "accuracy": accuracy})
        first = first or {"som": som, "sensor": sensor}
    mean = sum(confs) / len(confs)
    sd = pd.concat(confs).groupby(level=0, sort=False).std(
        ddof=1 if len(confs) > 1 else 0).reindex(mean.index)
    return {"mean": mean, "sd": sd, "accuracy": pd.DataFrame(acc), "first": first}


# ---------------------------------------------------------------------------- figures
def draw_state(ax, task: PegHole, state: str, theta: float | None = None,
               position: float | None = None, *, arrows: bool = True, title: str | None = None,
               arrow_length: float = 0.5, xlim=(-1.9, 1.9), ylim=(-1.0, 2.5),
               peg_color: str = "#9ecae1", force_color: str = "crimson"):
    """Draw one pose of ``state`` (see :func:`configuration` for ``theta`` and ``position``):
    the hole material, the peg, the sensor ``S``, the contact points and, with ``arrows``, the
    frictionless reaction on the peg at each contact (an arrow from the material side to the
    contact point). ``title`` defaults to the state's name. Returns the configuration."""
    from matplotlib.patches import Polygon

    cfg = configuration(task, state, theta, position)
    half = task.hole_width / 2
    x0, x1 = xlim
    y0, _ = ylim
    far = 10.0 * max(abs(x0), abs(x1), abs(y0), 1.0)
    for sgn in (-1.0, 1.0):
        block = [(sgn * half, 0.0), (sgn * far, 0.0), (sgn * far, -far), (sgn * half, -far)]
        ax.add_patch(Polygon(block, closed=True, facecolor="0.82", edgecolor="0.25", lw=1.2,
                             hatch="///", zorder=1))
    corners = peg_corners(task, cfg["theta"], cfg["BL"])
    ax.add_patch(Polygon(corners, closed=True, facecolor=peg_color, edgecolor="k", lw=1.2,
                         zorder=2))
    S = sensor_point(task, cfg["theta"], cfg["BL"])
    ax.plot(*S, "s", color="k", ms=5, zorder=3)
    ax.annotate("S", S, xytext=(4, 4), textcoords="offset points", fontsize=8)
    for P, nrm in zip(cfg["points"], cfg["normals"]):
        if arrows:
            ax.annotate("", xy=P, xytext=P - arrow_length * nrm, zorder=4,
                        arrowprops={"arrowstyle": "-|>", "color": force_color, "lw": 2.0,
                                    "mutation_scale": 14, "shrinkA": 0, "shrinkB": 0})
        ax.plot(*P, "o", color=force_color, ms=5, zorder=5)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(state if title is None else title)
    ax.text(0.03, 0.96, f"θ = {np.rad2deg(cfg['theta']):.1f}°", transform=ax.transAxes,
            ha="left", va="top", fontsize=8)
    return cfg


def draw_states(task: PegHole, states, thetas=None, positions=None, *, ncols: int = 3,
                titles=None, panel_size=(2.8, 2.9), suptitle: str | None = None, **kw):
    """A grid of :func:`draw_state` panels, one per state; ``thetas`` (radians) and
    ``positions`` per panel (None: defaults). Returns the Figure."""
    import matplotlib.pyplot as plt

    names = check_states(states)
    ncols = check_count(ncols, "ncols")
    k = len(names)
    thetas = [None] * k if thetas is None else list(thetas)
    positions = [None] * k if positions is None else list(positions)
    titles = [None] * k if titles is None else list(titles)
    for name, seq in (("thetas", thetas), ("positions", positions), ("titles", titles)):
        if len(seq) != k:
            raise ValueError(f"{name} must have one entry per state ({k}), got {len(seq)}")
    ncols = min(ncols, k)
    nrows = -(-k // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(panel_size[0] * ncols,
                                                     panel_size[1] * nrows), squeeze=False)
    for ax, s, t, p, ti in zip(axes.flat, names, thetas, positions, titles):
        draw_state(ax, task, s, t, p, title=ti, **kw)
    for ax in list(axes.flat)[k:]:
        ax.set_axis_off()
    if suptitle:
        fig.suptitle(suptitle)
    fig.tight_layout()
    return fig


def figure_4_1(task: PegHole | None = None, sequence=FIG_4_1_SEQUENCE):
    """Fig. 4.1: a sequence of contacts during an insertion (default p4 -> p2 -> p3 -> p5 ->
    p6, :data:`FIG_4_1_SEQUENCE`), with the reaction forces on the peg."""
    task = PegHole() if task is None else task
    check_task(task)
    states = [s for s, _, _ in sequence]
    thetas = [np.deg2rad(t) if t is not None else None for _, t, _ in sequence]
    positions = [p for _, _, p in sequence]
    titles = [f"{i + 1}. {s}" for i, s in enumerate(states)]
    return draw_states(task, states, thetas, positions, ncols=len(states), titles=titles,
                       suptitle="Sequence of contacts during an insertion: "
                                + " → ".join(states)
                                + f" (clearance {100 * task.clearance:g}%)")


def figure_4_2(task: PegHole | None = None):
    """Fig. 4.2: the six contact states p1-p6 (2 x 3), each at the middle of its tilt range."""
    task = PegHole() if task is None else task
    check_task(task)
    return draw_states(task, STATES, ncols=3,
                       suptitle=f"Contact states of the 2-D peg (clearance "
                                f"{100 * task.clearance:g}%, h = {task.height_ratio:g} w)")
