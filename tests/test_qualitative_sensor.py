"""Unit tests of replica.tasks.qualitative.sensor: the force sensor of Sect. 4.5.4 and its 10x10
SOM."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from replica.experiments.ch4_qualitative import figure_4_37, figure_4_38  # noqa: E402
from replica.tasks import peg2d  # noqa: E402
from replica.tasks.qualitative.sensor import (  # noqa: E402
    N_CONTACTS,
    PERCEPTION_STATES,
    POSITIONAL_STATES,
    ForceSensor,
    confusion,
    perception_state,
    sample,
    sample_configurations,
    table_4_14,
    thesis_table_4_15,
    tilt_range,
    train_som,
    wrench,
)

SENSOR = ForceSensor()  # 2 kgf, reactions 0-5 kgf, tilts 0-45 degrees, clearance 1%
SINGLE = ("P1", "P2", "P4", "P5")
CONTACT = ("P1", "P2", "P3", "P4", "P5", "P6")
FLIP = np.array([-1.0, 1.0, -1.0])


def _weight_reading(theta, weight=2.0):
    """By hand: the weight (0, -W) at the centre, h/2 = 1 below the sensor on the peg axis."""
    return np.array([-weight * np.sin(theta), -weight * np.cos(theta), -weight * np.sin(theta)])


def _peg_frame(vec, theta):
    """A hole-frame vector (..., 2) in the sensor frame (x along the top edge, y the axis)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * vec[..., 0] + s * vec[..., 1], -s * vec[..., 0] + c * vec[..., 1]], -1)


# ---------------------------------------------------------------- Table 4.14
def test_table_4_14():
    t = table_4_14()
    assert isinstance(t, pd.DataFrame)
    assert list(t.index) == list(PERCEPTION_STATES)
    assert t.loc["P2", "positional states"] == "[S4,c2], [S5,c2], [S6,c2]"
    assert t.loc["P6", "contact state (Fig. 4.2)"] == "p6"
    assert t["contacts"].tolist() == [0, 1, 1, 2, 1, 1, 2]
    names = [n for v in POSITIONAL_STATES.values() for n in v]
    assert len(names) == len(set(names)) == 16
    for p, v in POSITIONAL_STATES.items():
        for n in v:
            assert perception_state(n) == p
    assert perception_state("[S6, c2, c3]") == "P6"
    with pytest.raises(ValueError, match="unknown positional state"):
        perception_state("[D]")


def test_thesis_table_4_15_columns_sum_to_100():
    t = thesis_table_4_15()
    assert list(t.columns) == list(PERCEPTION_STATES)
    assert list(t.index) == list(PERCEPTION_STATES) + ["None"]
    np.testing.assert_allclose(t.sum(axis=0).to_numpy(), 100.0)
    assert t.loc["P4", "P1"] == 5.3 and t.loc["P1", "P4"] == 6.7 and t.loc["P6", "P1"] == 4.0


# ---------------------------------------------------------------- the reading
@pytest.mark.parametrize("deg, expected", [(0.0, (0.0, -2.0, 0.0)),
                                           (30.0, (-1.0, -np.sqrt(3.0), -1.0))])
def test_p0_reads_the_weight(deg, expected):
    np.testing.assert_allclose(wrench(SENSOR, "P0", np.deg2rad(deg)), expected, atol=1e-12)
    X, _ = sample(SENSOR, "P0", 50, random_state=0)
    cfg = sample_configurations(SENSOR, "P0", 50, random_state=0)
    np.testing.assert_allclose(X, cfg["X"])
    np.testing.assert_allclose(X, _weight_reading(cfg["theta"]).T, atol=1e-12)
    np.testing.assert_allclose(np.hypot(X[:, 0], X[:, 1]), 2.0)


@pytest.mark.parametrize("state", CONTACT)
def test_zero_reactions_read_like_p0(state):
    lo, hi = tilt_range(SENSOR, state)
    for t in np.linspace(lo, hi, 5)[1:-1]:
        got = wrench(SENSOR, state, t, np.zeros(N_CONTACTS[state]))
        np.testing.assert_allclose(got, wrench(SENSOR, "P0", t), atol=1e-12)


@pytest.mark.parametrize("state", SINGLE)
def test_single_reaction_lies_along_its_normal(state):
    cfg = sample_configurations(SENSOR, state, 400, random_state=1)
    reaction = cfg["X"] - _weight_reading(cfg["theta"]).T
    normal = _peg_frame(cfg["normals"][:, 0, :], cfg["theta"])
    f = cfg["magnitudes"][:, 0]
    np.testing.assert_allclose(reaction[:, :2], f[:, None] * normal, atol=1e-12)
    size = np.hypot(reaction[:, 0], reaction[:, 1])
    assert np.all(size >= 0.0) and np.all(size <= 5.0)
    assert size.max() > 4.5 and size.min() < 0.5  # the whole 0-5 kgf range is used


@pytest.mark.parametrize("state", ("P3", "P6"))
def test_two_reactions_add(state):
    cfg = sample_configurations(SENSOR, state, 200, random_state=2)
    force = np.einsum("nk,nkj->nj", cfg["magnitudes"], cfg["normals"])
    reaction = cfg["X"] - _weight_reading(cfg["theta"]).T
    np.testing.assert_allclose(reaction[:, :2], _peg_frame(force, cfg["theta"]), atol=1e-12)
    assert cfg["magnitudes"].shape == (200, 2)
    assert np.all((cfg["magnitudes"] >= 0) & (cfg["magnitudes"] <= 5))
    assert abs(np.corrcoef(cfg["magnitudes"].T)[0, 1]) < 0.2  # independent magnitudes


def test_hand_computed_torques():
    t, f = np.deg2rad(5.0), 3.0
    s, c = np.sin(t), np.cos(t)
    # P5: (-f, 0) at BR, which lies (w/2, -h) = (0.5, -2) from S in the peg frame
    expected = [-2 * s - f * c, -2 * c + f * s, -2 * s + 0.5 * f * s - 2 * f * c]
    for q in (0.1, 0.5, 0.9):  # the depth on the wall does not change the torque about S
        np.testing.assert_allclose(wrench(SENSOR, "P5", t, f, q), expected, atol=1e-12)
    # P1 at an explicit pose: HR on the bottom edge at s from BL, reaction f along the axis
    t, f, d = np.deg2rad(20.0), 4.0, 0.8
    HR = np.array([SENSOR.task.hole_width / 2, 0.0])
    BL = HR - d * np.array([np.cos(t), np.sin(t)])
    expected = [-2 * np.sin(t), -2 * np.cos(t) + f, -2 * np.sin(t) + (d - 0.5) * f]
    np.testing.assert_allclose(wrench(SENSOR, "P1", t, f, BL=BL), expected, atol=1e-12)
    # P2: HL on the left side at t_s from BL, reaction f along the bottom edge: m = (h - t_s) f
    ts = 0.3  # below W sin t = 0.345, where the bottom edge would reach HR (P3)
    HL = np.array([-SENSOR.task.hole_width / 2, 0.0])
    BL = HL - ts * np.array([-np.sin(t), np.cos(t)])
    expected = [-2 * np.sin(t) + f, -2 * np.cos(t), -2 * np.sin(t) + (2 - ts) * f]
    np.testing.assert_allclose(wrench(SENSOR, "P2", t, f, BL=BL), expected, atol=1e-12)
    # P4: (0, f) at BL, (-w/2, -h) from S: m = f (h sin t - (w/2) cos t)
    BL = np.array([-SENSOR.task.hole_width / 2 - 0.3, 0.0])
    expected = np.array([(f - 2) * np.sin(t), (f - 2) * np.cos(t),
                         -2 * np.sin(t) + f * (2 * np.sin(t) - 0.5 * np.cos(t))])
    np.testing.assert_allclose(wrench(SENSOR, "P4", t, f, BL=BL), expected, atol=1e-12)


@pytest.mark.parametrize("state", CONTACT)
def test_pose_and_sampled_readings_agree(state):
    cfg = sample_configurations(SENSOR, state, 30, random_state=3)
    for i in range(30):
        got = wrench(SENSOR, state, cfg["theta"][i], cfg["magnitudes"][i], BL=cfg["BL"][i])
        np.testing.assert_allclose(got, cfg["X"][i], atol=1e-9)
        assert peg2d.penetration_area(SENSOR.task, cfg["theta"][i], cfg["BL"][i]) < 1e-9


@pytest.mark.parametrize("state", PERCEPTION_STATES)
def test_mirror_image(state):
    lo, hi = tilt_range(SENSOR, state)
    t = 0.5 * (lo + hi)
    mags = np.linspace(1.0, 4.0, N_CONTACTS[state]) if N_CONTACTS[state] else None
    right = wrench(SENSOR, state, t, mags, 0.3 if state != "P0" else None)
    left = wrench(SENSOR, state, -t, mags, 0.3 if state != "P0" else None)
    np.testing.assert_allclose(left, right * FLIP, atol=1e-12)
    if state != "P0":  # the mirrored pose of peg2d's starred state, given as BL
        cfg = peg2d.configuration(SENSOR.task, peg2d.STATES[int(state[1]) - 1] + "*", -t, 0.3)
        np.testing.assert_allclose(wrench(SENSOR, state, -t, mags, BL=cfg["BL"]), left,
                                   atol=1e-9)


def test_angle_ranges():
    tc, top = SENSOR.task.critical_tilt, np.deg2rad(45.0)
    assert 8.0 < np.rad2deg(tc) < 8.2
    expected = {"P0": (0.0, top), "P1": (0.0, top), "P2": (0.0, top), "P3": (tc, top),
                "P4": (0.0, top), "P5": (0.0, tc), "P6": (SENSOR.task.jam_tilt, tc)}
    for s, (lo, hi) in expected.items():
        np.testing.assert_allclose(tilt_range(SENSOR, s), (lo, hi))
        th = sample_configurations(SENSOR, s, 500, random_state=4)["theta"]
        assert np.all(th >= lo) and np.all(th <= hi)
        assert th.min() < lo + 0.05 * (hi - lo) and th.max() > hi - 0.05 * (hi - lo)
    # only positive tilts are sampled (Sect. 4.5.1): P4's lower-left corner is the lowest one
    cfg = sample_configurations(SENSOR, "P4", 200, random_state=5)
    corners = peg2d.peg_corners(SENSOR.task, cfg["theta"], cfg["BL"])
    assert np.all(corners[:, 1:, 1] >= -1e-12)
    # both sides of the hole: [S0, c0] and [S3, c0]
    assert (cfg["BL"][:, 0] < 0).any() and (cfg["BL"][:, 0] > 0).any()


def test_clearance_and_reaction_range():
    big = ForceSensor(clearance=0.2, max_reaction=1.0, min_reaction=0.5, weight=1.0)
    assert np.rad2deg(big.task.critical_tilt) == pytest.approx(np.rad2deg(np.arccos(0.8)))
    cfg = sample_configurations(big, "P2", 300, random_state=0)
    assert np.all((cfg["magnitudes"] >= 0.5) & (cfg["magnitudes"] <= 1.0))
    np.testing.assert_allclose(wrench(big, "P0", np.deg2rad(30)), _weight_reading(np.pi / 6, 1.0),
                               atol=1e-12)


def test_determinism_and_layout():
    X1, y1 = sample(SENSOR, PERCEPTION_STATES, 20, random_state=7)
    X2, y2 = sample(SENSOR, PERCEPTION_STATES, 20, random_state=np.random.default_rng(7))
    X3, _ = sample(SENSOR, PERCEPTION_STATES, 20, random_state=8)
    np.testing.assert_array_equal(X1, X2)
    np.testing.assert_array_equal(y1, y2)
    assert not np.allclose(X1, X3)
    assert X1.shape == (140, 3)
    assert y1.tolist() == [s for s in PERCEPTION_STATES for _ in range(20)]
    assert np.all(np.isfinite(X1))


# ---------------------------------------------------------------- errors
def test_errors():
    with pytest.raises(ValueError, match="unknown perception state"):
        sample(SENSOR, ["P7"], 3)
    with pytest.raises(ValueError, match="unknown perception state"):
        sample(SENSOR, "p1", 3)
    with pytest.raises(ValueError, match="empty"):
        sample(SENSOR, [], 3)
    for n in (0, -1, 2.5, True):
        with pytest.raises(ValueError, match="n_per_state must be a positive integer"):
            sample(SENSOR, "P1", n)
    with pytest.raises(TypeError, match="sensor must be a ForceSensor"):
        sample(peg2d.PegHole(), "P1", 3)
    with pytest.raises(TypeError, match="random_state"):
        sample(SENSOR, "P1", 3, random_state="seed")
    with pytest.raises(ValueError, match="needs 2 magnitude"):
        wrench(SENSOR, "P3", 0.5, 1.0)
    with pytest.raises(ValueError, match="give 1 reaction"):
        wrench(SENSOR, "P1", 0.5)
    with pytest.raises(ValueError, match=">= 0"):
        wrench(SENSOR, "P1", 0.5, -1.0)
    with pytest.raises(ValueError, match="outside the tilt range"):
        wrench(SENSOR, "P5", np.deg2rad(20), 1.0)
    with pytest.raises(ValueError, match="theta must be a finite"):
        wrench(SENSOR, "P0", float("nan"))
    with pytest.raises(ValueError, match="not in state P1"):
        wrench(SENSOR, "P1", 0.3, 1.0, BL=(-2.0, 0.5))
    with pytest.raises(ValueError, match="either position or BL"):
        wrench(SENSOR, "P1", 0.3, 1.0, 0.5, BL=(0.0, 0.0))
    with pytest.raises(ValueError, match="cannot occur"):
        ForceSensor(clearance=0.5)  # t* = 60 degrees: no P3 below 45 degrees
    with pytest.raises(ValueError, match="clearance must be"):
        ForceSensor(clearance=0.0)
    for kw, msg in (({"weight": -1.0}, "weight"), ({"max_reaction": 0.0}, "max_reaction"),
                    ({"min_reaction": 6.0}, "min_reaction"), ({"max_tilt_deg": 95.0}, "tilt")):
        with pytest.raises(ValueError, match=msg):
            ForceSensor(**kw)
    with pytest.raises(ValueError, match="3 columns"):
        train_som(np.zeros((10, 2)), ["P0"] * 10)


# ---------------------------------------------------------------- the map (Table 4.15)
def _sets(sensor, seed):
    rng = np.random.default_rng(seed)
    return [sample(sensor, PERCEPTION_STATES, 300, rng) for _ in range(3)]


def _accuracy(sensor, seed=0, drop_reactions=False):
    (Xt, yt), (Xl, yl), (Xs, ys) = _sets(sensor, seed)
    if drop_reactions:  # a broken sensor: the reactions read as zero, only the weight is left
        rng = np.random.default_rng(seed)
        sets = []
        for _ in range(3):
            cfgs = [sample_configurations(sensor, s, 300, rng) for s in PERCEPTION_STATES]
            sets.append(np.concatenate([
                np.array([wrench(sensor, "P0", t) for t in c["theta"]]) for c in cfgs]))
        Xt, Xl, Xs = sets
    som = train_som(Xt, yt, seed, label_X=Xl, label_y=yl)
    table = confusion(som, Xs, ys)
    return float(np.mean(som.classify(Xs) == ys)), table, som


def test_som_separates_the_states():
    acc, table, som = _accuracy(SENSOR)
    # measured 0.66-0.72 over seeds 0-9 (Table 4.15: about 98%); small reactions read like P0
    assert acc > 0.60
    assert list(table.columns) == list(PERCEPTION_STATES)
    assert list(table.index) == list(PERCEPTION_STATES) + ["None"]
    np.testing.assert_allclose(table.sum(axis=0).to_numpy(), 100.0)
    assert table.loc["P0", "P0"] >= 95.0
    for s in ("P1", "P2", "P3", "P4", "P5"):
        assert table.loc[s, s] > 50.0
    assert som.codebook_.shape == (100, 3) and som.topology == "hexa"
    fig = figure_4_38(som)
    assert len(fig.axes) == 1
    plt.close(fig)


def test_som_with_reactions_bounded_away_from_zero():
    acc, table, _ = _accuracy(ForceSensor(min_reaction=2.0))
    assert acc > 0.82  # measured 0.87-0.93 over seeds 0-9, mostly P1 <-> P4 errors
    off = table.to_numpy().copy()
    np.fill_diagonal(off, 0.0)
    i, j = np.unravel_index(np.argmax(off[:, :5]), off[:, :5].shape)
    assert {table.index[i], table.columns[j]} == {"P1", "P4"}


def test_som_fails_for_a_broken_sensor():
    acc, _, _ = _accuracy(SENSOR, drop_reactions=True)
    assert acc < 0.40  # measured 0.25-0.27: only the tilt ranges tell the states apart


# ---------------------------------------------------------------- figures
def test_figure_4_37():
    fig = figure_4_37(SENSOR)
    assert len(fig.axes) == 1
    texts = " ".join(t.get_text() for t in fig.axes[0].texts)
    assert "fx" in texts
    plt.close(fig)
    fig = figure_4_37(SENSOR, state="P6", theta_deg=5.0)
    plt.close(fig)
    with pytest.raises(ValueError, match="P0 has no reaction"):
        figure_4_37(SENSOR, state="P0")
