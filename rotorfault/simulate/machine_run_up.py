"""Run-ups and coast-downs of a described machine: finite-element records under a speed profile.

The machine counterpart of :mod:`.run_up`.  Each record is reduced at the profile's start speed
(:func:`.machine_records.reduce_records`: modes, warm start, force sites), settles there for
its ``transient_s`` and then follows the profile (:mod:`.speed_profile`) for the profile's
duration, kept, anti-alias filtered and sampled at ``fs``.  The kernel of
:mod:`.machine_integrate` takes the speed, the angular acceleration and the closed-form shaft
angle from the profile at every RK4 stage: the gyroscopic moments scale with the instantaneous
speed (``C + omega(t) G``), the unbalance force gains its tangential term
``alpha (sin theta, -cos theta)``, the crack breathes with the integrated angle, and the oil
film, rub and fluid see the instantaneous speed.  The RK4 step is kept within the stability
limit of the record's linearised model at the start, lowest and highest speeds of the profile.
A constant profile gives exactly the steady record of
:func:`~.machine_records.simulate_machine_records` (same bits).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .machine_description import MachineDescription
from .machine_integrate import integrate_machine_batch
from .machine_records import (
    MAX_DT_S,
    STEPS_PER_REV,
    TRANSIENT_S,
    machine_channels,
    record_facts,
    reduce_records,
    settle_times,
)
from .machine_reduction import MachineRecord, count_modes
from .records import check_sample_rate
from .run_up import RunUpResult
from .speed_profile import SpeedProfile, batch_duration, evaluate_row
from .step_plan import plan_steps


@dataclass
class MachineRunUpResult(RunUpResult):
    """Probe signals of a machine's run-up or coast-down.

    As :class:`~.run_up.RunUpResult`, with ``signals`` of shape ``(2 n_probes, n_samples)``
    (``x, y`` of each probe in description order, m; NaN if the record was flagged) named by
    ``channels`` (``"<probe>_x", "<probe>_y", ...``); ``facts`` as the machine's steady
    records (:func:`~.machine_records.record_facts`) plus ``t0_s``, ``dt_s``, ``q`` and
    ``n_modes``.
    """

    channels: tuple[str, ...] = ()

    def channel(self, name: str) -> np.ndarray:
        """Signal of one channel (``"<probe>_x"`` or ``"<probe>_y"``), shape
        ``(n_samples,)``."""
        if name not in self.channels:
            raise ValueError(f"unknown channel {name!r}; valid: {', '.join(self.channels)}")
        return self.signals[self.channels.index(name)]

    def probe(self, name: str) -> np.ndarray:
        """``x, y`` of one probe, shape ``(2, n_samples)``."""
        key = f"{name}_x"
        if key not in self.channels:
            probes = [c[:-2] for c in self.channels[::2]]
            raise ValueError(f"unknown probe {name!r}; valid: {', '.join(probes)}")
        i = self.channels.index(key)
        return self.signals[i:i + 2]


def simulate_machine_run_ups(machine: MachineDescription, records: list[MachineRecord],
                             profiles: list[SpeedProfile], *, fs: float = 10_000.0,
                             transient_s: float | np.ndarray = TRANSIENT_S,
                             n_modes: int | None = None,
                             steps_per_rev: float = STEPS_PER_REV,
                             max_dt: float | np.ndarray = MAX_DT_S,
                             highest_order: float = 10.0, settle: bool = True
                             ) -> list[MachineRunUpResult]:
    """Integrate machine records, each under its own speed profile, in one kernel call.

    Parameters
    ----------
    machine : MachineDescription
    records : list of MachineRecord
        Their ``omega`` is replaced by their profile's start speed.
    profiles : list of SpeedProfile
        One per record, all of the same ``duration_s`` (one sample count per batch).
    fs : float, default 10000
        Sensor sample rate (Hz).
    transient_s : float or ndarray of shape (B,)
        Settling at the start speed before the profile (s); the warm start leaves only the
        nonlinear part to settle.  With ``settle``, at least: lengthened as a steady record's
        (:func:`~.machine_records.settle_times` at the start speed).
    n_modes : int, optional
        Modal coordinates (default: :func:`~.machine_reduction.count_modes`).
    steps_per_rev, max_dt : float (``max_dt`` also one per record)
        Step rule (physics.md 8.1), at each profile's top speed.
    highest_order : float, default 10
        Shaft order that must lie in the anti-alias passband at every profile's top speed.
    settle : bool, default True
        False: settle exactly ``transient_s`` (twins, which settle as their records did).

    Returns
    -------
    list of MachineRunUpResult
        In the order of ``records``; each result depends on its record only.

    Examples
    --------
    >>> from rotorfault.simulate.machine_file import builtin_machine
    >>> from rotorfault.simulate.speed_profile import linear_ramp
    >>> m = builtin_machine()
    >>> rec = MachineRecord(omega=100.0, unbalance=(1e-4, 0.0),
    ...                     unbalance_phase=(0.0, 0.0))
    >>> res = simulate_machine_run_ups(m, [rec], [linear_ramp(100.0, 200.0, 0.5)],
    ...                                fs=5000.0, transient_s=0.1)[0]
    >>> res.signals.shape, res.channels, res.facts["status"]
    ((2, 2500), ('disk1_x', 'disk1_y'), 'ok')
    >>> res.speed_rpm[[0, -1]].round().tolist()
    [955.0, 1909.0]
    """
    if not isinstance(machine, MachineDescription):
        raise ValueError(f"machine must be a MachineDescription, got {type(machine).__name__}")
    if not isinstance(records, list | tuple) or not records:
        raise ValueError("records must be a non-empty list of MachineRecord")
    if any(not isinstance(r, MachineRecord) for r in records):
        raise ValueError("records must be MachineRecord instances")
    duration = batch_duration(profiles, len(records), fs)
    n_rec = len(records)
    transient = np.broadcast_to(np.asarray(transient_s, dtype=float), (n_rec,))
    if not np.all(np.isfinite(transient) & (transient >= 0)):
        raise ValueError(f"transient_s={transient_s} must be >= 0 (one value or one per record)")
    step_cap = np.broadcast_to(np.asarray(max_dt, dtype=float), (n_rec,))
    if not np.all(np.isfinite(step_cap) & (step_cap > 0)):
        raise ValueError(f"max_dt={max_dt} must be > 0 s (one value or one per record)")
    tops = np.array([p.omega_max for p in profiles])
    check_sample_rate(float(tops.max()), fs, highest_order)
    n = count_modes(machine) if n_modes is None else int(n_modes)
    starts = [replace(r, omega=float(p.omega_start)) for r, p in zip(records, profiles)]
    reduced, params, stable = reduce_records(
        machine, starts, n, rate_speeds=[(p.omega_min, p.omega_max) for p in profiles])
    if settle:
        transient = settle_times(reduced, np.array([r.omega for r in starts]), transient)
    plan = plan_steps(tops, fs, duration, transient, steps_per_rev=steps_per_rev,
                      max_dt=np.minimum(step_cap, stable))
    t0s = plan.n_transient * plan.dt
    rows = np.stack([p.kernel_row(float(t0)) for p, t0 in zip(profiles, t0s)])
    res = integrate_machine_batch(reduced, params, plan, profiles=rows)
    channels = machine_channels(machine)
    t_rel = np.arange(plan.n_out) / plan.fs
    out = []
    for b, profile in enumerate(profiles):
        omega, _, angle = evaluate_row(rows[b], t0s[b] + t_rel)
        facts = {**record_facts(res.stats[b], starts[b]), "t0_s": float(t0s[b]),
                 "dt_s": float(plan.dt[b]), "q": int(plan.q[b]), "n_modes": n,
                 "transient_s": float(transient[b])}
        out.append(MachineRunUpResult(t=t_rel.copy(), signals=res.signals[b], omega=omega,
                                      angle=angle, fs=float(plan.fs), profile=profile,
                                      facts=facts, channels=channels))
    return out


def simulate_machine_run_up(machine: MachineDescription, record: MachineRecord,
                            profile: SpeedProfile, *, fs: float = 10_000.0,
                            transient_s: float = TRANSIENT_S) -> MachineRunUpResult:
    """One record of :func:`simulate_machine_run_ups`.

    Examples
    --------
    >>> from rotorfault.simulate.machine_file import builtin_machine
    >>> from rotorfault.simulate.speed_profile import exponential_coast_down
    >>> m = builtin_machine()
    >>> rec = MachineRecord(omega=1.0, unbalance=(1e-4, 0.0), unbalance_phase=(0.0, 0.0))
    >>> res = simulate_machine_run_up(m, rec, exponential_coast_down(300.0, 150.0, 0.5),
    ...                               fs=5000.0, transient_s=0.1)
    >>> res.facts["status"], round(res.profile.duration_s, 3)
    ('ok', 0.347)
    """
    return simulate_machine_run_ups(machine, [record], [profile], fs=fs,
                                    transient_s=transient_s)[0]
