"""Figures of the rotordynamic diagrams: Campbell diagram and bifurcation diagram.

As :mod:`.rotordynamic_plots`: each function takes an optional matplotlib ``Axes`` and returns
the ``Figure`` (drawn on an Agg canvas, no pyplot state); :func:`save_figure` writes one
atomically (a reader sees the old file or the new one).  Matplotlib is imported inside the
functions, so importing this module costs nothing at command-line start-up.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

from .._files import atomic_write

if TYPE_CHECKING:  # pragma: no cover
    from ..simulate.bifurcation import BifurcationSweep
    from ..simulate.campbell import CampbellDiagram

_RPM = 60.0 / (2.0 * math.pi)
_HZ = 1.0 / (2.0 * math.pi)
#: Line style of each migration case.
_MIGRATION_STYLE = {"looseness": ("tab:orange", "looseness (pedestal lifted)"),
                    "rub": ("tab:red", "rub (full stator contact)")}


def _figure_axes(ax, width_in: float, height_in: float):  # noqa: ANN001, ANN202
    """``(figure, axes)``: a new Agg figure, or ``ax`` and its figure."""
    if ax is not None:
        if not hasattr(ax, "get_figure"):
            raise ValueError(f"ax must be a matplotlib Axes, got {type(ax).__name__}")
        return ax.get_figure(), ax
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot()


def save_figure(fig, path: str | Path, *, dpi: int = 120) -> Path:  # noqa: ANN001
    """Write ``fig`` to ``path`` as PNG, atomically.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
        Output ``.png``.
    dpi : int, default 120

    Returns
    -------
    Path
        ``path``.
    """
    out = _check_out(path, dpi)
    if not hasattr(fig, "savefig"):
        raise ValueError(f"fig must be a matplotlib Figure, got {type(fig).__name__}")
    return atomic_write(out, lambda tmp: fig.savefig(tmp, format="png", dpi=dpi,
                                                     facecolor="white"))


#: A natural frequency continues a line of the previous speed when it is within this fraction
#: of it; otherwise it starts a new line (a mode turning over-damped ends one).
_TRACK_RTOL = 0.12


def mode_lines(x, freqs):  # noqa: ANN001, ANN201  (ndarrays; NumPy imported lazily)
    """Split natural frequencies into continuous lines for plotting.

    Parameters
    ----------
    x : ndarray of shape (n_speeds,)
    freqs : ndarray of shape (n_speeds, n_modes)
        Frequencies per speed, NaN padded (any order within a row).

    Returns
    -------
    lines : list of (ndarray, ndarray)
        ``(x, f)`` of each line: at each speed a frequency joins the nearest unclaimed line
        of the previous speed within :data:`_TRACK_RTOL`, else starts a new one.

    Examples
    --------
    >>> import numpy as np
    >>> f = np.array([[10.0, 50.0], [11.0, 49.0], [12.0, np.nan], [5.0, 13.0]])
    >>> [(xs.tolist(), ys.tolist()) for xs, ys in mode_lines(np.arange(4.0), f)]
    [([0.0, 1.0, 2.0, 3.0], [10.0, 11.0, 12.0, 13.0]), ([0.0, 1.0], [50.0, 49.0]), ([3.0], [5.0])]
    """
    import numpy as np

    lines: list[tuple[list[float], list[float]]] = []
    open_: list[int] = []                  # lines that reached the previous speed
    for xi, row in zip(np.asarray(x, dtype=float), np.asarray(freqs, dtype=float)):
        vals = sorted(float(v) for v in row if np.isfinite(v))
        pairs = sorted(((abs(v - lines[k][1][-1]), i, k) for i, v in enumerate(vals)
                        for k in open_ if abs(v - lines[k][1][-1]) <= _TRACK_RTOL * abs(v)))
        taken_v: set[int] = set()
        taken_k: set[int] = set()
        for _, i, k in pairs:
            if i in taken_v or k in taken_k:
                continue
            lines[k][0].append(float(xi))
            lines[k][1].append(vals[i])
            taken_v.add(i)
            taken_k.add(k)
        now = list(taken_k)
        for i, v in enumerate(vals):
            if i not in taken_v:
                lines.append(([float(xi)], [v]))
                now.append(len(lines) - 1)
        open_ = now
    return [(np.array(a), np.array(b)) for a, b in lines]


def _check_out(path: str | Path, dpi: int) -> Path:
    out = Path(path)
    if out.is_dir():
        raise ValueError(f"{out} is a directory; give a .png file name")
    if out.suffix.lower() != ".png":
        raise ValueError(f"{out}: the figure is written as PNG; give a .png file name")
    if isinstance(dpi, bool) or not isinstance(dpi, int) or not 20 <= dpi <= 1200:
        raise ValueError(f"dpi={dpi!r} must be an integer in [20, 1200]")
    return out


def plot_campbell(diagram: CampbellDiagram, *, ax=None):  # noqa: ANN001, ANN201
    """Campbell diagram: natural frequencies (Hz) against speed (rpm) with the 1X and 2X
    lines, the critical speeds (filled circles on 1X) and the 2X crossings (open circles),
    and the natural frequencies under looseness and rub (dashed) when the diagram has them.

    Parameters
    ----------
    diagram : CampbellDiagram
        From :func:`~rotorfault.simulate.campbell.preset_campbell` or
        :func:`~rotorfault.simulate.campbell.machine_campbell`.
    ax : matplotlib.axes.Axes, optional
        Draw here (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        Write it with :func:`save_figure`.
    """
    import numpy as np

    from ..simulate.campbell import CampbellDiagram

    if not isinstance(diagram, CampbellDiagram):
        raise ValueError(f"diagram must be a CampbellDiagram, got {type(diagram).__name__}")
    rpm = diagram.speeds * _RPM
    top = float(rpm[-1]) if rpm.size else 1.0
    fig, ax = _figure_axes(ax, 8.0, 5.5)
    for k, (xs, fs) in enumerate(mode_lines(rpm, diagram.frequencies * _HZ)):
        ax.plot(xs, fs, color="tab:blue", lw=1.6, marker="." if xs.size == 1 else None,
                label="natural frequencies" if k == 0 else None)
    for name, freqs in diagram.migration.items():
        colour, label = _MIGRATION_STYLE.get(name, ("tab:gray", name))
        for k, (xs, fs) in enumerate(mode_lines(rpm, freqs * _HZ)):
            ax.plot(xs, fs, ls="--", lw=1.2, color=colour,
                    marker="." if xs.size == 1 else None, label=label if k == 0 else None)
    line = np.array([0.0, top])
    ax.plot(line, line / 60.0, color="black", lw=1.0, label="1X")
    ax.plot(line, 2.0 * line / 60.0, color="black", lw=1.0, ls=":", label="2X")
    crit = diagram.critical_speeds * _RPM
    ax.plot(crit, crit / 60.0, "o", color="tab:green", ms=7, zorder=5,
            label="critical speeds (1X)")
    for i, c in enumerate(crit):
        ax.annotate(f"{c:.0f} rpm", (c, c / 60.0), textcoords="offset points",
                    xytext=(6, -12 - 10 * (i % 2)), fontsize=8)
    crit2 = diagram.critical_speeds_2x * _RPM
    ax.plot(crit2, 2.0 * crit2 / 60.0, "o", mfc="none", color="tab:green", ms=7, zorder=5,
            label="2X crossings")
    # frequencies that matter: the lines over the speed range and the lowest modes
    lowest = [float(np.nanmin(diagram.frequencies[:, 0]))]
    lowest += [float(np.nanmax(f[:, 0])) for f in diagram.migration.values()]
    ymax = 1.15 * max(2.0 * top / 60.0, *(v * _HZ for v in lowest if np.isfinite(v)))
    ax.set_xlim(float(rpm[0]) if rpm.size else 0.0, top)
    ax.set_ylim(0.0, ymax)
    ax.set_xlabel("speed (rpm)")
    ax.set_ylabel("natural frequency (Hz)")
    ax.set_title(f"Campbell diagram, {diagram.source}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return fig


def plot_bifurcation(sweep: BifurcationSweep, *, coordinate: str = "x",
                     ax=None):  # noqa: ANN001, ANN201
    """Bifurcation diagram: the Poincare samples (once per revolution) of the disk's
    ``coordinate`` (um) against speed (rpm, with rad/s on the top axis); the motion class is
    written along the bottom where it changes.

    Parameters
    ----------
    sweep : BifurcationSweep
        From :func:`~rotorfault.simulate.bifurcation.bifurcation_sweep`.
    coordinate : {"x", "y"}
        Disk coordinate plotted (seed 001 Fig. 3 plots the horizontal one).
    ax : matplotlib.axes.Axes, optional
        Draw here (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        Write it with :func:`save_figure`.
    """
    import numpy as np

    from ..simulate.bifurcation import BifurcationSweep

    if not isinstance(sweep, BifurcationSweep):
        raise ValueError(f"sweep must be a BifurcationSweep, got {type(sweep).__name__}")
    if coordinate not in ("x", "y"):
        raise ValueError(f"coordinate={coordinate!r} must be 'x' or 'y'")
    col = 0 if coordinate == "x" else 1
    rpm = sweep.speeds * _RPM
    fig, ax = _figure_axes(ax, 9.0, 5.0)
    for w, pts in zip(rpm, sweep.poincare):
        v = pts[:, col]
        v = v[np.isfinite(v)] * 1e6
        ax.plot(np.full(v.size, w), v, ".", color="black", ms=1.5, ls="none")
    order = np.argsort(rpm, kind="stable")
    prev = None
    for i in order:
        if sweep.motion[i] != prev:
            ax.annotate(sweep.motion[i], (rpm[i], 0.0), xycoords=("data", "axes fraction"),
                        xytext=(0, 3), textcoords="offset points", fontsize=7, rotation=90,
                        va="bottom", ha="center", color="tab:blue")
            prev = sweep.motion[i]
    top = ax.secondary_xaxis("top", functions=(lambda r: r / _RPM, lambda w: w * _RPM))
    top.set_xlabel("speed (rad/s)")
    ax.set_xlabel("speed (rpm)")
    ax.set_ylabel(f"disk {coordinate} at the Poincare section (um)")
    ax.set_title(f"Bifurcation diagram, preset {sweep.preset}")
    ax.grid(alpha=0.3)
    return fig
