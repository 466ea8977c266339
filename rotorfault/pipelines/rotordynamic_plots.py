"""The transient plots vibration analysts read: waterfall and full-spectrum cascades, Bode,
polar and orbits at chosen speeds (matplotlib, Agg canvas, no pyplot).

Each function takes the data of :mod:`rotorfault.features.order_tracking`,
:mod:`~rotorfault.features.resonance` or :mod:`~rotorfault.features.cascades` (a
:class:`~rotorfault.features.Cascade`, :class:`~rotorfault.features.BodeTable` or
:class:`~rotorfault.features.OrbitSlice` sequence), draws on the given Axes or on a new Figure,
and returns the Figure.  Amplitudes are taken to be in metres and drawn times ``scale``
(default 1e6, in micrometres).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..features.cascades import Cascade, OrbitSlice
from ..features.order_tracking import BodeTable
from ..features.resonance import CriticalSpeed

_DPI = 100
_CHANNELS = ("x", "y")
_ORDER_COLORS = {0.5: "#2ca02c", 1.0: "#d62728", 2.0: "#1f77b4", 3.0: "#9467bd"}
_CHANNEL_STYLES = ("-", "--")


def _new_figure(width_in: float, height_in: float):
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as err:  # pragma: no cover - matplotlib is a dependency
        raise ImportError("rotordynamic plots need matplotlib: pip install matplotlib") from err
    fig = Figure(figsize=(width_in, height_in), dpi=_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _style(ax) -> None:
    ax.grid(True, color="#e3e7eb", linewidth=0.8)
    ax.set_axisbelow(True)
    for side in ("top", "right"):
        if side in ax.spines:
            ax.spines[side].set_visible(False)
    ax.tick_params(labelsize=9)


def _check_scale(scale: float, unit: str) -> float:
    if isinstance(scale, bool) or not isinstance(scale, int | float) or not (
            np.isfinite(scale) and scale > 0):
        raise ValueError(f"scale={scale!r} must be a positive number")
    if not isinstance(unit, str):
        raise ValueError(f"unit={unit!r} must be a string")
    return float(scale)


def _order_color(order: float, k: int) -> str:
    palette = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
    return _ORDER_COLORS.get(float(order), palette[k % len(palette)])


def _channel_rows(data: np.ndarray, channel: int, what: str) -> np.ndarray:
    """The (n_steps, ...) part of ``data`` for one channel (data may have no channel axis)."""
    if data.ndim == 2:
        return data
    if data.ndim != 3:
        raise ValueError(f"{what} has shape {data.shape}; expected (n_steps, n) or "
                         "(n_channels, n_steps, n)")
    if isinstance(channel, bool) or not isinstance(channel, int | np.integer) or not (
            0 <= channel < data.shape[0]):
        raise ValueError(f"channel={channel!r} must be an integer in [0, {data.shape[0]})")
    return data[channel]


def _cascade(cascade: Cascade, *, channel: int, max_order: float, orders: Sequence[float],
             scale: float, unit: str, ax, title: str):
    if not isinstance(cascade, Cascade):
        raise ValueError(f"cascade must be a Cascade (waterfall / full_spectrum_cascade), got "
                         f"{type(cascade).__name__}")
    if isinstance(max_order, bool) or not isinstance(max_order, int | float) or not (
            np.isfinite(max_order) and max_order > 0):
        raise ValueError(f"max_order={max_order!r} must be a positive number")
    scale = _check_scale(scale, unit)
    amp = _channel_rows(np.asarray(cascade.amplitude), channel, "cascade.amplitude") * scale
    rpm = cascade.speed_rpm
    fig = _new_figure(7.5, 5.0) if ax is None else ax.figure
    ax = fig.add_subplot() if ax is None else ax
    f = cascade.freqs_hz
    fmax = max_order * float(np.max(cascade.speed_hz))
    keep = (f >= -fmax) & (f <= fmax) if cascade.full else f <= fmax
    f, amp = f[keep], amp[:, keep]
    steps = np.argsort(rpm)
    span = float(np.ptp(rpm)) or max(float(rpm[0]), 1.0)
    spacing = span / max(len(steps) - 1, 1)
    top = float(amp.max()) if amp.size and amp.max() > 0 else 1.0
    gain = 6.0 * spacing / top                 # the largest line rises six steps
    for rank, i in enumerate(steps[::-1]):     # back (fast) to front (slow)
        base = rpm[i]
        y = base + gain * amp[i]
        ax.fill_between(f, base, y, color="white", zorder=2 * rank + 1, linewidth=0)
        ax.plot(f, y, color="#33414e", linewidth=0.7, zorder=2 * rank + 2)
    z = 2 * len(steps) + 3
    srt = np.sort(cascade.speed_hz)
    for k, order in enumerate(orders):
        color = _order_color(order, k)
        for sign in ((1, -1) if cascade.full else (1,)):
            ax.plot(sign * order * srt, 60.0 * srt, color=color, linewidth=1.0, alpha=0.8,
                    linestyle=":", zorder=z, label=f"{order:g}X" if sign > 0 else None)
    if cascade.full:
        ax.axvline(0.0, color="#888888", linewidth=0.8, zorder=z)
        ax.text(0.02, 0.98, "backward", transform=ax.transAxes, va="top", fontsize=9)
        ax.text(0.98, 0.98, "forward", transform=ax.transAxes, va="top", ha="right",
                fontsize=9)
    ax.set_xlim(-fmax if cascade.full else 0.0, fmax)
    ax.set_xlabel("frequency (Hz)" + (", signed: forward > 0" if cascade.full else ""))
    ax.set_ylabel(f"speed (rpm); line height: amplitude, largest {top:.3g} {unit}")
    ax.set_title(title, fontsize=11)
    if orders:
        ax.legend(loc="lower right", fontsize=8, framealpha=0.9)
    _style(ax)
    return fig


def plot_waterfall(cascade: Cascade, *, channel: int = 0, max_order: float = 4.0,
                   orders: Sequence[float] = (0.5, 1.0, 2.0), scale: float = 1e6,
                   unit: str = "um", ax=None, title: str = "Waterfall (cascade)"):
    """Waterfall (cascade) plot: one spectrum per speed step, raised by its speed.

    Parameters
    ----------
    cascade : Cascade
        From :func:`~rotorfault.features.waterfall`.
    channel : int
        Channel drawn when the cascade holds several (e.g. 0 for x of ``np.stack([x, y])``).
    max_order : float
        The frequency axis ends at this order of the highest speed.
    orders : sequence of float
        Order lines drawn over the spectra (``n`` times the speed).
    scale, unit : float, str
        Amplitudes are multiplied by ``scale`` and labelled in ``unit``.
    ax : matplotlib Axes, optional
        Draw here; default a new Figure.
    title : str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np
    >>> from rotorfault.features import waterfall
    >>> fs = 2000.0
    >>> t = np.arange(8000) / fs
    >>> rev = 20.0 * t + 2.5 * t**2                              # 20 -> 40 Hz in 4 s
    >>> x, y = 1e-5 * np.cos(2 * np.pi * rev), 1e-5 * np.sin(2 * np.pi * rev)
    >>> fig = plot_waterfall(waterfall(x, fs, speed_hz=20.0 + 5.0 * t))
    >>> len(fig.axes)
    1
    """
    return _cascade(cascade, channel=channel, max_order=max_order, orders=tuple(orders),
                    scale=scale, unit=unit, ax=ax, title=title)


def plot_full_spectrum_cascade(cascade: Cascade, *, max_order: float = 4.0,
                               orders: Sequence[float] = (0.5, 1.0, 2.0), scale: float = 1e6,
                               unit: str = "um", ax=None,
                               title: str = "Full-spectrum cascade"):
    """Full-spectrum cascade: forward (right) and backward (left) whirl per speed step.

    Parameters
    ----------
    cascade : Cascade
        From :func:`~rotorfault.features.full_spectrum_cascade` (``cascade.full``).
    max_order, orders, scale, unit, ax, title
        As in :func:`plot_waterfall`; order lines are drawn on both sides.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np
    >>> from rotorfault.features import full_spectrum_cascade
    >>> fs = 2000.0
    >>> t = np.arange(8000) / fs
    >>> rev = 20.0 * t + 2.5 * t**2                              # 20 -> 40 Hz in 4 s
    >>> x, y = 1e-5 * np.cos(2 * np.pi * rev), 1e-5 * np.sin(2 * np.pi * rev)
    >>> fig = plot_full_spectrum_cascade(full_spectrum_cascade(x, y, fs, speed_hz=20.0 + 5.0 * t))
    >>> fig.axes[0].get_xlabel()
    'frequency (Hz), signed: forward > 0'
    """
    if isinstance(cascade, Cascade) and not cascade.full:
        raise ValueError("cascade is one-sided (waterfall); use full_spectrum_cascade data")
    return _cascade(cascade, channel=0, max_order=max_order, orders=tuple(orders),
                    scale=scale, unit=unit, ax=ax, title=title)


def _marks(criticals, labels: list[str]) -> list[tuple[str, CriticalSpeed, int]]:
    """``(label, critical, channel)`` from a sequence of CriticalSpeed (channel 0, no label)
    or a mapping channel name -> sequence of CriticalSpeed."""
    if isinstance(criticals, Mapping):
        items = []
        for name, crits in criticals.items():
            if name not in labels:
                raise ValueError(f"criticals names channel {name!r}; the channels are "
                                 f"{', '.join(labels)}")
            items += [(f"{name}: ", c, labels.index(name)) for c in crits]
    else:
        items = [("", c, 0) for c in criticals]
    for _, crit, _ in items:
        if not isinstance(crit, CriticalSpeed):
            raise ValueError(f"criticals must hold CriticalSpeed values, got "
                             f"{type(crit).__name__}")
    return items


def _check_table(table: BodeTable, orders: Sequence[float]) -> list[int]:
    if not isinstance(table, BodeTable):
        raise ValueError(f"table must be a BodeTable (bode_table), got {type(table).__name__}")
    if len(orders) == 0:
        raise ValueError("orders must name at least one order of the table")
    return [table.column(float(o)) for o in orders]


def _channels(table: BodeTable, names: Sequence[str] | None) -> tuple[np.ndarray, np.ndarray,
                                                                      list[str]]:
    amp, ph = np.asarray(table.amplitude), np.asarray(table.phase)
    if amp.ndim == 2:
        amp, ph = amp[None], ph[None]
    if amp.ndim != 3:
        raise ValueError(f"table.amplitude has shape {amp.shape}; expected (n_steps, n_orders) "
                         "or (n_channels, n_steps, n_orders)")
    labels = list(names) if names is not None else (
        list(_CHANNELS) if amp.shape[0] == 2 else [f"ch{i}" for i in range(amp.shape[0])])
    if len(labels) != amp.shape[0]:
        raise ValueError(f"channel_names has {len(labels)} name(s) for {amp.shape[0]} channels")
    return amp, ph, labels


def plot_bode(table: BodeTable, *, orders: Sequence[float] = (1.0,),
              criticals: Sequence[CriticalSpeed] | Mapping[str, Sequence[CriticalSpeed]] = (),
              channel_names: Sequence[str] | None = None,
              scale: float = 1e6, unit: str = "um", axes=None, title: str = "Bode plot"):
    """Bode plot: amplitude and phase lag of shaft orders against speed, criticals marked.

    Parameters
    ----------
    table : BodeTable
        From :func:`~rotorfault.features.bode_table`.
    orders : sequence of float
        Orders drawn (each must be in the table).
    criticals : sequence of CriticalSpeed, or mapping channel name -> sequence
        Marked with a vertical line and their speed and amplification factor (a mapping
        labels each with its channel).
    channel_names : sequence of str, optional
        Legend names of the channels (default x, y for two).
    scale, unit : float, str
        Amplitudes are multiplied by ``scale`` and labelled in ``unit``.
    axes : (Axes, Axes), optional
        Amplitude and phase axes; default a new Figure with both.
    title : str

    Returns
    -------
    matplotlib.figure.Figure
        Phase lag is ``-phase`` (degrees), unwrapped along the record.

    Examples
    --------
    >>> import numpy as np
    >>> from rotorfault.features import bode_table
    >>> fs = 2000.0
    >>> t = np.arange(8000) / fs
    >>> rev = 20.0 * t + 2.5 * t**2                              # 20 -> 40 Hz in 4 s
    >>> x, y = 1e-5 * np.cos(2 * np.pi * rev), 1e-5 * np.sin(2 * np.pi * rev)
    >>> fig = plot_bode(bode_table(np.stack([x, y]), fs, speed_hz=20.0 + 5.0 * t, orders=[1]))
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['amplitude (um, 0-pk)', 'phase lag (deg)']
    """
    cols = _check_table(table, orders)
    scale = _check_scale(scale, unit)
    amp, ph, labels = _channels(table, channel_names)
    if axes is None:
        fig = _new_figure(7.5, 5.5)
        ax_a, ax_p = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    else:
        if len(axes) != 2:
            raise ValueError("axes must be two Axes: amplitude and phase")
        ax_a, ax_p = axes
        fig = ax_a.figure
    rpm = table.speed_rpm
    srt = np.argsort(rpm, kind="stable")
    for k, (order, col) in enumerate(zip(orders, cols)):
        color = _order_color(float(order), k)
        for c, name in enumerate(labels):
            style = _CHANNEL_STYLES[c % len(_CHANNEL_STYLES)]
            lag = np.degrees(-np.unwrap(ph[c, :, col]))
            lag -= 360.0 * np.floor(lag[srt[0]] / 360.0)     # start the lag in [0, 360)
            ax_a.plot(rpm[srt], amp[c, srt, col] * scale, color=color, linestyle=style,
                      linewidth=1.2, label=f"{float(order):g}X {name}")
            ax_p.plot(rpm[srt], lag[srt], color=color, linestyle=style, linewidth=1.0)
    for n_mark, (label, crit, c) in enumerate(_marks(criticals, labels)):
        for a in (ax_a, ax_p):
            a.axvline(crit.speed_rpm, color="#555555", linewidth=0.9,
                      linestyle=("-.", ":")[c % 2])
        af = (f", AF {crit.amplification_factor:.1f}"
              if np.isfinite(crit.amplification_factor) else "")
        ax_a.annotate(f"{label}{crit.speed_rpm:.0f} rpm{af}",
                      (crit.speed_rpm, crit.amplitude * scale), xytext=(4, 4 - 11 * n_mark),
                      textcoords="offset points", fontsize=8)
    ax_a.set_ylabel(f"amplitude ({unit}, 0-pk)")
    ax_p.set_ylabel("phase lag (deg)")
    ax_p.set_xlabel("speed (rpm)")
    ax_a.set_title(title, fontsize=11)
    ax_a.legend(fontsize=8, loc="upper left", framealpha=0.9)
    for a in (ax_a, ax_p):
        _style(a)
    return fig


def plot_polar(table: BodeTable, *, orders: Sequence[float] = (1.0,),
               criticals: Sequence[CriticalSpeed] | Mapping[str, Sequence[CriticalSpeed]] = (),
               channel_names: Sequence[str] | None = None,
               scale: float = 1e6, unit: str = "um", ax=None, labels: int = 6,
               title: str = "Polar plot"):
    """Polar plot: the tip of the order vector ``A e^{-i lag}`` as the speed changes.

    Phase lag grows clockwise from the top (against the counter-clockwise rotation of the
    rotor, the usual polar-plot convention); the radius is the amplitude.

    Parameters
    ----------
    table : BodeTable
        From :func:`~rotorfault.features.bode_table`.
    orders : sequence of float
        Orders drawn (each must be in the table).
    criticals : sequence of CriticalSpeed, or mapping channel name -> sequence
        Speeds marked on the curve of the first order (and of the channel named, for a
        mapping; else of the first channel).
    channel_names, scale, unit
        As in :func:`plot_bode`.
    ax : matplotlib polar Axes, optional
        Draw here (``projection="polar"``); default a new Figure.
    labels : int
        Number of speeds written along the first curve.
    title : str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np
    >>> from rotorfault.features import bode_table
    >>> fs = 2000.0
    >>> t = np.arange(8000) / fs
    >>> rev = 20.0 * t + 2.5 * t**2                              # 20 -> 40 Hz in 4 s
    >>> x, y = 1e-5 * np.cos(2 * np.pi * rev), 1e-5 * np.sin(2 * np.pi * rev)
    >>> fig = plot_polar(bode_table(np.stack([x, y]), fs, speed_hz=20.0 + 5.0 * t, orders=[1]))
    >>> fig.axes[0].name
    'polar'
    """
    cols = _check_table(table, orders)
    scale = _check_scale(scale, unit)
    amp, ph, names = _channels(table, channel_names)
    if isinstance(labels, bool) or not isinstance(labels, int) or labels < 0:
        raise ValueError(f"labels={labels!r} must be an integer >= 0")
    if ax is None:
        fig = _new_figure(6.0, 6.0)
        ax = fig.add_subplot(projection="polar")
    else:
        if getattr(ax, "name", "") != "polar":
            raise ValueError("ax must be a polar Axes (projection='polar')")
        fig = ax.figure
    marks = _marks(criticals, names)
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)
    rpm = table.speed_rpm
    srt = np.argsort(rpm, kind="stable")
    for k, (order, col) in enumerate(zip(orders, cols)):
        color = _order_color(float(order), k)
        for c, name in enumerate(names):
            lag = -ph[c, srt, col]
            r = amp[c, srt, col] * scale
            ax.plot(lag, r, color=color, linestyle=_CHANNEL_STYLES[c % 2], linewidth=1.1,
                    label=f"{float(order):g}X {name}")
            if k == 0 and c == 0 and labels and srt.size:
                for i in np.linspace(0, srt.size - 1, min(labels, srt.size)).astype(int):
                    ax.plot(lag[i], r[i], "o", color=color, markersize=3)
                    ax.annotate(f"{rpm[srt][i]:.0f}", (lag[i], r[i]), xytext=(3, 3),
                                textcoords="offset points", fontsize=7)
            if k == 0:
                for label, crit, cc in marks:
                    if cc != c:
                        continue
                    i = int(np.argmin(np.abs(rpm[srt] - crit.speed_rpm)))
                    ax.plot(lag[i], r[i], "s", color="#333333", markersize=5)
                    ax.annotate(f"{label}critical {crit.speed_rpm:.0f} rpm", (lag[i], r[i]),
                                xytext=(5, -10), textcoords="offset points", fontsize=8)
    ax.set_title(f"{title} (radius: {unit} 0-pk; angle: phase lag)", fontsize=11)
    ax.legend(fontsize=8, loc="lower left", bbox_to_anchor=(-0.1, -0.12), framealpha=0.9)
    ax.tick_params(labelsize=8)
    return fig


def plot_orbits(orbits: Sequence[OrbitSlice], *, scale: float = 1e6, unit: str = "um",
                axes=None, title: str = "Orbits"):
    """Orbits at chosen speeds, one panel each, with the keyphasor mark (a dot at the first
    point of each revolution) and equal axes.

    Parameters
    ----------
    orbits : sequence of OrbitSlice
        From :func:`~rotorfault.features.orbits_at_speeds`.
    scale, unit : float, str
        Displacements are multiplied by ``scale`` and labelled in ``unit``.
    axes : sequence of Axes, optional
        One per orbit; default a new Figure with a grid of panels.
    title : str

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np
    >>> from rotorfault.features import orbits_at_speeds
    >>> fs = 2000.0
    >>> t = np.arange(8000) / fs
    >>> rev = 20.0 * t + 2.5 * t**2                              # 20 -> 40 Hz in 4 s
    >>> x, y = 1e-5 * np.cos(2 * np.pi * rev), 1e-5 * np.sin(2 * np.pi * rev)
    >>> orbits = orbits_at_speeds(x, y, fs, [25.0, 35.0], speed_hz=20.0 + 5.0 * t)
    >>> len(plot_orbits(orbits).axes)
    2
    """
    orbits = list(orbits)
    if not orbits or not all(isinstance(o, OrbitSlice) for o in orbits):
        raise ValueError("orbits must be a non-empty sequence of OrbitSlice "
                         "(orbits_at_speeds)")
    scale = _check_scale(scale, unit)
    if axes is None:
        ncols = min(len(orbits), 3)
        nrows = -(-len(orbits) // ncols)
        fig = _new_figure(3.2 * ncols, 3.3 * nrows + 0.4)
        grid = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False).ravel())
        for extra in grid[len(orbits):]:
            extra.set_visible(False)
        axes = grid[: len(orbits)]
        fig.suptitle(title, fontsize=11)
    else:
        axes = list(axes)
        if len(axes) != len(orbits):
            raise ValueError(f"axes has {len(axes)} Axes for {len(orbits)} orbits")
        fig = axes[0].figure
    for ax, o in zip(axes, orbits):
        x, y = (o.x - o.x.mean()) * scale, (o.y - o.y.mean()) * scale
        ax.plot(x, y, color="#1f77b4", linewidth=1.0)
        spr = int(round(2 * np.pi / np.diff(o.angle[:2])[0])) if o.angle.size > 1 else 1
        ax.plot(x[::spr], y[::spr], "o", color="#d62728", markersize=4)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{o.speed_rpm:.0f} rpm, t = {o.time_s:.2f} s", fontsize=9)
        ax.set_xlabel(f"x ({unit})", fontsize=9)
        ax.set_ylabel(f"y ({unit})", fontsize=9)
        _style(ax)
    return fig


__all__ = ["plot_bode", "plot_full_spectrum_cascade", "plot_orbits", "plot_polar",
           "plot_waterfall"]
