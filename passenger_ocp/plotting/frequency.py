"""Transmissibility plots: model curves and, when given, measured reference data."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..frequency import FrequencyResponse

from ..errors import InputShapeError, ParameterError

__all__ = ["plot_transmissibility", "reference_curves"]


def reference_curves(reference: Any) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Reference data as a list of ``(label, freq, magnitude)``.

    Parameters
    ----------
    reference : None, (freq, magnitude), str or Path, object, mapping or list of these
        A pair of arrays (Hz, magnitude), a CSV file of two columns
        (:func:`passenger_ocp.frequency.load_reference_csv`), an object with ``freq`` and
        ``magnitude`` attributes (e.g. :class:`passenger_ocp.identify.Curve`, labelled by
        its ``name``), a mapping ``{label: any of these}``, or a list of them.

    Raises
    ------
    InputShapeError
        Arrays of different lengths, non-finite or non-positive frequencies.
    ParameterError
        Anything else.
    """
    if reference is None:
        return []
    if isinstance(reference, dict):
        out = []
        for label, v in reference.items():
            out += [(str(label), f, m) for _lab, f, m in reference_curves(v)]
        return out
    if isinstance(reference, (str, Path)):
        from ..frequency import load_reference_csv

        f, m = load_reference_csv(reference)
        return [(Path(reference).stem, f, m)]
    if hasattr(reference, "freq") and hasattr(reference, "magnitude"):
        return [(str(getattr(reference, "name", "reference")),) + _pair(reference.freq,
                                                                       reference.magnitude)]
    if isinstance(reference, tuple) and len(reference) == 2 and not isinstance(
            reference[0], (str, Path, tuple, dict)) and np.ndim(reference[0]) == 1:
        return [("reference",) + _pair(*reference)]
    if isinstance(reference, (list, tuple)):
        out = []
        for v in reference:
            out += reference_curves(v)
        return out
    raise ParameterError(f"reference data must be (freq, magnitude) arrays, a CSV path, a "
                         f"curve with freq/magnitude, or a mapping of these; got "
                         f"{type(reference).__name__}")


def _pair(freq, mag):
    f = np.asarray(freq, dtype=float).ravel()
    m = np.asarray(mag, dtype=float).ravel()
    if f.shape != m.shape or f.size < 2:
        raise InputShapeError(f"reference data: {f.size} frequencies and {m.size} magnitudes "
                              "(need the same number, at least 2)")
    if not (np.all(np.isfinite(f)) and np.all(f > 0) and np.all(np.isfinite(m))):
        raise InputShapeError("reference data: frequencies must be finite and > 0, "
                              "magnitudes finite")
    return f, m


def plot_transmissibility(fr: FrequencyResponse,
                          pairs: tuple[str, str] | Sequence[tuple[str, str]], *,
                          reference: Any = None, labels: Sequence[str] | None = None,
                          unit: str = "-", ax: Axes | None = None, title: str | None = None,
                          quantity: str = "transmissibility", peaks: bool = True) -> Axes:
    """Magnitudes of a :class:`~passenger_ocp.frequency.FrequencyResponse` against
    frequency (log axis), with reference data drawn as markers.

    Parameters
    ----------
    fr : passenger_ocp.frequency.FrequencyResponse
    pairs : (output, input) or sequence of them
        Which magnitudes to draw.
    reference : optional, keyword-only
        Measured or published curves (any form of :func:`reference_curves`).
    labels : sequence of str, optional, keyword-only
        Legend labels of ``pairs`` (default ``'output / input'``).
    unit : str, optional, keyword-only
        Unit of the magnitude (default ``'-'``, a ratio).
    ax : matplotlib.axes.Axes, optional, keyword-only
    title, quantity : str, optional, keyword-only
        Title and the y-axis quantity (default ``'transmissibility'``).
    peaks : bool, optional, keyword-only
        Add each curve's largest peak to its legend label (default True).

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> from passenger_ocp.frequency import seat_to_head_transmissibility, log_frequencies
    >>> fr = seat_to_head_transmissibility(model, log_frequencies(0.5, 20))  # doctest: +SKIP
    >>> plot_transmissibility(fr, fr.output_names and (fr.output_names[0],
    ...                       fr.input_names[0]), reference="iso.csv")       # doctest: +SKIP
    """
    from . import style

    if isinstance(pairs, tuple) and len(pairs) == 2 and all(isinstance(p, str) for p in pairs):
        pairs = [pairs]
    pairs = list(pairs)
    if labels is not None and len(labels) != len(pairs):
        raise ParameterError(f"{len(labels)} labels for {len(pairs)} curves")
    refs = reference_curves(reference)
    with style.context():
        if ax is None:
            _fig, ax = style.figure(1, 1, width=6.4, height=3.8)
        for k, (o, i) in enumerate(pairs):
            mag = fr.magnitude(o, i)
            lab = labels[k] if labels is not None else f"{o} / {i}"
            if peaks:
                pk = fr.peak(o, i)
                lab += f" (peak {pk.magnitude:.3g} at {pk.frequency:.2f} Hz)"
            ax.plot(fr.freq, mag, label=lab, color=f"C{k}" if len(pairs) > 1 else
                    style.COLORS["optimal"])
        markers = "os^vD"
        for k, (lab, f, m) in enumerate(refs):
            ax.plot(f, m, markers[k % len(markers)], ms=3.5, mfc="none", ls="none",
                    color=style.COLORS["reference"] if len(refs) == 1 else f"C{k + len(pairs)}",
                    label=f"{lab} (reference)")
        ax.set_xscale("log")
        style.label(ax, "frequency f", "Hz", axis="x")
        style.label(ax, quantity, unit)
        ax.grid(True, which="both", alpha=0.25)
        if title:
            ax.set_title(title)
        ax.legend(loc="best")
    return ax
