"""``rotorfault campbell --preset P | --machine FILE``: natural frequencies against speed, the
critical speeds, and their migration under looseness and rub.

Kept out of ``cli.py`` so that the command line's start-up imports only argparse: NumPy and the
models load when the command runs.  rpm and Hz live here, at the edge; the API
(:mod:`rotorfault.simulate.campbell`) is SI.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

#: Most speeds a ``--speeds-rpm`` grid may hold.
MAX_SPEEDS = 5000


def parse_speed_range(text: str, *, flag: str = "--speeds-rpm") -> list[float]:
    """Speeds (rpm) of ``FROM:TO:STEP``: ``FROM, FROM + STEP, ...`` up to ``TO`` (included when
    it falls on the grid, to a millionth of a step).

    Raises
    ------
    ValueError
        Malformed text, a non-finite or negative number, ``STEP <= 0``, ``TO < FROM`` or more
        than :data:`MAX_SPEEDS` speeds; the message names the flag.

    Examples
    --------
    >>> parse_speed_range("1000:2000:500")
    [1000.0, 1500.0, 2000.0]
    >>> parse_speed_range("1000:2000:0")
    Traceback (most recent call last):
    ...
    ValueError: --speeds-rpm=1000:2000:0: STEP must be > 0
    """
    parts = str(text).split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        lo, hi, step = (float(p) for p in parts)
    except ValueError:
        raise ValueError(f"{flag}={text!r} must be FROM:TO:STEP in rpm, e.g. 1000:6000:100"
                         ) from None
    if not all(math.isfinite(v) for v in (lo, hi, step)):
        raise ValueError(f"{flag}={text}: FROM, TO and STEP must be finite numbers")
    if step <= 0:
        raise ValueError(f"{flag}={text}: STEP must be > 0")
    if lo < 0:
        raise ValueError(f"{flag}={text}: FROM must be >= 0 rpm")
    if hi < lo:
        raise ValueError(f"{flag}={text}: TO must be >= FROM")
    n = math.floor((hi - lo) / step + 1e-6) + 1
    if n > MAX_SPEEDS:
        raise ValueError(f"{flag}={text} gives {n} speeds; at most {MAX_SPEEDS}")
    return [lo + k * step for k in range(n)]


def add_campbell_parser(sub: argparse._SubParsersAction) -> None:
    """Register the ``campbell`` sub-command on the CLI's sub-parsers."""
    c = sub.add_parser(
        "campbell", help="Campbell diagram: natural frequencies against speed, critical speeds",
        description="Damped natural frequencies of the linearised rotor at each speed (oil "
        "films linearised at that speed), the critical speeds (a natural frequency crossing "
        "1X) and the 2X crossings, and the migration of seed 002: the natural frequencies "
        "with the pedestal lifted (looseness lowers them) and with the disk in full stator "
        "contact (rub raises them), from the preset's looseness and rub parameters or the "
        "machine's fault tables.")
    src = c.add_mutually_exclusive_group(required=True)
    src.add_argument("--preset", help="rotor preset (see `rotorfault presets`)")
    src.add_argument("--machine", metavar="FILE", help="machine description (.toml), or a "
                     "built-in name (two_disk_rig)")
    c.add_argument("--speeds-rpm", metavar="FROM:TO:STEP", help="speed grid in rpm (default: "
                   "the preset's supported range, or a machine's standstill to twice its "
                   "top operating speed)")
    c.add_argument("--no-migration", action="store_true",
                   help="skip the looseness and rub cases")
    c.add_argument("--json", nargs="?", const="-", metavar="OUT",
                   help="write the diagram as JSON: to stdout, or to the file OUT")
    c.add_argument("--out", metavar="FIG.png", help="write the figure (PNG)")
    c.set_defaults(func=cmd_campbell)


def check_output(path: str | None, flag: str, suffix: str | None = None) -> Path | None:
    """``ValueError`` (exit 2) for an output path that cannot be written: a directory, a
    missing parent directory or the wrong suffix."""
    if path is None or path == "-":
        return None
    out = Path(path)
    if out.is_dir():
        raise ValueError(f"{flag} {path} is a directory; give a file name")
    if not out.parent.exists():
        raise ValueError(f"{flag} {path}: directory {out.parent} does not exist")
    if suffix is not None and out.suffix.lower() != suffix:
        raise ValueError(f"{flag} {path} must end in {suffix}")
    return out


def write_json(data: dict, target: str | None) -> None:
    """Write ``data`` as JSON to stdout (``"-"``) or atomically to the file ``target``."""
    from .._files import atomic_write

    text = json.dumps(data, indent=2) + "\n"
    if target == "-":
        sys.stdout.write(text)
    elif target is not None:
        atomic_write(Path(target), lambda tmp: tmp.write_text(text))


def _summary(d: dict) -> str:
    lines = [f"Campbell diagram, {d['source']}: {len(d['speed_rpm'])} speeds "
             f"{d['speed_rpm'][0]:g}-{d['speed_rpm'][-1]:g} rpm"]
    crit = ", ".join(f"{v:g}" for v in d["critical_speeds_rpm"]) or "none in range"
    lines.append(f"critical speeds (1X), rpm: {crit}")
    two = ", ".join(f"{v:g}" for v in d["critical_speeds_2x_rpm"]) or "none in range"
    lines.append(f"2X crossings, rpm: {two}")
    for name, case in d.get("migration", {}).items():
        lines.append(f"{name}: lowest natural frequency {case['lowest_hz_change_percent']:+.1f} "
                     f"% at {d['speed_rpm'][0]:g} rpm")
    return "\n".join(lines)


def cmd_campbell(args: argparse.Namespace) -> int:
    """Run the ``campbell`` command; exit 2 with one line for bad input."""
    import numpy as np

    from ..simulate.campbell import RPM, machine_campbell, preset_campbell

    json_out = check_output(args.json, "--json")
    fig_out = check_output(args.out, "--out", ".png")
    speeds = None
    if args.speeds_rpm is not None:
        speeds = np.asarray(parse_speed_range(args.speeds_rpm)) / RPM
    if args.preset is not None:
        if speeds is not None and speeds[0] <= 0:
            raise ValueError("--speeds-rpm: a preset needs FROM > 0 rpm")
        diagram = preset_campbell(args.preset, speeds, migration=not args.no_migration)
    else:
        from .machine_command import load_machine_spec

        diagram = machine_campbell(load_machine_spec(args.machine), speeds,
                                   migration=not args.no_migration)
    data = diagram.to_dict()
    if fig_out is not None:
        from .campbell_plots import plot_campbell, save_figure

        save_figure(plot_campbell(diagram), fig_out)
    write_json(data, args.json)
    if args.json != "-":
        print(_summary(data))
        if json_out is not None:
            print(f"diagram: {json_out.resolve()}")
    if fig_out is not None:
        print(f"figure: {fig_out.resolve()}", file=sys.stderr if args.json == "-" else
              sys.stdout)
    return 0
