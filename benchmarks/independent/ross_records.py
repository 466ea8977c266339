"""Labelled records of a described machine made by ROSS, an independent finite-element code.

Issue 10 scores machine models on records of "an independent simulator of a machine described
in this format".  ROSS (ross-rotordynamics, a 6-DOF-per-node Timoshenko code with its own
crack laws, Mayes and Gasch, and its own rub) is one: this script builds the machine of a
description in ROSS and writes steady records of it as rotorfault's CSV (t, x, y at the first
probe, metres) with a JSON of labels beside each.  `bench_independent_records.py` then scores
them with a machine model.

ROSS is not a dependency of rotorfault (its pins clash with the project's: it needs
``pandas<2.3`` and ``plotly<6``), so run this in a venv of its own:

    python3 -m venv /tmp/rossenv
    /tmp/rossenv/bin/pip install ross-rotordynamics "pandas<2.3" "plotly<6"
    /tmp/rossenv/bin/python benchmarks/independent/ross_records.py \\
        rotorfault/simulate/machines/two_disk_rig.toml --out /tmp/ross_recs --n 80

It reads the description with ``tomllib`` (no rotorfault import): shaft sections, disks
(mass and inertias), linear bearings with an optional pedestal, the first probe, the
operating speeds, balance grade, gravity and the unbalance, crack and rub tables.  Records
cycle through four groups: unbalance only, crack, rub, crack and rub; the unbalance is
healthy or faulty by ISO 21940-11 (0.1-0.8 or 1.25-6 times U_per, log-uniform, split between
the unbalance planes with random phases), a crack is Mayes or Gasch, a rub's stator sits on the
bearing centre line and cuts ``orbit_cut`` of the weight-loaded rub-free 1X orbit's radial
swing (machine.md).  Weight and unbalance are raised over 1.5 s (a step load rings the first
modes for seconds), then 2 s settle before the 1 s window; ``--weightless`` leaves the weight
out.  Each JSON holds the record's parameters too, so that `rotorfault_records.py` can simulate
the same scenarios with rotorfault.  Looseness and fluid are not
generated (ROSS has neither in this form).  Integration: ROSS's Newmark scheme on a
16-mode pseudo-modal model at 10,240 Hz, decimated by 2.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import tomllib
import warnings
from pathlib import Path

import numpy as np

FS_SIM, FS_OUT = 10_240.0, 5_120.0
RAMP_S, SETTLE_S, WINDOW_S = 1.5, 3.5, 1.0
GROUPS = ("unbalance", "crack", "rub", "crack+rub")


def build_rotor(desc: dict, max_element_m: float = 0.05):
    """The ROSS rotor of a description; returns (rotor, node of each disk by name, the node
    of each probe in the description's order, node positions)."""
    import ross as rs

    mat = desc["material"]
    shear = mat.get("shear_modulus")
    steel = rs.Material(name="described", rho=mat["density"], E=mat["youngs_modulus"],
                        **({"G_s": shear} if shear else {"Poisson": mat["poisson"]}))
    # nodes: section ends and every disk, bearing and probe position, elements <= max_element_m
    marks = {0.0}
    x = 0.0
    for sec in desc["shaft"]:
        x += sec["length"]
        marks.add(round(x, 9))
    for key in ("disk", "bearing", "probe"):
        marks.update(round(float(d["position"]), 9) for d in desc.get(key, []))
    marks = sorted(marks)
    nodes = [marks[0]]
    for a, b in zip(marks[:-1], marks[1:]):
        k = max(1, math.ceil((b - a) / max_element_m - 1e-9))
        nodes += list(np.linspace(a, b, k + 1)[1:])
    nodes = np.array(nodes)

    def section_at(pos):
        start = 0.0
        for sec in desc["shaft"]:
            if pos <= start + sec["length"] + 1e-12:
                return sec
            start += sec["length"]
        return desc["shaft"][-1]

    shaft = []
    for a, b in zip(nodes[:-1], nodes[1:]):
        sec = section_at(0.5 * (a + b))
        shaft.append(rs.ShaftElement(L=float(b - a), idl=float(sec.get("inner_diameter", 0.0)),
                                     odl=float(sec["outer_diameter"]), material=steel,
                                     shear_effects=True, rotary_inertia=True, gyroscopic=True))

    def node_of(pos):
        return int(np.argmin(abs(nodes - float(pos))))

    disks, disk_nodes = [], {}
    for d in desc["disk"]:
        n = node_of(d["position"])
        disk_nodes[d["name"]] = n
        disks.append(rs.DiskElement(n=n, m=d["mass"], Ip=d["polar_inertia"],
                                    Id=d["diametral_inertia"]))
    bearings, masses = [], []
    extra = len(nodes)                      # pedestal nodes after the shaft's
    for b in desc["bearing"]:
        if b.get("type", "linear") != "linear":
            raise SystemExit(f"bearing {b['name']!r}: only linear bearings are built in ROSS")
        kxx = b["kxx"]
        coef = dict(kxx=kxx, kyy=b.get("kyy", kxx), kxy=b.get("kxy", 0.0), kyx=b.get("kyx", 0.0),
                    cxx=b.get("cxx", 0.0), cyy=b.get("cyy", b.get("cxx", 0.0)),
                    cxy=b.get("cxy", 0.0), cyx=b.get("cyx", 0.0))
        ped = b.get("pedestal")
        if ped:
            masses.append(rs.PointMass(n=extra, m=ped["mass"]))
            bearings.append(rs.BearingElement(n=node_of(b["position"]), n_link=extra, **coef))
            bearings.append(rs.BearingElement(n=extra, kxx=ped["kx"], kyy=ped.get("ky", ped["kx"]),
                                              cxx=ped.get("cx", 0.0),
                                              cyy=ped.get("cy", ped.get("cx", 0.0))))
            extra += 1
        else:
            bearings.append(rs.BearingElement(n=node_of(b["position"]), **coef))
    rotor = rs.Rotor(shaft, disks, bearings, point_mass_elements=masses)
    return rotor, disk_nodes, [node_of(p["position"]) for p in desc["probe"]], nodes


def _ramp(t: np.ndarray) -> np.ndarray:
    """0 -> 1 over RAMP_S (raised cosine), then 1: how loads are applied."""
    return np.where(t < RAMP_S, 0.5 * (1 - np.cos(np.pi * t / RAMP_S)), 1.0)


def _loguniform(rng, lo, hi):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def _span(rng, value, log=False):
    if isinstance(value, list):
        return _loguniform(rng, *value) if log else float(rng.uniform(*value))
    return float(value)


def simulate_record(desc, rotor, disk_nodes, probes, nodes, rid: int, seed: int,
                    weightless: bool = False, without: str | None = None) -> tuple:
    """One record: (signals (2 per probe node of ``probes``, n) or None, labels and
    parameters); ``weightless``: no gravity whatever the description says; ``without``
    ("crack" or "rub"): the record's twin, every draw the same and that fault left out."""
    from ross.faults import Crack, Rubbing

    if without not in (None, "crack", "rub"):
        raise ValueError(f"without={without!r}: a twin leaves out 'crack' or 'rub' (or None)")
    rng = np.random.default_rng([seed, rid])
    group = GROUPS[rid % len(GROUPS)]
    crack, rub = "crack" in group, "rub" in group
    op = desc["operation"]
    unb = int(rng.integers(2))
    ratio = _loguniform(rng, 1.25, 6.0) if unb else _loguniform(rng, 0.1, 0.8)
    rpm = float(rng.uniform(*op["speed_rpm"]))
    w = rpm * math.pi / 30
    u_per = op.get("balance_grade", 6.3) * 1e-3 * rotor.m / (op["max_service_rpm"] * math.pi / 30)
    planes = desc.get("faults", {}).get("unbalance", {}).get("planes", list(disk_nodes))
    share = rng.dirichlet(np.ones(len(planes)))
    mags = [float(ratio * u_per * s) for s in share]
    phases = [float(p) for p in rng.uniform(0, 2 * math.pi, len(planes))]
    unb_nodes = [disk_nodes[p] for p in planes]
    gravity = bool(op.get("gravity", True)) and not weightless
    info = dict(record=rid, group=group, unbalance=unb, crack=int(crack), rub=int(rub),
                looseness=0, rpm=rpm, unbalance_ratio=ratio, gravity=gravity,
                unbalance_planes=list(planes), unbalance_kg_m=mags, unbalance_phase_rad=phases)
    t = np.arange(0.0, SETTLE_S + WINDOW_S, 1.0 / FS_SIM)
    force, angle, _, _ = rotor.unbalance_force_over_time(unb_nodes, mags, phases, w, t,
                                                         return_all=True)
    if gravity:
        force = force + rotor.gravitational_force()[:, None]
    force = force * _ramp(t)[None, :]
    ndof, per = rotor.ndof, rotor.number_dof
    laws = []
    if crack:
        tab = desc["faults"]["crack"]
        pos, depth = _span(rng, tab["position"]), _span(rng, tab["depth"])
        element = int(np.clip(np.searchsorted(nodes, pos) - 1, 0, len(nodes) - 2))
        law = ("Mayes", "Gasch")[int(rng.integers(2))]
        c = Crack(rotor, element, depth, law)
        c.forces = np.zeros((ndof, t.size))
        if without != "crack":
            laws.append(lambda step, **s: c._get_force_in_time(step, s.get("disp_resp"),
                                                            angle[step]))
        info.update(crack_position_m=pos, crack_element=element, crack_depth=depth, crack_law=law)
    if rub:
        tab = desc["faults"]["rub"]
        at = tab["at"]
        n_rub = disk_nodes[at] if isinstance(at, str) else int(np.argmin(abs(nodes - at)))
        with contextlib.redirect_stdout(io.StringIO()):
            resp = rotor.run_unbalance_response(unb_nodes, mags, phases, frequency=[w])
            sag = 0.0
            if gravity:     # the static sag at the rub node: a weight-only run's last value
                st = rotor.run_time_response(
                    speed=w, F=(rotor.gravitational_force()[:, None] * _ramp(t)[None, :]).T,
                    t=t, method="newmark", model_reduction={"num_modes": 16})
                sag = float(st.yout[-1, per * n_rub + 1])
        zx, zy = resp.forced_resp[per * n_rub, 0], resp.forced_resp[per * n_rub + 1, 0]
        ph = np.linspace(0, 2 * np.pi, 721)
        radius = np.hypot((zx * np.exp(1j * ph)).real, sag + (zy * np.exp(1j * ph)).real)
        if "clearance" in tab:                       # an absolute clearance (m)
            cut, clearance = float("nan"), _span(rng, tab["clearance"])
        else:
            cut = _span(rng, tab.get("orbit_cut", [0.1, 0.6]))
            clearance = float(radius.max() - cut * (radius.max() - radius.min()))
        kc, mu = _span(rng, tab["stiffness"], log=True), _span(rng, tab["friction"])
        elem = min(n_rub, len(nodes) - 2)       # ROSS rubs at an element's first node
        rb = Rubbing(rotor, elem, clearance, kc, 0.0, mu)
        rb.forces = np.zeros((ndof, t.size))
        if without != "rub":
            laws.append(lambda step, **s: rb._get_force_over_time(step, s.get("disp_resp"),
                                                                   s.get("velc_resp"), w))
        info.update(rub_node=n_rub, rub_clearance_m=clearance, rub_orbit_cut=cut,
                    rub_stiffness=kc, rub_friction=mu)
    if without is not None:
        info.update({without: 0, "twin_without": without})
    kw = {"add_to_RHS": (lambda step, **s: sum(f(step, **s) for f in laws))} if laws else {}
    with contextlib.redirect_stdout(io.StringIO()):
        res = rotor.run_time_response(speed=w, F=force.T, t=t, method="newmark",
                                      model_reduction={"num_modes": 16}, **kw)
    keep = slice(int(round(SETTLE_S * FS_SIM)), None, int(FS_SIM / FS_OUT))
    xy = np.stack([res.yout[keep, per * p + d] for p in probes for d in (0, 1)])
    if not np.all(np.isfinite(xy)):
        return None, info
    if rub and without != "rub":
        r = np.hypot(res.yout[keep, per * info["rub_node"]],
                     res.yout[keep, per * info["rub_node"] + 1])
        info["contact_fraction"] = float(np.mean(r > info["rub_clearance_m"]))
    return xy, info


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("machine", help="machine description (TOML, machine.md)")
    p.add_argument("--out", required=True, help="directory of rec_NNNN.csv and .json")
    p.add_argument("--n", type=int, default=80, help="records (default 80, 20 per group)")
    p.add_argument("--start", type=int, default=0, help="first record id (default 0)")
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument("--two-probes", action="store_true",
                   help="write the first two probes of the description (t,x,y,x2,y2), as a "
                        "two-plane model reads them; default the first probe (t,x,y)")
    p.add_argument("--weightless", action="store_true",
                   help="leave the weight out (as ROSS's own run_rubbing does): a stator on the "
                        "bearing centre line then sits around the orbit, not below it")
    p.add_argument("--without", choices=("crack", "rub"),
                   help="write each record's twin: the same draws with this fault left out "
                        "(its label 0, `twin_without` in the JSON), for d' against the record")
    p.add_argument("--group", choices=GROUPS,
                   help="write only the records of this group (ids keep their place)")
    args = p.parse_args(argv)
    warnings.filterwarnings("ignore")
    desc = tomllib.loads(Path(args.machine).read_text())
    rotor, disk_nodes, probe_nodes, nodes = build_rotor(desc)
    if args.two_probes and len(probe_nodes) < 2:
        raise SystemExit(f"{args.machine}: --two-probes needs a description with two probes")
    probes = probe_nodes[:2] if args.two_probes else probe_nodes[:1]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for rid in range(args.start, args.start + args.n):
        stem = out / f"rec_{rid:04d}"
        if args.group is not None and GROUPS[rid % len(GROUPS)] != args.group:
            continue
        if stem.with_suffix(".json").exists():
            continue                                    # resumable
        try:
            xy, info = simulate_record(desc, rotor, disk_nodes, probes, nodes, rid, args.seed,
                                       args.weightless, args.without)
        except Warning as exc:          # ROSS's Newmark iteration did not converge
            xy, info = None, {"record": rid, "group": GROUPS[rid % len(GROUPS)],
                              "error": str(exc)}
        info["ok"] = xy is not None
        if xy is not None:
            t = np.arange(xy.shape[1]) / FS_OUT
            tmp = stem.with_suffix(".csv.tmp")
            np.savetxt(tmp, np.column_stack([t, xy.T]), delimiter=",",
                       header="t,x,y" + (",x2,y2" if len(probes) == 2 else ""),
                       comments="", fmt="%.9e")
            tmp.replace(stem.with_suffix(".csv"))
        stem.with_suffix(".json").write_text(json.dumps(info))
        print(rid, info["group"], "ok" if info["ok"] else "diverged", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
