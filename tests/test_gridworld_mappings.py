"""Mapping 2 of Fig. 3.7 has the properties Sect. 3.5 states (``data/gridworld_mappings.json``)."""

import json

import numpy as np
import pytest

from replica.learning import automata
from replica.tasks import gridworld as gw
from replica.tasks import gridworld_design as design

from .conftest import PROJECT

#: The layout mapping 2 had before: the eight octants, each symbol on two opposite ones. It is
#: symmetric under a half-turn about the goal; the tests below show what that costs.
OCTANTS = ["DDDAAAAABBB", "DDDDAAABBBB", "DDDDAAABBBB", "CDDDDABBBBC", "CCCDDABBCCC",
           "CCCCC*CCCCC", "CCCBBADDCCC", "CBBBBADDDDC", "BBBBAAADDDD", "BBBBAAADDDD",
           "BBBAAAAADDD"]


@pytest.fixture(scope="module")
def spec():
    return json.loads((PROJECT / "data" / "gridworld_mappings.json").read_text())


@pytest.fixture(scope="module")
def m2():
    return gw.load_mappings(PROJECT / "data" / "gridworld_mappings.json")["mapping2"]


@pytest.fixture(scope="module")
def octants():
    return gw.SensorMapping.from_rows("octants", OCTANTS, "ABCD")


def test_mapping2_has_the_stated_world_and_regions(m2):
    # 120 cells, central goal (Sects. 3.5.1-3.5.2); symbols A to D (the 4-2-4 network);
    # 8 connected regions, each symbol on two of them
    assert m2.size == 11 and m2.goal == (5, 5) and m2.n_cells == 120
    assert m2.alphabet == tuple("ABCD") and m2.n_regions == 8
    np.testing.assert_array_equal(np.bincount(m2.region_symbols(), minlength=4), [2, 2, 2, 2])


def test_each_symbol_lies_on_opposite_sides_of_the_goal(m2):
    """'two different regions which are located in opposite directions with regard to the
    goal': a line through the goal has one region on each side, and the goal-to-centroid
    directions are within 22.5 degrees (half the angle between two actions) of opposite."""
    pairs = design.opposite_pairs(m2)
    assert [p.symbol for p in pairs] == list("ABCD")
    for p in pairs:
        assert p.separable, p
        assert p.angle_deg >= 157.5, p
    # the separating line: every cell of one region and the mirror of every cell of the other
    # lie strictly on the same side of it
    lab = m2.regions()
    gx, gy = m2.goal
    for p in pairs:
        pts = [np.argwhere(lab == r)[:, ::-1] - (gx, gy) for r in p.regions]
        both = np.vstack([pts[0], -pts[1]]).astype(float)
        angles = np.radians(np.arange(0, 360, 0.25))
        normals = np.column_stack([np.cos(angles), np.sin(angles)])
        assert ((both @ normals.T).min(axis=0) > 0).any()


def test_no_symmetry_of_the_square_keeps_the_mapping2_symbols(m2, octants):
    g = m2.grid
    images = [np.rot90(g, k) for k in (1, 2, 3)] + [np.rot90(g, k).T for k in range(4)]
    assert len(images) == 7  # the dihedral group of the square, identity left out
    assert not any(np.array_equal(h, g) for h in images)
    assert design.symmetries(m2) == []
    # the check does see a symmetry where there is one: the octant layout's half-turn
    assert design.symmetries(octants) == ["rotate 180"]


def test_no_fixed_symbol_to_action_policy_does_well(m2, octants):
    """'no optimal action can be learnt by using only the current symbol information': the
    best of the 8^4 fixed policies averages at least 50 steps, half the 100-step cap, what a
    policy scores that serves one region of each symbol (about half the cells) and sends the
    other to the wall, 'the worst choice in the opposite case'."""
    policy, best = gw.best_fixed_policy(m2)
    assert best >= design.MIN_BEST_FIXED_STEPS == 50.0
    steps = gw.policy_steps(m2, policy)[m2.grid != gw.GOAL]
    assert best == pytest.approx(steps.mean())
    assert (steps >= 100).mean() >= 0.5  # half the starts or more never arrive
    # the octants let a policy take the agent round the goal and in from most cells
    assert gw.best_fixed_policy(octants)[1] < 50


def test_topology_fsa_of_mapping2_tells_the_two_regions_of_a_symbol_apart(m2, octants):
    """The readings so far locate the agent (Sect. 3.5.1: the missing information 'can only be
    acquired by the analysis of past observations'): for every region some state of the
    minimized topology FSA may be in it and not in the other region of its symbol. Under the
    octants' half-turn no state ever separates them and the automaton is nearly trivial."""
    small = automata.topology_fsa(m2.grid, m2.alphabet).minimize()
    trivial = automata.topology_fsa(octants.grid, octants.alphabet).minimize()
    assert trivial.n_states == 3
    assert small.n_states > trivial.n_states
    assert design.separated_regions(m2).all()
    assert not design.separated_regions(octants).any()


def test_mapping2_is_regenerated_by_its_construction(m2, spec):
    c = spec["mappings"]["mapping2"]["construction"]
    rebuilt = design.voronoi_mapping("mapping2", design.opposite_sites(c["angles_deg"],
                                                                        c["radii"]))
    assert rebuilt.rows() == spec["mappings"]["mapping2"]["rows"] == m2.rows()
    ok, best = design.admissible(rebuilt)
    assert ok and best == pytest.approx(gw.best_fixed_policy(m2)[1])
    # the seeded search finds it again: it is the best of all 20000 candidates, so of the
    # first ones up to its index too
    found = design.design_mapping2(n_candidates=c["candidate"] + 1, seed=0)
    assert found["candidate"] == c["candidate"]
    assert found["mapping"].rows() == m2.rows()
    assert found["angles_deg"] == c["angles_deg"] and found["radii"] == c["radii"]


def test_mapping1_is_not_a_two_region_per_symbol_layout():
    m1 = gw.load_mappings(PROJECT / "data" / "gridworld_mappings.json")["mapping1"]
    with pytest.raises(ValueError, match="symbol E labels 1 regions"):
        design.opposite_pairs(m1)
    assert design.admissible(m1)[0] is False


def test_voronoi_mapping_checks_its_arguments():
    with pytest.raises(ValueError, match="odd"):
        design.voronoi_mapping("x", [(0, 1.0, 0.0)], size=10)
    with pytest.raises(ValueError, match="shape"):
        design.voronoi_mapping("x", [(0, 1.0)])
    m = design.voronoi_mapping("x", design.opposite_sites([0], [[2.0, 2.0]]), size=5,
                               alphabet="A")
    assert m.rows()[2] == "AA*AA" and m.n_regions == 1
