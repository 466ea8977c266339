"""Cascades and orbits of a run-up or coast-down, the data of the rotordynamic plots.

- Time-block cascades with the speed of each block: the amplitude spectrum
  (:func:`waterfall`) and the full spectrum of ``x + i y``, forward and backward whirl
  (:func:`full_spectrum_cascade`), as a :class:`Cascade`;
- the orbit over whole revolutions where the speed is closest to chosen targets, on the angle
  grid of :mod:`rotorfault.features.order_tracking`: :func:`orbits_at_speeds`
  (:class:`OrbitSlice`).

The speed comes from a speed channel or a keyphasor as in
:func:`~rotorfault.features.shaft_angle`; speeds in Hz, times in s, angles in rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import as_signal, check_count, check_fs, check_positive
from .full_spectrum import full_spectrum
from .order_tracking import TWO_PI, _angle, _blocks, _resample
from .spectrum import amplitude_spectrum

# --- cascades -------------------------------------------------------------------------------

@dataclass(frozen=True)
class Cascade:
    """Spectra of consecutive time blocks with their speeds (:func:`waterfall`,
    :func:`full_spectrum_cascade`).

    Attributes
    ----------
    freqs_hz : ndarray of shape (n_freqs,)
        Frequencies (Hz); signed (forward > 0, backward < 0) for a full-spectrum cascade.
    speed_hz : ndarray of shape (n_steps,)
        Mean rotation frequency of each block (Hz).
    time_s : ndarray of shape (n_steps,)
        Centre time of each block (s).
    amplitude : ndarray of shape (..., n_steps, n_freqs)
        Hann-windowed, amplitude-corrected spectra (unit of the signals).
    full : bool
        True for a full spectrum (of ``x + i y``).
    """

    freqs_hz: np.ndarray
    speed_hz: np.ndarray
    time_s: np.ndarray
    amplitude: np.ndarray
    full: bool

    @property
    def speed_rpm(self) -> np.ndarray:
        return 60.0 * self.speed_hz


def _time_blocks(n: int, fs: float, theta: np.ndarray, nperseg, noverlap
                 ) -> tuple[np.ndarray, int, np.ndarray, np.ndarray]:
    if nperseg is None:
        nperseg = int(min(n, max(256, 2 ** int(np.floor(np.log2(max(n // 16, 1)))))))
    seg = check_count(nperseg, "nperseg", 16)
    if seg > n:
        raise ValueError(f"nperseg={seg} exceeds the {n} samples of the record")
    over = seg // 2 if noverlap is None else noverlap
    if isinstance(over, bool) or not isinstance(over, int | np.integer) or not 0 <= over < seg:
        raise ValueError(f"noverlap={noverlap!r} must be an integer in [0, nperseg={seg})")
    starts = np.arange(0, n - seg + 1, seg - over)
    end = starts + seg - 1
    dur = (end - starts) / fs
    speed = (theta[end] - theta[starts]) / (TWO_PI * dur)
    return starts, seg, speed, (starts + end) / (2 * fs)


def waterfall(x, fs: float, *, speed_hz=None, keyphasor=None, nperseg: int | None = None,
              noverlap: int | None = None, axis: int = -1) -> Cascade:
    """Waterfall (cascade) data: the amplitude spectrum of each time block and its speed.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signals (time along ``axis``).
    fs : float
        Sample rate (Hz).
    speed_hz, keyphasor : array_like of shape (n_samples,)
        The speed reference (exactly one; see :func:`~rotorfault.features.shaft_angle`).
    nperseg : int, optional
        Samples per block (default: a power of two near 1/16 of the record, at least 256).
    noverlap : int, optional
        Samples shared by consecutive blocks (default ``nperseg // 2``).
    axis : int
        Time axis of ``x``.

    Returns
    -------
    Cascade
        One-sided spectra (:func:`~rotorfault.features.amplitude_spectrum` per block).

    Examples
    --------
    >>> fs = 2000.0
    >>> t = np.arange(8000) / fs
    >>> w = waterfall(np.cos(2 * np.pi * 50 * t), fs, speed_hz=np.full(t.size, 50.0),
    ...               nperseg=400)
    >>> float(w.freqs_hz[w.amplitude[0].argmax()]), round(float(w.amplitude[0].max()), 6)
    (50.0, 1.0)
    """
    fs = check_fs(fs)
    xm = as_signal(x, axis=axis)
    n = xm.shape[-1]
    theta = _angle(fs, speed_hz, keyphasor, n)[0]
    starts, seg, speed, centre = _time_blocks(n, fs, theta, nperseg, noverlap)
    blocks = xm[..., starts[:, None] + np.arange(seg)[None, :]]
    freqs, amp = amplitude_spectrum(blocks, fs)
    return Cascade(freqs_hz=freqs, speed_hz=speed, time_s=centre, amplitude=amp, full=False)


def full_spectrum_cascade(x, y, fs: float, *, speed_hz=None, keyphasor=None,
                          nperseg: int | None = None, noverlap: int | None = None,
                          axis: int = -1) -> Cascade:
    """Full-spectrum cascade data: forward (> 0 Hz) and backward (< 0 Hz) whirl per time block.

    Parameters
    ----------
    x, y : array_like, shape (..., n_samples)
        Horizontal and vertical displacements.
    fs : float
        Sample rate (Hz).
    speed_hz, keyphasor, nperseg, noverlap, axis
        As in :func:`waterfall`.

    Returns
    -------
    Cascade
        Two-sided spectra of ``x + i y`` (:func:`~rotorfault.features.full_spectrum` per block).

    Examples
    --------
    >>> fs = 2000.0
    >>> t = np.arange(8000) / fs
    >>> c = full_spectrum_cascade(np.cos(2 * np.pi * 50 * t), -np.sin(2 * np.pi * 50 * t),
    ...                           fs, speed_hz=np.full(t.size, 50.0), nperseg=400)
    >>> float(c.freqs_hz[c.amplitude[0].argmax()])                 # backward whirl
    -50.0
    """
    fs = check_fs(fs)
    xm = as_signal(x, "x", axis=axis)
    ym = as_signal(y, "y", axis=axis)
    if xm.shape != ym.shape:
        raise ValueError(f"x and y must have the same shape, got {xm.shape} and {ym.shape}")
    n = xm.shape[-1]
    theta = _angle(fs, speed_hz, keyphasor, n)[0]
    starts, seg, speed, centre = _time_blocks(n, fs, theta, nperseg, noverlap)
    idx = starts[:, None] + np.arange(seg)[None, :]
    freqs, amp = full_spectrum(xm[..., idx], ym[..., idx], fs)
    return Cascade(freqs_hz=freqs, speed_hz=speed, time_s=centre, amplitude=amp, full=True)


# --- orbits at chosen speeds ----------------------------------------------------------------

@dataclass(frozen=True)
class OrbitSlice:
    """Whole revolutions of the orbit around a chosen speed (:func:`orbits_at_speeds`).

    Attributes
    ----------
    speed_hz : float
        Mean speed over the slice (Hz).
    time_s : float
        Centre time (s).
    angle : ndarray of shape (n_points,)
        Shaft angle (rad); the first point is a keyphasor instant (a whole revolution).
    x, y : ndarray of shape (n_points,)
        Displacements (unit of the signals), order-filtered if asked.
    """

    speed_hz: float
    time_s: float
    angle: np.ndarray
    x: np.ndarray
    y: np.ndarray

    @property
    def speed_rpm(self) -> float:
        return 60.0 * self.speed_hz


def orbits_at_speeds(x, y, fs: float, speeds_hz, *, speed_hz=None, keyphasor=None,
                     revs: int = 2, samples_per_rev: int = 128, max_order: float | None = None,
                     tolerance: float = 0.05) -> tuple[OrbitSlice, ...]:
    """The orbit over ``revs`` whole revolutions where the speed is closest to each target.

    Parameters
    ----------
    x, y : array_like of shape (n_samples,)
        Horizontal and vertical displacements.
    fs : float
        Sample rate (Hz).
    speeds_hz : sequence of float
        Target speeds (Hz).
    speed_hz, keyphasor : array_like of shape (n_samples,)
        The speed reference (exactly one; see :func:`~rotorfault.features.shaft_angle`).
    revs : int
        Revolutions per orbit.
    samples_per_rev : int
        Points per revolution.
    max_order : float, optional
        Keep only orders up to this one (removes noise and the mean is kept); default: all.
    tolerance : float
        A target further than this share from every block's speed is an error.

    Returns
    -------
    tuple of OrbitSlice
        One per target, in the order given (the first pass when the record passes it twice).

    Examples
    --------
    >>> fs = 5000.0
    >>> t = np.arange(20_000) / fs
    >>> rev = 10.0 * t + 2.5 * t**2
    >>> (o,) = orbits_at_speeds(np.cos(2 * np.pi * rev), np.sin(2 * np.pi * rev), fs, [20.0],
    ...                         speed_hz=10.0 + 5.0 * t)
    >>> round(o.speed_hz, 1), bool(np.allclose(np.hypot(o.x, o.y), 1.0, atol=1e-6))
    (20.0, True)
    """
    fs = check_fs(fs)
    xm = as_signal(x, "x")
    ym = as_signal(y, "y")
    if xm.ndim != 1 or xm.shape != ym.shape:
        raise ValueError(f"x and y must be 1-D of the same length, got {xm.shape} and "
                         f"{ym.shape}")
    targets = np.asarray(speeds_hz, dtype=np.float64).ravel()
    if targets.size == 0 or not np.all(np.isfinite(targets)) or np.any(targets <= 0):
        raise ValueError(f"speeds_hz={speeds_hz!r} must be positive numbers of Hz")
    nrev = check_count(revs, "revs")
    spr = check_count(samples_per_rev, "samples_per_rev", 8)
    tol = check_positive(tolerance, "tolerance")
    if max_order is not None:
        max_order = check_positive(max_order, "max_order")
    theta, lo, hi = _angle(fs, speed_hz, keyphasor, xm.size)
    ang = _resample(np.stack([xm, ym]), fs, theta, lo, hi, spr)
    starts, speed, centre = _blocks(ang, nrev, 1)
    length = nrev * spr
    out = []
    for target in targets:
        miss = np.abs(speed - target)
        i = int(np.argmax(miss <= miss.min() * (1 + 1e-9) + 1e-12))   # first of the closest
        if miss[i] > tol * target:
            raise ValueError(f"speed {target:g} Hz ({60 * target:g} rpm) is not reached: the "
                             f"record spans {speed.min():g}-{speed.max():g} Hz "
                             f"({60 * speed.min():g}-{60 * speed.max():g} rpm)")
        seg = ang.signals[:, starts[i]: starts[i] + length]
        if max_order is not None:
            c = np.fft.rfft(seg, axis=-1)
            c[:, np.arange(c.shape[-1]) / nrev > max_order + 1e-9] = 0.0
            seg = np.fft.irfft(c, n=length, axis=-1)
        out.append(OrbitSlice(speed_hz=float(speed[i]), time_s=float(centre[i]),
                              angle=ang.angle[starts[i]: starts[i] + length].copy(),
                              x=seg[0].copy(), y=seg[1].copy()))
    return tuple(out)


__all__ = ["Cascade", "OrbitSlice", "full_spectrum_cascade", "orbits_at_speeds", "waterfall"]
