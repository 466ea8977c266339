"""The rotor model: parameter layout and equations of motion (physics.md 1.2, 2, 3, 4, 5.1, 6.3).

State of one record, shape ``(N_STATE,) = (2 * N_DOF,)``::

    [x1, y1, x2, y2, yb, vx1, vy1, vx2, vy2, vyb]

``(x1, y1)``: journal centre, ``(x2, y2)``: disk centre, ``yb``: bearing-housing vertical
position (held at zero unless the housing is free), all in metres in the fixed frame relative to
the bearing centre line (X horizontal, Y up), and their velocities (m/s).

Parameters of one record are a float64 row of length ``N_PARAMS`` laid out as
:data:`PARAM_NAMES`; a batch is an array of shape ``(B, N_PARAMS)``, i.e. every parameter an
array of shape ``(B,)``.  Model terms are switched per record by flag columns; each force law is
one compiled scalar function from its own module (``oil_film``, ``crack``, ``rub``,
``looseness``, ``fluid``), shared by the batched integrator and the ``solve_ivp`` reference.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .crack import breathing_function, cracked_shaft_force, opening_cosine
from .fluid import fluid_force
from .looseness import pedestal_force
from .oil_film import capone_force
from .rub import rub_force

N_DOF = 5
N_STATE = 2 * N_DOF
#: Names of the position channels in state order.
DOF_NAMES = ("journal_x", "journal_y", "disk_x", "disk_y", "housing_y")

#: Column layout of a parameter row (SI units).  Order is part of the kernel ABI.
PARAM_NAMES = (
    "omega",                 # spin speed, rad/s
    "unbalance_e",           # mass-centre eccentricity, m
    "unbalance_phase",       # rad
    "m1",                    # journal mass per end, kg
    "m2",                    # disk mass, kg
    "c1",                    # journal damping, N s/m
    "c2",                    # disk damping, N s/m
    "k0",                    # shaft stiffness, N/m
    "gravity",               # m/s^2
    "bearing_oil",           # 1: Capone oil film, 0: linear supports
    "oil_sigma_per_omega",   # sigma / omega, N s
    "oil_clearance",         # bearing radial clearance c, m
    "support_kx",            # linear support stiffness, N/m
    "support_ky",            # vertical journal-housing (or ground) stiffness, N/m
    "support_cx",            # N s/m
    "support_cy",            # N s/m
    "housing_free",          # 1: housing vertical DOF integrated
    "housing_mass",          # kg
    "housing_damping",       # N s/m
    "housing_stiffness",     # bolted stiffness k_b, N/m
    "loose_kappa",           # stiffness ratio while lifted (1: bolted)
    "loose_gap",             # m
    "loose_width",           # smoothing width, m
    "crack_dk_xi",           # N/m
    "crack_dk_eta",          # N/m
    "crack_beta",            # crack angle from the unbalance, rad
    "crack_model",           # 0 cosine, 1 switching
    "crack_terms",           # series terms of the switching model
    "crack_exponent",        # shape exponent of the breathing function
    "crack_reference",       # 0 weight-dominated, 1 response-dependent
    "rub_on",                # 1: stator present
    "rub_kc",                # N/m
    "rub_clearance",         # m, from the stator centre
    "rub_friction",          # Coulomb coefficient
    "rub_radius",            # rub surface radius, m
    "rub_xs",                # stator centre, m
    "rub_ys",                # m
    "rub_width",             # ramp width w, m
    "rub_vs",                # tanh width as a fraction of omega * rub_radius
    "rub_damping",           # contact damping, N s/m
    "fluid_added_mass",      # kg
    "fluid_damping",         # N s/m
    "fluid_swirl",           # swirl ratio lambda
    "fluid_buoyancy",        # N along +Y
    "limit_eccentricity",    # flag a record above this journal eccentricity (oil film)
    "limit_penetration",     # flag dry whip above this rub penetration, m
    "limit_displacement",    # flag divergence above this disk displacement, m
)
N_PARAMS = len(PARAM_NAMES)

(OMEGA, UNB_E, UNB_PHASE, M1, M2, C1, C2, K0, GRAV, OIL, SIGMA_W, OIL_C, KX, KY, CX, CY,
 H_FREE, H_MASS, H_DAMP, H_STIFF, L_KAPPA, L_GAP, L_WIDTH, CK_XI, CK_ETA, C_BETA, C_MODEL,
 C_TERMS, C_EXP, C_REF, RUB_ON, RUB_KC, RUB_DELTA, RUB_FRIC, RUB_RD, RUB_XS, RUB_YS, RUB_W,
 RUB_VS, RUB_CC, FL_MA, FL_CF, FL_SWIRL, FL_BUOY, LIM_ECC, LIM_PEN, LIM_DISP) = range(N_PARAMS)


@jit
def rotor_derivatives(t, s, p, out):
    """Write ``ds/dt`` of one record into ``out`` (shape ``(N_STATE,)``).

    Parameters
    ----------
    t : float
        Time (s); the shaft angle is ``omega t``.
    s : ndarray of shape (N_STATE,)
        State (m, m/s).
    p : ndarray of shape (N_PARAMS,)
        Parameter row (see :data:`PARAM_NAMES`).
    out : ndarray of shape (N_STATE,)
        Receives the derivative.
    """
    theta_u = p[OMEGA] * t + p[UNB_PHASE]
    rotor_derivatives_at(s, p, math.cos(theta_u), math.sin(theta_u), math.cos(p[C_BETA]),
                         math.sin(p[C_BETA]), out)


@jit
def rotor_derivatives_at(s, p, cos_u, sin_u, cos_beta, sin_beta, out):
    """:func:`rotor_derivatives` with the shaft angle given as ``cos, sin`` of the unbalance
    angle ``theta_u = omega t + phi_u`` and of the crack offset ``beta``, so that an integrator
    can reuse them across the stages that share a time."""
    rotor_derivatives_speed(s, p, p[OMEGA], 0.0, cos_u, sin_u, cos_beta, sin_beta, out)


@jit
def rotor_derivatives_speed(s, p, w, alpha, cos_u, sin_u, cos_beta, sin_beta, out):
    """:func:`rotor_derivatives_at` at the instantaneous spin speed ``w`` (rad/s) and angular
    acceleration ``alpha`` (rad/s^2) of a speed transient, with ``theta_u = phi(t) + phi_u``
    the integrated shaft angle (:mod:`~rotorfault.simulate.speed_profile`).

    Everything that depends on the speed uses ``w``: the oil film's force scale and its
    nondimensional velocities, the unbalance force, the rub's surface speed and the fluid's
    swirl; the unbalance force gains the tangential term of the angular acceleration,
    ``m2 e alpha (sin theta_u, -cos theta_u)`` (physics.md 1.2).  With ``w = p[OMEGA]`` and
    ``alpha = 0`` the arithmetic is exactly that of a steady record.  The fluid's added mass
    and damping stay those of the parameter row (computed at ``p[OMEGA]``; they change by a
    few per cent over a run-up, physics.md 11.3).
    """
    x1, y1, x2, y2, yb = s[0], s[1], s[2], s[3], s[4]
    vx1, vy1, vx2, vy2, vyb = s[5], s[6], s[7], s[8], s[9]
    g = p[GRAV]
    m1 = p[M1]
    m2 = p[M2]
    k0 = p[K0]

    # shaft: possibly cracked stiffness acting on the deflection d = q2 - q1
    dx = x2 - x1
    dy = y2 - y1
    if p[CK_XI] > 0.0 or p[CK_ETA] > 0.0:
        cos_c = cos_u * cos_beta - sin_u * sin_beta     # theta_c = theta_u + beta
        sin_c = sin_u * cos_beta + cos_u * sin_beta
        cphi = opening_cosine(cos_c, sin_c, dx, dy, int(p[C_REF]))
        f_open = breathing_function(cphi, int(p[C_MODEL]), int(p[C_TERMS]), p[C_EXP])
        fsx, fsy = cracked_shaft_force(dx, dy, cos_c, sin_c, f_open, k0, p[CK_XI], p[CK_ETA],
                                       1.0)
    else:
        fsx = k0 * dx
        fsy = k0 * dy

    # bearing: acts on the journal relative to the housing
    yr = y1 - yb
    vyr = vy1 - vyb
    if p[OIL] > 0.5:
        c = p[OIL_C]
        cw = c * w
        fx_bar, fy_bar = capone_force(x1 / c, yr / c, vx1 / cw, vyr / cw)
        sigma = p[SIGMA_W] * w
        fbx = sigma * fx_bar
        fby = sigma * fy_bar
    else:
        fbx = -p[KX] * x1 - p[CX] * vx1
        fby = -p[KY] * yr - p[CY] * vyr

    out[0] = vx1
    out[1] = vy1
    out[2] = vx2
    out[3] = vy2
    out[5] = (-p[C1] * vx1 + 0.5 * fsx + fbx) / m1
    out[6] = (-p[C1] * vy1 + 0.5 * fsy + fby) / m1 - g

    # bearing housing (looseness): reaction of the bearing force, support on its base
    if p[H_FREE] > 0.5:
        mb = p[H_MASS]
        support = pedestal_force(yb, p[H_STIFF], p[L_KAPPA], p[L_GAP], p[L_WIDTH])
        out[4] = vyb
        out[9] = (-p[H_DAMP] * vyb - support - fby) / mb - g
    else:
        out[4] = 0.0
        out[9] = 0.0

    # disk: shaft, damping, unbalance, gravity, rub, fluid
    unb = m2 * p[UNB_E] * w * w
    fx = -p[C2] * vx2 - fsx + unb * cos_u
    fy = -p[C2] * vy2 - fsy + unb * sin_u - m2 * g + p[FL_BUOY]
    if alpha != 0.0:        # tangential unbalance force of a speed transient
        unb_t = m2 * p[UNB_E] * alpha
        fx += unb_t * sin_u
        fy -= unb_t * cos_u
    if p[RUB_ON] > 0.5:
        px, py, _ = rub_force(x2, y2, vx2, vy2, w, p[RUB_KC], p[RUB_DELTA], p[RUB_FRIC],
                              p[RUB_RD], p[RUB_XS], p[RUB_YS], p[RUB_W], p[RUB_VS], p[RUB_CC])
        fx += px
        fy += py
    ma = p[FL_MA]
    if ma > 0.0 or p[FL_CF] > 0.0:
        ffx, ffy = fluid_force(x2, y2, vx2, vy2, w, ma, p[FL_CF], p[FL_SWIRL])
        fx += ffx
        fy += ffy
    out[7] = fx / (m2 + ma)
    out[8] = fy / (m2 + ma)


@jit
def rub_penetration(s, p):
    """Penetration ``r - delta`` (m) of the disk into the stator for state ``s``."""
    return math.hypot(s[2] - p[RUB_XS], s[3] - p[RUB_YS]) - p[RUB_DELTA]


@jit
def journal_eccentricity(s, p):
    """Journal eccentricity ratio in its bearing (oil film); 0 for linear supports."""
    if p[OIL] > 0.5:
        return math.hypot(s[0], s[1] - s[4]) / p[OIL_C]
    return 0.0


def derivatives(t: float, state: np.ndarray, params: np.ndarray) -> np.ndarray:
    """``ds/dt`` of one record as a new array; the right-hand side for ``solve_ivp``.

    Parameters
    ----------
    t : float
        Time (s).
    state : ndarray of shape (N_STATE,)
        State vector (m, m/s).
    params : ndarray of shape (N_PARAMS,)
        Parameter row.

    Returns
    -------
    dsdt : ndarray of shape (N_STATE,)
    """
    out = np.empty(N_STATE)
    rotor_derivatives(float(t), np.ascontiguousarray(state, dtype=np.float64),
                      np.ascontiguousarray(params, dtype=np.float64), out)
    return out
