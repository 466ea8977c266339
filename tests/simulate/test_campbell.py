"""Campbell diagrams (natural frequencies against speed, critical speeds, migration under
looseness and rub) and bifurcation sweeps (steady motion over speed, seed 001)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rotorfault.simulate import get_preset
from rotorfault.simulate.bifurcation import (
    CHAOS_STRETCH,
    BifurcationSweep,
    bifurcation_sweep,
    motion_label,
    neighbour_stretch,
    onset_speeds,
    subsynchronous_line,
)
from rotorfault.simulate.build import parameter_row
from rotorfault.simulate.campbell import (
    RPM,
    contact_coefficients,
    default_preset_speeds,
    lifted_kappa,
    line_crossings,
    machine_campbell,
    migrated_machines,
    preset_campbell,
)
from rotorfault.simulate.linear import first_critical_speed
from rotorfault.simulate.machine_analysis import analyse_machine
from rotorfault.simulate.machine_description import Faults
from rotorfault.simulate.machine_file import builtin_machine, load_machine
from rotorfault.simulate.records import make_record


@pytest.fixture(scope="module")
def lab():
    return preset_campbell("lab", np.linspace(150.0, 800.0, 66))


@pytest.fixture(scope="module")
def seed001():
    return preset_campbell("seed001")


class TestPresetCampbell:
    def test_lab_critical_speed_equals_linear_first_critical(self, lab):
        linear = first_critical_speed(parameter_row(make_record("lab", omega=300.0)))
        assert lab.critical_speeds.size == 2          # horizontal, vertical support modes
        assert abs(lab.critical_speeds[0] / linear - 1.0) < 0.005
        assert abs(lab.critical_speeds[0] / get_preset("lab").first_critical_speed - 1) < 0.005

    def test_lab_2x_crossings_at_half_the_critical_speeds(self, lab):
        np.testing.assert_allclose(lab.critical_speeds_2x, lab.critical_speeds / 2, rtol=1e-6)

    def test_seed001_oil_film_criticals_follow_the_film_coefficients(self, seed001):
        # physics.md 9: 1X meets a damped natural frequency near 279 and 707 rad/s
        assert abs(seed001.critical_speeds[0] / get_preset("seed001").first_critical_speed
                   - 1.0) < 0.005
        assert np.any(np.abs(seed001.critical_speeds - 707.0) < 7.0)
        # the film stiffens with speed: the lowest natural frequency rises
        lowest = np.nanmin(seed001.frequencies, axis=1)
        assert lowest[-1] > 1.2 * lowest[0]

    @pytest.mark.parametrize("name", ["lab", "seed001"])
    def test_looseness_lowers_and_rub_raises_the_lowest_natural_frequency(self, name, lab,
                                                                         seed001):
        d = {"lab": lab, "seed001": seed001}[name]
        base = np.nanmin(d.frequencies, axis=1)
        loose = np.nanmin(d.migration["looseness"], axis=1)
        rub = np.nanmin(d.migration["rub"], axis=1)
        assert np.all(loose < base) and np.all(rub > base)

    def test_rub_contact_stiffness_is_the_stator_stiffness_of_the_rub_law(self):
        p = parameter_row(make_record("seed001", omega=700.0, rub=True, rub_damping=50.0))
        k, c = contact_coefficients(p)
        assert k == pytest.approx(3.5e6, rel=1e-9) and c == pytest.approx(50.0, rel=1e-6)

    def test_stiffer_stator_and_looser_bolt_move_further(self):
        w = np.array([400.0, 500.0])
        soft = preset_campbell("lab", w, overrides={"rub_stiffness": 1e6, "loose_kappa": 0.3})
        hard = preset_campbell("lab", w, overrides={"rub_stiffness": 5e6, "loose_kappa": 0.05})
        assert hard.migration["rub"][0, 0] > soft.migration["rub"][0, 0]
        assert hard.migration["looseness"][0, 0] < soft.migration["looseness"][0, 0]

    def test_to_dict_has_the_contract_keys_in_rpm_and_hz(self, lab):
        d = lab.to_dict()
        assert len(d["speed_rpm"]) == len(d["natural_frequencies_hz"]) == 66
        assert d["critical_speeds_rpm"] == sorted(d["critical_speeds_rpm"])
        assert d["speed_rpm"][0] == pytest.approx(150.0 * RPM)
        assert d["natural_frequencies_hz"][0][0] == pytest.approx(
            lab.frequencies[0, 0] / (2 * np.pi), rel=1e-6)
        assert d["migration"]["looseness"]["lowest_hz_change_percent"] < 0
        assert d["migration"]["rub"]["lowest_hz_change_percent"] > 0

    def test_default_speeds(self):
        w = default_preset_speeds("lab")
        wc = get_preset("lab").first_critical_speed
        assert w[0] == pytest.approx(0.3 * wc) and w[-1] == pytest.approx(2.2 * wc)

    @pytest.mark.parametrize(("args", "kwargs", "match"), [
        (("nope", [100.0]), {}, "unknown preset"),
        (("lab", [200.0, 100.0]), {}, "strictly ascending"),
        (("lab", [0.0, 100.0]), {}, "> 0"),
        (("lab", [[100.0]]), {}, "1-D"),
        (("lab", [100.0, np.nan]), {}, "finite"),
        (("lab", [100.0]), {"overrides": {"omega": 3.0}}, "may not set omega"),
        (("lab", [100.0]), {"migration": "yes"}, "True or False"),
    ])
    def test_bad_arguments(self, args, kwargs, match):
        with pytest.raises(ValueError, match=match):
            preset_campbell(*args, **kwargs)

    def test_line_crossings_of_a_known_function(self):
        speeds = np.linspace(1.0, 10.0, 10)
        got = line_crossings(speeds, lambda w: np.array([5.0, 20.0]), 1.0)
        np.testing.assert_allclose(got, [5.0], rtol=1e-9)
        np.testing.assert_allclose(line_crossings(speeds, lambda w: np.array([5.0]), 2.0),
                                   [2.5], rtol=1e-9)
        with pytest.raises(ValueError, match="order"):
            line_crossings(speeds, lambda w: np.array([5.0]), 0.0)


class TestMachineCampbell:
    def test_criticals_equal_the_machine_summary(self):
        machine = builtin_machine()
        top = 2.0 * machine.operation.max_service_rpm      # the summary's search range
        d = machine_campbell(machine, np.linspace(0.0, top / RPM, 25), migration=False)
        summary = analyse_machine(machine)
        assert d.to_dict()["critical_speeds_rpm"] == summary["critical_speeds_rpm"]
        assert d.frequencies.shape == (25, 8) and not d.migration

    @pytest.mark.parametrize("name", ["two_disk_rig", "lab_rig"])
    def test_migration_lifted_pedestal_lowers_full_contact_raises(self, name):
        """Seed 002's migration on a machine: softening a support can only lower each
        natural frequency at standstill, and the stator spring of a full rub raises the
        lowest one (Rayleigh's monotonicity of the undamped eigenvalues)."""
        machine = (builtin_machine() if name == "two_disk_rig" else
                   load_machine(Path(__file__).parents[2] / "examples" / "lab_rig.toml"))
        d = machine_campbell(machine, np.linspace(0.0, 1000.0, 5))
        assert set(d.migration) == {"looseness", "rub"}
        healthy, loose, rub = d.frequencies[0], d.migration["looseness"][0], d.migration["rub"][0]
        assert np.all(loose <= healthy * (1 + 1e-9))
        assert np.min(loose / healthy) < 0.99              # the loose support's mode drops
        assert rub[0] > 1.01 * healthy[0]
        migrated = migrated_machines(machine)
        loose_bearing = machine.bearing(machine.faults.looseness.bearing)
        lifted = migrated["looseness"].bearing(loose_bearing.name).pedestal
        assert lifted.ky == pytest.approx(loose_bearing.pedestal.ky * lifted_kappa())
        assert lifted.kx == loose_bearing.pedestal.kx       # only the vertical contact opens
        data = d.to_dict()
        assert data["migration"]["looseness"]["lowest_hz_change_percent"] <= 0
        assert data["migration"]["rub"]["lowest_hz_change_percent"] > 0

    def test_a_machine_without_fault_tables_has_no_migration(self):
        bare = replace(builtin_machine(), faults=Faults())
        assert migrated_machines(bare) == {}
        assert not machine_campbell(bare, np.linspace(0.0, 500.0, 3)).migration
        with pytest.raises(ValueError, match="True or False"):
            machine_campbell(bare, np.linspace(0.0, 500.0, 3), migration=1)

    def test_bad_machine_argument(self):
        with pytest.raises(ValueError, match="MachineDescription"):
            machine_campbell("two_disk_rig")


class TestMotionLabels:
    def test_periods_quasi_periodic_and_chaos(self):
        assert motion_label(np.array([[1.0, 0.0]] * 30), 1.0) == "P1"
        p4 = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]] * 12)
        assert motion_label(p4, 4.0) == "P4"
        k = np.arange(96)
        circle = np.column_stack([np.cos(2.0 * k), np.sin(2.0 * k)])
        assert motion_label(circle, 4.0) == "QP"
        x = [0.3]
        for _ in range(95):
            x.append(3.9 * x[-1] * (1.0 - x[-1]))
        logistic = np.column_stack([x, np.zeros(96)])
        assert neighbour_stretch(logistic) > CHAOS_STRETCH
        assert motion_label(logistic, 1.0) == "chaos"
        assert motion_label(np.zeros((2, 2)), 1.0) == "unknown"

    def test_subsynchronous_line(self):
        t = np.arange(40000) / 1e4
        x = np.cos(2 * np.pi * 60 * t) + 0.25 * np.cos(2 * np.pi * 21 * t)
        order, ratio = subsynchronous_line(x, 1e4, 2 * np.pi * 60)
        assert order == pytest.approx(0.35, abs=0.005) and ratio == pytest.approx(0.25, rel=0.05)

    @pytest.mark.parametrize(("call", "match"), [
        (lambda: motion_label(np.zeros(5), 1.0), "n_rev, n_coord"),
        (lambda: neighbour_stretch(np.zeros((20, 2)), steps=0), "steps"),
        (lambda: subsynchronous_line(np.zeros(100), 0.0, 1.0), "positive"),
        (lambda: bifurcation_sweep("lab", [-1.0]), "> 0"),
        (lambda: bifurcation_sweep("lab", [100.0], revolutions=3), "revolutions"),
        (lambda: bifurcation_sweep("lab", [100.0], record_options={"omega": 1.0}),
         "may not set omega"),
        (lambda: bifurcation_sweep("nope", [100.0]), "unknown preset"),
        (lambda: onset_speeds("x"), "BifurcationSweep"),
    ])
    def test_bad_arguments(self, call, match):
        with pytest.raises(ValueError, match=match):
            call()


def test_seed001_bifurcation_p1_then_p2_near_600_700_then_oil_whip():
    """seed001, preset unbalance (50 um), no crack or rub: P1 at low speed, the first period
    doubling between 580 and 700 rad/s (measured: 600), quasi-periodic oil whip at about
    0.34X at 1600 rad/s (physics.md 7 and 9)."""
    speeds = [400.0, 520.0, 580.0, 620.0, 660.0, 700.0, 1600.0]
    calls = []
    sweep = bifurcation_sweep("seed001", speeds, progress=lambda d, n: calls.append((d, n)))
    assert isinstance(sweep, BifurcationSweep) and all(s == "ok" for s in sweep.status)
    assert sweep.motion[:3] == ["P1", "P1", "P1"]
    onset = onset_speeds(sweep)
    assert 580.0 < onset["P2"] <= 700.0 and onset["non_P1"] == onset["P2"]
    assert sweep.motion[-1] == "QP"
    assert 0.30 < sweep.facts[-1]["subsync_order"] < 0.40
    assert sweep.facts[-1]["subsync_to_1x"] > 1.0            # whip dominates 1X
    assert sweep.poincare.shape == (7, 96, 2) and np.all(np.isfinite(sweep.poincare))
    assert calls[-1] == (7, 7)
    d = sweep.to_dict()
    assert d["motion"] == sweep.motion and len(d["poincare_x_um"][0]) == 96


def test_two_crossings_between_two_grid_speeds_are_both_found():
    """On a coarse grid both lab criticals (x and y directions, 190 rpm apart) and both 2X
    crossings fall between two grid speeds: each is found, as on a fine grid."""
    fine = preset_campbell("lab", np.linspace(100.0, 800.0, 111), migration=False)
    coarse = preset_campbell("lab", np.linspace(100.0, 800.0, 8), migration=False)
    assert fine.critical_speeds.size == 2 and fine.critical_speeds_2x.size == 2
    np.testing.assert_allclose(coarse.critical_speeds, fine.critical_speeds, rtol=1e-6)
    np.testing.assert_allclose(coarse.critical_speeds_2x, fine.critical_speeds_2x, rtol=1e-6)
