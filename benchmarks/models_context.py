"""Context-only classifiers of ``bench_models.py``: how well speed, preset and medium alone
predict each fault label (issue 11 part 3: they must not, AUC <= 0.6)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from models_report import Report
from sklearn.metrics import roc_auc_score

from rotorfault.simulate.labels import FAULT_LABELS

#: Context alone (speed, preset, medium) must not predict a label: cross-validated ROC-AUC.
GOAL_CONTEXT_AUC = 0.6
#: Inputs of the context-only classifiers (preset and medium one-hot in every one).
CONTEXT_INPUTS = {"speed ratio, preset, medium": ("speed_ratio",),
                  "speed (rpm), preset, medium": ("speed_rpm",),
                  "speed ratio + rpm, preset, medium": ("speed_ratio", "speed_rpm")}


def context_auc(meta: pd.DataFrame, speed_columns=("speed_ratio", "speed_rpm"), *,
                folds: int = 5, seed: int = 0) -> dict[str, float]:
    """Cross-validated ROC-AUC, per fault label (the final labels), of a classifier that sees
    only the context of a record: the speed columns, the preset and the medium (one-hot).
    A gradient-boosted tree model per label (``folds``-fold stratified, out-of-fold
    probabilities), so any shape of dependence counts; 0.5 = the context says nothing about
    the label.  NaN for a label with one class only."""
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.model_selection import StratifiedKFold, cross_val_predict

    X = meta[list(speed_columns)].astype(float).assign(
        fluid=meta["fluid"].to_numpy(dtype=float))
    for preset in sorted(meta["preset"].unique())[1:]:
        X[f"preset_{preset}"] = (meta["preset"].to_numpy() == preset).astype(float)
    out = {}
    for label in FAULT_LABELS:
        y = meta[label].to_numpy().astype(int)
        if np.unique(y).size < 2 or np.bincount(y).min() < folds:
            out[label] = np.nan
            continue
        model = HistGradientBoostingClassifier(max_iter=100, learning_rate=0.1,
                                               max_leaf_nodes=15, random_state=seed)
        cv = StratifiedKFold(folds, shuffle=True, random_state=seed)
        p = cross_val_predict(model, X.to_numpy(), y, cv=cv, method="predict_proba")[:, 1]
        out[label] = float(roc_auc_score(y, p))
    return out


def context_table(rep: Report, tr_meta: pd.DataFrame, te_meta: pd.DataFrame, seed: int
                  ) -> dict[tuple[str, str], dict[str, float]]:
    """Print the context-only AUC of each input set on both sets; returns
    ``(set, inputs) -> label -> AUC``."""
    context = {(role, name): context_auc(meta, cols, seed=seed)
               for role, meta in (("train", tr_meta), ("test", te_meta))
               for name, cols in CONTEXT_INPUTS.items()}
    rep.table(pd.DataFrame([{"set": role, "inputs": name, **{f"AUC {lab}": v[lab]
                                                             for lab in FAULT_LABELS}}
                            for (role, name), v in context.items()]),
              f"context-only classifiers (goal: AUC <= {GOAL_CONTEXT_AUC} for every label)",
              note="cross-validated ROC-AUC (5 folds) of a gradient-boosted tree model per "
                   "label that sees only the record's context: speed ratio (and speed in "
                   "rpm), preset and medium, on the final labels of the good records. 0.5: "
                   "the context says nothing about the label; above the goal a model can "
                   "learn the fault from where the record was drawn instead of from its "
                   "vibration.")
    return context


def context_goal_rows(context: dict[tuple[str, str], dict[str, float]]) -> list[dict]:
    """Rows of the goals table: the worst label of each context classifier on the train
    set."""
    rows = []
    for (role, name), aucs in context.items():
        if role != "train":
            continue
        worst = max(aucs, key=lambda lab: -np.inf if np.isnan(aucs[lab]) else aucs[lab])
        rows.append({"goal": f"context-only AUC <= {GOAL_CONTEXT_AUC} for every label",
                     "model": f"context ({name}), train set", "value": aucs[worst],
                     "detail": f"worst {worst}; " + ", ".join(
                         f"{lab} {v:.3f}" for lab, v in aucs.items()),
                     "result": "PASS" if aucs[worst] <= GOAL_CONTEXT_AUC else "MISS"})
    return rows
