"""Could a detector know that a fault is absent?  d' of the fault a record lacks, had it one.

The exact match over visible records (issue 11) asks each *present* fault to be visible, and
the model must still say "no crack" on a record without one.  Where a crack would be hidden
(under a rub, under a fault-grade unbalance), no detector can tell that record from its cracked
neighbour, so a visible record can still be undecidable.  For each good test record of a
presets run and each of crack and rub it lacks, this simulates its *counterfactual*: the same
record (parameters, speed, static initial state, step) with that fault added as the
generator adds it (a crack's depth, angle and breathing law; a stator's stiffness factor,
friction and clearance ratio between the static position and the free orbit), and measures
its d' against the record as the twins do: the noise-free difference, less its mean and 1X
line per channel, over the noise sigma of the channels the run's model reads.

A record is *decidable* at an SNR when its present faults are visible (d' >= 10 against
their twins, as ``evaluate``) and its absent ones would be (d' >= 10 against the
counterfactual).  A counterfactual stator that the rotor does not touch would not make a
rub record: it is drawn afresh with its clearance ratio shrunk, as the generator retries a
rub (up to the config's ``max_attempts``; the generator's linear pre-check of each draw is
not repeated), and a record whose stator is never touched is left out of the decidable set
(``unknown``).  The draws have a stream of their own (:data:`ABSENT_STREAM`), apart from
the generator's.  It prints the run's
model's exact match over the visible and over the decidable records per SNR and per kind
of record (preset and unbalance grade), and the crack's false alarms on visible rub-only
records split by whether a crack would show.

    python benchmarks/bench_absent_visibility.py --run runs/default
    python benchmarks/bench_absent_visibility.py --run runs/default --n 60 --json

Cost: two simulations per absent fault and record (the record again, and its
counterfactual), and one more per retried stator: 19 s for the default run's 251 test
records on two cores, plus the model's evaluation at four SNRs.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from rotorfault.models.training import evaluate_model
from rotorfault.models.visibility import VISIBLE_DPRIME, record_kinds
from rotorfault.simulate.crack import breathing_law
from rotorfault.simulate.dataset import load_dataset
from rotorfault.simulate.records import CHANNELS, simulate_records
from rotorfault.simulate.sampling import RUB_RETRY_SHRINK, _free_orbit
from rotorfault.simulate.training_twins import preset_record_from_row
from rotorfault.simulate.visibility import (
    channel_dprime,
    effect_energy,
    fault_dprime,
    power_column,
    simulate_twins,
    snr_per_row,
)

LABELS = ("unbalance", "crack", "rub", "looseness")
#: Faults whose absence is measured (looseness is found where the physics shows it).
ABSENT_FAULTS = ("crack", "rub")
DEFAULT_SNRS = (0.0, 10.0, 20.0, None)
#: Stream of the counterfactual draws (apart from the generator's record and rotor streams).
ABSENT_STREAM = 7 << 40


def counterfactual(record: dict, fault: str, cfg, rng: np.random.Generator,
                   shrink: int = 0) -> dict:
    """The record with ``fault`` added, drawn as :mod:`~rotorfault.simulate.sampling`
    draws it for a record that has it (``shrink``: a stator's clearance ratio times
    ``RUB_RETRY_SHRINK ** shrink``, as the generator retries a rub that did not touch)."""
    if fault not in ABSENT_FAULTS:
        raise ValueError(f"fault must be one of {', '.join(ABSENT_FAULTS)}, got {fault!r}")
    if not (isinstance(shrink, int) and shrink >= 0):
        raise ValueError(f"shrink must be an int >= 0, got {shrink!r}")
    rec = dict(record)
    if fault == "crack":
        rec.update(crack_depth=cfg.crack_depth.draw(rng),
                   crack_beta=cfg.crack_beta.draw(rng) % (2 * math.pi),
                   crack_model=breathing_law(cfg.crack_model, rng),
                   crack_reference=cfg.crack_reference)
    elif fault == "rub":
        rec.update(rub_stiffness=rec["rub_stiffness"] * cfg.rub_stiffness_factor.draw(rng),
                   rub_friction=cfg.rub_friction.draw(rng))
        ratio = min(cfg.rub_clearance_ratio.draw(rng) * RUB_RETRY_SHRINK**shrink, 1.0)
        r_static, r_free = _free_orbit(rec)
        rec.update(rub=True, rub_clearance=r_static + ratio * (r_free - r_static))
    return rec


def draw_rng(seed: int, record_id: int, fault: str, attempt: int) -> np.random.Generator:
    """The generator of one counterfactual draw: its own stream, per record, fault and
    attempt (a retried stator is drawn afresh, as the generator redraws a record)."""
    return np.random.default_rng(np.random.SeedSequence(
        [seed, ABSENT_STREAM, record_id, ABSENT_FAULTS.index(fault), attempt]))


def absent_effects(ds, rows: pd.DataFrame, channels, seed: int) -> pd.DataFrame:
    """Per record and absent fault: the counterfactual's effect energy on ``channels`` (m^2,
    one column per channel) and whether it is a fault at all (a stator touched).  Each
    counterfactual runs at its record's step, as the twins do
    (:func:`~rotorfault.simulate.visibility.simulate_twins`)."""
    cfg = ds.config
    items = []                                    # (record, fault, record id, step, omega)
    for _, row in rows.iterrows():
        base = preset_record_from_row(row)
        for fault in ABSENT_FAULTS:
            if int(row[fault]) or (fault == "rub" and bool(row["stator_present"])):
                continue               # present, or a stator already there (inactive rub)
            items.append((base, fault, int(row["record_id"]), float(row["dt_s"]),
                          float(row["omega"])))
    if not items:
        return pd.DataFrame(columns=["record_id", "fault", "active", *channels])
    read = [CHANNELS.index(c) for c in channels]

    def simulate(jobs):              # (item, attempt or None for the record itself, step)
        recs = [{**(items[j][0] if attempt is None else counterfactual(
                    items[j][0], items[j][1], cfg,
                    draw_rng(seed, items[j][2], items[j][1], attempt), shrink=attempt)),
                 "max_dt": dt} for j, attempt, dt in jobs]
        res = simulate_records(recs, fs=ds.fs, duration_s=float(cfg.duration_s))
        return np.asarray(res.signals, dtype=float), res.facts

    steps = [{"dt_s": item[3]} for item in items]
    sig, _ = simulate([(j, None, item[3]) for j, item in enumerate(items)])
    reference = dict(enumerate(sig))
    result: dict[int, tuple] = {}
    todo = list(range(len(items)))
    for attempt in range(max(1, int(cfg.max_attempts))):   # a stator not touched: drawn
        reference, twin = simulate_twins([(j, attempt) for j in todo], steps, reference,
                                         simulate)             # afresh, closer
        for j in todo:
            result[j] = twin[(j, attempt)]
        todo = [j for j in todo if items[j][1] == "rub" and result[j][1]["status"] == "ok"
                and not result[j][1]["contact_fraction"] > 0]
        if not todo:
            break
    out = []
    for j, (_, fault, rid, _, omega) in enumerate(items):
        cf_sig, cf_facts = result[j]
        ok = cf_facts["status"] == "ok" and np.all(np.isfinite(reference[j]))
        active = ok and (fault != "rub" or cf_facts["contact_fraction"] > 0)
        energy = (effect_energy(cf_sig[read] - reference[j][read], ds.fs, omega / (2 * math.pi))
                  if ok else np.full(len(read), np.nan))
        out.append({"record_id": rid, "fault": fault, "active": bool(active),
                    **dict(zip(channels, energy))})
    return pd.DataFrame(out)


def absent_dprime(effects: pd.DataFrame, meta: pd.DataFrame, channels, snr_db) -> pd.Series:
    """d' of each counterfactual at ``snr_db`` (None: clean, ``inf`` where it changes the
    record at all) as the twins' (:func:`~rotorfault.simulate.visibility.channel_dprime`),
    NaN where it is no fault (a stator not touched) or was flagged."""
    powers = [power_column(c) for c in channels]
    table = meta.set_index("record_id").loc[effects["record_id"], powers].reset_index(drop=True)
    for c in channels:
        table[f"absent_energy_{c}"] = effects[c].to_numpy(dtype=float)
    d = channel_dprime(table, [f"absent_energy_{c}" for c in channels], channels,
                       snr_per_row(snr_db, len(table)), "run absent_effects first")
    energy = effects[list(channels)].to_numpy(dtype=float)
    d = np.where(effects["active"].to_numpy() & np.all(np.isfinite(energy), axis=1), d, np.nan)
    return pd.Series(d, index=effects.index)


def decidable_table(scored: pd.DataFrame, meta: pd.DataFrame, effects: pd.DataFrame,
                    channels, snrs) -> pd.DataFrame:
    """The scored rows with ``visible`` (present faults all at d' >= 10), ``absent_known``
    (every measured absent fault is a fault: its counterfactual ran and touched) and
    ``decidable`` (visible, and every absent one would be visible)."""
    parts = []
    m = meta.set_index("record_id")
    for snr in snrs:
        key = math.inf if snr is None else float(snr)
        rows = scored[scored["snr_db"] == key].copy()
        sub = m.loc[rows["record_id"]].reset_index()
        visible = np.ones(len(rows), dtype=bool)
        for f in ("crack", "rub", "looseness"):
            d = fault_dprime(sub, f, snr, channels=channels)
            present = rows[f"true_{f}"].to_numpy() == 1
            visible &= ~present | (d >= VISIBLE_DPRIME)
        rows["visible"] = visible
        eff = effects.assign(dprime=absent_dprime(effects, meta, channels, snr))
        rows["absent_known"] = True
        rows["absent_hidden"] = False
        for f in ABSENT_FAULTS:
            e = eff[eff["fault"] == f].set_index("record_id")["dprime"]
            d = rows["record_id"].map(e)
            measured = rows["record_id"].isin(e.index).to_numpy()
            rows[f"absent_dprime_{f}"] = d.to_numpy()
            rows["absent_known"] &= ~measured | ~np.isnan(d.to_numpy())
            rows["absent_hidden"] |= measured & (d.to_numpy() < VISIBLE_DPRIME)
        rows["decidable"] = rows["visible"] & rows["absent_known"] & ~rows["absent_hidden"]
        kinds = record_kinds(sub["preset"].to_numpy(), rows["true_unbalance"].to_numpy())
        rows["kind"] = kinds["preset_unbalance"]
        rows["snr"] = "clean" if snr is None else f"{snr:g}"
        parts.append(rows)
    out = pd.concat(parts, ignore_index=True)
    out["exact"] = np.all([out[f"true_{k}"] == out[f"call_{k}"] for k in LABELS], axis=0)
    return out


def summary(table: pd.DataFrame) -> dict:
    """Per SNR (and per kind): exact match over the visible and the decidable records, the
    share of visible records that are decidable, and the crack's false alarms on visible
    rub-only records with and without a crack that would show."""
    out = {}
    for snr, s in table.groupby("snr", sort=False):
        vis, dec = s[s["visible"]], s[s["decidable"]]
        rub_only = vis[(vis["true_rub"] == 1) & (vis["true_crack"] == 0)]
        shows = rub_only["absent_dprime_crack"] >= VISIBLE_DPRIME
        hides = rub_only["absent_dprime_crack"] < VISIBLE_DPRIME   # NaN (unknown): neither
        by_kind = {}
        for kind, k in s.groupby("kind"):
            kv, kd = k[k["visible"]], k[k["decidable"]]
            by_kind[kind] = {"visible": _rate(kv), "decidable": _rate(kd)}
        out[snr] = {"n": int(len(s)), "exact_match": float(s["exact"].mean()),
                    "visible": _rate(vis), "decidable": _rate(dec),
                    "unknown": int((s["visible"] & ~s["absent_known"]).sum()),
                    "rub_only_crack_false_alarms": {
                        "crack_would_show": _fa(rub_only[shows]),
                        "crack_would_hide": _fa(rub_only[hides])},
                    "by_kind": by_kind}
    return out


def _rate(rows: pd.DataFrame) -> dict:
    return {"exact_match": float(rows["exact"].mean()) if len(rows) else None,
            "n": int(len(rows))}


def _fa(rows: pd.DataFrame) -> dict:
    return {"false_alarm_rate": float(rows["call_crack"].mean()) if len(rows) else None,
            "n": int(len(rows))}


def _cell(r: dict) -> str:
    return "   -   (  0)" if r["exact_match"] is None else f"{r['exact_match']:.3f} ({r['n']:>3})"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--run", required=True, help="a `rotorfault run` directory of the presets")
    p.add_argument("--n", type=int, default=0, help="test records (0: every good one)")
    p.add_argument("--seed", type=int, default=0, help="seed of the counterfactual draws")
    p.add_argument("--out", help="write the per-row table (parquet) here")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = p.parse_args(argv)
    run = Path(args.run)
    if not (run / "model").is_dir() or not (run / "data" / "test").is_dir():
        raise SystemExit(f"{run}: not a `rotorfault run` directory (model/ and data/test/)")
    if args.n < 0:
        raise SystemExit(f"--n must be >= 0, got {args.n}")
    ds = load_dataset(run / "data" / "test")
    if ds.machine is not None:
        raise SystemExit(f"{run}: a machine run; this benchmark reads presets runs")
    meta = ds.metadata
    good = meta[meta["good"]].sort_values("record_id")
    if args.n:
        good = good.iloc[:args.n]
    report = evaluate_model(run / "model", ds, snrs=DEFAULT_SNRS, ids=good["record_id"],
                            rows=True)
    if "visibility" not in report:
        raise SystemExit(f"{run}: its test set has no fault visibilities (a run of an older "
                         "rotorfault: run it again)")
    channels = tuple(report["visibility"]["channels"])      # as the run's d' reads them
    t0 = time.perf_counter()
    effects = absent_effects(ds, good, channels, args.seed)
    t_sim = time.perf_counter() - t0
    table = decidable_table(report["rows"], meta, effects, channels, DEFAULT_SNRS)
    if args.out:
        table.to_parquet(args.out)
    res = summary(table)
    if args.json:
        print(json.dumps(res, indent=1))
        return 0
    print(f"{len(good)} records of {run}, channels {', '.join(channels)}; "
          f"{len(effects)} counterfactuals in {t_sim:.0f} s "
          f"({int((~effects['active']).sum())} not a fault: a stator not touched or flagged)")
    print(f"{'SNR':<7}{'exact':>7}   {'visible':>12}   {'decidable':>12}  unknown   "
          "crack FA on visible rub-only: crack would show / hide")
    for snr, r in res.items():
        fa = r["rub_only_crack_false_alarms"]
        cells = [("-" if v["false_alarm_rate"] is None else f"{v['false_alarm_rate']:.2f}")
                 + f" ({v['n']})" for v in (fa["crack_would_show"], fa["crack_would_hide"])]
        print(f"{snr:<7}{r['exact_match']:>7.3f}   {_cell(r['visible'])}   "
              f"{_cell(r['decidable'])}  {r['unknown']:>7}   {cells[0]} / {cells[1]}")
    print("\nby kind, visible / decidable:")
    kinds = sorted({k for r in res.values() for k in r["by_kind"]})
    print(f"{'kind':<24}" + "".join(f"{snr:>28}" for snr in res))
    for kind in kinds:
        cells = []
        for r in res.values():
            k = r["by_kind"].get(kind)
            cells.append("" if k is None else f"{_cell(k['visible'])} / {_cell(k['decidable'])}")
        print(f"{kind:<24}" + "".join(f"{c:>28}" for c in cells))
    return 0


if __name__ == "__main__":
    sys.exit(main())
