"""Time each generated numba loop of the block of ``sphlab.tools.bench.block_solver`` on one thread.

``--case user-force`` times the droplet with tutorial 06's cosine force instead
(the solver of ``benchmarks/user_force.py``).

Wraps the serial loops of the solver's numba engine with a timer and prints, per
loop (its pair group, the number of per-particle quantities it reads, and
whether it is the first loop at new positions that keeps the pairs and fills the
kernel values), the calls and the median ms per call, plus the mean step::

    python benchmarks/engine_loops.py [--n-side 60] [--steps 40] [--case user-force]
"""
from __future__ import annotations

import argparse
import os
import statistics
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-side", type=int, default=60, help="block side in particles (default 60: 3 600)")
    ap.add_argument("--steps", type=int, default=40, help="timed steps (default 40)")
    ap.add_argument("--case", choices=("block", "user-force"), default="block",
                    help="block (default) or the droplet with tutorial 06's force (benchmarks/user_force.py)")
    args = ap.parse_args(argv)
    import numba
    numba.set_num_threads(1)
    if args.case == "block":
        from sphlab.tools.bench import block_solver
        s = block_solver(args.n_side, backend="numba")
    else:
        import importlib.util
        spec = importlib.util.spec_from_file_location("user_force", os.path.join(os.path.dirname(__file__),
                                                                                 "user_force.py"))
        user_force = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(user_force)
        s = user_force.build("numba", 1e-4, 1.0)
    s.engine.threads = 1
    s.run(n_steps=5)                                  # compile, fill the caches
    times: dict = {}

    def timed(loop, key):
        def run(*a):
            t0 = time.perf_counter()
            out = loop(*a)
            times.setdefault((*key, bool(a[-1])), []).append(time.perf_counter() - t0)   # a[-1]: fill
            return out
        return run

    for key, (loop, serial, plan) in list(s.engine._loops.items()):
        s.engine._loops[key] = (loop, timed(serial, (key[0], len(plan.quantities))), plan)
    t0 = time.perf_counter()
    s.run(n_steps=args.steps)
    step_ms = 1e3 * (time.perf_counter() - t0) / args.steps
    print(f"{args.case} of {s.particles.n} particles, one thread, {args.steps} steps, load average {os.getloadavg()[0]:.1f}")
    print(f"{'group':<7}{'quantities':>11}{'fills':>7}{'calls':>7}{'ms/call':>9}")
    for (group, nq, fill), v in sorted(times.items()):
        print(f"{group:<7}{nq:>11}{str(fill):>7}{len(v):>7}{1e3 * statistics.median(v):>9.2f}")
    print(f"step: {step_ms:.2f} ms (mean over the run, loops and everything else)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
