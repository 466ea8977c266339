"""The scenarios of another code's labelled records, simulated by rotorfault: the control of
`bench_independent_records.py`.

Reads the JSON of every record ``ross_records.py`` wrote (speed, unbalance per plane and
phase, crack depth, position and law, stator clearance, contact stiffness and friction) and
simulates the same scenario with rotorfault's machine model of the description, at the
nominal machine (no uncertainty factors), writing the same CSV + JSON layout.  Scored by the
same model, the two directories separate what the other code's physics changes from what the
scenarios themselves make hard.  ROSS's Mayes crack is read as the cosine law and Gasch as the
switching law, weight-dominated; a rub whose rotor never touches here, or a record flagged
here, is written with its label cleared or not at all (``ok: false``).

    python benchmarks/independent/rotorfault_records.py \\
        rotorfault/simulate/machines/two_disk_rig.toml /tmp/ross_recs --out /tmp/ours_recs
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from rotorfault.pipelines.csv_io import write_record_csv
from rotorfault.simulate.machine_file import load_machine
from rotorfault.simulate.machine_records import simulate_machine_records
from rotorfault.simulate.machine_reduction import MachineRecord

LAWS = {"Mayes": "cosine", "Gasch": "switching"}
FS_HZ, DURATION_S = 5_120.0, 1.0


def scenario(machine, info: dict) -> MachineRecord:
    """The rotorfault record of one JSON."""
    names = [d.name for d in machine.disks]
    unbalance, phase = [0.0] * len(names), [0.0] * len(names)
    for plane, u, p in zip(info["unbalance_planes"], info["unbalance_kg_m"],
                           info["unbalance_phase_rad"]):
        unbalance[names.index(plane)], phase[names.index(plane)] = float(u), float(p)
    kw = dict(omega=float(info["rpm"]) * math.pi / 30, unbalance=tuple(unbalance),
              unbalance_phase=tuple(phase))
    if info["crack"]:
        kw.update(crack_depth=float(info["crack_depth"]),
                  crack_position=float(info["crack_position_m"]),
                  crack_model=LAWS[info["crack_law"]], crack_reference="weight")
    if info["rub"]:
        kw.update(rub_clearance=float(info["rub_clearance_m"]),
                  rub_stiffness=float(info["rub_stiffness"]),
                  rub_friction=float(info["rub_friction"]))
    return MachineRecord(**kw)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("machine", help="the description the records were made from")
    p.add_argument("records", help="directory of the other code's NAME.json")
    p.add_argument("--out", required=True, help="directory for rotorfault's NAME.csv / .json")
    args = p.parse_args(argv)
    machine = load_machine(args.machine)
    infos = [json.loads(f.read_text()) for f in sorted(Path(args.records).glob("*.json"))]
    infos = [i for i in infos if i.get("ok", True) and "unbalance_kg_m" in i]
    if not infos:
        raise SystemExit(f"{args.records}: no record JSON with its parameters "
                         "(unbalance_kg_m, ...)")
    res = simulate_machine_records(machine, [scenario(machine, i) for i in infos], fs=FS_HZ,
                                   duration_s=DURATION_S)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    flagged = 0
    for info, sig, fact in zip(infos, np.asarray(res.signals), res.facts):
        stem = out / f"rec_{info['record']:04d}"
        xy = sig[:2]
        truth = dict(info, ok=bool(np.all(np.isfinite(xy))),
                     contact_fraction=float(fact.get("contact_fraction", float("nan"))))
        if info["rub"] and not truth["contact_fraction"] > 0:
            truth.update(rub=0, rub_inactive=True)       # not a rub in this code
        if truth["ok"]:
            write_record_csv(stem.with_suffix(".csv"), np.arange(xy.shape[1]) / FS_HZ, *xy)
        stem.with_suffix(".json").write_text(json.dumps(truth))
        flagged += not truth["ok"]
    print(f"{len(infos)} scenarios -> {out} ({flagged} flagged here)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
