"""Benchmark: what a recording longer than one record buys `rotorfault score`.

A model reads records of its training length (1 s for the built-in configs).  A longer steady
file is read by ``score_file`` either whole (``read="whole"``, the default: its windows joined
into one record when they are one steady motion, every line fitted over all of them,
:mod:`rotorfault.pipelines.score_whole`) or window by window (``read="windows"``: each window
featurised, the probabilities averaged).  This script generates the built-in default run's
test scenarios (its ``[test]`` table, seed 1, as ``rotorfault run`` draws its test set)
recorded for ``--seconds`` model records,
scores them with a run's two-plane model at several SNRs three ways (the first window alone,
the windows averaged, read whole) and prints exact match, per-label accuracy and false alarms,
and the exact match over the records visible in one second (every present crack, rub and
looseness at d' >= 10 over 1 s).

The three ways are computed here on arrays with the functions ``score_file`` calls
(``two_plane_features``, ``one_steady_motion``); a check at the start writes a few records as
CSV and asserts that ``score_file`` gives the same probabilities, so the figures are those of
the command.

    python benchmarks/bench_long_records.py --model runs/default/model
    python benchmarks/bench_long_records.py --model runs/default/model --n 64 --seconds 4
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from rotorfault.features.dataset import PRESET_PLANE_PAIR, probe_pair
from rotorfault.features.plane_ratios import two_plane_features
from rotorfault.features.speed import speed_from_keyphasor
from rotorfault.models.visibility import VISIBLE_DPRIME
from rotorfault.pipelines.csv_io import probe_xy, write_record_csv
from rotorfault.pipelines.run_config import load_run_config
from rotorfault.pipelines.score import load_scoring_model, score_file
from rotorfault.pipelines.score_whole import one_steady_motion
from rotorfault.simulate.dataset import generate_dataset
from rotorfault.simulate.visibility import VISIBILITY_FAULTS, fault_dprime

SNRS = (0.0, 10.0, 20.0)


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", required=True, help="a two-plane feature model (runs/NAME/model)")
    p.add_argument("--n", type=int, default=256, help="test records (default %(default)s)")
    p.add_argument("--seconds", type=int, default=8,
                   help="record length, whole model records (default %(default)s)")
    p.add_argument("--seed", type=int, default=1, help="test seed (default %(default)s)")
    p.add_argument("--work", default=str(Path(tempfile.gettempdir()) / "bench_long_records"),
                   help="the long test set is generated (and resumed) here")
    p.add_argument("--check", type=int, default=3,
                   help="records scored through score_file as CSV (default %(default)s)")
    args = p.parse_args(argv)
    if args.n < 1 or args.seconds < 2 or args.check < 0:
        p.error("--n >= 1, --seconds >= 2 and --check >= 0")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    sm = load_scoring_model(args.model)
    if sm.planes != 2:
        raise SystemExit(f"{args.model}: a two-plane model is needed (features.probe = "
                         f"\"{PRESET_PLANE_PAIR}\")")
    window_s = sm.record_s
    cfg = dataclasses.replace(load_run_config(None).test, n_records=args.n, seed=args.seed,
                              duration_s=float(args.seconds * window_s))
    t0 = time.perf_counter()
    ds = generate_dataset(Path(args.work) / f"test-n{args.n}-seed{args.seed}-{args.seconds}w",
                          cfg, visibility=True, overwrite=True)   # a cache: remade if changed
    print(f"test set: {ds.good.size} good records of {args.seconds} x {window_s:g} s "
          f"({time.perf_counter() - t0:.0f} s)", flush=True)
    good = ds.good
    meta = ds.metadata.set_index("record_id").loc[good]
    Y = meta[list(ds.fault_labels)].to_numpy().astype(int)
    planes = probe_pair(PRESET_PLANE_PAIR)
    chans = [c for p in planes for c in (f"{p}_x", f"{p}_y")]
    idx = [list(ds.channels).index(c) for c in chans]
    n_win = int(round(window_s * ds.fs))
    clf = sm.model
    # the speed of each window and of the whole record, from the keyphasor (as score_file)
    kps = [ds.keyphasor(int(r)) for r in good]
    win_speeds = np.array([[speed_from_keyphasor(kp[k * n_win:(k + 1) * n_win], ds.fs)
                            for k in range(args.seconds)] for kp in kps])
    speeds = np.array([speed_from_keyphasor(kp[: args.seconds * n_win], ds.fs) for kp in kps])

    def proba(feats: pd.DataFrame, fluid: np.ndarray) -> np.ndarray:
        return clf.predict_proba(feats.assign(fluid=fluid)[list(clf.feature_names_in_)])

    def three_ways(sig: np.ndarray, rows: slice):
        """First window, windows averaged, read whole (falling back to the average where
        score_file would), and which records were joined."""
        ids, sp, wsp = good[rows], speeds[rows], win_speeds[rows]
        fluid = meta.loc[ids, "fluid"].to_numpy().astype(float)
        per = np.array([proba(two_plane_features(sig[:, :, k * n_win:(k + 1) * n_win],
                                                 ds.fs, wsp[:, k]), fluid)
                        for k in range(args.seconds)])
        whole = proba(two_plane_features(sig[:, :, : args.seconds * n_win], ds.fs, sp), fluid)
        joined = np.array([one_steady_motion(s[:, : args.seconds * n_win], ds.fs, f, w,
                                             n_win)[0] for s, f, w in zip(sig, sp, wsp)])
        whole = np.where(joined[:, None], whole, per.mean(axis=0))   # as score_file falls back
        return per[0], per.mean(axis=0), whole, joined

    # the mirror: score_file on CSV files of a few records gives the same probabilities
    if args.check:
        tmp = Path(tempfile.mkdtemp(prefix="bench_long_"))
        ids = good[: args.check]
        fulls = ds.signals(ids, snr_db=10.0)
        _, avg, whole, _ = three_ways(fulls[:, idx], slice(0, args.check))
        for k, rid in enumerate(ids):
            path = tmp / f"r{rid}.csv"
            full = fulls[k]
            write_record_csv(path, np.arange(full.shape[-1]) / ds.fs,
                             *probe_xy(full, planes[0], channels=ds.channels),
                             second_plane=probe_xy(full, planes[1], channels=ds.channels),
                             keyphasor=ds.keyphasor(int(rid)))
            fluid = int(meta.loc[rid, "fluid"])
            for read, want in (("whole", whole[k]), ("windows", avg[k])):
                res = score_file(sm, path, fs=ds.fs, fluid=fluid, read=read, evidence=0,
                                 max_windows=args.seconds)   # (t is written to 1e-7 s)
                got = np.array([res.proba[lab] for lab in res.labels])
                if not (res.ok and np.allclose(got, want, atol=1e-4)):   # (x to 10 digits)
                    raise SystemExit(f"record {rid}, read={read}: score_file gives {got}, "
                                     f"this script {want} ({res.error or res.read_note})")
        print(f"score_file agrees on {args.check} records (read whole and in windows)")

    rows = []
    for snr in SNRS:
        t1 = time.perf_counter()
        sig = ds.signals(good, channels=chans, snr_db=snr)
        first, avg, whole, joined = three_ways(sig, slice(None))
        visible = np.ones(good.size, dtype=bool)
        for fault in VISIBILITY_FAULTS:
            j = list(ds.fault_labels).index(fault)
            d1 = fault_dprime(meta.reset_index(), fault, snr, channels=chans) / np.sqrt(
                args.seconds)                                  # d' over one window
            visible &= (Y[:, j] == 0) | (d1 >= VISIBLE_DPRIME)
        for name, p in (("first window", first), (f"{args.seconds} windows averaged", avg),
                        ("read whole", whole)):
            C = (p >= clf.thresholds_).astype(int)
            row = {"SNR dB": snr, "read": name,
                   "exact": np.mean(np.all(C == Y, axis=1)),
                   "visible in 1 window": int(visible.sum()),
                   "exact on them": np.mean(np.all(C[visible] == Y[visible], axis=1))}
            for j, lab in enumerate(ds.fault_labels):
                row[f"acc {lab}"] = np.mean(C[:, j] == Y[:, j])
                row[f"FA {lab}"] = np.mean(C[Y[:, j] == 0, j])
            rows.append(row)
        print(f"  {snr:g} dB: {joined.mean():.2f} of the records read whole "
              f"({time.perf_counter() - t1:.0f} s)", flush=True)
    table = pd.DataFrame(rows)
    with pd.option_context("display.width", 250, "display.max_columns", 30):
        print(table.round(3).to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
