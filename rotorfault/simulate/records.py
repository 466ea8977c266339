"""Describe records physically and simulate them: the Python API of the simulation stage."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import model as m
from .build import parameter_row, static_state
from .fluid import FLUIDS, Fluid, get_fluid
from .integrate import PASSBAND_FRACTION, STATUS_NAMES, integrate_batch, plan_steps
from .linear import stable_time_step
from .motion import classify_motion, poincare_drift
from .parameters import validate_record
from .presets import get_preset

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
        the first sample; the shaft angle there is ``omega t0``), ``dt_s`` and ``q``.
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


def simulate_records(records: list[dict[str, Any]], *, fs: float = 10_000.0,
                     duration_s: float = 1.0) -> SimulationResult:
    """Integrate records (as from :func:`make_record`) to steady state and sample them.

    Parameters
    ----------
    records : list of dict
        Record descriptions.
    fs : float, default 10000
        Sensor sample rate (Hz).
    duration_s : float, default 1.0
        Kept length of each record (s), after each record's ``transient_s``.

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> res = simulate_records([make_record("lab", speed_rpm=1800, unbalance_e=5e-6)],
    ...                        duration_s=0.5)
    >>> res.signals.shape, res.facts[0]["status"], res.facts[0]["motion"]
    ((1, 5, 5000), 'ok', 'P1')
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
    state0 = np.stack([static_state(p) for p in params])
    oil = params[:, m.OIL] > 0.5
    max_dt = np.array([min(r["max_dt"], r["oil_film_max_dt"]) if o else r["max_dt"]
                       for r, o in zip(records, oil)])
    max_dt = np.minimum(max_dt, [stable_time_step(p) for p in params])
    plan = plan_steps(omega, fs, duration_s, [r["transient_s"] for r in records],
                      steps_per_rev=[r["steps_per_rev"] for r in records], max_dt=max_dt)
    res = integrate_batch(params, state0, plan)
    signals = res.signals[:, _DOF_OF_CHANNEL]
    facts = []
    for b in range(len(records)):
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
            "omega": float(omega[b]),
            "dt_s": float(plan.dt[b]),
            "q": int(plan.q[b]),
        })
    return SimulationResult(signals=signals, fs=float(fs), facts=facts, poincare=res.poincare)
