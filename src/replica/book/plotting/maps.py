"""Plots of the book: one function per kind of thesis figure, returning a matplotlib Figure."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from replica.experiments._drawing import lattice_cells

__all__ = ["som_grid", "class_densities_1d", "data_and_maps_2d", "thesis_vs_replica",
           "table_3_1_errors", "sensor_mapping", "learning_curves", "map_values", "region_map",
           "umatrix_labels", "table_figure", "activation_panels", "insertion_signals",
           "activation_trajectory", "activation_trajectories", "map_partition",
           "activation_snapshots", "CLASS_COLOURS", "CITED_TABLE_3_1"]

CLASS_COLOURS = ("tab:blue", "tab:orange")


def som_grid(ax, som, color="k", lw=0.8, ms=2.5, **kw):
    """Draw a 2-D map in input space: units as dots, lattice neighbours joined by lines."""
    cb = np.asarray(som.codebook_, float)
    if cb.shape[1] != 2:
        raise ValueError(f"som_grid draws 2-D codebooks, got dimension {cb.shape[1]}")
    D = som.lattice_distances()
    i, j = np.nonzero(np.triu(np.isclose(D, 1.0)))
    for a, b in zip(i, j):
        ax.plot(cb[[a, b], 0], cb[[a, b], 1], color=color, lw=lw, **kw)
    ax.plot(cb[:, 0], cb[:, 1], "o", color=color, ms=ms)
    return ax


def class_densities_1d(panels: dict) -> plt.Figure:
    """Fig. 3.2: prior-weighted densities of two 1-D classes and their Bayes boundaries."""
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 3.4), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, (problem, p) in zip(axes, panels.items()):
        ax.plot(p["x"], p["p0"], color=CLASS_COLOURS[0], label=r"$P(C_0)\,p(x|C_0)$, N(0, 1)")
        lab1 = "N(2.32, 4)" if problem == "easy" else "N(0, 4)"
        ax.plot(p["x"], p["p1"], color=CLASS_COLOURS[1], label=rf"$P(C_1)\,p(x|C_1)$, {lab1}")
        for b in p["boundaries"]:
            ax.axvline(b, color="k", ls="--", lw=0.8)
        ax.set_title(f"{problem} problem, d = 1: Bayes error {100 * p['bayes_error']:.1f}%")
        ax.set_xlabel("x")
        ax.legend(fontsize=8, loc="upper right")
    axes[0].set_ylabel("density x prior")
    fig.tight_layout()
    return fig


def data_and_maps_2d(X, y, maps, n_points: int = 1000, seed: int = 0) -> plt.Figure:
    """Fig. 3.3: the 2-D data of both classes and the SOM trained on each class."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6), sharex=True, sharey=True)
    rng = np.random.default_rng(seed)
    classes = np.unique(y)
    for k, c in enumerate(classes):
        idx = np.flatnonzero(y == c)
        idx = rng.choice(idx, size=min(n_points, len(idx)), replace=False)
        axes[0].plot(X[idx, 0], X[idx, 1], ".", ms=2, alpha=0.5, color=CLASS_COLOURS[k],
                     label=f"class {c}")
        axes[1].plot(X[idx, 0], X[idx, 1], ".", ms=1.5, alpha=0.15, color=CLASS_COLOURS[k])
        som_grid(axes[1], maps[k], color=CLASS_COLOURS[k])
    axes[0].set_title("training data (a sample of each class)")
    axes[1].set_title("the SOM of each class")
    axes[0].legend(markerscale=4)
    for ax in axes:
        ax.set_xlabel("$x_1$")
        ax.set_aspect("equal")
    axes[0].set_ylabel("$x_2$")
    fig.tight_layout()
    return fig


def thesis_vs_replica(ax, x, mean, std, thesis=None, label="replica", color=None, offset=0.0):
    """Replica mean and spread over seeds (error bars) with the thesis value on the same axes."""
    x = np.asarray(x, float) + offset
    line = ax.errorbar(x, mean, yerr=std, fmt="o-", capsize=3, label=label, color=color)
    if thesis is not None:
        ax.plot(x, thesis, "s", mfc="none", ms=8, color=line[0].get_color(),
                label=f"{label}: thesis")
    return ax


#: The literature values Table 3.1 prints beside the thesis's own (Kohonen et al. 1988):
#: the column of ``summarise_table_3_1`` that holds them, its label and the replica's
#: baseline drawn in the same colour.
CITED_TABLE_3_1 = {"BP cited": ("BP, cited from Kohonen et al. 1988", "BP (replica)"),
                   "LVQ cited": ("LVQ, cited from Kohonen et al. 1988", "LVQ1 (replica)")}


def table_3_1_errors(table, thesis=None, methods=None) -> plt.Figure:
    """Table 3.1 drawn: % test error against the dimension d, one panel per problem.

    ``table`` is :func:`replica.experiments.ch3.summarise_table_3_1`'s (one row per problem
    and d; a column of means and one of standard deviations, ``"<method> sd"``, per method;
    ``Theory``, the Bayes error, dashed; the values the thesis cites from Kohonen et al.
    (1988), ``BP cited`` and ``LVQ cited``, if present). ``methods`` are the replica's columns
    drawn as mean ± sd over seeds (default: every method column but ``Theory``). ``thesis``
    (``{method: {(problem, d): value}}``) are the thesis's own results, drawn as open
    squares in the method's colour; the cited literature values are open diamonds labelled
    as cited, in the colour of the replica's baseline that stands in for them.
    """
    sd_cols = {c[:-3] for c in table.columns if c.endswith(" sd")}
    methods = [m for m in table.columns if m in sd_cols] if methods is None else list(methods)
    problems = list(dict.fromkeys(table["problem"]))
    fig, axes = plt.subplots(1, len(problems), figsize=(5.2 * len(problems), 4.0),
                             squeeze=False)
    axes = axes[0]
    colours = {m: f"C{k}" for k, m in enumerate(methods)}
    n = len(methods)
    legend = {}  # label -> handle, in the order drawn
    for ax, problem in zip(axes, problems):
        t = table[table["problem"] == problem].sort_values("d")
        d = t["d"].to_numpy(float)
        if "Theory" in t:
            h, = ax.plot(d, t["Theory"], "k--", marker="_", ms=14, lw=1.2)
            legend.setdefault("Bayes error (theory)", h)
        for k, m in enumerate(methods):
            off = 0.07 * (k - (n - 1) / 2)
            h = ax.errorbar(d + off, t[m], yerr=t[f"{m} sd"].fillna(0.0), fmt="o-", ms=4,
                            capsize=3, lw=1.2, color=colours[m])
            legend.setdefault(f"{m} (mean ± sd over seeds)", h)
            if thesis and m in thesis:
                v = [thesis[m].get((problem, int(x)), np.nan) for x in d]
                h, = ax.plot(d + off, v, "s", mfc="none", ms=8, mew=1.3, color=colours[m])
                legend.setdefault(f"{m}: thesis", h)
        for col, (label, beside) in CITED_TABLE_3_1.items():
            if col in t:
                off = 0.07 * (methods.index(beside) - (n - 1) / 2) if beside in methods else 0
                h, = ax.plot(d + off, t[col], "D", mfc="none", ms=8, mew=1.3,
                             color=colours.get(beside, "0.3"))
                legend.setdefault(label, h)
        ax.set_title(f"{problem} problem", fontsize=10)
        ax.set_xlabel("dimension d")
        ax.set_xticks(sorted(set(d)))
    axes[0].set_ylabel("% test error")
    fig.tight_layout(rect=(0, 0.2, 1, 1))
    fig.legend(list(legend.values()), list(legend), loc="lower center", ncol=3, fontsize=7.5,
               frameon=False, bbox_to_anchor=(0.5, 0.0))
    return fig


def sensor_mapping(ax, mapping, walk=None, title=None, cmap="Pastel1"):
    """Fig. 3.7: a grid world's sensor mapping, one colour and letter per symbol, the goal grey;
    with ``walk`` (a list of cells) the path is drawn over it (Fig. 3.6)."""
    g = mapping.grid
    img = np.where(g < 0, np.nan, g).astype(float)
    cm = plt.get_cmap(cmap).copy()
    cm.set_bad("0.55")
    ax.imshow(img, cmap=cm, vmin=-0.5, vmax=max(8, mapping.n_symbols) - 0.5)
    n = mapping.size
    for y in range(n):
        for x in range(n):
            if g[y, x] >= 0:
                ax.text(x, y, mapping.alphabet[g[y, x]], ha="center", va="center", fontsize=7,
                        color="0.25")
    ax.set_xticks(np.arange(-0.5, n, 1), minor=True)
    ax.set_yticks(np.arange(-0.5, n, 1), minor=True)
    ax.grid(which="minor", color="w", lw=0.6)
    ax.tick_params(which="both", length=0, labelbottom=False, labelleft=False)
    if walk is not None:
        xy = np.asarray(walk, dtype=float)
        ax.plot(xy[:, 0], xy[:, 1], "-o", color="k", ms=3, lw=1.2)
        ax.plot(xy[0, 0], xy[0, 1], "s", color="k", ms=7, mfc="none")
    if title:
        ax.set_title(title)
    return ax


def learning_curves(ax, runs, window=25, references=None, title=None, max_steps=100):
    """Steps to goal vs trials: each run smoothed by a moving average of ``window`` trials, with
    optional horizontal reference levels ``{label: steps}``."""
    from replica.learning.qlearning import moving_average

    for k, r in enumerate(runs):
        ax.plot(np.arange(1, len(r.steps) + 1), moving_average(r.steps, window), lw=0.9,
                label=f"run {k + 1}")
    styles = iter([("k", ":"), ("0.4", "--"), ("tab:red", "-.")])
    for label, level in (references or {}).items():
        c, ls = next(styles)
        ax.axhline(level, color=c, ls=ls, lw=1, label=f"{label} ({level:.1f})")
    ax.set_ylim(0, max_steps * 1.02)
    ax.set_xlabel("trial")
    ax.set_ylabel(f"steps to goal (moving average of {window})")
    if title:
        ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc="upper right")
    return ax


def _colorbar_beside(ax, cmap, vmin, vmax, label):
    """A colour bar of ``cmap`` over [vmin, vmax] labelled ``label``, beside one axes (as
    tall as the drawn map, whatever its aspect)."""
    from matplotlib.cm import ScalarMappable
    from mpl_toolkits.axes_grid1 import make_axes_locatable

    sm = ScalarMappable(norm=plt.Normalize(vmin, vmax), cmap=plt.get_cmap(cmap))
    cax = make_axes_locatable(ax).append_axes("right", size="3%", pad=0.08)
    cb = ax.figure.colorbar(sm, cax=cax)
    cb.set_label(label, fontsize=8)
    cb.ax.tick_params(labelsize=7)
    return cb


def _colorbar_right(fig, cmap, vmin, vmax, label, width=0.12, room=0.75):
    """One colour bar of ``cmap`` over [vmin, vmax] labelled ``label`` on the right of all the
    figure's panels, in a strip of ``room`` inches made after the layout is tightened."""
    from matplotlib.cm import ScalarMappable

    axes = [a for a in fig.axes if a.get_visible() and a.axison]
    w = fig.get_figwidth()
    right = 1.0 - room / w
    fig.subplots_adjust(right=right)
    boxes = [a.get_position() for a in axes]
    lo, hi = min(b.y0 for b in boxes), max(b.y1 for b in boxes)
    cax = fig.add_axes([right + 0.12 / w, lo, width / w, hi - lo])
    sm = ScalarMappable(norm=plt.Normalize(vmin, vmax), cmap=plt.get_cmap(cmap))
    cb = fig.colorbar(sm, cax=cax)
    cb.set_label(label, fontsize=8)
    cb.ax.tick_params(labelsize=7)
    return cb


def map_values(ax, som, values, cmap="gray", vmin=0.0, vmax=1.0, title=None, colorbar=None):
    """Per-unit values on the map lattice (hexagons), e.g. mean activations (Fig. 4.3); with
    ``colorbar`` (its label) a colour bar of the grey levels is drawn beside the map."""
    cm = plt.get_cmap(cmap)
    norm = plt.Normalize(vmin, vmax)
    lattice_cells(ax, som, cm(norm(np.asarray(values, float))))
    if title:
        ax.set_title(title, fontsize=9)
    if colorbar:
        _colorbar_beside(ax, cmap, vmin, vmax, colorbar)
    return ax


def region_map(ax, som, classes, regions, title=None, colors=None):
    """Units labelled by the state whose region they belong to (Fig. 4.4); units in several
    regions are drawn as white-filled circles (overlapping units), units in none grey."""
    regions = np.asarray(regions, bool)
    k = regions.sum(axis=0)
    cmap = plt.get_cmap("tab20")
    colors = colors or [cmap(i % 20) for i in range(len(classes))]
    face = np.array([(0.85, 0.85, 0.85, 1.0)] * som.n_units)
    for u in range(som.n_units):
        if k[u] == 1:
            face[u] = colors[int(np.flatnonzero(regions[:, u])[0])]
    pos = lattice_cells(ax, som, face)
    over = k > 1
    ax.plot(pos[over, 0], pos[over, 1], "o", mfc="w", mec="k", ms=4, lw=0)
    from matplotlib.patches import Patch

    handles = [Patch(color=colors[i], label=str(c)) for i, c in enumerate(classes)]
    handles.append(plt.Line2D([], [], marker="o", mfc="w", mec="k", ls="", label="overlap"))
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def umatrix_labels(ax, som, title=None):
    """The U-matrix in grey levels (far = dark) with each unit's first and second label;
    unlabelled units as dots (Fig. 4.13); a colour bar gives the distances."""
    u = som.umatrix().ravel()
    cm = plt.get_cmap("gray_r")
    pos = lattice_cells(ax, som, cm(plt.Normalize(u.min(), u.max())(u)))
    _colorbar_beside(ax, "gray_r", float(u.min()), float(u.max()),
                     "U-matrix: distance to neighbours")
    for i in range(som.n_units):
        lab, sec = som.label_index_[i], som.second_label_index_[i]
        if lab < 0:
            ax.plot(pos[i, 0], pos[i, 1], ".", color="tab:red", ms=3)
            continue
        text = str(som.classes_[lab]) + ("" if sec < 0 else f"\n{som.classes_[sec]}")
        ax.text(pos[i, 0], pos[i, 1], text, ha="center", va="center", fontsize=5,
                color="tab:blue")
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def table_figure(table, title=None, fmt="{:.0f}", sd=None):
    """Draw a DataFrame as a table (confusion matrices), optionally with a ``sd`` table."""
    fig, ax = plt.subplots(figsize=(0.9 * (table.shape[1] + 1), 0.32 * (table.shape[0] + 2)))
    ax.axis("off")
    cells = []
    for r in table.index:
        row = []
        for c in table.columns:
            v = table.loc[r, c]
            text = "-" if (v == 0 or v != v) else fmt.format(v)
            if sd is not None and v and v == v:
                text += f" ±{sd.loc[r, c]:.0f}"
            row.append(text)
        cells.append(row)
    t = ax.table(cellText=cells, rowLabels=[str(i) for i in table.index],
                 colLabels=[str(c) for c in table.columns], loc="center", cellLoc="center")
    t.auto_set_font_size(False)
    t.set_fontsize(7)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return fig


def activation_panels(som, states, mean_activation, ncols=None, suptitle=None,
                      colorbar="mean activation (Eq. 4.1)"):
    """Figs. 4.3, 4.6, 4.7, 4.9, 4.10: one map per state, its mean activation in grey levels
    (black 0, white 1), with one colour bar labelled ``colorbar`` for all the panels."""
    n = len(states)
    ncols = ncols or (n // 2 if n > 3 and n % 2 == 0 else n)
    nrows = -(-n // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(2.6 * ncols, 1.9 * nrows), squeeze=False)
    for ax, s, a in zip(axes.flat, states, mean_activation):
        map_values(ax, som, a, title=s)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    if suptitle:
        fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout()
    if colorbar:
        _colorbar_right(fig, "gray", 0.0, 1.0, colorbar)
    return fig


# ---------------------------------------------------------------------------- Sect. 4.4
def insertion_signals(runs: dict, suptitle=None) -> plt.Figure:
    """Fig. 4.23: the six sensor signals of one insertion per offset, forces above (N) and
    torques below (N m), with the detected contact and the release marked."""
    n = len(runs)
    fig, axes = plt.subplots(2, n, figsize=(3.0 * n, 4.2), sharex=True, sharey="row",
                             squeeze=False)
    for j, (label, r) in enumerate(runs.items()):
        t = np.arange(r.n_samples)
        for row, names in ((0, ("Fx", "Fy", "Fz")), (1, ("Mx", "My", "Mz"))):
            ax = axes[row, j]
            for k, name in enumerate(names):
                ax.plot(t, r.wrench[:, 3 * row + k], lw=1, label=name)
            if r.contact_index is not None:
                ax.axvline(r.contact_index, color="k", ls=":", lw=0.8)
            ax.axvline(r.release_index, color="0.5", ls="--", lw=0.8)
        axes[0, j].set_title(f"offset {label} mm" + ("" if r.seated else " (not seated)"),
                             fontsize=9)
        axes[1, j].set_xlabel("sample")
    axes[0, 0].set_ylabel("force (N)")
    axes[1, 0].set_ylabel("torque (N m)")
    axes[0, -1].legend(fontsize=7, loc="lower left")
    axes[1, -1].legend(fontsize=7, loc="lower left")
    if suptitle:
        fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout()
    return fig


def activation_trajectory(ax, som, values, winners, title=None, color="tab:red"):
    """Figs. 4.24, 4.26, 4.29: an activation pattern in grey levels with the trajectory of
    the winners drawn over it as arrows (a square marks the first winner)."""
    map_values(ax, som, values, title=title)
    pos = som.positions() * [1, -1]
    w = np.asarray(winners)
    keep = np.concatenate([[True], w[1:] != w[:-1]])
    p = pos[w[keep]]
    for a, b in zip(p[:-1], p[1:]):
        ax.annotate("", xy=b, xytext=a, arrowprops=dict(arrowstyle="->", color=color, lw=0.9,
                                                        shrinkA=1, shrinkB=1))
    ax.plot(p[0, 0], p[0, 1], "s", mfc="none", mec=color, ms=6)
    return ax


def activation_trajectories(som, patterns: dict, ncols=None, suptitle=None,
                            colorbar="summed activation (Eq. 4.1), scaled to [0, 1]"
                            ) -> plt.Figure:
    """One :func:`activation_trajectory` panel per label: ``{label: (values, winners)}``, with
    one colour bar labelled ``colorbar`` for all the panels."""
    n = len(patterns)
    ncols = ncols or min(n, 4)
    nrows = -(-n // ncols)
    w = 0.22 * som.xdim + 0.6
    fig, axes = plt.subplots(nrows, ncols, figsize=(w * ncols, (0.2 * som.ydim + 0.6) * nrows),
                             squeeze=False)
    for ax, (label, (values, winners)) in zip(axes.flat, patterns.items()):
        activation_trajectory(ax, som, values, winners, title=f"offset {label} mm")
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    if suptitle:
        fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout()
    if colorbar:
        _colorbar_right(fig, "gray", 0.0, 1.0, colorbar)
    return fig


def map_partition(ax, som, classes, unit_class, dangerous=(), title=None):
    """Figs. 4.25, 4.27, 4.30: every unit carries the label of its region; regions of safe
    insertions light grey, dangerous ones dark grey, the start and end regions (B, E) white;
    thick lines separate the regions."""
    classes = np.asarray(classes)
    lab = classes[np.asarray(unit_class)]
    shade = {c: ((1.0, 1.0, 1.0, 1.0) if c in ("B", "E") else
                 (0.45, 0.45, 0.45, 1.0) if c in dangerous else (0.82, 0.82, 0.82, 1.0))
             for c in classes}
    pos = lattice_cells(ax, som, [shade[c] for c in lab], edgecolor="0.7")
    D = som.lattice_distances()
    i, j = np.nonzero(np.triu(np.isclose(D, 1.0)))
    for a, b in zip(i, j):
        if lab[a] != lab[b]:
            mid = (pos[a] + pos[b]) / 2
            d = pos[b] - pos[a]
            n = np.array([-d[1], d[0]]) / np.hypot(*d) / (2 * np.sqrt(3))   # half an edge
            ax.plot([mid[0] - n[0], mid[0] + n[0]], [mid[1] - n[1], mid[1] + n[1]], "k", lw=1.2)
    for u, c in enumerate(lab):
        ax.text(pos[u, 0], pos[u, 1], c, ha="center", va="center", fontsize=5.5,
                color="w" if c in dangerous else "k")
    from matplotlib.patches import Patch

    handles = [Patch(fc=(0.82, 0.82, 0.82), ec="0.5", label="safe"),
               Patch(fc=(0.45, 0.45, 0.45), ec="0.5", label="dangerous"),
               Patch(fc="w", ec="0.5", label="B / E: before contact / after release")]
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    if title:
        ax.set_title(title, fontsize=9)
    return ax


def activation_snapshots(som, frames: dict, after_contact, suptitle=None,
                         colorbar="activation (Eq. 4.1) / its largest value") -> plt.Figure:
    """Fig. 4.28: instantaneous activations, one column per run and one row per instant
    (time runs downwards), each scaled to its largest value; one colour bar labelled
    ``colorbar``."""
    labels = list(frames)
    nrows = len(after_contact)
    fig, axes = plt.subplots(nrows, len(labels), figsize=(2.6 * len(labels), 1.7 * nrows),
                             squeeze=False)
    for j, label in enumerate(labels):
        for i, k in enumerate(after_contact):
            a = frames[label][i]
            map_values(axes[i, j], som, a / a.max(),
                       title=(f"offset {label} mm\n" if i == 0 else "") + f"contact + {k}")
    if suptitle:
        fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout()
    if colorbar:
        _colorbar_right(fig, "gray", 0.0, 1.0, colorbar)
    return fig


