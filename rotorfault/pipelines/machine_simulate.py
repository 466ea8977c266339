"""``rotorfault simulate --machine FILE``: one steady record, or a run-up / coast-down, of a
described machine to CSV.

The fault flags of ``simulate`` mean what they mean for a preset, on the machine's own fault
tables (``shared/machine.md``): ``--unbalance-um E`` puts a mass eccentricity ``E`` on every
unbalance plane's disk (``m_disk E``, all at ``--unbalance-phase-deg``), ``--crack-depth`` is
``a/R`` (the description's ``a/D`` is half of it) at ``--crack-position-m`` (default: the middle
of ``[faults.crack] position``) with ``--crack-coupling`` (default ``full``),
``--rub-clearance-um`` is the stator's radial clearance at the ``[faults.rub]`` node,
``--looseness-gap-um`` loosens the ``[faults.looseness]`` pedestal and ``--fluid`` immerses the
``[faults.fluid]`` disks.  A flag whose fault table the description lacks, or that only a preset
has (``--bearing``, ``--fluid-density``, ``--fluid-viscosity-cst``), is refused in one line.
``--probe`` names one of the description's probes (default: the first).
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

#: Flags of ``simulate`` that describe a preset's rotor, not a machine's.
PRESET_ONLY = ("bearing", "fluid_density", "fluid_viscosity_cst")
#: Fault flags and the fault table of the description each one needs.
NEEDS_TABLE = {"crack_depth": "crack", "rub_clearance_um": "rub",
               "looseness_gap_um": "looseness", "fluid": "fluid"}


def check_machine_arguments(args: argparse.Namespace, machine: Any) -> None:
    """Refuse (UsageError, one line) what a machine record cannot take; set ``args.probe``
    to the machine's first probe when none is given."""
    from .cli_args import UsageError
    from .fault_options import option_flag

    for name in PRESET_ONLY:
        if getattr(args, name) is not None:
            raise UsageError(f"{option_flag(name)} describes a preset's rotor; a machine's "
                             "comes from its description")
    for name, table in NEEDS_TABLE.items():
        if getattr(args, name) is not None and getattr(machine.faults, table) is None:
            raise UsageError(f"{option_flag(name)} needs a [faults.{table}] table in the "
                             f"description of {machine.name!r}")
    if args.crack_depth is not None and not 0.0 < args.crack_depth <= 1.0:
        raise UsageError(f"--crack-depth={args.crack_depth} (a/R) must lie in (0, 1]")
    for name in ("crack_position_m", "crack_coupling"):
        if getattr(args, name) is not None and args.crack_depth is None:
            raise UsageError(f"{option_flag(name)} needs --crack-depth")
    probes = [p.name for p in machine.probes]
    if args.probe is None:
        args.probe = probes[0]
    elif args.probe not in probes:
        raise UsageError(f"--probe {args.probe!r} is not a probe of {machine.name!r}; valid: "
                         f"{', '.join(probes)}")
    if args.fluid is not None and args.fluid not in machine.faults.fluid.media:
        raise UsageError(f"--fluid {args.fluid!r} is not a medium of {machine.name!r}'s "
                         f"[faults.fluid]; valid: {', '.join(machine.faults.fluid.media)}")


def machine_record(args: argparse.Namespace, machine: Any, omega: float, omega_max: float
                   ) -> Any:
    """The :class:`~rotorfault.simulate.machine_reduction.MachineRecord` of the flags at
    ``omega`` (rad/s; the residual unbalance is that of ``omega_max``)."""
    from ..simulate.machine_reduction import MachineRecord
    from .cli_args import UsageError
    from .fault_options import fault_record_options
    from .simulate_command import RESIDUAL_GRADE_MM_S  # a preset's residual, on every plane

    try:
        opts = fault_record_options(args)          # the flags' checks and SI values
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    names = [d.name for d in machine.disks]
    f = machine.faults
    planes = f.unbalance.planes if f.unbalance is not None else tuple(names)
    e = opts.get("unbalance_e", RESIDUAL_GRADE_MM_S * 1e-3 / omega_max)
    if not e >= 0:
        raise UsageError(f"--unbalance-um={args.unbalance_um} must be >= 0")
    phase = opts.get("unbalance_phase", 0.0)
    unbalance = tuple(d.mass * e if d.name in planes else 0.0 for d in machine.disks)
    rec: dict[str, Any] = dict(omega=omega, unbalance=unbalance,
                               unbalance_phase=(phase,) * len(names))
    if args.crack_depth is not None:
        lo, hi = f.crack.position
        rec.update(crack_depth=0.5 * args.crack_depth,
                   crack_position=(0.5 * (lo + hi) if args.crack_position_m is None
                                   else args.crack_position_m),
                   crack_angle=phase + opts.get("crack_beta", 0.0))
        if "crack_model" in opts:
            rec["crack_model"] = opts["crack_model"]
        if args.crack_coupling is not None:
            rec["crack_coupling"] = args.crack_coupling
    if args.rub_clearance_um is not None:
        rec.update(rub_clearance=opts["rub_clearance"],
                   rub_stiffness=opts.get("rub_stiffness", math.sqrt(math.prod(f.rub.stiffness))),
                   rub_friction=opts.get("rub_friction", 0.5 * sum(f.rub.friction)))
    if args.looseness_gap_um is not None:
        rec["loose_gap"] = opts["loose_gap"]
        if "loose_kappa" in opts:
            rec["loose_kappa"] = opts["loose_kappa"]
    if args.fluid is not None:
        rec["medium"] = args.fluid
        if "fluid_swirl" in opts:
            rec["fluid_swirl"] = opts["fluid_swirl"]
    from ..simulate.machine_sampling import ASSUMED_DAMPING_RATIO, needs_assumed_damping

    if needs_assumed_damping(machine):         # said by simulate_machine_csv
        rec["modal_damping"] = ASSUMED_DAMPING_RATIO
    try:
        record = MachineRecord(**rec)
        from ..simulate.machine_reduction import check_record

        check_record(machine, record)
    except ValueError as exc:
        raise UsageError(f"the machine record is invalid: {exc}") from None
    return record


def simulate_machine_csv(args: argparse.Namespace, columns_writer: Any) -> int:
    """Simulate the record the flags describe on ``args.machine`` and write its CSV with
    ``columns_writer(path, columns)``; exit 1 if the record is flagged."""
    import numpy as np

    from ..simulate.machine_records import simulate_machine_records
    from ..simulate.machine_run_up import simulate_machine_run_up
    from ..simulate.machine_sampling import ASSUMED_DAMPING_RATIO, assumed_damping_note
    from ..simulate.noise import add_measurement_noise, noise_rng
    from ..simulate.records import keyphasor_from_angle
    from .machine_command import load_machine_spec
    from .simulate_command import _RPM, profile_of, run_up_speeds

    machine = load_machine_spec(args.machine)
    check_machine_arguments(args, machine)
    note = assumed_damping_note(machine, f"the record gets a modal damping ratio of "
                                f"{ASSUMED_DAMPING_RATIO:.1%}")
    if note is not None:
        print(note, file=sys.stderr)
    transient = {} if args.transient is None else {"transient_s": args.transient}
    if args.run_up is None:
        omega = args.speed_rpm * _RPM
        rec = machine_record(args, machine, omega, omega)
        res = simulate_machine_records(machine, [rec], fs=args.fs, duration_s=args.duration,
                                       **transient)
        facts, signals, channels = res.facts[0], res.signals[0], res.channels
        t = np.arange(signals.shape[-1]) / args.fs
        columns = {"t": t}
        angle = omega * (facts["t0_s"] + t)
        what = f"steady {args.speed_rpm:g} rpm, motion {facts['motion']}"
    else:
        rpm_from, rpm_to = run_up_speeds(args.run_up)
        rec = machine_record(args, machine, rpm_from * _RPM, max(rpm_from, rpm_to) * _RPM)
        profile = profile_of(args)
        res = simulate_machine_run_up(machine, rec, profile, fs=args.fs, **transient)
        facts, signals, channels, t = res.facts, res.signals, res.channels, res.t
        columns = {"t": t}
        angle = res.angle
        what = (f"{'run-up' if rpm_to > rpm_from else 'coast-down'} {rpm_from:g} -> "
                f"{rpm_to:g} rpm in {profile.duration_s:g} s")
    if facts["status"] != "ok":
        print(f"rotorfault simulate: the record was flagged ({facts['status']}): no data "
              "written", file=sys.stderr)
        return 1
    if args.snr is not None:
        signals = add_measurement_noise(signals, args.snr, noise_rng(args.seed, 0, args.snr))
    i = channels.index(f"{args.probe}_x")
    columns.update(x=signals[i], y=signals[i + 1])
    if args.run_up is not None:
        columns["speed_rpm"] = res.speed_rpm
    if args.keyphasor:
        columns["keyphasor"] = keyphasor_from_angle(angle)
    columns_writer(args.out, columns)
    print(f"wrote {args.out}: {t.size} samples at {args.fs:g} Hz, machine {machine.name!r}, "
          f"probe {args.probe}, {what}, contact fraction {facts['contact_fraction']:.3f}, "
          f"lift-off fraction {facts['liftoff_fraction']:.3f}")
    return 0
