# %% [markdown]
# # Chapter 5 — A perception-based learning architecture on a (simulated) Zebra ZERO
#
# The thesis ran chapter 5 on a real Zebra ZERO arm with a wrist force/torque sensor, inserting
# wooden pegs into chamferless holes of a resin platform. The replica runs it on a MuJoCo model
# of that cell, `replica.zebra`: the arm (Appendix A), the sensor sampled at 140 Hz through a
# 10-bit converter, the 4 Hz Butterworth filter and the weight compensation (Sect. 5.2.3),
# Cartesian control through the Jacobian, the guarded and compliant motions and the
# sense-act-pause cycle of Sect. 5.3. The model's sources and estimates are listed in
# `src/replica/zebra/assets/README.md`.
#
# This first part regenerates what belongs to the cell itself: the force and torque signals of
# a typical insertion and their correlations (Fig. 5.5), the raw and filtered force with their
# spectra (Figs. 5.6-5.7), the filter's coefficients (Eq. 5.1), and pictures of the simulated
# cell in place of the thesis's photographs (Figs. 5.12, 5.13, 5.18, 5.21, 5.27, A.1).

# %% tags=["parameters"]
mode: str = "quick"
seed: int = 0

# %%
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import replica.figures
from replica import claims, plotting
from replica.experiments import ch5, ch5_cell
from replica.zebra import KGF, ControlParams, Scene, render

run = replica.figures.begin("ch05_architecture", mode=mode, seed=seed,
                            params={"cell": ch5_cell.scale(mode).__dict__})
thesis = claims.thesis_claims().set_index("id")
control = ControlParams()
print(f"mode={mode} seed={seed} -> {run.out}")

# %%
for text in [
    "The Zebra ZERO's dimensions, masses and joint limits are not published in the thesis; "
    "link lengths come from a hobbyist's model of the arm and the rest are estimates "
    "(src/replica/zebra/assets/README.md lists each value and its source).",
    "Physics: MuJoCo 4.0.1, 1.79 ms step (4 per 140 Hz cycle), implicitfast, elliptic cones, "
    "the legacy collision pipeline; peg-platform contacts with solref 5 ms, margin 0, "
    "friction 0.35 (wood on resin, an estimate).",
    "The gripper holds the peg with a rotational compliance of 50 N m/rad about the two axes "
    "across it (an estimate); the arm's joint servos stand for the motor control board.",
    "Sensor noise: white, 0.6 LSB before the 10-bit converter (Fig. 5.6's spectrum is not "
    "printed); the torque resolution is assumed to be 15 g at 1 cm.",
    "Compliant motion: one step is 1 mm (or 1 degree) in 70 cycles; the normal force loop "
    "(1 mm/s per N) runs on the unfiltered sample of each cycle; guarded moves at 5 mm/s. The "
    "thesis gives the thresholds, set point and cycle counts, not these.",
    "Damping control (Fig. 5.11) with low tangential gains: 0.4 mm/s per N along the surface "
    "and 0.6 rad/s per N m about the hole axis, the largest that keep sliding friction from "
    "holding a step back by more than about a tenth; they act during the motions, pauses and "
    "sensing, not during guarded moves. The thesis says only 'low values'.",
    "The pegs' bottom edges are broken by a 0.5 mm, 45-degree chamfer (an estimate: wooden "
    "pegs have no sharp edges); the holes are chamferless, as in the thesis.",
    "Torques are about the sensor's origin, 114 mm above the peg tip, in tool axes (z along "
    "the peg, away from the flange), so pressing down reads Fz < 0 as in the thesis.",
]:
    claims.assume(text)

WHY = {
    "c5.2-butter-a": "scipy's design (bilinear with prewarping) gives a1 = -1.74725, which "
                     "rounds to -1.7473; the printed -1.7474 is 1.5e-4 away while b0-b2 and "
                     "a2 agree to 4 decimals. The bilinear transform without prewarping gives "
                     "-1.7479, further off; the printed digit is most likely a rounding slip.",
}

# %% [markdown]
# ## Eq. 5.1: the second-order Butterworth filter at 4 Hz

# %%
eq = ch5_cell.eq_5_1_table()
replica.figures.save(eq, "eq5.1")
claims.record("c5.2-butter-b", " ".join(f"{v:.4f}" for v in eq[eq.coefficient.str[0] == "b"]
                                        .designed), note="scipy.signal.butter(2, 4, fs=140), "
              "rounded to 4 decimals", why=WHY)
claims.record("c5.2-butter-a", " ".join(f"{v:.4f}".rstrip("0").rstrip(".") if k == 0 else
                                        f"{v:.4f}" for k, v in
                                        enumerate(eq[eq.coefficient.str[0] == "a"].designed)),
              note="scipy.signal.butter(2, 4, fs=140), rounded to 4 decimals", why=WHY)
eq

# %% [markdown]
# ## Fig. 5.5: force and torque signals of a typical insertion
#
# The peg starts 2.1 mm off the hole; a guarded move brings it onto the surface, and a policy
# that knows the true offset steps towards the hole until the peg falls in. The filtered,
# weight-compensated signals are drawn; the shaded spans are the compliant motions.

# %%
trace, info = ch5_cell.typical_insertion(seed=seed)
corr = ch5_cell.contact_correlations(trace)
print(info)
fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
for ch in ("Fx", "Fy", "Fz"):
    axes[0].plot(trace.time, trace[ch] / KGF, label=ch, lw=1)
for ch in ("Mx", "My", "Mz"):
    axes[1].plot(trace.time, trace[ch] / KGF * 100, label=ch, lw=1)
act = (trace.phase == "act").to_numpy()
edges = np.flatnonzero(np.diff(np.r_[0, act.astype(int), 0]))
for a in axes:
    for s, e in zip(edges[::2], edges[1::2]):
        a.axvspan(trace.time.iloc[s], trace.time.iloc[e - 1], color="0.9", lw=0)
    a.legend(loc="lower left", ncol=3, fontsize=8)
axes[0].set_ylabel("force (kgf)")
axes[1].set_ylabel("torque (kgf cm)")
axes[1].set_xlabel("time (s)")
axes[0].set_title(f"corr(Fx, My) = {corr['Fx-My']:.2f}, corr(Fy, Mx) = {corr['Fy-Mx']:.2f} "
                  f"({corr['samples']} contact samples)")
replica.figures.save(fig, "fig5.5")
claims.record("c5.2-corr-fx-my", round(corr["Fx-My"], 3),
              note=f"filtered signals of the typical insertion, {corr['samples']} samples in "
              "contact", why=WHY)
claims.record("c5.2-corr-fy-mx", round(corr["Fy-Mx"], 3),
              note=f"filtered signals of the typical insertion, {corr['samples']} samples in "
              "contact", why=WHY)

# %% [markdown]
# The correlation has a plain cause in the model: the contact forces act at the peg tip, 114 mm
# below the sensor, so a tangential force F gives a torque of 0.114 F about the sensor
# (My = +0.114 Fx and Mx = -0.114 Fy in tool axes); what the rim adds is smaller. The survey
# below repeats the measurement over random-policy trials from random starts, for each peg.

# %%
survey = ch5_cell.correlation_survey(mode, seed)
replica.figures.save(survey, "ch5.2-correlations")
survey.groupby("peg")[["Fx-My", "Fy-Mx", "Fz-Mx", "Fz-My"]].agg(["mean", "min", "max"]).round(3)

# %% [markdown]
# ## Figs. 5.6-5.7: raw and filtered force, and their power spectral densities
#
# The normal force Fz of the same insertion during the exploration phase, before and after the
# filter (Welch estimates, 140 Hz sampling).

# %%
psd = ch5_cell.spectra(trace, "Fz")
sel = trace.phase.isin(["act", "pause", "sense", "sense*"]).to_numpy()
for fid, col, label in (("fig5.6", "raw_Fz", "raw"), ("fig5.7", "Fz", "filtered")):
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(9, 3.2))
    a0.plot(trace.time[sel], trace[col][sel] / KGF, lw=0.8)
    a0.set_xlabel("time (s)")
    a0.set_ylabel(f"{label} Fz (kgf)")
    a1.semilogy(psd.freq, psd["raw" if label == "raw" else "filtered"], lw=1)
    a1.axvline(4.0, color="0.6", ls=":", lw=1)
    a1.set_xlabel("frequency (Hz)")
    a1.set_ylabel("PSD (N$^2$/Hz)")
    fig.tight_layout()
    replica.figures.save(fig, fid)
band = psd.freq > 20
print(f"above 20 Hz the filter removes {10 * np.log10(psd.raw[band].sum() / psd.filtered[band].sum()):.1f} dB")

# %% [markdown]
# The thesis did not compare the Butterworth filter with other filters ("this does not seem
# critical for the task"). Beyond the thesis, a constant-velocity Kalman filter (filterpy) on the
# same raw signal, with the sensor's noise variance as its measurement variance: each linear
# filter is judged on the sensor noise it lets through and on its delay behind the true load.

# %%
filtered, filters = ch5_cell.filter_comparison(trace, "Fz")
replica.figures.save(filters, "ch5.2-filters")
fig, ax = plt.subplots(figsize=(8, 3))
view = filtered[(filtered.time > 0.8) & (filtered.time < 3.3)]
for col, style in (("raw", dict(color="0.75", lw=0.8)), ("true", dict(color="k", lw=0.8)),
                   ("butterworth", dict(lw=1.4)), ("kalman", dict(lw=1.4, ls="--"))):
    ax.plot(view.time, view[col] / KGF, label=col, **style)
ax.set_xlabel("time (s)")
ax.set_ylabel("Fz (kgf)")
ax.legend(ncol=4, fontsize=8)
replica.figures.save(fig, "ch5.2-filters")
filters.round(4)

# %% [markdown]
# ## How far off the hole the peg is still caught
#
# With a sharp-edged peg held by a stiff position controller, the simulated peg enters only
# within the nominal clearance of the hole's axis (0.075 mm for the cylinder; the tests measure
# it), and a random walk of 1 mm steps seldom comes that close: 3-10% of random 20 s trials
# succeed, against the 38% of the thesis's early, nearly random trials. The real cell caught the
# peg from further off. Two mechanisms of the real robot are in the model, each an estimate:
# the pegs' broken edges, and the low but not zero tangential gains of the damping controller
# (Fig. 5.11; the thesis's Appendix A.5 also notes that the arm's drive trains flex). On the
# broken edge the held normal force pushes the peg sideways, the damping control yields, and
# the peg slides in from up to the clearance plus the edge break (0.575 mm for the cylinder).
# Beyond the thesis, the random policy's success over a grid of the two estimates shows how
# much the results below hang on them; the model's values are the largest gain that keeps the
# control a position control (see the assumptions) and a usual edge break.

# %%
capture = ch5_cell.capture_sensitivity(mode, seed)
replica.figures.save(capture, "ch5.3-capture")
fig = plotting.capture_sensitivity(capture, thesis_pct=38,
                                   chosen=(Scene().edge_break, control.tangential_gain),
                                   title="cylinder: random insertions within 20 s")
replica.figures.save(fig, "ch5.3-capture")
plt.close(fig)
capture.round(1)

# %% [markdown]
# ## The simulated cell (Figs. 5.12, 5.13, 5.18, 5.21, 5.27, A.1)

# %%
ok, backend = render.available()
print(f"offscreen rendering: {'works' if ok else 'unavailable'} ({backend})")
if ok:
    titles = {"fig5.12": "The Zebra ZERO grasping a peg over the platform",
              "fig5.13": "The gripper grasping the cylinder",
              "fig5.18": "The hole turned 90 degrees (the gripper turns with the nominal goal)",
              "fig5.21": "The gripper grasping the square peg",
              "fig5.27": "The gripper grasping the triangle peg"}
    for fid, img in ch5_cell.render_views(mode).items():
        fig, ax = plt.subplots(figsize=(6, 4.5))
        ax.imshow(img)
        ax.set_axis_off()
        ax.set_title(titles[fid], fontsize=10)
        replica.figures.save(fig, fid)
        plt.close(fig)
else:
    print("The pictures were not made: no OpenGL context for offscreen rendering here.")

# %% [markdown]
# Fig. A.1 is a drawing: the model's kinematic chain at the task pose, its six joint axes (J1
# normal to the base, J2 and J3 parallel, J4-J6 meeting at the wrist centre) and the tool point
# at the peg tip, computed by the replica's own forward kinematics.

# %%
kin = ch5_cell.kinematic_frames()
fig = plt.figure(figsize=(6, 5))
ax = fig.add_subplot(projection="3d")
pts = np.vstack([[0, 0, 0], kin["origins"], kin["tool"]])
ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "-o", color="0.3", ms=3, lw=2)
for k, (o, a) in enumerate(zip(kin["origins"], kin["axes"])):
    ax.quiver(*o, *(0.07 * a), color=f"C{k}", lw=2, arrow_length_ratio=0.25)
    ax.text(*(o + 0.08 * a), f"J{k + 1}", color=f"C{k}")
ax.text(*kin["tool"], "  tool (peg tip)", fontsize=8)
ax.text(*kin["wrist_centre"], "  wrist centre", fontsize=8)
ax.set_xlabel("x (m)")
ax.set_ylabel("y (m)")
ax.set_zlabel("z (m)")
ax.set_box_aspect((1, 0.6, 1))
ax.view_init(elev=15, azim=-70)
replica.figures.save(fig, "figA.1")

# %% [markdown]
# ## Sect. 5.3: learning to insert
#
# The architecture of Fig. 5.3 (`replica.agent`): the winner of a 6x4 hexagonal bubble SOM
# over the three filtered torques, times the location region (9 regions cut at -2 and +2 mm,
# times 3 angle segments for the square and the triangle), indexes a table of Q-values
# learnt by Eq. 3.13 with an action penalty, actions chosen by Boltzmann exploration from a
# temperature of 75. Each experiment is a function of `replica.experiments.ch5`; they run
# first, all together, on two worker processes, and are cached under `build/cache/ch5/`.

# %%
sc5 = ch5.scale(mode)
for text in [
    "Chapter 5 gives Tmax = 75 and no other schedule parameter: alpha0 = 0.5, tau = 300, "
    "Tmin = 0.5 and beta = 0.992 per trial are chapter 3's (Sect. 3.5.3).",
    "The SOM's vectors are the filtered (Mx, My, Mz) of every cycle of each sensing phase of "
    "random trials (20 s timeout), while the peg presses on the surface.",
    "Insertion time counts from the guarded move at the nominal goal to the end of the trial.",
    "The cylinder's motions and location are in the robot base frame; with the hole turned 90 "
    "degrees only the force sensor turns with the gripper, so the torques arrive turned "
    "against the frame the policy learnt in. The square and triangle use the hole frame.",
    "The other hole location is (0.30, 0.18) m, against (0.36, 0) m for training.",
    "Learning off (Figs. 5.20, 5.26, 5.32) keeps the Boltzmann choice at the learnt "
    "temperature (Tmin).",
    f"Trial counts in this mode: cylinder {sc5.cyl_trials}, square {sc5.sq_trials}, triangle "
    f"{sc5.tri_trials}, triangle with the square's SOM {sc5.trisq_trials}; evaluations "
    f"{sc5.long_trials} per controller up to {sc5.long_timeout:.0f} s and "
    f"{sc5.cyl_long_trials} up to {sc5.cyl_long_timeout:.0f} s for the cylinder; transfer "
    f"tests {sc5.cyl_transfer_trials}, retraining {sc5.cyl_retrain_trials}.",
]:
    claims.assume(text)

tasks = ch5.run_all(mode, seed, workers=2, progress=False)
replica.figures.save(tasks, "ch5.3-tasks")
print(f"{len(tasks)} tasks, {tasks.finished_s.max() / 60:.1f} min of wall time")

# %% [markdown]
# ### The feature maps (Figs. 5.14/5.15, 5.22/5.23, 5.28/5.29)

# %%
for peg, (f_map, f_vor) in {"cylinder": ("fig5.14", "fig5.15"),
                            "square": ("fig5.22", "fig5.23"),
                            "triangle": ("fig5.28", "fig5.29")}.items():
    m = ch5.som_maps(peg, mode, seed)
    replica.figures.save(plotting.som_in_torque_space(m, f"{peg}: 6x4 SOM over the filtered "
                                                         "torques"), f_map)
    replica.figures.save(plotting.voronoi_slice(m, f"{peg}: Voronoi cells on (Mx, My)"), f_vor)
    plt.close("all")
    print(f"{peg}: {len(ch5.som_data(peg, mode, seed))} vectors, units with no hits: "
          f"{int((m.hits == 0).sum())}")

# %% [markdown]
# ### The cylinder (Figs. 5.16-5.20)

# %%
values = ch5.claims(mode, seed)
replica.figures.save(plotting.insertion_times(ch5.figure_5_16(mode, seed), sc5.cyl_timeout,
                                              title="cylinder: insertion time per trial"),
                     "fig5.16")
n = sc5.cyl_trials
replica.figures.save(plotting.success_blocks(
    ch5.figure_5_17(mode, seed), [(1, min(500, n), 38), (max(1, n - 499), n, 93)],
    title="cylinder: successful insertions per 100 trials"), "fig5.17")
transfer = ch5.figure_5_19(mode, seed)
fig = plotting.success_blocks(transfer.retrain_blocks, [(1, len(transfer.retrain_log), 70)],
                              title=f"hole turned 90 degrees: before retraining "
                                    f"{transfer.rotated_before:.0f}% (thesis 44%)")
replica.figures.save(fig, "fig5.19")
replica.figures.save(plotting.success_vs_time(ch5.figure_5_20(mode, seed),
                                              "cylinder: random vs learnt"), "fig5.20")
plt.close("all")
pd.Series({k: v for k, v in values.items() if k.startswith("c5.3-cyl")})

# %% [markdown]
# ### The square peg (Figs. 5.24-5.26) and the triangle (Figs. 5.30-5.35)

# %%
for peg, fid_t, fid_s, fid_v, f_t, f_s, f_v, marks in [
        ("square", "fig5.24", "fig5.25", "fig5.26", ch5.figure_5_24, ch5.figure_5_25,
         ch5.figure_5_26, [(20, 0.15, "thesis random 20 s"), (210, 0.45, "thesis random"),
                           (210, 0.90, "thesis learnt")]),
        ("triangle", "fig5.30", "fig5.31", "fig5.32", ch5.figure_5_30, ch5.figure_5_31,
         ch5.figure_5_32, [])]:
    n = sc5.sq_trials if peg == "square" else sc5.tri_trials
    replica.figures.save(plotting.insertion_times(f_t(mode, seed), sc5.poly_timeout,
                                                  title=f"{peg}: insertion time per trial"),
                         fid_t)
    thesis_blocks = [(max(1, n - 499), n, 80 if peg == "square" else 60)]
    replica.figures.save(plotting.success_blocks(f_s(mode, seed), thesis_blocks,
                                                 title=f"{peg}: successes within "
                                                       f"{sc5.poly_timeout:.0f} s per 100 "
                                                       "trials"), fid_s)
    replica.figures.save(plotting.success_vs_time(f_v(mode, seed), f"{peg}: random vs learnt",
                                                  marks), fid_v)
    plt.close("all")
replica.figures.save(plotting.insertion_times(ch5.figure_5_33(mode, seed), sc5.poly_timeout,
                                              title="triangle with the square's SOM"),
                     "fig5.33")
fig = plotting.success_blocks(ch5.figure_5_34(mode, seed), label="square's SOM",
                              title="triangle: successes per 100 trials, by SOM")
plotting.success_blocks(ch5.figure_5_31(mode, seed), label="triangle's SOM", ax=fig.axes[0])
replica.figures.save(fig, "fig5.34")
replica.figures.save(plotting.success_vs_time(ch5.figure_5_35(mode, seed),
                                              "triangle: random and learnt with each SOM"),
                     "fig5.35")
plt.close("all")

# %% [markdown]
# ### Beyond the thesis: the learnt cylinder policy as a map, and the trial logs

# %%
pm = ch5.policy_map("cylinder", mode, seed)
replica.figures.save(plotting.policy_map(pm, "cylinder: best action per (unit, region)"),
                     "ch5.3-policy-cylinder")
replica.figures.save(pm, "ch5.3-policy-cylinder")
logs = ch5.trial_logs(mode, seed)
replica.figures.save(pd.concat(logs.values(), ignore_index=True), "ch5.3-trials")
plt.close("all")
print(f"visited states: {(pm.visits > 0).sum()} of {len(pm)}")

# %% [markdown]
# ### The claims
#
# The broken edge and the damping control (see "How far off the hole the peg is still
# caught") make the simulated peg enter from up to about the clearance plus the edge break,
# and random trials succeed about as often as the thesis's early trials did. What the learner
# makes of it is in the table below: the success of each learning run at its start and its
# end, beside the random controller's (learning off) within the same time.

# %%
rows = []
for name, peg_random, rated in (("cylinder", "cyl_random_long", sc5.cyl_timeout),
                                ("square", "sq_random_long", sc5.poly_timeout),
                                ("triangle", "tri_random_long", sc5.poly_timeout),
                                ("triangle_square_som", "tri_random_long", sc5.poly_timeout)):
    log = logs[f"learn_{name}"]
    rows.append({"run": name, "rated within (s)": rated,
                 "random (%)": ch5.success_rate(logs[f"eval_{peg_random}"], within=rated),
                 "learning, first 500 (%)": ch5.success_rate(log, within=rated, first=500),
                 "learning, last 500 (%)": ch5.success_rate(log, within=rated, last=500)})
comparison = pd.DataFrame(rows)
replica.figures.save(comparison, "ch5.3-learning-vs-random")
comparison.round(1)

# %% [markdown]
# Learning works for the cylinder and not for the square and the triangle. The cylinder's
# learner rises well above the random controller, though not to the thesis's 93% within its
# 4,000 trials. The square's and the triangle's runs end where they started, at the random
# rate, while the temperature has fallen to Tmin within the first 700 trials, so their late
# trials follow the learnt values. The replica does not establish why; a candidate, not tested
# here: besides the position, the rotation error (up to 8.5 degrees) must be undone, and the
# model catches a turned peg only within about 1-2 degrees (a test turns the square in from 1
# degree); the location's angle segment counts rotation from an unknown start, and the
# learnt values find no way into that narrow window within 30 s. A real peg in a real gripper
# tilts over the hole's edge and shows more in its torques than the stiff grasp of the model
# (50 N m/rad) allows. So the claims on random trials and on the cylinder can be set beside
# the thesis, and those on learning the square and the triangle deviate.

# %%
poly = ("learning does not improve on the random controller for the square and the triangle "
        "in the simulation; the cause is not established (see the text above the claims)")
cyl = ("the simulated cylinder learns more slowly than the real one and ends below it (see the "
       "learning table above); the cell's capture (broken edge, damping control) is an "
       "estimate")
random_like = ("the random-like phase: here the simulated cell's capture (broken edge and "
               "damping control, both estimates) sets the rate")
WHY5 = {k: (cyl if k.startswith("c5.3-cyl") else poly) for k in values
        if k.startswith("c5.3") and not k.endswith(("states", "qtable"))}
WHY5.update({k: random_like for k in ("c5.3-cyl-success-first500", "c5.3-sq-random-20s",
                                      "c5.3-sq-random-210s")})
f520 = ch5.figure_5_20(mode, seed)
r_end = 100 * f520[f520.controller == "random"].probability.iloc[-1]
WHY5["c5.3-order-cyl-learned-faster"] = (
    f"the learnt curve lies above the random one, but the random one reaches {r_end:.0f}% by "
    f"{sc5.cyl_long_timeout:.0f} s (this mode's cut of the thesis's longer timeout), short of "
    "the 80% that 'nearly all' is checked against")
rotated = ("only the force sensor turns with the gripper, so the torques arrive turned against "
           "the base frame in which the policy learnt its moves; it does worse than the random "
           "controller before retraining, and 500 trials do not relearn it")
WHY5["c5.3-cyl-rotated-before"] = rotated
WHY5["c5.3-cyl-rotated-500"] = rotated
WHY5.pop("c5.3-cyl-other-location")
WHY5["c5.3-order-tri-random-easier"] = ("compares random with random and learnt with learnt "
                                        "controllers; for these pegs the learnt ones are no "
                                        "better than random here")
WHY5["c5.3-order-transfer"] = ("both triangle runs stay at the random rate, so the "
                               "comparison is between two nearly random controllers")
notes = {"c5.3-cyl-states": "24 units x 9 regions", "c5.3-sq-states": "24 units x 27 regions",
         "c5.3-sq-qtable": "648 states x 10 actions"}
for cid, value in values.items():
    v = value if isinstance(value, bool) else (int(value) if float(value).is_integer()
                                               and cid.endswith(("states", "qtable"))
                                               else round(float(value), 1))
    claims.record(cid, v, note=notes.get(cid, f"{mode} mode"), why=WHY5)
ledger = claims.build_ledger(run.out)
ledger[ledger.id.str.startswith("c5.")][["id", "thesis", "replica", "tolerance", "verdict"]]
