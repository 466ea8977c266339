"""Least-squares order phasors on the raw samples (rotorfault.features.order_phasors)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorfault.features.order_phasors import NYQUIST_SHARE, block_order_phasors
from rotorfault.features.order_tracking import shaft_angle
from rotorfault.features.transient import matched_2x_statistic

FS = 2000.0


def _chirp(n=6000, lo=17.0, hi=80.0):
    sp = np.linspace(lo, hi, n)
    return sp, shaft_angle(FS, speed_hz=sp)


def test_phasors_are_exact_on_an_analytic_chirp_with_several_orders():
    sp, th = _chirp()
    lines = {0.5: 0.05 * np.exp(0.3j), 1.0: 2.0 * np.exp(-1.2j), 2.0: 0.1 * np.exp(2.0j),
             3.0: 0.02 * np.exp(-0.4j)}
    x = 0.7 + sum((c * np.exp(1j * k * th)).real for k, c in lines.items())
    p = block_order_phasors(x, FS, speed_hz=sp)
    for k, c in lines.items():
        got = p.phasors[0, :, p.order(k)]
        np.testing.assert_allclose(np.abs(got), abs(c), rtol=1e-3)
        np.testing.assert_allclose(np.angle(got * np.conj(c)), 0.0, atol=1e-3)
    # the other fitted orders are empty, the block speeds are the chirp's
    np.testing.assert_allclose(np.abs(p.phasors[0, :, p.order(4.0)]), 0.0, atol=1e-9)
    revs = (th[-1] - th[0]) / (2 * math.pi)
    assert p.speed_hz.size == int(revs // 4)
    assert np.all(np.diff(p.speed_hz) > 0)
    assert np.all((p.speed_hz > 17.0) & (p.speed_hz < 80.0))


def test_noise_variance_is_calibrated_and_ignores_a_narrow_unfitted_line():
    sp, th = _chirp()
    rng = np.random.default_rng(3)
    truth = 0.3 * np.exp(1j * 0.8)
    clean = (truth * np.exp(2j * th)).real
    whirl = 0.5 * np.cos(0.37 * th + 0.1)          # a sub-synchronous whirl (not fitted)
    z, v, s2 = [], [], []
    for _ in range(30):
        x = clean + whirl + rng.normal(0.0, 1.0, sp.size)
        p = block_order_phasors(x, FS, speed_hz=sp)
        z.append(p.phasors[0, :, p.order(2.0)] - truth)
        v.append(p.noise_var[0, :, p.order(2.0)])
        s2.append(p.sigma2[0])
    ratio = np.mean(np.abs(np.concatenate(z)) ** 2 / np.concatenate(v))
    assert 0.85 < ratio < 1.2              # E|c - c_true|^2 matches the stated variance
    assert 0.9 < np.median(np.concatenate(s2)) < 1.12    # the whirl barely moves the floor


def _ideal_ratio(two, x1, y1, sp, critical, sigma, dprime2, seeds):
    stats, null = [], []
    rng = np.random.default_rng(0)
    for _ in range(seeds):
        nx, ny = rng.normal(0.0, sigma, (2, sp.size))
        stats.append(matched_2x_statistic(x1 + two.real + nx, y1 + two.imag + ny, FS, sp,
                                          critical))
        null.append(matched_2x_statistic(x1 + nx, y1 + ny, FS, sp, critical))
    return (np.mean(stats) - np.mean(null)) / (dprime2 / 2), np.mean(null)


def test_matched_statistic_reaches_the_ideal_observer_of_a_2x_line():
    """A 2X response of energy d'^2 sigma^2 in white noise adds d'^2 / 2 to the statistic
    (the ideal observer's noncentrality): all of it for a steady 2X line, about 0.8 of it for
    the crack's 2X resonance swept through in a few blocks (the change of the 2X inside a
    block is fitted but not matched).  An angle grid of 16 samples per revolution reached
    half of it on the steady line."""
    sp, th = _chirp(6000, 17.0, 85.0)
    critical, sigma = 55.0, 0.02
    win = (sp >= 0.25 * critical) & (sp <= 0.76 * critical)   # doubled speed inside the run
    one_x = sp ** 2 / (critical ** 2 - sp ** 2 + 2j * 0.05 * critical * sp)
    x1, y1 = (one_x * np.exp(1j * th)).real, (one_x * np.exp(1j * th)).imag
    # the crack's 2X: the receptance at twice the speed, scaled to d'^2 = 100 in the window
    receptance = 1.0 / (critical ** 2 - (2 * sp) ** 2 + 2j * 0.05 * critical * 2 * sp)
    two = receptance * math.sqrt(100.0 * sigma ** 2 / np.sum(np.abs(receptance[win]) ** 2))
    ratio, null = _ideal_ratio(two * np.exp(2j * th), x1, y1, sp, critical, sigma, 100.0, 16)
    assert 0.7 < ratio < 1.1
    assert 1.0 < null < 3.5                 # chi^2_4 / 2 under noise alone
    # a flat receptance (1X growing as the speed squared) and a steady 2X line: the
    # template is flat and matches the line, nothing is lost
    stiff = 0.3 * (sp / 20.0) ** 2
    line = math.sqrt(100.0 * sigma ** 2 / np.count_nonzero(win))
    ratio, _ = _ideal_ratio(line * np.exp(2j * th), stiff * np.cos(th), stiff * np.sin(th), sp,
                            critical, sigma, 100.0, 16)
    assert 0.85 < ratio < 1.15


def test_orders_above_the_nyquist_share_are_not_fitted():
    sp, th = _chirp(4000, 100.0, 140.0)
    p = block_order_phasors(np.cos(th), FS, speed_hz=sp)
    high = p.orders * p.speed_hz[:, None] >= NYQUIST_SHARE * FS       # (blocks, orders)
    assert high.any() and not high.all()
    assert np.all(np.isnan(p.phasors[0][high])) and np.all(np.isfinite(p.phasors[0][~high]))
    np.testing.assert_allclose(np.abs(p.phasors[0, :, p.order(1.0)]), 1.0, rtol=1e-6)


def test_keyphasor_and_speed_channel_give_the_same_phasors():
    n = 8000
    sp = np.full(n, 25.0)
    th = shaft_angle(FS, speed_hz=sp)
    keyphasor = (np.mod(th, 2 * math.pi) < math.pi).astype(float)
    x = np.cos(th + 0.4) + 0.1 * np.cos(2 * th)
    a = block_order_phasors(x, FS, speed_hz=sp)
    b = block_order_phasors(x, FS, keyphasor=keyphasor)
    for p in (a, b):
        np.testing.assert_allclose(np.abs(p.phasors[0, :, p.order(1.0)]), 1.0, rtol=5e-3)
        np.testing.assert_allclose(np.abs(p.phasors[0, :, p.order(2.0)]), 0.1, rtol=5e-2)
        np.testing.assert_allclose(p.speed_hz, 25.0, rtol=1e-3)
    assert abs(a.phasors.shape[1] - b.phasors.shape[1]) <= 1   # the pulses start the angle


def test_a_record_shorter_than_a_block_has_no_blocks():
    sp, th = _chirp(200, 10.0, 10.0)
    p = block_order_phasors(np.cos(th), FS, speed_hz=sp)
    assert p.phasors.shape == (1, 0, p.orders.size) and p.speed_hz.size == 0


@pytest.mark.parametrize(("kwargs", "says"), [
    ({"x": np.zeros(5)}, "at least 8 samples"),
    ({"x": np.zeros((2, 2, 100))}, "n_channels, n_samples"),
    ({"x": np.full(100, np.nan)}, "finite"),
    ({"revs_per_block": 0}, "revs_per_block=0"),
    ({"revs_per_block": 2.5}, "revs_per_block=2.5"),
    ({"max_order": 0.5}, "max_order=0.5"),
    ({"max_order": True}, "max_order=True"),
    ({"speed_hz": np.ones(7)}, r"speed_hz must have shape \(100,\)"),
    ({"fs": -1.0}, "fs"),
])
def test_bad_arguments_are_refused(kwargs, says):
    args = {"x": np.zeros(100), "fs": FS, "speed_hz": np.full(100, 20.0)}
    args.update(kwargs)
    with pytest.raises(ValueError, match=says):
        block_order_phasors(args.pop("x"), args.pop("fs"), **args)


def test_unfitted_order_is_named():
    sp, th = _chirp(4000)
    p = block_order_phasors(np.cos(th), FS, speed_hz=sp, max_order=2.0)
    with pytest.raises(ValueError, match="order 3.0 was not fitted"):
        p.order(3.0)


def test_a_sharp_resonance_leaks_little_into_the_other_orders():
    """Through a 2 %-damped critical the 1X changes fast inside a 4-revolution block; its
    linear and quadratic drift terms keep it out of 0.5X, 1.5X, 2X and 3X (a linear term
    alone left 1.8e-3 of the peak in 0.5X)."""
    sp = np.linspace(10.0, 60.0, 30000)
    th = shaft_angle(FS, speed_hz=sp)
    one_x = sp ** 2 / (40.0 ** 2 - sp ** 2 + 2j * 0.02 * 40.0 * sp)
    p = block_order_phasors((one_x * np.exp(1j * th)).real, FS, speed_hz=sp)
    peak = np.abs(one_x).max()
    np.testing.assert_allclose(np.nanmax(np.abs(p.phasors[0, :, p.order(1.0)])), peak,
                               rtol=0.05)
    for k in (0.5, 1.5, 2.0, 3.0):
        assert np.nanmax(np.abs(p.phasors[0, :, p.order(k)])) < 1e-3 * peak, k
