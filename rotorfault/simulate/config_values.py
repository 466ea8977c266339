"""Checked values of config tables: the config error, closed intervals, and the checks every
config parser runs on a key (one line naming the key and what is allowed)."""

from __future__ import annotations

import math
from collections.abc import Hashable
from dataclasses import dataclass
from typing import Any


class ConfigError(ValueError):
    """A config value is missing, unknown or out of range."""


@dataclass(frozen=True)
class Interval:
    """Closed interval ``[low, high]`` drawn uniformly (``log=True``: log-uniformly)."""

    low: float
    high: float
    log: bool = False

    def draw(self, rng) -> float:
        if self.low == self.high:
            return self.low
        if self.log:
            return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))
        return float(rng.uniform(self.low, self.high))


def check_number(key: str, value: Any, low=None, high=None, *, low_open=False, integer=False):
    if isinstance(value, bool) or not isinstance(value, int | float) or (
            integer and not isinstance(value, int)):
        kind = "an integer" if integer else "a number"
        raise ConfigError(f"{key} must be {kind}, got {value!r}")
    ok = math.isfinite(value)
    if low is not None:
        ok &= value > low if low_open else value >= low
    if high is not None:
        ok &= value <= high
    if not ok:
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        raise ConfigError(f"{key}={value!r} is outside the allowed range "
                          f"{'(' if low_open or low is None else '['}{lo}, {hi}"
                          f"{']' if high is not None else ')'}")
    return value


def check_interval(key: str, value: Any, low=None, high=None, *, low_open=False, log=False,
                   scale=1.0) -> Interval:
    if not (isinstance(value, list) and len(value) == 2):
        raise ConfigError(f"{key} must be a [low, high] pair, got {value!r}")
    lo = check_number(f"{key}[0]", value[0], low, high, low_open=low_open or log)
    hi = check_number(f"{key}[1]", value[1], low, high, low_open=low_open or log)
    if hi < lo:
        raise ConfigError(f"{key}: low {lo:g} exceeds high {hi:g}")
    return Interval(lo * scale, hi * scale, log)


def check_choice(key: str, value: Any, choices) -> Any:
    """``value`` if it is one of ``choices``, else a :class:`ConfigError` naming them."""
    if not isinstance(value, Hashable) or value not in choices:      # a list is not a choice
        raise ConfigError(f"{key}={value!r} is not one of {', '.join(choices)}")
    return value


def check_choices(key: str, value: Any, choices) -> str | tuple[str, ...]:
    """One of ``choices``, or a list of distinct ones (returned as a tuple; a list of one as
    its element), else a :class:`ConfigError` naming them."""
    names = value if isinstance(value, list) else [value]
    if (not names or len(set(map(str, names))) != len(names)
            or any(not isinstance(v, str) or v not in choices for v in names)):
        raise ConfigError(f"{key}={value!r}; valid: {', '.join(choices)} (or a list of "
                          "distinct ones)")
    return tuple(names) if len(names) > 1 else names[0]


def check_keys(where: str, table: dict, allowed: set[str]) -> None:
    for key in table:
        if key not in allowed:
            raise ConfigError(f"unknown config key {where}{key!r}; valid: "
                              f"{', '.join(sorted(allowed))}")


__all__ = ["ConfigError", "Interval", "check_choice", "check_choices", "check_interval",
           "check_keys", "check_number"]
