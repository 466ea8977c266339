"""Fault visibility in ``bench_models.py`` (issue 11 parts 1-2): the ideal observer's d' of
each present crack, rub and looseness from the test records' one-fault-removed twins, and
the models' probability of detection against it (a90, false alarms, the lowest-bin check)
and exact match over the records whose faults are all visible (d' >= 10)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from models_data import PAIR
from models_report import Report, snr_name

from rotorfault.features.dataset import PROBE_CHANNELS, probe_pair
from rotorfault.models.share_report import share_report
from rotorfault.models.training import CNN_CHANNELS
from rotorfault.models.visibility import (
    UNBALANCE_KIND_NOTE,
    VISIBLE_DPRIME,
    a90,
    blind_bin_check,
    pod_curve,
    record_kinds,
    visibility_report,
)
from rotorfault.simulate.harmonic_share import dataset_residual_energy, fault_share
from rotorfault.simulate.labels import FAULT_LABELS
from rotorfault.simulate.locked_visibility import fault_dprime_locked, has_locked_visibility
from rotorfault.simulate.visibility import (
    DEFAULT_READ_CHANNELS,
    VISIBILITY_FAULTS,
    fault_dprime,
    fault_dprime_orbit,
    has_orbit_visibility,
    has_visibility,
)

#: The channels the main feature models read: both planes of the run's pair at once.
FEATURE_CHANNELS = tuple(c for plane in probe_pair(PAIR) for c in PROBE_CHANNELS[plane])


def read_channels(name: str) -> tuple[str, ...]:
    """The probe channels a model of the benchmark reads, which its d' sums over: the CNN's
    and the main feature models' both planes (disk and journal).  The candidates' visible
    records stay those of the disk plane (:data:`DEFAULT_READ_CHANNELS`)."""
    return CNN_CHANNELS if name.startswith("cnn") else FEATURE_CHANNELS


#: The d' measures of the benchmark: the contract's, the orbit-aware and the shaft-locked.
DPRIME_KINDS = {"contract": fault_dprime, "orbit": fault_dprime_orbit,
                "locked": fault_dprime_locked}


def dprimes(meta: pd.DataFrame, snr, channels=DEFAULT_READ_CHANNELS, *, kind: str = "contract"
            ) -> dict[str, np.ndarray]:
    """label -> d' of each record at ``snr`` (None: clean, inf), NaN where absent; ``kind``
    ``"orbit"``: the orbit-aware d' (a change of the 1X orbit's shape counts), ``"locked"``:
    the shaft-locked d' (only the orders a fault locks to the shaft count)."""
    fn = DPRIME_KINDS[kind]
    return {f: fn(meta, f, snr, channels=channels) for f in VISIBILITY_FAULTS}


def visible(meta: pd.DataFrame, snr, channels=DEFAULT_READ_CHANNELS) -> np.ndarray:
    """Records whose present faults all reach d' >= VISIBLE_DPRIME at ``snr`` (records
    without any of them included; a present fault of unknown d' excludes its record)."""
    ok = np.ones(len(meta), dtype=bool)
    for f, d in dprimes(meta, snr, channels).items():
        present = meta[f].to_numpy() == 1
        ok &= ~present | (np.nan_to_num(d, nan=-1.0) >= VISIBLE_DPRIME)
    return ok


def residual_energy_column(channel: str) -> str:
    """Column of a record's own energy outside its mean and 1X on ``channel``."""
    return f"residual_energy_{channel}"


def residual_energy_columns(ds, ids: np.ndarray) -> pd.DataFrame:
    """:func:`~rotorfault.simulate.harmonic_share.dataset_residual_energy` of the records
    ``ids`` on every channel a model of the benchmark reads, indexed by record id."""
    energy = dataset_residual_energy(ds, ids, CNN_CHANNELS)
    return pd.DataFrame(energy, index=pd.Index(ids, name="record_id"),
                        columns=[residual_energy_column(c) for c in CNN_CHANNELS])


def shares(meta: pd.DataFrame, channels) -> dict[str, np.ndarray]:
    """label -> harmonic share of each record over ``channels`` (NaN where absent)."""
    energy = meta[[residual_energy_column(c) for c in channels]].to_numpy(dtype=float)
    return {f: fault_share(meta, f, energy, channels=channels) for f in VISIBILITY_FAULTS}


def a90_at(Y: np.ndarray, P: np.ndarray, meta: pd.DataFrame, snr, label: str,
           channels=DEFAULT_READ_CHANNELS) -> float:
    """a90 of one label at one SNR (NaN: the recall never reaches 0.9)."""
    k = FAULT_LABELS.index(label)
    d = fault_dprime(meta, label, snr, channels=channels)
    rows = (Y[:, k] == 1) & ~np.isnan(d)
    value = a90(pod_curve(d[rows], P[rows, k])) if rows.any() else None
    return np.nan if value is None else value


def visibility_tables(rep: Report, results: dict, names: list[str], te_meta: pd.DataFrame,
                      snrs) -> None:
    """The "Probability of detection against fault visibility" section: against the
    per-channel d' of issue 11, then (where the test set has them) the orbit-aware and the
    shaft-locked d'."""
    rep.heading("Probability of detection against fault visibility (test set)")
    if not has_visibility(te_meta):
        rep.text("the test set carries no fault visibilities (generated without twins)")
        return
    _visibility_pass(rep, results, names, te_meta, snrs, kind="contract")
    if has_orbit_visibility(te_meta, CNN_CHANNELS):
        rep.heading("The same against the orbit-aware d' (the 1X orbit's shape counted)")
        _visibility_pass(rep, results, names, te_meta, snrs, kind="orbit")
    if has_locked_visibility(te_meta, CNN_CHANNELS):
        rep.heading("The same against the shaft-locked d' (only the lines locked to the shaft)")
        _visibility_pass(rep, results, names, te_meta, snrs, kind="locked")


def _visibility_pass(rep: Report, results: dict, names: list[str], te_meta: pd.DataFrame,
                     snrs, *, kind: str) -> None:
    det_rows, em_rows, kind_rows, share_rows, distinct_rows = [], [], [], [], []
    for name in names:
        channels = read_channels(name)
        Ys, Ps, ds, ss = [], [], {f: [] for f in VISIBILITY_FAULTS}, []
        for snr in snrs:
            Y, P, _ = results[name, snr]
            Ys.append(Y)
            Ps.append(P)
            for f, d in dprimes(te_meta, snr, channels, kind=kind).items():
                ds[f].append(d)
            ss.append(np.full(len(Y), np.inf if snr is None else float(snr)))
        # rows: one block of the test records (te_meta's order) per SNR
        kinds = record_kinds(np.tile(te_meta["preset"].to_numpy(), len(snrs)),
                             np.tile(te_meta["unbalance"].to_numpy(), len(snrs)))
        vis = visibility_report(np.concatenate(Ys), np.concatenate(Ps), FAULT_LABELS,
                                {f: np.concatenate(v) for f, v in ds.items()},
                                np.concatenate(ss),
                                groups={"kind": kinds["preset_unbalance"]}
                                if kind == "contract" else None)
        if kind == "contract" and residual_energy_column(channels[0]) in te_meta:
            own = shares(te_meta, channels)
            masked = share_report(np.concatenate(Ys), np.concatenate(Ps), FAULT_LABELS,
                                  {f: np.concatenate(v) for f, v in ds.items()},
                                  {f: np.tile(own[f], len(snrs)) for f in VISIBILITY_FAULTS},
                                  np.concatenate(ss))
            for lab, r in masked["labels"].items():
                share_rows.append({"model": name, "label": lab, **{
                    (f">= {b['share_lo']:g}" if b["share_hi"] == np.inf
                     else f"{b['share_lo']:g}-{b['share_hi']:g}"):
                    np.nan if b["recall"] is None else b["recall"]
                    for b in r["recall_by_share"]}, "visible": r["n_visible"]})
            row = {"model": name}
            for snr in snrs:
                key = "clean" if snr is None else f"{snr:g}"
                em = masked["exact_match_distinct"].get(key, {"exact_match": np.nan, "n": 0})
                row[snr_name(snr)] = em["exact_match"]
                row[f"{snr_name(snr)} share"] = masked["share_distinct"].get(key, np.nan)
            distinct_rows.append(row)
        for kind_name, by_snr in (vis.get("exact_match_visible_by") or {}).get(
                "kind", {}).items():
            row = {"model": name, "kind": kind_name}
            for snr in snrs:
                key = "clean" if snr is None else f"{snr:g}"
                em = by_snr.get(key, {"exact_match": np.nan, "n": 0})
                row[snr_name(snr)] = em["exact_match"]
                row[f"{snr_name(snr)} n"] = em["n"]
            kind_rows.append(row)
        for lab, r in vis["labels"].items():
            blind = blind_bin_check(r)
            det_rows.append({"model": name, "label": lab, "a90": r["a90"] or np.nan,
                             "ideal a90": r["ideal_a90"] or np.nan,
                             "false alarms": r["false_alarm_rate"],
                             "present (noisy rows)": r["n_present"],
                             "d'<1: n": blind["n"], "d'<1: recall": blind["recall"],
                             "d'<1: ideal": blind["ideal_recall"],
                             "d'<1 check": "ok" if blind["ok"] else "ABOVE IDEAL"})
        row = {"model": name}
        for snr in snrs:
            key = "clean" if snr is None else f"{snr:g}"
            em = vis["exact_match_visible"].get(key, {"exact_match": np.nan, "n": 0})
            row[f"{snr_name(snr)}"] = em["exact_match"]
            row[f"{snr_name(snr)} share"] = vis["share_visible"].get(key, np.nan)
        em_rows.append(row)
    rep.table(pd.DataFrame(det_rows), "a90 and false alarms (the noisy test SNRs together)",
              note="a90: the d' where the model's recall reaches 0.9 (interpolated over d' "
                   "bins; '-': never); ideal a90: the ideal observer's at the model's "
                   "false-alarm rate (about 2.9). d' of the channels each model reads (the "
                   "feature models and the CNN: disk and journal probes). d'<1: in the lowest bin "
                   "no detector sees the fault, so the recall there must not exceed the ideal "
                   "observer's (beyond binomial noise): 'ABOVE IDEAL' would mean leaked labels "
                   "or a wrong d'.")
    rep.table(pd.DataFrame(em_rows), f"exact match on visible records (d' >= "
              f"{VISIBLE_DPRIME:g}) and their share", note=(
                  "records whose present crack, rub and looseness all reach the d' threshold "
                  "at that SNR (and records with none of them); `share`: their share of the "
                  "test set, so the model (exact match) and the physics (share) show side by "
                  "side."))
    if kind != "contract":                 # by kind: once, against the contract's d'
        return
    if share_rows:
        rep.table(pd.DataFrame(share_rows), "recall of the visible faults by harmonic share",
                  note="share: the fault's effect over its record's own content outside the "
                       "mean and 1X (rotorfault.simulate.harmonic_share; 0.05: it changes by "
                       "5 % lines the healthy rotor makes anyway); visible faults (d' >= "
                       f"{VISIBLE_DPRIME:g}) at every test SNR together, clean included.")
        rep.table(pd.DataFrame(distinct_rows), "exact match on visible, distinct records "
                  "(each present fault >= 0.3 of its record's harmonics) and their share")
    rep.table(pd.DataFrame(kind_rows), "exact match on visible records, by kind of record",
              note=("kind: the record's preset and whether its unbalance is fault grade (as "
                    "the run's visibility.exact_match_visible_by.preset_unbalance); n: visible "
                    "records of that kind at that SNR. " + UNBALANCE_KIND_NOTE))
