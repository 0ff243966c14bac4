"""``sphlab stress`` (also ``python -m sphlab.tools.stress``): the options and what they run."""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time as _time
from dataclasses import asdict

from ...errors import ParameterError, SphlabError
from ...integrators import INTEGRATORS
from ...validation import split_list
from .extremes import check_overhead, long_run, parameter_extremes
from .sweep import CRITERIA, FACTORS, INTEGRATOR_ORDER, MAX_PARTICLES, N_REF, PRESETS, QUICK_FACTORS, QUICK_N_REF, \
    StabilityRun, _scene, available_scenes, largest_stable, markdown_table, plot_stability_map, sweep_scene, write_csv


def _csv_list(text: str, conv=str) -> list:
    try:
        return [conv(t) for t in split_list(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a comma-separated list, got {text!r}") from None


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``sphlab stress``."""
    p.add_argument("--quick", action="store_true",
                   help=f"short sweep (n_ref = {QUICK_N_REF}); a few minutes in all")
    p.add_argument("--scenes", type=_csv_list, default=None, metavar="A,B", help="scenes (default: all registered)")
    p.add_argument("--integrators", type=_csv_list, default=list(INTEGRATOR_ORDER), metavar="A,B",
                   help="integrators (default: kdk,euler,pc)")
    p.add_argument("--factors", type=lambda t: _csv_list(t, float), default=None, metavar="F,G",
                   help="dt factors (default: " + ",".join(f"{f:g}" for f in FACTORS) + ")")
    p.add_argument("--n-ref", type=int, default=None, metavar="N",
                   help=f"simulated time in units of the computed dt limit (default {N_REF}; --quick {QUICK_N_REF})")
    p.add_argument("--out", default="stress_out", metavar="DIR", help="output directory (default stress_out)")
    p.add_argument("--no-sweep", action="store_true", help="skip the time-step sweep")
    p.add_argument("--long", action="store_true", help="also the long run (energy/momentum/mass drift)")
    p.add_argument("--long-steps", type=int, default=100_000, metavar="N", help="steps of the long run (1e5)")
    p.add_argument("--long-scene", default=None, metavar="NAME", help="scene of the long run (droplet, else hydrostatic)")
    p.add_argument("--extremes", action="store_true", help="also the parameter extremes")
    p.add_argument("--overhead", action="store_true", help="also measure the divergence-check overhead")
    p.add_argument("--json", action="store_true", help="print one JSON summary as the last line")


def cmd_stress(args) -> int:
    """Run what the options ask for; write CSV/PNG/JSON under ``--out``; print the Markdown table."""
    from ...scenes import REGISTRY
    scenes_all = available_scenes()
    for integ in args.integrators:
        if integ not in INTEGRATORS:
            raise ParameterError(f"unknown integrator {integ!r}; valid: {', '.join(INTEGRATORS)}")
    scenes = args.scenes or scenes_all
    for sname in scenes:
        if sname not in REGISTRY:
            raise ParameterError(f"unknown scene {sname!r}; valid: {', '.join(scenes_all)}")
    if args.factors is not None and not args.factors:
        raise ParameterError("--factors: empty list of time-step factors (give F,G,...)")
    factors = args.factors or (QUICK_FACTORS if args.quick else FACTORS)
    for f in factors:
        if not (math.isfinite(f) and f > 0):
            raise ParameterError(f"--factors must be > 0, got {f}")
    n_ref = args.n_ref if args.n_ref is not None else (QUICK_N_REF if args.quick else N_REF)
    if n_ref < 1:
        raise ParameterError(f"--n-ref must be >= 1, got {n_ref}")
    if args.long_steps < 1:
        raise ParameterError(f"--long-steps must be >= 1, got {args.long_steps}")
    from ...io import check_output_dir
    check_output_dir(args.out)          # before minutes of runs, not after them
    log = (lambda m: print(m, file=sys.stderr, flush=True))
    summary: dict = {"out": args.out}
    t_all = _time.perf_counter()
    if not args.no_sweep:
        runs: list[StabilityRun] = []
        skipped = {}
        print(f"time-step sweep: factors {', '.join(f'{f:g}' for f in factors)}; T = {n_ref} x dt_limit; "
              f"criteria: {CRITERIA}", file=sys.stderr)
        for sname in scenes:
            try:
                probe = _scene(sname).build() if sname not in PRESETS else None
            except Exception as exc:  # a scene that cannot even build at its defaults
                skipped[sname] = f"build failed: {type(exc).__name__}: {exc}"
                continue
            if probe is not None and probe.particles.n > MAX_PARTICLES:
                skipped[sname] = f"{probe.particles.n} particles at its defaults (> {MAX_PARTICLES}); add a preset"
                continue
            try:
                runs += sweep_scene(sname, args.integrators, factors, n_ref, log=log)
            except SphlabError as exc:
                skipped[sname] = f"{type(exc).__name__}: {exc}"
        for k, v in skipped.items():
            log(f"  skipped {k}: {v}")
        write_csv(os.path.join(args.out, "stability.csv"), runs)
        if runs:
            plot_stability_map(runs, os.path.join(args.out, "stability_map.png"))
            table = markdown_table(runs)
            print(table)
            with open(os.path.join(args.out, "stability_table.txt"), "w") as fh:
                fh.write(table + "\n")
        summary["largest_stable"] = {f"{s}/{g}": f for (s, g), f in largest_stable(runs).items()}
        summary["skipped"] = skipped
    if args.overhead:
        from ...engines import available_backends
        ov = [check_overhead("hydrostatic", dict(L0=L0, width=0.2, height=0.2), steps=steps, backend=b)
              for b in available_backends() for L0, steps in ((0.02, 300), (0.005, 100))]
        for o in ov:
            print(f"check overhead: {o['scene']} {o['n_particles']} particles ({o['backend']}): "
                  f"{100 * o['fraction']:.2f} % of {o['step_ms']:.2f} ms/step "
                  f"(checks {100 * o['check_fraction']:.2f} %, last-good copy {100 * o['copy_fraction']:.2f} %)")
        summary["overhead"] = ov
        with open(os.path.join(args.out, "overhead.json"), "w") as fh:
            json.dump(ov, fh, indent=1)
    if args.extremes:
        ex = parameter_extremes(scenes, n_steps=200 if args.quick else 400, log=log)
        write_csv(os.path.join(args.out, "extremes.csv"), ex)
        print("\n| scene | parameter | value | outcome | detail | dt limit (s) | binding |")
        print("|---|---|---|---|---|---|---|")
        for r in ex:
            print(f"| {r.scene} | {r.parameter} | {r.value} | {r.outcome} | {r.detail[:90]} | {r.dt_limit:.3g} | "
                  f"{r.binding} |")
        summary["extremes"] = [asdict(r) for r in ex]
    if args.long:
        lr = long_run(args.long_scene, steps=args.long_steps, log=log)
        write_csv(os.path.join(args.out, "long_run.csv"), lr["series"])
        with open(os.path.join(args.out, "long_run.json"), "w") as fh:
            json.dump(lr["summary"], fh, indent=1, default=str)
        print("\nlong run: " + ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                                         for k, v in lr["summary"].items()))
        summary["long_run"] = lr["summary"]
    summary["wall_s"] = _time.perf_counter() - t_all
    print(f"\nstress: done in {summary['wall_s']:.0f} s; outputs in {args.out}", file=sys.stderr)
    if args.json:
        from ..._json import dumps
        print(dumps(summary))      # strict JSON: a NaN (unstable case) becomes null
    return 0


def register_cli(subparsers) -> None:
    """Add ``sphlab stress`` to the CLI."""
    p = subparsers.add_parser("stress", help="numerical-stability stress tests (time-step sweep, long runs)",
                              description="Numerical-stability stress tests: the time-step sweep, long runs, "
                              "parameter extremes, the divergence checks' overhead.")
    add_arguments(p)
    p.set_defaults(func=cmd_stress)


def main(argv=None) -> int:
    """``python -m sphlab.tools.stress``: the same as ``sphlab stress``."""
    from ...cli import main as cli_main
    return cli_main(["stress", *(sys.argv[1:] if argv is None else argv)])
