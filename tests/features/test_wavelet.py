"""Wavelet threshold denoising (Donoho-Johnstone) and packet energies."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from rotorfault.features import (
    denoise_records,
    extract_features,
    noise_sigma,
    packet_band_energies,
    wavelet_denoise,
)
from rotorfault.features.wavelet import synchronous_level

FS = 10_000.0
T = np.arange(10_000) / FS
CLEAN = (np.cos(2 * np.pi * 30 * T) + 0.3 * np.cos(2 * np.pi * 60 * T + 1)
         + 0.1 * np.cos(2 * np.pi * 90 * T))


def _snr(est):
    return 10 * np.log10(CLEAN.var() / np.var(est - CLEAN))


@pytest.mark.parametrize("snr_in", [0.0, 10.0])
@pytest.mark.parametrize("rule", ["universal", "sure", "bayes"])
@pytest.mark.parametrize("mode", ["soft", "hard"])
def test_each_rule_improves_snr_by_at_least_3_db(snr_in, rule, mode):
    """Measured on this signal: +5.2 to +15.9 dB (universal soft is the weakest)."""
    rng = np.random.default_rng(int(snr_in) + 7)
    noisy = CLEAN + np.sqrt(CLEAN.var() / 10 ** (snr_in / 10)) * rng.standard_normal(T.size)
    gain = _snr(wavelet_denoise(noisy, rule=rule, mode=mode)) - snr_in
    assert gain >= 3.0


def test_noise_sigma_from_mad_of_finest_details():
    rng = np.random.default_rng(2)
    assert noise_sigma(CLEAN + 0.2 * rng.standard_normal(T.size)) == pytest.approx(0.2, rel=0.05)


@pytest.mark.parametrize("signal", [np.zeros(1000), np.full(1000, -68e-6)])
def test_zero_and_constant_input_return_themselves_without_warnings(signal):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = wavelet_denoise(signal)
    np.testing.assert_array_equal(out, signal)


def test_denoise_keeps_shape_axis_and_mean():
    rng = np.random.default_rng(5)
    x = np.stack([CLEAN, 2 * CLEAN]) + 5.0 + 0.3 * rng.standard_normal((2, T.size))
    out = wavelet_denoise(x.T, axis=0)
    assert out.shape == x.T.shape
    np.testing.assert_allclose(out.mean(axis=0), x.mean(axis=1), atol=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"rule": "magic"}, "unknown rule 'magic'; valid: universal, sure, bayes"),
     ({"mode": "medium"}, "unknown mode 'medium'; valid: soft, hard"),
     ({"wavelet": "nope"}, "unknown wavelet 'nope'"),
     ({"level": 99}, "level=99 must be an integer in 1..")],
)
def test_invalid_choices_list_the_valid_ones(kwargs, message):
    with pytest.raises(ValueError, match=message):
        wavelet_denoise(CLEAN, **kwargs)


def test_packet_energies_put_a_tone_in_its_band():
    e = packet_band_energies(np.sin(2 * np.pi * 3000 * T), level=3)   # 3 kHz of 5 kHz: band 4
    assert int(np.argmax(e)) == 4 and e.sum() == pytest.approx(1.0)


@pytest.mark.parametrize("rule", ["universal", "sure", "bayes"])
@pytest.mark.parametrize("mode", ["soft", "hard"])
def test_compiled_denoising_equals_the_pywavelets_reference(rule, mode):
    from rotorfault.features.wavelet import RULES, _denoise_rows

    rng = np.random.default_rng(11)
    x = CLEAN + 0.4 * rng.standard_normal((3, T.size))
    fast = wavelet_denoise(x, level=3, rule=rule, mode=mode)          # 10000 % 8 == 0
    reference = _denoise_rows(x, "sym8", 3, RULES[rule], mode, T.size)   # pywt wavedec/waverec
    np.testing.assert_allclose(fast, reference, rtol=0, atol=1e-12)


@pytest.mark.parametrize("wavelet", ["db4", "sym8", "haar"])
def test_packet_energies_equal_pywavelets_wavelet_packet(wavelet):
    import pywt

    rng = np.random.default_rng(4)
    x = rng.standard_normal(4096) + np.sin(0.9 * np.arange(4096))
    ours = packet_band_energies(x, wavelet=wavelet, level=3)
    wp = pywt.WaveletPacket(x - x.mean(), wavelet, mode="periodization", maxlevel=3)
    ref = np.array([np.sum(node.data**2) for node in wp.get_level(3, "freq")])
    np.testing.assert_allclose(ours, ref / ref.sum(), rtol=0, atol=1e-12)


def test_denoise_records_keeps_each_records_harmonics_and_is_what_the_table_uses():
    rng = np.random.default_rng(3)
    slow = np.stack([CLEAN, np.roll(CLEAN, 40)])                      # 30 Hz rotor
    fast = np.stack([np.cos(2 * np.pi * 150 * T), np.sin(2 * np.pi * 150 * T)])   # 150 Hz
    clean = np.stack([slow, fast])
    noisy = clean + 0.5 * rng.standard_normal(clean.shape)
    out = denoise_records(noisy, FS, [30.0, 150.0])
    # each record at its own depth: the approximation keeps 12X of its own speed
    assert synchronous_level(FS, 30.0) == 3 and synchronous_level(FS, 150.0) == 1
    for k in range(2):
        np.testing.assert_allclose(out[k], wavelet_denoise(
            noisy[k], level=synchronous_level(FS, [30.0, 150.0][k])))
        # measured: error variance 0.13 / 0.49 of the noise's (slow / fast rotor)
        assert np.var(out[k] - clean[k]) < 0.6 * np.var(noisy[k] - clean[k])
    table = extract_features(noisy, FS, speed=[30.0, 150.0], denoise="universal")
    np.testing.assert_allclose(table.to_numpy(), extract_features(
        out, FS, speed=[30.0, 150.0]).to_numpy(), equal_nan=True)


@pytest.mark.parametrize("kwargs, match", [
    ({"signals": np.zeros((2, 100))}, "shape"),
    ({"signals": np.full((1, 2, 100), np.nan)}, "finite"),
    ({"fs": 0.0}, "fs"),
    ({"speed_hz": [10.0, -1.0]}, "speed_hz"),
    ({"speed_hz": [10.0, 11.0, 12.0]}, "one per record"),
    ({"rule": "median"}, "unknown rule"),
])
def test_denoise_records_bad_input(kwargs, match):
    args = {"signals": np.ones((2, 2, 100)), "fs": 1000.0, "speed_hz": 10.0, **kwargs}
    with pytest.raises(ValueError, match=match):
        denoise_records(**args)
