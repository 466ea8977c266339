"""Benchmark of the feature table: records/s of ``extract_features`` on 2 channels x 10,000
samples, with the speed given and estimated from the signals, with and without wavelet
denoising, against baselines in the same run.

Records: the lab rotor with mixed faults at 0.5-2.2 times its first critical speed (simulated
once, then repeated to the batch size), 10 kHz, 1 s.  The baseline is the straightforward
approach to the most expensive feature group, the 14 order lines per channel: a time-domain
joint least-squares fit per record (``rotorfault.features.order_amplitudes``), without any of
the other features.  The baseline of the speed estimate is the estimator before issue 13
(``legacy_estimate_speed`` of ``bench_speed.py``, one record per call) followed by the feature
table with the speed it gave.

    python benchmarks/bench_features.py            # full run
    python benchmarks/bench_features.py --quick --json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numba
import numpy as np

from rotorfault.features import DEFAULT_ORDERS, extract_features, order_amplitudes
from rotorfault.features.speed import estimate_speeds
from rotorfault.simulate import get_preset, make_record, simulate_records

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_speed import legacy_estimate_speed  # noqa: E402  (the baseline's one copy)


def records(n_unique: int) -> tuple[np.ndarray, np.ndarray]:
    wc = get_preset("lab").first_critical_speed
    rng = np.random.default_rng(0)
    recs = []
    for k in range(n_unique):
        fault = k % 4
        recs.append(make_record("lab", omega=wc * rng.uniform(0.5, 2.2), crack=fault == 1,
                                rub=fault == 2, looseness=fault == 3,
                                unbalance_e=rng.uniform(2e-6, 40e-6)))
    res = simulate_records(recs, fs=10_000.0, duration_s=1.0)
    ok = [i for i, f in enumerate(res.facts) if f["status"] == "ok"]
    speed = np.array([recs[i]["omega"] / (2 * np.pi) for i in ok])
    return res.signals[ok, 0:2], speed


def rate(fn, n: int, repeat: int = 5) -> float:
    """Records/s of the median of ``repeat`` runs (this machine is noisy: best and worst differ
    by up to 30 %)."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return n / float(np.median(times))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    batch = 128 if args.quick else 1024
    sig, speed = records(16)
    reps = int(np.ceil(batch / len(sig)))
    signals = np.tile(sig, (reps, 1, 1))[:batch]
    speeds = np.tile(speed, reps)[:batch]
    extract_features(signals[:4], 10_000.0, speed=speeds[:4])            # compile / warm up
    extract_features(signals[:4], 10_000.0, speed=speeds[:4], denoise="universal")
    extract_features(signals[:4], 10_000.0)
    legacy_estimate_speed(signals[0, 0], signals[0, 1], 10_000.0)
    reps = 3 if args.quick else 5
    plain = rate(lambda: extract_features(signals, 10_000.0, speed=speeds), batch, reps)
    estimated = rate(lambda: extract_features(signals, 10_000.0), batch, reps)
    speeds_only = rate(lambda: estimate_speeds(signals, 10_000.0), batch, reps)
    n_old = min(64, batch)
    old_speed = rate(lambda: [legacy_estimate_speed(signals[i, 0], signals[i, 1], 10_000.0)
                              for i in range(n_old)], n_old, repeat=1)
    old_estimated = 1.0 / (1.0 / old_speed + 1.0 / plain)     # old estimate, then the table
    same = np.allclose(estimate_speeds(signals[:n_old], 10_000.0).speed_hz, speeds[:n_old],
                       rtol=1e-3)
    denoised = rate(lambda: extract_features(signals, 10_000.0, speed=speeds,
                                             denoise="universal"), batch, reps)
    one = min(64, batch)
    single = rate(lambda: [extract_features(signals[i], 10_000.0, speed=speeds[i])
                           for i in range(one)], one, repeat=1)
    n_base = min(32, batch)
    base = rate(lambda: [order_amplitudes(signals[i], 10_000.0, speeds[i], DEFAULT_ORDERS)
                         for i in range(n_base)], n_base, repeat=1)
    out = {"records_per_s": round(plain, 1), "records_per_s_denoised": round(denoised, 1),
           "records_per_s_one_at_a_time": round(single, 1),
           "records_per_s_speed_estimated": round(estimated, 1),
           "baseline_old_speed_estimate_records_per_s": round(old_estimated, 1),
           "speed_estimate_ms_per_record": round(1e3 / speeds_only, 4),
           "baseline_old_speed_estimate_ms_per_record": round(1e3 / old_speed, 3),
           "baseline_lsq_order_lines_records_per_s": round(base, 1), "batch": batch,
           "threads": numba.get_num_threads()}
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"extract_features, 2 channels x 10,000 samples, batch {batch}, "
          f"{numba.get_num_threads()} threads")
    print(f"{'variant (median of runs)':56s} {'records/s':>10s}")
    print(f"{'all features, speed given, batched':56s} {plain:10.1f}")
    print(f"{'all features, speed estimated (estimate_speeds)':56s} {estimated:10.1f}")
    print(f"{'baseline: old speed estimate, then all features':56s} {old_estimated:10.1f}")
    print(f"{'all features + universal wavelet denoising':56s} {denoised:10.1f}")
    print(f"{'all features, one record per call':56s} {single:10.1f}")
    print(f"{'baseline: time-domain LSQ order lines only':56s} {base:10.1f}")
    print(f"speed estimate alone: {1e3 / speeds_only:.3f} ms/record batched, old estimator "
          f"{1e3 / old_speed:.2f} ms/record; estimates within 0.1 % of the truth on these "
          f"records: {'yes' if same else 'NO'}")
    print("goal: 2000 records/s with the speed given (without denoising), 1000 with the speed "
          "estimated, 1000 with denoising")
    return 0


if __name__ == "__main__":
    sys.exit(main())
