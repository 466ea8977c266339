"""Training tables of the feature model: a drawn SNR per record, then a noise-free copy."""

from __future__ import annotations

import numpy as np
import pytest

from rotorfault.models.training import train_feature_model, training_snrs
from rotorfault.simulate.config import parse_config
from rotorfault.simulate.dataset import generate_dataset


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory, tiny_table_module):
    cfg = parse_config({**tiny_table_module, "n_records": 24, "shard_size": 24,
                        "record": {"duration_s": 0.5, "fs_hz": 5000.0},
                        "speed": {"ratio": [0.5, 1.5]}})
    return generate_dataset(tmp_path_factory.mktemp("copies") / "ds", cfg)


def test_training_snrs_draw_then_a_clean_copy(tiny_dataset):
    ds = tiny_dataset
    snrs = training_snrs(ds, (0.0, 40.0), 3, draws=2)
    assert len(snrs) == 3 and snrs[-1] is None
    for s in snrs[:2]:
        assert s.shape == (ds.good.size,) and np.all((s >= 0) & (s <= 40))
    assert not np.array_equal(snrs[0], snrs[1])          # draw k from seed + k
    again = training_snrs(ds, (0.0, 40.0), 4, draws=1, clean=False)
    np.testing.assert_array_equal(again[0], snrs[1])
    assert training_snrs(ds, None, 0) == [None]          # clean training: one clean table
    with pytest.raises(ValueError, match="draws"):
        training_snrs(ds, (0.0, 40.0), 0, draws=-1)
    with pytest.raises(ValueError, match="at least one"):
        training_snrs(ds, (0.0, 40.0), 0, draws=0, clean=False)


def test_feature_model_trains_on_each_record_noisy_and_clean(tiny_dataset):
    ds = tiny_dataset
    progress = []
    _, info = train_feature_model(ds, seed=0, max_iter=5,
                                  progress=lambda d, n: progress.append((d, n)))
    n = ds.good.size
    assert info["n_records"] == n and info["n_rows"] == 2 * n and info["clean_copy"] is True
    assert progress[-1] == (2 * n, 2 * n)                # one bar over both copies
    _, info = train_feature_model(ds, seed=0, max_iter=5, clean_copy=False)
    assert info["n_rows"] == n and info["clean_copy"] is False
