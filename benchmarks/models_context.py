"""Context-only classifiers of ``bench_models.py``: how well speed, preset and medium alone
predict each fault label (issue 11 part 3: they must not, AUC <= 0.6), on the labels as they
are and as the run's feature models weight them (``balance_context``)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from models_data import RUN
from models_report import Report

from rotorfault.models.context import GOAL_CONTEXT_AUC, context_auc, record_balance_weights
from rotorfault.simulate.labels import FAULT_LABELS
from rotorfault.simulate.training_twins import twin_groups

#: Inputs of the context-only classifiers (preset and medium one-hot in every one).
CONTEXT_INPUTS = {"speed ratio, preset, medium": ("speed_ratio",),
                  "speed (rpm), preset, medium": ("speed_rpm",),
                  "speed ratio + rpm, preset, medium": ("speed_ratio", "speed_rpm")}
#: The row of the weighted training set (its inputs: every context column).
WEIGHTED = "weighted train"


def context_table(rep: Report, tr_meta: pd.DataFrame, te_meta: pd.DataFrame, seed: int
                  ) -> dict[tuple[str, str], dict[str, float]]:
    """Print the context-only AUC of each input set on both sets (and, where the run
    balances the context, on the weighted training set); returns
    ``(set, inputs) -> label -> AUC``.  ``tr_meta``: the good training records, their
    training twins included, as the run's ``context_auc`` (a record and its twins share a
    fold)."""
    def labels(meta: pd.DataFrame) -> pd.DataFrame:
        return meta[list(FAULT_LABELS)].astype(int).reset_index(drop=True)

    tr, te = tr_meta.reset_index(drop=True), te_meta.reset_index(drop=True)
    groups = {"train": twin_groups(tr, tr["record_id"].to_numpy()), "test": None}
    context = {(role, name): context_auc(meta, labels(meta), speed_columns=cols, seed=seed,
                                         groups=groups[role])
               for role, meta in (("train", tr), ("test", te))
               for name, cols in CONTEXT_INPUTS.items()}
    if RUN.balance_context:
        name = list(CONTEXT_INPUTS)[-1]
        context[(WEIGHTED, name)] = context_auc(
            tr, labels(tr), speed_columns=CONTEXT_INPUTS[name], seed=seed,
            sample_weight=record_balance_weights(tr, labels(tr)), groups=groups["train"])
    rep.table(pd.DataFrame([{"set": role, "inputs": name, **{f"AUC {lab}": v[lab]
                                                             for lab in FAULT_LABELS}}
                            for (role, name), v in context.items()]),
              f"context-only classifiers (goal: AUC <= {GOAL_CONTEXT_AUC} for every label)",
              note="cross-validated ROC-AUC (5 folds) of a gradient-boosted tree model per "
                   "label that sees only the record's context: speed ratio (and speed in "
                   "rpm), preset and medium, on the final labels of the good records (the "
                   "training set's twins included, each in its record's fold). 0.5: the "
                   "context says nothing about the label; above the goal a model can "
                   "learn the fault from where the record was drawn instead of from its "
                   "vibration. The weighted row: fitted and scored under the weights the "
                   "run's feature models train with (balance_context), which give every "
                   "label the same prevalence in every cell of preset, medium, speed-ratio "
                   "bin and speed bin; the test set keeps its physics (a housing lifts "
                   "only near the critical or at speed).")
    return context


def context_goal_rows(context: dict[tuple[str, str], dict[str, float]]) -> list[dict]:
    """Rows of the goals table: the worst label of each context classifier on the train
    set (and on the weighted train set)."""
    rows = []
    for (role, name), aucs in context.items():
        if role == "test":
            continue
        worst = max(aucs, key=lambda lab: -np.inf if np.isnan(aucs[lab]) else aucs[lab])
        rows.append({"goal": f"context-only AUC <= {GOAL_CONTEXT_AUC} for every label",
                     "model": f"context ({name}), {role} set", "value": aucs[worst],
                     "detail": f"worst {worst}; " + ", ".join(
                         f"{lab} {v:.3f}" for lab, v in aucs.items()),
                     "result": "PASS" if aucs[worst] <= GOAL_CONTEXT_AUC else "MISS"})
    return rows
