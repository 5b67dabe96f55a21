"""Parameters of the passenger model (paper Tables 1-12), as frozen dataclasses in SI units.

Two objects:

* :class:`PassengerParameters` -- every mechanical value (masses, inertias, stiffness and
  damping of every element, seat, backrest, gravity). Derived values are computed from
  their inputs: intervertebral translational damping from Eq. 38 and muscle stiffness and
  damping from Eq. 39. A derived value can still be set explicitly by name, which
  overrides the formula.
* :class:`PassengerGeometry` -- the geometry of Tables 8-12 (initial posture, interface
  offsets, muscle attachment points, backrest contact points).

Every field carries its symbol, unit and source in ``dataclasses.fields(...)[i].metadata``
and in the class docstring. Variants are made by replacement::

    p = PassengerParameters()
    soft = p.replace(k_seat=40e3, b_seat=900.0)
    undamped = p.without_damping()

Invalid values raise :class:`~passenger_ocp.errors.ParameterError` naming the field.

Presets: :meth:`PassengerParameters.preset` returns a named parameter set --
``'paper'`` (the paper's printed values, exactly ``PassengerParameters()``) or
``'calibrated'`` (identified from published human response data, shipped as a TOML file
in the package data; ``docs/fidelity.md``). :func:`resolve_passenger` turns a preset name
or a TOML file name (the command lines' ``--passenger``) into parameters.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, Self

import numpy as np
from numpy.typing import ArrayLike

from .errors import ParameterError
from .names import BACKREST_CONTACTS, BODIES, JOINT_BODIES, JOINTS, MUSCLE_BODY, MUSCLES
from .validation import validate_p

__all__ = [
    "PassengerParameters",
    "PassengerGeometry",
    "KELLER_INITIAL",
    "PAPER_TABLE3",
    "PAPER_MUSCLE_VALUES",
    "load_parameters",
    "save_parameters",
    "PRESETS",
    "resolve_passenger",
]

#: Named parameter sets: name -> one-line description (:meth:`PassengerParameters.preset`).
PRESETS = {
    "paper": "the paper's printed values (Tables 1-12; exactly PassengerParameters())",
    "calibrated": "identified from published seated-human response data, masses and "
                  "geometry kept (docs/fidelity.md)",
}

# --------------------------------------------------------------------------------------
# Paper values (as printed) kept for cross-checks; the model uses the fields below.
# --------------------------------------------------------------------------------------

#: Table 2, initial (Keller et al.) translational stiffness (k_a, k_s) in N/m.
KELLER_INITIAL = {
    "seat_pelvis": (300e3, 200e3),
    "L5S1": (510e3, 45e3),
    "L4L5": (450e3, 30e3),
    "L3L4": (525e3, 30e3),
    "L2L3": (600e3, 35e3),
    "L1L2": (620e3, 40e3),
    "TL1": (640e3, 50e3),
    "neck": (1250e3, 30e3),
}

#: Table 3, modified damping (b_a, b_s) in N s/m, as printed (for the Eq. 38 test).
PAPER_TABLE3 = {
    "seat_pelvis": (938.0, 894.0),
    "L5S1": (971.0, 337.0),
    "L4L5": (581.0, 175.0),
    "L3L4": (615.0, 172.0),
    "L2L3": (646.0, 182.0),
    "L1L2": (644.0, 191.0),
    "TL1": (1436.0, 468.0),
    "neck": (2181.0, 394.0),
}

#: Muscle stiffness (N/m) and damping (N s/m) recomputed in MODEL_NOTES.md from Eq. 39.
PAPER_MUSCLE_VALUES = {
    "longissimus": (437.6, 97.3),
    "multifidus_L1": (127.0, 17.7),
    "multifidus_L2": (250.6, 25.3),
    "multifidus_L3": (473.7, 35.4),
    "multifidus_L4": (835.0, 47.8),
    "multifidus_L5": (1355.9, 62.3),
}

_T1_MASS = {"pelvis": 8.1541, "L5": 2.1243, "L4": 2.0367, "L3": 1.9710, "L2": 1.8907,
            "L1": 1.8250, "thorax": 16.0746, "head": 5.0662}
_T1_IYY = {"pelvis": 300.0, "L5": 54.6, "L4": 52.0, "L3": 54.1, "L2": 59.1, "L1": 64.0,
           "thorax": 1250.0, "head": 293.4}  # 1e-4 kg m^2
_T2_MOD = {"seat_pelvis": (108e3, 98e3), "L5S1": (184e3, 22.1e3), "L4L5": (162e3, 14.7e3),
           "L3L4": (189e3, 14.7e3), "L2L3": (216e3, 17.15e3), "L1L2": (223.2e3, 19.6e3),
           "TL1": (230.4e3, 24.5e3), "neck": (450e3, 14.7e3)}
_T4_KR = {"seat_pelvis": 700.0, "L5S1": 75.0, "L4L5": 80.0, "L3L4": 100.0, "L2L3": 120.0,
          "L1L2": 140.0, "TL1": 160.0, "neck": 400.0}
_T7 = {  # L0 (cm), A (cm^2)
    "longissimus": (26.57, 18.5), "multifidus_L1": (14.03, 1.95),
    "multifidus_L2": (11.59, 3.18), "multifidus_L3": (9.14, 4.74),
    "multifidus_L4": (7.11, 6.50), "multifidus_L5": (4.81, 7.14),
}


def _f(default, symbol, unit, source, doc, *, kind="nonneg"):
    """A documented dataclass field. ``kind``: 'pos' (> 0), 'nonneg' (>= 0), 'real', 'opt'."""
    return dataclasses.field(default=default, metadata={
        "symbol": symbol, "unit": unit, "source": source, "doc": doc, "kind": kind})


def _parameter_fields():
    spec = []
    for b in BODIES:
        spec.append((f"m_{b}", float, _f(_T1_MASS[b], f"m_{b}", "kg", "Table 1",
                                         f"Mass of the {b}.", kind="pos")))
        spec.append((f"I_{b}", float, _f(_T1_IYY[b] * 1e-4, f"I_yy,{b}", "kg m^2", "Table 1",
                                         f"Sagittal moment of inertia of the {b} about its CG.",
                                         kind="pos")))
    for j in JOINTS:
        bot, top = JOINT_BODIES[j]
        ka, ks = _T2_MOD[j]
        spec.append((f"k_axial_{j}", float, _f(ka, f"k_a,{j}", "N/m", "Table 2 (modified)",
                                               f"Axial stiffness of the {j} compliance.")))
        src = "Table 2 (modified; 0.49 x 35 kN/m, printed 17.6 is a typo: Table 3 uses 17.15)" \
            if j == "L2L3" else "Table 2 (modified)"
        spec.append((f"k_shear_{j}", float, _f(ks, f"k_s,{j}", "N/m", src,
                                               f"Shear stiffness of the {j} compliance.")))
        spec.append((f"k_rotary_{j}", float, _f(_T4_KR[j], f"k_r,{j}", "N m/rad", "Table 4",
                                                f"Rotary stiffness of the {j} compliance.")))
        spec.append((f"b_rotary_{j}", float, _f(1.2, f"b_r,{j}", "N m s/rad", "Table 4",
                                                f"Rotary damping of the {j} compliance.")))
        spec.append((f"b_axial_{j}", float | None, _f(
            None, f"b_a,{j}", "N s/m", "Eq. 38 / Table 3",
            f"Axial damping of {j}; None = Eq. 38: 2 zeta_disc sqrt(k_a (m_{bot}+m_{top})/2) "
            "(the seat side uses the pelvis mass).", kind="opt")))
        spec.append((f"b_shear_{j}", float | None, _f(
            None, f"b_s,{j}", "N s/m", "Eq. 38 / Table 3",
            f"Shear damping of {j}; None = Eq. 38 with k_s.", kind="opt")))
    spec.append(("zeta_disc", float, _f(0.5, "zeta", "-", "Eq. 38",
                                        "Damping ratio of the intervertebral translational dampers.")))
    spec.append(("E_multifidus", float, _f(91.34e3, "E_m", "Pa", "Table 6",
                                           "Young's modulus of the multifidus muscles.", kind="pos")))
    spec.append(("E_longissimus", float, _f(62.85e3, "E_m", "Pa", "Table 6",
                                            "Young's modulus of the longissimus muscle.", kind="pos")))
    spec.append(("zeta_muscle", float, _f(0.58, "zeta_m", "-", "Table 6",
                                          "Damping ratio of the muscles (Eq. 39).")))
    for m in MUSCLES:
        L0, A = _T7[m]
        spec.append((f"L0_{m}", float, _f(L0 * 1e-2, f"L0,{m}", "m", "Table 7",
                                          f"Unstretched length of the {m} (enters k only, Eq. 39).",
                                          kind="pos")))
        spec.append((f"A_{m}", float, _f(A * 1e-4, f"A_m,{m}", "m^2", "Table 7",
                                         f"Cross-sectional area of the {m}.", kind="pos")))
        spec.append((f"k_{m}", float | None, _f(
            None, f"k_m,{m}", "N/m", "Eq. 39", f"Stiffness of the {m}; None = E A / L0.",
            kind="opt")))
        spec.append((f"b_{m}", float | None, _f(
            None, f"b_m,{m}", "N s/m", "Eq. 39",
            f"Damping of the {m}; None = 2 zeta_m sqrt(k_m m_{MUSCLE_BODY[m]}).", kind="opt")))
    spec += [
        ("m_seat", float, _f(13.6, "m_seat", "kg", "Table 5", "Hip-cushion (seat) mass.", kind="pos")),
        ("k_seat", float, _f(80e3, "k_seat", "N/m", "Table 5", "Hip-cushion stiffness.")),
        ("b_seat", float, _f(1350.0, "b_seat", "N s/m", "Table 5", "Hip-cushion damping.")),
    ]
    for c, where in zip(BACKREST_CONTACTS, ("lumbar (L3 spinous process)", "thoracic (T7)")):
        spec.append((f"k_{c}", float, _f(
            20e3, f"k_SBR,{c}", "N/m", "project default (docs/model.md)",
            f"Stiffness of the {where} backrest pad; the paper gives none.")))
        spec.append((f"b_{c}", float, _f(
            300.0, f"b_SBR,{c}", "N s/m", "project default (docs/model.md)",
            f"Damping of the {where} backrest pad; the paper gives none.")))
    spec += [
        ("beta", float, _f(0.0, "beta", "rad", "Section 2.1 (0 = upright)",
                           "Backrest inclination (recline); tilts both pad normals.", kind="real")),
        ("g", float, _f(9.81, "g", "m/s^2", "project default",
                        "Gravitational acceleration (9.81 gives the 517.4 N of 52.74 kg).",
                        kind="pos")),
    ]
    return spec


def _geometry_fields():
    t12 = {"head": (75.6, -55.9, 767.7), "thorax": (104.0, -10.7, 505.7),
           "L1": (65.9, -45.4, 308.4), "L2": (71.3, -58.4, 271.0), "L3": (83.9, -63.8, 231.8),
           "L4": (98.8, -61.4, 192.0), "L5": (107.6, -50.5, 155.8),
           "pelvis": (135.0, -17.3, 109.6)}
    spec = []
    for b in BODIES:
        th, x, z = t12[b]
        spec.append((f"theta0_{b}", float, _f(math.radians(th), f"theta0,{b}", "rad", "Table 12",
                                              f"Initial angle of the {b} (from +x towards +z).",
                                              kind="real")))
        spec.append((f"x0_{b}", float, _f(x * 1e-3, f"x0,{b}", "m", "Table 12",
                                          f"Initial x of the {b} CG (seat-base origin).", kind="real")))
        spec.append((f"z0_{b}", float, _f(z * 1e-3, f"z0,{b}", "m", "Table 12",
                                          f"Initial z of the {b} CG.", kind="real")))
    half = {"L1": 13.8, "L2": 14.5, "L3": 14.6, "L4": 15.1, "L5": 13.9}
    for b, h in half.items():
        spec.append((f"h_{b}", float, _f(h * 1e-3, f"D_{b}", "m", "Table 10",
                                         f"Tangential half-thickness of {b} (both interfaces).")))
    spec += [
        ("h_pelvis_top", float, _f(37.5e-3, "D_pelvis-L5", "m", "Table 10",
                                   "Pelvis CG to its L5S1 interface, along e_t.")),
        ("h_head", float, _f(121.4e-3, "D_head-thorax", "m", "Table 10",
                             "Head CG to its neck interface, along -e_t.")),
        ("pelvis_seat_t", float, _f(-89.8e-3, "", "m", "Table 11",
                                    "Pelvis CG to seat-pelvis interface, tangential.", kind="real")),
        ("pelvis_seat_n", float, _f(65.3e-3, "", "m", "Table 11",
                                    "Pelvis CG to seat-pelvis interface, normal.", kind="real")),
        ("thorax_L1_t", float, _f(-164.9e-3, "", "m", "Table 11",
                                  "Thorax CG to T-L1 interface, tangential.", kind="real")),
        ("thorax_L1_n", float, _f(67.4e-3, "", "m", "Table 11",
                                  "Thorax CG to T-L1 interface, normal.", kind="real")),
        ("thorax_head_t", float, _f(265.1e-3, "", "m", "Table 11",
                                    "Thorax CG to thorax-head point, tangential (used only with "
                                    "neck_interface='table11').", kind="real")),
        ("thorax_head_n", float, _f(-19.6e-3, "", "m", "Table 11",
                                    "Thorax CG to thorax-head point, normal.", kind="real")),
        ("neck_interface", str, _f(
            "head", "", "-", "project decision (docs/model.md)",
            "Where the neck compliance acts: 'head' = the head's Table 10 interface (121.4 mm "
            "below the head CG), with the thorax end placed at the same point; 'table11' = the "
            "thorax end at Table 11's point (on the head CG), head end at Table 10's.",
            kind="choice")),
    ]
    t8 = {"longissimus": (171.2, 178.3, 178.1, 44.2), "multifidus_L1": (89.8, 68.8, 150.5, 46.9),
          "multifidus_L2": (89.6, 66.8, 158.0, 51.1), "multifidus_L3": (101.9, 72.6, 165.9, 61.2),
          "multifidus_L4": (108.1, 68.6, 164.9, 65.2), "multifidus_L5": (105.2, 63.3, 164.8, 67.3)}
    for m, (av, lv, ap, lp) in t8.items():
        spec += [
            (f"alpha_v_{m}", float, _f(math.radians(av), "alpha_v", "rad", "Table 8",
                                       f"Attachment angle of the {m} on its vertebra.", kind="real")),
            (f"lambda_v_{m}", float, _f(lv * 1e-3, "lambda_v", "m", "Table 8",
                                        f"CG-to-attachment distance of the {m} on its vertebra.")),
            (f"alpha_p_{m}", float, _f(math.radians(ap), "alpha_p", "rad", "Table 8",
                                       f"Attachment angle of the {m} on the pelvis.", kind="real")),
            (f"lambda_p_{m}", float, _f(lp * 1e-3, "lambda_p", "m", "Table 8",
                                        f"CG-to-attachment distance of the {m} on the pelvis.")),
        ]
    t9 = {"backrest_lumbar": (212.5, 69.9, 19.3), "backrest_thoracic": (438.9, 64.8, 66.8)}
    for c, (d, dx, dz) in t9.items():
        spec += [
            (f"d_{c}", float, _f(d * 1e-3, "d", "m", "Table 9",
                                 f"Height of the {c} point above the seat base.")),
            (f"Dx_{c}", float, _f(dx * 1e-3, "D_x", "m", "Table 9",
                                  f"x-distance from the CG to the {c} point.", kind="real")),
            (f"Dz_{c}", float, _f(dz * 1e-3, "D_z", "m", "Table 9",
                                  f"z-distance from the CG down to the {c} point.", kind="real")),
        ]
    return spec


def _check_value(name, value, kind):
    if kind == "choice":
        return
    if kind == "opt" and value is None:
        return
    if isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"parameter {name!r} must be a real number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"parameter {name!r} must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ParameterError(f"parameter {name!r} must be finite, got {value!r}")
    if kind == "pos" and v <= 0.0:
        raise ParameterError(f"parameter {name!r} must be > 0, got {value!r}")
    if kind in ("nonneg", "opt") and v < 0.0:
        raise ParameterError(f"parameter {name!r} must be >= 0, got {value!r}")


class _Frozen:
    """Behaviour shared by the parameter dataclasses: validation, replace, dict/TOML."""

    if TYPE_CHECKING:
        # the fields come from dataclasses.make_dataclass (PassengerGeometry,
        # PassengerParameters below): to a type checker every field is an attribute
        __dataclass_fields__: ClassVar[dict[str, Any]]

        def __getattr__(self, name: str) -> Any: ...

    def __post_init__(self):
        for f in dataclasses.fields(self):
            if f.name == "geometry":
                if not isinstance(self.geometry, PassengerGeometry):
                    raise ParameterError("parameter 'geometry' must be a PassengerGeometry, "
                                         f"got {self.geometry!r}")
                continue
            v = getattr(self, f.name)
            _check_value(f.name, v, f.metadata["kind"])
            if f.metadata["kind"] not in ("choice",) and v is not None:
                object.__setattr__(self, f.name, float(v))
        if getattr(self, "neck_interface", "head") not in ("head", "table11"):
            raise ParameterError("parameter 'neck_interface' must be 'head' or 'table11', "
                                 f"got {self.neck_interface!r}")

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls) if f.name != "geometry")

    def replace(self, **changes: Any) -> Self:
        """Return a copy with the named fields changed; unknown names raise ParameterError."""
        valid = set(self.field_names()) | ({"geometry"} if hasattr(self, "geometry") else set())
        unknown = sorted(set(changes) - valid)
        if unknown:
            raise ParameterError(
                f"unknown parameter name(s) {unknown} for {type(self).__name__}; "
                f"valid names are: {', '.join(sorted(valid))}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain ``{name: value}`` of the stored fields (``None`` = derived value)."""
        return {n: getattr(self, n) for n in self.field_names()}

    @classmethod
    def describe(cls) -> list[tuple[str, str, str, str, str]]:
        """Rows ``(name, symbol, unit, source, doc)`` for every field."""
        return [(f.name, f.metadata["symbol"], f.metadata["unit"], f.metadata["source"],
                 f.metadata["doc"]) for f in dataclasses.fields(cls) if f.name != "geometry"]


def _docstring(title, spec):
    lines = [title, "", "Parameters", "----------"]
    for name, typ, fld in spec:
        md = fld.metadata
        t = "float or None" if md["kind"] == "opt" else ("str" if md["kind"] == "choice" else "float")
        lines.append(f"{name} : {t}")
        lines.append(f"    {md['doc']} Symbol {md['symbol'] or '-'}, unit {md['unit']}, "
                     f"source {md['source']}; default {fld.default!r}.")
    return "\n".join(lines)


_GEOM_SPEC = _geometry_fields()
if TYPE_CHECKING:
    class PassengerGeometry(_Frozen):
        # what a type checker sees of the dataclass made below
        def __init__(self, **fields: float) -> None: ...
else:
    PassengerGeometry = dataclasses.make_dataclass(
        "PassengerGeometry", [(n, t, f) for n, t, f in _GEOM_SPEC], bases=(_Frozen,),
        frozen=True, namespace={"__module__": __name__})
    PassengerGeometry.__doc__ = _docstring(
        "Geometry of the passenger model (paper Tables 8-12) in SI units (m, rad).",
        _GEOM_SPEC)

_PARAM_SPEC = _parameter_fields() + [
    ("geometry", PassengerGeometry, dataclasses.field(
        default_factory=PassengerGeometry,
        metadata={"symbol": "", "unit": "", "source": "Tables 8-12", "doc": "Geometry.",
                  "kind": "geometry"}))]


class _ParamMethods(_Frozen):
    def __post_init__(self):
        super().__post_init__()
        # the numeric vector through the one check of raw vectors (recline in rad, the
        # cushion's static sag, ...), so parameters and ``p`` arrays are judged alike
        validate_p(self.vector(), _P_NAMES)

    # ---- derived values ---------------------------------------------------------------
    def _mass(self, body):
        return self.m_pelvis if body == "seat" else getattr(self, f"m_{body}")

    def disc_damping(self, joint: str, direction: str) -> float:
        """Translational damping of a joint (N s/m): the field if set, else Eq. 38."""
        if direction not in ("axial", "shear"):
            raise ParameterError(f"direction must be 'axial' or 'shear', got {direction!r}")
        b = getattr(self, f"b_{direction}_{joint}")
        if b is not None:
            return b
        bot, top = JOINT_BODIES[joint]
        k = getattr(self, f"k_{direction}_{joint}")
        return 2.0 * self.zeta_disc * math.sqrt(k * (self._mass(bot) + self._mass(top)) / 2.0)

    def muscle_stiffness(self, muscle: str) -> float:
        """Muscle stiffness k_m = E A / L0 (Eq. 39), N/m, unless set explicitly."""
        k = getattr(self, f"k_{muscle}")
        if k is not None:
            return k
        E = self.E_longissimus if muscle == "longissimus" else self.E_multifidus
        return E * getattr(self, f"A_{muscle}") / getattr(self, f"L0_{muscle}")

    def muscle_damping(self, muscle: str) -> float:
        """Muscle damping b_m = 2 zeta_m sqrt(k_m m_v) (Eq. 39), N s/m, unless set."""
        b = getattr(self, f"b_{muscle}")
        if b is not None:
            return b
        m_v = getattr(self, f"m_{MUSCLE_BODY[muscle]}")
        return 2.0 * self.zeta_muscle * math.sqrt(self.muscle_stiffness(muscle) * m_v)

    @property
    def body_mass(self) -> float:
        """Total mass of the eight body segments, kg."""
        return sum(getattr(self, f"m_{b}") for b in BODIES)

    @property
    def total_mass(self) -> float:
        """Body plus seat mass, kg (the mass the floor carries at rest)."""
        return self.body_mass + self.m_seat

    # ---- the parameter vector p ---------------------------------------------------------
    def vector_names(self) -> tuple[str, ...]:
        """Names of the entries of the numeric parameter vector ``p`` of the model."""
        return _P_NAMES

    def vector(self) -> np.ndarray:
        """The effective numeric parameter vector ``p`` (derived values evaluated)."""
        vals = []
        for n in _P_NAMES:
            vals.append(self.effective(n))
        return np.array(vals, dtype=float)

    def effective(self, name: str) -> float:
        """Effective value of entry ``name`` of ``p`` (derived values evaluated)."""
        for d in ("axial", "shear"):
            pre = f"b_{d}_"
            if name.startswith(pre) and name[len(pre):] in JOINTS:
                return self.disc_damping(name[len(pre):], d)
        if name.startswith("k_") and name[2:] in MUSCLES:
            return self.muscle_stiffness(name[2:])
        if name.startswith("b_") and name[2:] in MUSCLES:
            return self.muscle_damping(name[2:])
        if name not in _P_NAMES:
            raise ParameterError(f"{name!r} is not an entry of the parameter vector; valid "
                                 f"names are: {', '.join(_P_NAMES)}")
        return getattr(self, name)

    def without_damping(self) -> Self:
        """The same parameters with every damper set to zero (discs, rotary, muscles,
        seat cushion and backrest)."""
        ch = {"zeta_disc": 0.0, "zeta_muscle": 0.0, "b_seat": 0.0}
        for j in JOINTS:
            ch[f"b_rotary_{j}"] = 0.0
            for d in ("axial", "shear"):
                if getattr(self, f"b_{d}_{j}") is not None:
                    ch[f"b_{d}_{j}"] = 0.0
        for m in MUSCLES:
            if getattr(self, f"b_{m}") is not None:
                ch[f"b_{m}"] = 0.0
        for c in BACKREST_CONTACTS:
            ch[f"b_{c}"] = 0.0
        return self.replace(**ch)

    def from_vector(self, p: ArrayLike) -> Self:
        """Parameters whose effective vector is ``p`` (derived values become explicit)."""
        pv = np.asarray(p, dtype=float).ravel()
        if pv.size != len(_P_NAMES):
            raise ParameterError(f"parameter vector must have {len(_P_NAMES)} entries, "
                                 f"got {pv.size}")
        return self.replace(**dict(zip(_P_NAMES, map(float, pv))))

    # ---- presets --------------------------------------------------------------------------
    @classmethod
    def preset(cls, name: str) -> PassengerParameters:
        """A named parameter set (see :data:`PRESETS`).

        Parameters
        ----------
        name : str
            ``'paper'``: the paper's printed values, identical to ``PassengerParameters()``.
            ``'calibrated'``: the set identified from published human data
            (``passenger_ocp/data/presets/calibrated.toml``; sources, fitted data and
            plausibility ranges in ``docs/fidelity.md``).

        Returns
        -------
        PassengerParameters

        Raises
        ------
        ParameterError
            For an unknown name (lists the valid ones).

        Examples
        --------
        >>> PassengerParameters.preset("paper") == PassengerParameters()
        True
        """
        if not isinstance(name, str) or name not in PRESETS:
            raise ParameterError(f"unknown passenger preset {name!r}; valid presets: "
                                 f"{', '.join(PRESETS)}")
        if name == "paper":
            return cls()
        return load_parameters(_preset_path(name))

    # ---- TOML -----------------------------------------------------------------------------
    def to_toml(self, path: str | os.PathLike[str]) -> None:
        """Write the parameters (and geometry) to a TOML file."""
        save_parameters(self, path)

    @classmethod
    def from_toml(cls, path: str | os.PathLike[str]) -> PassengerParameters:
        """Read parameters from a TOML file written by :meth:`to_toml` (or by hand)."""
        return load_parameters(path)


def _p_names():
    names = []
    for b in BODIES:
        names += [f"m_{b}", f"I_{b}"]
    for j in JOINTS:
        for d in ("axial", "shear", "rotary"):
            names += [f"k_{d}_{j}", f"b_{d}_{j}"]
    for m in MUSCLES:
        names += [f"k_{m}", f"b_{m}"]
    names += ["m_seat", "k_seat", "b_seat"]
    for c in BACKREST_CONTACTS:
        names += [f"k_{c}", f"b_{c}"]
    names += ["beta", "g"]
    return tuple(names)


_P_NAMES = _p_names()

if TYPE_CHECKING:
    class PassengerParameters(_ParamMethods):
        # what a type checker sees of the dataclass made below
        geometry: PassengerGeometry

        def __init__(self, **fields: Any) -> None: ...
else:
    PassengerParameters = dataclasses.make_dataclass(
        "PassengerParameters", [(n, t, f) for n, t, f in _PARAM_SPEC],
        bases=(_ParamMethods,), frozen=True, namespace={"__module__": __name__})
    PassengerParameters.__doc__ = _docstring(
        "Mechanical parameters of the passenger model (paper Tables 1-7 and Eqs. 38-39), "
        "SI units.\n\n"
        "Frozen; make variants with :meth:`replace`. Derived fields left at ``None`` are "
        "computed from Eq. 38 (disc damping) and Eq. 39 (muscle stiffness, damping).",
        _PARAM_SPEC[:-1])


def save_parameters(params: PassengerParameters, path: str | os.PathLike[str]) -> None:
    """Write ``params`` (a :class:`PassengerParameters`) to TOML; derived values that are
    ``None`` are omitted (they stay derived on reading)."""
    import tomli_w

    data = {k: v for k, v in params.to_dict().items() if v is not None}
    data["geometry"] = params.geometry.to_dict()
    Path(path).write_text(tomli_w.dumps(data))


def _preset_path(name):
    return Path(__file__).resolve().parent / "data" / "presets" / f"{name}.toml"


def resolve_passenger(spec: str | Path | PassengerParameters | None) -> PassengerParameters:
    """Parameters for a command line's ``--passenger`` value.

    Parameters
    ----------
    spec : str, pathlib.Path, PassengerParameters or None
        A preset name (:data:`PRESETS`), the name (or path) of a TOML parameter file
        (suffix ``.toml``), parameters (returned as they are) or None (the ``'paper'``
        preset).

    Returns
    -------
    PassengerParameters

    Raises
    ------
    ParameterError
        For an unknown preset name, a missing file, or a file that is not a valid
        parameter file (the message names the value).
    """
    if spec is None:
        return PassengerParameters.preset("paper")
    if isinstance(spec, _ParamMethods):
        return spec
    if not isinstance(spec, (str, Path)):
        raise ParameterError(f"passenger must be a preset name ({', '.join(PRESETS)}) or a "
                             f"TOML file, got {spec!r}")
    text = str(spec)
    if text in PRESETS:
        return PassengerParameters.preset(text)
    path = Path(text)
    if path.suffix.lower() != ".toml":
        raise ParameterError(f"unknown passenger {text!r}: expected a preset name "
                             f"({', '.join(PRESETS)}) or a parameter file ending in .toml")
    if not path.is_file():
        raise ParameterError(f"passenger parameter file {text!r} does not exist")
    try:
        return load_parameters(path)
    except tomllib.TOMLDecodeError as err:
        raise ParameterError(f"passenger parameter file {text!r} is not valid TOML: "
                             f"{err}") from None


def load_parameters(path: str | os.PathLike[str]) -> PassengerParameters:
    """Read :class:`PassengerParameters` from a TOML file; unknown keys raise ParameterError.

    Missing keys take the paper's values.
    """
    with open(path, "rb") as fh:
        data = tomllib.load(fh)
    geom = data.pop("geometry", {})
    if not isinstance(geom, dict):
        raise ParameterError(f"'geometry' in {path} must be a table, got {geom!r}")
    base = PassengerParameters()
    return base.replace(geometry=base.geometry.replace(**geom), **data)
