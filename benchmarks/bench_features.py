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


def interleaved(variants: dict[str, tuple], rounds: int) -> dict[str, tuple[float, float]]:
    """Records/s of each variant ``name -> (fn, n_records)``: every round runs each variant
    once, so a change of load on this shared machine hits all of them alike; returns the
    median and the best over the rounds."""
    times: dict[str, list[float]] = {name: [] for name in variants}
    for _ in range(rounds):
        for name, (fn, _) in variants.items():
            t = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t)
    return {name: (variants[name][1] / float(np.median(v)), variants[name][1] / min(v))
            for name, v in times.items()}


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
    n_old = min(64, batch)
    one = min(64, batch)
    n_base = min(32, batch)
    fs = 10_000.0
    variants = {
        "given": (lambda: extract_features(signals, fs, speed=speeds), batch),
        "estimated": (lambda: extract_features(signals, fs), batch),
        "speeds_only": (lambda: estimate_speeds(signals, fs), batch),
        "old_speeds": (lambda: [legacy_estimate_speed(signals[i, 0], signals[i, 1], fs)
                                for i in range(n_old)], n_old),
        "denoised": (lambda: extract_features(signals, fs, speed=speeds, denoise="universal"),
                     batch),
        "single": (lambda: [extract_features(signals[i], fs, speed=speeds[i])
                            for i in range(one)], one),
        "lsq": (lambda: [order_amplitudes(signals[i], fs, speeds[i], DEFAULT_ORDERS)
                         for i in range(n_base)], n_base),
    }
    got = interleaved(variants, 3 if args.quick else 5)
    # the old estimator, then the table with the speed it gave (same round statistics)
    got["old_estimated"] = tuple(1.0 / (1.0 / o + 1.0 / g)
                                 for o, g in zip(got["old_speeds"], got["given"]))
    same = np.allclose(estimate_speeds(signals[:n_old], fs).speed_hz, speeds[:n_old],
                       rtol=1e-3)
    out = {"records_per_s": round(got["given"][0], 1),
           "records_per_s_denoised": round(got["denoised"][0], 1),
           "records_per_s_one_at_a_time": round(got["single"][0], 1),
           "records_per_s_speed_estimated": round(got["estimated"][0], 1),
           "baseline_old_speed_estimate_records_per_s": round(got["old_estimated"][0], 1),
           "speed_estimate_ms_per_record": round(1e3 / got["speeds_only"][0], 4),
           "baseline_old_speed_estimate_ms_per_record": round(1e3 / got["old_speeds"][0], 3),
           "baseline_lsq_order_lines_records_per_s": round(got["lsq"][0], 1),
           "best": {k: round(v[1], 1) for k, v in got.items()},
           "speed_estimates_right": bool(same), "batch": batch,
           "threads": numba.get_num_threads()}
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"extract_features, 2 channels x 10,000 samples, batch {batch}, "
          f"{numba.get_num_threads()} threads")
    print(f"{'variant (records/s over interleaved rounds)':56s} {'median':>8s} {'best':>8s}")
    for key, label in (("given", "all features, speed given, batched"),
                       ("estimated", "all features, speed estimated (estimate_speeds)"),
                       ("old_estimated", "baseline: old speed estimate, then all features"),
                       ("denoised", "all features + universal wavelet denoising"),
                       ("single", "all features, one record per call"),
                       ("lsq", "baseline: time-domain LSQ order lines only")):
        print(f"{label:56s} {got[key][0]:8.1f} {got[key][1]:8.1f}")
    print(f"speed estimate alone: {1e3 / got['speeds_only'][0]:.3f} ms/record batched (best "
          f"{1e3 / got['speeds_only'][1]:.3f}), old estimator {1e3 / got['old_speeds'][0]:.2f} "
          f"(best {1e3 / got['old_speeds'][1]:.2f}); estimates within 0.1 % of the truth on "
          f"these records: {'yes' if same else 'NO'}")
    print("goal: 2000 records/s with the speed given (without denoising), 1000 with the speed "
          "estimated, 1000 with denoising")
    return 0


if __name__ == "__main__":
    sys.exit(main())
