"""Does thermal agitation free the pinned paper-size sessile drop? (a lever tried for docs/model.md §6)

    python benchmarks/sessile_anneal.py [--vth 0.2] [--kappa 2e3] [--t-anneal 3e-3] [--t-end 7e-3]
                                        [--hold] [--starts semicircle,rectangle]

The 2.5 mm² drop at L0 = 25 µm pins on both sides of its equilibrium (84.7°
from a semicircle, 53.8° from a flat rectangle). This script adds, for the
first ``--t-anneal`` seconds, a Langevin thermostat to the liquid — a
friction −κ v and a random acceleration of variance 2κ v_th²(t)/Δt per
component, v_th ramped linearly to 0 — and then lets the drop settle; the
angle is averaged over the last millisecond. With ``--hold`` v_th stays
constant while the thermostat is on (with ``--t-anneal`` = ``--t-end`` the
angle is then measured in the agitated, "warm" liquid). The starts run one
after the other (≈ 150 s each with numba on this machine). The thermostat is
an experiment device, not part of sphlab's model.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from sphlab.forces.base import Force
from sphlab.scenes.sessile import Sessile


class LangevinAgitation(Force):
    """``a_i += −κ v_i + sqrt(2κ v_th(t)²/Δt) ξ_i`` for t < t_end, v_th(t) = v_th (1 − t/t_end) (or v_th: hold)."""

    groups = ()

    def __init__(self, kappa: float, v_th: float, t_end: float, seed: int = 0, hold: bool = False) -> None:
        self.kappa, self.v_th, self.t_end, self.hold = kappa, v_th, t_end, hold
        self.rng = np.random.default_rng(seed)
        self.solver = None                      # for the step's Δt

    @property
    def active(self) -> bool:
        return self.kappa > 0

    def accelerate(self, ctx, acc):
        if ctx.t >= self.t_end:
            return
        f = ctx.fluid
        v = ctx.particles.v[f]
        acc[f] -= self.kappa * v
        dt = self.solver.dt if self.solver is not None and np.isfinite(self.solver.dt) else None
        if dt:
            vth = self.v_th if self.hold else self.v_th * (1.0 - ctx.t / self.t_end)
            acc[f] += np.sqrt(2.0 * self.kappa * vth ** 2 / dt) * self.rng.standard_normal(v.shape)

    def timestep_limit(self, ctx):
        return 0.5 / self.kappa


def run(start: str, args) -> dict:
    class Annealed(Sessile):
        def forces(self):
            self.agitation = LangevinAgitation(args.kappa, args.vth, args.t_anneal, hold=args.hold)
            return super().forces() + [self.agitation]

        def build(self):
            s = super().build()
            self.agitation.solver = s
            return s

    extra = {"aspect": 4.0} if start == "rectangle" else {}
    sc = Annealed(start=start, measure_start=args.t_end - 1e-3, t_end=args.t_end, **extra)
    t0 = time.perf_counter()
    r = sc.run()
    m = r.measured
    return {"start": start, "angle": m["angle"], "angle_std": m["angle_std"], "base_L0": m["base_width"] / sc.p.L0,
            "cap_angle": m["cap_angle"], "wall_seconds": time.perf_counter() - t0}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vth", type=float, default=0.2, help="initial thermal speed (m/s)")
    ap.add_argument("--kappa", type=float, default=2e3, help="thermostat friction (1/s)")
    ap.add_argument("--t-anneal", type=float, default=3e-3, help="thermostat on for this long (s)")
    ap.add_argument("--t-end", type=float, default=7e-3, help="simulated time (s)")
    ap.add_argument("--hold", action="store_true", help="constant thermal speed while on (no ramp)")
    ap.add_argument("--starts", default="semicircle,rectangle", help="start shapes to run, comma-separated")
    args = ap.parse_args(argv)
    out = [run(s, args) for s in args.starts.split(",")]
    print(json.dumps({"vth": args.vth, "kappa": args.kappa, "t_anneal": args.t_anneal, "hold": args.hold,
                      "runs": out}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
