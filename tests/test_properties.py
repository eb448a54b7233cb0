"""Property-based tests (Hypothesis): invariants that must hold for any valid input."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from replica.agent import QLearner
from replica.learning.qlearning import boltzmann_probabilities
from replica.learning.som import SOM
from replica.learning.sompak import read_dat, vcal_hitlists, vcal_labels, write_dat

FAST = settings(max_examples=60, deadline=None)
finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
label = st.text(alphabet="abcdefghijklmnopqrstuvwxyz0123456789_-", min_size=1, max_size=6)


@FAST
@given(arrays(np.float64, st.tuples(st.integers(1, 8), st.integers(1, 4)), elements=finite),
       st.data())
def test_sompak_data_files_round_trip(tmp_path_factory, X, data):
    labels = data.draw(st.lists(st.one_of(st.none(), label), min_size=len(X),
                                max_size=len(X)))
    path = tmp_path_factory.mktemp("dat") / "x.dat"
    write_dat(path, X, labels=labels)
    back, back_labels = read_dat(path, numeric_labels=True)
    np.testing.assert_allclose(back, X, rtol=1e-5, atol=1e-300)
    if all(lab is None for lab in labels):
        assert back_labels is None
    else:
        assert back_labels == labels


@FAST
@given(st.integers(0, 3), st.integers(0, 2), st.floats(-5, 5), st.booleans(),
       st.integers(0, 3), arrays(np.float64, (4, 3), elements=st.floats(-10, 0)))
def test_q_update_moves_one_entry_towards_its_target(s, a, r, terminal, s2, Q):
    q = QLearner(4, 3)
    q.Q_[:] = Q
    before = q.Q_.copy()
    target = r if terminal else r + q.gamma * before[s2].max()
    new = q.update(s, a, r, None if terminal else s2, terminal)
    lo, hi = sorted((before[s, a], target))
    assert lo - 1e-12 <= new <= hi + 1e-12
    changed = np.argwhere(q.Q_ != before)
    assert len(changed) <= 1 and (len(changed) == 0 or tuple(changed[0]) == (s, a))
    assert q.N_[s, a] == 1 and q.N_.sum() == 1


@FAST
@given(arrays(np.float64, st.integers(1, 10), elements=st.floats(-50, 50)),
       st.floats(0.01, 100), st.floats(-100, 100))
def test_boltzmann_is_a_distribution_ordered_like_q(q, temperature, shift):
    p = boltzmann_probabilities(q, temperature)
    assert np.all(p >= 0) and abs(p.sum() - 1) < 1e-12
    np.testing.assert_allclose(boltzmann_probabilities(q + shift, temperature), p, atol=1e-12)
    order = np.argsort(q, kind="stable")
    assert np.all(np.diff(p[order]) >= -1e-15)  # a larger Q never has a smaller probability


@FAST
@given(st.lists(st.tuples(st.integers(0, 4), st.integers(0, 2)), min_size=1, max_size=40))
def test_vcal_labels_take_a_top_count_and_ignore_class_names(pairs):
    w, y = (np.array(v) for v in zip(*pairs))
    lab = vcal_labels(w, y, 3, n_units=5)
    hits = np.zeros((5, 3), int)
    np.add.at(hits, (w, y), 1)
    for u in range(5):
        if hits[u].sum() == 0:
            assert lab[u] == -1
        else:
            assert hits[u, lab[u]] == hits[u].max()
    perm = np.array([2, 0, 1])  # renaming the classes renames the labels, nothing else
    relabelled = vcal_labels(w, perm[y], 3, n_units=5)
    np.testing.assert_array_equal(relabelled[lab >= 0], perm[lab[lab >= 0]])
    lists = vcal_hitlists(w, y, 3, n_units=5)
    assert [h[0] if len(h) else -1 for h in lists] == lab.tolist()


@FAST
@given(arrays(np.float64, st.tuples(st.integers(1, 20), st.just(2)),
              elements=st.floats(-100, 100)))
def test_som_winner_is_the_nearest_unit(X):
    som = SOM(3, 2).set_codebook(np.random.default_rng(0).normal(size=(6, 2)) * 50)
    D = som.transform(X)
    w = som.predict(X)
    np.testing.assert_allclose(D[np.arange(len(X)), w], D.min(axis=1), rtol=1e-9, atol=1e-9)


# ---------------------------------------------------------------------------- geometry
from replica.tasks import peg2d  # noqa: E402

TASK = peg2d.PegHole()
tilt = st.floats(-1.2, 1.2, allow_nan=False)
coord = st.floats(-3.0, 3.0, allow_nan=False)


@FAST
@given(tilt, coord, coord)
def test_peg_corners_are_a_rigid_rectangle(theta, x, y):
    C = peg2d.peg_corners(TASK, theta, (x, y))
    sides = np.linalg.norm(np.roll(C, -1, axis=0) - C, axis=1)
    np.testing.assert_allclose(sides, [TASK.width, TASK.height] * 2, rtol=1e-12)
    np.testing.assert_allclose(np.dot(C[1] - C[0], C[3] - C[0]), 0.0, atol=1e-12)


@FAST
@given(st.floats(0.0, 1.5), coord, st.floats(1e-6, 3.0))
def test_a_peg_above_the_surface_penetrates_nothing(theta, x, y):
    # tilted by 0..pi/2 with its bottom-left corner above y = 0, every corner is above it
    assert peg2d.penetration_area(TASK, theta, (x, y)) == 0.0


@FAST
@given(tilt, coord, coord)
def test_penetration_is_a_non_negative_part_of_the_peg(theta, x, y):
    a = peg2d.penetration_area(TASK, theta, (x, y))
    assert 0.0 <= a <= TASK.width * TASK.height + 1e-9


@FAST
@given(st.sampled_from(peg2d.ALL_STATES), st.integers(0, 2**31 - 1))
def test_sampled_contact_states_are_valid_poses_in_contact(state, seed):
    cfg = peg2d.sample_configurations(TASK, state, 3, random_state=seed)
    for theta, BL in zip(cfg["theta"], cfg["BL"], strict=True):
        assert peg2d.penetration_area(TASK, float(theta), BL) < 1e-9
        assert peg2d.contacts(TASK, float(theta), BL, tol=1e-6)
