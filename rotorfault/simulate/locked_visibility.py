"""The shaft-locked part of a fault's effect: the visibility that a change of motion cannot fake.

The contract's d' (:mod:`.visibility`) counts the whole twin difference less its mean and 1X
line.  Where a record's motion is quasi-periodic (a rubbing rotor whirls at its own
frequency), any change of the record, a crack among them, moves that whirl, and the twin
difference is mostly the moved whirl: measured on the lab rig's machine run, 0.89-0.99 of a
crack's effect energy in quasi-periodic rubbing records lies off the shaft orders, against
0.00-0.18 in periodic ones.  An ideal observer that knew both waveforms would see it; a
detector that does not know the rub's clearance, contact stiffness and unbalance to the
last percent cannot tell it from a rub of other parameters.

The *shaft-locked* effect keeps only the lines a fault locks to the shaft: the orders
:data:`LOCKED_ORDERS` (0.5X to 10X in steps of 0.5X, without 1X), fitted by least squares
beside the mean and 1X.  A crack's breathing (2X, 3X), a rub's harmonics and half orders and a
loose pedestal's are all there; a whirl at its own frequency is not.  Its d' is a lower bound
of the contract's, stored per channel like it (``effect_locked_<fault>_<channel>``) and read
at any SNR by :func:`fault_dprime_locked`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

#: Shaft orders of the locked effect (1X is left out: an unknown unbalance makes any 1X).
LOCKED_ORDERS = tuple(k / 2 for k in range(1, 21) if k != 2)
#: Lines within this fraction of the Nyquist frequency are fitted (an anti-aliased sensor).
_NYQUIST_FRACTION = 0.95


def locked_column(fault: str, channel: str | None = None) -> str:
    """Metadata column of a fault's shaft-locked effect energy (m^2) on one channel, or summed
    over the disk probes (``channel=None``).

    Examples
    --------
    >>> locked_column("crack", "disk_x"), locked_column("rub")
    ('effect_locked_crack_disk_x', 'effect_locked_rub')
    """
    from .visibility import _check_fault

    _check_fault(fault)
    if channel is None:
        return f"effect_locked_{fault}"
    if not (isinstance(channel, str) and channel):
        raise ValueError(f"channel={channel!r} must be a channel name")
    return f"effect_locked_{fault}_{channel}"


def locked_columns(channels: Sequence[str]) -> list[str]:
    """The shaft-locked columns a test set stores for ``channels`` (each fault per channel,
    then each fault's sum)."""
    from .visibility import VISIBILITY_FAULTS

    return ([locked_column(f, c) for f in VISIBILITY_FAULTS for c in channels]
            + [locked_column(f) for f in VISIBILITY_FAULTS])


def has_locked_visibility(metadata: pd.DataFrame, channels: Sequence[str]) -> bool:
    """Whether a test set's metadata carry the shaft-locked effects of ``channels``."""
    from .visibility import VISIBILITY_FAULTS

    return all(locked_column(f, c) in metadata.columns for f in VISIBILITY_FAULTS
               for c in channels)


def locked_effect_energy(difference, fs: float, speed_hz: float,
                         orders: Sequence[float] = LOCKED_ORDERS) -> np.ndarray:
    """Energy of the shaft-locked lines of a signal difference, per channel.

    Parameters
    ----------
    difference : array_like of shape (..., n_samples)
        Noise-free difference of two records (m).
    fs, speed_hz : float
        Sample rate and rotation frequency (Hz).
    orders : sequence of float
        Shaft orders counted (default :data:`LOCKED_ORDERS`); 1X never counts.  Orders above
        0.95 of the Nyquist frequency are left out.

    Returns
    -------
    energy : ndarray of shape (...)
        ``||P d||^2 - ||P_0 d||^2`` (m^2): ``P`` projects onto the mean, 1X and the orders'
        cosines and sines, ``P_0`` onto the mean and 1X alone (what
        :func:`~rotorfault.simulate.visibility.effect_energy` removes).  Never more than that
        function's energy.

    Examples
    --------
    >>> t = np.arange(4000) / 1000.0
    >>> line = np.sin(2 * np.pi * 20 * t)                       # 2X of 10 Hz
    >>> whirl = np.sin(2 * np.pi * 4.37 * t)                    # a whirl at its own 0.437X
    >>> round(float(locked_effect_energy(line + 3.0, 1000.0, 10.0)), 6)
    2000.0
    >>> bool(locked_effect_energy(whirl, 1000.0, 10.0) < 0.02 * np.sum(whirl ** 2))
    True
    """
    from .visibility import checked_difference

    d = checked_difference(difference, fs, speed_hz)
    ords = np.asarray(orders, dtype=float)
    if ords.ndim != 1 or np.any(~np.isfinite(ords)) or np.any(ords <= 0):
        raise ValueError("orders must be positive numbers")
    n = d.shape[-1]
    if speed_hz * n / fs < 2.0:
        raise ValueError(f"a record of {n} samples at fs={fs:g} Hz holds less than two "
                         f"revolutions at {speed_hz:g} Hz: its half orders cannot be separated")
    t = np.arange(n) / fs
    w = 2 * np.pi * speed_hz * t
    base = [np.ones(n), np.cos(w), np.sin(w)]
    kept = [o for o in ords if abs(o - 1.0) > 1e-9
            and o * speed_hz < _NYQUIST_FRACTION * fs / 2]
    lines = [f(o * w) for o in kept for f in (np.cos, np.sin)]
    q0, _ = np.linalg.qr(np.stack(base, axis=1))
    q, _ = np.linalg.qr(np.stack(base + lines, axis=1))
    full = np.einsum("...k,...k->...", d @ q, d @ q)
    removed = np.einsum("...k,...k->...", d @ q0, d @ q0)
    return np.maximum(full - removed, 0.0)


def fault_dprime_locked(metadata: pd.DataFrame, fault: str, snr_db=None, *,
                        channels: Sequence[str] | None = None) -> np.ndarray:
    """The shaft-locked d' of a fault in each record, summed over ``channels``.

    Parameters and returns as :func:`~rotorfault.simulate.visibility.fault_dprime`, with the
    energies of :func:`locked_effect_energy`.

    Examples
    --------
    >>> meta = pd.DataFrame({"effect_locked_crack_disk_x": [4.0, np.nan],
    ...                      "effect_locked_crack_disk_y": [0.0, np.nan],
    ...                      "signal_power_disk_x": [1.0, 1.0],
    ...                      "signal_power_disk_y": [1.0, 1.0]})
    >>> fault_dprime_locked(meta, "crack", 20.0).tolist()
    [20.0, nan]
    """
    from .visibility import DEFAULT_READ_CHANNELS, channel_dprime

    chans = DEFAULT_READ_CHANNELS if channels is None else channels
    return channel_dprime(metadata, [locked_column(fault, c) for c in chans], chans, snr_db,
                          "the shaft-locked effects are measured for the steady test sets of "
                          "`rotorfault run`")


__all__ = ["LOCKED_ORDERS", "fault_dprime_locked", "has_locked_visibility", "locked_column",
           "locked_columns", "locked_effect_energy"]
