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
from .integrate import STATUS_NAMES, integrate_batch
from .linear import stable_time_step
from .records import (
    _DOF_OF_CHANNEL,
    CHANNELS,
    KEYPHASOR_PULSE,
    check_sample_rate,
    keyphasor_from_angle,
    warm_settle_time,
)
from .speed_profile import SpeedProfile, batch_duration, evaluate_row
from .step_plan import plan_steps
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
    return simulate_run_ups([record], [profile], fs=fs, warm_start=warm_start)[0]


def simulate_run_ups(records: list[dict[str, Any]], profiles: list[SpeedProfile], *,
                     fs: float = 10_000.0, warm_start: bool = True,
                     highest_order: float = 10.0) -> list[RunUpResult]:
    """Integrate several records, each under its own speed profile, in one kernel call.

    Each record gets the same integration as :func:`simulate_run_up` alone (its own step,
    settling and start), so its result does not depend on the batch.

    Parameters
    ----------
    records : list of dict
        Record descriptions (:func:`~rotorfault.simulate.records.make_record`).
    profiles : list of SpeedProfile
        One per record, all of the same ``duration_s`` (one sample count per batch).
    fs : float, default 10000
        Sensor sample rate (Hz).
    warm_start : bool, default True
        As in :func:`simulate_run_up`.
    highest_order : float, default 10
        Shaft order that must lie in the anti-alias passband at every profile's top speed
        (:func:`~rotorfault.simulate.records.check_sample_rate`).

    Returns
    -------
    list of RunUpResult
        In the order of ``records``.

    Examples
    --------
    >>> from rotorfault.simulate import make_record
    >>> from rotorfault.simulate.speed_profile import linear_ramp
    >>> recs = [make_record("lab", omega=200.0, unbalance_e=e, transient_s=0.5)
    ...         for e in (5e-6, 10e-6)]
    >>> out = simulate_run_ups(recs, [linear_ramp(200.0, 250.0, 0.5)] * 2, fs=5000.0)
    >>> [r.facts["status"] for r in out], out[0].signals.shape
    (['ok', 'ok'], (5, 2500))
    """
    if not isinstance(records, list | tuple) or not records:
        raise ValueError("records must be a non-empty list of record mappings")
    for record in records:
        if not isinstance(record, dict):
            raise ValueError("record must be a record mapping from make_record")
    duration = batch_duration(profiles, len(records), fs)
    if not (isinstance(highest_order, (int, float)) and math.isfinite(highest_order)
            and highest_order > 0):
        raise ValueError(f"highest_order={highest_order!r} must be a positive number")
    for record, profile in zip(records, profiles):
        check_profile_speeds(record, profile)
        check_sample_rate(profile.omega_max, fs, highest_order)
    params, starts, state0, rows, t0s, t_starts, warms = [], [], [], [], [], [], []
    max_dts, transients, settles, sprs, tops = [], [], [], [], []
    for record, profile in zip(records, profiles):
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
        params.append(p)
        starts.append(start)
        warms.append(warm)
        max_dts.append(max_dt)
        transients.append(transient)
        settles.append(warm_settle_time(start, transient) if warm else transient)
        sprs.append(float(rec["steps_per_rev"]))
        tops.append(profile.omega_max)
    plan = plan_steps(np.array(tops), fs, duration, np.array(transients),
                      steps_per_rev=np.array(sprs), max_dt=np.array(max_dts),
                      settle_s=np.array(settles))
    for b, profile in enumerate(profiles):
        t_start = float(plan.t_start[b])
        state0.append(starts[b].state(t_start) if warms[b] else starts[b].static)
        t0 = float(plan.n_transient[b] * plan.dt[b])
        rows.append(profile.kernel_row(t0))
        t0s.append(t0)
        t_starts.append(t_start)
    res = integrate_batch(np.stack(params), np.stack(state0), plan, profiles=np.stack(rows))
    t_rel = np.arange(plan.n_out) / plan.fs
    out = []
    for b, profile in enumerate(profiles):
        omega, _, angle = evaluate_row(rows[b], t0s[b] + t_rel)
        facts = {
            "status": STATUS_NAMES[res.status[b]],
            "contact_fraction": float(res.contact_fraction[b]),
            "liftoff_fraction": float(res.liftoff_fraction[b]),
            "max_eccentricity": float(res.max_eccentricity[b]),
            "max_penetration_m": float(res.max_penetration[b]),
            "max_displacement_m": float(res.max_displacement[b]),
            "t0_s": t0s[b],
            "warm_start": warms[b],
            "settle_s": t0s[b] - t_starts[b],
            "dt_s": float(plan.dt[b]),
            "q": int(plan.q[b]),
        }
        out.append(RunUpResult(t=t_rel.copy(), signals=res.signals[b, _DOF_OF_CHANNEL], omega=omega,
                               angle=angle, fs=plan.fs, profile=profile, facts=facts))
    return out
