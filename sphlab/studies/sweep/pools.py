"""A case (one scene run, its id and record) and the pools that run cases: here, in spawned processes, on Dask."""
from __future__ import annotations

import hashlib
import itertools
import json
import os
import signal
import time
import traceback
from typing import Any, Iterable

from ...errors import ParameterError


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
    from ...scenes import get_scene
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
    from ..._json import clean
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


class _Pool:
    """What every pool shares: ``jobs`` (case id -> what the pool keeps of it), at most ``workers`` at a time.

    ``active`` is True while a case runs in this very process (the serial pool), where a signal must stop it.
    """

    def __init__(self, scene: str, workers: int) -> None:
        self.scene, self.workers = scene, workers
        self.jobs: dict[str, tuple] = {}
        self.active = False

    def free(self) -> int:
        return self.workers - len(self.jobs)

    def busy(self) -> bool:
        return bool(self.jobs)

    def running(self) -> list[str]:
        return list(self.jobs)

    def stop(self) -> None:
        pass


class _SerialPool(_Pool):
    """Runs each case here, at once (its record waits in ``jobs`` for :meth:`wait`)."""

    def submit(self, cid, params, rdir, keep) -> int:
        self.active = True
        try:
            self.jobs[cid] = (run_case(self.scene, params, rdir, keep),)
        finally:
            self.active = False
        return os.getpid()

    def wait(self, timeout) -> list[tuple[str, dict]]:
        out = [(cid, job[0]) for cid, job in self.jobs.items()]
        self.jobs = {}
        return out

    def running(self) -> list[str]:
        return []


class _ProcessPool(_Pool):
    """One spawned process per case, at most ``workers`` at a time; a process that dies is a failed case."""

    def __init__(self, scene: str, workers: int) -> None:
        import multiprocessing as mp
        super().__init__(scene, workers)
        self.ctx = mp.get_context("spawn")

    def submit(self, cid, params, rdir, keep) -> int:
        recv, send = self.ctx.Pipe(duplex=False)
        p = self.ctx.Process(target=_worker_main, args=(send, os.getpid(), self.scene, params, rdir, keep),
                             daemon=True, name=f"sphlab-sweep-{cid[:40]}")
        p.start()
        send.close()
        self.jobs[cid] = (p, recv, params, time.perf_counter())
        return p.pid

    def wait(self, timeout) -> list[tuple[str, dict]]:
        from multiprocessing.connection import wait
        if not self.jobs:
            return []
        objs = [o for p, r, *_ in self.jobs.values() for o in (r, p.sentinel)]
        wait(objs, timeout)
        out = []
        for cid, (p, r, params, t0) in list(self.jobs.items()):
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
            del self.jobs[cid]
            out.append((cid, rec))
        return out

    def stop(self) -> None:
        """Terminate every worker (SIGTERM, then SIGKILL after 5 s) and reap it."""
        for p, *_ in self.jobs.values():
            if p.is_alive():
                p.terminate()
        deadline = time.monotonic() + 5.0
        for p, *_ in self.jobs.values():
            p.join(timeout=max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join(timeout=5)
        for _, r, *_ in self.jobs.values():
            r.close()


class _DaskPool(_Pool):
    """Cases on a dask.distributed cluster (a worker that dies is a failed case, KilledWorker)."""

    def __init__(self, scene: str, workers: int, scheduler: str) -> None:
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError as exc:
            raise ParameterError("a Dask scheduler needs dask.distributed: pip install 'sphlab[dask]'") from exc
        super().__init__(scene, workers)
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

    def submit(self, cid, params, rdir, keep) -> int:
        self.jobs[cid] = (self.client.submit(run_case, self.scene, params, rdir, keep, pure=False), params,
                          time.perf_counter())
        return 0

    def wait(self, timeout) -> list[tuple[str, dict]]:
        from dask.distributed import wait
        if not self.jobs:
            return []
        try:
            wait([f for f, *_ in self.jobs.values()], timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:
            pass
        out = []
        for cid, (f, params, t0) in list(self.jobs.items()):
            if not f.done():
                continue
            try:
                rec = f.result()
            except Exception as exc:      # KilledWorker and the like: the case's worker died
                rec = {"scene": self.scene, "params": dict(params), "id": cid, "status": "failed",
                       "error": f"WorkerDied: {type(exc).__name__}: {exc}", "wall_seconds": time.perf_counter() - t0}
            del self.jobs[cid]
            out.append((cid, rec))
        return out

    def stop(self) -> None:
        for f, *_ in self.jobs.values():
            f.cancel()
        self.close()

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()
