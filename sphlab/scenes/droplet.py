"""A 2D liquid drop in vacuum, zero gravity: a jittered circle (or a square, paper Fig. 3a) relaxes to a round drop.

The drop's surface tension is measured by Young–Laplace (paper Eq. 21,
``γ = ΔP·R`` in 2D): the bulk pressure is the EOS pressure plus the virial
pressure of the pairwise force, averaged over the particles deeper than one
kernel support (3h) below the surface and over a late time window; R is the
radius of the circle fitted to the drop's outermost particles, moved half a
spacing outwards onto the liquid boundary.

Run protocol (all times in s): the start shape relaxes freely, a
:class:`~sphlab.forces.damping.RelaxationDamping` then removes the
remaining sloshing and breathing (a relaxation device, not physics), and the
quantities are averaged over ``[measure_start, t_end]`` after the damping
has been released.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from ..errors import ParameterError
from ..forces import ArtificialViscosity, PressureGradient
from ..forces.damping import RelaxationDamping
from ..forces.pairwise import PairwiseForce, RepulsiveCore
from ..kernels import make_kernel
from ..measure.stats import block_sem
from ..measure.surface import (LIQUID_GAP_TOL, LIQUID_PAIR_GAP, LIQUID_PAIR_LAG, LIQUID_PAIR_TOL,  # noqa: F401
                               LIQUID_RING_TOL, boundary_ring, drop_shape, liquid_check)  # drop_shape: read from here
from ..measure.virial import evaluation_velocity, kinetic_pressure, mechanical_pressure
from ..observers import SampleRecorder
from ..particles import Particles, jitter, lattice
from ..solver import DivergenceCheck, Solver
from . import wetting_model as wm
from . import params as P
from .base import Param, Quantity, Scene, register, settling_check


# --- measurement helpers (also used by calibrate and the sessile scenes) -------------------------

def bulk_pressure(solver, center, radius: float, depth: float, method: str = "eos") -> dict:
    """Bulk pressure of a drop: EOS pressure + pair-force virial + kinetic term, over particles deeper than ``depth``.

    ``P = Σ_i V_i p_i / V + Σ_i ½Σ_j r_ij·F_ij / (d V) + Σ_i m_i |v_i − v̄|² / (d V)``, ``F_ij`` the cohesion
    (:class:`~sphlab.forces.pairwise.PairwiseForce` of either profile and a
    :class:`~sphlab.forces.pairwise.RepulsiveCore`), over the liquid with
    ``|x_i − center| < radius − depth``, ``V_i = m_i/ρ_i``, ``V = Σ V_i`` (formulas.md, "Pressure of a
    pairwise-force fluid"); the kinetic term is the thermal pressure under a
    :class:`~sphlab.forces.thermostat.DPDThermostat` (≈ 0 at rest). ``method="mechanical"`` replaces the EOS
    pressure by the virial of the SPH pair forces (:func:`sphlab.measure.virial.mechanical_pressure`): the same at
    rest, the only right one under a thermostat, whose damping by the AV is a pressure the EOS does not see
    (docs/model.md §6e). A drop with less than two spacings of bulk is read over its inner half radius
    (``shallow`` True: the surface's density ripple, docs/model.md §4).

    Returns ``p``, ``p_eos``, ``p_virial``, ``p_kinetic`` (Pa), ``n``, ``rho`` (kg/m^d), ``shallow``; with
    ``method="mechanical"`` also ``p_sph``, ``p_av``, ``p_thermostat`` (Pa, the pressure gradient's, the AV's and
    the thermostat's virials; ``p`` sums every pair force's, :func:`sphlab.measure.virial.force_virials`).
    """
    from ..validation import check_choice
    check_choice("method", method, ("eos", "mechanical"))
    P = solver.particles
    nf = solver.n_fluid
    x = P.x[:nf]
    r = np.linalg.norm(x - np.asarray(center), axis=1)
    rb = radius - depth
    # a drop too small for a bulk this deep is read over its inner half radius, and says so ("shallow")
    shallow = rb < 2.0 * (P.m[0] / solver.eos.rho0) ** (1.0 / P.dim)
    if shallow:
        rb = 0.5 * radius
    m = r < rb
    if not m.any():
        return {"p": float("nan"), "p_eos": float("nan"), "p_virial": float("nan"), "p_kinetic": float("nan"), "n": 0,
                "rho": float("nan"), "shallow": True}
    vol = P.m[:nf][m] / P.rho[:nf][m]
    V = float(vol.sum())
    p_eos = float(np.sum(vol * P.p[:nf][m]) / V)
    p_kin = kinetic_pressure(P, m, V, evaluation_velocity(solver))
    # the liquid's cohesion: Eq. 13's force (either profile) and a repulsive core beside it
    pair_forces = [f for f in solver.forces if isinstance(f, (PairwiseForce, RepulsiveCore))]
    names = {type(f).__name__ for f in pair_forces}
    if pair_forces:
        from ..measure.virial import force_virials
        vir = force_virials(solver, only=pair_forces)
        p_vir = float(sum(v[m].sum() for v in vir.values()) / (P.dim * V))
    else:
        p_vir = 0.0    # no pair force (the solver drops one with alpha1 = 0): the EOS pressure is all there is
    out = {"p": p_eos + p_vir + p_kin, "p_eos": p_eos, "p_virial": p_vir, "p_kinetic": p_kin, "n": int(m.sum()),
           "rho": float(np.mean(P.rho[:nf][m])), "shallow": bool(shallow)}
    if method == "mechanical":
        mp = mechanical_pressure(solver, m)
        out.update(p=mp["p"], p_virial=sum(mp.get(f"p_{name}", 0.0) for name in names),
                   p_sph=mp.get("p_PressureGradient", 0.0),
                   p_av=mp.get("p_ArtificialViscosity", 0.0), p_thermostat=mp.get("p_DPDThermostat", 0.0))
    return out


class DropRecorder(SampleRecorder):
    """Samples shape and bulk pressure of a drop every ``every`` steps once ``t >= t_start``.

    It also keeps the liquid's positions of the samples of the last ``lag``
    seconds (and the newest one older than that), for :meth:`positions_before`.
    """

    def __init__(self, spacing: float, depth: float, t_start: float, every: int = 10, method: str = "eos",
                 lag: float = LIQUID_PAIR_LAG) -> None:
        super().__init__(every=every)
        self.spacing = spacing
        self.depth = depth
        self.t_start = t_start
        self.method = method
        self.lag = lag
        self.samples: list[dict] = []
        self._recent: list[tuple[float, np.ndarray]] = []

    def positions_before(self, t: float) -> tuple[np.ndarray | None, float | None]:
        """The newest kept positions (m) at least ``lag`` before ``t``, and their time (s); (None, None) if none
        is kept (a window shorter than ``lag``, or a run resumed less than ``lag`` ago)."""
        old = [(ts, x) for ts, x in self._recent if ts <= t - self.lag * (1 - 1e-9)]
        return (old[-1][1], old[-1][0]) if old else (None, None)

    def __call__(self, solver):
        if solver.t < self.t_start * (1 - 1e-12):
            return
        x = solver.particles.x[:solver.n_fluid]
        self._recent.append((float(solver.t), x.copy()))
        while len(self._recent) > 1 and self._recent[1][0] <= solver.t - self.lag:
            self._recent.pop(0)
        shape = drop_shape(x, self.spacing)
        pr = bulk_pressure(solver, shape["center"], shape["radius"], self.depth, self.method)
        self.samples.append({"t": solver.t, **{k: v for k, v in shape.items() if k != "center"}, **pr,
                             "gamma": pr["p"] * shape["radius"]})


def _stat(samples, key):
    v = np.array([s[key] for s in samples], dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return float("nan"), float("nan")
    return float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0


#: the averaging window of a drop at a temperature (the thermal sets of the wetting model): the bulk pressure of the
#: default drop (about 70 bulk particles) then scatters by ±350 Pa from sample to sample (γ by ±0.25 N/m), so the
#: default window of 0.55–0.75 ms leaves its γ uncertain by ±0.07 N/m and unsettled; averaged until 3 ms, by
#: ±0.003 N/m (docs/model.md §6f)
THERMAL_WINDOW = {"t_end": 3.0e-3}
#: the droplet's own protocol per wetting model, applied after the model's values (the user's own values win):
#: the window above for every set that turns the thermostat on
PROTOCOL_SET = ("wetting_model", {name: THERMAL_WINDOW for name, values in wm.MODELS.items()
                                  if values.get("thermal_speed", 0.0) > 0}, "standard")


@register
class Droplet(Scene):
    """A circular (or square) block of liquid in vacuum relaxing to a round drop; γ by Young–Laplace.

    The model is the one of ``docs/model.md``. The defaults are the calibration drop at paper resolution
    (L0 = 25 µm, h = 3 L0): a jittered circle of R ≈ 29 L0 (2 816 particles), damped over 0.05–0.5 ms and
    averaged over 0.55–0.75 ms (:data:`sphlab.studies.calibrate.DROPLET_PRESET`, the shipped γ(α1) table's
    protocol): γ = 0.289 N/m at α1 = 5.42e-4 J (Table 1: 0.28). Larger drops breathe longer: 1.6 mm (R = 35 L0)
    reads 0.2895 N/m, 1.9 mm (R = 42 L0) 0.2881 N/m with a drift the run reports unless damping and window grow
    with the size (:func:`sphlab.studies.calibrate.droplet_protocol`: 0.2881 N/m, settled). A square start
    (``start=square``, Fig. 3a) needs a longer undamped collapse: damped over 0.6–1.2 ms, window 1.25–1.6 ms, a
    1.325 mm square reads γ = 0.251 N/m, a 1.1 mm one 0.255. Under a wetting-model set with the thermostat on
    (``wetting_model=thermal`` or ``thermal_core``) the window reaches to ``t_end`` = 3 ms
    (:data:`THERMAL_WINDOW`), unless the user sets it.
    """

    name = "droplet"
    description = "2D drop in vacuum relaxing to a circle; surface tension by Young-Laplace (paper Fig. 3)"
    named_sets = (wm.MODEL_SET, PROTOCOL_SET)
    params = (
        P.L0,
        P.H_FACTOR,
        Param("side", 1.325e-3, "m", "side of the initial square (circle: same area; 1.325 mm: R = 29 L0, the "
              "calibration drop)", lo=0.0, lo_open=True),
        Param("start", "circle", "", "initial shape (square: the paper's Fig. 3a relaxation)", kind="str",
              choices=("square", "circle")),
        P.RHO0,
        P.C0,
        P.CHI,
        P.EOS,
        P.ALPHA1,
        *wm.PAIR_PARAMS,
        wm.MODEL_PARAM,
        P.AV_ALPHA,
        P.JITTER,
        P.JITTER_GAP,
        *wm.CORE_PARAMS,
        *wm.THERMOSTAT_PARAMS,
        Param("pressure", "auto", "", "bulk pressure for Young-Laplace: eos (EOS + pair virial), mechanical (virial "
              "of every pair force, docs/model.md §6e) or auto (mechanical when the thermostat is on)", kind="str",
              choices=("auto", "eos", "mechanical")),
        P.DAMPING.variant(doc="relaxation damping rate during [damp_start, damp_end]"),
        Param("damp_start", 5.0e-5, "s", "start of the relaxation damping", lo=0.0),
        P.DAMP_END.variant(default=5.0e-4),
        P.MEASURE_START.variant(default=5.5e-4),
        P.SAMPLE_EVERY,
        Param("bulk_depth", 6.5, "h", "bulk = particles deeper than bulk_depth*h below the surface (6.5 at c0 = 12.5 m/s; the "
              "c0 = 20 m/s sets use 8: docs/model.md §4, §6e)", lo=0.0),
        P.T_END.variant(default=7.5e-4),
        *wm.SOUND_SPEED_PARAMS,
    )

    quantities = (
        Quantity("gamma", "surface tension gamma = dP R (+- error of the mean)", "N/m", spread="gamma_sem",
                 paper=0.28, source="Table 1, alpha1 = 5.42e-4 J", when=(("alpha1", 5.42e-4),)),
        Quantity("gamma_std", "spread of the gamma samples (std)", "N/m"),
        Quantity("pressure", "bulk pressure dP (EOS + virial + kinetic)", "Pa", spread="pressure_std"),
        Quantity("p_eos", "  EOS part of dP", "Pa"),
        Quantity("p_virial", "  pair-force virial part of dP", "Pa"),
        Quantity("p_kinetic", "  kinetic part of dP", "Pa"),
        Quantity("p_sph", "  SPH pressure-gradient virial", "Pa"),
        Quantity("p_av", "  artificial-viscosity virial", "Pa"),
        Quantity("p_thermostat", "  thermostat virial", "Pa"),
        Quantity("pressure_method", "bulk-pressure method"),
        Quantity("radius", "drop radius R (window mean)", "m", scale=1e3, shown_unit="mm"),
        Quantity("radius_final", "drop radius at t_end", "m", scale=1e3, shown_unit="mm"),
        Quantity("radius_area", "radius of a circle of the drop's area", "m", scale=1e3, shown_unit="mm"),
        Quantity("bulk_density", "mean density of the bulk", "kg/m^3"),
        Quantity("bulk_particles", "particles in the bulk (deeper than bulk_depth h)"),
        Quantity("bulk_shallow", "bulk read over the inner half radius (drop too small)"),
        Quantity("circularity", "circularity 4 pi A / P^2 (circle 1, square 0.785)"),
        Quantity("spread_L0", "boundary radius max - min", "L0"),
        Quantity("ring_rms_L0", "boundary radius rms", "L0"),
        Quantity("max_speed", "largest particle speed at t_end", "m/s"),
        Quantity("liquid", "liquid check: even rings, no gap under the surface, no paired particles"),
        Quantity("density_ring_dev", f"  largest ring density deviation from the mean (limit {LIQUID_RING_TOL:g})"),
        Quantity("density_ring_min", "  lowest ring density / rho0"),
        Quantity("density_ring_max", "  highest ring density / rho0"),
        Quantity("surface_ring_min", f"  emptiest ring under the surface / the mean (limit {LIQUID_GAP_TOL:g})"),
        Quantity("paired_share", f"  share paired: nearest < {LIQUID_PAIR_GAP:g} L0 for {LIQUID_PAIR_LAG * 1e3:g} ms "
                 f"(limit {LIQUID_PAIR_TOL:g})"),
        Quantity("paired_share_state", f"  share within {LIQUID_PAIR_GAP:g} L0 of another at t_end"),
        Quantity("paired_lag", "  time between the pair count's two states", "s", scale=1e3, shown_unit="ms"),
        Quantity("c0_effective", "sound speed under c0_rule", "m/s"),
        Quantity("time_scale", "time scale factor under c0_rule"),
        Quantity("window", "measurement window", "s", scale=1e3, shown_unit="ms"),
        Quantity("n_samples", "samples in the window"),
    )

    @property
    def effective(self):
        """The parameters the run uses: ``p`` with the ``c0_rule`` applied (speeds, rates and times rescaled).

        Derived from ``p`` on every access, so it never lags behind it (``p`` itself under ``fixed``).
        """
        return wm.cohesion_scaled(self.p, self.param_table())

    def check(self):
        p = self.p
        if p.side < 6 * p.L0:
            raise ParameterError(f"parameter 'side' = {p.side:g} m must be >= 6 L0 = {6 * p.L0:g} m")
        if not p.damp_start <= p.damp_end:
            raise ParameterError(f"damp_start ({p.damp_start:g} s) must be <= damp_end ({p.damp_end:g} s)")
        if p.measure_start >= p.t_end:
            raise ParameterError(f"measure_start ({p.measure_start:g} s) must be < t_end ({p.t_end:g} s)")
        # under c0_rule = cohesion: alpha1 = 0, or a rescaled value out of its range, is refused now, not at build()
        wm.cohesion_scaled(p, self.param_table())

    @property
    def h(self) -> float:
        return self.p.h_factor * self.p.L0

    def positions(self) -> np.ndarray:
        """Initial liquid positions (m), centred on the origin, with the initial disorder."""
        p = self.p
        n = max(2, int(round(p.side / p.L0)))
        a = 0.5 * n * p.L0
        if p.start == "square":
            x = lattice([-a, -a], [a, a], p.L0)
        else:
            R = n * p.L0 / math.sqrt(math.pi)
            x = lattice([-R - p.L0, -R - p.L0], [R + p.L0, R + p.L0], p.L0)
            x = x[np.sum(x * x, axis=1) <= R * R]
        if p.jitter > 0:
            x = jitter(x, p.jitter * p.L0, self.rng(), min_gap=p.jitter_gap * p.L0)
        return x

    def forces(self):
        p = self.effective
        forces = [PressureGradient(), ArtificialViscosity(p.av_alpha),
                  wm.pair_force(p, self.h, p.alpha1)]
        if p.damping > 0 and p.damp_end > p.damp_start:
            forces.append(RelaxationDamping(p.damping, p.damp_end, t_start=p.damp_start))
        forces += wm.core_forces(p) + wm.thermostat_forces(p)
        return forces

    def build(self) -> Solver:
        p = self.effective
        kernel = make_kernel(p.kernel, self.h, 2)
        eos = P.make_eos(p)
        fluid = Particles.create(self.positions(), mass=p.rho0 * p.L0 ** 2, rho0=p.rho0)
        # the jittered start has corner particles far below rho0 (summation density): widen the range
        checks = DivergenceCheck(rho_ratio=(0.05, 5.0), max_mach=1.0)
        return Solver(fluid, kernel, self.with_added_forces(self.forces()), eos, density="summation",
                      timestep=self.timestep(),
                      checks=checks, name=self.name)

    @property
    def pressure_method(self) -> str:
        """The bulk-pressure method in use ("eos" or "mechanical"; see the ``pressure`` parameter)."""
        p = self.p
        if p.pressure == "auto":
            return "mechanical" if p.thermal_speed > 0 else "eos"
        return p.pressure

    def observers(self, solver):
        e = self.effective
        self.recorder = DropRecorder(e.L0, e.bulk_depth * self.h, e.measure_start, e.sample_every,
                                     self.pressure_method)
        return [self.recorder]

    def assess(self, solver, measured: dict) -> tuple[bool, list[str]]:
        """Settled when γ's samples over ``[measure_start, t_end]`` have an error of the mean and a drift
        within 3 % of γ, with no relaxation damping inside the window; warned: a shallow bulk."""
        p = self.effective
        S = [s for s in self.recorder.samples if s["t"] >= p.measure_start * (1 - 1e-12)]
        warns = settling_check([s["t"] for s in S], [s["gamma"] for s in S], (p.measure_start, p.t_end),
                               "gamma", "N/m", rel=0.03)
        if p.damping > 0 and p.damp_end > p.measure_start and p.damp_start < float(solver.t):
            warns.append(f"the relaxation damping acts until damp_end = {p.damp_end:.4g} s, inside the measurement "
                         f"window from measure_start = {p.measure_start:.4g} s: the drop measured is a damped one; "
                         "set measure_start > damp_end")
        return not warns, warns

    def measure(self, solver) -> dict:
        p = self.effective
        x = solver.particles.x[:solver.n_fluid]
        shape = drop_shape(x, p.L0)
        S = self.recorder.samples
        if not S:
            self.recorder(solver)
            S = self.recorder.samples
        g, gs = _stat(S, "gamma")
        gv = np.array([s["gamma"] for s in S], dtype=float)
        gv = gv[np.isfinite(gv)]
        # the error of the mean from block means: samples 10 steps apart are correlated (breathing, thermal noise)
        sem = block_sem(gv) if gv.size >= 16 else (gs / math.sqrt(gv.size) if gv.size > 1 else float("nan"))
        out = {"gamma": g, "gamma_std": gs, "gamma_sem": sem, "n_samples": len(S),
               "window": [p.measure_start, float(solver.t)]}
        for k in ("p", "p_eos", "p_virial", "p_kinetic", "p_sph", "p_av", "p_thermostat", "radius", "rho"):
            if k in S[0]:
                out[{"p": "pressure", "rho": "bulk_density"}.get(k, k)] = _stat(S, k)[0]
        out["pressure_method"] = self.pressure_method
        if self.p.c0_rule != "fixed":
            out["c0_effective"] = p.c0
            out["time_scale"] = 1.0 / wm.cohesion_factor(self.p)
        out["pressure_std"] = _stat(S, "p")[1]
        out["bulk_particles"] = int(np.mean([s["n"] for s in S]))
        out["bulk_shallow"] = any(s.get("shallow", False) for s in S)
        if out["bulk_shallow"]:
            msg = (f"droplet: a drop of radius {shape['radius'] / p.L0:.1f} L0 has no bulk {p.bulk_depth:g} h "
                   f"= {p.bulk_depth * p.h_factor:g} L0 below its surface; its pressure (and gamma) was read "
                   "over the inner half radius, within the surface's density ripple (docs/model.md §4): "
                   "enlarge side or lower bulk_depth")
            out["warnings"] = [msg]
            warnings.warn(msg, stacklevel=2)
        out.update({"radius_final": shape["radius"], "radius_area": shape["radius_area"],
                    "circularity": shape["circularity"], "spread_L0": shape["spread"],
                    "ring_rms_L0": shape["ring_rms"],
                    "max_speed": float(np.sqrt(np.max(np.sum(solver.particles.v[:solver.n_fluid] ** 2, axis=1))))})
        # a round outline does not make a liquid: a drop condensed into shells has empty rings inside
        # pairs count only where they held since LIQUID_PAIR_LAG ago: a thermal liquid's particles pass that close
        x_before, t_before = self.recorder.positions_before(float(solver.t))
        liq = liquid_check(x, solver.particles.m[:solver.n_fluid], shape["center"], shape["radius"], p.L0, p.rho0,
                           x_before=x_before)
        if liq["liquid"] is not None:      # a drop too small for one ring gets no verdict, and no such keys
            out.update({k: liq[k] for k in ("liquid", "paired_share", "paired_share_state", "density_ring_min",
                                                  "density_ring_max", "density_ring_dev", "surface_ring_min")})
            out["paired_lag"] = None if t_before is None else float(solver.t) - t_before
        if liq["liquid"] is False:
            warnings.warn(f"droplet: {liq['message']}", stacklevel=2)
        return out
