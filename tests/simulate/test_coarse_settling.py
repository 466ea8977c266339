"""A machine record's start settles with a coarse step where nothing is sampled: the step plan,
the kernel's arithmetic with and without it, and what the coarse start leaves in the window."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from rotorfault.simulate.machine_file import builtin_machine
from rotorfault.simulate.machine_integrate import integrate_machine_batch
from rotorfault.simulate.machine_records import (
    COARSE_STEPS_PER_REV,
    FINE_SETTLE_S,
    reduce_records,
    simulate_machine_records,
)
from rotorfault.simulate.machine_reduction import MachineRecord, count_modes
from rotorfault.simulate.step_plan import FIR_HALF_TAPS_PER_Q, plan_steps, with_coarse_settling

RIG = builtin_machine("two_disk_rig")
RPM = 2 * math.pi / 60


def _cracked(rpm: float = 1500.0, **kw) -> MachineRecord:
    base = dict(omega=rpm * RPM, unbalance=(2e-5, 1e-5), unbalance_phase=(0.0, 1.0),
                crack_depth=0.35, crack_position=0.75)
    base.update(kw)
    return MachineRecord(**base)


def test_the_plan_settles_coarse_up_to_the_fine_tail():
    omega = np.array([150.0, 250.0])
    plan = plan_steps(omega, 5120.0, 1.0, np.array([3.0, 0.25]), steps_per_rev=128,
                      max_dt=1e-4)
    out = with_coarse_settling(plan, np.array([3.1e-4, 3.1e-4]), 0.3)
    assert out.coarse.tolist() == [3, 3]                  # floor(3.1e-4 / 9.77e-5)
    half = FIR_HALF_TAPS_PER_Q * plan.q
    fine = np.round(0.3 / plan.dt).astype(int) + half
    # the coarse steps cover the start up to the fine tail and the filter's lead-in, no more
    assert out.n_coarse[0] * 3 <= plan.n_transient[0] - fine[0] < (out.n_coarse[0] + 1) * 3
    assert out.n_coarse[1] == 0                          # a start shorter than the fine tail
    # a step no longer than the record's: no coarse steps
    same = with_coarse_settling(plan, plan.dt, 0.3)
    assert same.coarse.tolist() == [1, 1] and same.n_coarse.tolist() == [0, 0]
    assert with_coarse_settling(plan, 0.0, 0.3).n_coarse.tolist() == [0, 0]
    for bad in (dict(coarse_dt=-1e-4, fine_s=0.3), dict(coarse_dt=1e-4, fine_s=-1.0),
                dict(coarse_dt=math.nan, fine_s=0.3)):
        with pytest.raises(ValueError, match="coarse_dt|fine_s"):
            with_coarse_settling(plan, **bad)


def test_a_plan_without_coarse_steps_is_the_old_arithmetic_and_bad_plans_are_refused():
    recs = [_cracked(1200.0), _cracked(2400.0, crack_depth=0.0)]
    n = count_modes(RIG)
    reduced, params, stable = reduce_records(RIG, recs, n)
    omega = np.array([r.omega for r in recs])
    plan = plan_steps(omega, 5120.0, 0.2, 0.5, steps_per_rev=128, max_dt=np.minimum(1e-4, stable))
    plain = integrate_machine_batch(reduced, params, plan)
    ones = with_coarse_settling(plan, plan.dt, 0.3)
    assert np.array_equal(integrate_machine_batch(reduced, params, ones).signals, plain.signals)
    coarse = with_coarse_settling(plan, stable, 0.1)
    assert coarse.coarse.min() > 1 and coarse.n_coarse.min() > 0
    assert not np.array_equal(integrate_machine_batch(reduced, params, coarse).signals,
                              plain.signals)
    for bad in (replace(coarse, n_coarse=coarse.n_coarse * 10),        # beyond the start
                replace(coarse, n_coarse=-coarse.n_coarse),            # before t = 0
                replace(coarse, coarse=coarse.coarse + 0.5)):          # not a whole factor
        with pytest.raises(ValueError, match="coarse steps must be whole numbers"):
            integrate_machine_batch(reduced, params, bad)


def test_a_coarse_start_leaves_the_window_as_a_fine_one_would():
    """The rig's retained modes allow three to six times the sampled step; a cracked and a
    rubbing record settle seconds (five e-folds of a 13 Hz mode at 2 % of critical)."""
    free = _cracked(1800.0, crack_depth=0.0, unbalance=(3e-4, 1e-4))
    pre = simulate_machine_records(RIG, [free], fs=5120.0, duration_s=0.2, outputs="rub")
    r = np.hypot(*pre.signals[0])                   # the rub node's rub-free orbit (sag + 1X)
    stator = float(r.max() - 0.3 * (r.max() - r.min()))       # cuts 30 % of it
    recs = [_cracked(1500.0), replace(free, rub_clearance=stator, rub_stiffness=5e6)]
    coarse = simulate_machine_records(RIG, recs, fs=5120.0, duration_s=0.5, transient_s=0.3)
    fine = simulate_machine_records(RIG, recs, fs=5120.0, duration_s=0.5, transient_s=0.3,
                                    settle_dt=0.0)
    for k, rec in enumerate(recs):
        fc, ff = coarse.facts[k], fine.facts[k]
        assert fc["status"] == ff["status"] == "ok"
        assert fc["transient_s"] > 1.0 and fc["transient_s"] == ff["transient_s"]
        factor = fc["settle_dt_s"] / fc["dt_s"]
        assert abs(factor - round(factor)) < 1e-9 and factor >= 2     # coarse indeed
        assert ff["settle_dt_s"] == ff["dt_s"]
        # at least COARSE_STEPS_PER_REV per revolution
        assert fc["settle_dt_s"] <= 2 * math.pi / (COARSE_STEPS_PER_REV * rec.omega)
        assert fc["t0_s"] == ff["t0_s"]                          # the window keeps its times
        sig = fine.signals[k]
        scale = np.sqrt(np.mean((sig - sig.mean(-1, keepdims=True)) ** 2))
        assert np.sqrt(np.mean((coarse.signals[k] - sig) ** 2)) < 1e-5 * scale
    assert coarse.facts[1]["contact_fraction"] > 0.05            # the rub is engaged
    # a linear record starts on its steady state and keeps every step its own
    plain = simulate_machine_records(RIG, [free], fs=5120.0, duration_s=0.5, transient_s=1.0)
    assert plain.facts[0]["settle_dt_s"] == plain.facts[0]["dt_s"]
    # a start no longer than the fine tail has no coarse steps, and says so
    short = simulate_machine_records(RIG, recs[:1], fs=5120.0, duration_s=0.2, transient_s=0.3,
                                     settle=False, settle_dt=coarse.facts[0]["settle_dt_s"])
    assert short.facts[0]["settle_dt_s"] == short.facts[0]["dt_s"]
    assert FINE_SETTLE_S < coarse.facts[0]["transient_s"]


def test_a_record_simulated_as_its_own_twin_gives_the_same_bits():
    """Twins discard exactly their record's start with its steps (fine and coarse)."""
    rec = _cracked(1800.0)
    res = simulate_machine_records(RIG, [rec], fs=5120.0, duration_s=0.3, transient_s=0.3)
    f = res.facts[0]
    assert f["settle_dt_s"] > f["dt_s"]
    again = simulate_machine_records(RIG, [rec], fs=5120.0, duration_s=0.3,
                                     transient_s=f["transient_s"], max_dt=f["dt_s"],
                                     settle=False, settle_dt=f["settle_dt_s"])
    assert np.array_equal(again.signals, res.signals)
    with pytest.raises(ValueError, match="settle_dt"):
        simulate_machine_records(RIG, [rec], duration_s=0.1, settle_dt=-1.0)
