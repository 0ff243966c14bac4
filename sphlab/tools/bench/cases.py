"""The benchmark cases: the reference block, the registered scenes' specs, and the work a scene does not need."""
from __future__ import annotations

import contextlib
import copy
import itertools
import math
import os
import time
import tracemalloc
from dataclasses import dataclass

import numpy as np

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

    Continuity density, Tait EOS (ρ0 = 1000 kg/m³, c0 = 3 m/s, χ = 7), pressure gradient + artificial viscosity
    (α = 1), fixed Δt = 4.15e-7 s (Table 1), L0 = 25 µm, particles jittered by ±0.05 L0 with velocities of
    0.01 c0 and densities within ~0.1 % of ρ0 (so that every term works). ``extra_forces`` are added (the "only
    what is needed" checks); ``wall``: ``"far"`` three layers of fixed solids 10 L0 below the block (no force
    reads them), ``"touching"`` the same right below with a :class:`~sphlab.boundaries.DummyWall` and
    solid-aware forces, ``"touching_moving"`` that wall moving; ``precision``: the Solver's pair precision.
    """
    from ... import Particles, Solver, TaitEOS, TimeStep, box, jitter, make_kernel, wall_layers
    from ...boundaries import DummyWall, MovingWall
    from ...forces import ArtificialViscosity, PressureGradient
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


def _timed_row(scene: str, label: str, kernel: str, build, precision: str, budget_s: float) -> Row | None:
    """The timing row of the solver ``build()`` makes; None where the backend has no such ``precision``."""
    s = build()
    if not set_precision(s, precision):
        return None
    t = time_steps(s, budget_s)
    return Row(scene, label, kernel, s.backend, precision, s.particles.n, s.n_fluid, t["ms_per_step"],
               t["ms_per_step_min"], 1e3 * t["ms_per_step"] / s.n_fluid, neighbours_per_particle(s),
               t["rebuild_fraction"], peak_memory(build))


def block_rows(sides, kernels, backends, precisions, budget_s: float, log) -> list[Row]:
    rows = []
    for n_side, (kname, hf), backend, prec in itertools.product(sides, kernels, backends, precisions):
        row = _timed_row("block", f"n_side={n_side}", f"{kname} h={hf:g}L0",
                         lambda: block_solver(n_side, kname, hf, backend), prec, budget_s)
        if row is not None:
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
    from ...scenes import REGISTRY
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
    for value, kname, backend, prec in itertools.product(values, kernels, backends, precisions):
        params = {**fixed, res: value, "kernel": kname}
        label = f"{res}={value:g}" if isinstance(value, float) else f"{res}={value}"
        try:
            with backend_env(backend):
                row = _timed_row(name, label, kname, lambda: cls(**params).build(), prec, budget_s)
                if row is None:
                    continue
                err_key = spec["error"]
                if (with_error and err_key and prec == "float64"
                        and row.backend in spec.get("error_backends", ("numpy", "numba"))
                        and (not quick or spec.get("quick_error", True))):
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
    """Same-time checks: forces, groups and walls the scene does not need must cost nothing.

    The variants are timed round-robin, 9 blocks each, and compared by their fastest block (other processes
    only add time); numba runs on one thread (the thread policy would add scheduling noise).
    """
    from ...forces import Gravity, LaminarViscosity
    from ...forces.interfacial_viscosity import InterfacialViscosity
    from ...forces.wall_repulsion import WallRepulsion
    extra_unused = [WallRepulsion(K=0.09, h_mk=2.5e-5), InterfacialViscosity(0.003, 2.5e-5)]
    zero = [LaminarViscosity(0.0), Gravity([0.0, 0.0]), InterfacialViscosity(0.0, 2.5e-5)]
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
                kw["extra_forces"] = [copy.deepcopy(f) for f in kw["extra_forces"]]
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
