"""Confusion matrices in the thesis's layout."""

import numpy as np
import pytest

from replica.learning.metrics import confusion_percent, rates


def test_confusion_columns_are_true_states_and_sum_to_100():
    y = np.array(["p1", "p1", "p1", "p1", "p2", "p2"])
    pred = np.array(["p1", "p2", None, "p1", "p2", "p2"], dtype=object)
    c = confusion_percent(y, pred, ["p1", "p2"])
    assert list(c.index) == ["p1", "p2", "None"] and list(c.columns) == ["p1", "p2"]
    np.testing.assert_allclose(c.sum(axis=0), 100.0)
    assert c.loc["p1", "p1"] == 50.0 and c.loc["None", "p1"] == 25.0 and c.loc["p2", "p2"] == 100
    r = rates(y, pred, ["p1", "p2"])
    assert r == pytest.approx({"right": 400 / 6, "wrong": 100 / 6, "unknown": 100 / 6})


def test_confusion_refuses_unknown_true_states():
    with pytest.raises(ValueError, match="not in"):
        confusion_percent(["p7"], ["p1"], ["p1"])
