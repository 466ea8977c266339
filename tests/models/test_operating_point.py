"""The Neyman-Pearson operating point of a detector: recall at a capped false-alarm rate."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.metrics import roc_curve

from rotorfault.models.metrics import multilabel_report, recall_at_false_alarm_rate


def test_recall_at_false_alarm_rate_is_the_roc_curve_at_that_rate():
    rng = np.random.default_rng(5)
    y = rng.integers(0, 2, 2000)
    score = rng.normal(1.5 * y, 1.0)                      # d' = 1.5
    for rate in (0.01, 0.05, 0.2):
        fpr, tpr, _ = roc_curve(y, score)
        expected = tpr[fpr <= rate + 1e-12].max()
        assert recall_at_false_alarm_rate(y, score, rate) == pytest.approx(expected, abs=2e-3)
    # and an equal-variance Gaussian detector at 5 %: recall Phi(d' - 1.645) = 0.44
    big = rng.integers(0, 2, 200_000)
    got = recall_at_false_alarm_rate(big, rng.normal(1.5 * big, 1.0), 0.05)
    assert got == pytest.approx(0.444, abs=0.01)


def test_false_alarms_never_exceed_the_rate_and_ties_count_against():
    y = np.array([0] * 20 + [1] * 5)
    score = np.r_[np.full(20, 0.5), np.full(5, 0.5)]      # nothing separates them
    assert recall_at_false_alarm_rate(y, score, 0.05) == 0.0
    assert recall_at_false_alarm_rate(y, score, 1.0) == 1.0
    assert np.isnan(recall_at_false_alarm_rate([1, 1], [0.2, 0.3]))


@pytest.mark.parametrize(("args", "message"), [
    (([0, 1], [0.1]), "one length"),
    (([0, 1], [0.1, 0.2], 1.5), "rate=1.5 must lie in"),
])
def test_bad_arguments_are_refused(args, message):
    with pytest.raises(ValueError, match=message):
        recall_at_false_alarm_rate(*args)


def test_multilabel_report_carries_the_operating_point():
    y = np.array([[0, 1], [1, 0], [1, 1], [0, 0]])
    proba = np.array([[0.1, 0.9], [0.8, 0.2], [0.7, 0.6], [0.3, 0.1]])
    rep = multilabel_report(y, (proba > 0.5).astype(int), proba, label_names=["a", "b"])
    assert rep["per_label"]["recall_at_5pct_fa"].tolist() == [1.0, 1.0]
    assert np.isnan(multilabel_report(y, y)["per_label"]["recall_at_5pct_fa"]).all()
