"""replica's estimators are scikit-learn estimators: its own test suite and its tools work on them.

``check_estimator``'s checks run one by one on the MSOM classifier, LVQ1, the SOM (as a
clusterer and transformer) and the Table 3.1 backpropagation network; then
``cross_val_score``, a ``Pipeline`` and ``GridSearchCV`` on each classifier.
"""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.model_selection import GridSearchCV, cross_val_score
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.estimator_checks import parametrize_with_checks

from replica.learning.baselines import LVQ1Classifier, backprop_classifier
from replica.learning.msom import MultiSOMClassifier
from replica.learning.som import SOM

#: checks an estimator cannot pass by the thesis's definition, with the reason
EXPECTED_FAILED = {
    "SOM()": {
        "check_clustering": "the default 6x4 map partitions the check's 3 blobs of 50 points "
                            "into up to 24 Voronoi cells, so its adjusted Rand index against "
                            "the 3 blobs is below the check's 0.4; a 3x1 map passes (below)",
    },
}


pytestmark = pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")


def _expected_failed(est):
    return EXPECTED_FAILED.get(repr(est), {})


@parametrize_with_checks(
    [MultiSOMClassifier(3, 3), LVQ1Classifier(), SOM(), SOM(3, 1),
     backprop_classifier(max_iter=20)["mlp"]],
    expected_failed_checks=_expected_failed)
def test_scikit_learn_checks(estimator, check):
    check(estimator)


def _problem(seed=0, n=120):
    rng = np.random.default_rng(seed)
    X = np.vstack([rng.normal(size=(n, 2)), rng.normal(size=(n, 2)) + [2.5, 0.0]])
    return X, np.repeat(["a", "b"], n)


CLASSIFIERS = {
    "msom": (MultiSOMClassifier(3, 3, random_state=0), {"xdim": [2, 3]}),
    "lvq1": (LVQ1Classifier(random_state=0, n_epochs=5), {"alpha": [0.01, 0.05]}),
    "bp": (backprop_classifier(random_state=0, max_iter=30),
           {"mlp__hidden_layer_sizes": [(4,), (8,)]}),
}


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_cross_val_score(name):
    est, _ = CLASSIFIERS[name]
    X, y = _problem()
    scores = cross_val_score(est, X, y, cv=3)
    assert scores.shape == (3,)
    # Bayes accuracy of two unit Gaussians 2.5 apart: Phi(1.25) = 0.89
    assert np.all(scores > 0.75), scores
    np.testing.assert_array_equal(scores, cross_val_score(est, X, y, cv=3))  # seeded


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_pipeline_predict_and_score(name):
    est, _ = CLASSIFIERS[name]
    X, y = _problem()
    Xt, yt = _problem(seed=1)
    pipe = make_pipeline(StandardScaler(), clone(est)).fit(X, y)
    pred = pipe.predict(Xt)
    assert set(pred) <= {"a", "b"} and len(pred) == len(Xt)
    assert pipe.score(Xt, yt) == pytest.approx(np.mean(pred == yt))
    assert pipe.score(Xt, yt) > 0.8


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_grid_search(name):
    est, grid = CLASSIFIERS[name]
    X, y = _problem()
    search = GridSearchCV(est, grid, cv=3).fit(X, y)
    assert set(search.cv_results_["params"][0]) == set(grid)
    assert len(search.cv_results_["mean_test_score"]) == 2
    key = next(iter(grid))
    assert search.best_params_[key] in grid[key]
    assert search.score(X, y) > 0.8


def test_som_as_clusterer_and_transformer():
    X, _ = _problem()
    som = SOM(3, 2, random_state=0)
    winners = som.fit_predict(X)
    np.testing.assert_array_equal(winners, som.labels_)
    np.testing.assert_array_equal(winners, som.predict(X))
    D = som.transform(X)
    assert D.shape == (len(X), 6)
    np.testing.assert_array_equal(np.argmin(D, axis=1), winners)
    np.testing.assert_allclose(D[np.arange(len(X)), winners], som.winner_distances(X)[1])
    assert som.score(X) == pytest.approx(-som.quantization_error(X))
    assert list(som.get_feature_names_out()) == [f"som{i}" for i in range(6)]
    # a refit forgets an earlier calibration
    som.label(X, np.zeros(len(X)))
    assert hasattr(som, "label_index_")
    som.fit(X)
    assert not hasattr(som, "label_index_")
