"""Spectra and order lines on analytic signals with known content."""

from __future__ import annotations

import numpy as np
import pytest

from rotorfault.features import (
    DEFAULT_ORDERS,
    amplitude_spectrum,
    band_energy_fractions,
    harmonic_decay_exponent,
    line_noise_floor,
    nonsynchronous_peak,
    order_amplitudes,
    order_lines,
    order_spectrum,
)

FS = 10_000.0
N = 10_000
T = np.arange(N) / FS


def _sum_of_orders(fr, orders, amps, phases, offset=0.0):
    return offset + sum(a * np.cos(2 * np.pi * o * fr * T + p)
                        for o, a, p in zip(orders, amps, phases))


@pytest.mark.parametrize("fr", [24.37, 61.7, 143.21, 311.9])   # none on the 1 Hz bin grid
def test_order_lines_recover_amplitudes_within_1pct_and_phases_within_1deg(fr):
    rng = np.random.default_rng(int(fr * 100))
    orders = np.array(DEFAULT_ORDERS) if fr * 10.5 < 0.5 * FS else np.array(
        [o for o in DEFAULT_ORDERS if o * fr < 0.45 * FS])
    amps = rng.uniform(0.05, 2.0, orders.size)
    phases = rng.uniform(-np.pi, np.pi, orders.size)
    x = _sum_of_orders(fr, orders, amps, phases, offset=-68e-6)
    amp, ph = order_lines(x, FS, fr, orders)
    np.testing.assert_allclose(amp, amps, rtol=0.01)
    assert np.max(np.abs(np.angle(np.exp(1j * (ph - phases))))) < np.radians(1.0)
    # in fact exact to rounding: the fit models the windowed lines exactly
    np.testing.assert_allclose(amp, amps, rtol=1e-8)


def test_order_lines_agree_with_time_domain_least_squares_under_noise():
    rng = np.random.default_rng(3)
    fr = 47.3
    x = _sum_of_orders(fr, [0.5, 1, 2, 3], [0.4, 1.0, 0.2, 0.05], [0.1, 0.2, 0.3, 0.4])
    x = x + 0.05 * rng.standard_normal(N)
    a_fft, _ = order_lines(x, FS, fr, [0.5, 1, 2, 3])
    a_lsq, _ = order_amplitudes(x, FS, fr, [0.5, 1, 2, 3])
    np.testing.assert_allclose(a_fft, a_lsq, atol=0.01)


def test_order_lines_batch_with_one_speed_per_record():
    fr = np.array([30.3, 55.5, 80.8])
    x = np.stack([_sum_of_orders(f, [1, 2], [1.0, 0.3], [0.0, 1.0]) for f in fr])
    amp, _ = order_lines(x, FS, fr, [1, 2])
    np.testing.assert_allclose(amp, [[1.0, 0.3]] * 3, rtol=1e-8)


def test_order_lines_float32_and_time_axis_first():
    fr = 33.3
    x = _sum_of_orders(fr, [1, 2], [1.0, 0.5], [0.2, 0.4]).astype(np.float32)
    amp, _ = order_lines(np.stack([x, 2 * x], axis=1), FS, fr, [1, 2], axis=0)
    np.testing.assert_allclose(amp, [[1.0, 0.5], [2.0, 1.0]], rtol=1e-5)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"x": np.full(N, np.nan)}, "NaN"),
        ({"x": np.zeros(8)}, "need at least 16"),
        ({"speed_hz": -3.0}, "speed_hz must be positive"),
        ({"fs": 0.0}, "fs=0.0 must be a positive"),
        ({"speed_hz": 600.0}, "too low for order 10"),
        ({"speed_hz": 12.0}, "revolutions; orders .* need at least 24"),
        ({"orders": [1, 1]}, "distinct"),
        ({"speed_hz": np.ones(3)}, "does not match"),
    ],
)
def test_order_lines_bad_input_raises_clear_value_error(kwargs, message):
    args = {"x": np.cos(2 * np.pi * 50 * T), "fs": FS, "speed_hz": 50.0,
            "orders": DEFAULT_ORDERS, **kwargs}
    with pytest.raises(ValueError, match=message):
        order_lines(args["x"], args["fs"], args["speed_hz"], args["orders"])


def test_amplitude_spectrum_reads_zero_to_peak_on_bin():
    f, a = amplitude_spectrum(2.5 * np.cos(2 * np.pi * 120 * T) + 7.0, FS)
    assert f[a.argmax()] == 120.0 and a.max() == pytest.approx(2.5, rel=1e-9)
    assert a[0] == pytest.approx(0.0, abs=1e-9)       # the mean (gap voltage) is removed


def test_order_spectrum_axis_is_in_orders():
    o, a = order_spectrum(np.cos(2 * np.pi * 75 * T), FS, 25.0)
    assert o[a.argmax()] == pytest.approx(3.0)


def test_nonsynchronous_peak_finds_whirl_and_ignores_locked_half_order():
    fr = 50.0
    x = (np.cos(2 * np.pi * fr * T) + 0.6 * np.cos(np.pi * fr * T)        # locked 0.5X
         + 0.2 * np.cos(2 * np.pi * 0.43 * fr * T))                      # oil whirl
    ratio, amp = nonsynchronous_peak(x, FS, fr)
    assert ratio == pytest.approx(0.43, abs=0.005) and amp == pytest.approx(0.2, rel=0.05)


def test_harmonic_decay_exponent_recovers_power_laws():
    n = np.arange(1, 7)
    assert harmonic_decay_exponent(1 / n) == pytest.approx(1.0)
    assert harmonic_decay_exponent(np.stack([1 / n, 3 / n**2]))[1] == pytest.approx(2.0)
    with pytest.raises(ValueError):
        harmonic_decay_exponent(np.ones(3))


def test_band_energy_fractions_split_power():
    x = np.cos(2 * np.pi * 40 * T) + np.sqrt(3) * np.cos(2 * np.pi * 120 * T)
    frac = band_energy_fractions(x, FS, 40.0, [(0.9, 1.1), (2.9, 3.1)])
    np.testing.assert_allclose(frac, [0.25, 0.75], atol=1e-3)


def test_line_noise_floor_ignores_the_lines_and_scales_with_the_noise():
    rng = np.random.default_rng(5)
    fs, n = 5120.0, 5120
    t = np.arange(n) / fs
    lines = sum(a * np.cos(2 * np.pi * k * 31.0 * t) for k, a in ((1, 50.0), (2, 5.0),
                                                                    (3, 2.0)))
    noise = rng.standard_normal((64, n))
    quiet = line_noise_floor(lines + 0.1 * noise, fs, 31.0)
    loud = line_noise_floor(lines + 1.0 * noise, fs, 31.0)
    np.testing.assert_allclose(np.median(loud) / np.median(quiet), 10.0, rtol=0.05)
    # strong lines do not raise it: the same as the noise alone
    np.testing.assert_allclose(np.median(loud), np.median(line_noise_floor(noise, fs, 31.0)),
                               rtol=0.02)
    assert line_noise_floor(np.stack([noise[0]] * 2), fs, [31.0, 40.0]).shape == (2,)


@pytest.mark.parametrize("kwargs, message", [
    ({"fs": -1.0}, "fs"),
    ({"speed_hz": float("nan")}, "speed"),
    ({"speed_hz": [1.0, 2.0, 3.0]}, "speed"),
])
def test_line_noise_floor_bad_input_raises_clear_value_error(kwargs, message):
    args = {"x": np.ones((2, 512)) + np.arange(512), "fs": 1000.0, "speed_hz": 20.0, **kwargs}
    with pytest.raises(ValueError, match=message):
        line_noise_floor(**args)
