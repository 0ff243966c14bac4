"""How far the first liquid layer sits from the wall particles, against F_vis's reach (Eq. 19: r <= L0).

    python benchmarks/first_layer_gap.py [--set KEY=VALUE ...]

Builds the capillary scene's start state (cached like every run's) and prints, for the left and right walls
and the substrate, the median, minimum and maximum distance (in L0) from each liquid particle of the first
layer (those within 1.5 L0 of a wall particle) to its nearest wall particle, and how many are within L0 —
the particles Eq. 19 acts on.
"""
from __future__ import annotations

import argparse

import numpy as np
from scipy.spatial import cKDTree

from sphlab.scenes import get_scene


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="capillary scene parameter")
    args = ap.parse_args(argv)
    sc = get_scene("capillary").from_strings(args.set)
    P, L0 = sc.start_state(), sc.p.L0
    fluid = P.x[P.kind == 0]
    solid, normal = P.x[P.kind != 0], P.fields["normal"][P.kind != 0]
    print(f"{'wall':9s} {'median':>7s} {'min':>6s} {'max':>6s}  within L0 / first layer   (distances in L0)")
    for name, sel in (("left", normal[:, 0] > 0.5), ("right", normal[:, 0] < -0.5), ("substrate", normal[:, 1] > 0.5)):
        d = cKDTree(solid[sel]).query(fluid)[0] / L0
        first = d[d < 1.5]
        print(f"{name:9s} {np.median(first):7.3f} {first.min():6.3f} {first.max():6.3f}  {int((first <= 1.0).sum()):4d} / "
              f"{first.size}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
