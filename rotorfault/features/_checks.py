"""Argument checks shared by the feature functions (one clear ``ValueError`` each)."""

from __future__ import annotations

import numpy as np


def as_signal(x, name: str = "x", *, axis: int = -1, min_samples: int = 16) -> np.ndarray:
    """Float64 copy-free view of ``x`` with time moved to the last axis.

    Raises ``ValueError`` for non-numeric input, NaN or infinity, or fewer than
    ``min_samples`` samples.
    """
    if np.iscomplexobj(x):
        raise ValueError(f"{name} must be real (got complex values); pass x and y separately")
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a numeric array") from exc
    if arr.ndim == 0:
        raise ValueError(f"{name} must be an array of samples, got a scalar")
    arr = np.moveaxis(arr, axis, -1)
    if arr.shape[-1] < min_samples:
        raise ValueError(f"{name} has {arr.shape[-1]} samples along axis {axis}; "
                         f"need at least {min_samples}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinity")
    return arr


def check_fs(fs) -> float:
    """The sample rate as a positive float (Hz)."""
    if (isinstance(fs, bool | str) or not np.isscalar(fs) or not np.isreal(fs)
            or not np.isfinite(fs) or fs <= 0):
        raise ValueError(f"fs={fs!r} must be a positive number of Hz")
    return float(fs)


def check_count(value, name: str, minimum: int = 1) -> int:
    """An integer argument of at least ``minimum`` (a bool is refused)."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise ValueError(f"{name}={value!r} must be an integer >= {minimum}")
    return int(value)


def check_positive(value, name: str) -> float:
    """A positive, finite number argument as a float."""
    if isinstance(value, bool | str) or not np.isscalar(value) or not np.isreal(value):
        raise ValueError(f"{name}={value!r} must be a positive number")
    value = float(value)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name}={value!r} must be a positive number")
    return value


def check_speed(speed_hz, batch_shape: tuple[int, ...]) -> np.ndarray:
    """Rotation frequencies broadcast to ``batch_shape`` (Hz, > 0)."""
    try:
        sp = np.asarray(speed_hz, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"speed_hz must be numeric, got {speed_hz!r}") from exc
    if not np.all(np.isfinite(sp)) or np.any(sp <= 0):
        raise ValueError(f"speed_hz must be positive and finite, got {speed_hz!r}")
    try:
        return np.broadcast_to(sp, batch_shape)
    except ValueError:
        raise ValueError(f"speed_hz of shape {sp.shape} does not match the "
                         f"{batch_shape} signals") from None


def check_orders(orders) -> np.ndarray:
    """Distinct positive orders as a 1-D float array."""
    arr = np.asarray(orders, dtype=np.float64).ravel()
    if arr.size == 0 or not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(f"orders must be positive numbers, got {orders!r}")
    if np.unique(arr).size != arr.size:
        raise ValueError(f"orders must be distinct, got {orders!r}")
    return arr


#: Bins kept between the highest line and the Nyquist frequency (the fit uses 2 on each side).
NYQUIST_MARGIN_BINS = 3


def check_resolvable(orders: np.ndarray, speed_hz: np.ndarray, fs: float, n: int, *,
                     min_bins: float) -> None:
    """Raise unless every order lies at least :data:`NYQUIST_MARGIN_BINS` bins below the
    Nyquist frequency and the record holds enough revolutions to separate the closest two
    orders by ``min_bins`` FFT bins."""
    top = float(orders.max() * speed_hz.max())
    if top > 0.5 * fs - NYQUIST_MARGIN_BINS * fs / n:
        raise ValueError(f"fs={fs:g} Hz is too low for order {orders.max():g} at "
                         f"{speed_hz.max():g} Hz (line at {top:g} Hz); need fs > "
                         f"{2 * top + 2 * NYQUIST_MARGIN_BINS * fs / n:g}")
    revs = float(speed_hz.min() * n / fs)
    srt = np.sort(np.concatenate([[0.0], orders]))
    gap = float(np.diff(srt).min())
    need = min_bins / gap
    if revs < need * (1 - 1e-9):            # 2 / (1/3 - 1/4) is 24 to rounding
        raise ValueError(f"the record holds {revs:.1f} revolutions; orders "
                         f"{', '.join(f'{o:g}' for o in orders)} need at least {need:.0f} "
                         f"to be measured apart (lines {gap:g}X apart)")
