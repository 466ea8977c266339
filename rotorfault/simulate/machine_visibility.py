"""Fault visibility of machine records: twins with one fault removed (the counterpart of
:func:`~rotorfault.simulate.visibility.fault_effects` for described machines).

A machine record's twin for a present crack, rub or looseness is the same
:class:`~.machine_reduction.MachineRecord` (speed, unbalance, uncertainty factors, medium,
rub clearance as used) without that fault, integrated with the record's own step and transient
from the same warm start.  The effect on each probe channel is the twin-minus-record
difference less its least-squares mean and 1X line (:func:`~.visibility.effect_energy`); the
metadata columns are those of :func:`~.visibility.visibility_columns` over the machine's probe
channels, so :func:`~.visibility.fault_dprime` gives d' at any SNR.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import pandas as pd

from .locked_visibility import locked_effect_energy
from .machine_description import MachineDescription
from .machine_records import machine_channels, simulate_machine_records
from .machine_reduction import MachineRecord
from .visibility import VISIBILITY_FAULTS, effect_energy, measure_effects


def machine_twin(record: MachineRecord, fault: str) -> MachineRecord:
    """``record`` with only ``fault`` removed: no crack, no stator, or a bolted pedestal.

    Examples
    --------
    >>> rec = MachineRecord(omega=300.0, unbalance=(1e-4,), unbalance_phase=(0.0,),
    ...                     crack_depth=0.3, crack_position=0.1, rub_clearance=1e-4)
    >>> twin = machine_twin(rec, "crack")
    >>> twin.crack_depth, twin.rub_clearance
    (0.0, 0.0001)
    """
    if fault == "crack":
        return replace(record, crack_depth=0.0)
    if fault == "rub":
        return replace(record, rub_clearance=None)
    if fault == "looseness":
        return replace(record, loose_gap=None)
    raise ValueError(f"fault={fault!r}; valid: {', '.join(VISIBILITY_FAULTS)}")


def _checked(machine: MachineDescription, records: Sequence[MachineRecord],
             facts: Sequence[dict[str, Any]], signals: np.ndarray
             ) -> tuple[list[str], np.ndarray, list[int]]:
    """The machine's probe channels, the records' signals as float64 (shape checked) and the
    indices of the records that simulated (status ``ok``)."""
    channels = list(machine_channels(machine))
    n_rec = len(records)
    sig = np.asarray(signals, dtype=np.float64)
    if sig.shape[:2] != (n_rec, len(channels)):
        raise ValueError(f"signals must have shape ({n_rec}, {len(channels)}, n_samples)")
    return channels, sig, [b for b in range(n_rec) if facts[b]["status"] == "ok"]


def machine_fault_effects(machine: MachineDescription, records: Sequence[MachineRecord],
                          labels: Sequence[dict[str, int]], facts: Sequence[dict[str, Any]],
                          signals: np.ndarray, *, fs: float, duration_s: float,
                          n_modes: int) -> pd.DataFrame:
    """Simulate the one-fault-removed twins of machine records and measure each effect.

    Parameters
    ----------
    machine : MachineDescription
    records : sequence of MachineRecord, length B
    labels : sequence of dict, length B
        Final labels (a fault with label 1 is present and gets a twin).
    facts : sequence of dict, length B
        The records' facts (``status``, ``dt_s``, ``transient_s``).
    signals : ndarray of shape (B, 2 n_probes, n_samples)
        The records' clean probe signals (m), as simulated.
    fs, duration_s : float
        Sampling of the records.
    n_modes : int
        Modal coordinates the records were integrated with.

    Returns
    -------
    effects : DataFrame of B rows
        :func:`~.visibility.visibility_columns` over :func:`machine_channels`;
        ``effect_energy_<fault>`` sums the first probe's channels (the default probe).
    """
    channels, sig, ok = _checked(machine, records, facts, signals)

    def simulate(items):
        sim = simulate_machine_records(
            machine, [records[b] if f is None else machine_twin(records[b], f)
                      for b, f, _ in items],
            fs=fs, duration_s=duration_s,
            transient_s=np.array([facts[b]["transient_s"] for b, _, _ in items]),
            max_dt=np.array([dt for _, _, dt in items]), n_modes=n_modes, settle=False,
            settle_dt=np.array([facts[b].get("settle_dt_s", dt) for b, _, dt in items]))
        return sim.signals, sim.facts

    def energy(b, diff):
        return effect_energy(diff, fs, records[b].omega / (2 * math.pi))

    planes = (machine.faults.unbalance.planes if machine.faults.unbalance is not None
              else machine.disks)                   # the sampler's unbalance planes
    one_plane = len(planes) < 2

    def orbit(b):
        return fs, records[b].omega / (2 * math.pi), one_plane

    def locked(b, diff):
        return locked_effect_energy(diff, fs, records[b].omega / (2 * math.pi))

    return measure_effects(labels, facts, sig, ok, simulate, energy, channels=channels,
                           stored=channels, read=channels[:2], orbit=orbit, locked=locked)


def machine_run_up_fault_effects(machine: MachineDescription, records: Sequence[MachineRecord],
                                 labels: Sequence[dict[str, int]],
                                 facts: Sequence[dict[str, Any]], signals: np.ndarray, *,
                                 cfg: Any, n_modes: int) -> pd.DataFrame:
    """:func:`machine_fault_effects` of machine run-ups: each twin runs the config's ramp
    (:func:`~.machine_transient.machine_ramp`) with the record's own step and settling, and
    the effect energy is that of :func:`~.transient_visibility.block_effect_energy` (mean and
    1X removed per revolution of the record's shaft angle)."""
    from .machine_run_up import simulate_machine_run_ups
    from .machine_transient import machine_ramp
    from .speed_profile import evaluate_row
    from .transient_config import TRANSIENT_HIGHEST_ORDER
    from .transient_visibility import block_effect_energy

    channels, sig, ok = _checked(machine, records, facts, signals)
    profile = machine_ramp(cfg)
    fs = cfg.transient.fs_hz
    t_rel = np.arange(sig.shape[-1]) / fs

    def simulate(items):
        res = simulate_machine_run_ups(
            machine, [records[b] if f is None else machine_twin(records[b], f)
                      for b, f, _ in items], [profile] * len(items), fs=fs,
            transient_s=np.array([facts[b]["transient_s"] for b, _, _ in items]),
            max_dt=np.array([dt for _, _, dt in items]), n_modes=n_modes,
            highest_order=TRANSIENT_HIGHEST_ORDER, settle=False)
        return [r.signals for r in res], [r.facts for r in res]

    def energy(b, diff):
        t0 = facts[b]["t0_s"]
        _, _, angle = evaluate_row(profile.kernel_row(t0), t0 + t_rel)
        return block_effect_energy(diff, angle)

    return measure_effects(labels, facts, sig, ok, simulate, energy, channels=channels,
                           stored=channels, read=channels[:2])
