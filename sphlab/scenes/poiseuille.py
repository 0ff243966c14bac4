"""Start-up of plane Poiseuille flow between two plates (Morris, Fox & Zhu 1997).

A fluid at rest between plates at y = 0 and y = L, periodic along x, is driven
by a uniform body force F along x from t = 0. The velocity profile follows the
transient series (formulas.md "Poiseuille"; Morris et al. 1997, Eq. 21)::

    v_x(y, t) = F/(2ν) y (L − y)
                − Σ_{n≥0} 4 F L²/(ν π³ (2n+1)³) sin((2n+1) π y/L) exp(−(2n+1)² π² ν t/L²)

and tends to the parabola with v_max = F L²/(8ν) at y = L/2.
"""
from __future__ import annotations

import math

import numpy as np

from ..boundaries import DummyWall, Periodic
from ..eos import LinearEOS, TaitEOS
from ..errors import ParameterError
from ..forces import ArtificialViscosity, Gravity, LaminarViscosity, PressureGradient
from ..kernels import make_kernel
from ..particles import Particles, box, wall_layers
from ..solver import Solver
from . import params as P
from .base import Param, Quantity, Scene, register


def poiseuille_velocity(y, t: float, L: float, nu: float, F: float, n_terms: int = 200) -> np.ndarray:
    """Analytic start-up velocity v_x(y, t) (m/s) of plane Poiseuille flow.

    Parameters
    ----------
    y : array-like
        Distance from the lower plate (m), 0 ≤ y ≤ L.
    t : float
        Time since the body force was switched on (s); ``t = inf`` gives the
        steady parabola.
    L : float
        Plate separation (m).
    nu : float
        Kinematic viscosity (m²/s).
    F : float
        Body acceleration along x (m/s²).
    n_terms : int
        Terms of the series (the n-th decays like (2n+1)^-3 exp(-(2n+1)² π² ν t/L²)).
    """
    y = np.asarray(y, dtype=float)
    v = F / (2.0 * nu) * y * (L - y)
    if math.isinf(t):
        return v
    for n in range(n_terms):
        k = 2 * n + 1
        decay = math.exp(-k * k * math.pi ** 2 * nu * t / L ** 2)
        if decay == 0.0:
            break
        v = v - 4.0 * F * L ** 2 / (nu * math.pi ** 3 * k ** 3) * np.sin(k * math.pi * y / L) * decay
    return v


@register
class Poiseuille(Scene):
    """Body-force driven flow in a periodic channel between two no-slip plates.

    Defaults (Morris, Fox & Zhu 1997): L = 1 mm, ν = 1e-6 m²/s, ρ0 = 1000 kg/m³, F = 2e-4 m/s², hence
    v_max = F L²/(8ν) = 2.5e-5 m/s and Re = 0.025. ``n_across`` (≥ 20) fluid rows fill the gap, ``n_along``
    particles the periodic length; each plate is a :class:`~sphlab.boundaries.DummyWall` block (Adami et al.
    2012) covering the kernel support, whose no-slip ghost velocity ``u_w = 2 v_w − ṽ_f`` the viscosity sees.

    Numerics: Morris' laminar viscosity, the symmetric pressure gradient, a linear EOS with c0 = 10 v_max
    (Mach 0.1) and by default summation density including the walls' mass (the rows slide but keep their y,
    so it stays at ρ0 up to the Gaussian's truncation, e^-9). At the defaults (t = 1 s) the L2 error is 0.83 %
    of v_max with summation, 0.86 % with continuity (≈ 20 % slower: an extra density-rate pass). The ≈ 1 %
    excess of the centre-line velocity is the regularisation ε of ``r² + ε h²``, which lowers the effective
    viscosity by ε (Gaussian; ``visc_eps = 1e-3``: v_max 0.35 % high, L2 error 0.31 %).

    The viscous limit 0.125 h²/ν sets ≈ 8 (L/h)² steps to steady state, whatever ν or F; ``t_end = L²/ν``
    leaves a transient of (32/π³) exp(−π²) ≈ 5e-5 v_max. ``measure`` reports the L2 error of v_x(y) against
    the analytic series, relative to v_max, and the measured/expected centre-line velocity.
    """

    name = "poiseuille"
    description = "periodic channel flow driven by a body force; checks v_x(y, t) against the series solution"
    params = (
        Param("L", 1e-3, "m", "plate separation", lo=0.0, lo_open=True),
        Param("n_across", 25, "", "fluid particles across the channel (>= 20 for the acceptance test)",
              kind="int", lo=4, hi=400),
        Param("n_along", 12, "", "particles along the periodic x direction", kind="int", lo=2, hi=400),
        Param("nu", 1e-6, "m^2/s", "kinematic viscosity", lo=0.0, lo_open=True),
        P.RHO0,
        Param("F", 2e-4, "m/s^2", "body force per unit mass along x", lo=0.0),
        P.C0.variant(default=0.0, doc="sound speed; 0 = 10 v_max", lo_open=False),
        P.H_FACTOR.variant(default=1.3, doc="smoothing length h / L0", lo=0.5, hi=4.0),
        P.AV_ALPHA.variant(default=0.0, doc="artificial viscosity alpha (0 = off)"),
        Param("visc_eps", 0.01, "", "regularisation eps of the laminar viscosity (r^2 + eps h^2)",
              lo=0.0, lo_open=True, hi=1.0),
        Param("eos", "linear", "", "equation of state", kind="str", choices=("linear", "tait")),
        Param("density", "summation", "", "density model (wall particles take part in either)", kind="str",
              choices=("summation", "continuity")),
        P.T_END,
    )

    @property
    def L0(self) -> float:
        """Particle spacing (m)."""
        return self.p.L / self.p.n_across

    @property
    def v_max(self) -> float:
        """Steady centre-line velocity F L²/(8ν) (m/s)."""
        p = self.p
        return p.F * p.L ** 2 / (8.0 * p.nu)

    @property
    def c0(self) -> float:
        """Sound speed (m/s): the parameter, or 10 v_max."""
        p = self.p
        if p.c0 > 0:
            return p.c0
        if self.v_max <= 0:
            raise ParameterError("c0 = 0 means 10 v_max, but v_max = F L²/(8ν) = 0 (F = 0): set c0 > 0 m/s")
        return 10.0 * self.v_max

    quantities = (
        Quantity("l2_error_rel_vmax", "L2 error of v_x(y) against the series / v_max", ""),
        Quantity("max_error_rel_vmax", "largest error of v_x / v_max", ""),
        Quantity("v_max_measured", "centre-line velocity", "m/s"),
        Quantity("v_max_expected", "centre-line velocity of the series at t_end", "m/s"),
        Quantity("v_max_ratio", "measured / expected centre-line velocity", "", paper=1.0,
                 source="Morris et al. 1997 series", reference="exact"),
        Quantity("max_uy_rel_vmax", "largest |v_y| / v_max (0 in the exact flow)", ""),
        Quantity("density_error_max", "largest |rho / rho0 - 1|", ""),
        Quantity("n_across", "fluid particles across the channel"),
        Quantity("L0", "particle spacing", "m"),
    )

    def check(self):
        p = self.p
        kernel = make_kernel(p.kernel, p.h_factor * self.L0, 2)
        if p.n_along * self.L0 < 2.0 * kernel.support:
            need = int(math.ceil(2.0 * kernel.support / self.L0))
            raise ParameterError(f"parameter 'n_along' = {p.n_along} is too short for the periodic direction: "
                                 f"needs >= {need} (two kernel supports) at kernel={p.kernel}, "
                                 f"h_factor={p.h_factor:g}")

    def forces(self) -> list:
        """Pressure gradient, Morris' laminar viscosity and the artificial one (walls included), the body force F."""
        p = self.p
        return [PressureGradient(solids=True), LaminarViscosity(p.nu * p.rho0, solids=True, eps=p.visc_eps),
                ArtificialViscosity(p.av_alpha, solids=True), Gravity([p.F, 0.0])]

    def build(self) -> Solver:
        p = self.p
        L0 = self.L0
        kernel = make_kernel(p.kernel, p.h_factor * L0, 2)
        layers = int(math.ceil(kernel.support / L0 - 1e-9))
        Lx = p.n_along * L0
        eos = LinearEOS(p.rho0, self.c0) if p.eos == "linear" else TaitEOS(p.rho0, self.c0)
        fluid = box([0.0, 0.0], [Lx, p.L], L0, p.rho0)
        walls = [wall_layers([0.0, -layers * L0], [Lx, 0.0], L0, [0, 1], layers, p.rho0),
                 wall_layers([0.0, p.L], [Lx, p.L + layers * L0], L0, [0, -1], layers, p.rho0)]
        particles = Particles.concatenate([fluid, *walls])
        # The body force is parallel to the plates: its wall-normal component, the only
        # one Adami's pressure extrapolation needs, is zero.
        boundaries = [Periodic(0, 0.0, Lx), DummyWall(gravity=None, no_slip=True)]
        return Solver(particles, kernel, self.with_added_forces(self.forces()), eos, boundaries=boundaries,
                      integrator=p.integrator,
                      density=f"{p.density}_solids", timestep=self.timestep(), name=self.name)

    def analytic(self, y, t: float) -> np.ndarray:
        """The series solution v_x(y, t) (m/s) for this scene's parameters."""
        p = self.p
        return poiseuille_velocity(y, t, p.L, p.nu, p.F)

    def measure(self, solver) -> dict:
        p = self.p
        P = solver.particles
        f = P.is_fluid
        y = P.x[f, 1]
        vx = P.v[f, 0]
        ref = self.analytic(y, solver.t)
        vmax = self.v_max
        l2 = float(np.sqrt(np.mean((vx - ref) ** 2)) / vmax) if vmax > 0 else float("nan")
        # row means (rows keep their y in this flow): the centre-line velocity
        row = np.clip(np.round(y / self.L0 - 0.5).astype(int), 0, p.n_across - 1)
        cnt = np.bincount(row, minlength=p.n_across)
        vrow = np.bincount(row, weights=vx, minlength=p.n_across) / np.maximum(cnt, 1)
        yrow = (np.arange(p.n_across) + 0.5) * self.L0
        k = int(np.argmax(vrow))
        expected = float(self.analytic(np.array([yrow[k]]), solver.t)[0])
        return {"v_max_expected": expected,
                "v_max_measured": float(vrow[k]),
                "v_max_ratio": float(vrow[k] / expected) if expected > 0 else float("nan"),
                "l2_error_rel_vmax": l2,
                "max_error_rel_vmax": float(np.max(np.abs(vx - ref)) / vmax) if vmax > 0 else float("nan"),
                "max_uy_rel_vmax": float(np.max(np.abs(P.v[f, 1])) / vmax) if vmax > 0 else float("nan"),
                "density_error_max": float(np.max(np.abs(P.rho[f] / p.rho0 - 1.0))),
                "n_across": p.n_across, "L0": self.L0}
