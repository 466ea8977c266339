"""Model stage: multi-label classifiers that say which faults coexist, and their evaluation."""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the lazily imported names, for type checkers and IDEs
    from .feature_classifier import FeatureClassifier
    from .importance import feature_ranking
    from .metrics import expected_calibration_error, multilabel_report, reliability_curve
    from .persistence import ModelFileError, load, read_card, save
    from .splits import holdout_split
    from .waveform_cnn import (
        WaveformCNN,
        cnn_inputs,
        resample_to_revolutions,
        synchronous_residuals,
    )

#: Public name -> submodule that defines it. Imported on first access, so that importing
#: one submodule (the command line does) does not import the whole stage.
_EXPORTS: dict[str, str] = {
    "FeatureClassifier": "feature_classifier",
    "feature_ranking": "importance",
    "expected_calibration_error": "metrics",
    "multilabel_report": "metrics",
    "reliability_curve": "metrics",
    "ModelFileError": "persistence",
    "load": "persistence",
    "read_card": "persistence",
    "save": "persistence",
    "holdout_split": "splits",
    "WaveformCNN": "waveform_cnn",
    "resample_to_revolutions": "waveform_cnn",
    "cnn_inputs": "waveform_cnn",
    "synchronous_residuals": "waveform_cnn",
}

__all__ = ["FeatureClassifier", "ModelFileError", "WaveformCNN", "cnn_inputs",
           "expected_calibration_error", "feature_ranking", "load", "multilabel_report",
           "reliability_curve", "holdout_split", "read_card", "resample_to_revolutions", "save",
           "synchronous_residuals"]


def __getattr__(name: str) -> Any:
    """Import a public name from its submodule on first use (PEP 562)."""
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(import_module(f".{module}", __name__), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
