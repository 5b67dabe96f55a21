"""Validity verdict of a simulated run: is the result inside the model's range?

The passive passenger (no postural control) is meaningful while it sits upright on the
seat, leaning on the backrest. :func:`assess` checks one run against
:class:`ValidityThresholds` and returns a :class:`Verdict`: ``valid`` and, when not,
the reasons with their numbers. Checked:

* every state, input and output finite;
* the largest rotation of a body segment from its initial orientation (a passive
  trunk that leaves the backrest folds forward by 150-250 deg);
* how long a backrest pad that was loaded at the start stays unloaded (the trunk has
  left the backrest);
* how long the hip cushion stays unloaded (the passenger has lifted off the seat);
* optionally, how long a muscle that was preloaded at the start stays slack;
* the integrator's own report (the run reached its end time).

Every simulator of the package attaches a verdict to its result (``res.verdict``):
:meth:`PassengerModel.simulate`, :meth:`CoupledModel.simulate`, the optimal-control
plants' verifying runs (a design is not a ``success`` when a verified run of it is
invalid) and the study evaluators (such cases are ``'invalid'``). Thresholds are in
``docs/model.md`` ("Validity verdict"), with the measurements behind them.

Example
-------
>>> from passenger_ocp import PassengerModel
>>> from passenger_ocp.validity import ValidityThresholds, assess
>>> m = PassengerModel()
>>> res = m.simulate([0.0, 0.1, 0.2], [0.0, 0.0, 0.0])       # doctest: +SKIP
>>> res.verdict.valid                                        # doctest: +SKIP
True
>>> assess(res, m, ValidityThresholds(max_rotation_deg=10.0)).valid   # doctest: +SKIP
True
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import ParameterError, SignalError
from .names import BACKREST_CONTACTS, BODIES, MUSCLES

if TYPE_CHECKING:
    from ridecore.response import TimeResponse

    from .coupling import CoupledModel
    from .model import PassengerModel

__all__ = ["ValidityThresholds", "Verdict", "assess", "FOLD_DEG"]

#: A muscle counts as slack when its force is at most this fraction of its initial force.
_SLACK_FRACTION = 0.01

#: A rotation beyond this (deg) is reported as a fold (wording only; validity is decided
#: by :attr:`ValidityThresholds.max_rotation_deg`). Folds seen reach 150-250 deg.
FOLD_DEG = 90.0


@dataclasses.dataclass(frozen=True)
class ValidityThresholds:
    """Limits beyond which a run is outside the passenger model's validity.

    Every field is a positive finite number (``max_muscle_slack`` may be None: not
    checked). Change one with ``dataclasses.replace`` or :meth:`from_mapping`.

    Raises
    ------
    ParameterError
        A field that is not a positive finite number (names the field and the value).
    """

    max_rotation_deg: float = 20.0
    """Largest rotation (deg) of any body segment from its initial orientation. The
    passive model's range of validity (``PassengerModel.max_rotation_deg``, 20 deg):
    upright runs on ISO 8608 roads up to class E rotate a segment by at most 13 deg; a
    passive trunk that leaves the backrest folds by 150-250 deg (docs/model.md,
    "Validity envelope")."""

    unloaded_force: float = 1.0
    """Contact force (N) at or below which a seat contact (cushion, backrest pad) counts
    as unloaded; a contact also counts as unloaded when its compression state
    (``cushion_q``, ``backrest_*_q``) is <= 0. 1 N is 1 % of a pad's static lean force
    (100 N with the default 20 kN/m pads) and 0.2 % of the cushion load."""

    max_pad_unloaded: float = 1.0
    """Longest time (s) a backrest pad that carried more than :attr:`unloaded_force` at
    the start may stay unloaded: the trunk has left the backrest and, with no postural
    control, falls forward unsupported. Upright runs (at most 18.5 deg) unload a pad for
    up to 0.62 s; runs that fold unload a pad for 1.2-6.8 s (docs/model.md, "Validity
    verdict")."""

    max_cushion_unloaded: float = 0.3
    """Longest time (s) the hip cushion may stay unloaded (the passenger airborne above
    the seat). Upright runs lift off for up to 0.15 s (0.5 m x 0.20 m bump at 5 m/s);
    ISO 8608 class F runs that fold lift off for 0.28-0.57 s (docs/model.md, "Validity
    verdict")."""

    max_muscle_slack: float | None = None
    """Longest time (s) a muscle that was preloaded at the start (0.6-6.8 N at the
    paper's equilibrium) may stay slack (force at most 1 % of its preload), or None
    (default): not checked. Slack muscles are part of the model's physics (one-sided
    elements, docs/model.md "Linear range") and do not by themselves make a run
    invalid; the slack times are reported in :attr:`Verdict.metrics`."""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is None and f.name == "max_muscle_slack":
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) \
                    or not math.isfinite(v) or v <= 0:
                raise ParameterError(f"validity threshold {f.name!r} must be a positive "
                                     f"finite number, got {v!r}")
            object.__setattr__(self, f.name, float(v))

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The threshold names."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def from_mapping(cls, values: Mapping[str, float], *,
                     where: str = "validity") -> ValidityThresholds:
        """Thresholds from a mapping (e.g. a ``[validity]`` TOML table); missing keys
        take the defaults.

        Raises
        ------
        ParameterError
            Not a mapping, an unknown key (names it and lists the valid ones) or a bad
            value.
        """
        if isinstance(values, cls):
            return values
        if not isinstance(values, Mapping):
            raise ParameterError(f"[{where}] must be a table of thresholds, got "
                                 f"{type(values).__name__}")
        unknown = sorted(set(values) - set(cls.field_names()))
        if unknown:
            raise ParameterError(f"[{where}] unknown key(s) {', '.join(map(repr, unknown))}; "
                                 f"valid keys: {', '.join(cls.field_names())}")
        try:
            return cls(**dict(values))
        except ParameterError as err:
            raise ParameterError(f"[{where}] {err}") from None


@dataclasses.dataclass(frozen=True)
class Verdict:
    """Outcome of :func:`assess`.

    Attributes
    ----------
    valid : bool
        The run is inside the model's validity (every check passed).
    reasons : tuple of str
        Why not, one sentence per failed check, with the measured value and the limit.
    metrics : dict
        The measured quantities: ``max_rotation_deg`` (deg), ``max_rotation_segment``,
        ``max_rotation_time`` (s), ``nonfinite_samples``, ``cushion_unloaded`` (s),
        ``<pad>_unloaded`` (s) per backrest pad, ``<muscle>_slack`` (s) per muscle,
        ``skipped`` (checks without the signals they need).
    thresholds : ValidityThresholds
        The limits used.
    """

    valid: bool
    reasons: tuple = ()
    metrics: dict = dataclasses.field(default_factory=dict)
    thresholds: ValidityThresholds = dataclasses.field(default_factory=ValidityThresholds)

    def __bool__(self):
        return bool(self.valid)

    def to_dict(self) -> dict[str, Any]:
        """JSON-able form: ``{'valid', 'reasons', 'metrics', 'thresholds'}``."""
        return {"valid": bool(self.valid), "reasons": list(self.reasons),
                "metrics": {k: (list(v) if isinstance(v, tuple) else v)
                            for k, v in self.metrics.items()},
                "thresholds": dataclasses.asdict(self.thresholds)}

    def __str__(self):
        return "valid" if self.valid else "invalid: " + "; ".join(self.reasons)


def _passenger_part(response):
    """The passenger's signals of ``response`` (a coupled response's ``passenger_*``)."""
    names = set(response.state_names)
    if "pelvis_theta" in names:
        return response
    if "passenger_pelvis_theta" in names:
        return response.select("passenger")
    raise SignalError("the response has no passenger body rotations (pelvis_theta, ...); "
                      f"its states are {', '.join(response.state_names[:8])}, ...")


def _longest_run(mask, t):
    """(duration s, start time s) of the longest run of True samples in ``mask``: from its
    first sample to the first sample after it (or to the end of the record)."""
    if not np.any(mask):
        return 0.0, float("nan")
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1)          # first index after each run
    last = t.size - 1
    dur = t[np.minimum(ends, last)] - t[starts]
    k = int(np.argmax(dur))
    return float(dur[k]), float(t[starts[k]])


def _thresholds_for(model, thresholds):
    if thresholds is not None:
        if not isinstance(thresholds, ValidityThresholds):
            return ValidityThresholds.from_mapping(thresholds)
        return thresholds
    passenger = getattr(model, "passenger", model)
    own = getattr(passenger, "validity_thresholds", None)
    return own if isinstance(own, ValidityThresholds) else ValidityThresholds()


def assess(response: TimeResponse, model: PassengerModel | CoupledModel | None = None,
           thresholds: ValidityThresholds | Mapping[str, float] | None = None) -> Verdict:
    """The validity verdict of one simulated run.

    Parameters
    ----------
    response : ridecore.TimeResponse
        A passenger run (``PassengerModel.simulate``, an OCP passenger plant) or a coupled
        one (``CoupledModel.simulate``; its ``passenger_*`` signals are assessed, every
        signal is checked for finiteness).
    model : PassengerModel or CoupledModel, optional
        The model that produced the run; its passenger's ``validity_thresholds``
        attribute, when set, is the default of ``thresholds``.
    thresholds : ValidityThresholds or mapping, optional
        Limits (default: the model's, else ``ValidityThresholds()``).

    Returns
    -------
    Verdict

    Raises
    ------
    SignalError
        The response holds no passenger body rotations.
    ParameterError
        Bad thresholds.

    Examples
    --------
    >>> v = assess(res, model)                         # doctest: +SKIP
    >>> v.valid, v.metrics["max_rotation_deg"]         # doctest: +SKIP
    (True, 1.7)
    """
    th = _thresholds_for(model, thresholds)
    reasons, skipped = [], []
    metrics: dict[str, Any] = {}
    t = np.asarray(response.t, dtype=float)

    # non-finite values anywhere (states, inputs, outputs, of every sub-model)
    bad_rows = np.zeros(t.size, dtype=bool)
    first_bad = None
    for kind, names in (("x", response.state_names), ("u", response.input_names),
                        ("y", response.output_names)):
        a = np.asarray(getattr(response, kind), dtype=float)
        if a.size == 0:
            continue
        bad = ~np.isfinite(a)
        if np.any(bad):
            rows = np.any(bad, axis=1)
            i = int(np.argmax(rows))
            if first_bad is None or i < first_bad[0]:
                first_bad = (i, names[int(np.argmax(bad[i]))])
            bad_rows |= rows
    metrics["nonfinite_samples"] = int(np.count_nonzero(bad_rows))
    if first_bad is not None:
        i, name = first_bad
        reasons.append(f"non-finite values in {metrics['nonfinite_samples']} of {t.size} "
                       f"samples, first at t = {t[i]:.4g} s in {name!r}")
    if not np.all(np.isfinite(t)):
        reasons.append("non-finite sample times")

    # the integrator's own report
    stats = getattr(response, "stats", None) or {}
    if stats.get("success") is False:
        reasons.append(f"the integrator reported failure "
                       f"({stats.get('return_status', 'no status')})")
    tcur = stats.get("tcur")
    if isinstance(tcur, (int, float)) and math.isfinite(tcur) and t.size \
            and tcur < t[-1] - 1e-9 * max(1.0, abs(t[-1])):
        reasons.append(f"the integrator stopped at t = {tcur:.6g} s before the end of "
                       f"the record ({t[-1]:.6g} s)")

    pr = _passenger_part(response)
    # largest segment rotation from the initial orientation
    th_cols = np.column_stack([pr[f"{b}_theta"] for b in BODIES])
    dev = np.degrees(np.abs(th_cols - th_cols[0]))
    dev = np.where(np.isfinite(dev), dev, -np.inf)
    k = int(np.argmax(dev))
    i, j = divmod(k, dev.shape[1])
    rot = float(dev[i, j]) if np.isfinite(dev[i, j]) else float("nan")
    metrics.update(max_rotation_deg=rot, max_rotation_segment=BODIES[j],
                   max_rotation_time=float(t[i]))
    if rot > th.max_rotation_deg:
        what = ("the passive trunk folded" if rot > FOLD_DEG else
                "beyond the passive model's range of validity")
        reasons.append(f"segment {BODIES[j]!r} rotated {rot:.1f} deg from its initial "
                       f"orientation at t = {t[i]:.3g} s (limit {th.max_rotation_deg:g} "
                       f"deg): {what}")

    # contacts: backrest pads loaded at the start, the cushion
    def unloaded(contact):
        f, q = f"{contact}_force", f"{contact}_q"
        if f not in pr or q not in pr:
            skipped.append(contact)
            return None, None
        force, comp = np.asarray(pr[f]), np.asarray(pr[q])
        return (force <= th.unloaded_force) | (comp <= 0.0), float(force[0])

    for pad in BACKREST_CONTACTS:
        mask, f0 = unloaded(pad)
        if mask is None:
            continue
        if not f0 > th.unloaded_force:
            metrics[f"{pad}_unloaded"] = 0.0          # not in use at the start
            continue
        dur, t0 = _longest_run(mask, t)
        metrics[f"{pad}_unloaded"] = dur
        if dur > th.max_pad_unloaded:
            reasons.append(f"backrest pad {pad!r} (loaded with {f0:.3g} N at the start) "
                           f"unloaded for {dur:.3g} s from t = {t0:.3g} s (limit "
                           f"{th.max_pad_unloaded:g} s): the trunk left the backrest")
    mask, f0 = unloaded("cushion")
    if mask is not None:
        dur, t0 = _longest_run(mask, t)
        metrics["cushion_unloaded"] = dur
        if dur > th.max_cushion_unloaded:
            reasons.append(f"cushion unloaded for {dur:.3g} s from t = {t0:.3g} s (limit "
                           f"{th.max_cushion_unloaded:g} s): the passenger lifted off "
                           "the seat")

    # muscles preloaded at the start
    for mu in MUSCLES:
        f = f"{mu}_force"
        if f not in pr:
            skipped.append(mu)
            continue
        force = np.asarray(pr[f])
        if not force[0] > 0.0:
            metrics[f"{mu}_slack"] = 0.0
            continue
        dur, t0 = _longest_run(force <= _SLACK_FRACTION * force[0], t)
        metrics[f"{mu}_slack"] = dur
        if th.max_muscle_slack is not None and dur > th.max_muscle_slack:
            reasons.append(f"muscle {mu!r} slack for {dur:.3g} s from t = {t0:.3g} s "
                           f"(limit {th.max_muscle_slack:g} s)")
    metrics["skipped"] = tuple(skipped)
    return Verdict(valid=not reasons, reasons=tuple(reasons), metrics=metrics, thresholds=th)
