"""Fault signatures of simulated records (physics.md 3.5, 7, 11.4, 11.5).

One module-scoped batch simulates every record used here (lab records keep the preset's 2.5 s
transient; the kept window is short). Order amplitudes are the joint least-squares fit of
physics.md 11.4 at 0.5, 1, 1.5, 2, 3, 4, 5X, means removed. Each fault is judged against a
healthy record with the same parameters and speed, as section 7 asks.
"""

import math

import numpy as np
import pytest

from rotorfault.features import order_amplitudes
from rotorfault.simulate import CHANNELS, get_preset, make_record, simulate_records
from rotorfault.simulate import model as m
from rotorfault.simulate.build import parameter_row
from rotorfault.simulate.linear import natural_frequencies, unbalance_response

ORDERS = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0)
WC = get_preset("lab").first_critical_speed
DURATION_S = 0.5
E_SMALL = 2e-6  # "healthy" unbalance of 11.4
# speed sweeps (omega / omega_c) for the fluid-shifted resonance, 1 % steps
DRY_SWEEP = np.round(np.arange(0.96, 1.045, 0.01), 2)
WET_SWEEP = np.round(np.arange(0.84, 0.925, 0.01), 2)
CRACK_SPEEDS = (0.30, 1 / 3, 0.36, 0.45, 0.50, 0.55)


def _lab(ratio, **kw):
    return make_record("lab", omega=ratio * WC, **kw)


def _records():
    r = {}
    for s in CRACK_SPEEDS:
        r[f"healthy_{s:.3f}"] = _lab(s, unbalance_e=E_SMALL)
        r[f"crack_{s:.3f}"] = _lab(s, unbalance_e=E_SMALL, crack=True)
    r["crack_switching_0.500"] = _lab(0.5, unbalance_e=E_SMALL, crack=True,
                                      crack_model="switching")
    for s in (0.18, 0.20, 0.22):  # 5X resonance of the switching crack at omega_c / 5
        r[f"crack_switching_{s:.3f}"] = _lab(s, unbalance_e=E_SMALL, crack=True,
                                             crack_model="switching")
    r["crack_0.200"] = _lab(0.20, unbalance_e=E_SMALL, crack=True)
    r["free_0.8"] = _lab(0.8)
    r["rub_0.8"] = _lab(0.8, rub=True)
    # 11.4 rub row: stator centred on the disk's static position, delta = 0.7 x 52.9 um,
    # ramp width w = 0.01 delta (11.2)
    r["rub_static_0.8"] = _lab(0.8, rub=True, rub_ys=-67.9e-6, rub_clearance=37.0e-6,
                               rub_width_ratio=0.01)
    for s in (1.1, 1.2, 1.6):
        r[f"bolted_{s}"] = _lab(s)
        r[f"loose_{s}"] = _lab(s, looseness=True)
    r["dry_1.0"] = _lab(1.0)
    r["water0_1.0"] = _lab(1.0, fluid="water", fluid_swirl=0.0)
    r["oil0_1.0"] = _lab(1.0, fluid="oil", fluid_swirl=0.0)
    r["water45_1.0"] = _lab(1.0, fluid="water", fluid_swirl=0.45)
    r["oil45_1.0"] = _lab(1.0, fluid="oil", fluid_swirl=0.45)
    for s in DRY_SWEEP:
        r[f"sweep_dry_{s:.2f}"] = _lab(s, unbalance_e=E_SMALL)
    for s in WET_SWEEP:
        r[f"sweep_wet_{s:.2f}"] = _lab(s, unbalance_e=E_SMALL, fluid="water", fluid_swirl=0.0)
    # seed001 (Table 1, oil-film bearings)
    for e in (5e-6, 10e-6, 50e-6):
        r[f"s_e{e * 1e6:.0f}_700"] = make_record("seed001", omega=700.0, unbalance_e=e)
    for w in (600.0, 1050.0):
        r[f"s_e50_{w:.0f}"] = make_record("seed001", omega=w, unbalance_e=50e-6)
    r["s_loose_e50_1000"] = make_record("seed001", omega=1000.0, unbalance_e=50e-6,
                                        looseness=True)
    r["s_bolted_e50_1000"] = make_record("seed001", omega=1000.0, unbalance_e=50e-6)
    return r


class Runs:
    """Simulated batch with named access to records, facts, signals and order amplitudes."""

    def __init__(self, records):
        self.names = list(records)
        self.records = records
        self.result = simulate_records(list(records.values()), duration_s=DURATION_S)
        self.fs = self.result.fs
        amps, phases = [], []
        for rec, sig in zip(records.values(), self.result.signals):
            if np.all(np.isfinite(sig)):
                a, ph = order_amplitudes(sig, self.fs, rec["omega"] / (2 * np.pi), ORDERS)
            else:
                a = ph = np.full((len(CHANNELS), len(ORDERS)), np.nan)
            amps.append(a)
            phases.append(ph)
        self._amp = np.array(amps)
        self._phase = np.array(phases)

    def _i(self, name):
        return self.names.index(name)

    def facts(self, name):
        return self.result.facts[self._i(name)]

    def signal(self, name, channel):
        return self.result.signals[self._i(name), CHANNELS.index(channel)]

    def amp(self, name, channel, order):
        """Zero-to-peak amplitude (um) of the ``order`` line of ``channel``."""
        return 1e6 * self._amp[self._i(name), CHANNELS.index(channel), ORDERS.index(order)]

    def phasor(self, name, channel):
        """Complex 1X amplitude (m) with the phase referred to t = 0 (shaft angle omega t)."""
        i, c, k = self._i(name), CHANNELS.index(channel), ORDERS.index(1.0)
        shift = self.records[name]["omega"] * self.result.facts[i]["t0_s"]
        return self._amp[i, c, k] * np.exp(1j * (self._phase[i, c, k] - shift))


@pytest.fixture(scope="module")
def runs():
    return Runs(_records())


def test_every_record_of_the_batch_is_ok(runs):
    bad = {n: runs.facts(n)["status"] for n in runs.names if runs.facts(n)["status"] != "ok"}
    assert not bad


# --------------------------------------------------------------------------------------------
# physics.md 11.4 verification table (lab preset)
# (name, x2 lines {order: um}, y2 lines {order: um})
TABLE_11_4 = [
    ("healthy_0.450", {1.0: 0.506}, {1.0: 0.445}),
    ("healthy_0.500", {1.0: 0.664}, {1.0: 0.579}),
    ("healthy_0.550", {1.0: 0.864}, {1.0: 0.746}),
    ("crack_0.450", {1.0: 0.916, 2.0: 3.19, 3.0: 0.366}, {1.0: 1.74, 2.0: 2.24, 3.0: 0.466}),
    ("crack_0.500", {1.0: 1.07, 2.0: 12.9, 3.0: 0.237}, {1.0: 1.97, 2.0: 6.02, 3.0: 0.328}),
    ("crack_0.550", {1.0: 1.30, 2.0: 2.63, 3.0: 0.157}, {1.0: 2.09, 2.0: 5.59, 3.0: 0.179}),
    ("crack_switching_0.500", {1.0: 1.31, 2.0: 13.2, 3.0: 0.257},
     {1.0: 2.16, 2.0: 6.03, 3.0: 0.194}),
    ("free_0.8", {1.0: 52.9}, {1.0: 40.5}),
    ("rub_static_0.8", {1.0: 34.6, 2.0: 4.15}, {1.0: 34.6, 2.0: 1.77, 3.0: 0.679}),
    ("bolted_1.2", {1.0: 97.1}, {1.0: 130.0}),
    ("loose_1.1", {1.0: 168.0}, {1.0: 239.0, 2.0: 2.38, 3.0: 0.699}),
    ("loose_1.2", {1.0: 97.1}, {1.0: 128.0}),
    ("loose_1.6", {1.0: 49.0}, {1.0: 53.0}),
    ("dry_1.0", {1.0: 667.0}, {1.0: 249.0}),
    ("water0_1.0", {1.0: 102.0}, {1.0: 163.0}),
    ("oil0_1.0", {1.0: 115.0}, {1.0: 197.0}),
    ("water45_1.0", {1.0: 517.0}, {1.0: 634.0}),
    ("oil45_1.0", {1.0: 520.0}, {1.0: 657.0}),
]


@pytest.mark.parametrize("name, x_lines, y_lines", TABLE_11_4, ids=[r[0] for r in TABLE_11_4])
def test_lab_order_amplitudes_match_table_11_4(runs, name, x_lines, y_lines):
    for channel, lines in (("disk_x", x_lines), ("disk_y", y_lines)):
        for order, expected in lines.items():
            got = runs.amp(name, channel, order)
            assert got == pytest.approx(expected, rel=0.03), (channel, order, got, expected)


# records of the linear model (no fault nonlinearity): no line but 1X (11.4 "0" entries)
LINEAR_RECORDS = ["healthy_0.450", "healthy_0.500", "healthy_0.550", "free_0.8", "bolted_1.1",
                  "bolted_1.2", "bolted_1.6", "dry_1.0", "water0_1.0", "oil0_1.0",
                  "water45_1.0", "oil45_1.0"]


@pytest.mark.parametrize("name", LINEAR_RECORDS)
def test_linear_records_have_no_harmonics_or_subharmonics(runs, name):
    for channel in ("disk_x", "disk_y"):
        one = runs.amp(name, channel, 1.0)
        others = [runs.amp(name, channel, o) for o in ORDERS if o != 1.0]
        assert max(others) < 5e-4 * one
    f = runs.facts(name)
    assert f["motion"] == "P1"
    assert f["contact_fraction"] == 0.0 and f["liftoff_fraction"] == 0.0


@pytest.mark.parametrize("name", ["healthy_0.500", "water45_1.0", "bolted_1.2"])
def test_linear_record_1x_phasor_matches_unbalance_response(runs, name):
    """Amplitude and phase of the simulated 1X equal the linearised model's response
    ``position = static + Re(Z exp(i omega t))`` (shaft angle omega t at the first sample t0)."""
    z = unbalance_response(parameter_row(runs.records[name]))
    for channel, dof in (("disk_x", 2), ("disk_y", 3), ("journal_x", 0), ("journal_y", 1)):
        assert abs(runs.phasor(name, channel) - z[dof]) < 2e-3 * abs(z[dof]), channel


# --------------------------------------------------------------------------------------------
# unbalance only (section 7 row 1, 11.4)
def test_unbalance_only_is_period_one_with_1x_dominant(runs):
    name = "healthy_0.500"
    assert runs.facts(name)["motion"] == "P1"
    assert runs.facts(name)["poincare_dispersion"] < 1e-3
    for channel in ("disk_x", "disk_y"):
        one = runs.amp(name, channel, 1.0)
        for order in (0.5, 2.0, 3.0):
            assert runs.amp(name, channel, order) < 1e-3 * one


def test_unbalance_orbit_is_offset_by_the_static_sag(runs):
    """Signals are in the bearing-centre-line frame: the disk orbit is centred 67.9 um below
    the bearing centre (11.1) and the journal 2.94 um below."""
    np.testing.assert_allclose(runs.signal("healthy_0.500", "disk_y").mean() * 1e6, -67.9,
                               atol=0.05)
    np.testing.assert_allclose(runs.signal("healthy_0.500", "journal_y").mean() * 1e6, -2.94,
                               atol=0.01)
    assert abs(runs.signal("healthy_0.500", "disk_x").mean()) < 0.05e-6


# --------------------------------------------------------------------------------------------
# breathing crack (3.5, section 7 row 5)
def test_crack_raises_2x_above_healthy(runs):
    for channel in ("disk_x", "disk_y"):
        healthy = runs.amp("healthy_0.500", channel, 2.0)
        cracked = runs.amp("crack_0.500", channel, 2.0)
        assert healthy < 1e-3 * runs.amp("healthy_0.500", channel, 1.0)
        assert cracked > 2.0 * runs.amp("crack_0.500", channel, 1.0)
        assert cracked > 1000 * healthy


def test_crack_2x_peaks_near_half_critical(runs):
    """2X at omega_c/2 is at least 3 times 2X at 0.45 and 0.55 omega_c (horizontal mode, x2)."""
    peak = runs.amp("crack_0.500", "disk_x", 2.0)
    assert peak >= 3.0 * runs.amp("crack_0.450", "disk_x", 2.0)
    assert peak >= 3.0 * runs.amp("crack_0.550", "disk_x", 2.0)
    # 2X/1X at the peak: 12.1 in the 11.4 table
    assert peak / runs.amp("crack_0.500", "disk_x", 1.0) == pytest.approx(12.1, rel=0.03)


def test_crack_3x_peaks_near_third_critical(runs):
    peak = runs.amp("crack_0.333", "disk_x", 3.0)
    assert peak >= 3.0 * runs.amp("crack_0.300", "disk_x", 3.0)
    assert peak >= 3.0 * runs.amp("crack_0.360", "disk_x", 3.0)
    assert runs.amp("healthy_0.333", "disk_x", 3.0) < 1e-3 * peak


def test_switching_crack_adds_5x_resonant_at_fifth_critical(runs):
    """The switching function has all odd harmonics of phi: 5X resonates at omega_c/5; the
    cosine crack makes (almost) no 5X there."""
    peak = runs.amp("crack_switching_0.200", "disk_x", 5.0)
    assert peak >= 3.0 * runs.amp("crack_switching_0.180", "disk_x", 5.0)
    assert peak >= 3.0 * runs.amp("crack_switching_0.220", "disk_x", 5.0)
    assert peak >= 100 * runs.amp("crack_0.200", "disk_x", 5.0)


# --------------------------------------------------------------------------------------------
# rub (4.3, section 7 row 6, 11.5 item 2: stator concentric with the bearings, delta 95 um)
def test_rub_is_partial_contact(runs):
    contact = runs.facts("rub_0.8")["contact_fraction"]
    assert 0.0 < contact < 1.0
    assert 0.05 < contact < 0.3  # one-sided touch at the bottom of the orbit
    assert runs.facts("free_0.8")["contact_fraction"] == 0.0


def test_rub_with_stator_at_static_position_matches_table_11_4(runs):
    """Contact fraction 0.24 and peak penetration 2.1 um (no dry whip), period 1."""
    f = runs.facts("rub_static_0.8")
    assert f["contact_fraction"] == pytest.approx(0.24, abs=0.02)
    assert f["max_penetration_m"] == pytest.approx(2.1e-6, rel=0.1)
    assert f["motion"] == "P1"


def test_rub_raises_2x_3x_content_above_no_stator_record(runs):
    def ratio(name, channel):
        return ((runs.amp(name, channel, 2.0) + runs.amp(name, channel, 3.0))
                / runs.amp(name, channel, 1.0))

    free, rubbed = ratio("free_0.8", "disk_y"), ratio("rub_0.8", "disk_y")
    assert free < 1e-3
    # 11.5: (2X+3X)/1X = 0.09-0.45, mostly 2X in y2, for delta 90-100 um at 0.8 omega_c
    assert 0.09 < rubbed < 0.45
    assert runs.amp("rub_0.8", "disk_y", 2.0) > runs.amp("rub_0.8", "disk_y", 3.0)
    assert ratio("rub_0.8", "disk_x") > 10 * ratio("free_0.8", "disk_x")


def test_rub_clips_the_orbit_at_the_clearance(runs):
    delta = runs.records["rub_0.8"]["rub_clearance"]
    f = runs.facts("rub_0.8")
    radius = np.hypot(runs.signal("rub_0.8", "disk_x"), runs.signal("rub_0.8", "disk_y"))
    free = np.hypot(runs.signal("free_0.8", "disk_x"), runs.signal("free_0.8", "disk_y"))
    assert free.max() > delta + 10e-6          # the free orbit would pass through the stator
    assert 0.0 < f["max_penetration_m"] < 0.1 * delta
    assert radius.max() <= delta + f["max_penetration_m"] + 0.5e-6
    # contact only on the bottom (sag side): the clipped side is -Y
    assert runs.signal("rub_0.8", "disk_y").min() > runs.signal("free_0.8", "disk_y").min()
    np.testing.assert_allclose(runs.signal("rub_0.8", "disk_y").max(),
                               runs.signal("free_0.8", "disk_y").max(), atol=10e-6)


# --------------------------------------------------------------------------------------------
# looseness (5.1, section 7 row 8, 11.5 item 3: visible at the journal, not at the disk)
def test_loose_housing_lifts_off_near_critical(runs):
    lift = runs.facts("loose_1.1")["liftoff_fraction"]
    assert 0.2 < lift < 0.6  # 0.36 in 11.4; smoothing-sensitive
    assert runs.facts("loose_1.2")["liftoff_fraction"] > 0.0
    assert runs.facts("bolted_1.1")["liftoff_fraction"] == 0.0


def test_looseness_raises_journal_2x_above_bolted_record(runs):
    def ratio(name):
        return runs.amp(name, "journal_y", 2.0) / runs.amp(name, "journal_y", 1.0)

    assert ratio("bolted_1.1") < 1e-3
    assert ratio("loose_1.1") > 0.3  # 0.43 in 11.5
    # the housing channel carries the same harmonics
    assert (runs.amp("loose_1.1", "housing_y", 2.0)
            > 0.1 * runs.amp("loose_1.1", "housing_y", 1.0))
    assert np.all(runs.signal("bolted_1.1", "housing_y") == 0.0)


def test_looseness_harmonics_stay_small_at_the_disk(runs):
    """11.5 item 3: the shaft filters the housing harmonics; disk (2X+3X)/1X <= 0.013 and
    0.5X/1X <= 1e-3 for e = 30 um."""
    for channel in ("disk_x", "disk_y"):
        one = runs.amp("loose_1.1", channel, 1.0)
        assert (runs.amp("loose_1.1", channel, 2.0) + runs.amp("loose_1.1", channel, 3.0)
                < 0.02 * one)
        assert runs.amp("loose_1.1", channel, 0.5) < 1e-3 * one


def test_looseness_without_liftoff_equals_bolted(runs):
    """At 1.6 omega_c the housing stays down; loose and bolted records agree (11.4: to 0.1 %)."""
    assert runs.facts("loose_1.6")["liftoff_fraction"] == 0.0
    for channel in ("disk_x", "disk_y"):
        assert runs.amp("loose_1.6", channel, 1.0) == pytest.approx(
            runs.amp("bolted_1.6", channel, 1.0), rel=2e-3)
        assert runs.amp("loose_1.6", channel, 2.0) < 1e-3 * runs.amp("loose_1.6", channel, 1.0)


# --------------------------------------------------------------------------------------------
# fluid immersion (6.3, 6.5, section 7 last row, 11.3)
def test_water_lowers_natural_frequencies_by_mass_ratio():
    """Undamped natural frequencies, lambda = 0: wet/dry = sqrt(m2 / (m2 + M_a)) = 0.880."""
    dry = parameter_row(make_record("lab", omega=WC))
    wet = parameter_row(make_record("lab", omega=WC, fluid="water", fluid_swirl=0.0))
    expected = math.sqrt(dry[m.M2] / (dry[m.M2] + wet[m.FL_MA]))
    np.testing.assert_allclose(expected, 0.880, atol=5e-4)
    ratio = natural_frequencies(wet, undamped=True)[:2] / natural_frequencies(dry,
                                                                              undamped=True)[:2]
    # 11.3: the 4-DOF eigenvalues give the same ratio to four digits (journals hardly move)
    np.testing.assert_allclose(ratio, expected, rtol=1e-3)


def _peak(names, ratios, runs):
    """Speed ratio and amplitude of the 1X (disk_x) resonance by a parabola through the top
    three points of the sweep."""
    a = np.array([runs.amp(n, "disk_x", 1.0) for n in names])
    i = int(np.argmax(a))
    assert 0 < i < len(a) - 1, "resonance peak not inside the sweep"
    y0, y1, y2 = a[i - 1: i + 2]
    h = ratios[1] - ratios[0]
    return ratios[i] + 0.5 * h * (y0 - y2) / (y0 - 2 * y1 + y2), y1


def test_water_shifts_the_horizontal_resonance_down(runs):
    dry, dry_amp = _peak([f"sweep_dry_{s:.2f}" for s in DRY_SWEEP], DRY_SWEEP, runs)
    wet, wet_amp = _peak([f"sweep_wet_{s:.2f}" for s in WET_SWEEP], WET_SWEEP, runs)
    ma = parameter_row(runs.records["sweep_wet_0.88"])[m.FL_MA]
    assert dry == pytest.approx(1.0, abs=0.005)
    assert wet / dry == pytest.approx(math.sqrt(1.0 / (1.0 + ma)), rel=0.02)
    assert wet / dry == pytest.approx(0.88, rel=0.02)
    assert wet_amp < dry_amp


def test_water_changes_1x_at_dry_critical(runs):
    """11.4: 1X at the dry critical drops by 85 % (x2) and 34 % (y2) in water without swirl;
    swirl 0.45 moves the synchronous resonance only a little."""
    x = runs.amp("water0_1.0", "disk_x", 1.0) / runs.amp("dry_1.0", "disk_x", 1.0)
    y = runs.amp("water0_1.0", "disk_y", 1.0) / runs.amp("dry_1.0", "disk_y", 1.0)
    assert x == pytest.approx(0.15, abs=0.02)
    assert y == pytest.approx(0.66, abs=0.02)
    assert runs.amp("water45_1.0", "disk_x", 1.0) > 3 * runs.amp("water0_1.0", "disk_x", 1.0)


# --------------------------------------------------------------------------------------------
# seed001 (Table 1, oil film): section 7 rows 1-2
@pytest.mark.parametrize("name", ["s_e5_700", "s_e10_700"])
def test_seed001_small_unbalance_is_period_one(runs, name):
    f = runs.facts(name)
    assert f["motion"] == "P1"
    for channel in ("disk_x", "disk_y"):
        one = runs.amp(name, channel, 1.0)
        assert runs.amp(name, channel, 0.5) < 0.02 * one
        # the film alone makes a small 2X: 2X/1X up to 0.08 for e = 10 um
        assert runs.amp(name, channel, 2.0) < 0.08 * one


def test_seed001_large_unbalance_period_doubles_at_700_rad_s(runs):
    f = runs.facts("s_e50_700")
    assert f["motion"] in ("P2", "P4")  # "double loop (P2/P4)"
    assert runs.amp("s_e50_700", "disk_y", 0.5) > 0.5 * runs.amp("s_e50_700", "disk_y", 1.0)
    assert runs.amp("s_e50_700", "disk_y", 0.5) > 100 * runs.amp("s_e10_700", "disk_y", 0.5)


@pytest.mark.parametrize("name, half, one", [("s_e50_600", 57.0, 74.0),
                                             ("s_e50_700", 85.0, 66.0),
                                             ("s_e50_1050", 36.0, 52.0)])
def test_seed001_large_unbalance_subharmonic_amplitudes_section_7(runs, name, half, one):
    """0.5X = 57, 85, 36 um against 1X = 74, 66, 52 um at 600, 700, 1050 rad/s (vertical)."""
    assert runs.amp(name, "disk_y", 0.5) == pytest.approx(half, rel=0.05)
    assert runs.amp(name, "disk_y", 1.0) == pytest.approx(one, rel=0.05)


def test_seed001_loose_housing_lifts_off(runs):
    assert runs.facts("s_loose_e50_1000")["liftoff_fraction"] > 0.0
    assert runs.facts("s_bolted_e50_1000")["liftoff_fraction"] == 0.0
