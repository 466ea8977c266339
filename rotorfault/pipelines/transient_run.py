"""The transient step of ``rotorfault run`` (a ``[transient]`` section in the run config):
run-up datasets, the transient model and its evaluation beside the steady model.

Writes, in the run directory::

    data/transient_train/  data/transient_test/   transient datasets (own seeds)
    features/transient_train.parquet               training features (each record at its SNR)
    model_transient/                               the transient model (card kind "transient")
    eval/transient.json                            its scores on the transient test set
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from .._files import atomic_write
from ..models.persistence import load, save
from ..models.transient_training import (
    TRANSIENT_KIND,
    evaluate_transient_model,
    train_transient_model,
    transient_training_table,
)
from ..simulate.dataset import generate_dataset, load_dataset
from ..simulate.visibility import VISIBILITY_VERSION
from .run_config import RunConfig

#: Probe plane the transient model of a preset run reads (a machine run's reads the probe its
#: headline steady model is evaluated on: the first probe unless ``features.probe`` names one).
TRANSIENT_PROBE = "disk"
#: Version of the transient features (bump when :mod:`~rotorfault.features.transient`
#: changes its columns: existing run directories recompute the transient features).
TRANSIENT_FEATURES_VERSION = 6   # 2: the matched 2X statistic, SNR copies and a clean copy;
#                                  3: its phasors fitted on the raw samples;
#                                  4: the critical a run passes (run_critical);
#                                  5: a quadratic drift of 1X and 2X in its blocks;
#                                  6: the matched 2X of a run without a critical
#: SNR (dB) the report compares the transient and steady models at (the issue's 10 dB goal).
COMPARE_SNR = "10"


def _per_label(report: dict) -> dict[str, dict[str, float]]:
    return {row["label"]: {k: float(row[k]) for k in ("accuracy", "recall",
                                                       "false_alarm_rate", "f1", "roc_auc",
                                                       "recall_at_5pct_fa", "support")}
            for row in report["per_label"].to_dict("records")}


def _tables(report: dict) -> dict[str, Any]:
    acc = {str(g): {lab: float(v) for lab, v in row.items()}
           for g, row in report["label_accuracy_by_snr_db"].iterrows()}
    out = {"n": int(report["n"]), "exact_match": float(report["exact_match"]),
           "hamming_loss": float(report["hamming_loss"]), "per_label": _per_label(report),
           "label_accuracy_by_snr": acc}
    if "visibility" in report:
        out["visibility"] = report["visibility"]
    return out


def run_transient(cfg: RunConfig, root: Path, cache: Any, *, executor: Any = None,
                  bar: Callable[[int, str], Any] | None = None,
                  steady: dict | None = None) -> dict[str, Any]:
    """Generate the transient datasets, train and evaluate the transient model.

    Parameters
    ----------
    cfg : RunConfig
        With ``transient`` and ``transient_test`` generation configs.
    root : Path
        Run directory.
    cache : StepCache
        The run's step cache (:class:`~rotorfault.pipelines.run.StepCache`).
    executor : optional
        Where to simulate the shards.
    bar : callable, optional
        ``bar(total, label)`` -> progress callback (or None).
    steady : dict, optional
        The steady feature model's evaluation tables (``eval/feature.json``), to report
        beside the transient model's.

    Returns
    -------
    section : dict
        The ``transient`` section of ``metrics.json``: datasets, the transient model's
        per-label scores (all SNRs, and at 10 dB where evaluated), the steady model's
        per-label scores on its own test set (the same fault mix) and ``model`` (its path).
    """
    if cfg.transient is None or cfg.transient_test is None:
        raise ValueError("the run config has no [transient] section")
    from .run import _eval_probe, _is_machine, _machine_card, _single_plane

    probe = _single_plane(_eval_probe(cfg)) if _is_machine(cfg) else TRANSIENT_PROBE
    keys: dict[str, str] = {}
    datasets = {}
    for split, gcfg in (("train", cfg.transient), ("test", cfg.transient_test)):
        path = root / "data" / f"transient_{split}"

        def gen(gcfg=gcfg, path=path, split=split) -> None:
            generate_dataset(path, gcfg, overwrite=True, executor=executor,
                             progress=bar(gcfg.n_records, f"generate transient {split}")
                             if bar else None,
                             visibility=split == "test")   # run-up twins: test set only

        inputs = (gcfg.fingerprint() if split == "train"
                  else [gcfg.fingerprint(), {"visibility": VISIBILITY_VERSION}])
        keys[split] = cache.run(f"generate_transient_{split}", inputs,
                                [path / "metadata.parquet"], gen)
        datasets[split] = load_dataset(path)
    train, test = datasets["train"], datasets["test"]
    if len(train.good) < 10 or len(test.good) < 1:
        raise ValueError(f"too few good transient records (train {len(train.good)}, test "
                         f"{len(test.good)}); enlarge transient.n_records / "
                         "transient.test_n_records")
    feat_path = root / "features" / "transient_train.parquet"

    def feats() -> None:
        table = transient_training_table(train, snr_range=cfg.train_snr_db, seed=cfg.seed,
                                         probe=probe)
        feat_path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(feat_path, lambda tmp: table.to_parquet(tmp, index=False))

    keys["features"] = cache.run("features_transient",
                                 [keys["train"], cfg.section("features"),
                                  {"transient_features": TRANSIENT_FEATURES_VERSION}],
                                 [feat_path], feats)
    mdir = root / "model_transient"

    def fit() -> None:
        model, info = train_transient_model(train, features=pd.read_parquet(feat_path),
                                            seed=cfg.seed, probe=probe,
                                            **cfg.feature_params)
        info["snr_range"] = list(cfg.train_snr_db) if cfg.train_snr_db else None
        info.update(_machine_card(cfg))        # a machine run's: the machine and its probes
        save(model, mdir, data_fingerprint=info["data_fingerprint"],
             extra={"kind": TRANSIENT_KIND, "trained_on": info})

    keys["train"] = cache.run("train_transient", [keys["features"], cfg.section("transient")],
                              [mdir / "card.json"], fit)
    eval_path = root / "eval" / "transient.json"

    def evaluate() -> None:
        report = evaluate_transient_model(load(mdir), test, snrs=list(cfg.eval_snr_db),
                                          probe=probe)
        tables = _tables(report)
        if any(s is not None and f"{s:g}" == COMPARE_SNR for s in cfg.eval_snr_db):
            at = evaluate_transient_model(load(mdir), test, snrs=[float(COMPARE_SNR)],
                                          probe=probe)
            tables["per_label_at_compare_snr"] = _per_label(at)
        from .run import _atomic_json  # strict JSON (NaN -> null), atomically
        from .run_tables import json_clean

        eval_path.parent.mkdir(parents=True, exist_ok=True)
        _atomic_json(eval_path, json_clean(tables))

    cache.run("evaluate_transient", [keys["train"], keys["test"], cfg.section("evaluate")],
              [eval_path], evaluate)
    tables = json.loads(eval_path.read_text())
    tr = cfg.transient.transient
    meta = train.metadata[train.metadata["good"]]
    return {
        "model": str(mdir), "probe": probe,
        "profile": tr.profile, "speed_ratio": list(tr.speed_ratio), "ramp_s": tr.ramp_s,
        "fs_hz": tr.fs_hz, "presets": (list(cfg.transient.presets) if not _is_machine(cfg)
                                     else [cfg.transient.machine.name]),
        "n_train": int(len(train.good)), "n_test": int(len(test.good)),
        "train_seed": cfg.transient.seed, "test_seed": cfg.transient_test.seed,
        "start_ratio_min": float(meta["profile_ratio_low"].min()),
        "compare_snr_db": COMPARE_SNR,
        "transient_model": tables,
        "steady_model": ({"per_label": steady.get("per_label"),
                          "label_accuracy_by_snr": steady.get("label_accuracy_by_snr")}
                         if steady else None),
    }


__all__ = ["run_transient"]
