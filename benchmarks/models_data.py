"""Data of ``bench_models.py``: the generated train and test sets, their metadata with the
derived columns the tables group by, feature tables and models, all cached under the work
directory (generation resumes; a feature table or model is made again only when its dataset
or its key changed)."""

from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path

import numpy as np
import pandas as pd
from models_report import CACHE_LOG, Report

from rotorfault.features.dataset import PRESET_PLANE_PAIR, dataset_features, probe_pair
from rotorfault.models import ModelFileError, load, read_card, save
from rotorfault.pipelines.run_config import load_run_config
from rotorfault.simulate.config import SPEED_BANDS
from rotorfault.simulate.dataset import Dataset, generate_dataset, inactive_summary
from rotorfault.simulate.labels import FAULT_LABELS
from rotorfault.simulate.training_twins import is_twin

#: Test conditions: SNR in dB, None = clean.
SNRS = (0.0, 5.0, 10.0, 20.0, 30.0, 40.0, None)
#: Training SNR range (dB), drawn uniformly per record.
TRAIN_SNR = (0.0, 40.0)
DENOISE = "universal"
#: The design of ``rotorfault run``'s feature model (built-in default run config).
RUN = load_run_config(None)
#: The two planes the run's model reads at once (the benchmark's main feature models).
PAIR = RUN.probe if probe_pair(RUN.probe) else PRESET_PLANE_PAIR


def atomic_parquet(frame: pd.DataFrame, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    frame.to_parquet(tmp, index=False)
    os.replace(tmp, path)


def make_dataset(work: Path, role: str, n: int, seed: int, *, visibility: bool = False,
                 twins: bool = False) -> Dataset:
    """The built-in default run's generation config (its ``[generate]`` for the training
    sets, its ``[test]`` for the test set: the scenarios ``rotorfault run`` draws) at ``n``
    records and ``seed``; ``visibility``: also the one-fault-removed twins (fault d', for
    test sets; a dataset of its own, in its own directory); ``twins``: also each good
    record's training twins as records of the set (``[train] twins``, as the run's training
    set).  Until stop 39 the benchmark drew from the simulation stage's built-in generation
    config instead (10 kHz records, rotor factors k0 0.8-1.25, m2 0.85-1.2, c2 0.7-1.5, the
    supports fixed), narrower than the run's."""
    base = RUN.test if role == "test" else RUN.generation
    path = work / "data" / (f"{role}-n{n}-seed{seed}" + ("-twins" if visibility else "")
                            + ("-training-twins" if twins else "") + "-run")
    cfg = dataclasses.replace(base, n_records=n, seed=seed)
    CACHE_LOG.append((path / "metadata.parquet").exists())
    t0 = time.perf_counter()
    last = [0.0]

    def progress(done: int, total: int, flagged: int) -> None:
        now = time.perf_counter() - t0
        if done == total or now - last[0] > 30:
            last[0] = now
            rate = done / max(now, 1e-9)
            print(f"  {role}: {done}/{total} records ({flagged} flagged), {now:.0f} s, "
                  f"{rate:.1f} records/s incl. resumed shards", flush=True)

    # the work dir is the benchmark's cache: a dataset an older rotorfault made (or one of
    # another visibility version) is made again, a matching one resumes
    return generate_dataset(path, cfg, progress=progress, visibility=visibility, twins=twins,
                            overwrite=True)


def good_meta(ds: Dataset) -> pd.DataFrame:
    meta = ds.metadata.set_index("record_id", drop=False).loc[ds.good]
    ratio = meta["speed_ratio"].to_numpy()
    meta["speed_band"] = np.select([(ratio >= lo) & (ratio < hi) for lo, hi, _ in SPEED_BANDS],
                                   [name for _, _, name in SPEED_BANDS], default="?")
    meta["medium"] = np.where(meta["fluid"] == 1, "immersed", "dry")
    meta["loose_gap_um"] = meta["loose_gap"] * 1e6
    # peak stator contact force (stiffness x peak penetration) over the unbalance force
    meta["rub_force_ratio"] = (meta["rub_stiffness"] * meta["max_penetration_m"]
                               / (meta["m2"] * meta["unbalance_e"] * meta["omega"] ** 2))
    return meta


def drawn_meta(meta: pd.DataFrame) -> pd.DataFrame:
    """The rows of the drawn records of a metadata table (``Dataset.metadata`` or
    :func:`good_meta`'s), the training twins left out."""
    return meta[~is_twin(meta.reset_index(drop=True), meta["record_id"].to_numpy())]


def data_summary(ds: Dataset, role: str) -> dict:
    m = drawn_meta(ds.metadata)
    good = m[m["good"]]
    row = {"set": role, "seed": int(ds.info["config"]["seed"]), "records": len(m),
           "good": len(good), "flagged": int((~m["good"]).sum()),
           "training twins": int(len(ds.metadata) - len(m))}
    for lab in FAULT_LABELS:
        row[f"{lab} share"] = float(good[lab].mean())
        row[f"{lab} cleared"] = int(m["relabelled"].str.contains(lab).sum())
    row["immersed share"] = float(good["fluid"].mean())
    row["lab share"] = float((good["preset"] == "lab").mean())
    return row


def data_tables(rep: Report, train: Dataset, test: Dataset, tr_meta: pd.DataFrame) -> None:
    """The "Data" section: both sets' summaries, the train set's label shares and inactive
    faults by preset and speed band (``tr_meta``: its good drawn records)."""
    rep.heading("Data")
    rep.table(pd.DataFrame([data_summary(train, "train"), data_summary(test, "test")]),
              note="records: the drawn records (shares among the good ones); training "
                   "twins: each good drawn record once more per present crack, rub and "
                   "looseness with only that fault removed, which the feature models and the "
                   "CNN train on beside them as the run's do; cleared: labelled fault never "
                   "became physically active in max_attempts draws, so the generator cleared "
                   "the label (column `relabelled`).")
    rows = []
    for (preset, band), g in tr_meta.groupby(["preset", "speed_band"]):
        rows.append({"preset": preset, "speed band": band, "records": len(g),
                     **{f"{lab} share": float(g[lab].mean()) for lab in FAULT_LABELS},
                     "median speed ratio": float(g["speed_ratio"].median())})
    rep.table(pd.DataFrame(rows), "train set: label shares by preset and speed band",
              note="final labels (after clearing faults that never became physically active). "
                   "The generator draws preset, speed band and label combination together "
                   "(balanced inside every preset and band) and redraws only inside the band, "
                   "so the shares differ from 0.5 only where a fault could not be made "
                   "active there (next table).")
    rep.table(inactive_summary(drawn_meta(train.metadata)),
              "train set: share of each fault's target records left inactive, by preset and "
              "speed band drawn for", note=(
                  "targets: good records drawn with the fault; inactive: share of them whose "
                  "fault never became physically active in the band (no rub contact, no "
                  "housing lift-off, or a fault-grade unbalance above the eccentricity cap), "
                  "so its label was cleared."))


def flagged_table(rep: Report, train: Dataset, test: Dataset) -> None:
    flags = pd.concat([train.metadata.assign(set="train"), test.metadata.assign(set="test")])
    flags = flags[~flags["good"]].groupby(["set", "status"]).size()
    if len(flags):
        rep.table(flags.rename("records").reset_index(), "flagged records by status")


def features(work: Path, ds: Dataset, tag: str, snr, denoise=None, probe: str = "disk"
             ) -> pd.DataFrame:
    """Feature table of the good records (cached per dataset fingerprint and condition)."""
    plane = "" if probe == "disk" else f"-{probe}"
    path = (work / "features"
            / f"{ds.path.name}-{ds.info['fingerprint'][:12]}-{tag}{plane}.parquet")
    if path.exists():
        feats = pd.read_parquet(path)
        if np.array_equal(feats["record_id"].to_numpy(), ds.good):
            CACHE_LOG.append(True)
            return feats
    CACHE_LOG.append(False)
    feats = dataset_features(ds, snr_db=snr, denoise=denoise, probe=probe)
    atomic_parquet(feats, path)
    return feats


def design(meta: pd.DataFrame, feats: pd.DataFrame, columns=None):
    """Model input (features + the medium, as training does) and labels."""
    m = meta.loc[feats["record_id"].to_numpy()]
    X = feats.drop(columns=["record_id", "snr_db"]).assign(
        fluid=m["fluid"].to_numpy().astype(float))
    if columns is not None:
        X = X[list(columns)]
    return X, m[list(FAULT_LABELS)].to_numpy().astype(int)


def cached_model(work: Path, name: str, key: str, fit):
    """Load the model saved under ``name`` if it was made with ``key``, else fit and save it.
    Returns (model, training seconds, cached?, card extra)."""
    path = work / "models" / name
    if (path / "card.json").exists():
        try:
            card = read_card(path)
            if card.get("bench_key") == key:
                CACHE_LOG.append(True)
                return load(path), float(card.get("train_s", np.nan)), True, card
        except ModelFileError as exc:
            print(f"  {name}: cached model not usable ({exc}); refitting", flush=True)
    CACHE_LOG.append(False)
    t = time.perf_counter()
    model, extra = fit()
    dt = time.perf_counter() - t
    extra = {**extra, "bench_key": key, "train_s": dt}
    save(model, path, extra=extra)
    return model, dt, False, extra
