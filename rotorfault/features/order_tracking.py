"""Computed order tracking of run-ups and coast-downs: shaft angle, angle grid, order spectra.

The shaft angle is built from a speed channel (integrated) or a once-per-revolution keyphasor
(a spline through the pulse times): :func:`shaft_angle`, :func:`keyphasor_edges`.  The x/y
signals are resampled to a uniform angle grid (:func:`resample_to_angle`), and each block of
``revs_per_step`` whole revolutions is transformed once (:func:`order_spectra`): order
``k / revs_per_step`` falls exactly on a bin, so 0.5X, 1X and 2X are measured without leakage
however fast the speed changes (Fyfe and Munck 1997, "Analysis of computed order tracking",
Mechanical Systems and Signal Processing 11(2), 187-205, doi:10.1006/mssp.1996.0056).  The
Bode table (speed, amplitude and phase per order and channel) reads the order lines:
:func:`bode_table`.

The transient features read from these (critical speeds, the half-critical 2X peak,
sub-synchronous onset, resonance shift) are in :mod:`rotorfault.features.resonance`; the
time-block cascades and orbits at chosen speeds in :mod:`rotorfault.features.cascades`.

Conventions
-----------
- Speeds are rotation frequencies in Hz (revolutions per second, the ``speed_hz`` of the rest
  of the feature stage; rpm = 60 Hz, rad/s = 2 pi Hz).  Times in s, angles in rad, amplitudes
  in the unit of the signals.
- Shaft angle ``theta``: 0 at the first keyphasor pulse (its rising edge) or, for a speed
  channel, at the first sample; it increases in the direction of rotation.
- Order ``n`` of a channel is ``A cos(n theta + phi)``: ``A`` zero-to-peak, ``phi`` the phase
  (rad).  The phase *lag* plotted on Bode plots is ``-phi``; it grows by about pi through a
  critical speed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft
from scipy.interpolate import CubicSpline, PchipInterpolator

from ._checks import as_signal, check_count, check_fs, check_orders

TWO_PI = 2.0 * np.pi


# --- shaft angle ----------------------------------------------------------------------------

def keyphasor_edges(keyphasor, fs: float) -> np.ndarray:
    """Times of the once-per-revolution pulses: rising edges through the mid level,
    interpolated between samples (the rule of :func:`~rotorfault.features.speed_from_keyphasor`).

    Parameters
    ----------
    keyphasor : array_like, shape (n_samples,)
        Pulse train (any levels), one pulse per revolution.
    fs : float
        Sample rate (Hz).

    Returns
    -------
    ndarray of shape (n_pulses,)
        Edge times (s from the first sample), increasing.

    Examples
    --------
    >>> kp = np.array([0, 0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0.0])
    >>> keyphasor_edges(kp, 10.0).tolist()
    [0.15, 0.65, 1.15]
    """
    fs = check_fs(fs)
    k = as_signal(keyphasor, "keyphasor", min_samples=4)
    if k.ndim != 1:
        raise ValueError(f"keyphasor must be one signal (1-D), got shape {k.shape}")
    lo, hi = float(k.min()), float(k.max())
    if hi - lo <= 0:
        raise ValueError("keyphasor is constant: no once-per-revolution pulses")
    mid = 0.5 * (lo + hi)
    i = np.flatnonzero((k[:-1] < mid) & (k[1:] >= mid))
    frac = (mid - k[i]) / (k[i + 1] - k[i])
    return (i + frac) / fs


def _angle(fs: float, speed_hz, keyphasor, n: int | None
           ) -> tuple[np.ndarray, float, float]:
    """Shaft angle per sample and the angle range it is trusted over (rad)."""
    if (speed_hz is None) == (keyphasor is None):
        raise ValueError("give exactly one of speed_hz (a speed channel) and keyphasor")
    if speed_hz is not None:
        sp = as_signal(speed_hz, "speed_hz", min_samples=2)
        if sp.ndim != 1:
            raise ValueError(f"speed_hz must be one channel (1-D), got shape {sp.shape}")
        if n is not None and sp.size != n:
            raise ValueError(f"speed_hz has {sp.size} samples, the signals {n}")
        if np.any(sp < 0):
            raise ValueError("speed_hz must be >= 0 (reverse rotation is not supported)")
        # trapezoidal rule: exact for a speed that is linear between samples
        theta = np.concatenate([[0.0], np.cumsum(0.5 * (sp[1:] + sp[:-1]))]) * (TWO_PI / fs)
        return theta, 0.0, float(theta[-1])
    kp = as_signal(keyphasor, "keyphasor", min_samples=4)
    if kp.ndim != 1:
        raise ValueError(f"keyphasor must be one signal (1-D), got shape {kp.shape}")
    if n is not None and kp.size != n:
        raise ValueError(f"keyphasor has {kp.size} samples, the signals {n}")
    edges = keyphasor_edges(kp, fs)
    if edges.size < 3:
        raise ValueError(f"keyphasor has {edges.size} pulse(s); need at least 3")
    rev = TWO_PI * np.arange(edges.size)
    t = np.arange(kp.size) / fs
    spline = CubicSpline(edges, rev)
    inside = (t >= edges[0]) & (t <= edges[-1])
    theta = np.empty(kp.size)
    theta[inside] = spline(t[inside])
    if np.any(np.diff(theta[inside]) < 0):   # irregular pulses: a monotone interpolant
        spline = PchipInterpolator(edges, rev)
        theta[inside] = spline(t[inside])
    # outside the pulses: straight on with the end speeds (not used by the order tracking)
    d0, d1 = float(spline(edges[0], 1)), float(spline(edges[-1], 1))
    before, after = t < edges[0], t > edges[-1]
    theta[before] = (t[before] - edges[0]) * max(d0, 0.0)
    theta[after] = rev[-1] + (t[after] - edges[-1]) * max(d1, 0.0)
    return theta, 0.0, float(rev[-1])


def shaft_angle(fs: float, *, speed_hz=None, keyphasor=None) -> np.ndarray:
    """Shaft angle at each sample from a speed channel or a keyphasor.

    Parameters
    ----------
    fs : float
        Sample rate (Hz).
    speed_hz : array_like of shape (n_samples,), optional
        Rotation frequency at each sample (Hz, >= 0); integrated by the trapezoidal rule from
        ``theta = 0`` at the first sample.
    keyphasor : array_like of shape (n_samples,), optional
        Once-per-revolution pulses; ``theta = 2 pi k`` at the ``k``-th rising edge, a cubic
        spline in between, and the end speeds carried on before the first and after the last
        pulse.  Give exactly one of ``speed_hz`` and ``keyphasor``.  The edges of a two-level
        pulse are only known to half a sample, so the angle is good to about ``pi f_r / fs``
        rad (0.03 rad at 50 Hz and 5 kHz); a speed channel is exact for a piecewise-linear
        speed.

    Returns
    -------
    ndarray of shape (n_samples,)
        Shaft angle (rad), non-decreasing.

    Examples
    --------
    >>> fs = 1000.0
    >>> t = np.arange(2000) / fs
    >>> theta = shaft_angle(fs, speed_hz=10.0 + 5.0 * t)     # 10 -> 20 Hz in 2 s
    >>> round(float(theta[-1] / (2 * np.pi)), 3)             # revolutions: 10 t + 2.5 t^2
    29.98
    """
    fs = check_fs(fs)
    return _angle(fs, speed_hz, keyphasor, None)[0]


@dataclass(frozen=True)
class AngleSignals:
    """Signals resampled to a uniform shaft-angle grid (:func:`resample_to_angle`).

    Attributes
    ----------
    angle : ndarray of shape (n_points,)
        Shaft angle of each point (rad); the first is a whole revolution, ``2 pi k``.
    time_s : ndarray of shape (n_points,)
        Time of each point (s from the first sample).
    signals : ndarray of shape (..., n_points)
        The signals at those points.
    samples_per_rev : int
    """

    angle: np.ndarray
    time_s: np.ndarray
    signals: np.ndarray
    samples_per_rev: int


def _resample(xm: np.ndarray, fs: float, theta: np.ndarray, lo: float, hi: float,
              samples_per_rev: int) -> AngleSignals:
    if np.any(np.diff(theta) < 0):
        raise ValueError("the shaft angle must not decrease")
    start = np.ceil(lo / TWO_PI - 1e-9)
    step = TWO_PI / samples_per_rev
    count = int(np.floor((hi - start * TWO_PI) / step + 1e-9)) + 1
    if count < samples_per_rev + 1:
        raise ValueError(f"the record holds {(hi - lo) / TWO_PI:.2f} revolutions; need at "
                         "least one whole revolution")
    angle = start * TWO_PI + step * np.arange(count)
    t = np.arange(theta.size) / fs
    # time of each grid angle; a flat stretch (speed 0) gives its first time
    keep = np.concatenate([[True], np.diff(theta) > 0])
    time = np.interp(angle, theta[keep], t[keep])
    values = CubicSpline(t, xm, axis=-1)(time)
    return AngleSignals(angle=angle, time_s=time, signals=values,
                        samples_per_rev=samples_per_rev)


def resample_to_angle(x, fs: float, *, speed_hz=None, keyphasor=None, samples_per_rev: int = 64,
                      axis: int = -1) -> AngleSignals:
    """Resample signals from time to shaft angle (computed order tracking).

    The grid starts at the first whole revolution of the angle (the first keyphasor pulse, or
    the first sample for a speed channel) and steps ``2 pi / samples_per_rev``; the signals are
    interpolated by a cubic spline in time.  There is no anti-alias filter: content above
    ``samples_per_rev / 2`` orders folds back, so choose ``samples_per_rev`` above twice the
    highest order present (at low speed the grid is coarser in time than the samples).

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signals (time along ``axis``).
    fs : float
        Sample rate (Hz).
    speed_hz, keyphasor : array_like of shape (n_samples,)
        The speed reference (exactly one; see :func:`shaft_angle`).
    samples_per_rev : int
        Points per revolution (>= 8).
    axis : int
        Time axis of ``x``.

    Returns
    -------
    AngleSignals

    Examples
    --------
    >>> fs = 5000.0
    >>> t = np.arange(10_000) / fs
    >>> speed = 20.0 + 10.0 * t
    >>> x = np.cos(2 * np.pi * (20.0 * t + 5.0 * t**2))          # 1X of a run-up
    >>> a = resample_to_angle(x, fs, speed_hz=speed, samples_per_rev=32)
    >>> bool(np.allclose(a.signals, np.cos(a.angle), atol=1e-6))   # a pure cosine in angle
    True
    """
    fs = check_fs(fs)
    spr = check_count(samples_per_rev, "samples_per_rev", 8)
    xm = as_signal(x, axis=axis)
    theta, lo, hi = _angle(fs, speed_hz, keyphasor, xm.shape[-1])
    return _resample(xm, fs, theta, lo, hi, spr)


# --- order spectra and the Bode table -------------------------------------------------------

@dataclass(frozen=True)
class OrderSpectra:
    """Order spectra of consecutive blocks of whole revolutions (:func:`order_spectra`).

    Attributes
    ----------
    orders : ndarray of shape (n_bins,)
        Orders of the bins, ``k / revs_per_step`` for
        ``k = 0 .. samples_per_rev * revs_per_step / 2``.
    speed_hz : ndarray of shape (n_steps,)
        Mean rotation frequency of each block (revolutions / duration, Hz).
    time_s : ndarray of shape (n_steps,)
        Centre time of each block (s).
    spectrum : ndarray of shape (..., n_steps, n_bins), complex
        ``c`` per bin: the order line is ``|c| cos(n theta + arg c)`` (bin 0: the mean).
    revs_per_step : int
    samples_per_rev : int
    """

    orders: np.ndarray
    speed_hz: np.ndarray
    time_s: np.ndarray
    spectrum: np.ndarray
    revs_per_step: int
    samples_per_rev: int

    @property
    def amplitude(self) -> np.ndarray:
        """Zero-to-peak amplitudes, shape (..., n_steps, n_bins)."""
        return np.abs(self.spectrum)

    @property
    def speed_rpm(self) -> np.ndarray:
        """Mean speed of each block (rpm)."""
        return 60.0 * self.speed_hz


def _blocks(angle_signals: AngleSignals, revs: int, hop_revs: int
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Start indices, mean speeds (Hz) and centre times of the blocks on an angle grid."""
    spr = angle_signals.samples_per_rev
    length = revs * spr
    n_pts = angle_signals.angle.size
    starts = np.arange(0, n_pts - length, hop_revs * spr)   # the end point is the next start
    if starts.size == 0:
        raise ValueError(f"the record holds {(n_pts - 1) / spr:.2f} revolutions, fewer than "
                         f"revs_per_step={revs}")
    t0 = angle_signals.time_s[starts]
    t1 = angle_signals.time_s[starts + length]
    dur = t1 - t0
    if np.any(dur <= 0):
        raise ValueError("a block of revolutions takes no time: check the speed reference")
    return starts, revs / dur, 0.5 * (t0 + t1)


def _spectra(angle_signals: AngleSignals, revs: int, hop_revs: int) -> OrderSpectra:
    spr = angle_signals.samples_per_rev
    length = revs * spr
    starts, speed, centre = _blocks(angle_signals, revs, hop_revs)
    idx = starts[:, None] + np.arange(length)[None, :]
    blocks = angle_signals.signals[..., idx]                  # (..., n_steps, length)
    c = scipy.fft.rfft(blocks, axis=-1) * (2.0 / length)
    c[..., 0] *= 0.5
    if length % 2 == 0:
        c[..., -1] *= 0.5
    # theta of each block starts at a whole revolution: the phase needs no correction
    return OrderSpectra(orders=np.arange(c.shape[-1]) / revs, speed_hz=speed, time_s=centre,
                        spectrum=c, revs_per_step=revs, samples_per_rev=spr)


def order_spectra(x, fs: float, *, speed_hz=None, keyphasor=None, revs_per_step: int = 2,
                  hop_revs: int | None = None, samples_per_rev: int = 64,
                  axis: int = -1) -> OrderSpectra:
    """Order spectrum of each block of ``revs_per_step`` whole revolutions (order waterfall).

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signals, e.g. ``np.stack([x, y])`` for both probes.
    fs : float
        Sample rate (Hz).
    speed_hz, keyphasor : array_like of shape (n_samples,)
        The speed reference (exactly one; see :func:`shaft_angle`).
    revs_per_step : int
        Revolutions per block; the order resolution is ``1 / revs_per_step`` (2: 0.5X is a bin).
    hop_revs : int, optional
        Revolutions from one block to the next (default ``revs_per_step``: no overlap).
    samples_per_rev : int
        Angle points per revolution (orders up to half of it).
    axis : int
        Time axis of ``x``.

    Returns
    -------
    OrderSpectra

    Examples
    --------
    >>> fs = 5000.0
    >>> t = np.arange(20_000) / fs
    >>> rev = 10.0 * t + 2.5 * t**2                         # 10 -> 30 Hz
    >>> x = 2.0 * np.cos(2 * np.pi * rev) + 0.5 * np.cos(4 * np.pi * rev)
    >>> s = order_spectra(x, fs, speed_hz=10.0 + 5.0 * t, revs_per_step=2)
    >>> s.orders[[2, 4]].tolist(), np.round(s.amplitude[-1, [2, 4]], 6).tolist()
    ([1.0, 2.0], [2.0, 0.5])
    """
    fs = check_fs(fs)
    revs = check_count(revs_per_step, "revs_per_step")
    hop = revs if hop_revs is None else check_count(hop_revs, "hop_revs")
    ang = resample_to_angle(x, fs, speed_hz=speed_hz, keyphasor=keyphasor,
                            samples_per_rev=samples_per_rev, axis=axis)
    return _spectra(ang, revs, hop)


@dataclass(frozen=True)
class BodeTable:
    """Order amplitudes and phases against speed (:func:`bode_table`).

    Attributes
    ----------
    speed_hz : ndarray of shape (n_steps,)
        Mean rotation frequency of each block (Hz).
    time_s : ndarray of shape (n_steps,)
        Centre time of each block (s).
    orders : ndarray of shape (n_orders,)
    amplitude : ndarray of shape (..., n_steps, n_orders)
        Zero-to-peak amplitude (unit of the signals).
    phase : ndarray of shape (..., n_steps, n_orders)
        Phase ``phi`` (rad) of ``A cos(n theta + phi)``, in (-pi, pi]; the lag is ``-phi``.
    """

    speed_hz: np.ndarray
    time_s: np.ndarray
    orders: np.ndarray
    amplitude: np.ndarray
    phase: np.ndarray

    @property
    def speed_rpm(self) -> np.ndarray:
        """Mean speed of each block (rpm)."""
        return 60.0 * self.speed_hz

    def column(self, order: float) -> int:
        """Index of ``order`` in :attr:`orders` (``ValueError`` if it is not there)."""
        hit = np.flatnonzero(np.isclose(self.orders, order, rtol=0, atol=1e-9))
        if hit.size == 0:
            raise ValueError(f"order {order:g} is not in the table (orders "
                             f"{', '.join(f'{o:g}' for o in self.orders)})")
        return int(hit[0])

    def phasor(self, order: float) -> np.ndarray:
        """Complex ``A e^{i phi}`` of one order, shape (..., n_steps) (the polar plot)."""
        k = self.column(order)
        return self.amplitude[..., k] * np.exp(1j * self.phase[..., k])


def _order_bins(orders, revs: int, spr: int) -> tuple[np.ndarray, np.ndarray]:
    arr = check_orders(orders)
    bins = arr * revs
    if np.any(np.abs(bins - np.round(bins)) > 1e-9):
        bad = arr[np.abs(bins - np.round(bins)) > 1e-9]
        raise ValueError(f"order(s) {', '.join(f'{o:g}' for o in bad)} are not multiples of "
                         f"1/revs_per_step = 1/{revs}; choose revs_per_step so that every "
                         "order times it is a whole number")
    top = spr / 2 - 1
    if arr.max() > top:
        raise ValueError(f"order {arr.max():g} needs samples_per_rev > {2 * (arr.max() + 1):g} "
                         f"(got {spr})")
    return arr, np.round(bins).astype(int)


def bode_table(x, fs: float, *, speed_hz=None, keyphasor=None, orders=(0.5, 1.0, 2.0),
               revs_per_step: int = 2, hop_revs: int | None = None,
               samples_per_rev: int = 64, axis: int = -1) -> BodeTable:
    """Amplitude and phase of shaft orders against speed, one row per block of revolutions.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signals, e.g. ``np.stack([x, y])`` (one table per channel).
    fs : float
        Sample rate (Hz).
    speed_hz, keyphasor : array_like of shape (n_samples,)
        The speed reference (exactly one; see :func:`shaft_angle`).
    orders : sequence of float
        Orders to tabulate; each times ``revs_per_step`` must be a whole number.
    revs_per_step, hop_revs, samples_per_rev, axis
        As in :func:`order_spectra`.

    Returns
    -------
    BodeTable

    Examples
    --------
    >>> fs = 5000.0
    >>> t = np.arange(20_000) / fs
    >>> rev = 10.0 * t + 2.5 * t**2
    >>> x = 3.0 * np.cos(2 * np.pi * rev - 0.4) + 0.2 * np.cos(np.pi * rev)
    >>> b = bode_table(x, fs, speed_hz=10.0 + 5.0 * t, orders=[0.5, 1])
    >>> np.round(b.amplitude[10], 6).tolist(), round(float(b.phase[10, 1]), 6)
    ([0.2, 3.0], -0.4)
    """
    fs = check_fs(fs)
    revs = check_count(revs_per_step, "revs_per_step")
    spr = check_count(samples_per_rev, "samples_per_rev", 8)
    arr, bins = _order_bins(orders, revs, spr)
    spec = order_spectra(x, fs, speed_hz=speed_hz, keyphasor=keyphasor, revs_per_step=revs,
                         hop_revs=hop_revs, samples_per_rev=spr, axis=axis)
    c = spec.spectrum[..., bins]
    return BodeTable(speed_hz=spec.speed_hz, time_s=spec.time_s, orders=arr,
                     amplitude=np.abs(c), phase=np.angle(c))



__all__ = [
    "AngleSignals", "BodeTable", "OrderSpectra", "bode_table", "keyphasor_edges",
    "order_spectra", "resample_to_angle", "shaft_angle",
]
