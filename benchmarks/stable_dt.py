"""Largest stable fixed Δt of the paper's model in sphlab.

For each case a scene is built with a fixed time step Δt and run for the
same simulated time; a run is *stable* when no divergence check fires:
finite state, 0.05 < ρ/ρ0 < 5, no liquid inside a solid, |v| < 5 c0 (the
Mach limit is widened from 1 to 5: the jittered start of a pair-force liquid
at c = 3 m/s briefly exceeds c, which is a start-up transient, not the
numerical instability measured here; the largest Mach number reached is
printed). The cases:

``droplet``
    the 2D square drop in vacuum (pairwise force α1 = 5.42e-4 J, L0 = 25 µm,
    h = 3 L0, Gaussian kernel, AV α = 1), sphlab's wetting-model constants,
    with the paper's c = 3 m/s and with the model's default c0;
``capillary``
    the paper-resolution tube with every force (pairwise α1/α2, Monaghan–
    Kajtar wall repulsion, interfacial viscosity, gravity, AV), c = 3 m/s,
    the substrate moving at 10 mm/s, started from the jittered lattice with
    the scene's relaxation damping over the first half of the run.

Printed: Δt, stable or the step it failed at, and the time-step limits the
controller computes at the start (CFL, force, pair stiffness …).

Run: ``python benchmarks/stable_dt.py [--t-sim 1e-3] [--case droplet] [--dt 4.15e-7 1e-6 ...]``
"""
from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np

from sphlab.errors import SimulationDiverged
from sphlab.scenes import get_scene

DT_DEFAULT = (4.15e-7, 1.0e-6, 1.5e-6, 2.0e-6, 2.5e-6, 3.0e-6, 4.0e-6)


def cases(which):
    out = []
    if which in (None, "droplet"):
        D = get_scene("droplet")
        c0_model = D.param_table()["c0"].default
        for c0 in sorted({3.0, c0_model}):
            out.append((f"droplet c0={c0:g}", D, {"c0": c0, "damping": 0.0}))
    if which in (None, "capillary"):
        C = get_scene("capillary")
        out.append(("capillary paper", C, {"preset": "paper", "relax_time": 0.0, "cache": "none",
                                                       "start": "relaxed"}))
    return out


def build(cls, params, dt, t_sim):
    from sphlab import DivergenceCheck, MovingWall, Solver
    from sphlab.forces.damping import RelaxationDamping
    scene = cls(**params, dt=dt)
    checks = DivergenceCheck(rho_ratio=(0.05, 5.0), max_mach=5.0)
    if scene.name != "capillary":
        solver = scene.build()
        solver.checks = checks
        return solver
    from sphlab.scenes.capillary import SUBSTRATE_TAG
    P = scene.geometry()
    k = scene._kernel()
    forces = scene.forces(k) + [RelaxationDamping(scene.p.damping, 0.5 * t_sim)]
    return Solver(P, k, forces, scene._eos(), boundaries=[MovingWall(SUBSTRATE_TAG, scene.velocity)],
                  density="summation", timestep=scene.timestep(), checks=checks, name="capillary-dt")


def run_case(cls, params, dt, t_sim):
    solver = build(cls, params, dt, t_sim)
    solver.timestep.max_ratio = None          # this scan probes steps beyond the refusal factor on purpose
    solver.derivatives()
    lim = solver.timestep.limits(solver.ctx, solver.derivatives()[0], solver.forces)
    n = int(np.ceil(t_sim / dt))
    ke0 = None
    mach = 0.0
    t0 = time.perf_counter()
    status = "stable"
    f = slice(0, solver.n_fluid)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for k in range(n):
                solver.step()
                if k == 10:
                    ke0 = solver.particles.kinetic_energy()
                v = solver.particles.v[f]
                mach = max(mach, float(np.sqrt(np.max(np.einsum("ij,ij->i", v, v)))) / solver.eos.c0)
    except SimulationDiverged as exc:
        status = f"diverged at step {exc.step} ({exc.quantity})"
    ke = solver.particles.kinetic_energy()
    return {"status": status, "steps": solver.step_count, "of": n, "wall_s": time.perf_counter() - t0,
            "limits": lim, "ke_ratio": ke / ke0 if ke0 else float("nan"), "backend": solver.backend,
            "n": solver.particles.n, "mach": mach}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--t-sim", type=float, default=1.0e-3, help="simulated time per run (s)")
    ap.add_argument("--case", choices=("droplet", "capillary"), default=None)
    ap.add_argument("--dt", type=float, nargs="*", default=DT_DEFAULT)
    args = ap.parse_args(argv)
    for label, cls, params in cases(args.case):
        print(f"{label}:")
        first = True
        for dt in sorted(args.dt):
            r = run_case(cls, params, dt, args.t_sim)
            if first:
                lim = r["limits"]
                print(f"  {r['n']} particles, backend {r['backend']}; limits at the start (s): "
                      + ", ".join(f"{k} {v:.3g}" for k, v in sorted(lim.items(), key=lambda kv: kv[1])))
                first = False
            print(f"  dt = {dt:.3g} s: {r['status']:<34} {r['steps']}/{r['of']} steps, max Mach {r['mach']:.2f}, "
                  f"KE(end)/KE(step 10) = {r['ke_ratio']:.3g}, {r['wall_s']:.0f} s wall", flush=True)
            if r["status"] != "stable":
                break                      # larger steps fail too
    return 0


if __name__ == "__main__":
    sys.exit(main())
