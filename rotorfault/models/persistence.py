"""Saving and loading models without arbitrary pickle, with a model card.

A saved model is a directory::

    model.skops   a FeatureClassifier, serialised by skops (no pickle; types checked on load)
    weights.pt    or a WaveformCNN's state_dict, loaded with ``torch.load(weights_only=True)``
    card.json     label names, feature columns or input layout, training-data fingerprint,
                  metrics, package and format versions, parameters, and the SHA-256 of the
                  model file

Loading refuses a model written by another rotorfault version or format, a file whose
checksum does not match the card (tampered or truncated), and any serialised type outside
:data:`TRUSTED_TYPES`.

Imports are deferred: skops (and through it scikit-learn) only when a feature model is saved
or loaded, torch only for a CNN, so that reading a card imports nothing beyond the standard
library.
"""

from __future__ import annotations

import hashlib
import importlib.abc
import json
import sys
import threading
from importlib.machinery import ModuleSpec
from pathlib import Path
from types import ModuleType
from typing import Any

from .. import __version__
from .._files import replacing_directory

FORMAT_VERSION = 1
MODEL_FILE = "model.skops"
WEIGHTS_FILE = "weights.pt"
CARD_FILE = "card.json"
#: Types a rotorfault model file may contain beyond skops' own defaults.
TRUSTED_TYPES = (
    "rotorfault.models.feature_classifier.FeatureClassifier",
    "rotorfault.models.binned_trees.QuantileBinnedTrees",
    "sklearn.ensemble._hist_gradient_boosting.predictor.TreePredictor",
)


class ModelFileError(ValueError):
    """A path is not a rotorfault model, or one this version cannot trust."""


#: The scikit-learn modules that import torch and dask while skops builds its default
#: trusted-type lists; skops leaves out every ``sklearn.externals`` type anyway.
_SKIPPED_SHIMS = frozenset({"sklearn.externals.array_api_compat.torch",
                            "sklearn.externals.array_api_compat.dask"})
_skops_lock = threading.Lock()


class _SkipShims(importlib.abc.MetaPathFinder):
    """Import finder that makes the modules of :data:`_SKIPPED_SHIMS` (only they, and so
    their submodules) unavailable."""

    def find_spec(self, fullname: str, path: Any = None,
                  target: ModuleType | None = None) -> ModuleSpec | None:
        if fullname in _SKIPPED_SHIMS:
            raise ModuleNotFoundError(f"{fullname} skipped while skops.io is imported",
                                      name=fullname)
        return None


def _skops_io() -> ModuleType:
    """``skops.io``, imported on first use without importing torch or dask.

    Importing ``skops.io`` lists its default trusted types by importing every module of
    scikit-learn (``sklearn.utils.all_estimators``); on the way it imports the array-API
    shims of :data:`_SKIPPED_SHIMS`, which import torch (seconds) and dask, although no type
    of them is listed (``all_estimators`` skips ``externals``). While skops is imported those
    modules are made unavailable, which ``pkgutil.walk_packages`` passes over: the trusted-type
    lists are the same (``tests/test_startup.py`` checks this), and so is what :func:`load`
    refuses. Where torch is already imported nothing is skipped.

    Returns
    -------
    module
        ``skops.io``.
    """
    if "skops.io" in sys.modules:
        return sys.modules["skops.io"]
    with _skops_lock:
        if "torch" in sys.modules or not _SKIPPED_SHIMS.isdisjoint(sys.modules):
            import skops.io
            return skops.io
        finder = _SkipShims()
        sys.meta_path.insert(0, finder)
        try:
            import skops.io
        finally:
            sys.meta_path.remove(finder)
        return skops.io


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def save(model: Any, path: str | Path, *, metrics: dict | None = None,
         data_fingerprint: str | None = None, extra: dict | None = None) -> Path:
    """Save a fitted model and its card to the directory ``path`` (replaced atomically).

    Parameters
    ----------
    model : FeatureClassifier
        A fitted estimator.
    path : path
        Target directory.
    metrics : dict, optional
        Evaluation figures to record on the card (JSON-serialisable).
    data_fingerprint : str, optional
        Fingerprint of the training data (e.g. the dataset config's).
    extra : dict, optional
        More card fields (JSON-serialisable).

    Returns
    -------
    path : Path
    """
    if not hasattr(model, "thresholds_"):
        raise ModelFileError("only fitted rotorfault models can be saved (call fit first)")
    target = Path(path)
    if target.exists() and not (target / CARD_FILE).exists():
        raise ModelFileError(f"{target} exists and is not a rotorfault model; refusing to "
                             "replace it")
    from .waveform_cnn import WaveformCNN

    cnn = isinstance(model, WaveformCNN)
    with replacing_directory(target) as tmp:
        if cnn:
            import torch

            torch.save(model.network_.state_dict(), tmp / WEIGHTS_FILE)
            model_file = WEIGHTS_FILE
        else:
            _skops_io().dump(model, tmp / MODEL_FILE)
            model_file = MODEL_FILE
        card = {
            "format_version": FORMAT_VERSION, "rotorfault_version": __version__,
            "model_class": f"{type(model).__module__}.{type(model).__qualname__}",
            "label_names": list(model.label_names_),
            "model_file": model_file,
            "feature_columns": [str(c) for c in getattr(model, "feature_names_in_", [])],
            "input_layout": ([int(model.n_channels_), int(model.n_points_)] if cnn else None),
            "n_features": int(model.n_features_in_),
            "thresholds": [float(t) for t in model.thresholds_],
            "params": {k: v for k, v in model.get_params().items()
                       if isinstance(v, str | int | float | bool | type(None))},
            "training_data_fingerprint": data_fingerprint,
            "metrics": metrics or {},
            "sha256": _sha256(tmp / model_file),
            **(extra or {}),
        }
        (tmp / CARD_FILE).write_text(json.dumps(card, indent=2, sort_keys=True, default=str))
    return target


def read_card(path: str | Path) -> dict[str, Any]:
    """The model card of a saved model (no model code is loaded)."""
    card_path = Path(path) / CARD_FILE
    if not card_path.exists():
        raise ModelFileError(f"{path} is not a rotorfault model (no {CARD_FILE})")
    try:
        card = json.loads(card_path.read_text())
    except json.JSONDecodeError:
        raise ModelFileError(f"{card_path} is not valid JSON: the model is damaged") from None
    if card.get("format_version") != FORMAT_VERSION:
        raise ModelFileError(f"{path}: model format {card.get('format_version')} is not "
                             f"supported (this rotorfault reads format {FORMAT_VERSION})")
    if card.get("rotorfault_version") != __version__:
        raise ModelFileError(f"{path} was saved by rotorfault {card.get('rotorfault_version')}"
                             f"; this is {__version__}: retrain, or load it with that version")
    return card


def load(path: str | Path):
    """Load a model saved by :func:`save`, after checking its card, checksum and types.

    Returns
    -------
    model : FeatureClassifier
    """
    card = read_card(path)
    model_file = card.get("model_file", MODEL_FILE)
    if model_file not in (MODEL_FILE, WEIGHTS_FILE):
        raise ModelFileError(f"{path}: unknown model file {model_file!r} on the card")
    model_path = Path(path) / model_file
    if not model_path.exists():
        raise ModelFileError(f"{path}: {model_file} is missing")
    if _sha256(model_path) != card.get("sha256"):
        raise ModelFileError(f"{path}: {model_file} does not match its card's checksum "
                             "(modified or truncated); refusing to load it")
    if model_file == WEIGHTS_FILE:
        return _load_cnn(card, model_path)
    sio = _skops_io()
    from skops.io.exceptions import UntrustedTypesFoundException

    # One pass over the file: skops refuses, before it builds anything, every type beyond its
    # defaults and TRUSTED_TYPES; the types are listed (a second pass) only to say which.
    try:
        return sio.load(model_path, trusted=list(TRUSTED_TYPES))
    except UntrustedTypesFoundException:
        untrusted = sio.get_untrusted_types(file=model_path)
        unknown = [t for t in untrusted if t not in TRUSTED_TYPES]
        raise ModelFileError(f"{path}: {MODEL_FILE} contains types this version does not "
                             f"trust: {', '.join(unknown)}") from None
    except Exception as exc:  # noqa: BLE001 - any parse failure means a damaged file
        raise ModelFileError(f"{path}: {MODEL_FILE} cannot be read ({exc})") from None


def _load_cnn(card: dict, weights: Path):
    import numpy as np
    import torch

    from .waveform_cnn import WaveformCNN, _network

    params = {k: v for k, v in card["params"].items()
              if k in WaveformCNN().get_params()}
    model = WaveformCNN(**params)
    n_channels, n_points = card["input_layout"]
    net = _network(n_channels, len(card["label_names"]), model.width)
    try:
        state = torch.load(weights, weights_only=True, map_location="cpu")
        net.load_state_dict(state)
    except Exception as exc:  # noqa: BLE001 - any failure means a damaged or foreign file
        raise ModelFileError(f"{weights} cannot be loaded as this network ({exc})") from None
    net.eval()
    model.network_ = net
    model.label_names_ = list(card["label_names"])
    model.n_channels_, model.n_points_ = n_channels, n_points
    model.n_features_in_ = n_channels * n_points
    model.thresholds_ = np.asarray(card["thresholds"], dtype=float)
    return model
