"""Reading machine description files (TOML, ``shared/machine.md``) with validation.

Everything is checked before any work: a missing, unknown or contradictory key (a disk outside
the shaft, a probe at no shaft position, a looseness bearing without a pedestal, a range with
lo > hi, a negative mass) or a physically absurd value (a unit slip such as a diameter of 50
meant as 50 mm) is a :class:`~.machine_description.MachineError` of one line naming the key.
"""

from __future__ import annotations

import hashlib
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from .machine_description import (
    BEARING_TYPES,
    MEDIA,
    Bearing,
    CrackFault,
    Disk,
    Faults,
    FluidFault,
    LoosenessFault,
    MachineDescription,
    MachineError,
    Material,
    Operation,
    Pedestal,
    Probe,
    RubFault,
    ShaftSection,
    UnbalanceFault,
)

# Plausibility bounds that catch unit slips (a diameter of 50 meant as 50 mm) without
# rejecting any real machine.
_MAX_LENGTH_M = 50.0
_MAX_DIAMETER_M = 3.0
_MIN_DIAMETER_M = 1e-3
_MAX_DISK_MASS_KG = 2e5
_MODULUS_RANGE_PA = (1e9, 1e12)
_DENSITY_RANGE = (500.0, 25_000.0)
_MAX_SPEED_RPM = 2e5
_MAX_STIFFNESS = 1e13
_MAX_DAMPING = 1e10



class _Reader:
    """Typed access to one TOML table that names the key in every error."""

    def __init__(self, table: Any, where: str) -> None:
        if not isinstance(table, dict):
            raise MachineError(f"{where} must be a table, got {type(table).__name__}")
        self.table = table
        self.where = where
        self.used: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.where}.{name}" if self.where else name

    def has(self, name: str) -> bool:
        return name in self.table

    def raw(self, name: str, default: Any = ...) -> Any:
        self.used.add(name)
        if name not in self.table:
            if default is ...:
                raise MachineError(f"{self.key(name)} is missing")
            return default
        return self.table[name]

    def number(self, name: str, default: Any = ..., *, low: float | None = 0.0,
               high: float | None = None, low_open: bool = True, unit: str = "") -> Any:
        value = self.raw(name, default)
        if value is default and default is not ...:
            return value
        return _check_number(self.key(name), value, low, high, low_open, unit)

    def text(self, name: str, default: Any = ...) -> Any:
        value = self.raw(name, default)
        if value is default and default is not ...:
            return value
        if not isinstance(value, str) or not value.strip():
            raise MachineError(f"{self.key(name)} must be a non-empty string, got {value!r}")
        return value.strip()

    def span(self, name: str, default: Any = ..., *, low: float | None = 0.0,
             high: float | None = None, low_open: bool = True, unit: str = "") -> Any:
        """A single number ``v`` -> ``(v, v)``, or a range ``[lo, hi]`` with ``lo <= hi``."""
        value = self.raw(name, default)
        if value is default and default is not ...:
            return value
        key = self.key(name)
        if isinstance(value, list):
            if len(value) != 2:
                raise MachineError(f"{key} must be a number or a range [lo, hi], got {value!r}")
            lo = _check_number(f"{key}[0]", value[0], low, high, low_open, unit)
            hi = _check_number(f"{key}[1]", value[1], low, high, low_open, unit)
            if lo > hi:
                raise MachineError(f"{key} = [{lo:g}, {hi:g}] has lo > hi")
            return (lo, hi)
        v = _check_number(key, value, low, high, low_open, unit)
        return (v, v)

    def names(self, name: str, default: Any = ...) -> Any:
        value = self.raw(name, default)
        if value is default and default is not ...:
            return value
        if (not isinstance(value, list) or not value
                or not all(isinstance(v, str) and v for v in value)):
            raise MachineError(f"{self.key(name)} must be a non-empty list of names, "
                               f"got {value!r}")
        if len(set(value)) != len(value):
            raise MachineError(f"{self.key(name)} names an entry twice: {value!r}")
        return tuple(value)

    def finish(self) -> None:
        unknown = sorted(set(self.table) - self.used)
        if unknown:
            raise MachineError(f"{self.key(unknown[0])} is not a known key "
                               f"(known here: {', '.join(sorted(self.used))})")


def _check_number(key: str, value: Any, low: float | None, high: float | None,
                  low_open: bool, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise MachineError(f"{key} must be a number{f' ({unit})' if unit else ''}, "
                           f"got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise MachineError(f"{key} must be finite, got {value!r}")
    if low is not None and (v < low or (low_open and v == low)):
        rel = ">" if low_open else ">="
        raise MachineError(f"{key} = {v:g} must be {rel} {low:g}{f' {unit}' if unit else ''}")
    if high is not None and v > high:
        raise MachineError(f"{key} = {v:g} must be <= {high:g}{f' {unit}' if unit else ''} "
                           "(check the units: SI, metres and kilograms)")
    return v


def _entries(doc: dict[str, Any], name: str, *, required: bool) -> list[Any]:
    value = doc.get(name)
    if value is None:
        if required:
            raise MachineError(f"[[{name}]] is missing: the description needs at least one")
        return []
    if not isinstance(value, list):
        raise MachineError(f"{name} must be an array of tables ([[{name}]])")
    return value


def _read_material(doc: dict[str, Any]) -> Material:
    r = _Reader(doc.get("material", None) if "material" in doc else _missing("[material]"),
                "material")
    e = r.number("youngs_modulus", low=_MODULUS_RANGE_PA[0], high=_MODULUS_RANGE_PA[1],
                 low_open=False, unit="Pa")
    rho = r.number("density", low=_DENSITY_RANGE[0], high=_DENSITY_RANGE[1], low_open=False,
                   unit="kg/m^3")
    if r.has("shear_modulus") and r.has("poisson"):
        raise MachineError("material: give shear_modulus or poisson, not both")
    if r.has("shear_modulus"):
        g = r.number("shear_modulus", low=_MODULUS_RANGE_PA[0] / 3, high=_MODULUS_RANGE_PA[1],
                     low_open=False, unit="Pa")
        nu = e / (2.0 * g) - 1.0
        if not -0.5 < nu < 0.5:
            raise MachineError(f"material.shear_modulus = {g:g} Pa gives Poisson's ratio "
                               f"{nu:.3f} from youngs_modulus; it must lie in (-0.5, 0.5)")
    else:
        nu = r.number("poisson", 0.3, low=-0.5, high=0.4999)
        g = e / (2.0 * (1.0 + nu))
    r.finish()
    return Material(e, g, rho)


def _missing(what: str) -> Any:
    raise MachineError(f"{what} is missing")


def _read_shaft(doc: dict[str, Any]) -> tuple[ShaftSection, ...]:
    sections = []
    start = 0.0
    for i, entry in enumerate(_entries(doc, "shaft", required=True)):
        r = _Reader(entry, f"shaft[{i}]")
        length = r.number("length", high=_MAX_LENGTH_M, unit="m")
        od = r.number("outer_diameter", low=_MIN_DIAMETER_M, high=_MAX_DIAMETER_M,
                      low_open=False, unit="m")
        inner = r.number("inner_diameter", 0.0, low=0.0, low_open=False, unit="m")
        if inner >= od:
            raise MachineError(f"shaft[{i}].inner_diameter = {inner:g} m must be less than "
                               f"outer_diameter = {od:g} m")
        elements = r.raw("elements", None)
        if elements is not None and (isinstance(elements, bool) or not isinstance(elements, int)
                                     or not 1 <= elements <= 500):
            raise MachineError(f"shaft[{i}].elements must be an integer in [1, 500], "
                               f"got {elements!r}")
        r.finish()
        sections.append(ShaftSection(start, length, od, inner, elements))
        start += length
    if start > _MAX_LENGTH_M:
        raise MachineError(f"shaft: total length {start:g} m exceeds {_MAX_LENGTH_M:g} m "
                           "(check the units: metres)")
    return tuple(sections)


def _position(r: _Reader, length: float, name: str = "position") -> float:
    pos = r.number(name, low=None, unit="m")
    if not -1e-12 <= pos <= length + 1e-12:
        raise MachineError(f"{r.key(name)} = {pos:g} m lies outside the shaft "
                           f"(0 to {length:g} m)")
    return min(max(pos, 0.0), length)


def _unique_name(r: _Reader, seen: set[str], kind: str) -> str:
    name = r.text("name")
    if name in seen:
        raise MachineError(f"{r.key('name')} = {name!r}: two {kind}s have this name")
    seen.add(name)
    return name


def _read_disks(doc: dict[str, Any], shaft: tuple[ShaftSection, ...]) -> tuple[Disk, ...]:
    length = shaft[-1].end
    disks, seen = [], set()
    for i, entry in enumerate(_entries(doc, "disk", required=False)):
        r = _Reader(entry, f"disk[{i}]")
        name = _unique_name(r, seen, "disk")
        pos = _position(r, length)
        mass = r.number("mass", high=_MAX_DISK_MASS_KG, unit="kg")
        ip = r.number("polar_inertia", low=0.0, low_open=False, unit="kg m^2")
        idi = r.number("diametral_inertia", low=0.0, low_open=False, unit="kg m^2")
        radius = r.number("radius", None, high=_MAX_DIAMETER_M, unit="m")
        r.finish()
        if ip > 2.0 * idi * (1.0 + 1e-6) + 1e-12:
            raise MachineError(f"disk[{i}].polar_inertia = {ip:g} exceeds twice "
                               f"diametral_inertia = {idi:g} kg m^2, which no rigid body can "
                               "have (perpendicular-axis theorem)")
        if radius is not None:
            shaft_r = 0.5 * _section_at(shaft, pos).outer_diameter
            if radius < shaft_r:
                raise MachineError(f"disk[{i}].radius = {radius:g} m is smaller than the "
                                   f"shaft radius {shaft_r:g} m there")
            if ip > mass * radius**2 * (1.0 + 1e-6):
                raise MachineError(f"disk[{i}].polar_inertia = {ip:g} kg m^2 exceeds "
                                   f"mass * radius^2 = {mass * radius**2:g}: the mass cannot "
                                   "lie inside the radius")
        disks.append(Disk(name, pos, mass, ip, idi, radius))
    return tuple(disks)


def _section_at(shaft: tuple[ShaftSection, ...], pos: float) -> ShaftSection:
    for s in shaft:
        if pos <= s.end + 1e-12:
            return s
    return shaft[-1]


def _coefficients(r: _Reader, prefix: str, unit: str, high: float
                  ) -> tuple[tuple[float, float], tuple[float, float]]:
    xx = r.number(f"{prefix}xx", 0.0, low=0.0, low_open=False, high=high, unit=unit)
    yy = r.number(f"{prefix}yy", xx, low=0.0, low_open=False, high=high, unit=unit)
    xy = r.number(f"{prefix}xy", 0.0, low=-high, low_open=False, high=high, unit=unit)
    yx = r.number(f"{prefix}yx", 0.0, low=-high, low_open=False, high=high, unit=unit)
    return ((xx, xy), (yx, yy))


def _read_pedestal(entry: Any, where: str) -> Pedestal:
    r = _Reader(entry, where)
    mass = r.number("mass", high=1e6, unit="kg")
    kx = r.number("kx", high=_MAX_STIFFNESS, unit="N/m")
    ky = r.number("ky", kx, high=_MAX_STIFFNESS, unit="N/m")
    cx = r.number("cx", 0.0, low=0.0, low_open=False, high=_MAX_DAMPING, unit="N s/m")
    cy = r.number("cy", cx, low=0.0, low_open=False, high=_MAX_DAMPING, unit="N s/m")
    r.finish()
    return Pedestal(mass, kx, ky, cx, cy)


def _read_bearings(doc: dict[str, Any], shaft: tuple[ShaftSection, ...]
                   ) -> tuple[Bearing, ...]:
    length = shaft[-1].end
    bearings, seen = [], set()
    for i, entry in enumerate(_entries(doc, "bearing", required=True)):
        r = _Reader(entry, f"bearing[{i}]")
        name = _unique_name(r, seen, "bearing")
        pos = _position(r, length)
        kind = r.raw("type", "linear")
        if kind not in BEARING_TYPES:
            raise MachineError(f"bearing[{i}].type = {kind!r} is not one of "
                               f"{', '.join(BEARING_TYPES)}")
        pedestal = (_read_pedestal(r.raw("pedestal"), f"bearing[{i}].pedestal")
                    if r.has("pedestal") else None)
        if kind == "linear":
            k = _coefficients(r, "k", "N/m", _MAX_STIFFNESS)
            c = _coefficients(r, "c", "N s/m", _MAX_DAMPING)
            if k[0][0] <= 0.0 or k[1][1] <= 0.0:
                raise MachineError(f"bearing[{i}]: kxx and kyy must be > 0 for a linear "
                                   "bearing (kxx is missing or zero)")
            r.finish()
            bearings.append(Bearing(name, pos, kind, k, c, pedestal=pedestal))
        else:
            radius = r.number("radius", high=_MAX_DIAMETER_M, unit="m")
            blen = r.number("length", high=_MAX_DIAMETER_M, unit="m")
            clearance = r.number("clearance", high=0.1 * radius, unit="m")
            viscosity = r.number("viscosity", high=10.0, unit="Pa s")
            r.finish()
            shaft_r = 0.5 * _section_at(shaft, pos).outer_diameter
            if abs(radius - shaft_r) > 0.5 * shaft_r:
                raise MachineError(f"bearing[{i}].radius = {radius:g} m does not match the "
                                   f"shaft radius {shaft_r:g} m at the bearing")
            bearings.append(Bearing(name, pos, kind, radius=radius, length=blen,
                                    clearance=clearance, viscosity=viscosity,
                                    pedestal=pedestal))
    if len(bearings) < 2:
        raise MachineError("[[bearing]]: a rotor needs at least two bearings")
    positions = sorted(b.position for b in bearings)
    if any(b - a < 1e-9 for a, b in zip(positions, positions[1:])):
        raise MachineError("[[bearing]]: two bearings sit at the same position")
    return tuple(bearings)


def _read_probes(doc: dict[str, Any], length: float) -> tuple[Probe, ...]:
    probes, seen = [], set()
    for i, entry in enumerate(_entries(doc, "probe", required=True)):
        r = _Reader(entry, f"probe[{i}]")
        name = _unique_name(r, seen, "probe")
        pos = _position(r, length)
        r.finish()
        probes.append(Probe(name, pos))
    return tuple(probes)


def _read_operation(doc: dict[str, Any]) -> Operation:
    r = _Reader(doc["operation"] if "operation" in doc else _missing("[operation]"),
                "operation")
    speeds = r.span("speed_rpm", high=_MAX_SPEED_RPM, unit="rpm")
    max_rpm = r.number("max_service_rpm", high=_MAX_SPEED_RPM, unit="rpm")
    grade = r.number("balance_grade", 6.3, high=4000.0, unit="mm/s")
    gravity = r.raw("gravity", True)
    if not isinstance(gravity, bool):
        raise MachineError(f"operation.gravity must be true or false, got {gravity!r}")
    r.finish()
    return Operation(speeds, max_rpm, grade, gravity)


def _read_faults(doc: dict[str, Any], shaft: tuple[ShaftSection, ...],
                 disks: tuple[Disk, ...], bearings: tuple[Bearing, ...]) -> Faults:
    table = doc.get("faults", {})
    top = _Reader(table, "faults")
    disk_names = [d.name for d in disks]
    length = shaft[-1].end
    unbalance = crack = rub = looseness = fluid = None

    if top.has("unbalance"):
        r = _Reader(top.raw("unbalance"), "faults.unbalance")
        if not disks:
            raise MachineError("faults.unbalance needs at least one [[disk]] to sit on")
        planes = r.names("planes", tuple(disk_names))
        for p in planes:
            if p not in disk_names:
                raise MachineError(f"faults.unbalance.planes names {p!r}, which is not a disk "
                                   f"(disks: {', '.join(disk_names)})")
        r.finish()
        unbalance = UnbalanceFault(planes)

    if top.has("crack"):
        r = _Reader(top.raw("crack"), "faults.crack")
        pos = r.span("position", low=0.0, high=length, low_open=True, unit="m")
        if pos[1] >= length:
            raise MachineError(f"faults.crack.position = {pos[1]:g} m must lie inside the "
                               f"shaft (0 to {length:g} m)")
        depth = r.span("depth", high=0.5, unit="a/D")
        r.finish()
        crack = CrackFault(pos, depth)

    if top.has("rub"):
        r = _Reader(top.raw("rub"), "faults.rub")
        at = r.raw("at")
        if isinstance(at, str):
            if at not in disk_names:
                raise MachineError(f"faults.rub.at = {at!r} is not a disk "
                                   f"(disks: {', '.join(disk_names) or 'none'})")
        else:
            at = _position(r, length, "at")
        stiffness = r.span("stiffness", high=_MAX_STIFFNESS, unit="N/m")
        friction = r.span("friction", low=0.0, high=1.0, low_open=False)
        has_cut, has_clear = r.has("orbit_cut"), r.has("clearance")
        if has_cut == has_clear:
            raise MachineError("faults.rub needs exactly one of orbit_cut and clearance")
        cut = r.span("orbit_cut", None, high=0.99) if has_cut else None
        clearance = r.span("clearance", None, high=0.1, unit="m") if has_clear else None
        r.finish()
        rub = RubFault(at, stiffness, friction, cut, clearance)

    if top.has("looseness"):
        r = _Reader(top.raw("looseness"), "faults.looseness")
        name = r.text("bearing")
        match = [b for b in bearings if b.name == name]
        if not match:
            raise MachineError(f"faults.looseness.bearing = {name!r} is not a bearing "
                               f"(bearings: {', '.join(b.name for b in bearings)})")
        if match[0].pedestal is None:
            raise MachineError(f"faults.looseness.bearing = {name!r} has no "
                               "[bearing.pedestal] to work loose")
        gap = r.span("gap", high=0.01, unit="m")
        r.finish()
        looseness = LoosenessFault(name, gap)

    if top.has("fluid"):
        r = _Reader(top.raw("fluid"), "faults.fluid")
        media = r.names("media", ("air", "water"))
        for m in media:
            if m not in MEDIA:
                raise MachineError(f"faults.fluid.media names {m!r}; known: {', '.join(MEDIA)}")
        names = r.names("disks")
        outer = r.number("annulus_outer_radius", high=_MAX_DIAMETER_M, unit="m")
        flen = r.number("annulus_length", high=_MAX_DIAMETER_M, unit="m")
        r.finish()
        for n in names:
            if n not in disk_names:
                raise MachineError(f"faults.fluid.disks names {n!r}, which is not a disk")
            d = disks[disk_names.index(n)]
            if d.radius is None:
                raise MachineError(f"faults.fluid.disks: disk {n!r} needs a radius to run "
                                   "in an annulus")
            if outer <= d.radius:
                raise MachineError(f"faults.fluid.annulus_outer_radius = {outer:g} m must "
                                   f"exceed the radius {d.radius:g} m of disk {n!r}")
        fluid = FluidFault(media, names, outer, flen)
    top.finish()
    return Faults(unbalance, crack, rub, looseness, fluid)


def parse_machine(text: str, source: str = "<machine>") -> MachineDescription:
    """Parse and validate a machine description from TOML text.

    Parameters
    ----------
    text : str
        The TOML document (``shared/machine.md``).
    source : str
        Shown before every error message (usually the file name).

    Returns
    -------
    MachineDescription

    Raises
    ------
    MachineError
        One line naming the key: not TOML, a missing or unknown key, a value outside its
        physical range (unit slips such as a diameter of 50 m), or a contradiction (a disk
        outside the shaft, a looseness bearing without a pedestal, a range with lo > hi).

    Examples
    --------
    >>> m = parse_machine('''
    ... name = "rig"
    ... [material]
    ... youngs_modulus = 2.1e11
    ... density = 7800
    ... [[shaft]]
    ... length = 1.0
    ... outer_diameter = 0.04
    ... [[bearing]]
    ... name = "a"
    ... position = 0.0
    ... kxx = 1e7
    ... [[bearing]]
    ... name = "b"
    ... position = 1.0
    ... kxx = 1e7
    ... [[probe]]
    ... name = "mid"
    ... position = 0.5
    ... [operation]
    ... speed_rpm = [1000, 3000]
    ... max_service_rpm = 3000
    ... ''')
    >>> m.name, round(m.mass, 2), m.bearings[1].stiffness[1][1]
    ('rig', 9.8, 10000000.0)
    """
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise MachineError(f"{source}: not valid TOML: {exc}") from None
    try:
        top = _Reader(doc, "")
        name = top.text("name")
        for key in ("material", "shaft", "shaft_damping", "disk", "bearing", "probe",
                    "operation", "faults"):
            top.used.add(key)
        top.finish()
        material = _read_material(doc)
        shaft = _read_shaft(doc)
        damping = (0.0, 0.0)
        if "shaft_damping" in doc:
            r = _Reader(doc["shaft_damping"], "shaft_damping")
            damping = (r.number("alpha", 0.0, low=0.0, low_open=False, high=1e4, unit="1/s"),
                       r.number("beta", 0.0, low=0.0, low_open=False, high=1e-1, unit="s"))
            r.finish()
        disks = _read_disks(doc, shaft)
        bearings = _read_bearings(doc, shaft)
        probes = _read_probes(doc, shaft[-1].end)
        operation = _read_operation(doc)
        faults = _read_faults(doc, shaft, disks, bearings)
    except MachineError as exc:
        raise MachineError(f"{source}: {exc}") from None
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
    return MachineDescription(name, material, shaft, disks, bearings, probes, operation,
                              faults, damping, source_hash=digest, source_text=text)


def load_machine(path: str | Path) -> MachineDescription:
    """Read and validate the machine description file ``path`` (see :func:`parse_machine`).

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> path = Path(tempfile.mkdtemp()) / "rig.toml"
    >>> _ = path.write_text('name = "rig"')
    >>> load_machine(path)
    Traceback (most recent call last):
    ...
    rotorfault.simulate.machine_description.MachineError: ...rig.toml: [material] is missing
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise MachineError(f"{path}: no such machine file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise MachineError(f"{path}: cannot be read ({exc})") from None
    return parse_machine(text, source=str(path))


def builtin_machine_names() -> list[str]:
    """Names of the machine descriptions shipped with rotorfault (``simulate/machines``).

    Examples
    --------
    >>> builtin_machine_names()
    ['two_disk_rig']
    """
    folder = resources.files(__package__) / "machines"
    return sorted(f.name.removesuffix(".toml") for f in folder.iterdir()
                  if f.name.endswith(".toml"))


def builtin_machine(name: str = "two_disk_rig") -> MachineDescription:
    """A built-in machine description by name (default: the two-disk rig of machine.md).

    Examples
    --------
    >>> m = builtin_machine()
    >>> m.name, [d.name for d in m.disks], round(m.mass, 2)
    ('two-disk rig', ['disk1', 'disk2'], 109.26)
    """
    names = builtin_machine_names()
    if name not in names:
        raise MachineError(f"unknown built-in machine {name!r}; valid: {', '.join(names)}")
    item = resources.files(__package__) / "machines" / f"{name}.toml"
    return parse_machine(item.read_text(encoding="utf-8"), source=f"built-in {name}")
