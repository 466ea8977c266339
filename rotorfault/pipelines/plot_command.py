"""``rotorfault plot waterfall|fullspectrum|bode|polar|orbit FILE.csv --out FIG.png``: the
rotordynamic plots of a run-up or coast-down record.

The CSV is the one ``rotorfault simulate --run-up`` writes: ``t,x,y,speed_rpm`` (x, y in
metres), optionally ``keyphasor``.  The shaft angle comes from ``speed_rpm`` when the file has
it, else from the keyphasor.  Kept out of ``cli.py`` so that the command line's start-up imports
only argparse: NumPy, pandas and matplotlib load when the command runs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

#: The plots, and what each shows.
KINDS = {
    "waterfall": "spectrum of x (or --channel y) per speed step, order lines over it",
    "fullspectrum": "full spectrum (forward and backward whirl) per speed step",
    "bode": "amplitude and phase lag of --orders against speed, critical speeds marked",
    "polar": "the --orders vectors (amplitude, phase lag) as the speed changes",
    "orbit": "the orbit over two revolutions at each of --speeds-rpm",
}
#: Figure formats, from the suffix of --out.
FORMATS = ("png", "svg", "pdf")
#: Speed column of a run-up CSV.
SPEED_COLUMN = "speed_rpm"


def add_plot_parser(sub: argparse._SubParsersAction) -> None:
    """Register the ``plot`` sub-command on the CLI's sub-parsers."""
    p = sub.add_parser(
        "plot", help="waterfall, full-spectrum cascade, Bode, polar or orbit plot of a "
        "run-up CSV", description="Rotordynamic plots of a transient record (CSV with "
        "t,x,y and speed_rpm or keyphasor, as `rotorfault simulate --run-up` writes): "
        + "; ".join(f"{k}: {v}" for k, v in KINDS.items())
        + ". The shaft angle comes from speed_rpm, else from the keyphasor (one pulse per "
        "revolution); the signals are resampled to it (computed order tracking).")
    p.add_argument("kind", choices=tuple(KINDS), help="which plot")
    p.add_argument("file", help="vibration CSV (t,x,y,speed_rpm[,keyphasor]; x, y in m)")
    p.add_argument("--out", required=True, help="figure file (.png, .svg or .pdf)")
    p.add_argument("--orders", type=float, nargs="+", default=[1.0], metavar="N",
                   help="orders for bode and polar (default 1)")
    p.add_argument("--speeds-rpm", type=float, nargs="+", metavar="RPM",
                   help="speeds of the orbit panels (default: four across the record)")
    p.add_argument("--max-order", type=float, metavar="N",
                   help="highest order shown: frequency axis of waterfall and fullspectrum "
                   "(default 4); low-pass of the orbits (default: none)")
    p.add_argument("--revs-per-step", type=int, default=2, metavar="N",
                   help="revolutions per Bode/polar step (default 2; 0.5X needs it even)")
    p.add_argument("--channel", choices=("x", "y"), default="x",
                   help="probe of the waterfall (default x)")
    p.set_defaults(func=cmd_plot)


def _figure_format(out: Path) -> str:
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise ValueError(f"--out {out} must end in {', '.join('.' + f for f in FORMATS)}")
    if out.is_dir():
        raise ValueError(f"--out {out} is a directory; give a file name")
    if not out.parent.exists():
        raise ValueError(f"--out {out}: directory {out.parent} does not exist")
    return fmt


def read_transient_csv(path: str | Path) -> dict:
    """Read a run-up CSV: ``{"x", "y", "fs", "speed_hz" or None, "keyphasor" or None}``.

    The t, x, y and keyphasor columns are read and checked by
    :func:`rotorfault.pipelines.vibration_csv.read_windows` (uniform time, numbers only);
    ``speed_rpm`` must be finite and >= 0.  Raises ``VibrationFileError`` (a ``ValueError``)
    when the file has neither a speed nor a keyphasor column.
    """
    import numpy as np
    import pandas as pd

    from .vibration_csv import MAX_WINDOW_SAMPLES, VibrationFileError, read_windows

    path = Path(path)
    win = next(read_windows(path, window=MAX_WINDOW_SAMPLES, max_windows=1))
    header = pd.read_csv(path, nrows=0, skipinitialspace=True)
    raw = {str(c).strip(): c for c in header.columns}
    speed = None
    if SPEED_COLUMN in raw:
        col = pd.read_csv(path, usecols=[raw[SPEED_COLUMN]], skipinitialspace=True,
                          nrows=win.x.size)[raw[SPEED_COLUMN]]
        values = pd.to_numeric(col, errors="coerce").to_numpy(dtype=float)
        bad = np.flatnonzero(~np.isfinite(values) | (values < 0))
        if bad.size:
            raise VibrationFileError(f"{path}: row {int(bad[0]) + 2}, column {SPEED_COLUMN!r}: "
                                     f"{str(col.iloc[bad[0]])[:30]!r} is not a speed >= 0 rpm")
        speed = values / 60.0
    elif win.keyphasor is None:
        raise VibrationFileError(f"{path}: no {SPEED_COLUMN} or keyphasor column: a plot of a "
                                 "transient needs the shaft speed or a once-per-revolution "
                                 "pulse")
    return {"x": win.x, "y": win.y, "fs": win.fs, "speed_hz": speed,
            "keyphasor": None if speed is not None else win.keyphasor}


def _reference(rec: dict) -> dict:
    return {"speed_hz": rec["speed_hz"], "keyphasor": rec["keyphasor"]}


def _check_args(args: argparse.Namespace) -> None:
    import math

    if args.max_order is not None and not (math.isfinite(args.max_order)
                                           and args.max_order > 0):
        raise ValueError(f"--max-order={args.max_order} must be a positive number")
    if args.revs_per_step < 1:
        raise ValueError(f"--revs-per-step={args.revs_per_step} must be >= 1")
    if any(not (math.isfinite(o) and o > 0) for o in args.orders):
        raise ValueError(f"--orders {' '.join(f'{o:g}' for o in args.orders)}: orders must be "
                         "positive numbers")
    if args.speeds_rpm is not None and any(not (math.isfinite(s) and s > 0)
                                           for s in args.speeds_rpm):
        raise ValueError("--speeds-rpm: speeds must be positive numbers of rpm")


def cmd_plot(args: argparse.Namespace) -> int:
    """Run the ``plot`` command; exit 2 with one line for a bad file or argument."""
    import numpy as np

    from .. import features
    from .._files import atomic_write
    from . import rotordynamic_plots as plots

    _check_args(args)
    out = Path(args.out)
    fmt = _figure_format(out)
    rec = read_transient_csv(args.file)
    ref = _reference(rec)
    fs, x, y = rec["fs"], rec["x"], rec["y"]
    name = Path(args.file).name
    max_order = 4.0 if args.max_order is None else args.max_order
    summary = ""
    if args.kind == "waterfall":
        sig = x if args.channel == "x" else y
        cas = features.waterfall(sig, fs, **ref)
        fig = plots.plot_waterfall(cas, max_order=max_order,
                                   title=f"Waterfall of {args.channel}: {name}")
        summary = f"{cas.speed_hz.size} steps"
    elif args.kind == "fullspectrum":
        cas = features.full_spectrum_cascade(x, y, fs, **ref)
        fig = plots.plot_full_spectrum_cascade(cas, max_order=max_order,
                                               title=f"Full-spectrum cascade: {name}")
        summary = f"{cas.speed_hz.size} steps"
    elif args.kind in ("bode", "polar"):
        orders = sorted({1.0, *args.orders})
        table = features.bode_table(np.stack([x, y]), fs, orders=orders,
                                    revs_per_step=args.revs_per_step, **ref)
        crits = {}
        if table.speed_hz.size >= 3:
            col = table.column(1.0)
            crits = {ch: features.critical_speeds(table.speed_hz, table.amplitude[i, :, col])
                     for i, ch in enumerate(("x", "y"))}
        if args.kind == "bode":
            fig = plots.plot_bode(table, orders=args.orders, criticals=crits,
                                  title=f"Bode plot: {name}")
        else:
            fig = plots.plot_polar(table, orders=args.orders, criticals=crits,
                                   title=f"Polar plot: {name}")
        parts = [f"{ch}: " + (", ".join(
            f"{c.speed_rpm:.0f} rpm (AF {c.amplification_factor:.1f})" for c in cs) or "none")
            for ch, cs in crits.items()]
        summary = f"{table.speed_hz.size} steps; 1X peaks " + "; ".join(parts)
    else:  # orbit
        if args.speeds_rpm is None:
            speeds = (rec["speed_hz"] if rec["speed_hz"] is not None
                      else 1.0 / np.diff(features.keyphasor_edges(rec["keyphasor"], fs)))
            lo, hi = 60.0 * float(np.min(speeds)), 60.0 * float(np.max(speeds))
            targets, tolerance = list(np.linspace(lo, hi, 6)[1:-1]), 0.25
        else:
            targets, tolerance = args.speeds_rpm, 0.05
        orbits = features.orbits_at_speeds(x, y, fs, np.asarray(targets) / 60.0,
                                           max_order=args.max_order, tolerance=tolerance,
                                           **ref)
        fig = plots.plot_orbits(orbits, title=f"Orbits: {name}")
        summary = "at " + ", ".join(f"{o.speed_rpm:.0f}" for o in orbits) + " rpm"
    atomic_write(out, lambda tmp: fig.savefig(tmp, format=fmt, dpi=100, facecolor="white"))
    source = SPEED_COLUMN if rec["speed_hz"] is not None else "keyphasor"
    print(f"wrote {out}: {args.kind} of {name} (speed from {source}; {summary})")
    return 0
