"""Rotor presets: complete parameter sets stored as TOML data files in ``presets/``.

A preset is data, not a code path: every value can be overridden by name, and the simulator
treats a preset record exactly like any other.
"""

from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from .parameters import validate_record


@dataclass(frozen=True)
class Preset:
    """A named, validated rotor parameter set.

    Attributes
    ----------
    name : str
    description : str
    values : dict
        Flat mapping of every record parameter (SI units) except the operating speed and the
        fault switches.
    """

    name: str
    description: str
    values: dict[str, Any] = field(repr=False)

    @functools.cached_property
    def first_critical_speed(self) -> float:
        """First critical speed (rad/s) of the dry rotor (see
        :func:`~rotorfault.simulate.linear.first_critical_speed`)."""
        from .build import parameter_row
        from .linear import first_critical_speed

        record = {**self.values, "omega": 300.0, "rub": False, "looseness": False,
                  "fluid": False}
        return first_critical_speed(parameter_row(record))

    @property
    def first_critical_rpm(self) -> float:
        """First critical speed in rev/min."""
        return self.first_critical_speed * 60.0 / (2.0 * math.pi)


def _flatten(table: dict[str, Any]) -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in table.items():
        if isinstance(value, dict):
            for inner, v in value.items():
                if inner in flat:
                    raise ValueError(f"preset key {inner!r} appears twice")
                flat[inner] = v
        elif key not in ("name", "description"):
            flat[key] = value
    return flat


@functools.cache
def _load_all() -> dict[str, Preset]:
    presets: dict[str, Preset] = {}
    folder = resources.files(__package__) / "presets"
    for item in sorted(folder.iterdir(), key=lambda f: f.name):
        if not item.name.endswith(".toml"):
            continue
        table = tomllib.loads(item.read_text(encoding="utf-8"))
        name = table["name"]
        values = validate_record(_flatten(table), where=f"preset {name}")
        presets[name] = Preset(name=name, description=" ".join(table["description"].split()),
                               values=values)
    return presets


def preset_names() -> list[str]:
    """Names of the built-in presets.

    Examples
    --------
    >>> preset_names()
    ['lab', 'seed001']
    """
    return list(_load_all())


def get_preset(name: str) -> Preset:
    """Return the built-in preset ``name``; ``ValueError`` lists the valid names.

    Examples
    --------
    >>> round(get_preset("lab").first_critical_rpm)
    3453
    """
    presets = _load_all()
    if name not in presets:
        raise ValueError(f"unknown preset {name!r}; valid: {', '.join(presets)}")
    return presets[name]
