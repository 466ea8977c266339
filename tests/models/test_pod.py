"""PoD against d': binned recall, the ideal observer, a90, false alarms, exact match over
visible records, on synthetic predictions whose answers are known."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import norm

from rotorfault.models.visibility import (
    DPRIME_EDGES,
    a90,
    blind_bin_check,
    exact_match_visible,
    false_alarm_rate,
    ideal_pod_curve,
    ideal_recall,
    pod_curve,
    pod_table,
    record_kinds,
    visibility_report,
)

LABELS = ["unbalance", "crack", "rub", "looseness"]


def test_pod_curve_counts_each_record_in_its_half_open_bin():
    d = [0.0, 0.99, 1.0, 2.5, 2.5, 7.0, 60.0, np.inf]
    hit = [0, 1, 1, 1, 0, 1, 1, 1]
    curve = pod_curve(d, hit)
    assert list(curve.columns) == ["dprime_lo", "dprime_hi", "n", "recall"]
    assert curve["n"].tolist() == [2, 1, 2, 0, 1, 0, 0, 2]
    assert curve["recall"].tolist()[:3] == [0.5, 1.0, 0.5]
    assert np.isnan(curve["recall"][3]) and curve["recall"].iloc[-1] == 1.0
    assert curve["n"].sum() == len(d)
    # a finite last edge leaves what lies beyond it out
    assert pod_curve(d, hit, edges=[0, 1, 10])["n"].tolist() == [2, 4]


def test_ideal_recall_is_phi_of_dprime_less_z_alpha():
    assert ideal_recall(norm.isf(0.05) + norm.ppf(0.9), 0.05) == pytest.approx(0.9)
    assert float(ideal_recall(0.0, 0.05)) == pytest.approx(0.05)
    assert ideal_recall([1.0, 3.0], 0.1) == pytest.approx(norm.cdf(np.array([1.0, 3.0])
                                                                  - 1.2815515655446004))
    curve = ideal_pod_curve([0.5, 0.5, 4.0], 0.05, edges=[0, 1, 5])
    assert curve["recall"].tolist() == pytest.approx([norm.cdf(0.5 - norm.isf(0.05)),
                                                      norm.cdf(4.0 - norm.isf(0.05))])


def test_a90_interpolates_and_is_none_when_never_reached():
    curve = pod_curve([0.5] * 10 + [4.0] * 10, [1] * 2 + [0] * 8 + [1] * 10,
                      edges=[0, 1, 2, 3, 5])
    # recall 0.2 at 0.5, empty bins skipped, 1.0 at 4.0: 0.9 at 0.5 + 3.5 * 0.7 / 0.8
    assert a90(curve) == pytest.approx(0.5 + 3.5 * 0.7 / 0.8)
    assert a90(pod_curve([0.5, 4.0], [1, 1], edges=[0, 1, 5])) == 0.5   # already at 0.9
    assert a90(pod_curve([0.5, 4.0], [0, 1], edges=[0, 1, 5]), level=1.0) == 3.0
    assert a90(pod_curve([0.5, 4.0], [0, 0])) is None


def test_a90_reads_the_monotone_curve_not_a_lucky_bin():
    """A near-empty low bin that detected its one record, or a bin at 0.9 with a larger bin
    beyond it below 0.9, is sampling noise of a curve that does not fall: pooled, the level
    both hold (weighted by records) decides."""
    from rotorfault.models.visibility import monotone_recall

    edges = [0, 1, 5, 20, np.inf]
    lucky = pod_curve([0.5] + [3.0] * 10 + [10.0] * 20 + [60.0] * 100,
                      [1] + [1] * 5 + [0] * 5 + [1] * 18 + [0] * 2 + [1] * 87 + [0] * 13,
                      edges=edges)
    assert lucky["recall"].tolist() == [1.0, 0.5, 0.9, 0.87]
    fitted = monotone_recall(lucky)
    assert np.all(np.diff(fitted) >= 0)
    np.testing.assert_allclose(fitted, [6 / 11, 6 / 11, 105 / 120, 105 / 120])
    assert a90(lucky) is None                       # the bins past d' = 5 hold 0.875
    # a rising curve is its own monotone fit, and its a90 as before
    rising = pod_curve([0.5] * 10 + [3.0] * 10, [1] * 2 + [0] * 8 + [1] * 10, edges=edges)
    np.testing.assert_allclose(monotone_recall(rising)[:2], rising["recall"][:2])
    assert np.isnan(monotone_recall(rising)[2:]).all()      # empty bins stay NaN
    assert a90(rising) == pytest.approx(0.5 + 2.5 * 0.7 / 0.8)


def test_false_alarm_rate_is_the_positive_share_of_the_negatives():
    assert false_alarm_rate([0, 0, 0, 0, 1], [1, 1, 0, 0, 0]) == 0.5
    assert math.isnan(false_alarm_rate([1, 1], [0, 1]))


def _ideal_detector(n=40_000, alpha=0.05, seed=0):
    """An ideal observer: statistic N(d', 1) where the crack is present, N(0, 1) where not,
    thresholded at z_alpha; d' uniform on 0..8 at two SNRs."""
    rng = np.random.default_rng(seed)
    Y = rng.integers(0, 2, (n, len(LABELS)))
    d = np.where(Y[:, 1] == 1, rng.uniform(0.0, 8.0, n), np.nan)
    stat = rng.standard_normal(n) + np.nan_to_num(d)
    P = Y.copy()
    P[:, 1] = stat > norm.isf(alpha)
    snr = np.where(rng.random(n) < 0.5, 0.0, 10.0)
    return Y, P, d, snr


def test_an_ideal_detector_follows_the_ideal_curve_and_its_a90():
    Y, P, d, snr = _ideal_detector()
    rep = visibility_report(Y, P, LABELS, {"crack": d}, snr)
    crack = rep["labels"]["crack"]
    assert crack["false_alarm_rate"] == pytest.approx(0.05, abs=0.006)
    for model, ideal in zip(crack["pod_curve"], crack["ideal_curve"]):
        if model["n"] > 500:
            assert model["recall"] == pytest.approx(ideal["recall"], abs=0.04)
    assert crack["ideal_a90"] == pytest.approx(crack["a90"], abs=0.3)
    # binned a90 of the analytic curve lies near z_0.05 + z_0.9 = 2.93
    assert crack["a90"] == pytest.approx(2.93, abs=0.4)
    check = blind_bin_check(crack)
    # in d' < 1 even the ideal observer beats its false-alarm rate a little (up to 0.26)
    assert check["ok"] and 0.05 < check["recall"] < 0.26
    assert check["recall"] == pytest.approx(check["ideal_recall"], abs=0.02)


def test_a_blind_model_has_recall_at_its_false_alarm_rate_everywhere():
    Y, _, d, snr = _ideal_detector(seed=1)
    P = Y.copy()
    P[:, 1] = np.random.default_rng(2).random(len(Y)) < 0.2      # ignores the signal
    crack = visibility_report(Y, P, LABELS, {"crack": d}, snr)["labels"]["crack"]
    assert crack["false_alarm_rate"] == pytest.approx(0.2, abs=0.01)
    assert all(abs(b["recall"] - 0.2) < 0.04 for b in crack["pod_curve"] if b["n"] > 1000)
    assert crack["a90"] is None
    check = blind_bin_check(crack)
    assert check["ok"] and check["n"] > 2000
    assert check["false_alarm_rate"] == pytest.approx(0.2, abs=0.01)


def test_a_leaky_model_fails_the_lowest_bin_check():
    Y, _, d, snr = _ideal_detector(seed=3)
    P = Y.copy()                                 # predicts the labels themselves
    crack = visibility_report(Y, P, LABELS, {"crack": d}, snr)["labels"]["crack"]
    assert crack["pod_curve"][0]["recall"] == 1.0 and crack["false_alarm_rate"] == 0.0
    check = blind_bin_check(crack)
    assert not check["ok"] and check["ideal_recall"] < 0.2
    assert crack["ideal_alpha"] == 0.05          # no false alarms: the ideal at 5 %


def test_exact_match_visible_keeps_the_records_whose_faults_all_show():
    Y = np.array([[0, 0, 0, 0], [1, 1, 0, 0], [0, 1, 1, 0], [0, 1, 1, 0], [1, 0, 0, 0],
                  [0, 1, 0, 0]])
    P = np.array([[0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 1, 0], [0, 1, 0, 0], [0, 0, 0, 0],
                  [0, 1, 0, 0]])
    crack = np.array([np.nan, 3.0, 40.0, 12.0, np.nan, np.inf])
    rub = np.array([np.nan, np.nan, 15.0, 9.9, np.nan, np.nan])
    snr = np.array([0.0, 0.0, 0.0, 0.0, 10.0, np.inf])
    rep = visibility_report(Y, P, LABELS, {"crack": crack, "rub": rub}, snr)
    # at 0 dB: healthy (hit) and the visible crack+rub (hit); 3.0 and 9.9 are not visible
    assert rep["exact_match_visible"] == {"0": {"exact_match": 1.0, "n": 2},
                                          "10": {"exact_match": 0.0, "n": 1},
                                          "clean": {"exact_match": 1.0, "n": 1}}
    assert rep["share_visible"] == {"0": 0.5, "10": 1.0, "clean": 1.0}
    direct = exact_match_visible(Y, P, Y[:, 1:3], np.column_stack([crack, rub]), snr,
                                 threshold=3.0)
    assert direct["0"]["n"] == 4                 # at d' >= 3 the 3.0 crack counts too
    # PoD and false alarms over the noisy rows only: the clean crack is not in a bin
    assert sum(b["n"] for b in rep["labels"]["crack"]["pod_curve"]) == 3
    assert rep["labels"]["crack"]["n_present"] == 3
    table = pod_table(rep)
    assert set(table["label"]) == {"crack", "rub"}
    assert len(table) == 2 * (len(DPRIME_EDGES) - 1)


def test_exact_match_visible_by_group_is_the_same_measure_inside_each_group():
    rng = np.random.default_rng(3)
    n = 200
    Y = rng.integers(0, 2, (n, 4))
    P = np.where(rng.random((n, 4)) < 0.8, Y, 1 - Y)
    crack = np.where(Y[:, 1] == 1, rng.uniform(0, 40, n), np.nan)
    rub = np.where(Y[:, 2] == 1, rng.uniform(0, 40, n), np.nan)
    snr = rng.choice([0.0, 10.0, np.inf], n)
    preset = rng.choice(["lab", "seed001"], n)
    kinds = record_kinds(preset, Y[:, 0])
    assert kinds["preset_unbalance"][Y[:, 0] == 1][0].endswith(", fault grade")
    rep = visibility_report(Y, P, LABELS, {"crack": crack, "rub": rub}, snr, groups=kinds)
    by = rep["exact_match_visible_by"]
    assert set(by) == {"preset", "unbalance", "preset_unbalance"}
    assert set(by["unbalance"]) == {"fault grade", "within grade"}
    assert len(by["preset_unbalance"]) == 4
    for gname, values in kinds.items():
        for value, snrs in by[gname].items():
            sel = values == value
            assert snrs == exact_match_visible(Y[sel], P[sel], Y[sel][:, 1:3],
                                               np.column_stack([crack, rub])[sel], snr[sel])
        # the groups split the visible records: their counts add up to the whole
        for key, row in rep["exact_match_visible"].items():
            parts = [snrs[key] for snrs in by[gname].values() if key in snrs]
            assert sum(r["n"] for r in parts) == row["n"]
            hits = sum(r["n"] * r["exact_match"] for r in parts if r["n"])
            assert hits == pytest.approx(row["n"] * row["exact_match"])
    assert "exact_match_visible_by" not in visibility_report(
        Y, P, LABELS, {"crack": crack, "rub": rub}, snr)


@pytest.mark.parametrize("call, message", [
    (lambda: pod_curve([1.0, np.nan], [1, 0]), "without NaN"),
    (lambda: pod_curve([1.0], [2]), "0/1"),
    (lambda: pod_curve([1.0, 2.0], [1]), "same length"),
    (lambda: pod_curve([1.0], [1], edges=[1, 2]), "rise strictly from 0"),
    (lambda: ideal_recall(1.0, 0.0), "alpha"),
    (lambda: a90(pod_curve([1.0], [1]), level=0.0), "level"),
    (lambda: a90(pod_curve([1.0], [1]).drop(columns="n")), "lacks"),
    (lambda: false_alarm_rate([0, 1], [0]), "same length"),
    (lambda: visibility_report([[0, 1, 0, 0]], [[0, 1, 0, 0]], LABELS, {"shaft": [1.0]},
                               [0.0]), "unknown: shaft"),
    (lambda: visibility_report([[0, 0, 0, 0]], [[0, 0, 0, 0]], LABELS, {"crack": [1.0]},
                               [0.0]), "NaN where the label is absent"),
    (lambda: visibility_report([[0, 1, 0, 0]], [[0, 1, 0, 0]], LABELS, {"crack": [1.0]},
                               [np.nan]), "snr_db"),
    (lambda: visibility_report([[0, 1, 0]], [[0, 1, 0]], LABELS, {"crack": [1.0]}, [0.0]),
     "shape"),
    (lambda: visibility_report([[0, 1, 0, 0]], [[0, 1, 0, 0]], LABELS, {"crack": [1.0]},
                               [0.0], groups={"preset": ["lab", "lab"]}),
     r"groups\['preset'\] must have shape \(1,\)"),
    (lambda: record_kinds(["lab"], [1, 0]), "same length"),
    (lambda: record_kinds(["lab"], [2]), "0/1"),
    (lambda: blind_bin_check({"blind": {}}, n_sigma=0), "n_sigma"),
])
def test_bad_arguments_are_clear_value_errors(call, message):
    with pytest.raises(ValueError, match=message):
        call()
