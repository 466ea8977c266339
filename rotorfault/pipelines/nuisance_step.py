"""The optional nuisance step of ``rotorfault run`` (``[evaluate.nuisance]`` with
``records > 0``): for a few test records per fault, d' against the nearest fault-free record
over the parameters a detector does not know
(:func:`~rotorfault.simulate.nuisance_dprime`), beside the headline feature model's recall.

Writes, in the run directory::

    eval/nuisance.parquet   one row per searched record: d' both ways, the nearest record's
                            parameter offsets, the model's decision
    eval/nuisance.json      the summary that goes into metrics.json (``visibility_nuisance``)

Costly (``generations * population * starts`` simulations per record, plus the screen's, and
twice or four times that with ``other_faults = "searched"``; the defaults take 23-29 s per 1 s
lab-rig record on two cores), so off by default.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .._files import atomic_write
from ..features.dataset import dataset_features
from ..models.nuisance_summary import VISIBLE_DPRIME, nuisance_summary
from ..models.persistence import load
from ..models.training import feature_design
from ..simulate.dataset import Dataset
from ..simulate.nuisance_visibility import nuisance_dprime
from ..simulate.visibility import VISIBILITY_FAULTS


def searched_records(meta: pd.DataFrame, fault: str, n: int, seed: int) -> np.ndarray:
    """Up to ``n`` good test records whose ``fault`` has a measured twin, drawn without
    replacement (seeded) and sorted by id; all of them when there are fewer."""
    col = f"effect_energy_{fault}"
    if fault not in meta or col not in meta:
        return np.array([], dtype=int)
    ok = meta["good"].astype(bool) & (meta[fault] == 1) & meta[col].notna()
    ids = np.sort(meta.loc[ok, "record_id"].to_numpy().astype(int))
    if ids.size > n:
        pick = np.random.default_rng(np.random.SeedSequence([seed, n])).choice(
            ids.size, size=n, replace=False)
        ids = np.sort(ids[pick])
    return ids


def nuisance_evaluation(test: Dataset, model_dir: Path, settings: dict[str, Any], probe: str,
                        progress: Callable[[int, int], None] | None = None
                        ) -> tuple[dict[str, Any], pd.DataFrame]:
    """The summary and per-record table of the nuisance step (see the module docstring).

    ``settings`` holds the keys of ``[evaluate.nuisance]``
    (:data:`~rotorfault.pipelines.run_config.NUISANCE_DEFAULTS`).  The model's decisions and
    false-alarm rates are read on the whole test set at ``settings["snr_db"]``, on ``probe``.
    """
    model = load(model_dir)
    snr = float(settings["snr_db"])
    feats = dataset_features(test, snr_db=snr, probe=probe)
    X, Y, meta = feature_design(test, feats)
    pred = model.predict(X[list(model.feature_names_in_)])
    decisions = pd.DataFrame(pred, columns=list(model.label_names_),
                             index=feats["record_id"].to_numpy())
    truth = pd.DataFrame(Y, columns=list(test.fault_labels), index=decisions.index)
    faults = [f for f in VISIBILITY_FAULTS if f in decisions.columns]
    chosen = {f: searched_records(test.metadata, f, int(settings["records"]),
                                  int(settings["seed"])) for f in faults}
    total = sum(ids.size for ids in chosen.values())
    done = 0
    labels: dict[str, Any] = {}
    tables = []
    for fault in faults:
        ids = chosen[fault]
        if ids.size == 0:
            continue

        def step(d: int, n: int, done=done) -> None:
            if progress is not None:
                progress(done + d, total)

        res = nuisance_dprime(test, fault, ids, snr_db=snr,
                              generations=int(settings["generations"]),
                              population=int(settings["population"]),
                              seed=int(settings["seed"]), measure=str(settings["measure"]),
                              starts=int(settings["starts"]), probe=probe,
                              other_faults=str(settings["other_faults"]),
                              progress=step)
        done += ids.size
        found = decisions.loc[res["record_id"], fault].to_numpy()
        without = truth[fault].to_numpy() == 0
        alpha = float(decisions[fault].to_numpy()[without].mean()) if without.any() else 0.0
        labels[fault] = nuisance_summary(res["dprime_twin"], res["dprime_nuisance"], found,
                                         alpha)
        tables.append(res.assign(fault=fault, model_found=found.astype(int)))
    summary = {"model": "feature", "snr_db": snr, "measure": str(settings["measure"]),
               "starts": int(settings["starts"]),
               "other_faults": str(settings["other_faults"]),
               "generations": int(settings["generations"]),
               "population": int(settings["population"]), "probe": probe,
               "visible_dprime": VISIBLE_DPRIME, "labels": labels}
    table = pd.concat(tables, ignore_index=True) if tables else pd.DataFrame()
    return summary, table


def run_nuisance(settings: dict[str, Any] | None, root: Path, cache, test: Dataset,
                 model_dir: Path, inputs: list, probe: str, bar) -> dict[str, Any] | None:
    """The run's nuisance step through its step cache; None when ``settings`` is None."""
    if settings is None:
        return None
    out_json, out_table = root / "eval" / "nuisance.json", root / "eval" / "nuisance.parquet"

    shown: dict[str, Any] = {}

    def progress(done: int, total: int) -> None:       # one bar, made at the first record
        if "bar" not in shown:
            shown["bar"] = bar(total, "nuisance d'")
        if shown["bar"] is not None:
            shown["bar"](done, total)

    def step() -> None:
        summary, table = nuisance_evaluation(test, model_dir, settings, probe,
                                             progress=progress)
        atomic_write(out_table, lambda tmp: table.to_parquet(tmp, index=False))
        atomic_write(out_json, lambda tmp: Path(tmp).write_text(json.dumps(summary, indent=2)))

    cache.run("nuisance", [*inputs, settings, probe], [out_json, out_table], step)
    return json.loads(out_json.read_text())


__all__ = ["nuisance_evaluation", "run_nuisance", "searched_records"]
