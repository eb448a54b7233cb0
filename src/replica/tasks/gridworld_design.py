"""How the replica's mapping 2 (thesis Fig. 3.7, right) is built from what Sect. 3.5 says of it.

The figure is not printed. The text fixes (Sects. 3.5.1-3.5.3):

* the world: 11 x 11 cells, the goal the central cell (120 other cells, Sect. 3.5.2);
* 4 symbols, A to D (the 4-2-4 Elman network, Sect. 3.5.3), on 8 connected regions, the goal
  excluded (Sect. 3.5.2, Eq. 3.22);
* "for each reading, there are two different regions which are located in opposite directions
  with regard to the goal", so that "any action that is adequate for one region, is the worst
  choice in the opposite case" (Sect. 3.5.1);
* "no optimal action can be learnt by using only the current symbol information" (Sect.
  3.5.3): no fixed symbol -> action policy does well;
* the premise of Sect. 3.5: the past readings carry what the current one lacks ("the agent
  needs more information ... can only be acquired by the analysis of past observations") and
  the minimized topology FSA of this mapping is worth a figure of its own (Fig. 3.9);
* hence no symmetry of the square about the goal keeps every cell's symbol: under one, the two
  regions of a symbol would read alike along mirrored walks.

:func:`opposite_pairs`, :func:`symmetries`, :func:`separated_regions` and
:func:`admissible` check these properties on any :class:`~replica.tasks.gridworld.SensorMapping`;
:func:`design_mapping2` is the seeded search that produced ``data/gridworld_mappings.json``'s
mapping 2: nearest-site (Voronoi) layouts with, for each symbol, two sites on opposite rays from
the goal at different distances, kept when :func:`admissible`, the one chosen being the layout
on which the best fixed policy needs the most steps (the text's "extremely ambiguous").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from replica._validation import check_random_state, check_seed
from replica.learning import automata
from replica.tasks import gridworld

__all__ = ["SYMMETRIES", "symmetries", "SymbolPair", "opposite_pairs", "separated_regions",
           "voronoi_mapping", "opposite_sites", "admissible", "design_mapping2",
           "MAX_DEVIATION_DEG", "MIN_BEST_FIXED_STEPS"]

#: The 7 non-identity symmetries of a square grid about its centre, as maps of ``grid[y, x]``.
SYMMETRIES = {
    "rotate 90": lambda g: np.rot90(g, 1),
    "rotate 180": lambda g: np.rot90(g, 2),
    "rotate 270": lambda g: np.rot90(g, 3),
    "mirror top-bottom": lambda g: g[::-1, :],
    "mirror left-right": lambda g: g[:, ::-1],
    "mirror main diagonal": lambda g: g.T,
    "mirror anti-diagonal": lambda g: np.rot90(g, 2).T,
}

#: "Opposite directions": the goal-to-centroid directions of a symbol's two regions are at
#: least 180 - 22.5 degrees apart, within half the 45 degrees between neighbouring actions, so
#: the action heading from one region towards the goal is the one heading away from it in the
#: other.
MAX_DEVIATION_DEG = 22.5

#: "No fixed policy does well": the best one averages at least half the 100-step cap, what a
#: policy gets that serves one region of each symbol (about half the cells) and leaves the other
#: at the wall it heads for (the text's "worst choice in the opposite case").
MIN_BEST_FIXED_STEPS = 50.0


def symmetries(mapping: gridworld.SensorMapping) -> list[str]:
    """Names of the symmetries of the square about its centre that give every cell the symbol
    it had (the goal onto the goal); ``[]`` for a layout without any."""
    g = mapping.grid
    return [name for name, f in SYMMETRIES.items() if np.array_equal(f(g), g)]


@dataclass(frozen=True)
class SymbolPair:
    """The two regions of one symbol and how they lie about the goal."""

    symbol: str
    regions: tuple[int, int]
    cells: tuple[int, int]
    angle_deg: float  # between the directions from the goal to the two regions' centroids
    separable: bool  # a line through the goal has one region on each side (none on it)

    @property
    def opposite(self) -> bool:
        return self.separable and self.angle_deg >= 180.0 - MAX_DEVIATION_DEG


def _offsets(mapping, mask):
    gx, gy = mapping.goal
    ys, xs = np.nonzero(mask)
    return np.column_stack([xs - gx, ys - gy]).astype(float)


def _in_open_half_plane(points) -> bool:
    """True if some line through the origin has every point strictly on one side."""
    a = np.sort(np.arctan2(points[:, 1], points[:, 0]))
    gaps = np.diff(np.concatenate([a, [a[0] + 2 * np.pi]]))
    return bool(gaps.max() > np.pi + 1e-9)


def opposite_pairs(mapping: gridworld.SensorMapping) -> list[SymbolPair]:
    """For each symbol, its two regions (ValueError if a symbol labels any other number)."""
    lab, sym = mapping.regions(), mapping.region_symbols()
    out = []
    for s, letter in enumerate(mapping.alphabet):
        regs = np.flatnonzero(sym == s)
        if len(regs) != 2:
            raise ValueError(f"{mapping.name}: symbol {letter} labels {len(regs)} regions, not 2")
        p = [_offsets(mapping, lab == r) for r in regs]
        c = [q.mean(axis=0) for q in p]
        cos = c[0] @ c[1] / (np.linalg.norm(c[0]) * np.linalg.norm(c[1]) or np.nan)
        angle = float(np.degrees(np.arccos(np.clip(cos, -1, 1)))) if np.isfinite(cos) else 0.0
        out.append(SymbolPair(letter, (int(regs[0]), int(regs[1])), (len(p[0]), len(p[1])),
                              angle, _in_open_half_plane(np.vstack([p[0], -p[1]]))))
    return out


def separated_regions(mapping: gridworld.SensorMapping) -> np.ndarray:
    """For each region, whether the minimized topology FSA (Sect. 3.5.2, as
    :func:`replica.experiments.ch3_automata.topology_automata` builds it) has a state from
    which the agent may be in that region but not in the other region of its symbol: where the
    readings so far can tell the two apart."""
    small = automata.topology_fsa(mapping.grid, mapping.alphabet).minimize()
    sym = mapping.region_symbols()
    twin = {}
    for s in range(mapping.n_symbols):
        regs = np.flatnonzero(sym == s)
        if len(regs) == 2:
            twin[f"q[r{regs[0]}]"], twin[f"q[r{regs[1]}]"] = f"q[r{regs[1]}]", f"q[r{regs[0]}]"
    seen = set()
    for members in small.members:
        seen |= {q for q in members if q in twin and twin[q] not in members}
    return np.array([f"q[r{r}]" in seen for r in range(mapping.n_regions)])


def voronoi_mapping(name: str, sites, size: int = 11,
                    alphabet: str = "ABCD") -> gridworld.SensorMapping:
    """Each cell takes the symbol of its nearest site (Euclidean; a tie goes to the first
    site); the goal is the central cell. ``sites``: ``(symbol index, dx, dy)`` with the offsets
    from the goal, ``x`` to the right, ``y`` down."""
    if size < 3 or size % 2 == 0:
        raise ValueError(f"size must be odd and >= 3 (a central goal), got {size}")
    sites = np.asarray(sites, dtype=float)
    if sites.ndim != 2 or sites.shape[1] != 3 or len(sites) == 0:
        raise ValueError(f"sites must have shape (n, 3), got {sites.shape}")
    c = size // 2
    ys, xs = np.mgrid[0:size, 0:size]
    d2 = ((xs - c)[..., None] - sites[:, 1]) ** 2 + ((ys - c)[..., None] - sites[:, 2]) ** 2
    grid = sites[:, 0].astype(np.int64)[d2.argmin(axis=-1)]
    grid[c, c] = gridworld.GOAL
    return gridworld.SensorMapping(name, grid, tuple(alphabet))


def opposite_sites(angles_deg, radii) -> list[tuple[int, float, float]]:
    """Symbol ``s`` gets two sites on opposite rays from the goal: at ``radii[s][0]`` along the
    angle ``angles_deg[s]`` (from +x towards +y, i.e. clockwise on the drawn grid) and at
    ``radii[s][1]`` along the opposite ray."""
    out = []
    for s, (a, (r0, r1)) in enumerate(zip(angles_deg, radii)):
        u = np.array([np.cos(np.radians(a)), np.sin(np.radians(a))])
        out += [(s, *(r0 * u)), (s, *(-r1 * u))]
    return out


def admissible(mapping: gridworld.SensorMapping, min_best_steps: float = MIN_BEST_FIXED_STEPS,
               n_regions: int = 8) -> tuple[bool, float]:
    """``(ok, best fixed policy's mean steps)``: ok when the layout has ``n_regions`` regions,
    each symbol on two of them on opposite sides of the goal, no symmetry, every region told
    apart from its twin by the minimized topology FSA, and no fixed symbol -> action policy
    below ``min_best_steps`` mean steps (NaN when an earlier test fails)."""
    if mapping.n_regions != n_regions or np.bincount(
            mapping.region_symbols(), minlength=mapping.n_symbols).tolist() != \
            [2] * mapping.n_symbols:
        return False, float("nan")
    if not all(p.opposite for p in opposite_pairs(mapping)) or symmetries(mapping):
        return False, float("nan")
    best = gridworld.best_fixed_policy(mapping)[1]
    if best < min_best_steps:
        return False, best
    return bool(separated_regions(mapping).all()), best


def design_mapping2(n_candidates: int = 20000, seed: int = 0, progress: bool = False) -> dict:
    """The seeded search behind the replica's mapping 2.

    Candidate ``k`` draws 4 distinct line angles from 0, 5, ..., 175 degrees (sorted: A gets
    the smallest) and, for each, two distances from 1 to 6 cells in steps of 0.5; the layout is
    :func:`voronoi_mapping` of :func:`opposite_sites`. Among the :func:`admissible` ones the
    layout with the largest best-fixed-policy mean is kept (the first on a tie). Returns the
    mapping, its parameters, the candidate index and the counts of the search.
    """
    seed = check_seed(seed)
    from tqdm.auto import tqdm

    rng = check_random_state(seed)
    best = None
    n_ok = 0
    for k in tqdm(range(n_candidates), desc="mapping 2 layouts", disable=not progress):
        angles = np.sort(rng.choice(36, size=4, replace=False)) * 5
        radii = rng.integers(2, 13, size=(4, 2)) / 2
        m = voronoi_mapping("mapping2", opposite_sites(angles, radii))
        ok, steps = admissible(m)
        if not ok:
            continue
        n_ok += 1
        if best is None or steps > best["best_fixed_steps"]:
            best = {"mapping": m, "candidate": k, "best_fixed_steps": steps,
                    "angles_deg": angles.tolist(), "radii": radii.tolist()}
    if best is None:
        raise RuntimeError(f"no admissible layout among {n_candidates} candidates (seed {seed})")
    return {**best, "n_candidates": n_candidates, "n_admissible": n_ok, "seed": seed}
