"""Paper Fig. 6 experiment at the coarse preset: θd vs Ca with and without F_vis.

    python benchmarks/fig6_capillary.py --out runs/fig6 [--workers 2] [--dask-local N]

Runs η* = 0.003 Pa·s and η* = 0, advancing and receding, at six substrate
speeds spanning three decades (0.2 … 300 mm/s; the paper's 0.002–20 mm/s
reach Ca ≈ 1e-1 there, this model's η = 0.04 Pa·s reaches Ca ≈ 0.04 at
300 mm/s and ≈ 0.1 at 700 mm/s, which needs ``--ramp``: started at full speed,
the substrate pushes a particle into itself) on the ``coarse`` preset
(L0 = 50 µm, h = 3 L0), then writes the analysis (`sphlab dca`): the table of
(speed, Ca, θ), the power-law fits, the rate dependence per direction and η*
(``span``, ``max_dev``) and the PNG figures. Each case moves the substrate for
``min(travel/speed, --max-time)`` seconds from the scene's default start
(``start=quasi_static``: the static meniscus a slow step in the run's direction
leaves, whose angle is θs,a / θs,r); η* is the value at Table 1's L0, applied
at 50 µm with the same slip length (``eta_star_scaling=slip_length``, Eq. 18: η* ≈ 0.0056 Pa·s there;
``--set eta_star_scaling=none`` runs it as given).
Finished cases are skipped when the command is run again. The static start
is one realization of the initial disorder (docs/dynamic_contact_angle.md, *Method*):
``--seeds 1,2,3`` runs every case from three of them and fits each run
against its own start. The experiment to Ca ≈ 0.1 from three starts (≈ 40 min
on two cores):

    python benchmarks/fig6_capillary.py --out runs/fig6r --speeds 2e-4,1e-3,5e-3,2e-2,1e-1,3e-1,7e-1 \
        --ramp 5e-4 --min-samples 40 --seeds 1,2,3 --workers 2

The same with ``--preset coarse_w74`` (the parameter set of the wall lattice at 0.74 L0, α2 = 5.3e-4 J,
``sphlab.studies.capillary_protocol.PARAMETER_SETS``) is the configuration that
meets the Fig. 6 criteria (84 cases, 46 min on two cores; docs/dynamic_contact_angle.md).
"""
from __future__ import annotations

import argparse
import json
import time

from sphlab.studies.dca import analyse
from sphlab.scenes import get_scene
from sphlab.studies.sweep import Sweep, grid


def fig6_cases(speeds, stars, directions, base: dict, max_time: float, min_samples: int = 0,
               seeds=()) -> list[dict]:
    """The sweep's cases: every speed × η* × direction (× seed), moving for the whole travel (and ramp) or ``max_time``.

    With ``min_samples`` > 0 a case whose moving time holds fewer than that many
    meniscus samples at the scene's ``sample_dt`` samples at moving time / ``min_samples``.
    """
    cls = get_scene("capillary")
    axes = {"speed": speeds, "eta_star": stars, "direction": directions}
    if seeds:
        axes["seed"] = list(seeds)
    cases = []
    for c in grid(**axes):
        sc = cls(**base, **c)
        t = min(sc.t_stop, max_time)
        case = {**c, "t_end": t}
        if min_samples > 0 and t / min_samples < sc.p.sample_dt:
            case["sample_dt"] = t / min_samples
        cases.append(case)
    return cases


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/fig6")
    ap.add_argument("--speeds", default="2e-4,1e-3,5e-3,2e-2,1e-1,3e-1", help="substrate speeds (m/s)")
    ap.add_argument("--eta-star", default="0.003,0", help="interfacial viscosities (Pa s)")
    ap.add_argument("--directions", default="advance,recede", help="advance, recede or both")
    ap.add_argument("--preset", default="coarse", help="capillary preset or parameter set (e.g. coarse_w74)")
    ap.add_argument("--max-time", type=float, default=0.06, help="longest moving time per case (s)")
    ap.add_argument("--ramp", type=float, default=0.0,
                    help="substrate acceleration time (s), the scene's `ramp` (0: full speed at once)")
    ap.add_argument("--min-samples", type=int, default=0,
                    help="at least this many meniscus samples per case: sample_dt = min(its default, "
                         "moving time / N) (0: the scene's sample_dt for every case)")
    ap.add_argument("--seeds", default="",
                    help="comma-separated seeds of the initial disorder: every case once per seed (each seed its "
                         "own static start); default: the scene's seed")
    ap.add_argument("--reference", choices=("pooled", "start"), default=None,
                    help="θs of the fits: pooled over the runs, or each run's own start (default: start with "
                         "several seeds, else pooled)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--dask-local", type=int, default=0)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="scene parameter for every case (repeatable), e.g. --set av_alpha=0.17")
    args = ap.parse_args(argv)
    speeds = [float(s) for s in args.speeds.split(",")]
    stars = [float(s) for s in args.eta_star.split(",")]
    reserved = {"speed": "--speeds", "eta_star": "--eta-star", "direction": "--directions", "preset": "--preset",
                "ramp": "--ramp", "t_end": "--max-time"}
    if args.seeds.strip():
        reserved["seed"] = "--seeds"
    from sphlab.studies.capillary_protocol import PARAMETER_SETS
    # the experiment reads eta* at Table 1's L0 and runs it with that slip length (asked for by name here)
    base = {"eta_star_scaling": "slip_length", **PARAMETER_SETS.get(args.preset, {"preset": args.preset}),
            **get_scene("capillary").parse_assignments(args.set, reserved=reserved)}
    if args.ramp > 0:
        base["ramp"] = args.ramp
    seeds = [int(v) for v in args.seeds.split(",") if v.strip()]
    cases = fig6_cases(speeds, stars, [d.strip() for d in args.directions.split(",")], base, args.max_time,
                       args.min_samples, seeds)
    reference = args.reference or ("start" if len(seeds) > 1 else "pooled")
    sched = "dask-local" if args.dask_local else "processes"
    workers = args.dask_local or args.workers
    t0 = time.perf_counter()
    recs = Sweep("capillary", cases, args.out, base=base, scheduler=sched, workers=workers).run()
    res = analyse(args.out, reference=reference)
    print(json.dumps({"wall_seconds": time.perf_counter() - t0, "cases": len(recs),
                      "failed": sum(r["status"] != "ok" for r in recs), "fits": res["fits"]}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
