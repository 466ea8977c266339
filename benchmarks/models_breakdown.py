"""Where the models of ``bench_models.py`` fail: accuracy by fault severity, the
separability of each fault inside sub-groups (best single feature against the model), the
exact match with one label left out, by preset / medium / speed band, and the most frequent
wrong label combinations."""

from __future__ import annotations

import numpy as np
import pandas as pd
from models_data import design
from models_report import Report, exact, snr_name
from sklearn.metrics import roc_auc_score

from rotorfault.simulate.labels import FAULT_LABELS


def conditions(models: dict) -> list[tuple[str, object]]:
    """(model, SNR) columns of the breakdown tables."""
    conds = [("feature", None), ("feature", 10.0), ("feature", 0.0), ("feature+denoise", 0.0)]
    if "cnn" in models:
        conds += [("cnn", None), ("cnn", 0.0), ("cnn+denoise", 0.0)]
    return conds


def severity_bins(meta: pd.DataFrame) -> list[tuple[str, str, str, np.ndarray]]:
    """(label, severity, bin, mask over the test records) of the severity table; positives
    of the label unless the bin says otherwise."""
    rows = []

    def binned(label, column, edges, name, where=None):
        v = meta[column].to_numpy(dtype=float)
        pos = meta[label].to_numpy() == 1 if where is None else where
        for lo, hi in zip(edges[:-1], edges[1:]):
            m = pos & (v >= lo) & (v < hi)
            if m.any():
                rows.append((label, name, f"[{lo:g}, {hi:g})", m))

    unb = meta["unbalance"].to_numpy() == 1
    binned("unbalance", "unbalance_grade_mm_s", [0, 1.6, 4, 6.4], "grade mm/s (label 0: FP)",
           where=~unb)
    binned("unbalance", "unbalance_grade_mm_s", [16, 25, 40, 64], "grade mm/s")
    binned("crack", "crack_depth", [0.3, 0.4, 0.5, 0.6, 0.7, 0.81], "depth a/R")
    crack = meta["crack"].to_numpy() == 1
    depth = meta["crack_depth"].to_numpy(dtype=float)
    for u, uname in ((0, "healthy-grade unbalance"), (1, "fault-grade unbalance")):
        for lo, hi in ((0.3, 0.45), (0.45, 0.6), (0.6, 0.81)):
            m = crack & (unb == bool(u)) & (depth >= lo) & (depth < hi)
            if m.any():
                rows.append(("crack", f"depth, {uname}", f"[{lo:g}, {hi:g})", m))
    binned("crack", "crack_breathing", [0, 0.05, 0.1, 0.2, 0.3, 0.5],
           "breathing (std of opening f)")
    binned("crack", "crack_open_mean", [0, 0.1, 0.3, 0.7, 0.9, 1.01], "mean opening f")
    binned("crack", "crack_dk_xi_rel", [0, 0.03, 0.05, 0.1, 0.2, 0.5],
           "stiffness drop dk_xi/k0")
    binned("crack", "unbalance_grade_mm_s", [0, 2, 6.4, 25, 40, 64], "unbalance grade mm/s")
    binned("crack", "speed_ratio", [0, 0.4, 0.6, 0.8, 1.2, 1.6, 3], "speed ratio")
    binned("crack", "speed_ratio", [0, 0.4, 0.6, 0.8, 1.2, 1.6, 3],
           "speed ratio, fault-grade unbalance", where=crack & unb)
    binned("rub", "rub_clearance_ratio", [0, 0.3, 0.5, 0.7, 0.91], "clearance ratio")
    binned("rub", "contact_fraction", [0, 0.02, 0.1, 0.3, 0.6, 1.01], "contact fraction")
    for preset in sorted(meta["preset"].unique()):
        binned("rub", "contact_fraction", [0, 0.1, 0.3, 0.6, 1.01],
               f"contact fraction, {preset}",
               where=(meta["rub"].to_numpy() == 1) & (meta["preset"].to_numpy() == preset))
    for preset in sorted(meta["preset"].unique()):
        binned("rub", "rub_force_ratio", [0, 0.1, 0.3, 1, 3, 1e9],
               f"contact force / unbalance force, {preset}",
               where=(meta["rub"].to_numpy() == 1) & (meta["preset"].to_numpy() == preset))
    binned("looseness", "liftoff_fraction", [0, 0.02, 0.1, 0.3, 0.6, 1.01], "lift-off fraction")
    binned("looseness", "loose_gap_um", [0, 20, 35, 51], "gap um")
    for label in FAULT_LABELS:
        y = meta[label].to_numpy() == 1
        for u, uname in ((0, "healthy-grade unbalance"), (1, "fault-grade unbalance")):
            if label != "unbalance":
                m = y & (unb == bool(u))
                rows.append((label, "unbalance label", uname, m))
        for preset in sorted(meta["preset"].unique()):
            rows.append((label, "preset", preset, y & (meta["preset"].to_numpy() == preset)))
        for medium in ("dry", "immersed"):
            rows.append((label, "medium", medium, y & (meta["medium"].to_numpy() == medium)))
        for band in ("below", "near", "above"):
            rows.append((label, "speed band", band, y & (meta["speed_band"].to_numpy() == band)))
        rows.append((label, "label absent", "FP rate", ~y))
    return [r for r in rows if r[3].any()]


def best_single_feature(X: pd.DataFrame, y: np.ndarray) -> tuple[float, str]:
    """Largest ROC-AUC of one feature alone (either direction), NaN filled by the median."""
    if np.unique(y).size < 2:
        return np.nan, ""
    best, name = 0.5, ""
    for col in X.columns:
        v = X[col].to_numpy(dtype=float)
        if not np.isfinite(v).any() or np.nanstd(v) == 0:
            continue
        v = np.where(np.isfinite(v), v, np.nanmedian(v))
        a = roc_auc_score(y, v)
        a = max(a, 1 - a)
        if a > best:
            best, name = a, col
    return float(best), name


def severity_table(rep: Report, results: dict, conds, te_meta: pd.DataFrame) -> None:
    """The "Accuracy by fault severity" section."""
    rep.heading("Accuracy by fault severity (test set)")
    rows = []
    for label, sev, bin_, mask in severity_bins(te_meta):
        k = FAULT_LABELS.index(label)
        row = {"label": label, "by": sev, "bin": bin_, "n": int(mask.sum())}
        for name, snr in conds:
            P = results[name, snr][1]
            row[f"{name} {snr_name(snr)}"] = float(P[mask, k].mean())
        rows.append(row)
    rep.table(pd.DataFrame(rows), note=(
        "cells: share of the bin's records predicted positive for the label: the recall for "
        "records that carry the fault; the false-positive rate in rows 'label absent' and "
        "'label 0'. Bins [lo, hi). Unbalance grade G = e*omega (fault >= 16 mm/s, healthy "
        "0.4-6.3 mm/s). speed ratio = speed / first critical. Crack breathing and mean "
        "opening: the opening f(t) of the crack rebuilt from the stored positions "
        "(crack_breathing_statistics; std 0.354 = full cosine breathing, mean 0 = closed all "
        "the time). Contact force: stator stiffness x peak penetration over m2 e omega^2."))


def separability_table(rep: Report, results: dict, te_meta: pd.DataFrame, test_raw: dict,
                       fm_raw) -> None:
    """The "Separability inside sub-groups" section (raw feature model)."""
    X_clean, Y_clean = design(te_meta, test_raw[None], fm_raw.feature_names_in_)
    X_10, _ = design(te_meta, test_raw[10.0], fm_raw.feature_names_in_)
    p_clean, p_10 = results["feature", None][2], results["feature", 10.0][2]
    unb = te_meta["unbalance"].to_numpy() == 1
    crack = te_meta["crack"].to_numpy() == 1
    depth = te_meta["crack_depth"].to_numpy(dtype=float)
    rows = []

    def sep(label, group, mask_pos, mask_neg):
        k = FAULT_LABELS.index(label)
        m = mask_pos | mask_neg
        y = Y_clean[m, k]
        if np.unique(y).size < 2 or min(mask_pos.sum(), mask_neg.sum()) < 10:
            return
        auc_f, feat = best_single_feature(X_clean[m], y)
        null, _ = best_single_feature(X_clean[m], np.random.default_rng(0).permutation(y))
        rows.append({"label": label, "group": group, "n pos": int(mask_pos.sum()),
                     "n neg": int(mask_neg.sum()),
                     "model AUC (clean)": roc_auc_score(y, p_clean[m, k]),
                     "best single-feature AUC": auc_f, "feature": feat,
                     "same, shuffled labels": null,
                     "model AUC (10 dB)": roc_auc_score(y, p_10[m, k]),
                     "best single-feature AUC (10 dB)": best_single_feature(X_10[m], y)[0]})

    for label in FAULT_LABELS:
        y = te_meta[label].to_numpy() == 1
        sep(label, "all", y, ~y)
        if label != "unbalance":
            sep(label, "healthy-grade unbalance", y & ~unb, ~y & ~unb)
            sep(label, "fault-grade unbalance", y & unb, ~y & unb)
        for preset in sorted(te_meta["preset"].unique()):
            pm = te_meta["preset"].to_numpy() == preset
            sep(label, f"preset {preset}", y & pm, ~y & pm)
    for u, uname in ((False, "healthy-grade unbalance"), (True, "fault-grade unbalance")):
        for lo, hi in ((0.3, 0.45), (0.45, 0.6), (0.6, 0.81)):
            pos = crack & (unb == u) & (depth >= lo) & (depth < hi)
            sep("crack", f"depth [{lo:g}, {hi:g}), {uname}", pos, ~crack & (unb == u))
    # the crack next to each combination of the other faults: masked or not
    rub, loose = (te_meta[lab].to_numpy() == 1 for lab in ("rub", "looseness"))
    for preset in sorted(te_meta["preset"].unique()):
        pm = te_meta["preset"].to_numpy() == preset
        for u, uname in ((False, "healthy-grade unbalance"), (True, "fault-grade unbalance")):
            for r, lo_, oname in ((0, 0, "no rub, no looseness"), (1, 0, "with rub"),
                                  (0, 1, "with looseness"), (1, 1, "with rub + looseness")):
                ctx = pm & (unb == u) & (rub == bool(r)) & (loose == bool(lo_))
                sep("crack", f"{preset}, {uname}, {oname}", crack & ctx, ~crack & ctx)
    rep.heading("Separability inside sub-groups (clean test records)")
    rep.table(pd.DataFrame(rows), note=(
        "model AUC: ROC-AUC of the raw feature model's calibrated probability inside the group;"
        " best single-feature AUC: the best one feature alone does (max of AUC, 1 - AUC over "
        "all features). Near 0.5 for both = the fault leaves no trace in these features for "
        "those records; 'same, shuffled labels' is that maximum over features when the labels "
        "are shuffled: the level reached by chance at this group size. The 10 dB columns are "
        "the same on the 10 dB test features. Groups with fewer than 10 records on a side are "
        "left out."))


def label_cost_table(rep: Report, results: dict, conds) -> None:
    """Exact match with one label left out."""
    rows = []
    for name, snr in conds:
        Y, P, _ = results[name, snr]
        row = {"model": name, "SNR": snr_name(snr), "all labels": exact(Y, P)}
        for k, lab in enumerate(FAULT_LABELS):
            keep = [j for j in range(len(FAULT_LABELS)) if j != k]
            row[f"without {lab}"] = exact(Y[:, keep], P[:, keep])
        keep = [FAULT_LABELS.index(lab) for lab in ("unbalance", "looseness")]
        row["unbalance + looseness only"] = exact(Y[:, keep], P[:, keep])
        rows.append(row)
    rep.table(pd.DataFrame(rows), "exact match with one label left out (diagnostic)", note=(
        "the share of test records whose remaining labels are all right: how much of the "
        "exact-match shortfall each label carries."))


def group_tables(rep: Report, results: dict, conds, te_meta: pd.DataFrame) -> None:
    """The "Exact match by preset, medium and speed band" section."""
    rep.heading("Exact match by preset, medium and speed band")
    rows = []
    for gname in ("preset", "medium", "speed_band"):
        g = te_meta[gname].to_numpy()
        for value in sorted(np.unique(g)):
            m = g == value
            row = {"group": gname, "value": value, "n": int(m.sum())}
            for name, snr in conds:
                Y, P, _ = results[name, snr]
                row[f"{name} {snr_name(snr)}"] = exact(Y[m], P[m])
            rows.append(row)
    rep.table(pd.DataFrame(rows))
    rows = []
    Y, P, _ = results["feature", 10.0]
    for gname in ("preset", "medium", "speed_band"):
        g = te_meta[gname].to_numpy()
        for value in sorted(np.unique(g)):
            m = g == value
            row = {"group": gname, "value": value, "n": int(m.sum())}
            for k, lab in enumerate(FAULT_LABELS):
                row[f"{lab} error"] = float(np.mean(Y[m, k] != P[m, k]))
            rows.append(row)
    rep.table(pd.DataFrame(rows), "per-label error rate (FN + FP) / n, feature model, 10 dB")


def confusion_tables(rep: Report, results: dict) -> None:
    """The "Most frequent wrong label combinations" section (feature model)."""
    rep.heading("Most frequent wrong label combinations (feature model)")

    def combo(v):
        return "+".join(n for n, b in zip(FAULT_LABELS, v) if b) or "none"

    for snr in (None, 0.0):
        Y, P, _ = results["feature", snr]
        wrong = ~np.all(Y == P, axis=1)
        pairs = pd.Series([f"{combo(t)} -> {combo(p)}" for t, p in zip(Y[wrong], P[wrong])])
        top = pairs.value_counts().head(10).rename("records").reset_index()
        top.columns = ["true -> predicted", "records"]
        rep.table(top, f"{snr_name(snr)}: {int(wrong.sum())} wrong of {len(Y)}")
