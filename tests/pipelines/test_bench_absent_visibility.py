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
    crack = bench.counterfactual(base, "crack", cfg, np.random.default_rng(0))
    assert cfg.crack_depth.low <= crack["crack_depth"] <= cfg.crack_depth.high
    assert 0.0 <= crack["crack_beta"] < 2 * math.pi and not crack["rub"]
    rub = bench.counterfactual(base, "rub", cfg, np.random.default_rng(0))
    r_static, r_free = _free_orbit(rub)
    ratio = (rub["rub_clearance"] - r_static) / (r_free - r_static)
    assert rub["rub"] and cfg.rub_clearance_ratio.low <= ratio <= cfg.rub_clearance_ratio.high
    closer = bench.counterfactual(base, "rub", cfg, np.random.default_rng(0), shrink=2)
    assert closer["rub_clearance"] < rub["rub_clearance"]             # a retry comes closer
    assert base["crack_depth"] == 0.0 and not base["rub"]              # the record untouched
    with pytest.raises(ValueError, match="fault must be one of"):
        bench.counterfactual(base, "looseness", cfg, np.random.default_rng(0))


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
