"""Simulate records of a described machine: the Python API for finite-element records.

:func:`simulate_machine_records` reduces each :class:`~.machine_reduction.MachineRecord`
(pseudo-modal basis up to the cut-off), starts it from its linearised steady state (static
equilibrium plus the 1X unbalance response), integrates it with the batched RK4 of
:mod:`.machine_integrate` and returns the probe signals with the same facts as the presets'
records (status, motion, settling, contact and lift-off fractions, crack breathing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from .integrate import STATUS_NAMES
from .linear import RK4_STABILITY_MARGIN
from .machine_description import MachineDescription
from .machine_integrate import (
    MACHINE_PARAM_NAMES,
    MS_CONTACT,
    MS_LIFTOFF,
    MS_MAX_DISP,
    MS_MAX_ECC,
    MS_MAX_PEN,
    MS_N_POINCARE,
    MS_OPEN_MEAN,
    MS_OPEN_SQ,
    MS_STATUS,
    integrate_machine_batch,
)
from .machine_reduction import MachineRecord, ReducedRecord, count_modes, reduce_record
from .motion import classify_motion, poincare_drift
from .records import check_sample_rate
from .step_plan import plan_steps

#: Integration defaults of machine records.
STEPS_PER_REV = 128
MAX_DT_S = 1e-4
TRANSIENT_S = 0.5
LIMIT_ECCENTRICITY = 0.95
LIMIT_DISPLACEMENT_M = 0.05


@dataclass
class MachineSimulationResult:
    """Probe signals and facts of simulated machine records.

    Attributes
    ----------
    signals : ndarray of shape (B, 2 n_probes, n_samples)
        ``x, y`` of each probe in description order (m, fixed frame from the bearing centre
        line); NaN where a record was flagged.
    channels : tuple of str
        ``"<probe>_x", "<probe>_y", ...``.
    fs : float
        Sample rate (Hz).
    facts : list of dict
        Per record, as :class:`~.records.SimulationResult` plus ``crack_open_mean`` and
        ``crack_breathing`` (standard deviation of the opening).
    """

    signals: np.ndarray
    channels: tuple[str, ...]
    fs: float
    facts: list[dict[str, Any]]

    def probe(self, name: str) -> np.ndarray:
        """``x, y`` of one probe, shape ``(B, 2, n_samples)``."""
        key = f"{name}_x"
        if key not in self.channels:
            probes = sorted({c.rsplit("_", 1)[0] for c in self.channels})
            raise ValueError(f"unknown probe {name!r}; valid: {', '.join(probes)}")
        i = self.channels.index(key)
        return self.signals[:, i:i + 2]


def _param_row(red_params: dict[str, float], rec: MachineRecord) -> np.ndarray:
    row = np.zeros(len(MACHINE_PARAM_NAMES))
    for k, v in red_params.items():
        row[MACHINE_PARAM_NAMES.index(k)] = v
    row[MACHINE_PARAM_NAMES.index("fluid_swirl")] = rec.fluid_swirl
    row[MACHINE_PARAM_NAMES.index("limit_eccentricity")] = LIMIT_ECCENTRICITY
    pen = rec.rub_clearance if rec.rub_clearance is not None else 1.0
    row[MACHINE_PARAM_NAMES.index("limit_penetration")] = pen
    row[MACHINE_PARAM_NAMES.index("limit_displacement")] = LIMIT_DISPLACEMENT_M
    return row


def reduce_records(machine: MachineDescription, records: list[MachineRecord], n_modes: int, *,
                   outputs: str = "probes", rate_speeds: list[tuple[float, ...]] | None = None
                   ) -> tuple[list[ReducedRecord], np.ndarray, np.ndarray]:
    """Reduced arrays, kernel parameter rows and the RK4-stable step of each record.

    ``rate_speeds`` (one tuple per record) are further speeds (rad/s) at which the record's
    linearised reduced model must stay within RK4's stability limit (a run-up's range); the
    step is the smallest.  ``outputs="rub"`` samples the rub node instead of the probes.
    """
    with threadpool_limits(limits=1, user_api="blas"):   # small dense problems: one thread
        reduced = [reduce_record(machine, r, n_modes) for r in records]
        rates = np.array([red.max_rate for red in reduced])
        for b, speeds in enumerate(rate_speeds or []):
            for w in speeds:
                if w != records[b].omega:
                    red_w = reduce_record(machine, replace(records[b], omega=float(w)), n_modes)
                    rates[b] = max(rates[b], red_w.max_rate)
    if outputs == "rub":
        for red in reduced:
            red.rows_probe = red.rows_rub[None].copy()
    params = np.stack([_param_row(red.params, r) for red, r in zip(reduced, records)])
    return reduced, params, RK4_STABILITY_MARGIN / rates


def machine_channels(machine: MachineDescription, outputs: str = "probes") -> tuple[str, ...]:
    """``"<probe>_x", "<probe>_y", ...`` of the sampled nodes (``"rub_x", "rub_y"``)."""
    names = [p.name for p in machine.probes] if outputs == "probes" else ["rub"]
    return tuple(f"{name}_{c}" for name in names for c in "xy")


def record_facts(stats: np.ndarray, record: MachineRecord) -> dict[str, Any]:
    """Status and window statistics of one record from its kernel statistics row."""
    mean_open = float(stats[MS_OPEN_MEAN])
    cracked = record.crack_depth > 0
    return {
        "status": STATUS_NAMES[int(stats[MS_STATUS])],
        "contact_fraction": float(stats[MS_CONTACT]),
        "liftoff_fraction": float(stats[MS_LIFTOFF]),
        "max_eccentricity": float(stats[MS_MAX_ECC]),
        "max_penetration_m": float(stats[MS_MAX_PEN]),
        "max_displacement_m": float(stats[MS_MAX_DISP]),
        "crack_open_mean": mean_open if cracked else float("nan"),
        "crack_breathing": (math.sqrt(max(float(stats[MS_OPEN_SQ]) - mean_open**2, 0.0))
                            if cracked else float("nan")),
    }


def simulate_machine_records(machine: MachineDescription, records: list[MachineRecord], *,
                             fs: float = 10_000.0, duration_s: float = 1.0,
                             transient_s: float | np.ndarray = TRANSIENT_S,
                             n_modes: int | None = None,
                             steps_per_rev: float = STEPS_PER_REV,
                             max_dt: float | np.ndarray = MAX_DT_S,
                             outputs: str = "probes") -> MachineSimulationResult:
    """Integrate machine records to steady state and sample their probes.

    Parameters
    ----------
    machine : MachineDescription
    records : list of MachineRecord
    fs : float
        Sensor sample rate (Hz); the 10X line of the fastest record must lie in the flat band.
    duration_s : float
        Kept record length (s).
    transient_s : float or ndarray of shape (B,)
        Discarded start (s); the warm start leaves only the nonlinear part to settle.
    n_modes : int, optional
        Modal coordinates (default: every mode below 2.5 times the 10X line at the fastest
        operating speed of the machine).
    steps_per_rev, max_dt : float (``max_dt`` also one per record)
        Step rule (physics.md 8.1); the step is also kept within RK4's stability limit of the
        record's linearised reduced model.
    outputs : {"probes", "rub"}
        Sample the description's probes, or the rub node (``rub_x``, ``rub_y``: where the
        stator of ``[faults.rub]`` sits; used to place an ``orbit_cut`` stator).

    Returns
    -------
    MachineSimulationResult

    Examples
    --------
    >>> from rotorfault.simulate.machine_file import builtin_machine
    >>> m = builtin_machine()
    >>> rec = MachineRecord(omega=300.0, unbalance=(1e-3, 0.0), unbalance_phase=(0.0, 0.0))
    >>> res = simulate_machine_records(m, [rec], duration_s=0.5)
    >>> res.signals.shape, res.channels, res.facts[0]["status"], res.facts[0]["motion"]
    ((1, 2, 5000), ('disk1_x', 'disk1_y'), 'ok', 'P1')
    """
    if not records:
        raise ValueError("records is empty")
    if not (math.isfinite(fs) and fs > 0):
        raise ValueError(f"fs={fs} must be a positive number of Hz")
    if not (math.isfinite(duration_s) and duration_s * fs >= 16):
        raise ValueError(f"duration_s={duration_s} must give at least 16 samples at fs={fs:g}")
    transient = np.broadcast_to(np.asarray(transient_s, dtype=float), (len(records),))
    if not np.all(np.isfinite(transient) & (transient >= 0)):
        raise ValueError(f"transient_s={transient_s} must be >= 0 (one value or one per record)")
    step_cap = np.broadcast_to(np.asarray(max_dt, dtype=float), (len(records),))
    if not np.all(np.isfinite(step_cap) & (step_cap > 0)):
        raise ValueError(f"max_dt={max_dt} must be > 0 s (one value or one per record)")
    omega = np.array([r.omega for r in records], dtype=float)
    check_sample_rate(float(omega.max()), fs)
    n = count_modes(machine) if n_modes is None else int(n_modes)
    if outputs not in ("probes", "rub"):
        raise ValueError(f"outputs={outputs!r}; valid: probes, rub")
    if outputs == "rub" and machine.faults.rub is None:
        raise ValueError(f"machine {machine.name!r} has no [faults.rub] node to sample")
    reduced, params, stable = reduce_records(machine, records, n, outputs=outputs)
    plan = plan_steps(omega, fs, duration_s, transient, steps_per_rev=steps_per_rev,
                      max_dt=np.minimum(step_cap, stable))
    res = integrate_machine_batch(reduced, params, plan)
    channels = machine_channels(machine, outputs)
    n_probe = len(channels) // 2
    facts = []
    for b in range(len(records)):
        st = res.stats[b]
        fact = record_facts(st, records[b])
        motion, dispersion, drift = "unknown", float("nan"), float("nan")
        if fact["status"] == "ok":
            sig = res.signals[b]
            scale = max(float(np.ptp(sig[0]) + np.ptp(sig[1])), 1e-12)
            pts = res.poincare[b, : int(st[MS_N_POINCARE]), : 2 * min(n_probe, 2)]
            motion, dispersion = classify_motion(pts, scale)
            drift = poincare_drift(pts, scale)
        facts.append({
            "status": fact.pop("status"),
            "motion": motion,
            "poincare_dispersion": dispersion,
            "poincare_drift": drift,
            **fact,
            "t0_s": float(res.t0[b]),
            "omega": float(omega[b]),
            "dt_s": float(plan.dt[b]),
            "q": int(plan.q[b]),
            "n_modes": n,
        })
    return MachineSimulationResult(signals=res.signals, channels=channels, fs=float(fs),
                                   facts=facts)
