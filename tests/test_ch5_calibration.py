"""The identification of the cell: its targets, its unknowns' ranges, the measurements of one
setting and the resumable study."""

from __future__ import annotations

import math

import pytest

from replica.book import plotting
from replica.experiments import ch5_calibration as cal


def test_targets_are_the_thesis_measurements_without_learning():
    names = {t.name for t in cal.TARGETS}
    assert {"square random within 20 s", "square random within 210 s",
            "cylinder random within 20 s", "Fx-My correlation in contact"} <= names
    assert not any("learn" in t.name or "learn" in t.source for t in cal.TARGETS)
    by = {t.name: t for t in cal.TARGETS}
    assert (by["square random within 20 s"].value, by["square random within 20 s"].tolerance) \
        == (0.15, 0.05)
    assert by["triangle minus square, random within 20 s"].kind == "above"


def test_misfit_counts_misses_in_tolerances():
    assert cal.misfit({}) == 0.0
    assert cal.misfit({"square random within 20 s": 0.15}) == 0.0
    assert cal.misfit({"square random within 20 s": 0.25}) == pytest.approx(4.0)
    # an "above" target costs nothing above its value and the squared shortfall below it
    assert cal.misfit({"triangle minus square, random within 20 s": 0.1}) == 0.0
    assert cal.misfit({"triangle minus square, random within 20 s": -0.05}) == \
        pytest.approx(1.0)
    assert cal.misfit({"Fx-My correlation in contact": math.nan}) == 100.0


def test_settings_refuse_unknown_or_out_of_range_parameters():
    with pytest.raises(ValueError, match="unknown calibration parameters \\['stiffness'\\]"):
        cal.Setting.of({"stiffness": 1.0})
    with pytest.raises(ValueError, match="friction must be a number in \\[0.15, 0.6\\]"):
        cal.Setting.of({"friction": 0.9})
    with pytest.raises(ValueError, match="grasp_stiffness must be a number"):
        cal.Setting.of({"grasp_stiffness": True})
    with pytest.raises(ValueError, match="stage must be 'short' or 'all'"):
        cal.measure(cal.reference_setting(), "smoke", stage="long")
    with pytest.raises(ValueError, match="mode must be one of \\['check', 'full', 'quick'"):
        cal.measure(cal.reference_setting(), "huge")
    assert cal.SCALES["check"].trials == 300


def test_a_setting_builds_the_cell_it_names():
    s = cal.Setting.of({"grasp_twist_stiffness": 5.0, "rotational_gain": 6.0,
                        "impratio": 10.0, "step_length": 1.5e-3})
    env = s.env("square", 5.0)
    m = env.cell.model
    assert m.joint("grasp_z").stiffness[0] == 5.0 and m.opt.impratio == 10.0
    assert env.control.rotational_gain == 6.0 and env.control.step_length == 1.5e-3
    ref = cal.reference_setting().env("square", 5.0)
    assert m.opt.timestep == ref.cell.model.opt.timestep   # the study's physics: the model's
    assert ref.cell.model.opt.timestep == pytest.approx(1 / 560)
    with pytest.raises(KeyError):
        ref.cell.model.joint("grasp_z")                    # the rigid grasp


def test_measurements_are_deterministic_and_the_study_resumes(tmp_path):
    s = cal.Setting.of({"grasp_twist_stiffness": 20.0})
    a = cal.measure(s, "smoke", "short", workers=1)
    assert a == cal.measure(s, "smoke", "short", workers=1)
    assert all(0.0 <= a[k] <= 1.0 for k in a if "minus" not in a)
    journal = tmp_path / "study.journal"
    cal.study(1, "smoke", journal, workers=1)
    cal.study(1, "smoke", journal, workers=1)
    table = cal.trials_table(journal)
    assert len(table) == 2 and set(table["state"]) <= {"COMPLETE", "PRUNED"}
    done = table[table["state"] == "COMPLETE"]
    assert len(done) >= 1 and done["value"].notna().all()
    assert "user_attrs_square random within 210 s" in table.columns
    with pytest.raises(FileNotFoundError, match="no calibration journal"):
        cal.trials_table(tmp_path / "missing.journal")
    # a point measured again, on the same starts: at the same scale, the same numbers
    n = int(done["number"].iloc[0])
    again = cal.check_point(n, journal, workers=1, mode="smoke")
    kept = {k: done[f"user_attrs_{k}"].iloc[0] for k in again}
    assert again == pytest.approx(kept)
    assert (tmp_path / f"check-{n}.json").exists()
    with pytest.raises(ValueError, match="the study has no point 7"):
        cal.check_point(7, journal, workers=1, mode="smoke")
    # the notebook's summaries of the study
    fit = cal.fit_table(table)
    best = done.sort_values("value").iloc[0]
    assert list(fit["target"]) == [t.name for t in cal.TARGETS]
    assert fit.attrs["point"] == int(best["number"])
    sq = fit.set_index("target").loc["square random within 20 s"]
    assert sq["best point"] == best["user_attrs_square random within 20 s"]
    assert sq["met"] == (abs(sq["best point"] - 0.15) <= 0.05)
    hist = cal.history(table)
    assert list(hist["number"]) == [0, 1]
    assert hist["best so far"].dropna().is_monotonic_decreasing
    fig = plotting.calibration_history(hist, "study")
    assert fig.axes[0].get_yscale() == "log"
    if len(done) == 2:
        imp = cal.importances(journal)
        assert set(imp.index) == {p.name for p in cal.PARAMETERS}
        assert imp.sum() == pytest.approx(1.0)
    else:
        with pytest.raises(ValueError, match="at least 2 complete points"):
            cal.importances(journal)


def test_the_rigid_grasp_measurements_are_written_and_read_back(tmp_path, monkeypatch):
    monkeypatch.setenv("REPLICA_PROJECT_ROOT", str(tmp_path))
    with pytest.raises(FileNotFoundError, match="no rigid-grasp measurements"):
        cal.reference_measurements()
    made = cal.reference_measurements("smoke", workers=1, compute=True)
    assert (tmp_path / cal.REFERENCE_MEASUREMENTS).exists()
    assert cal.reference_measurements() == made
    assert set(made) >= {t.name for t in cal.TARGETS}


def test_information_compares_cells_on_the_same_starts():
    # two cells that are the same setting read the same torques on the same starts, so every
    # accuracy agrees; each row is a classifier over one set of torques against chance
    same = cal.reference_setting()
    t = cal.information({"a": same, "b": same}, pegs=("square",), trials=3)
    assert list(t.columns) == ["cell", "peg", "target", "torques", "n", "chance", "accuracy"]
    assert set(t["torques"]) == set(cal.TORQUE_SETS)
    assert set(t["target"]) <= {"octant", "yaw_sign"} and "octant" in set(t["target"])
    a = t[t["cell"] == "a"].drop(columns="cell").reset_index(drop=True)
    b = t[t["cell"] == "b"].drop(columns="cell").reset_index(drop=True)
    assert a.equals(b)
    assert ((t["chance"] > 0) & (t["chance"] <= 1)).all()
    with pytest.raises(ValueError, match="at least one cell"):
        cal.information({})
    with pytest.raises(ValueError, match="unknown pegs \\['peg'\\]"):
        cal.information({"a": same}, pegs=("peg",))


def test_state_information_reads_only_the_torques_asked_for():
    from replica.experiments.ch5_diagnostics import state_information
    with pytest.raises(ValueError, match="columns must be a non-empty subset"):
        state_information(_FAKE_SAMPLES(), columns=("Fz",))
    with pytest.raises(ValueError, match="columns must be a non-empty subset"):
        state_information(_FAKE_SAMPLES(), columns=())
    # Mz alone carries the yaw sign here; the two torques across the peg are noise
    df = _FAKE_SAMPLES()
    df["Mz"] = (df["yaw_error"] > 0).astype(float)
    acc = {cols: state_information(df, columns=cols).set_index(["target", "source"]).loc[
        ("yaw_sign", "raw torques"), "accuracy"] for cols in (("Mz",), ("Mx", "My"))}
    assert acc[("Mz",)] > 0.95
    assert acc[("Mx", "My")] < 0.8


def _FAKE_SAMPLES():
    import numpy as np
    import pandas as pd
    rng = np.random.default_rng(0)
    n = 200
    return pd.DataFrame({"Mx": rng.normal(size=n), "My": rng.normal(size=n),
                         "Mz": rng.normal(size=n), "Fz": -np.ones(n), "dx": rng.normal(size=n),
                         "dy": rng.normal(size=n), "yaw_error": rng.normal(size=n) * 5,
                         "trial": np.arange(n) // 4, "loc_x": np.zeros(n), "loc_y": np.zeros(n),
                         "loc_yaw": np.zeros(n)})


def _table(rows):
    import pandas as pd
    out = []
    for k, (state, meas) in enumerate(rows):
        out.append({"number": k, "state": state, "value": cal.misfit(meas),
                    **{f"user_attrs_{n}": v for n, v in meas.items()}})
    return pd.DataFrame(out)


def test_tradeoff_names_the_closest_point_per_target_and_what_it_costs_the_others():
    good = {t.name: t.value for t in cal.TARGETS}
    good["triangle minus square, random within 20 s"] = 0.05
    good["cylinder random within 60 s"] = 0.85
    # point 0 meets every target but the long cylinder rate; point 1 meets that one only
    a = {**good, "cylinder random within 60 s": 0.60}
    b = {n: (v + 0.5 if "correlation" not in n else 0.0) for n, v in good.items()}
    b["cylinder random within 60 s"] = 0.9
    t = cal.tradeoff(_table([("COMPLETE", a), ("COMPLETE", b), ("PRUNED", good)]))
    row = t.set_index("target")
    assert row.loc["cylinder random within 60 s", "closest point"] == 1
    assert row.loc["cylinder random within 60 s", "miss (tolerances)"] == 0.0
    assert row.loc["cylinder random within 60 s", "points meeting it"] == 1
    assert row.loc["square random within 20 s", "closest point"] == 0
    assert row.loc["square random within 20 s", "others met there"] == 5
    # a miss is counted beyond the tolerance: 0.60 misses "above 0.80" by 2 tolerances
    only_a = cal.tradeoff(_table([("COMPLETE", a)])).set_index("target")
    assert only_a.loc["cylinder random within 60 s", "miss (tolerances)"] == pytest.approx(2.0)
    # equal rates are not "above": the triangle is not easier than the square at 0.0
    tie = cal.tradeoff(_table([("COMPLETE", {**a, "triangle minus square, random within "
                                                   "20 s": 0.14 - 0.14})])).set_index("target")
    assert tie.loc["triangle minus square, random within 20 s", "points meeting it"] == 0
    assert tie.loc["triangle minus square, random within 20 s", "miss (tolerances)"] > 0
    with pytest.raises(ValueError, match="no complete point"):
        cal.tradeoff(_table([("PRUNED", a)]))


def test_the_identified_table_sets_each_target_beside_the_cells():
    meas = {t.name: t.value for t in cal.TARGETS}
    meas["cylinder random within 60 s"] = 0.6
    record = {"point": 7, "study": {"measurements": meas}, "check": {"measurements": meas}}
    t = cal.identified_table(record, reference={n: 0.0 for n in meas}).set_index("target")
    assert list(t.columns) == ["thesis", "tolerance", "kind", "point 7 (study)",
                               "identified cell", "met", "rigid grasp"]
    assert not t.loc["cylinder random within 60 s", "met"]
    assert t.loc["square random within 20 s", "met"]
    # an "above" target at exactly its value is not met
    assert not t.loc["triangle minus square, random within 20 s", "met"]


def test_the_information_pivot_puts_the_cells_side_by_side():
    import pandas as pd
    rows = [{"cell": c, "peg": "square", "target": "octant", "torques": k, "n": 10,
             "chance": 0.2, "accuracy": a}
            for c, a in (("rigid grasp", 0.5), ("identified", 0.7)) for k in cal.TORQUE_SETS]
    wide = cal.information_pivot(pd.DataFrame(rows))
    assert list(wide.columns) == ["peg", "target", "torques", "chance", "rigid grasp",
                                  "identified"]
    assert len(wide) == len(cal.TORQUE_SETS)
    assert (wide["identified"] == 0.7).all() and (wide["chance"] == 0.2).all()


def test_checked_points_rank_the_remeasured_points_by_the_studys_objective(tmp_path):
    import json
    good = {t.name: t.value for t in cal.TARGETS}
    worse = {**good, "square random within 20 s": 0.30}
    journal = tmp_path / "study.journal"
    (tmp_path / "check-3.json").write_text(json.dumps({"point": 3, "measurements": worse}))
    (tmp_path / "check-5-rounded.json").write_text(json.dumps(
        {"point": 5, "defaults": {}, "check": {"measurements": good}}))
    t = cal.checked_points(journal)
    assert list(t["point"]) == [5, 3] and list(t["values"]) == ["rounded", "exact"]
    assert t["misfit"].iloc[1] == pytest.approx(cal.misfit(worse))
    with pytest.raises(FileNotFoundError, match="no checked point"):
        cal.checked_points(tmp_path / "empty" / "study.journal")


def test_the_information_of_the_checked_points_names_each_cell(tmp_path, monkeypatch):
    import json

    import pandas as pd
    good = {t.name: t.value for t in cal.TARGETS}
    for n in (3, 5):
        (tmp_path / f"check-{n}.json").write_text(json.dumps({"point": n, "measurements": good}))
    (tmp_path / "identified.json").write_text(json.dumps({"point": 5}))
    seen = {}

    def fake_information(settings, pegs, trials):
        seen.update(settings=settings, pegs=pegs, trials=trials)
        return pd.DataFrame({"cell": list(settings)})

    monkeypatch.setattr(cal, "information", fake_information)
    monkeypatch.setattr(cal, "point_setting", lambda n, journal=None: ("point", n))
    t = cal.information_of_checked(tmp_path / "study.journal", trials=7)
    assert list(seen["settings"]) == ["rigid grasp", "identified (point 5)", "point 3"]
    assert seen["settings"]["point 3"] == ("point", 3)
    assert seen["pegs"] == cal.PEGS and seen["trials"] == 7
    assert list(pd.read_csv(tmp_path / "information-5.csv")["cell"]) == list(t["cell"])
