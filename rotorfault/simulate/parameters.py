"""The physical parameters of one record: names, units, allowed ranges, validation.

A record is described by a flat mapping of the names in :data:`PARAMETERS` (SI units) plus the
categorical choices in :data:`CHOICES`.  Presets give every value; configs and the command line
override or randomise them by name.  Validation happens once, before any work, and the error
names the key, the value and the allowed range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class ParameterSpec:
    """Unit, allowed interval and meaning of one physical parameter."""

    unit: str
    low: float | None
    high: float | None
    low_open: bool
    description: str

    def check(self, key: str, value: Any, where: str = "") -> float:
        """Return ``value`` as float or raise ``ValueError`` naming ``key`` and the range."""
        prefix = f"{where}: " if where else ""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{prefix}{key} must be a number ({self.unit}), got {value!r}")
        value = float(value)
        bad = not math.isfinite(value)
        if self.low is not None:
            bad |= value <= self.low if self.low_open else value < self.low
        if self.high is not None:
            bad |= value > self.high
        if bad:
            lo = "-inf" if self.low is None else f"{self.low:g}"
            hi = "inf" if self.high is None else f"{self.high:g}"
            bracket = "(" if self.low_open or self.low is None else "["
            close = ")" if self.high is None else "]"
            raise ValueError(f"{prefix}{key}={value:g} is outside the allowed range "
                             f"{bracket}{lo}, {hi}{close} ({self.unit}): {self.description}")
        return value


def _p(unit, low, high=None, low_open=True, description=""):
    return ParameterSpec(unit, low, high, low_open, description)


#: Every numeric parameter of a record.
PARAMETERS: dict[str, ParameterSpec] = {
    # operating point
    "omega": _p("rad/s", 0.0, 1e5, description="spin speed"),
    # rotor (physics.md 1)
    "m1": _p("kg", 0.0, description="lumped journal mass per end"),
    "m2": _p("kg", 0.0, description="disk mass"),
    "k0": _p("N/m", 0.0, description="shaft bending stiffness at the disk"),
    "c1": _p("N s/m", 0.0, low_open=False, description="journal damping"),
    "c2": _p("N s/m", 0.0, low_open=False, description="disk damping"),
    "gravity": _p("m/s^2", 0.0, 100.0, low_open=False, description="gravitational acceleration"),
    "shaft_radius": _p("m", 0.0, description="shaft radius at the crack"),
    "span": _p("m", 0.0, description="bearing span"),
    "poisson": _p("-", 0.0, 0.49, low_open=False, description="Poisson's ratio of the shaft"),
    "disk_radius": _p("m", 0.0, description="disk radius"),
    # bearings (physics.md 2 and 11)
    "bearing_radius": _p("m", 0.0, description="journal bearing radius R"),
    "bearing_length": _p("m", 0.0, description="journal bearing length L"),
    "bearing_clearance": _p("m", 0.0, description="journal bearing radial clearance c"),
    "bearing_viscosity": _p("Pa s", 0.0, description="lubricant dynamic viscosity"),
    "support_kx": _p("N/m", 0.0, description="linear support stiffness, horizontal, per bearing"),
    "support_ky": _p("N/m", 0.0, description="linear support stiffness, vertical, per bearing"),
    "support_c": _p("N s/m", 0.0, low_open=False, description="linear support damping"),
    "housing_mass": _p("kg", 0.0, description="bearing housing mass (looseness DOF)"),
    "housing_stiffness": _p("N/m", 0.0, description="bolted housing-to-base stiffness k_b"),
    "housing_damping": _p("N s/m", 0.0, low_open=False, description="housing-to-base damping"),
    # unbalance
    "unbalance_e": _p("m", 0.0, 0.01, low_open=False, description="mass-centre eccentricity"),
    "unbalance_phase": _p("rad", None, None, description="unbalance angle at t = 0"),
    # crack (physics.md 3)
    "crack_depth": _p("a/R", 0.0, 1.0, low_open=False, description="crack depth ratio (0: none)"),
    "crack_beta": _p("rad", None, None, description="crack angle from the unbalance"),
    "crack_terms": _p("-", 1.0, 200.0, low_open=False, description="switching series terms"),
    "crack_exponent": _p("-", 0.0, 10.0, description="shape exponent of the breathing function"),
    # rub (physics.md 4)
    "rub_clearance": _p("m", 0.0, description="disk-stator radial clearance"),
    "rub_stiffness": _p("N/m", 0.0, description="stator contact stiffness k_c"),
    "rub_friction": _p("-", 0.0, 2.0, low_open=False, description="Coulomb friction coefficient"),
    "rub_radius": _p("m", 0.0, description="rub surface radius"),
    "rub_damping": _p("N s/m", 0.0, low_open=False, description="contact damping"),
    "rub_width_ratio": _p("-", 0.0, 1.0,
                          description="contact ramp width / clearance, at most rub.RUB_RAMP_M"),
    "rub_vs": _p("-", 0.0, 1.0, description="friction tanh width, fraction of omega * rub_radius"),
    "rub_xs": _p("m", None, None, description="stator centre, horizontal"),
    "rub_ys": _p("m", None, None, description="stator centre, vertical"),
    # looseness (physics.md 5.1)
    "loose_kappa": _p("-", 0.0, 1.0, description="housing stiffness ratio while lifted"),
    "loose_gap": _p("m", 0.0, description="lift before the bolt head stops the housing"),
    "loose_width": _p("m", 0.0, description="smoothing width of the pedestal law"),
    # fluid (physics.md 6)
    "fluid_density": _p("kg/m^3", 0.0, description="liquid density"),
    "fluid_viscosity": _p("m^2/s", 0.0, description="liquid kinematic viscosity"),
    "fluid_inner_radius": _p("m", 0.0, description="radius of the immersed rotor section"),
    "fluid_outer_radius": _p("m", 0.0, description="radius of the fluid container"),
    "fluid_length": _p("m", 0.0, description="immersed length"),
    "fluid_swirl": _p("-", 0.0, 1.0, low_open=False, description="fluid swirl ratio lambda"),
    "fluid_scale": _p("-", 0.0, 100.0, description="factor on added mass and damping (1: physics)"),
    # limits and integration (physics.md 2.4, 4.3, 8)
    "eccentricity_limit": _p("-", 0.0, 1.0, description="flag above this bearing eccentricity"),
    "dry_whip_penetration_ratio": _p("-", 0.0, description="flag above penetration / clearance"),
    "divergence_limit": _p("m", 0.0, description="flag divergence above this disk displacement"),
    "steps_per_rev": _p("-", 8.0, 1e5, low_open=False, description="min RK4 steps per rev"),
    "max_dt": _p("s", 0.0, 1e-2, description="largest RK4 step for the model"),
    "oil_film_max_dt": _p("s", 0.0, 1e-2, description="largest RK4 step, oil film"),
    "transient_s": _p("s", 0.0, 600.0, low_open=False, description="discarded start"),
}

#: Categorical parameters and their allowed values.
CHOICES: dict[str, tuple[str, ...]] = {
    "bearing_type": ("oil_film", "linear"),
    "crack_model": ("cosine", "switching"),
    "crack_reference": ("weight", "response"),
}

#: Fault switches (booleans) of a record.
SWITCHES = ("rub", "looseness", "fluid")


def validate_record(values: dict[str, Any], where: str = "") -> dict[str, Any]:
    """Check a flat record mapping; returns a new dict with floats for numeric keys.

    Raises ``ValueError`` with one line naming the first bad key.
    """
    prefix = f"{where}: " if where else ""
    out: dict[str, Any] = {}
    for key, value in values.items():
        if key in PARAMETERS:
            out[key] = PARAMETERS[key].check(key, value, where)
        elif key in CHOICES:
            if value not in CHOICES[key]:
                raise ValueError(f"{prefix}{key}={value!r} is not one of "
                                 f"{', '.join(CHOICES[key])}")
            out[key] = value
        elif key in SWITCHES:
            if not isinstance(value, bool):
                raise ValueError(f"{prefix}{key} must be true or false, got {value!r}")
            out[key] = value
        elif key in ("preset", "fluid_name"):
            out[key] = str(value)
        else:
            raise ValueError(f"{prefix}unknown parameter {key!r}; valid: "
                             f"{', '.join(sorted([*PARAMETERS, *CHOICES, *SWITCHES]))}")
    if out.get("bearing_type") == "linear" and out.get("housing_stiffness", math.inf) <= out.get(
            "support_ky", 0.0):
        raise ValueError(f"{prefix}housing_stiffness must exceed support_ky (the bearing and "
                         "the housing are springs in series that make the vertical support)")
    if out.get("fluid") and out.get("fluid_outer_radius", math.inf) <= out.get(
            "fluid_inner_radius", 0.0):
        raise ValueError(f"{prefix}fluid_outer_radius must exceed fluid_inner_radius")
    return out
