"""Transient features: a fixed-length, machine-independent vector per run-up or coast-down.

Each record's x/y signals of one probe plane are order tracked
(:func:`~rotorfault.features.order_tracking.order_spectra`, blocks of 2 revolutions every
revolution, so 0.5X, 1X, 2X and 3X fall on bins) and every feature but the matched 2X of a
run without a critical (below) is relative to the run's own measured first critical speed
``N_c`` (the largest 1X Bode peak, :func:`~rotorfault.features.resonance.critical_speeds`)
and, but for the two 1X velocities, to the 1X amplitude, so it does not depend on the
machine's size, speed or probe gain:

- ``tr_af_1x``: API 684 amplification factor of the 1X peak (half-power method);
- ``tr_2x_half_crit``: 2X/1X at the largest 2X peak near ``N_c / 2``
  (:func:`~rotorfault.features.resonance.half_critical_2x_peak`, on 4-revolution blocks
  every revolution), the breathing crack's
  run-up signature (physics.md 3, 11.4); ``tr_2x_half_vs_away``: its log ratio to the median
  2X/1X away from ``N_c / 2``; ``tr_2x_peak_rel``: the 2X peak over the 1X peak at ``N_c``;
- ``tr_2x_matched``: ``log10`` of the matched-filter (generalised likelihood ratio) statistic
  of the 2X order track for the crack's half-critical resonance
  (:func:`matched_2x_statistic`): the template is the run's own 1X Bode read at twice the
  speed and divided by the squared frequency (the mode's receptance, which shapes the 1X
  unbalance response and the crack's 2X alike), the statistic is whitened by each block's
  noise floor, so it measures the 2X resonance against the noise rather than against 1X
  (capped at :data:`MATCHED_CAP`); ``tr_2x_matched_rel``: the 2X energy the matched filter
  explains over the 1X energy in the same blocks (``log10``), the noise-free counterpart;
- per speed bin of ``N / N_c`` (:data:`SPEED_BINS`): the median 0.5X/1X (``tr_half_x_<bin>``),
  sub-synchronous/1X (0.1-0.95X, 4-revolution blocks; ``tr_subsync_<bin>``), 2X/1X, 3X/1X
  and the backward/forward ratio of the 1X whirl of the full spectrum
  (``tr_bwd_fwd_1x_<bin>``: ``|c_x - i c_y| / |c_x + i c_y|``, 0 for a circular forward
  orbit, 1 for a line);
- ``tr_subsync_max``, ``tr_3x_max``: the largest sub-synchronous and 3X ratios of the run;
- ``tr_1x_velocity_top_mm_s``, ``tr_1x_velocity_crit_mm_s``: the 1X zero-to-peak velocity
  per channel (mm/s) over the top tenth of the run's speeds and at the critical, the
  ISO-style severity of the unbalance (well above the critical the disk turns about its
  mass centre, so the 1X velocity there approaches the unbalance grade ``e omega``) and the
  one absolute quantity (signals in metres);
- ``tr_subsync_onset``: the speed where sub-synchronous motion starts over ``N_c`` (NaN when
  it never does);
- ``tr_crit_halfpower_asym``: ``(N_2 - N_c) / (N_c - N_1)``, the asymmetry of the resonance
  (a rub or loose housing bends the peak: stiffening or softening).

Ratios are ``log10`` of the amplitude ratios (floored at 1e-6), so a ratio of 0.003 and one
of 1.45 differ by a fixed amount whatever the unbalance.  Values that a run does not reach
(no critical in the run: no 1X peak the run passes, :func:`run_critical`; an empty
bin) are NaN: the tree models route them.  A run without a critical still gets the matched
2X columns, over every block whose doubled speed the run reaches: the template is the run's
receptance, which a critically damped rotor has too (the oil-film preset seed 001, whose
1X rises to a plateau through its linear critical in 95 % of its run-ups).

The resonance shift against the healthy linear model's critical (seed 002's migration) is a
feature only where a scorer knows that critical: :func:`transient_features` adds
``tr_resonance_shift`` when ``reference_critical_hz`` is given, and the transient model of
``rotorfault run`` leaves it out (:data:`MODEL_COLUMNS`).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pandas as pd

from .order_phasors import OrderPhasors, block_order_phasors
from .order_tracking import order_spectra
from .resonance import (
    CriticalSpeed,
    critical_speeds,
    half_critical_2x_peak,
    resonance_shift,
    subsynchronous_onset,
    subsynchronous_ratio,
)

#: Speed bins of ``N / N_c`` (measured first critical): ``(name, low, high)``.
SPEED_BINS = (("b0", 0.0, 0.45), ("b1", 0.45, 0.6), ("b2", 0.6, 0.9), ("b3", 0.9, 1.1),
              ("b4", 1.1, math.inf))
#: Samples per revolution of the angle grid (orders up to 7X resolve).
SAMPLES_PER_REV = 16
#: Floor of the amplitude ratios before ``log10``.
RATIO_FLOOR = 1e-6
#: Half-width of the window around ``N_c / 2`` (share of it) for the half-critical 2X peak.
HALF_TOLERANCE = 0.15
#: A 1X peak counts as the run's critical only if it stands this many times above the 1X
#: amplitude at the start of the run and above the lowest 1X after it (:func:`run_critical`).
PEAK_OVER_ENDS = 1.05
#: Prominence of a candidate critical (share of the run's largest 1X): a rubbing rotor's 1X
#: may end the run above its first resonance peak.
CRITICAL_PROMINENCE = 0.1

#: Speeds ``N / N_c`` over which the 2X order track is matched (the half-critical resonance
#: and its flanks; the template needs twice these speeds inside the run).
MATCHED_RATIO = (0.25, 0.8)
#: The matched 2X statistic is capped here: beyond it (d' about 30) an ideal detector is
#: certain, and an uncapped statistic of a noise-free record grows with the float32 floor of
#: the stored signal, far outside what a model trained on noisy records has seen.
MATCHED_CAP = 1e3
#: Revolutions per block of the matched 2X statistic (non-overlapping blocks: independent
#: noise; 4 revolutions put 0.25X-spaced noise bins between the harmonics).
MATCHED_REVS = 4

_BIN_FEATURES = ("half_x", "subsync", "2x", "3x", "bwd_fwd_1x")
#: Feature columns of :func:`transient_features` that a model may read (every column but the
#: resonance shift, which needs the machine's linear model).
MODEL_COLUMNS = (
    "tr_af_1x", "tr_crit_halfpower_asym", "tr_2x_half_crit", "tr_2x_half_vs_away",
    "tr_2x_peak_rel", "tr_2x_matched", "tr_2x_matched_rel", "tr_subsync_max", "tr_3x_max",
    "tr_subsync_onset",
    "tr_1x_velocity_top_mm_s", "tr_1x_velocity_crit_mm_s",
    *(f"tr_{f}_{b}" for f in _BIN_FEATURES for b, _, _ in SPEED_BINS),
)


def _log_ratio(num, den) -> np.ndarray:
    num = np.asarray(num, dtype=float)
    den = np.asarray(den, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = num / den
    return np.log10(np.maximum(np.where(np.isfinite(r), r, np.nan), RATIO_FLOOR))


def _median(values: np.ndarray, mask: np.ndarray) -> float:
    v = values[mask & np.isfinite(values)]
    return float(np.median(v)) if v.size else math.nan


def _check_inputs(x, y, fs, speed_hz) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
    xa = np.asarray(x, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    sp = np.asarray(speed_hz, dtype=np.float64)
    if xa.ndim != 1 or xa.shape != ya.shape or xa.shape != sp.shape:
        raise ValueError(f"x, y and speed_hz must be 1-D arrays of one length, got shapes "
                         f"{xa.shape}, {ya.shape}, {sp.shape}")
    if not (isinstance(fs, int | float) and not isinstance(fs, bool) and math.isfinite(fs)
            and fs > 0):
        raise ValueError(f"fs={fs!r} must be a positive number of Hz")
    if not (np.all(np.isfinite(xa)) and np.all(np.isfinite(ya))):
        raise ValueError("x and y must be finite (a flagged record carries no data)")
    if not (np.all(np.isfinite(sp)) and np.all(sp > 0)):
        raise ValueError("speed_hz must be finite and positive at every sample")
    return xa, ya, float(fs), sp


def _matched_phasors(x: np.ndarray, y: np.ndarray, fs: float, speed_hz: np.ndarray
                     ) -> OrderPhasors:
    """Least-squares order phasors of the matched 2X statistic on the raw samples:
    non-overlapping :data:`MATCHED_REVS`-revolution blocks (independent noise)."""
    return block_order_phasors(np.stack([x, y]), fs, speed_hz=speed_hz,
                               revs_per_block=MATCHED_REVS)


def _matched_from_phasors(p: OrderPhasors, critical_hz: float | None
                          ) -> tuple[float, float]:
    """(statistic, share of 1X explained) of :func:`matched_2x_statistic`; ``critical_hz``
    None: every block whose doubled speed the run reaches (a run without a critical)."""
    s = p.speed_hz
    if s.size < 3:
        return math.nan, math.nan
    c1 = p.phasors[:, :, p.order(1.0)]                       # (n_channels, n_blocks)
    c2 = p.phasors[:, :, p.order(2.0)]
    var = p.noise_var[:, :, p.order(2.0)]
    order = np.argsort(s, kind="stable")
    ss = s[order]
    win = ((2 * s >= ss[0]) & (2 * s <= ss[-1])
           & np.all(np.isfinite(c2) & np.isfinite(c1), axis=0) & np.all(var > 0, axis=0))
    if critical_hz is not None:
        lo, hi = MATCHED_RATIO
        win &= (s >= lo * critical_hz) & (s <= hi * critical_hz)
    if np.count_nonzero(win) < 3:
        return math.nan, math.nan
    stat = 0.0
    explained = 0.0
    at = 2 * s[win]
    for ch in range(c1.shape[0]):
        track = c1[ch, order]
        h = (np.interp(at, ss, track.real) + 1j * np.interp(at, ss, track.imag)) / at ** 2
        w = 1.0 / var[ch, win]
        norm = float(np.sum(np.abs(h) ** 2 * w))
        if not norm > 0:
            return math.nan, math.nan
        stat += abs(np.sum(np.conj(h) * c2[ch, win] * w)) ** 2 / norm
        explained += (abs(np.sum(np.conj(h) * c2[ch, win])) ** 2
                      / float(np.sum(np.abs(h) ** 2)))
    one_x = float(np.sum(np.abs(c1[:, win]) ** 2))
    return float(stat), explained / one_x if one_x > 0 else math.nan


def matched_2x_statistic(x, y, fs: float, speed_hz, critical_hz: float | None) -> float:
    """Matched-filter statistic of a run's 2X order track for a crack's 2X response: the
    resonance at half the critical, or over the whole run where it has no critical.

    A breathing crack's 2X force (physics.md 3: the stiffness modulated at twice the spin
    acting on the static deflection) has a fixed amplitude and a fixed phase to the shaft, so
    its 2X response at speed ``N`` is the rotor's receptance at ``2N`` times one unknown
    complex constant per channel.  The run measures that receptance itself: the 1X unbalance
    response at speed ``M`` is the receptance at ``M`` times ``m e M^2``.  The template of the
    2X phasor at ``N`` is therefore ``h(N) = c_1X(2N) / (2N)^2`` (the 1X Bode interpolated at
    twice the speed), and the generalised likelihood-ratio statistic of a 2X track ``z`` in
    white noise of per-block variance ``s^2`` is, summed over the two channels,

    .. math::  T = \\sum_{ch} \\frac{|\\sum_k h_k^* z_k / s_k^2|^2}{\\sum_k |h_k|^2 / s_k^2}

    over the non-overlapping :data:`MATCHED_REVS`-revolution blocks whose speed lies in
    :data:`MATCHED_RATIO` times ``critical_hz`` and whose doubled speed the run reaches.  The
    phasors ``z`` and ``c_1X`` are least-squares fits on the raw samples
    (:func:`~rotorfault.features.order_phasors.block_order_phasors`: every half order to 8X,
    the mean and a linear and quadratic drift of 1X and 2X, per block), and ``s_k^2`` is each
    phasor's least-squares variance under the block's broadband noise (the median power of the
    residual at the odd quarter orders, over ``ln 2``), so no sample's noise is lost to an
    angle grid.  A steady 2X line adds the ideal observer's ``d'^2 / 2`` (``d'`` of the 2X
    response alone, as :mod:`~rotorfault.simulate.visibility` defines it) over the noise's
    mean of 2 (``T`` is about ``chi^2_4 / 2`` under noise alone); a 2X resonance swept
    through in a few blocks adds about 0.8 of it (its change inside a block is fitted, not
    matched).  An angle grid of 16 samples per revolution (the first version) reached half
    of it on a steady line.

    Parameters
    ----------
    x, y : array_like of shape (n_samples,)
        The two probe signals of one plane.
    fs : float
        Sample rate (Hz).
    speed_hz : array_like of shape (n_samples,)
        Rotation frequency at each sample (Hz, > 0).
    critical_hz : float or None
        The run's first critical speed (Hz), e.g. its largest 1X Bode peak; None for a run
        without one (a critically damped rotor): every block whose doubled speed the run
        reaches.

    Returns
    -------
    statistic : float
        ``T`` (dimensionless); NaN when fewer than 3 blocks qualify (the run does not pass
        half the critical with room to double the speed, or with ``critical_hz`` None does
        not double its speed) or the run has no 1X response.

    Examples
    --------
    >>> fs, n = 2000.0, 60000
    >>> sp = np.linspace(10.0, 60.0, n)
    >>> th = 2 * np.pi * np.cumsum(sp) / fs
    >>> def receptance(f):                                   # one mode at 40 Hz, 2 % damping
    ...     return 1.0 / (40.0**2 - f**2 + 2j * 0.02 * 40.0 * f)
    >>> one_x = receptance(sp) * sp**2
    >>> two_x = 20.0 * receptance(2 * sp)                     # the crack's 2X response
    >>> noise = np.random.default_rng(0).normal(0, 0.05, (2, n))
    >>> z1, z2 = one_x * np.exp(1j * th), two_x * np.exp(2j * th)
    >>> sound = z1.real + noise[0], z1.imag + noise[1]
    >>> cracked = sound[0] + z2.real, sound[1] + z2.imag
    >>> t0 = matched_2x_statistic(*sound, fs, sp, 40.0)
    >>> t1 = matched_2x_statistic(*cracked, fs, sp, 40.0)
    >>> t0 < 20 < 1000 < t1
    True
    """
    xa, ya, fs, sp = _check_inputs(x, y, fs, speed_hz)
    if critical_hz is not None and not (
            isinstance(critical_hz, int | float) and not isinstance(critical_hz, bool)
            and math.isfinite(critical_hz) and critical_hz > 0):
        raise ValueError(f"critical_hz={critical_hz!r} must be a positive number of Hz or "
                         "None")
    return _matched_from_phasors(_matched_phasors(xa, ya, fs, sp),
                                 None if critical_hz is None else float(critical_hz))[0]


def run_critical(speed_hz: np.ndarray, amplitude_1x: np.ndarray) -> CriticalSpeed | None:
    """The run's first critical: the largest 1X Bode peak that the run passes.

    A peak of :func:`~rotorfault.features.resonance.critical_speeds` (prominence
    :data:`CRITICAL_PROMINENCE`) counts when it stands
    :data:`PEAK_OVER_ENDS` times above the 1X at the start of the run (median of the first
    three steps) and above the lowest 1X after it (three-step running median), so a run that
    ends on a rising 1X has not passed it.  A rubbing rotor whose 1X climbs again towards
    the top speed (the stator stiffens it: a second, higher resonance in contact) keeps its
    first critical; the first version compared every peak with the run's last steps and
    found no critical in a quarter of the rubbing lab-rig run-ups.

    Parameters
    ----------
    speed_hz, amplitude_1x : array_like of shape (n_steps,)
        Speed (Hz) and 1X amplitude of each step of the run's Bode table (any order).

    Returns
    -------
    CriticalSpeed or None
        None when no peak qualifies (the run does not pass a resonance).
    """
    sp = np.asarray(speed_hz, dtype=float)
    amp = np.asarray(amplitude_1x, dtype=float)
    if sp.ndim != 1 or amp.shape != sp.shape:
        raise ValueError(f"speed_hz and amplitude_1x must be 1-D of one length, got "
                         f"{np.shape(speed_hz)} and {np.shape(amplitude_1x)}")
    if not (np.all(np.isfinite(sp)) and np.all(np.isfinite(amp))):
        raise ValueError("speed_hz and amplitude_1x must be finite")
    order = np.argsort(sp, kind="stable")
    ss, aa = sp[order], amp[order]
    if aa.size < 7:
        return None
    smooth = np.median(np.lib.stride_tricks.sliding_window_view(aa, 3), axis=1)   # (n - 2,)
    start = float(np.median(aa[:3]))
    passed = []
    for cs in critical_speeds(ss, aa, prominence=CRITICAL_PROMINENCE):
        after = smooth[np.searchsorted(ss, cs.speed_hz, side="right"):]     # steps j + 1 ...
        if after.size >= 2 and cs.amplitude >= PEAK_OVER_ENDS * max(start, float(after.min())):
            passed.append(cs)
    return max(passed, key=lambda cs: cs.amplitude) if passed else None


def transient_features(x, y, fs: float, speed_hz, *,
                       reference_critical_hz: float | None = None) -> dict[str, float]:
    """Transient features of one run-up or coast-down (see the module docstring).

    Parameters
    ----------
    x, y : array_like of shape (n_samples,)
        The two orthogonal probe signals of one plane (any unit; y 90 degrees after x in the
        direction of rotation).
    fs : float
        Sample rate (Hz).
    speed_hz : array_like of shape (n_samples,)
        Rotation frequency at each sample (Hz, > 0).
    reference_critical_hz : float, optional
        First critical speed of the machine's healthy linear model (Hz): adds
        ``tr_resonance_shift`` (measured / reference - 1).

    Returns
    -------
    features : dict
        :data:`MODEL_COLUMNS` (plus ``tr_resonance_shift``) and ``tr_critical_hz``, the
        measured critical (Hz; not a model feature, it depends on the machine).

    Examples
    --------
    >>> fs, n = 2000.0, 12000
    >>> sp = np.linspace(10.0, 60.0, n)
    >>> th = 2 * np.pi * np.cumsum(sp) / fs
    >>> amp = 1.0 / np.hypot(1 - (sp / 40.0) ** 2, 0.1)            # critical at 40 Hz
    >>> f = transient_features(amp * np.cos(th), amp * np.sin(th), fs, sp)
    >>> round(f["tr_critical_hz"]), round(f["tr_af_1x"]), round(f["tr_bwd_fwd_1x_b3"], 2)
    (40, 10, -2.42)
    """
    xa, ya, fs, sp = _check_inputs(x, y, fs, speed_hz)
    out = dict.fromkeys(MODEL_COLUMNS, math.nan)
    out["tr_critical_hz"] = math.nan
    if reference_critical_hz is not None:
        out["tr_resonance_shift"] = math.nan
    spec = order_spectra(np.stack([xa, ya]), fs, speed_hz=sp, revs_per_step=2, hop_revs=1,
                         samples_per_rev=SAMPLES_PER_REV)
    if spec.speed_hz.size < 8:
        return out
    speeds = spec.speed_hz
    c = spec.spectrum                                  # (2, n_steps, n_bins)
    amp = np.sqrt(np.sum(np.abs(c) ** 2, axis=0))      # x/y combined, (n_steps, n_bins)
    a_half, a1, a2, a3 = amp[:, 1], amp[:, 2], amp[:, 4], amp[:, 6]
    r2 = _log_ratio(a2, a1)
    r3 = _log_ratio(a3, a1)
    rh = _log_ratio(a_half, a1)
    fwd = np.abs(c[0, :, 2] + 1j * c[1, :, 2])
    bwd = np.abs(c[0, :, 2] - 1j * c[1, :, 2])
    rbf = _log_ratio(bwd, fwd)
    spec4 = order_spectra(np.stack([xa, ya]), fs, speed_hz=sp, revs_per_step=4, hop_revs=1,
                          samples_per_rev=SAMPLES_PER_REV)
    amp4 = np.sqrt(np.sum(np.abs(spec4.spectrum) ** 2, axis=0))
    a1_4, a2_4 = amp4[:, 4], amp4[:, 8]
    sub4 = np.sqrt(np.sum(subsynchronous_ratio(spec4) ** 2, axis=0) / 2.0)
    rs = np.log10(np.maximum(np.where(np.isfinite(sub4), sub4, np.nan), RATIO_FLOOR))
    finite_rs = rs[np.isfinite(rs)]
    out["tr_subsync_max"] = float(finite_rs.max()) if finite_rs.size else math.nan
    finite_r3 = r3[np.isfinite(r3)]
    out["tr_3x_max"] = float(finite_r3.max()) if finite_r3.size else math.nan
    top = speeds >= np.quantile(speeds, 0.9)
    # zero-to-peak 1X velocity per channel (mm/s): the ISO-style severity of the unbalance
    vel = a1 / math.sqrt(2.0) * 2 * math.pi * speeds * 1e3
    out["tr_1x_velocity_top_mm_s"] = _median(vel, top)
    crit = run_critical(speeds, a1)
    # without a resonance in the run (e.g. a critically damped oil-film rotor, whose 1X rises
    # to a plateau) the matched 2X still reads the run's receptance, over the whole run
    stat, rel = _matched_from_phasors(_matched_phasors(xa, ya, fs, sp),
                                      None if crit is None else crit.speed_hz)
    if math.isfinite(stat):
        out["tr_2x_matched"] = math.log10(min(max(stat, RATIO_FLOOR), MATCHED_CAP))
        out["tr_2x_matched_rel"] = float(_log_ratio(rel, 1.0))
    if crit is None:
        return out
    nc = crit.speed_hz
    out["tr_critical_hz"] = nc
    out["tr_af_1x"] = crit.amplification_factor
    out["tr_1x_velocity_crit_mm_s"] = (crit.amplitude / math.sqrt(2.0) * 2 * math.pi * nc
                                       * 1e3)
    if math.isfinite(crit.lower_hz) and math.isfinite(crit.upper_hz) and nc > crit.lower_hz:
        out["tr_crit_halfpower_asym"] = (crit.upper_hz - nc) / (nc - crit.lower_hz)
    ratio = speeds / nc
    ratio4 = spec4.speed_hz / nc
    for name, lo, hi in SPEED_BINS:
        m = (ratio >= lo) & (ratio < hi)
        m4 = (ratio4 >= lo) & (ratio4 < hi)
        out[f"tr_half_x_{name}"] = _median(rh, m)
        out[f"tr_2x_{name}"] = _median(r2, m)
        out[f"tr_3x_{name}"] = _median(r3, m)
        out[f"tr_bwd_fwd_1x_{name}"] = _median(rbf, m)
        out[f"tr_subsync_{name}"] = _median(rs, m4)
    if sub4.size >= 2 and np.all(np.isfinite(sub4)):
        onset = subsynchronous_onset(spec4.speed_hz, sub4)
        out["tr_subsync_onset"] = onset / nc if math.isfinite(onset) else math.nan
    lo_h, hi_h = (1 - HALF_TOLERANCE) * nc / 2, (1 + HALF_TOLERANCE) * nc / 2
    s4 = spec4.speed_hz
    if s4.min() <= lo_h and s4.max() >= hi_h:     # 4-revolution blocks: half the noise
        s2, p2 = half_critical_2x_peak(s4, a2_4, nc, tolerance=HALF_TOLERANCE)
        order = np.argsort(s4)
        a1_at = float(np.interp(s2, s4[order], a1_4[order]))
        half = float(_log_ratio(p2, a1_at))
        out["tr_2x_half_crit"] = half
        away = (np.abs(ratio - 0.5) > 0.5 * HALF_TOLERANCE * 2) & (np.abs(ratio - 1.0) > 0.15)
        base = _median(r2, away)
        out["tr_2x_half_vs_away"] = half - base if math.isfinite(base) else math.nan
        out["tr_2x_peak_rel"] = float(_log_ratio(p2, crit.amplitude))
    if reference_critical_hz is not None:
        out["tr_resonance_shift"] = float(resonance_shift(nc, float(reference_critical_hz)))
    return out


def transient_feature_table(signals, fs: float, speed_hz, *,
                            reference_critical_hz=None,
                            progress: Callable[[int, int], None] | None = None
                            ) -> pd.DataFrame:
    """:func:`transient_features` of a batch of records.

    Parameters
    ----------
    signals : array_like of shape (n_records, 2, n_samples)
        x and y of one probe plane per record.
    fs : float
        Sample rate (Hz).
    speed_hz : array_like of shape (n_records, n_samples)
        Rotation frequency at each sample (Hz).
    reference_critical_hz : array_like of shape (n_records,), optional
        Linear first critical of each record's machine (Hz): adds ``tr_resonance_shift``.
    progress : callable, optional
        ``progress(done, total)`` after each record.

    Returns
    -------
    table : pandas.DataFrame
        One row per record, in input order.
    """
    sig = np.asarray(signals, dtype=np.float64)
    sp = np.asarray(speed_hz, dtype=np.float64)
    if sig.ndim != 3 or sig.shape[1] != 2:
        raise ValueError(f"signals must have shape (n_records, 2, n_samples), got {sig.shape}")
    if sp.shape != (sig.shape[0], sig.shape[2]):
        raise ValueError(f"speed_hz must have shape {(sig.shape[0], sig.shape[2])}, got "
                         f"{sp.shape}")
    ref = None
    if reference_critical_hz is not None:
        ref = np.broadcast_to(np.asarray(reference_critical_hz, dtype=float), (sig.shape[0],))
    rows = []
    for k in range(sig.shape[0]):
        rows.append(transient_features(sig[k, 0], sig[k, 1], fs, sp[k],
                                       reference_critical_hz=None if ref is None
                                       else float(ref[k])))
        if progress is not None:
            progress(k + 1, sig.shape[0])
    return pd.DataFrame(rows)


def dataset_transient_features(dataset, *, probe: str = "disk", snr_db=None,
                               ids=None) -> pd.DataFrame:
    """Transient feature table of the good records of a transient dataset.

    Parameters
    ----------
    dataset : Dataset or path
        A transient dataset (``generate`` with a ``[transient]`` section).
    probe : str
        Probe plane (``disk`` or ``journal``).
    snr_db : float or array_like of shape (n_ids,), optional
        Measurement noise first (reproducible per record, as ``Dataset.signals``).
    ids : array_like of int, optional
        Records (default: every good record).

    Returns
    -------
    table : pandas.DataFrame
        ``record_id``, the features and ``tr_resonance_shift`` against each record's
        linear first critical (``first_critical_rad_s`` of the metadata).
    """
    from ..simulate.dataset import Dataset, load_dataset
    from .dataset import probe_channels

    ds = dataset if isinstance(dataset, Dataset) else load_dataset(dataset)
    if not ds.transient:
        raise ValueError(f"{ds.path} is not a transient dataset (make it with a [transient] "
                         "section in the generation config)")
    chans = probe_channels(ds, probe)
    todo = ds.good if ids is None else np.asarray(ids, dtype=int)
    frames = []
    snrs = None if snr_db is None else np.broadcast_to(np.asarray(snr_db, dtype=float),
                                                       todo.shape)
    for k in range(0, todo.size, 64):
        chunk = todo[k: k + 64]
        sig = ds.signals(chunk, channels=list(chans),
                         snr_db=None if snrs is None else snrs[k: k + 64])
        ref = ds.metadata.iloc[chunk]["first_critical_rad_s"].to_numpy() / (2 * math.pi)
        tab = transient_feature_table(sig, ds.fs, ds.speed_hz(chunk), reference_critical_hz=ref)
        tab.insert(0, "record_id", chunk)
        frames.append(tab)
    if not frames:
        return pd.DataFrame(columns=["record_id", *MODEL_COLUMNS])
    return pd.concat(frames, ignore_index=True)


__all__ = ["MATCHED_CAP", "MATCHED_RATIO", "MATCHED_REVS", "MODEL_COLUMNS", "SPEED_BINS",
           "dataset_transient_features", "matched_2x_statistic", "run_critical",
           "transient_feature_table", "transient_features"]
