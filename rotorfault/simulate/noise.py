"""Measurement noise added when records are read or exported (stored signals stay clean)."""

from __future__ import annotations

import numpy as np

_NOISE_STREAM = 0x6E6F697365  # "noise"


def noise_rng(dataset_seed: int, record_id: int, snr_db: float) -> np.random.Generator:
    """Random stream of one record's noise at one SNR: the same arguments give the same noise.

    Examples
    --------
    >>> a = noise_rng(0, 5, 10.0).standard_normal(3)
    >>> b = noise_rng(0, 5, 10.0).standard_normal(3)
    >>> bool((a == b).all()), bool((a == noise_rng(0, 5, 20.0).standard_normal(3)).all())
    (True, False)
    """
    if not np.isfinite(snr_db):
        raise ValueError(f"snr_db={snr_db} must be finite")
    if int(dataset_seed) < 0 or int(record_id) < 0:
        raise ValueError(f"seed={dataset_seed} and record_id={record_id} must be >= 0")
    snr_key = int(round(float(snr_db) * 1000.0)) % (1 << 32)
    return np.random.default_rng(
        np.random.SeedSequence([int(dataset_seed), _NOISE_STREAM, int(record_id), snr_key]))


def add_measurement_noise(signals, snr_db: float, rng: np.random.Generator, *,
                          runout: float = 0.0, speed_hz: float | None = None,
                          fs: float | None = None) -> np.ndarray:
    """Add white Gaussian noise at a signal-to-noise ratio, and optional narrow-band runout.

    Parameters
    ----------
    signals : ndarray of shape (..., n_channels, n_samples)
        Clean displacements (m).
    snr_db : float
        ``10 log10(P_signal / P_noise)`` per channel, with ``P_signal`` the variance of the
        channel about its mean (the DC gap offset carries no information and is not counted).
        Channels without variation (e.g. a rigid housing) get no noise.
    rng : numpy.random.Generator
        Source of randomness (see :func:`noise_rng`).
    runout : float, default 0
        Amplitude (m) of probe-track runout: lines at 1X, 2X, 3X of amplitudes
        ``runout * (1, 1/2, 1/4)`` with random phases per channel (needs ``speed_hz``, ``fs``).
    speed_hz, fs : float, optional
        Rotation frequency and sample rate (Hz), for the runout.

    Returns
    -------
    noisy : ndarray, same shape as ``signals``

    Examples
    --------
    >>> t = np.arange(10000) / 1000.0
    >>> clean = np.stack([np.sin(2 * np.pi * 5 * t), np.cos(2 * np.pi * 5 * t)])
    >>> noisy = add_measurement_noise(clean, 10.0, noise_rng(0, 0, 10.0))
    >>> snr = 10 * np.log10(clean.var(axis=1) / (noisy - clean).var(axis=1))
    >>> bool(np.all(np.abs(snr - 10.0) < 0.2))
    True
    """
    x = np.asarray(signals, dtype=np.float64)
    if x.ndim < 2:
        raise ValueError("signals must have shape (..., n_channels, n_samples)")
    if not np.isfinite(snr_db):
        raise ValueError(f"snr_db={snr_db} must be finite")
    if not np.all(np.isfinite(x)):
        raise ValueError("signals must be finite (flagged records carry no data)")
    if runout < 0:
        raise ValueError(f"runout={runout} must be >= 0")
    power = x.var(axis=-1, keepdims=True)
    sigma = np.sqrt(power / 10.0 ** (snr_db / 10.0))
    noisy = x + sigma * rng.standard_normal(x.shape)
    if runout > 0:
        if not speed_hz or not fs or speed_hz <= 0 or fs <= 0:
            raise ValueError("runout needs speed_hz > 0 and fs > 0")
        t = np.arange(x.shape[-1]) / fs
        for order, gain in ((1, 1.0), (2, 0.5), (3, 0.25)):
            phase = rng.uniform(0.0, 2 * np.pi, size=x.shape[:-1] + (1,))
            noisy += runout * gain * np.cos(2 * np.pi * order * speed_hz * t + phase)
    return noisy
