"""Motion type from once-per-revolution (Poincare) samples: P1, P2, ..., or quasi-periodic."""

from __future__ import annotations

import numpy as np

#: Longest period (in revolutions) tested before a motion is called quasi-periodic.
MAX_PERIOD = 8


def classify_motion(poincare: np.ndarray, orbit_scale: float, *, rtol: float = 2e-3,
                    max_period: int = MAX_PERIOD) -> tuple[str, float]:
    """Classify a steady motion from its Poincare samples.

    Parameters
    ----------
    poincare : ndarray of shape (n_rev, n_coord)
        Once-per-revolution samples (m).
    orbit_scale : float
        Size of the orbit (m), e.g. its peak-to-peak; points coincide when they differ by less
        than ``rtol * orbit_scale``.
    rtol : float
        Relative tolerance.
    max_period : int
        Longest period tested.

    Returns
    -------
    motion : str
        ``"P1"`` ... ``"P{max_period}"``, or ``"quasi-periodic"`` (no period up to
        ``max_period``; chaotic motion also lands here), or ``"unknown"`` (too few samples).
    dispersion : float
        RMS distance of the samples from their period-1 mean, divided by ``orbit_scale``.

    Examples
    --------
    >>> pts = np.array([[1.0, 0.0], [-1.0, 0.0]] * 10)
    >>> classify_motion(pts, orbit_scale=4.0)[0]
    'P2'
    """
    pts = np.asarray(poincare, dtype=float)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if orbit_scale <= 0 or not np.isfinite(orbit_scale):
        raise ValueError(f"orbit_scale must be positive and finite, got {orbit_scale}")
    if len(pts) < 4:
        return "unknown", float("nan")
    dispersion = float(np.sqrt(np.mean(np.sum((pts - pts.mean(0)) ** 2, axis=1)))) / orbit_scale
    tol = rtol * orbit_scale
    for period in range(1, max_period + 1):
        if len(pts) < 2 * period + 2:
            break
        if np.max(np.abs(pts[period:] - pts[:-period])) < tol:
            return f"P{period}", dispersion
    return "quasi-periodic", dispersion


def poincare_drift(poincare: np.ndarray, orbit_scale: float) -> float:
    """Settling check: distance between the means of the first and last thirds of the Poincare
    samples, over ``orbit_scale``.  A settled motion (periodic or quasi-periodic) gives a small
    value; a transient still decaying through the window gives a large one.

    Examples
    --------
    >>> settled = np.tile([[1.0, 0.0], [-1.0, 0.0]], (15, 1))
    >>> poincare_drift(settled, 4.0)
    0.0
    >>> decaying = np.column_stack([np.exp(-np.arange(30) / 10.0), np.zeros(30)])
    >>> round(poincare_drift(decaying, 1.0), 2)
    0.64
    """
    pts = np.asarray(poincare, dtype=float)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if orbit_scale <= 0 or not np.isfinite(orbit_scale):
        raise ValueError(f"orbit_scale must be positive and finite, got {orbit_scale}")
    n = len(pts) // 3
    if n < 2:
        return float("nan")
    # equal-length thirds whose length is a multiple of 8 revolutions when possible, so that
    # periods up to 8 average out in both
    if n >= 8:
        n -= n % 8
    return float(np.linalg.norm(pts[:n].mean(0) - pts[-n:].mean(0)) / orbit_scale)
