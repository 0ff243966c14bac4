"""The time-step sweep: every scene and integrator at fixed Δt = f × the computed limit (s)."""
from __future__ import annotations

import copy
import math
import os
import time as _time
import warnings
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from ...errors import SimulationDiverged, SphlabError
from ...integrators import make_integrator
from ...observers import Observer
from ...solver import DivergenceCheck
from .. import write_csv as _write_csv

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


def available_scenes() -> list[str]:
    """Registered scene names (every scene module imported)."""
    from ...scenes import REGISTRY, get_scene
    get_scene("hydrostatic")
    return sorted(REGISTRY)


def small_params(name: str) -> dict:
    """The sweep's size for scene ``name``: :data:`PRESETS`, else ``preset="coarse"`` if offered, else {}."""
    from ...scenes import get_scene
    if name in PRESETS:
        return dict(PRESETS[name])
    p = get_scene(name).param_table().get("preset")
    return {"preset": "coarse"} if p is not None and p.choices and "coarse" in p.choices else {}


def _scene(name: str, **params):
    from ...scenes import get_scene
    cls = get_scene(name)
    table = cls.param_table()
    kw = {k: v for k, v in {**small_params(name), **params}.items() if k in table}
    return cls(**kw)


def spacing(solver) -> float:
    """Fluid particle spacing (m) from the median fluid volume m/ρ0."""
    return solver.particles.fluid_spacing(solver.eos.rho0)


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
        self.ke_max = max(self.ke_max, solver.particles.kinetic_energy())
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
    s.timestep.warned = True                      # the sweep exceeds the limit on purpose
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
    """Dataclass rows (or dicts) to a CSV file, floats to 6 digits."""
    return _write_csv(path, rows, "{:.6g}")


_ABBREV = {"density ratio": "ρ", "speed": "v", "liquid inside solids": "wall", "kinetic energy unbounded": "KE",
           "finite state": "NaN", "wall-time budget": "time"}


def plot_stability_map(runs: list[StabilityRun], path: str) -> str:
    """Scene × integrator (rows) against Δt factor (columns): green stable, red failed (with the reason)."""
    from ..._mpl import pyplot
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
