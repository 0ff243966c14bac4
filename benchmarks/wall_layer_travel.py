"""How far the liquid next to the capillary walls travels against the rest of the column, per wall model.

    python benchmarks/wall_layer_travel.py [--time 3e-3] [--set KEY=VALUE ...]

From the relaxed meniscus (``start=relaxed``; the tiny preset at 20 mm/s without F_vis unless ``--set`` says
otherwise) the substrate moves for ``--time`` seconds; printed per wall model: the mean displacement of the
liquid within 2 L0 of either side wall and of the rest, in units of the substrate's. A wall that exerts no force
along itself (``smooth``) moves the column as a plug; a corrugated lattice (``particles``) holds its wall layer
back. ``tests/test_capillary.py`` asserts the same quantities.
"""
from __future__ import annotations

import argparse

from sphlab.scenes import get_scene


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--time", type=float, default=3e-3, help="moving time (s)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="capillary scene parameter")
    args = ap.parse_args(argv)
    base = {"preset": "tiny", "speed": 0.02, "eta_star": 0.0, "start": "relaxed"}
    print(f"{'wall_model':11s} {'wall layer':>10s} {'rest':>6s}   (displacement / substrate's)")
    for model in ("smooth", "particles"):
        cls = get_scene("capillary")
        sc = cls(**{**base, "wall_model": model, **cls.parse_assignments(args.set)})
        s = sc.build()
        P, nf = s.particles, s.n_fluid
        y0 = P.x[:nf, 1].copy()
        near = (P.x[:nf, 0] < 2 * sc.p.L0) | (P.x[:nf, 0] > sc.walls_x[1] - 2 * sc.p.L0)
        s.run(t_end=s.t + args.time)
        dy = (P.x[:nf, 1] - y0) / (sc.p.speed * args.time)
        print(f"{model:11s} {dy[near].mean():10.3f} {dy[~near].mean():6.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
