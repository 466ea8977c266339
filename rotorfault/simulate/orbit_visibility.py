"""The orbit-aware fault visibility: a change of the 1X orbit's *shape* counts.

The contract's d' (:mod:`.visibility`) removes a 1X line from each channel on its own, and
with it any change a fault makes to the shape of the 1X orbit.  An unknown unbalance of a rotor
with one unbalance plane scales and turns its 1X orbit but cannot change its shape; the
orbit-aware effect removes only that (:func:`orbit_effect_energy`) and is stored per probe
(:func:`orbit_column`), read at any SNR by :func:`fault_dprime_orbit`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

#: The shared helpers live in :mod:`.visibility`, which re-exports this module's functions:
#: each function imports them when called (no import cycle at load time).


def orbit_columns(probes: Sequence[str]) -> list[str]:
    """The orbit-aware effect columns (:func:`orbit_column`) of every fault at ``probes``."""
    from . import visibility as _vis

    return [orbit_column(f, p) for f in _vis.VISIBILITY_FAULTS for p in probes]


def has_orbit_visibility(metadata: pd.DataFrame, channels: Sequence[str]) -> bool:
    """Whether the metadata carries the orbit-aware effects of the probes of ``channels``."""
    from . import visibility as _vis

    probes = _vis.probe_pairs(channels)
    return bool(probes) and all(c in metadata.columns for c in orbit_columns(probes))


def orbit_column(fault: str, probe: str) -> str:
    """Metadata column of a fault's orbit-aware effect at one probe (dimensionless: d'^2 at
    0 dB SNR, :func:`orbit_effect_energy`).

    Examples
    --------
    >>> orbit_column("looseness", "disk")
    'effect_orbit_looseness_disk'
    """
    from . import visibility as _vis

    _vis._check_fault(fault)
    if not (isinstance(probe, str) and probe):
        raise ValueError(f"probe={probe!r} must be a probe name")
    return f"effect_orbit_{fault}_{probe}"


def orbit_effect_energy(difference, twin, fs: float, speed_hz: float, power) -> float:
    """Whitened energy of an x/y effect after removing what an unknown unbalance and sag could
    produce on a rotor with one unbalance plane: a mean per channel and *one* 1X line of the
    orbit shape the twin has (its x and y 1X phasors scaled and turned by one complex factor).

    The contract d' (:func:`~.visibility.effect_energy`) removes a 1X line from each channel
    on its own, and with it any change a fault makes to the *shape* of the 1X orbit (its
    ellipticity, its tilt, the x/y ratio); an unknown unbalance scales and turns a one-plane
    rotor's 1X orbit but cannot change its shape.  This is the ideal observer's d' when that is
    all that is unknown; the twin's own 1X orbit stands for the machine's unbalance response
    shape.

    Parameters
    ----------
    difference, twin : array_like of shape (2, n_samples)
        The effect (twin - record) and the twin, x and y of one probe (m), noise-free.
    fs, speed_hz : float
        Sample rate and rotation frequency (Hz).
    power : array_like of shape (2,)
        Variance of the record's stored x and y (m^2): the noise model's scale, whose inverse
        square root whitens the two channels before the joint fit.

    Returns
    -------
    energy : float
        ``sum_c r_c^2 / P_c`` of the residual ``r`` of the joint least-squares fit: d'^2 at an
        SNR of 0 dB (times ``10^(SNR/10)`` at another).  Where the twin has no 1X line, or a
        channel no variation, the per-channel removal of :func:`~.visibility.effect_energy` is used.

    Examples
    --------
    >>> t = np.arange(2000) / 1000.0
    >>> twin = np.stack([np.cos(2 * np.pi * 10 * t), np.sin(2 * np.pi * 10 * t)])  # circle
    >>> same = 0.1 * np.stack([np.cos(2 * np.pi * 10 * t + 1), np.sin(2 * np.pi * 10 * t + 1)])
    >>> round(orbit_effect_energy(same, twin, 1000.0, 10.0, [0.5, 0.5]), 9)   # unbalance-like
    0.0
    >>> flat = 0.1 * np.stack([np.cos(2 * np.pi * 10 * t), 0 * t])            # shape change
    >>> round(orbit_effect_energy(flat, twin, 1000.0, 10.0, [0.5, 0.5]), 6)   # half of it left
    10.0
    >>> from rotorfault.simulate.visibility import effect_energy
    >>> round(float(effect_energy(flat, 1000.0, 10.0).sum()), 9)   # the contract's
    0.0
    """
    from . import visibility as _vis

    d = np.asarray(difference, dtype=np.float64)
    tw = np.asarray(twin, dtype=np.float64)
    pw = np.asarray(power, dtype=np.float64)
    if d.shape != tw.shape or d.ndim != 2 or d.shape[0] != 2 or pw.shape != (2,):
        raise ValueError("difference and twin must have shape (2, n_samples), power (2,)")
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(tw)) and np.all(np.isfinite(pw))):
        raise ValueError("difference, twin and power must be finite")
    per_channel = _vis.effect_energy(d, fs, speed_hz)           # checks fs, speed, length
    if np.any(pw <= 0):
        return float(np.sum(np.where(pw > 0, per_channel / np.where(pw > 0, pw, 1.0),
                                     np.where(per_channel > 0, np.inf, 0.0))))
    n = d.shape[1]
    t = np.arange(n) / fs
    c, s = np.cos(2 * np.pi * speed_hz * t), np.sin(2 * np.pi * speed_hz * t)
    # the twin's mean and 1X line per channel by least squares (a record need not hold whole
    # revolutions, and a static sag far above the 1X would leak into a plain projection)
    coef = np.linalg.lstsq(np.stack([np.ones(n), c, s], axis=1), tw.T, rcond=None)[0]
    a_c, a_s = coef[1], coef[2]                            # x, y: a_c cos + a_s sin
    w = 1.0 / np.sqrt(pw)
    one_x = np.hypot(a_c, a_s) * w
    if not np.any(one_x > 1e-9 * np.abs(tw * w[:, None]).max()):
        return float(np.sum(per_channel / pw))
    # the twin's 1X orbit and its quarter-turn (the complex factor's real and imaginary parts)
    u1 = np.outer(a_c, c) + np.outer(a_s, s)
    u2 = np.outer(a_s, c) - np.outer(a_c, s)
    dc_x = np.zeros((2, n))
    dc_x[0] = 1.0
    dc_y = np.zeros((2, n))
    dc_y[1] = 1.0
    basis = np.stack([(b * w[:, None]).ravel() for b in (dc_x, dc_y, u1, u2)], axis=1)
    qb, _ = np.linalg.qr(basis)
    v = (d * w[:, None]).ravel()
    r = v - qb @ (qb.T @ v)
    return float(r @ r)


def fault_dprime_orbit(metadata: pd.DataFrame, fault: str, snr_db=None, *,
                       channels: Sequence[str] | None = None) -> np.ndarray:
    """The orbit-aware d' of a fault in each record (:func:`orbit_effect_energy`: the 1X
    orbit's shape counts, its size and phase do not), summed over the probes of ``channels``.

    Parameters and returns as :func:`fault_dprime`.

    Examples
    --------
    >>> meta = pd.DataFrame({"effect_orbit_crack_disk": [4.0, 0.0, np.nan]})
    >>> fault_dprime_orbit(meta, "crack", 20.0).tolist()        # sqrt(100 * 4)
    [20.0, 0.0, nan]
    """
    from . import visibility as _vis

    _vis._check_fault(fault)
    channels = _vis.DEFAULT_READ_CHANNELS if channels is None else channels
    _vis._check_channels(channels)
    probes = _vis.probe_pairs(channels)
    need = [orbit_column(fault, p) for p in probes]
    missing = [c for c in need if c not in metadata.columns] or ([] if probes else ["a probe"])
    if missing:
        raise ValueError(f"metadata lacks {', '.join(missing[:3])}: the orbit-aware effects "
                         "are measured for the test sets of `rotorfault run` (steady twins)")
    n = len(metadata)
    energy = metadata[need].to_numpy(dtype=float).sum(axis=1)
    snr = _vis.snr_per_row(snr_db, n)
    with np.errstate(invalid="ignore", over="ignore"):
        d2 = np.where(energy == 0.0, 0.0, 10.0 ** (snr / 10.0) * energy)
    return np.sqrt(d2)


__all__ = ["fault_dprime_orbit", "has_orbit_visibility", "orbit_column", "orbit_columns",
           "orbit_effect_energy"]
