"""The matplotlib figures of the run report (Agg, without pyplot), each returned as an
embedded ``<figure>`` with a base64 PNG."""

from __future__ import annotations

import base64
import io
import math
from collections.abc import Mapping

import numpy as np

from .report_format import _esc, _int, _medium_name, _num, _ordered, _snr_position, _snr_value

_DPI = 100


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


def _pod_position(row: Mapping) -> float:
    """Where a PoD bin stands on the d' axis: its midpoint, the lower edge of the open last
    bin (its upper edge is null in the JSON), as ``models.visibility.bin_positions``."""
    lo, hi = float(row["dprime_lo"]), row["dprime_hi"]
    return lo if hi is None or not math.isfinite(float(hi)) else 0.5 * (lo + float(hi))


def _pod_figure(models: Mapping, labels) -> str:
    """Recall against d', one panel per fault: each model's PoD (solid) beside the ideal
    observer's over the same records (dashed), and the ideal curve at 5 % false alarms."""
    from scipy.special import ndtr, ndtri

    colors = _model_colors(models)
    fig = _new_figure(2.6 * len(labels) + 0.4, 3.2)
    axes = fig.subplots(1, len(labels), sharey=True, squeeze=False)[0]
    grid = np.geomspace(0.2, 100.0, 200)
    for ax, lab in zip(axes, labels):
        ax.plot(grid, ndtr(grid + ndtri(0.05)), color="#b0b7bf", lw=1.0, ls=":",
                label="ideal, 5 % false alarms")
        ax.axhline(0.9, color="#d0d7de", lw=0.8)
        for mname, model in models.items():
            res = (model.get("visibility") or {}).get("labels", {}).get(lab)
            if not res:
                continue
            for key, ls, name in (("pod_curve", "-", mname),
                                  ("ideal_curve", "--", f"ideal observer ({mname})")):
                pts = [(_pod_position(r), float(r["recall"])) for r in res[key]
                       if r["n"] and r["recall"] is not None]
                if pts:
                    xs, ys = zip(*pts)
                    ax.plot(xs, ys, ls=ls, marker="o" if ls == "-" else None, ms=4,
                            lw=1.6 if ls == "-" else 1.0, color=colors[mname], label=name)
            if res.get("a90") is not None:
                ax.axvline(float(res["a90"]), color=colors[mname], lw=0.8, ls=":")
        ax.set_xscale("log")
        ax.set_xlim(0.2, 100.0)
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(lab, fontsize=10)
        ax.set_xlabel("d' (ideal observer)", fontsize=9)
        _style_axes(ax)
    axes[0].set_ylabel("recall (PoD)", fontsize=9)
    handles, names = axes[0].get_legend_handles_labels()
    for ax in axes[1:]:                         # a model may lack a label: gather them all
        for h, name in zip(*ax.get_legend_handles_labels()):
            if name not in names:
                handles.append(h)
                names.append(name)
    fig.legend(handles, names, fontsize=7.5, frameon=False, loc="outside lower center",
               ncol=min(len(names), 5))
    caption = ("Probability of detection against the fault's visibility d' (all noisy test "
               "SNRs together, markers at the bin centres): solid, each model's recall; "
               "dashed, the ideal observer that knows both waveforms, at the model's "
               "false-alarm rate, over the same records; dotted grey, the ideal at 5 %; "
               "vertical dotted lines, the model's a90.")
    return _img(fig, "probability of detection against d'", caption)
