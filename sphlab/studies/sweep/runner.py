"""The :class:`Sweep`: cases claimed, run, recorded one file each, and the table rebuilt from them."""
from __future__ import annotations

import csv
import io as _io
import json
import os
import secrets
import signal
import socket
import sys
import time
from dataclasses import dataclass

from ..._json import clean
from ...errors import ParameterError
from .pools import _DaskPool, _ProcessPool, _SerialPool, case_id

#: seconds between looks at cases that another sweep is running
POLL_S = 0.5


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
        Parameters of each case, merged over ``base`` (the parameters common to all).
    out_dir : str
        Output directory (may be shared with other sweeps).
    scheduler : str
        ``"processes"`` (default), ``"serial"``, ``"dask-local"`` or a Dask scheduler address (``tcp://host:8786``).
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
        from ...scenes import get_scene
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
        from ...io import write_text_atomic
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
        from ...io import _pid_alive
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
        from ...io import write_text_atomic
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

        Cases another live sweep has claimed are waited for (their records read from ``cases/``); with
        ``handle_signals`` a SIGINT/SIGTERM stops the sweep (see the package notes).
        """
        from ...errors import RunInterrupted
        from ...io import check_output_dir, clean_orphan_temps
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
        from ...io import write_text_atomic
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
                              json.dumps(clean(records), indent=1))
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
