"""Breathing crack: stiffness change versus depth (physics.md 3.4, 11.2), breathing functions
(3.3) and the rotating stiffness matrix (3.2)."""

import math

import numpy as np
import pytest

from rotorfault.simulate import crack_stiffness_change
from rotorfault.simulate.crack import breathing_function, cracked_shaft_force


def _cs(theta):
    return math.cos(theta), math.sin(theta)

DEPTHS = np.round(np.arange(1, 11) / 10, 1)

# physics.md 3.4: R_s = 25 mm, span 0.498 m, nu = 0.3 (seed001)
SEED001_DK_XI = [0.003, 0.015, 0.039, 0.072, 0.116, 0.169, 0.231, 0.300, 0.375, 0.456]
SEED001_DK_ETA = [0.000, 0.001, 0.002, 0.006, 0.013, 0.026, 0.047, 0.082, 0.136, 0.221]
# physics.md 11.2: R_s = 5 mm, span 0.32 m (lab)
LAB_DK_XI = [0.0009, 0.0048, 0.0123, 0.0237, 0.0393, 0.0596, 0.0853, 0.1175, 0.1574, 0.2070]
LAB_DK_ETA = [0.0000, 0.0002, 0.0007, 0.0018, 0.0041, 0.0082, 0.0152, 0.0270, 0.0468, 0.0811]

COSINE, SWITCHING = 0, 1


class TestCrackStiffnessChange:
    def test_reproduces_table_3_4_for_seed001_shaft(self):
        dxi, deta = crack_stiffness_change(DEPTHS, 0.025, 0.498, 0.3)
        np.testing.assert_allclose(dxi, SEED001_DK_XI, atol=1e-3)
        np.testing.assert_allclose(deta, SEED001_DK_ETA, atol=1e-3)

    def test_reproduces_table_11_2_for_lab_shaft(self):
        dxi, deta = crack_stiffness_change(DEPTHS, 0.005, 0.32, 0.3)
        # the table is printed to four decimals
        np.testing.assert_allclose(dxi, LAB_DK_XI, atol=1e-4)
        np.testing.assert_allclose(deta, LAB_DK_ETA, atol=1e-4)

    def test_hinge_mapping_b_over_one_plus_b(self):
        """dk/k0 = b/(1+b), b = 3 pi R_s (1-nu^2) c55 / (4 l): at A = 0.5, c55 = 1.2215."""
        b = 3 * math.pi * 0.025 * (1 - 0.3**2) / (4 * 0.498) * 1.2215
        dxi, _ = crack_stiffness_change(0.5, 0.025, 0.498, 0.3)
        np.testing.assert_allclose(float(dxi), b / (1 + b), rtol=1e-12)

    def test_no_crack_no_change(self):
        dxi, deta = crack_stiffness_change(0.0, 0.025, 0.498)
        assert float(dxi) == 0.0 and float(deta) == 0.0

    def test_monotonic_in_depth_and_opening_direction_softest(self):
        a = np.linspace(0.0, 1.0, 201)
        dxi, deta = crack_stiffness_change(a, 0.005, 0.32)
        assert np.all(np.diff(dxi) > 0) and np.all(np.diff(deta) >= 0)
        assert np.all(dxi[1:] > deta[1:])
        assert np.all((dxi >= 0) & (dxi < 1) & (deta >= 0))

    def test_smaller_for_slender_shaft(self):
        """Same A on the lab's slender shaft (R_s/l = 0.016) changes k less than on seed001's."""
        lab, _ = crack_stiffness_change(0.5, 0.005, 0.32)
        seed, _ = crack_stiffness_change(0.5, 0.025, 0.498)
        assert float(lab) < 0.5 * float(seed)

    @pytest.mark.parametrize("depth", [-0.1, 1.5, math.nan])
    def test_depth_outside_unit_interval_raises(self, depth):
        with pytest.raises(ValueError, match="depth_ratio"):
            crack_stiffness_change(depth, 0.025, 0.498)

    @pytest.mark.parametrize("kwargs, name", [(dict(shaft_radius=0.0), "shaft_radius"),
                                              (dict(span=-1.0), "span"),
                                              (dict(poisson=0.5), "poisson")])
    def test_bad_geometry_raises_naming_argument(self, kwargs, name):
        args = dict(depth_ratio=0.5, shaft_radius=0.025, span=0.498, poisson=0.3) | kwargs
        with pytest.raises(ValueError, match=name):
            crack_stiffness_change(**args)


def switching_series(phi, n_terms):
    """Truncated Fourier series of H(cos phi), physics.md 3.3, evaluated term by term."""
    n = np.arange(1, n_terms + 1)
    k = 2 * n - 1
    return 0.5 + 2 / np.pi * np.sum((-1.0) ** (n + 1) / k * np.cos(np.outer(phi, k)), axis=1)


class TestBreathingFunction:
    @pytest.mark.parametrize("cphi", [-1.0, -0.5, 0.0, 0.3, 1.0])
    def test_cosine_model_is_half_one_plus_cos(self, cphi):
        assert breathing_function(cphi, COSINE, 18, 1.0) == pytest.approx(0.5 * (1 + cphi),
                                                                          abs=1e-15)

    def test_exponent_shapes_the_opening(self):
        assert breathing_function(0.2, COSINE, 18, 2.0) == pytest.approx(0.6**2, rel=1e-14)
        assert breathing_function(1.0, COSINE, 18, 3.0) == 1.0

    @pytest.mark.parametrize("cphi, expected", [(0.7, 1.0), (-0.7, 0.0), (0.95, 1.0),
                                                (-0.95, 0.0), (0.0, 0.5)])
    def test_switching_series_approximates_heaviside(self, cphi, expected):
        assert breathing_function(cphi, SWITCHING, 18, 1.0) == pytest.approx(expected, abs=0.05)

    def test_switching_equals_fourier_series_clipped(self):
        """The Chebyshev recurrence in the kernel reproduces the cosine series term by term."""
        phi = np.linspace(0.0, np.pi, 721)
        for n_terms in (1, 5, 18, 60):
            got = np.array([breathing_function(c, SWITCHING, n_terms, 1.0) for c in np.cos(phi)])
            np.testing.assert_allclose(got, np.clip(switching_series(phi, n_terms), 0, 1),
                                       atol=1e-12)

    def test_switching_stays_within_unit_interval(self):
        vals = np.array([breathing_function(c, SWITCHING, 18, 1.0)
                         for c in np.linspace(-1, 1, 2001)])
        assert vals.min() >= 0.0 and vals.max() <= 1.0
        assert vals.min() == 0.0 and vals.max() == 1.0  # Gibbs overshoot clipped, not absent

    def test_more_terms_sharpen_the_switch(self):
        phi = np.linspace(0.0, np.pi, 1001)
        step = (np.cos(phi) >= 0).astype(float)

        def mean_error(n):
            return np.mean([abs(breathing_function(c, SWITCHING, n, 1.0) - h)
                            for c, h in zip(np.cos(phi), step)])

        err = [mean_error(n) for n in (4, 18, 60)]
        assert err[0] > 2 * err[1] > 4 * err[2]


class TestCrackedShaftForce:
    @pytest.mark.parametrize("theta", [0.0, 0.4, 2.0, -1.1])
    def test_matches_rotated_diagonal_stiffness_or_its_diagonal(self, theta):
        """K_s = k0 I - f R(theta) diag(dk_xi, dk_eta) R(theta)^T, physics.md 3.2; coupling = 0
        keeps its diagonal only (as ROSS's Mayes and Gasch cracks) and nothing else."""
        k0, dxi, deta, f = 1.5e5, 0.04 * 1.5e5, 0.004 * 1.5e5, 0.7
        rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
        ks = k0 * np.eye(2) - f * rot @ np.diag([dxi, deta]) @ rot.T
        d = np.array([3e-6, -65e-6])
        full = cracked_shaft_force(*d, *_cs(theta), f, k0, dxi, deta, 1.0)
        np.testing.assert_allclose(full, ks @ d, rtol=1e-13)
        diagonal = cracked_shaft_force(*d, *_cs(theta), f, k0, dxi, deta, 0.0)
        np.testing.assert_allclose(diagonal, np.diag(np.diag(ks)) @ d, rtol=1e-13)
        if math.sin(2 * theta) != 0.0:          # the cross term is really there in the law
            assert abs(full[0] - diagonal[0]) > 1e-3 * abs(diagonal[0])

    def test_open_crack_softens_along_its_normal_only_by_dk_xi(self):
        k0, dxi, deta = 1.0, 0.3, 0.05
        theta = 0.9
        n = np.array([*_cs(theta)])
        t = np.array([-n[1], n[0]])
        def force(d, f):
            return np.array(cracked_shaft_force(*d, *_cs(theta), f, k0, dxi, deta, 1.0))

        assert np.dot(force(n, 1.0), n) == pytest.approx(k0 - dxi, rel=1e-14)
        assert np.dot(force(t, 1.0), t) == pytest.approx(k0 - deta, rel=1e-14)
        # a closed crack (f = 0) is a sound shaft
        np.testing.assert_allclose(force(n, 0.0), n * k0)
