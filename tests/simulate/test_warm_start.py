"""Warm start of records (issue 13): the linearised steady state as the initial state, a short
settling time, the settling check and its longer transients.

"Cold" below is the simulator as it was before the warm start: every record from its static
equilibrium at rest with its preset's transient (``simulate_records(..., warm_start=False,
settle=False)``, bit-identical to the earlier kernel).  Each fault class of both presets is
compared in 1X and 2X amplitude (2X where it is above 1 % of 1X) on every live channel.
"""

import math

import numpy as np
import pytest

from rotorfault.features import order_amplitudes
from rotorfault.simulate import CHANNELS, get_preset, make_record, simulate_records
from rotorfault.simulate import model as m
from rotorfault.simulate import records as records_module
from rotorfault.simulate.build import parameter_row, static_state
from rotorfault.simulate.linear import stable_time_step, unbalance_response
from rotorfault.simulate.warm_start import (
    WARM_ECCENTRICITY,
    linear_start,
    linear_steady_state,
)

WC = get_preset("lab").first_critical_speed
DURATION_S = 0.3
# joint fit with the lines a nonlinear record may carry, so they do not leak into 1X and 2X
ORDERS = (0.5, 1.0, 1.5, 2.0, 3.0)


def _lab(ratio, **kw):
    return make_record("lab", omega=ratio * WC, **kw)


def _seed(omega, **kw):
    return make_record("seed001", omega=omega, **kw)


#: One or two records per fault class and preset (the fault switched on with the preset's
#: severity unless stated); each must agree with its cold twin within 1 %.
CASES = {
    "lab_healthy": _lab(0.5, unbalance_e=2e-6),
    "lab_unbalance": _lab(0.8),
    "lab_unbalance_critical": _lab(1.0, unbalance_e=5e-6),
    "lab_crack_half_critical": _lab(0.5, unbalance_e=2e-6, crack=True),
    "lab_crack_response": _lab(0.45, unbalance_e=2e-6, crack=True, crack_reference="response"),
    "lab_rub": _lab(0.8, rub=True),
    "lab_rub_far_stator": _lab(0.8, rub=True, rub_clearance=200e-6),
    "lab_looseness": _lab(1.1, looseness=True),
    "lab_fluid": _lab(1.0, unbalance_e=5e-6, fluid="water"),
    "lab_fluid_crack": _lab(0.5, unbalance_e=2e-6, fluid="oil", crack=True),
    "seed001_healthy": _seed(700.0, unbalance_e=5e-6),
    "seed001_oil_film": _seed(1050.0, unbalance_e=10e-6),
    "seed001_oil_film_large_unbalance": _seed(700.0),
    "seed001_crack": _seed(900.0, unbalance_e=5e-6, crack=True),
    "seed001_rub": _seed(700.0, unbalance_e=10e-6, rub=True, rub_clearance=60e-6),
    "seed001_looseness": _seed(1000.0, unbalance_e=10e-6, looseness=True),
    "seed001_fluid": _seed(700.0, unbalance_e=5e-6, fluid="water"),
}
#: Where the linear orbit reaches the stator or the film's wall the record starts at rest.
STARTS_AT_REST = {"lab_rub", "seed001_oil_film_large_unbalance", "seed001_rub"}


@pytest.fixture(scope="module")
def runs():
    recs = list(CASES.values())
    return (simulate_records(recs, duration_s=DURATION_S),
            simulate_records(recs, duration_s=DURATION_S, warm_start=False, settle=False))


def _amplitudes(result, index, record):
    amp, _ = order_amplitudes(result.signals[index], result.fs,
                              record["omega"] / (2 * math.pi), ORDERS)
    return amp[:, ORDERS.index(1.0)], amp[:, ORDERS.index(2.0)]


@pytest.mark.parametrize("index, name", list(enumerate(CASES)))
def test_warm_start_agrees_with_cold_start_in_1x_and_2x(runs, index, name):
    warm, cold = runs
    rec = CASES[name]
    fw, fc = warm.facts[index], cold.facts[index]
    assert fw["status"] == fc["status"] == "ok"
    assert fw["t0_s"] == fc["t0_s"] == pytest.approx(rec["transient_s"])   # the same window
    w1, w2 = _amplitudes(warm, index, rec)
    c1, c2 = _amplitudes(cold, index, rec)
    for c, channel in enumerate(CHANNELS):
        if c1[c] == 0.0:                                     # bolted housing
            continue
        assert w1[c] == pytest.approx(c1[c], rel=1e-2), (channel, "1X")
        if c2[c] > 1e-2 * c1[c]:
            assert w2[c] == pytest.approx(c2[c], rel=1e-2), (channel, "2X")


@pytest.mark.parametrize("index, name", list(enumerate(CASES)))
def test_how_each_record_starts(runs, index, name):
    warm, cold = runs
    fw = warm.facts[index]
    if name in STARTS_AT_REST:
        # the start from rest as before, bit for bit
        assert not fw["warm_start"]
        assert fw["settle_s"] == pytest.approx(CASES[name]["transient_s"])
        assert np.array_equal(warm.signals[index], cold.signals[index])
    else:
        assert fw["warm_start"]
        assert fw["settle_s"] < 0.5 * CASES[name]["transient_s"] or name.startswith("seed")
        assert not cold.facts[index]["warm_start"]


def test_lab_warm_records_settle_in_a_fraction_of_the_cold_transient(runs):
    warm, _ = runs
    lab = [f["settle_s"] for name, f in zip(CASES, warm.facts)
           if name.startswith("lab") and f["warm_start"]]
    assert max(lab) < 1.0 < 2.5 == get_preset("lab").values["transient_s"]


def test_rub_with_a_stator_beyond_the_linear_orbit_warm_starts_and_does_not_touch(runs):
    warm, _ = runs
    f = warm.facts[list(CASES).index("lab_rub_far_stator")]
    assert f["warm_start"] and f["contact_fraction"] == 0.0


# --------------------------------------------------------------------------------------------
# the warm start itself
def test_warm_start_is_the_linear_steady_state_in_the_kernel_phase_convention():
    """A linear record started warm shows no transient: from its first kept sample on it is
    static + Re(Z exp(i omega t)) (a cold start would be off by the whole 1X response)."""
    rec = _lab(0.9, unbalance_e=10e-6, unbalance_phase=1.0, transient_s=0.02)
    p = parameter_row(rec)
    res = simulate_records([rec], duration_s=0.05)
    f = res.facts[0]
    assert f["warm_start"] and f["settle_s"] == pytest.approx(0.02, abs=1e-9)
    t = f["t0_s"] + np.arange(res.signals.shape[-1]) / res.fs
    z = unbalance_response(p)
    s0 = static_state(p)
    for c, channel in enumerate(CHANNELS[:4]):
        dof = m.DOF_NAMES.index(channel)
        expected = s0[dof] + np.real(z[dof] * np.exp(1j * rec["omega"] * t))
        assert np.max(np.abs(res.signals[0, c] - expected)) < 2e-3 * np.abs(z[dof]), channel


def test_linear_steady_state_position_and_velocity():
    p = parameter_row(_lab(0.8, unbalance_phase=0.7))
    w = p[m.OMEGA]
    s = linear_steady_state(p, 0.01)
    z = unbalance_response(p) * np.exp(1j * w * 0.01)
    np.testing.assert_allclose(s[:m.N_DOF], static_state(p)[:m.N_DOF] + z.real, rtol=0,
                               atol=1e-15)
    np.testing.assert_allclose(s[m.N_DOF:], (1j * w * z).real, rtol=0, atol=1e-12)
    # one revolution later the same state
    np.testing.assert_allclose(linear_steady_state(p, 0.01 + 2 * math.pi / w), s, rtol=0,
                               atol=1e-12)


def test_linear_start_shares_one_linearisation():
    p = parameter_row(_seed(700.0, unbalance_e=5e-6, fluid="water"))
    ls = linear_start(p)
    assert ls.max_dt == stable_time_step(p)
    np.testing.assert_array_equal(ls.z, unbalance_response(p))
    assert ls.decay_rate > 0 and ls.clear


def test_the_film_limit_decides_the_start():
    small = linear_start(parameter_row(_seed(700.0, unbalance_e=5e-6)))
    large = linear_start(parameter_row(_seed(700.0, unbalance_e=50e-6)))
    p = parameter_row(_seed(700.0, unbalance_e=50e-6))
    c = p[m.OIL_C]
    theta = np.linspace(0, 2 * np.pi, 361)
    ecc = np.hypot(large.static[0] + np.real(large.z[0] * np.exp(1j * theta)),
                   large.static[1] + np.real(large.z[1] * np.exp(1j * theta))) / c
    assert small.clear and not large.clear and ecc.max() > WARM_ECCENTRICITY


# --------------------------------------------------------------------------------------------
# the settling check
UNSETTLED = _lab(0.5, unbalance_e=2e-6, crack=True, transient_s=0.1)


def test_a_record_that_has_not_settled_gets_a_longer_transient():
    """The crack's 2X at half the critical rings down at 7.8 1/s: 0.1 s (the whole transient
    of this record) leaves it drifting, so it is integrated again settling 0.4 s (0.3 s of it
    before t = 0), then 1.6 s, and its window (times and phase) stays where it was."""
    short = simulate_records([UNSETTLED], duration_s=0.5, settle=False)
    checked = simulate_records([UNSETTLED], duration_s=0.5)
    f0, f1 = short.facts[0], checked.facts[0]
    assert f0["warm_start"] and f0["settle_s"] == pytest.approx(0.1)
    assert f0["poincare_drift"] > records_module.SETTLE_DRIFT
    factor = records_module.SETTLE_FACTOR
    assert f1["settle_s"] == pytest.approx(0.1 * factor ** 2)
    assert f1["t0_s"] == f0["t0_s"]
    assert f1["poincare_drift"] < 0.1 * f0["poincare_drift"]
    # the lengthened record is the one integrated that long from the start
    long = simulate_records([{**UNSETTLED, "transient_s": 1.6}], duration_s=0.5, settle=False)
    a1, b1 = _amplitudes(checked, 0, UNSETTLED), _amplitudes(long, 0, UNSETTLED)
    np.testing.assert_allclose(a1, b1, rtol=1e-2)


def test_settled_records_are_not_integrated_again():
    res = simulate_records([_lab(0.8, unbalance_e=5e-6)], duration_s=0.5)
    assert res.facts[0]["poincare_drift"] < records_module.SETTLE_DRIFT
    assert res.facts[0]["settle_s"] < 1.0


def test_lengthened_record_is_independent_of_its_batch():
    batch = [_lab(0.8, rub=True), UNSETTLED, _seed(700.0, unbalance_e=5e-6)]
    together = simulate_records(batch, duration_s=0.5)
    alone = simulate_records([UNSETTLED], duration_s=0.5)
    assert together.facts[1]["settle_s"] > 0.1
    assert np.array_equal(together.signals[1], alone.signals[0])
    a, b = together.facts[1], alone.facts[0]
    assert a.keys() == b.keys()
    for key in a:
        assert a[key] == b[key] or (a[key] != a[key] and b[key] != b[key]), key   # NaN
    assert np.array_equal(together.poincare[1, : alone.poincare.shape[1]], alone.poincare[0],
                          equal_nan=True)


# --------------------------------------------------------------------------------------------
# the same over speed grids (slow: 122 records integrated twice)
def _grid():
    lab = {"healthy": dict(unbalance_e=2e-6), "unbalance": dict(),
           "crack": dict(unbalance_e=2e-6, crack=True),
           "crack_response": dict(unbalance_e=5e-6, crack=True, crack_reference="response",
                                  crack_depth=0.7),
           "looseness": dict(looseness=True), "looseness_e100": dict(looseness=True,
                                                                     unbalance_e=100e-6),
           "water": dict(fluid="water"), "oil_crack": dict(fluid="oil", crack=True,
                                                           unbalance_e=5e-6)}
    seed = {"e5": dict(unbalance_e=5e-6), "e10": dict(unbalance_e=10e-6),
            "e20": dict(unbalance_e=20e-6), "crack": dict(unbalance_e=5e-6, crack=True),
            "looseness": dict(unbalance_e=10e-6, looseness=True),
            "water": dict(unbalance_e=5e-6, fluid="water")}
    cases = {}
    for ratio in (0.3, 0.45, 0.5, 0.7, 0.9, 1.0, 1.1, 1.3, 1.6, 2.2):
        for name, kw in lab.items():
            cases[f"lab_{name}_{ratio}"] = _lab(ratio, **kw)
    for omega in (300.0, 500.0, 700.0, 900.0, 1100.0, 1300.0, 1500.0):
        for name, kw in seed.items():
            cases[f"seed001_{name}_{omega:.0f}"] = _seed(omega, **kw)
    return cases


@pytest.mark.slow
def test_warm_start_agrees_with_cold_start_over_speed_grids():
    cases = _grid()
    recs = list(cases.values())
    warm = simulate_records(recs, duration_s=0.5)
    cold = simulate_records(recs, duration_s=0.5, warm_start=False, settle=False)
    n_warm = 0
    for i, (name, rec) in enumerate(cases.items()):
        assert warm.facts[i]["status"] == cold.facts[i]["status"], name
        if cold.facts[i]["status"] != "ok":
            continue
        n_warm += warm.facts[i]["warm_start"]
        w1, w2 = _amplitudes(warm, i, rec)
        c1, c2 = _amplitudes(cold, i, rec)
        live = c1 > 0.0
        np.testing.assert_allclose(w1[live], c1[live], rtol=1e-2, err_msg=name)
        big = live & (c2 > 1e-2 * c1)
        np.testing.assert_allclose(w2[big], c2[big], rtol=1e-2, err_msg=name)
    assert n_warm > 0.8 * len(cases)
