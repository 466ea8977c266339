"""Generation config (TOML): parsing and validation before any work is done.

Every key is checked once; a bad value raises :class:`ConfigError` with one line naming the key
and the allowed range.  See ``configs/default.toml`` for the built-in default.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import tomllib
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from .config_values import (
    ConfigError,
    Interval,
    check_choice,
    check_choices,
    check_interval,
    check_keys,
    check_number,
)
from .crack import BREATHING_MODELS, BREATHING_REFERENCES
from .fluid import FLUIDS
from .parameters import CHOICES, PARAMETERS
from .presets import get_preset, preset_names
from .transient_config import (
    TRANSIENT_HIGHEST_ORDER,
    TRANSIENT_KEYS,
    TRANSIENT_PROFILES,
    TransientConfig,
    parse_transient,
)

#: Speed bands by running speed / the record's own first critical speed: ``(low, high, name)``,
#: ``low <= ratio < high``.  The sampler draws each record's band as part of the balanced
#: design; the evaluation breaks its scores down by the same bands.
SPEED_BANDS = ((0.0, 0.8, "below"), (0.8, 1.2, "near"), (1.2, math.inf, "above"))
#: Band names, in speed order.
BAND_NAMES = tuple(name for _, _, name in SPEED_BANDS)


def speed_band(ratio: float) -> str:
    """Name of the speed band a speed ratio (speed / first critical) lies in.

    Examples
    --------
    >>> speed_band(0.5), speed_band(0.8), speed_band(1.19), speed_band(3.0)
    ('below', 'near', 'near', 'above')
    """
    for low, high, name in SPEED_BANDS:
        if low <= ratio < high:
            return name
    raise ValueError(f"speed ratio {ratio!r} lies in no speed band")


def band_limits(name: str) -> tuple[float, float]:
    """``(low, high)`` speed ratios of a band (``low`` inclusive, ``high`` exclusive)."""
    for low, high, band in SPEED_BANDS:
        if band == name:
            return low, high
    raise ValueError(f"unknown speed band {name!r}; valid: {', '.join(BAND_NAMES)}")


@dataclass(frozen=True)
class SpeedRule:
    """Speed range of a preset: ``kind`` is ``ratio`` (to the first critical), ``rpm`` or
    ``rad_s``; ``bands`` are the speed bands (:data:`SPEED_BANDS`) its records are spread
    over, in equal shares (empty: every band the range reaches, see :func:`default_bands`)."""

    kind: str
    interval: Interval
    bands: tuple[str, ...] = ()

    def omega_interval(self, band: str, omega_c: float) -> tuple[float, float] | None:
        """Speeds (rad/s) of this rule inside ``band`` for a rotor whose first critical speed
        is ``omega_c`` (rad/s), or None when the rule does not reach the band.

        Examples
        --------
        >>> rule = SpeedRule("rad_s", Interval(300.0, 1500.0))
        >>> rule.omega_interval("near", 280.0), rule.omega_interval("below", 280.0)
        ((300.0, 336.0), None)
        """
        low, high = band_limits(band)
        scale = {"ratio": omega_c, "rpm": 2 * math.pi / 60, "rad_s": 1.0}[self.kind]
        a, b = self.interval.low * scale, self.interval.high * scale
        lo, hi = max(a, low * omega_c), min(b, high * omega_c)
        if lo < hi or (a == b and low * omega_c <= a < high * omega_c):
            return lo, hi
        return None


@dataclass(frozen=True)
class GenerationConfig:
    """Validated scenario-sampling config of a generated dataset."""

    name: str = "default"
    seed: int = 0
    n_records: int = 320
    shard_size: int = 64
    presets: tuple[str, ...] = ("lab", "seed001")
    balanced: bool = True
    max_attempts: int = 8
    duration_s: float = 1.0
    fs_hz: float = 10_000.0
    speed: dict[str, SpeedRule] = field(default_factory=dict)
    randomise: dict[str, Interval] = field(default_factory=dict)
    overrides: dict[str, Any] = field(default_factory=dict)
    unbalance_healthy_grade: Interval = Interval(0.4, 6.3, True)
    unbalance_fault_grade: Interval = Interval(16.0, 63.0, True)
    max_unbalance_e: float = 150e-6
    crack_depth: Interval = Interval(0.3, 0.8)
    crack_beta: Interval = Interval(0.0, 2 * math.pi)
    crack_model: str | tuple[str, ...] = "cosine"
    crack_reference: str = "response"
    rub_clearance_ratio: Interval = Interval(0.3, 0.9)
    rub_stiffness_factor: Interval = Interval(0.5, 2.0, True)
    rub_friction: Interval = Interval(0.05, 0.15)
    loose_kappa: Interval = Interval(0.05, 0.3)
    loose_gap: Interval = Interval(10e-6, 50e-6)
    loose_min_lift_ratio: float = 1.2
    liquids: tuple[str, ...] = ("water", "oil")
    fluid_swirl: Interval = Interval(0.3, 0.5)
    transient: TransientConfig | None = None

    @property
    def n_samples(self) -> int:
        """Samples per record (a transient dataset: of the ramp)."""
        if self.transient is not None:
            return int(round(self.transient.ramp_s * self.transient.fs_hz))
        return int(round(self.duration_s * self.fs_hz))

    @property
    def sample_rate(self) -> float:
        """Sample rate of the stored records (Hz; a transient dataset: ``transient.fs_hz``)."""
        return self.fs_hz if self.transient is None else self.transient.fs_hz

    def speed_rule(self, preset: str) -> SpeedRule:
        """Speed rule of ``preset`` (its own, else the default ``*`` rule)."""
        return self.speed.get(preset, self.speed["*"])

    def base_values(self, preset: str) -> dict[str, Any]:
        """The record values of ``preset`` with the config's overrides (before any
        ``randomise`` factor)."""
        return {**get_preset(preset).values, **self.overrides}

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form (stored with the dataset); a steady config has no ``transient``
        key, so its fingerprint is the one it had before transient datasets existed."""
        out = json.loads(json.dumps(asdict(self), default=str))
        if out.get("transient") is None:
            out.pop("transient", None)
        return out

    def fingerprint(self) -> str:
        """SHA-256 of the canonical JSON form: two configs that generate the same data share it."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()


#: Parameters the sampler draws itself (from the fault and speed sections); configs may not
#: override or randomise them directly.
SAMPLER_OWNED = frozenset({
    "omega", "unbalance_e", "unbalance_phase", "crack_depth", "crack_beta", "rub_clearance",
    "rub_friction", "loose_kappa", "loose_gap", "fluid_density", "fluid_viscosity",
    "fluid_swirl"})

_TOP = {"name", "seed", "n_records", "shard_size", "presets", "balanced", "max_attempts",
        "record", "speed", "randomise", "overrides", "unbalance", "crack", "rub", "looseness",
        "fluid", "transient"}
_SECTIONS = {
    "record": {"duration_s", "fs_hz"},
    "unbalance": {"healthy_grade_mm_s", "fault_grade_mm_s", "max_eccentricity_um"},
    "crack": {"depth", "beta_deg", "model", "reference"},
    "rub": {"clearance_ratio", "stiffness_factor", "friction"},
    "looseness": {"kappa", "gap_um", "min_lift_ratio"},
    "fluid": {"liquids", "swirl"},
    "transient": TRANSIENT_KEYS,
}


def _speed(table: Any, where: str) -> SpeedRule:
    if not isinstance(table, dict):
        raise ConfigError(f"{where} must be a table")
    kinds = [k for k in ("ratio", "rpm", "rad_s") if k in table]
    if len(kinds) != 1:
        raise ConfigError(f"{where} needs exactly one of ratio, rpm, rad_s")
    kind = kinds[0]
    interval = check_interval(f"{where}.{kind}", table[kind], 0.0, 1e6, low_open=True)
    bands: tuple[str, ...] = ()
    if "bands" in table:
        raw = table["bands"]
        if not isinstance(raw, list) or not raw or len(set(map(str, raw))) != len(raw):
            raise ConfigError(f"{where}.bands must be a non-empty list of distinct band names "
                              f"({', '.join(BAND_NAMES)})")
        for name in raw:
            if name not in BAND_NAMES:
                raise ConfigError(f"{where}.bands: unknown speed band {name!r}; valid: "
                                  f"{', '.join(BAND_NAMES)}")
            if kind == "ratio" and SpeedRule(kind, interval).omega_interval(name, 1.0) is None:
                lo, hi = band_limits(name)
                raise ConfigError(f"{where}.bands: band {name!r} (speed ratio {lo:g} to "
                                  f"{hi:g}) lies outside {where}.ratio = [{interval.low:g}, "
                                  f"{interval.high:g}]")
        bands = tuple(n for n in BAND_NAMES if n in raw)          # speed order
    return SpeedRule(kind, interval, bands)


def default_bands(rule: SpeedRule, preset: str, overrides: dict[str, Any] | None = None
                  ) -> tuple[str, ...]:
    """Speed bands a rule spreads its records over when the config lists none: those its
    range reaches.  A ratio rule reaches a band its ratio range overlaps; an ``rpm`` or
    ``rad_s`` rule one that the range reaches for the preset's own rotor (``overrides``
    applied, no randomisation)."""
    if rule.kind == "ratio":
        omega_c = 1.0
    else:
        from .build import parameter_row
        from .linear import first_critical_speed

        rec = {**get_preset(preset).values, **(overrides or {}), "omega": 100.0, "rub": False,
               "looseness": False, "fluid": False, "crack_depth": 0.0}
        omega_c = first_critical_speed(parameter_row(rec))
    return tuple(n for n in BAND_NAMES if rule.omega_interval(n, omega_c) is not None)


def parse_config(table: dict[str, Any]) -> GenerationConfig:
    """Validate a config mapping (as read from TOML) into a :class:`GenerationConfig`.

    Raises
    ------
    ConfigError
        One line naming the first bad key and what is allowed.

    Examples
    --------
    >>> cfg = parse_config({"n_records": 64, "presets": ["lab"]})
    >>> cfg.n_records, cfg.presets
    (64, ('lab',))
    >>> parse_config({"crack": {"depth": [0.2, 1.5]}})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rotorfault.simulate.config_values.ConfigError: crack.depth[1]=1.5 is outside ... (0, 1]
    """
    check_keys("", table, _TOP)
    for sec, allowed in _SECTIONS.items():
        if sec in table:
            if not isinstance(table[sec], dict):
                raise ConfigError(f"{sec} must be a table")
            check_keys(f"{sec}.", table[sec], allowed)
    kw: dict[str, Any] = {}
    if "name" in table:
        if not isinstance(table["name"], str) or not table["name"].strip():
            raise ConfigError("name must be a non-empty string")
        kw["name"] = table["name"]
    if "seed" in table:
        kw["seed"] = check_number("seed", table["seed"], 0, 2**63 - 1, integer=True)
    if "n_records" in table:
        kw["n_records"] = check_number("n_records", table["n_records"], 1, 10**8, integer=True)
    if "shard_size" in table:
        kw["shard_size"] = check_number("shard_size", table["shard_size"], 1, 10**6, integer=True)
    if "max_attempts" in table:
        kw["max_attempts"] = check_number("max_attempts", table["max_attempts"], 1, 100,
                                          integer=True)
    if "balanced" in table:
        if not isinstance(table["balanced"], bool):
            raise ConfigError("balanced must be true or false")
        kw["balanced"] = table["balanced"]
    presets = table.get("presets", list(GenerationConfig.presets))
    if not isinstance(presets, list) or not presets:
        raise ConfigError("presets must be a non-empty list of preset names")
    for name in presets:
        if name not in preset_names():
            raise ConfigError(f"presets: unknown preset {name!r}; valid: "
                              f"{', '.join(preset_names())}")
    kw["presets"] = tuple(presets)
    rec = table.get("record", {})
    if "duration_s" in rec:
        kw["duration_s"] = check_number("record.duration_s", rec["duration_s"], 0.0, 600.0,
                                        low_open=True)
    if "fs_hz" in rec:
        kw["fs_hz"] = check_number("record.fs_hz", rec["fs_hz"], 0.0, 1e7, low_open=True)

    speed_table = table.get("speed", {"ratio": [0.3, 2.2]})
    if not isinstance(speed_table, dict):
        raise ConfigError("speed must be a table")
    nested = {k: v for k, v in speed_table.items() if isinstance(v, dict)}
    flat = {k: v for k, v in speed_table.items() if not isinstance(v, dict)}
    check_keys("speed.", flat, {"ratio", "rpm", "rad_s", "bands"})
    if set(flat) == {"bands"}:
        flat = {**flat, "ratio": [0.3, 2.2]}
    speed = {"*": _speed(flat or {"ratio": [0.3, 2.2]}, "speed")}
    for name, sub in nested.items():
        if name not in preset_names():
            raise ConfigError(f"speed.{name}: unknown preset; valid: {', '.join(preset_names())}")
        check_keys(f"speed.{name}.", sub, {"ratio", "rpm", "rad_s", "bands"})
        speed[name] = _speed(sub, f"speed.{name}")
    kw["speed"] = speed

    randomise = {}
    for key, value in table.get("randomise", {}).items():
        if key not in PARAMETERS or key in SAMPLER_OWNED:
            raise ConfigError(f"randomise: {key!r} cannot be randomised here"
                              + (" (the sampler draws it from its own section)"
                                 if key in SAMPLER_OWNED else
                                 f"; valid: {', '.join(sorted(set(PARAMETERS) - SAMPLER_OWNED))}"))
        randomise[key] = check_interval(f"randomise.{key}", value, 0.0, 100.0, log=True)
    kw["randomise"] = randomise
    overrides: dict[str, Any] = {}
    for key, value in table.get("overrides", {}).items():
        if key in SAMPLER_OWNED:
            raise ConfigError(f"overrides: {key!r} is drawn by the sampler; set its range in "
                              "the [speed], [unbalance], [crack], [rub], [looseness] or [fluid] "
                              "section instead")
        if key in CHOICES:
            if value not in CHOICES[key]:
                raise ConfigError(f"overrides.{key}={value!r} is not one of "
                                  f"{', '.join(CHOICES[key])}")
            overrides[key] = value
            continue
        if key not in PARAMETERS:
            valid = sorted([*CHOICES, *(set(PARAMETERS) - SAMPLER_OWNED)])
            raise ConfigError(f"overrides: unknown parameter {key!r}; valid: {', '.join(valid)}")
        try:
            overrides[key] = PARAMETERS[key].check(f"overrides.{key}", value)
        except ValueError as exc:
            raise ConfigError(str(exc)) from None
    kw["overrides"] = overrides

    unb = table.get("unbalance", {})
    if "healthy_grade_mm_s" in unb:
        kw["unbalance_healthy_grade"] = check_interval(
            "unbalance.healthy_grade_mm_s", unb["healthy_grade_mm_s"], 0.0, 1e4, log=True)
    if "fault_grade_mm_s" in unb:
        kw["unbalance_fault_grade"] = check_interval("unbalance.fault_grade_mm_s",
                                                     unb["fault_grade_mm_s"], 0.0, 1e4, log=True)
    if "max_eccentricity_um" in unb:
        kw["max_unbalance_e"] = 1e-6 * check_number("unbalance.max_eccentricity_um",
                                                     unb["max_eccentricity_um"], 0.0, 1e4,
                                                     low_open=True)
    healthy = kw.get("unbalance_healthy_grade", GenerationConfig.unbalance_healthy_grade)
    fault = kw.get("unbalance_fault_grade", GenerationConfig.unbalance_fault_grade)
    if healthy.high >= fault.low:
        raise ConfigError("unbalance.healthy_grade_mm_s must lie below fault_grade_mm_s "
                          f"(got healthy up to {healthy.high:g}, fault from {fault.low:g})")
    crack = table.get("crack", {})
    if "depth" in crack:
        kw["crack_depth"] = check_interval("crack.depth", crack["depth"], 0.0, 1.0, low_open=True)
    if "beta_deg" in crack:
        kw["crack_beta"] = check_interval("crack.beta_deg", crack["beta_deg"], -720.0, 720.0,
                                          scale=math.pi / 180.0)
    if "model" in crack:                        # a list: each cracked record draws one
        kw["crack_model"] = check_choices("crack.model", crack["model"], BREATHING_MODELS)
    if "reference" in crack:
        kw["crack_reference"] = check_choice("crack.reference", crack["reference"],
                                             BREATHING_REFERENCES)
    rub = table.get("rub", {})
    if "clearance_ratio" in rub:
        kw["rub_clearance_ratio"] = check_interval("rub.clearance_ratio", rub["clearance_ratio"],
                                                   0.0, 1.0, low_open=True)
    if "stiffness_factor" in rub:
        kw["rub_stiffness_factor"] = check_interval("rub.stiffness_factor", rub["stiffness_factor"],
                                                    0.0, 100.0, log=True)
    if "friction" in rub:
        kw["rub_friction"] = check_interval("rub.friction", rub["friction"], 0.0, 2.0)
    loose = table.get("looseness", {})
    if "kappa" in loose:
        kw["loose_kappa"] = check_interval("looseness.kappa", loose["kappa"], 0.0, 1.0,
                                           low_open=True)
    if "gap_um" in loose:
        kw["loose_gap"] = check_interval("looseness.gap_um", loose["gap_um"], 0.0, 1e4,
                                         low_open=True, scale=1e-6)
    if "min_lift_ratio" in loose:
        kw["loose_min_lift_ratio"] = check_number("looseness.min_lift_ratio",
                                                  loose["min_lift_ratio"], 0.0, 100.0)
    fl = table.get("fluid", {})
    if "liquids" in fl:
        liquids = fl["liquids"]
        if not isinstance(liquids, list) or not liquids:
            raise ConfigError("fluid.liquids must be a non-empty list")
        for name in liquids:
            if name not in FLUIDS:
                raise ConfigError(f"fluid.liquids: unknown liquid {name!r}; valid: "
                                  f"{', '.join(FLUIDS)}")
        kw["liquids"] = tuple(liquids)
    if "swirl" in fl:
        kw["fluid_swirl"] = check_interval("fluid.swirl", fl["swirl"], 0.0, 1.0)
    if "transient" in table:
        kw["transient"] = parse_transient(table["transient"])
    cfg = GenerationConfig(**kw)
    _check_preset_ranges(cfg)
    _check_sample_rate(cfg)
    return _resolve_bands(cfg)


def _resolve_bands(cfg: GenerationConfig) -> GenerationConfig:
    """Fill in the default bands of the speed rules the presets use (stored with the config,
    so the design is visible in ``dataset.json``).  A shared rule whose default bands differ
    between presets (an ``rpm``/``rad_s`` range) is copied to a rule per preset."""
    speed = dict(cfg.speed)
    shared: dict[str, tuple[str, ...]] = {}
    for preset in cfg.presets:
        key = preset if preset in cfg.speed else "*"
        rule = cfg.speed[key]
        if rule.bands:
            continue
        bands = default_bands(rule, preset, cfg.overrides)     # never empty: bands cover
        if key == "*":                                         # every speed ratio > 0
            shared[preset] = bands
        else:
            speed[key] = dataclasses.replace(rule, bands=bands)
    if len(set(shared.values())) == 1:
        speed["*"] = dataclasses.replace(speed["*"], bands=next(iter(shared.values())))
    else:
        for preset, bands in shared.items():
            speed[preset] = dataclasses.replace(speed["*"], bands=bands)
    return dataclasses.replace(cfg, speed=speed)


def _check_preset_ranges(cfg: GenerationConfig) -> None:
    """Every overridden and randomised value must be valid for every preset used."""
    from .parameters import validate_record

    for preset in cfg.presets:
        base = cfg.base_values(preset)
        for corner in ("low", "high"):
            values = dict(base)
            for key, interval in cfg.randomise.items():
                values[key] = base[key] * getattr(interval, corner)
            try:
                validate_record(values)
            except ValueError as exc:
                which = "randomise" if any(k in str(exc) for k in cfg.randomise) else "overrides"
                raise ConfigError(f"{which} gives an invalid {preset} rotor: {exc}") from None


def _check_sample_rate(cfg: GenerationConfig) -> None:
    from .records import check_sample_rate

    tr = cfg.transient
    for preset in cfg.presets:
        if tr is not None:
            factor = max((iv.high for k, iv in cfg.randomise.items() if k == "k0"), default=1.0)
            m2f = min((iv.low for k, iv in cfg.randomise.items() if k == "m2"), default=1.0)
            top = tr.speed_ratio[1] * get_preset(preset).first_critical_speed * math.sqrt(
                factor / m2f)
            try:
                check_sample_rate(top, tr.fs_hz, TRANSIENT_HIGHEST_ORDER)
            except ValueError as exc:
                raise ConfigError(f"transient.{exc} (preset {preset}, speed ratio "
                                  f"{tr.speed_ratio[1]:g})") from None
        rule = cfg.speed_rule(preset)
        top = rule.interval.high
        if rule.kind == "ratio":
            factor = max((iv.high for k, iv in cfg.randomise.items() if k == "k0"), default=1.0)
            m2f = min((iv.low for k, iv in cfg.randomise.items() if k == "m2"), default=1.0)
            top *= get_preset(preset).first_critical_speed * math.sqrt(factor / m2f)
        elif rule.kind == "rpm":
            top *= 2 * math.pi / 60
        try:
            check_sample_rate(top, cfg.fs_hz)
        except ValueError as exc:
            raise ConfigError(f"record.{exc} (preset {preset})") from None
    if cfg.duration_s * cfg.fs_hz < 16:
        raise ConfigError("record.duration_s * record.fs_hz must give at least 16 samples")


def default_config_path() -> Path:
    """Path of the built-in default config."""
    return Path(str(resources.files(__package__) / "configs" / "default.toml"))


def load_config(path: str | Path | None = None, **overrides: Any) -> GenerationConfig:
    """Read and validate a TOML config (default: the built-in one).

    ``overrides`` replace top-level keys (``n_records``, ``seed``) after reading.

    Examples
    --------
    >>> load_config(n_records=96).n_records
    96
    """
    p = default_config_path() if path is None else Path(path)
    try:
        table = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"config file {p} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config file {p} is not valid TOML: {exc}") from None
    table.update({k: v for k, v in overrides.items() if v is not None})
    return parse_config(table)


__all__ = ["BAND_NAMES", "SAMPLER_OWNED", "SPEED_BANDS", "TRANSIENT_HIGHEST_ORDER",
           "TRANSIENT_PROFILES", "ConfigError", "GenerationConfig", "Interval", "SpeedRule",
           "TransientConfig", "band_limits", "default_bands", "default_config_path",
           "load_config", "parse_config", "parse_transient", "speed_band"]
