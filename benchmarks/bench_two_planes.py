"""One probe plane or two: what a feature model gains by reading the disk and the journal
probe of each record together, with the phasor ratios of the two planes
(:mod:`rotorfault.features.plane_ratios`).

On a finished preset run (its training and test sets, the run's classifier settings), four
feature models are fitted on the same records and noise draws and scored on the same test
records at each SNR, side by side:

- ``run``: the run's one-plane model (``model/one_plane`` of a two-plane run, the built-in
  default since stop 31, else ``model/`` of a run of ``features.probe = "both"``: it learnt
  each record once from each plane), read on the disk plane;
- ``disk``: the same columns, fitted on the disk plane's rows alone;
- ``both planes``: one row per record with both planes' columns side by side;
- ``both planes + ratios``: and the journal / disk phasor ratios at 1X, 2X, 3X: the model
  of ``features.probe = "disk+journal"``.

Per SNR it prints exact match, per-label accuracy and false alarms, the crack's AUC over all
records and over the lab preset's rubbing records (where one plane's columns cannot tell a
crack, stop 29), mean and spread over ``--seeds`` classifier seeds.  A seed changes the folds,
so the calibration and the thresholds; with the run's ``fold_ensembles = false`` the trees
refitted on every record do not depend on it (no subsampling, no early stopping), so the
AUCs do not move from seed to seed.

    python benchmarks/bench_two_planes.py                 # runs/default (`make demo` first)
    python benchmarks/bench_two_planes.py --run runs/study --seeds 0,1,2 --snr 10 --snr 20
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from sklearn.metrics import roc_auc_score

from rotorfault.features.dataset import dataset_features
from rotorfault.features.plane_ratios import SECOND_PLANE_PREFIX, plane_ratio_names
from rotorfault.models import FeatureClassifier
from rotorfault.models.persistence import load
from rotorfault.models.training import feature_design, training_snrs
from rotorfault.pipelines.score import ONE_PLANE_MODEL_DIR
from rotorfault.simulate.dataset import Dataset, load_dataset

VARIANTS = ("run", "disk", "both planes", "both planes + ratios")


def plane_table(ds: Dataset, snr, columns: list[str], variant: str):
    """Feature rows (one per good record), labels and metadata of a variant at one SNR (one
    value, one per good record, or None)."""
    if variant in ("run", "disk"):
        X, Y, meta = feature_design(ds, dataset_features(ds, probe="disk", snr_db=snr))
        return X[columns].reset_index(drop=True), Y, meta
    X, Y, meta = feature_design(ds, dataset_features(ds, probe="disk+journal", snr_db=snr))
    keep = columns + [SECOND_PLANE_PREFIX + c for c in columns if c != "fluid"]
    if variant.endswith("ratios"):
        keep += plane_ratio_names()
    return X[keep].reset_index(drop=True), Y, meta


def scores(Y: np.ndarray, P: np.ndarray, proba: np.ndarray, meta: pd.DataFrame,
           labels: list[str]) -> dict[str, float]:
    out = {"exact": float(np.all(P == Y, axis=1).mean())}
    for j, lab in enumerate(labels):
        out[f"acc {lab}"] = float(np.mean(P[:, j] == Y[:, j]))
        neg = Y[:, j] == 0
        out[f"FA {lab}"] = float(P[neg, j].mean()) if neg.any() else np.nan
    k = labels.index("crack")
    out["crack AUC"] = float(roc_auc_score(Y[:, k], proba[:, k]))
    sub = ((meta["preset"] == "lab") & (meta["rub"] == 1)).to_numpy()
    out["crack AUC lab+rub"] = (float(roc_auc_score(Y[sub, k], proba[sub, k]))
                                if np.unique(Y[sub, k]).size == 2 else np.nan)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", type=Path, default=Path("runs/default"),
                    help="a finished preset `rotorfault run` directory (default runs/default)")
    ap.add_argument("--seeds", default="0,1", help="classifier seeds (comma separated)")
    ap.add_argument("--snr", type=float, action="append",
                    help="test SNR in dB (repeatable; default 0, 10, 20 and clean)")
    args = ap.parse_args(argv)
    model_dir = args.run / "model"                 # the run's one-plane model, the reference
    if (model_dir / ONE_PLANE_MODEL_DIR / "card.json").exists():   # (of a two-plane run)
        model_dir = model_dir / ONE_PLANE_MODEL_DIR
    needed = [args.run / "data" / "train", args.run / "data" / "test", model_dir]
    if not all(p.exists() for p in needed):
        print(f"{args.run} is not a finished `rotorfault run` directory (run `make demo` "
              "first)", file=sys.stderr)
        return 2
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        print(f"--seeds must be integers separated by commas, got {args.seeds!r}",
              file=sys.stderr)
        return 2
    train, test = load_dataset(needed[0]), load_dataset(needed[1])
    if train.machine is not None or list(train.probes)[:2] != ["disk", "journal"]:
        print(f"{args.run} is not a preset run (disk and journal probes)", file=sys.stderr)
        return 2
    run_model = load(needed[2])
    columns = list(run_model.feature_names_in_)
    params = {k: v for k, v in run_model.get_params().items()
              if k not in ("random_state", "n_jobs", "label_names")}
    snr_range = tuple(run_model_card_snr(args.run))
    test_snrs = [None if s is None else float(s)
                 for s in (args.snr if args.snr else (0.0, 10.0, 20.0))] + (
        [] if args.snr else [None])
    labels = list(train.fault_labels)
    rows = []
    draws = training_snrs(train, snr_range, 0, clean=True)
    for variant in VARIANTS:
        fits = [run_model] if variant == "run" else []
        if variant != "run":
            parts = [plane_table(train, s, columns, variant) for s in draws]
            X = pd.concat([p[0] for p in parts], ignore_index=True)
            Y = np.concatenate([p[1] for p in parts])
            groups = np.tile(train.good, len(parts))
            for seed in seeds:
                fits.append(FeatureClassifier(random_state=seed, n_jobs=-1, **params).fit(
                    X, Y, groups=groups))
            print(f"{variant}: {X.shape[0]} rows x {X.shape[1]} columns", flush=True)
        for snr in test_snrs:
            Xt, Yt, mt = plane_table(test, snr, columns, variant)
            Yt = np.asarray(Yt)
            for model in fits:
                Xm = Xt[list(model.feature_names_in_)]
                rows.append({"variant": variant, "snr": "clean" if snr is None else f"{snr:g}",
                             **scores(Yt, model.predict(Xm), model.predict_proba(Xm),
                                      mt.reset_index(drop=True), labels)})
    frame = pd.DataFrame(rows)
    cols = ["exact", "crack AUC", "crack AUC lab+rub"] + [f"acc {lab}" for lab in labels] + [
        f"FA {lab}" for lab in labels if lab != "unbalance"]
    mean = frame.groupby(["snr", "variant"], sort=False)[cols].mean()
    spread = frame.groupby(["snr", "variant"], sort=False)[cols].std()
    print(f"\n{args.run}: {len(test.good)} test records, classifier seeds {seeds} (the run's "
          "model: its own seed); mean over seeds")
    print(mean.round(3).to_string())
    print("\nspread (sd over seeds)")
    print(spread.round(3).fillna(0.0).to_string())
    return 0


def run_model_card_snr(run: Path) -> list[float]:
    """The training SNR range of a run's feature model (its card)."""
    from rotorfault.models.persistence import read_card

    trained = read_card(run / "model").get("trained_on") or {}
    return list(trained.get("snr_range") or (0.0, 40.0))


if __name__ == "__main__":
    sys.exit(main())
