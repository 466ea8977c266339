"""Scenario sampling: from a config and a record index to one record's physical description.

Each record draws from its own random stream, ``SeedSequence([seed, record_id, attempt])``, so a
record does not depend on which batch, shard or worker computes it.  The target label
combination is fixed per record (balanced: every block of 32 records holds each combination
once, in a seeded order); parameters are redrawn (``attempt`` + 1) when the simulated record
shows a labelled fault not physically active, or is flagged.  Two things steer the redraws
towards physically active faults without fixing any parameter:

- a cheap linear pre-check per draw (the free 1X orbit must be able to reach the stator; the
  bolted housing's 1X amplitude must reach its static preload deflection), redrawn up to
  :data:`MAX_PRECHECK_DRAWS` times;
- the linearised orbit can overestimate the nonlinear one (oil film, loose pedestal), so after
  an attempt without contact the rub clearance ratio drawn from the config is multiplied by
  :data:`RUB_RETRY_SHRINK` (``rub_shrink`` times), and after dry whip divided by it again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .build import parameter_row, static_state
from .config import GenerationConfig
from .fluid import get_fluid
from .labels import FAULT_LABELS, N_CLASSES, labels_of
from .linear import first_critical_speed, unbalance_response
from .parameters import validate_record
from .presets import get_preset

#: Cheap linear pre-checks tried per attempt before simulating anyway.
MAX_PRECHECK_DRAWS = 128
#: Factor on the rub clearance ratio per earlier attempt without contact.
RUB_RETRY_SHRINK = 0.75
_BLOCK_STREAM = 1 << 40


@dataclass
class Scenario:
    """One sampled record: physical description, target labels and derived sampling facts."""

    record_id: int
    attempt: int
    record_seed: int
    target_class: int
    labels: dict[str, int]
    record: dict[str, Any]
    info: dict[str, Any]


def target_class(cfg: GenerationConfig, record_id: int) -> int:
    """Label combination (class id) a record is drawn for."""
    if cfg.balanced:
        block, slot = divmod(record_id, N_CLASSES)
        order = np.random.default_rng(np.random.SeedSequence([cfg.seed, _BLOCK_STREAM + block]))
        return int(order.permutation(N_CLASSES)[slot])
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, _BLOCK_STREAM, record_id]))
    return int(rng.integers(N_CLASSES))


def _free_orbit(record: dict[str, Any]) -> tuple[float, float]:
    """Static radius of the disk from the stator centre and the largest radius of its linear
    1X orbit (m), without the stator."""
    p = parameter_row({**record, "rub": False})
    s0 = static_state(p)
    z = unbalance_response(p)
    theta = np.linspace(0.0, 2 * np.pi, 73)
    x = s0[2] + np.real(z[2] * np.exp(1j * theta)) - record["rub_xs"]
    y = s0[3] + np.real(z[3] * np.exp(1j * theta)) - record["rub_ys"]
    return float(math.hypot(s0[2] - record["rub_xs"], s0[3] - record["rub_ys"])), float(
        np.max(np.hypot(x, y)))


def _lift_ratio(record: dict[str, Any]) -> float:
    """Linear estimate of housing lift: 1X housing amplitude of the bolted housing over its
    static deflection (lift-off needs about 1)."""
    p = parameter_row({**record, "looseness": True, "loose_kappa": 1.0, "rub": False})
    return float(abs(unbalance_response(p)[4]) / abs(static_state(p)[4]))


def sample_scenario(cfg: GenerationConfig, record_id: int, attempt: int = 0,
                    rub_shrink: int = 0) -> Scenario:
    """Draw the physical description of record ``record_id`` (attempt ``attempt``).

    Parameters
    ----------
    cfg : GenerationConfig
    record_id : int
        Index of the record in the dataset (>= 0).
    attempt : int
        Redraw number (0 first).
    rub_shrink : int
        Net number of earlier attempts without rub contact (minus those in dry whip).

    Returns
    -------
    Scenario
    """
    if record_id < 0 or attempt < 0:
        raise ValueError("record_id and attempt must be >= 0")
    seq = np.random.SeedSequence([cfg.seed, record_id, attempt])
    rng = np.random.default_rng(seq)
    cid = target_class(cfg, record_id)
    labels = labels_of(cid)
    precheck_ok = False
    for _ in range(MAX_PRECHECK_DRAWS):
        record, info = _draw(cfg, rng, labels, rub_shrink)
        precheck_ok = info.pop("_precheck_ok")
        if precheck_ok:
            break
    info["precheck_ok"] = precheck_ok
    if "first_critical_rad_s" not in info:  # absolute speed rule: needed for the record only
        omega_c = first_critical_speed(parameter_row({**record, "rub": False,
                                                      "looseness": False, "fluid": False,
                                                      "crack_depth": 0.0}))
        info["first_critical_rad_s"] = omega_c
        info["speed_ratio"] = record["omega"] / omega_c
    return Scenario(record_id=record_id, attempt=attempt,
                    record_seed=int(seq.generate_state(1, dtype=np.uint64)[0] >> 1),
                    target_class=cid, labels=dict(labels), record=record, info=info)


def _draw(cfg: GenerationConfig, rng: np.random.Generator, labels: dict[str, int],
          rub_shrink: int) -> tuple[dict[str, Any], dict[str, Any]]:
    preset = cfg.presets[int(rng.integers(len(cfg.presets)))]
    rec: dict[str, Any] = {**get_preset(preset).values, "preset": preset}
    rec.update(cfg.overrides)
    factors = {}
    for key, interval in sorted(cfg.randomise.items()):  # order-free, as the fingerprint
        factors[key] = interval.draw(rng)
        rec[key] = rec[key] * factors[key]
    rec.update(rub=False, looseness=False, fluid=False, omega=100.0, crack_depth=0.0,
               fluid_name="none", fluid_density=1000.0, fluid_viscosity=1e-6)
    rule = cfg.speed_rule(preset)
    speed = rule.interval.draw(rng)
    info: dict[str, Any] = {}
    if rule.kind == "ratio":
        omega_c = first_critical_speed(parameter_row(rec))
        omega = speed * omega_c
        info.update(first_critical_rad_s=omega_c, speed_ratio=speed)
    else:
        omega = speed * 2 * math.pi / 60 if rule.kind == "rpm" else speed
    rec["omega"] = omega
    ok = True

    grade = (cfg.unbalance_fault_grade if labels["unbalance"]
             else cfg.unbalance_healthy_grade).draw(rng)
    e = grade * 1e-3 / omega
    if e > cfg.max_unbalance_e:
        e = cfg.max_unbalance_e
        ok &= not labels["unbalance"] or e * omega * 1e3 >= cfg.unbalance_fault_grade.low
    rec["unbalance_e"] = e
    rec["unbalance_phase"] = rng.uniform(0.0, 2 * math.pi)

    # always draw every severity so a record's stream does not depend on its class
    depth, beta = cfg.crack_depth.draw(rng), cfg.crack_beta.draw(rng)
    kc_factor, friction = cfg.rub_stiffness_factor.draw(rng), cfg.rub_friction.draw(rng)
    clearance_ratio = min(cfg.rub_clearance_ratio.draw(rng) * RUB_RETRY_SHRINK**rub_shrink, 1.0)
    kappa, gap = cfg.loose_kappa.draw(rng), cfg.loose_gap.draw(rng)
    liquid = get_fluid(cfg.liquids[int(rng.integers(len(cfg.liquids)))])
    swirl = cfg.fluid_swirl.draw(rng)

    if labels["fluid"]:
        rec.update(fluid=True, fluid_name=liquid.name, fluid_density=liquid.density,
                   fluid_viscosity=liquid.kinematic_viscosity, fluid_swirl=swirl)
    if labels["crack"]:
        rec.update(crack_depth=depth, crack_beta=beta % (2 * math.pi),
                   crack_model=cfg.crack_model, crack_reference=cfg.crack_reference)
    info.update(unbalance_grade_mm_s=e * omega * 1e3, rub_clearance_ratio=np.nan,
                lift_ratio_linear=np.nan)
    for key, f in factors.items():
        info[f"factor_{key}"] = f
    if labels["looseness"]:
        rec.update(loose_kappa=kappa, loose_gap=gap)
        info["lift_ratio_linear"] = _lift_ratio(rec)
        ok &= info["lift_ratio_linear"] >= cfg.loose_min_lift_ratio
        rec["looseness"] = True
    if labels["rub"]:
        rec.update(rub_stiffness=rec["rub_stiffness"] * kc_factor, rub_friction=friction)
        r_static, r_free = _free_orbit(rec)
        rec.update(rub=True, rub_clearance=r_static + clearance_ratio * (r_free - r_static))
        info["rub_clearance_ratio"] = clearance_ratio
        ok &= r_free - r_static > 0.5e-6
    info["_precheck_ok"] = bool(ok)
    return validate_record(rec, where=f"preset {preset}"), info


def active_labels(labels: dict[str, int], facts: dict[str, Any]) -> dict[str, int]:
    """Labels that are physically active in a simulated record: rub needs contact, looseness
    needs the housing to lift; unbalance and crack are set by their drawn severity."""
    out = dict(labels)
    if labels["rub"] and not facts["contact_fraction"] > 0.0:
        out["rub"] = 0
    if labels["looseness"] and not facts["liftoff_fraction"] > 0.0:
        out["looseness"] = 0
    return out


def inactive_faults(labels: dict[str, int], facts: dict[str, Any]) -> list[str]:
    """Names of labelled faults that were not physically active."""
    act = active_labels(labels, facts)
    return [n for n in FAULT_LABELS if labels[n] and not act[n]]
