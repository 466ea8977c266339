"""Amplitude and phase of shaft-order lines by least squares (exact off the FFT bin grid)."""

from __future__ import annotations

import numpy as np


def order_amplitudes(x, fs: float, speed_hz: float, orders, *, axis: int = -1,
                     remove_mean: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Amplitudes and phases of the lines at ``orders`` x ``speed_hz`` by a joint least-squares fit.

    The model is ``x(t) = sum_k A_k cos(2 pi n_k f_r t + phi_k)`` (plus a mean), fitted to all
    samples at once, so lines between FFT bins and close lines (0.5X next to 1X) are measured
    without leakage when the record holds a few revolutions of each.

    Parameters
    ----------
    x : array_like
        Signal(s), samples along ``axis`` (any unit; amplitudes come out in the same unit).
    fs : float
        Sample rate (Hz).
    speed_hz : float
        Rotation frequency ``f_r`` (Hz).
    orders : sequence of float
        Orders ``n_k`` (multiples of 1X), all > 0 and distinct.
    axis : int, default -1
        Time axis of ``x``.
    remove_mean : bool, default True
        Fit and drop a constant term.

    Returns
    -------
    amplitude : ndarray of shape (..., n_orders)
        Zero-to-peak amplitudes ``A_k``.
    phase : ndarray of shape (..., n_orders)
        Phases ``phi_k`` (rad) at ``t = 0`` (the first sample).

    Examples
    --------
    >>> t = np.arange(2000) / 1000.0
    >>> x = 3.0 * np.cos(2 * np.pi * 12.3 * t + 0.5) + np.cos(2 * np.pi * 24.6 * t)
    >>> a, ph = order_amplitudes(x, 1000.0, 12.3, [1, 2])
    >>> np.round(a, 6).tolist(), round(float(ph[0]), 6)
    ([3.0, 1.0], 0.5)
    """
    x = np.asarray(x, dtype=float)
    orders = np.asarray(orders, dtype=float).ravel()
    if fs <= 0 or speed_hz <= 0:
        raise ValueError(f"fs={fs} and speed_hz={speed_hz} must be positive")
    if orders.size == 0 or np.any(orders <= 0) or np.unique(orders).size != orders.size:
        raise ValueError("orders must be distinct positive numbers")
    if not np.all(np.isfinite(x)):
        raise ValueError("x must be finite (no NaN or infinity)")
    xm = np.moveaxis(x, axis, -1)
    n = xm.shape[-1]
    t = np.arange(n) / fs
    arg = 2.0 * np.pi * speed_hz * t[:, None] * orders[None, :]
    cols = [np.cos(arg), -np.sin(arg)]
    if remove_mean:
        cols.append(np.ones((n, 1)))
    design = np.hstack(cols)
    if n < design.shape[1]:
        raise ValueError(f"need at least {design.shape[1]} samples, got {n}")
    flat = xm.reshape(-1, n).T
    coef, *_ = np.linalg.lstsq(design, flat, rcond=None)
    k = orders.size
    c, s = coef[:k].T, coef[k: 2 * k].T
    amp = np.hypot(c, s).reshape(*xm.shape[:-1], k)
    ph = np.arctan2(s, c).reshape(*xm.shape[:-1], k)
    return amp, ph
