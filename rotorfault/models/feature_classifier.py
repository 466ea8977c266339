"""A multi-label classifier on the feature table: one calibrated tree ensemble per fault."""

from __future__ import annotations

import numbers
import warnings
from dataclasses import dataclass

import numpy as np
from joblib import Parallel, delayed
from sklearn.base import BaseEstimator, ClassifierMixin, MultiOutputMixin
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.exceptions import ConvergenceWarning
from sklearn.model_selection import GroupShuffleSplit, train_test_split
from sklearn.utils.validation import check_is_fitted, validate_data
from threadpoolctl import threadpool_limits

from ..simulate.labels import FAULT_LABELS
from .binned_trees import QuantileBinnedTrees
from .label_powerset import (
    POWERSET_MIN_L2,
    _combination_code,
    _own_row_losses,
    _powerset_labels,
    _powerset_marginals,
)
from .thresholds import _apply_calibrator, _best_threshold, _fit_calibrator

_CALIBRATIONS = ("isotonic", "sigmoid", None)
_THRESHOLD_METRICS = ("accuracy", "f1", "recall")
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
    threshold_metric : {"accuracy", "f1", "recall"}, default "accuracy"
        What the tuned threshold maximises per label: its accuracy (the per-label share of
        the exact-match score), its F1 (which, for a weakly separable label, calls most
        records positive: measured on the default data, crack false positives 0.64), or its
        recall within ``max_false_alarm_rate`` (the Neyman-Pearson detector, as a probability
        of detection is read: each label spends its alarm budget, a well separated one too;
        needs ``max_false_alarm_rate``).
    max_false_alarm_rate : float or None, default None
        A cap on each label's false-alarm rate: the tuned threshold is raised, where needed,
        until at most this share of the label's negative validation (out-of-fold) rows
        (records x training SNR copies) score at or above it: a Neyman-Pearson bound on the
        alarm an operator sees.  A label already within it keeps its threshold; 1 bounds
        nothing.  Needs ``tune_thresholds``.  None: no cap.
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
    fold_ensembles : bool, default True
        With ``n_folds >= 2``: keep the k ensembles of each label and average them (True), or
        refit one ensemble per label on every record after the out-of-fold calibration
        (False, as ``CalibratedClassifierCV(ensemble=False)``): a model file and a prediction
        k times smaller, one more fit per label.
    allow_nan : bool, default False
        Accept missing feature values (the tree ensemble routes them); otherwise NaN in ``X``
        raises ``ValueError``.
    label_names : sequence of str, optional
        Names of the columns of ``Y`` (default: ``unbalance, crack, rub, looseness`` when ``Y``
        has four columns, else ``label0, label1, ...``).
    label_powerset : bool, default False
        Also fit one multiclass tree ensemble over the combinations of the labels (the label
        powerset), and score each label by the mean of its own ensemble's probability and the
        powerset's marginal (the summed probability of the combinations that hold it),
        before calibration and threshold.  The powerset sees which faults occur together
        (two faults that never coexist in training are then seldom called together); a
        label whose rarer class holds under
        :data:`~.label_powerset.POWERSET_MIN_SHARE` of the rows stays out of it.  Its trees
        are regularised at least :data:`~.label_powerset.POWERSET_MIN_L2`, and a fit that
        diverged anyway is left out (``powerset_diverged_``).
    n_jobs : int or None, default None
        Threads that fit the tree ensembles side by side (``None``: 1; -1: every core), each
        ensemble on :data:`TREE_THREADS` OpenMP threads.  The model does not depend on it.
    random_state : int or None, default None
        Seed of the split and the ensembles: the same seed and data give the same model.

    Attributes
    ----------
    estimators_ : list of HistGradientBoostingClassifier (with ``n_folds >= 2``: of lists)
        Fitted with ``sample_weight``: :class:`~rotorfault.models.binned_trees.QuantileBinnedTrees`.
    calibrators_ : list of (LogisticRegression on the log-odds | IsotonicRegression) or None
    thresholds_ : ndarray of shape (n_labels,)
    label_names_ : list of str
    n_features_in_ : int
    feature_names_in_ : ndarray of str
        Present when ``X`` was a DataFrame.
    powerset_labels_ : ndarray of int
        Indices of the labels in the powerset (empty without ``label_powerset``).
    powerset_estimators_ : list of HistGradientBoostingClassifier (QuantileBinnedTrees when
        weighted; an int where a fold saw one combination)
        The powerset's ensembles (one per fold; one without cross-fitting or with
        ``fold_ensembles=False``); their classes
        are combinations coded as ``sum(2**j * label_j)`` over ``powerset_labels_``.
    powerset_diverged_ : bool
        Whether a powerset ensemble fitted its own rows worse than the combinations'
        frequencies and the powerset was therefore left out (``ConvergenceWarning``).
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
                 max_false_alarm_rate: float | None = None,
                 validation_fraction: float = 0.2, n_folds: int = 1,
                 fold_ensembles: bool = True, allow_nan: bool = False,
                 label_names=None, label_powerset: bool = False, n_jobs: int | None = None,
                 random_state: int | None = None) -> None:
        self.max_iter = max_iter
        self.learning_rate = learning_rate
        self.max_leaf_nodes = max_leaf_nodes
        self.l2_regularization = l2_regularization
        self.calibration = calibration
        self.tune_thresholds = tune_thresholds
        self.threshold_metric = threshold_metric
        self.max_false_alarm_rate = max_false_alarm_rate
        self.validation_fraction = validation_fraction
        self.n_folds = n_folds
        self.fold_ensembles = fold_ensembles
        self.allow_nan = allow_nan
        self.label_names = label_names
        self.label_powerset = label_powerset
        self.n_jobs = n_jobs
        self.random_state = random_state

    def __setstate__(self, state: dict) -> None:
        state.setdefault("n_folds", 1)          # a model saved before cross-fitting existed
        state.setdefault("label_powerset", False)
        state.setdefault("fold_ensembles", True)
        state.setdefault("n_jobs", None)
        state.setdefault("max_false_alarm_rate", None)
        state.setdefault("powerset_labels_", np.zeros(0, dtype=int))
        state.setdefault("powerset_estimators_", [])
        state.setdefault("powerset_diverged_", False)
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
        if self.max_false_alarm_rate is not None:
            number("max_false_alarm_rate", 0.0, 1.0, low_open=True)
            if not self.tune_thresholds:
                raise ValueError("max_false_alarm_rate bounds the tuned thresholds: it needs "
                                 "tune_thresholds=True")
        if self.calibration not in _CALIBRATIONS:
            raise ValueError(f"calibration={self.calibration!r} is not one of "
                             "'isotonic', 'sigmoid', None")
        if self.threshold_metric not in _THRESHOLD_METRICS:
            raise ValueError(f"threshold_metric={self.threshold_metric!r}; valid: "
                             f"{', '.join(_THRESHOLD_METRICS)}")
        if self.threshold_metric == "recall" and self.max_false_alarm_rate is None:
            raise ValueError("threshold_metric='recall' maximises recall within the alarm "
                             "budget: it needs max_false_alarm_rate")
        for name in ("tune_thresholds", "allow_nan", "label_powerset", "fold_ensembles"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False")
        if self.n_jobs is not None and (isinstance(self.n_jobs, bool) or not isinstance(
                self.n_jobs, numbers.Integral) or self.n_jobs == 0 or self.n_jobs < -1):
            raise ValueError(f"n_jobs={self.n_jobs!r} must be None, -1 or a positive integer")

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

    def fit(self, X, y, groups=None, sample_weight=None) -> FeatureClassifier:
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
        sample_weight : array_like of shape (n_samples,) or (n_samples, n_labels), optional
            Weights of the rows in the tree ensembles' fits: one column for every label, or
            one column per label (e.g.
            :func:`~rotorfault.models.context.context_balance_weights`, which make each
            label independent of the records' context).  The label powerset is fitted with
            the product of its labels' columns (the weight of the combination when the
            labels are independent given the context).  The calibration and the tuned
            threshold (its accuracy or F1, and the false-alarm cap) weigh the held-out rows
            the same way: ``max_false_alarm_rate`` then bounds the weighted share of
            negatives that alarm.

        Returns
        -------
        self
        """
        self._check_params()
        X = validate_data(self, X, ensure_all_finite="allow-nan" if self.allow_nan else True,
                          dtype=np.float64)
        self._single_ = np.asarray(y).ndim == 1
        y = self._validate_y(y)
        if y.shape[0] != X.shape[0]:
            raise ValueError(f"X has {X.shape[0]} rows but Y has {y.shape[0]}")
        if X.shape[0] < 10:
            raise ValueError(f"need at least 10 training records, got n_samples = {X.shape[0]}")
        n_labels = y.shape[1]
        weights = _check_sample_weight(sample_weight, y.shape)
        if weights is not None:
            _check_class_weights(weights, y)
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
        self.powerset_labels_ = (_powerset_labels(y) if self.label_powerset
                                 else np.zeros(0, dtype=int))
        self.powerset_estimators_ = []
        self.powerset_diverged_ = False
        if self.n_folds > 1:
            thresholds = self._fit_folds(X, y, g, split_seed, rng, weights)
        else:
            thresholds = self._fit_split(X, y, g, split_seed, rng, weights)
        self.thresholds_ = thresholds
        self.n_iter_ = np.array([max(getattr(e, "n_iter_", 0) for e in
                                     (est if isinstance(est, list) else [est]))
                                 for est in self.estimators_])
        return self

    def _label_weight(self, w: np.ndarray | None, k: int) -> np.ndarray | None:
        """Row weights of label ``k``'s ensembles (-1: the powerset's), None if unweighted."""
        if w is None:
            return None
        if k >= 0:
            return w[:, k]
        prod = np.prod(w[:, self.powerset_labels_], axis=1)
        if not prod.mean() > 0:
            raise ValueError("sample_weight: no row has a positive weight for every label of "
                             "the label powerset")
        return prod / prod.mean()

    def _ensemble(self, seed: int, powerset: bool = False) -> HistGradientBoostingClassifier:
        """A label's tree ensemble, or the powerset's (regularised at least
        :data:`~.label_powerset.POWERSET_MIN_L2`)."""
        l2 = max(self.l2_regularization, POWERSET_MIN_L2) if powerset else self.l2_regularization
        return HistGradientBoostingClassifier(
            max_iter=self.max_iter, learning_rate=self.learning_rate,
            max_leaf_nodes=self.max_leaf_nodes, l2_regularization=l2,
            early_stopping=False, random_state=seed)

    def _fit_split(self, X, y, groups, split_seed, rng, weights=None) -> np.ndarray:
        """One validation split: ensembles on the rest, calibration and threshold on it."""
        if groups is None:
            idx_fit, idx_val = train_test_split(np.arange(X.shape[0]),
                                                test_size=self.validation_fraction,
                                                random_state=split_seed)
        else:
            idx_fit, idx_val = next(GroupShuffleSplit(
                n_splits=1, test_size=self.validation_fraction,
                random_state=split_seed).split(X, groups=groups))
        everything = np.arange(X.shape[0])
        tasks, split_ok = [], []
        for k in range(y.shape[1]):
            yk = y[:, k]
            seed = rng.randint(2**31 - 1)
            ok = np.unique(yk[idx_fit]).size == 2 and np.unique(yk[idx_val]).size == 2
            split_ok.append(ok)
            # one class only in a split: fit on everything, no calibration possible
            tasks.append(_Task(seed, yk, idx_fit if ok else everything,
                               idx_val if ok else idx_val[:0],
                               weight=self._label_weight(weights, k)))
        if self.powerset_labels_.size:
            tasks.append(_Task(rng.randint(2**31 - 1),
                               _combination_code(y[:, self.powerset_labels_]), idx_fit, idx_val,
                               n_marginals=self.powerset_labels_.size,
                               weight=self._label_weight(weights, -1)))
        fitted = self._fit_tasks(X, tasks)
        self.estimators_ = [member for member, _ in fitted[:y.shape[1]]]
        self._drop_diverged_powerset(X, tasks[y.shape[1]:], fitted[y.shape[1]:])
        self.powerset_estimators_ = ([member for member, _ in fitted[y.shape[1]:]]
                                     if self.powerset_labels_.size else [])
        joint = {int(k): fitted[-1][1][:, j] for j, k in enumerate(self.powerset_labels_)}
        self.calibrators_ = []
        thresholds = np.full(y.shape[1], 0.5)
        for k in range(y.shape[1]):
            if not split_ok[k]:
                self.calibrators_.append(None)
                continue
            raw = fitted[k][1] if k not in joint else 0.5 * (fitted[k][1] + joint[k])
            wk = self._label_weight(weights, k)
            thresholds[k] = self._calibrate(raw, y[idx_val, k],
                                            None if wk is None else wk[idx_val])
        return thresholds

    def _drop_diverged_powerset(self, X: np.ndarray, tasks: list[_Task],
                                fitted: list[tuple]) -> None:
        """Leave the powerset out (no powerset labels) where one of its fitted ensembles
        fits its own rows worse than the combinations' frequencies do (weighted log-loss, by
        more than 0.1 %; a fit that learned nothing, on a handful of rows, equals them): a
        diverged boosting (see :data:`~.label_powerset.POWERSET_MIN_L2`), whose marginals
        would only add noise to each label's score.  A ``ConvergenceWarning`` and
        ``powerset_diverged_`` say so; each label's own ensemble then decides, as without
        ``label_powerset``."""
        for task, (member, _) in zip(tasks, fitted):
            if isinstance(member, numbers.Integral) or task.rows.size == 0:
                continue                                # one combination: nothing fitted
            fit_loss, prior_loss = _own_row_losses(member, X[task.rows],
                                                   task.target[task.rows],
                                                   None if task.weight is None
                                                   else task.weight[task.rows])
            if not fit_loss <= (1.0 + 1e-3) * prior_loss:   # worse than learning nothing
                warnings.warn(
                    f"the label powerset's trees fit their own training rows worse than the "
                    f"combinations' frequencies (log-loss {fit_loss:.3g} against "
                    f"{prior_loss:.3g}): left out, each label's own ensemble decides",
                    ConvergenceWarning, stacklevel=4)
                self.powerset_diverged_ = True
                self.powerset_labels_ = np.zeros(0, dtype=int)
                return

    def _fit_tasks(self, X: np.ndarray, tasks: list[_Task]) -> list[tuple]:
        """Fit every task's ensemble (``n_jobs`` threads, each tree ensemble on
        :data:`TREE_THREADS`): ``(member, held-out scores)`` per task, in order.  The seeds
        are drawn before, so the model does not depend on ``n_jobs``."""
        def run(task: _Task) -> tuple:
            target = task.target[task.rows]
            if np.unique(target).size < 2:          # one class: a constant member
                member = float(target[0]) if task.n_marginals == 0 else int(target[0])
            else:
                ensemble = self._ensemble(task.seed, powerset=task.n_marginals > 0)
                if task.weight is not None:     # bins found unweighted (binned_trees)
                    ensemble = QuantileBinnedTrees(ensemble)
                weight = None if task.weight is None else task.weight[task.rows]
                with threadpool_limits(TREE_THREADS, user_api="openmp"):
                    member = ensemble.fit(X[task.rows], target, sample_weight=weight)
            with threadpool_limits(TREE_THREADS, user_api="openmp"):
                return member, _member_scores(member, X[task.held], task.n_marginals)

        if self.n_jobs in (None, 1) or len(tasks) < 2:
            return [run(t) for t in tasks]
        return Parallel(n_jobs=self.n_jobs, prefer="threads")(delayed(run)(t) for t in tasks)

    def _calibrate(self, raw: np.ndarray, y: np.ndarray, weight: np.ndarray | None = None
                   ) -> float:
        """Append the calibrator fitted on held-out scores ``raw`` of labels ``y`` (rows
        weighted by ``weight``) and return the label's threshold (0.5 untuned)."""
        cal = (None if self.calibration is None
               else _fit_calibrator(self.calibration, raw, y, weight))
        self.calibrators_.append(cal)
        if not self.tune_thresholds:
            return 0.5
        p = raw if cal is None else _apply_calibrator(cal, raw)
        return _best_threshold(p, y, self.threshold_metric, self.max_false_alarm_rate,
                               weight)

    def _fit_folds(self, X, y, groups, split_seed, rng, weights=None) -> np.ndarray:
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
        outs = [np.flatnonzero(fold == f) for f in range(self.n_folds)]
        rests = [np.flatnonzero(fold != f) for f in range(self.n_folds)]
        tasks, owner = [], []
        for k in range(y.shape[1]):
            if np.unique(y[:, k]).size < 2:                  # a constant label
                continue
            for f in range(self.n_folds):
                tasks.append(_Task(rng.randint(2**31 - 1), y[:, k], rests[f], outs[f],
                                   weight=self._label_weight(weights, k)))
                owner.append(k)
        if self.powerset_labels_.size:
            code = _combination_code(y[:, self.powerset_labels_])
            for f in range(self.n_folds):
                tasks.append(_Task(rng.randint(2**31 - 1), code, rests[f], outs[f],
                                   n_marginals=self.powerset_labels_.size,
                                   weight=self._label_weight(weights, -1)))
                owner.append(-1)
        n_fold_tasks = len(tasks)
        if not self.fold_ensembles:             # one ensemble per model on every record
            everything, nothing = np.arange(X.shape[0]), np.zeros(0, dtype=int)
            for task, k in list(zip(tasks, owner))[::self.n_folds]:
                tasks.append(_Task(rng.randint(2**31 - 1), task.target, everything, nothing,
                                   n_marginals=task.n_marginals, weight=task.weight))
                owner.append(k)
        fitted = self._fit_tasks(X, tasks)
        powerset = [i for i, k in enumerate(owner) if k < 0]
        self._drop_diverged_powerset(X, [tasks[i] for i in powerset],
                                     [fitted[i] for i in powerset])
        raws = {k: np.empty(X.shape[0]) for k in set(owner) if k >= 0}
        members: dict[int, list] = {k: [] for k in raws}
        joint = {int(k): np.empty(X.shape[0]) for k in self.powerset_labels_}
        for i, (task, k, (member, scores)) in enumerate(zip(tasks, owner, fitted)):
            keep = self.fold_ensembles or i >= n_fold_tasks
            if k >= 0:
                members[k] += [member] if keep else []
                raws[k][task.held] = scores
            elif self.powerset_labels_.size:
                self.powerset_estimators_ += [member] if keep else []
                for j, label in enumerate(self.powerset_labels_):
                    joint[int(label)][task.held] = scores[:, j]
        self.estimators_ = [members[k] if k in members else float(y[0, k])
                            for k in range(y.shape[1])]
        self.calibrators_ = []
        thresholds = np.full(y.shape[1], 0.5)
        for k in range(y.shape[1]):
            if k not in raws:
                self.calibrators_.append(None)
                continue
            raw = raws[k] if k not in joint else 0.5 * (raws[k] + joint[k])
            thresholds[k] = self._calibrate(raw, y[:, k], self._label_weight(weights, k))
        return thresholds

    def _proba_one(self, k: int, X: np.ndarray, joint: dict[int, np.ndarray]) -> np.ndarray:
        est = self.estimators_[k]
        if isinstance(est, float):                      # constant label seen in training
            return np.full(X.shape[0], est)
        members = est if isinstance(est, list) else [est]
        raw = np.mean([_member_scores(m, X, 0) for m in members], axis=0)
        if k in joint:
            raw = 0.5 * (raw + joint[k])
        cal = self.calibrators_[k]
        return raw if cal is None else _apply_calibrator(cal, raw)

    def _powerset_proba(self, X: np.ndarray) -> dict[int, np.ndarray]:
        """The powerset's marginal per powerset label: the mean over its ensembles."""
        labels = self.powerset_labels_
        if labels.size == 0 or not self.powerset_estimators_:
            return {}
        marginal = np.mean([_member_scores(m, X, labels.size)
                            for m in self.powerset_estimators_], axis=0)
        return {int(k): marginal[:, j] for j, k in enumerate(labels)}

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
            joint = self._powerset_proba(X)
            return np.column_stack([self._proba_one(k, X, joint)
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


@dataclass(frozen=True)
class _Task:
    """One tree ensemble to fit: its seed, the target column (0/1, or combination codes
    with ``n_marginals`` powerset labels), the rows it is fitted on and those it scores
    (held out: the validation split or its fold)."""

    seed: int
    target: np.ndarray
    rows: np.ndarray
    held: np.ndarray
    n_marginals: int = 0
    weight: np.ndarray | None = None        # per-row weights over every row (None: equal)


def _check_sample_weight(sample_weight, shape: tuple[int, int]) -> np.ndarray | None:
    """``(n_samples, n_labels)`` weights from ``sample_weight`` of shape ``(n,)`` or
    ``(n, n_labels)``: finite, non-negative, each label's column with a positive sum."""
    if sample_weight is None:
        return None
    w = np.asarray(sample_weight, dtype=float)
    n, n_labels = shape
    if w.shape == (n,):
        w = np.repeat(w[:, None], n_labels, axis=1)
    if w.shape != (n, n_labels):
        raise ValueError(f"sample_weight must have shape ({n},) or ({n}, {n_labels}), got "
                         f"{np.shape(sample_weight)}")
    if not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError("sample_weight must be finite and non-negative")
    if np.any(w.sum(axis=0) <= 0):
        raise ValueError("sample_weight sums to zero for a label: no row would be fitted")
    return w


def _check_class_weights(w: np.ndarray, y: np.ndarray) -> None:
    """Each class a label has must keep a positive weight (else its ensemble would fit a
    constant without saying so)."""
    for k in range(y.shape[1]):
        for c in np.unique(y[:, k]):
            if not w[y[:, k] == c, k].sum() > 0:
                raise ValueError(f"sample_weight gives label {k}'s class {int(c)} no weight")


def _member_scores(member, X: np.ndarray, n_marginals: int) -> np.ndarray:
    """A member's scores on ``X``: P(label = 1), or the powerset's marginals."""
    if X.shape[0] == 0:
        return np.zeros((0, n_marginals)) if n_marginals else np.zeros(0)
    if n_marginals:
        return _powerset_marginals(member, X, n_marginals)
    if isinstance(member, float):
        return np.full(X.shape[0], member)
    return member.predict_proba(X)[:, 1]
