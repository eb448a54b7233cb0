"""The sensor-based goal-finding task of thesis Sect. 3.5.1.

An agent walks on an ``n x n`` grid (11 x 11 in the thesis) towards a fixed goal cell (the
centre). It never knows where it is: before each step it reads the sensor measurement of its
cell, a symbol of a finite alphabet, and moves to one of its 8 neighbours. A move off the grid
leaves it where it was, and it is not told. A trial ends at the goal or after a number of steps
(100). The same symbol is read in several regions, which makes the task non-Markovian.

A :class:`SensorMapping` is the sensing function ``S: (x, y) -> Sigma``, kept as an integer grid
``grid[y, x]`` of symbol indices with -1 at the goal. The thesis's two mappings (Fig. 3.7) are
not printed; the replica's designs are in ``data/gridworld_mappings.json`` (see
:func:`load_mappings`).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from replica._validation import check_random_state
from replica.learning import automata

__all__ = ["ACTIONS", "ACTION_NAMES", "SensorMapping", "load_mappings", "move", "random_walk",
           "random_sequences", "find_walk", "optimal_steps", "policy_steps", "best_fixed_policy"]

#: The 8 moves (dx, dy) with y growing downwards (row index): N, NE, E, SE, S, SW, W, NW.
ACTIONS = np.array([(0, -1), (1, -1), (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1)],
                   dtype=np.int64)
ACTION_NAMES = ("N", "NE", "E", "SE", "S", "SW", "W", "NW")
GOAL = -1


@dataclass(frozen=True, eq=False)
class SensorMapping:
    """The sensing function of a grid world: ``grid[y, x]`` symbol index, -1 at the goal."""

    name: str
    grid: np.ndarray
    alphabet: tuple[str, ...]

    def __post_init__(self):
        g = np.asarray(self.grid)
        if g.ndim != 2 or g.shape[0] != g.shape[1] or g.shape[0] < 2:
            raise ValueError(f"grid must be a square 2-D array, got shape {g.shape}")
        if not np.issubdtype(g.dtype, np.integer):
            raise ValueError(f"grid must hold integer symbol indices, got dtype {g.dtype}")
        if int((g == GOAL).sum()) != 1:
            raise ValueError(f"grid must have exactly one goal cell (-1), got {(g == GOAL).sum()}")
        if len(self.alphabet) == 0 or len(set(self.alphabet)) != len(self.alphabet):
            raise ValueError(f"alphabet must be non-empty and without repeats: {self.alphabet!r}")
        if g.min() < GOAL or g.max() >= len(self.alphabet):
            raise ValueError(f"grid symbols must lie in 0..{len(self.alphabet) - 1} (or -1 for "
                             f"the goal), got {g.min()}..{g.max()}")
        object.__setattr__(self, "grid", np.ascontiguousarray(g, dtype=np.int64))
        object.__setattr__(self, "alphabet", tuple(self.alphabet))

    @classmethod
    def from_rows(cls, name: str, rows, alphabet: str) -> SensorMapping:
        """From rows of letters, ``'*'`` marking the goal (row 0 is the top row)."""
        index = {s: i for i, s in enumerate(alphabet)}
        try:
            grid = [[GOAL if c == "*" else index[c] for c in row] for row in rows]
        except KeyError as exc:
            raise ValueError(f"mapping {name!r}: symbol {exc.args[0]!r} is not in the alphabet "
                             f"{alphabet!r}") from None
        if len({len(r) for r in rows}) != 1:
            raise ValueError(f"mapping {name!r}: rows have different lengths")
        return cls(name, np.array(grid), tuple(alphabet))

    @property
    def size(self) -> int:
        return self.grid.shape[0]

    @property
    def goal(self) -> tuple[int, int]:
        """``(x, y)`` of the goal cell."""
        y, x = np.argwhere(self.grid == GOAL)[0]
        return int(x), int(y)

    @property
    def n_symbols(self) -> int:
        return len(self.alphabet)

    @property
    def n_cells(self) -> int:
        """Cells other than the goal."""
        return self.size * self.size - 1

    def rows(self) -> list[str]:
        """The mapping as rows of letters (``'*'`` at the goal)."""
        return ["".join("*" if v == GOAL else self.alphabet[v] for v in row) for row in self.grid]

    def regions(self) -> np.ndarray:
        """Region label of every cell (8-connected cells of one symbol, Eq. 3.22), numbered
        symbol by symbol; the goal is the last label (see
        :func:`replica.learning.automata.regions`)."""
        return automata.regions(self.grid)

    @property
    def n_regions(self) -> int:
        """Connected regions, the goal excluded (10 and 8 in the thesis's Fig. 3.7)."""
        return int(self.regions().max())

    def region_symbols(self) -> np.ndarray:
        """Symbol index of each region."""
        return automata.region_symbols(self.grid)[: self.n_regions]

    def encode(self, readings) -> np.ndarray:
        """Symbol indices of a string or sequence of letters; ValueError on an unknown one."""
        index = {s: i for i, s in enumerate(self.alphabet)}
        try:
            return np.array([index[c] for c in readings], dtype=np.int64)
        except KeyError as exc:
            raise ValueError(f"unknown symbol {exc.args[0]!r}; the alphabet of {self.name} is "
                             f"{''.join(self.alphabet)}") from None


def load_mappings(path: str | os.PathLike | None = None) -> dict[str, SensorMapping]:
    """The designed mappings of Fig. 3.7 (``data/gridworld_mappings.json`` by default).

    Each entry gives the rows and a ``design`` note; mapping 2 also lists the ``properties``
    Sect. 3.5 states for it, as the replica reads them, and the ``construction`` that found it
    (:func:`replica.tasks.gridworld_design.design_mapping2`, which regenerates it).
    """
    if path is None:
        from replica._project import project_root

        path = project_root() / "data" / "gridworld_mappings.json"
    try:
        spec = json.loads(Path(path).read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: line {exc.lineno}, column {exc.colno}: not valid JSON "
                         f"({exc.msg})") from None
    try:
        return {name: SensorMapping.from_rows(name, m["rows"], m["alphabet"])
                for name, m in spec["mappings"].items()}
    except (KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"{path}: expected {{'mappings': {{name: {{'rows': [...], "
                         f"'alphabet': ...}}}}}}, missing or malformed: {exc}") from None


@njit(cache=True, nogil=True)
def _move(x, y, action, size):
    nx = x + ACTIONS[action, 0]
    ny = y + ACTIONS[action, 1]
    if nx < 0 or ny < 0 or nx >= size or ny >= size:
        return x, y
    return nx, ny


def move(mapping: SensorMapping, x: int, y: int, action: int) -> tuple[int, int]:
    """The cell reached from ``(x, y)`` by ``action`` (0-7); off the grid the agent stays."""
    if isinstance(action, bool) or not isinstance(action, int | np.integer):
        raise TypeError(f"action must be an int in 0..7, got {type(action).__name__} "
                        f"{action!r}")
    if not 0 <= action < 8:
        raise ValueError(f"action must be in 0..7, got {action}")
    for name, v in (("x", x), ("y", y)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or not (
                0 <= v < mapping.size):
            raise ValueError(f"{name} must be a cell index in 0..{mapping.size - 1}, got {v!r}")
    nx, ny = _move(x, y, action, mapping.size)
    return int(nx), int(ny)


def random_walk(mapping: SensorMapping, max_len: int, random_state=None,
                start: tuple[int, int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A random walk from a random non-goal cell: ``(readings, cells)``.

    It ends on reaching the goal (the goal is not read) or after ``max_len`` readings.
    ``cells[t]`` is where ``readings[t]`` was read.
    """
    if max_len < 1:
        raise ValueError(f"max_len must be >= 1, got {max_len}")
    rng = check_random_state(random_state)
    if start is None:
        free = np.argwhere(mapping.grid != GOAL)
        y, x = free[rng.integers(len(free))]
    else:
        x, y = start
    readings, cells = [], []
    for _ in range(max_len):
        readings.append(mapping.grid[y, x])
        cells.append((x, y))
        x, y = _move(x, y, int(rng.integers(8)), mapping.size)
        if mapping.grid[y, x] == GOAL:
            break
    return np.array(readings, dtype=np.int64), np.array(cells, dtype=np.int64)


def random_sequences(mapping: SensorMapping, n: int, max_len: int,
                     random_state=None) -> list[np.ndarray]:
    """``n`` random-walk readings of variable length, each shorter than ``max_len``.

    Each walk has a length drawn uniformly from 2..max_len-1 and stops earlier at the goal
    (Sect. 3.5.3: "100 random sequences of variable length (less than 30 symbols)").
    """
    if n < 1 or max_len < 3:
        raise ValueError(f"need n >= 1 and max_len >= 3, got n={n}, max_len={max_len}")
    rng = check_random_state(random_state)
    return [random_walk(mapping, int(rng.integers(2, max_len)), rng)[0] for _ in range(n)]


def find_walk(mapping: SensorMapping, readings) -> list[tuple[int, int]] | None:
    """A walk whose readings are ``readings`` and whose last move enters the goal.

    Returns the cells visited (the goal last), or None when the mapping admits no such walk.
    Breadth-first over (cell, position in the string); the first walk found is returned.
    """
    sym = mapping.encode(readings)
    if len(sym) == 0:
        raise ValueError("readings must not be empty")
    n = mapping.size
    paths = {(int(x), int(y)): [(int(x), int(y))] for y, x in np.argwhere(mapping.grid == sym[0])}
    for k in range(len(sym)):
        nxt = {}
        for (x, y), path in sorted(paths.items()):
            for a in range(8):
                c = tuple(int(v) for v in _move(x, y, a, n))
                if c not in nxt:
                    nxt[c] = path + [c]
        if k + 1 < len(sym):
            paths = {c: p for c, p in nxt.items() if mapping.grid[c[1], c[0]] == sym[k + 1]}
        else:
            return nxt.get(mapping.goal)
    return None


def optimal_steps(mapping: SensorMapping) -> float:
    """Mean shortest number of steps to the goal over all non-goal starts (an agent that knows
    its cell): the Chebyshev distance, with 8-neighbour moves."""
    gx, gy = mapping.goal
    ys, xs = np.nonzero(mapping.grid != GOAL)
    return float(np.mean(np.maximum(np.abs(xs - gx), np.abs(ys - gy))))


@njit(cache=True, nogil=True)
def _policy_steps(grid, policy, max_steps):
    """Steps to the goal from every cell under a deterministic symbol -> action policy.

    The walk from each cell is a path in a functional graph, so each cell's count is one more
    than its successor's; cycles never reach the goal and count ``max_steps``.
    """
    n = grid.shape[0]
    steps = np.full((n, n), -1, dtype=np.int64)
    state = np.zeros((n, n), dtype=np.int64)  # 0 unseen, 1 on the current path, 2 done
    path_x = np.empty(n * n + 1, dtype=np.int64)
    path_y = np.empty(n * n + 1, dtype=np.int64)
    for y0 in range(n):
        for x0 in range(n):
            if state[y0, x0] == 2:
                continue
            m = 0
            x, y = x0, y0
            tail = 0
            while True:
                if grid[y, x] == -1:
                    tail = 0
                    state[y, x] = 2
                    steps[y, x] = 0
                    break
                if state[y, x] == 2:
                    tail = steps[y, x]
                    break
                if state[y, x] == 1:  # a cycle: nothing on this path reaches the goal
                    tail = max_steps
                    break
                state[y, x] = 1
                path_x[m] = x
                path_y[m] = y
                m += 1
                x, y = _move(x, y, policy[grid[y, x]], n)
            for k in range(m - 1, -1, -1):
                tail = min(tail + 1, max_steps)
                steps[path_y[k], path_x[k]] = tail
                state[path_y[k], path_x[k]] = 2
    return steps


def policy_steps(mapping: SensorMapping, policy, max_steps: int = 100) -> np.ndarray:
    """Steps to the goal from every cell (``grid`` shape) for a fixed symbol -> action policy,
    capped at ``max_steps``; 0 at the goal."""
    policy = np.asarray(policy, dtype=np.int64)
    if policy.shape != (mapping.n_symbols,) or policy.min() < 0 or policy.max() > 7:
        raise ValueError(f"policy must give one action 0..7 per symbol ({mapping.n_symbols}), "
                         f"got {policy!r}")
    return _policy_steps(mapping.grid, policy, max_steps)


@njit(cache=True, nogil=True)
def _best_fixed_policy(grid, n_symbols, max_steps):
    n_pol = 8**n_symbols
    policy = np.zeros(n_symbols, dtype=np.int64)
    best = np.inf
    best_code = 0
    n_cells = grid.size - 1
    for code in range(n_pol):
        c = code
        for s in range(n_symbols):
            policy[s] = c % 8
            c //= 8
        total = _policy_steps(grid, policy, max_steps).sum()
        mean = total / n_cells
        if mean < best:
            best = mean
            best_code = code
    for s in range(n_symbols):
        policy[s] = best_code % 8
        best_code //= 8
    return policy, best


def best_fixed_policy(mapping: SensorMapping, max_steps: int = 100) -> tuple[np.ndarray, float]:
    """The best deterministic symbol -> action policy by exhaustive search (8**n_symbols).

    Returns ``(policy, mean steps)`` with the mean over all non-goal starts, each capped at
    ``max_steps``: the best an agent reacting to the current symbol alone can do without
    randomness.
    """
    if mapping.n_symbols > MAX_EXHAUSTIVE_SYMBOLS:
        raise ValueError(f"an exhaustive search over {mapping.n_symbols} symbols would try "
                         f"8**{mapping.n_symbols} policies; it is limited to "
                         f"{MAX_EXHAUSTIVE_SYMBOLS} symbols (8**{MAX_EXHAUSTIVE_SYMBOLS} = "
                         f"{8 ** MAX_EXHAUSTIVE_SYMBOLS:,} policies)")
    if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
        raise ValueError(f"max_steps must be a positive int, got {max_steps!r}")
    policy, mean = _best_fixed_policy(mapping.grid, mapping.n_symbols, max_steps)
    return policy, float(mean)


#: the largest symbol count :func:`best_fixed_policy` searches exhaustively (about a minute)
MAX_EXHAUSTIVE_SYMBOLS = 7
