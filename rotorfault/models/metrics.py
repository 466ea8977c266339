"""Multi-label evaluation: exact match, Hamming loss, per-label scores and calibration,
combination confusion, broken down by any grouping column (SNR bin, medium, speed band,
preset)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike
from sklearn.metrics import brier_score_loss, f1_score, precision_score, recall_score, roc_auc_score


def _as_labels(name: str, y) -> np.ndarray:
    arr = np.asarray(y)
    if arr.ndim != 2 or not np.all(np.isin(arr, (0, 1))):
        raise ValueError(f"{name} must be a 0/1 matrix of shape (n_samples, n_labels)")
    return arr.astype(int)


def reliability_curve(y_true: ArrayLike, proba: ArrayLike, *, n_bins: int = 10
                      ) -> pd.DataFrame:
    """Observed frequency of a label against its predicted probability, in equal-width bins.

    Parameters
    ----------
    y_true : array_like of shape (n_samples,)
        0/1 labels.
    proba : array_like of shape (n_samples,)
        Predicted probabilities of the label, in [0, 1].
    n_bins : int, default 10
        Number of equal-width probability bins on [0, 1] (p = 1 falls in the last).

    Returns
    -------
    curve : DataFrame
        One row per non-empty bin: ``bin_low``, ``bin_high``, ``n`` (records),
        ``mean_proba`` (their mean probability) and ``observed`` (their share of positives).
        A calibrated model has ``observed`` close to ``mean_proba``.

    Examples
    --------
    >>> reliability_curve([0, 0, 1, 1], [0.1, 0.1, 0.9, 0.7], n_bins=2)
       bin_low  bin_high  n  mean_proba  observed
    0      0.0       0.5  2         0.1       0.0
    1      0.5       1.0  2         0.8       1.0
    """
    y = np.asarray(y_true)
    p = np.asarray(proba, dtype=float)
    if y.ndim != 1 or p.shape != y.shape or y.size == 0:
        raise ValueError("y_true and proba must be non-empty 1-D arrays of the same length")
    if not np.all(np.isin(y, (0, 1))):
        raise ValueError("y_true must hold 0/1 labels")
    if not (np.all(np.isfinite(p)) and p.min() >= 0.0 and p.max() <= 1.0):
        raise ValueError("proba must be finite probabilities in [0, 1]")
    if isinstance(n_bins, bool) or not isinstance(n_bins, int | np.integer) or n_bins < 1:
        raise ValueError(f"n_bins={n_bins!r} must be a positive integer")
    bins = np.minimum((p * n_bins).astype(int), int(n_bins) - 1)
    count = np.bincount(bins, minlength=int(n_bins))
    keep = count > 0
    edges = np.linspace(0.0, 1.0, int(n_bins) + 1)
    sum_p = np.bincount(bins, weights=p, minlength=int(n_bins))[keep]
    sum_y = np.bincount(bins, weights=y.astype(float), minlength=int(n_bins))[keep]
    n = count[keep]
    # rounded: the bin means are sums divided by counts (no 0.7999999 from the arithmetic)
    return pd.DataFrame({"bin_low": edges[:-1][keep], "bin_high": edges[1:][keep], "n": n,
                         "mean_proba": np.round(sum_p / n, 12),
                         "observed": np.round(sum_y / n, 12)})


def expected_calibration_error(y_true: ArrayLike, proba: ArrayLike, *, n_bins: int = 10
                               ) -> float:
    """Expected calibration error of one label's probabilities.

    The record-weighted mean, over the bins of :func:`reliability_curve`, of
    ``|observed - mean_proba|``.  0 for a perfectly calibrated model; a model that says 0.9
    where 60 % are positive adds 0.3 for those records.

    Parameters
    ----------
    y_true : array_like of shape (n_samples,)
        0/1 labels.
    proba : array_like of shape (n_samples,)
        Predicted probabilities of the label, in [0, 1].
    n_bins : int, default 10
        Number of equal-width probability bins.

    Returns
    -------
    ece : float
        In [0, 1].

    Examples
    --------
    >>> expected_calibration_error([0, 1, 1, 0], [0.05, 0.95, 0.95, 0.05])
    0.05
    >>> expected_calibration_error([0, 1, 0, 1], [0.9, 0.9, 0.9, 0.9])   # 50 % positive at 0.9
    0.4
    """
    curve = reliability_curve(y_true, proba, n_bins=n_bins)
    gap = curve["n"] * np.abs(curve["observed"] - curve["mean_proba"])
    return float(round(gap.sum() / curve["n"].sum(), 12))


#: False-alarm rate of the Neyman-Pearson operating point reported per label.
NP_FALSE_ALARM_RATE = 0.05


def recall_at_false_alarm_rate(y_true, score, rate: float = NP_FALSE_ALARM_RATE) -> float:
    """Largest recall of a threshold on ``score`` whose false-alarm rate is at most ``rate``
    (the Neyman-Pearson operating point: how much a detector finds when it may call at most
    that share of the sound records faulty).

    Parameters
    ----------
    y_true : array_like of shape (n,)
        0/1 labels (both present).
    score : array_like of shape (n,)
        Higher means more likely 1 (a probability).
    rate : float
        Allowed false-alarm rate, in [0, 1].

    Returns
    -------
    recall : float
        NaN when ``y_true`` holds one class only.

    Examples
    --------
    >>> recall_at_false_alarm_rate([0, 0, 0, 0, 1, 1], [0.1, 0.2, 0.3, 0.9, 0.8, 0.95], 0.25)
    1.0
    >>> recall_at_false_alarm_rate([0, 0, 0, 0, 1, 1], [0.1, 0.2, 0.3, 0.9, 0.8, 0.95], 0.0)
    0.5
    """
    y = np.asarray(y_true)
    p = np.asarray(score, dtype=float)
    if y.ndim != 1 or p.shape != y.shape:
        raise ValueError(f"y_true and score must be 1-D of one length, got {y.shape}, {p.shape}")
    if not (isinstance(rate, (int, float)) and 0.0 <= rate <= 1.0):
        raise ValueError(f"rate={rate!r} must lie in [0, 1]")
    pos, neg = p[y == 1], p[y == 0]
    if pos.size == 0 or neg.size == 0:
        return float("nan")
    # thresholds "score > t": allow floor(rate * n_neg) negatives above t
    allowed = int(np.floor(rate * neg.size + 1e-9))
    ranked = np.sort(neg)[::-1]
    t = ranked[allowed] if allowed < neg.size else -np.inf
    return float(np.mean(pos > t))


def multilabel_report(Y_true, Y_pred, proba=None, label_names=None, groups=None
                      ) -> dict[str, object]:
    """Scores of multi-label predictions.

    Parameters
    ----------
    Y_true, Y_pred : array_like of shape (n_samples, n_labels)
        0/1 labels.
    proba : array_like of shape (n_samples, n_labels), optional
        Predicted probabilities (for ROC-AUC, the Brier score and the expected calibration
        error).
    label_names : sequence of str, optional
    groups : dict of name -> array_like of shape (n_samples,), optional
        Grouping columns (e.g. ``{"snr_db": ..., "fluid": ...}``); each gets a breakdown of
        exact match and Hamming loss per group value.

    Returns
    -------
    report : dict
        ``exact_match``, ``hamming_loss``, ``n`` (floats/int), ``per_label`` (DataFrame:
        accuracy, false_alarm_rate (share of negatives predicted positive), precision,
        recall, f1, roc_auc, recall_at_5pct_fa (:func:`recall_at_false_alarm_rate` at
        :data:`NP_FALSE_ALARM_RATE`), brier (mean squared error of the probability), ece
        (:func:`expected_calibration_error`), support; NaN without ``proba``),
        ``combinations`` (DataFrame: confusion of true against predicted label combinations,
        as strings), ``reliability`` (label -> :func:`reliability_curve`, with ``proba``),
        ``by_<group>`` DataFrames and ``label_accuracy_by_<group>`` (group x label accuracy).

    Examples
    --------
    >>> r = multilabel_report([[1, 0], [0, 1], [1, 1]], [[1, 0], [0, 0], [1, 1]])
    >>> round(r["exact_match"], 3), round(r["hamming_loss"], 3)
    (0.667, 0.167)
    """
    yt = _as_labels("Y_true", Y_true)
    yp = _as_labels("Y_pred", Y_pred)
    if yt.shape != yp.shape:
        raise ValueError(f"Y_true {yt.shape} and Y_pred {yp.shape} differ in shape")
    n, k = yt.shape
    names = list(label_names) if label_names is not None else [f"label{i}" for i in range(k)]
    if len(names) != k:
        raise ValueError(f"label_names has {len(names)} names for {k} labels")
    pr = None if proba is None else np.asarray(proba, dtype=float)
    if pr is not None and pr.shape != yt.shape:
        raise ValueError(f"proba must have shape {yt.shape}, got {pr.shape}")
    hit = np.all(yt == yp, axis=1)
    rows = []
    for i, name in enumerate(names):
        auc = (roc_auc_score(yt[:, i], pr[:, i]) if pr is not None
               and np.unique(yt[:, i]).size == 2 else np.nan)
        negatives = yt[:, i] == 0
        rows.append({"label": name,
                     "accuracy": float(np.mean(yt[:, i] == yp[:, i])),
                     "false_alarm_rate": (float(np.mean(yp[negatives, i]))
                                          if negatives.any() else np.nan),
                     "precision": precision_score(yt[:, i], yp[:, i], zero_division=0),
                     "recall": recall_score(yt[:, i], yp[:, i], zero_division=0),
                     "f1": f1_score(yt[:, i], yp[:, i], zero_division=0),
                     "roc_auc": auc,
                     "recall_at_5pct_fa": (recall_at_false_alarm_rate(yt[:, i], pr[:, i])
                                           if pr is not None else np.nan),
                     "brier": np.nan if pr is None else brier_score_loss(yt[:, i], pr[:, i]),
                     "ece": (np.nan if pr is None
                             else expected_calibration_error(yt[:, i], pr[:, i])),
                     "support": int(yt[:, i].sum())})

    def combo(y):
        return ["+".join(nm for nm, v in zip(names, row) if v) or "none" for row in y]

    combos = pd.crosstab(pd.Series(combo(yt), name="true"), pd.Series(combo(yp), name="pred"))
    report: dict[str, object] = {"n": n, "exact_match": float(hit.mean()),
                                 "hamming_loss": float(np.mean(yt != yp)),
                                 "per_label": pd.DataFrame(rows), "combinations": combos}
    if pr is not None:
        report["reliability"] = {name: reliability_curve(yt[:, i], pr[:, i])
                                 for i, name in enumerate(names)}
    for gname, values in (groups or {}).items():
        g = np.asarray(values)
        if g.shape != (n,):
            raise ValueError(f"group {gname!r} must have shape ({n},), got {g.shape}")
        frame = pd.DataFrame({"group": g, "hit": hit, "wrong": np.mean(yt != yp, axis=1)})
        report[f"by_{gname}"] = frame.groupby("group").agg(
            n=("hit", "size"), exact_match=("hit", "mean"), hamming_loss=("wrong", "mean"))
        right = pd.DataFrame(yt == yp, columns=names).assign(group=g)
        report[f"label_accuracy_by_{gname}"] = right.groupby("group").mean()
    return report
