"""``sphlab dca``: every table and figure of a capillary sweep written to one folder, and printed."""
from __future__ import annotations

import os
import warnings

import numpy as np

from ..._json import dumps
from ...errors import ParameterError
from ...validation import check_choice
from .analysis import collapse_groups, ensemble_table, eta_star_trend, fit_table, force_balance, load_records, \
    samples, summary_table, unfitted_notes, unsteady_runs
from .figures import _close, fig_ab_vs_eta_star, fig_collapse, fig_correlations, fig_force_balance, \
    fig_power_law_density, fig_theta_vs_ca


def analyse(sweep_dir: str, out_dir: str | None = None, reference: str = "pooled") -> dict:
    """Tables and figures of a capillary sweep; returns the tables.

    ``reference`` chooses the θs of the fit table (:func:`fit_table`), of the θ–Ca figure, of the power-law
    density figures and of the collapse figures; the correlation figure uses the pooled θs. Runs that are not
    steady are left out of every table and figure but ``unsteady`` (:func:`unsteady_runs`); ``notes``
    (:func:`unfitted_notes`) names each direction and η* with no steady run.
    """
    check_choice("reference", reference, ("pooled", "start"))
    records = load_records(sweep_dir)
    cases, unsteady = samples(records), unsteady_runs(records)
    if not cases:
        raise ParameterError(f"no capillary cases with steady samples in {sweep_dir}"
                             + (f" ({len(unsteady)} runs not steady: their angle drifts over the window; run them "
                                "longer (travel) or loosen steady_tol)" if unsteady else ""))
    if reference == "pooled":               # one θs per direction and bulk viscosity (_theta_s_of)
        for direction, eta in sorted({(c.direction, c.eta) for c in cases}):
            starts = {c.start_key for c in cases if c.direction == direction and c.eta == eta
                      and c.start == "quasi_static" and np.isfinite(c.theta_start)}
            angles = [k[1] for k in starts]
            if len(starts) > 1:
                warnings.warn(f"{sweep_dir}: the {direction} runs at eta = {eta:g} Pa s come from {len(starts)} "
                              f"different static starts "
                              f"({min(angles):.1f}-{max(angles):.1f} deg); with one pooled theta_s their spread is "
                              f"fitted as rate dependence: use reference='start' (sphlab dca --reference start)",
                              stacklevel=2)
    out_dir = out_dir or sweep_dir
    os.makedirs(out_dir, exist_ok=True)
    rows = fit_table(cases, reference=reference, unsteady=unsteady)
    table = summary_table(cases)
    _close(fig_theta_vs_ca(cases, os.path.join(out_dir, "theta_vs_ca.png"), reference=reference))
    for r in rows:
        if r["eta_star"] > 0 and r["A"] is not None:        # a row without a fit (one steady speed) has no law to draw
            _close(fig_power_law_density(cases, r["direction"], r["eta_star"],
                                         os.path.join(out_dir, f"powerlaw_{r['direction']}_{r['eta_star']:g}.png"),
                                         reference=reference))
    _close(fig_ab_vs_eta_star(rows, os.path.join(out_dir, "A_B_vs_eta_star.png")))
    _close(fig_correlations(cases, sorted({c.eta_star for c in cases if c.eta_star > 0}),
                            os.path.join(out_dir, "correlations.png")))
    groups = collapse_groups(cases)
    for ratio in groups:
        _close(fig_collapse(cases, ratio, path=os.path.join(out_dir, f"collapse_ratio_{ratio:g}.png"),
                            reference=reference))
    balance = force_balance(cases)
    if balance:
        _close(fig_force_balance(balance, os.path.join(out_dir, "force_balance.png")))
    trend = {d: t for d in ("advance", "recede") if (t := eta_star_trend(rows, d))}
    result = {"cases": table, "unsteady": unsteady, "fits": rows, "notes": unfitted_notes(rows, unsteady),
              "reference": reference,
              **({"ensemble": ensemble_table(cases)} if reference == "start" else {}),
              **({"eta_star_trend": trend} if trend else {}),
              "collapse_groups": {f"{r:g}": e for r, e in groups.items()}, "force_balance": balance}
    with open(os.path.join(out_dir, "dca_analysis.json"), "w") as fh:
        fh.write(dumps(result, indent=1))
    return result


def _cell(v, fmt: str, width: int) -> str:
    """``v`` formatted, or a dash of the column's width where it is missing (None or NaN)."""
    return f"{'-':>{width}}" if v is None or v != v else format(v, fmt)


def _pm(r: dict, key: str, scale: float = 1.0) -> str:
    """``r[key] ± r[key_se]`` (times ``scale``), or a dash."""
    if r.get(key) is None:
        return f"{'-':>15}"
    return f"{scale * r[key]:7.3f} ± {scale * r[key + '_se']:.3f}"


def report_lines(res: dict) -> list[str]:
    """The text report of :func:`analyse`'s result: the runs, the ensemble, the fits and the notes."""
    mn = lambda r, k: _cell(None if r.get(k) is None else 1e3 * r[k], ">8.2f", 8)  # noqa: E731 - mN/m cells
    win = {True: "steady", False: "NOT STEADY", None: "-"}
    out = [f"{'direction':<9} {'eta*':>8} {'speed':>9} {'Ca':>10} {'theta':>7} {'start':>7} {'seed':>4}"
           f"  {'window':<8} {'Fvis/wall':>10} {'contact':>8} {'Young':>8} (mN/m) {'slip':>8} (m/s)"]
    for r in res["cases"]:
        sl = r.get("wall_slip")
        if sl is None and r["eta_star"] > 0:               # older records: the F_vis-weighted slip only
            sl = r.get("fvis_slip")
        out.append(f"{r['direction']:<9} {r['eta_star']:>8.4g} {r['speed']:>9.3g} {r['Ca']:>10.3g} "
                   f"{r['theta']:>7.2f} {_cell(r.get('theta_start'), '>7.2f', 7)} {_cell(r.get('seed'), '>4d', 4)}"
                   f"  {win[r['steady']]:<8} {mn(r, 'fvis_wall'):>10} {mn(r, 'fvis_contact')} "
                   f"{mn(r, 'young_imbalance')}        {_cell(sl, '>8.4f', 8)}")
    for u in res["unsteady"]:
        num = lambda k, f: "-" if u.get(k) is None else format(u[k], f)  # noqa: E731
        out.append(f"{u['direction']!s:<9} {num('eta_star', '>8.4g'):>8} {num('speed', '>9.3g'):>9} {'-':>10} "
                   f"{'-':>7} {'-':>7} {_cell(u.get('seed'), '>4d', 4)}  NOT STEADY: the angle drifts by "
                   f"{num('theta_drift', '+.3g')} deg over the window (noise {num('theta_noise', '.2g')} deg): "
                   "left out of the fits")
    if res.get("ensemble"):
        out.append(f"{'direction':<9} {'eta*':>8} {'speed':>9} {'Ca':>10} {'theta-theta_s':>14} {'runs':>5}"
                   f" {'paired vs eta*=0':>17} {'slip/speed':>15} {'Young':>15} {'contact':>15} (mN/m)")
        for r in res["ensemble"]:
            pr = f"{r['paired']:+7.2f} ± {r['paired_se']:.2f}" if r["paired"] is not None else "-"
            out.append(f"{r['direction']:<9} {r['eta_star']:>8.4g} {r['speed']:>9.3g} {r['Ca']:>10.3g} "
                       f"{r['dtheta']:+7.2f} ± {r['dtheta_se']:.2f} {r['runs']:>5} {pr:>17} "
                       f"{_pm(r, 'slip_ratio'):>15} {_pm(r, 'young_imbalance', 1e3):>15} "
                       f"{_pm(r, 'fvis_contact', 1e3):>15}")
    for r in res["fits"]:
        fit = (f"A={r['A']:.3g}±{r['A_err']:.2g} B={r['B']:.3f}±{r['B_err']:.3f} (n={r['n']})"
               if r["A"] is not None else "no power-law fit")
        if r["note"]:
            fit = r["note"]
        elif r["unsteady"]:
            fit += f" ({r['unsteady']} run{'s' if r['unsteady'] != 1 else ''} not steady left out)"
        if r.get("A_case") is not None:
            fit += (f"; per run: A={r['A_case']:.3g}±{r['A_case_err']:.2g} "
                    f"B={r['B_case']:.3f}±{r['B_case_err']:.3f} (n={r['n_case']})")
        if r.get("B_case_start_err") is not None or r.get("B_start_err") is not None:
            err = lambda v: "-" if v is None else f"±{v:.3f}"  # noqa: E731
            fit += (f"; resampling the {r['starts']} starts: B {err(r['B_start_err'])} per sample, "
                    f"{err(r['B_case_start_err'])} per run")
        out.append(f"{r['direction']} eta*={r['eta_star']:g}: theta_s={r['theta_s']:.2f} ({r['theta_s_method']}); "
                   f"span {r['span']:+.1f} deg, max |theta - theta_s| {r['max_dev']:.1f} deg; {fit}")
        if r.get("span_starts") is not None:
            spans = ", ".join(f"{v:+.1f}" for v in r["span_starts"])
            out.append(f"    per start: span {spans} deg; mean over starts: max |theta - theta_s| "
                       f"{r['max_dev_mean']:.1f} deg; {r['runs_beyond_4']} of {r['runs']} runs > 4 deg from "
                       "their start")
    out += list(res["notes"])
    for direction, t in res.get("eta_star_trend", {}).items():
        for key, v in t.items():
            out.append(f"{direction}: {key} against eta* over {v['eta_stars']} values: slope {v['slope']:.3g} ± "
                       f"{v['slope_err']:.2g} per Pa s ({v['sigma']:+.1f} sigma), Spearman {v['spearman']:+.2f} "
                       f"(p = {v['spearman_p']:.3f})")
    return out


def register_cli(sub) -> None:
    p = sub.add_parser("dca", help="analyse a capillary sweep: quasi-static angles, power-law fits, figures")
    p.add_argument("sweep_dir", help="directory of a `sphlab sweep capillary` run")
    p.add_argument("--out", metavar="DIR", help="where tables and PNGs go (default: the sweep directory)")
    p.add_argument("--json", action="store_true", help="print the tables as JSON")
    p.add_argument("--reference", choices=("pooled", "start"), default="pooled",
                   help="theta_s of the fits: one per direction (pooled, default) or each run's own static start "
                        "(start: for runs from several realizations of the start, e.g. --set seed=N sweeps)")

    def run(args):
        res = analyse(args.sweep_dir, args.out, reference=args.reference)
        print(dumps(res) if args.json else "\n".join(report_lines(res)))
        return 0
    p.set_defaults(func=run)
