"""The counterfactuals of benchmarks/bench_absent_visibility.py: a fault added as the
generator adds it, and its d' as the twins' (issue 11)."""

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import bench_absent_visibility as bench  # noqa: E402

from rotorfault.simulate import make_record  # noqa: E402
from rotorfault.simulate.config import load_config  # noqa: E402
from rotorfault.simulate.sampling import _free_orbit  # noqa: E402


@pytest.fixture(scope="module")
def cfg():
    return load_config()


def test_an_added_crack_and_stator_are_drawn_inside_the_config(cfg):
    base = make_record("lab", omega=300.0, unbalance_e=20e-6)
    crack = bench.counterfactual(base, "crack", cfg, bench.draw_rng(0, 3, "crack", 0))
    assert cfg.crack_depth.low <= crack["crack_depth"] <= cfg.crack_depth.high
    assert 0.0 <= crack["crack_beta"] < 2 * math.pi
    again = bench.counterfactual(base, "crack", cfg, bench.draw_rng(0, 3, "crack", 0))
    other = bench.counterfactual(base, "crack", cfg, bench.draw_rng(0, 4, "crack", 0))
    assert again == crack and other["crack_depth"] != crack["crack_depth"]   # per record
    rub = bench.counterfactual(base, "rub", cfg, bench.draw_rng(0, 3, "rub", 0))
    r_static, r_free = _free_orbit(rub)
    ratio = (rub["rub_clearance"] - r_static) / (r_free - r_static)
    assert rub["rub"] and cfg.rub_clearance_ratio.low <= ratio <= cfg.rub_clearance_ratio.high
    closer = bench.counterfactual(base, "rub", cfg, bench.draw_rng(0, 3, "rub", 0), shrink=2)
    assert closer["rub_clearance"] < rub["rub_clearance"]             # a retry comes closer
    with pytest.raises(ValueError, match="fault must be one of"):
        bench.counterfactual(base, "looseness", cfg, np.random.default_rng(0))
    with pytest.raises(ValueError, match="shrink must be"):
        bench.counterfactual(base, "rub", cfg, np.random.default_rng(0), shrink=-1)


def test_the_counterfactual_dprime_is_energy_over_the_noise():
    channels = ("disk_x", "disk_y")
    meta = pd.DataFrame({"record_id": [3, 5], "signal_power_disk_x": [4.0, 1.0],
                         "signal_power_disk_y": [1.0, 1.0]})
    effects = pd.DataFrame({"record_id": [3, 5], "fault": ["crack", "rub"],
                            "active": [True, False], "disk_x": [0.4, 1.0],
                            "disk_y": [0.0, 1.0]})
    d10 = bench.absent_dprime(effects, meta, channels, 10.0)
    # sigma^2 = P / 10 on x: d'^2 = 0.4 / 0.4; the untouched stator is no fault (NaN)
    assert d10.iloc[0] == pytest.approx(1.0) and math.isnan(d10.iloc[1])
    clean = bench.absent_dprime(effects, meta, channels, None)
    assert clean.iloc[0] == math.inf and math.isnan(clean.iloc[1])


def test_decidable_records_need_their_absent_faults_to_show_too():
    """Four records at 10 dB on one probe (powers 1, so sigma^2 = 0.1 per channel): a
    visible crack whose absent stator would show (decidable); a visible rub whose absent
    crack would hide (d' 3.2), called cracked; a healthy record whose stator is never
    touched (unknown); a crack too faint to be visible."""
    channels = ("disk_x", "disk_y")
    nan = float("nan")
    meta = pd.DataFrame({
        "record_id": [0, 1, 2, 3], "preset": ["lab"] * 4,
        "signal_power_disk_x": [1.0] * 4, "signal_power_disk_y": [1.0] * 4,
        "effect_energy_crack_disk_x": [20.0, nan, nan, 1.0],
        "effect_energy_crack_disk_y": [0.0, nan, nan, 0.0],
        "effect_energy_rub_disk_x": [nan, 20.0, nan, nan],
        "effect_energy_rub_disk_y": [nan, 0.0, nan, nan],
        "effect_energy_looseness_disk_x": [nan] * 4,
        "effect_energy_looseness_disk_y": [nan] * 4})
    truth = {"unbalance": [0, 0, 0, 0], "crack": [1, 0, 0, 1], "rub": [0, 1, 0, 0],
             "looseness": [0, 0, 0, 0]}
    calls = dict(truth, crack=[1, 1, 0, 0])
    scored = pd.DataFrame({"record_id": [0, 1, 2, 3], "snr_db": [10.0] * 4,
                           **{f"true_{k}": v for k, v in truth.items()},
                           **{f"call_{k}": v for k, v in calls.items()}})
    effects = pd.DataFrame({"record_id": [0, 1, 2, 2], "fault": ["rub", "crack", "crack", "rub"],
                            "active": [True, True, True, False],
                            "disk_x": [20.0, 1.0, 20.0, 0.0], "disk_y": [0.0] * 4})
    table = bench.decidable_table(scored, meta, effects, channels, [10.0])
    assert table["visible"].tolist() == [True, True, True, False]
    assert table["decidable"].tolist() == [True, False, False, False]
    assert table["absent_known"].tolist() == [True, True, False, True]
    res = bench.summary(table)["10"]
    assert res["visible"] == {"exact_match": pytest.approx(2 / 3), "n": 3}
    assert res["decidable"] == {"exact_match": 1.0, "n": 1} and res["unknown"] == 1
    fa = res["rub_only_crack_false_alarms"]
    assert fa["crack_would_hide"] == {"false_alarm_rate": 1.0, "n": 1}
    assert fa["crack_would_show"]["n"] == 0
