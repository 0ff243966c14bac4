"""Flow curves of the model's liquid from Kolmogorov flow: viscosity and yield stress.

``flow_curve`` runs :class:`~sphlab.scenes.kolmogorov.Kolmogorov` at a list of
shear-stress amplitudes τ0 and returns the forced shear rate ``k U`` of each;
a liquid flows at every stress, a glass (an amorphous solid) only above its
yield stress, which ``flow_curve`` brackets. ``plot_flow_curve`` draws it.

CLI::

    sphlab rheology --stresses 10 30 100 300 [--set NAME=VALUE] [--out DIR] [--json]
"""
from __future__ import annotations

import json
import math
import os
import time

import numpy as np

from .calibrate import _floats, read_results, run_scene, write_json
from ..errors import ParameterError
from ..validation import check_nonnegative, check_range

#: a case "flows" when its shear rate exceeds this fraction of the Newtonian rate τ0/η of its viscous terms ...
FLOWING_FRACTION = 0.2
#: ... and its forced mode over the window's last third is at least this fraction of the first third's
CREEP_RATIO = 0.7
#: the mean mode U is resolved against the threshold when it is this many standard errors from it
RESOLUTION_K = 2.0


def flow_state(measured: dict, flowing_fraction: float = FLOWING_FRACTION) -> str:
    """``"flowing"``, ``"solid"`` or ``"unresolved"``: what one ``kolmogorov`` run shows within its noise.

    The threshold is ``flowing_fraction`` of the Newtonian mode τ0/(η k) (η the run's viscosity, artificial +
    physical). The run flows when ``U − 2 U_err`` exceeds it and the mode does not decay: a soft solid creeps
    to a stop, so it is a solid when ``U_late`` falls short of ``CREEP_RATIO · U_early`` by more than two
    standard errors, and when ``U + 2 U_err`` stays below the threshold; otherwise the window's
    noise (``U_err``, the standard error of the mean mode, e.g. under a thermostat) cannot tell — run longer or
    on a larger box. A record without ``U_err`` is judged on its mean alone.
    """
    eta = measured["eta_expected"]
    k = measured.get("k") or (measured["shear_rate"] / measured["U"] if measured["U"] else 0.0)   # 1/m
    newt = measured["stress"] / eta if eta > 0 else float("inf")
    u_err = float(measured.get("U_err") or 0.0)
    err = RESOLUTION_K * u_err * k                # standard errors, as a shear rate (1/s)
    threshold = flowing_fraction * newt
    rate = measured["shear_rate"]
    if rate - err > threshold:
        # U_late − CREEP_RATIO·U_early, each over a third of the window: its error is √(3 (1 + CREEP_RATIO²)) U_err
        creep = measured["U_late"] - CREEP_RATIO * measured["U_early"]
        return "solid" if creep < -RESOLUTION_K * u_err * math.sqrt(3.0 * (1.0 + CREEP_RATIO ** 2)) else "flowing"
    return "solid" if rate + err <= threshold else "unresolved"


def is_flowing(measured: dict, flowing_fraction: float = FLOWING_FRACTION) -> bool:
    """Whether one ``kolmogorov`` run flowed beyond its noise (:func:`flow_state` is ``"flowing"``)."""
    return flow_state(measured, flowing_fraction) == "flowing"


def yield_bracket(stresses, flowing, resolved=None) -> tuple[float, float]:
    """``(τ_lo, τ_hi)`` (Pa): the largest stress that did not flow below the smallest that did;
    ``(0, τ_min)`` when all flowed, ``(τ_max, inf)`` when none did. With ``resolved`` (one bool per
    stress) the unresolved stresses count as neither: they widen the bracket rather than close it.
    """
    s = np.asarray(stresses, dtype=float)
    f = np.asarray(flowing, dtype=bool)
    ok = np.ones(s.shape, dtype=bool) if resolved is None else np.asarray(resolved, dtype=bool)
    if s.shape != f.shape or s.ndim != 1 or s.size == 0 or ok.shape != s.shape:
        raise ParameterError(f"stresses, flowing (and resolved) must be 1D of one length, got {s.shape} and "
                             f"{f.shape}" + ("" if resolved is None else f" and {ok.shape}"))
    f = f & ok
    if not f.any():                            # nothing flowed (nothing resolved: nothing is known)
        return (float(s[ok].max()) if ok.any() else 0.0), float("inf")
    hi = float(s[f].min())
    below = s[(~f) & ok & (s < hi)]
    return (float(below.max()) if below.size else 0.0), hi


def _scene_params(scene_params: dict) -> dict:
    from ..scenes import get_scene
    return dict(get_scene("kolmogorov")(**scene_params).p)


def flow_curve(stresses, flowing_fraction: float = FLOWING_FRACTION, out_dir: str | None = None,
               plot: bool = True, progress: bool = False, **scene_params) -> dict:
    """Run Kolmogorov flow at each stress amplitude τ0 (Pa); shear rates, apparent viscosities, yield stress.

    Parameters
    ----------
    stresses : sequence of float
        ≥ 2 shear-stress amplitudes τ0 (Pa, ≥ 0).
    flowing_fraction : float
        In (0, 1]: the threshold of :func:`is_flowing` (the window must be long against a solid's creep time η/G).
    out_dir : str, optional
        Where ``flow_curve.json`` (and with ``plot`` the PNG) go.
    **scene_params
        ``kolmogorov`` parameters, e.g. ``wetting_model``, ``alpha1``, ``c0``.

    Returns
    -------
    dict
        ``stress`` (Pa), ``shear_rate`` (1/s), ``U``, ``U_std``, ``U_err`` (m/s), ``eta_apparent`` (Pa·s),
        ``newtonian_rate`` (1/s), ``flowing``, ``state`` (:func:`flow_state` per stress), ``unresolved`` (the
        stresses whose noise could not tell, Pa), ``yield_stress`` (``[τ_lo, τ_hi]`` from the resolved stresses,
        Pa), ``monotone``, ``eta_expected`` (Pa·s), ``params``, ``wall_seconds``.
    """
    stresses = [check_nonnegative("stress", s, "Pa") for s in stresses]
    if len(stresses) < 2:
        raise ParameterError(f"flow_curve needs >= 2 stresses, got {len(stresses)}")
    frac = check_range("flowing_fraction", flowing_fraction, 0.0, 1.0, lo_open=True)
    t0 = time.perf_counter()
    rows = [run_scene("kolmogorov", {**scene_params, "stress": s}, progress) for s in stresses]
    eta = rows[0]["eta_expected"]
    rate = [r["shear_rate"] for r in rows]
    newt = [s / eta if eta > 0 else float("inf") for s in stresses]
    state = [flow_state(row, frac) for row in rows]
    flowing = [s == "flowing" for s in state]
    resolved = [s != "unresolved" for s in state]
    order = np.argsort(stresses)
    fl = np.asarray(flowing)[order][np.asarray(resolved)[order]]
    out = {"quantity": "flow_curve", "stress": stresses, "shear_rate": rate,
           "U": [r["U"] for r in rows], "U_std": [r["U_std"] for r in rows], "U_err": [r["U_err"] for r in rows],
           "eta_apparent": [r["eta_apparent"] for r in rows], "newtonian_rate": newt, "flowing": flowing,
           "state": state, "unresolved": [s for s, st in zip(stresses, state) if st == "unresolved"],
           "yield_stress": list(yield_bracket(stresses, flowing, resolved)),
           "monotone": bool(np.all(np.diff(fl.astype(int)) >= 0)), "eta_expected": eta,
           "flowing_fraction": frac, "params": {k: v for k, v in _scene_params(scene_params).items() if k != "stress"},
           "wall_seconds": time.perf_counter() - t0}
    if out_dir:
        write_json(out_dir, "flow_curve.json", out)
        if plot:
            out["png"] = plot_flow_curve([out], os.path.join(out_dir, "flow_curve.png"))
    return out


def plot_flow_curve(curves, path: str, labels=None) -> str:
    """Shear rate against stress amplitude (log–log) of :func:`flow_curve` results, as a PNG at
    ``path``: solid cases as open circles at the floor, unresolved ones as open squares at their rate with
    ± 2 standard errors, each curve's Newtonian rate τ0/η dashed.
    """
    from .._mpl import pyplot
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.6, 4.0))
    rates = [r for c in curves for r, f in zip(c["shear_rate"], c["flowing"]) if f and r > 0]
    floor = 0.3 * min(rates) if rates else 1.0
    for k, c in enumerate(curves):
        lab = labels[k] if labels else f"curve {k + 1}"
        s = np.asarray(c["stress"], dtype=float)
        r = np.asarray(c["shear_rate"], dtype=float)
        f = np.asarray(c["flowing"], dtype=bool)
        unres = np.asarray([st == "unresolved" for st in c.get("state", ["flowing" if x else "solid" for x in f])])
        line, = ax.plot(s[f], r[f], "o-", label=lab)
        solid = ~f & ~unres
        if solid.any():
            ax.plot(s[solid], np.full(solid.sum(), floor), "o", mfc="none", color=line.get_color())
        if unres.any():                        # at the measured rate, ± 2 standard errors, clipped at the floor
            u = np.asarray(c["U"], dtype=float)
            err = 2.0 * np.abs(r / np.where(u != 0, u, np.nan)) * np.asarray(c.get("U_err", np.zeros(s.size)), float)
            y = np.maximum(r[unres], floor)
            lo = np.clip(y - np.nan_to_num(err[unres]), floor, None)
            ax.errorbar(s[unres], y, yerr=[y - lo, np.nan_to_num(err[unres])], fmt="s", mfc="none",
                        color=line.get_color(), capsize=3)
        if np.isfinite(c["eta_expected"]) and c["eta_expected"] > 0:
            ax.plot(s, s / c["eta_expected"], "--", lw=0.8, color=line.get_color())
        lo, hi = c["yield_stress"]
        if lo > 0 and np.isfinite(hi):
            ax.axvspan(lo, hi, color=line.get_color(), alpha=0.12)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"shear-stress amplitude $\tau_0$ (Pa)")
    ax.set_ylabel(r"shear-rate amplitude $kU$ (1/s)")
    ax.set_title("Kolmogorov flow: open circles solid, open squares unresolved (± 2 s.e.)\n"
                 "shaded: yield-stress bracket; dashed: Newtonian AV", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _read_curves(paths, out_dir: str | None) -> list:
    """Earlier :func:`flow_curve` results (``flow_curve.json`` files) for ``--compare`` (needs ``out_dir``)."""
    return read_results(paths, "flow_curve.json", _check_curve, out_dir)


def _check_curve(path: str, c) -> None:
    """A :func:`flow_curve` result, as :func:`fig_flow_curves` reads it (checked before any run)."""
    lists = ("stress", "shear_rate", "flowing")
    if not isinstance(c, dict):
        raise ParameterError(f"--compare: {path!r} is not a flow_curve.json (a JSON {type(c).__name__})")
    missing = [k for k in (*lists, "eta_expected", "yield_stress") if k not in c]
    if missing:
        raise ParameterError(f"--compare: {path!r} is not a flow_curve.json (missing {missing})")
    if not all(isinstance(c[k], list) for k in lists) or len({len(c[k]) for k in lists}) != 1 \
            or not isinstance(c["yield_stress"], list) or len(c["yield_stress"]) != 2:
        raise ParameterError(f"--compare: {path!r}: 'stress', 'shear_rate' and 'flowing' must be lists of equal "
                             f"length and 'yield_stress' a [low, high] pair")


def _cmd(args) -> int:
    from ..scenes import get_scene
    params = get_scene("kolmogorov").parse_assignments(args.set, reserved={"stress": "--stresses"})
    # checked before the runs, so that a typo does not cost the whole flow curve
    earlier = _read_curves(args.compare, args.out)
    res = flow_curve(_floats(args.stresses, "stresses", "Pa"), out_dir=args.out, progress=bool(args.progress),
                     **params)
    png = None
    if earlier:
        curves = [res, *earlier]
        png = plot_flow_curve(curves, os.path.join(args.out, "flow_curve_compare.png"),
                              labels=[curve_label(c) for c in curves])
    if args.json:
        print(json.dumps(res, default=float))
        return 0
    print("stress (Pa)   shear rate (1/s)   eta_app (Pa s)   flows")
    for s, r, e, st in zip(res["stress"], res["shear_rate"], res["eta_apparent"], res["state"]):
        verdict = {"flowing": "yes", "solid": "no"}.get(st, "unresolved (noise)")
        print(f"{s:<13.4g} {r:<18.4g} {'-' if e is None else f'{e:.4g}':<16} {verdict}")
    lo, hi = res["yield_stress"]
    print(f"Newtonian viscosity of the viscous terms: {res['eta_expected']:.4g} Pa s; "
          f"yield stress in [{lo:g}, {hi:g}] Pa" + ("" if res["monotone"] else " (not monotone: noisy)"))
    if res["unresolved"]:
        print(f"unresolved at {', '.join(f'{s:g}' for s in res['unresolved'])} Pa: the mean mode is within "
              f"{RESOLUTION_K:g} standard errors of the flowing threshold; run longer (--set t_end=...) or on a "
              "larger box (--set n=...)")
    if args.out:
        print(f"table and figure in {args.out}")
    if png:
        print(f"comparison figure: {png}")
    return 0


def curve_label(curve: dict) -> str:
    """A legend label for a :func:`flow_curve` result from its parameters (model, α1, c0, D)."""
    p = curve.get("params", {})
    if p.get("alpha1", 1.0) == 0:
        return f"SPH only (alpha1 = 0, c0 = {p.get('c0', float('nan')):g} m/s)"
    return (f"{p.get('wetting_model', '?')}: c0 = {p.get('c0', float('nan')):g} m/s, "
            f"D = {p.get('pair_D', float('nan')):g}")


def register_cli(subparsers) -> None:
    """Add ``sphlab rheology`` to the CLI."""
    q = subparsers.add_parser("rheology", help="flow curve of the model's liquid (Kolmogorov flow): yield stress",
                              description="Run the kolmogorov scene at several shear-stress amplitudes and report "
                                          "shear rates, apparent viscosities and the yield-stress bracket; scene "
                                          "parameters: `sphlab list kolmogorov`")
    q.add_argument("--stresses", nargs="+", required=True, metavar="PA",
                   help="shear-stress amplitudes (Pa), space- or comma-separated")
    q.add_argument("--out", metavar="DIR", help="write the table (JSON) and the figure (PNG) here")
    q.add_argument("--json", action="store_true", help="print one JSON object")
    q.add_argument("--set", action="append", metavar="NAME=VALUE", help="a kolmogorov scene parameter; repeatable")
    q.add_argument("--compare", nargs="+", metavar="JSON",
                   help="also draw these earlier flow_curve.json results in DIR/flow_curve_compare.png (needs --out)")
    q.add_argument("--progress", action="store_true", help="show progress bars")
    q.set_defaults(func=_cmd)
