"""Benchmark of the run-up order track the crack's matched 2X statistic reads: detection
power against the ideal observer, and time per run-up, against the angle-grid baseline in the
same run.

The baseline is the first version of the statistic: each run-up resampled to 16 samples per
revolution and cut into 4-revolution FFT blocks (``order_spectra``), the noise of a block the
median power of its bins off the half orders.  The new track fits every half order to 8X on
the raw samples in each 4-revolution block (``block_order_phasors``).  Detection power: a
steady 2X line of d'^2 = 100 (d' as the ideal observer's, ``rotorfault.simulate.visibility``)
in white noise adds ``d'^2 / 2`` to an ideal statistic; the figure printed is the share of it
each track reaches, over 40 noise draws.

    python benchmarks/bench_transient.py            # full run
    python benchmarks/bench_transient.py --quick --json
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from rotorfault.features.order_phasors import block_order_phasors
from rotorfault.features.order_tracking import order_spectra, shaft_angle
from rotorfault.features.transient import transient_features

FS = 2000.0


def grid_track(x: np.ndarray, sp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The baseline's 2X phasors and noise variances (one channel): an angle grid of 16
    samples per revolution, 4-revolution FFT blocks."""
    s = order_spectra(x[None], FS, speed_hz=sp, revs_per_step=4, samples_per_rev=16)
    i2 = int(np.argmin(np.abs(s.orders - 2.0)))
    off = ~np.isclose(2 * s.orders, np.round(2 * s.orders)) & (s.orders > 0.1)
    var = np.median(np.abs(s.spectrum[0][:, off]) ** 2, axis=1) / math.log(2.0)
    return s.spectrum[0, :, i2], var


def fitted_track(x: np.ndarray, sp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    p = block_order_phasors(x, FS, speed_hz=sp)
    return p.phasors[0, :, p.order(2.0)], p.noise_var[0, :, p.order(2.0)]


def share_of_ideal(track, draws: int) -> float:
    """Mean statistic gain over the noise of a steady 2X line of d'^2 = 100, over d'^2 / 2."""
    n = 6000
    sp = np.linspace(17.0, 80.0, n)
    th = shaft_angle(FS, speed_hz=sp)
    line = math.sqrt(100.0 * 2.0 / n) * np.cos(2 * th)          # energy 100 sigma^2
    rng = np.random.default_rng(0)

    def stat(x):
        z, v = track(x, sp)
        return abs(np.sum(z / v)) ** 2 / np.sum(1.0 / v)

    gain = [stat(line + e) - stat(e) for e in rng.normal(0.0, 1.0, (draws, n))]
    return float(np.mean(gain) / 50.0)


def per_run_ms(fn, rounds: int) -> float:
    fn()
    times = []
    for _ in range(rounds):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return 1e3 * float(np.median(times))


def run_timings(xy: np.ndarray, fs: float, sp: np.ndarray, rounds: int) -> dict[str, float]:
    """Median ms per run-up of the baseline grid, the fitted track and the whole
    ``transient_features`` on two channels."""
    return {
        "grid_ms": per_run_ms(lambda: order_spectra(xy, fs, speed_hz=sp, revs_per_step=4,
                                                    samples_per_rev=16), rounds),
        "fitted_ms": per_run_ms(lambda: block_order_phasors(xy, fs, speed_hz=sp), rounds),
        "transient_features_ms": per_run_ms(lambda: transient_features(xy[0], xy[1], fs, sp),
                                            max(rounds // 4, 2)),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    draws, rounds = (10, 5) if args.quick else (40, 20)
    rng = np.random.default_rng(1)
    runs = {"3 s, 2 kHz (17-85 Hz)": (6000, 17.0, 85.0), "20 s, 5 kHz (10-60 Hz)":
            (100_000, 10.0, 60.0)}
    timing = {}
    for name, (n, lo, hi) in runs.items():
        fs = FS if n == 6000 else 5000.0
        timing[name] = run_timings(rng.normal(size=(2, n)), fs, np.linspace(lo, hi, n), rounds)
    share = {"grid_baseline": round(share_of_ideal(grid_track, draws), 3),
             "fitted": round(share_of_ideal(fitted_track, draws), 3)}
    out = {"share_of_ideal_dprime2": share,
           "ms_per_run": {k: {m: round(v, 2) for m, v in t.items()} for k, t in timing.items()}}
    if args.json:
        print(json.dumps(out))
        return 0
    print("2X line of d'^2 = 100 in white noise: share of the ideal observer's statistic gain")
    for key, label in (("grid_baseline", "baseline: 16 samples/rev angle grid, FFT blocks"),
                       ("fitted", "least squares on the raw samples (block_order_phasors)")):
        print(f"  {label:56s} {out['share_of_ideal_dprime2'][key]:6.3f}")
    print("time per run-up, two channels (median ms)")
    print(f"  {'run':26s} {'grid':>8s} {'fitted':>8s} {'transient_features':>20s}")
    for name, t in timing.items():
        print(f"  {name:26s} {t['grid_ms']:8.2f} {t['fitted_ms']:8.2f} "
              f"{t['transient_features_ms']:20.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
