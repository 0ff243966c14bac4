"""Observers: things that run alongside the step loop.

An :class:`Observer` is called every ``every`` steps, or every ``interval``
seconds of simulated time, or every ``wall_interval`` seconds of wall time.
Snapshot writers, time-series recorders, checkpoints and progress bars are
all observers; a plain callable ``f(solver)`` is wrapped to run every step.
"""
from __future__ import annotations

import math
import os
import time as _time
from typing import Callable

import numpy as np

from .validation import check_int, check_positive


class Observer:
    """Base class. Override :meth:`__call__` (and optionally start/finish)."""

    def __init__(self, every: int | None = None, interval: float | None = None,
                 wall_interval: float | None = None) -> None:
        self.every = None if every is None else check_int("every", every, 1)
        self.interval = None if interval is None else check_positive("interval", interval, "s")
        self.wall_interval = None if wall_interval is None else check_positive("wall_interval", wall_interval, "s")
        self._next_t = None
        self._next_wall = None

    def start(self, solver) -> None:
        """Called once before the first step of :meth:`Solver.run`.

        A fresh run (step 0) fires interval observers at once. A continued run
        (``step_count > 0``, e.g. after ``--resume``) keeps the uninterrupted
        schedule instead: the next firing is the next multiple of ``interval``
        after ``solver.t`` (the schedule's origin is t = 0).
        """
        if self.wall_interval is not None:
            self._next_wall = _time.perf_counter() + self.wall_interval
        if self.interval is not None:
            if solver.step_count == 0:
                self._next_t = solver.t
                self.maybe(solver)
            else:
                self._next_t = self.interval * (math.floor(solver.t / self.interval + 1e-9) + 1)

    def due(self, solver) -> bool:
        if self.every is not None and solver.step_count % self.every == 0:
            return True
        if self.interval is not None and self._next_t is not None and solver.t >= self._next_t - 1e-15:
            # the firings passed over in one go (a step longer than the interval): a loop here would run
            # t/interval times, forever once the interval is below the float resolution of t
            k = math.floor((solver.t + 1e-15 - self._next_t) / self.interval) + 1
            nxt = self._next_t + self.interval if k <= 1 else self._next_t + k * self.interval
            self._next_t = nxt if nxt > solver.t else math.nextafter(solver.t, math.inf)
            return True
        if self.wall_interval is not None and _time.perf_counter() >= self._next_wall:
            self._next_wall = _time.perf_counter() + self.wall_interval
            return True
        return self.every is None and self.interval is None and self.wall_interval is None

    def maybe(self, solver) -> None:
        if self.due(solver):
            self(solver)

    def __call__(self, solver) -> None:  # pragma: no cover - interface
        pass

    def finish(self, solver) -> None:
        pass

    def record_state(self) -> dict | None:
        """What this observer has recorded, JSON-serialisable, for a checkpoint (None: nothing to keep).

        Observers that accumulate measurements (time series, samples) override
        this and :meth:`restore_state`, so that a run continued from a
        checkpoint measures over its whole history, not only the continued part.
        """
        return None

    def restore_state(self, state: dict) -> None:
        """Take back what :meth:`record_state` returned (from a checkpoint)."""


class SampleRecorder(Observer):
    """An observer whose measurements are a list of dicts, ``self.samples``; kept across checkpoints."""

    samples: list

    def record_state(self) -> dict:
        return {"samples": list(self.samples)}

    def restore_state(self, state: dict) -> None:
        self.samples = list(state["samples"])


class _FunctionObserver(Observer):
    def __init__(self, fn: Callable) -> None:
        super().__init__()
        self.fn = fn

    def __call__(self, solver):
        self.fn(solver)


def as_observer(obj) -> Observer:
    if isinstance(obj, Observer):
        return obj
    if callable(obj):
        return _FunctionObserver(obj)
    from .errors import ParameterTypeError
    raise ParameterTypeError(f"callbacks must be Observers or callables, got {type(obj).__name__}")


class TimeSeries(Observer):
    """Record named scalar/array quantities ``f(solver)`` over time.

    ``series.data["t"]`` holds the times (s); ``series.data[name]`` the values.
    """

    def __init__(self, quantities: dict[str, Callable], every: int | None = None,
                 interval: float | None = None) -> None:
        super().__init__(every=every, interval=interval)
        self.quantities = dict(quantities)
        self.data: dict[str, list] = {"t": [], "step": [], **{k: [] for k in self.quantities}}

    def __call__(self, solver):
        self.data["t"].append(solver.t)
        self.data["step"].append(solver.step_count)
        for k, f in self.quantities.items():
            self.data[k].append(f(solver))

    def arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v) for k, v in self.data.items()}

    def record_state(self) -> dict:
        return {"data": {k: list(v) for k, v in self.data.items()}}

    def restore_state(self, state: dict) -> None:
        data = state["data"]
        missing = set(self.data) - set(data)
        if missing:
            from .errors import SnapshotError
            raise SnapshotError(f"the checkpoint's time series lacks {sorted(missing)}")
        self.data = {k: list(data[k]) for k in self.data}


class SnapshotWriter(Observer):
    """Write ``.npz`` snapshots and/or VTK frames with a ``.pvd`` index.

    Parameters
    ----------
    out_dir : str
        Directory for ``snap_XXXXXX.npz`` / ``frame_XXXXXX.vtp`` and ``<name>.pvd``.
    formats : tuple
        Any of ``"npz"``, ``"vtk"``.
    """

    def __init__(self, out_dir: str, every: int | None = None, interval: float | None = None,
                 formats=("npz",), name: str = "particles") -> None:
        super().__init__(every=every, interval=interval)
        bad = set(formats) - {"npz", "vtk"}
        if bad:
            from .errors import ParameterError
            raise ParameterError(f"unknown snapshot format(s) {sorted(bad)}; valid: npz, vtk")
        self.out_dir = os.fspath(out_dir)
        self.formats = tuple(formats)
        self.name = name
        self.frames: list[tuple[float, str]] = []
        self.files: list[str] = []
        self._count = 0

    def start(self, solver):
        """On a continued run, carry on the numbering (and the ``.pvd`` index) of the interrupted one."""
        if solver.step_count > 0:
            if self.interval is not None:
                self._count = int(math.floor(solver.t / self.interval + 1e-9)) + 1
            elif self.every is not None:
                self._count = solver.step_count // self.every
            pvd = os.path.join(self.out_dir, f"{self.name}.pvd")
            if "vtk" in self.formats and os.path.isfile(pvd):
                from .io import read_pvd
                self.frames = [(t, f) for t, f in read_pvd(pvd) if t <= solver.t * (1 + 1e-12)]
        super().start(solver)

    def __call__(self, solver):
        from .io import OutputError, save_snapshot, write_pvd, write_vtp
        k = self._count
        try:
            os.makedirs(self.out_dir, exist_ok=True)
            if "npz" in self.formats:
                self.files.append(save_snapshot(os.path.join(self.out_dir, f"snap_{k:06d}.npz"), solver))
            if "vtk" in self.formats:
                f = write_vtp(os.path.join(self.out_dir, f"frame_{k:06d}.vtp"), solver.particles, solver.t)
                self.frames.append((solver.t, f))
                write_pvd(os.path.join(self.out_dir, f"{self.name}.pvd"), self.frames)
        except OSError as exc:
            raise OutputError(f"could not write snapshot {k} (t = {solver.t:.6g} s) in {self.out_dir}: "
                              f"{type(exc).__name__}: {exc}") from exc
        self._count += 1


class Checkpointer(Observer):
    """Periodic atomic checkpoints (``checkpoint.npz``) for ``--resume``; also one at the end.

    Parameters
    ----------
    out_dir : str
        Directory of ``checkpoint.npz`` (replaced atomically each time).
    every : int, optional
        Steps between checkpoints.
    wall_interval : float, optional
        Wall-clock seconds between checkpoints (either or both may be given;
        with neither, only the final checkpoint is written).
    meta : dict, optional
        JSON-serialisable metadata stored with it (scene name, parameters).
    keep : list of Observer, optional
        Observers whose recorded measurements (:meth:`Observer.record_state`) are
        stored with each checkpoint, under ``meta["observers"]``, so that
        :func:`restore_observers` can give them back on resume.

    Notes
    -----
    The final checkpoint (:meth:`finish`, also reached after SIGINT/SIGTERM
    with ``Solver.run(handle_signals=True)``) is skipped when the run diverged
    or stopped inside a step, so the previous good checkpoint is never
    replaced by a broken state. A checkpoint that cannot be written raises
    :class:`~sphlab.io.OutputError` (the file on disk, if any, is the previous
    one: writes are atomic).
    """

    def __init__(self, out_dir: str, every: int | None = None, wall_interval: float | None = None,
                 meta: dict | None = None, keep: list | None = None) -> None:
        super().__init__(every=every, wall_interval=wall_interval)
        self.out_dir = os.fspath(out_dir)
        self.meta = dict(meta or {})
        self.keep = list(keep or [])
        self.path = os.path.join(self.out_dir, "checkpoint.npz")
        #: checkpoints written so far, and the step of the last one
        self.written = 0
        self._last_step: int | None = None
        self.last_written: tuple[int, float] | None = None

    def due(self, solver) -> bool:
        if self.every is None and self.wall_interval is None:
            return False
        return super().due(solver)

    def __call__(self, solver):
        from .io import save_checkpoint
        meta = self.meta
        if self.keep:
            meta = {**meta, "observers": [{"type": type(o).__name__, "state": o.record_state()}
                                          for o in self.keep]}
        from .io import OutputError
        try:
            save_checkpoint(self.path, solver, meta)
        except OSError as exc:
            raise OutputError(f"could not write the checkpoint {self.path} at step {solver.step_count} "
                              f"(t = {solver.t:.6g} s): {type(exc).__name__}: {exc}") from exc
        self.written += 1
        self._last_step = solver.step_count
        #: (step, time in s) of the last checkpoint this observer wrote, None before the first
        self.last_written = (solver.step_count, solver.t)

    def finish(self, solver):
        if getattr(solver, "diverged", None) is not None or getattr(solver, "_in_step", False):
            return
        if self._last_step == solver.step_count and os.path.isfile(self.path):
            return
        self(solver)


def restore_observers(observers: list, meta: dict) -> int:
    """Give ``observers`` back the measurements a :class:`Checkpointer` stored in ``meta``.

    The observers must be the ones the checkpointed run kept, in the same order
    (same types); returns how many were restored (0 for a checkpoint without
    observer states).

    Raises
    ------
    SnapshotError
        The checkpoint kept other observers than these.
    """
    from .errors import SnapshotError
    saved = meta.get("observers")
    if not saved:
        return 0
    if [s["type"] for s in saved] != [type(o).__name__ for o in observers]:
        raise SnapshotError(f"the checkpoint kept observers {[s['type'] for s in saved]}, this run has "
                            f"{[type(o).__name__ for o in observers]}")
    for o, s in zip(observers, saved):
        if s["state"] is not None:
            o.restore_state(s["state"])
    return len(saved)


class ProgressBar(Observer):
    """tqdm progress over simulated time (s) or steps, with ETA.

    The bar comes from ``tqdm.auto``: a widget inside a Jupyter kernel, text on
    stderr elsewhere. :meth:`enabled_by_default` is what ``Solver.run(progress=None)``
    asks: a bar inside a Jupyter kernel or when stderr is a terminal.
    """

    def __init__(self, t_end: float | None = None, n_steps: int | None = None) -> None:
        super().__init__(every=20)
        self.t_end, self.n_steps = t_end, n_steps
        self.bar = None

    @staticmethod
    def in_jupyter_kernel() -> bool:
        """True when running inside an IPython kernel (Jupyter, nbclient), where stderr is no terminal."""
        import sys
        if "ipykernel" not in sys.modules:
            return False
        ipython = sys.modules.get("IPython")
        shell = ipython.get_ipython() if ipython is not None and hasattr(ipython, "get_ipython") else None
        return getattr(shell, "kernel", None) is not None

    @classmethod
    def enabled_by_default(cls, stream=None) -> bool:
        """Show a bar when no one asked: inside a Jupyter kernel, or when ``stream`` (stderr) is a terminal."""
        import sys
        if cls.in_jupyter_kernel():
            return True
        stream = sys.stderr if stream is None else stream
        isatty = getattr(stream, "isatty", None)
        try:
            return bool(isatty and isatty())
        except ValueError:            # a closed stream
            return False

    def start(self, solver):
        from tqdm.auto import tqdm
        if self.t_end is not None:
            self.bar = tqdm(total=self.t_end, unit="s(sim)", bar_format="{l_bar}{bar}| {n:.4g}/{total:.4g} s "
                            "[{elapsed}<{remaining}] {postfix}")
        else:
            self.bar = tqdm(total=self.n_steps, unit="step")
        self._start = solver.step_count

    def __call__(self, solver):
        if self.bar is None:
            return
        if self.t_end is not None:
            self.bar.n = min(solver.t, self.t_end)
        else:
            self.bar.n = solver.step_count - self._start
        self.bar.set_postfix_str(f"step {solver.step_count}, dt {solver.dt:.2e} s", refresh=False)
        self.bar.refresh()

    def finish(self, solver):
        if self.bar is not None:
            self(solver)
            self.bar.close()
