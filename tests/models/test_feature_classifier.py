"""FeatureClassifier: scikit-learn conformance, learning coexisting faults, determinism,
bad input."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError
from sklearn.utils.estimator_checks import parametrize_with_checks

from rotorfault.features.dataset import dataset_features
from rotorfault.models import FeatureClassifier, multilabel_report
from rotorfault.models.thresholds import _neyman_pearson_threshold
from rotorfault.simulate.config import parse_config
from rotorfault.simulate.dataset import generate_dataset
from rotorfault.simulate.labels import FAULT_LABELS

#: Generic checks that feed multiclass or string targets: this estimator is 0/1 per label.
_NOT_APPLICABLE = {
    "check_estimators_dtypes": "uses a 3-class target; labels are 0/1 per fault",
    "check_classifier_data_not_an_array": "uses a 3-class target; labels are 0/1 per fault",
    "check_classifiers_classes": "uses string class names; labels are 0/1 per fault",
    "check_fit2d_1feature": "uses a 3-class target; labels are 0/1 per fault",
    "check_sample_weights_pandas_series": "uses 1/2 targets; labels are 0/1 per fault",
    "check_sample_weights_shape": "uses 1/2 targets; labels are 0/1 per fault",
    "check_sample_weights_not_overwritten": "uses 1/2 targets; labels are 0/1 per fault",
    "check_sample_weights_not_an_array": "uses 1/2 targets; labels are 0/1 per fault",
    # a repeated row is a row of its own in the validation split or the folds, so a weight
    # of 2 and a duplicate differ there (our own weight tests check what weights do)
    "check_sample_weight_equivalence_on_dense_data": "repeated rows fall into other splits",
}


@parametrize_with_checks([FeatureClassifier(max_iter=20, random_state=0),
                          # (thresholds at 0.5: the generic checks expect predict to be
                          # the argmax of predict_proba)
                          FeatureClassifier(max_iter=10, n_folds=3, tune_thresholds=False,
                                            random_state=0),
                          FeatureClassifier(max_iter=10, n_folds=2, tune_thresholds=False,
                                            label_powerset=True, random_state=0)],
                         expected_failed_checks=lambda est: _NOT_APPLICABLE)
def test_sklearn_conformance(estimator, check):
    check(estimator)


@pytest.fixture(scope="module")
def fault_data(tmp_path_factory):
    """Two independently seeded small datasets (train / held-out seed) and their features."""
    base = {"name": "clf", "n_records": 160, "shard_size": 160, "presets": ["lab"],
            "max_attempts": 3, "record": {"duration_s": 0.5, "fs_hz": 5000.0},
            "speed": {"ratio": [0.4, 1.3]}, "overrides": {"transient_s": 0.6}}
    out = {}
    for split, seed in (("train", 1), ("test", 2)):
        ds = generate_dataset(tmp_path_factory.mktemp(split), parse_config({**base,
                                                                           "seed": seed}))
        feats = dataset_features(ds, snr_db=30.0)
        meta = ds.metadata.set_index("record_id").loc[feats["record_id"]]
        X = feats.drop(columns=["record_id", "snr_db"]).assign(fluid=meta["fluid"].to_numpy())
        out[split] = (X, meta[list(FAULT_LABELS)].to_numpy())
    return out


def test_learns_coexisting_faults_well_above_chance_on_a_held_out_seed(fault_data):
    """Measured on this set (160 + 160 lab records, 30 dB, labels balanced inside speed
    bands): exact match 0.43 (chance 1/16); F1 unbalance 0.89, rub 0.96, looseness 0.72
    (ROC-AUC 0.91: no longer read off the speed, since looseness records are now spread over
    the bands like the others); the crack is hard to see here (ROC-AUC 0.70) because
    fault-grade unbalance and speeds away from omega_c / 2 hide its 2X, as physics.md 3.5
    warns."""
    X, Y = fault_data["train"]
    Xt, Yt = fault_data["test"]
    clf = FeatureClassifier(max_iter=200, allow_nan=True, random_state=0).fit(X, Y)
    report = multilabel_report(Yt, clf.predict(Xt), clf.predict_proba(Xt),
                               label_names=clf.label_names_)
    assert report["exact_match"] > 0.25                 # chance: 1/16
    per_label = report["per_label"].set_index("label")
    for label in ("unbalance", "rub", "looseness"):
        assert per_label.loc[label, "f1"] > (0.65 if label == "looseness" else 0.8)
        assert per_label.loc[label, "roc_auc"] > 0.85
    assert clf.label_names_ == list(FAULT_LABELS)
    assert list(clf.feature_names_in_) == list(X.columns)


def test_predict_proba_shape_range_and_thresholds(fault_data):
    X, Y = fault_data["train"]
    clf = FeatureClassifier(max_iter=50, allow_nan=True, random_state=0).fit(X, Y)
    p = clf.predict_proba(X.iloc[:7])
    assert p.shape == (7, 4) and np.all((p >= 0) & (p <= 1))
    assert clf.thresholds_.shape == (4,) and np.all((clf.thresholds_ > 0) &
                                                     (clf.thresholds_ <= 1))
    np.testing.assert_array_equal(clf.predict(X.iloc[:7]),
                                  (p >= clf.thresholds_).astype(int))


def test_same_seed_same_model_other_seed_other_split(fault_data):
    X, Y = fault_data["train"]
    a = FeatureClassifier(max_iter=30, allow_nan=True, random_state=3).fit(X, Y)
    b = FeatureClassifier(max_iter=30, allow_nan=True, random_state=3).fit(X, Y)
    c = FeatureClassifier(max_iter=30, allow_nan=True, random_state=4).fit(X, Y)
    np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))
    assert not np.array_equal(a.predict_proba(X), c.predict_proba(X))


def test_bad_input_gives_clear_errors():
    rng = np.random.default_rng(0)
    X = rng.standard_normal((60, 5))
    Y = np.column_stack([X[:, 0] > 0, X[:, 1] > 0]).astype(int)
    with pytest.raises(NotFittedError):
        FeatureClassifier().predict(X)
    clf = FeatureClassifier(max_iter=10, random_state=0).fit(X, Y)
    with pytest.raises(ValueError, match="X has 4 features, but FeatureClassifier is expecting 5"):
        clf.predict(X[:, :4])
    Xn = X.copy()
    Xn[3, 2] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        clf.predict(Xn)
    with pytest.raises(ValueError, match="0/1 labels"):
        FeatureClassifier(max_iter=10).fit(X, Y * 2)
    with pytest.raises(ValueError, match="calibration='platt' is not one of"):
        FeatureClassifier(calibration="platt").fit(X, Y)
    with pytest.raises(ValueError, match="X has 60 rows but Y has 59"):
        FeatureClassifier(max_iter=10).fit(X, Y[:-1])
    assert FeatureClassifier(max_iter=10, allow_nan=True).fit(Xn, Y).predict(Xn).shape == (60, 2)


def test_multilabel_report_breakdowns():
    yt = np.array([[1, 0], [0, 1], [1, 1], [0, 0]])
    yp = np.array([[1, 0], [0, 0], [1, 1], [0, 0]])
    r = multilabel_report(yt, yp, groups={"fluid": np.array([0, 0, 1, 1])},
                          label_names=["crack", "rub"])
    assert r["exact_match"] == 0.75 and r["hamming_loss"] == pytest.approx(1 / 8)
    assert r["by_fluid"].loc[0, "exact_match"] == 0.5 and r["by_fluid"].loc[1, "exact_match"] == 1
    assert r["combinations"].loc["rub", "none"] == 1
    with pytest.raises(ValueError, match="0/1 matrix"):
        multilabel_report([[2, 0]], [[1, 0]])


def test_feature_ranking_names_the_physical_evidence(fault_data):
    """Measured top features: crack -> x_amp_2x_um, fullspec_bw_fw_2x; rub -> y_band_high,
    x_nonsync_rel (the harmonics and non-synchronous lines of contact), poincare_dispersion;
    looseness -> y_ptp_um, y_phase_2x_rel_deg, y_vel_1x_mm_s (vertical; no longer the speed,
    now that its records are balanced over the speed bands); unbalance -> the 1X orbit."""
    from rotorfault.models import feature_ranking

    X, Y = fault_data["train"]
    Xt, Yt = fault_data["test"]
    clf = FeatureClassifier(max_iter=100, allow_nan=True, random_state=0).fit(X, Y)
    ranking = feature_ranking(clf, Xt, Yt, n_repeats=1, top=4)
    assert set(ranking["label"]) == set(clf.label_names_)
    assert (ranking.groupby("label")["importance"].max() > 0).all()
    top = ranking.groupby("label")["feature"].apply(list)
    assert any("_2x" in f for f in top["crack"])                       # the crack's 2X
    assert any(k in f for f in top["rub"]                              # harmonics, non-sync
               for k in ("_3x", "_4x", "_5x", "2x3x", "_2x", "band_high", "nonsync"))
    assert "speed_hz" not in top["looseness"]                          # no speed shortcut
    assert any(f.startswith("y_") for f in top["looseness"])           # vertical


def _weak_and_strong_labels(n: int, separation: float, n_train: int):
    """A weakly separable label (its feature shifted by ``separation`` sd) and a perfectly
    separable one; ``(X_train, X_test, Y_train, Y_test)``."""
    rng = np.random.default_rng(3)
    y_weak = rng.integers(0, 2, n)
    X = np.column_stack([y_weak * separation + rng.normal(size=n), rng.normal(size=(n, 3))])
    Y = np.column_stack([y_weak, (X[:, 1] > 0).astype(int)])
    return X[:n_train], X[n_train:], Y[:n_train], Y[n_train:]


def test_accuracy_thresholds_call_fewer_false_positives_on_a_weak_label():
    """F1-tuned thresholds on a barely separable label call most records positive; the
    default accuracy-tuned ones do not, and score better per label."""
    Xtr, Xte, Ytr, Yte = _weak_and_strong_labels(1200, 0.4, 800)
    acc = FeatureClassifier(max_iter=40, random_state=0).fit(Xtr, Ytr)
    f1 = FeatureClassifier(max_iter=40, random_state=0, threshold_metric="f1").fit(Xtr, Ytr)
    fp = {name: np.mean(m.predict(Xte)[Yte[:, 0] == 0, 0]) for name, m in
          (("accuracy", acc), ("f1", f1))}
    assert fp["f1"] > fp["accuracy"] + 0.1
    hit = {name: np.mean(m.predict(Xte)[:, 0] == Yte[:, 0]) for name, m in
           (("accuracy", acc), ("f1", f1))}
    assert hit["accuracy"] >= hit["f1"]
    with pytest.raises(ValueError, match="threshold_metric"):
        FeatureClassifier(threshold_metric="auc").fit(Xtr, Ytr)


def test_false_alarm_cap_bounds_a_weak_labels_alarms_and_spares_a_strong_one():
    """``max_false_alarm_rate`` raises a weakly separable label's threshold until few of its
    negatives are called (on held-out records too), and leaves a well separated label, whose
    accuracy threshold already calls fewer, as it was."""
    Xtr, Xte, Ytr, Yte = _weak_and_strong_labels(3000, 0.6, 2000)
    rng = np.random.default_rng(4)
    base = FeatureClassifier(max_iter=40, n_folds=3, random_state=0).fit(Xtr, Ytr)
    capped = FeatureClassifier(max_iter=40, n_folds=3, random_state=0,
                               max_false_alarm_rate=0.05).fit(Xtr, Ytr)

    def false_alarms(m, k):
        return np.mean(m.predict(Xte)[Yte[:, k] == 0, k])

    assert false_alarms(base, 0) > 0.2                 # the accuracy optimum alarms often
    assert false_alarms(capped, 0) < 0.08
    assert capped.thresholds_[0] > base.thresholds_[0]
    assert capped.thresholds_[1] == base.thresholds_[1]    # already below the cap
    # on the scores it is chosen on, the cap is the lowest threshold within the rate
    p = rng.uniform(size=200)
    y = np.r_[np.zeros(100, int), np.ones(100, int)]
    t = _neyman_pearson_threshold(p, y, 0.05)
    negatives = np.sort(p[y == 0])[::-1]
    assert np.sum((p >= t) & (y == 0)) == 5 and negatives[5] < t <= negatives[4]
    assert _neyman_pearson_threshold(p, np.ones(200, int), 0.05) == 0.0
    assert _neyman_pearson_threshold(p, y, 1.0) == 0.0         # every alarm allowed: no bound
    loose = FeatureClassifier(max_iter=40, n_folds=3, random_state=0,
                              max_false_alarm_rate=1.0).fit(Xtr, Ytr)
    np.testing.assert_array_equal(loose.thresholds_, base.thresholds_)
    with pytest.raises(ValueError, match="needs tune_thresholds"):
        FeatureClassifier(max_false_alarm_rate=0.05, tune_thresholds=False).fit(Xtr, Ytr)
    for bad in (0.0, 1.5, -0.1, True, "5%"):
        with pytest.raises(ValueError, match="max_false_alarm_rate"):
            FeatureClassifier(max_false_alarm_rate=bad).fit(Xtr, Ytr)


def test_grouped_validation_split_keeps_a_records_rows_together(monkeypatch):
    """Rows of one record (e.g. two probe planes) never straddle the fit / validation split:
    the calibration then never sees a twin of a row it was fitted on."""
    import sklearn.model_selection as ms

    rng = np.random.default_rng(5)
    X1 = rng.normal(size=(200, 3))
    Y1 = (X1[:, 0] > 0).astype(int)
    X = np.vstack([X1, X1 + 0.01 * rng.normal(size=X1.shape)])
    Y = np.concatenate([Y1, Y1])
    groups = np.concatenate([np.arange(200), np.arange(200)])
    seen = {}
    real = ms.GroupShuffleSplit.split

    def spy(self, X, y=None, groups=None):
        for fit_idx, val_idx in real(self, X, y, groups):
            seen["split"] = (fit_idx, val_idx)
            yield fit_idx, val_idx

    monkeypatch.setattr(ms.GroupShuffleSplit, "split", spy)
    FeatureClassifier(max_iter=20, random_state=0).fit(X, Y, groups=groups)
    fit_idx, val_idx = seen["split"]
    assert not set(groups[fit_idx]) & set(groups[val_idx])
    with pytest.raises(ValueError, match="groups must have shape"):
        FeatureClassifier(max_iter=5).fit(X, Y, groups=groups[:10])


def test_cross_fitting_holds_each_group_out_of_exactly_one_member(monkeypatch):
    """With n_folds = k, each label has k ensembles; every group of rows is left out of
    exactly one of them (its fold), never split across folds, and the fold plan is the same
    for every label."""
    from sklearn.ensemble import HistGradientBoostingClassifier

    rng = np.random.default_rng(7)
    n = 150
    groups = np.repeat(np.arange(n), 2)                   # two rows per record
    x = rng.normal(size=n)
    X = np.column_stack([groups.astype(float), np.repeat(x, 2) + 0.01 * rng.normal(size=2 * n)])
    Y = np.column_stack([np.repeat(x > 0, 2), np.repeat(rng.integers(0, 2, n), 2)]).astype(int)
    trained_on = []
    real_fit = HistGradientBoostingClassifier.fit

    def spy(self, X, y, *args, **kw):
        trained_on.append(set(np.asarray(X)[:, 0].astype(int)))
        return real_fit(self, X, y, *args, **kw)

    monkeypatch.setattr(HistGradientBoostingClassifier, "fit", spy)
    clf = FeatureClassifier(max_iter=15, n_folds=4, random_state=0).fit(X, Y, groups=groups)
    assert [len(e) for e in clf.estimators_] == [4, 4] and len(trained_on) == 8
    for members in (trained_on[:4], trained_on[4:]):
        left_out = [set(range(n)) - m for m in members]
        assert sorted(len(s) for s in left_out) == [37, 37, 38, 38]      # folds of groups
        assert set().union(*left_out) == set(range(n))                # each group once
        assert sum(len(s) for s in left_out) == n
    assert trained_on[:4] == trained_on[4:]                # one fold plan for every label
    p = clf.predict_proba(X)
    assert p.shape == (2 * n, 2) and np.all((p >= 0) & (p <= 1))
    assert np.mean(clf.predict(X)[:, 0] == Y[:, 0]) > 0.9
    # a fold plan needs at least k groups
    with pytest.raises(ValueError, match="n_folds=4 needs at least"):
        FeatureClassifier(max_iter=5, n_folds=4).fit(X[:12], Y[:12],
                                                     groups=np.repeat([0, 1, 2], 4))
    with pytest.raises(ValueError, match="n_folds=0 must be an integer"):
        FeatureClassifier(n_folds=0).fit(X, Y)


def test_cross_fitted_thresholds_vary_less_with_the_seed_than_one_split():
    """The threshold of a weak label rests on every record's out-of-fold prediction instead
    of a fifth of them: over six seeds it moves less, and the held-out accuracy with it."""
    rng = np.random.default_rng(11)
    n = 1000
    y = rng.integers(0, 2, n)
    X = np.column_stack([0.8 * y + rng.normal(size=n), rng.normal(size=(n, 2))])
    Xtr, Xte, ytr, yte = X[:700], X[700:], y[:700], y[700:]
    acc = {}
    for k in (1, 5):
        acc[k] = [np.mean(FeatureClassifier(max_iter=30, n_folds=k, random_state=s)
                          .fit(Xtr, ytr).predict(Xte) == yte) for s in range(6)]
    assert np.std(acc[5]) < np.std(acc[1])
    assert np.mean(acc[5]) >= np.mean(acc[1]) - 0.005


def test_a_model_saved_before_cross_fitting_loads_as_one_split():
    import pickle

    rng = np.random.default_rng(0)
    X = rng.normal(size=(80, 3))
    Y = (X[:, :2] > 0).astype(int)
    clf = FeatureClassifier(max_iter=10, random_state=0).fit(X, Y)
    expected = clf.predict_proba(X)
    for name in ("n_folds", "label_powerset", "powerset_labels_", "powerset_estimators_",
                 "max_false_alarm_rate"):
        del clf.__dict__[name]                           # as an older version pickled it
    old = pickle.loads(pickle.dumps(clf))
    assert old.get_params()["n_folds"] == 1 and old.get_params()["label_powerset"] is False
    assert old.get_params()["max_false_alarm_rate"] is None
    np.testing.assert_array_equal(old.predict_proba(X), expected)


def _exclusive_faults(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Two faults that never occur together: one column says "a fault", one weakly which."""
    c = rng.integers(0, 3, n)                       # none, the first alone, the second alone
    Y = np.column_stack([c == 1, c == 2]).astype(int)
    X = np.column_stack([Y.sum(axis=1) + 0.35 * rng.normal(size=n),
                         0.6 * (Y[:, 0] - Y[:, 1]) + rng.normal(size=n), rng.normal(size=n)])
    return X, Y


def test_label_powerset_learns_which_combinations_never_occur():
    """Per-label ensembles call both of two never-coexisting faults on up to 9 % of the records
    (measured: 0.5 %, 3.1 %, 9.2 % over these three seeds); the powerset's marginals know the
    combination is absent from training and call it on at most 0.3 % (measured 0.3 %, 0.1 %,
    0.0 % with its trees regularised at POWERSET_MIN_L2; 0.1 % at most unregularised)."""
    both = {False: [], True: []}
    for seed in range(3):
        rng = np.random.default_rng(seed)
        (Xtr, Ytr), (Xte, Yte) = _exclusive_faults(1500, rng), _exclusive_faults(3000, rng)
        for joint in (False, True):
            clf = FeatureClassifier(max_iter=40, random_state=0, label_powerset=joint)
            pred = clf.fit(Xtr, Ytr).predict(Xte)
            both[joint].append(np.mean(pred.sum(axis=1) == 2))
            assert np.mean(pred == Yte) > 0.75
    assert max(both[True]) <= 0.004
    assert sum(both[False]) > 10 * sum(both[True]) + 0.01


def test_label_powerset_leaves_out_a_rare_label_and_cross_fits_with_the_folds():
    """A label whose rarer class is under POWERSET_MIN_SHARE stays out of the powerset (a
    multiclass fit over nearly empty combinations diverges); with n_folds = k the powerset
    has k ensembles, and its marginal is the summed probability of the combinations."""
    from rotorfault.models.label_powerset import POWERSET_MIN_SHARE, _powerset_marginals

    rng = np.random.default_rng(4)
    X, Y2 = _exclusive_faults(600, rng)
    rare = (rng.random(600) < 0.5 * POWERSET_MIN_SHARE).astype(int)
    Y = np.column_stack([Y2, rare])
    clf = FeatureClassifier(max_iter=10, n_folds=3, random_state=0, label_powerset=True)
    clf.fit(X, Y)
    assert clf.powerset_labels_.tolist() == [0, 1]
    assert len(clf.powerset_estimators_) == 3
    for member in clf.powerset_estimators_:
        assert set(member.classes_.tolist()) == {0, 1, 2}       # codes 1*a + 2*b; never 3
        marg = _powerset_marginals(member, X[:50], 2)
        proba = member.predict_proba(X[:50])
        np.testing.assert_allclose(marg[:, 0], proba[:, list(member.classes_).index(1)])
        np.testing.assert_allclose(marg[:, 1], proba[:, list(member.classes_).index(2)])
    p = clf.predict_proba(X)
    assert p.shape == (600, 3) and np.all((p >= 0) & (p <= 1))
    # one label left: no powerset (it would be the label itself)
    one = FeatureClassifier(max_iter=10, random_state=0, label_powerset=True)
    assert one.fit(X, np.column_stack([Y2[:, 0], rare])).powerset_labels_.size == 0
    assert one.powerset_estimators_ == []
    with pytest.raises(ValueError, match="label_powerset must be True or False"):
        FeatureClassifier(label_powerset="yes").fit(X, Y)


def test_label_powerset_trees_are_regularised_and_the_labels_keep_theirs():
    """The powerset's multiclass trees use at least POWERSET_MIN_L2 (weighted, on the study's
    table with its twins, the unregularised fit diverged: weighted log-loss 0.53 at
    iteration 20, 12.4 at 100); the per-label trees keep ``l2_regularization`` as given,
    weighted (binned) or not."""
    from rotorfault.models.label_powerset import POWERSET_MIN_L2

    rng = np.random.default_rng(8)
    X, Y = _exclusive_faults(400, rng)
    weights = np.exp(rng.normal(0.0, 0.5, (400, 2)))

    def l2_of(member):
        return (member.estimator_ if hasattr(member, "estimator_") else member).l2_regularization

    for l2, sample_weight in ((0.0, None), (0.0, weights), (3.0, weights)):
        clf = FeatureClassifier(max_iter=10, random_state=0, label_powerset=True,
                                l2_regularization=l2).fit(X, Y, sample_weight=sample_weight)
        assert clf.powerset_estimators_
        assert all(l2_of(m) == max(l2, POWERSET_MIN_L2) for m in clf.powerset_estimators_)
        members = [m for est in clf.estimators_ for m in (est if isinstance(est, list) else [est])]
        assert members and all(l2_of(m) == l2 for m in members)


def test_label_powerset_is_deterministic_and_off_by_default():
    rng = np.random.default_rng(6)
    X, Y = _exclusive_faults(400, rng)
    a, b = (FeatureClassifier(max_iter=10, random_state=3, label_powerset=True).fit(X, Y)
            for _ in range(2))
    np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))
    plain = FeatureClassifier(max_iter=10, random_state=3).fit(X, Y)
    assert plain.label_powerset is False and plain.powerset_labels_.size == 0
    assert not np.array_equal(plain.predict_proba(X), a.predict_proba(X))


def test_fitting_on_several_threads_gives_the_same_model():
    """The ensembles' seeds are drawn before they are fitted, so n_jobs changes only how
    long the fit takes (one split, cross-fitting, with and without the powerset)."""
    rng = np.random.default_rng(8)
    X, Y = _exclusive_faults(300, rng)
    for params in ({}, {"n_folds": 3}, {"n_folds": 3, "label_powerset": True},
                   {"label_powerset": True}):
        one, two = (FeatureClassifier(max_iter=10, random_state=1, n_jobs=jobs, **params)
                    .fit(X, Y) for jobs in (None, 2))
        np.testing.assert_array_equal(one.predict_proba(X), two.predict_proba(X))
        np.testing.assert_array_equal(one.thresholds_, two.thresholds_)
    for bad in (0, -2, 1.5, True):
        with pytest.raises(ValueError, match="n_jobs="):
            FeatureClassifier(n_jobs=bad).fit(X, Y)


def test_refit_after_cross_fitting_keeps_the_out_of_fold_calibration():
    """fold_ensembles=False refits one ensemble per label (and one powerset) on every record:
    the calibration and thresholds rest on the same out-of-fold scores as with the k
    ensembles (the fold seeds are the same), the model is about k times smaller, and it
    predicts as well."""
    import pickle

    rng = np.random.default_rng(9)
    (X, Y), (Xte, Yte) = _exclusive_faults(900, rng), _exclusive_faults(900, rng)
    kept, refit = (FeatureClassifier(max_iter=20, n_folds=4, label_powerset=True,
                                     fold_ensembles=keep, random_state=2).fit(X, Y)
                   for keep in (True, False))
    assert [len(m) for m in kept.estimators_] == [4, 4] and len(kept.powerset_estimators_) == 4
    assert [len(m) for m in refit.estimators_] == [1, 1]
    assert len(refit.powerset_estimators_) == 1
    np.testing.assert_array_equal(kept.thresholds_, refit.thresholds_)
    assert len(pickle.dumps(refit)) < 0.4 * len(pickle.dumps(kept))
    acc = {name: np.mean(m.predict(Xte) == Yte) for name, m in
           (("kept", kept), ("refit", refit))}
    assert acc["refit"] > acc["kept"] - 0.03 and acc["refit"] > 0.75
    with pytest.raises(ValueError, match="fold_ensembles must be True or False"):
        FeatureClassifier(fold_ensembles=None).fit(X, Y)


@pytest.mark.parametrize("n_folds", [1, 3])
def test_a_diverged_label_powerset_is_left_out_with_a_warning(monkeypatch, n_folds):
    """A powerset whose trees fit their own rows worse than the combinations' frequencies
    (boosting that diverged: here a learning rate of 30 on its multiclass trees) is left out
    with a ConvergenceWarning: the model is then the one fitted without ``label_powerset``,
    prediction for prediction.  One that converged is kept and not flagged."""
    from sklearn.exceptions import ConvergenceWarning

    from rotorfault.models.label_powerset import _own_row_losses

    rng = np.random.default_rng(9)
    X, Y = _exclusive_faults(600, rng)
    kw = dict(max_iter=20, n_folds=n_folds, random_state=0)
    plain = FeatureClassifier(**kw).fit(X, Y)
    kept = FeatureClassifier(label_powerset=True, **kw).fit(X, Y)
    assert not kept.powerset_diverged_ and kept.powerset_labels_.tolist() == [0, 1]
    for member in kept.powerset_estimators_:
        fit_loss, prior_loss = _own_row_losses(member, X, Y[:, 0] + 2 * Y[:, 1], None)
        assert fit_loss < 0.7 * prior_loss
    real = FeatureClassifier._ensemble

    def diverging(self, seed, powerset=False):
        ensemble = real(self, seed, powerset)
        return ensemble.set_params(learning_rate=30.0) if powerset else ensemble

    monkeypatch.setattr(FeatureClassifier, "_ensemble", diverging)
    with pytest.warns(ConvergenceWarning, match="label powerset's trees fit their own"):
        dropped = FeatureClassifier(label_powerset=True, **kw).fit(X, Y)
    assert dropped.powerset_diverged_ and dropped.powerset_labels_.size == 0
    assert dropped.powerset_estimators_ == []
    np.testing.assert_array_equal(dropped.predict_proba(X), plain.predict_proba(X))
    np.testing.assert_array_equal(dropped.thresholds_, plain.thresholds_)


def test_recall_thresholds_spend_the_alarm_budget_on_every_label():
    """``threshold_metric='recall'`` is the Neyman-Pearson detector: each label's threshold is
    the lowest within ``max_false_alarm_rate``.  A weakly separable label, whose accuracy
    optimum alarms more than the budget, gets the capped threshold it had; a separable one
    whose accuracy optimum alarms less gets a lower threshold, more recall and false alarms
    near the budget on held-out records."""
    rng = np.random.default_rng(12)
    n = 5000
    y = np.column_stack([rng.integers(0, 2, n), rng.random(n) < 0.15]).astype(int)
    X = np.column_stack([0.6 * y[:, 0] + rng.normal(size=n),          # weak
                         2.0 * y[:, 1] + rng.normal(size=n)])         # rarer, separable
    Xtr, Xte, Ytr, Yte = X[:3000], X[3000:], y[:3000], y[3000:]
    kw = dict(max_iter=30, n_folds=3, random_state=0, max_false_alarm_rate=0.1)
    acc = FeatureClassifier(**kw).fit(Xtr, Ytr)
    rec = FeatureClassifier(threshold_metric="recall", **kw).fit(Xtr, Ytr)
    assert rec.thresholds_[0] == acc.thresholds_[0]
    assert rec.thresholds_[1] < acc.thresholds_[1]
    pa, pr = acc.predict(Xte), rec.predict(Xte)
    recall = [np.mean(p[Yte[:, 1] == 1, 1]) for p in (pa, pr)]
    false_alarms = [np.mean(p[Yte[:, 1] == 0, 1]) for p in (pa, pr)]
    assert recall[1] > recall[0] + 0.15              # measured 0.48 -> 0.75
    assert false_alarms[0] < 0.05 < false_alarms[1] < 0.13     # 0.016 -> 0.101
    with pytest.raises(ValueError, match="needs max_false_alarm_rate"):
        FeatureClassifier(threshold_metric="recall").fit(Xtr, Ytr)
