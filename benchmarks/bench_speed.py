"""Accuracy and cost of the speed estimate (no tachometer) on simulated records, the batched
:func:`rotorfault.features.estimate_speeds` against the estimator it replaced, in the same run.

For every good record of a dataset, the disk probe pair (``disk_x``, ``disk_y``) with white
measurement noise at each SNR goes through both estimators; the estimates are compared with the
true ``speed_hz`` of the metadata.  Prints, per SNR and estimator, the fraction of records
within 0.5 % and 2 % of the truth and the time per record; for the new estimator also how
often its confidence is low and how accurate the confident and the low-confidence estimates
are, the failures (> 0.5 %) by fault combination and by ratio estimate / truth.

The baseline, :func:`legacy_estimate_speed`, is a copy of the estimator before issue 13 (one
record per call: comb, direction rules, golden-section fit of the line power); it lives here
only as the baseline and is not part of the package.

    python benchmarks/bench_speed.py --data /tmp/speedds        # an existing dataset
    python benchmarks/bench_speed.py --n 640 --seed 3           # generate into a temp dir
    python benchmarks/bench_speed.py --data DIR --snr 20 --failures 20
    python benchmarks/bench_speed.py --data DIR --baseline-limit 0   # new estimator only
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
import scipy.fft

from rotorfault.features._checks import as_signal, check_fs
from rotorfault.features.spectrum import _HALF_BINS, fit_lines_masked, windowed_rfft
from rotorfault.features.speed import LOW_CONFIDENCE, estimate_speeds
from rotorfault.simulate.dataset import load_dataset

FAULTS = ("unbalance", "crack", "rub", "looseness", "fluid")
#: Ratios estimate / truth that the failure table names (nearest within 1 %).
NAMED_RATIOS = {"1/5": 0.2, "1/4": 0.25, "1/3": 1 / 3, "1/2": 0.5, "2/3": 2 / 3, "3/2": 1.5,
                "2": 2.0, "3": 3.0}
#: Harmonics scored by the legacy comb.
COMB_HARMONICS = 6


# --- baseline: the estimator before issue 13 ------------------------------------------------

def legacy_estimate_speed(x, y, fs: float, *, speed_range_hz=(1.0, None)) -> float:
    """The estimator before issue 13 (comb, then direction rules, then a golden-section
    line-power fit, one record at a time): the baseline of this benchmark."""
    fs = check_fs(fs)
    xm = as_signal(x, "x")
    ym = as_signal(y, "y")
    if xm.ndim != 1 or xm.shape != ym.shape:
        raise ValueError("x and y must be 1-D signals of the same length")
    lo = float(speed_range_hz[0]) if speed_range_hz[0] is not None else 1.0
    hi = speed_range_hz[1]
    hi = fs / (2.0 * COMB_HARMONICS) if hi is None else float(hi)
    if not 0 < lo < hi:
        raise ValueError(f"speed_range_hz={speed_range_hz} must satisfy 0 < low < high")
    lines = _Lines(xm, ym, fs)
    if not np.any(lines.amp[1:] > 0):
        raise ValueError("x and y are constant: no vibration to take a speed from")
    df = lines.df
    amp = lines.amp
    lo_bin, hi_bin = max(int(np.ceil(lo / df)), 2), min(int(hi / df), amp.size - 2)
    if hi_bin <= lo_bin:
        raise ValueError("the record is too short for the speed range")
    seg = amp[lo_bin: hi_bin + 1]
    is_peak = np.r_[False, (seg[1:-1] > seg[:-2]) & (seg[1:-1] >= seg[2:]), False]
    peaks = np.flatnonzero(is_peak) + lo_bin
    if peaks.size == 0:
        raise ValueError("no spectral peak in the speed range")
    peaks = peaks[np.argsort(amp[peaks])[::-1][:12]]
    floor = lines.floor

    best, best_score = None, -np.inf
    for b in peaks:
        f = lines.refine(int(b)) * df
        score = sum(max(lines.line(k * f) - floor, 0.0) / k
                    for k in range(1, COMB_HARMONICS + 1))
        if score > best_score:
            best, best_score = f, score
    best = _arbitrate(best, peaks, lines, lo_bin * df, hi_bin * df)
    f0 = _refine_with_harmonics(best, amp, df, floor, lines.refine)
    return float(_maximise_line_power(xm, ym, fs, f0, df))



#: Sub-harmonic rule: the line at ``m f`` must reach this fraction of ``f`` ...
UP_MIN_RATIO = 0.25
#: ... and this directivity (a forward, unbalance-like whirl).
UP_MIN_DIRECTIVITY = 0.5
#: Dominant-harmonic rule: the line at ``f / m`` must reach this fraction of ``f`` ...
DOWN_MIN_RATIO = 0.25
#: ... or this one when it is more forward than ``f`` by :data:`DIRECTIVITY_MARGIN`.
DOWN_MIN_RATIO_FORWARD = 0.1
#: A candidate line must reach this multiple of the median spectral level.
SWITCH_MIN_FLOOR = 5.0
#: Directivity margin: a line must be this much more forward, (F - B) / (F + B), to win.
DIRECTIVITY_MARGIN = 0.1
#: Whirl check: a higher line at least this fraction of the comb winner ...
WHIRL_MIN_RATIO = 0.12
#: ... not more than this much less forward than it.
WHIRL_DIRECTIVITY_SLACK = 0.1


class _Lines:
    """Full spectrum of ``z = x + i y`` (Hann window): forward ``F`` and backward ``B``
    magnitudes per bin, and the direction-blind level ``sqrt((F^2 + B^2) / 2)``, which equals
    ``sqrt(|X|^2 + |Y|^2)`` of the separate real spectra."""

    def __init__(self, x: np.ndarray, y: np.ndarray, fs: float):
        n = x.size
        z = (x - x.mean()) + 1j * (y - y.mean())
        spec = scipy.fft.fft(z * (0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)))
        half = n // 2
        self.fwd = np.abs(spec[: half + 1])
        self.bwd = np.abs(spec[(-np.arange(half + 1)) % n])
        self.amp = np.sqrt(0.5 * (self.fwd**2 + self.bwd**2))
        self.df = fs / n
        self.floor = float(np.median(self.amp[1:]))

    def refine(self, b: int) -> float:
        amp = self.amp
        a0, a1, a2 = (np.log(amp[b + d] + 1e-300) for d in (-1, 0, 1))
        den = a0 - 2 * a1 + a2
        return b + (0.5 * (a0 - a2) / den if den != 0 else 0.0)

    def bin(self, f: float) -> int:
        """Bin of the largest level within one bin of ``f`` (-1 beyond the spectrum)."""
        j = int(round(f / self.df))
        if j < 1 or j >= self.amp.size - 2:
            return -1
        return j - 1 + int(np.argmax(self.amp[j - 1: j + 2]))

    def line(self, f: float) -> float:
        j = self.bin(f)
        return 0.0 if j < 0 else float(self.amp[j])

    def directivity(self, f: float) -> float:
        """``(F - B) / (F + B)`` at ``f``: +1 circular forward whirl, 0 rectilinear, -1
        circular backward (the signed minor-to-major axis ratio of the line's ellipse)."""
        j = self.bin(f)
        if j < 0:
            return 0.0
        fw, bw = self.fwd[j], self.bwd[j]
        return float((fw - bw) / (fw + bw)) if fw + bw > 0 else 0.0

    def present(self, f: float, level: float) -> bool:
        a = self.line(f)
        return a >= level and a >= SWITCH_MIN_FLOOR * self.floor

    def strong_lines(self, count: int = 16) -> list[tuple[float, float]]:
        """The ``count`` largest peaks of the full spectrum, forward and backward, as
        (frequency in Hz, unsigned; magnitude)."""
        out = []
        for mag in (self.fwd, self.bwd):
            i = np.flatnonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] >= mag[2:])) + 1
            i = i[np.argsort(mag[i])[::-1][:count]]
            out += [(float(j) * self.df, float(mag[j])) for j in i]
        out.sort(key=lambda t: -t[1])
        return out[:count]

    def at(self, f: float) -> float:
        """Refined frequency of the peak nearest ``f``."""
        j = self.bin(f)
        return self.refine(j) * self.df if j >= 0 else f


def _arbitrate(f0: float, peaks: np.ndarray, lines: _Lines, lo: float, hi: float) -> float:
    """Rules applied to the comb winner ``f0`` until none fires (at most four times)."""
    f = f0
    whirl_done = False
    for _ in range(4):
        a = lines.line(f)
        d = lines.directivity(f)
        new = None
        best_d = max(d + DIRECTIVITY_MARGIN, UP_MIN_DIRECTIVITY)
        for m in range(2, 6):
            g = m * f
            if g > hi:
                break
            if (lines.present(g, UP_MIN_RATIO * a) and lines.directivity(g) > best_d):
                new, best_d = g, lines.directivity(g)
        if new is None:
            for m in (2, 3):
                g = f / m
                if g < lo:
                    break
                dg = lines.directivity(g)
                need = DOWN_MIN_RATIO_FORWARD if dg > d + DIRECTIVITY_MARGIN else DOWN_MIN_RATIO
                if lines.present(g, need * a) and not d > dg + DIRECTIVITY_MARGIN:
                    new = g
                    break
        if new is None and not whirl_done:
            whirl_done = True
            new = _whirl_switch(f, a, d, peaks, lines)
        if new is None:
            break
        f = lines.at(new)
    return f


def _whirl_switch(f: float, a: float, d: float, peaks: np.ndarray, lines: _Lines):
    tol = 2.5 * lines.df
    strong = lines.strong_lines()
    best, best_a = None, WHIRL_MIN_RATIO * a
    for b in peaks:
        p = float(b) * lines.df
        if p <= 1.05 * f:
            continue
        k = round(2 * p / f)
        if abs(p - 0.5 * k * f) <= max(tol, 0.01 * p):
            continue        # harmonic or half-order line of f
        ap = lines.amp[b]
        if (ap <= best_a or ap < SWITCH_MIN_FLOOR * lines.floor
                or lines.directivity(p) < d - WHIRL_DIRECTIVITY_SLACK):
            continue
        comb = False
        for q, aq in strong:
            if aq <= ap or abs(q - p) <= tol or abs(q - f) <= tol:
                continue
            if min(abs(p - (f + q)), abs(p - abs(f - q)), abs(p - (2 * f - q)),
                   abs(p - (2 * q - f))) <= tol:
                comb = True
                break
        if not comb:
            best, best_a = p, ap
    return best


def _maximise_line_power(x: np.ndarray, y: np.ndarray, fs: float, f0: float, df: float
                         ) -> float:
    """Final refinement: the speed whose harmonics 1X..6X (those below Nyquist) hold the most
    fitted power in x and y (golden-section search over +-0.25 bin); the exact windowed-line fit
    of :func:`~rotorfault.features.spectrum.order_lines` makes the optimum sharp."""
    n = x.size
    spec = windowed_rfft(np.stack([x - x.mean(), y - y.mean()]))
    top = max(1, min(COMB_HARMONICS, int((0.5 * fs - (_HALF_BINS + 2) * df) // (f0 + df))))
    orders = np.arange(1.0, top + 1.0)
    active = np.ones((2, orders.size), dtype=bool)

    def power(f: float) -> float:
        amp, _ = fit_lines_masked(spec, n, fs, np.array([f, f]), orders, active)
        return float(np.sum(amp**2))

    lo, hi = f0 - 0.25 * df, f0 + 0.25 * df
    ratio = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    pa, pb = power(a), power(b)
    for _ in range(24):
        if pa > pb:
            hi, b, pb = b, a, pa
            a = hi - ratio * (hi - lo)
            pa = power(a)
        else:
            lo, a, pa = a, b, pb
            b = lo + ratio * (hi - lo)
            pb = power(b)
    return 0.5 * (lo + hi)


def _refine_with_harmonics(f: float, amp: np.ndarray, df: float, floor: float, refine) -> float:
    """Average the fundamental over the clear harmonics ``k f`` (peak located to a fraction of a
    bin near each), weighted by amplitude times ``k``: the k-th line pins ``f`` k times more
    finely."""
    num = den = 0.0
    for k in range(1, COMB_HARMONICS + 1):
        b = int(round(k * f / df))
        if b < 2 or b > amp.size - 3:
            break
        j = b - 1 + int(np.argmax(amp[b - 1: b + 2]))
        if amp[j] < 10.0 * floor or not (amp[j] >= amp[j - 1] and amp[j] >= amp[j + 1]):
            continue
        fk = refine(j) * df / k
        if abs(fk - f) > 0.5 * df:
            continue
        w = amp[j] * k
        num += w * fk
        den += w
    return num / den if den > 0 else f


# --- benchmark ------------------------------------------------------------------------------

def ratio_name(r: float) -> str:
    for name, v in NAMED_RATIOS.items():
        if abs(r / v - 1) < 0.01:
            return name
    return f"other ({r:.2f})" if np.isfinite(r) else "error"


def combo(row: pd.Series) -> str:
    on = [f for f in FAULTS if f in row and int(row[f])]
    return "+".join(on) if on else "none"


def evaluate(ds, ids: np.ndarray, snr: float, n_base: int, batch: int = 64
             ) -> tuple[pd.DataFrame, float, float]:
    """Both estimators on ``ids`` at ``snr`` (the baseline on the first ``n_base``); returns
    the per-record table and the seconds per record of each."""
    fs = ds.fs
    est = np.full(ids.size, np.nan)
    conf = np.full(ids.size, np.nan)
    old = np.full(ids.size, np.nan)
    spent_new = spent_old = 0.0
    for k in range(0, ids.size, batch):
        chunk = ids[k: k + batch]
        sig = np.ascontiguousarray(ds.signals(chunk, channels=("disk_x", "disk_y"),
                                              snr_db=snr), dtype=float)
        t = time.perf_counter()
        res = estimate_speeds(sig, fs)
        spent_new += time.perf_counter() - t
        est[k: k + chunk.size] = res.speed_hz
        conf[k: k + chunk.size] = res.confidence
        for j in range(max(0, min(chunk.size, n_base - k))):
            t = time.perf_counter()
            try:
                old[k + j] = legacy_estimate_speed(sig[j, 0], sig[j, 1], fs)
            except ValueError:
                pass
            spent_old += time.perf_counter() - t
    meta = ds.metadata.iloc[ids]
    true = meta["speed_hz"].to_numpy()
    out = pd.DataFrame({"record_id": ids, "true_hz": true, "est_hz": est, "confidence": conf,
                        "ratio": est / true, "old_hz": old, "preset": meta["preset"].to_numpy(),
                        "combo": [combo(r) for _, r in meta.iterrows()]})
    out["rel_err"] = np.abs(out["ratio"] - 1)
    out["old_rel_err"] = np.abs(out["old_hz"] / true - 1)
    return out, spent_new / max(ids.size, 1), spent_old / max(min(n_base, ids.size), 1)


def report(res: pd.DataFrame, snr: float, per_new: float, per_old: float, n_fail: int
           ) -> dict:
    ok05 = float(np.mean(res["rel_err"] <= 0.005))
    ok2 = float(np.mean(res["rel_err"] <= 0.02))
    base = res[np.isfinite(res["old_hz"])]
    old05 = float(np.mean(base["old_rel_err"] <= 0.005)) if len(base) else np.nan
    old2 = float(np.mean(base["old_rel_err"] <= 0.02)) if len(base) else np.nan
    new_on_base = float(np.mean(base["rel_err"] <= 0.005)) if len(base) else np.nan
    low = res["confidence"] < LOW_CONFIDENCE
    print(f"\n=== SNR {snr:g} dB: {len(res)} records")
    print(f"  new: within 0.5 %: {100 * ok05:.1f} %, within 2 %: {100 * ok2:.1f} %, "
          f"{1e3 * per_new:.3f} ms/record (batched)")
    if len(base):
        print(f"  old: within 0.5 %: {100 * old05:.1f} %, within 2 %: {100 * old2:.1f} %, "
              f"{1e3 * per_old:.3f} ms/record, on {len(base)} records (new on them: "
              f"{100 * new_on_base:.1f} %)")
    for name, part in (("confident", res[~low]), ("low confidence", res[low])):
        if len(part):
            print(f"  {name:15s} {len(part):4d} records, within 0.5 %: "
                  f"{100 * np.mean(part['rel_err'] <= 0.005):.1f} %")
    fail = res[~(res["rel_err"] <= 0.005)].copy()
    by_combo = (res.assign(fail=~(res["rel_err"] <= 0.005))
                .groupby(["preset", "combo"])["fail"].agg(["sum", "count"]))
    by_combo = by_combo[by_combo["sum"] > 0].sort_values("sum", ascending=False)
    if len(fail):
        print("failures of the new estimator by preset / fault combination (failed / records):")
        for (preset, c), row in by_combo.iterrows():
            print(f"  {preset:8s} {c:36s} {int(row['sum']):4d} / {int(row['count'])}")
        fail["ratio_name"] = [ratio_name(r) for r in fail["ratio"]]
        print("failures by ratio estimate / truth:")
        for name, cnt in fail["ratio_name"].value_counts().items():
            print(f"  {name:16s} {cnt:4d}")
        if n_fail:
            cols = ["record_id", "preset", "combo", "true_hz", "est_hz", "ratio", "confidence",
                    "old_hz"]
            print(fail.sort_values("rel_err", ascending=False)[cols].head(n_fail)
                  .to_string(index=False))
    return {"snr_db": snr, "n": len(res), "within_0.5pct": ok05, "within_2pct": ok2,
            "ms_per_record": 1e3 * per_new, "low_confidence": float(np.mean(low)),
            "within_0.5pct_confident": float(np.mean(res.loc[~low, "rel_err"] <= 0.005))
            if (~low).any() else None,
            "baseline_n": len(base), "baseline_within_0.5pct": old05,
            "baseline_within_2pct": old2, "baseline_ms_per_record": 1e3 * per_old}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, help="dataset directory (default: generate one)")
    parser.add_argument("--n", type=int, default=640, help="records to generate (no --data)")
    parser.add_argument("--seed", type=int, default=3, help="seed to generate with (no --data)")
    parser.add_argument("--snr", type=float, nargs="+", default=[0.0, 20.0, 40.0])
    parser.add_argument("--limit", type=int, default=0, help="use the first N good records")
    parser.add_argument("--baseline-limit", type=int, default=-1,
                        help="run the old estimator on the first N records (default: all)")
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
        n_base = ids.size if args.baseline_limit < 0 else args.baseline_limit
        warm = np.asarray(ds.signals(ids[:2], channels=("disk_x", "disk_y")), dtype=float)
        estimate_speeds(warm, ds.fs)                                   # compile / warm up
        legacy_estimate_speed(warm[0, 0], warm[0, 1], ds.fs)
        print(f"dataset {data}: {len(ds)} records, {ids.size} good used, fs {ds.fs:g} Hz, "
              f"{ds.n_samples} samples; baseline on {min(n_base, ids.size)}")
        summary = []
        for snr in args.snr:
            res, per_new, per_old = evaluate(ds, ids, snr, n_base)
            summary.append(report(res, snr, per_new, per_old, args.failures))
        print("\n  SNR (dB)   within 0.5 %: new   old   within 2 %: new   old   "
              "ms/record: new    old   low conf.")
        for s in summary:
            print(f"  {s['snr_db']:8g}   {100 * s['within_0.5pct']:15.1f} "
                  f"{100 * s['baseline_within_0.5pct']:5.1f}   "
                  f"{100 * s['within_2pct']:13.1f} {100 * s['baseline_within_2pct']:5.1f}   "
                  f"{s['ms_per_record']:13.3f} {s['baseline_ms_per_record']:6.2f}   "
                  f"{100 * s['low_confidence']:8.1f} %")
        if args.json:
            print(json.dumps(summary))
    finally:
        if tmp is not None:
            tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
