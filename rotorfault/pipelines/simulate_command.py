"""``rotorfault simulate``: one steady record, or a run-up / coast-down, of a preset or a
described machine (``--machine FILE``, :mod:`.machine_simulate`) to CSV.

``--speed-rpm RPM`` writes a steady record (``t,x,y``); ``--run-up FROM:TO --ramp-s S``
(rev/min) writes a linear run-up (``FROM < TO``) or coast-down (``FROM > TO``), and
``--run-up FROM:TO --coast-down-tau-s TAU`` an exponential coast-down, with the speed of each
sample (``t,x,y,speed_rpm``); ``--keyphasor`` adds a once-per-revolution column.  Speeds are
in rev/min only here, at the edge; the Python API is SI.

Kept out of ``cli.py`` (the way ``machine_command.py`` is): NumPy and the simulator load when
the command runs.
"""

from __future__ import annotations

import argparse
import math
import sys

from .fault_options import add_fault_arguments, fault_record_options, option_flag

#: Residual unbalance of a rotor without ``--unbalance-um``: balance grade G1 (mm/s), at the
#: highest speed of the record.
RESIDUAL_GRADE_MM_S = 1.0
#: Longest record (s) the command writes.
MAX_DURATION_S = 600.0
_RPM = 2.0 * math.pi / 60.0

def add_simulate_parser(sub: argparse._SubParsersAction) -> None:
    """Register the ``simulate`` sub-command on the CLI's sub-parsers."""
    from .cli_args import lazy_choices, preset_choices

    s = sub.add_parser(
        "simulate", help="simulate one steady-state record, or a run-up or coast-down, to CSV",
        description="Simulate one record of a preset (--preset) or of a described machine "
        "(--machine FILE) and write it as CSV: a steady record at "
        "--speed-rpm (columns t,x,y), or a run-up or coast-down through --run-up FROM:TO "
        "(columns t,x,y,speed_rpm), a linear ramp in --ramp-s seconds or an exponential "
        "coast-down with time constant --coast-down-tau-s. Give exactly one of --speed-rpm "
        "and --run-up.")
    lazy_choices(s.add_argument("--preset"), preset_choices)
    s.add_argument("--machine", metavar="FILE", help="a machine description (.toml) or a "
                   "built-in machine's name, instead of --preset; the fault flags act on its "
                   "fault tables")
    s.add_argument("--speed-rpm", type=float, help="steady speed (rpm)")
    s.add_argument("--run-up", metavar="FROM:TO", help="run-up (FROM < TO) or coast-down "
                   "(FROM > TO) between two speeds (rpm); the record settles at FROM first")
    s.add_argument("--ramp-s", type=float, help="with --run-up: linear ramp time (s)")
    s.add_argument("--coast-down-tau-s", type=float, metavar="TAU",
                   help="with --run-up FROM:TO, FROM > TO: exponential coast-down "
                   "omega = FROM exp(-t / TAU) until TO, instead of a linear ramp")
    add_fault_arguments(s, unbalance_default="residual grade G1 at the top speed")
    s.add_argument("--crack-position-m", type=float,
                   help="with --machine: axial position of the crack (m; default the middle "
                   "of the description's [faults.crack] position)")
    s.add_argument("--crack-coupling", choices=("full", "diagonal"),
                   help="with --machine: the open crack's stiffness loss in fixed axes with "
                   "its cross term (full, the default) or without it (diagonal, as ROSS's "
                   "cracks: a planar 2X)")
    s.add_argument("--duration", type=float,
                   help="with --speed-rpm: kept seconds (default 1)")
    s.add_argument("--transient", type=float, help="discarded seconds (default: preset); "
                   "for a run-up, the settling at FROM before the ramp; for a machine at "
                   "least this (a record with a crack, stator or loose pedestal settles five "
                   "e-folds of its slowest mode)")
    s.add_argument("--fs", type=float, default=10_000.0, help="sample rate, Hz (default 10000)")
    s.add_argument("--snr", type=float, help="add white noise at this SNR (dB)")
    s.add_argument("--seed", type=int, default=0, help="noise seed")
    s.add_argument("--probe", help="probe plane: disk, journal or housing of a preset "
                   "(default disk), a probe name of a machine (default its first)")
    s.add_argument("--keyphasor", action="store_true", help="add a keyphasor column")
    s.add_argument("--out", required=True, help="output CSV (t,x,y in s and m; speed_rpm)")
    s.set_defaults(func=cmd_simulate)


def run_up_speeds(text: str) -> tuple[float, float]:
    """``FROM:TO`` (rpm) as two finite positive, different numbers."""
    from .cli_args import UsageError

    parts = text.split(":")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        values = []
    if (len(parts) != 2 or len(values) != 2
            or not all(math.isfinite(v) and v > 0 for v in values)):
        raise UsageError(f"--run-up={text!r} must be FROM:TO, two positive speeds in rpm "
                         "(e.g. 1000:5000)")
    if values[0] == values[1]:
        raise UsageError(f"--run-up={text!r}: FROM equals TO; use --speed-rpm for a steady "
                         "record")
    return values[0], values[1]


def _check_arguments(args: argparse.Namespace) -> None:
    from .cli_args import UsageError

    if (args.preset is None) == (args.machine is None):
        raise UsageError("give exactly one of --preset NAME or --machine FILE")
    if args.preset is not None:
        if args.crack_position_m is not None:
            raise UsageError("--crack-position-m applies to --machine (a preset's crack sits "
                             "in its shaft)")
        if args.crack_coupling is not None:
            raise UsageError("--crack-coupling applies to --machine (a preset's crack has "
                             "the full coupling)")
        if args.probe is None:
            args.probe = "disk"
        from .csv_io import PROBES

        if args.probe not in PROBES:
            raise UsageError(f"--probe {args.probe!r} is not a probe plane of a preset; "
                             f"valid: {', '.join(PROBES)}")
    if (args.speed_rpm is None) == (args.run_up is None):
        raise UsageError("give exactly one of --speed-rpm RPM (steady) or --run-up FROM:TO")
    if args.speed_rpm is not None:
        for name in ("ramp_s", "coast_down_tau_s"):
            if getattr(args, name) is not None:
                raise UsageError(f"{option_flag(name)} needs --run-up")
        if args.duration is None:
            args.duration = 1.0
        for name in ("speed_rpm", "duration"):
            value = getattr(args, name)
            if not (math.isfinite(value) and value > 0):
                raise UsageError(f"{option_flag(name)}={value} must be a positive number")
        if args.duration > MAX_DURATION_S:
            raise UsageError(f"--duration={args.duration} exceeds {MAX_DURATION_S:g} s")
    else:
        rpm_from, rpm_to = run_up_speeds(args.run_up)
        if args.duration is not None:
            raise UsageError("--duration applies to --speed-rpm; a run-up lasts --ramp-s")
        if args.coast_down_tau_s is not None:
            tau = args.coast_down_tau_s
            if args.ramp_s is not None:
                raise UsageError("give one of --ramp-s (linear) or --coast-down-tau-s "
                                 "(exponential)")
            if not (math.isfinite(tau) and tau > 0):
                raise UsageError(f"--coast-down-tau-s={tau} must be a positive number")
            if not rpm_from > rpm_to:
                raise UsageError(f"--coast-down-tau-s needs a coast-down: --run-up "
                                 f"{args.run_up} has FROM < TO")
            length = tau * math.log(rpm_from / rpm_to)
        else:
            if args.ramp_s is None:
                raise UsageError("--run-up needs --ramp-s S (or --coast-down-tau-s TAU)")
            if not (math.isfinite(args.ramp_s) and args.ramp_s > 0):
                raise UsageError(f"--ramp-s={args.ramp_s} must be a positive number")
            length = args.ramp_s
        if length > MAX_DURATION_S:
            raise UsageError(f"the run-up lasts {length:g} s, more than {MAX_DURATION_S:g} s")
    if not (math.isfinite(args.fs) and args.fs > 0):
        raise UsageError(f"--fs={args.fs} must be a positive number")
    if args.snr is not None and not math.isfinite(args.snr):
        raise UsageError(f"--snr={args.snr} must be a finite number of dB")
    if args.seed < 0:
        raise UsageError(f"--seed={args.seed} must be >= 0")
    if args.preset is not None and args.probe == "housing" and args.looseness_gap_um is None:
        raise UsageError("--probe housing needs --looseness-gap-um (a bolted housing is rigid "
                         "in the model: its signal would be zero)")


def _overrides(args: argparse.Namespace, omega_max: float) -> dict:
    """``make_record`` keyword arguments (SI) of the fault and model flags; without
    ``--unbalance-um`` a residual unbalance of grade G1 at ``omega_max``."""
    over = fault_record_options(args)
    over.setdefault("unbalance_e", RESIDUAL_GRADE_MM_S * 1e-3 / omega_max)
    if args.transient is not None:
        over["transient_s"] = args.transient
    return over


def _make_record(args: argparse.Namespace, omega: float, omega_max: float) -> dict:
    from ..simulate.records import make_record

    return make_record(args.preset, omega=omega, **_overrides(args, omega_max))


def profile_of(args: argparse.Namespace):  # noqa: ANN201  (SpeedProfile)
    """The speed profile of ``--run-up`` with ``--ramp-s`` or ``--coast-down-tau-s`` (SI)."""
    from ..simulate.speed_profile import exponential_coast_down, linear_ramp

    rpm_from, rpm_to = run_up_speeds(args.run_up)
    if args.coast_down_tau_s is not None:
        return exponential_coast_down(rpm_from * _RPM, rpm_to * _RPM, args.coast_down_tau_s)
    return linear_ramp(rpm_from * _RPM, rpm_to * _RPM, args.ramp_s)


def _profile(args: argparse.Namespace, record: dict):  # noqa: ANN202  (SpeedProfile)
    """The speed profile of ``--run-up``, checked against the speeds the preset supports."""
    from ..simulate.run_up import min_supported_speed
    from .cli_args import UsageError

    rpm_from, rpm_to = run_up_speeds(args.run_up)
    low = min_supported_speed(record)
    if min(rpm_from, rpm_to) * _RPM < low:
        raise UsageError(
            f"--run-up={args.run_up} goes below {low / _RPM:.0f} rpm ({low:.0f} rad/s), the "
            f"lowest speed the {args.preset} preset's oil-film bearings support")
    return profile_of(args)


def _write_csv(path: str, columns: dict) -> None:
    """Write the columns (header row, then one row per sample) atomically."""
    import numpy as np

    from .._files import atomic_write

    fmt = {"t": "%.7f", "x": "%.9e", "y": "%.9e", "speed_rpm": "%.6f", "keyphasor": "%g"}
    data = np.column_stack(list(columns.values()))
    atomic_write(path, lambda tmp: np.savetxt(tmp, data, delimiter=",",
                                              header=",".join(columns), comments="",
                                              fmt=[fmt[c] for c in columns]))


def cmd_simulate(args: argparse.Namespace) -> int:
    """Run the ``simulate`` command; exit 2 with one line for bad input, 1 if the record is
    flagged."""
    _check_arguments(args)
    from .cli_args import check_output_file

    check_output_file(args.out)
    if args.machine is not None:
        from .machine_simulate import simulate_machine_csv

        return simulate_machine_csv(args, _write_csv)
    if args.run_up is not None:
        return _simulate_run_up(args)

    import numpy as np

    from ..simulate.noise import add_measurement_noise, noise_rng
    from ..simulate.records import simulate_records
    from .csv_io import probe_xy, write_record_csv

    omega = args.speed_rpm * _RPM
    record = _make_record(args, omega, omega)
    res = simulate_records([record], fs=args.fs, duration_s=args.duration)
    facts = res.facts[0]
    if facts["status"] != "ok":
        print(f"rotorfault simulate: the record was flagged ({facts['status']}): no data "
              "written", file=sys.stderr)
        return 1
    signals = res.signals[0]
    if args.snr is not None:
        signals = add_measurement_noise(signals, args.snr, noise_rng(args.seed, 0, args.snr))
    x, y = probe_xy(signals, args.probe)
    t = np.arange(x.size) / args.fs
    kp = res.keyphasor(0) if args.keyphasor else None
    write_record_csv(args.out, t, x, y, keyphasor=kp)
    print(f"wrote {args.out}: {x.size} samples at {args.fs:g} Hz, probe {args.probe}, "
          f"motion {facts['motion']}, contact fraction {facts['contact_fraction']:.3f}, "
          f"lift-off fraction {facts['liftoff_fraction']:.3f}")
    return 0


def _simulate_run_up(args: argparse.Namespace) -> int:
    from ..simulate.noise import add_measurement_noise, noise_rng
    from ..simulate.run_up import simulate_run_up
    from .csv_io import probe_xy

    rpm_from, rpm_to = run_up_speeds(args.run_up)
    record = _make_record(args, rpm_from * _RPM, max(rpm_from, rpm_to) * _RPM)
    profile = _profile(args, record)
    res = simulate_run_up(record, profile, fs=args.fs)
    facts = res.facts
    if facts["status"] != "ok":
        print(f"rotorfault simulate: the run-up was flagged ({facts['status']}): no data "
              "written", file=sys.stderr)
        return 1
    signals = res.signals
    if args.snr is not None:
        signals = add_measurement_noise(signals, args.snr, noise_rng(args.seed, 0, args.snr))
    x, y = probe_xy(signals, args.probe)
    columns = {"t": res.t, "x": x, "y": y, "speed_rpm": res.speed_rpm}
    if args.keyphasor:
        columns["keyphasor"] = res.keyphasor()
    _write_csv(args.out, columns)
    kind = ("run-up" if rpm_to > rpm_from else "coast-down"
            if profile.kind == "linear" else "exponential coast-down")
    print(f"wrote {args.out}: {x.size} samples at {args.fs:g} Hz, probe {args.probe}, {kind} "
          f"{rpm_from:g} -> {rpm_to:g} rpm in {profile.duration_s:g} s, contact fraction "
          f"{facts['contact_fraction']:.3f}, lift-off fraction {facts['liftoff_fraction']:.3f}")
    return 0
