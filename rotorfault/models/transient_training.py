"""Train and evaluate the transient model: a :class:`FeatureClassifier` on the run-up features
of :mod:`~rotorfault.features.transient` (the API behind the transient step of
``rotorfault run``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..features.transient import MODEL_COLUMNS, dataset_transient_features
from ..simulate.dataset import Dataset, load_dataset
from .feature_classifier import FeatureClassifier
from .metrics import multilabel_report
from .training import draw_snrs, feature_design

#: Card ``kind`` of a transient model (``rotorfault score`` reads run-ups with it).
TRANSIENT_KIND = "transient"
#: Columns the transient model reads: the transient features and the known medium.
TRANSIENT_INPUTS = (*MODEL_COLUMNS, "fluid")
def _transient_dataset(data: str | Path | Dataset) -> Dataset:
    ds = data if isinstance(data, Dataset) else load_dataset(data)
    if not ds.transient:
        raise ValueError(f"{ds.path} is not a transient dataset")
    if ds.good.size == 0:
        raise ValueError(f"{ds.path} has no good records")
    return ds


def transient_design(ds: Dataset, *, snr_db=None, probe: str = "disk", ids=None
                     ) -> tuple[pd.DataFrame, np.ndarray, pd.DataFrame]:
    """Model inputs (:data:`TRANSIENT_INPUTS`), 0/1 labels and metadata rows of the good
    records of a transient dataset (``snr_db``: one value or one per record)."""
    ds = _transient_dataset(ds)
    feats = dataset_transient_features(ds, probe=probe, snr_db=snr_db, ids=ids)
    X, Y, meta = feature_design(ds, feats)
    return X[list(TRANSIENT_INPUTS)], Y, meta


def train_transient_model(data: str | Path | Dataset, *, snr_range=(0.0, 40.0),
                          seed: int = 0, probe: str = "disk",
                          features: pd.DataFrame | None = None,
                          **params) -> tuple[FeatureClassifier, dict]:
    """Fit a :class:`FeatureClassifier` on the transient features of every good record of a
    transient dataset, each record at an SNR drawn uniformly from ``snr_range`` (dB; None:
    clean).

    Parameters
    ----------
    data : Dataset or path
        A transient dataset.
    snr_range : (float, float) or None
        Training SNR range (dB).
    seed : int
        Seed of the SNR draw and of the model.
    probe : str
        Probe plane (``disk`` or ``journal``).
    features : pandas.DataFrame, optional
        A precomputed table of :func:`transient_design`'s inputs with ``record_id`` (then
        ``snr_range`` is not used).
    **params
        :class:`FeatureClassifier` parameters.

    Returns
    -------
    model : FeatureClassifier
    info : dict
        ``n_records``, ``snr_range``, ``data_fingerprint``, ``fs_hz``, ``probe``,
        ``transient`` (the dataset's profile section).
    """
    ds = _transient_dataset(data)
    if features is None:
        X, Y, _ = transient_design(ds, snr_db=draw_snrs(ds, snr_range, seed), probe=probe)
    else:
        if "record_id" not in features:
            raise ValueError("the feature table has no record_id column")
        X, Y, _ = feature_design(ds, features)
        X = X[list(TRANSIENT_INPUTS)]
    params.setdefault("label_names", list(ds.fault_labels))
    model = FeatureClassifier(allow_nan=True, random_state=seed, **params).fit(X, Y)
    info = {"n_records": int(len(X)), "snr_range": list(snr_range) if snr_range else None,
            "data_fingerprint": ds.info["fingerprint"], "fs_hz": ds.fs, "probe": probe,
            "record_duration_s": ds.n_samples / ds.fs, "transient": ds.info["transient"]}
    return model, info


def evaluate_transient_model(model: FeatureClassifier, data: str | Path | Dataset, *,
                             snrs: Sequence[float | None] = (None,), probe: str = "disk"
                             ) -> dict:
    """Scores of a transient model on a transient dataset at each SNR (None: clean).

    Returns
    -------
    report : dict
        :func:`~rotorfault.models.metrics.multilabel_report` over all SNRs together, with
        the breakdowns ``by_snr_db``, ``by_medium``, ``by_preset`` and
        ``label_accuracy_by_snr_db``.
    """
    if not hasattr(model, "thresholds_"):
        raise ValueError("model must be a fitted FeatureClassifier")
    ds = _transient_dataset(data)
    if not snrs:
        raise ValueError("snrs must hold at least one SNR (None: clean)")
    Xs, Ys, metas, snr_col = [], [], [], []
    for snr in snrs:
        X, Y, meta = transient_design(ds, snr_db=snr, probe=probe)
        Xs.append(X)
        Ys.append(Y)
        metas.append(meta)
        snr_col.append(np.full(len(X), "clean" if snr is None else f"{float(snr):g}"))
    X = pd.concat(Xs, ignore_index=True)[list(model.feature_names_in_)]
    Y = np.concatenate(Ys)
    meta = pd.concat(metas)
    groups = {"snr_db": np.concatenate(snr_col),
              "medium": np.where(meta["fluid"].to_numpy() == 1, "fluid", "dry"),
              "preset": meta["preset"].to_numpy()}
    pred, proba = model.predict(X), model.predict_proba(X)
    return multilabel_report(Y, pred, proba, label_names=model.label_names_, groups=groups)


__all__ = ["TRANSIENT_INPUTS", "TRANSIENT_KIND", "evaluate_transient_model",
           "train_transient_model", "transient_design"]
