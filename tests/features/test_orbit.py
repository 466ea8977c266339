"""Orbits and full spectrum on analytic orbits."""

from __future__ import annotations

import numpy as np
import pytest

from rotorfault.features import ellipse_from_phasors, full_spectrum, orbit_metrics, order_whirl

FS = 10_000.0
T = np.arange(10_000) / FS
FR = 37.3
TH = 2 * np.pi * FR * T


def test_forward_circle_has_ellipticity_one_and_forward_precession():
    m = orbit_metrics(3 * np.cos(TH) + 5.0, 3 * np.sin(TH) - 9.0, FS, FR)
    assert m["ellipticity"] == pytest.approx(1.0, abs=1e-9)
    assert m["precession"] == 1.0 and m["major"] == pytest.approx(3.0)
    assert m["area"] == pytest.approx(np.pi * 9, rel=1e-3)        # forward: positive area
    assert m["inner_loops"] == 0 and m["flattening"] == pytest.approx(0.0, abs=1e-3)
    assert m["poincare_dispersion"] < 1e-6          # cubic interpolation, 268 samples/rev


def test_pure_backward_ellipse_is_backward():
    x, y = 2 * np.cos(TH), -1 * np.sin(TH)
    m = orbit_metrics(x, y, FS, FR)
    assert m["precession"] == -1.0 and m["area"] < 0
    assert m["major"] == pytest.approx(2.0) and m["minor"] == pytest.approx(1.0)
    fw, bw = order_whirl(x, y, FS, FR, [1.0])
    assert bw[0] > fw[0]
    f, a = full_spectrum(x, y, FS)
    assert f[a.argmax()] == pytest.approx(-FR, abs=1.0)


def test_ellipse_orientation():
    # major axis along 30 degrees: x = 2 cos30 cos t - sin30 sin t, y = 2 sin30 cos t + cos30 sin t
    a = np.radians(30)
    e = ellipse_from_phasors(np.array([2 * np.cos(a) + 1j * np.sin(a)]),
                             np.array([2 * np.sin(a) - 1j * np.cos(a)]))
    assert np.degrees(e["orientation"][0]) == pytest.approx(30.0)
    assert e["ellipticity"][0] == pytest.approx(0.5)


def test_figure_eight_orbit_has_one_inner_loop():
    m = orbit_metrics(np.cos(TH), 0.5 * np.sin(2 * TH), FS, FR)
    assert m["inner_loops"] == 1


def test_crack_like_forward_2x_gives_inner_loop_and_plain_ellipse_none():
    loop = orbit_metrics(np.cos(TH) + 0.8 * np.cos(2 * TH), np.sin(TH) + 0.8 * np.sin(2 * TH),
                         FS, FR)
    plain = orbit_metrics(np.cos(TH) + 0.1 * np.cos(2 * TH), np.sin(TH) + 0.1 * np.sin(2 * TH),
                          FS, FR)
    assert loop["inner_loops"] == 1 and plain["inner_loops"] == 0


def test_clipped_orbit_is_flattened_and_vertically_asymmetric():
    x, y = np.cos(TH), np.minimum(np.sin(TH), 0.6)       # truncated top (rub / looseness)
    m = orbit_metrics(x, y, FS, FR)
    free = orbit_metrics(np.cos(TH), np.sin(TH), FS, FR)
    assert m["flattening"] > 0.2 > free["flattening"]
    assert m["updown_asymmetry"] < 0.9 < free["updown_asymmetry"] + 1e-9


def test_period_two_motion_is_seen_in_the_once_per_rev_samples():
    x = np.cos(TH) + 0.5 * np.cos(TH / 2)
    y = np.sin(TH) + 0.5 * np.sin(TH / 2)
    m = orbit_metrics(x, y, FS, FR)
    assert m["poincare_p2"] > 0.1 and m["poincare_dispersion"] > 0.05


def test_full_spectrum_forward_circle_reads_radius():
    f, a = full_spectrum(2 * np.cos(2 * np.pi * 50 * T), 2 * np.sin(2 * np.pi * 50 * T), FS)
    assert f[a.argmax()] == 50.0 and a.max() == pytest.approx(2.0)


def test_orbit_bad_input():
    with pytest.raises(ValueError, match="same shape"):
        orbit_metrics(np.zeros(100), np.zeros(90), FS, FR)
    with pytest.raises(ValueError, match="NaN"):
        orbit_metrics(np.full(10_000, np.nan), np.zeros(10_000), FS, FR)
