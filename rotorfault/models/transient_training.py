"""Train and evaluate the transient model: a :class:`FeatureClassifier` on the run-up features
of :mod:`~rotorfault.features.transient` (the API behind the transient step of
``rotorfault run``)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from ..features.dataset import probe_channels
from ..features.transient import MODEL_COLUMNS, dataset_transient_features
from ..simulate.dataset import Dataset, load_dataset
from ..simulate.visibility import VISIBILITY_FAULTS, fault_dprime, has_visibility
from .feature_classifier import FeatureClassifier
from .metrics import multilabel_report
from .training import feature_design, training_snrs
from .visibility import visibility_report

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


#: Each training run-up enters the transient model this many times, each time at its own SNR
#: drawn from the training range, and once more noise-free (:func:`transient_training_table`).
TRAIN_SNR_DRAWS = 2
#: Whether the training table also holds every run-up noise-free.
TRAIN_CLEAN_COPY = True


def transient_training_table(ds: Dataset, *, snr_range=(0.0, 40.0), seed: int = 0,
                             probe: str = "disk", draws: int = TRAIN_SNR_DRAWS,
                             clean: bool = TRAIN_CLEAN_COPY) -> pd.DataFrame:
    """Training feature table of a transient dataset: every good record ``draws`` times at
    SNRs drawn uniformly from ``snr_range`` (draw ``k`` with seed ``seed + k``) and, with
    ``clean``, once noise-free.

    A run-up's few hundred records are a small training set, and the matched 2X statistic
    (:func:`~rotorfault.features.transient.matched_2x_statistic`) reads the noise, so a model
    that sees each run-up at several noise levels learns how the same crack looks at each: on
    the lab run-ups of ``rotorfault run --config transient`` two draws and a clean copy raised
    the crack ROC AUC at 10 dB on 325 held-out run-ups from 0.79 (one draw) to 0.81 and cut
    its false alarms on clean records from 0.37 to 0.01 (mean of two model seeds).

    Returns
    -------
    table : pandas.DataFrame
        ``record_id``, ``snr_db`` (NaN: clean) and :data:`TRANSIENT_INPUTS` but ``fluid``;
        a record's rows share its ``record_id`` (pass it as ``groups`` to keep them on one
        side of the calibration split).
    """
    ds = _transient_dataset(ds)
    frames = []
    for snr in training_snrs(ds, snr_range, seed, draws=draws, clean=clean):
        feats = dataset_transient_features(ds, probe=probe, snr_db=snr)
        keep = ["record_id", *(c for c in TRANSIENT_INPUTS if c in feats)]
        frames.append(feats[keep].assign(
            snr_db=np.full(len(feats), np.nan) if snr is None else snr))
    return pd.concat(frames, ignore_index=True)


def train_transient_model(data: str | Path | Dataset, *, snr_range=(0.0, 40.0),
                          seed: int = 0, probe: str = "disk",
                          features: pd.DataFrame | None = None,
                          **params) -> tuple[FeatureClassifier, dict]:
    """Fit a :class:`FeatureClassifier` on the transient features of every good record of a
    transient dataset, each record at several SNRs drawn uniformly from ``snr_range`` (dB;
    None: clean) and once clean (:func:`transient_training_table`).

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
        A precomputed table (:func:`transient_training_table`, or any table of the inputs
        with ``record_id``; rows of one record stay on one side of the calibration split);
        then ``snr_range`` is not used.
    **params
        :class:`FeatureClassifier` parameters.

    Returns
    -------
    model : FeatureClassifier
    info : dict
        ``n_records``, ``n_rows`` (records times their SNR copies), ``snr_range``,
        ``data_fingerprint``, ``fs_hz``, ``probe``,
        ``transient`` (the dataset's profile section).
    """
    ds = _transient_dataset(data)
    if features is None:
        features = transient_training_table(ds, snr_range=snr_range, seed=seed, probe=probe)
    if "record_id" not in features:
        raise ValueError("the feature table has no record_id column")
    X, Y, _ = feature_design(ds, features)
    X = X[list(TRANSIENT_INPUTS)]
    params.setdefault("label_names", list(ds.fault_labels))
    params.setdefault("n_jobs", -1)                  # the same model on every core
    model = FeatureClassifier(allow_nan=True, random_state=seed, **params).fit(
        X, Y, groups=features["record_id"].to_numpy())
    info = {"n_records": int(features["record_id"].nunique()), "n_rows": int(len(X)),
            "snr_range": list(snr_range) if snr_range else None,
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
        ``label_accuracy_by_snr_db``; where the dataset carries fault visibilities (the
        transient test set of ``rotorfault run``: one-fault-removed run-up twins,
        :mod:`~rotorfault.simulate.transient_visibility`) also ``visibility``
        (:func:`~rotorfault.models.visibility.visibility_report` over the probe's channels).
    """
    if not hasattr(model, "thresholds_"):
        raise ValueError("model must be a fitted FeatureClassifier")
    ds = _transient_dataset(data)
    if not snrs:
        raise ValueError("snrs must hold at least one SNR (None: clean)")
    Xs, Ys, metas, snr_col, snr_db = [], [], [], [], []
    for snr in snrs:
        X, Y, meta = transient_design(ds, snr_db=snr, probe=probe)
        Xs.append(X)
        Ys.append(Y)
        metas.append(meta)
        snr_col.append(np.full(len(X), "clean" if snr is None else f"{float(snr):g}"))
        snr_db.append(np.full(len(X), np.inf if snr is None else float(snr)))
    X = pd.concat(Xs, ignore_index=True)[list(model.feature_names_in_)]
    Y = np.concatenate(Ys)
    meta = pd.concat(metas)
    groups = {"snr_db": np.concatenate(snr_col),
              "medium": np.where(meta["fluid"].to_numpy() == 1, "fluid", "dry"),
              "preset": meta["preset"].to_numpy()}
    pred, proba = model.predict(X), model.predict_proba(X)
    report = multilabel_report(Y, pred, proba, label_names=model.label_names_, groups=groups)
    if has_visibility(meta):
        channels = probe_channels(ds, probe)
        names = list(model.label_names_)
        snr = np.concatenate(snr_db)
        dprime = {f: fault_dprime(meta, f, snr, channels=channels)
                  for f in VISIBILITY_FAULTS if f in names}
        report["visibility"] = {**visibility_report(Y, pred, names, dprime, snr),
                                "channels": list(channels)}
    return report


__all__ = ["TRAIN_CLEAN_COPY", "TRAIN_SNR_DRAWS", "TRANSIENT_INPUTS", "TRANSIENT_KIND",
           "evaluate_transient_model", "train_transient_model", "transient_design",
           "transient_training_table"]
