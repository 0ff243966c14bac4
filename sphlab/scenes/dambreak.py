"""Collapse of a water column (dam break) against Martin & Moyce (1952).

A column of width a and height 2a (Martin & Moyce's n² = 2: height n²·a)
stands at the left wall of a tank and collapses under gravity at t = 0. The
surge front z(t) along the floor is compared, non-dimensionally
(T = t·sqrt(2g/a), Z = z/a), with the measurements of Martin & Moyce (1952)
shipped in ``sphlab/data/martin_moyce_1952.csv`` (and, for information,
Koshizuka & Oka 1996, ``koshizuka_oka_1996.csv``).
"""
from __future__ import annotations

import math
from importlib import resources

import numpy as np

from ..boundaries import DummyWall
from ..eos import TaitEOS
from ..errors import ParameterError
from ..forces import ArtificialViscosity, Gravity, PressureGradient
from ..kernels import make_kernel
from ..observers import TimeSeries
from ..particles import Particles, box
from ..solver import Solver
from . import params as P
from .base import Param, Quantity, Scene, register
from .hydrostatic import tank_walls

#: surge-front data files shipped with sphlab
DATA_FILES = {"martin_moyce_1952": "martin_moyce_1952.csv", "koshizuka_oka_1996": "koshizuka_oka_1996.csv"}


def load_surge_data(name: str = "martin_moyce_1952") -> tuple[np.ndarray, np.ndarray]:
    """Published surge-front data ``(T, Z)``, T = t sqrt(2g/a), Z = z/a (dimensionless).

    Parameters
    ----------
    name : str
        ``"martin_moyce_1952"`` (column height 2a, n² = 2) or ``"koshizuka_oka_1996"``.
    """
    from ..validation import check_choice
    check_choice("data set", name, DATA_FILES)
    text = resources.files("sphlab").joinpath("data", DATA_FILES[name]).read_text()
    rows = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    if rows[0].strip().upper().startswith("T"):
        rows = rows[1:]
    arr = np.array([[float(v) for v in ln.split(",")[:2]] for ln in rows])
    return arr[:, 0], arr[:, 1]


@register
class DamBreak(Scene):
    """Water column (width a, height 2a) collapsing in a tank of length ``tank_length``·a.

    Numerics: Tait EOS (χ = 7), c0 = 10·sqrt(2 g H) with H = 2a; continuity density (fluid–wall pairs
    included); the symmetric pressure gradient with :class:`~sphlab.boundaries.DummyWall` walls (Adami et al.
    2012); Monaghan artificial viscosity on fluid–fluid and fluid–wall pairs (the wall shows its velocity, 0);
    gravity. ``n_a`` particles span a (n_a × 2 n_a fluid particles); the default 30 (1 800 fluid + 1 112 wall
    particles, ≈ 4 300 steps to T = 3) takes ≈ 15 s of one core with numba, ≈ 1–1.5 min with NumPy; the cost
    grows like n_a³.

    Accuracy (front Z against Martin & Moyce at T = 0.83, 1.22, 2.0, largest relative error, α = 0.1, every
    run ahead of the experiment): 7.2 % (n_a = 15), 9.1 % (20), 11.6 % (30) with the AV on the walls; 12.8 %
    (20), 15.1 % (30) with ``wall_av = false``. The front converges to a surge ≈ 12–15 % faster than measured
    at T ≈ 1.2, the known offset of inviscid simulations against these experiments (finite release, floor
    friction, 3D effects); the 10 % agreement at coarse resolution rests on the AV's wall friction.

    The front ``z`` is the largest x of the fluid within 2 L0 of the floor plus L0/2 (Z = 1 at t = 0),
    recorded by a :class:`~sphlab.observers.TimeSeries`; ``measure`` returns (T, Z) and the largest
    |Z_sph − Z_exp|/Z_exp at the points with T ≤ ``T_compare``. The shipped CSV's header reads
    n² = (height/width)²; the usual reading (column height n²·a, the 2:1 column of Koshizuka & Oka 1996 and
    PySPH's example) gives height 2a for n² = 2, the geometry built here.
    """

    name = "dambreak"
    description = "water-column collapse (height 2a); surge front vs Martin & Moyce (1952)"
    params = (
        Param("a", 0.05715, "m", "column width a (Martin & Moyce: 2.25 in); height is 2a", lo=0.0, lo_open=True),
        Param("n_a", 30, "", "particles across the column width (resolution)", kind="int", lo=4, hi=400),
        Param("tank_length", 4.0, "", "tank length / a (the front reaches the far wall at Z = tank_length)",
              lo=1.5, hi=100.0),
        P.RHO0,
        P.G.variant(default=9.81, lo_open=True),
        P.C0.variant(default=0.0, doc="sound speed; 0 = 10 sqrt(2 g H), H = 2a", lo_open=False),
        P.H_FACTOR.variant(default=1.3, doc="smoothing length h / L0", lo=0.5, hi=4.0),
        P.AV_ALPHA.variant(default=0.1, doc="artificial viscosity alpha"),
        Param("wall_av", True, "", "apply the artificial viscosity against the walls too (false: free slip)",
              kind="bool"),
        Param("T_compare", 2.5, "", "compare with Martin & Moyce for T = t sqrt(2g/a) <= T_compare",
              lo=0.0, lo_open=True),
        P.T_END.variant(default=0.0, doc="simulated time; 0 = until T = 3", lo_open=False),
    )

    quantities = (
        Quantity("front_max_rel_error", "largest rel. error of the front Z(T) vs Martin & Moyce 1952, T <= T_compare"),
        Quantity("front_max_rel_error_koshizuka", "same against Koshizuka & Oka 1996", ""),
        Quantity("n_a", "particles across the column width"),
        Quantity("L0", "particle spacing", "m"),
        Quantity("n_fluid", "fluid particles"),
        Quantity("c0", "sound speed", "m/s"),
    )

    def check(self):
        p = self.p
        if p.t_end == 0.0:
            self.p["t_end"] = 3.0 / self.time_scale
        if p.T_compare / self.time_scale > p.t_end * (1 + 1e-9):
            raise ParameterError(f"parameter 't_end' = {p.t_end:g} s ends before T_compare = {p.T_compare:g} "
                                 f"(t = {p.T_compare / self.time_scale:g} s); valid range: "
                                 f"[{p.T_compare / self.time_scale:g}, inf) s")

    @property
    def time_scale(self) -> float:
        """sqrt(2g/a) (1/s): T = t · time_scale."""
        return math.sqrt(2.0 * self.p.g / self.p.a)

    @property
    def L0(self) -> float:
        """Particle spacing (m)."""
        return self.p.a / self.p.n_a

    @property
    def c0(self) -> float:
        """Sound speed (m/s)."""
        p = self.p
        return p.c0 if p.c0 > 0 else 10.0 * math.sqrt(2.0 * p.g * 2.0 * p.a)

    def forces(self) -> list:
        """Pressure gradient (walls included), artificial viscosity (on the walls with ``wall_av``) and gravity.

        The dummy walls extrapolate their pressure with gravity alone: a force added with :meth:`add_force`
        acts on the fluid, not in that extrapolation.
        """
        p = self.p
        return [PressureGradient(solids=True), ArtificialViscosity(p.av_alpha, solids=p.wall_av), Gravity([0.0, -p.g])]

    def build(self) -> Solver:
        p = self.p
        L0 = self.L0
        kernel = make_kernel(p.kernel, p.h_factor * L0, 2)
        layers = int(math.ceil(kernel.support / L0 - 1e-9))
        eos = TaitEOS(p.rho0, self.c0)
        H = 2.0 * p.a
        fluid = box([0.0, 0.0], [p.a, H], L0, p.rho0)
        # hydrostatic start: no spurious pressure wave at t = 0
        fluid.rho[:] = eos.density(p.rho0 * p.g * (H - fluid.x[:, 1]))
        fluid.m[:] = fluid.rho * L0 ** 2
        width = round(p.tank_length * p.n_a) * L0
        walls = tank_walls(width, 1.25 * H, L0, layers, p.rho0)
        particles = Particles.concatenate([fluid, *walls])
        g = np.array([0.0, -p.g])
        # clamp: the falling free surface along the left wall would otherwise be pulled into it
        wall = DummyWall(gravity=g, no_slip=False, clamp_negative=True)
        return Solver(particles, kernel, self.with_added_forces(self.forces()), eos, boundaries=[wall],
                      integrator=p.integrator, density="continuity_solids", timestep=self.timestep(),
                      name=self.name)

    def front(self, solver) -> float:
        """Surge-front position z (m): max x of fluid within 2 L0 of the floor, plus L0/2."""
        P = solver.particles
        x = P.x[:solver.n_fluid]
        floor = x[:, 1] < 2.0 * self.L0
        if not floor.any():
            return float("nan")
        return float(np.max(x[floor, 0]) + 0.5 * self.L0)

    def observers(self, solver) -> list:
        self.series = TimeSeries({"front": self.front}, interval=self.p.t_end / 400.0)
        return [self.series]

    def compare(self, T: np.ndarray, Z: np.ndarray, data: str = "martin_moyce_1952") -> dict:
        """Relative errors of the simulated Z(T) at the data points with T ≤ T_compare."""
        Te, Ze = load_surge_data(data)
        sel = (Te <= self.p.T_compare) & (Te >= T[0]) & (Te <= T[-1])
        Zs = np.interp(Te[sel], T, Z)
        rel = (Zs - Ze[sel]) / Ze[sel]
        return {"T": Te[sel].tolist(), "Z_exp": Ze[sel].tolist(), "Z_sph": Zs.tolist(), "rel_error": rel.tolist(),
                "max_rel_error": float(np.max(np.abs(rel))) if rel.size else float("nan")}

    def measure(self, solver) -> dict:
        d = self.series.arrays()
        T = d["t"] * self.time_scale
        Z = d["front"] / self.p.a
        mm = self.compare(T, Z, "martin_moyce_1952")
        ko = self.compare(T, Z, "koshizuka_oka_1996")
        return {"front_max_rel_error": mm["max_rel_error"],
                "front_max_rel_error_koshizuka": ko["max_rel_error"],
                "mm_T": mm["T"], "mm_Z_exp": mm["Z_exp"], "mm_Z_sph": mm["Z_sph"],
                "T": np.round(T, 5).tolist(), "Z": np.round(Z, 5).tolist(),
                "n_a": self.p.n_a, "L0": self.L0, "n_fluid": solver.n_fluid,
                "c0": self.c0}
