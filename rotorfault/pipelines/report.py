"""One self-contained HTML report of a ``rotorfault run``: tables and matplotlib figures, the
figures embedded as base64 PNG, the CSS inline, nothing fetched from anywhere.

The input is the ``metrics`` mapping the run also writes to ``metrics.json`` (see
:func:`render_report` for its layout) and one typical record per fault class for the spectrum
and orbit section.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from datetime import UTC, datetime
from numbers import Real
from pathlib import Path

import numpy as np

from .._files import atomic_write
from .report_figures import (
    _confusion_figure,
    _example_figure,
    _medium_figure,
    _model_colors,
    _reliability_figure,
    _snr_figure,
)
from .report_format import (
    _check_kind,
    _esc,
    _fail_missing,
    _int,
    _medium_name,
    _note,
    _num,
    _ordered,
    _require,
    _snr_position,
    _snr_value,
    _table,
)
from .report_transient import (
    TRANSIENT_ID,
    TRANSIENT_TITLE,
    transient_section,
    validate_transient,
)
from .report_visibility import validate_nuisance, validate_visibility, visibility_section

#: The ``id`` of each section heading, in page order (the footer is ``<footer id="footer">``).
SECTION_IDS = ("summary", "per-label", "exact-match-vs-snr", "visibility", "combinations",
               "medium", "speed-band-preset", "examples", "top-features")

_TITLES = {"summary": "Summary", "per-label": "Per-label scores",
           "exact-match-vs-snr": "Exact match against SNR",
           "visibility": "Probability of detection against fault visibility",
           "combinations": "Confusion of fault combinations",
           "medium": "Dry against immersed (fluid)",
           "speed-band-preset": "Speed band and preset",
           "examples": "Typical spectrum and orbit per class",
           "top-features": "Top features per label"}

#: Required keys of ``metrics`` and of each ``metrics["models"][name]``, with the kind of value.
_TOP_KEYS = {"name": str, "labels": list, "n_train": int, "n_test": int, "models": dict}
_MODEL_KEYS = {"exact_match": Real, "hamming_loss": Real, "per_label": dict, "by_snr": dict,
               "by_medium": dict, "by_speed_band": dict, "by_preset": dict,
               "combinations": dict}
_PER_LABEL_KEYS = ("precision", "recall", "f1")
_GROUP_KEYS = ("exact_match", "hamming_loss")
_EXAMPLE_ARRAYS = ("orders", "amplitude_um", "x_um", "y_um")
_EXAMPLE_KEYS = (*_EXAMPLE_ARRAYS, "speed_rpm", "medium")
_BAND_ORDER = ("below", "near", "above")

_CSS = """
:root { --fg: #1f2328; --muted: #59636e; --line: #d8dee4; --head: #f3f5f7; --accent: #0f3d66; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--fg); background: #fff;
  font: 14px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial,
  sans-serif; }
header { background: var(--accent); color: #fff; padding: 18px 32px 14px; }
header h1 { margin: 0; font-size: 24px; font-weight: 600; }
header p { margin: 4px 0 0; color: #d4e2f0; }
nav { background: #f8fafc; border-bottom: 1px solid var(--line); padding: 8px 32px;
  font-size: 13px; display: flex; flex-wrap: wrap; gap: 2px 18px; }
nav a { color: var(--accent); text-decoration: none; white-space: nowrap; }
nav a:hover { text-decoration: underline; }
main { max-width: 1180px; margin: 0 auto; padding: 4px 32px 24px; }
h2 { font-size: 19px; font-weight: 600; margin: 32px 0 10px; padding-bottom: 4px;
  border-bottom: 2px solid var(--line); }
h3 { font-size: 15px; font-weight: 600; margin: 16px 0 6px; }
p.note { color: var(--muted); margin: 4px 0 10px; font-size: 13px; }
table { border-collapse: collapse; margin: 6px 0 14px; font-variant-numeric: tabular-nums; }
th, td { padding: 4px 10px; border-bottom: 1px solid var(--line); text-align: right;
  white-space: nowrap; }
th:first-child, td:first-child, th.l, td.l { text-align: left; }
thead th { background: var(--head); font-weight: 600; }
thead th.group { text-align: center; border-left: 1px solid var(--line); }
td.sep, th.sep { border-left: 1px solid var(--line); }
td code { font-size: 12.5px; }
tbody tr:hover { background: #f8fafc; }
dl.facts { display: grid; grid-template-columns: max-content auto; gap: 2px 16px;
  margin: 6px 0 14px; }
dl.facts dt { color: var(--muted); }
dl.facts dd { margin: 0; }
.row { display: flex; flex-wrap: wrap; gap: 20px 32px; align-items: flex-start; }
.grid { display: grid; grid-template-columns: repeat(auto-fill, minmax(540px, 1fr));
  gap: 16px 24px; }
figure { margin: 0; }
figure img { display: block; max-width: 100%; height: auto; }
figcaption { color: var(--muted); font-size: 12px; margin-top: 2px; }
footer { border-top: 1px solid var(--line); color: var(--muted); font-size: 12px;
  padding: 12px 32px 24px; max-width: 1180px; margin: 16px auto 0; }
footer table { font-size: 12px; }
footer th, footer td { padding: 2px 10px; }
"""


# --------------------------------------------------------------------------------------------
# validation


def _validate(metrics, examples) -> None:
    _require("metrics", metrics, _TOP_KEYS)
    labels = list(metrics["labels"])
    if not labels or not all(isinstance(lab, str) for lab in labels):
        raise ValueError(f"metrics['labels'] must be a non-empty list of strings, got {labels!r}")
    if not metrics["models"]:
        raise ValueError("metrics['models'] must name at least one model")
    if "first_critical_rpm" in metrics:
        _require("metrics['first_critical_rpm']", metrics["first_critical_rpm"],
                 {"min": Real, "max": Real})
    if "timings_s" in metrics:
        where = "metrics['timings_s']"
        _check_kind(where, metrics["timings_s"], dict)
        for stage, seconds in metrics["timings_s"].items():
            _check_kind(f"{where}[{stage!r}]", seconds, Real)
    if metrics.get("visibility") is not None:
        validate_visibility("metrics['visibility']", metrics["visibility"])
    if metrics.get("transient") is not None:
        validate_transient("metrics['transient']", metrics["transient"])
    if metrics.get("visibility_nuisance") is not None:
        validate_nuisance("metrics['visibility_nuisance']", metrics["visibility_nuisance"])
    for mname, model in metrics["models"].items():
        at = f"metrics['models'][{mname!r}]"
        _require(at, model, _MODEL_KEYS)
        for label in labels:
            if label not in model["per_label"]:
                _fail_missing(f"{at}['per_label']", label)
            _require(f"{at}['per_label'][{label!r}]", model["per_label"][label], _PER_LABEL_KEYS)
        snr = model["by_snr"]
        if "raw" not in snr:
            _fail_missing(f"{at}['by_snr']", "raw")
        for variant in snr:
            _check_kind(f"{at}['by_snr'][{variant!r}]", snr[variant], dict)
            for key, value in snr[variant].items():
                where = f"{at}['by_snr'][{variant!r}]"
                _snr_position(where, key)
                _snr_value(f"{where}[{key!r}]", value)
        for group in ("by_medium", "by_speed_band", "by_preset"):
            for gname, row in model[group].items():
                _require(f"{at}[{group!r}][{gname!r}]", row, _GROUP_KEYS)
        combos = model["combinations"]
        _require(f"{at}['combinations']", combos, {"labels": list, "counts": list})
        counts = np.asarray(combos["counts"], dtype=float)
        k = len(combos["labels"])
        if counts.shape != (k, k):
            raise ValueError(f"{at}['combinations']['counts'] must have shape ({k}, {k}) to "
                             f"match its {k} labels, got {counts.shape}")
        if "reliability" in model:
            _check_kind(f"{at}['reliability']", model["reliability"], dict)
            for label, curve in model["reliability"].items():
                _require(f"{at}['reliability'][{label!r}]", curve,
                         {"mean_proba": list, "observed": list, "n": list})
                if not len(curve["mean_proba"]) == len(curve["observed"]) == len(curve["n"]):
                    raise ValueError(f"{at}['reliability'][{label!r}]: mean_proba, observed "
                                     "and n must have the same length")
        if model.get("visibility") is not None:
            validate_visibility(f"{at}['visibility']", model["visibility"])
        if "top_features" in model:
            _check_kind(f"{at}['top_features']", model["top_features"], dict)
            for label, rows in model["top_features"].items():
                for i, row in enumerate(rows):
                    if len(row) != 2 or not isinstance(row[1], Real):
                        raise ValueError(f"{at}['top_features'][{label!r}][{i}] must be a "
                                         f"[name, importance] pair, got {row!r:.60}")
    if not isinstance(examples, Mapping):
        raise ValueError(f"examples must be a mapping, got {type(examples).__name__}")
    for cls, rec in examples.items():
        at = f"examples[{cls!r}]"
        _require(at, rec, _EXAMPLE_KEYS)
        for key in _EXAMPLE_ARRAYS:
            arr = np.asarray(rec[key])
            if arr.ndim != 1 or arr.size == 0:
                raise ValueError(f"{at}[{key!r}] must be a non-empty 1-D array, "
                                 f"got shape {arr.shape}")
        if np.shape(rec["orders"]) != np.shape(rec["amplitude_um"]):
            raise ValueError(f"{at}: 'orders' {np.shape(rec['orders'])} and 'amplitude_um' "
                             f"{np.shape(rec['amplitude_um'])} differ in shape")
        if np.shape(rec["x_um"]) != np.shape(rec["y_um"]):
            raise ValueError(f"{at}: 'x_um' {np.shape(rec['x_um'])} and 'y_um' "
                             f"{np.shape(rec['y_um'])} differ in shape")


# --------------------------------------------------------------------------------------------
# sections


def _section(sid: str, body: str) -> str:
    return f'<section>\n<h2 id="{sid}">{_esc(_TITLES[sid])}</h2>\n{body}\n</section>'


def _snr_table(models: Mapping) -> str:
    keys = {}
    for model in models.values():
        for points in model["by_snr"].values():
            for k in points:
                keys.setdefault(_snr_position("", k), str(k))
    order = sorted(keys)
    head = ["SNR (dB)"]
    cols = []
    for mname, model in models.items():
        for variant, points in model["by_snr"].items():
            head.append(f"{_esc(mname)}<br><small>{_esc(variant)}</small>")
            cols.append({_snr_position("", k): _snr_value("", v) for k, v in points.items()})
    rows = [["clean" if pos == math.inf else f"{pos:g}"]
            + [_num(col.get(pos)) for col in cols] for pos in order]
    return _table(head, rows)


def _macro_f1(model: Mapping, labels) -> float:
    vals = [float(model["per_label"][lab]["f1"]) for lab in labels
            if model["per_label"][lab].get("f1") is not None]
    return float(np.mean(vals)) if vals else float("nan")


def _summary(metrics: Mapping) -> str:
    models, labels = metrics["models"], list(metrics["labels"])
    facts = [("configuration", _esc(metrics["name"])),
             ("labels", ", ".join(_esc(lab) for lab in labels)),
             ("records", f"{_int(metrics['n_train'])} train &middot; "
                         f"{_int(metrics['n_test'])} test")]
    if "first_critical_rpm" in metrics:
        fc = metrics["first_critical_rpm"]
        facts.append(("first critical speed",
                      f"{_int(fc['min'])} to {_int(fc['max'])} rpm across the test rotors"))
    dl = "<dl class=\"facts\">" + "".join(f"<dt>{k}</dt><dd>{v}</dd>" for k, v in facts) + "</dl>"
    rows = []
    for mname, model in models.items():
        clean = [_snr_value("", v) for k, v in model["by_snr"]["raw"].items()
                 if _snr_position("", k) == math.inf]
        rows.append([f"<b>{_esc(mname)}</b>", _num(model["exact_match"]),
                     _num(model["hamming_loss"]), _num(_macro_f1(model, labels)),
                     _num(clean[0]) if clean else "&ndash;"])
    table = _table(["model", "exact match", "Hamming loss", "macro F1", "exact match (clean)"],
                   rows)
    note = _note("Exact match: share of test records whose whole label set is right. Hamming "
                 "loss: share of wrong label decisions. Both over all SNRs of the test set.")
    return _section("summary", dl + table + note)


def _per_label(metrics: Mapping) -> str:
    models, labels = metrics["models"], list(metrics["labels"])
    cols = ("precision", "recall", "f1", "roc_auc", "ece")
    head = ["label", "support"]
    groups: list[tuple[str, int]] = [("", 2)]
    seps = set()
    for mname in models:
        seps.add(len(head))
        head += ["precision", "recall", "F1", "ROC AUC", "ECE"]
        groups.append((_esc(mname), len(cols)))
    rows = []
    for lab in labels:
        first = next(iter(models.values()))["per_label"][lab]
        row = [f"<b>{_esc(lab)}</b>", _int(first.get("support"))]
        for model in models.values():
            row += [_num(model["per_label"][lab].get(c)) for c in cols]
        rows.append(row)
    note = _note("ECE: expected calibration error of the label's probability (10 bins; 0 = "
                 "the probabilities match the observed frequencies).")
    figure = (_reliability_figure(models, labels)
              if any("reliability" in m for m in models.values()) else "")
    return _section("per-label", _table(head, rows, groups, seps) + note + figure)


def _group_table(models: Mapping, key: str, first=(), rename=None) -> str:
    names = _ordered({g for m in models.values() for g in m[key]}, first)
    if not names:
        return _note("No breakdown in the metrics.")
    head = ["group"]
    groups: list[tuple[str, int]] = [("", 1)]
    seps = set()
    for mname in models:
        seps.add(len(head))
        head += ["n", "exact match", "Hamming loss"]
        groups.append((_esc(mname), 3))
    rows = []
    for g in names:
        row = [f"<b>{_esc(rename(g) if rename else g)}</b>"]
        for model in models.values():
            r = model[key].get(g)
            row += ([_int(r.get("n")), _num(r["exact_match"]), _num(r["hamming_loss"])] if r
                    else ["&ndash;"] * 3)
        rows.append(row)
    return _table(head, rows, groups, seps)


def _speed_preset(metrics: Mapping) -> str:
    models = metrics["models"]
    band_note = "Running speed against the first critical speed: below &lt; 0.8, near 0.8 to " \
                "1.2, above &ge; 1.2 times critical."
    if "first_critical_rpm" in metrics:
        fc = metrics["first_critical_rpm"]
        band_note += (f" First critical speeds of the test rotors: {_int(fc['min'])} to "
                      f"{_int(fc['max'])} rpm.")
    body = ("<h3>Speed band</h3>" + _note(band_note)
            + _group_table(models, "by_speed_band", _BAND_ORDER)
            + "<h3>Preset</h3>" + _group_table(models, "by_preset"))
    return _section("speed-band-preset", body)


def _examples(examples: Mapping, labels) -> str:
    if not examples:
        return _section("examples", _note("No example records were given."))
    order = _ordered(examples, ("healthy", "none", *labels))
    figs = "".join(_example_figure(cls, examples[cls]) for cls in order)
    note = _note("One typical record per class: amplitude spectrum against order of running "
                 "speed (log scale), stems at 0.5X and the harmonics; orbit of the shaft "
                 "centre over a few "
                 "revolutions (dot: start).")
    return _section("examples", note + f'<div class="grid">{figs}</div>')


def _top_features(metrics: Mapping) -> str:
    models, labels = metrics["models"], list(metrics["labels"])
    parts = []
    missing = [m for m, model in models.items() if not model.get("top_features")]
    for mname, model in models.items():
        top = model.get("top_features")
        if not top:
            continue
        names = _ordered(top, labels)
        depth = max(len(top[lab]) for lab in names)
        head, groups, seps, left = ["#"], [("", 1)], set(), set()
        for lab in names:
            seps.add(len(head))
            left.add(len(head))
            head += ["feature", "importance"]
            groups.append((_esc(lab), 2))
        rows = []
        for i in range(depth):
            row = [str(i + 1)]
            for lab in names:
                pair = top[lab][i] if i < len(top[lab]) else None
                row += ([f"<code>{_esc(pair[0])}</code>", _num(pair[1])] if pair
                        else ["", ""])
            rows.append(row)
        parts.append(f"<h3>{_esc(mname)}</h3>" + _table(head, rows, groups, seps, left))
    if missing:
        parts.append(_note("No feature importances for: "
                           + ", ".join(_esc(m) for m in missing) + "."))
    return _section("top-features", "".join(parts))


def _footer(metrics: Mapping) -> str:
    from rotorfault import __version__

    stamp = datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    out = [f"<p>rotorfault {_esc(__version__)} &middot; generated {stamp}</p>"]
    timings = metrics.get("timings_s") or {}
    if timings:
        rows = [[_esc(k), f"{float(v):.1f}"] for k, v in timings.items()]
        rows.append(["<b>total</b>", f"<b>{sum(float(v) for v in timings.values()):.1f}</b>"])
        out.append(_table(["stage", "time (s)"], rows))
    return '<footer id="footer">' + "".join(out) + "</footer>"


def _document(metrics: Mapping, examples: Mapping, title: str) -> str:
    models = metrics["models"]
    colors = _model_colors(models)
    labels = list(metrics["labels"])
    combos = "".join(_confusion_figure(m, model["combinations"]) for m, model in models.items())
    medium = (_medium_figure(models, colors) if any(m["by_medium"] for m in models.values())
              else "")
    sections = [
        _summary(metrics),
        _per_label(metrics),
        _section("exact-match-vs-snr", '<div class="row">' + _snr_figure(models, colors)
                 + f"<div>{_snr_table(models)}</div></div>"),
        _section("visibility", visibility_section(metrics)),
        _section("combinations", f'<div class="row">{combos}</div>'),
        _section("medium", '<div class="row"><div>'
                 + _group_table(models, "by_medium", ("dry", "fluid"), _medium_name)
                 + f"</div>{medium}</div>"),
        _speed_preset(metrics),
        _examples(examples, labels),
        _top_features(metrics),
        transient_section(metrics, labels),
    ]
    nav = "".join(f'<a href="#{sid}">{_esc(_TITLES[sid])}</a>' for sid in SECTION_IDS)
    if metrics.get("transient"):
        nav += f'<a href="#{TRANSIENT_ID}">{_esc(TRANSIENT_TITLE)}</a>'
    return "\n".join([
        "<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{_esc(title)} &middot; {_esc(metrics['name'])}</title>",
        f"<style>{_CSS}</style>", "</head>", "<body>",
        f"<header><h1>{_esc(title)}</h1><p>configuration <b>{_esc(metrics['name'])}</b> "
        f"&middot; models: {', '.join(_esc(m) for m in models)}</p></header>",
        f"<nav>{nav}</nav>", "<main>", *sections, "</main>", _footer(metrics),
        "</body>", "</html>", ""])


def render_report(metrics: dict, examples: dict, out: str | Path, *,
                  title: str = "rotorfault run") -> Path:
    """Write the HTML report of a run: one self-contained file, written atomically.

    Every figure is drawn with matplotlib (Agg, without pyplot) and embedded as a
    ``data:image/png;base64`` URI; the CSS is inline and nothing refers to a URL, so the file
    opens from the file system in any browser. Sections (heading ids in :data:`SECTION_IDS`):
    summary, per-label scores, exact match against SNR, probability of detection against
    fault visibility (d'), combination confusion, dry against immersed, speed band and
    preset, typical spectrum and orbit per class, top features per label, and with a
    ``transient`` entry (a run with a ``[transient]`` section) the run-up model beside the
    steady one (:mod:`~rotorfault.pipelines.report_transient`); the footer gives the
    rotorfault version and the stage timings.

    Parameters
    ----------
    metrics : dict
        The run's metrics (as written to ``metrics.json``). Required: ``name`` (str),
        ``labels`` (list of str), ``n_train``, ``n_test`` (int) and ``models``, a mapping of
        model name -> scores with ``exact_match``, ``hamming_loss`` (float), ``per_label``
        (label -> ``precision``, ``recall``, ``f1``, optional ``roc_auc``, ``ece``,
        ``support``),
        ``by_snr`` (``"raw"`` and optional ``"denoised"``: SNR in dB as a string, or
        ``"clean"`` -> exact match), ``by_medium``, ``by_speed_band``, ``by_preset`` (group ->
        ``exact_match``, ``hamming_loss``, optional ``n``) and ``combinations`` (``labels``:
        the k combination names; ``counts``: k x k counts, true rows, predicted columns).
        Optional: ``first_critical_rpm`` (``min``, ``max``), ``timings_s`` (stage -> seconds)
        and, per model, ``top_features`` (label -> list of ``[feature, importance]``) and
        ``reliability`` (label -> ``mean_proba``, ``observed``, ``n``: lists of the non-empty
        probability bins, as :func:`~rotorfault.models.metrics.reliability_curve`) and
        ``visibility`` (as :func:`~rotorfault.models.visibility.visibility_report`:
        ``labels`` -> ``a90``, ``false_alarm_rate``, ``pod_curve`` (and optional
        ``ideal_curve``, ``ideal_a90``, ``blind``), ``exact_match_visible`` -> SNR key ->
        ``exact_match``, ``n``; optional ``share_visible``, ``visible_dprime``).
        Missing scores (``None`` or NaN) show as a dash.
    examples : dict
        Class name -> one typical record: ``orders`` and ``amplitude_um`` (1-D arrays of the
        same length: the amplitude spectrum against order of running speed), ``x_um`` and
        ``y_um`` (1-D arrays of the same length: the orbit over a few revolutions),
        ``speed_rpm`` (float) and ``medium`` (``"dry"`` or ``"fluid"``). May be empty.
    out : str or Path
        The HTML file to write (its folder is created if needed). An existing file is
        replaced only once the new one is complete.
    title : str, default "rotorfault run"
        The page title and heading.

    Returns
    -------
    path : Path
        ``out`` as a Path.

    Raises
    ------
    ValueError
        If a required key is missing (the message names it and where) or a value has the
        wrong kind or shape. Nothing is written then.
    ImportError
        If matplotlib is not installed.

    Examples
    --------
    >>> import tempfile
    >>> group = {"n": 10, "exact_match": 0.9, "hamming_loss": 0.05}
    >>> model = {"exact_match": 0.9, "hamming_loss": 0.05,
    ...          "per_label": {"crack": {"precision": 1.0, "recall": 0.8, "f1": 0.889}},
    ...          "by_snr": {"raw": {"10": 0.8, "clean": 0.9}}, "by_medium": {"dry": group},
    ...          "by_speed_band": {"near": group}, "by_preset": {"lab": group},
    ...          "combinations": {"labels": ["none", "crack"], "counts": [[5, 0], [1, 4]]}}
    >>> metrics = {"name": "demo", "labels": ["crack"], "n_train": 30, "n_test": 10,
    ...            "models": {"feature": model}}
    >>> path = render_report(metrics, {}, Path(tempfile.mkdtemp()) / "report.html")
    >>> path.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    True
    """
    _validate(metrics, examples)
    if not isinstance(title, str):
        raise ValueError(f"title must be a string, got {title!r:.60}")
    target = Path(out)
    text = _document(metrics, examples, title)
    target.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write(target, lambda tmp: tmp.write_text(text, encoding="utf-8"))


__all__ = ["SECTION_IDS", "render_report"]
