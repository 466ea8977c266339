"""Two probe planes compared: the ratio of one plane's order phasors to another's.

A shaft line at an order k, seen at two probe planes, is one deflection shape of the rotor at
the frequency k Omega: the complex ratio of the second plane's phasor to the first's is that
shape between the planes. It does not depend on the line's amplitude or phase, so not on how
large an unbalance is or where it sits, nor on the time the record starts; it depends on the
rotor's receptances at k Omega and on *where* the force at that order acts. A rub's harmonic
forces act at the stator (a disk); a breathing crack's act along the cracked element; a
lifting pedestal's at a bearing. One plane's order amplitudes cannot tell those sources apart
where they make lines of similar size; the two planes' ratio can.

Measured on the default run's data at stop 30 (``benchmarks/bench_two_planes.py``, two
classifier seeds): a feature model that reads both planes of each record with these ratios
finds the crack among the lab preset's rubbing records with an AUC of 0.80 at 10 dB and 0.91
clean, against 0.49 and 0.50 for the same columns of the disk plane alone.

The phasors are least-squares fits on the raw samples of the record's whole revolutions
(:func:`~rotorfault.features.order_phasors.steady_order_phasors`), so every sample's noise is
averaged.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ._checks import check_fs
from .order_phasors import steady_order_phasors
from .table import extract_features

#: Orders whose phasor ratios are returned by default.
PLANE_RATIO_ORDERS = (1.0, 2.0, 3.0)
#: Prefix of the second plane's columns in a two-plane feature table.
SECOND_PLANE_PREFIX = "plane2_"
#: Directions of a probe plane's two signals, in order.
DIRECTIONS = ("x", "y")
#: A reference phasor smaller than this share of the reference plane's largest phasor at
#: the requested orders (both directions) is no reference: its ratio is NaN (an exact zero,
#: as of a simulated line that is absent; a noisy record's missing line reads as noise over
#: noise, which the model learns as such).
MIN_REFERENCE_SHARE = 1e-9


def _order_tag(order: float) -> str:
    return f"{order:g}".replace(".", "p") + "x"


def plane_ratio_names(orders=PLANE_RATIO_ORDERS) -> list[str]:
    """Column names of :func:`plane_ratio_features`: per direction and order the log
    magnitude, cosine and sine of the phase of ``other / reference``."""
    return [f"plane_{d}_{_order_tag(o)}_{part}" for d in DIRECTIONS for o in orders
            for part in ("logmag", "cos", "sin")]


def two_plane_names(names) -> list[str]:
    """The columns of a two-plane table (:func:`two_plane_features`) that a one-plane column
    set ``names`` makes: those of the first plane, of the second (prefixed
    :data:`SECOND_PLANE_PREFIX`), then the ratios (:func:`plane_ratio_names`).

    >>> two_plane_names(["x_ratio_2x"])[:2]
    ['x_ratio_2x', 'plane2_x_ratio_2x']
    """
    names = list(names)
    return names + [SECOND_PLANE_PREFIX + n for n in names] + plane_ratio_names()


def _check_orders(orders) -> tuple[float, ...]:
    try:
        out = tuple(float(o) for o in orders)
    except (TypeError, ValueError):
        raise ValueError(f"orders must be a sequence of numbers, got {orders!r}") from None
    if not out or any(not math.isfinite(o) or o < 0.5 or abs(2 * o - round(2 * o)) > 1e-9
                      for o in out):
        raise ValueError(f"orders must be half orders >= 0.5 (0.5, 1, 1.5, ...), got {orders!r}")
    return out


def _as_planes(a, name: str) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    arr = arr[None] if arr.ndim == 2 else arr
    if arr.ndim != 3 or arr.shape[1] != 2 or arr.shape[2] < 8:
        raise ValueError(f"{name} must have shape (2, n_samples) or (n_records, 2, n_samples) "
                         f"(x, y of one probe plane), got {np.shape(a)}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def plane_ratio_features(reference, other, fs: float, speed_hz, *,
                         orders=PLANE_RATIO_ORDERS) -> pd.DataFrame:
    """The phasor ratio ``other / reference`` of two probe planes at each order.

    Parameters
    ----------
    reference, other : array_like of shape (2, n_samples) or (n_records, 2, n_samples)
        x and y of the two probe planes (the same unit; e.g. the disk and the journal probe),
        sampled together.
    fs : float
        Sample rate (Hz).
    speed_hz : float or array_like of shape (n_records,)
        Rotation frequency of each (steady) record (Hz, > 0).
    orders : sequence of float
        Half orders of the ratios (default :data:`PLANE_RATIO_ORDERS`); each must lie below
        the fit's Nyquist share of ``fs`` at the record's speed, else its columns are NaN.

    Returns
    -------
    features : pandas.DataFrame of shape (n_records, 6 len(orders))
        :func:`plane_ratio_names`: ``ln |r|``, ``cos arg r``, ``sin arg r`` of ``r =
        c_other / c_reference`` per direction and order, with ``c`` the least-squares phasor
        of the line (``x ~ Re(c exp(i k theta))``). NaN where the reference line is
        absent (under :data:`MIN_REFERENCE_SHARE` of the reference plane's largest line) or a
        record holds fewer than two whole revolutions.

    Examples
    --------
    >>> fs, f = 2000.0, 25.0
    >>> t = np.arange(4000) / fs
    >>> disk = np.array([np.cos(2 * np.pi * f * t), np.sin(2 * np.pi * f * t)])
    >>> journal = 0.5 * np.array([np.cos(2 * np.pi * f * t + 0.3),
    ...                           np.sin(2 * np.pi * f * t + 0.3)])
    >>> row = plane_ratio_features(disk, journal, fs, f, orders=[1]).iloc[0]
    >>> round(math.exp(row["plane_x_1x_logmag"]), 6), round(float(row["plane_y_1x_sin"]), 6)
    (0.5, 0.29552)
    """
    fs = check_fs(fs)
    ref = _as_planes(reference, "reference")
    oth = _as_planes(other, "other")
    if oth.shape != ref.shape:
        raise ValueError(f"reference and other must have the same shape, got {ref.shape} and "
                         f"{oth.shape}")
    n_rec, _, n = ref.shape
    speeds = np.broadcast_to(np.asarray(speed_hz, dtype=float), (n_rec,)) if np.ndim(
        speed_hz) == 0 else np.asarray(speed_hz, dtype=float)
    if speeds.shape != (n_rec,) or not np.all(np.isfinite(speeds)) or np.any(speeds <= 0):
        raise ValueError(f"speed_hz must be positive and finite, one value or one per record "
                         f"({n_rec})")
    wanted = _check_orders(orders)
    rows = np.full((n_rec, len(DIRECTIONS), len(wanted), 3), np.nan)
    for i in range(n_rec):
        c = steady_order_phasors(np.concatenate([ref[i], oth[i]]), fs, float(speeds[i]),
                                 wanted)                  # (4 channels, n_orders)
        if not np.isfinite(c[:2]).any():
            continue
        scale = np.nanmax(np.abs(c[:2]))
        for j in range(len(wanted)):
            for d in range(len(DIRECTIONS)):
                cr, co = c[d, j], c[2 + d, j]
                if not (np.isfinite(cr) and np.isfinite(co)) or not (
                        abs(cr) > MIN_REFERENCE_SHARE * scale) or co == 0:
                    continue
                r = co / cr
                rows[i, d, j] = (math.log(abs(r)), r.real / abs(r), r.imag / abs(r))
    return pd.DataFrame(rows.reshape(n_rec, -1), columns=plane_ratio_names(wanted))


def two_plane_features(signals, fs: float, speed, denoise=None) -> pd.DataFrame:
    """Feature table of records seen at two probe planes at once.

    Parameters
    ----------
    signals : array_like of shape (4, n_samples) or (n_records, 4, n_samples)
        x, y of the first plane, then x, y of the second (metres), sampled together.
    fs : float
        Sample rate (Hz).
    speed : float or array_like of shape (n_records,)
        Rotation frequency (Hz): one speed for both planes (a tachometer's or an estimate's).
    denoise : str or dict, optional
        Wavelet denoising of each plane before its columns, as in
        :func:`~rotorfault.features.extract_features`; the ratios are least-squares fits on
        the raw samples (they average the noise themselves).

    Returns
    -------
    features : pandas.DataFrame
        The first plane's :func:`~rotorfault.features.extract_features` columns, the second
        plane's with :data:`SECOND_PLANE_PREFIX`, then :func:`plane_ratio_features` of the
        second plane to the first.
    """
    arr = np.asarray(signals, dtype=np.float64)
    arr = arr[None] if arr.ndim == 2 else arr
    if arr.ndim != 3 or arr.shape[1] != 4:
        raise ValueError(f"signals must have shape (4, n_samples) or (n_records, 4, n_samples) "
                         f"(x, y of two probe planes), got {np.shape(signals)}")
    if speed is None:
        raise ValueError("speed is needed: one rotation frequency for both planes")
    first = extract_features(arr[:, :2], fs, speed=speed, denoise=denoise)
    second = extract_features(arr[:, 2:], fs, speed=speed, denoise=denoise)
    ratios = plane_ratio_features(arr[:, :2], arr[:, 2:], fs, speed)
    return pd.concat([first, second.add_prefix(SECOND_PLANE_PREFIX), ratios], axis=1)


__all__ = ["PLANE_RATIO_ORDERS", "SECOND_PLANE_PREFIX", "plane_ratio_features",
           "plane_ratio_names", "two_plane_features", "two_plane_names"]
