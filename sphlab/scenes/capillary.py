"""Capillary tube with a moving substrate: dynamic advancing/receding angles (paper §3.2, Fig. 1c).

A 2D tube (inner width 1.2 mm between two solid walls; outer width 1.36 mm)
holds a liquid column (1.8 mm × 1.2 mm) standing on a bottom substrate. The
substrate moves along y at a prescribed speed for a prescribed travel
(1.2 mm in the paper): upwards it pushes the liquid up (advancing contact
line), downwards it withdraws it (receding). Every run starts from the same
relaxed static meniscus, computed once and cached as a snapshot.

The meniscus is measured every ``sample_dt`` seconds: contact angles at both
walls (circle fit excluding the first three liquid layers next to the wall),
apex and contact-line heights, curvature. After the run the contact-line
velocity v_t (smoothed derivative), Ca = η v_t / γ and the steady window
(curvature stops changing) give the (Ca, θ) samples of paper Figs. 6–13.
"""
from __future__ import annotations

import hashlib
import json
import os
import warnings

import numpy as np

from ..boundaries import MovingWall
from ..eos import TaitEOS
from ..errors import ParameterError
from ..forces import ArtificialViscosity, Gravity, PressureGradient
from ..forces.interfacial_viscosity import eta_star_to_slip, slip_to_eta_star
from ..forces.viscosity import av_alpha_for_viscosity, av_shear_viscosity
from ..kernels import make_kernel
from ..observers import TimeSeries
from ..particles import SOLID, Particles, box, jitter, lattice
from ..solver import Solver
from . import wetting_model as wm
from .base import Param, Quantity, Scene, register, with_named_set

SUBSTRATE_TAG = 2
WALL_TAG = 1

#: resolution presets: values applied unless the user sets them
PRESETS = {
    # Table 1 exactly (c = 3 m/s, fixed dt): under it the liquid behaves as a solid (docs/model.md §3). Table 1
    # gives no start disorder; the model's ±0.3 L0 sends particles past c = 3 m/s within 6 steps, so ±0.05 L0
    "paper": {"L0": 2.5e-5, "h_factor": 3.0, "dt": 4.15e-7, "c0": 3.0, "similarity": False, "jitter": 0.05},
    # Table 1's resolution with sphlab's calibrated model (c0 = 12.5 m/s, adaptive dt)
    "model": {"L0": 2.5e-5, "h_factor": 3.0},
    "coarse": {"L0": 5.0e-5, "h_factor": 3.0},
    # the coarse tube with smooth walls (no lattice corrugation: Eq. 19 is the only tangential wall force) and the
    # alpha2 that puts their static meniscus at the middle of the paper's hysteresis window (57.7-67.3 deg from
    # seeds 1-5; paper 59.8 / 69.5): docs/dynamic_contact_angle.md, *Wall models compared*
    "coarse_smooth": {"L0": 5.0e-5, "h_factor": 3.0, "wall_model": "smooth", "alpha2": 6.4e-4},
    # the coarse tube with its wall lattice at 0.74 L0 (the substrate stays at W/32 = 0.75 L0) and an alpha2 for
    # it: a static hysteresis of 4-8 deg (three starts), and without F_vis a receding dip of at most 2.9 deg where
    # the 0.76 L0 lattice's line sticks and slips (means 4-6 deg, single starts to 16, at 5-20 mm/s);
    # docs/dynamic_contact_angle.md, *The Fig. 6 experiment*
    "coarse_w74": {"L0": 5.0e-5, "h_factor": 3.0, "wall_spacing": 0.74, "alpha2": 5.3e-4},
    "tiny": {"L0": 7.5e-5, "h_factor": 3.0, "liquid_height": 1.2e-3, "travel": 2.0e-4},
}


@register
class Capillary(Scene):
    """2D capillary tube with a shifting substrate (paper Fig. 1c, Table 1)."""

    name = "capillary"
    description = "capillary tube, moving substrate: dynamic advancing/receding contact angles"
    sweep_aliases = {"speeds": "speed", "eta_stars": "eta_star", "directions": "direction"}
    params = (
        Param("preset", "coarse", "", "paper: Table 1 exactly; model: L0 = 25 um with the calibrated model; "
              "coarse: 50 um; coarse_smooth: 50 um, smooth walls, alpha2 = 6.4e-4 J; coarse_w74: 50 um, wall lattice "
              "at 0.74 L0, alpha2 = 5.3e-4 J; tiny: 75 um (tests); "
              "explicit --set values win", kind="str",
              choices=tuple(PRESETS)),
        Param("L0", 5.0e-5, "m", "particle spacing", lo=1e-6, hi=5e-4),
        Param("h_factor", 3.0, "", "smoothing length h / L0 (Table 1: 3)", lo=1.0, hi=4.0),
        Param("inner_width", 1.2e-3, "m", "tube inner width", lo=1e-4, hi=1e-2),
        Param("wall_thickness", 8.0e-5, "m", "wall thickness (outer width 1.36 mm)", lo=1e-6, hi=1e-3),
        Param("liquid_height", 1.8e-3, "m", "initial liquid column height", lo=1e-4, hi=1e-2),
        Param("substrate_thickness", 1.0e-4, "m", "moving substrate thickness", lo=1e-6, hi=1e-3),
        Param("speed", 0.01, "m/s", "substrate speed (paper: 2e-6 ... 0.02)", lo=0.0, hi=1.0),
        Param("direction", "advance", "", "advance: substrate moves up; recede: down", kind="str",
              choices=("advance", "recede")),
        Param("travel", 1.2e-3, "m", "substrate travel", lo=0.0, hi=5e-3),
        Param("ramp", 0.0, "s", "time over which the substrate accelerates linearly from rest to `speed` "
              "(0: it starts at full speed); the travel stays `travel`", lo=0.0, hi=1.0),
        Param("rho0", 1000.0, "kg/m^3", "density", lo=1.0, hi=1e5),
        Param("g", 9.8, "m/s^2", "gravity", lo=0.0, hi=100.0),
        Param("c0", wm.C0, "m/s", "artificial sound speed at L0_ref (Table 1: 3; sphlab's calibrated model: "
              "docs/model.md)", lo=0.01, hi=1000.0),
        Param("alpha_av", 1.0, "", "artificial viscosity alpha (paper: 1, beta = 0); see av_from_eta", lo=0.0,
              hi=10.0),
        Param("av_from_eta", False, "", "set alpha_av so that the AV's shear viscosity rho0 alpha h c/16 equals eta "
              "(the bulk viscosity of the model then follows eta, e.g. for Fig. 13)", kind="bool"),
        Param("eta", 0.04, "Pa s", "bulk viscosity used for Ca (Table 1: 0.04)", lo=0.0, lo_open=True, hi=100.0),
        Param("eta_star", 0.003, "Pa s", "interfacial viscosity eta* (Eq. 19); 0 removes F_vis", lo=0.0, hi=10.0),
        Param("slip_length", -1.0, "m", "if >= 0: eta* = eta L0/(L0 + 2 Ls) (Eq. 18) overrides eta_star",
              lo=-1.0, hi=1.0),
        Param("alpha1", 5.42e-4, "J", "liquid-liquid strength at L0_ref (Table 1)", lo=0.0, hi=1.0),
        Param("alpha2", 5.69e-4, "J", "liquid-solid strength at L0_ref (Table 1)", lo=0.0, hi=1.0),
        Param("L0_ref", 2.5e-5, "m", "spacing at which alpha1, alpha2, c0 hold (the model was calibrated at "
              "Table 1's 25 um); see `similarity`", lo=1e-7, hi=1e-2),
        Param("similarity", True, "", "scale alpha ~ L0/L0_ref and c0 ~ sqrt(L0_ref/L0), which keeps "
              "gamma/(rho c^2 L0) and the pair strength alpha D/(m c^2) of the calibrated model, and apply "
              "eta_star as the slip length it has at L0_ref (Eq. 18)", kind="bool"),
        Param("wall_spacing", wm.WALL_SPACING, "L0", "solid particle spacing in units of L0", lo=0.2, hi=1.0),
        Param("wall_model", "particles", "", "how walls and substrate act on the liquid through alpha2 and the "
              "wall repulsion: 'particles' (pair sums over the solid lattices) or 'smooth' (their lateral "
              "average, PlanarWall: no corrugation, so no tangential force but Eq. 19's)", kind="str",
              choices=("particles", "smooth")),
        *wm.PAIR_PARAMS,
        Param("gamma", 0.28, "N/m", "surface tension used for Ca (Table 1: 0.28)", lo=0.0, lo_open=True, hi=10.0),
        Param("layers", 0, "", "solid layers of walls and substrate (0 = from the thicknesses)", kind="int",
              lo=0, hi=40),
        Param("jitter", wm.JITTER, "", "initial disorder amplitude / L0", lo=0.0, hi=0.45),
        Param("relax_time", 0.02, "s", "relaxation of the static meniscus before the substrate moves", lo=0.0, hi=10.0),
        Param("relax_damping", 3.0e4, "1/s", "velocity damping during the first part of the relaxation",
              lo=0.0, hi=1e6),
        Param("start", "quasi_static", "", "relaxed: every run starts from the one relaxed meniscus; quasi_static: "
              "from the static meniscus a slow step of the substrate in the run's direction leaves (one per "
              "direction, cached; its angle is the static advancing/receding angle)", kind="str",
              choices=("relaxed", "quasi_static")),
        Param("qs_travel", 4.0, "L0", "substrate travel of the quasi-static step (units of L0)", lo=0.5, hi=8.0),
        Param("qs_speed", 1.0e-2, "m/s", "substrate speed of the quasi-static step", lo=1e-5, hi=0.1),
        Param("qs_rest", 0.015, "s", "rest after the quasi-static step (damped over its first half)", lo=0.0, hi=1.0),
        Param("sample_dt", 2.5e-4, "s", "meniscus sampling interval", lo=1e-7, hi=1.0),
        Param("exclude_layers", 3.0, "L0", "liquid layers next to each wall left out of the meniscus fit (paper: 3)",
              lo=0.0, hi=20.0),
        Param("smooth", 0.0, "s", "velocity smoothing window; 0 = 20 samples", lo=0.0, hi=10.0),
        Param("shear_band", 6.0, "L0", "F_vis diagnostic: the contact-line part is the force on liquid particles "
              "within this height below the wall's highest wetting particle", lo=0.0, lo_open=True, hi=200.0),
        Param("steady_window", 0.0, "s", "sliding window of the steady-window detector; 0 = a quarter of the run",
              lo=0.0, hi=1e3),
        Param("steady_tol", 1.0, "deg", "steady window: the meniscus curvature drifts by less than this contact "
              "angle change over every later window", lo=0.0, lo_open=True, hi=45.0),
        Param("t_end", 0.0, "s", "simulated time after relaxation; 0 = travel / speed", lo=0.0, hi=1e3),
        Param("cache", "auto", "", "relaxed-state cache directory ('auto': ~/.cache/sphlab; 'none': off)",
              kind="str"),
        *wm.THERMOSTAT_PARAMS,
    )

    quantities = (
        Quantity("theta", "dynamic contact angle (steady-window mean +- std)", "deg", spread="theta_std"),
        Quantity("theta_start", "static angle of the start (quasi-static advancing)", "deg", paper=69.53,
                 source="3.2, quasi-static advancing", when=(("start", "quasi_static"), ("direction", "advance"),
                                                             ("alpha2", 5.69e-4))),
        Quantity("theta_start", "static angle of the start (quasi-static receding)", "deg", paper=59.82,
                 source="3.2, quasi-static receding", when=(("start", "quasi_static"), ("direction", "recede"),
                                                            ("alpha2", 5.69e-4))),
        Quantity("v_t", "contact-line speed v_t (+- std)", "m/s", spread="v_t_std"),
        Quantity("Ca", "capillary number eta v_t / gamma", ""),
        Quantity("direction", "substrate motion"),
        Quantity("speed", "substrate speed", "m/s"),
        Quantity("start", "start state"),
        Quantity("eta_star", "interfacial viscosity eta* as given", "Pa s"),
        Quantity("eta_star_applied", "eta* applied at this L0", "Pa s"),
        Quantity("eta_model", "bulk shear viscosity of the model's liquid", "Pa s"),
        Quantity("steady", "a steady window was found"),
        Quantity("steady_curvature_tol", "curvature tolerance of the steady window", "1/m"),
        Quantity("window_start", "steady window start", "s"),
        Quantity("window_end", "steady window end", "s"),
        Quantity("n_steady", "samples in the steady window"),
        Quantity("samples", "meniscus samples"),
        Quantity("theta_left_final", "left-wall angle, last sample", "deg"),
        Quantity("theta_right_final", "right-wall angle, last sample", "deg"),
        Quantity("fvis_wall", "F_vis on the wetted wall (per wall, along the motion)", "N/m"),
        Quantity("fvis_contact", "F_vis on the contact-line region", "N/m"),
        Quantity("fvis_drag", "F_vis drag magnitude", "N/m"),
        Quantity("fvis_slip", "F_vis share against the slip", ""),
        Quantity("wall_slip", "slip speed of the wall layer / substrate speed", ""),
        Quantity("young_imbalance", "gamma (cos theta_s - cos theta_d), along the motion", "N/m"),
    )

    def __init__(self, **overrides) -> None:
        super().__init__(**with_named_set(type(self), overrides, "preset", PRESETS, "coarse"))

    def assess(self, solver, measured: dict) -> tuple[bool, list[str]]:
        """Settled when the meniscus reached a steady window (its curvature stops changing, :meth:`measure`)."""
        if measured.get("theta") is None:
            return False, ["fewer than 5 meniscus samples with both contact angles: no dynamic angle; run longer "
                           "(t_end, travel) or sample more often (sample_dt)"]
        if not measured.get("steady"):
            return False, ["the meniscus curvature kept changing: no steady window, theta is the mean of the last "
                           "half of the run; run longer (travel) or loosen steady_tol"]
        return True, []

    def check(self):
        p = self.p
        if p.ramp > 0 and p.speed > 0 and p.ramp > 2 * p.travel / p.speed:
            raise ParameterError(f"ramp must be <= 2 travel / speed = {2 * p.travel / p.speed:g} s "
                                 "(a longer ramp never reaches the speed within the travel)")
        if p.inner_width < 8 * p.L0:
            raise ParameterError(f"inner_width must be >= 8 L0 = {8 * p.L0:g} m")
        if p.liquid_height < 8 * p.L0:
            raise ParameterError(f"liquid_height must be >= 8 L0 = {8 * p.L0:g} m")
        if p.speed > 0 and p.travel <= 0 and p.t_end <= 0:
            raise ParameterError("travel must be > 0 m when speed > 0 and t_end is not given (the run lasts "
                                 "travel / speed)")
        if p.cache not in ("auto", "none"):
            if not p.cache.strip():
                raise ParameterError("cache must be 'auto', 'none' or a directory, got ''")
            if os.path.exists(p.cache) and not os.path.isdir(p.cache):
                raise ParameterError(f"cache must be 'auto', 'none' or a directory; {p.cache!r} is a file")

    # --- derived quantities -------------------------------------------------
    @property
    def eta_star(self) -> float:
        """η* (Pa·s) as given: ``eta_star``, or Eq. 18 at this L0 from ``slip_length``."""
        p = self.p
        if p.slip_length >= 0:
            return slip_to_eta_star(p.eta, p.L0, p.slip_length)
        return p.eta_star

    @property
    def eta_star_applied(self) -> float:
        """η* (Pa·s) the interfacial viscous force runs with at this resolution.

        Eq. 19 acts on the first liquid layer, so its friction per unit wall
        area is ≈ 2η*/L0: with the liquid sliding along the wall it grows as
        the spacing shrinks. What Eq. 18 keeps independent of L0 is the slip
        length. With ``similarity`` (and no ``slip_length`` given) ``eta_star``
        is therefore read as the value at ``L0_ref``: its slip length
        L_s = L0_ref (η/η* − 1)/2 is applied at this L0, η* = η L0/(L0 + 2 L_s)
        (≈ η*·L0/L0_ref for L_s ≫ L0). An η* ≥ η has no slip length; it is
        scaled by L0/L0_ref (the same 2η*/L0).
        """
        p = self.p
        es = self.eta_star
        if p.slip_length >= 0 or not p.similarity or es <= 0 or p.L0 == p.L0_ref:
            return es
        if es < p.eta:
            return slip_to_eta_star(p.eta, p.L0, eta_star_to_slip(p.eta, es, p.L0_ref))
        return es * self.scale

    @property
    def scale(self) -> float:
        """L0 / L0_ref when similarity scaling is on, else 1."""
        return self.p.L0 / self.p.L0_ref if self.p.similarity else 1.0

    @property
    def alphas(self) -> tuple[float, float]:
        """(α1, α2) in J at this resolution."""
        return self.p.alpha1 * self.scale, self.p.alpha2 * self.scale

    @property
    def alpha_av(self) -> float:
        """Artificial-viscosity α: ``alpha_av``, or the α whose shear viscosity is η with ``av_from_eta``.

        :func:`~sphlab.forces.viscosity.av_alpha_for_viscosity`: α = 16 η/(ρ0 h c)
        in 2D, the inverse of the switched AV's shear viscosity ρ0 α h c/16,
        measured by Kolmogorov flow within 4 % (docs/model.md §6d). Monaghan's
        α h c/8, the viscosity of an AV on every pair, would give the liquid
        half the intended η.
        """
        p = self.p
        if p.av_from_eta:
            return av_alpha_for_viscosity(p.eta, p.h_factor * p.L0, self.c0, p.rho0)
        return p.alpha_av

    @property
    def eta_model(self) -> float:
        """The bulk shear viscosity the model's liquid has (Pa·s): the artificial viscosity's ρ0 α h c/16.

        :func:`~sphlab.forces.viscosity.av_shear_viscosity`, measured by
        Kolmogorov flow (docs/model.md §6d). ``Ca`` uses the parameter ``eta``
        (the paper's definition); with ``av_from_eta`` the two are equal.
        """
        p = self.p
        return av_shear_viscosity(self.alpha_av, p.h_factor * p.L0, self.c0, p.rho0)

    @property
    def c0(self) -> float:
        """Sound speed (m/s) at this resolution."""
        return self.p.c0 / np.sqrt(self.scale)

    @property
    def duration(self) -> float:
        """Moving time (s) after relaxation."""
        p = self.p
        if p.t_end > 0:
            return p.t_end
        if p.speed <= 0:
            return 0.02
        return self.t_stop

    @property
    def t_stop(self) -> float | None:
        """Time (s) at which the substrate has moved ``travel`` and stops (None: it never moves)."""
        p = self.p
        if p.speed <= 0:
            return None
        # a linear ramp covers speed * ramp / 2 in its ramp time
        return p.travel / p.speed + 0.5 * p.ramp

    @property
    def velocity(self):
        """The substrate velocity (m/s): a vector, or with ``ramp`` > 0 a function of time."""
        p = self.p
        v = self._substrate_velocity(p.speed)
        if p.ramp <= 0:
            return v
        return lambda t, v=v, t_ramp=p.ramp: v * min(max(t, 0.0) / t_ramp, 1.0)

    def _substrate_velocity(self, speed: float) -> np.ndarray:
        """Substrate velocity (m/s) at ``speed`` in the run's direction (up: advance, down: recede)."""
        return np.array([0.0, speed if self.p.direction == "advance" else -speed])

    @property
    def tube_width(self) -> float:
        """The inner width the tube is built with (m): ``inner_width`` rounded to whole spacings L0."""
        return int(round(self.p.inner_width / self.p.L0)) * self.p.L0

    # --- construction -----------------------------------------------------------
    def _layers(self, thickness: float, spacing: float) -> int:
        p = self.p
        return p.layers if p.layers > 0 else max(1, int(round(thickness / spacing)))

    def geometry(self) -> Particles:
        """Liquid column, two side walls and the substrate (relaxation geometry)."""
        p = self.p
        L0, W, H = p.L0, self.tube_width, p.liquid_height
        sw = p.wall_spacing * L0
        nw = self._layers(p.wall_thickness, sw)
        ns = self._layers(p.substrate_thickness, sw)
        margin = 10 * L0
        # the walls cover wherever liquid or substrate can go in either direction, so that advancing and
        # receding runs start from one and the same relaxed meniscus
        y_lo = -ns * sw - p.travel - margin
        y_hi = H + p.travel + 2 * margin
        fluid = box([0.0, 0.0], [W, H], L0, p.rho0)
        rng = self.rng()
        if p.jitter > 0:
            fluid.x[:] = jitter(fluid.x, p.jitter * L0, rng)
            # keep the liquid clear of the wall faces
            fluid.x[:, 0] = np.clip(fluid.x[:, 0], 0.4 * L0, W - 0.4 * L0)
            fluid.x[:, 1] = np.maximum(fluid.x[:, 1], 0.4 * L0)
        parts = [fluid]
        for side, x0, nrm in (("left", -nw * sw, 1.0), ("right", W, -1.0)):
            xs = lattice([x0, y_lo], [x0 + nw * sw, y_hi], sw)
            parts.append(Particles.create(xs, mass=p.rho0 * sw ** 2, rho0=p.rho0, kind=SOLID,
                                          normal=np.tile([nrm, 0.0], (xs.shape[0], 1)),
                                          tag=np.full(xs.shape[0], WALL_TAG)))
        # the substrate fills the inner width exactly (its spacing along x stretched to W / n): a lattice at
        # `sw` left a strip of W mod sw uncovered at the right wall (0.44 L0 at the coarse preset), a clearance
        # into which a fast substrate squeezed a liquid particle
        n_sub = max(1, int(round(W / sw)))
        sx = W / n_sub
        xs = lattice([0.0, -ns * sw], [n_sub * sw, 0.0], sw)
        xs[:, 0] *= sx / sw
        parts.append(Particles.create(xs, mass=p.rho0 * sx * sw, rho0=p.rho0, kind=SOLID,
                                      normal=np.tile([0.0, 1.0], (xs.shape[0], 1)),
                                      tag=np.full(xs.shape[0], SUBSTRATE_TAG)))
        for q in parts[:1]:
            q.fields["normal"] = np.zeros((q.n, 2))
            q.fields["tag"] = np.zeros(q.n, dtype=np.int64)
        self.walls_x = (0.0, W)
        return Particles.concatenate(parts)

    def forces(self, kernel, relax: bool = False) -> list:
        """The paper's Eq. 20 terms (plus damping while relaxing)."""
        from ..forces.interfacial_viscosity import InterfacialViscosity
        from ..forces.pairwise import PairwiseForce
        from ..forces.wall_repulsion import WallRepulsion
        p = self.p
        model = wm.defaults(p.L0, kernel.h, self.c0)
        model["wall"]["beta"] = 1.0 / p.wall_spacing
        a1, a2 = self.alphas
        smooth = p.wall_model == "smooth"
        pair = PairwiseForce(a1, 0.0 if smooth else a2, **wm.pair_arguments(p, kernel.h), h=kernel.h)
        out = [PressureGradient(solids=wm.WALL_PRESSURE), ArtificialViscosity(self.alpha_av), Gravity([0.0, -p.g]),
               pair]
        if smooth:
            out += self._smooth_walls(a2, pair.potential, model["wall"])
        else:
            out.append(WallRepulsion(**model["wall"]))
        if not relax:
            out.append(InterfacialViscosity(self.eta_star_applied, p.L0))
            # forces added with add_force act on the moving run only: every run starts from the one cached
            # static meniscus (relaxation and quasi-static step), which they would otherwise have to re-make
            out += self.added_forces
        return out + wm.thermostat_forces(p)

    def _smooth_walls(self, alpha2: float, potential, wall: dict) -> list:
        """The side walls and the substrate as :class:`~sphlab.forces.planar_wall.PlanarWall` s (the substrate's
        face follows its particles). Each stands for its lattice at the wall spacing (the substrate's rows are
        stretched along x by W/round(W/s): 1-2 % more solid per row, not in the average)."""
        from ..forces.planar_wall import PlanarWall
        p = self.p
        sw = p.wall_spacing * p.L0
        nw, ns = self._layers(p.wall_thickness, sw), self._layers(p.substrate_thickness, sw)
        W = self.tube_width
        common = dict(K=wall["K"], h_mk=wall["h_mk"], beta=wall["beta"], solid_density=p.rho0)
        return [PlanarWall([0.0, 0.0], [1.0, 0.0], alpha2, potential, sw, nw, **common),
                PlanarWall([W, 0.0], [-1.0, 0.0], alpha2, potential, sw, nw, **common),
                PlanarWall([0.0, 0.0], [0.0, 1.0], alpha2, potential, sw, ns, anchor_tag=SUBSTRATE_TAG, **common)]

    def _kernel(self):
        return make_kernel(self.p.kernel, self.p.h_factor * self.p.L0, 2)

    def _eos(self):
        return TaitEOS(self.p.rho0, self.c0)

    def _cache_file(self, name: str) -> str | None:
        """Path of a cached state file ``name`` (None with ``cache="none"``)."""
        p = self.p
        if p.cache == "none":
            return None
        base = os.path.expanduser("~/.cache/sphlab/capillary") if p.cache == "auto" else p.cache
        return os.path.join(base, name)

    def _cached_state(self, name: str, meta: dict, make) -> Particles:
        """Particles of the cached state file ``name``, or of ``make()`` (a solver that has run), saved there."""
        from ..errors import SnapshotError
        from ..io import load_snapshot, save_snapshot
        path = self._cache_file(name)
        if path and os.path.isfile(path):
            try:
                return load_snapshot(path)[0]
            except SnapshotError as exc:
                raise SnapshotError(f"the capillary start cache file {path} is unreadable ({exc}); it is a cache: "
                                    f"delete it (rm {path}) to have the start recomputed, or run with "
                                    "--set cache=none") from None
        solver = make()
        if path:
            try:
                save_snapshot(path, solver, meta={"scene": "capillary", **meta})
            except OSError as exc:              # the state is computed: use it, uncached, rather than lose it
                warnings.warn(f"could not cache the capillary start in {path}: {exc}; continuing without the "
                              f"cache", stacklevel=2)
        return solver.particles

    def _solver(self, P: Particles, kernel, forces: list, boundaries: list, name: str) -> Solver:
        """A solver of this scene's model (integrator, density, time step) over ``P``."""
        p = self.p
        return Solver(P, kernel, forces, self._eos(), boundaries=boundaries, integrator=p.integrator,
                      density="summation_solids" if wm.WALL_DENSITY else "summation", timestep=self.timestep(),
                      name=name)

    def relaxed_state(self) -> Particles:
        """The static meniscus every run starts from (cached on disk)."""
        key = self._relax_key()
        return self._cached_state(f"relaxed_{key}.npz", {"relax_key": key}, self._relax)

    def _relax(self) -> Solver:
        from ..forces.damping import RelaxationDamping
        p = self.p
        P = self.geometry()
        kernel = self._kernel()
        forces = self.forces(kernel, relax=True)
        if p.relax_time > 0 and p.relax_damping > 0:
            forces.append(RelaxationDamping(p.relax_damping, 0.6 * p.relax_time))
        solver = self._solver(P, kernel, forces, [], "capillary-relax")
        if p.relax_time > 0:
            solver.run(t_end=p.relax_time)
        solver.particles.v[solver.particles.is_fluid] = 0.0
        return solver

    def start_state(self) -> Particles:
        """The state a run starts from: the relaxed meniscus, or (``start="quasi_static"``) the static
        meniscus after a slow step of the substrate in the run's direction (cached on disk).

        The step moves the substrate by ``qs_travel`` L0 at ``qs_speed`` without
        the interfacial viscous force (so every η* of a sweep shares it), then
        rests for ``qs_rest`` (damped over its first half). The contact line
        has then advanced or receded and pinned: the angle of this state is
        the static advancing or receding angle (the model's hysteresis).
        """
        p = self.p
        P = self.relaxed_state()
        if p.start == "relaxed":
            return P
        sub = json.dumps({"relax": self._relax_key(), "direction": p.direction, "qs_travel": p.qs_travel,
                          "qs_speed": p.qs_speed, "qs_rest": p.qs_rest}, sort_keys=True)
        key = hashlib.sha1(sub.encode()).hexdigest()[:12]
        return self._cached_state(f"static_{p.direction}_{key}.npz", {"start": "quasi_static", "key": sub},
                                  lambda: self._quasi_static_step(P))

    def _quasi_static_step(self, P: Particles) -> Solver:
        from ..forces.damping import RelaxationDamping
        p = self.p
        kernel = self._kernel()
        t_move = p.qs_travel * p.L0 / p.qs_speed
        forces = self.forces(kernel, relax=True)
        if p.qs_rest > 0 and p.relax_damping > 0:
            forces.append(RelaxationDamping(p.relax_damping, t_move + 0.5 * p.qs_rest, t_start=t_move))
        solver = self._solver(P, kernel, forces,
                              [MovingWall(SUBSTRATE_TAG, self._substrate_velocity(p.qs_speed), t_stop=t_move)],
                              "capillary-quasi-static-step")
        solver.run(t_end=t_move + p.qs_rest)
        solver.particles.v[:] = 0.0
        return solver

    def _relax_key(self) -> str:
        p = self.p
        keys = ("kernel", "integrator", "dt", "dt_safety", "seed", "L0", "h_factor", "inner_width",
                "wall_thickness", "liquid_height", "substrate_thickness", "rho0", "g", "c0", "alpha_av",
                "alpha1", "alpha2", "L0_ref", "similarity", "wall_spacing", "pair_D", "pair_C_over_D", "pair_k1",
                "pair_k2", "layers", "jitter", "relax_time", "relax_damping")
        # the walls' extent depends on the travel (not on the direction)
        d = {k: p[k] for k in keys}
        d["travel"] = p.travel
        d["substrate"] = "fills_width"         # the geometry's version: states cached before it are not reused
        if p.wall_model != "particles":        # (only then: the lattice walls' cached starts keep their key)
            d["wall_model"] = p.wall_model
        if p.av_from_eta:                      # the relaxation runs with the derived alpha
            d["alpha_av"] = self.alpha_av
        if p.thermal_speed > 0:                # ... and with the thermostat (cold starts keep their key)
            d.update({k: p[k] for k in ("thermal_speed", "thermostat_rate", "thermostat_range")})
        return hashlib.sha1(json.dumps(d, sort_keys=True).encode()).hexdigest()[:12]

    def build(self) -> Solver:
        p = self.p
        P = self.start_state()
        self.walls_x = (0.0, self.tube_width)
        kernel = self._kernel()
        wall = MovingWall(SUBSTRATE_TAG, self.velocity, t_stop=self.t_stop)
        solver = self._solver(P, kernel, self.forces(kernel), [wall], self.name)
        m = self.meniscus(solver)
        #: the start's meniscus (deg): with start="quasi_static" the static advancing/receding angle
        self.theta_start = float(np.nanmean([m["left"], m["right"]])) if np.isfinite([m["left"], m["right"]]).any() \
            else float("nan")
        return solver

    # --- measurement ----------------------------------------------------------
    def meniscus(self, solver) -> dict:
        """Contact angles (deg), contact-line heights, apex (m) and curvature (1/m) now."""
        from ..measure import capillary_contact_angles
        from .sessile import surface_mask
        P = solver.particles
        f = P.is_fluid
        try:
            mask = surface_mask(P.x[f], self.p.L0, others=P.x[~f])
            r = capillary_contact_angles(P.x[f], self.p.L0, self.walls_x[0], self.walls_x[1],
                                         exclude_layers=self.p.exclude_layers, surface_mask=mask, others=P.x[~f])
        except Exception:  # a transient shape the fit cannot handle: record a gap
            return {k: np.nan for k in ("left", "right", "angle", "contact_left", "contact_right", "apex",
                                        "curvature")}
        sign = 1.0 if r.circle.center[1] > r.apex_y else -1.0
        return {"left": r.left, "right": r.right, "angle": r.angle, "contact_left": r.contact_y_left,
                "contact_right": r.contact_y_right, "apex": r.apex_y,
                "curvature": sign / r.circle.radius if np.isfinite(r.circle.radius) else 0.0}

    def wall_shear(self, solver) -> dict:
        """The interfacial viscous force (Eq. 19) on the liquid and the wall layer's slip, per wall, now.

        ``left``/``right``: the force's component along the wall (y, N/m, + = up)
        summed over every liquid particle of the wall's Eq. 19 pairs (r <= L0);
        ``left_cl``/``right_cl``: the part on particles within ``shear_band`` L0
        below the highest of them (the contact-line region); ``left_drag``/
        ``right_drag``: the sum of the pairs' drag coefficients (N·s/m²) — all
        zero without F_vis; ``left_slip``/``right_slip``: the contact-area
        weighted mean of the pairs' relative velocity along the wall (m/s, + = up),
        measured with and without F_vis (NaN where the evaluation has no such
        pairs: smooth walls search liquid–solid pairs only for F_vis). Read from the solver's last force
        evaluation (its pair geometry, the current velocities), so it costs one
        pair pass per sample, not per step.
        """
        out = {k: 0.0 for k in ("left", "right", "left_cl", "right_cl", "left_drag", "right_drag",
                                "left_slip", "right_slip")}
        fv = self._eq19(solver)
        pairs = fv.slip_pairs(solver.ctx) if solver.ctx is not None else None
        if pairs is None:                 # no wall-layer pairs (e.g. smooth walls at eta* = 0 search none)
            out["left_slip"] = out["right_slip"] = float("nan")
            return out
        i, j, dvt = pairs
        P = solver.particles
        coef = fv.drag_coefficients(j, P)
        w = fv.contact_weights(j, P)
        nx = P.fields["normal"][j, 0]
        band = self.p.shear_band * self.p.L0
        for side, on in (("left", nx > 0.5), ("right", nx < -0.5)):   # the left wall's normal points to +x
            if not on.any():
                continue
            y = P.x[i[on], 1]
            F = -coef[on] * dvt[on, 1]
            out[side] = float(F.sum())
            out[side + "_drag"] = float(coef[on].sum())
            out[side + "_cl"] = float(F[y >= y.max() - band].sum())
            out[side + "_slip"] = float(np.sum(w[on] * dvt[on, 1]) / np.sum(w[on]))
        return out

    def _eq19(self, solver):
        """This run's Eq. 19 set up on ``solver``'s particles, for :meth:`wall_shear`.

        Built by the scene rather than taken from the solver, which drops an
        inactive (η* = 0) force before setting it up: the diagnostic reads its pair
        geometry and contact weights with or without F_vis (with η* = 0 every
        drag coefficient is 0).
        """
        from ..forces.interfacial_viscosity import InterfacialViscosity
        cached = getattr(self, "_eq19_for", None)
        if cached is None or cached[0] is not solver:
            fv = InterfacialViscosity(self.eta_star_applied, self.p.L0)
            fv.setup(solver.particles, solver.kernel, solver.eos)
            self._eq19_for = (solver, fv)
        return self._eq19_for[1]

    def observers(self, solver) -> list:
        self._series = TimeSeries({"meniscus": self.meniscus, "wall_shear": self.wall_shear,
                                   "substrate": lambda s: float(np.mean(
                                       s.particles.x[s.particles.fields["tag"] == SUBSTRATE_TAG, 1]))},
                                  interval=self.p.sample_dt)
        return [self._series]

    def run(self, *args, **kwargs):
        kwargs.setdefault("t_end", self.duration)
        return super().run(*args, **kwargs)

    def measure(self, solver) -> dict:
        from ..measure import dynamic_angle_samples, meniscus_curvature_drift
        p = self.p
        d = self._series.data
        t = np.asarray(d["t"])
        men = d["meniscus"]
        get = lambda k: np.array([m[k] for m in men], dtype=float)  # noqa: E731
        left, right = get("left"), get("right")
        yl, yr, curv = get("contact_left"), get("contact_right"), get("curvature")
        theta = np.nanmean(np.vstack([left, right]), axis=0) if t.size else np.array([])
        out = {"direction": p.direction, "speed": p.speed, "eta_star": self.eta_star, "eta_model": self.eta_model,
               "eta_star_applied": self.eta_star_applied, "start": p.start,
               "theta_start": getattr(self, "theta_start", float("nan")), "samples": int(t.size)}
        good = np.isfinite(theta) & np.isfinite(yl) & np.isfinite(yr)
        if p.ramp > 0:                 # the substrate is still accelerating: not a steady state
            good &= t >= p.ramp
        if good.sum() >= 5:
            smooth = p.smooth if p.smooth > 0 else 20 * p.sample_dt
            curv_tol = meniscus_curvature_drift(float(np.median(theta[good])), self.walls_x[1] - self.walls_x[0],
                                                p.steady_tol)
            tg = t[good]
            s = dynamic_angle_samples(tg, 0.5 * (yl + yr)[good], theta[good], p.eta, p.gamma, smooth,
                                      curvature=curv[good], steady=p.steady_window or 0.25 * (tg[-1] - tg[0]),
                                      rel_tol=0.0, abs_tol=curv_tol, t_min=0.5 * tg[-1])
            out["steady"] = s.window is not None
            out["steady_curvature_tol"] = curv_tol
            out.update(self._shear_balance(t, d["wall_shear"], s.t, s.summary.get("theta_mean"),
                                           out["theta_start"]))
            out.update({"theta": s.summary.get("theta_mean"), "theta_std": s.summary.get("theta_std"),
                        "v_t": s.summary.get("v_t_mean"), "v_t_std": s.summary.get("v_t_std"),
                        "Ca": s.summary.get("ca_mean"), "window_start": s.summary.get("window_start"),
                        "window_end": s.summary.get("window_end"), "n_steady": s.summary.get("n"),
                        "theta_left_final": float(left[good][-1]), "theta_right_final": float(right[good][-1]),
                        "steady_t": s.t.tolist(), "steady_theta": s.theta.tolist(), "steady_ca": s.ca.tolist(),
                        "series_t": t.tolist(), "series_theta": theta.tolist(),
                        "series_contact_y": (0.5 * (yl + yr)).tolist(), "series_curvature": curv.tolist()})
        else:
            out["theta"] = None
        return out

    def _shear_balance(self, t, shear, t_steady, theta, theta_s) -> dict:
        """Mean F_vis per wall over the measured samples, against the unbalanced Young force.

        ``fvis_wall`` / ``fvis_contact`` (N/m): the mean over both walls and
        the samples at ``t_steady`` of the along-wall F_vis on the whole wetted
        wall / on the contact-line region (:meth:`wall_shear`), signed along
        the liquid's motion (negative: it resists). ``young_imbalance`` (N/m):
        γ (cos θs − cos θd) signed the same way, the net capillary pull a contact
        line moving at θd ≠ θs exerts; a contact line held back by F_vis alone
        would have ``young_imbalance + fvis_contact = 0``.
        """
        sgn = 1.0 if self.p.direction == "advance" else -1.0
        keep = np.isin(np.asarray(t), np.asarray(t_steady))

        def walls(k):                   # per sample, the mean of both walls
            return 0.5 * (np.array([r["left" + k] for r in shear], dtype=float)
                          + np.array([r["right" + k] for r in shear], dtype=float))
        series = walls("")
        wall = series[keep] * sgn
        cl = walls("_cl")[keep] * sgn
        drag = walls("_drag")[keep]
        slip = walls("_slip")[keep] * sgn
        out = {"fvis_wall": float(wall.mean()) if wall.size else None,
               "fvis_drag": float(drag.mean()) if drag.size else None,
               "fvis_slip": float(-wall.mean() / drag.mean()) if drag.size and drag.mean() > 0 else 0.0,
               "wall_slip": float(np.nanmean(slip)) if np.isfinite(slip).any() else None,
               "fvis_contact": float(cl.mean()) if cl.size else None,
               "series_fvis_wall": series.tolist()}
        ok = theta is not None and np.isfinite(theta_s)
        out["young_imbalance"] = (float(sgn * self.p.gamma * (np.cos(np.radians(theta_s)) - np.cos(np.radians(theta))))
                                  if ok else None)
        return out
