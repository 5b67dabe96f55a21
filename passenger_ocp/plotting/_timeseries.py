"""Plots built on signal names (matplotlib, no global state)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

from ..names import JOINTS

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ridecore.response import TimeResponse

__all__ = ["plot_joint_deviation"]


def plot_joint_deviation(result: TimeResponse, *, direction: str = "axial",
                         joints: Sequence[str] = JOINTS, scale: float = 1.0,
                         ax: Axes | None = None, title: str | None = None) -> Axes:
    """Relative-displacement deviation from t[0] at every joint (paper Fig. 15).

    Parameters
    ----------
    result : ridecore.TimeResponse
    direction : {'axial', 'shear', 'rotary'}
    joints : sequence of str
    scale : float
        Deviations are divided by ``scale`` (e.g. the impulse area for per-unit values).
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(8, 4.5))
    for j in joints:
        ax.plot(result.t, result.deviation(f"{j}_{direction}") / scale, label=j)
    ax.set_xlabel("time (s)")
    unit = "rad" if direction == "rotary" else "m"
    ax.set_ylabel(f"{direction} deviation per unit impulse ({unit}/m)" if scale != 1.0
                  else f"{direction} deviation ({unit})")
    ax.grid(True, alpha=0.3)
    ax.legend(ncol=4, fontsize=8)
    if title:
        ax.set_title(title)
    return ax
