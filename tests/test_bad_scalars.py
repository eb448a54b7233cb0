"""Hypothesis-driven bad scalars at the public boundary: for every scalar argument in
:data:`SCALAR_ARGUMENTS`, a wrong value (a string, a bool, NaN, an infinity, a value out of
its range) is refused with a ``ValueError`` or ``TypeError`` raised by replica's (or
scikit-learn's) own checks, whose message names the argument."""

from __future__ import annotations

import math
import traceback

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st


def _qparams(**kw):
    from replica.learning import QParams
    return QParams(**kw)


def _control(**kw):
    from replica.tasks.zebra import ControlParams
    return ControlParams(**kw)


def _scene(**kw):
    from replica.tasks.zebra import Scene
    return Scene(**kw)


def _sensor(**kw):
    from replica.tasks.zebra import ForceSensor
    return ForceSensor(**kw)


def _lvq(**kw):
    from replica.learning import LVQ1Classifier
    rng = np.random.default_rng(0)
    return LVQ1Classifier(**kw).fit(rng.random((20, 2)), np.arange(20) % 2)


def _temperatures(**kw):
    from replica.learning import temperatures
    args = {"t_max": 75.0, "t_min": 0.5, "beta": 0.99, "n": 3, **kw}
    return temperatures(**args)


_X = np.random.default_rng(0).random((30, 2))


def _som(**kw):
    from replica.learning import SOM
    args = {"xdim": 2, "ydim": 2, "phases": [(50, 0.1, 1)], "random_state": 0, **kw}
    return SOM(**args).fit(_X)


def _msom(**kw):
    from replica.learning import MultiSOMClassifier
    args = {"xdim": 2, "ydim": 2, "random_state": 0, **kw}
    return MultiSOMClassifier(**args).fit(_X, np.arange(30) % 2)


def _regions(**kw):
    from replica.agent import LocationRegions
    return LocationRegions(**kw)


def _boltzmann(temperature):
    from replica.learning import boltzmann_probabilities
    return boltzmann_probabilities([0.0, 1.0], temperature)


#: (name, factory, argument, kind, valid range as (low, high, low open, high open)); the
#: factory takes the argument as a keyword. Kinds: "float" (refuses strings, bools, NaN,
#: infinities and values outside the range) and "int" (also refuses floats).
SCALAR_ARGUMENTS = [
    ("QParams", _qparams, "alpha0", "float", (0, 1, True, False)),
    ("QParams", _qparams, "tau", "float", (0, None, True, True)),
    ("QParams", _qparams, "gamma", "float", (0, 1, False, False)),
    ("QParams", _qparams, "t_min", "float", (0, 75.0, True, False)),
    ("QParams", _qparams, "beta", "float", (0, 1, False, False)),
    ("QParams", _qparams, "reward", "float", (None, None, True, True)),
    ("QParams", _qparams, "n_trials", "int", (1, None, False, True)),
    ("QParams", _qparams, "max_steps", "int", (1, None, False, True)),
    ("temperatures", _temperatures, "beta", "float", (0, 1, False, False)),
    ("temperatures", _temperatures, "t_min", "float", (0, 75.0, True, False)),
    ("boltzmann_probabilities", _boltzmann, "temperature", "float", (0, None, True, True)),
    ("ForceSensor", _sensor, "noise_lsb", "float", (0, None, False, True)),
    ("ForceSensor", _sensor, "force_lsb", "float", (0, None, True, True)),
    ("ForceSensor", _sensor, "torque_lsb", "float", (0, None, True, True)),
    ("ForceSensor", _sensor, "bits", "int", (4, 24, False, False)),
    ("LVQ1Classifier", _lvq, "alpha", "float", (0, 1, True, False)),
    ("LVQ1Classifier", _lvq, "n_epochs", "float", (0, None, True, True)),
    ("ControlParams", _control, "step_length", "float", (0, None, True, True)),
    ("ControlParams", _control, "sense_cycles", "int", (1, None, False, True)),
    ("Scene", _scene, "friction", "float", (0, 2, False, False)),
    ("Scene", _scene, "grasp_stiffness", "float", (0.1, 1000, False, False)),
    ("Scene", _scene, "impratio", "float", (1, None, False, True)),
    ("SOM", _som, "xdim", "int", (1, None, False, True)),
    ("SOM", _som, "ydim", "int", (1, None, False, True)),
    ("MultiSOMClassifier", _msom, "xdim", "int", (1, None, False, True)),
    ("LocationRegions", _regions, "n_angle_segments", "int", (1, None, False, True)),
]


def _outside(rng):
    """Values outside ``(low, high, low open, high open)``."""
    low, high, lo_open, hi_open = rng
    out = []
    if low is not None:
        out.append(st.floats(max_value=low, exclude_max=not lo_open, allow_nan=False,
                             allow_infinity=False))
    if high is not None:
        out.append(st.floats(min_value=high, exclude_min=not hi_open, allow_nan=False,
                             allow_infinity=False))
    return out


def bad_values(kind: str, rng) -> st.SearchStrategy:
    wrong = [st.text(max_size=4), st.booleans(), st.just(math.nan), st.just(math.inf),
             st.just(-math.inf), st.just([1.0]), st.none()]
    outside = _outside(rng)
    if kind == "int":
        wrong.append(st.floats(allow_nan=False, allow_infinity=False))
        outside = [s.map(lambda v: int(math.floor(v)) if v < 0 or v == 0 else int(v))
                   .filter(lambda v, rng=rng: _out_of_range(v, rng)) for s in outside]
    return st.one_of(*wrong, *outside)


def _out_of_range(v, rng):
    low, high, lo_open, hi_open = rng
    if low is not None and (v < low or (lo_open and v == low)):
        return True
    return high is not None and (v > high or (hi_open and v == high))


def _raised_by_a_check(exc: BaseException) -> bool:
    """Whether ``exc`` comes from replica's or scikit-learn's own code (its innermost frame),
    not from numpy, numba or the standard library."""
    frames = traceback.extract_tb(exc.__traceback__)
    return bool(frames) and ("/replica/" in frames[-1].filename
                             or "/sklearn/" in frames[-1].filename)


@pytest.mark.parametrize("name, factory, argument, kind, rng", SCALAR_ARGUMENTS,
                         ids=[f"{n}.{a}" for n, _, a, _, _ in SCALAR_ARGUMENTS])
@settings(max_examples=20, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.filter_too_much])
@given(data=st.data())
def test_a_bad_scalar_is_refused_naming_its_argument(name, factory, argument, kind, rng, data):
    value = data.draw(bad_values(kind, rng), label=argument)
    with pytest.raises((ValueError, TypeError)) as info:
        factory(**{argument: value})
    assert argument in str(info.value), (name, argument, value, str(info.value))
    assert _raised_by_a_check(info.value), (name, argument, value,
                                            traceback.format_exception(info.value)[-3:])
