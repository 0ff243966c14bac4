"""A user's pair force on both engines: tutorial 06's cosine force added to the droplet scene.

Builds the default droplet twice with the Tartakovsky–Meakin cosine force
(:class:`sphlab.exercises._solutions_force.CosineForceReference`, the force
tutorial 06 writes) added, once per engine, runs them in interleaved rounds
on the same machine and prints ms per step (median over rounds) and the
largest relative difference of the accelerations of the two engines.

    python benchmarks/user_force.py            # a table
    python benchmarks/user_force.py --json     # one JSON line: numpy_ms, numba_ms, max_rel_diff, ...,
                                               # numba_chosen_threads (what numba's own choice settled on)
    python benchmarks/user_force.py --threads 1,2   # also numba with its thread count forced (numba_threads_ms)
"""
from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np

from sphlab import Solver
from sphlab.engines.numba_engine import _load_average
from sphlab.exercises._solutions_force import CosineForceReference
from sphlab.scenes import get_scene


def build(backend: str, s_tm: float, h_factor: float):
    scene = get_scene("droplet")()
    base = scene.build()
    h_tm = h_factor * base.kernel.h
    force = CosineForceReference(s_tm, h_tm)
    return Solver(base.particles, base.kernel, [*base.forces, force], base.eos, boundaries=base.boundaries,
                  density=base.density, timestep=base.timestep, checks=base.checks, backend=backend)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=7, help="interleaved rounds (default 7)")
    ap.add_argument("--steps", type=int, default=20, help="steps per round and engine (default 20)")
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    ap.add_argument("--threads", default="", help="comma-separated thread counts: also time numba with each forced "
                                                  "(default: none, numba choosing its threads)")
    args = ap.parse_args(argv)
    if args.rounds < 1 or args.steps < 1:
        ap.error("--rounds and --steps must be >= 1")
    try:
        forced = [int(t) for t in args.threads.split(",") if t.strip()]
    except ValueError:
        forced = [0]
    if any(t < 1 for t in forced):
        ap.error(f"--threads must be positive integers, got {args.threads!r}")
    s_tm, h_factor = 1e-4, 1.0
    solvers = {b: build(b, s_tm, h_factor) for b in ("numpy", "numba")}
    for t in forced:
        solvers[f"numba:{t}"] = build("numba", s_tm, h_factor)
        solvers[f"numba:{t}"].engine.threads = t
    acc = {b: s.derivatives()[0] for b, s in solvers.items()}
    scale = float(np.abs(acc["numpy"]).max())
    diff = float(np.abs(acc["numba"] - acc["numpy"]).max()) / scale
    for s in solvers.values():
        s.run(n_steps=2)                                   # warm: compile, caches
    times = {b: [] for b in solvers}
    for _ in range(args.rounds):
        for b, s in solvers.items():
            t0 = time.perf_counter()
            s.run(n_steps=args.steps)
            times[b].append(1e3 * (time.perf_counter() - t0) / args.steps)
    out = {"numpy_ms": statistics.median(times["numpy"]), "numba_ms": statistics.median(times["numba"]),
           "max_rel_diff": diff, "particles": solvers["numpy"].particles.n, "rounds": args.rounds,
           "steps": args.steps}
    out["speedup"] = out["numpy_ms"] / out["numba_ms"]
    # what numba's own choice settled on, and the load it saw (it stays on one thread while the cores are busy)
    out["numba_chosen_threads"] = sorted(set(solvers["numba"].engine.thread_choice().values()))
    out["load_average"] = _load_average()
    if forced:
        out["numba_threads_ms"] = {t: statistics.median(times[f"numba:{t}"]) for t in forced}
    if args.json:
        print(json.dumps(out))
    else:
        print(f"droplet + cosine pair force, {out['particles']} particles, median of {args.rounds} interleaved rounds")
        print(f"{'engine':<8}{'ms/step':>10}")
        print(f"{'numpy':<8}{out['numpy_ms']:>10.2f}\n{'numba':<8}{out['numba_ms']:>10.2f}")
        for t, ms in out.get("numba_threads_ms", {}).items():
            print(f"{f'numba {t}T':<8}{ms:>10.2f}   ({out['numpy_ms'] / ms:.1f}x)")
        print(f"speed-up {out['speedup']:.1f}x, max relative difference of the accelerations {diff:.1e}")
        load = "unknown" if out["load_average"] is None else f"{out['load_average']:.2f}"
        print(f"numba's own choice: {out['numba_chosen_threads']} thread(s) (load average {load})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
