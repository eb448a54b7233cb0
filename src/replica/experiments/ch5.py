"""Chapter 5 experiments: the learning architecture on the simulated Zebra ZERO (Sect. 5.3).

The pipeline, per peg (cylinder, square, triangle):

1. :func:`som_data`: filtered torque vectors (Mx, My, Mz) recorded while the robot senses in
   contact during random trials (thesis: about 70,000);
2. :func:`trained_som`: the 6x4 hexagonal bubble map, 150,000 steps (alpha 0.1, radius 4)
   then 1,500,000 (alpha 0.05, radius 2), over the torques scaled by :data:`SOM_SCALING`
   (:func:`som_scaling`, kept with the codebook) -> Figs. 5.14/5.15, 5.22/5.23, 5.28/5.29
   (:func:`som_maps`, drawn in N m);
3. :func:`learning_run`: the learning trials (cylinder 4,000 with a 20 s timeout; square and
   triangle 8,000 with 30 s, the rating of failed trials in Fig. 5.24) -> Figs. 5.16/5.17,
   5.24/5.25, 5.30/5.31 and, with the square's SOM, 5.33/5.34;
4. evaluations with learning off: the cylinder controller at another hole location and with
   the hole turned 90 degrees, then 500 more learning trials there (Fig. 5.19); random and
   learnt controllers with a long timeout (Figs. 5.20, 5.26, 5.32, 5.35).

:func:`run_all` computes every cached result as a Dask task graph, on two local worker
processes by default or on a cluster given by address (the runs are independent once their SOM
is trained; the long evaluations are split into chunks of trials); the figure functions then
read the cache (or compute what is missing, serially). Results live
under ``build/cache/ch5/<mode>/<source hash>/`` (or ``$REPLICA_CACHE_DIR/ch5/...``), keyed on
the run's name, the seed and a hash of the sources the simulation and the agent are made of;
every run checkpoints as it goes and resumes after an interruption with the same result.

Frames. The cylinder runs command their motions in the robot base frame
(``action_frame="base"``) and read the location estimate there too; the force sensor turns with
the gripper, which turns with the hole. At the training pose the two frames coincide; with the
hole turned 90 degrees (Fig. 5.18) the torques come in a frame turned 90 degrees from the one
the policy was learnt in, while the motions and the location regions keep their meaning. That
is the mechanism the thesis's loss of performance points to ("since all the measurements are
relative, one would expect better results"): a policy whose every input and output turned with
the hole would transfer perfectly. The square and the triangle use the hole frame (the hole is
never turned for them).

Time. A trial's time is the simulated time from the guarded move at the nominal goal to the
end of the trial (the hole found, or the timeout), the exploration time of Fig. 5.16.

Learning. The learner's settings are :data:`LEARNER` (chapter 3's schedule) and
:data:`TIMEOUT_TERMINAL` (a timed-out trial ends the return); both are part of every learning
run's cache key. Why the learner learns or does not is measured in
:mod:`replica.experiments.ch5_diagnostics`.

Every function takes ``mode`` (smoke / quick / full) and a ``seed``.
"""

from __future__ import annotations

import ast
import contextlib
import contextvars
import functools
import hashlib
import math
import os
import time
import zlib
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .._validation import check_seed
from ..agent import (
    LOG_COLUMNS,
    PEG_ACTIONS,
    LearningPolicy,
    QLearner,
    RandomPolicy,
    perception_for,
    run_trials,
    trial_streams,
)
from ..qlearning import moving_average
from ..som import SOM, Phase
from . import pick_scale, scheduler_address

__all__ = ["Scale", "SCALES", "scale", "SOM_PHASES", "OTHER_HOLE_XY", "ROTATED_HOLE_YAW_DEG",
           "cache_dir", "tasks", "run_all", "som_data", "trained_som", "som_scaling",
           "state_perception", "LEARNER", "TIMEOUT_TERMINAL", "SOM_SCALING", "learning_run",
           "sweep", "SWEEP_PARAMS",
           "evaluation", "LearningRun", "SOMMap", "Transfer", "som_maps", "insertion_time",
           "success_per_block", "success_rate", "above_chance", "success_vs_time", "policy_map",
           "figure_5_14", "figure_5_15",
           "figure_5_16", "figure_5_17", "figure_5_19", "figure_5_20", "figure_5_22",
           "figure_5_23", "figure_5_24", "figure_5_25", "figure_5_26", "figure_5_28",
           "figure_5_29", "figure_5_30", "figure_5_31", "figure_5_32", "figure_5_33",
           "figure_5_34", "figure_5_35", "cylinder_seeds", "learning_seeds", "seed_evaluations",
           "trial_logs", "claims", "inconclusive_orders", "projection", "retrain_start_trial",
           "SEED_RUNS", "SEED_EVALS"]

#: Sect. 5.3.1: 150,000 steps (alpha 0.1, radius 4), then 1,500,000 (alpha 0.05, radius 2)
SOM_PHASES = ((150_000, 0.1, 4.0), (1_500_000, 0.05, 2.0))
#: the "different location" of the cylinder's hole (m, base frame); training is at (0.36, 0)
OTHER_HOLE_XY = (0.30, 0.18)
#: Fig. 5.18: the hole turned 90 degrees
ROTATED_HOLE_YAW_DEG = 90.0
PEGS = ("cylinder", "square", "triangle")


@dataclass(frozen=True)
class Scale:
    """Trial counts and timeouts of one mode.

    The full mode keeps the thesis's learning runs (cylinder 4,000 trials, square and triangle
    8,000) and SOM recipe, and cuts what the thesis ran beyond them (the first seed is about
    800,000 simulated seconds without the diagnostics, see :func:`projection`; the cell runs
    at 20-50 times real time per core): the triangle
    with the square's SOM learns for 4,000 trials (its claim compares it with the triangle's
    own run at the same count), the long-timeout evaluations run 100 trials per controller up
    to 210 s (thesis 1,000) and 300 for the cylinder up to 60 s, and the transfer tests 300.
    Failed trials cost their whole timeout, so these counts and the success rates set the run
    time."""

    som_vectors: int = 70_000           # torque vectors per SOM (thesis: about 70,000)
    som_trial_timeout: float = 20.0     # the random trials that record them (s)
    sense_tail: int = 55                # vectors from the end of each sensing phase (all 55)
    som_phases: tuple = SOM_PHASES
    cyl_trials: int = 4000              # Figs. 5.16/5.17
    cyl_timeout: float = 20.0
    cyl_transfer_trials: int = 300      # learning off, other location / rotated hole
    cyl_retrain_trials: int = 500       # Fig. 5.19
    # the temperature the retraining on the turned hole restarts Eq. 3.18 from: the learnt run
    # ends at Tmin = 0.5, where Q differences of about 1 give the best action most of the
    # weight; at 5 the choice is still broad (the original run's temperature near trial 350)
    retrain_temperature: float = 5.0
    cyl_long_trials: int = 300          # Fig. 5.20, per controller (thesis 1,000)
    cyl_long_timeout: float = 60.0      # Fig. 5.20 (thesis: "a higher timeout")
    sq_trials: int = 8000               # Figs. 5.24/5.25
    tri_trials: int = 8000              # Figs. 5.30/5.31
    trisq_trials: int = 4000            # Figs. 5.33/5.34, square's SOM (thesis 8,000)
    poly_timeout: float = 30.0          # square and triangle learning (failed rated 30 s)
    long_trials: int = 100              # Figs. 5.26/5.32/5.35, per controller (thesis 1,000)
    long_timeout: float = 210.0
    n_seeds: int = 3                    # seeds of the learning runs and learnt evaluations
    chunk: int = 50                     # trials per evaluation task
    checkpoint_every: int = 100

    def __post_init__(self):
        for k, v in asdict(self).items():
            if k != "som_phases" and not v > 0:
                raise ValueError(f"Scale.{k} must be positive, got {v!r}")


SCALES = {
    "smoke": Scale(som_vectors=300, som_trial_timeout=5.0, sense_tail=10,
                   som_phases=((1000, 0.1, 4.0), (5000, 0.05, 2.0)), cyl_trials=4,
                   cyl_timeout=4.0, cyl_transfer_trials=2, cyl_retrain_trials=2,
                   cyl_long_trials=2, cyl_long_timeout=5.0, sq_trials=2, tri_trials=2,
                   trisq_trials=2,
                   poly_timeout=4.0, long_trials=2, long_timeout=5.0, chunk=1,
                   checkpoint_every=2, n_seeds=2),
    "quick": Scale(som_vectors=4000, cyl_trials=60, cyl_transfer_trials=20,
                   cyl_retrain_trials=20, cyl_long_trials=12, cyl_long_timeout=30.0,
                   sq_trials=40, tri_trials=40, trisq_trials=20, long_trials=10,
                   long_timeout=60.0, chunk=10, checkpoint_every=20, n_seeds=1),
    "full": Scale(),
}


def scale(mode: str) -> Scale:
    """The scale of ``mode`` (smoke, quick or full)."""
    return pick_scale(SCALES, mode)


# ---------------------------------------------------------------------------- cache
def _code_key(path: Path) -> bytes:
    """What a source file's results depend on: a Python file's syntax tree without its
    docstrings (so comments, docstrings and layout do not change the key), any other file's
    bytes. The tree's dump can differ between Python versions, so a cache made under one
    Python is recomputed under another."""
    data = path.read_bytes()
    if path.suffix != ".py":
        return data
    return ast.dump(_without_docstrings(ast.parse(data, filename=str(path)))).encode()


def _without_docstrings(tree: ast.AST) -> ast.AST:
    """``tree`` with the docstrings of its module, classes and functions removed (in place)."""
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if (isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef)
                and body and isinstance(body[0], ast.Expr)
                and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]
    return tree


def _named_code_key(module_name: str, names) -> str:
    """A short hash of the top-level functions, classes and assignments called ``names`` in a
    module (in that order), without docstrings and comments: the key of the code a module's
    cached results depend on, when the module also holds code they do not depend on."""
    import inspect
    import sys
    tree = ast.parse(inspect.getsource(sys.modules[module_name]))
    wanted = {}
    for node in tree.body:
        found = ([node.name] if isinstance(node, ast.FunctionDef | ast.ClassDef)
                 else [t.id for t in getattr(node, "targets", []) if isinstance(t, ast.Name)])
        for name in found:
            if name in names:
                wanted[name] = node
    missing = set(names) - set(wanted)
    if missing:
        raise RuntimeError(f"cached code not found in {module_name}: {sorted(missing)}")
    h = hashlib.sha256()
    for name in names:
        h.update(ast.dump(_without_docstrings(wanted[name])).encode())
    return h.hexdigest()[:8]


@functools.lru_cache(maxsize=1)
def _source_hash() -> str:
    """A key of the code the cached results depend on: the learner, the SOM and the simulated
    cell (their code without docstrings and comments, and the model file; the model's README
    is left out)."""
    here = Path(__file__).resolve().parents[1]
    files = [here / "agent.py", here / "som.py", here / "_som_kernels.py", here / "qlearning.py",
             *sorted((here / "zebra").glob("*.py")),
             *(f for f in sorted((here / "zebra" / "assets").glob("*")) if f.suffix != ".md")]
    h = hashlib.sha256()
    for f in files:
        if f.is_file():
            h.update(f.name.encode())
            h.update(_code_key(f))
    return h.hexdigest()[:10]


#: the cache root a task of :func:`run_all` writes under: the client's, whichever process or
#: machine the task runs on (None: this process's own, :func:`_cache_root`)
_TASK_CACHE_ROOT: contextvars.ContextVar = contextvars.ContextVar("ch5_cache_root", default=None)


def _cache_root() -> Path:
    """``$REPLICA_CACHE_DIR``, else ``build/cache`` of the project."""
    pinned = _TASK_CACHE_ROOT.get()
    if pinned is not None:
        return Path(pinned)
    base = os.environ.get("REPLICA_CACHE_DIR")
    if base:
        return Path(base)
    from ..figures import project_root
    return project_root() / "build" / "cache"


def cache_dir(mode: str) -> Path:
    """Where the chapter's results of ``mode`` are cached."""
    scale(mode)
    return _cache_root() / "ch5" / mode / _source_hash()


def _tag(*values) -> str:
    """A short hash of the parameters a cached result depends on (part of its file name)."""
    return hashlib.sha256(repr(values).encode()).hexdigest()[:8]


def _som_data_tag(sc: Scale, peg: str) -> str:
    return _tag(peg, sc.som_vectors, sc.som_trial_timeout, sc.sense_tail)


def _som_tag(sc: Scale, peg: str) -> str:
    return _tag(_som_data_tag(sc, peg), sc.som_phases, SOM_SCALING)


def _learn_tag(sc: Scale, name: str) -> str:
    peg, som_peg = LEARNING[name]
    timeout = _timeout(sc, peg)
    return _tag(_som_tag(sc, som_peg), name, _n_learning(sc, name), timeout,
                sorted(LEARNER.items()), TIMEOUT_TERMINAL)


def _key(name: str, seed: int) -> list[int]:
    """The random stream of a run: (seed, crc32 of its name)."""
    return [int(seed), zlib.crc32(name.encode())]


# ---------------------------------------------------------------------------- set-ups
def _env(peg, timeout, hole_xy=None, hole_yaw_deg=0.0, control=None, **scene_kw):
    from ..zebra import PegInHoleEnv, Scene
    kw = {"peg": peg, "hole_yaw_deg": hole_yaw_deg, **scene_kw}
    if hole_xy is not None:
        kw["hole_xy"] = hole_xy
    frame = "base" if peg == "cylinder" else "hole"
    return PegInHoleEnv(Scene(**kw), control, timeout=timeout, action_frame=frame)


#: the learner's settings beyond the thesis's printed ones (Tmax = 75, gamma = 1, reward -1):
#: chapter 3's alpha0 = 0.5, tau = 300, Tmin = 0.5, beta = 0.992 and Eq. 3.16 per pair
LEARNER: dict = {}
#: whether a trial cut off by its timeout ends the return. It does not: the state holds no
#: clock, so the last step of a timed-out trial bootstraps like any other (a terminal timeout
#: would give it the target -1 of a successful last step). The thesis's "the maximum
#: reinforcement is bounded" (Sect. 5.2.4) argues for no discount, not for a terminal timeout.
TIMEOUT_TERMINAL = False


def _learner(perception, peg) -> QLearner:
    return QLearner(perception.n_states, PEG_ACTIONS[peg], **LEARNER)


#: the learning runs: name -> (peg, SOM peg)
LEARNING = {"cylinder": ("cylinder", "cylinder"), "square": ("square", "square"),
            "triangle": ("triangle", "triangle"), "triangle_square_som": ("triangle", "square")}


def _evaluations(sc: Scale) -> dict:
    """name -> (peg, controller, learning run or None, trials, timeout, setup, stream)."""
    return {
        "cyl_other": ("cylinder", "learnt", "cylinder", sc.cyl_transfer_trials,
                      sc.cyl_timeout, {"hole_xy": OTHER_HOLE_XY}, "cyl_other"),
        "cyl_rotated": ("cylinder", "learnt", "cylinder", sc.cyl_transfer_trials,
                        sc.cyl_timeout, {"hole_yaw_deg": ROTATED_HOLE_YAW_DEG}, "cyl_rotated"),
        "cyl_random_long": ("cylinder", "random", None, sc.cyl_long_trials,
                            sc.cyl_long_timeout, {}, "cyl_long"),
        "cyl_learnt_long": ("cylinder", "learnt", "cylinder", sc.cyl_long_trials,
                            sc.cyl_long_timeout, {}, "cyl_long"),
        "sq_random_long": ("square", "random", None, sc.long_trials, sc.long_timeout, {},
                           "sq_long"),
        "sq_learnt_long": ("square", "learnt", "square", sc.long_trials, sc.long_timeout, {},
                           "sq_long"),
        "tri_random_long": ("triangle", "random", None, sc.long_trials, sc.long_timeout, {},
                            "tri_long"),
        "tri_learnt_long": ("triangle", "learnt", "triangle", sc.long_trials, sc.long_timeout,
                            {}, "tri_long"),
        "trisq_learnt_long": ("triangle", "learnt", "triangle_square_som", sc.long_trials,
                              sc.long_timeout, {}, "tri_long"),
    }


# ---------------------------------------------------------------------------- SOM
def _som_data_task(peg, mode, seed, progress=False):
    sc = scale(mode)
    path = cache_dir(mode) / f"som_data_{peg}_{_som_data_tag(sc, peg)}_s{seed}.npy"
    if path.is_file():
        return path
    env = _env(peg, sc.som_trial_timeout)
    env.cell.record = True
    lost = env.control.contact_lost
    policy = RandomPolicy(env.n_actions)
    key = _key(f"som_data_{peg}", seed)
    chunks, n, k = [], 0, 0
    while n < sc.som_vectors:
        env_seed, rng = trial_streams(key, k)
        obs, info = env.reset(seed=env_seed)
        done = info["success"]
        while not done:
            obs, _, term, trunc, info = env.step(policy.act(None, obs, env, rng))
            done = term or trunc
        tr = env.cell.trace.arrays()
        sensing = np.isin(tr["phase"], ("sense", "sense*"))
        # the last `sense_tail` cycles of every sensing phase in contact
        starts = np.flatnonzero(sensing & ~np.r_[False, sensing[:-1]])
        ends = np.flatnonzero(sensing & ~np.r_[sensing[1:], False]) + 1
        for a, b in zip(starts, ends, strict=True):
            seg = tr["filtered"][max(a, b - sc.sense_tail):b]
            seg = seg[seg[:, 2] < lost]
            if len(seg):
                chunks.append(seg[:, 3:6])
                n += len(seg)
        k += 1
    X = np.concatenate(chunks)[:sc.som_vectors]
    path.parent.mkdir(parents=True, exist_ok=True)
    np.save(path.with_suffix(".tmp.npy"), X)
    os.replace(path.with_suffix(".tmp.npy"), path)
    return path


def som_data(peg: str, mode: str, seed: int = 0) -> np.ndarray:
    """SOM training vectors of ``peg``: filtered torques (Mx, My, Mz) in N m, shape (n, 3).

    They are recorded during random trials (``som_trial_timeout``): the last ``sense_tail``
    control cycles of every sensing phase in which the peg presses on the surface (filtered
    Fz below the contact-lost threshold), i.e. the settled readings the agent classifies."""
    if peg not in PEGS:
        raise ValueError(f"unknown peg {peg!r}; expected one of {PEGS}")
    return np.load(_som_data_task(peg, mode, seed))


def _som_task(peg, mode, seed, progress=False):
    sc = scale(mode)
    path = cache_dir(mode) / f"som_{peg}_{_som_tag(sc, peg)}_s{seed}.npz"
    if path.is_file():
        return path
    X = som_data(peg, mode, seed)
    center, spread = _som_scaling(X)
    som = SOM(6, 4, topology="hexa", neighborhood="bubble",
              phases=[Phase(int(r), a, rad) for r, a, rad in sc.som_phases], order="shuffle",
              random_state=np.random.default_rng(_key(f"som_{peg}", seed))).fit(
                  (X - center) / spread)
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, codebook=som.codebook_, center=center, scale=spread)
    os.replace(tmp, path)
    return path


#: the input scaling of the chapter's maps: "raw" (torques in N m) or "standardised" (per
#: channel, mean and standard deviation of the training torques). The thesis says scaling is
#: needed but "there exists no simple rule" (Sect. 5.2.3). Raw: standardising gives Mz as much
#: weight as Mx and My, and over random trials of this cell it cost the SOM unit information
#: about the direction to the hole (cylinder 1.09 -> 0.70 bits, square 0.86 -> 0.70) without
#: adding any about the square's yaw sign (0.06 -> 0.03 bits); see ch5_diagnostics.
SOM_SCALING = "raw"


def _som_scaling(X: np.ndarray, scaling: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The centre and scale of a map's inputs under ``scaling`` (default
    :data:`SOM_SCALING`)."""
    scaling = SOM_SCALING if scaling is None else scaling
    if scaling == "raw":
        return np.zeros(X.shape[1]), np.ones(X.shape[1])
    if scaling != "standardised":
        raise ValueError(f"scaling must be 'raw' or 'standardised', got {scaling!r}")
    spread = X.std(axis=0)
    if np.any(spread <= 0):
        raise ValueError("a torque channel of the SOM data is constant; cannot standardise")
    return X.mean(axis=0), spread


def trained_som(peg: str, mode: str, seed: int = 0) -> SOM:
    """The 6x4 hexagonal bubble map of ``peg`` (Sect. 5.3.1), trained on :func:`som_data`
    scaled by :data:`SOM_SCALING` (its codebook is in the scaled space; the scaling is
    :func:`som_scaling`)."""
    if peg not in PEGS:
        raise ValueError(f"unknown peg {peg!r}; expected one of {PEGS}")
    with np.load(_som_task(peg, mode, seed)) as z:
        cb = z["codebook"]
    return SOM(6, 4, topology="hexa", neighborhood="bubble").set_codebook(cb)


def som_scaling(peg: str, mode: str, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The centre and scale (N m, (3,) each) of the map of ``peg``: its input is
    ``(torque - center) / scale``."""
    if peg not in PEGS:
        raise ValueError(f"unknown peg {peg!r}; expected one of {PEGS}")
    with np.load(_som_task(peg, mode, seed)) as z:
        return z["center"].copy(), z["scale"].copy()


def state_perception(peg: str, som_peg: str, mode: str, seed: int = 0,
                     frame_yaw_deg: float = 0.0):
    """The thesis's perception of ``peg`` with the map of ``som_peg`` and its scaling."""
    center, spread = som_scaling(som_peg, mode, seed)
    return perception_for(trained_som(som_peg, mode, seed), peg, frame_yaw_deg, center, spread)


@dataclass
class SOMMap:
    """A trained map in torque space (Figs. 5.14/5.22/5.28) and its Voronoi partition of the
    (Mx, My) plane (Figs. 5.15/5.23/5.29).

    ``codebook`` (24, 3) and ``edges`` (pairs of neighbouring units on the hexagonal lattice)
    draw the map; ``data`` is a sample of the training vectors; ``mx``, ``my`` and
    ``voronoi`` (len(my), len(mx)) give the winner unit over a grid of the (Mx, My) plane at
    the median Mz of the data (a slice of the 3-D Voronoi cells); ``hits`` counts the training
    vectors won by each unit."""

    peg: str
    som: SOM
    codebook: np.ndarray
    edges: np.ndarray
    data: np.ndarray
    mx: np.ndarray
    my: np.ndarray
    voronoi: np.ndarray
    hits: np.ndarray


def som_maps(peg: str, mode: str, seed: int = 0, n_grid: int = 200,
             n_sample: int = 5000) -> SOMMap:
    """The map of ``peg`` with what Figs. 5.14/5.15 (and 5.22/5.23, 5.28/5.29) draw."""
    som = trained_som(peg, mode, seed)
    center, spread = som_scaling(peg, mode, seed)
    X = som_data(peg, mode, seed)
    d = som.lattice_distances()
    i, j = np.nonzero(np.triu(d <= 1.0 + 1e-9, k=1))
    rng = np.random.default_rng(_key(f"som_sample_{peg}", seed))
    sample = X[rng.choice(len(X), size=min(n_sample, len(X)), replace=False)]
    lo, hi = np.percentile(X[:, :2], [0.5, 99.5], axis=0)
    pad = 0.1 * (hi - lo)
    mx = np.linspace(lo[0] - pad[0], hi[0] + pad[0], n_grid)
    my = np.linspace(lo[1] - pad[1], hi[1] + pad[1], n_grid)
    gx, gy = np.meshgrid(mx, my)
    grid = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, np.median(X[:, 2]))])
    vor = som.winners((grid - center) / spread).reshape(gx.shape)
    hits = np.bincount(som.winners((X - center) / spread), minlength=som.n_units)
    return SOMMap(peg, som, som.codebook_ * spread + center, np.column_stack([i, j]), sample,
                  mx, my, vor, hits)


# ---------------------------------------------------------------------------- learning
@dataclass
class LearningRun:
    """One learning run: the trial log, the learner (Q table, counts, trials) and the
    perception it learnt with."""

    name: str
    peg: str
    som_peg: str
    log: pd.DataFrame
    learner: QLearner
    perception: object
    timeout: float


def _n_learning(sc: Scale, name: str) -> int:
    return {"cylinder": sc.cyl_trials, "square": sc.sq_trials, "triangle": sc.tri_trials,
            "triangle_square_som": sc.trisq_trials}[name]


def _timeout(sc: Scale, peg: str) -> float:
    """A learning run's timeout: the cylinder's, or the square's and the triangle's."""
    return sc.cyl_timeout if peg == "cylinder" else sc.poly_timeout


def _learn(peg, perception, learner, n, mode, seed, stream, folder, *, control=None,
           terminal=TIMEOUT_TERMINAL, progress=False, desc=None):
    """``n`` learning trials of ``peg`` with its run's timeout, checkpointed in ``folder``,
    on the random stream named ``stream``; the trial log."""
    sc = scale(mode)
    return run_trials(_env(peg, _timeout(sc, peg), control=control), perception,
                      LearningPolicy(learner), n, seed=_key(stream, seed),
                      checkpoint_dir=folder, checkpoint_every=sc.checkpoint_every,
                      progress=progress, desc=desc, timeout_terminal=terminal)


def _learning_task(name, mode, seed, progress=False):
    sc = scale(mode)
    peg, som_peg = LEARNING[name]
    perception = state_perception(peg, som_peg, mode, seed)
    learner = _learner(perception, peg)
    folder = cache_dir(mode) / f"learn_{name}_{_learn_tag(sc, name)}_s{seed}"
    log = _learn(peg, perception, learner, _n_learning(sc, name), mode, seed, f"learn_{name}",
                 folder, progress=progress, desc=name)
    return log, learner, perception, _timeout(sc, peg)


def learning_run(name: str, mode: str, seed: int = 0, progress: bool = True) -> LearningRun:
    """A learning run by name: ``"cylinder"`` (4,000 trials, 20 s), ``"square"``,
    ``"triangle"`` (8,000, 30 s) or ``"triangle_square_som"`` (the triangle with the square's
    SOM, Sect. 5.3.3; 4,000 trials in full mode, see :class:`Scale`); trial counts from the
    mode's :class:`Scale`."""
    if name not in LEARNING:
        raise ValueError(f"unknown learning run {name!r}; expected one of {sorted(LEARNING)}")
    log, learner, perception, timeout = _learning_task(name, mode, seed, progress)
    peg, som_peg = LEARNING[name]
    return LearningRun(name, peg, som_peg, log, learner, perception, timeout)


def retrain_start_trial(learner: QLearner, temperature: float) -> int:
    """The trial count at which Eq. 3.18 gives ``temperature`` (the first trial at or below
    it): the retraining on the turned hole restarts the schedule there."""
    if not learner.t_min < temperature <= learner.t_max:
        raise ValueError(f"temperature must lie in (Tmin, Tmax] = ({learner.t_min}, "
                         f"{learner.t_max}], got {temperature!r}")
    k = math.log((temperature - learner.t_min) / (learner.t_max - learner.t_min))
    return max(0, math.ceil(k / math.log(learner.beta) - 1e-9))


def _retrain_task(mode, seed, progress=False):
    """Fig. 5.19: more learning trials with the hole turned 90 degrees, from the learnt table,
    with the temperature raised to :attr:`Scale.retrain_temperature` and decaying again by
    Eq. 3.18 (the learnt run ends at Tmin, where a changed task would hardly be explored)."""
    sc = scale(mode)
    base = learning_run("cylinder", mode, seed, progress=False)
    learner = base.learner
    learner.trials_ = retrain_start_trial(learner, sc.retrain_temperature)
    tag = _tag(_learn_tag(sc, "cylinder"), sc.cyl_retrain_trials, sc.cyl_timeout,
               sc.retrain_temperature)
    return run_trials(_env("cylinder", sc.cyl_timeout, hole_yaw_deg=ROTATED_HOLE_YAW_DEG),
                      base.perception, LearningPolicy(learner), sc.cyl_retrain_trials,
                      seed=_key("cyl_rotated_retrain", seed),
                      checkpoint_dir=cache_dir(mode) / f"retrain_rotated_{tag}_s{seed}",
                      checkpoint_every=sc.checkpoint_every, progress=progress,
                      desc="rotated retrain", timeout_terminal=TIMEOUT_TERMINAL)


def _eval_chunk_task(name, chunk, mode, seed, progress=False):
    sc = scale(mode)
    peg, controller, run, n, timeout, setup, stream = _evaluations(sc)[name]
    first = chunk * sc.chunk
    count = min(sc.chunk, n - first)
    tag = _tag(_learn_tag(sc, run) if run else None, n, timeout, sc.chunk)
    folder = cache_dir(mode) / f"eval_{name}_{tag}_s{seed}"
    env = _env(peg, timeout, **setup)
    if controller == "random":
        perception, policy = None, RandomPolicy(env.n_actions)
    else:
        r = learning_run(run, mode, seed, progress=False)
        perception, policy = r.perception, LearningPolicy(r.learner, learn=False)
    return run_trials(env, perception, policy, count, seed=_key(stream, seed),
                      first_trial=first,
                      checkpoint_dir=folder / f"{chunk:04d}",
                      checkpoint_every=sc.checkpoint_every, progress=progress, desc=name)


def _n_chunks(sc, name):
    return -(-_evaluations(sc)[name][3] // sc.chunk)


def evaluation(name: str, mode: str, seed: int = 0) -> pd.DataFrame:
    """The trial log of an evaluation with learning off (all its chunks).

    Names: ``cyl_other`` (learnt cylinder controller at :data:`OTHER_HOLE_XY`),
    ``cyl_rotated`` (hole turned 90 degrees), ``cyl_random_long`` / ``cyl_learnt_long``
    (Fig. 5.20), ``sq_random_long`` / ``sq_learnt_long`` (Fig. 5.26), ``tri_random_long``,
    ``tri_learnt_long`` and ``trisq_learnt_long`` (Figs. 5.32, 5.35). Random and learnt
    controllers of one figure start from the same poses (the same random stream)."""
    sc = scale(mode)
    if name not in _evaluations(sc):
        raise ValueError(f"unknown evaluation {name!r}; expected one of "
                         f"{sorted(_evaluations(sc))}")
    logs = [_eval_chunk_task(name, c, mode, seed) for c in range(_n_chunks(sc, name))]
    return pd.concat(logs, ignore_index=True)


# ---------------------------------------------------------------------------- run all
def tasks(mode: str, seed: int = 0) -> list[tuple]:
    """Every cached computation of the chapter as ``(key, dependencies, cost)``; ``cost`` is
    a rough estimate in simulated seconds, to schedule the longest first."""
    sc = scale(mode)
    out = []
    for peg in PEGS:
        cost = sc.som_vectors / sc.sense_tail * 1.25
        out.append((("som_data", peg), (), cost))
        out.append((("som", peg), (("som_data", peg),), 1.0))
    for name, (peg, som_peg) in LEARNING.items():
        n = _n_learning(sc, name)
        t = _timeout(sc, peg)
        out.append((("learn", name), (("som", som_peg),), n * t * 0.95))
    out.append((("retrain",), (("learn", "cylinder"),), sc.cyl_retrain_trials * sc.cyl_timeout))
    for name, (_, _, run, n, timeout, _, _) in _evaluations(sc).items():
        deps = (("learn", run),) if run else ()
        for c in range(_n_chunks(sc, name)):
            cnt = min(sc.chunk, n - c * sc.chunk)
            out.append((("eval", name, c), deps, cnt * timeout * 0.95))
    # the diagnostics of "Why it learns" (the first seed only)
    from . import ch5_diagnostics
    out.extend(ch5_diagnostics.tasks(mode))
    # the other seeds: their own SOM data and maps, the three learning runs and the learnt
    # controllers' long evaluations (the random controllers and the transfer tests stay with
    # the first seed); key ("seed", s, *key) runs key with seed s
    primary = {k: (d, c) for k, d, c in out}
    keep = {("som_data", p) for p in PEGS} | {("som", p) for p in PEGS} | {
        ("learn", n) for n in SEED_RUNS}
    keep |= {k for k in primary if k[0] == "eval" and k[1] in SEED_EVALS}
    for s in range(1, sc.n_seeds):
        for k in sorted(keep):
            d, c = primary[k]
            out.append((("seed", s, *k), tuple(("seed", s, *dk) for dk in d), c))
    return out


#: the learning runs and learnt evaluations repeated over seeds (Scale.n_seeds)
SEED_RUNS = ("cylinder", "square", "triangle")
SEED_EVALS = ("cyl_learnt_long", "sq_learnt_long", "tri_learnt_long")


def _run_task(key, mode, seed):
    t0 = time.time()
    kind = key[0]
    if kind == "seed":
        _, wall = _run_task(tuple(key[2:]), mode, int(key[1]))
        return key, wall
    if kind == "som_data":
        _som_data_task(key[1], mode, seed)
    elif kind == "som":
        _som_task(key[1], mode, seed)
    elif kind == "learn":
        _learning_task(key[1], mode, seed)
    elif kind == "retrain":
        _retrain_task(mode, seed)
    elif kind == "eval":
        _eval_chunk_task(key[1], key[2], mode, seed)
    elif kind == "sweep":
        _sweep_task(*key[1:], mode, seed)
    elif kind == "diag":
        from . import ch5_diagnostics
        ch5_diagnostics.run_task(key, mode, seed)
    elif kind == "ch6":
        from . import ch6
        ch6.run_task(key, mode, seed)
    else:
        raise ValueError(f"unknown task {key!r}")
    return key, time.time() - t0


def _task_name(key) -> str:
    """A task's name in :func:`run_all`'s table: its key joined by slashes."""
    return "/".join(map(str, key))


def _graph_task(key, mode, seed, where, *upstream):
    """One task of :func:`run_all`'s graph: :func:`_run_task` of ``key``, writing under the
    cache root of the process that started the run (``where``: that root and its source hash).
    ``upstream`` holds the results of the task's dependencies, passed only so that the
    scheduler runs those first; their results are read from the cache. A process whose package
    sources differ from the starter's refuses the task (its result would be filed under the
    other source hash)."""
    root, source = where
    here = _source_hash()
    if here != source:
        raise RuntimeError(f"this process's replica sources (hash {here}) differ from those "
                           f"of the process that started the run ({source}): start the "
                           "workers from the same checkout, and restart the Python session "
                           "that calls run_all after editing the package")
    token = _TASK_CACHE_ROOT.set(root)
    try:
        return _run_task(key, mode, seed)
    finally:
        _TASK_CACHE_ROOT.reset(token)


def _task_graph(mode: str, seed: int, only=None) -> dict:
    """The tasks :func:`run_all` computes, each after its dependencies:
    ``key -> (dependencies, priority)``.

    ``only`` keeps the given tasks (keys of :func:`tasks`, or their names as in run_all's
    table, ``"som/cylinder"``) and every task they depend on. The priority is the longest
    chain of work a task starts, in simulated seconds (its cost plus that of the longest chain
    of tasks waiting on it; higher goes first), so that a cheap task that unlocks a long one
    goes first."""
    todo = {k: (tuple(d), c) for k, d, c in tasks(mode, seed)}
    if only is not None:
        if isinstance(only, str | bytes):
            raise TypeError(f"only must be an iterable of task keys or names, got the string "
                            f"{only!r}")
        names = {_task_name(k): k for k in todo}
        wanted = []
        for item in only:
            k = names.get(item) if isinstance(item, str) else item
            if not isinstance(k, tuple) or k not in todo:
                raise ValueError(f"unknown task {item!r} in only; tasks are keys of "
                                 f"tasks({mode!r}, {seed}) such as ('som', 'cylinder') or "
                                 f"their names such as 'som/cylinder'")
            wanted.append(k)
        keep: set = set()
        while wanted:
            k = wanted.pop()
            if k not in keep:
                keep.add(k)
                wanted.extend(todo[k][0])
        todo = {k: v for k, v in todo.items() if k in keep}
    missing = {d for deps, _ in todo.values() for d in deps} - set(todo)
    if missing:
        raise RuntimeError(f"tasks depend on unknown tasks: {sorted(missing)}")
    after = {k: [j for j, (d, _) in todo.items() if k in d] for k in todo}
    rank: dict = {}

    def chain(k):
        if k not in rank:
            rank[k] = todo[k][1] + max((chain(j) for j in after[k]), default=0.0)
        return rank[k]

    order: list = []

    def visit(k):
        if k not in order:
            for d in todo[k][0]:
                visit(d)
            order.append(k)

    for k in todo:
        chain(k)
        visit(k)
    return {k: (todo[k][0], rank[k]) for k in order}


def run_all(mode: str, seed: int = 0, workers: int = 2, progress: bool = True,
            scheduler: str | None = None, only=None) -> pd.DataFrame:
    """Compute every cached result of the chapter as a Dask task graph.

    One task per key of :func:`tasks`, after its dependencies, with the priority of the longest
    chain of work it starts (so that a cheap task that unlocks a long one goes first). A task
    reads its inputs from the cache and writes its result there (the cache is the source of
    truth; the graph only orders the work), and a finished one is read, not recomputed, so an
    interrupted run resumes where it stopped.

    Where the tasks run:

    * ``scheduler=None`` (the default) and no ``$REPLICA_SCHEDULER``: on a
      ``distributed.LocalCluster`` of ``workers`` processes with one thread each, started and
      closed here; ``workers=1`` runs them in this process with Dask's synchronous scheduler.
      (With worker processes, a script that calls this needs the
      ``if __name__ == "__main__":`` guard.)
    * ``scheduler="synchronous"``: in this process.
    * ``scheduler="tcp://host:8786"`` (or ``$REPLICA_SCHEDULER`` when ``scheduler`` is None):
      on the workers of that running cluster, which is left running; ``workers`` is not used.
      The workers must run the same package sources (checked: the source hash keys the
      cache) and see this process's cache directory at the same path (a shared filesystem,
      ``$REPLICA_CACHE_DIR``): every task writes under the cache of the process that started
      the run.

    With a cluster, its dashboard address is printed. ``only`` (task keys of :func:`tasks` or
    their names as in the table, e.g. ``["som/cylinder"]``) computes those tasks and what they
    depend on instead of every task.

    Returns a table of the tasks run (``task``, ``wall_s``, ``finished_s`` from the start),
    also written as ``run_all_s<seed>.csv`` beside the cache (the run's log, not a result).
    A failing task stops the run: the tasks not yet done are cancelled and a RuntimeError
    names the task that failed."""
    graph = _task_graph(mode, seed, only)
    table = _execute(graph, mode, seed, workers, progress, scheduler, f"ch5 {mode}")
    path = cache_dir(mode) / f"run_all_s{seed}.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(path, index=False)
    return table


def _execute(graph, mode, seed, workers, progress, scheduler, desc) -> pd.DataFrame:
    """Run a task graph (``key -> (dependencies, priority)``) as :func:`run_all` does: on a
    LocalCluster of ``workers``, in this process, or on the cluster at ``scheduler``; the
    table of tasks run with their wall times."""
    if isinstance(workers, bool) or not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    origin = "scheduler"
    if scheduler is None and os.environ.get("REPLICA_SCHEDULER"):
        scheduler, origin = os.environ["REPLICA_SCHEDULER"], "$REPLICA_SCHEDULER"
    if scheduler is not None and scheduler != "synchronous":
        try:
            scheduler = scheduler_address(scheduler)
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"{origin} must be None (a local cluster), 'synchronous' or a "
                            f"scheduler address such as 'tcp://node01:8786', got "
                            f"{scheduler!r}") from None
    # the starter's cache, fixed before any worker starts: every task writes under it, and
    # only processes with the same package sources (the same source hash) may run one
    where = (str(_cache_root()), _source_hash())
    from dask.base import tokenize

    token = tokenize(mode, seed, where)[:8]
    names = {k: f"{_task_name(k)}-{token}" for k in graph}
    rows: list = []
    t0 = time.time()
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(graph), desc=desc)

    def finish(key, wall):
        rows.append({"task": _task_name(key), "wall_s": wall, "finished_s": time.time() - t0})
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(rows[-1]["task"])

    try:
        if scheduler == "synchronous" or (scheduler is None and workers == 1):
            _run_synchronous(graph, names, (mode, seed, where), finish)
        else:
            _run_on_cluster(graph, names, (mode, seed, where), finish, scheduler, workers,
                            desc)
    finally:
        if bar is not None:
            bar.close()
    return pd.DataFrame(rows, columns=["task", "wall_s", "finished_s"])


def _run_synchronous(graph, names, args, finish) -> None:
    """:func:`run_all`'s graph in this process, with Dask's synchronous scheduler."""
    import dask
    from dask.callbacks import Callback

    nodes: dict = {}
    for k, (deps, _) in graph.items():
        nodes[k] = dask.delayed(_graph_task, pure=False)(
            k, *args, *(nodes[d] for d in deps), dask_key_name=names[k])
    task_of = {v: k for k, v in names.items()}
    running: list = []

    def pretask(key, dsk, state):
        running[:] = [key]

    def posttask(key, result, dsk, state, worker_id):
        finish(*result)

    try:
        with Callback(pretask=pretask, posttask=posttask):
            dask.compute(*nodes.values(), scheduler="synchronous", optimize_graph=False)
    except Exception as exc:
        failed = task_of.get(running[0]) if running else None
        if failed is None:
            raise
        raise RuntimeError(f"ch5 task {_task_name(failed)} failed: {exc!r}") from exc


def _run_on_cluster(graph, names, args, finish, address, workers, desc="ch5") -> None:
    """:func:`run_all`'s graph on a Dask cluster: a local one of ``workers`` processes
    (``address`` None; closed at the end, also after an error or an interruption) or the
    running one at ``address`` (left running; this run's tasks are cancelled if it stops)."""
    from distributed import Client, LocalCluster, as_completed

    with contextlib.ExitStack() as stack:
        if address is None:
            cluster = stack.enter_context(LocalCluster(n_workers=workers, threads_per_worker=1,
                                                       processes=True))
            client = stack.enter_context(Client(cluster))
        else:
            try:
                client = stack.enter_context(Client(address))
            except OSError as exc:
                raise OSError(f"no Dask scheduler answers at {address}: {exc}") from exc
        from tqdm.auto import tqdm
        tqdm.write(f"{desc}: Dask dashboard at {client.dashboard_link}")
        _check_workers(client, args[2][1])
        futures: dict = {}
        for k, (deps, priority) in graph.items():
            futures[k] = client.submit(_graph_task, k, *args, *(futures[d] for d in deps),
                                       key=names[k], priority=priority, pure=False)
        task_of = {v: k for k, v in names.items()}
        try:
            for fut in as_completed(list(futures.values())):
                if fut.status == "finished":
                    finish(*fut.result())
                    continue
                failed = _failed_first(task_of[fut.key], graph, futures)
                try:
                    futures[failed].result()
                except Exception as exc:
                    raise RuntimeError(f"ch5 task {_task_name(failed)} failed: {exc!r}") from exc
                raise RuntimeError(f"ch5 task {_task_name(failed)} ended as "
                                   f"{futures[failed].status!r} on the cluster")
        except BaseException:
            client.cancel(list(futures.values()))
            raise


def _failed_first(key, graph, futures):
    """The task upstream of ``key`` (or ``key`` itself) whose failure failed ``key``."""
    for d in graph[key][0]:
        if futures[d].status == "error":
            return _failed_first(d, graph, futures)
    return key


def _check_workers(client, source: str) -> None:
    """A RuntimeError unless every worker of ``client`` can import replica and runs the same
    package sources as this process (source hash ``source``)."""
    try:
        found = client.run(_source_hash)
    except Exception as exc:
        raise RuntimeError(f"the Dask workers cannot run replica's code ({exc!r}); install "
                           "the project, from the same checkout, where they run") from exc
    odd = {w: h for w, h in found.items() if h != source}
    if odd:
        raise RuntimeError(f"Dask workers run other replica sources than this process "
                           f"(source hash {source}): {odd}; start them from the same checkout, "
                           "and restart this Python session after editing the package")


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


def projection(mode: str, speed: float = 65.0, workers: int = 2) -> dict:
    """A rough plan of a run of ``mode``: simulated seconds of every task kind (from the task
    costs of :func:`tasks`, which rate failed trials at their timeout) and the wall time at
    ``speed`` times real time per worker, with ``workers`` workers."""
    by_kind: dict[str, float] = {}
    for key, _, cost in tasks(mode, 0):
        by_kind[key[0] if key[0] != "learn" else f"learn/{key[1]}"] = (
            by_kind.get(key[0] if key[0] != "learn" else f"learn/{key[1]}", 0.0) + cost)
    total = sum(by_kind.values())
    return {"sim_s": by_kind, "total_sim_s": total, "wall_s": total / speed / workers}


# ---------------------------------------------------------------------------- sweeps
#: what :func:`sweep` can vary: the learner's keywords (:class:`~replica.agent.QLearner`),
#: whether a timed-out trial ends the return, and the cell's motion settings
#: (:class:`~replica.zebra.ControlParams`)
SWEEP_LEARNER = ("alpha0", "tau", "t_max", "t_min", "beta", "alpha_rule", "alpha_min")
SWEEP_CONTROL = ("step_angle_deg", "explore_half_width", "step_length", "tangential_gain",
                 "rotational_gain")
SWEEP_PARAMS = (*SWEEP_LEARNER, "timeout_terminal", *SWEEP_CONTROL)


def _sweep_setup(param, value):
    """The learner keywords, terminal-timeout flag and control settings of one sweep point."""
    from ..zebra import ControlParams
    learner_kw = dict(LEARNER)
    terminal = TIMEOUT_TERMINAL
    control = None
    if param in SWEEP_LEARNER:
        learner_kw[param] = value
    elif param == "timeout_terminal":
        terminal = bool(value)
    else:
        control = ControlParams(**{param: value})
    return learner_kw, terminal, control


def _sweep_task(peg, param, value, trials, mode, seed, progress=False):
    """One learning run of :func:`sweep`: ``peg`` with its own map of this seed, ``param``
    set to ``value``, the chapter's random stream of that peg's learning run (so that the
    chapter's own setting gives the chapter's run, trial for trial)."""
    learner_kw, terminal, control = _sweep_setup(param, value)
    perception = state_perception(peg, peg, mode, seed)
    learner = QLearner(perception.n_states, PEG_ACTIONS[peg], **learner_kw)
    tag = _tag(peg, param, repr(value), trials, sorted(learner_kw.items()), terminal,
               _som_tag(scale(mode), peg), repr(control))
    log = _learn(peg, perception, learner, trials, mode, seed, f"learn_{peg}",
                 cache_dir(mode) / f"sweep_{peg}_{param}_{tag}_s{seed}", control=control,
                 terminal=terminal, progress=progress, desc=f"{peg} {param}={value!r}")
    return log, learner


def sweep(peg: str, param: str, values, *, seeds=range(3), trials: int | None = None,
          mode: str = "full", block: int = 500, workers: int = 2, progress: bool = True,
          scheduler: str | None = None) -> pd.DataFrame:
    """Learning runs of ``peg`` with one setting varied, over seeds, as one Dask graph.

    ``param`` is one of :data:`SWEEP_PARAMS` (a learner keyword such as ``"t_min"`` or
    ``"beta"``, ``"timeout_terminal"``, or a motion setting such as ``"step_angle_deg"``);
    every other setting is the chapter's. Each (value, seed) is a learning run of ``trials``
    trials (default: the mode's count for that peg) with the map of that seed, on the same
    random stream as the chapter's run of the peg, so that values are compared on the same
    starts and the chapter's own value reproduces its run. The maps and the runs are tasks of
    a graph run like :func:`run_all` (``workers``, ``scheduler``), cached and resumable.

    Returns a tidy table: ``param``, ``value``, ``seed``, ``first_trial``, ``last_trial`` and
    ``success`` (per cent within the peg's timeout) per block of ``block`` trials.
    """
    if peg not in PEGS:
        raise ValueError(f"unknown peg {peg!r}; expected one of {list(PEGS)}")
    if param not in SWEEP_PARAMS:
        raise ValueError(f"param must be one of {list(SWEEP_PARAMS)}, got {param!r}")
    if peg == "cylinder" and param == "step_angle_deg":
        raise ValueError("the cylinder makes no rotations: sweeping step_angle_deg changes "
                         "nothing")
    values = list(values)
    if not values:
        raise ValueError("values must not be empty")
    seeds = [check_seed(s, "seeds") for s in seeds]
    if not seeds:
        raise ValueError("seeds must not be empty")
    sc = scale(mode)
    n = _n_learning(sc, peg) if trials is None else trials
    if isinstance(n, bool) or not (isinstance(n, int) and n >= 1):
        raise ValueError(f"trials must be a positive integer, got {trials!r}")
    if isinstance(block, bool) or not (isinstance(block, int) and block >= 1):
        raise ValueError(f"block must be a positive integer, got {block!r}")
    for v in values:                        # a bad value fails here, before any run
        QLearner(2, 2, **_sweep_setup(param, v)[0])
    timeout = _timeout(sc, peg)
    cost = n * timeout
    graph: dict = {}
    for s in seeds:
        data, som = ("seed", s, "som_data", peg), ("seed", s, "som", peg)
        graph[data] = ((), cost + 2.0)
        graph[som] = ((data,), cost + 1.0)
        for v in values:
            graph[("seed", s, "sweep", peg, param, v, n)] = ((som,), cost)
    _execute(graph, mode, 0, workers, progress, scheduler, f"sweep {peg} {param}")
    rows = []
    for s in seeds:
        for v in values:
            log, _ = _sweep_task(peg, param, v, n, mode, s)
            blocks = success_per_block(log, block=block, within=timeout)
            for b in blocks.itertuples(index=False):
                rows.append({"param": param, "value": v, "seed": s,
                             "first_trial": b.first_trial, "last_trial": b.last_trial,
                             "success": b.success})
    return pd.DataFrame(rows)
