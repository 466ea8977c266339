"""Fault and model options of a preset record on the command line, shared by ``simulate``
and ``bifurcation``: the flags (:func:`add_fault_arguments`) and the ``make_record`` keyword
arguments they give (:func:`fault_record_options`, SI).  Only the standard library is
imported: building the parser stays fast."""

from __future__ import annotations

import argparse
import math
from typing import Any

#: Severity flags and the fault flag each one needs (as for ``simulate``).
_NEEDS = {
    "crack_angle_deg": "crack_depth", "crack_model": "crack_depth",
    "rub_stiffness": "rub_clearance_um", "rub_friction": "rub_clearance_um",
    "looseness_kappa": "looseness_gap_um", "fluid_swirl": "fluid", "fluid_density": "fluid",
    "fluid_viscosity_cst": "fluid",
}


def option_flag(name: str) -> str:
    """The command-line flag of an argparse destination: ``crack_depth`` -> ``--crack-depth``."""
    return "--" + name.replace("_", "-")


def add_fault_arguments(p: argparse.ArgumentParser, *, unbalance_default: str,
                        fluid_choices: bool = True) -> None:
    """Add the fault and model options of a preset record to ``p``: unbalance, crack, rub,
    looseness, fluid and bearing flags (``unbalance_default`` says in the help what happens
    without ``--unbalance-um``).  With ``fluid_choices`` argparse checks ``--fluid`` against
    :data:`rotorfault.simulate.fluid.FLUIDS`, imported when a value is checked or the help is
    shown; without, :func:`fault_record_options`' caller (``make_record``) refuses an unknown
    liquid and ``--help`` imports nothing."""
    from .cli_args import fluid_choices as liquids
    from .cli_args import lazy_choices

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
    fluid = p.add_argument("--fluid", help="immerse the disk in this liquid"
                           + ("" if fluid_choices else " (water, oil, glycerol)"))
    if fluid_choices:
        lazy_choices(fluid, liquids)
    p.add_argument("--fluid-swirl", type=float, help="fluid swirl ratio (default 0.45)")
    p.add_argument("--fluid-density", type=float, help="override liquid density (kg/m^3)")
    p.add_argument("--fluid-viscosity-cst", type=float, help="override viscosity (cSt)")
    p.add_argument("--bearing", choices=("oil_film", "linear"))


def fault_record_options(args: argparse.Namespace) -> dict[str, Any]:
    """``make_record`` keyword arguments (SI) of the fault options in ``args`` (the fault
    switches ``crack``, ``rub``, ``looseness``, ``fluid`` included); without
    ``--unbalance-um`` the preset's unbalance stays.

    Raises
    ------
    ValueError
        A severity flag without its fault flag, or a non-finite number.
    """
    for name, needed in _NEEDS.items():
        if getattr(args, name) is not None and getattr(args, needed) is None:
            raise ValueError(f"{option_flag(name)} needs {option_flag(needed)}")
    for name in ("unbalance_um", "unbalance_phase_deg", "crack_depth", "crack_angle_deg",
                 "rub_clearance_um", "rub_stiffness", "rub_friction", "looseness_gap_um",
                 "looseness_kappa", "fluid_swirl", "fluid_density", "fluid_viscosity_cst"):
        value = getattr(args, name)
        if value is not None and not math.isfinite(value):
            raise ValueError(f"{option_flag(name)}={value} must be a finite number")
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
