"""MSOM (Sect. 3.2): per-class maps, separate and joint labelling, estimator conventions."""

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError

from replica.learning.msom import MultiSOMClassifier
from replica.learning.som import EpochSchedule


def _two_gaussians(seed, n=400, shift=3.0):
    rng = np.random.default_rng(seed)
    X = np.vstack([rng.normal(size=(n, 2)), rng.normal(size=(n, 2)) + [shift, 0.0]])
    return X, np.repeat(["a", "b"], n)


def _fit(labeling="joint", seed=0, **kw):
    X, y = _two_gaussians(seed)
    clf = MultiSOMClassifier(4, 4, labeling=labeling, phases=EpochSchedule(10),
                             random_state=seed, **kw)
    return clf.fit(X, y), X, y


def test_each_map_is_trained_on_its_own_class():
    clf, X, y = _fit()
    assert list(clf.classes_) == ["a", "b"]
    assert len(clf.maps_) == 2 and clf.codebook_.shape == (32, 2)
    # class b is shifted by +3 in x: its map's units sit there
    assert clf.maps_[0].codebook_[:, 0].mean() < 1.0 < clf.maps_[1].codebook_[:, 0].mean()
    np.testing.assert_array_equal(clf.unit_map_, np.repeat([0, 1], 16))


def test_separate_labelling_is_eq_3_6_nearest_map():
    clf, X, y = _fit("separate")
    np.testing.assert_array_equal(clf.label_index_, clf.unit_map_)
    Xt, yt = _two_gaussians(7)
    d = [np.min(np.linalg.norm(Xt[:, None] - m.codebook_[None], axis=2), axis=1)
         for m in clf.maps_]
    expected = np.where(d[0] < d[1], "a", "b")
    np.testing.assert_array_equal(clf.predict(Xt), expected)


def test_joint_labelling_uses_hit_counts():
    clf, X, y = _fit("joint")
    assert clf.hits_.sum() == len(X)
    hit = clf.hits_.sum(1) > 0
    np.testing.assert_array_equal(clf.label_index_[hit], clf.hits_[hit].argmax(1))
    assert np.all(clf.label_index_[~hit] == -1)


def test_relabel_switches_without_retraining():
    clf, X, y = _fit("joint")
    cb = clf.codebook_.copy()
    clf.relabel(X, y, "separate")
    assert clf.labeling_ == "separate" and clf.labeling == "joint"
    np.testing.assert_array_equal(clf.codebook_, cb)
    np.testing.assert_array_equal(clf.label_index_, clf.unit_map_)


def test_accuracy_near_bayes_on_separated_classes():
    clf, X, y = _fit("joint")
    Xt, yt = _two_gaussians(11)
    # Bayes error of two unit Gaussians 3 apart: Phi(-1.5) = 6.7%
    assert clf.score(Xt, yt) > 0.9


def test_joint_beats_or_equals_separate_on_overlapping_classes():
    """Sect. 3.2.2: joint labelling is more accurate where classes overlap (here on average)."""
    acc = {"joint": [], "separate": []}
    for seed in range(4):
        X, y = _two_gaussians(seed, shift=1.0)
        Xt, yt = _two_gaussians(100 + seed, shift=1.0)
        clf = MultiSOMClassifier(4, 4, phases=EpochSchedule(10), random_state=seed).fit(X, y)
        for lab in acc:
            acc[lab].append(clf.relabel(X, y, lab).score(Xt, yt))
    assert np.mean(acc["joint"]) >= np.mean(acc["separate"])


def test_deterministic_with_a_seed():
    a, _, _ = _fit(seed=3)
    b, _, _ = _fit(seed=3)
    np.testing.assert_array_equal(a.codebook_, b.codebook_)
    c, _, _ = _fit(seed=4)
    assert not np.allclose(a.codebook_, c.codebook_)


def test_errors():
    X, y = _two_gaussians(0, n=20)
    with pytest.raises(ValueError, match="labeling"):
        MultiSOMClassifier(labeling="both").fit(X, y)
    with pytest.raises(ValueError, match="y holds 1 class"):
        MultiSOMClassifier(2, 2).fit(X, np.zeros(len(X)))
    with pytest.raises(ValueError, match="inconsistent numbers of samples: \\[40, 5\\]"):
        MultiSOMClassifier(2, 2).fit(X, y[:5])
    with pytest.raises(ValueError, match="Unknown label type: continuous"):
        MultiSOMClassifier(2, 2).fit(X, np.linspace(0, 1, len(X)))
    with pytest.raises(NotFittedError, match="not fitted"):
        MultiSOMClassifier().predict(X)
    clf = MultiSOMClassifier(2, 2, phases=EpochSchedule(2), random_state=0).fit(X, y)
    with pytest.raises(ValueError, match="X has 5 features, but MultiSOMClassifier is "
                       "expecting 2"):
        clf.predict(np.ones((3, 5)))
    with pytest.raises(ValueError, match="not trained on"):
        clf.relabel(X, np.where(y == "a", "a", "z"))


def test_params_follow_scikit_learn_conventions():
    clf = MultiSOMClassifier(3, 5, labeling="separate", random_state=1)
    p = clf.get_params()
    assert p["xdim"] == 3 and p["labeling"] == "separate" and p["random_state"] == 1
    clone = MultiSOMClassifier(**p)
    assert clone.get_params() == p
    assert clf.set_params(xdim=4) is clf and clf.xdim == 4
    with pytest.raises(ValueError, match="Invalid parameter"):
        clf.set_params(n_maps=2)
