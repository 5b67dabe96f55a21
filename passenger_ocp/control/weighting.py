"""ISO 2631-1 frequency weightings as python-control systems with named signals.

:func:`iso_filter` wraps the exact analog weighting of
:func:`passenger_ocp.comfort.iso2631.weighting_state_space` (the standard's second-order
sections in a scaled cascade, states of the order of the input) as a
``control.StateSpace`` whose input is the acceleration signal by name (``seat_acc_z``,
m/s^2) and whose output is the weighted signal ``<signal>_w`` (m/s^2), multiplied by the
ISO 2631-1 multiplying factor ``k``. :func:`weight_outputs` appends such filters to any
named linear system with ``control.interconnect``, joining them by signal name.

Default weighting of a signal (``weighting=None``): the ISO 2631-1 comfort weighting and
factor of its position and axis from
:func:`passenger_ocp.comfort.iso2631.default_comfort_channels` with ``body_segments=True``
(``seat_acc_z``: Wk, k = 1; ``seat_acc_x``: Wd, k = 1; body-segment accelerations such as
``head_acc_z``: Wk/Wd with k = 1, a biodynamic convention, not an ISO quantity). Prefixed
coupled names (``passenger_seat_acc_z``) are looked up without the prefix.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

from ridecore.model import finite_number

from ..comfort.iso2631 import WEIGHTING_NAMES, default_comfort_channels, weighting_state_space
from ..errors import ParameterError, SignalError

if TYPE_CHECKING:
    import control

__all__ = ["iso_filter", "weight_outputs", "default_weighting", "weighted_name"]

_PREFIXES = ("passenger_", "vehicle_")


def weighted_name(signal: str) -> str:
    """Name of the weighted signal of ``signal``: ``'<signal>_w'``."""
    return f"{signal}_w"


def default_weighting(signal: str) -> tuple:
    """``(weighting, k)`` of an acceleration signal (module docstring).

    Raises
    ------
    SignalError
        No default for the name (not an ISO position or a body-segment acceleration);
        the message says to give the weighting explicitly.
    """
    if not isinstance(signal, str):
        raise SignalError(f"signal names must be str, got {signal!r}")
    short = signal
    for pre in _PREFIXES:
        if short.startswith(pre):
            short = short[len(pre):]
    found = default_comfort_channels([short], body_segments=True)
    if short not in found:
        raise SignalError(f"no default ISO 2631 weighting for {signal!r} (defaults exist for "
                          f"<seat|backrest|feet>_acc_<x|y|z>, seat_alpha and body-segment "
                          f"accelerations such as head_acc_z); give one of "
                          f"{', '.join(WEIGHTING_NAMES)} explicitly")
    return found[short]


def _items(weightings):
    """``[(signal, spec), ...]`` from names or a mapping."""
    if isinstance(weightings, Mapping):
        return list(weightings.items())
    if isinstance(weightings, (list, tuple)):
        return [(n, None) for n in weightings]
    if isinstance(weightings, str):
        return [(weightings, None)]
    raise SignalError(f"weightings must be output names or a mapping name -> weighting, "
                      f"got {weightings!r}")


def _spec(signal, spec):
    """``(weighting, k)`` from ``None``, a weighting name or a ``(name, k)`` pair."""
    if spec is None:
        return default_weighting(signal)
    if isinstance(spec, str):
        w, k = spec, 1.0
    elif isinstance(spec, (tuple, list)) and len(spec) == 2:
        w, k = spec
    else:
        raise ParameterError(f"the weighting of {signal!r} must be None, a weighting name "
                             f"({', '.join(WEIGHTING_NAMES)}) or a (name, k) pair, got "
                             f"{spec!r}")
    if w not in WEIGHTING_NAMES:
        raise ParameterError(f"unknown weighting {w!r} for {signal!r}; valid weightings: "
                             f"{', '.join(WEIGHTING_NAMES)}")
    return w, finite_number(f"the multiplying factor k of {signal!r}", k, positive=True)


def iso_filter(signal: str, weighting: str | None = None, *, k: float | None = None,
               output: str | None = None, high_pass: bool = True,
               low_pass: bool = True) -> control.StateSpace:
    """The ISO weighting of one acceleration signal as a named ``control.StateSpace``.

    Parameters
    ----------
    signal : str
        Name of the unweighted acceleration (the filter's input), e.g. ``'seat_acc_z'``
        (m/s^2, or rad/s^2 for rotations).
    weighting : str, optional
        One of :data:`passenger_ocp.comfort.iso2631.WEIGHTING_NAMES`; default the signal's
        ISO 2631-1 comfort weighting (:func:`default_weighting`).
    k : float, optional, keyword-only
        Multiplying factor (-); default the ISO factor with the default weighting, else 1.
    output : str, optional, keyword-only
        Name of the weighted output (default ``'<signal>_w'``).
    high_pass, low_pass : bool, keyword-only
        Include the band-limiting sections (0.4 Hz high pass and 100 Hz low pass for Wk).

    Returns
    -------
    control.StateSpace
        SISO, continuous time, named ``iso_<weighting>_<signal>``, states
        ``<weighting>_<section>_x1|x2``.

    Raises
    ------
    SignalError, ParameterError
        No default weighting for the name, an unknown weighting or a bad ``k``.

    Examples
    --------
    >>> W = iso_filter("seat_acc_z")                      # doctest: +SKIP
    >>> W.input_labels, W.output_labels                    # doctest: +SKIP
    (['seat_acc_z'], ['seat_acc_z_w'])
    """
    if weighting is None:
        w, k_def = default_weighting(signal)
    else:
        w, k_def = _spec(signal, weighting)
    if k is not None:
        _, k_def = _spec(signal, (w, k))
    ws = weighting_state_space(w, high_pass=high_pass, low_pass=low_pass)
    import control

    out = weighted_name(signal) if output is None else output
    return control.ss(ws.A, ws.B, k_def * ws.C, k_def * ws.D, inputs=[signal], outputs=[out],
                      states=[f"{w}_{s}" for s in ws.state_names], name=f"iso_{w}_{signal}")


def weight_outputs(sys: control.StateSpace,
                   weightings: Sequence[str] | Mapping[str, str | tuple[str, float] | None], *,
                   keep: bool = True, high_pass: bool = True, low_pass: bool = True,
                   name: str | None = None) -> control.StateSpace:
    """Append ISO weighting filters to outputs of a named linear system.

    Parameters
    ----------
    sys : control.StateSpace
        A system with named outputs (e.g. :attr:`ControlPlant.sys`).
    weightings : sequence of str or mapping
        Outputs to weight: names (default weighting each) or ``{name: None | weighting |
        (weighting, k)}``.
    keep : bool, keyword-only
        Keep the unweighted outputs (before the weighted ones). Default True.
    high_pass, low_pass : bool, keyword-only
        Band-limiting sections of the filters.
    name : str, optional, keyword-only
        Name of the result (default ``'<sys.name>_weighted'``).

    Returns
    -------
    control.StateSpace
        The interconnection (``control.interconnect``, joined by signal name): the inputs
        of ``sys``; its outputs (if ``keep``) then ``<signal>_w`` per weighted signal;
        states of ``sys`` then of each filter.

    Raises
    ------
    SignalError
        A name that is not an output of ``sys`` (lists them) or a repeated one.
    """
    import control

    items = _items(weightings)
    outs = list(sys.output_labels)
    names = [n for n, _ in items]
    if not names:
        raise SignalError("weightings must name at least one output")
    for n in names:
        if n not in outs:
            raise SignalError(f"cannot weight {n!r}: not an output of {sys.name}; outputs: "
                              f"{', '.join(outs)}")
    if len(set(names)) != len(names):
        raise SignalError(f"weightings must not repeat a name, got {names}")
    filters = []
    for n, spec in items:
        w, k = _spec(n, spec)
        filters.append(iso_filter(n, w, k=k, high_pass=high_pass, low_pass=low_pass))
    taken = set(outs) | set(sys.input_labels)
    for f in filters:
        if f.output_labels[0] in taken:
            raise SignalError(f"the weighted signal name {f.output_labels[0]!r} is already a "
                              f"signal of {sys.name}")
    outlist = (outs if keep else []) + [f.output_labels[0] for f in filters]
    return control.interconnect([sys, *filters], inplist=list(sys.input_labels),
                                outlist=outlist, inputs=list(sys.input_labels),
                                outputs=outlist, check_unused=False,
                                name=name or f"{sys.name}_weighted")
