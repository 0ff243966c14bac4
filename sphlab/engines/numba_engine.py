"""The numba engine: one fused loop per pair group, generated from the pair functions themselves.

For a pair group and the list of terms that run over it (a density sum, the
pair forces, their time-step reductions) :func:`loop_source` writes a Python
module that contains

* the **source of every pair function** and of the helpers they call (the
  kernel's shape functions, ``potential_du`` …), copied from where they are
  defined — so an edit of ``PressureGradient.pair`` is what runs here too;
* one ``loop`` over the Verlet candidate pairs that computes, per pair, the
  separation and only the pair quantities some term reads (``r``, ``W``,
  ``F``, ``vx`` …), calls each term inside its radius and adds the result
  onto the particles exactly as the NumPy engine does.

The module is written to a cache folder under a name derived from its text
(``SPHLAB_CACHE_DIR``, default ``~/.cache/sphlab``) and compiled by numba
with ``cache=True``: a composition is compiled once per machine, and an
edited pair function gives another text, hence another module. Read the
generated file to see what runs (:attr:`NumbaEngine.sources`).

Parallelism without write races: the pairs (sorted by ``i``) are cut into a
number of chunks that depends only on their count, each chunk adds into its
own accumulator, and the accumulators are summed in a fixed order — the
result is the same for any thread count.
"""
from __future__ import annotations

import builtins
import hashlib
import importlib.util
import inspect
import math
import os
import re
import sys
import tempfile
import textwrap
import time
import types

import numpy as np

from ..errors import ParameterError
from .terms import PAIR_QUANTITIES, Term, particle_quantity, particle_values, swap

#: pairs per chunk below which a loop runs as one chunk; at most MAX_CHUNKS chunks
CHUNK_PAIRS = 20000
MAX_CHUNKS = 16


def cache_dir() -> str:
    """Folder of the generated modules (created on first use; a temporary folder if it cannot be)."""
    base = os.environ.get("SPHLAB_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "sphlab")
    path = os.path.join(base, "numba")
    try:
        os.makedirs(path, exist_ok=True)
        if os.access(path, os.W_OK):
            return path
    except OSError:
        pass
    path = os.path.join(tempfile.gettempdir(), f"sphlab-numba-{os.getuid() if hasattr(os, 'getuid') else 0}")
    os.makedirs(path, exist_ok=True)
    return path


# --- copying the pair functions' source ---------------------------------------------------------

def _function_source(fn, alias: str) -> str | None:
    """``fn``'s source, dedented, decorators dropped, renamed ``alias``; None when Python kept no source."""
    try:
        src = textwrap.dedent(inspect.getsource(fn))
    except (OSError, TypeError):
        return None                    # e.g. defined in ``python -c`` or exec'd text: compiled from its bytecode
    lines = src.splitlines()
    while lines and lines[0].lstrip().startswith("@"):
        lines.pop(0)
    src = "\n".join(lines)
    src, n = re.subn(r"^def\s+\w+\s*\(", f"def {alias}(", src, count=1)
    if n != 1:
        raise ParameterError(f"{fn.__qualname__}: a pair function must be a plain 'def' (not a lambda) for the "
                             "numba engine; or use backend='numpy'")
    return src


def _bytecode_function(fn):
    """``fn`` compiled by numba from its bytecode, with ``np`` read as :mod:`sphlab.engines.scalar_numpy`."""
    from numba import njit
    from . import scalar_numpy
    glb = dict(fn.__globals__)
    for name, g in list(glb.items()):
        if g is np:
            glb[name] = scalar_numpy
    clone = types.FunctionType(fn.__code__, glb, fn.__name__, fn.__defaults__, fn.__closure__)
    return njit(clone)


def _global_names(code) -> set[str]:
    names = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            names |= _global_names(c)
    return names


class _Module:
    """The text of a generated module: imports, constants, copied functions, the loop."""

    def __init__(self) -> None:
        self.imports: dict[str, str] = {"np": "numpy", "math": "math"}
        self.constants: dict[str, float] = {}
        self.functions: dict[str, tuple[object, str]] = {}
        #: functions without source, compiled from their bytecode and set on the module after import
        self.injected: dict[str, object] = {}

    def add_function(self, fn, alias: str | None = None, owner: str = "") -> str:
        """Copy ``fn`` (and, recursively, the plain functions it calls) into the module; return its name there."""
        fn = getattr(fn, "py_func", fn)                 # an njit function: its Python source
        alias = alias or fn.__name__
        seen = self.functions.get(alias)
        if seen is not None:
            if seen[0] is fn:
                return alias
            raise ParameterError(f"two different functions named {alias!r} are called by the pair functions of "
                                 "this solver; rename one (the numba engine copies them into one module)")
        self.functions[alias] = (fn, "")            # reserve the name before recursing
        for name in sorted(_global_names(fn.__code__)):
            if name not in fn.__globals__:
                continue
            g = fn.__globals__[name]
            if isinstance(g, types.ModuleType):
                self.imports[name] = g.__name__
            elif isinstance(g, (bool, int, float, np.integer, np.floating)) and not isinstance(g, np.bool_):
                self.constants[name] = float(g) if isinstance(g, (float, np.floating)) else int(g)
            elif isinstance(getattr(g, "py_func", g), types.FunctionType):
                self.add_function(g)
            elif hasattr(builtins, name):
                continue
            else:
                raise ParameterError(f"{owner or fn.__qualname__} reads the global {name!r} "
                                     f"({type(g).__name__}); the numba engine compiles only modules (np, math), "
                                     "plain functions and numbers from a pair function's globals; "
                                     "pass it as a parameter (an attribute of the force) or use backend='numpy'")
        src = _function_source(fn, alias)
        if src is None:
            self.injected[alias] = fn
            src = f"{alias} = None  # {fn.__qualname__}: no source kept, compiled from its bytecode ({id(fn):x})"
        self.functions[alias] = (fn, src)
        return alias

    def text(self, loop: str) -> str:
        out = ["# generated by sphlab.engines.numba_engine from the pair functions it names; do not edit",
               "from numba import njit, prange"]
        # NumPy's elementwise functions on scalars (sphlab.engines.scalar_numpy): np.where et al. without 0-d arrays
        out += [f"import {'sphlab.engines.scalar_numpy' if mod == 'numpy' else mod} as {name}"
                for name, mod in sorted(self.imports.items())]
        out += [f"{name} = {value!r}" for name, value in sorted(self.constants.items())]
        for alias, (fn, src) in self.functions.items():
            if alias in self.injected:
                out += ["", "", src]
            else:
                out += ["", "", f"# from {fn.__module__}.{fn.__qualname__}", "@njit(cache=True)", src]
        if self.injected:            # a function numba cannot find in a file: the loops cannot be cached on disk
            loop = loop.replace("cache=True", "cache=False")
        out += ["", "", loop, ""]
        return "\n".join(out)


# --- the loop -----------------------------------------------------------------------------------

class LoopPlan:
    """The layout of one generated loop's inputs: which per-particle quantities (columns of ``Q``) and
    which numbers (entries of ``prm``) it reads, in order."""

    def __init__(self, terms: list[Term]) -> None:
        #: a quantity's key: its name, or ``(term index, name)`` for a term's own ``particle_terms``
        self.quantities: list = []
        self.sources: dict = {}                      # key -> the term whose values it holds
        for n, t in enumerate(terms):
            for arg, q, side in t.particle_args:
                key = self.key(t, q, terms)
                if key not in self.quantities:
                    self.quantities.append(key)
                    self.sources[key] = t
        if "m" not in self.quantities:
            self.quantities.append("m")              # the reaction's m_i/m_j ...
        self.quantities.append("1/m")                # ... as m_i·(1/m_j): no division per pair
        # prm: [cut2, h, sigma, then per term: radius², then its parameters in argument order]
        self.offsets: list[int] = []
        k = 3
        for n, t in enumerate(terms):
            self.offsets.append(k)
            k += 1 + sum(1 for a in t.args if a in t.params)
        self.size = k
        self._terms = terms

    @staticmethod
    def key(t: Term, q: str, terms=None):
        if q not in t.derived:
            return q
        first = next(n for n, u in enumerate(terms) if u.owner is t.owner and q in u.derived)
        return (first, q)

    def column(self, t: Term, q: str) -> int:
        return self.quantities.index(self.key(t, q, self._terms))

    def row(self, q: str) -> int:
        return self.quantities.index(q)

    def values(self, terms, cut: float, kernel) -> np.ndarray:
        out = np.empty(self.size)
        out[0] = cut * cut
        out[1] = kernel.h
        out[2] = kernel.sigma
        for off, t in zip(self.offsets, terms):
            out[off] = t.radius * t.radius
            vals = [t.params[a] for a in t.args if a in t.params]
            out[off + 1: off + 1 + len(vals)] = vals
        return out


def kernel_needs(terms) -> tuple[bool, bool]:
    """Whether ``terms`` read the kernel value W, and its gradient factor F (or dW/dr)."""
    need = set()
    for t in terms:
        need |= set(t.pair_args)
    return "W" in need, bool(need & {"dWdr", "F"})


def loop_source(terms: list[Term], dim: int, periodic: bool, kernel, cut: float = math.inf,
                fills: tuple[bool, bool] = (True, True)) -> tuple[str, LoopPlan]:
    """The generated module's text for ``terms`` over one pair group (see the module notes).

    ``cut`` is the group's cut-off (m): a term whose radius reaches it needs
    no test of its own. ``fills``: the kernel values (W, F) that some loop of
    the group reads; the first loop at a set of positions stores them all.
    """
    plan = LoopPlan(terms)
    mod = _Module()
    need = set()
    for t in terms:
        need |= set(t.pair_args)
    plan.need_W, plan.need_F = kernel_needs(terms)
    plan.fill_W = plan.need_W or fills[0]
    plan.fill_F = plan.need_F or fills[1]
    q2 = kernel.shape_functions_q2                  # a shape in q² (the Gaussian): no √, no division per pair
    shapes = q2 or kernel.shape_functions
    kw, kdw = (mod.add_function(f, owner=f"{type(kernel).__name__}.shapes") if fill else None
               for f, fill in zip(shapes, (plan.fill_W, plan.fill_F)))
    names = [mod.add_function(t.fn, alias=f"term{n}_{type(t.owner).__name__}_{t.fn.__name__}", owner=t.label)
             for n, t in enumerate(terms)]
    ghost_needed = any(t.ghost for t in terms)
    vel_dirs = any("v" in t.along for t in terms) or bool(need & {"vx", "vn"})
    acc_terms = [t for t in terms if t.kind == "acc"]
    react = any(t.reaction for t in acc_terms)
    i_sums = [n for n, t in enumerate(terms) if t.kind in ("sum", "sum_max")]   # summed onto i (and j)
    rows = range(len(plan.quantities))
    D = range(dim)
    L = []
    a = L.append

    def separation(indent):
        for k in D:
            a(f"{indent}dx{k} = xi{k} - x[j, {k}]")
            if periodic:
                a(f"{indent}dx{k} -= per_L[{k}] * np.rint(dx{k} * per_iL[{k}])")
        a(f"{indent}r2 = " + " + ".join(f"dx{k} * dx{k}" for k in D))

    a("def loop(offs, cb, J, Jk, kcnt, x, per_L, per_iL, v, vg, nrm, Q, prm, acc_c, sum_c, min_c, KW, KF, fill):")
    a("    cut2 = prm[0]")
    a("    h = prm[1]")
    a("    sigma = prm[2]")
    a("    ih = 1.0 / h")
    a("    sigh = sigma / h")
    a("    ih2 = 1.0 / (h * h)")
    a("    sigh2 = sigma * ih2")
    for k in range(3, plan.size):       # numbers as locals: what depends on them only is hoisted out of the loop
        a(f"    prm{k} = prm[{k}]")
    a("    for t in prange(cb.size - 1):")
    a("        acc = acc_c[t]")
    a("        sm = sum_c[t]")
    a("        mn = min_c[t]")
    a("        acc[:, :] = 0.0")
    a("        sm[:, :] = 0.0")
    a("        mn[:] = np.inf")
    a("        for i in range(cb[t], cb[t + 1]):")
    for k in D:
        a(f"            xi{k} = x[i, {k}]")
    a("            p0 = offs[i]")
    a("            if fill:                # first loop at these positions: keep the pairs inside the cut-off")
    a("                k = p0")
    a("                for p in range(p0, offs[i + 1]):")
    a("                    j = J[p]")
    separation("                    ")
    a("                    if r2 >= cut2 or r2 == 0.0:")
    a("                        continue")
    a("                    Jk[k] = j")
    if plan.fill_W or plan.fill_F:
        tmp = "KF" if plan.fill_F else "KW"
        a(f"                    {tmp}[k] = r2")
    a("                    k += 1")
    a("                kcnt[i] = k - p0")
    if plan.fill_W or plan.fill_F:
        # the kernel in a loop of its own: no branch and few live values around the exp call (~1.5x faster)
        a("                for p in range(p0, k):")
        a(f"                    r2 = {tmp}[p]")
        if q2:
            a("                    s2 = r2 * ih2")
            if plan.fill_W:
                a(f"                    KW[p] = sigma * {kw}(s2)")
            if plan.fill_F:
                a(f"                    KF[p] = sigh2 * {kdw}(s2)")
        else:
            a("                    rr = math.sqrt(r2)")
            a("                    q = rr * ih")
            if plan.fill_W:
                a(f"                    KW[p] = sigma * {kw}(q)")
            if plan.fill_F:
                a(f"                    KF[p] = sigh * {kdw}(q) / rr")
    if vel_dirs or ghost_needed:
        for k in D:
            a(f"            vi{k} = v[i, {k}]")
    for r_ in rows:
        a(f"            Qi{r_} = Q[i, {r_}]")
    for k in D if acc_terms else ():
        a(f"            ai{k} = 0.0")
    for k, _ in enumerate(i_sums):
        a(f"            si{k} = 0.0")
    a("            for p in range(p0, p0 + kcnt[i]):    # the kept pairs of i, its data and sums in registers")
    a("                j = Jk[p]")
    separation("                ")
    if need & {"r", "dWdr"}:
        a("                r = math.sqrt(r2)")
    if plan.need_W:
        a("                W = KW[p]")
    if plan.need_F:
        a("                F = KF[p]")
    if "dWdr" in need:
        a("                dWdr = F * r")
    if vel_dirs:
        for k in D:
            a(f"                dv{k} = vi{k} - v[j, {k}]")
        a("                vx = " + " + ".join(f"dv{k} * dx{k}" for k in D))
        if "vn" in need:
            a("                vn = " + " + ".join(f"dv{k} * nrm[j, {k}]" for k in D))
    if ghost_needed:
        for k in D:
            a(f"                gv{k} = vi{k} - vg[j, {k}]")
        a("                vxg = " + " + ".join(f"gv{k} * dx{k}" for k in D))
        if "vn" in need:
            a("                vng = " + " + ".join(f"gv{k} * nrm[j, {k}]" for k in D))
    if "xn" in need:
        a("                xn = " + " + ".join(f"dx{k} * nrm[j, {k}]" for k in D))
    if react:
        for k in D:
            a(f"                aj{k} = 0.0")
    n_sum = n_min = 0
    for n, t in enumerate(terms):
        off = plan.offsets[n]
        par = [b for b in t.args if b in t.params]

        def expr(arg, swapped=False):
            arg = swap(arg) if swapped else arg
            if arg in t.params:
                return f"prm{off + 1 + par.index(arg)}"
            if arg in PAIR_QUANTITIES:
                if t.ghost and arg in ("vx", "vn"):
                    return arg + "g"
                return arg
            row = plan.column(t, arg[:-2])
            return f"Qi{row}" if arg[-1] == "i" else f"Q[j, {row}]"

        call = f"{names[n]}(" + ", ".join(expr(x) for x in t.args) + ")"
        ind = "                "
        if t.radius < cut:
            a(f"{ind}if r2 < prm{off}:  # {t.label}")
            ind += "    "
        else:
            a(f"{ind}# {t.label}")
        if t.kind == "acc":
            cs = [f"c{n}_{k}" for k in range(len(t.along))]
            a(f"{ind}{', '.join(cs)} = {call}")
            vec = {"x": "dx", "v": "gv" if t.ghost else "dv", "n": None}
            for k in D:
                parts = [f"{c} * nrm[j, {k}]" if d == "n" else f"{c} * {vec[d]}{k}" for c, d in zip(cs, t.along)]
                a(f"{ind}a{k} = " + " + ".join(parts))
                a(f"{ind}ai{k} += a{k}")
                if t.reaction:
                    a(f"{ind}aj{k} += a{k}")
        elif t.kind in ("sum", "sum_max"):
            a(f"{ind}si{n_sum} += {call}")
            if t.reaction:
                swapped = f"{names[n]}(" + ", ".join(expr(x, True) for x in t.args) + ")"
                a(f"{ind}sm[{n_sum}, j] += {swapped}")
            n_sum += 1
        else:  # min
            a(f"{ind}mn[{n_min}] = min(mn[{n_min}], {call})")
            n_min += 1
    if react:                              # the reaction −(m_i/m_j) a_ij of every fluid–fluid term at once
        a(f"                s = Qi{plan.row('m')} * Q[j, {plan.row('1/m')}]")
        for k in D:
            a(f"                acc[j, {k}] -= s * aj{k}")
    for k in D if acc_terms else ():
        a(f"            acc[i, {k}] += ai{k}")
    for k, _ in enumerate(i_sums):
        a(f"            sm[{k}, i] += si{k}")
    body = "\n".join(L)
    # one body, compiled twice on demand: parallel over the chunks, or serial for a single chunk
    # (a serial loop compiles several times faster, and small scenes have one chunk)
    loops = (body.replace("def loop(", "def loop_serial(").replace("prange(", "range(")
             + "\n\n\nloop_serial = njit(cache=True)(loop_serial)\n\n\n"
             + body + "\n\n\nloop = njit(parallel=True, cache=True)(loop)")
    plan.injected = dict(mod.injected)
    return mod.text(loops), plan


def _load(source: str):
    """Write ``source`` under its hash in :func:`cache_dir` (once) and import it."""
    digest = hashlib.sha1(source.encode()).hexdigest()[:16]
    name = f"sphlab_loop_{digest}"
    if name in sys.modules:
        return sys.modules[name]
    path = os.path.join(cache_dir(), name + ".py")
    if not os.path.exists(path):
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "w") as fh:
            fh.write(source)
        os.replace(tmp, path)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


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


def _cores_busy(threads: int) -> bool:
    """True when the load average leaves less than half a core free beside this process (Unix; else False)."""
    try:
        return os.getloadavg()[0] > threads - 0.5
    except (AttributeError, OSError):
        return False


class NumbaEngine:
    """Runs each pair group's terms in one loop generated from their pair functions (see the module notes).

    Attributes
    ----------
    threads : int or None
        Threads for the loops. None (default): each loop is timed on one
        thread and on all of them for its first calls (and again every
        :attr:`REPROBE` calls) and runs in parallel only where that takes
        less than :attr:`MARGIN` of the one-thread time — on a loaded machine
        a parallel region can wait longer for its threads than it saves; while
        the load average says the other cores are busy it is not even timed.
        The result is the same for any count.
    sources : dict
        The generated module's text per pair group (what runs).
    """

    name = "numba"
    #: calls of a loop between two re-timings of its thread count (threads=None)
    REPROBE = 200
    #: timed calls per thread count when probing, and the time ratio below which the parallel loop is taken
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
        terms = list(getattr(s, "density_terms", {}).get(group, [])) + list(getattr(s, "force_terms", {}).get(group, []))
        return kernel_needs(terms)

    def _choose_threads(self, key, top: int) -> int:
        """1 or ``top`` threads for this call of the loop ``key``: alternate while probing, then the faster."""
        if top == 1:
            return 1
        rec = self._timing.setdefault(key, {"calls": 0, 1: [], top: [], "best": 1, "probe": True})
        k = rec["calls"] % self.REPROBE
        if k == 0:                  # no probe while the other cores are busy: their threads would only wait
            rec["probe"] = not _cores_busy(top)
            if not rec["probe"]:
                rec["best"] = 1
        if rec["probe"] and k < 2 * self.PROBES:
            return 1 if k % 2 else top
        return rec["best"]

    def _record(self, key, threads: int, seconds: float) -> None:
        rec = self._timing.get(key)
        if rec is None or threads not in rec:
            return
        k = rec["calls"] % self.REPROBE
        rec["calls"] += 1
        if k >= 2 * self.PROBES or not rec["probe"]:
            return
        if k == 0:
            for t in rec:
                if isinstance(t, int):
                    rec[t] = []
        rec[threads].append(seconds)
        if k == 2 * self.PROBES - 1:
            one, many = (sorted(v)[len(v) // 2] for t, v in rec.items() if isinstance(t, int))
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
            offs = np.zeros(n + 1, dtype=np.int64)
            np.cumsum(np.bincount(I, minlength=n), out=offs[1:])
            lists = self._lists[group] = {"generation": (id(nb), nb.generation), "n": n, "offs": offs,
                                          "cb": chunk_bounds(offs), "Jk": np.empty_like(J),
                                          "kcnt": np.zeros(n, dtype=J.dtype)}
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
        n_sum = sum(1 for t in terms if t.kind in ("sum", "sum_max"))
        n_min = sum(1 for t in terms if t.kind == "min")
        has_acc = any(t.kind == "acc" for t in terms)
        acc_c = self._buffer((group, "acc"), (nc, n if has_acc else 0, dim))
        sum_c = self._buffer((group, "sum"), (nc, n_sum, n))
        min_c = self._buffer((group, "min"), (nc, n_min))
        import numba
        before = numba.get_num_threads()
        top = numba.config.NUMBA_NUM_THREADS
        KW, KF, fill = self._fill(group, lists, P.x, ctx.kernel, plan)
        key = (id(loop), fill)                  # a filling call does more work: timed on its own
        if nc == 1:
            threads = 1
        else:
            threads = max(1, min(int(self.threads), top)) if self.threads else self._choose_threads(key, top)
        if nc == 1 or threads == 1:
            loop_run = loop_serial
        else:
            loop_run = loop
            numba.set_num_threads(threads)
        t0 = time.perf_counter()
        try:
            loop_run(lists["offs"], cb, J, lists["Jk"], lists["kcnt"], P.x, per_L, per_iL, v, vg, nrm, Q,
                     prm, acc_c, sum_c, min_c, KW, KF, fill)
        finally:
            numba.set_num_threads(before)
        if not self.threads and nc > 1:
            self._record(key, threads, time.perf_counter() - t0)
        if has_acc:
            acc += acc_c.sum(axis=0)
        k_sum = k_min = 0
        total = sum_c.sum(axis=0) if n_sum else None
        for t in terms:
            if t.kind == "sum":
                sums[t.owner] = sums[t.owner] + total[k_sum] if t.owner in sums else total[k_sum].copy()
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
