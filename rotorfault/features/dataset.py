"""Feature table of a whole generated dataset, in batches, with noise and denoising options."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd

from ..simulate.dataset import Dataset, load_dataset
from ..simulate.probe_names import PAIR_SEPARATOR, probe_pair
from .plane_ratios import SECOND_PLANE_PREFIX, two_plane_features
from .speed import estimate_speeds, speed_from_keyphasor
from .table import extract_features

#: Probe planes and their channels.
PROBE_CHANNELS = {"disk": ("disk_x", "disk_y"), "journal": ("journal_x", "journal_y")}
#: How the speed of each record is obtained.
SPEED_SOURCES = ("keyphasor", "estimate")


#: The presets' two planes read at once.
PRESET_PLANE_PAIR = PAIR_SEPARATOR.join(PROBE_CHANNELS)


def read_channels(dataset: Dataset, probe: str) -> tuple[str, ...]:
    """The channels a feature table of ``probe`` reads: x, y of one probe, or of both planes
    of a two-plane probe (:func:`probe_pair`)."""
    pair = None if probe in dataset.probes else probe_pair(probe)
    if pair is None:
        return probe_channels(dataset, probe)
    return probe_channels(dataset, pair[0]) + probe_channels(dataset, pair[1])


def probe_channels(dataset: Dataset, probe: str) -> tuple[str, str]:
    """The ``x`` and ``y`` channel names of ``probe`` in ``dataset``; ValueError lists the
    dataset's probes.

    Examples
    --------
    >>> from pathlib import Path
    >>> import pandas as pd
    >>> ds = Dataset(Path("."), {"probes": ["bearing_a", "disk1"]}, pd.DataFrame())
    >>> probe_channels(ds, "disk1")
    ('disk1_x', 'disk1_y')
    """
    if probe not in dataset.probes:
        raise ValueError(f"unknown probe {probe!r}; valid: {', '.join(dataset.probes)}")
    return f"{probe}_x", f"{probe}_y"


def dataset_features(dataset: Dataset | str, *, probe: str = "disk",
                     snr_db=None, denoise=None, speed: str = "keyphasor",
                     batch_size: int = 256,
                     progress: Callable[[int, int], None] | None = None) -> pd.DataFrame:
    """Feature table of every good record of a dataset.

    Parameters
    ----------
    dataset : Dataset or path
        From :func:`~rotorfault.simulate.load_dataset`.
    probe : str
        Probe plane whose x/y signals are used: ``"disk"`` or ``"journal"`` for the presets,
        a probe name of the description for a machine dataset; two names joined by ``+``
        (``"disk+journal"``) read both planes at once
        (:func:`~rotorfault.features.plane_ratios.two_plane_features`).
    snr_db : float or array_like of shape (n_good,), optional
        Add measurement noise at this SNR first (reproducible per record); an array gives one
        SNR per good record, in ``dataset.good`` order.
    denoise : str or dict, optional
        Wavelet denoising, as in :func:`~rotorfault.features.extract_features`.
    speed : {"keyphasor", "estimate"}
        Take each record's speed from its keyphasor (as with a tachometer) or estimate it from
        the signals alone.
    batch_size : int
        Records per batch.
    progress : callable, optional
        ``progress(done, total)`` after each batch.

    Returns
    -------
    features : pandas.DataFrame
        ``record_id``, ``snr_db`` (NaN when clean), for a machine dataset ``probe`` (the
        probe's name), then the feature columns.
    """
    ds = load_dataset(dataset) if not isinstance(dataset, Dataset) else dataset
    channels = read_channels(ds, probe)
    if speed not in SPEED_SOURCES:
        raise ValueError(f"unknown speed source {speed!r}; valid: {', '.join(SPEED_SOURCES)}")
    ids = ds.good
    snrs = None
    if snr_db is not None:
        snrs = np.broadcast_to(np.asarray(snr_db, dtype=float), ids.shape) if np.ndim(
            snr_db) == 0 else np.asarray(snr_db, dtype=float)
        if snrs.shape != ids.shape or not np.all(np.isfinite(snrs)):
            raise ValueError(f"snr_db must be finite, one value or one per good record "
                             f"({ids.size})")
    if batch_size < 1:
        raise ValueError("batch_size must be >= 1")
    frames = []
    done = 0
    for start in range(0, ids.size, batch_size):
        chunk = ids[start: start + batch_size]
        chunk_snr = None if snrs is None else snrs[start: start + batch_size]
        signals = ds.signals(chunk, channels=channels, snr_db=chunk_snr)
        if speed == "keyphasor":
            sp = np.array([speed_from_keyphasor(ds.keyphasor(int(r)), ds.fs) for r in chunk])
        else:
            sp = None
        if len(channels) == 4:           # two planes: one speed for both
            estimated = sp is None
            if estimated:
                sp = estimate_speeds(signals[:, :2], ds.fs).speed_hz
            feats = two_plane_features(signals, ds.fs, sp, denoise=denoise)
            if estimated:
                feats["speed_estimated"] = feats["plane2_speed_estimated"] = 1.0
        else:
            feats = extract_features(signals, ds.fs, speed=sp, denoise=denoise)
        if ds.machine is not None:        # which of the machine's probes: known context
            feats.insert(0, "probe", probe)
        feats.insert(0, "snr_db", np.nan if chunk_snr is None else chunk_snr)
        feats.insert(0, "record_id", chunk)
        frames.append(feats)
        done += len(chunk)
        if progress is not None:
            progress(done, len(ids))
    if not frames:
        raise ValueError(f"{ds.path} has no good records to featurise")
    return pd.concat(frames, ignore_index=True)


def one_plane_rows(table: pd.DataFrame, probe: str) -> pd.DataFrame:
    """The one-plane feature table held in a two-plane one: each plane's columns as rows.

    A two-plane table (:func:`dataset_features` of ``probe="disk+journal"``) holds, per
    record, the first plane's columns, the second plane's with ``plane2_`` and the ratios of
    the two.  Its first-plane columns are the first plane's one-plane features and its
    ``plane2_`` columns the second plane's, so stacking the two (ratios dropped) is the table a
    one-plane model of both planes trains on (``probe="both"``), with no feature computed
    again.

    Parameters
    ----------
    table : pandas.DataFrame
        A two-plane feature table: ``record_id``, ``snr_db``, for a machine dataset
        ``probe``, then the columns of :func:`~rotorfault.features.plane_ratios.two_plane_features`.
    probe : str
        Its two-plane probe name (``"disk+journal"``); a machine table's ``probe`` column
        becomes the name of each row's plane.

    Returns
    -------
    rows : pandas.DataFrame
        The first plane's rows, then the second plane's: ``record_id``, ``snr_db``
        (``probe``), then the one-plane columns.
    """
    pair = probe_pair(probe)
    if pair is None:
        raise ValueError(f"probe {probe!r} is not two probe planes joined by "
                         f"{PAIR_SEPARATOR!r}")
    keys = ["record_id", "snr_db"]
    missing = [k for k in keys if k not in table]
    second = [c for c in table.columns if c.startswith(SECOND_PLANE_PREFIX)]
    if missing or not second:
        raise ValueError("not a two-plane feature table: "
                         + (f"no {', '.join(missing)} column" if missing else
                            f"no {SECOND_PLANE_PREFIX}* columns"))
    names = [c[len(SECOND_PLANE_PREFIX):] for c in second]
    absent = [n for n in names if n not in table]
    if absent:
        raise ValueError(f"not a two-plane feature table: {SECOND_PLANE_PREFIX}{absent[0]} "
                         f"has no first-plane column {absent[0]!r}")
    first = table[keys + names].copy()
    other = table[keys + second].rename(columns=dict(zip(second, names)))
    if "probe" in table:                 # a machine table: which plane each row is
        first.insert(len(keys), "probe", pair[0])
        other.insert(len(keys), "probe", pair[1])
    return pd.concat([first, other], ignore_index=True)

