"""One plotting style for every figure of the package.

Every figure :mod:`passenger_ocp` draws goes through this module: the same fonts, line
widths, grid, the same colours for the *initial* and the *optimized* design, axis labels
as ``quantity (unit)``, constraint limits as red dashed lines, and one way to save
(PNG at :data:`DPI` dots per inch plus optional vector PDF/SVG). Nothing here changes
matplotlib's global state: the style is applied per figure through
:func:`matplotlib.rc_context` inside :func:`figure`.

Example
-------
>>> from passenger_ocp.plotting import style
>>> fig, axes = style.figure(2, 1)
>>> style.label(axes[0], "cushion compression", "m")
>>> paths = style.save(fig, "/tmp/example", formats=("png",))
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from contextlib import AbstractContextManager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

__all__ = ["DPI", "FORMATS", "COLORS", "DESIGN_STYLE", "RC", "context", "figure", "label", "axis_label",
           "limit", "design_line", "save", "close", "check_formats", "pretty_unit"]

#: Resolution of every PNG written (dots per inch).
DPI = 170

#: File formats :func:`save` accepts (``png`` always written; ``pdf`` and ``svg`` vector).
FORMATS = ("png", "pdf", "svg")

#: Colours by role (colour-blind safe, Okabe-Ito).
COLORS = {
    "initial": "#7f7f7f",
    "optimal": "#0072B2",
    "limit": "#D55E00",
    "reference": "#009E73",
    "road": "#4d4d4d",
    "accent": "#E69F00",
    "segment": "#CC79A7",
}

#: Line style of each design in comparison plots: label, colour, dash.
DESIGN_STYLE = {
    "initial": {"label": "initial", "color": COLORS["initial"], "ls": "--", "lw": 1.2},
    "optimal": {"label": "optimized", "color": COLORS["optimal"], "ls": "-", "lw": 1.5},
    "constant": {"label": "constant speed", "color": COLORS["initial"], "ls": "--", "lw": 1.2},
}

#: matplotlib settings used inside :func:`figure` (and by the animation).
RC = {
    "font.size": 9.0,
    "axes.titlesize": 9.5,
    "axes.labelsize": 9.0,
    "legend.fontsize": 8.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.4,
    "figure.dpi": 100,
    "savefig.dpi": DPI,
    "figure.constrained_layout.use": True,
    "svg.fonttype": "none",
    "pdf.fonttype": 42,
}

_UNIT_TEXT = {"m/s^2": "m/s²", "rad/s^2": "rad/s²", "m^2": "m²", "kg m^2": "kg m²",
              "m/s^1.75": "m/s^1.75", "N m": "N m", "-": "-", "": "-"}


def pretty_unit(unit: str | None) -> str:
    """The unit as printed on an axis (``'m/s^2'`` -> ``'m/s²'``; empty -> ``'-'``)."""
    unit = "" if unit is None else str(unit)
    return _UNIT_TEXT.get(unit, unit.replace("^2", "²").replace("^3", "³"))


def axis_label(quantity: str, unit: str | None) -> str:
    """``'quantity (unit)'``, the form of every axis label."""
    return f"{quantity} ({pretty_unit(unit)})"


def label(ax: Axes, quantity: str, unit: str | None, *, axis: str = "y") -> str:
    """Label axis ``axis`` ('x' or 'y') of ``ax`` with quantity and unit."""
    text = axis_label(quantity, unit)
    if axis == "x":
        ax.set_xlabel(text)
    elif axis == "y":
        ax.set_ylabel(text)
    else:
        raise ValueError(f"axis must be 'x' or 'y', got {axis!r}")
    return text


def context() -> AbstractContextManager[None]:
    """A context manager in which new artists take the package style
    (:func:`matplotlib.rc_context` with :data:`RC`)."""
    from matplotlib import rc_context

    return rc_context(RC)


def figure(nrows: int = 1, ncols: int = 1, *, width: float | None = None,
           height: float | None = None, squeeze: bool = True,
           **kwargs: Any) -> tuple[Figure, Any]:
    """A new figure in the package style: ``(fig, axes)`` as :func:`plt.subplots`.

    Parameters
    ----------
    nrows, ncols : int
    width, height : float, optional, keyword-only
        Figure size in inches (default 3.4 in per column, 2.1 in per row, at least 6 x 3).
    squeeze : bool, optional
        As :func:`matplotlib.pyplot.subplots` (default True).
    **kwargs
        Passed to :func:`matplotlib.pyplot.subplots` (``sharex`` ...).

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : matplotlib.axes.Axes or numpy.ndarray of Axes
        As :func:`matplotlib.pyplot.subplots` returns them.
    """
    import matplotlib.pyplot as plt
    from matplotlib import rc_context

    w = width if width is not None else max(6.0, 3.4 * ncols)
    h = height if height is not None else max(3.0, 2.1 * nrows + 0.6)
    with rc_context(RC):
        fig, axes = plt.subplots(nrows, ncols, figsize=(w, h), squeeze=squeeze, **kwargs)
        # rc_context restores the settings on exit; the figure keeps the ones that are
        # read at draw time through these explicit calls
        for ax in fig.axes:
            _style_axes(ax)
    fig.set_layout_engine("constrained")
    return fig, axes


def _style_axes(ax):
    ax.grid(True, alpha=RC["grid.alpha"], linewidth=RC["grid.linewidth"])
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    ax.tick_params(labelsize=RC["xtick.labelsize"])
    ax.xaxis.label.set_size(RC["axes.labelsize"])
    ax.yaxis.label.set_size(RC["axes.labelsize"])
    ax.title.set_size(RC["axes.titlesize"])


def limit(ax: Axes, value: float | None, *, axis: str = "y", text: str | None = None,
          **kwargs: Any) -> Line2D | None:
    """Draw a constraint limit (red dashed line) at ``value`` on ``ax``; ``text`` labels
    it in the legend (default ``'limit'``). ``value`` None draws nothing."""
    if value is None:
        return None
    kw = {"color": COLORS["limit"], "ls": (0, (4, 2)), "lw": 1.0, "label": text or "limit",
          "zorder": 1}
    kw.update(kwargs)
    line = ax.axhline(value, **kw) if axis == "y" else ax.axvline(value, **kw)
    return line


def design_line(ax: Axes, x: ArrayLike, y: ArrayLike, design: str, **kwargs: Any) -> Line2D:
    """Plot one design's curve in its role style (:data:`DESIGN_STYLE`)."""
    kw = dict(DESIGN_STYLE.get(design, {"label": design}))
    kw.update(kwargs)
    return ax.plot(x, y, **kw)[0]


def check_formats(formats: str | Iterable[str] | None) -> tuple[str, ...]:
    """The tuple of requested file formats (``'png'`` always included); ValueError naming
    an unknown one."""
    if formats is None:
        formats = ()
    if isinstance(formats, str):
        formats = [f for f in formats.replace(",", " ").split() if f]
    out = ["png"]
    for f in formats:
        f = str(f).lower().lstrip(".")
        if f not in FORMATS:
            raise ValueError(f"unknown plot format {f!r}; valid formats: {', '.join(FORMATS)}")
        if f not in out:
            out.append(f)
    return tuple(out)


def save(fig: Figure, path: str | os.PathLike[str], *,
         formats: str | Iterable[str] | None = ("png",), dpi: float = DPI,
         close_figure: bool = True) -> list[Path]:
    """Write ``fig`` as ``path.<fmt>`` for every format (PNG at ``dpi``; PDF and SVG are
    vector); returns the list of paths written.

    ``path`` may carry a suffix; it is replaced by each format's.
    """
    base = Path(path)
    if base.suffix.lower().lstrip(".") in FORMATS:
        base = base.with_suffix("")
    written = []
    for fmt in check_formats(formats):
        p = base.with_suffix(f".{fmt}")
        fig.savefig(p, dpi=dpi if fmt == "png" else None, format=fmt)
        written.append(p)
    if close_figure:
        close(fig)
    return written


def close(fig: Figure) -> None:
    """Close ``fig`` (free its memory)."""
    import matplotlib.pyplot as plt

    plt.close(fig)
