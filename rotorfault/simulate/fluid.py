"""Added mass and damping of a rotor section in a confined viscous fluid (physics.md 6).

A cylinder of radius ``R1`` vibrating at ``Omega`` inside a rigid concentric cylinder ``R2``
filled with fluid of density ``rho`` and kinematic viscosity ``nu`` feels, per unit length,
``F = -rho pi R1^2 H(Omega) xddot`` with the complex hydrodynamic function ``H``
(``C_m = Re H``, ``C_d = -Im H``).  ``H`` is the exact linearised Navier-Stokes (unsteady
Stokes) solution, solved as a 4x4 system in exponentially scaled Bessel functions so that it
neither overflows nor underflows at the large Stokes numbers of water and oil.

References
----------
S. S. Chen, M. W. Wambsganss, J. A. Jendrzejczyk (1976), "Added mass and damping of a vibrating
rod in confined viscous fluids", J. Appl. Mech. 43(2), 325-329.
M. P. Paidoussis (1998), "Fluid-Structure Interactions: Slender Structures and Axial Flow",
vol. 1, Academic Press, Eqs. 2.150-2.154.
A. Muszynska (1986), "Whirl and whip - rotor/bearing stability problems", J. Sound Vib. 110(3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ive, kve

from ._jit import jit
from ._validation import check_range


@dataclass(frozen=True)
class Fluid:
    """A Newtonian liquid: density (kg/m^3) and kinematic viscosity (m^2/s)."""

    name: str
    density: float
    kinematic_viscosity: float


#: Built-in liquids (physics.md 6.4): water at 20 C, ISO VG32 oil at 40 C, glycerol at 20 C.
FLUIDS: dict[str, Fluid] = {
    "water": Fluid("water", 998.2, 1.004e-6),
    "oil": Fluid("oil", 857.0, 32e-6),
    "glycerol": Fluid("glycerol", 1261.0, 1120e-6),
}


def get_fluid(name: str) -> Fluid:
    """Return the built-in :class:`Fluid` called ``name``; ValueError lists the valid names.

    Examples
    --------
    >>> get_fluid("oil").kinematic_viscosity
    3.2e-05
    """
    try:
        return FLUIDS[name]
    except KeyError:
        raise ValueError(f"unknown fluid {name!r}; valid: {', '.join(sorted(FLUIDS))}") from None


def hydrodynamic_function(inner_radius: float, outer_radius: float, omega: float,
                          kinematic_viscosity: float) -> complex:
    """Complex hydrodynamic function ``H`` of a cylinder in a concentric annulus.

    Parameters
    ----------
    inner_radius : float
        Radius ``R1`` of the vibrating cylinder (m).
    outer_radius : float
        Radius ``R2 > R1`` of the fixed container (m).
    omega : float
        Vibration frequency ``Omega`` (rad/s), > 0.
    kinematic_viscosity : float
        ``nu`` (m^2/s), > 0.

    Returns
    -------
    H : complex
        ``C_m = H.real`` (added-mass coefficient), ``C_d = -H.imag`` (damping coefficient);
        convention ``exp(+i Omega t)``.

    Examples
    --------
    >>> h = hydrodynamic_function(0.025, 0.05, 2 * np.pi * 50, 1.004e-6)
    >>> round(h.real, 5), round(-h.imag, 6)
    (1.67946, 0.012863)
    """
    r1 = float(check_range("inner_radius", inner_radius, 0.0, low_open=True))
    r2 = float(check_range("outer_radius", outer_radius, r1, low_open=True))
    om = float(check_range("omega", omega, 0.0, low_open=True))
    nu = float(check_range("kinematic_viscosity", kinematic_viscosity, 0.0, low_open=True))
    k = np.sqrt(1j * om / nu)

    def basis(r):
        z = k * r
        s_i, s_k = np.exp(k.real * (r - r2)), np.exp(-k * (r - r1))
        i0, i1 = ive(0, z) * s_i, ive(1, z) * s_i
        k0, k1 = kve(0, z) * s_k, kve(1, z) * s_k
        value = np.array([r, 1.0 / r, i1, k1], dtype=complex)
        slope = np.array([1.0, -1.0 / r**2, k * (i0 - i1 / z), k * (-k0 - k1 / z)], dtype=complex)
        return value, slope

    v1, d1 = basis(r1)
    v2, d2 = basis(r2)
    a1, a2, a3, a4 = np.linalg.solve(np.array([v1, d1, v2, d2]),
                                     np.array([r1, 1.0, 0.0, 0.0], dtype=complex))
    g, dg = a3 * v1[2] + a4 * v1[3], a3 * d1[2] + a4 * d1[3]
    phi2 = 2.0 * a2 / r1**3 + k**2 * g - dg / r1 + g / r1**2
    force = np.pi * r1 * (1j * om * (a1 * r1 - a2 / r1) + nu * phi2)  # per unit length, density
    h = complex(-force / (np.pi * r1**2 * 1j * om))
    if not np.isfinite(h):
        # beyond Re ~ 1e17 the scaled solve loses all digits; the boundary-layer asymptote
        # (physics.md 6.2) is then exact to far better than float precision
        gam = r1 / r2
        kappa = 2.0 * np.sqrt(2.0) * (1.0 + gam**3) / (1.0 - gam**2) ** 2
        h = (1.0 + gam**2) / (1.0 - gam**2) + (1.0 - 1j) * kappa / np.sqrt(om * r1**2 / nu)
    return h


def added_mass_damping(density: float, kinematic_viscosity: float, inner_radius: float,
                       outer_radius: float, immersed_length: float,
                       omega: float) -> tuple[float, float]:
    """Added mass ``M_a = C_m rho pi R1^2 L_f`` (kg) and damping ``c_f = C_d Omega rho pi R1^2
    L_f`` (N s/m) of the immersed section at the vibration frequency ``omega`` (physics.md 6.3).

    Examples
    --------
    >>> ma, cf = added_mass_damping(998.2, 1.004e-6, 0.025, 0.05, 0.2, 2 * np.pi * 50)
    >>> round(ma, 4), round(cf, 3)
    (0.6583, 1.584)
    """
    rho = float(check_range("density", density, 0.0, low_open=True))
    length = float(check_range("immersed_length", immersed_length, 0.0, low_open=True))
    h = hydrodynamic_function(inner_radius, outer_radius, omega, kinematic_viscosity)
    displaced = rho * np.pi * float(inner_radius) ** 2 * length
    return h.real * displaced, -h.imag * float(omega) * displaced


@jit
def fluid_force(x2, y2, vx2, vy2, omega, added_mass, damping, swirl):
    """Fluid force on the disk without the ``-M_a qddot`` term (moved to the mass), N.

    With the fluid turning at ``swirl * omega`` (Muszynska 1986), physics.md 6.3:
    ``F_X = -M_a (2 l w ydot - l^2 w^2 x) - c_f (xdot + l w y)`` and
    ``F_Y = -M_a (-2 l w xdot - l^2 w^2 y) - c_f (ydot - l w x)``, ``l w = swirl * omega``.
    """
    lw = swirl * omega
    fx = -added_mass * (2.0 * lw * vy2 - lw * lw * x2) - damping * (vx2 + lw * y2)
    fy = -added_mass * (-2.0 * lw * vx2 - lw * lw * y2) - damping * (vy2 - lw * x2)
    return fx, fy
