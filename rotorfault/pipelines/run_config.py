"""The ``rotorfault run`` config (TOML): generation, features, training and evaluation in one
file, validated before any work.  See ``configs/default.toml`` (the built-in default) and
``configs/study.toml`` (a full study)."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

from ..features.dataset import PRESET_PLANE_PAIR, PROBE_CHANNELS, probe_pair
from ..features.wavelet import RULES
from ..simulate.config import ConfigError, GenerationConfig, parse_config
from ..simulate.machine_config import parse_machine_generation
from ..simulate.machine_description import MachineDescription
from ..simulate.machine_sampling import MachineGenerationConfig
from ..simulate.nuisance_visibility import MEASURES, OTHER_FAULTS

#: Models ``run`` can train.
MODELS = ("feature", "cnn")
#: Probe planes the feature models learn from ("both": every record from each plane).
PROBES = (*PROBE_CHANNELS, "both", PRESET_PLANE_PAIR)
#: Feature column sets: every column, or the machine-independent subset.
COLUMN_SETS = ("relative", "all")

_TOP = {"name", "seed", "generate", "test", "features", "train", "evaluate", "transient"}
_SECTIONS = {
    "test": {"seed", "n_records"},
    "features": {"probe", "columns", "train_snr_db", "denoise", "train_clean_copy",
                 "train_snr_draws", "one_plane_model"},
    "train": {"models", "feature", "cnn", "twins"},
    "evaluate": {"snr_db", "top_features", "importance_repeats", "nuisance"},
    "transient": {"n_records", "seed", "test_seed", "test_n_records", "shard_size", "presets",
                  "profile", "speed_ratio", "ramp_s", "fs_hz"},
}
#: Keys of the run config's [transient] section that go to the generation's [transient].
_TRANSIENT_PROFILE_KEYS = ("profile", "speed_ratio", "ramp_s", "fs_hz")
_FEATURE_PARAMS = {"max_iter", "learning_rate", "max_leaf_nodes", "l2_regularization",
                   "calibration", "tune_thresholds", "threshold_metric", "max_false_alarm_rate",
                   "validation_fraction", "n_folds", "fold_ensembles", "label_powerset"}
#: Keys of ``[evaluate.nuisance]`` and their defaults (``records = 0``: no search).
NUISANCE_DEFAULTS = {"records": 0, "snr_db": 10.0, "starts": 1, "generations": 20,
                     "population": 24, "measure": "contract", "other_faults": "kept",
                     "seed": 0}
_CNN_PARAMS = {"width", "epochs", "batch_size", "learning_rate", "patience",
               "validation_fraction", "device", "n_revs", "denoise"}


@dataclass(frozen=True)
class RunConfig:
    """A validated ``run`` config."""

    name: str
    seed: int
    generation: GenerationConfig | MachineGenerationConfig   #: the training set
    test: GenerationConfig | MachineGenerationConfig   #: the held-out test set (own seed)
    probe: str = "both"
    columns: str = "relative"
    train_snr_db: tuple[float, float] | None = (0.0, 40.0)
    denoise: str | None = "universal"
    train_clean_copy: bool = True   #: the feature models also train on every record noise-free
    train_snr_draws: int = 1   #: SNR draws of every training record (the feature models)
    models: tuple[str, ...] = MODELS
    #: The training set also holds each record's one-fault-removed twins as records
    #: (``[train] twins``; :mod:`rotorfault.simulate.training_twins`): the feature models
    #: and the CNN train on them.
    train_twins: bool = False
    feature_params: dict[str, Any] = field(default_factory=dict)
    #: The feature models weight their rows so that no label depends on the records' context
    #: (``[train.feature] balance_context``; :mod:`rotorfault.models.context`).
    balance_context: bool = False
    cnn_params: dict[str, Any] = field(default_factory=dict)
    eval_snr_db: tuple[float | None, ...] = (0.0, 10.0, 20.0, 30.0, 40.0, None)
    top_features: int = 8
    importance_repeats: int = 1
    source: str = "built-in default"
    transient: GenerationConfig | None = None   #: transient training set ([transient])
    transient_test: GenerationConfig | None = None   #: its held-out test set
    #: ``[evaluate.nuisance]`` (:data:`NUISANCE_DEFAULTS`'s keys), None when ``records = 0``
    nuisance: dict[str, Any] | None = None
    #: With a two-plane probe: also train a one-plane model of both planes (``model/one_plane``),
    #: which scores the files that hold one probe plane.
    one_plane_model: bool = False

    def section(self, name: str) -> dict[str, Any]:
        """The JSON-able inputs of a pipeline step (what its cache key is made of)."""
        if name == "features":
            return {"probe": self.probe, "train_snr_db": self.train_snr_db, "seed": self.seed,
                    "train_clean_copy": self.train_clean_copy,
                    **({"train_snr_draws": self.train_snr_draws}
                       if self.train_snr_draws != 1 else {})}
        if name == "feature":
            return {"params": self.feature_params, "seed": self.seed,
                    **({"balance_context": True} if self.balance_context else {})}
        if name == "cnn":
            return {"params": self.cnn_params, "seed": self.seed,
                    "train_snr_db": self.train_snr_db}
        if name == "evaluate":
            return {"snr_db": self.eval_snr_db, "top_features": self.top_features,
                    "importance_repeats": self.importance_repeats}
        if name == "transient":
            return {"params": self.feature_params, "seed": self.seed,
                    "train_snr_db": self.train_snr_db}
        if name == "nuisance":
            return dict(self.nuisance or {})
        raise KeyError(name)


def _table(raw: dict, key: str) -> dict:
    value = raw.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(f"[{key}] must be a table")
    allowed = _SECTIONS.get(key)
    if allowed is not None:
        unknown = sorted(set(value) - allowed)
        if unknown:
            raise ConfigError(f"[{key}]: unknown key(s) {', '.join(unknown)}; valid: "
                              f"{', '.join(sorted(allowed))}")
    return value


def _int(key: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(f"{key}={value!r} must be an integer >= {low}")
    return value


def _snr_pair(key: str, value: Any) -> tuple[float, float] | None:
    if value == "clean":
        return None
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
            or not all(math.isfinite(v) for v in value) or value[0] > value[1]):
        raise ConfigError(f"{key}={value!r} must be [low, high] in dB (low <= high) or "
                          "\"clean\"")
    return float(value[0]), float(value[1])


def _params(key: str, value: Any, allowed: set[str]) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ConfigError(f"[{key}] must be a table")
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise ConfigError(f"[{key}]: unknown parameter(s) {', '.join(unknown)}; valid: "
                          f"{', '.join(sorted(allowed))}")
    return dict(value)


def machine_run_name(machine_name: str) -> str:
    """Directory-safe name of a machine's run (``runs/<name>``).

    Examples
    --------
    >>> machine_run_name("two-disk rig")
    'two-disk-rig'
    """
    slug = "".join(c if c.isalnum() or c in "-_." else "-" for c in machine_name.strip())
    slug = "-".join(part for part in slug.split("-") if part)
    return slug if slug not in ("", ".", "..") else "machine"


def _probe_pair_of(probe: Any, machine) -> bool:
    """Whether ``probe`` names two different probes of a machine joined by ``+`` (both
    planes read at once)."""
    if machine is None or not isinstance(probe, str):
        return False
    try:
        pair = probe_pair(probe)
    except ValueError:
        return False
    names = {p.name for p in machine.probes}
    return pair is not None and set(pair) <= names


def parse_run_config(raw: dict[str, Any], *, source: str = "<table>",
                     machine: MachineDescription | None = None) -> RunConfig:
    """Validate a ``run`` config table (as read from TOML).

    Raises
    ------
    ConfigError
        One line naming the key and what is allowed.
    """
    if not isinstance(raw, dict):
        raise ConfigError("the run config must be a table")
    unknown = sorted(set(raw) - _TOP)
    if unknown:
        raise ConfigError(f"unknown top-level key(s) {', '.join(unknown)}; valid: "
                          f"{', '.join(sorted(_TOP))}")
    name = raw.get("name", "default" if machine is None else machine_run_name(machine.name))
    if not isinstance(name, str) or not name or any(c in name for c in "/\\:") or name in (
            ".", ".."):
        raise ConfigError(f"name={name!r} must be a plain, non-empty directory name")
    seed = _int("seed", raw.get("seed", 0), 0)
    gen_table = dict(_table(raw, "generate"))
    gen_table.setdefault("seed", seed)
    if machine is not None:
        generation = parse_machine_generation(gen_table, machine, name=name)
    else:
        gen_table.setdefault("name", name)
        generation = parse_config(gen_table)
    test_t = _table(raw, "test")
    test_seed = _int("test.seed", test_t.get("seed", generation.seed + 1), 0)
    if test_seed == generation.seed:
        raise ConfigError(f"test.seed={test_seed} must differ from the training seed "
                          "(a held-out seed)")
    test_n = _int("test.n_records", test_t.get("n_records", max(generation.n_records // 3, 32)),
                  1)
    if machine is not None:
        test = replace(generation, name=f"{name}-test", seed=test_seed, n_records=test_n)
        probes = (*(p.name for p in machine.probes), "all")
        default_probe, default_columns = machine.probes[0].name, "all"
    else:
        test = parse_config({**gen_table, "name": f"{name}-test", "seed": test_seed,
                             "n_records": test_n})
        probes, default_probe, default_columns = PROBES, "both", "relative"
    feat = _table(raw, "features")
    probe = feat.get("probe", default_probe)
    if probe not in probes and not _probe_pair_of(probe, machine):
        pairs = "" if machine is None else "; or two of its probes joined by '+'"
        raise ConfigError(f"features.probe={probe!r}; valid: {', '.join(probes)}{pairs}")
    columns = feat.get("columns", default_columns)
    if columns not in COLUMN_SETS:
        raise ConfigError(f"features.columns={columns!r}; valid: {', '.join(COLUMN_SETS)}")
    train_snr = _snr_pair("features.train_snr_db", feat.get("train_snr_db", [0.0, 40.0]))
    denoise = feat.get("denoise", "universal")
    if denoise in ("", "none"):
        denoise = None
    if denoise is not None and (not isinstance(denoise, str) or denoise not in RULES):
        raise ConfigError(f"features.denoise={denoise!r}; valid: {', '.join(RULES)} or "
                          "\"none\"")
    clean_copy = feat.get("train_clean_copy", True)
    if not isinstance(clean_copy, bool):
        raise ConfigError(f"features.train_clean_copy={clean_copy!r} must be true or false")
    draws = _int("features.train_snr_draws", feat.get("train_snr_draws", 1), 1)
    pair = (_probe_pair_of(probe, machine) if machine is not None and probe not in probes
            else probe_pair(probe) is not None and machine is None)   # two planes at once
    one_plane = feat.get("one_plane_model", pair)
    if not isinstance(one_plane, bool):
        raise ConfigError(f"features.one_plane_model={one_plane!r} must be true or false")
    if one_plane and not pair:
        raise ConfigError(f"features.one_plane_model = true needs a two-plane features.probe "
                          f"(two probes joined by '+'); a model of {probe!r} reads one plane "
                          "already")
    if draws > 10:
        raise ConfigError(f"features.train_snr_draws={draws} must be at most 10")
    train = _table(raw, "train")
    models = train.get("models", list(MODELS))
    if (not isinstance(models, list) or not models or any(m not in MODELS for m in models)
            or len(set(models)) != len(models)):
        raise ConfigError(f"train.models={models!r} must be a list of distinct names from "
                          f"{', '.join(MODELS)}")
    if "feature" not in models:
        raise ConfigError("train.models must include \"feature\": score uses the feature model")
    twins = train.get("twins", False)
    if not isinstance(twins, bool):
        raise ConfigError(f"train.twins={twins!r} must be true or false")
    feature_params = _params("train.feature", train.get("feature", {}),
                             _FEATURE_PARAMS | {"balance_context"})
    balance_context = feature_params.pop("balance_context", False)   # the training's, not
    if not isinstance(balance_context, bool):                         # the classifier's
        raise ConfigError(f"train.feature.balance_context={balance_context!r} must be true or "
                          "false")
    from ..models.feature_classifier import FeatureClassifier  # (scikit-learn: on demand)

    try:                                    # the estimator's own checks, before any work
        FeatureClassifier(**feature_params)._check_params()
    except ValueError as exc:
        raise ConfigError(f"train.feature: {exc}") from None
    cnn_params = _params("train.cnn", train.get("cnn", {}), _CNN_PARAMS)
    n_revs = cnn_params.get("n_revs", "auto")
    if n_revs != "auto" and (isinstance(n_revs, bool) or not isinstance(n_revs, int)
                             or not 1 <= n_revs <= 64):
        raise ConfigError(f"train.cnn.n_revs={n_revs!r} must be \"auto\" or an integer "
                          "1..64 (revolutions the network reads)")
    cnn_denoise = cnn_params.get("denoise", "none")
    if cnn_denoise != "none" and (not isinstance(cnn_denoise, str) or cnn_denoise not in RULES):
        raise ConfigError(f"train.cnn.denoise={cnn_denoise!r} must be \"none\" or one of "
                          f"{', '.join(RULES)} (wavelet-denoise the CNN's waveforms first)")
    ev = _table(raw, "evaluate")
    snrs = ev.get("snr_db", [0.0, 10.0, 20.0, 30.0, 40.0, "clean"])
    if not isinstance(snrs, list) or not snrs:
        raise ConfigError("evaluate.snr_db must be a non-empty list of dB values or \"clean\"")
    eval_snrs: list[float | None] = []
    for v in snrs:
        if v == "clean":
            eval_snrs.append(None)
        elif isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v):
            eval_snrs.append(float(v))
        else:
            raise ConfigError(f"evaluate.snr_db entry {v!r} must be a number of dB or "
                              "\"clean\"")
    if len(set(eval_snrs)) != len(eval_snrs):
        raise ConfigError("evaluate.snr_db has repeated values")
    transient, transient_test = _transient_sets(raw, gen_table, name, seed, machine)
    nuisance = _nuisance(ev.get("nuisance", {}), machine is not None)
    return RunConfig(transient=transient, transient_test=transient_test, name=name, seed=seed,
                     nuisance=nuisance,
                     generation=generation, test=test, probe=probe,
                     columns=columns, train_snr_db=train_snr, denoise=denoise,
                     train_clean_copy=clean_copy, train_snr_draws=draws,
                     one_plane_model=one_plane,
                     models=tuple(models), train_twins=twins,
                     feature_params=feature_params, balance_context=balance_context,
                     cnn_params=cnn_params, eval_snr_db=tuple(eval_snrs),
                     top_features=_int("evaluate.top_features", ev.get("top_features", 8), 1),
                     importance_repeats=_int("evaluate.importance_repeats",
                                             ev.get("importance_repeats", 1), 1),
                     source=source)


def _nuisance(table: Any, machine: bool) -> dict[str, Any] | None:
    """``[evaluate.nuisance]``: the nuisance-searched d' of ``records`` test records per
    fault (:func:`~rotorfault.simulate.nuisance_dprime`), or None when ``records = 0``."""
    out = {**NUISANCE_DEFAULTS, **_params("evaluate.nuisance", table, set(NUISANCE_DEFAULTS))}
    for key, low in (("records", 0), ("starts", 1), ("generations", 1), ("population", 1),
                     ("seed", 0)):
        _int(f"evaluate.nuisance.{key}", out[key], low)
    snr = out["snr_db"]
    if isinstance(snr, bool) or not isinstance(snr, int | float) or not math.isfinite(snr):
        raise ConfigError(f"evaluate.nuisance.snr_db={snr!r} must be a finite number of dB")
    out["snr_db"] = float(snr)
    if out["measure"] not in MEASURES:
        raise ConfigError(f"evaluate.nuisance.measure={out['measure']!r}; valid: "
                          f"{', '.join(MEASURES)}")
    if out["other_faults"] not in OTHER_FAULTS:
        raise ConfigError(f"evaluate.nuisance.other_faults={out['other_faults']!r}; valid: "
                          f"{', '.join(OTHER_FAULTS)}")
    if out["other_faults"] == "searched" and machine:
        raise ConfigError("evaluate.nuisance.other_faults = \"searched\" is implemented for "
                          "the presets; a machine run keeps \"kept\"")
    return out if out["records"] > 0 else None


def _transient_sets(raw: dict, gen_table: dict, name: str, seed: int,
                    machine: MachineDescription | None
                    ) -> tuple[GenerationConfig | None, GenerationConfig | None]:
    """The transient training and test generation configs of a ``[transient]`` section (the
    scenarios of ``[generate]``, the speed profile and sizes of ``[transient]``)."""
    if "transient" not in raw:
        return None, None
    tr = _table(raw, "transient")
    n = _int("transient.n_records", tr.get("n_records", 256), 1)
    t_seed = _int("transient.seed", tr.get("seed", seed + 10), 0)
    test_seed = _int("transient.test_seed", tr.get("test_seed", t_seed + 1), 0)
    if test_seed == t_seed:
        raise ConfigError(f"transient.test_seed={test_seed} must differ from transient.seed "
                          "(a held-out seed)")
    test_n = _int("transient.test_n_records", tr.get("test_n_records", max(n // 2, 32)), 1)
    profile = {k: tr[k] for k in _TRANSIENT_PROFILE_KEYS if k in tr}
    if machine is not None:
        return _machine_transient_sets(tr, profile, gen_table, name, machine, n, t_seed,
                                       test_n, test_seed)
    base = {k: v for k, v in gen_table.items() if k not in ("n_records", "seed", "name")}
    if "shard_size" in tr:
        base["shard_size"] = _int("transient.shard_size", tr["shard_size"], 1)
    if "presets" in tr:
        base["presets"] = tr["presets"]
        base.pop("speed", None)        # the ramp is set by [transient] alone
    train = parse_config({**base, "name": f"{name}-transient", "seed": t_seed,
                          "n_records": n, "transient": profile})
    test = parse_config({**base, "name": f"{name}-transient-test", "seed": test_seed,
                         "n_records": test_n, "transient": profile})
    return train, test


def _machine_transient_sets(tr: dict, profile: dict, gen_table: dict, name: str,
                            machine: MachineDescription, n: int, seed: int, test_n: int,
                            test_seed: int
                            ) -> tuple[MachineGenerationConfig, MachineGenerationConfig]:
    """A machine run's transient sets: its ``[generate]`` scenarios, each record a ramp
    between ``speed_ratio`` times the nominal machine's first critical
    (:mod:`rotorfault.simulate.machine_transient`)."""
    from ..simulate.machine_transient import check_machine_transient
    from ..simulate.transient_config import parse_transient

    if "presets" in tr:
        raise ConfigError("transient.presets applies to preset runs; a machine run's "
                          "run-ups are of its machine")
    base = {k: v for k, v in gen_table.items() if k not in ("n_records", "seed", "name")}
    if "shard_size" in tr:
        base["shard_size"] = _int("transient.shard_size", tr["shard_size"], 1)
    gen = parse_machine_generation(base, machine, name=f"{name}-transient")
    transient = parse_transient(profile)
    train = replace(gen, seed=seed, n_records=n, transient=transient)
    check_machine_transient(train)
    test = replace(train, name=f"{name}-transient-test", seed=test_seed, n_records=test_n)
    return train, test


def builtin_run_config_path(name: str = "default") -> Path:
    """Path of a built-in run config (``default``, ``study``, ``machine`` or ``transient``)."""
    path = Path(str(resources.files("rotorfault.pipelines") / "configs" / f"{name}.toml"))
    if not path.exists():
        raise ConfigError(f"no built-in run config {name!r}; valid: default, study, machine, "
                          "transient")
    return path


def load_run_config(path: str | Path | None = None, *,
                    machine: MachineDescription | None = None) -> RunConfig:
    """Read and validate a ``run`` config file (``None``: the built-in default, or the
    built-in ``machine`` config when a machine is given)."""
    if path is None:
        src = builtin_run_config_path("machine" if machine is not None else "default")
    else:
        src = Path(path)
    if not src.is_file():
        raise ConfigError(f"config {path} does not exist")
    try:
        raw = tomllib.loads(src.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{src}: not valid TOML ({exc})") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{src}: not a text file") from None
    where = (str(src) if path is not None else
             "built-in machine" if machine is not None else "built-in default")
    return parse_run_config(raw, source=where, machine=machine)


__all__ = ["COLUMN_SETS", "MODELS", "RunConfig", "builtin_run_config_path", "load_run_config",
           "machine_run_name", "parse_run_config"]
