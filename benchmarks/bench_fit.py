"""Fit time of the feature model on a finished run's training table: one thread against
``n_jobs`` threads, for one validation split and for cross-fitting, with and without the label
powerset.

Every tree ensemble of a fit (one per label, per fold, and the powerset's per fold) is
independent once its seed is drawn, so ``FeatureClassifier(n_jobs=...)`` fits them side by
side, each on one OpenMP thread.  The model must not change: the benchmark checks that the
probabilities are bit-identical.  Prints the median wall time of ``--repeat`` interleaved fits
of each setting and the speed-up.

    python benchmarks/bench_fit.py                       # runs/default (run `make demo` first)
    python benchmarks/bench_fit.py --run runs/lab_rig --repeat 1
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from rotorfault.models import FeatureClassifier
from rotorfault.models.persistence import load
from rotorfault.models.training import feature_design
from rotorfault.simulate.dataset import load_dataset

#: Settings compared (classifier parameters over the run's own; the fold ensembles kept).
SETTINGS = (("one split", {"n_folds": 1}),
            ("5 folds", {"n_folds": 5}),
            ("one split + powerset", {"n_folds": 1, "label_powerset": True}),
            ("5 folds + powerset", {"n_folds": 5, "label_powerset": True}))


def training_table(run: Path) -> tuple[pd.DataFrame, np.ndarray, np.ndarray, dict]:
    """The run's feature-model inputs, labels, record groups and classifier parameters."""
    train = load_dataset(run / "data" / "train")
    feats = pd.read_parquet(run / "features" / "train.parquet")
    X, Y, _ = feature_design(train, feats)
    model = load(run / "model")
    params = {k: v for k, v in model.get_params().items()
              if k not in ("n_jobs", "n_folds", "fold_ensembles", "label_powerset",
                           "random_state")}
    return X[list(model.feature_names_in_)], Y, feats["record_id"].to_numpy(), params


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", type=Path, default=Path("runs/default"),
                    help="a finished `rotorfault run` directory (default: runs/default)")
    ap.add_argument("--jobs", type=int, default=2, help="threads of the parallel fit")
    ap.add_argument("--repeat", type=int, default=3, help="fits of each setting and mode")
    args = ap.parse_args(argv)
    if not (args.run / "features" / "train.parquet").exists() or not (
            args.run / "model").exists():
        print(f"{args.run} is not a finished `rotorfault run` directory (run `make demo` "
              "first)", file=sys.stderr)
        return 2
    if args.jobs < 2 or args.repeat < 1:
        print("--jobs must be >= 2 and --repeat >= 1", file=sys.stderr)
        return 2
    X, Y, groups, params = training_table(args.run)
    print(f"feature-model fit on {args.run}: {len(X)} rows x {X.shape[1]} columns, "
          f"{len(np.unique(groups))} records, {Y.shape[1]} labels, max_iter "
          f"{params['max_iter']}")
    print(f"{'setting':24s} {'1 thread s':>10s} {f'{args.jobs} threads s':>11s} "
          f"{'speed-up':>8s}  identical")
    for name, extra in SETTINGS:
        times: dict[int, list[float]] = {1: [], args.jobs: []}
        proba = {}
        for _ in range(args.repeat):
            for jobs in (1, args.jobs):               # interleaved: drifts hit both alike
                model = FeatureClassifier(random_state=0, n_jobs=jobs, **params, **extra)
                t = time.perf_counter()
                model.fit(X, Y, groups=groups)
                times[jobs].append(time.perf_counter() - t)
                proba[jobs] = model.predict_proba(X)
        one, many = statistics.median(times[1]), statistics.median(times[args.jobs])
        same = np.array_equal(proba[1], proba[args.jobs])
        print(f"{name:24s} {one:10.1f} {many:11.1f} {one / many:7.2f}x  {same}", flush=True)
        if not same:
            print("the parallel fit changed the model", file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
