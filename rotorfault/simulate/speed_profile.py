"""Speed profiles of a run-up or coast-down: spin speed, angular acceleration and shaft angle.

A profile gives, for the time ``t`` (s) since its start, the spin speed ``omega(t)`` (rad/s),
the angular acceleration ``alpha(t) = d omega / dt`` (rad/s^2) and the shaft angle
``phi(t) = int_0^t omega`` (rad), the last in closed form (never accumulated, so it does not
drift).  Three kinds:

- constant speed: ``omega = omega_0``;
- linear ramp from ``omega_0`` to ``omega_1`` in ``T`` (up or down):
  ``omega = omega_0 + a t``, ``a = (omega_1 - omega_0) / T``, ``phi = omega_0 t + a t^2 / 2``;
- exponential coast-down with time constant ``tau`` (a free rotor decelerated by a torque
  proportional to its speed): ``omega = omega_0 exp(-t / tau)``,
  ``phi = omega_0 tau (1 - exp(-t / tau))``.

Before the start the speed is ``omega_0``; after the end of a ramp it stays at ``omega_1``.

The unbalance force of a rotor whose mass centre turns at the angle ``theta = phi + phi_u`` is
``m2 e (omega^2 cos theta + alpha sin theta, omega^2 sin theta - alpha cos theta)``
(physics.md 1.2, general form).

The integrator reads a profile as a kernel row (:meth:`SpeedProfile.kernel_row`) evaluated by
the compiled :func:`profile_at`; the methods of :class:`SpeedProfile` call the same compiled
function, so the angle of a keyphasor and the angle the rotor turned through are the same bits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._jit import jit
from ._validation import as_float_array

#: Profile kinds and their kernel codes.
PROFILE_KINDS = {"constant": 0, "linear": 1, "exponential": 2}
KIND_CONSTANT, KIND_LINEAR, KIND_EXPONENTIAL = 0, 1, 2
#: Column layout of a kernel profile row.
PROFILE_FIELDS = ("kind", "omega_start", "omega_end", "ramp_s", "tau_s", "t_start")
(PR_KIND, PR_W0, PR_W1, PR_RAMP, PR_TAU, PR_T0) = range(len(PROFILE_FIELDS))
N_PROFILE = len(PROFILE_FIELDS)


@jit
def profile_at(row, t):
    """Speed (rad/s), angular acceleration (rad/s^2) and shaft angle (rad) of the kernel
    profile ``row`` at the integrator's time ``t`` (s).

    The profile starts at ``t = row[PR_T0]``; up to it the rotor turns at ``omega_0`` with the
    angle ``omega_0 t`` (the angle of a steady record), after it the angle continues from
    ``omega_0 t_start`` by the profile's closed-form integral.  The acceleration of a ramp
    acts on ``(t_start, t_start + T]``.  A constant row gives exactly
    ``(omega_0, 0, omega_0 t)``.
    """
    kind = int(row[PR_KIND])
    w0 = row[PR_W0]
    t0 = row[PR_T0]
    if kind == KIND_CONSTANT or t <= t0:
        return w0, 0.0, w0 * t
    base = w0 * t0
    u = t - t0
    if kind == KIND_LINEAR:
        w1 = row[PR_W1]
        ramp = row[PR_RAMP]
        a = (w1 - w0) / ramp
        if u <= ramp:
            return w0 + a * u, a, base + u * (w0 + 0.5 * a * u)
        return w1, 0.0, base + 0.5 * (w0 + w1) * ramp + w1 * (u - ramp)
    tau = row[PR_TAU]
    decay = math.exp(-u / tau)
    w = w0 * decay
    return w, -w / tau, base - w0 * tau * math.expm1(-u / tau)


@jit
def _profile_arrays(row, t, omega, alpha, phi):
    for i in range(t.shape[0]):
        omega[i], alpha[i], phi[i] = profile_at(row, t[i])


def evaluate_row(row: np.ndarray, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``omega, alpha, phi`` (each shaped like ``t``) of a kernel profile row at times ``t``
    (s, the integrator's clock), via the compiled :func:`profile_at`.

    Examples
    --------
    >>> row = linear_ramp(100.0, 200.0, 2.0).kernel_row()
    >>> w, a, phi = evaluate_row(row, [0.0, 1.0, 2.0, 3.0])
    >>> w.tolist(), a.tolist(), phi.tolist()
    ([100.0, 150.0, 200.0, 200.0], [0.0, 50.0, 50.0, 0.0], [0.0, 125.0, 300.0, 500.0])
    """
    row = np.ascontiguousarray(row, dtype=np.float64)
    if row.shape != (N_PROFILE,):
        raise ValueError(f"row must have shape ({N_PROFILE},), got {row.shape}")
    tt = as_float_array("t", t)
    flat = np.ascontiguousarray(tt.ravel())
    omega, alpha, phi = (np.empty_like(flat) for _ in range(3))
    _profile_arrays(row, flat, omega, alpha, phi)
    return omega.reshape(tt.shape), alpha.reshape(tt.shape), phi.reshape(tt.shape)


def _positive(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} must be a number") from None
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name}={value!r} must be a finite positive number")
    return v


@dataclass(frozen=True)
class SpeedProfile:
    """A speed profile; make one with :func:`constant_speed`, :func:`linear_ramp` or
    :func:`exponential_coast_down`.

    Attributes
    ----------
    kind : str
        ``"constant"``, ``"linear"`` or ``"exponential"``.
    omega_start, omega_end : float
        Speeds (rad/s) at the start and at the end of ``duration_s``.
    duration_s : float
        Length of the profile (s): the ramp time, or the time an exponential coast-down takes
        from ``omega_start`` to ``omega_end``.
    tau_s : float
        Time constant (s) of an exponential coast-down (``inf`` otherwise).
    """

    kind: str
    omega_start: float
    omega_end: float
    duration_s: float
    tau_s: float = math.inf

    def __post_init__(self) -> None:
        if self.kind not in PROFILE_KINDS:
            raise ValueError(f"kind={self.kind!r} is unknown; valid: {', '.join(PROFILE_KINDS)}")
        for name in ("omega_start", "omega_end", "duration_s"):
            _positive(name, getattr(self, name))
        if self.kind == "exponential":
            _positive("tau_s", self.tau_s)
        # the fields must describe one profile: the speed at duration_s is omega_end
        w0, w1 = float(self.omega_start), float(self.omega_end)
        if self.kind == "constant" and w0 != w1:
            raise ValueError(f"a constant profile has omega_start == omega_end, got {w0!r} and "
                             f"{w1!r}")
        if self.kind == "linear" and w0 == w1:
            raise ValueError(f"a linear ramp needs omega_start != omega_end (both {w0!r}); use "
                             "constant_speed")
        if self.kind == "exponential":
            if not w0 > w1:
                raise ValueError(f"an exponential coast-down needs omega_start > omega_end, got "
                                 f"{w0!r} and {w1!r}")
            expected = float(self.tau_s) * math.log(w0 / w1)
            if not math.isclose(float(self.duration_s), expected, rel_tol=1e-9):
                raise ValueError(f"duration_s={self.duration_s!r} must be tau_s ln(omega_start / "
                                 f"omega_end) = {expected!r} s: the time the coast-down takes "
                                 "to reach omega_end")

    @property
    def omega_min(self) -> float:
        """Lowest speed (rad/s) of the profile."""
        return min(self.omega_start, self.omega_end)

    @property
    def omega_max(self) -> float:
        """Highest speed (rad/s) of the profile."""
        return max(self.omega_start, self.omega_end)

    def kernel_row(self, t_start: float = 0.0) -> np.ndarray:
        """Row of shape ``(N_PROFILE,)`` for the integrator, the profile starting at its time
        ``t_start`` (s)."""
        t_start = float(t_start)
        if not math.isfinite(t_start):
            raise ValueError(f"t_start={t_start} must be finite")
        row = np.zeros(N_PROFILE)
        row[PR_KIND] = PROFILE_KINDS[self.kind]
        row[PR_W0], row[PR_W1] = self.omega_start, self.omega_end
        row[PR_RAMP] = self.duration_s
        row[PR_TAU] = self.tau_s if self.kind == "exponential" else 1.0
        row[PR_T0] = t_start
        return row

    def _eval(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        w, a, phi = evaluate_row(self.kernel_row(), t)
        return w, a, phi

    def omega(self, t: ArrayLike) -> np.ndarray:
        """Spin speed (rad/s) at the times ``t`` (s) since the start, shaped like ``t``."""
        return self._eval(t)[0]

    def alpha(self, t: ArrayLike) -> np.ndarray:
        """Angular acceleration ``d omega / dt`` (rad/s^2) at the times ``t`` (s)."""
        return self._eval(t)[1]

    def angle(self, t: ArrayLike) -> np.ndarray:
        """Shaft angle ``phi(t) = int_0^t omega`` (rad) at the times ``t`` (s); ``omega_0 t``
        before the start."""
        return self._eval(t)[2]


def constant_speed(omega: float, duration_s: float) -> SpeedProfile:
    """Constant speed ``omega`` (rad/s) for ``duration_s`` (s).

    Parameters
    ----------
    omega : float
        Spin speed (rad/s), > 0.
    duration_s : float
        Length (s), > 0.

    Returns
    -------
    SpeedProfile

    Examples
    --------
    >>> p = constant_speed(100.0, 1.0)
    >>> p.omega([0.0, 0.5]).tolist(), p.angle(0.5).item()
    ([100.0, 100.0], 50.0)
    """
    omega = _positive("omega", omega)
    return SpeedProfile("constant", omega, omega, _positive("duration_s", duration_s))


def linear_ramp(omega_from: float, omega_to: float, ramp_s: float) -> SpeedProfile:
    """Linear ramp from ``omega_from`` to ``omega_to`` (rad/s) in ``ramp_s`` (s): a run-up
    if ``omega_to > omega_from``, a coast-down otherwise.

    Parameters
    ----------
    omega_from, omega_to : float
        Start and end speeds (rad/s), > 0 and different.
    ramp_s : float
        Ramp time (s), > 0.

    Returns
    -------
    SpeedProfile

    Examples
    --------
    >>> p = linear_ramp(100.0, 300.0, 4.0)
    >>> p.alpha(1.0).item(), p.omega(2.0).item(), p.angle(4.0).item()   # 0.5 (w0 + w1) T
    (50.0, 200.0, 800.0)
    """
    w0 = _positive("omega_from", omega_from)
    w1 = _positive("omega_to", omega_to)
    if w0 == w1:
        raise ValueError(f"omega_from={w0:g} equals omega_to: use constant_speed")
    return SpeedProfile("linear", w0, w1, _positive("ramp_s", ramp_s))


def exponential_coast_down(omega_from: float, omega_to: float, tau_s: float) -> SpeedProfile:
    """Exponential coast-down ``omega = omega_from exp(-t / tau_s)`` until the speed reaches
    ``omega_to``, i.e. for ``tau_s ln(omega_from / omega_to)`` seconds.

    Parameters
    ----------
    omega_from, omega_to : float
        Start and end speeds (rad/s), ``omega_from > omega_to > 0``.
    tau_s : float
        Time constant (s), > 0.

    Returns
    -------
    SpeedProfile

    Examples
    --------
    >>> p = exponential_coast_down(400.0, 100.0, 2.0)
    >>> round(p.duration_s, 6), round(p.omega(p.duration_s).item(), 9)   # 2 ln 4
    (2.772589, 100.0)
    >>> round(p.angle(p.duration_s).item(), 9)            # tau (w0 - w1)
    600.0
    """
    w0 = _positive("omega_from", omega_from)
    w1 = _positive("omega_to", omega_to)
    tau = _positive("tau_s", tau_s)
    if not w0 > w1:
        raise ValueError(f"omega_from={w0:g} must exceed omega_to={w1:g} for a coast-down")
    return SpeedProfile("exponential", w0, w1, tau * math.log(w0 / w1), tau)


def batch_duration(profiles: list[SpeedProfile], n_records: int, fs: float) -> float:
    """The one ``duration_s`` of a batch's profiles (s), after checking them: one
    :class:`SpeedProfile` per record (``n_records``), equal durations (to rounding: the
    exponential coast-downs of one dataset last ``tau ln(w0 / w1)``), at least 16 samples at
    ``fs``.  ``ValueError`` (one line) otherwise.

    Examples
    --------
    >>> batch_duration([linear_ramp(100.0, 200.0, 2.0)] * 2, 2, 1000.0)
    2.0
    """
    if not isinstance(profiles, list | tuple) or len(profiles) != n_records:
        raise ValueError(f"profiles must be a list of one SpeedProfile per record "
                         f"({n_records}), got {type(profiles).__name__}")
    for profile in profiles:
        if not isinstance(profile, SpeedProfile):
            raise ValueError(f"profile must be a SpeedProfile, got {type(profile).__name__}")
    if not (isinstance(fs, (int, float)) and math.isfinite(fs) and fs > 0):
        raise ValueError(f"fs={fs!r} must be a positive number of Hz")
    duration = profiles[0].duration_s
    if any(not math.isclose(p.duration_s, duration, rel_tol=1e-9) for p in profiles):
        raise ValueError("every profile of a batch must last the same duration_s")
    if duration * fs < 16:
        raise ValueError(f"the profile's {duration:g} s must give at least 16 samples "
                         f"at fs={fs:g}")
    return duration
