"""Breathing transverse crack, physics.md section 3.

The crack rotates with the shaft at the angle ``theta_c = omega t + phi_u + beta``.  An open crack
lowers the bending stiffness by ``dk_xi`` along the crack normal and ``dk_eta`` across it; the
breathing function ``0 <= f <= 1`` (1 = open) switches the change on and off:

``K_s(t) = k0 I - f R(theta_c) diag(dk_xi, dk_eta) R(theta_c)^T``.

Its off-diagonal term ``-f (dk_xi - dk_eta) sin theta_c cos theta_c`` couples the two fixed
directions: under the weight it makes the open crack's 2X a forward circle.  Some codes keep
only the diagonal of ``K_s`` (ROSS's Mayes and Gasch cracks, ``ross/faults/crack.py``), which
makes that 2X planar, along the weight; the ``"diagonal"`` coupling reproduces that
simplification so that a model can be trained not to depend on which one a simulator uses.

References
----------
R. Gasch (1993), "A survey of the dynamic behaviour of a simple rotating shaft with a transverse
crack", J. Sound Vib. 160(2), 313-332 (switching model).
I. W. Mayes, W. G. R. Davies (1984), "Analysis of the response of a multi-rotor-bearing system
containing a transverse crack in a rotor", J. Vib. Acoust. 106(1), 139-145 (cosine model).
C. A. Papadopoulos, A. D. Dimarogonas (1987), "Coupled longitudinal and bending vibrations of a
rotating shaft with an open crack", J. Sound Vib. 117(1), 81-93 (compliance table).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import PchipInterpolator

from ._jit import jit
from ._validation import check_range

#: Crack depth ratios a/R of the Papadopoulos compliance table (ROSS PAPADOPOULOS.csv).
DEPTH_RATIOS = np.array([0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0])
#: Dimensionless compliance c55 (bending that opens the crack -> xi direction).
COMPLIANCE_C55 = np.array([0.0, 0.0278, 0.1446, 0.3722, 0.7249, 1.2215, 1.8922, 2.7846,
                           3.9736, 5.5776, 7.7904])
#: Dimensionless compliance c44 (the other bending plane -> eta direction).
COMPLIANCE_C44 = np.array([0.0, 0.000426, 0.00475, 0.0196, 0.0545, 0.1232, 0.2470, 0.4610,
                           0.8276, 1.4657, 2.6332])

_C55 = PchipInterpolator(DEPTH_RATIOS, COMPLIANCE_C55)
_C44 = PchipInterpolator(DEPTH_RATIOS, COMPLIANCE_C44)

#: Breathing models understood by :func:`breathing_function` (value: kernel code).
BREATHING_MODELS = {"cosine": 0, "switching": 1}
#: How the opening angle is referenced (value: kernel code).
BREATHING_REFERENCES = {"weight": 0, "response": 1}
#: How the rotating stiffness loss enters the fixed axes (value: factor on its cross term):
#: ``"full"`` is the law above, ``"diagonal"`` drops the cross term (see the module docstring).
CRACK_COUPLINGS = {"full": 1.0, "diagonal": 0.0}


def breathing_law(laws: str | tuple[str, ...], rng: np.random.Generator | None = None) -> str:
    """The breathing law of one cracked record: ``laws`` itself, or with several laws one of
    them drawn uniformly from ``rng`` (``rng`` None: the first, the law of the record's other
    draws).  A config names several so that a model does not learn one law's harmonics as the
    crack's (another simulator's crack may breathe either way).

    Examples
    --------
    >>> breathing_law("switching")
    'switching'
    >>> breathing_law(("cosine", "switching"), np.random.default_rng(0)) in BREATHING_MODELS
    True
    """
    return _one_of(laws, BREATHING_MODELS, "laws", rng)


def crack_coupling(couplings: str | tuple[str, ...],
                   rng: np.random.Generator | None = None) -> str:
    """The :data:`CRACK_COUPLINGS` entry of one cracked record, drawn as :func:`breathing_law`
    draws a law.

    Examples
    --------
    >>> crack_coupling("diagonal")
    'diagonal'
    >>> crack_coupling(("full", "diagonal"))
    'full'
    """
    return _one_of(couplings, CRACK_COUPLINGS, "couplings", rng)


def _one_of(values: str | tuple[str, ...], valid, what: str,
            rng: np.random.Generator | None) -> str:
    if isinstance(values, str):
        return values
    if not values or any(v not in valid for v in values):
        raise ValueError(f"{what}={values!r} must be one or more of {', '.join(valid)}")
    return values[0] if rng is None else values[int(rng.integers(len(values)))]


def crack_compliances(depth_ratio: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Dimensionless local bending compliances ``c55`` (opening, ``xi``) and ``c44`` (``eta``)
    of a straight-front crack of depth ``a / R`` (Papadopoulos table, PCHIP; physics.md 3.4).

    The compliance is ``c_ii (1 - nu^2) / (E R_s^3)`` in rad per N m.

    Examples
    --------
    >>> c55, c44 = crack_compliances(0.5)
    >>> round(float(c55), 4), round(float(c44), 4)
    (1.2215, 0.1232)
    """
    a = check_range("depth_ratio", depth_ratio, 0.0, 1.0)
    return np.clip(_C55(a), 0.0, None), np.clip(_C44(a), 0.0, None)


def crack_stiffness_change(depth_ratio: ArrayLike, shaft_radius: ArrayLike, span: ArrayLike,
                           poisson: ArrayLike = 0.3) -> tuple[np.ndarray, np.ndarray]:
    """Relative stiffness changes of an open mid-span crack, physics.md 3.4.

    A hinge of compliance ``c_ii (1 - nu^2) / (E R_s^3)`` at mid-span of a simply supported shaft
    gives ``dk / k0 = b / (1 + b)`` with ``b = 3 pi R_s (1 - nu^2) c_ii / (4 l)``.

    Parameters
    ----------
    depth_ratio : float or ndarray
        Crack depth over shaft radius ``a / R`` in [0, 1].
    shaft_radius : float or ndarray
        Shaft radius ``R_s`` (m).
    span : float or ndarray
        Bearing span ``l`` (m).
    poisson : float, default 0.3
        Poisson's ratio of the shaft material.

    Returns
    -------
    dk_xi, dk_eta : ndarray
        ``Delta k_xi / k0`` (opening direction) and ``Delta k_eta / k0``.

    Examples
    --------
    >>> dxi, deta = crack_stiffness_change(0.5, 0.025, 0.498)
    >>> round(float(dxi), 3), round(float(deta), 3)
    (0.116, 0.013)
    """
    a = check_range("depth_ratio", depth_ratio, 0.0, 1.0)
    rs = check_range("shaft_radius", shaft_radius, 0.0, low_open=True)
    ell = check_range("span", span, 0.0, low_open=True)
    nu = check_range("poisson", poisson, 0.0, 0.5, high_open=True)
    factor = 3.0 * np.pi * rs * (1.0 - nu**2) / (4.0 * ell)
    c55, c44 = crack_compliances(a)
    b_xi = factor * c55
    b_eta = factor * c44
    return b_xi / (1.0 + b_xi), b_eta / (1.0 + b_eta)


@jit
def breathing_function(cos_phi, model, n_terms, exponent):
    """Opening ``f`` in [0, 1] of the crack for the opening angle ``phi`` (scalar kernel).

    Parameters
    ----------
    cos_phi : float
        Cosine of the angle between the crack normal and the shaft deflection (1: open).
    model : int
        0: cosine model ``(1 + cos phi) / 2`` (Mayes and Davies); 1: switching model (Gasch),
        the Heaviside step ``H(cos phi)`` as a Fourier series of ``n_terms`` odd cosines,
        evaluated with the Chebyshev recurrence ``cos(k phi) = T_k(cos phi)``.
    n_terms : int
        Number of series terms of the switching model (18, as in ROSS).
    exponent : float
        Optional shape exponent ``f**exponent`` (1: the model as published).
    """
    if model == 0:
        f = 0.5 * (1.0 + cos_phi)
    else:
        c = cos_phi
        t_prev, t_cur = 1.0, c  # T_0, T_1
        f = 0.5
        sign = 1.0
        for n in range(1, n_terms + 1):
            k = 2 * n - 1
            f += 2.0 / math.pi * sign / k * t_cur
            sign = -sign
            t_next = 2.0 * c * t_cur - t_prev      # T_{k+1}
            t_prev, t_cur = t_next, 2.0 * c * t_next - t_cur  # T_{k+2}
        f = min(max(f, 0.0), 1.0)  # clip the Gibbs overshoot of the truncated series
    return f if exponent == 1.0 else f**exponent


@jit
def opening_cosine(cos_c, sin_c, dx, dy, reference):
    """Cosine of the opening angle for the crack at angle ``theta_c`` (given as its cosine and
    sine): weight-dominated (``reference`` 0, deflection along -Y, so ``-sin theta_c``) or
    response-dependent (1: crack normal against the actual shaft deflection ``(dx, dy)`` in m,
    the weight form below 1 nm)."""
    if reference == 0:
        return -sin_c
    d = math.hypot(dx, dy)
    if d < 1e-9:
        return -sin_c
    return (cos_c * dx + sin_c * dy) / d


@jit
def cracked_shaft_force(dx, dy, cos_c, sin_c, opening, k0, dk_xi, dk_eta, coupling):
    """Shaft restoring force ``K_s(t) d`` (N) for the deflection ``d = (dx, dy)`` (m).

    ``cos_c, sin_c`` are the cosine and sine of the crack angle ``theta_c``; ``dk_xi`` and
    ``dk_eta`` are absolute stiffness changes (N/m); ``opening`` is ``f``; ``coupling`` is
    the factor on the cross term (1: the law, 0: its diagonal only; :data:`CRACK_COUPLINGS`).
    """
    c = cos_c
    s = sin_c
    kxx = k0 - opening * (dk_xi * c * c + dk_eta * s * s)
    kyy = k0 - opening * (dk_xi * s * s + dk_eta * c * c)
    kxy = -coupling * opening * (dk_xi - dk_eta) * s * c
    return kxx * dx + kxy * dy, kxy * dx + kyy * dy
