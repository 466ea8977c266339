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

from .machine_description import MachineDescription
from .machine_records import simulate_machine_records
from .machine_reduction import MachineRecord
from .visibility import (
    TWIN_FLAGGED_COLUMN,
    VISIBILITY_FAULTS,
    effect_column,
    effect_energy,
    power_column,
    visibility_columns,
)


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


def machine_channels(machine: MachineDescription) -> list[str]:
    """Probe channels of a machine's records, ``<probe>_x``, ``<probe>_y`` in order."""
    return [f"{p.name}_{c}" for p in machine.probes for c in "xy"]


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
    channels = machine_channels(machine)
    read = channels[:2]
    n_rec = len(records)
    sig = np.asarray(signals, dtype=np.float64)
    if sig.shape[:2] != (n_rec, len(channels)):
        raise ValueError(f"signals must have shape ({n_rec}, {len(channels)}, n_samples)")
    cols = visibility_columns(channels)
    out = pd.DataFrame(np.nan, index=range(n_rec), columns=cols[:-1])
    out[TWIN_FLAGGED_COLUMN] = ""
    ok = [b for b in range(n_rec) if facts[b]["status"] == "ok"]
    for b in ok:
        stored = sig[b].astype(np.float32).astype(np.float64)
        for c, p in zip(channels, stored.var(axis=-1)):
            out.loc[b, power_column(c)] = p
    jobs = [(b, f) for b in ok for f in VISIBILITY_FAULTS if int(labels[b].get(f, 0))]
    if not jobs:
        return out
    reference = {b: sig[b] for b in ok}

    def run(items: list[tuple[MachineRecord, float, float]]):
        return simulate_machine_records(
            machine, [r for r, _, _ in items], fs=fs, duration_s=duration_s,
            transient_s=np.array([t for _, t, _ in items]),
            max_dt=np.array([d for _, _, d in items]), n_modes=n_modes)

    sim = run([(machine_twin(records[b], f), facts[b]["transient_s"], facts[b]["dt_s"])
               for b, f in jobs])
    twin_sig = {job: sim.signals[j] for j, job in enumerate(jobs)}
    twin_facts = {job: sim.facts[j] for j, job in enumerate(jobs)}
    redo = sorted({b for b, f in jobs if twin_facts[(b, f)]["dt_s"] != facts[b]["dt_s"]})
    if redo:               # a twin needs a smaller step: rerun its record and twins at it
        group = {b: [job for job in jobs if job[0] == b] for b in redo}
        step = {b: min(twin_facts[job]["dt_s"] for job in group[b]) for b in redo}
        items = [(records[b], facts[b]["transient_s"], step[b]) for b in redo]
        items += [(machine_twin(records[b], f), facts[b]["transient_s"], step[b])
                  for b in redo for _, f in group[b]]
        sim2 = run(items)
        for k, b in enumerate(redo):
            reference[b] = sim2.signals[k]
        k = len(redo)
        for b in redo:
            for job in group[b]:
                twin_sig[job], twin_facts[job] = sim2.signals[k], sim2.facts[k]
                k += 1
    for b, f in jobs:
        if twin_facts[(b, f)]["status"] != "ok" or not np.all(np.isfinite(reference[b])):
            flagged = out.loc[b, TWIN_FLAGGED_COLUMN]
            out.loc[b, TWIN_FLAGGED_COLUMN] = f if not flagged else f"{flagged},{f}"
            continue
        energy = effect_energy(twin_sig[(b, f)] - reference[b], fs,
                               records[b].omega / (2 * math.pi))
        for c, e in zip(channels, energy):
            out.loc[b, effect_column(f, c)] = e
        out.loc[b, effect_column(f)] = sum(energy[channels.index(c)] for c in read)
    return out
