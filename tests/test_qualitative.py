"""Unit tests of replica.tasks.qualitative: constraints, partition, contact states, Table 4.13, the
generated state graph (Fig. 4.34), Eq. 4.4 and the figures. Task: Wp = 1, Hp = 2, Wh = 1.1."""

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import networkx as nx  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from replica.experiments import ch4_qualitative as qf  # noqa: E402
from replica.tasks import qualitative as q  # noqa: E402
from replica.tasks.qualitative import (  # noqa: E402
    CONSTRAINTS,
    PRINTED_TABLE_4_13,
    REGIONS,
    TABLE_4_14,
    Motion,
    Pose,
    QualitativeTask,
    constraints,
    contact_pose,
    contacts,
    first_transition,
    is_allowed,
    is_free,
    region,
    region_membership,
    state,
)

TASK = QualitativeTask(Wp=1.0, Hp=2.0, Wh=1.1)
HW = 0.55
ANGLES = np.radians([1.0, 2.5, 8.0, 15.0, 24.0, 26.0, 40.0, 60.0, 80.0])


@pytest.fixture(scope="module")
def graph():
    return q.state_graph(TASK)


def _random_poses(n, seed=0):
    """``n`` poses per angle around the hole and ``n`` more inside the hole's mouth."""
    rng = np.random.default_rng(seed)
    for a in ANGLES:
        xs = np.r_[rng.uniform(-2.5, 2.5, n), rng.uniform(-HW, HW, n)]
        ys = np.r_[rng.uniform(-2.4, 1.5, n), -rng.uniform(0, 2.2, n) ** 2 / 2.2]
        for x, y in zip(xs, ys):
            yield Pose(float(x), float(y), float(a))


# ---------------------------------------------------------------- task, poses, validation
@pytest.mark.parametrize("kw, msg", [(dict(Wp=1.2), "narrower"), (dict(Wp=1.1), "narrower"),
                                     (dict(Hp=-1.0), "Hp"), (dict(Wh=float("nan")), "Wh"),
                                     (dict(Wp=True), "Wp"), (dict(Wh="1"), "Wh")])
def test_bad_task(kw, msg):
    with pytest.raises(ValueError, match=msg):
        QualitativeTask(**kw)


@pytest.mark.parametrize("alpha", [0.0, -0.1, math.pi / 2, 2.0, float("nan")])
def test_bad_alpha(alpha):
    with pytest.raises(ValueError, match="alpha"):
        Pose(0.0, 0.5, alpha)


def test_bad_inputs():
    with pytest.raises(ValueError, match="Pose.x"):
        Pose(float("inf"), 0.0, 0.3)
    with pytest.raises(TypeError, match="task"):
        constraints("task", Pose(0, 1, 0.3))
    with pytest.raises(ValueError, match="penetrates"):
        state(TASK, Pose(1.0, -0.5, 0.3))
    with pytest.raises(ValueError, match="penetrates"):
        region(TASK, Pose(-1.0, -0.01, 0.3))
    with pytest.raises(ValueError, match="c0 needs"):
        contact_pose(TASK, "c0", 0.3, 0.0)
    with pytest.raises(ValueError, match="c1 needs"):
        contact_pose(TASK, "c1", 0.3, 1.5)
    with pytest.raises(ValueError, match="t\\*"):
        contact_pose(TASK, "c1,c2", 0.1)
    with pytest.raises(ValueError, match="variable"):
        Motion("z", 1)
    with pytest.raises(ValueError, match="direction"):
        Motion("x", 0)
    with pytest.raises(ValueError, match="cannot keep"):
        Motion("alpha", 1, "c0")
    with pytest.raises(ValueError, match="not active"):
        first_transition(TASK, Pose(-1.0, 0.5, 0.3), Motion("x", 1, "c0"))
    assert q.parse_state("[S5,c1,c2]") == ("S5", ("c1", "c2"))
    assert q.state_name("S6", ("c3", "c2")) == "[S6,c2,c3]"
    assert q.state_name("D", ("c3",)) == "[D]"
    with pytest.raises(ValueError, match="state name"):
        q.parse_state("S5")


def test_constraints_and_corners_by_hand():
    a = 0.3
    p = Pose(-0.2, -0.1, a)
    r = constraints(TASK, p)
    t = math.tan(a)
    assert r["r0"] == pytest.approx(-0.1)
    assert r["r1"] == pytest.approx(0.2 * t - 0.1 + HW * t)
    assert r["r2"] == pytest.approx(-0.2 - 0.1 * t + HW)
    assert r["r3"] == pytest.approx(0.2 + HW - math.cos(a))
    assert (r["r4"], r["r5"]) == pytest.approx((-0.2 - HW, -0.2 + HW))
    assert r["r6"] == pytest.approx(-0.1 + 2 * math.cos(0.05))
    LL, LR, UR, UL = q.corners(TASK, p)
    assert np.allclose(LR - LL, [math.cos(a), math.sin(a)])
    assert np.allclose(UL - LL, [-2 * math.sin(a), 2 * math.cos(a)])
    assert np.allclose(UR, LR + UL - LL)
    # r3 is the gap of LR to the right wall, r1 on r3 = 0 the height of LR
    assert r["r3"] == pytest.approx(HW - LR[0])
    w = contact_pose(TASK, "c3", 0.2, 0.3)
    rw = constraints(TASK, w)
    assert rw["r3"] == pytest.approx(0) and rw["r1"] == pytest.approx(q.corners(TASK, w)[1, 1])


# ---------------------------------------------------------------- partition and freeness
def test_allowed_space_is_partitioned():
    n_free = {r: 0 for r in REGIONS}
    for p in _random_poses(400):
        free = is_free(TASK, p)
        assert free == is_allowed(TASK, p), p  # polygon overlap == the constraint reading
        if not free:
            continue
        members = [r for r, inside in region_membership(TASK, p).items() if inside]
        assert len(members) == 1, (p, members)
        assert members == [region(TASK, p)]
        n_free[members[0]] += 1
    assert all(n_free[r] > 0 for r in REGIONS), n_free


def test_region_map_matches_region():
    rng = np.random.default_rng(1)
    for a in ANGLES[::2]:
        X, Y = rng.uniform(-2, 2, 300), rng.uniform(-2.3, 1, 300)
        idx = qf.region_map(TASK, X, Y, a)
        for x, y, k in zip(X, Y, idx):
            p = Pose(x, y, a)
            assert (k >= 0) == is_free(TASK, p)
            if k >= 0:
                assert REGIONS[k] == region(TASK, p)


def test_text_statements_about_regions():
    for a in ANGLES:
        ca = math.cos(a)
        # [S1] is the narrow strip -Wh/2 <= x <= Wh/2 - Wp cos a above the hole
        assert region(TASK, Pose(-HW + 1e-6, 0.3, a)) == "S1"
        assert region(TASK, Pose(HW - ca - 1e-6, 0.3, a)) == "S1"
        assert region(TASK, Pose(HW - ca + 1e-6, 0.3, a)) == "S2"
        # the initial states are those above the surface
        assert region(TASK, Pose(-2.0, 0.1, a)) == "S0" and region(TASK, Pose(1, 0.1, a)) == "S3"
    # the goal: r6 <= 0, deep in the hole at a small tilt
    assert state(TASK, contact_pose(TASK, "c3", 0.01, 2.1)) == "[D]"


@pytest.mark.parametrize("contact, alpha, param, expected", [
    ("c0", 0.3, -1.0, "[S0,c0]"), ("c0", 0.3, 0.8, "[S3,c0]"),
    ("c1", 0.3, 0.7, "[S5,c1]"), ("c2", 0.6, 0.1, "[S4,c2]"), ("c2", 0.6, 0.5, "[S5,c2]"),
    ("c2", 0.2, 0.4, "[S6,c2]"), ("c1,c2", 0.6, None, "[S5,c1,c2]"),
    ("c3", 0.2, 0.2, "[S6,c3]"), ("c2,c3", 0.2, None, "[S6,c2,c3]")])
def test_contact_states_of_table_4_14(contact, alpha, param, expected):
    p = contact_pose(TASK, contact, alpha, param)
    assert is_free(TASK, p)
    assert state(TASK, p) == expected
    assert any(expected in v for v in TABLE_4_14.values())


def test_contacts_must_be_real():
    assert contacts(TASK, Pose(-0.5, 0.0, 0.3)) == ()          # LL at y = 0 over the hole
    assert state(TASK, Pose(-0.5, 0.0, 0.3)) == "[S1]"
    assert state(TASK, Pose(0.0, 0.0, 0.3)) == "[S2]"
    # the bottom side's line through HR, but HR beyond the end of the bottom side: no c1
    p = Pose(-0.5, math.tan(0.1) * (-0.5 - HW), 0.1)
    assert constraints(TASK, p)["r1"] == pytest.approx(0, abs=1e-12)
    assert is_free(TASK, p) and state(TASK, p) == "[S6]"
    assert contacts(TASK, Pose(-1.0, 1e-12, 0.3)) == ("c0",)


# ---------------------------------------------------------------- Table 4.13
def test_derivatives_match_finite_differences():
    h = 1e-6
    for p in list(_random_poses(15, seed=3)):
        d = q.derivatives(TASK, p)
        signs = q.derivative_signs(TASK, p)
        for k, v in enumerate(("x", "y", "alpha")):
            step = np.zeros(3)
            step[k] = h
            hi = Pose(*(np.array(tuple(p)) + step))
            lo = Pose(*(np.array(tuple(p)) - step))
            ch, cl = constraints(TASK, hi), constraints(TASK, lo)
            for r in CONSTRAINTS:
                fd = (ch[r] - cl[r]) / (2 * h)
                assert d[v][r] == pytest.approx(fd, rel=1e-5, abs=1e-7), (p, v, r)
                assert signs[v][r] == int(np.sign(round(fd, 9))), (p, v, r)


def test_table_4_13_against_print():
    t = q.table_4_13(TASK)
    assert t["x"] == PRINTED_TABLE_4_13["x"]
    assert t["y"] == {**PRINTED_TABLE_4_13["y"], "r6": "+1"}
    assert t["alpha"] == {**PRINTED_TABLE_4_13["alpha"], "r1": "+/-"}
    # in the hole d r2 / d alpha is -1, and d r1 / d alpha is +1 everywhere but S3
    assert q.table_4_13(TASK, "S5")["alpha"]["r2"] == "-1"
    assert q.table_4_13(TASK, "S5")["alpha"]["r1"] == "+1"
    assert q.table_4_13(TASK, "S3")["alpha"]["r1"] == "-1"
    dis = {(d["variable"], d["constraint"]) for d in q.table_4_13_disagreements(TASK)}
    assert dis == {("y", "r6"), ("alpha", "r1")}
    assert len(q.PRINTED_ALPHA_ROW.split()) == 9


# ---------------------------------------------------------------- Eq. 4.4
def test_backstep():
    bound = q.max_backstep(TASK)
    assert bound == pytest.approx(math.sqrt(1.1 ** 2 - 1.0))
    assert q.check_backstep(TASK, 0.9 * bound) == pytest.approx(0.9 * bound)
    for bad in (bound, 1.0):
        with pytest.raises(ValueError, match=r"BackStep .* must be < sqrt\(Wh\^2 - Wp\^2\)"):
            q.check_backstep(TASK, bad)
    with pytest.raises(ValueError, match="BackStep"):
        q.check_backstep(TASK, -0.1)
    # the bound is the smallest LL-HL distance of the two-contact states, reached at t*
    grid = np.linspace(0.01, 1.5, 3000)
    margins = np.array([q.backstep_margin(TASK, a) for a in grid])
    assert margins.min() == pytest.approx(bound, rel=1e-4)
    assert grid[margins.argmin()] == pytest.approx(TASK.critical_angle, abs=1e-3)


# ---------------------------------------------------------------- motions
def test_singular_slide_into_the_hole():
    p = contact_pose(TASK, "c0", 0.3, -0.7)
    tr = first_transition(TASK, p, Motion("x", 1), max_travel=0.5)
    assert (tr.source, tr.target, tr.event) == ("[S0,c0]", "[S4,c2]", "corner")
    assert tr.singular and set(tr.changed) == {"r0", "r2", "r5"} and tr.constraint == ("r2",)


def test_two_contact_states_cannot_rotate():
    for name, a in (("c1,c2", 0.6), ("c2,c3", 0.2)):
        p = contact_pose(TASK, name, a)
        for d in (1, -1):
            assert first_transition(TASK, p, Motion("alpha", d)) is None
    # BackStep from [S5,c1,c2]: backwards along HL, keeping r2
    tr = first_transition(TASK, contact_pose(TASK, "c1,c2", 0.6), Motion("x", -1, "c2"))
    assert (tr.target, tr.constraint) == ("[S5,c2]", ("r1",))


def test_double_break_is_not_singular():
    p = contact_pose(TASK, "c1,c2", math.pi / 4)  # both contacts break at the same rate
    tr = first_transition(TASK, p, Motion("y", 1))
    assert (tr.target, tr.event, tr.changed, tr.singular) == ("[S5]", "double-break",
                                                              ("r1", "r2"), False)


def test_rotation_from_s4_c2_stops_on_r3():
    """Sect. 4.5.2: from ([S4,c2], -Δα) the system evolves through [S4] and [S6] and stops
    when contacting r3."""
    p = contact_pose(TASK, "c2", math.radians(22), 0.3)
    chain = [state(TASK, p)]
    for _ in range(3):
        tr = first_transition(TASK, p, Motion("alpha", -1), max_travel=1.0)
        chain.append(tr.target)
        p = tr.after
    assert chain == ["[S4,c2]", "[S4]", "[S6]", "[S6,c3]"]
    assert first_transition(TASK, p, Motion("alpha", -1)) is None  # blocked by the wall


# ---------------------------------------------------------------- the state graph
def test_graph_states_are_those_of_table_4_14(graph):
    expected = {n for names in TABLE_4_14.values() for n in names} | {"[D]"}
    assert set(graph.nodes) == expected
    assert {n for n, d in graph.nodes(data=True) if d["initial"]} == {"[S0]", "[S1]", "[S2]",
                                                                       "[S3]"}
    try:
        from replica.tasks.qualitative.sensor import POSITIONAL_STATES
    except ImportError:  # pragma: no cover
        return
    assert POSITIONAL_STATES == TABLE_4_14


def test_graph_transitions_change_one_constraint(graph):
    singular = set()
    for s, t, d in graph.edges(data=True):
        assert len(d["changed_sets"]) == 1, (s, t, d["changed_sets"])
        if d["singular"]:
            assert d["events"] == ("corner",) and len(d["changed"]) > 1
            singular.add((s, t))
        else:
            assert len(d["changed"]) == 1 and "corner" not in d["events"], (s, t, d)
            assert d["constraint"] == d["changed"]
    assert singular == {("[S0,c0]", "[S4,c2]"), ("[S4,c2]", "[S0,c0]"),
                        ("[S3,c0]", "[S5,c1]"), ("[S5,c1]", "[S3,c0]"),
                        ("[S5,c1]", "[S6,c3]"), ("[S6,c3]", "[S5,c1]")}
    # the two arrows of a singularity carry different constraints (Sect. 4.5.2)
    assert graph.edges["[S0,c0]", "[S4,c2]"]["constraint"] == ("r2",)
    assert graph.edges["[S4,c2]", "[S0,c0]"]["constraint"] == ("r0",)
    assert graph.number_of_nodes() == 17 and graph.number_of_edges() == 52
    assert not graph.has_edge("[S2]", "[S0]")  # only in one big step, through [S1]


def test_graph_holds_the_simulated_sequence(graph):
    """Sect. 4.5.3: [S0] -> [S0,c0] -> ([S5,c1,c2] -> [S5,c2] -> [S5,c1]) x 6 -> [S6,c3] ->
    [S6,c2,c3] -> [S6,c2] -> [S6,c3] -> [D], single steps spelled out: [S0,c0] -> [S5,c1,c2]
    goes through [S4,c2] and [S5,c2]; the rotations through [S5] and [S6]."""
    steps = ["[S0]", "[S0,c0]", "[S4,c2]", "[S5,c2]", "[S5,c1,c2]", "[S5,c2]", "[S5]",
             "[S5,c1]", "[S5,c1,c2]", "[S5,c2]", "[S5]", "[S5,c1]", "[S6,c3]", "[S6,c2,c3]",
             "[S6,c2]", "[S6]", "[S6,c3]", "[D]"]
    for s, t in zip(steps, steps[1:]):
        assert graph.has_edge(s, t), (s, t)
    seq = q.SECT_4_5_3_SEQUENCE
    for s, t in zip(seq, seq[1:]):
        assert nx.has_path(graph, s, t)
    e = graph.edges
    assert "-Δy, r3" in e["[S6,c3]", "[D]"]["motions"]           # ([S6,c3], -Δy, r3)
    assert "-Δα" in e["[S4,c2]", "[S4]"]["motions"]              # ([S4,c2], -Δα)
    assert "-Δx, r2" in e["[S5,c1,c2]", "[S5,c2]"]["motions"]    # the back-step
    assert "-Δα" in e["[S5]", "[S5,c1]"]["motions"] and "-Δα" in e["[S5,c2]", "[S5]"]["motions"]
    # "from [S4,c2] ... fire r1 but not r3 ... leading to an undesired state [S5,c2]"
    assert e["[S4,c2]", "[S6,c2]"]["constraint"] == ("r1",)
    assert e["[S4,c2]", "[S5,c2]"]["constraint"] == ("r3",)


# ---------------------------------------------------------------- figures
def test_figures(graph):
    fig = qf.figure_4_31(TASK)
    assert len(fig.axes) == 1
    fig2 = qf.figure_4_32(TASK)
    assert len(fig2.axes) == 3
    fig3 = qf.figure_4_33(TASK)
    labels = {t.get_text() for ax in fig3.axes for t in ax.texts}
    assert set(REGIONS) <= labels  # every region is labelled
    fig4 = qf.figure_4_34(graph)
    assert set(graph.nodes) <= {t.get_text() for t in fig4.axes[0].texts}
    with pytest.raises(ValueError, match="three"):
        qf.figure_4_32(TASK, alphas=(0.1, 0.2))
    plt.close("all")
