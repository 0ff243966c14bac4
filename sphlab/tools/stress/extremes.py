"""The long run (energy, momentum, mass drift), the parameter extremes and the divergence checks' overhead."""
from __future__ import annotations

import time as _time
import warnings
from dataclasses import dataclass
from typing import Iterable

import numpy as np

from ...errors import ParameterError, SimulationDiverged
from ...solver import DivergenceCheck
from .sweep import MAX_PARTICLES, _density_bounds, _Monitor, _scene, available_scenes, computed_limit, \
    min_pair_distance, penetrating, small_params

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


# --- long run ------------------------------------------------------------------------------------------

def internal_energy(eos, rho: np.ndarray, m: np.ndarray) -> float:
    """EOS internal energy Σ m e(ρ) (J; J/m in 2D), e(ρ0) = 0, from de = p/ρ² dρ.

    Tait: ``e = B [ρ^(χ−1)/((χ−1) ρ0^χ) + 1/ρ − χ/((χ−1) ρ0)]``;
    linear: ``e = c0² [ln(ρ/ρ0) + ρ0/ρ − 1]`` (background pressure ignored).
    NaN for other EOS.
    """
    from ...eos import LinearEOS, TaitEOS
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
        x, rho, m = P.x[:nf], P.rho[:nf], P.m[:nf]
        ke = P.kinetic_energy()
        pe = float(-np.dot(m, (x - y0) @ g)) if g is not None else 0.0
        u = internal_energy(s.eos, rho, m)
        ok = np.isfinite(x).all(axis=1) & np.all((x >= lo) & (x <= hi), axis=1)
        return {"step": s.step_count, "t": s.t, "KE": ke, "PE": pe, "U": u, "E": ke + pe + u,
                "momentum": float(np.linalg.norm(P.momentum())), "mass": float(m.sum()), "volume": float(np.sum(m / rho)),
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
    from ...scenes import get_scene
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
        from ...engines import make_engine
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
