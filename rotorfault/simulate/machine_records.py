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
from .records import (
    SETTLE_FACTOR,
    SETTLE_RETRIES,
    check_sample_rate,
    efold_settle_time,
    unsettled,
)
from .step_plan import plan_steps, with_coarse_settling

#: Integration defaults of machine records.
STEPS_PER_REV = 128
MAX_DT_S = 1e-4
TRANSIENT_S = 0.5
#: Longest start a record settles for by its slowest mode's decay, or by the retries of a
#: record that still drifts (s), unless its ``transient_s`` asks for more.
MAX_SETTLE_S = 10.0
#: Last part (s) of a settling start integrated with the record's own step; before it, a start
#: settles with the longest step within RK4's stability limit that keeps at least
#: ``COARSE_STEPS_PER_REV`` steps per revolution (:func:`~.step_plan.with_coarse_settling`).
FINE_SETTLE_S = 0.3
COARSE_STEPS_PER_REV = 32
#: Share of the linearised RK4 limit a record with an oil film may settle with.
FILM_COARSE_MARGIN = 0.5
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


def settle_times(reduced: list[ReducedRecord], omega: np.ndarray, transient: np.ndarray
                 ) -> np.ndarray:
    """Discarded start (s) of each record: its ``transient`` or, if longer, the presets' rule
    (:func:`~.records.efold_settle_time`: :data:`~.records.WARM_EFOLDS` e-folds of the slowest
    mode of the warm start's linear model), at most :data:`MAX_SETTLE_S`.

    A warm start leaves what the linear model omits (a crack's breathing and its static
    sag, lift-off, contact) to ring down with the rotor's own damping: on the lab rig (7.4 1/s
    nominal, 3.1-13 1/s with the drawn damping) 0.3 s left a cracked record's start transient
    in its window, its motion read quasi-periodic and its crack effect up to eleven times its
    settled value.  A record whose
    forces are all linear (no crack, stator, loose pedestal or oil film) starts on its steady
    state and keeps ``transient``.
    """
    need = np.array([efold_settle_time(r.decay_rate, float(w)) if _nonlinear(r) else 0.0
                     for r, w in zip(reduced, omega)])
    return np.maximum(transient, np.minimum(need, MAX_SETTLE_S))


def _nonlinear(red: ReducedRecord) -> bool:
    """Whether a reduced record has a force law its linear warm start leaves out."""
    p = red.params
    return bool(p["crack_on"] or p["rub_on"] or p["loose_on"] or len(red.film))


def simulate_machine_records(machine: MachineDescription, records: list[MachineRecord], *,
                             fs: float = 10_000.0, duration_s: float = 1.0,
                             transient_s: float | np.ndarray = TRANSIENT_S,
                             n_modes: int | None = None,
                             steps_per_rev: float = STEPS_PER_REV,
                             max_dt: float | np.ndarray = MAX_DT_S,
                             outputs: str = "probes", settle: bool = True,
                             settle_dt: float | np.ndarray | None = None
                             ) -> MachineSimulationResult:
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
        Discarded start (s); with ``settle``, at least: the warm start leaves only the
        nonlinear part to settle, and a record settles for as long as the presets' records
        do (:func:`settle_times`).
    n_modes : int, optional
        Modal coordinates (default: every mode below 2.5 times the 10X line at the fastest
        operating speed of the machine).
    steps_per_rev, max_dt : float (``max_dt`` also one per record)
        Step rule (physics.md 8.1); the step is also kept within RK4's stability limit of the
        record's linearised reduced model.
    outputs : {"probes", "rub"}
        Sample the description's probes, or the rub node (``rub_x``, ``rub_y``: where the
        stator of ``[faults.rub]`` sits; used to place an ``orbit_cut`` stator).
    settle : bool, default True
        Lengthen ``transient_s`` to :func:`settle_times`, and integrate again, settling
        :data:`~.records.SETTLE_FACTOR` times as long, a record out of contact with its
        stator whose Poincare samples still drift (:func:`~.records.unsettled`; the presets'
        rule).  False: discard exactly ``transient_s`` (twins of records, which must settle
        as their records did).
    settle_dt : float or ndarray of shape (B,), optional
        Step (s) of the discarded start before its last :data:`FINE_SETTLE_S` (rounded down
        to a multiple of the record's step, at most the RK4 stability limit of its
        linearised reduced model; 0 or at most the record's step: every step its own).  A record's
        fact ``settle_dt_s`` gives its twin the record's settling; a twin stiffer than its
        record settles within its own limit instead (the window then differs by about what a
        coarse start leaves, under 1e-5 of the RMS in the tests).
        Default: with ``settle``, for a record with a nonlinear law (whose start is not its
        steady state), the longest multiple within the RK4 stability limit of the record's
        linearised reduced model (rub contact engaged; :data:`FILM_COARSE_MARGIN` of it with
        an oil film) that keeps :data:`COARSE_STEPS_PER_REV` steps per revolution; otherwise
        the record's step.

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
    if settle:
        transient = settle_times(reduced, omega, transient)
    step_cap = np.minimum(step_cap, stable)
    if settle_dt is not None:
        coarse_dt = np.broadcast_to(np.asarray(settle_dt, dtype=float), (len(records),))
        if not np.all(np.isfinite(coarse_dt) & (coarse_dt >= 0)):
            raise ValueError(f"settle_dt={settle_dt} must be >= 0 s (one value or one per "
                             "record)")
        coarse_dt = np.minimum(coarse_dt, stable)     # a twin may be stiffer than its record
    elif settle:        # a linear record starts on its steady state: nothing to ring down
        # an oil film stiffens as the journal nears the wall, beyond its linearised rate
        room = np.where([len(r.film) > 0 for r in reduced], FILM_COARSE_MARGIN, 1.0) * stable
        coarse_dt = np.where([_nonlinear(r) for r in reduced],
                             np.minimum(room, 2.0 * np.pi / (COARSE_STEPS_PER_REV * omega)),
                             0.0)
    else:
        coarse_dt = None
    channels = machine_channels(machine, outputs)

    def integrate(idx: list[int], discard: np.ndarray) -> tuple[np.ndarray, list[dict]]:
        plan = plan_steps(omega[idx], fs, duration_s, discard, steps_per_rev=steps_per_rev,
                          max_dt=step_cap[idx])
        if coarse_dt is not None:
            plan = with_coarse_settling(plan, coarse_dt[idx], FINE_SETTLE_S)
        res = integrate_machine_batch([reduced[b] for b in idx], params[idx], plan)
        facts = [_steady_facts(res, k, records[b], len(channels) // 2, plan, float(discard[k]),
                               n) for k, b in enumerate(idx)]
        return res.signals, facts

    everyone = list(range(len(records)))
    signals, facts = integrate(everyone, np.asarray(transient, dtype=float))
    drift0 = np.full(len(records), np.inf)
    for retry in range(1, SETTLE_RETRIES + 1 if settle else 1):
        longer = np.maximum(transient, np.minimum(transient * SETTLE_FACTOR**retry,
                                                  MAX_SETTLE_S))
        # as the presets retry only records started clear of the stator: a record in contact
        # has coexisting steady motions (physics.md 11.5), and a quasi-periodic rub drifts
        # whatever its settling
        clear = np.array([not f["contact_fraction"] > 0.0 for f in facts])
        slow = [b for b in unsettled(facts, drift0, eligible=clear)
                if longer[b] > facts[b]["transient_s"]]
        if not slow:
            break
        drift0[slow] = [facts[b]["poincare_drift"] for b in slow]
        again, again_facts = integrate(slow, longer[slow])
        for j, b in enumerate(slow):
            signals[b] = again[j]
            facts[b] = again_facts[j]
    return MachineSimulationResult(signals=signals, channels=channels, fs=float(fs),
                                   facts=facts)


def _steady_facts(res, k: int, record: MachineRecord, n_probe: int, plan, transient_s: float,
                  n_modes: int) -> dict[str, Any]:
    """Facts of record ``k`` of one integration: status, motion and settling, the kernel's
    statistics, and how it was integrated."""
    st = res.stats[k]
    fact = record_facts(st, record)
    motion, dispersion, drift = "unknown", float("nan"), float("nan")
    if fact["status"] == "ok":
        sig = res.signals[k]
        scale = max(float(np.ptp(sig[0]) + np.ptp(sig[1])), 1e-12)
        pts = res.poincare[k, : int(st[MS_N_POINCARE]), : 2 * min(n_probe, 2)]
        motion, dispersion = classify_motion(pts, scale)
        drift = poincare_drift(pts, scale)
    return {
        "status": fact.pop("status"),
        "motion": motion,
        "poincare_dispersion": dispersion,
        "poincare_drift": drift,
        **fact,
        "t0_s": float(res.t0[k]),
        "omega": float(record.omega),
        "dt_s": float(plan.dt[k]),
        "settle_dt_s": float(plan.settle_dt[k]),
        "q": int(plan.q[k]),
        "n_modes": n_modes,
        "transient_s": transient_s,
    }
