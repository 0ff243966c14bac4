"""The 3D sessile drop over α2/α1 and both starts, with the angle for several excluded layers.

Each case runs the ``sessile3d`` scene (R = 8 L0, L0 = 25 µm) for ``--t-end``
seconds from a hemisphere or a box of the same volume and prints the scene's
windowed angle (its default: one liquid layer left out of the sphere fit),
the final-state angle for each ``--exclude`` value, the fitted sphere's base
radius and the drop's own contact radius (units of L0). This is the table of
``docs/model.md`` §6b.

Run: ``python benchmarks/sessile3d_scan.py [--ratios 0.4,0.45,0.5,0.55,0.6] [--t-end 4e-3] [--workers 2]``
"""
from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from sphlab.errors import ParameterError, SimulationDiverged


def one(ratio: float, start: str, t_end: float, excludes: tuple) -> dict:
    from sphlab.measure import sessile_contact_angle_3d
    from sphlab.scenes.sessile import surface_mask
    from sphlab.scenes.sessile3d import ALPHA1_3D, Sessile3D
    sc = Sessile3D(start=start, alpha2=ratio * ALPHA1_3D, t_end=t_end, measure_start=t_end - 5e-4)
    t0 = time.perf_counter()
    try:
        res = sc.run()
    except SimulationDiverged as e:
        return {"ratio": ratio, "start": start, "error": str(e).splitlines()[0][:90]}
    s = sc.solver
    L0 = sc.p.L0
    x = s.particles.x[: s.n_fluid]
    mask = surface_mask(x, L0, others=s.particles.x[s.n_fluid:])
    final = {}
    for ex in excludes:
        try:
            f = sessile_contact_angle_3d(x, L0, 0.0, exclude_layers=ex, surface_mask=mask)
            final[ex] = (f.angle, f.base_radius / L0)
        except ParameterError:
            final[ex] = (float("nan"), float("nan"))
    m = res.measured
    return {"ratio": ratio, "start": start, "angle": m["angle"], "angle_std": m["angle_std"],
            "contact_L0": m["contact_radius"] / L0, "final": final, "wall_s": time.perf_counter() - t0}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ratios", default="0.4,0.45,0.5,0.55,0.6", help="alpha2 / alpha1")
    ap.add_argument("--starts", default="hemisphere,box")
    ap.add_argument("--exclude", default="3,2,1", help="layers left out, final-state angles")
    ap.add_argument("--t-end", type=float, default=4e-3)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    ratios = [float(r) for r in args.ratios.split(",")]
    starts = args.starts.split(",")
    excludes = tuple(float(e) for e in args.exclude.split(","))
    jobs = [(r, s) for r in ratios for s in starts]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(one, [r for r, _ in jobs], [s for _, s in jobs], [args.t_end] * len(jobs),
                             [excludes] * len(jobs)))
    head = "".join(f"{f'ex={e:g}':>16}" for e in excludes)
    print(f"sessile3d, t_end = {args.t_end:g} s; window angle with the scene's one excluded layer; "
          f"final-state angle (sphere base radius in L0) per exclusion")
    print(f"{'a2/a1':>6}{'start':>12}{'window angle':>16}{'contact L0':>12}{head}{'wall s':>8}")
    for r in rows:
        if "error" in r:
            print(f"{r['ratio']:>6g}{r['start']:>12}  diverged: {r['error']}")
            continue
        cols = "".join(f"{a:>9.1f} ({b:>4.1f})" for a, b in (r["final"][e] for e in excludes))
        print(f"{r['ratio']:>6g}{r['start']:>12}{r['angle']:>10.1f} ± {r['angle_std']:>3.1f}{r['contact_L0']:>12.1f}"
              f"{cols}{r['wall_s']:>8.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
