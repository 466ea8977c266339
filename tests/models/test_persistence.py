"""Saving and loading models: round trip, model card, refusal of tampered or foreign files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from rotorfault.models import FeatureClassifier, ModelFileError, load, read_card, save


@pytest.fixture(scope="module")
def fitted():
    rng = np.random.default_rng(0)
    X = rng.standard_normal((120, 6))
    Y = np.column_stack([X[:, 0] > 0, X[:, 1] + X[:, 2] > 0, X[:, 3] > 1,
                         X[:, 4] < 0]).astype(int)
    return FeatureClassifier(max_iter=30, random_state=0).fit(X, Y), X


def test_round_trip_gives_identical_predictions_and_a_card(fitted, tmp_path):
    clf, X = fitted
    path = save(clf, tmp_path / "model", metrics={"exact_match": 0.9},
                data_fingerprint="abc123")
    back = load(path)
    np.testing.assert_array_equal(back.predict_proba(X), clf.predict_proba(X))
    np.testing.assert_array_equal(back.predict(X), clf.predict(X))
    card = read_card(path)
    assert card["label_names"] == ["unbalance", "crack", "rub", "looseness"]
    assert card["metrics"]["exact_match"] == 0.9
    assert card["training_data_fingerprint"] == "abc123"
    assert card["n_features"] == 6 and len(card["thresholds"]) == 4


def test_a_label_powerset_model_round_trips(fitted, tmp_path):
    _, X = fitted
    Y = np.column_stack([X[:, 0] > 0, X[:, 1] > 0]).astype(int)
    clf = FeatureClassifier(max_iter=10, n_folds=2, label_powerset=True,
                            random_state=0).fit(X, Y)
    assert len(clf.powerset_estimators_) == 2
    back = load(save(clf, tmp_path / "model"))
    assert back.powerset_labels_.tolist() == [0, 1]
    np.testing.assert_array_equal(back.predict_proba(X), clf.predict_proba(X))


def test_tampered_model_file_is_refused(fitted, tmp_path):
    path = save(fitted[0], tmp_path / "model")
    blob = (path / "model.skops").read_bytes()
    (path / "model.skops").write_bytes(blob[:-10] + b"0123456789")
    with pytest.raises(ModelFileError, match="checksum"):
        load(path)


def test_model_from_another_version_is_refused(fitted, tmp_path):
    path = save(fitted[0], tmp_path / "model")
    card = json.loads((path / "card.json").read_text())
    card["rotorfault_version"] = "0.0.1"
    (path / "card.json").write_text(json.dumps(card))
    with pytest.raises(ModelFileError, match="saved by rotorfault 0.0.1"):
        load(path)


def test_not_a_model_and_unfitted_model(tmp_path):
    with pytest.raises(ModelFileError, match="not a rotorfault model"):
        load(tmp_path)
    with pytest.raises(ModelFileError, match="fitted"):
        save(FeatureClassifier(), tmp_path / "m")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "keep.txt").write_text("x")
    X = np.random.default_rng(1).standard_normal((30, 2))
    clf = FeatureClassifier(max_iter=5).fit(X, (X[:, 0] > 0).astype(int))
    with pytest.raises(ModelFileError, match="refusing to replace"):
        save(clf, tmp_path / "other")
    assert (tmp_path / "other" / "keep.txt").exists()
