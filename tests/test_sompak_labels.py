"""SOM_PAK ``vcal`` labelling: the hit-list order of ``add_hit`` (SOM_PAK 3.1 ``labels.c``)."""

import doctest

import numpy as np
import pytest

from replica.learning import sompak
from replica.learning.som import labels_from_hits
from replica.learning.sompak import vcal_hitlists, vcal_labels


def _hits(winners, y_index, n_classes, n_units):
    hits = np.zeros((n_units, n_classes), dtype=np.int64)
    np.add.at(hits, (np.asarray(winners), np.asarray(y_index)), 1)
    return hits


def _hit_list_model(winners, y_index, n_units):
    """A step-by-step model of vcal's hit lists: [label, count] pairs, most hits first.

    A new label joins the end with count 1; a label that gains a hit moves forward while the
    label ahead of it has strictly fewer hits.
    """
    lists = [[] for _ in range(n_units)]
    for unit, label in zip(winners, y_index):
        hl = lists[unit]
        pos = next((i for i, (lab, _) in enumerate(hl) if lab == label), None)
        if pos is None:
            hl.append([label, 1])
            continue
        hl[pos][1] += 1
        while pos > 0 and hl[pos - 1][1] < hl[pos][1]:
            hl[pos - 1], hl[pos] = hl[pos], hl[pos - 1]
            pos -= 1
    return [[lab for lab, _ in hl] for hl in lists]


def test_docstring_examples():
    for fn in (vcal_labels, vcal_hitlists):
        for test in doctest.DocTestFinder().find(fn, globs=vars(sompak)):
            result = doctest.DocTestRunner().run(test)
            assert result.failed == 0 and result.attempted > 0


def test_tie_goes_to_the_label_that_reached_the_count_first():
    # classes 1, 0, 1, 0: class 1 has two hits before class 0 does
    assert vcal_labels([0, 0, 0, 0], [1, 0, 1, 0], 2, n_units=1).tolist() == [1]
    # the sorted-order argmax picks class 0 instead
    assert labels_from_hits(_hits([0] * 4, [1, 0, 1, 0], 2, 1)).tolist() == [0]


def test_tie_when_the_first_seen_label_is_caught_up():
    # class 2 is seen first, but class 1 reaches two hits first (position 2 vs 3)
    assert vcal_labels([0, 0, 0, 0], [2, 1, 1, 2], 3, n_units=1).tolist() == [1]
    # class 0 reaches two hits first
    assert vcal_labels([0, 0, 0, 0], [0, 1, 0, 1], 2, n_units=1).tolist() == [0]


def test_three_way_tie_and_the_full_hit_list():
    y = [0, 1, 2, 2, 1, 0]  # class 2 reaches two hits first, then 1, then 0
    assert vcal_labels([0] * 6, y, 3, n_units=1).tolist() == [2]
    assert [h.tolist() for h in vcal_hitlists([0] * 6, y, 3, n_units=1)] == [[2, 1, 0]]


def test_a_later_label_overtakes_with_strictly_more_hits():
    assert vcal_labels([0] * 5, [0, 0, 1, 1, 1], 2, n_units=1).tolist() == [1]
    # tied (class 1 first), then class 0 gets a third hit and leads
    assert vcal_labels([0] * 5, [0, 1, 1, 0, 0], 2, n_units=1).tolist() == [0]
    assert vcal_labels([0] * 4, [0, 1, 1, 0], 2, n_units=1).tolist() == [1]


def test_units_no_sample_wins_get_minus_one():
    lab = vcal_labels([3, 1, 3], [0, 1, 0], 2, n_units=5)
    assert lab.tolist() == [-1, 1, -1, 0, -1]
    assert lab.dtype == np.int64
    hl = vcal_hitlists([3, 1, 3], [0, 1, 0], 2, n_units=5)
    assert [h.tolist() for h in hl] == [[], [1], [], [0], []]


def test_no_samples_leaves_every_unit_unlabelled():
    assert vcal_labels([], [], 3, n_units=4).tolist() == [-1] * 4
    assert [h.tolist() for h in vcal_hitlists([], [], 3, n_units=2)] == [[], []]


def test_hits_on_other_units_do_not_change_a_units_order():
    # unit 0 sees 1, 0, 1, 0 (class 1 first to two hits), interleaved with unit 1's hits
    w = [0, 1, 0, 1, 1, 0, 1, 0]
    y = [1, 0, 0, 0, 1, 1, 1, 0]
    assert vcal_labels(w, y, 2, n_units=2).tolist() == [1, 0]


def test_without_ties_it_is_the_majority_label():
    rng = np.random.default_rng(0)
    w = np.repeat(np.arange(6), [5, 7, 9, 3, 1, 11])
    y = rng.integers(0, 4, size=len(w))
    hits = _hits(w, y, 4, 8)
    top = hits.max(axis=1)
    untied = (hits == top[:, None]).sum(axis=1) == 1
    lab = vcal_labels(w, y, 4, n_units=8)
    np.testing.assert_array_equal(lab[untied], labels_from_hits(hits)[untied])
    assert lab[6:].tolist() == [-1, -1]


@pytest.mark.parametrize("seed", range(20))
def test_agrees_with_a_step_by_step_hit_list(seed):
    rng = np.random.default_rng(seed)
    n, n_units, n_classes = int(rng.integers(0, 60)), int(rng.integers(1, 6)), 4
    w = rng.integers(0, n_units, size=n)
    y = rng.integers(0, n_classes, size=n)
    expected = _hit_list_model(w.tolist(), y.tolist(), n_units)
    assert [h.tolist() for h in vcal_hitlists(w, y, n_classes, n_units=n_units)] == expected
    heads = [hl[0] if hl else -1 for hl in expected]
    assert vcal_labels(w, y, n_classes, n_units=n_units).tolist() == heads


def test_class_indices_are_only_names():
    rng = np.random.default_rng(1)
    w = rng.integers(0, 5, size=80)
    y = rng.integers(0, 3, size=80)
    perm = np.array([2, 0, 1])
    lab = vcal_labels(w, y, 3, n_units=5)
    relabelled = vcal_labels(w, perm[y], 3, n_units=5)
    np.testing.assert_array_equal(relabelled[lab >= 0], perm[lab[lab >= 0]])


def test_accepts_any_integer_dtype():
    w = np.array([0, 0, 1], dtype=np.uint8)
    y = np.array([1, 0, 0], dtype=np.int32)
    assert vcal_labels(w, y, np.int64(2), n_units=np.int16(2)).tolist() == [1, 0]


@pytest.mark.parametrize(
    "winners, y_index, n_classes, n_units, message",
    [
        ([0, 1], [0, -1], 2, 2, r"y_index must be non-negative, got -1 at position 1"),
        ([0, 1], [0, 2], 2, 2, r"y_index must be < n_classes = 2, got 2 at position 1"),
        ([-1, 0], [0, 0], 2, 2, r"winners must be non-negative, got -1 at position 0"),
        ([0, 3], [0, 0], 2, 3, r"winners must be < n_units = 3, got 3 at position 1"),
        ([0, 1, 1], [0, 1], 2, 2, r"same length, got 3 and 2"),
        ([0.0, 1.0], [0, 1], 2, 2, r"winners must be an array of integers, got dtype float64"),
        ([0, 1], [0.5, 1.0], 2, 2, r"y_index must be an array of integers, got dtype float64"),
        ([0, 1], [True, False], 2, 2, r"y_index must be an array of integers, got dtype bool"),
        ([0, 1], ["a", "b"], 2, 2, r"y_index must be an array of integers, got dtype <U1"),
        ([[0, 1]], [0, 1], 2, 2, r"winners must be 1-D, got shape \(1, 2\)"),
        ([0], [0], 0, 2, r"n_classes must be an integer >= 1, got 0"),
        ([0], [0], 2.0, 2, r"n_classes must be an integer >= 1, got 2.0"),
        ([0], [0], True, 2, r"n_classes must be an integer >= 1, got True"),
        ([0], [0], 2, 0, r"n_units must be an integer >= 1, got 0"),
        ([0], [0], 2, None, r"n_units must be an integer >= 1, got None"),
    ],
)
def test_bad_inputs_raise_value_error(winners, y_index, n_classes, n_units, message):
    for fn in (vcal_labels, vcal_hitlists):
        with pytest.raises(ValueError, match=message):
            fn(winners, y_index, n_classes, n_units=n_units)


def test_n_units_is_required():
    with pytest.raises(TypeError):
        vcal_labels([0], [0], 1)
