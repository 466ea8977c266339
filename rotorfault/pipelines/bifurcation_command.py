"""``rotorfault bifurcation --preset P --speeds-rpm FROM:TO:STEP [fault options]``: the steady
motion of a preset over a grid of speeds (P1, P2, P4, ..., QP, chaos) and its Poincare
samples, as JSON and as a bifurcation diagram.

Kept out of ``cli.py`` so that the command line's start-up imports only argparse.  The fault
options are ``rotorfault simulate``'s (:mod:`.fault_options`).
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from .campbell_command import check_output, parse_speed_range, write_json
from .fault_options import add_fault_arguments, fault_record_options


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
                        "seed 001)", fluid_choices=False)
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
