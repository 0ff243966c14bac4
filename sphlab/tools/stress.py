"""Numerical-stability stress tests: ``sphlab stress`` (also ``python -m sphlab.tools.stress``).

Time-step sweep
    For every registered scene (at a small size, :data:`PRESETS`) and every
    integrator, run with a *fixed* Δt = f × Δt_lim for each factor f in
    :data:`FACTORS`, where Δt_lim is the step the adaptive controller computes
    at the initial state (the minimum of the CFL, force and per-force limits,
    safety factor 1). Every run covers the same simulated time
    ``T = n_ref · Δt_lim``. A run is **stable** when (:data:`CRITERIA`):

    1. every step passes a :class:`~sphlab.solver.DivergenceCheck`: finite
       positions, velocities, densities and accelerations; fluid ρ/ρ0 within
       ``[0.8 r_min, 1.2 r_max]`` where ``[r_min, r_max]`` is the initial range
       (widened to at least [0.95, 1.05]); |v| < c0; no liquid inside solids;
    2. the kinetic energy stays bounded: ``max_t KE ≤ 10 · max_t KE_ref +
       ½ M (0.01 c0)²``, where ``KE_ref`` is the run of the same scene and
       integrator at the smallest factor and M the fluid mass.

    Every integrator starts from the same state (the scene built once with
    its default parameters at the :data:`PRESETS` size). The report gives,
    per scene and integrator, the largest factor up to which every factor
    was stable, a CSV table and a "stability map" PNG.

Diagnostics printed with every run
    tensile instability / clumping (the smallest fluid–fluid distance over
    the spacing at the end), wall penetration (fluid particles inside solids
    at the end), the density-ratio range and the kinetic-energy maximum.

Long run (``--long``)
    ``n`` steps (10⁵ by default) of a relaxed state (the droplet scene when it
    exists, else the hydrostatic column): drift of kinetic + gravitational +
    EOS internal energy, of momentum, mass and volume; escaped particles.

Parameter extremes (``--extremes``)
    Each scene parameter of :data:`EXTREMES` that a scene has (α1, α2, η*,
    η, substrate speed, resolution, artificial viscosity …) is run at very
    small and very large values; the table says what fails and how.

Check overhead (``--overhead``)
    The share of a step spent in the divergence checks and the last-good copy.
"""
from __future__ import annotations

import argparse
import copy
import csv
import json
import math
import os
import sys
import time as _time
import warnings
from dataclasses import asdict, dataclass
from typing import Iterable

import numpy as np

from ..errors import ParameterError, SimulationDiverged, SphlabError
from ..integrators import INTEGRATORS, make_integrator
from ..observers import Observer
from ..solver import DivergenceCheck
from ..validation import split_list

#: Δt factors of the sweep (× the computed limit)
FACTORS = (0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0)
#: Δt factors of ``--quick`` (the reference run is then f = 0.25)
QUICK_FACTORS = (0.25, 0.5, 1.0, 1.5, 2.0, 3.0)
#: simulated time of a sweep run, in units of the computed limit Δt_lim
N_REF = 200
QUICK_N_REF = 100
#: integrators in the order shown
INTEGRATOR_ORDER = ("kdk", "euler", "pc")

#: small sizes for the sweep; scenes not listed run at their defaults when small enough
PRESETS: dict[str, dict] = {
    "hydrostatic": dict(L0=0.02, width=0.2, height=0.2),
    "poiseuille": dict(n_across=10, n_along=8),
    "dambreak": dict(n_a=8),
    "capillary": dict(preset="coarse", start="relaxed"),
    "droplet": dict(L0=5e-5),
    "sessile": dict(L0=5e-5),
}
#: largest particle count a scene without a preset may have to be swept
MAX_PARTICLES = 4000

CRITERIA = ("finite x, v, rho, a every step; fluid rho/rho0 within [0.8 r_min, 1.2 r_max] of the initial range "
            "(at least [0.95, 1.05]); |v| < c0; no liquid inside solids (DivergenceCheck penetration); "
            "max KE <= 10 max KE(smallest factor) + 1/2 M (0.01 c0)^2")

#: parameter extremes: name -> values tried (SI units), applied to every scene that has the parameter
EXTREMES: dict[str, tuple] = {
    "alpha1": (2e-5, 5.5e-4, 5e-3),          # J: liquid-liquid pair strength (paper: 2e-5 .. 5.5e-4)
    "alpha2": (0.0, 5.69e-4, 5e-3),          # J: liquid-solid pair strength
    "eta_star": (0.0, 0.009, 0.05),          # Pa s: interfacial viscosity (paper: 0 .. 0.009)
    "eta": (1e-4, 0.185, 1.0),               # Pa s: bulk viscosity (paper: 0.013 .. 0.185)
    "nu": (1e-8, 1e-2),                      # m^2/s: kinematic viscosity (Poiseuille)
    "av_alpha": (0.0, 10.0),                 # artificial viscosity
    "speed": (2e-2, 0.1, 0.5),               # m/s: substrate speed (paper: up to 20 mm/s)
    "substrate_speed": (2e-2, 0.1, 0.5),
    "L0": ("fine", "coarse"),                # resolution: preset L0 / 2 and x 2
    "n_a": (4, 40),
    "n_across": (4, 40),
}


# --- helpers ---------------------------------------------------------------------------------------

def available_scenes() -> list[str]:
    """Registered scene names (every scene module imported)."""
    from ..scenes import REGISTRY, get_scene
    get_scene("hydrostatic")
    return sorted(REGISTRY)


def small_params(name: str) -> dict:
    """The sweep's size for scene ``name``: :data:`PRESETS`, else ``preset="coarse"`` if offered, else {}."""
    from ..scenes import get_scene
    if name in PRESETS:
        return dict(PRESETS[name])
    p = get_scene(name).param_table().get("preset")
    return {"preset": "coarse"} if p is not None and p.choices and "coarse" in p.choices else {}


def _scene(name: str, **params):
    from ..scenes import get_scene
    cls = get_scene(name)
    table = cls.param_table()
    kw = {k: v for k, v in {**small_params(name), **params}.items() if k in table}
    return cls(**kw)


def spacing(solver) -> float:
    """Fluid particle spacing (m) from the median fluid volume m/ρ0."""
    P = solver.particles
    return float(np.median(P.m[: solver.n_fluid] / solver.eos.rho0) ** (1.0 / P.dim))


def computed_limit(solver) -> tuple[float, str]:
    """The adaptive Δt (s) at the current state with safety 1, and the binding limit's name."""
    if solver.acc is None:
        solver.acc, solver.drho = solver.derivatives()
    lim = solver.timestep.limits(solver.ctx, solver.acc, solver.forces)
    name = min(lim, key=lim.get)
    return float(lim[name]), name


def min_pair_distance(solver) -> float:
    """Smallest fluid–fluid distance over the spacing (clumping / tensile instability when ≪ 1)."""
    if solver.ctx is None:
        return float("nan")
    ff = solver.ctx.group("ff")
    if ff is None or len(ff) == 0:
        return float("nan")
    return float(np.min(ff.r)) / spacing(solver)


def penetrating(solver) -> int:
    """Fluid particles inside solids now (see :meth:`DivergenceCheck.wall_penetration`)."""
    idx = DivergenceCheck.wall_penetration(solver)
    return 0 if idx is None else int(idx.size)


def kinetic_energy(solver) -> float:
    """Fluid kinetic energy (J; J/m in 2D)."""
    P, nf = solver.particles, solver.n_fluid
    return float(0.5 * np.dot(P.m[:nf], np.einsum("ij,ij->i", P.v[:nf], P.v[:nf])))


class _Monitor(Observer):
    """Per-step kinetic energy and density-ratio range; stops a run past its wall-time budget."""

    def __init__(self, wall_limit: float) -> None:
        super().__init__(every=1)
        self.ke_max = 0.0
        self.r_min, self.r_max = math.inf, -math.inf
        self.deadline = _time.perf_counter() + wall_limit

    def start(self, solver):
        super().start(solver)
        self(solver)

    def __call__(self, solver):
        nf = solver.n_fluid
        self.ke_max = max(self.ke_max, kinetic_energy(solver))
        r = solver.particles.rho[:nf]
        self.r_min = min(self.r_min, float(r.min()) / solver.eos.rho0)
        self.r_max = max(self.r_max, float(r.max()) / solver.eos.rho0)
        if _time.perf_counter() > self.deadline:
            raise TimeoutError("wall-time budget of the run exceeded")


# --- the time-step sweep -------------------------------------------------------------------------------

@dataclass
class StabilityRun:
    """One run of the sweep (SI units)."""

    scene: str
    integrator: str
    factor: float
    dt: float
    dt_limit: float
    binding: str
    t_sim: float
    n_particles: int
    steps: int = 0
    completed: bool = False
    failure: str = ""
    fail_step: int = -1
    ke_max: float = float("nan")
    ke_bound: float = float("nan")
    rho_ratio_min: float = float("nan")
    rho_ratio_max: float = float("nan")
    min_pair_distance: float = float("nan")
    penetrating: int = 0
    wall_s: float = 0.0
    stable: bool = False


def _density_bounds(solver) -> tuple[float, float]:
    r = solver.particles.rho[: solver.n_fluid] / solver.eos.rho0
    return min(0.8 * float(r.min()), 0.95), max(1.2 * float(r.max()), 1.05)


def run_factor(template, scene: str, integrator: str, factor: float, dt_limit: float, binding: str,
               t_sim: float, wall_limit: float = 120.0) -> StabilityRun:
    """Run a copy of ``template`` with fixed Δt = ``factor · dt_limit`` for ``t_sim`` seconds."""
    s = copy.deepcopy(template)
    s.integrator = make_integrator(integrator)
    s.timestep.fixed = factor * dt_limit
    s.timestep._warned = True                     # the sweep exceeds the limit on purpose
    s.timestep.max_ratio = None                   # ... and must see what happens beyond the refusal factor
    s.checks = DivergenceCheck(rho_ratio=_density_bounds(s), max_mach=1.0, penetration=True)
    s.output_dir = None
    res = StabilityRun(scene, integrator, factor, factor * dt_limit, dt_limit, binding, t_sim, s.particles.n)
    mon = _Monitor(wall_limit)
    step0 = s.step_count
    t0 = _time.perf_counter()
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        try:
            s.run(t_end=s.t + t_sim, callbacks=[mon])
            res.completed = True
        except SimulationDiverged as exc:
            res.failure = exc.quantity
            res.fail_step = exc.step - step0
        except TimeoutError:
            res.failure = "wall-time budget"
        except (SphlabError, ValueError, FloatingPointError, OverflowError, MemoryError) as exc:
            res.failure = f"{type(exc).__name__}"
    res.wall_s = _time.perf_counter() - t0
    res.steps = s.step_count - step0
    res.ke_max = mon.ke_max
    res.rho_ratio_min, res.rho_ratio_max = mon.r_min, mon.r_max
    if res.completed:
        res.min_pair_distance = min_pair_distance(s)
        res.penetrating = penetrating(s)
    return res


def sweep_scene(scene: str, integrators: Iterable[str] = INTEGRATOR_ORDER, factors: Iterable[float] = FACTORS,
                n_ref: int = N_REF, params: dict | None = None, log=None) -> list[StabilityRun]:
    """The time-step sweep of one scene: a list of :class:`StabilityRun` (see the module notes)."""
    factors = sorted(float(f) for f in factors)
    out: list[StabilityRun] = []
    # one start state for every integrator (scenes that relax their start, e.g. capillary, do it once)
    sc = _scene(scene, **(params or {}))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        template = sc.build()
    dt_limit, binding = computed_limit(template)
    t_sim = n_ref * dt_limit
    P, nf = template.particles, template.n_fluid
    ke_floor = 0.5 * float(np.sum(P.m[:nf])) * (0.01 * template.eos.c0) ** 2
    for integ in integrators:
        runs = []
        for f in factors:
            r = run_factor(template, scene, integ, f, dt_limit, binding, t_sim)
            runs.append(r)
            if log:
                log(_row_text(r))
        ref = runs[0]
        bound = 10.0 * ref.ke_max + ke_floor if ref.completed else ke_floor
        for r in runs:
            r.ke_bound = bound
            r.stable = r.completed and r.ke_max <= bound
            if r.completed and not r.stable:
                r.failure = "kinetic energy unbounded"
        out += runs
    return out


def largest_stable(runs: list[StabilityRun]) -> dict[tuple[str, str], float]:
    """Per (scene, integrator): the largest factor f with every factor ≤ f stable (0 if none)."""
    out: dict[tuple[str, str], float] = {}
    groups: dict[tuple[str, str], list[StabilityRun]] = {}
    for r in runs:
        groups.setdefault((r.scene, r.integrator), []).append(r)
    for key, rs in groups.items():
        best = 0.0
        for r in sorted(rs, key=lambda r: r.factor):
            if not r.stable:
                break
            best = r.factor
        out[key] = best
    return out


def _row_text(r: StabilityRun) -> str:
    state = "stable" if r.stable else (r.failure or "ok")
    return (f"  {r.scene:<12} {r.integrator:<6} f={r.factor:<5g} dt={r.dt:.3g} s  steps={r.steps:<5d} "
            f"{state:<26} rho/rho0=[{r.rho_ratio_min:.3f}, {r.rho_ratio_max:.3f}] KE_max={r.ke_max:.3g} "
            f"min r/L0={r.min_pair_distance:.2f} inside={r.penetrating} ({r.wall_s:.1f} s)")


def write_csv(path: str, rows: list) -> str:
    """Dataclass rows (or dicts) to a CSV file."""
    rows = [asdict(r) if not isinstance(r, dict) else r for r in rows]
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w", newline="") as fh:
        if rows:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            for row in rows:
                w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    return path


_ABBREV = {"density ratio": "ρ", "speed": "v", "liquid inside solids": "wall", "kinetic energy unbounded": "KE",
           "finite state": "NaN", "wall-time budget": "time"}


def plot_stability_map(runs: list[StabilityRun], path: str) -> str:
    """Scene × integrator (rows) against Δt factor (columns): green stable, red failed (with the reason)."""
    from .._mpl import pyplot
    plt = pyplot()
    from matplotlib.colors import ListedColormap
    rows = sorted({(r.scene, r.integrator) for r in runs},
                  key=lambda k: (k[0], INTEGRATOR_ORDER.index(k[1]) if k[1] in INTEGRATOR_ORDER else 9))
    cols = sorted({r.factor for r in runs})
    grid = np.full((len(rows), len(cols)), np.nan)
    text = [["" for _ in cols] for _ in rows]
    for r in runs:
        i, j = rows.index((r.scene, r.integrator)), cols.index(r.factor)
        grid[i, j] = 1.0 if r.stable else 0.0
        if not r.stable:
            q = r.failure
            text[i][j] = _ABBREV.get(q, "NaN" if q.startswith("finite") else q[:6])
    fig, ax = plt.subplots(figsize=(1.2 + 0.9 * len(cols), 0.9 + 0.42 * len(rows)))
    ax.imshow(grid, cmap=ListedColormap(["#d9534f", "#5cb85c"]), vmin=0, vmax=1, aspect="auto")
    for i in range(len(rows)):
        for j in range(len(cols)):
            if text[i][j]:
                ax.text(j, i, text[i][j], ha="center", va="center", fontsize=8, color="white")
    best = largest_stable(runs)
    ax.set_xticks(range(len(cols)), [f"{c:g}" for c in cols])
    ax.set_yticks(range(len(rows)), [f"{s} / {g}  (f≤{best[(s, g)]:g})" for s, g in rows])
    ax.set_xticks(np.arange(-0.5, len(cols)), minor=True)
    ax.set_yticks(np.arange(-0.5, len(rows)), minor=True)
    ax.grid(which="minor", color="white", linewidth=1.5)
    ax.tick_params(which="minor", length=0)
    ax.set_xlabel("Δt / computed limit")
    ax.set_title("sphlab stability map (green: stable; red: failed check)", fontsize=10)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def markdown_table(runs: list[StabilityRun]) -> str:
    """The sweep as a Markdown table: one row per scene/integrator, one column per factor."""
    cols = sorted({r.factor for r in runs})
    keys = sorted({(r.scene, r.integrator) for r in runs},
                  key=lambda k: (k[0], INTEGRATOR_ORDER.index(k[1]) if k[1] in INTEGRATOR_ORDER else 9))
    best = largest_stable(runs)
    head = "| scene | integrator | Δt_lim (s) | binding | " + " | ".join(f"f={c:g}" for c in cols) + " | largest stable f |"
    lines = [head, "|" + "---|" * (len(cols) + 5)]
    for k in keys:
        rs = {r.factor: r for r in runs if (r.scene, r.integrator) == k}
        any_r = next(iter(rs.values()))
        cells = []
        for c in cols:
            r = rs.get(c)
            cells.append("" if r is None else ("ok" if r.stable else f"✗ {r.failure}" +
                                               (f" @{r.fail_step}" if r.fail_step >= 0 else "")))
        b = best[k]
        bt = f"≥ {b:g}" if b == max(cols) else f"{b:g}"
        lines.append(f"| {k[0]} | {k[1]} | {any_r.dt_limit:.3g} | {any_r.binding} | " + " | ".join(cells) + f" | {bt} |")
    return "\n".join(lines)


# --- long run ------------------------------------------------------------------------------------------

def internal_energy(eos, rho: np.ndarray, m: np.ndarray) -> float:
    """EOS internal energy Σ m e(ρ) (J; J/m in 2D), e(ρ0) = 0, from de = p/ρ² dρ.

    Tait: ``e = B [ρ^(χ−1)/((χ−1) ρ0^χ) + 1/ρ − χ/((χ−1) ρ0)]``;
    linear: ``e = c0² [ln(ρ/ρ0) + ρ0/ρ − 1]`` (background pressure ignored).
    NaN for other EOS.
    """
    from ..eos import LinearEOS, TaitEOS
    rho = np.asarray(rho, dtype=float)
    if isinstance(eos, TaitEOS):
        chi, r0 = eos.chi, eos.rho0
        e = eos.B * (rho ** (chi - 1) / ((chi - 1) * r0 ** chi) + 1.0 / rho - chi / ((chi - 1) * r0))
    elif isinstance(eos, LinearEOS):
        e = eos.c0 ** 2 * (np.log(rho / eos.rho0) + eos.rho0 / rho - 1.0)
    else:
        return float("nan")
    return float(np.dot(m, e))


def _gravity(solver) -> np.ndarray | None:
    for f in solver.forces:
        if type(f).__name__ == "Gravity":
            return np.asarray(f.g, dtype=float)
    return None


def long_run(scene: str | None = None, steps: int = 100_000, relax_steps: int = 2000, sample_every: int = 1000,
             params: dict | None = None, log=None) -> dict:
    """Drift of energy, momentum, mass and volume over ``steps`` steps of a relaxed state.

    The relaxed state is the scene after ``relax_steps`` adaptive steps (the
    droplet scene when registered, else the hydrostatic column at its small
    preset). Energy = kinetic + gravitational (relative to the initial lowest
    fluid particle) + EOS internal energy; pair-potential energy of cohesion
    forces is not included. Escaped: fluid particles non-finite or outside
    the initial bounding box of all particles grown by two kernel supports.
    """
    names = available_scenes()
    scene = scene or ("droplet" if "droplet" in names else "hydrostatic")
    sc = _scene(scene, **(params or {}))
    s = sc.build()
    s.checks = DivergenceCheck(every=10)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s.run(n_steps=relax_steps)
    P, nf = s.particles, s.n_fluid
    g = _gravity(s)
    lo = P.x.min(axis=0) - 2 * s.kernel.support
    hi = P.x.max(axis=0) + 2 * s.kernel.support
    y0 = P.x[:nf].min(axis=0)
    M = float(P.m[:nf].sum())

    def sample():
        x, v, rho, m = P.x[:nf], P.v[:nf], P.rho[:nf], P.m[:nf]
        ke = kinetic_energy(s)
        pe = float(-np.dot(m, (x - y0) @ g)) if g is not None else 0.0
        u = internal_energy(s.eos, rho, m)
        ok = np.isfinite(x).all(axis=1) & np.all((x >= lo) & (x <= hi), axis=1)
        mom = (m[:, None] * v).sum(axis=0)
        return {"step": s.step_count, "t": s.t, "KE": ke, "PE": pe, "U": u, "E": ke + pe + u,
                "momentum": float(np.linalg.norm(mom)), "mass": float(m.sum()), "volume": float(np.sum(m / rho)),
                "escaped": int(nf - ok.sum()), "min_r_L0": min_pair_distance(s), "inside_solids": penetrating(s)}

    series = [sample()]
    t0 = _time.perf_counter()
    failure = ""
    done = 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            while done < steps:
                n = min(sample_every, steps - done)
                s.run(n_steps=n)
                done += n
                series.append(sample())
                if log:
                    r = series[-1]
                    log(f"  step {r['step']}: E = {r['E']:.6g} J, KE = {r['KE']:.3g} J, |P| = {r['momentum']:.3g}, "
                        f"escaped = {r['escaped']}")
        except SimulationDiverged as exc:
            failure = str(exc)
    wall = _time.perf_counter() - t0
    a, b = series[0], series[-1]
    E_scale = max(abs(a["E"]), a["PE"] + a["U"], 1e-300)
    summary = {
        "scene": scene, "n_particles": int(P.n), "n_fluid": int(nf), "relax_steps": relax_steps,
        "steps": done, "t_start": a["t"], "t_end": b["t"], "wall_s": wall, "failure": failure,
        "energy_drift_rel": (b["E"] - a["E"]) / E_scale,
        "energy_max_dev_rel": max(abs(r["E"] - a["E"]) for r in series) / E_scale,
        "ke_max": max(r["KE"] for r in series),
        "momentum_max_rel": max(r["momentum"] for r in series) / (M * s.eos.c0),
        "mass_drift_rel": (b["mass"] - a["mass"]) / a["mass"],
        "volume_drift_rel": (b["volume"] - a["volume"]) / a["volume"],
        "escaped_max": max(r["escaped"] for r in series),
        "min_r_L0_min": min(r["min_r_L0"] for r in series),
        "inside_solids_max": max(r["inside_solids"] for r in series),
    }
    return {"summary": summary, "series": series}


# --- parameter extremes ----------------------------------------------------------------------------------

@dataclass
class ExtremeRun:
    scene: str
    parameter: str
    value: str
    outcome: str = ""
    detail: str = ""
    steps: int = 0
    dt_limit: float = float("nan")
    binding: str = ""
    rho_ratio_min: float = float("nan")
    rho_ratio_max: float = float("nan")
    min_pair_distance: float = float("nan")
    penetrating: int = 0
    wall_s: float = 0.0


def parameter_extremes(scenes: Iterable[str] | None = None, n_steps: int = 400, wall_limit: float = 60.0,
                       log=None) -> list[ExtremeRun]:
    """Run each :data:`EXTREMES` value on every scene that has the parameter (adaptive Δt, ``n_steps`` steps)."""
    from ..scenes import get_scene
    out = []
    for name in scenes or available_scenes():
        table = get_scene(name).param_table()
        base = {k: v for k, v in small_params(name).items() if k in table}
        n_base = None
        for pname, values in EXTREMES.items():
            if pname not in table:
                continue
            for value in values:
                if value in ("fine", "coarse"):
                    ref = base.get(pname, table[pname].default)
                    v = ref / 2 if value == "fine" else ref * 2
                    label = f"{value} ({v:g})"
                else:
                    v, label = value, f"{value:g}"
                r = ExtremeRun(name, pname, label)
                if value == "fine":
                    if n_base is None:
                        with warnings.catch_warnings():
                            warnings.simplefilter("ignore")
                            b = _scene(name).build()
                        n_base = b.particles.n * 2 ** b.particles.dim
                    if n_base > MAX_PARTICLES:
                        r.outcome, r.detail = "not run", f"~{n_base} particles at half the spacing (> {MAX_PARTICLES})"
                        out.append(r)
                        if log:
                            log(f"  {name:<12} {pname}={label:<14} {r.outcome}: {r.detail}")
                        continue
                t0 = _time.perf_counter()
                s = None
                with warnings.catch_warnings(), np.errstate(all="ignore"):
                    warnings.simplefilter("ignore")
                    try:
                        s = _scene(name, **{pname: v}).build()
                        r.dt_limit, r.binding = computed_limit(s)
                        s.checks = DivergenceCheck(rho_ratio=_density_bounds(s))
                        mon = _Monitor(wall_limit)
                        s.run(n_steps=n_steps, callbacks=[mon])
                        r.outcome = "stable"
                        r.min_pair_distance = min_pair_distance(s)
                        r.penetrating = penetrating(s)
                        if r.min_pair_distance < 0.5:
                            r.outcome, r.detail = "clumping", f"min r = {r.min_pair_distance:.2f} L0"
                    except ParameterError as exc:
                        r.outcome, r.detail = "rejected", str(exc)
                    except SimulationDiverged as exc:
                        r.outcome, r.detail = f"diverged: {exc.quantity}", f"at step {exc.step}"
                    except TimeoutError:
                        r.outcome, r.detail = "too slow", f"> {wall_limit:g} s wall"
                    except Exception as exc:  # report, never crash the whole study
                        r.outcome, r.detail = f"error: {type(exc).__name__}", str(exc)[:200]
                    if s is not None:
                        r.steps = s.step_count
                        rr = s.particles.rho[: s.n_fluid] / s.eos.rho0
                        r.rho_ratio_min, r.rho_ratio_max = float(np.nanmin(rr)), float(np.nanmax(rr))
                r.wall_s = _time.perf_counter() - t0
                out.append(r)
                if log:
                    log(f"  {name:<12} {pname}={label:<14} {r.outcome:<28} {r.detail[:80]} ({r.wall_s:.1f} s)")
    return out


# --- check overhead ----------------------------------------------------------------------------------------

def check_overhead(scene: str = "hydrostatic", params: dict | None = None, steps: int = 300,
                   repeats: int = 3, backend: str | None = None) -> dict:
    """Share of the step time spent in :class:`DivergenceCheck` and the last-good copy.

    Times the checks and the copy inside the same runs as the steps (so a
    loaded machine slows both alike); the best of ``repeats`` runs is kept.
    ``backend`` (``"numpy"``/``"numba"``) replaces the scene's default engine.
    """
    sc = _scene(scene, **(params or {}))
    s = sc.build()
    if backend is not None:
        from ..engines import make_engine
        s.engine = make_engine(s, backend)
        s.backend = s.engine.name
    s.run(n_steps=5)
    check = s.checks or DivergenceCheck()
    timer = {"check": 0.0, "copy": 0.0}

    class Timed:
        every = check.every

        def __call__(self, solver):
            t = _time.perf_counter()
            try:
                return check(solver)
            finally:
                timer["check"] += _time.perf_counter() - t

    remember = s._remember

    def timed_remember():
        t = _time.perf_counter()
        remember()
        timer["copy"] += _time.perf_counter() - t

    s.checks = Timed()
    s._remember = timed_remember
    best = None
    for _ in range(repeats):
        timer["check"] = timer["copy"] = 0.0
        t = _time.perf_counter()
        s.run(n_steps=steps)
        total = _time.perf_counter() - t
        frac = (timer["check"] + timer["copy"]) / total
        if best is None or frac < best["fraction"]:
            best = {"fraction": frac, "check_fraction": timer["check"] / total, "copy_fraction": timer["copy"] / total,
                    "step_ms": 1e3 * total / steps}
    del s._remember
    return {"scene": scene, "n_particles": int(s.particles.n), "backend": getattr(s, "backend", "numpy"),
            "steps": steps, **best}


# --- command line ------------------------------------------------------------------------------------------

def _csv_list(text: str, conv=str) -> list:
    try:
        return [conv(t) for t in split_list(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a comma-separated list, got {text!r}") from None


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``sphlab stress``."""
    p.add_argument("--quick", action="store_true",
                   help=f"short sweep (n_ref = {QUICK_N_REF}); a few minutes in all")
    p.add_argument("--scenes", type=_csv_list, default=None, metavar="A,B", help="scenes (default: all registered)")
    p.add_argument("--integrators", type=_csv_list, default=list(INTEGRATOR_ORDER), metavar="A,B",
                   help="integrators (default: kdk,euler,pc)")
    p.add_argument("--factors", type=lambda t: _csv_list(t, float), default=None, metavar="F,G",
                   help="dt factors (default: " + ",".join(f"{f:g}" for f in FACTORS) + ")")
    p.add_argument("--n-ref", type=int, default=None, metavar="N",
                   help=f"simulated time in units of the computed dt limit (default {N_REF}; --quick {QUICK_N_REF})")
    p.add_argument("--out", default="stress_out", metavar="DIR", help="output directory (default stress_out)")
    p.add_argument("--no-sweep", action="store_true", help="skip the time-step sweep")
    p.add_argument("--long", action="store_true", help="also the long run (energy/momentum/mass drift)")
    p.add_argument("--long-steps", type=int, default=100_000, metavar="N", help="steps of the long run (1e5)")
    p.add_argument("--long-scene", default=None, metavar="NAME", help="scene of the long run (droplet, else hydrostatic)")
    p.add_argument("--extremes", action="store_true", help="also the parameter extremes")
    p.add_argument("--overhead", action="store_true", help="also measure the divergence-check overhead")
    p.add_argument("--json", action="store_true", help="print one JSON summary as the last line")


def cmd_stress(args) -> int:
    """Run what the options ask for; write CSV/PNG/JSON under ``--out``; print the Markdown table."""
    from ..scenes import REGISTRY
    scenes_all = available_scenes()
    for integ in args.integrators:
        if integ not in INTEGRATORS:
            raise ParameterError(f"unknown integrator {integ!r}; valid: {', '.join(INTEGRATORS)}")
    scenes = args.scenes or scenes_all
    for sname in scenes:
        if sname not in REGISTRY:
            raise ParameterError(f"unknown scene {sname!r}; valid: {', '.join(scenes_all)}")
    if args.factors is not None and not args.factors:
        raise ParameterError("--factors: empty list of time-step factors (give F,G,...)")
    factors = args.factors or (QUICK_FACTORS if args.quick else FACTORS)
    for f in factors:
        if not (math.isfinite(f) and f > 0):
            raise ParameterError(f"--factors must be > 0, got {f}")
    n_ref = args.n_ref if args.n_ref is not None else (QUICK_N_REF if args.quick else N_REF)
    if n_ref < 1:
        raise ParameterError(f"--n-ref must be >= 1, got {n_ref}")
    if args.long_steps < 1:
        raise ParameterError(f"--long-steps must be >= 1, got {args.long_steps}")
    from ..io import check_output_dir
    check_output_dir(args.out)          # before minutes of runs, not after them
    log = (lambda m: print(m, file=sys.stderr, flush=True))
    summary: dict = {"out": args.out}
    t_all = _time.perf_counter()
    if not args.no_sweep:
        runs: list[StabilityRun] = []
        skipped = {}
        print(f"time-step sweep: factors {', '.join(f'{f:g}' for f in factors)}; T = {n_ref} x dt_limit; "
              f"criteria: {CRITERIA}", file=sys.stderr)
        for sname in scenes:
            try:
                probe = _scene(sname).build() if sname not in PRESETS else None
            except Exception as exc:  # a scene that cannot even build at its defaults
                skipped[sname] = f"build failed: {type(exc).__name__}: {exc}"
                continue
            if probe is not None and probe.particles.n > MAX_PARTICLES:
                skipped[sname] = f"{probe.particles.n} particles at its defaults (> {MAX_PARTICLES}); add a preset"
                continue
            try:
                runs += sweep_scene(sname, args.integrators, factors, n_ref, log=log)
            except SphlabError as exc:
                skipped[sname] = f"{type(exc).__name__}: {exc}"
        for k, v in skipped.items():
            log(f"  skipped {k}: {v}")
        write_csv(os.path.join(args.out, "stability.csv"), runs)
        if runs:
            plot_stability_map(runs, os.path.join(args.out, "stability_map.png"))
            table = markdown_table(runs)
            print(table)
            with open(os.path.join(args.out, "stability_table.txt"), "w") as fh:
                fh.write(table + "\n")
        summary["largest_stable"] = {f"{s}/{g}": f for (s, g), f in largest_stable(runs).items()}
        summary["skipped"] = skipped
    if args.overhead:
        from ..engines import available_backends
        ov = [check_overhead("hydrostatic", dict(L0=L0, width=0.2, height=0.2), steps=steps, backend=b)
              for b in available_backends() for L0, steps in ((0.02, 300), (0.005, 100))]
        for o in ov:
            print(f"check overhead: {o['scene']} {o['n_particles']} particles ({o['backend']}): "
                  f"{100 * o['fraction']:.2f} % of {o['step_ms']:.2f} ms/step "
                  f"(checks {100 * o['check_fraction']:.2f} %, last-good copy {100 * o['copy_fraction']:.2f} %)")
        summary["overhead"] = ov
        with open(os.path.join(args.out, "overhead.json"), "w") as fh:
            json.dump(ov, fh, indent=1)
    if args.extremes:
        ex = parameter_extremes(scenes, n_steps=200 if args.quick else 400, log=log)
        write_csv(os.path.join(args.out, "extremes.csv"), ex)
        print("\n| scene | parameter | value | outcome | detail | dt limit (s) | binding |")
        print("|---|---|---|---|---|---|---|")
        for r in ex:
            print(f"| {r.scene} | {r.parameter} | {r.value} | {r.outcome} | {r.detail[:90]} | {r.dt_limit:.3g} | "
                  f"{r.binding} |")
        summary["extremes"] = [asdict(r) for r in ex]
    if args.long:
        lr = long_run(args.long_scene, steps=args.long_steps, log=log)
        write_csv(os.path.join(args.out, "long_run.csv"), lr["series"])
        with open(os.path.join(args.out, "long_run.json"), "w") as fh:
            json.dump(lr["summary"], fh, indent=1, default=str)
        print("\nlong run: " + ", ".join(f"{k} = {v:.4g}" if isinstance(v, float) else f"{k} = {v}"
                                         for k, v in lr["summary"].items()))
        summary["long_run"] = lr["summary"]
    summary["wall_s"] = _time.perf_counter() - t_all
    print(f"\nstress: done in {summary['wall_s']:.0f} s; outputs in {args.out}", file=sys.stderr)
    if args.json:
        from .._json import dumps
        print(dumps(summary))      # strict JSON: a NaN (unstable case) becomes null
    return 0


def register_cli(subparsers) -> None:
    """Add ``sphlab stress`` to the CLI."""
    p = subparsers.add_parser("stress", help="numerical-stability stress tests (time-step sweep, long runs)",
                              description=__doc__.split("\n\n")[0])
    add_arguments(p)
    p.set_defaults(func=cmd_stress)


def main(argv=None) -> int:
    """``python -m sphlab.tools.stress``: the same as ``sphlab stress``."""
    from ..cli import _Parser
    ap = _Parser(prog="python -m sphlab.tools.stress", description="sphlab numerical-stability stress tests")
    add_arguments(ap)
    args = ap.parse_args(argv)
    try:
        return cmd_stress(args)
    except SphlabError as exc:
        print(f"sphlab: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
