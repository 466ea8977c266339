"""Amplitude spectra in Hz and in orders, exact order lines, whirl peak, harmonic decay.

Order lines are measured by a joint least-squares fit in the frequency domain: the record is
Hann-windowed and transformed once, and the complex amplitudes of all requested orders (plus
the mean) are fitted to the FFT bins around each line using the exact spectrum of a windowed
sinusoid at its fractional bin.  Speeds between FFT bins, close lines (0.25X next to 1/3X) and
the negative-frequency images of low orders are handled exactly; the cost is one FFT plus a
small solve per record.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.fft
from numba import njit, prange

from ._checks import as_signal, check_fs, check_orders, check_resolvable, check_speed

#: Orders measured by default: sub-harmonics, 0.5X, 1X, 1.5X and 2X ... 10X.
DEFAULT_ORDERS = (0.25, 1 / 3, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0)
#: FFT bins used on each side of a line.
_HALF_BINS = 2
#: Closest two requested orders must be this many bins apart.
MIN_LINE_SEPARATION_BINS = 2.0


@njit(cache=True, nogil=True, error_model="numpy")
def _kernel_pair(sign_j, e_j, sa, ca, e_b, s_pib, sb, cb, n, rot):
    """Hann kernels ``W(j - b)`` and ``W(j + b)`` for an integer bin ``j`` and a fractional
    line bin ``b`` from separable factors: ``e_j = exp(-i pi j (n-1)/n)``, ``sign_j = (-1)^j``,
    ``sa[s], ca[s] = sin, cos(pi (j + s - 1) / n)`` for ``s = 0, 1, 2``, and for the line
    ``e_b = exp(-i pi b (n-1)/n)``, ``s_pib = sin(pi b)``, ``sb, cb = sin, cos(pi b / n)``."""
    wm = 0j
    wp = 0j
    s_minus = -sign_j * s_pib          # sin(pi (j - b))
    s_plus = sign_j * s_pib            # sin(pi (j + b))
    for idx in range(3):               # shifts -1, 0, +1 of the Hann three-term sum
        shift = idx - 1
        weight = 0.5 if shift == 0 else -0.25
        turn = 1.0 + 0j if shift == 0 else (rot if shift == 1 else np.conj(rot))
        flip = 1.0 if shift == 0 else -1.0        # sin(pi (d + s)) = -sin(pi d) for s = +-1
        den_m = sa[idx] * cb - ca[idx] * sb        # sin(pi (j - b + s) / n)
        den_p = sa[idx] * cb + ca[idx] * sb        # sin(pi (j + b + s) / n)
        r_m = float(n) if abs(den_m) < 1e-12 else flip * s_minus / den_m
        r_p = float(n) if abs(den_p) < 1e-12 else flip * s_plus / den_p
        wm += weight * turn * r_m
        wp += weight * turn * r_p
    return e_j * np.conj(e_b) * wm, e_j * e_b * wp


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def _fit_lines(spec, centre, active, n, half_bins):
    """Joint least-squares fit of ``K`` line amplitudes and the mean to the windowed spectra.

    ``spec``: (B, n//2 + 1) complex; ``centre``: (B, K) fractional bins; ``active``: (B, K)
    which lines to fit (an inactive line gets no bins and a zero amplitude).  Returns the
    complex half-amplitudes ``c_k`` (B, K)."""
    n_rec, k_lines = centre.shape
    n_unk = 2 * k_lines + 1
    out = np.empty((n_rec, k_lines), dtype=np.complex128)
    top = n // 2
    rot = np.exp(-1j * np.pi * (n - 1) / n)
    for b in prange(n_rec):
        n_bins = k_lines * 2 * half_bins + half_bins
        bins = np.empty(n_bins, dtype=np.int64)
        m = 0
        for k in range(k_lines):
            if not active[b, k]:
                continue
            base = int(np.floor(centre[b, k]))
            for off in range(-half_bins + 1, half_bins + 1):
                bins[m] = min(max(base + off, 0), top)
                m += 1
        for j in range(half_bins):
            bins[m] = j
            m += 1
        e_b = np.empty(k_lines + 1, dtype=np.complex128)
        s_pib = np.empty(k_lines + 1)
        sb = np.empty(k_lines + 1)
        cb = np.empty(k_lines + 1)
        for k in range(k_lines + 1):
            bb = centre[b, k] if k < k_lines else 0.0     # last "line": the mean at bin 0
            e_b[k] = np.exp(-1j * np.pi * bb * (n - 1) / n)
            s_pib[k] = np.sin(np.pi * bb)
            sb[k] = np.sin(np.pi * bb / n)
            cb[k] = np.cos(np.pi * bb / n)
        ata = np.zeros((n_unk, n_unk))
        atb = np.zeros(n_unk)
        row_re = np.empty(n_unk)
        row_im = np.empty(n_unk)
        sa = np.empty(3)
        ca = np.empty(3)
        for i in range(m):
            jj = bins[i]
            sign_j = 1.0 if jj % 2 == 0 else -1.0
            e_j = np.exp(-1j * np.pi * jj * (n - 1) / n)
            for idx in range(3):
                sa[idx] = np.sin(np.pi * (jj + idx - 1) / n)
                ca[idx] = np.cos(np.pi * (jj + idx - 1) / n)
            for k in range(k_lines + 1):
                if k < k_lines and not active[b, k]:
                    row_re[k] = row_im[k] = row_re[k_lines + k] = row_im[k_lines + k] = 0.0
                    continue
                wm, wp = _kernel_pair(sign_j, e_j, sa, ca, e_b[k], s_pib[k], sb[k], cb[k], n,
                                      rot)
                if k < k_lines:
                    col_u = wm + wp
                    col_v = 1j * (wm - wp)
                    row_re[k] = col_u.real
                    row_im[k] = col_u.imag
                    row_re[k_lines + k] = col_v.real
                    row_im[k_lines + k] = col_v.imag
                else:
                    row_re[n_unk - 1] = wm.real
                    row_im[n_unk - 1] = wm.imag
            y = spec[b, jj]
            for p in range(n_unk):
                atb[p] += row_re[p] * y.real + row_im[p] * y.imag
                for q in range(p, n_unk):
                    ata[p, q] += row_re[p] * row_re[q] + row_im[p] * row_im[q]
        for p in range(n_unk):
            for q in range(p):
                ata[p, q] = ata[q, p]
        for k in range(k_lines):
            if not active[b, k]:          # pin the unused unknowns at zero
                ata[k, k] = 1.0
                ata[k_lines + k, k_lines + k] = 1.0
        coef = np.linalg.solve(ata, atb)
        for k in range(k_lines):
            out[b, k] = coef[k] + 1j * coef[k_lines + k]
    return out


@functools.lru_cache(maxsize=8)
def _hann(n: int) -> np.ndarray:
    """Periodic Hann window of ``n`` samples (cached, read-only)."""
    w = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)
    w.flags.writeable = False
    return w


#: Records per FFT chunk: keeps the windowed copy in cache instead of one huge temporary.
_CHUNK = 64


def windowed_rfft(x: np.ndarray) -> np.ndarray:
    """Real FFT of the periodic-Hann-windowed signals (last axis), in cache-sized chunks."""
    x = np.asarray(x, dtype=np.float64)
    n = x.shape[-1]
    flat = x.reshape(-1, n)
    window = _hann(n)
    if flat.shape[0] <= _CHUNK:           # one chunk: no copy of the transform
        return scipy.fft.rfft(flat * window, axis=-1, workers=-1).reshape(
            *x.shape[:-1], n // 2 + 1)
    out = np.empty((flat.shape[0], n // 2 + 1), dtype=np.complex128)
    buf = np.empty((_CHUNK, n))
    for start in range(0, flat.shape[0], _CHUNK):
        stop = min(start + _CHUNK, flat.shape[0])
        chunk = buf[: stop - start]
        np.multiply(flat[start:stop], window, out=chunk)
        out[start:stop] = scipy.fft.rfft(chunk, axis=-1, workers=-1)
    return out.reshape(*x.shape[:-1], n // 2 + 1)


def fit_lines_masked(spectrum: np.ndarray, n: int, fs: float, speed: np.ndarray,
                     orders: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`order_lines` on precomputed windowed spectra ``(B, n//2 + 1)`` with a per-record
    choice of lines ``active`` (B, K); inactive lines come back as NaN.  No checks: for
    callers that have validated their input."""
    centre = np.ascontiguousarray(orders[None, :] * speed[:, None] * n / fs)
    c = _fit_lines(np.ascontiguousarray(spectrum), centre, np.ascontiguousarray(active), n,
                   _HALF_BINS)
    amp = np.where(active, 2.0 * np.abs(c), np.nan)
    return amp, np.where(active, np.angle(c), np.nan)


def order_lines(x, fs: float, speed_hz, orders=DEFAULT_ORDERS, *, axis: int = -1,
                spectrum: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Amplitude and phase of shaft-order lines, exact between FFT bins.

    Model: ``x(t) = m + sum_k A_k cos(2 pi n_k f_r t + phi_k)`` with ``t = 0`` at the first
    sample; fitted jointly to the Hann-windowed spectrum near each line.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signals (any unit; amplitudes come out in the same unit), time along ``axis``.
    fs : float
        Sample rate (Hz).
    speed_hz : float or array_like broadcastable to ``x.shape[:-1]``
        Rotation frequency ``f_r`` of each signal (Hz).
    orders : sequence of float
        Orders ``n_k`` (multiples of 1X); default :data:`DEFAULT_ORDERS`.
    axis : int
        Time axis.
    spectrum : ndarray, optional
        :func:`windowed_rfft` of ``x`` if already computed.

    Returns
    -------
    amplitude, phase : ndarray of shape (..., n_orders)
        Zero-to-peak amplitudes and phases (rad).

    Raises
    ------
    ValueError
        Bad input, a line above the Nyquist frequency, or too few revolutions to separate the
        closest two orders.

    Examples
    --------
    >>> fs, n = 10_000.0, 10_000
    >>> t = np.arange(n) / fs
    >>> fr = 23.456                      # between FFT bins
    >>> x = 2.0 * np.cos(2 * np.pi * fr * t + 0.3) + 0.5 * np.cos(2 * np.pi * 2 * fr * t - 1.0)
    >>> amp, ph = order_lines(x, fs, fr, [0.5, 1, 2])
    >>> np.round(amp, 6).tolist(), np.round(ph[1:], 6).tolist()
    ([0.0, 2.0, 0.5], [0.3, -1.0])
    """
    fs = check_fs(fs)
    xm = as_signal(x, axis=axis)
    orders = check_orders(orders)
    batch = xm.shape[:-1]
    n = xm.shape[-1]
    speed = check_speed(speed_hz, batch)
    check_resolvable(orders, speed, fs, n, min_bins=MIN_LINE_SEPARATION_BINS)
    flat = xm.reshape(-1, n)
    spec = (windowed_rfft(flat) if spectrum is None
            else np.asarray(spectrum).reshape(-1, n // 2 + 1))
    sp = speed.reshape(-1)
    n_ord = orders.size
    centre = np.ascontiguousarray(orders[None, :] * sp[:, None] * n / fs)  # fractional bins
    active = np.ones(centre.shape, dtype=np.bool_)
    c = _fit_lines(np.ascontiguousarray(spec), centre, active, n, _HALF_BINS)
    amp = (2.0 * np.abs(c)).reshape(*batch, n_ord)
    phase = np.angle(c).reshape(*batch, n_ord)
    return amp, phase


def amplitude_spectrum(x, fs: float, *, axis: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum (Hann window, amplitude-corrected: a sinusoid on a bin
    reads its zero-to-peak amplitude).

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
    fs : float
        Sample rate (Hz).
    axis : int
        Time axis.

    Returns
    -------
    freqs : ndarray of shape (n_samples // 2 + 1,)
        Frequencies (Hz).
    amplitude : ndarray of shape (..., n_samples // 2 + 1)
        Same unit as ``x``; the mean is removed first.

    Examples
    --------
    >>> t = np.arange(1000) / 1000.0
    >>> f, a = amplitude_spectrum(3.0 * np.sin(2 * np.pi * 50 * t), 1000.0)
    >>> float(f[a.argmax()]), round(float(a.max()), 6)
    (50.0, 3.0)
    """
    fs = check_fs(fs)
    xm = as_signal(x, axis=axis)
    n = xm.shape[-1]
    spec = windowed_rfft(xm - xm.mean(axis=-1, keepdims=True))
    amp = 2.0 * np.abs(spec) / (0.5 * n)
    amp[..., 0] *= 0.5
    return np.fft.rfftfreq(n, 1.0 / fs), amp


def order_spectrum(x, fs: float, speed_hz: float, *, axis: int = -1
                   ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`amplitude_spectrum` with the frequency axis in orders of ``speed_hz``.

    Examples
    --------
    >>> t = np.arange(2000) / 1000.0
    >>> o, a = order_spectrum(np.cos(2 * np.pi * 40 * t), 1000.0, 20.0)
    >>> float(o[a.argmax()])
    2.0
    """
    if not np.isscalar(speed_hz) or not np.isfinite(speed_hz) or speed_hz <= 0:
        raise ValueError(f"speed_hz={speed_hz!r} must be a positive number of Hz")
    f, a = amplitude_spectrum(x, fs, axis=axis)
    return f / float(speed_hz), a


def refine_peak(amp: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Fractional bin of spectral peaks ``amp[row, idx[row]]`` by parabolic interpolation of
    the log amplitude over the three bins around each (Hann: about 0.01 bin).

    Examples
    --------
    >>> a = np.array([[0.0, 0.5, 1.0, 0.5, 0.0]])
    >>> refine_peak(a, np.array([2])).tolist()
    [2.0]
    """
    rows = np.arange(amp.shape[0])
    i = np.clip(idx, 1, amp.shape[1] - 2)
    a0, a1, a2 = (np.log(np.maximum(amp[rows, i + d], 1e-300)) for d in (-1, 0, 1))
    den = a0 - 2 * a1 + a2
    shift = np.where(den < 0, 0.5 * (a0 - a2) / np.where(den < 0, den, -1.0), 0.0)
    return i + np.clip(shift, -0.5, 0.5)


#: Half-width (FFT bins) kept free around every multiple of 0.5X: the Hann main lobe.
SYNC_GUARD_BINS = 2.5


@njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _spectral_summary(spec, n, df, speed, band_lo, band_hi, tolerance, guard_bins, max_order,
                      bands_out, peak_out):
    """Per row of Hann spectra: AC power shares in order bands (above 0.1X) and the largest
    non-synchronous local maximum (order, scallop-corrected amplitude; NaN if none)."""
    n_rows, n_bins = spec.shape
    scale = 1.0 / (0.25 * n)
    n_bands = band_lo.size
    for r in prange(n_rows):
        sp = speed[r]
        guard = max(tolerance, guard_bins * df / sp)
        total = 0.0
        acc = np.zeros(n_bands)
        best = -1.0
        best_k = -1
        prev = abs(spec[r, 0]) * scale
        cur = abs(spec[r, 1]) * scale
        for k in range(1, n_bins - 1):
            nxt = abs(spec[r, k + 1]) * scale
            order = k * df / sp
            if order > 0.1:
                p = cur * cur
                total += p
                for b in range(n_bands):
                    if band_lo[b] <= order < band_hi[b]:
                        acc[b] += p
                # the cheap tests first: the distance to 0.5X multiples only for local maxima
                if cur > best and cur > prev and cur >= nxt and order < max_order:
                    if abs(order * 2.0 - np.round(order * 2.0)) / 2.0 > guard:
                        best = cur
                        best_k = k
            prev = cur
            cur = nxt
        for b in range(n_bands):
            bands_out[r, b] = acc[b] / total if total > 0 else 0.0
        if best_k < 0:
            peak_out[r, 0] = np.nan
            peak_out[r, 1] = np.nan
            continue
        a0 = np.log(max(abs(spec[r, best_k - 1]) * scale, 1e-300))
        a1 = np.log(max(best, 1e-300))
        a2 = np.log(max(abs(spec[r, best_k + 1]) * scale, 1e-300))
        den = a0 - 2 * a1 + a2
        d = min(max(0.5 * (a0 - a2) / den, -0.5), 0.5) if den < 0 else 0.0
        gain = abs(np.sinc(d) / (1.0 - d * d))       # Hann response at that offset
        peak_out[r, 0] = (best_k + d) * df / sp
        peak_out[r, 1] = best / gain




def spectral_summary(spectrum: np.ndarray, n: int, fs: float, speed: np.ndarray, bands, *,
                     tolerance: float = 0.03, max_order: float = 10.5
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Band power shares and the non-synchronous peak from windowed spectra.

    Parameters
    ----------
    spectrum : ndarray of shape (B, n // 2 + 1)
        :func:`windowed_rfft` of the records.
    n : int
        Record length (samples).
    fs : float
        Sample rate (Hz).
    speed : ndarray of shape (B,)
        Rotation frequency (Hz).
    bands : sequence of (low, high)
        Order bands; shares are of the AC power above 0.1X.
    tolerance : float
        Lines within ``max(tolerance, 2.5 bins)`` of a multiple of 0.5X are synchronous.
    max_order : float
        Highest order searched for the peak.

    Returns
    -------
    shares : ndarray of shape (B, n_bands)
    ratio, amplitude : ndarray of shape (B,)
        Order of the largest non-synchronous local maximum (parabolic interpolation) and its
        zero-to-peak amplitude corrected for the Hann scalloping; NaN where there is none.
    """
    lo = np.array([b[0] for b in bands], dtype=float)
    hi = np.array([b[1] for b in bands], dtype=float)
    if np.any(~(hi > lo)) or np.any(lo < 0):
        raise ValueError(f"bands {bands!r} must satisfy 0 <= low < high")
    spec = np.ascontiguousarray(spectrum).reshape(-1, n // 2 + 1)
    speed = np.ascontiguousarray(speed, dtype=float).reshape(-1)
    shares = np.empty((spec.shape[0], lo.size))
    peak = np.empty((spec.shape[0], 2))
    _spectral_summary(spec, n, fs / n, speed, lo, hi, tolerance, SYNC_GUARD_BINS, max_order,
                      shares, peak)
    return shares, peak[:, 0], peak[:, 1]


#: Bins on each side of a shaft-order line that :func:`line_noise_floor` leaves out.
FLOOR_GUARD_BINS = 4.0
#: Order band (of 1X) whose bins between the lines set the floor.
FLOOR_BAND = (0.1, 10.5)


@njit(parallel=True, cache=True)
def _floor_rows(spec, per_order, orders, low, high, guard, out):
    """Median power per row of the bins in ``[low, high]`` orders farther than ``guard`` bins
    from every line of ``orders`` (NaN where no bin qualifies)."""
    n_rows, n_bins = spec.shape
    for r in prange(n_rows):
        buf = np.empty(n_bins)
        m = 0
        po = per_order[r]
        k0 = max(1, int(np.ceil(low * po)))
        k1 = min(n_bins - 1, int(np.floor(high * po)))
        for k in range(k0, k1 + 1):
            keep = True
            for o in orders:
                if abs(k - o * po) <= guard:
                    keep = False
                    break
            if keep:
                v = spec[r, k]
                buf[m] = v.real * v.real + v.imag * v.imag
                m += 1
        out[r] = np.median(buf[:m]) if m > 0 else np.nan


def floor_from_spectrum(spectrum: np.ndarray, n: int, fs: float, speed: np.ndarray
                        ) -> np.ndarray:
    """:func:`line_noise_floor` from precomputed :func:`windowed_rfft` spectra ``(B, n//2+1)``
    of mean-free records; no checks (for callers that validated their input)."""
    spec = np.ascontiguousarray(spectrum, dtype=np.complex128).reshape(-1, n // 2 + 1)
    per_order = np.ascontiguousarray(np.asarray(speed, dtype=float).reshape(-1)) * n / fs
    median = np.empty(spec.shape[0])
    _floor_rows(spec, per_order, np.array(DEFAULT_ORDERS), FLOOR_BAND[0], FLOOR_BAND[1],
                FLOOR_GUARD_BINS, median)
    # a line's estimate from white noise of variance s^2: E|2c|^2 = 6 s^2 / n with the Hann
    # window, i.e. (4 / n)^2 E|X|^2; the median of the exponential |X|^2 is ln 2 times its mean
    return 4.0 / n * np.sqrt(median / np.log(2.0))


def line_noise_floor(x, fs: float, speed_hz, *, axis: int = -1) -> np.ndarray:
    """The amplitude a shaft-order line would show from the broadband floor alone.

    The median power of the Hann-windowed spectrum's bins between the lines of
    :data:`DEFAULT_ORDERS` (more than :data:`FLOOR_GUARD_BINS` bins from each, within
    :data:`FLOOR_BAND` of 1X), scaled to the root-mean-square amplitude
    :func:`order_lines` returns for a line of that noise.  ``order_lines(...)[0] / floor`` is
    then a line's signal-to-noise ratio: about 1 for a line that is not there, whatever the
    noise level, which an amplitude alone cannot say.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
        Signals (any unit; the floor comes out in the same unit).
    fs : float
        Sample rate (Hz).
    speed_hz : float or array_like broadcastable to ``x.shape[:-1]``
        Rotation frequency of each signal (Hz).
    axis : int
        Time axis.

    Returns
    -------
    floor : ndarray of shape ``x.shape[:-1]``
        NaN where no bin lies between the lines (a record of too few revolutions).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> fs, n = 5120.0, 5120
    >>> t = np.arange(n) / fs
    >>> x = 3.0 * np.cos(2 * np.pi * 40.0 * t) + rng.standard_normal((200, n))
    >>> ratio = line_noise_floor(x, fs, 40.0) / np.sqrt(6 / n)   # noise-line rms, sigma = 1
    >>> bool(abs(ratio.mean() - 1) < 0.02)
    True
    """
    fs = check_fs(fs)
    xm = as_signal(x, axis=axis)
    batch = xm.shape[:-1]
    n = xm.shape[-1]
    speed = check_speed(speed_hz, batch)
    spec = windowed_rfft(xm - xm.mean(axis=-1, keepdims=True))
    return floor_from_spectrum(spec, n, fs, np.broadcast_to(speed, batch)).reshape(batch)


def nonsynchronous_peak(x, fs: float, speed_hz, *, axis: int = -1, tolerance: float = 0.03,
                        max_order: float = 10.5) -> tuple[np.ndarray, np.ndarray]:
    """Largest spectral peak away from the synchronous lines (whirl, whip, resonances).

    Lines within ``tolerance`` (orders, and at least 2.5 FFT bins) of a multiple of 0.5X, and
    below 0.1X, are excluded, so locked sub-harmonics (period doubling) do not count but oil
    whirl near 0.42-0.48X does; only local maxima of the spectrum count.

    Returns
    -------
    ratio : ndarray of shape x.shape[:-1]
        Frequency of the peak in orders (NaN if nothing is left).
    amplitude : ndarray of shape x.shape[:-1]
        Its amplitude (unit of ``x``).

    Examples
    --------
    >>> t = np.arange(10_000) / 10_000.0
    >>> x = np.cos(2 * np.pi * 50 * t) + 0.3 * np.cos(2 * np.pi * 0.44 * 50 * t)
    >>> r, a = nonsynchronous_peak(x, 10_000.0, 50.0)
    >>> round(float(r), 2), round(float(a), 2)
    (0.44, 0.3)
    """
    fs = check_fs(fs)
    xm = as_signal(x, axis=axis)
    batch, n = xm.shape[:-1], xm.shape[-1]
    speed = check_speed(speed_hz, batch).reshape(-1)
    spec = windowed_rfft((xm - xm.mean(axis=-1, keepdims=True)).reshape(-1, n))
    _, ratio, peak = spectral_summary(spec, n, fs, speed, [(0.0, 1.0)], tolerance=tolerance,
                                      max_order=max_order)
    return ratio.reshape(batch), peak.reshape(batch)


def harmonic_decay_exponent(amplitudes, orders=(1, 2, 3, 4, 5, 6), *, floor: float = 1e-12
                            ) -> np.ndarray:
    """Exponent ``p`` of ``A_n ~ n^-p`` fitted to harmonic amplitudes (log-log least squares).

    Seed 002 gives about 1 for a rub (clipped pulse train) and 2 for looseness (triangle wave);
    physics.md notes the rotor filters displacement lines further.

    Parameters
    ----------
    amplitudes : array_like, shape (..., n_orders)
        Amplitudes of the lines at ``orders``.
    orders : sequence of float
    floor : float
        Amplitudes are clipped below at ``floor`` times the largest one (avoids log 0).

    Examples
    --------
    >>> n = np.arange(1, 7)
    >>> round(float(harmonic_decay_exponent(5.0 / n**2)), 6)
    2.0
    """
    a = np.asarray(amplitudes, dtype=np.float64)
    n = np.asarray(orders, dtype=np.float64)
    if a.shape[-1] != n.size or n.size < 2:
        raise ValueError(f"amplitudes must end in {n.size} >= 2 values (one per order)")
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ValueError("amplitudes must be finite and >= 0")
    top = np.max(a, axis=-1, keepdims=True)
    la = np.log(np.maximum(a, floor * np.where(top > 0, top, 1.0)))
    ln = np.log(n)
    ln_c = ln - ln.mean()
    slope = np.sum((la - la.mean(axis=-1, keepdims=True)) * ln_c, axis=-1) / np.sum(ln_c**2)
    return -slope


def band_energy_fractions(x, fs: float, speed_hz, bands, *, axis: int = -1) -> np.ndarray:
    """Share of the AC power in bands given in orders ``[(lo, hi), ...]`` (Hann spectrum).

    Examples
    --------
    >>> t = np.arange(10_000) / 10_000.0
    >>> x = np.cos(2 * np.pi * 50 * t) + np.cos(2 * np.pi * 100 * t)
    >>> np.round(band_energy_fractions(x, 10_000.0, 50.0, [(0.5, 1.5), (1.5, 2.5)]), 3).tolist()
    [0.5, 0.5]
    """
    f, amp = amplitude_spectrum(x, fs, axis=axis)
    batch = amp.shape[:-1]
    speed = check_speed(speed_hz, batch).reshape(-1, 1)
    power = amp.reshape(-1, f.size) ** 2
    orders = f[None, :] / speed
    total = power[:, 1:].sum(axis=1)
    out = []
    for lo, hi in bands:
        if not hi > lo >= 0:
            raise ValueError(f"band ({lo}, {hi}) must satisfy 0 <= lo < hi")
        sel = (orders >= lo) & (orders < hi)
        out.append(np.where(sel, power, 0.0).sum(axis=1) / np.where(total > 0, total, 1.0))
    return np.stack(out, axis=-1).reshape(*batch, len(bands))
