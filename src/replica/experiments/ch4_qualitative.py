"""The figures of the qualitative model and of its simulated sensor (thesis Sects. 4.5.1-4.5.4:
Figs. 4.31-4.34, 4.36-4.38 and 4.40): drawings of the constraint model of
:mod:`replica.tasks.qualitative`, of the plan executor's runs and of the sensor's readings and
map."""

from __future__ import annotations

import math

import numpy as np

from replica.experiments.ch4 import draw_state
from replica.learning.som import SOM
from replica.tasks import peg2d
from replica.tasks.qualitative.graph import state_graph
from replica.tasks.qualitative.model import (
    CONSTRAINTS,
    DEFAULT_TASK,
    REGIONS,
    Pose,
    QualitativeTask,
    check_pose,
    check_task,
    contact_pose,
    corners,
    cos_sin_tan,
    parse_state,
    region_values,
    state,
)
from replica.tasks.qualitative.sensor import (
    CONTACT_STATES,
    N_CONTACTS,
    PERCEPTION_STATES,
    ForceSensor,
    check_magnitudes,
    check_sensor,
    check_state,
    peg_axes,
    wrench,
)

__all__ = ["draw_state_graph", "region_map", "figure_4_31", "figure_4_32", "figure_4_33",
           "figure_4_34", "snapshot_steps", "figure_4_36", "figure_4_37", "figure_4_38",
           "figure_4_40", "GRAPH_LAYOUT", "STATE_COLOURS"]

# ------------------------------------------------------------------ drawing
#: Positions of the states in Fig. 4.34 (initial states on top, the goal at the bottom).
GRAPH_LAYOUT = {
    "[S0]": (0.0, 9.0), "[S1]": (3.5, 9.0), "[S2]": (7.0, 9.0), "[S3]": (10.5, 9.0),
    "[S0,c0]": (0.0, 6.5), "[S4]": (3.5, 6.5), "[S5]": (7.0, 6.5), "[S3,c0]": (10.5, 6.5),
    "[S4,c2]": (1.2, 5.0), "[S5,c2]": (5.3, 5.0), "[S5,c1]": (9.6, 4.6),
    "[S5,c1,c2]": (7.4, 3.1), "[S6]": (3.5, 2.4), "[S6,c2]": (0.3, 1.2),
    "[S6,c3]": (8.8, 0.8), "[S6,c2,c3]": (2.0, -1.2), "[D]": (6.0, -2.0),
}


_KIND_COLOURS = {"free": "#ffffff", "contact": "#dbe9f6", "goal": "#c7e9c0"}


def draw_state_graph(graph, ax=None, pos=None, font_size: float = 8.0):
    """Draw a :func:`state_graph` like Fig. 4.34 on ``ax``: states as boxes (free white,
    contact blue, goal green, initial states bold); each transition an arrow labelled with its
    constraint, both directions of a pair sharing one double-headed arrow when they carry the
    same label; singular transitions as two separate red arrows (Sect. 4.5.2)."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(11, 9))
    pos = dict(GRAPH_LAYOUT if pos is None else pos)
    missing = sorted(n for n in graph.nodes if n not in pos)
    for k, n in enumerate(missing):  # states the layout does not know: a column on the right
        pos[n] = (13.0, 9.0 - 1.5 * k)
    done = set()
    for s, t, d in graph.edges(data=True):
        if (s, t) in done:
            continue
        back = graph.get_edge_data(t, s)
        label = ",".join(d["constraint"])
        both = (back is not None and not d["singular"] and not back["singular"]
                and back["constraint"] == d["constraint"])
        colour = "firebrick" if d["singular"] else "0.2"
        rad = 0.0 if both else (0.18 if d["singular"] else 0.08)
        ax.annotate("", xy=pos[t], xytext=pos[s],
                    arrowprops=dict(arrowstyle="<|-|>" if both else "-|>", color=colour,
                                    lw=1.6 if d["singular"] else 1.0, shrinkA=17, shrinkB=17,
                                    ls="--" if d["singular"] else "-",
                                    connectionstyle=f"arc3,rad={rad}"), zorder=1)
        p, q = np.asarray(pos[s], float), np.asarray(pos[t], float)
        mid = 0.5 * (p + q) + 0.5 * rad * np.array([q[1] - p[1], p[0] - q[0]])
        ax.text(*mid, label, fontsize=font_size - 1, color=colour, ha="center", va="center",
                zorder=3, bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.85))
        done.add((s, t))
        if both:
            done.add((t, s))
    for n, d in graph.nodes(data=True):
        ax.text(*pos[n], n, ha="center", va="center", fontsize=font_size, zorder=4,
                fontweight="bold" if d.get("initial") else "normal",
                bbox=dict(boxstyle="round,pad=0.35", fc=_KIND_COLOURS.get(d.get("kind"), "w"),
                          ec="black", lw=1.6 if d.get("initial") else 0.8))
    xs, ys = zip(*(pos[n] for n in graph.nodes))
    ax.set_xlim(min(xs) - 1.2, max(xs) + 1.2)
    ax.set_ylim(min(ys) - 0.8, max(ys) + 0.8)
    ax.set_axis_off()
    return ax


_REGION_COLOURS = {"S0": "#fde0c5", "S1": "#fbb4ae", "S2": "#b3cde3", "S3": "#ccebc5",
                   "S4": "#decbe4", "S5": "#fed9a6", "S6": "#e5d8bd", "D": "#a1d99b"}


def region_map(task: QualitativeTask, X, Y, alpha: float) -> np.ndarray:
    """The region index (into :data:`REGIONS`) of ``LL = (X, Y)`` at tilt ``alpha``, -1 where
    the peg would penetrate the material (arrays of any matching shape; Fig. 4.33)."""
    check_task(task)
    X, Y = np.broadcast_arrays(np.asarray(X, float), np.asarray(Y, float))
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(Y))):
        raise ValueError("X and Y must be finite")
    if not (isinstance(alpha, int | float | np.floating) and math.isfinite(alpha)):
        raise ValueError(f"alpha must be a finite number (radians), got {alpha!r}")
    ca, sa, ta = cos_sin_tan(alpha)
    hw = 0.5 * task.Wh
    r0, r1, r2, r3, r4, r5, r6 = region_values(task, X, Y, ca, ta)
    left = np.where(Y + task.Hp * ca >= 0, r2 >= 0, X - task.Hp * sa >= -hw)
    right = np.where(Y + task.Wp * sa >= 0, r1 >= 0, r3 >= 0)
    allowed = (Y >= 0) | (left & right)
    idx = np.select([r6 <= 0, r5 < 0, r4 >= 0, (r0 >= 0) & (r3 >= 0), r0 >= 0,
                     (r3 >= 0) & (r1 > 0), r3 >= 0], [7, 0, 3, 1, 2, 4, 6], default=5)
    return np.where(allowed, idx, -1)


def _draw_hole(ax, task, xlim, ylim, colour="0.75"):
    hw = 0.5 * task.Wh
    for x0, x1 in ((xlim[0] - 10, -hw), (hw, xlim[1] + 10)):
        ax.fill([x0, x1, x1, x0], [ylim[0] - 10, ylim[0] - 10, 0, 0], color=colour, zorder=0,
                lw=0)
    ax.plot([xlim[0] - 10, -hw, -hw], [0, 0, ylim[0] - 10], color="k", lw=1.2, zorder=1)
    ax.plot([xlim[1] + 10, hw, hw], [0, 0, ylim[0] - 10], color="k", lw=1.2, zorder=1)


def _draw_peg(ax, task, pose, **kw):
    P = corners(task, pose)
    style = dict(fc="#9ecae1", ec="#08519c", lw=1.2, alpha=0.9, zorder=2)
    style.update(kw)
    ax.fill(P[:, 0], P[:, 1], **style)
    return P


def figure_4_31(task: QualitativeTask = DEFAULT_TASK, pose=None):
    """Fig. 4.31: the geometry of the task, with ``Wp``, ``Hp``, ``Wh``, ``alpha`` and the
    reference point ``(x_p, y_p)``."""
    import matplotlib.pyplot as plt

    check_task(task)
    hw = 0.5 * task.Wh
    pose = Pose(-hw - 0.6 * task.Wp, 0.35 * task.Wp, math.radians(20)) if pose is None \
        else check_pose(pose)
    fig, ax = plt.subplots(figsize=(7, 6))
    xlim = (-hw - 1.6 * task.Wp, hw + 1.2 * task.Wp)
    ylim = (-1.2 * task.Wp, pose.y + task.Hp + 0.5)
    _draw_hole(ax, task, xlim, ylim)
    P = _draw_peg(ax, task, pose)
    LL, LR, UR, UL = P
    a = pose.alpha
    u, v = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    off = 0.12

    def dim(p, q, text, normal, side="center"):
        p, q = p + off * normal, q + off * normal
        ax.annotate("", xy=q, xytext=p, arrowprops=dict(arrowstyle="<->", lw=0.9))
        m = 0.5 * (p + q) + 0.1 * normal
        ax.text(*m, text, ha=side, va="center", fontsize=12)

    dim(LL, LR, r"$W_p$", v)
    dim(LL, UL, r"$H_p$", -u, side="right")
    ax.annotate("", xy=(hw, -0.5), xytext=(-hw, -0.5), arrowprops=dict(arrowstyle="<->"))
    ax.text(0, -0.43, r"$W_h$", ha="center", va="bottom", fontsize=12)
    rr = 0.75 * task.Wp
    th = np.linspace(0, a, 30)
    ax.plot(LL[0] + rr * np.cos(th), LL[1] + rr * np.sin(th), color="k", lw=0.8)
    ax.plot([LL[0], LL[0] + 1.1 * rr], [LL[1], LL[1]], color="k", lw=0.6, ls=":")
    ax.text(LL[0] + 1.08 * rr * math.cos(a / 2), LL[1] + 1.08 * rr * math.sin(a / 2),
            r"$\alpha$", fontsize=12, va="center")
    ax.plot(*LL, "ko", ms=4, zorder=3)
    ax.text(LL[0] + 0.05, LL[1] - 0.08, r"LL $(x_p, y_p)$", ha="left", va="top", fontsize=11)
    ax.annotate("", xy=(0.5, 0), xytext=(0, 0), arrowprops=dict(arrowstyle="-|>", lw=1.2))
    ax.annotate("", xy=(0, 0.5), xytext=(0, 0), arrowprops=dict(arrowstyle="-|>", lw=1.2))
    ax.text(0.52, 0.02, "x", fontsize=11)
    ax.text(0.02, 0.52, "y", fontsize=11)
    ax.text(-0.05, 0.03, "O", ha="right", va="bottom", fontsize=11)
    for name, pt, dx in (("LR", LR, 0.06), ("UR", UR, 0.06), ("UL", UL, -0.08)):
        ax.text(pt[0] + dx, pt[1], name, fontsize=9, color="#08519c",
                ha="right" if dx < 0 else "left", va="center")
    ax.text(-hw - 0.04, -0.04, "HL", fontsize=9, ha="right", va="top")
    ax.text(hw + 0.04, -0.04, "HR", fontsize=9, ha="left", va="top")
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    ax.set_title(f"Fig. 4.31: task geometry (Wp = {task.Wp:g}, Hp = {task.Hp:g}, "
                 f"Wh = {task.Wh:g})")
    ax.set_xticks([])
    ax.set_yticks([])
    fig.tight_layout()
    return fig


_LABEL_AT = {"r0": 0.88, "r1": 0.95, "r2": 0.08, "r3": 0.75, "r4": 0.93, "r5": 0.93,
             "r6": 0.88}


def _constraint_lines(ax, task, alpha, xlim, ylim, which=CONSTRAINTS, fontsize=8):
    """Draw the zero lines of the constraints in the (x, y) plane of LL at tilt alpha."""
    ca, sa, ta = cos_sin_tan(alpha)
    hw = 0.5 * task.Wh
    xs = np.array(xlim, float)
    ys = np.array(ylim, float)
    lines = {"r0": (xs, np.zeros(2)), "r1": (xs, ta * (xs - hw)),
             "r2": (-hw - ys * ta, ys), "r3": (np.full(2, hw - task.Wp * ca), ys),
             "r4": (np.full(2, hw), ys), "r5": (np.full(2, -hw), ys),
             "r6": (xs, np.full(2, -task.goal_depth))}
    colours = dict(zip(CONSTRAINTS, ("k", "tab:red", "tab:blue", "tab:purple", "tab:olive",
                                     "tab:cyan", "tab:green")))
    for name in which:
        lx, ly = lines[name]
        ax.plot(lx, ly, color=colours[name], lw=1.0, ls="--" if name in ("r4", "r5") else "-",
                zorder=3)
        # label near the part of the line inside the view
        t = np.linspace(0, 1, 200)
        px, py = lx[0] + t * (lx[1] - lx[0]), ly[0] + t * (ly[1] - ly[0])
        inside = (px > xlim[0]) & (px < xlim[1]) & (py > ylim[0]) & (py < ylim[1])
        if inside.any():
            k = np.flatnonzero(inside)
            k = k[int(_LABEL_AT[name] * (len(k) - 1))]
            ax.text(px[k], py[k], name, color=colours[name], fontsize=fontsize, zorder=5,
                    bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.8))


def figure_4_32(task: QualitativeTask = DEFAULT_TASK, alphas=None):
    """Fig. 4.32: the constraint lines and the allowed region of ``LL`` (shaded below the
    surface; the half-plane ``y >= 0`` is allowed too) for three tilts, each with a peg drawn
    at one of its allowed poses. Default tilts: 2, 12 and 35 degrees (the peg can reach the
    goal; it can jam, [S6,c2,c3]; it can wedge, [S5,c1,c2])."""
    import matplotlib.pyplot as plt

    check_task(task)
    alphas = tuple(np.radians([2.0, 12.0, 35.0])) if alphas is None else tuple(alphas)
    if len(alphas) != 3:
        raise ValueError(f"alphas must hold three tilts, got {len(alphas)}")
    hw = 0.5 * task.Wh
    fig, axes = plt.subplots(1, 3, figsize=(15, 6.8))
    for ax, a in zip(axes, alphas):
        if not 0 < a < math.pi / 2:
            raise ValueError(f"every tilt must lie in ]0, pi/2[, got {a!r}")
        grid_x = np.linspace(-hw, hw, 500)
        grid_y = np.linspace(-1.15 * task.goal_depth, 0, 700)
        X, Y = np.meshgrid(grid_x, grid_y)
        allowed = region_map(task, X, Y, a) >= 0
        ys = Y[allowed]
        ymin = max(-1.15 * task.goal_depth, ys.min() - 0.25 if ys.size else -0.5)
        xlim, ylim = (-hw - 0.7, hw + 0.7), (min(ymin, -0.6), 0.9 + 0.3 * math.sin(a))
        _draw_hole(ax, task, xlim, ylim, colour="0.85")
        ax.axhspan(0, ylim[1], color="#fff7bc", zorder=0)
        ax.contourf(X, Y, allowed.astype(float), levels=[0.5, 1.5], colors=["#f16913"],
                    alpha=0.75, zorder=2.5)
        if a >= task.critical_angle:
            p, tag = contact_pose(task, "c1,c2", a), "[S5,c1,c2]"
        else:
            p, tag = contact_pose(task, "c2,c3", a), "[S6,c2,c3]"
            if p.y + task.goal_depth <= 0 or p.y < ylim[0]:
                p, tag = contact_pose(task, "c3", a, 0.4 * task.goal_depth), None
                tag = state(task, p)
        _draw_peg(ax, task, p, fc="#c6dbef", alpha=0.5, ls="--", zorder=2)
        ax.plot(p.x, p.y, "ko", ms=4, zorder=6)
        ax.text(p.x + 0.04, p.y, f"LL {tag}", fontsize=8, va="top", zorder=6)
        _constraint_lines(ax, task, a, xlim, ylim)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.set_title(f"α = {math.degrees(a):.1f}°", fontsize=11)
        ax.set_xlabel("x of LL")
    axes[0].set_ylabel("y of LL")
    fig.suptitle("Fig. 4.32: constraint lines and the allowed region of the lower-left corner "
                 f"(orange; y ≥ 0 allowed too), Wp = {task.Wp:g}, Hp = {task.Hp:g}, "
                 f"Wh = {task.Wh:g}; the peg drawn at the pose of its LL dot", fontsize=11)
    fig.tight_layout(rect=(0, 0.04, 1, 0.95))
    return fig


def _shade_regions(ax, task, alpha, xlim, ylim, nx_=600, ny_=600, label=True, fontsize=10,
                   point_at=REGIONS):
    X, Y = np.meshgrid(np.linspace(*xlim, nx_), np.linspace(*ylim, ny_))
    idx = region_map(task, X, Y, alpha)
    from matplotlib.colors import ListedColormap

    cmap = ListedColormap(["0.55"] + [_REGION_COLOURS[r] for r in REGIONS])
    ax.pcolormesh(X, Y, idx + 1, cmap=cmap, vmin=-0.5, vmax=len(REGIONS) + 0.5,
                  shading="auto", zorder=0, rasterized=True)
    if label:
        from scipy.ndimage import distance_transform_edt

        for k, r in enumerate(REGIONS):
            # the cell of the region farthest from its border, if the region is big enough
            dist = distance_transform_edt(np.pad(idx == k, 1))[1:-1, 1:-1]
            if dist.max() == 0:
                continue
            i, j = np.unravel_index(np.argmax(dist), dist.shape)
            if dist.max() >= 8:
                ax.text(X[i, j], Y[i, j], r, ha="center", va="center", fontsize=fontsize,
                        fontweight="bold", zorder=6)
            elif r in point_at:  # too thin for a label inside: point at it
                where = (X[i, j] + 0.15 * (xlim[1] - xlim[0]), Y[i, j])
                ax.annotate(r, xy=(X[i, j], Y[i, j]), xytext=where, fontsize=fontsize,
                            fontweight="bold", va="center", zorder=6,
                            arrowprops=dict(arrowstyle="->", lw=0.8))


def figure_4_33(task: QualitativeTask = DEFAULT_TASK, alpha: float | None = None):
    """Fig. 4.33: the partition S0-S6, D of the ``(x, y)`` plane of ``LL`` at one tilt (grey:
    the peg would penetrate). Default tilt ``0.6 (Wh - Wp) / Hp``, small enough for the goal
    to be reachable, so that all eight regions appear. Left: the whole depth; right: the mouth
    of the hole (both with unequal axis scales)."""
    import matplotlib.pyplot as plt

    check_task(task)
    alpha = 0.6 * (task.Wh - task.Wp) / task.Hp if alpha is None else float(alpha)
    if not 0 < alpha < math.pi / 2:
        raise ValueError(f"alpha must lie in ]0, pi/2[, got {alpha!r}")
    hw = 0.5 * task.Wh
    fig, axes = plt.subplots(1, 2, figsize=(14, 6.5), gridspec_kw=dict(width_ratios=[1, 1.2]))
    views = [((-hw - 0.6 * task.Wp, hw + 0.6 * task.Wp), (-1.15 * task.goal_depth, 0.5)),
             ((-hw - 0.15, hw + 0.15), (-max(0.12, 2.5 * task.Wh * math.tan(alpha)), 0.06))]
    for ax, (xlim, ylim), point_at in zip(axes, views, (("D",), REGIONS)):
        _shade_regions(ax, task, alpha, xlim, ylim, point_at=point_at)
        _constraint_lines(ax, task, alpha, xlim, ylim)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_xlabel("x of LL")
        ax.set_ylabel("y of LL")
    axes[0].set_title("the whole depth (x stretched)")
    axes[1].set_title("the mouth of the hole (y stretched)")
    fig.suptitle(f"Fig. 4.33: partition of the configuration space at α = "
                 f"{math.degrees(alpha):.2f}° (Wp = {task.Wp:g}, Hp = {task.Hp:g}, "
                 f"Wh = {task.Wh:g}; grey: penetration)", fontsize=11)
    fig.tight_layout()
    return fig


def figure_4_34(graph=None):
    """Fig. 4.34: the state space diagram (:func:`state_graph` of the default task when
    ``graph`` is None)."""
    import matplotlib.pyplot as plt

    graph = state_graph() if graph is None else graph
    fig, ax = plt.subplots(figsize=(12, 9.5))
    draw_state_graph(graph, ax)
    n_sing = sum(d["singular"] for *_, d in graph.edges(data=True))
    ax.set_title(f"Fig. 4.34: state space diagram, generated ({graph.number_of_nodes()} states, "
                 f"{graph.number_of_edges()} transitions, {n_sing} singular in red)")
    fig.tight_layout()
    return fig


def snapshot_steps(states, n: int = 8) -> list[int]:
    """The steps of a run drawn in Fig. 4.36: the start, the first contact, the first step in
    each region the run enters and the end, then the middle of the longest gap between
    chosen steps until there are ``n`` (if the key steps are more than ``n``, the one nearest
    its predecessor is dropped until ``n`` are left; start and end always stay)."""
    states = list(states)
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise ValueError(f"n must be an int >= 2, got {n!r}")
    if not states:
        raise ValueError("states is empty")
    last = len(states) - 1
    keys, seen = {0, last}, set()
    touched = False
    for k, name in enumerate(states):
        reg, cts = parse_state(name)
        if reg not in seen:
            seen.add(reg)
            keys.add(k)
        if cts and not touched:
            touched = True
            keys.add(k)
    steps = sorted(keys)
    while len(steps) > min(n, last + 1):
        gaps = [steps[i] - steps[i - 1] for i in range(1, len(steps) - 1)]
        del steps[1 + int(np.argmin(gaps))]
    while len(steps) < min(n, last + 1):
        gaps = np.diff(steps)
        i = int(np.argmax(gaps))
        steps.insert(i + 1, int(steps[i] + gaps[i] // 2))
    return steps


def figure_4_36(task: QualitativeTask, result, n_snapshots: int = 8, ncols: int = 4,
                title: str | None = None):
    """Fig. 4.36: a simulation without uncertainty guided by the qualitative plan, as
    ``n_snapshots`` labelled snapshots of the peg along the run (``result``: a
    :class:`replica.tasks.qualitative.plan.SimulationResult`, or anything with ``poses`` and
    ``states``; steps from :func:`snapshot_steps`). Each panel shows the peg at one step, the
    path of its lower-left corner so far (grey) and is titled with the step and the state;
    all panels share the same axes."""
    import matplotlib.pyplot as plt

    check_task(task)
    poses, states = list(result.poses), list(result.states)
    if not poses or len(poses) != len(states):
        raise ValueError(f"result needs one state per pose, got {len(poses)} poses and "
                         f"{len(states)} states")
    steps = snapshot_steps(states, n_snapshots)
    ncols = max(1, min(int(ncols), len(steps)))
    nrows = -(-len(steps) // ncols)
    P = np.concatenate([corners(task, p) for p in poses])
    pad = 0.3 * task.Wp
    xlim = (min(P[:, 0].min(), -0.5 * task.Wh) - pad, max(P[:, 0].max(), 0.5 * task.Wh) + pad)
    ylim = (min(P[:, 1].min(), -0.5 * task.Wp) - pad, P[:, 1].max() + pad)
    width = xlim[1] - xlim[0]
    height = ylim[1] - ylim[0]
    panel = 2.3
    fig, axes = plt.subplots(nrows, ncols, figsize=(panel * ncols,
                                                     (panel * height / width + 0.45) * nrows),
                             squeeze=False, sharex=True, sharey=True)
    LL = np.array([[p.x, p.y] for p in poses])
    for ax, k in zip(axes.flat, steps):
        _draw_hole(ax, task, xlim, ylim)
        ax.plot(LL[:k + 1, 0], LL[:k + 1, 1], color="0.55", lw=0.8, zorder=1)
        _draw_peg(ax, task, poses[k])
        ax.plot(*LL[k], "o", color="#08519c", ms=3, zorder=3)
        ax.text(0.03, 0.97, f"α = {math.degrees(poses[k].alpha):.1f}°", transform=ax.transAxes,
                ha="left", va="top", fontsize=7)
        ax.set_title(f"step {k}: {states[k]}", fontsize=8)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    for ax in list(axes.flat)[len(steps):]:
        ax.axis("off")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------- figures
STATE_COLOURS = {"P0": "#bdbdbd", "P1": "tab:blue", "P2": "tab:orange", "P3": "tab:green",
                 "P4": "tab:red", "P5": "tab:purple", "P6": "tab:brown"}


def _arrow(ax, tail, head, color, label=None, lw=2.0, **kw):
    ax.annotate("", xy=head, xytext=tail, zorder=6,
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": lw,
                            "mutation_scale": 14, "shrinkA": 0, "shrinkB": 0})
    if label:
        ax.annotate(label, head, color=color, fontsize=9, zorder=7, **kw)


def figure_4_37(sensor: ForceSensor | None = None, state: str = "P2",
                theta_deg: float = 20.0, magnitudes=None, position: float | None = 0.5):
    """Fig. 4.37: the peg in one contact state with the sensor frame ``(O, x, y)`` at the middle
    of its top edge, the weight at its centre and the contact reaction(s), with the reading."""
    import matplotlib.pyplot as plt

    sensor = ForceSensor() if sensor is None else sensor
    check_sensor(sensor)
    state = check_state(state)
    if state == "P0":
        raise ValueError("figure_4_37 draws a contact state (P1-P6); P0 has no reaction")
    theta = float(np.deg2rad(theta_deg))
    if magnitudes is None:
        magnitudes = [0.6 * sensor.max_reaction] * N_CONTACTS[state]
    task = sensor.task
    fig, ax = plt.subplots(figsize=(5.0, 5.2))
    cfg = draw_state(ax, task, CONTACT_STATES[state], theta, position, arrows=False,
                           xlim=(-2.2, 2.2), ylim=(-1.6, 2.9),
                           title=f"Simulated force sensor ({state}, θ = {theta_deg:g}°)")
    BL = cfg["BL"]
    u, v = peg_axes(cfg["theta"])
    S = peg2d.sensor_point(task, cfg["theta"], BL)
    C = BL + 0.5 * task.width * u + 0.5 * task.height * v
    _arrow(ax, S, S + 0.6 * u, "k", "x", lw=1.5, xytext=(2, -10), textcoords="offset points")
    _arrow(ax, S, S + 0.6 * v, "k", "y", lw=1.5, xytext=(-10, 2), textcoords="offset points")
    ax.annotate("O", S, xytext=(-12, -12), textcoords="offset points", fontsize=9)
    scale = 0.9 / max(sensor.max_reaction, sensor.weight, 1e-9)
    if sensor.weight > 0:
        _arrow(ax, C, C + scale * sensor.weight * np.array([0.0, -1.0]), "tab:green",
               f"W = {sensor.weight:g} kgf", xytext=(4, 0), textcoords="offset points")
        ax.plot(*C, "o", color="tab:green", ms=4, zorder=6)
    mags = check_magnitudes(state, magnitudes)
    for k, (P, nrm, f) in enumerate(zip(cfg["points"], cfg["normals"], mags)):
        tail = P - scale * f * nrm
        _arrow(ax, tail, P, "crimson")
        ax.annotate(f"R{k + 1} = {f:g} kgf", tail, xytext=(0, -14 if nrm[1] >= 0 else 6),
                    textcoords="offset points", ha="center", color="crimson", fontsize=9,
                    zorder=7, bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                                    "alpha": 0.85})
    fx, fy, m = wrench(sensor, state, theta, mags, position)
    ax.text(0.03, 0.04, f"fx = {fx:.2f} kgf, fy = {fy:.2f} kgf, m = {m:.2f} kgf·w",
            transform=ax.transAxes, fontsize=8, va="bottom", zorder=7,
            bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.6"})
    fig.tight_layout()
    return fig


def figure_4_38(som: SOM, title: str | None = "Trained and labelled 10×10 network"):
    """Fig. 4.38: the labelled map, each unit coloured by its label and marked with it
    (unlabelled units white, marked with a dot)."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    from replica.experiments._drawing import lattice_cells

    if not isinstance(som, SOM):
        raise TypeError(f"som must be a SOM, got {type(som).__name__}")
    labels = som.unit_labels_
    face = [STATE_COLOURS.get(str(lab), "0.5") if lab is not None else "white" for lab in labels]
    fig, ax = plt.subplots(figsize=(5.6, 4.6))
    pos = lattice_cells(ax, som, face, edgecolor="0.3", lw=0.5)
    for (x, y_), lab in zip(pos, labels):
        if lab is None:
            ax.plot(x, y_, ".", color="k", ms=3)
        else:
            ax.text(x, y_, str(lab), ha="center", va="center", fontsize=6)
    present = [s for s in PERCEPTION_STATES if s in set(labels.tolist())]
    handles = [Patch(facecolor=STATE_COLOURS[s], edgecolor="0.3", label=s) for s in present]
    handles.append(Patch(facecolor="white", edgecolor="0.3", label="unlabelled"))
    ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def figure_4_40(readings, title: str | None = None):
    """Fig. 4.40: the force measurements of a sensor-based simulation, one reading per
    observation of the plan (``readings`` of
    :func:`replica.experiments.ch4_planner.perception_run`: columns ``fx``, ``fy``, ``m``,
    ``true``, ``answer``), each point coloured by the map's answer, misread ones ringed in black
    on a red band; below, the true perception state and the map's answer of every
    observation as two strips of colours (white: the winner unit has no label)."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Rectangle

    need = {"fx", "fy", "m", "true", "answer"}
    if not need <= set(getattr(readings, "columns", ())):
        raise ValueError(f"readings must be a DataFrame with columns {sorted(need)}, got "
                         f"{list(getattr(readings, 'columns', []))}")
    n = len(readings)
    if n == 0:
        raise ValueError("readings is empty: the run made no observation")
    x = np.arange(n)
    answer = [None if a is None or a != a else str(a) for a in readings["answer"]]
    true = [str(t) for t in readings["true"]]
    colour = [STATE_COLOURS.get(a, "white") if a is not None else "white" for a in answer]
    wrong = np.array([a != t for a, t in zip(answer, true)])
    fig, axes = plt.subplots(4, 1, figsize=(8.0, 6.4), sharex=True,
                             gridspec_kw={"height_ratios": [1, 1, 1, 0.45]})
    units = {"fx": "fx (kgf)", "fy": "fy (kgf)", "m": "m (kgf·w)"}
    for ax, col in zip(axes[:3], ("fx", "fy", "m")):
        v = readings[col].to_numpy(float)
        for i in np.flatnonzero(wrong):
            ax.axvspan(i - 0.5, i + 0.5, color="tab:red", alpha=0.15, lw=0, zorder=0)
        ax.plot(x, v, color="0.75", lw=0.7, zorder=1)
        ax.scatter(x, v, c=colour, s=16, edgecolors="0.35", linewidths=0.4, zorder=2)
        ax.scatter(x[wrong], v[wrong], s=70, facecolors="none", edgecolors="k",
                   linewidths=1.0, zorder=3)
        ax.axhline(0, color="0.85", lw=0.6, zorder=0)
        ax.set_ylabel(units[col])
    strip = axes[3]
    for i in range(n):
        strip.add_patch(Rectangle((i - 0.5, 0.05), 1, 0.9,
                                  fc=STATE_COLOURS.get(true[i], "white"), ec="none"))
        strip.add_patch(Rectangle((i - 0.5, 1.05), 1, 0.9, fc=colour[i],
                                  ec="k" if wrong[i] else "none", lw=0.8))
    strip.set_ylim(0, 2)
    strip.set_yticks([0.5, 1.5], ["true state", "map says"], fontsize=8)
    strip.tick_params(axis="y", length=0)
    strip.set_xlim(-0.5, n - 0.5)
    strip.set_xlabel("observation of the plan (one per action or wait)")
    present = [s for s in PERCEPTION_STATES if s in set(true) | set(answer)]
    handles = [Patch(facecolor=STATE_COLOURS[s], edgecolor="0.35", label=s) for s in present]
    if any(a is None for a in answer):
        handles.append(Patch(facecolor="white", edgecolor="0.35", label="no label"))
    handles.append(Line2D([], [], marker="o", ls="", mfc="none", mec="k", ms=8,
                          label=f"misread ({int(wrong.sum())} of {n})"))
    axes[0].legend(handles=handles, fontsize=7, ncol=len(handles), loc="lower left",
                   bbox_to_anchor=(0.0, 1.02), frameon=False, handletextpad=0.4,
                   columnspacing=0.9, title="colour: the map's answer", title_fontsize=7,
                   alignment="left")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
