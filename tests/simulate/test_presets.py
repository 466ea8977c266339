"""Rotor presets (physics.md 1.4, 1.6, 9 and 11.1) and record validation."""

import math

import numpy as np
import pytest

from rotorfault.simulate import get_preset, make_record
from rotorfault.simulate import model as m
from rotorfault.simulate.build import parameter_row, static_state
from rotorfault.simulate.linear import natural_frequencies
from rotorfault.simulate.presets import preset_names

E_STEEL = 210e9


class TestCriticalSpeeds:
    def test_lab_first_critical_is_3453_rpm(self):
        lab = get_preset("lab")
        assert abs(lab.first_critical_rpm - 3453) <= 5
        np.testing.assert_allclose(lab.first_critical_speed, 361.6, atol=0.5)

    def test_lab_vertical_mode_and_journal_modes(self):
        """11.1: horizontal 3453 rpm, vertical 3642 rpm, journal modes 22.9k / 43.5k rpm."""
        p = parameter_row(make_record("lab", omega=300.0))
        rpm = natural_frequencies(p, undamped=True) * 60 / (2 * math.pi)
        np.testing.assert_allclose(rpm[:2], [3453, 3642], atol=0.5)
        np.testing.assert_allclose(rpm[2:], [22.9e3, 43.5e3], atol=50)

    def test_seed001_first_critical_near_279_rad_s(self):
        assert abs(get_preset("seed001").first_critical_speed - 279.0) <= 3.0

    def test_lab_bolted_housing_keeps_the_critical_speed(self):
        """11: 1/k_brg + 1/k_b = 1/k_sY, so a bolted loose-capable record has the same
        undamped natural frequencies as the rigid-housing one."""
        rigid = natural_frequencies(parameter_row(make_record("lab", omega=300.0)),
                                    undamped=True)
        housing = natural_frequencies(parameter_row(make_record("lab", omega=300.0,
                                                                looseness=True)),
                                      undamped=True)
        np.testing.assert_allclose(housing[:2], rigid[:2], rtol=2e-3)


class TestPresetValues:
    def test_lab_shaft_stiffness_is_48_ei_over_l3(self):
        v = get_preset("lab").values
        inertia = math.pi * (2 * v["shaft_radius"]) ** 4 / 64
        np.testing.assert_allclose(v["k0"], 48 * E_STEEL * inertia / v["span"] ** 3, rtol=2e-3)

    def test_seed001_span_consistent_with_k0(self):
        """1.6: span (48 E I / k0)^(1/3) = 0.498 m for R_s = 25 mm steel."""
        v = get_preset("seed001").values
        inertia = math.pi * v["shaft_radius"] ** 4 / 4
        np.testing.assert_allclose((48 * E_STEEL * inertia / v["k0"]) ** (1 / 3), v["span"],
                                   atol=1e-3)

    def test_seed001_table_1_values(self):
        v = get_preset("seed001").values
        got = [v[k] for k in ("m1", "m2", "k0", "c1", "c2", "bearing_radius", "bearing_length",
                              "bearing_clearance", "bearing_viscosity", "unbalance_e")]
        np.testing.assert_allclose(got, [4, 32, 2.5e7, 1050, 2100, 0.025, 0.012, 0.11e-3, 0.018,
                                         0.05e-3])

    def test_lab_static_position(self):
        """11.1: journal at -2.94 um, disk at -67.9 um (sag 65.0 um); the housing weight lowers
        the journal of a loose-capable record by a further 1.2 um (11)."""
        s = static_state(parameter_row(make_record("lab", omega=300.0)))
        np.testing.assert_allclose(s[[1, 3]] * 1e6, [-2.94, -67.9], atol=0.01)
        assert s[0] == s[2] == 0.0
        loose = static_state(parameter_row(make_record("lab", omega=300.0, looseness=True)))
        np.testing.assert_allclose((s[1] - loose[1]) * 1e6, 1.2, atol=0.05)

    def test_seed001_static_journal_at_700_rad_s(self):
        """2.5: journal at (46.1, -71.4) um; disk below it by the shaft sag 12.56 um."""
        s = static_state(parameter_row(make_record("seed001", omega=700.0)))
        np.testing.assert_allclose(s[:2] * 1e6, [46.1, -71.4], atol=0.05)
        np.testing.assert_allclose((s[1] - s[3]) * 1e6, 12.56, atol=0.01)

    def test_crack_record_gets_table_stiffness_changes(self):
        p = parameter_row(make_record("lab", omega=180.0, crack=True))
        np.testing.assert_allclose([p[m.CK_XI] / p[m.K0], p[m.CK_ETA] / p[m.K0]],
                                   [0.0393, 0.0041], atol=1e-4)
        healthy = parameter_row(make_record("lab", omega=180.0))
        assert healthy[m.CK_XI] == healthy[m.CK_ETA] == 0.0


class TestValidation:
    def test_unknown_preset_lists_valid_names(self):
        with pytest.raises(ValueError, match="unknown preset 'nope'") as err:
            get_preset("nope")
        for name in preset_names():
            assert name in str(err.value)
        assert {"lab", "seed001"} <= set(preset_names())

    @pytest.mark.parametrize("override, key", [
        (dict(m2=-1.0), "m2"),
        (dict(crack_depth=1.5), "crack_depth"),
        (dict(unbalance_e=-1e-6), "unbalance_e"),
        (dict(rub_friction=math.nan), "rub_friction"),
        (dict(crack_model="hinge"), "crack_model"),
        (dict(not_a_parameter=1.0), "not_a_parameter"),
    ])
    def test_bad_override_raises_naming_the_key(self, override, key):
        with pytest.raises(ValueError, match=key):
            make_record("lab", omega=300.0, crack=True, **override)

    def test_speed_given_once(self):
        with pytest.raises(ValueError, match="exactly one"):
            make_record("lab", omega=300.0, speed_rpm=3000.0)
        with pytest.raises(ValueError, match="exactly one"):
            make_record("lab")

    def test_speed_rpm_converts_to_rad_s(self):
        np.testing.assert_allclose(make_record("lab", speed_rpm=3000.0)["omega"],
                                   3000 * 2 * math.pi / 60, rtol=1e-15)

    def test_unknown_fluid_raises(self):
        with pytest.raises(ValueError, match="unknown fluid"):
            make_record("lab", omega=300.0, fluid="honey")


class TestRubContactRamp:
    """One contact-ramp rule for the presets and machines (physics.md 4.2: w = 1-2 um,
    about 1 % of the clearance)."""

    def test_a_preset_ramp_is_one_percent_of_a_small_clearance(self):
        p = parameter_row(make_record("lab", omega=300.0, rub=True, rub_clearance=95e-6))
        assert p[m.RUB_W] == pytest.approx(0.95e-6, rel=1e-12)

    def test_a_preset_ramp_is_capped_on_a_large_clearance(self):
        from rotorfault.simulate.rub import RUB_RAMP_M

        p = parameter_row(make_record("lab", omega=300.0, rub=True, rub_clearance=1.2e-3))
        assert p[m.RUB_W] == RUB_RAMP_M == 2e-6        # 1 % would be 12 um

    @pytest.mark.parametrize("clearance, ratio", [(0.0, 0.01), (-1e-4, 0.01),
                                                  (float("nan"), 0.01), (1e-4, 0.0),
                                                  (1e-4, 1.5)])
    def test_bad_ramp_arguments_are_refused(self, clearance, ratio):
        from rotorfault.simulate.rub import contact_ramp_width

        with pytest.raises(ValueError, match="clearance|ratio"):
            contact_ramp_width(clearance, ratio)
