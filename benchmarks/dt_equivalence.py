"""Does a larger time step give the same static contact angles?

Runs the CI-sized sessile drop (:data:`sphlab.studies.calibrate.SESSILE_PRESET`:
0.6 mm², L0 = 25 µm, h = 3 L0, α2 = 5.69e-4 J, 3 ms, angles averaged over
2.5–3 ms) from both starts (semicircle and flat rectangle) and several
jitter seeds, with

* the paper's fixed Δt = 4.15e-7 s,
* the adaptive controller (``dt = 0``, the presets' default),
* fixed Δt values above the controller's step (up to the ≈ 2.5e-6 s found
  stable by ``benchmarks/stable_dt.py``),

and prints per Δt the mean angle and its scatter (standard deviation over
starts × seeds), the shift from the paper-Δt mean in units of that scatter,
the number of steps and the wall time. A Δt "gives the same angles" when
every shift is within the scatter (|shift| ≤ 1σ of the paper-Δt runs).

Run: ``python benchmarks/dt_equivalence.py [--seeds 1 2 3] [--dt 4.15e-7 0 2e-6 2.5e-6] [--safety 1 1.5]
[--json out.json]`` (``--safety``: factors on the adaptive step tried for the ``dt = 0`` entry)
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from sphlab.studies.calibrate import SESSILE_PRESET
from sphlab.errors import SimulationDiverged
from sphlab.scenes.sessile import Sessile


def one(dt: float, start: str, seed: int, safety: float = 1.0) -> dict:
    sc = Sessile(**{**SESSILE_PRESET, "start": start, "seed": seed, "dt": dt, "dt_safety": safety})
    solver = sc.build()
    t0 = time.perf_counter()
    try:
        solver.run(t_end=sc.p.t_end, callbacks=sc.observers(solver))
    except SimulationDiverged as e:
        return {"dt": dt, "start": start, "seed": seed, "angle": float("nan"), "error": str(e).splitlines()[0]}
    m = sc.measure(solver)
    return {"dt": dt, "safety": safety, "start": start, "seed": seed, "angle": float(m["angle"]),
            "steps": solver.step_count, "wall_s": time.perf_counter() - t0,
            "mean_dt": sc.p.t_end / max(solver.step_count, 1)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--dt", type=float, nargs="+", default=[4.15e-7, 0.0, 2.0e-6, 2.5e-6])
    ap.add_argument("--safety", type=float, nargs="+", default=[1.0],
                    help="safety factors of the adaptive controller tried for each dt = 0 entry")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    cases = [(dt, sf) for dt in args.dt for sf in (args.safety if dt == 0 else [1.0])]
    rows = []
    for dt, sf in cases:
        for start in ("semicircle", "rectangle"):
            for seed in args.seeds:
                r = one(dt, start, seed, sf)
                rows.append(r)
                print(f"  dt={dt:g} safety={sf:g} {start:<10} seed={seed}: "
                      + (f"{r['angle']:.1f} deg in {r['wall_s']:.0f} s ({r['steps']} steps)"
                         if "error" not in r else r["error"]), file=sys.stderr, flush=True)
    ref = np.array([r["angle"] for r in rows if (r["dt"], r["safety"]) == cases[0]])
    sigma = float(np.std(ref, ddof=1)) if ref.size > 1 else float("nan")
    print(f"sessile drop {SESSILE_PRESET['area']:g} m^2, alpha2 = {Sessile().p.alpha2:g} J; "
          f"{len(args.seeds)} seeds x 2 starts per dt; reference dt = {args.dt[0]:g} s")
    print(f"{'dt (s)':>11}{'mean dt':>10}{'steps':>8}{'angle':>9}{'sd':>6}{'semi':>7}{'rect':>7}"
          f"{'shift/sd_ref':>14}{'wall s':>8}")
    for dt, sf in cases:
        sel = [r for r in rows if (r["dt"], r["safety"]) == (dt, sf)]
        a = np.array([r["angle"] for r in sel])
        ok = np.isfinite(a)
        semi = np.nanmean([r["angle"] for r in sel if r["start"] == "semicircle"])
        rect = np.nanmean([r["angle"] for r in sel if r["start"] == "rectangle"])
        mean = float(np.mean(a[ok])) if ok.any() else float("nan")
        steps = np.median([r.get("steps", 0) for r in sel])
        mdt = np.median([r.get("mean_dt", np.nan) for r in sel])
        wall = np.median([r.get("wall_s", np.nan) for r in sel])
        label = f"adapt x{sf:g}" if dt == 0 else f"{dt:g}"
        print(f"{label:>11}{mdt:>10.3g}{steps:>8.0f}{mean:>9.2f}{np.std(a[ok], ddof=1) if ok.sum() > 1 else np.nan:>6.2f}"
              f"{semi:>7.1f}{rect:>7.1f}{(mean - ref.mean()) / sigma:>14.2f}{wall:>8.0f}"
              + ("" if ok.all() else f"  ({(~ok).sum()} diverged)"))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
