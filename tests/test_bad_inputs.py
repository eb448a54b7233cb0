"""Bad input gives a clear error at the public entry points: the exception type and a phrase
of its message that names the argument."""

from __future__ import annotations

import numpy as np
import pytest

from replica import qlearning
from replica._validation import check_random_state, check_seed_key
from replica.agent import LocationRegions, QLearner, SOMFeatures
from replica.metrics import rates
from replica.som import SOM
from replica.sompak import read_cod, read_dat, write_dat
from replica.zebra import ControlParams

NAN = float("nan")
INF = float("inf")


def _som():
    return SOM(6, 4).set_codebook(np.random.default_rng(0).normal(size=(24, 3)))


CASES = [
    # seeds
    ("seed -1", lambda: check_random_state(-1), ValueError, "non-negative int, got -1"),
    ("seed float", lambda: check_random_state(1.7), TypeError, "got float 1.7"),
    ("seed bool", lambda: check_random_state(True), TypeError, "got bool True"),
    ("seed str", lambda: check_random_state("7"), TypeError, "got str '7'"),
    ("seed key empty", lambda: check_seed_key([]), ValueError, "non-empty sequence"),
    ("seed key float", lambda: check_seed_key([1, 2.5]), TypeError, "got float 2.5"),
    ("seed key negative", lambda: check_seed_key((3, -2)), ValueError, "got -2"),
    ("SOM seed -1", lambda: SOM(2, 2, random_state=-1).fit(np.ones((3, 2))), ValueError,
     "random_state must be a non-negative int"),
    ("SOM seed float", lambda: SOM(2, 2, random_state=0.5).fit(np.ones((3, 2))), TypeError,
     "random_state must be"),
    # Q-learning functions
    ("boltzmann NaN q", lambda: qlearning.boltzmann_probabilities([0.0, NAN], 1.0), ValueError,
     "NaN or infinite action values"),
    ("boltzmann inf q", lambda: qlearning.boltzmann_probabilities([0.0, -INF], 1.0),
     ValueError, "NaN or infinite"),
    ("boltzmann empty", lambda: qlearning.boltzmann_probabilities([], 1.0), ValueError,
     "at least one action value"),
    ("boltzmann T 0", lambda: qlearning.boltzmann_probabilities([0.0], 0.0), ValueError,
     "temperature must be a positive finite number"),
    ("boltzmann T NaN", lambda: qlearning.boltzmann_probabilities([0.0], NAN), ValueError,
     "temperature must be a positive finite number"),
    ("boltzmann T inf", lambda: qlearning.boltzmann_probabilities([0.0], INF), ValueError,
     "temperature must be a positive finite number"),
    ("learning rate NaN n", lambda: qlearning.learning_rate(0.5, 300, [NAN]), ValueError,
     "n must be finite update counts"),
    ("learning rate negative n", lambda: qlearning.learning_rate(0.5, 300, -1), ValueError,
     "n must be finite update counts"),
    ("learning rate NaN alpha0", lambda: qlearning.learning_rate(NAN, 300, 1), ValueError,
     "alpha0 must be a positive finite number"),
    ("learning rate tau 0", lambda: qlearning.learning_rate(0.5, 0, 1), ValueError,
     "tau must be a positive finite number"),
    ("moving average window 0", lambda: qlearning.moving_average([1.0, 2.0], 0), ValueError,
     "window must be a positive int"),
    ("moving average window float", lambda: qlearning.moving_average([1.0], 2.5), ValueError,
     "window must be a positive int"),
    ("moving average 2-D", lambda: qlearning.moving_average(np.ones((2, 2)), 2), ValueError,
     "x must be 1-D"),
    # the chapter 5 learner
    ("update NaN reward", lambda: QLearner(4, 3).update(0, 0, NAN, 1, False), ValueError,
     "reward must be a finite number"),
    ("update state -1", lambda: QLearner(4, 3).update(-1, 0, -1.0, 1, False), ValueError,
     r"state must be an int in \[0, 4\), got -1"),
    ("update state too large", lambda: QLearner(4, 3).update(4, 0, -1.0, 1, False),
     ValueError, r"state must be an int in \[0, 4\)"),
    ("update action 3", lambda: QLearner(4, 3).update(0, 3, -1.0, 1, False), ValueError,
     r"action must be an int in \[0, 3\)"),
    ("update next_state 9", lambda: QLearner(4, 3).update(0, 0, -1.0, 9, False), ValueError,
     r"next_state must be an int in \[0, 4\)"),
    ("update float state", lambda: QLearner(4, 3).update(1.0, 0, -1.0, 1, False), ValueError,
     "state must be an int"),
    ("update no next_state", lambda: QLearner(4, 3).update(0, 0, -1.0, None, False),
     ValueError, "needs its next_state"),
    ("choose state -1", lambda: QLearner(4, 3).choose(-1, np.random.default_rng(0)),
     ValueError, r"state must be an int in \[0, 4\)"),
    ("alpha rule", lambda: QLearner(4, 3, alpha_rule="visit"), ValueError,
     "alpha_rule must be 'pair'"),
    ("som features wrong dim", lambda: SOMFeatures(SOM(2, 2).set_codebook(np.ones((4, 2)))),
     ValueError, "codebook has shape"),
    ("som features NaN scale", lambda: SOMFeatures(_som(), scale=[1.0, NAN, 1.0]), ValueError,
     "scale must be 3 positive finite numbers"),
    ("som features torque shape", lambda: SOMFeatures(_som())(np.zeros(2)), ValueError,
     "torque must be 3 finite numbers"),
    ("som features NaN torque", lambda: SOMFeatures(_som())([0.0, NAN, 0.0]), ValueError,
     "torque must be 3 finite numbers"),
    ("regions NaN location", lambda: LocationRegions()([0.0, NAN, 0.0]), ValueError,
     "location must be 3 finite numbers"),
    ("regions short location", lambda: LocationRegions()([0.0, 0.0]), ValueError,
     "location must be 3 finite numbers"),
    ("regions unsorted", lambda: LocationRegions(thresholds=(0.002, -0.002)), ValueError,
     "thresholds must be increasing"),
    ("regions NaN threshold", lambda: LocationRegions(thresholds=(NAN, 0.002)), ValueError,
     "thresholds must be increasing finite numbers"),
    ("regions NaN frame", lambda: LocationRegions(frame_yaw_deg=NAN), ValueError,
     "frame_yaw_deg must be a finite number"),
]


def _file(text):
    import tempfile
    from pathlib import Path

    f = Path(tempfile.mkdtemp()) / "bad.txt"
    f.write_text(text)
    return f


CASES += [
    ("SOM gaussian radius 0", lambda: SOM(2, 2, neighborhood="gaussian", phases=[(10, 0.1, 0)])
     .fit(np.ones((3, 2))), ValueError, "every Phase.radius must be > 0"),
    ("SOM huge data", lambda: _som().distances(np.full((1, 3), 1e200)), ValueError,
     "too large for the distance computation"),
    ("SOM huge data winners", lambda: _som().winners(np.full((1, 3), 1e200)), ValueError,
     "too large for the distance computation"),
    ("dat dimension 0", lambda: read_dat(_file("0\n1 2\n")), ValueError,
     r"line 1: the dimension must be >= 1, got 0"),
    ("dat dimension -2", lambda: read_dat(_file("-2\n1 2\n")), ValueError,
     "the dimension must be >= 1, got -2"),
    ("dat dimension text", lambda: read_dat(_file("two\n1 2\n")), ValueError,
     "bad.txt: line 1: the dimension must be an integer, got 'two'"),
    ("dat short line after a comment", lambda: read_dat(_file("2\n# c\n1 2\n3\n")),
     ValueError, "line 4 has 1 fields, expected 2"),
    ("dat nan", lambda: read_dat(_file("2\n1 nan\n")), ValueError,
     "line 2 has a NaN or infinite component"),
    ("dat inf", lambda: read_dat(_file("2\ninf 1\n")), ValueError, "NaN or infinite"),
    ("dat no vectors", lambda: read_dat(_file("2\n")), ValueError, "no data vectors"),
    ("dat header too small", lambda: read_dat(_file("2\n1 2 3\n4 5 6\n")), ValueError,
     "the header gives dimension 2, but every line has 3 numbers"),
    ("dat binary", lambda: read_dat(_file_bytes(b"\xff\xfe\x00")), ValueError,
     "not a text file"),
    ("cod xdim float", lambda: read_cod(_file("2 hexa 2.5 2 bubble\n1 2\n")), ValueError,
     "xdim must be an integer, got '2.5'"),
    ("cod ydim 0", lambda: read_cod(_file("2 hexa 2 0 bubble\n")), ValueError,
     "ydim must be >= 1, got 0"),
    ("cod topology", lambda: read_cod(_file("2 hex 1 1 bubble\n1 2\n")), ValueError,
     "unknown topology/neighbourhood 'hex'/'bubble'"),
    ("cod too few units", lambda: read_cod(_file("2 rect 2 2 bubble\n1 2\n3 4\n")),
     ValueError, "a 2x2 map needs 4 codebook lines, the file has 2"),
    ("cod short header", lambda: read_cod(_file("2 rect 2\n")), ValueError,
     "header must be 'dim topology xdim ydim neighbourhood'"),
    ("write nan", lambda: write_dat(_file(""), [[1.0, NAN]]), ValueError,
     "NaN or infinite values, which SOM_PAK cannot read"),
    ("write newline label", lambda: write_dat(_file(""), [[1.0]], labels=["a\nb"]),
     ValueError, "labels\\[0\\] must be a non-empty string on one line"),
    ("write empty label", lambda: write_dat(_file(""), [[1.0]], labels=[" "]), ValueError,
     "must be a non-empty string"),
    ("write label count", lambda: write_dat(_file(""), [[1.0]], labels=["a", "b"]),
     ValueError, "labels must have 1 entries, got 2"),
    ("write 1-D", lambda: write_dat(_file(""), [1.0, 2.0]), ValueError, "X must be 2-D"),
]


def _file_bytes(data):
    f = _file("")
    f.write_bytes(data)
    return f


def _peg():
    from replica import peg2d
    return peg2d, peg2d.PegHole()


def _qual():
    from replica import qualitative
    return qualitative, qualitative.QualitativeTask()


CASES += [
    ("control float cycles", lambda: ControlParams(sense_cycles=55.0), TypeError,
     "sense_cycles counts control cycles: it must be an int, got float"),
    ("control bool cycles", lambda: ControlParams(pause_cycles=True), TypeError,
     "it must be an int, got bool"),
    ("control NaN gain", lambda: ControlParams(force_gain=NAN), ValueError,
     "force_gain must be a finite number"),
    ("control inf step", lambda: ControlParams(step_length=INF), ValueError,
     "step_length must be a finite number"),
    ("peg NaN tilt contacts", lambda: _peg()[0].contacts(_peg()[1], NAN, (0.0, 0.0)),
     ValueError, "the pose must be finite"),
    ("peg NaN tilt penetration", lambda: _peg()[0].penetration_area(_peg()[1], NAN, (0, 0)),
     ValueError, "the pose must be finite"),
    ("peg NaN corner", lambda: _peg()[0].contacts(_peg()[1], 0.1, (NAN, 0.0)), ValueError,
     "the pose must be finite"),
    ("peg corner shape", lambda: _peg()[0].contacts(_peg()[1], 0.1, (0.0, 0.0, 1.0)),
     ValueError, "BL must be a point"),
    ("peg tilt text", lambda: _peg()[0].contacts(_peg()[1], "a", (0.0, 0.0)), TypeError,
     "theta must be one number"),
    ("region map NaN alpha", lambda: _qual()[0].region_map(_qual()[1], [0.0], [1.0], NAN),
     ValueError, "alpha must be a finite number"),
    ("region map NaN X", lambda: _qual()[0].region_map(_qual()[1], [NAN], [1.0], 0.1),
     ValueError, "X and Y must be finite"),
    ("rates empty", lambda: rates([], [], ["p1"]), ValueError, "no samples"),
    ("rates length", lambda: rates(["p1"], ["p1", "p2"], ["p1"]), ValueError,
     "of one length"),
]


def _many_symbols(n):
    from replica.gridworld import SensorMapping
    g = (np.arange(25).reshape(5, 5) % n).astype(int)
    g[2, 2] = -1
    return SensorMapping("many", g, tuple("ABCDEFGHIJKL"[:n]))


def _scene(**kw):
    from replica.zebra import Scene
    return Scene(**kw)


CASES += [
    ("best fixed policy 8 symbols",
     lambda: __import__("replica.gridworld", fromlist=["x"]).best_fixed_policy(
         _many_symbols(8)), ValueError, "limited to 7 symbols"),
    ("best fixed policy max_steps", lambda: __import__("replica.gridworld", fromlist=["x"])
     .best_fixed_policy(_many_symbols(2), max_steps=0), ValueError, "max_steps must be"),
    ("scene NaN timestep", lambda: _scene(timestep=NAN), ValueError,
     "Scene.timestep must be a finite number"),
    ("scene NaN control rate", lambda: _scene(control_hz=NAN), ValueError,
     "Scene.control_hz must be a finite number"),
    ("scene NaN hole yaw", lambda: _scene(hole_yaw_deg=NAN), ValueError,
     "Scene.hole_yaw_deg must be a finite number"),
    ("scene NaN contact time constant", lambda: _scene(contact_timeconst=NAN), ValueError,
     "Scene.contact_timeconst must be a finite number"),
    ("scene short hole_xy", lambda: _scene(hole_xy=(0.36,)), ValueError,
     "hole_xy must be two finite numbers"),
    ("scene inf peg size", lambda: _scene(peg_size=INF), ValueError,
     "peg_size must be a finite number or None"),
    ("SOM label NaN", lambda: SOM(2, 1).set_codebook([[0.0], [1.0]]).label(
        [[0.0], [1.0]], [0.0, NAN]), ValueError, "NaN or infinite labels"),
    ("SOM label None", lambda: SOM(2, 1).set_codebook([[0.0], [1.0]]).label(
        [[0.0], [1.0]], np.array(["a", None], dtype=object)), ValueError, "missing labels"),
]


def _env(**kw):
    from replica.zebra import PegInHoleEnv
    return PegInHoleEnv(**kw)


def _datasets():
    from replica import datasets
    return datasets


def _figures():
    from replica import figures
    return figures


X2 = np.ones((4, 2))
CASES += [
    ("kohonen problem", lambda: _datasets().kohonen_two_class("medium", 2, 10), ValueError,
     "problem must be 'easy' or 'hard'"),
    ("kohonen d 0", lambda: _datasets().kohonen_two_class("easy", 0, 10), ValueError,
     "must be a positive integer"),
    ("kohonen n float", lambda: _datasets().kohonen_two_class("easy", 2, 2.5), ValueError,
     "must be a positive integer"),
    ("data file name", lambda: _datasets().fetch_file("iris"), ValueError,
     "name must be one of"),
    ("figures mode", lambda: _figures().figures_root("fast"), ValueError,
     "mode must be one of"),
    ("book run name", lambda: _figures().BookRun("intro", "smoke", 0), ValueError,
     "notebook name must start with chNN"),
    ("env timeout 0", lambda: _env(timeout=0.0), ValueError, "timeout must be positive"),
    ("env timeout NaN", lambda: _env(timeout=NAN), ValueError, "timeout must be positive"),
    ("env max_offset", lambda: _env(max_offset=0.01), ValueError,
     r"max_offset must lie in \[0, 0.006\] m"),
    ("env max_offset NaN", lambda: _env(max_offset=NAN), ValueError, "max_offset must lie in"),
    ("env max_yaw", lambda: _env(max_yaw_deg=20.0), ValueError,
     r"max_yaw_deg must lie in \[0, 14\]"),
    ("env action frame", lambda: _env(action_frame="tool"), ValueError,
     "action_frame must be 'hole' or 'base'"),
    ("env render mode", lambda: _env(render_mode="human"), ValueError,
     "render_mode must be None or one of"),
    ("env scene type", lambda: _env(scene="square"), TypeError, "scene must be a Scene"),
    ("env peg and scene", lambda: _env(scene=_scene(), peg="square"), ValueError,
     "give scene or peg, not both"),
    ("phase rlen 0", lambda: __import__("replica.som", fromlist=["x"]).Phase(0, 0.1, 2),
     ValueError, "Phase.rlen must be a positive integer"),
    ("phase alpha 2", lambda: __import__("replica.som", fromlist=["x"]).Phase(10, 2.0, 2),
     ValueError, r"Phase.alpha must be in \(0, 1\]"),
    ("phase radius NaN", lambda: __import__("replica.som", fromlist=["x"]).Phase(10, 0.1, NAN),
     ValueError, "Phase.radius must be a finite number"),
    ("epoch schedule 0", lambda: __import__("replica.som", fromlist=["x"]).EpochSchedule(0),
     ValueError, "epochs must be a positive number"),
    ("epoch schedule fraction", lambda: __import__("replica.som", fromlist=["x"])
     .EpochSchedule(5, ordering_fraction=1.0), ValueError, "ordering_fraction must lie in"),
    ("SOM xdim 0", lambda: SOM(0, 2).fit(X2), ValueError, "positive integer"),
    ("SOM topology", lambda: SOM(2, 2, topology="tri").fit(X2), ValueError,
     "topology must be one of"),
    ("SOM order", lambda: SOM(2, 2, order="sorted").fit(X2), ValueError,
     "order must be one of"),
    ("SOM dtype", lambda: SOM(2, 2, dtype="int8").fit(X2), ValueError,
     "dtype must be 'float32' or 'float64'"),
    ("SOM codebook rows", lambda: SOM(2, 2).set_codebook(np.ones((3, 2))), ValueError,
     "codebook must have 4 rows"),
    ("SOM label length", lambda: SOM(2, 1).set_codebook([[0.0], [1.0]]).label(
        [[0.0], [1.0]], ["a"]), ValueError, "y must be 1-D with 2 entries"),
    ("SOM ties", lambda: SOM(2, 1).set_codebook([[0.0], [1.0]]).label(
        [[0.0], [1.0]], ["a", "b"], ties="last"), ValueError, "ties must be"),
    ("SOM sparse", lambda: SOM(2, 2).fit(__import__("scipy.sparse", fromlist=["x"])
                                         .csr_matrix(X2)), TypeError, "dense data is required"),
    ("SOM activation sigma", lambda: _som().activations(np.zeros((1, 3)), sigma=0.0),
     ValueError, "sigma must be a positive finite number"),
    ("SOM unknown threshold", lambda: _som().unknown_state(np.zeros((1, 3)), -1.0),
     ValueError, "threshold must be a number >= 0"),
    ("SOM region tau", lambda: _som().region_map(np.zeros((2, 3)), ["a", "b"], tau=1.5),
     ValueError, r"tau must lie in \(0, 1\)"),
    ("q learner states 0", lambda: QLearner(0, 3), ValueError, "n_states"),
    ("q learner alpha_min", lambda: QLearner(4, 3, alpha_rule="trial", alpha_min=0.9),
     ValueError, "alpha_min must lie in"),
    ("q learner gamma", lambda: QLearner(4, 3, gamma=1.5), ValueError, "gamma"),
]


@pytest.mark.parametrize(("call", "exc", "phrase"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_bad_input_gives_a_clear_error(call, exc, phrase):
    with pytest.raises(exc, match=phrase):
        call()
