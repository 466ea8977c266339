"""Finite-element rotor: the beam element against closed forms, the assembled model against
the published examples of Friswell et al. (2010) and against the lab preset's 4-DOF model."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import eigh

from rotorfault.simulate import get_preset, static_equilibrium
from rotorfault.simulate.beam import (
    element_rotary_mass,
    element_stiffness,
    element_translational_mass,
    section_properties,
    shaft_element,
    shear_coefficient,
    shear_parameter,
)
from rotorfault.simulate.fe_linear import (
    RPM,
    critical_speeds,
    damped_modes,
    first_instability,
    static_deflection,
    unbalance_response,
)
from rotorfault.simulate.fe_rotor import build_fe_rotor
from rotorfault.simulate.machine_description import Disk
from rotorfault.simulate.machine_file import load_machine, parse_machine
from rotorfault.simulate.oil_film import force_scale

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
E, G, RHO = 2.11e11, 8.12e10, 7810.0


def _pinned_pinned(length, diameter, n_el, *, rotary, shear):
    """One bending plane, w = 0 at both ends; lowest natural frequencies (rad/s)."""
    area, inertia = section_properties(diameter)
    le = length / n_el
    phi = 0.0
    if shear:
        phi = shear_parameter(E, G, area, inertia, le, shear_coefficient(E / (2 * G) - 1))
    n = 2 * (n_el + 1)
    m, k = np.zeros((n, n)), np.zeros((n, n))
    for e in range(n_el):
        ix = np.ix_(range(2 * e, 2 * e + 4), range(2 * e, 2 * e + 4))
        m[ix] += element_translational_mass(RHO, area, le, phi)
        if rotary:
            m[ix] += element_rotary_mass(RHO, inertia, le, phi)
        k[ix] += element_stiffness(E, inertia, le, phi)
    free = [i for i in range(n) if i not in (0, n - 2)]
    return np.sqrt(eigh(k[np.ix_(free, free)], m[np.ix_(free, free)], eigvals_only=True))


def _timoshenko_pinned(length, diameter, mode):
    """Closed form of a simply supported Timoshenko beam: the lower root of
    (kGA k^2 - rho A w^2)(E I k^2 + kGA - rho I w^2) = (kGA k)^2, k = n pi / L."""
    area, inertia = section_properties(diameter)
    kga = shear_coefficient(E / (2 * G) - 1) * G * area
    kn = mode * math.pi / length
    a = RHO * area * RHO * inertia
    b = -(RHO * area * (E * inertia * kn**2 + kga) + RHO * inertia * kga * kn**2)
    c = kga * kn**2 * E * inertia * kn**2
    return math.sqrt((-b - math.sqrt(b * b - 4 * a * c)) / (2 * a))


def test_euler_bernoulli_element_gives_pinned_pinned_closed_form():
    length, d = 1.5, 0.05
    area, inertia = section_properties(d)
    exact = (np.arange(1, 4) * math.pi / length) ** 2 * math.sqrt(E * inertia / (RHO * area))
    fe = _pinned_pinned(length, d, 20, rotary=False, shear=False)[:3]
    np.testing.assert_allclose(fe, exact, rtol=1e-4)


def test_timoshenko_element_gives_thick_beam_closed_form_and_shear_lowers_it():
    length, d = 0.25, 0.05                      # L/D = 5: shear and rotary inertia matter
    exact = np.array([_timoshenko_pinned(length, d, n) for n in (1, 2, 3)])
    fe = _pinned_pinned(length, d, 60, rotary=True, shear=True)[:3]
    np.testing.assert_allclose(fe, exact, rtol=1e-3)
    bernoulli = _pinned_pinned(length, d, 60, rotary=False, shear=False)[:3]
    assert np.all(bernoulli / fe - 1 > [0.02, 0.08, 0.15])   # shear matters more up the modes


def test_gyroscopic_matrix_is_skew_and_rigid_motions_are_free():
    m, k, g = shaft_element(E, G, RHO, 0.3, 0.06, 0.02)
    np.testing.assert_allclose(g, -g.T, atol=0)
    np.testing.assert_allclose(m, m.T, atol=0)
    rigid_x = np.array([1, 0, 1, 0, 0, 0, 0, 0.0])
    tilt_y = np.array([0, 0, 0, 0, 0, 1, 0.3, 1.0])           # y = z, b = 1 everywhere
    assert np.abs(k @ rigid_x).max() < 1e-6 and np.abs(k @ tilt_y).max() < 1e-3
    area, _ = section_properties(0.06, 0.02)
    assert rigid_x @ m @ rigid_x == pytest.approx(RHO * area * 0.3, rel=1e-12)


def _friswell(kyy, bore=0.05):
    """Friswell et al. (2010) Examples 5.9.1 (kyy = 1 MN/m) and 5.9.2 (0.8 MN/m): 1.5 m,
    50 mm shaft in 6 elements, steel disks 280 and 350 mm by 70 mm with a 50 mm bore."""
    disks = []
    for name, pos, do in (("d1", 0.5, 0.28), ("d2", 1.0, 0.35)):
        ro, ri, h = do / 2, bore / 2, 0.07
        mass = RHO * math.pi * (ro**2 - ri**2) * h
        disks.append(f'[[disk]]\nname = "{name}"\nposition = {pos}\nmass = {mass}\n'
                     f'polar_inertia = {mass * (ro**2 + ri**2) / 2}\n'
                     f'diametral_inertia = {mass * (ro**2 + ri**2) / 4 + mass * h * h / 12}\n')
    bearings = "".join(f'[[bearing]]\nname = "{n}"\nposition = {p}\nkxx = 1e6\nkyy = {kyy}\n'
                       for n, p in (("l", 0.0), ("r", 1.5)))
    return parse_machine(f'''name = "friswell"
[material]
youngs_modulus = {E}
shear_modulus = {G}
density = {RHO}
[[shaft]]
length = 1.5
outer_diameter = 0.05
elements = 6
{"".join(disks)}{bearings}[[probe]]
name = "d1"
position = 0.5
[operation]
speed_rpm = [100, 4000]
max_service_rpm = 4000
''')


# The book's natural frequencies (rad/s; the book prints Hz) as ROSS reproduces them in its
# tests of these examples (petrobras/ross, ross/tests/test_rotor.py).
FRISWELL = {
    1.0e6: ([86.66, 86.66, 274.31, 274.31, 716.78, 716.78],
            [85.39, 87.80, 251.78, 294.71, 600.18, 827.08]),
    0.8e6: ([82.65, 86.66, 254.52, 274.31, 679.49, 716.79],
            [82.33, 86.86, 239.64, 287.25, 583.49, 806.89]),
}


@pytest.mark.parametrize("kyy", sorted(FRISWELL))
def test_friswell_examples_natural_frequencies_at_0_and_4000_rpm(kyy):
    rotor = build_fe_rotor(_friswell(kyy))
    still, running = FRISWELL[kyy]
    np.testing.assert_allclose(damped_modes(rotor, 0.0, 6).frequencies, still, rtol=1e-3)
    modes = damped_modes(rotor, 4000 / RPM, 6)
    np.testing.assert_allclose(modes.frequencies, running, rtol=1e-3)
    if kyy == 1.0e6:            # isotropic: gyroscopics split each pair, backward below
        assert list(modes.forward[:4]) == [False, True, False, True]


def test_solid_disks_of_machine_md_lower_the_disk_modes_by_about_one_percent():
    # machine.md's example gives solid disks (33.66 and 52.60 kg); the book bores them 50 mm
    bored = damped_modes(build_fe_rotor(_friswell(1.0e6)), 0.0, 6).frequencies
    solid = damped_modes(build_fe_rotor(_friswell(1.0e6, bore=0.0)), 0.0, 6).frequencies
    change = solid / bored - 1
    assert np.all(change[:4] < -0.006) and np.all(change[:4] > -0.015)
    assert np.all(change <= 0) and abs(change[4]) < 0.002      # the third pair bends the shaft


def test_lab_machine_form_matches_the_4dof_first_critical():
    lab = load_machine(EXAMPLES / "lab_rig.toml")
    four_dof = get_preset("lab").first_critical_speed
    # the preset's assumptions: a massless shaft, half its mass lumped at each journal
    lumped = dataclasses.replace(
        lab, material=dataclasses.replace(lab.material, density=lab.material.density * 1e-3),
        disks=lab.disks + (Disk("journal_l", 0.0, 0.1, 0.0, 0.0),
                           Disk("journal_r", 0.32, 0.1, 0.0, 0.0)))
    first = critical_speeds(build_fe_rotor(lumped), 1.5 * four_dof, n_modes=4)[0].speed
    assert first == pytest.approx(four_dof, rel=0.02)
    # the shaft's distributed mass (17/35 of it moves with the disk) lowers it by ~4.5 %
    spread = critical_speeds(build_fe_rotor(lab), 1.5 * four_dof, n_modes=4)[0].speed
    assert 0.93 < spread / four_dof < 0.97


def test_static_sag_of_a_pinned_shaft_under_its_own_weight():
    rig = parse_machine('''name = "beam"
[material]
youngs_modulus = 2.1e11
density = 7800
[[shaft]]
length = 2.0
outer_diameter = 0.03
[[bearing]]
name = "a"
position = 0.0
kxx = 1e13
[[bearing]]
name = "b"
position = 2.0
kxx = 1e13
[[probe]]
name = "mid"
position = 1.0
[operation]
speed_rpm = 1000
max_service_rpm = 1000
''')
    rotor = build_fe_rotor(rig)
    q = static_deflection(rotor)
    area, inertia = section_properties(0.03)
    exact = 5 * RHO * area * 9.81 * 2.0**4 / (384 * 2.1e11 * inertia)
    assert -q[4 * rotor.probe_nodes[0] + 1] == pytest.approx(exact, rel=2e-3)


def test_unbalance_response_peaks_at_the_critical_speed():
    rig = _friswell(0.8e6)
    rig = dataclasses.replace(rig, shaft_damping=(0.0, 2e-5))
    rotor = build_fe_rotor(rig)
    crits = critical_speeds(rotor, 1200 / RPM, n_modes=2)
    assert len(crits) == 2                    # horizontal and vertical mode of the first pair
    speeds = np.linspace(0.8 * crits[0].speed, 1.2 * crits[1].speed, 241)
    node = rotor.disk_nodes[0]
    amp_x = [abs(unbalance_response(rotor, w, np.array([1e-3, 0.0]))[4 * node])
             for w in speeds]
    amp_y = [abs(unbalance_response(rotor, w, np.array([1e-3, 0.0]))[4 * node + 1])
             for w in speeds]
    assert speeds[int(np.argmax(amp_y))] == pytest.approx(crits[0].speed, rel=0.01)
    assert speeds[int(np.argmax(amp_x))] == pytest.approx(crits[1].speed, rel=0.01)
    # far below the critical the response is the static deflection under m e w^2
    w = 0.02 * crits[0].speed
    z = unbalance_response(rotor, w, np.array([1e-3, 0.0]))
    f = np.zeros(rotor.n_dof)
    f[4 * node] = 1e-3 * w**2
    quasi = np.linalg.solve(rotor.stiffness, f)
    assert abs(z[4 * node]) == pytest.approx(quasi[4 * node], rel=1e-3)


def _oil_rig(viscosity=0.02):
    return parse_machine(f'''name = "oil rig"
[material]
youngs_modulus = 2.1e11
density = 7850
[[shaft]]
length = 0.5
outer_diameter = 0.05
[[disk]]
name = "d"
position = 0.25
mass = 30.0
polar_inertia = 0.15
diametral_inertia = 0.08
[[bearing]]
name = "a"
position = 0.0
type = "oil_film"
radius = 0.025
length = 0.012
clearance = 0.11e-3
viscosity = {viscosity}
[[bearing]]
name = "b"
position = 0.5
type = "oil_film"
radius = 0.025
length = 0.012
clearance = 0.11e-3
viscosity = {viscosity}
[[probe]]
name = "d"
position = 0.25
[operation]
speed_rpm = [3000, 9000]
max_service_rpm = 9000
''')


def test_oil_film_journal_floats_at_the_ocvirk_eccentricity():
    rig = _oil_rig()
    rotor = build_fe_rotor(rig)
    w = 5000 / RPM
    q = static_deflection(rotor, w)
    load = 0.5 * rig.mass * 9.81                       # symmetric rotor: half on each bearing
    sigma = float(force_scale(0.02, w, 0.025, 0.012, 0.11e-3))
    eps, x, y = static_equilibrium(load / sigma)
    node = rotor.bearing_nodes[0]
    assert q[4 * node] / 0.11e-3 == pytest.approx(float(x), abs=1e-6)
    assert q[4 * node + 1] / 0.11e-3 == pytest.approx(float(y), abs=1e-6)


def test_oil_whip_threshold_is_found_on_a_flexible_rotor():
    rotor = build_fe_rotor(_oil_rig())
    unstable = first_instability(rotor, np.linspace(1000, 30000, 30) / RPM, n_modes=4)
    assert unstable is not None
    # whirl at about half the speed once the film goes unstable (physics.md 2 and 9)
    assert 0.3 < unstable.frequency / unstable.speed < 0.55


def test_an_oil_film_machine_is_analysed_above_its_slow_roll():
    """At slow roll the film cannot carry the rotor (no static equilibrium); the Campbell
    diagram leaves those speeds empty instead of stopping, so the critical speeds of a machine
    on journal bearings are found (they used to raise at the grid's 18 rpm)."""
    from rotorfault.simulate.fe_linear import RPM, campbell
    from rotorfault.simulate.machine_analysis import analyse_machine

    rig = _oil_rig()
    rotor = build_fe_rotor(rig)
    freqs = campbell(rotor, np.array([20.0, 2000.0]) / RPM, 4)
    assert np.isnan(freqs[0]).all() and np.isfinite(freqs[1, :2]).all()
    summary = analyse_machine(rig)
    crit = summary["critical_speeds_rpm"]
    assert crit and crit == sorted(crit) and 1000.0 < crit[0] < rig.operation.max_service_rpm


def test_the_machine_campbell_diagram_leaves_the_journal_near_its_wall_empty():
    """Below the speed where the films carry the rotor at a static eccentricity of 0.88, the
    linearised film's modes mean nothing: the diagram leaves those speeds empty (it used to
    draw scattered film modes and 2X crossings there); above, it is the plain Campbell."""
    from rotorfault.simulate.campbell import machine_campbell
    from rotorfault.simulate.fe_linear import RPM, campbell, static_eccentricity

    rig = _oil_rig()
    rotor = build_fe_rotor(rig)
    d = machine_campbell(rig, np.linspace(200.0, 9000.0, 45) / RPM, migration=False)
    ecc = np.array([static_eccentricity(rotor, w) for w in d.speeds])
    drawn = np.isfinite(d.frequencies).any(axis=1)
    assert (~drawn).any() and drawn.any()
    np.testing.assert_array_equal(drawn, ecc <= 0.88)
    np.testing.assert_array_equal(d.frequencies[drawn],
                                  np.sort(campbell(rotor, d.speeds[drawn], 8), axis=1))
    first = d.speeds[drawn][0]
    assert np.all(d.critical_speeds >= first) and np.all(np.asarray(d.critical_speeds_2x) > first)
    assert 2700 < d.critical_speeds[0] * RPM < 2850                  # 2,772 rpm
    assert static_eccentricity(build_fe_rotor(_oil_rig()), 0.0) == np.inf
