"""Fluid immersion: hydrodynamic function of a cylinder in a confined viscous fluid
(physics.md 6.2, 6.4), its limits, the lab immersion numbers (11.3) and the swirl force (6.3)."""

import math

import numpy as np
import pytest
from scipy.special import kv

from rotorfault.simulate import FLUIDS, added_mass_damping, hydrodynamic_function
from rotorfault.simulate.fluid import fluid_force, get_fluid

# physics.md 6.4 worked example
R1, R2, LF, OMEGA_50HZ = 0.025, 0.05, 0.2, 2 * math.pi * 50
WATER = (998.2, 1.004e-6)
# physics.md 11.3: lab disk rim in its container, at the first critical speed
LAB_R1, LAB_R2, LAB_LF, LAB_OMEGA = 0.04, 0.065, 0.026, 361.6


class TestWorkedExample64:
    def test_hydrodynamic_function_water(self):
        h = hydrodynamic_function(R1, R2, OMEGA_50HZ, WATER[1])
        np.testing.assert_allclose(h.real, 1.67946, atol=5e-6)
        np.testing.assert_allclose(h.imag, -0.012863, atol=5e-7)

    def test_stokes_number_and_layer_thickness(self):
        # the inputs 6.4 derives its groups from; guards the example's own arithmetic
        np.testing.assert_allclose(OMEGA_50HZ * R1**2 / WATER[1], 1.9557e5, rtol=1e-4)
        np.testing.assert_allclose(math.sqrt(2 * WATER[1] / OMEGA_50HZ), 80.0e-6, rtol=1e-3)

    def test_added_mass_and_damping_water(self):
        ma, cf = added_mass_damping(*WATER, R1, R2, LF, OMEGA_50HZ)
        np.testing.assert_allclose(WATER[0] * math.pi * R1**2 * LF, 0.39199, rtol=1e-4)
        np.testing.assert_allclose(ma, 0.6583, atol=5e-5)
        np.testing.assert_allclose(cf, 1.584, atol=5e-4)

    def test_rounded_water_properties_variant(self):
        h = hydrodynamic_function(R1, R2, OMEGA_50HZ, 1e-6)
        np.testing.assert_allclose(h.real, 1.67943, atol=5e-6)
        np.testing.assert_allclose(h.imag, -0.012838, atol=5e-7)
        ma, cf = added_mass_damping(1000.0, 1e-6, R1, R2, LF, OMEGA_50HZ)
        np.testing.assert_allclose(ma, 0.6595, atol=5e-5)
        np.testing.assert_allclose(cf, 1.584, atol=5e-4)

    @pytest.mark.parametrize("name, cm, cd, cf", [("oil", 1.739, 0.0745, 7.9),
                                                  ("glycerol", 2.08, 0.515, 80.0)])
    def test_other_liquids_same_geometry(self, name, cm, cd, cf):
        fluid = get_fluid(name)
        h = hydrodynamic_function(R1, R2, OMEGA_50HZ, fluid.kinematic_viscosity)
        # printed to three or four significant digits
        np.testing.assert_allclose(h.real, cm, rtol=3e-3)
        np.testing.assert_allclose(-h.imag, cd, rtol=3e-3)
        _, got_cf = added_mass_damping(fluid.density, fluid.kinematic_viscosity, R1, R2, LF,
                                       OMEGA_50HZ)
        np.testing.assert_allclose(got_cf, cf, rtol=0.01)


class TestExactSolutionTable62:
    """gamma = R1/R2 = 0.5; Re_omega = Omega R1^2 / nu (R1 = 1, nu = 1, Omega = Re)."""

    @pytest.mark.parametrize("re, cm, cd", [(10, 2.554, 4.380), (100, 2.209, 0.722),
                                            (1e3, 1.8449, 0.1935), (1e4, 1.7232, 0.0580),
                                            (1e5, 1.6846, 0.0180)])
    def test_cm_cd_gamma_half(self, re, cm, cd):
        h = hydrodynamic_function(1.0, 2.0, re, 1.0)
        # printed to four (C_m) and three or four (C_d) significant digits
        np.testing.assert_allclose(h.real, cm, rtol=3e-4)
        np.testing.assert_allclose(-h.imag, cd, rtol=2e-3)

    def test_depends_on_stokes_number_only(self):
        """Same Re_omega and gamma, different scales: the same H."""
        a = hydrodynamic_function(1.0, 2.0, 1e3, 1.0)
        b = hydrodynamic_function(0.01, 0.02, 314.0, 0.01**2 * 314.0 / 1e3)
        np.testing.assert_allclose(b, a, rtol=1e-9)

    @pytest.mark.parametrize("re", [10, 100, 1e3, 1e4])
    def test_unconfined_limit_is_stokes_solution(self, re):
        """R2 = 200 R1 against Stokes (1851): H = 1 + 4 K1(a) / (a K0(a)), a = sqrt(i Re)."""
        a = np.sqrt(1j * re)
        stokes = 1 + 4 * kv(1, a) / (a * kv(0, a))
        h = hydrodynamic_function(1.0, 200.0, re, 1.0)
        assert abs(h / stokes - 1) < 1e-4

    @pytest.mark.parametrize("gamma", [0.3, 0.5, 0.615, 0.8])
    def test_inviscid_confined_limit(self, gamma):
        """nu -> 0: C_m -> (1 + gamma^2) / (1 - gamma^2), C_d -> kappa_bl / sqrt(Re) -> 0."""
        re = 1e10  # Re_omega = Omega R1^2 / nu with Omega = Re, R1 = gamma, nu = gamma^2
        h = hydrodynamic_function(gamma, 1.0, re, gamma**2)
        inviscid = (1 + gamma**2) / (1 - gamma**2)
        kappa = 2 * math.sqrt(2) * (1 + gamma**3) / (1 - gamma**2) ** 2
        np.testing.assert_allclose(h.real, inviscid, rtol=1e-4)
        # and the boundary-layer correction of 6.2 accounts for the rest
        np.testing.assert_allclose(h.real, inviscid + kappa / math.sqrt(re), rtol=1e-7)
        np.testing.assert_allclose(-h.imag, kappa / math.sqrt(re), rtol=1e-3)

    def test_damping_positive_and_decreasing_with_stokes_number(self):
        cd = [-hydrodynamic_function(1.0, 2.0, re, 1.0).imag for re in np.geomspace(1, 1e6, 13)]
        assert np.all(np.array(cd) > 0) and np.all(np.diff(cd) < 0)


class TestLabImmersion113:
    @pytest.mark.parametrize("name, h_ref, ma_ref, cf_ref", [
        ("water", 2.2309 - 0.01197j, 0.291, 0.564),
        ("oil", 2.2862 - 0.0693j, 0.256, 2.81),
    ])
    def test_lab_disk_added_mass_and_damping(self, name, h_ref, ma_ref, cf_ref):
        fluid = FLUIDS[name]
        h = hydrodynamic_function(LAB_R1, LAB_R2, LAB_OMEGA, fluid.kinematic_viscosity)
        np.testing.assert_allclose(h.real, h_ref.real, atol=5e-5)
        np.testing.assert_allclose(h.imag, h_ref.imag, rtol=1e-3)
        ma, cf = added_mass_damping(fluid.density, fluid.kinematic_viscosity, LAB_R1, LAB_R2,
                                    LAB_LF, LAB_OMEGA)
        np.testing.assert_allclose(ma, ma_ref, atol=5e-4)
        np.testing.assert_allclose(cf, cf_ref, rtol=2e-3)
        # frequency ratio of the 1 kg disk (11.3 table): 0.880 water, 0.892 VG32
        expected = {"water": 0.880, "oil": 0.892}[name]
        np.testing.assert_allclose(math.sqrt(1.0 / (1.0 + ma)), expected, atol=5e-4)

    def test_added_mass_nearly_independent_of_speed(self):
        """M_a changes by at most 2 % between 0.5 and 2 omega_c; c_f grows like sqrt(Omega)."""
        fluid = FLUIDS["water"]
        args = (fluid.density, fluid.kinematic_viscosity, LAB_R1, LAB_R2, LAB_LF)
        (ma_lo, cf_lo), (ma_hi, cf_hi) = (added_mass_damping(*args, 0.5 * LAB_OMEGA),
                                          added_mass_damping(*args, 2.0 * LAB_OMEGA))
        assert abs(ma_hi / ma_lo - 1) < 0.02
        np.testing.assert_allclose(cf_hi / cf_lo, 2.0, rtol=0.02)


class TestSwirlForce:
    def test_matches_rotating_frame_mass_damper(self):
        """F = -M_a (z'' - 2 i l w z' - l^2 w^2 z) - c_f (z' - i l w z), z = x + i y; the kernel
        leaves out -M_a z'' (it sits on the mass side)."""
        ma, cf, lam, w = 0.291, 0.564, 0.45, 361.6
        x, y, vx, vy = 12e-6, -70e-6, 3e-3, -1e-3
        z, dz = complex(x, y), complex(vx, vy)
        lw = lam * w
        f = -ma * (-2j * lw * dz - lw**2 * z) - cf * (dz - 1j * lw * z)
        np.testing.assert_allclose(fluid_force(x, y, vx, vy, w, ma, cf, lam), [f.real, f.imag],
                                   rtol=1e-13)

    def test_no_swirl_is_pure_damping(self):
        fx, fy = fluid_force(1e-5, 2e-5, 0.3, -0.1, 300.0, 0.3, 2.0, 0.0)
        np.testing.assert_allclose([fx, fy], [-0.6, 0.2], rtol=1e-14)


class TestArguments:
    @pytest.mark.parametrize("args, name", [
        ((0.0, 0.05, 314.0, 1e-6), "inner_radius"),
        ((0.05, 0.05, 314.0, 1e-6), "outer_radius"),
        ((0.05, 0.04, 314.0, 1e-6), "outer_radius"),
        ((0.025, 0.05, 0.0, 1e-6), "omega"),
        ((0.025, 0.05, -3.0, 1e-6), "omega"),
        ((0.025, 0.05, 314.0, 0.0), "kinematic_viscosity"),
        ((0.025, 0.05, math.nan, 1e-6), "omega"),
    ])
    def test_hydrodynamic_function_bad_args_raise(self, args, name):
        with pytest.raises(ValueError, match=name):
            hydrodynamic_function(*args)

    @pytest.mark.parametrize("kwargs, name", [(dict(density=0.0), "density"),
                                              (dict(immersed_length=-0.1), "immersed_length")])
    def test_added_mass_damping_bad_args_raise(self, kwargs, name):
        args = dict(density=998.2, kinematic_viscosity=1e-6, inner_radius=0.025,
                    outer_radius=0.05, immersed_length=0.2, omega=314.0) | kwargs
        with pytest.raises(ValueError, match=name):
            added_mass_damping(**args)

    def test_unknown_fluid_lists_valid_names(self):
        with pytest.raises(ValueError, match="glycerol.*oil.*water"):
            get_fluid("mercury")
