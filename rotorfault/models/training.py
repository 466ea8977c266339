"""Train and evaluate the feature model on a generated dataset (the API behind
``rotorfault train`` and ``rotorfault evaluate``)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from .._files import replacing_directory
from ..features.dataset import dataset_features, read_channels
from ..features.wavelet import RULES, denoise_records
from ..simulate.config import SPEED_BANDS  # speed bands of the design and the breakdown
from ..simulate.dataset import Dataset, load_dataset
from ..simulate.harmonic_share import dataset_residual_energy, fault_share
from ..simulate.locked_visibility import fault_dprime_locked, has_locked_visibility
from ..simulate.training_twins import is_twin, twin_groups
from ..simulate.visibility import (
    VISIBILITY_FAULTS,
    fault_dprime,
    fault_dprime_orbit,
    has_orbit_visibility,
    has_visibility,
)
from .context import row_balance_weights
from .feature_classifier import FeatureClassifier
from .metrics import multilabel_report
from .persistence import load, read_card, save
from .share_report import share_report
from .visibility import pod_table, record_kinds, visibility_report
from .waveform_cnn import WaveformCNN, cnn_input_version, cnn_inputs

#: Probe channels the CNN reads.
CNN_CHANNELS = ("disk_x", "disk_y", "journal_x", "journal_y")

#: SNR bins (dB) of the evaluation breakdown.
SNR_BINS = (-np.inf, 5.0, 15.0, 25.0, np.inf)


def feature_design(ds: Dataset, features: pd.DataFrame) -> tuple[pd.DataFrame, np.ndarray,
                                                                 pd.DataFrame]:
    """Model inputs of a dataset's feature table: the features plus the known medium
    (``fluid``), the 0/1 label matrix, and the records' metadata rows."""
    meta = ds.metadata.set_index("record_id").loc[features["record_id"]]
    fluid = meta["fluid"].to_numpy().astype(float) if "fluid" in meta else np.zeros(len(meta))
    X = features.drop(columns=["record_id", "snr_db", "probe"], errors="ignore").assign(
        fluid=fluid)                                            # the medium is known context
    if "probe" in features:           # a machine's probes: which one is known context too
        for name in ds.probes:
            X[f"probe_{name}"] = (features["probe"].to_numpy() == name).astype(float)
    return X, meta[list(ds.fault_labels)].to_numpy().astype(int), meta


def cnn_channels(ds: Dataset) -> tuple[str, ...]:
    """Channels the CNN reads: the presets' disk and journal probes, every probe of a
    machine."""
    if ds.machine is None:
        return CNN_CHANNELS
    return tuple(f"{p}_{c}" for p in ds.probes for c in "xy")


def draw_snrs(ds: Dataset, snr_range, seed: int) -> np.ndarray | None:
    """One SNR (dB) per good record, uniform in ``snr_range`` (None: clean)."""
    if snr_range is None:
        return None
    lo, hi = (float(v) for v in snr_range)
    if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
        raise ValueError(f"snr_range={snr_range} must be two finite numbers, low <= high")
    return np.random.default_rng(seed).uniform(lo, hi, ds.good.size)


#: Whether a feature model's training table also holds every record noise-free.  Measured on
#: the default run (1,012 training records, both probes, 2 model seeds): exact match over all
#: test SNRs 0.326 -> 0.384, on clean test records 0.34-0.39 -> 0.51-0.53, at 10 dB unchanged
#: (0.33-0.38 -> 0.36-0.37); a second SNR draw instead of the clean copy changed nothing.  A
#: model trained only on noisy features has never seen a noise-free one, and treats its empty
#: noise floor as a signature.
TRAIN_CLEAN_COPY = True


def training_snrs(ds: Dataset, snr_range, seed: int, *, draws: int = 1,
                  clean: bool = TRAIN_CLEAN_COPY) -> list[np.ndarray | None]:
    """The SNRs of a training table: ``draws`` sets of one SNR (dB) per good record, uniform
    in ``snr_range`` (set ``k`` from seed ``seed + k``), then, with ``clean``, None (the
    records noise-free).  ``snr_range`` None: ``[None]``."""
    if isinstance(draws, bool) or not isinstance(draws, int | np.integer) or draws < 0:
        raise ValueError(f"draws={draws!r} must be a non-negative integer")
    if snr_range is None:
        return [None]
    if draws == 0 and not clean:
        raise ValueError("a training table needs at least one SNR draw or the clean copy")
    snrs: list[np.ndarray | None] = [draw_snrs(ds, snr_range, seed + k) for k in range(draws)]
    if clean:
        snrs.append(None)
    return snrs


#: Points per revolution of the CNN inputs.
CNN_SAMPLES_PER_REV = 64


def _check_denoise(denoise: str | None) -> None:
    if denoise is not None and denoise not in RULES:
        raise ValueError(f"denoise={denoise!r} is not one of {', '.join(RULES)} (or None)")


def _shared_groups(groups: np.ndarray) -> np.ndarray | None:
    """``groups`` where some rows share one (a record's copies or twins), else None (every
    row its own group: the estimators' plain splits)."""
    return groups if groups.size != np.unique(groups).size else None


def _cnn_design(ds: Dataset, ids: np.ndarray, snrs, n_revs: int = 16,
                denoise: str | None = None) -> tuple[np.ndarray, np.ndarray, pd.DataFrame]:
    meta = ds.metadata.iloc[ids]
    sig = ds.signals(ids, channels=cnn_channels(ds), snr_db=snrs)
    if denoise is not None:
        sig = denoise_records(sig, ds.fs, meta["speed_hz"].to_numpy(), denoise)
    fluid = meta["fluid"].to_numpy() if "fluid" in meta else np.zeros(len(meta))
    X = cnn_inputs(sig, ds.fs, meta["speed_hz"].to_numpy(), fluid,
                   samples_per_rev=CNN_SAMPLES_PER_REV, n_revs=n_revs)
    return X, meta[list(ds.fault_labels)].to_numpy().astype(int), meta


def train_cnn_model(data: str | Path | Dataset, *, snr_range=(0.0, 40.0), seed: int = 0,
                    n_revs: int = 16, denoise: str | None = None, twins: bool = True,
                    **params) -> tuple[WaveformCNN, dict]:
    """Fit a :class:`WaveformCNN` on every good record (inputs from
    :func:`~rotorfault.models.waveform_cnn.cnn_inputs` over the disk and journal probes),
    each at an SNR drawn from ``snr_range``.

    Parameters
    ----------
    data : str, Path or Dataset
        A generated dataset.
    snr_range : (float, float) or None, default (0, 40)
        Measurement-noise SNR range (dB), one draw per record; None: clean.
    seed : int, default 0
        Seeds the SNR draws and the network.
    n_revs : int, default 16
        Revolutions the network reads; every record must hold at least that many.
    denoise : {"universal", "sure", "bayes"}, optional
        Wavelet threshold rule applied to the noisy waveforms first
        (:func:`~rotorfault.features.wavelet.denoise_records`); it is stored with the
        training information and :func:`evaluate_model` applies it again.
    twins : bool, default True
        Train on the dataset's training twins too (if it has any), each with its record on
        one side of the validation split; False: the drawn records only.  Measured on the
        default run (stop 37, 1,012 records + 1,217 twins, seeds 0 / 1), exact match at
        10 dB 0.287 / 0.323 -> 0.315 / 0.315, clean 0.371 / 0.355 -> 0.398 / 0.386, on the
        visible records at 10 dB 0.29 / 0.34 -> 0.42 / 0.39.  (On the inputs of layout 1 the
        twins only silenced its crack calls.)
    **params
        :class:`WaveformCNN` parameters (``width``, ``epochs``, ``patience``, ...).

    Returns
    -------
    model : WaveformCNN
    info : dict
        As :func:`train_feature_model`'s, with ``denoise``.

    Examples
    --------
    >>> model, info = train_cnn_model("data/train", epochs=40)      # doctest: +SKIP
    """
    _check_denoise(denoise)
    if not isinstance(twins, bool):
        raise ValueError(f"twins must be True or False, got {twins!r}")
    ds = data if isinstance(data, Dataset) else load_dataset(data)
    records = ds.metadata["record_id"].to_numpy()[ds.good]
    used = np.ones(ds.good.size, dtype=bool) if twins else ~is_twin(ds.metadata, records)
    ids = ds.good[used]
    snrs = draw_snrs(ds, snr_range, seed)
    X, Y, _ = _cnn_design(ds, ids, None if snrs is None else snrs[used], n_revs, denoise)
    params.setdefault("label_names", list(ds.fault_labels))
    model = WaveformCNN(random_state=seed, **params).fit(
        X, Y, groups=_shared_groups(twin_groups(ds.metadata, records[used])))
    return model, _training_info(ds, ds.metadata.iloc[ids], snr_range, denoise, len(X))


def train_feature_model(data: str | Path | Dataset, *, snr_range=(0.0, 40.0),
                        seed: int = 0, progress: Callable[[int, int], None] | None = None,
                        features: pd.DataFrame | None = None, denoise: str | None = None,
                        columns=None, clean_copy: bool = TRAIN_CLEAN_COPY,
                        balance_context: bool = False,
                        **params) -> tuple[FeatureClassifier, dict]:
    """Fit a :class:`FeatureClassifier` on every good record of a dataset, each record at an
    SNR drawn uniformly from ``snr_range`` (dB; None: clean) and, with ``clean_copy``, once
    more noise-free (:data:`TRAIN_CLEAN_COPY`; the copies of a record stay on one side of
    the calibration split).

    ``features``: a precomputed feature table of the dataset (``rotorfault features``), used
    instead of computing one (``snr_range`` and ``denoise`` are then ignored); a record may
    appear in several rows (e.g. both probe planes), which then stay together in the
    validation split.
    ``denoise``: wavelet threshold rule applied before featurising (as in
    :func:`~rotorfault.features.extract_features`); a scorer applies the same.
    ``columns``: the feature columns the model sees (default: all, plus ``fluid``).
    ``balance_context``: weight the rows per label so that no label depends on the records'
    context cell (preset, medium, speed-ratio bin, speed bin:
    :func:`~rotorfault.models.context.row_balance_weights`); every copy of a record gets the
    record's weights.
    ``params`` go to the classifier; its ensembles are fitted on every core (``n_jobs=-1``)
    unless they say otherwise (the model is the same either way).

    Returns
    -------
    model : FeatureClassifier
    info : dict
        ``n_records`` (distinct records), ``n_rows`` (rows of the training table),
        ``snr_range``, ``clean_copy``, ``data_fingerprint``, ``record_duration_s``,
        ``fs_hz``, ``min_revolutions`` (the fewest revolutions in a training record),
        ``denoise``, ``balance_context``; ``n_twins`` where the dataset has training twins,
        ``powerset_diverged`` where the label powerset was left out
        (:meth:`FeatureClassifier.fit`).
    """
    if not isinstance(balance_context, bool):
        raise ValueError(f"balance_context must be True or False, got {balance_context!r}")
    ds = data if isinstance(data, Dataset) else load_dataset(data)
    if features is not None:
        if "record_id" not in features or not set(features["record_id"]) <= set(ds.good):
            raise ValueError("the feature table does not belong to this dataset (record_id "
                             "column missing or naming records it does not have)")
        feats = features
        snr_range = denoise = clean_copy = None
    else:
        snrs = training_snrs(ds, snr_range, seed, clean=bool(clean_copy))
        done = 0

        def step(d: int, n: int) -> None:      # one bar over every copy
            if progress is not None:
                progress(done + d, len(snrs) * n)

        tables = []
        for snr in snrs:
            tables.append(dataset_features(ds, snr_db=snr, denoise=denoise, progress=step))
            done += ds.good.size
        feats = pd.concat(tables, ignore_index=True)
    X, Y, meta = feature_design(ds, feats)
    if columns is not None:
        unknown = [c for c in columns if c not in X.columns]
        if unknown:
            raise ValueError(f"unknown feature column(s): {', '.join(map(str, unknown[:5]))}")
        X = X[list(columns)]
    ids = feats["record_id"].to_numpy()
    groups = twin_groups(ds.metadata, ids)      # a record's copies and twins stay together
    params.setdefault("label_names", list(ds.fault_labels))
    params.setdefault("n_jobs", -1)
    weights = (row_balance_weights(ds.metadata, ids, ds.fault_labels) if balance_context
               else None)
    model = FeatureClassifier(allow_nan=True, random_state=seed, **params).fit(
        X, Y, groups=_shared_groups(groups), sample_weight=weights)
    unique = np.unique(ids)
    info = _training_info(ds, meta, snr_range, denoise, int(unique.size))
    info.update(n_rows=int(len(X)), clean_copy=clean_copy, balance_context=balance_context)
    n_twins = int(is_twin(ds.metadata, unique).sum())
    if n_twins:
        info["n_twins"] = n_twins
    if model.powerset_diverged_:           # left out: said on the card as by the warning
        info["powerset_diverged"] = True
    return model, info


def _training_info(ds: Dataset, meta: pd.DataFrame, snr_range, denoise, n: int) -> dict:
    duration = ds.n_samples / ds.fs
    info = {"n_records": int(n), "snr_range": list(snr_range) if snr_range else None,
            "data_fingerprint": ds.info["fingerprint"], "record_duration_s": duration,
            "fs_hz": ds.fs, "denoise": denoise,
            "min_revolutions": float(np.floor(meta["speed_hz"].min() * duration))}
    if ds.machine is not None:      # a model of one machine: its card says which
        info.update(machine=ds.machine, machine_hash=ds.info["config"]["machine_hash"],
                    probes=list(ds.probes), default_probe=ds.probes[0])
    return info


def evaluate_model(model: FeatureClassifier | str | Path, data: str | Path | Dataset, *,
                   snrs=(None,), progress: Callable[[int, int], None] | None = None,
                   denoise: str | None = None, ids=None, probe: str | None = None,
                   rows: bool = False) -> dict:
    """Scores of a model on a dataset at each SNR, broken down by SNR bin, medium, speed band
    and preset.

    ``denoise``: wavelet rule applied before featurising (default: the one on a saved model's
    card).  ``ids``: evaluate only these good records (e.g. a held-out split).  ``probe``:
    the probe plane whose x/y the feature model reads (``disk`` or ``journal``, a machine's
    probe name, or two joined by ``+`` for a two-plane model; default: the one on a saved
    model's card, for a model trained on each plane, ``both`` or ``all``, its default probe,
    else the dataset's first probe).  ``rows``: also return each scored row (record and SNR)
    with its labels and the model's calls, for measures of one's own over the same rows.

    Returns
    -------
    report : dict
        As :func:`~rotorfault.models.metrics.multilabel_report`, over all SNRs together;
        where the dataset carries fault visibilities (test sets of ``rotorfault run``,
        ``generate_dataset(..., visibility=True)``) also ``visibility``:
        :func:`~rotorfault.models.visibility.visibility_report` with d' over the channels
        the model reads (the feature model's probe plane, the CNN's four probes) and
        ``channels`` naming them.  d' is over the whole record; the CNN reads only its last
        ``n_revs`` revolutions, resampled, so for it d' is an upper bound.  Where the test
        set has the orbit-aware effects
        (:func:`~rotorfault.simulate.visibility.orbit_effect_energy`), also
        ``visibility_orbit``: the same report with the d' that counts a change of the 1X
        orbit's shape (which an unknown unbalance cannot make); where it has the shaft-locked
        effects (:mod:`~rotorfault.simulate.locked_visibility`), ``visibility_locked``: the
        report with the d' of the lines a fault locks to the shaft only (a moved whirl of a
        quasi-periodic record does not count).  On a steady test set ``visibility`` also
        holds ``harmonic_share``
        (:func:`~rotorfault.models.share_report.share_report`): the recall of the visible
        faults by their share of the record's own harmonics, and the exact match over the
        records whose faults are all visible and distinct.  With ``rows``, ``rows``: a DataFrame of
        ``record_id``, ``snr_db`` (``inf``: clean), ``true_<label>`` and ``call_<label>``
        per scored row.
    """
    if not isinstance(rows, bool):
        raise ValueError(f"rows must be True or False, got {rows!r}")
    if isinstance(model, str | Path):
        clf = load(model)
        trained_on = read_card(model).get("trained_on") or {}
        if denoise is None:
            denoise = trained_on.get("denoise")
        if probe is None:
            probe = trained_on.get("probe")
            if probe in ("both", "all"):     # trained on each plane: the one it reads first
                probe = trained_on.get("default_probe") or probe
    else:
        clf = model
    ds = data if isinstance(data, Dataset) else load_dataset(data)
    if probe in (None, "both", "all"):   # trained on each plane: the first (a machine's first)
        probe = ds.probes[0]
    if ids is not None:
        ids = np.asarray(ids, dtype=int)
        if ids.size == 0 or not np.all(np.isin(ids, ds.good)):
            raise ValueError("ids must be a non-empty selection of the dataset's good records")
        ds = ds.subset(ids)
    cnn = isinstance(clf, WaveformCNN)
    Xs, Ys, metas, snr_col = [], [], [], []
    for snr in snrs:
        if cnn:
            X, Y, meta = _cnn_design(ds, ds.good, snr, clf.n_points_ // CNN_SAMPLES_PER_REV,
                                     denoise)
            # a network of the first layout reads its prefix: the shapes and two channels
            cnn_input_version(clf.n_channels_, len(cnn_channels(ds)))
            X = X[:, :clf.n_channels_]
            if progress is not None:
                progress(len(X), len(X))
        else:
            feats = dataset_features(ds, snr_db=snr, denoise=denoise, progress=progress,
                                     probe=probe)
            X, Y, meta = feature_design(ds, feats)
            if hasattr(clf, "feature_names_in_"):
                X = X[list(clf.feature_names_in_)]
        Xs.append(X)
        Ys.append(Y)
        metas.append(meta)
        snr_col.append(np.full(len(X), np.inf if snr is None else float(snr)))
    X = np.concatenate(Xs) if cnn else pd.concat(Xs, ignore_index=True)
    Y = np.concatenate(Ys)
    meta = pd.concat(metas)
    snr = np.concatenate(snr_col)
    ratio = meta["speed_ratio"].to_numpy()
    band = np.select([(ratio >= lo) & (ratio < hi) for lo, hi, _ in SPEED_BANDS],
                     [name for _, _, name in SPEED_BANDS], default="?")
    snr_bin = np.where(np.isinf(snr), "clean",
                       pd.cut(np.where(np.isinf(snr), 0.0, snr), SNR_BINS).astype(str))
    snr_exact = np.where(np.isinf(snr), "clean", np.char.mod("%g", np.where(np.isinf(snr), 0,
                                                                             snr)))
    groups = {"snr": snr_bin, "snr_db": snr_exact,
              "medium": np.where(meta["fluid"].to_numpy() == 1, "fluid", "dry"),
              "speed_band": band, "preset": meta["preset"].to_numpy()}
    pred = clf.predict(X)
    report = multilabel_report(Y, pred, clf.predict_proba(X), label_names=clf.label_names_,
                               groups=groups)
    if has_visibility(meta):
        channels = cnn_channels(ds) if cnn else read_channels(ds, probe)
        names = list(clf.label_names_)
        measures = {"visibility": fault_dprime}
        if has_orbit_visibility(meta, channels):    # the 1X orbit's shape counted too
            measures["visibility_orbit"] = fault_dprime_orbit
        if has_locked_visibility(meta, channels):   # only the lines locked to the shaft
            measures["visibility_locked"] = fault_dprime_locked
        # where the shortfall sits (the contract's d' only): by preset and unbalance grade
        kinds = (record_kinds(meta["preset"].to_numpy(), Y[:, names.index("unbalance")])
                 if "unbalance" in names else {"preset": meta["preset"].to_numpy()})
        for key, measure in measures.items():
            dprime = {f: measure(meta, f, snr, channels=channels)
                      for f in VISIBILITY_FAULTS if f in names}
            report[key] = {**visibility_report(Y, pred, names, dprime, snr,
                                               groups=kinds if key == "visibility" else None),
                           "channels": list(channels)}
            if key == "visibility" and not ds.transient:   # masked by the rotor's own lines?
                report[key]["harmonic_share"] = _share_section(ds, meta, channels, Y, pred,
                                                               names, dprime, snr, kinds)
    if rows:
        names = list(clf.label_names_)
        report["rows"] = pd.DataFrame({
            "record_id": np.asarray(meta["record_id"] if "record_id" in meta.columns
                                    else meta.index, dtype=int), "snr_db": snr,
            **{f"true_{k}": Y[:, i].astype(int) for i, k in enumerate(names)},
            **{f"call_{k}": np.asarray(pred)[:, i].astype(int) for i, k in enumerate(names)}})
    return report


def _share_section(ds: Dataset, meta: pd.DataFrame, channels, Y, pred, names, dprime, snr,
                   kinds) -> dict:
    """:func:`~rotorfault.models.share_report.share_report` of the scored rows: each record's
    own harmonic energy from its clean signals, each fault's share of it."""
    rid = np.asarray(meta["record_id"] if "record_id" in meta.columns else meta.index,
                     dtype=int)
    uniq, inverse = np.unique(rid, return_inverse=True)
    energy = dataset_residual_energy(ds, uniq, channels)[inverse]
    share = {f: fault_share(meta, f, energy, channels=channels) for f in dprime}
    return share_report(Y, pred, names, dprime, share, snr, groups=kinds)


def _json_safe(obj):
    """NaN and inf -> None, numpy scalars -> Python, recursively (strict JSON)."""
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, bool | np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return float(obj) if np.isfinite(obj) else None
    return obj


def write_report(report: dict, out: str | Path) -> Path:
    """Write an evaluation report as ``metrics.json`` plus one CSV per table (atomically;
    the per-label reliability curves as one ``reliability.csv``, the PoD curves of a report
    with ``visibility`` as ``pod.csv`` and the visibility itself in ``metrics.json``, its
    undefined values as null)."""
    target = Path(out)
    with replacing_directory(target) as tmp:
        summary = {"n": report["n"], "exact_match": report["exact_match"],
                   "hamming_loss": report["hamming_loss"]}
        tables = dict(report)
        if "visibility" in tables:
            summary["visibility"] = _json_safe(tables["visibility"])
            tables["pod"] = pod_table(tables.pop("visibility"))
        if "reliability" in tables:          # label -> curve, as one long table
            tables["reliability"] = pd.concat(
                [c.assign(label=lab) for lab, c in tables["reliability"].items()],
                ignore_index=True)[["label", "bin_low", "bin_high", "n", "mean_proba",
                                    "observed"]]
        for key, value in tables.items():
            if isinstance(value, pd.DataFrame):
                value.to_csv(tmp / f"{key}.csv")
                summary[key] = json.loads(value.to_json(orient="index"))
        (tmp / "metrics.json").write_text(json.dumps(summary, indent=2, default=str))
    return target


__all__ = ["TRAIN_CLEAN_COPY", "evaluate_model", "save", "train_cnn_model", "train_feature_model",
           "training_snrs", "write_report"]
