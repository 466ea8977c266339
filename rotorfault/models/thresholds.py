"""Decision thresholds and probability calibration of one label's held-out scores: the
accuracy- or F1-optimal threshold, the Neyman-Pearson bound on false alarms, Platt scaling and
isotonic regression (rows optionally weighted).  Helpers of
:class:`~rotorfault.models.feature_classifier.FeatureClassifier`, which validates their
inputs."""

from __future__ import annotations

import numpy as np
from sklearn.isotonic import IsotonicRegression
from sklearn.linear_model import LogisticRegression


def _best_threshold(p: np.ndarray, y: np.ndarray, metric: str = "f1",
                    max_false_alarm_rate: float | None = None,
                    weight: np.ndarray | None = None) -> float:
    """Threshold on ``p`` that maximises ``metric`` (``f1`` or ``accuracy``) on ``(p, y)``;
    ties go to the candidate nearest 0.5 (the calibrated probabilities' natural cut).  With
    ``max_false_alarm_rate`` it is raised, where needed, to the lowest threshold whose
    false-alarm rate on ``(p, y)`` is within it.  ``recall``: that lowest threshold itself
    (the Neyman-Pearson detector: the most recall the false-alarm rate allows; needs
    ``max_false_alarm_rate``).  ``weight``: the rows' weights in both (None: equal)."""
    w = np.ones(p.size) if weight is None else np.asarray(weight, dtype=float)
    if metric == "recall":
        return _neyman_pearson_threshold(p, y, max_false_alarm_rate, w)
    best = _metric_threshold(p, y, metric, w)
    if max_false_alarm_rate is None:
        return best
    return max(best, _neyman_pearson_threshold(p, y, max_false_alarm_rate, w))


def _metric_threshold(p: np.ndarray, y: np.ndarray, metric: str,
                      weight: np.ndarray | None = None) -> float:
    """The threshold that maximises ``metric`` (rows weighted by ``weight``), ties to the
    candidate nearest 0.5."""
    w = np.ones(p.size) if weight is None else weight
    pos, neg = w * (y == 1), w * (y == 0)
    total = max(float(w.sum()), 1e-300)
    candidates = np.unique(np.concatenate([p, [0.5]]))
    best_t, best_score = 0.5, -1.0
    for t in sorted(candidates, key=lambda c: abs(c - 0.5)):
        pred = p >= t
        tp = np.sum(pos[pred])
        fp = np.sum(neg[pred])
        fn = np.sum(pos[~pred])
        den = 2 * tp + fp + fn
        score = (2 * tp / (den if den > 0 else 1.0) if metric == "f1"
                 else 1.0 - (fp + fn) / total)
        if score > best_score + 1e-12:
            best_t, best_score = float(t), score
    return best_t


def _neyman_pearson_threshold(p: np.ndarray, y: np.ndarray, alpha: float,
                              weight: np.ndarray | None = None) -> float:
    """The lowest threshold (most recall) that calls at most the share ``alpha`` of the
    negatives (``p >= t``; by weight with ``weight``) positive: just above the score of the
    first negative from the top that the rate no longer allows, so ties there stay negative.
    Without negatives 0 (no alarm can be false)."""
    w = np.ones(p.size) if weight is None else weight
    order = np.argsort(-p[y == 0], kind="stable")
    negatives, w_neg = p[y == 0][order], w[y == 0][order]
    total = float(w_neg.sum())
    if negatives.size == 0 or total <= 0:
        return 0.0
    # negatives the rate allows from the top (equal weights: floor(alpha n))
    allowed = int(np.searchsorted(np.cumsum(w_neg), alpha * total
                                  + 1e-9 * total / negatives.size, side="right"))
    if allowed >= negatives.size:                # every negative may alarm: no bound
        return 0.0
    return float(np.nextafter(negatives[allowed], np.inf))


def _fit_calibrator(method: str, raw: np.ndarray, y: np.ndarray,
                    weight: np.ndarray | None = None):
    """Platt scaling on the log-odds, or isotonic regression, of validation scores (rows
    weighted by ``weight``)."""
    if method == "sigmoid":
        z = np.log(np.clip(raw, 1e-12, 1 - 1e-12) / np.clip(1 - raw, 1e-12, 1))
        return LogisticRegression(C=1e6).fit(z[:, None], y, sample_weight=weight)
    return IsotonicRegression(out_of_bounds="clip", y_min=0.0, y_max=1.0).fit(
        raw, y, sample_weight=weight)


def _apply_calibrator(cal, raw: np.ndarray) -> np.ndarray:
    if isinstance(cal, LogisticRegression):
        z = np.log(np.clip(raw, 1e-12, 1 - 1e-12) / np.clip(1 - raw, 1e-12, 1))
        return cal.predict_proba(z[:, None])[:, 1]
    return cal.predict(raw)

