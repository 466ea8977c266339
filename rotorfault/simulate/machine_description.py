"""Machine descriptions: what a real rotor is (the data of ``shared/machine.md``).

A machine description says what a real rotor is, the way its drawing and rotordynamics report
give it: shaft sections, disks, bearings (linear or short oil film) with optional pedestals,
probes, the operating range and the faults that may be generated.
:func:`~rotorfault.simulate.machine_file.load_machine` reads and checks the whole file before
any work; every problem is a :class:`MachineError` whose message is one line naming the
key (``disk[1].position``), the value and what is allowed.

Units are SI except speeds, which are in rpm as plants state them.  A range ``[lo, hi]`` is
kept as a tuple ``(lo, hi)``; a single number ``v`` becomes ``(v, v)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

#: Liquids a disk can run in (``air`` means dry); ``simulate.fluid.FLUIDS`` has their data.
MEDIA = ("air", "water", "oil")
BEARING_TYPES = ("linear", "oil_film")

class MachineError(ValueError):
    """A machine description that cannot be used; the message is one line naming the key."""


@dataclass(frozen=True)
class Material:
    """Shaft material: Young's modulus (Pa), shear modulus (Pa), density (kg/m^3)."""

    youngs_modulus: float
    shear_modulus: float
    density: float

    @property
    def poisson(self) -> float:
        """Poisson's ratio ``E / (2 G) - 1``."""
        return self.youngs_modulus / (2.0 * self.shear_modulus) - 1.0


@dataclass(frozen=True)
class ShaftSection:
    """A uniform shaft section, in order from the left end (m)."""

    start: float
    length: float
    outer_diameter: float
    inner_diameter: float = 0.0
    elements: int | None = None

    @property
    def end(self) -> float:
        return self.start + self.length


@dataclass(frozen=True)
class Disk:
    """A rigid disk: mass (kg), polar and diametral inertia (kg m^2), radius (m, optional)."""

    name: str
    position: float
    mass: float
    polar_inertia: float
    diametral_inertia: float
    radius: float | None = None


@dataclass(frozen=True)
class Pedestal:
    """Pedestal between a bearing and the ground: mass (kg), stiffness (N/m), damping (N s/m)."""

    mass: float
    kx: float
    ky: float
    cx: float = 0.0
    cy: float = 0.0


@dataclass(frozen=True)
class Bearing:
    """A bearing at ``position``: linear coefficients, or a short oil film (physics.md 2).

    ``stiffness`` and ``damping`` are 2x2 tuples ``((kxx, kxy), (kyx, kyy))``: the force on
    the journal is ``-K d - C v`` with ``d`` the journal relative to the pedestal (or ground).
    """

    name: str
    position: float
    type: str = "linear"
    stiffness: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))
    damping: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))
    radius: float | None = None
    length: float | None = None
    clearance: float | None = None
    viscosity: float | None = None
    pedestal: Pedestal | None = None


@dataclass(frozen=True)
class Probe:
    """An x/y proximity probe pair at an axial position (m)."""

    name: str
    position: float


@dataclass(frozen=True)
class Operation:
    """Operating range: record speeds (rpm), ISO 21940-11 balance grade (mm/s) and its speed."""

    speed_rpm: tuple[float, float]
    max_service_rpm: float
    balance_grade: float = 6.3
    gravity: bool = True


@dataclass(frozen=True)
class UnbalanceFault:
    planes: tuple[str, ...]


@dataclass(frozen=True)
class CrackFault:
    position: tuple[float, float]
    depth: tuple[float, float]


@dataclass(frozen=True)
class RubFault:
    """Rub at a disk (``at`` a disk name) or at an axial position (``at`` in m)."""

    at: str | float
    stiffness: tuple[float, float]
    friction: tuple[float, float]
    orbit_cut: tuple[float, float] | None = None
    clearance: tuple[float, float] | None = None


@dataclass(frozen=True)
class LoosenessFault:
    bearing: str
    gap: tuple[float, float]


@dataclass(frozen=True)
class FluidFault:
    media: tuple[str, ...]
    disks: tuple[str, ...]
    annulus_outer_radius: float
    annulus_length: float


@dataclass(frozen=True)
class Faults:
    """The fault tables of the description; ``None`` where a table is left out."""

    unbalance: UnbalanceFault | None = None
    crack: CrackFault | None = None
    rub: RubFault | None = None
    looseness: LoosenessFault | None = None
    fluid: FluidFault | None = None

    @property
    def labels(self) -> tuple[str, ...]:
        """Fault labels this machine's model reports, in the package's label order."""
        return tuple(name for name in ("unbalance", "crack", "rub", "looseness")
                     if getattr(self, name) is not None)


@dataclass(frozen=True)
class MachineDescription:
    """A validated machine description (see :func:`~.machine_file.load_machine`)."""

    name: str
    material: Material
    shaft: tuple[ShaftSection, ...]
    disks: tuple[Disk, ...]
    bearings: tuple[Bearing, ...]
    probes: tuple[Probe, ...]
    operation: Operation
    faults: Faults
    shaft_damping: tuple[float, float] = (0.0, 0.0)
    source_hash: str = field(default="", compare=False)
    source_text: str = field(default="", compare=False, repr=False)

    @property
    def length(self) -> float:
        """Shaft length (m)."""
        return self.shaft[-1].end

    @property
    def mass(self) -> float:
        """Rotor mass, shaft plus disks (kg); pedestals are not part of the rotor."""
        rho = self.material.density
        shaft = sum(rho * math.pi / 4.0 * (s.outer_diameter**2 - s.inner_diameter**2)
                    * s.length for s in self.shaft)
        return shaft + sum(d.mass for d in self.disks)

    def disk(self, name: str) -> Disk:
        for d in self.disks:
            if d.name == name:
                return d
        raise KeyError(name)

    def bearing(self, name: str) -> Bearing:
        for b in self.bearings:
            if b.name == name:
                return b
        raise KeyError(name)

    def shaft_section_at(self, position: float) -> ShaftSection:
        """The section holding ``position`` (the left one at a boundary)."""
        for s in self.shaft:
            if position <= s.end + 1e-12:
                return s
        return self.shaft[-1]

    def permissible_unbalance(self) -> float:
        """ISO 21940-11 permissible residual unbalance ``U_per = G M / Omega_max`` (kg m)."""
        omega_max = self.operation.max_service_rpm * 2.0 * math.pi / 60.0
        return self.operation.balance_grade * 1e-3 * self.mass / omega_max
