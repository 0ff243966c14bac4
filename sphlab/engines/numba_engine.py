"""The numba engine: one fused loop per pair group and evaluation, generated from the pair functions.

The loops' source is written by :mod:`sphlab.engines.numba_codegen` from the
pair functions themselves (read it in :attr:`NumbaEngine.sources`); this
module runs them: it lays out the candidate pairs per particle, keeps the
per-pair kernel values between the loops at the same positions, and picks
the threads.

Parallelism without write races: the particles are cut into chunks of
about equal numbers of pairs, their count set by the number of pairs only;
each chunk adds into its own accumulator, and the accumulators are summed in
a fixed order — the result is the same for any thread count.
"""
from __future__ import annotations

import math
import os
import statistics
import time

import numpy as np

from .numba_codegen import _bytecode_function, _load, kernel_needs, loop_source
from .terms import particle_quantity, particle_values

#: pairs per chunk below which a loop runs as one chunk; at most MAX_CHUNKS chunks
CHUNK_PAIRS = 20000
MAX_CHUNKS = 16


def chunk_count(n_pairs: int) -> int:
    """How many chunks a pair list is cut into: it depends on ``n_pairs`` only (not on the threads)."""
    return int(min(MAX_CHUNKS, max(1, n_pairs // CHUNK_PAIRS)))


def chunk_bounds(offs: np.ndarray) -> np.ndarray:
    """First particle of each chunk (and the particle count last) for the pair offsets ``offs``.

    The particles ``i`` (whose pairs are ``offs[i]:offs[i+1]``) are cut into
    :func:`chunk_count` runs of about equal numbers of pairs.
    """
    n, n_pairs = offs.size - 1, int(offs[-1])
    nc = chunk_count(n_pairs)
    cb = np.searchsorted(offs, np.linspace(0, n_pairs, nc + 1)[1:-1], side="left")
    return np.concatenate(([0], cb, [n])).astype(np.int64)


def _unsigned(dtype) -> np.dtype:
    """The unsigned integer type of the size of ``dtype`` (a pair index, ≥ 0)."""
    return np.dtype(f"uint{8 * np.dtype(dtype).itemsize}")


def _load_average() -> float | None:
    """The one-minute load average (Unix), or None where the system has none."""
    try:
        return os.getloadavg()[0]
    except (AttributeError, OSError):
        return None


class _OwnLoad:
    """This process's share of the load average: the CPU seconds per second it used, averaged like the load.

    The kernel's one-minute load average decays with a 60 s time constant;
    the same average of this process's CPU time (all its threads) is what
    the load average holds of this process, so the rest is the other
    processes'. It starts at one running thread, the state the load average
    saw before the first measurement.
    """

    TAU = 60.0

    def __init__(self) -> None:
        self.rate = 1.0
        self._wall, self._cpu = time.monotonic(), time.process_time()

    def update(self) -> float:
        wall, cpu = time.monotonic(), time.process_time()
        dt = wall - self._wall
        if dt > 0.0:
            w = math.exp(-dt / self.TAU)
            self.rate = w * self.rate + (1.0 - w) * (cpu - self._cpu) / dt
        self._wall, self._cpu = wall, cpu
        return self.rate


def _cores_busy(threads: int, own: float = 1.0) -> bool:
    """True when the other processes leave less than half a core free beside one thread of this process.

    ``own`` is this process's share of the load average (:class:`_OwnLoad`):
    a parallel loop's second thread is not another process's work.
    """
    load = _load_average()
    return load is not None and load - max(own, 1.0) + 1.0 > threads - 0.5


class NumbaEngine:
    """Runs each pair group's terms in one loop generated from their pair functions (see the module notes).

    Attributes
    ----------
    threads : int or None
        Threads for the loops. None (default): each loop is timed on one
        thread and on all of them for its first calls (and again every
        :attr:`REPROBE` calls) and runs in parallel only where that takes
        less than :attr:`MARGIN` of the one-thread time (medians, the first
        call of each count left out: it starts the threads) — on a loaded
        machine a parallel region can wait longer for its threads than it
        saves; while the load average, less this process's own share, says
        the other cores are busy it is not even timed.
        The result is the same for any count.
    sources : dict
        The generated module's text per pair group (what runs).
    """

    name = "numba"
    #: calls of a loop between two re-timings of its thread count (threads=None)
    REPROBE = 200
    #: timed calls per thread count when probing (after one untimed warm-up call each), and the time ratio
    #: below which the parallel loop is taken
    PROBES = 4
    MARGIN = 0.75

    def __init__(self, solver) -> None:
        import numba  # noqa: F401 - fail here, not mid-run
        self.solver = solver
        self.threads: int | None = None
        self.sources: dict = {}
        self._loops: dict = {}
        self._lists: dict = {}
        self._buffers: dict = {}
        self._kernel_state: dict = {}
        self._timing: dict = {}
        self._own_load = _OwnLoad()

    def _loop(self, group: str, terms, dim: int, periodic: bool, kernel):
        key = (group, tuple(id(t) for t in terms), dim, periodic)
        hit = self._loops.get(key)
        if hit is None:
            src, plan = loop_source(terms, dim, periodic, kernel, self.solver.neighbours.cutoffs[group],
                                    self._group_needs(group))
            module = _load(src)
            for alias, fn in plan.injected.items():
                setattr(module, alias, _bytecode_function(fn))
            hit = self._loops[key] = (module.loop, module.loop_serial, plan)
            self.sources[group if group not in self.sources else f"{group}:{len(self.sources)}"] = src
        return hit

    def _group_needs(self, group: str) -> tuple[bool, bool]:
        """W and F needs of every loop the solver runs over ``group`` (its density and its force terms)."""
        s = self.solver
        terms = [t for table in ("density_terms", "force_terms", "boundary_terms")
                 for t in getattr(s, table, {}).get(group, [])]
        return kernel_needs(terms)

    def _choose_threads(self, key, top: int) -> int:
        """1 or ``top`` threads for this call of the loop ``key``: alternate while probing, then the faster."""
        if top == 1:
            return 1
        rec = self._timing.setdefault(key, {"calls": 0, 1: [], top: [], "best": 1, "probe": True})
        k = rec["calls"] % self.REPROBE
        if k == 0:                  # no probe while the other cores are busy: their threads would only wait
            rec["probe"] = not _cores_busy(top, self._own_load.update())
            if not rec["probe"]:
                rec["best"] = 1
        if rec["probe"] and k < self._probe_calls():
            return 1 if k % 2 else top
        return rec["best"]

    def _probe_calls(self) -> int:
        """Calls of one probe: a warm-up call on each count, then PROBES timed ones each, alternating."""
        return 2 * (self.PROBES + 1)

    def thread_choice(self) -> dict:
        """The threads each timed loop runs on now (``threads=None``): ``{(pair group, fills): count}``, ``fills``
        True for the first loop at new positions (it keeps the pairs); loops not yet probed are left out."""
        group_of = {id(hit[0]): key[0] for key, hit in self._loops.items()}
        return {(group_of.get(k[0], "?"), k[1]): rec["best"] for k, rec in self._timing.items()
                if rec["calls"] >= self._probe_calls() or not rec["probe"]}

    def _record(self, key, threads: int, seconds: float) -> None:
        rec = self._timing.get(key)
        if rec is None or threads not in rec:
            return
        k = rec["calls"] % self.REPROBE
        rec["calls"] += 1
        if k >= self._probe_calls() or not rec["probe"]:
            return
        if k == 0:
            for t in rec:
                if isinstance(t, int):
                    rec[t] = []
        if k >= 2:                  # the first call on each count starts its threads and warms the caches
            rec[threads].append(seconds)
        if k == self._probe_calls() - 1:
            one, many = (statistics.median(v) for t, v in rec.items() if isinstance(t, int))
            # parallel only when clearly faster: on a loaded machine its threads wait for each other
            rec["best"] = max(t for t in rec if isinstance(t, int)) if many < self.MARGIN * one else 1

    def _pair_lists(self, group: str, n: int) -> dict:
        """The candidate pairs of ``group`` as offsets per particle ``i``, with their chunks and buffers.

        Made once per rebuild of the lists: ``offs`` (the pairs of ``i`` are
        ``offs[i]:offs[i+1]`` of ``J``), the chunk bounds, and the arrays the
        first loop at each set of positions fills: the kept ``j`` (``Jk``),
        their count per particle (``kcnt``) and the kernel values.
        """
        nb = self.solver.neighbours
        lists = self._lists.get(group)
        if lists is None or lists["generation"] != (id(nb), nb.generation) or lists["n"] != n:
            # drop the arrays of the old lists first (a rebuild is where the memory peaks)
            self._lists.pop(group, None)
            self._kernel_state.pop(group, None)
            I, J = nb.candidates(group)
            # unsigned pair offsets and j: see the generated loop
            offs = np.zeros(n + 1, dtype=np.uint64)
            offs[1:] = np.cumsum(np.bincount(I, minlength=n))
            lists = self._lists[group] = {"generation": (id(nb), nb.generation), "n": n, "offs": offs,
                                          "cb": chunk_bounds(offs), "Jk": np.empty(J.shape, _unsigned(J.dtype)),
                                          "kcnt": np.zeros(n, dtype=np.uint64)}
        return lists

    def _fill(self, group: str, lists: dict, x, kernel, plan) -> tuple:
        """``(KW, KF, fill)``: the per-pair kernel arrays of ``group`` and whether this loop fills them.

        The first loop at a set of positions keeps the candidate pairs inside
        the cut-off and stores their kernel values; the next loops at the same
        positions (the force loop after the density sum, the density rate of
        the next kick) read them back.
        """
        state = self._kernel_state.get(group)
        fill = (state is None or state["h"] != kernel.h or state["x"].shape != x.shape
                or not np.array_equal(state["x"], x))
        if fill:
            self._kernel_state[group] = {"h": kernel.h, "x": x.copy()}
        # the buffers live as long as the lists: a fresh 16 MB array per step costs its page faults
        m = lists["Jk"].size
        for name, need in (("KW", plan.fill_W), ("KF", plan.fill_F)):
            if name not in lists or lists[name].size < (m if need else 1):
                lists[name] = np.empty(m if need else 1)
        return lists["KW"], lists["KF"], fill

    def _buffer(self, key, shape) -> np.ndarray:
        b = self._buffers.get(key)
        if b is None or b.shape != shape:
            b = self._buffers[key] = np.empty(shape)
        return b

    def run(self, ctx, group: str, terms, acc, sums, reduced) -> None:
        s = self.solver
        P = ctx.particles
        n = P.n
        J = s.neighbours.candidates(group)[1]
        J = J.view(_unsigned(J.dtype))                  # indices ≥ 0: see the generated loop
        if J.size == 0:
            return
        lists = self._pair_lists(group, n)
        dim = P.dim
        loop, loop_serial, plan = self._loop(group, terms, dim, s.domain.is_periodic, ctx.kernel)
        Q = self._buffer((id(plan), "Q"), (n, len(plan.quantities)))   # particle-major: one cache line per particle
        for k, q in enumerate(plan.quantities):
            if q == "1/m":
                np.divide(1.0, P.m, out=Q[:, k])
            elif isinstance(q, tuple):
                Q[:, k] = particle_values(plan.sources[q], q[1], ctx)
            else:
                Q[:, k] = particle_quantity(ctx, q)
        prm = plan.values(terms, s.neighbours.cutoffs[group], ctx.kernel)
        per_L = s.domain.lengths(dim)
        per_iL = np.divide(1.0, per_L, out=np.zeros(dim), where=per_L > 0)
        v = P.v
        vg = P.fields.get("u_wall", v) if any(t.ghost for t in terms) else v
        nrm = P.fields.get("normal")
        nrm = np.zeros((1, dim)) if nrm is None else np.ascontiguousarray(nrm, dtype=float)
        cb = lists["cb"]
        nc = cb.size - 1
        n_sum = sum(1 for t in terms if t.kind in ("sum", "sum_j", "sum_max"))
        n_min = sum(1 for t in terms if t.kind == "min")
        has_acc = any(t.kind == "acc" for t in terms)
        acc_c = self._buffer((group, "acc"), (nc, n if has_acc else 0, dim))
        sum_c = self._buffer((group, "sum"), (nc, n_sum, n))
        min_c = self._buffer((group, "min"), (nc, n_min))
        import numba
        top = numba.config.NUMBA_NUM_THREADS
        KW, KF, fill = self._fill(group, lists, P.x, ctx.kernel, plan)
        key = (id(loop), fill)                  # a filling call does more work: timed on its own
        if nc == 1:
            threads = 1
        else:
            threads = max(1, min(int(self.threads), top)) if self.threads else self._choose_threads(key, top)
        loop_run = loop_serial if nc == 1 or threads == 1 else loop
        before = numba.get_num_threads() if loop_run is loop else 1
        switch = threads != before            # setting the count costs ~50 us: only for a parallel loop that needs it
        if switch:
            numba.set_num_threads(threads)
        t0 = time.perf_counter()
        try:
            loop_run(lists["offs"], cb, J, lists["Jk"], lists["kcnt"], P.x, per_L, per_iL, v, vg, nrm, Q,
                     prm, acc_c, sum_c, min_c, KW, KF, fill)
        finally:
            if switch:
                numba.set_num_threads(before)
        if not self.threads and nc > 1:
            self._record(key, threads, time.perf_counter() - t0)
        # the chunks' accumulators in order; chunk t holds only the rows from its first particle cb[t] on
        if has_acc:
            for t in range(nc):
                acc[cb[t]:] += acc_c[t, cb[t]:]
        total = np.zeros((n_sum, n)) if n_sum else None
        for t in range(nc if n_sum else 0):
            total[:, cb[t]:] += sum_c[t, :, cb[t]:]
        k_sum = k_min = 0
        for t in terms:
            if t.kind in ("sum", "sum_j"):
                key = t.sum_key
                sums[key] = sums[key] + total[k_sum] if key in sums else total[k_sum].copy()
                k_sum += 1
            elif t.kind == "sum_max":
                prev = reduced.get((t.owner, "sums"))
                tot = total[k_sum] if prev is None else prev + total[k_sum]
                reduced[(t.owner, "sums")] = tot
                if tot.size and np.any(tot > 0):
                    reduced[t.owner] = float(tot.max())
                k_sum += 1
            elif t.kind == "min":
                v = float(min_c[:, k_min].min())
                if math.isfinite(v):
                    reduced[t.owner] = min(v, reduced.get(t.owner, math.inf))
                k_min += 1
