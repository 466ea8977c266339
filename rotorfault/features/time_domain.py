"""Time-domain statistics of vibration signals."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ._checks import as_signal


@njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _moments(x, clip_tolerance, out):
    """Per row: rms, ptp, crest, excess kurtosis, skewness, clip fraction (two passes)."""
    n_rows, n = x.shape
    for r in prange(n_rows):
        mean = 0.0
        for i in range(n):
            mean += x[r, i]
        mean /= n
        m2 = 0.0
        m3 = 0.0
        m4 = 0.0
        hi = -np.inf
        lo = np.inf
        for i in range(n):
            d = x[r, i] - mean
            d2 = d * d
            m2 += d2
            m3 += d2 * d
            m4 += d2 * d2
            hi = max(hi, d)
            lo = min(lo, d)
        m2 /= n
        m3 /= n
        m4 /= n
        ptp = hi - lo
        if ptp <= 1e-12 * abs(mean):             # constant to rounding: no vibration
            ptp = 0.0
            m2 = 0.0
        rms = np.sqrt(m2)
        tol = clip_tolerance * ptp
        count = 0
        if ptp > 0:
            for i in range(n):
                d = x[r, i] - mean
                if d >= hi - tol or d <= lo + tol:
                    count += 1
        out[r, 0] = rms
        out[r, 1] = ptp
        out[r, 2] = max(hi, -lo) / rms if rms > 0 else 0.0
        out[r, 3] = m4 / (m2 * m2) - 3.0 if m2 > 0 else 0.0
        out[r, 4] = m3 / m2**1.5 if m2 > 0 else 0.0
        out[r, 5] = count / n if ptp > 0 else 0.0


def time_statistics(x, *, axis: int = -1, clip_tolerance: float = 1e-3) -> dict[str, np.ndarray]:
    """RMS, peak-to-peak, crest factor, kurtosis, skewness and clipping fraction.

    All about the mean (a probe's DC gap carries no vibration information).

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
    axis : int
        Time axis.
    clip_tolerance : float
        Samples within ``clip_tolerance * peak-to-peak`` of the maximum or the minimum count as
        clipped.

    Returns
    -------
    stats : dict of ndarray, each of shape ``x.shape[:-1]``
        ``rms``, ``peak_to_peak`` (unit of ``x``), ``crest_factor`` (peak / RMS),
        ``kurtosis`` (excess: 0 for Gaussian, -1.5 for a sine), ``skewness``,
        ``clip_fraction`` (share of samples at a flat top or bottom).

    Examples
    --------
    >>> t = np.arange(100_000) / 100_000.0
    >>> s = time_statistics(np.clip(np.sin(2 * np.pi * 7 * t), -0.5, 0.5))
    >>> round(float(s["clip_fraction"]), 3)        # 1 - (2/pi) arcsin(0.5)
    0.667
    """
    if not 0 <= clip_tolerance < 0.5:
        raise ValueError(f"clip_tolerance={clip_tolerance} must lie in [0, 0.5)")
    xm = as_signal(x, axis=axis, min_samples=4)
    flat = np.ascontiguousarray(xm.reshape(-1, xm.shape[-1]))
    res = np.empty((flat.shape[0], 6))
    _moments(flat, float(clip_tolerance), res)
    shape = xm.shape[:-1]
    names = ("rms", "peak_to_peak", "crest_factor", "kurtosis", "skewness", "clip_fraction")
    return {name: res[:, k].reshape(shape) for k, name in enumerate(names)}
