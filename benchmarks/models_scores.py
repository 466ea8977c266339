"""Scores of the main models of ``bench_models.py`` on the test set at each SNR: exact match,
Hamming loss, per-label F1 / AUC / calibration / recall / false positives, the decision
thresholds, and the goals table."""

from __future__ import annotations

import numpy as np
import pandas as pd
from models_context import context_goal_rows
from models_data import SNRS
from models_report import Report, exact, snr_name
from scipy.stats import binomtest

from rotorfault.models import multilabel_report
from rotorfault.simulate.labels import FAULT_LABELS

GOAL_HIGH_SNR, GOAL_LOW_SNR, GOAL_ROTOR = 0.97, 0.85, 0.90

#: (model name, SNR) -> (labels, predictions, probabilities) over the good test records.
Results = dict[tuple[str, object], tuple[np.ndarray, np.ndarray, np.ndarray]]


def snr_tables(rep: Report, results: Results, names: list[str], models: dict,
               n_test: int, test_seed: int) -> None:
    """The "Test set by SNR" section."""
    rep.heading(f"Test set by SNR ({n_test} good records, seed {test_seed})")
    rows = []
    for snr in SNRS:
        row = {"SNR": snr_name(snr)}
        for name in names:
            Y, P, _ = results[name, snr]
            row[f"{name} exact"] = exact(Y, P)
            row[f"{name} hamming"] = float(np.mean(Y != P))
        rows.append(row)
    rep.table(pd.DataFrame(rows), "exact match and Hamming loss")

    def per_label_table(snrs, scores: dict[str, str]) -> pd.DataFrame:
        """One row per model and SNR; for each (column prefix, multilabel_report per-label
        score) in ``scores``, one column per label."""
        rows = []
        for name in names:
            for snr in snrs:
                Y, P, p = results[name, snr]
                r = multilabel_report(Y, P, p, label_names=FAULT_LABELS)["per_label"]
                row = {"model": name, "SNR": snr_name(snr)}
                for prefix, score in scores.items():
                    row.update({f"{prefix} {lab}": v for lab, v in zip(r["label"], r[score])})
                rows.append(row)
        return pd.DataFrame(rows)

    rep.table(per_label_table(SNRS, {"F1": "f1", "AUC": "roc_auc"}),
              "per-label F1 and ROC-AUC")
    rep.table(per_label_table((None, 10.0, 0.0), {"ECE": "ece", "Brier": "brier"}),
              "calibration of the probabilities", note=(
                  "ECE: expected calibration error (10 equal-width bins; 0 = the probabilities "
                  "are the observed frequencies); Brier: mean squared error of the probability "
                  "(0.25 = a constant 0.5). The training SNR is drawn from 0-40 dB, so a fixed "
                  "test SNR is a shifted condition for the calibration."))
    rows = []
    for name in names:
        for snr in (None, 10.0, 0.0):
            Y, P, _ = results[name, snr]
            row = {"model": name, "SNR": snr_name(snr)}
            for k, lab in enumerate(FAULT_LABELS):
                row[f"recall {lab}"] = float(P[Y[:, k] == 1, k].mean())
                row[f"FP rate {lab}"] = float(P[Y[:, k] == 0, k].mean())
            rows.append(row)
    rep.table(pd.DataFrame(rows), "per-label recall and false-positive rate")
    rows = []
    for name in ("feature", "feature+denoise"):
        thr = models[name].thresholds_
        row = {"model": name, **{f"threshold {lab}": float(t) for lab, t in
                                 zip(FAULT_LABELS, thr)}}
        for snr in (None, 10.0, 0.0):
            Y, P, p = results[name, snr]
            row[f"exact {snr_name(snr)} tuned"] = exact(Y, P)
            row[f"exact {snr_name(snr)} at 0.5"] = exact(Y, (p >= 0.5).astype(int))
        rows.append(row)
    rep.table(pd.DataFrame(rows), "decision thresholds: tuned on the validation split "
              f"(threshold_metric={models['feature'].threshold_metric!r}) against 0.5 on the "
              "calibrated probability (diagnostic)")


def goals_table(rep: Report, results: Results, names: list[str], rotor_table: pd.DataFrame,
                context: dict) -> None:
    """The "Goals" section."""
    rep.heading("Goals")
    rows = []
    for name in names:
        hi = {snr: exact(*results[name, snr][:2]) for snr in SNRS if snr is None or snr >= 10}
        worst_snr = min(hi, key=hi.get)
        rows.append({"goal": f"exact match >= {GOAL_HIGH_SNR} at every SNR >= 10 dB",
                     "model": name, "value": hi[worst_snr],
                     "detail": f"worst at {snr_name(worst_snr)}; pooled "
                               f"{np.mean(list(hi.values())):.3f}",
                     "result": "PASS" if hi[worst_snr] >= GOAL_HIGH_SNR else "MISS"})
    for name in names:
        e0 = exact(*results[name, 0.0][:2])
        rows.append({"goal": f"exact match >= {GOAL_LOW_SNR} at 0 dB", "model": name,
                     "value": e0, "detail": "",
                     "result": "PASS" if e0 >= GOAL_LOW_SNR else "MISS"})
    for raw, den in (("feature", "feature+denoise"), ("cnn", "cnn+denoise")):
        if (den, 0.0) not in results:
            continue
        Y, P_raw, _ = results[raw, 0.0]
        _, P_den, _ = results[den, 0.0]
        hit_raw, hit_den = np.all(Y == P_raw, axis=1), np.all(Y == P_den, axis=1)
        gain = hit_den.mean() - hit_raw.mean()
        b, c = int(np.sum(hit_den & ~hit_raw)), int(np.sum(hit_raw & ~hit_den))
        p_value = binomtest(b, b + c).pvalue if b + c else 1.0    # McNemar, exact
        rows.append({"goal": "wavelet denoising improves the 0 dB exact match",
                     "model": f"{den} vs {raw}", "value": float(gain),
                     "detail": f"{hit_raw.mean():.3f} -> {hit_den.mean():.3f}; right only with "
                               f"denoising {b}, only without {c} (McNemar exact p = "
                               f"{p_value:.2f})",
                     "result": "MISS" if gain <= 0 else (
                         "PASS" if p_value < 0.05 else "higher, not significant (p >= 0.05)")})
    for _, r in rotor_table.iterrows():
        if r["factor"] != rotor_table["factor"].iloc[0]:
            continue
        rows.append({"goal": f"held-out rotor range exact match >= {GOAL_ROTOR} "
                             "(worst SNR >= 10 dB)",
                     "model": f"feature, {r['factor']} {r['train on']}",
                     "value": r["worst >=10 dB"],
                     "detail": f"clean {r['clean']:.3f}, control {r['clean ctrl']:.3f}",
                     "result": "PASS" if r["worst >=10 dB"] >= GOAL_ROTOR else "MISS"})
    rows += context_goal_rows(context)
    rep.table(pd.DataFrame(rows))
