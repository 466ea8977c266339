"""A gradient-boosted tree ensemble fitted on quantile-bin codes of its features.

``HistGradientBoostingClassifier`` bins every feature into at most 255 quantile bins before
it grows trees.  Given sample weights, scikit-learn 1.9 finds those bins by weighted
percentiles, one sort per percentile and feature: about 10 s for 2,000 rows of 170 columns
on this machine, against 0.1 s unweighted, whatever the number of iterations.  This wrapper
finds the bins unweighted (the quantiles of the rows it is fitted on, as scikit-learn does
without weights), hands the ensemble each value's bin code, and codes new rows the same way
at prediction.  With at most ``max_bins`` distinct codes per column the ensemble's own
binning keeps them as they are, so the trees split on the same bins as an unweighted fit
would (below scikit-learn's 200,000-row subsample, which it does not copy), and the weights
act where they matter: in the gradients and the leaf values.  Inputs must be finite or NaN,
as :class:`~rotorfault.models.FeatureClassifier` asks anyway.
"""

from __future__ import annotations

import numbers

import numpy as np
from sklearn.base import clone
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.exceptions import NotFittedError

#: Bins per feature (not counting the missing-value bin), as HistGradientBoosting's default.
MAX_BINS = 255


def quantile_thresholds(column: np.ndarray, max_bins: int = MAX_BINS) -> np.ndarray:
    """Upper edges of at most ``max_bins`` bins of one feature column (NaN ignored): the
    midpoints between distinct values when there are at most ``max_bins`` of them, else the
    inner quantiles (``averaged_inverted_cdf``), as HistGradientBoosting bins unweighted.

    Examples
    --------
    >>> quantile_thresholds(np.array([1.0, 1.0, 2.0, 4.0, np.nan])).tolist()
    [1.5, 3.0]
    """
    column = np.asarray(column, dtype=np.float64)
    if column.ndim != 1:
        raise ValueError(f"column must be 1-D, got shape {column.shape}")
    if isinstance(max_bins, bool) or not isinstance(max_bins, numbers.Integral) or not (
            2 <= max_bins <= 255):
        raise ValueError(f"max_bins={max_bins!r} must be an integer in [2, 255]")
    values = np.sort(column[np.isfinite(column)])
    distinct = np.unique(values)
    if distinct.size <= 1:
        return np.zeros(0)
    if distinct.size <= max_bins:
        return 0.5 * (distinct[1:] + distinct[:-1])
    edges = np.percentile(values, np.linspace(0, 100, max_bins + 1)[1:-1],
                          method="averaged_inverted_cdf")
    return np.unique(edges)


class QuantileBinnedTrees:
    """``HistGradientBoostingClassifier`` on bin codes found without the sample weights.

    Parameters
    ----------
    estimator : HistGradientBoostingClassifier
        The ensemble's parameters; a clone of it is fitted on the codes (``estimator_``).

    Attributes
    ----------
    estimator_ : HistGradientBoostingClassifier
    thresholds_ : list of ndarray
        Each feature's bin edges (:func:`quantile_thresholds`).
    classes_ : ndarray
    n_iter_ : int
    """

    def __init__(self, estimator: HistGradientBoostingClassifier) -> None:
        if not isinstance(estimator, HistGradientBoostingClassifier):
            raise ValueError(f"estimator must be a HistGradientBoostingClassifier, got "
                             f"{type(estimator).__name__}")
        self.estimator = estimator

    def _codes(self, X: np.ndarray) -> np.ndarray:
        codes = np.empty(X.shape, dtype=np.float64)
        for j, edges in enumerate(self.thresholds_):
            codes[:, j] = np.searchsorted(edges, X[:, j], side="left")
        codes[np.isnan(X)] = np.nan                 # the ensemble's missing-value bin
        return codes

    def fit(self, X: np.ndarray, y: np.ndarray, sample_weight=None) -> QuantileBinnedTrees:
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2:
            raise ValueError(f"X must be 2-D (n_samples, n_features), got shape {X.shape}")
        if np.isinf(X).any():
            raise ValueError("X must be finite or NaN (an infinite value has no bin here)")
        max_bins = self.estimator.max_bins
        self.thresholds_ = [quantile_thresholds(X[:, j], max_bins) for j in range(X.shape[1])]
        self.estimator_ = clone(self.estimator).fit(self._codes(X), y,
                                                    sample_weight=sample_weight)
        self.classes_ = self.estimator_.classes_
        self.n_iter_ = self.estimator_.n_iter_
        return self

    def predict_proba(self, X: np.ndarray) -> np.ndarray:
        if not hasattr(self, "estimator_"):
            raise NotFittedError("this QuantileBinnedTrees is not fitted yet: call fit first")
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(self.thresholds_):
            raise ValueError(f"X must have shape (n, {len(self.thresholds_)}), got {X.shape}")
        return self.estimator_.predict_proba(self._codes(X))
