"""Parameters of the pitch-plane half-car, as a frozen dataclass in SI units.

The half-car lumps the left and right wheels of each axle, so every suspension and tyre
value here is an *axle* value (twice the per-wheel value of a full-vehicle data set).

Default data set
----------------
The masses, pitch inertia, axle distances, spring, damper and tyre rates are the
mid-size passenger-car data of

    S. Ikenaga, F. L. Lewis, J. Campos and L. Davis, "Active suspension control of
    ground vehicle based on a full-vehicle model", Proc. American Control Conference,
    Chicago, 2000, pp. 4019-4024 (vehicle parameter table),

given there per wheel (m_s = 1460 kg, I_y = 2460 kg m^2, m_uf = 40 kg, m_ur = 35.5 kg,
k_sf = 19 960 N/m, k_sr = 17 500 N/m, b_sf = 1290 N s/m, b_sr = 1620 N s/m,
k_tf = k_tr = 175 500 N/m, a = 1.011 m, b = 1.803 m) and doubled here to axle values.
The paper gives no tyre damping, CG height, seat location or bump stops: those are
project assumptions, marked ``project assumption`` in each field's ``source``.

.. note:: The values were taken from the literature as commonly reproduced and
   cross-checked against a public re-use of the same data set, not against a scan of
   the paper in this repository; check them against the paper before quoting them.

Every field carries its symbol, unit, source and a description in
``dataclasses.fields(HalfCarParameters)[i].metadata`` (keys ``symbol``, ``unit``,
``source``, ``doc``) and in the class docstring. Variants are made by replacement::

    p = HalfCarParameters()
    stiff = p.replace(k_f=50e3, c_f=3000.0)

Invalid values raise :class:`ridecore.errors.ParameterError` naming the field and
the value. Every field is an entry of the numeric parameter vector ``p`` of the CasADi
model (:meth:`HalfCarParameters.vector`, :meth:`HalfCarParameters.vector_names`), so an
optimiser can make any of them, e.g. the front and rear spring and damper rates,
decision variables.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike

from ridecore.errors import ParameterError

__all__ = ["HalfCarParameters", "DEFAULT_SOURCE"]

#: The published source of the default vehicle data set.
DEFAULT_SOURCE = ("Ikenaga, Lewis, Campos & Davis (2000), Active suspension control of ground "
                  "vehicle based on a full-vehicle model, Proc. ACC, pp. 4019-4024")

_IK = "Ikenaga et al. (2000)"
_IK2 = "Ikenaga et al. (2000), 2 x per-wheel value"


def _f(default, symbol, unit, source, doc, *, kind="nonneg"):
    """A documented dataclass field.

    ``kind`` is the validity rule: ``'pos'`` (> 0), ``'nonneg'`` (>= 0) or ``'real'``.
    """
    return dataclasses.field(default=default, metadata={
        "symbol": symbol, "unit": unit, "source": source, "doc": doc, "kind": kind})


def _check_value(name, value, kind):
    """Return ``value`` as a float, or raise ParameterError naming ``name`` and ``value``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ParameterError(f"parameter {name!r} must be a real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(f"parameter {name!r} must be finite, got {value!r}")
    if kind == "pos" and v <= 0.0:
        raise ParameterError(f"parameter {name!r} must be > 0, got {value!r}")
    if kind == "nonneg" and v < 0.0:
        raise ParameterError(f"parameter {name!r} must be >= 0, got {value!r}")
    return v


@dataclasses.dataclass(frozen=True, kw_only=True)
class HalfCarParameters:
    # NOTE: the class docstring is generated from the field metadata below.
    # ---- inertia ------------------------------------------------------------------------
    m_s: float = _f(1460.0, "m_s", "kg", _IK, "Sprung (body) mass.", kind="pos")
    J_y: float = _f(2460.0, "I_y", "kg m^2", _IK,
                    "Pitch moment of inertia of the sprung mass about its CG.", kind="pos")
    m_uf: float = _f(80.0, "m_uf", "kg", _IK2, "Front unsprung mass (axle).", kind="pos")
    m_ur: float = _f(71.0, "m_ur", "kg", _IK2, "Rear unsprung mass (axle).", kind="pos")
    # ---- geometry -----------------------------------------------------------------------
    a: float = _f(1.011, "a", "m", _IK, "Longitudinal distance from the CG to the front axle.",
                  kind="pos")
    b: float = _f(1.803, "b", "m", _IK, "Longitudinal distance from the CG to the rear axle.",
                  kind="pos")
    h_cg: float = _f(0.55, "h", "m", "project assumption (typical mid-size saloon)",
                     "Height of the sprung-mass CG above the ground; the pitch moment of a "
                     "longitudinal acceleration a_x is m_s a_x h (no anti-dive/anti-squat).",
                     kind="nonneg")
    x_seat: float = _f(-0.30, "x_seat", "m", "project assumption (front seat near mid-wheelbase)",
                       "Longitudinal position of the seat base from the CG along the body x "
                       "axis, positive forward.", kind="real")
    z_seat: float = _f(-0.10, "z_seat", "m",
                       "project assumption (cushion base 0.45 m above ground)",
                       "Height of the seat base above the CG along the body z axis (negative "
                       "= below the CG).", kind="real")
    # ---- suspension ---------------------------------------------------------------------
    k_f: float = _f(39920.0, "k_sf", "N/m", _IK2,
                    "Front suspension spring rate (axle, at the wheel).")
    k_r: float = _f(35000.0, "k_sr", "N/m", _IK2,
                    "Rear suspension spring rate (axle, at the wheel).")
    c_f: float = _f(2580.0, "b_sf", "N s/m", _IK2,
                    "Front damper rate in compression (bump), axle, at the wheel.")
    c_r: float = _f(3240.0, "b_sr", "N s/m", _IK2,
                    "Rear damper rate in compression (bump), axle, at the wheel.")
    rebound_ratio_f: float = _f(1.0, "r_reb,f", "-", "project default (symmetric damper)",
                                "Front rebound/compression damping ratio; rebound rate = "
                                "rebound_ratio_f * c_f (1 = linear symmetric damper).")
    rebound_ratio_r: float = _f(1.0, "r_reb,r", "-", "project default (symmetric damper)",
                                "Rear rebound/compression damping ratio.")
    # ---- bump and rebound stops (off by default: k_stop = k3_stop = 0) ------------------------
    gap_comp_f: float = _f(0.07, "g_c,f", "m", "project assumption",
                           "Front compression travel from the static position to the bump stop.")
    gap_comp_r: float = _f(0.07, "g_c,r", "m", "project assumption",
                           "Rear compression travel from the static position to the bump stop.")
    gap_reb_f: float = _f(0.08, "g_r,f", "m", "project assumption",
                          "Front rebound travel from the static position to the rebound stop.")
    gap_reb_r: float = _f(0.08, "g_r,r", "m", "project assumption",
                          "Rear rebound travel from the static position to the rebound stop.")
    k_stop_f: float = _f(0.0, "k_bs,f", "N/m", "project default (stops off)",
                         "Front stop linear rate; stop force k_stop d + k3_stop d^3 with d the "
                         "travel beyond the gap (e.g. 1e5 N/m to enable).")
    k_stop_r: float = _f(0.0, "k_bs,r", "N/m", "project default (stops off)",
                         "Rear stop linear rate.")
    k3_stop_f: float = _f(0.0, "k3_bs,f", "N/m^3", "project default (stops off)",
                          "Front stop cubic (progressive) rate (e.g. 1e8 N/m^3 to enable).")
    k3_stop_r: float = _f(0.0, "k3_bs,r", "N/m^3", "project default (stops off)",
                          "Rear stop cubic (progressive) rate.")
    # ---- tyres --------------------------------------------------------------------------
    k_tf: float = _f(351000.0, "k_tf", "N/m", _IK2, "Front tyre vertical stiffness (axle).",
                     kind="pos")
    k_tr: float = _f(351000.0, "k_tr", "N/m", _IK2, "Rear tyre vertical stiffness (axle).",
                     kind="pos")
    c_tf: float = _f(0.0, "c_tf", "N s/m", "project default (none in the source)",
                     "Front tyre vertical damping (axle).")
    c_tr: float = _f(0.0, "c_tr", "N s/m", "project default (none in the source)",
                     "Rear tyre vertical damping (axle).")
    # ---- environment --------------------------------------------------------------------
    g: float = _f(9.81, "g", "m/s^2", "project default", "Gravitational acceleration.",
                  kind="pos")

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name,
                               _check_value(f.name, getattr(self, f.name), f.metadata["kind"]))

    # ---- names, dict, variants -------------------------------------------------------------
    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of all fields, in declaration order (= :meth:`vector_names`)."""
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def describe(cls) -> list[tuple[str, str, str, str, str]]:
        """Rows ``(name, symbol, unit, source, doc)``, one per field."""
        return [(f.name, f.metadata["symbol"], f.metadata["unit"], f.metadata["source"],
                 f.metadata["doc"]) for f in dataclasses.fields(cls)]

    def replace(self, **changes: float) -> HalfCarParameters:
        """Return a copy with the named fields changed.

        Raises
        ------
        ParameterError
            For an unknown name (the message lists the valid names) or an invalid value.
        """
        valid = self.field_names()
        unknown = sorted(set(changes) - set(valid))
        if unknown:
            raise ParameterError(f"unknown parameter name(s) {unknown} for HalfCarParameters; "
                                 f"valid names are: {', '.join(valid)}")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, float]:
        """Plain ``{name: value}`` of every field."""
        return {n: getattr(self, n) for n in self.field_names()}

    def without_damping(self) -> HalfCarParameters:
        """The same vehicle with suspension and tyre damping set to zero."""
        return self.replace(c_f=0.0, c_r=0.0, c_tf=0.0, c_tr=0.0)

    # ---- the parameter vector p ------------------------------------------------------------
    @classmethod
    def vector_names(cls) -> tuple[str, ...]:
        """Names of the entries of the numeric parameter vector ``p`` of the model."""
        return cls.field_names()

    def vector(self) -> np.ndarray:
        """The numeric parameter vector ``p`` (float array, order of :meth:`vector_names`)."""
        return np.array([getattr(self, n) for n in self.field_names()], dtype=float)

    @classmethod
    def units(cls) -> dict[str, str]:
        """``{name: unit}`` of every entry of the parameter vector."""
        return {f.name: f.metadata["unit"] for f in dataclasses.fields(cls)}

    def from_vector(self, p: ArrayLike) -> HalfCarParameters:
        """Parameters whose :meth:`vector` is ``p``.

        Raises
        ------
        ParameterError
            If ``p`` has the wrong length or holds an invalid value.
        """
        pv = np.asarray(p, dtype=float).ravel()
        names = self.field_names()
        if pv.size != len(names):
            raise ParameterError(f"parameter vector must have {len(names)} entries, "
                                 f"got {pv.size}")
        return self.replace(**dict(zip(names, map(float, pv))))

    # ---- derived values -------------------------------------------------------------------
    @property
    def wheelbase(self) -> float:
        """Wheelbase ``a + b`` in m."""
        return self.a + self.b

    @property
    def total_mass(self) -> float:
        """Sprung plus unsprung mass in kg."""
        return self.m_s + self.m_uf + self.m_ur

    def static_loads(self) -> dict[str, float]:
        """Static loads at rest on level ground, in N.

        Returns
        -------
        dict
            ``susp_f``, ``susp_r`` (suspension forces, sprung weight shared by lever rule)
            and ``tyre_f``, ``tyre_r`` (tyre loads, adding the unsprung weights).
        """
        L = self.wheelbase
        sf = self.m_s * self.g * self.b / L
        sr = self.m_s * self.g * self.a / L
        return {"susp_f": sf, "susp_r": sr,
                "tyre_f": sf + self.m_uf * self.g, "tyre_r": sr + self.m_ur * self.g}

    def with_seat_mass(self, mass: float, *, x: float | None = None,
                       z: float | None = None) -> HalfCarParameters:
        """Rigidly add a point mass to the sprung mass (e.g. a passenger and seat).

        The combined body has mass ``m_s + mass``, a shifted CG and the pitch inertia
        from the parallel-axis theorem; the axle distances ``a``, ``b``, the CG height
        and the seat location are re-referenced to the new CG. The seat stays at the same
        place on the body.

        Parameters
        ----------
        mass : float
            Added mass in kg (>= 0).
        x, z : float, optional
            Position of the added mass from the current CG (body axes, m, x forward,
            z up); default the seat base (``x_seat``, ``z_seat``).

        Returns
        -------
        HalfCarParameters
        """
        m = _check_value("mass", mass, "nonneg")
        x = self.x_seat if x is None else _check_value("x", x, "real")
        z = self.z_seat if z is None else _check_value("z", z, "real")
        if m == 0.0:
            return self
        M = self.m_s + m
        dx, dz = m * x / M, m * z / M          # CG shift, body axes
        J = self.J_y + self.m_s * (dx * dx + dz * dz) + m * ((x - dx) ** 2 + (z - dz) ** 2)
        a, b = self.a - dx, self.b + dx
        if a <= 0.0 or b <= 0.0:
            raise ParameterError(f"adding mass {mass!r} at x={x!r} moves the CG outside the "
                                 "wheelbase")
        return self.replace(m_s=M, J_y=J, a=a, b=b, h_cg=max(self.h_cg + dz, 0.0),
                            x_seat=self.x_seat - dx, z_seat=self.z_seat - dz)


def _docstring():
    lines = [
        "Parameters of the pitch-plane half-car (axle values, SI units).",
        "",
        f"Defaults: {DEFAULT_SOURCE} (per-wheel values doubled to axle values) and project",
        "assumptions where the source gives none (see each field's source). Frozen; make",
        "variants with :meth:`replace`. Every field is an entry of the model's parameter",
        "vector ``p``.",
        "",
        "Parameters",
        "----------",
    ]
    for f in dataclasses.fields(HalfCarParameters):
        md = f.metadata
        lines.append(f"{f.name} : float")
        lines.append(f"    {md['doc']} Symbol {md['symbol']}, unit {md['unit']}, source "
                     f"{md['source']}; default {f.default!r}.")
    lines += ["", "Raises", "------", "ParameterError",
              "    A value that is not a finite real number, a non-positive mass, inertia,",
              "    axle distance or tyre stiffness, a negative rate, or an unknown name."]
    return "\n".join(lines)


HalfCarParameters.__doc__ = _docstring()
