"""A machine model on labelled records of another simulator (issue 10's hidden check).

Scores every ``NAME.csv`` of a directory that has a ``NAME.json`` beside it (its truth:
``unbalance``, ``crack``, ``rub``, ``looseness`` as 0/1, ``rpm``, optionally ``group``) with a
model, as ``rotorfault score MODEL FILE --rpm R`` does, on the clean records and with white
noise added at 20 and 10 dB (rotorfault's noise model, seeded by the record's place in the
sorted directory and the SNR), and prints per
SNR the per-label accuracy, recall, false-alarm rate and exact match, then the share of
records called each fault per group.  ``benchmarks/independent/ross_records.py`` makes such a
directory with ROSS.

With ``--twins FAULT=DIR`` (``ross_records.py --without FAULT`` writes DIR: each record's
twin, the same draws with that fault left out) it also measures what the other code's physics
makes visible, as ``evaluate`` does on rotorfault's own test sets (issue 11): the fault's d'
per record and SNR from the noise-free difference record - twin on the channels the model
reads, its mean and 1X line removed; then recall in d' bins beside the ideal observer's, a90,
and the exact match over the records whose present faults all have d' >= 10.  A present fault
without a twin makes its record's visibility unknown: it stays out of those figures.

    python benchmarks/bench_independent_records.py runs/two-disk-rig/model /tmp/ross_recs
    python benchmarks/bench_independent_records.py MODEL DIR --snr 20 --json
    python benchmarks/bench_independent_records.py MODEL DIR --twins crack=/tmp/nocrack \
        --twins rub=/tmp/norub
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from rotorfault.models.visibility import DPRIME_EDGES, VISIBLE_DPRIME, visibility_report
from rotorfault.pipelines.csv_io import write_record_csv
from rotorfault.pipelines.score import load_scoring_model, score_file
from rotorfault.simulate.noise import add_measurement_noise
from rotorfault.simulate.visibility import (
    VISIBILITY_FAULTS,
    channel_dprime,
    effect_energy,
    power_column,
    snr_per_row,
)

LABELS = ("unbalance", "crack", "rub", "looseness")


def load_records(directory: Path) -> list[tuple[Path, dict]]:
    """(csv, truth) of every record with both files; a truth without its labels is an error."""
    out = []
    for meta in sorted(directory.glob("*.json")):
        truth = json.loads(meta.read_text())
        csv = meta.with_suffix(".csv")
        if not truth.get("ok", True) or not csv.exists():
            continue
        missing = [k for k in (*LABELS, "rpm") if k not in truth]
        if missing:
            raise SystemExit(f"{meta}: missing {', '.join(missing)}")
        out.append((csv, truth))
    if not out:
        raise SystemExit(f"{directory}: no record with a .csv and a .json beside it")
    return out


def score_records(model_path: str, records, snrs) -> pd.DataFrame:
    """One row per record and SNR: truth, decisions and probabilities."""
    model = load_scoring_model(model_path)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for k, (csv, truth) in enumerate(records):
            table = np.loadtxt(csv, delimiter=",", skiprows=1)
            for snr in snrs:
                path = csv
                if snr is not None:
                    xy = add_measurement_noise(table[:, 1:5].T, snr,   # one plane or two
                                               np.random.default_rng([k, int(round(snr))]))
                    path = Path(tmp) / f"{csv.stem}_{snr:g}.csv"
                    write_record_csv(path, table[:, 0], *xy[:2],
                                     second_plane=tuple(xy[2:4]) if len(xy) == 4 else None)
                res = score_file(model, path, rpm=float(truth["rpm"]), evidence=0)
                if not res.ok:
                    print(f"{csv.name}: {res.error}", file=sys.stderr)
                    continue
                rows.append({"record": csv.stem, "snr": "clean" if snr is None else f"{snr:g} dB",
                             "group": truth.get("group", ""),
                             **{f"true_{k}": int(truth[k]) for k in LABELS},
                             **{f"call_{k}": int(res.decision.get(k, 0)) for k in LABELS},
                             **{f"p_{k}": float(res.proba.get(k, np.nan)) for k in LABELS}})
    return pd.DataFrame(rows)


def parse_twins(specs: list[str] | None) -> dict[str, Path]:
    """``FAULT=DIR`` arguments as {fault: directory}; a bad one is a one-line exit."""
    out: dict[str, Path] = {}
    for spec in specs or []:
        fault, sep, directory = spec.partition("=")
        if not sep or fault not in VISIBILITY_FAULTS or not directory:
            raise SystemExit(f"--twins {spec!r}: expected FAULT=DIR with FAULT one of "
                             f"{', '.join(VISIBILITY_FAULTS)}")
        if fault in out:
            raise SystemExit(f"--twins: {fault} given twice")
        if not Path(directory).is_dir():
            raise SystemExit(f"--twins {spec!r}: {directory} is not a directory")
        out[fault] = Path(directory)
    return out


def _planes(csv: Path, n_channels: int) -> np.ndarray:
    table = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
    if table.shape[1] < 1 + n_channels:
        raise SystemExit(f"{csv}: {table.shape[1] - 1} signal columns, the model reads "
                         f"{n_channels}")
    return table[:, 0], table[:, 1:1 + n_channels].T


#: The scenario keys a twin must share with its record (ross_records.py writes them).
TWIN_KEYS = ("rpm", "unbalance_kg_m", "unbalance_phase_rad", "crack_depth",
             "crack_position_m", "rub_clearance_m", "rub_stiffness")


def _same(a, b) -> bool:
    """One scenario value in two JSONs: equal, numbers to 1e-9 (a twin's clearance comes
    from the same linear runs, to the last digits)."""
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, int | float) and isinstance(b, int | float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=0.0)
    return a == b


def twin_effects(records, twins: dict[str, Path], n_channels: int) -> dict[str, dict]:
    """Per fault, record stem -> (effect energy, clean power) per channel (m^2), from the
    record and its twin in that fault's directory; records whose fault is absent, or that
    have no twin, are left out (their d' is unknown).  A twin must say which fault it lacks
    (``twin_without``) and share its record's scenario (:data:`TWIN_KEYS`)."""
    out: dict[str, dict] = {}
    for fault, directory in twins.items():
        effects = {}
        for csv, truth in records:
            twin_csv = directory / csv.name
            if not int(truth[fault]) or not twin_csv.exists():
                continue
            meta = json.loads(twin_csv.with_suffix(".json").read_text())
            if meta.get("twin_without") != fault:
                raise SystemExit(f"{twin_csv}: not a twin without {fault} (twin_without: "
                                 f"{meta.get('twin_without')!r}; ross_records.py --without "
                                 f"{fault} writes them)")
            differ = [k for k in TWIN_KEYS if not _same(meta.get(k), truth.get(k))]
            if differ:
                raise SystemExit(f"{twin_csv}: not the twin of {csv.name}: "
                                 f"{', '.join(differ)} differ (another --seed?)")
            t, rec = _planes(csv, n_channels)
            _, twin = _planes(twin_csv, n_channels)
            if twin.shape != rec.shape:
                raise SystemExit(f"{twin_csv}: {twin.shape[1]} samples, its record "
                                 f"{rec.shape[1]}")
            fs = (t.size - 1) / (t[-1] - t[0])
            effects[csv.stem] = (effect_energy(rec - twin, fs, float(truth["rpm"]) / 60.0),
                                 rec.var(axis=1))
        out[fault] = effects
    return out


def _row_snr(df: pd.DataFrame) -> np.ndarray:
    return np.array([np.inf if s == "clean" else float(s.split()[0]) for s in df["snr"]])


def twin_dprime(df: pd.DataFrame, effects: dict[str, dict]) -> dict[str, np.ndarray]:
    """d' of each fault in each scored row as ``evaluate`` reads it
    (:func:`~rotorfault.simulate.visibility.channel_dprime`: ``sqrt(sum_c E_c / sigma_c^2)``
    at a noisy row, ``inf`` at a clean one), NaN where the fault is absent or its twin is
    missing."""
    snr = snr_per_row(_row_snr(df), len(df))
    out = {}
    for fault, table in effects.items():
        have = df["record"].isin(table.keys()).to_numpy()
        d = np.full(len(df), np.nan)
        if have.any():
            stems = df["record"][have]
            energy = np.stack([table[s][0] for s in stems])
            power = np.stack([table[s][1] for s in stems])
            channels = [f"ch{c}_{a}" for c in range(energy.shape[1] // 2) for a in "xy"]
            rows = pd.DataFrame(power, columns=[power_column(c) for c in channels])
            for k, c in enumerate(channels):
                rows[f"twin_energy_{c}"] = energy[:, k]
            d[have] = channel_dprime(rows, [f"twin_energy_{c}" for c in channels], channels,
                                     snr[have], "run twin_effects first")
        out[fault] = d
    return out


def twin_visibility(df: pd.DataFrame, dprime: dict[str, np.ndarray]) -> dict:
    """:func:`~rotorfault.models.visibility.visibility_report` of the scored rows, grouped by
    the records' group."""
    snr = _row_snr(df)
    y_true = df[[f"true_{k}" for k in LABELS]].to_numpy()
    y_pred = df[[f"call_{k}" for k in LABELS]].to_numpy()
    dp = {k: dprime.get(k, np.full(len(df), np.nan)) for k in VISIBILITY_FAULTS}
    return visibility_report(y_true, y_pred, LABELS, dp, snr,
                             groups={"group": df["group"].astype(str).to_numpy()})


def print_visibility(report: dict, faults) -> None:
    """The PoD table of each fault with twins, a90, and exact match over visible records."""
    print(f"\nvisibility against the twins (d' >= {VISIBLE_DPRIME:g} is visible; bins "
          f"{', '.join(f'{e:g}' for e in DPRIME_EDGES)}):")
    for fault in faults:
        lab = report["labels"][fault]
        a90 = "never" if lab["a90"] is None else f"{lab['a90']:.1f}"
        ideal = "never" if lab["ideal_a90"] is None else f"{lab['ideal_a90']:.1f}"
        print(f"{fault}: a90 {a90} (ideal {ideal}), false alarms {lab['false_alarm_rate']:.3f}"
              f", {lab['n_present']} present rows, {lab['n_unknown']} of them without a twin")
        for b, ib in zip(lab["pod_curve"], lab["ideal_curve"]):
            if b["n"]:
                span = f"{b['dprime_lo']:g}-{b['dprime_hi']:g}"
                print(f"  d' {span:<7} n {b['n']:>3}  recall "
                      f"{b['recall']:.2f}  ideal {ib['recall']:.2f}")
    vis, share = report["exact_match_visible"], report["share_visible"]
    print("exact match over the records whose faults are all visible: " + ", ".join(
        f"{k} {v['exact_match']:.3f} (n {v['n']}, {share[k]:.0%} of rows)"
        for k, v in vis.items() if v["n"]))
    for value, by_snr in report.get("exact_match_visible_by", {}).get("group", {}).items():
        print(f"  {value}: " + ", ".join(f"{k} {v['exact_match']:.3f} (n {v['n']})"
                                        for k, v in by_snr.items() if v["n"]))


def summary(df: pd.DataFrame) -> dict:
    """Per SNR: n, exact match, and per label accuracy, recall and false-alarm rate."""
    out = {}
    for snr, s in df.groupby("snr", sort=False):
        labels = {}
        for k in LABELS:
            t, c = s[f"true_{k}"], s[f"call_{k}"]
            labels[k] = {"accuracy": float((t == c).mean()),
                         "recall": float(c[t == 1].mean()) if (t == 1).any() else None,
                         "false_alarm_rate": float(c[t == 0].mean()) if (t == 0).any() else None}
        exact = np.all([s[f"true_{k}"] == s[f"call_{k}"] for k in LABELS], axis=0)
        out[snr] = {"n": int(len(s)), "exact_match": float(exact.mean()), "labels": labels}
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("model", help="model directory (e.g. runs/NAME/model)")
    p.add_argument("records", help="directory of NAME.csv + NAME.json")
    p.add_argument("--snr", type=float, action="append",
                   help="SNR in dB to add noise at (repeatable; default 20 and 10)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--twins", action="append", metavar="FAULT=DIR",
                   help="twins of the records without FAULT (crack, rub or looseness; "
                        "ross_records.py --without): adds PoD, a90 and exact match over the "
                        "visible records (repeatable)")
    args = p.parse_args(argv)
    twins = parse_twins(args.twins)
    records = load_records(Path(args.records))
    snrs = [None, *(args.snr if args.snr else (20.0, 10.0))]
    df = score_records(args.model, records, snrs)
    res = summary(df)
    report = None
    if twins:
        n_channels = 2 * load_scoring_model(args.model).planes
        report = twin_visibility(df, twin_dprime(df, twin_effects(records, twins,
                                                                   n_channels)))
    if args.json:
        print(json.dumps(res if report is None else {**res, "visibility": report}, indent=1,
                         default=float))
        return 0
    print(f"{len(records)} records of {args.records}, model {args.model}")
    print(f"{'SNR':<8}{'n':>4}  " + "  ".join(f"{k:>22}" for k in LABELS) + "   exact")
    print(" " * 14 + "  ".join(f"{'acc / recall / FA':>22}" for _ in LABELS))
    for snr, r in res.items():
        cells = []
        for k in LABELS:
            v = r["labels"][k]
            cells.append(" / ".join("  - " if v[m] is None else f"{v[m]:.2f}"
                                    for m in ("accuracy", "recall", "false_alarm_rate")))
        print(f"{snr:<8}{r['n']:>4}  " + "  ".join(f"{c:>22}" for c in cells)
              + f"   {r['exact_match']:.3f}")
    if df["group"].astype(bool).any():
        print("\nshare of records called each fault, by group:")
        calls = df.groupby(["snr", "group"], sort=False)[[f"call_{k}" for k in LABELS]].mean()
        calls.columns = list(LABELS)
        print(calls.round(2).to_string())
    if report is not None:
        print_visibility(report, list(twins))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
