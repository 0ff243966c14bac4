"""``sphlab bench`` (also ``python -m sphlab.tools.bench``): the whole suite, its outputs and its options."""
from __future__ import annotations

import argparse
import os
import sys
import time

from ...engines import available_backends
from .. import write_csv
from .cases import SCENE_SPECS, Row, block_rows, scene_rows, work_rows
from .report import format_table, format_work, machine, pareto_png


def run_suite(quick: bool = False, out_dir: str = "bench_out", scenes=None, backends=None,
              budget_s: float | None = None, with_error: bool = True, stream=sys.stdout) -> dict:
    """Run the suite; write ``bench.csv``, ``work.csv`` and ``pareto.png`` into ``out_dir``."""
    from ...scenes import REGISTRY, get_scene
    get_scene("hydrostatic")               # loads every scene module
    os.makedirs(out_dir, exist_ok=True)
    backends = tuple(backends or available_backends())
    budget = budget_s if budget_s is not None else (0.6 if quick else 2.0)
    t_start = time.perf_counter()

    def log(r):
        if isinstance(r, Row):
            msg = (f"  {r.scene:<12}{r.resolution:<18}{r.kernel:<18}{r.backend:<7}{r.precision:<8}"
                   f"{r.ms_per_step:9.2f} ms/step" + (f"  {r.error_name}={r.error:.3g} ({r.run_s:.1f} s)"
                                                      if r.error_name else "") + (f"  {r.note}" if r.note else ""))
        else:
            msg = f"  {r['case']:<28}{r['backend']:<7}{r['ms_per_step']:9.2f} ms/step  x{r['ratio_to_reference']:.2f}"
        print(msg, file=stream, flush=True)

    print(f"sphlab bench ({'quick' if quick else 'full'}) on {machine()}", file=stream)
    rows: list[Row] = []
    print("reference block:", file=stream)
    sides = (60,) if quick else (30, 60, 90)
    kernels = (("gaussian", 3.0),) if quick else (("gaussian", 3.0), ("cubic", 1.3))
    precisions = ("float64",) if quick else ("float64", "float32")
    rows += block_rows(sides, kernels, backends, precisions, budget, log)
    names = [n for n in SCENE_SPECS if n in REGISTRY] if scenes is None else list(scenes)
    skipped = [n for n in SCENE_SPECS if n not in REGISTRY]
    for name in names:
        print(f"scene {name}:", file=stream)
        rows += scene_rows(name, quick, backends, ("float64",), budget, log, with_error)
    print("only the work the scene needs:", file=stream)
    work = work_rows(backends, budget, 40 if quick else 60, log)
    csv_path = os.path.join(out_dir, "bench.csv")
    write_csv(csv_path, rows)
    write_csv(os.path.join(out_dir, "work.csv"), work)
    png = os.path.join(out_dir, "pareto.png")
    have_png = pareto_png(png, rows)
    load = os.getloadavg()
    text = "\n".join([
        f"sphlab bench{' --quick' if quick else ''}: {machine()}",
        f"load average at the end {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (other processes share the CPUs)",
        "ms/step: median over timed blocks, min: fastest block; us/p-step per fluid particle; nb/p: neighbours",
        "per fluid particle; MB: peak traced memory of building + 2 steps; error: the scene's own, run s: the",
        "wall time of that error run.", "", format_table(rows), "",
        "Only the work the scene needs (fastest of 9 round-robin blocks; ratio to the plain block):", "",
        format_work(work), ""]
        + ([f"scenes not in the registry (skipped): {', '.join(skipped)}"] if skipped else []))
    with open(os.path.join(out_dir, "bench.txt"), "w") as fh:
        fh.write(text + "\n")
    print("", file=stream)
    print(text, file=stream)
    import resource
    maxrss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"wrote {csv_path}, {os.path.join(out_dir, 'work.csv')}, {os.path.join(out_dir, 'bench.txt')}"
          + (f", {png}" if have_png else "")
          + f"; total {time.perf_counter() - t_start:.0f} s, process max RSS {maxrss:.0f} MB", file=stream)
    return {"rows": rows, "work": work, "csv": csv_path, "png": png if have_png else None}


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="a subset that runs in under five minutes")
    p.add_argument("--out", default="bench_out", metavar="DIR", help="output directory (CSV, PNG)")
    p.add_argument("--scene", action="append", metavar="NAME", help="only these scenes (repeatable)")
    p.add_argument("--backend", action="append", choices=("numpy", "numba"), help="only these backends")
    p.add_argument("--no-error", action="store_true", help="timing only (skip the error runs)")
    p.add_argument("--budget", type=float, default=None, metavar="S", help="seconds of timed steps per case")
    p.add_argument("--json", action="store_true", help="print one JSON object (the table rows) as the last line")


def cmd_bench(args) -> int:
    from ...errors import ParameterError
    if args.backend:
        bad = [b for b in args.backend if b not in available_backends()]
        if bad:
            raise ParameterError(f"backend {bad[0]!r} is not available here; available: "
                                 f"{', '.join(available_backends())}")
    if args.scene:
        from ...scenes import get_scene
        for s in args.scene:
            get_scene(s)
            if s not in SCENE_SPECS:
                raise ParameterError(f"scene {s!r} has no benchmark spec; with specs: {', '.join(SCENE_SPECS)}")
    if args.budget is not None and not args.budget > 0:
        raise ParameterError(f"--budget must be > 0 s, got {args.budget}")
    res = run_suite(quick=args.quick, out_dir=args.out, scenes=args.scene, backends=args.backend,
                    budget_s=args.budget, with_error=not args.no_error,
                    stream=sys.stderr if getattr(args, "json", False) else sys.stdout)
    if getattr(args, "json", False):
        import dataclasses
        from ..._json import dumps
        rows = [dataclasses.asdict(r) if dataclasses.is_dataclass(r) else r for r in res["rows"]]
        print(dumps({"rows": rows, "csv": res["csv"], "png": res["png"]}))
    return 0


def register_cli(subparsers) -> None:
    """Add ``sphlab bench`` to the CLI."""
    p = subparsers.add_parser("bench", help="benchmark run time and error (table, CSV, Pareto PNG)",
                              description="Benchmark suite: run time against error.")
    _add_arguments(p)
    p.set_defaults(func=cmd_bench)


def main(argv=None) -> int:
    """``python -m sphlab.tools.bench``: the same as ``sphlab bench``."""
    from ...cli import main as cli_main
    return cli_main(["bench", *(sys.argv[1:] if argv is None else argv)])
