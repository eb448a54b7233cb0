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
>>> from replica.learning.automata import topology_fsa, minimize
>>> grid = np.array([[0, 0, 1], [0, -1, 1], [2, 2, 1]])
>>> nfa = topology_fsa(grid, ("A", "B", "C"))
>>> dfa = nfa.minimize()
>>> dfa.accepts("AAB"), dfa.accepts("AC")
(True, True)
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping
from dataclasses import dataclass
from numbers import Integral

import numpy as np
from scipy import ndimage

from replica.learning._dfa import (
    GOAL,
    Automaton,
    _bfs,
    _check_alphabet,
    _check_grid,
    _natural_key,
    _set_name,
    _symbol_index,
    _symbols,
    minimize,
)

__all__ = ["Automaton", "NFAutomaton", "minimize", "cell_fsa", "topology_fsa", "regions",
           "region_adjacency", "region_symbols", "from_transitions", "is_sublanguage",
           "transition_table_for_learning", "GOAL"]

#: 8-connectivity of the grid's regions (Eq. 3.22)
_EIGHT = np.ones((3, 3), dtype=int)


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
    (:func:`replica.learning.elman.partition_transitions`) comes in: states are partition cells, the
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
    :meth:`replica.tasks.gridworld.SensorMapping.regions` does); the goal is the last region,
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
