"""The compiled 1X search of :func:`~rotorfault.features.speed.estimate_speeds`, and the
rules and thresholds it applies (frequencies in FFT bins).  The method is documented in
:func:`~rotorfault.features.speed.estimate_speeds`; this module holds only its kernels."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

#: Harmonics of a candidate 1X scored by the comb and measured by the family tests.
COMB_HARMONICS = 6
#: Forward peaks tried as the fundamental.
MAX_CANDIDATES = 8
#: A line counts only where its level stands this many times above the median spectral level.
PRESENT_FLOOR = 5.0
#: Harmonics that refine the speed must stand this many times above it.
REFINE_FLOOR = 10.0
#: Whirl rule: a line above the fundamental at least this fraction of its strength ...
WHIRL_MIN_RATIO = 0.12
#: ... not more than this much less forward, ``(F - B) / (F + B)``, than it.
WHIRL_DIRECTIVITY_SLACK = 0.1
#: A speed the whirl rule chose over a stronger line is at most this confident.
WHIRL_CONFIDENCE = 0.4
#: Family rule: a weaker family at least this fraction of the stronger one's strength ...
DIRECTION_RATIO = 0.2
#: ... wins when it is more forward by this margin, ``(F - B) / (F + B)`` ...
DIRECTIVITY_MARGIN = 0.1
#: ... and forward itself (an unbalance-like whirl).
FORWARD_DIRECTIVITY = 0.5
#: A losing family at or below this fraction of the winner leaves no ambiguity ...
CLEAR_RATIO = 0.3
#: ... and so does a directivity margin of this much when the direction decided.
DIRECTIVITY_CLEAR = 0.5
#: 1X at this multiple of the median spectral level (or more) is clear of the noise.
SNR_FULL = 50.0
#: Confidence below this is reported as a low-confidence speed (``SpeedEstimate.low``).
LOW_CONFIDENCE = 0.5
#: Family switches at most, before and after the whirl rule.
MAX_SWITCHES = 4
#: Records transformed together (keeps the spectra of a block in cache).
SPECTRA_BLOCK = 64
#: Strong lines (forward and backward peaks) checked for combination tones.
_STRONG_LINES = 16

STATUS_OK, STATUS_NO_PEAK = 0, 1


# --- compiled search (frequencies in FFT bins) ----------------------------------------------

@njit(cache=True, nogil=True, error_model="numpy")
def _line(F, B, M, A, g, level):
    """The line nearest bin ``g`` (the largest ``F + B`` within one bin, a local maximum whose
    level ``A`` reaches ``level``): fractional position and scallop-corrected forward and
    backward magnitudes; position -1 when there is none."""
    nb = M.size
    j = int(np.floor(g + 0.5))
    if j < 2 or j > nb - 3:
        return -1.0, 0.0, 0.0
    jj = j
    if M[j - 1] > M[jj]:
        jj = j - 1
    if M[j + 1] > M[jj]:
        jj = j + 1
    mc = M[jj]
    if not (mc >= M[jj - 1] and mc >= M[jj + 1]) or A[jj] < level or mc <= 0:
        return -1.0, 0.0, 0.0
    ml, mr = M[jj - 1], M[jj + 1]
    if mr >= ml:                       # line between jj and jj + 1
        a = mr / mc
        d = min(max((2.0 * a - 1.0) / (1.0 + a), 0.0), 0.5)
    else:
        a = ml / mc
        d = -min(max((2.0 * a - 1.0) / (1.0 + a), 0.0), 0.5)
    gain = 1.0 if d == 0.0 else np.sin(np.pi * d) / (np.pi * d) / (1.0 - d * d)
    return jj + d, F[jj] / gain, B[jj] / gain


@njit(cache=True, nogil=True, error_model="numpy")
def _strength(F, B, M, A, g, level):
    """Forward strength of the line at ``g``: its scallop-corrected ``F`` (0 if none)."""
    return _line(F, B, M, A, g, level)[1]


@njit(cache=True, nogil=True, error_model="numpy")
def _families(F, B, M, A, g, m, level):
    """Forward strength (sum of ``F``) and directivity (``sum(F - B) / sum(F + B)``) of the
    family of ``m g`` (lines ``j g``, ``j`` a multiple of ``m``) and of the ``1/m``
    sub-harmonic family (the other ``j``), over ``j = 1 .. m * COMB_HARMONICS``."""
    s_hi = s_lo = n_hi = n_lo = t_hi = t_lo = 0.0
    top = M.size - 3
    for j in range(1, m * COMB_HARMONICS + 1):
        h = j * g
        if h > top:
            break
        pos, fa, ba = _line(F, B, M, A, h, level)
        if pos < 0:
            continue
        if j % m == 0:
            s_hi += fa
            n_hi += fa - ba
            t_hi += fa + ba
        else:
            s_lo += fa
            n_lo += fa - ba
            t_lo += fa + ba
    d_hi = n_hi / t_hi if t_hi > 0 else 0.0
    d_lo = n_lo / t_lo if t_lo > 0 else 0.0
    return s_hi, s_lo, d_hi, d_lo


@njit(cache=True, nogil=True, error_model="numpy")
def _decide(s_hi, s_lo, d_hi, d_lo):
    """Family rule for a pair: whether the higher speed wins, and how clearly (1: no
    contest, 0: a tie).  The stronger family wins unless the weaker one holds at least
    DIRECTION_RATIO of its strength and is clearly more forward."""
    if s_hi >= s_lo:
        win_hi = True
        if (s_lo >= DIRECTION_RATIO * s_hi and d_lo >= d_hi + DIRECTIVITY_MARGIN
                and d_lo >= FORWARD_DIRECTIVITY):
            win_hi = False
    else:
        win_hi = (s_hi >= DIRECTION_RATIO * s_lo and d_hi >= d_lo + DIRECTIVITY_MARGIN
                  and d_hi >= FORWARD_DIRECTIVITY)
    s_win, s_lose = (s_hi, s_lo) if win_hi else (s_lo, s_hi)
    d_win, d_lose = (d_hi, d_lo) if win_hi else (d_lo, d_hi)
    if s_win <= 0:
        return win_hi, 0.0
    if s_win >= s_lose:                 # by strength
        return win_hi, min(max((1.0 - s_lose / s_win) / (1.0 - CLEAR_RATIO), 0.0), 1.0)
    # by direction: the weaker family won, so no clearer than its share of the stronger's
    # strength, and than the directivity margin beyond the minimum
    by_margin = (d_win - d_lose - DIRECTIVITY_MARGIN) / (DIRECTIVITY_CLEAR - DIRECTIVITY_MARGIN)
    return win_hi, min(max(by_margin, 0.0), s_win / s_lose, 1.0)


@njit(cache=True, nogil=True, error_model="numpy")
def _comb(F, B, M, A, f, level):
    total = 0.0
    top = M.size - 3
    for k in range(1, COMB_HARMONICS + 1):
        if k * f > top:
            break
        total += _strength(F, B, M, A, k * f, level) / k
    return total


@njit(cache=True, nogil=True, error_model="numpy")
def _at(F, B, M, A, g, level):
    """Refined position of the line at ``g``, or ``g`` itself when there is none."""
    pos, _, _ = _line(F, B, M, A, g, level)
    return pos if pos >= 0 else g


@njit(cache=True, nogil=True, error_model="numpy")
def _apply_family_rule(F, B, M, A, f, lo, hi, level):
    for _ in range(MAX_SWITCHES):
        new = -1.0
        for m in (2, 3):
            if m * f <= hi:
                s_hi, s_lo, d_hi, d_lo = _families(F, B, M, A, f, m, level)
                if s_hi > 0 and _decide(s_hi, s_lo, d_hi, d_lo)[0]:
                    new = _at(F, B, M, A, m * f, level)
                    break
        if new < 0:
            for m in (2, 3):
                g = f / m
                if g >= lo:
                    s_hi, s_lo, d_hi, d_lo = _families(F, B, M, A, g, m, level)
                    if s_lo > 0 and not _decide(s_hi, s_lo, d_hi, d_lo)[0]:
                        new = _at(F, B, M, A, g, level)
                        break
        if new < 0:
            break
        f = new
    return f


@njit(cache=True, nogil=True, error_model="numpy")
def _directivity(F, B, M, A, g, level):
    pos, fa, ba = _line(F, B, M, A, g, level)
    if pos < 0 or fa + ba <= 0:
        return 0.0
    return (fa - ba) / (fa + ba)


@njit(cache=True, nogil=True, error_model="numpy")
def _top_peaks(mag, lo, hi, level, A, count, pos_out, val_out):
    """The ``count`` largest local maxima of ``mag`` in bins ``lo..hi`` whose level ``A``
    reaches ``level``, largest first; returns how many were found."""
    found = 0
    for k in range(max(lo, 1), min(hi, mag.size - 2) + 1):
        v = mag[k]
        if not (v > mag[k - 1] and v >= mag[k + 1]) or A[k] < level:
            continue
        if found == count and v <= val_out[count - 1]:
            continue
        i = found if found < count else count - 1
        while i > 0 and val_out[i - 1] < v:
            val_out[i] = val_out[i - 1]
            pos_out[i] = pos_out[i - 1]
            i -= 1
        val_out[i] = v
        pos_out[i] = k
        if found < count:
            found += 1
    return found


@njit(cache=True, nogil=True, error_model="numpy")
def _whirl_switch(F, B, M, A, f, cand, n_cand, level):
    """The 1X above a sub-synchronous whirl winner ``f`` (step 4), or -1."""
    tol = 2.5
    s_f = _strength(F, B, M, A, f, level)
    d_f = _directivity(F, B, M, A, f, level)
    q_pos = np.empty(_STRONG_LINES, dtype=np.int64)
    q_val = np.empty(_STRONG_LINES)
    b_pos = np.empty(_STRONG_LINES, dtype=np.int64)
    b_val = np.empty(_STRONG_LINES)
    n_f = _top_peaks(F, 1, M.size - 2, 0.0, A, _STRONG_LINES, q_pos, q_val)
    n_b = _top_peaks(B, 1, M.size - 2, 0.0, A, _STRONG_LINES, b_pos, b_val)
    best = -1.0
    best_s = WHIRL_MIN_RATIO * s_f
    for c in range(n_cand):
        p = _at(F, B, M, A, float(cand[c]), level)
        if p <= 1.05 * f:
            continue
        k = np.floor(2.0 * p / f + 0.5)
        if abs(p - 0.5 * k * f) <= max(tol, 0.01 * p):
            continue                    # harmonic or half-order line of f
        pos, fa, ba = _line(F, B, M, A, p, level)
        if pos < 0:
            continue
        s_p = fa
        if s_p <= best_s or (fa - ba) / (fa + ba) < d_f - WHIRL_DIRECTIVITY_SLACK:
            continue
        a_p = A[int(np.floor(pos + 0.5))]
        comb = False
        for side in range(2):
            npk = n_f if side == 0 else n_b
            for i in range(npk):
                q = float(q_pos[i] if side == 0 else b_pos[i])
                aq = q_val[i] if side == 0 else b_val[i]
                if aq <= a_p or abs(q - p) <= tol or abs(q - f) <= tol:
                    continue
                if min(abs(p - (f + q)), abs(p - abs(f - q)), abs(p - (2 * f - q)),
                       abs(p - (2 * q - f))) <= tol:
                    comb = True
                    break
            if comb:
                break
        if not comb:
            best, best_s = p, s_p
    return best


@njit(cache=True, nogil=True, error_model="numpy")
def _refine(F, B, M, A, f, level):
    """Average of the clear harmonics' ``(k-th line position) / k``, weighted by level * k."""
    num = 0.0
    den = 0.0
    top = M.size - 3
    for k in range(1, COMB_HARMONICS + 1):
        if k * f > top:
            break
        pos, fa, ba = _line(F, B, M, A, k * f, level)
        if pos < 0:
            continue
        fk = pos / k
        if abs(fk - f) > 0.5:
            continue
        w = (fa + ba) * k
        num += w * fk
        den += w
    return num / den if den > 0 else f


@njit(cache=True, nogil=True, error_model="numpy")
def _confidence(F, B, M, A, f, lo, hi, level, floor):
    """Family margin and noise margin of ``f`` (see :class:`SpeedEstimate`), with the
    runner-up speed (-1 when none)."""
    family = 1.0 if _strength(F, B, M, A, f, level) > 0 else 0.0
    alt = -1.0
    for m in (2, 3):
        for up in (True, False):
            g = f if up else f / m
            if (up and m * f > hi) or (not up and g < lo):
                continue
            s_hi, s_lo, d_hi, d_lo = _families(F, B, M, A, g, m, level)
            if (s_lo if up else s_hi) <= 0:
                continue                # no competing family at all
            clear = _decide(s_hi, s_lo, d_hi, d_lo)[1]
            if clear < family:
                family = clear
                alt = m * f if up else g
    j = int(np.floor(f + 0.5))
    q = max(A[j - 1], A[j], A[j + 1]) / floor if floor > 0 else np.inf
    noise = min(max(np.log(q / PRESENT_FLOOR) / np.log(SNR_FULL / PRESENT_FLOOR), 0.0), 1.0)
    return min(family, noise), alt


@njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def search_speeds(X, Y, lo, hi, out):
    """Per record: ``out[r] = (speed, confidence, runner-up, status)``, speeds in bins."""
    n_rec, nb = X.shape
    for r in prange(n_rec):
        F = np.empty(nb)
        B = np.empty(nb)
        M = np.empty(nb)
        A = np.empty(nb)
        for k in range(nb):
            xr, xi = X[r, k].real, X[r, k].imag
            yr, yi = Y[r, k].real, Y[r, k].imag
            f2 = (xr - yi) * (xr - yi) + (xi + yr) * (xi + yr)    # |X + iY|^2: z at +f
            b2 = (xr + yi) * (xr + yi) + (xi - yr) * (xi - yr)    # |X - iY|^2: z at -f
            F[k] = np.sqrt(f2)
            B[k] = np.sqrt(b2)
            M[k] = F[k] + B[k]
            A[k] = np.sqrt(0.5 * (f2 + b2))
        floor = np.median(A[1:])
        level = PRESENT_FLOOR * floor
        cand = np.empty(MAX_CANDIDATES, dtype=np.int64)
        cval = np.empty(MAX_CANDIDATES)
        n_cand = _top_peaks(F, int(lo), int(hi), level, A, MAX_CANDIDATES, cand, cval)
        best = -1.0
        best_score = 0.0
        for c in range(n_cand):
            f = _at(F, B, M, A, float(cand[c]), level)
            score = _comb(F, B, M, A, f, level)
            if score > best_score:
                best, best_score = f, score
        if best < 0:
            # no forward peak clear of the noise: the largest line of any direction, confidence 0
            n_any = _top_peaks(M, int(lo), int(hi), 0.0, A, 1, cand, cval)
            if n_any == 0:
                out[r, 0] = np.nan
                out[r, 1] = 0.0
                out[r, 2] = np.nan
                out[r, 3] = STATUS_NO_PEAK
                continue
            f = _at(F, B, M, A, float(cand[0]), 0.0)
            out[r, 0] = _refine(F, B, M, A, f, 0.0)
            out[r, 1] = 0.0
            out[r, 2] = np.nan
            out[r, 3] = STATUS_OK
            continue
        f = _apply_family_rule(F, B, M, A, best, lo, hi, level)
        whirl = _whirl_switch(F, B, M, A, f, cand, n_cand, level)
        overridden = f
        if whirl > 0:
            f = _apply_family_rule(F, B, M, A, whirl, lo, hi, level)
        f = _refine(F, B, M, A, f, REFINE_FLOOR * floor)
        conf, alt = _confidence(F, B, M, A, f, lo, hi, level, floor)
        if whirl > 0:
            conf = min(conf, WHIRL_CONFIDENCE)
            alt = overridden
        out[r, 0] = f
        out[r, 1] = conf
        out[r, 2] = alt if alt > 0 else np.nan
        out[r, 3] = STATUS_OK
