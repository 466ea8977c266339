"""The on-disk dataset: its layout, opening one, and reading its records.

Layout of a dataset directory::

    dataset.json              format version, resolved config and its fingerprint, channels, fs
    shards/shard-00000.npy    float32 signals, shape (n_in_shard, n_channels, n_samples)
    shards/shard-00000.parquet  metadata rows of the shard (written after its signals)
    metadata.parquet          one row per record (written when every shard is done)

:func:`load_dataset` opens a directory made by
:func:`~rotorfault.simulate.dataset.generate_dataset` and returns a :class:`Dataset`: metadata
in memory, signals memory-mapped per shard, noise and runout added reproducibly on read.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .config import GenerationConfig
from .labels import FAULT_LABELS, PRESET_PROBES
from .machine_sampling import MachineGenerationConfig
from .noise import add_measurement_noise, noise_rng
from .records import keyphasor_signal

FORMAT_VERSION = 1
INFO_FILE = "dataset.json"
METADATA_FILE = "metadata.parquet"


class DatasetError(ValueError):
    """A dataset directory is missing, incomplete, or was made with another config."""


def _shard_paths(root: Path, shard: int) -> tuple[Path, Path]:
    base = root / "shards" / f"shard-{shard:05d}"
    return base.with_suffix(".npy"), base.with_suffix(".parquet")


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
    if isinstance(raw.get("crack_model"), list):            # several laws, drawn per record
        kw["crack_model"] = tuple(raw["crack_model"])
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
    if fields.get("transient") is not None:
        from .transient_config import TransientConfig

        tr = dict(fields["transient"])
        tr["speed_ratio"] = tuple(float(v) for v in tr["speed_ratio"])
        fields["transient"] = TransientConfig(**tr)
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
    for shard in range(int(info["n_shards"]) + int(info.get("n_twin_shards", 0))):
        for part in _shard_paths(root, shard):
            if not part.exists():
                raise DatasetError(f"{root} is damaged: {part.name} is missing; re-run "
                                   "`rotorfault generate` with the same config to rebuild it")
    metadata = pd.read_parquet(meta_path)
    return Dataset(path=root, info=info, metadata=metadata)


__all__ = ["FORMAT_VERSION", "INFO_FILE", "METADATA_FILE", "Dataset", "DatasetError",
           "load_dataset"]
