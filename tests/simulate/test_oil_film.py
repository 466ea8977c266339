"""Short-bearing oil-film force (Capone 1991) against physics.md 2.2-2.5 and 9.

The closed form is checked against the unit-test table of 2.3, Ocvirk's static short-bearing
solution, and an independent quadrature of the pressure integral of 2.2; the guards of 2.4 and
the static equilibrium and linear film coefficients of 2.5 (seed001 at 700 rad/s) follow.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from rotorfault.simulate import force_scale, oil_film_force, static_equilibrium
from rotorfault.simulate.oil_film import capone_force, ocvirk_load

# seed001 bearing (physics.md 1.4): R, L, c (m), mu (Pa s); load per bearing W (N)
R, L, C, MU = 0.025, 0.012, 0.11e-3, 0.018
W_SEED001 = (4.0 + 32.0 / 2) * 9.81


def quadrature_force(x, y, xp, yp):
    """Nondimensional force of physics.md 2.2 by numerical integration of the half-Sommerfeld
    pressure: f = 2 int Q / h^3 (cos, sin) over the arc where Q < 0 (positive pressure)."""
    u, v = x - 2.0 * yp, y + 2.0 * xp
    # Q = u sin(t) - v cos(t) = r_v sin(t - atan2(v, u)) is negative on (beta + pi, beta + 2 pi)
    beta = math.atan2(v, u)
    lo, hi = beta + math.pi, beta + 2.0 * math.pi

    def integrand(t, comp):
        q = u * math.sin(t) - v * math.cos(t)
        h = 1.0 - x * math.cos(t) - y * math.sin(t)
        return 2.0 * q / h**3 * (math.cos(t) if comp == 0 else math.sin(t))

    opts = dict(epsabs=1e-13, epsrel=1e-11, limit=200)
    return (quad(integrand, lo, hi, args=(0,), **opts)[0],
            quad(integrand, lo, hi, args=(1,), **opts)[0])


class TestCaponeClosedForm:
    @pytest.mark.parametrize(
        "state, expected",
        [
            ((0.6, 0.0, 0.0, 0.0), (-3.515625, 3.681554)),
            ((0.0, -0.6, 0.0, 0.0), (3.681554, 3.515625)),
            ((0.3, -0.4, 0.05, -0.02), (0.404828, 3.568481)),
            ((-0.2, -0.7, -0.03, 0.04), (9.087764, 6.022331)),
            ((0.0, -0.5, 0.1, 0.0), (1.451039, 1.066667)),  # u = 0 exactly
        ],
    )
    def test_force_matches_unit_test_table_2_3(self, state, expected):
        fx, fy = oil_film_force(*state)
        np.testing.assert_allclose([float(fx), float(fy)], expected, rtol=1e-6)

    @pytest.mark.parametrize("eps", [0.1, 0.3, 0.5, 0.7, 0.9])
    @pytest.mark.parametrize("angle_deg", [0.0, -90.0, 137.0])
    def test_static_limit_is_ocvirk_short_bearing(self, eps, angle_deg):
        """Zero velocity: radial (towards the centre) 4 e^2 / (1 - e^2)^2, tangential (along the
        spin) pi e / (1 - e^2)^1.5, whatever the direction of the displacement."""
        a = math.radians(angle_deg)
        fx, fy = (float(f) for f in oil_film_force(eps * math.cos(a), eps * math.sin(a), 0, 0))
        radial_inwards = -(fx * math.cos(a) + fy * math.sin(a))
        tangential = -fx * math.sin(a) + fy * math.cos(a)
        one = 1.0 - eps**2
        np.testing.assert_allclose(radial_inwards, 4 * eps**2 / one**2, rtol=1e-10)
        np.testing.assert_allclose(tangential, math.pi * eps / one**1.5, rtol=1e-10)
        np.testing.assert_allclose(math.hypot(fx, fy), float(ocvirk_load(eps)), rtol=1e-10)

    def test_closed_form_equals_pressure_quadrature_for_random_states(self):
        rng = np.random.default_rng(20240601)
        n = 40
        eps = 0.9 * np.sqrt(rng.uniform(size=n))
        ang = rng.uniform(0, 2 * np.pi, size=n)
        x, y = eps * np.cos(ang), eps * np.sin(ang)
        xp, yp = rng.uniform(-0.5, 0.5, size=(2, n))
        fx, fy = oil_film_force(x, y, xp, yp)
        ref = np.array([quadrature_force(*s) for s in zip(x, y, xp, yp)])
        np.testing.assert_allclose(fx, ref[:, 0], rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(fy, ref[:, 1], rtol=1e-8, atol=1e-10)

    def test_atan2_guard_gives_positive_fy_when_v_is_zero(self):
        """At (0.6, 0, 0, 0) v = 0 exactly; the sign-function form of alpha gives fy = -3.68."""
        fx, fy = capone_force(0.6, 0.0, 0.0, 0.0)
        assert fy > 0
        np.testing.assert_allclose(fy, 3.681554, rtol=1e-6)
        # the mirror state y -> -y (v still 0 at -x) keeps the physics: force along the spin
        fx2, fy2 = capone_force(-0.6, 0.0, 0.0, 0.0)
        np.testing.assert_allclose([fx2, fy2], [-fx, -fy], rtol=1e-12)

    @pytest.mark.parametrize("state", [(0.0, 0.0, 0.0, 0.0),   # at rest at the centre
                                       (0.3, 0.0, 0.0, 0.15),  # half-speed whirl: u = v = 0
                                       (0.0, -0.4, 0.2, 0.0)])
    def test_force_vanishes_when_squeeze_vector_is_zero(self, state):
        fx, fy = capone_force(*state)
        assert math.isfinite(fx) and math.isfinite(fy)
        assert abs(fx) < 1e-12 and abs(fy) < 1e-12

    def test_arrays_broadcast_to_common_shape(self):
        x = np.linspace(-0.5, 0.5, 6).reshape(2, 3)
        fx, fy = oil_film_force(x, -0.3, 0.0, np.zeros((1, 3)))
        assert fx.shape == fy.shape == (2, 3)
        np.testing.assert_allclose(fx[1, 2], capone_force(0.5, -0.3, 0.0, 0.0)[0], rtol=1e-14)

    @pytest.mark.parametrize("state", [(1.0, 0.0, 0.0, 0.0), (0.8, 0.6, 0.0, 0.0),
                                       (0.0, -1.2, 0.1, 0.0)])
    def test_eccentricity_at_or_above_one_raises(self, state):
        with pytest.raises(ValueError, match="eccentricity"):
            oil_film_force(*state)

    @pytest.mark.parametrize("bad", [0, 1, 2, 3])
    def test_nan_input_raises(self, bad):
        state = [0.3, -0.2, 0.0, 0.0]
        state[bad] = math.nan
        with pytest.raises(ValueError):
            oil_film_force(*state)


class TestForceScaleAndEquilibrium:
    def test_force_scale_seed001_at_700_rad_s(self):
        sigma = float(force_scale(MU, 700.0, R, L, C))
        np.testing.assert_allclose(sigma, 11.246, rtol=1e-4)
        np.testing.assert_allclose(sigma / 700.0, 1.6066e-2, rtol=1e-4)
        np.testing.assert_allclose(sigma / W_SEED001, 0.0573, rtol=1e-3)

    def test_force_scale_is_proportional_to_speed(self):
        s = force_scale(MU, np.array([100.0, 200.0, 700.0]), R, L, C)
        np.testing.assert_allclose(s / np.array([100.0, 200.0, 700.0]), s[0] / 100.0, rtol=1e-14)

    @pytest.mark.parametrize("bad", [dict(radius=0.0), dict(length=-1e-3),
                                     dict(clearance=0.0), dict(viscosity_pa_s=math.nan)])
    def test_force_scale_rejects_nonpositive_geometry(self, bad):
        args = dict(viscosity_pa_s=MU, omega=700.0, radius=R, length=L, clearance=C) | bad
        with pytest.raises(ValueError, match=next(iter(bad))):
            force_scale(**args)

    def test_static_equilibrium_seed001_at_700_rad_s(self):
        eps, x, y = static_equilibrium(W_SEED001 / float(force_scale(MU, 700.0, R, L, C)))
        np.testing.assert_allclose(float(eps), 0.7723, atol=5e-5)
        np.testing.assert_allclose(math.degrees(math.atan2(x, -y)), 32.86, atol=5e-3)
        np.testing.assert_allclose([float(x), float(y)], [0.4191, -0.6487], atol=5e-5)
        np.testing.assert_allclose([float(x) * C * 1e6, float(y) * C * 1e6], [46.1, -71.4],
                                   atol=0.05)

    def test_static_equilibrium_balances_the_load(self):
        """The film force at the equilibrium position is the weight, straight up."""
        ratio = np.array([0.5, 3.0, 17.4458, 200.0])
        eps, x, y = static_equilibrium(ratio)
        fx, fy = oil_film_force(x, y, 0.0, 0.0)
        np.testing.assert_allclose(fx, 0.0, atol=1e-7)
        np.testing.assert_allclose(fy, ratio, rtol=1e-9)
        assert np.all(x > 0)  # displaced towards +X, the direction of spin (2.5)

    @pytest.mark.parametrize("omega, eps", [(200.0, 0.875), (500.0, 0.806), (1000.0, 0.731),
                                            (2000.0, 0.631)])
    def test_equilibrium_eccentricity_versus_speed_table_9(self, omega, eps):
        got, _, _ = static_equilibrium(W_SEED001 / float(force_scale(MU, omega, R, L, C)))
        np.testing.assert_allclose(float(got), eps, atol=5e-4)

    def test_linear_film_coefficients_at_700_rad_s(self):
        """Central differences of sigma f at the equilibrium (2.5): K_b in MN/m, C_b in kN s/m."""
        w = 700.0
        sigma = float(force_scale(MU, w, R, L, C))
        _, x, y = static_equilibrium(W_SEED001 / sigma)
        h = 1e-6
        k = np.zeros((2, 2))
        c = np.zeros((2, 2))
        for j in range(2):
            d = np.eye(2)[j] * h
            fp = np.array(capone_force(x + d[0], y + d[1], 0.0, 0.0))
            fm = np.array(capone_force(x - d[0], y - d[1], 0.0, 0.0))
            k[:, j] = -(fp - fm) / (2 * h) * sigma / C
            fp = np.array(capone_force(x, y, d[0], d[1]))
            fm = np.array(capone_force(x, y, -d[0], -d[1]))
            c[:, j] = -(fp - fm) / (2 * h) * sigma / (C * w)
        np.testing.assert_allclose(k / 1e6, [[3.36, -0.94], [-9.00, 13.94]], atol=6e-3)
        np.testing.assert_allclose(c / 1e3, [[3.20, -4.96], [-4.96, 19.84]], atol=6e-3)
        # a short bearing's squeeze-film damping is symmetric
        np.testing.assert_allclose(c[0, 1], c[1, 0], rtol=1e-6)

    @pytest.mark.parametrize("bad", [0.0, -1.0, math.nan])
    def test_static_equilibrium_rejects_nonpositive_load(self, bad):
        with pytest.raises(ValueError, match="load_ratio"):
            static_equilibrium(bad)
