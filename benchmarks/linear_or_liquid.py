"""Linear γ(α1) or a liquid: the wetting model's trade-off along the sound speed (docs/model.md §4).

For each configuration (droplet/kolmogorov parameters, e.g. ``c0=3,pair_D=0.0252,jitter=0.1``; ``""`` is
the standard model) the script measures

* γ(α1) over the paper's seven α1 (2e-5 … 5.5e-4 J) on 1.6 mm drops (R ≈ 35 L0; damped from t = 0, which
  the stiff c0 = 3 m/s pair force needs, window 0.65–0.9 ms) and the linear fit's k, b and R² (the
  criterion: R² ≥ 0.99);
* whether it is a liquid: the 30 × 30 square relaxing undamped for 0.8 ms (circularity, boundary spread in
  L0; the criterion: ≥ 0.97 and < 1.5 L0) and the yield stress bracketed on the ladder of
  ``yield_stress.py`` (Kolmogorov flow, 24 L0 box), with its figure of merit τ_lo·R/γ for the paper's
  sessile drop (R = 1.26 mm);

and prints one row per configuration; ``--seeds 1,2,3`` runs every drop and square once per seed of the
initial disorder (γ and R² of the ensemble mean, the worst seed's square, each seed's own figures listed).
``--out DIR`` also writes ``linear_or_liquid.json`` and
``linear_or_liquid.png`` (R² and the square's spread against c0)::

    python benchmarks/linear_or_liquid.py "c0=3,pair_D=0.0252,jitter=0.1" "c0=8" "" --out runs/lol
"""
from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from _rows import replot, save  # noqa: E402
from yield_stress import DROPLET_KEYS, R_PAPER, bracket, parse  # noqa: E402

from sphlab.studies.calibrate import (LINEARITY_PRESET, PAPER_ALPHA1, SQUARE_PRESET, run_scene,  # noqa: E402
                              calibrate_surface_tension)
from sphlab.errors import SimulationDiverged  # noqa: E402
from sphlab.scenes import get_scene  # noqa: E402
from sphlab.validation import split_list  # noqa: E402

ALPHAS = PAPER_ALPHA1
#: droplet parameters a configuration may name that the kolmogorov box has not
DROPLET_ONLY = ("c0_rule", "alpha1_ref")


def measure(cfg: str, seeds=None) -> dict:
    """One configuration's row (see the module docstring); with ``seeds`` every drop and square once per seed."""
    t0 = time.perf_counter()
    # the droplet's own keys (the sound-speed rule) are no kolmogorov parameters: the yield stress is the
    # alpha1_ref liquid's, which the rule leaves unchanged
    items = split_list(cfg)
    own = [a for a in items if a.split("=", 1)[0].strip() in DROPLET_ONLY]
    p = parse(",".join(a for a in items if a not in own))
    drop = {**{k: v for k, v in p.items() if k in DROPLET_KEYS},
            **get_scene("droplet").parse_assignments(own)}
    cal = calibrate_surface_tension(ALPHAS, plot=False, seeds=seeds, **LINEARITY_PRESET, **drop)
    squares = [run_scene("droplet", {**SQUARE_PRESET, **drop, **({} if sd is None else {"seed": sd})})
               for sd in (seeds or [None])]
    lo, hi, seen = bracket(p)
    g = cal["gamma"][ALPHAS.index(5.42e-4)]
    resolved = get_scene("droplet")(**drop).p
    row = {"config": cfg, "c0": resolved.c0, "pair_D": resolved.pair_D,
           "params": {k: float(v) if isinstance(v, (int, float)) else v for k, v in drop.items()},
           "alpha1": list(ALPHAS), "gamma": cal["gamma"], "gamma_sem": cal["gamma_sem"], "fit": cal["fit"],
           "gamma_nominal": g, "square_circularity": min(q["circularity"] for q in squares),
           "square_spread_L0": max(q["spread_L0"] for q in squares),
           "yield_lo": lo, "yield_hi": hi, "ladder": {str(k): v for k, v in seen.items()},
           "merit": lo * R_PAPER / g, "seconds": time.perf_counter() - t0}
    if seeds:
        row.update({"seeds": list(seeds), "gamma_seeds": cal["gamma_seeds"],
                    "r2_seeds": [f["r2"] for f in cal["fit_seeds"]],
                    "square_spread_seeds": [q["spread_L0"] for q in squares],
                    "square_circularity_seeds": [q["circularity"] for q in squares]})
    return row


def _offsets(rows: list, values: list) -> list:
    """Label offsets (points): among the points sharing a c0 the highest is labelled above, the others below."""
    out = []
    for r, v in zip(rows, values):
        rank = sum(1 for q, w in zip(rows, values) if q["c0"] == r["c0"] and w > v)
        out.append(3 - 11 * rank)
    return out


def plot(rows: list, path: str) -> str:
    """R² of γ(α1) and the square's boundary spread against c0: the two criteria pull c0 apart."""
    from sphlab._mpl import pyplot
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.0, 3.6))
    r2 = [r["fit"]["r2"] for r in rows]
    spread = [r["square_spread_L0"] for r in rows]
    for r, y1, y2, d1, d2 in zip(rows, r2, spread, _offsets(rows, r2), _offsets(rows, spread)):
        c0 = r["c0"]
        lab = f"D = {r['pair_D']:g}" + (f", {r['config']}" if "wetting_model" in r["config"] or "c0_rule" in
                                         r["config"] else "")
        a1.plot(c0, y1, "o", color="tab:blue")
        a1.annotate(lab, (c0, y1), textcoords="offset points", xytext=(5, d1), fontsize=7)
        a2.plot(c0, y2, "o", color="tab:red")
        a2.annotate(f"D = {r['pair_D']:g}: τy {r['yield_lo']:g}–{r['yield_hi']:g} Pa", (c0, y2),
                    textcoords="offset points", xytext=(5, d2), fontsize=7)
    a1.axhline(0.99, color="k", ls="--", lw=0.8)
    a2.axhline(1.5, color="k", ls="--", lw=0.8)
    for a in (a1, a2):
        a.set_xscale("log")
        a.minorticks_off()
        a.set_xlabel("artificial sound speed c0 (m/s)")
        a.set_xticks([3, 5, 8, 12.5, 20], ["3", "5", "8", "12.5", "20"])
    a1.set_ylabel(r"$R^2$ of $\gamma = k\alpha_1 + b$ (7 drops)")
    a2.set_ylabel(r"30 × 30 square: boundary spread ($L_0$)")
    a1.set_title("linear γ(α1): R² ≥ 0.99 above the line", fontsize=9)
    a2.set_title("a liquid: spread < 1.5 L0 below the line", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="*", help='comma-separated NAME=VALUE lists; "" is the standard model')
    ap.add_argument("--out", help="directory for linear_or_liquid.json and .png")
    ap.add_argument("--replot", metavar="JSON", help="only redraw the figure of an earlier run's "
                    "linear_or_liquid.json (into --out, or beside it)")
    ap.add_argument("--seeds", help="comma-separated seeds of the initial disorder: every drop and square once "
                    "per seed; gamma and its fit are the ensemble mean's, the square's figures the worst seed's, "
                    "and each seed's own R^2 and spread are listed")
    args = ap.parse_args(argv)
    seeds = None if args.seeds is None else [int(t) for t in split_list(args.seeds)]
    if args.replot:
        print("figure:", replot(args.replot, args.out, plot, "linear_or_liquid.png"))
        return 0
    if not args.configs:
        ap.error("give at least one configuration (or --replot JSON)")
    print(f"{'configuration':34s} {'gamma(5.42e-4)':>14s} {'k (N/mJ)':>9s} {'b (N/m)':>8s} {'R2':>7s} "
          f"{'circ':>6s} {'spread':>7s} {'yield (Pa)':>12s} {'tau R/g':>8s} {'s':>5s}")
    rows = []
    for cfg in args.configs:
        try:
            r = measure(cfg, seeds)
        except SimulationDiverged as exc:          # a configuration too stiff to start: say so, go on
            print(f"{cfg or '(standard)':34s} diverged: {str(exc).split(';')[0]}", flush=True)
            continue
        rows.append(r)
        ys = f"[{r['yield_lo']:g}, {r['yield_hi']:g}]"
        print(f"{cfg or '(standard)':34s} {r['gamma_nominal']:14.4f} {r['fit']['k']:9.1f} {r['fit']['b']:8.4f} "
              f"{r['fit']['r2']:7.4f} {r['square_circularity']:6.3f} {r['square_spread_L0']:7.2f} "
              f"{ys:>12s} {r['merit']:8.3f} {r['seconds']:5.0f}", flush=True)
        if seeds:
            print(f"{'':34s} seeds {seeds}: gamma(5.42e-4) "
                  + ", ".join(f"{g[ALPHAS.index(5.42e-4)]:.4f}" for g in r["gamma_seeds"])
                  + "; R2 " + ", ".join(f"{v:.4f}" for v in r["r2_seeds"])
                  + "; spread " + ", ".join(f"{v:.2f}" for v in r["square_spread_seeds"]), flush=True)
    if args.out and rows:
        print("figure:", save(rows, args.out, plot, "linear_or_liquid"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
