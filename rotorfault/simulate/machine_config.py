"""Generation settings of a machine's datasets (the ``[generate]`` table of a machine run
config), validated before any work: one :class:`~.config.ConfigError` line naming the key."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from .config import ConfigError
from .config_values import check_choice, check_choices
from .crack import BREATHING_MODELS, BREATHING_REFERENCES, CRACK_COUPLINGS
from .machine_description import MachineDescription
from .machine_sampling import MachineGenerationConfig

_KEYS = {"n_records", "shard_size", "seed", "balanced", "max_attempts", "record",
         "uncertainty", "unbalance", "looseness", "fluid", "crack"}
_SECTIONS = {
    "record": {"duration_s", "fs_hz", "transient_s"},
    "uncertainty": {"bearing_stiffness", "bearing_damping", "shaft_damping", "disk_mass",
                    "assumed_damping"},
    "unbalance": {"healthy_ratio", "fault_ratio"},
    "looseness": {"kappa"},
    "fluid": {"swirl"},
    "crack": {"model", "reference", "loss_factor", "coupling"},
}


def _int(key: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(f"{key}={value!r} must be an integer >= {low}")
    return value


def _number(key: str, value: Any, low: float, high: float | None = None) -> float:
    if (isinstance(value, bool) or not isinstance(value, int | float)
            or not math.isfinite(value) or value <= low or (high is not None and value > high)):
        top = "" if high is None else f" and <= {high:g}"
        raise ConfigError(f"{key}={value!r} must be a number > {low:g}{top}")
    return float(value)


def _pair(key: str, value: Any, low: float, high: float | None = None) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise ConfigError(f"{key} must be a [low, high] pair, got {value!r}")
    lo, hi = (_number(f"{key}[{i}]", v, low, high) for i, v in enumerate(value))
    if lo > hi:
        raise ConfigError(f"{key}={value!r} has low > high")
    return lo, hi


def _section(raw: dict[str, Any], name: str) -> dict[str, Any]:
    table = raw.get(name, {})
    if not isinstance(table, dict):
        raise ConfigError(f"generate.{name} must be a table")
    unknown = sorted(set(table) - _SECTIONS[name])
    if unknown:
        raise ConfigError(f"generate.{name}: unknown key(s) {', '.join(unknown)}; valid: "
                          f"{', '.join(sorted(_SECTIONS[name]))}")
    return table


def parse_machine_generation(raw: dict[str, Any], machine: MachineDescription, *,
                             name: str = "machine") -> MachineGenerationConfig:
    """A :class:`MachineGenerationConfig` from a ``[generate]`` table and a machine.

    Examples
    --------
    >>> from rotorfault.simulate.machine_file import builtin_machine
    >>> cfg = parse_machine_generation({"n_records": 64, "record": {"fs_hz": 8000.0}},
    ...                                builtin_machine())
    >>> cfg.n_records, cfg.fs_hz, cfg.labels
    (64, 8000.0, ('unbalance', 'crack', 'rub', 'looseness', 'fluid'))
    >>> parse_machine_generation({"uncertainty": {"bearing_stiffness": [1.4, 0.7]}},
    ...                          builtin_machine())  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rotorfault.simulate.config_values.ConfigError: generate.uncertainty.bearing_stiffness...
    """
    if not isinstance(raw, dict):
        raise ConfigError("[generate] must be a table")
    unknown = sorted(set(raw) - _KEYS)
    if unknown:
        raise ConfigError(f"[generate]: unknown key(s) {', '.join(unknown)}; valid: "
                          f"{', '.join(sorted(_KEYS))}")
    cfg = MachineGenerationConfig(machine=machine, name=name)
    out: dict[str, Any] = {}
    for key, low in (("n_records", 1), ("shard_size", 1), ("seed", 0), ("max_attempts", 1)):
        if key in raw:
            out[key] = _int(f"generate.{key}", raw[key], low)
    if "balanced" in raw:
        if not isinstance(raw["balanced"], bool):
            raise ConfigError(f"generate.balanced must be true or false, got {raw['balanced']!r}")
        out["balanced"] = raw["balanced"]
    rec = _section(raw, "record")
    for key in ("duration_s", "fs_hz"):
        if key in rec:
            out[key] = _number(f"generate.record.{key}", rec[key], 0.0)
    if "transient_s" in rec:
        value = rec["transient_s"]
        if isinstance(value, bool) or not isinstance(value, int | float) or not (
                math.isfinite(value) and value >= 0):
            raise ConfigError(f"generate.record.transient_s={value!r} must be a number >= 0")
        out["transient_s"] = float(value)
    unc = _section(raw, "uncertainty")
    for key in sorted(_SECTIONS["uncertainty"]):
        if key in unc:          # factors; assumed_damping is a damping ratio
            top = 0.5 if key == "assumed_damping" else 100.0
            out[key] = _pair(f"generate.uncertainty.{key}", unc[key], 0.0, top)
    unb = _section(raw, "unbalance")
    if "healthy_ratio" in unb:
        out["healthy_unbalance"] = _pair("generate.unbalance.healthy_ratio",
                                         unb["healthy_ratio"], 0.0, 1.0)
    if "fault_ratio" in unb:
        out["fault_unbalance"] = _pair("generate.unbalance.fault_ratio", unb["fault_ratio"],
                                       0.0, 1000.0)
        if out["fault_unbalance"][0] <= 1.0:
            raise ConfigError("generate.unbalance.fault_ratio must lie above 1 (the ISO "
                              "permissible unbalance)")
    loose = _section(raw, "looseness")
    if "kappa" in loose:
        out["loose_kappa"] = _pair("generate.looseness.kappa", loose["kappa"], 0.0, 1.0)
    fluid = _section(raw, "fluid")
    if "swirl" in fluid:
        out["fluid_swirl"] = _pair("generate.fluid.swirl", fluid["swirl"], -1.0, 1.0)
    crack = _section(raw, "crack")
    if "model" in crack:                                         # a list: drawn per record
        out["crack_model"] = check_choices("generate.crack.model", crack["model"],
                                           BREATHING_MODELS)
    if "reference" in crack:
        out["crack_reference"] = check_choice("generate.crack.reference", crack["reference"],
                                              BREATHING_REFERENCES)
    if "loss_factor" in crack:                                   # drawn per cracked record
        out["crack_loss"] = _pair("generate.crack.loss_factor", crack["loss_factor"], 0.0, 1.0)
    if "coupling" in crack:                                      # a list: drawn per record
        out["crack_coupling"] = check_choices("generate.crack.coupling", crack["coupling"],
                                              CRACK_COUPLINGS)
    cfg = replace(cfg, **out)
    fastest = machine.operation.speed_rpm[1] / 60.0
    if 10.0 * fastest > 0.38 * cfg.fs_hz:
        raise ConfigError(f"generate.record.fs_hz={cfg.fs_hz:g} is too low for the 10X line "
                          f"of the fastest speed ({10 * fastest:.0f} Hz); use at least "
                          f"{math.ceil(10 * fastest / 0.38)}")
    if cfg.duration_s * cfg.fs_hz < 16:
        raise ConfigError("generate.record: duration_s * fs_hz must give at least 16 samples")
    return cfg
