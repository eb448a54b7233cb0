"""Tests of replica.learning.automata: the cell- and topology-FSAs of thesis Sect. 3.5.2,
determinisation, minimisation, extracted FSAs and the learner's re-synchronising table."""

import json
from collections import deque
from pathlib import Path

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from automata.fa.dfa import DFA  # noqa: E402
from automata.fa.nfa import NFA  # noqa: E402

from replica.learning.automata import (  # noqa: E402
    Automaton,
    NFAutomaton,
    cell_fsa,
    from_transitions,
    is_sublanguage,
    minimize,
    region_adjacency,
    region_symbols,
    regions,
    topology_fsa,
    transition_table_for_learning,
)

G = -1
# Four regions of distinct symbols around the goal: A (left), B (right), C (top), D (bottom).
# A-B and C-D do not touch; every region touches the goal.
GRID_DISTINCT = np.array([[0, 0, 2, 1, 1],
                          [0, 0, 2, 1, 1],
                          [0, 0, G, 1, 1],
                          [0, 0, 3, 1, 1],
                          [0, 0, 3, 1, 1]])
ABCD = ("A", "B", "C", "D")
# A cross of B (8-connected through the diagonals next to the goal) and four 2x2 corners
# A, C, D, E; every corner touches B and the goal, no two corners touch.
GRID_HUB = np.array([[0, 0, 1, 2, 2],
                     [0, 0, 1, 2, 2],
                     [1, 1, G, 1, 1],
                     [3, 3, 1, 4, 4],
                     [3, 3, 1, 4, 4]])
ABCDE = ("A", "B", "C", "D", "E")
# All A but an interior single-cell B: the cell-FSA cannot read "BB", the topology-FSA can.
GRID_LONE = np.zeros((5, 5), dtype=int)
GRID_LONE[1, 1] = 1
GRID_LONE[3, 3] = G
AB = ("A", "B")

MOVES = [(dx, dy) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dx or dy]


def random_walk(grid, rng, max_len=30):
    """Sensor readings of a random walk (8 moves, off the grid = stay), ending at the goal."""
    h, w = grid.shape
    free = np.argwhere(grid != G)
    y, x = free[rng.integers(len(free))]
    out = []
    for _ in range(max_len):
        out.append(int(grid[y, x]))
        dx, dy = MOVES[rng.integers(8)]
        if 0 <= x + dx < w and 0 <= y + dy < h:
            x, y = x + dx, y + dy
        if grid[y, x] == G:
            break
    return out


def product_subset(a: Automaton, b: Automaton) -> bool:
    """L(a) <= L(b) by hand: in every reachable state pair, b reads whatever a reads."""
    seen = {(a.initial, b.initial)}
    queue = deque(seen)
    while queue:
        p, q = queue.popleft()
        for k in range(a.n_symbols):
            if a.delta[p, k] < 0:
                continue
            if b.delta[q, k] < 0:
                return False
            nxt = (int(a.delta[p, k]), int(b.delta[q, k]))
            if nxt not in seen:
                seen.add(nxt)
                queue.append(nxt)
    return True


# ---------------------------------------------------------------------- hand examples
def test_textbook_nfa_ending_in_ab_in_automata_lib():
    # The library itself, with the textbook final state: 3 states, and the DFA is complete.
    nfa = NFA(states={0, 1, 2}, input_symbols={"a", "b"},
              transitions={0: {"a": {0, 1}, "b": {0}}, 1: {"b": {2}}, 2: {}},
              initial_state=0, final_states={2})
    dfa = DFA.from_nfa(nfa)
    assert len(dfa.states) == 3 and not dfa.allow_partial
    assert dfa.accepts_input("abab") and not dfa.accepts_input("aba")


def test_textbook_nfa_with_every_state_accepting_reads_every_string():
    # Our convention (all states accepting, prefix-closed languages): the same NFA reads any
    # string, because state 0 reads both symbols; its minimal DFA has one state and 2 loops.
    nfa = from_transitions(0, [(0, 0, 0), (0, 0, 1), (0, 1, 0), (1, 1, 2)], ("a", "b"))
    assert nfa.n_states == 3 and nfa.n_transitions == 4
    d = nfa.determinize()
    assert (d.n_states, d.n_transitions) == (3, 6)
    m = nfa.minimize()
    assert (m.n_states, m.n_transitions) == (1, 2)
    assert m.accepts("") and m.accepts("abbab")


def test_no_bb_nfa_determinize_and_minimize_by_hand():
    # 1 -a-> {1, 2}, 1 -b-> 3, 2 -a-> 2, 2 -b-> 3, 3 -a-> 1: the strings without "bb".
    # Subsets {1}, {1,2}, {3}: 3 states, 5 transitions; {1} and {1,2} read the same strings, so
    # the minimal partial DFA has 2 states and 3 transitions (3 states when completed).
    nfa = from_transitions(1, [(1, 0, 1), (1, 0, 2), (1, 1, 3), (2, 0, 2), (2, 1, 3), (3, 0, 1)],
                           ("a", "b"))
    d = nfa.determinize()
    assert (d.n_states, d.n_transitions) == (3, 5)
    assert set(d.members) == {frozenset({1}), frozenset({1, 2}), frozenset({3})}
    assert d.state_names[d.initial] == "{1}"
    m = minimize(d)
    assert (m.n_states, m.n_transitions) == (2, 3)
    np.testing.assert_array_equal(m.delta, [[0, 1], [0, -1]])
    assert not m.is_complete
    assert len(m.to_dfa().to_complete().states) == 3
    for s in ["", "a", "ab", "abab", "baaba", "aaa"]:
        assert m.accepts(s) and d.accepts(s) and nfa.accepts(s)
    for s in ["bb", "abba", "aabb"]:
        assert not m.accepts(s) and not d.accepts(s) and not nfa.accepts(s)
    assert m.current_symbol_consistent()
    assert m.equivalent(d)
    assert minimize(m) == m


def test_lambda_closure_of_the_initial_state():
    # q0 -lambda-> {x, y}; x -a-> x; y -b-> y: after "a" only x survives.
    nfa = NFAutomaton(("q0", "x", "y"), ("a", "b"), {"x": {0: {"x"}}, "y": {1: {"y"}}}, "q0",
                      frozenset({"x", "y"}))
    assert (nfa.n_states, nfa.n_transitions) == (3, 2)
    d = nfa.determinize()
    assert d.state_names == ("q0", "{x}", "{y}")
    assert d.members[0] == frozenset({"q0", "x", "y"})
    np.testing.assert_array_equal(d.delta, [[1, 2], [1, -1], [-1, 2]])
    assert d.accepts([]) and d.accepts("aaa") and not d.accepts("ab")
    assert nfa.minimize() == minimize(d)


def test_extracted_fsa_with_tuple_states():
    # Partition cells (i, j) as an Elman extraction gives them; (3, 3) is re-entered.
    triples = {((3, 3), 0, (1, 4)), ((3, 3), 0, (2, 4)), ((1, 4), 1, (3, 3)),
               ((2, 4), 1, (3, 3)), ((2, 4), 0, (2, 4))}
    nfa = from_transitions((3, 3), triples, ("A", "B"))
    assert nfa.states[0] == (3, 3) and nfa.n_states == 3 and nfa.n_transitions == 5
    assert not nfa.epsilon
    d = nfa.determinize()
    # {(3,3)} -A-> {(1,4),(2,4)} -A-> {(2,4)} -A-> itself; both read B back to {(3,3)}.
    assert (d.n_states, d.n_transitions) == (3, 5)
    m = minimize(d)
    # {(1,4),(2,4)} and {(2,4)} read the same strings: 2 states, 3 transitions.
    assert (m.n_states, m.n_transitions) == (2, 3)
    assert m.state_names == ("{(3, 3)}", "{(1, 4),(2, 4)}")
    assert m.accepts("ABAAB") and not m.accepts("BA")
    assert is_sublanguage(m, nfa) and is_sublanguage(nfa, m)


def test_current_symbol_consistency():
    a = Automaton(2, ("A", "B"), np.array([[1, 1], [1, -1]]), 0, ("s", "t"))
    assert not a.current_symbol_consistent()       # t is entered on A and on B
    b = Automaton(3, ("A", "B"), np.array([[1, 2], [1, 2], [-1, 2]]))
    assert b.current_symbol_consistent()
    assert b.state_names == ("0", "1", "2")


# ---------------------------------------------------------------------- regions
def test_regions_use_eight_connectivity_and_the_goal_is_last():
    grid = np.array([[0, 1, 1],
                     [1, 0, 1],
                     [1, 1, G]])
    lab = regions(grid)
    # 0s touch diagonally, and so do the two arms of 1s: 2 regions (4 with 4-connectivity).
    assert lab.max() == 2 and lab[2, 2] == 2
    assert lab[0, 0] == lab[1, 1] == 0 and len(np.unique(lab[grid == 1])) == 1
    np.testing.assert_array_equal(region_symbols(grid), [0, 1, -1])
    adj = region_adjacency(grid)
    np.testing.assert_array_equal(adj, [[0, 1, 1], [1, 0, 1], [1, 1, 0]])


def test_region_counts_and_adjacency_of_the_designed_grids():
    assert regions(GRID_DISTINCT).max() == 4          # A, B, C, D; the goal is region 4
    adj = region_adjacency(GRID_DISTINCT)
    assert adj.shape == (5, 5) and np.array_equal(adj, adj.T) and not adj.diagonal().any()
    assert not adj[0, 1] and not adj[2, 3]            # A-B and C-D do not touch
    assert adj[0, 2] and adj[0, 3] and adj[1, 2] and adj[1, 3] and adj[:4, 4].all()
    lab = regions(GRID_HUB)
    assert lab.max() == 5                             # the B cross is one region
    assert len(np.unique(lab[GRID_HUB == 1])) == 1
    assert regions(GRID_LONE).max() == 2


def _thesis_mappings():
    path = Path(__file__).resolve().parents[1] / "data" / "gridworld_mappings.json"
    if not path.exists():
        pytest.skip("data/gridworld_mappings.json not present")
    spec = json.loads(path.read_text())
    out = {}
    for name, m in spec["mappings"].items():
        alpha = tuple(m["alphabet"])
        grid = np.array([[G if c == "*" else alpha.index(c) for c in row] for row in m["rows"]])
        out[name] = grid, alpha
    return out, spec


def test_designed_thesis_mappings_have_10_and_8_regions():
    maps, spec = _thesis_mappings()
    assert regions(maps["mapping1"][0]).max() == 10
    assert regions(maps["mapping2"][0]).max() == 8
    grid, alpha = maps["mapping1"]
    walk = spec["example_walk"]["readings"]                       # Fig. 3.6
    assert topology_fsa(grid, alpha).minimize().accepts(walk)
    assert cell_fsa(grid, alpha).minimize().accepts(walk)
    for grid, alpha in maps.values():
        assert is_sublanguage(cell_fsa(grid, alpha), topology_fsa(grid, alpha))


# ---------------------------------------------------------------------- grid FSAs
def test_cell_fsa_structure_on_a_3x3_grid():
    grid = np.array([[0, 1, 0], [1, G, 1], [0, 1, 0]])
    nfa = cell_fsa(grid, AB)
    # 9 cells + q0; 8 non-goal cells, all bounding: a corner has 3 neighbours + itself, an edge
    # cell 5 + itself: 4 * 4 + 4 * 6 = 40 triples; the goal has none.
    assert nfa.n_states == 10 and nfa.n_transitions == 40 and len(nfa.epsilon) == 8
    assert nfa.transitions["q[1,1]"] == {}
    assert nfa.transitions["q[0,0]"] == {0: frozenset({"q[0,0]", "q[1,0]", "q[0,1]", "q[1,1]"})}
    # a 5x5 grid: 4 corners * 4 + 12 edge cells * 6 + 8 inner non-goal cells * 8
    assert cell_fsa(GRID_HUB, ABCDE).n_transitions == 16 + 72 + 64


def test_topology_fsa_counts_without_reduction():
    nfa = topology_fsa(GRID_DISTINCT, ABCD)
    # q0 + A, B, C, D, goal; each region reads its symbol into itself, its 2 side neighbours
    # and the goal: 4 * 4 triples.
    assert (nfa.n_states, nfa.n_transitions, len(nfa.epsilon)) == (6, 16, 4)
    d = nfa.determinize()
    # q0 -> X_s = N[s] for s = A..D (4 moves); each X_s reads s and its 2 neighbours' symbols.
    assert (d.n_states, d.n_transitions) == (5, 16)
    m = minimize(d)
    assert (m.n_states, m.n_transitions) == (5, 16)
    assert m.current_symbol_consistent()
    assert m.state_names[0] == "q0"
    assert "{q[goal],q[r0],q[r2],q[r3]}" in m.state_names      # N[A] = {A, C, D, goal}


def test_topology_fsa_counts_with_reduction():
    nfa = topology_fsa(GRID_HUB, ABCDE)
    # q0 + 5 regions + goal; corners: self, B, goal (4 * 3); B: self, 4 corners, goal (6).
    assert (nfa.n_states, nfa.n_transitions, len(nfa.epsilon)) == (7, 18, 5)
    d = nfa.determinize()
    # q0; Y = N[B] = everything; X_s = {s, B, goal} for the corners: q0 and Y read 5 symbols
    # each, every X_s 2 (its own and B).
    assert (d.n_states, d.n_transitions) == (6, 18)
    # q0 and Y read the same strings: they merge, 5 states and 5 + 4 * 2 = 13 transitions.
    m = minimize(d)
    assert (m.n_states, m.n_transitions) == (5, 13)
    np.testing.assert_array_equal(m.delta, [[1, 0, 2, 3, 4],
                                            [1, 0, -1, -1, -1],
                                            [-1, 0, 2, -1, -1],
                                            [-1, 0, -1, 3, -1],
                                            [-1, 0, -1, -1, 4]])
    assert m.state_names[0] == "q0" and "q0" in m.members[0]
    assert m.current_symbol_consistent()
    assert nfa.minimize() == m
    assert m.equivalent(d)


@pytest.mark.parametrize("grid,alpha", [(GRID_DISTINCT, ABCD), (GRID_HUB, ABCDE),
                                        (GRID_LONE, AB)])
def test_random_walks_are_read_by_both_fsas(grid, alpha):
    rng = np.random.default_rng(0)
    cell_nfa, topo_nfa = cell_fsa(grid, alpha), topology_fsa(grid, alpha)
    cell, topo = cell_nfa.minimize(), topo_nfa.minimize()
    cell_d = cell_nfa.determinize()
    for _ in range(300):
        w = random_walk(grid, rng)
        assert cell.accepts(w) and topo.accepts(w) and cell_d.accepts(w)
        assert cell_nfa.accepts(w) and topo_nfa.accepts(w)
        cell.run(w)
    # random strings: whatever the cell-FSA reads, the topology-FSA reads
    for _ in range(300):
        w = rng.integers(len(alpha), size=rng.integers(1, 8)).tolist()
        assert cell.accepts(w) == cell_nfa.accepts(w)
        assert topo.accepts(w) == topo_nfa.accepts(w)
        if cell.accepts(w):
            assert topo.accepts(w)
    assert is_sublanguage(cell, topo) and product_subset(cell, topo)
    assert is_sublanguage(cell_nfa, topo_nfa)


def test_topology_language_is_strictly_larger_on_a_lone_interior_cell():
    cell, topo = cell_fsa(GRID_LONE, AB).minimize(), topology_fsa(GRID_LONE, AB).minimize()
    assert topo.accepts("BB") and not cell.accepts("BB")
    assert not is_sublanguage(topo, cell) and not product_subset(topo, cell)
    assert not topo.equivalent(cell)
    assert (cell.n_states, cell.n_transitions, topo.n_states, topo.n_transitions) == (2, 3, 1, 2)


def test_impossible_symbol_change_is_rejected():
    cell, topo = cell_fsa(GRID_DISTINCT, ABCD).minimize(), topology_fsa(GRID_DISTINCT,
                                                                       ABCD).minimize()
    for s in ["AB", "CD", "AACCD", "DDC", "ACCDA"]:
        assert not cell.accepts(s) and not topo.accepts(s)
    for s in ["", "A", "ACB", "DBBC"]:
        assert cell.accepts(s) and topo.accepts(s)
    with pytest.raises(ValueError, match="no transition .* symbol 'B' at position 1"):
        topo.run("AB")
    assert topo.run("A") == topo.run([0]) == topo.run(np.array([0]))


# ---------------------------------------------------------------------- learner's table
@pytest.mark.parametrize("grid,alpha", [(GRID_DISTINCT, ABCD), (GRID_HUB, ABCDE)])
def test_resynchronising_table(grid, alpha):
    a = topology_fsa(grid, alpha).minimize()
    n_actions, k = 8, len(alpha)
    table, start = transition_table_for_learning(a, n_actions)
    assert start == a.initial
    assert table.shape == (a.n_states + 1, (n_actions + 1) * k) and table.dtype == np.int32
    assert table.min() >= 0 and table.max() <= a.n_states
    for prev in range(n_actions + 1):
        block = table[:, prev * k:(prev + 1) * k]
        np.testing.assert_array_equal(block, table[:, :k])            # the action is ignored
        defined = a.delta >= 0
        np.testing.assert_array_equal(block[:-1][defined], a.delta[defined])
        q, s = np.nonzero(~defined)
        np.testing.assert_array_equal(block[q, s], a.delta[a.initial, s])   # re-synchronise
        np.testing.assert_array_equal(block[-1], a.delta[a.initial])


def test_resynchronising_table_unknown_state():
    # initial reads only A; B from anywhere falls into the unknown state 2, which stays there
    # on B and re-synchronises on A.
    a = Automaton(2, ("A", "B"), np.array([[1, -1], [1, -1]]))
    table, start = transition_table_for_learning(a, 2)
    np.testing.assert_array_equal(table[:, :2], [[1, 2], [1, 2], [1, 2]])
    assert table.shape == (3, 6) and start == 0


# ---------------------------------------------------------------------- output
def test_to_dot_lists_states_and_grouped_labels():
    a = Automaton(3, ("A", "B", "C"), np.array([[1, 1, 2], [-1, -1, 1], [0, -1, -1]]), 0,
                  ("q0", 'x"y', "z"))
    dot = a.to_dot()
    assert dot.startswith('digraph "FSA" {') and dot.rstrip().endswith("}")
    for q, name in enumerate(a.state_names):
        assert f'  {q} [label="{name.replace(chr(34), chr(92) + chr(34))}"];' in dot
    assert '0 -> 1 [label="A,B"];' in dot and '0 -> 2 [label="C"];' in dot
    assert '1 -> 1 [label="C"];' in dot and '2 -> 0 [label="A"];' in dot
    assert "__start -> 0;" in dot
    assert dot.count("->") == 1 + 4


def test_to_dot_of_a_minimised_topology_fsa():
    m = topology_fsa(GRID_HUB, ABCDE).minimize()
    dot = m.to_dot()
    for name in m.state_names:
        assert f'[label="{name}"]' in dot
    for (q, t), ks in m.edges().items():
        assert f'{q} -> {t} [label="{m.edge_label(ks)}"];' in dot


@pytest.mark.parametrize("layout", ["circular", "shell", "spring"])
def test_draw_runs_on_agg(layout):
    m = topology_fsa(GRID_HUB, ABCDE).minimize()
    fig, ax = plt.subplots()
    try:
        out = m.draw(ax, layout=layout, node_labels="names")
        assert out is ax
        texts = {t.get_text() for t in ax.texts}
        assert {"A", "B", "E"} <= texts and "q0" in texts
        fig.canvas.draw()
        single = Automaton(1, ("A",), np.array([[0]]))
        assert single.draw() is not None
    finally:
        plt.close("all")
    with pytest.raises(ValueError, match="layout"):
        m.draw(layout="grid")


def test_draw_shell_keeps_labels_clear_of_the_states():
    """Fig. 3.8: every state and transition label is drawn, no transition label lies on a
    state's disc or on another label, and the state labels are drawn above the arcs."""
    from replica.tasks import gridworld

    mapping = gridworld.load_mappings()["mapping1"]
    m = topology_fsa(mapping.grid, mapping.alphabet).minimize()
    fig, ax = plt.subplots(figsize=(7, 7))
    try:
        m.draw(ax, layout="shell")
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        texts = [t for t in ax.texts if t.get_text()]
        states = [t for t in texts if t.get_text().isdigit()]
        arcs = [t for t in texts if not t.get_text().isdigit()]
        assert sorted(int(t.get_text()) for t in states) == list(range(m.n_states))
        assert sorted(t.get_text() for t in arcs) == sorted(
            m.edge_label(ks) for ks in m.edges().values())
        centres = ax.transData.transform(ax.collections[0].get_offsets())
        assert np.allclose(centres, [ax.transData.transform(t.get_position()) for t in states])
        radius = 0.5 * np.sqrt(600.0) * fig.dpi / 72
        boxes = [t.get_window_extent(renderer) for t in arcs]
        for b in boxes:
            dx = np.maximum.reduce([b.x0 - centres[:, 0], np.zeros(len(centres)),
                                    centres[:, 0] - b.x1])
            dy = np.maximum.reduce([b.y0 - centres[:, 1], np.zeros(len(centres)),
                                    centres[:, 1] - b.y1])
            assert np.hypot(dx, dy).min() > radius
        assert not any(a.overlaps(b) for i, a in enumerate(boxes) for b in boxes[:i])
        assert min(t.get_zorder() for t in states) > max(t.get_zorder() for t in arcs)
        assert min(t.get_zorder() for t in states) > ax.collections[0].get_zorder()
    finally:
        plt.close(fig)


# ---------------------------------------------------------------------- bad input
def test_bad_grids():
    with pytest.raises(ValueError, match="exactly one goal"):
        topology_fsa(np.zeros((3, 3), dtype=int), AB)
    two = np.zeros((3, 3), dtype=int)
    two[0, 0] = two[2, 2] = G
    with pytest.raises(ValueError, match="exactly one goal"):
        cell_fsa(two, AB)
    with pytest.raises(ValueError, match="2-D"):
        regions(np.array([0, 1, G]))
    with pytest.raises(ValueError, match="2-D"):
        cell_fsa(np.zeros((2, 2, 2), dtype=int), AB)
    with pytest.raises(ValueError, match="integer"):
        topology_fsa(GRID_LONE.astype(float), AB)
    with pytest.raises(ValueError, match="out of range"):
        topology_fsa(GRID_HUB, ABCD)                  # symbol 4 with 4 symbols
    bad = GRID_LONE.copy()
    bad[0, 0] = -3
    with pytest.raises(ValueError, match=">= 0"):
        regions(bad)


def test_bad_alphabets_and_symbols():
    with pytest.raises(ValueError, match="alphabet must not be empty"):
        cell_fsa(GRID_LONE, ())
    with pytest.raises(ValueError, match="repeated"):
        topology_fsa(GRID_LONE, ("A", "A"))
    with pytest.raises(ValueError, match="tuple"):
        topology_fsa(GRID_LONE, "AB")
    with pytest.raises(ValueError, match="non-empty strings"):
        from_transitions(0, [], ("A", ""))
    m = topology_fsa(GRID_LONE, AB).minimize()
    with pytest.raises(ValueError, match="unknown symbol 'Z' at position 1"):
        m.run("AZ")
    with pytest.raises(ValueError, match="unknown symbol"):
        m.accepts(["A", "Q"])
    with pytest.raises(ValueError, match="out of range"):
        m.accepts([0, 7])
    with pytest.raises(ValueError, match="symbol must be"):
        m.accepts([0.5])
    with pytest.raises(ValueError, match="out of range"):
        from_transitions(0, [(0, 2, 1)], AB)
    with pytest.raises(ValueError, match=r"triples\[0\]"):
        from_transitions(0, [(0, 1)], AB)


def test_bad_automata():
    with pytest.raises(ValueError, match="shape"):
        Automaton(2, AB, np.zeros((2, 3), dtype=int))
    with pytest.raises(ValueError, match="integer"):
        Automaton(2, AB, np.zeros((2, 2)))
    with pytest.raises(ValueError, match="-1..1"):
        Automaton(2, AB, np.array([[0, 2], [1, 1]]))
    with pytest.raises(ValueError, match="initial"):
        Automaton(2, AB, np.zeros((2, 2), dtype=int), initial=2)
    with pytest.raises(ValueError, match="state_names"):
        Automaton(2, AB, np.zeros((2, 2), dtype=int), 0, ("a",))
    with pytest.raises(ValueError, match="n_states"):
        Automaton(0, AB, np.zeros((0, 2), dtype=int))
    with pytest.raises(ValueError, match="not states"):
        NFAutomaton(("a",), AB, {"a": {0: {"b"}}}, "a")
    with pytest.raises(ValueError, match="not a state"):
        NFAutomaton(("a",), AB, {"b": {0: {"a"}}}, "a")
    with pytest.raises(ValueError, match="initial state"):
        NFAutomaton(("a",), AB, {}, "z")
    with pytest.raises(ValueError, match="n_actions"):
        transition_table_for_learning(Automaton(1, AB, np.zeros((1, 2), dtype=int)), 0)
    with pytest.raises(ValueError, match="Automaton"):
        minimize("not an automaton")
    a = Automaton(1, AB, np.zeros((1, 2), dtype=int))
    with pytest.raises(ValueError):
        a.delta[0, 0] = 1                             # delta is read-only
