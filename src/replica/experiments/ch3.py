"""Chapter 3 experiments, first half: SOM and MSOM classification (thesis Sect. 3.2).

One function per thesis artifact:

* :func:`figure_3_2` -- the 1-D class densities of the two-class problems and their optimal
  (Bayes) boundaries;
* :func:`figure_3_3_maps` -- the 2-D easy problem's data and the two class maps of an MSOM;
* :func:`table_3_1` -- theory / one calibrated SOM / MSOM(1) / MSOM(2), plus the replica's own
  LVQ1 and MLP baselines, for the easy and hard problems with d = 2, 4, 6;
* :func:`sonar` -- mines vs rocks: two 6x6 maps (separate and joint labelling) and one 12x6 map;
* :func:`table_3_2` -- vowels: eleven 3x3 maps vs one 100-unit map, and the nearest neighbour.

Every function takes ``mode`` ("smoke", "quick" or "full": how many seeds and how much data) and
a base ``seed``; run ``k`` uses seed ``seed + k``. Results are tidy pandas DataFrames with one row
per run, and a summary helper gives mean and standard deviation over seeds.

Parameters the thesis states are used as stated (map sizes, 2000 samples per class, 25 epochs,
500 and 2200 epochs). Those it leaves open are set here once, for every experiment (see
:data:`SCHEDULE`), from the recipe the thesis prints for its maps of chapters 4 and 5: an
ordering phase over the first 1/11 of the steps (alpha 0.2, radius the shorter side of the map)
and a fine-tuning phase over the rest (alpha 0.04, radius a third of the shorter side, at least
1), samples drawn in a new random order each epoch.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
from sklearn.exceptions import ConvergenceWarning
from tqdm.auto import tqdm

from replica import datasets
from replica._validation import check_seed
from replica.experiments import map_tasks, pick_scale
from replica.learning.baselines import LVQ1Classifier, backprop_classifier
from replica.learning.msom import MultiSOMClassifier
from replica.learning.som import SOM, EpochSchedule

__all__ = ["Scale", "SCALES", "SCHEDULE", "MAP_SIDE", "figure_3_2", "figure_3_3_maps",
           "table_3_1", "summarise_table_3_1", "table_3_1_order_claims", "cell_stats",
           "cited_table_3_1", "sonar", "table_3_2", "nearest_neighbour_vowel", "summarise",
           "ONE_SOM_DOUBLE", "SCHEDULE_VARIANTS", "schedule_sensitivity"]

#: Side of the square class maps of Table 3.1, by dimension (Sect. 3.2.3: 6x6, 8x8, 10x10).
MAP_SIDE = {2: 6, 4: 8, 6: 10}

#: Table 3.1's sensitivity column: a single calibrated SOM with the units of both class maps
ONE_SOM_DOUBLE = "One SOM (2x units)"

#: The training schedule chapter 3 leaves open, shared by all its maps: the recipe the thesis
#: prints for its other maps (see :class:`replica.learning.som.EpochSchedule`).
SCHEDULE = dict(ordering_fraction=1 / 11, ordering_alpha=0.2, tuning_alpha=0.04)


@dataclass(frozen=True)
class Scale:
    """How much of an experiment a mode runs."""

    n_seeds: int
    n_per_class: int = 2000  # Table 3.1, train and test sets each
    epochs_25: float = 25  # Table 3.1 (Sect. 3.2.3)
    epochs_sonar: float = 500  # Sect. 3.2.4
    epochs_vowel: float = 2200  # Sect. 3.2.4
    dims: tuple = (2, 4, 6)


SCALES = {
    "smoke": Scale(n_seeds=1, n_per_class=200, epochs_25=5, epochs_sonar=20, epochs_vowel=40,
                   dims=(2,)),
    "quick": Scale(n_seeds=2),
    "full": Scale(n_seeds=10),
}


def scale(mode: str) -> Scale:
    """The scale of ``mode`` (smoke, quick or full)."""
    return pick_scale(SCALES, mode)


def schedule(epochs: float) -> EpochSchedule:
    """The chapter's two-phase schedule for a training length of ``epochs``."""
    return EpochSchedule(epochs, **SCHEDULE)


def _seeds(mode, seed):
    return [seed + k for k in range(scale(mode).n_seeds)]


# ---------------------------------------------------------------------------- Fig. 3.2
def figure_3_2(x=None) -> dict:
    """Prior-weighted 1-D densities of both classes and the Bayes boundaries, per problem.

    Returns ``{problem: {"x", "p0", "p1", "boundaries", "bayes_error"}}`` for "easy" and "hard".
    """
    from scipy.stats import norm

    x = np.linspace(-6, 8, 1401) if x is None else np.asarray(x, float)
    out = {}
    for problem, mu in (("easy", 2.32), ("hard", 0.0)):
        out[problem] = {
            "x": x,
            "p0": 0.5 * norm.pdf(x, 0.0, 1.0),
            "p1": 0.5 * norm.pdf(x, mu, 2.0),
            "boundaries": np.asarray(datasets.bayes_boundaries_1d(problem)),
            "bayes_error": datasets.bayes_error(problem, 1),
        }
    return out


# ---------------------------------------------------------------------------- Fig. 3.3
def figure_3_3_maps(mode: str = "full", seed: int = 0) -> dict:
    """The 2-D easy problem's training data and the MSOM class maps trained on it."""
    seed = check_seed(seed)
    sc = scale(mode)
    X, y = datasets.kohonen_two_class("easy", 2, sc.n_per_class, random_state=seed)
    side = MAP_SIDE[2]
    clf = MultiSOMClassifier(side, side, phases=schedule(sc.epochs_25), random_state=seed)
    clf.fit(X, y)
    return {"X": X, "y": y, "maps": clf.maps_, "classifier": clf}


# ---------------------------------------------------------------------------- Table 3.1
def _label_accuracy(som, X, y) -> float:
    """Accuracy of a calibrated SOM's nearest-labelled-unit classification."""
    return float(np.mean(som.predict_label(X) == np.asarray(y)))


def _two_class_run(problem, d, seed, sc, baselines):
    rng = np.random.default_rng(seed)
    train_seed, test_seed, model_seed = rng.spawn(3)
    X, y = datasets.kohonen_two_class(problem, d, sc.n_per_class, random_state=train_seed)
    Xt, yt = datasets.kohonen_two_class(problem, d, sc.n_per_class, random_state=test_seed)
    side = MAP_SIDE[d]
    sch = schedule(sc.epochs_25)
    s_msom, s_one, s_lvq, s_mlp = model_seed.spawn(4)
    rows = []

    def add(method, acc, units):
        rows.append({"problem": problem, "d": d, "seed": seed, "method": method,
                     "error": 100.0 * (1.0 - acc), "units": units})

    msom = MultiSOMClassifier(side, side, phases=sch, random_state=s_msom).fit(X, y)
    add("MSOM(2)", msom.score(Xt, yt), 2 * side * side)
    add("MSOM(1)", msom.relabel(X, y, "separate").score(Xt, yt), 2 * side * side)
    s_double, s_one = s_one.spawn(2)
    one = SOM(side, side, phases=sch, random_state=s_one).fit(X).label(X, y)
    add("One SOM", _label_accuracy(one, Xt, yt), side * side)
    double = SOM(2 * side, side, phases=sch, random_state=s_double).fit(X).label(X, y)
    add(ONE_SOM_DOUBLE, _label_accuracy(double, Xt, yt), 2 * side * side)
    if baselines:
        lvq = LVQ1Classifier(random_state=s_lvq).fit(X, y)
        add("LVQ1 (replica)", lvq.score(Xt, yt), 5 * d)
        with warnings.catch_warnings():  # 100 epochs by protocol, converged or not
            warnings.filterwarnings("ignore", category=ConvergenceWarning)
            mlp = backprop_classifier(random_state=int(s_mlp.integers(2**31))).fit(X, y)
        add("BP (replica)", mlp.score(Xt, yt), 8)
    return rows


def table_3_1(mode: str = "full", seed: int = 0, *, baselines: bool = True,
              progress: bool = True) -> pd.DataFrame:
    """Test error (%) of every method on the easy and hard problems, one row per run.

    Per run: 2000 training and 2000 test samples per class (fresh, from the run's seed); one
    SOM per class of size 6x6, 8x8 or 10x10 for d = 2, 4, 6, trained 25 epochs on its class and
    labelled separately (MSOM(1)) or jointly (MSOM(2)); one calibrated SOM of the size the text
    states ("The studied size is 6x6, 8x8, and 10x10"), trained 25 epochs on all data and
    labelled by hit counts (and, as a sensitivity check, one with as many units as both class
    maps together, ``2 side x side``: ``ONE_SOM_DOUBLE``); and, with ``baselines``, the
    replica's LVQ1 (5d codebook vectors) and the backpropagation network with 8 hidden units,
    in place of the values Kohonen et al. (1988) report.
    """
    seed = check_seed(seed)
    sc = scale(mode)
    jobs = [(p, d, s, sc, baselines) for p in ("easy", "hard") for d in sc.dims
            for s in _seeds(mode, seed)]
    rows = [r for out in map_tasks(_two_class_job, jobs, desc="Table 3.1", progress=progress)
            for r in out]
    df = pd.DataFrame(rows)
    theory = pd.DataFrame([{"problem": p, "d": d, "seed": -1, "method": "Theory",
                            "error": 100.0 * datasets.bayes_error(p, d), "units": 0}
                           for p in ("easy", "hard") for d in sc.dims])
    return pd.concat([theory, df], ignore_index=True)


def _two_class_job(job):
    return _two_class_run(*job)


def summarise(runs: pd.DataFrame, by: list[str], value: str) -> pd.DataFrame:
    """Mean, standard deviation and count of ``value`` over seeds, grouped by ``by``."""
    g = runs.groupby(by, sort=False)[value]
    return g.agg(mean="mean", std="std", n="count").reset_index()


TABLE_3_1_COLUMNS = ["Theory", "One SOM", "MSOM(1)", "MSOM(2)", "BP (replica)",
                     "LVQ1 (replica)", ONE_SOM_DOUBLE]

#: Claim-id keys of the Table 3.1 methods (``c3.1-<key>-<problem>-d<d>``).
TABLE_3_1_CLAIM_KEYS = {"Theory": "theory", "One SOM": "onesom", "MSOM(1)": "msom1",
                        "MSOM(2)": "msom2", "BP (replica)": "bp", "LVQ1 (replica)": "lvq"}


def cited_table_3_1(thesis: pd.DataFrame, method: str, problem: str, d: int) -> float:
    """The thesis's printed Table 3.1 value of ``method`` (NaN where the text is garbled)."""
    cid = f"c3.1-{TABLE_3_1_CLAIM_KEYS[method]}-{problem}-d{d}"
    return float(thesis.loc[cid, "thesis"]) if cid in thesis.index else float("nan")


def summarise_table_3_1(runs: pd.DataFrame, thesis: pd.DataFrame | None = None) -> pd.DataFrame:
    """Table 3.1 laid out as in the thesis: one row per (problem, d), mean and std per method.

    With ``thesis`` (the claims table indexed by id), the cited BP and LVQ columns of the thesis
    are set beside the replica's own baselines.
    """
    s = summarise(runs, ["problem", "d", "method"], "error").set_index(
        ["problem", "d", "method"])
    keys = list(dict.fromkeys(zip(runs["problem"], runs["d"])))
    out = []
    for problem, d in keys:
        row = {"problem": problem, "d": d}
        for m in TABLE_3_1_COLUMNS:
            if (problem, d, m) in s.index:
                row[m] = s.loc[(problem, d, m), "mean"]
                if m != "Theory":
                    row[f"{m} sd"] = s.loc[(problem, d, m), "std"]
        row["seeds"] = int(s.loc[(problem, d, "MSOM(2)"), "n"])
        if thesis is not None:
            row["BP cited"] = cited_table_3_1(thesis, "BP (replica)", problem, d)
            row["LVQ cited"] = cited_table_3_1(thesis, "LVQ1 (replica)", problem, d)
        out.append(row)
    return pd.DataFrame(out)


def cell_stats(runs: pd.DataFrame, problem: str, d: int, method: str) -> tuple[float, float, int]:
    """Mean, standard deviation (0 for one run) and count of a Table 3.1 cell."""
    sel = runs[(runs.problem == problem) & (runs.d == d) & (runs.method == method)]["error"]
    return float(sel.mean()), float(sel.std()) if len(sel) > 1 else 0.0, len(sel)


def table_3_1_order_claims(runs: pd.DataFrame, thesis: pd.DataFrame) -> dict:
    """The qualitative claims of Sect. 3.2.3, judged on the replica's mean errors.

    Returns ``{claim id: (bool, note)}``:

    * ``c3.1-order-onesom-degrades``: in the easy problem the one-SOM error at d = 6 is not
      below that at d = 2, while both MSOM errors are below theirs;
    * ``c3.1-order-msom2-le-msom1``: MSOM(2) <= MSOM(1) at every d of the easy problem;
    * ``c3.1-order-msom-close-hard``: MSOM(2) at hard d = 2 within 3 points of the cited BP and
      LVQ errors.
    """
    dims = sorted(set(runs.d))
    easy = {m: [cell_stats(runs, "easy", d, m)[0] for d in dims]
            for m in ("One SOM", "MSOM(1)", "MSOM(2)")}
    out = {}
    fmt = lambda v: ", ".join(f"{x:.1f}" for x in v)  # noqa: E731
    if len(dims) > 1:
        degrades = easy["One SOM"][-1] >= easy["One SOM"][0]
        falls = all(easy[m][-1] < easy[m][0] for m in ("MSOM(1)", "MSOM(2)"))
        text = (f"easy, d = {dims}: one SOM {fmt(easy['One SOM'])}; MSOM(1) "
                f"{fmt(easy['MSOM(1)'])}; MSOM(2) {fmt(easy['MSOM(2)'])}")
        if (runs.method == ONE_SOM_DOUBLE).any():
            double = [cell_stats(runs, "easy", d, ONE_SOM_DOUBLE)[0] for d in dims]
            text += f"; one SOM with 2x the units {fmt(double)}"
        out["c3.1-order-onesom-degrades"] = (bool(degrades and falls), text)
    le = all(a <= b for a, b in zip(easy["MSOM(2)"], easy["MSOM(1)"]))
    out["c3.1-order-msom2-le-msom1"] = (
        bool(le), f"easy, d = {dims}: MSOM(2) {fmt(easy['MSOM(2)'])} vs MSOM(1) "
        f"{fmt(easy['MSOM(1)'])}")
    m2 = cell_stats(runs, "hard", 2, "MSOM(2)")[0]
    bp = cited_table_3_1(thesis, "BP (replica)", "hard", 2)
    lvq = cited_table_3_1(thesis, "LVQ1 (replica)", "hard", 2)
    out["c3.1-order-msom-close-hard"] = (
        bool(abs(m2 - bp) <= 3 and abs(m2 - lvq) <= 3),
        f"hard d = 2: MSOM(2) {m2:.1f} vs cited BP {bp:g} and LVQ {lvq:g}")
    return out


# ---------------------------------------------------------------------------- sonar
def _sonar_random_halves(data, rng):
    """A random split of the 208 patterns into two halves of 104 (a stratified draw)."""
    is_train = np.zeros(len(data.y), dtype=bool)
    for c in np.unique(data.y):
        idx = rng.permutation(np.flatnonzero(data.y == c))
        is_train[idx[: len(idx) // 2 + (len(idx) % 2) * int(c == data.classes[0])]] = True
    return is_train


def sonar(mode: str = "full", seed: int = 0, *, data_dir=None, schedule_kw: dict | None = None,
          progress: bool = True) -> pd.DataFrame:
    """Sonar test accuracy (%), one row per run, split and method.

    Split ``"aspect-angle"``: the split marked in the original files (104 training, 104 test
    patterns), the one the claims use. Split ``"random halves"``: a fresh stratified random
    half of the data per seed, the reading of "half for training, half for testing" under which
    Gorman & Sejnowski's aspect-angle-independent results were obtained. For each: two 6x6 maps
    trained 500 epochs each on their class, labelled separately and jointly; one 12x6 map (the
    same 72 units) trained 500 epochs on all training data and labelled by hit counts.
    ``schedule_kw`` changes the training schedule (see :data:`SCHEDULE_VARIANTS`).
    """
    seed = check_seed(seed)
    sc = scale(mode)
    data = datasets.load_sonar(data_dir)
    sch = _variant_schedule(sc.epochs_sonar, schedule_kw)
    jobs = [(s, data, sch) for s in _seeds(mode, seed)]
    return pd.DataFrame([r for out in map_tasks(_sonar_seed, jobs, desc="sonar",
                                                 progress=progress) for r in out])


def _sonar_seed(job) -> list:
    s, data, sch = job
    rows = []
    split_rng, a, b = np.random.default_rng(s).spawn(3)
    splits = {"aspect-angle": data.is_train,
              "random halves": _sonar_random_halves(data, split_rng)}
    for split, tr in splits.items():
        X, y, Xt, yt = data.X[tr], data.y[tr], data.X[~tr], data.y[~tr]
        msom = MultiSOMClassifier(6, 6, phases=sch, random_state=a).fit(X, y)
        joint = msom.score(Xt, yt)
        separate = msom.relabel(X, y, "separate").score(Xt, yt)
        one = SOM(12, 6, phases=sch, random_state=b).fit(X).label(X, y)
        for method, acc in (("MSOM separate", separate), ("MSOM joint", joint),
                            ("One SOM 12x6", _label_accuracy(one, Xt, yt))):
            rows.append({"seed": s, "split": split, "method": method,
                         "accuracy": 100.0 * acc})
    return rows


# ---------------------------------------------------------------------------- Table 3.2
def nearest_neighbour_vowel(data_dir=None) -> float:
    """Test accuracy (%) of the 1-nearest-neighbour rule (Euclidean) on the vowel data."""
    data = datasets.load_vowel(data_dir)
    d2 = ((data.X_test[:, None, :] - data.X_train[None, :, :]) ** 2).sum(-1)
    pred = data.y_train[np.argmin(d2, axis=1)]
    return 100.0 * float(np.mean(pred == data.y_test))


def table_3_2(mode: str = "full", seed: int = 0, *, data_dir=None,
              schedule_kw: dict | None = None, progress: bool = True) -> pd.DataFrame:
    """Vowel test accuracy (%), one row per run and method.

    Eleven 3x3 maps (99 units), one per vowel, trained 2200 epochs each and labelled jointly;
    one 10x10 map (100 units) trained 2200 epochs on all 528 training frames and labelled by hit
    counts. Standard split: 8 training speakers (528 frames), 7 test speakers (462 frames).
    ``schedule_kw`` changes the training schedule (see :data:`SCHEDULE_VARIANTS`).
    """
    seed = check_seed(seed)
    sc = scale(mode)
    data = datasets.load_vowel(data_dir)
    sch = _variant_schedule(sc.epochs_vowel, schedule_kw)
    jobs = [(s, data, sch) for s in _seeds(mode, seed)]
    return pd.DataFrame([r for out in map_tasks(_vowel_seed, jobs, desc="Table 3.2",
                                                 progress=progress) for r in out])


def _vowel_seed(job) -> list:
    s, data, sch = job
    a, b = np.random.default_rng(s).spawn(2)
    msom = MultiSOMClassifier(3, 3, phases=sch, random_state=a).fit(data.X_train,
                                                                    data.y_train)
    one = SOM(10, 10, phases=sch, random_state=b).fit(data.X_train).label(
        data.X_train, data.y_train)
    return [{"seed": s, "method": "Multiple SOM", "units": 99,
             "accuracy": 100.0 * msom.score(data.X_test, data.y_test)},
            {"seed": s, "method": "Single SOM", "units": 100,
             "accuracy": 100.0 * _label_accuracy(one, data.X_test, data.y_test)}]


#: Training schedules for the sonar and vowel sensitivity (the thesis prints the epochs only):
#: keyword changes to :data:`SCHEDULE`, plus ``epochs_factor`` scaling the printed length.
SCHEDULE_VARIANTS = {
    "chapter recipe": {},
    "tuning alpha 0.01": {"tuning_alpha": 0.01},
    "tuning alpha 0.1": {"tuning_alpha": 0.1},
    "ordering alpha 0.05": {"ordering_alpha": 0.05},
    "ordering half the steps": {"ordering_fraction": 0.5},
    "tuning radius 1": {"tuning_radius": 1.0},
    "a tenth of the epochs": {"epochs_factor": 0.1},
}


def _variant_schedule(epochs: float, schedule_kw: dict | None) -> EpochSchedule:
    kw = dict(SCHEDULE, **(schedule_kw or {}))
    factor = kw.pop("epochs_factor", 1.0)
    return EpochSchedule(epochs * factor, **kw)


def schedule_sensitivity(mode: str = "full", seed: int = 0, *, data_dir=None,
                         variants: dict | None = None, progress: bool = True) -> pd.DataFrame:
    """Sonar and vowel accuracy (%) under each training schedule of ``variants``.

    The thesis prints the training lengths (500 and 2200 epochs) but not the learning rates,
    radii or the split between ordering and fine tuning. Each variant reruns :func:`sonar` and
    :func:`table_3_2` with the same seeds; columns ``schedule, problem, split, method, mean,
    std, n`` (``split`` is ``"standard"`` for the vowel data).
    """
    seed = check_seed(seed)
    variants = SCHEDULE_VARIANTS if variants is None else variants
    out = []
    for name, kw in tqdm(variants.items(), desc="schedules", disable=not progress):
        son = summarise(sonar(mode, seed, data_dir=data_dir, schedule_kw=kw, progress=False),
                        ["split", "method"], "accuracy")
        vow = summarise(table_3_2(mode, seed, data_dir=data_dir, schedule_kw=kw,
                                  progress=False), ["method"], "accuracy")
        son.insert(0, "problem", "sonar")
        vow.insert(0, "split", "standard")
        vow.insert(0, "problem", "vowel")
        for part in (son, vow):
            part.insert(0, "schedule", name)
            out.append(part)
    return pd.concat(out, ignore_index=True)[["schedule", "problem", "split", "method", "mean",
                                              "std", "n"]]


#: Robinson (1989) as cited in Table 3.2: (classifier, hidden/total units, % correct).
ROBINSON_1989 = [
    ("Single-layer perceptron", None, 33), ("Multi-layer perceptron", 88, 51),
    ("Multi-layer perceptron", 22, 45), ("Multi-layer perceptron", 11, 44),
    ("Nearest neighbor", None, 56), ("Modified Kanerva model", 528, 50),
    ("Modified Kanerva model", 88, 43), ("Radial basis functions", 528, 53),
    ("Radial basis functions", 88, 48),
]

