"""A machine model on labelled records of another simulator (issue 10's hidden check).

Scores every ``NAME.csv`` of a directory that has a ``NAME.json`` beside it (its truth:
``unbalance``, ``crack``, ``rub``, ``looseness`` as 0/1, ``rpm``, optionally ``group``) with a
model, as ``rotorfault score MODEL FILE --rpm R`` does, on the clean records and with white
noise added at 20 and 10 dB (rotorfault's noise model, seeded by the record's place in the
sorted directory and the SNR), and prints per
SNR the per-label accuracy, recall, false-alarm rate and exact match, then the share of
records called each fault per group.  ``benchmarks/independent/ross_records.py`` makes such a
directory with ROSS.

    python benchmarks/bench_independent_records.py runs/two-disk-rig/model /tmp/ross_recs
    python benchmarks/bench_independent_records.py MODEL DIR --snr 20 --json
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from rotorfault.pipelines.csv_io import write_record_csv
from rotorfault.pipelines.score import load_scoring_model, score_file
from rotorfault.simulate.noise import add_measurement_noise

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
    args = p.parse_args(argv)
    records = load_records(Path(args.records))
    snrs = [None, *(args.snr if args.snr else (20.0, 10.0))]
    df = score_records(args.model, records, snrs)
    res = summary(df)
    if args.json:
        print(json.dumps(res, indent=1))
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
