"""Resonance features of a run-up or coast-down, read from its order-tracked lines.

From the 1X and 2X Bode amplitudes and the order spectra of
:mod:`rotorfault.features.order_tracking`:

- critical speeds from the 1X peaks with the API 684 amplification factor by the half-power
  method, ``AF = N_c / (N_2 - N_1)``: :func:`critical_speeds`;
- the 2X peak near half the critical (the cracked-shaft signature): :func:`half_critical_2x_peak`;
- where sub-synchronous motion starts: :func:`subsynchronous_ratio`, :func:`subsynchronous_onset`;
- the shift of a resonance from a reference (healthy linear) critical: :func:`resonance_shift`.

Speeds are rotation frequencies in Hz and amplitudes in the unit of the signals (the
conventions of :mod:`rotorfault.features.order_tracking`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import find_peaks

from ._checks import check_count, check_positive
from .order_tracking import OrderSpectra

#: Half-power level of a resonance peak, as a share of the peak amplitude.
HALF_POWER = 1.0 / np.sqrt(2.0)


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
        Speed of each step (Hz), e.g. :attr:`~rotorfault.features.BodeTable.speed_hz`.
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
    p = check_positive(prominence, "prominence")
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
    crit = check_positive(critical_hz, "critical_hz")
    tol = check_positive(tolerance, "tolerance")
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
        From :func:`~rotorfault.features.order_spectra` (``revs_per_step`` of 4 or more
        resolves 0.45X from 0.5X).
    band : (float, float)
        Orders ``[lo, hi)``, ``0 < lo < hi <= 1``.

    Returns
    -------
    ndarray of shape (..., n_steps)
        The ratio (inf where 1X is zero and the band is not).

    Examples
    --------
    >>> from rotorfault.features import order_spectra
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
    thr = check_positive(threshold, "threshold")
    run = check_count(persist, "persist")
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


__all__ = [
    "CriticalSpeed", "critical_speeds", "half_critical_2x_peak", "resonance_shift",
    "subsynchronous_onset", "subsynchronous_ratio",
]
