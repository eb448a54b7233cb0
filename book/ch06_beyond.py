# %% [markdown]
# # Beyond the thesis — history, deep RL and what the SOM buys, on the same cell
#
# The thesis ends (Sect. 6.3) with its "direct extension": Q-learning over automata extracted
# from recurrent networks, on the robot. Chapter 3 shows that on a grid world only. A reader
# today also asks how the SOM and look-up-table learner compares with a deep RL agent trained
# on the same cell with the same budget of trials, and what the SOM itself contributes. Every
# number on this page is the replica's own; none has a thesis value, so none has a verdict.
#
# All conditions learn on the same starts: trial *k* of every condition starts where trial *k*
# of chapter 5's learning run of that peg starts, with chapter 5's timeouts (20 s for the
# cylinder, 30 s for the square) and its motion primitives.
#
# | condition | state or input | learner |
# |---|---|---|
# | winner | SOM winner x location region (chapter 5's run) | Q table, Boltzmann |
# | automaton | extracted automaton's state (Elman network over SOM winners) x region | same |
# | grid | cell of a uniform 4 x 3 x 2 grid over (Mx, My, Mz) x region | same |
# | kmeans | nearest of 24 k-means centres over the SOM's training torques x region | same |
# | dqn, ppo | filtered wrench and location, no SOM | Stable-Baselines3 defaults |

# %% tags=["parameters"]
mode: str = "quick"
seed: int = 0

# %% tags=["hide-input"]
import matplotlib.pyplot as plt
from IPython.display import Markdown

import replica.book.figures
from replica.book import claims, plotting
from replica.experiments import ch6

sc = ch6.scale(mode)
run = replica.book.figures.begin("ch06_beyond", mode=mode, seed=seed,
                            params={"scale": {k: (list(v) if isinstance(v, tuple) else v)
                                              for k, v in sc.__dict__.items()}})
print(f"mode={mode} seed={seed}; pegs {', '.join(sc.pegs)}; {sc.n_seeds} seeds; "
      f"cylinder {sc.cyl_trials} trials, square {sc.sq_trials}")

# %% tags=["remove-input"]
display(claims.assume(
    f"Trial budget: the cylinder learns for {ch6.SCALES['full'].cyl_trials:,} trials and the "
    f"square for {ch6.SCALES['full'].sq_trials:,} in full mode, over {ch6.SCALES['full'].n_seeds} "
    "seeds (the thesis's learner has 4,000 and 8,000), about 0.75 million simulated seconds; "
    "the thesis's counts for five conditions, two pegs and three seeds would be 4.5 million. "
    "With a state made of the true octant and yaw sign, chapter 5's learner reaches 99% on "
    "the square within 1,500 trials (its ablation), so this budget shows whether a state "
    "carries that information, if not its final level. The deep learners' defaults are set "
    "for far longer runs; they are not tuned here.",
    "The Elman network reads SOM winners only, as chapter 3's networks read percepts only: 24 "
    "one-hot inputs and outputs, 2 hidden units, learning rate 0.04 and momentum 0.7 "
    f"(Sect. 3.5.3), {ch6.SCALES['full'].elman_epochs} epochs, trained on two thirds of the "
    f"winner sequences of {ch6.SCALES['full'].record_trials} random trials and validated on "
    f"the rest; each hidden unit's [0, 1] is cut into {ch6.SCALES['full'].intervals} intervals "
    "for the extraction, the count whose minimal automaton has about as many states as the "
    "SOM has units (so the two tables are the same size; chosen from the automaton's size, "
    "before any learning run). The learner's state is the automaton's state after the current "
    "reading, times the location region; a transition the automaton lacks re-synchronises as "
    "if the trial started there (else an extra unknown state).",
    "The uniform grid spans the 1st to 99th percentiles of the SOM's training torques on each "
    "channel, with 4 cells on Mx, 3 on My and 2 on Mz (24, the SOM's units; the outer cells are "
    "open-ended); k-means (scikit-learn, 10 starts) finds 24 centres in the same torques, in "
    "N m, as the SOM does.",
    "DQN and PPO run with Stable-Baselines3's documented defaults (MlpPolicy; a discount of "
    "0.99 where the tables use none; DQN's exploration falls over the first tenth of an "
    "upper bound of the run's steps, the trials times the longest trial's steps). Their inputs are the filtered force (N), torque "
    "(in 0.01 N m) and location (mm, degrees), so that each is of order one; not the clock, "
    "which the tables do not see either. One CPU thread.",
))

# %% [markdown]
# ## The runs
#
# Every run is a task of one Dask graph with the chapter 5 tasks it reads (maps, their data,
# the winner-state learning runs), cached and resumable like chapter 5's.

# %%
tasks = ch6.run_all(mode, workers=2, progress=False)
print(f"{len(tasks)} tasks")

# %% [markdown]
# ## The automata extracted on the robot
#
# Cells: partition cells the network's hidden state visits on the training sequences (the
# NFA's states); then the states of the determinised and of the minimal automaton. The network
# predicts the next winner; its mean squared error (summed over the 24 outputs) is set against
# always predicting each winner's frequency.

# %%
autom = ch6.automaton_table(mode)
replica.book.figures.save(autom, "ch6.1-automata")

# %% [markdown]
# Before any learning: what each state tells about the correct action, on the recorded random
# trials the network was not trained on. The information (bits, and its share of the target's
# entropy) about the octant of the direction to the hole and, for the square, the sign of the
# yaw error, from each feature alone and times the location region (as chapter 5's "Why it
# learns" measures the SOM winner's).

# %%
info = ch6.information_table(mode)
replica.book.figures.save(info, "ch6.1-information")
info.pivot_table(index=["peg", "target", "source"], values="share", aggfunc="mean").round(3)

# %% [markdown]
# ## Learning curves
#
# Success within the timeout per block of trials, the mean over seeds with one standard
# deviation.

# %%
table = ch6.learning_table(mode)
replica.book.figures.save(table, "ch6.2-learning")
fig = plotting.condition_curves(table, f"learning on the same starts (per {sc.block} trials)")
replica.book.figures.save(fig, "ch6.2-learning")
plt.close("all")

# %%
summary = ch6.summary_table(mode, table=table)
replica.book.figures.save(summary, "ch6.3-summary")
for r in summary.itertuples(index=False):
    claims.control(f"beyond the thesis, {r.peg}, {r.condition}: last block within the timeout "
                   "(%)", round(float(r[6]), 1),
                   note=f"mean of {r.seeds} seeds, trials {r.trials - sc.block + 1}-{r.trials}")

# %% [markdown]
# Wall time on the machine that ran each run, with the simulated seconds it covers: a log of
# the machine, not a result, so it is shown here and saved with no table. The physics is the
# same for every condition; what differs is the learner's own cost per step.

# %%
walls = ch6.wall_times(mode).groupby(["peg", "condition"], sort=False)[
    ["trials", "wall_s", "simulated_s"]].sum(min_count=1)
walls["simulated s per wall s"] = walls.simulated_s / walls.wall_s
walls.round(1)

# %% [markdown]
# ## The answers

# %%
Markdown(ch6.answers_markdown(summary, info, mode))
