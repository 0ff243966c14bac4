"""A small 3D sessile drop: the same wetting model in three dimensions, measured by a sphere fit.

The 2D model of ``docs/model.md`` in 3D with the changes the dimension forces (``docs/model.md`` §6b):

* masses ``m = ρ0 L0³`` and ``α_3D = α_2D · L0`` (J): the per-pair α/m, and so the pair strength
  ``Λ = α D/(m c²)`` that decides whether the particles form a liquid, is the 2D model's;
* ``C/D`` zeroes the pair virial on the starting simple-cubic lattice (4.86 instead of 2.85,
  :func:`zero_virial_ratio`); D, h1 = 0.3 h, h2 = 0.5 h with h = 3 L0 as in 2D;
* the kernel is the Wendland C2 with h = 3 L0 (support 6 L0, ≈ 900 neighbours; the Gaussian cut at 3h would
  need ≈ 3 000), so h1, h2 ≤ 0.5 h still holds;
* a solid lattice at 0.76 L0 is 2.3 × denser than the liquid (1.7 × in 2D), so the same α2/α1 wets much more:
  the default is α2/α1 = 0.45; θs(α2/α1) is measured by ``benchmarks/sessile3d_scan.py``, not shipped.

A hemisphere (its contact line must move) or a flat box of its volume settles on a square substrate under
gravity; the angle is a sphere fitted to the free-surface particles above the first ``exclude_layers`` liquid
layers (1: the paper's 3 would leave only the top 2 L0 of this 5 L0-tall drop), intersected with ``z = 0``
(:func:`~sphlab.measure.sessile_contact_angle_3d`), averaged over ``[measure_start, t_end]``.
"""
from __future__ import annotations

import math

import numpy as np

from ..eos import TaitEOS
from ..errors import ParameterError
from ..forces import ArtificialViscosity, Gravity, PressureGradient
from ..forces.damping import RelaxationDamping
from ..forces.pairwise import PairPotential, PairwiseForce
from ..forces.wall_repulsion import WallRepulsion
from ..kernels import KERNELS, make_kernel
from ..particles import Particles, jitter, lattice, wall_layers
from ..solver import DivergenceCheck, Solver
from . import wetting_model as wm
from . import params as P
from .base import Param, Quantity, Scene, register
from .sessile import AngleRecorder, assess_angle, check_window

#: the 2D model's α1 (J per metre of depth) at L0 = 25 µm times L0: the same α/m per pair
L0_DEFAULT = 2.5e-5
ALPHA1_3D = 5.42e-4 * L0_DEFAULT


def zero_virial_ratio(k1: float, k2: float, h_over_L0: float, dim: int, reach: int = 6) -> float:
    """C/D for which the pair virial Σ_j r_ij u'(r_ij) vanishes on the square/cubic lattice of spacing L0.

    ``h1 = k1 h``, ``h2 = k2 h`` with ``h = h_over_L0 · L0`` (un-normalised
    cubic spline, Eq. 15). 2D: 2.85 at (0.3, 0.5, 3) — sphlab's C/D = 2.8;
    3D: 4.86.
    """
    g = np.arange(-reach, reach + 1, dtype=float)
    mesh = np.stack(np.meshgrid(*([g] * dim), indexing="ij"), -1).reshape(-1, dim)
    r = np.linalg.norm(mesh, axis=1)
    r = r[r > 0]
    rep = PairPotential(1.0, 0.0, k1 * h_over_L0, k2 * h_over_L0)
    att = PairPotential(0.0, 1.0, k1 * h_over_L0, k2 * h_over_L0)
    return float(-np.sum(r * att.du(r)) / np.sum(r * rep.du(r)))


C_OVER_D_3D = zero_virial_ratio(wm.K1, wm.K2, 3.0, 3)


class SphereAngleRecorder(AngleRecorder):
    """Samples the 3D sessile contact angle (sphere fit) every ``every`` steps once ``t >= t_start``."""

    def measure(self, solver) -> dict:
        from ..measure import sessile_contact_angle_3d
        x, mask = self.liquid_surface(solver)
        res = sessile_contact_angle_3d(x, self.spacing, self.wall_y, exclude_layers=self.exclude_layers,
                                       surface_mask=mask)
        near = x[x[:, 2] - self.wall_y < self.spacing]               # the first liquid layer
        centre = res.sphere.center[:2]
        contact = float(np.max(np.hypot(near[:, 0] - centre[0], near[:, 1] - centre[1]))) + 0.5 * self.spacing \
            if near.size else float("nan")
        return {"t": solver.t, "angle": res.angle, "base_radius": res.base_radius, "contact_radius": contact,
                "radius": res.sphere.radius, "rms": res.rms, "n_fit": res.n,
                "height": float(x[:, 2].max() - self.wall_y + 0.5 * self.spacing),
                "min_gap": float(x[:, 2].min() - self.wall_y)}


@register
class Sessile3D(Scene):
    """3D sessile drop on a square substrate: the static contact angle by a sphere fit."""

    name = "sessile3d"
    description = "3D sessile drop on a substrate: static contact angle by a sphere fit (coarse)"
    params = (
        Param("kernel", "wendland_c2", "", "smoothing kernel (h = h_factor L0)", kind="str", choices=tuple(KERNELS)),
        P.L0.variant(default=L0_DEFAULT, doc="liquid particle spacing"),
        P.H_FACTOR.variant(doc="smoothing length h / L0 (pair ranges h1, h2 <= 0.5 h)", hi=4.0),
        Param("radius", 8 * L0_DEFAULT, "m", "radius of the hemisphere start (the box has its volume)",
              lo=0.0, lo_open=True),
        Param("start", "hemisphere", "", "initial shape", kind="str", choices=("hemisphere", "box")),
        Param("aspect", 2.0, "", "box start: width / height", lo=0.5, hi=6.0),
        Param("substrate_width", 0.0, "m", "substrate side; 0 = 2.6 x radius + 6 L0", lo=0.0),
        P.WALL_SPACING,
        P.RHO0,
        P.C0.variant(doc="artificial sound speed (the 2D model's)"),
        P.CHI,
        P.G.variant(doc="gravity (along -z)"),
        P.ALPHA1.variant(default=ALPHA1_3D, doc="liquid-liquid pair strength (2D Table 1 value x L0)"),
        P.ALPHA2.variant(default=0.45 * ALPHA1_3D, doc="liquid-solid pair strength"),
        wm.SPLINE_PARAMS[0],
        wm.SPLINE_PARAMS[1].variant(default=C_OVER_D_3D, doc="C/D of Eq. 13 (default: zero virial on the cubic lattice)"),
        *wm.SPLINE_PARAMS[2:],
        P.MK_FACTOR,
        P.MK_RANGE,
        P.AV_ALPHA,
        P.JITTER,
        P.JITTER_GAP,
        P.DAMPING,
        P.DAMP_END,
        P.EXCLUDE_LAYERS.variant(default=1.0, doc="liquid layers next to the wall left out of the fit (paper: 3; "
                                 "this 8 L0 drop is only 5 L0 tall, see docs/model.md 6b)"),
        P.MEASURE_START,
        P.SAMPLE_EVERY.variant(default=50, doc="steps between angle samples in the window"),
        P.T_END.variant(default=2.5e-3),
    )

    quantities = (
        Quantity("angle", "static contact angle (sphere fit; +- std)", "deg", spread="angle_std"),
        Quantity("angle_min", "smallest angle sample", "deg"),
        Quantity("angle_max", "largest angle sample", "deg"),
        Quantity("base_radius", "base radius of the fitted sphere", "m", scale=1e3, shown_unit="mm"),
        Quantity("contact_radius", "radius of the contact line", "m", scale=1e3, shown_unit="mm"),
        Quantity("sphere_radius", "radius of the fitted sphere", "m", scale=1e3, shown_unit="mm"),
        Quantity("height", "drop height", "m", scale=1e3, shown_unit="mm"),
        Quantity("fit_rms_L0", "rms distance of the fitted points to the sphere", "L0"),
        Quantity("min_gap_L0", "closest liquid particle to the wall surface", "L0"),
        Quantity("n_liquid", "liquid particles"),
        Quantity("max_speed", "largest particle speed at t_end", "m/s"),
        Quantity("window", "measurement window", "s", scale=1e3, shown_unit="ms"),
        Quantity("n_samples", "angle samples in the window"),
        Quantity("error", "why no angle was measured"),
    )

    def assess(self, solver, measured: dict) -> tuple[bool, list[str]]:
        """Settled when the angle samples of the window have an error of the mean and a drift within 1 deg."""
        return assess_angle(self, solver, measured)

    def check(self):
        p = self.p
        if p.radius < 5 * p.L0:
            raise ParameterError(f"parameter 'radius' = {p.radius:g} m must be >= 5 L0 = {5 * p.L0:g} m "
                                 "(the fit leaves out the first exclude_layers layers)")
        check_window(p)
        # the start must sit on the substrate (a drop overhanging its substrate reports a meaningless angle)
        base = 2.0 * p.radius if p.start == "hemisphere" else (self.volume / p.aspect ** 2) ** (1.0 / 3.0) * p.aspect
        if 0 < p.substrate_width < base + 2 * p.L0:
            raise ParameterError(f"parameter 'substrate_width' = {p.substrate_width:g} m is narrower than the "
                                 f"start's base ({base:g} m) plus 2 L0; valid range: >= {base + 2 * p.L0:g} m, "
                                 f"or 0 (automatic)")

    @property
    def h(self) -> float:
        return self.p.h_factor * self.p.L0

    @property
    def volume(self) -> float:
        """Liquid volume (m³): the hemisphere's."""
        return 2.0 / 3.0 * math.pi * self.p.radius ** 3

    def liquid_positions(self) -> np.ndarray:
        """Initial liquid positions (m) above the substrate surface z = 0, with the initial disorder."""
        p = self.p
        L0, R = p.L0, p.radius
        if p.start == "hemisphere":
            x = lattice([-R - L0, -R - L0, 0.0], [R + L0, R + L0, R + L0], L0)
            x = x[np.sum(x * x, axis=1) <= R * R]
        else:
            n_total = self.volume / L0 ** 3
            nz = max(2, int(round((n_total / p.aspect ** 2) ** (1.0 / 3.0))))
            nx = max(2, int(round(math.sqrt(n_total / nz))))
            x = lattice([-0.5 * nx * L0, -0.5 * nx * L0, 0.0], [0.5 * nx * L0, 0.5 * nx * L0, nz * L0], L0)
        if p.jitter > 0:
            x = jitter(x, p.jitter * L0, self.rng(), min_gap=p.jitter_gap * L0)
            x[:, 2] = np.maximum(x[:, 2], 0.5 * L0 - 0.1 * L0)   # keep the first layer clear of the wall
        return x

    def substrate(self) -> Particles:
        p = self.p
        s = p.wall_spacing * p.L0
        layers = int(math.ceil(p.pair_k2 * self.h * 2.0 / s)) + 1     # thicker than the adhesion range
        W = p.substrate_width if p.substrate_width > 0 else 2.6 * p.radius + 6 * p.L0
        return wall_layers([-0.5 * W, -0.5 * W, -layers * s], [0.5 * W, 0.5 * W, 0.0], s, [0.0, 0.0, 1.0],
                           layers, p.rho0)

    def forces(self) -> list:
        p = self.p
        s = p.wall_spacing * p.L0
        h = self.h
        out = [PressureGradient(), ArtificialViscosity(p.av_alpha), Gravity([0.0, 0.0, -p.g]),
               PairwiseForce(p.alpha1, p.alpha2, C=p.pair_C_over_D * p.pair_D, D=p.pair_D,
                             h1=p.pair_k1 * h, h2=p.pair_k2 * h, h=h),
               WallRepulsion(p.mk_factor * p.c0 ** 2, p.mk_range * p.L0, beta=p.L0 / s)]
        if p.damping > 0 and p.damp_end > 0:
            out.append(RelaxationDamping(p.damping, p.damp_end))
        return out

    def build(self) -> Solver:
        p = self.p
        kernel = make_kernel(p.kernel, self.h, 3)
        x = self.liquid_positions()
        fluid = Particles.create(x, mass=p.rho0 * p.L0 ** 3, rho0=p.rho0, normal=np.zeros_like(x))
        particles = Particles.concatenate([fluid, self.substrate()])
        checks = DivergenceCheck(rho_ratio=(0.05, 5.0), max_mach=1.0, penetration=True)
        return Solver(particles, kernel, self.with_added_forces(self.forces()), TaitEOS(p.rho0, p.c0, p.chi),
                      density="summation",
                      timestep=self.timestep(), checks=checks, name=self.name)

    def observers(self, solver):
        p = self.p
        self.recorder = SphereAngleRecorder(p.L0, 0.0, p.exclude_layers, p.measure_start, p.sample_every)
        return [self.recorder]

    def measure(self, solver) -> dict:
        S = self.recorder.samples
        if not S:
            try:
                S = [self.recorder.measure(solver)]
            except ParameterError as exc:
                return {"angle": float("nan"), "error": str(exc)}
        a = np.array([s["angle"] for s in S])
        P = solver.particles
        nf = solver.n_fluid
        return {"angle": float(a.mean()), "angle_std": float(a.std(ddof=1)) if a.size > 1 else 0.0,
                "angle_min": float(a.min()), "angle_max": float(a.max()), "n_samples": int(a.size),
                "window": [self.p.measure_start, float(solver.t)],
                "base_radius": float(np.mean([s["base_radius"] for s in S])),
                "contact_radius": float(np.mean([s["contact_radius"] for s in S])),
                "sphere_radius": float(np.mean([s["radius"] for s in S])),
                "height": float(np.mean([s["height"] for s in S])),
                "fit_rms_L0": float(np.mean([s["rms"] for s in S])) / self.p.L0,
                "min_gap_L0": float(min(s["min_gap"] for s in S)) / self.p.L0,
                "n_liquid": int(nf),
                "max_speed": float(np.sqrt(np.max(np.sum(P.v[:nf] ** 2, axis=1))))}
