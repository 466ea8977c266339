"""Shaft speed from the vibration signals alone, or from a keyphasor."""

from __future__ import annotations

import numpy as np
import scipy.fft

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

    With a ``keyphasor`` the pulse train decides (:func:`speed_from_keyphasor`).  Otherwise:

    1. *Comb.* The spectral peaks of the pair are candidates for 1X, each scored by the
       harmonic comb ``sum_k sqrt(P(k f)) / k`` (``k = 1..6``, ``P = |X|^2 + |Y|^2``).
    2. *Arbitration* on the full spectrum of ``z = x + i y`` (forward ``F`` and backward
       ``B`` magnitude of each line; directivity ``d = (F - B) / (F + B)``, the signed
       minor-to-major axis ratio of the line's orbit).  Physical basis: the unbalance force
       rotates with the shaft, so 1X is driven as a forward whirl, while locked sub-harmonics
       from looseness and rub are nearly rectilinear (vertical), and a crack 2X acting on the
       static sag is rectilinear or elliptical.  The comb cannot tell ``f`` from ``2 f`` by
       amplitudes alone (0.5X, 1X, 1.5X look exactly like 1X, 2X, 3X), so direction decides.
       Rules, applied to the comb winner ``f`` until none fires (at most four times):

       a. *Sub-harmonic*: a line at ``m f`` (``m = 2..5``) at least 0.25 of ``f``, forward
          (``d >= 0.5``) and more forward than ``f`` by 0.1 is 1X (the most forward of them).
       b. *Dominant harmonic*: a line at ``f / m`` (``m = 2, 3``) of at least 0.25 of ``f``
          (0.1 when it is more forward than ``f`` by 0.1) is 1X unless ``f`` is more
          forward than it by 0.1.
       c. *Whirl or whip* (once): the strongest peak above ``f``, at least 0.12 of it, not a
          harmonic or half order of ``f``, not a combination tone (``f + q``, ``|f - q|``,
          ``2 f - q``, ``2 q - f``) of ``f`` with a stronger line ``q``, and nearly as forward
          as ``f`` (``d >= d_f - 0.1``), is 1X: oil whirl (0.38-0.48X), quasi-periodic
          whirl and rub whip at the natural frequency all lie *below* the running speed.
    3. *Refinement*: parabolic interpolation over the clear harmonics, then the speed that
       maximises the fitted power of 1X..6X (exact windowed-line fit).

    Every line must also stand 5 times above the median spectral level, so broadband noise
    and a DC gap offset (removed first) do not matter.

    Limits, measured with ``benchmarks/bench_speed.py`` on the disk probes of the default
    simulated dataset (640 records, both presets, all fault combinations): at 0, 20 and 40 dB
    SNR, 94.8 % of the records within 0.5 % of the true speed (seed 3; seed 4: 95.2-95.5 %),
    against 81.6-82.0 % for the comb alone; a miss is a wrong line, not an inaccurate one (the
    fractions within 0.5 % and 2 % agree). What still fails: oil-film period doubling of the
    seed001 rotor where 0.5X is as forward as 1X (the estimate is 0.5X or 1/3X: nothing in ``x,
    y`` separates it from a rotor at half speed), quasi-periodic rub/looseness records of the
    lab rotor whose whip line and combination tones outweigh 1X (estimates 0.85-1.5X), and a
    crack 2X at 0.25-0.5 of a weak, nearly rectilinear 1X when 2X is clearly more forward (taken
    for 1X, estimate 2X). Give the speed or a keyphasor when it matters.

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
    lo = float(speed_range_hz[0]) if speed_range_hz[0] is not None else 1.0
    hi = speed_range_hz[1]
    hi = fs / (2.0 * COMB_HARMONICS) if hi is None else float(hi)
    if not 0 < lo < hi:
        raise ValueError(f"speed_range_hz={speed_range_hz} must satisfy 0 < low < high")
    lines = _Lines(xm, ym, fs)
    if not np.any(lines.amp[1:] > 0):
        raise ValueError("x and y are constant: no vibration to take a speed from")
    df = lines.df
    amp = lines.amp
    lo_bin, hi_bin = max(int(np.ceil(lo / df)), 2), min(int(hi / df), amp.size - 2)
    if hi_bin <= lo_bin:
        raise ValueError("the record is too short for the speed range")
    seg = amp[lo_bin: hi_bin + 1]
    is_peak = np.r_[False, (seg[1:-1] > seg[:-2]) & (seg[1:-1] >= seg[2:]), False]
    peaks = np.flatnonzero(is_peak) + lo_bin
    if peaks.size == 0:
        raise ValueError("no spectral peak in the speed range")
    peaks = peaks[np.argsort(amp[peaks])[::-1][:12]]
    floor = lines.floor

    best, best_score = None, -np.inf
    for b in peaks:
        f = lines.refine(int(b)) * df
        score = sum(max(lines.line(k * f) - floor, 0.0) / k
                    for k in range(1, COMB_HARMONICS + 1))
        if score > best_score:
            best, best_score = f, score
    best = _arbitrate(best, peaks, lines, lo_bin * df, hi_bin * df)
    f0 = _refine_with_harmonics(best, amp, df, floor, lines.refine)
    return float(_maximise_line_power(xm, ym, fs, f0, df))


#: Sub-harmonic rule: the line at ``m f`` must reach this fraction of ``f`` ...
UP_MIN_RATIO = 0.25
#: ... and this directivity (a forward, unbalance-like whirl).
UP_MIN_DIRECTIVITY = 0.5
#: Dominant-harmonic rule: the line at ``f / m`` must reach this fraction of ``f`` ...
DOWN_MIN_RATIO = 0.25
#: ... or this one when it is more forward than ``f`` by :data:`DIRECTIVITY_MARGIN`.
DOWN_MIN_RATIO_FORWARD = 0.1
#: A candidate line must reach this multiple of the median spectral level.
SWITCH_MIN_FLOOR = 5.0
#: Directivity margin: a line must be this much more forward, (F - B) / (F + B), to win.
DIRECTIVITY_MARGIN = 0.1
#: Whirl check: a higher line at least this fraction of the comb winner ...
WHIRL_MIN_RATIO = 0.12
#: ... not more than this much less forward than it.
WHIRL_DIRECTIVITY_SLACK = 0.1


class _Lines:
    """Full spectrum of ``z = x + i y`` (Hann window): forward ``F`` and backward ``B``
    magnitudes per bin, and the direction-blind level ``sqrt((F^2 + B^2) / 2)``, which equals
    ``sqrt(|X|^2 + |Y|^2)`` of the separate real spectra."""

    def __init__(self, x: np.ndarray, y: np.ndarray, fs: float):
        n = x.size
        z = (x - x.mean()) + 1j * (y - y.mean())
        spec = scipy.fft.fft(z * (0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)))
        half = n // 2
        self.fwd = np.abs(spec[: half + 1])
        self.bwd = np.abs(spec[(-np.arange(half + 1)) % n])
        self.amp = np.sqrt(0.5 * (self.fwd**2 + self.bwd**2))
        self.df = fs / n
        self.floor = float(np.median(self.amp[1:]))

    def refine(self, b: int) -> float:
        amp = self.amp
        a0, a1, a2 = (np.log(amp[b + d] + 1e-300) for d in (-1, 0, 1))
        den = a0 - 2 * a1 + a2
        return b + (0.5 * (a0 - a2) / den if den != 0 else 0.0)

    def bin(self, f: float) -> int:
        """Bin of the largest level within one bin of ``f`` (-1 beyond the spectrum)."""
        j = int(round(f / self.df))
        if j < 1 or j >= self.amp.size - 2:
            return -1
        return j - 1 + int(np.argmax(self.amp[j - 1: j + 2]))

    def line(self, f: float) -> float:
        j = self.bin(f)
        return 0.0 if j < 0 else float(self.amp[j])

    def directivity(self, f: float) -> float:
        """``(F - B) / (F + B)`` at ``f``: +1 circular forward whirl, 0 rectilinear, -1
        circular backward (the signed minor-to-major axis ratio of the line's ellipse)."""
        j = self.bin(f)
        if j < 0:
            return 0.0
        fw, bw = self.fwd[j], self.bwd[j]
        return float((fw - bw) / (fw + bw)) if fw + bw > 0 else 0.0

    def present(self, f: float, level: float) -> bool:
        a = self.line(f)
        return a >= level and a >= SWITCH_MIN_FLOOR * self.floor

    def strong_lines(self, count: int = 16) -> list[tuple[float, float]]:
        """The ``count`` largest peaks of the full spectrum, forward and backward, as
        (frequency in Hz, unsigned; magnitude)."""
        out = []
        for mag in (self.fwd, self.bwd):
            i = np.flatnonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] >= mag[2:])) + 1
            i = i[np.argsort(mag[i])[::-1][:count]]
            out += [(float(j) * self.df, float(mag[j])) for j in i]
        out.sort(key=lambda t: -t[1])
        return out[:count]

    def at(self, f: float) -> float:
        """Refined frequency of the peak nearest ``f``."""
        j = self.bin(f)
        return self.refine(j) * self.df if j >= 0 else f


def _arbitrate(f0: float, peaks: np.ndarray, lines: _Lines, lo: float, hi: float) -> float:
    """Rules applied to the comb winner ``f0`` until none fires (at most four times)."""
    f = f0
    whirl_done = False
    for _ in range(4):
        a = lines.line(f)
        d = lines.directivity(f)
        new = None
        best_d = max(d + DIRECTIVITY_MARGIN, UP_MIN_DIRECTIVITY)
        for m in range(2, 6):
            g = m * f
            if g > hi:
                break
            if (lines.present(g, UP_MIN_RATIO * a) and lines.directivity(g) > best_d):
                new, best_d = g, lines.directivity(g)
        if new is None:
            for m in (2, 3):
                g = f / m
                if g < lo:
                    break
                dg = lines.directivity(g)
                need = DOWN_MIN_RATIO_FORWARD if dg > d + DIRECTIVITY_MARGIN else DOWN_MIN_RATIO
                if lines.present(g, need * a) and not d > dg + DIRECTIVITY_MARGIN:
                    new = g
                    break
        if new is None and not whirl_done:
            whirl_done = True
            new = _whirl_switch(f, a, d, peaks, lines)
        if new is None:
            break
        f = lines.at(new)
    return f


def _whirl_switch(f: float, a: float, d: float, peaks: np.ndarray, lines: _Lines):
    tol = 2.5 * lines.df
    strong = lines.strong_lines()
    best, best_a = None, WHIRL_MIN_RATIO * a
    for b in peaks:
        p = float(b) * lines.df
        if p <= 1.05 * f:
            continue
        k = round(2 * p / f)
        if abs(p - 0.5 * k * f) <= max(tol, 0.01 * p):
            continue        # harmonic or half-order line of f
        ap = lines.amp[b]
        if (ap <= best_a or ap < SWITCH_MIN_FLOOR * lines.floor
                or lines.directivity(p) < d - WHIRL_DIRECTIVITY_SLACK):
            continue
        comb = False
        for q, aq in strong:
            if aq <= ap or abs(q - p) <= tol or abs(q - f) <= tol:
                continue
            if min(abs(p - (f + q)), abs(p - abs(f - q)), abs(p - (2 * f - q)),
                   abs(p - (2 * q - f))) <= tol:
                comb = True
                break
        if not comb:
            best, best_a = p, ap
    return best


def _maximise_line_power(x: np.ndarray, y: np.ndarray, fs: float, f0: float, df: float
                         ) -> float:
    """Final refinement: the speed whose harmonics 1X..6X (those below Nyquist) hold the most
    fitted power in x and y (golden-section search over +-0.25 bin); the exact windowed-line fit
    of :func:`~rotorfault.features.spectrum.order_lines` makes the optimum sharp."""
    from .spectrum import _HALF_BINS, fit_lines_masked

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
