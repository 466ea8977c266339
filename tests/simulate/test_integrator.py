"""Batched RK4 integration (physics.md 8): accuracy against an adaptive reference, determinism
across batch compositions, per-record flags, step plan, anti-alias decimation, Poincare samples.
"""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.signal import freqz

from rotorfault.features import order_amplitudes
from rotorfault.simulate import CHANNELS, get_preset, make_record, simulate_records
from rotorfault.simulate import model as m
from rotorfault.simulate.build import parameter_row, static_state
from rotorfault.simulate.linear import unbalance_response
from rotorfault.simulate.records import check_sample_rate
from rotorfault.simulate.step_plan import PASSBAND_FRACTION, anti_alias_taps, plan_steps
from rotorfault.simulate.warm_start import linear_steady_state

WC = get_preset("lab").first_critical_speed
STATE_OF_CHANNEL = [m.DOF_NAMES.index(c) for c in CHANNELS]


# --------------------------------------------------------------------------------------------
# RK4 against DOP853 (8.2: keep an adaptive reference, rtol 1e-9, for tests)
REFERENCE_CASES = {
    # short transients: the comparison needs the same trajectory, not a settled one
    "lab_crack": make_record("lab", omega=0.5 * WC, unbalance_e=2e-6, crack=True,
                             transient_s=1.0),
    "seed001_oil_film": make_record("seed001", omega=700.0, unbalance_e=10e-6),
    "lab_loose": make_record("lab", omega=1.1 * WC, looseness=True, transient_s=0.5),
}
REFERENCE_DURATION_S = 0.2


@pytest.fixture(scope="module")
def rk4_batch():
    return simulate_records(list(REFERENCE_CASES.values()), duration_s=REFERENCE_DURATION_S)


@pytest.mark.parametrize("index, name", list(enumerate(REFERENCE_CASES)))
def test_rk4_matches_dop853_reference(rk4_batch, index, name):
    rec = REFERENCE_CASES[name]
    p = parameter_row(rec)
    facts = rk4_batch.facts[index]
    assert facts["status"] == "ok"
    n = rk4_batch.signals.shape[-1]
    t = facts["t0_s"] + np.arange(n) / rk4_batch.fs
    # the same initial-value problem as the simulator: its warm start at its start time
    t_start = facts["t0_s"] - facts["settle_s"]
    sol = solve_ivp(m.derivatives, (t_start, t[-1]), linear_steady_state(p, t_start),
                    method="DOP853", rtol=1e-9, atol=1e-15, t_eval=t, args=(p,))
    assert sol.success
    ref = sol.y[STATE_OF_CHANNEL]
    rk4 = rk4_batch.signals[index]
    speed_hz = rec["omega"] / (2 * np.pi)
    a_rk4, _ = order_amplitudes(rk4, rk4_batch.fs, speed_hz, [0.5, 1.0, 2.0, 3.0])
    a_ref, _ = order_amplitudes(ref, rk4_batch.fs, speed_hz, [0.5, 1.0, 2.0, 3.0])
    for c, channel in enumerate(CHANNELS):
        if np.ptp(ref[c]) == 0.0:  # housing of a bolted record
            continue
        one = a_ref[c, 1]
        assert a_rk4[c, 1] == pytest.approx(one, rel=1e-2), channel
        if a_ref[c, 2] > 1e-2 * one:
            assert a_rk4[c, 2] == pytest.approx(a_ref[c, 2], rel=1e-2), channel
        # the waveforms themselves (through the anti-alias FIR) agree
        assert np.max(np.abs(rk4[c] - ref[c])) < 1e-3 * np.ptp(ref[c]), channel


# --------------------------------------------------------------------------------------------
# determinism (8.4: records never interact)
DET_RECORDS = [
    make_record("lab", omega=0.8 * WC, rub=True, transient_s=0.3),
    make_record("seed001", omega=700.0, unbalance_e=50e-6, transient_s=0.1),
    make_record("lab", omega=0.5 * WC, unbalance_e=2e-6, crack=True, crack_model="switching",
                transient_s=0.3),
    make_record("lab", omega=1.1 * WC, looseness=True, fluid="oil", transient_s=0.3),
]


def same_facts(a, b):
    """Facts dicts equal, NaN equal to NaN."""
    return a.keys() == b.keys() and all(
        a[k] == b[k] or (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k]))
        for k in a)


def test_same_batch_twice_is_bit_identical():
    a = simulate_records(DET_RECORDS, duration_s=0.1)
    b = simulate_records(DET_RECORDS, duration_s=0.1)
    assert np.array_equal(a.signals, b.signals)
    assert all(same_facts(x, y) for x, y in zip(a.facts, b.facts))


def test_record_output_independent_of_batch_composition_and_order():
    full = simulate_records(DET_RECORDS, duration_s=0.1)
    order = [3, 1, 0]
    shuffled = simulate_records([DET_RECORDS[i] for i in order], duration_s=0.1)
    alone = simulate_records([DET_RECORDS[2]], duration_s=0.1)
    for k, i in enumerate(order):
        assert np.array_equal(shuffled.signals[k], full.signals[i])
        assert same_facts(shuffled.facts[k], full.facts[i])
    assert np.array_equal(alone.signals[0], full.signals[2])


# --------------------------------------------------------------------------------------------
# flags (2.4 item 4, 4.3, 8.4): flagged records become NaN, the rest of the batch is unharmed
HEALTHY = make_record("lab", omega=0.5 * WC, unbalance_e=2e-6)
FLAG_CASES = {
    # linear response e r^2/|1 - r^2| of a 5 mm unbalance at 0.83 omega_c is about 11 mm
    "diverged": make_record("lab", omega=300.0, unbalance_e=5e-3),
    # friction-driven backward whirl (physics.md 4.3, 11.5: f_c >= 0.2 whips): runs away in
    # contact during the transient
    "dry_whip": make_record("lab", omega=1.3 * 361.5658, unbalance_e=30e-6, rub=True,
                            rub_friction=0.2),
    # a thin lubricant: static eccentricity 0.951 (W/sigma as at 30 rad/s) > limit 0.95
    "bearing_eccentricity": make_record("seed001", omega=200.0, unbalance_e=1e-6,
                                        bearing_viscosity=0.018 * 30.0 / 200.0),
}


@pytest.fixture(scope="module")
def flagged_batch():
    return simulate_records([HEALTHY, *FLAG_CASES.values()], duration_s=0.2)


@pytest.mark.parametrize("index, status", [(i + 1, s) for i, s in enumerate(FLAG_CASES)])
def test_flagged_record_has_status_and_nan_signals(flagged_batch, index, status):
    f = flagged_batch.facts[index]
    assert f["status"] == status
    assert f["motion"] == "unknown"
    assert np.all(np.isnan(flagged_batch.signals[index]))


def test_flag_reasons_carry_their_evidence(flagged_batch):
    ecc = flagged_batch.facts[1 + list(FLAG_CASES).index("bearing_eccentricity")]
    assert ecc["max_eccentricity"] > 0.95


def test_dry_whip_in_the_window_is_backward_whirl_or_runaway_penetration():
    """Started late in its run-away, the whip record reaches the window: flagged there by a
    penetration beyond the clearance (the contact law's range)."""
    rec = dict(FLAG_CASES["dry_whip"], transient_s=0.05)
    f = simulate_records([rec], duration_s=0.2).facts[0]
    assert f["status"] == "dry_whip"
    assert f["max_penetration_m"] > rec["rub_clearance"] * rec["dry_whip_penetration_ratio"]


def test_soft_stator_partial_rub_with_large_penetration_is_not_dry_whip():
    """seed001's own rub case (k_c = 3.5e6 N/m, a seventh of the shaft): about 50 um
    penetration of the soft stator in forward whirl and partial contact is rub, not whip."""
    rec = make_record("seed001", omega=700.0, unbalance_e=50e-6, rub=True)
    res = simulate_records([rec], duration_s=0.2)
    f = res.facts[0]
    assert f["status"] == "ok"
    assert 0.0 < f["contact_fraction"] < 0.9
    assert f["max_penetration_m"] > 20e-6
    x, y = res.signals[0, 0], res.signals[0, 1]
    z = np.fft.fft((x - x.mean()) + 1j * (y - y.mean()))
    n = z.size
    assert np.sum(np.abs(z[1:n // 2]) ** 2) > 5 * np.sum(np.abs(z[n // 2 + 1:]) ** 2)  # forward


def test_flags_do_not_disturb_other_records(flagged_batch):
    assert flagged_batch.facts[0]["status"] == "ok"
    alone = simulate_records([HEALTHY], duration_s=0.2)
    assert np.array_equal(flagged_batch.signals[0], alone.signals[0])


def test_low_speed_oil_film_beyond_eccentricity_limit_is_flagged_with_small_step():
    """seed001 at 30 rad/s: the static eccentricity is 0.9509 > 0.95 (2.5), so the record must
    be flagged; with a step inside the RK4 stability limit it is."""
    rec = make_record("seed001", omega=30.0, unbalance_e=1e-6, oil_film_max_dt=2e-6)
    res = simulate_records([rec], duration_s=0.05)
    assert res.facts[0]["status"] == "bearing_eccentricity"


def test_low_speed_oil_film_beyond_eccentricity_limit_is_flagged_with_default_step():
    """The step respects Lambda_max dt <= 2 (physics.md 8.1) of the stiff film at 30 rad/s
    (Lambda_max = 2.3e5 1/s), so RK4 finds the true eccentricity 0.9509 > 0.95, not 0.939."""
    rec = make_record("seed001", omega=30.0, unbalance_e=1e-6)
    res = simulate_records([rec], duration_s=0.05)
    assert res.facts[0]["status"] == "bearing_eccentricity"


# --------------------------------------------------------------------------------------------
# step plan (8.1) and anti-alias decimation (8.5)
@pytest.mark.parametrize("omega, spr, max_dt", [(700.0, 200, 2e-5), (2000.0, 200, 2e-5),
                                                (180.0, 256, 2e-5), (5000.0, 256, 1e-5)])
def test_step_obeys_steps_per_rev_and_max_dt_with_integer_decimation(omega, spr, max_dt):
    fs = 10_000.0
    plan = plan_steps(np.array([omega]), fs, 0.1, 0.3, steps_per_rev=spr, max_dt=max_dt)
    rule = min(2 * math.pi / (spr * omega), max_dt)
    dt, q = plan.dt[0], int(plan.q[0])
    assert dt <= rule * (1 + 1e-12)
    assert q == 1 or 1.0 / ((q - 1) * fs) > rule  # the largest such step
    assert dt * q * fs == pytest.approx(1.0, rel=1e-14)
    assert plan.n_out == 1000


@pytest.mark.parametrize("q", [2, 5, 10, 40])
def test_anti_alias_filter_flat_passband_80_db_stopband(q):
    """Flat passband (lines up to 10X of the fastest record sit below 0.38 fs), and nothing
    from 0.6 fs up (which would fold below 0.4 fs) passes above -80 dB."""
    taps = anti_alias_taps(q)
    assert taps.sum() == pytest.approx(1.0, rel=1e-12)
    np.testing.assert_allclose(taps, taps[::-1], rtol=0, atol=0)  # linear (zero) phase
    # frequencies as fractions of the output rate fs = f_sim / q
    f_pass = np.linspace(0.0, 0.37, 200)
    f_stop = np.linspace(0.6, q / 2.0, 2000)
    _, h_pass = freqz(taps, worN=2 * np.pi * f_pass / q)
    _, h_stop = freqz(taps, worN=2 * np.pi * f_stop / q)
    assert np.max(np.abs(20 * np.log10(np.abs(h_pass)))) < 0.01
    _, h_edge = freqz(taps, worN=[2 * np.pi * PASSBAND_FRACTION / q])
    assert abs(20 * np.log10(abs(h_edge[0]))) < 0.025  # 0.3 % at the passband edge
    assert np.max(20 * np.log10(np.abs(h_stop) + 1e-300)) < -80


def test_in_band_lines_do_not_depend_on_output_rate():
    """Same trajectory (dt 2e-5 s) decimated by 5 and by 20: the rub record's lines up to 5X
    agree, so nothing folds into the band."""
    rec = make_record("lab", omega=0.8 * WC, rub=True)
    a = simulate_records([rec], fs=10_000.0, duration_s=0.5)
    b = simulate_records([rec], fs=2_500.0, duration_s=0.5)
    assert a.facts[0]["dt_s"] == b.facts[0]["dt_s"]
    speed_hz = rec["omega"] / (2 * np.pi)
    orders = [0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0]
    amp_a, _ = order_amplitudes(a.signals[0, :2], a.fs, speed_hz, orders)
    amp_b, _ = order_amplitudes(b.signals[0, :2], b.fs, speed_hz, orders)
    np.testing.assert_allclose(amp_b, amp_a, rtol=1e-3, atol=1e-3 * amp_a.max())
    # and the slow signal is the fast one at every 4th sample, up to the filter difference
    np.testing.assert_allclose(b.signals[0, :2], a.signals[0, :2, ::4],
                               atol=2e-3 * np.ptp(a.signals[0, 0]))


def test_sample_rate_too_low_for_10x_raises():
    check_sample_rate(700.0, 10_000.0)
    with pytest.raises(ValueError, match="fs_hz"):
        check_sample_rate(2000.0, 5_000.0)  # 10X = 3183 Hz > 0.38 * 5000
    with pytest.raises(ValueError, match="fs_hz"):
        simulate_records([make_record("seed001", omega=2000.0)], fs=5_000.0, duration_s=0.1)


# --------------------------------------------------------------------------------------------
# Poincare (once-per-revolution) samples and motion type (8.3)
@pytest.fixture(scope="module")
def poincare_batch():
    recs = [HEALTHY, make_record("seed001", omega=600.0, unbalance_e=50e-6)]
    return recs, simulate_records(recs, duration_s=0.3)


def test_healthy_poincare_points_coincide_at_the_linear_response(poincare_batch):
    """At the keyphasor (shaft angle 2 pi k) the disk sits at static + Re(Z): period 1."""
    recs, res = poincare_batch
    assert res.facts[0]["motion"] == "P1"
    pts = res.poincare[0]
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    assert len(pts) >= 8
    p = parameter_row(recs[0])
    expected = static_state(p)[:4] + unbalance_response(p)[:4].real
    scale = np.abs(unbalance_response(p)[2:4]).max()
    assert np.max(np.abs(pts - expected)) < 2e-3 * scale


def test_period_two_poincare_points_alternate(poincare_batch):
    _, res = poincare_batch
    assert res.facts[1]["motion"] == "P2"
    pts = res.poincare[1]
    pts = pts[np.all(np.isfinite(pts), axis=1), 2:4]
    two = np.max(np.abs(pts[2:] - pts[:-2]))
    one = np.min(np.hypot(*(pts[1:] - pts[:-1]).T))
    assert one > 100 * two  # every other revolution repeats; neighbours differ


def test_integrate_batch_rejects_a_plan_made_for_another_batch():
    from rotorfault.simulate.build import parameter_row, static_state
    from rotorfault.simulate.integrate import integrate_batch

    recs = [make_record("lab", omega=200.0), make_record("lab", omega=250.0)]
    params = np.stack([parameter_row(r) for r in recs])
    state0 = np.stack([static_state(p) for p in params])
    plan = plan_steps(params[:1, 0], 10_000.0, 0.01, 0.01, steps_per_rev=256, max_dt=2e-5)
    with pytest.raises(ValueError, match="plan.dt must have shape"):
        integrate_batch(params, state0, plan)


def test_output_is_always_filtered_even_at_high_sample_rates():
    plan = plan_steps(np.array([300.0]), 50_000.0, 0.01, 0.1, steps_per_rev=256, max_dt=2e-5)
    assert plan.q[0] >= 2


def test_dry_whip_is_recognised_by_backward_whirl_in_contact():
    """physics.md 4.3: a stiff stator centred on the static disk position, tight clearance,
    1.3 omega_c: full annular contact and friction-driven backward whirl.  With the
    penetration and divergence limits out of the way, the backward-whirl test alone flags it."""
    wc = 361.5658
    rec = make_record("lab", omega=1.3 * wc, unbalance_e=20e-6, rub=True, rub_clearance=25e-6,
                      rub_ys=-67.9e-6, rub_stiffness=1e6, rub_friction=0.1, transient_s=0.05,
                      divergence_limit=0.5, dry_whip_penetration_ratio=100.0)
    f = simulate_records([rec], duration_s=0.2).facts[0]
    assert f["status"] == "dry_whip"
    assert f["contact_fraction"] > 0.5
    # the same record without friction cannot whip: synchronous forward full rub, not flagged
    calm = dict(rec, rub_friction=0.0)
    assert simulate_records([calm], duration_s=0.2).facts[0]["status"] == "ok"
