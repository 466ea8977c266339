"""Wavelet threshold denoising and wavelet-packet band energies (PyWavelets).

References
----------
D. L. Donoho, I. M. Johnstone (1994), "Ideal spatial adaptation by wavelet shrinkage",
Biometrika 81(3), 425-455, doi:10.1093/biomet/81.3.425 (universal threshold, MAD noise).
D. L. Donoho, I. M. Johnstone (1995), "Adapting to unknown smoothness via wavelet shrinkage",
J. Am. Stat. Assoc. 90(432), 1200-1224, doi:10.1080/01621459.1995.10476626 (SURE).
S. G. Chang, B. Yu, M. Vetterli (2000), "Adaptive wavelet thresholding for image denoising and
compression", IEEE Trans. Image Process. 9(9), 1532-1546, doi:10.1109/83.862633 (BayesShrink).
"""

from __future__ import annotations

import numpy as np
import pywt
from numba import njit, prange
from numpy.typing import ArrayLike

from ._checks import as_signal


def _universal(d: np.ndarray, sigma: np.ndarray, n: int) -> np.ndarray:
    return sigma * np.sqrt(2.0 * np.log(n))


def _sure(d: np.ndarray, sigma: np.ndarray, n: int) -> np.ndarray:
    """SureShrink threshold per row of one level (soft), with the hybrid fallback of Donoho
    and Johnstone (1995) to the universal threshold for sparse levels."""
    m = d.shape[-1]
    safe = np.where(sigma > 0, sigma, 1.0)
    u2 = (d / safe) ** 2
    universal = np.sqrt(2.0 * np.log(m))
    sparse = (u2.sum(axis=-1, keepdims=True) - m) / m <= np.log2(m) ** 1.5 / np.sqrt(m)
    s = np.sort(u2, axis=-1)
    cum = np.cumsum(s, axis=-1)
    k = np.arange(1, m + 1)
    risk = (m - 2.0 * k + cum + (m - k) * s) / m
    best = np.sqrt(np.take_along_axis(s, risk.argmin(axis=-1)[..., None], axis=-1))
    t = np.where(sparse, universal, np.minimum(best, universal))
    return np.where(sigma > 0, sigma * t, 0.0)


def _bayes(d: np.ndarray, sigma: np.ndarray, n: int) -> np.ndarray:
    signal_var = np.maximum(np.mean(d * d, axis=-1, keepdims=True) - sigma * sigma, 0.0)
    none = signal_var == 0.0            # all noise: remove the whole level
    return np.where(none, np.max(np.abs(d), axis=-1, keepdims=True),
                    sigma * sigma / np.sqrt(np.where(none, 1.0, signal_var)))


#: Threshold rules (name -> function of one level's coefficients (rows), the rows' noise
#: sigma and the signal length).
RULES = {"universal": _universal, "sure": _sure, "bayes": _bayes}
#: Thresholding modes.
MODES = ("soft", "hard")


@njit(cache=True, nogil=True)
def _dwt_step(src, length, h, g, lo, hi):
    """One periodized analysis step on ``src[:length]`` (even): PyWavelets' convention
    ``a[k] = sum_j h[j] x[(2k + L/2 - j) mod n]``."""
    taps = h.size
    shift = taps // 2
    half = length // 2
    k_lo = (taps - shift) // 2
    k_hi = (length - 1 - shift) // 2
    for k in range(half):
        acc_a = 0.0
        acc_d = 0.0
        base = 2 * k + shift
        if k_lo <= k <= k_hi:
            for j in range(taps):
                v = src[base - j]
                acc_a += h[j] * v
                acc_d += g[j] * v
        else:
            for j in range(taps):
                v = src[(base - j) % length]
                acc_a += h[j] * v
                acc_d += g[j] * v
        lo[k] = acc_a
        hi[k] = acc_d


@njit(cache=True, nogil=True)
def _idwt_step(lo, hi, half, h, g, dst):
    """Inverse of :func:`_dwt_step` (its transpose: the periodized transform is orthogonal)."""
    taps = h.size
    shift = taps // 2
    length = 2 * half
    for m in range(length):
        dst[m] = 0.0
    k_lo = (taps - shift) // 2
    k_hi = (length - 1 - shift) // 2
    for k in range(half):
        base = 2 * k + shift
        a = lo[k]
        d = hi[k]
        if k_lo <= k <= k_hi:
            for j in range(taps):
                dst[base - j] += h[j] * a + g[j] * d
        else:
            for j in range(taps):
                dst[(base - j) % length] += h[j] * a + g[j] * d


@njit(cache=True, nogil=True)
def _threshold_level(d, sigma, n, rule, mode):
    m = d.size
    if rule == 0:                                   # universal (VisuShrink)
        t = sigma * np.sqrt(2.0 * np.log(n))
    elif rule == 1:                                 # SURE, hybrid
        universal = np.sqrt(2.0 * np.log(m))
        u2 = (d / sigma) ** 2
        if (u2.sum() - m) / m <= np.log2(m) ** 1.5 / np.sqrt(m):
            t = sigma * universal
        else:
            s = np.sort(u2)
            cum = 0.0
            best = np.inf
            best_s = 0.0
            for k in range(m):
                cum += s[k]
                risk = (m - 2.0 * (k + 1) + cum + (m - k - 1) * s[k]) / m
                if risk < best:
                    best = risk
                    best_s = s[k]
            t = sigma * min(np.sqrt(best_s), universal)
    else:                                           # BayesShrink
        var = 0.0
        for k in range(m):
            var += d[k] * d[k]
        var = var / m - sigma * sigma
        if var <= 0.0:
            t = np.inf
        else:
            t = sigma * sigma / np.sqrt(var)
    for k in range(m):
        v = d[k]
        if mode == 0:
            a = abs(v) - t
            d[k] = np.sign(v) * a if a > 0 else 0.0
        elif abs(v) <= t:
            d[k] = 0.0


@njit(cache=True, nogil=True, parallel=True)
def _denoise_kernel(x, h, g, level, rule, mode, out):
    """Per row: periodized DWT to ``level`` (length divisible by 2**level), MAD noise from the
    finest details, per-level thresholds, inverse DWT; the mean is kept."""
    n_rows, n = x.shape
    for r in prange(n_rows):
        mean = 0.0
        lo_v = np.inf
        hi_v = -np.inf
        for i in range(n):
            mean += x[r, i]
            lo_v = min(lo_v, x[r, i])
            hi_v = max(hi_v, x[r, i])
        mean /= n
        if hi_v - lo_v <= 1e-12 * abs(mean):        # constant to rounding
            for i in range(n):
                out[r, i] = x[r, i]
            continue
        work = np.empty(n)
        for i in range(n):
            work[i] = x[r, i] - mean
        details = np.empty(n)                       # level l details at offset n >> l
        length = n
        for _ in range(level):
            half = length // 2
            lo = np.empty(half)
            _dwt_step(work, length, h, g, lo, details[half: length])
            work[:half] = lo
            length = half
        d1 = details[n // 2: n]
        sigma = np.median(np.abs(d1)) / 0.6745
        if sigma == 0.0:
            for i in range(n):
                out[r, i] = x[r, i]
            continue
        length = n
        for _ in range(level):
            half = length // 2
            _threshold_level(details[half: length], sigma, n, rule, mode)
            length = half
        buf = np.empty(n)
        for _ in range(level):
            _idwt_step(work[:length], details[length: 2 * length], length, h, g, buf)
            work[: 2 * length] = buf[: 2 * length]
            length *= 2
        for i in range(n):
            out[r, i] = work[i] + mean


def noise_sigma(x, wavelet: str = "sym8", *, axis: int = -1) -> np.ndarray:
    """Noise level from the MAD of the finest detail coefficients: ``median|d1| / 0.6745``.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> round(float(noise_sigma(rng.standard_normal(4096))), 1)
    1.0
    """
    xm = as_signal(x, axis=axis)
    d1 = pywt.wavedec(xm, wavelet, level=1, axis=-1, mode="periodization")[-1]
    return np.median(np.abs(d1), axis=-1) / 0.6745


def wavelet_denoise(x, wavelet: str = "sym8", level: int | None = None,
                    rule: str = "universal", mode: str = "soft", *, axis: int = -1
                    ) -> np.ndarray:
    """Wavelet threshold denoising.

    The signal is decomposed (``pywt.wavedec``, periodization), the detail coefficients of each
    level are thresholded by ``rule`` with the noise level estimated from the finest level
    (:func:`noise_sigma`), and the signal is rebuilt.  The mean is left untouched.

    Parameters
    ----------
    x : array_like, shape (..., n_samples)
    wavelet : str, default "sym8"
        Any discrete wavelet of PyWavelets.
    level : int, optional
        Decomposition depth (default: the largest useful one for the length and wavelet).
    rule : {"universal", "sure", "bayes"}
        Threshold rule: VisuShrink ``sigma sqrt(2 ln N)``, SureShrink per level, or BayesShrink
        per level.
    mode : {"soft", "hard"}
        Thresholding function.
    axis : int
        Time axis.

    Returns
    -------
    denoised : ndarray, same shape as ``x``

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> t = np.arange(4096) / 4096
    >>> clean = np.sin(2 * np.pi * 5 * t)
    >>> noisy = clean + 0.3 * rng.standard_normal(t.size)
    >>> out = wavelet_denoise(noisy)
    >>> bool(np.std(out - clean) < 0.5 * np.std(noisy - clean))
    True
    """
    if rule not in RULES:
        raise ValueError(f"unknown rule {rule!r}; valid: {', '.join(RULES)}")
    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}; valid: {', '.join(MODES)}")
    if wavelet not in pywt.wavelist(kind="discrete"):
        raise ValueError(f"unknown wavelet {wavelet!r}; valid: any of pywt.wavelist("
                         "kind='discrete'), e.g. sym8, db4, coif3")
    xm = as_signal(x, axis=axis)
    n = xm.shape[-1]
    max_level = pywt.dwt_max_level(n, pywt.Wavelet(wavelet).dec_len)
    if level is None:
        level = max(max_level, 1)
    elif not (isinstance(level, int | np.integer) and 1 <= level <= max(max_level, 1)):
        raise ValueError(f"level={level!r} must be an integer in 1..{max(max_level, 1)}")
    flat = xm.reshape(-1, n)
    if n % (1 << level) == 0:                      # compiled path (no padding needed)
        wav = pywt.Wavelet(wavelet)
        out = np.empty_like(flat)
        _denoise_kernel(np.ascontiguousarray(flat), np.array(wav.dec_lo), np.array(wav.dec_hi),
                        level, list(RULES).index(rule), MODES.index(mode), out)
        return np.moveaxis(out.reshape(xm.shape), -1, axis)
    out = np.empty_like(flat)
    for start in range(0, flat.shape[0], _CHUNK_ROWS):     # cache-sized blocks of rows
        stop = min(start + _CHUNK_ROWS, flat.shape[0])
        out[start:stop] = _denoise_rows(flat[start:stop], wavelet, level, RULES[rule], mode, n)
    return np.moveaxis(out.reshape(xm.shape), -1, axis)


#: :func:`denoise_records` keeps the band below about this order in the approximation.
DENOISE_KEEP_ORDER = 12.0


def synchronous_level(fs: float, speed_hz: float, keep_order: float = DENOISE_KEEP_ORDER
                      ) -> int:
    """Wavelet depth whose approximation band (up to ``fs / 2**(level + 1)``) still holds
    ``keep_order`` x the speed, so thresholding touches only the details above the rotor's
    harmonics.

    Parameters
    ----------
    fs : float
        Sample rate (Hz).
    speed_hz : float
        Spin speed (Hz).
    keep_order : float, default 12
        Highest order the approximation must keep.

    Returns
    -------
    level : int
        At least 1.

    Examples
    --------
    >>> synchronous_level(10_000.0, 28.8)      # approximation up to 625 Hz = 21.7X
    3
    """
    for name, value in (("fs", fs), ("speed_hz", speed_hz), ("keep_order", keep_order)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name}={value} must be a positive number")
    return max(int(np.floor(np.log2(fs / (2.0 * keep_order * speed_hz)))), 1)


def denoise_records(signals: ArrayLike, fs: float, speed_hz: ArrayLike,
                    rule: str = "universal") -> np.ndarray:
    """Wavelet-denoise records of rotor vibration, each at the depth its speed allows
    (:func:`synchronous_level`): the rotor's lines up to about 12X stay in the untouched
    approximation, only the detail bands above them are thresholded.

    Parameters
    ----------
    signals : array_like, shape (n_records, n_channels, n_samples)
        Displacements of each record (any unit).
    fs : float
        Sample rate (Hz).
    speed_hz : float or array_like of shape (n_records,)
        Spin speed of each record (Hz).
    rule : {"universal", "sure", "bayes"}
        Threshold rule of :func:`wavelet_denoise`.

    Returns
    -------
    denoised : ndarray, same shape as ``signals``

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> t = np.arange(10_000) / 10_000.0
    >>> clean = np.sin(2 * np.pi * 25.0 * t)[None, None]
    >>> noisy = clean + 0.3 * rng.standard_normal(clean.shape)
    >>> out = denoise_records(noisy, 10_000.0, 25.0)
    >>> bool(np.std(out - clean) < 0.5 * np.std(noisy - clean))
    True
    """
    sig = np.asarray(signals, dtype=np.float64)
    if sig.ndim != 3 or sig.shape[-1] < 16:
        raise ValueError("signals must have shape (n_records, n_channels, n_samples >= 16), "
                         f"got {sig.shape}")
    if not np.all(np.isfinite(sig)):
        raise ValueError("signals must be finite")
    if not (np.isfinite(fs) and fs > 0):
        raise ValueError(f"fs={fs} must be a positive number of Hz")
    speed = np.asarray(speed_hz, dtype=float)
    if speed.ndim > 1 or speed.size not in (1, sig.shape[0]):
        raise ValueError(f"speed_hz must be one value or one per record ({sig.shape[0]}), "
                         f"got shape {speed.shape}")
    speed = np.broadcast_to(speed.reshape(-1), sig.shape[:1])
    if not (np.all(np.isfinite(speed)) and np.all(speed > 0)):
        raise ValueError("speed_hz must be positive, one value per record")
    if rule not in RULES:
        raise ValueError(f"unknown rule {rule!r}; valid: {', '.join(RULES)}")
    out = np.empty_like(sig)
    levels = np.array([synchronous_level(fs, s) for s in speed])
    for level in np.unique(levels):
        rows = levels == level
        out[rows] = wavelet_denoise(sig[rows], rule=rule, level=int(level))
    return out


#: Rows denoised together.
_CHUNK_ROWS = 32


def _denoise_rows(flat: np.ndarray, wavelet: str, level: int, thresh_fn, mode: str,
                  n: int) -> np.ndarray:
    mean = flat.mean(axis=1, keepdims=True)
    coeffs = pywt.wavedec(flat - mean, wavelet, level=level, mode="periodization", axis=-1)
    sigma = np.median(np.abs(coeffs[-1]), axis=-1, keepdims=True) / 0.6745
    new = [coeffs[0]]
    for d in coeffs[1:]:
        t = thresh_fn(d, sigma, n)
        if mode == "soft":
            new.append(np.sign(d) * np.maximum(np.abs(d) - t, 0.0))
        else:
            new.append(np.where(np.abs(d) > t, d, 0.0))
    rec = pywt.waverec(new, wavelet, mode="periodization", axis=-1)[:, :n]
    out = rec - rec.mean(axis=1, keepdims=True) + mean   # odd lengths must not move the mean
    # constant (to rounding) or noise-free rows: nothing to remove
    keep = (sigma[:, 0] == 0.0) | (np.ptp(flat, axis=1) <= 1e-12 * np.abs(mean[:, 0]))
    out[keep] = flat[keep]
    return out


@njit(cache=True, nogil=True, parallel=True)
def _packet_energies(x, dec_lo, dec_hi, level, out):
    """Periodized wavelet-packet energies per row, bands in frequency order.  Matches
    ``pywt.dwt(..., mode="periodization")``: ``a[k] = sum_j h[j] x[(2k + L/2 - j) mod n]``."""
    n_rows, n = x.shape
    n_bands = 1 << level
    for r in prange(n_rows):
        mean = 0.0
        for i in range(n):
            mean += x[r, i]
        mean /= n
        nodes = np.empty((n_bands, n))
        for i in range(n):
            nodes[0, i] = x[r, i] - mean
        length = n
        count = 1
        for _ in range(level):
            half = length // 2
            nxt = np.empty((2 * count, half))
            for c in range(count):
                # a high-pass parent mirrors the spectrum: its children swap (Gray code)
                lo_slot, hi_slot = (2 * c, 2 * c + 1) if c % 2 == 0 else (2 * c + 1, 2 * c)
                _dwt_step(nodes[c], length, dec_lo, dec_hi, nxt[lo_slot], nxt[hi_slot])
            count *= 2
            length = half
            for c in range(count):
                for k in range(length):
                    nodes[c, k] = nxt[c, k]
        total = 0.0
        for c in range(n_bands):
            e = 0.0
            for k in range(length):
                e += nodes[c, k] * nodes[c, k]
            out[r, c] = e
            total += e
        for c in range(n_bands):
            out[r, c] = out[r, c] / total if total > 0 else 0.0


def packet_band_energies(x, wavelet: str = "db4", level: int = 3, *, axis: int = -1
                         ) -> np.ndarray:
    """Share of the AC energy in each of the ``2**level`` wavelet-packet bands (frequency order).

    The packet tree is the periodized one of PyWavelets (``WaveletPacket(...,
    mode="periodization").get_level(level, "freq")``), computed on the first
    ``n - n % 2**level`` samples.

    Examples
    --------
    >>> t = np.arange(4096) / 4096.0
    >>> e = packet_band_energies(np.sin(2 * np.pi * 60 * t), level=2)   # lowest quarter band
    >>> int(np.argmax(e)), round(float(e.sum()), 6)
    (0, 1.0)
    """
    if not (isinstance(level, int) and 1 <= level <= 8):
        raise ValueError(f"level={level!r} must be an integer in 1..8")
    if wavelet not in pywt.wavelist(kind="discrete"):
        raise ValueError(f"unknown wavelet {wavelet!r}; valid: any of pywt.wavelist("
                         "kind='discrete')")
    xm = as_signal(x, axis=axis)
    n = xm.shape[-1] - xm.shape[-1] % (1 << level)
    wav = pywt.Wavelet(wavelet)
    if n < wav.dec_len:
        raise ValueError(f"{xm.shape[-1]} samples are too few for {level} packet levels")
    flat = np.ascontiguousarray(xm.reshape(-1, xm.shape[-1])[:, :n])
    out = np.empty((flat.shape[0], 1 << level))
    _packet_energies(flat, np.array(wav.dec_lo), np.array(wav.dec_hi), level, out)
    return out.reshape(*xm.shape[:-1], 1 << level)
