"""What the smooth wall saves: time per step, particle wall against PlanarWall.

    python benchmarks/wall_model.py [--rounds 5] [--steps 200] [--area 0.6e-6] [--models standard,fluid]
    python benchmarks/wall_model.py --scene capillary [--rounds 5] [--steps 200] [--preset coarse] [--seed 2]

For each wetting model and wall model the sessile scene (α1, α2 of Table 1) is
built once and advanced ``--steps`` steps per round after a warm-up; the
rounds run round-robin over the cases so that machine noise hits all of them
alike. Prints the median ms per step, its spread (min–max over rounds), the
ratio smooth/particles and the number of fluid–solid candidate pairs each
case searches (0 with the smooth wall unless η* > 0).

``--scene capillary``: the capillary tube at 0.1 m/s from its static advancing start (cached per seed; the
first call relaxes it), lattice walls against ``coarse_smooth``'s smooth walls (α2 = 6.4e-4 J), each with
η* = 0 and Table 1's 0.003 Pa·s: with smooth walls and η* = 0 no fluid–solid pair is searched at all.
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


def _capillary(wall: str, eta_star: float, preset: str, seed: int):
    from sphlab.scenes import get_scene
    from sphlab.studies.capillary_protocol import PARAMETER_SETS
    extra = {"alpha2": PARAMETER_SETS["coarse_smooth"]["alpha2"]} if wall == "smooth" else {}   # its smooth-wall alpha2
    sc = get_scene("capillary")(preset=preset, wall_model=wall, eta_star=eta_star, speed=0.1, seed=seed,
                                direction="advance", ramp=5e-4, **extra)
    solver = sc.build()
    solver.run(n_steps=20)
    return solver


def _timed(cases: dict, rounds: int, steps: int) -> dict:
    times = {k: [] for k in cases}
    for _ in range(rounds):
        for k, s in cases.items():
            t0 = time.perf_counter()
            s.run(n_steps=steps)
            times[k].append(1e3 * (time.perf_counter() - t0) / steps)
    return times


def main_capillary(a) -> None:
    keys = [(w, e) for w in ("particles", "smooth") for e in (0.0, 0.003)]
    cases = {k: _capillary(*k, a.preset, a.seed) for k in keys}
    times = _timed(cases, a.rounds, a.steps)
    print(f"capillary tube, preset {a.preset}, seed {a.seed}, 0.1 m/s advancing, {a.steps} steps x {a.rounds} "
          f"rounds (median, min-max ms/step; ratio to the lattice walls at the same eta*)")
    print(f"{'wall':10s} {'eta*':>6s} {'particles':>9s} {'fs pairs':>9s} {'ms/step':>8s} {'range':>13s} {'ratio':>6s}")
    for w, e in keys:
        s, t = cases[(w, e)], times[(w, e)]
        med = statistics.median(t)
        print(f"{w:10s} {e:6g} {s.particles.n:9d} {_fs_pairs(s):9d} {med:8.3f} "
              f"{min(t):6.3f}-{max(t):6.3f} {med / statistics.median(times[('particles', e)]):6.2f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--area", type=float, default=0.6e-6, help="drop area (m^2)")
    ap.add_argument("--models", default="standard,fluid", help="comma-separated wetting models")
    ap.add_argument("--scene", choices=("sessile", "capillary"), default="sessile")
    ap.add_argument("--preset", default="coarse", help="capillary preset (--scene capillary)")
    ap.add_argument("--seed", type=int, default=2, help="capillary start's seed (--scene capillary)")
    a = ap.parse_args(argv)
    if a.scene == "capillary":
        return main_capillary(a)
    cases = {(m, w): _case(m, w, a.area) for m in a.models.split(",") for w in ("particles", "smooth")}
    times = _timed(cases, a.rounds, a.steps)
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
