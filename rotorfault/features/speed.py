"""Shaft speed from the vibration signals alone, or from a keyphasor.

:func:`estimate_speeds` takes a batch of x/y probe records and returns the rotation frequency of
each with a confidence (:class:`SpeedEstimate`); :func:`estimate_speed` is the one-record form.
The method and its limits are in :func:`estimate_speeds`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import as_signal, check_fs
from ._speed_search import (  # the search's rules and thresholds, documented there
    COMB_HARMONICS,
    LOW_CONFIDENCE,
    SPECTRA_BLOCK,
    STATUS_OK,
    search_speeds,
)
from .spectrum import windowed_rfft


@dataclass(frozen=True)
class SpeedEstimate:
    """Speeds estimated from the signals of a batch of records.

    Attributes
    ----------
    speed_hz : ndarray of shape (n_records,)
        Rotation frequency (Hz).
    confidence : ndarray of shape (n_records,)
        In [0, 1], the smallest of three scores.  (a) *Family margin*: for each competing
        explanation (the speed at twice, three times, half or a third of the estimate) the
        family rule of :func:`estimate_speeds` decided a pair of families; decided by strength,
        the score is ``(1 - r) / (1 - CLEAR_RATIO)`` with ``r`` the loser's strength over the
        winner's; decided by direction, the weaker family won, and the score is the smaller of
        its strength share and ``(margin - DIRECTIVITY_MARGIN) / (DIRECTIVITY_CLEAR -
        DIRECTIVITY_MARGIN)``; each clipped to [0, 1].  (b) *Noise margin*:
        ``log(q / PRESENT_FLOOR) / log(SNR_FULL / PRESENT_FLOOR)`` clipped to [0, 1], ``q`` the
        1X level over the median spectral level.  (c) :data:`WHIRL_CONFIDENCE` when the whirl
        rule chose the speed over a stronger line below it.  1: one clear forward 1X family;
        0: a tie between two speeds, or 1X lost in the noise.  Below :data:`LOW_CONFIDENCE`
        the speed should be checked (give it or a keyphasor): on the simulated dataset of
        ``benchmarks/bench_speed.py`` about 98 % of the speeds at or above it are right, about
        80 % of those below.
    alternative_hz : ndarray of shape (n_records,)
        The runner-up speed (Hz) that lowers the family margin most (for a whirl-rule speed:
        the stronger line it was chosen over); NaN where every competing family is clearly
        weaker (family margin 1).
    """

    speed_hz: np.ndarray
    confidence: np.ndarray
    alternative_hz: np.ndarray

    def __len__(self) -> int:
        return int(self.speed_hz.size)

    @property
    def low(self) -> np.ndarray:
        """Boolean mask of the low-confidence speeds (``confidence < LOW_CONFIDENCE``)."""
        return self.confidence < LOW_CONFIDENCE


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


def estimate_speed(x, y, fs: float, *, keyphasor=None, speed_range_hz=(1.0, None),
                   return_confidence: bool = False) -> float | tuple[float, float]:
    """Rotation frequency (Hz) of one x/y probe pair, with no tachometer.

    The one-record form of :func:`estimate_speeds` (the same numbers, bit for bit), or
    :func:`speed_from_keyphasor` when a ``keyphasor`` is given.

    Parameters
    ----------
    x, y : array_like, shape (n_samples,)
        Horizontal and vertical displacements (any unit, any DC offset).
    fs : float
        Sample rate (Hz).
    keyphasor : array_like of shape (n_samples,), optional
        Once-per-revolution pulse train; it decides the speed (confidence 1).
    speed_range_hz : (float, float or None)
        Search range for 1X (Hz); see :func:`estimate_speeds`.
    return_confidence : bool
        Also return the confidence in [0, 1] (:class:`SpeedEstimate`).

    Returns
    -------
    speed_hz : float
    confidence : float
        Only with ``return_confidence=True``.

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
    if not isinstance(return_confidence, bool | np.bool_):
        raise ValueError(f"return_confidence={return_confidence!r} must be True or False")
    if keyphasor is not None:
        sp = speed_from_keyphasor(keyphasor, fs)
        return (sp, 1.0) if return_confidence else sp
    xm = as_signal(x, "x")
    ym = as_signal(y, "y")
    if xm.ndim != 1 or xm.shape != ym.shape:
        raise ValueError(f"x and y must be 1-D signals of the same length, got shapes "
                         f"{xm.shape} and {ym.shape}")
    est = estimate_speeds(np.stack([xm, ym])[None], fs, speed_range_hz=speed_range_hz)
    sp = float(est.speed_hz[0])
    return (sp, float(est.confidence[0])) if return_confidence else sp


def _speed_range(speed_range_hz, fs: float) -> tuple[float, float]:
    try:
        low, high = speed_range_hz
        lo = 1.0 if low is None else float(low)
        hi = fs / (2.0 * COMB_HARMONICS) if high is None else float(high)
    except (TypeError, ValueError):
        raise ValueError(f"speed_range_hz={speed_range_hz!r} must be (low, high) in Hz, high "
                         "may be None") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise ValueError(f"speed_range_hz={speed_range_hz!r} must satisfy 0 < low < high")
    if hi >= 0.5 * fs:
        raise ValueError(f"speed_range_hz={speed_range_hz!r}: high must lie below the Nyquist "
                         f"frequency {0.5 * fs:g} Hz")
    return lo, hi


def centred_spectrum(x: np.ndarray) -> np.ndarray:
    """:func:`~rotorfault.features.spectrum.windowed_rfft` of ``x - mean(x)`` without another
    pass over the samples: the periodic Hann window puts the mean ``m`` into bin 0 as
    ``m n / 2`` and into bin 1 as ``-m n / 4``, nowhere else.

    Parameters
    ----------
    x : ndarray of shape (n_records, n_samples)

    Returns
    -------
    spectrum : ndarray of shape (n_records, n_samples // 2 + 1), complex
    """
    n = x.shape[-1]
    spec = windowed_rfft(x)
    mean = x.mean(axis=-1)
    spec[:, 0] -= mean * (n / 2)
    spec[:, 1] -= mean * (-n / 4)
    return spec


def estimate_speeds(signals, fs: float, *, speed_range_hz=(1.0, None)) -> SpeedEstimate:
    """Rotation frequency and its confidence for a batch of x/y probe records.

    Method (one real FFT per channel and record, then a compiled search per record):

    1. *Full spectrum.* The Hann-windowed spectra ``X``, ``Y`` of the two channels give the
       spectrum of ``z = x + i y`` at ``+f`` (forward whirl, ``F = |X + iY|``) and at ``-f``
       (backward, ``B = |X - iY|``).  A line's *forward strength* is its ``F`` (scallop
       corrected) and its *directivity* ``d = (F - B) / (F + B)`` is the signed minor-to-major
       axis ratio of its orbit ellipse (+1 circular forward, 0 rectilinear).  A line counts
       where its level ``sqrt((F^2 + B^2) / 2)`` stands :data:`PRESENT_FLOOR` times above the
       median level, so broadband noise and a DC gap offset do not matter.
    2. *Candidates.* The :data:`MAX_CANDIDATES` strongest forward peaks in the speed range, each
       refined to a fraction of a bin and scored by the comb ``sum_k F(k f) / k``
       (``k = 1..6``); the best is the first guess ``f``.
    3. *Family rule*: the true 1X is the strongest forward synchronous family.  For a
       fundamental ``g`` and its multiple ``m g`` (``m = 2, 3``) the lines ``j g``,
       ``j = 1..6 m``, split into the family of ``m g`` (``j`` a multiple of ``m``) and the
       ``1/m`` sub-harmonic family (the others); each family has a strength (the sum of its
       ``F``) and a directivity (``sum(F - B) / sum(F + B)``).  The stronger family wins:
       ``m g`` is the speed when its family is at least as strong, ``g`` when the sub-harmonic
       lines *together* outweigh it.  Direction breaks near-ties: the weaker family wins when
       it holds at least :data:`DIRECTION_RATIO` of the other's strength, is more forward by
       :data:`DIRECTIVITY_MARGIN` and forward itself (``d >= FORWARD_DIRECTIVITY``), because
       the unbalance force rotates with the shaft and drives 1X as a forward whirl, while the
       locked sub-harmonics of looseness and rub are nearly rectilinear and a crack 2X acting
       on the static sag is rectilinear or elliptical.  So a forward 0.5X of 40 % of 1X with a
       1.5X of 10 % does not halve the speed (0.5 < 1), a crack 2X twice a more forward 1X does
       not double it, and a sub-harmonic ``f / m`` is the speed only when its lines outweigh
       the whole family of ``f`` or are clearly more forward.  The rule is applied to ``f``
       (up, then down) until it no longer moves (at most :data:`MAX_SWITCHES` times).
    4. *Whirl rule* (once): the strongest forward peak above ``f`` of at least
       :data:`WHIRL_MIN_RATIO` of its strength, not a harmonic or half order of ``f``, not a
       combination tone (``f + q``, ``|f - q|``, ``2 f - q``, ``2 q - f``) of ``f`` with a
       stronger line ``q``, and nearly as forward as ``f``, is 1X: oil whirl (0.38-0.48X),
       quasi-periodic whirl and rub whip at the natural frequency lie *below* the running
       speed.  Then step 3 again.
    5. *Refinement*: each clear harmonic ``k f`` is located by the exact two-bin Hann
       interpolation of a complex line (``delta = (2 a - 1) / (1 + a)``, ``a`` the ratio of
       the larger neighbour to the peak bin; Grandke 1983, "Interpolation algorithms for
       discrete Fourier transforms of weighted signals", IEEE Trans. Instrum. Meas. 32(2),
       DOI 10.1109/TIM.1983.4315077), and the speed is their average weighted by level times
       ``k`` (the ``k``-th line pins ``f`` ``k`` times more finely).

    The confidence is described in :class:`SpeedEstimate`; each record's result depends on
    that record alone (a batch gives the numbers of one-record calls, bit for bit).

    Limits, measured with ``benchmarks/bench_speed.py`` on the disk probes of the default
    simulated dataset (640 records, both presets, all fault combinations, seed 3): at 0, 20
    and 40 dB SNR 95.2-95.8 % of the records within 0.5 % of the true speed (the estimator
    before issue 13: 94.8 %), 98 % of those with a confidence of at least
    :data:`LOW_CONFIDENCE` (about 88 % of the records).  A miss is a wrong line, not an
    inaccurate one.  What fails: oil-film period doubling or tripling of the seed001 rotor with
    a 0.5X or 1/3X as forward as 1X and stronger (the estimate is 0.5X or 1/3X: nothing in
    ``x, y`` separates it from a rotor at half or a third of the speed); a crack 2X that is
    stronger than 1X and more forward than a nearly rectilinear 1X (estimate 2X: by amplitudes
    and direction it is a rotor at twice the speed with a 0.5X); rectilinear rub or looseness
    sub-harmonics over five times 1X; quasi-periodic rub/looseness records of the lab rotor
    whose whip line and combination tones outweigh 1X (estimates 0.85-1.6X).  Give the speed or
    a keyphasor when it matters.

    Parameters
    ----------
    signals : array_like of shape (n_records, 2, n_samples) or (2, n_samples)
        Horizontal (x) and vertical (y) displacements, any unit, any DC offset.
    fs : float
        Sample rate (Hz).
    speed_range_hz : (float, float or None)
        Search range for 1X (Hz), ``0 < low < high < fs / 2``; the upper end defaults to
        ``fs / (2 * 6)`` so that the comb stays below Nyquist.

    Returns
    -------
    SpeedEstimate
        ``speed_hz``, ``confidence``, ``alternative_hz``, each of shape (n_records,).

    Raises
    ------
    ValueError
        Bad ``signals``, ``fs`` or ``speed_range_hz``, records too short for the range, or a
        record whose x and y are both constant.

    Examples
    --------
    >>> t = np.arange(10_000) / 10_000.0
    >>> w = 2 * np.pi * 50.0 * t
    >>> rub = np.stack([np.cos(w) + 0.4 * np.cos(w / 2) + 0.1 * np.cos(1.5 * w),   # forward
    ...                 np.sin(w) + 0.4 * np.sin(w / 2) + 0.1 * np.sin(1.5 * w)])  # 0.5X, 1.5X
    >>> crack = np.stack([0.5 * np.cos(w) + np.cos(2 * w),           # elliptical 2X above a
    ...                   0.5 * np.sin(w) + 0.2 * np.sin(2 * w)])    # circular forward 1X
    >>> est = estimate_speeds(np.stack([rub, crack]), 10_000.0)
    >>> np.round(est.speed_hz, 3).tolist(), np.round(est.confidence, 2).tolist()
    ([50.0, 50.0], [0.71, 0.83])
    >>> est.alternative_hz.tolist()
    [25.0, 100.0]
    """
    fs = check_fs(fs)
    sig = as_signal(signals, "signals")
    if sig.ndim == 2:
        sig = sig[None]
    if sig.ndim != 3 or sig.shape[1] != 2:
        raise ValueError(f"signals must have shape (2, n_samples) or (n_records, 2, "
                         f"n_samples) with x and y, got {np.shape(signals)}")
    n = sig.shape[-1]
    bins = _search_bins(speed_range_hz, fs, n)
    _check_vibrating(sig)
    parts = []
    for start in range(0, sig.shape[0], SPECTRA_BLOCK):
        block = sig[start: start + SPECTRA_BLOCK]
        parts.append(_speeds_from_spectra(centred_spectrum(block[:, 0]),
                                          centred_spectrum(block[:, 1]), fs, n, bins,
                                          offset=start))
    return SpeedEstimate(*(np.concatenate([getattr(p, name) for p in parts])
                           for name in ("speed_hz", "confidence", "alternative_hz")))


def _search_bins(speed_range_hz, fs: float, n: int) -> tuple[float, float]:
    """The FFT bins searched for 1X, from a validated ``speed_range_hz``."""
    lo, hi = _speed_range(speed_range_hz, fs)
    df = fs / n
    lo_bin, hi_bin = max(int(np.ceil(lo / df)), 2), min(int(hi / df), n // 2 - 2)
    if hi_bin <= lo_bin:
        raise ValueError(f"records of {n} samples at fs={fs:g} Hz are too short for "
                         f"speed_range_hz={speed_range_hz!r} (bins of {df:g} Hz)")
    return float(lo_bin), float(hi_bin)


def _check_vibrating(sig: np.ndarray) -> None:
    """Raise for records (n_records, 2, n_samples) whose x and y are both constant."""
    dead = np.flatnonzero((np.ptp(sig[:, 0], axis=-1) == 0) & (np.ptp(sig[:, 1], axis=-1) == 0))
    if dead.size:
        raise ValueError(f"record(s) {dead[:5].tolist()}: x and y are constant: no vibration to "
                         "take a speed from")


def _speeds_from_spectra(X: np.ndarray, Y: np.ndarray, fs: float, n: int,
                         bins: tuple[float, float], *, offset: int = 0) -> SpeedEstimate:
    """The search of :func:`estimate_speeds` on :func:`centred_spectrum` of the x and y
    channels of validated records, shape (B, n // 2 + 1) each; ``offset`` numbers the records
    in an error."""
    out = np.empty((X.shape[0], 4))
    search_speeds(X, Y, bins[0], bins[1], out)
    bad = np.flatnonzero(out[:, 3] != STATUS_OK)
    if bad.size:
        raise ValueError(f"record(s) {(bad[:5] + offset).tolist()}: no spectral peak in the "
                         "speed range")
    df = fs / n
    return SpeedEstimate(speed_hz=out[:, 0] * df, confidence=out[:, 1],
                         alternative_hz=out[:, 2] * df)
