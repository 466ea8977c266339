"""How much of a model's missed faults no detector could find: d' of each test record's
fault against its twin (every other parameter exact) and against the nearest fault-free record
over the parameters a detector does not know (``rotorfault.simulate.nuisance_visibility``),
beside the run's feature model's recall.

For each group of test records (by default: cracked records with a periodic rub, with a
quasi-periodic rub, without a rub) it prints the median d' both ways, the share of records at
d' >= 3 (where an ideal observer finds 0.9 at 5 % false alarms) both ways, the model's recall
at its threshold, and the recall an ideal observer would reach at the model's false-alarm rate
in the group (read on the group's records without the fault) with either d'; then the model's
balanced accuracy in the group (the mean of its recall and its specificity) beside the ideal
observer's, ``Phi(d' / 2)`` per record, either way.
A model near the nuisance-searched ideal is at the limit of what a steady record shows.

    python benchmarks/bench_nuisance_visibility.py --run runs/lab-rig          # crack
    python benchmarks/bench_nuisance_visibility.py --run runs/lab-rig --n 8 --json
    python benchmarks/bench_nuisance_visibility.py --run runs/default --fault rub
    python benchmarks/bench_nuisance_visibility.py --run runs/default --n 8 --starts 4
    python benchmarks/bench_nuisance_visibility.py --run runs/default --other-faults searched
    python benchmarks/bench_nuisance_visibility.py --run runs/default --preset seed001 \
        --unbalance fault --min-dprime 10 --other-faults searched

The run is a ``rotorfault run`` directory, of the presets or of a machine (its ``data/test``
and ``model``; d' reads the channels the model reads: both planes for a model of two planes
at once, or with ``--one-plane`` its one-plane model ``model/one_plane`` on the pair's first,
as the benchmark read until stop 35). ``--preset`` and ``--min-dprime 10`` narrow the search
to one preset's visible records. Cost:
``generations * population`` simulations per record (480 by default: for a 1 s
lab-rig record on two cores, 23-29 s), times ``--starts``, plus the screen's
``population * (starts - 1)``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

from rotorfault.features.dataset import dataset_features, probe_pair, read_channels
from rotorfault.models.nuisance_summary import ideal_accuracy, ideal_recall
from rotorfault.models.persistence import load, read_card
from rotorfault.models.training import feature_design
from rotorfault.pipelines.score import ONE_PLANE_MODEL_DIR
from rotorfault.simulate.dataset import load_dataset
from rotorfault.simulate.nuisance_visibility import (
    GENERATIONS,
    MEASURES,
    OTHER_FAULTS,
    POPULATION,
    nuisance_dprime,
)
from rotorfault.simulate.visibility import fault_dprime

#: Unbalance labels a run of the benchmark can be restricted to (``--unbalance``).
UNBALANCE = ("any", "healthy", "fault")


def groups(meta: pd.DataFrame, fault: str, unbalance: str = "any",
           preset: str | None = None) -> dict[str, tuple[pd.Index, pd.Index]]:
    """The good test records with ``fault`` measured and those without it, by what else they
    hold (the model's false-alarm rate of a group is read on its records without the
    fault); ``unbalance`` keeps only the records with that unbalance label ("healthy": 0,
    "fault": 1) or all of them ("any"); ``preset`` only the records of that preset."""
    if unbalance not in UNBALANCE:
        raise ValueError(f"unbalance={unbalance!r} must be one of {UNBALANCE}")
    good = meta[meta["good"].astype(bool)]
    if preset is not None:
        if "preset" not in good or preset not in set(good["preset"].astype(str)):
            known = sorted(set(good["preset"].astype(str))) if "preset" in good else []
            raise ValueError(f"no test records of preset {preset!r}"
                             + (f"; the run has {', '.join(known)}" if known else
                                " (a machine run has no presets)"))
        good = good[good["preset"].astype(str) == preset]
    if unbalance != "any":
        good = good[good["unbalance"] == (1 if unbalance == "fault" else 0)]
    periodic = good["motion"].astype(str).str.fullmatch(r"P\d+")
    if fault == "rub":
        masks = {"rub, no crack": good["crack"] == 0, "rub and crack": good["crack"] == 1}
    else:
        rub = good["rub"] == 1 if "rub" in good else pd.Series(False, index=good.index)
        masks = {f"{fault}, periodic rub": rub & periodic,
                 f"{fault}, quasi-periodic rub": rub & ~periodic, f"{fault}, no rub": ~rub}
    has = (good[fault] == 1) & good[f"effect_energy_{fault}"].notna()
    return {name: (good.index[m & has], good.index[m & (good[fault] == 0)])
            for name, m in masks.items()}


def run_model(run: Path, one_plane: bool = False) -> tuple[Path, str | None]:
    """The feature model the search is read against, and the probe it reads (d' reads the
    same channels): the run's model on its own probe, two planes at once where it reads two;
    with ``one_plane``, for a model of two planes at once, its one-plane model
    (``model/one_plane``) on the pair's first plane (the benchmark's reading until stop 35)."""
    probe = (read_card(run / "model").get("trained_on") or {}).get("probe")
    pair = probe_pair(probe) if isinstance(probe, str) else None
    if pair is None or not one_plane:
        return run / "model", probe if probe not in (None, "both", "all") else None
    one = run / "model" / ONE_PLANE_MODEL_DIR
    if not one.exists():
        raise SystemExit(f"{run}/model reads two planes ({probe}) and has no one-plane model "
                         f"({ONE_PLANE_MODEL_DIR}/) for --one-plane")
    return one, pair[0]


def model_outputs(path: Path, probe: str, ds, fault: str, snr_db: float) -> pd.DataFrame:
    """A feature model (``path``, :func:`run_model`) on the test set's ``probe`` (one plane
    or two at once) at ``snr_db``: each record's decision for ``fault`` (``pred``) and its label
    (``truth``)."""
    model = load(path)
    feats = dataset_features(ds, snr_db=snr_db, probe=probe)
    X, Y, meta = feature_design(ds, feats)
    j = list(model.label_names_).index(fault)
    pred = model.predict(X[list(model.feature_names_in_)])[:, j]
    return pd.DataFrame({"record_id": feats["record_id"].to_numpy(), "pred": pred,
                         "truth": Y[:, j]})


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--run", type=Path, required=True, help="a `rotorfault run` directory")
    ap.add_argument("--fault", default="crack", choices=("crack", "rub", "looseness"))
    ap.add_argument("--snr", type=float, default=10.0, help="SNR of d' and the model (dB)")
    ap.add_argument("--n", type=int, default=0, help="records per group (0: all)")
    ap.add_argument("--generations", type=int, default=GENERATIONS)
    ap.add_argument("--population", type=int, default=POPULATION)
    ap.add_argument("--other-faults", default="kept", choices=OTHER_FAULTS,
                    help="kept: the candidates hold the record's other faults; searched "
                         "(presets): every combination of rub and looseness as well")
    ap.add_argument("--starts", type=int, default=1,
                    help="searches per record: the twin's plus starts - 1 from a screen of "
                         "the whole box of ranges (each as costly as the twin's)")
    ap.add_argument("--measure", default="contract", choices=MEASURES,
                    help="d' of the contract, or of the shaft-locked lines alone")
    ap.add_argument("--unbalance", default="any", choices=UNBALANCE,
                    help="only the records whose unbalance label is healthy (0) or fault (1)")
    ap.add_argument("--preset", help="only the records of this preset (presets runs)")
    ap.add_argument("--min-dprime", type=float, default=0.0,
                    help="only the records whose twin d' at --snr is at least this (10: the "
                         "visible ones)")
    ap.add_argument("--one-plane", action="store_true",
                    help="a two-plane run: read its one-plane model and d' on the first "
                         "plane (the benchmark's reading until stop 35)")
    ap.add_argument("--out", type=Path, help="write the per-record table (parquet) here")
    ap.add_argument("--json", action="store_true", help="print the summary as JSON")
    args = ap.parse_args(argv)
    if not args.min_dprime >= 0:
        print(f"--min-dprime {args.min_dprime:g} must be a d' >= 0", file=sys.stderr)
        return 2
    test = args.run / "data" / "test"
    if not (test / "dataset.json").exists() or not (args.run / "model").exists():
        print(f"{args.run} is not a finished `rotorfault run` directory",
              file=sys.stderr)
        return 2
    ds = load_dataset(test)
    meta = ds.metadata.set_index("record_id", drop=False)
    model_path, probe = run_model(args.run, args.one_plane)
    probe = probe or ds.probes[0]
    channels = read_channels(ds, probe)
    decisions = model_outputs(model_path, probe, ds, args.fault, args.snr).set_index(
        "record_id")
    summary, tables = {"run": str(args.run), "model": str(model_path), "probe": probe,
                       "fault": args.fault, "snr_db": args.snr,
                       "measure": args.measure, "starts": args.starts,
                       "other_faults": args.other_faults, "unbalance": args.unbalance,
                       "preset": args.preset, "min_dprime": args.min_dprime,
                       "groups": {}}, []
    t0 = time.perf_counter()
    try:
        chosen = groups(meta, args.fault, args.unbalance, args.preset)
    except ValueError as err:
        print(err, file=sys.stderr)
        return 2
    for name, (ids, negatives) in chosen.items():
        if args.min_dprime > 0:
            twin = fault_dprime(meta.loc[ids], args.fault, args.snr, channels=channels)
            ids = ids[np.nan_to_num(twin, nan=0.0) >= args.min_dprime]
        ids = ids[: args.n] if args.n else ids
        if len(ids) == 0 or len(negatives) == 0:
            continue
        alpha = float(decisions.loc[negatives, "pred"].mean())
        both = decisions.loc[ids.union(negatives)]
        balanced = 0.5 * (both.loc[both["truth"] == 1, "pred"].mean()
                          + 1.0 - both.loc[both["truth"] == 0, "pred"].mean())
        print(f"{name}: {len(ids)} records ...", file=sys.stderr, flush=True)
        res = nuisance_dprime(ds, args.fault, ids, snr_db=args.snr,
                              generations=args.generations, population=args.population,
                              measure=args.measure, starts=args.starts, probe=probe,
                              other_faults=args.other_faults)
        res["group"] = name
        res["model_found"] = decisions.loc[res["record_id"], "pred"].to_numpy()
        tables.append(res)
        dt, dn = res["dprime_twin"].to_numpy(), res["dprime_nuisance"].to_numpy()
        summary["groups"][name] = {
            "n": int(len(res)),
            "n_without": int(len(negatives)),
            "model_false_alarm_rate": alpha,
            "median_dprime_twin": float(np.median(dt)),
            "median_dprime_nuisance": float(np.median(dn)),
            "share_dprime_twin_ge_3": float(np.mean(dt >= 3)),
            "share_dprime_nuisance_ge_3": float(np.mean(dn >= 3)),
            "model_recall": float(res["model_found"].mean()),
            "ideal_recall_twin": ideal_recall(dt, alpha),
            "ideal_recall_nuisance": ideal_recall(dn, alpha),
            "model_balanced_accuracy": float(balanced),
            "ideal_accuracy_twin": ideal_accuracy(dt),
            "ideal_accuracy_nuisance": ideal_accuracy(dn),
        }
        if "nearest_structure" in res:
            per_structure = [c for c in res if c.startswith("dprime_as_")]
            summary["groups"][name]["nearest_structures"] = {
                str(k): int(v) for k, v in res["nearest_structure"].value_counts().items()}
            summary["groups"][name]["median_dprime_as"] = {
                c.removeprefix("dprime_as_"): float(res[c].median()) for c in per_structure}
    summary["seconds"] = round(time.perf_counter() - t0, 1)
    if args.out is not None and tables:
        pd.concat(tables, ignore_index=True).to_parquet(args.out)
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    print(f"{args.fault} at {args.snr:g} dB, {args.measure} d', {args.starts} start(s), "
          f"unbalance {args.unbalance}, preset {args.preset or 'any'}, "
          f"twin d' >= {args.min_dprime:g}, {probe}, "
          f"{args.run} ({summary['seconds']:.0f} s); recall "
          "of the model and of the ideal observer at the model's false alarms in the group")
    head = (f"{'group':30s} {'n':>4s} {'med d_twin':>10s} {'med d_nuis':>10s} "
            f"{'>=3 twin':>8s} {'>=3 nuis':>8s} {'FA':>5s} {'model':>6s} {'ideal twin':>10s} "
            f"{'ideal nuis':>10s} | {'acc model':>9s} {'twin':>5s} {'nuis':>5s}")
    print(head)
    for name, g in summary["groups"].items():
        print(f"{name:30s} {g['n']:4d} {g['median_dprime_twin']:10.1f} "
              f"{g['median_dprime_nuisance']:10.1f} {g['share_dprime_twin_ge_3']:8.2f} "
              f"{g['share_dprime_nuisance_ge_3']:8.2f} {g['model_false_alarm_rate']:5.2f} "
              f"{g['model_recall']:6.2f} "
              f"{g['ideal_recall_twin']:10.2f} {g['ideal_recall_nuisance']:10.2f} | "
              f"{g['model_balanced_accuracy']:9.2f} {g['ideal_accuracy_twin']:5.2f} "
              f"{g['ideal_accuracy_nuisance']:5.2f}")
    for name, g in summary["groups"].items():
        if "nearest_structures" in g:
            print(f"{name}: nearest structure {g['nearest_structures']}; median d' per "
                  "structure " + ", ".join(f"{k} {v:.1f}" for k, v in
                                            g["median_dprime_as"].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
