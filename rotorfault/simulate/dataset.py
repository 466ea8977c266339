"""Labelled datasets on disk: resumable generation (reading is :mod:`.dataset_store`, whose
:class:`Dataset` and :func:`load_dataset` are also importable from here).

Layout of a dataset directory (:mod:`.dataset_store`)::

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
import re
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import __version__
from .._files import atomic_write
from .config import GenerationConfig
from .dataset_store import (
    FORMAT_VERSION,
    INFO_FILE,
    METADATA_FILE,
    Dataset,
    DatasetError,
    _shard_paths,
    load_dataset,
)
from .labels import FAULT_LABELS, LABELS, PRESET_PROBES, class_id, class_name
from .machine_sampling import MachineGenerationConfig, generate_machine_shard
from .records import CHANNELS, simulate_records
from .sampling import inactive_faults, sample_scenario
from .training_twins import (
    TWIN_OF,
    TWIN_REMOVED,
    n_twin_shards,
    record_columns,
    simulate_machine_twin_shard,
    simulate_twin_shard,
    twin_jobs,
)
from .visibility import VISIBILITY_VERSION, fault_effects


def _write_json(path: Path, obj: Any) -> None:
    atomic_write(path, lambda p: p.write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n"),
                 fsync=True)


def _rank(facts: dict[str, Any], inactive: list[str]) -> int:
    return 2 if facts["status"] == "ok" and not inactive else (1 if facts["status"] == "ok" else 0)


def _metadata_row(cfg: GenerationConfig, scen, facts, inactive, shard, row) -> dict[str, Any]:
    rec = scen.record
    labels = {k: int(v) for k, v in scen.labels.items()}
    for name in inactive:
        labels[name] = 0
    cid = class_id(labels)
    row_out: dict[str, Any] = {
        "record_id": scen.record_id, "shard": shard, "row": row,
        **labels, "class_id": cid, "class_name": class_name(cid),
        "target_class_id": scen.target_class,
        "status": facts["status"], "good": facts["status"] == "ok",
        "relabelled": ",".join(inactive), "attempts": scen.attempt + 1,
        "dataset_seed": cfg.seed, "record_seed": scen.record_seed,
        "speed_rpm": rec["omega"] * 60 / (2 * math.pi), "speed_hz": rec["omega"] / (2 * math.pi),
    }
    row_out.update(record_columns(rec))
    row_out.update(facts)
    row_out.update({k: v for k, v in scen.info.items()})
    row_out["first_critical_rpm"] = scen.info["first_critical_rad_s"] * 60 / (2 * math.pi)
    return row_out


def best_attempts(cfg: GenerationConfig, ids: list[int],
                  simulate: Callable[[list[Any]], tuple[Any, list[dict[str, Any]]]],
                  sample: Callable[..., Any] | None = None, first: list[Any] | None = None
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
    first : list, optional
        The first attempt's scenarios of ``ids``, already drawn (``sample(rid, 0, 0, 0)``
        for each, in order: :func:`first_scenarios`).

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
        scenarios = (list(first) if attempt == 0 and first is not None else
                     [sample(rid, attempt, shrink[rid], boost[rid]) for rid in pending])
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


def shard_ids(cfg: GenerationConfig | MachineGenerationConfig, shard: int) -> list[int]:
    """Record ids of shard ``shard``."""
    start = shard * cfg.shard_size
    return list(range(start, min(start + cfg.shard_size, cfg.n_records)))


def first_scenarios(cfg: GenerationConfig, shard: int) -> list[Any] | None:
    """The first attempt's scenarios of a steady preset shard (what :func:`generate_shard`
    draws first), or None for the configs whose shards draw otherwise (transient, machine).
    Drawn ahead in a thread while the previous shard integrates (:func:`generate_dataset`):
    the draw is pure Python, the kernel releases the GIL."""
    if not _draws_ahead(cfg):
        return None
    return [sample_scenario(cfg, rid, 0) for rid in shard_ids(cfg, shard)]


def _draws_ahead(cfg: GenerationConfig | MachineGenerationConfig) -> bool:
    return not isinstance(cfg, MachineGenerationConfig) and cfg.transient is None


def generate_shard(cfg: GenerationConfig, shard: int, visibility: bool = False,
                   first: list[Any] | None = None) -> tuple[np.ndarray, pd.DataFrame]:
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
    shard neighbours.  ``first``: the shard's :func:`first_scenarios`, when drawn ahead.
    """
    if isinstance(cfg, MachineGenerationConfig):
        return generate_machine_shard(cfg, shard, visibility=visibility)
    if cfg.transient is not None:
        from .transient_dataset import generate_transient_shard

        return generate_transient_shard(cfg, shard, visibility=visibility)
    ids = shard_ids(cfg, shard)

    def simulate(scenarios):
        sim = simulate_records([s.record for s in scenarios], fs=cfg.fs_hz,
                               duration_s=cfg.duration_s)
        return sim.signals, sim.facts

    best = best_attempts(cfg, ids, simulate, first=first)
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


def _info(cfg: GenerationConfig | MachineGenerationConfig, visibility: bool = False,
          twins: bool = False) -> dict[str, Any]:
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
        "fs_hz": cfg.sample_rate, "n_samples": cfg.n_samples,
        "channels": channels, "units": "m", "dtype": "float32",
        "n_records": cfg.n_records, "shard_size": cfg.shard_size,
        "n_shards": math.ceil(cfg.n_records / cfg.shard_size),
        "frame": "bearing centre line, X horizontal, Y up; static sag included",
        "visibility": bool(visibility),
        "visibility_version": VISIBILITY_VERSION if visibility else None,
        **({"twins": True} if twins else {}),
        **({"transient": cfg.to_dict()["transient"]} if cfg.transient is not None else {}),
    }


def generate_dataset(out: str | Path, config: GenerationConfig, *,
                     progress: Callable[[int, int, int], None] | None = None,
                     overwrite: bool = False, executor: Any = None,
                     visibility: bool = False, twins: bool = False) -> Dataset:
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
    twins : bool
        Also add each good record's one-fault-removed twins as records of their own
        (``progress`` then counts the twins from 0 after the drawn records;
        :mod:`~rotorfault.simulate.training_twins`: record ids from ``n_records``, shards
        after the drawn ones, ``twin_of`` and ``twin_removed`` in the metadata): training
        sets of the presets and of machines.  A simulation more per present crack, rub or
        looseness (in
        this process, after the drawn shards, also with an ``executor``).  Over a dataset
        made without them, the drawn shards are kept and the twins added; over one made with
        them, ``twins=False`` needs ``overwrite`` and deletes only the twin shards.

    Returns
    -------
    Dataset
    """
    root = Path(out)
    cfg = config
    if not isinstance(twins, bool):
        raise ValueError(f"twins must be True or False, got {twins!r}")
    if twins and cfg.transient is not None:
        raise ValueError("training twins are made for steady records; this config describes "
                         "run-ups")
    info = _info(cfg, visibility, twins)
    info_path = root / INFO_FILE
    if info_path.exists():
        try:
            old = json.loads(info_path.read_text())
        except json.JSONDecodeError:
            raise DatasetError(f"{info_path} is corrupt; pass --overwrite to start again") from None
        same_drawn = (old.get("fingerprint") == info["fingerprint"]
                      and old.get("rotorfault_version") == info["rotorfault_version"]
                      and bool(old.get("visibility", False)) == info["visibility"]
                      and old.get("visibility_version") == info["visibility_version"])
        had_twins = bool(old.get("twins", False))
        if same_drawn and had_twins != twins:
            # The drawn records do not depend on the twins: keep their shards.  Adding twins
            # loses nothing; dropping them deletes the twin shards, so it needs ``overwrite``.
            if had_twins and not overwrite:
                raise DatasetError(f"{root} holds a dataset made with training twins on; "
                                   "choose another --out or pass --overwrite (the drawn "
                                   "records are kept, the twins deleted)")
            _remove_twin_shards(root, int(info["n_shards"]))
            (root / METADATA_FILE).unlink(missing_ok=True)
        elif not same_drawn:
            if not overwrite:
                what = ("a different config" if old.get("fingerprint") != info["fingerprint"]
                        else f"rotorfault {old.get('rotorfault_version')}"
                        if old.get("rotorfault_version") != info["rotorfault_version"]
                        else "fault visibility " + ("off" if not old.get("visibility") else
                                                    f"version {old.get('visibility_version')}"
                                                    if info["visibility"] else "on"))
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
    ahead = _DrawAhead(cfg, missing if executor is None else [])
    try:
        for shard in range(n_shards):
            npy, meta = _shard_paths(root, shard)
            if shard not in missing:
                frame = pd.read_parquet(meta)
            else:
                signals, frame = (futures[shard].result() if executor is not None
                                  else generate_shard(cfg, shard, first=ahead.take(shard),
                                                      **extra))
                atomic_write(npy, lambda p, s=signals: _save_npy(p, s), fsync=True)
                atomic_write(meta, lambda p, f=frame: f.to_parquet(p, index=False), fsync=True)
                futures.pop(shard, None)
            frames.append(frame)
            done += len(frame)
            flagged += int((~frame["good"]).sum())
            if progress is not None:
                progress(done, cfg.n_records, flagged)
    finally:
        ahead.close()
    metadata = pd.concat(frames, ignore_index=True)
    if twins:
        metadata = _add_twins(root, cfg, info, metadata, progress)
    atomic_write(root / METADATA_FILE, lambda p: metadata.to_parquet(p, index=False),
                 fsync=True)
    return load_dataset(root)


def _remove_twin_shards(root: Path, n_drawn_shards: int) -> None:
    """Delete the shards after the drawn ones (the training twins'), keeping the drawn."""
    for path in sorted((root / "shards").glob("shard-*")):
        name = re.fullmatch(r"shard-(\d+)\.(npy|parquet)", path.name)
        if name is not None and int(name.group(1)) >= n_drawn_shards:
            path.unlink()


def _add_twins(root: Path, cfg: GenerationConfig, info: dict[str, Any],
               metadata: pd.DataFrame, progress) -> pd.DataFrame:
    """Simulate (or read back) the twin shards after the drawn ones, record the count in the
    info file, and return the metadata of drawn records and twins together."""
    jobs = twin_jobs(metadata)
    n = n_twin_shards(len(jobs), cfg.shard_size)
    first_shard = int(info["n_shards"])
    frames = [metadata.assign(**{TWIN_OF: -1, TWIN_REMOVED: ""})]
    flagged = int((~metadata["good"]).sum())
    for k in range(n):
        shard = first_shard + k
        npy, meta = _shard_paths(root, shard)
        chunk = jobs[k * cfg.shard_size:(k + 1) * cfg.shard_size]
        if npy.exists() and meta.exists():
            frame = pd.read_parquet(meta)
        else:
            first = cfg.n_records + k * cfg.shard_size
            signals, frame = (
                simulate_machine_twin_shard(cfg, metadata, chunk, first_id=first, shard=shard)
                if isinstance(cfg, MachineGenerationConfig) else
                simulate_twin_shard(metadata, chunk, first_id=first, shard=shard,
                                    fs=cfg.fs_hz, duration_s=cfg.duration_s))
            atomic_write(npy, lambda p, s=signals: _save_npy(p, s), fsync=True)
            atomic_write(meta, lambda p, f=frame: f.to_parquet(p, index=False), fsync=True)
        frames.append(frame)
        flagged += int((~frame["good"]).sum())
        if progress is not None:                     # the twins' own count: a new phase
            progress(k * cfg.shard_size + len(chunk), len(jobs), flagged)
    _write_json(root / INFO_FILE, {**info, "n_twins": len(jobs), "n_twin_shards": n})
    return pd.concat(frames, ignore_index=True)


class _DrawAhead:
    """Draws the first attempt of the next missing shard in one background thread while the
    current one integrates (:func:`first_scenarios`; same scenarios, same bits)."""

    def __init__(self, cfg: GenerationConfig | MachineGenerationConfig, shards: list[int]):
        self._cfg = cfg
        self._queue = list(shards) if _draws_ahead(cfg) else []
        self._pool = None
        self._pending: dict[int, Any] = {}
        if self._queue:
            from concurrent.futures import ThreadPoolExecutor

            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="draw-ahead")
            self._submit()

    def _submit(self) -> None:
        if self._queue and self._pool is not None:
            shard = self._queue.pop(0)
            self._pending[shard] = self._pool.submit(first_scenarios, self._cfg, shard)

    def take(self, shard: int) -> list[Any] | None:
        """The shard's first scenarios (None: not drawn ahead), and start the next draw."""
        fut = self._pending.pop(shard, None)
        self._submit()
        return None if fut is None else fut.result()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)


def _save_npy(path: Path, array: np.ndarray) -> None:
    with open(path, "wb") as fh:
        np.save(fh, array)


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


def _relabelled_without(relabelled: pd.Series, fault: str) -> np.ndarray:
    """Records whose ``relabelled`` list (comma-separated) names ``fault``: drawn with it, the
    fault never became physically active, so the label was cleared."""
    return relabelled.fillna("").str.split(",").map(lambda names: fault in names).to_numpy(
        dtype=bool)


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
            cleared = _relabelled_without(grp["relabelled"], fault)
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


def fault_activity(metadata: pd.DataFrame) -> pd.DataFrame:
    """How many good records drawn with each fault ended with it physically active.

    A record drawn with a fault that never became active (no rub contact, no housing
    lift-off) is labelled without it (column ``relabelled``): a dataset may hold far fewer
    records of a fault than were drawn, on a machine whose housing seldom lifts for example.

    Parameters
    ----------
    metadata : pandas.DataFrame
        ``Dataset.metadata`` (presets or machine).

    Returns
    -------
    table : pandas.DataFrame
        One row per fault label of the metadata: ``fault``, ``targets`` (good records drawn
        with it), ``active`` (good records labelled with it) and ``active_share``
        (``active / targets``, NaN without targets).

    Examples
    --------
    >>> meta = pd.DataFrame({"good": [True] * 4, "unbalance": [1, 0, 0, 0],
    ...                      "crack": [0, 0, 0, 0], "rub": [1, 1, 0, 0],
    ...                      "looseness": [1, 0, 0, 0],
    ...                      "relabelled": ["", "looseness", "looseness", "rub,looseness"]})
    >>> fault_activity(meta)[["fault", "targets", "active"]].values.tolist()[2:]
    [['rub', 3, 2], ['looseness', 4, 1]]
    """
    missing = [c for c in ("good", "relabelled") if c not in metadata]
    if missing:
        raise ValueError(f"metadata lacks {', '.join(missing)}: not a dataset's metadata")
    good = metadata[metadata["good"].to_numpy(dtype=bool)]
    rows = []
    for fault in (f for f in FAULT_LABELS if f in good):
        active = good[fault].to_numpy().astype(int) == 1
        targets = active | _relabelled_without(good["relabelled"], fault)
        n = int(targets.sum())
        rows.append({"fault": fault, "targets": n, "active": int(active.sum()),
                     "active_share": float(active.sum() / n) if n else np.nan})
    return pd.DataFrame(rows, columns=["fault", "targets", "active", "active_share"])


__all__ = ["LABELS", "Dataset", "DatasetError", "fault_activity", "generate_dataset",
           "inactive_summary", "load_dataset", "summarize"]
