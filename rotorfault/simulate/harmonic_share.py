"""How much of a record's own harmonic content a fault makes: masking by the healthy rotor.

d' (:func:`~.visibility.fault_dprime`) says whether noise hides a fault from an observer who
knows the record's twin exactly.  A model does not know the twin: it has to tell the fault's
lines from the lines the healthy rotor makes anyway (an oil film's 2X under a heavy unbalance,
a rub's harmonics under a crack), whose level depends on parameters it cannot see (shaft and
bearing stiffness, damping, unbalance).  Where a fault changes those lines by a few per cent,
a few per cent of shaft stiffness makes the same change (the nearest crack-free record of
:mod:`.nuisance_visibility`), and no model that learnt the healthy rotor from examples knows
its lines that well.

:func:`fault_share` measures that masking: the fault's effect (the twin difference of
:func:`~.visibility.effect_energy`: the mean and 1X removed per channel) over the record's own
content outside its mean and 1X, both summed over the channels read,

    share = sqrt( sum_c E_effect,c / sum_c E_record,c ).

A share near 1: the fault makes (nearly) all of the record's harmonics, e.g. a crack on a
rotor with linear bearings and no other fault.  A share of 0.05: the fault changes by 5 %
harmonics the record holds anyway.  It does not depend on the SNR; d' and the share together
say whether noise or the healthy rotor hides a fault.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pandas as pd

from .visibility import _check_fault, effect_column, effect_energy

#: A present fault with at least this share of its record's harmonic content is *distinct*
#: (the healthy rotor's own lines do not mask it).
DISTINCT_SHARE = 0.3
#: Bins of the share for recall tables.
SHARE_EDGES = (0.0, 0.03, 0.1, 0.3, 0.7, np.inf)


def residual_energy(signals, fs: float, speed_hz) -> np.ndarray:
    """Energy of each record's clean signal outside its mean and 1X line, per channel.

    Parameters
    ----------
    signals : array_like of shape (n_records, n_channels, n_samples)
        Noise-free records (m).
    fs : float
        Sample rate (Hz).
    speed_hz : array_like of shape (n_records,)
        Rotation frequency of each record (Hz).

    Returns
    -------
    energy : ndarray of shape (n_records, n_channels)
        ``sum_t r(t)^2`` (m^2), ``r`` the residual of the least-squares fit of a mean and
        the 1X line (:func:`~.visibility.effect_energy` of the record itself).

    Examples
    --------
    >>> t = np.arange(1000) / 1000.0
    >>> x = 1.0 + np.cos(2 * np.pi * 10 * t) + 0.1 * np.cos(2 * np.pi * 20 * t)
    >>> residual_energy(x[None, None], 1000.0, [10.0]).round(6).tolist()
    [[5.0]]
    """
    sig = np.asarray(signals, dtype=float)
    if sig.ndim != 3:
        raise ValueError(f"signals must have shape (n_records, n_channels, n_samples), got "
                         f"{sig.shape}")
    speed = np.asarray(speed_hz, dtype=float)
    if speed.shape != (sig.shape[0],):
        raise ValueError(f"speed_hz must have shape ({sig.shape[0]},), got {speed.shape}")
    return np.stack([effect_energy(s, fs, float(f)) for s, f in zip(sig, speed)]) \
        if sig.shape[0] else np.zeros((0, sig.shape[1]))


def dataset_residual_energy(dataset, ids, channels: Sequence[str], *, batch_size: int = 128,
                            progress: Callable[[int, int], None] | None = None) -> np.ndarray:
    """:func:`residual_energy` of a steady dataset's clean records ``ids`` on ``channels``
    (read ``batch_size`` records at a time), shape ``(len(ids), len(channels))``."""
    if dataset.transient:
        raise ValueError("the harmonic share is defined for steady records; this dataset "
                         "holds run-ups")
    ids = np.asarray(ids, dtype=int)
    speed = dataset.metadata.set_index("record_id").loc[ids, "speed_hz"].to_numpy(float)
    if batch_size < 1:
        raise ValueError(f"batch_size={batch_size} must be >= 1")
    out = np.empty((ids.size, len(channels)))
    for start in range(0, ids.size, batch_size):
        chunk = ids[start:start + batch_size]
        sig = dataset.signals(chunk, channels=list(channels))
        out[start:start + chunk.size] = residual_energy(sig, dataset.fs,
                                                        speed[start:start + chunk.size])
        if progress is not None:
            progress(start + chunk.size, ids.size)
    return out


def fault_share(metadata: pd.DataFrame, fault: str, record_energy, *,
                channels: Sequence[str]) -> np.ndarray:
    """The share of each record's harmonic content that a fault makes (module docstring).

    Parameters
    ----------
    metadata : DataFrame of n rows
        Rows of a test set's metadata with the fault's effect energies
        (``effect_energy_<fault>_<channel>``, :func:`~.visibility.visibility_columns`).
    fault : {"crack", "rub", "looseness"}
    record_energy : array_like of shape (n, len(channels))
        :func:`residual_energy` of the same rows' clean records.
    channels : sequence of str
        The channels summed (those the model reads).

    Returns
    -------
    share : ndarray of shape (n,)
        ``sqrt(sum_c E_effect,c / sum_c E_record,c)``; NaN where the fault is absent or its
        twin unknown; ``inf`` where the record has no harmonic content but the effect has.

    Examples
    --------
    >>> meta = pd.DataFrame({"effect_energy_crack_disk_x": [1.0, np.nan],
    ...                      "effect_energy_crack_disk_y": [0.0, np.nan]})
    >>> fault_share(meta, "crack", [[3.0, 1.0], [2.0, 2.0]],
    ...             channels=("disk_x", "disk_y")).tolist()
    [0.5, nan]
    """
    _check_fault(fault)
    channels = list(channels)
    cols = [effect_column(fault, c) for c in channels]
    missing = [c for c in cols if c not in metadata.columns]
    if missing:
        raise ValueError(f"metadata lacks {', '.join(missing[:3])}: generate the dataset "
                         "with visibility=True (test sets of `rotorfault run`)")
    energy = np.asarray(record_energy, dtype=float)
    n = len(metadata)
    if energy.shape != (n, len(channels)):
        raise ValueError(f"record_energy must have shape ({n}, {len(channels)}), got "
                         f"{energy.shape}")
    if np.any(~np.isfinite(energy) | (energy < 0)):
        raise ValueError("record_energy must be finite and >= 0")
    effect = metadata[cols].to_numpy(dtype=float).sum(axis=1)   # NaN where absent
    own = energy.sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(own > 0, effect / own, np.where(effect > 0, np.inf, 0.0))
    return np.sqrt(np.where(np.isnan(effect), np.nan, ratio))


__all__ = ["DISTINCT_SHARE", "SHARE_EDGES", "dataset_residual_energy", "fault_share",
           "residual_energy"]
