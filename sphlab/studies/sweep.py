"""Parameter sweeps: many independent scene runs, in parallel, restartable, safe to share.

Each case is one scene run with a dict of parameters. Cases run on local
processes (one spawned process per case, default), serially, or on a Dask
cluster (``dask.distributed``: a scheduler address or a ``LocalCluster``), so
the same script scales from a laptop to a cluster without new code.

Every finished case is written at once to ``OUT/cases/<id>.json`` (atomically,
under a name unique to the writer); the table of all cases goes to
``OUT/results.json`` and ``OUT/results.csv``, rebuilt from ``cases/`` on every
write (under a file lock), so it lists every case in the directory, whichever
sweep ran it. Re-running a sweep skips cases already finished. A case that
raises (or diverges) is recorded with its error and does not stop the others;
so is a worker process that dies (SIGKILL, out of memory).

Several sweeps may share one ``OUT``: before running a case a sweep claims
it with ``cases/<id>.lock`` (created with ``O_EXCL``, holding its pid and
host); a case claimed by a live sweep is left to it and waited for, a claim
whose process is dead (same host) is taken over. SIGINT/SIGTERM stop a sweep
run with ``handle_signals=True`` (the CLI): its workers are terminated, its
claims released, the table rebuilt, and :class:`~sphlab.errors.RunInterrupted`
raised; workers also die with their parent (Linux ``PR_SET_PDEATHSIG``).
"""
from __future__ import annotations

import csv
import hashlib
import itertools
import json
import os
import secrets
import signal
import socket
import sys
import time
import traceback
from dataclasses import dataclass
from typing import Any, Iterable

from ..errors import ParameterError
from ..validation import split_list

#: seconds between looks at cases that another sweep is running
POLL_S = 0.5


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


def _die_with_parent() -> None:
    """Ask Linux to SIGKILL this process when its parent dies (no orphans even after a SIGKILL of the sweep)."""
    try:
        import ctypes
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL))   # PR_SET_PDEATHSIG
    except (OSError, AttributeError, ValueError):
        pass


def _worker_main(conn, parent: int, scene: str, params: dict, out_dir: str | None, keep_dir: bool) -> None:
    """Body of a case's worker process: run it and send the record back."""
    _die_with_parent()
    if os.getppid() != parent:          # the parent died before the request above took effect
        os._exit(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # a Ctrl-C reaches the whole group: the parent stops us
    rec = run_case(scene, params, out_dir, keep_dir)
    conn.send(rec)
    conn.close()


def _died_record(scene: str, params: dict, exitcode, wall: float) -> dict:
    if exitcode is not None and exitcode < 0:
        try:
            how = f"killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            how = f"killed by signal {-exitcode}"
    else:
        how = f"exit status {exitcode}"
    return {"scene": scene, "params": dict(params), "id": case_id(scene, params), "status": "failed",
            "error": f"WorkerDied: the worker process died ({how}) before it returned a record",
            "wall_seconds": wall}


class _SerialPool:
    """Runs each case here, at once."""

    def __init__(self, scene: str, workers: int) -> None:
        self.scene = scene
        self.done: list[tuple[str, dict]] = []
        self.active = False

    def free(self) -> int:
        return 0 if self.done else 1

    def busy(self) -> bool:
        return bool(self.done)

    def submit(self, cid, params, rdir, keep) -> int:
        self.active = True
        try:
            self.done.append((cid, run_case(self.scene, params, rdir, keep)))
        finally:
            self.active = False
        return os.getpid()

    def wait(self, timeout) -> list[tuple[str, dict]]:
        out, self.done = self.done, []
        return out

    def running(self) -> list[str]:
        return []

    def stop(self) -> None:
        pass


class _ProcessPool:
    """One spawned process per case, at most ``workers`` at a time; a process that dies is a failed case."""

    def __init__(self, scene: str, workers: int) -> None:
        import multiprocessing as mp
        self.scene = scene
        self.workers = workers
        self.ctx = mp.get_context("spawn")
        self.procs: dict[str, tuple] = {}
        self.active = False

    def free(self) -> int:
        return self.workers - len(self.procs)

    def busy(self) -> bool:
        return bool(self.procs)

    def submit(self, cid, params, rdir, keep) -> int:
        recv, send = self.ctx.Pipe(duplex=False)
        p = self.ctx.Process(target=_worker_main, args=(send, os.getpid(), self.scene, params, rdir, keep),
                             daemon=True, name=f"sphlab-sweep-{cid[:40]}")
        p.start()
        send.close()
        self.procs[cid] = (p, recv, params, time.perf_counter())
        return p.pid

    def wait(self, timeout) -> list[tuple[str, dict]]:
        from multiprocessing.connection import wait
        if not self.procs:
            return []
        objs = [o for p, r, *_ in self.procs.values() for o in (r, p.sentinel)]
        wait(objs, timeout)
        out = []
        for cid, (p, r, params, t0) in list(self.procs.items()):
            rec = None
            try:
                if r.poll():
                    rec = r.recv()
            except (EOFError, OSError):
                rec = None
            if rec is None and p.is_alive():
                continue
            p.join(timeout=5)
            if rec is None:
                rec = _died_record(self.scene, params, p.exitcode, time.perf_counter() - t0)
            r.close()
            del self.procs[cid]
            out.append((cid, rec))
        return out

    def running(self) -> list[str]:
        return list(self.procs)

    def stop(self) -> None:
        """Terminate every worker (SIGTERM, then SIGKILL after 5 s) and reap it."""
        for p, *_ in self.procs.values():
            if p.is_alive():
                p.terminate()
        deadline = time.monotonic() + 5.0
        for p, *_ in self.procs.values():
            p.join(timeout=max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join(timeout=5)
        for _, r, *_ in self.procs.values():
            r.close()


class _DaskPool:
    """Cases on a dask.distributed cluster (a worker that dies is a failed case, KilledWorker)."""

    def __init__(self, scene: str, workers: int, scheduler: str) -> None:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError as exc:
            raise ParameterError("a Dask scheduler needs dask.distributed: pip install 'sphlab[dask]'") from exc
        self.scene = scene
        self.workers = workers
        self.cluster = None
        if scheduler == "dask-local":
            self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                        dashboard_address=None)
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(scheduler, timeout="20s")
            except (ValueError, OSError, TimeoutError) as exc:
                raise ParameterError(f"--scheduler: cannot connect to {scheduler!r} (a Dask scheduler "
                                     f"address such as tcp://host:8786): {exc}") from None
            self.workers = max(workers, len(self.client.scheduler_info().get("workers", {})) or workers)
        self.futs: dict[str, tuple] = {}
        self.active = False

    def free(self) -> int:
        return self.workers - len(self.futs)

    def busy(self) -> bool:
        return bool(self.futs)

    def submit(self, cid, params, rdir, keep) -> int:
        self.futs[cid] = (self.client.submit(run_case, self.scene, params, rdir, keep, pure=False), params,
                          time.perf_counter())
        return 0

    def wait(self, timeout) -> list[tuple[str, dict]]:
        from dask.distributed import wait
        if not self.futs:
            return []
        try:
            wait([f for f, *_ in self.futs.values()], timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:
            pass
        out = []
        for cid, (f, params, t0) in list(self.futs.items()):
            if not f.done():
                continue
            try:
                rec = f.result()
            except Exception as exc:      # KilledWorker and the like: the case's worker died
                rec = {"scene": self.scene, "params": dict(params), "id": cid, "status": "failed",
                       "error": f"WorkerDied: {type(exc).__name__}: {exc}", "wall_seconds": time.perf_counter() - t0}
            del self.futs[cid]
            out.append((cid, rec))
        return out

    def running(self) -> list[str]:
        return list(self.futs)

    def stop(self) -> None:
        for f, *_ in self.futs.values():
            f.cancel()
        self.close()

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _sort_key(rec: dict):
    """Table order: scene, then the parameters by name with numbers in numeric order."""
    items = []
    for k, v in sorted((rec.get("params") or {}).items()):
        num = isinstance(v, (int, float)) and not isinstance(v, bool)
        items.append((k, (0, float(v), "") if num else (1, 0.0, str(v))))
    return (str(rec.get("scene", "")), items, str(rec.get("id", "")))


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
        Output directory (may be shared with other sweeps).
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
        if not isinstance(self.workers, int) or isinstance(self.workers, bool) or self.workers < 1:
            raise ParameterError(f"workers must be an integer >= 1, got {self.workers!r}")
        self._started = time.time()

    # --- files -----------------------------------------------------------------
    def _case_path(self, cid: str) -> str:
        return os.path.join(self.out_dir, "cases", f"{cid}.json")

    def _lock_path(self, cid: str) -> str:
        return os.path.join(self.out_dir, "cases", f"{cid}.lock")

    @staticmethod
    def _read(path: str):
        try:
            with open(path) as fh:
                return json.load(fh)
        except (OSError, ValueError, RecursionError):
            return None

    def finished(self) -> dict[str, dict]:
        """Records of cases already finished successfully (skipped on re-run)."""
        out = {}
        for params in self.full_cases:
            cid = case_id(self.scene, params)
            rec = self._read(self._case_path(cid))
            if isinstance(rec, dict) and rec.get("status") == "ok":
                out[cid] = rec
        return out

    def _done_elsewhere(self, cid: str) -> dict | None:
        """The record of ``cid`` if it is finished: ok, or failed by a run since this sweep started."""
        rec = self._read(self._case_path(cid))
        if not isinstance(rec, dict):
            return None
        if rec.get("status") == "ok" or float(rec.get("finished_at", 0.0)) >= self._started:
            return rec
        return None

    def _write_case(self, rec: dict) -> None:
        from ..io import write_text_atomic
        rec = {**rec, "finished_at": time.time()}
        path = self._case_path(rec["id"])
        os.makedirs(os.path.dirname(path), exist_ok=True)
        write_text_atomic(path, json.dumps(rec, indent=1))

    # --- claims ----------------------------------------------------------------
    def _holder(self, cid: str) -> dict | None:
        info = self._read(self._lock_path(cid))
        return info if isinstance(info, dict) else None

    def _stale(self, path: str, info: dict | None) -> bool:
        """A claim whose process is gone: same host and pid not alive (or an empty claim older than a minute)."""
        from ..io import _pid_alive
        if info is None:
            try:
                return time.time() - os.path.getmtime(path) > 60.0
            except OSError:
                return False
        if info.get("host") != socket.gethostname():
            return False            # another machine's process: cannot be checked from here
        return not _pid_alive(int(info.get("pid", -1)))

    def _claim(self, cid: str) -> bool:
        """Claim ``cid`` for this process (``O_EXCL`` lock file); take over a stale claim."""
        path = self._lock_path(cid)
        info = {"pid": os.getpid(), "host": socket.gethostname(), "since": time.time()}
        for _ in range(3):
            try:
                fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            except FileExistsError:
                held = self._holder(cid)
                if not self._stale(path, held):
                    return False
                aside = f"{path}.stale-{os.getpid()}-{secrets.token_hex(4)}"
                try:
                    os.rename(path, aside)        # only one breaker can move a given file away
                except FileNotFoundError:
                    continue
                moved = self._read(aside)
                if moved != held and not self._stale(aside, moved if isinstance(moved, dict) else None):
                    try:                          # a fresh claim replaced the stale one meanwhile: give it back
                        os.link(aside, path)
                    except OSError:
                        pass
                    os.unlink(aside)
                    return False
                os.unlink(aside)
                continue
            with os.fdopen(fd, "w") as fh:
                json.dump(info, fh)
            return True
        return False

    def _note_worker(self, cid: str, worker_pid: int) -> None:
        from ..io import write_text_atomic
        info = {"pid": os.getpid(), "host": socket.gethostname(), "since": time.time(), "worker_pid": worker_pid}
        try:
            write_text_atomic(self._lock_path(cid), json.dumps(info))
        except OSError:
            pass

    def _release(self, cid: str) -> None:
        held = self._holder(cid)
        if held is None or held.get("pid") == os.getpid():
            try:
                os.unlink(self._lock_path(cid))
            except FileNotFoundError:
                pass

    # --- running ---------------------------------------------------------------
    def _pool(self):
        if self.scheduler == "serial" or (self.scheduler == "processes" and self.workers == 1):
            return _SerialPool(self.scene, 1)
        if self.scheduler == "processes":
            return _ProcessPool(self.scene, self.workers)
        return _DaskPool(self.scene, self.workers, self.scheduler)

    def run(self, progress: bool | None = None, log=sys.stderr, handle_signals: bool = False) -> list[dict]:
        """Run the unfinished cases; return the records of this sweep's cases in case order.

        Cases another live sweep has claimed are waited for (their records
        are taken from ``cases/``). With ``handle_signals`` a SIGINT/SIGTERM
        stops the sweep: workers terminated, claims released, the table
        rebuilt, then :class:`~sphlab.errors.RunInterrupted`.
        """
        from ..errors import RunInterrupted
        from ..io import check_output_dir, clean_orphan_temps
        check_output_dir(self.out_dir, "--out")
        cases_dir = os.path.join(self.out_dir, "cases")
        os.makedirs(cases_dir, exist_ok=True)
        for d in (self.out_dir, cases_dir):
            clean_orphan_temps(d)
        self._started = time.time()
        done = self.finished()
        params_of = {case_id(self.scene, p): p for p in self.full_cases}
        pending = [cid for cid in params_of if cid not in done]
        if log is not None:
            print(f"sweep {self.scene}: {len(self.full_cases)} cases, {len(done)} already finished, "
                  f"{len(pending)} to run on {self.scheduler}", file=log)
        records = dict(done)
        run_dir = os.path.join(self.out_dir, "runs") if self.keep_runs else None
        pool = self._pool()
        stop: list[int] = []

        def _handler(signum, frame):
            stop.append(signum)
            if pool.active:            # a case running in this process (serial): stop it now
                raise KeyboardInterrupt
        old = {}
        if handle_signals:
            for sig in (signal.SIGINT, signal.SIGTERM):
                try:
                    old[sig] = signal.signal(sig, _handler)
                except ValueError:
                    pass
        waiting: set[str] = set()
        n_run = 0
        n_total = len(pending)
        try:
            while pending or pool.busy():
                if stop:
                    raise KeyboardInterrupt
                for cid in list(pending):
                    if pool.free() <= 0 or stop:
                        break
                    rec = self._done_elsewhere(cid)
                    if rec is None and self._claim(cid):
                        rec = self._done_elsewhere(cid)     # finished between our look and our claim
                        if rec is None:
                            pending.remove(cid)
                            rdir = None if run_dir is None else os.path.join(run_dir, cid)
                            self._note_worker(cid, os.getpid())
                            wpid = pool.submit(cid, params_of[cid], rdir, run_dir is not None)
                            if wpid and wpid != os.getpid():
                                self._note_worker(cid, wpid)
                            continue
                        self._release(cid)
                    if rec is not None:
                        pending.remove(cid)
                        records[cid] = rec
                        if log is not None:
                            print(f"  {cid}: {rec['status']} (run by another sweep)", file=log)
                        continue
                    if cid not in waiting and log is not None:
                        held = self._holder(cid) or {}
                        print(f"  {cid}: being run by pid {held.get('pid', '?')} on {held.get('host', '?')} "
                              "(another sweep); waiting for it", file=log)
                    waiting.add(cid)
                finished = pool.wait(POLL_S)
                for cid, rec in finished:
                    self._write_case(rec)
                    self._release(cid)
                    records[cid] = rec
                    n_run += 1
                    self._write_table()
                    if log is not None:
                        status = rec["status"] if rec["status"] == "ok" else f"FAILED ({rec.get('error', '')[:120]})"
                        print(f"  [{n_run}/{n_total}] {cid}: {status} in {rec.get('wall_seconds', 0):.1f} s", file=log)
                if not finished and not pool.busy() and pending:
                    time.sleep(POLL_S)           # every pending case is another sweep's: look again later
        except KeyboardInterrupt:
            running = pool.running()
            pool.stop()
            for cid in running:
                self._release(cid)
            self._write_table()
            signum = stop[0] if stop else int(signal.SIGINT)
            name = signal.Signals(signum).name
            raise RunInterrupted(f"sweep stopped by {name}: {n_run} case(s) finished and recorded, "
                                 f"{len(running)} stopped and not recorded (their claims released), "
                                 f"{len(pending)} not started; rerun the same command to run the rest",
                                 signum=signum) from None
        finally:
            for sig, h in old.items():
                signal.signal(sig, h)
            if isinstance(pool, _DaskPool) and not stop:
                pool.close()
        self._write_table()
        return [records[cid] for cid in params_of if cid in records]

    def _write_table(self) -> None:
        """Rebuild ``results.json``/``results.csv`` from every record in ``cases/`` (under a lock, atomically)."""
        from ..io import write_text_atomic
        import io as _io
        cases_dir = os.path.join(self.out_dir, "cases")
        lock = open(os.path.join(self.out_dir, "results.lock"), "a")
        try:
            try:
                import fcntl
                fcntl.flock(lock.fileno(), fcntl.LOCK_EX)   # released on close, and by the kernel if we die
            except (ImportError, OSError):
                pass
            records = []
            cache = self.__dict__.setdefault("_table_cache", {})
            for name in sorted(os.listdir(cases_dir)) if os.path.isdir(cases_dir) else []:
                if name.endswith(".json") and not name.startswith("."):
                    path = os.path.join(cases_dir, name)
                    try:
                        st = os.stat(path)
                    except OSError:
                        continue
                    key = (st.st_mtime_ns, st.st_size, st.st_ino)
                    hit = cache.get(name)
                    if hit is None or hit[0] != key:        # read a case file again only when it changed
                        hit = cache[name] = (key, self._read(path))
                    rec = hit[1]
                    if isinstance(rec, dict) and "id" in rec and "status" in rec:
                        records.append(rec)
            records.sort(key=_sort_key)
            write_text_atomic(os.path.join(self.out_dir, "results.json"),
                              json.dumps(clean_records(records), indent=1))
            rows = [flatten(r) for r in records]
            keys: list[str] = []
            for r in rows:
                keys += [k for k in r if k not in keys]
            buf = _io.StringIO()
            w = csv.DictWriter(buf, fieldnames=keys)
            w.writeheader()
            for r in rows:
                w.writerow(r)
            write_text_atomic(os.path.join(self.out_dir, "results.csv"), buf.getvalue())
        finally:
            lock.close()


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
    from ..errors import RunInterrupted
    try:
        recs = sw.run(handle_signals=True)
    except RunInterrupted as exc:
        print(f"sphlab: {exc}; table in {os.path.join(out, 'results.csv')}", file=sys.stderr)
        return 128 + int(exc.signum)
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
