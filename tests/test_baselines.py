"""Tests of the Table 3.1 baselines: LVQ1 and the backpropagation network."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError

from replica.learning.baselines import LVQ1Classifier, _lvq1_train, backprop_classifier

ESTIMATORS = (LVQ1Classifier, backprop_classifier)


def kohonen_easy(d, n_per_class, rng):
    """Kohonen et al. (1988) "easy" problem: N(0, I_d) against N((2.32, 0, ..., 0), 4 I_d)."""
    X0 = rng.normal(size=(n_per_class, d))
    X1 = 2.0 * rng.normal(size=(n_per_class, d))
    X1[:, 0] += 2.32
    return np.vstack([X0, X1]), np.repeat([0, 1], n_per_class)


@pytest.fixture(scope="module")
def easy_data():
    out = {}
    for d in (2, 4):
        rng = np.random.default_rng(1988 + d)
        out[d] = kohonen_easy(d, 2000, rng), kohonen_easy(d, 2000, rng)
    return out


# Bayes error: 16.4 % at d = 2, 11.6 % at d = 4. Measured (seed 0): LVQ1 18.0 / 15.2 %,
# backpropagation 16.7 / 12.4 %; a constant prediction gets 50 %.
@pytest.mark.parametrize(("cls", "d", "max_error"), [
    (LVQ1Classifier, 2, 0.20), (LVQ1Classifier, 4, 0.17),
    (backprop_classifier, 2, 0.19), (backprop_classifier, 4, 0.15),
])
def test_easy_problem_near_bayes_error(easy_data, cls, d, max_error):
    (Xtr, ytr), (Xte, yte) = easy_data[d]
    clf = cls(random_state=0).fit(Xtr, ytr)
    error = 1.0 - clf.score(Xte, yte)
    assert error < max_error
    # and it does use both classes (not a constant prediction)
    assert set(np.unique(clf.predict(Xte))) == {0, 1}


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_linearly_separable(cls):
    rng = np.random.default_rng(0)
    X = np.vstack([rng.normal(size=(150, 3)) - [4, 0, 0], rng.normal(size=(150, 3)) + [4, 0, 0]])
    y = np.repeat(["left", "right"], 150)
    clf = cls(random_state=1).fit(X, y)
    assert clf.score(X, y) >= 0.99
    assert list(clf.classes_) == ["left", "right"]
    assert clf.predict(X[:3]).dtype == y.dtype


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_three_classes(cls):
    rng = np.random.default_rng(2)
    centres = np.array([[0, 5], [5, 0], [-5, -5]])
    X = np.vstack([rng.normal(size=(100, 2)) + c for c in centres])
    y = np.repeat([7, 3, 5], 100)
    clf = cls(random_state=0).fit(X, y)
    assert list(clf.classes_) == [3, 5, 7]
    assert clf.score(X, y) >= 0.98


@pytest.mark.parametrize("cls", ESTIMATORS)
def test_deterministic(cls):
    rng = np.random.default_rng(5)
    X, y = kohonen_easy(3, 300, rng)
    Xq = rng.normal(size=(500, 3)) * 2
    a = cls(random_state=42).fit(X, y).predict(Xq)
    b = cls(random_state=42).fit(X, y).predict(Xq)
    np.testing.assert_array_equal(a, b)
    if cls is LVQ1Classifier:  # a Generator seeds it like its int
        c = cls(random_state=np.random.default_rng(42)).fit(X, y).predict(Xq)
        np.testing.assert_array_equal(a, c)
    # and the seed matters
    def learned(clf):
        return clf.codebook_ if cls is LVQ1Classifier else clf[-1].coefs_[0]
    assert not np.array_equal(learned(cls(random_state=7).fit(X, y)),
                              learned(cls(random_state=42).fit(X, y)))


def test_lvq_input_validation():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(40, 2))
    y = np.repeat([0, 1], 20)
    Xnan = X.copy()
    Xnan[3, 1] = np.nan
    with pytest.raises(ValueError, match="Input X contains NaN"):
        LVQ1Classifier().fit(Xnan, y)
    with pytest.raises(ValueError, match="inconsistent numbers of samples: \\[40, 39\\]"):
        LVQ1Classifier().fit(X, y[:-1])
    with pytest.raises(ValueError, match="y holds 1 class \\(0.0\\); a classifier needs"):
        LVQ1Classifier().fit(X, np.zeros(40))
    with pytest.raises(ValueError, match="Expected 2D array, got 1D array"):
        LVQ1Classifier().fit(X[:, 0], y)
    with pytest.raises(ValueError, match="y should be a 1d array"):
        LVQ1Classifier().fit(X, np.zeros((40, 2)))
    with pytest.raises(ValueError, match="Unknown label type: continuous"):
        LVQ1Classifier().fit(X, rng.normal(size=40))
    with pytest.raises(NotFittedError, match="not fitted"):
        LVQ1Classifier().predict(X)
    clf = LVQ1Classifier(random_state=0).fit(X, y)
    with pytest.raises(ValueError, match="X has 3 features, but LVQ1Classifier is expecting 2"):
        clf.predict(rng.normal(size=(5, 3)))
    with pytest.raises(ValueError, match="Input X contains NaN"):
        clf.predict(Xnan)


@pytest.mark.parametrize("bad", [
    {"alpha": 0.0},
    {"n_codebooks": "fived"},
    {"n_codebooks": 0},
    {"n_codebooks_per_class": [3, 0]},
    {"n_codebooks_per_class": 30},   # more than the 20 samples per class
    {"n_steps": -1},
    {"allocation": "random"},
])
def test_lvq_bad_hyperparameters(bad):
    X = np.random.default_rng(0).normal(size=(40, 2))
    y = np.repeat([0, 1], 20)
    with pytest.raises(ValueError, match=next(iter(bad))):
        LVQ1Classifier(**bad).fit(X, y)


def test_lvq_default_codebooks_fit_small_classes():
    """The 5d default gives a class smaller than its share one vector per sample."""
    rng = np.random.default_rng(1)
    X = rng.normal(size=(13, 4))          # 5 d = 20 vectors, 10 per class by the even split
    y = np.repeat([0, 1], [3, 10])
    clf = LVQ1Classifier(n_steps=10, random_state=0).fit(X, y)
    np.testing.assert_array_equal(np.bincount(clf.codebook_index_), [3, 10])


def test_lvq_get_set_params_round_trip():
    clf = LVQ1Classifier(random_state=3)
    params = clf.get_params()
    assert params["random_state"] == 3
    assert LVQ1Classifier(**params).get_params() == params
    assert clf.set_params(alpha=0.05) is clf
    assert clf.get_params()["alpha"] == 0.05
    with pytest.raises(ValueError, match="Invalid parameter 'nonsense'"):
        clf.set_params(nonsense=1)
    assert repr(clf) == "LVQ1Classifier(alpha=0.05, random_state=3)"


def test_lvq_codebook_size_5d():
    rng = np.random.default_rng(0)
    for d in (2, 4, 6):
        X, y = kohonen_easy(d, 100, rng)
        clf = LVQ1Classifier(n_steps=10, random_state=0).fit(X, y)
        assert clf.codebook_.shape == (5 * d, d)
        np.testing.assert_array_equal(np.bincount(clf.codebook_index_), [5 * d // 2] * 2)
    X = rng.normal(size=(90, 3))
    y = np.repeat([0, 1, 2], [10, 20, 60])
    even = LVQ1Classifier(n_codebooks=10, n_steps=1, random_state=0).fit(X, y)
    np.testing.assert_array_equal(np.bincount(even.codebook_index_), [4, 3, 3])
    prop = LVQ1Classifier(n_codebooks=12, allocation="proportional", n_steps=1,
                          random_state=0).fit(X, y)
    assert np.bincount(prop.codebook_index_).sum() == 12
    assert np.all(np.diff(np.bincount(prop.codebook_index_)) > 0)
    per = LVQ1Classifier(n_codebooks_per_class=[1, 2, 3], n_steps=1, random_state=0).fit(X, y)
    np.testing.assert_array_equal(np.bincount(per.codebook_index_), [1, 2, 3])
    np.testing.assert_array_equal(per.codebook_labels_, [0, 1, 1, 2, 2, 2])


def test_lvq_initial_vectors_are_class_samples():
    rng = np.random.default_rng(4)
    X, y = kohonen_easy(2, 200, rng)
    clf = LVQ1Classifier(n_steps=1, alpha=1e-12, random_state=0).fit(X, y)
    for v, lab in zip(clf.codebook_, clf.codebook_labels_, strict=True):
        match = np.flatnonzero(np.all(np.isclose(X, v, atol=1e-9), axis=1))
        assert len(match) == 1 and y[match[0]] == lab


def test_lvq1_kernel_matches_reference_rule():
    """The compiled loop against a literal transcription of the LVQ1 update."""
    rng = np.random.default_rng(9)
    data = rng.normal(size=(50, 3))
    label = rng.integers(0, 2, 50)
    cb = rng.normal(size=(6, 3))
    cb_label = np.array([0, 0, 0, 1, 1, 1])
    order = rng.integers(0, 50, 300)
    alpha0 = 0.2
    ref = cb.copy()
    T = len(order)
    for t, j in enumerate(order):
        x = data[j]
        c = int(np.argmin(((ref - x) ** 2).sum(axis=1)))
        a = alpha0 * (1 - t / T)
        ref[c] += (a if cb_label[c] == label[j] else -a) * (x - ref[c])
    fast = cb.copy()
    _lvq1_train(fast, cb_label, data, label, order, alpha0)
    np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=1e-12)


def test_lvq_n_steps():
    X, y = kohonen_easy(2, 50, np.random.default_rng(0))
    assert LVQ1Classifier(n_epochs=3, random_state=0).fit(X, y).n_steps_ == 300
    assert LVQ1Classifier(n_steps=123, random_state=0).fit(X, y).n_steps_ == 123


def test_backprop_is_the_table_3_1_network():
    """8 tanh hidden units, Adam at 0.01, batches of 100, exactly 100 epochs, standardised."""
    X, y = kohonen_easy(2, 300, np.random.default_rng(1))
    bp = backprop_classifier(random_state=0).fit(X, y)
    scaler, mlp = bp[0], bp[-1]
    np.testing.assert_allclose(scaler.mean_, X.mean(axis=0))
    assert [w.shape for w in mlp.coefs_] == [(2, 8), (8, 1)]
    assert (mlp.activation, mlp.solver, mlp.learning_rate_init, mlp.batch_size,
            mlp.alpha) == ("tanh", "adam", 0.01, 100, 0.0)
    assert mlp.n_iter_ == 100 and len(mlp.loss_curve_) == 100  # no early stop
    assert mlp.loss_curve_[-1] < mlp.loss_curve_[0]
    P = bp.predict_proba(X)
    assert P.shape == (600, 2)
    np.testing.assert_allclose(P.sum(axis=1), 1.0)
    short = backprop_classifier(random_state=0, max_iter=7).fit(X, y)
    assert short[-1].n_iter_ == 7
