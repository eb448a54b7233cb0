# %% [markdown]
# # Chapter 3 — Learning approaches: SOM and multiple-SOM classification
#
# This notebook regenerates the first half of thesis chapter 3 (Sects. 3.1–3.2): the
# two-class problems of Kohonen et al. (1988) (Fig. 3.2, Fig. 3.3, Table 3.1), and the two
# real benchmarks, sonar (mines vs rocks) and vowel recognition (Table 3.2).
#
# The method under test is **MSOM** (Sect. 3.2): one self-organizing map per class, trained
# unsupervised on that class's samples, then labelled either *separately* (every unit carries
# its map's class: MSOM(1), Eq. 3.6) or *jointly* (all maps labelled by hit counts with all the
# training data: MSOM(2)). It is compared with a single *calibrated* SOM, a map trained on all
# the data and labelled by hit counts.
#
# Everything runs from `replica`: the SOM (`replica.learning.som`, trained by SOM_PAK 3.1's rules and
# checked against real SOM_PAK runs), MSOM (`replica.learning.msom`), the data (`replica.datasets`) and
# one function per thesis artifact in `replica.experiments.ch3`.
#
# **Modes.** `full` is the thesis's scale with 10 seeds per cell; `quick` the same scale with 3
# seeds; `smoke` a tiny run that only checks the pipeline.

# %% tags=["parameters"]
mode: str = "quick"
seed: int = 0

# %% tags=["hide-input"]
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import replica.book.figures
from replica.book import claims, plotting
from replica.experiments import ch3

run = replica.book.figures.begin(
    "ch03_learning", mode=mode, seed=seed,
    params={"scale": ch3.scale(mode).__dict__, "schedule": ch3.SCHEDULE,
            "map_side": ch3.MAP_SIDE})
thesis = claims.thesis_claims().set_index("id")
print(f"mode={mode} seed={seed}")

# %% [markdown]
# ## Assumptions
#
# The thesis gives the map sizes and the training lengths but not the learning-rate and
# radius schedules, the sample order, nor the size of the single calibrated SOM in Table 3.1.
# The replica fixes them once for the whole chapter:

# %% tags=["remove-input"]
display(claims.assume(
    "SOM training schedules are not printed in chapter 3: every map is trained in two SOM_PAK "
    "phases with the recipe the thesis prints for its maps of chapters 4 and 5 (ordering over "
    "1/11 of the steps, alpha 0.2, radius the shorter side of the map; fine tuning over the "
    "rest, alpha 0.04, radius a third of the shorter side, at least 1), the total being the "
    "stated number of epochs; alpha falls linearly to 0 and the radius to 1 in each phase; "
    "samples are drawn in a new random order every epoch; codebooks start uniform in the "
    "data's bounding box. A first reading (ordering over 10% with alpha 0.05 and half the "
    "longer side) left some 6x6 maps of Fig. 3.3 folded (topographic error up to 0.11 against "
    "at most 0.016 with this recipe) and was replaced by it for that reason.",
    "Table 3.1 map sizes: 6x6, 8x8 and 10x10 for d = 2, 4, 6 ('The studied size is 6x6, 8x8, "
    "and 10x10'), for every class map and for the single calibrated SOM of the claims; a "
    "single SOM with as many units as both class maps together (12x6, 16x8, 20x10), as the "
    "sonar (12x6 vs 2 x 6x6) and vowel (100 vs 99 units) comparisons of Sect. 3.2.4 have, is "
    "run beside it as a sensitivity check (the 'One SOM (2x units)' column).",
    "Table 3.1 training and test sets are drawn afresh for every seed (2000 samples per class "
    "each); reported values are means over seeds.",
    "Units that no training sample wins stay unlabelled; a test sample is classified by the "
    "nearest labelled unit.",
    "BP and LVQ columns: the thesis cites Kohonen et al. (1988); the replica computes its own "
    "baselines, an MLP with 8 tanh hidden units (Adam, 100 epochs) and LVQ1 with 5d codebook "
    "vectors (50 epochs), and compares them with the cited values.",
    "Sonar: 'half for training, half for testing' is taken as the aspect-angle split marked in "
    "the original files (104 / 104 patterns) for the claims; stratified random halves are run "
    "beside it as a check; the 12x6 single SOM is trained 500 epochs too.",
    "Vowel: the single 100-unit SOM is a 10x10 map trained 2200 epochs on all 528 frames.",
))

# %% [markdown]
# Where a full run of the replica deviates from the thesis, the reason is written once here and
# carried into the claim's note (and so into `REPRODUCTION.md`); the discussion at the end of
# the notebook sets the numbers side by side.

# %% tags=["remove-input"]
WHY = {
    "c3.1-lvq-easy-d4": "plain LVQ1 with 5d codebooks stays 2-4 points above the cited LVQ at "
    "d = 4 and 6 whatever its length (5-200 epochs) or start; Kohonen et al. tuned theirs, and "
    "more codebooks (20d) close 1-2 points of the gap; no MSOM value depends on it",
    "c3.1-order-onesom-degrades": "the replica's single calibrated SOM does not worsen from "
    "d = 2 to d = 6 in the easy problem, at the stated size nor with twice the units (values "
    "in the note)",
    "c3.2-sonar-msom-separate": "on the aspect-angle split of the original files the maps do "
    "much better than the thesis; on random halves of the data they give the thesis's values "
    "(the 'random halves' rows), which suggests the thesis split at random: Gorman & "
    "Sejnowski's aspect-angle-independent results, 77.1-84.7%, are the range the thesis quotes",
    "c3.2-vowel-msom": "the training schedule, which the thesis leaves open, moves the "
    "replica's eleven 3x3 maps by the range in the note",
    "c3.2-vowel-onesom": "the training schedule, which the thesis leaves open, moves the "
    "replica's single 10x10 map by the range in the note; the comparison the thesis draws "
    "(the multiple SOMs well above the single map) is in Table 3.2",
}
WHY.update({
    "c3.5-order-elman-map2": "on the designed mapping 2 the FSA extracted from the 4-2-4 "
    "network improves on the current symbol, but by less than half, and stays well above the "
    "topology FSA: its states say less than the topology FSA's about which of the two regions "
    "of a symbol the agent is in",
    "c3.5-order-intervals": "the 4-interval FSA is the least stable and the 6-interval one "
    "ends lower than the 5-interval one, as the thesis says, but it reaches the halfway level "
    "at the same time as the 5-interval one, not later; with three runs per interval count, "
    "the runs of one count differ as much as the counts do",
    "c3.5-elman1-mse-train": "the designed mapping 1 has large regions, so the next reading "
    "mostly repeats the current one and is easier to predict than on the thesis's layout; the "
    "validation MSE is within tolerance",
})
WHY["c3.1-lvq-easy-d6"] = WHY["c3.1-lvq-easy-d4"]
WHY["c3.2-sonar-msom-joint"] = WHY["c3.2-sonar-msom-separate"]
WHY["c3.2-sonar-onesom"] = (WHY["c3.2-sonar-msom-separate"] + "; the single 12x6 map stays "
                            "above the thesis's 60.7% on random halves too")



# %% [markdown]
# ## Fig. 3.2 — two normal classes in one dimension and the optimal boundaries
#
# Easy problem: $N(0, 1)$ against $N(2.32, 4)$; hard problem: $N(0, 1)$ against $N(0, 4)$, equal
# priors. With unequal variances the Bayes rule is quadratic, so in 1-D each problem has two
# boundaries.

# %%
panels = ch3.figure_3_2()
fig = plotting.class_densities_1d(panels)
replica.book.figures.save(fig, "fig3.2")
for p, v in panels.items():
    print(p, "boundaries", np.round(v["boundaries"], 3), f"Bayes error {100 * v['bayes_error']:.2f}%")

# %% [markdown]
# ## Fig. 3.3 — the 2-D easy problem and its class maps

# %%
f33 = ch3.figure_3_3_maps(mode, seed)
fig = plotting.data_and_maps_2d(f33["X"], f33["y"], f33["maps"], seed=seed)
replica.book.figures.save(fig, "fig3.3");

# %% [markdown]
# ## Table 3.1 — % test error on the two-class problems
#
# The theory column is the Bayes error, computed exactly: the optimal region of class 0 is a
# ball, $|x + \mu/3|^2 < R^2$, whose probability under each class is a (noncentral)
# chi-square probability.

# %%
runs = ch3.table_3_1(mode, seed)
t31 = ch3.summarise_table_3_1(runs, thesis)
replica.book.figures.save(t31, "tab3.1");

# %%
# the thesis's own columns; its BP and LVQ columns are cited (t31's "BP cited", "LVQ cited")
own31 = {m: {(p, int(d)): ch3.cited_table_3_1(thesis, m, p, int(d))
             for p, d in zip(t31.problem, t31.d)} for m in ("One SOM", "MSOM(1)", "MSOM(2)")}
fig = plotting.table_3_1_errors(t31, own31)
replica.book.figures.save(fig, "tab3.1");

# %% [markdown]
# ### Claims of Table 3.1
#
# The thesis's BP and LVQ columns are cited from Kohonen et al. (1988); the replica's values
# for those claims come from its own baselines (an MLP with 8 hidden units, LVQ1 with 5d
# codebook vectors), so a deviation there says how far this replica's baseline is from theirs.

# %%
notes = {"Theory": "exact Bayes error from (noncentral) chi-square probabilities",
         "One SOM": "one calibrated SOM of the class maps' size (6x6, 8x8, 10x10)",
         "MSOM(1)": "MSOM separate labelling", "MSOM(2)": "MSOM joint labelling",
         "BP (replica)": "replica's own MLP (8 tanh hidden units) vs the value cited from "
                         "Kohonen et al. 1988",
         "LVQ1 (replica)": "replica's own LVQ1 (5d codebooks) vs the value cited from "
                           "Kohonen et al. 1988"}
for method, key in ch3.TABLE_3_1_CLAIM_KEYS.items():
    for problem in ("easy", "hard"):
        for d in sorted(set(runs.d)):
            cid = f"c3.1-{key}-{problem}-d{d}"
            if cid in thesis.index:
                m, s, n = ch3.cell_stats(runs, problem, d, method)
                extra = "" if method == "Theory" else f"; mean of {n} seeds, sd {s:.2f}"
                claims.record(cid, round(m, 3), note=notes[method] + extra, why=WHY)
for cid, (value, text) in ch3.table_3_1_order_claims(runs, thesis).items():
    claims.record(cid, value, note=text, why=None if value else WHY)

# %% [markdown]
# ## Sonar and vowel: how much the open training schedule moves the results
#
# The thesis prints the training lengths of Sect. 3.2.4 (500 and 2200 epochs), not the
# learning rates, the radii or the share of ordering and fine tuning. Every sonar and vowel run
# below is repeated under each schedule of `ch3.SCHEDULE_VARIANTS` with the same seeds; the
# claims use the chapter's recipe, and their notes give the range over all schedules, the test
# of whether the open schedule could explain a deviation.

# %%
sens = ch3.schedule_sensitivity(mode, seed)
replica.book.figures.save(sens, "ch3.2-schedule-sensitivity")


def schedule_note(cid, problem, split, method):
    """The range of a claim's value over the schedules, and what it says about the claim."""
    sel = sens[(sens.problem == problem) & (sens.split == split) & (sens.method == method)]
    lo, hi = float(sel["mean"].min()), float(sel["mean"].max())
    t, tol = float(thesis.loc[cid, "thesis"]), float(thesis.loc[cid, "tolerance"])
    text = f"{lo:.1f}-{hi:.1f} over the {len(sel)} training schedules of the sensitivity table"
    if lo > t + tol or hi < t - tol:
        text += (" (outside the tolerance under every schedule: the open schedule does not "
                 "explain it)")
    elif lo >= t - tol and hi <= t + tol:
        text += " (within the tolerance under every schedule)"
    else:
        text += " (within the tolerance under some schedules only)"
    return text


sens.pivot_table(index=["problem", "split", "method"], columns="schedule", values="mean",
                 sort=False).round(1)

# %% [markdown]
# ## Sonar: mines vs rocks (Sect. 3.2.4)
#
# Two 6×6 maps trained 500 epochs, separate and joint labelling, against one 12×6 calibrated
# map; the aspect-angle split of Gorman & Sejnowski (104 training, 104 test patterns).

# %%
sonar_runs = ch3.sonar(mode, seed)
sonar_tab = ch3.summarise(sonar_runs, ["split", "method"], "accuracy")
sonar_ids = {"MSOM separate": "c3.2-sonar-msom-separate", "MSOM joint": "c3.2-sonar-msom-joint",
             "One SOM 12x6": "c3.2-sonar-onesom"}
sonar_tab["thesis"] = [float(thesis.loc[sonar_ids[m], "thesis"]) for m in sonar_tab["method"]]
replica.book.figures.save(sonar_tab, "sonar")
by = sonar_tab.set_index(["split", "method"])
for method, cid in sonar_ids.items():
    r, alt = by.loc[("aspect-angle", method)], by.loc[("random halves", method)]
    claims.record(cid, round(float(r["mean"]), 3),
                  note=f"aspect-angle split; mean of {int(r['n'])} seeds, sd {r['std']:.2f}; "
                  f"on random halves {alt['mean']:.1f} (sd {alt['std']:.2f}); "
                  + schedule_note(cid, "sonar", "aspect-angle", method), why=WHY)

# %% [markdown]
# ## Table 3.2 — speaker-independent vowel recognition
#
# Eleven 3×3 maps (99 units) trained 2200 epochs and labelled jointly, against one 100-unit
# map; the nearest-neighbour row is computed from the data, the other cited rows are Robinson's
# (1989) as printed in the thesis.

# %%
vowel_runs = ch3.table_3_2(mode, seed)
vs = ch3.summarise(vowel_runs, ["method"], "accuracy").set_index("method")
nn = ch3.nearest_neighbour_vowel()
rows = [{"classifier": c, "units": u, "% correct": v, "source": "cited (Robinson 1989)"}
        for c, u, v in ch3.ROBINSON_1989]
rows.append({"classifier": "Nearest neighbor", "units": None, "% correct": nn,
             "source": "replica (1-NN, Euclidean)"})
for m, units in (("Single SOM", 100), ("Multiple SOM", 99)):
    rows.append({"classifier": m, "units": units, "% correct": vs.loc[m, "mean"],
                 "source": f"replica, mean of {int(vs.loc[m, 'n'])} seeds (sd {vs.loc[m, 'std']:.2f})"})
t32 = pd.DataFrame(rows)
t32["thesis"] = [*(v for _, _, v in ch3.ROBINSON_1989), 56, 36, 52]
replica.book.figures.save(t32, "tab3.2")
claims.record("c3.2-vowel-msom", round(float(vs.loc["Multiple SOM", "mean"]), 3),
              note=f"11 maps of 3x3, joint labelling; mean of {int(vs.loc['Multiple SOM', 'n'])} seeds, "
              f"sd {vs.loc['Multiple SOM', 'std']:.2f}; "
              + schedule_note("c3.2-vowel-msom", "vowel", "standard", "Multiple SOM"), why=WHY)
claims.record("c3.2-vowel-onesom", round(float(vs.loc["Single SOM", "mean"]), 3),
              note=f"one 10x10 map; mean of {int(vs.loc['Single SOM', 'n'])} seeds, "
              f"sd {vs.loc['Single SOM', 'std']:.2f}; "
              + schedule_note("c3.2-vowel-onesom", "vowel", "standard", "Single SOM"), why=WHY)
claims.record("c3.2-vowel-nn", round(nn, 3), note="1-NN on the standard split, computed")

# %% [markdown]
# # Second half: Q-learning, the sensor grid world and automata (Sects. 3.4-3.5)
#
# An agent on an 11×11 grid must reach the central goal cell, reading only the sensor symbol
# of the cell it is on and moving to one of its 8 neighbours (a move off the grid leaves it in
# place, unannounced). It learns by tabular Q-learning (Eq. 3.13) with the learning-rate
# schedule of Eq. 3.16 ($\alpha_0 = 0.5$, $\tau = 300$), no discount, a penalty of 1 per step,
# and Boltzmann exploration (Eq. 3.17) whose temperature falls from 75 to 0.5 by Eq. 3.18
# ($\beta = 0.992$ per trial); 1500 trials of at most 100 steps, three runs per figure.
#
# The learner's *state* is what a tracker makes of its readings: the current symbol alone
# (Fig. 3.10), the state of the topology automaton built from the world (Fig. 3.11), or the
# state of an automaton extracted from an Elman network trained on random walks (Figs.
# 3.12-3.17). With an automaton the state is (automaton state reached by the earlier readings,
# current symbol).
#
# Beside each learning curve are two references the thesis does not draw: the optimum of an
# agent that knows its cell (the mean shortest path over the 120 starts) and the best fixed
# symbol-to-action policy, found by exhaustive search over all $8^6$ (or $8^4$) policies.

# %%
from replica.experiments import ch3_automata as ch35
from replica.tasks import gridworld

sc35 = ch35.scale(mode)
maps = gridworld.load_mappings()
display(claims.assume(
    "Fig. 3.7's mappings are not printed: they were designed from the text (data/"
    "gridworld_mappings.json). Mapping 1: a ring F around the goal and nine sectors C, A, B, D, "
    "E, D, C, A, B (10 regions, 6 symbols) admitting the walk of Fig. 3.6. Mapping 2: each symbol A-D on "
    "two regions on opposite sides of the goal (8 regions), no symmetry of the square, no "
    "fixed symbol-to-action policy averaging under half the 100-step cap, and a minimized "
    "topology FSA that tells the two regions of every symbol apart; among the nearest-site "
    "layouts of a seeded search (replica.tasks.gridworld_design.design_mapping2) with these "
    "properties, the one on which the best fixed policy needs the most steps.",
    "The temperature of Eq. 3.18 falls once per trial; the learning rate of Eq. 3.16 uses the "
    "count of updates of the pair so far (1 at the first).",
    "With an automaton the learner's state is (state reached by the earlier readings, current "
    "symbol); a reading the automaton cannot follow re-synchronises it to the state it reaches "
    "from its start on that symbol (an extracted automaton may miss some strings).",
    "Random walks for the Elman networks start at a random non-goal cell, move uniformly at "
    "random, have a length drawn uniformly below the stated bound and stop at the goal.",
    "Elman networks: logistic hidden and output units, context reset to 0.5 at each sequence, "
    "online backpropagation with momentum truncated at one step; MSE is the squared error "
    "summed over the outputs, averaged over patterns. Fig. 3.14 uses 5 and 7 intervals (the "
    "thesis does not say which 'other' FSAs it shows).",
))

# %% [markdown]
# ## Fig. 3.5 — Boltzmann action probabilities

# %%
b = ch35.figure_3_5()
fig, ax = plt.subplots(figsize=(7, 3.4))
temps = sorted(b.temperature.unique())
w = 0.8 / len(temps)
for k, T in enumerate(temps):
    d = b[b.temperature == T]
    ax.bar(d.action + (k - len(temps) / 2 + 0.5) * w, d.probability, w, label=f"T = {T:g}")
ax.set_xticks(range(8), [f"{a}\nQ={q:g}" for a, q in zip(b.action[:8], b.Q[:8])], fontsize=7)
ax.set_ylabel("probability of the action")
ax.legend(fontsize=8)
fig.tight_layout()
replica.book.figures.save(fig, "fig3.5");

# %% [markdown]
# ## Figs. 3.6 and 3.7 — the example walk and the two sensor mappings

# %%
walk = ch35.figure_3_6_walk(maps)
fig, ax = plt.subplots(figsize=(4.2, 4.2))
plotting.sensor_mapping(ax, walk["mapping"], walk["cells"],
                        title="readings: " + " ".join(walk["readings"]))
replica.book.figures.save(fig, "fig3.6")
fig, axes = plt.subplots(1, 2, figsize=(8.4, 4.4))
for ax, (name, m) in zip(axes, maps.items()):
    plotting.sensor_mapping(ax, m, title=f"{name}: {m.n_regions} regions, {m.n_symbols} symbols")
replica.book.figures.save(fig, "fig3.7")
claims.record("c3.5-grid-cells", maps["mapping1"].n_cells, note="11x11 grid, goal excluded")
claims.record("c3.5-map1-regions", maps["mapping1"].n_regions,
              note="8-connected regions of the designed mapping 1")
claims.record("c3.5-map2-regions", maps["mapping2"].n_regions,
              note="8-connected regions of the designed mapping 2")

# %% [markdown]
# ## Figs. 3.8 and 3.9 — the minimized topology FSAs

# %%
topo = ch35.topology_automata(maps)
for fid, name in (("fig3.8", "mapping1"), ("fig3.9", "mapping2")):
    t = topo[name]
    fig, ax = plt.subplots(figsize=(7, 7))
    t["min"].draw(ax, layout="shell")
    ax.set_title(f"{name}: minimized topology FSA, {t['min'].n_states} states, "
                 f"{t['min'].n_transitions} transitions", fontsize=9)
    replica.book.figures.save(fig, fid)
    print(name, "topology NFA", t["nfa"].n_states, "states /", t["nfa"].n_transitions,
          "transitions; DFA", t["dfa"].n_states, "/", t["dfa"].n_transitions, "; minimal",
          t["min"].n_states, "/", t["min"].n_transitions)

# %% [markdown]
# ## The Elman networks and their extracted automata (Figs. 3.12, 3.15)

# %%
fsas = ch35.elman_automata(maps, mode, seed)
fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
for ax, (name, d) in zip(axes, fsas.items()):
    net = next(iter(d.values())).network
    ax.plot(net.history_["epoch"], net.history_["train_mse"], label="training")
    ax.plot(net.history_["epoch"], net.history_["validation_mse"], label="validation")
    ax.set_title(f"{name}: {net.n_symbols}-{net.n_hidden}-{net.n_symbols} Elman network")
    ax.set_xlabel("epoch")
    ax.set_ylabel("MSE (summed over outputs)")
    ax.legend()
fig.tight_layout()
replica.book.figures.save(fig, "ch3.5-elman-mse")
for fid, name in (("fig3.12", "mapping1"), ("fig3.15", "mapping2")):
    ex = fsas[name][ch35.ELMAN[name]["intervals"]]
    fig, ax = plt.subplots(figsize=(7, 7))
    ex.minimal.draw(ax, layout="kamada_kawai")
    ax.set_title(f"{name}: minimized FSA from the Elman network, {ex.n_intervals} intervals: "
                 f"{ex.minimal.n_states} states, {ex.minimal.n_transitions} transitions",
                 fontsize=9)
    replica.book.figures.save(fig, fid)
key = {"mapping1": "elman1", "mapping2": "elman2"}
for name, ex in ((n, fsas[n][ch35.ELMAN[n]["intervals"]]) for n in maps):
    k = key[name]
    claims.record(f"c3.5-{k}-mse-train", round(ex.mse_train, 4),
                  note="squared error summed over the outputs, "
                            "averaged over the patterns of 100 random walks", why=WHY)
    claims.record(f"c3.5-{k}-mse-valid", round(ex.mse_valid, 4),
                  note="the same on 100 other walks", why=WHY)
    claims.record(f"c3.5-{k}-fsa-states", ex.minimal.n_states,
                  note=f"{ex.n_intervals} intervals; NFA "
                            f"{ex.nfa.n_states} states, DFA {ex.dfa.n_states}", why=WHY)
    claims.record(f"c3.5-{k}-fsa-trans", ex.minimal.n_transitions,
                  note="transitions of the partial minimal DFA", why=WHY)

# %% [markdown]
# ## Learning curves (Figs. 3.10, 3.11, 3.13, 3.14, 3.16, 3.17)

# %%
refs = {}
for name, m in maps.items():
    policy, best = gridworld.best_fixed_policy(m)
    refs[name] = {"random policy": ch35.random_policy_steps(m, mode, seed),
                  "best fixed symbol policy": best,
                  "knows its cell": gridworld.optimal_steps(m)}
    print(name, {k: round(v, 2) for k, v in refs[name].items()}, "best policy:",
          "".join(m.alphabet), "->", " ".join(gridworld.ACTION_NAMES[a] for a in policy))

conditions = {("mapping1", "symbol"): "symbol", ("mapping2", "symbol"): "symbol",
              ("mapping1", "topology"): topo["mapping1"]["min"],
              ("mapping2", "topology"): topo["mapping2"]["min"]}
for name in maps:
    conditions[(name, "elman")] = fsas[name][ch35.ELMAN[name]["intervals"]].minimal
    for q, ex in fsas[name].items():
        conditions[(name, f"q{q}")] = ex.minimal
curves = {k: ch35.learning_curves(maps[k[0]], c, mode, seed) for k, c in conditions.items()}


def curve_figure(fid, panels):
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 3.8), squeeze=False)
    for ax, (k, title) in zip(axes[0], panels):
        plotting.learning_curves(ax, curves[k], references=refs[k[0]], title=title)
    fig.tight_layout()
    replica.book.figures.save(fig, fid)


curve_figure("fig3.10", [(("mapping1", "symbol"), "mapping 1, current symbol"),
                         (("mapping2", "symbol"), "mapping 2, current symbol")])
curve_figure("fig3.11", [(("mapping1", "topology"), "mapping 1, topology FSA"),
                         (("mapping2", "topology"), "mapping 2, topology FSA")])
curve_figure("fig3.13", [(("mapping1", "elman"), "mapping 1, FSA from 6-2-6 Elman, 6 intervals")])
curve_figure("fig3.14", [(("mapping1", f"q{q}"), f"mapping 1, 6-2-6 Elman, {q} intervals")
                         for q in ch35.ELMAN["mapping1"]["other_intervals"]])
curve_figure("fig3.16", [(("mapping2", "elman"), "mapping 2, FSA from 4-2-4 Elman, 5 intervals")])
curve_figure("fig3.17", [(("mapping2", f"q{q}"), f"mapping 2, 4-2-4 Elman, {q} intervals")
                         for q in ch35.ELMAN["mapping2"]["other_intervals"]])

# %%
random_steps = {name: refs[name]["random policy"] for name in maps}
for cid, (value, text) in ch35.order_claims(curves, random_steps).items():
    claims.record(cid, value, note=text, why=WHY)

# %% [markdown]
# ## Every condition over many seeds, and the automata for 2-8 intervals
#
# The thesis shows three runs per condition. The table below gives, for each condition, the mean
# steps of the last 100 trials and the greedy policy's mean steps from all 120 starts, over
# several seeds (10 in full mode), including tabular Q-learning over a window of the last k
# symbols and actions, a memory that needs no automaton.

# %%
cond_runs = ch35.conditions_table(maps, fsas, topo, mode, seed)
cond_tab = (cond_runs.groupby(["mapping", "condition"], sort=False)
            .agg(states=("states", "first"), last100=("last100", "mean"),
                 last100_sd=("last100", "std"), greedy=("greedy", "mean"),
                 greedy_sd=("greedy", "std"), seeds=("seed", "count")).reset_index())
replica.book.figures.save(cond_tab, "ch3.5-conditions")
sizes = ch35.automaton_sizes(maps, fsas, mode, seed)
replica.book.figures.save(sizes, "ch3.5-automata")

# %% [markdown]
# ## What the replica finds
#
# Numbers below are from the committed full run (10 seeds per cell; `figures/claims.csv`).
#
# **Reproduced.** The Bayes errors of Table 3.1, computed exactly, agree with the printed
# theory column to 0.1 points (the printed 16.4 for the easy problem at d = 2 is 16.45). MSOM
# behaves as the thesis says: with separate labelling its error falls with the dimension in
# the easy problem (21.5, 19.3, 15.6% against the thesis's 21.7, 19.3, 16.4), joint labelling is
# better than separate labelling at every d (17.6, 15.9, 14.5% against 18.4, 16.3, 15.9), and in
# the hard problem at d = 2 MSOM(2) stays within 1 point of the cited BP and LVQ errors. The
# replica's own MLP with 8 hidden units lands within 1.2 points of the cited backpropagation errors. The vowel
# nearest-neighbour rule gives 56.3% (260 of 462 frames), Robinson's 56%.
#
# **Deviates.** (1) The single calibrated SOM does not get worse with the dimension: its error
# falls from 17.5% to 15.4% (thesis 17.9 to 18.3), so the qualitative claim that it is suited
# only to d = 2 is not borne out, though each cell is within the 3-point tolerance. (2) Plain
# LVQ1 with 5d codebooks is 2.5-4 points worse than the cited LVQ at d = 4 and 6; that column is
# a baseline, not the thesis's method. (3) Sonar on the aspect-angle split gives 89% and 88%
# for MSOM, far above the thesis's 76.2% and 78.6%; on random halves the same maps give 78.2%
# and 78.1%, the thesis's values, so the thesis most likely used a random split. (4) On the
# vowels both SOM systems do better than in the thesis (56.7% and 43.3% against 52% and 36%),
# while the gap between them, the thesis's point, remains (13 points against 16).
#
#
# **Second half (Sects. 3.4-3.5).** On mapping 1 the picture of the thesis is reproduced: the
# current symbol alone leaves the agent at about 50 steps (thesis: one run of three converges),
# the topology FSA brings it to about 11 steps, and the FSA extracted from the 6-2-6 Elman
# network with 6 intervals to about 22, more slowly (thesis: all runs converge, slower than the
# topology FSA). The extracted automata are of the thesis's size: 33 states and 146
# transitions against 23 and 113 for mapping 1; for mapping 2 the ledger gives them.
# Mapping 2 is designed from the properties the text states (`data/gridworld_mappings.json`
# lists them with the passages): each symbol on two regions on opposite sides of the goal, no
# fixed symbol-to-action policy averaging under half the 100-step cap, and reading sequences
# that tell the two regions of a symbol apart, so that the layout has no symmetry about the
# goal. On it the current symbol alone stays near the random policy and the topology FSA takes
# the agent far below it, as in the thesis. The FSA extracted from the 4-2-4 network improves
# on the current symbol by less than the thesis reports and stays above the topology FSA, and
# the order the thesis gives for 4, 5 and 6 intervals is only partly seen through the spread
# of three runs. The table of conditions adds a memory without an automaton, a window of the
# last symbols *and actions*.

# %% tags=["remove-input"]
ledger = claims.build_ledger(run.out)
claims.ledger_markdown(ledger, "c3.")
