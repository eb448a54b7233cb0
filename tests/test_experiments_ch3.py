"""The chapter 3 experiment functions: layout of their results and the qualitative claims."""

import numpy as np
import pandas as pd
import pytest

from replica import datasets
from replica.book import claims
from replica.experiments import ch3

from .conftest import PROJECT


@pytest.fixture(scope="module")
def thesis():
    return claims.thesis_claims(PROJECT / "data" / "thesis_claims.csv").set_index("id")


def _runs(values):
    """A fake Table 3.1 run table: values[(problem, d, method)] = list of errors."""
    rows = [{"problem": p, "d": d, "seed": k, "method": m, "error": e, "units": 0}
            for (p, d, m), errs in values.items() for k, e in enumerate(errs)]
    return pd.DataFrame(rows)


def _thesis_like(one, m1, m2, hard_m2=27.0):
    v = {}
    for d, a, b, c in zip((2, 4, 6), one, m1, m2):
        v[("easy", d, "One SOM")] = [a, a]
        v[("easy", d, "MSOM(1)")] = [b, b]
        v[("easy", d, "MSOM(2)")] = [c, c]
    v[("hard", 2, "MSOM(2)")] = [hard_m2]
    return _runs(v)


def test_order_claims_hold_on_the_thesis_numbers(thesis):
    runs = _thesis_like((17.9, 18.0, 18.3), (21.7, 19.3, 16.4), (18.4, 16.3, 15.9), 26.0)
    out = ch3.table_3_1_order_claims(runs, thesis)
    assert {k: v[0] for k, v in out.items()} == {
        "c3.1-order-onesom-degrades": True, "c3.1-order-msom2-le-msom1": True,
        "c3.1-order-msom-close-hard": True}


def test_order_claims_fail_when_the_trends_do():
    thesis = claims.thesis_claims(PROJECT / "data" / "thesis_claims.csv").set_index("id")
    runs = _thesis_like((18.0, 16.0, 15.0), (21.0, 19.0, 16.0), (22.0, 16.0, 15.0), 31.0)
    out = ch3.table_3_1_order_claims(runs, thesis)
    assert out["c3.1-order-onesom-degrades"][0] is False  # one SOM improves with d
    assert out["c3.1-order-msom2-le-msom1"][0] is False  # 22 > 21 at d = 2
    assert out["c3.1-order-msom-close-hard"][0] is False  # 31 is > 3 points from 26.3
    assert "one SOM 18.0, 16.0, 15.0" in out["c3.1-order-onesom-degrades"][1]


def test_cell_stats_and_summary_layout(thesis):
    runs = _runs({("easy", 2, "Theory"): [16.45], ("easy", 2, "MSOM(2)"): [18.0, 20.0],
                  ("easy", 2, "One SOM"): [17.0, 19.0]})
    assert ch3.cell_stats(runs, "easy", 2, "MSOM(2)") == (19.0, pytest.approx(np.sqrt(2)), 2)
    table = ch3.summarise_table_3_1(runs, thesis)
    row = table.iloc[0]
    assert row["MSOM(2)"] == 19.0 and row["One SOM"] == 18.0 and row["seeds"] == 2
    assert row["BP cited"] == 16.4 and row["LVQ cited"] == 17.0
    assert ch3.cited_table_3_1(thesis, "BP (replica)", "hard", 4) != ch3.cited_table_3_1(
        thesis, "BP (replica)", "hard", 4)  # garbled in the thesis: NaN


def test_table_3_1_smoke_is_seeded_and_complete():
    a = ch3.table_3_1("smoke", seed=5, progress=False)
    b = ch3.table_3_1("smoke", seed=5, progress=False)
    pd.testing.assert_frame_equal(a, b)
    assert set(a["method"]) == {"Theory", "One SOM", "One SOM (2x units)", "MSOM(1)",
                                "MSOM(2)", "LVQ1 (replica)", "BP (replica)"}
    assert a.loc[a.method == "Theory", "error"].tolist() == pytest.approx(
        [100 * datasets.bayes_error(p, 2) for p in ("easy", "hard")])
    ok = a[a.method != "Theory"]
    # nothing beats the Bayes error by more than sampling noise, nothing is near chance
    assert (ok.error < 40).all()
    assert (ok[ok.problem == "easy"].error > 100 * datasets.bayes_error("easy", 2) - 4).all()


def test_sonar_random_halves_split(shared_dir):
    data = datasets.load_sonar(shared_dir / "data")
    tr = ch3._sonar_random_halves(data, np.random.default_rng(0))
    assert tr.sum() == 104
    assert (data.y[tr] == "M").sum() == 56 and (data.y[tr] == "R").sum() == 48
    assert not np.array_equal(tr, ch3._sonar_random_halves(data, np.random.default_rng(1)))


def test_vowel_nearest_neighbour_is_robinsons(shared_dir):
    assert ch3.nearest_neighbour_vowel(shared_dir / "data") == pytest.approx(100 * 260 / 462)


def test_unknown_mode():
    with pytest.raises(ValueError, match="mode"):
        ch3.table_3_1("huge")


def test_schedule_variants_change_only_what_they_name():
    base = ch3._variant_schedule(500, None)
    assert base == ch3.schedule(500)
    tenth = ch3._variant_schedule(500, {"epochs_factor": 0.1, "tuning_alpha": 0.01})
    assert tenth.epochs == pytest.approx(50) and tenth.tuning_alpha == 0.01
    assert tenth.ordering_alpha == base.ordering_alpha
    assert set(ch3.SCHEDULE_VARIANTS["chapter recipe"]) == set()


def test_schedule_sensitivity_reruns_the_claims_runs(shared_dir):
    """The recipe row of the sensitivity is the claims' own run; another schedule differs."""
    variants = {"chapter recipe": {}, "a tenth of the epochs": {"epochs_factor": 0.1}}
    sens = ch3.schedule_sensitivity("smoke", 3, data_dir=shared_dir / "data",
                                    variants=variants, progress=False)
    assert list(sens.columns) == ["schedule", "problem", "split", "method", "mean", "std", "n"]
    assert len(sens) == 2 * (6 + 2)  # 2 splits x 3 sonar methods + 2 vowel methods
    own = ch3.summarise(ch3.sonar("smoke", 3, data_dir=shared_dir / "data", progress=False),
                        ["split", "method"], "accuracy")
    rec = sens[(sens.schedule == "chapter recipe") & (sens.problem == "sonar")]
    np.testing.assert_allclose(rec["mean"].to_numpy(), own["mean"].to_numpy())
    other = sens[(sens.schedule == "a tenth of the epochs") & (sens.problem == "sonar")]
    assert not np.allclose(other["mean"].to_numpy(), own["mean"].to_numpy())
