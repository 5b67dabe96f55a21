"""Passenger variants: anthropometric scaling and stiffness/damping uncertainty.

Two tools for population and Monte Carlo studies:

* :func:`scale_passenger` -- the paper's subject scaled to a target modelled body mass
  and stature by the scaling law below, returned as a new
  :class:`~passenger_ocp.parameters.PassengerParameters`;
* :func:`sample_uncertainty` / :func:`uncertainty_factors` -- lognormal multiplicative
  factors on groups of stiffness and damping values (:data:`UNCERTAINTY_GROUPS`),
  reproducible from a seed (``numpy.random.Generator``).

Scaling law
-----------
With the stature ratio ``s = H / H_REF`` and the mass ratio
``r = M / M_REF`` (``M`` = mass of the eight modelled segments pelvis..head,
:attr:`PassengerParameters.body_mass`; ``M_REF`` = 39.1426 kg, the sum of Table 1):

========================================  =====================  ==========================
quantity                                  factor                 reason
========================================  =====================  ==========================
segment masses ``m_*``                    ``r``                  target mass, same
                                                                 distribution over segments
moments of inertia ``I_*``                ``r s^2``              mass x length^2
geometry: positions, offsets, ``h``,      ``s``                  geometric similarity of
``lambda``, ``D_x``, ``D_z``, ``d``                              the skeleton
angles (``theta0``, ``alpha``, ``beta``)  1                      same posture
translational stiffness ``k_axial``,      ``r``                  constant natural
``k_shear`` (discs and seat-pelvis                               frequencies (below)
tissue)
rotary stiffness ``k_rotary``             ``r s^2``              constant rotational natural
                                                                 frequency (``k_r / I``)
muscles: ``L0`` x ``s``, ``A`` x ``r s``  ``k_m = E A / L0``     Eq. 39 kept, ``E`` kept;
                                          x ``r``                ``k_m`` x ``r`` as above
damping: Eq. 38 / 39 derived values       ``r`` (automatic)      constant damping ratios
``b_rotary``                              ``r s^2``              constant damping ratio
explicit ``b_axial/b_shear/b_*muscle``    ``r``                  constant damping ratio
seat and backrest (``m_seat``,            1                      properties of the seat,
``k_seat``, ``b_seat``, pads)                                    not of the passenger
========================================  =====================  ==========================

Choice of the stiffness law. Measured seated apparent masses of people of different
size collapse to nearly one curve when normalised by body mass, with the principal
resonance near 4-6 Hz in all subjects (e.g. Fairley & Griffin 1989, J. Biomech. 22;
Mansfield 2005, "Human Response to Vibration", ch. 4): body stiffness scales roughly
with body mass, so natural frequencies change little. ``k ∝ m`` (and ``k_r ∝ I``)
keeps every natural frequency and damping ratio of the passenger equal to the
reference's, which is that observation. Pure geometric similarity with constant
material moduli would instead give ``k ∝ s`` and frequencies ``∝ sqrt(s / r)``.

Choice of ``H_REF`` = 1.75 m. The paper does not give the subject's stature. Its
Table 12 puts the head CG 0.768 m above the seat reference point H; with the head's
CG about 0.1-0.13 m below the vertex the sitting height is about 0.88-0.90 m, and the
sitting-height / stature ratio of adults is about 0.52 (0.51-0.53), giving 1.70-1.75
m, i.e. a 50th-percentile adult male; 1.75 m is used. Results depend on ``s`` only,
so another choice of ``H_REF`` only relabels the statures.

Whole-body mass. The model covers pelvis to head (39.14 kg in Table 1; the 52.74 kg
of the paper's 517.4 N floor load include the 13.6 kg seat mass), not the legs. The
presets of :data:`POPULATION` take the reference to be a 50th-percentile male of :data:`WHOLE_BODY_MASS_REF` = 78 kg whole-body mass (an assumption: the paper
does not state it) and scale the modelled mass by the whole-body mass ratio.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping

import numpy as np

from .errors import ParameterError
from .names import JOINTS, MUSCLES
from .parameters import PassengerParameters

__all__ = [
    "H_REF",
    "BODY_MASS_REF",
    "WHOLE_BODY_MASS_REF",
    "STATURE_RANGE",
    "BODY_MASS_RANGE",
    "POPULATION",
    "UNCERTAINTY_GROUPS",
    "scale_passenger",
    "population_variant",
    "uncertainty_factors",
    "apply_uncertainty",
    "sample_uncertainty",
]

#: Reference stature of the paper's subject (m); see the module docstring.
H_REF = 1.75

#: Modelled (pelvis..head) mass of the paper's subject, kg (Table 1 sum).
BODY_MASS_REF = PassengerParameters().body_mass

#: Assumed whole-body mass of the reference subject (kg), used only by :data:`POPULATION`.
WHOLE_BODY_MASS_REF = 78.0

#: Accepted statures (m): adults; the scaling law is not meant for children.
STATURE_RANGE = (1.40, 2.10)

#: Accepted modelled body masses (kg): roughly 0.4x to 2x the reference.
BODY_MASS_RANGE = (15.0, 80.0)

#: Preset variants ``name -> (stature m, whole-body mass kg)`` (approximate adult
#: percentiles; whole-body masses are scaled to modelled masses by
#: ``BODY_MASS_REF / WHOLE_BODY_MASS_REF``).
POPULATION = {
    "female_5th": (1.52, 50.0),
    "female_50th": (1.62, 62.0),
    "reference": (H_REF, WHOLE_BODY_MASS_REF),
    "male_95th": (1.87, 100.0),
}

#: Uncertainty groups: ``name -> description``. Each group's factor multiplies the
#: listed values (see :func:`apply_uncertainty`).
UNCERTAINTY_GROUPS = {
    "translational_stiffness": "k_axial_*, k_shear_* of every joint (discs, seat-pelvis tissue)",
    "rotary_stiffness": "k_rotary_* of every joint",
    "translational_damping": "zeta_disc (Eq. 38) and explicit b_axial_*/b_shear_*",
    "rotary_damping": "b_rotary_* of every joint",
    "muscle_stiffness": "E_multifidus, E_longissimus (Eq. 39) and explicit k_<muscle>",
    "muscle_damping": "zeta_muscle (Eq. 39) and explicit b_<muscle>",
}


def _positive(name, value, unit):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(f"{name} must be a number in {unit}, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ParameterError(f"{name} must be a positive finite number in {unit}, got {value!r}")
    return v


def _in_range(name, value, bounds, unit):
    lo, hi = bounds
    if not lo <= value <= hi:
        raise ParameterError(f"{name}={value!r} {unit} is outside the range [{lo}, {hi}] {unit} "
                             "of the scaling law")
    return value


def scale_passenger(params: PassengerParameters | None = None, *,
                    body_mass: float | None = None,
                    stature: float | None = None) -> PassengerParameters:
    """The passenger scaled to a target modelled body mass and stature.

    Parameters
    ----------
    params : PassengerParameters, optional
        The reference subject (default: the paper's values), taken to have its own
        body mass and the stature :data:`H_REF`; pass unscaled parameters (a scaled
        set would be taken as a 1.75 m subject again).
    body_mass : float, optional, keyword-only
        Target mass of the eight modelled segments (pelvis..head), kg, in
        :data:`BODY_MASS_RANGE`. Default: unchanged.
    stature : float, optional, keyword-only
        Target stature, m, in :data:`STATURE_RANGE`. Default :data:`H_REF` (unchanged).

    Returns
    -------
    PassengerParameters
        Scaled as in the module docstring; ``result.body_mass == body_mass``.

    Raises
    ------
    ParameterError
        If a target is not a positive finite number or is outside its range (the
        message names the value).
    """
    if params is None:
        params = PassengerParameters()
    if not isinstance(params, PassengerParameters):
        raise ParameterError(f"params must be a PassengerParameters, got "
                             f"{type(params).__name__}")
    m_ref = params.body_mass
    if body_mass is None:
        mass = m_ref
    else:
        mass = _in_range("body_mass", _positive("body_mass", body_mass, "kg"),
                         BODY_MASS_RANGE, "kg")
    if stature is None:
        height = H_REF
    else:
        height = _in_range("stature", _positive("stature", stature, "m"), STATURE_RANGE, "m")
    r = mass / m_ref
    s = height / H_REF
    if r == 1.0 and s == 1.0:
        return params
    ch = {}
    for name in params.field_names():
        v = getattr(params, name)
        if name.startswith("m_") and name != "m_seat":
            ch[name] = v * r
        elif name.startswith("I_"):
            ch[name] = v * r * s * s
    for j in JOINTS:
        for d in ("axial", "shear"):
            ch[f"k_{d}_{j}"] = getattr(params, f"k_{d}_{j}") * r
            b = getattr(params, f"b_{d}_{j}")
            if b is not None:
                ch[f"b_{d}_{j}"] = b * r
        ch[f"k_rotary_{j}"] = getattr(params, f"k_rotary_{j}") * r * s * s
        ch[f"b_rotary_{j}"] = getattr(params, f"b_rotary_{j}") * r * s * s
    for m in MUSCLES:
        ch[f"L0_{m}"] = getattr(params, f"L0_{m}") * s
        ch[f"A_{m}"] = getattr(params, f"A_{m}") * r * s
        for pre in ("k", "b"):
            v = getattr(params, f"{pre}_{m}")
            if v is not None:
                ch[f"{pre}_{m}"] = v * r
    g = params.geometry
    gch = {}
    for f in dataclasses.fields(g):
        if f.metadata.get("unit") == "m":
            gch[f.name] = getattr(g, f.name) * s
    return params.replace(geometry=g.replace(**gch), **ch)


def population_variant(name: str, *,
                       params: PassengerParameters | None = None) -> PassengerParameters:
    """A preset of :data:`POPULATION` as :class:`PassengerParameters`.

    Parameters
    ----------
    name : str
        Preset name (``'female_5th'``, ``'female_50th'``, ``'reference'``,
        ``'male_95th'``).
    params : PassengerParameters, optional
        Reference parameters (default the paper's).

    Returns
    -------
    PassengerParameters

    Raises
    ------
    ParameterError
        Unknown preset name (lists the valid ones).
    """
    if name not in POPULATION:
        raise ParameterError(f"unknown population variant {name!r}; valid variants are: "
                             f"{', '.join(POPULATION)}")
    stature, whole = POPULATION[name]
    ref = PassengerParameters() if params is None else params
    return scale_passenger(ref, body_mass=ref.body_mass * whole / WHOLE_BODY_MASS_REF,
                           stature=stature)


def _check_cov(cov):
    if isinstance(cov, numbers.Real) and not isinstance(cov, bool):
        cov = {g: float(cov) for g in UNCERTAINTY_GROUPS}
    if not isinstance(cov, dict):
        raise ParameterError(f"cov must be a number or a mapping group -> coefficient of "
                             f"variation, got {cov!r}")
    out = {}
    for g, c in cov.items():
        if g not in UNCERTAINTY_GROUPS:
            raise ParameterError(f"unknown uncertainty group {g!r}; valid groups are: "
                                 f"{', '.join(UNCERTAINTY_GROUPS)}")
        if isinstance(c, bool) or not isinstance(c, numbers.Real) or not (
                math.isfinite(c) and 0.0 <= c <= 2.0):
            raise ParameterError(f"coefficient of variation of {g!r} must be in [0, 2], "
                                 f"got {c!r}")
        out[g] = float(c)
    return out


def uncertainty_factors(cov: float | Mapping[str, float], *, n: int,
                        seed: int | np.random.SeedSequence | np.random.Generator | None
                        ) -> dict[str, np.ndarray]:
    """Lognormal multiplicative factors, one per group and sample.

    A factor ``f = exp(sigma Z)``, ``Z ~ N(0, 1)``, ``sigma^2 = ln(1 + cov^2)``, has
    median 1 and coefficient of variation ``cov`` (``std(f) / mean(f)``); ``f`` and
    ``1/f`` are equally likely.

    Parameters
    ----------
    cov : float or mapping
        Coefficient of variation (-), the same for every group of
        :data:`UNCERTAINTY_GROUPS` or per group (groups left out get factor 1).
    n : int, keyword-only
        Number of samples.
    seed : int, numpy.random.SeedSequence, numpy.random.Generator or None, keyword-only
        Seed of ``numpy.random.default_rng``; groups are drawn in the order of
        :data:`UNCERTAINTY_GROUPS`, so a given seed always gives the same factors
        (None: fresh operating-system entropy, not reproducible).

    Returns
    -------
    dict
        ``group -> numpy.ndarray (n,)`` for every group of :data:`UNCERTAINTY_GROUPS`.

    Raises
    ------
    ParameterError
        Unknown groups, coefficients outside [0, 2], bad ``n``.
    """
    cov = _check_cov(cov)
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
        raise ParameterError(f"n must be a positive integer, got {n!r}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    z = rng.standard_normal((len(UNCERTAINTY_GROUPS), int(n)))
    out = {}
    for i, g in enumerate(UNCERTAINTY_GROUPS):
        sigma = math.sqrt(math.log1p(cov.get(g, 0.0) ** 2))
        out[g] = np.exp(sigma * z[i])
    return out


def apply_uncertainty(params: PassengerParameters,
                      factors: Mapping[str, float]) -> PassengerParameters:
    """Parameters with the group factors applied.

    Parameters
    ----------
    params : PassengerParameters
    factors : mapping
        ``group -> factor`` (positive floats), groups of :data:`UNCERTAINTY_GROUPS`.

    Returns
    -------
    PassengerParameters

    Raises
    ------
    ParameterError
        Unknown group or non-positive factor.
    """
    ch = {}
    for g, f in factors.items():
        if g not in UNCERTAINTY_GROUPS:
            raise ParameterError(f"unknown uncertainty group {g!r}; valid groups are: "
                                 f"{', '.join(UNCERTAINTY_GROUPS)}")
        f = _positive(f"factor of {g!r}", f, "-")
        if g == "translational_stiffness":
            for j in JOINTS:
                for d in ("axial", "shear"):
                    ch[f"k_{d}_{j}"] = getattr(params, f"k_{d}_{j}") * f
        elif g == "rotary_stiffness":
            for j in JOINTS:
                ch[f"k_rotary_{j}"] = getattr(params, f"k_rotary_{j}") * f
        elif g == "translational_damping":
            ch["zeta_disc"] = params.zeta_disc * f
            for j in JOINTS:
                for d in ("axial", "shear"):
                    b = getattr(params, f"b_{d}_{j}")
                    if b is not None:
                        ch[f"b_{d}_{j}"] = b * f
        elif g == "rotary_damping":
            for j in JOINTS:
                ch[f"b_rotary_{j}"] = getattr(params, f"b_rotary_{j}") * f
        elif g == "muscle_stiffness":
            ch["E_multifidus"] = params.E_multifidus * f
            ch["E_longissimus"] = params.E_longissimus * f
            for m in MUSCLES:
                if getattr(params, f"k_{m}") is not None:
                    ch[f"k_{m}"] = getattr(params, f"k_{m}") * f
        else:  # muscle_damping
            ch["zeta_muscle"] = params.zeta_muscle * f
            for m in MUSCLES:
                if getattr(params, f"b_{m}") is not None:
                    ch[f"b_{m}"] = getattr(params, f"b_{m}") * f
    return params.replace(**ch)


def sample_uncertainty(params: PassengerParameters | None = None, *,
                       cov: float | Mapping[str, float], n: int,
                       seed: int | np.random.SeedSequence | np.random.Generator | None
                       ) -> tuple[list[PassengerParameters], dict[str, np.ndarray]]:
    """Monte Carlo samples of the passenger with uncertain stiffness and damping.

    Parameters
    ----------
    params : PassengerParameters, optional
        Nominal parameters (default the paper's; may be a scaled variant).
    cov : float or mapping, keyword-only
        Coefficient of variation per group (see :func:`uncertainty_factors`).
    n : int, keyword-only
        Number of samples.
    seed : int, numpy.random.SeedSequence, numpy.random.Generator or None, keyword-only
        Seed (same seed, same samples; None: not reproducible).

    Returns
    -------
    samples : list of PassengerParameters
    factors : dict
        ``group -> numpy.ndarray (n,)``, the factors used.
    """
    params = PassengerParameters() if params is None else params
    factors = uncertainty_factors(cov, n=n, seed=seed)
    samples = [apply_uncertainty(params, {g: float(f[i]) for g, f in factors.items()})
               for i in range(n)]
    return samples, factors
