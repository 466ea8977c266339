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

from ._checks import as_signal


def _universal(d: np.ndarray, sigma: float, n: int) -> float:
    return sigma * np.sqrt(2.0 * np.log(n))


def _sure(d: np.ndarray, sigma: float, n: int) -> float:
    """SureShrink threshold of one level (soft), with the hybrid fallback of Donoho and
    Johnstone (1995) to the universal threshold for sparse levels."""
    if sigma <= 0 or d.size == 0:
        return 0.0
    u = np.abs(d) / sigma
    m = u.size
    universal = np.sqrt(2.0 * np.log(m))
    if (np.sum(u**2) - m) / m <= np.log2(m) ** 1.5 / np.sqrt(m):
        return sigma * universal
    s = np.sort(u**2)
    cum = np.cumsum(s)
    k = np.arange(1, m + 1)
    risk = (m - 2.0 * k + cum + (m - k) * s) / m
    t = np.sqrt(s[np.argmin(risk)])
    return sigma * min(t, universal)


def _bayes(d: np.ndarray, sigma: float, n: int) -> float:
    signal_var = max(float(np.mean(d * d)) - sigma * sigma, 0.0)
    if signal_var == 0.0:
        return float(np.max(np.abs(d))) if d.size else 0.0
    return sigma * sigma / np.sqrt(signal_var)


#: Threshold rules (name -> function of coefficients, noise sigma, signal length).
RULES = {"universal": _universal, "sure": _sure, "bayes": _bayes}
#: Thresholding modes.
MODES = ("soft", "hard")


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
    out = np.empty_like(flat)
    thresh_fn = RULES[rule]
    for r in range(flat.shape[0]):
        row = flat[r]
        mean = row.mean()
        if np.ptp(row) <= 1e-12 * abs(mean):    # constant (to rounding): nothing to denoise
            out[r] = row
            continue
        coeffs = pywt.wavedec(row - mean, wavelet, level=level, mode="periodization")
        sigma = float(np.median(np.abs(coeffs[-1])) / 0.6745)
        if sigma == 0.0:                       # constant or noise-free: nothing to remove
            out[r] = row
            continue
        new = [coeffs[0]] + [pywt.threshold(d, thresh_fn(d, sigma, n), mode=mode)
                             for d in coeffs[1:]]
        rec = pywt.waverec(new, wavelet, mode="periodization")[:n]
        out[r] = rec - rec.mean() + mean     # odd-length padding must not move the mean
    return np.moveaxis(out.reshape(xm.shape), -1, axis)


def packet_band_energies(x, wavelet: str = "db4", level: int = 3, *, axis: int = -1
                         ) -> np.ndarray:
    """Share of the AC energy in each of the ``2**level`` wavelet-packet bands (frequency order).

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
    n = xm.shape[-1]
    flat = xm.reshape(-1, n)
    nodes = [flat - flat.mean(axis=1, keepdims=True)]     # frequency order at each level
    for _ in range(level):
        nxt = []
        for i, node in enumerate(nodes):
            a, d = pywt.dwt(node, wavelet, mode="periodization", axis=-1)
            # a high-pass branch mirrors the spectrum: its children swap order (Gray code)
            nxt += [a, d] if i % 2 == 0 else [d, a]
        nodes = nxt
    energies = np.stack([np.sum(nd * nd, axis=-1) for nd in nodes], axis=-1)
    total = energies.sum(axis=-1, keepdims=True)
    out = np.where(total > 0, energies / np.where(total > 0, total, 1.0), 0.0)
    return out.reshape(*xm.shape[:-1], 2**level)
