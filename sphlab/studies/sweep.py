"""Parameter sweeps: many independent scene runs, in parallel, restartable.

Each case is one scene run with a dict of parameters. Cases run on local
processes (``concurrent.futures``, default), serially, or on a Dask cluster
(``dask.distributed``: a scheduler address or a ``LocalCluster``), so the same
script scales from a laptop to a cluster without new code.

Every finished case is written at once to ``OUT/cases/<id>.json``; the table
of all cases goes to ``OUT/results.json`` and ``OUT/results.csv``. Re-running
a sweep skips cases already finished. A case that raises (or diverges) is
recorded with its error and does not stop the others.
"""
from __future__ import annotations

import csv
import hashlib
import itertools
import json
import os
import sys
import time
import traceback
from dataclasses import dataclass
from typing import Any, Iterable

from ..errors import ParameterError
from ..validation import split_list


def case_id(scene: str, params: dict) -> str:
    """A stable, readable identifier of a case (scene + sorted parameters)."""
    items = sorted(params.items())
    text = json.dumps([scene, items], sort_keys=True, default=str)
    digest = hashlib.sha1(text.encode()).hexdigest()[:10]
    short = "_".join(f"{k}-{v:g}" if isinstance(v, float) else f"{k}-{v}" for k, v in items)[:80]
    safe = "".join(ch if ch.isalnum() or ch in "-_.+" else "-" for ch in short)
    return f"{scene}_{safe}_{digest}" if safe else f"{scene}_{digest}"


def run_case(scene: str, params: dict, out_dir: str | None = None, keep_dir: bool = False) -> dict:
    """Run one case and return its record; never raises (errors are recorded)."""
    from ..scenes import get_scene
    t0 = time.perf_counter()
    rec: dict[str, Any] = {"scene": scene, "params": dict(params), "id": case_id(scene, params)}
    try:
        cls = get_scene(scene)
        res = cls(**params).run(out_dir=out_dir if keep_dir else None, progress=False)
        rec.update(status="ok", n_particles=res.n_particles, steps=res.steps, t_end=res.t_end,
                   wall_seconds=res.wall_seconds, measured=res.measured)
    except Exception as exc:  # recorded, so that one case never stops a sweep
        rec.update(status="failed", error=f"{type(exc).__name__}: {exc}",
                   traceback=traceback.format_exc(limit=5), wall_seconds=time.perf_counter() - t0)
    from .._json import clean
    return clean(rec)


def grid(**axes: Iterable) -> list[dict]:
    """Cartesian product of parameter lists: ``grid(speed=[1, 2], eta_star=[0, 3e-3])``."""
    names = list(axes)
    return [dict(zip(names, combo)) for combo in itertools.product(*[list(axes[n]) for n in names])]


@dataclass
class Sweep:
    """A set of cases of one scene.

    Parameters
    ----------
    scene : str
        Scene name.
    cases : list of dict
        Parameters of each case (merged over ``base``).
    out_dir : str
        Output directory.
    base : dict
        Parameters common to all cases.
    scheduler : str
        ``"processes"`` (default), ``"serial"``, ``"dask-local"`` or a Dask
        scheduler address (``tcp://host:8786``).
    workers : int
        Local processes / LocalCluster workers.
    keep_runs : bool
        Keep each case's run directory (snapshots, result.json) under ``OUT/runs``.
    """

    scene: str
    cases: list
    out_dir: str
    base: dict | None = None
    scheduler: str = "processes"
    workers: int = 2
    keep_runs: bool = False

    def __post_init__(self) -> None:
        from ..scenes import get_scene
        cls = get_scene(self.scene)
        self.base = dict(self.base or {})
        self.full_cases = []
        for c in self.cases:
            params = {**self.base, **c}
            cls(**params)  # validate every case before anything runs
            self.full_cases.append(params)
        if not isinstance(self.workers, int) or self.workers < 1:
            raise ParameterError(f"workers must be an integer >= 1, got {self.workers!r}")

    def _case_path(self, cid: str) -> str:
        return os.path.join(self.out_dir, "cases", f"{cid}.json")

    def finished(self) -> dict[str, dict]:
        """Records of cases already finished successfully (skipped on re-run)."""
        out = {}
        for params in self.full_cases:
            cid = case_id(self.scene, params)
            path = self._case_path(cid)
            if os.path.isfile(path):
                try:
                    with open(path) as fh:
                        rec = json.load(fh)
                except (OSError, ValueError):
                    continue
                if rec.get("status") == "ok":
                    out[cid] = rec
        return out

    def _write_case(self, rec: dict) -> None:
        path = self._case_path(rec["id"])
        os.makedirs(os.path.dirname(path), exist_ok=True)
        tmp = path + ".tmp"
        with open(tmp, "w") as fh:
            json.dump(rec, fh, indent=1)
        os.replace(tmp, path)

    def run(self, progress: bool | None = None, log=sys.stderr) -> list[dict]:
        """Run the unfinished cases; return all records in case order."""
        os.makedirs(self.out_dir, exist_ok=True)
        done = self.finished()
        todo = [p for p in self.full_cases if case_id(self.scene, p) not in done]
        if log is not None:
            print(f"sweep {self.scene}: {len(self.full_cases)} cases, {len(done)} already finished, "
                  f"{len(todo)} to run on {self.scheduler}", file=log)
        records = dict(done)
        run_dir = os.path.join(self.out_dir, "runs") if self.keep_runs else None
        for k, rec in enumerate(self._execute(todo, run_dir)):
            records[rec["id"]] = rec
            self._write_case(rec)
            if log is not None:
                status = rec["status"] if rec["status"] == "ok" else f"FAILED ({rec.get('error', '')[:120]})"
                print(f"  [{k + 1}/{len(todo)}] {rec['id']}: {status} in {rec.get('wall_seconds', 0):.1f} s",
                      file=log)
        ordered = [records[case_id(self.scene, p)] for p in self.full_cases if case_id(self.scene, p) in records]
        self._write_table(ordered)
        return ordered

    def _execute(self, todo: list[dict], run_dir: str | None):
        def rdir(p):
            return None if run_dir is None else os.path.join(run_dir, case_id(self.scene, p))
        if not todo:
            return
        if self.scheduler == "serial" or (self.scheduler == "processes" and self.workers == 1):
            for p in todo:
                yield run_case(self.scene, p, rdir(p), run_dir is not None)
            return
        if self.scheduler == "processes":
            from concurrent.futures import ProcessPoolExecutor, as_completed
            import multiprocessing as mp
            ctx = mp.get_context("spawn")
            with ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx) as ex:
                futs = [ex.submit(run_case, self.scene, p, rdir(p), run_dir is not None) for p in todo]
                for f in as_completed(futs):
                    yield f.result()
            return
        try:
            from dask.distributed import Client, LocalCluster, as_completed as das_completed
        except ImportError as exc:
            raise ParameterError("a Dask scheduler needs dask.distributed: pip install 'sphlab[dask]'") from exc
        cluster = None
        if self.scheduler == "dask-local":
            cluster = LocalCluster(n_workers=self.workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        else:
            try:
                client = Client(self.scheduler, timeout="20s")
            except (ValueError, OSError, TimeoutError) as exc:
                raise ParameterError(f"--scheduler: cannot connect to {self.scheduler!r} (a Dask scheduler "
                                     f"address such as tcp://host:8786): {exc}") from None
        try:
            futs = [client.submit(run_case, self.scene, p, rdir(p), run_dir is not None, pure=False) for p in todo]
            for f in das_completed(futs):
                yield f.result()
        finally:
            client.close()
            if cluster is not None:
                cluster.close()

    def _write_table(self, records: list[dict]) -> None:
        with open(os.path.join(self.out_dir, "results.json"), "w") as fh:
            json.dump(clean_records(records), fh, indent=1)
        rows = [flatten(r) for r in records]
        keys: list[str] = []
        for r in rows:
            keys += [k for k in r if k not in keys]
        with open(os.path.join(self.out_dir, "results.csv"), "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            for r in rows:
                w.writerow(r)


def clean_records(records):
    from .._json import clean
    return clean(records)


def flatten(rec: dict) -> dict:
    """A case record as one flat row (lists summarised, traceback dropped)."""
    row = {"id": rec["id"], "status": rec["status"]}
    row.update({f"param.{k}": v for k, v in rec.get("params", {}).items()})
    for k in ("n_particles", "steps", "t_end", "wall_seconds", "error"):
        if k in rec:
            row[k] = rec[k]
    for k, v in rec.get("measured", {}).items():
        if isinstance(v, (list, dict)):
            continue
        row[k] = v
    return row


# --- CLI -----------------------------------------------------------------------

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
    from ..scenes import get_scene
    cls = get_scene(args.scene)
    table = cls.param_table()
    axes: dict[str, list] = {}

    def resolve(name: str) -> str:
        n = name.replace("-", "_")
        for cand in (n, n[:-1] if n.endswith("s") else None, getattr(cls, "sweep_aliases", {}).get(n)):
            if cand and cand in table:
                return cand
        raise ParameterError(f"scene {cls.name!r} has no parameter {name!r} to sweep; valid: {', '.join(sorted(table))}")

    for g in args.grid or []:
        if "=" not in g:
            raise ParameterError(f"--grid expects name=v1,v2,..., got {g!r}")
        k, v = g.split("=", 1)
        k = resolve(k.strip())
        if k in axes:
            raise ParameterError(f"parameter '{k}' is swept twice (--grid / --{k}); give its values once")
        axes[k] = _split_values(table[k], v)
    it = iter(extra)
    for tok in it:
        if not tok.startswith("--"):
            raise ParameterError(f"unexpected argument {tok!r}")
        name, _, val = tok[2:].partition("=")
        if not val:
            try:
                val = next(it)
            except StopIteration:
                raise ParameterError(f"option --{name} needs a comma-separated list of values") from None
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
    recs = sw.run()
    n_ok = sum(r["status"] == "ok" for r in recs)
    if args.json:
        from .._json import dumps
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
