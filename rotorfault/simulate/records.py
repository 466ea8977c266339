"""Describe records physically and simulate them: the Python API of the simulation stage."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import model as m
from .build import parameter_row
from .fluid import FLUIDS, Fluid, get_fluid
from .integrate import STATUS_NAMES, integrate_batch
from .motion import classify_motion, poincare_drift
from .parameters import validate_record
from .presets import get_preset
from .step_plan import PASSBAND_FRACTION, plan_steps
from .warm_start import LinearStart, linear_start

#: Stored signal channels, in storage order (metres, bearing-centre-line frame).
CHANNELS = ("disk_x", "disk_y", "journal_x", "journal_y", "housing_y")
_DOF_OF_CHANNEL = [m.DOF_NAMES.index(c) for c in CHANNELS]


#: Width of the keyphasor pulse as a fraction of a revolution (10 degrees).
KEYPHASOR_PULSE = 1.0 / 36.0


def keyphasor_signal(omega: float, t0: float, n_samples: int, fs: float, *,
                     pulse_fraction: float = KEYPHASOR_PULSE) -> np.ndarray:
    """Once-per-revolution keyphasor: 1 during the first ``pulse_fraction`` of each revolution
    of the shaft angle ``omega t`` (reference mark at angle 0), else 0.

    Parameters
    ----------
    omega : float
        Spin speed (rad/s), > 0.
    t0 : float
        Time (s) of the first sample (``SimulationResult.facts[i]["t0_s"]``).
    n_samples : int
        Number of samples.
    fs : float
        Sample rate (Hz).
    pulse_fraction : float
        Pulse width as a fraction of a revolution, in (0, 1).

    Returns
    -------
    keyphasor : ndarray of shape (n_samples,)

    Examples
    --------
    >>> kp = keyphasor_signal(2 * np.pi * 10.0, 0.0, 1000, 1000.0)
    >>> int((np.diff(kp) > 0).sum())   # 10 rev/s for 1 s: 10 pulses, the first at t = 0
    9
    >>> kp[:4].tolist()                 # 100 samples per revolution, 10 degrees high
    [1.0, 1.0, 1.0, 0.0]
    """
    if not (np.isfinite(omega) and omega > 0 and np.isfinite(fs) and fs > 0):
        raise ValueError(f"omega={omega} and fs={fs} must be positive")
    if not 0 < pulse_fraction < 1:
        raise ValueError(f"pulse_fraction={pulse_fraction} must lie in (0, 1)")
    if int(n_samples) != n_samples or n_samples < 0:
        raise ValueError(f"n_samples={n_samples} must be a non-negative integer")
    angle = omega * (t0 + np.arange(int(n_samples)) / fs)
    return (np.mod(angle, 2 * np.pi) < 2 * np.pi * pulse_fraction).astype(np.float64)


def keyphasor_from_angle(angle: np.ndarray, *, pulse_fraction: float = KEYPHASOR_PULSE
                         ) -> np.ndarray:
    """Once-per-revolution keyphasor from the shaft angle of each sample (rad, the integrated
    angle of a run-up or coast-down, :mod:`~rotorfault.simulate.speed_profile`): 1 during the
    first ``pulse_fraction`` of each revolution (reference mark at angle 0), and on the first
    sample of every revolution, so that a revolution shorter than a pulse's worth of samples
    still has its pulse; else 0.  For a constant speed and a pulse of at least one sample it is
    :func:`keyphasor_signal`.

    Parameters
    ----------
    angle : ndarray of shape (n_samples,)
        Shaft angle (rad), non-decreasing, at most half a revolution per sample.
    pulse_fraction : float
        Pulse width as a fraction of a revolution, in (0, 1).

    Returns
    -------
    keyphasor : ndarray of shape (n_samples,)

    Examples
    --------
    >>> t = np.arange(1000) / 1000.0
    >>> kp = keyphasor_from_angle(2 * np.pi * (5.0 * t + 5.0 * t**2))   # 5 -> 15 rev/s
    >>> int((np.diff(kp) > 0).sum()) + 1                                 # 10 revolutions
    10
    """
    if not 0 < pulse_fraction < 1:
        raise ValueError(f"pulse_fraction={pulse_fraction} must lie in (0, 1)")
    angle = np.asarray(angle, dtype=np.float64)
    if angle.ndim != 1 or not np.all(np.isfinite(angle)):
        raise ValueError("angle must be a finite 1-D array (rad)")
    step = np.diff(angle)
    if np.any(step < 0) or np.any(step > np.pi):
        raise ValueError("angle must be non-decreasing by at most half a revolution per sample "
                         "(raise the sample rate)")
    within = np.mod(angle, 2 * np.pi)
    rev = np.round((angle - within) / (2 * np.pi))     # the revolution np.mod counted
    first = np.zeros(angle.shape, dtype=bool)
    first[1:] = rev[1:] > rev[:-1]
    high = (within < 2 * np.pi * pulse_fraction) | first
    return high.astype(np.float64)


def make_record(preset: str = "lab", *, omega: float | None = None,
                speed_rpm: float | None = None, crack: bool = False, rub: bool = False,
                looseness: bool = False, fluid: str | Fluid | None = None,
                **overrides: Any) -> dict[str, Any]:
    """Full, validated physical description of one record.

    Parameters
    ----------
    preset : str
        Rotor preset supplying every default (``"seed001"``, ``"lab"``).
    omega, speed_rpm : float
        Spin speed in rad/s or rev/min (give exactly one).
    crack, rub, looseness : bool
        Switch the fault on, with the preset's severity unless overridden (e.g.
        ``crack_depth=0.3``, ``rub_clearance=90e-6``, ``loose_gap=20e-6``).
    fluid : str or Fluid, optional
        Immerse the disk in this liquid (``"water"``, ``"oil"``, ``"glycerol"`` or a
        :class:`~rotorfault.simulate.fluid.Fluid`); None runs dry.
    **overrides
        Any parameter of :data:`~rotorfault.simulate.parameters.PARAMETERS` (SI units).

    Returns
    -------
    record : dict
        Flat mapping accepted by :func:`simulate_records`.

    Examples
    --------
    >>> rec = make_record("lab", speed_rpm=3000, crack=True, crack_depth=0.4)
    >>> round(rec["omega"], 2), rec["crack_depth"], rec["rub"]
    (314.16, 0.4, False)
    """
    if (omega is None) == (speed_rpm is None):
        raise ValueError("give exactly one of omega (rad/s) or speed_rpm")
    if omega is None:
        omega = float(speed_rpm) * 2.0 * math.pi / 60.0
    base = dict(get_preset(preset).values)
    record: dict[str, Any] = {**base, "preset": preset, "omega": omega, "rub": bool(rub),
                              "looseness": bool(looseness), "fluid": fluid is not None}
    if fluid is not None:
        liquid = fluid if isinstance(fluid, Fluid) else get_fluid(fluid)
        record.update(fluid_name=liquid.name, fluid_density=liquid.density,
                      fluid_viscosity=liquid.kinematic_viscosity)
    else:
        record.update(fluid_name="none", fluid_density=FLUIDS["water"].density,
                      fluid_viscosity=FLUIDS["water"].kinematic_viscosity)
    record.update(overrides)
    if not crack:
        record["crack_depth"] = 0.0
    return validate_record(record, where="record")


@dataclass
class SimulationResult:
    """Signals and derived facts of simulated records.

    Attributes
    ----------
    signals : ndarray of shape (B, 5, n_samples)
        Positions (m) in :data:`CHANNELS` order, bearing-centre-line frame; NaN where flagged.
    fs : float
        Sample rate (Hz).
    facts : list of dict
        Per record: ``status`` (``"ok"`` or the flag reason), ``motion`` (P1, P2, ...,
        quasi-periodic), ``poincare_dispersion``, ``poincare_drift`` (settling: small when the
        transient is gone), ``contact_fraction``, ``liftoff_fraction``,
        ``max_eccentricity``, ``max_penetration_m``, ``max_displacement_m``, ``t0_s`` (time of
        the first sample; the shaft angle there is ``omega t0``), ``warm_start`` (started
        from the linearised steady state, else at rest), ``settle_s`` (time integrated
        before ``t0_s``), ``dt_s`` and ``q``.
    poincare : ndarray of shape (B, n_rev, 4)
        Once-per-revolution samples of ``x1, y1, x2, y2`` (m).
    """

    signals: np.ndarray
    fs: float
    facts: list[dict[str, Any]]
    poincare: np.ndarray

    def keyphasor(self, index: int) -> np.ndarray:
        """Keyphasor of record ``index`` (see :func:`keyphasor_signal`), shape
        ``(n_samples,)``."""
        omega = self.facts[index]["omega"]
        return keyphasor_signal(omega, self.facts[index]["t0_s"], self.signals.shape[-1],
                                self.fs)

    def channel(self, name: str) -> np.ndarray:
        """Signals of one channel, shape ``(B, n_samples)``."""
        if name not in CHANNELS:
            raise ValueError(f"unknown channel {name!r}; valid: {', '.join(CHANNELS)}")
        return self.signals[:, CHANNELS.index(name)]


def check_sample_rate(omega_max: float, fs: float, highest_order: float = 10.0) -> None:
    """Raise ``ValueError`` unless the ``highest_order`` line of the fastest record lies in the
    flat passband (``0.38 fs``) of the anti-alias filter.

    Examples
    --------
    >>> check_sample_rate(1500.0, 10_000.0)          # 10X = 2387 Hz < 3800 Hz: fine
    >>> check_sample_rate(1500.0, 5_000.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: fs_hz=5000 is too low: the 10X line of the fastest record (2387 Hz) must ...
    """
    f_line = highest_order * omega_max / (2.0 * math.pi)
    if f_line > PASSBAND_FRACTION * fs:
        raise ValueError(
            f"fs_hz={fs:g} is too low: the {highest_order:g}X line of the fastest record "
            f"({f_line:.0f} Hz) must lie below {PASSBAND_FRACTION:g} fs; use fs_hz >= "
            f"{math.ceil(f_line / PASSBAND_FRACTION)}")


#: Settling time of a warm-started record: this many e-folds of the slowest mode of its
#: linearised rotor (what the linear model leaves out, crack, lift-off, the film's
#: nonlinearity, decays with the same damping), but at most its ``transient_s``.
WARM_EFOLDS = 5.0
#: ... and at least this many revolutions.
WARM_MIN_REVOLUTIONS = 2.0
#: Settling check of :func:`simulate_records`: a warm-started record whose Poincare drift (the
#: distance between the means of the first and last thirds of its once-per-revolution disk
#: samples over its orbit size, :func:`~rotorfault.simulate.motion.poincare_drift`) exceeds
#: this has not settled and is integrated again, settling for longer.  Settled periodic
#: records drift by 1e-5 or less; after 5 e-folds almost every warm-started record of the
#: default run drifts below 5e-4 and agrees with its start from rest within 1 % in 1X/2X,
#: while records still ringing down drift by 1e-3 to 1e-1 (their 2X off by up to some 20
#: times their drift).
SETTLE_DRIFT = 1e-3
#: Each retry multiplies the settling time of an unsettled record by this factor ...
SETTLE_FACTOR = 4.0
#: ... at most this many times, a second time only if the first retry at least halved the
#: drift (a record that is not periodic, e.g. quasi-periodic, drifts whatever its transient).
SETTLE_RETRIES = 2


def simulate_records(records: list[dict[str, Any]], *, fs: float = 10_000.0,
                     duration_s: float = 1.0, warm_start: bool = True,
                     settle: bool = True) -> SimulationResult:
    """Integrate records (as from :func:`make_record`) to steady state and sample them.

    The kept window of each record starts at its ``transient_s``.  A record whose linear 1X
    orbit stays clear of the stator and of the oil film's wall
    (:class:`~rotorfault.simulate.warm_start.LinearStart`) starts from its linearised steady
    state (static equilibrium plus the 1X unbalance response of the linearised rotor), so
    it only has to settle what the linear model leaves out: it is integrated from
    ``transient_s - settle`` with ``settle`` = :data:`WARM_EFOLDS` e-folds of its slowest
    linear mode (at least :data:`WARM_MIN_REVOLUTIONS` revolutions, at most ``transient_s``).
    If its Poincare samples still drift (``poincare_drift > SETTLE_DRIFT``) it is integrated
    again settling :data:`SETTLE_FACTOR` times as long (from before ``t = 0`` if need be),
    up to :data:`SETTLE_RETRIES` times while the drift keeps falling.  Every other record
    starts from its static equilibrium at rest at ``t = 0``, as before (bit for bit): where
    the linear orbit reaches the stator or the film's wall the steady motion depends on how
    the record started (physics.md 11.5).  A record's result depends only on the record,
    never on its batch.

    Parameters
    ----------
    records : list of dict
        Record descriptions.
    fs : float, default 10000
        Sensor sample rate (Hz).
    duration_s : float, default 1.0
        Kept length of each record (s), after each record's ``transient_s``.
    warm_start : bool, default True
        Use the warm start where it applies; False starts every record at rest.
    settle : bool, default True
        Apply the settling check to warm-started records.

    Returns
    -------
    SimulationResult
        ``facts[i]["warm_start"]`` says how the record started, ``facts[i]["settle_s"]``
        how long it was integrated before the window (s).

    Examples
    --------
    >>> res = simulate_records([make_record("lab", speed_rpm=1800, unbalance_e=5e-6)],
    ...                        duration_s=0.5)
    >>> res.signals.shape, res.facts[0]["status"], res.facts[0]["motion"]
    ((1, 5, 5000), 'ok', 'P1')
    >>> res.facts[0]["warm_start"], res.facts[0]["t0_s"], round(res.facts[0]["settle_s"], 3)
    (True, 2.5, 0.643)
    """
    if not records:
        raise ValueError("records is empty")
    if not (math.isfinite(fs) and fs > 0):
        raise ValueError(f"fs={fs} must be a positive number of Hz")
    if not (math.isfinite(duration_s) and duration_s * fs >= 16):
        raise ValueError(f"duration_s={duration_s} must give at least 16 samples at fs={fs:g}")
    params = np.stack([parameter_row(r) for r in records])
    omega = params[:, m.OMEGA]
    if np.any(omega <= 0):
        raise ValueError("every record needs omega > 0")
    check_sample_rate(float(omega.max()), fs)
    starts = [linear_start(p) for p in params]
    oil = params[:, m.OIL] > 0.5
    max_dt = np.array([min(r["max_dt"], r["oil_film_max_dt"]) if o else r["max_dt"]
                       for r, o in zip(records, oil)])
    max_dt = np.minimum(max_dt, [ls.max_dt for ls in starts])
    transient = np.array([float(r["transient_s"]) for r in records])
    spr = np.array([float(r["steps_per_rev"]) for r in records])
    warm = np.array([warm_start and ls.clear for ls in starts])
    settle_s = transient.copy()
    for b in np.flatnonzero(warm):
        settle_s[b] = warm_settle_time(starts[b], transient[b])
    signals, poincare, facts = _simulate(params, starts, warm, transient, settle_s, spr,
                                         max_dt, fs, duration_s)
    drift0 = np.full(len(records), np.inf)         # drift before the latest retry
    for retry in range(1, SETTLE_RETRIES + 1 if settle else 1):
        slow = unsettled(facts, drift0, eligible=warm)
        if not slow:
            break
        drift0[slow] = [facts[b]["poincare_drift"] for b in slow]
        again = _simulate(params[slow], [starts[b] for b in slow], warm[slow],
                          transient[slow], settle_s[slow] * SETTLE_FACTOR**retry, spr[slow],
                          max_dt[slow], fs, duration_s)
        n_rev = min(poincare.shape[1], again[1].shape[1])
        for j, b in enumerate(slow):
            signals[b] = again[0][j]
            poincare[b] = np.nan
            poincare[b, :n_rev] = again[1][j, :n_rev]
            facts[b] = again[2][j]
    return SimulationResult(signals=signals, fs=float(fs), facts=facts, poincare=poincare)


def efold_settle_time(decay_rate: float, omega: float) -> float:
    """:data:`WARM_EFOLDS` e-folds (s) of a mode decaying at ``decay_rate`` (1/s), at least
    :data:`WARM_MIN_REVOLUTIONS` revolutions at ``omega`` (rad/s); ``inf`` where the slowest
    mode does not decay (``decay_rate <= 0``).

    Examples
    --------
    >>> round(efold_settle_time(7.8, 188.5), 3), round(efold_settle_time(1000.0, 188.5), 4)
    (0.641, 0.0667)
    """
    if not (math.isfinite(omega) and omega > 0):
        raise ValueError(f"omega={omega} must be > 0 rad/s")
    if math.isnan(decay_rate):
        raise ValueError("decay_rate is NaN")
    t = WARM_EFOLDS / decay_rate if decay_rate > 0 else math.inf
    return float(max(t, WARM_MIN_REVOLUTIONS * 2.0 * math.pi / omega))


def warm_settle_time(start: LinearStart, transient_s: float) -> float:
    """Settling time (s) of a warm-started record: :data:`WARM_EFOLDS` e-folds of its slowest
    linear mode, at least :data:`WARM_MIN_REVOLUTIONS` revolutions, at most ``transient_s``.

    Examples
    --------
    >>> from rotorfault.simulate.build import parameter_row
    >>> from rotorfault.simulate.warm_start import linear_start
    >>> ls = linear_start(parameter_row(make_record("lab", speed_rpm=1800)))
    >>> round(warm_settle_time(ls, 2.5), 3), warm_settle_time(ls, 0.3)   # 5 e-folds at 7.8 1/s
    (0.643, 0.3)
    """
    return float(min(efold_settle_time(start.decay_rate, start.omega), transient_s))


def unsettled(facts: list[dict[str, Any]], drift_before: np.ndarray,
              eligible: np.ndarray | None = None) -> list[int]:
    """Records to integrate again, settling longer: good records whose Poincare samples drift
    by more than :data:`SETTLE_DRIFT` and by less than half their drift before the latest
    retry (``drift_before``; ``inf`` before the first), so that a record that is not
    periodic (its drift does not fall) is not retried for ever.

    Examples
    --------
    >>> facts = [{"status": "ok", "poincare_drift": d} for d in (1e-5, 0.02, 0.02)]
    >>> unsettled(facts, np.array([np.inf, np.inf, 0.03]))
    [1]
    """
    ok = np.ones(len(facts), dtype=bool) if eligible is None else np.asarray(eligible, bool)
    return [b for b, f in enumerate(facts)
            if ok[b] and f["status"] == "ok" and f["poincare_drift"] > SETTLE_DRIFT
            and f["poincare_drift"] < 0.5 * drift_before[b]]


def _simulate(params: np.ndarray, starts: list[LinearStart], warm: np.ndarray,
              transient: np.ndarray, settle_s: np.ndarray, steps_per_rev: np.ndarray,
              max_dt: np.ndarray, fs: float, duration_s: float
              ) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    """One integration of a batch: signals ``(B, 5, n)``, Poincare samples and facts.
    Warm-started records settle ``settle_s`` before their window, the others start at rest
    at ``t = 0``."""
    omega = params[:, m.OMEGA]
    plan = plan_steps(omega, fs, duration_s, transient, steps_per_rev=steps_per_rev,
                      max_dt=max_dt, settle_s=np.where(warm, settle_s, transient))
    t_start = plan.t_start
    state0 = np.stack([ls.state(t) if w else ls.static
                       for ls, w, t in zip(starts, warm, t_start)])
    res = integrate_batch(params, state0, plan)
    signals = res.signals[:, _DOF_OF_CHANNEL]
    facts = []
    for b in range(len(params)):
        status = STATUS_NAMES[res.status[b]]
        motion, dispersion, drift = "unknown", float("nan"), float("nan")
        if status == "ok":
            scale = max(float(np.ptp(signals[b, 0]) + np.ptp(signals[b, 1])), 1e-12)
            pts = res.poincare[b, : res.n_poincare[b], 2:4]
            motion, dispersion = classify_motion(pts, scale)
            drift = poincare_drift(pts, scale)
        facts.append({
            "status": status,
            "motion": motion,
            "poincare_dispersion": dispersion,
            "poincare_drift": drift,
            "contact_fraction": float(res.contact_fraction[b]),
            "liftoff_fraction": float(res.liftoff_fraction[b]),
            "max_eccentricity": float(res.max_eccentricity[b]),
            "max_penetration_m": float(res.max_penetration[b]),
            "max_displacement_m": float(res.max_displacement[b]),
            "t0_s": float(res.t0[b]),
            "warm_start": bool(warm[b]),
            "settle_s": float(res.t0[b] - t_start[b]),
            "omega": float(omega[b]),
            "dt_s": float(plan.dt[b]),
            "q": int(plan.q[b]),
        })
    return signals, res.poincare, facts
