"""Laboratory test conditions as objects: seat, backrest, recline, feet, postural control.

A :class:`TestCondition` describes how a measurement was made -- on a rigid or a
cushioned seat, with or without back support, with a reclined backrest -- and builds the
passenger model of that setup, so a published curve is compared with the model under the
condition it was measured in::

    from passenger_ocp.conditions import TestCondition, ISO_5982
    model = ISO_5982.model("calibrated")            # rigid seat, no backrest, postural control
    model = TestCondition(seat="cushioned", backrest=True).model()

What the model can represent (``docs/fidelity.md``, "Test conditions"):

* ``seat='rigid'``: the hip-cushion spring is made stiff (:data:`RIGID_SEAT_STIFFNESS`,
  1e7 N/m: the seat mass then moves with the base up to its 136 Hz mode); the body sits
  on the seat-pelvis tissue compliance. ``'cushioned'`` keeps the parameter set's cushion
  (or ``seat_stiffness`` / ``seat_damping``).
* ``backrest=False``: both backrest pads have zero stiffness and damping (they carry no
  force). The passive trunk is then unstable; a condition without backrest therefore
  uses postural control by default (``postural='auto'``).
* ``recline``: the backrest inclination ``beta`` (rad; tilts the pads, the posture is the
  Table 12 one). Needs a backrest.
* ``feet``: the model has no legs; only ``'supported'`` (the condition of ISO 5982 and of
  most seated studies) is accepted, other values raise :class:`ParameterError`.
* the vibration magnitude is recorded (``magnitude``, m/s^2 r.m.s.); the linearized model
  does not depend on it.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import ParameterError
from .names import BACKREST_CONTACTS
from .parameters import resolve_passenger
from .postural import PosturalControl
from .validation import MAX_RECLINE_RAD

if TYPE_CHECKING:
    from .model import Equilibrium, PassengerModel
    from .parameters import PassengerParameters

__all__ = ["TestCondition", "RIGID_SEAT_STIFFNESS", "ISO_5982", "CAR_SEAT", "RIGID_BACKREST",
           "CONDITIONS", "condition"]

#: Hip-cushion stiffness used for a rigid seat (N/m): the 13.6 kg seat mass then has its
#: own mode at sqrt(1e7 / 13.6) / (2 pi) = 136 Hz, far above the 20 Hz of the data.
RIGID_SEAT_STIFFNESS = 1e7

_SEATS = ("rigid", "cushioned")


@dataclasses.dataclass(frozen=True)
class TestCondition:
    """A laboratory set-up of a seated-vibration measurement.

    Parameters
    ----------
    name : str
        Label (reports, plots).
    seat : {'rigid', 'cushioned'}
        ``'rigid'``: the seat mass moves with the base (cushion stiffness
        :data:`RIGID_SEAT_STIFFNESS`); ``'cushioned'``: the parameter set's cushion.
    backrest : bool
        Back support by the two pads (True) or none (False: zero pad stiffness and
        damping).
    recline : float
        Backrest inclination beta (rad, 0 = upright); needs ``backrest=True``.
    feet : str
        ``'supported'`` only (the model has no legs).
    postural : PosturalControl, 'auto' or None
        Active trunk/neck control. ``'auto'`` (default): :class:`PosturalControl()`
        without a backrest (the passive trunk is unstable there), none with one.
    seat_stiffness, seat_damping : float, optional
        Cushion values (N/m, N s/m) for ``seat='cushioned'``, overriding the parameter
        set's.
    engage : float
        Equilibrium margin of the one-sided elements (m; ``PassengerModel.equilibrium``).
    magnitude : float, optional
        Vibration magnitude of the measurement (m/s^2 r.m.s.), recorded only.
    description : str
        Free text (e.g. the source's wording of the set-up).

    Examples
    --------
    >>> model = TestCondition(seat="rigid", backrest=False).model()     # doctest: +SKIP
    >>> model.postural is not None                                      # doctest: +SKIP
    True
    """

    __test__ = False          # not a pytest test class

    name: str = "custom"
    seat: str = "cushioned"
    backrest: bool = True
    recline: float = 0.0
    feet: str = "supported"
    postural: PosturalControl | str | None = "auto"
    seat_stiffness: float | None = None
    seat_damping: float | None = None
    engage: float = 5e-3
    magnitude: float | None = None
    description: str = ""

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"condition name must be a non-empty string, got "
                                 f"{self.name!r}")
        if self.seat not in _SEATS:
            raise ParameterError(f"condition {self.name!r}: seat must be one of {_SEATS}, "
                                 f"got {self.seat!r}")
        if not isinstance(self.backrest, bool):
            raise ParameterError(f"condition {self.name!r}: backrest must be true or false, "
                                 f"got {self.backrest!r}")
        if not (isinstance(self.recline, (int, float)) and math.isfinite(self.recline)
                and abs(self.recline) <= MAX_RECLINE_RAD):
            raise ParameterError(f"condition {self.name!r}: recline must be an angle in rad "
                                 f"within +-{MAX_RECLINE_RAD:.4g} (60 deg), got "
                                 f"{self.recline!r}")
        if self.recline != 0.0 and not self.backrest:
            raise ParameterError(f"condition {self.name!r}: recline = {self.recline!r} rad "
                                 "needs a backrest (backrest=false)")
        if self.feet != "supported":
            raise ParameterError(f"condition {self.name!r}: feet = {self.feet!r} cannot be "
                                 "represented (the model has no legs); only 'supported'")
        if not (self.postural in ("auto", None) or isinstance(self.postural, PosturalControl)):
            raise ParameterError(f"condition {self.name!r}: postural must be 'auto', None or "
                                 f"a PosturalControl, got {self.postural!r}")
        for fld in ("seat_stiffness", "seat_damping"):
            v = getattr(self, fld)
            if v is None:
                continue
            if self.seat == "rigid":
                raise ParameterError(f"condition {self.name!r}: {fld} applies to a "
                                     "cushioned seat, not to seat='rigid'")
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"condition {self.name!r}: {fld} must be a number >= 0, "
                                     f"got {v!r}")
        if not (isinstance(self.engage, (int, float)) and math.isfinite(self.engage)
                and self.engage >= 0):
            raise ParameterError(f"condition {self.name!r}: engage must be a length >= 0 in "
                                 f"m, got {self.engage!r}")
        if self.magnitude is not None and not (
                isinstance(self.magnitude, (int, float)) and math.isfinite(self.magnitude)
                and self.magnitude > 0):
            raise ParameterError(f"condition {self.name!r}: magnitude must be a positive "
                                 f"r.m.s. acceleration in m/s^2, got {self.magnitude!r}")

    # ---- what the condition changes ----------------------------------------------------
    def overrides(self) -> dict[str, float]:
        """``{parameter: value}`` the condition imposes on the passenger's parameters."""
        ch = {}
        if self.seat == "rigid":
            ch["k_seat"] = RIGID_SEAT_STIFFNESS
        else:
            if self.seat_stiffness is not None:
                ch["k_seat"] = float(self.seat_stiffness)
            if self.seat_damping is not None:
                ch["b_seat"] = float(self.seat_damping)
        if not self.backrest:
            for c in BACKREST_CONTACTS:
                ch[f"k_{c}"] = 0.0
                ch[f"b_{c}"] = 0.0
        ch["beta"] = float(self.recline)
        return ch

    def postural_control(self) -> PosturalControl | None:
        """The :class:`PosturalControl` of this condition (or None)."""
        if self.postural == "auto":
            return None if self.backrest else PosturalControl()
        return self.postural

    def parameters(self, passenger: PassengerParameters | str | Path | None = None
                   ) -> PassengerParameters:
        """The passenger's parameters under this condition.

        Parameters
        ----------
        passenger : PassengerParameters, str, pathlib.Path or None
            Parameters, a preset name or a TOML file (:func:`resolve_passenger`);
            default the ``'paper'`` preset.

        Returns
        -------
        PassengerParameters
        """
        return resolve_passenger(passenger).replace(**self.overrides())

    def model(self, passenger: PassengerParameters | str | Path | None = None, *,
              smooth: float = 1e-4) -> PassengerModel:
        """The :class:`PassengerModel` of this condition (see :meth:`parameters`)."""
        from .model import PassengerModel

        return PassengerModel(self.parameters(passenger), smooth=smooth,
                              postural=self.postural_control())

    def equilibrium(self, model: PassengerModel) -> Equilibrium:
        """``model.equilibrium(engage=self.engage)``."""
        return model.equilibrium(engage=self.engage)

    def replace(self, **changes: Any) -> TestCondition:
        """A copy with fields changed (unknown names raise ParameterError)."""
        names = {f.name for f in dataclasses.fields(self)}
        bad = sorted(set(changes) - names)
        if bad:
            raise ParameterError(f"unknown condition field(s) {bad}; valid: "
                                 f"{', '.join(sorted(names))}")
        return dataclasses.replace(self, **changes)

    def describe(self) -> str:
        """One line for reports."""
        post = self.postural_control()
        return (f"{self.name}: {self.seat} seat, "
                f"{'backrest' if self.backrest else 'no backrest'}"
                + (f" reclined {math.degrees(self.recline):.1f} deg" if self.recline else "")
                + f", feet {self.feet}, "
                + ("postural control" if post is not None else "passive trunk")
                + (f", {self.magnitude:g} m/s^2 r.m.s." if self.magnitude else ""))


#: ISO 5982:2001: rigid seat, erect posture without backrest, feet supported.
ISO_5982 = TestCondition(
    name="iso5982", seat="rigid", backrest=False,
    description="ISO 5982:2001 conditions: rigid platform, erect without backrest, feet "
                "supported and vibrated, 0.5-20 Hz, up to 5 m/s^2 r.m.s.")

#: Rigid seat with the two backrest pads (upright).
RIGID_BACKREST = TestCondition(name="rigid_backrest", seat="rigid", backrest=True)

#: The parameter set's cushioned car seat with backrest (the model's default set-up).
CAR_SEAT = TestCondition(name="car_seat", seat="cushioned", backrest=True)

#: Built-in conditions by name.
CONDITIONS = {c.name: c for c in (ISO_5982, RIGID_BACKREST, CAR_SEAT)}


def condition(spec: str | dict[str, Any] | TestCondition) -> TestCondition:
    """A :class:`TestCondition` from a built-in name, a dict of fields or a condition.

    Raises
    ------
    ParameterError
        For an unknown name or field (the message names it).
    """
    if isinstance(spec, TestCondition):
        return spec
    if isinstance(spec, str):
        if spec not in CONDITIONS:
            raise ParameterError(f"unknown test condition {spec!r}; built-in conditions: "
                                 f"{', '.join(CONDITIONS)}")
        return CONDITIONS[spec]
    if isinstance(spec, dict):
        fields = dict(spec)
        base = fields.pop("like", None)
        start = condition(base) if base is not None else TestCondition()
        post = fields.get("postural")
        if post is True:
            fields["postural"] = PosturalControl()
        elif post is False:
            fields["postural"] = None
        elif isinstance(post, dict):
            try:
                fields["postural"] = PosturalControl(**post)
            except TypeError as err:
                raise ParameterError(f"condition {fields.get('name', '?')!r}: invalid "
                                     f"postural table: {err}") from None
        return start.replace(**fields)
    raise ParameterError(f"a test condition must be a name, a table or a TestCondition, got "
                         f"{spec!r}")
