"""The book's plots of the simulated cell (thesis Sect. 5.3 and the beyond-the-thesis chapter):
maps in torque space, insertion times, success curves, policy maps, torque maps, information
bars and the seed and condition curves."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["som_in_torque_space", "voronoi_slice", "insertion_times", "success_blocks",
           "success_vs_time", "policy_map", "capture_sensitivity", "torque_map",
           "information_bars", "seed_curves", "condition_curves", "calibration_history",
           "mechanism_scatter",
           "TORQUE_PLANES", "_TORQUE_NAMES"]


TORQUE_PLANES = ((0, 1), (0, 2), (1, 2))


_TORQUE_NAMES = ("Mx", "My", "Mz")


def som_in_torque_space(som_map, title=None, planes=TORQUE_PLANES,
                        quantiles=(0.01, 0.99)) -> plt.Figure:
    """Figs. 5.14/5.22/5.28: the map in the space of the filtered torques, as its projections
    on pairs of components (``planes``; default (Mx, My), the plane the thesis projects the
    map on, then (Mx, Mz) and (My, Mz)): a sample of the training data in grey, the units
    joined to their lattice neighbours and numbered. Each panel spans the ``quantiles`` of
    the data (and every unit), so that the few far readings do not shrink the map to a dot;
    the number of sample points outside is printed in the corner."""
    cb, data = np.asarray(som_map.codebook, float), np.asarray(som_map.data, float)
    fig, axes = plt.subplots(1, len(planes), figsize=(4.0 * len(planes), 4.0), squeeze=False)
    for ax, (i, j) in zip(axes[0], planes):
        lo = np.minimum(np.quantile(data[:, [i, j]], quantiles[0], axis=0),
                        cb[:, [i, j]].min(axis=0))
        hi = np.maximum(np.quantile(data[:, [i, j]], quantiles[1], axis=0),
                        cb[:, [i, j]].max(axis=0))
        pad = 0.08 * np.where(hi > lo, hi - lo, 1e-9)
        lo, hi = lo - pad, hi + pad
        out = ~((data[:, [i, j]] >= lo) & (data[:, [i, j]] <= hi)).all(axis=1)
        ax.scatter(data[~out, i], data[~out, j], s=2, color="0.72", alpha=0.5, lw=0,
                   rasterized=True)
        for a, b in som_map.edges:
            ax.plot(cb[[a, b], i], cb[[a, b], j], color="k", lw=0.7)
        ax.plot(cb[:, i], cb[:, j], "o", color="tab:red", ms=4, zorder=3)
        for k, (x, y) in enumerate(cb[:, [i, j]]):
            ax.annotate(str(k), (x, y), xytext=(3, 3), textcoords="offset points", fontsize=6,
                        color="tab:red", zorder=4)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_xlabel(f"{_TORQUE_NAMES[i]} (N m)")
        ax.set_ylabel(f"{_TORQUE_NAMES[j]} (N m)")
        ax.ticklabel_format(style="sci", scilimits=(-2, 2), axis="both")
        ax.set_title(f"({_TORQUE_NAMES[i]}, {_TORQUE_NAMES[j]})", fontsize=9)
        ax.text(0.98, 0.02, f"{int(out.sum())} of {len(data)} sample points outside",
                transform=ax.transAxes, ha="right", va="bottom", fontsize=6.5, color="0.35")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def voronoi_slice(som_map, title=None) -> plt.Figure:
    """Figs. 5.15/5.23/5.29: the winner unit over the (Mx, My) plane at the data's median Mz,
    with the units' (Mx, My) and their numbers."""
    fig, ax = plt.subplots(figsize=(5, 4.2))
    ext = [som_map.mx[0], som_map.mx[-1], som_map.my[0], som_map.my[-1]]
    ax.imshow(som_map.voronoi, origin="lower", extent=ext, aspect="auto", cmap="tab20",
              interpolation="nearest", alpha=0.55)
    ax.contour(som_map.mx, som_map.my, som_map.voronoi,
               levels=np.arange(som_map.codebook.shape[0]) + 0.5, colors="k", linewidths=0.4)
    for k, (x, y) in enumerate(som_map.codebook[:, :2]):
        ax.text(x, y, str(k), fontsize=7, ha="center", va="center")
    ax.set_xlim(ext[:2])
    ax.set_ylim(ext[2:])
    ax.set_xlabel("Mx (N m)")
    ax.set_ylabel("My (N m)")
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def insertion_times(curve, rated, thesis_note=None, title=None) -> plt.Figure:
    """Figs. 5.16/5.24/5.30/5.33: insertion time per trial (failures at ``rated`` s) and its
    moving average."""
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.plot(curve.trial, curve.time, ".", ms=1, color="0.7")
    ax.plot(curve.trial, curve.smoothed, color="tab:blue", lw=1.5, label="moving average")
    ax.set_ylim(0, rated * 1.05)
    ax.set_xlabel("trial")
    ax.set_ylabel("insertion time (s)")
    if title:
        ax.set_title(title, fontsize=10)
    if thesis_note:
        ax.text(0.99, 0.03, thesis_note, transform=ax.transAxes, ha="right", fontsize=8)
    return fig


def success_blocks(blocks, thesis=None, title=None, label=None, ax=None) -> plt.Figure:
    """Figs. 5.17/5.25/5.31/5.34: per cent of successes per block of trials; ``thesis`` is a
    list of (first trial, last trial, per cent) drawn as horizontal segments."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 3))
    else:
        fig = ax.figure
    mid = (blocks.first_trial + blocks.last_trial) / 2
    ax.plot(mid, blocks.success, "-o", ms=3, label=label or "replica")
    for a, b, v in thesis or []:
        ax.plot([a, b], [v, v], color="tab:red", lw=2, alpha=0.7)
    if thesis:
        ax.plot([], [], color="tab:red", lw=2, alpha=0.7, label="thesis")
    ax.set_ylim(0, 100)
    ax.set_xlabel("trial")
    ax.set_ylabel("successful insertions (%)")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def success_vs_time(curves, title=None, marks=None) -> plt.Figure:
    """Figs. 5.20/5.26/5.32/5.35: cumulative probability of insertion against time, one line
    per controller; ``marks`` are thesis points (time, probability, label)."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for name, g in curves.groupby("controller", sort=False):
        ax.plot(g.time, g.probability, label=name)
    for t, p, lab in marks or []:
        ax.plot([t], [p], "x", color="tab:red", ms=8)
        ax.annotate(lab, (t, p), textcoords="offset points", xytext=(4, 4), fontsize=7,
                    color="tab:red")
    ax.set_ylim(0, 1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("probability of insertion")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def policy_map(pm, title=None) -> plt.Figure:
    """The learnt policy (beyond the thesis): the best action per SOM unit (rows) and location
    region (columns), drawn as arrows; empty where the state was never visited."""
    fig, ax = plt.subplots(figsize=(7, 6))
    pm = pm[pm.visits > 0]
    region = pm.ix + 3 * pm.iy + 9 * pm.angle_segment
    ang = np.deg2rad(45.0 * pm.best_action.clip(upper=7))
    rot = pm.best_action >= 8
    ax.quiver(region[~rot], pm.unit[~rot], np.cos(ang[~rot]), np.sin(ang[~rot]),
              pivot="mid", scale=30, width=0.004)
    ax.scatter(region[rot], pm.unit[rot], marker="o", facecolors="none", edgecolors="tab:red",
               label="rotation")
    ax.set_xlabel("location region (ix + 3 iy + 9 angle segment)")
    ax.set_ylabel("SOM unit")
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def capture_sensitivity(table, thesis_pct=None, chosen=None, title=None) -> plt.Figure:
    """Random-policy success of the cylinder against the tangential damping gain, one line per
    edge break (``table`` from ``ch5_cell.capture_sensitivity``); ``thesis_pct`` draws the
    thesis's early success rate, ``chosen`` marks the model's (edge break, gain)."""
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for edge, g in table.groupby("edge_break"):
        ax.plot(g.tangential_gain * 1e3, g.success_pct, "-o", ms=4,
                label=f"edge break {edge * 1e3:.2f} mm")
    if thesis_pct is not None:
        ax.axhline(thesis_pct, color="tab:red", lw=1.5, alpha=0.7,
                   label="thesis, first 500 trials")
    if chosen is not None:
        sel = table[np.isclose(table.edge_break, chosen[0])
                    & np.isclose(table.tangential_gain, chosen[1])]
        ax.plot(sel.tangential_gain * 1e3, sel.success_pct, "s", ms=10, mfc="none",
                color="k", label="the model's values")
    ax.set_xlabel("tangential damping gain (mm/s per N)")
    ax.set_ylabel("random insertions within 20 s (%)")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def _finish_panels(fig, axes, ylabel, title=None) -> plt.Figure:
    """Label the first of a row of panels, add the figure's title and tighten the layout."""
    axes[0].set_ylabel(ylabel)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def torque_map(table, title=None) -> plt.Figure:
    """Static torque maps (:func:`replica.experiments.ch5_diagnostics.torque_maps`): the
    filtered Mz at rest against the yaw error, one line per offset radius, one panel per
    grasp stiffness; the number of contacts MuJoCo reports is printed beside each point."""
    grasps = sorted(table["grasp"].unique())
    fig, axes = plt.subplots(1, len(grasps), figsize=(5.2 * len(grasps), 3.6), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, g in zip(axes, grasps):
        t = table[(table["grasp"] == g) & ~table["inserted"]]
        for r, sub in t.groupby("r_mm"):
            m = sub.groupby("yaw").agg(Mz=("Mz", "mean"), n=("n_contacts", "median"))
            ax.plot(m.index, 1e3 * m["Mz"], "o-", ms=3, label=f"{r:.1f} mm")
            for y, row in m.iterrows():
                ax.annotate(f"{row['n']:.0f}", (y, 1e3 * row["Mz"]), fontsize=6,
                            xytext=(2, 2), textcoords="offset points")
        ax.axhline(0, color="0.7", lw=0.6)
        ax.set(xlabel="yaw error (degrees)", title=f"grasp {g:g} N m/rad")
        ax.legend(fontsize=7, title="offset", title_fontsize=7)
    return _finish_panels(fig, axes, "filtered Mz at rest (mN m)", title)


def information_bars(table, title=None) -> plt.Figure:
    """What the state tells about the correct action
    (:func:`replica.experiments.ch5_diagnostics.information_table`): the share of the
    target's entropy the SOM unit and the unit x region remove, per peg and cell variant, for
    the octant towards the hole and the sign of the yaw error."""
    t = table[table["source"] != "raw torques"].copy()
    t["share"] = t["I"] / t["H"]
    targets = [x for x in ("octant", "yaw_sign") if x in set(t["target"])]
    fig, axes = plt.subplots(1, len(targets), figsize=(5.5 * len(targets), 3.6), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, target in zip(axes, targets):
        s = t[t["target"] == target]
        labels = [f"{p}\n{v}" for p, v in s[["peg", "variant"]].drop_duplicates().values]
        x = np.arange(len(labels))
        for k, src in enumerate(("SOM unit", "unit x region")):
            vals = s[s["source"] == src]["share"].to_numpy()
            ax.bar(x + (k - 0.5) * 0.38, vals, 0.38, label=src)
        ax.set_xticks(x, labels, fontsize=6)
        ax.set(title=target.replace("_", " "), ylim=(0, 1))
        ax.legend(fontsize=7)
    return _finish_panels(fig, axes, "I / H (share of the entropy removed)", title)


def seed_curves(curves: dict, thesis: dict | None = None, title=None) -> plt.Figure:
    """Learning curves over seeds (:func:`replica.experiments.ch5.learning_seeds`): one panel
    per run, each seed's per-block success as a thin line, their mean with a band of one
    standard deviation, and the thesis's values (``thesis``: run -> list of (first trial,
    last trial, per cent)) as horizontal segments on the same axes."""
    fig, axes = plt.subplots(1, len(curves), figsize=(4.6 * len(curves), 3.3), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, (name, df) in zip(axes, curves.items()):
        mid = lambda d: (d.first_trial + d.last_trial) / 2
        per_seed = df[~df.seed.isin(["mean", "std"])]
        for _, d in per_seed.groupby("seed"):
            ax.plot(mid(d), d.success, color="0.6", lw=0.8)
        m = df[df.seed == "mean"].reset_index(drop=True)
        sd = df[df.seed == "std"].reset_index(drop=True)["success"].fillna(0.0)
        ax.plot(mid(m), m.success, "-o", ms=3, color="tab:blue",
                label=f"mean of {per_seed.seed.nunique()} seeds")
        ax.fill_between(mid(m), m.success - sd, m.success + sd, color="tab:blue", alpha=0.2)
        for a, b, v in (thesis or {}).get(name, []):
            ax.plot([a, b], [v, v], color="tab:red", lw=2, alpha=0.7)
        if (thesis or {}).get(name):
            ax.plot([], [], color="tab:red", lw=2, alpha=0.7, label="thesis")
        ax.set(title=name, xlabel="trial", ylim=(0, 100))
        ax.legend(fontsize=7)
    return _finish_panels(fig, axes, "successful insertions (%)", title)


def condition_curves(table, title=None) -> plt.Figure:
    """Learning curves of several conditions over seeds
    (:func:`replica.experiments.ch6.learning_table`): one panel per peg, per condition the
    mean over seeds of the success per block with a band of one standard deviation (none with
    a single seed)."""
    pegs = list(dict.fromkeys(table["peg"]))
    fig, axes = plt.subplots(1, len(pegs), figsize=(5.2 * len(pegs), 3.6), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, peg in zip(axes, pegs):
        part = table[table["peg"] == peg]
        for cond, g in part.groupby("condition", sort=False):
            stats = g.groupby(["first_trial", "last_trial"])["success"].agg(["mean", "std"])
            stats = stats.reset_index()
            mid = (stats.first_trial + stats.last_trial) / 2
            line, = ax.plot(mid, stats["mean"], "-o", ms=3, label=cond)
            sd = stats["std"].fillna(0.0)
            ax.fill_between(mid, stats["mean"] - sd, stats["mean"] + sd,
                            color=line.get_color(), alpha=0.15)
        ax.set(title=f"{peg} ({part.seed.nunique()} seeds)", xlabel="trial", ylim=(0, 100))
        ax.legend(fontsize=7)
    return _finish_panels(fig, axes, "successful insertions (%)", title)


def calibration_history(hist, title=None) -> plt.Figure:
    """The cell's study: each complete point's misfit (pruned points marked at the bottom) and
    the best so far, against the point's number
    (``replica.experiments.ch5_calibration.history``)."""
    fig, ax = plt.subplots(figsize=(6.0, 3.2))
    done = hist[hist["state"] == "COMPLETE"]
    ax.scatter(done["number"], done["value"], s=14, color="tab:blue", label="point")
    ax.step(hist["number"], hist["best so far"], where="post", color="k", lw=1.2,
            label="best so far")
    pruned = hist[hist["state"] == "PRUNED"]
    if len(pruned):
        low = float(done["value"].min()) if len(done) else 1.0
        ax.scatter(pruned["number"], np.full(len(pruned), low), marker="x", color="0.5",
                   s=14, label="pruned (20 s rates)")
    ax.set_yscale("log")
    ax.set_xlabel("point")
    ax.set_ylabel("misfit (squared misses in tolerances)")
    ax.legend(frameon=False, fontsize=8)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    return fig


def mechanism_scatter(summary, thesis_pct=None, title=None) -> plt.Figure:
    """The mechanism map (:func:`replica.experiments.ch5_mechanism.mechanism_summary`): per
    peg, each setting's random rate within 20 s against what all three torques tell of the yaw
    sign above chance, labelled by setting; ``thesis_pct`` ({peg: %}) draws the thesis's
    random rate."""
    ycol = "yaw_sign over chance, Mx, My, Mz (points)"
    pegs = list(summary["peg"].unique())
    fig, axes = plt.subplots(1, len(pegs), figsize=(5.6 * len(pegs), 4.0), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, peg in zip(axes, pegs):
        s = summary[summary["peg"] == peg]
        ax.plot(s["random within 20 s (%)"], s[ycol], "o", ms=5)
        for _, r in s.iterrows():
            ax.annotate(r["setting"], (r["random within 20 s (%)"], r[ycol]), fontsize=6,
                        xytext=(3, 2), textcoords="offset points")
        if thesis_pct and peg in thesis_pct:
            ax.axvline(thesis_pct[peg], color="tab:red", lw=1.2, alpha=0.7,
                       label="thesis, random within 20 s")
            ax.legend(fontsize=7)
        ax.axhline(0, color="0.7", lw=0.6)
        ax.set(xlabel="random insertions within 20 s (%)", title=peg)
    return _finish_panels(fig, axes, "yaw sign: accuracy above chance (points)", title)
