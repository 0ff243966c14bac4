"""The calibration protocols and the tables they produced, shipped in ``sphlab/data``: α1 for γ, α2 for θs.

``alpha1_for_gamma`` and ``alpha2_for_theta`` invert the shipped tables (measured with this code at the listed
resolution; ``docs/model.md``) by monotone piecewise-linear interpolation, so that a user can ask for γ (N/m)
and θ (degrees); outside the calibrated range they raise :class:`~sphlab.errors.ParameterError`.
"""
from __future__ import annotations

import json
import math
from importlib import resources

import numpy as np

from ..errors import ParameterError
from ..validation import check_choice, check_positive, check_real

#: droplet settings of the calibration runs (a circle start of radius ≈ 29 L0 at the default L0 =
#: 25 µm, damped relaxation, short averaging window); user parameters override them
DROPLET_PRESET = {"start": "circle", "side": 1.325e-3, "damp_start": 5e-5, "damp_end": 5e-4,
                  "measure_start": 5.5e-4, "t_end": 7.5e-4}
#: the paper's seven α1 values of Fig. 3b (J)
PAPER_ALPHA1 = (2e-5, 1e-4, 2e-4, 3e-4, 4e-4, 5.42e-4, 5.5e-4)
#: the liquidity check: a 30 × 30 square at L0 = 25 µm relaxing undamped for 0.8 ms (circularity, spread)
SQUARE_PRESET = {"side": 30 * 2.5e-5, "start": "square", "damping": 0.0, "measure_start": 7e-4, "t_end": 8e-4,
                 "sample_every": 20}
#: the linearity protocol of γ(α1) (docs/model.md §4): 1.6 mm circle drops (R ≈ 35 L0) damped from t = 0 — at
#: c0 ≤ 5 m/s a jittered circle otherwise throws a particle past c0 — averaged over 0.65–0.9 ms
LINEARITY_PRESET = {"start": "circle", "side": 1.6e-3, "damp_start": 0.0, "damp_end": 6.0377e-4,
                    "measure_start": 6.5377e-4, "t_end": 9e-4}
#: sessile settings of the calibration runs (a 0.6 mm² semicircle at L0 = 25 µm)
SESSILE_PRESET = {"area": 0.6e-6, "start": "semicircle", "measure_start": 2.5e-3, "t_end": 3.0e-3,
                  "sample_every": 50}

#: shipped table files (in sphlab/data)
SURFACE_TENSION_TABLE = "calibration_surface_tension.json"
CONTACT_ANGLE_TABLE = "calibration_contact_angle.json"


def load_table(name: str) -> dict:
    """A shipped calibration file (``calibration_surface_tension.json`` / ``calibration_contact_angle.json``)."""
    try:
        text = resources.files("sphlab").joinpath("data", name).read_text()
    except FileNotFoundError:
        raise ParameterError(f"calibration table {name!r} is not shipped with this installation") from None
    return json.loads(text)


#: per quantity: shipped file, scene, calibration preset, swept parameter, measured columns (rounding digits)
_SHIPPED = {"surface_tension": (SURFACE_TENSION_TABLE, "droplet", DROPLET_PRESET, "alpha1",
                                {"gamma": 5, "gamma_std": 5, "radius": 10}),
            "contact_angle": (CONTACT_ANGLE_TABLE, "sessile", SESSILE_PRESET, "alpha2",
                              {"theta": 3, "theta_std": 3, "base_width": 10})}


def shipped_entry(result: dict, command: str) -> dict:
    """The shipped-table entry (one resolution) of a calibration ``result`` and the ``command`` that made it.

    Measured columns are rounded (γ to 1e-5 N/m, θ to 1e-3 deg); the entry
    records the scene parameters the runs used, so that
    ``tests/test_calibrate.py`` can check that ``command`` still reproduces
    them under the current scene defaults.
    """
    try:
        _, _, _, x, cols = _SHIPPED[result["quantity"]]
    except KeyError:
        raise ParameterError(f"result quantity {result.get('quantity')!r} is not a shipped calibration; valid: "
                             f"{{{', '.join(_SHIPPED)}}}") from None
    out = {"L0": result["L0"], "h": result["h"], x: [float(a) for a in result[x]]}
    for c, nd in cols.items():
        out[c] = [round(float(v), nd) for v in result[c]]
    if "fit" in result:
        out["fit"] = {k: round(float(v), 6) for k, v in result["fit"].items()}
    out.update({"scene": _SHIPPED[result["quantity"]][1], "params": dict(result["params"]), "command": command,
                "wall_seconds": round(float(result["wall_seconds"]), 1)})
    return out


def ship_table(result: dict, command: str, path: str | None = None) -> str:
    """Write ``result`` into its shipped calibration file, replacing the entry of the same (L0, h, wetting model,
    c0 rule): a table of another model or sound-speed rule at that resolution is kept beside it.

    ``path`` defaults to the installed package's ``sphlab/data`` file (an
    editable install writes into the source tree). Returns the path written.
    """
    entry = shipped_entry(result, command)
    name = _SHIPPED[result["quantity"]][0]
    if path is None:
        path = str(resources.files("sphlab").joinpath("data", name))
    with open(path) as fh:
        data = json.load(fh)
    keep = [t for t in data["tables"] if not (math.isclose(t["L0"], entry["L0"], rel_tol=1e-6)
                                               and math.isclose(t["h"], entry["h"], rel_tol=1e-6)
                                               and _key_of(t) == _key_of(entry))]
    data["tables"] = sorted([*keep, entry], key=lambda t: (t["L0"], t["h"], _key_of(t) != ("standard", "fixed"),
                                                           _key_of(t)))
    try:
        with open(path, "w") as fh:
            json.dump(data, fh, indent=1)
            fh.write("\n")
    except OSError as exc:
        raise ParameterError(f"cannot write the shipped table {path}: {exc}") from None
    return path


def _model_of(table: dict) -> str:
    """The wetting model a shipped entry was measured with (its recorded ``wetting_model``; ``standard`` if none)."""
    return table.get("params", {}).get("wetting_model", "standard")


def _rule_of(table: dict) -> str:
    """The droplet's sound-speed rule of a shipped entry (``fixed`` if none is recorded: the sessile tables)."""
    return table.get("params", {}).get("c0_rule", "fixed")


def _key_of(table: dict) -> tuple:
    """What tells two shipped entries apart besides (L0, h): wetting model and sound-speed rule."""
    return _model_of(table), _rule_of(table)


def _table_for(name: str, L0: float, h: float, model: str = "standard", c0_rule: str = "fixed") -> dict:
    from ..scenes.wetting_model import C0_RULES, MODELS
    L0 = check_positive("L0", L0, "m")
    h = check_positive("h", h, "m")
    check_choice("model", model, MODELS)
    check_choice("c0_rule", c0_rule, C0_RULES)
    data = load_table(name)
    for t in data["tables"]:
        if (math.isclose(t["L0"], L0, rel_tol=1e-6) and math.isclose(t["h"], h, rel_tol=1e-6)
                and _key_of(t) == (model, c0_rule)):
            return t
    have = ", ".join(f"(L0={t['L0']:g} m, h={t['h']:g} m, {_model_of(t)}, c0_rule={_rule_of(t)})"
                     for t in data["tables"])
    raise ParameterError(f"no calibration for L0 = {L0:g} m, h = {h:g} m, wetting model {model!r}, c0_rule "
                         f"{c0_rule!r} in {name}; calibrated: {have}. Run `sphlab calibrate` at this resolution.")


def _invert(xs, ys, target: float, what: str, unit: str, xname: str) -> float:
    xs = np.asarray(xs, dtype=float)
    ys = np.asarray(ys, dtype=float)
    order = np.argsort(xs)
    xs, ys = xs[order], ys[order]
    d = np.diff(ys)
    if not (np.all(d > 0) or np.all(d < 0)):
        raise ParameterError(f"the shipped {what} table is not monotonic; cannot invert it")
    lo, hi = float(ys.min()), float(ys.max())
    if not lo <= target <= hi:
        raise ParameterError(f"{what} = {target:g} {unit} is outside the calibrated range [{lo:g}, {hi:g}] {unit} "
                             f"({xname} in [{xs.min():g}, {xs.max():g}] J); calibrate a wider range first")
    if d[0] < 0:
        xs, ys = xs[::-1], ys[::-1]
    return float(np.interp(target, ys, xs))


def alpha1_for_gamma(gamma: float, L0: float = 2.5e-5, h: float = 7.5e-5, model: str = "standard",
                     c0_rule: str = "fixed") -> float:
    """The α1 (J) that gives surface tension ``gamma`` (N/m) at resolution (L0, h), from the shipped table.

    ``model`` names the wetting model and ``c0_rule`` the droplet's sound-speed rule the table was
    measured under (``docs/model.md`` §4, §4g): ``fixed`` (one c0 for every α1; the standard table,
    which the sessile and capillary scenes' fixed c0 match) or ``cohesion`` (c0 ∝ √α1; the thermal
    table, linear through the origin). A pair with no shipped table raises, listing those there are.
    """
    g = check_real("gamma", gamma, "N/m")
    t = _table_for(SURFACE_TENSION_TABLE, L0, h, model, c0_rule)
    return _invert(t["alpha1"], t["gamma"], g, "gamma", "N/m", "alpha1")


def alpha2_for_theta(theta: float, L0: float = 2.5e-5, h: float = 7.5e-5, model: str = "standard") -> float:
    """The α2 (J) that gives the static contact angle ``theta`` (degrees) at (L0, h) under the wetting model
    ``model``, from the shipped table (0.6 mm² semicircle drops, α1 = 5.42e-4 J)."""
    th = check_real("theta", theta, "deg")
    t = _table_for(CONTACT_ANGLE_TABLE, L0, h, model)
    return _invert(t["alpha2"], t["theta"], th, "theta", "deg", "alpha2")
