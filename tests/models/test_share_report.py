"""Recall by harmonic share and exact match over visible, distinct records."""

from __future__ import annotations

import numpy as np
import pytest

from rotorfault.models.share_report import recall_by_share, share_report


def test_recall_by_share_counts_each_fault_in_its_half_open_bin():
    curve = recall_by_share([0.0, 0.05, 0.1, 0.5, 1.0, np.inf], [0, 0, 1, 1, 1, 0],
                            edges=(0.0, 0.1, 0.7, np.inf))
    assert [(b["n"], b["recall"]) for b in curve] == [(2, 0.0), (2, 1.0), (2, 0.5)]
    assert curve[-1]["share_hi"] == np.inf


def _rows():
    """Six rows: labels (unbalance, crack, rub); crack and rub measured."""
    Y = np.array([[1, 1, 0], [0, 1, 0], [0, 0, 1], [0, 1, 1], [1, 0, 0], [0, 1, 0]])
    P = np.array([[1, 1, 0], [0, 0, 0], [0, 0, 1], [0, 1, 0], [1, 0, 0], [0, 1, 0]])
    nan = np.nan
    dprime = {"crack": np.array([20.0, 50.0, nan, 30.0, nan, 2.0]),
              "rub": np.array([nan, nan, 40.0, 15.0, nan, nan])}
    share = {"crack": np.array([0.9, 0.05, nan, 0.6, nan, 1.0]),
             "rub": np.array([nan, nan, 0.8, 0.2, nan, nan])}
    return Y, P, dprime, share


def test_share_report_splits_the_visible_faults_and_keeps_the_distinct_records():
    Y, P, dprime, share = _rows()
    rep = share_report(Y, P, ["unbalance", "crack", "rub"], dprime, share,
                       np.full(6, 10.0), groups={"kind": ["a", "a", "b", "b", "a", "b"]})
    crack = rep["labels"]["crack"]
    assert crack["n_visible"] == 3                 # d' 2 is not visible
    hits = {(b["share_lo"], b["n"], b["recall"]) for b in crack["recall_by_share"] if b["n"]}
    assert hits == {(0.03, 1, 0.0), (0.3, 1, 1.0), (0.7, 1, 1.0)}
    # distinct: rows 0 (crack 0.9) and 4 (no measured fault) hit, row 2 (rub 0.8) hits;
    # row 1 (crack 0.05), row 3 (rub 0.2) and row 5 (crack d' 2) are left out
    assert rep["exact_match_distinct"] == {"10": {"exact_match": 1.0, "n": 3}}
    assert rep["share_distinct"]["10"] == pytest.approx(0.5)
    by = rep["exact_match_distinct_by"]["kind"]
    assert by["a"]["10"]["n"] + by["b"]["10"]["n"] == 3
    # a lower bar lets row 3 in, whose rub the model missed
    low = share_report(Y, P, ["unbalance", "crack", "rub"], dprime, share, np.full(6, 10.0),
                       distinct=0.1)
    assert low["exact_match_distinct"]["10"] == {"exact_match": 0.75, "n": 4}


@pytest.mark.parametrize("kw, message", [
    ({"share": {"crack": np.zeros(6)}}, "same labels"),
    ({"distinct": -0.1}, "distinct"),
    ({"distinct": "0.3"}, "distinct"),
    ({"snr_db": np.full(5, 10.0)}, "snr_db"),
    ({"Y_pred": np.zeros((6, 2))}, "shape"),
])
def test_bad_arguments_are_clear_value_errors(kw, message):
    Y, P, dprime, share = _rows()
    args = {"Y_true": Y, "Y_pred": P, "label_names": ["unbalance", "crack", "rub"],
            "dprime": dprime, "share": share, "snr_db": np.full(6, 10.0), **kw}
    with pytest.raises(ValueError, match=message):
        share_report(**args)
    with pytest.raises(ValueError, match="NaN"):
        recall_by_share([np.nan], [1])
