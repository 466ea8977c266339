"""Transient datasets of a described machine: run-ups and coast-downs labelled like its steady
records.

A :class:`~.machine_sampling.MachineGenerationConfig` with a ``transient``
(:class:`~.transient_config.TransientConfig`) makes every record a speed ramp between
``speed_ratio[0]`` and ``speed_ratio[1]`` times the nominal machine's first critical speed
(:func:`~.machine_sampling.first_critical_rpm`; every record of the machine follows the same
start-up, as a plant runs its machine up by one procedure, while each record's own critical
moves with its drawn bearing and damping factors).  The scenario (label combination,
severities, uncertain parameters) is drawn as a steady record's with its speed at the ramp's
top (:func:`ramp_top_speed`): an ``orbit_cut`` stator is placed from a rub-free pre-run there,
and the steady attempt loop clears a rub without contact or a pedestal that never lifts
anywhere in the ramp.  The records of a shard run through the machine kernel under the profile
in one call (:func:`~.machine_run_up.simulate_machine_run_ups`).  Each record's metadata holds
its profile (``transient_profile``, ``profile_omega_start``, ``profile_omega_end``,
``profile_ramp_s``, ``profile_tau_s``, ``t0_s``), so the speed at every sample is recomputed
exactly (:func:`~.transient_dataset.record_speed`), and ``first_critical_rad_s`` (the nominal
machine's, which the transient features' resonance shift is read against).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .config_values import ConfigError
from .fe_linear import RPM
from .machine_records import machine_channels
from .machine_run_up import simulate_machine_run_ups
from .speed_profile import SpeedProfile, exponential_coast_down, linear_ramp
from .step_plan import PASSBAND_FRACTION
from .transient_config import TRANSIENT_HIGHEST_ORDER


def _critical_rad_s(cfg: Any) -> float:
    from .machine_sampling import first_critical_rpm

    return first_critical_rpm(cfg.machine) / RPM


def check_machine_transient(cfg: Any) -> None:
    """Raise :class:`~.config_values.ConfigError` (one line) unless the ramps of ``cfg``'s
    ``transient`` can be run: the machine has a first critical speed, its oil films (if any)
    carry the rotor from the ramp's low end (:func:`lowest_supported_ratio`), and the 5X line
    of the ramp's top speed lies in the anti-alias passband of ``transient.fs_hz``."""
    tr = cfg.transient
    omega_c = _critical_rad_s(cfg)
    if not math.isfinite(omega_c):
        raise ConfigError(f"transient.speed_ratio is relative to the first critical speed, and "
                          f"{cfg.machine.name!r} has none up to 3 times its top service speed")
    top = tr.speed_ratio[1] * omega_c
    lowest = lowest_supported_ratio(cfg)
    if tr.speed_ratio[0] < lowest:
        where = ("anywhere in the ramp" if math.isinf(lowest) else
                 f"below {lowest:.3g} times the critical ({lowest * omega_c * RPM:.0f}"
                 " rpm)")
        raise ConfigError(f"transient.speed_ratio starts at {tr.speed_ratio[0]:g} times the "
                          f"critical, but the oil films of {cfg.machine.name!r} hold a journal "
                          f"near its bearing wall (static eccentricity above 0.88) {where}; "
                          "start the ramp higher")
    line = TRANSIENT_HIGHEST_ORDER * top / (2 * math.pi)
    if line > PASSBAND_FRACTION * tr.fs_hz:
        raise ConfigError(f"transient.fs_hz={tr.fs_hz:g} is too low: the "
                          f"{TRANSIENT_HIGHEST_ORDER:g}X line of the ramp's top speed "
                          f"({line:.0f} Hz) must lie below {PASSBAND_FRACTION:g} fs; use "
                          f"fs_hz >= {math.ceil(line / PASSBAND_FRACTION)}")


def lowest_supported_ratio(cfg: Any) -> float:
    """Lowest speed (over the nominal first critical) a ramp of ``cfg``'s machine may start at:
    where the static journal eccentricity of its oil films reaches
    :data:`~.run_up.MAX_STATIC_ECCENTRICITY`, times :data:`~.transient_dataset.
    MIN_SPEED_MARGIN` (the presets' rule); 0 for a machine without oil films, inf when the films
    do not carry the rotor even at the ramp's top."""
    from scipy.optimize import brentq

    from .fe_linear import static_eccentricity
    from .fe_rotor import build_fe_rotor
    from .run_up import MAX_STATIC_ECCENTRICITY
    from .transient_dataset import MIN_SPEED_MARGIN

    rotor = build_fe_rotor(cfg.machine)
    if not rotor.oil_film_bearings():
        return 0.0
    omega_c = _critical_rad_s(cfg)
    top = cfg.transient.speed_ratio[1] * omega_c

    def gap(log_w: float) -> float:
        return min(static_eccentricity(rotor, math.exp(log_w)), 2.0) - MAX_STATIC_ECCENTRICITY

    if gap(math.log(top)) > 0:
        return math.inf
    low = 1e-3 * omega_c
    if gap(math.log(low)) <= 0:
        return 0.0
    w = math.exp(brentq(gap, math.log(low), math.log(top), xtol=1e-6))
    return MIN_SPEED_MARGIN * w / omega_c


def ramp_top_speed(cfg: Any) -> float:
    """Top speed of the config's ramps (rad/s): where scenarios are drawn."""
    return cfg.transient.speed_ratio[1] * _critical_rad_s(cfg)


#: Speeds around the nominal first critical (over it) at which a run-up's stator is placed.
PRERUN_CRITICAL_RATIOS = (0.85, 1.0, 1.15)


def prerun_speeds(cfg: Any) -> tuple[float, ...]:
    """Speeds (rad/s) of the rub-free pre-runs that place a run-up's ``orbit_cut`` stator:
    the ramp's top and :data:`PRERUN_CRITICAL_RATIOS` of the critical inside the ramp."""
    omega_c = _critical_rad_s(cfg)
    low, top = (r * omega_c for r in cfg.transient.speed_ratio)
    near = {min(max(r * omega_c, low), top) for r in PRERUN_CRITICAL_RATIOS}
    return tuple(sorted(near | {top}))


def machine_ramp(cfg: Any) -> SpeedProfile:
    """The speed profile every record of the config follows (rad/s)."""
    tr = cfg.transient
    omega_c = _critical_rad_s(cfg)
    low, top = tr.speed_ratio[0] * omega_c, tr.speed_ratio[1] * omega_c
    if tr.profile == "run_up":
        return linear_ramp(low, top, tr.ramp_s)
    if tr.profile == "coast_down_exponential":
        return exponential_coast_down(top, low, tr.ramp_s / math.log(top / low))
    return linear_ramp(top, low, tr.ramp_s)


def simulate_machine_ramps(cfg: Any, records: list, n_modes: int
                           ) -> tuple[np.ndarray, list[dict[str, Any]], tuple[str, ...]]:
    """Run ``records`` under the config's ramp: probe signals ``(B, 2 n_probes, n_samples)``,
    facts (those of a steady machine record that apply, and the profile's) and channels."""
    profile = machine_ramp(cfg)
    res = simulate_machine_run_ups(cfg.machine, records, [profile] * len(records),
                                   fs=cfg.transient.fs_hz, transient_s=cfg.transient_s,
                                   n_modes=n_modes, highest_order=TRANSIENT_HIGHEST_ORDER)
    facts = []
    for rec, r in zip(records, res):
        facts.append({**r.facts, "motion": "transient", "poincare_dispersion": math.nan,
                      "poincare_drift": math.nan, "omega": float(rec.omega),
                      **profile_facts(profile)})
    signals = np.stack([r.signals for r in res])
    return signals, facts, machine_channels(cfg.machine)


def profile_facts(profile: SpeedProfile) -> dict[str, float]:
    """The profile's metadata columns (rad/s, s)."""
    return {"profile_omega_start": profile.omega_start, "profile_omega_end": profile.omega_end,
            "profile_ramp_s": profile.duration_s,
            "profile_tau_s": profile.tau_s if profile.kind == "exponential" else math.nan}


def transient_row(cfg: Any) -> dict[str, Any]:
    """Metadata columns every transient record of the config shares (the profile's own are in
    each record's facts, :func:`simulate_machine_ramps`)."""
    return {"transient_profile": cfg.transient.profile,
            "first_critical_rad_s": _critical_rad_s(cfg),
            "profile_ratio_low": cfg.transient.speed_ratio[0],
            "profile_ratio_high": cfg.transient.speed_ratio[1]}


__all__ = ["PRERUN_CRITICAL_RATIOS", "check_machine_transient", "lowest_supported_ratio",
           "machine_ramp", "prerun_speeds",
           "profile_facts", "ramp_top_speed", "simulate_machine_ramps", "transient_row"]
