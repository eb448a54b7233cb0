# %% [markdown]
# # Chapter 4 — Contact identification with SOMs: the 2-D peg
#
# This notebook regenerates Sects. 4.2-4.3 of the thesis: a rectangular peg (height twice its
# width) enters a chamferless hole with 1% clearance; a virtual force sensor at the middle of
# the peg's top edge measures the reaction forces (fx, fy) and the torque m in the peg frame.
# A self-organizing map trained on these signals, without supervision, arranges the six contact
# states p1-p6 (and their mirror images) in clusters; with friction, a map labelled by hit
# counts identifies the state of new samples, degrades gracefully when the clearance or the
# friction change, and adapts when retrained.
#
# The contact model is `replica.tasks.peg2d`, the map `replica.learning.som`, the experiments
# `replica.experiments.ch4`.

# %% tags=["parameters"]
mode: str = "quick"
seed: int = 0

# %% tags=["hide-input"]
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import replica.book.figures
from replica.book import claims, plotting
from replica.experiments import ch4
from replica.tasks import peg2d

run = replica.book.figures.begin("ch04_contact", mode=mode, seed=seed,
                            params={"scale": ch4.scale(mode).__dict__})
thesis = claims.thesis_claims().set_index("id")
task = peg2d.PegHole(clearance=0.01)
print(f"mode={mode} seed={seed}")

# %% tags=["remove-input"]
display(claims.assume(
    "Fig. 4.2 is not printed: the six contact states are read from Sect. 4.3 and the contact "
    "constraints of Sect. 4.5 (replica.tasks.peg2d's docstring gives each construction).",
    "Lengths are in peg widths (peg 1 x 2); the torque is that of the unit-normalised force "
    "about the sensor, counter-clockwise positive; the angle input is the tilt in radians.",
    "Configurations are uniform over each state's free parameters (tilt, and the position "
    "along the contact where it is not pinned); with friction each reaction's direction is "
    "uniform in angle inside its cone, and two-point reactions get independent uniform "
    "magnitudes before the total is normalised.",
    "All maps follow SOM_PAK's rules: within a phase alpha falls linearly to 0 and the radius "
    "to 1 (the thesis writes 'to zero'); samples are presented in a new random order each "
    "epoch.",
    "Robustness tests (Tables 4.2-4.8) keep the map and the calibration of Table 4.1 and "
    "change only the test data; the new map (Table 4.9) and the retrained one (Table 4.10) "
    "are calibrated and tested at mu = 0.8; each retraining length of Fig. 4.16 is one "
    "phase (eta 0.001, r 5) from the first map's codebook.",
    "Collective output (Table 4.11): the new map at mu = 0.8 and the first map at mu = 0.2, "
    "sigma = 0.2.",
))

# %% tags=["remove-input"]
WHY_P1P4 = ("the angle input does separate p1 from p4*, but without it they share fewer "
            "winners than the thesis's 'almost the same units': the replica's p1 force is "
            "exactly axial while p4*'s is tilted by the peg angle")

# %% [markdown]
# ## Figs. 4.1 and 4.2 — contacts during an insertion and the six contact states

# %%
replica.book.figures.save(ch4.figure_4_1(task), "fig4.1")
replica.book.figures.save(ch4.figure_4_2(task), "fig4.2");

# %% [markdown]
# ## Frictionless simulation (Sect. 4.3.1)
#
# States p1-p3 and their mirror images: mean activations (Eq. 4.1, $\sigma = 0.5$) and the
# region maps for $\tau = 0.7$ and $0.5$.

# %%
m3 = ch4.frictionless_map(["p1", "p2", "p3"], False, mode, seed)
replica.book.figures.save(plotting.activation_panels(m3["som"], m3["states"], m3["mean_activation"],
                                                ncols=3), "fig4.3")
for fid, tau in (("fig4.4", 0.7), ("fig4.5", 0.5)):
    fig, ax = plt.subplots(figsize=(6, 3.6))
    plotting.region_map(ax, m3["som"], m3["states"], m3["mean_activation"] > tau,
                        title=f"regions, tau = {tau}")
    replica.book.figures.save(fig, fid)
claims.record("c4.3-qe-frictionless", round(m3["qe"], 4),
              note="mean distance of the 10,000 training samples to their winners")
print("quantization error", round(m3["qe"], 4))

# %% [markdown]
# States p1-p4 with forces only and with the angle as a fourth input; then all six.

# %%
maps4 = {a: ch4.frictionless_map(["p1", "p2", "p3", "p4"], a, mode, seed) for a in (False, True)}
replica.book.figures.save(plotting.activation_panels(maps4[False]["som"], maps4[False]["states"],
                                                maps4[False]["mean_activation"]), "fig4.6")
replica.book.figures.save(plotting.activation_panels(maps4[True]["som"], maps4[True]["states"],
                                                maps4[True]["mean_activation"]), "fig4.7")
fig, ax = plt.subplots(figsize=(6, 3.6))
plotting.region_map(ax, maps4[True]["som"], maps4[True]["states"],
                    maps4[True]["mean_activation"] > 0.55, title="regions with the angle, tau = 0.55")
replica.book.figures.save(fig, "fig4.8")
ov = {a: np.mean([ch4.winner_overlap(m["som"], m["X"], m["y"], p, q)
                  for p, q in (("p1", "p4*"), ("p1*", "p4"))]) for a, m in maps4.items()}
claims.record("c4.3-order-p1p4-ambiguous", bool(ov[False] > 0.3 and ov[True] < 0.5 * ov[False]),
              note=WHY_P1P4 + f"; winner-histogram overlap of p1/p4* and p1*/p4: {ov[False]:.2f} with forces "
              f"only, {ov[True]:.2f} with the angle (ambiguous: > 0.3; separated: below half)")
print("overlap p1-p4*", {k: round(v, 3) for k, v in ov.items()})

# %%
maps6 = {a: ch4.frictionless_map(list(peg2d.STATES), a, mode, seed) for a in (False, True)}
replica.book.figures.save(plotting.activation_panels(maps6[False]["som"], maps6[False]["states"],
                                                maps6[False]["mean_activation"], ncols=6), "fig4.9")
replica.book.figures.save(plotting.activation_panels(maps6[True]["som"], maps6[True]["states"],
                                                maps6[True]["mean_activation"], ncols=6), "fig4.10")
fig, ax = plt.subplots(figsize=(6.5, 3.6))
plotting.region_map(ax, maps6[True]["som"], maps6[True]["states"],
                    maps6[True]["mean_activation"] > 0.6, title="regions with the angle, tau = 0.6")
replica.book.figures.save(fig, "fig4.11")
pairs = [("p1", "p4*"), ("p1*", "p4"), ("p2", "p5*"), ("p2*", "p5"), ("p6", "p6*")]
pd.DataFrame([{"pair": f"{p}/{q}", **{("forces only" if not a else "with angle"):
               ch4.winner_overlap(m["som"], m["X"], m["y"], p, q) for a, m in maps6.items()}}
              for p, q in pairs]).round(3)

# %% [markdown]
# ## With friction (Sects. 4.3.2-4.3.5): Tables 4.1-4.12, Figs. 4.13-4.16
#
# Confusion matrices in the thesis's layout: columns are the true states, rows the map's
# answers, "None" for samples whose winner has no label; each cell is the mean over seeds (and
# its standard deviation in the drawn tables).

# %%
fr = ch4.friction_runs(mode, seed)
titles = {"tab4.1": "mu 0.2, clearance 1%", "tab4.2": "clearance 0.2%", "tab4.3": "clearance 0.5%",
          "tab4.4": "clearance 2%", "tab4.5": "mu 0.1", "tab4.6": "mu 0.4", "tab4.7": "mu 0.8",
          "tab4.8": "mu 0.4, clearance 2%", "tab4.9": "new map at mu 0.8",
          "tab4.10": "retrained at mu 0.8, 20,000 steps",
          "tab4.11": "collective output, mu 0.8, sigma 0.2"}
for t, title in titles.items():
    replica.book.figures.save(fr["mean"][t].round(2).reset_index(), t)
    fig = plotting.table_figure(fr["mean"][t], title=f"{t}: {title} (% of each true state; "
                                f"mean ± sd of {len(fr['seeds'])} seeds)", sd=fr["sd"][t])
    replica.book.figures.save(fig, t)
replica.book.figures.save(fr["first"]["p6_outputs"], "tab4.12")
fig, ax = plt.subplots(figsize=(7, 4.2))
plotting.umatrix_labels(ax, fr["first"]["som"], title="U-matrix, mu 0.2, clearance 1% "
                        "(first and second labels; dots: unlabelled)")
replica.book.figures.save(fig, "fig4.13")

# %%
rt = fr["rates"]
summary = rt.groupby("table", sort=False).agg(right=("right", "mean"), right_sd=("right", "std"),
                                              unknown=("unknown", "mean"),
                                              unknown_sd=("unknown", "std"),
                                              mu=("mu", "first"), clearance=("clearance", "first"))
replica.book.figures.save(summary.reset_index(), "ch4.3-rates")


def cell(table, what="right"):
    return float(summary.loc[table, what]), float(summary.loc[table, f"{what}_sd"])


def tv(cid):
    return float(thesis.loc[cid, "thesis"])


fig, ax = plt.subplots(figsize=(5, 3.4))
cl = ["tab4.2", "tab4.3", "tab4.1", "tab4.4"]
plotting.thesis_vs_replica(ax, [0.2, 0.5, 1, 2], [cell(t)[0] for t in cl], [cell(t)[1] for t in cl],
                           [tv("c4.3-t4.2-total"), tv("c4.3-t4.3-total"), tv("c4.3-t4.1-total"),
                            tv("c4.3-t4.4-total")], label="% correct")
ax.set_xlabel("clearance (%)")
ax.set_ylabel("% correct")
ax.legend(fontsize=8)
replica.book.figures.save(fig, "fig4.14")
fig, ax = plt.subplots(figsize=(5, 3.4))
mus = ["tab4.5", "tab4.1", "tab4.6", "tab4.7"]
plotting.thesis_vs_replica(ax, [0.1, 0.2, 0.4, 0.8], [cell(t)[0] for t in mus],
                           [cell(t)[1] for t in mus], [tv("c4.3-t4.5-total"), tv("c4.3-t4.1-total"),
                                                        tv("c4.3-t4.6-total"), tv("c4.3-t4.7-total")],
                           label="% correct")
plotting.thesis_vs_replica(ax, [0.1, 0.2, 0.4, 0.8], [cell(t, "unknown")[0] for t in mus],
                           [cell(t, "unknown")[1] for t in mus],
                           [np.nan, np.nan, tv("c4.3-t4.6-unknown"), tv("c4.3-t4.7-unknown")],
                           label="% unknown")
ax.set_xlabel("friction coefficient")
ax.set_ylabel("%")
ax.legend(fontsize=8)
replica.book.figures.save(fig, "fig4.15")
rc = fr["retrain"].groupby("steps").agg(right=("right", "mean"), sd=("right", "std")).reset_index()
fig, ax = plt.subplots(figsize=(5, 3.4))
ax.errorbar(rc.steps, rc.right, yerr=rc.sd, fmt="o-", capsize=3, label="retrained map")
ax.plot([20_000, 60_000], [tv("c4.3-t4.10-total"), tv("c4.3-retrain-60k")], "s", mfc="none",
        ms=8, label="thesis")
ax.axhline(cell("tab4.9")[0], ls="--", color="0.4", label=f"new map ({cell('tab4.9')[0]:.1f})")
ax.set_xlabel("retraining steps at mu = 0.8")
ax.set_ylabel("% correct")
ax.legend(fontsize=8)
replica.book.figures.save(fig, "fig4.16");

# %% [markdown]
# ### Claims of Sects. 4.3.2-4.3.5

# %% tags=["remove-input"]
WHY = {
    "c4.3-t4.1-p1": "the total is the thesis's, its split over the states is not: in the "
    "replica's contact model p1 (a hole corner under the outer half of the bottom face) is "
    "almost always recognised and p3, the two-point contact combining p1's and p2's "
    "reactions, absorbs the confusions (the thesis: p1 confused with p6 and p4)",
    "c4.3-t4.7-unknown": "the replica's map leaves fewer of its units unlabelled at mu = 0.8, "
    "so fewer samples fall on an unlabelled winner; the wrong answers are correspondingly "
    "more",
    "c4.3-order-friction-degrades": "% correct falls with mu as in the thesis, and % unknown "
    "grows from mu = 0.2 on; between mu = 0.1 and 0.2 the unknown rate is flat within its "
    "spread (sd about 1 point), so the strict monotonic reading fails at the low end",
    "c4.3-order-retrain-beats-new": "retrained and new maps are within 0.5 points of each "
    "other, well inside their spread over seeds (sd about 2 points): a tie rather than the "
    "thesis's small advantage of the retrained map",
    "c4.3-order-collective-no-unknown": "the collective output leaves no sample unknown, as "
    "claimed, but with sigma = 0.2 it is not more accurate than the winner-label rule here "
    "(within 0.2 points); sigma depends on the input metric, which is the replica's",
}
WHY["c4.3-t4.1-p2"] = WHY["c4.3-t4.1-p1"]
WHY["c4.3-t4.1-p3"] = WHY["c4.3-t4.1-p1"]



n = len(fr["seeds"])
for t in ("4.1", "4.2", "4.3", "4.4", "4.5", "4.6", "4.7", "4.8", "4.9", "4.10", "4.11"):
    m, s = cell(f"tab{t}")
    claims.record(f"c4.3-t{t}-total", round(m, 3), note=f"mean of {n} seeds, sd {s:.2f}", why=WHY)
for t in ("4.6", "4.7"):
    m, s = cell(f"tab{t}", "unknown")
    claims.record(f"c4.3-t{t}-unknown", round(m, 3),
                  note=f"mean of {n} seeds, sd {s:.2f}", why=WHY)
for k, st in enumerate(peg2d.STATES, start=1):
    d = fr["mean"]["tab4.1"].loc[st, st]
    claims.record(f"c4.3-t4.1-p{k}", round(float(d), 3),
                  note=f"diagonal of Table 4.1, mean of {n} seeds", why=WHY)
r60 = fr["retrain"][fr["retrain"].steps == 60_000].right
claims.record("c4.3-retrain-60k", round(float(r60.mean()), 3),
              note=f"mean of {n} seeds, sd {r60.std():.2f}", why=WHY)
m02, s02 = cell("tab4.11-mu0.2")
claims.record("c4.3-collective-mu02", round(m02, 3),
              note=f"first map at mu 0.2; mean of {n} seeds", why=WHY)
right = [cell(t)[0] for t in mus]
unk = [cell(t, "unknown")[0] for t in mus]
claims.record("c4.3-order-friction-degrades",
              bool(all(np.diff(right) < 0) and all(np.diff(unk) > 0)),
              note="mu 0.1, 0.2, 0.4, 0.8: % correct "
                        + ", ".join(f"{v:.1f}" for v in right) + "; % unknown "
                        + ", ".join(f"{v:.1f}" for v in unk), why=WHY)
rc_ = [cell(t)[0] for t in cl]
claims.record("c4.3-order-clearance-robust", bool(max(rc_) - min(rc_) < 5),
              note="clearance 0.2, 0.5, 1, 2%: % correct "
                        + ", ".join(f"{v:.1f}" for v in rc_), why=WHY)
claims.record("c4.3-order-retrain-beats-new", bool(r60.mean() >= cell("tab4.9")[0]),
              note=f"retrained 60,000 steps {r60.mean():.1f} "
                        f"vs new map {cell('tab4.9')[0]:.1f}", why=WHY)
claims.record("c4.3-order-collective-no-unknown",
              bool(cell("tab4.11", "unknown")[0] == 0 and cell("tab4.11")[0] >= cell("tab4.9")[0]),
              note=f"collective {cell('tab4.11')[0]:.1f}% "
                        f"({cell('tab4.11', 'unknown')[0]:.1f}% unknown) vs winner label "
                        f"{cell('tab4.9')[0]:.1f}% on the new map at mu 0.8", why=WHY)


# %% [markdown]
# ## The qualitative insertion planner (Sect. 4.5): Figs. 4.31-4.36, Table 4.13
#
# The peg of Fig. 4.31 (width 1, height 2; hole 1.1: the thesis gives no numbers) with its
# lower-left corner at (x, y) and tilt alpha. The constraint equations r0-r6 partition the
# configuration space into free regions S0-S6 and the goal D; contact states are (region,
# active contacts). Table 4.13 is derived from the printed equations, and the state graph
# of Fig. 4.34 is generated from them by small single-variable motions.

# %%
from replica.experiments import ch4_planner as ch45
from replica.experiments import ch4_qualitative as qf
from replica.tasks import qualitative as q

display(claims.assume("Sect. 4.5: the regions S0-S6 are not printed; they are reconstructed from the "
              "text and Table 4.14 (replica.tasks.qualitative's docstring). The plans of Figs. 4.35 "
              "and 4.39 are not printed either; they are read from Sects. 4.5.2-4.5.5 "
              "(replica.tasks.qualitative.plan's docstring)."))
display(claims.assume("Sect. 4.5 prints no dimension of the planner's task: the peg is 1 x 2 (Sect. "
              "4.3's 'the height of the peg is twice its width') in a hole of width 1.1 (9.1% "
              "clearance, the replica's choice; Sect. 4.3's 1% is the only clearance the chapter "
              "prints for its 2-D peg); its force sensor is the chapter's with that clearance, "
              "reactions from 2 to 5 kgf while the arm presses (the readings near 0 kgf of "
              "Table 4.15 are not separable)."))
display(claims.assume("Sect. 4.5 does not bound a run's length: a simulated run stops after "
              f"{ch45.MAX_ACTIONS} plan actions (the example of Sect. 4.5.3 passes 25 states, "
              "24 transitions). The "
              "perception-based plan's claim is judged on the starts left of the hole "
              "(x0 < -Wh/2, region S0; Sect. 4.5.6: 'the peg, however, must be located at the "
              "left side of the hole at the beginning'); table ch4.5-sensitivity gives the c4.5 "
              "claims' quantities for other clearances and caps."))
task = ch45.TASK
replica.book.figures.save(qf.figure_4_31(task), "fig4.31")
replica.book.figures.save(qf.figure_4_32(task), "fig4.32")
replica.book.figures.save(qf.figure_4_33(task), "fig4.33")
graph = q.state_graph(task)
replica.book.figures.save(qf.figure_4_34(graph), "fig4.34")
t413_all = pd.DataFrame(q.table_4_13(task)).T  # over the whole configuration space


def hole_signs(v, c):
    """The sign of d r/d v over the regions inside the hole (S4-S6), as the claim asks."""
    signs = {q.table_4_13(task, region_=r)[v][c] for r in ("S4", "S5", "S6")}
    return signs.pop() if len(signs) == 1 else "+/-"


t413 = pd.DataFrame({c: {v: hole_signs(v, c) for v in ("x", "y", "alpha")}
                     for c in t413_all.columns}).loc[["x", "y", "alpha"]]
replica.book.figures.save(pd.concat({"inside the hole (S4-S6)": t413, "everywhere": t413_all,
                                "printed": pd.DataFrame(q.PRINTED_TABLE_4_13).T}).reset_index(),
                     "tab4.13")
print("state graph:", graph.number_of_nodes(), "states,", graph.number_of_edges(), "transitions")
print("derived vs printed Table 4.13 disagreements:", q.table_4_13_disagreements(task))
t413


# %%
def row(v):
    return " ".join(str(t413.loc[v, c]) for c in t413.columns)


derived = f"dx: {row('x')}; dy: {row('y')}; dalpha: {row('alpha')}"
WHY45 = {
    "c4.5-t4.13": "the derived dr6/dy is +1 from the printed r6 = y + Hp cos((Wh - Wp)/Hp); "
    "the printed -1 would need r6 of the opposite sign; every other sign agrees inside the hole",
}  # the c4.5-sequence and c4.5-order-perception-plan entries follow the sensitivity table
claims.record("c4.5-t4.13", derived, why=WHY45,
              note="signs of the partial derivatives of the printed r0-r6 inside the hole; "
              "disagreements with the printed table: " + "; ".join(
                  f"d{d['constraint']}/d{d['variable']} derived {d['derived']} printed "
                  f"{d['printed']} ({d['note']})" for d in q.table_4_13_disagreements(task)))
bs = ch45.backstep_check(task)
claims.record("c4.5-backstep", "sqrt(Wh^2-Wp^2)" if bs["formula_holds"] else f"{bs['min_distance']:.4g}",
              note=f"smallest distance from the lower-left corner to the left hole corner over "
              f"the two-contact states: {bs['min_distance']:.4f} against sqrt(Wh^2 - Wp^2) = "
              f"{bs['bound']:.4f}")

# %% [markdown]
# ### Fig. 4.35 and 4.36: the position-based plan and a simulation without uncertainty

# %%
from replica.tasks.qualitative.plan import PERCEPTION_PLAN, POSITION_PLAN

plan_tab = pd.DataFrame([{"state": k, "action": v.label} for k, v in POSITION_PLAN.items()])
replica.book.figures.save(plotting.table_figure(plan_tab.set_index("state"), fmt="{}",
                                           title="position-based plan (Fig. 4.35, read from the text)"),
                     "fig4.35")
search = ch45.sequence_search(task)
replica.book.figures.save(search.drop(columns="result"), "ch4.5-sequences")
best = ch45.example_run(search)  # the inserting run whose loop count is nearest the thesis's 6
res = best.result
fig = qf.figure_4_36(task, res, n_snapshots=8,
                    title=f"alpha0 = {best.alpha:.2f} rad, BackStep {best.backstep_fraction:.2f} "
                    f"of the bound: {best.actions} actions")
replica.book.figures.save(fig, "fig4.36")
print(res.sequence())

# %% [markdown]
# ## The perception of the qualitative planner (Sect. 4.5.4): Fig. 4.37, Tables 4.14-4.15
#
# A force/torque sensor on the top of the peg measures absolute forces and torque: the weight
# (2 kgf) plus the contact reactions (0-5 kgf each), tilts 0-45 degrees, no friction. The seven
# perception states P0-P6 stand for the positional states of the qualitative model (Table
# 4.14). A 10×10 map is trained, labelled and tested on three sets of 2,100 readings.

# %%
from replica.tasks.qualitative import sensor as qs

display(claims.assume("Sect. 4.5.4 gives neither the clearance, the map's lattice nor its schedule: "
              "clearance 1%, hexagonal bubble 10x10, 20 epochs (1/11 ordering, alpha 0.2, "
              "radius 10; tuning alpha 0.04, radius 3); the torque is taken about the sensor "
              "at the middle of the top edge; reactions uniform in [0, 5] kgf."))
replica.book.figures.save(qf.figure_4_37(qs.ForceSensor()), "fig4.37")
replica.book.figures.save(qs.table_4_14(), "tab4.14")
t415 = ch4.table_4_15(mode, seed)
t415_2 = ch4.table_4_15(mode, seed, min_reaction=2.0)
replica.book.figures.save(qf.figure_4_38(t415["first"]["som"]), "fig4.38")
replica.book.figures.save(t415["mean"].round(2).reset_index(), "tab4.15")
replica.book.figures.save(plotting.table_figure(
    t415["mean"], title=f"tab4.15: 10x10 map, reactions 0-5 kgf (mean ± sd of "
    f"{len(t415['accuracy'])} seeds)", sd=t415["sd"]), "tab4.15")
WHY415 = ("with reactions drawn from 0 kgf, a contact with a small reaction reads almost like "
          "the weight alone (P0) and the two nearly opposite reactions of P6 cancel, so the "
          "states overlap in the data themselves; with reactions of at least 2 kgf the same "
          "map gets "
          f"{t415_2['accuracy'].accuracy.mean():.1f}%, and its largest confusion is P1/P4, "
          "the thesis's")
for k, st in enumerate(qs.PERCEPTION_STATES):
    d = float(t415["mean"].loc[st, st])
    claims.record(f"c4.5-t4.15-p{k}", round(d, 3),
                  note=f"diagonal of Table 4.15, mean of {len(t415['accuracy'])} seeds; with "
                  f"reactions >= 2 kgf {float(t415_2['mean'].loc[st, st]):.1f}",
                  why={f"c4.5-t4.15-p{k}": WHY415} if d < 94 else None)
pd.concat({"reactions 0-5 kgf": t415["mean"], "reactions 2-5 kgf": t415_2["mean"]}, axis=1).round(1)

# %% [markdown]
# ### Fig. 4.39 and 4.40: the perception-based plan driven by the sensed forces

# %%
pplan = pd.DataFrame([{"perception state": k, "positional states": ", ".join(q.TABLE_4_14[k]),
                       "action": v.label} for k, v in PERCEPTION_PLAN.items()])
replica.book.figures.save(plotting.table_figure(pplan.set_index("perception state"), fmt="{}",
                                           title="perception-based plan (Fig. 4.39)"), "fig4.39")
comp = ch45.plan_comparison(mode, seed)
ctab = comp.groupby(["plan", "left_of_hole", "error"]).agg(
    success=("success", "mean"), actions=("actions", "mean"), runs=("success", "size"))
replica.book.figures.save(ctab.reset_index(), "ch4.5-plans")
sensor, som = ch45.perception_map(task, mode, seed)
prun, rd = ch45.perception_run(task, q.Pose(-2.0, 1.0, best.alpha), sensor, som,
                               backstep=best.backstep_fraction * q.max_backstep(task),
                               initial_left=2 * task.Wh + 0.0123, random_state=seed)
fig = qf.figure_4_40(rd, title=f"perception-based run: {prun.outcome}, {len(prun.actions)} "
                     f"actions; the readings the plan sensed (reactions 2-5 kgf)")
replica.book.figures.save(fig, "fig4.40");

# %% [markdown]
# ### The choices the text leaves open: clearance, the cap on a run, the starts
#
# Sect. 4.5 prints no dimension of the task and no bound on a run's length, and its claim is
# about starts "left of the hole". The replica's clearance (9.1%) and cap (80 actions) are
# choices; the table runs the c4.5 claims' quantities again for clearances of 1% (Sect. 4.3's,
# the only one the chapter prints for its 2-D peg), 5%, 9.1% and 15%, and caps of 80, 150
# and 300 actions, from the starts left of the hole (x0 < -Wh/2). The runs are made once
# with the largest cap; a run is the same up to any cap, so a smaller cap keeps the runs that
# finish within it. The claims are judged on the starts left of the hole; the start x0 = 0.2
# (over the hole) stays in the comparison above as a check. From it the position-based plan
# fails even without errors: its first move left runs a whole action's travel (8 peg widths)
# past the hole's edge, and the compliant slide back, limited to the same travel, meets no
# event before its end, so the simulator leaves the peg where it was.

# %%
sens = ch45.sensitivity(mode, seed)
replica.book.figures.save(sens, "ch4.5-sensitivity")
here = sens[np.isclose(sens["clearance (%)"], round(100 * ch45.clearance_of(task), 2))]
top = sens[sens.cap == sens.cap.max()]


def cells(mask):
    """The (clearance, cap) cells of the sensitivity table where ``mask`` holds."""
    return ", ".join(f"{c:g}%/{k}" for c, k in sens.loc[mask, ["clearance (%)", "cap"]]
                     .itertuples(index=False)) or "none"


def listed(values, fmt="{:g}"):
    return ", ".join(fmt.format(v) for v in values)


inserting = sens.groupby("clearance (%)")["sequence runs inserting (%)"]
form_runs = int(sens["runs of the thesis's form"].sum())
WHY45["c4.5-sequence"] = (
    "Fig. 4.35 is not printed and the sequence depends on the plan read from the text, the "
    "start and the step sizes: the replica reproduces the loop of backing, rotating and "
    "touching the right corner, whose count falls with a longer BackStep, then jams on the "
    f"right wall ([S6,c2,c3]) {best.jams} times before the goal, where the thesis's run jams "
    "once" + ("; no clearance and no cap of the sensitivity table gives a run of the thesis's "
              "form, so the repeated jams come from the plan and the model, not from those "
              "choices" if form_runs == 0 else ""))
claims.record(
    "c4.5-sequence", res.sequence(), why=WHY45,
    note=f"from (-2, 1, {best.alpha:.2f}) with a BackStep of {best.backstep_fraction:.2f} of "
    f"Eq. 4.4's bound, the inserting run whose loop count is nearest the thesis's 6 "
    f"({best.loop_repeats} repeats, {best.jams} jams on the right wall, {best.plan_actions} "
    f"actions); sensitivity (table ch4.5-sensitivity), clearances "
    f"{listed(top['clearance (%)'])}% and caps {listed(sorted(set(sens.cap)))}: "
    f"{form_runs} inserting runs have the thesis's form "
    f"(one jam); the fewest jams of any inserting run are {listed(top['fewest jams'])}, the "
    f"example's {listed(top['example jams'])} (loops {listed(top['example loops'])}) at those "
    f"clearances; with caps from {sens.cap.min()} to {sens.cap.max()} the search's runs that "
    f"insert the peg are {listed(zip(inserting.min(), inserting.max()), '{0[0]:.0f}-{0[1]:.0f}%')}"
    " at those clearances")
left = comp[comp.left_of_hole]
per = left[left.plan == "perception"]
other = comp[~comp.left_of_hole]
pos_left = left[left.plan == "position"].groupby("error").success.mean().round(2).to_dict()
check_per = other[other.plan == "perception"].success.mean() * 100
check_pos = other[(other.plan == "position") & (other.error == 0)].success.mean() * 100
WHY45["c4.5-order-perception-plan"] = (
    "driven by SOM-identified states only, the plan inserts the peg from most but not all "
    "starts: the map misreads some states (the Table 4.15 map misreads about "
    f"{100 - t415_2['accuracy'].accuracy.mean():.0f}% of its test readings at reactions 2-5 "
    "kgf), an action that needs a contact the peg does not have does nothing, and a run may "
    f"use up its actions (with caps {listed(here.cap)} the share of inserting runs is "
    f"{listed(here['perception (%)'], '{:.0f}%')}); the thesis reports all states correctly "
    "identified")
claims.record(
    "c4.5-order-perception-plan", bool(per.success.all()),
    why=None if per.success.all() else WHY45,
    note=f"{per.success.mean() * 100:.0f}% of {len(per)} perception-based runs from starts left "
    f"of the hole (x0 in {sorted(set(per.x0))} < -Wh/2 = {-task.Wh / 2:.2f}, tilts "
    f"{sorted(set(per.alpha0))}, errors {sorted(set(per.error))}) insert the peg within "
    f"{ch45.MAX_ACTIONS} actions; position-based: {pos_left}; check, starts over the hole "
    f"(x0 in {sorted(set(other.x0))}): perception-based {check_per:.0f}%, position-based "
    f"without error {check_pos:.0f}%; sensitivity (table ch4.5-sensitivity): perception-based "
    f"{listed(here['perception (%)'], '{:.0f}%')} with caps {listed(here.cap)} at "
    f"{here['clearance (%)'].iloc[0]:g}% clearance; the claim holds in "
    f"{cells(sens['perception claim'])} of {len(sens)} (clearance/cap) cells; with the "
    "largest cap "
    f"{listed(zip(top['clearance (%)'], top['perception (%)']), '{0[0]:g}%: {0[1]:.0f}%')}")

# %% [markdown]
# ## What the replica finds
#
# Numbers from the committed full run (10 seeds; `figures/claims.csv`).
#
# **Reproduced.** The frictionless 16×9 map has the thesis's quantization error (0.094). With
# friction, the map of Table 4.1 identifies 88.4% of the test samples (thesis 88%), stays at
# 87-89% for clearances from 0.2% to 2% (thesis 84.7-89.3%) and degrades with friction as in
# the thesis: 89.2, 88.4, 75.2 and 57.0% correct for mu = 0.1, 0.2, 0.4 and 0.8 (thesis 90.1,
# 88, 74.8, 54). A new map trained at mu = 0.8 recovers 77.0% (thesis 77.5%), the retrained
# first map 75.4% after 20,000 steps and 76.6% after 60,000 (thesis 77% and 78.5%), and the
# collective output of Eq. 4.2 answers every sample (76.8% at mu = 0.8, 89.3% at mu = 0.2;
# thesis 80.7% and 87.2-88.2%).
#
# **Deviates.** The totals agree, the per-state split of Table 4.1 does not: p1 is recognised
# 97% of the time (thesis 59%) and p3 64% (thesis 100%): in the replica's contact model, the
# two-point contact p3, whose reaction combines p1's and p2's, takes the confusions that the
# thesis's p1 took. At mu = 0.8 fewer samples are left unknown (19.6% against 33.7%). The
# qualitative comparisons that hinge on a point or two (the retrained against the new map,
# the collective output against the winner label, the unknown rate between mu = 0.1 and 0.2)
# come out as ties within the spread over seeds rather than as the thesis's small
# advantages. Without the angle, p1 and p4* share only a fifth of their winners, less than
# the thesis's "almost the same units"; the angle input does separate them.
#
# **The qualitative planner (Sect. 4.5).** Table 4.13 derived from the printed constraints
# agrees with the printed signs inside the hole except for dr6/dy (the printed r6 grows with
# y); Eq. 4.4's bound is exactly the smallest distance from the peg's corner to the hole
# corner over the two-contact states. The plan read from the text inserts the peg from a
# start like the thesis's through the loop ([S5,c1,c2] [S5,c2] [S5,c1]) repeated while the
# tilt falls, then jams on the right wall and backs off until it enters; it jams more than
# once, where the thesis's run jams once, and no choice the text leaves open changes that:
# at none of the clearances tried from 1% to 15% and no cap up to 300 actions does a run of
# the search jam only once (table ch4.5-sensitivity). With position errors of 0.01 or more
# the position-based plan fails from every start tested, because contacts computed from
# wrong positions send it the wrong motions; driven by the force sensor's SOM it succeeds
# from most starts left of the hole, and how many hangs on the clearance and the cap (the
# same table). Table 4.15 deviates: with reactions drawn down to 0 kgf the states overlap in
# the readings themselves and the map identifies about 70% of them (thesis 98%); with
# reactions of at least 2 kgf about 90%.

# %% tags=["remove-input"]
ledger = claims.build_ledger(run.out)
claims.ledger_markdown(ledger, ("c4.3", "c4.5"))

# %% [markdown]
# ## Sect. 4.4: tool insertion in a flexible manufacturing cell (simulated stand-in)
#
# The thesis monitored real insertions of tools, by an ABB IRB 2000 arm, into the tool exchanger
# of a machining centre and into the clamps of a tool pallet, each clamp with two flexible claws
# that must yield for the tool to seat. Those recordings are lost. **What follows is a
# simulation, not the thesis's data**: `replica.tasks.fms` builds a MuJoCo clamp with two spring-loaded
# hinged claws, a round tool flange with a notch on its +y side, and a wrist carried by a stiff
# position servo with a six-axis force/torque sensor read through the Zebra cell's sensor chain
# (noise, 10-bit converter, 4 Hz Butterworth filter at 140 Hz). Its docstring says what stands
# in for what. Every insertion has a guarded approach along OZ that stops on a normal-force
# threshold, a push into the clamp (the claws yield), a hold, the release of the tool and a
# retreat; the six signals are taken at 100 instants (machining centre) or 55 (pallet) and
# normalised to unit length, as in the thesis. The maps and their training follow
# Sect. 4.4 (`replica.experiments.ch4_fms`).

# %%
from replica.experiments import ch4_fms
from replica.tasks import fms

display(claims.assume(
    "Sect. 4.4 (FMS): the insertions are simulated (replica.tasks.fms), not the thesis's recordings; "
    "geometry, springs, masses, speeds and thresholds are this model's choices (fms module "
    "docstring).",
    "Sect. 4.4: OZ is the approach axis, OY left-right, OX up-down (gravity along -x); the "
    "signals keep the weight of gripper and tool (no compensation), so the samples before "
    "contact and after the release form the start and end regions B and E.",
    "Sect. 4.4: each sample is the six-vector (Fx, Fy, Fz, Mx/l, My/l, Mz/l), l = 0.1 m, "
    "divided by its norm ('normalized to unit length').",
    "Sect. 4.4: insertions repeat with a position error of sd 0.25 mm per axis and a friction "
    "varied by up to 30% (the arm's repeatability and the grasp); six training insertions per "
    "offset, new insertions for the tests.",
    "Sect. 4.4: the 22x15 map's step counts are not printed: 4,000 ordering and 40,000 tuning "
    "steps, as for the two smaller maps.",
    "Sect. 4.4: a unit's region is the label (B, E or an offset) whose samples give it the "
    "largest mean activation (Eq. 4.1, sigma 0.5); an offset 'has a region' if it owns a unit.",
    "Sect. 4.4: Eq. 4.3's threshold mu is the 99th percentile of the training samples' "
    "distances to their winners; the unknown share counts samples between contact and release.",
    "Sect. 4.4: 'told from a correct insertion within the first few samples' is read as: a "
    "nearest-trajectory classifier on the 22x15 map stops answering 0 mm within 5 samples "
    "after the contact (a tenth of the pallet's 55) in every test run.",
))

# %% [markdown]
# ### Fig. 4.23: the sensor signals of insertions in the machining centre
#
# One insertion per offset along OY (0, +1, +2, +3 mm). The dotted line marks the detected
# contact, the dashed one the release of the tool.

# %%
sig = ch4_fms.figure_4_23(mode, seed)
replica.book.figures.save(plotting.insertion_signals(
    sig, suptitle="machining centre (simulated): filtered signals, weight included"), "fig4.23");

# %% [markdown]
# ### Figs. 4.24 and 4.25: the 14×8 map of the machining centre
#
# Twenty-four insertions (six per offset, 100 samples each) train a 14×8 hexagonal bubble map
# (ordering 4,000 steps, η 0.2, r 8; tuning 40,000, η 0.04, r 3). Each panel sums the
# activations (Eq. 4.1, σ = 0.5) of one new insertion and draws the trajectory of its winners.

# %%
mc = ch4_fms.machining_centre(mode, seed)
som14 = mc["som"]
patterns = {lab: ch4_fms.summed_activation(som14, r) for lab, r in mc["examples"].items()}
replica.book.figures.save(plotting.activation_trajectories(
    som14, patterns, suptitle="14x8 map, machining centre: summed activation and winners"),
    "fig4.24")
fig, ax = plt.subplots(figsize=(6.5, 3.2))
plotting.map_partition(ax, som14, mc["classes"], mc["unit_class"],
                       dangerous=[c for c in mc["classes"] if c not in ("0", "B", "E")],
                       title="14x8 partition (dark: the thesis's incorrect insertions)")
replica.book.figures.save(fig, "fig4.25")
ordered, step = ch4_fms.progression(mc["centroids"])
WHY44 = {}
claims.record("c4.4-order-offset-continuous", ordered, why=WHY44,
              note="winner centroids of the contact samples (lattice x, y): "
              + ", ".join(f"{k}: ({v.x:.1f}, {v.y:.1f})" for k, v in mc["centroids"].iterrows())
              + f"; projections on the 0 -> +3 mm line strictly increase (smallest step "
              f"{step:.2f}); simulated insertions, seed {seed}")
mc["centroids"].round(2)

# %% [markdown]
# ### Figs. 4.26-4.30: the pallet, offsets -4 to +4 mm
#
# The training offsets are the thesis's: -4, -3, -2, -1, 0, +1, +3 and +4 mm (55 samples per
# insertion); +2 mm is only in the test runs. The same data train the 11×9 map (ordering
# 4,000, η 0.2, r 9; tuning 40,000, η 0.04, r 3) and the 22×15 map (η 0.2, r 15; η 0.04, r 5).
# Dark regions: offsets whose simulated insertions mostly fail to seat.

# %%
pr = ch4_fms.pallet_runs(mode, seed)
pal = pr["first"]
dangerous = [k for k, v in pal["seated"].items() if v < 0.5]
for size, (fa, fp) in {"11x9": ("fig4.26", "fig4.27"), "22x15": ("fig4.29", "fig4.30")}.items():
    mp = pal["maps"][size]
    pats = {lab: ch4_fms.summed_activation(mp["som"], pal["examples"][lab])
            for lab in sorted(pal["examples"], key=float)}
    replica.book.figures.save(plotting.activation_trajectories(
        mp["som"], pats, ncols=3, suptitle=f"{size} map, pallet: summed activation and winners "
        "(+2 mm not in training)"), fa)
    fig, ax = plt.subplots(figsize=(0.3 * mp["som"].xdim + 3.2, 0.26 * mp["som"].ydim + 0.8))
    plotting.map_partition(ax, mp["som"], mp["classes"], mp["unit_class"], dangerous=dangerous,
                           title=f"{size} partition; offsets without a region: "
                           f"{mp['merged'] or 'none'}")
    replica.book.figures.save(fig, fp)
pal["seated"].rename("share of seated insertions").to_frame().T

# %% [markdown]
# ### Fig. 4.28: the activation as a sequence of snapshots (11×9 map)
#
# Instantaneous activations at 1, 3, 6 and 12 samples after the contact for +3 mm, 0 and -3 mm.

# %%
after = (1, 3, 6, 12)
frames = ch4_fms.snapshots(pal["maps"]["11x9"]["som"], pal["snapshot_runs"], after)
replica.book.figures.save(plotting.activation_snapshots(
    pal["maps"]["11x9"]["som"], frames, after, suptitle="11x9 map, pallet: snapshots"), "fig4.28");

# %% [markdown]
# ### Resolution, early detection and the unknown-state warning
#
# Per seed: how many of the eight training offsets own a region on each map, how many samples
# after the contact the nearest-trajectory classifier needs to tell ±3 mm from a correct
# insertion, and the share of unknown-state warnings (Eq. 4.3, 22×15 map) for new insertions at
# trained offsets and with errors of -2 and +2 mm along OX, a type absent from training. The
# thesis's claim is about an error along OX in general ("this type of error will give a very
# different input pattern from those caused by other errors", Sect. 4.4.4), so it is judged
# on both signs.

# %%
per = pr["per_seed"]
replica.book.figures.save(per, "ch4.4-seeds")
n_off = pr["n_offsets"]
res = (per["owned 22x15"] == n_off) & (per["owned 11x9"] < n_off)
if res.mean() <= 0.5:
    WHY44["c4.4-order-resolution"] = (
        "the simulated insertions repeat more closely than real ones (one model, few sources "
        "of scatter), so the offsets' signals stay apart and the 11x9 map too gives every "
        "offset a region; the 22x15 map gives each region more units")
claims.record("c4.4-order-resolution", bool(res.mean() > 0.5), why=WHY44,
              note=f"offsets owning a region (of {n_off}) per seed: 11x9 "
              f"{per['owned 11x9'].tolist()}, 22x15 {per['owned 22x15'].tolist()}; "
              f"true in {int(res.sum())} of {len(per)} seeds")
tell = per[["tell +3 (max)", "tell -3 (max)"]].to_numpy()
claims.record("c4.4-order-early-detection", bool(np.all(tell <= 5)), why=WHY44,
              note=f"samples after contact to tell +3 / -3 mm from 0 (worst test run, 22x15 "
              f"map) per seed: {tell[:, 0].tolist()} / {tell[:, 1].tolist()}; 55 samples "
              f"span {fms.CLAMPS['pallet'].window_s:.2f} s ({pal['sample_period'] * 1e3:.0f} ms each)")
unk = ((per["unknown OX -2 (%)"] > 50) & (per["unknown OX +2 (%)"] > 50)
       & (per["unknown trained (%)"] < 5))
u0 = pal["unknown"].set_index("condition")
trained = ch4_fms.UNKNOWN_CONDITIONS[0][0]
if not unk.all():
    WHY44["c4.4-order-unknown-state"] = (
        "OX -2 mm lowers the flange onto the pallet's plate, 1 mm under it, which takes the "
        f"weight: in contact Fx reads {u0.loc['OX -2 mm', 'Fx in contact (N)']:.1f} N against "
        f"{u0.loc[trained, 'Fx in contact (N)']:.1f} N for the trained offsets, and the samples "
        f"lie {u0.loc['OX -2 mm', 'distance / mu (median)']:.1f} times mu (median) from their "
        "winners; "
        "OX +2 mm lifts the flange clear of the plate, and the claws' teeth and the seat, "
        "prisms along OX longer than the flange is thick, meet it as before: Fx "
        f"{u0.loc['OX +2 mm', 'Fx in contact (N)']:.1f} N, the samples "
        f"{u0.loc['OX +2 mm', 'distance / mu (median)']:.2f} times mu (median; largest "
        f"{u0.loc['OX +2 mm', 'distance / mu (max)']:.2f}) from their winners, as close as the "
        f"trained offsets' {u0.loc[trained, 'distance / mu (median)']:.2f}: the model's clamp "
        "does not see a rise, where the thesis expects every OX error to change the pattern "
        f"(first seed, {int(u0.loc['OX +2 mm', 'runs'])} runs per condition)")
claims.record("c4.4-order-unknown-state", bool(unk.all()), why=WHY44,
              note=f"unknown share OX -2 mm {per['unknown OX -2 (%)'].round(1).tolist()}%, "
              f"OX +2 mm {per['unknown OX +2 (%)'].round(1).tolist()}%, trained offsets "
              f"{per['unknown trained (%)'].round(1).tolist()}% per seed (mu = {pal['mu']:.3f}, "
              "99th percentile of training distances; judged on both signs of the OX error)")

# %% [markdown]
# **Beyond the thesis: how soon the map names the offset.** For each new insertion, the
# winners from the contact on are compared sample by sample with those of every training
# insertion; the nearest gives the answer. The table gives, per offset, from which sample after
# the contact the answer stays right (22×15 map, first seed), and from which it stays "not
# 0 mm". Then the unknown-state shares of every condition tested.

# %%
replica.book.figures.save(pal["detection"].round(3), "ch4.4-detection")
replica.book.figures.save(pal["unknown"].round(2), "ch4.4-unknown")

# %%
pal["unknown"].round(1)

# %% [markdown]
# ### What the simulation can and cannot stand in for
#
# It stands in for the structure of the experiment: a guarded approach, claws that yield and
# snap back, a notch that catches one claw for positive offsets while the round side slides
# for negative ones, a common start region before the contact and an end region after the
# release, and six force/torque signals with noise and filtering. On it the thesis's method
# works as described: the offsets line up across the 14×8 map, the maps partition into a
# region per offset plus B and E, ±3 mm are told from a correct insertion a few samples after
# the contact, and an error along OX that pushes the flange against the pallet's plate raises
# the unknown-state warning of Eq. 4.3 on almost every sample.
#
# It cannot stand in for the real cell: the tool's and the clamps' true shapes, the IRB 2000's
# compliance and controller, the real sensor's noise and drift, and the scatter between real
# insertions are all guesses. The simulated insertions repeat more closely than real ones, so
# offsets separate more easily: the 11×9 map did not merge offsets as the thesis's did, and an
# OX error that lifts the tool (rather than pushing it into the plate) changes nothing the
# sensor can see. Numbers here describe the model, not the thesis's cell.

# %% tags=["remove-input"]
ledger = claims.build_ledger(run.out)
claims.ledger_markdown(ledger, "c4.4")
