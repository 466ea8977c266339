"""Benchmark of the model stage: train and evaluate the feature classifier (on raw and on
wavelet-denoised features) and the waveform CNN (on raw and on wavelet-denoised waveforms) on
generated data; print every table.

Data: two datasets from the built-in default generation config (both presets, dry and
immersed, every fault combination, rotor parameters randomised), one to train on and one with
another seed to test on.  Training records carry measurement noise at an SNR drawn per record
from 0-40 dB; the test set is scored at 0, 5, 10, 20, 30, 40 dB and clean.  On top of that:
a held-out rotor parameter range (train on one half of a randomised factor's range, test on
the other half, against a control trained on as many records from the whole range), accuracy
by fault severity (recall per severity bin, including how much each crack really breathed and
how hard the stator pushed), by preset, medium and speed band, a context-only classifier per
label (speed, preset and medium alone must not predict a fault), the separability of each fault
inside sub-groups (the crack next to each combination of the other faults), the exact match
with one label left out, a learning curve and the calibration of the probabilities, so that a
fault that is physically hard to see in some records shows as evidence rather than being
hidden by narrower generated ranges.

    python benchmarks/bench_models.py                       # full run (5120 / 1280 records)
    python benchmarks/bench_models.py --quick --skip-cnn    # smoke run
    python benchmarks/bench_models.py --work /tmp/bench_models --out /tmp/bench_models/r.md

Datasets, feature tables and models are cached under ``--work``; generation resumes, so an
interrupted run continues where it stopped and a re-run only re-scores.
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import binomtest
from sklearn.metrics import roc_auc_score

from rotorfault.features.dataset import dataset_features
from rotorfault.features.wavelet import denoise_records
from rotorfault.models import (
    FeatureClassifier,
    ModelFileError,
    WaveformCNN,
    holdout_split,
    load,
    multilabel_report,
    read_card,
    save,
    training,
)
from rotorfault.models.training import (
    CNN_CHANNELS,
    train_cnn_model,
    train_feature_model,
)
from rotorfault.models.waveform_cnn import cnn_inputs, resample_to_revolutions
from rotorfault.simulate.breathing import crack_breathing_statistics
from rotorfault.simulate.config import SPEED_BANDS, load_config
from rotorfault.simulate.dataset import Dataset, generate_dataset, inactive_summary
from rotorfault.simulate.labels import FAULT_LABELS

#: Test conditions: SNR in dB, None = clean.
SNRS = (0.0, 5.0, 10.0, 20.0, 30.0, 40.0, None)
#: Training SNR range (dB), drawn uniformly per record.
TRAIN_SNR = (0.0, 40.0)
DENOISE = "universal"
GOAL_HIGH_SNR, GOAL_LOW_SNR, GOAL_ROTOR = 0.97, 0.85, 0.90
#: Context alone (speed, preset, medium) must not predict a label: cross-validated ROC-AUC.
GOAL_CONTEXT_AUC = 0.6
#: Inputs of the context-only classifiers (preset and medium one-hot in every one).
CONTEXT_INPUTS = {"speed ratio, preset, medium": ("speed_ratio",),
                  "speed (rpm), preset, medium": ("speed_rpm",),
                  "speed ratio + rpm, preset, medium": ("speed_ratio", "speed_rpm")}


def snr_name(snr) -> str:
    return "clean" if snr is None else f"{snr:g} dB"


# -- output ------------------------------------------------------------------------------------
class Report:
    """Prints sections as they are ready and keeps them for the Markdown file."""

    def __init__(self) -> None:
        self.md: list[str] = []

    def text(self, line: str = "") -> None:
        print(line, flush=True)
        self.md.append(line + "\n")

    def heading(self, title: str) -> None:
        print(f"\n=== {title} ===", flush=True)
        self.md.append(f"\n## {title}\n")

    def table(self, frame: pd.DataFrame, title: str | None = None, note: str | None = None,
              index: bool = False) -> None:
        shown = frame.reset_index() if index else frame
        shown = shown.map(_fmt)
        if title:
            print(f"\n-- {title} --")
            self.md.append(f"\n**{title}**\n")
        print(shown.to_string(index=False), flush=True)
        cols = [str(c) for c in shown.columns]
        rows = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        rows += ["| " + " | ".join(str(v) for v in r) + " |" for r in shown.to_numpy()]
        self.md.append("\n" + "\n".join(rows) + "\n")
        if note:
            print(note, flush=True)
            self.md.append("\n" + note + "\n")

    def write(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
        tmp.write_text("# rotorfault model benchmark\n" + "".join(self.md))
        os.replace(tmp, path)


def _fmt(v):
    if isinstance(v, float | np.floating):
        return "-" if not np.isfinite(v) else f"{v:.3f}"
    return v


#: One entry per cached item looked up: True when it came from the work dir.
CACHE_LOG: list[bool] = []


class Stages:
    """Wall time of each stage."""

    def __init__(self) -> None:
        self.rows: list[tuple[str, float, str]] = []

    def run(self, name: str, fn, note: str = ""):
        t = time.perf_counter()
        print(f"[{time.strftime('%H:%M:%S')}] {name} ...", flush=True)
        before = len(CACHE_LOG)
        out = fn()
        dt = time.perf_counter() - t
        hits = CACHE_LOG[before:]
        if hits and all(hits):
            note = (note + "; " if note else "") + "from the work-dir cache"
        elif any(hits):
            note = (note + "; " if note else "") + f"{sum(hits)} of {len(hits)} items cached"
        self.rows.append((name, dt, note))
        print(f"[{time.strftime('%H:%M:%S')}] {name}: {dt:.1f} s", flush=True)
        return out

    def frame(self) -> pd.DataFrame:
        return pd.DataFrame(self.rows, columns=["stage", "seconds", "note"])


def atomic_parquet(frame: pd.DataFrame, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    frame.to_parquet(tmp, index=False)
    os.replace(tmp, path)


# -- data --------------------------------------------------------------------------------------
def make_dataset(work: Path, role: str, n: int, seed: int) -> Dataset:
    path = work / "data" / f"{role}-n{n}-seed{seed}"
    cfg = load_config(None, n_records=n, seed=seed)
    CACHE_LOG.append((path / "metadata.parquet").exists())
    t0 = time.perf_counter()
    last = [0.0]

    def progress(done: int, total: int, flagged: int) -> None:
        now = time.perf_counter() - t0
        if done == total or now - last[0] > 30:
            last[0] = now
            rate = done / max(now, 1e-9)
            print(f"  {role}: {done}/{total} records ({flagged} flagged), {now:.0f} s, "
                  f"{rate:.1f} records/s incl. resumed shards", flush=True)

    return generate_dataset(path, cfg, progress=progress)


def good_meta(ds: Dataset) -> pd.DataFrame:
    meta = ds.metadata.set_index("record_id", drop=False).loc[ds.good]
    ratio = meta["speed_ratio"].to_numpy()
    meta["speed_band"] = np.select([(ratio >= lo) & (ratio < hi) for lo, hi, _ in SPEED_BANDS],
                                   [name for _, _, name in SPEED_BANDS], default="?")
    meta["medium"] = np.where(meta["fluid"] == 1, "immersed", "dry")
    meta["loose_gap_um"] = meta["loose_gap"] * 1e6
    # peak stator contact force (stiffness x peak penetration) over the unbalance force
    meta["rub_force_ratio"] = (meta["rub_stiffness"] * meta["max_penetration_m"]
                               / (meta["m2"] * meta["unbalance_e"] * meta["omega"] ** 2))
    return meta


def data_summary(ds: Dataset, role: str) -> dict:
    m = ds.metadata
    good = m[m["good"]]
    row = {"set": role, "seed": int(ds.info["config"]["seed"]), "records": len(m),
           "good": len(good), "flagged": int((~m["good"]).sum())}
    for lab in FAULT_LABELS:
        row[f"{lab} share"] = float(good[lab].mean())
        row[f"{lab} cleared"] = int(m["relabelled"].str.contains(lab).sum())
    row["immersed share"] = float(good["fluid"].mean())
    row["lab share"] = float((good["preset"] == "lab").mean())
    return row


def features(work: Path, ds: Dataset, tag: str, snr, denoise=None) -> pd.DataFrame:
    """Feature table of the good records (cached per dataset fingerprint and condition)."""
    path = work / "features" / f"{ds.path.name}-{ds.info['fingerprint'][:12]}-{tag}.parquet"
    if path.exists():
        feats = pd.read_parquet(path)
        if np.array_equal(feats["record_id"].to_numpy(), ds.good):
            CACHE_LOG.append(True)
            return feats
    CACHE_LOG.append(False)
    feats = dataset_features(ds, snr_db=snr, denoise=denoise)
    atomic_parquet(feats, path)
    return feats


def design(meta: pd.DataFrame, feats: pd.DataFrame, columns=None):
    """Model input (features + the medium, as training does) and labels."""
    m = meta.loc[feats["record_id"].to_numpy()]
    X = feats.drop(columns=["record_id", "snr_db"]).assign(
        fluid=m["fluid"].to_numpy().astype(float))
    if columns is not None:
        X = X[list(columns)]
    return X, m[list(FAULT_LABELS)].to_numpy().astype(int)


#: Points per revolution ``train_cnn_model`` uses, and its default number of revolutions.
CNN_LIB_LAYOUT = (int(getattr(training, "CNN_SAMPLES_PER_REV", 64)), 16)


def cnn_layout(datasets: list[Dataset]) -> tuple[int, int]:
    """(samples_per_rev, n_revs) that every record of the datasets allows, found by asking
    ``resample_to_revolutions`` itself (it refuses records holding fewer than ``n_revs``
    revolutions and a grid too fine for the sample rate): the library's points per
    revolution, halved until the fastest record passes; at most 16 revolutions."""
    fs, n = datasets[0].fs, datasets[0].n_samples
    speeds = np.concatenate([ds.metadata.loc[ds.metadata["good"], "speed_hz"].to_numpy()
                             for ds in datasets])
    n_revs = min(CNN_LIB_LAYOUT[1], int(np.floor(speeds.min() * n / fs)))
    spr = CNN_LIB_LAYOUT[0]
    while spr > 4:
        try:
            resample_to_revolutions(np.zeros((2, 1, n)), fs, [speeds.min(), speeds.max()],
                                    samples_per_rev=spr, n_revs=n_revs)
            break
        except ValueError:
            spr //= 2
    return spr, n_revs


def cnn_via_library(layout: tuple[int, int]) -> bool:
    """Whether ``train_cnn_model`` can build inputs of this layout."""
    takes_revs = "n_revs" in inspect.signature(train_cnn_model).parameters
    return layout[0] == CNN_LIB_LAYOUT[0] and (takes_revs or layout[1] == CNN_LIB_LAYOUT[1])


def cnn_design(ds: Dataset, ids: np.ndarray, snr, layout, denoise=None, batch: int = 256
               ) -> np.ndarray:
    """CNN inputs as ``train_cnn_model`` builds them (disk and journal probes, optionally
    wavelet-denoised, medium and size channels), in batches, with the given
    (samples_per_rev, n_revs)."""
    meta = ds.metadata.iloc[ids]
    out = []
    for k in range(0, ids.size, batch):
        chunk = ids[k: k + batch]
        s = None if snr is None else (snr if np.ndim(snr) == 0 else snr[k: k + batch])
        sig = ds.signals(chunk, channels=CNN_CHANNELS, snr_db=s)
        mm = meta.iloc[k: k + batch]
        if denoise is not None:
            sig = denoise_records(sig, ds.fs, mm["speed_hz"].to_numpy(), denoise)
        out.append(cnn_inputs(sig, ds.fs, mm["speed_hz"].to_numpy(), mm["fluid"].to_numpy(),
                              samples_per_rev=layout[0], n_revs=layout[1]))
    return np.concatenate(out)


# -- models ------------------------------------------------------------------------------------
def cached_model(work: Path, name: str, key: str, fit):
    """Load the model saved under ``name`` if it was made with ``key``, else fit and save it.
    Returns (model, training seconds, cached?, card extra)."""
    path = work / "models" / name
    if (path / "card.json").exists():
        try:
            card = read_card(path)
            if card.get("bench_key") == key:
                CACHE_LOG.append(True)
                return load(path), float(card.get("train_s", np.nan)), True, card
        except ModelFileError as exc:
            print(f"  {name}: cached model not usable ({exc}); refitting", flush=True)
    CACHE_LOG.append(False)
    t = time.perf_counter()
    model, extra = fit()
    dt = time.perf_counter() - t
    extra = {**extra, "bench_key": key, "train_s": dt}
    save(model, path, extra=extra)
    return model, dt, False, extra


# -- scoring -----------------------------------------------------------------------------------
def exact(Y, P) -> float:
    return float(np.mean(np.all(Y == P, axis=1)))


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


def context_auc(meta: pd.DataFrame, speed_columns=("speed_ratio", "speed_rpm"), *,
                folds: int = 5, seed: int = 0) -> dict[str, float]:
    """Cross-validated ROC-AUC, per fault label (the final labels), of a classifier that sees
    only the context of a record: the speed columns, the preset and the medium (one-hot).
    A gradient-boosted tree model per label (``folds``-fold stratified, out-of-fold
    probabilities), so any shape of dependence counts; 0.5 = the context says nothing about
    the label.  NaN for a label with one class only."""
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.model_selection import StratifiedKFold, cross_val_predict

    X = meta[list(speed_columns)].astype(float).assign(
        fluid=meta["fluid"].to_numpy(dtype=float))
    for preset in sorted(meta["preset"].unique())[1:]:
        X[f"preset_{preset}"] = (meta["preset"].to_numpy() == preset).astype(float)
    out = {}
    for label in FAULT_LABELS:
        y = meta[label].to_numpy().astype(int)
        if np.unique(y).size < 2 or np.bincount(y).min() < folds:
            out[label] = np.nan
            continue
        model = HistGradientBoostingClassifier(max_iter=100, learning_rate=0.1,
                                               max_leaf_nodes=15, random_state=seed)
        cv = StratifiedKFold(folds, shuffle=True, random_state=seed)
        p = cross_val_predict(model, X.to_numpy(), y, cv=cv, method="predict_proba")[:, 1]
        out[label] = float(roc_auc_score(y, p))
    return out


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


def main() -> int:
    parser = argparse.ArgumentParser(description=" ".join(__doc__.split("\n\n")[0].split()))
    parser.add_argument("--train-n", type=int, default=5120)
    parser.add_argument("--test-n", type=int, default=1280)
    parser.add_argument("--train-seed", type=int, default=0)
    parser.add_argument("--test-seed", type=int, default=1)
    parser.add_argument("--work", default=str(Path(tempfile.gettempdir()) / "bench_models"),
                        help="datasets, feature tables and models are cached here "
                             "(default: %(default)s)")
    parser.add_argument("--quick", action="store_true", help="small sizes (320 / 160)")
    parser.add_argument("--skip-cnn", action="store_true")
    # WaveformCNN defaults are width 16 and 80 epochs.  On this 2-core machine (5120 records,
    # 64 samples/rev x 14 revs) width 8 took 5.2 min for 60 epochs (best validation loss
    # 0.375, still falling) and 7.9 min for 150 (0.356; exact match at 10 dB 0.317 -> 0.355)
    parser.add_argument("--cnn-epochs", type=int, default=None,
                        help="default 150 (WaveformCNN: 80; quick: 6)")
    parser.add_argument("--cnn-width", type=int, default=8,
                        help="first-layer channels (default 8; WaveformCNN: 16)")
    parser.add_argument("--cnn-patience", type=int, default=15)
    parser.add_argument("--rotor-params", default="k0,m2,c2",
                        help="randomised factors for held-out range splits (comma separated;"
                             " the goal is scored on the first)")
    parser.add_argument("--out", help="also write the tables as Markdown to this file")
    args = parser.parse_args()
    if args.quick:
        args.train_n, args.test_n = min(args.train_n, 320), min(args.test_n, 160)
    epochs = args.cnn_epochs or (6 if args.quick else 150)
    if args.train_seed == args.test_seed:
        parser.error("--train-seed and --test-seed must differ (held-out seed)")
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    rep = Report()
    st = Stages()
    t_all = time.perf_counter()
    rep.text(f"rotorfault model benchmark: train {args.train_n} records (seed {args.train_seed}),"
             f" test {args.test_n} records (seed {args.test_seed}), work dir {work}")

    # -- data --
    train = st.run("generate train set", lambda: make_dataset(work, "train", args.train_n,
                                                              args.train_seed))
    test = st.run("generate test set", lambda: make_dataset(work, "test", args.test_n,
                                                            args.test_seed))
    tr_meta, te_meta = good_meta(train), good_meta(test)
    # how much each test crack actually opened and breathed (severity table), rebuilt from the
    # stored positions
    te_meta = te_meta.join(crack_breathing_statistics(test, test.good))
    rep.heading("Data")
    rep.table(pd.DataFrame([data_summary(train, "train"), data_summary(test, "test")]),
              note="share: among good records; cleared: labelled fault never became "
                   "physically active in max_attempts draws, so the generator cleared the "
                   "label (column `relabelled`).")
    rows = []
    for (preset, band), g in tr_meta.groupby(["preset", "speed_band"]):
        rows.append({"preset": preset, "speed band": band, "records": len(g),
                     **{f"{lab} share": float(g[lab].mean()) for lab in FAULT_LABELS},
                     "median speed ratio": float(g["speed_ratio"].median())})
    rep.table(pd.DataFrame(rows), "train set: label shares by preset and speed band",
              note="final labels (after clearing faults that never became physically active). "
                   "The generator draws preset, speed band and label combination together "
                   "(balanced inside every preset and band) and redraws only inside the band, "
                   "so the shares differ from 0.5 only where a fault could not be made "
                   "active there (next table).")
    rep.table(inactive_summary(train.metadata),
              "train set: share of each fault's target records left inactive, by preset and "
              "speed band drawn for", note=(
                  "targets: good records drawn with the fault; inactive: share of them whose "
                  "fault never became physically active in the band (no rub contact, no "
                  "housing lift-off, or a fault-grade unbalance above the eccentricity cap), "
                  "so its label was cleared."))
    context = {(role, name): context_auc(meta, cols, seed=args.train_seed)
               for role, meta in (("train", tr_meta), ("test", te_meta))
               for name, cols in CONTEXT_INPUTS.items()}
    rep.table(pd.DataFrame([{"set": role, "inputs": name, **{f"AUC {lab}": v[lab]
                                                             for lab in FAULT_LABELS}}
                            for (role, name), v in context.items()]),
              f"context-only classifiers (goal: AUC <= {GOAL_CONTEXT_AUC} for every label)",
              note="cross-validated ROC-AUC (5 folds) of a gradient-boosted tree model per "
                   "label that sees only the record's context: speed ratio (and speed in "
                   "rpm), preset and medium, on the final labels of the good records. 0.5: "
                   "the context says nothing about the label; above the goal a model can "
                   "learn the fault from where the record was drawn instead of from its "
                   "vibration.")
    flags = pd.concat([train.metadata.assign(set="train"), test.metadata.assign(set="test")])
    flags = flags[~flags["good"]].groupby(["set", "status"]).size()
    if len(flags):
        rep.table(flags.rename("records").reset_index(), "flagged records by status")

    # -- features --
    train_snr = np.random.default_rng(args.train_seed).uniform(*TRAIN_SNR, train.good.size)
    f_raw = st.run("features: train, raw, SNR drawn 0-40 dB",
                   lambda: features(work, train, "drawn0-40", train_snr))
    f_den = st.run(f"features: train, denoised ({DENOISE}), SNR drawn 0-40 dB",
                   lambda: features(work, train, f"drawn0-40-{DENOISE}", train_snr, DENOISE))
    test_raw, test_den = {}, {}

    def test_features():
        for snr in SNRS:
            tag = "clean" if snr is None else f"snr{snr:g}"
            test_raw[snr] = features(work, test, tag, snr)
            test_den[snr] = features(work, test, f"{tag}-{DENOISE}", snr, DENOISE)

    st.run(f"features: test, raw + denoised, {len(SNRS)} conditions", test_features)

    # -- models --
    # the key holds the estimator's default parameters: a changed default refits
    fparams = json.dumps(FeatureClassifier().get_params(), sort_keys=True, default=str)
    fkey = (f"{train.info['fingerprint']}|{args.train_n}|{args.train_seed}|{TRAIN_SNR}|"
            f"{fparams}")
    fm_raw, t_raw, c_raw, _ = st.run(
        "train feature model (raw)", lambda: cached_model(
            work, f"feature-raw-n{args.train_n}", fkey + "|raw",
            lambda: train_feature_model(train, features=f_raw, seed=args.train_seed)))
    fm_den, t_den, c_den, _ = st.run(
        "train feature model (denoised)", lambda: cached_model(
            work, f"feature-{DENOISE}-n{args.train_n}", fkey + f"|{DENOISE}",
            lambda: train_feature_model(train, features=f_den, seed=args.train_seed)))
    models = {"feature": fm_raw, "feature+denoise": fm_den}
    cnn_denoise: dict[str, str | None] = {}       # CNN models and the denoising of their inputs
    train_times = [("feature model (raw)", t_raw, c_raw, len(f_raw), ""),
                   ("feature model (denoised)", t_den, c_den, len(f_den), "")]
    if not args.skip_cnn:
        cparams = {"epochs": epochs, "width": args.cnn_width, "patience": args.cnn_patience}
        layout = cnn_layout([train, test])
        speeds = pd.concat([tr_meta["speed_hz"], te_meta["speed_hz"]])
        slow = int((speeds * train.n_samples / train.fs < CNN_LIB_LAYOUT[1]).sum())
        why = (f"{slow} of {len(speeds)} records hold fewer than {CNN_LIB_LAYOUT[1]} "
               f"revolutions (slowest {speeds.min():.1f} Hz, fastest {speeds.max():.0f} Hz)")
        if cnn_via_library(layout):
            cnn_how = (f"train_cnn_model, {layout[0]} samples/rev x {layout[1]} revolutions"
                       + (f" ({why})" if layout[1] != CNN_LIB_LAYOUT[1] else ""))
        else:
            cnn_how = (
                f"train_cnn_model cannot build these records' inputs ({why}; at "
                f"{CNN_LIB_LAYOUT[0]} samples/rev resample_to_revolutions refuses the fastest "
                f"record, or train_cnn_model has no n_revs): WaveformCNN is fitted directly on "
                f"the same inputs (same channels, same per-record SNR draws) at {layout[0]} "
                f"samples/rev x {layout[1]} revolutions")
        rep.text(f"CNN inputs: {cnn_how}")

        def fit_cnn(denoise):
            if cnn_via_library(layout):
                revs = {} if layout[1] == CNN_LIB_LAYOUT[1] else {"n_revs": layout[1]}
                model, info = train_cnn_model(train, snr_range=TRAIN_SNR, denoise=denoise,
                                              seed=args.train_seed, **revs, **cparams)
            else:
                X = cnn_design(train, train.good, train_snr, layout, denoise)
                Y = tr_meta[list(FAULT_LABELS)].to_numpy().astype(int)
                model = WaveformCNN(random_state=args.train_seed, **cparams).fit(X, Y)
                info = {"n_records": len(X), "snr_range": list(TRAIN_SNR),
                        "data_fingerprint": train.info["fingerprint"], "denoise": denoise}
            info = {**info, "layout": list(layout), "epochs_run": len(model.history_),
                    "best_val_loss": float(min(v for _, v in model.history_)),
                    "last_train_loss": float(model.history_[-1][0])}
            return model, info

        for name, denoise in (("cnn", None), ("cnn+denoise", DENOISE)):
            ckey = fkey + f"|cnn|{sorted(cparams.items())}|{layout}"
            tag = "cnn"
            if denoise is not None:
                ckey, tag = ckey + f"|{denoise}", f"cnn-{denoise}"
            cnn, t_cnn, c_cnn, card = st.run(f"train {name}", lambda ckey=ckey, tag=tag,
                                             denoise=denoise: cached_model(
                work, f"{tag}-n{args.train_n}", ckey, lambda: fit_cnn(denoise)))
            models[name] = cnn
            cnn_denoise[name] = denoise
            train_times.append((name, t_cnn, c_cnn, train.good.size,
                                f"width {args.cnn_width}, max {epochs} epochs, patience "
                                f"{args.cnn_patience}, {layout[0]} samples/rev x {layout[1]} "
                                f"revs: ran {card.get('epochs_run')} epochs, best val loss "
                                f"{card.get('best_val_loss', np.nan):.4f}"))

    # -- evaluation at each SNR --
    results: dict[tuple[str, object], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def evaluate():
        for snr in SNRS:
            for name, table in (("feature", test_raw), ("feature+denoise", test_den)):
                clf = models[name]
                X, Y = design(te_meta, table[snr], clf.feature_names_in_)
                results[name, snr] = (Y, clf.predict(X), clf.predict_proba(X))
            for name, denoise in cnn_denoise.items():
                Xc = cnn_design(test, test.good, snr, layout, denoise)
                Y = te_meta[list(FAULT_LABELS)].to_numpy().astype(int)
                results[name, snr] = (Y, models[name].predict(Xc), models[name].predict_proba(Xc))

    st.run("evaluate test set (all models, all SNRs)", evaluate)
    names = list(models)

    rep.heading("Training")
    rep.table(pd.DataFrame([{"model": m, "records": n, "train s": t,
                             "cached": "yes (time of the original fit)" if c else "no",
                             "note": note} for m, t, c, n, note in train_times]))

    rep.heading(f"Test set by SNR ({len(te_meta)} good records, seed {args.test_seed})")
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

    # -- held-out rotor parameter range --
    def rotor_splits():
        out = []
        params = [p.strip() for p in args.rotor_params.split(",") if p.strip()]
        half = tr_meta.sample(frac=0.5, random_state=args.train_seed)["record_id"].to_numpy()
        ctrl, t_ctrl, _, _ = cached_model(
            work, f"feature-raw-half-n{args.train_n}", fkey + "|half",
            lambda: train_feature_model(train, seed=args.train_seed,
                                        features=f_raw[f_raw["record_id"].isin(half)]))
        for param in params:
            col = f"factor_{param}"
            lo_ids, hi_ids = holdout_split(tr_meta, "rotor", test_fraction=0.5,
                                           parameter=col)
            thr = float(tr_meta.loc[lo_ids, col].max())
            rng_ = (float(tr_meta[col].min()), float(tr_meta[col].max()))
            directions = (("low", "high"), ("high", "low")) if param == params[0] else (
                ("low", "high"),)
            for fit_side, test_side in directions:
                ids = lo_ids if fit_side == "low" else hi_ids
                clf, t_fit, _, _ = cached_model(
                    work, f"feature-raw-{param}-{fit_side}-n{args.train_n}",
                    fkey + f"|rotor|{param}|{fit_side}",
                    lambda ids=ids: train_feature_model(
                        train, seed=args.train_seed,
                        features=f_raw[f_raw["record_id"].isin(ids)]))
                v = te_meta[col].to_numpy()
                tmask = v > thr if test_side == "high" else v <= thr
                row = {"factor": param, "train on": f"{fit_side} half",
                       "split at": thr, "range": f"{rng_[0]:.3f}-{rng_[1]:.3f}",
                       "train n": len(ids), "test n": int(tmask.sum()), "fit s": t_fit}
                worst = 1.0
                for snr in (None, 40.0, 20.0, 10.0, 0.0):
                    X, Y = design(te_meta, test_raw[snr], clf.feature_names_in_)
                    e = exact(Y[tmask], clf.predict(X)[tmask])
                    ec = exact(Y[tmask], ctrl.predict(X[ctrl.feature_names_in_])[tmask])
                    row[f"{snr_name(snr)}"] = e
                    row[f"{snr_name(snr)} ctrl"] = ec
                    if snr is None or snr >= 10:
                        worst = min(worst, e)
                row["worst >=10 dB"] = worst
                out.append(row)
        return pd.DataFrame(out), t_ctrl

    rotor_table, t_ctrl = st.run("held-out rotor parameter ranges (feature model)",
                                 rotor_splits)
    rep.heading("Held-out rotor parameter range (feature model, raw features)")
    rep.table(rotor_table, note=(
        "train on the good training records whose factor lies on one side of the training "
        "median (holdout_split by='rotor', test_fraction=0.5), test on the test-seed records on "
        "the other side. Columns: exact match at each test SNR; `ctrl`: a control model trained "
        f"on a random half of the whole range (same size, fit {t_ctrl:.0f} s), scored on the "
        "same test records."))

    # -- learning curve --
    def learning_curve():
        out = []
        ids_all = tr_meta["record_id"].to_numpy()
        sizes = [n for n in (len(ids_all) // 8, len(ids_all) // 4, len(ids_all) // 2)
                 if n >= 64] + [len(ids_all)]
        for n in sizes:
            if n == len(ids_all):
                clf, t_fit = fm_raw, t_raw
            else:
                # the first n records: whole balanced blocks of the generator
                ids = ids_all[:n]
                clf, t_fit, _, _ = cached_model(
                    work, f"feature-raw-first{n}-n{args.train_n}", fkey + f"|first{n}",
                    lambda ids=ids: train_feature_model(
                        train, seed=args.train_seed,
                        features=f_raw[f_raw["record_id"].isin(ids)]))
            row = {"train records": n, "fit s": t_fit}
            for snr in (None, 20.0, 10.0, 0.0):
                X, Y = design(te_meta, test_raw[snr], clf.feature_names_in_)
                row[snr_name(snr)] = exact(Y, clf.predict(X))
            out.append(row)
        return pd.DataFrame(out)

    curve = st.run("learning curve (feature model)", learning_curve)
    rep.heading("Learning curve (feature model, raw features)")
    rep.table(curve, note="exact match on the whole test set of a model trained on the first n "
                          "training records (whole balanced blocks); the last row is the main "
                          "model.")

    # -- goals --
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
    for (role, name), aucs in context.items():
        if role != "train":
            continue
        worst = max(aucs, key=lambda lab: -np.inf if np.isnan(aucs[lab]) else aucs[lab])
        rows.append({"goal": f"context-only AUC <= {GOAL_CONTEXT_AUC} for every label",
                     "model": f"context ({name}), train set", "value": aucs[worst],
                     "detail": f"worst {worst}; " + ", ".join(
                         f"{lab} {v:.3f}" for lab, v in aucs.items()),
                     "result": "PASS" if aucs[worst] <= GOAL_CONTEXT_AUC else "MISS"})
    goals = pd.DataFrame(rows)
    rep.table(goals)

    # -- accuracy by severity --
    conds = [("feature", None), ("feature", 10.0), ("feature", 0.0), ("feature+denoise", 0.0)]
    if "cnn" in models:
        conds += [("cnn", None), ("cnn", 0.0), ("cnn+denoise", 0.0)]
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

    # -- separability in sub-groups --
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

    # -- what each label costs the exact match --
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

    # -- breakdown by preset, medium, speed band --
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

    # -- most frequent confusions --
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

    rep.heading("Stage timings")
    stages = st.frame()
    stages.loc[len(stages)] = ["total", time.perf_counter() - t_all, ""]
    rep.table(stages)
    if args.out:
        rep.write(Path(args.out))
        print(f"\nMarkdown written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
