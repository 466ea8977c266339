"""One self-contained HTML report of a ``rotorfault run``: tables and matplotlib figures, the
figures embedded as base64 PNG, the CSS inline, nothing fetched from anywhere.

The input is the ``metrics`` mapping the run also writes to ``metrics.json`` (see
:func:`render_report` for its layout) and one typical record per fault class for the spectrum
and orbit section.
"""

from __future__ import annotations

import base64
import html
import io
import math
from collections.abc import Mapping
from datetime import UTC, datetime
from numbers import Real
from pathlib import Path

import numpy as np

from .._files import atomic_write

#: The ``id`` of each section heading, in page order (the footer is ``<footer id="footer">``).
SECTION_IDS = ("summary", "per-label", "exact-match-vs-snr", "combinations", "medium",
               "speed-band-preset", "examples", "top-features")

_TITLES = {"summary": "Summary", "per-label": "Per-label scores",
           "exact-match-vs-snr": "Exact match against SNR",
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
_KIND_NAMES = {str: "a string", list: "a list", int: "an integer", dict: "a mapping",
               Real: "a number"}
_CLEAN = ("clean", "inf", "+inf", "none")
_BAND_ORDER = ("below", "near", "above")
_DPI = 100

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


def _fail_missing(where: str, key: str) -> None:
    raise ValueError(f"{where} is missing key {key!r}")


def _check_kind(where: str, value, kind) -> None:
    ok = (isinstance(value, Real) and not isinstance(value, bool) if kind is Real
          else isinstance(value, int | np.integer) and not isinstance(value, bool)
          if kind is int
          else isinstance(value, list | tuple) if kind is list
          else isinstance(value, Mapping) if kind is dict
          else isinstance(value, kind))
    if not ok:
        raise ValueError(f"{where} must be {_KIND_NAMES[kind]}, got {value!r:.60}")


def _require(where: str, mapping: Mapping, spec) -> None:
    """Check that ``mapping`` has every key of ``spec`` (a dict key -> kind, or a tuple)."""
    if not isinstance(mapping, Mapping):
        raise ValueError(f"{where} must be a mapping, got {type(mapping).__name__}")
    for key in spec:
        if key not in mapping:
            _fail_missing(where, key)
        if isinstance(spec, dict):
            _check_kind(f"{where}[{key!r}]", mapping[key], spec[key])


def _snr_position(where: str, key) -> float:
    """The SNR in dB of a ``by_snr`` key, ``inf`` for clean records."""
    text = str(key).strip().lower()
    if text in _CLEAN:
        return math.inf
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{where} has SNR key {key!r}; keys must be numbers in dB or "
                         f"'clean'") from None
    if not math.isfinite(value):
        raise ValueError(f"{where} has SNR key {key!r}; keys must be finite or 'clean'")
    return value


def _snr_value(where: str, value) -> float:
    if isinstance(value, Mapping):  # tolerate {"n": .., "exact_match": ..} rows
        if "exact_match" not in value:
            _fail_missing(where, "exact_match")
        value = value["exact_match"]
    _check_kind(where, value, Real)
    return float(value)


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
# formatting


def _esc(value) -> str:
    return html.escape(str(value), quote=True)


def _num(value, digits: int = 3) -> str:
    """A score to ``digits`` decimals; missing or NaN as an en dash."""
    if value is None or isinstance(value, bool):
        return "&ndash;"
    try:
        x = float(value)
    except (TypeError, ValueError):
        return _esc(value)
    return "&ndash;" if not math.isfinite(x) else f"{x:.{digits}f}"


def _int(value) -> str:
    if value is None:
        return "&ndash;"
    try:
        x = float(value)
    except (TypeError, ValueError):
        return _esc(value)
    return f"{int(round(x)):,}" if math.isfinite(x) else "&ndash;"


def _table(head: list[str], rows: list[list[str]], groups: list[tuple[str, int]] | None = None,
           seps=(), left=()) -> str:
    """An HTML table of already formatted cells; ``groups`` adds a first header row of
    ``(title, colspan)`` cells, ``seps`` are the column indices that start a group and
    ``left`` those aligned left (the first column always is)."""

    def cls(j):
        names = [n for n, on in (("sep", j in seps), ("l", j in left)) if on]
        return f' class="{" ".join(names)}"' if names else ""

    out = ["<table>", "<thead>"]
    if groups:
        out.append("<tr>" + "".join(
            f'<th class="group" colspan="{span}">{title}</th>' if title
            else f'<th colspan="{span}"></th>' for title, span in groups) + "</tr>")
    out.append("<tr>" + "".join(f"<th{cls(j)}>{h}</th>" for j, h in enumerate(head)) + "</tr>")
    out.append("</thead><tbody>")
    for row in rows:
        out.append("<tr>" + "".join(f"<td{cls(j)}>{c}</td>" for j, c in enumerate(row))
                   + "</tr>")
    out.append("</tbody></table>")
    return "\n".join(out)


def _section(sid: str, body: str) -> str:
    return f'<section>\n<h2 id="{sid}">{_esc(_TITLES[sid])}</h2>\n{body}\n</section>'


def _note(text: str) -> str:
    return f'<p class="note">{text}</p>'


# --------------------------------------------------------------------------------------------
# figures


def _new_figure(width_in: float, height_in: float):
    try:
        from matplotlib.figure import Figure
    except ImportError as err:  # matplotlib is not a core dependency of rotorfault
        raise ImportError("render_report needs matplotlib: pip install matplotlib") from err
    fig = Figure(figsize=(width_in, height_in), dpi=_DPI, layout="constrained")
    return fig


def _img(fig, alt: str, caption: str = "") -> str:
    """Render ``fig`` to PNG (Agg) and embed it as a data URI."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=_DPI, facecolor="white",
                metadata={"Software": None})
    width, height = (int(v) for v in fig.canvas.get_width_height())
    data = base64.b64encode(buf.getvalue()).decode("ascii")
    cap = f"<figcaption>{caption}</figcaption>" if caption else ""
    return (f'<figure style="max-width: {width}px">'
            f'<img src="data:image/png;base64,{data}" width="{width}" '
            f'height="{height}" alt="{_esc(alt)}">{cap}</figure>')


def _style_axes(ax) -> None:
    ax.grid(True, color="#e3e7eb", linewidth=0.8)
    ax.set_axisbelow(True)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    ax.tick_params(labelsize=9)


def _model_colors(names) -> dict[str, str]:
    palette = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
    return {name: palette[i % len(palette)] for i, name in enumerate(names)}


def _snr_figure(models: Mapping, colors: dict[str, str]) -> str:
    from matplotlib.lines import Line2D

    fig = _new_figure(6.8, 3.7)
    ax = fig.add_subplot()
    finite = sorted({_snr_position("", k) for m in models.values()
                     for v in m["by_snr"].values() for k in v} - {math.inf})
    step = float(np.median(np.diff(finite))) if len(finite) > 1 else 10.0
    x_clean = (finite[-1] + step) if finite else 0.0
    styles = {"raw": ("-", "o"), "denoised": ("--", "s")}
    have_clean = False
    for mname, model in models.items():
        for variant, points in model["by_snr"].items():
            ls, marker = styles.get(variant, (":", "^"))
            pairs = sorted((_snr_position("", k), _snr_value("", v)) for k, v in points.items())
            xs = [p for p, _ in pairs if math.isfinite(p)]
            ys = [v for p, v in pairs if math.isfinite(p)]
            clean = [v for p, v in pairs if not math.isfinite(p)]
            label = f"{mname} ({variant})"
            if xs:
                ax.plot(xs, ys, linestyle=ls, marker=marker, color=colors[mname], lw=1.8,
                        ms=5, label=label, mfc="white" if variant != "raw" else colors[mname])
            if clean:
                have_clean = True
                ax.plot([x_clean], clean, linestyle="none", marker="*" if variant == "raw"
                        else "P", ms=11 if variant == "raw" else 8, color=colors[mname],
                        alpha=0.85, label=None if xs else label)
    ticks = [*finite, *([x_clean] if have_clean else [])]
    ax.set_xticks(ticks, [f"{t:g}" for t in finite] + (["clean"] if have_clean else []))
    if have_clean and finite:
        ax.axvline((finite[-1] + x_clean) / 2, color="#b0b7bf", lw=0.8, ls=":")
    ax.set_xlabel("SNR (dB)", fontsize=10)
    ax.set_ylabel("exact match", fontsize=10)
    ax.set_ylim(-0.02, 1.02)
    _style_axes(ax)
    handles, names = ax.get_legend_handles_labels()
    if have_clean:
        handles.append(Line2D([], [], linestyle="none", marker="*", ms=10, color="#6e7781"))
        names.append("clean (no noise)")
    ax.legend(handles, names, fontsize=8.5, frameon=False, loc="lower right")
    caption = ("Exact match on the test set with noise added at each SNR; solid: raw signals, "
               "dashed: denoised first; at the right, the clean (noise-free) test set.")
    return _img(fig, "exact match against SNR", caption)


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


def _confusion_figure(mname: str, combos: Mapping) -> str:
    names = [str(n) for n in combos["labels"]]
    counts = np.asarray(combos["counts"], dtype=float)
    k = len(names)
    size = float(np.clip(0.36 * k + 2.0, 3.2, 8.0))
    fig = _new_figure(size + 0.45, size)
    ax = fig.add_subplot()
    totals = counts.sum(axis=1, keepdims=True)
    share = np.divide(counts, totals, out=np.zeros_like(counts), where=totals > 0)
    im = ax.imshow(share, cmap="Blues", vmin=0.0, vmax=1.0, aspect="equal")
    fontsize = 9 if k <= 8 else 7 if k <= 14 else 6
    for i in range(k):
        for j in range(k):
            if counts[i, j]:
                ax.text(j, i, f"{counts[i, j]:g}", ha="center", va="center", fontsize=fontsize,
                        color="white" if share[i, j] > 0.55 else "#1f2328")
    ax.set_xticks(range(k), names, rotation=50, ha="right", rotation_mode="anchor",
                  fontsize=fontsize)
    ax.set_yticks(range(k), names, fontsize=fontsize)
    ax.set_xlabel("predicted", fontsize=10)
    ax.set_ylabel("true", fontsize=10)
    ax.set_title(mname, fontsize=11)
    cbar = fig.colorbar(im, ax=ax, shrink=0.75, pad=0.02)
    cbar.ax.tick_params(labelsize=8)
    cbar.set_label("share of true row", fontsize=8)
    acc = np.trace(counts) / counts.sum() if counts.sum() else float("nan")
    return _img(fig, f"combination confusion, {mname}",
                f"{_esc(mname)}: counts of true (rows) against predicted (columns) label "
                f"combinations; {_num(acc)} on the diagonal.")


def _medium_figure(models: Mapping, colors: dict[str, str]) -> str:
    media = _ordered({g for m in models.values() for g in m["by_medium"]}, ("dry", "fluid"))
    fig = _new_figure(3.3, 2.8)
    ax = fig.add_subplot()
    width = 0.8 / len(models)
    for i, (mname, model) in enumerate(models.items()):
        xs = [j + (i - (len(models) - 1) / 2) * width for j in range(len(media))]
        ys = [float(model["by_medium"].get(g, {}).get("exact_match", np.nan)) for g in media]
        bars = ax.bar(xs, ys, width * 0.92, color=colors[mname], label=mname)
        ax.bar_label(bars, [_num(y) if math.isfinite(y) else "" for y in ys], fontsize=8,
                     padding=2)
    ax.set_xticks(range(len(media)), [_medium_name(g) for g in media], fontsize=10)
    ax.set_ylim(0, 1.12)
    ax.set_ylabel("exact match", fontsize=10)
    _style_axes(ax)
    ax.grid(False, axis="x")
    ax.legend(fontsize=8.5, frameon=False, loc="upper center", ncol=len(models),
              bbox_to_anchor=(0.5, 1.12))
    return _img(fig, "exact match by medium", "Exact match on dry and immersed records.")


def _example_figure(cls: str, rec: Mapping) -> str:
    orders = np.asarray(rec["orders"], dtype=float)
    amp = np.asarray(rec["amplitude_um"], dtype=float)
    x = np.asarray(rec["x_um"], dtype=float)
    y = np.asarray(rec["y_um"], dtype=float)
    fig = _new_figure(7.2, 2.7)
    gs = fig.add_gridspec(1, 2, width_ratios=(2.5, 1))
    ax = fig.add_subplot(gs[0])
    top = float(min(np.nanmax(orders), 10.5))
    keep = orders <= top
    ax.plot(orders[keep], amp[keep], color="#1f77b4", lw=1.0)
    harmonics = [0.5, *np.arange(1.0, math.floor(top) + 1.0)]
    harmonics = [h for h in harmonics if orders.min() <= h <= top]
    if harmonics:
        window = max(0.05, 2 * float(np.median(np.diff(orders)))) if orders.size > 1 else 0.05
        peaks = []
        for h in harmonics:
            near = np.abs(orders - h) <= window
            peaks.append(float(np.nanmax(amp[near])) if near.any()
                         else float(np.interp(h, orders, amp)))
        markers, stems, base = ax.stem(harmonics, peaks, linefmt="#d62728", markerfmt="o",
                                       basefmt=" ")
        markers.set_color("#d62728")
        markers.set_markersize(4)
        stems.set_linewidth(1.2)
        ax.set_xticks(harmonics, [f"{h:g}X" for h in harmonics], fontsize=8)
    ax.set_xlim(0, top + 0.2)
    peak = float(np.nanmax(amp[keep])) if keep.any() else 0.0
    if peak > 0:               # log scale: harmonics 100x below 1X still show (crack 2X, rub)
        ax.set_yscale("log")
        ax.set_ylim(peak * 1e-4, peak * 2.0)
    else:
        ax.set_ylim(bottom=0)
    ax.set_xlabel("order of running speed", fontsize=9)
    ax.set_ylabel("amplitude (µm)", fontsize=9)
    ax.set_title(f"{cls}: spectrum", fontsize=10, loc="left")
    _style_axes(ax)
    ax2 = fig.add_subplot(gs[1])
    ax2.plot(x, y, color="#2ca02c", lw=0.9)
    ax2.plot(x[:1], y[:1], "o", color="#1f2328", ms=3)
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.set_xlabel("x (µm)", fontsize=9)
    ax2.set_ylabel("y (µm)", fontsize=9)
    ax2.set_title("orbit", fontsize=10, loc="left")
    _style_axes(ax2)
    speed = rec["speed_rpm"]
    return _img(fig, f"spectrum and orbit, {cls}",
                f"<b>{_esc(cls)}</b> &middot; {_int(speed)} rpm &middot; "
                f"{_esc(_medium_name(str(rec['medium'])))}")


# --------------------------------------------------------------------------------------------
# sections


def _ordered(names, first) -> list[str]:
    """``names`` with those in ``first`` leading, in that order, the rest sorted."""
    names = {str(n) for n in names}
    return [n for n in first if n in names] + sorted(names - set(first))


def _medium_name(name: str) -> str:
    return "fluid (immersed)" if name == "fluid" else name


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


def _reliability_figure(models: Mapping, labels) -> str:
    """Observed share of positives against the predicted probability, one panel per label."""
    colors = _model_colors(models)
    fig = _new_figure(2.3 * len(labels) + 0.4, 2.6)
    axes = fig.subplots(1, len(labels), sharey=True, squeeze=False)[0]
    for ax, lab in zip(axes, labels):
        ax.plot([0, 1], [0, 1], color="#b0b7bf", lw=1.0, ls=":")
        for mname, model in models.items():
            curve = model.get("reliability", {}).get(lab)
            if curve:
                n = np.asarray(curve["n"], dtype=float)
                ax.plot(curve["mean_proba"], curve["observed"], lw=1.5, color=colors[mname],
                        label=mname)
                ax.scatter(curve["mean_proba"], curve["observed"], s=4 + 60 * n / n.max(),
                           color=colors[mname], zorder=3)     # marker area: records in bin
        ax.set_title(lab, fontsize=10)
        ax.set_xlim(0, 1)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("predicted probability", fontsize=9)
        _style_axes(ax)
    axes[0].set_ylabel("observed share", fontsize=9)
    axes[-1].legend(fontsize=8, frameon=False, loc="upper left")
    caption = ("Reliability of the probabilities (all test SNRs together, 10 bins; marker "
               "area: records in the bin): on the dotted diagonal the probability is the "
               "observed frequency.")
    return _img(fig, "reliability of the probabilities", caption)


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
        _section("combinations", f'<div class="row">{combos}</div>'),
        _section("medium", '<div class="row"><div>'
                 + _group_table(models, "by_medium", ("dry", "fluid"), _medium_name)
                 + f"</div>{medium}</div>"),
        _speed_preset(metrics),
        _examples(examples, labels),
        _top_features(metrics),
    ]
    nav = "".join(f'<a href="#{sid}">{_esc(_TITLES[sid])}</a>' for sid in SECTION_IDS)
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
    summary, per-label scores, exact match against SNR, combination confusion, dry against
    immersed, speed band and preset, typical spectrum and orbit per class, top features per
    label; the footer gives the rotorfault version and the stage timings.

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
        probability bins, as :func:`~rotorfault.models.metrics.reliability_curve`).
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
