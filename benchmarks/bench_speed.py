"""Accuracy and cost of ``estimate_speed`` (no tachometer) on simulated records.

For every good record of a dataset, the disk probe pair (``disk_x``, ``disk_y``) with white
measurement noise at each SNR goes through :func:`rotorfault.features.estimate_speed`; the
estimate is compared with the true ``speed_hz`` of the metadata.  Prints, per SNR, the fraction
of records within 0.5 % and 2 % of the truth, the failures (> 0.5 %) by fault combination and by
ratio estimate / truth, and the mean time per call.

    python benchmarks/bench_speed.py --data /tmp/speedds        # an existing dataset
    python benchmarks/bench_speed.py --n 640 --seed 3           # generate into a temp dir
    python benchmarks/bench_speed.py --data DIR --snr 20 --failures 20
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from rotorfault.features import estimate_speed
from rotorfault.simulate.dataset import load_dataset

FAULTS = ("unbalance", "crack", "rub", "looseness", "fluid")
#: Ratios estimate / truth that the failure table names (nearest within 1 %).
NAMED_RATIOS = {"1/5": 0.2, "1/4": 0.25, "1/3": 1 / 3, "1/2": 0.5, "2/3": 2 / 3, "3/2": 1.5,
                "2": 2.0, "3": 3.0}


def ratio_name(r: float) -> str:
    for name, v in NAMED_RATIOS.items():
        if abs(r / v - 1) < 0.01:
            return name
    return f"other ({r:.2f})" if np.isfinite(r) else "error"


def combo(row: pd.Series) -> str:
    on = [f for f in FAULTS if f in row and int(row[f])]
    return "+".join(on) if on else "none"


def evaluate(ds, ids: np.ndarray, snr: float, batch: int = 64) -> tuple[pd.DataFrame, float]:
    """Estimates for ``ids`` at ``snr``; returns the per-record table and seconds per call."""
    fs = ds.fs
    est = np.full(ids.size, np.nan)
    spent = 0.0
    for k in range(0, ids.size, batch):
        chunk = ids[k: k + batch]
        sig = ds.signals(chunk, channels=("disk_x", "disk_y"), snr_db=snr)
        for j in range(chunk.size):
            t = time.perf_counter()
            try:
                est[k + j] = estimate_speed(sig[j, 0], sig[j, 1], fs)
            except ValueError:
                pass
            spent += time.perf_counter() - t
    meta = ds.metadata.iloc[ids]
    true = meta["speed_hz"].to_numpy()
    out = pd.DataFrame({"record_id": ids, "true_hz": true, "est_hz": est,
                        "ratio": est / true, "preset": meta["preset"].to_numpy(),
                        "combo": [combo(r) for _, r in meta.iterrows()]})
    out["rel_err"] = np.abs(out["ratio"] - 1)
    return out, spent / max(ids.size, 1)


def report(res: pd.DataFrame, snr: float, per_call: float, n_fail: int) -> dict:
    ok05 = float(np.mean(res["rel_err"] <= 0.005))
    ok2 = float(np.mean(res["rel_err"] <= 0.02))
    print(f"\n=== SNR {snr:g} dB: {len(res)} records, within 0.5 %: {100 * ok05:.1f} %, "
          f"within 2 %: {100 * ok2:.1f} %, {1e3 * per_call:.2f} ms/call")
    fail = res[~(res["rel_err"] <= 0.005)].copy()
    by_combo = (res.assign(fail=~(res["rel_err"] <= 0.005))
                .groupby(["preset", "combo"])["fail"].agg(["sum", "count"]))
    by_combo = by_combo[by_combo["sum"] > 0].sort_values("sum", ascending=False)
    if len(fail):
        print("failures by preset / fault combination (failed / records):")
        for (preset, c), row in by_combo.iterrows():
            print(f"  {preset:8s} {c:36s} {int(row['sum']):4d} / {int(row['count'])}")
        fail["ratio_name"] = [ratio_name(r) for r in fail["ratio"]]
        print("failures by ratio estimate / truth:")
        for name, cnt in fail["ratio_name"].value_counts().items():
            print(f"  {name:16s} {cnt:4d}")
        if n_fail:
            cols = ["record_id", "preset", "combo", "true_hz", "est_hz", "ratio"]
            print(fail.sort_values("rel_err", ascending=False)[cols].head(n_fail)
                  .to_string(index=False))
    return {"snr_db": snr, "n": len(res), "within_0.5pct": ok05, "within_2pct": ok2,
            "ms_per_call": 1e3 * per_call}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, help="dataset directory (default: generate one)")
    parser.add_argument("--n", type=int, default=640, help="records to generate (no --data)")
    parser.add_argument("--seed", type=int, default=3, help="seed to generate with (no --data)")
    parser.add_argument("--snr", type=float, nargs="+", default=[0.0, 20.0, 40.0])
    parser.add_argument("--limit", type=int, default=0, help="use the first N good records")
    parser.add_argument("--failures", type=int, default=0, help="list the N worst failures")
    parser.add_argument("--json", action="store_true", help="print a JSON summary at the end")
    args = parser.parse_args()
    tmp = None
    data = args.data
    if data is None:
        tmp = tempfile.TemporaryDirectory(prefix="bench_speed_")
        data = Path(tmp.name) / "ds"
        exe = Path(sys.executable).with_name("rotorfault")
        cmd = ([str(exe)] if exe.exists() else [sys.executable, "-m", "rotorfault"])
        subprocess.run([*cmd, "generate", "--out", str(data), "--n", str(args.n),
                        "--seed", str(args.seed)], check=True)
    try:
        ds = load_dataset(data)
        ids = ds.good
        if args.limit:
            ids = ids[: args.limit]
        estimate_speed(*ds.signals(ids[:1], channels=("disk_x", "disk_y"))[0], ds.fs)  # warm
        print(f"dataset {data}: {len(ds)} records, {ids.size} good used, fs {ds.fs:g} Hz, "
              f"{ds.n_samples} samples")
        summary = []
        for snr in args.snr:
            res, per_call = evaluate(ds, ids, snr)
            summary.append(report(res, snr, per_call, args.failures))
        print("\n  SNR (dB)   within 0.5 %   within 2 %   ms/call")
        for s in summary:
            print(f"  {s['snr_db']:8g}   {100 * s['within_0.5pct']:11.1f}   "
                  f"{100 * s['within_2pct']:10.1f}   {s['ms_per_call']:7.2f}")
        if args.json:
            print(json.dumps(summary))
    finally:
        if tmp is not None:
            tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
