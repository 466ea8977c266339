"""``rotorfault train`` and ``rotorfault evaluate``: fit a model on a dataset, score it on one."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .cli_args import (
    FEATURE_TABLE_ATTR,
    UsageError,
    denoise_choices,
    lazy_choices,
    snr_range_argument,
)
from .progress import ProgressBar


def add_model_parsers(sub) -> None:
    """Add the ``train`` and ``evaluate`` subcommands to ``sub``."""
    t = sub.add_parser("train", help="train a fault classifier on a dataset")
    t.add_argument("--data", required=True, help="dataset directory")
    t.add_argument("--model", choices=("feature", "cnn"), default="feature",
                   help="tree ensemble on the feature table, or 1-D CNN on the waveforms")
    t.add_argument("--features", help="precomputed feature table (rotorfault features)")
    t.add_argument("--out", required=True, help="model directory")
    t.add_argument("--snr-range", default="0,40",
                   help="SNR range (dB) drawn per record, LOW,HIGH or 'clean' (default 0,40)")
    t.add_argument("--seed", type=int, default=0)
    lazy_choices(t.add_argument("--denoise", help="wavelet-denoise the noisy training signals "
                                "first with this threshold rule (stored on the model; evaluate "
                                "and score apply it again)"), denoise_choices)
    t.add_argument("--no-clean-copy", action="store_true",
                   help="feature model: train on each record at its drawn SNR only (default: "
                   "also once noise-free)")
    t.add_argument("--balance-context", action="store_true",
                   help="feature model: weight each label so that preset, medium and speed "
                   "say nothing about it (as `run` does with [train.feature] "
                   "balance_context = true)")
    t.add_argument("--holdout", choices=("record", "speed", "rotor"),
                   help="hold out part of the dataset for evaluate: random records, the "
                   "fastest speed ratios, or the top of a rotor parameter's range")
    t.add_argument("--test-fraction", type=float, default=0.3,
                   help="share held out (default 0.3)")
    t.add_argument("--holdout-parameter", default="factor_k0",
                   help="metadata column of the rotor split (default factor_k0)")
    t.set_defaults(func=cmd_train)

    v = sub.add_parser("evaluate", help="evaluate a model on a dataset")
    v.add_argument("--model", required=True, help="model directory")
    v.add_argument("--data", required=True, help="dataset directory")
    v.add_argument("--out", required=True, help="report directory (metrics.json and CSV)")
    v.add_argument("--snr", nargs="*", help="SNRs (dB) to evaluate at (default: clean)")
    v.add_argument("--all-records", action="store_true",
                   help="evaluate every record even when the model holds some out")
    v.set_defaults(func=cmd_evaluate)



def cmd_train(args: argparse.Namespace) -> int:
    import pandas as pd

    from ..models.persistence import save
    from ..models.splits import holdout_split
    from ..models.training import train_cnn_model, train_feature_model, training_snrs
    from ..simulate.dataset import load_dataset

    out = Path(args.out)
    if out.exists() and not (out / "card.json").exists():
        raise UsageError(f"--out {out} exists and is not a rotorfault model")
    if args.features and args.model != "feature":
        raise UsageError("--features needs --model feature")
    if args.balance_context and args.model != "feature":
        raise UsageError("--balance-context applies to the feature model")
    if args.no_clean_copy and (args.model != "feature" or args.features):
        raise UsageError("--no-clean-copy applies when the feature model computes its features")
    if args.features and args.denoise:
        raise UsageError("--denoise applies when features are computed; a --features table "
                         "keeps the denoising it was made with (rotorfault features --denoise)")
    if not 0 < args.test_fraction < 1:
        raise UsageError(f"--test-fraction={args.test_fraction} must lie in (0, 1)")
    ds = load_dataset(args.data)
    holdout = None
    if args.holdout:
        train_ids, test_ids = holdout_split(ds.metadata, args.holdout,
                                            test_fraction=args.test_fraction, seed=args.seed,
                                            parameter=args.holdout_parameter)
        ds = ds.subset(train_ids)
        holdout = {"by": args.holdout, "test_fraction": args.test_fraction,
                   "parameter": args.holdout_parameter if args.holdout == "rotor" else None,
                   "test_ids": [int(i) for i in test_ids]}
        print(f"holding out {len(test_ids)} records ({args.holdout} split); training on "
              f"{len(train_ids)}", file=sys.stderr)
    if args.model == "cnn":
        model, info = train_cnn_model(ds, snr_range=snr_range_argument(args.snr_range),
                                      seed=args.seed, denoise=args.denoise, progress=True)
    else:
        table = pd.read_parquet(args.features) if args.features else None
        made = dict(table.attrs.get(FEATURE_TABLE_ATTR, {})) if table is not None else {}
        if table is not None and "record_id" in table:
            table = table[table["record_id"].isin(ds.good)]
        snr_range = snr_range_argument(args.snr_range)
        copies = training_snrs(ds, snr_range, args.seed, clean=not args.no_clean_copy)
        bar = ProgressBar(len(copies) * len(ds.good), label="features")
        model, info = train_feature_model(ds, snr_range=snr_range, seed=args.seed,
                                          features=table, denoise=args.denoise,
                                          clean_copy=not args.no_clean_copy,
                                          balance_context=args.balance_context,
                                          progress=lambda d, n: bar.update(d))
        if table is not None:     # evaluate and score featurise as the table was made
            info.update(denoise=made.get("denoise"), probe=made.get("probe", "disk"))
    save(model, out, data_fingerprint=info["data_fingerprint"],
         extra={"trained_on": info, "holdout": holdout})
    print(f"trained the {args.model} model on {info['n_records']} records "
          f"(SNR {args.snr_range} dB" + (f", denoised ({args.denoise})" if args.denoise else "")
          + (", context-balanced" if info.get("balance_context") else "")
          + f"); saved to {out}"
          + (f"; {len(holdout['test_ids'])} held-out records for evaluate" if holdout else ""))
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from ..models.persistence import read_card
    from ..models.training import evaluate_model, write_report
    from ..simulate.dataset import load_dataset

    snrs = [None] if not args.snr else [float(s) for s in args.snr]
    ds = load_dataset(args.data)
    card = read_card(args.model)
    same_data = card.get("training_data_fingerprint") == ds.info.get("fingerprint")
    holdout = card.get("holdout")
    ids = None
    if same_data and holdout and not args.all_records:
        ids = holdout["test_ids"]
        print(f"evaluating the {len(ids)} records held out in training ({holdout['by']} "
              "split)", file=sys.stderr)
    elif same_data:
        print("warning: the model was trained on this dataset; these scores are optimistic "
              "(train with --holdout, or evaluate on a dataset with another seed)",
              file=sys.stderr)
    n_eval = len(ids) if ids is not None else len(ds.good)
    bar = ProgressBar(n_eval * len(snrs), label="evaluate")
    done = {"n": 0}

    def tick(d: int, n: int) -> None:
        bar.update(done["n"] + d)
        if d == n:
            done["n"] += n

    report = evaluate_model(args.model, ds, snrs=snrs, progress=tick, ids=ids)
    write_report(report, args.out)
    print(report["per_label"].to_string(index=False))
    print(f"\nexact match {report['exact_match']:.3f}, Hamming loss "
          f"{report['hamming_loss']:.3f} over {report['n']} record-SNR pairs")
    print(report["by_snr"].to_string())
    print(f"report: {Path(args.out).resolve()}")
    return 0


__all__ = ["add_model_parsers", "cmd_evaluate", "cmd_train"]
