"""Once-per-revolution (Poincare) samples when the revolution marks fall on step boundaries.

A whole number of integration steps per revolution puts every mark ``k 2 pi / omega`` on a
step boundary (to rounding).  The kernels must still take exactly one sample per revolution,
at the mark: the time of the mark was once rounded differently at the two ends of a step
(``t + h`` at one, ``n h`` at the next), so a mark could be skipped or counted twice.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotorfault.simulate import machine_records as machine_records_module
from rotorfault.simulate import make_record, simulate_records
from rotorfault.simulate.machine_file import builtin_machine
from rotorfault.simulate.machine_integrate import MS_N_POINCARE
from rotorfault.simulate.machine_records import simulate_machine_records
from rotorfault.simulate.machine_reduction import MachineRecord

FS = 10_000.0


def _marks(steps_per_rev: int, n_first: int, n_steps: int) -> tuple[int, int]:
    """Revolution marks strictly inside the window of steps ``(n_first, n_first + n_steps)``
    and marks on its two edges (either may be sampled: the mark is on the boundary of the
    window's first or last step)."""
    inside = (n_first + n_steps - 1) // steps_per_rev - n_first // steps_per_rev
    edges = int(n_first % steps_per_rev == 0) + int((n_first + n_steps) % steps_per_rev == 0)
    return inside, edges


def _steps_per_rev(omega: float, dt: float) -> int:
    r = 2.0 * math.pi / omega / dt
    assert abs(r - round(r)) < 1e-9, "the test needs a whole number of steps per revolution"
    return round(r)


def _check_count(n: int, omega: float, dt: float, t0: float, duration: float, q: int):
    spr = _steps_per_rev(omega, dt)
    inside, edges = _marks(spr, round(t0 / dt), round(duration * FS) * q)
    assert inside <= n <= inside + edges, (n, inside, edges)


@pytest.mark.parametrize(("preset", "rpm", "kw", "duration", "motion"), [
    ("lab", 10_000.0, {"transient_s": 1.0}, 0.5, "P1"),      # 300 steps per revolution
    ("lab", 5_000.0, {"transient_s": 1.0}, 0.5, "P1"),       # 600
    ("seed001", 10_000.0, {}, 1.0, "P2"),                    # 300: P2 was "quasi-periodic"
])
def test_one_sample_per_revolution_at_the_marks(preset, rpm, kw, duration, motion):
    res = simulate_records([make_record(preset, speed_rpm=rpm, **kw)], fs=FS,
                           duration_s=duration)
    f = res.facts[0]
    assert f["status"] == "ok"
    pts = res.poincare[0]
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    _check_count(len(pts), f["omega"], f["dt_s"], f["t0_s"], duration, f["q"])
    assert f["motion"] == motion
    scale = float(np.ptp(res.signals[0, 0]) + np.ptp(res.signals[0, 1]))
    period = int(motion[1:])
    # samples at the marks, 2 pi / omega apart: once settled (the second half of the window)
    # a P-n motion repeats to rounding (a sample one step off its mark would be off by a
    # percent of the orbit)
    late = pts[len(pts) // 2:]
    assert np.max(np.abs(late[period:] - late[:-period])) < 1e-9 * scale


@pytest.mark.parametrize(("steps_per_rev", "transient"), [
    (300, 1.0), (1050, 1.0),                  # marks were counted twice
    (300, 2.0),                               # marks were skipped
])
def test_machine_kernel_one_sample_per_revolution(monkeypatch, steps_per_rev, transient):
    kept = []

    def spy(*args, **kwargs):
        kept.append(integrate(*args, **kwargs))
        return kept[-1]

    integrate = machine_records_module.integrate_machine_batch
    monkeypatch.setattr(machine_records_module, "integrate_machine_batch", spy)
    dt = 1.0 / (2 * FS)                       # q = 2 for the built-in rig at these speeds
    omega = 2.0 * math.pi / (steps_per_rev * dt)
    duration = 0.5
    rec = MachineRecord(omega=omega, unbalance=(1e-3, 0.0), unbalance_phase=(0.0, 0.0))
    out = simulate_machine_records(builtin_machine(), [rec], fs=FS, duration_s=duration,
                                   transient_s=transient)
    f = out.facts[0]
    assert f["status"] == "ok" and f["dt_s"] == dt and f["motion"] == "P1"
    res = kept[0]
    n = int(res.stats[0, MS_N_POINCARE])
    _check_count(n, omega, dt, f["t0_s"], duration, f["q"])
    pts = res.poincare[0, :n, :2]
    scale = float(np.ptp(out.signals[0, 0]) + np.ptp(out.signals[0, 1]))
    assert np.max(np.abs(pts[1:] - pts[:-1])) < 1e-9 * scale
