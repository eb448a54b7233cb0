"""The book's figure functions draw what their thesis figures show, readably: colour bars on
every activation and U-matrix map, Table 3.1's cited literature values labelled as cited, the
torque-space map of Fig. 5.14 as 2-D projections, Fig. 4.36 as labelled snapshots and Fig. 4.40
as the readings the plan sensed."""

import io
from types import SimpleNamespace

import matplotlib
import numpy as np
import pandas as pd
import pytest

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from replica.book import plotting  # noqa: E402
from replica.experiments import ch4_qualitative as qf  # noqa: E402
from replica.learning.som import SOM  # noqa: E402
from replica.tasks import qualitative as q  # noqa: E402
from replica.tasks.qualitative.plan import simulate  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def som():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(200, 3))
    y = np.array(["a", "b", "c"])[rng.integers(0, 3, 200)]
    return SOM(8, 5, topology="hexa", random_state=0).fit(X).label(X, y)


def _colorbars(fig):
    return [ax for ax in fig.axes if getattr(ax, "_colorbar", None) is not None]


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=60, metadata={"Software": None})
    return buf.getvalue()


# ---------------------------------------------------------------------- colour bars
def test_activation_panels_have_one_labelled_colour_bar(som):
    values = np.linspace(0, 1, 3 * som.n_units).reshape(3, som.n_units)
    fig = plotting.activation_panels(som, ["p1", "p2", "p3"], values, ncols=3)
    bars = _colorbars(fig)
    assert len(bars) == 1 and len(fig.axes) == 3 + 1
    assert bars[0].get_ylabel() == "mean activation (Eq. 4.1)"
    assert bars[0].get_ylim() == (0.0, 1.0)
    # the bar lies right of every map
    right = max(ax.get_position().x1 for ax in fig.axes if ax not in bars)
    assert bars[0].get_position().x0 > right
    fig = plotting.activation_panels(som, ["p1", "p2", "p3"], values, colorbar=None)
    assert not _colorbars(fig)


def test_trajectory_and_snapshot_maps_have_labelled_colour_bars(som):
    values = np.linspace(0, 1, som.n_units)
    winners = np.array([0, 1, 1, 5, 9])
    fig = plotting.activation_trajectories(som, {"0": (values, winners), "+3": (values, winners)})
    (bar,) = _colorbars(fig)
    assert "summed activation" in bar.get_ylabel()
    frames = {"+3": np.tile(values + 0.1, (2, 1)), "0": np.tile(values + 0.2, (2, 1))}
    fig = plotting.activation_snapshots(som, frames, (1, 3))
    (bar,) = _colorbars(fig)
    assert "largest value" in bar.get_ylabel()


def test_umatrix_and_map_values_have_labelled_colour_bars(som):
    fig, ax = plt.subplots()
    plotting.umatrix_labels(ax, som)
    (bar,) = _colorbars(fig)
    assert "U-matrix" in bar.get_ylabel()
    u = som.umatrix()
    assert np.allclose(bar.get_ylim(), (u.min(), u.max()))
    fig, ax = plt.subplots()
    plotting.map_values(ax, som, np.zeros(som.n_units), colorbar="hits")
    (bar,) = _colorbars(fig)
    assert bar.get_ylabel() == "hits"


# ---------------------------------------------------------------------- Table 3.1
def _table_3_1():
    rows = []
    for problem in ("easy", "hard"):
        for k, d in enumerate((2, 4, 6)):
            row = {"problem": problem, "d": d, "Theory": 16.0 - 3 * k}
            for j, m in enumerate(("One SOM", "MSOM(1)", "MSOM(2)", "BP (replica)",
                                   "LVQ1 (replica)", "One SOM (2x units)")):
                row[m], row[f"{m} sd"] = 18.0 - 2 * k + j, 0.5
            row.update({"seeds": 3, "BP cited": 16.4 - 2 * k, "LVQ cited": 17.0 - 2 * k})
            rows.append(row)
    return pd.DataFrame(rows)


def test_table_3_1_labels_the_literature_values_as_cited():
    table = _table_3_1()
    own = {"MSOM(2)": {("easy", 2): 18.4, ("easy", 4): 16.3}}
    fig = plotting.table_3_1_errors(table, own)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    cited = [lab for lab in labels if "cited" in lab]
    assert cited == ["BP, cited from Kohonen et al. 1988", "LVQ, cited from Kohonen et al. 1988"]
    assert not any("(replica)" in lab and ("thesis" in lab or "cited" in lab) for lab in labels)
    for m in ("BP (replica)", "LVQ1 (replica)", "One SOM (2x units)", "One SOM"):
        assert f"{m} (mean ± sd over seeds)" in labels
    assert "MSOM(2): thesis" in labels and "Bayes error (theory)" in labels
    # the cited points are drawn at the table's values, beside the replica's baselines
    ax = fig.axes[0]
    diamonds = [ln for ln in ax.get_lines() if ln.get_marker() == "D"]
    assert sorted(np.round(ln.get_ydata(), 3).tolist() for ln in diamonds) == sorted(
        [table[table.problem == "easy"][c].round(3).tolist() for c in ("BP cited", "LVQ cited")])
    assert _png(plotting.table_3_1_errors(table, own)) == _png(fig)


# ---------------------------------------------------------------------- Fig. 5.14
def test_som_in_torque_space_draws_readable_2d_projections():
    rng = np.random.default_rng(1)
    data = np.column_stack([rng.normal(0, 0.01, 2000), rng.normal(0, 0.01, 2000),
                            rng.normal(0, 0.001, 2000)])
    data[:20] *= 30  # a few far readings
    codebook = rng.normal(0, 0.008, (24, 3)) * [1, 1, 0.1]
    edges = np.array([[k, k + 1] for k in range(23)])
    m = SimpleNamespace(codebook=codebook, edges=edges, data=data)
    fig = plotting.som_in_torque_space(m, "cylinder")
    assert all(ax.name != "3d" for ax in fig.axes)
    assert [(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes] == [
        ("Mx (N m)", "My (N m)"), ("Mx (N m)", "Mz (N m)"), ("My (N m)", "Mz (N m)")]
    for ax, (i, j) in zip(fig.axes, plotting.TORQUE_PLANES):
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        assert (codebook[:, i] >= x0).all() and (codebook[:, i] <= x1).all()
        assert (codebook[:, j] >= y0).all() and (codebook[:, j] <= y1).all()
        # zoomed on the bulk of the data, not on the far readings
        assert x1 - x0 < 0.5 * np.ptp(data[:, i])
        assert {t.get_text() for t in ax.texts} >= {str(k) for k in range(24)}


# ---------------------------------------------------------------------- Fig. 4.36
TASK = q.QualitativeTask(1.0, 2.0, 1.1)


def test_snapshot_steps_keep_the_key_steps():
    states = (["[S0]", "[S0,c0]"] + ["[S5,c1,c2]", "[S5,c2]", "[S5,c1]"] * 6
              + ["[S6,c3]", "[S6,c2,c3]", "[S6,c2]", "[S6,c3]", "[D]"])
    steps = qf.snapshot_steps(states, 8)
    assert len(steps) == 8 and steps == sorted(set(steps))
    assert steps[0] == 0 and steps[-1] == len(states) - 1
    assert {1, 2, states.index("[S6,c3]")} <= set(steps)  # first contact, S5, S6
    assert qf.snapshot_steps(states[:3], 8) == [0, 1, 2]
    assert len(qf.snapshot_steps(states, 3)) == 3
    with pytest.raises(ValueError, match="n must be"):
        qf.snapshot_steps(states, 1)


def test_figure_4_36_is_a_few_labelled_snapshots():
    r = simulate(TASK, q.Pose(-2.0, 1.0, 0.6), backstep=0.1 * q.max_backstep(TASK))
    assert r.success and len(r.poses) > 20
    fig = qf.figure_4_36(TASK, r, n_snapshots=8, title="run")
    drawn = [ax for ax in fig.axes if ax.axison]
    assert len(drawn) == 8
    steps = qf.snapshot_steps(r.states, 8)
    assert [ax.get_title() for ax in drawn] == [f"step {k}: {r.states[k]}" for k in steps]
    for ax, k in zip(drawn, steps):  # one peg per panel, at its step's pose
        (peg,) = [p for p in ax.patches if np.allclose(
            p.get_path().vertices[:4], q.corners(TASK, r.poses[k]))]
        assert peg is not None
    assert len({(ax.get_xlim(), ax.get_ylim()) for ax in drawn}) == 1
    assert _png(qf.figure_4_36(TASK, r, n_snapshots=8, title="run")) == _png(fig)
    fig = qf.figure_4_36(TASK, r, n_snapshots=6, ncols=3)
    assert len([ax for ax in fig.axes if ax.axison]) == 6


# ---------------------------------------------------------------------- Fig. 4.40
def test_figure_4_40_plots_the_sensed_readings_coloured_by_the_map():
    true = ["P0", "P4", "P3", "P2", "P1", "P3", "P6", "P6"]
    answer = ["P0", "P4", "P3", "P2", "P4", "P3", None, "P6"]
    rng = np.random.default_rng(2)
    rd = pd.DataFrame({"observation": range(8), "true": true, "answer": answer,
                       "fx": rng.normal(size=8), "fy": rng.normal(size=8),
                       "m": rng.normal(size=8)})
    fig = qf.figure_4_40(rd, title="run")
    fx_ax, fy_ax, m_ax, strip = fig.axes
    assert [fx_ax.get_ylabel(), fy_ax.get_ylabel(), m_ax.get_ylabel()] == [
        "fx (kgf)", "fy (kgf)", "m (kgf·w)"]
    points, rings = fx_ax.collections[:2]
    assert np.allclose(points.get_offsets()[:, 1], rd.fx)
    colours = points.get_facecolors()
    assert np.allclose(colours[4], matplotlib.colors.to_rgba(qf.STATE_COLOURS["P4"]))
    assert np.allclose(colours[6], matplotlib.colors.to_rgba("white"))
    assert np.allclose(rings.get_offsets(), [[4, rd.fx[4]], [6, rd.fx[6]]])
    labels = [t.get_text() for t in fx_ax.get_legend().get_texts()]
    assert "misread (2 of 8)" in labels and "no label" in labels
    assert [t.get_text() for t in strip.get_yticklabels()] == ["true state", "map says"]
    assert len(strip.patches) == 2 * len(rd)
    with pytest.raises(ValueError, match="columns"):
        qf.figure_4_40(rd.drop(columns="answer"))
