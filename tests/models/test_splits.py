"""Leakage-safe splits."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from rotorfault.models import holdout_split


@pytest.fixture
def meta():
    rng = np.random.default_rng(0)
    n = 200
    return pd.DataFrame({"record_id": np.arange(n), "good": np.arange(n) % 17 != 0,
                         "speed_ratio": rng.uniform(0.3, 2.2, n),
                         "factor_k0": rng.uniform(0.8, 1.25, n)})


def test_record_split_is_disjoint_seeded_and_good_only(meta):
    tr, te = holdout_split(meta, "record", test_fraction=0.25, seed=1)
    assert not set(tr) & set(te)
    assert set(tr) | set(te) == set(meta.loc[meta["good"], "record_id"])
    assert abs(len(te) / (len(tr) + len(te)) - 0.25) < 0.01
    tr2, te2 = holdout_split(meta, "record", test_fraction=0.25, seed=1)
    np.testing.assert_array_equal(te, te2)


@pytest.mark.parametrize(("by", "column"), [("speed", "speed_ratio"), ("rotor", "factor_k0")])
def test_range_splits_hold_out_a_range_never_seen_in_training(meta, by, column):
    tr, te = holdout_split(meta, by, test_fraction=0.5)
    values = meta.set_index("record_id")[column]
    assert values.loc[te].min() > values.loc[tr].max()


def test_bad_split_arguments(meta):
    with pytest.raises(ValueError, match="unknown split 'time'; valid: record, speed, rotor"):
        holdout_split(meta, "time")
    with pytest.raises(ValueError, match="test_fraction"):
        holdout_split(meta, test_fraction=1.5)
    with pytest.raises(ValueError, match="no column 'factor_m2'"):
        holdout_split(meta, "rotor", parameter="factor_m2")
