"""Labelled records of a described machine: scenario sampling, labels and shards.

A :class:`MachineGenerationConfig` says how many records of which machine to make and how
uncertain the description is.  Each record draws from its own stream
``SeedSequence([seed, record_id, attempt])``; its target label combination is balanced over
the machine's labels (the fault tables the description has, and the medium when it has a
liquid).  Labels mean the same on every machine:

- **unbalance** (ISO 21940-11): the record's total unbalance ``sum |m_i e_i|`` exceeds the
  permissible ``U_per = G M / Omega_max`` of the machine's balance grade (healthy records draw
  it below, faulty ones above; the phases and the split between planes are random);
- **crack**: a breathing crack of the drawn depth sits in the drawn element;
- **rub**: the stator is touched (contact fraction > 0);
- **looseness**: the loose pedestal lifts off its base (lift-off fraction > 0);
- **fluid**: the disks the description lets run immersed run in a liquid.

A labelled rub or looseness that turns out inactive, or a flagged record, is redrawn up to
``max_attempts`` times; the best attempt is kept with inactive labels cleared.  Records settle
as the presets' do (:func:`~.machine_records.settle_times`: at least five e-folds of the
slowest linear mode, longer while the Poincare samples still drift).  What the user knows
only roughly is randomised around the description (``shared/machine.md``, "What a user may
not know").  With a ``transient`` section every record is a run-up or coast-down through the
machine's critical instead (:mod:`.machine_transient`).
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from .crack import breathing_law, crack_coupling
from .fe_linear import RPM
from .machine_description import MachineDescription
from .machine_records import MAX_SETTLE_S, simulate_machine_records
from .machine_reduction import MachineRecord, count_modes
from .machine_transient import (
    prerun_speeds,
    ramp_top_speed,
    simulate_machine_ramps,
    transient_row,
)
from .records import WARM_EFOLDS
from .step_plan import PASSBAND_FRACTION
from .transient_config import TransientConfig

#: Decay rate (1/s) a machine's least damped mode needs for a record's start transient to
#: ring down by ``WARM_EFOLDS`` e-folds within the longest settling, ``MAX_SETTLE_S``.
SETTLING_DECAY_RATE = WARM_EFOLDS / MAX_SETTLE_S

#: Window of the rub-free pre-run that places an ``orbit_cut`` stator (s).
PRE_RUN_S = 0.1


@dataclass(frozen=True)
class MachineGenerationConfig:
    """How to generate a labelled dataset of one machine.

    Parameters
    ----------
    machine : MachineDescription
    name : str
        Dataset name.
    seed, n_records, shard_size : int
    balanced : bool
        Every block of ``2**n_labels`` records holds each label combination once.
    max_attempts : int
        Redraws of a record whose labelled fault is inactive or that is flagged.
    duration_s, fs_hz, transient_s : float
        Kept length, sample rate and discarded start of each record.
    bearing_stiffness, bearing_damping, shaft_damping, disk_mass : tuple of float
        Ranges of the factors on the description's values (log-uniform; disk mass uniform).
    assumed_damping : tuple of float
        Range of the modal damping ratio each record gets (log-uniform) when the description
        is too lightly damped to simulate (:func:`needs_assumed_damping`: a real machine's
        damping, which the description leaves out); unused otherwise.
    healthy_unbalance, fault_unbalance : tuple of float
        Total unbalance as a multiple of the permissible ``U_per`` (log-uniform).
    loose_kappa : tuple of float
        Stiffness ratio of a loose pedestal while lifted.
    fluid_swirl : tuple of float
    crack_model : str or tuple of str
        Breathing law of a crack (physics.md 3.3); a tuple: each attempt of a cracked record
        draws one of them (uniformly, after its other draws but the loss factor and the
        coupling, so its other draws are those of a single law), so that a model does not learn
        one law's harmonics as the crack's.
    crack_reference : str
    crack_loss : tuple of float
        Range of the factor on a crack's open stiffness loss (log-uniform; drawn after the law,
        before the coupling; ``lo = hi`` fixes it, drawing nothing): ``(1, 1)`` is the
        straight-front compliance of physics.md 3.4 itself.  A wider range covers cracks whose
        front, or whose simulator, loses less stiffness at the same depth.
    crack_coupling : str or tuple of str
        How an open crack's stiffness loss enters the fixed axes (:data:`.crack.CRACK_COUPLINGS`:
        ``"full"``, the law, or ``"diagonal"``, its cross term dropped as some codes do); a
        tuple: each cracked attempt draws one, after every other draw.
    transient : TransientConfig, optional
        Make every record a run-up or coast-down (:mod:`.machine_transient`) between
        ``speed_ratio`` times the nominal machine's first critical, sampled at its ``fs_hz``
        (``duration_s`` and ``fs_hz`` are then the steady pre-run's only).
    """

    machine: MachineDescription
    name: str = "machine"
    seed: int = 0
    n_records: int = 256
    shard_size: int = 64
    balanced: bool = True
    max_attempts: int = 6
    duration_s: float = 1.0
    fs_hz: float = 10_000.0
    transient_s: float = 0.5
    bearing_stiffness: tuple[float, float] = (0.7, 1.4)
    bearing_damping: tuple[float, float] = (0.5, 2.0)
    shaft_damping: tuple[float, float] = (0.5, 2.0)
    disk_mass: tuple[float, float] = (0.95, 1.05)
    assumed_damping: tuple[float, float] = (0.01, 0.03)
    healthy_unbalance: tuple[float, float] = (0.1, 0.8)
    fault_unbalance: tuple[float, float] = (1.25, 6.0)
    loose_kappa: tuple[float, float] = (0.05, 0.3)
    fluid_swirl: tuple[float, float] = (0.3, 0.5)
    crack_model: str | tuple[str, ...] = "cosine"
    crack_reference: str = "response"
    crack_loss: tuple[float, float] = (1.0, 1.0)
    crack_coupling: str | tuple[str, ...] = "full"
    transient: TransientConfig | None = None
    n_modes: int | None = field(default=None, compare=False)

    @property
    def sample_rate(self) -> float:
        """Sample rate of the stored records (Hz): ``transient.fs_hz`` or ``fs_hz``."""
        return self.transient.fs_hz if self.transient is not None else self.fs_hz

    @property
    def n_samples(self) -> int:
        """Samples per stored record: the ramp's, or ``duration_s * fs_hz``."""
        if self.transient is not None:
            return int(round(self.transient.ramp_s * self.transient.fs_hz))
        return int(round(self.duration_s * self.fs_hz))

    @property
    def labels(self) -> tuple[str, ...]:
        """Labels of this machine: its fault tables, then ``fluid`` if it has a liquid."""
        faults = self.machine.faults
        out = list(faults.labels)
        if faults.fluid is not None and any(m != "air" for m in faults.fluid.media):
            out.append("fluid")
        return tuple(out)

    def to_dict(self) -> dict[str, Any]:
        """Plain-JSON form; the machine is stored as its description text and hash."""
        d = {k: v for k, v in asdict(self).items() if k not in ("machine", "n_modes")}
        if self.transient is None:
            d.pop("transient")          # steady configs keep their fingerprints
        if not needs_assumed_damping(self.machine):
            d.pop("assumed_damping")    # unused: a damped machine keeps its fingerprint
        if tuple(self.crack_loss) == (1.0, 1.0):
            d.pop("crack_loss")         # the nominal crack keeps the fingerprints of before
        if self.crack_coupling == "full":
            d.pop("crack_coupling")     # so does the law's own coupling
        d["machine_name"] = self.machine.name
        d["machine_hash"] = self.machine.source_hash
        d["machine_text"] = self.machine.source_text
        return json.loads(json.dumps(d))

    def fingerprint(self) -> str:
        """SHA-256 of the canonical JSON form."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    if lo == hi:
        return float(lo)
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def _draw_span(rng: np.random.Generator, span: tuple[float, float], log: bool = False) -> float:
    lo, hi = span
    return _log_uniform(rng, lo, hi) if log else float(rng.uniform(lo, hi)) if lo < hi else lo


def target_labels(cfg: MachineGenerationConfig, record_id: int) -> dict[str, int]:
    """Label combination record ``record_id`` is drawn for (balanced in blocks)."""
    n = len(cfg.labels)
    n_classes = 2**n
    if cfg.balanced:
        block, slot = divmod(record_id, n_classes)
        order = np.random.default_rng(np.random.SeedSequence([cfg.seed, 1 << 40, block]))
        cid = int(order.permutation(n_classes)[slot])
    else:
        cid = int(np.random.default_rng(np.random.SeedSequence(
            [cfg.seed, 1 << 40, record_id])).integers(n_classes))
    return {name: (cid >> k) & 1 for k, name in enumerate(cfg.labels)}


@dataclass
class MachineScenario:
    """One sampled record of a machine and its target labels."""

    record_id: int
    attempt: int
    labels: dict[str, int]
    record: MachineRecord
    info: dict[str, Any]


def sample_machine_scenario(cfg: MachineGenerationConfig, record_id: int, attempt: int = 0
                            ) -> MachineScenario:
    """Draw record ``record_id`` (attempt ``attempt``) of the config's machine.

    The rub clearance of an ``orbit_cut`` stator is set later, from a rub-free pre-run
    (:func:`place_stators`); here ``info["rub_orbit_cut"]`` holds the drawn cut.
    """
    if record_id < 0 or attempt < 0:
        raise ValueError("record_id and attempt must be >= 0")
    m = cfg.machine
    rng = np.random.default_rng(np.random.SeedSequence([cfg.seed, record_id, attempt]))
    labels = target_labels(cfg, record_id)
    lo, hi = m.operation.speed_rpm
    rpm = float(rng.uniform(lo, hi)) if lo < hi else lo    # drawn always: streams aligned
    if cfg.transient is not None:
        rpm = ramp_top_speed(cfg) * RPM                      # a ramp's top speed
    u_per = m.permissible_unbalance()
    ratio = _log_uniform(rng, *(cfg.fault_unbalance if labels.get("unbalance")
                                else cfg.healthy_unbalance))
    disk_names = [d.name for d in m.disks]
    planes = (m.faults.unbalance.planes if m.faults.unbalance is not None
              else tuple(disk_names))
    share = rng.dirichlet(np.ones(len(planes)))
    unbalance = [0.0] * len(disk_names)
    for name, s in zip(planes, share):
        unbalance[disk_names.index(name)] = float(ratio * u_per * s)
    phases = tuple(float(v) for v in rng.uniform(0.0, 2 * math.pi, len(disk_names)))
    rec: dict[str, Any] = dict(
        omega=rpm * 2 * math.pi / 60.0, unbalance=tuple(unbalance), unbalance_phase=phases,
        bearing_stiffness_scale=_log_uniform(rng, *cfg.bearing_stiffness),
        bearing_damping_scale=_log_uniform(rng, *cfg.bearing_damping),
        shaft_damping_scale=_log_uniform(rng, *cfg.shaft_damping),
        disk_mass_scale=tuple(float(v) for v in rng.uniform(*cfg.disk_mass, len(disk_names))),
        crack_model=breathing_law(cfg.crack_model),
        crack_reference=cfg.crack_reference, crack_coupling=crack_coupling(cfg.crack_coupling))
    info: dict[str, Any] = {"unbalance_ratio": ratio, "rub_orbit_cut": float("nan")}
    f = m.faults
    if labels.get("crack"):
        rec.update(crack_depth=_draw_span(rng, f.crack.depth),
                   crack_position=_draw_span(rng, f.crack.position),
                   crack_angle=float(rng.uniform(0.0, 2 * math.pi)))
    if labels.get("rub"):
        rec.update(rub_stiffness=_draw_span(rng, f.rub.stiffness, log=True),
                   rub_friction=_draw_span(rng, f.rub.friction))
        if f.rub.clearance is not None:
            rec["rub_clearance"] = _draw_span(rng, f.rub.clearance)
        else:
            info["rub_orbit_cut"] = _draw_span(rng, f.rub.orbit_cut)
            rec["rub_clearance"] = 1.0          # placeholder until the pre-run places it
    if labels.get("looseness"):
        rec.update(loose_gap=_draw_span(rng, f.looseness.gap, log=True),
                   loose_kappa=_draw_span(rng, cfg.loose_kappa))
    if labels.get("fluid"):
        liquids = [x for x in f.fluid.media if x != "air"]
        rec.update(medium=liquids[int(rng.integers(len(liquids)))],
                   fluid_swirl=_draw_span(rng, cfg.fluid_swirl))
    if needs_assumed_damping(m):        # drawn last: the other draws stay those of before
        rec["modal_damping"] = _log_uniform(rng, *cfg.assumed_damping)
    if labels.get("crack") and not isinstance(cfg.crack_model, str):   # the crack's own, last
        rec["crack_model"] = breathing_law(cfg.crack_model, rng)
    if labels.get("crack") and tuple(cfg.crack_loss) != (1.0, 1.0):      # then the loss
        rec["crack_loss_scale"] = _log_uniform(rng, *cfg.crack_loss)    # (lo = hi: fixed)
    if labels.get("crack") and not isinstance(cfg.crack_coupling, str):    # after the loss
        rec["crack_coupling"] = crack_coupling(cfg.crack_coupling, rng)
    info["speed_rpm"] = rpm
    return MachineScenario(record_id, attempt, labels, MachineRecord(**rec), info)


def place_stators(cfg: MachineGenerationConfig, scenarios: list[MachineScenario],
                  n_modes: int) -> None:
    """Set the clearance of every ``orbit_cut`` stator from a rub-free pre-run of its record:
    ``clearance = r_max - cut (r_max - r_min)`` with ``r`` the rub node's distance from the
    bearing centre line over the pre-run window (in place).  A run-up's record is pre-run at
    the speeds of :func:`~.machine_transient.prerun_speeds` (the top and around the critical
    it passes) and the largest orbit places the stator: placed from the top speed alone, a
    stator would be struck through the resonance (dry whip)."""
    todo = [s for s in scenarios if not math.isnan(s.info["rub_orbit_cut"])]
    if not todo:
        return
    speeds = prerun_speeds(cfg) if cfg.transient is not None else None
    free = [replace(s.record, rub_clearance=None) for s in todo]
    if speeds is not None:
        free = [replace(r, omega=w) for r in free for w in speeds]
    # the 10X line of the fastest record (a ramp's top may lie above the operating speeds)
    top = max(r.omega for r in free) / (2 * math.pi)
    fs = max(cfg.fs_hz, float(math.ceil(10.0 * top / PASSBAND_FRACTION)))
    res = simulate_machine_records(cfg.machine, free, fs=fs, duration_s=PRE_RUN_S,
                                   transient_s=cfg.transient_s, n_modes=n_modes,
                                   outputs="rub")
    per = 1 if speeds is None else len(speeds)
    for k, s in enumerate(todo):
        r = np.hypot(res.signals[k * per: (k + 1) * per, 0], res.signals[k * per: (k + 1) * per, 1])
        if not np.all(np.isfinite(r)):
            continue
        widest = int(np.argmax(r.max(axis=-1)))
        r_max, r_min = float(r[widest].max()), float(r[widest].min())
        cut = s.info["rub_orbit_cut"]
        s.record = replace(s.record, rub_clearance=max(r_max - cut * (r_max - r_min), 1e-7))
        s.info.update(rub_free_r_max_m=r_max, rub_free_r_min_m=r_min)


def active_machine_labels(labels: dict[str, int], facts: dict[str, Any]) -> dict[str, int]:
    """Labels that are physically active: rub needs contact, looseness lift-off."""
    out = dict(labels)
    if labels.get("rub") and not facts["contact_fraction"] > 0.0:
        out["rub"] = 0
    if labels.get("looseness") and not facts["liftoff_fraction"] > 0.0:
        out["looseness"] = 0
    return out


def _simulate(cfg: MachineGenerationConfig, scenarios: list[MachineScenario], n_modes: int):
    if cfg.transient is not None:
        return simulate_machine_ramps(cfg, [s.record for s in scenarios], n_modes)
    res = simulate_machine_records(cfg.machine, [s.record for s in scenarios], fs=cfg.fs_hz,
                                   duration_s=cfg.duration_s, transient_s=cfg.transient_s,
                                   n_modes=n_modes)
    return res.signals, list(res.facts), res.channels


def generate_machine_shard(cfg: MachineGenerationConfig, shard: int,
                           visibility: bool = False) -> tuple[np.ndarray, pd.DataFrame]:
    """Simulate shard ``shard``: float32 probe signals ``(n, 2 n_probes, n_samples)`` (NaN for
    flagged records) and one metadata row per record.

    ``visibility``: also simulate each record's twins with one present fault removed and add
    the fault-effect columns of
    :func:`~rotorfault.simulate.machine_visibility.machine_fault_effects` (test sets)."""
    n_modes = cfg.n_modes or count_modes(cfg.machine)
    start = shard * cfg.shard_size
    ids = list(range(start, min(start + cfg.shard_size, cfg.n_records)))
    best: dict[int, tuple[int, MachineScenario, dict, list[str], np.ndarray]] = {}
    pending = list(ids)
    for attempt in range(cfg.max_attempts):
        if not pending:
            break
        scenarios = [sample_machine_scenario(cfg, rid, attempt) for rid in pending]
        place_stators(cfg, scenarios, n_modes)
        signals, facts, _ = _simulate(cfg, scenarios, n_modes)
        still = []
        for k, scen in enumerate(scenarios):
            ok = facts[k]["status"] == "ok"
            act = active_machine_labels(scen.labels, facts[k]) if ok else scen.labels
            inactive = [n for n in scen.labels if scen.labels[n] and not act[n]] if ok else []
            rank = 2 if ok and not inactive else (1 if ok else 0)
            if scen.record_id not in best or rank > best[scen.record_id][0]:
                best[scen.record_id] = (rank, scen, facts[k], inactive, signals[k])
            if rank < 2:
                still.append(scen.record_id)
        pending = still
    out = np.empty((len(ids), 2 * len(cfg.machine.probes), cfg.n_samples), dtype=np.float32)
    rows = []
    for row, rid in enumerate(ids):
        _, scen, facts, inactive, sig = best[rid]
        out[row] = sig
        rows.append(_metadata_row(cfg, scen, facts, inactive, shard, row))
    frame = pd.DataFrame(rows)
    if visibility:
        from .machine_visibility import machine_fault_effects, machine_run_up_fault_effects

        kept = [best[rid] for rid in ids]
        args = (cfg.machine, [k[1].record for k in kept],
                [{n: 0 if n in k[3] else int(v) for n, v in k[1].labels.items()} for k in kept],
                [k[2] for k in kept], np.stack([k[4] for k in kept]))
        if cfg.transient is not None:
            effects = machine_run_up_fault_effects(*args, cfg=cfg, n_modes=n_modes)
        else:
            effects = machine_fault_effects(*args, fs=cfg.fs_hz, duration_s=cfg.duration_s,
                                            n_modes=n_modes)
        frame = pd.concat([frame, effects.set_axis(frame.index)], axis=1)
    return out, frame


def machine_class(cfg: MachineGenerationConfig, labels: dict[str, int]) -> dict[str, Any]:
    """``class_id`` (a bit per label of ``cfg.labels``) and ``class_name`` of labels."""
    cid = sum(int(labels[n]) << k for k, n in enumerate(cfg.labels))
    faults = [n for n in cfg.labels if n != "fluid" and labels[n]]
    name = ("+".join(faults) or "healthy") + ("/fluid" if labels.get("fluid") else "/dry")
    return {"class_id": cid, "class_name": name}


def machine_fault_columns(rec: MachineRecord) -> dict[str, Any]:
    """The metadata columns a machine record's faults set (NaN or "" where a fault is
    absent)."""
    cracked = rec.crack_depth > 0
    return {
        "crack_depth": rec.crack_depth,
        "crack_position_m": rec.crack_position if cracked else float("nan"),
        "crack_model": rec.crack_model if cracked else "",
        "crack_loss_scale": rec.crack_loss_scale if cracked else float("nan"),
        "crack_coupling": rec.crack_coupling if cracked else "",
        "rub_clearance_m": rec.rub_clearance if rec.rub_clearance is not None else float("nan"),
        "rub_stiffness": rec.rub_stiffness if rec.rub_clearance is not None else float("nan"),
        "loose_gap_m": rec.loose_gap if rec.loose_gap is not None else float("nan")}


def machine_record_from_row(cfg: MachineGenerationConfig, row: pd.Series) -> MachineRecord:
    """The record of a metadata row, drawn again from its stream (the attempt kept is the
    one whose speed the row holds) with the stator where the generator placed it."""
    for attempt in range(cfg.max_attempts):
        scen = sample_machine_scenario(cfg, int(row["record_id"]), attempt)
        if math.isclose(scen.info["speed_rpm"], float(row["speed_rpm"]), rel_tol=1e-12):
            rec = scen.record
            if rec.rub_clearance is not None:
                rec = replace(rec, rub_clearance=float(row["rub_clearance_m"]))
            return rec
    raise ValueError(f"record {int(row['record_id'])}: no attempt of its stream matches "
                     "its metadata (was the dataset made with another version?)")


def _metadata_row(cfg: MachineGenerationConfig, scen: MachineScenario, facts: dict[str, Any],
                  inactive: list[str], shard: int, row: int) -> dict[str, Any]:
    labels = {k: 0 if k in inactive else int(v) for k, v in scen.labels.items()}
    rec = scen.record
    faults = machine_fault_columns(rec)
    out: dict[str, Any] = {
        "record_id": scen.record_id, "shard": shard, "row": row, **labels,
        **machine_class(cfg, labels), "status": facts["status"],
        "good": facts["status"] == "ok", "relabelled": ",".join(inactive),
        "fluid": labels.get("fluid", 0),          # the medium is context even without a label
        "attempts": scen.attempt + 1, "dataset_seed": cfg.seed, "machine": cfg.machine.name,
        "speed_rpm": rec.omega * 60 / (2 * math.pi), "speed_hz": rec.omega / (2 * math.pi),
        "unbalance_total_kg_m": float(sum(rec.unbalance)),
        "unbalance_ratio": scen.info["unbalance_ratio"],
        "medium": rec.medium,
        **{k: faults[k] for k in ("crack_depth", "crack_position_m", "crack_model",
                                  "crack_loss_scale", "crack_coupling", "rub_clearance_m")},
        "rub_orbit_cut": scen.info["rub_orbit_cut"],
        "rub_stiffness": faults["rub_stiffness"], "loose_gap_m": faults["loose_gap_m"],
        "bearing_stiffness_scale": rec.bearing_stiffness_scale,
        "bearing_damping_scale": rec.bearing_damping_scale,
        "shaft_damping_scale": rec.shaft_damping_scale,
        "modal_damping": rec.modal_damping,
    }
    crit = first_critical_rpm(cfg.machine)
    out.update(preset=cfg.machine.name, first_critical_rpm=crit,
               speed_ratio=out["speed_rpm"] / crit if crit > 0 else float("nan"))
    if cfg.transient is not None:
        out.update(transient_row(cfg))
    out.update(facts)
    return out


@functools.lru_cache(maxsize=16)
def _nominal_slowest_mode(machine: MachineDescription):  # noqa: ANN202  (a SlowestMode)
    from .machine_analysis import slowest_mode_over_operation

    return slowest_mode_over_operation(machine)


def needs_assumed_damping(machine: MachineDescription) -> bool:
    """Whether the nominal machine's least damped mode decays too slowly over its operating
    speeds for a record's start transient to ring down (``WARM_EFOLDS`` e-folds within
    ``MAX_SETTLE_S``): such a description leaves out the damping every real machine has,
    and a run gives each record a modal damping ratio from ``assumed_damping``."""
    return _nominal_slowest_mode(machine).decay_rate < SETTLING_DECAY_RATE


#: The modal damping ratio one simulated record of such a machine gets (``simulate
#: --machine``): the geometric middle of the default ``assumed_damping`` range.
ASSUMED_DAMPING_RATIO = math.sqrt(MachineGenerationConfig.assumed_damping[0]
                                  * MachineGenerationConfig.assumed_damping[1])


def assumed_damping_note(machine: MachineDescription, assumed: str) -> str | None:
    """The one-line note printed when damping is assumed for ``machine`` (None when the
    description's own damping is used); ``assumed`` says what is assumed."""
    if not needs_assumed_damping(machine):
        return None
    mode = _nominal_slowest_mode(machine)
    return (f"note: machine {machine.name!r} is too lightly damped to simulate as "
            f"described: mode {mode.mode} ({mode.frequency / (2 * math.pi):.2f} Hz at "
            f"{mode.speed * 60 / (2 * math.pi):.0f} rpm) has {mode.damping_ratio:.2%} of "
            f"critical damping and decays at {mode.decay_rate:.3g} 1/s, under the "
            f"{SETTLING_DECAY_RATE:.2g} 1/s a record's start needs to ring down in "
            f"{MAX_SETTLE_S:g} s; {assumed}. Give the bearings damping (cxx, cyy) or "
            "[shaft_damping] to use your own.")


def run_damping_note(cfg: MachineGenerationConfig) -> str | None:
    """:func:`assumed_damping_note` of a dataset's config (``run`` / ``generate``)."""
    lo, hi = cfg.assumed_damping
    return assumed_damping_note(cfg.machine, f"each record gets a modal damping ratio of "
                                f"{lo:.1%}-{hi:.1%} (generate.uncertainty.assumed_damping)")


@functools.lru_cache(maxsize=16)
def first_critical_rpm(machine: MachineDescription) -> float:
    """First critical speed (rpm) of the nominal machine (NaN if none up to 3 times the top
    operating speed)."""
    from .fe_linear import critical_speeds
    from .fe_rotor import build_fe_rotor

    top = 3.0 * machine.operation.speed_rpm[1] / RPM
    with threadpool_limits(limits=1, user_api="blas"):
        crits = critical_speeds(build_fe_rotor(machine), top, n_modes=4, n_grid=40)
    return crits[0].rpm if crits else float("nan")


__all__ = ["MachineGenerationConfig", "MachineScenario", "active_machine_labels",
           "assumed_damping_note", "generate_machine_shard", "needs_assumed_damping",
           "place_stators", "run_damping_note", "sample_machine_scenario", "target_labels"]
