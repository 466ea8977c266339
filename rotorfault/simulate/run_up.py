"""Run-ups and coast-downs of a record: the rotor integrated under a speed profile.

The record first settles at the profile's start speed (its ``transient_s``, or less from the
warm start, as :func:`~rotorfault.simulate.records.simulate_records` does), then follows the
profile (:mod:`~rotorfault.simulate.speed_profile`) for the profile's duration; that part is
kept, anti-alias filtered and sampled at ``fs``.  The batched RK4 kernel of
:mod:`~rotorfault.simulate.integrate` does the integration with the same force laws: the shaft
angle is the profile's closed-form integral of the speed, the unbalance force includes the
angular-acceleration term, and the oil film, rub and fluid see the instantaneous speed.  A
constant profile gives exactly the steady record of ``simulate_records`` (same bits).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import brentq

from . import model as m
from .build import parameter_row, static_state
from .integrate import STATUS_NAMES, integrate_batch, plan_steps
from .linear import stable_time_step
from .records import (
    _DOF_OF_CHANNEL,
    CHANNELS,
    KEYPHASOR_PULSE,
    check_sample_rate,
    keyphasor_from_angle,
    warm_settle_time,
)
from .speed_profile import SpeedProfile, evaluate_row
from .warm_start import linear_start

#: Largest static journal eccentricity (oil film) at the lowest speed of a run-up: below the
#: speed where the film carries the weight at this eccentricity the journal runs within 12 %
#: of the clearance of the wall, too close to the 0.95 flag limit for any unbalance orbit
#: (``seed001``: about 185 rad/s, the bottom of seed 001's 200-2000 rad/s range).
MAX_STATIC_ECCENTRICITY = 0.88
#: Speeds at which the stable RK4 step is checked over a profile's range.
_STEP_CHECK_SPEEDS = 9


def _eccentricity_at(record: dict[str, Any], omega: float) -> float:
    p = parameter_row({**record, "omega": omega})
    s = static_state(p)
    return float(math.hypot(s[0], s[1] - s[4]) / p[m.OIL_C])


def min_supported_speed(record: dict[str, Any]) -> float:
    """Lowest spin speed (rad/s) a run-up of ``record`` may reach: where the static journal
    eccentricity in the oil film reaches :data:`MAX_STATIC_ECCENTRICITY`; 0 for linear
    supports (any positive speed).

    Parameters
    ----------
    record : dict
        Record description (:func:`~rotorfault.simulate.records.make_record`).

    Returns
    -------
    omega_min : float
        rad/s.

    Examples
    --------
    >>> from rotorfault.simulate import make_record
    >>> round(min_supported_speed(make_record("seed001", omega=500.0)))
    185
    >>> min_supported_speed(make_record("lab", omega=300.0))
    0.0
    """
    if not isinstance(record, dict) or "bearing_type" not in record:
        raise ValueError("record must be a record mapping from make_record")
    if record["bearing_type"] != "oil_film":
        return 0.0

    def gap(log_w: float) -> float:
        return _eccentricity_at(record, math.exp(log_w)) - MAX_STATIC_ECCENTRICITY

    lo, hi = math.log(1e-2), math.log(1e5)
    if gap(lo) <= 0.0:
        return 0.0
    if gap(hi) > 0.0:
        return math.inf
    return float(math.exp(brentq(gap, lo, hi, xtol=1e-10)))


def check_profile_speeds(record: dict[str, Any], profile: SpeedProfile) -> None:
    """Raise ``ValueError`` unless every speed of ``profile`` is one ``record`` supports
    (:func:`min_supported_speed`)."""
    low = min_supported_speed(record)
    if profile.omega_min < low:
        raise ValueError(
            f"the profile reaches {profile.omega_min:g} rad/s, below the {low:.0f} rad/s that "
            f"the {record.get('preset', 'record')}'s oil film supports (static eccentricity "
            f"{MAX_STATIC_ECCENTRICITY:g})")


@dataclass
class RunUpResult:
    """Signals of a run-up or coast-down.

    Attributes
    ----------
    t : ndarray of shape (n_samples,)
        Time since the start of the profile (s).
    signals : ndarray of shape (5, n_samples)
        Positions (m) in :data:`~rotorfault.simulate.records.CHANNELS` order, bearing-centre-line
        frame; NaN if the record was flagged.
    omega : ndarray of shape (n_samples,)
        Spin speed at each sample (rad/s).
    angle : ndarray of shape (n_samples,)
        Shaft angle at each sample (rad; the unbalance is at ``angle + unbalance_phase``, the
        keyphasor mark at ``angle = 0 mod 2 pi``).
    fs : float
        Sample rate (Hz).
    profile : SpeedProfile
    facts : dict
        ``status`` (``"ok"`` or the flag reason), ``contact_fraction``, ``liftoff_fraction``,
        ``max_eccentricity``, ``max_penetration_m``, ``max_displacement_m``, ``t0_s`` (the
        integrator's time of the first sample), ``warm_start``, ``settle_s``, ``dt_s``, ``q``.
    """

    t: np.ndarray
    signals: np.ndarray
    omega: np.ndarray
    angle: np.ndarray
    fs: float
    profile: SpeedProfile
    facts: dict[str, Any] = field(default_factory=dict)

    @property
    def speed_rpm(self) -> np.ndarray:
        """Spin speed at each sample (rev/min)."""
        return self.omega * (60.0 / (2.0 * math.pi))

    def keyphasor(self, *, pulse_fraction: float = KEYPHASOR_PULSE) -> np.ndarray:
        """Once-per-revolution keyphasor of the run-up (see
        :func:`~rotorfault.simulate.records.keyphasor_from_angle`), shape ``(n_samples,)``."""
        return keyphasor_from_angle(self.angle, pulse_fraction=pulse_fraction)

    def channel(self, name: str) -> np.ndarray:
        """Signal of one channel, shape ``(n_samples,)``."""
        if name not in CHANNELS:
            raise ValueError(f"unknown channel {name!r}; valid: {', '.join(CHANNELS)}")
        return self.signals[CHANNELS.index(name)]


def simulate_run_up(record: dict[str, Any], profile: SpeedProfile, *, fs: float = 10_000.0,
                    warm_start: bool = True) -> RunUpResult:
    """Integrate ``record`` under the speed ``profile`` and sample it.

    Parameters
    ----------
    record : dict
        Record description (:func:`~rotorfault.simulate.records.make_record`; its ``omega`` is
        replaced by the profile's start speed).
    profile : SpeedProfile
        From :func:`~rotorfault.simulate.speed_profile.linear_ramp`,
        :func:`~rotorfault.simulate.speed_profile.exponential_coast_down` or
        :func:`~rotorfault.simulate.speed_profile.constant_speed`; every speed must be one the
        record supports (:func:`min_supported_speed`).
    fs : float, default 10000
        Sensor sample rate (Hz); the 10X line of the highest speed must lie in the passband
        (:func:`~rotorfault.simulate.records.check_sample_rate`).
    warm_start : bool, default True
        Start from the linearised steady state at the start speed where it applies (as
        :func:`~rotorfault.simulate.records.simulate_records`), else at rest.

    Returns
    -------
    RunUpResult

    Examples
    --------
    >>> from rotorfault.simulate import make_record
    >>> from rotorfault.simulate.speed_profile import linear_ramp
    >>> rec = make_record("lab", omega=200.0, unbalance_e=5e-6, transient_s=0.5)
    >>> res = simulate_run_up(rec, linear_ramp(200.0, 250.0, 0.5), fs=5000.0)
    >>> res.signals.shape, res.facts["status"], res.speed_rpm[[0, -1]].round().tolist()
    ((5, 2500), 'ok', [1910.0, 2387.0])
    """
    if not isinstance(profile, SpeedProfile):
        raise ValueError(f"profile must be a SpeedProfile, got {type(profile).__name__}")
    if not isinstance(record, dict):
        raise ValueError("record must be a record mapping from make_record")
    if not (isinstance(fs, (int, float)) and math.isfinite(fs) and fs > 0):
        raise ValueError(f"fs={fs!r} must be a positive number of Hz")
    if profile.duration_s * fs < 16:
        raise ValueError(f"the profile's {profile.duration_s:g} s must give at least 16 samples "
                         f"at fs={fs:g}")
    check_profile_speeds(record, profile)
    check_sample_rate(profile.omega_max, fs)
    rec = {**record, "omega": profile.omega_start}
    p = parameter_row(rec)
    start = linear_start(p)
    oil = p[m.OIL] > 0.5
    max_dt = min(rec["max_dt"], rec["oil_film_max_dt"]) if oil else rec["max_dt"]
    max_dt = min(max_dt, start.max_dt)
    if profile.kind != "constant":
        for w in np.geomspace(profile.omega_min, profile.omega_max, _STEP_CHECK_SPEEDS):
            q = p.copy()
            q[m.OMEGA] = w
            max_dt = min(max_dt, stable_time_step(q))
    transient = float(rec["transient_s"])
    warm = bool(warm_start and start.clear)
    settle = warm_settle_time(start, transient) if warm else transient
    plan = plan_steps(np.array([profile.omega_max]), fs, profile.duration_s,
                      np.array([transient]), steps_per_rev=np.array([float(rec["steps_per_rev"])]),
                      max_dt=np.array([max_dt]), settle_s=np.array([settle]))
    t_start = float(plan.t_start[0])
    state0 = start.state(t_start) if warm else start.static
    t0 = float(plan.n_transient[0] * plan.dt[0])
    row = profile.kernel_row(t0)
    res = integrate_batch(p[None], state0[None], plan, profiles=row[None])
    n = plan.n_out
    t_rel = np.arange(n) / plan.fs
    omega, _, angle = evaluate_row(row, t0 + t_rel)
    facts = {
        "status": STATUS_NAMES[res.status[0]],
        "contact_fraction": float(res.contact_fraction[0]),
        "liftoff_fraction": float(res.liftoff_fraction[0]),
        "max_eccentricity": float(res.max_eccentricity[0]),
        "max_penetration_m": float(res.max_penetration[0]),
        "max_displacement_m": float(res.max_displacement[0]),
        "t0_s": t0,
        "warm_start": warm,
        "settle_s": t0 - t_start,
        "dt_s": float(plan.dt[0]),
        "q": int(plan.q[0]),
    }
    return RunUpResult(t=t_rel, signals=res.signals[0, _DOF_OF_CHANNEL], omega=omega,
                       angle=angle, fs=plan.fs, profile=profile, facts=facts)
