"""Counterfactual twins as training records: each training record once more with one present
fault removed.

A test set's twins measure visibility (:mod:`.visibility`); the same twins in a training set
show a model, record by record, what a fault changes with every other parameter held: the
healthy rotor's own lines beside the faulty one's.  That is what a model lacks where a fault
makes only a small share of its record's harmonics (:mod:`.harmonic_share`).  Measured on the
study's training set (5,044 records and their 6,083 twins; the same two-plane model,
stop 36): exact match at 10 dB 0.535 -> 0.558, on the visible records 0.653 -> 0.722, on the
visible, distinct ones 0.687 -> 0.776, rub false alarms at 10 dB 0.127 -> 0.026.

A twin is a record of its own in the dataset (record id ``n_records + k``, in shards after the
drawn ones), labelled by what stays physically active (:func:`~.sampling.active_labels`),
with ``twin_of`` (its record's id; -1 for a drawn record) and ``twin_removed`` (the fault
removed).  It is integrated at its record's step, from the same start, so a record and its
twin differ by the fault alone.  Models keep a record and its twins on one side of every
validation split (:func:`twin_groups`).  The presets' records (:func:`simulate_twin_shard`)
and a described machine's (:func:`simulate_machine_twin_shard`, rebuilt from their draw
streams) make them alike.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from . import model as m
from .build import parameter_row
from .labels import LABELS, class_id, class_name
from .records import make_record, simulate_records
from .sampling import active_labels
from .visibility import VISIBILITY_FAULTS, twin_record

#: Metadata column of a twin: the id of the record it was made from (-1: a drawn record).
TWIN_OF = "twin_of"
#: Metadata column of a twin: the fault removed ("" for a drawn record).
TWIN_REMOVED = "twin_removed"


def record_columns(record: dict[str, Any]) -> dict[str, Any]:
    """The metadata columns a preset record's own values set: its keys (the fault switches as
    ``stator_present``, ``housing_free``; ``fluid`` stays the label's), and the fluid's and
    crack's derived parameters."""
    p = parameter_row(record)
    out = {"stator_present": bool(record["rub"]), "housing_free": bool(record["looseness"]),
           "fluid_added_mass_kg": p[m.FL_MA], "fluid_damping_ns_m": p[m.FL_CF],
           "fluid_buoyancy_n": p[m.FL_BUOY], "crack_dk_xi_rel": p[m.CK_XI] / p[m.K0],
           "crack_dk_eta_rel": p[m.CK_ETA] / p[m.K0]}
    out.update({key: value for key, value in record.items()
                if key not in ("rub", "looseness", "fluid")})
    return out


def preset_record_from_row(row: pd.Series) -> dict[str, Any]:
    """The record of a presets metadata row: every record key is stored there (the fault
    switches as ``stator_present``, ``housing_free`` and ``fluid``)."""
    rec = make_record(str(row["preset"]), omega=float(row["omega"]))
    for key in rec:
        if key in row.index and key not in ("rub", "looseness", "fluid"):
            value = row[key]
            rec[key] = value.item() if isinstance(value, np.generic) else value
    rec.update(rub=bool(row["stator_present"]), looseness=bool(row["housing_free"]),
               fluid=bool(row["fluid"]))
    return rec


def twin_jobs(metadata: pd.DataFrame) -> list[tuple[int, str]]:
    """``(record id, fault)`` of every twin of a training set: each good record once per
    present crack, rub and looseness, in record order, faults in
    :data:`~.visibility.VISIBILITY_FAULTS` order."""
    good = metadata[metadata["good"].astype(bool)].sort_values("record_id")
    return [(int(r), f) for r, row in zip(good["record_id"], good.itertuples(index=False))
            for f in VISIBILITY_FAULTS if int(getattr(row, f)) == 1]


def n_twin_shards(n_twins: int, shard_size: int) -> int:
    """Shards that ``n_twins`` twins fill."""
    return math.ceil(n_twins / shard_size)


def simulate_twin_shard(metadata: pd.DataFrame, jobs: list[tuple[int, str]], *, first_id: int,
                        shard: int, fs: float, duration_s: float
                        ) -> tuple[np.ndarray, pd.DataFrame]:
    """One shard of twins: signals ``(len(jobs), n_channels, n_samples)`` (float32, NaN where
    flagged) and their metadata rows (``record_id`` from ``first_id``)."""
    meta = metadata.set_index("record_id", drop=False)
    sources = [meta.loc[rid] for rid, _ in jobs]
    records = [twin_record(preset_record_from_row(row), fault)
               for row, (_, fault) in zip(sources, jobs)]
    sim = simulate_records([{**rec, "max_dt": float(row["dt_s"])}
                            for rec, row in zip(records, sources)], fs=fs,
                           duration_s=duration_s)
    def classes(labels: dict[str, int], base: dict[str, int]) -> dict[str, Any]:
        cid = class_id(labels)
        return {"class_id": cid, "class_name": class_name(cid),
                "target_class_id": class_id(base)}            # drawn with what it keeps

    return np.asarray(sim.signals, dtype=np.float32), _twin_rows(
        sources, records, jobs, sim.facts, label_names=LABELS, active=active_labels,
        columns=record_columns, classes=classes, first_id=first_id, shard=shard)


def _twin_rows(sources, records, jobs, facts_list, *, label_names, active, columns, classes,
               first_id: int, shard: int) -> pd.DataFrame:
    """The metadata rows of a shard of twins, presets' or a machine's alike: each its
    record's row with the twin's record columns (``columns(record)``), facts and labels
    (``active(labels, facts)`` of the record's less the removed fault), classes
    (``classes(labels, base labels)``), place and origin."""
    rows = []
    for k, (row, rec, (rid, fault), facts) in enumerate(zip(sources, records, jobs,
                                                            facts_list)):
        base = {lab: int(row[lab]) for lab in label_names}
        base[fault] = 0
        labels = active(base, facts) if facts["status"] == "ok" else base
        inactive = [lab for lab in label_names
                    if lab != "fluid" and base[lab] and not labels[lab]]
        rows.append({**row.to_dict(), **columns(rec), **facts, **labels,
                     **classes(labels, base), "record_id": first_id + k, "shard": shard,
                     "row": k, "good": facts["status"] == "ok",
                     "relabelled": ",".join(inactive), TWIN_OF: rid, TWIN_REMOVED: fault})
    return pd.DataFrame(rows)


def simulate_machine_twin_shard(cfg, metadata: pd.DataFrame, jobs: list[tuple[int, str]], *,
                                first_id: int, shard: int) -> tuple[np.ndarray, pd.DataFrame]:
    """:func:`simulate_twin_shard` of a described machine's records (``cfg``: its
    :class:`~.machine_sampling.MachineGenerationConfig`): each record rebuilt from its
    stream, its fault removed (:func:`~.machine_visibility.machine_twin`), integrated with
    the record's own modes, step, transient and settling, as the test set's twins are."""
    from .machine_records import simulate_machine_records
    from .machine_sampling import (
        active_machine_labels,
        machine_class,
        machine_fault_columns,
        machine_record_from_row,
    )
    from .machine_visibility import machine_twin

    meta = metadata.set_index("record_id", drop=False)
    sources = [meta.loc[rid] for rid, _ in jobs]
    records = [machine_twin(machine_record_from_row(cfg, row), fault)
               for row, (_, fault) in zip(sources, jobs)]
    n_modes = {int(row["n_modes"]) for row in sources}
    if len(n_modes) != 1:
        raise ValueError(f"records of one dataset were reduced to {sorted(n_modes)} modes")
    step = np.array([float(row["dt_s"]) for row in sources])
    settle = np.array([float(row["settle_dt_s"]) if np.isfinite(float(row.get(
        "settle_dt_s", np.nan))) else dt for row, dt in zip(sources, step)])
    sim = simulate_machine_records(
        cfg.machine, records, fs=cfg.fs_hz, duration_s=cfg.duration_s,
        transient_s=np.array([float(row["transient_s"]) for row in sources]), max_dt=step,
        n_modes=n_modes.pop(), settle=False, settle_dt=settle)
    return np.asarray(sim.signals, dtype=np.float32), _twin_rows(
        sources, records, jobs, sim.facts, label_names=list(cfg.labels),
        active=active_machine_labels, columns=machine_fault_columns,
        classes=lambda labels, base: machine_class(cfg, labels), first_id=first_id,
        shard=shard)


def twin_groups(metadata: pd.DataFrame, record_ids) -> np.ndarray:
    """The validation group of each record id: a twin's record, else the record itself (a
    record and its twins stay on one side of every split)."""
    ids = np.asarray(record_ids, dtype=int)
    if TWIN_OF not in metadata.columns:
        return ids
    of = metadata.set_index("record_id")[TWIN_OF].reindex(ids).to_numpy()
    of = np.where(pd.isna(of), -1, of).astype(int)
    return np.where(of >= 0, of, ids)


def is_twin(metadata: pd.DataFrame, record_ids) -> np.ndarray:
    """Whether each record id is a training twin (False for every record of a dataset
    without twins)."""
    ids = np.asarray(record_ids, dtype=int)
    return twin_groups(metadata, ids) != ids


__all__ = ["TWIN_OF", "TWIN_REMOVED", "is_twin", "n_twin_shards", "preset_record_from_row",
           "record_columns", "simulate_machine_twin_shard", "simulate_twin_shard",
           "twin_groups", "twin_jobs"]
