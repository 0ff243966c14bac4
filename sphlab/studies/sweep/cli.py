"""``sphlab sweep SCENE --NAME v1,v2 ...``: the command line of a sweep."""
from __future__ import annotations

import os
import sys

from ...errors import ParameterError
from ...validation import split_list
from .pools import grid
from .runner import Sweep, flatten


def _split_values(param, text: str) -> list:
    """The values of a swept parameter: at least one, each once (a repeated value would run its case twice)."""
    values = [param.parse(v) for v in split_list(text)]
    if not values:
        raise ParameterError(f"parameter '{param.name}': empty list of values to sweep (give v1,v2,...)")
    seen = []
    for v in values:
        if v in seen:
            raise ParameterError(f"parameter '{param.name}': value {v!r} given twice in the sweep list")
        seen.append(v)
    return values


def cmd_sweep(args, extra: list[str]) -> int:
    from ...scenes import get_scene
    cls = get_scene(args.scene)
    table = cls.param_table()
    axes: dict[str, list] = {}

    def resolve(name: str) -> str:
        n = name.replace("-", "_")
        for cand in (n, n[:-1] if n.endswith("s") else None, getattr(cls, "sweep_aliases", {}).get(n)):
            if cand and cand in table:
                return cand
        raise ParameterError(f"scene {cls.name!r} has no parameter {name!r} to sweep; valid: {', '.join(sorted(table))}")

    given = []                                    # (name as given, its values): --grid NAME=V1,V2 and --NAME V1,V2
    for g in args.grid or []:
        if "=" not in g:
            raise ParameterError(f"--grid expects name=v1,v2,..., got {g!r}")
        given.append(tuple(s.strip() for s in g.split("=", 1)))
    it = iter(extra)
    for tok in it:
        if not tok.startswith("--"):
            raise ParameterError(f"unexpected argument {tok!r}")
        name, _, val = tok[2:].partition("=")
        if not val:
            val = next(it, None)
            if val is None:
                raise ParameterError(f"option --{name} needs a comma-separated list of values")
        given.append((name, val))
    for name, val in given:
        k = resolve(name)
        if k in axes:
            raise ParameterError(f"parameter '{k}' is swept twice (--grid / --{name}); give its values once")
        axes[k] = _split_values(table[k], val)
    base = {}
    for a in args.set or []:
        if "=" not in a:
            raise ParameterError(f"--set expects name=value, got {a!r}")
        k, v = a.split("=", 1)
        k = resolve(k.strip())
        if k in axes:
            raise ParameterError(f"--set {k}: '{k}' is swept (--grid / --{k}); a fixed value would be overridden")
        if k in base:
            raise ParameterError(f"--set {k} given twice")
        base[k] = table[k].parse(v)
    if not axes:
        raise ParameterError("nothing to sweep: give --grid name=v1,v2 or --NAME v1,v2")
    scheduler, workers = "processes", args.workers
    if args.dask_local:
        scheduler, workers = "dask-local", args.dask_local
    elif args.scheduler:
        scheduler = args.scheduler
    out = args.out or os.path.join("runs", f"sweep_{cls.name}")
    sw = Sweep(cls.name, grid(**axes), out, base=base, scheduler=scheduler, workers=workers,
               keep_runs=args.keep_runs)
    from ...errors import RunInterrupted
    try:
        recs = sw.run(handle_signals=True)
    except RunInterrupted as exc:
        print(f"sphlab: {exc}; table in {os.path.join(out, 'results.csv')}", file=sys.stderr)
        return 128 + int(exc.signum)
    n_ok = sum(r["status"] == "ok" for r in recs)
    if args.json:
        from ..._json import dumps
        print(dumps({"scene": cls.name, "cases": len(recs), "ok": n_ok, "failed": len(recs) - n_ok,
                     "out_dir": out, "results": [flatten(r) for r in recs]}))
    else:
        print(f"{n_ok}/{len(recs)} cases ok; table in {os.path.join(out, 'results.csv')}")
    return 0 if n_ok == len(recs) else 1


def register_cli(sub) -> None:
    p = sub.add_parser("sweep", help="run a parameter sweep of a scene in parallel (processes or Dask)",
                       description="Sweep scene parameters: --NAME v1,v2 (e.g. --speeds 1e-3,1e-2) or "
                                   "--grid NAME=v1,v2; every combination is one case.")
    p.add_argument("scene")
    p.add_argument("--grid", action="append", metavar="NAME=V1,V2", help="a swept parameter (repeatable)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="a fixed parameter (repeatable)")
    p.add_argument("--out", metavar="DIR", help="output directory (default runs/sweep_SCENE)")
    p.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")
    p.add_argument("--dask-local", type=int, metavar="N", help="run on a dask.distributed LocalCluster of N workers")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask scheduler at ADDRESS")
    p.add_argument("--keep-runs", action="store_true", help="keep each case's run directory")
    p.add_argument("--json", action="store_true", help="print one JSON summary as the last line")
    p.set_defaults(func=None, sweep=True)
