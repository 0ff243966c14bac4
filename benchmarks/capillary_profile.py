"""Velocity profile across the capillary tube: does the liquid slide along the walls?

    python benchmarks/capillary_profile.py [--eta-star 0 0.03] [--speed 0.02] [--time 0.03]

Runs the coarse receding tube for ``--time`` seconds of substrate motion,
then averages the liquid's vertical velocity over ten frames 0.5 ms apart,
in bins of 2 L0 across the tube, over the band between the 30th and 60th
height percentile of the liquid (away from substrate and meniscus), and
prints it in units of the substrate speed (−1: moving with the substrate).
Without the interfacial viscous force the pair forces make the wall
frictionless (paper Fig. 1b) and the profile is flat (a plug); F_vis brakes
the columns of particles next to the walls.
"""
from __future__ import annotations

import argparse
import json

import numpy as np

from sphlab.scenes import get_scene


def profile(eta_star: float, speed: float, duration: float) -> dict:
    sc = get_scene("capillary")(eta_star=eta_star, speed=speed, direction="recede", t_end=duration + 5e-3)
    s = sc.build()
    s.run(t_end=s.t + duration)
    W, L0 = sc.walls_x[1], sc.p.L0
    bins = np.arange(0.0, W + L0, 2 * L0)
    acc = np.zeros(len(bins) - 1)
    cnt = np.zeros(len(bins) - 1)
    for _ in range(10):
        s.run(t_end=s.t + 5e-4)
        P = s.particles
        x, v = P.x[:s.n_fluid], P.v[:s.n_fluid]
        y0, y1 = np.percentile(x[:, 1], [30, 60])
        band = (x[:, 1] > y0) & (x[:, 1] < y1)
        k = np.digitize(x[band, 0], bins) - 1
        ok = (k >= 0) & (k < acc.size)
        np.add.at(acc, k[ok], v[band][ok, 1])
        np.add.at(cnt, k[ok], 1)
    prof = acc / np.maximum(cnt, 1) / speed
    return {"eta_star": eta_star, "eta_star_applied": sc.eta_star_applied, "speed": speed,
            "bin_centres_mm": [round(float(c) * 1e3, 3) for c in 0.5 * (bins[1:] + bins[:-1])],
            "vy_over_U": [round(float(p), 3) for p in prof],
            "wall_bins_mean": round(float(0.5 * (prof[0] + prof[-1])), 3),
            "inner_mean": round(float(prof[1:-1].mean()), 3), "inner_std": round(float(prof[1:-1].std()), 3)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--eta-star", type=float, nargs="+", default=[0.0, 0.03])
    ap.add_argument("--speed", type=float, default=0.02)
    ap.add_argument("--time", type=float, default=0.03)
    args = ap.parse_args(argv)
    print(json.dumps([profile(e, args.speed, args.time) for e in args.eta_star], indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
