"""Orbit metrics of an x/y probe pair: 1X ellipse, size, loops, flattening, asymmetry,
once-per-revolution dispersion."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ._checks import as_signal, check_fs, check_speed
from .spectrum import order_lines


def ellipse_from_phasors(x_phasor, y_phasor) -> dict[str, np.ndarray]:
    """Ellipse traced by ``x = Re(X e^{i theta})``, ``y = Re(Y e^{i theta})``.

    Returns
    -------
    dict of ndarray
        ``major``, ``minor`` (semi-axes, unit of the phasors), ``ellipticity`` (minor/major:
        1 circle, 0 line), ``orientation`` (rad, of the major axis from +X, in (-pi/2, pi/2]),
        ``precession`` (+1 forward, -1 backward, 0 a line).

    Examples
    --------
    >>> e = ellipse_from_phasors(np.array([2.0]), np.array([-1j]))   # x = 2 cos, y = sin
    >>> float(e["major"][0]), float(e["minor"][0]), float(e["precession"][0])
    (2.0, 1.0, 1.0)
    """
    xp = np.asarray(x_phasor, dtype=complex)
    yp = np.asarray(y_phasor, dtype=complex)
    fwd = (xp + 1j * yp) / 2.0
    bwd = np.conj(xp - 1j * yp) / 2.0
    fw, bw = np.abs(fwd), np.abs(bwd)
    major = fw + bw
    minor = np.abs(fw - bw)
    ellipticity = np.where(major > 0, minor / np.where(major > 0, major, 1.0), 0.0)
    orientation = 0.5 * (np.angle(fwd) + np.angle(bwd))
    orientation = (orientation + np.pi / 2) % np.pi - np.pi / 2
    precession = np.sign(fw - bw)
    return {"major": major, "minor": minor, "ellipticity": ellipticity,
            "orientation": orientation, "precession": precession}


@njit(cache=True, nogil=True)
def _turning_number(px, py):
    """Net number of turns of the tangent of the closed polygon ``(px, py)``."""
    n = px.size
    total = 0.0
    for i in range(n):
        ax, ay = px[(i + 1) % n] - px[i], py[(i + 1) % n] - py[i]
        bx, by = px[(i + 2) % n] - px[(i + 1) % n], py[(i + 2) % n] - py[(i + 1) % n]
        total += np.arctan2(ax * by - ay * bx, ax * bx + ay * by)
    return int(np.round(total / (2 * np.pi)))


@njit(cache=True, nogil=True)
def _count_crossings(px, py):
    """Self-intersections of the closed polygon ``(px, py)`` (non-adjacent edges)."""
    n = px.size
    count = 0
    for i in range(n):
        ax, ay = px[i], py[i]
        bx, by = px[(i + 1) % n], py[(i + 1) % n]
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            cx, cy = px[j], py[j]
            dx, dy = px[(j + 1) % n], py[(j + 1) % n]
            d1 = (dx - cx) * (ay - cy) - (dy - cy) * (ax - cx)
            d2 = (dx - cx) * (by - cy) - (dy - cy) * (bx - cx)
            d3 = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
            d4 = (bx - ax) * (dy - ay) - (by - ay) * (dx - ax)
            if d1 * d2 < 0 and d3 * d4 < 0:
                count += 1
    return count


@njit(cache=True, nogil=True, parallel=True, error_model="numpy")
def _orbit_shape(x, y, major, minor, orientation, speed, fs, out):
    """Per row: ptp x, ptp y, max radius, area per rev, flattening, up/down asymmetry,
    Poincare dispersion, Poincare period-2 distance (unnormalised)."""
    n_rows, n = x.shape
    for r in prange(n_rows):
        # orbit centre: mean over a whole number of revolutions (a partial one biases it)
        n_mean = int(np.floor(n * speed[r] / fs)) * fs / speed[r]
        n_mean = max(min(int(round(n_mean)), n), 1)
        mx = 0.0
        my = 0.0
        for i in range(n_mean):
            mx += x[r, i]
            my += y[r, i]
        mx /= n_mean
        my /= n_mean
        xhi, xlo, yhi, ylo, rmax, area = -np.inf, np.inf, -np.inf, np.inf, 0.0, 0.0
        reach = np.zeros(36)
        seen = np.zeros(36, dtype=np.bool_)
        a, b, alpha = major[r], minor[r], orientation[r]
        ca, sa = np.cos(alpha), np.sin(alpha)
        ab = a * b
        px, py = x[r, 0] - mx, y[r, 0] - my
        for i in range(n):
            dx = x[r, i] - mx
            dy = y[r, i] - my
            xhi = max(xhi, dx)
            xlo = min(xlo, dx)
            yhi = max(yhi, dy)
            ylo = min(ylo, dy)
            rad2 = dx * dx + dy * dy
            rmax = max(rmax, rad2)
            if i > 0:
                area += px * dy - dx * py
            px, py = dx, dy
            # reach relative to the 1X ellipse in this direction, without trigonometry:
            # r / r_ellipse = sqrt((b u)^2 + (a v)^2) / (a b) in the ellipse's own axes (u, v)
            u = dx * ca + dy * sa
            v = -dx * sa + dy * ca
            if i % 4 == 0:                     # every 4th sample is plenty per sector
                ratio = np.sqrt(b * b * u * u + a * a * v * v) / ab if ab > 0 else 0.0
                k = int((np.arctan2(dy, dx) + np.pi) / (2 * np.pi) * 36) % 36
                reach[k] = max(reach[k], ratio)
                seen[k] = True
        low = np.inf
        for k in range(36):
            if seen[k]:
                low = min(low, reach[k])
        revs = speed[r] * n / fs
        out[r, 0] = xhi - xlo
        out[r, 1] = yhi - ylo
        out[r, 2] = np.sqrt(rmax)
        out[r, 3] = 0.5 * area / revs
        out[r, 4] = min(max(1.0 - low, 0.0), 1.0)
        out[r, 5] = yhi / (-ylo) if ylo < 0 else 1.0
        # once-per-revolution samples
        n_rev = int(np.floor((n - 1) / fs * speed[r])) + 1
        sx = np.empty(n_rev)
        sy = np.empty(n_rev)
        for k in range(n_rev):
            # cubic Lagrange interpolation through samples i0-1 .. i0+2 (error O(h^4))
            pos = k / speed[r] * fs
            i0 = min(max(int(pos), 1), n - 3)
            f = pos - i0
            w0 = -f * (f - 1.0) * (f - 2.0) / 6.0
            w1 = (f + 1.0) * (f - 1.0) * (f - 2.0) / 2.0
            w2 = -(f + 1.0) * f * (f - 2.0) / 2.0
            w3 = (f + 1.0) * f * (f - 1.0) / 6.0
            sx[k] = (w0 * x[r, i0 - 1] + w1 * x[r, i0] + w2 * x[r, i0 + 1]
                     + w3 * x[r, i0 + 2] - mx)
            sy[k] = (w0 * y[r, i0 - 1] + w1 * y[r, i0] + w2 * y[r, i0 + 1]
                     + w3 * y[r, i0 + 2] - my)
        cx = sx.mean()
        cy = sy.mean()
        acc = 0.0
        for k in range(n_rev):
            acc += (sx[k] - cx) ** 2 + (sy[k] - cy) ** 2
        out[r, 6] = np.sqrt(acc / n_rev)
        m = (n_rev // 2) * 2
        if m >= 4:
            ex = 0.0
            ey = 0.0
            ox = 0.0
            oy = 0.0
            for k in range(0, m, 2):
                ex += sx[k]
                ey += sy[k]
                ox += sx[k + 1]
                oy += sy[k + 1]
            out[r, 7] = np.hypot(ex - ox, ey - oy) / (m // 2)
        else:
            out[r, 7] = np.nan


@njit(cache=True, nogil=True, parallel=True)
def _loops_batch(px, py):
    out = np.empty(px.shape[0], dtype=np.int64)
    for i in prange(px.shape[0]):
        # a degenerate (line-like) path through the centre reverses on itself: its tangent
        # "turns" without any loop; it sweeps no area (sum of |cross products| about 0)
        area = 0.0
        extent = 0.0
        n = px.shape[1]
        for k in range(n):
            area += abs(px[i, k] * py[i, (k + 1) % n] - px[i, (k + 1) % n] * py[i, k])
            extent = max(extent, abs(px[i, k]), abs(py[i, k]))
        if abs(area) <= 1e-9 * extent * extent:
            out[i] = 0
            continue
        out[i] = max(_count_crossings(px[i], py[i]), abs(_turning_number(px[i], py[i])) - 1)
    return out


def inner_loops(x_phasors, y_phasors, orders, *, points: int = 128) -> np.ndarray:
    """Number of inner loops of the filtered orbit over one revolution, rebuilt from the line
    phasors of integer ``orders`` (e.g. 1X..4X): the larger of its self-crossings and its
    tangent's turning number minus one (a dominant forward 2X draws two nested loops that need
    not cross, but the tangent turns twice).

    Examples
    --------
    >>> inner_loops(np.array([[1.0, 0]]), np.array([[0, -0.5j]]), [1, 2])  # cos t, sin(2t)/2: 8
    array([1])
    """
    orders = np.asarray(orders, dtype=float)
    if np.any(orders != np.round(orders)) or np.any(orders < 1):
        raise ValueError("inner loops need integer orders >= 1 (one revolution)")
    xp = np.atleast_2d(np.asarray(x_phasors, dtype=complex))
    yp = np.atleast_2d(np.asarray(y_phasors, dtype=complex))
    theta = 2 * np.pi * np.arange(points) / points
    basis = np.exp(1j * orders[:, None] * theta[None, :])           # (K, P)
    px = np.real(xp @ basis)
    py = np.real(yp @ basis)
    return _loops_batch(np.ascontiguousarray(px), np.ascontiguousarray(py))


def filtered_orbit(x, y, fs: float, speed_hz: float, orders=(1.0,), *, axis: int = -1
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The orbit filtered to chosen orders (e.g. 1X, or 1X..4X): the measured lines
    re-synthesised at the sample times, about the orbit centre.

    Parameters
    ----------
    x, y : array_like, shape (..., n_samples)
    fs : float
        Sample rate (Hz).
    speed_hz : float or array_like
        Rotation frequency (Hz).
    orders : sequence of float
        Orders kept.

    Returns
    -------
    xf, yf : ndarray, same shape as ``x``

    Examples
    --------
    >>> t = np.arange(10_000) / 10_000.0
    >>> th = 2 * np.pi * 20.3 * t
    >>> xf, yf = filtered_orbit(np.cos(th) + 0.3 * np.cos(3 * th) + 7.0, np.sin(th), 1e4, 20.3)
    >>> bool(np.max(np.abs(xf - np.cos(th))) < 1e-6)     # 3X and the offset are gone
    True
    """
    fs = check_fs(fs)
    xm = as_signal(x, "x", axis=axis)
    ym = as_signal(y, "y", axis=axis)
    if xm.shape != ym.shape:
        raise ValueError(f"x and y must have the same shape, got {xm.shape} and {ym.shape}")
    speed = check_speed(speed_hz, xm.shape[:-1])
    orders = np.asarray(orders, dtype=float)
    t = np.arange(xm.shape[-1]) / fs
    out = []
    for sig in (xm, ym):
        amp, ph = order_lines(sig, fs, speed, orders)
        arg = 2 * np.pi * speed[..., None, None] * orders[:, None] * t[None, :]
        out.append(np.moveaxis(np.sum(amp[..., None] * np.cos(arg + ph[..., None]), axis=-2),
                               -1, axis))
    return out[0], out[1]


def orbit_metrics(x, y, fs: float, speed_hz, *, axis: int = -1, n_harmonics: int = 4,
                  phasors: tuple[np.ndarray, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """Orbit metrics of x/y displacement pairs.

    Parameters
    ----------
    x, y : array_like, shape (..., n_samples)
        Horizontal and vertical displacements (same unit), any DC offset.
    fs : float
        Sample rate (Hz).
    speed_hz : float or array_like
        Rotation frequency (Hz).
    n_harmonics : int
        Orders 1X..nX used for the filtered orbit (inner loops).
    phasors : (X, Y), optional
        Complex phasors of orders ``1..n_harmonics`` of x and y, if already measured.

    Returns
    -------
    dict of ndarray, each of shape ``x.shape[:-1]``
        1X ellipse (:func:`ellipse_from_phasors`: ``major``, ``minor``, ``ellipticity``,
        ``orientation``, ``precession``), ``ptp_x``, ``ptp_y``, ``max_radius`` (from the orbit
        centre), ``area`` (signed mean area swept per revolution: positive forward),
        ``inner_loops``, ``flattening`` (1 - smallest ratio, over 36 directions, of the orbit's
        reach to the 1X ellipse's: 0 for an ellipse, larger when the boundary is clipped),
        ``vh_ratio`` (``ptp_y / ptp_x``), ``updown_asymmetry`` (``(max y - mean) /
        (mean - min y)``), ``poincare_dispersion`` (RMS spread of once-per-revolution samples /
        orbit size) and ``poincare_p2`` (distance between even and odd revolution samples /
        orbit size: period doubling).

    Examples
    --------
    >>> t = np.arange(10_000) / 10_000.0
    >>> fr = 37.3
    >>> m = orbit_metrics(np.cos(2 * np.pi * fr * t), np.sin(2 * np.pi * fr * t), 10_000.0, fr)
    >>> round(float(m["ellipticity"]), 6), float(m["precession"]), int(m["inner_loops"])
    (1.0, 1.0, 0)
    """
    fs = check_fs(fs)
    xm = as_signal(x, "x", axis=axis)
    ym = as_signal(y, "y", axis=axis)
    if xm.shape != ym.shape:
        raise ValueError(f"x and y must have the same shape, got {xm.shape} and {ym.shape}")
    batch = xm.shape[:-1]
    speed = check_speed(speed_hz, batch)
    orders = np.arange(1, n_harmonics + 1, dtype=float)
    if phasors is None:
        ax, px = order_lines(xm, fs, speed, orders)
        ay, py = order_lines(ym, fs, speed, orders)
        xph, yph = ax * np.exp(1j * px), ay * np.exp(1j * py)
    else:
        xph, yph = (np.asarray(p, dtype=complex) for p in phasors)
        if xph.shape != batch + (orders.size,) or yph.shape != xph.shape:
            raise ValueError(f"phasors must have shape {batch + (orders.size,)} each")
    return orbit_shape_metrics(xm, ym, fs, speed, xph, yph)


def orbit_shape_metrics(xm: np.ndarray, ym: np.ndarray, fs: float, speed: np.ndarray,
                        xph: np.ndarray, yph: np.ndarray) -> dict[str, np.ndarray]:
    """The body of :func:`orbit_metrics` for validated input: ``xm, ym`` float64 of shape
    (..., n), ``speed`` of the batch shape, ``xph, yph`` the phasors of orders 1..K."""
    batch, n = xm.shape[:-1], xm.shape[-1]
    orders = np.arange(1, xph.shape[-1] + 1, dtype=float)
    out = ellipse_from_phasors(xph[..., 0], yph[..., 0])
    flat_x = np.ascontiguousarray(xm.reshape(-1, n))
    flat_y = np.ascontiguousarray(ym.reshape(-1, n))
    res = np.empty((flat_x.shape[0], 8))
    _orbit_shape(flat_x, flat_y, out["major"].reshape(-1), out["minor"].reshape(-1),
                 out["orientation"].reshape(-1), np.ascontiguousarray(speed.reshape(-1)),
                 fs, res)
    res = res.reshape(*batch, 8)
    out["ptp_x"], out["ptp_y"], out["max_radius"] = res[..., 0], res[..., 1], res[..., 2]
    out["area"] = res[..., 3]
    out["inner_loops"] = inner_loops(xph.reshape(-1, orders.size), yph.reshape(-1, orders.size),
                                     orders).reshape(batch)
    out["flattening"] = np.where(out["ellipticity"] > 1e-9, res[..., 4], np.nan)  # no ellipse
    out["vh_ratio"] = np.where(out["ptp_x"] > 0, out["ptp_y"] / np.where(
        out["ptp_x"] > 0, out["ptp_x"], 1.0), np.nan)
    out["updown_asymmetry"] = res[..., 5]
    size = np.maximum(out["ptp_x"] + out["ptp_y"], 1e-300)
    out["poincare_dispersion"] = res[..., 6] / size
    out["poincare_p2"] = res[..., 7] / size
    return out
