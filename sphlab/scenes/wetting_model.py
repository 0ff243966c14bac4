"""The wetting model's numerical constants in one place (used by droplet, sessile, capillary).

The paper does not print C, D, h1, h2 (Li et al. 2018); the values below are
sphlab's calibrated choice (see ``docs/model.md`` for how they were found and
what they give). Every scene reads them from here so that the droplet's γ and
the sessile drop's θ calibrate the same model the capillary tube runs.
"""
from __future__ import annotations

from .base import Param

#: pair potential shape (un-normalised cubic spline, w(0) = 1): h1 = K1·h, h2 = K2·h
C_OVER_D = 2.8
D = 0.009
K1 = 0.3
K2 = 0.5
#: artificial sound speed (m/s) the calibration holds for (Table 1: 3; see docs/model.md)
C0 = 12.5
#: initial disorder: uniform displacement up to ±JITTER·L0 (a perfect lattice freezes into a crystal)
JITTER = 0.3
#: the quartic profile (``wetting_model=quartic``): range H = QUARTIC_RANGE·h, zero force at QUARTIC_ZERO·H,
#: strength D for γ(5.42e-4 J) = 0.29 N/m at c0 = 12.5 m/s (F(0) = α D/H = 0.0015 N/m at L0 = 25 µm)
QUARTIC_RANGE = 3.0
QUARTIC_ZERO = 0.275
QUARTIC_D = 6.227e-4
#: Monaghan–Kajtar wall repulsion: K = KMK·c0², range h_mk = HMK·L0
KMK = 0.01
HMK = 0.5
#: solid particle spacing in units of L0
WALL_SPACING = 0.76
#: solids take part in the liquid's summation density (Eq. 8) / in the pressure gradient (Eq. 9, solids at p = 0)
WALL_DENSITY = False
WALL_PRESSURE = False


#: the ``thermal`` set, which ``thermal_core`` extends
THERMAL = {"c0": 20.0, "pair_D": 0.0026, "wall_spacing": 0.51, "wall_model": "smooth", "thermal_speed": 0.5,
           "bulk_depth": 8.0}

#: named parameter sets of the wetting model (docs/model.md §6c): a scene applies the chosen set's values
#: to the parameters it has, unless the user sets them
MODELS = {
    # the model of the shipped calibration tables, the CI-sized drops and the capillary tube (the constants above)
    "standard": {},
    # a more fluid liquid (c0 = 20 m/s, weaker pair force) on a denser smooth wall (0.52 L0, the densest without a
    # wetting film): the paper-size sessile drop's lines advance (73.3°) and recede (53.1°) where the standard model
    # pins them (docs/model.md §6c); experimental: a thin layer (≲ 11 L0) spreads; γ(5.42e-4 J) = 0.253 N/m with the
    # Young–Laplace bulk 8 h deep (docs/model.md §6e)
    "fluid": {"c0": 20.0, "pair_D": 0.0025, "wall_spacing": 0.52, "wall_model": "smooth", "bulk_depth": 8.0},
    # the fluid liquid at a temperature (DPD thermostat, 0.5 m/s; not the paper's model), D = 0.0026 for
    # γ(5.42e-4 J) = 0.28 N/m (mechanical pressure, bulk 8 h deep; docs/model.md §6f), smooth wall at 0.51 L0: the
    # paper-size drop is not pinned and lands at 66° from a semicircle and an 8:1 layer (§6e, §6f); with
    # c0_rule=cohesion it meets every criterion of the wetting calibration (§4g); ≈ 2.5× the run time, thermal noise
    "thermal": THERMAL,
    # the thermal liquid with a repulsive core between liquid particles (0.1 N/m inside 1.3 L0: 0.5-1.6 % of a drop
    # within 0.35 L0 of another at one moment, none of the default drop held so over 0.1 ms; 5-6 % without the core)
    # and the liquid's D re-set for γ(5.42e-4 J) = 0.28 N/m; the walls keep the thermal
    # model's D, so Table 1's α2 gives 65-67° on the paper-size drop from both starts (docs/model.md §6f); not the
    # paper's model
    "thermal_core": {**THERMAL, "pair_D": 0.002, "pair_D_wall": THERMAL["pair_D"], "pair_core": 0.1},
    # Whebell et al.'s quartic pair-force profile over the kernel's support (H = 3h, zero at 0.275 H) with a short
    # repulsive core (0.05 N/m inside 0.7 L0) at the standard c0: the rheometer's box flows at 5 Pa with the
    # artificial viscosity's η and γ(5.42e-4 J) = 0.289 N/m is linear in α1, but a drop's surface layer comes off
    # the liquid below it (docs/model.md §6g); not the paper's profile, and no wall calibrated for it
    "quartic": {"pair_profile": "quartic", "pair_D": QUARTIC_D, "pair_core": 0.05, "pair_core_range": 0.7},
}

MODEL_PARAM = Param("wetting_model", "standard", "", "named wetting-model parameter set: standard (the calibrated "
                    "tables, the capillary tube), fluid (experimental, paper-size sessile drops; thin layers "
                    "spread; docs/model.md §6c), thermal (fluid at a temperature, DPD thermostat: the paper-size "
                    "drop is not pinned, its own shipped tables; docs/model.md §6e, §4g), thermal_core (thermal "
                    "with a repulsive core between liquid particles, the walls at thermal's D: Table 1's alpha2 "
                    "gives 65 deg; docs/model.md §6f) or quartic (a quartic pair-force profile over the kernel's "
                    "support: its bulk flows, its surface layer comes off; docs/model.md §6g); explicit values win",
                    kind="str", choices=tuple(MODELS))


#: the wetting model as a scene's named parameter set (``Scene.named_sets``)
MODEL_SET = ("wetting_model", MODELS, "standard")


def defaults(L0: float, h: float, c0: float) -> dict:
    """Constructor arguments of the pairwise and wall forces at spacing L0 (m), h (m), c0 (m/s)."""
    return {"pairwise": {"C": C_OVER_D * D, "D": D, "h1": K1 * h, "h2": K2 * h},
            "wall": {"K": KMK * c0 ** 2, "h_mk": HMK * L0, "beta": 1.0 / WALL_SPACING}}


#: the pair-potential parameters every wetting scene exposes (one table, read by droplet, sessile, capillary); the
#: spline profile's own ones first (the 3D sessile scene has only those)
SPLINE_PARAMS = (
    Param("pair_D", D, "", "attractive coefficient D of Eq. 13 (quartic profile: its strength, F(0) = alpha D/H)",
          lo=0.0),
    Param("pair_C_over_D", C_OVER_D, "", "C/D of Eq. 13 (spline profile)", lo=0.0),
    Param("pair_k1", K1, "", "h1 / h (<= 0.5; spline profile)", lo=0.0, lo_open=True, hi=0.5),
    Param("pair_k2", K2, "", "h2 / h (<= 0.5; spline profile)", lo=0.0, lo_open=True, hi=0.5),
)
PAIR_PARAMS = (
    Param("pair_profile", "spline", "", "pair-force profile: spline (Eq. 13's two cubic splines, the paper's) or "
          "quartic (Whebell et al. 2025, QuarticPairForce; docs/model.md §6g)", kind="str",
          choices=("spline", "quartic")),
    *SPLINE_PARAMS,
    Param("pair_range", QUARTIC_RANGE, "h", "range H of the quartic profile", lo=0.0, lo_open=True, hi=3.0),
    Param("pair_zero", QUARTIC_ZERO, "", "zero-force distance of the quartic profile / its range", lo=0.0,
          lo_open=True, hi=1.0, hi_open=True),
)

#: the parameters of each profile that the other one does not read
PROFILE_PARAMS = {"spline": ("pair_C_over_D", "pair_k1", "pair_k2"), "quartic": ("pair_range", "pair_zero")}


def pair_arguments(p, h: float) -> dict:
    """PairwiseForce's C, D, h1, h2 (m) from a scene's resolved ``pair_*`` parameters and h (m)."""
    return {"C": p.pair_C_over_D * p.pair_D, "D": p.pair_D, "h1": p.pair_k1 * h, "h2": p.pair_k2 * h}


def pair_force(p, h: float, alpha1: float, alpha2: float = 0.0):
    """The liquid's pair force (Eqs. 13–14) of a scene's resolved ``pair_*`` parameters: a
    :class:`~sphlab.forces.pairwise.PairwiseForce` (spline profile) or a
    :class:`~sphlab.forces.pairwise.QuarticPairForce`, with strengths α1, α2 (J) and smoothing length h (m)."""
    from ..forces.pairwise import PairwiseForce, QuarticPairForce
    if p.pair_profile == "quartic":
        H = p.pair_range * h
        return QuarticPairForce(alpha1, alpha2, p.pair_D, H, p.pair_zero * H)
    return PairwiseForce(alpha1, alpha2, **pair_arguments(p, h), h=h)


#: a repulsive core between liquid particles (not in the paper; docs/model.md §6f), one table for the 2D scenes
CORE_PARAMS = (
    Param("pair_core", 0.0, "N/m", "RepulsiveCore strength s: F = s (1 - r/r_c)^2 between liquid particles "
          "(0 = none; not the paper's model, docs/model.md §6f)", lo=0.0),
    Param("pair_core_range", 1.3, "L0", "RepulsiveCore range r_c", lo=0.1, hi=3.0),
)


def core_forces(p) -> list:
    """``[RepulsiveCore]`` from a scene's resolved core parameters, or ``[]`` when it is off."""
    if p.pair_core <= 0:
        return []
    from ..forces.pairwise import RepulsiveCore
    return [RepulsiveCore(p.pair_core, p.pair_core_range * p.L0)]


#: the liquid–solid pairs' own D (not the paper's form: Eq. 13 has one C, D for both pairs; docs/model.md §6f), one
#: table for the walled 2D scenes
WALL_PAIR_PARAMS = (
    Param("pair_D_wall", 0.0, "", "D of Eq. 13 for the liquid-solid pairs (0 = pair_D): their potential is the "
          "liquid's times pair_D_wall/pair_D, i.e. alpha2 acts as alpha2 pair_D_wall/pair_D (not the paper's form; "
          "docs/model.md §6f)", lo=0.0),
)


def check_wall_pair(p) -> None:
    """Raise :class:`~sphlab.errors.ParameterError` when ``pair_D_wall`` is set without a liquid D to scale."""
    if p.pair_D_wall > 0 and p.pair_D <= 0:
        from ..errors import ParameterError
        raise ParameterError(f"pair_D_wall = {p.pair_D_wall:g} needs pair_D > 0 (the walls' potential is the "
                             f"liquid's times pair_D_wall/pair_D); got pair_D = {p.pair_D:g}: set pair_D_wall=0")


def wall_alpha(p, alpha2: float) -> float:
    """The strength (J) the liquid–solid pairs run with: ``alpha2``, or ``alpha2·pair_D_wall/pair_D``.

    Eq. 13 at a fixed C/D is D times one shape (and the quartic profile is its
    strength times one shape), so a wall D of its own is the factor
    pair_D_wall/pair_D on α2: the walls keep their adhesion when the liquid's
    D is re-set (e.g. against a repulsive core between liquid particles).
    """
    check_wall_pair(p)
    return alpha2 if p.pair_D_wall <= 0 else alpha2 * p.pair_D_wall / p.pair_D


#: the DPD thermostat's parameters (experimental, not the paper's model: docs/model.md §6d), one table for the
#: droplet, sessile and kolmogorov scenes
THERMOSTAT_PARAMS = (
    Param("thermal_speed", 0.0, "m/s", "DPD thermostat on the liquid: rms thermal speed per component (0 = off; "
          "not the paper's model, docs/model.md §6d)", lo=0.0),
    Param("thermostat_rate", 1.0e5, "1/s", "DPD thermostat: pair friction rate", lo=0.0, lo_open=True),
    Param("thermostat_range", 2.0, "L0", "DPD thermostat: pair range r_c", lo=0.5, hi=6.0),
)


def thermostat_forces(p) -> list:
    """``[DPDThermostat]`` from a scene's resolved thermostat parameters, or ``[]`` when it is off."""
    if p.thermal_speed <= 0:
        return []
    from ..forces.thermostat import DPDThermostat
    return [DPDThermostat(p.thermal_speed, p.thermostat_rate, p.thermostat_range * p.L0, seed=p.seed)]


def idle_params(p) -> list[str]:
    """The names of the optional components' settings that act on nothing at ``p`` (the other pair profile's
    parameters, the thermostat's rate and range while it is off, the core's strength and range while it is off,
    ``pair_D_wall`` while the walls take the liquid's D): a cache key leaves them out."""
    out = [name for prof, names in PROFILE_PARAMS.items() if prof != p.pair_profile for name in names]
    if p.thermal_speed <= 0:
        out += [prm.name for prm in THERMOSTAT_PARAMS if prm.name != "thermal_speed"]
    if p.pair_core <= 0:
        out += [prm.name for prm in CORE_PARAMS]
    if p.get("pair_D_wall", 0.0) <= 0:
        out.append("pair_D_wall")
    return out


#: α1 (J) at which a scene's sound speed, thermal speed, rates and times hold under the ``cohesion`` sound-speed
#: rule (Table 1's α1: the shipped model's c0 = 12.5 m/s belongs to it)
ALPHA1_REF = 5.42e-4

#: under the ``cohesion`` rule a parameter scales as (√(α1/α1_ref))^power, the power read from its unit: speeds and
#: rates with the speed scale, times against it; every other unit (lengths, energies, ratios) is unchanged
COHESION_POWERS = {"m/s": 1, "1/s": 1, "s": -1}
#: the sound-speed rules a droplet (and a shipped γ table) can be under
C0_RULES = ("fixed", "cohesion")

SOUND_SPEED_PARAMS = (
    Param("c0_rule", "fixed", "", "sound speed across alpha1: fixed (c0 as given for every alpha1, the "
          "docs/model.md §4 protocol) or cohesion (c0 follows the liquid's cohesion, the paper's c > 10 V_max "
          "with the capillary speed V_max ~ sqrt(alpha1): c0, thermal_speed and the damping and thermostat rates "
          "scale by "
          "sqrt(alpha1/alpha1_ref), every time by sqrt(alpha1_ref/alpha1); docs/model.md §4g)", kind="str",
          choices=C0_RULES),
    Param("alpha1_ref", ALPHA1_REF, "J", "the alpha1 at which c0, the rates and the times are stated under "
          "c0_rule=cohesion", lo=0.0, lo_open=True),
)


def cohesion_factor(p) -> float:
    """The speed factor √(α1/α1_ref) of the ``cohesion`` sound-speed rule (1 under ``fixed``).

    Under it the dimensionless pair strength Λ = α1·D/(m0·c0²) (docs/model.md §3) is the same for every
    α1, and so is every other ratio of the run: a drop at α1 is the α1_ref drop with its energies × α1/α1_ref,
    its speeds × √(α1/α1_ref) and its times × √(α1_ref/α1), and γ ∝ α1 exactly (dimensional analysis; the
    numerics check it to their noise). Raises ParameterError for α1 = 0, which has no cohesion to follow.
    """
    import math

    from ..errors import ParameterError
    if p.c0_rule == "fixed":
        return 1.0
    if p.alpha1 <= 0:
        raise ParameterError("c0_rule = 'cohesion' needs alpha1 > 0 J (the sound speed follows sqrt(alpha1)); "
                             f"got alpha1 = {p.alpha1:g} J: use c0_rule=fixed")
    return math.sqrt(p.alpha1 / p.alpha1_ref)


def cohesion_scaled(p, table: dict):
    """The resolved parameters ``p`` with the ``cohesion`` rule applied (``p`` itself under ``fixed``).

    ``table`` is the scene's parameter table (``Scene.param_table()``): each parameter is rescaled by
    the power of :func:`cohesion_factor` its unit has in :data:`COHESION_POWERS` (c0, thermal_speed,
    thermostat_rate, damping up; damp_start, damp_end, measure_start, t_end, dt down for the droplet)
    and must still lie in its range, or :class:`~sphlab.errors.ParameterError` names the rule.
    """
    from ..errors import ParameterError
    s = cohesion_factor(p)
    if s == 1.0:
        return p
    q = type(p)(p)
    for k, prm in table.items():
        power = COHESION_POWERS.get(prm.unit)
        if power is None or k not in q:
            continue
        q[k] = q[k] * s ** power
        try:
            prm.validate(q[k])
        except ParameterError as exc:
            raise ParameterError(f"under c0_rule = 'cohesion' (alpha1 = {p.alpha1:g} J, alpha1_ref = "
                                 f"{p.alpha1_ref:g} J) {k} becomes {q[k]:g}: {exc}; bring alpha1 closer to "
                                 "alpha1_ref or set c0_rule=fixed") from None
    return q
