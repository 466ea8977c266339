"""Transient datasets: run-ups and coast-downs labelled like steady records.

A generation config with a ``[transient]`` section (:class:`~rotorfault.simulate.config.
TransientConfig`) makes every record a speed ramp (linear up or down, or an exponential
coast-down) between ``speed_ratio[0]`` and ``speed_ratio[1]`` times the record's own first
critical speed.  The record's scenario (preset,
rotor, label combination, severities, redraws) is drawn by the steady sampler
(:func:`~rotorfault.simulate.sampling.sample_scenario`) from the same config with its speed
pinned to the ramp's top speed (:func:`sampling_config`): the operating speed of a machine
that runs up to it, where the ISO unbalance grade, the rub clearance (from the free 1X orbit)
and the housing lift pre-check are read.  The attempt loop and the rules that clear inactive
faults (no rub contact, no housing lift-off anywhere in the ramp) are the steady ones
(:func:`~rotorfault.simulate.dataset.best_attempts`); the records of a shard run through the
batched kernel in one call (:func:`~rotorfault.simulate.run_up.simulate_run_ups`).

Each record's profile is stored in its metadata (``transient_profile``,
``profile_omega_start``, ``profile_omega_end``, ``profile_ramp_s``, ``profile_tau_s``,
``t0_s``), so the speed at every sample is
recomputed exactly (:func:`record_speed`, :meth:`~rotorfault.simulate.dataset.Dataset.speed_hz`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pandas as pd

from .config import (
    TRANSIENT_HIGHEST_ORDER,
    GenerationConfig,
    Interval,
    SpeedRule,
    speed_band,
)
from .records import CHANNELS
from .run_up import min_supported_speed, simulate_run_ups
from .sampling import Scenario, sample_scenario
from .speed_profile import SpeedProfile, evaluate_row, exponential_coast_down, linear_ramp

#: The lowest speed of a ramp is at least this many times the lowest speed the record's oil
#: film supports (:func:`~rotorfault.simulate.run_up.min_supported_speed`).
MIN_SPEED_MARGIN = 1.1
#: A ramp whose (raised) low end reaches this share of its top speed is not simulated
#: (status ``speed_unsupported``).
MAX_LOW_SHARE = 0.9
#: Status of a record whose ramp the rotor cannot run.
STATUS_UNSUPPORTED = "speed_unsupported"


def sampling_config(cfg: GenerationConfig) -> GenerationConfig:
    """The steady config the scenarios of a transient config are drawn from: the same
    config with every preset's speed at the ramp's top ratio (one speed band).

    Examples
    --------
    >>> from rotorfault.simulate.config import parse_config
    >>> scfg = sampling_config(parse_config({"transient": {"speed_ratio": [0.3, 1.5]}}))
    >>> scfg.transient, scfg.speed["*"].interval.low, scfg.speed["*"].bands
    (None, 1.5, ('above',))
    """
    if not isinstance(cfg, GenerationConfig) or cfg.transient is None:
        raise ValueError("cfg must be a GenerationConfig with a [transient] section")
    top = cfg.transient.ratio_top
    rule = SpeedRule("ratio", Interval(top, top), (speed_band(top),))
    return dataclasses.replace(cfg, transient=None, speed={"*": rule})


def scenario_profile(cfg: GenerationConfig, scenario: Scenario) -> SpeedProfile | None:
    """The speed ramp of a scenario drawn from :func:`sampling_config`, or None when the
    rotor's oil film cannot run it (its raised low end reaches :data:`MAX_LOW_SHARE` of the
    top)."""
    if cfg.transient is None:
        raise ValueError("cfg has no [transient] section")
    tr = cfg.transient
    top = float(scenario.record["omega"])
    omega_c = float(scenario.info["first_critical_rad_s"])
    low = max(tr.speed_ratio[0] * omega_c, MIN_SPEED_MARGIN * min_supported_speed(
        scenario.record))
    if not low < MAX_LOW_SHARE * top:
        return None
    if tr.profile == "run_up":
        return linear_ramp(low, top, tr.ramp_s)
    if tr.profile == "coast_down_exponential":
        return exponential_coast_down(top, low, tr.ramp_s / math.log(top / low))
    return linear_ramp(top, low, tr.ramp_s)


def _unsupported_facts() -> dict[str, Any]:
    return {"status": STATUS_UNSUPPORTED, "contact_fraction": 0.0, "liftoff_fraction": 0.0,
            "max_eccentricity": math.nan, "max_penetration_m": math.nan,
            "max_displacement_m": math.nan, "t0_s": math.nan, "warm_start": False,
            "settle_s": math.nan, "dt_s": math.nan, "q": 0}


def _simulator(cfg: GenerationConfig):
    tr = cfg.transient
    n = cfg.n_samples

    def simulate(scenarios: list[Scenario]) -> tuple[list[np.ndarray], list[dict[str, Any]]]:
        profiles = [scenario_profile(cfg, s) for s in scenarios]
        run = [k for k, p in enumerate(profiles) if p is not None]
        signals = [np.full((len(CHANNELS), n), np.nan) for _ in scenarios]
        facts = [_unsupported_facts() for _ in scenarios]
        if run:
            results = simulate_run_ups([scenarios[k].record for k in run],
                                       [profiles[k] for k in run], fs=tr.fs_hz,
                                       highest_order=TRANSIENT_HIGHEST_ORDER)
            for k, res in zip(run, results):
                signals[k] = res.signals
                pr = profiles[k]
                facts[k] = {**res.facts, "profile_omega_start": pr.omega_start,
                            "profile_omega_end": pr.omega_end, "profile_ramp_s": pr.duration_s,
                            "profile_tau_s": pr.tau_s if pr.kind == "exponential" else math.nan}
        return signals, facts

    return simulate


def generate_transient_shard(cfg: GenerationConfig, shard: int, visibility: bool = False
                             ) -> tuple[np.ndarray, pd.DataFrame]:
    """Simulate one shard of a transient dataset: signals ``(n, n_channels, n_samples)``
    (float32; NaN for flagged records) and its metadata rows (those of a steady shard plus
    ``transient_profile``, ``profile_omega_start``, ``profile_omega_end`` (rad/s),
    ``profile_ramp_s``, ``profile_ratio_low``, ``profile_ratio_high``).

    Parameters
    ----------
    cfg : GenerationConfig
        With a ``transient`` section.
    shard : int
        Shard index (>= 0).
    visibility : bool
        Also simulate each record's one-fault-removed twins under its profile and add the
        fault-effect columns (:func:`~rotorfault.simulate.transient_visibility.
        run_up_fault_effects`; test sets).
    """
    from .dataset import _metadata_row, best_attempts

    if not isinstance(cfg, GenerationConfig) or cfg.transient is None:
        raise ValueError("cfg must be a GenerationConfig with a [transient] section")
    if isinstance(shard, bool) or not isinstance(shard, int | np.integer) or shard < 0:
        raise ValueError(f"shard={shard!r} must be a non-negative integer")
    scfg = sampling_config(cfg)
    start = int(shard) * cfg.shard_size
    ids = list(range(start, min(start + cfg.shard_size, cfg.n_records)))

    def sample(rid, attempt, shrink, boost):
        return sample_scenario(scfg, rid, attempt, shrink, boost)

    best = best_attempts(scfg, ids, _simulator(cfg), sample)
    signals = np.empty((len(ids), len(CHANNELS), cfg.n_samples), dtype=np.float32)
    rows = []
    for row, rid in enumerate(ids):
        _, scen, facts, inactive, sig = best[rid]
        signals[row] = sig
        out = _metadata_row(cfg, scen, facts, inactive, shard, row)
        omega_c = scen.info["first_critical_rad_s"]
        w0 = facts.get("profile_omega_start", math.nan)
        w1 = facts.get("profile_omega_end", math.nan)
        out.update(transient_profile=cfg.transient.profile, profile_omega_start=w0,
                   profile_omega_end=w1, profile_ramp_s=facts.get("profile_ramp_s", math.nan),
                   profile_tau_s=facts.get("profile_tau_s", math.nan),
                   profile_ratio_low=min(w0, w1) / omega_c,
                   profile_ratio_high=max(w0, w1) / omega_c)
        rows.append(out)
    frame = pd.DataFrame(rows)
    if visibility:
        from .transient_visibility import run_up_fault_effects

        kept = [best[rid] for rid in ids]
        ok = [b[2]["status"] == "ok" for b in kept]
        effects = run_up_fault_effects(
            [b[1].record for b in kept],
            [scenario_profile(cfg, b[1]) if good else None for b, good in zip(kept, ok)],
            [{k: 0 if k in b[3] else int(v) for k, v in b[1].labels.items()} for b in kept],
            [b[2] for b in kept], np.stack([b[4] for b in kept]),
            [record_angle(row, cfg.n_samples, cfg.transient.fs_hz) if good else None
             for row, good in zip(rows, ok)],
            fs=cfg.transient.fs_hz, highest_order=TRANSIENT_HIGHEST_ORDER)
        frame = pd.concat([frame, effects.set_axis(frame.index)], axis=1)
    return signals, frame


def record_profile(row: Any) -> SpeedProfile:
    """The speed profile of a transient record from its metadata row (a linear ramp, or an
    exponential coast-down where ``transient_profile`` says so)."""
    try:
        w0, w1 = float(row["profile_omega_start"]), float(row["profile_omega_end"])
        if row.get("transient_profile") == "coast_down_exponential":
            return exponential_coast_down(w0, w1, float(row["profile_tau_s"]))
        return linear_ramp(w0, w1, float(row["profile_ramp_s"]))
    except (KeyError, ValueError) as exc:
        raise ValueError(f"the metadata row holds no valid speed profile ({exc})") from None


def _row_eval(row: Any, n_samples: int, fs: float) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(n_samples, bool) or int(n_samples) != n_samples or n_samples < 1:
        raise ValueError(f"n_samples={n_samples!r} must be a positive integer")
    if not (math.isfinite(fs) and fs > 0):
        raise ValueError(f"fs={fs!r} must be a positive number of Hz")
    t0 = float(row["t0_s"])
    if not math.isfinite(t0):
        raise ValueError("the record was not simulated (no t0_s): it carries no speed")
    krow = record_profile(row).kernel_row(t0)
    omega, _, angle = evaluate_row(krow, t0 + np.arange(int(n_samples)) / fs)
    return omega, angle


def record_speed(row: Any, n_samples: int, fs: float) -> np.ndarray:
    """Spin speed (rad/s) at each sample of a transient record, from its metadata row
    (``profile_*`` and ``t0_s`` columns): the same bits the integrator used.

    Parameters
    ----------
    row : mapping
        A row of a transient dataset's metadata.
    n_samples : int
    fs : float
        Sample rate (Hz).

    Returns
    -------
    omega : ndarray of shape (n_samples,)
    """
    return _row_eval(row, n_samples, fs)[0]


def record_angle(row: Any, n_samples: int, fs: float) -> np.ndarray:
    """Shaft angle (rad) at each sample of a transient record (see :func:`record_speed`)."""
    return _row_eval(row, n_samples, fs)[1]


__all__ = ["generate_transient_shard", "record_angle", "record_profile", "record_speed",
           "sampling_config", "scenario_profile"]
