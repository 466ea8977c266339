"""From a record's physical description (a flat mapping, SI) to the kernel's parameter row and
its static initial state."""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np

from . import model as m
from .crack import BREATHING_MODELS, BREATHING_REFERENCES, crack_stiffness_change
from .fluid import added_mass_damping
from .oil_film import force_scale, static_position
from .rub import contact_ramp_width


def vertical_bearing_stiffness(record: dict[str, Any]) -> float:
    """Stiffness between journal and housing (linear supports): the whole vertical support
    ``support_ky`` when the housing is rigid, else the ball bearing ``k_brg`` with
    ``1/k_brg + 1/k_b = 1/support_ky`` (physics.md 11)."""
    ky = record["support_ky"]
    if not record.get("looseness", False):
        return ky
    return 1.0 / (1.0 / ky - 1.0 / record["housing_stiffness"])


# The dataset sampler builds the parameter row of every draw several times (first critical
# speed, linear pre-checks, simulation, twins); these sub-results depend on a few scalars, so
# they are computed once per distinct argument set (the same function, the same bits).
@lru_cache(maxsize=1024)
def _force_scale(viscosity: float, radius: float, length: float, clearance: float) -> float:
    return float(force_scale(viscosity, 1.0, radius, length, clearance))


@lru_cache(maxsize=8192)
def _crack_change(depth: float, radius: float, span: float, poisson: float
                  ) -> tuple[float, float]:
    dxi, deta = crack_stiffness_change(depth, radius, span, poisson)
    return float(dxi), float(deta)


@lru_cache(maxsize=8192)
def _added_mass_damping(rho: float, nu: float, r1: float, r2: float, length: float,
                        omega: float) -> tuple[float, float]:
    return added_mass_damping(rho, nu, r1, r2, length, omega)


def fluid_coefficients(record: dict[str, Any]) -> tuple[float, float, float]:
    """Added mass (kg), damping (N s/m) at the 1X frequency, and buoyancy (N) of the immersed
    disk; zeros in air.  Both coefficients are multiplied by ``fluid_scale``."""
    if not record.get("fluid", False):
        return 0.0, 0.0, 0.0
    rho, nu = record["fluid_density"], record["fluid_viscosity"]
    r1, r2, length = (record["fluid_inner_radius"], record["fluid_outer_radius"],
                      record["fluid_length"])
    ma, cf = _added_mass_damping(float(rho), float(nu), float(r1), float(r2), float(length),
                                 float(record["omega"]))
    scale = record.get("fluid_scale", 1.0)
    buoyancy = rho * record["gravity"] * math.pi * r1**2 * length
    return ma * scale, cf * scale, buoyancy


_REQUIRED = ("omega", "unbalance_e", "m1", "m2", "k0", "bearing_type", "support_ky",
             "crack_depth", "rub_clearance", "fluid_swirl", "eccentricity_limit")


def parameter_row(record: dict[str, Any]) -> np.ndarray:
    """Kernel parameter row of shape ``(N_PARAMS,)`` for one record.

    Parameters
    ----------
    record : dict
        Flat, validated record mapping (all keys of a preset plus ``omega`` and the fault
        switches ``rub``, ``looseness``, ``fluid``), e.g. from
        :func:`~rotorfault.simulate.records.make_record`.

    Returns
    -------
    p : ndarray of shape (N_PARAMS,)

    Examples
    --------
    >>> from rotorfault.simulate import make_record
    >>> from rotorfault.simulate.model import PARAM_NAMES
    >>> p = parameter_row(make_record("lab", omega=300.0, crack=True))
    >>> round(float(p[PARAM_NAMES.index("crack_dk_xi")] / p[PARAM_NAMES.index("k0")]), 4)
    0.0393
    """
    missing = [k for k in _REQUIRED if k not in record]
    if missing:
        raise ValueError(f"record lacks {', '.join(missing)}: build it with make_record")
    p = np.zeros(m.N_PARAMS)
    r = record
    p[m.OMEGA] = r["omega"]
    p[m.UNB_E] = r["unbalance_e"]
    p[m.UNB_PHASE] = r["unbalance_phase"]
    p[m.M1], p[m.M2], p[m.K0] = r["m1"], r["m2"], r["k0"]
    p[m.C1], p[m.C2], p[m.GRAV] = r["c1"], r["c2"], r["gravity"]
    oil = r["bearing_type"] == "oil_film"
    p[m.OIL] = float(oil)
    if oil:
        p[m.SIGMA_W] = _force_scale(float(r["bearing_viscosity"]), float(r["bearing_radius"]),
                                    float(r["bearing_length"]), float(r["bearing_clearance"]))
        p[m.OIL_C] = r["bearing_clearance"]
    else:
        p[m.OIL_C] = 1.0  # unused
    p[m.KX] = r["support_kx"]
    p[m.KY] = vertical_bearing_stiffness(r)
    p[m.CX] = p[m.CY] = r["support_c"]
    loose = bool(r.get("looseness", False))
    p[m.H_FREE] = float(loose)
    p[m.H_MASS], p[m.H_DAMP], p[m.H_STIFF] = (r["housing_mass"], r["housing_damping"],
                                              r["housing_stiffness"])
    p[m.L_KAPPA] = r["loose_kappa"] if loose else 1.0
    p[m.L_GAP], p[m.L_WIDTH] = r["loose_gap"], r["loose_width"]
    if r["crack_depth"] > 0.0:
        dxi, deta = _crack_change(float(r["crack_depth"]), float(r["shaft_radius"]),
                                  float(r["span"]), float(r["poisson"]))
        p[m.CK_XI], p[m.CK_ETA] = dxi * r["k0"], deta * r["k0"]
    p[m.C_BETA] = r["crack_beta"]
    p[m.C_MODEL] = BREATHING_MODELS[r["crack_model"]]
    p[m.C_TERMS] = round(r["crack_terms"])
    p[m.C_EXP] = r["crack_exponent"]
    p[m.C_REF] = BREATHING_REFERENCES[r["crack_reference"]]
    p[m.RUB_ON] = float(bool(r.get("rub", False)))
    p[m.RUB_KC], p[m.RUB_DELTA], p[m.RUB_FRIC] = (r["rub_stiffness"], r["rub_clearance"],
                                                  r["rub_friction"])
    p[m.RUB_RD], p[m.RUB_XS], p[m.RUB_YS] = r["rub_radius"], r["rub_xs"], r["rub_ys"]
    p[m.RUB_W] = contact_ramp_width(r["rub_clearance"], r["rub_width_ratio"])
    p[m.RUB_VS], p[m.RUB_CC] = r["rub_vs"], r["rub_damping"]
    p[m.FL_MA], p[m.FL_CF], p[m.FL_BUOY] = fluid_coefficients(r)
    p[m.FL_SWIRL] = r["fluid_swirl"]
    p[m.LIM_ECC] = r["eccentricity_limit"]
    p[m.LIM_PEN] = r["dry_whip_penetration_ratio"] * r["rub_clearance"]
    p[m.LIM_DISP] = r["divergence_limit"]
    return p


def static_state(p: np.ndarray) -> np.ndarray:
    """Static equilibrium of one record as the initial state (physics.md 1.6 and 2.5).

    Journal at the static equilibrium of its bearing under ``W = (m1 + m2/2) g`` less half the
    buoyancy, housing pressed down by ``W + m_b g``, disk below the journal by the shaft sag,
    zero velocity.

    Parameters
    ----------
    p : ndarray of shape (N_PARAMS,)

    Returns
    -------
    state : ndarray of shape (N_STATE,)

    Examples
    --------
    >>> from rotorfault.simulate import make_record
    >>> s = static_state(parameter_row(make_record("lab", omega=300.0)))
    >>> (s[[1, 3]] * 1e6).round(2).tolist()       # journal and disk sag, um
    [-2.94, -67.91]
    """
    p = np.asarray(p, dtype=float)
    if p.shape != (m.N_PARAMS,):
        raise ValueError(f"p must have shape ({m.N_PARAMS},), got {p.shape}")
    g = p[m.GRAV]
    load = max((p[m.M1] + 0.5 * p[m.M2]) * g - 0.5 * p[m.FL_BUOY], 1e-9)
    yb = -(load + p[m.H_MASS] * g) / p[m.H_STIFF] if p[m.H_FREE] > 0.5 else 0.0
    if p[m.OIL] > 0.5:
        sigma = p[m.SIGMA_W] * p[m.OMEGA]
        _, xe, ye = static_position(load / sigma)
        x1, y1 = p[m.OIL_C] * xe, yb + p[m.OIL_C] * ye
    else:
        x1, y1 = 0.0, yb - load / p[m.KY]
    s = np.zeros(m.N_STATE)
    s[0], s[1], s[4] = x1, y1, yb
    s[2], s[3] = x1, y1 - (p[m.M2] * g - p[m.FL_BUOY]) / p[m.K0]
    return s
