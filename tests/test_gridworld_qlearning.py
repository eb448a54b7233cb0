"""The grid world of Sect. 3.5.1, its designed mappings, and tabular Q-learning (Sect. 3.4)."""

import numpy as np
import pytest

from replica.learning import qlearning as ql
from replica.tasks import grid_learning as gl
from replica.tasks import gridworld as gw

from .conftest import PROJECT


@pytest.fixture(scope="module")
def maps():
    return gw.load_mappings(PROJECT / "data" / "gridworld_mappings.json")


# ---------------------------------------------------------------- the designed mappings
def test_mapping1_matches_the_text(maps):
    m = maps["mapping1"]
    assert m.size == 11 and m.goal == (5, 5) and m.n_cells == 120
    assert m.alphabet == tuple("ABCDEF")
    assert m.n_regions == 10
    counts = np.bincount(m.region_symbols(), minlength=6)
    assert (counts >= 1).all() and (counts > 1).any()  # all six used, some shared
    walk = gw.find_walk(m, "CAABBDEDCFFF")  # Fig. 3.6
    assert walk is not None and walk[-1] == m.goal and len(walk) == 13
    assert "".join(m.alphabet[m.grid[y, x]] for x, y in walk[:-1]) == "CAABBDEDCFFF"
    for (x0, y0), (x1, y1) in zip(walk, walk[1:]):
        assert max(abs(x1 - x0), abs(y1 - y0)) <= 1


def test_mapping2_symbols_lie_on_opposite_regions(maps):
    m = maps["mapping2"]
    assert m.alphabet == tuple("ABCD") and m.n_regions == 8
    lab, sym = m.regions(), m.region_symbols()
    gx, gy = m.goal
    for s in range(4):
        regs = np.flatnonzero(sym == s)
        assert len(regs) == 2
        centres = [np.argwhere(lab == r).mean(0)[::-1] - (gx, gy) for r in regs]  # (dx, dy)
        cos = np.dot(*centres) / np.linalg.norm(centres[0]) / np.linalg.norm(centres[1])
        assert cos < -0.95  # opposite directions from the goal


def test_walk_search_refuses_impossible_readings(maps):
    assert gw.find_walk(maps["mapping1"], "EA") is None  # E and A regions never touch
    with pytest.raises(ValueError, match="unknown symbol"):
        gw.find_walk(maps["mapping1"], "CAZ")
    with pytest.raises(ValueError, match="empty"):
        gw.find_walk(maps["mapping1"], "")


def test_bad_mappings():
    with pytest.raises(ValueError, match="exactly one goal"):
        gw.SensorMapping("x", np.zeros((3, 3), int), ("A",))
    with pytest.raises(ValueError, match="square"):
        gw.SensorMapping("x", np.zeros((3, 4), int), ("A",))
    with pytest.raises(ValueError, match="not in the alphabet"):
        gw.SensorMapping.from_rows("x", ["AB", "*Z"], "AB")


# ---------------------------------------------------------------- moves and references
def test_moves_off_the_grid_stay(maps):
    m = maps["mapping1"]
    assert gw.move(m, 0, 0, 0) == (0, 0)  # north from the top-left corner
    assert gw.move(m, 0, 0, 3) == (1, 1)  # south-east
    assert gw.move(m, 10, 5, 2) == (10, 5)
    with pytest.raises(ValueError, match="action"):
        gw.move(m, 0, 0, 8)


def test_random_walk_reads_the_cells_it_visits(maps):
    m = maps["mapping1"]
    readings, cells = gw.random_walk(m, 30, random_state=3)
    assert len(readings) == len(cells) <= 30
    assert all(m.grid[y, x] == r for (x, y), r in zip(cells, readings))
    a, _ = gw.random_walk(m, 30, random_state=3)
    np.testing.assert_array_equal(a, readings)


def test_optimal_steps_is_the_mean_chebyshev_distance(maps):
    # rings 1..5 around the centre hold 8, 16, 24, 32, 40 cells
    expected = sum(r * 8 * r for r in range(1, 6)) / 120
    assert gw.optimal_steps(maps["mapping1"]) == pytest.approx(expected)


def test_policy_steps_known_values():
    m = gw.SensorMapping.from_rows("corridor", ["AAB", "A*B", "ABB"], "AB")
    steps = gw.policy_steps(m, [2, 6])  # A -> east, B -> west
    # (0,1) east to the goal: 1; (0,0) east to (1,0) then east to (2,0)=B, west back: cycle
    assert steps[1, 0] == 1 and steps[1, 2] == 1 and steps[1, 1] == 0
    assert steps[0, 0] == 100
    policy, mean = gw.best_fixed_policy(m)
    assert mean == pytest.approx(gw.policy_steps(m, policy)[m.grid != -1].mean())
    assert mean <= steps[m.grid != -1].mean()


# ---------------------------------------------------------------- schedules
def test_learning_rate_eq_3_16():
    assert ql.learning_rate(0.5, 300, 0) == pytest.approx(0.5)
    assert ql.learning_rate(0.5, 300, 300) == pytest.approx(0.25)
    assert ql.learning_rate(0.5, 300, 2700) == pytest.approx(0.05)


def test_temperature_schedule_eq_3_18():
    T = ql.temperatures(75, 0.5, 0.992, 1500)
    assert T[0] == 75 and T[1] == pytest.approx(0.5 + 0.992 * 74.5)
    assert T[-1] == pytest.approx(0.5 + 74.5 * 0.992**1499)
    assert np.all(np.diff(T) < 0) and T.min() > 0.5


def test_boltzmann_limits():
    q = np.array([-3.0, -1.0, -2.0, -1.0])
    hot = ql.boltzmann_probabilities(q, 1e6)
    np.testing.assert_allclose(hot, 0.25, atol=1e-5)
    cold = ql.boltzmann_probabilities(q, 1e-3)
    np.testing.assert_allclose(cold, [0, 0.5, 0, 0.5], atol=1e-9)  # ties share
    p = ql.boltzmann_probabilities(q, 1.0)
    assert p.sum() == pytest.approx(1.0) and p[1] > p[2] > p[0]
    with pytest.raises(ValueError, match="temperature"):
        ql.boltzmann_probabilities(q, 0.0)


def test_moving_average():
    np.testing.assert_allclose(ql.moving_average([1, 2, 3, 4], 2), [1, 1.5, 2.5, 3.5])


# ---------------------------------------------------------------- learning
def test_trials_are_seeded(maps):
    m = maps["mapping1"]
    p = ql.QParams(n_trials=200)
    a = gl.run_trials(m, params=p, random_state=1)
    b = gl.run_trials(m, params=p, random_state=1)
    np.testing.assert_array_equal(a.steps, b.steps)
    np.testing.assert_array_equal(a.Q, b.Q)
    assert not np.array_equal(a.steps, gl.run_trials(m, params=p, random_state=2).steps)


def test_visits_and_steps_are_consistent(maps):
    m = maps["mapping2"]
    r = gl.run_trials(m, params=ql.QParams(n_trials=300), random_state=0)
    assert r.visits.sum() == r.steps.sum()
    assert r.steps.min() >= 1 and r.steps.max() <= 100
    assert r.Q.shape == (4, 8) and np.all(r.Q <= 0)


def test_a_markovian_state_learns_the_optimum():
    """With one symbol per cell (a fully observed world) Q-learning finds shortest paths."""
    n = 5
    grid = np.arange(n * n).reshape(n, n)
    grid[2, 2] = -1
    grid[grid > 12] -= 1
    m = gw.SensorMapping("cells", grid, tuple(f"c{i}" for i in range(n * n - 1)))
    r = gl.run_trials(m, params=ql.QParams(n_trials=1500), random_state=0)
    cheb = np.maximum(abs(np.arange(n)[None, :] - 2), abs(np.arange(n)[:, None] - 2))
    np.testing.assert_array_equal(r.greedy, cheb)
    assert r.steps[-100:].mean() < 3.0


def test_table_and_window_checks(maps):
    m = maps["mapping1"]
    with pytest.raises(ValueError, match="columns"):
        gl.run_trials(m, np.zeros((2, 5), np.int32))
    with pytest.raises(ValueError, match="complete"):
        gl.run_trials(m, np.full((2, 54), -1, np.int32))
    with pytest.raises(ValueError, match="either"):
        gl.run_trials(m, np.zeros((2, 54), np.int32), window=1)
    with pytest.raises(ValueError, match="window"):
        gl.run_trials(m, window=-1)
    with pytest.raises(TypeError, match="SensorMapping"):
        gl.run_trials("mapping1")
    with pytest.raises(ValueError, match="beta"):
        ql.QParams(beta=1.5)


def test_window_one_sees_the_last_action(maps):
    """A window of one input distinguishes (previous action, symbol): 9 x 6 + padding."""
    m = maps["mapping1"]
    r = gl.run_trials(m, window=1, params=ql.QParams(n_trials=50), random_state=0)
    assert r.Q.shape == (9 * 6 + 1, 8)
    g = gl.greedy_steps(m, r.Q, window=1)
    np.testing.assert_array_equal(g, r.greedy)


def test_pairing_a_tracker_with_the_current_symbol():
    """(state before the reading, reading): the product table of Eq. 3.13's learner state."""
    # a 2-state automaton over 2 symbols: reading 0 keeps the state, reading 1 toggles it
    after = np.array([[0, 1], [1, 0]])
    n_sym, n_act = 2, 8
    table = np.tile(after, (1, n_act + 1)).astype(np.int32)
    paired, start = gl.with_current_symbol(table, 0, n_sym)
    assert paired.shape == (2 * 2 + 1, (n_act + 1) * n_sym) and start == 4
    # from the start, reading symbol 1 gives (state 0, symbol 1) = 1
    assert paired[start, 1] == 1
    # from (0, 1): the automaton reads 1 -> state 1; then reading 0 gives (1, 0) = 2
    assert paired[1, 0] == 2 and paired[1, n_sym * 3 + 0] == 2  # the action is ignored
    with pytest.raises(ValueError, match="multiple"):
        gl.with_current_symbol(np.zeros((2, 5), np.int32), 0, 2)


def test_no_mapping_is_half_turn_symmetric(maps):
    """Under a half-turn about the goal the two regions of a mapping-2 symbol would read alike
    along mirrored walks; neither design has that symmetry (all symmetries of the square are
    checked in test_gridworld_mappings.py)."""
    for m in maps.values():
        assert not np.array_equal(m.grid, m.grid[::-1, ::-1]), m.name
