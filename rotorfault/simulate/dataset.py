"""Labelled datasets on disk: resumable generation and memory-mapped reading.

Layout of a dataset directory::

    dataset.json              format version, resolved config and its fingerprint, channels, fs
    shards/shard-00000.npy    float32 signals, shape (n_in_shard, n_channels, n_samples)
    shards/shard-00000.parquet  metadata rows of the shard (written after its signals)
    metadata.parquet          one row per record (written when every shard is done)

Every file is written to a temporary name and renamed into place, so an interrupted run never
leaves a half-written shard; a shard counts as done when its metadata file exists.  Re-running
``generate`` on the directory completes the missing shards; since every record is computed from
its own seed, the result is identical to an uninterrupted run.
"""

from __future__ import annotations

import json
import math
import shutil
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import __version__
from .._files import atomic_write
from . import model as m
from .build import parameter_row
from .config import GenerationConfig
from .labels import FAULT_LABELS, LABELS, PRESET_PROBES, class_id, class_name
from .machine_sampling import MachineGenerationConfig, generate_machine_shard
from .noise import add_measurement_noise, noise_rng
from .records import CHANNELS, keyphasor_signal, simulate_records
from .sampling import inactive_faults, sample_scenario
from .visibility import fault_effects

FORMAT_VERSION = 1
INFO_FILE = "dataset.json"
METADATA_FILE = "metadata.parquet"


class DatasetError(ValueError):
    """A dataset directory is missing, incomplete, or was made with another config."""


def _write_json(path: Path, obj: Any) -> None:
    atomic_write(path, lambda p: p.write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n"),
                 fsync=True)


def _shard_paths(root: Path, shard: int) -> tuple[Path, Path]:
    base = root / "shards" / f"shard-{shard:05d}"
    return base.with_suffix(".npy"), base.with_suffix(".parquet")


def _rank(facts: dict[str, Any], inactive: list[str]) -> int:
    return 2 if facts["status"] == "ok" and not inactive else (1 if facts["status"] == "ok" else 0)


def _metadata_row(cfg: GenerationConfig, scen, facts, inactive, shard, row) -> dict[str, Any]:
    rec = scen.record
    labels = {k: int(v) for k, v in scen.labels.items()}
    for name in inactive:
        labels[name] = 0
    cid = class_id(labels)
    p = parameter_row(rec)
    row_out: dict[str, Any] = {
        "record_id": scen.record_id, "shard": shard, "row": row,
        **labels, "class_id": cid, "class_name": class_name(cid),
        "target_class_id": scen.target_class,
        "status": facts["status"], "good": facts["status"] == "ok",
        "relabelled": ",".join(inactive), "attempts": scen.attempt + 1,
        "dataset_seed": cfg.seed, "record_seed": scen.record_seed,
        "speed_rpm": rec["omega"] * 60 / (2 * math.pi), "speed_hz": rec["omega"] / (2 * math.pi),
        "stator_present": bool(rec["rub"]), "housing_free": bool(rec["looseness"]),
        "fluid_added_mass_kg": p[m.FL_MA], "fluid_damping_ns_m": p[m.FL_CF],
        "fluid_buoyancy_n": p[m.FL_BUOY], "crack_dk_xi_rel": p[m.CK_XI] / p[m.K0],
        "crack_dk_eta_rel": p[m.CK_ETA] / p[m.K0],
    }
    for key, value in rec.items():
        if key not in ("rub", "looseness", "fluid"):
            row_out[key] = value
    row_out.update(facts)
    row_out.update({k: v for k, v in scen.info.items()})
    row_out["first_critical_rpm"] = scen.info["first_critical_rad_s"] * 60 / (2 * math.pi)
    return row_out


def best_attempts(cfg: GenerationConfig, ids: list[int],
                  simulate: Callable[[list[Any]], tuple[Any, list[dict[str, Any]]]],
                  sample: Callable[..., Any] | None = None
                  ) -> dict[int, tuple[int, Any, dict, list[str], np.ndarray]]:
    """Draw, simulate and redraw the records ``ids`` (the attempt loop of
    :func:`generate_shard`, shared with transient datasets).

    Parameters
    ----------
    cfg : GenerationConfig
        Config of the scenarios (``max_attempts``).
    ids : list of int
        Record ids.
    simulate : callable
        ``simulate(scenarios) -> (signals, facts)``: one signal array and one facts mapping
        (``status``, ``contact_fraction``, ``liftoff_fraction``) per scenario.
    sample : callable, optional
        ``sample(record_id, attempt, rub_shrink, lift_boost) -> Scenario`` (default
        :func:`~rotorfault.simulate.sampling.sample_scenario` of ``cfg``).

    Returns
    -------
    dict
        ``record_id -> (rank, scenario, facts, inactive faults, signals)`` of its best attempt.
    """
    if sample is None:
        def sample(rid, attempt, shrink, boost):
            return sample_scenario(cfg, rid, attempt, shrink, boost)
    best: dict[int, tuple[int, Any, dict, list[str], np.ndarray]] = {}
    pending = list(ids)
    shrink = dict.fromkeys(ids, 0)
    boost = dict.fromkeys(ids, 0)
    for attempt in range(cfg.max_attempts):
        if not pending:
            break
        scenarios = [sample(rid, attempt, shrink[rid], boost[rid]) for rid in pending]
        sim_signals, sim_facts = simulate(scenarios)
        still = []
        for k, scen in enumerate(scenarios):
            facts = sim_facts[k]
            inactive = (inactive_faults(scen.labels, {**scen.info, **facts})
                        if facts["status"] == "ok" else [])
            rank = _rank(facts, inactive)
            if scen.record_id not in best or rank > best[scen.record_id][0]:
                best[scen.record_id] = (rank, scen, facts, inactive, sim_signals[k])
            hopeless = set(filter(None, scen.info["precheck_failed"].split(","))) | (
                {"unbalance"} if scen.info["unbalance_unreachable"] else set())
            if rank < 2 and not (rank == 1 and set(inactive) <= hopeless):
                still.append(scen.record_id)
            if scen.labels["rub"]:
                shrink[scen.record_id] += (1 if "rub" in inactive else
                                           -1 if facts["status"] == "dry_whip" else 0)
            if "looseness" in inactive and "looseness" not in hopeless:
                boost[scen.record_id] += 1
        pending = still
    return best


def generate_shard(cfg: GenerationConfig, shard: int, visibility: bool = False
                   ) -> tuple[np.ndarray, pd.DataFrame]:
    """Simulate one shard: signals of shape ``(n, n_channels, n_samples)`` (float32; NaN for
    flagged records) and its metadata rows.

    ``visibility``: also simulate each record's twins with one present fault removed and add
    the fault-effect columns of :func:`~rotorfault.simulate.visibility.fault_effects` to the
    metadata (test sets: it costs one more simulation per present crack, rub or looseness).

    Each record is redrawn up to ``cfg.max_attempts`` times while it is flagged or one of its
    labelled faults is not physically active (no rub contact, no housing lift-off), in the
    same preset, speed band and rotor (:func:`~rotorfault.simulate.sampling.sample_scenario`);
    the best attempt is kept (active and ok > ok with the inactive labels cleared > flagged).
    A record is not redrawn for faults that no pre-check draw of its attempt could make
    active in its band (``precheck_failed``, ``unbalance_unreachable``): they stay cleared.
    Every attempt depends only on the record's own seed and earlier attempts, never on its
    shard neighbours.
    """
    if isinstance(cfg, MachineGenerationConfig):
        return generate_machine_shard(cfg, shard, visibility=visibility)
    if cfg.transient is not None:
        from .transient_dataset import generate_transient_shard

        return generate_transient_shard(cfg, shard, visibility=visibility)
    start = shard * cfg.shard_size
    ids = list(range(start, min(start + cfg.shard_size, cfg.n_records)))

    def simulate(scenarios):
        sim = simulate_records([s.record for s in scenarios], fs=cfg.fs_hz,
                               duration_s=cfg.duration_s)
        return sim.signals, sim.facts

    best = best_attempts(cfg, ids, simulate)
    n_samples = int(round(cfg.duration_s * cfg.fs_hz))
    signals = np.empty((len(ids), len(CHANNELS), n_samples), dtype=np.float32)
    rows = []
    for row, rid in enumerate(ids):
        _, scen, facts, inactive, sig = best[rid]
        signals[row] = sig
        rows.append(_metadata_row(cfg, scen, facts, inactive, shard, row))
    frame = pd.DataFrame(rows)
    if visibility:
        kept = [best[rid] for rid in ids]
        effects = fault_effects(
            [b[1].record for b in kept],
            [{k: 0 if k in b[3] else int(v) for k, v in b[1].labels.items()} for b in kept],
            [b[2] for b in kept], np.stack([b[4] for b in kept]), fs=cfg.fs_hz,
            duration_s=cfg.duration_s)
        frame = pd.concat([frame, effects.set_axis(frame.index)], axis=1)
    return signals, frame


def _info(cfg: GenerationConfig | MachineGenerationConfig, visibility: bool = False
          ) -> dict[str, Any]:
    machine = isinstance(cfg, MachineGenerationConfig)
    if machine:
        probes = [p.name for p in cfg.machine.probes]
        channels = [f"{name}_{c}" for name in probes for c in "xy"]
        fault_labels = [n for n in cfg.labels if n != "fluid"]
    else:
        probes, channels, fault_labels = list(PRESET_PROBES), list(CHANNELS), list(FAULT_LABELS)
    return {
        "format_version": FORMAT_VERSION, "rotorfault_version": __version__,
        "name": cfg.name, "fingerprint": cfg.fingerprint(), "config": cfg.to_dict(),
        "kind": "machine" if machine else "preset",
        "machine": cfg.machine.name if machine else None,
        "probes": probes, "fault_labels": fault_labels,
        "fs_hz": cfg.fs_hz if machine else cfg.sample_rate,
        "n_samples": int(round(cfg.duration_s * cfg.fs_hz)) if machine else cfg.n_samples,
        "channels": channels, "units": "m", "dtype": "float32",
        "n_records": cfg.n_records, "shard_size": cfg.shard_size,
        "n_shards": math.ceil(cfg.n_records / cfg.shard_size),
        "frame": "bearing centre line, X horizontal, Y up; static sag included",
        "visibility": bool(visibility),
        **({"transient": cfg.to_dict()["transient"]}
           if not machine and cfg.transient is not None else {}),
    }


def generate_dataset(out: str | Path, config: GenerationConfig, *,
                     progress: Callable[[int, int, int], None] | None = None,
                     overwrite: bool = False, executor: Any = None,
                     visibility: bool = False) -> Dataset:
    """Generate (or complete) a labelled dataset directory.

    Parameters
    ----------
    out : path
        Dataset directory (created if missing).  If it holds a dataset made with the same
        config, only the missing shards are computed.
    config : GenerationConfig
    progress : callable, optional
        ``progress(records_done, records_total, records_flagged)`` after each shard.
    overwrite : bool
        Replace a dataset made with a different config instead of refusing.
    executor : optional
        Anything with ``submit(fn, *args)`` returning a future with ``result()``: a
        ``concurrent.futures`` pool or a Dask ``distributed.Client``.  The missing shards are
        computed there (:func:`generate_shard`) and written here as they arrive, in shard
        order; each record depends only on its own seed, so the data are bit-identical to a
        local run.  Default: in this process (the integrator uses every core).
    visibility : bool
        Also measure each present fault's effect from its one-fault-removed twin (metadata
        columns of :func:`~rotorfault.simulate.visibility.fault_effects`, from which
        :func:`~rotorfault.simulate.visibility.fault_dprime` gives d' at any SNR).  For
        test sets: it adds a simulation per present crack, rub or looseness.  A dataset
        made without it counts as another dataset (``overwrite`` to remake it).

    Returns
    -------
    Dataset
    """
    root = Path(out)
    cfg = config
    info = _info(cfg, visibility)
    info_path = root / INFO_FILE
    if info_path.exists():
        try:
            old = json.loads(info_path.read_text())
        except json.JSONDecodeError:
            raise DatasetError(f"{info_path} is corrupt; pass --overwrite to start again") from None
        same = (old.get("fingerprint") == info["fingerprint"]
                and old.get("rotorfault_version") == info["rotorfault_version"]
                and bool(old.get("visibility", False)) == info["visibility"])
        if not same:
            if not overwrite:
                what = ("a different config" if old.get("fingerprint") != info["fingerprint"]
                        else f"rotorfault {old.get('rotorfault_version')}"
                        if old.get("rotorfault_version") != info["rotorfault_version"]
                        else "fault visibility " + ("on" if old.get("visibility") else "off"))
                raise DatasetError(f"{root} holds a dataset made with {what}; choose another "
                                   "--out or pass --overwrite")
            shutil.rmtree(root / "shards", ignore_errors=True)
            (root / METADATA_FILE).unlink(missing_ok=True)
    elif root.exists() and not root.is_dir():
        raise DatasetError(f"{root} exists and is not a directory")
    elif root.exists() and any(root.iterdir()) and not overwrite:
        raise DatasetError(f"{root} exists and is not a rotorfault dataset; choose an empty "
                           "or new directory")
    (root / "shards").mkdir(parents=True, exist_ok=True)
    _write_json(info_path, info)
    n_shards = info["n_shards"]
    missing = [k for k in range(n_shards) if not all(p.exists() for p in _shard_paths(root, k))]
    extra = {"visibility": True} if visibility else {}
    futures = ({k: executor.submit(generate_shard, cfg, k, **extra) for k in missing}
               if executor is not None else {})
    done = flagged = 0
    frames = []
    for shard in range(n_shards):
        npy, meta = _shard_paths(root, shard)
        if shard not in missing:
            frame = pd.read_parquet(meta)
        else:
            signals, frame = (futures[shard].result() if executor is not None
                              else generate_shard(cfg, shard, **extra))
            atomic_write(npy, lambda p, s=signals: _save_npy(p, s), fsync=True)
            atomic_write(meta, lambda p, f=frame: f.to_parquet(p, index=False), fsync=True)
            futures.pop(shard, None)
        frames.append(frame)
        done += len(frame)
        flagged += int((~frame["good"]).sum())
        if progress is not None:
            progress(done, cfg.n_records, flagged)
    metadata = pd.concat(frames, ignore_index=True)
    atomic_write(root / METADATA_FILE, lambda p: metadata.to_parquet(p, index=False),
                 fsync=True)
    return load_dataset(root)


def _save_npy(path: Path, array: np.ndarray) -> None:
    with open(path, "wb") as fh:
        np.save(fh, array)


@dataclass
class Dataset:
    """A generated dataset, read lazily: metadata in memory, signals memory-mapped per shard.

    Use :func:`load_dataset` to open one.

    Attributes
    ----------
    path : Path
    info : dict
        Contents of ``dataset.json``.
    metadata : pandas.DataFrame
        One row per record, indexed by position = ``record_id``.
    """

    path: Path
    info: dict[str, Any]
    metadata: pd.DataFrame

    def __post_init__(self) -> None:
        self._shards: dict[int, np.ndarray] = {}

    def __len__(self) -> int:
        return len(self.metadata)

    @property
    def fs(self) -> float:
        """Sample rate (Hz)."""
        return float(self.info["fs_hz"])

    @property
    def channels(self) -> tuple[str, ...]:
        return tuple(self.info["channels"])

    @property
    def n_samples(self) -> int:
        return int(self.info["n_samples"])

    @property
    def probes(self) -> tuple[str, ...]:
        """Probe planes with ``<probe>_x``/``<probe>_y`` channels (the presets' ``disk`` and
        ``journal``, or a machine's probes in description order)."""
        return tuple(self.info.get("probes", PRESET_PROBES))

    @property
    def fault_labels(self) -> tuple[str, ...]:
        """Fault labels of this dataset (a machine's: the fault tables it has)."""
        return tuple(self.info.get("fault_labels", FAULT_LABELS))

    @property
    def machine(self) -> str | None:
        """Name of the machine a machine dataset was made of (None for presets)."""
        return self.info.get("machine")

    @property
    def config(self) -> GenerationConfig | MachineGenerationConfig:
        """The generation config, re-validated."""
        raw = self.info["config"]
        return _config_from_dict(raw)

    @property
    def transient(self) -> bool:
        """True for a transient (run-up or coast-down) dataset: use :meth:`speed_hz`."""
        return bool(self.info.get("transient"))

    def speed_hz(self, ids: int | Sequence[int] | np.ndarray) -> np.ndarray:
        """Rotation frequency (Hz) at every sample of records, shape ``(n_ids, n_samples)``:
        a steady record's constant speed, a transient record's speed profile recomputed
        from its metadata (the same bits the integrator ran, :mod:`.speed_profile`)."""
        arr = self._ids(ids)
        meta = self.metadata.iloc[arr]
        out = np.empty((arr.size, self.n_samples))
        if not self.transient:
            out[:] = meta["speed_hz"].to_numpy()[:, None]
            return out
        from .transient_dataset import record_speed

        for k, (_, row) in enumerate(meta.iterrows()):
            out[k] = record_speed(row, self.n_samples, self.fs) / (2 * math.pi)
        return out

    @property
    def good(self) -> np.ndarray:
        """Record ids of the records that are good data (not flagged)."""
        return self.metadata.loc[self.metadata["good"], "record_id"].to_numpy()

    def subset(self, ids) -> Dataset:
        """The same dataset with only the good records among ``ids`` counted as good (a view
        for held-out splits: nothing is copied; record ids are unchanged).

        Examples
        --------
        >>> import pandas as pd
        >>> ds = Dataset(Path("."), {}, pd.DataFrame({"record_id": [0, 1, 2],
        ...                                           "good": [True, False, True]}))
        >>> ds.subset([1, 2]).good.tolist()
        [2]
        """
        keep = np.isin(self.metadata["record_id"].to_numpy(), np.asarray(ids, dtype=int))
        meta = self.metadata.assign(good=self.metadata["good"].to_numpy() & keep)
        view = Dataset(self.path, self.info, meta)
        view._shards = self._shards
        return view

    @property
    def time(self) -> np.ndarray:
        """Sample times (s) from the first kept sample, shape ``(n_samples,)``."""
        return np.arange(self.n_samples) / self.fs

    def _shard(self, shard: int) -> np.ndarray:
        if shard not in self._shards:
            npy, _ = _shard_paths(self.path, shard)
            self._shards[shard] = np.load(npy, mmap_mode="r")
        return self._shards[shard]

    def _ids(self, ids) -> np.ndarray:
        arr = np.atleast_1d(np.asarray(ids))
        if arr.dtype.kind not in "iu":
            raise ValueError("record ids must be integers")
        if arr.size and (arr.min() < 0 or arr.max() >= len(self)):
            raise ValueError(f"record ids must lie in 0..{len(self) - 1}")
        return arr.astype(np.int64)

    def signals(self, ids: int | Sequence[int] | np.ndarray, *, channels=None,
                snr_db: float | Sequence[float] | None = None, runout: float = 0.0,
                allow_flagged: bool = False) -> np.ndarray:
        """Signals of records, optionally with measurement noise.

        Parameters
        ----------
        ids : int or sequence of int
            Record ids.
        channels : sequence of str, optional
            Subset of :attr:`channels` (default: all).
        snr_db : float or sequence of float, optional
            Add white noise at this SNR (one value, or one per record); the noise of a record
            at an SNR is always the same (seeded by dataset seed, record id and SNR).
        runout : float
            Runout amplitude (m), see :func:`~rotorfault.simulate.noise.add_measurement_noise`.
        allow_flagged : bool
            Return flagged records (all NaN) instead of raising.

        Returns
        -------
        signals : ndarray of shape (n_ids, n_channels, n_samples), float64, metres
        """
        arr = self._ids(ids)
        meta = self.metadata.iloc[arr]
        if not allow_flagged and not meta["good"].all():
            bad = meta.loc[~meta["good"], ["record_id", "status"]].head(3).to_dict("records")
            raise ValueError(f"flagged records carry no data: {bad}")
        chan = list(self.channels) if channels is None else list(channels)
        for c in chan:
            if c not in self.channels:
                raise ValueError(f"unknown channel {c!r}; valid: {', '.join(self.channels)}")
        cidx = [self.channels.index(c) for c in chan]
        out = np.empty((arr.size, len(cidx), self.n_samples))
        for k, (shard, row) in enumerate(zip(meta["shard"], meta["row"])):
            out[k] = self._shard(int(shard))[int(row)][cidx]
        if snr_db is not None:
            snrs = np.broadcast_to(np.asarray(snr_db, dtype=float), arr.shape)
            seed = int(self.info["config"]["seed"])
            for k, rid in enumerate(arr):
                full = np.asarray(self._shard(int(meta["shard"].iloc[k]))[
                    int(meta["row"].iloc[k])], dtype=np.float64)
                noisy = add_measurement_noise(full, float(snrs[k]),
                                              noise_rng(seed, int(rid), float(snrs[k])),
                                              runout=runout, speed_hz=meta["speed_hz"].iloc[k],
                                              fs=self.fs)
                out[k] = noisy[cidx]
        return out

    def keyphasor(self, record_id: int) -> np.ndarray:
        """Once-per-revolution keyphasor of a record (see
        :func:`~rotorfault.simulate.records.keyphasor_signal`), shape ``(n_samples,)``."""
        row = self.metadata.iloc[int(self._ids(record_id)[0])]
        if self.transient:
            from .records import keyphasor_from_angle
            from .transient_dataset import record_angle

            return keyphasor_from_angle(record_angle(row, self.n_samples, self.fs))
        return keyphasor_signal(row["omega"], row["t0_s"], self.n_samples, self.fs)

    def iter_batches(self, batch_size: int = 256, *, ids=None, **kwargs
                     ) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """Yield ``(ids, signals)`` in batches (default: all good records); keyword arguments
        go to :meth:`signals`."""
        if batch_size < 1:
            raise ValueError("batch_size must be >= 1")
        todo = self.good if ids is None else self._ids(ids)
        for k in range(0, todo.size, batch_size):
            chunk = todo[k: k + batch_size]
            yield chunk, self.signals(chunk, **kwargs)


def _config_from_dict(raw: dict[str, Any]) -> GenerationConfig:
    """Rebuild a config from its stored JSON form."""
    from .config import Interval, SpeedRule

    if "machine_text" in raw:
        return _machine_config_from_dict(raw)

    def iv(d):
        return Interval(float(d["low"]), float(d["high"]), bool(d["log"]))

    kw = dict(raw)
    for key, value in raw.items():
        if isinstance(value, dict) and set(value) == {"low", "high", "log"}:
            kw[key] = iv(value)
    kw["speed"] = {k: SpeedRule(v["kind"], iv(v["interval"]), tuple(v.get("bands", ())))
                   for k, v in raw["speed"].items()}
    kw["randomise"] = {k: iv(v) for k, v in raw["randomise"].items()}
    kw["presets"] = tuple(raw["presets"])
    kw["liquids"] = tuple(raw["liquids"])
    if raw.get("transient") is not None:
        from .config import TransientConfig

        tr = dict(raw["transient"])
        tr["speed_ratio"] = tuple(float(v) for v in tr["speed_ratio"])
        kw["transient"] = TransientConfig(**tr)
    return GenerationConfig(**kw)


def _machine_config_from_dict(raw: dict[str, Any]) -> MachineGenerationConfig:
    from .machine_file import parse_machine

    machine = parse_machine(raw["machine_text"], source=f"machine {raw['machine_name']!r}")
    fields = {k: (tuple(v) if isinstance(v, list) else v) for k, v in raw.items()
              if k not in ("machine_name", "machine_hash", "machine_text")}
    return MachineGenerationConfig(machine=machine, **fields)


def load_dataset(path: str | Path) -> Dataset:
    """Open a dataset directory made by :func:`generate_dataset`.

    Parameters
    ----------
    path : path
        Dataset directory.

    Returns
    -------
    Dataset
        ``.metadata`` (pandas DataFrame, one row per record), ``.signals(ids, snr_db=...)``,
        ``.iter_batches(...)``, ``.keyphasor(id)``.

    Raises
    ------
    DatasetError
        Not a dataset, an incomplete one (re-run ``generate`` to finish it) or an unknown
        format version.
    """
    root = Path(path)
    info_path = root / INFO_FILE
    if not info_path.exists():
        raise DatasetError(f"{root} is not a rotorfault dataset (no {INFO_FILE})")
    info = json.loads(info_path.read_text())
    if info.get("format_version") != FORMAT_VERSION:
        raise DatasetError(f"{root}: dataset format {info.get('format_version')} is not "
                           f"supported (this rotorfault reads format {FORMAT_VERSION})")
    meta_path = root / METADATA_FILE
    if not meta_path.exists():
        raise DatasetError(f"{root} is incomplete; run `rotorfault generate --out {root}` "
                           "again with the same --config, --n and --seed to finish it")
    for shard in range(int(info["n_shards"])):
        for part in _shard_paths(root, shard):
            if not part.exists():
                raise DatasetError(f"{root} is damaged: {part.name} is missing; re-run "
                                   "`rotorfault generate` with the same config to rebuild it")
    metadata = pd.read_parquet(meta_path)
    return Dataset(path=root, info=info, metadata=metadata)


def summarize(metadata: pd.DataFrame) -> pd.DataFrame:
    """Counts per class (final labels): records, good, flagged and relabelled.

    Parameters
    ----------
    metadata : pandas.DataFrame
        ``Dataset.metadata``.

    Returns
    -------
    table : pandas.DataFrame
        Columns ``class_id, class, records, good, flagged, relabelled``, one row per class
        present.
    """
    rows = []
    for cid, grp in metadata.groupby("class_id"):
        row = {"class_id": int(cid), "class": grp["class_name"].iloc[0], "records": len(grp),
               "good": int(grp["good"].sum()), "flagged": int((~grp["good"]).sum()),
               "relabelled": int((grp["relabelled"] != "").sum())}
        rows.append(row)
    table = pd.DataFrame(rows)
    if not len(table):
        return table
    return table.sort_values("class_id").reset_index(drop=True)


def inactive_summary(metadata: pd.DataFrame) -> pd.DataFrame:
    """Share of each fault's target records that ended physically inactive (label cleared,
    column ``relabelled``), per preset and speed band drawn for: where a fault cannot be made
    active in a band (a housing that lifts only near the critical speed), it shows here.

    Parameters
    ----------
    metadata : pandas.DataFrame
        ``Dataset.metadata`` of a preset dataset.

    Returns
    -------
    table : pandas.DataFrame
        One row per (preset, band) in speed order: ``preset, band, records, good`` and, per
        fault, ``<fault> targets`` (good records drawn with the fault) and ``<fault>
        inactive`` (the share of them left inactive; NaN without targets).

    Examples
    --------
    >>> meta = pd.DataFrame({"preset": ["lab"] * 3, "target_band": ["near"] * 3,
    ...                      "target_class_id": [8, 8, 0], "good": [True] * 3,
    ...                      "relabelled": ["looseness", "", ""]})
    >>> inactive_summary(meta)[["band", "looseness targets", "looseness inactive"]]
       band  looseness targets  looseness inactive
    0  near                  2                 0.5
    """
    from .config import BAND_NAMES, speed_band

    band = (metadata["target_band"] if "target_band" in metadata
            else metadata["speed_ratio"].map(speed_band))
    rows = []
    for (preset, name), grp in metadata.assign(_band=band.to_numpy()).groupby(
            ["preset", "_band"], sort=False):
        good = grp["good"].to_numpy(dtype=bool)
        row: dict[str, Any] = {"preset": preset, "band": name, "records": len(grp),
                               "good": int(good.sum())}
        bits = grp["target_class_id"].to_numpy().astype(int)
        for k, fault in enumerate(FAULT_LABELS):
            wanted = good & ((bits >> k) & 1 == 1)
            cleared = grp["relabelled"].str.split(",").map(lambda v, f=fault: f in v).to_numpy()
            row[f"{fault} targets"] = int(wanted.sum())
            row[f"{fault} inactive"] = (float((cleared & wanted).sum() / wanted.sum())
                                        if wanted.any() else np.nan)
        rows.append(row)
    table = pd.DataFrame(rows)
    if not len(table):
        return table
    order = {n: k for k, n in enumerate(BAND_NAMES)}
    return table.sort_values(["preset", "band"], key=lambda c: c.map(order) if c.name == "band"
                             else c).reset_index(drop=True)


__all__ = ["LABELS", "Dataset", "DatasetError", "generate_dataset", "inactive_summary",
           "load_dataset", "summarize"]
