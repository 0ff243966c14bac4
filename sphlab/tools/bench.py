"""Benchmark suite: run time against error (``sphlab bench`` / ``python -m sphlab.tools.bench``).

For every scene in the registry that has a benchmark spec (scenes not
written yet are skipped), each resolution × kernel × backend × precision
gets

* **timing** — median wall time per step over repeats (after a warm-up that
  includes numba's compilation and the first neighbour build), µs per fluid
  particle-step, neighbours per fluid particle, the pair-list rebuild
  fraction, and the peak memory of building the solver and stepping it
  (``tracemalloc``: Python and NumPy allocations, in MB);
* **error** — where the spec names one, a full scene run (``Scene.run``) to
  the spec's end time and the scene's own error against its reference
  (Poiseuille L2 vs the analytic start-up profile, hydrostatic pressure vs
  ρ g (H − y), dam-break front vs Martin & Moyce …), with that run's wall
  time: the points of the run-time-vs-error (Pareto) plot.

Also the reference block (3 600 fluid particles, Gaussian kernel,
h = 3 L0 cut at 3h, continuity density, Tait, pressure gradient + artificial
viscosity), and "only the work the scene needs": the same block with forces
it does not need (a wall force with no walls, zero coefficients, a wall no
force reads) must cost the same; fixed walls are not searched again when the
lists are rebuilt.

Outputs (``--out DIR``): ``bench.csv`` (one row per case), ``work.csv`` (the
needs table), ``pareto.png``, and ``bench.txt`` with the printed tables. ``--quick`` runs a
subset in well under five minutes. Timing is wall-clock on a possibly shared
machine: compare ratios measured in one run.
"""
from __future__ import annotations

import argparse
import contextlib
import csv
import math
import os
import platform
import sys
import time
import tracemalloc
from dataclasses import asdict, dataclass, field

import numpy as np

from ..engines import available_backends

#: Benchmark specs of the registered scenes: the resolution parameter and its values, the error the
#: scene's ``measure`` reports, fixed parameter overrides, the end time of the error run.
SCENE_SPECS: dict[str, dict] = {
    "poiseuille": {"res": "n_across", "full": (10, 16, 24), "quick": (10, 14), "error": "l2_error_rel_vmax",
                   "fixed": {}, "t_end": {"full": 0.5, "quick": 0.3}, "kernels": ("quintic", "wendland_c2")},
    # the bulk (a kernel support from walls and surface) is empty below ~8 particles across the 0.2 m column
    "hydrostatic": {"res": "L0", "full": (0.02, 0.0133, 0.01), "quick": (0.02, 0.0133), "error": "pressure_error_rms",
                    "fixed": {"height": 0.4, "width": 0.2}, "t_end": {"full": 0.5, "quick": 0.25},
                    "kernels": ("cubic", "wendland_c2"),
                    "valid": lambda m: None if m.get("bulk_particles", 0) > 0 else
                    "no particle a kernel support away from the walls and the surface"},
    "dambreak": {"res": "n_a", "full": (8, 12, 20), "quick": (8, 12), "error": "front_max_rel_error",
                 "fixed": {}, "t_end": {"full": None, "quick": None}, "kernels": ("cubic", "wendland_c2")},
    # γ by Young–Laplace against the value the model is calibrated to (Table 1: 0.28 N/m), on the scene's drop
    # (side 1.325 mm): at L0 = 50 or 35 µm it has no bulk 6.5 h deep (R < 22 L0), so the coarsest size is 30 µm
    # (error runs of the paper-model scenes on the compiled backend only: same physics, 10x the time)
    "droplet": {"res": "L0", "full": (3e-5, 2.5e-5, 2e-5), "quick": (2.5e-5,),
                "error": ("gamma_vs_0.28", lambda m: abs(m["gamma"] - 0.28) / 0.28), "fixed": {},
                "error_label": "|gamma - 0.28 N/m| / 0.28 N/m (Table 1)",
                "t_end": {"full": None, "quick": None}, "kernels": ("gaussian",), "error_backends": ("numba",),
                "valid": lambda m: ("no bulk 6.5 h below the surface (R < 22 L0)" if m.get("bulk_shallow")
                                    else None)},
    # contact-angle scatter (std of the angle samples in the averaging window, degrees)
    "sessile": {"res": "L0", "full": (5e-5, 3.5e-5), "quick": (5e-5,), "error": ("angle_std",), "fixed": {},
                "t_end": {"full": None, "quick": None}, "kernels": ("gaussian",), "error_backends": ("numba",),
                "quick_error": False},
    # the paper's capillary tube: timing only (its error, the contact-angle scatter, needs 100 ms runs)
    # (timing from the unrelaxed lattice without jitter: same cost per step as the relaxed meniscus
    # without the relaxation run the scene caches, and no start-up burst)
    "capillary": {"res": "preset", "full": ("coarse", "paper"), "quick": ("paper",), "error": None,
                  "fixed": {"relax_time": 0.0, "cache": "none", "jitter": 0.0, "start": "relaxed"}, "t_end": None,
                  "kernels": ("gaussian",)},
}

#: the value column of an error run whose quantity is not defined at its size
NOT_MEASURABLE = "not measurable at this size"


@dataclass
class Row:
    """One benchmark case (units in the field names)."""

    scene: str
    resolution: str
    kernel: str
    backend: str
    precision: str
    n_particles: int = 0
    n_fluid: int = 0
    ms_per_step: float = float("nan")
    ms_per_step_min: float = float("nan")
    us_per_fluid_particle_step: float = float("nan")
    neighbours_per_particle: float = float("nan")
    rebuild_fraction: float = float("nan")
    peak_mem_mb: float = float("nan")
    error_name: str = ""
    error: float = float("nan")
    run_s: float = float("nan")
    run_steps: int = 0
    note: str = ""


# --- helpers ---------------------------------------------------------------------------------------

@contextlib.contextmanager
def backend_env(backend: str):
    """Let scenes' own ``Solver(...)`` calls (backend "auto") use ``backend``."""
    old = os.environ.get("SPHLAB_BACKEND")
    os.environ["SPHLAB_BACKEND"] = backend
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("SPHLAB_BACKEND", None)
        else:
            os.environ["SPHLAB_BACKEND"] = old


def set_precision(solver, precision: str) -> bool:
    """Apply ``"float32"`` pair geometry (NumPy path only); False if the backend has no such option."""
    if precision == "float64":
        return True
    if solver.backend != "numpy":
        return False
    solver.neighbours.dtype = np.float32
    return True


def neighbours_per_particle(solver) -> float:
    """(2·N_ff + N_fs) / n_fluid at the current positions (pairs within the groups' cut-offs)."""
    nb = solver.neighbours
    x = solver.particles.x
    nb.refresh(x, solver.n_fluid)
    nb.n_updates -= 1                      # a look, not a step
    total = 0
    for g in nb.groups:
        total += (2 if g == "ff" else 1) * len(nb.geometry(x, solver.kernel, g))
    return total / max(solver.n_fluid, 1)


def time_steps(solver, budget_s: float = 1.5, repeats: int = 5, warmup: int = 3) -> dict:
    """Median and minimum wall time per step (ms) over ``repeats`` blocks, and the rebuild fraction."""
    solver.run(n_steps=warmup)
    t0 = time.perf_counter()
    solver.run(n_steps=1)
    one = max(time.perf_counter() - t0, 1e-5)
    k = int(max(2, min(200, budget_s / repeats / one)))
    b0, u0 = solver.neighbours.n_builds, solver.neighbours.n_updates
    per = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        solver.run(n_steps=k)
        per.append((time.perf_counter() - t0) / k)
    db = solver.neighbours.n_builds - b0
    du = solver.neighbours.n_updates - u0
    return {"ms_per_step": 1e3 * float(np.median(per)), "ms_per_step_min": 1e3 * float(np.min(per)),
            "rebuild_fraction": db / max(du, 1), "steps": k * repeats}


def peak_memory(build, steps: int = 2) -> float:
    """Peak traced memory (MB) of ``build()`` plus ``steps`` steps."""
    tracemalloc.start()
    try:
        solver = build()
        solver.run(n_steps=steps)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak / 1e6


# --- the reference block ---------------------------------------------------------------------------

def block_solver(n_side: int = 60, kernel: str = "gaussian", h_factor: float = 3.0, backend: str = "auto",
                 extra_forces=(), wall: str | None = None, L0: float = 2.5e-5, c0: float = 3.0, dim: int = 2,
                 seed: int = 1, precision: str = "float64"):
    """The reference case: a block of ``n_side^dim`` fluid particles, one WCSPH step.

    Continuity density, Tait EOS (ρ0 = 1000, c0 = 3 m/s, χ = 7), pressure
    gradient + artificial viscosity (α = 1), fixed Δt = 4.15e-7 s (Table 1),
    L0 = 25 µm, particles jittered by ±0.05 L0, random velocities of
    0.01 c0 and densities within ~0.1 % of ρ0 (so that every term works).

    Parameters
    ----------
    extra_forces : iterable of Force
        Added to the two forces (for the "only what is needed" checks).
    wall : {None, "far", "touching", "touching_moving"}
        ``"far"``: three layers of fixed solids 10 L0 below the block (no force
        reads them); ``"touching"``: the same layers right below the block
        with a :class:`~sphlab.boundaries.DummyWall` and solid-aware forces;
        ``"touching_moving"``: as ``"touching"`` but the wall moves.
    precision : {"float64", "float32"}
        :class:`~sphlab.solver.Solver`'s pair precision (float32: NumPy path).
    """
    from .. import Particles, Solver, TaitEOS, TimeStep, box, jitter, make_kernel, wall_layers
    from ..boundaries import DummyWall, MovingWall
    from ..forces import ArtificialViscosity, PressureGradient
    rho0 = 1000.0
    fluid = box([0.0] * dim, [n_side * L0] * dim, L0, rho0)
    rng = np.random.default_rng(seed)
    fluid.x[:] = jitter(fluid.x, 0.05 * L0, rng)
    fluid.v[:] = rng.normal(0.0, 0.01 * c0, fluid.v.shape)     # Mach ~0.01 motion: the AV is active
    fluid.rho[:] = rho0 * (1.0 + 1e-3 * rng.standard_normal(fluid.n))
    parts = [fluid]
    solids = wall in ("touching", "touching_moving")
    bnd = []
    k = make_kernel(kernel, h_factor * L0, dim)
    if wall is not None:
        layers = max(3, int(math.ceil(k.support / L0)))
        gap = 10 * L0 if wall == "far" else 0.0
        lo = [-layers * L0] * dim
        hi = [(n_side + layers) * L0] * dim
        lo[-1] = -gap - layers * L0
        hi[-1] = -gap
        nrm = [0.0] * dim
        nrm[-1] = 1.0
        w = wall_layers(lo, hi, L0, nrm, layers, rho0)
        w.fields["tag"] = np.full(w.n, 5)
        fluid.fields["tag"] = np.zeros(fluid.n, dtype=int)
        parts.append(w)
        if solids:
            bnd.append(DummyWall())
        if wall == "touching_moving":
            bnd.append(MovingWall(5, [1e-3] + [0.0] * (dim - 1)))
    P = Particles.concatenate(parts)
    forces = [PressureGradient(solids=solids), ArtificialViscosity(1.0, solids=solids), *extra_forces]
    return Solver(P, k, forces, TaitEOS(rho0, c0), boundaries=bnd,
                  density="continuity_solids" if solids else "continuity", timestep=TimeStep(fixed=4.15e-7),
                  backend=backend, precision=precision, name="block")


def block_rows(sides, kernels, backends, precisions, budget_s: float, log) -> list[Row]:
    rows = []
    for n_side in sides:
        for kname, hf in kernels:
            for backend in backends:
                for prec in precisions:
                    build = lambda: block_solver(n_side, kname, hf, backend)  # noqa: E731
                    s = build()
                    if not set_precision(s, prec):
                        continue
                    t = time_steps(s, budget_s)
                    mem = peak_memory(build)
                    row = Row("block", f"n_side={n_side}", f"{kname} h={hf:g}L0", s.backend, prec, s.particles.n,
                              s.n_fluid, t["ms_per_step"], t["ms_per_step_min"],
                              1e3 * t["ms_per_step"] / s.n_fluid, neighbours_per_particle(s), t["rebuild_fraction"],
                              mem)
                    rows.append(row)
                    log(row)
    return rows


# --- scenes ------------------------------------------------------------------------------------------

def _pick(names, table):
    if names is None:
        return None
    for n in ((names,) if isinstance(names, str) else names):
        if n in table:
            return n
    return None


def scene_error(spec, measured: dict) -> tuple[str, float]:
    """(name, value) of a scene's error: a (name, function) pair, or the first named key present."""
    if isinstance(spec, tuple) and len(spec) == 2 and callable(spec[1]):
        try:
            return spec[0], float(spec[1](measured))
        except (KeyError, TypeError, ValueError):
            return spec[0], float("nan")
    key = _pick(spec, measured)
    if key is None:
        key = next((k for k in sorted(measured) if "error" in k and isinstance(measured[k], float)), None)
    return ("", float("nan")) if key is None else (key, float(measured[key]))


def error_invalid(spec, measured: dict, value: float) -> str | None:
    """Why a scene's error is not defined for this run (its ``valid`` check, or a non-finite value), else None."""
    check = spec.get("valid")
    why = check(measured) if check is not None else None
    if why is None and not math.isfinite(value):
        why = "the error is not finite"
    return why


def scene_rows(name: str, quick: bool, backends, precisions, budget_s: float, log, with_error: bool = True):
    """Timing (and error) rows of one registered scene; [] when it has no usable spec."""
    from ..scenes import REGISTRY
    spec = SCENE_SPECS.get(name)
    cls = REGISTRY.get(name)
    if spec is None or cls is None:
        return []
    table = cls.param_table()
    res = _pick(spec["res"], table)
    values = spec["quick" if quick else "full"]
    if res is None or not values:
        return []
    fixed = {k: v for k, v in spec["fixed"].items() if k in table}
    kernels = spec["kernels"][:1] if quick else spec["kernels"]
    rows = []
    for value in values:
        for kname in kernels:
            for backend in backends:
                for prec in precisions:
                    params = {**fixed, res: value, "kernel": kname}
                    label = f"{res}={value:g}" if isinstance(value, float) else f"{res}={value}"
                    try:
                        with backend_env(backend):
                            build = lambda: cls(**params).build()  # noqa: E731
                            solver = build()
                            if not set_precision(solver, prec):
                                continue
                            t = time_steps(solver, budget_s)
                            nbp = neighbours_per_particle(solver)
                            mem = peak_memory(build)
                            row = Row(name, label, kname, solver.backend, prec, solver.particles.n, solver.n_fluid,
                                      t["ms_per_step"], t["ms_per_step_min"], 1e3 * t["ms_per_step"] / solver.n_fluid,
                                      nbp, t["rebuild_fraction"], mem)
                            err_key = spec["error"]
                            want_err = (with_error and err_key and prec == "float64"
                                        and solver.backend in spec.get("error_backends", ("numpy", "numba"))
                                        and (not quick or spec.get("quick_error", True)))
                            if want_err:
                                scene = cls(**params)
                                t_end = (spec.get("t_end") or {}).get("quick" if quick else "full")
                                res_ = scene.run(t_end=t_end) if t_end else scene.run()
                                row.error_name, row.error = scene_error(err_key, res_.measured)
                                row.run_s, row.run_steps = res_.wall_seconds, res_.steps
                                why = error_invalid(spec, res_.measured, row.error)
                                if why:
                                    row.error = float("nan")
                                    row.note = f"{NOT_MEASURABLE}: {why}"
                                elif res_.measured.get("settled") is False:
                                    row.note = "not settled: " + "; ".join(res_.measured.get("warnings") or [])
                    except Exception as exc:  # a scene that fails must not stop the suite
                        row = Row(name, label, kname, backend, prec, note=f"failed: {type(exc).__name__}: {exc}"[:200])
                    rows.append(row)
                    log(row)
    return rows


# --- only the work the scene needs ---------------------------------------------------------------

def work_rows(backends, budget_s: float, n_side: int, log) -> list[dict]:
    """Same-time checks: forces/groups/walls the scene does not need must cost nothing.

    The variants are timed round-robin, 9 blocks each, and compared by their
    fastest block (load from other processes only adds time); the numba ones
    run on one thread (the thread policy's choice would add scheduling noise
    to a comparison of work).
    """
    from ..forces import Gravity, LaminarViscosity
    extra_unused = []
    try:
        from ..forces.interfacial_viscosity import InterfacialViscosity
        from ..forces.wall_repulsion import WallRepulsion
        extra_unused = [WallRepulsion(K=0.09, h_mk=2.5e-5), InterfacialViscosity(0.003, 2.5e-5)]
    except ImportError:  # pragma: no cover
        pass
    zero = [LaminarViscosity(0.0), Gravity([0.0, 0.0])]
    try:
        from ..forces.interfacial_viscosity import InterfacialViscosity
        zero.append(InterfacialViscosity(0.0, 2.5e-5))
    except ImportError:  # pragma: no cover
        pass
    variants = [
        ("block (pressure + AV)", {}, "reference"),
        ("+ wall forces, no walls", {"extra_forces": extra_unused}, "no fluid-solid group is built"),
        ("+ zero-coefficient forces", {"extra_forces": zero}, "dropped at set-up"),
        ("+ far wall nobody reads", {"wall": "far"}, "solids present, no group needs them"),
    ]
    rows = []
    for backend in backends:
        solvers = []
        for label, kw, why in variants:
            kw = dict(kw)
            if "extra_forces" in kw:   # fresh instances per solver (set-up stores state on them)
                kw["extra_forces"] = _clone(kw["extra_forces"])
            s = block_solver(n_side, backend=backend, **kw)
            if s.backend == "numba":       # one thread: the comparison is of work, not of scheduling
                s.engine.threads = 1
            s.run(n_steps=3)
            solvers.append(s)
        # round-robin: load on a shared machine hits every variant alike
        t0 = time.perf_counter()
        solvers[0].run(n_steps=1)
        k = int(max(2, min(50, budget_s / 5 / max(time.perf_counter() - t0, 1e-5))))
        times = [[] for _ in solvers]
        for _ in range(9):
            for n, s in enumerate(solvers):
                t0 = time.perf_counter()
                s.run(n_steps=k)
                times[n].append((time.perf_counter() - t0) / k)
        # the fastest block of each variant: load from other processes only ever adds time
        base = float(np.min(times[0]))
        for (label, kw, why), s, ts in zip(variants, solvers, times):
            ms = float(np.min(ts))
            row = {"case": label, "backend": s.backend, "ms_per_step": 1e3 * ms,
                   "ms_per_step_median": 1e3 * float(np.median(ts)),
                   "ratio_to_reference": ms / base, "groups": "+".join(s.groups),
                   "forces": len(s.forces), "dropped": len(s.dropped_forces), "why": why}
            rows.append(row)
            log(row)
    # fixed walls are not searched again on a rebuild; solid–solid pairs never built
    s = block_solver(n_side, backend="numpy", wall="touching")
    nb = s.neighbours
    x = s.particles.x
    nb.build(x, s.n_fluid)
    reps = 5
    t0 = time.perf_counter()
    for _ in range(reps):
        nb.build(x, s.n_fluid)
    kept = (time.perf_counter() - t0) / reps
    t0 = time.perf_counter()
    for _ in range(reps):
        nb._solid_tree = None              # as if the wall had moved
        nb.build(x, s.n_fluid)
    redo = (time.perf_counter() - t0) / reps
    from scipy.spatial import cKDTree
    xs = x[s.n_fluid:]
    ss_pairs = len(cKDTree(xs).query_pairs(max(nb.cutoffs.values()), output_type="ndarray"))
    row = {"case": "rebuild with a fixed wall", "backend": "numpy", "ms_per_step": 1e3 * kept,
           "ms_per_step_median": 1e3 * kept, "ratio_to_reference": kept / redo, "groups": "+".join(s.groups), "forces": len(s.forces), "dropped": 0,
           "why": f"wall tree kept (vs {1e3 * redo:.2f} ms re-searching it); {ss_pairs} solid-solid pairs in range, "
                  f"0 built"}
    rows.append(row)
    log(row)
    return rows


def _clone(forces):
    import copy
    return [copy.deepcopy(f) for f in forces]


# --- reporting -------------------------------------------------------------------------------------

COLUMNS = [("scene", "{}"), ("resolution", "{}"), ("kernel", "{}"), ("backend", "{}"), ("precision", "{}"),
           ("n_particles", "{:d}"), ("ms_per_step", "{:.2f}"), ("ms_per_step_min", "{:.2f}"),
           ("us_per_fluid_particle_step", "{:.2f}"),
           ("neighbours_per_particle", "{:.0f}"), ("rebuild_fraction", "{:.3f}"), ("peak_mem_mb", "{:.1f}"),
           ("error_name", "{}"), ("error", "{:.3g}"), ("run_s", "{:.1f}")]


def format_table(rows: list[Row]) -> str:
    head = ["scene", "resolution", "kernel", "backend", "prec", "n", "ms/step", "min", "us/p-step", "nb/p",
            "rebuild", "MB", "error", "value", "run s", "note"]
    cells = []
    for r in rows:
        d = asdict(r)
        line = []
        for (k, fmt) in COLUMNS:
            v = d[k]
            if isinstance(v, float) and not math.isfinite(v):
                line.append("-")
            else:
                line.append(fmt.format(v) if v != "" else "-")
        if r.note.startswith(NOT_MEASURABLE):
            line[-2] = NOT_MEASURABLE
        line.append(r.note[len(NOT_MEASURABLE) + 2:] if r.note.startswith(NOT_MEASURABLE) else r.note)
        line[-1] = line[-1][:90]
        cells.append(line)
    widths = [max(len(h), *(len(c[i]) for c in cells)) if cells else len(h) for i, h in enumerate(head)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    out = [fmt.format(*head), fmt.format(*["-" * w for w in widths])]
    out += [fmt.format(*c) for c in cells]
    return "\n".join(out)


def format_work(rows: list[dict]) -> str:
    out = [f"{'case':<28}{'backend':<9}{'ms/step':>9}{'median':>9}{'ratio':>8}  {'groups':<7}{'forces':>7}"
           f"{'dropped':>8}  why"]
    for r in rows:
        out.append(f"{r['case']:<28}{r['backend']:<9}{r['ms_per_step']:>9.2f}{r['ms_per_step_median']:>9.2f}"
                   f"{r['ratio_to_reference']:>8.2f}  {r['groups']:<7}{r['forces']:>7}{r['dropped']:>8}  {r['why']}")
    return "\n".join(out)


def write_csv(path: str, rows) -> None:
    rows = [asdict(r) if isinstance(r, Row) else r for r in rows]
    if not rows:
        return
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def pareto_png(path: str, rows: list[Row]) -> bool:
    """Run time (s) of the error runs against their error: one panel per scene with error runs.

    One line per kernel/backend through its resolutions (labelled beside each point); a linear axis where the
    values span less than a decade (a log axis over a narrow range labels every tick alike); a panel whose runs
    have no defined error says why instead of staying empty; timing-only scenes are named below the panels.
    """
    runs = [r for r in rows if r.error_name and math.isfinite(r.run_s)]
    if not runs:
        return False
    from .._mpl import pyplot
    plt = pyplot()
    scenes = list(dict.fromkeys(r.scene for r in runs))
    timing_only = sorted({r.scene for r in rows if r.scene not in scenes and r.scene != "block" and not r.note})
    ncol = min(3, len(scenes))
    nrow = -(-len(scenes) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.0 * ncol, 4.0 * nrow + 0.6), squeeze=False)
    for ax in axes.flat[len(scenes):]:
        ax.set_visible(False)
    for ax, sc in zip(axes.flat, scenes):
        mine = [r for r in runs if r.scene == sc]
        pts = [r for r in mine if math.isfinite(r.error) and r.error > 0]
        param = mine[0].resolution.split("=")[0]
        unit, ylabel = _axis_words(sc, param, mine[0].error_name)
        ax.set_title(f"{sc} (labels: {param}{f' in {unit}' if unit else ''})")
        ax.set_xlabel("run time (s)")
        ax.set_ylabel(_wrap(ylabel, 45), fontsize=8)
        if not pts:
            why = sorted({r.note for r in mine if r.note}) or ["no finite error"]
            ax.text(0.5, 0.5, "\n".join(_wrap(w, 40) for w in why), ha="center", va="center", fontsize=8,
                    transform=ax.transAxes, wrap=True)
            ax.set_xticks([])
            ax.set_yticks([])
            continue
        groups: dict = {}
        for r in pts:
            groups.setdefault((r.kernel, r.backend), []).append(r)
        for n, ((kname, backend), rs) in enumerate(sorted(groups.items())):
            rs = sorted(rs, key=lambda r: r.run_s)
            ax.plot([r.run_s for r in rs], [r.error for r in rs], marker="o" if backend == "numba" else "s",
                    color=f"C{n}", ms=6, ls=("-" if backend == "numba" else "--") if len(rs) > 1 else "none",
                    label=f"{kname}, {backend}")
            for r in rs:                  # one group's labels above its points, the next one's below
                ax.annotate(r.resolution.split("=")[-1], (r.run_s, r.error), fontsize=7, color=f"C{n}",
                            textcoords="offset points", xytext=(5, 5 if n % 2 == 0 else -11))
        for set_scale, set_lim, vals in ((ax.set_xscale, ax.set_xlim, [r.run_s for r in pts]),
                                         (ax.set_yscale, ax.set_ylim, [r.error for r in pts])):
            scale, lim = axis_scale(vals)
            set_scale(scale)
            set_lim(*lim)
        missing = [r.resolution for r in mine if r not in pts]
        if missing:
            ax.text(0.02, 0.02, f"{NOT_MEASURABLE}: {', '.join(missing)}", fontsize=7, transform=ax.transAxes)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    foot = "run time and error of each scene's own error run (lower left is better)"
    if timing_only:
        foot += f"; timing only (no error run): {', '.join(timing_only)}"
    fig.suptitle(foot, fontsize=9, y=0.995)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return True


def _axis_words(scene: str, param: str, error_name: str) -> tuple[str, str]:
    """The unit of a scene's resolution parameter and the words for its error (its spec's, its quantity's)."""
    from ..scenes import REGISTRY
    cls = REGISTRY.get(scene)
    spec = SCENE_SPECS.get(scene, {})
    if cls is None:
        return "", error_name
    prm = cls.param_table().get(param)
    label = spec.get("error_label") or next((q.label for q in cls.quantities if q.key == error_name), error_name)
    return (prm.unit if prm is not None else ""), label


def axis_scale(values) -> tuple[str, tuple[float, float]]:
    """``("log", limits)`` for positive values spanning more than a decade, else ``("linear", limits)``.

    A log axis over less than a decade has at most one major tick and labels its minor ticks alike.
    """
    lo, hi = float(min(values)), float(max(values))
    if lo > 0 and hi / lo > 10:
        return "log", (lo / 1.6, hi * 1.6)
    pad = 0.15 * (hi - lo) if hi > lo else (0.15 * abs(hi) or 1.0)
    return "linear", (max(0.0, lo - pad) if lo >= 0 else lo - pad, hi + pad)


def _wrap(text: str, width: int) -> str:
    import textwrap
    return "\n".join(textwrap.wrap(text, width))


def machine() -> str:
    try:
        import numba
        nb = f"numba {numba.__version__} ({numba.config.NUMBA_NUM_THREADS} threads)"
    except ImportError:
        nb = "numba not installed"
    return (f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
            f"numpy {np.__version__}, {nb}")


# --- driver ----------------------------------------------------------------------------------------

def run_suite(quick: bool = False, out_dir: str = "bench_out", scenes=None, backends=None,
              budget_s: float | None = None, with_error: bool = True, stream=sys.stdout) -> dict:
    """Run the suite; write ``bench.csv``, ``work.csv`` and ``pareto.png`` into ``out_dir``."""
    from ..scenes import REGISTRY, get_scene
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
    from ..errors import ParameterError
    if args.backend:
        bad = [b for b in args.backend if b not in available_backends()]
        if bad:
            raise ParameterError(f"backend {bad[0]!r} is not available here; available: "
                                 f"{', '.join(available_backends())}")
    if args.scene:
        from ..scenes import get_scene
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
        from .._json import dumps
        rows = [dataclasses.asdict(r) if dataclasses.is_dataclass(r) else r for r in res["rows"]]
        print(dumps({"rows": rows, "csv": res["csv"], "png": res["png"]}))
    return 0


def register_cli(subparsers) -> None:
    """Add ``sphlab bench`` to the CLI."""
    p = subparsers.add_parser("bench", help="benchmark run time and error (table, CSV, Pareto PNG)",
                              description=__doc__.split("\n\n")[0])
    _add_arguments(p)
    p.set_defaults(func=cmd_bench)


def main(argv=None) -> int:
    from ..cli import main as cli_main
    return cli_main(["bench", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
