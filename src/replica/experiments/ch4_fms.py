"""Chapter 4, Sect. 4.4: monitoring tool insertions in a flexible manufacturing cell with SOMs.

The thesis's recordings are lost; the insertions come from the simulated stand-in
:mod:`replica.tasks.fms`. One function per figure or experiment:

* :func:`figure_4_23`: one insertion into the machining centre's exchanger per offset 0, +1, +2,
  +3 mm (the six raw signals).
* :func:`machining_centre` (Figs. 4.24, 4.25): the 14x8 hexagonal bubble map (ordering 4,000
  steps, eta 0.2, r 8; tuning 40,000, eta 0.04, r 3) trained on six insertions per offset of 100
  samples each, its partition and the summed activations with the winner trajectories.
* :func:`pallet` (Figs. 4.26-4.30): the 11x9 map (ordering 4,000, eta 0.2, r 9; tuning 40,000,
  eta 0.04, r 3) and the 22x15 map (eta 0.2, r 15; eta 0.04, r 5; the thesis gives no step counts:
  4,000 and 40,000 as for the others) trained on the pallet's insertions with offsets -4, -3, -2,
  -1, 0, +1, +3, +4 mm (the thesis's list, without +2), 55 samples each; the snapshots of
  Fig. 4.28; the unknown-state warning of Eq. 4.3 on offsets along OX; how soon after the contact
  a nearest-trajectory classifier names the offset.
* :func:`pallet_runs`: the pallet experiment over the mode's seeds (the claims' spread).

Every sample is labelled ``"B"`` before the contact (detected on the normal force), ``"E"`` after
the release and by its offset (``"+1"``, ``"0"``, ``"-3"``) in between. A unit belongs to the
region whose samples activate it most on average (Eq. 4.1, sigma = 0.5; Sect. 4.4.2).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pandas as pd
from tqdm.auto import tqdm

from replica._validation import check_seed
from replica.experiments import map_tasks, pick_scale
from replica.learning.som import SOM, Phase
from replica.tasks import fms

__all__ = ["Scale", "SCALES", "scale", "MAPS", "offset_label", "figure_4_23", "dataset",
           "train_map", "partition", "summed_activation", "snapshots", "detection_table",
           "unknown_state_table", "machining_centre", "pallet", "pallet_runs", "SIGMA",
           "UNKNOWN_CONDITIONS", "UNKNOWN_QUANTILE", "progression"]


@dataclass(frozen=True)
class Scale:
    repeats: int          # training insertions per offset (thesis: six)
    test_repeats: int     # new insertions per offset for the tests
    steps_factor: float   # smoke runs shorten every training phase
    n_seeds: int


SCALES = {
    "smoke": Scale(repeats=2, test_repeats=1, steps_factor=0.05, n_seeds=1),
    "quick": Scale(repeats=6, test_repeats=3, steps_factor=1.0, n_seeds=2),
    "full": Scale(repeats=6, test_repeats=6, steps_factor=1.0, n_seeds=5),
}


def scale(mode: str) -> Scale:
    """The scale of ``mode`` (smoke, quick or full)."""
    return pick_scale(SCALES, mode)


#: map sizes (xdim, ydim) and training phases of Sect. 4.4
MAPS = {
    "14x8": (14, 8, (Phase(4000, 0.2, 8), Phase(40_000, 0.04, 3))),
    "11x9": (11, 9, (Phase(4000, 0.2, 9), Phase(40_000, 0.04, 3))),
    "22x15": (22, 15, (Phase(4000, 0.2, 15), Phase(40_000, 0.04, 5))),
}
#: Eq. 4.1's width for the activation patterns (Fig. 4.24: sigma = 0.5)
SIGMA = 0.5
#: Eq. 4.3's threshold mu: this quantile of the trained samples' distances to their winners
UNKNOWN_QUANTILE = 0.99
#: error types for the unknown-state test: (name, (dx, dy, dz) mm, in the training set's kind?)
UNKNOWN_CONDITIONS = (
    ("trained offsets (new runs)", None, True),
    ("OZ +2 mm", (0.0, 0.0, 2.0), True),
    ("OZ -2 mm", (0.0, 0.0, -2.0), True),
    ("OX +2 mm", (2.0, 0.0, 0.0), False),
    ("OX -2 mm", (-2.0, 0.0, 0.0), False),
    ("OX -2 mm, OY +1 mm", (-2.0, 1.0, 0.0), False),
    ("OX -1 mm, OY -2 mm", (-1.0, -2.0, 0.0), False),
)


def offset_label(dy: float) -> str:
    """``"0"``, ``"+1"``, ``"-3"``: the region label of an OY offset (mm)."""
    if dy == 0:
        return "0"
    return f"{dy:+g}"


def _scaled(phases, factor):
    return [Phase(max(2, int(round(p.rlen * factor))), p.alpha, p.radius) for p in phases]


# ---------------------------------------------------------------------------- data
@lru_cache(maxsize=16)
def _runs(variant: str, offsets: tuple, repeats: int, seed: int) -> tuple:
    cell = fms.ToolInsertionCell(variant, seed=seed)
    return tuple(cell.runs(offsets, repeats=repeats, seed=seed))


def dataset(variant: str, offsets, repeats: int, seed: int) -> dict:
    """``repeats`` simulated insertions per offset, stacked for the map.

    Returns ``runs`` (the :class:`replica.tasks.fms.Insertion` objects), ``labels`` (the offset
    label of each run), ``X`` (all samples' unit-length features), ``y`` (their region labels: B, E
    or the offset), ``run`` (the run index of each sample) and ``seated`` (share of seated runs per
    label).
    """
    offsets = tuple(offsets)
    runs = _runs(variant, offsets, repeats, seed)
    labels = []
    for off in offsets:
        dy = off if np.ndim(off) == 0 else off[1]
        labels += [offset_label(float(dy))] * repeats
    X = np.vstack([r.features for r in runs])
    y = np.concatenate([r.region_labels(lab) for r, lab in zip(runs, labels)])
    run = np.concatenate([np.full(r.n_samples, k) for k, r in enumerate(runs)])
    seated = pd.Series([r.seated for r in runs], index=labels).groupby(level=0).mean()
    return {"runs": list(runs), "labels": labels, "X": X, "y": y, "run": run,
            "seated": seated, "variant": variant}


def figure_4_23(mode: str, seed: int) -> dict:
    """Fig. 4.23: one insertion into the machining centre's exchanger for each offset (the
    filtered signals, weight included), ``{label: Insertion}``."""
    seed = check_seed(seed)
    scale(mode)
    offsets = fms.CLAMPS["machining_centre"].offsets_mm
    data = dataset("machining_centre", offsets, 1, seed + 7)
    return dict(zip(data["labels"], data["runs"]))


# ---------------------------------------------------------------------------- maps
def train_map(X, size: str, seed: int, steps_factor: float = 1.0) -> SOM:
    """A map of :data:`MAPS` (hexagonal, bubble, random initial values) trained on ``X``."""
    if size not in MAPS:
        raise ValueError(f"unknown map size {size!r}; expected one of {sorted(MAPS)}")
    xdim, ydim, phases = MAPS[size]
    return SOM(xdim, ydim, topology="hexa", neighborhood="bubble",
               phases=_scaled(phases, steps_factor), order="shuffle",
               random_state=np.random.default_rng([seed, xdim, ydim])).fit(X)


def partition(som: SOM, X, y, sigma: float = SIGMA) -> tuple[np.ndarray, np.ndarray]:
    """``(classes, unit_class)``: every unit goes to the class whose samples activate it most
    on average (Sect. 4.4.2: "a unit is labeled with an offset when its activation with samples
    of such offset is greater than with the others")."""
    classes, A = som.mean_activation(X, y, sigma)
    return classes, np.argmax(A, axis=0)


def summed_activation(som: SOM, run: fms.Insertion, sigma: float = SIGMA) -> np.ndarray:
    """The activations (Eq. 4.1) of every unit summed over a whole insertion, scaled to [0, 1]
    (the brightest unit 1), with the winner of every sample: ``(values, winners)``."""
    a = som.activations(run.features, sigma).sum(axis=0)
    a = (a - a.min()) / max(a.max() - a.min(), 1e-12)
    return a, som.winners(run.features)


def snapshots(som: SOM, runs: dict, after_contact=(1, 3, 6, 12), sigma: float = SIGMA) -> dict:
    """Fig. 4.28: the instantaneous activation (Eq. 4.1) at some samples after the contact,
    ``{label: array (len(after_contact), n_units)}``."""
    out = {}
    for label, run in runs.items():
        c = run.contact_index or 0
        idx = [min(c + k - 1, run.n_samples - 1) for k in after_contact]
        out[label] = som.activations(run.features[idx], sigma)
    return out


def _trajectory(som: SOM, run: fms.Insertion) -> np.ndarray:
    """The lattice positions of the winners from the contact to the release."""
    c = run.contact_index if run.contact_index is not None else run.release_index
    w = som.winners(run.features[c:max(run.release_index, c + 1)])
    return som.positions()[w]


def _nearest_labels(test_traj, train_trajs, train_labels, k: int) -> str:
    """The label of the training trajectory nearest to the first ``k`` winners of a test run
    (mean lattice distance between winners at the same sample after the contact)."""
    best, lab = np.inf, None
    for tr, label in zip(train_trajs, train_labels):
        a = test_traj[:k]
        b = tr[np.minimum(np.arange(len(a)), len(tr) - 1)]
        d = float(np.sqrt(((a - b) ** 2).sum(1)).mean())
        if d < best:
            best, lab = d, label
    return lab


def detection_table(som: SOM, train: dict, test: dict, correct: str = "0",
                    sample_period: float | None = None) -> pd.DataFrame:
    """Beyond the thesis: per offset, how many samples after the contact a nearest-trajectory
    classifier on the map needs to name the offset (and to tell it from a correct insertion).

    For a new run, the winners from the contact on are compared sample by sample with those of
    every training run (aligned at their contacts); the first ``k`` winners give the label of the
    nearest training run. *Samples to name* is the smallest ``k`` from which the answer stays the
    run's own offset until the release (NaN: never); *samples to tell from correct* the smallest
    ``k`` from which it stays different from ``correct`` (for the correct offset itself, the
    samples to name it).
    """
    trajs = [_trajectory(som, r) for r in train["runs"]]
    rows = []
    for run, label in zip(test["runs"], test["labels"]):
        t = _trajectory(som, run)
        answers = [_nearest_labels(t, trajs, train["labels"], k) for k in range(1, len(t) + 1)]
        ok = np.array([a == label for a in answers])
        tell = ok if label == correct else np.array([a != correct for a in answers])
        rows.append({"offset": label, "named": _stays_true(ok), "told": _stays_true(tell),
                     "final": answers[-1] if answers else None, "contact_samples": len(t)})
    df = pd.DataFrame(rows)
    g = df.groupby("offset", sort=False)
    out = pd.DataFrame({
        "runs": g.size(),
        "named at the end (%)": g.apply(lambda d: 100.0 * np.mean(d.final == d.name),
                                        include_groups=False),
        "samples to name (median)": g.named.median(),
        "samples to name (max)": g.named.max(),
        "samples to tell from correct (median)": g.told.median(),
        "samples to tell from correct (max)": g.told.max(),
        "samples contact to release": g.contact_samples.median(),
    })
    if sample_period is not None:
        out["seconds to name (median)"] = out["samples to name (median)"] * sample_period
    order = sorted(out.index, key=lambda s: float(s))
    return out.loc[order].rename_axis("offset (mm)").reset_index()


def _stays_true(flags: np.ndarray) -> float:
    """The 1-based sample from which ``flags`` stay True to the end; NaN if the last is False."""
    if len(flags) == 0 or not flags[-1]:
        return float("nan")
    bad = np.flatnonzero(~flags)
    return float(bad[-1] + 2) if len(bad) else 1.0


def unknown_state_table(som: SOM, train: dict, extra: dict,
                        quantile: float = UNKNOWN_QUANTILE) -> tuple[float, pd.DataFrame]:
    """Eq. 4.3: ``mu`` is the ``quantile`` of the training samples' distances to their winners;
    per condition, the share of samples between contact and release whose winner lies farther
    than ``mu`` (an unknown-state warning). ``extra`` maps a condition name to
    ``(runs, in_training_kind)``.

    Beside the share, what decides it: the median and the largest of those samples' winner
    distances as multiples of ``mu`` (a warning is a ratio above 1), and the mean of the raw
    signals ``Fx`` (N, the up-down axis, where the weight reads) and ``Fz`` (N, the approach
    axis) over the same samples."""
    _, dist = som.winner_distances(train["X"])
    mu = float(np.quantile(dist, quantile))
    rows = []
    for name, (runs, known) in extra.items():
        flags, ratios, wrenches = [], [], []
        for r in runs:
            c = r.contact_index if r.contact_index is not None else r.release_index
            x = r.features[c:r.release_index]
            if len(x):
                flags.append(som.unknown_state(x, mu))
                ratios.append(som.winner_distances(x)[1] / mu)
                wrenches.append(r.wrench[c:r.release_index])
        f = np.concatenate(flags) if flags else np.array([], bool)
        ratio = np.concatenate(ratios) if ratios else np.array([])
        w = np.vstack(wrenches) if wrenches else np.full((1, 6), np.nan)
        seated = np.mean([r.seated for r in runs])
        rows.append({"condition": name, "error type in training": known, "runs": len(runs),
                     "samples": len(f), "unknown (%)": 100.0 * f.mean() if len(f) else np.nan,
                     "distance / mu (median)": float(np.median(ratio)) if len(ratio) else np.nan,
                     "distance / mu (max)": float(ratio.max()) if len(ratio) else np.nan,
                     "Fx in contact (N)": float(np.mean(w[:, 0])),
                     "Fz in contact (N)": float(np.mean(w[:, 2])),
                     "seated (%)": 100.0 * seated})
    return mu, pd.DataFrame(rows)


# ---------------------------------------------------------------------------- experiments
def machining_centre(mode: str, seed: int) -> dict:
    """Figs. 4.24-4.25: the 14x8 map of the machining centre's insertions (0, +1, +2, +3 mm).

    Returns the map, the training data, one new run per offset (``examples``), the partition
    ``(classes, unit_class)``, the mean lattice row of each offset's winners (``rows``, the
    progression of Fig. 4.24) and the detection table.
    """
    seed = check_seed(seed)
    sc = scale(mode)
    offsets = fms.CLAMPS["machining_centre"].offsets_mm
    train = dataset("machining_centre", offsets, sc.repeats, seed)
    test = dataset("machining_centre", offsets, sc.test_repeats, seed + 1000)
    som = train_map(train["X"], "14x8", seed, sc.steps_factor)
    classes, unit_class = partition(som, train["X"], train["y"])
    pos = som.positions()
    w = som.winners(train["X"])
    rows = {lab: float(pos[w[train["y"] == lab], 1].mean()) for lab in map(offset_label, offsets)}
    cx = {lab: float(pos[w[train["y"] == lab], 0].mean()) for lab in map(offset_label, offsets)}
    examples = {lab: r for lab, r in zip(test["labels"], test["runs"])}
    cl = fms.CLAMPS["machining_centre"]
    period = cl.window_s / cl.n_samples
    return {"som": som, "train": train, "test": test, "examples": examples,
            "classes": classes, "unit_class": unit_class, "centroids": pd.DataFrame(
                {"x": cx, "y": rows}), "detection": detection_table(
                som, train, test, sample_period=period)}


def progression(centroids: pd.DataFrame) -> tuple[bool, float]:
    """Whether the offsets' winner centroids lie in order along the line from the first to the
    last offset's centroid (their projections strictly increasing), and the smallest step."""
    c = centroids.to_numpy()
    axis = c[-1] - c[0]
    p = (c - c[0]) @ axis / max(float(axis @ axis), 1e-12)
    steps = np.diff(p)
    return bool(np.all(steps > 0)), float(steps.min())


def pallet(mode: str, seed: int, progress: bool = False) -> dict:
    """Figs. 4.26-4.30 for one seed: the 11x9 and the 22x15 maps of the pallet's insertions.

    Returns, per map size, the map, its partition and the offsets owning at least one unit;
    the training and test data; the snapshots' runs (+3, 0, -3 mm); the detection table
    (22x15 map); the unknown-state threshold and table (22x15 map); the share of seated runs.
    """
    seed = check_seed(seed)
    sc = scale(mode)
    clamp = fms.CLAMPS["pallet"]
    offsets = clamp.offsets_mm
    train = dataset("pallet", offsets, sc.repeats, seed)
    test = dataset("pallet", offsets + (2.0,), sc.test_repeats, seed + 1000)
    keep = [i for i, lab in enumerate(test["labels"]) if lab != "+2"]
    test_known = {"runs": [test["runs"][i] for i in keep],
                  "labels": [test["labels"][i] for i in keep]}
    labels = [offset_label(o) for o in offsets]
    maps = {}
    for size in ("11x9", "22x15"):
        som = train_map(train["X"], size, seed, sc.steps_factor)
        classes, unit_class = partition(som, train["X"], train["y"])
        owned = {c for c in classes[np.unique(unit_class)] if c in labels}
        maps[size] = {"som": som, "classes": classes, "unit_class": unit_class,
                      "owned": sorted(owned, key=float),
                      "merged": [lab for lab in labels if lab not in owned]}
    big = maps["22x15"]["som"]
    period = clamp.window_s / clamp.n_samples
    detect = detection_table(big, train, test_known, sample_period=period)
    detect_small = detection_table(maps["11x9"]["som"], train, test_known,
                                   sample_period=period)
    cell = fms.ToolInsertionCell("pallet", seed=seed + 2000)
    extra = {UNKNOWN_CONDITIONS[0][0]: (test_known["runs"], True)}
    for name, off, known in tqdm(UNKNOWN_CONDITIONS[1:], desc="Eq. 4.3 conditions",
                                 disable=not progress):
        extra[name] = (cell.runs([off], repeats=sc.test_repeats, seed=seed + 3000), known)
    mu, unknown = unknown_state_table(big, train, extra)
    examples = {}
    for lab, r in zip(test["labels"], test["runs"]):
        examples.setdefault(lab, r)
    return {"maps": maps, "train": train, "test": test, "examples": examples,
            "snapshot_runs": {k: examples[k] for k in ("+3", "0", "-3")},
            "detection": detect, "detection_11x9": detect_small, "mu": mu,
            "unknown": unknown, "seated": train["seated"], "sample_period": period}


def pallet_runs(mode: str, seed: int, progress: bool = True) -> dict:
    """:func:`pallet` over the mode's seeds: one row per seed with the claims' quantities
    (offsets owning a region on each map, samples to tell +-3 mm from a correct insertion,
    unknown-state shares of the trained offsets and of OX -2 and +2 mm, with the median winner
    distance over ``mu`` of the latter two), and the first seed's full result."""
    seed = check_seed(seed)
    seeds = [seed + k for k in range(scale(mode).n_seeds)]
    rows, first = [], None
    results = map_tasks(functools.partial(pallet, mode), seeds, desc="Sect. 4.4 pallet",
                        progress=progress)
    for s, r in zip(seeds, results):
        first = first or r
        d = r["detection"].set_index("offset (mm)")
        u = r["unknown"].set_index("condition")
        rows.append({
            "seed": s,
            "owned 11x9": len(r["maps"]["11x9"]["owned"]),
            "owned 22x15": len(r["maps"]["22x15"]["owned"]),
            "merged 11x9": " ".join(r["maps"]["11x9"]["merged"]),
            "merged 22x15": " ".join(r["maps"]["22x15"]["merged"]),
            "tell +3 (max)": d.loc["+3", "samples to tell from correct (max)"],
            "tell -3 (max)": d.loc["-3", "samples to tell from correct (max)"],
            "unknown trained (%)": u.loc[UNKNOWN_CONDITIONS[0][0], "unknown (%)"],
            "unknown OX -2 (%)": u.loc["OX -2 mm", "unknown (%)"],
            "unknown OX +2 (%)": u.loc["OX +2 mm", "unknown (%)"],
            "distance / mu OX -2 (median)": u.loc["OX -2 mm", "distance / mu (median)"],
            "distance / mu OX +2 (median)": u.loc["OX +2 mm", "distance / mu (median)"],
        })
    return {"per_seed": pd.DataFrame(rows), "first": first, "seeds": seeds,
            "n_offsets": len(fms.CLAMPS["pallet"].offsets_mm)}
