"""Scenario sampling: per-record streams, balanced targets, physical label thresholds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorfault.simulate.config import load_config
from rotorfault.simulate.labels import N_CLASSES, class_id, class_name, labels_of
from rotorfault.simulate.sampling import (
    active_labels,
    inactive_faults,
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
