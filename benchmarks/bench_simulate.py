"""Benchmark of the batched simulator against per-record ``solve_ivp`` on the standard workload.

Standard workload (issue 2): preset ``seed001``, mixed fault classes (the balanced sampler of the
dataset generator), speeds drawn from 300-1500 rad/s, 1 s records after a 0.3 s transient (a
record warm-started from its linearised steady state settles for 5 e-folds of its slowest mode
instead, at most 0.3 s), 10 kHz output; RK4 with a 2e-5 s step (5 steps per output sample).

Prints records/s of the batched integrator at B = 1, 64 and 512, records/s of per-record
``scipy.integrate.solve_ivp`` (RK45, rtol 1e-6, atol 1e-12 m) on the same scenarios, their ratio,
and the largest relative difference of the 1X and 2X amplitudes of the disk probes between the
two.  The ``solve_ivp`` baseline runs the very same right-hand side and force laws as plain
Python (a subprocess with ``NUMBA_DISABLE_JIT=1``), as a user without a compiled kernel would;
the same baseline with the compiled right-hand side is printed beside it.

Compiled baseline (issue 13): a plain hand-written per-record RK4 compiled with numba
(:func:`plain_rk4_record`: one ``@njit`` loop per record calling the same
``rotor_derivatives``, same step, initial state and step count, every ``q``-th state kept,
no filter, checks or Poincare samples), run record after record in this process on the
largest batch's records, interleaved with the batched runs (best of a few repeats each).  The
batched integrator is timed end to end (``simulate_records``: parameter rows, step plan, warm
start, kernel, anti-alias filter, checks, settling check and facts), with all threads and with
one thread; the ratios to the baseline are printed.

    python benchmarks/bench_simulate.py            # full run (a few minutes)
    python benchmarks/bench_simulate.py --quick --json   # one JSON object, under a minute
    python benchmarks/bench_simulate.py --machine  # the finite-element machine workload only

Machine workload (issue 10): the built-in two-disk rig meshed in 30 Timoshenko elements, mixed
faults (healthy, crack, rub, looseness, immersion), speeds over its operating range, 1 s
records at 10 kHz after a 0.5 s transient from the warm start.  Prints records/s of the batched
machine integrator at B = 1 and 32 (and the same 32 records as run-ups from 0.7 to 1.3 times
their speed in the same 1 s) beside per-record ``solve_ivp`` (DOP853, rtol 1e-9) of the
same reduced equations with the compiled right-hand side, and the largest relative 1X/2X
difference between the two (lines above 1 % of 1X).  A record settles with a coarse step
(the longest RK4-stable multiple of its step, at least 32 per revolution) until its last
0.3 s; the same 32 records settled with every step their own are timed beside it (the
baseline, with the largest difference of the two records relative to the signal's RMS), and
the reference integration runs the whole start at tight tolerance, so its 1X/2X difference
includes what the coarse start leaves.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numba
import numpy as np
from scipy.integrate import solve_ivp

from rotorfault.features import order_amplitudes
from rotorfault.simulate import model as m
from rotorfault.simulate.build import parameter_row, static_state
from rotorfault.simulate.config import parse_config
from rotorfault.simulate.model import derivatives, rotor_derivatives
from rotorfault.simulate.records import simulate_records, warm_settle_time
from rotorfault.simulate.sampling import sample_scenario
from rotorfault.simulate.warm_start import linear_start, linear_steady_state

FS = 10_000.0
DURATION = 1.0
TRANSIENT = 0.3

WORKLOAD = {
    "name": "bench-standard", "seed": 2026, "n_records": 10**6, "presets": ["seed001"],
    "record": {"duration_s": DURATION, "fs_hz": FS}, "speed": {"rad_s": [300.0, 1500.0]},
    "overrides": {"transient_s": TRANSIENT, "max_dt": 2e-5, "oil_film_max_dt": 2e-5},
}


def scenarios(n: int, offset: int = 0) -> list[dict]:
    cfg = parse_config(WORKLOAD)
    return [sample_scenario(cfg, offset + i).record for i in range(n)]


def batched_rate(records: list[dict]) -> tuple[float, object]:
    t = time.perf_counter()
    res = simulate_records(records, fs=FS, duration_s=DURATION)
    return len(records) / (time.perf_counter() - t), res


@numba.njit(cache=True, nogil=True)
def plain_rk4_record(s0, p, t_start, h, n_skip, n_out, q, out):
    """Plain RK4 of one record: ``n_skip + n_out q`` steps of ``h`` from ``s0`` at
    ``t_start``, the positions at every ``q``-th step after the first ``n_skip`` written to
    ``out`` (shape ``(N_DOF, n_out)``); the textbook loop, each stage through
    ``rotor_derivatives``."""
    n = s0.shape[0]
    s = s0.copy()
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    tmp = np.empty(n)
    k = 0
    for i in range(n_skip + n_out * q):
        if i >= n_skip and (i - n_skip) % q == 0:
            for c in range(out.shape[0]):
                out[c, k] = s[c]
            k += 1
        t = t_start + i * h
        rotor_derivatives(t, s, p, k1)
        for j in range(n):
            tmp[j] = s[j] + 0.5 * h * k1[j]
        rotor_derivatives(t + 0.5 * h, tmp, p, k2)
        for j in range(n):
            tmp[j] = s[j] + 0.5 * h * k2[j]
        rotor_derivatives(t + 0.5 * h, tmp, p, k3)
        for j in range(n):
            tmp[j] = s[j] + h * k3[j]
        rotor_derivatives(t + h, tmp, p, k4)
        for j in range(n):
            s[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


def plain_jobs(records: list[dict], facts: list[dict]) -> list[tuple]:
    """Inputs of :func:`plain_rk4_record` for each record, the work ``simulate_records`` did
    for it (``facts``: its step, initial state and time, settling steps and window),
    prepared outside the timed loop."""
    jobs = []
    for rec, f in zip(records, facts):
        p = parameter_row(rec)
        h, q, t0 = f["dt_s"], f["q"], f["t0_s"]
        t_start = t0 - f["settle_s"]
        s0 = linear_steady_state(p, t_start) if f["warm_start"] else static_state(p)
        n_out = int(round(DURATION * FS))
        jobs.append((s0, p, t_start, h, int(round(f["settle_s"] / h)), n_out, q,
                     np.empty((m.N_DOF, n_out))))
    return jobs


def plain_rate(jobs: list[tuple]) -> float:
    """Records/s of the plain compiled RK4, one record after the other."""
    t = time.perf_counter()
    for job in jobs:
        plain_rk4_record(*job)
    return len(jobs) / (time.perf_counter() - t)


def solve_ivp_record(record: dict) -> tuple[float, np.ndarray]:
    p = parameter_row(record)
    # the start simulate_records makes: warm where the linear orbit is clear, else at rest
    ls = linear_start(p)
    t_start = TRANSIENT - warm_settle_time(ls, TRANSIENT) if ls.clear else 0.0
    s0 = ls.state(t_start) if ls.clear else ls.static
    t_eval = TRANSIENT + np.arange(int(DURATION * FS)) / FS
    start = time.perf_counter()
    sol = solve_ivp(derivatives, (t_start, t_eval[-1]), s0, method="RK45", rtol=1e-6,
                    atol=1e-12, t_eval=t_eval, args=(p,))
    elapsed = time.perf_counter() - start
    if not sol.success:
        raise RuntimeError(sol.message)
    return elapsed, sol.y[2:4]


def amp_12(xy: np.ndarray, speed_hz: float) -> np.ndarray:
    amp, _ = order_amplitudes(xy, FS, speed_hz, [1.0, 2.0])
    return amp


def ivp_worker(offset: int, n: int) -> None:
    """Run solve_ivp on records ``offset .. offset + n`` and print JSON (time, amplitudes)."""
    out = []
    for rec in scenarios(n, offset=offset):
        elapsed, xy = solve_ivp_record(rec)
        out.append({"elapsed": elapsed, "amp": amp_12(xy, rec["omega"] / (2 * np.pi)).tolist()})
    print(json.dumps(out))


def run_ivp(offset: int, n: int, *, plain_python: bool) -> list[dict]:
    env = dict(os.environ, NUMBA_DISABLE_JIT="1" if plain_python else "0")
    proc = subprocess.run([sys.executable, __file__, "--ivp-worker", str(offset), str(n)],
                          env=env, capture_output=True, text=True, check=True)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def machine_workload(n: int, seed: int = 7):
    """The machine workload: (machine, records) with mixed faults."""
    import dataclasses
    import math

    from rotorfault.simulate.machine_file import builtin_machine
    from rotorfault.simulate.machine_reduction import MachineRecord

    base = builtin_machine()
    machine = dataclasses.replace(base, shaft=(dataclasses.replace(base.shaft[0], elements=10),
                                               dataclasses.replace(base.shaft[1], elements=20)))
    rng = np.random.default_rng(seed)
    u_per = machine.permissible_unbalance()
    records = []
    for i in range(n):
        kind = i % 5
        kw: dict = {}
        if kind == 1:
            kw.update(crack_depth=0.3, crack_position=float(rng.uniform(0.6, 0.9)))
        elif kind == 2:
            kw.update(rub_clearance=1.6e-3, rub_stiffness=1e6)
        elif kind == 3:
            kw.update(loose_gap=3e-5)
        elif kind == 4:
            kw.update(medium="water")
        rpm = float(rng.uniform(*machine.operation.speed_rpm))
        records.append(MachineRecord(
            omega=rpm * 2 * math.pi / 60, unbalance=tuple(rng.uniform(0.2, 3.0, 2) * u_per / 2),
            unbalance_phase=tuple(rng.uniform(0, 2 * math.pi, 2)),
            bearing_damping_scale=1.0, **kw))
    return machine, records


def machine_ivp(machine, record, fs: float, duration: float, transient: float, n_modes: int):
    """Per-record solve_ivp of the same reduced model (compiled right-hand side)."""
    from rotorfault.simulate.machine_integrate import machine_derivatives
    from rotorfault.simulate.machine_records import _param_row
    from rotorfault.simulate.machine_reduction import reduce_record

    red = reduce_record(machine, record, n_modes)
    p = _param_row(red.params, record)
    damp = red.damping + record.omega * red.gyroscopic
    out, work = np.empty(2 * n_modes), np.empty(16)
    kt, dt = np.ascontiguousarray(red.stiffness.T), np.ascontiguousarray(damp.T)

    def rhs(t, s):
        machine_derivatives(t, s, p, kt, dt, red.constant_force,
                            red.unbalance_cos, red.unbalance_sin, red.rows_film, red.film,
                            red.rows_rub, red.rows_loose, red.rows_crack, red.crack_element,
                            red.rows_fluid, red.fluid, out, work)
        return out.copy()

    times = transient + np.arange(int(duration * fs)) / fs
    start = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, times[-1]), red.state0, method="DOP853", rtol=1e-9,
                    atol=1e-13, t_eval=times)
    elapsed = time.perf_counter() - start
    xy = np.stack([red.rows_probe[0, 0] @ sol.y[:n_modes], red.rows_probe[0, 1] @ sol.y[:n_modes]])
    return elapsed, xy


def machine_main(quick: bool) -> dict:
    from rotorfault.simulate.machine_records import simulate_machine_records
    from rotorfault.simulate.machine_reduction import count_modes

    machine, records = machine_workload(40 if quick else 70)
    n_modes = count_modes(machine)
    transient = 0.5
    simulate_machine_records(machine, records[:2], duration_s=0.01, transient_s=0.0)  # compile
    rates = {}
    t = time.perf_counter()
    simulate_machine_records(machine, records[:1], duration_s=DURATION, transient_s=transient)
    rates[1] = 1 / (time.perf_counter() - t)
    batch = records[5:37] if not quick else records[5:21]
    t = time.perf_counter()
    res = simulate_machine_records(machine, batch, duration_s=DURATION, transient_s=transient)
    rates[len(batch)] = len(batch) / (time.perf_counter() - t)
    simulated_s = float(np.mean([f["t0_s"] for f in res.facts])) + DURATION
    t = time.perf_counter()          # the same settling, every step the record's own
    fine = simulate_machine_records(machine, batch, duration_s=DURATION, transient_s=transient,
                                    settle_dt=0.0)
    fine_rate = len(batch) / (time.perf_counter() - t)
    coarse_diff = max(float(np.sqrt(np.mean((a - b) ** 2)) / np.sqrt(np.mean(
        (b - b.mean(-1, keepdims=True)) ** 2))) for a, b in zip(res.signals, fine.signals)
        if np.all(np.isfinite(a)) and np.all(np.isfinite(b)))
    factors = sorted({round(f["settle_dt_s"] / f["dt_s"]) for f in res.facts} - {1})
    t = time.perf_counter()          # the same records with no settling beyond the 0.5 s
    simulate_machine_records(machine, batch, duration_s=DURATION, transient_s=transient,
                             settle=False)
    unsettled_rate = len(batch) / (time.perf_counter() - t)
    ramp_rate = machine_ramp_rate(machine, batch, transient)
    n_ivp = 2 if quick else 5
    diffs, ivp_time = [], 0.0
    for k in range(n_ivp):
        rec = batch[k]
        elapsed, xy = machine_ivp(machine, rec, FS, DURATION, res.facts[k]["t0_s"], n_modes)
        ivp_time += elapsed
        speed = rec.omega / (2 * np.pi)
        a_rk4, a_ivp = amp_12(res.signals[k, :2], speed), amp_12(xy, speed)
        keep = a_ivp > 1e-2 * a_ivp[:, :1]
        diffs.append(float((np.abs(a_rk4 - a_ivp)[keep] / a_ivp[keep]).max()))
    from rotorfault.simulate.fe_rotor import mesh_nodes
    return {"machine_elements": int(mesh_nodes(machine).size - 1), "machine_modes": n_modes,
            "machine_records_per_s_by_batch": {str(b): round(r, 2) for b, r in rates.items()},
            "machine_solve_ivp_records_per_s": round(n_ivp / ivp_time, 3),
            "machine_run_up_records_per_s": round(ramp_rate, 2),
            "machine_simulated_s_per_record": round(simulated_s, 3),
            "machine_records_per_s_without_settling": round(unsettled_rate, 2),
            "machine_records_per_s_fine_settling": round(fine_rate, 2),
            "machine_coarse_settle_factors": factors,
            "machine_coarse_vs_fine_max_rel_rms": coarse_diff,
            "machine_max_rel_amp_diff": max(diffs), "threads": numba.get_num_threads()}


def machine_ramp_rate(machine, batch, transient: float) -> float:
    """Records/s of the same records run up from 0.7 to 1.3 times their speed in
    ``DURATION`` (the kernel under a speed profile: profile, gyroscopic and acceleration terms,
    a step stable over the ramp)."""
    from rotorfault.simulate.machine_run_up import simulate_machine_run_ups
    from rotorfault.simulate.speed_profile import linear_ramp

    profiles = [linear_ramp(0.7 * r.omega, 1.3 * r.omega, DURATION) for r in batch]
    simulate_machine_run_ups(machine, batch[:1], [linear_ramp(100.0, 110.0, 0.01)],
                             transient_s=0.0)                               # compile
    t = time.perf_counter()
    simulate_machine_run_ups(machine, batch, profiles, fs=FS, transient_s=transient)
    return len(batch) / (time.perf_counter() - t)


def print_machine(out: dict) -> None:
    print(f"machine workload: two-disk rig, {out['machine_elements']} Timoshenko elements, "
          f"{out['machine_modes']} modes, mixed faults, 1 s kept at 10 kHz after at least "
          f"0.5 s (a nonlinear record settles 5 e-folds of its slowest mode: "
          f"{out['machine_simulated_s_per_record']:.2f} s simulated per record on average)")
    print(f"{'integrator':34s} {'records/s':>10s}")
    for b, r in out["machine_records_per_s_by_batch"].items():
        print(f"{'batched machine RK4, B = ' + b:34s} {r:10.2f}")
    largest = list(out["machine_records_per_s_by_batch"])[-1]
    print(f"{'  the same, every step fine, B = ' + largest:34s} "
          f"{out['machine_records_per_s_fine_settling']:10.2f}   (baseline: settling with the "
          f"record's step, not {'/'.join(map(str, out['machine_coarse_settle_factors']))} "
          "times it (linear records: their own); largest difference "
          f"{out['machine_coarse_vs_fine_max_rel_rms']:.1e} of the signal's RMS)")
    print(f"{'  the same, 0.5 s + 1 s each, B = ' + largest:34s} "
          f"{out['machine_records_per_s_without_settling']:10.2f}   (no settling: the "
          "integrator's speed)")
    print(f"{'batched machine RK4 run-ups, B = ' + largest:34s} "
          f"{out['machine_run_up_records_per_s']:10.2f}   (0.7 -> 1.3 x the speed in 1 s)")
    print(f"{'solve_ivp DOP853 rtol 1e-9, compiled':34s} "
          f"{out['machine_solve_ivp_records_per_s']:10.3f}")
    print(f"max relative 1X/2X amplitude difference to solve_ivp: "
          f"{out['machine_max_rel_amp_diff']:.2e}   (threads: {out['threads']})")


def parity_run(recs: list[dict], res, repeats: int) -> dict:
    """Batched (all threads, one thread) against :func:`plain_rk4_record` on ``recs``,
    interleaved, best of ``repeats``; plus the largest 1X/2X difference between the two."""
    jobs = plain_jobs(recs, res.facts)
    plain_rk4_record(*jobs[0][:4], 16, 4, 2, np.empty((m.N_DOF, 4)))  # compile
    threads = numba.get_num_threads()
    best = {"plain": 0.0, "one": 0.0, "all": 0.0}
    for _ in range(repeats):
        best["plain"] = max(best["plain"], plain_rate(jobs))
        numba.set_num_threads(1)
        try:
            best["one"] = max(best["one"], batched_rate(recs)[0])
        finally:
            numba.set_num_threads(threads)
        best["all"] = max(best["all"], batched_rate(recs)[0])
    # periodic records only: a quasi-periodic or chaotic one takes other last bits from the
    # plain loop's arithmetic (its own trig per stage) and wanders off on its attractor
    worst, n_periodic = 0.0, 0
    for k, (rec, job) in enumerate(zip(recs, jobs)):
        if res.facts[k]["status"] != "ok" or not res.facts[k]["motion"].startswith("P"):
            continue
        n_periodic += 1
        speed = rec["omega"] / (2 * np.pi)
        a_b, a_p = amp_12(res.signals[k, :2], speed), amp_12(job[-1][2:4], speed)
        keep = a_p > 1e-2 * a_p[:, :1]
        worst = max(worst, float((np.abs(a_b - a_p)[keep] / a_p[keep]).max()))
    return {"parity_records": len(recs), "parity_repeats": repeats,
            "plain_rk4_records_per_s": round(best["plain"], 2),
            "batched_1_thread_records_per_s": round(best["one"], 2),
            "batched_records_per_s": round(best["all"], 2),
            "ratio_1_thread": round(best["one"] / best["plain"], 3),
            "ratio": round(best["all"] / best["plain"], 3), "plain_max_rel_amp_diff": worst,
            "plain_periodic_records": n_periodic}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="short run (under a minute)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--machine", action="store_true",
                        help="only the finite-element machine workload")
    parser.add_argument("--ivp-worker", nargs=2, type=int, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.ivp_worker:
        ivp_worker(*args.ivp_worker)
        return 0
    if args.machine:
        out = machine_main(args.quick)
        print(json.dumps(out)) if args.json else print_machine(out)
        return 0
    sizes = [1, 16] if args.quick else [1, 64, 512]
    n_ivp = 1 if args.quick else 4

    # warm-up: compile (or load the cached) kernel
    simulate_records(scenarios(2), fs=FS, duration_s=0.01)
    rates = {}
    result_small = None
    for b in sizes:
        recs = scenarios(b, offset=1000 * b)
        rates[b], res = batched_rate(recs)
        if b == sizes[-1]:
            result_small = (recs, res)
    recs, res = result_small
    offset = 1000 * sizes[-1]
    parity = parity_run(recs, res, repeats=2)
    plain = run_ivp(offset, n_ivp, plain_python=True)
    compiled = run_ivp(offset, n_ivp, plain_python=False)
    diffs = []
    rows = []
    for k in range(n_ivp):
        speed = recs[k]["omega"] / (2 * np.pi)
        a_rk4 = amp_12(res.signals[k, :2], speed)
        worst = 0.0
        for ref in (plain[k], compiled[k]):
            a_ivp = np.asarray(ref["amp"])
            keep = a_ivp > 1e-3 * a_ivp[:, :1]        # lines at least 0.1 % of 1X
            worst = max(worst, float((np.abs(a_rk4 - a_ivp)[keep] / a_ivp[keep]).max()))
        diffs.append(worst)
        rows.append((k, recs[k]["omega"], res.facts[k]["motion"], res.facts[k]["status"], worst))
    ivp_rate = n_ivp / sum(r["elapsed"] for r in plain)
    ivp_compiled_rate = n_ivp / sum(r["elapsed"] for r in compiled)
    best = max(rates.values())
    out = {"records_per_s": round(best, 2), "solve_ivp_records_per_s": round(ivp_rate, 4),
           "solve_ivp_compiled_rhs_records_per_s": round(ivp_compiled_rate, 4),
           "speedup": round(best / ivp_rate, 1), "max_rel_amp_diff": float(max(diffs)),
           "records_per_s_by_batch": {str(b): round(r, 2) for b, r in rates.items()},
           "threads": numba.get_num_threads(), **parity}
    machine = machine_main(args.quick)
    if args.json:
        print(json.dumps({**out, **machine}))
        return 0
    print_machine(machine)
    print()
    print("standard workload: seed001, mixed classes, 300-1500 rad/s, 1.3 s simulated "
          "(0.3 s discarded, less when warm-started), 10 kHz output, RK4 dt = 2e-5 s")
    print(f"{'integrator':34s} {'records/s':>10s}")
    for b, r in rates.items():
        print(f"{'batched RK4, B = ' + str(b):34s} {r:10.2f}")
    print(f"{'solve_ivp RK45 rtol 1e-6, Python RHS':34s} {ivp_rate:10.4f}")
    print(f"{'solve_ivp RK45 rtol 1e-6, compiled':34s} {ivp_compiled_rate:10.4f}")
    print(f"speed-up (best batch / solve_ivp, Python RHS): {best / ivp_rate:.0f}x; "
          f"against the compiled RHS: {best / ivp_compiled_rate:.0f}x")
    n_par = parity["parity_records"]
    print(f"\nagainst a plain compiled per-record RK4, the same {n_par} records, same run "
          f"(best of {parity['parity_repeats']}):")
    print(f"{'plain compiled RK4, 1 thread':34s} {parity['plain_rk4_records_per_s']:10.2f}")
    print(f"{'batched RK4, 1 thread':34s} {parity['batched_1_thread_records_per_s']:10.2f}"
          f"   ratio {parity['ratio_1_thread']:.2f}x")
    print(f"{'batched RK4, ' + str(out['threads']) + ' threads':34s} "
          f"{parity['batched_records_per_s']:10.2f}   ratio {parity['ratio']:.2f}x")
    print(f"max relative 1X/2X amplitude difference batched / plain over the "
          f"{parity['plain_periodic_records']} periodic records: "
          f"{parity['plain_max_rel_amp_diff']:.2e}")
    print("\nper-record accuracy, largest relative 1X/2X amplitude difference (disk x, y):")
    for k, omega, motion, status, d in rows:
        print(f"  record {k}: omega {omega:7.1f} rad/s  {motion:15s} {status:10s} {d:.2e}")
    print(f"max relative amplitude difference: {max(diffs):.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
