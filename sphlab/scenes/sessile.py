"""Sessile drop on a flat substrate under gravity: the static contact angle (paper Fig. 4).

A 2D drop of ``area`` (paper: 2.5 mm²) starts on a substrate (``substrate_thickness``, paper: 0.1 mm) as a
semicircle (its contact line must advance or recede to the equilibrium angle) or a flat rectangle of the same
area, and settles under cohesion (α1), adhesion (α2), gravity and the Monaghan–Kajtar wall repulsion. The angle
is the paper's measurement (§3.2): a circle fitted to the free-surface particles above the first
``exclude_layers`` liquid layers, intersected with ``y = 0``, averaged over ``[measure_start, t_end]`` (mean ±
std). A :class:`~sphlab.forces.damping.RelaxationDamping` may remove the start's kinetic energy (a relaxation
device, not physics); it ends before the averaging window.
"""
from __future__ import annotations

import math

import numpy as np

from ..eos import TaitEOS
from ..errors import ParameterError
from ..forces import ArtificialViscosity, Gravity, PressureGradient
from ..forces.damping import RelaxationDamping
from ..forces.interfacial_viscosity import InterfacialViscosity
from ..forces.planar_wall import PlanarWall
from ..forces.wall_repulsion import WallRepulsion
from ..kernels import make_kernel
from ..observers import SampleRecorder
from ..particles import Particles, jitter, lattice, wall_layers
from ..solver import DivergenceCheck, Solver
from . import wetting_model as wm
from . import params as P
from .base import Param, Quantity, Scene, register, settling_check


def surface_mask(x: np.ndarray, spacing: float, others=None) -> np.ndarray:
    """Free-surface particles of a disordered liquid (m): :func:`~sphlab.measure.free_surface` tuned for it.

    A neighbour radius of 3 L0 and a centroid-offset threshold of 0.6 L0
    (defaults 2 L0 and 0.25 L0 are meant for lattices: the ±0.3 L0 start
    disorder flags bulk particles there).
    """
    from ..measure import free_surface
    return free_surface(x, spacing, others=others, radius_factor=3.0, threshold=0.6)


def film_particles(x: np.ndarray, spacing: float, wall_y: float, left: float, right: float) -> int:
    """Liquid particles of a wetting film: within 2 L0 of the wall and over 3 L0 outside the contact points.

    A wall whose first-layer adhesion beats the liquid's cohesion pulls a
    monolayer out of the drop across the whole substrate; the drop then
    shrinks and its "angle" is not a static one. Positions in m; the last
    axis is "up" (2D: the contact points ``left < right`` along x).
    """
    low = x[:, -1] < wall_y + 2.0 * spacing
    out = (x[:, 0] < left - 3.0 * spacing) | (x[:, 0] > right + 3.0 * spacing)
    return int(np.count_nonzero(low & out))


class AngleRecorder(SampleRecorder):
    """Samples the sessile contact angle every ``every`` steps once ``t >= t_start``.

    ``angle`` is the paper's measurement: one circle fitted to the free surface above the first
    ``exclude_layers`` layers, intersected with the flat wall. ``left``/``right``: the angle of a circle fitted to
    that side's half of the outermost surface particles (the ``angle_outer`` points, split at their circle's
    centre; NaN when a half holds too few), which differ for an asymmetric drop. Outermost particles, not every
    flagged one: flagged bulk particles pull a half-arc fit far more than a circle (rms 1.9 against 0.45 L0).
    """

    def __init__(self, spacing: float, wall_y: float, exclude_layers: float, t_start: float, every: int) -> None:
        super().__init__(every=every)
        self.spacing = spacing
        self.wall_y = wall_y
        self.exclude_layers = exclude_layers
        self.t_start = t_start
        self.samples: list[dict] = []

    def liquid_surface(self, solver) -> tuple[np.ndarray, np.ndarray]:
        """Liquid positions (m) and their free-surface mask; the last axis is "up" (2D and 3D)."""
        P = solver.particles
        nf = solver.n_fluid
        x = P.x[:nf]
        xs = P.x[nf:]
        near = xs[xs[:, -1] > self.wall_y - 4 * self.spacing]
        return x, surface_mask(x, self.spacing, others=near)

    def measure(self, solver) -> dict:
        from ..measure import sessile_contact_angle
        P = solver.particles
        nf = solver.n_fluid
        x, mask = self.liquid_surface(solver)
        res = sessile_contact_angle(x, self.spacing, self.wall_y, exclude_layers=self.exclude_layers,
                                    surface_mask=mask)
        outer = sessile_contact_angle(x, self.spacing, self.wall_y, exclude_layers=self.exclude_layers,
                                      surface_mask=mask, outer_only=True)
        sides = {}
        for side in ("left", "right"):      # one circle a side: the one circle's two angles are the same number
            try:
                sides[side] = sessile_contact_angle(x, self.spacing, self.wall_y, exclude_layers=self.exclude_layers,
                                                    surface_mask=mask, side=side, outer_only=True).angle
            except ParameterError:
                sides[side] = float("nan")
        return {"t": solver.t, "angle": res.angle, "left": sides["left"], "right": sides["right"],
                "angle_outer": outer.angle, "rms_outer": outer.rms,
                "base": res.base_width, "rms": res.rms, "n_fit": res.n,
                "film": film_particles(x, self.spacing, self.wall_y, res.contact_left[0], res.contact_right[0]),
                "height": float(x[:, 1].max() - self.wall_y + 0.5 * self.spacing),
                "min_gap": float(x[:, 1].min() - self.wall_y),
                "max_speed": float(np.sqrt(np.max(np.einsum("ij,ij->i", P.v[:nf], P.v[:nf]))))}

    def __call__(self, solver):
        if solver.t < self.t_start * (1 - 1e-12):
            return
        try:
            self.samples.append(self.measure(solver))
        except ParameterError:
            pass  # no circle this sample (e.g. a drop still far from a cap)


def assess_angle(scene, solver, measured: dict, tol: float = 1.0) -> tuple[bool, list[str]]:
    """:meth:`Scene.assess` of a sessile scene: the angle samples of ``[measure_start, t_end]`` within ``tol`` (deg)."""
    p = scene.p
    S = [s for s in scene.recorder.samples if s["t"] >= p.measure_start * (1 - 1e-12)]
    warns = settling_check([s["t"] for s in S], [s["angle"] for s in S], (p.measure_start, p.t_end),
                           "the contact angle", "deg", abs_tol=tol)
    if measured.get("error"):
        warns.append(f"no contact angle: {measured['error']}")
    if measured.get("film_particles"):
        warns.append(f"{measured['film_particles']} liquid particles form a film beside the drop: it is spreading, "
                     "its angle is not a static one (a weaker alpha2 or a denser wall)")
    return not warns, warns


def check_window(p) -> None:
    """The averaging window ``[measure_start, t_end]`` and the relaxation damping that must end before it."""
    if p.measure_start >= p.t_end:
        raise ParameterError(f"measure_start ({p.measure_start:g} s) must be < t_end ({p.t_end:g} s)")
    if p.damp_end > p.measure_start and p.damping > 0:
        raise ParameterError(f"damp_end ({p.damp_end:g} s) must be <= measure_start ({p.measure_start:g} s): "
                             "the damping is a relaxation device and must be off while measuring")


def _nanmean(values) -> float:
    """Mean of the finite values (NaN when there is none)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else float("nan")


def _cap_angle(area: float, base: float) -> float:
    """Contact angle (deg) of the circular cap of ``area`` and ``base`` width (a check of the fit)."""
    from scipy.optimize import brentq
    a = area / (0.25 * base * base)

    def f(t):  # area of a cap of half-base 1 and angle t, minus a
        return (t - math.sin(t) * math.cos(t)) / math.sin(t) ** 2 - a
    try:
        return math.degrees(brentq(f, 1e-4, math.pi - 1e-4))
    except ValueError:
        return float("nan")


@register
class Sessile(Scene):
    """2D sessile drop on a flat substrate: the static contact angle θs(α1, α2) (paper Fig. 4).

    The defaults are the paper's geometry at paper resolution (4000 liquid
    particles); CI-sized runs use a coarser ``L0`` or a smaller ``area``.
    The wall model (spacing, layers, Monaghan–Kajtar constants) is the one
    documented in ``docs/model.md``; θs(α2) is calibrated for it.
    """

    name = "sessile"
    description = "2D sessile drop on a substrate: static contact angle (paper Fig. 4)"
    named_sets = (wm.MODEL_SET,)
    params = (
        P.L0.variant(doc="liquid particle spacing"),
        P.H_FACTOR,
        Param("area", 2.5e-6, "m^2", "drop area (paper: 2.5 mm^2)", lo=0.0, lo_open=True),
        Param("start", "semicircle", "", "initial shape", kind="str", choices=("semicircle", "rectangle")),
        Param("aspect", 2.0, "", "rectangle start: width / height", lo=0.25, hi=8.0),
        Param("substrate_thickness", 1.0e-4, "m", "substrate thickness (paper: 0.1 mm)", lo=0.0, lo_open=True),
        Param("substrate_width", 0.0, "m", "substrate width; 0 = 2.5 x the width of a 30-degree cap", lo=0.0),
        P.WALL_SPACING,
        P.WALL_MODEL,
        P.RHO0,
        P.C0,
        P.CHI,
        P.G,
        P.ALPHA1,
        P.ALPHA2,
        *wm.PAIR_PARAMS,
        wm.MODEL_PARAM,
        Param("wall_density", wm.WALL_DENSITY, "", "solids contribute their mass to the liquid's summation density (Eq. 8)", kind="bool"),
        Param("wall_pressure", wm.WALL_PRESSURE, "", "fluid-solid pairs in the pressure gradient (Eq. 9), solids at p = 0", kind="bool"),
        P.MK_FACTOR,
        P.MK_RANGE,
        P.ETA_STAR,
        P.AV_ALPHA,
        P.JITTER,
        P.JITTER_GAP,
        *wm.CORE_PARAMS,
        *wm.WALL_PAIR_PARAMS,
        *wm.THERMOSTAT_PARAMS,
        P.DAMPING.variant(default=0.0),
        P.DAMP_END.variant(default=0.0),
        P.EXCLUDE_LAYERS,
        P.MEASURE_START.variant(default=6.0e-3),
        P.SAMPLE_EVERY.variant(default=50, doc="steps between angle samples in the window"),
        P.T_END.variant(default=8.0e-3),
        # measured (benchmarks/dt_equivalence.py, docs/performance.md): the angles at 1.5x and 2x the
        # controller's step equal those at the paper's 4.15e-7 s within 0.1 of their scatter, and the
        # stress test finds the sessile drop stable up to 3x; 1.5 keeps a 2x margin
        Param("dt_safety", 1.5, "", "safety factor on the adaptive time step (1.5 here: see docs/performance.md)",
              lo=0.0, hi=2.0, lo_open=True),
    )

    quantities = (
        Quantity("angle", "static contact angle (one circle fit, paper 3.2; +- std)", "deg", spread="angle_std",
                 paper=65.0, source="Fig. 4b, alpha2 = 5.69e-4 J",
                 when=(("alpha1", 5.42e-4), ("alpha2", 5.69e-4))),
        Quantity("left", "left contact angle (circle fitted to the left half of the outer surface)", "deg"),
        Quantity("right", "right contact angle (circle fitted to the right half of the outer surface)", "deg"),
        Quantity("angle_min", "smallest angle sample", "deg"),
        Quantity("angle_max", "largest angle sample", "deg"),
        Quantity("cap_angle", "angle of a circular cap of this area and base", "deg"),
        Quantity("angle_outer", "angle from the outermost surface particles", "deg"),
        Quantity("base_width", "base width (between the contact points)", "m", scale=1e3, shown_unit="mm"),
        Quantity("height", "drop height", "m", scale=1e3, shown_unit="mm"),
        Quantity("fit_rms_L0", "rms distance of the fitted points to the circle", "L0"),
        Quantity("fit_rms_outer_L0", "same, outermost particles", "L0"),
        Quantity("min_gap_L0", "closest liquid particle to the wall surface", "L0"),
        Quantity("film_particles", "particles of a wetting film beside the drop (0: none)"),
        Quantity("max_speed", "largest particle speed at t_end", "m/s"),
        Quantity("window", "measurement window", "s", scale=1e3, shown_unit="ms"),
        Quantity("n_samples", "angle samples in the window"),
        Quantity("error", "why no angle was measured"),
    )

    def assess(self, solver, measured: dict) -> tuple[bool, list[str]]:
        """Settled when the angle samples of the window have an error of the mean and a drift within 1 deg;
        warned: a wetting film (the drop is spreading, its angle is not a static one)."""
        return assess_angle(self, solver, measured)

    def check(self):
        p = self.p
        if p.area < 50 * p.L0 ** 2:
            raise ParameterError(f"parameter 'area' = {p.area:g} m^2 holds fewer than 50 particles at L0 = {p.L0:g} m")
        check_window(p)
        wm.check_wall_pair(p)
        # the start must sit on the substrate with a kernel support to spare on each side (a drop overhanging a
        # narrower substrate reported an "angle")
        base = 2.0 * self.semicircle_radius if p.start == "semicircle" else math.sqrt(p.area * p.aspect)
        need = base + 2.0 * 3.0 * self.h
        if p.substrate_width > 0 and p.substrate_width < need:
            raise ParameterError(f"parameter 'substrate_width' = {p.substrate_width:g} m is narrower than the "
                                 f"start's base ({base:g} m) plus a kernel support on each side; valid range: "
                                 f">= {need:g} m, or 0 (automatic)")

    # --- geometry --------------------------------------------------------------------------------
    @property
    def h(self) -> float:
        return self.p.h_factor * self.p.L0

    @property
    def semicircle_radius(self) -> float:
        return math.sqrt(2.0 * self.p.area / math.pi)

    def substrate_width(self) -> float:
        p = self.p
        if p.substrate_width > 0:
            return p.substrate_width
        t = math.radians(30.0)
        R = math.sqrt(p.area / (t - math.sin(t) * math.cos(t)))
        return 2.5 * 2.0 * R * math.sin(t)

    def liquid_positions(self) -> np.ndarray:
        """Initial liquid positions (m) above the substrate surface y = 0, with the initial disorder."""
        p = self.p
        L0 = p.L0
        if p.start == "semicircle":
            R = self.semicircle_radius
            x = lattice([-R - L0, 0.0], [R + L0, R + L0], L0)
            x = x[np.sum(x * x, axis=1) <= R * R]
        else:
            w = math.sqrt(p.area * p.aspect)
            nx = max(2, int(round(w / L0)))
            ny = max(2, int(round(p.area / (nx * L0 * L0))))
            x = lattice([-0.5 * nx * L0, 0.0], [0.5 * nx * L0, ny * L0], L0)
        if p.jitter > 0:
            x = jitter(x, p.jitter * L0, self.rng(), min_gap=p.jitter_gap * L0)
            x[:, 1] = np.maximum(x[:, 1], 0.5 * L0 - 0.1 * L0)   # keep the first row clear of the wall
        return x

    def substrate_layers(self) -> int:
        """Solid rows of the substrate: its thickness over the wall spacing (at least 1)."""
        p = self.p
        return max(1, int(round(p.substrate_thickness / (p.wall_spacing * p.L0))))

    def substrate(self) -> Particles:
        p = self.p
        s = p.wall_spacing * p.L0
        layers = self.substrate_layers()
        W = self.substrate_width()
        return wall_layers([-0.5 * W, -layers * s], [0.5 * W, 0.0], s, [0.0, 1.0], layers, p.rho0)

    def forces(self) -> list:
        p = self.p
        s = p.wall_spacing * p.L0
        smooth = p.wall_model == "smooth"
        alpha2 = wm.wall_alpha(p, p.alpha2)
        pair = wm.pair_force(p, self.h, p.alpha1, 0.0 if smooth else alpha2)
        K, h_mk, beta = p.mk_factor * p.c0 ** 2, p.mk_range * p.L0, p.L0 / s
        out = [PressureGradient(solids=p.wall_pressure), ArtificialViscosity(p.av_alpha), Gravity([0.0, -p.g]), pair]
        if smooth:
            out.append(PlanarWall([0.0, 0.0], [0.0, 1.0], alpha2, pair.potential, s, self.substrate_layers(),
                                  K=K, h_mk=h_mk, beta=beta, solid_density=p.rho0))
        else:
            out.append(WallRepulsion(K, h_mk, beta=beta))
        if p.eta_star > 0:
            out.append(InterfacialViscosity(p.eta_star, p.L0))
        if p.damping > 0 and p.damp_end > 0:
            out.append(RelaxationDamping(p.damping, p.damp_end))
        out += wm.core_forces(p) + wm.thermostat_forces(p)
        return out

    def build(self) -> Solver:
        p = self.p
        kernel = make_kernel(p.kernel, self.h, 2)
        eos = TaitEOS(p.rho0, p.c0, p.chi)
        x = self.liquid_positions()
        fluid = Particles.create(x, mass=p.rho0 * p.L0 ** 2, rho0=p.rho0, normal=np.zeros_like(x))
        particles = Particles.concatenate([fluid, self.substrate()])
        checks = DivergenceCheck(rho_ratio=(0.05, 5.0), max_mach=1.0, penetration=True)
        density = "summation_solids" if p.wall_density else "summation"
        return Solver(particles, kernel, self.with_added_forces(self.forces()), eos, density=density,
                      timestep=self.timestep(),
                      checks=checks, name=self.name)

    def observers(self, solver):
        p = self.p
        self.recorder = AngleRecorder(p.L0, 0.0, p.exclude_layers, p.measure_start, p.sample_every)
        return [self.recorder]

    def measure(self, solver) -> dict:
        """Window means of the angle samples (deg) and the drop's shape (m).

        ``angle`` is the paper's one-circle angle; ``left`` and ``right`` are the means of the per-side fits
        (:class:`AngleRecorder`: a circle fitted to each half of the outermost surface particles), which
        differ when the drop is asymmetric.
        """
        p = self.p
        S = self.recorder.samples
        if not S:
            try:
                S = [self.recorder.measure(solver)]
            except ParameterError as exc:
                return {"angle": float("nan"), "error": str(exc)}
        a = np.array([s["angle"] for s in S])
        base = float(np.mean([s["base"] for s in S]))
        out = {"angle": float(a.mean()), "angle_std": float(a.std(ddof=1)) if a.size > 1 else 0.0,
               "angle_min": float(a.min()), "angle_max": float(a.max()), "n_samples": int(a.size),
               "window": [p.measure_start, float(solver.t)],
               "left": _nanmean([s["left"] for s in S]), "right": _nanmean([s["right"] for s in S]),
               "base_width": base, "height": float(np.mean([s["height"] for s in S])),
               "cap_angle": _cap_angle(p.area, base), "fit_rms_L0": float(np.mean([s["rms"] for s in S])) / p.L0,
               "min_gap_L0": float(min(s["min_gap"] for s in S)) / p.L0,
               "film_particles": int(S[-1]["film"]),
               "angle_outer": float(np.mean([s["angle_outer"] for s in S])),
               "fit_rms_outer_L0": float(np.mean([s["rms_outer"] for s in S])) / p.L0}
        P = solver.particles
        out["max_speed"] = float(np.sqrt(np.max(np.sum(P.v[:solver.n_fluid] ** 2, axis=1))))
        return out

