"""Benchmark of a machine model on machines that differ from its description (issue 10).

A user describes the geometry and masses well and the supports and damping only roughly, so
a machine model must hold up when the real machine is not its description.  This script
trains the model of ``rotorfault run --machine FILE`` (built-in machine run config, cached
under ``--work``), then scores it on test sets of "true" machines: the description with one
thing changed that the description got wrong (pedestal and bearing stiffness, damping, the
crack's breathing law, a finer mesh, the shaft diameter).  Every true machine is one fixed
machine: its test set draws no uncertainty factors (all 1), only faults, unbalance, speeds and
the other record parameters, with the same test seed as the run.

For each true machine it prints the first critical speed (and its shift against the
description), per-label accuracy at 10 dB, 20 dB and clean, exact match, and the false-alarm
rate of each fault over the three; the first row is the described machine itself.

    python benchmarks/bench_machine_robustness.py                     # lab rig, 256 per set
    python benchmarks/bench_machine_robustness.py --quick             # 64 records per set
    python benchmarks/bench_machine_robustness.py --machine FILE --work /tmp/robust
    python benchmarks/bench_machine_robustness.py --machine two_disk_rig --quick
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from rotorfault.models.training import evaluate_model
from rotorfault.pipelines.run import resolve_run_config, run_pipeline
from rotorfault.simulate.dataset import generate_dataset, load_dataset
from rotorfault.simulate.fe_rotor import mesh_nodes
from rotorfault.simulate.machine_file import parse_machine
from rotorfault.simulate.machine_sampling import first_critical_rpm

ROOT = Path(__file__).resolve().parents[1]
SNRS = (10.0, 20.0, None)          # None: clean, where another breathing law shows
KEYS = ("10", "20", "clean")        # the report's keys of SNRS


def scale_keys(text: str, keys: tuple[str, ...], factor: float) -> str:
    """The description with every ``key = number`` line of ``keys`` multiplied by ``factor``
    (bearing and pedestal coefficients, the shaft's Rayleigh beta, diameters)."""
    pattern = re.compile(r"^(\s*(" + "|".join(map(re.escape, keys)) +
                         r")\s*=\s*)([-+0-9.eE]+)", re.MULTILINE)
    if not any(float(m.group(3)) != 0.0 for m in pattern.finditer(text)):
        raise ValueError(f"the description has none of {keys}, or only zeros")
    return pattern.sub(lambda m: f"{m.group(1)}{float(m.group(3)) * factor:.6g}", text)


def refine_mesh(text: str, factor: int = 2) -> str:
    """The description with ``factor`` times as many elements in every shaft section (a
    section without ``elements`` gets ``factor`` times the mesh's default count)."""
    machine = parse_machine(text)
    nodes = mesh_nodes(machine)
    mids = 0.5 * (nodes[1:] + nodes[:-1])
    start = 0.0
    counts = []
    for section in machine.shaft:
        counts.append(int(np.sum((mids > start) & (mids < section.end))))
        start = section.end
    parts = text.split("[[shaft]]")
    for k in range(1, len(parts)):
        body = re.sub(r"^\s*elements\s*=.*$\n?", "", parts[k], flags=re.MULTILINE)
        parts[k] = f"\nelements = {int(counts[k - 1]) * factor}" + body
    return "[[shaft]]".join(parts)


def variants(text: str) -> dict[str, str]:
    """True machines: the description, then one mis-described property each (a property the
    description does not have or sets to zero, e.g. no shaft damping, is left out)."""
    support = ("kx", "ky")                       # pedestal stiffness
    bearing = ("kxx", "kyy", "kxy", "kyx")
    damping = ("cx", "cy", "cxx", "cyy", "cxy", "cyx")
    out = {"as described": text}
    for name, keys, factor in (("pedestals x0.7", support, 0.7),
                               ("pedestals x1.4", support, 1.4),
                               ("bearings x0.5", bearing, 0.5),
                               ("bearings x2", bearing, 2.0),
                               ("support damping x0.4", damping, 0.4),
                               ("support damping x2.5", damping, 2.5),
                               ("shaft damping x0.3", ("beta",), 0.3),
                               ("shaft diameter +3%", ("outer_diameter",), 1.03)):
        try:
            changed = scale_keys(text, keys, factor)
        except ValueError:
            continue
        out[name] = changed
    out["mesh x2"] = refine_mesh(text)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--machine", default=str(ROOT / "examples" / "lab_rig.toml"),
                    help="a machine description or a built-in machine's name")
    ap.add_argument("--work", default="/tmp/bench_machine_robustness")
    ap.add_argument("--test-n", type=int, default=256)
    ap.add_argument("--quick", action="store_true", help="64 test records per machine")
    args = ap.parse_args(argv)
    work = Path(args.work)
    n_test = 64 if args.quick else args.test_n
    t0 = time.perf_counter()
    cfg = resolve_run_config(None, machine=args.machine)
    text = cfg.generation.machine.source_text
    run_dir = work / "run"
    run_pipeline(cfg, run_dir, progress=False, log=lambda s: None)
    model = run_dir / "model"
    print(f"machine model of {cfg.generation.machine.name!r}: {run_dir} "
          f"({time.perf_counter() - t0:.0f} s, cached runs are reused)", flush=True)

    nominal_rpm = first_critical_rpm(cfg.generation.machine)
    truths = variants(text)
    rows = []
    for crack_model in ("cosine", "switching"):      # the crack's breathing law of the truth
        for name, truth_text in truths.items():
            if crack_model != "cosine" and name != "as described":
                continue
            label = name if crack_model == "cosine" else f"crack breathes {crack_model}"
            truth = parse_machine(truth_text, source=label)
            gen = replace(cfg.test, machine=truth, n_records=n_test, name=f"truth-{label}",
                          bearing_stiffness=(1.0, 1.0), bearing_damping=(1.0, 1.0),
                          shaft_damping=(1.0, 1.0), disk_mass=(1.0, 1.0),
                          crack_model=crack_model)
            slug = re.sub(r"[^A-Za-z0-9]+", "-", label).strip("-")
            t = time.perf_counter()
            ds = generate_dataset(work / "truths" / f"{slug}-{n_test}", gen)
            t_gen = time.perf_counter() - t
            ds = load_dataset(ds.path)
            rep = evaluate_model(model, ds, snrs=list(SNRS))
            crit = first_critical_rpm(truth)
            row = {"truth": label, "n": len(ds.good), "critical_rpm": crit,
                   "shift_pct": 100 * (crit / nominal_rpm - 1), "gen_s": t_gen}
            acc = rep["label_accuracy_by_snr_db"]
            for key in KEYS:
                for lab in acc.columns:
                    row[f"{lab}@{key}"] = float(acc.loc[key, lab])
                row[f"exact@{key}"] = float(rep["by_snr_db"].loc[key, "exact_match"])
            per_label = rep["per_label"].set_index("label")
            for lab in per_label.index:             # over every SNR
                row[f"{lab}_fa"] = float(per_label.loc[lab, "false_alarm_rate"])
            rows.append(row)
            print(_line(row, list(acc.columns)), flush=True)
    print()
    print(_markdown(rows, list(acc.columns)))
    return 0


def _cell(row: dict, name: str, sep: str = " / ") -> str:
    return sep.join(f"{row[f'{name}@{key}']:.2f}" for key in KEYS)


def _line(row: dict, labels: list[str]) -> str:
    accs = " ".join(f"{lab[:5]} {_cell(row, lab, '/')}" for lab in labels)
    return (f"{row['truth']:<24} crit {row['critical_rpm']:7.0f} rpm ({row['shift_pct']:+5.1f} %)"
            f"  acc@{'/'.join(KEYS)}: {accs}  exact {_cell(row, 'exact', '/')}"
            f"  ({row['n']} records, {row['gen_s']:.0f} s)")


def _markdown(rows: list[dict], labels: list[str]) -> str:
    at = " @" + "/".join(KEYS)
    head = ["true machine", "1st critical (rpm)"] + [f"{lab}{at}" for lab in labels] + [
        f"exact{at}"] + [f"{lab} false alarms" for lab in labels if lab != "unbalance"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [r["truth"], f"{r['critical_rpm']:.0f} ({r['shift_pct']:+.1f} %)"]
        cells += [_cell(r, lab) for lab in labels]
        cells += [_cell(r, "exact")]
        cells += [f"{r.get(f'{lab}_fa', np.nan):.2f}" for lab in labels if lab != "unbalance"]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


if __name__ == "__main__":
    sys.exit(main())
