"""A multi-label classifier on the feature table: one calibrated tree ensemble per fault."""

from __future__ import annotations

import numbers

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, MultiOutputMixin
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.isotonic import IsotonicRegression
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupShuffleSplit, train_test_split
from sklearn.utils.validation import check_is_fitted, validate_data
from threadpoolctl import threadpool_limits

from ..simulate.labels import FAULT_LABELS

_CALIBRATIONS = ("isotonic", "sigmoid", None)
_THRESHOLD_METRICS = ("accuracy", "f1")
#: OpenMP threads of the tree ensembles, in fit and predict.  Their per-node barriers stall
#: whenever another process holds a core: one label of the default run's table (2,024 rows,
#: 83 columns, 200 iterations) took 104.6 s with two threads on a loaded 2-core machine
#: against 1.2 s with one, while on an idle machine two threads save under 10 % (1.12 s
#: against 1.23 s).  The fitted model is the same.
TREE_THREADS = 1


class FeatureClassifier(MultiOutputMixin, ClassifierMixin, BaseEstimator):
    """Which faults coexist: one gradient-boosted tree ensemble per label, calibrated and
    thresholded per label on a held-out validation split (or cross-fitted over folds).

    Parameters
    ----------
    max_iter : int, default 300
        Boosting iterations per label (``HistGradientBoostingClassifier``).
    learning_rate : float, default 0.1
    max_leaf_nodes : int, default 31
    l2_regularization : float, default 0.0
    calibration : {"isotonic", "sigmoid", None}, default "sigmoid"
        Per-label probability calibration fitted on the validation split.
    tune_thresholds : bool, default True
        Choose each label's decision threshold on the validation split (else 0.5).
    threshold_metric : {"accuracy", "f1"}, default "accuracy"
        What the tuned threshold maximises per label: its accuracy (the per-label share of
        the exact-match score) or its F1 (which, for a weakly separable label, calls most
        records positive: measured on the default data, crack false positives 0.64).
    validation_fraction : float, default 0.2
        Share of the training records held out for calibration and thresholds
        (``n_folds = 1``).
    n_folds : int, default 1
        1: one ensemble per label fitted on the records outside the validation split.  k >= 2:
        cross-fitting, as ``CalibratedClassifierCV(ensemble=True)`` does: the records (their
        ``groups`` together) are dealt into k folds, each label gets k ensembles, each fitted
        without one fold, and the calibration and threshold are fitted on the out-of-fold
        predictions of every record; a prediction is the calibrated mean of the k ensembles.
        Every record then serves both fitting and calibration, and the threshold rests on
        all of them instead of a fifth: k times the fitting time, less variance.
    allow_nan : bool, default False
        Accept missing feature values (the tree ensemble routes them); otherwise NaN in ``X``
        raises ``ValueError``.
    label_names : sequence of str, optional
        Names of the columns of ``Y`` (default: ``unbalance, crack, rub, looseness`` when ``Y``
        has four columns, else ``label0, label1, ...``).
    random_state : int or None, default None
        Seed of the split and the ensembles: the same seed and data give the same model.

    Attributes
    ----------
    estimators_ : list of HistGradientBoostingClassifier (with ``n_folds >= 2``: of lists)
    calibrators_ : list of (LogisticRegression on the log-odds | IsotonicRegression) or None
    thresholds_ : ndarray of shape (n_labels,)
    label_names_ : list of str
    n_features_in_ : int
    feature_names_in_ : ndarray of str
        Present when ``X`` was a DataFrame.
    feature_reference_ : ndarray of shape (n_features,)
        Median of each feature over the training records (NaN-aware): the "typical record"
        that :func:`~rotorfault.models.explain.feature_evidence` compares against.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = rng.standard_normal((400, 5))
    >>> Y = np.column_stack([X[:, 0] > 0, X[:, 1] + X[:, 2] > 0]).astype(int)
    >>> clf = FeatureClassifier(max_iter=50, random_state=0).fit(X, Y)
    >>> clf.predict_proba(X[:3]).shape, bool((clf.predict(X) == Y).mean() > 0.9)
    ((3, 2), True)
    """

    def __init__(self, *, max_iter: int = 300, learning_rate: float = 0.1,
                 max_leaf_nodes: int = 31, l2_regularization: float = 0.0,
                 calibration: str | None = "sigmoid", tune_thresholds: bool = True,
                 threshold_metric: str = "accuracy",
                 validation_fraction: float = 0.2, n_folds: int = 1, allow_nan: bool = False,
                 label_names=None, random_state: int | None = None) -> None:
        self.max_iter = max_iter
        self.learning_rate = learning_rate
        self.max_leaf_nodes = max_leaf_nodes
        self.l2_regularization = l2_regularization
        self.calibration = calibration
        self.tune_thresholds = tune_thresholds
        self.threshold_metric = threshold_metric
        self.validation_fraction = validation_fraction
        self.n_folds = n_folds
        self.allow_nan = allow_nan
        self.label_names = label_names
        self.random_state = random_state

    def __setstate__(self, state: dict) -> None:
        state.setdefault("n_folds", 1)          # a model saved before cross-fitting existed
        super().__setstate__(state)

    # -- parameter checks (declarative, one place) -------------------------------------------
    def _check_params(self) -> None:
        def number(name, low, high, integer=False, low_open=False):
            v = getattr(self, name)
            kind = numbers.Integral if integer else numbers.Real
            if isinstance(v, bool) or not isinstance(v, kind) or not (
                    (v > low if low_open else v >= low) and v <= high):
                raise ValueError(f"{name}={v!r} must be {'an integer' if integer else 'a number'}"
                                 f" in {'(' if low_open else '['}{low}, {high}]")

        number("max_iter", 1, 100_000, integer=True)
        number("learning_rate", 0.0, 10.0, low_open=True)
        number("max_leaf_nodes", 2, 100_000, integer=True)
        number("l2_regularization", 0.0, 1e6)
        number("validation_fraction", 0.0, 0.9, low_open=True)
        number("n_folds", 1, 100, integer=True)
        if self.calibration not in _CALIBRATIONS:
            raise ValueError(f"calibration={self.calibration!r} is not one of "
                             "'isotonic', 'sigmoid', None")
        if self.threshold_metric not in _THRESHOLD_METRICS:
            raise ValueError(f"threshold_metric={self.threshold_metric!r}; valid: "
                             f"{', '.join(_THRESHOLD_METRICS)}")
        for name in ("tune_thresholds", "allow_nan"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False")

    def _validate_y(self, Y) -> np.ndarray:
        if Y is None:
            raise ValueError(f"{type(self).__name__} requires y to be passed, but the target y "
                             "is None")
        y = np.asarray(Y)
        if y.ndim == 1:
            y = y[:, None]
        if y.ndim != 2 or y.shape[1] < 1:
            raise ValueError(f"Y must have shape (n_samples, n_labels), got {np.shape(Y)}")
        try:
            yf = y.astype(float)
        except (TypeError, ValueError):
            raise ValueError("Y must hold 0/1 labels") from None
        if not np.all(np.isin(yf, (0.0, 1.0))):
            bad = np.unique(yf[~np.isin(yf, (0.0, 1.0))])[:5]
            raise ValueError(f"Unknown label type: Only binary classification is supported: Y "
                             f"must hold 0/1 labels (one column per fault); found {bad.tolist()}")
        return yf.astype(int)

    def fit(self, X, y, groups=None) -> FeatureClassifier:
        """Fit one calibrated ensemble per label.

        Parameters
        ----------
        X : array_like or DataFrame of shape (n_samples, n_features)
            Feature table (e.g. :func:`~rotorfault.features.extract_features`).
        y : array_like of shape (n_samples, n_labels)
            0/1 labels, one column per fault (a 1-D array is one label).
        groups : array_like of shape (n_samples,), optional
            Rows with the same group (e.g. one record seen from two probe planes) stay on
            the same side of the calibration/threshold validation split.

        Returns
        -------
        self
        """
        self._check_params()
        X = validate_data(self, X, ensure_all_finite="allow-nan" if self.allow_nan else True,
                          dtype=np.float64)
        self._single_ = np.ndim(y) == 1
        y = self._validate_y(y)
        if y.shape[0] != X.shape[0]:
            raise ValueError(f"X has {X.shape[0]} rows but Y has {y.shape[0]}")
        if X.shape[0] < 10:
            raise ValueError(f"need at least 10 training records, got n_samples = {X.shape[0]}")
        n_labels = y.shape[1]
        with np.errstate(all="ignore"):
            finite = np.where(np.isfinite(X), X, np.nan)
            ref = np.array([np.median(c[np.isfinite(c)]) if np.isfinite(c).any() else np.nan
                            for c in finite.T])
        self.feature_reference_ = ref
        if self.label_names is not None:
            names = [str(n) for n in self.label_names]
            if len(names) != n_labels:
                raise ValueError(f"label_names has {len(names)} names for {n_labels} labels")
        elif n_labels == len(FAULT_LABELS):
            names = list(FAULT_LABELS)
        else:
            names = [f"label{k}" for k in range(n_labels)]
        self.label_names_ = names
        self.classes_ = [np.array([0, 1]) for _ in range(n_labels)]
        rng = np.random.RandomState(self.random_state)
        split_seed = rng.randint(2**31 - 1)
        g = None if groups is None else np.asarray(groups)
        if g is not None and g.shape != (X.shape[0],):
            raise ValueError(f"groups must have shape ({X.shape[0]},), got {g.shape}")
        if self.n_folds > 1:
            thresholds = self._fit_folds(X, y, g, split_seed, rng)
        else:
            thresholds = self._fit_split(X, y, g, split_seed, rng)
        self.thresholds_ = thresholds
        self.n_iter_ = np.array([max(getattr(e, "n_iter_", 0) for e in
                                     (est if isinstance(est, list) else [est]))
                                 for est in self.estimators_])
        return self

    def _ensemble(self, seed: int) -> HistGradientBoostingClassifier:
        return HistGradientBoostingClassifier(
            max_iter=self.max_iter, learning_rate=self.learning_rate,
            max_leaf_nodes=self.max_leaf_nodes, l2_regularization=self.l2_regularization,
            early_stopping=False, random_state=seed)

    def _fit_split(self, X, y, groups, split_seed, rng) -> np.ndarray:
        """One validation split: ensembles on the rest, calibration and threshold on it."""
        if groups is None:
            idx_fit, idx_val = train_test_split(np.arange(X.shape[0]),
                                                test_size=self.validation_fraction,
                                                random_state=split_seed)
        else:
            idx_fit, idx_val = next(GroupShuffleSplit(
                n_splits=1, test_size=self.validation_fraction,
                random_state=split_seed).split(X, groups=groups))
        self.estimators_, self.calibrators_ = [], []
        thresholds = np.full(y.shape[1], 0.5)
        with threadpool_limits(TREE_THREADS, user_api="openmp"):
            for k in range(y.shape[1]):
                yk = y[:, k]
                est = self._ensemble(rng.randint(2**31 - 1))
                if np.unique(yk[idx_fit]).size < 2 or np.unique(yk[idx_val]).size < 2:
                    # one class only in a split: fit on everything, no calibration possible
                    est.fit(X, yk) if np.unique(yk).size > 1 else None
                    self.estimators_.append(est if np.unique(yk).size > 1 else float(yk[0]))
                    self.calibrators_.append(None)
                    continue
                est.fit(X[idx_fit], yk[idx_fit])
                self.estimators_.append(est)
                thresholds[k] = self._calibrate(est.predict_proba(X[idx_val])[:, 1],
                                                yk[idx_val])
        return thresholds

    def _calibrate(self, raw: np.ndarray, y: np.ndarray) -> float:
        """Append the calibrator fitted on held-out scores ``raw`` of labels ``y`` and return
        the label's threshold (0.5 untuned)."""
        cal = None if self.calibration is None else _fit_calibrator(self.calibration, raw, y)
        self.calibrators_.append(cal)
        if not self.tune_thresholds:
            return 0.5
        p = raw if cal is None else _apply_calibrator(cal, raw)
        return _best_threshold(p, y, self.threshold_metric)

    def _fit_folds(self, X, y, groups, split_seed, rng) -> np.ndarray:
        """Cross-fitting over ``n_folds`` folds of whole groups (see ``n_folds``)."""
        keys = np.arange(X.shape[0]) if groups is None else groups
        uniq, inverse = np.unique(keys, return_inverse=True)
        if uniq.size < self.n_folds:
            raise ValueError(f"n_folds={self.n_folds} needs at least as many records (groups); "
                             f"got {uniq.size}")
        fold_of_group = np.empty(uniq.size, dtype=int)
        fold_of_group[np.random.RandomState(split_seed).permutation(uniq.size)] = (
            np.arange(uniq.size) % self.n_folds)
        fold = fold_of_group[inverse]
        self.estimators_, self.calibrators_ = [], []
        thresholds = np.full(y.shape[1], 0.5)
        with threadpool_limits(TREE_THREADS, user_api="openmp"):
            for k in range(y.shape[1]):
                yk = y[:, k]
                if np.unique(yk).size < 2:                   # a constant label
                    self.estimators_.append(float(yk[0]))
                    self.calibrators_.append(None)
                    continue
                members, raw = [], np.empty(X.shape[0])
                for f in range(self.n_folds):
                    out = fold == f
                    seed = rng.randint(2**31 - 1)
                    if np.unique(yk[~out]).size < 2:         # this fold's rest: one class
                        member: HistGradientBoostingClassifier | float = float(yk[~out][0])
                        raw[out] = member
                    else:
                        member = self._ensemble(seed).fit(X[~out], yk[~out])
                        raw[out] = member.predict_proba(X[out])[:, 1]
                    members.append(member)
                self.estimators_.append(members)
                thresholds[k] = self._calibrate(raw, yk)
        return thresholds

    def _proba_one(self, k: int, X: np.ndarray) -> np.ndarray:
        est = self.estimators_[k]
        if isinstance(est, float):                      # constant label seen in training
            return np.full(X.shape[0], est)
        members = est if isinstance(est, list) else [est]
        raw = np.mean([np.full(X.shape[0], m) if isinstance(m, float)
                       else m.predict_proba(X)[:, 1] for m in members], axis=0)
        cal = self.calibrators_[k]
        return raw if cal is None else _apply_calibrator(cal, raw)

    def predict_proba(self, X) -> np.ndarray:
        """Probability of each label (calibrated).

        Parameters
        ----------
        X : array_like or DataFrame of shape (n_samples, n_features)

        Returns
        -------
        proba : ndarray of shape (n_samples, n_labels)
            ``P(label = 1)`` per column, in ``label_names_`` order (a model fitted on a 1-D
            ``y`` returns ``(n_samples, 2)``: ``P(0), P(1)``, as a binary scikit-learn
            classifier does).
        """
        p = self._proba(X)
        return np.column_stack([1.0 - p[:, 0], p[:, 0]]) if self._single_ else p

    def _proba(self, X) -> np.ndarray:
        check_is_fitted(self, "thresholds_")
        X = validate_data(self, X, reset=False, dtype=np.float64,
                          ensure_all_finite="allow-nan" if self.allow_nan else True)
        with threadpool_limits(TREE_THREADS, user_api="openmp"):
            return np.column_stack([self._proba_one(k, X)
                                    for k in range(len(self.estimators_))])

    def predict(self, X) -> np.ndarray:
        """0/1 decision per label (probability at or above the label's tuned threshold).

        Returns
        -------
        Y : ndarray of shape (n_samples, n_labels) of int
        """
        pred = (self._proba(X) >= self.thresholds_).astype(int)
        return pred[:, 0] if self._single_ else pred

    def score(self, X, y, sample_weight=None) -> float:
        """Exact-match (subset) accuracy: the share of records whose labels are all right."""
        pred = np.atleast_2d(self.predict(X).T).T          # checks X before y
        y = self._validate_y(y)
        hit = np.all(pred == y, axis=1)
        return float(np.average(hit, weights=sample_weight))

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        tags.target_tags.single_output = True       # a 1-D y is one label
        tags.input_tags.allow_nan = self.allow_nan
        if tags.classifier_tags is not None:
            tags.classifier_tags.multi_class = False      # 0/1 per label, never multiclass
        return tags


def _best_threshold(p: np.ndarray, y: np.ndarray, metric: str = "f1") -> float:
    """Threshold on ``p`` that maximises ``metric`` (``f1`` or ``accuracy``) on ``(p, y)``;
    ties go to the candidate nearest 0.5 (the calibrated probabilities' natural cut)."""
    candidates = np.unique(np.concatenate([p, [0.5]]))
    best_t, best_score = 0.5, -1.0
    for t in sorted(candidates, key=lambda c: abs(c - 0.5)):
        pred = p >= t
        tp = np.sum(pred & (y == 1))
        fp = np.sum(pred & (y == 0))
        fn = np.sum(~pred & (y == 1))
        score = (2 * tp / max(2 * tp + fp + fn, 1) if metric == "f1"
                 else 1.0 - (fp + fn) / max(y.size, 1))
        if score > best_score + 1e-12:
            best_t, best_score = float(t), score
    return best_t


def _fit_calibrator(method: str, raw: np.ndarray, y: np.ndarray):
    """Platt scaling on the log-odds, or isotonic regression, of validation scores."""
    if method == "sigmoid":
        z = np.log(np.clip(raw, 1e-12, 1 - 1e-12) / np.clip(1 - raw, 1e-12, 1))
        return LogisticRegression(C=1e6).fit(z[:, None], y)
    return IsotonicRegression(out_of_bounds="clip", y_min=0.0, y_max=1.0).fit(raw, y)


def _apply_calibrator(cal, raw: np.ndarray) -> np.ndarray:
    if isinstance(cal, LogisticRegression):
        z = np.log(np.clip(raw, 1e-12, 1 - 1e-12) / np.clip(1 - raw, 1e-12, 1))
        return cal.predict_proba(z[:, None])[:, 1]
    return cal.predict(raw)
