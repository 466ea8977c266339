"""The ``[transient]`` section of a generation config: the speed profile of every record of a
transient dataset (run-ups and coast-downs)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .config_values import ConfigError, check_choice, check_interval, check_keys, check_number

#: Keys of a ``[transient]`` section.
TRANSIENT_KEYS = {"profile", "speed_ratio", "ramp_s", "fs_hz"}
#: Transient profiles a ``[transient]`` section may ask for.
TRANSIENT_PROFILES = ("run_up", "coast_down", "coast_down_exponential")
#: Highest shaft order a transient record must keep in the anti-alias passband (the transient
#: features read orders up to 5X, :mod:`~rotorfault.features.transient`).
TRANSIENT_HIGHEST_ORDER = 5.0


@dataclass(frozen=True)
class TransientConfig:
    """Speed profile of the records of a transient dataset (the ``[transient]`` section).

    Every record runs between ``speed_ratio[0]`` and ``speed_ratio[1]`` times its own first
    critical speed in ``ramp_s``, sampled at ``fs_hz``: a linear ramp (``run_up``: low to
    high, ``coast_down``: high to low) or an exponential coast-down from high to low
    (``coast_down_exponential``: a machine left to drag, ``omega = omega_top exp(-t / tau)``
    with ``tau = ramp_s / ln(top / low)``, so every record is ``ramp_s`` long and spends
    more time at low speed).  Its faults and severities are drawn as a steady
    record's at the top speed of the ramp (the operating speed), so labels and the rules
    that clear inactive faults are those of steady datasets.  The low end is raised to
    1.1 times the lowest speed the record's oil film supports where it lies below
    (``seed001``; the metadata column ``profile_ratio_low`` says where a ramp started).
    """

    profile: str = "run_up"
    speed_ratio: tuple[float, float] = (0.3, 1.5)
    ramp_s: float = 3.0
    fs_hz: float = 2000.0

    @property
    def ratio_top(self) -> float:
        """Speed ratio at which the record's severities are drawn (the ramp's top)."""
        return self.speed_ratio[1]


def parse_transient(table: Any, where: str = "transient") -> TransientConfig:
    """Validate a ``[transient]`` table into a :class:`TransientConfig`.

    Raises
    ------
    ConfigError
        One line naming the bad key and what is allowed.

    Examples
    --------
    >>> parse_transient({"speed_ratio": [0.3, 1.6], "ramp_s": 2.0}).speed_ratio
    (0.3, 1.6)
    >>> parse_transient({"ramp_s": -1})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    rotorfault.simulate.config_values.ConfigError: transient.ramp_s=-1 is outside ... (0, 600]
    """
    if not isinstance(table, dict):
        raise ConfigError(f"{where} must be a table")
    check_keys(f"{where}.", table, TRANSIENT_KEYS)
    kw: dict[str, Any] = {}
    if "profile" in table:
        kw["profile"] = check_choice(f"{where}.profile", table["profile"], TRANSIENT_PROFILES)
    if "speed_ratio" in table:
        iv = check_interval(f"{where}.speed_ratio", table["speed_ratio"], 0.0, 10.0, low_open=True)
        if not iv.high > iv.low:
            raise ConfigError(f"{where}.speed_ratio must span a range of speeds (low < high), "
                              f"got {table['speed_ratio']!r}")
        kw["speed_ratio"] = (float(iv.low), float(iv.high))
    if "ramp_s" in table:
        kw["ramp_s"] = float(check_number(f"{where}.ramp_s", table["ramp_s"], 0.0, 600.0,
                                          low_open=True))
    if "fs_hz" in table:
        kw["fs_hz"] = float(check_number(f"{where}.fs_hz", table["fs_hz"], 0.0, 1e7, low_open=True))
    cfg = TransientConfig(**kw)
    if cfg.ramp_s * cfg.fs_hz < 64:
        raise ConfigError(f"{where}.ramp_s * {where}.fs_hz must give at least 64 samples "
                          f"(got {cfg.ramp_s * cfg.fs_hz:g})")
    return cfg


__all__ = ["TRANSIENT_HIGHEST_ORDER", "TRANSIENT_KEYS", "TRANSIENT_PROFILES", "TransientConfig",
           "parse_transient"]
