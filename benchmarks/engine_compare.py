"""Side-by-side timing of the engine against another checkout of sphlab (e.g. the commit before a change).

Each measurement is a fresh subprocess that imports sphlab from one source
tree, builds the block of ``sphlab.tools.bench.block_solver`` (n_side² particles,
continuity density, pressure gradient + artificial viscosity) and times
``steps`` steps after a warm-up; the trees are measured in interleaved rounds
(A B A B …) so that a loaded machine slows both alike. Prints the median
ms/step per (tree, backend, threads) and the ratio to the first tree, plus
the CPU time per step and the peak resident memory of each subprocess (MB).
``--case capillary`` times the paper-resolution capillary tube instead (preset
``paper``, its lattice start without relaxation, substrate moving: every force
of the scene, fluid–solid pairs included); ``--case thermal-drop`` the default
drop of the ``thermal`` wetting model (its DPD thermostat included);
``--case dambreak`` the default dam break (dummy-particle walls: their
pressure extrapolated from the fluid at every evaluation); ``--case user-force`` the
default drop with tutorial 06's cosine force added (``benchmarks/user_force.py``).

    git worktree add /tmp/before HEAD~1
    python benchmarks/engine_compare.py --trees .,/tmp/before --n-side 60 --rounds 5
    python benchmarks/engine_compare.py --trees .,/tmp/before --case capillary --rounds 3 --steps 20
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

CHILD = r'''
import json, os, resource, sys, time
sys.path.insert(0, sys.argv[1])
case, n_side, backend, threads, steps = sys.argv[6], int(sys.argv[2]), sys.argv[3], int(sys.argv[4]), int(sys.argv[5])
if case == "block":
    from sphlab.tools.bench import block_solver
    s = block_solver(n_side, backend=backend)
else:
    from sphlab import Solver
    from sphlab.scenes import get_scene
    extra = []
    if case == "thermal-drop":   # the default drop of the thermal wetting model: pair force + DPD thermostat
        s = get_scene("droplet")(wetting_model="thermal").build()
    elif case == "dambreak":     # dummy-particle walls (DummyWall) under a falling column
        s = get_scene("dambreak")().build()
    elif case == "user-force":   # a user's pair force in the default drop (benchmarks/user_force.py)
        from sphlab.exercises._solutions_force import CosineForceReference
        s = get_scene("droplet")().build()
        extra = [CosineForceReference(1e-4, s.kernel.h)]
    else:   # the paper-resolution tube from its lattice start (no relaxation, no cache): the moving-substrate step
        s = get_scene("capillary")(preset="paper", start="relaxed", relax_time=0.0, cache="none").build()
    s = Solver(s.particles, s.kernel, [*s.forces, *extra], s.eos, boundaries=s.boundaries, density=s.density,
               timestep=s.timestep, checks=None, backend=backend)
if backend == "numba":
    import numba
    numba.set_num_threads(threads)
    eng = s.engine
    if hasattr(eng, "threads"):
        try:
            from sphlab.backends.numba_backend import ThreadPolicy
            eng.threads = ThreadPolicy(threads)
        except ImportError:
            eng.threads = threads
s.run(n_steps=5)
c0, t0 = time.process_time(), time.perf_counter()
s.run(n_steps=steps)
ms = 1e3 * (time.perf_counter() - t0) / steps
cpu = 1e3 * (time.process_time() - c0) / steps
print(json.dumps({"ms": ms, "cpu_ms": cpu, "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                  "n": s.particles.n}))
'''


def measure(tree: str, n_side: int, backend: str, threads: int, steps: int, case: str = "block") -> dict:
    env = dict(os.environ, PYTHONPATH=os.path.abspath(tree), NUMBA_NUM_THREADS=str(max(threads, 1)))
    out = subprocess.run([sys.executable, "-c", CHILD, os.path.abspath(tree), str(n_side), backend, str(threads),
                          str(steps), case], capture_output=True, text=True, env=env, timeout=1800)
    if out.returncode != 0:
        raise RuntimeError(f"{tree} {backend}: {out.stderr.strip().splitlines()[-1] if out.stderr else out.returncode}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trees", default=".", help="comma-separated source trees (default: this one)")
    ap.add_argument("--n-side", type=int, default=60, help="block side in particles (default 60: 3 600)")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (default 5)")
    ap.add_argument("--steps", type=int, default=30, help="timed steps per measurement (default 30)")
    ap.add_argument("--configs", default="numba:1,numba:2,numpy:1", help="backend:threads list")
    ap.add_argument("--case", choices=("block", "capillary", "thermal-drop", "dambreak", "user-force"), default="block",
                    help="the block (default) or the paper-resolution capillary tube (preset paper, 5 891 particles, "
                         "moving substrate, from its lattice start) or the default drop of the thermal "
                         "wetting model (pair force + DPD thermostat)")
    ap.add_argument("--json", action="store_true", help="print the table as one JSON line")
    args = ap.parse_args(argv)
    trees = [t for t in args.trees.split(",") if t]
    configs = [(c.split(":")[0], int(c.split(":")[1])) for c in args.configs.split(",")]
    res: dict = {}
    load = [os.getloadavg()[0]]
    for _ in range(args.rounds):
        for be, th in configs:
            for tree in trees:
                r = measure(tree, args.n_side, be, th, args.steps, args.case)
                res.setdefault((tree, be, th), []).append(r)
    load.append(os.getloadavg()[0])
    rows = []
    for (tree, be, th), rs in res.items():
        ms = statistics.median(r["ms"] for r in rs)
        base = statistics.median(r["ms"] for r in res[(trees[0], be, th)])
        cpu = statistics.median(r["cpu_ms"] for r in rs)
        rows.append({"tree": tree, "backend": be, "threads": th, "ms_per_step": ms, "ratio_to_first": ms / base,
                     "cpu_ms_per_step": cpu,
                     "peak_rss_mb": max(r["rss_mb"] for r in rs), "particles": rs[0]["n"],
                     "load_average": load})
    if args.json:
        print(json.dumps(rows))
        return 0
    print(f"{args.case} of {rows[0]['particles']} particles, median of {args.rounds} interleaved rounds, {args.steps} steps, "
          f"load average {load[0]:.1f} at the start, {load[1]:.1f} at the end")
    print(f"{'tree':<28}{'backend':<8}{'threads':>8}{'ms/step':>10}{'CPU ms':>9}{'x first':>9}{'peak MB':>9}")
    for r in rows:
        print(f"{r['tree']:<28}{r['backend']:<8}{r['threads']:>8}{r['ms_per_step']:>10.2f}"
              f"{r['cpu_ms_per_step']:>9.2f}{r['ratio_to_first']:>9.2f}{r['peak_rss_mb']:>9.0f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
