"""The nuisance summary: the ideal observer's recall and accuracy, and its errors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

from rotorfault.models.nuisance_summary import ideal_accuracy, ideal_recall, nuisance_summary


def test_ideal_observer_figures_follow_the_normal_model():
    assert ideal_recall([0.0], 0.05) == pytest.approx(0.05)        # d' = 0: recall = alpha
    assert ideal_recall([2.9], 0.05) == pytest.approx(norm.cdf(2.9 - norm.ppf(0.95)))
    assert ideal_recall([1.0, np.nan], 0.2) == pytest.approx(
        0.5 * (norm.cdf(1.0 - norm.ppf(0.8)) + 0.2))               # NaN counts as d' = 0
    assert ideal_accuracy([0.0, 4.0]) == pytest.approx(0.5 * (0.5 + norm.cdf(2.0)))


def test_summary_puts_the_model_beside_both_ideals():
    dt = np.array([20.0, 10.0, 4.0, 2.0])
    dn = np.array([3.5, 1.0, 4.0, 0.5])
    g = nuisance_summary(dt, dn, [1, 0, 1, 0], 0.1)
    assert g["n"] == 4 and g["model_recall"] == 0.5 and g["model_false_alarm_rate"] == 0.1
    assert g["median_dprime_twin"] == 7.0 and g["median_dprime_nuisance"] == 2.25
    assert g["share_visible_twin"] == 0.75 and g["share_visible_nuisance"] == 0.5
    assert g["ideal_recall_nuisance"] < g["ideal_recall_twin"]
    assert g["ideal_recall_twin"] == pytest.approx(ideal_recall(dt, 0.1))


@pytest.mark.parametrize("args, message", [
    (([1.0], [2.0], [1], 0.1), "above its twin"),
    (([1.0], [0.5], [2], 0.1), "0/1"),
    (([1.0, 2.0], [0.5], [1], 0.1), "one value per record"),
    (([1.0], [0.5], [1], 1.5), "false-alarm rate"),
    (([-1.0], [-2.0], [1], 0.1), ">= 0"),
    (([], [], [], 0.1), "no records"),
])
def test_summary_refuses_inconsistent_input(args, message):
    with pytest.raises(ValueError, match=message):
        nuisance_summary(*args)
