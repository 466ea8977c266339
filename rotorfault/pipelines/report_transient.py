"""The transient section of the run report: the run-up model's per-label scores beside the
steady model's (``metrics["transient"]``, written by
:func:`~rotorfault.pipelines.transient_run.run_transient`)."""

from __future__ import annotations

from collections.abc import Mapping

from .report_format import _esc, _int, _note, _num, _table
from .report_visibility import _label_table

#: Per-label scores of each model's block, in table order (then its accuracy at the SNR).
_COLUMNS = ("accuracy", "recall", "false_alarm_rate", "roc_auc", "recall_at_5pct_fa")
#: Heading id and title of the section.
TRANSIENT_ID = "transient"
TRANSIENT_TITLE = "Diagnosis from run-ups (transient model)"


def validate_transient(where: str, section) -> None:
    """Raise ``ValueError`` (one line) unless ``section`` has what the section reads."""
    if not isinstance(section, Mapping):
        raise ValueError(f"{where} must be a mapping, got {type(section).__name__}")
    for key in ("transient_model", "n_train", "n_test"):
        if key not in section:
            raise ValueError(f"{where} lacks {key!r}")
    if not isinstance(section["transient_model"].get("per_label"), Mapping):
        raise ValueError(f"{where}['transient_model'] lacks 'per_label'")


def transient_section(metrics: Mapping, labels) -> str:
    """HTML of the transient section (empty when the run had no ``[transient]``)."""
    tr = metrics.get("transient")
    if not tr:
        return ""
    snr = str(tr.get("compare_snr_db", "10"))
    model = tr["transient_model"]
    steady = tr.get("steady_model") or {}
    s_lab = steady.get("per_label") or {}
    s_acc = (steady.get("label_accuracy_by_snr") or {}).get(snr, {})
    t_acc = (model.get("label_accuracy_by_snr") or {}).get(snr, {})
    head = ["label", *(["accuracy", "recall", "false alarms", "ROC AUC", "recall at 5 % FA",
                        f"accuracy {snr} dB"] * 2)]
    groups = [("", 1), ("transient model (run-ups)", 6), ("steady model (snapshots)", 6)]
    rows = []
    for lab in labels:
        t = model["per_label"].get(lab, {})
        s = s_lab.get(lab, {})
        rows.append([f"<b>{_esc(lab)}</b>",
                     *(_num(t.get(k)) for k in _COLUMNS), _num(t_acc.get(lab)),
                     *(_num(s.get(k)) for k in _COLUMNS), _num(s_acc.get(lab))])
    lo, hi = tr.get("speed_ratio", [float("nan")] * 2)
    machine = (metrics.get("machine") or {}).get("name")
    whose, of = (("the machine's (nominal) first critical", f"machine {_esc(repr(machine))}")
                 if machine else ("each rotor's first critical",
                                  f"presets {_esc(', '.join(tr.get('presets', [])))}"))
    facts = (f"{_esc(tr.get('profile', 'run_up')).replace('_', '-')} from {_num(lo, 2)} to "
             f"{_num(hi, 2)} times {whose} in {_num(tr.get('ramp_s'), 2)} s"
             f" at {_int(tr.get('fs_hz'))} Hz, {of}"
             f"; {_int(tr['n_train'])} train &middot; {_int(tr['n_test'])} test run-ups "
             f"(exact match {_num(model.get('exact_match'))}).")
    note = _note("Both models over all SNRs of their own test sets, which hold the same fault "
                 "mix (every fault combination equally, severities drawn alike; a run-up's at "
                 "the top of its ramp). False alarms: share of records without the fault "
                 "called faulty; recall at 5 % FA: the recall at the threshold that calls "
                 "at most 5 % of them faulty (from the probabilities). A breathing crack "
                 "shows as a 2X resonance at half the critical speed, which every run-up "
                 "passes and a steady snapshot under a large unbalance hides.")
    return (f'<section>\n<h2 id="{TRANSIENT_ID}">{_esc(TRANSIENT_TITLE)}</h2>\n<p>{facts}</p>'
            f"{_table(head, rows, groups, seps={1, 7})}{note}{_visibility(model, labels)}"
            "\n</section>")


def _visibility(model: Mapping, labels) -> str:
    """The run-up model against the ideal observer (d' from the run-up twins)."""
    vis = model.get("visibility")
    if not vis:
        return ""
    present = [lab for lab in labels if lab in vis.get("labels", {})]
    note = _note("d' from each test run-up's twin without the fault, integrated under the same "
                 "profile: the effect less its mean and 1X line in every shaft revolution (an "
                 "unknown unbalance explains any slowly varying 1X), over the noise, on the "
                 "probes the model reads. Ideal a90: the d' where an observer that knew both "
                 "waveforms reaches recall 0.9 at the model's false-alarm rate.")
    em = vis.get("exact_match_visible") or {}
    share = vis.get("share_visible") or {}
    rows = [[_esc(k), _num(v.get("exact_match")), _int(v.get("n")), _num(share.get(k))]
            for k, v in em.items()]
    em_table = _table(["SNR (dB)", "exact match, visible records", "n visible",
                       "share visible"], rows) if rows else ""
    return ("<h3>Run-ups against what the physics makes visible</h3>"
            f"{note}{_label_table({'transient model': model}, present)}{em_table}")


__all__ = ["TRANSIENT_ID", "TRANSIENT_TITLE", "transient_section", "validate_transient"]
