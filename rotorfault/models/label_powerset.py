"""The label powerset of :class:`~rotorfault.models.feature_classifier.FeatureClassifier`:
which labels join it, the code of each row's combination, a powerset ensemble's marginal per
label, and whether its fit converged (helpers of the classifier, which validates their inputs)."""

from __future__ import annotations

import numbers

import numpy as np

#: A label joins the label powerset (``label_powerset=True``) only if each of its two
#: classes holds at least this share of the training rows.  A multiclass fit over nearly
#: empty combinations diverges: on the two-disk rig's table (a loose housing lifted in 46 of
#: 6,140 rows) it reached 0.30 accuracy on its own training rows, 1.00 without that label.
POWERSET_MIN_SHARE = 0.05
#: The least L2 regularisation of the label powerset's multiclass trees (its leaf values are
#: Newton steps -G / (H + l2)).  Weighted (``sample_weight``), on the study's training table
#: with its twins (22,254 rows), the unregularised fit's weighted log-loss fell to 0.53 by
#: iteration 20 and then diverged to 12.4 by iteration 100 (its accuracy on its own training
#: rows 0.57), where a leaf of near-copies with opposing combinations has a Hessian sum near
#: zero; with 1.0 it falls steadily to 0.11 (0.994).  The binary per-label fits on the same
#: rows did not diverge (unbalance and crack checked) and keep ``l2_regularization`` as given.
POWERSET_MIN_L2 = 1.0


def _powerset_labels(y: np.ndarray) -> np.ndarray:
    """Indices of the labels whose rarer class holds at least :data:`POWERSET_MIN_SHARE` of
    the rows; none unless at least two qualify (one label's powerset is the label itself)."""
    share = y.mean(axis=0)
    keep = np.flatnonzero(np.minimum(share, 1.0 - share) >= POWERSET_MIN_SHARE)
    return keep if keep.size >= 2 else np.zeros(0, dtype=int)


def _combination_code(y: np.ndarray) -> np.ndarray:
    """Code of each row's label combination: ``sum(2**j * y[:, j])``."""
    return (y.astype(int) << np.arange(y.shape[1])).sum(axis=1)


def _powerset_marginals(member, X: np.ndarray, n_labels: int) -> np.ndarray:
    """``(n_rows, n_labels)`` probability of each powerset label from one powerset ensemble
    (or the single combination code a fold saw)."""
    if isinstance(member, numbers.Integral):            # the one combination a fold saw
        bits = (int(member) >> np.arange(n_labels)) & 1
        return np.broadcast_to(bits.astype(float), (X.shape[0], n_labels)).copy()
    proba = member.predict_proba(X)
    bits = (member.classes_.astype(int)[:, None] >> np.arange(n_labels)) & 1
    return proba @ bits.astype(float)


def _own_row_losses(member, X: np.ndarray, codes: np.ndarray, weight: np.ndarray | None
                    ) -> tuple[float, float]:
    """Weighted log-loss of a powerset ensemble on the rows it was fitted on, and that of
    predicting every row the combinations' weighted frequencies."""
    w = np.ones(codes.size) if weight is None else weight
    classes = np.asarray(member.classes_).astype(int)
    column = np.searchsorted(classes, codes.astype(int))
    proba = member.predict_proba(X)[np.arange(codes.size), column]
    prior = np.bincount(column, weights=w, minlength=classes.size) / w.sum()
    eps = 1e-15
    fit_loss = -np.average(np.log(np.clip(proba, eps, 1.0)), weights=w)
    prior_loss = -np.average(np.log(np.clip(prior[column], eps, 1.0)), weights=w)
    return float(fit_loss), float(prior_loss)


__all__ = ["POWERSET_MIN_L2", "POWERSET_MIN_SHARE"]
