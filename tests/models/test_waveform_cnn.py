"""WaveformCNN: learns a small generated set, deterministic, persistence round trip, bad
input."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from sklearn.exceptions import NotFittedError

from rotorfault.models import (
    ModelFileError,
    WaveformCNN,
    load,
    multilabel_report,
    resample_to_revolutions,
    save,
)
from rotorfault.models.waveform_cnn import cnn_inputs
from rotorfault.simulate.config import parse_config
from rotorfault.simulate.dataset import generate_dataset
from rotorfault.simulate.labels import FAULT_LABELS


@pytest.fixture(scope="module")
def waves(tmp_path_factory):
    """Lab records of two independent seeds, resampled to 64 samples/rev x 16 revs (shape
    only), with the medium and the log RMS (size) as constant context channels."""
    base = {"name": "cnn", "n_records": 160, "shard_size": 160, "presets": ["lab"],
            "max_attempts": 3, "record": {"duration_s": 0.5, "fs_hz": 5000.0},
            "speed": {"ratio": [0.6, 1.3]}, "overrides": {"transient_s": 0.6}}
    out = {}
    for split, seed in (("train", 1), ("test", 2)):
        ds = generate_dataset(tmp_path_factory.mktemp(split), parse_config({**base,
                                                                           "seed": seed}))
        ids = ds.good
        meta = ds.metadata.iloc[ids]
        sig = ds.signals(ids, channels=["disk_x", "disk_y", "journal_x", "journal_y"],
                         snr_db=30.0)
        X = cnn_inputs(sig, ds.fs, meta["speed_hz"].to_numpy(), meta["fluid"].to_numpy())
        out[split] = (X, meta[list(FAULT_LABELS)].to_numpy())
    return out


def test_cnn_learns_coexisting_faults_above_chance_on_a_held_out_seed(waves):
    """Measured here (128 training records): exact match 0.35 (chance 1/16), ROC-AUC unbalance
    0.97, rub 0.95, looseness 0.94, crack 0.54 (its 2X is hidden at these speeds and
    unbalances, as for the feature model)."""
    X, Y = waves["train"]
    Xt, Yt = waves["test"]
    model = WaveformCNN(random_state=0).fit(X, Y)
    r = multilabel_report(Yt, model.predict(Xt), model.predict_proba(Xt),
                          label_names=model.label_names_)
    assert r["exact_match"] > 0.2                   # chance: 1/16
    auc = r["per_label"].set_index("label")["roc_auc"]
    assert auc["rub"] > 0.85 and auc["looseness"] > 0.8 and auc["unbalance"] > 0.85


def test_cnn_is_deterministic_and_round_trips(waves, tmp_path):
    X, Y = waves["train"]
    a = WaveformCNN(epochs=3, random_state=5).fit(X, Y)
    b = WaveformCNN(epochs=3, random_state=5).fit(X, Y)
    np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))
    path = save(a, tmp_path / "cnn")
    back = load(path)
    np.testing.assert_array_equal(back.predict_proba(X), a.predict_proba(X))
    (path / "weights.pt").write_bytes(b"not a state dict")
    with pytest.raises(ModelFileError, match="checksum"):
        load(path)


def test_cnn_bad_input():
    with pytest.raises(NotFittedError):
        WaveformCNN().predict(np.zeros((2, 2, 64), dtype=np.float32))
    rng = np.random.default_rng(0)
    X = rng.standard_normal((20, 2, 64)).astype(np.float32)
    y = rng.integers(0, 2, (20, 4))
    with pytest.raises(ValueError, match="0/1 labels"):
        WaveformCNN(epochs=1).fit(X, y * 3)
    m = WaveformCNN(epochs=1).fit(X, y)
    with pytest.raises(ValueError, match="trained on \\(2, 64\\)"):
        m.predict(X[:, :, :32])
    X[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        m.predict(X)
    with pytest.raises(ValueError, match="revolutions"):
        resample_to_revolutions(np.zeros((1, 2, 1000)), 1000.0, 5.0)
    with pytest.raises(ValueError, match="epochs=0"):
        WaveformCNN(epochs=0).fit(X, y)


def test_train_cnn_model_on_denoised_waveforms(tmp_path, tiny_table):
    """``denoise`` cleans the noisy waveforms before the network; the rule is stored on the
    card and ``evaluate_model`` applies it again."""
    from rotorfault.models.training import _cnn_design, evaluate_model, train_cnn_model

    tiny_table.update(n_records=24, shard_size=24)
    tiny_table["record"]["duration_s"] = 0.5
    tiny_table["speed"] = {"ratio": [0.9, 1.2]}            # >= 16 revolutions in 0.5 s
    ds = generate_dataset(tmp_path / "d", parse_config(tiny_table))
    model, info = train_cnn_model(ds, denoise="universal", epochs=2, snr_range=(0, 10))
    assert info["denoise"] == "universal"
    raw, Y, _ = _cnn_design(ds, ds.good, 5.0)
    clean, _, _ = _cnn_design(ds, ds.good, None)
    den, _, _ = _cnn_design(ds, ds.good, 5.0, denoise="universal")
    # the shape channels of the denoised inputs sit closer to the noise-free ones (measured:
    # mean error 0.21 against 0.25; the 64-point revolution grid already drops the noise above
    # 32X, and the denoising keeps the band below about 12X untouched)
    shapes = slice(0, 4)
    assert (np.abs(den[:, shapes] - clean[:, shapes]).mean()
            < 0.9 * np.abs(raw[:, shapes] - clean[:, shapes]).mean())
    path = save(model, tmp_path / "cnn", extra={"trained_on": info})
    report = evaluate_model(path, ds, snrs=(5.0,))
    expected = multilabel_report(Y, model.predict(den), model.predict_proba(den),
                                 label_names=model.label_names_)
    assert report["exact_match"] == expected["exact_match"]
    pd.testing.assert_frame_equal(report["per_label"], expected["per_label"])
    with pytest.raises(ValueError, match="denoise='median' is not one of"):
        train_cnn_model(ds, denoise="median")


def test_cnn_validation_split_keeps_each_group_on_one_side():
    """A record and its training twins (one group) are validated together or trained on
    together, about ``validation_fraction`` of the records validated; bad groups are refused."""
    groups = np.repeat(np.arange(40), [1, 2, 3, 4] * 10)         # 100 records in 40 groups
    model = WaveformCNN(validation_fraction=0.2)
    val, tr = model._validation_split(groups.size, groups, np.random.default_rng(3))
    assert np.intersect1d(groups[val], groups[tr]).size == 0
    assert np.union1d(val, tr).size == groups.size and 18 <= val.size <= 24
    plain_val, _ = model._validation_split(groups.size, None, np.random.default_rng(3))
    assert plain_val.size == 20
    rng = np.random.default_rng(0)
    X = rng.standard_normal((20, 2, 64)).astype(np.float32)
    y = rng.integers(0, 2, (20, 4))
    with pytest.raises(ValueError, match="groups must have shape \\(20,\\)"):
        WaveformCNN(epochs=1).fit(X, y, groups=np.zeros(19))
    with pytest.raises(ValueError, match="at least two groups"):
        WaveformCNN(epochs=1).fit(X, y, groups=np.zeros(20))
    a = WaveformCNN(epochs=2).fit(X, y, groups=np.arange(20) // 2)
    b = WaveformCNN(epochs=2).fit(X, y, groups=np.arange(20) // 2)
    np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))


def test_synchronous_residuals_keep_the_harmonics_and_average_the_noise_away():
    """Mean and 1X removed exactly; a 2X line stays in the first block and in the average;
    the average's noise falls by about the square root of the blocks, and a line that does
    not repeat every block (0.37X) is averaged away."""
    from rotorfault.models.waveform_cnn import synchronous_residuals

    fs, f, n = 8192.0, 40.0, 8192                    # 40 revolutions: 10 blocks of 4
    t = np.arange(n) / fs
    rng = np.random.default_rng(4)
    ones = 3.0 + 2.0 * np.cos(2 * np.pi * f * t + 0.4)             # DC and 1X only
    two = 0.2 * np.cos(4 * np.pi * f * t + 1.1)
    slow = 0.2 * np.cos(2 * np.pi * 0.37 * f * t)
    noise = 0.2 * rng.standard_normal(n)
    sig = np.stack([ones, ones + two, ones + two + noise, ones + slow])[:, None, :]
    first, avg, share, blocks = synchronous_residuals(sig, fs, f, n_revs=4)
    assert blocks.tolist() == [10] * 4
    assert share[0] < 1e-3 and abs(share[1] - 0.2 / 2.0) < 2e-3
    # the 2X shape, unit RMS: the same in the first block and in the average
    np.testing.assert_allclose(first[1], avg[1], atol=5e-3)    # linear interpolation
    ref = avg[1] * np.sqrt(np.mean(two**2))              # back to signal units
    scale = share[2] * np.sqrt(np.mean((sig[2, 0] - sig[2, 0].mean()) ** 2))
    err_first = np.std(first[2] * scale - ref)
    err_avg = np.std(avg[2] * scale - ref)
    assert 2.0 < err_first / err_avg < 5.0                 # sqrt(10) = 3.2
    assert np.std(avg[3]) < 0.2 * np.std(first[3])         # 0.37X: not synchronous
    with pytest.raises(ValueError, match="max_blocks=0"):
        synchronous_residuals(sig, fs, f, n_revs=4, max_blocks=0)
    with pytest.raises(ValueError, match="revolutions"):
        synchronous_residuals(sig, fs, f, n_revs=64)


def test_a_network_of_the_first_input_layout_is_evaluated_on_its_prefix(tmp_path, tiny_table):
    """A CNN saved before the residual channels (layout 1: the shapes and two context
    channels) reads the first channels of today's inputs; a channel count of neither layout
    is refused in one line."""
    from rotorfault.models.training import _cnn_design, evaluate_model
    from rotorfault.models.waveform_cnn import cnn_input_version

    tiny_table.update(n_records=24, shard_size=24)
    tiny_table["record"]["duration_s"] = 0.5
    tiny_table["speed"] = {"ratio": [0.9, 1.2]}
    ds = generate_dataset(tmp_path / "d", parse_config(tiny_table))
    X, Y, _ = _cnn_design(ds, ds.good, None, 4)
    assert X.shape[1] == 16 and cnn_input_version(16, 4) == 2
    old = WaveformCNN(epochs=1).fit(X[:, :6], Y)
    report = evaluate_model(old, ds)
    expected = multilabel_report(Y, old.predict(X[:, :6]), old.predict_proba(X[:, :6]),
                                 label_names=old.label_names_)
    assert report["exact_match"] == expected["exact_match"]
    odd = WaveformCNN(epochs=1).fit(X[:, :9], Y)
    with pytest.raises(ValueError, match="9 input channels, which is no CNN input layout"):
        evaluate_model(odd, ds)
