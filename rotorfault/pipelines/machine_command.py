"""``rotorfault machine FILE [--json [OUT]]``: the linear rotordynamics of a machine description.

Kept out of ``cli.py`` so that the command line's start-up imports only argparse: NumPy and the
finite-element model load when the command runs.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def add_machine_parser(sub: argparse._SubParsersAction) -> None:
    """Register the ``machine`` sub-command on the CLI's sub-parsers."""
    m = sub.add_parser(
        "machine", help="critical speeds, natural frequencies and static sag of a machine "
        "description", description="Read and validate a machine description (TOML, see the "
        "README's 'Your own machine'), build its Timoshenko finite-element model and print "
        "its mass, static deflection at each probe, damped natural frequencies at standstill "
        "and at the maximum service speed, the critical speeds up to twice that speed, the 1X "
        "response to the ISO 21940-11 permissible unbalance and whether any mode is unstable "
        "over the operating speeds.")
    m.add_argument("file", help="machine description (.toml), or a built-in name "
                   "(two_disk_rig)")
    m.add_argument("--json", nargs="?", const="-", metavar="OUT",
                   help="write the summary as JSON: to stdout, or to the file OUT")
    m.set_defaults(func=cmd_machine)


def load_machine_spec(spec: str):  # noqa: ANN201  (MachineDescription; imported lazily)
    """A machine description from a file, or a built-in machine's name (the ``FILE`` of
    ``machine``, ``campbell --machine`` and ``simulate --machine``)."""
    from ..simulate.machine_file import builtin_machine, builtin_machine_names, load_machine

    if not Path(spec).exists() and spec in builtin_machine_names():
        return builtin_machine(spec)
    return load_machine(spec)


def cmd_machine(args: argparse.Namespace) -> int:
    """Run the ``machine`` command; exit 2 with one line for a bad description."""
    from .._files import atomic_write
    from ..simulate.machine_analysis import analyse_machine, format_summary

    machine = load_machine_spec(args.file)
    summary = analyse_machine(machine)
    if args.json is None:
        print(format_summary(summary))
    elif args.json == "-":
        json.dump(summary, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        out = Path(args.json)
        if out.is_dir():
            raise ValueError(f"--json {out} is a directory; give a file name")
        atomic_write(out, lambda tmp: tmp.write_text(json.dumps(summary, indent=2) + "\n"))
        print(format_summary(summary))
        print(f"summary: {out.resolve()}")
    if not summary["stability"]["stable"]:
        st = summary["stability"]
        print(f"rotorfault machine: warning: {machine.name!r} is unstable from "
              f"{st['speed_rpm']:g} rpm (mode {st['mode']}, {st['frequency_hz']:.2f} Hz)",
              file=sys.stderr)
    return 0
