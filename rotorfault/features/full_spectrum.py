"""Full spectrum of an x/y probe pair: forward and backward whirl per order."""

from __future__ import annotations

import numpy as np

from ._checks import as_signal, check_fs
from .spectrum import _hann, order_lines


def full_spectrum(x, y, fs: float, *, axis: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """Two-sided amplitude spectrum of ``z = x + i y`` (Hann window, amplitude-corrected).

    Positive frequencies are forward whirl (in the direction of rotation, +X towards +Y),
    negative ones backward whirl.  A forward circle of radius ``r`` reads ``r`` at ``+f``.

    Parameters
    ----------
    x, y : array_like, shape (..., n_samples)
        Horizontal and vertical displacements (same unit).
    fs : float
        Sample rate (Hz).
    axis : int
        Time axis.

    Returns
    -------
    freqs : ndarray of shape (n_samples,)
        Signed frequencies (Hz), ascending.
    amplitude : ndarray of shape (..., n_samples)

    Examples
    --------
    >>> t = np.arange(1000) / 1000.0
    >>> f, a = full_spectrum(np.cos(2 * np.pi * 20 * t), np.sin(2 * np.pi * 20 * t), 1000.0)
    >>> float(f[a.argmax()]), round(float(a.max()), 6)
    (20.0, 1.0)
    """
    fs = check_fs(fs)
    xm = as_signal(x, "x", axis=axis)
    ym = as_signal(y, "y", axis=axis)
    if xm.shape != ym.shape:
        raise ValueError(f"x and y must have the same shape, got {xm.shape} and {ym.shape}")
    n = xm.shape[-1]
    z = (xm - xm.mean(-1, keepdims=True)) + 1j * (ym - ym.mean(-1, keepdims=True))
    spec = np.fft.fftshift(np.fft.fft(z * _hann(n), axis=-1), axes=-1)
    freqs = np.fft.fftshift(np.fft.fftfreq(n, 1.0 / fs))
    return freqs, np.abs(spec) / (0.5 * n)


def forward_backward(x_phasor, y_phasor) -> tuple[np.ndarray, np.ndarray]:
    """Forward and backward whirl amplitudes from the complex line phasors of x and y.

    With ``x = Re(X e^{i theta})`` and ``y = Re(Y e^{i theta})``, the orbit is
    ``z = F e^{i theta} + G e^{-i theta}``, ``F = (X + iY)/2``, ``G = conj(X - iY)/2``:
    forward amplitude ``|F|``, backward ``|G|``.

    Examples
    --------
    >>> fw, bw = forward_backward(np.array([1.0]), np.array([-1j]))   # x = cos, y = sin
    >>> float(fw[0]), float(bw[0])
    (1.0, 0.0)
    """
    xp = np.asarray(x_phasor, dtype=complex)
    yp = np.asarray(y_phasor, dtype=complex)
    return np.abs(xp + 1j * yp) / 2.0, np.abs(xp - 1j * yp) / 2.0


def order_whirl(x, y, fs: float, speed_hz, orders=(1.0, 2.0), *, axis: int = -1
                ) -> tuple[np.ndarray, np.ndarray]:
    """Forward and backward amplitudes at shaft orders (exact between FFT bins).

    Returns
    -------
    forward, backward : ndarray of shape (..., n_orders)

    Examples
    --------
    >>> t = np.arange(10_000) / 10_000.0
    >>> fr = 31.7
    >>> x, y = np.cos(2 * np.pi * fr * t), -0.5 * np.sin(2 * np.pi * fr * t)   # backward-ish
    >>> fw, bw = order_whirl(x, y, 10_000.0, fr, [1.0])
    >>> round(float(fw[0]), 6), round(float(bw[0]), 6)
    (0.25, 0.75)
    """
    ax, px = order_lines(x, fs, speed_hz, orders, axis=axis)
    ay, py = order_lines(y, fs, speed_hz, orders, axis=axis)
    return forward_backward(ax * np.exp(1j * px), ay * np.exp(1j * py))
