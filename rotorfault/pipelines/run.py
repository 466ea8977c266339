"""``rotorfault run``: generate -> features -> train -> evaluate -> report, from one config.

Each step is cached in the output directory by the hash of its inputs (its config section,
the keys of the steps it reads, the package version) in ``steps.json``: a re-run redoes only
the steps whose inputs changed, and an interrupted run resumes (generation shard by shard).

Layout of ``runs/<name>/``::

    data/train/  data/test/     generated datasets (rotorfault generate); the test set also
                                holds each present fault's effect energy (its twin without it)
    features/train.parquet      training features (each record at its own drawn SNR)
    features/train_denoised.parquet
    model/                      the feature model (what rotorfault score uses)
    model/one_plane/            with a two-plane probe: the one-plane model of both planes,
                                which scores the files that hold one probe plane
    model_denoised/  model_cnn/
    data/transient_train/  data/transient_test/  model_transient/  eval/transient.json
                                with a [transient] section: run-up datasets and the
                                transient model (card kind "transient")
    eval/<model>.json           evaluation of each model on the test set
    metrics.json  report.html   the results
    steps.json                  cache keys of the finished steps
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from .. import __version__
from .._files import atomic_write
from ..features.dataset import PROBE_CHANNELS, dataset_features, one_plane_rows, probe_pair
from ..features.plane_ratios import two_plane_names
from ..features.table import relative_feature_names
from ..models.context import context_summary
from ..models.importance import feature_ranking
from ..models.persistence import load, save
from ..models.training import (
    evaluate_model,
    feature_design,
    train_cnn_model,
    train_feature_model,
    training_snrs,
)
from ..models.waveform_cnn import CNN_INPUTS_VERSION
from ..simulate.dataset import Dataset, fault_activity, generate_dataset, load_dataset
from ..simulate.machine_description import MachineDescription
from ..simulate.machine_sampling import MachineGenerationConfig
from ..simulate.training_twins import is_twin, twin_groups
from ..simulate.visibility import VISIBILITY_VERSION  # the test set's key: not the train set's
from .progress import ProgressBar, phase_bars
from .run_config import RunConfig, load_run_config
from .run_tables import json_clean, record_examples, report_tables, summary_table
from .score import ONE_PLANE_MODEL_DIR

STEPS_FILE = "steps.json"
#: Version of what each step writes; bump it when a step's code changes its output, so that
#: existing run directories redo that step (the package version covers releases).
#: generate 2: a machine rub's contact ramp is at most 2 um; generate 3: the presets' too
#: (one rule, ``rub.contact_ramp_width``); evaluate 12: visible by kind.
STEP_SCHEMA = {"generate": 3, "features": 3, "train": 3, "evaluate": 12}


def _hash(obj: Any) -> str:
    text = json.dumps(obj, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _atomic_json(path: Path, obj: Any) -> None:
    text = json.dumps(obj, indent=2, default=_json_default, allow_nan=False)
    atomic_write(path, lambda tmp: tmp.write_text(text))


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        return json_clean(float(obj))
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)


class StepCache:
    """Cache keys of finished steps (``steps.json``), saved atomically after each step."""

    def __init__(self, root: Path, log: Callable[[str], None]) -> None:
        self.root = root
        self.path = root / STEPS_FILE
        self.log = log
        try:
            self.state = json.loads(self.path.read_text()) if self.path.exists() else {}
        except json.JSONDecodeError:
            self.state = {}
        self.timings: dict[str, float] = {}
        self.ran: list[str] = []

    def run(self, name: str, inputs: Any, outputs: list[Path], fn: Callable[[], None]) -> str:
        """Run ``fn`` unless ``name`` finished before with the same inputs and its outputs
        still exist; returns the step's key (for the steps that read its outputs)."""
        schema = STEP_SCHEMA.get(name.split("_")[0], 0)
        key = _hash({"step": name, "inputs": inputs, "version": __version__,
                     "schema": schema})
        if self.state.get(name) == key and all(p.exists() for p in outputs):
            self.log(f"[{name}] up to date (cached)")
            self.timings[name] = 0.0
            return key
        self.log(f"[{name}] running")
        t0 = time.monotonic()
        self.state.pop(name, None)
        self._save()
        fn()
        self.timings[name] = round(time.monotonic() - t0, 2)
        self.state[name] = key
        self._save()
        self.ran.append(name)
        return key

    def _save(self) -> None:
        _atomic_json(self.path, self.state)


def _write_parquet(frame: pd.DataFrame, path: Path) -> None:
    atomic_write(path, lambda tmp: frame.to_parquet(tmp, index=False))


def _is_machine(cfg: RunConfig) -> bool:
    return isinstance(cfg.generation, MachineGenerationConfig)


def _train_probes(cfg: RunConfig) -> list[str]:
    if _is_machine(cfg):
        probes = [p.name for p in cfg.generation.machine.probes]
        return probes if cfg.probe == "all" else [cfg.probe]
    return list(PROBE_CHANNELS) if cfg.probe == "both" else [cfg.probe]


def _other_probe(cfg: RunConfig) -> str | None:
    """A second probe plane the headline feature model is also evaluated on, if any (none for
    a model that reads two planes at once)."""
    if probe_pair(cfg.probe):
        return None
    probes = ([p.name for p in cfg.generation.machine.probes] if _is_machine(cfg)
              else list(PROBE_CHANNELS))
    others = [p for p in probes if p != _eval_probe(cfg)]
    return others[0] if others else None


def _eval_probe(cfg: RunConfig) -> str:
    """The probe plane the headline evaluation reads (the disk when training saw both; a
    machine's first probe when it saw all)."""
    if _is_machine(cfg):
        return cfg.generation.machine.probes[0].name if cfg.probe == "all" else cfg.probe
    return "disk" if cfg.probe == "both" else cfg.probe


def _model_columns(cfg: RunConfig, *, one_plane: bool = False) -> list[str] | None:
    if cfg.columns != "relative":
        return None
    relative = relative_feature_names()
    if probe_pair(cfg.probe) and not one_plane:   # both planes' columns and their ratios
        return two_plane_names(relative) + ["fluid"]
    return relative + ["fluid"]


def _single_plane(probe: str) -> str:
    """The plane a one-plane view of ``probe`` reads (the first of a two-plane probe)."""
    pair = probe_pair(probe)
    return probe if pair is None else pair[0]


def resolve_run_config(config: str | Path | RunConfig | None, *,
                       machine: str | Path | MachineDescription | None = None) -> RunConfig:
    """A RunConfig from an object, a file, a built-in name (``default``, ``study``,
    ``machine``) or None; with ``machine`` (a description file, a built-in machine name or a
    :class:`~rotorfault.simulate.machine_description.MachineDescription`) the config
    describes that machine's run (default: the built-in ``machine`` config)."""
    from .run_config import builtin_run_config_path

    if isinstance(config, RunConfig):
        if machine is not None:
            raise ValueError("give the machine in the RunConfig or as machine=, not both")
        return config
    desc = None
    if machine is not None:
        from ..simulate.machine_file import builtin_machine, builtin_machine_names, load_machine

        if isinstance(machine, MachineDescription):
            desc = machine
        elif not Path(machine).exists() and str(machine) in builtin_machine_names():
            desc = builtin_machine(str(machine))
        else:
            desc = load_machine(machine)
        _check_stable(desc)
    if config is None:
        return load_run_config(None, machine=desc)
    if not Path(config).exists() and str(config) in ("default", "study", "machine",
                                                            "transient"):
        return load_run_config(builtin_run_config_path(str(config)), machine=desc)
    return load_run_config(config, machine=desc)


#: A note is logged for a fault active in fewer than this share of the training records drawn
#: with it.
ACTIVE_SHARE_NOTE = 0.25
_NOT_ACTIVE = {"rub": "the rotor never touched the stator",
               "looseness": "the loose housing never lifted",
               "unbalance": "a fault-grade unbalance was out of reach"}


def activity_notes(activity: pd.DataFrame) -> list[str]:
    """One line per fault of :func:`~rotorfault.simulate.dataset.fault_activity` that is
    active in fewer than :data:`ACTIVE_SHARE_NOTE` of the training records drawn with it."""
    notes = []
    for r in activity.itertuples():
        if r.targets and r.active_share < ACTIVE_SHARE_NOTE:
            why = _NOT_ACTIVE.get(r.fault, "the fault never became physically active")
            notes.append(f"note: {r.fault} is physically active in only {r.active} of the "
                         f"{r.targets} training records drawn with it (in the others {why}, "
                         f"so they are labelled without it): the model has few {r.fault} "
                         "records to learn from")
    return notes


def run_pipeline(config: str | Path | RunConfig | None = None, out: str | Path | None = None,
                 *, executor: Any = None, log: Callable[[str], None] = print,
                 progress: bool = True,
                 machine: str | Path | MachineDescription | None = None) -> dict[str, Any]:
    """Generate, featurise, train, evaluate and report, caching every step.

    Parameters
    ----------
    config : RunConfig, path, built-in name or None
        The run config (default: the built-in ``default``).
    out : path, optional
        Output directory (default ``runs/<config name>``).
    executor : optional
        Where to simulate the shards (a Dask ``Client`` or a ``concurrent.futures`` pool);
        default this process.
    log : callable
        Receives one line per step.
    progress : bool
        Progress bars on stderr.
    machine : path, built-in name or MachineDescription, optional
        Run on this described machine (``rotorfault run --machine FILE``): its datasets, a
        model of it whose card records the machine, and ``runs/<machine name>`` by default.

    Returns
    -------
    metrics : dict
        What ``metrics.json`` holds (plus ``report`` and ``run_dir`` paths).
    """
    cfg = resolve_run_config(config, machine=machine)
    root = Path(out) if out is not None else Path("runs") / cfg.name
    if root.exists() and not root.is_dir():
        raise ValueError(f"{root} exists and is not a directory")
    if _is_machine(cfg):
        from ..simulate.machine_sampling import run_damping_note

        note = run_damping_note(cfg.generation)
        if note is not None:
            log(note)
    if root.exists() and any(root.iterdir()) and not (root / STEPS_FILE).exists():
        raise ValueError(f"{root} is not empty and is not a rotorfault run directory; choose "
                         "another --out")
    for sub in ("data", "features", "eval"):
        (root / sub).mkdir(parents=True, exist_ok=True)
    cache = StepCache(root, log)
    t_start = time.monotonic()

    def bar(total: int, label: str):
        if not progress:
            return None
        b = ProgressBar(total, label=label)
        return lambda d, n, *rest: b.update(d)

    # 1. generate -----------------------------------------------------------------------------
    datasets: dict[str, Dataset] = {}
    keys: dict[str, str] = {}
    for split, gcfg in (("train", cfg.generation), ("test", cfg.test)):
        path = root / "data" / split

        twins = split == "train" and cfg.train_twins

        def gen(gcfg=gcfg, path=path, split=split, twins=twins) -> None:
            generate_dataset(path, gcfg, overwrite=True, executor=executor,
                             progress=phase_bars(f"generate {split}") if progress else None,
                             visibility=split == "test",   # measured twins: the test set's
                             twins=twins)                  # training twins: [train] twins

        inputs = ((gcfg.fingerprint() if not twins else [gcfg.fingerprint(), {"twins": True}])
                  if split == "train"
                  else [gcfg.fingerprint(), {"visibility": VISIBILITY_VERSION}])
        keys[f"generate_{split}"] = cache.run(f"generate_{split}", inputs,
                                              [path / "metadata.parquet"], gen)
        datasets[split] = load_dataset(path)
    train, test = datasets["train"], datasets["test"]
    if len(train.good) < 10 or len(test.good) < 1:
        raise ValueError(f"too few good records (train {len(train.good)}, test "
                         f"{len(test.good)}); enlarge generate.n_records / test.n_records")
    activity = fault_activity(train.metadata)
    for note in activity_notes(activity):
        log(note)

    # 2. training features (raw and denoised), each record at its own drawn SNR ---------------
    variants = {"raw": None} | ({"denoised": cfg.denoise} if cfg.denoise else {})
    feature_paths = {}
    for variant, rule in variants.items():
        path = root / "features" / ("train.parquet" if rule is None else
                                    "train_denoised.parquet")
        feature_paths[variant] = path

        def feats(rule=rule, path=path, variant=variant) -> None:
            copies = training_snrs(train, cfg.train_snr_db, cfg.seed,
                                   draws=cfg.train_snr_draws, clean=cfg.train_clean_copy)
            tables = [dataset_features(train, probe=probe, denoise=rule, snr_db=snrs,
                                       progress=bar(len(train.good), f"features {variant} "
                                                    f"{probe}" + (" clean" if snrs is None and
                                                                  cfg.train_snr_db else "")))
                      for snrs in copies for probe in _train_probes(cfg)]
            _write_parquet(pd.concat(tables, ignore_index=True), path)

        keys[f"features_{variant}"] = cache.run(
            f"features_{variant}", [keys["generate_train"], cfg.section("features"), rule],
            [path], feats)

    # 3. train ------------------------------------------------------------------------------
    model_dirs = {"feature": root / "model"}
    if "denoised" in variants:
        model_dirs["feature_denoised"] = root / "model_denoised"
    if "cnn" in cfg.models:
        model_dirs["cnn"] = root / "model_cnn"
    columns = _model_columns(cfg)
    for name, mdir in model_dirs.items():
        if name == "cnn":
            def fit(mdir=mdir) -> None:
                params = dict(cfg.cnn_params)
                n_revs = params.pop("n_revs", "auto")
                denoise = params.pop("denoise", "none")
                if n_revs == "auto":       # as many as the slowest record of either set holds
                    revs = min(float(d.metadata.loc[d.metadata["good"], "speed_hz"].min())
                               * d.n_samples / d.fs for d in (train, test))
                    n_revs = int(max(2, min(16, math.floor(revs))))
                model, info = train_cnn_model(train, snr_range=cfg.train_snr_db,
                                              seed=cfg.seed, progress=progress, n_revs=n_revs,
                                              denoise=None if denoise == "none" else denoise,
                                              **params)
                info.update(_machine_card(cfg))
                save(model, mdir, data_fingerprint=info["data_fingerprint"],
                     extra={"trained_on": info})
            inputs = [keys["generate_train"], keys["generate_test"], cfg.section("cnn"),
                      {"cnn_inputs": CNN_INPUTS_VERSION}]
        else:
            variant = "denoised" if name == "feature_denoised" else "raw"

            def fit(mdir=mdir, variant=variant) -> None:
                table = pd.read_parquet(feature_paths[variant])
                model, info = train_feature_model(train, features=table, seed=cfg.seed,
                                                  columns=columns,
                                                  balance_context=cfg.balance_context,
                                                  **cfg.feature_params)
                info.update(_feature_card(cfg, denoise=variants[variant], probe=cfg.probe))
                save(model, mdir, data_fingerprint=info["data_fingerprint"],
                     extra={"trained_on": info})
            inputs = [keys[f"features_{variant}"], cfg.section("feature"), columns]
        keys[f"train_{name}"] = cache.run(f"train_{name}", inputs, [mdir / "card.json"], fit)
    if cfg.one_plane_model:      # the two-plane model's one-plane model, inside its directory
        one_dir = model_dirs["feature"] / ONE_PLANE_MODEL_DIR
        keys["train_feature_one_plane"] = cache.run(
            "train_feature_one_plane", [keys["train_feature"], _model_columns(cfg, one_plane=True)],
            [one_dir / "card.json"],
            lambda: _fit_one_plane(cfg, train, pd.read_parquet(feature_paths["raw"]), one_dir))

    # 4. evaluate on the held-out test set ----------------------------------------------------
    evals: dict[str, dict] = {}
    eval_dirs = dict(model_dirs)
    if cfg.one_plane_model:
        eval_dirs["feature_one_plane"] = model_dirs["feature"] / ONE_PLANE_MODEL_DIR
    for name, mdir in eval_dirs.items():
        path = root / "eval" / f"{name}.json"

        def evaluate(name=name, mdir=mdir, path=path) -> None:
            snrs = list(cfg.eval_snr_db)
            probe = (_single_plane(cfg.probe) if name == "feature_one_plane"
                     else _eval_probe(cfg))
            report = evaluate_model(mdir, test, snrs=snrs, probe=probe,
                                    progress=bar(len(test.good) * len(snrs), f"evaluate {name}")
                                    if name != "cnn" else None)
            tables = report_tables(report)
            if name == "feature":
                tables["top_features"] = json_clean(_top_features(load(mdir), test, cfg))
            if name in ("feature", "feature_one_plane"):
                other = (probe_pair(cfg.probe)[1] if name == "feature_one_plane"
                         else _other_probe(cfg))
                if other is not None:
                    moved = evaluate_model(mdir, test, snrs=[20.0, None], probe=other)
                    tables["other_probe"] = {"probe": other, **report_tables(moved)["by_snr"][
                        "raw"]}
            _atomic_json(path, tables)

        cache.run(f"evaluate_{name}", [keys[f"train_{name}"], keys["generate_test"],
                                       cfg.section("evaluate")], [path], evaluate)
        evals[name] = json.loads(path.read_text())

    # 4a. the nuisance-searched d' of a few test records ([evaluate.nuisance]) ---------------
    from .nuisance_step import run_nuisance

    # the headline model, on the channels it reads (both planes of a two-plane model)
    nuisance = run_nuisance(cfg.nuisance, root, cache, test, eval_dirs["feature"],
                            [keys["train_feature"], keys["generate_test"]], _eval_probe(cfg),
                            bar)

    # 4b. the transient model, when the config has a [transient] section ---------------------
    transient = None
    if cfg.transient is not None:
        from .transient_run import run_transient

        transient = run_transient(cfg, root, cache, executor=executor, bar=bar,
                                  steady=evals["feature"])

    # 5. metrics.json and report.html -------------------------------------------------------
    models = {"feature": dict(evals["feature"])}
    if "feature_denoised" in evals:
        models["feature"]["by_snr"]["denoised"] = evals["feature_denoised"]["by_snr"]["raw"]
    if "feature_one_plane" in evals:
        models["feature_one_plane"] = evals["feature_one_plane"]
    if "cnn" in evals:
        models["cnn"] = evals["cnn"]
    crit = train.metadata.loc[train.metadata["good"], "first_critical_rpm"]
    speed = train.metadata.loc[train.metadata["good"], "speed_ratio"]
    twin = is_twin(train.metadata, train.good)
    metrics = json_clean({
        "name": cfg.name, "config": cfg.source, "rotorfault_version": __version__,
        "labels": list(train.fault_labels),
        "n_train": int((~twin).sum()), "n_train_twins": int(twin.sum()),
        "train_fault_activity": {r.fault: {"targets": r.targets, "active": r.active}
                                 for r in activity.itertuples()},
        "machine": (None if not _is_machine(cfg) else
                    {"name": cfg.generation.machine.name,
                     "hash": cfg.generation.machine.source_hash,
                     "probes": [p.name for p in cfg.generation.machine.probes]}),
        "n_test": int(len(test.good)), "test_seed": cfg.test.seed,
        "train_seed": cfg.generation.seed,
        "first_critical_rpm": {"min": float(crit.min()), "max": float(crit.max())},
        "speed_ratio": {"min": float(speed.min()), "max": float(speed.max())},
        "feature_columns": cfg.columns, "probe": cfg.probe, "denoise": cfg.denoise,
        "context_auc": _context_auc(cfg, train),
        "models": models,
        "visibility": ({"model": "feature", **evals["feature"]["visibility"]}
                       if "visibility" in evals["feature"] else None),
        "visibility_orbit": ({"model": "feature", **evals["feature"]["visibility_orbit"]}
                             if "visibility_orbit" in evals["feature"] else None),
        "visibility_locked": ({"model": "feature", **evals["feature"]["visibility_locked"]}
                              if "visibility_locked" in evals["feature"] else None),
        "visibility_nuisance": nuisance,
        "other_probe": evals["feature"].get("other_probe"),
        "denoised_model": ({"exact_match": evals["feature_denoised"]["exact_match"],
                            "hamming_loss": evals["feature_denoised"]["hamming_loss"],
                            "per_label": evals["feature_denoised"]["per_label"]}
                           if "feature_denoised" in evals else None),
        "transient": transient,
        "timings_s": dict(cache.timings),
    })
    _atomic_json(root / "metrics.json", metrics)
    from .report import render_report

    t_rep = time.monotonic()
    metrics["timings_s"]["report"] = 0.0
    report_path = render_report(metrics, record_examples(test, _single_plane(_eval_probe(cfg))),
                                root / "report.html",
                                title=f"rotorfault run: {cfg.name}")
    metrics["timings_s"]["report"] = round(time.monotonic() - t_rep, 2)
    metrics["timings_s"]["total"] = round(time.monotonic() - t_start, 2)
    _atomic_json(root / "metrics.json", metrics)
    return {**metrics, "report": str(report_path), "run_dir": str(root),
            "steps_run": list(cache.ran)}


def _check_stable(machine: MachineDescription) -> None:
    """Refuse (ValueError, one line) a machine with an unstable mode over its operating
    speeds: its records would only diverge."""
    from ..simulate.machine_analysis import stability_over_operation

    unstable = stability_over_operation(machine)
    if unstable is not None:
        raise ValueError(
            f"machine {machine.name!r} is unstable from {unstable.speed * 60 / (2 * math.pi):.0f}"
            f" rpm: mode {unstable.mode} ({unstable.frequency / (2 * math.pi):.2f} Hz) grows at "
            f"{unstable.growth_rate:.3g} 1/s; check its bearings (cross-coupling, oil film) or "
            "lower operation.speed_rpm")


def _machine_card(cfg: RunConfig, *, planes_read: bool = False) -> dict[str, Any]:
    """What a machine model's card records: the machine, a hash of its description, its
    probes (empty for preset runs).  ``planes_read``: the card of a model of a two-plane
    probe's planes (the two-plane model, its one-plane model), which knows those two only."""
    if not _is_machine(cfg):
        return {}
    m = cfg.generation.machine
    pair = probe_pair(cfg.probe) if planes_read else None
    return {"machine": m.name, "machine_hash": m.source_hash,
            "probes": list(pair) if pair else [p.name for p in m.probes],
            "default_probe": _single_plane(_eval_probe(cfg))}   # a file holds one probe


def _context_auc(cfg: RunConfig, train: Dataset) -> dict:
    """What the training records' context alone says about their labels (issue 11, part 3),
    and under the weights the feature models trained with (``balance_context``)."""
    meta = train.metadata[train.metadata["good"]].reset_index(drop=True)
    return context_summary(meta, meta[list(train.fault_labels)].astype(int),
                           balanced=cfg.balance_context, seed=cfg.seed,
                           groups=twin_groups(meta, meta["record_id"]))   # twins with theirs


def _fit_one_plane(cfg: RunConfig, train: Dataset, table: pd.DataFrame, mdir: Path) -> None:
    """Train and save the one-plane model of a two-plane run: the two-plane table's planes as
    rows (:func:`~rotorfault.features.dataset.one_plane_rows`, no feature computed again),
    the feature model's parameters, a card that reads one plane of either probe."""
    model, info = train_feature_model(train, features=one_plane_rows(table, cfg.probe),
                                      seed=cfg.seed, columns=_model_columns(cfg, one_plane=True),
                                      balance_context=cfg.balance_context,
                                      **cfg.feature_params)
    info.update(_feature_card(cfg, denoise=None, probe="all" if _is_machine(cfg) else "both"),
                planes_of=cfg.probe)                  # it knows the two planes it read
    save(model, mdir, data_fingerprint=info["data_fingerprint"], extra={"trained_on": info})


def _feature_card(cfg: RunConfig, *, denoise: str | None, probe: str) -> dict[str, Any]:
    """What a run's feature model's card records of its training (its ``trained_on``)."""
    return {"snr_range": list(cfg.train_snr_db) if cfg.train_snr_db else None,
            "denoise": denoise, "probe": probe, "columns": cfg.columns,
            **_machine_card(cfg, planes_read=True)}


def _top_features(model, test: Dataset, cfg: RunConfig) -> dict[str, list]:
    """Permutation ranking of the feature model's columns on the test set at 20 dB."""
    feats = dataset_features(test, probe=_eval_probe(cfg), snr_db=20.0)
    X, Y, _ = feature_design(test, feats)
    X = X[list(model.feature_names_in_)]
    ranking = feature_ranking(model, X, Y, n_repeats=cfg.importance_repeats, seed=cfg.seed,
                              top=cfg.top_features)
    return {lab: [[r["feature"], float(r["importance"])] for r in grp.to_dict("records")]
            for lab, grp in ranking.groupby("label", sort=False)}


__all__ = ["StepCache", "resolve_run_config", "run_pipeline", "summary_table"]
