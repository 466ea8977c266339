"""Waterfall and full-spectrum cascades and orbits at chosen speeds, on analytic run-ups."""

from __future__ import annotations

import numpy as np
import pytest
from run_ups import FS, keyphasor_of, ramp

from rotorfault.features import full_spectrum_cascade, orbits_at_speeds, waterfall


def test_waterfall_follows_the_1x_line():
    t, sp, theta = ramp(20.0, 80.0, 8.0)
    w = waterfall(2.0 * np.cos(theta), FS, speed_hz=sp, nperseg=2048)
    peak = w.freqs_hz[w.amplitude.argmax(axis=-1)]
    np.testing.assert_allclose(peak, w.speed_hz, atol=FS / 2048)
    np.testing.assert_allclose(w.speed_hz, 20.0 + 7.5 * w.time_s, rtol=1e-6)
    assert not w.full and w.amplitude.shape == (w.speed_hz.size, 1025)


def test_full_spectrum_cascade_separates_forward_and_backward_whirl():
    t, sp, theta = ramp(20.0, 80.0, 8.0)
    x = np.cos(theta) + 0.4 * np.cos(2 * theta)
    y = np.sin(theta) - 0.4 * np.sin(2 * theta)               # 1X forward, 2X backward
    c = full_spectrum_cascade(x, y, FS, keyphasor=keyphasor_of(theta), nperseg=2048)
    assert c.full and c.freqs_hz.min() < 0
    peak = c.freqs_hz[c.amplitude.argmax(axis=-1)]
    np.testing.assert_allclose(peak, c.speed_hz, atol=2 * FS / 2048)
    back = c.amplitude[:, c.freqs_hz < 0].max(axis=-1)
    assert np.all((back > 0.3) & (back < 0.45))


def test_orbits_at_chosen_speeds():
    t, sp, theta = ramp(20.0, 80.0, 8.0)
    rng = np.random.default_rng(0)
    x = np.cos(theta) + 0.01 * rng.standard_normal(t.size)
    y = 0.5 * np.sin(theta)
    orbits = orbits_at_speeds(x, y, FS, [30.0, 60.0], speed_hz=sp, max_order=4)
    assert [round(o.speed_hz) for o in orbits] == [30, 60]
    for o in orbits:
        np.testing.assert_allclose(o.x, np.cos(o.angle), atol=0.02)
        np.testing.assert_allclose(o.y, 0.5 * np.sin(o.angle), atol=1e-6)
    with pytest.raises(ValueError, match="is not reached"):
        orbits_at_speeds(x, y, FS, [200.0], speed_hz=sp)
