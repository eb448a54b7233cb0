"""Classification summaries in the thesis's layout (chapter 4 confusion matrices)."""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["confusion_percent", "rates"]

UNKNOWN = "None"


def confusion_percent(y_true, y_pred, states, unknown: str = UNKNOWN) -> pd.DataFrame:
    """Confusion matrix in % of each true state, laid out as the thesis's Tables 4.1-4.11.

    Columns are the true states, rows the network's answers (the states, then ``unknown`` for
    samples left unclassified); each column sums to 100.
    """
    y_true = np.asarray(y_true, dtype=object)
    y_pred = np.asarray(y_pred, dtype=object)
    if y_true.shape != y_pred.shape or y_true.ndim != 1:
        raise ValueError(f"y_true and y_pred must be 1-D of one length, got {y_true.shape} and "
                         f"{y_pred.shape}")
    states = list(states)
    bad = sorted(set(y_true.tolist()) - set(states))
    if bad:
        raise ValueError(f"y_true holds states not in `states`: {bad}")
    pred = np.where(pd.isna(y_pred) | ~np.isin(y_pred, states), unknown, y_pred)
    rows = states + [unknown]
    out = pd.DataFrame(0.0, index=pd.Index(rows, name="answer"), columns=pd.Index(states,
                       name="state"))
    for s in states:
        sel = y_true == s
        if sel.any():
            vc = pd.Series(pred[sel]).value_counts()
            out[s] = [100.0 * vc.get(r, 0) / sel.sum() for r in rows]
    return out


def rates(y_true, y_pred, states, unknown: str = UNKNOWN) -> dict:
    """% right, % wrong and % unknown over all samples (the thesis's 'global classification
    rates')."""
    y_true = np.asarray(y_true, dtype=object)
    y_pred = np.asarray(y_pred, dtype=object)
    if y_true.ndim != 1 or y_true.shape != y_pred.shape:
        raise ValueError(f"y_true and y_pred must be 1-D and of one length, got shapes "
                         f"{y_true.shape} and {y_pred.shape}")
    if len(y_true) == 0:
        raise ValueError("no samples: rates of an empty set are undefined")
    unk = pd.isna(y_pred) | ~np.isin(y_pred, list(states)) | (y_pred == unknown)
    right = (y_pred == y_true) & ~unk
    n = len(y_true)
    return {"right": 100.0 * right.sum() / n, "wrong": 100.0 * (~right & ~unk).sum() / n,
            "unknown": 100.0 * unk.sum() / n}
