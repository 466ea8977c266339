"""Computed order tracking of run-ups and coast-downs, and the transient features read from it.

The shaft angle is built from a speed channel (integrated) or a once-per-revolution keyphasor
(a spline through the pulse times), the x/y signals are resampled to a uniform angle grid, and
each block of ``revs_per_step`` whole revolutions is transformed once: order ``k / revs_per_step``
falls exactly on a bin, so 0.5X, 1X and 2X are measured without leakage however fast the speed
changes (Fyfe and Munck 1997, "Analysis of computed order tracking", Mechanical Systems and
Signal Processing 11(2), 187-205, doi:10.1006/mssp.1996.0056).  From the per-block order lines:

- the Bode table (speed, amplitude and phase per order and channel): :func:`bode_table`;
- critical speeds from the 1X peaks with the API 684 amplification factor by the half-power
  method, ``AF = N_c / (N_2 - N_1)``: :func:`critical_speeds`;
- the 2X peak near half the critical (the cracked-shaft signature): :func:`half_critical_2x_peak`;
- where sub-synchronous motion starts: :func:`subsynchronous_ratio`, :func:`subsynchronous_onset`;
- the shift of a resonance from a reference (healthy linear) critical: :func:`resonance_shift`.

Time-block cascades (:func:`waterfall`, :func:`full_spectrum_cascade`) and orbits at chosen
speeds (:func:`orbits_at_speeds`) complete what the rotordynamic plots need.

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
from scipy.signal import find_peaks

from ._checks import as_signal, check_fs
from .full_spectrum import full_spectrum
from .spectrum import amplitude_spectrum

TWO_PI = 2.0 * np.pi
#: Half-power level of a resonance peak, as a share of the peak amplitude.
HALF_POWER = 1.0 / np.sqrt(2.0)


# --- argument checks ------------------------------------------------------------------------

def _positive_int(value, name: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ValueError(f"{name}={value!r} must be an integer >= {minimum}")
    return int(value)


def _positive_float(value, name: str) -> float:
    if isinstance(value, bool | str) or not np.isscalar(value) or not np.isreal(value):
        raise ValueError(f"{name}={value!r} must be a positive number")
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name}={value!r} must be a positive number")
    return value


def _curve(speed_hz, values, values_name: str) -> tuple[np.ndarray, np.ndarray]:
    """A speed axis and one value per speed, as finite 1-D arrays of the same length."""
    sp = np.asarray(speed_hz, dtype=np.float64)
    va = np.asarray(values, dtype=np.float64)
    if sp.ndim != 1 or va.shape != sp.shape:
        raise ValueError(f"speed_hz and {values_name} must be 1-D of the same length, got "
                         f"shapes {sp.shape} and {va.shape}")
    if sp.size < 3:
        raise ValueError(f"need at least 3 speed steps, got {sp.size}")
    if not (np.all(np.isfinite(sp)) and np.all(np.isfinite(va))):
        raise ValueError(f"speed_hz and {values_name} must be finite")
    if np.any(sp < 0) or np.any(va < 0):
        raise ValueError(f"speed_hz and {values_name} must be >= 0")
    return sp, va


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
    spr = _positive_int(samples_per_rev, "samples_per_rev", 8)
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
    revs = _positive_int(revs_per_step, "revs_per_step")
    hop = revs if hop_revs is None else _positive_int(hop_revs, "hop_revs")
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
    arr = np.asarray(orders, dtype=np.float64).ravel()
    if arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"orders must be positive numbers, got {orders!r}")
    if np.unique(arr).size != arr.size:
        raise ValueError(f"orders must be distinct, got {orders!r}")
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
    revs = _positive_int(revs_per_step, "revs_per_step")
    spr = _positive_int(samples_per_rev, "samples_per_rev", 8)
    arr, bins = _order_bins(orders, revs, spr)
    spec = order_spectra(x, fs, speed_hz=speed_hz, keyphasor=keyphasor, revs_per_step=revs,
                         hop_revs=hop_revs, samples_per_rev=spr, axis=axis)
    c = spec.spectrum[..., bins]
    return BodeTable(speed_hz=spec.speed_hz, time_s=spec.time_s, orders=arr,
                     amplitude=np.abs(c), phase=np.angle(c))


# --- critical speeds ------------------------------------------------------------------------

@dataclass(frozen=True)
class CriticalSpeed:
    """A resonance peak of the 1X Bode plot (:func:`critical_speeds`).

    Attributes
    ----------
    speed_hz : float
        Peak speed ``N_c`` (Hz), refined by a parabola through the three steps around the peak.
    amplitude : float
        Peak amplitude (unit of the signals).
    lower_hz, upper_hz : float
        Half-power speeds ``N_1 < N_c < N_2`` where the amplitude is ``peak / sqrt(2)``
        (linear interpolation; NaN when the record does not reach them).
    amplification_factor : float
        API 684 ``AF = N_c / (N_2 - N_1)`` (NaN without both half-power speeds).  API 684
        treats a peak with ``AF < 2.5`` as critically damped, not as a critical speed.
    """

    speed_hz: float
    amplitude: float
    lower_hz: float
    upper_hz: float
    amplification_factor: float

    @property
    def speed_rpm(self) -> float:
        return 60.0 * self.speed_hz


def _parabola_peak(sp: np.ndarray, va: np.ndarray, i: int) -> tuple[float, float]:
    """Vertex of the parabola through the steps ``i - 1, i, i + 1`` (the step itself at an
    end or when the three do not make a maximum)."""
    if i <= 0 or i >= sp.size - 1:
        return float(sp[i]), float(va[i])
    xs, ys = sp[i - 1: i + 2], va[i - 1: i + 2]
    if np.unique(xs).size < 3:
        return float(sp[i]), float(va[i])
    a, b, c = np.polyfit(xs - xs[1], ys, 2)
    if a >= 0:
        return float(sp[i]), float(va[i])
    dx = float(np.clip(-b / (2 * a), xs[0] - xs[1], xs[2] - xs[1]))
    # the parabola's value at the (clipped) vertex: a vertex outside the three steps would
    # inflate the peak and with it the half-power level
    return float(xs[1] + dx), float(max(a * dx * dx + b * dx + c, ys[1]))


def _crossing(sp: np.ndarray, va: np.ndarray, i: int, level: float, step: int,
              vertex: tuple[float, float]) -> float:
    """Speed where ``va`` first falls below ``level`` walking from step ``i`` by ``step``,
    interpolated from the last point at or above ``level``: a step, or the parabola's
    ``vertex`` (speed, amplitude) when no step on that side reaches the level (on a jittery
    curve the peak step itself may lie below it)."""
    x0, y0 = vertex
    j = i
    while 0 <= j + step < sp.size:
        k = j + step
        if va[j] >= level and (sp[j] - x0) * step >= 0:
            x0, y0 = float(sp[j]), float(va[j])
        if va[k] < level:
            if (sp[k] - x0) * step <= 0 or y0 <= va[k]:
                return float("nan")
            f = (y0 - level) / (y0 - va[k])
            return float(x0 + f * (sp[k] - x0))
        j = k
    return float("nan")


def critical_speeds(speed_hz, amplitude, *, prominence: float = 0.25
                    ) -> tuple[CriticalSpeed, ...]:
    """Critical speeds from the 1X Bode amplitude, with the half-power amplification factor.

    The steps are sorted by speed (a coast-down works as a run-up), the peaks found with a
    prominence of at least ``prominence`` times the largest amplitude, and each peak's
    half-power speeds ``N_1``, ``N_2`` read where the amplitude falls to ``peak / sqrt(2)``
    on either side; ``AF = N_c / (N_2 - N_1)`` (API 684, 2nd ed. 2005, "Tutorial on the API
    standard paragraphs covering rotor dynamics", the half-power bandwidth method).  For a
    single-degree-of-freedom rotor with damping ratio ``zeta`` this is ``1 / (2 zeta)`` to
    first order.

    Parameters
    ----------
    speed_hz : array_like of shape (n_steps,)
        Speed of each step (Hz), e.g. :attr:`BodeTable.speed_hz`.
    amplitude : array_like of shape (n_steps,)
        1X amplitude of one channel at each step.
    prominence : float
        Smallest peak prominence kept, as a share of the largest amplitude (0 < p <= 1).

    Returns
    -------
    tuple of CriticalSpeed
        In increasing speed.

    Examples
    --------
    >>> r = np.linspace(0.5, 1.5, 2001)                      # speed / natural frequency
    >>> zeta = 0.05
    >>> amp = r**2 / np.sqrt((1 - r**2) ** 2 + (2 * zeta * r) ** 2)
    >>> (crit,) = critical_speeds(50.0 * r, amp)
    >>> round(crit.speed_hz, 2), round(crit.amplification_factor, 2)
    (50.13, 9.9)
    """
    sp, va = _curve(speed_hz, amplitude, "amplitude")
    p = _positive_float(prominence, "prominence")
    if p > 1:
        raise ValueError(f"prominence={prominence!r} must lie in (0, 1]")
    order = np.argsort(sp, kind="stable")
    sp, va = sp[order], va[order]
    top = float(va.max())
    if top <= 0:
        return ()
    peaks, _ = find_peaks(np.concatenate([[-np.inf], va, [-np.inf]]), prominence=p * top)
    out = []
    for i in peaks - 1:
        nc, peak = _parabola_peak(sp, va, int(i))
        level = HALF_POWER * peak
        n1 = _crossing(sp, va, int(i), level, -1, (nc, peak))
        n2 = _crossing(sp, va, int(i), level, +1, (nc, peak))
        af = nc / (n2 - n1) if np.isfinite(n1) and np.isfinite(n2) and n2 > n1 else np.nan
        out.append(CriticalSpeed(speed_hz=nc, amplitude=peak, lower_hz=n1, upper_hz=n2,
                                 amplification_factor=float(af)))
    return tuple(out)


def half_critical_2x_peak(speed_hz, amplitude_2x, critical_hz: float, *,
                          tolerance: float = 0.15) -> tuple[float, float]:
    """The largest 2X amplitude within ``(1 +- tolerance) * critical_hz / 2``.

    A breathing crack drives the 2X into the first critical when the shaft turns at half of
    it, so the 2X Bode plot peaks near ``N_c / 2`` (physics.md 3 and 11.4).

    Parameters
    ----------
    speed_hz : array_like of shape (n_steps,)
        Speed of each step (Hz).
    amplitude_2x : array_like of shape (n_steps,)
        2X amplitude of one channel.
    critical_hz : float
        The (1X) critical speed (Hz), from :func:`critical_speeds` or the linear model.
    tolerance : float
        Half-width of the search window, as a share of ``critical_hz / 2`` (0 < t < 1).

    Returns
    -------
    speed_hz, amplitude : float
        Peak speed (parabola through the three steps around the largest) and amplitude.

    Examples
    --------
    >>> sp = np.linspace(10, 60, 501)
    >>> a2 = 1.0 / np.hypot(1 - (2 * sp / 50.0) ** 2, 0.1)     # 2X resonance at 25 Hz
    >>> s, a = half_critical_2x_peak(sp, a2, 50.0)
    >>> round(s, 1), round(a, 1)
    (25.0, 10.0)
    """
    sp, va = _curve(speed_hz, amplitude_2x, "amplitude_2x")
    crit = _positive_float(critical_hz, "critical_hz")
    tol = _positive_float(tolerance, "tolerance")
    if tol >= 1:
        raise ValueError(f"tolerance={tolerance!r} must lie in (0, 1)")
    order = np.argsort(sp, kind="stable")
    sp, va = sp[order], va[order]
    lo, hi = (1 - tol) * crit / 2, (1 + tol) * crit / 2
    inside = np.flatnonzero((sp >= lo) & (sp <= hi))
    if inside.size == 0:
        raise ValueError(f"no speed step between {lo:g} and {hi:g} Hz (half the critical "
                         f"{crit:g} Hz +- {tol:g}); the record spans {sp[0]:g}-{sp[-1]:g} Hz")
    i = int(inside[np.argmax(va[inside])])
    s, a = _parabola_peak(sp, va, i)
    return float(np.clip(s, lo, hi)), a


# --- sub-synchronous motion -----------------------------------------------------------------

def subsynchronous_ratio(spectra: OrderSpectra, *, band: tuple[float, float] = (0.1, 0.95)
                         ) -> np.ndarray:
    """RMS of the order spectrum in a sub-synchronous band relative to the 1X amplitude.

    ``sqrt(sum_{lo <= n < hi} |c_n|^2) / |c_1|`` per block: 0.5X from a rub or looseness,
    oil whirl at 0.42-0.48X, whip at the first critical.  Blocks are rectangular in angle, so
    orders on the bin grid are exact and other lines spread over neighbouring bins; a band of
    several bins keeps most of their energy.

    Parameters
    ----------
    spectra : OrderSpectra
        From :func:`order_spectra` (``revs_per_step`` of 4 or more resolves 0.45X from 0.5X).
    band : (float, float)
        Orders ``[lo, hi)``, ``0 < lo < hi <= 1``.

    Returns
    -------
    ndarray of shape (..., n_steps)
        The ratio (inf where 1X is zero and the band is not).

    Examples
    --------
    >>> fs = 5000.0
    >>> t = np.arange(40_000) / fs
    >>> rev = 10.0 * t + 1.0 * t**2
    >>> x = np.cos(2 * np.pi * rev) + 0.3 * np.cos(2 * np.pi * 0.5 * rev)
    >>> s = order_spectra(x, fs, speed_hz=10.0 + 2.0 * t, revs_per_step=4)
    >>> round(float(subsynchronous_ratio(s)[5]), 6)
    0.3
    """
    if not isinstance(spectra, OrderSpectra):
        raise ValueError(f"spectra must be an OrderSpectra (order_spectra), got "
                         f"{type(spectra).__name__}")
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise ValueError(f"band={band!r} must be two orders (lo, hi)") from None
    if not (0 < lo < hi <= 1):
        raise ValueError(f"band={band!r} must satisfy 0 < lo < hi <= 1")
    o = spectra.orders
    sel = (o >= lo - 1e-12) & (o < hi - 1e-12)
    if not sel.any():
        raise ValueError(f"band={band!r} holds no bin at the resolution 1/"
                         f"{spectra.revs_per_step} order; widen it or raise revs_per_step")
    amp = spectra.amplitude
    one = amp[..., int(np.round(spectra.revs_per_step))]
    sub = np.sqrt(np.sum(amp[..., sel] ** 2, axis=-1))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(one > 0, sub / np.where(one > 0, one, 1.0),
                        np.where(sub > 0, np.inf, 0.0))


def subsynchronous_onset(speed_hz, ratio, *, threshold: float = 0.1, persist: int = 2
                         ) -> float:
    """Speed at which sub-synchronous motion starts: the first step (in record order) from
    which ``ratio`` stays at or above ``threshold`` for ``persist`` steps.

    The speed is interpolated linearly between that step and the one before, where the ratio
    crosses the threshold.

    Parameters
    ----------
    speed_hz : array_like of shape (n_steps,)
        Speed of each step (Hz), in record order (a coast-down reads from high speed down).
    ratio : array_like of shape (n_steps,)
        :func:`subsynchronous_ratio` of one channel (take the largest over channels for both).
    threshold : float
        Ratio of the band to 1X that counts as sub-synchronous motion (> 0).
    persist : int
        Steps in a row the ratio must stay at or above the threshold (>= 1).

    Returns
    -------
    float
        Onset speed (Hz); NaN when the ratio never crosses.

    Examples
    --------
    >>> sp = np.arange(10.0, 20.0)
    >>> subsynchronous_onset(sp, [0, 0, 0, 0.05, 0.15, 0.3, 0.3, 0.3, 0.3, 0.3])
    13.5
    """
    sp = np.asarray(speed_hz, dtype=np.float64)
    ra = np.asarray(ratio, dtype=np.float64)
    if sp.ndim != 1 or ra.shape != sp.shape or sp.size == 0:
        raise ValueError(f"speed_hz and ratio must be 1-D of the same length, got shapes "
                         f"{sp.shape} and {ra.shape}")
    if not np.all(np.isfinite(sp)) or np.any(np.isnan(ra)) or np.any(ra < 0):
        raise ValueError("speed_hz must be finite and ratio >= 0 (no NaN)")
    thr = _positive_float(threshold, "threshold")
    run = _positive_int(persist, "persist")
    above = ra >= thr
    for i in range(sp.size - run + 1):
        if above[i: i + run].all():
            if i == 0:
                return float(sp[0])
            f = (thr - ra[i - 1]) / (ra[i] - ra[i - 1]) if np.isfinite(ra[i]) else 1.0
            return float(sp[i - 1] + f * (sp[i] - sp[i - 1]))
    return float("nan")


def resonance_shift(measured_hz, reference_hz):
    """Relative shift of a resonance from its reference: ``(measured - reference) / reference``.

    Seed 002's natural-frequency migration: looseness lowers the resonance (negative shift),
    rub raises it (positive), against the healthy linear model's critical speed.  Any unit
    works as long as both are in the same one.

    Parameters
    ----------
    measured_hz : float or array_like
        Measured critical speed(s), e.g. :attr:`CriticalSpeed.speed_hz`.
    reference_hz : float or array_like
        Reference (healthy, linear) critical speed(s), broadcastable against ``measured_hz``.

    Returns
    -------
    float or ndarray

    Examples
    --------
    >>> resonance_shift(47.5, 50.0)
    -0.05
    """
    try:
        m = np.asarray(measured_hz, dtype=np.float64)
        r = np.asarray(reference_hz, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"measured_hz={measured_hz!r} and reference_hz={reference_hz!r} must "
                         "be numbers") from None
    if not (np.all(np.isfinite(m)) and np.all(m > 0)):
        raise ValueError(f"measured_hz={measured_hz!r} must be positive and finite")
    if not (np.all(np.isfinite(r)) and np.all(r > 0)):
        raise ValueError(f"reference_hz={reference_hz!r} must be positive and finite")
    out = (m - r) / r
    return float(out) if out.ndim == 0 else out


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
    seg = _positive_int(nperseg, "nperseg", 16)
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
        The speed reference (exactly one; see :func:`shaft_angle`).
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
        The speed reference (exactly one; see :func:`shaft_angle`).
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
    nrev = _positive_int(revs, "revs")
    spr = _positive_int(samples_per_rev, "samples_per_rev", 8)
    tol = _positive_float(tolerance, "tolerance")
    if max_order is not None:
        max_order = _positive_float(max_order, "max_order")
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


__all__ = [
    "AngleSignals", "BodeTable", "Cascade", "CriticalSpeed", "OrbitSlice", "OrderSpectra",
    "bode_table", "critical_speeds", "full_spectrum_cascade", "half_critical_2x_peak",
    "keyphasor_edges", "order_spectra", "orbits_at_speeds", "resample_to_angle",
    "resonance_shift", "shaft_angle", "subsynchronous_onset", "subsynchronous_ratio",
    "waterfall",
]
