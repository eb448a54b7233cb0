"""The deterministic automaton of :mod:`replica.learning.automata` and its minimisation (the
helpers that check alphabets, grids and symbol sequences are shared by both modules)."""

from __future__ import annotations

import re
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from numbers import Integral

import numpy as np

__all__ = ["Automaton", "minimize", "GOAL"]

#: Grid value of the goal cell.
GOAL = -1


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
