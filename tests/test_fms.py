"""The simulated tool-insertion cell of Sect. 4.4 (replica.tasks.fms) and its chapter 4
experiments."""

import math

import numpy as np
import pytest

from replica.experiments import ch4_fms
from replica.tasks import fms


@pytest.fixture(scope="module")
def pallet():
    return fms.ToolInsertionCell("pallet", seed=0)


@pytest.fixture(scope="module")
def centred(pallet):
    return pallet.run(dy_mm=0.0, seed=3, keep_trace=True)


def test_both_variants_compile_with_named_parts():
    for variant in fms.VARIANTS:
        m = fms.build_model(variant)
        for name in ("claw_a", "claw_b", "arm_x", "arm_y", "arm_z", "tool_free"):
            assert m.joint(name) is not None
        assert m.sensor("ft_force").dim[0] == 3 and m.sensor("ft_torque").dim[0] == 3
        assert m.equality("grasp").id == 0


def test_unknown_variant_and_impossible_offsets_raise(pallet):
    with pytest.raises(ValueError, match="unknown variant 'lathe'"):
        fms.ToolInsertionCell("lathe")
    with pytest.raises(ValueError, match="unknown variant"):
        fms.build_model("spindle")
    with pytest.raises(ValueError, match=r"dy_mm = 9.0 is impossible.*\[-5.0, 5.0\] mm"):
        pallet.run(dy_mm=9.0)
    with pytest.raises(ValueError, match="dz_mm = -4.0 is impossible"):
        pallet.run(dz_mm=-4.0)
    with pytest.raises(ValueError, match="dx_mm must be a finite number"):
        pallet.run(dx_mm=float("nan"))
    with pytest.raises(ValueError, match="repeats must be at least 1"):
        pallet.runs([0.0], repeats=0)


def test_claw_springs_close_the_claws_with_the_stated_torque(pallet):
    cl = fms.CLAMPS["pallet"]
    pre = math.radians(cl.claw_preload_deg)
    at_rest = pallet.claw_spring_torque([0.0, 0.0])
    # preloaded: at the closed stop the spring already pushes the claws shut (negative)
    np.testing.assert_allclose(at_rest, -cl.claw_stiffness * pre, rtol=1e-9)
    opened = pallet.claw_spring_torque([0.1, 0.05])
    np.testing.assert_allclose(opened, -cl.claw_stiffness * (np.array([0.1, 0.05]) + pre),
                               rtol=1e-9)
    assert np.all(opened < at_rest)   # opening more, closing harder


def test_claws_yield_for_a_centred_tool_and_return_once_it_is_seated(centred):
    claws = centred.trace["claws"]
    opening = claws.max(axis=0) * fms.CLAMPS["pallet"].claw_length
    # each tooth must move out by the mouth (3 mm) for the flange to pass
    assert np.all(opening > 2.5e-3) and np.all(opening < fms.CLAMPS["pallet"].claw_max_opening)
    assert np.all(np.abs(claws[-1]) < 0.01)   # snapped back behind the flange
    assert centred.seated


def test_a_centred_tool_seats_and_a_4mm_offset_does_not(pallet):
    assert pallet.run(dy_mm=0.0, seed=1).seated
    for dy in (4.0, -4.0):
        r = pallet.run(dy_mm=dy, seed=1)
        assert not r.seated, dy
        assert r.contact_index is not None


def test_machining_centre_seats_the_centred_tool():
    r = fms.ToolInsertionCell("machining_centre", seed=0).run(dy_mm=0.0, seed=2)
    assert r.seated


def test_sequences_have_the_stated_lengths_and_unit_length_features(centred):
    assert centred.n_samples == 55 == fms.CLAMPS["pallet"].n_samples
    assert centred.features.shape == (55, 6)
    np.testing.assert_allclose(np.linalg.norm(centred.features, axis=1), 1.0)
    r = fms.ToolInsertionCell("machining_centre").run(dy_mm=1.0, seed=0)
    assert r.n_samples == 100 and r.wrench.shape == (100, 6)
    lab = centred.region_labels("0")
    assert lab[0] == "B" and lab[-1] == "E" and "0" in set(lab)
    assert 0 < centred.contact_index < centred.release_index < 55


def test_contact_is_a_push_along_the_approach_axis(centred):
    w = centred.wrench
    c, e = centred.contact_index, centred.release_index
    before = w[:c].mean(axis=0)
    # before contact the sensor reads only the weight: down along -x, no Fz
    assert before[0] < -20 and abs(before[2]) < 1.0
    assert w[c:e, 2].min() < -20   # the clamp pushes back on the tool


def test_runs_are_deterministic_with_a_seed(pallet):
    a = pallet.run(dy_mm=1.0, seed=5)
    b = fms.ToolInsertionCell("pallet").run(dy_mm=1.0, seed=5)
    np.testing.assert_array_equal(a.wrench, b.wrench)
    c = pallet.run(dy_mm=1.0, seed=6)
    assert not np.array_equal(a.wrench, c.wrench)


def test_unit_length_rejects_bad_input():
    with pytest.raises(ValueError, match="6 columns"):
        fms.unit_length(np.ones((3, 5)))
    with pytest.raises(ValueError, match="zero wrench"):
        fms.unit_length(np.zeros(6))


def test_scales_and_maps_follow_the_thesis():
    assert ch4_fms.scale("full").repeats == 6
    with pytest.raises(ValueError, match="mode must be one of"):
        ch4_fms.scale("huge")
    assert [(x, y) for x, y, _ in ch4_fms.MAPS.values()] == [(14, 8), (11, 9), (22, 15)]
    order, tune = ch4_fms.MAPS["14x8"][2]
    assert (order.rlen, order.alpha, order.radius) == (4000, 0.2, 8)
    assert (tune.rlen, tune.alpha, tune.radius) == (40_000, 0.04, 3)
    with pytest.raises(ValueError, match="unknown map size"):
        ch4_fms.train_map(np.ones((4, 6)), "3x3", 0)


def test_stays_true_counts_from_the_last_wrong_answer():
    st = ch4_fms._stays_true
    assert st(np.array([True, True])) == 1.0
    assert st(np.array([False, True, False, True, True])) == 4.0
    assert math.isnan(st(np.array([True, False])))


def test_unknown_state_table_measures_distances_against_mu():
    from types import SimpleNamespace

    from replica.learning.som import SOM

    rng = np.random.default_rng(0)
    X = fms.unit_length(np.tile([0.0, 0.0, -1.0, 0.0, 0.0, 0.0], (60, 1))
                        + 0.05 * rng.standard_normal((60, 6)))
    som = SOM(3, 3, random_state=0).fit(X)

    def run(wrench):
        w = np.vstack([np.tile([-25.0, 0, 0, 0, 0, 0], (2, 1)), wrench])
        return SimpleNamespace(features=fms.unit_length(w), wrench=w, contact_index=2,
                               release_index=len(w), seated=True)

    alike = run(np.tile([0.0, 0.0, -20.0, 0.0, 0.0, 0.0], (5, 1)))
    apart = run(np.tile([16.0, 0.0, -20.0, 0.0, 0.0, 0.0], (5, 1)))  # pushed up along OX
    mu, table = ch4_fms.unknown_state_table(som, {"X": X}, {"alike": ([alike], True),
                                                             "apart": ([apart], False)}, 0.99)
    t = table.set_index("condition")
    _, d = som.winner_distances(X)
    assert mu == pytest.approx(np.quantile(d, 0.99))
    assert t.loc["alike", "unknown (%)"] == 0 and t.loc["apart", "unknown (%)"] == 100
    assert t.loc["alike", "distance / mu (max)"] <= 1 < t.loc["apart", "distance / mu (median)"]
    assert t.loc["apart", "Fx in contact (N)"] == 16.0  # the samples from contact to release
    assert t.loc["alike", "Fz in contact (N)"] == -20.0 and t.loc["alike", "samples"] == 5
