"""Scenario sampling: from a config and a record index to one record's physical description.

Each record's design is part of a balanced plan: its preset, its speed band (running speed
against the record's own first critical speed, :data:`~rotorfault.simulate.config.SPEED_BANDS`)
and its target label combination.  With ``balanced`` set, every block of 32 records holds
each combination once, and every super-block of ``32 K`` records puts each combination once
into each of the ``K`` (preset, band) slots of :func:`design_slots` (every preset the same
share, its bands equal shares of it), so each label is balanced inside every (preset, band)
cell and speed, preset and medium say nothing about the faults a record was drawn for.

Three random streams per record, so a record does not depend on which batch, shard or worker
computes it:

- the design streams (per block and super-block of the config seed);
- the rotor stream ``SeedSequence([seed, ROTOR, record_id])``: the randomised rotor factors
  (redrawn, without looking at the labels, until an ``rpm``/``rad_s`` range reaches the
  record's band) and a base speed inside the band.  The same for every attempt;
- the attempt stream ``SeedSequence([seed, record_id, attempt])``: severities, unbalance
  phase, liquid and swirl.

A record is redrawn (``attempt`` + 1) when the simulated record shows a labelled fault not
physically active, or is flagged; a redraw keeps the preset, the band and the rotor.  Two
things steer the redraws towards physically active faults without leaving the band:

- a cheap linear pre-check per draw (the free 1X orbit must be able to reach the stator; the
  bolted housing's 1X amplitude must reach its static preload deflection; a fault-grade
  unbalance must fit under the eccentricity cap), redrawn up to :data:`MAX_PRECHECK_DRAWS`
  times: in the first attempt the first half at the record's base speed, otherwise at speeds
  redrawn inside its band; when no draw passes, the one closest to passing is simulated, and
  the record is not redrawn again for a fault no draw could make pass (the band cannot);
- the linearised orbit can overestimate the nonlinear one (oil film, loose pedestal), so after
  an attempt without contact the rub clearance ratio drawn from the config is multiplied by
  :data:`RUB_RETRY_SHRINK` (``rub_shrink`` times), and after dry whip divided by it again;
  after an attempt whose housing passed the pre-check but did not lift, the lift ratio the
  pre-check asks for is multiplied by :data:`LIFT_RETRY_BOOST` (``lift_boost`` times).

A fault that cannot be made active in the record's band stays labelled 0 (``relabelled``);
:func:`~rotorfault.simulate.dataset.inactive_summary` reports the share per (preset, band).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import reduce
from typing import Any

import numpy as np

from .build import parameter_row, static_state
from .config import GenerationConfig, default_bands, speed_band
from .crack import breathing_law
from .fluid import get_fluid
from .labels import FAULT_LABELS, N_CLASSES, labels_of
from .linear import first_critical_speed, unbalance_response
from .parameters import validate_record
from .presets import get_preset

#: Cheap linear pre-checks tried per attempt before simulating the closest one anyway (in the
#: first attempt the first half at the record's base speed, else at speeds redrawn inside its
#: band).
MAX_PRECHECK_DRAWS = 128
#: Factor on the rub clearance ratio per earlier attempt without contact.
RUB_RETRY_SHRINK = 0.75
#: Factor on the pre-check's lift ratio per earlier attempt that passed it without lift-off.
LIFT_RETRY_BOOST = 1.25
#: Rotor draws tried until an ``rpm``/``rad_s`` speed range reaches the record's band.
MAX_ROTOR_DRAWS = 64
_BLOCK_STREAM = 1 << 40
_SLOT_STREAM = 1 << 41
_ROTOR_STREAM = 1 << 42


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


@dataclass(frozen=True)
class Design:
    """What a record is drawn for: preset, speed band and target label combination."""

    preset: str
    band: str
    target_class: int


def target_class(cfg: GenerationConfig, record_id: int) -> int:
    """Label combination (class id) a record is drawn for."""
    if cfg.balanced:
        block, slot = divmod(record_id, N_CLASSES)
        order = np.random.default_rng(np.random.SeedSequence([cfg.seed, _BLOCK_STREAM + block]))
        return int(order.permutation(N_CLASSES)[slot])
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, _BLOCK_STREAM, record_id]))
    return int(rng.integers(N_CLASSES))


def design_slots(cfg: GenerationConfig) -> tuple[tuple[str, str], ...]:
    """The (preset, band) slots of one design super-block: every preset the same number of
    slots, shared equally by its speed bands (``speed.bands``).

    Examples
    --------
    >>> from rotorfault.simulate.config import parse_config
    >>> design_slots(parse_config({"presets": ["lab"], "speed": {"ratio": [0.5, 1.0]}}))
    (('lab', 'below'), ('lab', 'near'))
    """
    bands = {p: cfg.speed_rule(p).bands or default_bands(cfg.speed_rule(p), p, cfg.overrides)
             for p in cfg.presets}                  # (a config stored before bands existed)
    lcm = reduce(math.lcm, (len(b) for b in bands.values()), 1)
    return tuple((p, band) for p in cfg.presets for band in bands[p]
                 for _ in range(lcm // len(bands[p])))


def record_design(cfg: GenerationConfig, record_id: int) -> Design:
    """Preset, speed band and target class of a record.

    Balanced: block ``b`` (records ``32 b`` to ``32 b + 31``) holds each class once
    (:func:`target_class`); inside super-block ``s`` (blocks ``K s`` to ``K s + K - 1``, ``K``
    slots of :func:`design_slots`) the record of class ``c`` in its ``j``-th block takes slot
    ``(j + o_s(c)) mod K``, with seeded offsets ``o_s``: over a super-block each class visits
    each slot once.  Not balanced: class and slot drawn per record.
    """
    cid = target_class(cfg, record_id)
    slots = design_slots(cfg)
    if cfg.balanced:
        block = record_id // N_CLASSES
        sup, j = divmod(block, len(slots))
        offsets = np.random.default_rng(np.random.SeedSequence(
            [cfg.seed, _SLOT_STREAM + sup])).permutation(N_CLASSES)
        slot = (j + int(offsets[cid])) % len(slots)
    else:
        rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, _SLOT_STREAM, record_id]))
        slot = int(rng.integers(len(slots)))
    preset, band = slots[slot]
    return Design(preset, band, cid)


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


def _rotor(cfg: GenerationConfig, record_id: int, design: Design
           ) -> tuple[dict[str, Any], dict[str, Any], tuple[float, float], float]:
    """The record's rotor (no faults, no speed yet), its sampling facts, the speeds (rad/s)
    of its band and its base speed, from the rotor stream (never from the labels)."""
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, _ROTOR_STREAM, record_id]))
    rule = cfg.speed_rule(design.preset)
    for _ in range(MAX_ROTOR_DRAWS):
        rec: dict[str, Any] = {**get_preset(design.preset).values, "preset": design.preset}
        rec.update(cfg.overrides)
        factors = {}
        for key, interval in sorted(cfg.randomise.items()):  # order-free, as the fingerprint
            factors[key] = interval.draw(rng)
            rec[key] = rec[key] * factors[key]
        rec.update(rub=False, looseness=False, fluid=False, omega=100.0, crack_depth=0.0,
                   fluid_name="none", fluid_density=1000.0, fluid_viscosity=1e-6)
        omega_c = first_critical_speed(parameter_row(rec))
        window = rule.omega_interval(design.band, omega_c)
        if window is not None:
            break
    else:  # the range never reached the band: the whole range (the record's band says where)
        scale = {"ratio": omega_c, "rpm": 2 * math.pi / 60, "rad_s": 1.0}[rule.kind]
        window = (rule.interval.low * scale, rule.interval.high * scale)
    info: dict[str, Any] = {"first_critical_rad_s": omega_c, "target_band": design.band}
    for key, f in factors.items():
        info[f"factor_{key}"] = f
    return rec, info, window, float(rng.uniform(*window))


def sample_scenario(cfg: GenerationConfig, record_id: int, attempt: int = 0,
                    rub_shrink: int = 0, lift_boost: int = 0) -> Scenario:
    """Draw the physical description of record ``record_id`` (attempt ``attempt``).

    Parameters
    ----------
    cfg : GenerationConfig
    record_id : int
        Index of the record in the dataset (>= 0).
    attempt : int
        Redraw number (0 first); every attempt keeps the preset, speed band and rotor, and
        the first one starts from the record's base speed.
    rub_shrink : int
        Net number of earlier attempts without rub contact (minus those in dry whip).
    lift_boost : int
        Number of earlier attempts whose housing passed the lift pre-check but did not lift.

    Returns
    -------
    Scenario
        ``info`` holds the sampling facts: ``first_critical_rad_s``, ``speed_ratio``,
        ``speed_band`` (the band the speed lies in) and ``target_band`` (the band drawn for;
        the same unless an ``rpm``/``rad_s`` range never reached it), ``speed_redrawn``
        (the pre-check moved the speed off the base speed inside the band),
        ``precheck_ok`` and ``precheck_failed`` (faults whose pre-check no draw passed),
        ``unbalance_unreachable`` (a fault-grade unbalance does not fit under the
        eccentricity cap anywhere in the band: drawn at a healthy grade, label inactive).
    """
    if record_id < 0 or attempt < 0:
        raise ValueError("record_id and attempt must be >= 0")
    min_lift = cfg.loose_min_lift_ratio * LIFT_RETRY_BOOST**lift_boost
    design = record_design(cfg, record_id)
    labels = labels_of(design.target_class)
    rotor, rotor_info, window, base = _rotor(cfg, record_id, design)
    # a fault-grade unbalance needs omega >= G_low / e_max (the eccentricity is capped)
    draw_labels = dict(labels)
    need = cfg.unbalance_fault_grade.low * 1e-3 / cfg.max_unbalance_e
    unreachable = bool(labels["unbalance"]) and window[1] < need
    if unreachable:
        draw_labels["unbalance"] = 0
    elif labels["unbalance"]:
        window = (max(window[0], need), window[1])
    seq = np.random.SeedSequence([cfg.seed, record_id, attempt])
    rng = np.random.default_rng(seq)
    best: tuple[tuple[int, float], dict, dict, list[str]] | None = None
    # the base speed in the first attempt only (and not when it is too slow for the unbalance)
    keep = attempt == 0 and base >= window[0]
    k = 0
    while k < MAX_PRECHECK_DRAWS:
        redrawn = float(rng.uniform(*window))        # drawn always: streams stay aligned
        at_base = keep and k < MAX_PRECHECK_DRAWS // 2
        record, info, failed = _draw(cfg, rng, rotor, base if at_base else redrawn,
                                     draw_labels, rub_shrink, min_lift)
        lift_max = info.pop("_lift_max")
        score = (-len(failed), info["lift_ratio_linear"] if "looseness" in failed else 0.0)
        if best is None or score > best[0]:
            best = (score, record, info, failed)
        if not failed:
            break
        # dry: the lift is proportional to the eccentricity, so no grade lifts the housing at
        # this speed when the largest one does not; go on to other speeds in the band
        hopeless = (at_base and "looseness" in failed and not draw_labels["fluid"]
                    and lift_max < min_lift)
        k = MAX_PRECHECK_DRAWS // 2 if hopeless else k + 1
    _, record, info, failed = best
    if labels["crack"] and not isinstance(cfg.crack_model, str):   # the attempt's last draw
        record["crack_model"] = breathing_law(cfg.crack_model, rng)
    # checked once, the draw kept (the pre-checks read the drawn values, never the checked)
    record = validate_record(record, where=f"preset {record['preset']}")
    info.update(rotor_info)
    info["speed_ratio"] = record["omega"] / info["first_critical_rad_s"]
    info["speed_band"] = speed_band(info["speed_ratio"])
    info["speed_redrawn"] = record["omega"] != base
    info["precheck_ok"] = not failed
    info["precheck_failed"] = ",".join(failed)
    info["unbalance_unreachable"] = unreachable
    return Scenario(record_id=record_id, attempt=attempt,
                    record_seed=int(seq.generate_state(1, dtype=np.uint64)[0] >> 1),
                    target_class=design.target_class, labels=dict(labels), record=record,
                    info=info)


def _draw(cfg: GenerationConfig, rng: np.random.Generator, rotor: dict[str, Any],
          omega: float, labels: dict[str, int], rub_shrink: int, min_lift: float
          ) -> tuple[dict[str, Any], dict[str, Any], list[str]]:
    """Severities of one draw at speed ``omega``; returns the record (unchecked:
    :func:`sample_scenario` validates the draw it keeps), its sampling facts and the faults
    whose linear pre-check failed (``min_lift``: lift ratio it asks for)."""
    rec = dict(rotor)
    rec["omega"] = omega
    failed = []
    grades = cfg.unbalance_fault_grade if labels["unbalance"] else cfg.unbalance_healthy_grade
    grade = grades.draw(rng)
    e = grade * 1e-3 / omega
    if e > cfg.max_unbalance_e:
        e = cfg.max_unbalance_e
        if labels["unbalance"] and e * omega * 1e3 < cfg.unbalance_fault_grade.low:
            failed.append("unbalance")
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
                   crack_model=breathing_law(cfg.crack_model),
                   crack_reference=cfg.crack_reference)
    info: dict[str, Any] = {"unbalance_grade_mm_s": e * omega * 1e3,
                            "rub_clearance_ratio": np.nan, "lift_ratio_linear": np.nan,
                            "_lift_max": np.nan}
    if labels["looseness"]:
        rec.update(loose_kappa=kappa, loose_gap=gap)
        info["lift_ratio_linear"] = _lift_ratio(rec)
        e_max = min(grades.high * 1e-3 / omega, cfg.max_unbalance_e)
        info["_lift_max"] = info["lift_ratio_linear"] * e_max / e
        if not info["lift_ratio_linear"] >= min_lift:
            failed.append("looseness")
        rec["looseness"] = True
    if labels["rub"]:
        rec.update(rub_stiffness=rec["rub_stiffness"] * kc_factor, rub_friction=friction)
        r_static, r_free = _free_orbit(rec)
        rec.update(rub=True, rub_clearance=r_static + clearance_ratio * (r_free - r_static))
        info["rub_clearance_ratio"] = clearance_ratio
        if not r_free - r_static > 0.5e-6:
            failed.append("rub")
    return rec, info, failed


def active_labels(labels: dict[str, int], facts: dict[str, Any]) -> dict[str, int]:
    """Labels that are physically active in a simulated record: rub needs contact, looseness
    needs the housing to lift; unbalance and crack are set by their drawn severity (an
    unbalance whose fault grade is ``unbalance_unreachable`` in the band is inactive)."""
    out = dict(labels)
    if labels["rub"] and not facts["contact_fraction"] > 0.0:
        out["rub"] = 0
    if labels["looseness"] and not facts["liftoff_fraction"] > 0.0:
        out["looseness"] = 0
    if labels["unbalance"] and facts.get("unbalance_unreachable", False):
        out["unbalance"] = 0
    return out


def inactive_faults(labels: dict[str, int], facts: dict[str, Any]) -> list[str]:
    """Names of labelled faults that were not physically active."""
    act = active_labels(labels, facts)
    return [n for n in FAULT_LABELS if labels[n] and not act[n]]
