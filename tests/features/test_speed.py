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


# --- 1X not the largest line: analytic probe pairs with DC offsets and noise ----------------

def _noisy(x, y, seed, dc=(5.0, -8.0), level=0.05):
    """Probe-like signals: a large DC gap offset on each probe and white noise."""
    rng = np.random.default_rng(seed)
    return (x + dc[0] + level * rng.standard_normal(x.size),
            y + dc[1] + level * rng.standard_normal(y.size))


def _ellipse(amp_fwd, amp_bwd, f, phase=0.0):
    """x, y of a whirl line: forward circle of radius ``amp_fwd`` plus backward ``amp_bwd``."""
    w = 2 * np.pi * f * T + phase
    return (amp_fwd * np.cos(w) + amp_bwd * np.cos(w),
            amp_fwd * np.sin(w) - amp_bwd * np.sin(w))


@pytest.mark.parametrize("fr", [23.17, 61.9, 148.3])
def test_half_order_subharmonic_larger_than_1x(fr):
    # looseness-like period doubling: a vertical (rectilinear) 0.5X twice the forward 1X, with
    # 1.5X and 2X; the comb alone takes 0.5X for the speed (0.5X, 1X, 1.5X look like 1X, 2X, 3X)
    x1, y1 = _ellipse(0.45, 0.05, fr, 0.3)
    x2, y2 = _ellipse(0.04, 0.03, 2 * fr, 1.1)
    y_half = 1.0 * np.cos(np.pi * fr * T + 0.7) + 0.15 * np.cos(3 * np.pi * fr * T + 0.2)
    x, y = _noisy(x1 + x2 + 0.05 * np.cos(3 * np.pi * fr * T), y1 + y2 + y_half, seed=1)
    assert estimate_speed(x, y, FS) == pytest.approx(fr, rel=1e-3)


@pytest.mark.parametrize("fr", [31.4, 88.8, 170.2])
def test_one_third_order_subharmonic_larger_than_1x(fr):
    x1, y1 = _ellipse(0.35, 0.03, fr)
    x3, y3 = _ellipse(0.6, 0.45, fr / 3, 0.4)          # period-3, weakly forward
    x23, y23 = _ellipse(0.08, 0.06, 2 * fr / 3, 1.0)
    x, y = _noisy(x1 + x3 + x23, y1 + y3 + y23, seed=2)
    assert estimate_speed(x, y, FS) == pytest.approx(fr, rel=1e-3)


@pytest.mark.parametrize("ratio", [0.43, 0.38, 0.46])
def test_oil_whirl_much_larger_than_1x(ratio):
    fr = 97.3
    x1, y1 = _ellipse(0.3, 0.01, fr, 0.2)
    xw, yw = _ellipse(1.0, 0.02, ratio * fr, 1.3)       # forward whirl, not locked
    x2, y2 = _ellipse(0.02, 0.01, 2 * fr)
    x, y = _noisy(x1 + xw + x2, y1 + yw + y2, seed=3)
    assert estimate_speed(x, y, FS) == pytest.approx(fr, rel=1e-3)


@pytest.mark.parametrize("fr", [19.7, 44.44, 120.5])
def test_crack_2x_larger_than_weak_1x(fr):
    x1, y1 = _ellipse(0.35, 0.05, fr, 0.5)
    x2, y2 = _ellipse(0.8, 0.2, 2 * fr, 2.0)
    x3, y3 = _ellipse(0.06, 0.02, 3 * fr, 0.1)
    x, y = _noisy(x1 + x2 + x3, y1 + y2 + y3, seed=4)
    assert estimate_speed(x, y, FS) == pytest.approx(fr, rel=1e-3)


def test_unbalance_with_harmonics_is_not_doubled():
    # a healthy-looking record: elliptical 1X with an oil-film 2X at 0.15 of it (the largest
    # healthy ratio of physics.md 7), purely forward, stays 1X
    fr = 55.5
    x1, y1 = _ellipse(0.8, 0.35, fr)
    x2, y2 = _ellipse(0.13, 0.0, 2 * fr)
    x, y = _noisy(x1 + x2, y1 + y2, seed=5)
    assert estimate_speed(x, y, FS) == pytest.approx(fr, rel=1e-3)


# --- simulated records ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def simulated():
    from rotorfault.simulate import get_preset, make_record, simulate_records

    wc = get_preset("lab").first_critical_speed
    recs = {
        "healthy": make_record("seed001", omega=700.0, unbalance_e=5e-6),
        # seed001 Table 1: e = 50 um doubles the period at 700 rad/s, 0.5X above 1X
        "p2": make_record("seed001", omega=700.0, unbalance_e=50e-6),
        # lab breathing crack near omega_c / 2 with a small unbalance: strong 2X
        "crack": make_record("lab", omega=0.5 * wc, unbalance_e=2e-6, crack=True,
                             crack_depth=0.5),
        "loose": make_record("lab", omega=1.1 * wc, unbalance_e=30e-6, looseness=True,
                             loose_gap=30e-6),
    }
    res = simulate_records(list(recs.values()), fs=FS, duration_s=1.0)
    return recs, res


def _simulated_estimate(simulated, name):
    from rotorfault.simulate import CHANNELS
    from rotorfault.simulate.noise import add_measurement_noise

    recs, res = simulated
    k = list(recs).index(name)
    assert res.facts[k]["status"] == "ok", name
    sig = add_measurement_noise(res.signals[k], 20.0, np.random.default_rng(k))
    est = estimate_speed(sig[CHANNELS.index("disk_x")], sig[CHANNELS.index("disk_y")], FS)
    return est, recs[name]["omega"] / (2 * np.pi)


@pytest.mark.parametrize("name", ["healthy", "crack", "loose"])
def test_speed_on_simulated_records(simulated, name):
    est, fr = _simulated_estimate(simulated, name)
    assert est == pytest.approx(fr, rel=1e-3)


@pytest.mark.xfail(strict=True, reason="known limit: seed001 oil-film period doubling has a "
                   "0.5X as forward as 1X, so nothing in x, y tells it from a rotor at half "
                   "the speed (estimate_speed docstring, Limits)")
def test_speed_on_simulated_period_doubling(simulated):
    est, fr = _simulated_estimate(simulated, "p2")
    assert est == pytest.approx(fr, rel=1e-3)
