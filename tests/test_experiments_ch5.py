"""Smoke runs of the chapter 5 experiments (replica.experiments.ch5)."""

import numpy as np
import pandas as pd
import pytest

from replica.agent import QLearner
from replica.experiments import ch5


@pytest.fixture(scope="module")
def smoke_cache(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("REPLICA_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
    table = ch5.run_all("smoke", seed=0, workers=2, progress=False)
    yield table
    mp.undo()


def test_run_all_computes_every_task(smoke_cache):
    keys = {"/".join(map(str, k)) for k in ch5.tasks("smoke", 0)}
    assert set(smoke_cache.task) == keys
    # a second call finds everything in the cache
    again = ch5.run_all("smoke", seed=0, workers=1, progress=False)
    assert set(again.task) == keys


def test_figure_functions_in_smoke_mode(smoke_cache):
    sc = ch5.scale("smoke")
    m = ch5.figure_5_15("smoke")
    assert m.codebook.shape == (24, 3) and m.voronoi.shape == (len(m.my), len(m.mx))
    assert m.hits.sum() == sc.som_vectors
    assert len(ch5.figure_5_16("smoke")) == sc.cyl_trials
    assert ch5.figure_5_17("smoke").success.between(0, 100).all()
    tr = ch5.figure_5_19("smoke")
    assert len(tr.retrain_log) == sc.cyl_retrain_trials
    for f in (ch5.figure_5_20, ch5.figure_5_26, ch5.figure_5_32, ch5.figure_5_35):
        cum = f("smoke")
        assert {"controller", "time", "probability"} <= set(cum.columns)
        assert (cum.groupby("controller").probability.diff().dropna() >= 0).all()
    for f in (ch5.figure_5_24, ch5.figure_5_30, ch5.figure_5_33):
        assert (f("smoke").time <= sc.poly_timeout + 1e-9).all()
    for f in (ch5.figure_5_25, ch5.figure_5_31, ch5.figure_5_34):
        assert len(f("smoke")) >= 1
    pm = ch5.policy_map("square", "smoke")
    assert len(pm) == 648 and pm.best_action.between(0, 9).all()
    logs = ch5.trial_logs("smoke")
    assert all(isinstance(v, pd.DataFrame) and len(v) for v in logs.values())
    c = ch5.claims("smoke")
    assert c["c5.3-cyl-states"] == 216 and c["c5.3-sq-states"] == 648
    assert c["c5.3-sq-qtable"] == 6480
    assert all(isinstance(v, bool) or np.isfinite(v) for v in c.values())


def test_same_seed_same_log(smoke_cache, tmp_path, monkeypatch):
    first = ch5.learning_run("cylinder", "smoke", 0, progress=False).log
    monkeypatch.setenv("REPLICA_CACHE_DIR", str(tmp_path))
    again = ch5.learning_run("cylinder", "smoke", 0, progress=False).log
    pd.testing.assert_frame_equal(first, again)


def test_analysis_helpers():
    log = pd.DataFrame({"time": [5.0, 20.0, 3.0, 20.0], "success": [True, False, True, False]})
    t = ch5.insertion_time(log, rated=30.0, window=2)
    assert t.time.tolist() == [5.0, 30.0, 3.0, 30.0]
    assert t.smoothed.tolist() == [5.0, 17.5, 16.5, 16.5]
    assert ch5.success_per_block(log, block=2).success.tolist() == [50.0, 50.0]
    assert ch5.success_per_block(log, block=2, within=4.0).success.tolist() == [0.0, 50.0]
    cum = ch5.success_vs_time({"a": log}, 10.0, n_points=11)
    assert cum.probability.iloc[-1] == 0.5 and cum.probability.iloc[3] == 0.25


def test_retraining_restarts_the_temperature():
    q = QLearner(2, 2)
    k = ch5.retrain_start_trial(q, 5.0)
    assert q.temperature(k) <= 5.0 < q.temperature(k - 1)
    assert ch5.retrain_start_trial(q, 75.0) == 0
    with pytest.raises(ValueError, match="temperature"):
        ch5.retrain_start_trial(q, 0.4)


def test_above_chance_uses_the_binomial_error():
    log = pd.DataFrame({"time": [1.0] * 100, "success": [True] * 30 + [False] * 70})
    # 30% against a 15% chance: 2 standard errors are 2 * sqrt(0.15 * 0.85 / 100) = 7.1 points
    assert ch5.above_chance(log, 15.0)
    assert not ch5.above_chance(log, 25.0)
    with pytest.raises(ValueError, match="empty"):
        ch5.above_chance(log.iloc[:0], 10.0)


def test_seeds_and_undecided_orders_in_smoke_mode(smoke_cache):
    sc = ch5.scale("smoke")
    assert sc.n_seeds == 2
    keys = set(ch5.tasks("smoke", 0))
    assert ("seed", 1, "learn", "square") in keys
    assert ("seed", 1, "som", "triangle") in keys
    assert not any(k[0] == "seed" and k[2] == "retrain" for k in keys)
    curves = ch5.learning_seeds("square", "smoke", block=1)
    assert set(curves.seed) == {"0", "1", "mean", "std"}
    per = curves[curves.seed.isin(["0", "1"])].pivot(index="first_trial", columns="seed",
                                                     values="success")
    mean = curves[curves.seed == "mean"].set_index("first_trial").success
    assert np.allclose(per.mean(axis=1), mean)
    ev = ch5.seed_evaluations("smoke")
    assert set(ev.seed) == {0, 1} and len(ev) == 2 * len(ch5.SEED_EVALS)
    undecided = ch5.inconclusive_orders("smoke")
    assert set(undecided) <= {"c5.3-order-tri-random-easier", "c5.3-order-transfer"}
    assert all(isinstance(v, str) and "random" in v for v in undecided.values())


def test_bad_names_fail_clearly():
    with pytest.raises(ValueError, match="mode"):
        ch5.scale("huge")
    with pytest.raises(ValueError, match="unknown learning run"):
        ch5.learning_run("hexagon", "smoke")
    with pytest.raises(ValueError, match="unknown peg"):
        ch5.som_data("hexagon", "smoke")
    with pytest.raises(ValueError, match="workers"):
        ch5.run_all("smoke", workers=0)
