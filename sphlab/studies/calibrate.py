"""Calibration of the wetting model: α1 → γ (paper Fig. 3b) and α2 → θs (paper Fig. 4b).

``calibrate_surface_tension`` runs :class:`~sphlab.scenes.droplet.Droplet`
over a list of α1 values and fits ``γ = k·α1 + b``; ``calibrate_contact_angle``
runs :class:`~sphlab.scenes.sessile.Sessile` over α2 values. Both return a
plain dict (JSON-ready) and can save a table and a PNG. The protocols and the shipped tables they made
(with their inverses ``alpha1_for_gamma``, ``alpha2_for_theta``) are in :mod:`sphlab.studies.calibration_tables`.

CLI::

    sphlab calibrate surface-tension --alphas 2e-5 1e-4 5.42e-4 --out DIR [--json] [--set name=value]
    sphlab calibrate contact-angle  --alphas 2e-4 5.69e-4 9e-4  --out DIR [--json] [--set name=value]
"""
from __future__ import annotations

import json
import math
import os
import time

import numpy as np

from ..errors import ParameterError
from ..validation import check_array, check_int, check_nonnegative, check_positive, split_list
from .calibration_tables import (CONTACT_ANGLE_TABLE, DROPLET_PRESET, LINEARITY_PRESET, PAPER_ALPHA1,  # noqa: F401
                                 SESSILE_PRESET, SQUARE_PRESET, SURFACE_TENSION_TABLE, _SHIPPED, _key_of, _model_of,
                                 _rule_of, _table_for, alpha1_for_gamma, alpha2_for_theta, load_table, ship_table,
                                 shipped_entry)

__all__ = ["calibrate_surface_tension", "calibrate_contact_angle", "laplace_consistency", "droplet_protocol",
           "linear_fit", "run_scene", "write_json", "fit_line", "surface_tension_label", "plot_surface_tension",
           "read_results", "register_cli", "DROPLET_PRESET", "LINEARITY_PRESET", "PAPER_ALPHA1", "SESSILE_PRESET",
           "SQUARE_PRESET", "SURFACE_TENSION_TABLE", "CONTACT_ANGLE_TABLE", "alpha1_for_gamma", "alpha2_for_theta",
           "load_table", "ship_table", "shipped_entry"]


# --- fits ----------------------------------------------------------------------------------------

def linear_fit(x, y) -> dict:
    """Least-squares line ``y = k x + b`` with the coefficient of determination R²."""
    x = check_array("x", x, shape=(-1,))
    y = check_array("y", y, shape=(-1,))
    if x.size != y.size or x.size < 2:
        raise ParameterError(f"linear_fit needs >= 2 (x, y) pairs of equal length, got {x.size} and {y.size}")
    k, b = np.polyfit(x, y, 1)
    res = y - (k * x + b)
    ss = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(res @ res) / ss if ss > 0 else 1.0
    return {"k": float(k), "b": float(b), "r2": r2, "rms": float(np.sqrt(np.mean(res ** 2)))}


# --- runs ----------------------------------------------------------------------------------------

def write_json(out_dir: str, name: str, result: dict) -> str:
    """Write a calibration-style ``result`` as ``out_dir/name`` (the directory is made); returns the path."""
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, name)
    with open(path, "w") as fh:
        json.dump(result, fh, indent=1, default=float)
    return path


def run_scene(name: str, params: dict, progress: bool = False) -> dict:
    """Run scene ``name`` with ``params`` and return its measurements plus ``steps``, ``wall_seconds`` (s) and
    ``n_particles``: one point of a calibration table (also used by `sphlab.studies.rheology` and the benchmarks)."""
    from ..scenes import get_scene
    scene = get_scene(name)(**params)
    res = scene.run(progress=progress)
    out = dict(res.measured)
    out["steps"] = res.steps
    out["wall_seconds"] = res.wall_seconds
    out["n_particles"] = res.n_particles
    return out


def calibrate_surface_tension(alphas, out_dir: str | None = None, plot: bool = True, progress: bool = False,
                              seeds=None, **scene_params) -> dict:
    """γ(α1) from droplets (Young–Laplace) and the fit ``γ = k·α1 + b`` (paper Fig. 3b).

    Parameters
    ----------
    alphas : sequence of float
        ≥ 2 distinct α1 values (J, ≥ 0); the paper's seven span 2.0e-5 … 5.5e-4 J.
    out_dir : str, optional
        Where ``surface_tension.json`` (and with ``plot`` the PNG) go.
    seeds : sequence of int, optional
        ≥ 2 seeds of the initial disorder: every α1 runs once per seed and the ensemble is reported (a stiff
        liquid's γ depends on its start by more than the window error, docs/model.md §4).
    **scene_params
        ``droplet`` parameters; they override :data:`DROPLET_PRESET`.

    Returns
    -------
    dict
        ``alpha1`` (J), ``gamma``, ``gamma_std`` (sample spread), ``gamma_sem`` (error of the mean) (N/m),
        ``radius`` (m), ``fit`` (``k`` N/(m·J), ``b`` N/m, ``r2``), ``L0``, ``h`` (m), ``params``, ``wall_seconds``.
        With ``seeds``: means over the seeds, ``gamma_sem`` from their spread, the worst seed's ``gamma_std`` and
        ``circularity``, and ``seeds``, ``gamma_seeds``, ``gamma_seed_std``, ``fit_seeds``.
    """
    alphas = [check_nonnegative("alpha1", a, "J") for a in alphas]
    if len(set(alphas)) < 2:
        raise ParameterError(f"calibrate_surface_tension needs >= 2 distinct alpha1 values (a line through one "
                             f"point is no fit), got {alphas}")
    if seeds is not None:
        seeds = [check_int("seeds", sd, lo=0) for sd in seeds]
        if len(seeds) < 2 or len(set(seeds)) != len(seeds):
            raise ParameterError(f"seeds must be >= 2 distinct integers (one drop per seed and alpha1), got {seeds}")
    t0 = time.perf_counter()
    params = {**DROPLET_PRESET, **scene_params}
    from ..scenes import get_scene
    # every drop's parameters checked before any drop runs (alpha1 = 0 under c0_rule = cohesion, a rescaled c0
    # out of range): a bad last alpha1 must not cost the others
    checked = [get_scene("droplet")(**{**params, "alpha1": a}) for a in alphas]
    p = checked[0].p
    runs = [[run_scene("droplet", {**params, "alpha1": a, **({} if sd is None else {"seed": sd})}, progress)
             for a in alphas] for sd in (seeds or [None])]
    gam = np.array([[r["gamma"] for r in row] for row in runs])
    field = lambda key: np.array([[r[key] for r in row] for row in runs])        # noqa: E731
    out = {"quantity": "surface_tension", "alpha1": alphas, "gamma": gam.mean(axis=0).tolist(),
           "gamma_std": field("gamma_std").max(axis=0).tolist(), "gamma_sem": field("gamma_sem")[0].tolist(),
           "radius": field("radius").mean(axis=0).tolist(), "circularity": field("circularity").min(axis=0).tolist(),
           "L0": p.L0, "h": p.h_factor * p.L0,
           "params": {k: v for k, v in p.items() if k != "alpha1" and (k != "seed" or seeds is None)},
           "wall_seconds": time.perf_counter() - t0}
    if seeds is not None:
        spread = gam.std(axis=0, ddof=1)
        out.update({"seeds": seeds, "gamma_seeds": gam.tolist(), "gamma_seed_std": spread.tolist(),
                    "gamma_sem": (spread / np.sqrt(len(seeds))).tolist(),
                    "fit_seeds": [linear_fit(alphas, g) for g in gam]})
    out["fit"] = linear_fit(alphas, out["gamma"])
    if out_dir:
        write_json(out_dir, "surface_tension.json", out)
        if plot:
            # the bars a fitted point carries: the error of its mean (a thermal drop's samples scatter 50x more)
            out["png"] = _plot(out_dir, "surface_tension.png", alphas, out["gamma"], out["gamma_sem"],
                               r"$\alpha_1$ (J)", r"$\gamma$ (N/m)", out["fit"], "Surface tension (cf. paper Fig. 3b)",
                               "sphlab (± error of the mean" + (f", {len(seeds)} seeds)" if seeds else ")"))
    return out


def droplet_protocol(side: float) -> dict:
    """:data:`DROPLET_PRESET` for a drop of initial side ``side`` (m), damping and window stretched
    ∝ side: a drop breathes with a period ∝ R, so a larger one needs longer damping (docs/model.md §4).
    """
    side = check_positive("side", side, "m")
    f = side / DROPLET_PRESET["side"]
    d = DROPLET_PRESET["damp_end"] * f
    return {**DROPLET_PRESET, "side": side, "damp_end": d, "measure_start": d + 5e-5, "t_end": d + 2.5e-4}


def laplace_criteria(gammas, fit, dp_smallest: float) -> dict:
    """How far a Young–Laplace set is from one γ: the single drops about their mean, the slope against the mean,
    the intercept against the smallest drop's ΔP (Pa); see :func:`laplace_consistency` for the keys."""
    g = np.asarray(gammas, dtype=float)
    mean = float(g.mean())
    return {"gamma_mean": mean, "gamma_spread": float(np.max(np.abs(g / mean - 1.0))),
            "slope_offset": fit.gamma / mean - 1.0, "slope_offset_std_err": fit.gamma_std_err / mean,
            "intercept_share": abs(fit.intercept) / float(dp_smallest)}


#: the drop sides (m) of ``sphlab calibrate laplace`` when none are given: R = 29, 35, 42 L0 at L0 = 25 µm
LAPLACE_SIDES = (1.325e-3, 1.6e-3, 1.9e-3)


def _pooled_runs(earlier, alpha1: float, want: dict) -> list[tuple[float, dict]]:
    """(side, run) of every drop of the earlier ``laplace.json`` results ``earlier`` (a sequence of (name, dict)),
    each checked to be of ``alpha1`` and to record the droplet parameters ``want`` (as JSON reads them back)."""
    out = []
    for name, res in earlier:
        if not isinstance(res, dict) or res.get("quantity") != "laplace" or "runs" not in res:
            raise ParameterError(f"parameter 'pool': {name} is not a laplace.json of `sphlab calibrate laplace`")
        if res.get("alpha1") != alpha1:
            raise ParameterError(f"parameter 'pool': {name} was run at alpha1 = {res.get('alpha1')} J, not "
                                 f"{alpha1:g} J: only drops of one alpha1 are fitted together")
        if "params" not in res:
            raise ParameterError(f"parameter 'pool': {name} does not record its droplet parameters (a result "
                                 "older than the record): rerun its drops to pool them")
        if res["params"] != want:
            there = res["params"]
            diff = [f"{k}={there.get(k, '(default)')} there, {want.get(k, '(default)')} here"
                    for k in sorted(set(there) | set(want)) if there.get(k, None) != want.get(k, None)]
            raise ParameterError(f"parameter 'pool': {name} was run with other droplet parameters "
                                 f"({'; '.join(diff)}): only drops of one model are fitted together")
        out += list(zip(res["sides"], res["runs"]))
    return out


def laplace_consistency(alpha1: float, sides=LAPLACE_SIDES, progress: bool = False,
                        out_dir: str | None = None, plot: bool = True, pool=(), **scene_params) -> dict:
    """Young–Laplace over several drop sizes: ΔP against 1/R, its slope against the single-drop γ.

    ``sides`` (m) are the initial sides of the circle-start drops to run, each with :func:`droplet_protocol` (the
    bulk must lie > 6.5 h below the surface: R ≳ 30 L0); ``alpha1`` in J; ``scene_params`` override the protocol;
    ``pool``: (name, result) pairs of earlier ``laplace.json`` results of the same ``alpha1`` and ``scene_params``,
    whose drops join the fit (the set needs ≥ 3 distinct sides in all; ``sides`` may then be empty);
    ``out_dir`` gets ``laplace.json`` (every drop of the set, with the droplet parameters: it can be pooled in
    turn) and ``laplace.png``. Returns ``sides``, ``pressure``, ``pressure_std``,
    ``pressure_sem`` (Pa), ``radius`` (m), ``gamma`` (single drops, N/m), the
    :class:`~sphlab.measure.LaplaceFit` fields ``slope_gamma`` and ``slope_std_err`` (N/m, the standard error
    from the fit's residuals), ``intercept`` (Pa), ``r2``; the consistency of the set: ``gamma_mean`` (N/m),
    ``gamma_spread`` (the largest ``abs(γ/mean − 1)`` of a single drop), ``slope_offset`` (slope/mean − 1, with
    ``slope_offset_std_err``), ``intercept_share`` (``abs(intercept)`` over the smallest drop's ΔP); ``runs``,
    ``wall_seconds`` (s), ``params`` (``scene_params``), ``pooled`` (the pooled results' names) and
    ``pooled_drops`` (how many of the drops are theirs, the first ones), and ``png`` when a figure was written.
    """
    from ..measure import laplace_slope
    a = check_nonnegative("alpha1", alpha1, "J")
    new_sides = [float(check_positive("sides", x, "m")) for x in sides]
    record = json.loads(json.dumps(scene_params, sort_keys=True, default=float))   # as a laplace.json holds it
    earlier = _pooled_runs(pool, a, record)
    sides = [x for x, _ in earlier] + new_sides
    if len(set(sides)) < 3 or len(set(sides)) < len(sides):
        raise ParameterError(f"parameter 'sides' needs >= 3 distinct drop sizes, each once (valid range: n >= 3), "
                             f"got {sides}" + (" with the pooled drops" if earlier else ""))
    t0 = time.perf_counter()
    rows = [r for _, r in earlier] + [run_scene("droplet", {**droplet_protocol(x), **scene_params, "alpha1": a},
                                                progress) for x in new_sides]
    P = np.array([r["pressure"] for r in rows])
    R = np.array([r["radius"] for r in rows])
    fit = laplace_slope(P, R, 2)
    out = {"quantity": "laplace", "alpha1": a, "sides": sides, "pressure": P.tolist(),
           "pressure_std": [r.get("pressure_std", float("nan")) for r in rows],
           "pressure_sem": [r.get("gamma_sem", float("nan")) / x for r, x in zip(rows, R)], "radius": R.tolist(),
           "gamma": [r["gamma"] for r in rows], "gamma_std": [r["gamma_std"] for r in rows],
           "circularity": [r["circularity"] for r in rows], "slope_gamma": fit.gamma,
           "slope_std_err": fit.gamma_std_err, "intercept": fit.intercept, "r2": fit.r2,
           **laplace_criteria([r["gamma"] for r in rows], fit, P[np.argmin(R)]),
           "params": record,
           "pooled": [name for name, _ in pool], "pooled_drops": len(earlier), "runs": rows,
           "wall_seconds": time.perf_counter() - t0}
    if out_dir:
        write_json(out_dir, "laplace.json", out)
        if plot:
            out["png"] = _plot(out_dir, "laplace.png", (1.0 / R).tolist(), P.tolist(), out["pressure_sem"],
                               r"$1/R$ (1/m)", r"$\Delta P$ (Pa)",
                               {"k": fit.gamma, "b": fit.intercept, "r2": fit.r2},
                               rf"Young–Laplace, $\alpha_1$ = {a:.3g} J: slope = $\gamma$ (N/m)",
                               "sphlab (± error of the mean)")
    return out


def calibrate_contact_angle(alphas2, out_dir: str | None = None, plot: bool = True, progress: bool = False,
                            **scene_params) -> dict:
    """θs(α2) from sessile drops (paper Fig. 4b).

    ``alphas2``: ≥ 2 distinct α2 values (J, ≥ 0), hydrophobic (small) to hydrophilic (large); ``scene_params``
    override :data:`SESSILE_PRESET`; ``out_dir`` gets ``contact_angle.json`` and ``.png``. Returns ``alpha2`` (J),
    ``theta``, ``theta_std`` (deg), ``base_width`` (m), ``L0``, ``h`` (m), ``params``, ``monotonic`` (θ falling
    with α2), ``span`` (deg) and ``wall_seconds``.
    """
    alphas2 = [check_nonnegative("alpha2", a, "J") for a in alphas2]
    if len(set(alphas2)) < 2:
        raise ParameterError(f"calibrate_contact_angle needs >= 2 distinct alpha2 values, got {alphas2}")
    t0 = time.perf_counter()
    params = {**SESSILE_PRESET, **scene_params}
    rows = [run_scene("sessile", {**params, "alpha2": a}, progress) for a in alphas2]
    from ..scenes import get_scene
    p = get_scene("sessile")(**{**params, "alpha2": alphas2[0]}).p
    theta = [r["angle"] for r in rows]
    order = np.argsort(alphas2)
    th = np.asarray(theta)[order]
    out = {"quantity": "contact_angle", "alpha2": alphas2, "theta": theta,
           "theta_std": [r.get("angle_std", float("nan")) for r in rows],
           "base_width": [r.get("base_width", float("nan")) for r in rows],
           "L0": p.L0, "h": p.h_factor * p.L0, "params": {k: v for k, v in p.items() if k != "alpha2"},
           "monotonic": bool(np.all(np.diff(th) < 0)), "span": float(np.nanmax(th) - np.nanmin(th)),
           "wall_seconds": time.perf_counter() - t0}
    if out_dir:
        write_json(out_dir, "contact_angle.json", out)
        if plot:
            out["png"] = _plot(out_dir, "contact_angle.png", alphas2, theta, out["theta_std"],
                               r"$\alpha_2$ (J)", r"$\theta_s$ (deg)", None, "Static contact angle (cf. paper Fig. 4b)",
                               "sphlab (± spread over the window)")
    return out


def _plot(out_dir, name, x, y, yerr, xlabel, ylabel, fit, title, label: str = "sphlab") -> str:
    from .._mpl import pyplot
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.errorbar(x, y, yerr=yerr, fmt="o", capsize=3, label=label)
    if fit is not None:
        xx = np.linspace(0.0, max(x) * 1.05, 50)
        ax.plot(xx, fit["k"] * xx + fit["b"], "-", label=f"fit: {fit['k']:.4g} x {fit['b']:+.3g} (R² = {fit['r2']:.4f})")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(out_dir, name)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def fit_line(fit: dict) -> str:
    """The printed form of a γ(α1) fit ``{"k", "b", "r2"}``: ``gamma = k * alpha1 ± |b|  (R^2 = ...)``."""
    b = fit["b"]
    return f"fit: gamma = {fit['k']:.5g} * alpha1 {'-' if b < 0 else '+'} {abs(b):.4g}  (R^2 = {fit['r2']:.4f})"


def surface_tension_label(result: dict) -> str:
    """A legend label for a γ(α1) result: its wetting model, sound-speed rule and c0 (from its ``params``)."""
    p = result.get("params", {})
    rule = p.get("c0_rule", "fixed")
    c0 = p.get("c0")
    from ..scenes.wetting_model import ALPHA1_REF
    ref = p.get("alpha1_ref", ALPHA1_REF)
    speed = (f"c0 = {c0:g} m/s" if rule == "fixed" else f"c0 ∝ √α1 ({c0:g} m/s at {ref:g} J)") \
        if c0 is not None else f"c0_rule = {rule}"
    return f"{p.get('wetting_model', 'standard')}, {speed}"


def plot_surface_tension(results, path: str, labels=None) -> str:
    """γ(α1) of several :func:`calibrate_surface_tension` results (or shipped entries: ``alpha1``
    J, ``gamma`` N/m, ``fit``, optional ``gamma_sem``) with their lines, as a PNG at ``path``; ``labels`` default to
    :func:`surface_tension_label`.
    """
    from .._mpl import pyplot
    results = list(results)
    if not results:
        raise ParameterError("plot_surface_tension needs at least one result")
    labels = [surface_tension_label(r) for r in results] if labels is None else list(labels)
    if len(labels) != len(results):
        raise ParameterError(f"labels: {len(labels)} given for {len(results)} results")
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.4, 3.8))
    xmax = max(max(r["alpha1"]) for r in results) * 1.05
    for i, (r, lab) in enumerate(zip(results, labels)):
        col = f"C{i}"
        ax.errorbar(r["alpha1"], r["gamma"], yerr=r.get("gamma_sem"), fmt="o", ms=4, capsize=2, color=col)
        f = r["fit"]
        xx = np.linspace(0.0, xmax, 50)
        ax.plot(xx, f["k"] * xx + f["b"], "-", color=col, lw=1,
                label=f"{lab}: {f['k']:.4g} α1 {f['b']:+.3g} (R² = {f['r2']:.4f})")
    ax.set_xlabel(r"$\alpha_1$ (J)")
    ax.set_ylabel(r"$\gamma$ (N/m)")
    ax.set_xlim(0.0, xmax)
    # headroom above the data for the legend, which would otherwise cover the small-α1 points
    ax.set_ylim(0.0, 1.45 * max(max(r["gamma"]) for r in results))
    ax.set_title("Surface tension by Young–Laplace (cf. paper Fig. 3b)", fontsize=10)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def read_results(paths, what: str, check, out_dir: str | None) -> list:
    """Earlier results (JSON files of ``what``) for ``--compare``, read and checked (``check(path,
    result)`` raises ParameterError) before any run; refused without ``out_dir``, where the figure goes.
    """
    paths = list(paths or ())
    if paths and not out_dir:
        raise ParameterError("--compare needs --out DIR (the comparison figure is written there)")
    out = []
    for path in paths:
        r = _read_json(path, "compare", what)
        check(path, r)
        out.append(r)
    return out


def _read_json(path: str, option: str, what: str) -> dict:
    """The JSON file ``path`` given to ``--option``; a ParameterError naming both when it cannot be read."""
    try:
        with open(path) as fh:
            return json.load(fh)
    except (OSError, ValueError) as exc:
        raise ParameterError(f"--{option}: cannot read a {what} from {path!r}: {exc}") from None


def _check_surface_tension(path: str, r) -> None:
    """A γ(α1) result as :func:`plot_surface_tension` reads it: numbers where it needs numbers."""
    def numbers(v, n_min=1):
        return (isinstance(v, list) and len(v) >= n_min and all(
            isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v))
    ok = (isinstance(r, dict) and numbers(r.get("alpha1"), 2) and numbers(r.get("gamma"), 2)
          and len(r["alpha1"]) == len(r["gamma"]) and isinstance(r.get("fit"), dict)
          and numbers([r["fit"].get(k) for k in ("k", "b", "r2")], 3)
          and (r.get("gamma_sem") is None or (numbers(r["gamma_sem"]) and len(r["gamma_sem"]) == len(r["gamma"])))
          and isinstance(r.get("params", {}), dict)
          and (r.get("params", {}).get("c0") is None or numbers([r["params"]["c0"]])))
    if not ok:
        raise ParameterError(f"--compare: {path!r} is not a surface_tension.json (needs equal-length numeric "
                             "'alpha1' and 'gamma' lists of >= 2 values, a 'fit' with numeric k, b, r2, and "
                             "'params', if any, a mapping)")


# --- CLI ---------------------------------------------------------------------------------------------

def _scene_overrides(name: str, assignments, reserved: dict[str, str] | None = None) -> dict:
    from ..scenes import get_scene
    return get_scene(name).parse_assignments(assignments, reserved=reserved)


def _tokens(values) -> list[str]:
    """Items given space- or comma-separated on the command line (``1e-4 3e-4`` or ``1e-4,3e-4``)."""
    return [tok for v in values for tok in split_list(v)]


def _floats(values, name: str, unit: str) -> list[float]:
    """Numbers given space- or comma-separated on the command line."""
    out = []
    for tok in _tokens(values):
        try:
            out.append(float(tok))
        except ValueError:
            raise ParameterError(f"parameter '{name}': {tok!r} is not a number ({unit})") from None
    return out


def _ints(values, name: str) -> list[int]:
    """Integers given space- or comma-separated on the command line."""
    try:
        return [int(tok) for tok in _tokens(values)]
    except ValueError:
        raise ParameterError(f"parameter '{name}': {' '.join(_tokens(values))!r} are not all integers") from None


def _cmd(args) -> int:
    scene = "sessile" if args.what == "contact-angle" else "droplet"
    # the parameters each command sweeps itself: a --set of them would be overridden (or clash) silently
    reserved = {"laplace": {"alpha1": "--alpha1", "side": "--sides"},
                "surface-tension": {"alpha1": "--alphas",
                                    **({"seed": "--seeds"} if getattr(args, "seeds", None) else {})},
                "contact-angle": {"alpha2": "--alphas"}}[args.what]
    params = _scene_overrides(scene, args.set, reserved)
    if args.what == "laplace":
        pool = [(path, _read_json(path, "pool", "laplace.json")) for path in (args.pool or [])]
        if args.sides is not None:
            sides = _floats(args.sides, "sides", "m")
        else:
            sides = [] if pool else list(LAPLACE_SIDES)
        res = laplace_consistency(args.alpha1, sides, progress=bool(args.progress), out_dir=args.out, pool=pool,
                                  **params)
        if args.json:
            print(json.dumps({k: v for k, v in res.items() if k != "runs"}, default=float))
            return 0
        print("side (m)      R (m)         dP (Pa)      gamma = dP R (N/m)")
        for x, r, p, g in zip(res["sides"], res["radius"], res["pressure"], res["gamma"]):
            print(f"{x:<13.4g} {r:<13.5g} {p:<12.5g} {g:.5g}")
        print(f"dP = gamma/R + b: gamma = {res['slope_gamma']:.5g} ± {res['slope_std_err']:.2g} N/m, "
              f"b = {res['intercept']:.4g} Pa (R^2 = {res['r2']:.4f})")
        print(f"single drops: mean gamma {res['gamma_mean']:.5g} N/m, each within {100 * res['gamma_spread']:.2g} % "
              f"of it; slope {100 * res['slope_offset']:+.2g} ± {100 * res['slope_offset_std_err']:.2g} % of the "
              f"mean; |b| = {100 * res['intercept_share']:.2g} % of the smallest drop's dP")
        if res["pooled"]:
            print(f"the first {res['pooled_drops']} drops are those of {', '.join(res['pooled'])}")
        if args.out:
            print(f"table and figure in {args.out}")
        return 0
    if args.what == "surface-tension":
        seeds = None if args.seeds is None else _ints(args.seeds, "seeds")
        earlier = read_results(args.compare, "surface_tension.json", _check_surface_tension, args.out)
        res = calibrate_surface_tension(_floats(args.alphas, "alphas", "J"), out_dir=args.out,
                                        progress=bool(args.progress), seeds=seeds, **params)
        if earlier:
            res["png_compare"] = plot_surface_tension([res, *earlier],
                                                      os.path.join(args.out, "surface_tension_compare.png"))
        rows = zip(res["alpha1"], res["gamma"], res["gamma_sem"])
        head = "alpha1 (J)     gamma (N/m)   s.e.m." + (f" (over {len(seeds)} seeds)" if seeds else "")
    else:
        res = calibrate_contact_angle(_floats(args.alphas, "alphas", "J"), out_dir=args.out, progress=bool(args.progress), **params)
        rows = zip(res["alpha2"], res["theta"], res["theta_std"])
        head = "alpha2 (J)     theta (deg)   std"
    if args.json:
        print(json.dumps(res, default=float))
        return 0
    print(head)
    for a, v, s in rows:
        print(f"{a:<14.4g} {v:<13.5g} {s:.3g}")
    if "fit" in res:
        f = res["fit"]
        print(fit_line(f))
        if "fit_seeds" in res:
            r2 = [g["r2"] for g in res["fit_seeds"]]
            print(f"each seed's own fit: R^2 = {min(r2):.4f} ... {max(r2):.4f} (seeds {res['seeds']})")
    else:
        print(f"monotonic: {res['monotonic']}, span {res['span']:.1f} deg")
    if args.out:
        print(f"table and figure in {args.out}")
    if res.get("png_compare"):
        print(f"comparison figure: {res['png_compare']}")
    if args.ship:
        print(f"shipped table updated: {ship_table(res, _command_line(args))}")
    return 0


def _command_line(args) -> str:
    """The ``sphlab calibrate`` command of ``args``, as recorded in a shipped table."""
    parts = ["sphlab calibrate", args.what, "--alphas", *_tokens(args.alphas)]
    if getattr(args, "seeds", None):
        parts += ["--seeds", *_tokens(args.seeds)]
    for a in args.set or ():
        parts += ["--set", a]
    return " ".join(parts)


def register_cli(subparsers) -> None:
    """Add ``sphlab calibrate surface-tension|contact-angle|laplace`` to the CLI."""
    p = subparsers.add_parser("calibrate", help="calibrate alpha1 -> gamma or alpha2 -> contact angle",
                              description="Run droplets (surface-tension) or sessile drops (contact-angle) over "
                                          "a list of pair strengths and fit/tabulate the result.")
    sub = p.add_subparsers(dest="what", required=True, parser_class=type(p))
    for what, scene, hlp in (("surface-tension", "droplet", "gamma(alpha1) from droplets (paper Fig. 3b)"),
                             ("contact-angle", "sessile", "theta_s(alpha2) from sessile drops (paper Fig. 4b)")):
        q = sub.add_parser(what, help=hlp, description=f"{hlp}; scene parameters: `sphlab list {scene}`")
        q.add_argument("--alphas", nargs="+", required=True, metavar="J",
                       help="pair strengths (J), space- or comma-separated")
        q.add_argument("--out", metavar="DIR", help="write the table (JSON) and the figure (PNG) here")
        q.add_argument("--json", action="store_true", help="print one JSON object")
        q.add_argument("--set", action="append", metavar="NAME=VALUE", help=f"a {scene} scene parameter; repeatable")
        q.add_argument("--progress", action="store_true", help="show progress bars")
        if what == "surface-tension":
            q.add_argument("--compare", nargs="+", metavar="JSON",
                           help="also draw these earlier surface_tension.json results, with this one, in "
                                "DIR/surface_tension_compare.png (needs --out)")
            q.add_argument("--seeds", nargs="+", metavar="N",
                           help="run every alpha1 once per seed of the initial disorder (>= 2) and report the "
                                "ensemble mean, its error from the seed-to-seed spread, and each seed's R^2")
        q.add_argument("--ship", action="store_true",
                       help="write the result into the package's shipped table (maintainers; the entry of the same "
                            "L0 and h is replaced and the command recorded)")
        q.set_defaults(func=_cmd)
    q = sub.add_parser("laplace", help="Young-Laplace consistency: dP against 1/R over several drop sizes",
                       description="Run droplets of one alpha1 at several sizes (circle starts, the calibration "
                                   "protocol stretched with the size) and fit dP = gamma/R + b; scene parameters: "
                                   "`sphlab list droplet`")
    q.add_argument("--alpha1", type=float, default=5.42e-4, metavar="J", help="pair strength (J; Table 1: 5.42e-4)")
    q.add_argument("--sides", nargs="+", metavar="M",
                   help="initial sides of the drops to run (m), space- or comma-separated; R >~ 30 L0 each "
                        f"(default {' '.join(f'{x:g}' for x in LAPLACE_SIDES)}; with --pool none)")
    q.add_argument("--pool", nargs="+", metavar="JSON",
                   help="earlier laplace.json results of the same alpha1 and --set values: their drops join the "
                        "fit (>= 3 distinct sides in all)")
    q.add_argument("--out", metavar="DIR", help="write the table (JSON, every drop's measurements) and the figure "
                                                "(PNG, dP against 1/R) here")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    q.add_argument("--set", action="append", metavar="NAME=VALUE", help="a droplet scene parameter; repeatable")
    q.add_argument("--progress", action="store_true", help="show progress bars")
    q.set_defaults(func=_cmd)
