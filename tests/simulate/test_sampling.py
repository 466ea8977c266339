"""Scenario sampling: per-record streams, balanced (preset, band, class) design, physical
label thresholds, redraws inside the band."""

from __future__ import annotations

import collections
import math

import numpy as np
import pytest

from rotorfault.simulate.config import load_config, parse_config
from rotorfault.simulate.labels import LABELS, N_CLASSES, class_id, class_name, labels_of
from rotorfault.simulate.sampling import (
    active_labels,
    design_slots,
    inactive_faults,
    record_design,
    sample_scenario,
    target_class,
)


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def test_a_record_is_the_same_whatever_else_is_drawn(cfg):
    a = sample_scenario(cfg, 17)
    for rid in range(5):
        sample_scenario(cfg, rid)
    b = sample_scenario(cfg, 17)
    assert a.record == b.record and a.record_seed == b.record_seed
    assert sample_scenario(cfg, 17, attempt=1).record != a.record


def test_every_block_of_32_holds_each_class_once(cfg):
    for block in range(3):
        ids = range(block * N_CLASSES, (block + 1) * N_CLASSES)
        assert sorted(target_class(cfg, i) for i in ids) == list(range(N_CLASSES))


def test_class_id_round_trip_and_names():
    for cid in range(N_CLASSES):
        assert class_id(labels_of(cid)) == cid
    assert class_name(0) == "healthy/dry"
    assert class_name(class_id(dict(unbalance=1, crack=0, rub=1, looseness=0, fluid=1))) == (
        "unbalance+rub/fluid")
    with pytest.raises(ValueError):
        labels_of(32)


def test_unbalance_grade_and_speed_follow_the_config(cfg):
    for rid in range(64):
        sc = sample_scenario(cfg, rid)
        rec, info = sc.record, sc.info
        grade = rec["unbalance_e"] * rec["omega"] * 1e3
        assert math.isclose(grade, info["unbalance_grade_mm_s"], rel_tol=1e-12)
        rng = cfg.unbalance_fault_grade if sc.labels["unbalance"] else cfg.unbalance_healthy_grade
        assert rng.low * (1 - 1e-9) <= grade <= rng.high * (1 + 1e-9) or (
            rec["unbalance_e"] == pytest.approx(cfg.max_unbalance_e))
        rule = cfg.speed_rule(rec["preset"])
        value = info["speed_ratio"] if rule.kind == "ratio" else rec["omega"]
        assert rule.interval.low <= value <= rule.interval.high
        assert (rec["crack_depth"] > 0) == bool(sc.labels["crack"])
        assert rec["rub"] == bool(sc.labels["rub"])
        assert rec["looseness"] == bool(sc.labels["looseness"])
        assert rec["fluid"] == bool(sc.labels["fluid"])


def test_rub_clearance_lies_between_static_position_and_free_orbit(cfg):
    found = 0
    for rid in range(64):
        sc = sample_scenario(cfg, rid)
        if sc.labels["rub"]:
            found += 1
            ratio = sc.info["rub_clearance_ratio"]
            assert cfg.rub_clearance_ratio.low <= ratio <= cfg.rub_clearance_ratio.high
            assert sc.record["rub_clearance"] > 0
    assert found >= 10


def test_inactive_faults_are_reported_and_cleared():
    labels = dict(unbalance=1, crack=0, rub=1, looseness=1, fluid=0)
    facts = {"contact_fraction": 0.0, "liftoff_fraction": 0.3}
    assert inactive_faults(labels, facts) == ["rub"]
    assert active_labels(labels, facts)["rub"] == 0
    assert active_labels(labels, facts)["looseness"] == 1


def test_record_seeds_differ_between_records(cfg):
    seeds = {sample_scenario(cfg, rid).record_seed for rid in range(40)}
    assert len(seeds) == 40
    assert all(isinstance(s, int) and s >= 0 for s in seeds)
    assert np.iinfo(np.int64).max >= max(seeds)


def test_every_super_block_puts_each_class_once_into_each_preset_and_band_slot(cfg):
    slots = design_slots(cfg)
    assert set(slots) == {("lab", "below"), ("lab", "near"), ("lab", "above"),
                          ("seed001", "near"), ("seed001", "above")}
    assert sum(p == "lab" for p, _ in slots) == sum(p == "seed001" for p, _ in slots)
    n = N_CLASSES * len(slots)
    for sup in range(2):
        designs = [record_design(cfg, i) for i in range(sup * n, (sup + 1) * n)]
        cells = collections.Counter((d.preset, d.band, d.target_class) for d in designs)
        for (preset, band), k in collections.Counter(slots).items():
            assert all(cells[preset, band, c] == k for c in range(N_CLASSES)), (preset, band)
        assert [d.target_class for d in designs] == [target_class(cfg, i)
                                                     for i in range(sup * n, (sup + 1) * n)]


def test_sampled_labels_are_balanced_inside_each_band_and_speeds_stay_in_it():
    cfg = parse_config({"presets": ["lab"], "seed": 3})
    n = N_CLASSES * len(design_slots(cfg))               # one super-block: 3 bands x 32
    rows = [sample_scenario(cfg, rid) for rid in range(n)]
    for band in ("below", "near", "above"):
        cell = [s for s in rows if s.info["target_band"] == band]
        assert len(cell) == N_CLASSES
        for name in LABELS:
            assert sum(s.labels[name] for s in cell) == N_CLASSES // 2, (band, name)
        for s in cell:
            assert s.info["speed_band"] == band
            assert s.record["preset"] == "lab" and s.labels == labels_of(s.target_class)


@pytest.mark.parametrize(("preset", "band"), [("lab", "below"), ("lab", "above"),
                                              ("seed001", "near")])
def test_a_redraw_keeps_preset_band_and_rotor(cfg, preset, band):
    rid = next(i for i in range(400)
               if (record_design(cfg, i).preset, record_design(cfg, i).band) == (preset, band))
    draws = [sample_scenario(cfg, rid, attempt, rub_shrink=attempt, lift_boost=attempt)
             for attempt in range(3)]
    rotor_keys = [k for k in draws[0].info if k.startswith("factor_")] + ["first_critical_rad_s"]
    assert rotor_keys[:-1]
    for s in draws:
        assert s.record["preset"] == preset and s.labels == draws[0].labels
        assert s.info["target_band"] == s.info["speed_band"] == band
        lo, hi = {"below": (0.0, 0.8), "near": (0.8, 1.2), "above": (1.2, np.inf)}[band]
        assert lo <= s.info["speed_ratio"] < hi
        assert all(s.info[k] == draws[0].info[k] for k in rotor_keys)
        assert s.record["k0"] == draws[0].record["k0"] and s.record["m2"] == draws[0].record["m2"]
        if preset == "seed001":               # its rad_s range: the band inside 300-1500 rad/s
            assert 300.0 <= s.record["omega"] <= 1500.0
    assert len({s.record["unbalance_phase"] for s in draws}) == 3


def test_unbalance_that_cannot_reach_its_grade_in_the_band_is_drawn_healthy_and_inactive():
    table = {"presets": ["lab"], "speed": {"ratio": [0.3, 0.8]}}
    unreachable = parse_config({**table, "unbalance": {"max_eccentricity_um": 10.0}})
    tight = parse_config({**table, "unbalance": {"max_eccentricity_um": 60.0}})
    rid = next(i for i in range(64) if labels_of(target_class(tight, i))["unbalance"])
    s = sample_scenario(unreachable, rid)
    assert s.labels["unbalance"] == 1 and s.info["unbalance_unreachable"]
    assert s.info["unbalance_grade_mm_s"] <= unreachable.unbalance_healthy_grade.high * (1 + 1e-9)
    facts = {"contact_fraction": 1.0, "liftoff_fraction": 1.0}
    assert "unbalance" in inactive_faults(s.labels, {**s.info, **facts})
    # reachable in the upper part of the band only: the speed moves there, the grade holds
    s = sample_scenario(tight, rid)
    need = tight.unbalance_fault_grade.low * 1e-3 / tight.max_unbalance_e
    assert not s.info["unbalance_unreachable"] and s.record["omega"] >= need
    assert s.info["unbalance_grade_mm_s"] >= tight.unbalance_fault_grade.low * (1 - 1e-9)
    assert s.info["speed_band"] == "below"


def test_unbalanced_design_draws_cells_per_record(tiny_table):
    tiny_table.update(balanced=False, n_records=64)
    cfg = parse_config(tiny_table)
    designs = [record_design(cfg, i) for i in range(64)]
    assert {d.band for d in designs} == {"below", "near"}
    assert designs == [record_design(cfg, i) for i in range(64)]


def test_a_list_of_breathing_laws_is_each_cracked_records_last_draw():
    from rotorfault.simulate.config_values import ConfigError
    from rotorfault.simulate.dataset_store import _config_from_dict

    table = {"presets": ["lab", "seed001"], "seed": 5}
    both = parse_config({**table, "crack": {"model": ["cosine", "switching"]}})
    one = parse_config({**table, "crack": {"model": "switching"}})
    assert both.crack_model == ("cosine", "switching") and one.crack_model == "switching"
    assert parse_config({**table, "crack": {"model": ["switching"]}}).crack_model == "switching"
    assert both.fingerprint() != one.fingerprint()
    assert _config_from_dict(both.to_dict()) == both            # as dataset.json keeps it
    drawn = []
    for rid in range(64):
        a, b = sample_scenario(both, rid), sample_scenario(one, rid)
        assert a.info == b.info and a.record_seed == b.record_seed
        if a.labels["crack"]:
            # everything but the law is what a single law draws
            assert {**a.record, "crack_model": "switching"} == b.record
            drawn.append(a.record["crack_model"])
        else:
            assert a.record == b.record
    assert len(drawn) == 32 and 0.3 < drawn.count("switching") / len(drawn) < 0.7
    for bad in (["cosine", "cosine"], [], ["cosine", "hinge"], 3):
        with pytest.raises(ConfigError, match="crack.model"):
            parse_config({**table, "crack": {"model": bad}})
    with pytest.raises(ConfigError, match="crack.reference"):       # one reference, no list
        parse_config({**table, "crack": {"reference": ["weight"]}})
