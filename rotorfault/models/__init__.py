"""Model stage: multi-label classifiers that say which faults coexist, and their evaluation."""

from .feature_classifier import FeatureClassifier
from .metrics import multilabel_report

__all__ = ["FeatureClassifier", "multilabel_report"]
