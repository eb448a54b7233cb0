"""The supervised baselines of thesis Table 3.1: LVQ1 and a backpropagation network.

Table 3.1 quotes, for the "easy" and "hard" two-class Gaussian problems (Sect. 3.2.3), the test
errors that Kohonen, Barna & Chrisley (1988), *Statistical pattern recognition with neural
networks: benchmarking studies*, obtained with LVQ and with backpropagation. The thesis says
(p. 31) that "in the backpropagation tests 8 nodes were used in the hidden layer ... with a number
of inputs equal to the dimensionality of the input vectors; the number of output vectors equals
the number of classes", and that "in LVQ, the number of processing units was chosen to be 5d".
The two classifiers here let the replica compute its own values beside the cited ones:

* :class:`LVQ1Classifier`: Kohonen's LVQ1 as in LVQ_PAK 3.1 (``eveninit``/``propinit`` followed
  by ``lvq1``), with ``5 d`` codebook vectors by default.
* :func:`backprop_classifier`: scikit-learn's ``MLPClassifier`` set up as that network, one
  hidden layer of 8 ``tanh`` units trained by backpropagation (Adam, mini-batches, 100 epochs)
  on standardised inputs.

:class:`LVQ1Classifier` is a scikit-learn classifier (``BaseEstimator``, ``ClassifierMixin``):
it passes ``sklearn.utils.estimator_checks.check_estimator`` and works in ``Pipeline``,
``cross_val_score`` and ``GridSearchCV``; ``random_state`` is an int, a
``numpy.random.Generator`` or ``None``, and the same seed gives identical predictions.

Example
-------
>>> import numpy as np
>>> from replica.learning.baselines import LVQ1Classifier, backprop_classifier
>>> rng = np.random.default_rng(0)
>>> X = np.vstack([rng.normal(size=(500, 2)), rng.normal(size=(500, 2)) * 2 + [2.32, 0]])
>>> y = np.repeat([0, 1], 500)
>>> lvq = LVQ1Classifier(random_state=0).fit(X, y)
>>> lvq.codebook_.shape                                   # 5 d = 10 codebook vectors
(10, 2)
>>> bp = backprop_classifier(random_state=0).fit(X, y)
>>> bool(bp.score(X, y) > 0.75)
True
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from numbers import Integral

import numpy as np
from numba import njit
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.neural_network import MLPClassifier
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.validation import check_is_fitted, validate_data

from replica._validation import check_classifier_fit, check_number, check_random_state
from replica.learning._som_kernels import _winner

__all__ = ["LVQ1Classifier", "backprop_classifier"]


# ---------------------------------------------------------------------- shared checks
def _check_predict_X(est, X):
    check_is_fitted(est, "codebook_")
    return validate_data(est, X, reset=False, dtype=np.float64)


def _is_int(v) -> bool:
    return isinstance(v, Integral) and not isinstance(v, bool)


# ---------------------------------------------------------------------- LVQ1 kernels
@njit(cache=True, nogil=True)
def _lvq1_train(codebook, cb_label, data, label, order, alpha0):
    """LVQ1 (LVQ_PAK ``lvq1``), in place, one step per entry of ``order``.

    Step ``t`` of ``T`` takes ``x = data[order[t]]``, finds the winner ``c`` and, with
    ``alpha(t) = alpha0 (T - t) / T``, moves it by ``+alpha (x - m_c)`` when the classes agree and
    by ``-alpha (x - m_c)`` when they differ.
    """
    dim = codebook.shape[1]
    T = order.shape[0]
    for t in range(T):
        j = order[t]
        c, _ = _winner(codebook, data[j])
        alpha = alpha0 * (T - t) / T
        if cb_label[c] != label[j]:
            alpha = -alpha
        for k in range(dim):
            codebook[c, k] += alpha * (data[j, k] - codebook[c, k])


@njit(cache=True, nogil=True)
def _winners(codebook, data, out):
    for j in range(data.shape[0]):
        out[j] = _winner(codebook, data[j])[0]


def _knn_agrees(X, y_index, candidates, k):
    """True where the majority label of the ``k`` nearest *other* samples equals the sample's.

    A tie in the vote counts as disagreement.
    """
    n_classes = int(y_index.max()) + 1
    sq = np.einsum("ij,ij->i", X, X)
    out = np.empty(len(candidates), bool)
    k = min(k, len(X) - 1)
    for s in range(0, len(candidates), 256):
        idx = candidates[s:s + 256]
        d = sq[idx, None] - 2.0 * X[idx] @ X.T + sq[None, :]
        d[np.arange(len(idx)), idx] = np.inf  # leave the sample itself out
        nn = np.argpartition(d, k - 1, axis=1)[:, :k]
        votes = np.zeros((len(idx), n_classes), np.int64)
        np.add.at(votes, (np.repeat(np.arange(len(idx)), k), y_index[nn].ravel()), 1)
        own = votes[np.arange(len(idx)), y_index[idx]]
        votes[np.arange(len(idx)), y_index[idx]] = -1
        out[s:s + 256] = own > votes.max(axis=1)
    return out


# ---------------------------------------------------------------------- LVQ1
class LVQ1Classifier(ClassifierMixin, BaseEstimator):
    """Kohonen's LVQ1 with LVQ_PAK 3.1's initialisation and training rule.

    **Initialisation** (LVQ_PAK ``eveninit`` / ``propinit``). The codebook vectors of each class
    are training samples of that class drawn at random without replacement; a sample is accepted
    only if the majority of its ``knn`` nearest other training samples is of its own class (so the
    initial vectors lie inside their class regions). If a class has too few such samples, the
    rest are drawn from its remaining samples. ``allocation="even"`` gives every class the same
    number of vectors (``eveninit``; the remainder of an uneven split goes to the first classes in
    sorted order), ``"proportional"`` splits them by class frequency (``propinit``; at least one
    per class).

    **Training** (LVQ_PAK ``lvq1``). ``T = n_steps`` sequential steps; step ``t`` takes a sample
    ``x`` of class ``y``, finds the nearest codebook vector ``m_c`` (Euclidean), and with the
    linearly decreasing learning rate ``alpha(t) = alpha0 (1 - t / T)`` updates::

        m_c <- m_c + alpha(t) (x - m_c)    if class(m_c) == y
        m_c <- m_c - alpha(t) (x - m_c)    otherwise

    All other vectors stay put. Samples are presented in a fresh random permutation of the
    training set every epoch (LVQ_PAK's ``-rand`` option).

    **Classification**: the class of the nearest codebook vector.

    Parameters
    ----------
    n_codebooks : int or str, default "5d"
        Total number of codebook vectors. A string ``"<k>d"`` means ``k * n_features``, rounded
        (the thesis: "the number of processing units was chosen to be 5d"); raised to the number
        of classes if smaller. A class with fewer training samples than its share gets one
        vector per sample. Ignored when ``n_codebooks_per_class`` is given (which raises if a
        class has fewer samples than vectors asked for).
    n_codebooks_per_class : int, sequence of int or None, default None
        Vectors per class: one int for every class, or one count per class in the sorted order
        of ``classes_``. Overrides ``n_codebooks`` and ``allocation``.
    alpha : float, default 0.03
        Initial learning rate ``alpha0``; LVQ_PAK advises values well below 0.1 for ``lvq1``.
    n_steps : int or None, default None
        Training length ``T``. ``None`` means ``n_epochs`` passes over the training set.
    n_epochs : float, default 50
        Training length in epochs when ``n_steps`` is None (``T = round(n_epochs * n_samples)``).
        The LVQ_PAK / SOM Toolbox rule of thumb, "30-50 times the number of codebook vectors",
        would be well under one epoch here (500 steps for 10 vectors and 4000 samples). On the
        Table 3.1 problems the test error of LVQ1 is flat from about 5 epochs to 200; 50 epochs
        is a safe margin and costs about 0.1 s for 4000 samples.
    allocation : {"even", "proportional"}, default "even"
        How ``n_codebooks`` is split between classes (``eveninit`` or ``propinit``).
    knn : int, default 5
        Neighbours of the initialisation check (LVQ_PAK's ``-knn 5``); 0 disables it.
    random_state : int, numpy.random.Generator or None
        Seed of the initial vectors and of the sample order.

    Attributes
    ----------
    classes_ : ndarray, shape (n_classes,)
        Sorted class labels.
    codebook_ : ndarray, shape (n_codebooks, n_features)
        Trained codebook vectors, grouped by class.
    codebook_labels_ : ndarray, shape (n_codebooks,)
        The class label of every codebook vector (values from ``classes_``).
    n_features_in_ : int
    n_steps_ : int
        The training length actually used.
    """

    def __init__(
        self,
        n_codebooks: int | str = "5d",
        *,
        n_codebooks_per_class: int | Sequence[int] | None = None,
        alpha: float = 0.03,
        n_steps: int | None = None,
        n_epochs: float = 50,
        allocation: str = "even",
        knn: int = 5,
        random_state=None,
    ):
        self.n_codebooks = n_codebooks
        self.n_codebooks_per_class = n_codebooks_per_class
        self.alpha = alpha
        self.n_steps = n_steps
        self.n_epochs = n_epochs
        self.allocation = allocation
        self.knn = knn
        self.random_state = random_state

    # ------------------------------------------------------------------ parameters
    def _validate(self):
        check_number(self.alpha, "alpha", low=0, high=1, low_open=True)
        if self.n_steps is not None and (not _is_int(self.n_steps) or self.n_steps < 1):
            raise ValueError(f"n_steps must be a positive int or None, got {self.n_steps!r}")
        if self.n_steps is None:
            check_number(self.n_epochs, "n_epochs", low=0, low_open=True)
        if self.allocation not in ("even", "proportional"):
            raise ValueError(
                f"allocation must be 'even' or 'proportional', got {self.allocation!r}")
        if not _is_int(self.knn) or self.knn < 0:
            raise ValueError(f"knn must be a non-negative int, got {self.knn!r}")

    def _total_codebooks(self, n_features, n_classes):
        n = self.n_codebooks
        if isinstance(n, str):
            m = re.fullmatch(r"\s*(\d+(?:\.\d*)?)\s*d\s*", n)
            if m is None:
                raise ValueError(
                    f"n_codebooks must be a positive int or a string like '5d' "
                    f"(5 x n_features), got {n!r}")
            n = int(round(float(m.group(1)) * n_features))
        elif not _is_int(n) or n < 1:
            raise ValueError(
                f"n_codebooks must be a positive int or a string like '5d', got {n!r}")
        return max(int(n), n_classes)

    def _per_class(self, counts, n_features):
        """Codebook vectors per class (array aligned with ``classes_``)."""
        n_classes = len(counts)
        per = self.n_codebooks_per_class
        if per is not None:
            if _is_int(per):
                per = np.full(n_classes, per, np.int64)
            else:
                per = np.asarray(per)
                if per.shape != (n_classes,) or per.dtype.kind not in "iu":
                    raise ValueError(
                        f"n_codebooks_per_class must be an int or {n_classes} ints (one per "
                        f"class), got {self.n_codebooks_per_class!r}")
                per = per.astype(np.int64)
            if np.any(per < 1):
                raise ValueError(
                    f"n_codebooks_per_class must be >= 1 for every class, got {per.tolist()}")
        else:
            total = self._total_codebooks(n_features, n_classes)
            if self.allocation == "even":
                per = np.full(n_classes, total // n_classes, np.int64)
                per[: total % n_classes] += 1
            else:
                # largest remainder, at least one vector per class
                share = (total - n_classes) * counts / counts.sum()
                per = 1 + np.floor(share).astype(np.int64)
                rest = total - per.sum()
                per[np.argsort(-(share - np.floor(share)), kind="stable")[:rest]] += 1
            # initial vectors are drawn from a class's samples without replacement, so a class
            # smaller than its share gets one vector per sample
            per = np.minimum(per, counts)
        too_many = per > counts
        if np.any(too_many):
            k = int(np.argmax(too_many))
            raise ValueError(
                f"class index {k} has {counts[k]} training samples but needs {per[k]} codebook "
                f"vectors; lower n_codebooks or n_codebooks_per_class")
        return per

    # ------------------------------------------------------------------ training
    def _init_codebook(self, X, y_index, per, rng):
        rows = []
        for c, need in enumerate(per):
            members = rng.permutation(np.flatnonzero(y_index == c))
            if self.knn == 0:
                rows.append(members[:need])
                continue
            chosen = []
            rejected = []
            for s in range(0, len(members), max(4 * int(need), 64)):
                batch = members[s:s + max(4 * int(need), 64)]
                ok = _knn_agrees(X, y_index, batch, self.knn)
                chosen.extend(batch[ok][: need - len(chosen)].tolist())
                rejected.extend(batch[~ok].tolist())
                if len(chosen) == need:
                    break
            if len(chosen) < need:  # too few samples inside the class region
                chosen.extend(rejected[: need - len(chosen)])
            rows.append(np.asarray(chosen, np.int64))
        idx = np.concatenate(rows)
        return np.array(X[idx], dtype=np.float64), np.repeat(np.arange(len(per)), per)

    def _order(self, n, T, rng):
        n_epochs = -(-T // n)
        return np.concatenate([rng.permutation(n) for _ in range(n_epochs)])[:T].astype(np.int64)

    def fit(self, X, y) -> LVQ1Classifier:
        """Initialise the codebook from class samples, then run ``n_steps_`` LVQ1 steps."""
        self._validate()
        X, _, classes, y_index = check_classifier_fit(self, X, y)
        rng = check_random_state(self.random_state)
        counts = np.bincount(y_index, minlength=len(classes))
        per = self._per_class(counts, X.shape[1])
        codebook, cb_index = self._init_codebook(X, y_index, per, rng)
        T = self.n_steps if self.n_steps is not None else max(
            1, int(round(self.n_epochs * len(X))))
        order = self._order(len(X), T, rng)
        data = np.ascontiguousarray(X, dtype=np.float64)
        _lvq1_train(codebook, cb_index, data, y_index, order, float(self.alpha))
        if not np.all(np.isfinite(codebook)):
            raise FloatingPointError("LVQ1 training produced non-finite codebook vectors")
        self.classes_ = classes
        self.codebook_ = codebook
        self.codebook_index_ = cb_index
        self.codebook_labels_ = classes[cb_index]
        self.n_steps_ = T
        return self

    def winners(self, X) -> np.ndarray:
        """Index of the nearest codebook vector for every row of ``X`` (ties: lowest index)."""
        X = _check_predict_X(self, X)
        out = np.empty(len(X), np.int64)
        _winners(self.codebook_, np.ascontiguousarray(X, dtype=np.float64), out)
        return out

    def predict(self, X) -> np.ndarray:
        """Class label of the nearest codebook vector for every row of ``X``."""
        winners = self.winners(X)
        return self.codebook_labels_[winners]


# ---------------------------------------------------------------------- backpropagation
def backprop_classifier(random_state=None, **params) -> Pipeline:
    """The backpropagation network of Table 3.1, as scikit-learn's ``MLPClassifier``.

    One hidden layer of 8 ``tanh`` units (Kohonen et al. 1988 used 8), trained by
    backpropagation of the cross-entropy with Adam (learning rate 0.01, mini-batches of 100)
    for a fixed 100 epochs (no early stopping, no L2 penalty), on inputs standardised with the
    training set's mean and standard deviation. ``params`` override the ``MLPClassifier``
    settings (for example ``max_iter=50``); ``random_state`` (an int or None) seeds the
    initial weights and the mini-batch order.

    scikit-learn's network has one logistic output for two classes where a softmax over two
    outputs would be the literal reading; the two are the same model (the softmax depends only
    on the difference of its two inputs) and the same loss. Running the fixed epochs to the
    end, ``fit`` warns (``ConvergenceWarning``) that the optimiser was stopped by ``max_iter``:
    that is the protocol, not a failure.
    """
    settings = dict(hidden_layer_sizes=(8,), activation="tanh", solver="adam",
                    learning_rate_init=0.01, batch_size=100, max_iter=100, alpha=0.0,
                    tol=0.0, n_iter_no_change=100, shuffle=True)
    settings.update(params)
    settings["n_iter_no_change"] = max(settings["n_iter_no_change"], settings["max_iter"])
    return Pipeline([("standardize", StandardScaler()),
                     ("mlp", MLPClassifier(random_state=random_state, **settings))])
