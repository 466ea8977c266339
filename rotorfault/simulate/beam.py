"""Timoshenko shaft element: mass, stiffness and gyroscopic matrices (one plane, 4x4).

The rotor's finite-element model bends in two planes, ``x-z`` and ``y-z``.  In each plane a
node carries a displacement ``w`` and a cross-section rotation ``b`` that equals the slope
``dw/dz`` when shear is neglected; element degrees of freedom are ordered ``(w1, b1, w2, b2)``.
With this choice both planes use the same matrices, and the gyroscopic coupling between them is
skew: for a spin ``Omega`` about ``+z`` (from ``+x`` towards ``+y``) the ``x``-plane rotation
rows receive ``+Omega R`` times the ``y``-plane rotation velocities and the ``y``-plane rows
``-Omega R`` times the ``x``-plane ones, with ``R = 2 M_rot`` (the polar inertia of a circular
section is twice its diametral inertia).  Forward whirl is stiffened, backward whirl softened.

The shear parameter is ``phi = 12 E I / (kappa G A L^2)``; ``phi = 0`` gives the
Euler-Bernoulli element.

References
----------
H. D. Nelson (1980), "A finite rotating shaft element using Timoshenko beam theory",
J. Mech. Des. 102, 793-803.
M. I. Friswell, J. E. T. Penny, S. D. Garvey, A. W. Lees (2010), *Dynamics of Rotating
Machines*, Cambridge University Press, section 5.4.
J. R. Hutchinson (2001), "Shear coefficients for Timoshenko beam theory", J. Appl. Mech. 68,
87-92 (the solid-section value ``6 (1 + nu) / (7 + 6 nu)`` used here is Cowper's).
"""

from __future__ import annotations

import math

import numpy as np

from ._validation import check_range


def shear_coefficient(poisson: float, inner_outer_ratio: float = 0.0) -> float:
    """Timoshenko shear coefficient ``kappa`` of a circular (hollow) section (Cowper 1966).

    ``kappa = 6 (1 + nu) (1 + m^2)^2 / ((7 + 6 nu) (1 + m^2)^2 + (20 + 12 nu) m^2)`` with
    ``m = d_i / d_o``; a solid section gives ``6 (1 + nu) / (7 + 6 nu)``.

    Examples
    --------
    >>> round(shear_coefficient(0.3), 4)
    0.8864
    """
    check_range("poisson", poisson, -0.5, 0.5, low_open=True, high_open=True)
    check_range("inner_outer_ratio", inner_outer_ratio, 0.0, 1.0, high_open=True)
    m2 = inner_outer_ratio**2
    a = (1.0 + m2) ** 2
    return 6.0 * (1.0 + poisson) * a / ((7.0 + 6.0 * poisson) * a + (20.0 + 12.0 * poisson) * m2)


def section_properties(outer_diameter: float, inner_diameter: float = 0.0
                       ) -> tuple[float, float]:
    """Area ``A`` (m^2) and second moment ``I`` (m^4) of a circular (hollow) section.

    Examples
    --------
    >>> a, i = section_properties(0.05)
    >>> f"{a:.4e} {i:.4e}"
    '1.9635e-03 3.0680e-07'
    """
    check_range("outer_diameter", outer_diameter, 0.0, low_open=True)
    check_range("inner_diameter", inner_diameter, 0.0, outer_diameter, high_open=True)
    ro, ri = 0.5 * outer_diameter, 0.5 * inner_diameter
    return math.pi * (ro**2 - ri**2), math.pi * (ro**4 - ri**4) / 4.0


def shear_parameter(youngs_modulus: float, shear_modulus: float, area: float, inertia: float,
                    length: float, kappa: float) -> float:
    """``phi = 12 E I / (kappa G A L^2)`` (dimensionless; 0 for Euler-Bernoulli)."""
    return 12.0 * youngs_modulus * inertia / (kappa * shear_modulus * area * length**2)


def element_stiffness(youngs_modulus: float, inertia: float, length: float, phi: float
                      ) -> np.ndarray:
    """Bending stiffness matrix (N/m, N, N m) of one plane, shape ``(4, 4)``.

    Examples
    --------
    >>> k = element_stiffness(2e11, 1e-8, 0.5, 0.0)
    >>> bool(np.allclose(k, k.T)), round(float(k[0, 0]))      # 12 E I / L^3
    (True, 192000)
    """
    e_i, ln = youngs_modulus * inertia, length
    k = np.array([[12.0, 6 * ln, -12.0, 6 * ln],
                  [6 * ln, (4 + phi) * ln**2, -6 * ln, (2 - phi) * ln**2],
                  [-12.0, -6 * ln, 12.0, -6 * ln],
                  [6 * ln, (2 - phi) * ln**2, -6 * ln, (4 + phi) * ln**2]])
    return e_i / (ln**3 * (1.0 + phi)) * k


def element_translational_mass(density: float, area: float, length: float, phi: float
                               ) -> np.ndarray:
    """Consistent translational mass matrix of one plane (kg, kg m, kg m^2), ``(4, 4)``.

    Examples
    --------
    >>> m = element_translational_mass(7800.0, 1e-3, 0.5, 0.2)
    >>> round(float(m[::2, ::2].sum()), 6)          # rigid translation carries the whole mass
    3.9
    """
    ln = length
    m1 = 312 + 588 * phi + 280 * phi**2
    m2 = (44 + 77 * phi + 35 * phi**2) * ln
    m3 = 108 + 252 * phi + 140 * phi**2
    m4 = (26 + 63 * phi + 35 * phi**2) * ln
    m5 = (8 + 14 * phi + 7 * phi**2) * ln**2
    m6 = (6 + 14 * phi + 7 * phi**2) * ln**2
    m = np.array([[m1, m2, m3, -m4],
                  [m2, m5, m4, -m6],
                  [m3, m4, m1, -m2],
                  [-m4, -m6, -m2, m5]])
    return density * area * ln / (840.0 * (1.0 + phi) ** 2) * m


def element_rotary_mass(density: float, inertia: float, length: float, phi: float
                        ) -> np.ndarray:
    """Rotary-inertia matrix of one plane (diametral inertia ``rho I`` per length), ``(4, 4)``.

    Examples
    --------
    >>> r = element_rotary_mass(7800.0, 1e-8, 0.5, 0.0)
    >>> v = np.array([0.0, 1.0, 0.5, 1.0])          # rigid rotation w = z of the element
    >>> round(float(v @ r @ v / (7800.0 * 1e-8 * 0.5)), 12)
    1.0
    """
    ln = length
    a = 36.0
    b = (3 - 15 * phi) * ln
    c = (4 + 5 * phi + 10 * phi**2) * ln**2
    d = (-1 - 5 * phi + 5 * phi**2) * ln**2
    r = np.array([[a, b, -a, b],
                  [b, c, -b, d],
                  [-a, -b, a, -b],
                  [b, d, -b, c]])
    return density * inertia / (30.0 * ln * (1.0 + phi) ** 2) * r


def shaft_element(youngs_modulus: float, shear_modulus: float, density: float, length: float,
                  outer_diameter: float, inner_diameter: float = 0.0, *, shear: bool = True
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, stiffness and gyroscopic matrices of one element in both planes, ``(8, 8)``.

    Degrees of freedom are ``(x1, a1, x2, a2, y1, b1, y2, b2)`` (``a``, ``b``: section
    rotations in the ``x-z`` and ``y-z`` planes).  The equation of motion is
    ``M q'' + Omega G q' + K q = f``.

    Parameters
    ----------
    youngs_modulus, shear_modulus : float
        Pa.
    density : float
        kg/m^3.
    length, outer_diameter, inner_diameter : float
        m.
    shear : bool
        Include shear deformation (Timoshenko); ``False`` gives Euler-Bernoulli with rotary
        inertia.

    Returns
    -------
    mass, stiffness, gyroscopic : ndarray of shape (8, 8)
        ``gyroscopic`` is skew-symmetric.

    Examples
    --------
    >>> m, k, g = shaft_element(2.11e11, 8.12e10, 7810.0, 0.25, 0.05)
    >>> bool(np.allclose(g, -g.T)), bool(np.allclose(k @ [1, 0, 1, 0, 0, 0, 0, 0], 0.0))
    (True, True)
    """
    for name, v in (("youngs_modulus", youngs_modulus), ("shear_modulus", shear_modulus),
                    ("length", length)):
        check_range(name, v, 0.0, low_open=True)
    check_range("density", density, 0.0)
    area, inertia = section_properties(outer_diameter, inner_diameter)
    phi = 0.0
    if shear:
        nu = youngs_modulus / (2.0 * shear_modulus) - 1.0
        kappa = shear_coefficient(nu, inner_diameter / outer_diameter)
        phi = shear_parameter(youngs_modulus, shear_modulus, area, inertia, length, kappa)
    k1 = element_stiffness(youngs_modulus, inertia, length, phi)
    rot = element_rotary_mass(density, inertia, length, phi)
    m1 = element_translational_mass(density, area, length, phi) + rot
    z = np.zeros((4, 4))
    mass = np.block([[m1, z], [z, m1]])
    stiffness = np.block([[k1, z], [z, k1]])
    gyro = np.block([[z, 2.0 * rot], [-2.0 * rot, z]])
    return mass, stiffness, gyro
