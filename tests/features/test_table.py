"""The feature table: stable documented columns, units, batching, options, bad input."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from rotorfault.features import extract_features, feature_names

FS = 10_000.0
T = np.arange(10_000) / FS


def _record(fr=29.3, a1=50e-6, a2=10e-6, whirl=0.0, offset=-60e-6):
    th = 2 * np.pi * fr * T
    x = a1 * np.cos(th) + a2 * np.cos(2 * th + 0.4) + whirl * np.cos(0.44 * th)
    y = a1 * np.sin(th) + a2 * np.sin(2 * th + 0.4) + offset
    return np.stack([x, y])


def test_columns_are_the_documented_stable_names():
    frame = extract_features(_record(), FS, speed=29.3)
    assert list(frame.columns) == feature_names()
    doc = __import__("rotorfault.features.table", fromlist=["x"]).__doc__
    for token in ("{c}_amp_", "{c}_ratio_", "fullspec_bw_fw_1x", "orbit_ellipticity",
                  "poincare_p2", "{c}_wp{k}", "{c}_band_sub"):
        assert token in doc
    assert len(set(frame.columns)) == len(frame.columns)


def test_amplitudes_in_micrometres_and_ratios_to_1x():
    row = extract_features(_record(), FS, speed=29.3).iloc[0]
    assert row["x_amp_1x_um"] == pytest.approx(50.0, rel=1e-6)
    assert row["y_amp_2x_um"] == pytest.approx(10.0, rel=1e-6)
    assert row["x_ratio_2x"] == pytest.approx(0.2, rel=1e-6)
    assert row["x_phase_2x_rel_deg"] == pytest.approx(np.degrees(0.4), abs=0.01)
    assert row["fullspec_fw_1x_um"] == pytest.approx(50.0, rel=1e-6)
    assert row["fullspec_bw_fw_1x"] == pytest.approx(0.0, abs=1e-6)
    assert row["orbit_inner_loops"] == 0 and row["orbit_precession"] == 1
    assert row["speed_estimated"] == 0


def test_ratios_do_not_depend_on_the_scale_of_the_machine():
    small = extract_features(_record(), FS, speed=29.3).iloc[0]
    big = extract_features(10 * _record(), FS, speed=29.3).iloc[0]
    for col in ("x_ratio_2x", "orbit_ellipticity", "x_kurtosis", "fullspec_bw_fw_1x",
                "x_band_2x3x", "x_wp1"):
        assert big[col] == pytest.approx(small[col], rel=1e-6, abs=1e-12)


def test_line_snr_reads_a_line_against_the_noise_floor_at_any_noise_level():
    """An amplitude cannot say whether a 2X is there when the noise level is unknown; the
    line-to-floor ratio can: about 0 dB without the line, whatever the noise, and the line's
    own SNR with it."""
    rng = np.random.default_rng(3)
    base = np.stack([_record(a2=0.0)] * 40)
    rows = {}
    for sigma in (0.2e-6, 2e-6):
        floor = sigma * np.sqrt(6 / T.size)            # a noise line's rms amplitude
        for a2 in (0.0, 20 * floor):
            th = 2 * np.pi * 29.3 * T
            line = a2 * np.stack([np.cos(2 * th), np.sin(2 * th)])
            sig = base + line + sigma * rng.standard_normal(base.shape)
            frame = extract_features(sig, FS, speed=29.3)
            rows[sigma, a2 > 0] = frame
            assert frame["x_floor_um"].median() == pytest.approx(floor * 1e6, rel=0.1)
    for sigma in (0.2e-6, 2e-6):
        absent, present = rows[sigma, False]["x_snr_2x_db"], rows[sigma, True]["x_snr_2x_db"]
        assert -6.0 < absent.median() < 3.0                  # Rayleigh amplitude over its rms
        assert present.median() == pytest.approx(20 * np.log10(20), abs=1.5)
    # the amplitude of an absent 2X grows with the noise (10x here), its SNR does not
    quiet, loud = rows[0.2e-6, False], rows[2e-6, False]
    assert loud["x_amp_2x_um"].median() > 5 * quiet["x_amp_2x_um"].median()
    assert loud["x_snr_2x_db"].median() == pytest.approx(quiet["x_snr_2x_db"].median(), abs=2)


def test_batch_equals_records_one_by_one_and_speed_is_estimated():
    batch = np.stack([_record(fr=25.1), _record(fr=61.7, whirl=20e-6)])
    both = extract_features(batch, FS, speed=[25.1, 61.7])
    one = extract_features(batch[1], FS, speed=61.7)
    pd.testing.assert_frame_equal(both.iloc[[1]].reset_index(drop=True), one)
    est = extract_features(batch, FS)
    np.testing.assert_allclose(est["speed_hz"], [25.1, 61.7], rtol=1e-3)
    assert (est["speed_estimated"] == 1).all()
    assert both["x_nonsync_ratio"].iloc[1] == pytest.approx(0.44, abs=0.01)


def test_short_records_leave_close_subharmonics_nan():
    rec = _record(fr=15.0)                        # 15 revolutions < 24
    row = extract_features(rec, FS, speed=15.0).iloc[0]
    assert np.isnan(row["x_amp_0p25x_um"]) and np.isnan(row["x_amp_0p33x_um"])
    assert row["x_amp_1x_um"] == pytest.approx(50.0, rel=1e-6)


@pytest.mark.parametrize("rule", ["universal", "sure", "bayes"])
def test_denoise_option_brings_statistics_back_and_keeps_the_lines(rule):
    rng = np.random.default_rng(0)
    noisy = _record() + 20e-6 * rng.standard_normal((2, T.size))
    clean = extract_features(_record(), FS, speed=29.3)
    raw = extract_features(noisy, FS, speed=29.3)
    den = extract_features(noisy, FS, speed=29.3, denoise=rule)
    # denoising brings the noise-dominated statistics back towards the clean record ...
    assert abs(den["x_kurtosis"][0] - clean["x_kurtosis"][0]) < 0.5 * abs(
        raw["x_kurtosis"][0] - clean["x_kurtosis"][0])
    # ... and leaves the synchronous lines (and the noise sharing their band) alone
    assert den["x_amp_1x_um"][0] == pytest.approx(raw["x_amp_1x_um"][0], rel=1e-3)
    assert den["x_amp_2x_um"][0] == pytest.approx(raw["x_amp_2x_um"][0], rel=1e-3)


def test_unknown_denoise_rule_lists_the_valid_ones():
    noisy = _record()
    with pytest.raises(ValueError, match="unknown denoise rule 'x'; valid: universal, sure"):
        extract_features(noisy, FS, speed=29.3, denoise="x")


@pytest.mark.parametrize(
    ("signals", "kwargs", "message"),
    [
        (np.zeros((3, 10_000)), {}, "shape \\(2, n\\) or \\(n_records, 2, n\\)"),
        (np.full((2, 10_000), np.nan), {"speed": 30.0}, "NaN"),
        (None, {"speed": 3.0}, "revolutions; features need at least 4"),
        (None, {"speed": 30.0, "fs": 500.0}, "below twice the 10X line"),
        (None, {"speed": [30.0, 40.0]}, "one value or one per record"),
        (None, {"speed": -5.0}, "speed must be positive"),
    ],
)
def test_bad_input_raises_clear_value_error(signals, kwargs, message):
    sig = _record() if signals is None else signals
    fs = kwargs.pop("fs", FS)
    with pytest.raises(ValueError, match=message):
        extract_features(sig, fs, **kwargs)
