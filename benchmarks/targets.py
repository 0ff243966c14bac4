"""The performance target figures, measured round-robin in one run (ms per step, medians).

* the reference block (3 600 fluid particles, Gaussian h = 3 L0, ≈ 220
  neighbours, continuity density, Tait, pressure gradient + AV): NumPy in
  float64 and with float32 pair quantities (``precision="float32"``), and
  numba on 1 thread and on all threads;
* the capillary tube at paper resolution (L0 = 25 µm, 4 518 particles) with
  every force of the paper (pairwise α1/α2, wall repulsion, interfacial
  viscosity, gravity, AV, summation density, moving substrate).

Each configuration is timed in blocks of steps, taking turns, so that load
from other processes on a shared machine hits all of them alike. Besides
the wall time per step the process CPU time per step is printed: on a
loaded machine it is close to what the step would take there alone (for a
single-threaded configuration).

Run: ``python benchmarks/targets.py [--rounds 7] [--steps 5]``
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from sphlab.engines import numba_available
from sphlab.tools.bench import block_solver


def capillary(backend):
    from sphlab.tools.bench import backend_env
    from sphlab.scenes import get_scene
    with backend_env(backend):
        return get_scene("capillary")(preset="paper", relax_time=0.0, cache="none", jitter=0.0,
                                      start="relaxed").build()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--steps", type=int, default=5)
    args = ap.parse_args(argv)
    configs = [("block", "numpy", None, lambda: block_solver(60, backend="numpy")),
               ("block float32", "numpy", None, lambda: block_solver(60, backend="numpy", precision="float32"))]
    cap = [("capillary paper", "numpy", None, lambda: capillary("numpy"))]
    if numba_available():
        import numba
        top = numba.config.NUMBA_NUM_THREADS
        for th in sorted({1, top}):
            configs.append(("block", "numba", th, lambda: block_solver(60, backend="numba")))
        for th in sorted({1, top}):
            cap.append(("capillary paper", "numba", th, lambda: capillary("numba")))
    configs += cap
    solvers = []
    for name, backend, th, make in configs:
        s = make()
        if th is not None:
            s.engine.threads = th
        s.run(n_steps=3)
        solvers.append(s)
    wall = [[] for _ in solvers]
    cpu = [[] for _ in solvers]
    for _ in range(args.rounds):
        for k, s in enumerate(solvers):
            c0, t0 = time.process_time(), time.perf_counter()
            s.run(n_steps=args.steps)
            wall[k].append((time.perf_counter() - t0) / args.steps)
            cpu[k].append((time.process_time() - c0) / args.steps)
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} CPUs; "
          f"median of {args.rounds} rounds x {args.steps} steps")
    print(f"{'case':<17}{'particles':>10}{'backend':>9}{'threads':>9}{'wall ms/step':>14}{'min':>8}"
          f"{'CPU ms/step':>13}")
    for (name, backend, th, _), s, w, c in zip(configs, solvers, wall, cpu):
        print(f"{name:<17}{s.particles.n:>10}{backend:>9}{str(th or '-'):>9}{1e3 * np.median(w):>14.2f}"
              f"{1e3 * np.min(w):>8.2f}{1e3 * np.median(c):>13.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
