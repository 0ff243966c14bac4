"""A/B timings of the fast-path switches, each against itself turned off, round-robin in one process.

On the reference block (3 600 fluid particles, Gaussian h = 3 L0,
continuity density, pressure + AV, KDK), each switch is timed with two
otherwise identical solvers taking turns, so that load on a shared machine
hits both alike; the last accelerations are compared (the switches must not
change results beyond round-off):

* ``specialise`` — the numba engine's lean 2D pass for the weakly-compressible
  core (``solver.engine.specialise``), 2 threads;
* ``threads auto`` — the default thread policy against a fixed 2 threads;
* ``repeat gathers`` — NumPy i-side gathers as ``np.repeat`` over the sorted
  runs (``SortedIndex.gather``) against plain ``take``;
* ``fused gradient forces`` — NumPy pressure + AV in one scatter
  (``solver.fuse_gradient_forces``) against one scatter per force.

Run: ``python benchmarks/switches.py [--rounds 9] [--steps 4]``
"""
from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time

import numpy as np

import sphlab.neighbours as nbm
from sphlab.backends import numba_available
from sphlab.bench import block_solver


def _take(self, a):
    return np.asarray(a).take(self.view(np.ndarray))


@contextlib.contextmanager
def plain_take(on: bool):
    saved = nbm.SortedIndex.gather
    if on:
        nbm.SortedIndex.gather = _take
    try:
        yield
    finally:
        nbm.SortedIndex.gather = saved


def cases():
    out = []
    if numba_available():
        from sphlab.backends.numba_backend import ThreadPolicy

        def spec(on):
            s = block_solver(60, backend="numba")
            s.engine.threads = ThreadPolicy(2)
            s.engine.specialise = on
            return s

        def auto(on):
            s = block_solver(60, backend="numba")
            if not on:
                s.engine.threads = ThreadPolicy(2)
            return s
        out += [("specialise (numba, 2 threads)", spec, lambda on: contextlib.nullcontext()),
                ("threads auto vs fixed 2 (numba)", auto, lambda on: contextlib.nullcontext())]

    def numpy_block(on):
        return block_solver(60, backend="numpy")

    def fused(on):
        s = block_solver(60, backend="numpy")
        s.fuse_gradient_forces = on
        return s
    out += [("repeat gathers (numpy)", numpy_block, lambda on: plain_take(not on)),
            ("fused gradient forces (numpy)", fused, lambda on: contextlib.nullcontext())]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rounds", type=int, default=9)
    ap.add_argument("--steps", type=int, default=4)
    args = ap.parse_args(argv)
    load = os.getloadavg()
    print(f"load average {load[0]:.2f} on {os.cpu_count()} CPUs; median of {args.rounds} rounds x {args.steps} steps")
    print(f"{'switch':<34}{'on ms/step':>12}{'off ms/step':>13}{'off/on':>9}  results")
    for name, make, ctx in cases():
        solvers = {}
        for on in (True, False):
            with ctx(on):
                solvers[on] = make(on)
                solvers[on].run(n_steps=3)
        times = {True: [], False: []}
        for _ in range(args.rounds):
            for on in (True, False):
                with ctx(on):
                    t0 = time.perf_counter()
                    solvers[on].run(n_steps=args.steps)
                    times[on].append((time.perf_counter() - t0) / args.steps)
        a, b = (1e3 * float(np.median(times[k])) for k in (True, False))
        # compare the last accelerations (positions move too little in a few steps to show round-off)
        acc_on, acc_off = solvers[True].acc, solvers[False].acc
        same = np.array_equal(acc_on, acc_off)
        rel = float(np.abs(acc_on - acc_off).max() / np.abs(acc_off).max())
        print(f"{name:<34}{a:>12.2f}{b:>13.2f}{b / a:>9.2f}  "
              f"{'bit-identical accelerations' if same else f'accelerations within {rel:.1e} relative'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
