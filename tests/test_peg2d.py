"""Unit tests of replica.tasks.peg2d: geometry of the contact states, sensed forces, errors,
figures."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from replica.experiments import ch4  # noqa: E402
from replica.tasks import peg2d  # noqa: E402
from replica.tasks.peg2d import (  # noqa: E402
    ALL_STATES,
    MIRRORED,
    STATES,
    PegHole,
    configuration,
    contacts,
    penetration_area,
    sample,
    sample_configurations,
    sensor_wrench,
    tilt_range,
)

TASK = PegHole()  # clearance 1%, w = 1, h = 2, tilts up to 15 degrees
SINGLE = ("p1", "p2", "p4", "p5")


def _peg_frame_normal(state, theta):
    """The frictionless reaction direction of a single-contact state, in the peg frame."""
    t = np.abs(theta)
    one, zero = np.ones_like(t), np.zeros_like(t)
    n = {"p1": (zero, one),                    # +v
         "p2": (one, zero),                    # +u
         "p4": (np.sin(t), np.cos(t)),         # (0, 1) in the hole frame
         "p5": (-np.cos(t), np.sin(t))}[state]  # (-1, 0) in the hole frame
    return np.column_stack(n)


# ---------------------------------------------------------------- task
def test_task_geometry():
    assert TASK.hole_width == pytest.approx(1 / 0.99)
    assert TASK.height == 2.0
    assert TASK.clearance == pytest.approx((TASK.hole_width - TASK.width) / TASK.hole_width)
    assert np.rad2deg(TASK.critical_tilt) == pytest.approx(np.rad2deg(np.arccos(0.99)))
    assert 8.0 < np.rad2deg(TASK.critical_tilt) < 8.2
    # p6's smallest tilt: HL at the top of the left side, w cos t + h sin t = W
    t = TASK.jam_tilt
    assert np.cos(t) + 2 * np.sin(t) == pytest.approx(TASK.hole_width)


@pytest.mark.parametrize("c", [0.0, -0.01, 1.0, 1.5, float("nan")])
def test_clearance_must_lie_in_0_1(c):
    with pytest.raises(ValueError, match="clearance must be > 0"):
        PegHole(clearance=c)


@pytest.mark.parametrize("kw", [{"max_tilt_deg": 0.0}, {"max_tilt_deg": 90.0},
                                {"max_tilt_deg": -5.0}, {"width": 0.0},
                                {"height_ratio": -1.0}])
def test_other_parameters_are_checked(kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        PegHole(**kw)


# ---------------------------------------------------------------- tilt ranges
def test_tilt_ranges():
    tc, top = TASK.critical_tilt, TASK.max_tilt
    assert tilt_range(TASK, "p3") == pytest.approx((tc, top))
    assert tilt_range(TASK, "p5") == pytest.approx((0.0, tc))
    assert tilt_range(TASK, "p6") == pytest.approx((TASK.jam_tilt, tc))
    for s in ("p1", "p2", "p4"):
        assert tilt_range(TASK, s) == pytest.approx((0.0, top))
    for s in STATES:
        lo, hi = tilt_range(TASK, s)
        assert tilt_range(TASK, s + "*") == pytest.approx((-hi, -lo))


def test_sampler_returns_only_feasible_tilts():
    for s in ALL_STATES:
        lo, hi = tilt_range(TASK, s)
        t = sample_configurations(TASK, s, 500, random_state=1)["theta"]
        assert np.all((t >= lo) & (t <= hi)) and np.all(t != 0.0)
        assert (np.all(t > 0) if s in STATES else np.all(t < 0))
        # uniform over the range: the sample spans most of it
        assert np.ptp(t) > 0.95 * (hi - lo)
    t3 = sample_configurations(TASK, "p3", 500, random_state=2)["theta"]
    assert t3.min() >= np.arccos(TASK.width / TASK.hole_width)


def test_p3_does_not_exist_below_the_critical_tilt():
    tc = TASK.critical_tilt
    with pytest.raises(ValueError, match="outside the tilt range of state p3"):
        configuration(TASK, "p3", 0.9 * tc)
    # the p3 construction (s = W cos t) below t*: HR lies beyond BR, only HL touches
    t = 0.6 * tc
    u = np.array([np.cos(t), np.sin(t)])
    BL = np.array([TASK.hole_width / 2, 0.0]) - TASK.hole_width * np.cos(t) * u
    assert TASK.hole_width * np.cos(t) > TASK.width
    assert contacts(TASK, t, BL) == [("left", "HL")]
    # a clearance so large that t* > 15 degrees: no p3 at all
    wide = PegHole(clearance=0.05)
    assert np.rad2deg(wide.critical_tilt) > 15
    with pytest.raises(ValueError, match="state p3 is infeasible"):
        tilt_range(wide, "p3")
    with pytest.raises(ValueError, match="infeasible"):
        sample(wide, ["p1", "p3*"], 5, random_state=0)


# ---------------------------------------------------------------- geometry of the poses
@pytest.mark.parametrize("task", [TASK, PegHole(clearance=0.002), PegHole(clearance=0.02),
                                  PegHole(clearance=0.01, max_tilt_deg=45.0),
                                  PegHole(clearance=0.1, height_ratio=1.0, max_tilt_deg=60.0)])
def test_sampled_poses_touch_exactly_the_stated_elements(task):
    for s in ALL_STATES:
        try:
            tilt_range(task, s)
        except ValueError:
            continue
        cfg = sample_configurations(task, s, 150, random_state=3)
        for i in range(150):
            theta, BL = cfg["theta"][i], cfg["BL"][i]
            expected = sorted(map(tuple, cfg["elements"][i]))
            assert contacts(task, theta, BL) == expected, (s, np.rad2deg(theta))
            assert penetration_area(task, theta, BL) <= 1e-12, (s, np.rad2deg(theta))
        # the recorded contact points lie on the peg's boundary, the normals are unit
        assert np.allclose(np.linalg.norm(cfg["normals"], axis=-1), 1.0)


def test_state_contact_elements():
    for s, pairs in peg2d.STATE_CONTACTS.items():
        el = sample_configurations(TASK, s, 200, random_state=4)["elements"]
        for k, (peg, hole) in enumerate(pairs):
            assert set(el[:, k, 0]) == {peg}
            assert set(el[:, k, 1]) == set(hole.split("|"))  # p4: both sides occur
    el = sample_configurations(TASK, "p6*", 3, random_state=4)["elements"]
    assert sorted(map(tuple, el[0])) == [("BL", "wall_left"), ("right", "HR")]


def test_contacts_and_penetration_of_hand_poses():
    half = TASK.hole_width / 2
    # flat on the left surface: an edge contact shows as its two corners
    assert contacts(TASK, 0.0, (-half - 1.5, 0.0)) == [("BL", "surface_left"),
                                                       ("BR", "surface_left")]
    # floating above the surface: nothing
    assert contacts(TASK, 0.1, (-0.3, 0.5)) == []
    assert penetration_area(TASK, 0.1, (-0.3, 0.5)) == 0.0
    # sunk 0.1 into the left material, half the peg's width over it: area 0.5 * 0.1
    assert penetration_area(TASK, 0.0, (-half - 0.5, -0.1)) == pytest.approx(0.05)
    # the bottom edge cutting into the right material (it passes x = W/2 at y = -0.025)
    assert penetration_area(TASK, 0.05, (half - 0.5, -0.05)) > 0
    assert penetration_area(TASK, 0.2, (half - 0.5, -0.05)) == 0.0  # steep enough to clear


# ---------------------------------------------------------------- forces
@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_forces_have_unit_norm(mu):
    X, _ = sample(TASK, ALL_STATES, 300, mu=mu, random_state=5)
    assert np.allclose(np.hypot(X[:, 0], X[:, 1]), 1.0)
    assert np.all(np.isfinite(X))


def test_frictionless_single_contact_forces_lie_on_the_normal():
    for s in SINGLE:
        X, _ = sample(TASK, [s], 400, with_angle=True, random_state=6)
        assert np.allclose(X[:, :2], _peg_frame_normal(s, X[:, 3]), atol=1e-12)


def test_frictionless_two_point_forces_lie_in_the_cone_of_the_normals():
    for s in ("p3", "p6"):
        X, _ = sample(TASK, [s], 400, with_angle=True, random_state=7)
        t = X[:, 3]
        if s == "p3":  # r1 = +v, r2 = +u in the peg frame
            n1, n2 = np.column_stack([0 * t, 1 + 0 * t]), np.column_stack([1 + 0 * t, 0 * t])
        else:  # r2 = +u, r3 = (-1, 0) hole frame
            n1, n2 = np.column_stack([1 + 0 * t, 0 * t]), _peg_frame_normal("p5", t)
        M = np.stack([n1, n2], axis=-1)  # columns n1, n2
        ab = np.linalg.solve(M, X[:, :2, None])[..., 0]
        assert np.all(ab >= -1e-9)
        assert np.all(ab.sum(axis=1) > 0)


@pytest.mark.parametrize("mu", [0.1, 0.8])
def test_friction_forces_lie_in_their_cones(mu):
    a = np.arctan(mu)
    for s in SINGLE:
        X, _ = sample(TASK, [s], 2000, mu=mu, with_angle=True, random_state=8)
        n = _peg_frame_normal(s, X[:, 3])
        ang = np.arccos(np.clip(np.sum(X[:, :2] * n, axis=1), -1, 1))
        assert ang.max() <= a + 1e-9
        assert ang.max() > 0.95 * a  # the cone is filled, not just its axis
        # the angle is uniform in [-a, a]: about half the draws lie within a/2
        assert np.mean(ang < a / 2) == pytest.approx(0.5, abs=0.05)
    # p3 (normals +u and +v): the force's angle in the peg frame lies in [-a, pi/2 + a]
    X, _ = sample(TASK, ["p3"], 2000, mu=mu, random_state=8)
    phi = np.arctan2(X[:, 1], X[:, 0])
    assert phi.min() >= -a - 1e-9 and phi.max() <= np.pi / 2 + a + 1e-9
    assert phi.min() < 0 or phi.max() > np.pi / 2


def test_torque_hand_computed_p4_upright():
    # theta = 0, BL = (-2, 0) on the left surface, unit vertical force at BL.
    # S = BL + (w/2, h) = (-1.5, 2); r = BL - S = (-0.5, -2); m = r_x F_y - r_y F_x = -0.5
    got = sensor_wrench(TASK, 0.0, (-2.0, 0.0), (-2.0, 0.0), (0.0, 1.0))
    assert got == pytest.approx([0.0, 1.0, -0.5])


def test_torque_hand_computed_tilted_cases():
    t = np.deg2rad(10.0)
    c, s = np.cos(t), np.sin(t)
    # p4 at 10 degrees: fx = sin t, fy = cos t, m = -(w/2) cos t + h sin t
    cfg = configuration(TASK, "p4", t)
    got = sensor_wrench(TASK, t, cfg["BL"], cfg["points"][0], cfg["normals"][0])
    assert got == pytest.approx([s, c, -0.5 * c + 2 * s])
    # p2 at 10 degrees, HL at t_s from BL along the left side: (1, 0, h - t_s)
    cfg = configuration(TASK, "p2", t, 0.5)
    ts = np.linalg.norm(cfg["points"][0] - cfg["BL"])
    assert ts == pytest.approx(0.5 * TASK.hole_width * s)  # t_max = W sin t above t*
    got = sensor_wrench(TASK, t, cfg["BL"], cfg["points"][0], cfg["normals"][0])
    assert got == pytest.approx([1.0, 0.0, 2.0 - ts])
    # the same formulas hold for every sampled row
    X, _ = sample(TASK, ["p4"], 300, with_angle=True, random_state=9)
    assert np.allclose(X[:, 2], -0.5 * np.cos(X[:, 3]) + 2 * np.sin(X[:, 3]))
    X, _ = sample(TASK, ["p5"], 300, with_angle=True, random_state=9)
    assert np.allclose(X[:, 2], 0.5 * np.sin(X[:, 3]) - 2 * np.cos(X[:, 3]))
    X, _ = sample(TASK, ["p1"], 300, random_state=9)  # m = s - w/2, s in (w/2, w)
    assert X[:, 2].min() > 0 and X[:, 2].max() < 0.5


def test_p1_reading():
    # default: HR on the outer half of the bottom edge, so p1 and p1* differ in torque sign
    X, y = sample(TASK, ["p1", "p1*"], 500, random_state=10)
    assert np.all(X[y == "p1", 2] > 0) and np.all(X[y == "p1*", 2] < 0)
    # the whole edge: the torque of p1 takes both signs
    X, _ = sample(TASK, ["p1"], 500, random_state=10, p1_whole_face=True)
    assert X[:, 2].min() < -0.4 and X[:, 2].max() > 0.4
    cfg = sample_configurations(TASK, "p1", 200, random_state=10, p1_whole_face=True)
    for i in range(200):
        assert contacts(TASK, cfg["theta"][i], cfg["BL"][i]) == [("bottom", "HR")]


@pytest.mark.parametrize("mu", [0.0, 0.4])
def test_mirrored_states_mirror_the_forces(mu):
    for s, ms in zip(STATES, MIRRORED):
        X, _ = sample(TASK, [s], 200, mu=mu, with_angle=True, random_state=11)
        Xm, _ = sample(TASK, [ms], 200, mu=mu, with_angle=True, random_state=11)
        assert np.allclose(Xm, X * [-1, 1, -1, -1], atol=1e-12), s


def test_mirrored_geometry():
    cfg = sample_configurations(TASK, "p5", 5, random_state=12)
    cfgm = sample_configurations(TASK, "p5*", 5, random_state=12)
    corners = peg2d.peg_corners(TASK, cfg["theta"], cfg["BL"])
    corners_m = peg2d.peg_corners(TASK, cfgm["theta"], cfgm["BL"])
    # the mirror image of BL, BR, TR, TL is BR', BL', TL', TR'
    assert np.allclose(corners_m[:, [1, 0, 3, 2]], corners * [-1, 1])


# ---------------------------------------------------------------- the sample
def test_sample_shapes_and_order():
    X, y = sample(TASK, ["p2", "p5*", "p2"], 7, with_angle=True, random_state=13)
    assert X.shape == (21, 4)
    assert list(y) == ["p2"] * 7 + ["p5*"] * 7 + ["p2"] * 7
    assert np.all(X[:7, 3] > 0) and np.all(X[7:14, 3] < 0)
    X, y = sample(TASK, "p3", 4, random_state=13)
    assert X.shape == (4, 3) and list(y) == ["p3"] * 4


def test_determinism():
    a = sample(TASK, ALL_STATES, 20, mu=0.2, random_state=14)
    b = sample(TASK, ALL_STATES, 20, mu=0.2, random_state=14)
    c = sample(TASK, ALL_STATES, 20, mu=0.2, random_state=15)
    d = sample(TASK, ALL_STATES, 20, mu=0.2, random_state=np.random.default_rng(14))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert np.array_equal(a[0], d[0])
    assert not np.allclose(a[0], c[0])
    # the same seed gives the same poses for every mu
    ang0 = sample(TASK, STATES, 20, mu=0.0, with_angle=True, random_state=14)[0][:, 3]
    ang1 = sample(TASK, STATES, 20, mu=0.5, with_angle=True, random_state=14)[0][:, 3]
    assert np.array_equal(ang0, ang1)


@pytest.mark.parametrize("kw, exc, match", [
    ({"states": ["p7"]}, ValueError, "unknown state 'p7'"),
    ({"states": ["P1"]}, ValueError, "unknown state"),
    ({"states": []}, ValueError, "states is empty"),
    ({"n_per_state": 0}, ValueError, "n_per_state must be a positive integer"),
    ({"n_per_state": 2.5}, ValueError, "n_per_state"),
    ({"n_per_state": True}, ValueError, "n_per_state"),
    ({"mu": -0.1}, ValueError, "mu must be a finite number >= 0"),
    ({"mu": float("nan")}, ValueError, "mu"),
    ({"random_state": "seed"}, TypeError, "random_state"),
])
def test_sample_errors(kw, exc, match):
    args = {"states": ["p1"], "n_per_state": 3, **kw}
    with pytest.raises(exc, match=match):
        sample(TASK, args.pop("states"), args.pop("n_per_state"), **args)


def test_other_errors():
    with pytest.raises(TypeError, match="task must be a PegHole"):
        sample("task", ["p1"], 3)
    with pytest.raises(ValueError, match="n must be a positive integer"):
        sample_configurations(TASK, "p1", 0)
    with pytest.raises(ValueError, match="unknown state"):
        sample_configurations(TASK, "p0", 3)
    with pytest.raises(ValueError, match="outside the tilt range of state p1\\*"):
        configuration(TASK, "p1*", 0.1)  # mirrored states have negative tilts
    with pytest.raises(ValueError, match="outside the tilt range"):
        configuration(TASK, "p4", np.deg2rad(20.0))
    with pytest.raises(ValueError, match="position"):
        configuration(TASK, "p2", 0.1, 1.5)


# ---------------------------------------------------------------- figures
def test_figures():
    fig = ch4.figure_4_2()
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == list(STATES)
    plt.close(fig)
    fig = ch4.figure_4_1()
    assert len(fig.axes) == len(peg2d.FIG_4_1_SEQUENCE)
    assert [ax.get_title().split()[-1] for ax in fig.axes] == [
        s for s, _, _ in peg2d.FIG_4_1_SEQUENCE]
    plt.close(fig)
    fig = ch4.draw_states(TASK, ["p6*", "p3*"], ncols=3)
    assert len(fig.axes) == 2
    plt.close(fig)


def test_two_point_torques_are_those_of_the_reactions():
    """p3/p6 torques are sums of two unit-reaction torques with weights in (0, 1]: bounded by
    the lever arms (|m| <= 2 + 2 for this peg), even where the forces nearly cancel."""
    from replica.tasks.peg2d import PegHole, sample

    X, _ = sample(PegHole(clearance=0.01), ["p3", "p6", "p6*"], 2000, mu=0.2, random_state=1)
    np.testing.assert_allclose(np.hypot(X[:, 0], X[:, 1]), 1.0)
    assert np.abs(X[:, 2]).max() <= 4.0
