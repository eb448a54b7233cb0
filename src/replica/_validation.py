"""Input checks shared by the algorithms: clear messages that name the argument."""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np


def check_number(value, name: str, *, low: float | None = None, high: float | None = None,
                 low_open: bool = False, high_open: bool = False,
                 integer: bool = False) -> float | int:
    """``value`` as a finite number (an int with ``integer``) within ``[low, high]`` (an end
    is open with ``low_open``/``high_open``; None: unbounded). A bool, a string or another
    type is a ``TypeError``; NaN, infinity or a value out of range a ``ValueError``. Every
    message names ``name``, the value it got and what it expects."""
    kind = "an int" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, Integral if integer else Real):
        raise TypeError(f"{name} must be {kind}, got {type(value).__name__} {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    lo_ok = low is None or (value > low if low_open else value >= low)
    hi_ok = high is None or (value < high if high_open else value <= high)
    if not (lo_ok and hi_ok):
        left = "(" if low_open or low is None else "["
        right = ")" if high_open or high is None else "]"
        span = (f"{left}{'-inf' if low is None else low}, "
                f"{'inf' if high is None else high}{right}")
        raise ValueError(f"{name} must lie in {span}, got {value!r}")
    return int(value) if integer else float(value)


def as_finite_2d(X, name: str = "X") -> np.ndarray:
    """``X`` as a non-empty 2-D float array of finite numbers, else a ``ValueError`` saying why."""
    try:
        arr = np.asarray(X, dtype=float) if not (
            isinstance(X, np.ndarray) and X.dtype in (np.float32, np.float64)) else X
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {type(X).__name__}: {exc}") from None
    if arr.ndim != 2:
        raise ValueError(f"{name} must be 2-D (n_samples, n_features), got shape {arr.shape}")
    if arr.shape[0] == 0 or arr.shape[1] == 0:
        raise ValueError(f"{name} is empty: shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = int(np.sum(~np.isfinite(arr)))
        raise ValueError(f"{name} contains {bad} NaN or infinite value(s)")
    return arr


def check_random_state(random_state, name: str = "random_state") -> np.random.Generator:
    """A ``numpy.random.Generator`` from a non-negative int seed, a Generator, or ``None``
    (fresh entropy); a float, a bool or a negative int is refused, naming ``name``."""
    if isinstance(random_state, np.random.Generator):
        return random_state
    if random_state is None:
        return np.random.default_rng()
    return np.random.default_rng(check_seed(random_state, name))


def check_seed(seed, name: str = "seed") -> int:
    """``seed`` as a non-negative int, else a ``TypeError``/``ValueError`` naming ``name``."""
    if isinstance(seed, bool) or not isinstance(seed, Integral):
        raise TypeError(f"{name} must be a non-negative int or a numpy.random.Generator, got "
                        f"{type(seed).__name__} {seed!r}")
    if seed < 0:
        raise ValueError(f"{name} must be a non-negative int, got {seed}")
    return int(seed)


def check_seed_key(seed, name: str = "seed") -> list[int]:
    """A seed given as a non-negative int or a sequence of them, as a list of ints."""
    items = list(seed) if isinstance(seed, list | tuple | np.ndarray) else [seed]
    if not items:
        raise ValueError(f"{name} must be a non-negative int or a non-empty sequence of them")
    return [check_seed(s, name) for s in items]


def check_classifier_fit(est, X, y):
    """``(X, y, classes, y_index)`` for a classifier's ``fit``: scikit-learn's checks of ``X``
    and ``y`` together (setting ``n_features_in_``), discrete targets, at least two classes."""
    from sklearn.utils.multiclass import check_classification_targets
    from sklearn.utils.validation import validate_data

    X, y = validate_data(est, X, y, dtype=np.float64)
    check_classification_targets(y)
    classes, y_index = np.unique(y, return_inverse=True)
    if len(classes) < 2:
        raise ValueError(f"y holds 1 class ({classes.tolist()[0]!r}); a classifier needs "
                         "at least 2")
    return X, y, classes, y_index.astype(np.int64)
