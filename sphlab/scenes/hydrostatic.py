"""Water column at rest in a tank: pressure must follow p = ρ g (H − y)."""
from __future__ import annotations

import numpy as np

from ..boundaries import DummyWall
from ..eos import TaitEOS
from ..forces import ArtificialViscosity, Gravity, PressureGradient
from ..kernels import make_kernel
from ..particles import Particles, box, wall_layers
from ..solver import Solver
from . import params as P
from .base import Param, Quantity, Scene, register


def tank_walls(width: float, height: float, L0: float, layers: int, rho0: float) -> list[Particles]:
    """Bottom, left and right dummy-wall layers of an open tank ``[0, width] × [0, height]`` (m)."""
    t = layers * L0
    return [wall_layers([-t, -t], [width + t, 0.0], L0, [0, 1], layers, rho0),
            wall_layers([-t, 0.0], [0.0, height], L0, [1, 0], layers, rho0),
            wall_layers([width, 0.0], [width + t, height], L0, [-1, 0], layers, rho0)]


@register
class Hydrostatic(Scene):
    """A water column at rest in an open tank (dummy-particle walls, Adami et al. 2012).

    Measures the pressure against depth in the bulk (away from the free surface
    and the walls) and reports the largest and RMS deviation from ρ g (H − y),
    relative to ρ g H.
    """

    name = "hydrostatic"
    description = "water column at rest in a tank; checks p = rho g (H - y)"
    params = (
        P.L0.variant(default=0.01),
        Param("width", 0.2, "m", "tank (and column) width", lo=0.0, lo_open=True),
        Param("height", 0.4, "m", "column height H", lo=0.0, lo_open=True),
        P.RHO0,
        P.G.variant(default=9.81, doc="gravity (downwards); > 0: the scene checks p = rho g (H - y)", lo_open=True),
        P.C0.variant(default=0.0, doc="sound speed; 0 = 10 sqrt(2 g H)", lo_open=False),
        P.H_FACTOR.variant(default=1.3, doc="smoothing length h / L0", lo=0.5, hi=4.0),
        P.AV_ALPHA.variant(default=0.1, doc="artificial viscosity alpha"),
        Param("layers", 3, "", "wall layers", kind="int", lo=1, hi=10),
        P.T_END.variant(default=0.5),
    )

    quantities = (
        Quantity("pressure_error_max", "largest |p - rho g (H - y)| / (rho g H) in the bulk", ""),
        Quantity("pressure_error_rms", "rms of (p - rho g (H - y)) / (rho g H) in the bulk", ""),
        Quantity("surface_height", "free-surface height H at t_end", "m"),
        Quantity("bulk_particles", "bulk particles (a kernel support from walls and surface)"),
        Quantity("max_speed", "largest particle speed at t_end (0 at rest)", "m/s"),
    )

    def assess(self, solver, measured: dict) -> tuple[None, list[str]]:
        """No measurement window; warned: a column with no particle a kernel support away from its walls."""
        if measured.get("bulk_particles", 0) == 0:
            return None, ["no fluid particle lies a kernel support away from the walls and the surface: the pressure "
                          "error is not measurable at this size; lower L0 or enlarge width and height"]
        return None, []

    def check(self):
        p = self.p
        if p.width < 4 * p.L0 or p.height < 4 * p.L0:
            from ..errors import ParameterError
            raise ParameterError(f"width and height must be >= 4 L0 = {4 * p.L0:g} m")

    @property
    def c0(self) -> float:
        p = self.p
        return p.c0 if p.c0 > 0 else 10.0 * np.sqrt(2.0 * p.g * p.height)   # g > 0 (Param)

    def forces(self) -> list:
        """Pressure gradient and artificial viscosity (walls included) and gravity.

        The dummy walls extrapolate their pressure with gravity alone: a force added with :meth:`add_force`
        acts on the fluid, not in that extrapolation.
        """
        p = self.p
        return [PressureGradient(solids=True), ArtificialViscosity(p.av_alpha, solids=True), Gravity([0.0, -p.g])]

    def build(self) -> Solver:
        p = self.p
        kernel = make_kernel(p.kernel, p.h_factor * p.L0, 2)
        layers = max(p.layers, int(np.ceil(kernel.support / p.L0)))
        eos = TaitEOS(p.rho0, self.c0)
        fluid = box([0.0, 0.0], [p.width, p.height], p.L0, p.rho0)
        # start in hydrostatic balance: the test is that it *stays* there
        depth = p.height - fluid.x[:, 1]
        fluid.rho[:] = eos.density(p.rho0 * p.g * depth)
        fluid.m[:] = fluid.rho * p.L0 ** 2
        walls = tank_walls(p.width, p.height + 0.25 * p.height, p.L0, layers, p.rho0)
        particles = Particles.concatenate([fluid, *walls])
        g = np.array([0.0, -p.g])
        return Solver(particles, kernel, self.with_added_forces(self.forces()), eos, boundaries=[DummyWall(gravity=g)],
                      integrator=p.integrator, density="continuity_solids", timestep=self.timestep(),
                      name=self.name)

    def measure(self, solver) -> dict:
        p = self.p
        P = solver.particles
        f = P.is_fluid
        y = P.x[f, 1]
        x = P.x[f, 0]
        H = float(np.max(y)) + 0.5 * p.L0          # free surface of the settled column
        supp = solver.kernel.support
        bulk = (y > supp) & (y < H - supp) & (x > supp) & (x < p.width - supp)
        ref = p.rho0 * p.g * (H - y[bulk])
        err = (P.p[f][bulk] - ref) / (p.rho0 * p.g * H)
        return {"surface_height": H, "bulk_particles": int(bulk.sum()),
                "pressure_error_max": float(np.max(np.abs(err))) if err.size else float("nan"),
                "pressure_error_rms": float(np.sqrt(np.mean(err ** 2))) if err.size else float("nan"),
                "max_speed": float(np.sqrt(np.max(np.sum(P.v[f] ** 2, axis=1))))}
