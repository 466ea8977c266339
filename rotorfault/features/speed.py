"""Shaft speed from the vibration signals alone, or from a keyphasor."""

from __future__ import annotations

import numpy as np

from ._checks import as_signal, check_fs
from .spectrum import windowed_rfft

#: Harmonics scored by the comb search.
COMB_HARMONICS = 6


def speed_from_keyphasor(keyphasor, fs: float) -> float:
    """Rotation frequency (Hz) from a once-per-revolution pulse train: rising edges through
    the mid level (interpolated between samples), period by a least-squares line through all
    edge times.

    Examples
    --------
    >>> t = np.arange(10_000) / 10_000.0
    >>> kp = (np.mod(2 * np.pi * 24.7 * t, 2 * np.pi) < 0.2).astype(float)
    >>> round(speed_from_keyphasor(kp, 10_000.0), 2)
    24.7
    """
    fs = check_fs(fs)
    k = as_signal(keyphasor, "keyphasor", min_samples=4)
    if k.ndim != 1:
        raise ValueError("keyphasor must be one signal (1-D)")
    lo, hi = float(k.min()), float(k.max())
    if hi - lo <= 0:
        raise ValueError("keyphasor is constant: no once-per-revolution pulses")
    mid = 0.5 * (lo + hi)
    i = np.flatnonzero((k[:-1] < mid) & (k[1:] >= mid))
    if i.size < 2:
        raise ValueError(f"keyphasor has {i.size} pulse(s); need at least 2")
    frac = (mid - k[i]) / (k[i + 1] - k[i])
    edges = (i + frac) / fs
    # least-squares period over all edges: sample quantisation of the edges averages out
    idx = np.arange(edges.size, dtype=float)
    period = np.polyfit(idx, edges, 1)[0]
    return float(1.0 / period)


def estimate_speed(x, y, fs: float, *, keyphasor=None, speed_range_hz=(1.0, None)) -> float:
    """Rotation frequency (Hz) of an x/y probe pair, with no tachometer.

    With a ``keyphasor`` the pulse train decides (:func:`speed_from_keyphasor`).  Otherwise the
    spectral peaks of ``x`` and ``y`` are candidates for 1X, each scored by the harmonic comb
    ``sum_k sqrt(P(k f)) / k`` (``k = 1..6``), which prefers the fundamental of the line family
    over a sub-synchronous line (oil whirl near 0.45X has no harmonic comb; 0.5X is scored
    against 1X, 2X, ...); the winner is refined by parabolic interpolation of its peak.

    Limits (measured on the default simulated dataset at 20 dB: 78 % of records within 0.5 %):
    a locked 0.5X or 1/3X sub-harmonic that dominates the 1X family is taken for 1X (period
    doubling looks like a slower rotor with strong harmonics), and a whirl or resonance line
    much stronger than 1X and its harmonics wins too.  Give the speed or a keyphasor when it
    matters.

    Parameters
    ----------
    x, y : array_like, shape (n_samples,)
        Horizontal and vertical displacements.
    fs : float
        Sample rate (Hz).
    keyphasor : array_like, optional
        Once-per-revolution pulse train of the same length.
    speed_range_hz : (float, float or None)
        Search range for 1X (Hz); the upper end defaults to ``fs / (2 * 6)`` so that the comb
        stays below Nyquist.

    Returns
    -------
    speed_hz : float

    Examples
    --------
    >>> t = np.arange(10_000) / 10_000.0
    >>> fr = 41.37
    >>> x = np.cos(2 * np.pi * fr * t) + 0.6 * np.cos(2 * np.pi * 2 * fr * t)
    >>> y = np.sin(2 * np.pi * fr * t) + 0.7 * np.cos(2 * np.pi * 0.44 * fr * t)  # oil whirl
    >>> abs(estimate_speed(x, y, 10_000.0) / fr - 1) < 1e-3
    True
    """
    fs = check_fs(fs)
    if keyphasor is not None:
        return speed_from_keyphasor(keyphasor, fs)
    xm = as_signal(x, "x")
    ym = as_signal(y, "y")
    if xm.ndim != 1 or xm.shape != ym.shape:
        raise ValueError("x and y must be 1-D signals of the same length")
    n = xm.size
    lo = float(speed_range_hz[0]) if speed_range_hz[0] is not None else 1.0
    hi = speed_range_hz[1]
    hi = fs / (2.0 * COMB_HARMONICS) if hi is None else float(hi)
    if not 0 < lo < hi:
        raise ValueError(f"speed_range_hz={speed_range_hz} must satisfy 0 < low < high")
    spec = windowed_rfft(np.stack([xm - xm.mean(), ym - ym.mean()]))
    power = np.sum(np.abs(spec) ** 2, axis=0)
    if not np.any(power[1:] > 0):
        raise ValueError("x and y are constant: no vibration to take a speed from")
    df = fs / n
    amp = np.sqrt(power)
    lo_bin, hi_bin = max(int(np.ceil(lo / df)), 2), min(int(hi / df), power.size - 2)
    if hi_bin <= lo_bin:
        raise ValueError("the record is too short for the speed range")
    seg = amp[lo_bin: hi_bin + 1]
    is_peak = np.r_[False, (seg[1:-1] > seg[:-2]) & (seg[1:-1] >= seg[2:]), False]
    peaks = np.flatnonzero(is_peak) + lo_bin
    if peaks.size == 0:
        raise ValueError("no spectral peak in the speed range")
    peaks = peaks[np.argsort(amp[peaks])[::-1][:12]]
    floor = np.median(amp[1:])

    def refine(b: int) -> float:
        a0, a1, a2 = np.log(amp[b - 1] + 1e-300), np.log(amp[b] + 1e-300), np.log(
            amp[b + 1] + 1e-300)
        den = a0 - 2 * a1 + a2
        return b + (0.5 * (a0 - a2) / den if den != 0 else 0.0)

    def line(f: float) -> float:
        b = f / df
        if b >= power.size - 2:
            return 0.0
        j = int(round(b))
        return float(amp[max(j - 1, 0): j + 2].max())

    best, best_score = None, -np.inf
    for b in peaks:
        f = refine(int(b)) * df
        score = sum(max(line(k * f) - floor, 0.0) / k for k in range(1, COMB_HARMONICS + 1))
        if score > best_score:
            best, best_score = f, score
    f0 = _refine_with_harmonics(best, amp, df, floor, refine)
    return float(_maximise_line_power(xm, ym, fs, f0, df))


def _maximise_line_power(x: np.ndarray, y: np.ndarray, fs: float, f0: float, df: float
                         ) -> float:
    """Final refinement: the speed whose harmonics 1X..6X (those below Nyquist) hold the most
    fitted power in x and y (golden-section search over +-0.25 bin); the exact windowed-line fit
    of :func:`~rotorfault.features.spectrum.order_lines` makes the optimum sharp."""
    from .spectrum import _HALF_BINS, fit_lines_masked, windowed_rfft

    n = x.size
    spec = windowed_rfft(np.stack([x - x.mean(), y - y.mean()]))
    top = max(1, min(COMB_HARMONICS, int((0.5 * fs - (_HALF_BINS + 2) * df) // (f0 + df))))
    orders = np.arange(1.0, top + 1.0)
    active = np.ones((2, orders.size), dtype=bool)

    def power(f: float) -> float:
        amp, _ = fit_lines_masked(spec, n, fs, np.array([f, f]), orders, active)
        return float(np.sum(amp**2))

    lo, hi = f0 - 0.25 * df, f0 + 0.25 * df
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    pa, pb = power(a), power(b)
    for _ in range(24):
        if pa > pb:
            hi, b, pb = b, a, pa
            a = hi - ratio * (hi - lo)
            pa = power(a)
        else:
            lo, a, pa = a, b, pb
            b = lo + ratio * (hi - lo)
            pb = power(b)
    return 0.5 * (lo + hi)


def _refine_with_harmonics(f: float, amp: np.ndarray, df: float, floor: float, refine) -> float:
    """Average the fundamental over the clear harmonics ``k f`` (peak located to a fraction of a
    bin near each), weighted by amplitude times ``k``: the k-th line pins ``f`` k times more
    finely."""
    num = den = 0.0
    for k in range(1, COMB_HARMONICS + 1):
        b = int(round(k * f / df))
        if b < 2 or b > amp.size - 3:
            break
        j = b - 1 + int(np.argmax(amp[b - 1: b + 2]))
        if amp[j] < 10.0 * floor or not (amp[j] >= amp[j - 1] and amp[j] >= amp[j + 1]):
            continue
        fk = refine(j) * df / k
        if abs(fk - f) > 0.5 * df:
            continue
        w = amp[j] * k
        num += w * fk
        den += w
    return num / den if den > 0 else f
