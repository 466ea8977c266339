"""Model stage: multi-label classifiers that say which faults coexist, and their evaluation."""

from .feature_classifier import FeatureClassifier
from .metrics import multilabel_report
from .persistence import ModelFileError, load, read_card, save

__all__ = ["FeatureClassifier", "ModelFileError", "load", "multilabel_report", "read_card",
           "save"]
