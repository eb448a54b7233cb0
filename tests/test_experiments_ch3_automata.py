"""The chapter 3 second-half experiment functions and their qualitative claims."""

import numpy as np
import pytest

from replica.experiments import ch3_automata as ch35
from replica.tasks import gridworld
from replica.tasks.grid_learning import TrialResult

from .conftest import PROJECT


@pytest.fixture(scope="module")
def maps():
    return gridworld.load_mappings(PROJECT / "data" / "gridworld_mappings.json")


def _runs(levels, n=1500):
    """Fake runs whose steps fall linearly from 75 to each final level."""
    out = []
    for lv in levels:
        steps = np.r_[np.linspace(75, lv, n // 2), np.full(n - n // 2, lv)].round()
        out.append(TrialResult(steps.astype(int), np.zeros((1, 8)), np.zeros((1, 8), int),
                               np.zeros((11, 11), int)))
    return out


def _curves(sym1, topo1, elman1, sym2, topo2, elman2, q4, q5, q6):
    return {("mapping1", "symbol"): _runs([sym1] * 3),
            ("mapping1", "topology"): _runs([topo1] * 3),
            ("mapping1", "elman"): _runs(elman1), ("mapping2", "symbol"): _runs([sym2] * 3),
            ("mapping2", "topology"): _runs([topo2] * 3),
            ("mapping2", "elman"): _runs([elman2] * 3),
            ("mapping2", "q4"): q4, ("mapping2", "q5"): q5, ("mapping2", "q6"): q6}


def test_order_claims_on_a_thesis_like_outcome():
    slow = [TrialResult(np.r_[np.linspace(75, 12, 1400), np.full(100, 12)].round().astype(int),
                        np.zeros((1, 8)), np.zeros((1, 8), int), np.zeros((11, 11), int))] * 3
    curves = _curves(40, 10, [14, 15, 16], 74, 10, 15, _runs([30] * 3), _runs([12] * 3), slow)
    out = ch35.order_claims(curves, {"mapping1": 75.0, "mapping2": 75.0})
    assert {k: v[0] for k, v in out.items()} == {
        "c3.5-order-symbol-map2-flat": True, "c3.5-order-symbol-map1-partial": True,
        "c3.5-order-topology-better": True, "c3.5-order-elman-map2": True,
        "c3.5-order-elman-map1": True,  # ends within 10 steps of topology, falls more slowly
        "c3.5-order-intervals": True}


def test_order_claims_fail_when_mapping2_is_learnable():
    curves = _curves(40, 10, [14, 15, 60], 50, 45, 40, _runs([30] * 3), _runs([12] * 3),
                     _runs([12] * 3))
    out = ch35.order_claims(curves, {"mapping1": 75.0, "mapping2": 75.0})
    assert out["c3.5-order-symbol-map2-flat"][0] is False
    assert out["c3.5-order-topology-better"][0] is False
    assert out["c3.5-order-elman-map1"][0] is False  # one run ends at 60
    assert "current symbol 50.0" in out["c3.5-order-symbol-map2-flat"][1]


def test_fig_3_6_walk_and_topology_automata(maps):
    walk = ch35.figure_3_6_walk(maps)
    assert walk["cells"][-1] == maps["mapping1"].goal
    topo = ch35.topology_automata(maps)
    for name, m in maps.items():
        t = topo[name]
        assert t["min"].n_states <= t["dfa"].n_states
        for _ in range(20):
            seq, _ = gridworld.random_walk(m, 40, np.random.default_rng(_))
            assert t["min"].accepts(list(seq))


def test_smoke_extraction_and_learning_are_seeded(maps):
    m = maps["mapping2"]
    net, train, valid = ch35.train_elman(m, "smoke", 0)
    a = ch35.extract_fsa(m, net, 5, "smoke", 0)
    b = ch35.extract_fsa(m, net, 5, "smoke", 0)
    assert a.minimal == b.minimal and 0 <= a.acceptance <= 1
    runs = ch35.learning_curves(m, a.minimal, "smoke", 0)
    again = ch35.learning_curves(m, a.minimal, "smoke", 0)
    np.testing.assert_array_equal(runs[0].steps, again[0].steps)
    with pytest.raises(ValueError, match="condition"):
        ch35.tracker(m, "last symbol")


def test_boltzmann_figure_rows_sum_to_one():
    b = ch35.figure_3_5()
    np.testing.assert_allclose(b.groupby("temperature").probability.sum(), 1.0)
