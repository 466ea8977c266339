"""What a record's context alone says about its labels, and weights that make it say nothing.

A record's *context* is what is known about it besides its vibration: the preset (or
machine) it was drawn from, the medium it runs in, and its speed against its own first
critical.  The generator balances the labels it draws inside every (preset, speed band)
cell, but a fault that cannot be made physically active in a band (a housing lifts only
near the critical, or under large orbits) is relabelled there, so the final labels do
depend on the context, and a model can learn "no looseness below the critical" from the
1X phase instead of from the housing (issue 11, part 3).

- :func:`context_frame`: the context columns of a metadata table;
- :func:`context_auc`: cross-validated ROC-AUC of a classifier on the context alone, per
  label (0.5: the context says nothing), optionally under row weights;
- :func:`context_cells`: a cell per record: preset, medium and quantile bins of the speed
  ratio and of the speed inside them;
- :func:`context_balance_weights`: per-label row weights ``P(y) / P(y | cell)`` under which
  every label has the same prevalence in every cell (the inverse-propensity weights of a
  stratified propensity model), so the weighted training set carries no context shortcut.
"""

from __future__ import annotations

import numbers

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from .binned_trees import QuantileBinnedTrees

#: Context alone must not predict a label: cross-validated ROC-AUC (issue 11's goal).
GOAL_CONTEXT_AUC = 0.6
#: Records per cell that :func:`context_cells` aims at; its bins per speed axis (speed
#: ratio, then speed inside each ratio bin) lie in [MIN_SPEED_BINS, MAX_SPEED_BINS].
RECORDS_PER_CELL = 40
MIN_SPEED_BINS = 2
MAX_SPEED_BINS = 8


def _check_meta(meta: pd.DataFrame, columns) -> None:
    if not isinstance(meta, pd.DataFrame):
        raise ValueError(f"meta must be a DataFrame of record metadata, got "
                         f"{type(meta).__name__}")
    missing = [c for c in columns if c not in meta]
    if missing:
        raise ValueError(f"metadata lacks the context column(s) {', '.join(missing)}")


def _check_labels(labels, n: int) -> None:
    if not isinstance(labels, pd.DataFrame) or len(labels) != n:
        raise ValueError(f"labels must be a DataFrame with one row per record ({n})")
    if not np.all(np.isin(labels.to_numpy(), (0, 1))):
        raise ValueError("labels must hold 0/1 only")


def context_frame(meta: pd.DataFrame, speed_columns=("speed_ratio", "speed_rpm")
                  ) -> pd.DataFrame:
    """The context columns of records: ``speed_columns`` as they are, ``fluid`` (0/1) and
    one 0/1 column per preset after the first (sorted), when there are several.

    Parameters
    ----------
    meta : DataFrame
        Record metadata with ``speed_columns``, ``fluid`` and ``preset``.
    speed_columns : sequence of str
        The speed columns to keep (the speed ratio, the speed in rpm).

    Returns
    -------
    DataFrame of float, one row per row of ``meta``.
    """
    speed_columns = list(speed_columns)
    _check_meta(meta, [*speed_columns, "fluid", "preset"])
    X = pd.DataFrame({c: meta[c].to_numpy(dtype=float) for c in speed_columns})
    X["fluid"] = meta["fluid"].to_numpy(dtype=float)
    presets = meta["preset"].astype(str).to_numpy()
    for preset in sorted(set(presets))[1:]:
        X[f"preset_{preset}"] = (presets == preset).astype(float)
    return X


def context_auc(meta: pd.DataFrame, labels, *, speed_columns=("speed_ratio", "speed_rpm"),
                sample_weight=None, folds: int = 5, seed: int = 0,
                groups=None) -> dict[str, float]:
    """Cross-validated ROC-AUC, per label, of a classifier that sees only the records'
    context (:func:`context_frame`).

    A gradient-boosted tree model per label (``folds``-fold stratified, out-of-fold
    probabilities), so any shape of dependence counts.  With ``sample_weight`` the
    classifiers are fitted and the AUC is computed under those weights: the context's say
    in a weighted training set.

    Parameters
    ----------
    meta : DataFrame
        Record metadata (:func:`context_frame`'s columns), one row per record.
    labels : DataFrame
        0/1 label columns, one row per row of ``meta``.
    speed_columns : sequence of str
    sample_weight : array_like of shape (n, n_labels), optional
        Row weights per label (e.g. :func:`context_balance_weights`).
    folds : int
        Cross-validation folds (>= 2).
    seed : int
    groups : array_like of shape (n,), optional
        Records of one group share a fold (a record and its training twins, which share its
        context exactly: apart, the held-out twin's context would be known by its record's
        label).  Groups of one record each give the folds of no groups.

    Returns
    -------
    dict
        Label name -> AUC (0.5: the context says nothing; NaN for a label with fewer than
        ``folds`` records of a class).
    """
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.metrics import roc_auc_score
    from sklearn.model_selection import StratifiedGroupKFold, StratifiedKFold

    if isinstance(folds, bool) or not isinstance(folds, numbers.Integral) or folds < 2:
        raise ValueError(f"folds={folds!r} must be an integer >= 2")
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or seed < 0:
        raise ValueError(f"seed={seed!r} must be a non-negative integer")
    if isinstance(speed_columns, str):
        raise ValueError("speed_columns must be a sequence of column names, not one string")
    X = context_frame(meta, speed_columns).to_numpy()
    _check_labels(labels, len(meta))
    W = None if sample_weight is None else np.asarray(sample_weight, dtype=float)
    if W is not None and W.shape != labels.shape:
        raise ValueError(f"sample_weight must have shape {labels.shape}, got {W.shape}")
    if W is not None and (not np.all(np.isfinite(W)) or np.any(W < 0)):
        raise ValueError("sample_weight must be finite and non-negative")
    g = None if groups is None else np.asarray(groups)
    if g is not None and g.shape != (len(meta),):
        raise ValueError(f"groups must have shape ({len(meta)},), got {g.shape}")
    if g is not None and np.unique(g).size == g.size:     # one record each: no groups
        g = None
    out = {}
    for k, label in enumerate(labels.columns):
        y = labels[label].to_numpy().astype(int)
        if np.unique(y).size < 2 or np.bincount(y).min() < folds:
            out[str(label)] = float("nan")
            continue
        w = None if W is None else W[:, k]
        p = np.empty(y.size)
        cv = (StratifiedKFold(folds, shuffle=True, random_state=seed) if g is None
              else StratifiedGroupKFold(folds, shuffle=True, random_state=seed))
        for fit_rows, held in cv.split(X, y, g):
            model = HistGradientBoostingClassifier(max_iter=100, learning_rate=0.1,
                                                   max_leaf_nodes=15, random_state=seed)
            if w is not None:                   # bins found unweighted (binned_trees)
                model = QuantileBinnedTrees(model)
            with threadpool_limits(1, user_api="openmp"):   # (see TREE_THREADS)
                model.fit(X[fit_rows], y[fit_rows],
                          sample_weight=None if w is None else w[fit_rows])
                p[held] = model.predict_proba(X[held])[:, 1]
        out[str(label)] = float(roc_auc_score(y, p, sample_weight=w))
    return out


def _quantile_bins(values: np.ndarray, bins: int) -> np.ndarray:
    """Bin of each value among ``bins`` bins of about equal counts; equal values share a bin
    (the rank of the first of them), so the bins do not depend on the records' order."""
    rank = np.searchsorted(np.sort(values), values, side="left")
    return np.minimum(rank * bins // max(values.size, 1), bins - 1)


def context_cells(meta: pd.DataFrame, n_bins: int | None = None) -> np.ndarray:
    """A context cell per record: its preset, its medium, the quantile bin of its speed
    ratio inside that (preset, medium) group and the quantile bin of its speed (rpm) inside
    that speed-ratio bin.

    Both speeds count: whether a loose housing lifts depends on the speed ratio (the
    resonance) and on the speed itself (an unbalance force of a given balance grade grows
    with it), so bins of the ratio alone leave the speed a say.

    Parameters
    ----------
    meta : DataFrame
        Record metadata with ``preset``, ``fluid``, ``speed_ratio`` and ``speed_rpm``, one
        row per record.
    n_bins : int, optional
        Bins per speed axis (equal numbers of records); default ``sqrt(n / 40)`` rounded,
        for ``n`` records in the group (about :data:`RECORDS_PER_CELL` records a cell),
        within [:data:`MIN_SPEED_BINS`, :data:`MAX_SPEED_BINS`].

    Returns
    -------
    ndarray of int, shape (n_records,)
        Cell codes (non-negative; records with equal speeds share a bin, so a code may
        stay unused).  Without a critical (``speed_ratio`` NaN for every record) the
        speed alone is binned.

    Examples
    --------
    >>> meta = pd.DataFrame({"preset": ["lab"] * 8, "fluid": [0, 0, 0, 0, 1, 1, 1, 1],
    ...                      "speed_ratio": [0.5, 0.6, 1.5, 1.6] * 2,
    ...                      "speed_rpm": [900, 1000, 3000, 2000] * 2})
    >>> context_cells(meta, n_bins=2).tolist()
    [0, 1, 3, 2, 4, 5, 7, 6]
    """
    _check_meta(meta, ["preset", "fluid", "speed_ratio", "speed_rpm"])
    if n_bins is not None and (isinstance(n_bins, bool) or not isinstance(
            n_bins, numbers.Integral) or n_bins < 1):
        raise ValueError(f"n_bins={n_bins!r} must be None or an integer >= 1")
    ratio = meta["speed_ratio"].to_numpy(dtype=float)
    rpm = meta["speed_rpm"].to_numpy(dtype=float)
    if np.all(np.isnan(ratio)):        # a machine without a critical: the speed alone
        ratio = np.zeros_like(ratio)
    if not (np.all(np.isfinite(ratio)) and np.all(np.isfinite(rpm))):
        raise ValueError("speed_ratio and speed_rpm must be finite for every record "
                         "(speed_ratio may be missing for every record: no critical)")
    if not np.all(np.isin(meta["fluid"].to_numpy(dtype=float), (0.0, 1.0))):
        raise ValueError("fluid must be 0 or 1 for every record")
    group = pd.factorize(pd.MultiIndex.from_arrays(
        [meta["preset"].astype(str).to_numpy(), meta["fluid"].to_numpy(dtype=int)]),
        sort=True)[0]
    cells = np.empty(len(meta), dtype=np.int64)
    next_code = 0
    for g in range(group.max() + 1 if group.size else 0):
        rows = np.flatnonzero(group == g)
        bins = n_bins or int(np.clip(round(np.sqrt(rows.size / RECORDS_PER_CELL)),
                                     MIN_SPEED_BINS, MAX_SPEED_BINS))
        by_ratio = _quantile_bins(ratio[rows], bins)
        for b in range(bins):
            sub = rows[by_ratio == b]
            cells[sub] = next_code + b * bins + _quantile_bins(rpm[sub], bins)
        next_code += bins * bins
    return cells


def context_balance_weights(labels, cells, *, smoothing: float = 1.0) -> np.ndarray:
    """Per-label row weights under which no label depends on the context cell.

    For label ``k`` and a row of cell ``c`` with label value ``y``, the weight is
    ``P(y_k = y) / P(y_k = y | c)``, the cell's share smoothed by ``smoothing`` pseudo-rows
    at the overall share, then scaled so each label's weights average 1.  The weighted
    label has the same prevalence in every cell that holds both of its classes (exactly,
    without smoothing), and then its overall prevalence stays what it was.  No weight can
    add a class a cell lacks (a cell where no housing lifts): smoothed, its rows keep
    weights near ``P(y)``, and such cells are what is left of the context's say.

    Parameters
    ----------
    labels : array_like of shape (n, n_labels)
        0/1 labels.
    cells : array_like of int, shape (n,)
        The rows' context cells (:func:`context_cells`; rows of one record share one).
    smoothing : float
        Pseudo-rows per cell (>= 0): a cell of few rows gets weights nearer 1.

    Returns
    -------
    ndarray of shape (n, n_labels)

    Examples
    --------
    >>> y = np.array([[1], [1], [1], [0], [1], [0], [0], [0]])
    >>> cells = np.array([0, 0, 0, 0, 1, 1, 1, 1])
    >>> w = context_balance_weights(y, cells, smoothing=0.0)
    >>> [round(float(np.average(y[cells == c, 0], weights=w[cells == c, 0])), 12)
    ...  for c in (0, 1)]
    [0.5, 0.5]
    """
    Y = np.asarray(labels)
    if Y.ndim == 1:
        Y = Y[:, None]
    if Y.ndim != 2 or Y.shape[0] == 0 or not np.all(np.isin(Y, (0, 1))):
        raise ValueError("labels must be a non-empty (n, n_labels) array of 0/1")
    c = np.asarray(cells)
    if c.shape != (Y.shape[0],) or not np.issubdtype(c.dtype, np.integer) or np.any(c < 0):
        raise ValueError(f"cells must be {Y.shape[0]} non-negative integers, one per row")
    if isinstance(smoothing, bool) or not isinstance(smoothing, numbers.Real) or not (
            np.isfinite(smoothing) and smoothing >= 0):
        raise ValueError(f"smoothing={smoothing!r} must be a finite number >= 0")
    Y = Y.astype(int)
    W = np.empty(Y.shape)
    n_cells = int(c.max()) + 1
    size = np.bincount(c, minlength=n_cells).astype(float)
    for k in range(Y.shape[1]):
        overall = Y[:, k].mean()
        positive = np.bincount(c, weights=Y[:, k], minlength=n_cells)
        share = (positive + smoothing * overall) / np.maximum(size + smoothing, 1e-300)
        p_cell = np.where(Y[:, k] == 1, share[c], 1.0 - share[c])
        p_all = np.where(Y[:, k] == 1, overall, 1.0 - overall)
        with np.errstate(divide="ignore", invalid="ignore"):
            w = np.where(p_cell > 0, p_all / p_cell, 0.0)
        W[:, k] = w / w.mean()
    return W


def record_balance_weights(meta: pd.DataFrame, labels: pd.DataFrame) -> np.ndarray:
    """:func:`context_balance_weights` of records over their :func:`context_cells` (the
    weights the feature models train with under ``balance_context``).

    Parameters
    ----------
    meta : DataFrame
        Record metadata, one row per record (``preset``, ``fluid``, ``speed_ratio``,
        ``speed_rpm``).
    labels : DataFrame
        Their 0/1 labels, one column per label.

    Returns
    -------
    ndarray of shape (n_records, n_labels)
    """
    _check_labels(labels, len(meta))
    return context_balance_weights(labels.to_numpy().astype(int), context_cells(meta))


def row_balance_weights(meta: pd.DataFrame, row_records, label_names) -> np.ndarray:
    """:func:`record_balance_weights` of the records behind training rows, one row per
    entry of ``row_records`` (a record may back several rows: its SNR copies, its probe
    planes; each gets the record's weights).  The cells are those of the records the rows
    name, whatever their order.

    Parameters
    ----------
    meta : DataFrame
        Metadata with a ``record_id`` column (or index) covering every id in
        ``row_records``.
    row_records : array_like of int
        The record of each training row.
    label_names : sequence of str
        The label columns of ``meta``.

    Returns
    -------
    ndarray of shape (len(row_records), len(label_names))
    """
    rows = np.asarray(row_records)
    table = meta if meta.index.name == "record_id" else meta.set_index("record_id")
    ids = np.unique(rows)
    missing = np.setdiff1d(ids, table.index.to_numpy())
    if missing.size:
        raise ValueError(f"no metadata for record(s) {missing[:5].tolist()}")
    records = table.loc[ids]
    weights = record_balance_weights(records, records[list(label_names)].astype(int))
    return weights[np.searchsorted(ids, rows)]


def context_summary(meta: pd.DataFrame, labels: pd.DataFrame, *, balanced: bool,
                    seed: int = 0, groups=None) -> dict:
    """The context-only AUC of a training set: ``goal`` (:data:`GOAL_CONTEXT_AUC`),
    ``unweighted`` (label -> AUC) and, with ``balanced``, ``weighted`` (under
    :func:`record_balance_weights`, what the feature models trained on; else None);
    ``groups`` as :func:`context_auc`'s."""
    if not isinstance(balanced, bool):
        raise ValueError(f"balanced must be True or False, got {balanced!r}")
    return {"goal": GOAL_CONTEXT_AUC,
            "unweighted": context_auc(meta, labels, seed=seed, groups=groups),
            "weighted": (context_auc(meta, labels, seed=seed, groups=groups,
                                     sample_weight=record_balance_weights(meta, labels))
                         if balanced else None)}
