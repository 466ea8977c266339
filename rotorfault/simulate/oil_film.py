"""Nonlinear short-bearing oil-film force (Capone 1991), physics.md section 2.

The force on the journal is ``F = sigma * f`` with the force scale
``sigma = mu * omega * R * L**3 / (4 c**2)`` (N) and the nondimensional closed form ``f`` of
physics.md 2.3, written in the atan2 form (no angle, no division by ``u``) with the guards of 2.4.

References
----------
G. Capone (1991), "Descrizione analitica del campo di forze fluidodinamico nei cuscinetti
cilindrici lubrificati", L'Energia Elettrica 68(3).
F. W. Ocvirk (1952), "Short-bearing approximation for full journal bearings", NACA TN 2808.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ._jit import jit
from ._validation import as_float_array, check_range

#: Floor of 1 - x^2 - y^2 inside the force law: an RK4 substage cannot produce NaN.
CHI_MIN = 1e-6


@jit
def capone_force(x, y, xp, yp):
    """Nondimensional short-bearing force on the journal (scalar kernel).

    Parameters
    ----------
    x, y : float
        Journal centre relative to the bearing centre, divided by the radial clearance ``c``.
    xp, yp : float
        ``d/dtau`` of ``x`` and ``y`` with ``tau = omega t`` (i.e. ``xdot / (c omega)``).

    Returns
    -------
    fx, fy : float
        Force components divided by ``sigma``.
    """
    u = x - 2.0 * yp
    v = y + 2.0 * xp
    rv = math.hypot(u, v)
    tiny = rv < 1e-14
    rs = 1.0 if tiny else rv
    ca = 1.0 if tiny else -u / rs
    sa = 0.0 if tiny else -v / rs
    chi = max(1.0 - x * x - y * y, CHI_MIN)
    sq = math.sqrt(chi)
    w1 = y * ca - x * sa
    big_g = 2.0 / sq * (0.5 * math.pi + math.atan(w1 / sq))
    big_v = (2.0 + w1 * big_g) / chi
    w2 = x * ca + y * sa
    big_s = w2 / max(1.0 - w2 * w2, CHI_MIN)
    pre = -rv / chi
    fx = pre * (3.0 * x * big_v - sa * big_g - 2.0 * ca * big_s)
    fy = pre * (3.0 * y * big_v + ca * big_g - 2.0 * sa * big_s)
    return fx, fy


_capone_vectorized = np.vectorize(capone_force, otypes=[np.float64, np.float64])


def oil_film_force(x: ArrayLike, y: ArrayLike, xp: ArrayLike,
                   yp: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Nondimensional short-bearing oil-film force for arrays of journal states.

    Parameters
    ----------
    x, y : array_like
        Journal centre / radial clearance (broadcast together); ``x**2 + y**2 < 1``.
    xp, yp : array_like
        Nondimensional velocities ``d/dtau`` (``tau = omega t``).

    Returns
    -------
    fx, fy : ndarray
        Force on the journal divided by ``sigma`` (see :func:`force_scale`), same shape as
        the broadcast inputs.

    Examples
    --------
    >>> fx, fy = oil_film_force(0.6, 0.0, 0.0, 0.0)
    >>> round(float(fx), 6), round(float(fy), 6)
    (-3.515625, 3.681554)
    """
    x, y, xp, yp = (as_float_array(n, v) for n, v in zip("x y xp yp".split(), (x, y, xp, yp)))
    if np.any(x * x + y * y >= 1.0):
        raise ValueError("journal eccentricity sqrt(x**2 + y**2) must be below 1")
    fx, fy = _capone_vectorized(x, y, xp, yp)
    return np.asarray(fx), np.asarray(fy)


def force_scale(viscosity_pa_s: ArrayLike, omega: ArrayLike, radius: ArrayLike,
                length: ArrayLike, clearance: ArrayLike) -> np.ndarray:
    """Short-bearing force scale ``sigma = mu omega R L^3 / (4 c^2)`` in newtons.

    Parameters
    ----------
    viscosity_pa_s : float or ndarray
        Dynamic viscosity of the lubricant (Pa s).
    omega : float or ndarray
        Spin speed (rad/s).
    radius, length, clearance : float or ndarray
        Bearing radius ``R``, length ``L`` and radial clearance ``c`` (m).

    Returns
    -------
    sigma : float or ndarray
        Force scale (N); ``sigma / W`` is the short-bearing modified Sommerfeld number.

    Examples
    --------
    >>> round(float(force_scale(0.018, 700.0, 0.025, 0.012, 0.11e-3)), 3)
    11.246
    """
    for name, val in (("viscosity_pa_s", viscosity_pa_s), ("radius", radius),
                      ("length", length), ("clearance", clearance)):
        check_range(name, val, 0.0, low_open=True)
    check_range("omega", omega, 0.0)
    mu, w, r, ln, c = (np.asarray(v, dtype=float) for v in
                       (viscosity_pa_s, omega, radius, length, clearance))
    return mu * w * r * ln**3 / (4.0 * c**2)


@jit
def _ocvirk_load(eps):
    one = 1.0 - eps * eps
    return eps * math.sqrt(math.pi**2 * one + 16.0 * eps * eps) / (one * one)


@jit
def _static_eccentricity(ratio):
    lo, hi = 0.0, 1.0 - 1e-12
    for _ in range(60):  # |f|(eps) is monotonic on (0, 1)
        mid = 0.5 * (lo + hi)
        if _ocvirk_load(mid) > ratio:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


@jit
def static_position(ratio):
    """Static journal equilibrium under a vertical load (scalar kernel): ``(eps, x, y)`` with
    ``x, y = eps (sin Psi, -cos Psi)``, ``tan Psi = pi sqrt(1 - eps^2) / (4 eps)``."""
    eps = _static_eccentricity(ratio)
    psi = math.atan2(math.pi * math.sqrt(1.0 - eps * eps), 4.0 * eps)
    return eps, eps * math.sin(psi), -eps * math.cos(psi)


_static_position_vec = np.vectorize(static_position, otypes=[np.float64] * 3)
_ocvirk_load_vec = np.vectorize(_ocvirk_load, otypes=[np.float64])


def ocvirk_load(eccentricity: ArrayLike) -> np.ndarray:
    """Nondimensional static load ``|f|`` of the short bearing at eccentricity ``eps`` (Ocvirk).

    ``|f| = eps sqrt(pi^2 (1 - eps^2) + 16 eps^2) / (1 - eps^2)^2``.

    Examples
    --------
    >>> round(float(ocvirk_load(0.5)), 4)
    3.0015
    """
    eps = check_range("eccentricity", eccentricity, 0.0, 1.0, high_open=True)
    return np.asarray(_ocvirk_load_vec(eps))


def static_equilibrium(load_ratio: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Static journal position for a vertical load (along -Y), physics.md 2.5.

    Parameters
    ----------
    load_ratio : float or ndarray
        ``W / sigma``: static load per bearing over the force scale (> 0).

    Returns
    -------
    eps : ndarray
        Equilibrium eccentricity ratio (bisection of Ocvirk's load to machine precision).
    x, y : ndarray
        Journal centre divided by the clearance: ``eps (sin Psi, -cos Psi)`` with the attitude
        angle ``tan Psi = pi sqrt(1 - eps^2) / (4 eps)`` (towards +X, the direction of spin).

    Examples
    --------
    >>> eps, x, y = static_equilibrium(196.2 / 11.246)
    >>> round(float(eps), 4)
    0.7723
    """
    ratio = check_range("load_ratio", load_ratio, 0.0, low_open=True)
    eps, x, y = _static_position_vec(ratio)
    return np.asarray(eps), np.asarray(x), np.asarray(y)
