"""What the smooth wall saves: time per step of the sessile drop, particle wall against PlanarWall.

    python benchmarks/wall_model.py [--rounds 5] [--steps 200] [--area 0.6e-6] [--models standard,fluid]

For each wetting model and wall model the sessile scene (α1, α2 of Table 1) is
built once and advanced ``--steps`` steps per round after a warm-up; the
rounds run round-robin over the cases so that machine noise hits all of them
alike. Prints the median ms per step, its spread (min–max over rounds), the
ratio smooth/particles and the number of fluid–solid candidate pairs each
case searches (0 with the smooth wall unless η* > 0).
"""
from __future__ import annotations

import argparse
import statistics
import time

from sphlab.scenes.sessile import Sessile


def _case(model: str, wall: str, area: float):
    sc = Sessile(wetting_model=model, wall_model=wall, area=area, measure_start=1.0, t_end=2.0)
    solver = sc.build()
    solver.run(n_steps=20)                      # warm-up: compile, first neighbour build
    return solver


def _fs_pairs(solver) -> int:
    fs = solver.ctx.pairs.get("fs") if "fs" in solver.neighbours.groups else None
    return 0 if fs is None else len(fs)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--area", type=float, default=0.6e-6, help="drop area (m^2)")
    ap.add_argument("--models", default="standard,fluid", help="comma-separated wetting models")
    a = ap.parse_args(argv)
    cases = {(m, w): _case(m, w, a.area) for m in a.models.split(",") for w in ("particles", "smooth")}
    times = {k: [] for k in cases}
    for _ in range(a.rounds):
        for k, s in cases.items():
            t0 = time.perf_counter()
            s.run(n_steps=a.steps)
            times[k].append(1e3 * (time.perf_counter() - t0) / a.steps)
    print(f"sessile drop {a.area:g} m^2, {a.steps} steps x {a.rounds} rounds (median, min-max ms/step)")
    print(f"{'model':9s} {'wall':10s} {'particles':>9s} {'fs pairs':>9s} {'ms/step':>8s} {'range':>13s} {'ratio':>6s}")
    for m in a.models.split(","):
        base = statistics.median(times[(m, "particles")])
        for w in ("particles", "smooth"):
            s = cases[(m, w)]
            t = times[(m, w)]
            med = statistics.median(t)
            print(f"{m:9s} {w:10s} {s.particles.n:9d} {_fs_pairs(s):9d} {med:8.3f} "
                  f"{min(t):6.3f}-{max(t):6.3f} {med / base:6.2f}")


if __name__ == "__main__":
    main()
