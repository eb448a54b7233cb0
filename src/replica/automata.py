"""Finite state automata of the goal-finding task (thesis Sect. 3.5.2) and of extracted FSAs.

The walk of an agent through the grid world generates a string of sensor symbols; the set of
all such strings is a regular language ``L``, recognised by an FSA ``(Q, Sigma, delta, q0, F)``
[Hopcroft and Ullman 1979]. Two are built from the grid (Sect. 3.5.2):

* the *cell-FSA* (:func:`cell_fsa`): a state ``q[x,y]`` per cell and a distinct ``q0``::

      delta(q0, lambda)         -> q[x,y]             for every (x, y) != (x_f, y_f)
      delta(q[x,y], S(x,y))     -> q[x_i,y_j]         for every 8-neighbour (x_i, y_j)
      delta(q[x,y], S(x,y))     -> q[x,y]             if (x, y) is a bounding cell

  (reading the symbol of the cell it stands on, the agent moves; a move off the grid leaves it
  in place, so the symbol labelling a transition is that of the cell being *left*). The goal
  state has no outgoing transition: the walk ends there, and the goal is never read.
* the *topology-FSA* (:func:`topology_fsa`) over the regions ``R`` (Eq. 3.22: connected sets of
  cells sharing one symbol; 8-connectivity; the goal is a region ``r_f`` of its own)::

      delta(q0, lambda)     -> q[r]
      delta(q[r], S(r))     -> q[r]  and  q[r']  for every region r' adjacent to r     (r != r_f)

  Every string of the cell-FSA is a string of the topology-FSA, ``L(cell) <= L(topology)``.

Both are non-deterministic (:class:`NFAutomaton`); :meth:`NFAutomaton.determinize` (subset
construction of the reachable subsets, from the lambda-closure of ``q0``) and :func:`minimize`
(Hopcroft) give the deterministic :class:`Automaton` of Figs. 3.8 and 3.9. An FSA extracted from
an Elman network by dynamic state partitioning (Figs. 3.12, 3.15) is given as observed triples
``(cell, symbol, next cell)`` to :func:`from_transitions` and goes the same way. Determinisation
and minimisation are automata-lib's (``DFA.from_nfa``, ``DFA.minify``); only the thesis's
constructions are written here.

Conventions
-----------
Accepting states. The thesis sets ``F = Q \\ {q0}``: the agent may stop anywhere. Since
``q0``'s lambda-closure holds accepting states (every cell or region state), the empty string is
accepted too (the agent that has not moved yet), so in every automaton here *all states are
accepting*, ``q0`` and its deterministic image included. The languages are prefix-closed: a
string is rejected only when some symbol cannot be read, and minimisation (merging states with
the same future strings) is consistent with that. An FSA given by :func:`from_transitions` has
every state accepting as well.

Partial automata. A missing transition is an impossible reading: no trap (dead) state is added,
``delta`` holds -1 there, and ``n_transitions`` counts the defined entries only. These are the
counts the thesis reports: 23 states / 113 transitions (< 23 x 6) for Fig. 3.12 and 13 / 48
(< 13 x 4) for Fig. 3.15 are partial minimal DFAs. :attr:`NFAutomaton.n_transitions` counts the
``(state, symbol, next)`` triples, not the lambda moves (:attr:`NFAutomaton.epsilon`).

State numbering. The states of an :class:`Automaton` built here are numbered breadth-first from
the initial state (``initial == 0``), symbols in alphabet order, so two minimal automata of the
same language are identical arrays. A determinised state is named after the set of NFA states it
stands for (``{q[r0],q[r3]}``); the lambda-closure of ``q0`` is named ``q0``.

Example
-------
>>> import numpy as np
>>> from replica.automata import topology_fsa, minimize
>>> grid = np.array([[0, 0, 1], [0, -1, 1], [2, 2, 1]])
>>> nfa = topology_fsa(grid, ("A", "B", "C"))
>>> dfa = nfa.minimize()
>>> dfa.accepts("AAB"), dfa.accepts("AC")
(True, True)
"""

from __future__ import annotations

import re
from collections import deque
from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from numbers import Integral

import numpy as np
from scipy import ndimage

__all__ = ["Automaton", "NFAutomaton", "minimize", "cell_fsa", "topology_fsa", "regions",
           "region_adjacency", "region_symbols", "from_transitions", "is_sublanguage",
           "transition_table_for_learning", "GOAL"]

#: Grid value of the goal cell.
GOAL = -1
_EIGHT = np.ones((3, 3), dtype=int)


# ---------------------------------------------------------------------- validation helpers
def _check_alphabet(alphabet, name: str = "alphabet") -> tuple[str, ...]:
    if isinstance(alphabet, str):
        raise ValueError(f"{name} must be a sequence of symbol strings such as "
                         f"tuple({alphabet!r}), got the string {alphabet!r}")
    try:
        alpha = tuple(alphabet)
    except TypeError:
        raise ValueError(f"{name} must be a sequence of symbol strings, got "
                         f"{type(alphabet).__name__}") from None
    if len(alpha) == 0:
        raise ValueError(f"{name} must not be empty")
    bad = [s for s in alpha if not isinstance(s, str) or s == ""]
    if bad:
        raise ValueError(f"{name} must hold non-empty strings, got {bad[0]!r}")
    if len(set(alpha)) != len(alpha):
        dup = sorted({s for s in alpha if alpha.count(s) > 1})
        raise ValueError(f"{name} has repeated symbols {dup}")
    return alpha


def _check_grid(grid, alphabet=None) -> np.ndarray:
    """``grid`` as a 2-D int64 array with exactly one goal (-1); symbols checked if given."""
    g = np.asarray(grid)
    if g.ndim != 2:
        raise ValueError(f"grid must be 2-D (rows y, columns x), got shape {g.shape}")
    if g.size < 2:
        raise ValueError(f"grid must have a goal and at least one other cell, got shape {g.shape}")
    if not np.issubdtype(g.dtype, np.integer):
        raise ValueError(f"grid must hold integer symbol indices, got dtype {g.dtype}")
    n_goal = int(np.count_nonzero(g == GOAL))
    if n_goal != 1:
        raise ValueError(f"grid must have exactly one goal cell (-1), got {n_goal}")
    if g.min() < GOAL:
        raise ValueError(f"grid symbol indices must be >= 0 (or -1 for the goal), got {g.min()}")
    if alphabet is not None and g.max() >= len(alphabet):
        raise ValueError(f"grid symbol index {g.max()} is out of range for an alphabet of "
                         f"{len(alphabet)} symbols (0..{len(alphabet) - 1})")
    return np.ascontiguousarray(g, dtype=np.int64)


def _symbol_index(s, alphabet: tuple[str, ...], where: str) -> int:
    if isinstance(s, str):
        try:
            return alphabet.index(s)
        except ValueError:
            raise ValueError(f"unknown symbol {s!r} {where}; the alphabet is {alphabet}") from None
    if isinstance(s, Integral) and not isinstance(s, bool):
        if 0 <= s < len(alphabet):
            return int(s)
        raise ValueError(f"symbol index {s} {where} is out of range 0..{len(alphabet) - 1}")
    raise ValueError(f"a symbol must be a letter of {alphabet} or its index, got {s!r} {where}")


def _symbols(sequence, alphabet: tuple[str, ...]) -> list[int]:
    """Symbol indices of ``sequence`` (letters, indices, or a string of one-letter symbols)."""
    if isinstance(sequence, str):
        if any(len(s) != 1 for s in alphabet):
            raise ValueError("a string can be read only when every symbol is one character; "
                             f"pass a sequence of symbols of {alphabet}")
        sequence = list(sequence)
    elif isinstance(sequence, np.ndarray):
        if sequence.ndim != 1:
            raise ValueError(f"symbols must be 1-D, got shape {sequence.shape}")
        sequence = sequence.tolist()
    try:
        items = list(sequence)
    except TypeError:
        raise ValueError(f"symbols must be a sequence, got {type(sequence).__name__}") from None
    return [_symbol_index(s, alphabet, f"at position {t}") for t, s in enumerate(items)]


def _natural_key(text: str):
    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", text)]


def _set_name(members: Iterable, nfa_initial=None) -> str:
    members = frozenset(members)
    if nfa_initial is not None and nfa_initial in members:
        return str(nfa_initial)
    return "{" + ",".join(sorted((str(m) for m in members), key=_natural_key)) + "}"


# ---------------------------------------------------------------------- deterministic automaton
@dataclass(frozen=True, eq=False)
class Automaton:
    """A deterministic, possibly partial, FSA whose states are all accepting.

    Parameters
    ----------
    n_states : int
        ``|Q|``; states are ``0 .. n_states - 1``.
    alphabet : tuple of str
        ``Sigma``; symbol ``k`` is ``alphabet[k]``.
    delta : ndarray of int64, shape (n_states, len(alphabet))
        ``delta[q, k]`` the next state, -1 where the transition is missing (impossible reading).
    initial : int
        ``q0``.
    state_names : tuple of str
        A readable name per state (the cells or regions it stands for).
    members : tuple of frozenset, optional
        The NFA states each state stands for, when it comes from :meth:`NFAutomaton.determinize`
        (kept, as unions, by :func:`minimize`).

    ``delta`` is stored as a read-only int64 copy. Two automata are ``==`` when their alphabet,
    ``delta``, ``initial`` and ``state_names`` agree (``members`` is not compared); for the same
    language use :meth:`equivalent`.
    """

    n_states: int
    alphabet: tuple[str, ...]
    delta: np.ndarray
    initial: int = 0
    state_names: tuple[str, ...] | None = None
    members: tuple[frozenset, ...] | None = field(default=None, repr=False)

    def __post_init__(self):
        if (not isinstance(self.n_states, Integral) or isinstance(self.n_states, bool)
                or self.n_states < 1):
            raise ValueError(f"n_states must be a positive integer, got {self.n_states!r}")
        n = int(self.n_states)
        alpha = _check_alphabet(self.alphabet)
        d = np.asarray(self.delta)
        if d.shape != (n, len(alpha)):
            raise ValueError(f"delta must have shape (n_states, len(alphabet)) = "
                             f"{(n, len(alpha))}, got {d.shape}")
        if not np.issubdtype(d.dtype, np.integer):
            raise ValueError(f"delta must hold integer states, got dtype {d.dtype}")
        if d.size and (d.min() < -1 or d.max() >= n):
            raise ValueError(f"delta entries must lie in -1..{n - 1}, got {d.min()}..{d.max()}")
        if (not isinstance(self.initial, Integral) or isinstance(self.initial, bool)
                or not 0 <= self.initial < n):
            raise ValueError(f"initial must be a state in 0..{n - 1}, got {self.initial!r}")
        names = (tuple(str(q) for q in range(n)) if self.state_names is None
                 else tuple(self.state_names))
        if len(names) != n or not all(isinstance(s, str) for s in names):
            raise ValueError(f"state_names must be {n} strings, got {len(names)} item(s)")
        members = self.members
        if members is not None:
            members = tuple(frozenset(m) for m in members)
            if len(members) != n:
                raise ValueError(f"members must have one set per state ({n}), got {len(members)}")
        d = np.array(d, dtype=np.int64)
        d.setflags(write=False)
        object.__setattr__(self, "n_states", n)
        object.__setattr__(self, "alphabet", alpha)
        object.__setattr__(self, "delta", d)
        object.__setattr__(self, "initial", int(self.initial))
        object.__setattr__(self, "state_names", names)
        object.__setattr__(self, "members", members)

    def __eq__(self, other):
        if not isinstance(other, Automaton):
            return NotImplemented
        return (self.alphabet == other.alphabet and self.initial == other.initial
                and self.state_names == other.state_names
                and np.array_equal(self.delta, other.delta))

    def __hash__(self):
        return hash((self.alphabet, self.initial, self.state_names, self.delta.tobytes()))

    # -- sizes
    @property
    def n_symbols(self) -> int:
        return len(self.alphabet)

    @property
    def n_transitions(self) -> int:
        """Defined entries of ``delta`` (the partial DFA's transitions; no trap state)."""
        return int(np.count_nonzero(self.delta >= 0))

    @property
    def is_complete(self) -> bool:
        """True if every state has a transition on every symbol."""
        return bool(np.all(self.delta >= 0))

    # -- reading strings
    def _walk(self, symbols) -> tuple[int, int | None, int | None]:
        """(state reached, position of the first impossible symbol or None, its index)."""
        q = self.initial
        for t, k in enumerate(_symbols(symbols, self.alphabet)):
            nxt = int(self.delta[q, k])
            if nxt < 0:
                return q, t, k
            q = nxt
        return q, None, None

    def run(self, symbols) -> int:
        """The state reached from ``initial`` by reading ``symbols`` (letters or indices).

        Raises ``ValueError`` on an unknown symbol and on a missing transition (saying which).
        """
        q, t, k = self._walk(symbols)
        if t is not None:
            raise ValueError(f"no transition from state {q} ({self.state_names[q]}) on symbol "
                             f"{self.alphabet[k]!r} at position {t}: the string is rejected")
        return q

    def accepts(self, symbols) -> bool:
        """True if ``symbols`` can be read to the end (every state accepts; the empty string
        is accepted). A missing transition rejects; an unknown symbol is a ``ValueError``."""
        return self._walk(symbols)[1] is None

    def current_symbol_consistent(self) -> bool:
        """True if every state is entered on one symbol only.

        Then the state tells the symbol just read (the current sensor reading). States with no
        incoming transition (the initial state, as a rule) are not constrained.
        """
        entered = np.full(self.n_states, -1, dtype=np.int64)
        for q, k in zip(*np.nonzero(self.delta >= 0)):
            t = self.delta[q, k]
            if entered[t] == -1:
                entered[t] = k
            elif entered[t] != k:
                return False
        return True

    def equivalent(self, other: Automaton) -> bool:
        """True if ``other`` accepts the same strings (same alphabet required)."""
        if not isinstance(other, Automaton):
            raise ValueError(f"other must be an Automaton, got {type(other).__name__}")
        if other.alphabet != self.alphabet:
            return False
        return self.to_dfa() == other.to_dfa()

    # -- automata-lib
    def to_dfa(self):
        """This automaton as an automata-lib ``DFA`` (states 0..n-1, all final, partial)."""
        from automata.fa.dfa import DFA

        transitions = {q: {self.alphabet[k]: int(self.delta[q, k])
                           for k in range(self.n_symbols) if self.delta[q, k] >= 0}
                       for q in range(self.n_states)}
        return DFA(states=set(range(self.n_states)), input_symbols=set(self.alphabet),
                   transitions=transitions, initial_state=self.initial,
                   final_states=set(range(self.n_states)), allow_partial=not self.is_complete)

    # -- output
    def edges(self) -> dict[tuple[int, int], list[int]]:
        """Transitions grouped by ``(from, to)``: the symbol indices of each arc."""
        out: dict[tuple[int, int], list[int]] = {}
        for q in range(self.n_states):
            for k in range(self.n_symbols):
                t = int(self.delta[q, k])
                if t >= 0:
                    out.setdefault((q, t), []).append(k)
        return out

    def edge_label(self, symbols: Sequence[int]) -> str:
        return ",".join(self.alphabet[k] for k in symbols)

    def to_dot(self, name: str = "FSA") -> str:
        """Graphviz DOT text: every state a double circle (accepting), an arrow into the
        initial one, one arc per pair of states labelled with its symbols (``"A,B"``)."""
        def esc(s: str) -> str:
            return s.replace("\\", "\\\\").replace('"', '\\"')

        lines = [f'digraph "{esc(name)}" {{', "  rankdir=LR;",
                 "  node [shape=doublecircle];", '  __start [shape=point, label=""];']
        for q in range(self.n_states):
            lines.append(f'  {q} [label="{esc(self.state_names[q])}"];')
        lines.append(f"  __start -> {self.initial};")
        for (q, t), ks in self.edges().items():
            lines.append(f'  {q} -> {t} [label="{esc(self.edge_label(ks))}"];')
        lines.append("}")
        return "\n".join(lines) + "\n"

    def _ring_order(self, states: list) -> list:
        """``states`` in an order round a circle that keeps the arcs between them short: the
        total chord length is lowered by reversing stretches of the order (2-opt) until no
        reversal shortens it; deterministic."""
        n = len(states)
        if n < 4:
            return list(states)
        idx = {q: k for k, q in enumerate(states)}
        links = {(idx[a], idx[b]) for (a, b) in self.edges() if a != b and a in idx and b in idx}
        links = sorted({(min(a, b), max(a, b)) for a, b in links})
        order = list(range(n))

        def cost(order):
            where = np.empty(n, dtype=int)
            where[order] = np.arange(n)
            return sum(np.sin(np.pi * abs(int(where[a]) - int(where[b])) / n) for a, b in links)

        best = cost(order)
        improved = True
        while improved:
            improved = False
            for i in range(1, n - 1):
                for j in range(i + 1, n):
                    trial = order[:i] + order[i:j + 1][::-1] + order[j + 1:]
                    c = cost(trial)
                    if c < best - 1e-12:
                        order, best, improved = trial, c, True
        return [states[k] for k in order]

    def draw(self, ax=None, layout: str = "circular", node_labels: str = "index",
             seed: int = 0, node_size: float = 600.0, font_size: float = 8.0):
        """Draw the states and labelled transitions with matplotlib (Figs. 3.8, 3.12).

        ``layout`` is ``"circular"``, ``"shell"`` (the initial state in the centre, the others
        on a circle: the layout of an automaton whose initial state reaches every other),
        ``"spring"`` (seeded by ``seed``) or ``"kamada_kawai"`` (networkx layouts);
        ``node_labels`` is ``"index"`` or ``"names"``. The initial state is drawn with a heavy
        outline and an entering arrow; a self-loop leaves its state where the fewest arcs do;
        the symbols of parallel transitions are written together (``"A,B"``), each label on
        its arc at the point clearest of the states and of the labels already placed, and
        state labels are drawn above everything. Returns the axes.
        """
        import matplotlib.pyplot as plt
        import networkx as nx
        from matplotlib.patches import FancyArrowPatch
        from matplotlib.path import Path

        others = [q for q in range(self.n_states) if q != self.initial]
        layouts = {"circular": lambda g: nx.circular_layout(g),
                   "shell": lambda g: nx.shell_layout(g, [[self.initial],
                                                          self._ring_order(others)]),
                   "spring": lambda g: nx.spring_layout(g, seed=seed),
                   "kamada_kawai": lambda g: nx.kamada_kawai_layout(g)}
        if layout not in layouts:
            raise ValueError(f"layout must be one of {tuple(layouts)}, got {layout!r}")
        if node_labels not in ("index", "names"):
            raise ValueError(f"node_labels must be 'index' or 'names', got {node_labels!r}")
        if ax is None:
            _, ax = plt.subplots(figsize=(6, 6))
        g = nx.DiGraph()
        g.add_nodes_from(range(self.n_states))
        edges = self.edges()
        g.add_edges_from(edges)
        pos = (layouts[layout](g) if self.n_states > 1 else {0: np.zeros(2)})
        pos = {q: np.asarray(p, dtype=float) for q, p in pos.items()}
        xy = np.array([pos[q] for q in range(self.n_states)])
        span = max(np.ptp(xy, axis=0).max(), 1.0)
        centre = xy.mean(axis=0)
        # fixed limits, so that sizes in points convert to data units
        lo, hi = xy.min(axis=0) - 0.28 * span, xy.max(axis=0) + 0.28 * span
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_axis_off()
        box = ax.get_position()
        fw, fh = ax.figure.get_size_inches()
        per_point = max((hi[0] - lo[0]) / (72 * fw * box.width),
                        (hi[1] - lo[1]) / (72 * fh * box.height))  # data units per point
        r_node = 0.5 * np.sqrt(node_size) * per_point

        colours = ["#f4d58d" if q == self.initial else "#dbe9f6" for q in g.nodes]
        widths = [3.0 if q == self.initial else 1.0 for q in g.nodes]
        nodes = nx.draw_networkx_nodes(g, pos, ax=ax, node_size=node_size, node_color=colours,
                                       edgecolors="black", linewidths=widths)
        nodes.set_zorder(3)
        labels = {q: (str(q) if node_labels == "index" else self.state_names[q]) for q in g.nodes}
        for q, text in labels.items():
            ax.text(*pos[q], text, fontsize=font_size, ha="center", va="center", zorder=5)
        rad = 0.15
        arcs = [e for e in edges if e[0] != e[1]]
        if arcs:
            nx.draw_networkx_edges(g, pos, edgelist=arcs, ax=ax, node_size=node_size,
                                   arrows=True, arrowstyle="-|>",
                                   connectionstyle=f"arc3,rad={rad}")

        def free_direction(q, taken=()):
            """The unit vector out of ``q`` farthest in angle from its arcs and ``taken``;
            among near ties the one pointing away from the layout's centre."""
            used = [np.arctan2(*(pos[t] - pos[q])[::-1]) for (a, t) in arcs if a == q]
            used += [np.arctan2(*(pos[a] - pos[q])[::-1]) for (a, t) in arcs if t == q]
            used += [np.arctan2(d[1], d[0]) for d in taken]
            out = pos[q] - centre
            away = np.arctan2(out[1], out[0]) if np.hypot(*out) > 1e-9 else np.pi / 2
            cand = away + np.deg2rad(np.arange(0, 360, 5))
            if not used:
                return np.array([np.cos(away), np.sin(away)])
            gap = np.array([min(abs((c - u + np.pi) % (2 * np.pi) - np.pi) for u in used)
                            for c in cand])
            best = cand[np.flatnonzero(gap >= gap.max() - np.deg2rad(10))]
            off = np.abs((best - away + np.pi) % (2 * np.pi) - np.pi)
            a = best[np.argmin(off)]
            return np.array([np.cos(a), np.sin(a)])

        # obstacles for the labels: (centre, radius) in data units
        obstacles = [(pos[q], r_node) for q in range(self.n_states)]
        arrow_dir = {}
        p0 = pos[self.initial]
        start = free_direction(self.initial)
        arrow_dir[self.initial] = start
        length = min(0.2 * span, 4.5 * r_node)
        ax.annotate("", xy=p0, xytext=p0 + (r_node + length) * start, zorder=2,
                    arrowprops=dict(arrowstyle="-|>", lw=2.0, color="firebrick",
                                    shrinkA=0, shrinkB=0.6 * np.sqrt(node_size)))
        for f in np.linspace(0.3, 1.0, 4):
            obstacles.append((p0 + (r_node + f * length) * start, 0.25 * length))

        r_label = 0.75 * font_size * per_point  # half a line of text, with a margin
        placed = []

        def place(candidates, text):
            half = r_label * max(1.0, 0.6 * len(text))

            def clearance(c):
                gaps = [np.hypot(*(c - o)) - r - half for o, r in obstacles]
                gaps += [np.hypot(*(c - o)) - r - half for o, r in placed]
                return min(gaps)

            scores = [clearance(c) for c in candidates]
            ok = [k for k, s in enumerate(scores) if s >= 0.2 * r_label]
            best = candidates[ok[0] if ok else int(np.argmax(scores))]
            placed.append((best, half))
            ax.text(*best, text, fontsize=font_size, ha="center", va="center", zorder=4,
                    bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.85))

        def rot(v, deg):
            a = np.deg2rad(deg)
            return np.array([v[0] * np.cos(a) - v[1] * np.sin(a),
                             v[0] * np.sin(a) + v[1] * np.cos(a)])

        # self-loops: a drop-shaped arc leaving the state in its free direction
        loop_len = 3.2 * r_node
        loops = {}
        for (q, t) in edges:
            if q != t:
                continue
            u = free_direction(q, taken=[arrow_dir[q]] if q in arrow_dir else ())
            loops[q] = u
            p = pos[q]
            verts = [p + r_node * rot(u, 35), p + loop_len * rot(u, 40),
                     p + loop_len * rot(u, -40), p + r_node * rot(u, -35)]
            ax.add_patch(FancyArrowPatch(path=Path(verts, [1, 4, 4, 4]), arrowstyle="-|>",
                                         mutation_scale=10, color="k", lw=1.0,
                                         shrinkA=0, shrinkB=0, zorder=2))
            obstacles.append((p + 0.55 * loop_len * u, 0.35 * loop_len))
        for (q, t), ks in edges.items():
            text = self.edge_label(ks)
            if q == t:
                u = loops[q]
                place([pos[q] + (0.7 * loop_len + r_label * max(1.0, 0.3 * len(text))) * u],
                      text)
                continue
            p, r = pos[q], pos[t]
            d = r - p
            c = (p + r) / 2 + rad * np.array([d[1], -d[0]])  # arc3's control point
            ts = (0.5, 0.42, 0.58, 0.34, 0.66, 0.27, 0.73, 0.2, 0.8)
            place([(1 - s) ** 2 * p + 2 * (1 - s) * s * c + s ** 2 * r for s in ts], text)
        return ax


def _bfs(dfa, alphabet: tuple[str, ...]) -> tuple[list, np.ndarray]:
    """The states of an automata-lib DFA reachable from its initial state, numbered breadth-first
    (symbols in alphabet order), and the ``delta`` array of that numbering."""
    order = {dfa.initial_state: 0}
    queue = deque([dfa.initial_state])
    rows = []
    while queue:
        lookup = dfa.transitions.get(queue.popleft(), {})
        row = []
        for sym in alphabet:
            t = lookup.get(sym)
            if t is None:
                row.append(-1)
                continue
            if t not in order:
                order[t] = len(order)
                queue.append(t)
            row.append(order[t])
        rows.append(row)
    return sorted(order, key=order.get), np.array(rows, dtype=np.int64).reshape(-1, len(alphabet))


def minimize(a: Automaton) -> Automaton:
    """The minimal partial DFA of ``a`` (automata-lib's Hopcroft ``DFA.minify``).

    All states accept, so two states merge when the same strings can be read from them; states
    unreachable from ``initial`` are dropped and no trap state is added. The result is numbered
    breadth-first from its initial state. A state that merges several is named after the union
    of the NFA states they stand for (``a.members``; the initial state keeps its name, e.g.
    ``q0``) or, without ``members``, after their names joined by ``|``.
    """
    if not isinstance(a, Automaton):
        raise ValueError(f"a must be an Automaton, got {type(a).__name__}")
    small = a.to_dfa().minify(retain_names=True)   # states: frozensets of a's states
    classes, delta = _bfs(small, a.alphabet)
    classes = [sorted(c) for c in classes]
    members = None
    if a.members is not None:
        members = tuple(frozenset().union(*(a.members[q] for q in c)) for c in classes)
        initial_special = a.state_names[a.initial] != _set_name(a.members[a.initial])
        names = tuple(a.state_names[c[0]] if len(c) == 1 else
                      a.state_names[a.initial] if (initial_special and a.initial in c) else
                      _set_name(m) for c, m in zip(classes, members))
    else:
        names = tuple("|".join(a.state_names[q] for q in c) for c in classes)
    return Automaton(len(classes), a.alphabet, delta, 0, names, members)


# ---------------------------------------------------------------------- non-deterministic
@dataclass(frozen=True)
class NFAutomaton:
    """A non-deterministic FSA with lambda moves from its initial state; all states accept.

    Parameters
    ----------
    states : tuple of hashable
        ``Q`` (including ``initial``).
    alphabet : tuple of str
    transitions : dict[state, dict[int, frozenset[state]]]
        ``transitions[q][k]`` is the set ``delta(q, alphabet[k])``; absent keys mean no move.
    initial : hashable
        ``q0``.
    epsilon : frozenset of states
        The lambda-transitions ``delta(q0, lambda)`` (the thesis's moves from ``q0`` to every
        cell or region; empty for an extracted FSA).
    """

    states: tuple
    alphabet: tuple[str, ...]
    transitions: dict
    initial: Hashable
    epsilon: frozenset = frozenset()

    def __post_init__(self):
        alpha = _check_alphabet(self.alphabet)
        try:
            states = tuple(self.states)
            index = set(states)
        except TypeError:
            raise ValueError("states must be a sequence of hashable states") from None
        if len(index) != len(states):
            raise ValueError("states must not repeat")
        if self.initial not in index:
            raise ValueError(f"initial state {self.initial!r} is not in states")
        eps = frozenset(self.epsilon)
        if not eps <= index:
            raise ValueError(f"epsilon targets {sorted(map(str, eps - index))} are not states")
        if not isinstance(self.transitions, Mapping):
            raise ValueError(f"transitions must be a dict state -> {{symbol index: set of "
                             f"states}}, got {type(self.transitions).__name__}")
        trans: dict = {q: {} for q in states}
        for q, row in self.transitions.items():
            if q not in index:
                raise ValueError(f"transitions: {q!r} is not a state")
            if not isinstance(row, Mapping):
                raise ValueError(f"transitions[{q!r}] must be a dict symbol index -> states")
            for k, targets in row.items():
                k = _symbol_index(k, alpha, f"in transitions[{q!r}]")
                targets = frozenset(targets)
                if not targets <= index:
                    raise ValueError(f"transitions[{q!r}][{k}]: {sorted(map(str, targets - index))}"
                                     " are not states")
                if targets:
                    trans[q][k] = trans[q].get(k, frozenset()) | targets
        object.__setattr__(self, "states", states)
        object.__setattr__(self, "alphabet", alpha)
        object.__setattr__(self, "transitions", trans)
        object.__setattr__(self, "epsilon", eps)

    @property
    def n_states(self) -> int:
        """``|Q|``, ``q0`` included."""
        return len(self.states)

    @property
    def n_transitions(self) -> int:
        """The number of ``(state, symbol, next)`` triples (lambda moves not counted)."""
        return sum(len(t) for row in self.transitions.values() for t in row.values())

    def triples(self) -> list[tuple]:
        """The ``(state, symbol index, next)`` triples in state and symbol order."""
        pos = {q: i for i, q in enumerate(self.states)}
        return [(q, k, t) for q in self.states for k in sorted(self.transitions[q])
                for t in sorted(self.transitions[q][k], key=pos.get)]

    def to_nfa(self):
        """This automaton as an automata-lib ``NFA`` (lambda is ``''``; every state final)."""
        from automata.fa.nfa import NFA

        trans = {q: {self.alphabet[k]: set(t) for k, t in row.items()}
                 for q, row in self.transitions.items()}
        if self.epsilon:
            trans[self.initial][""] = set(self.epsilon)
        return NFA(states=set(self.states), input_symbols=set(self.alphabet), transitions=trans,
                   initial_state=self.initial, final_states=set(self.states))

    def determinize(self) -> Automaton:
        """The DFA of the reachable subsets (automata-lib's ``DFA.from_nfa``, not minimised).

        Its initial state is the lambda-closure ``{q0} U epsilon`` (named ``q0``); a state
        reached by reading ``w`` is the set of NFA states reachable by ``w``. Empty subsets are
        not states: an impossible reading is a missing transition.
        """
        from automata.fa.dfa import DFA

        dfa = DFA.from_nfa(self.to_nfa(), retain_names=True, minify=False)
        subsets, delta = _bfs(dfa, self.alphabet)   # states: frozensets of NFA states
        q0 = self.initial if self.epsilon else None
        return Automaton(len(subsets), self.alphabet, delta, 0,
                         tuple(_set_name(m, q0) for m in subsets), tuple(subsets))

    def minimize(self) -> Automaton:
        """``minimize(self.determinize())``: the minimal partial DFA of this NFA's language."""
        return minimize(self.determinize())

    def accepts(self, symbols) -> bool:
        """True if some path reads ``symbols`` (simulation of the NFA; all states accept)."""
        current = {self.initial} | set(self.epsilon)
        for k in _symbols(symbols, self.alphabet):
            current = set().union(*(self.transitions[q].get(k, ()) for q in current))
            if not current:
                return False
        return True


def from_transitions(initial, triples, alphabet) -> NFAutomaton:
    """An NFA from observed transitions ``(from_state, symbol_index, to_state)``.

    This is how an FSA extracted from an Elman network by dynamic state partitioning
    (:func:`replica.elman.partition_transitions`) comes in: states are partition cells, the
    initial state is the cell of the initial hidden state, and there is no lambda move. A cell
    that follows two different cells on one symbol makes it non-deterministic. Every state is
    accepting.
    """
    alpha = _check_alphabet(alphabet)
    trans: dict = {}
    seen = [initial]
    known = {initial}
    try:
        items = list(triples)
    except TypeError:
        raise ValueError(f"triples must be an iterable of (from, symbol, to), got "
                         f"{type(triples).__name__}") from None
    for i, tr in enumerate(items):
        try:
            q, k, t = tr
        except (TypeError, ValueError):
            raise ValueError(f"triples[{i}] must be (from_state, symbol_index, to_state), "
                             f"got {tr!r}") from None
        k = _symbol_index(k, alpha, f"in triples[{i}]")
        for s in (q, t):
            try:
                new = s not in known
            except TypeError:
                raise ValueError(f"triples[{i}]: state {s!r} is not hashable") from None
            if new:
                known.add(s)
                seen.append(s)
        trans.setdefault(q, {}).setdefault(k, set()).add(t)
    rest = seen[1:]
    try:
        rest = sorted(rest)
    except TypeError:
        rest = sorted(rest, key=lambda s: _natural_key(repr(s)))
    return NFAutomaton((initial, *rest), alpha, trans, initial, frozenset())


# ---------------------------------------------------------------------- the grid world
def regions(grid) -> np.ndarray:
    """Region id of every cell: 8-connected components of cells sharing a symbol (Eq. 3.22).

    Non-goal regions are numbered symbol by symbol (then in ``scipy.ndimage.label`` order, as
    :meth:`replica.gridworld.SensorMapping.regions` does); the goal is the last region,
    ``r_f = labels.max()``, so ``labels.max()`` is the number of regions without the goal.
    """
    g = _check_grid(grid)
    lab = np.full(g.shape, -1, dtype=np.int64)
    nxt = 0
    for s in range(int(g.max()) + 1):
        comp, k = ndimage.label(g == s, structure=_EIGHT)
        lab[comp > 0] = comp[comp > 0] - 1 + nxt
        nxt += k
    lab[g == GOAL] = nxt
    return lab


def region_symbols(grid) -> np.ndarray:
    """Symbol index ``S(r)`` of every region of :func:`regions` (-1 for the goal region)."""
    g = _check_grid(grid)
    lab = regions(g)
    out = np.empty(int(lab.max()) + 1, dtype=np.int64)
    out[lab.ravel()] = g.ravel()
    return out


def _adjacency(lab: np.ndarray) -> np.ndarray:
    n = int(lab.max()) + 1
    adj = np.zeros((n, n), dtype=bool)
    h, w = lab.shape
    for dy, dx in ((0, 1), (1, 0), (1, 1), (1, -1)):
        # cells (y, x) and (y + dy, x + dx), both inside the grid
        y0, y1 = 0, h - dy
        x0, x1 = max(0, -dx), w - max(0, dx)
        a = lab[y0:y1, x0:x1].ravel()
        b = lab[y0 + dy:y1 + dy, x0 + dx:x1 + dx].ravel()
        adj[a, b] = True
        adj[b, a] = True
    np.fill_diagonal(adj, False)
    return adj


def region_adjacency(grid) -> np.ndarray:
    """``adj[r, r']``: regions ``r != r'`` touch (some cells are 8-neighbours); symmetric,
    False on the diagonal, shape ``(n_regions + 1, n_regions + 1)`` with the goal region last."""
    return _adjacency(regions(grid))


def cell_fsa(grid, alphabet) -> NFAutomaton:
    """The cell-FSA of Sect. 3.5.2: a state ``q[x,y]`` per cell (goal included) and ``q0``.

    ``q0`` has a lambda move to every non-goal cell; a non-goal cell ``(x, y)`` reads its own
    symbol ``S(x, y)`` and moves to each of its 8-neighbours, and to itself if it is a bounding
    cell (the move off the grid). The goal has no transition. ``grid[y, x]`` is the symbol
    index, -1 at the goal.
    """
    alpha = _check_alphabet(alphabet)
    g = _check_grid(grid, alpha)
    h, w = g.shape

    def name(x, y):
        return f"q[{x},{y}]"

    states = ["q0"] + [name(x, y) for y in range(h) for x in range(w)]
    trans: dict = {}
    eps = set()
    for y in range(h):
        for x in range(w):
            s = int(g[y, x])
            if s == GOAL:
                continue
            eps.add(name(x, y))
            nxt = {name(x + dx, y + dy) for dy in (-1, 0, 1) for dx in (-1, 0, 1)
                   if (dx or dy) and 0 <= x + dx < w and 0 <= y + dy < h}
            if x in (0, w - 1) or y in (0, h - 1):
                nxt.add(name(x, y))
            trans[name(x, y)] = {s: frozenset(nxt)}
    return NFAutomaton(tuple(states), alpha, trans, "q0", frozenset(eps))


def topology_fsa(grid, alphabet) -> NFAutomaton:
    """The topology-FSA of Sect. 3.5.2: a state ``q[r]`` per region (``q[goal]`` for ``r_f``).

    ``q0`` has a lambda move to every non-goal region; a non-goal region ``r`` reads its symbol
    ``S(r)`` and goes to itself or to any adjacent region (the goal too). Region ids are those of
    :func:`regions`.
    """
    alpha = _check_alphabet(alphabet)
    g = _check_grid(grid, alpha)
    lab = regions(g)
    sym = region_symbols(g)
    adj = _adjacency(lab)
    goal = int(lab.max())

    def name(r):
        return "q[goal]" if r == goal else f"q[r{r}]"

    states = ["q0"] + [name(r) for r in range(goal + 1)]
    trans = {}
    for r in range(goal):
        nxt = [name(r)] + [name(int(t)) for t in np.flatnonzero(adj[r])]
        trans[name(r)] = {int(sym[r]): frozenset(nxt)}
    eps = frozenset(name(r) for r in range(goal))
    return NFAutomaton(tuple(states), alpha, trans, "q0", eps)


# ---------------------------------------------------------------------- language inclusion
def is_sublanguage(a: Automaton | NFAutomaton, b: Automaton | NFAutomaton) -> bool:
    """True if ``L(a) <= L(b)`` (product construction, automata-lib's ``DFA.issubset``).

    Used to check ``L(cell-FSA) <= L(topology-FSA)``; NFAs are determinised first.
    """
    dfas = []
    for name, x in (("a", a), ("b", b)):
        if isinstance(x, NFAutomaton):
            x = x.determinize()
        if not isinstance(x, Automaton):
            raise ValueError(f"{name} must be an Automaton or NFAutomaton, got "
                             f"{type(x).__name__}")
        dfas.append(x)
    if dfas[0].alphabet != dfas[1].alphabet:
        raise ValueError(f"alphabets differ: {dfas[0].alphabet} vs {dfas[1].alphabet}")
    return dfas[0].to_dfa().issubset(dfas[1].to_dfa())


# ---------------------------------------------------------------------- for the learner
def transition_table_for_learning(a: Automaton, n_actions: int) -> tuple[np.ndarray, int]:
    """A complete next-state table for a tabular learner that reads (previous action, symbol).

    The learner's input at each step is ``prev_action * n_symbols + symbol``, with
    ``prev_action`` in ``0..n_actions`` (``n_actions``: no previous action, the first step).
    The automaton reads only the symbol, so every action gives the same column block.

    Re-synchronisation: where ``delta[q, s]`` is missing (a string the automaton deems
    impossible, e.g. from an imperfect extracted FSA) the table goes to ``delta[initial, s]``,
    as if the walk had started at this symbol; if that is missing too it goes to the extra
    *unknown* state ``n_states``, whose row re-synchronises in the same way.

    Returns
    -------
    table : ndarray of int32, shape (n_states + 1, (n_actions + 1) * n_symbols)
        No -1 entries.
    initial : int
        The state before the first reading (``a.initial``).
    """
    if not isinstance(a, Automaton):
        raise ValueError(f"a must be an Automaton, got {type(a).__name__}")
    if not isinstance(n_actions, Integral) or isinstance(n_actions, bool) or n_actions < 1:
        raise ValueError(f"n_actions must be a positive integer, got {n_actions!r}")
    unknown = a.n_states
    resync = np.where(a.delta[a.initial] >= 0, a.delta[a.initial], unknown)
    step = np.vstack([np.where(a.delta >= 0, a.delta, resync[None, :]), resync[None, :]])
    table = np.tile(step, (1, int(n_actions) + 1)).astype(np.int32)
    return table, a.initial
