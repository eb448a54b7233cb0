"""The simulated force sensor of thesis Sect. 4.5.4 (Fig. 4.37) and its 10x10 SOM (Table 4.15).

A force/torque sensor on top of the 2-D peg of :mod:`replica.tasks.peg2d` reads the forces
``(fx, fy)`` along the axes of a frame attached to it and a torque ``m``; a SOM maps these raw
signals to the seven *perception states* P0-P6 of Table 4.14, each standing for one or more
positional states of the qualitative model of Sects. 4.5.1-4.5.2.

Conventions (peg2d's, Sect. 4.3)
--------------------------------
Lengths are in peg widths (``w = 1``, ``h = 2 w``), forces in kgf, torques in kgf x peg width.
Hole frame: origin at the centre of the hole mouth, x right, y up. The peg's tilt ``theta``
(radians, counter-clockwise positive) is the angle ``alpha`` of Sect. 4.5.1 (the constraints
r1-r3 there are peg2d's p1, p2 and p5 contacts at ``theta = alpha``); ``BL`` is its
bottom-left corner, the ``(x_p, y_p)`` of Sect. 4.5.1. The sensor sits at ``S``, the middle
of the top edge, with x along the top edge (``u = (cos t, sin t)``) and y along the peg axis
(``v = (-sin t, cos t)``).

The reading (no friction, no inertia)::

    F = W + sum_k f_k n_k,   fx = F.u,   fy = F.v,
    m = (C - S) x W + sum_k (P_k - S) x f_k n_k

with the weight ``W = (0, -weight)`` (2 kgf) acting at the peg's centre ``C`` and each contact
reaction of magnitude ``f_k`` along its contact normal ``n_k`` (peg2d's frictionless reaction
directions) at its contact point ``P_k``. ``m`` is taken about the sensor point ``S`` (the
"O" of Fig. 4.37 read as the sensor's origin; Sect. 4.5.1 also names the hole frame's origin
O, but a wrist sensor measures the torque about its own centre). Forces are *not*
normalised: the SOM's inputs are absolute measurements (Sect. 4.5.4).

The weight alone reads ``(fx, fy, m) = (-2 sin t, -2 cos t, -2 sin t)``: the centre lies
``h/2 = 1`` below ``S`` on the peg axis, so ``m = (0, -1) x (-2 sin t, -2 cos t) = -2 sin t``.

Sampling (Sect. 4.5.4)
----------------------
Tilts lie in ``[0, 45]`` degrees (Sect. 4.5.1 only considers positive angles: no mirror
states), uniform over each state's feasible part of that range, the free position parameter
uniform over its range at that tilt (peg2d's constructions, :func:`replica.tasks.peg2d.
sample_configurations`); each reaction magnitude is uniform in ``[0, 5]`` kgf, two-contact
states (P3, P6) drawing their two magnitudes independently. P0 (no contact) reads the weight
alone at a tilt uniform in ``[0, 45]`` degrees.

Reactions near 0 kgf read almost like P0, and P6's two reactions (nearly opposite at small
tilts) can cancel, so with magnitudes down to 0 the states overlap in ``(fx, fy, m)``: a 10x10
map classifies about 70% of the test samples right (the thesis: about 98%, Table 4.15).
``min_reaction`` (default 0, the "between 0 and 5 kgf" of the text) draws the magnitudes from
``[min_reaction, max_reaction]`` instead; at 2 kgf the map reaches about 90%, its errors mostly
P1 <-> P4 as in Table 4.15.

The clearance is not given in Sect. 4.5; 1% (Sect. 4.3.1's) is the default. At 1% every state
exists inside ``[0, 45]`` degrees, though not over the whole range: with ``t* = arccos(w/W)``
= 8.07 degrees, P3 exists for ``t >= t*`` (8.07-45), P5 for ``t < t*`` (0-8.07) and P6 for
``jam_tilt <= t < t*`` (0.29-8.07); P0, P1, P2 and P4 span the whole range. P1's contact lies
on the outer half of the bottom edge (peg2d's default, see its *p1 reading*);
``p1_whole_face=True`` spreads it over the whole edge.

Map (Sect. 4.5.4, Table 4.15)
-----------------------------
:func:`train_som` trains a 10x10 map on ``(fx, fy, m)`` with the Euclidean distance and labels
each unit with the state that wins it most often. The thesis gives neither the lattice nor the
schedule here; the default is the hexagonal bubble map of its other chapter-4 maps and the
recipe of :class:`replica.learning.som.EpochSchedule` (20 epochs; the first 1/11 of the steps order
the map with alpha 0.2 and radius 10, the rest tune it with alpha 0.04 and radius 3).

Example
-------
>>> from replica.tasks.qualitative.sensor import ForceSensor, sample
>>> X, y = sample(ForceSensor(), ["P0", "P1"], 2, random_state=0)
>>> X.shape, y.tolist()
((4, 3), ['P0', 'P0', 'P1', 'P1'])
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np
import pandas as pd

from replica._validation import as_finite_2d, check_random_state
from replica.learning.metrics import confusion_percent
from replica.learning.som import SOM, EpochSchedule
from replica.tasks import peg2d
from replica.tasks.qualitative import TABLE_4_14

PERCEPTION_STATES = ("P0", "P1", "P2", "P3", "P4", "P5", "P6")

#: Table 4.14: the positional states (Sect. 4.5.2) each perception state stands for.
POSITIONAL_STATES = TABLE_4_14

#: The contact state of Fig. 4.2 (peg2d's name) behind each perception state; P0 has none.
CONTACT_STATES = {"P0": None, "P1": "p1", "P2": "p2", "P3": "p3", "P4": "p4", "P5": "p5",
                  "P6": "p6"}

DESCRIPTIONS = {
    "P0": "no contact (the weight only)",
    "P1": "bottom face on the right hole corner",
    "P2": "left side on the left hole corner",
    "P3": "bottom face on the right corner and left side on the left corner",
    "P4": "lower corner on the surface beside the hole",
    "P5": "lower-right corner against the right wall",
    "P6": "left side on the left corner and lower-right corner against the right wall",
}

#: Number of contact reactions (magnitudes) of each perception state.
N_CONTACTS = {"P0": 0, "P1": 1, "P2": 1, "P3": 2, "P4": 1, "P5": 1, "P6": 2}

#: Table 4.15 as printed: % of each true state (columns) answered as each state (rows).
THESIS_TABLE_4_15 = {
    "P0": {"P0": 100.0},
    "P1": {"P1": 90.7, "P4": 5.3, "P6": 4.0},
    "P2": {"P2": 100.0},
    "P3": {"P3": 100.0},
    "P4": {"P1": 6.7, "P4": 93.3},
    "P5": {"P5": 100.0},
    "P6": {"P6": 100.0},
}

__all__ = ["PERCEPTION_STATES", "POSITIONAL_STATES", "CONTACT_STATES", "DESCRIPTIONS",
           "N_CONTACTS", "THESIS_TABLE_4_15", "ForceSensor", "table_4_14", "thesis_table_4_15",
           "perception_state", "tilt_range", "wrench", "sample_configurations", "sample",
           "train_som", "confusion"]


def _finite(v) -> bool:
    return isinstance(v, Real) and not isinstance(v, bool) and bool(np.isfinite(v))


@dataclass(frozen=True)
class ForceSensor:
    """The simulated sensor of Sect. 4.5.4 and the task it sits on.

    ``weight`` (kgf, at the peg's centre), ``max_reaction`` and ``min_reaction`` (reaction
    magnitudes are uniform in ``[min_reaction, max_reaction]`` kgf, by default ``[0, 5]``),
    ``max_tilt_deg`` (tilts in ``[0, max_tilt_deg]``), the hole's
    ``clearance`` ratio ``(W - w) / W`` (not given in Sect. 4.5: 1% as in Sect. 4.3.1), the peg
    ``width`` and ``height_ratio`` (``h = 2 w``) and where P1's contact may lie
    (``p1_whole_face``, see the module docstring). Every state must be feasible within the tilt
    range, else a ``ValueError``.
    """

    weight: float = 2.0
    max_reaction: float = 5.0
    min_reaction: float = 0.0
    max_tilt_deg: float = 45.0
    clearance: float = 0.01
    width: float = 1.0
    height_ratio: float = 2.0
    p1_whole_face: bool = False

    def __post_init__(self):
        if not _finite(self.weight) or self.weight < 0:
            raise ValueError(f"weight must be a finite number >= 0 (kgf), got {self.weight!r}")
        if not _finite(self.max_reaction) or self.max_reaction <= 0:
            raise ValueError(
                f"max_reaction must be a finite number > 0 (kgf), got {self.max_reaction!r}")
        if not _finite(self.min_reaction) or not 0 <= self.min_reaction <= self.max_reaction:
            raise ValueError(f"min_reaction must be a finite number in [0, max_reaction] (kgf), "
                             f"got {self.min_reaction!r}")
        if not isinstance(self.p1_whole_face, bool):
            raise TypeError(f"p1_whole_face must be a bool, got {self.p1_whole_face!r}")
        task = self.task  # PegHole checks clearance, width, height_ratio and max_tilt_deg
        for s in PERCEPTION_STATES[1:]:
            try:
                peg2d.tilt_range(task, CONTACT_STATES[s], p1_whole_face=self.p1_whole_face)
            except ValueError as exc:
                raise ValueError(
                    f"perception state {s} cannot occur with clearance {self.clearance!r} and "
                    f"tilts up to {self.max_tilt_deg!r} degrees: {exc}") from None

    @property
    def task(self) -> peg2d.PegHole:
        """The peg and hole, as a :class:`replica.tasks.peg2d.PegHole`."""
        return peg2d.PegHole(clearance=self.clearance, width=self.width,
                             height_ratio=self.height_ratio, max_tilt_deg=self.max_tilt_deg)

    @property
    def max_tilt(self) -> float:
        """Largest tilt in radians."""
        return float(np.deg2rad(self.max_tilt_deg))


# ---------------------------------------------------------------------------- tables
def table_4_14() -> pd.DataFrame:
    """Table 4.14: each perception state, its positional states, contact state and meaning."""
    rows = [{"perception state": s,
             "positional states": ", ".join(POSITIONAL_STATES[s]),
             "contact state (Fig. 4.2)": CONTACT_STATES[s] or "-",
             "contacts": N_CONTACTS[s],
             "description": DESCRIPTIONS[s]} for s in PERCEPTION_STATES]
    return pd.DataFrame(rows).set_index("perception state")


def thesis_table_4_15() -> pd.DataFrame:
    """Table 4.15 as printed, in :func:`confusion`'s layout (columns: true state, rows: answer,
    with a ``None`` row for unlabelled winners); missing entries are 0."""
    rows = list(PERCEPTION_STATES) + ["None"]
    out = pd.DataFrame(0.0, index=pd.Index(rows, name="answer"),
                       columns=pd.Index(PERCEPTION_STATES, name="state"))
    for true, answers in THESIS_TABLE_4_15.items():
        for ans, pct in answers.items():
            out.loc[ans, true] = pct
    return out


def perception_state(positional_state: str) -> str:
    """The perception state (Table 4.14) of a positional state such as ``"[S5, c1]"``.

    Spaces are ignored; the goal ``[D]`` and unknown names raise a ``ValueError``.
    """
    if not isinstance(positional_state, str):
        raise TypeError(f"positional_state must be a str, got {type(positional_state).__name__}")
    key = positional_state.replace(" ", "")
    for p, names in POSITIONAL_STATES.items():
        if key in names:
            return p
    known = [n for names in POSITIONAL_STATES.values() for n in names]
    raise ValueError(f"unknown positional state {positional_state!r}; Table 4.14 lists {known}")


# ---------------------------------------------------------------------------- checks
def check_sensor(sensor):
    """``sensor`` if it is a :class:`ForceSensor`, else a TypeError naming it."""
    if not isinstance(sensor, ForceSensor):
        raise TypeError(f"sensor must be a ForceSensor, got {type(sensor).__name__}")


def check_state(state) -> str:
    """``state`` as a known contact state's name, else a ValueError naming it."""
    if isinstance(state, np.str_):
        state = str(state)
    if not isinstance(state, str) or state not in PERCEPTION_STATES:
        raise ValueError(f"unknown perception state {state!r}; expected one of "
                         f"{PERCEPTION_STATES}")
    return state


def _check_states(states) -> list[str]:
    if isinstance(states, str | np.str_):
        states = [states]
    if not isinstance(states, Sequence | np.ndarray):
        raise TypeError(f"states must be a perception state name or a sequence of them, got "
                        f"{type(states).__name__}")
    if len(states) == 0:
        raise ValueError("states is empty; give at least one of " + ", ".join(PERCEPTION_STATES))
    return [check_state(s) for s in states]


def _check_count(n, name) -> int:
    if not isinstance(n, Integral) or isinstance(n, bool) or n < 1:
        raise ValueError(f"{name} must be a positive integer, got {n!r}")
    return int(n)


def tilt_range(sensor: ForceSensor, state: str) -> tuple[float, float]:
    """Tilts ``(lo, hi)`` (radians) at which ``state`` exists within ``[0, max_tilt]``.

    P0 spans the whole range; the contact states take peg2d's ranges (module docstring).
    """
    check_sensor(sensor)
    state = check_state(state)
    if state == "P0":
        return 0.0, sensor.max_tilt
    return peg2d.tilt_range(sensor.task, CONTACT_STATES[state],
                            p1_whole_face=sensor.p1_whole_face)


# ---------------------------------------------------------------------------- forces
def peg_axes(theta):
    """The peg's axes at tilt ``theta`` (radians; an array gives one pair per value)."""
    t = np.asarray(theta, dtype=float)
    return (np.stack([np.cos(t), np.sin(t)], axis=-1),
            np.stack([-np.sin(t), np.cos(t)], axis=-1))


def _reading(sensor, theta, BL, points, normals, magnitudes) -> np.ndarray:
    """Readings ``(n, 3)`` for tilts ``(n,)``, corners ``BL (n, 2)``, contacts ``(n, k, 2)``
    and magnitudes ``(n, k)`` (``k`` may be 0)."""
    task = sensor.task
    u, v = peg_axes(theta)
    centre = BL + 0.5 * task.width * u + 0.5 * task.height * v
    W = np.broadcast_to([0.0, -float(sensor.weight)], BL.shape)
    out = peg2d.sensor_wrench(task, theta, BL, centre, W)
    if points.shape[1]:
        forces = magnitudes[..., None] * normals
        each = peg2d.sensor_wrench(task, theta[:, None], BL[:, None, :], points, forces)
        out = out + each.sum(axis=1)
    return out


def check_magnitudes(state, magnitudes) -> np.ndarray:
    """The contact force magnitudes of ``state``: ``magnitudes`` checked (one finite,
    non-negative value per contact of the state), or the default."""
    k = N_CONTACTS[state]
    if magnitudes is None:
        if k:
            raise ValueError(f"state {state} has {k} contact(s): give {k} reaction "
                             f"magnitude(s) in kgf")
        return np.zeros(0)
    try:
        m = np.atleast_1d(np.asarray(magnitudes, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"magnitudes must be numbers, got {magnitudes!r}") from None
    if m.ndim != 1 or m.size != k:
        raise ValueError(f"state {state} has {k} contact(s), so it needs {k} magnitude(s); got "
                         f"{magnitudes!r}")
    if not np.all(np.isfinite(m)) or np.any(m < 0):
        raise ValueError(f"reaction magnitudes must be finite and >= 0 (a contact pushes, never "
                         f"pulls), got {magnitudes!r}")
    return m


def _contacts_at(sensor, state, theta, BL, tol):
    """Contact points and normals of ``state`` at the given pose (``theta > 0``), checked."""
    task = sensor.task
    half = task.hole_width / 2
    HL, HR = np.array([-half, 0.0]), np.array([half, 0.0])
    C = peg2d.peg_corners(task, theta, BL)
    u, v = peg_axes(theta)
    up, left = np.array([0.0, 1.0]), np.array([-1.0, 0.0])
    eps = tol * max(task.width, task.height)

    def on_segment(p, a, b):
        ab = b - a
        x = min(1.0, max(0.0, float((p - a) @ ab) / float(ab @ ab)))
        return float(np.hypot(*(a + x * ab - p))) <= eps

    bottom = ("the bottom face on the right hole corner", on_segment(HR, C[0], C[1]), HR, v)
    side = ("the left side on the left hole corner", on_segment(HL, C[3], C[0]), HL, u)
    surface = ("the lower-left corner on the surface beside the hole",
               abs(C[0, 1]) <= eps and abs(C[0, 0]) >= half - eps, C[0], up)
    wall = ("the lower-right corner on the right wall",
            abs(C[1, 0] - half) <= eps and C[1, 1] <= eps, C[1], left)
    parts = {"P1": (bottom,), "P2": (side,), "P3": (bottom, side), "P4": (surface,),
             "P5": (wall,), "P6": (side, wall)}[state]
    for what, ok, _, _ in parts:
        if not ok:
            raise ValueError(f"the pose theta={theta!r} rad, BL={BL.tolist()} is not in state "
                             f"{state}: {what} is not in contact (tolerance {eps:g})")
    if peg2d.penetration_area(task, theta, BL) > eps * max(task.width, task.height):
        raise ValueError(f"the pose theta={theta!r} rad, BL={BL.tolist()} penetrates the hole")
    return np.array([p[2] for p in parts]), np.array([p[3] for p in parts])


def wrench(sensor: ForceSensor, state: str, theta: float, magnitudes=None,
           position: float | None = None, *, BL=None, tol: float = 1e-6) -> np.ndarray:
    """The reading ``(fx, fy, m)`` of one configuration of ``state``.

    Parameters
    ----------
    sensor : ForceSensor
    state : str
        A perception state, ``"P0"`` .. ``"P6"``.
    theta : float
        Tilt in radians. A negative tilt is the mirror image of the pose at ``|theta|``: the
        reading ``(fx, fy, m)`` becomes ``(-fx, fy, -m)``.
    magnitudes : float or sequence of float
        The reaction magnitudes in kgf, one per contact (none for P0; two for P3, in the order
        bottom face on the right corner, left side on the left corner; two for P6: left side
        on the left corner, lower-right corner on the wall). Any value >= 0; the sampling
        range ``[0, max_reaction]`` is not enforced.
    position : float in [0, 1], optional
        Where along the state's free parameter the contact lies, as in
        :func:`replica.tasks.peg2d.configuration` (default its middle; ignored by P0, P3 and P6).
    BL : (2,) array, optional
        The peg's bottom-left corner ``(x_p, y_p)`` in the hole frame, for a simulation that
        knows its pose: the contacts are then taken at that pose (checked to ``tol`` peg
        lengths: a ``ValueError`` if the pose is not in ``state``). Excludes ``position``.

    Returns
    -------
    ndarray, shape (3,)
    """
    check_sensor(sensor)
    state = check_state(state)
    if not _finite(theta):
        raise ValueError(f"theta must be a finite number (radians), got {theta!r}")
    theta = float(theta)
    mags = check_magnitudes(state, magnitudes)
    task = sensor.task
    flip = theta < 0
    t = abs(theta)
    if BL is not None:
        if position is not None:
            raise ValueError("give either position or BL, not both")
        try:
            BL = np.asarray(BL, dtype=float).reshape(2)
        except (TypeError, ValueError):
            raise ValueError(f"BL must be a point (x, y), got {BL!r}") from None
        if not np.all(np.isfinite(BL)):
            raise ValueError(f"BL must be finite, got {BL.tolist()}")
        if flip:  # the mirror of the pose: its BL is the reflection of this pose's BR
            BL = (BL + task.width * peg_axes(theta)[0]) * [-1.0, 1.0]
        if state == "P0":
            points = normals = np.zeros((0, 2))
        else:
            points, normals = _contacts_at(sensor, state, t, BL, tol)
    elif state == "P0":
        BL, points, normals = np.zeros(2), np.zeros((0, 2)), np.zeros((0, 2))
    else:
        cfg = peg2d.configuration(task, CONTACT_STATES[state], t, position,
                                  p1_whole_face=sensor.p1_whole_face)
        BL, points, normals = cfg["BL"], cfg["points"], cfg["normals"]
    out = _reading(sensor, np.array([t]), BL[None], points[None], normals[None],
                   mags[None])[0]
    if flip:
        out = out * [-1.0, 1.0, -1.0]
    return out


def sample_configurations(sensor: ForceSensor, state: str, n: int, random_state=None) -> dict:
    """``n`` random configurations of ``state`` with their readings (module docstring).

    Returns a dict: ``state``; ``theta`` (n,) radians; ``BL`` (n, 2); ``points`` and
    ``normals`` (n, k, 2) of the ``k`` contacts (hole frame); ``magnitudes`` (n, k) in kgf;
    ``X`` (n, 3) the readings ``(fx, fy, m)``. P0 has ``k = 0`` and ``BL`` NaN (its pose is
    free; the weight's reading depends on the tilt alone).
    """
    check_sensor(sensor)
    state = check_state(state)
    n = _check_count(n, "n")
    return _configurations(sensor, state, n, check_random_state(random_state))


def _configurations(sensor, state, n, rng) -> dict:
    if state == "P0":
        theta = rng.uniform(0.0, sensor.max_tilt, size=n)
        BL = np.zeros((n, 2))
        points = normals = np.zeros((n, 0, 2))
    else:
        cfg = peg2d.sample_configurations(sensor.task, CONTACT_STATES[state], n, rng,
                                          p1_whole_face=sensor.p1_whole_face)
        theta, BL, points, normals = cfg["theta"], cfg["BL"], cfg["points"], cfg["normals"]
    mags = rng.uniform(sensor.min_reaction, sensor.max_reaction, size=(n, N_CONTACTS[state]))
    X = _reading(sensor, theta, BL, points, normals, mags)
    if state == "P0":
        BL = np.full((n, 2), np.nan)
    return {"state": state, "theta": theta, "BL": BL, "points": points, "normals": normals,
            "magnitudes": mags, "X": X}


def sample(sensor: ForceSensor, states, n_per_state: int,
           random_state=None) -> tuple[np.ndarray, np.ndarray]:
    """Sensor samples of perception states (Sect. 4.5.4).

    Returns ``X`` (len(states) * n_per_state, 3), rows ``(fx, fy, m)`` in kgf and kgf x peg
    width, not normalised, and ``y`` the state of each row. Rows come state by state in the
    given order (not shuffled).
    """
    check_sensor(sensor)
    names = _check_states(states)
    n = _check_count(n_per_state, "n_per_state")
    rng = check_random_state(random_state)
    X = np.concatenate([_configurations(sensor, s, n, rng)["X"] for s in names], axis=0)
    return X, np.repeat(np.array(names, dtype="<U2"), n)


# ---------------------------------------------------------------------------- map
def train_som(X, y, random_state=None, *, label_X=None, label_y=None, xdim: int = 10,
              ydim: int = 10, topology: str = "hexa", neighborhood: str = "bubble",
              phases=None) -> SOM:
    """A 10x10 SOM trained on the readings ``X`` and labelled by hit counts (Sect. 4.5.4).

    Training is unsupervised on ``X``; the units are labelled with ``(label_X, label_y)``
    (the thesis's separate labelling set), or with ``(X, y)`` when those are not given. The
    default schedule is :class:`replica.learning.som.EpochSchedule` over 20 epochs of ``X``
    (ordering 1/11 of the steps, alpha 0.2, radius 10; tuning alpha 0.04, radius 3), samples in a
    new random order each epoch.
    """
    X = as_finite_2d(X, "X")
    if X.shape[1] != 3:
        raise ValueError(f"X must have 3 columns (fx, fy, m), got shape {X.shape}")
    if (label_X is None) != (label_y is None):
        raise ValueError("give both label_X and label_y, or neither")
    if label_X is None:
        label_X, label_y = X, y
    label_y = np.asarray(label_y)
    if label_y.ndim != 1 or len(label_y) != len(label_X):
        raise ValueError(f"the labels must be 1-D with one entry per row ({len(label_X)}), got "
                         f"shape {label_y.shape}")
    phases = EpochSchedule(20.0, ordering_radius=10.0, tuning_radius=3.0) if phases is None \
        else phases
    som = SOM(xdim, ydim, topology=topology, neighborhood=neighborhood, phases=phases,
              random_state=random_state)
    return som.fit(X).label(label_X, label_y)


def confusion(som: SOM, X, y, states=PERCEPTION_STATES) -> pd.DataFrame:
    """Table 4.15's layout: % of each true state (columns) answered as each state (rows), the
    answer being the winner's label (``None`` where the winner has no label)."""
    pred = som.classify(X, unknown=None)
    return confusion_percent(np.asarray(y), pred, list(states))


