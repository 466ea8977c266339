"""Linearised rotor: natural frequencies, first critical speed, 1X unbalance response.

The state matrix is the Jacobian of the full nonlinear right-hand side
(:func:`~rotorfault.simulate.model.rotor_derivatives`) at the static equilibrium, by central
differences, so the oil-film stiffness and damping (physics.md 2.5), supports, housing and
fluid terms all enter exactly as the simulator sees them.  Faults with a time dependence
(crack) and the stator (rub) are left out of the linear model.
"""

from __future__ import annotations

import numpy as np

from . import model as m
from ._jit import jit
from .build import static_state


def _autonomous(p: np.ndarray) -> np.ndarray:
    q = p.copy()
    q[m.UNB_E] = 0.0
    q[m.CK_XI] = q[m.CK_ETA] = 0.0
    q[m.RUB_ON] = 0.0
    return q


@jit
def _central_jacobian(s0, q, scale, jac):
    """``jac[:, j] = (f(s0 + h e_j) - f(s0 - h e_j)) / (2 h)`` with ``h = scale`` for the
    positions and ``scale max(omega, 1)`` for the velocities (one compiled loop: the same
    arithmetic as the column-by-column NumPy form, without a Python call per stage)."""
    n = s0.shape[0]
    sp = np.empty(n)
    sm = np.empty(n)
    out_p = np.empty(n)
    out_m = np.empty(n)
    for j in range(n):
        h = scale if j < m.N_DOF else scale * max(q[m.OMEGA], 1.0)
        for i in range(n):
            sp[i] = s0[i]
            sm[i] = s0[i]
        sp[j] += h
        sm[j] -= h
        m.rotor_derivatives(0.0, sp, q, out_p)
        m.rotor_derivatives(0.0, sm, q, out_m)
        for i in range(n):
            jac[i, j] = (out_p[i] - out_m[i]) / (2.0 * h)


def state_matrix(p: np.ndarray, state: np.ndarray | None = None) -> np.ndarray:
    """Jacobian ``A = d(ds/dt)/ds`` (shape ``(N_STATE, N_STATE)``) of the unforced rotor at
    ``state`` (default: the static equilibrium), by central differences."""
    q = _autonomous(np.asarray(p, dtype=float))
    s0 = static_state(q) if state is None else np.asarray(state, dtype=float)
    jac = np.zeros((m.N_STATE, m.N_STATE))
    scale = max(1e-9, 1e-6 * q[m.OIL_C]) if q[m.OIL] > 0.5 else 1e-9
    _central_jacobian(np.ascontiguousarray(s0, dtype=np.float64), q, float(scale), jac)
    return jac


def _active_dofs(p: np.ndarray) -> np.ndarray:
    dofs = [0, 1, 2, 3] + ([4] if p[m.H_FREE] > 0.5 else [])
    return np.array(dofs + [d + m.N_DOF for d in dofs])


def natural_frequencies(p: np.ndarray, *, undamped: bool = False) -> np.ndarray:
    """Damped (or undamped) natural frequencies (rad/s), ascending, of the linearised rotor.

    Parameters
    ----------
    p : ndarray of shape (N_PARAMS,)
        Parameter row; for oil-film bearings the film is linearised at ``p[OMEGA]``.
    undamped : bool
        Set every damping coefficient to zero first (meaningful for linear supports).

    Returns
    -------
    freqs : ndarray
        One entry per mode (rad/s).

    Examples
    --------
    >>> from rotorfault.simulate import make_record
    >>> from rotorfault.simulate.build import parameter_row
    >>> f = natural_frequencies(parameter_row(make_record("lab", omega=300.0)), undamped=True)
    >>> (f[:2] * 60 / (2 * np.pi)).round().tolist()      # horizontal, vertical modes (rpm)
    [3453.0, 3642.0]
    """
    q = np.asarray(p, dtype=float).copy()
    if undamped:
        q[[m.C1, m.C2, m.CX, m.CY, m.H_DAMP, m.FL_CF]] = 0.0
    idx = _active_dofs(q)
    eig = np.linalg.eigvals(state_matrix(q)[np.ix_(idx, idx)])
    freqs = np.abs(eig.imag[eig.imag > 1e-6])
    return np.sort(freqs)


def first_critical_speed(p: np.ndarray, *, omega_max: float = 1e4) -> float:
    """First critical speed (rad/s): the lowest speed at which 1X meets a natural frequency.

    Linear supports: the lowest undamped natural frequency.  Oil-film bearings: the film
    coefficients change with speed, so the lowest ``omega`` where a damped natural frequency
    of the model linearised at ``omega`` equals ``omega`` (physics.md 9).

    Examples
    --------
    >>> from rotorfault.simulate import make_record
    >>> from rotorfault.simulate.build import parameter_row
    >>> round(first_critical_speed(parameter_row(make_record("seed001", omega=500.0))), 1)
    278.4
    """
    p = np.asarray(p, dtype=float)
    if p[m.OIL] < 0.5:
        return float(natural_frequencies(p, undamped=True)[0])

    def gap(w: float) -> float:
        q = p.copy()
        q[m.OMEGA] = w
        f = natural_frequencies(q)
        return float(np.min(f - w)) if f.size else -w

    grid = np.geomspace(20.0, omega_max, 48)
    prev_w, prev_g = grid[0], gap(grid[0])
    for w in grid[1:]:
        g = gap(w)
        if prev_g > 0.0 >= g:
            lo, hi = prev_w, w
            for _ in range(24):
                mid = 0.5 * (lo + hi)
                if gap(mid) > 0.0:
                    lo = mid
                else:
                    hi = mid
            return float(0.5 * (lo + hi))
        prev_w, prev_g = w, g
    raise ValueError("no critical speed found below omega_max")


def unbalance_response(p: np.ndarray) -> np.ndarray:
    """Complex 1X amplitudes (m) of ``x1, y1, x2, y2, yb`` of the linearised rotor:
    ``position(t) = static + Re(Z exp(i omega t))``.

    Parameters
    ----------
    p : ndarray of shape (N_PARAMS,)

    Returns
    -------
    Z : ndarray of shape (N_DOF,), complex

    Examples
    --------
    >>> from rotorfault.simulate import get_preset, make_record
    >>> from rotorfault.simulate.build import parameter_row
    >>> w = 0.8 * get_preset("lab").first_critical_speed
    >>> z = unbalance_response(parameter_row(make_record("lab", omega=w, unbalance_e=30e-6)))
    >>> (np.abs(z[2:4]) * 1e6).round(1).tolist()        # disk x, y 1X amplitude, um
    [52.9, 40.5]
    """
    p = np.asarray(p, dtype=float)
    idx = _active_dofs(p)
    return response_from_matrix(p, state_matrix(p)[np.ix_(idx, idx)], idx)


def response_from_matrix(p: np.ndarray, a: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """:func:`unbalance_response` from the state matrix ``a`` already restricted to the
    active states ``idx`` (:func:`_active_dofs`), for a caller that needs the matrix too."""
    w = p[m.OMEGA]
    force = p[m.M2] * p[m.UNB_E] * w * w * np.exp(1j * p[m.UNB_PHASE]) / (p[m.M2] + p[m.FL_MA])
    b = np.zeros(m.N_STATE, dtype=complex)
    b[m.N_DOF + 2] = force          # x2 acceleration:  cos -> 1
    b[m.N_DOF + 3] = -1j * force    # y2 acceleration:  sin -> -i
    sol = np.linalg.solve(1j * w * np.eye(idx.size) - a, b[idx])
    z = np.zeros(m.N_DOF, dtype=complex)
    n = idx.size // 2
    z[idx[:n]] = sol[:n]
    return z


#: Largest ``Lambda_max dt`` allowed (RK4's real-axis stability limit is 2.785).
RK4_STABILITY_MARGIN = 2.0


def stable_time_step(p: np.ndarray) -> float:
    """Largest RK4 step (s) that keeps ``Lambda_max dt <= 2`` (physics.md 8.1), with
    ``Lambda_max`` the largest eigenvalue modulus of the rotor linearised at its static
    equilibrium (oil film, supports, housing and fluid included; rub contact excluded, it is
    mild).  The stiff oil film at low speed and high eccentricity is what this guards.
    """
    p = np.asarray(p, dtype=float)
    idx = _active_dofs(p)
    lam = np.abs(np.linalg.eigvals(state_matrix(p)[np.ix_(idx, idx)])).max()
    return float(RK4_STABILITY_MARGIN / lam) if lam > 0 else float("inf")
