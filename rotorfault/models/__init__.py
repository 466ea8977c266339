"""Model stage: multi-label classifiers that say which faults coexist, and their evaluation."""

from .feature_classifier import FeatureClassifier
from .importance import feature_ranking
from .metrics import expected_calibration_error, multilabel_report, reliability_curve
from .persistence import ModelFileError, load, read_card, save
from .splits import holdout_split
from .waveform_cnn import WaveformCNN, resample_to_revolutions

__all__ = ["FeatureClassifier", "ModelFileError", "WaveformCNN", "expected_calibration_error",
           "feature_ranking", "load", "multilabel_report", "reliability_curve",
           "holdout_split", "read_card", "resample_to_revolutions", "save"]
