"""What a run writes and prints: the plain tables of ``metrics.json``, the text summary of
``rotorfault run`` and the example records of the report."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from ..features.dataset import probe_channels
from ..features.spectrum import order_spectrum
from ..simulate.dataset import Dataset
from .report_format import _snr_position


def json_clean(obj: Any) -> Any:
    """NaN/inf -> None, numpy scalars -> Python (strict JSON)."""
    if isinstance(obj, dict):
        return {str(k): json_clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_clean(v) for v in obj]
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return float(obj) if math.isfinite(obj) else None
    return obj


def report_tables(report: dict) -> dict[str, Any]:
    """An evaluation report (DataFrames) as the plain structure of ``metrics.json``."""
    per_label = {row["label"]: {k: row[k] for k in ("accuracy", "false_alarm_rate",
                                                    "precision", "recall", "f1", "roc_auc",
                                                    "recall_at_5pct_fa", "brier", "ece",
                                                    "support")}
                 for row in report["per_label"].to_dict("records")}
    accuracy_by_snr = {str(g): {lab: float(v) for lab, v in row.items()}
                       for g, row in report["label_accuracy_by_snr_db"].iterrows()}

    def groups(key: str) -> dict[str, dict[str, float]]:
        frame = report[key]
        return {str(g): {"n": int(r["n"]), "exact_match": float(r["exact_match"]),
                         "hamming_loss": float(r["hamming_loss"])}
                for g, r in frame.iterrows()}

    combos = report["combinations"]
    names = sorted(set(combos.index) | set(combos.columns),
                   key=lambda s: (s != "none", s.count("+"), s))
    square = combos.reindex(index=names, columns=names, fill_value=0)
    by_snr = {g: r["exact_match"] for g, r in groups("by_snr_db").items()}
    reliability = {label: {"mean_proba": curve["mean_proba"].tolist(),
                           "observed": curve["observed"].tolist(), "n": curve["n"].tolist()}
                   for label, curve in report.get("reliability", {}).items()}
    extra = {k: report[k] for k in ("visibility", "visibility_orbit", "visibility_locked")
             if k in report}
    return json_clean({**extra,
        "n": report["n"], "exact_match": report["exact_match"],
        "hamming_loss": report["hamming_loss"], "per_label": per_label,
        "reliability": reliability, "label_accuracy_by_snr": accuracy_by_snr,
        "by_snr": {"raw": by_snr}, "by_medium": groups("by_medium"),
        "by_speed_band": groups("by_speed_band"), "by_preset": groups("by_preset"),
        "combinations": {"labels": names, "counts": square.to_numpy().astype(int).tolist()}})


def record_examples(ds: Dataset, probe: str) -> dict[str, dict[str, Any]]:
    """One clean, dry record per single-fault class (and a healthy one) of the test set."""
    meta = ds.metadata[ds.metadata["good"]]
    faults = list(ds.fault_labels)
    labels = meta[faults].to_numpy()
    out = {}
    for cls in ("healthy", *faults):
        want = np.zeros(len(faults), dtype=int)
        if cls != "healthy":
            want[faults.index(cls)] = 1
        match = meta[np.all(labels == want, axis=1)]
        if match.empty:
            continue
        dry = match[match["fluid"] == 0] if "fluid" in match else match
        row = (dry if not dry.empty else match).iloc[0]
        rid = int(row["record_id"])
        sig = ds.signals(rid, channels=probe_channels(ds, probe))[0].astype(float)
        speed = float(row["speed_hz"])
        orders, amp = order_spectrum(sig[1], ds.fs, speed)
        keep = orders <= 10.5
        per_rev = ds.fs / speed
        tail = int(min(sig.shape[1], round(4 * per_rev)))
        x, y = sig[0, -tail:], sig[1, -tail:]
        out[cls] = {"orders": orders[keep], "amplitude_um": amp[keep] * 1e6,
                    "x_um": (x - x.mean()) * 1e6, "y_um": (y - y.mean()) * 1e6,
                    "speed_rpm": speed * 60.0,
                    "medium": "fluid" if int(row.get("fluid", 0)) else "dry",
                    "record_id": rid, "preset": str(row["preset"])}
    return out


def _kinds_line(vis: dict[str, Any]) -> str:
    """Where the visible shortfall sits, for the summary: the exact match over the visible
    records of each kind (``exact_match_visible_by.preset_unbalance``) at 10 dB, or at the
    lowest test SNR without 10 dB; empty where no kind has visible records there."""
    kinds = (vis.get("exact_match_visible_by") or {}).get("preset_unbalance") or {}
    keys = {k for snrs in kinds.values() for k, r in snrs.items() if r["n"]}
    if not keys:
        return ""
    key = "10" if "10" in keys else min(keys, key=lambda k: _snr_position("", k))
    parts = [f"{kind} {'–' if r['exact_match'] is None else format(r['exact_match'], '.3f')}"
             f" (n {r['n']})" for kind, snrs in kinds.items()
             if (r := snrs.get(key)) and r["n"]]
    return f"\n  by kind at {key}{' dB' if key != 'clean' else ''}: " + ", ".join(parts)


def summary_table(metrics: dict[str, Any]) -> str:
    """A short text summary of a run (printed by ``rotorfault run``)."""
    labels = metrics["labels"]
    rows = []
    for name, m in metrics["models"].items():
        snr = m["by_snr"]["raw"]
        row = {"model": name, "exact_match": m["exact_match"],
               "hamming": m["hamming_loss"]}
        for key in ("0", "20", "clean"):
            if key in snr:
                row[f"exact@{key}" + ("dB" if key != "clean" else "")] = snr[key]
        if "denoised" in m["by_snr"] and "0" in m["by_snr"]["denoised"]:
            row["exact@0dB_denoised"] = m["by_snr"]["denoised"]["0"]
        for lab in labels:
            row[f"F1 {lab}"] = m["per_label"][lab]["f1"]
        rows.append(row)
    frame = pd.DataFrame(rows)
    text = frame.to_string(index=False, float_format=lambda v: f"{v:.3f}")
    acc = metrics["models"]["feature"].get("label_accuracy_by_snr") or {}
    if acc:
        text += "\nper-label accuracy of the feature model by SNR: " + "; ".join(
            f"{k}{' dB' if k != 'clean' else ''}: " + ", ".join(
                f"{lab} {v:.3f}" for lab, v in row.items()) for k, row in acc.items())
    other = metrics.get("other_probe")
    if other:
        text += (f"\nfeature model read from the {other['probe']} probe instead: exact match "
                 + ", ".join(f"{v:.3f} at {k}{' dB' if k != 'clean' else ''}"
                             for k, v in other.items() if k != "probe"))
    vis = metrics.get("visibility")
    if vis:
        text += ("\nexact match over the records whose faults are all visible (d' >= "
                 f"{vis['visible_dprime']:g}): " + ", ".join(
                     f"{'–' if r['exact_match'] is None else format(r['exact_match'], '.3f')}"
                     f" at {k}{' dB' if k != 'clean' else ''} ({vis['share_visible'][k]:.0%} "
                     "of records)" for k, r in vis["exact_match_visible"].items()))
        text += _kinds_line(vis)
        share = vis.get("harmonic_share") or {}
        if share.get("exact_match_distinct"):
            text += (f"\n  ... and each making >= {share['distinct_share']:g} of its record's "
                     "harmonics (not masked by the rotor's own lines): " + ", ".join(
                         f"{'–' if r['exact_match'] is None else format(r['exact_match'], '.3f')}"
                         f" at {k}{' dB' if k != 'clean' else ''} (n {r['n']})"
                         for k, r in share["exact_match_distinct"].items()))
        text += "\na90 (d' at 90 % recall; ideal observer ~2.9): " + ", ".join(
            f"{lab} {'never' if r['a90'] is None else format(r['a90'], '.1f')}"
            f" (false alarms {r['false_alarm_rate']:.3f})" for lab, r in vis["labels"].items())
    nuis = metrics.get("visibility_nuisance")
    if nuis and nuis.get("labels"):
        text += (f"\nnuisance-searched d' at {nuis['snr_db']:g} dB (median, twin -> nearest "
                 "fault-free record; model recall vs the ideal's at its false alarms): "
                 + "; ".join(f"{lab} {g['median_dprime_twin']:.1f} -> "
                             f"{g['median_dprime_nuisance']:.1f}, recall "
                             f"{g['model_recall']:.2f} vs {g['ideal_recall_nuisance']:.2f} "
                             f"(n {g['n']})" for lab, g in nuis["labels"].items()))
    return text


__all__ = ["json_clean", "record_examples", "report_tables", "summary_table"]
