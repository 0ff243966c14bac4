"""Peak resident memory of the block, stage by stage: where a process's megabytes go.

Each configuration (engine × block side) runs in a fresh Python process that
takes the stages one after the other and prints its peak resident set size
(``VmHWM`` of ``/proc/self/status``, Linux) and its resident set at that moment after each: NumPy imported; numba imported; numba's compiler
ready (one trivial function compiled: the first call of any numba function
loads numba's lowering and LLVM, whatever the function); SciPy's spatial module
imported (the neighbour search's tree); the block of
``sphlab.tools.bench.block_solver`` built; its first step (the engine's loops
loaded from the cache, the pair lists built); five more steps. A stage that
reuses memory an earlier one freed raises the peak by less than it holds. Memory, unlike
time, does not depend on the machine's load::

    python benchmarks/memory_stages.py [--n-side 20,120] [--engines numba,numpy]

The NumPy rows skip the two numba stages (their engine never imports numba).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys

STAGES = ("python", "numpy", "numba imported", "numba compiler ready", "scipy.spatial", "block built",
          "first step", "six steps")

CHILD = r"""
import json, sys
engine, n_side = sys.argv[1], int(sys.argv[2])
out = {}
def mark(stage):
    # VmHWM, not ru_maxrss: the latter keeps the parent's resident set across fork and exec
    try:
        with open("/proc/self/status") as fh:
            kb = {k: float(v.split()[0]) for k, v in (ln.split(":", 1) for ln in fh) if k in ("VmHWM", "VmRSS")}
        out[stage] = (kb["VmHWM"] / 1024.0, kb["VmRSS"] / 1024.0)
    except OSError:                      # no /proc (macOS): the peak only, in bytes there
        import resource
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2.0**20
        out[stage] = (peak, float("nan"))
mark("python")
import numpy
mark("numpy")
if engine == "numba":
    import numba
    mark("numba imported")
    numba.njit(lambda a: a + 1.0)(1.0)
    mark("numba compiler ready")
import scipy.spatial
mark("scipy.spatial")
from sphlab.tools.bench import block_solver
s = block_solver(n_side=n_side, backend=engine)
mark("block built")
s.step()
mark("first step")
for _ in range(5):
    s.step()
mark("six steps")
print(json.dumps(out))
"""


def measure(engine: str, n_side: int) -> dict:
    """(peak, current) resident memory in MB after each stage, from a fresh process."""
    res = subprocess.run([sys.executable, "-c", CHILD, engine, str(n_side)], capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(f"the {engine} block of side {n_side} failed (rc {res.returncode}):\n{res.stderr[-2000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-side", default="20,120", help="comma-separated block sides (default 20,120: 400 and 14 400)")
    ap.add_argument("--engines", default="numba,numpy", help="comma-separated engines (default numba,numpy)")
    args = ap.parse_args(argv)
    configs = [(e.strip(), int(n)) for e in args.engines.split(",") for n in args.n_side.split(",")]
    cols = {c: measure(*c) for c in configs}
    names = [f"{e} {n * n}" for e, n in configs]
    print("resident memory (MB) after each stage, peak / now, one fresh process per column")
    print(f"{'stage':22s}" + "".join(f"{m:>16s}" for m in names))
    for st in STAGES:
        cells = [f"{cols[c][st][0]:9.1f} /{cols[c][st][1]:5.0f}" if st in cols[c] else f"{'—':>16s}"
                 for c in configs]
        print(f"{st:22s}" + "".join(cells))
    return 0


if __name__ == "__main__":
    sys.exit(main())
