"""The source of the numba engine's loops, generated from the pair functions themselves.

For a pair group and the list of terms that run over it (a density sum, the
pair forces, their time-step reductions) :func:`loop_source` writes a Python
module that contains

* the **source of every pair function** and of the helpers they call (the
  kernel's shape functions, ``potential_du`` …), copied from where they are
  defined — so an edit of ``PressureGradient.pair`` is what runs here too;
* one ``loop`` over the particles ``i`` and their Verlet candidate pairs
  that computes, per pair, the separation and only the pair quantities some
  term reads (``r``, ``W``, ``F``, ``vx`` …), calls each term inside its
  radius and adds the result onto the particles exactly as the NumPy engine
  does. The first loop at a set of positions keeps the pairs inside the
  cut-off and stores their kernel values; the loops after it read those.

The module is written to a cache folder under a name derived from its text
(``SPHLAB_CACHE_DIR``, default ``~/.cache/sphlab``) and compiled by numba
with ``cache=True``: a composition is compiled once per machine, and an
edited pair function gives another text, hence another module. Read the
generated file to see what runs (:attr:`NumbaEngine.sources
<sphlab.engines.numba_engine.NumbaEngine.sources>`).

The loop and the copied functions are compiled with :data:`FASTMATH`: LLVM
may reorder sums, fuse a multiply and an add, and multiply by a reciprocal,
so the results differ from the NumPy engine's in the last bits (≈1e-15
relative); NaN and inf still propagate as in NumPy (no ``nnan``/``ninf``),
which is what the divergence checks read.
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
import types

import numpy as np

from ..errors import ParameterError
from .terms import PAIR_QUANTITIES, SEPARATION, Term, swap

#: LLVM's fast-math flags of the generated code (≈12 % faster on the block than none)
FASTMATH = frozenset({"reassoc", "contract", "arcp"})
FM = "{" + ", ".join(repr(f) for f in sorted(FASTMATH)) + "}"   # in a fixed order: the text is hashed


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
                out += ["", "", f"# from {fn.__module__}.{fn.__qualname__}", f"@njit(cache=True, fastmath={FM})", src]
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
    # F = c·W/h² where the kernel declares it (the Gaussian): one exponential per pair for both
    f_from_w = bool(q2) and plan.fill_W and plan.fill_F and kernel.f_over_w is not None
    kw, kdw = (mod.add_function(f, owner=f"{type(kernel).__name__}.shapes") if fill else None
               for f, fill in zip(shapes, (plan.fill_W, plan.fill_F and not f_from_w)))
    names = [mod.add_function(t.fn, alias=f"term{n}_{type(t.owner).__name__}_{t.fn.__name__}", owner=t.label)
             for n, t in enumerate(terms)]
    ghost_needed = any(t.ghost for t in terms)
    vel_dirs = any("v" in t.along for t in terms) or bool(need & {"vx", "vn"})
    acc_terms = [t for t in terms if t.kind == "acc"]
    react = any(t.reaction for t in acc_terms)
    # a row of the sum accumulator per summed term, in order; the rows summed onto i are kept in registers
    sum_rows = {n: k for k, n in enumerate(n for n, t in enumerate(terms) if t.kind in ("sum", "sum_j", "sum_max"))}
    i_sums = [sum_rows[n] for n, t in enumerate(terms) if t.kind in ("sum", "sum_max")]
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
    a("        acc[cb[t]:, :] = 0.0           # a chunk adds only onto particles from its first one on (j > i)")
    a("        sm[:, cb[t]:] = 0.0")
    a("        mn[:] = np.inf")
    a("        for i in range(cb[t], cb[t + 1]):")
    for k in D:
        a(f"            xi{k} = x[i, {k}]")
    a("            p0 = offs[i]")
    # the pair indices p and the j are unsigned: an index known non-negative needs no wrap-around test,
    # and without it the kernel's loop vectorises (per-particle slices would do the same serially, but
    # their reference counts are atomics that the threads of the parallel loop contend for)
    a("            if fill:                # first loop at these positions: keep the pairs inside the cut-off")
    a("                k = p0")
    a("                for p in range(p0, offs[i + 1]):")
    a("                    j = J[p]")
    separation("                    ")
    # written at k always, kept by advancing k: no branch to mispredict on the pairs beyond the cut-off
    a("                    Jk[k] = j")
    tmp = "KF" if plan.fill_F else "KW"
    if plan.fill_W or plan.fill_F:
        a(f"                    {tmp}[k] = r2")
    a("                    k += np.uint64((r2 < cut2) & (r2 != 0.0))")
    a("                kcnt[i] = k - p0")
    if plan.fill_W or plan.fill_F:
        # the kernel in a loop of its own: no branch and few live values around the exp call
        a("                for p in range(p0, k):")
        a(f"                    r2 = {tmp}[p]")
        if q2:
            a("                    s2 = r2 * ih2")
            if plan.fill_W:
                a(f"                    KW[p] = sigma * {kw}(s2)")
            if f_from_w:
                a(f"                    KF[p] = {kernel.f_over_w!r} * ih2 * KW[p]")
            elif plan.fill_F:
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
    for k in i_sums:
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
    def relative_velocity(v_j: str, d: str, vx: str, vn: str) -> None:
        # v_ij = v_i - v_j (of the particle or of its ghost), its components and its projections on x_ij and n_j
        for k in D:
            a(f"                {d}{k} = vi{k} - {v_j}[j, {k}]")
        a(f"                {vx} = " + " + ".join(f"{d}{k} * dx{k}" for k in D))
        if "vn" in need:
            a(f"                {vn} = " + " + ".join(f"{d}{k} * nrm[j, {k}]" for k in D))

    if vel_dirs:
        relative_velocity("v", "dv", "vx", "vn")
    if ghost_needed:
        relative_velocity("vg", "gv", "vxg", "vng")
    if "xn" in need:
        a("                xn = " + " + ".join(f"dx{k} * nrm[j, {k}]" for k in D))
    if react:
        for k in D:
            a(f"                aj{k} = 0.0")
    n_min = 0
    for n, t in enumerate(terms):
        off = plan.offsets[n]
        par = [b for b in t.args if b in t.params]

        def expr(arg, swapped=False):
            arg = swap(arg) if swapped else arg
            if arg in t.params:
                return f"prm{off + 1 + par.index(arg)}"
            if arg in SEPARATION:
                return arg if int(arg[2]) < dim else "0.0"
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
        elif t.kind == "sum_j":
            a(f"{ind}sm[{sum_rows[n]}, j] += {call}")
        elif t.kind in ("sum", "sum_max"):
            a(f"{ind}si{sum_rows[n]} += {call}")
            if t.reaction:
                swapped = f"{names[n]}(" + ", ".join(expr(x, True) for x in t.args) + ")"
                a(f"{ind}sm[{sum_rows[n]}, j] += {swapped}")
        else:  # min
            a(f"{ind}mn[{n_min}] = min(mn[{n_min}], {call})")
            n_min += 1
    if react:                              # the reaction −(m_i/m_j) a_ij of every fluid–fluid term at once
        a(f"                s = Qi{plan.row('m')} * Q[j, {plan.row('1/m')}]")
        for k in D:
            a(f"                acc[j, {k}] -= s * aj{k}")
    for k in D if acc_terms else ():
        a(f"            acc[i, {k}] += ai{k}")
    for k in i_sums:
        a(f"            sm[{k}, i] += si{k}")
    body = "\n".join(L)
    # one body, compiled twice on demand: parallel over the chunks, or serial for a single chunk
    # (a serial loop compiles several times faster, and small scenes have one chunk)
    loops = (body.replace("def loop(", "def loop_serial(").replace("prange(", "range(")
             + f"\n\n\nloop_serial = njit(cache=True, fastmath={FM})(loop_serial)\n\n\n"
             + body + f"\n\n\nloop = njit(parallel=True, cache=True, fastmath={FM})(loop)")
    plan.injected = dict(mod.injected)
    return mod.text(loops), plan


def _load(source: str):
    """Write ``source`` under its hash in :func:`cache_dir` (once) and import it.

    The hash covers the scalar functions the module imports as well: numba's
    on-disk cache does not see a change in a module that a cached one calls.
    """
    from . import scalar_numpy
    digest = hashlib.sha1((source + inspect.getsource(scalar_numpy)).encode()).hexdigest()[:16]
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
