"""Context-only AUC, context cells and the weights that balance labels inside them; the
feature model's sample weights and the quantile-binned trees they use."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.exceptions import NotFittedError

from rotorfault.models import FeatureClassifier
from rotorfault.models.binned_trees import QuantileBinnedTrees, quantile_thresholds
from rotorfault.models.context import (
    context_auc,
    context_balance_weights,
    context_cells,
    context_frame,
    context_summary,
    row_balance_weights,
)
from rotorfault.models.thresholds import _metric_threshold, _neyman_pearson_threshold


def _meta(n: int, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    return pd.DataFrame({"preset": rng.choice(["lab", "seed001"], n),
                         "fluid": rng.integers(0, 2, n),
                         "speed_ratio": rng.uniform(0.3, 2.2, n),
                         "speed_rpm": rng.uniform(1000, 9000, n)})


def test_cells_split_each_preset_and_medium_by_speed_ratio_then_speed():
    meta = _meta(1280)
    cells = context_cells(meta, n_bins=4)
    assert np.unique(cells).size == 64              # 2 presets x 2 media x 4 x 4 bins
    for c in np.unique(cells):
        rows = meta[cells == c]
        assert rows["preset"].nunique() == 1 and rows["fluid"].nunique() == 1
    lab_dry = meta[(meta["preset"] == "lab") & (meta["fluid"] == 0)]
    bins = cells[lab_dry.index] - cells[lab_dry.index].min()
    counts = np.bincount(bins)
    assert counts.max() - counts.min() <= 1                 # quantile bins: equal counts
    ratio, rpm = lab_dry["speed_ratio"].to_numpy(), lab_dry["speed_rpm"].to_numpy()
    # a higher ratio bin holds only faster-turning records against their critical...
    assert ratio[bins // 4 == 0].max() < ratio[bins // 4 == 3].min()
    # ...and inside one ratio bin a higher speed bin only faster ones
    inside = bins // 4 == 1
    assert rpm[inside & (bins % 4 == 0)].max() < rpm[inside & (bins % 4 == 3)].min()
    # default: about 40 records a cell, 2 to 8 bins per axis
    assert np.unique(context_cells(meta)).size == sum(
        int(np.clip(round(np.sqrt(len(g) / 40)), 2, 8)) ** 2
        for _, g in meta.groupby(["preset", "fluid"]))


def test_bad_cells_input_is_refused():
    with pytest.raises(ValueError, match="speed_ratio"):
        context_cells(_meta(8).drop(columns="speed_ratio"))
    with pytest.raises(ValueError, match="n_bins"):
        context_cells(_meta(8), n_bins=0)
    bad = _meta(8)
    bad.loc[0, "speed_ratio"] = np.nan
    with pytest.raises(ValueError, match="finite"):
        context_cells(bad)
    with pytest.raises(ValueError, match="DataFrame"):
        context_frame(np.zeros((3, 3)))


def test_weights_give_every_cell_the_overall_prevalence():
    rng = np.random.default_rng(1)
    cells = rng.integers(0, 6, 3000)
    p_cell = np.array([0.1, 0.3, 0.5, 0.6, 0.8, 0.9])      # a label that depends on the cell
    y = np.column_stack([rng.uniform(size=3000) < p_cell[cells],
                         rng.uniform(size=3000) < 0.5]).astype(int)
    w = context_balance_weights(y, cells, smoothing=0.0)
    assert w.shape == y.shape and np.allclose(w.mean(axis=0), 1.0)
    for k in range(2):
        overall = y[:, k].mean()
        for c in range(6):
            rows = cells == c
            assert np.average(y[rows, k], weights=w[rows, k]) == pytest.approx(overall)
        assert np.average(y[:, k], weights=w[:, k]) == pytest.approx(overall)
    assert w[:, 1].std() < 0.2 * w[:, 0].std()             # an independent label: near 1
    # smoothing pulls a cell of few rows towards weight 1
    small = np.array([0, 0, 1, 1, 1, 1, 1, 1, 1, 1])
    labels = np.array([1, 1, 0, 0, 0, 0, 1, 1, 0, 1])[:, None]
    raw = context_balance_weights(labels, small, smoothing=0.0)
    smooth = context_balance_weights(labels, small, smoothing=10.0)
    assert np.abs(smooth - 1).max() < np.abs(raw - 1).max()


def test_bad_weight_input_is_refused():
    with pytest.raises(ValueError, match="0/1"):
        context_balance_weights(np.array([[2], [0]]), np.array([0, 1]))
    with pytest.raises(ValueError, match="cells"):
        context_balance_weights(np.array([[1], [0]]), np.array([0]))
    with pytest.raises(ValueError, match="cells"):
        context_balance_weights(np.array([[1], [0]]), np.array([0.5, 1.0]))
    with pytest.raises(ValueError, match="smoothing"):
        context_balance_weights(np.array([[1], [0]]), np.array([0, 1]), smoothing=-1)


def test_context_auc_sees_a_confounded_label_and_the_weights_remove_it():
    meta = _meta(600, seed=2)
    rng = np.random.default_rng(3)
    fast = meta["speed_ratio"].to_numpy() > 1.2
    labels = pd.DataFrame({"confounded": (rng.uniform(size=600) < np.where(fast, 0.8, 0.25)
                                          ).astype(int),
                           "independent": rng.integers(0, 2, 600)})
    auc = context_auc(meta, labels)
    assert auc["confounded"] > 0.7 and abs(auc["independent"] - 0.5) < 0.06
    w = context_balance_weights(labels.to_numpy(), context_cells(meta))
    weighted = context_auc(meta, labels, sample_weight=w)
    assert weighted["confounded"] < 0.6
    with pytest.raises(ValueError, match="sample_weight"):
        context_auc(meta, labels, sample_weight=w[:, :1])
    with pytest.raises(ValueError, match="folds"):
        context_auc(meta, labels, folds=1)


def test_copies_of_a_record_share_a_fold_or_their_context_gives_their_label_away():
    """Training twins share their record's context exactly: split apart by the folds, the
    held-out copy's label is known from its record's, and a label the context does not
    decide reads as decided.  Grouped, it does not."""
    meta = _meta(300, seed=4)
    labels = pd.DataFrame({"independent": np.random.default_rng(5).integers(0, 2, 300)})
    copies = meta.loc[meta.index.repeat(3)].reset_index(drop=True)
    copied = labels.loc[labels.index.repeat(3)].reset_index(drop=True)
    groups = np.repeat(np.arange(300), 3)
    assert context_auc(copies, copied)["independent"] > 0.7
    assert abs(context_auc(copies, copied, groups=groups)["independent"] - 0.5) < 0.08
    summary = context_summary(copies, copied, balanced=True, groups=groups)
    assert abs(summary["weighted"]["independent"] - 0.5) < 0.08
    with pytest.raises(ValueError, match="groups"):
        context_auc(copies, copied, groups=groups[:10])


def test_binned_trees_split_as_an_unweighted_ensemble_does():
    rng = np.random.default_rng(4)
    X = rng.standard_normal((600, 6))
    X[::9, 2] = np.nan
    X[:, 5] = rng.integers(0, 4, 600)                       # few distinct values: midpoints
    y = (X[:, 0] + 0.5 * rng.standard_normal(600) > 0).astype(int)
    Xt = rng.standard_normal((200, 6))
    Xt[::7, 2] = np.nan
    plain = HistGradientBoostingClassifier(max_iter=30, random_state=0).fit(X, y)
    binned = QuantileBinnedTrees(HistGradientBoostingClassifier(max_iter=30, random_state=0)
                                 ).fit(X, y)
    np.testing.assert_array_equal(plain.predict_proba(Xt), binned.predict_proba(Xt))
    assert quantile_thresholds(X[:, 5]).tolist() == [0.5, 1.5, 2.5]
    assert quantile_thresholds(np.full(5, 3.0)).size == 0
    assert quantile_thresholds(rng.standard_normal(2000)).size == 254
    with pytest.raises(ValueError, match="1-D"):
        quantile_thresholds(X)
    with pytest.raises(ValueError, match="max_bins"):
        quantile_thresholds(X[:, 0], max_bins=1)
    with pytest.raises(ValueError, match="shape"):
        binned.predict_proba(Xt[:, :3])


def test_weighted_thresholds_equal_repeated_rows():
    rng = np.random.default_rng(5)
    p, y = rng.uniform(size=200), rng.integers(0, 2, 200)
    w = rng.integers(1, 4, 200).astype(float)
    p_rep, y_rep = np.repeat(p, w.astype(int)), np.repeat(y, w.astype(int))
    assert _metric_threshold(p, y, "accuracy", w) == _metric_threshold(p_rep, y_rep,
                                                                      "accuracy")
    assert _metric_threshold(p, y, "f1", w) == _metric_threshold(p_rep, y_rep, "f1")
    for alpha in (0.05, 0.1, 0.3):
        assert (_neyman_pearson_threshold(p, y, alpha, w)
                == _neyman_pearson_threshold(p_rep, y_rep, alpha))
        assert _neyman_pearson_threshold(p, y, alpha, np.ones(200)) == \
            _neyman_pearson_threshold(p, y, alpha)


def _confounded(n: int, rng, prevalence=(0.15, 0.85)):
    """A weak real signal x1 of the label and a context column x0 that shifts its
    prevalence."""
    context = rng.integers(0, 2, n)
    y = (rng.uniform(size=n) < np.where(context == 1, prevalence[1], prevalence[0])
         ).astype(int)
    X = np.column_stack([context + 0.05 * rng.standard_normal(n),
                         y + 0.7 * rng.standard_normal(n), rng.standard_normal(n)])
    return X, y, context


def test_weights_keep_a_context_shortcut_out_of_the_feature_model():
    rng = np.random.default_rng(7)
    X, y, context = _confounded(1500, rng)
    w = context_balance_weights(y[:, None], context, smoothing=0.0)
    kw = dict(max_iter=40, n_folds=3, fold_ensembles=False, random_state=0)
    plain = FeatureClassifier(**kw).fit(X, y[:, None])
    balanced = FeatureClassifier(**kw).fit(X, y[:, None], sample_weight=w)
    # the same rows in either context: what the context alone adds to the probability
    probe = np.column_stack([np.zeros(400), rng.standard_normal(400), np.zeros(400)])
    lifted = probe.copy()
    lifted[:, 0] = 1.0
    shift = {name: float(np.mean(m.predict_proba(lifted)[:, 0] - m.predict_proba(probe)[:, 0]))
             for name, m in (("plain", plain), ("balanced", balanced))}
    # (seeds 6-8: 0.34-0.55 plain, 0.03-0.15 balanced)
    assert shift["plain"] > 0.25 and abs(shift["balanced"]) < 0.3 * shift["plain"]
    # both still read the real signal
    for m in (plain, balanced):
        hi, lo = probe.copy(), probe.copy()
        hi[:, 1], lo[:, 1] = 2.0, -1.0
        assert np.mean(m.predict_proba(hi)[:, 0] - m.predict_proba(lo)[:, 0]) > 0.2


def test_unit_weights_give_the_unweighted_model_and_bad_weights_are_refused():
    rng = np.random.default_rng(7)
    X, y, _ = _confounded(400, rng)
    Y = np.column_stack([y, rng.integers(0, 2, 400)])
    kw = dict(max_iter=20, n_folds=2, label_powerset=True, random_state=0)
    plain = FeatureClassifier(**kw).fit(X, Y)
    unit = FeatureClassifier(**kw).fit(X, Y, sample_weight=np.ones(400))
    np.testing.assert_allclose(unit.predict_proba(X), plain.predict_proba(X), atol=1e-12)
    np.testing.assert_array_equal(unit.thresholds_, plain.thresholds_)
    clf = FeatureClassifier(max_iter=5)
    with pytest.raises(ValueError, match="shape"):
        clf.fit(X, Y, sample_weight=np.ones((400, 3)))
    with pytest.raises(ValueError, match="non-negative"):
        clf.fit(X, Y, sample_weight=-np.ones(400))
    with pytest.raises(ValueError, match="zero"):
        clf.fit(X, Y, sample_weight=np.column_stack([np.ones(400), np.zeros(400)]))


def test_cells_do_not_depend_on_the_records_order_and_keep_equal_speeds_together():
    base = pd.DataFrame({"preset": ["lab"] * 400, "fluid": [0] * 400,
                         "speed_ratio": np.repeat([0.5, 0.9, 1.3, 1.8], 100),
                         "speed_rpm": np.tile([1000.0, 2000.0], 200)})
    cells = context_cells(base, n_bins=3)
    order = np.random.default_rng(8).permutation(400)
    shuffled = context_cells(base.iloc[order].reset_index(drop=True), n_bins=3)
    np.testing.assert_array_equal(shuffled, cells[order])
    same = base.groupby(["speed_ratio", "speed_rpm"]).indices
    assert all(np.unique(cells[rows]).size == 1 for rows in same.values())
    # no critical: the speed alone
    nocrit = base.assign(speed_ratio=np.nan)
    assert np.unique(context_cells(nocrit, n_bins=2)).size == 2
    with pytest.raises(ValueError, match="finite"):
        context_cells(base.assign(speed_ratio=[np.nan] + [1.0] * 399))
    with pytest.raises(ValueError, match="fluid"):
        context_cells(base.assign(fluid=0.5))


def test_row_weights_follow_their_records_whatever_the_rows():
    meta = _meta(300, seed=9).assign(record_id=np.arange(100, 400))
    rng = np.random.default_rng(10)
    meta["looseness"] = (rng.uniform(size=300) < np.where(meta["speed_ratio"] > 1, 0.7, 0.2)
                         ).astype(int)
    rows = np.concatenate([meta["record_id"].to_numpy()] * 2)     # two SNR copies
    rows = rows[rng.permutation(rows.size)]
    w = row_balance_weights(meta, rows, ["looseness"])
    per_record = row_balance_weights(meta, meta["record_id"].to_numpy(), ["looseness"])
    lookup = dict(zip(meta["record_id"], per_record[:, 0], strict=True))
    np.testing.assert_array_equal(w[:, 0], [lookup[r] for r in rows])
    with pytest.raises(ValueError, match="no metadata"):
        row_balance_weights(meta, [1, 2], ["looseness"])


def test_bad_context_auc_and_summary_input_is_refused():
    meta = _meta(50)
    labels = pd.DataFrame({"a": np.arange(50) % 2})
    with pytest.raises(ValueError, match="0/1"):
        context_auc(meta, labels.assign(a=2))
    with pytest.raises(ValueError, match="non-negative"):
        context_auc(meta, labels, sample_weight=-np.ones((50, 1)))
    with pytest.raises(ValueError, match="sequence"):
        context_auc(meta, labels, speed_columns="speed_rpm")
    with pytest.raises(ValueError, match="seed"):
        context_auc(meta, labels, seed=-1)
    with pytest.raises(ValueError, match="balanced"):
        context_summary(meta, labels, balanced="no")


def test_binned_trees_refuse_what_they_cannot_bin():
    X = np.random.default_rng(11).standard_normal((50, 2))
    y = (X[:, 0] > 0).astype(int)
    trees = QuantileBinnedTrees(HistGradientBoostingClassifier(max_iter=5))
    with pytest.raises(NotFittedError):
        trees.predict_proba(X)
    with pytest.raises(ValueError, match="finite"):
        trees.fit(np.where(X > 2, np.inf, X), y)
    with pytest.raises(ValueError, match="HistGradientBoostingClassifier"):
        QuantileBinnedTrees("trees")
    # the ensemble's own number of bins
    few = QuantileBinnedTrees(HistGradientBoostingClassifier(max_iter=5, max_bins=8)).fit(X, y)
    assert all(t.size <= 7 for t in few.thresholds_)


def test_weighted_fits_are_deterministic_and_every_class_keeps_weight():
    rng = np.random.default_rng(12)
    X, y, context = _confounded(600, rng)
    Y = np.column_stack([y, rng.integers(0, 2, 600)])
    w = context_balance_weights(Y, context)
    for folds in (1, 3):
        kw = dict(max_iter=15, n_folds=folds, label_powerset=True, random_state=3)
        a = FeatureClassifier(**kw).fit(X, Y, sample_weight=w)
        b = FeatureClassifier(**kw).fit(X, Y, sample_weight=w)
        np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))
        plain = FeatureClassifier(**kw).fit(X, Y)
        assert not np.array_equal(a.predict_proba(X), plain.predict_proba(X))
    starved = np.ones((600, 2))
    starved[Y[:, 0] == 1, 0] = 0.0
    with pytest.raises(ValueError, match="class 1 no weight"):
        FeatureClassifier(max_iter=5).fit(X, Y, sample_weight=starved)
    apart = np.ones((600, 2))
    apart[: 300, 0] = apart[300:, 1] = 0.0             # no row weighs for both labels
    Y2 = np.column_stack([np.arange(600) % 2, (np.arange(600) // 2) % 2])
    with pytest.raises(ValueError, match="powerset"):
        FeatureClassifier(max_iter=5, label_powerset=True).fit(X, Y2, sample_weight=apart)
