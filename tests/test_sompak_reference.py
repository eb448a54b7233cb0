"""The SOM against real SOM_PAK 3.1 runs (../shared/sompak-reference), rule for rule.

Run C (tests/data/sompak-reference, README there) checks vcal's labelling of tied hit counts.
"""

from pathlib import Path

import numpy as np
import pytest

from replica.learning import read_cod
from replica.learning.som import SOM, Phase, labels_from_hits
from replica.learning.sompak import read_dat, vcal_hitlists, vcal_labels

RUN_C = Path(__file__).parent / "data" / "sompak-reference" / "C"

RUNS = {
    # run: (phase 1, phase 2) as in each run's PARAMS.txt
    "A": (Phase(15000, 0.1, 4), Phase(150000, 0.05, 2)),
    "B": (Phase(10000, 0.05, 7), Phase(50000, 0.02, 2)),
}


def _sompak_mode(ref):
    """A SOM set up like the reference codebook, in SOM_PAK mode (float32, file order)."""
    return SOM(ref.xdim, ref.ydim, topology=ref.topology, neighborhood=ref.neighborhood,
               order="cyclic", dtype="float32")


def _params(path):
    text = (path / "PARAMS.txt").read_text()
    return dict(kv.split("=") for kv in text.split("\n")[0].split())


@pytest.mark.parametrize("run", sorted(RUNS))
def test_params_file_matches_the_phases_used(sompak_ref, run):
    p = _params(sompak_ref / run)
    init, _ = read_cod(sompak_ref / run / "init.cod")
    assert (int(p["xdim"]), int(p["ydim"])) == (init.xdim, init.ydim)
    assert (p["topol"], p["neigh"]) == (init.topology, init.neighborhood)
    lines = (sompak_ref / run / "PARAMS.txt").read_text().splitlines()
    for line, phase in zip(lines[1:3], RUNS[run]):
        assert f"rlen={phase.rlen} " in line and f"alpha={phase.alpha:g} " in line
        assert f"radius={phase.radius:g}" in line


@pytest.mark.parametrize("run", sorted(RUNS))
@pytest.mark.parametrize("phase", [1, 2])
def test_phase_codebooks_match_sompak(sompak_ref, run, phase):
    path = sompak_ref / run
    X, _ = read_dat(path / "data.dat")
    start, _ = read_cod(path / ("init.cod" if phase == 1 else "phase1.cod"))
    expected, _ = read_cod(path / f"phase{phase}.cod")
    som = _sompak_mode(start).set_codebook(start.codebook_)
    som.train(X, [RUNS[run][phase - 1]])
    np.testing.assert_allclose(som.codebook_, expected.codebook_, rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("run", sorted(RUNS))
def test_quantization_error_matches_sompak(sompak_ref, run):
    path = sompak_ref / run
    X, _ = read_dat(path / "data.dat")
    som, _ = read_cod(path / "phase2.cod")
    expected = float((path / "qerror.txt").read_text().split()[0])
    assert som.quantization_error(X) == pytest.approx(expected, rel=1e-5)


@pytest.mark.parametrize("run", sorted(RUNS))
def test_labels_and_visual_match_sompak(sompak_ref, run):
    path = sompak_ref / run
    X, labels = read_dat(path / "labeled.dat")
    som, _ = read_cod(path / "phase2.cod")
    _, expected_labels = read_cod(path / "labeled.cod")
    som.label(X, labels)
    assert list(som.unit_labels_) == list(expected_labels)

    visual = [ln.split() for ln in (path / "visual.txt").read_text().splitlines()[1:]]
    assert len(visual) == len(X)
    winners, dist = som.winner_distances(X)
    xy = som.unit_xy()[winners]
    np.testing.assert_array_equal(xy, [[int(v[0]), int(v[1])] for v in visual])
    np.testing.assert_allclose(dist, [float(v[2]) for v in visual], rtol=1e-4, atol=1e-6)
    assert list(som.unit_labels_[winners]) == [v[3] for v in visual]


def test_full_two_phase_run_from_init(sompak_ref):
    """Both phases in one call, chained in memory, land on SOM_PAK's final codebook."""
    path = sompak_ref / "B"
    X, _ = read_dat(path / "data.dat")
    init, _ = read_cod(path / "init.cod")
    expected, _ = read_cod(path / "phase2.cod")
    som = _sompak_mode(init).set_codebook(init.codebook_).train(X, RUNS["B"])
    np.testing.assert_allclose(som.codebook_, expected.codebook_, rtol=1e-3, atol=1e-5)


# ---------------------------------------------------------------------- vcal labelling
def _run_path(request, run):
    return RUN_C if run == "C" else request.getfixturevalue("sompak_ref") / run


def _vcal_case(path):
    """Winners (the project's own, SOM_PAK mode) and class indices of ``labeled.dat`` on
    ``phase2.cod``, the classes, the hit counts, and vcal's label index per unit."""
    X, labels = read_dat(path / "labeled.dat")
    ref, _ = read_cod(path / "phase2.cod")
    _, vcal = read_cod(path / "labeled.cod")
    som = _sompak_mode(ref).set_codebook(ref.codebook_)
    winners = som.winners(X)
    classes, y_index = np.unique(labels, return_inverse=True)
    hits = np.zeros((som.n_units, len(classes)), dtype=np.int64)
    np.add.at(hits, (winners, y_index), 1)
    index = {c: k for k, c in enumerate(classes)}
    expected = np.array([-1 if lab is None else index[lab] for lab in vcal])
    return winners, y_index, classes, hits, expected


def _tied_units(hits):
    top = hits.max(axis=1)
    return ((hits == top[:, None]).sum(axis=1) > 1) & (top > 0)


def test_run_c_params_match_its_codebook():
    p = _params(RUN_C)
    som, _ = read_cod(RUN_C / "phase2.cod")
    assert (int(p["xdim"]), int(p["ydim"])) == (som.xdim, som.ydim)
    assert (p["topol"], p["neigh"]) == (som.topology, som.neighborhood)


def test_run_c_has_units_with_tied_top_counts():
    _, _, _, hits, expected = _vcal_case(RUN_C)
    assert _tied_units(hits).sum() >= 3
    assert (hits.max(axis=1) == 0).sum() >= 1  # and units that no vector wins
    assert (expected == -1).sum() == (hits.max(axis=1) == 0).sum()


@pytest.mark.parametrize("run", ["A", "B", "C"])
def test_vcal_labels_reproduce_vcal(request, run):
    winners, y_index, classes, hits, expected = _vcal_case(_run_path(request, run))
    got = vcal_labels(winners, y_index, len(classes), n_units=len(hits))
    np.testing.assert_array_equal(got, expected)


def test_vcal_hitlists_reproduce_vcal_numlabs_0():
    """The whole hit list of every unit, in vcal's order, as ``vcal -numlabs 0`` writes it."""
    winners, y_index, classes, hits, _ = _vcal_case(RUN_C)
    _, vcal_all = read_cod(RUN_C / "labeled_all.cod")
    got = vcal_hitlists(winners, y_index, len(classes), n_units=len(hits))
    assert [list(classes[h]) for h in got] == [[] if v is None else v.split() for v in vcal_all]


def test_sorted_order_argmax_differs_from_vcal_on_run_c():
    """Ties going to the first class in sorted order is not SOM_PAK's rule: on run C it gives
    units other labels than vcal (which gives a tie to the label that reached the count first).
    """
    _, _, _, hits, expected = _vcal_case(RUN_C)
    argmax = labels_from_hits(hits)
    differ = argmax != expected
    assert differ.sum() >= 1
    assert _tied_units(hits)[differ].all()  # only on tied units


@pytest.mark.parametrize("run", ["A", "B", "C"])
def test_som_label_in_sompak_mode_is_vcal(request, run):
    """``SOM.label`` on a map trained as SOM_PAK is (``order="cyclic"``) labels as vcal does,
    ties included; ``ties="sorted"`` keeps the sorted-order rule."""
    path = _run_path(request, run)
    X, labels = read_dat(path / "labeled.dat")
    ref, _ = read_cod(path / "phase2.cod")
    _, vcal = read_cod(path / "labeled.cod")
    som = _sompak_mode(ref).set_codebook(ref.codebook_).label(X, labels)
    assert list(som.unit_labels_) == list(vcal)
    if run == "C":
        sorted_rule = _sompak_mode(ref).set_codebook(ref.codebook_).label(X, labels,
                                                                           ties="sorted")
        assert list(sorted_rule.unit_labels_) != list(vcal)
    with pytest.raises(ValueError, match="ties must be"):
        som.label(X, labels, ties="first")
