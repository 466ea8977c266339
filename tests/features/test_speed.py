"""Speed from the signals or a keyphasor."""

from __future__ import annotations

import numpy as np
import pytest

from rotorfault.features import estimate_speed, speed_from_keyphasor

FS = 10_000.0
T = np.arange(10_000) / FS


@pytest.mark.parametrize("fr", [17.3, 52.71, 190.4])
def test_speed_from_pure_unbalance_response(fr):
    x, y = 3 * np.cos(2 * np.pi * fr * T), 2 * np.sin(2 * np.pi * fr * T)
    assert estimate_speed(x + 1.0, y - 5.0, FS) == pytest.approx(fr, rel=1e-3)


def test_speed_with_whirl_line_comparable_to_1x():
    fr = 41.37
    x = np.cos(2 * np.pi * fr * T) + 0.6 * np.cos(4 * np.pi * fr * T)
    y = np.sin(2 * np.pi * fr * T) + 0.7 * np.cos(2 * np.pi * 0.44 * fr * T)
    assert estimate_speed(x, y, FS) == pytest.approx(fr, rel=1e-3)


def test_keyphasor_gives_the_speed_exactly():
    fr = 24.7
    kp = (np.mod(2 * np.pi * fr * T, 2 * np.pi) < 0.3).astype(float)
    assert speed_from_keyphasor(kp, FS) == pytest.approx(fr, rel=1e-4)
    noise = np.random.default_rng(0).standard_normal((2, T.size))
    assert estimate_speed(noise[0], noise[1], FS, keyphasor=kp) == pytest.approx(fr, rel=1e-4)


def test_speed_bad_input():
    with pytest.raises(ValueError, match="constant"):
        estimate_speed(np.zeros(1000), np.zeros(1000), FS)
    with pytest.raises(ValueError, match="pulse"):
        speed_from_keyphasor(np.r_[np.zeros(500), np.ones(500)], FS)
    with pytest.raises(ValueError, match="speed_range_hz"):
        estimate_speed(np.ones(1000), np.zeros(1000), FS, speed_range_hz=(10.0, 5.0))
