"""Calibrated probabilities: the expected calibration error and what calibration buys."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from rotorfault.models import (
    FeatureClassifier,
    expected_calibration_error,
    multilabel_report,
    reliability_curve,
)


def test_ece_of_calibrated_and_overconfident_probabilities():
    rng = np.random.default_rng(0)
    p = rng.random(20_000)
    y = (rng.random(p.size) < p).astype(int)          # calibrated by construction
    assert expected_calibration_error(y, p) < 0.02
    sure = np.where(p > 0.5, 1.0, 0.0)                # right side, all confidence
    # the records said 1 are positive at the mean true p above 0.5, 3/4 (those said 0: 1/4),
    # so each bin is off by 1/4
    assert expected_calibration_error(y, sure) == pytest.approx(0.25, abs=0.01)


@pytest.mark.parametrize("args, match", [
    (([0, 1], [0.5]), "same length"),
    (([0, 2], [0.5, 0.5]), "0/1"),
    (([0, 1], [0.5, 1.5]), r"\[0, 1\]"),
    (([0, 1], [0.5, np.nan]), "finite"),
    (([], []), "non-empty"),
])
def test_ece_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        expected_calibration_error(*args)


@pytest.mark.parametrize("n_bins", [0, 2.5, np.inf, "a", True])
def test_ece_bad_bins(n_bins):
    with pytest.raises(ValueError, match="n_bins"):
        expected_calibration_error([0, 1], [0.2, 0.8], n_bins=n_bins)


def test_calibration_fixes_an_overconfident_ensemble():
    """Boosted trees fitted hard on noisy labels are overconfident. Measured on this problem:
    ECE 0.23 / 0.33 uncalibrated, 0.034 / 0.027 with per-label sigmoid calibration."""
    rng = np.random.default_rng(0)
    X = rng.normal(size=(3000, 6))
    logit = np.stack([1.5 * X[:, 0] + X[:, 1] * X[:, 2], 0.8 * X[:, 3]], axis=1)
    Y = (rng.random((3000, 2)) < 1.0 / (1.0 + np.exp(-logit))).astype(int)
    ece, brier = {}, {}
    for cal in ("sigmoid", None):
        clf = FeatureClassifier(max_iter=300, learning_rate=0.3, calibration=cal,
                                random_state=0).fit(X[:2000], Y[:2000])
        report = multilabel_report(Y[2000:], clf.predict(X[2000:]),
                                   clf.predict_proba(X[2000:]))
        ece[cal] = report["per_label"]["ece"].to_numpy()
        brier[cal] = report["per_label"]["brier"].to_numpy()
    assert np.all(ece["sigmoid"] < 0.07)
    assert np.all(ece[None] > 0.15)
    assert np.all(brier["sigmoid"] < brier[None])       # measured 0.18 / 0.24 vs 0.25 / 0.36


def test_report_without_probabilities_has_no_calibration_scores():
    r = multilabel_report([[1, 0], [0, 1]], [[1, 0], [0, 0]])
    assert r["per_label"][["brier", "ece", "roc_auc"]].isna().all().all()


def test_reliability_curve_bins_and_agrees_with_the_ece():
    rng = np.random.default_rng(1)
    p = rng.random(5000) ** 2                       # most probabilities low
    y = (rng.random(p.size) < p).astype(int)
    curve = reliability_curve(y, p, n_bins=5)
    assert curve["n"].sum() == p.size
    np.testing.assert_allclose(curve["bin_low"], [0.0, 0.2, 0.4, 0.6, 0.8])
    assert np.all((curve["mean_proba"] >= curve["bin_low"])
                  & (curve["mean_proba"] <= curve["bin_high"]))
    np.testing.assert_allclose(curve["observed"], curve["mean_proba"], atol=0.05)  # calibrated
    gap = np.average(np.abs(curve["observed"] - curve["mean_proba"]), weights=curve["n"])
    assert expected_calibration_error(y, p, n_bins=5) == pytest.approx(gap)
    # empty bins are left out; p = 1 counts in the last bin
    one = reliability_curve([1, 1], [1.0, 0.95])
    assert len(one) == 1 and one["bin_high"].iloc[0] == 1.0 and one["n"].iloc[0] == 2
    report = multilabel_report(np.c_[y, 1 - y], np.c_[y, 1 - y], np.c_[p, 1 - p])
    pd.testing.assert_frame_equal(report["reliability"]["label0"], reliability_curve(y, p))
