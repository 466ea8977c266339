"""Fault signatures in the feature table (physics.md 3.5, 4.3, 5.3, 7, 11.4, 11.5).

Each fault record is compared with the healthy record at the same parameters and speed, as
section 7 asks; the feature named there must move the expected way. One module-scoped batch
simulates every record (lab records keep the preset's 2.5 s transient; 1 s is kept, enough
revolutions for the 0.25X and 1/3X columns). Features are taken with the true speed
(``omega / 2 pi``) on the disk probes, and on the journal probes where physics.md 11.5 says
the fault shows (looseness). The numbers in the comments are the measured values.
"""

import numpy as np
import pytest

from rotorfault.features import extract_features, order_spectrum
from rotorfault.simulate import CHANNELS, get_preset, make_record, simulate_records
from rotorfault.simulate.noise import add_measurement_noise

WC = get_preset("lab").first_critical_speed          # 361.57 rad/s, horizontal mode
FS = 10_000.0
DURATION_S = 1.0
# speed sweeps (omega / omega_c) through the horizontal resonance, dry and in water (lambda = 0)
DRY_SWEEP = (0.96, 0.98, 1.00, 1.02, 1.04)
WET_SWEEP = (0.84, 0.86, 0.88, 0.90, 0.92)
WATER_SHIFT = 0.880                                   # sqrt(m2 / (m2 + Ma)), 11.3
DISK, JOURNAL = ("disk_x", "disk_y"), ("journal_x", "journal_y")


def _lab(ratio, **kw):
    return make_record("lab", omega=ratio * WC, **kw)


def _records():
    r = {}
    # unbalance (healthy e <= 2-5 um) at 0.5 omega_c
    for e in (2, 10, 30):
        r[f"unbalance_e{e}_0.50"] = _lab(0.5, unbalance_e=e * 1e-6)
    # breathing crack a/R = 0.5 (cosine), e = 2 um, around omega_c / 2
    for s in (0.45, 0.50, 0.55):
        r[f"healthy_{s:.2f}"] = _lab(s, unbalance_e=2e-6)
        r[f"crack_{s:.2f}"] = _lab(s, unbalance_e=2e-6, crack=True, crack_depth=0.5)
    # one-sided rub: stator concentric with the bearings, clearance 95 um (11.5 item 2)
    r["free_0.80"] = _lab(0.8, unbalance_e=30e-6)
    r["rub_0.80"] = _lab(0.8, unbalance_e=30e-6, rub=True, rub_clearance=95e-6)
    # pedestal looseness, gap 30 um, near the critical where the housing lifts (11.2, 11.5)
    r["bolted_1.10"] = _lab(1.1, unbalance_e=30e-6)
    r["loose_1.10"] = _lab(1.1, unbalance_e=30e-6, looseness=True, loose_gap=30e-6)
    # fluid immersion (water, no swirl: the full added-mass shift, 11.3)
    for s in DRY_SWEEP:
        r[f"dry_{s:.2f}"] = _lab(s, unbalance_e=30e-6)
    for s in WET_SWEEP:
        r[f"water_{s:.2f}"] = _lab(s, unbalance_e=30e-6, fluid="water", fluid_swirl=0.0)
    r["water_1.00"] = _lab(1.0, unbalance_e=30e-6, fluid="water", fluid_swirl=0.0)
    # seed001 (Table 1, oil film): large unbalance doubles the period at 700 rad/s
    for e in (5, 50):
        r[f"seed001_e{e}_700"] = make_record("seed001", omega=700.0, unbalance_e=e * 1e-6)
    return r


class Batch:
    """The simulated batch, with feature rows of the disk and journal probe pairs by name."""

    def __init__(self, records):
        self.names = list(records)
        self.records = records
        self.result = simulate_records(list(records.values()), fs=FS, duration_s=DURATION_S)
        self.speed = np.array([rec["omega"] / (2 * np.pi) for rec in records.values()])
        sig = self.result.signals
        self.disk = extract_features(sig[:, [CHANNELS.index(c) for c in DISK]], FS,
                                     speed=self.speed)
        self.journal = extract_features(sig[:, [CHANNELS.index(c) for c in JOURNAL]], FS,
                                        speed=self.speed)
        self.disk.index = self.journal.index = self.names

    def facts(self, name):
        return self.result.facts[self.names.index(name)]

    def signals(self, name, channels=DISK):
        return self.result.signals[self.names.index(name), [CHANNELS.index(c) for c in channels]]

    def d(self, name, column):
        """Disk-probe feature of a record."""
        return float(self.disk.loc[name, column])

    def j(self, name, column):
        """Journal-probe feature of a record."""
        return float(self.journal.loc[name, column])


@pytest.fixture(scope="module")
def batch():
    return Batch(_records())


def test_every_signature_record_simulates_ok_and_finite(batch):
    bad = {n: batch.facts(n)["status"] for n in batch.names if batch.facts(n)["status"] != "ok"}
    assert not bad
    assert np.all(np.isfinite(batch.disk.drop(columns=["fullspec_bw_fw_1x",
                                                       "fullspec_bw_fw_2x"]).to_numpy()))


# --------------------------------------------------------------------------------------------
# unbalance (section 7 row 1)
def test_unbalance_1x_amplitude_grows_in_proportion_to_eccentricity(batch):
    """Linear supports: 1X scales with e (e = 2 / 10 / 30 um: x 1X = 0.664 / 3.32 / 9.96 um)."""
    base = {c: batch.d("unbalance_e2_0.50", f"{c}_amp_1x_um") for c in "xy"}
    assert base["x"] == pytest.approx(0.664, rel=0.03)
    previous = 0.0
    for e in (2, 10, 30):
        name = f"unbalance_e{e}_0.50"
        for c in "xy":
            assert batch.d(name, f"{c}_amp_1x_um") == pytest.approx(base[c] * e / 2, rel=0.01)
        major = batch.d(name, "orbit_major_um")
        assert major > 2.5 * previous
        previous = major


@pytest.mark.parametrize("e", [2, 10, 30])
def test_unbalance_orbit_is_forward_and_period_one(batch, e):
    """Forward ellipse (backward/forward 1X = 0.068), once-per-rev samples coincide
    (dispersion 3e-6 of the orbit size, period-2 distance 3e-7)."""
    name = f"unbalance_e{e}_0.50"
    assert batch.d(name, "orbit_precession") == 1.0
    assert batch.d(name, "orbit_area_um2") > 0
    assert batch.d(name, "fullspec_bw_fw_1x") < 0.2
    assert batch.d(name, "orbit_inner_loops") == 0
    assert batch.d(name, "poincare_dispersion") < 1e-4
    assert batch.d(name, "poincare_p2") < 1e-4
    assert batch.facts(name)["motion"] == "P1"


def test_unbalance_has_no_subsynchronous_line_and_no_harmonics(batch):
    """Section 7: sub-1X lines below 2 % of 1X; linear supports make no harmonics (11.4)."""
    for c in "xy":
        for o in ("0p25", "0p33", "0p5"):
            assert batch.d("unbalance_e30_0.50", f"{c}_ratio_{o}x") < 0.02
        for o in ("2", "3"):
            assert batch.d("unbalance_e30_0.50", f"{c}_ratio_{o}x") < 1e-3
        assert batch.d("unbalance_e30_0.50", f"{c}_band_1x") > 0.99


# --------------------------------------------------------------------------------------------
# breathing crack (3.5, 11.4)
def test_crack_2x_ratio_at_half_critical_is_far_above_healthy(batch):
    """x 2X/1X = 12.1 and y 3.06 with the crack, 6e-11 healthy; the 1.9-3.1X band carries
    99 % of the x power (5e-10 healthy)."""
    assert batch.d("crack_0.50", "x_ratio_2x") > 6.0
    assert batch.d("crack_0.50", "y_ratio_2x") > 1.5
    assert batch.d("healthy_0.50", "x_ratio_2x") < 1e-3
    assert batch.d("healthy_0.50", "y_ratio_2x") < 1e-3
    assert batch.d("crack_0.50", "x_band_2x3x") > 0.5
    assert batch.d("healthy_0.50", "x_band_2x3x") < 1e-6


def test_crack_2x_peaks_at_half_critical(batch):
    """Section 7: 2X at omega_c/2 at least 3 times 2X at 0.45 omega_c (x: 12.9 um against
    3.19 and 2.63 um at 0.45 and 0.55 omega_c)."""
    peak = batch.d("crack_0.50", "x_amp_2x_um")
    assert peak == pytest.approx(12.9, rel=0.05)
    for side in ("crack_0.45", "crack_0.55"):
        assert peak > 3.0 * batch.d(side, "x_amp_2x_um")
        assert batch.d(side, "x_ratio_2x") > 1.0
        healthy = side.replace("crack", "healthy")
        assert batch.d(healthy, "x_ratio_2x") < 1e-3


def test_crack_orbit_has_inner_loops_near_half_critical(batch):
    """Disk orbit: 3 self-crossings at 0.45 and 1 at 0.55 omega_c; at exactly omega_c/2 the
    2X (12 x 1X) orbit is two nested loops without a crossing at the disk, the journal shows 2.
    Healthy orbits have none."""
    assert batch.d("crack_0.45", "orbit_inner_loops") >= 1
    assert batch.d("crack_0.55", "orbit_inner_loops") >= 1
    assert batch.j("crack_0.50", "orbit_inner_loops") >= 1
    for s in ("0.45", "0.50", "0.55"):
        assert batch.d(f"healthy_{s}", "orbit_inner_loops") == 0
        assert batch.j(f"healthy_{s}", "orbit_inner_loops") == 0


def test_crack_features_are_the_same_with_the_keyphasor_speed(batch):
    """With the speed from the keyphasor instead of the true one, the crack signature stays
    (speed within 1e-5, x 2X/1X within 0.1 %)."""
    i = batch.names.index("crack_0.50")
    row = extract_features(batch.signals("crack_0.50"), FS,
                           keyphasor=batch.result.keyphasor(i)).iloc[0]
    assert row["speed_hz"] == pytest.approx(batch.speed[i], rel=1e-5)
    assert row["x_ratio_2x"] == pytest.approx(batch.d("crack_0.50", "x_ratio_2x"), rel=1e-3)


# --------------------------------------------------------------------------------------------
# partial rub (4.3, 11.5 item 2)
def test_rub_contact_is_partial_and_raises_2x_and_harmonic_band(batch):
    """Contact fraction 0.12; y 2X/1X = 0.144 and 1.9-3.1X band share 0.023 against 3.5e-16
    and 1.4e-12 without the stator; harmonics decay more slowly (exponent 3.5 against 6.9)."""
    contact = batch.facts("rub_0.80")["contact_fraction"]
    assert 0.05 < contact < 0.5
    assert batch.facts("free_0.80")["contact_fraction"] == 0.0
    assert batch.d("rub_0.80", "y_ratio_2x") > 0.08
    assert batch.d("free_0.80", "y_ratio_2x") < 1e-3
    ratio_23 = batch.d("rub_0.80", "y_ratio_2x") + batch.d("rub_0.80", "y_ratio_3x")
    assert ratio_23 == pytest.approx(0.15, abs=0.05)
    assert batch.d("rub_0.80", "y_band_2x3x") > 0.01
    assert batch.d("free_0.80", "y_band_2x3x") < 1e-6
    assert batch.d("rub_0.80", "y_harmonic_decay") < batch.d("free_0.80", "y_harmonic_decay") - 2


def test_rub_flattens_the_orbit_vertically(batch):
    """The stator below the disk squashes the orbit: 1X ellipticity 0.51 against 0.76 without
    the stator, peak-to-peak y/x 0.57 against 0.77; the motion is no longer period-1
    (once-per-rev dispersion 0.03 against 9e-6)."""
    assert batch.d("rub_0.80", "orbit_ellipticity") < batch.d("free_0.80",
                                                              "orbit_ellipticity") - 0.15
    assert batch.d("rub_0.80", "orbit_vh_ratio") < batch.d("free_0.80", "orbit_vh_ratio") - 0.1
    assert batch.d("rub_0.80", "poincare_dispersion") > 100 * batch.d("free_0.80",
                                                                      "poincare_dispersion")


# --------------------------------------------------------------------------------------------
# looseness (5.3, 11.5 item 3): visible at the journal, not at the disk
def test_looseness_lifts_the_housing_and_shows_2x_at_the_journal(batch):
    """Lift-off 0.42; journal y 2X/1X = 0.42 against 1e-16 bolted, while the disk y shows only
    0.01 (the shaft filters the housing's harmonics)."""
    assert batch.facts("loose_1.10")["liftoff_fraction"] > 0.2
    assert batch.facts("bolted_1.10")["liftoff_fraction"] == 0.0
    assert batch.j("loose_1.10", "y_ratio_2x") > 0.25
    assert batch.j("bolted_1.10", "y_ratio_2x") < 1e-3
    assert batch.d("loose_1.10", "y_ratio_2x") < 0.03
    assert batch.j("loose_1.10", "y_band_2x3x") > 100 * batch.j("bolted_1.10", "y_band_2x3x")


def test_looseness_makes_the_journal_orbit_vertical_truncated_and_asymmetric(batch):
    """Journal orbit: up/down asymmetry 2.07 against 1.00 bolted, peak-to-peak y/x 1.19
    against 0.54, flattening 0.35 against 0.003."""
    assert batch.j("loose_1.10", "orbit_updown_asym") > 1.5
    assert batch.j("bolted_1.10", "orbit_updown_asym") == pytest.approx(1.0, abs=0.05)
    assert batch.j("loose_1.10", "orbit_vh_ratio") > 1.5 * batch.j("bolted_1.10",
                                                                   "orbit_vh_ratio")
    assert batch.j("loose_1.10", "orbit_flattening") > 0.2
    assert batch.j("bolted_1.10", "orbit_flattening") < 0.05


# --------------------------------------------------------------------------------------------
# fluid immersion (6.5, 11.3, 11.4)
def test_immersion_lowers_1x_at_the_dry_critical(batch):
    """At the dry critical: x 1X 669 um dry against 102 um in water, y 249 against 163 um
    (11.4: 667 / 102 and 249 / 163); the orbit is smaller and rounder (ellipticity 0.12 dry,
    0.62 wet)."""
    dry, wet = "dry_1.00", "water_1.00"
    assert batch.d(dry, "x_amp_1x_um") == pytest.approx(667.0, rel=0.03)
    assert batch.d(wet, "x_amp_1x_um") == pytest.approx(102.0, rel=0.03)
    assert batch.d(wet, "x_amp_1x_um") < 0.3 * batch.d(dry, "x_amp_1x_um")
    assert batch.d(wet, "y_amp_1x_um") < 0.8 * batch.d(dry, "y_amp_1x_um")
    assert batch.d(wet, "orbit_major_um") < 0.5 * batch.d(dry, "orbit_major_um")
    assert batch.d(wet, "orbit_ellipticity") > batch.d(dry, "orbit_ellipticity") + 0.2


def _resonance(batch, prefix, sweep):
    """Speed ratio of the x 1X peak over a sweep: parabola through log amplitudes at the
    largest point and its neighbours."""
    amp = np.array([batch.d(f"{prefix}_{s:.2f}", "x_amp_1x_um") for s in sweep])
    k = int(np.argmax(amp))
    assert 0 < k < len(sweep) - 1, f"{prefix} peak at the end of the sweep: {amp}"
    a0, a1, a2 = np.log(amp[k - 1: k + 2])
    step = sweep[1] - sweep[0]
    return sweep[k] + 0.5 * step * (a0 - a2) / (a0 - 2 * a1 + a2)


def test_immersion_shifts_the_resonance_down_by_the_added_mass(batch):
    """The x 1X peak moves from 1.00 to 0.88 omega_c in water (11.3: 0.880 with no swirl)."""
    dry = _resonance(batch, "dry", DRY_SWEEP)
    wet = _resonance(batch, "water", WET_SWEEP)
    assert dry == pytest.approx(1.0, abs=0.01)
    assert wet / dry == pytest.approx(WATER_SHIFT, abs=0.015)


# --------------------------------------------------------------------------------------------
# seed001: period doubling at large unbalance (section 7 row 2)
def test_seed001_large_unbalance_shows_locked_half_order(batch):
    """e = 50 um at 700 rad/s: y 0.5X/1X = 1.30 and period-2 distance 0.31 of the orbit size,
    against 2e-13 and 3e-6 for e = 5 um; the sub-synchronous peak sits at exactly 0.500X."""
    big, small = "seed001_e50_700", "seed001_e5_700"
    assert batch.d(big, "y_ratio_0p5x") > 0.5
    assert batch.d(big, "x_ratio_0p5x") > 0.5
    assert batch.d(small, "y_ratio_0p5x") < 0.01
    assert batch.d(big, "poincare_p2") > 0.1
    assert batch.d(small, "poincare_p2") < 1e-3
    orders, amp = order_spectrum(batch.signals(big)[1], FS, batch.speed[batch.names.index(big)])
    sub = (orders > 0.1) & (orders < 0.9)
    assert orders[sub][np.argmax(amp[sub])] == pytest.approx(0.5, abs=0.01)


# --------------------------------------------------------------------------------------------
# measurement noise and wavelet denoising (crack record at omega_c / 2, 10 dB)
@pytest.fixture(scope="module")
def noisy_crack(batch):
    clean = batch.signals("crack_0.50")
    speed = batch.speed[batch.names.index("crack_0.50")]
    noisy = add_measurement_noise(clean, 10.0, np.random.default_rng(0))
    return {"clean": extract_features(clean, FS, speed=speed).iloc[0],
            "raw": extract_features(noisy, FS, speed=speed).iloc[0],
            "universal": extract_features(noisy, FS, speed=speed,
                                          denoise="universal").iloc[0]}


def test_crack_2x_ratio_survives_10db_noise_without_denoising(noisy_crack):
    """The least-squares order fit averages the noise out: 11.97 noisy against 12.14 clean."""
    assert noisy_crack["raw"]["x_ratio_2x"] == pytest.approx(noisy_crack["clean"]["x_ratio_2x"],
                                                             rel=0.1)
    assert noisy_crack["raw"]["x_ratio_2x"] > 6.0


@pytest.mark.parametrize("column", ["x_band_2x3x", "x_kurtosis", "x_ptp_um", "y_band_2x3x"])
def test_universal_denoising_brings_crack_waveform_features_back_towards_clean(noisy_crack,
                                                                               column):
    """At 10 dB the noise spreads power over all bands and fills the waveform; universal
    wavelet thresholding halves (or better) the error of the band shares, the kurtosis and the
    peak-to-peak value (x 1.9-3.1X share: clean 0.993, noisy 0.90, denoised 0.98)."""
    clean = noisy_crack["clean"][column]
    raw_err = abs(noisy_crack["raw"][column] - clean)
    den_err = abs(noisy_crack["universal"][column] - clean)
    assert den_err < 0.5 * raw_err
