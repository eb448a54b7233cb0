"""Unit tests of replica.learning.som: lattice geometry, schedules, training, mapping, labelling."""

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError

from replica.learning import _som_kernels as _k
from replica.learning import read_cod
from replica.learning.som import SOM, EpochSchedule, Phase, default_phases, lattice_positions
from replica.learning.sompak import read_dat, write_cod, write_dat


def _blobs(seed=0, n=200):
    rng = np.random.default_rng(seed)
    centres = np.array([[0.0, 0.0], [5.0, 5.0], [0.0, 5.0]])
    y = np.repeat([0, 1, 2], n)
    return centres[y] + rng.normal(scale=0.3, size=(3 * n, 2)), y


# ---------------------------------------------------------------- lattice
def test_hexagonal_neighbours_are_at_distance_one():
    som = SOM(5, 5, topology="hexa")
    D = som.lattice_distances()
    centre = 2 * 5 + 2  # (x=2, y=2), an even row
    nb = np.flatnonzero(np.isclose(D[centre], 1.0))
    xy = som.unit_xy()[nb]
    # even row: neighbours above and below sit at x-1 and x (odd rows shifted right)
    assert sorted(map(tuple, xy)) == [(1, 1), (1, 2), (1, 3), (2, 1), (2, 3), (3, 2)]
    odd = 1 * 5 + 2  # (x=2, y=1), an odd row
    xy = som.unit_xy()[np.flatnonzero(np.isclose(D[odd], 1.0))]
    assert sorted(map(tuple, xy)) == [(1, 1), (2, 0), (2, 2), (3, 0), (3, 1), (3, 2)]


def test_hexagonal_distances_known_values():
    pos = lattice_positions(4, 4, "hexa")
    d = lambda a, b: float(np.linalg.norm(pos[a] - pos[b]))
    assert d(0, 8) == pytest.approx(np.sqrt(3.0))  # two rows up, same column
    assert d(0, 2) == pytest.approx(2.0)
    assert d(0, 5) == pytest.approx(np.sqrt(1.5**2 + 0.75))  # (0,0) to (1,1)


def test_rectangular_positions_are_the_grid():
    pos = lattice_positions(3, 2, "rect")
    np.testing.assert_array_equal(pos, [[0, 0], [1, 0], [2, 0], [0, 1], [1, 1], [2, 1]])


# ---------------------------------------------------------------- schedules
def test_schedule_end_points():
    ph = Phase(1000, 0.05, 5.0)
    assert ph.alpha_at(0) == pytest.approx(0.05)
    assert ph.radius_at(0) == pytest.approx(5.0)
    assert ph.alpha_at(1000) == pytest.approx(0.0)
    assert ph.radius_at(1000) == pytest.approx(1.0)
    assert ph.alpha_at(999) == pytest.approx(0.05 / 1000)
    assert ph.radius_at(500) == pytest.approx(3.0)


def test_default_phases_split_the_steps():
    order, tune = default_phases(10, 6, n_steps=11_000)
    assert order.rlen + tune.rlen == 11_000 and order.rlen == 1000
    assert order.radius == 6.0 and tune.radius == 2.0
    assert (order.alpha, tune.alpha) == (0.2, 0.04)


def test_epoch_schedule_scales_with_the_training_set():
    sch = EpochSchedule(27.5)
    o, t = sch.phases(400, 6, 6)
    assert o.rlen + t.rlen == 11_000 and o.rlen == 1000
    assert (o.alpha, o.radius, t.alpha, t.radius) == (0.2, 6.0, 0.04, 2.0)
    o, t = sch.phases(40, 6, 6)
    assert o.rlen + t.rlen == 1100
    # the thesis's own maps: 14x8 ordering radius 8, tuning 3; 6x4: ordering 4
    assert EpochSchedule(1).radii(14, 8) == (8.0, 3.0)
    assert EpochSchedule(1).radii(6, 4)[0] == 4.0
    assert EpochSchedule(1).radii(3, 3) == (3.0, 1.0)
    with pytest.raises(ValueError, match="epochs"):
        EpochSchedule(0)


def test_epochs_phase():
    assert Phase.epochs(25, 400, 0.02, 2).rlen == 10_000


# ---------------------------------------------------------------- validation
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_input_is_refused(bad):
    X, _ = _blobs()
    X[3, 1] = bad
    with pytest.raises(ValueError, match="Input X contains (NaN|infinity)"):
        SOM(3, 3, random_state=0).fit(X)


def test_empty_and_wrong_shape_are_refused():
    with pytest.raises(ValueError, match="Found array with 0 sample"):
        SOM(3, 3).fit(np.empty((0, 2)))
    with pytest.raises(ValueError, match="Expected 2D array"):
        SOM(3, 3).fit(np.ones(5))


def test_wrong_dimension_at_mapping_time():
    X, _ = _blobs()
    som = SOM(3, 3, phases=[(500, 0.1, 2)], random_state=0).fit(X)
    with pytest.raises(ValueError, match="X has 3 features, but SOM is expecting 2"):
        som.winners(np.ones((4, 3)))


@pytest.mark.parametrize("xdim, ydim", [(0, 3), (3, -1), (2.5, 3), (True, 3)])
def test_bad_lattice_size(xdim, ydim):
    with pytest.raises(ValueError, match="positive integer"):
        SOM(xdim, ydim).fit(np.ones((3, 2)))


def test_bad_names_and_phases():
    X = np.ones((3, 2))
    with pytest.raises(ValueError, match="topology"):
        SOM(2, 2, topology="hex").fit(X)
    with pytest.raises(ValueError, match="neighborhood"):
        SOM(2, 2, neighborhood="mexican").fit(X)
    with pytest.raises(ValueError, match="order"):
        SOM(2, 2, order="sorted").fit(X)
    with pytest.raises(ValueError, match="alpha"):
        Phase(10, 1.5, 2)
    with pytest.raises(ValueError, match="rlen"):
        Phase(0, 0.1, 2)
    with pytest.raises(TypeError, match="random_state"):
        SOM(2, 2, random_state="seven").fit(X)
    for bad in ("int8", "quad"):
        with pytest.raises(ValueError, match="dtype"):
            SOM(2, 2, dtype=bad).fit(X)


def test_unfitted_map_says_so():
    with pytest.raises(NotFittedError, match="call fit"):
        SOM(2, 2).winners(np.ones((2, 2)))
    with pytest.raises(NotFittedError, match="call label"):
        SOM(2, 2).set_codebook(np.ones((4, 2))).predict_label(np.ones((1, 2)))


# ---------------------------------------------------------------- training
def test_same_seed_same_codebook_and_other_seed_differs():
    X, _ = _blobs()
    kw = dict(phases=[(2000, 0.1, 3), (5000, 0.02, 1)], random_state=3)
    a = SOM(4, 4, **kw).fit(X).codebook_
    b = SOM(4, 4, **kw).fit(X).codebook_
    np.testing.assert_array_equal(a, b)
    c = SOM(4, 4, **{**kw, "random_state": 4}).fit(X).codebook_
    assert not np.allclose(a, c)


def test_initialisation_lies_in_the_bounding_box():
    X, _ = _blobs()
    som = SOM(5, 5, random_state=0).init_codebook(X)
    assert np.all(som.codebook_ >= X.min(0)) and np.all(som.codebook_ <= X.max(0))


def test_single_unit_converges_to_the_mean():
    rng = np.random.default_rng(1)
    X = rng.normal(loc=[2.0, -1.0], size=(5000, 2))
    som = SOM(1, 1, phases=[(20000, 0.05, 0)], random_state=0).fit(X)
    np.testing.assert_allclose(som.codebook_[0], X.mean(0), atol=0.05)


def test_training_lowers_quantization_and_orders_the_map():
    X = np.random.default_rng(2).uniform(size=(2000, 2))
    som = SOM(8, 8, phases=[(4000, 0.1, 4), (20000, 0.02, 1)], random_state=0)
    som.init_codebook(X)
    qe0, te0 = som.quantization_error(X), som.topographic_error(X)
    som.train(X)
    assert som.quantization_error(X) < 0.9 * qe0
    assert te0 > 0.5 and som.topographic_error(X) < 0.1


def test_retraining_continues_from_the_current_codebook():
    X, _ = _blobs()
    som = SOM(3, 3, phases=[(1000, 0.1, 2)], random_state=0).fit(X)
    before = som.codebook_.copy()
    som.train(X, [(10, 0.001, 0)])
    assert np.abs(som.codebook_ - before).max() < 0.05


def test_bubble_radius_zero_moves_only_the_winner():
    cb = np.zeros((9, 1))
    som = SOM(3, 3, neighborhood="bubble", order="cyclic").set_codebook(cb)
    cb[4] = -1.0  # winner for x = -1 is the centre unit
    som.set_codebook(cb).train(np.array([[-2.0]]), [Phase(1, 0.5, 1.0)])
    # radius 1: centre and its four rectangular neighbours move; the corners stay
    moved = np.flatnonzero(som.codebook_[:, 0] != cb[:, 0])
    assert sorted(moved) == [1, 3, 4, 5, 7]
    assert som.codebook_[4, 0] == pytest.approx(-1.5)
    assert som.codebook_[1, 0] == pytest.approx(-1.0)


def test_gaussian_weights_follow_eq_3_4():
    cb = np.zeros((3, 1))
    som = SOM(3, 1, neighborhood="gaussian", order="cyclic").set_codebook(cb)
    som.train(np.array([[1.0]]), [Phase(1, 0.5, 2.0)])
    # winner 0 (tie -> lowest index); radius 2 at t = 0
    expected = 0.5 * np.exp(-np.array([0.0, 1.0, 4.0]) / (2 * 2.0**2))
    np.testing.assert_allclose(som.codebook_[:, 0], expected)


# ---------------------------------------------------------------- SOM_PAK mode kernel
def _sequential_sq_dist(X, cb):
    """Squared distances summed component by component in the arrays' type (SOM_PAK's order)."""
    d = np.zeros((len(X), len(cb)), X.dtype)
    for k in range(X.shape[1]):
        d += (cb[None, :, k] - X[:, None, k]) ** 2
    return d


def _ties(d):
    """Rows of ``d`` whose smallest entry occurs more than once."""
    return int(np.sum((d == d.min(axis=1, keepdims=True)).sum(axis=1) > 1))


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("n_units, dim", [(1, 3), (24, 3), (64, 2), (65, 1), (300, 10)])
def test_training_search_is_numpy_argmin_ties_lowest(n_units, dim, dtype):
    rng = np.random.default_rng(n_units + dim)
    cb = rng.normal(size=(n_units, dim)).astype(dtype)
    X = rng.normal(size=(500, dim)).astype(dtype)
    cb[n_units // 2] = cb[0]  # a duplicated unit: distance ties at every sample
    X[:5] = cb[0]  # at distance 0 from both copies
    # small integers: exactly representable squared distances, ties everywhere
    grid_cb = rng.integers(-2, 3, size=(n_units, dim)).astype(dtype)
    grid_X = rng.integers(-2, 3, size=(500, dim)).astype(dtype)
    n_tied = 0
    for C, D in ((cb, X), (grid_cb, grid_X)):
        d = _sequential_sq_dist(D, C)
        got = np.full(len(D), -1, np.int64)
        _k.bmu_search(C, D, got)
        np.testing.assert_array_equal(got, np.argmin(d, axis=1))  # argmin: first of the ties
        n_tied += _ties(d)
    assert n_units == 1 or n_tied > 5


def _sompak_rules(cb, X, phase, lattice, neighborhood):
    """SOM_PAK 3.1's training rules, one step at a time in float32 numpy (README's reading)."""
    cb = cb.astype(np.float32).copy()
    X = X.astype(np.float32)
    lat = lattice.astype(np.float32)
    T = phase.rlen
    for t in range(T):
        x = X[t % len(X)]
        alpha = np.float32(phase.alpha) * np.float32(T - t) / np.float32(T)
        radius = np.float32(1.0 + (phase.radius - 1.0) * (T - t) / T)
        c = int(np.argmin(_sequential_sq_dist(x[None], cb)[0]))
        if neighborhood == "bubble":
            m = lat[c] <= radius
            cb[m] = cb[m] + alpha * (x - cb[m])
        else:
            g = np.exp((-(lat[c] * lat[c])).astype(float) / (2.0 * float(radius) ** 2))
            cb = cb + (alpha * g.astype(np.float32))[:, None] * (x - cb)
    return cb


@pytest.mark.parametrize("neighborhood", ["bubble", "gaussian"])
@pytest.mark.parametrize("xdim, ydim, topology, radius",
                         [(1, 1, "rect", 1), (6, 4, "hexa", 3), (8, 8, "rect", 5),
                          (13, 5, "rect", 4), (20, 15, "hexa", 6)])
def test_sompak_mode_training_follows_the_rules_step_by_step(xdim, ydim, topology, radius,
                                                             neighborhood):
    """Maps of one unit, one block of 64 and more: every unit moves as SOM_PAK's rules say."""
    rng = np.random.default_rng(xdim * ydim)
    X = rng.normal(size=(37, 3))
    cb = rng.normal(size=(xdim * ydim, 3))
    phase = Phase(300, 0.3, radius)
    som = SOM(xdim, ydim, topology=topology, neighborhood=neighborhood, order="cyclic",
              dtype="float32").set_codebook(cb)
    expected = _sompak_rules(cb, X, phase, som.lattice_distances(), neighborhood)
    som.train(X, [phase])
    if neighborhood == "bubble":
        np.testing.assert_array_equal(som.codebook_, expected)
    else:  # numba's exp and numpy's may differ in the last bit
        np.testing.assert_allclose(som.codebook_, expected, rtol=1e-6, atol=1e-7)


def _reference_phases(path):
    """The two training phases of a SOM_PAK reference run, read from its PARAMS.txt."""
    phases = []
    for line in (path / "PARAMS.txt").read_text().splitlines()[1:3]:
        kv = dict(f.split("=") for f in line.split() if "=" in f)
        phases.append(Phase(int(kv["rlen"]), float(kv["alpha"]), float(kv["radius"])))
    return phases


@pytest.mark.parametrize("run", ["A", "B"])
def test_sompak_mode_codebooks_equal_sompak_to_1e_5(sompak_ref, run):
    """Both phases of the real SOM_PAK runs to 1e-5 relative (the files' 6 significant digits
    alone allow 5e-6), each phase started from SOM_PAK's codebook file, as SOM_PAK's was."""
    path = sompak_ref / run
    X, _ = read_dat(path / "data.dat")
    start = path / "init.cod"
    for k, phase in enumerate(_reference_phases(path), start=1):
        ref, _ = read_cod(start)
        expected, _ = read_cod(path / f"phase{k}.cod")
        som = SOM(ref.xdim, ref.ydim, topology=ref.topology, neighborhood=ref.neighborhood,
                  order="cyclic", dtype="float32").set_codebook(ref.codebook_)
        som.train(X, [phase])
        np.testing.assert_allclose(som.codebook_, expected.codebook_, rtol=1e-5, atol=0)
        start = path / f"phase{k}.cod"


# ---------------------------------------------------------------- mapping and labels
def test_winner_ties_go_to_lowest_index():
    som = SOM(2, 1).set_codebook(np.array([[1.0], [-1.0]]))
    assert som.winners(np.array([[0.0]]))[0] == 0


def test_labelling_by_hit_counts_and_prediction():
    X, y = _blobs()
    som = SOM(6, 6, phases=[(3000, 0.1, 3), (10000, 0.02, 1)], random_state=0).fit(X)
    som.label(X, y)
    assert som.hits_.sum() == len(X)
    assert som.hits_.shape == (36, 3)
    np.testing.assert_array_equal(som.label_index_[som.hits_.sum(1) > 0],
                                  som.hits_[som.hits_.sum(1) > 0].argmax(1))
    assert np.all(som.label_index_[som.hits_.sum(1) == 0] == -1)
    assert np.mean(som.predict_label(X) == y) > 0.99
    # unsupervised, it is a clusterer: the winners of the training rows
    np.testing.assert_array_equal(som.labels_, som.winners(X))
    np.testing.assert_array_equal(som.predict(X), som.winners(X))


def test_string_labels_and_unlabelled_units():
    som = SOM(3, 1).set_codebook(np.array([[0.0], [10.0], [20.0]]))
    som.label(np.array([[0.1], [0.2], [19.0]]), np.array(["a", "a", "b"]))
    assert list(som.unit_labels_) == ["a", None, "b"]
    # 9.0 is nearest to the unlabelled unit; prediction uses the nearest labelled one
    assert list(som.predict_label(np.array([[9.0], [11.0]]))) == ["a", "b"]


def test_activation_eq_4_1_and_region_map():
    som = SOM(2, 1).set_codebook(np.array([[0.0, 0.0], [3.0, 4.0]]))
    act = som.activations(np.array([[0.0, 0.0]]), sigma=0.5)
    np.testing.assert_allclose(act, [[1.0, np.exp(-5.0 / 0.5)]])
    X = np.array([[0.0, 0.0], [0.1, 0.0], [3.0, 4.0]])
    classes, R = som.region_map(X, ["p1", "p1", "p2"], sigma=0.5, tau=0.7)
    assert list(classes) == ["p1", "p2"]
    np.testing.assert_array_equal(R, [[True, False], [False, True]])
    with pytest.raises(ValueError, match="tau"):
        som.region_map(X, ["p1", "p1", "p2"], tau=1.5)
    with pytest.raises(ValueError, match="sigma"):
        som.activations(X, sigma=0)


def test_quantization_and_topographic_error_known_values():
    som = SOM(3, 1).set_codebook(np.array([[0.0], [1.0], [2.0]]))
    X = np.array([[0.0], [1.25], [2.0]])
    assert som.quantization_error(X) == pytest.approx(0.25 / 3)
    assert som.topographic_error(X) == 0.0
    scrambled = SOM(3, 1).set_codebook(np.array([[0.0], [2.0], [1.0]]))
    # 0.4: first unit 0, second unit 2 (value 1.0), not neighbours
    assert scrambled.topographic_error(np.array([[0.4]])) == 1.0


def test_umatrix_shape_and_values():
    som = SOM(3, 1).set_codebook(np.array([[0.0], [1.0], [3.0]]))
    np.testing.assert_allclose(som.umatrix(), [[1.0, 1.5, 2.0]])


def test_params_round_trip():
    som = SOM(4, 3, topology="hexa")
    params = som.get_params()
    assert params["topology"] == "hexa" and params["xdim"] == 4
    som.set_params(xdim=5)
    assert som.xdim == 5
    with pytest.raises(ValueError, match="Invalid parameter 'size'"):
        som.set_params(size=3)


# ---------------------------------------------------------------- SOM_PAK files
def test_cod_and_dat_round_trip(tmp_path):
    X, y = _blobs(n=20)
    som = SOM(3, 2, topology="hexa", neighborhood="gaussian", phases=[(500, 0.1, 2)],
              random_state=0).fit(X)
    write_cod(tmp_path / "m.cod", som, labels=["a", None, "b", "c", None, "d"])
    back, labels = read_cod(tmp_path / "m.cod")
    assert (back.xdim, back.ydim, back.topology, back.neighborhood) == (3, 2, "hexa", "gaussian")
    np.testing.assert_allclose(back.codebook_, som.codebook_, rtol=1e-5)
    assert labels == ["a", None, "b", "c", None, "d"]
    # a map read from SOM_PAK's file is a SOM_PAK map: trained and labelled as SOM_PAK does
    assert back.order == "cyclic" and back.codebook_.dtype == np.float32
    Xl = np.repeat(back.codebook_[:1], 4, axis=0).astype(np.float64)
    back.label(Xl, np.array(["b", "a", "b", "a"]))   # a 2-2 tie on unit 0: vcal keeps "b"
    assert back.unit_labels_[0] == "b"
    from replica.learning import sompak
    cod = sompak.read_codebook(tmp_path / "m.cod")
    assert (cod.xdim, cod.ydim, cod.vectors.shape) == (3, 2, (6, 2))
    write_dat(tmp_path / "d.dat", X, labels=[str(v) for v in y])
    # numeric labels on every line look like a header dimension that is too small
    with pytest.raises(ValueError, match="gives dimension 2, but every line has 3 numbers"):
        read_dat(tmp_path / "d.dat")
    X2, y2 = read_dat(tmp_path / "d.dat", numeric_labels=True)
    np.testing.assert_allclose(X2, X, rtol=1e-5)
    assert y2 == [str(v) for v in y]


def test_malformed_files(tmp_path):
    (tmp_path / "bad.cod").write_text("3 hexa 2\n1 2 3\n")
    with pytest.raises(ValueError, match="header"):
        read_cod(tmp_path / "bad.cod")
    (tmp_path / "bad.dat").write_text("3\n1 2\n")
    with pytest.raises(ValueError, match="expected 3"):
        read_dat(tmp_path / "bad.dat")


# ---------------------------------------------------------------- monitoring (Sects. 4.3-4.4)
def _three_units():
    som = SOM(3, 1).set_codebook(np.array([[0.0], [1.0], [5.0]]))
    X = np.array([[0.0], [0.1], [0.2], [1.1], [0.9], [1.0]])
    y = np.array(["a", "a", "b", "b", "b", "a"])
    return som.label(X, y)


def test_second_labels_and_winner_label_classification():
    som = _three_units()
    np.testing.assert_array_equal(som.hits_, [[2, 1], [1, 2], [0, 0]])
    np.testing.assert_array_equal(som.label_index_, [0, 1, -1])
    np.testing.assert_array_equal(som.second_label_index_, [1, 0, -1])
    out = som.classify(np.array([[0.05], [4.0]]), unknown="None")
    assert list(out) == ["a", "None"]  # the winner of 4.0 is the unlabelled unit


def test_collective_output_eq_4_2():
    som = _three_units()
    x = np.array([[0.5]])
    act = np.exp(-np.array([0.5, 0.5, 4.5]) / (2 * 0.2**2))
    np.testing.assert_allclose(som.collective_output(x, 0.2), [act @ som.hits_])
    # 4.0 wins the unlabelled unit, yet the collective output still answers (unit 1 is nearer)
    assert list(som.predict_collective(np.array([[4.0], [0.0]]), 0.5)) == ["b", "a"]


def test_unknown_state_eq_4_3():
    som = _three_units()
    np.testing.assert_array_equal(som.unknown_state(np.array([[0.0], [2.5], [10.0]]), 1.0),
                                  [False, True, True])
    with pytest.raises(ValueError, match="threshold"):
        som.unknown_state(np.array([[0.0]]), -1)
