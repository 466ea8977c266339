"""How visible a fault stays to an observer that does not know the record's other parameters.

The contract's d' (:func:`~.visibility.fault_dprime`) compares a record with its *twin*: the
same record with only the fault removed, every other parameter exact.  A detector does not
know those parameters: the unbalance, the bearing coefficients, the damping, a stator's
clearance and contact stiffness.  If a fault-free record with slightly different parameters
looks like the faulty one, no detector can tell them apart, whatever d' says.

:func:`nuisance_dprime` measures that.  Starting at the twin, it searches the fault-free
records around it, over the parameters the dataset's sampler draws (each within the range it
draws it from), for the one nearest the faulty record in the d' metric: the difference less
its least-squares mean and 1X per channel, over the noise sigma of the record at the SNR.
The smallest d' found, ``dprime_nuisance``, is an upper bound of what an observer who knows
the machine but not those parameters could reach (a wider search can only lower it); it is
never above the twin's d' (the twin is the first candidate).  It is the distance a
generalised likelihood-ratio test would see, with those parameters estimated from the
record itself.

The search is a (1 + lambda) evolution strategy in the parameters' own coordinates (log for
scales, stiffnesses, gaps and clearances): each generation draws ``population`` records
around the best so far, simulated in one batch with the record's own step and transient;
the step widens by 1.3 after an improvement and shrinks by 0.6 otherwise.  Seeded per
record: the same seed and dataset give the same result.

Steady test sets of the presets (:mod:`.sampling`) and of described machines
(:mod:`.machine_sampling`): their records, twins and ranges are all in the dataset's metadata
and config.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pandas as pd
from scipy.stats import qmc

from .config import GenerationConfig
from .config_values import Interval
from .machine_records import simulate_machine_records
from .machine_reduction import MachineRecord
from .machine_sampling import MachineGenerationConfig, machine_record_from_row
from .machine_visibility import machine_twin
from .probe_names import probe_planes
from .records import CHANNELS, simulate_records
from .training_twins import preset_record_from_row
from .visibility import _check_fault, effect_energy, noise_sigma, twin_record

#: Generations and records per generation of the default search (480 simulations per
#: record; 23-29 s per 1 s lab-rig record at 5,120 Hz on two cores, measured).
GENERATIONS = 20
POPULATION = 24
#: Step of the first generation, as a share of each parameter's range.
FIRST_STEP = 0.05
#: Step factors after a generation with and without an improvement, and the step's bounds
#: (shares of the range).
STEP_UP, STEP_DOWN = 1.3, 0.6
STEP_MIN, STEP_MAX = 0.0025, 0.25
#: Relative range (natural log) of a placed stator's clearance: the sampler sets it from the
#: rub-free orbit and a drawn cut, so its absolute range is that of the orbit.
CLEARANCE_LOG_SPAN = 0.3


@dataclass(frozen=True)
class Nuisance:
    """One parameter the observer does not know: its name, its value in the record (search
    coordinates: the natural log for ``log`` parameters) and the range it is searched in."""

    name: str
    value: float
    low: float
    high: float
    log: bool = False


def _span(name: str, value: float, span: tuple[float, float], log: bool) -> Nuisance:
    lo, hi = (math.log(v) for v in span) if log else span
    v = math.log(value) if log else value
    return Nuisance(name, v, min(lo, v), max(hi, v), log)


def machine_nuisances(cfg: MachineGenerationConfig, record: MachineRecord,
                      labels: dict[str, int], fault: str) -> list[Nuisance]:
    """The parameters of a machine record that an observer of ``fault`` does not know.

    The unbalance (its total within the range of the record's unbalance label, and the
    phase of every plane together), the bearing stiffness and damping and shaft damping
    factors, and the parameters of every *other* fault present: a stator's clearance
    (within ``exp(+-CLEARANCE_LOG_SPAN)`` of the record's), contact stiffness and friction;
    a loose pedestal's gap and stiffness ratio; a crack's depth, angle and position (and its
    loss factor, where the config draws one); a liquid's swirl.  Disk masses (+-5 % in the
    built-in config) are kept.
    """
    _check_fault(fault)
    total = sum(abs(u) for u in record.unbalance)
    span = cfg.fault_unbalance if labels.get("unbalance") else cfg.healthy_unbalance
    u_per = cfg.machine.permissible_unbalance()
    out = [_span("unbalance_total", total, (span[0] * u_per, span[1] * u_per), True),
           Nuisance("unbalance_phase", 0.0, -math.pi, math.pi),
           _span("bearing_stiffness_scale", record.bearing_stiffness_scale,
                 cfg.bearing_stiffness, True),
           _span("bearing_damping_scale", record.bearing_damping_scale, cfg.bearing_damping,
                 True),
           _span("shaft_damping_scale", record.shaft_damping_scale, cfg.shaft_damping, True)]
    f = cfg.machine.faults
    if record.rub_clearance is not None and fault != "rub":
        c = record.rub_clearance
        clearance = (f.rub.clearance if f.rub.clearance is not None else
                     (c * math.exp(-CLEARANCE_LOG_SPAN), c * math.exp(CLEARANCE_LOG_SPAN)))
        out += [_span("rub_clearance", c, clearance, True),
                _span("rub_stiffness", record.rub_stiffness, f.rub.stiffness, True),
                _span("rub_friction", record.rub_friction, f.rub.friction, False)]
    if record.loose_gap is not None and fault != "looseness":
        out += [_span("loose_gap", record.loose_gap, f.looseness.gap, True),
                _span("loose_kappa", record.loose_kappa, cfg.loose_kappa, False)]
    if record.crack_depth > 0 and fault != "crack":
        out += [_span("crack_depth", record.crack_depth, f.crack.depth, False),
                Nuisance("crack_angle", record.crack_angle, record.crack_angle - math.pi,
                         record.crack_angle + math.pi),
                _span("crack_position", record.crack_position, f.crack.position, False)]
        if cfg.crack_loss[0] < cfg.crack_loss[1]:
            out.append(_span("crack_loss_scale", record.crack_loss_scale, cfg.crack_loss, True))
    if record.medium != "air":
        out.append(_span("fluid_swirl", record.fluid_swirl, cfg.fluid_swirl, False))
    return out


def _changed(nuisances: Sequence[Nuisance], x: np.ndarray) -> dict[str, float]:
    """The parameters ``x`` moves off the record's values, in their own units.  A parameter
    at its record's value is left as it is (``exp(log(v))`` is not always ``v``, and a
    quasi-periodic record's whirl moves with the last bit of any parameter)."""
    return {n.name: (math.exp(v) if n.log else float(v))
            for n, v in zip(nuisances, x) if v != n.value}


def machine_candidate(record: MachineRecord, nuisances: Sequence[Nuisance], x: np.ndarray,
                      fault: str) -> MachineRecord:
    """``record`` without ``fault`` and with the nuisance parameters set to ``x`` (search
    coordinates, in the order of ``nuisances``)."""
    values = _changed(nuisances, x)
    changes: dict = {}
    total = sum(abs(u) for u in record.unbalance)
    if "unbalance_total" in values and total > 0:
        scale = values["unbalance_total"] / total
        changes["unbalance"] = tuple(u * scale for u in record.unbalance)
    values.pop("unbalance_total", None)
    if "unbalance_phase" in values:
        shift = values.pop("unbalance_phase")
        changes["unbalance_phase"] = tuple(p + shift for p in record.unbalance_phase)
    changes.update(values)
    return replace(machine_twin(record, fault), **changes)


def _interval(name: str, value: float, iv: Interval, scale: float = 1.0) -> Nuisance:
    return _span(name, value, (iv.low * scale, iv.high * scale), iv.log)


def preset_nuisances(cfg: GenerationConfig, record: dict[str, Any], labels: dict[str, int],
                     fault: str) -> list[Nuisance]:
    """The parameters of a preset record that an observer of ``fault`` does not know: the
    ones :func:`~.sampling.sample_scenario` draws.

    The unbalance eccentricity (within the grade range of the record's unbalance label, at
    the record's speed, under ``max_unbalance_e``) and phase, the rotor's randomised
    parameters (``[generate.randomise]``: factors on the preset's values), and the drawn
    parameters of every *other* fault present: a stator's clearance (within
    ``exp(+-CLEARANCE_LOG_SPAN)`` of the record's), contact stiffness and friction; a loose
    housing's stiffness ratio and gap; a crack's depth and angle; a liquid's swirl.
    """
    _check_fault(fault)
    omega = float(record["omega"])
    grade = cfg.unbalance_fault_grade if labels.get("unbalance") else cfg.unbalance_healthy_grade
    e_lo, e_hi = (min(g * 1e-3 / omega, cfg.max_unbalance_e) for g in (grade.low, grade.high))
    out = [_span("unbalance_e", float(record["unbalance_e"]), (e_lo, e_hi), True),
           Nuisance("unbalance_phase", float(record["unbalance_phase"]),
                    float(record["unbalance_phase"]) - math.pi,
                    float(record["unbalance_phase"]) + math.pi)]
    base = cfg.base_values(record["preset"])
    for key, iv in sorted(cfg.randomise.items()):
        out.append(_interval(key, float(record[key]), iv, float(base[key])))
    if record["rub"] and fault != "rub":
        c = float(record["rub_clearance"])
        out += [_span("rub_clearance", c, (c * math.exp(-CLEARANCE_LOG_SPAN),
                                           c * math.exp(CLEARANCE_LOG_SPAN)), True),
                _interval("rub_stiffness", float(record["rub_stiffness"]),
                          cfg.rub_stiffness_factor, float(base["rub_stiffness"])),
                _interval("rub_friction", float(record["rub_friction"]), cfg.rub_friction)]
    if record["looseness"] and fault != "looseness":
        out += [_interval("loose_kappa", float(record["loose_kappa"]), cfg.loose_kappa),
                _interval("loose_gap", float(record["loose_gap"]), cfg.loose_gap)]
    if float(record["crack_depth"]) > 0 and fault != "crack":
        beta = float(record["crack_beta"])
        out += [_interval("crack_depth", float(record["crack_depth"]), cfg.crack_depth),
                Nuisance("crack_beta", beta, beta - math.pi, beta + math.pi)]
    if record["fluid"]:
        out.append(_interval("fluid_swirl", float(record["fluid_swirl"]), cfg.fluid_swirl))
    return out


def preset_candidate(record: dict[str, Any], nuisances: Sequence[Nuisance], x: np.ndarray,
                     fault: str) -> dict[str, Any]:
    """``record`` without ``fault`` and with the nuisance parameters set to ``x``."""
    return {**twin_record(record, fault), **_changed(nuisances, x)}


MEASURES = ("contract", "locked")
#: What the candidates do with the record's other faults (see :func:`nuisance_dprime`).
OTHER_FAULTS = ("kept", "searched")


def _energy(measure: str) -> Callable[[np.ndarray, float, float], np.ndarray]:
    if measure == "contract":
        return effect_energy
    if measure == "locked":
        from .locked_visibility import locked_effect_energy

        return locked_effect_energy
    raise ValueError(f"measure={measure!r}; valid: {', '.join(MEASURES)}")


def search_nuisance(target: np.ndarray, simulate: Callable[[np.ndarray], np.ndarray],
                    nuisances: Sequence[Nuisance], *, fs: float, speed_hz: float,
                    noise_var: np.ndarray, generations: int = GENERATIONS,
                    population: int = POPULATION, rng: np.random.Generator,
                    measure: str = "contract", starts: int = 1
                    ) -> tuple[float, float, np.ndarray, int]:
    """The (1 + lambda) search of :func:`nuisance_dprime` for one record.

    Parameters
    ----------
    target : ndarray of shape (n_channels, n_samples)
        The faulty record's clean signals (m).
    simulate : callable
        ``simulate(X)`` for ``X`` of shape (k, n_nuisances) (search coordinates) returns the
        k fault-free candidates' signals, shape (k, n_channels, n_samples); NaN rows for
        candidates that did not simulate.
    nuisances : sequence of Nuisance
    fs, speed_hz : float
        Sample rate and rotation frequency (Hz) of the record.
    noise_var : ndarray of shape (n_channels,)
        Noise variance of each channel at the SNR (m^2).
    generations, population : int
    rng : numpy.random.Generator
    measure : {"contract", "locked"}
        The energy of a difference: less its mean and 1X (the contract's d',
        :func:`~.visibility.effect_energy`), or its shaft-locked lines alone
        (:func:`~.locked_visibility.locked_effect_energy`: the right measure where the
        motion is quasi-periodic, whose whirl moves with any parameter).
    starts : int
        Searches in all.  The first starts at the twin; with ``starts > 1`` a screen of
        ``population * (starts - 1)`` Latin-hypercube points over the whole box of ranges
        is simulated first, and each further search starts at one of its best points (the
        nearest record may lie far from the twin: another clearance, another rotor).  Each
        search runs ``generations`` generations; the result is the smallest d' of all.

    Returns
    -------
    dprime_twin, dprime_min : float
        d' of the twin (the first candidate) and the smallest found.
    x_best : ndarray of shape (n_nuisances,)
    n_evaluations : int
    """
    if generations < 1 or population < 1:
        raise ValueError("generations and population must be >= 1")
    if isinstance(starts, bool) or not isinstance(starts, int | np.integer) or starts < 1:
        raise ValueError(f"starts={starts!r} must be an integer >= 1")
    energy = _energy(measure)
    x0 = np.array([n.value for n in nuisances], dtype=float)
    lo = np.array([n.low for n in nuisances], dtype=float)
    hi = np.array([n.high for n in nuisances], dtype=float)
    width = np.maximum(hi - lo, 1e-12)

    def distance2(X: np.ndarray) -> np.ndarray:
        sig = np.asarray(simulate(X), dtype=float)
        ok = np.isfinite(sig).all(axis=(1, 2))
        diff = np.where(ok[:, None, None], sig - target[None], 0.0)
        return np.where(ok, (energy(diff, fs, speed_hz) / noise_var).sum(-1), np.inf)

    def local(x_start: np.ndarray, first: np.ndarray | None) -> tuple[np.ndarray, float]:
        """One (1 + lambda) search from ``x_start``; the d^2 of its first candidate (the
        twin, in the first search) is written to ``first[0]`` when ``first`` is given."""
        step = FIRST_STEP * width
        best_x, best_d2 = x_start, math.inf
        for g in range(generations):
            X = np.clip(best_x + step * rng.standard_normal((population, x0.size)), lo, hi)
            if g == 0:
                X[0] = x_start
            d2 = distance2(X)
            k = int(np.argmin(d2))
            improved = d2[k] < best_d2 * (1.0 - 1e-9)     # not a tie in round-off
            if improved:
                best_x, best_d2 = X[k].copy(), float(d2[k])
            if g > 0:
                step = np.clip(step * (STEP_UP if improved else STEP_DOWN),
                               STEP_MIN * width, STEP_MAX * width)
            if g == 0 and first is not None:
                first[0] = d2[0]
        return best_x, best_d2

    twin = np.array([math.nan])
    best_x, best_d2 = local(x0, twin)
    n_eval = generations * population
    if starts > 1:
        lhs = qmc.LatinHypercube(x0.size, seed=rng)
        screen = lo + (hi - lo) * lhs.random(population * (starts - 1))
        d2 = distance2(screen)
        n_eval += len(screen)
        for k in np.argsort(d2, kind="stable")[:starts - 1]:
            x, dk = local(screen[k], None)
            n_eval += generations * population
            if dk < best_d2:
                best_x, best_d2 = x, dk
    return math.sqrt(float(twin[0])), math.sqrt(best_d2), best_x, n_eval


@dataclass(frozen=True)
class _Job:
    """One record's search: its nuisances, and ``simulate(records, max_dt)`` returning the
    probe's signals (NaN where flagged) and each run's step."""

    record: Any
    nuisances: list[Nuisance]
    candidate: Callable[[np.ndarray], Any]
    simulate: Callable[[list, float], tuple[np.ndarray, np.ndarray]]
    speed_hz: float
    added: Sequence[str] = ()    #: parameters of faults a structure adds (absolute values)


def _machine_job(ds, cfg: MachineGenerationConfig, row: pd.Series, fault: str,
                 planes: tuple[str, ...]) -> _Job:
    record = machine_record_from_row(cfg, row)
    labels = {n: int(row[n]) for n in cfg.labels if n in row}
    nuis = machine_nuisances(cfg, record, labels, fault)
    kw = dict(fs=ds.fs, duration_s=cfg.duration_s, transient_s=float(row["transient_s"]),
              settle=False, n_modes=int(row["n_modes"]))
    if math.isfinite(float(row.get("settle_dt_s", math.nan))):   # settled as its record
        kw["settle_dt"] = float(row["settle_dt_s"])

    def simulate(records: list, max_dt: float) -> tuple[np.ndarray, np.ndarray]:
        res = simulate_machine_records(cfg.machine, records, max_dt=max_dt, **kw)
        sig = np.concatenate([np.asarray(res.probe(p), dtype=float) for p in planes], axis=1)
        sig[[f["status"] != "ok" for f in res.facts]] = np.nan
        return sig, np.array([f["dt_s"] for f in res.facts], dtype=float)

    return _Job(record, nuis, lambda x: machine_candidate(record, nuis, x, fault), simulate,
                record.omega / (2 * math.pi))


def _preset_job(ds, cfg: GenerationConfig, row: pd.Series, fault: str,
                planes: tuple[str, ...], switches: dict[str, int] | None = None) -> _Job:
    """``planes``: the probe planes whose x, y are read; ``switches``: a structure of
    :mod:`.nuisance_structures` (None: the record's own)."""
    record = preset_record_from_row(row)
    labels = {n: int(row[n]) for n in ("unbalance", "crack", "rub", "looseness")}
    nuis = preset_nuisances(cfg, record, labels, fault)
    if switches is not None:
        from .nuisance_structures import preset_structure

        nuis, candidate, added = preset_structure(cfg, record, nuis, fault, switches)
    read = [CHANNELS.index(f"{p}_{axis}") for p in planes for axis in ("x", "y")]

    def simulate(records: list, max_dt: float) -> tuple[np.ndarray, np.ndarray]:
        res = simulate_records([{**r, "max_dt": max_dt} for r in records], fs=ds.fs,
                               duration_s=cfg.duration_s)
        sig = np.asarray(res.signals[:, read], dtype=float)
        sig[[f["status"] != "ok" for f in res.facts]] = np.nan
        return sig, np.array([f["dt_s"] for f in res.facts], dtype=float)

    if switches is None:
        candidate, added = (lambda x: preset_candidate(record, nuis, x, fault)), []
    return _Job(record, nuis, candidate, simulate, float(record["omega"]) / (2 * math.pi),
                added)


def _target(ds, job: _Job, row: pd.Series, channels) -> tuple[np.ndarray, float]:
    """The faulty record's signals and the step every candidate runs at: the record's own,
    unless its twin needs a smaller stable step; then the record is integrated again at the
    twin's (as the twins of :func:`~.visibility.simulate_twins`), so that the twin's d' is
    the metadata's and every difference is one of two runs at one step."""
    step = float(row["dt_s"])
    x0 = np.array([n.value for n in job.nuisances], dtype=float)
    _, dt = job.simulate([job.candidate(x0)], step)
    if dt[0] != step:
        sig, _ = job.simulate([job.record], float(dt[0]))
        return sig[0], float(dt[0])
    return ds.signals(np.array([int(row["record_id"])]), channels=channels)[0].astype(float), step


def nuisance_dprime(dataset, fault: str, record_ids: Sequence[int] | None = None, *,
                    snr_db: float = 10.0, generations: int = GENERATIONS,
                    population: int = POPULATION, seed: int = 0, measure: str = "contract",
                    starts: int = 1, probe: str | None = None, other_faults: str = "kept",
                    progress: Callable[[int, int], None] | None = None) -> pd.DataFrame:
    """d' of ``fault`` against the nearest fault-free record over the unknown parameters.

    Parameters
    ----------
    dataset : Dataset or path
        A steady test set made with visibility (a ``rotorfault run`` directory's
        ``data/test``, of the presets or of a machine).
    fault : {"crack", "rub", "looseness"}
    record_ids : sequence of int, optional
        Records to search (default: every good record where ``fault`` is present).
    snr_db : float
        SNR of the noise sigma (dB); d' at another SNR scales by ``10**((snr_db - s) / 20)``.
    generations, population : int
        Size of the search (:func:`search_nuisance`).
    seed : int
        Seed of the search (with each record's id).
    measure : {"contract", "locked"}
        d' as the contract's (:func:`~.visibility.fault_dprime`) or as the shaft-locked one
        (:func:`~.locked_visibility.fault_dprime_locked`), see :func:`search_nuisance`.
    starts : int
        Searches per record: the twin's, plus ``starts - 1`` from the best points of a
        screen over the whole box of ranges (:func:`search_nuisance`; each costs as much as
        the twin's, the screen ``population * (starts - 1)`` simulations more).
    probe : str, optional
        The probe whose x and y d' reads (default: the dataset's first), or two probes joined
        by ``+`` (``"disk+journal"``): d' then reads both planes' x and y, as a model of two
        planes at once does.
    other_faults : {"kept", "searched"}
        ``"kept"``: the candidates hold the record's other faults (their parameters
        searched, their presence known).  ``"searched"`` (presets): every combination of
        the presence of the other faults among rub and looseness is searched too
        (:mod:`.nuisance_structures`; each as costly as the record's own), for a detector
        that knows no label.
    progress : callable, optional
        ``progress(done, total)`` after each record.

    Returns
    -------
    DataFrame, one row per record
        ``record_id``, ``dprime_twin`` (the twin's d': :func:`~.visibility.fault_dprime`,
        or :func:`~.locked_visibility.fault_dprime_locked`, of the metadata on the probe),
        ``dprime_nuisance`` (the smallest found),
        ``n_evaluations`` and ``nuisance_<name>``: each parameter's value in the nearest
        record over its value in the faulty one (a difference for angles, phases and linear
        parameters).  With ``other_faults="searched"`` also ``dprime_as_<structure>`` (the
        smallest d' of each structure, e.g. ``dprime_as_looseness0_rub1``),
        ``nearest_structure`` and ``nearest_<name>``: the absolute values of the parameters
        of a fault the nearest record adds.
    """
    from .dataset import Dataset, load_dataset
    from .nuisance_structures import preset_structures, structure_tag

    ds = dataset if isinstance(dataset, Dataset) else load_dataset(dataset)
    cfg = ds.config
    if cfg.transient is not None:
        raise ValueError("nuisance_dprime takes steady records; this dataset holds run-ups")
    _check_fault(fault)
    if not math.isfinite(snr_db):
        raise ValueError(f"snr_db={snr_db} must be a finite number of dB")
    if int(generations) < 1 or int(population) < 1:
        raise ValueError("generations and population must be >= 1")
    if isinstance(starts, bool) or not isinstance(starts, int | np.integer) or starts < 1:
        raise ValueError(f"starts={starts!r} must be an integer >= 1")
    _energy(measure)
    meta = ds.metadata.set_index("record_id", drop=False)
    col = f"effect_energy_{fault}"
    if col not in meta:
        raise ValueError(f"{ds.path} has no twins: generate it with visibility=True")
    present = meta[meta["good"].astype(bool) & (meta[fault] == 1) & meta[col].notna()]
    ids = present.index.to_numpy() if record_ids is None else np.asarray(record_ids, int)
    missing = [int(r) for r in ids if r not in present.index]
    if missing:
        raise ValueError(f"records {missing[:5]} are not good records with a measured {fault}")
    planes = probe_planes(ds.probes, probe)
    channels = tuple(f"{p}_{axis}" for p in planes for axis in ("x", "y"))
    machine = isinstance(cfg, MachineGenerationConfig)
    if other_faults not in OTHER_FAULTS:
        raise ValueError(f"other_faults={other_faults!r}; valid: {', '.join(OTHER_FAULTS)}")
    if other_faults == "searched" and machine:
        raise ValueError("other_faults='searched' is implemented for the presets' test sets "
                         "(a machine's stator and pedestal come from its description)")
    make_job = _machine_job if machine else _preset_job
    rows = []
    for done, rid in enumerate(ids, 1):
        row = meta.loc[int(rid)]
        job = make_job(ds, cfg, row, fault, planes)
        target, step = _target(ds, job, row, channels)
        power = np.array([float(row[f"signal_power_{c}"]) for c in channels])
        own, *others = preset_structures(job.record, fault) if not machine else [{}]
        structures: list[dict[str, int] | None] = [None]     # None: the record's own
        if other_faults == "searched":
            structures += others
        out: dict[str, Any] = {"record_id": int(rid)}
        best, n_total = None, 0
        for k, switches in enumerate(structures):
            jb = job if switches is None else _preset_job(ds, cfg, row, fault, planes,
                                                          switches)

            def simulate(X, jb=jb, step=step):
                return jb.simulate([jb.candidate(x) for x in X], step)[0]

            key = [seed, int(rid)] + ([] if switches is None else [k])
            d_first, d_min, x_best, n_eval = search_nuisance(
                target, simulate, jb.nuisances, fs=ds.fs, speed_hz=jb.speed_hz,
                noise_var=noise_sigma(power, snr_db) ** 2, generations=generations,
                population=population, rng=np.random.default_rng(np.random.SeedSequence(key)),
                measure=measure, starts=int(starts))
            n_total += n_eval
            if switches is None:
                out["dprime_twin"] = d_first
            tag = structure_tag(own if switches is None else switches)
            if other_faults == "searched":
                out[f"dprime_as_{tag}"] = d_min
            if best is None or d_min < best[0]:
                best = (d_min, jb, x_best, tag)
        d_min, jb, x_best, tag = best
        out.update(dprime_nuisance=d_min, n_evaluations=n_total)
        if other_faults == "searched":
            out["nearest_structure"] = tag
        for n, v in zip(jb.nuisances, x_best):
            if n.name in jb.added:                  # a fault the nearest record adds
                out[f"nearest_{n.name}"] = math.exp(v) if n.log else float(v)
            else:
                out[f"nuisance_{n.name}"] = math.exp(v - n.value) if n.log else v - n.value
        rows.append(out)
        if progress is not None:
            progress(done, len(ids))
    return pd.DataFrame(rows)
