"""``rotorfault bifurcation --preset P --speeds-rpm FROM:TO:STEP [fault options]``: the steady
motion of a preset over a grid of speeds (P1, P2, P4, ..., QP, chaos) and its Poincare
samples, as JSON and as a bifurcation diagram.

Kept out of ``cli.py`` so that the command line's start-up imports only argparse.  The fault
options mirror ``rotorfault simulate``'s (same flags, same units); :func:`add_fault_arguments`
and :func:`fault_record_options` are the small shared helper for them.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from .campbell_command import check_output, parse_speed_range, write_json

#: Severity flags and the fault flag each one needs (as for ``simulate``).
_NEEDS = {
    "crack_angle_deg": "crack_depth", "crack_model": "crack_depth",
    "rub_stiffness": "rub_clearance_um", "rub_friction": "rub_clearance_um",
    "looseness_kappa": "looseness_gap_um", "fluid_swirl": "fluid", "fluid_density": "fluid",
    "fluid_viscosity_cst": "fluid",
}


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def add_fault_arguments(p: argparse.ArgumentParser, *, unbalance_default: str) -> None:
    """Add the fault options of ``rotorfault simulate`` to ``p`` (``unbalance_default`` says
    in the help what happens without ``--unbalance-um``)."""
    p.add_argument("--unbalance-um", type=float,
                   help=f"unbalance eccentricity (um); without it: {unbalance_default}")
    p.add_argument("--unbalance-phase-deg", type=float)
    p.add_argument("--crack-depth", type=float, help="breathing crack, depth ratio a/R")
    p.add_argument("--crack-angle-deg", type=float, help="crack angle from the unbalance")
    p.add_argument("--crack-model", choices=("cosine", "switching"))
    p.add_argument("--rub-clearance-um", type=float,
                   help="rub: radial clearance to a stator concentric with the bearings (um)")
    p.add_argument("--rub-stiffness", type=float, help="stator contact stiffness (N/m)")
    p.add_argument("--rub-friction", type=float, help="rub friction coefficient")
    p.add_argument("--looseness-gap-um", type=float, help="pedestal looseness gap (um)")
    p.add_argument("--looseness-kappa", type=float, help="stiffness ratio while lifted")
    p.add_argument("--fluid", help="immerse the disk in this liquid (water, oil, glycerol)")
    p.add_argument("--fluid-swirl", type=float, help="fluid swirl ratio (default 0.45)")
    p.add_argument("--fluid-density", type=float, help="override liquid density (kg/m^3)")
    p.add_argument("--fluid-viscosity-cst", type=float, help="override viscosity (cSt)")
    p.add_argument("--bearing", choices=("oil_film", "linear"))


def fault_record_options(args: argparse.Namespace) -> dict[str, Any]:
    """``make_record`` keyword arguments (SI) of the fault options in ``args``; without
    ``--unbalance-um`` the preset's unbalance stays.

    Raises
    ------
    ValueError
        A severity flag without its fault flag, or a non-finite number.
    """
    for name, needed in _NEEDS.items():
        if getattr(args, name) is not None and getattr(args, needed) is None:
            raise ValueError(f"{_flag(name)} needs {_flag(needed)}")
    for name in ("unbalance_um", "unbalance_phase_deg", "crack_depth", "crack_angle_deg",
                 "rub_clearance_um", "rub_stiffness", "rub_friction", "looseness_gap_um",
                 "looseness_kappa", "fluid_swirl", "fluid_density", "fluid_viscosity_cst"):
        value = getattr(args, name)
        if value is not None and not math.isfinite(value):
            raise ValueError(f"{_flag(name)}={value} must be a finite number")
    opts: dict[str, Any] = {}
    if args.unbalance_um is not None:
        opts["unbalance_e"] = args.unbalance_um * 1e-6
    if args.unbalance_phase_deg is not None:
        opts["unbalance_phase"] = math.radians(args.unbalance_phase_deg)
    if args.crack_depth is not None:
        opts.update(crack=True, crack_depth=args.crack_depth)
    if args.crack_angle_deg is not None:
        opts["crack_beta"] = math.radians(args.crack_angle_deg)
    if args.crack_model is not None:
        opts["crack_model"] = args.crack_model
    if args.rub_clearance_um is not None:
        opts.update(rub=True, rub_clearance=args.rub_clearance_um * 1e-6)
    for flag, key in (("rub_stiffness", "rub_stiffness"), ("rub_friction", "rub_friction"),
                      ("looseness_kappa", "loose_kappa"), ("fluid_swirl", "fluid_swirl"),
                      ("fluid_density", "fluid_density")):
        if getattr(args, flag) is not None:
            opts[key] = getattr(args, flag)
    if args.looseness_gap_um is not None:
        opts.update(looseness=True, loose_gap=args.looseness_gap_um * 1e-6)
    if args.fluid is not None:
        opts["fluid"] = args.fluid
    if args.fluid_viscosity_cst is not None:
        opts["fluid_viscosity"] = args.fluid_viscosity_cst * 1e-6
    if args.bearing is not None:
        opts["bearing_type"] = args.bearing
    return opts


def add_bifurcation_parser(sub: argparse._SubParsersAction) -> None:
    """Register the ``bifurcation`` sub-command on the CLI's sub-parsers."""
    b = sub.add_parser(
        "bifurcation", help="bifurcation diagram: steady motion (P1, P2, ..., QP, chaos) over "
        "speed", description="Simulate the preset at each speed of the grid (batched, from "
        "rest), discard the transient, sample the disk once per revolution (Poincare section) "
        "and name the motion: P1, P2, P4, ... (period in revolutions), QP (quasi-periodic, "
        "e.g. oil whip) or chaos; flagged records (bearing contact, dry whip, divergence) are "
        "'flagged'. Fault options as for `rotorfault simulate`.")
    b.add_argument("--preset", required=True, help="rotor preset (see `rotorfault presets`)")
    b.add_argument("--speeds-rpm", required=True, metavar="FROM:TO:STEP",
                   help="speed grid in rpm")
    add_fault_arguments(b, unbalance_default="the preset's unbalance (seed001: 50 um, as in "
                        "seed 001)")
    # defaults: the API's (REVOLUTIONS, SETTLE_REVOLUTIONS of simulate.bifurcation, not
    # imported here: building the parser imports no NumPy)
    b.add_argument("--revolutions", type=int,
                   help="revolutions kept per speed for the Poincare section (default 96)")
    b.add_argument("--settle-revolutions", type=int,
                   help="least revolutions discarded first (default 300, as seed 001)")
    b.add_argument("--json", nargs="?", const="-", metavar="OUT",
                   help="write speeds, motions and Poincare samples as JSON: to stdout, or to "
                   "the file OUT")
    b.add_argument("--out", metavar="FIG.png", help="write the bifurcation diagram (PNG)")
    b.add_argument("--workers", type=int, help="integration threads (default: all cores)")
    b.set_defaults(func=cmd_bifurcation)


def _runs(speed_rpm: list[float], motion: list[str]) -> str:
    runs: list[list[Any]] = []
    for w, mo in sorted(zip(speed_rpm, motion)):
        if runs and runs[-1][1] == mo:
            runs[-1][2] = w
        else:
            runs.append([w, mo, w])
    return "; ".join(f"{a:g}" + (f"-{c:g}" if c != a else "") + f" rpm {mo}"
                     for a, mo, c in runs)


def cmd_bifurcation(args: argparse.Namespace) -> int:
    """Run the ``bifurcation`` command; exit 2 with one line for bad input."""
    from ..simulate.bifurcation import bifurcation_sweep
    from ..simulate.presets import get_preset
    from .progress import ProgressBar

    get_preset(args.preset)
    speeds_rpm = parse_speed_range(args.speeds_rpm)
    if speeds_rpm[0] <= 0:
        raise ValueError("--speeds-rpm: FROM must be > 0 rpm")
    if args.workers is not None:
        if args.workers < 1:
            raise ValueError(f"--workers={args.workers} must be >= 1")
        import numba

        numba.set_num_threads(min(args.workers, numba.config.NUMBA_NUM_THREADS))
    json_out = check_output(args.json, "--json")
    fig_out = check_output(args.out, "--out", ".png")
    options = fault_record_options(args)
    bar = ProgressBar(len(speeds_rpm), label=f"bifurcation {args.preset}", unit="speeds")
    speeds = [r * 2.0 * math.pi / 60.0 for r in speeds_rpm]
    counts = {k: getattr(args, k) for k in ("revolutions", "settle_revolutions")
              if getattr(args, k) is not None}
    sweep = bifurcation_sweep(args.preset, speeds, record_options=options,
                              progress=lambda d, n: bar.update(d), **counts)
    data = sweep.to_dict()
    data["options"] = dict(options)
    if fig_out is not None:
        from .campbell_plots import plot_bifurcation, save_figure

        save_figure(plot_bifurcation(sweep), fig_out)
    write_json(data, args.json)
    info = sys.stderr if args.json == "-" else sys.stdout
    print(f"bifurcation, preset {args.preset}: {_runs(data['speed_rpm'], data['motion'])}",
          file=info)
    if json_out is not None:
        print(f"sweep: {json_out.resolve()}", file=info)
    if fig_out is not None:
        print(f"figure: {fig_out.resolve()}", file=info)
    return 0
