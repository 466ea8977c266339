"""Time-domain statistics."""

from __future__ import annotations

import numpy as np
import pytest

from rotorfault.features import time_statistics

T = np.arange(200_000) / 200_000.0


@pytest.mark.parametrize("level", [0.3, 0.5, 0.8, 0.95])
def test_clipped_sine_clip_fraction_matches_the_clip_level(level):
    x = np.clip(np.sin(2 * np.pi * 13 * T), -level, level)
    expected = 1 - 2 / np.pi * np.arcsin(level)       # share of time beyond the clip level
    assert time_statistics(x)["clip_fraction"] == pytest.approx(expected, abs=0.01)


def test_sine_statistics():
    s = time_statistics(3 * np.sin(2 * np.pi * 13 * T) + 100.0)
    assert s["rms"] == pytest.approx(3 / np.sqrt(2), rel=1e-6)
    assert s["peak_to_peak"] == pytest.approx(6.0, rel=1e-6)
    assert s["crest_factor"] == pytest.approx(np.sqrt(2), rel=1e-6)
    assert s["kurtosis"] == pytest.approx(-1.5, abs=1e-3)
    assert s["skewness"] == pytest.approx(0.0, abs=1e-6)
    assert s["clip_fraction"] < 0.05


def test_gaussian_noise_kurtosis_and_constant_signal():
    rng = np.random.default_rng(0)
    s = time_statistics(rng.standard_normal((3, 100_000)))
    assert np.all(np.abs(s["kurtosis"]) < 0.05)
    c = time_statistics(np.full(100, 4.2))
    assert c["rms"] == 0 and c["kurtosis"] == 0 and c["clip_fraction"] == 0


def test_bad_clip_tolerance():
    with pytest.raises(ValueError, match="clip_tolerance"):
        time_statistics(np.zeros(10), clip_tolerance=0.7)
