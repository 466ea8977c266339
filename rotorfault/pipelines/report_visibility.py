"""The run report's section on fault visibility: each model's probability of detection
against the ideal observer's d' (MIL-HDBK-1823A style), its a90 and false alarms, and the
exact match over the records whose faults are all visible."""

from __future__ import annotations

from collections.abc import Mapping
from numbers import Real

from ..models.visibility import UNBALANCE_KIND_NOTE
from .report_figures import _pod_figure
from .report_format import (
    _check_kind,
    _esc,
    _fail_missing,
    _int,
    _note,
    _num,
    _require,
    _snr_position,
    _table,
)

_BIN_KEYS = ("dprime_lo", "dprime_hi", "n", "recall")


def validate_visibility(where: str, vis) -> None:
    """Check a ``visibility`` mapping of the metrics (``labels``, ``exact_match_visible``);
    raise ``ValueError`` naming the key that is wrong."""
    _require(where, vis, {"labels": dict, "exact_match_visible": dict})
    for lab, res in vis["labels"].items():
        at = f"{where}['labels'][{lab!r}]"
        _require(at, res, ("a90", "false_alarm_rate", "pod_curve"))
        for key in ("a90", "false_alarm_rate"):
            if res[key] is not None:
                _check_kind(f"{at}[{key!r}]", res[key], Real)
        for name in ("pod_curve", "ideal_curve"):
            if name not in res:
                continue
            _check_kind(f"{at}[{name!r}]", res[name], list)
            for i, row in enumerate(res[name]):
                for key in _BIN_KEYS:
                    if not isinstance(row, Mapping) or key not in row:
                        _fail_missing(f"{at}[{name!r}][{i}]", key)
    for key, row in vis["exact_match_visible"].items():
        _snr_position(f"{where}['exact_match_visible']", key)
        _require(f"{where}['exact_match_visible'][{key!r}]", row, ("exact_match", "n"))
    if vis.get("harmonic_share") is not None:
        _validate_share(f"{where}['harmonic_share']", vis["harmonic_share"])
    by = vis.get("exact_match_visible_by")
    if by is None:
        return
    _check_kind(f"{where}['exact_match_visible_by']", by, dict)
    for gname, values in by.items():
        _check_kind(f"{where}['exact_match_visible_by'][{gname!r}]", values, dict)
        for value, snrs in values.items():
            at = f"{where}['exact_match_visible_by'][{gname!r}][{value!r}]"
            _check_kind(at, snrs, dict)
            for key, row in snrs.items():
                _snr_position(at, key)
                _require(f"{at}[{key!r}]", row, ("exact_match", "n"))


def _validate_share(where: str, rep) -> None:
    """Check a ``harmonic_share`` mapping (:func:`~rotorfault.models.share_report.
    share_report`)."""
    _require(where, rep, {"labels": dict, "exact_match_distinct": dict})
    for lab, res in rep["labels"].items():
        at = f"{where}['labels'][{lab!r}]"
        _require(at, res, {"recall_by_share": list})
        for i, row in enumerate(res["recall_by_share"]):
            for key in ("share_lo", "share_hi", "n", "recall"):
                if not isinstance(row, Mapping) or key not in row:
                    _fail_missing(f"{at}['recall_by_share'][{i}]", key)
    for key, row in rep["exact_match_distinct"].items():
        _snr_position(f"{where}['exact_match_distinct']", key)
        _require(f"{where}['exact_match_distinct'][{key!r}]", row, ("exact_match", "n"))


#: Keys of each fault's row of ``visibility_nuisance`` (:func:`~rotorfault.models.
#: nuisance_summary.nuisance_summary`) that the report reads.
_NUISANCE_KEYS = ("n", "median_dprime_twin", "median_dprime_nuisance", "share_visible_twin",
                  "share_visible_nuisance", "model_false_alarm_rate", "model_recall",
                  "ideal_recall_twin", "ideal_recall_nuisance")


def validate_nuisance(where: str, nuis) -> None:
    """Check a ``visibility_nuisance`` mapping of the metrics; raise ``ValueError`` naming the
    key that is wrong."""
    _require(where, nuis, {"snr_db": Real, "measure": str, "starts": Real,
                           "visible_dprime": Real, "labels": dict})
    for lab, row in nuis["labels"].items():
        _require(f"{where}['labels'][{lab!r}]", row, dict.fromkeys(_NUISANCE_KEYS, Real))


def _label_table(models: Mapping, labels: list[str]) -> str:
    head = ["fault"]
    groups: list[tuple[str, int]] = [("", 1)]
    seps = set()
    for mname in models:
        seps.add(len(head))
        head += ["present", "a90", "ideal a90", "false alarms", "recall d'&lt;1",
                 "ideal d'&lt;1"]
        groups.append((_esc(mname), 6))
    rows = []
    for lab in labels:
        row = [f"<b>{_esc(lab)}</b>"]
        for model in models.values():
            res = (model.get("visibility") or {}).get("labels", {}).get(lab)
            if not res:
                row += ["&ndash;"] * 6
                continue
            blind = res.get("blind") or {}
            row += [_int(res.get("n_present")),
                    "never" if res["a90"] is None else _num(res["a90"], 1),
                    "&ndash;" if res.get("ideal_a90") is None else _num(res["ideal_a90"], 1),
                    _num(res["false_alarm_rate"]),
                    f"{_num(blind.get('recall'))} <small>(n {_int(blind.get('n'))})</small>",
                    _num(blind.get("ideal_recall"))]
        rows.append(row)
    return _table(head, rows, groups, seps)


def _snr_table(models: Mapping) -> str:
    keys = sorted({k for m in models.values()
                   for k in ((m.get("visibility") or {}).get("exact_match_visible") or {})},
                  key=lambda k: _snr_position("", k))
    head = ["SNR (dB)"]
    groups: list[tuple[str, int]] = [("", 1)]
    seps = set()
    for mname in models:
        seps.add(len(head))
        head += ["exact match", "visible only", "n visible", "share visible"]
        groups.append((_esc(mname), 4))
    rows = []
    for key in keys:
        row = [key]
        for model in models.values():
            vis = model.get("visibility") or {}
            em = vis.get("exact_match_visible", {}).get(key)
            everyone = model["by_snr"]["raw"].get(key)
            if isinstance(everyone, Mapping):
                everyone = everyone.get("exact_match")
            row += ([_num(everyone), _num(em["exact_match"]), _int(em["n"]),
                     _num(vis.get("share_visible", {}).get(key))] if em
                    else ["&ndash;"] * 4)
        rows.append(row)
    return _table(head, rows, groups, seps)


def visibility_section(metrics: Mapping) -> str:
    """Body of the report's ``visibility`` section (a note where no model has one)."""
    models = {m: model for m, model in metrics["models"].items() if model.get("visibility")}
    if not models:
        return _note("No fault visibilities in the metrics: the test set was made without "
                     "its one-fault-removed twins (rotorfault run makes them).")
    labels = [lab for lab in metrics["labels"]
              if any(lab in m["visibility"]["labels"] for m in models.values())]
    first = next(iter(models.values()))["visibility"]
    threshold = float(first.get("visible_dprime", 10.0))
    note = _note(
        "d' of a fault in a record at an SNR: the norm of its effect (the record less its twin "
        "without the fault, both noise-free, less their mean and 1X line per channel) over the "
        "noise standard deviation, summed over the channels the model reads. An ideal "
        "detector that knew both waveforms detects it with recall Phi(d' - z<sub>alpha</sub>) "
        "at false-alarm rate alpha: 0.9 at 5 % needs d' = 2.9. a90: the d' where the model's "
        "recall reaches 0.9 (interpolated over the bins of the recall made non-decreasing: "
        "bins that fall below an earlier one pooled). Below d' = 1 no detector sees the "
        "fault: a model's recall there above the ideal observer's means leaked labels.")
    em_note = _note(
        f"Exact match over the records whose present crack, rub and looseness all have d' "
        f"&ge; {threshold:g} (records with none of them included), against over all records.")
    return (note + _pod_figure(models, labels) + _label_table(models, labels)
            + "<h3>Exact match over visible records</h3>" + em_note + _snr_table(models)
            + _group_section(models) + _share_section(models, labels)
            + _orbit_section(metrics, labels)
            + _locked_section(metrics, labels) + _nuisance_section(metrics))


#: Titles of the groupings of ``exact_match_visible_by`` not shown by their own name.
_GROUP_TITLES = {"preset_unbalance": "preset, unbalance"}


def _group_section(models: Mapping) -> str:
    """Exact match over the visible records inside each group of each model's
    ``exact_match_visible_by`` (by preset, by fault-grade unbalance): the kinds of record
    where the visible shortfall sits; empty where no model has groups."""
    grouped = {m: model["visibility"]["exact_match_visible_by"] for m, model in models.items()
               if model["visibility"].get("exact_match_visible_by")}
    if not grouped:
        return ""
    keys = sorted({k for by in grouped.values() for values in by.values()
                   for snrs in values.values() for k in snrs},
                  key=lambda k: _snr_position("", k))
    head = ["model", "group", ""] + [k if k == "clean" else f"{k} dB" for k in keys]
    rows = []
    for mname, by in grouped.items():
        for gname, values in by.items():
            for value, snrs in values.items():
                rows.append([_esc(mname), _esc(_GROUP_TITLES.get(gname, gname)), _esc(value)]
                            + [f"{_num(snrs[k]['exact_match'])} <small>(n "
                               f"{_int(snrs[k]['n'])})</small>" if k in snrs else "&ndash;"
                               for k in keys])
    note = _note(
        "The same exact match over visible records inside each kind of record: by preset "
        "(or machine), by whether the record's unbalance is fault grade, and by both. "
        + _esc(UNBALANCE_KIND_NOTE))
    return "<h3>Visible records by kind</h3>" + note + _table(head, rows)


def _share_section(models: Mapping, labels: list[str]) -> str:
    """Recall of the visible faults by their share of the record's own harmonic content, and
    the exact match over the records whose faults are all visible and distinct (each model's
    ``visibility.harmonic_share``); empty where no model has one."""
    shared = {m: model["visibility"]["harmonic_share"] for m, model in models.items()
              if isinstance(model["visibility"].get("harmonic_share"), Mapping)}
    if not shared:
        return ""
    rows = []
    bins: list[tuple[float, float]] = []
    for mname, rep in shared.items():
        for lab in labels:
            curve = (rep.get("labels", {}).get(lab) or {}).get("recall_by_share") or []
            bins = bins or [(b["share_lo"], b["share_hi"]) for b in curve]
            if curve:
                rows.append([_esc(mname), f"<b>{_esc(lab)}</b>"]
                            + [f"{_num(b['recall'])} <small>(n {_int(b['n'])})</small>"
                               for b in curve])
    head = ["model", "fault"] + [f"&ge; {lo:g}" if hi is None or hi == float("inf")
                                 else f"{lo:g}-{hi:g}" for lo, hi in bins]   # JSON: inf null
    first = next(iter(shared.values()))
    keys = sorted({k for rep in shared.values() for k in rep.get("exact_match_distinct", {})},
                  key=lambda k: _snr_position("", k))
    em_rows = [[_esc(mname)] + [f"{_num(rep['exact_match_distinct'][k]['exact_match'])} "
                                f"<small>(n {_int(rep['exact_match_distinct'][k]['n'])})"
                                f"</small>" if k in rep.get("exact_match_distinct", {})
                                else "&ndash;" for k in keys]
               for mname, rep in shared.items()]
    note = _note(
        "Recall of the visible faults (d' &ge; "
        f"{float(first.get('visible_dprime', 10.0)):g}, every SNR together) by the share of "
        "the record's own content outside its mean and 1X that the fault makes: 1 where it "
        "makes all of it, 0.05 where it changes by 5 % lines the healthy rotor makes anyway "
        "(an oil film's 2X, a rub's harmonics), which a rotor a few per cent softer makes as "
        "well. Then the exact match over the records whose present faults are all visible "
        f"and make at least {float(first.get('distinct_share', 0.3)):g} of it.")
    return ("<h3>Visible faults masked by the rotor's own lines</h3>" + note
            + _table(head, rows)
            + _table(["model"] + [k if k == "clean" else f"{k} dB" for k in keys], em_rows))


def _nuisance_section(metrics: Mapping) -> str:
    """The feature model on a few test records per fault against the ideal observer, with
    d' against the twin and against the nearest fault-free record over the unknown
    parameters; empty where the run made no such search (``[evaluate.nuisance]``)."""
    nuis = metrics.get("visibility_nuisance")
    if not nuis or not nuis.get("labels"):
        return ""
    head = ["fault", "records", "median d' twin", "median d' nearest", "visible twin",
            "visible nearest", "false alarms", "model recall", "ideal recall twin",
            "ideal recall nearest"]
    rows = [[f"<b>{_esc(lab)}</b>", _int(g["n"]), _num(g["median_dprime_twin"], 1),
             _num(g["median_dprime_nuisance"], 1), _num(g["share_visible_twin"]),
             _num(g["share_visible_nuisance"]), _num(g["model_false_alarm_rate"]),
             _num(g["model_recall"]), _num(g["ideal_recall_twin"]),
             _num(g["ideal_recall_nuisance"])] for lab, g in nuis["labels"].items()]
    note = _note(
        f"d' at {_num(nuis['snr_db'], 0)} dB ({_esc(nuis['measure'])} measure) of a few test "
        "records per fault against their twin (every other parameter exact) and against the "
        "nearest fault-free record found over the parameters a detector does not know (the "
        "unbalance, the supports, the damping, the other faults' parameters, each within the "
        f"range the generator draws it from; {_int(nuis['starts'])} search(es) per record; "
        + ("every combination of the other faults' presence searched too). "
           if nuis.get("other_faults") == "searched" else
           "the other faults present as in the record). ") +
        "The nearest record's d' bounds what a detector that does not know them can reach; "
        f"'visible': d' &ge; {_num(nuis['visible_dprime'], 0)}. Ideal recall: an ideal "
        "observer's at the model's false-alarm rate. A model near the nearest-record ideal "
        "is at the limit of what a steady record shows.")
    return ("<h3>Against the nearest fault-free record (feature model)</h3>" + note
            + _table(head, rows))


def _orbit_section(metrics: Mapping, labels: list[str]) -> str:
    """The feature model against the orbit-aware d' (a change of the 1X orbit's shape
    counts), beside the per-channel d' above; empty where the metrics have none."""
    return _supplement_section(
        metrics, labels, "visibility_orbit", "orbit",
        "With the 1X orbit's shape counted (feature model)",
        "The d' above removes a 1X line from each channel on its own, and with it any change a "
        "fault makes to the shape of the 1X orbit. An unknown unbalance of a rotor with one "
        "unbalance plane scales and turns its 1X orbit but cannot change that shape; the "
        "orbit-aware d' removes only that (one complex factor times the twin's 1X orbit) and a "
        "mean per channel. A model that 'sees' a fault below d' = 1 of the first kind but not "
        "of the second reads the orbit's shape, a physical signature. Exact match over the "
        "records visible by the orbit-aware d': ")


def _locked_section(metrics: Mapping, labels: list[str]) -> str:
    """The feature model against the shaft-locked d' (only the lines a fault locks to the
    shaft count); empty where the metrics have none."""
    return _supplement_section(
        metrics, labels, "visibility_locked", "locked",
        "Only the lines locked to the shaft counted (feature model)",
        "Where a record's motion is quasi-periodic (a rubbing rotor whirling at its own "
        "frequency), any change of the record moves that whirl, and the twin difference of "
        "the d' above is mostly the moved whirl, which no detector can tell from a rub of "
        "slightly other parameters. The shaft-locked d' counts only the orders 0.5X-10X in "
        "steps of 0.5X (not 1X) of the twin difference: a lower bound of the d' above. "
        "Exact match over the records visible by the shaft-locked d': ")


def _supplement_section(metrics: Mapping, labels: list[str], key: str, tag: str, title: str,
                        text: str) -> str:
    """One variant d' (``metrics[key]``) beside the contract's: a90, the lowest bin, the
    false alarms and the exact match over the records it calls visible."""
    other = metrics.get(key)
    plain = metrics.get("visibility")
    if not other or not plain:
        return ""
    head = ["fault", "a90", f"a90 ({tag})", "recall d'&lt;1", f"recall d'&lt;1 ({tag})",
            "false alarms"]
    rows = []
    for lab in labels:
        a, b = plain["labels"].get(lab), other["labels"].get(lab)
        if not a or not b:
            continue
        ba, bb = a.get("blind") or {}, b.get("blind") or {}
        rows.append([f"<b>{_esc(lab)}</b>",
                     "never" if a["a90"] is None else _num(a["a90"], 1),
                     "never" if b["a90"] is None else _num(b["a90"], 1),
                     f"{_num(ba.get('recall'))} <small>(n {_int(ba.get('n'))})</small>",
                     f"{_num(bb.get('recall'))} <small>(n {_int(bb.get('n'))})</small>",
                     _num(a["false_alarm_rate"])])
    em = other.get("exact_match_visible") or {}
    note = _note(text + ", ".join(
        f"{_esc(k)} dB {_num(v['exact_match'])} (n {_int(v['n'])})" if k != "clean"
        else f"clean {_num(v['exact_match'])} (n {_int(v['n'])})" for k, v in em.items()) + ".")
    return f"<h3>{_esc(title)}</h3>" + note + _table(head, rows)


__all__ = ["validate_nuisance", "validate_visibility", "visibility_section"]
