"""The NumPy engine's step time against its block size (pairs per block), in one process, interleaved.

Runs the block of ``sphlab.tools.bench.block_solver`` with ``backend="numpy"`` and,
round after round, times ``steps`` steps at each block size (``none``: each
pair group in one piece), so that a loaded machine slows all sizes alike;
prints the median and the fastest CPU ms per step of each size and its ratio to
the one-piece evaluation::

    python benchmarks/numpy_blocks.py [--n-side 60] [--rounds 10] [--steps 3] [--sizes none,16384,32768,65536,131072]
"""
from __future__ import annotations

import argparse
import statistics
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-side", type=int, default=60, help="block side in particles (default 60: 3 600)")
    ap.add_argument("--rounds", type=int, default=10, help="interleaved rounds (default 10)")
    ap.add_argument("--steps", type=int, default=3, help="timed steps per size and round (default 3)")
    ap.add_argument("--sizes", default="none,16384,32768,65536,131072",
                    help="comma-separated pairs per block; none = one piece")
    args = ap.parse_args(argv)
    from sphlab.tools.bench import block_solver
    sizes = [None if a.strip().lower() == "none" else int(a) for a in args.sizes.split(",")]
    s = block_solver(args.n_side, backend="numpy")
    s.run(n_steps=3)
    times: dict = {b: [] for b in sizes}
    for _ in range(args.rounds):
        for b in sizes:
            s.engine.block = b
            s.run(n_steps=1)                   # the geometry's caches are per block: refill them untimed
            t0 = time.process_time()
            s.run(n_steps=args.steps)
            times[b].append(1e3 * (time.process_time() - t0) / args.steps)
    pairs = len(s.ctx.group("ff"))
    print(f"{s.particles.n} particles, {pairs} fluid pairs, median of {args.rounds} rounds of {args.steps} steps "
          "(CPU ms per step)")
    print(f"{'pairs per block':>16} {'median':>8} {'fastest':>8} {'one piece / this':>17}")
    ref = statistics.median(times[None]) if None in times else None
    for b in sizes:
        med = statistics.median(times[b])
        ratio = f"{ref / med:17.2f}" if ref is not None else f"{'':>17}"
        print(f"{'none' if b is None else b:>16} {med:8.1f} {min(times[b]):8.1f} {ratio}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
