"""``rotorfault`` command line: a thin layer over the Python API.

Exit codes: 0 success, 1 a job failed, 2 bad arguments or config (one line naming the problem).

Only the standard library is imported here: each command imports the stages it uses, and the
parser looks up the choices that come from them (presets, liquids, probes, denoising rules)
the first time it needs one, so ``--help``, ``--version`` and bad arguments answer at once.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from .. import __version__
from .._files import atomic_write, replacing_directory
from .bifurcation_command import add_bifurcation_parser
from .campbell_command import add_campbell_parser
from .cli_args import (
    FEATURE_TABLE_ATTR,
    UsageError,
    check_output_file,
    denoise_choices,
    export_probe_choices,
    lazy_choices,
    set_workers,
)
from .dask_cluster import executor
from .machine_command import add_machine_parser
from .model_commands import add_model_parsers
from .plot_command import add_plot_parser
from .progress import ProgressBar, phase_bars
from .simulate_command import add_simulate_parser


def cmd_generate(args: argparse.Namespace) -> int:
    from ..simulate.config import load_config
    from ..simulate.dataset import fault_activity, generate_dataset, inactive_summary, summarize

    set_workers(args.workers)
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise UsageError(f"--out {args.out} exists and is not a directory")
    if args.twins and args.run_ups:
        raise UsageError("--twins makes training twins of steady records; leave it out with "
                         "--run-ups")
    if args.machine is not None:
        from ..simulate.machine_sampling import run_damping_note

        cfg = _machine_generation(args)
        note = run_damping_note(cfg)
        if note is not None:
            print(note, file=sys.stderr)
    else:
        if args.run_ups:
            raise UsageError("--run-ups needs --machine (preset run-ups: a [transient] "
                             "section in the generate config)")
        cfg = load_config(args.config, n_records=args.n, seed=args.seed)
    if args.twins and getattr(cfg, "transient", None) is not None:
        raise UsageError("--twins makes training twins of steady records; this config "
                         "generates run-ups")
    with executor(args.scheduler) as client:
        ds = generate_dataset(args.out, cfg, overwrite=args.overwrite, executor=client,
                              progress=phase_bars(f"generate {cfg.name}"), twins=args.twins)
    table = summarize(ds.metadata)
    print(table.to_string(index=False))
    meta = ds.metadata
    reasons = meta.loc[~meta["good"], "status"].value_counts()
    reason_txt = ", ".join(f"{k}: {v}" for k, v in reasons.items()) or "none"
    print(f"\n{len(meta)} records, {int(meta['good'].sum())} good, "
          f"{int((~meta['good']).sum())} flagged ({reason_txt}), "
          f"{int((meta['relabelled'] != '').sum())} relabelled (fault not physically active)"
          + (f", {int(ds.info['n_twins'])} of them twins (a good record with one present "
             "fault removed)" if ds.info.get("twins") else ""))
    activity = fault_activity(meta)
    print("physically active / drawn with the fault (good records): " + ", ".join(
        f"{r.fault} {r.active}/{r.targets}" for r in activity.itertuples()))
    if "target_class_id" in meta and "preset" in meta:      # preset datasets
        print("\nshare of each fault's target records left inactive, by preset and speed band:")
        shares = inactive_summary(meta)
        print(shares[["preset", "band", "good", *(c for c in shares if c.endswith(" inactive"))]]
              .to_string(index=False, float_format=lambda v: f"{v:.2f}"))
    print(f"dataset: {Path(args.out).resolve()}")
    return 0


def _machine_generation(args: argparse.Namespace):  # noqa: ANN202  (a generation config)
    """The generation config of ``generate --machine``: the ``[generate]`` table of a run
    config (default: the built-in machine run's), or its ``[transient]`` run-ups with
    ``--run-ups``, with ``--n`` and ``--seed`` applied."""
    from dataclasses import replace

    from .run import resolve_run_config

    run_cfg = resolve_run_config(args.config, machine=args.machine)
    cfg = run_cfg.generation
    if args.run_ups:
        if run_cfg.transient is None:
            raise UsageError(f"--run-ups: config {run_cfg.source} has no [transient] section "
                             "(see examples/configs/lab_rig_run_ups.toml)")
        cfg = run_cfg.transient
    for flag, value in (("--n", args.n), ("--seed", args.seed)):
        if value is not None and value < (1 if flag == "--n" else 0):
            raise UsageError(f"{flag} {value} must be {'>= 1' if flag == '--n' else '>= 0'}")
    return replace(cfg, **{k: v for k, v in (("n_records", args.n), ("seed", args.seed))
                           if v is not None})


def cmd_presets(args: argparse.Namespace) -> int:
    from ..simulate.presets import get_preset, preset_names

    items = []
    for name in preset_names():
        p = get_preset(name)
        items.append({"name": name, "description": p.description,
                      "first_critical_rpm": round(p.first_critical_rpm, 1),
                      "first_critical_rad_s": round(p.first_critical_speed, 3),
                      "parameters": p.values})
    if args.json:
        print(json.dumps(items, indent=2))
        return 0
    for it in items:
        print(f"{it['name']}: first critical {it['first_critical_rpm']:.0f} rpm "
              f"({it['first_critical_rad_s']:.1f} rad/s)")
        print(f"  {it['description']}")
        for key, value in it["parameters"].items():
            print(f"    {key:22s} {value:.6g}" if isinstance(value, float)
                  else f"    {key:22s} {value}")
    return 0


def cmd_export_csv(args: argparse.Namespace) -> int:
    import pandas as pd

    from ..features.dataset import probe_pair
    from ..simulate.dataset import load_dataset
    from ..simulate.labels import LABELS
    from .csv_io import probe_xy, write_record_csv

    if args.snr is not None and not math.isfinite(args.snr):
        raise UsageError(f"--snr={args.snr} must be a finite number of dB")
    ds = load_dataset(args.dir)
    final = Path(args.out)
    if final.exists() and (not final.is_dir() or any(final.iterdir())) and not args.overwrite:
        raise UsageError(f"--out {final} exists and is not empty; pass --overwrite to replace "
                         "it")
    if not final.parent.exists():
        raise UsageError(f"--out {final}: directory {final.parent} does not exist")
    meta = ds.metadata
    good = meta[meta["good"]]
    planes = probe_pair(args.probe) or (args.probe,)   # "disk+journal": x, y and x2, y2
    if args.probe == "housing":
        good = good[good["housing_free"]]
        print(f"--probe housing: exporting the {len(good)} records with a free (loose) "
              "housing; the others have a rigid housing", file=sys.stderr)
    bar = ProgressBar(len(good), label="export-csv")
    rows = []
    with replacing_directory(final) as out:
        for k, (_, row) in enumerate(good.iterrows()):
            rid = int(row["record_id"])
            sig = ds.signals(rid, snr_db=args.snr)[0]
            x, y = probe_xy(sig, planes[0], channels=ds.channels)
            second = (probe_xy(sig, planes[1], channels=ds.channels) if len(planes) == 2
                      else None)
            name = f"record-{rid:06d}.csv"
            kp = ds.keyphasor(rid) if args.keyphasor else None
            write_record_csv(out / name, ds.time, x, y, keyphasor=kp, second_plane=second)
            rows.append({"file": name, "record_id": rid,
                         **{lab: int(row[lab]) for lab in LABELS},
                         "class_name": row["class_name"], "speed_rpm": row["speed_rpm"],
                         "preset": row["preset"], "probe": args.probe,
                         "snr_db": "" if args.snr is None else args.snr})
            if (k + 1) % 50 == 0 or k + 1 == len(good):
                bar.update(k + 1)
        columns = ["file", "record_id", *LABELS, "class_name", "speed_rpm", "preset", "probe",
                   "snr_db"]
        pd.DataFrame(rows, columns=columns).to_csv(out / "labels.csv", index=False)
    skipped = int((~meta["good"]).sum())
    print(f"wrote {len(good)} CSV files and labels.csv to {final}"
          + (f" ({skipped} flagged records skipped)" if skipped else ""))
    return 0


def cmd_features(args: argparse.Namespace) -> int:
    from ..features.dataset import dataset_features
    from ..simulate.dataset import load_dataset

    if args.snr is not None and not math.isfinite(args.snr):
        raise UsageError(f"--snr={args.snr} must be a finite number of dB")
    out = Path(args.out)
    if out.suffix != ".parquet":
        raise UsageError(f"--out {args.out} must end in .parquet")
    if not out.parent.exists():
        raise UsageError(f"--out {args.out}: directory {out.parent} does not exist")
    ds = load_dataset(args.dir)
    if args.probe is None:
        args.probe = ds.probes[0]          # the disk plane, or a machine's first probe
    bar = ProgressBar(len(ds.good), label="features")
    table = dataset_features(ds, probe=args.probe, snr_db=args.snr, denoise=args.denoise,
                             speed=args.speed, progress=lambda d, n: bar.update(d))
    # how the table was made travels with it (parquet metadata), for `train --features`
    table.attrs[FEATURE_TABLE_ATTR] = {"probe": args.probe, "denoise": args.denoise,
                                       "snr_db": args.snr, "speed": args.speed}
    atomic_write(out, lambda tmp: table.to_parquet(tmp, index=False))
    n_feat = table.shape[1] - len({"record_id", "snr_db", "probe"} & set(table.columns))
    print(f"wrote {out}: {len(table)} records x {n_feat} features "
          f"(probe {args.probe}, speed from {args.speed}"
          + (f", SNR {args.snr:g} dB" if args.snr is not None else "")
          + (f", denoised ({args.denoise})" if args.denoise else "") + ")")
    return 0


def _score_inputs(items: Sequence[str]) -> tuple[list[Path], list[str]]:
    """Files to score and problems with the arguments: each argument a CSV file, or a
    directory whose ``*.csv`` files (any case, not in subdirectories) are all taken, except the
    ``labels.csv`` index that ``export-csv`` writes."""
    paths: list[Path] = []
    problems: list[str] = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(f for f in p.iterdir() if f.is_file()
                           and f.suffix.lower() == ".csv" and f.name != "labels.csv")
            subdirs = sum(1 for f in p.iterdir() if f.is_dir())
            if not found:
                problems.append(f"{item}: directory holds no .csv files"
                                + (f" (its {subdirs} subdirectories are not searched)"
                                   if subdirs else ""))
            paths.extend(found)
        else:
            paths.append(p)                  # a missing file is reported with the others
    return paths, problems


def cmd_score(args: argparse.Namespace) -> int:
    import pandas as pd

    from ..features import kernel_cache
    from ..models.persistence import read_card
    from .score import ONE_PLANE_MODEL_DIR, results_frame
    from .score_batch import resolve_model_paths, score_files
    from .vibration_csv import parse_column_map

    out = Path(args.out) if args.out else None
    if out is not None:
        if out.suffix not in (".csv", ".json"):
            raise UsageError(f"--out {args.out} must end in .csv or .json")
        check_output_file(args.out)
    if args.workers < 1:
        raise UsageError(f"--workers={args.workers} must be >= 1")
    if args.max_windows < 1:
        raise UsageError(f"--max-windows={args.max_windows} must be >= 1")
    if args.evidence < 0:
        raise UsageError(f"--evidence={args.evidence} must be >= 0")
    columns = parse_column_map(args.columns)
    paths, problems = _score_inputs(args.inputs)
    for line in problems:
        print(f"rotorfault score: {line}", file=sys.stderr)
    if not paths:
        return 1
    if kernel_cache.feature_kernels_compiled() is False:   # about half a minute of silence
        print("rotorfault score: compiling the feature kernels, once after an install (about "
              "half a minute; later runs load them)", file=sys.stderr)
    bar = ProgressBar(len(paths), label="score", unit="files") if len(paths) > 1 else None
    results = score_files(args.model, paths, workers=args.workers, scheduler=args.scheduler,
                          progress=(lambda d, n: bar.update(d)) if bar else None,
                          rpm=args.rpm, fs=args.fs, units=args.units, fluid=args.fluid,
                          columns=columns, max_windows=args.max_windows,
                          evidence=args.evidence, probe=args.probe, read=args.read)
    failed = [r for r in results if not r.ok]
    for r in failed:
        print(f"rotorfault score: {r.error}", file=sys.stderr)
    good = [r for r in results if r.ok]
    if good:
        labels = good[0].labels
        table = pd.DataFrame([{
            "file": Path(r.file).name, "speed_rpm": f"{r.speed_rpm:.0f} ({r.speed_source})",
            "faults": r.faults(), **{f"p_{lab}": f"{r.proba[lab]:.2f}" for lab in labels},
            "evidence": r.evidence_text()[:100]} for r in good])
        print(table.to_string(index=False))
        cut = [Path(r.file).name for r in good if r.truncated]
        if cut:
            print(f"note: only the first {args.max_windows} window(s) of {', '.join(cut[:5])}"
                  + (f" and {len(cut) - 5} more" if len(cut) > 5 else "")
                  + " were read and scored (--max-windows)")
        apart = [f"{Path(r.file).name} ({r.read_note.split(': ', 1)[-1]})" for r in good
                 if r.read_note]
        if apart:
            print("note: read window by window, not whole: " + "; ".join(apart[:3])
                  + (f" and {len(apart) - 3} more" if len(apart) > 3 else ""))
        moved = [f"{Path(r.file).name} ({r.fs_hz:.6g} -> {r.features_fs_hz:.6g} Hz)"
                 for r in good if r.features_fs_hz != r.fs_hz]
        if moved:
            print("note: resampled to the model's sample rate: " + ", ".join(moved[:5])
                  + (f" and {len(moved) - 5} more" if len(moved) > 5 else ""))
        companion = str(Path(resolve_model_paths(Path(args.model).resolve())[0])
                        / ONE_PLANE_MODEL_DIR)       # a two-plane model's one-plane model
        one_plane = [Path(r.file).name for r in good if r.model == companion]
        if one_plane:
            print(f"note: {', '.join(one_plane[:5])}"
                  + (f" and {len(one_plane) - 5} more" if len(one_plane) > 5 else "")
                  + " hold one probe plane (no x2, y2): scored by the model's one-plane model "
                  f"({ONE_PLANE_MODEL_DIR}/); the two-plane model reads files with both planes")
        for r in good:
            if r.low_confidence_speed:         # the results may be for the wrong speed
                print(f"note: {Path(r.file).name}: {r.speed_note()}")
            if r.mode == "transient":
                crit = ("no critical in the run" if r.critical_rpm != r.critical_rpm
                        else f"first critical {r.critical_rpm:.0f} rpm")
                print(f"note: {Path(r.file).name} was read as a transient (run-up/coast-down"
                      f", {crit})")
            elif r.mode_note:
                print(f"note: {r.mode_note}")
    if out is not None:
        if out.suffix == ".csv":
            labels = read_card(resolve_model_paths(args.model)[0])["label_names"]
            frame = results_frame(results, labels=labels)
            atomic_write(out, lambda tmp: frame.to_csv(tmp, index=False))
        else:
            text = json.dumps({"model": str(args.model),
                               "results": [r.to_dict() for r in results]}, indent=2)
            atomic_write(out, lambda tmp: tmp.write_text(text))
    print(f"\nscored {len(good)} of {len(results)} file(s)"
          + (f"; {len(failed)} failed (listed above)" if failed else "")
          + (f"; results: {out}" if out is not None else ""))
    return 1 if failed or problems else 0


def cmd_run(args: argparse.Namespace) -> int:
    from .run import resolve_run_config, run_pipeline, summary_table

    set_workers(args.workers)
    cfg = resolve_run_config(args.config, machine=args.machine)
    out = Path(args.out) if args.out else Path("runs") / cfg.name
    what = (f"machine {cfg.generation.machine.name!r}, " if args.machine else "")
    print(f"rotorfault run: {what}config {cfg.source} ({cfg.name}), output {out}",
          file=sys.stderr)

    def log(line: str) -> None:
        print(line, file=sys.stderr)

    with executor(args.scheduler) as client:
        metrics = run_pipeline(cfg, out, executor=client, log=log)
    print(summary_table(metrics))
    t = metrics["timings_s"]
    ran = metrics["steps_run"]
    if metrics.get("machine"):
        print(f"\nmachine {metrics['machine']['name']!r} (description hash "
              f"{metrics['machine']['hash']}), probes {', '.join(metrics['machine']['probes'])}")
    print(f"\n{metrics['n_train']} training and {metrics['n_test']} held-out test records; "
          f"first critical speeds {metrics['first_critical_rpm']['min']:.0f}-"
          f"{metrics['first_critical_rpm']['max']:.0f} rpm; "
          f"{'steps run: ' + ', '.join(ran) if ran else 'all steps cached'}"
          f"; {t['total']:.0f} s")
    context = metrics.get("context_auc")
    if context:
        def worst(aucs: dict) -> str:     # (a label of one class has none: None)
            known = {k: v for k, v in aucs.items() if v is not None}
            if not known:
                return "none (every label of one class)"
            label = max(known, key=known.get)
            return f"{known[label]:.2f} ({label})"
        print(f"context-only AUC of the training labels (goal <= {context['goal']}): "
              f"worst {worst(context['unweighted'])}"
              + (f"; {worst(context['weighted'])} as the feature models weighted them"
                 if context.get("weighted") else ""))
    print(f"model (for rotorfault score): {Path(metrics['run_dir']) / 'model'}")
    if metrics.get("transient"):
        print(f"transient model (run-ups, for rotorfault score): "
              f"{Path(metrics['run_dir']) / 'model_transient'}")
    print(f"metrics: {Path(metrics['run_dir']) / 'metrics.json'}")
    print(f"report: {Path(metrics['report']).resolve()}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="rotorfault", description=(
        "Simulate, featurise and classify coexisting rotor faults from shaft vibration."))
    parser.add_argument("--version", action="version", version=f"rotorfault {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="generate, train and evaluate from one config, with a "
                       "report", description="generate -> features -> train (feature model "
                       "and CNN) -> evaluate -> report.html and metrics.json. Each step is "
                       "cached by the hash of its inputs: a re-run redoes only what changed, "
                       "and an interrupted run resumes.")
    r.add_argument("--config", help="run config TOML, or a built-in name: default (the "
                   "default), study, transient (adds run-up records and a run-up model); "
                   "with --machine: machine (the default)")
    r.add_argument("--machine", metavar="FILE", help="run on this machine description "
                   "(TOML, see `rotorfault machine`) or a built-in machine (two_disk_rig); "
                   "output runs/<machine name>/ by default")
    r.add_argument("--out", help="output directory (default runs/<config name>)")
    r.add_argument("--workers", type=int, help="integration threads (default: all cores)")
    r.add_argument("--scheduler", help="simulate on this Dask scheduler (tcp://host:port)")
    r.set_defaults(func=cmd_run)

    g = sub.add_parser("generate", help="generate a labelled dataset",
                       description="Generate a labelled dataset of the presets (a generation "
                       "config) or of a described machine (--machine: the [generate] table of "
                       "a run config, default the built-in machine run's).")
    g.add_argument("--out", required=True, help="dataset directory (resumes if present)")
    g.add_argument("--config", help="generation config TOML (default: built-in); with "
                   "--machine a run config whose [generate] (or [transient]) table is used")
    g.add_argument("--machine", metavar="FILE",
                   help="a machine description (TOML) or a built-in machine's name")
    g.add_argument("--run-ups", action="store_true",
                   help="with --machine: the config's [transient] run-ups instead")
    g.add_argument("--n", type=int, help="number of records (overrides the config)")
    g.add_argument("--seed", type=int, help="random seed (overrides the config)")
    g.add_argument("--workers", type=int, help="integration threads (default: all cores)")
    g.add_argument("--overwrite", action="store_true",
                   help="replace a dataset made with a different config")
    g.add_argument("--twins", action="store_true",
                   help="also add each good record's one-fault-removed twins as records "
                   "(a training set; README, \"Training twins\")")
    g.add_argument("--scheduler", help="simulate the shards on this Dask scheduler "
                   "(tcp://host:port); the dataset is written here, identical to a local run")
    g.set_defaults(func=cmd_generate)

    add_simulate_parser(sub)

    p = sub.add_parser("presets", help="list rotor presets")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_presets)

    e = sub.add_parser("export-csv", help="export every good record of a dataset as CSV")
    e.add_argument("dir", help="dataset directory")
    e.add_argument("--out", required=True, help="output directory")
    e.add_argument("--snr", type=float, help="add white noise at this SNR (dB)")
    lazy_choices(e.add_argument("--probe", default="disk", help="the probe plane (x, y); "
                                "disk+journal: both planes, the journal's as x2, y2"),
                 export_probe_choices)
    e.add_argument("--keyphasor", action="store_true", help="add a keyphasor column")
    e.add_argument("--overwrite", action="store_true", help="replace a non-empty --out")
    e.set_defaults(func=cmd_export_csv)

    f = sub.add_parser("features", help="feature table of a dataset (Parquet)")
    f.add_argument("dir", help="dataset directory")
    f.add_argument("--out", required=True, help="output .parquet file")
    f.add_argument("--snr", type=float, help="add white noise at this SNR (dB) first")
    lazy_choices(f.add_argument("--denoise", help="wavelet-denoise the signals first with "
                                "this threshold rule"), denoise_choices)
    f.add_argument("--probe", help="probe plane: disk (default) or journal; for a machine "
                   "dataset one of its probes (default: the first)")
    f.add_argument("--speed", choices=("keyphasor", "estimate"), default="keyphasor",
                   help="speed from the keyphasor (default) or estimated from the signals")
    f.set_defaults(func=cmd_features)

    add_model_parsers(sub)

    c = sub.add_parser("score", help="score vibration CSV files with a trained model",
                       description="Fault probabilities, decisions, speed and evidence for "
                       "measured vibration CSV files (header row; columns t,x,y and optional "
                       "x2,y2, a second probe plane, and keyphasor). Bad files are reported "
                       "one line each; the others are scored; the exit code is 1 when any "
                       "failed.")
    c.add_argument("model", help="model directory (rotorfault train --model feature), or a "
                   "run directory (runs/NAME): its model, and its model_transient for the "
                   "files whose speed changes (run-ups, coast-downs)")
    c.add_argument("inputs", nargs="+", metavar="FILE_OR_DIR",
                   help="CSV files, or directories of them")
    c.add_argument("--rpm", type=float, help="shaft speed (default: keyphasor column, else "
                   "estimated from the signals)")
    c.add_argument("--fs", type=float, help="sample rate, Hz (default: from the t column)")
    c.add_argument("--units", choices=("m", "mm", "um"), default="m",
                   help="displacement unit of x and y (default m)")
    c.add_argument("--fluid", type=int, choices=(0, 1), default=0,
                   help="1 if the rotor runs immersed in a liquid (default 0: dry)")
    c.add_argument("--probe", metavar="NAME", help="for a machine model: which of the "
                   "machine's probes the files come from (default: the first probe of its "
                   "description, or of the two planes a two-plane model reads)")
    c.add_argument("--columns", help="column mapping, e.g. t=time,x=probe_x,y=probe_y "
                   "(x2=,y2=: the second plane of a two-plane model)")
    c.add_argument("--out", help="write results to this .csv or .json file")
    c.add_argument("--max-windows", type=int, default=8,
                   help="score at most this many record-length windows per file (default 8)")
    c.add_argument("--read", choices=("whole", "windows"), default="whole",
                   help="a steady file longer than one record: 'whole' joins its windows into "
                   "one record when they are one steady motion, so every line is fitted over "
                   "all of them (default); 'windows' scores each window and averages")
    c.add_argument("--evidence", type=int, default=3,
                   help="features of evidence shown per fault found (default 3; 0: none)")
    c.add_argument("--workers", type=int, default=1, help="local worker processes")
    c.add_argument("--scheduler", help="score on this Dask scheduler (tcp://host:port)")
    c.set_defaults(func=cmd_score)
    add_machine_parser(sub)
    add_plot_parser(sub)
    add_campbell_parser(sub)
    add_bifurcation_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``rotorfault`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:  # UsageError, ConfigError, DatasetError, ModelFileError, ...
        print(f"rotorfault {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head` and closed early
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:
        print(f"rotorfault {args.command}: error: {exc.strerror or exc}: "
              f"{exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"rotorfault {args.command}: interrupted (re-run to resume)", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
