"""Warm start of records: the linearised steady state as the initial state (issue 13).

A record starting from its static equilibrium at rest spends its transient building up the 1X
unbalance response, which on the lightly damped ``lab`` rotor decays at only 7.8 1/s
(physics.md 11.1: 2.5 s to discard).  Starting instead from the steady state of the rotor
linearised about its static equilibrium (oil film, supports, housing and fluid all linearised
there, :func:`~rotorfault.simulate.linear.unbalance_response`), the linear part of the
response is settled from the first step; the transient only has to settle what the linear
model leaves out (the breathing crack, housing lift-off, the oil film's nonlinearity), and
that part decays with the rotor's own damping, so a few e-folds of its slowest mode suffice.

The warm start is used only where the linear 1X orbit stays clear of the nonlinearities that
make the steady state depend on how the record started: the stator (rub) and the wall of the
oil film.  Such records have several coexisting steady motions (physics.md 11.5: the rub
branch a rotor takes from the static start; the jump of a journal running at a large
eccentricity), and a start on the linear orbit picks another one than the start from rest in
about a quarter of them, so they keep the start from rest (:func:`LinearStart.clear`).

The phase convention is the kernel's: the unbalance angle is ``theta_u = omega t + phi_u`` and
the unbalance force ``m2 e omega^2 (cos theta_u, sin theta_u)``, so the linear response is
``q(t) = q_static + Re(Z exp(i omega t))`` with ``Z`` from
:func:`~rotorfault.simulate.linear.unbalance_response` (``phi_u`` is inside ``Z``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import model as m
from .build import static_state
from .linear import RK4_STABILITY_MARGIN, _active_dofs, response_from_matrix, state_matrix

#: Largest journal eccentricity (oil film) the linear orbit of a warm-started record may
#: reach; beyond it the linearised film misjudges the orbit (for the large unbalances of
#: ``seed001`` the linear orbit overshoots the clearance) and the record starts at rest.
WARM_ECCENTRICITY = 0.85
#: Angles at which the linear orbit is checked against the film and the stator.
_THETA = np.linspace(0.0, 2.0 * np.pi, 145)[:-1]


def _orbit_reaches(a: np.ndarray, z: np.ndarray, radius: float) -> bool:
    """Whether the orbit ``a + Re(z exp(i theta))`` (``a`` shape (2,), ``z`` shape (2,)
    complex) reaches ``radius`` from the origin at any of the checked angles."""
    rot = np.exp(1j * _THETA)
    x = a[0] + (z[0] * rot).real
    y = a[1] + (z[1] * rot).real
    return bool(np.max(np.hypot(x, y)) >= radius)


@dataclass(frozen=True)
class LinearStart:
    """The rotor linearised about its static equilibrium, as a record's start needs it.

    Attributes
    ----------
    static : ndarray of shape (N_STATE,)
        Static equilibrium at rest (:func:`~rotorfault.simulate.build.static_state`).
    z : ndarray of shape (N_DOF,), complex
        1X amplitudes (m): ``position(t) = static + Re(z exp(i omega t))``.
    omega : float
        Spin speed (rad/s).
    clear : bool
        The linear 1X orbit keeps the journal eccentricity below :data:`WARM_ECCENTRICITY`
        (oil film) and the disk off the stator (rub): the warm start applies.
    decay_rate : float
        Slowest decay rate (1/s) of the linearised rotor, ``min(-Re lambda)`` (<= 0 when the
        linearisation is unstable, e.g. beyond the oil-whip threshold).
    max_dt : float
        Largest stable RK4 step (s), as :func:`~rotorfault.simulate.linear.stable_time_step`.
    """

    static: np.ndarray
    z: np.ndarray
    omega: float
    clear: bool
    decay_rate: float
    max_dt: float

    def state(self, t: float = 0.0) -> np.ndarray:
        """The linearised steady state at time ``t`` (s), shape ``(N_STATE,)``: positions
        ``static + Re(z e^{i omega t})``, velocities ``Re(i omega z e^{i omega t})``."""
        if not np.isfinite(t):
            raise ValueError(f"t={t} must be finite")
        s = self.static.copy()
        zt = self.z * np.exp(1j * self.omega * t)
        s[: m.N_DOF] += zt.real
        s[m.N_DOF:] += (1j * self.omega * zt).real
        return s


def linear_start(p: np.ndarray) -> LinearStart:
    """Linearise one record once for its start (one state matrix for the 1X response, the
    decay rate and the stable step).

    Parameters
    ----------
    p : ndarray of shape (N_PARAMS,)
        Parameter row (:func:`~rotorfault.simulate.build.parameter_row`).

    Returns
    -------
    LinearStart

    Examples
    --------
    >>> from rotorfault.simulate import get_preset, make_record
    >>> from rotorfault.simulate.build import parameter_row
    >>> w = 0.8 * get_preset("lab").first_critical_speed
    >>> ls = linear_start(parameter_row(make_record("lab", omega=w, unbalance_e=30e-6)))
    >>> (np.abs(ls.z[2:4]) * 1e6).round(1).tolist(), ls.clear, round(ls.decay_rate, 1)
    ([52.9, 40.5], True, 7.8)
    >>> rub = linear_start(parameter_row(make_record("lab", omega=w, rub=True)))
    >>> rub.clear                        # the free orbit reaches the stator: start at rest
    False
    """
    p = np.asarray(p, dtype=float)
    if p.shape != (m.N_PARAMS,):
        raise ValueError(f"p must have shape ({m.N_PARAMS},), got {p.shape}")
    idx = _active_dofs(p)
    a = state_matrix(p)[np.ix_(idx, idx)]
    lam = np.linalg.eigvals(a)
    lam_max = np.abs(lam).max()
    max_dt = float(RK4_STABILITY_MARGIN / lam_max) if lam_max > 0 else float("inf")
    decay = float(np.min(-lam.real)) if lam.size else float("inf")
    w = p[m.OMEGA]
    z = response_from_matrix(p, a, idx)      # 1X response of the linear model, same matrix
    static = static_state(p)
    clear = True
    if p[m.OIL] > 0.5:
        c = p[m.OIL_C]
        clear &= not _orbit_reaches(np.array([static[0], static[1] - static[4]]) / c,
                                    np.array([z[0], z[1] - z[4]]) / c, WARM_ECCENTRICITY)
    if p[m.RUB_ON] > 0.5:
        clear &= not _orbit_reaches(np.array([static[2] - p[m.RUB_XS], static[3] - p[m.RUB_YS]]),
                                    z[2:4], p[m.RUB_DELTA])
    return LinearStart(static=static, z=z, omega=float(w), clear=bool(clear),
                       decay_rate=decay, max_dt=max_dt)


def linear_steady_state(p: np.ndarray, t: float = 0.0) -> np.ndarray:
    """State of the linearised steady 1X response at time ``t`` (the warm start).

    ``positions = static + Re(Z exp(i omega t))``, ``velocities = Re(i omega Z exp(i omega
    t))`` with ``Z`` the complex 1X amplitudes of the rotor linearised about its static
    equilibrium (the crack and the stator are not in the linear model).

    Parameters
    ----------
    p : ndarray of shape (N_PARAMS,)
        Parameter row (:func:`~rotorfault.simulate.build.parameter_row`).
    t : float, default 0
        Time (s) of the state; the shaft angle there is ``omega t``.

    Returns
    -------
    state : ndarray of shape (N_STATE,)

    Examples
    --------
    >>> from rotorfault.simulate import get_preset, make_record
    >>> from rotorfault.simulate.build import parameter_row
    >>> w = 0.8 * get_preset("lab").first_critical_speed
    >>> p = parameter_row(make_record("lab", omega=w, unbalance_e=30e-6))
    >>> s = linear_steady_state(p)
    >>> (s[[2, 3]] * 1e6).round(1).tolist()     # disk x, y at t = 0 (um, sag included)
    [52.6, -70.8]
    >>> bool(np.allclose(linear_steady_state(p, 2 * np.pi / w), s, rtol=0, atol=1e-12))
    True
    """
    return linear_start(p).state(t)
