"""Argument checks shared by the public functions of the simulation stage."""

from __future__ import annotations

import numpy as np


def as_float_array(name: str, value: object, *, finite: bool = True) -> np.ndarray:
    """Return ``value`` as a float64 array, raising ``ValueError`` naming ``name`` if it is not
    numeric or (with ``finite``) holds NaN or infinity."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or infinity)")
    return arr


def check_range(name: str, value: object, low: float | None = None, high: float | None = None,
                *, low_open: bool = False, high_open: bool = False) -> np.ndarray:
    """Raise ``ValueError`` unless every element of ``value`` lies in the interval.

    The message names the parameter, the offending value and the allowed interval.
    """
    arr = as_float_array(name, value)
    bad = np.zeros(arr.shape, dtype=bool)
    if low is not None:
        bad |= (arr <= low) if low_open else (arr < low)
    if high is not None:
        bad |= (arr >= high) if high_open else (arr > high)
    if np.any(bad):
        lo = "(-inf" if low is None else ("(" if low_open else "[") + f"{low:g}"
        hi = "inf)" if high is None else f"{high:g}" + (")" if high_open else "]")
        offending = arr[bad].ravel()[0]
        raise ValueError(f"{name}={offending:g} is outside the allowed range {lo}, {hi}")
    return arr
