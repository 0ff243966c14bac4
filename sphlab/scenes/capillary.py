"""Capillary tube with a moving substrate: dynamic advancing/receding angles (paper §3.2, Fig. 1c).

A 2D tube (inner width 1.2 mm between two solid walls; outer width 1.36 mm)
holds a liquid column (1.8 mm × 1.2 mm) standing on a bottom substrate. The
substrate moves along y at a prescribed speed for a prescribed travel
(1.2 mm in the paper): upwards it pushes the liquid up (advancing contact
line), downwards it withdraws it (receding). The run starts from the column
relaxed to its static meniscus.

The meniscus is measured every ``sample_dt`` seconds: contact angles at both
walls (circle fit excluding the first three liquid layers next to the wall),
apex and contact-line heights, curvature. After the run the contact-line
velocity v_t (smoothed derivative), Ca = η v_t / γ and the steady window
(curvature stops changing, angle not drifting) give the (Ca, θ) samples of paper Figs. 6–13.

The ``capillary`` scene is this tube with the experiment's protocols (cached relaxed and quasi-static starts,
force-balance diagnostics): :class:`sphlab.studies.capillary_protocol.Capillary`.
"""
from __future__ import annotations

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
from . import params as P
from . import wetting_model as wm
from .base import RENAMED, Param, Quantity, Scene

SUBSTRATE_TAG = 2
WALL_TAG = 1

#: resolution presets: values applied unless the user sets them (further parameter sets of the tube, e.g. its
#: smooth walls and the Fig. 6 wall lattice: :data:`sphlab.studies.capillary_protocol.PARAMETER_SETS`)
PRESETS = {
    # Table 1 exactly (c = 3 m/s, fixed dt): under it the liquid behaves as a solid (docs/model.md §3). Table 1
    # gives no start disorder; the model's ±0.3 L0 sends particles past c = 3 m/s within 6 steps, so ±0.05 L0
    "paper": {"L0": 2.5e-5, "h_factor": 3.0, "dt": 4.15e-7, "c0": 3.0, "similarity": False, "jitter": 0.05},
    # Table 1's resolution with sphlab's calibrated model (c0 = 12.5 m/s, adaptive dt)
    "model": {"L0": 2.5e-5, "h_factor": 3.0},
    "coarse": {"L0": 5.0e-5, "h_factor": 3.0},
    "tiny": {"L0": 7.5e-5, "h_factor": 3.0, "liquid_height": 1.2e-3, "travel": 2.0e-4},
}


class CapillaryTube(Scene):
    """2D capillary tube with a shifting substrate (paper Fig. 1c, Table 1), started from its relaxed column."""

    name = "capillary"
    description = "capillary tube, moving substrate: dynamic advancing/receding contact angles"
    sweep_aliases = {**RENAMED, "speeds": "speed", "eta_stars": "eta_star", "directions": "direction"}
    named_sets = (("preset", PRESETS, "coarse"), wm.MODEL_SET)
    params = (
        Param("preset", "coarse", "", "paper: Table 1 exactly; model: L0 = 25 um with the calibrated model; "
              "coarse: 50 um; tiny: 75 um (tests); explicit --set values win", kind="str", choices=tuple(PRESETS),
              affects="run"),    # what it selects is in the parameters it sets
        P.L0.variant(default=5.0e-5, lo=1e-6, lo_open=False, hi=5e-4),
        P.H_FACTOR.variant(hi=4.0),
        Param("inner_width", 1.2e-3, "m", "tube inner width", lo=1e-4, hi=1e-2),
        Param("wall_thickness", 8.0e-5, "m", "wall thickness (outer width 1.36 mm)", lo=1e-6, hi=1e-3),
        Param("liquid_height", 1.8e-3, "m", "initial liquid column height", lo=1e-4, hi=1e-2),
        Param("substrate_thickness", 1.0e-4, "m", "moving substrate thickness", lo=1e-6, hi=1e-3),
        Param("speed", 0.01, "m/s", "substrate speed (paper: 2e-6 ... 0.02)", lo=0.0, hi=1.0, affects="run"),
        Param("direction", "advance", "", "advance: substrate moves up; recede: down", kind="str",
              choices=("advance", "recede"), affects="start"),
        Param("travel", 1.2e-3, "m", "substrate travel", lo=0.0, hi=5e-3),
        Param("ramp", 0.0, "s", "time over which the substrate accelerates linearly from rest to `speed` "
              "(0: it starts at full speed); the travel stays `travel`", lo=0.0, hi=1.0, affects="run"),
        P.RHO0,
        P.G,
        P.C0.variant(doc="artificial sound speed at L0_ref (Table 1: 3; sphlab's calibrated model: docs/model.md)",
                     lo=0.01, lo_open=False, hi=1000.0),
        P.AV_ALPHA.variant(doc="artificial viscosity alpha (paper: 1, beta = 0); see av_from_eta"),
        Param("av_from_eta", False, "", "set av_alpha so that the AV's shear viscosity rho0 alpha h c/16 equals eta "
              "(the bulk viscosity of the model then follows eta, e.g. for Fig. 13)", kind="bool"),
        # the start states depend on eta only through the alpha av_from_eta derives from it (in their key)
        Param("eta", 0.04, "Pa s", "bulk viscosity used for Ca (Table 1: 0.04)", lo=0.0, lo_open=True, hi=100.0,
              affects="run"),
        P.ETA_STAR.variant(default=0.003, doc="interfacial viscosity eta* (Eq. 19); 0 removes F_vis", hi=10.0,
                           affects="run"),
        Param("slip_length", -1.0, "m", "if >= 0: eta* = eta L0/(L0 + 2 Ls) (Eq. 18) overrides eta_star",
              lo=-1.0, hi=1.0, affects="run"),
        P.ALPHA1.variant(doc="liquid-liquid pair strength at L0_ref (Table 1)", hi=1.0),
        P.ALPHA2.variant(doc="liquid-solid pair strength at L0_ref (Table 1)", hi=1.0),
        Param("L0_ref", 2.5e-5, "m", "spacing at which alpha1, alpha2, c0 hold (the model was calibrated at "
              "Table 1's 25 um); see `similarity`", lo=1e-7, hi=1e-2),
        Param("similarity", True, "", "scale alpha ~ L0/L0_ref and c0 ~ sqrt(L0_ref/L0), which keeps "
              "gamma/(rho c^2 L0) and the pair strength alpha D/(m c^2) of the calibrated model", kind="bool"),
        Param("eta_star_scaling", "none", "", "none: eta_star is the eta* that runs; slip_length: eta_star is "
              "the value at L0_ref, run at L0 with the slip length it has there (Eq. 18)", kind="str",
              choices=("none", "slip_length"), affects="run"),
        P.WALL_SPACING,
        P.WALL_MODEL.variant(doc="how walls and substrate act on the liquid through alpha2 and the wall repulsion: "
                             "'particles' (pair sums over the solid lattices) or 'smooth' (their lateral average, "
                             "PlanarWall: no corrugation, so no tangential force but Eq. 19's)"),
        *wm.PAIR_PARAMS,
        wm.MODEL_PARAM.variant(affects="run"),    # what it selects is in the parameters it sets
        Param("gamma", 0.28, "N/m", "surface tension used for Ca (Table 1: 0.28)", lo=0.0, lo_open=True, hi=10.0,
              affects="run"),
        Param("layers", 0, "", "solid layers of walls and substrate (0 = from the thicknesses)", kind="int",
              lo=0, hi=40),
        P.JITTER,
        Param("relax_time", 0.02, "s", "relaxation of the static meniscus before the substrate moves", lo=0.0, hi=10.0),
        P.DAMPING.variant(doc="relaxation damping rate over the first 60 % of relax_time (and the first half of "
                          "qs_rest)", hi=1e6),
        Param("sample_dt", 2.5e-4, "s", "meniscus sampling interval", lo=1e-7, hi=1.0, affects="run"),
        P.EXCLUDE_LAYERS.variant(doc="liquid layers next to each wall left out of the meniscus fit (paper: 3)",
                                 affects="run"),
        Param("smooth", 0.0, "s", "velocity smoothing window; 0 = 20 samples", lo=0.0, hi=10.0, affects="run"),
        Param("steady_window", 0.0, "s", "sliding window of the steady-window detector; 0 = a quarter of the run",
              lo=0.0, hi=1e3, affects="run"),
        Param("steady_tol", 1.0, "deg", "steady window: the meniscus curvature drifts by less than this contact "
              "angle change over every later window, and the angle by less than this (+ 2 sigma of its noise) "
              "over the window", lo=0.0, lo_open=True, hi=45.0, affects="run"),
        P.T_END.variant(default=0.0, doc="simulated time after relaxation; 0 = travel / speed", lo_open=False, hi=1e3,
                        affects="run"),
        *wm.CORE_PARAMS,
        *wm.WALL_PAIR_PARAMS,
        *wm.THERMOSTAT_PARAMS,
    )


    quantities = (
        Quantity("theta", "dynamic contact angle (steady-window mean +- std)", "deg", spread="theta_std"),
        Quantity("theta_drift", "angle drift over the window (+- its noise, 1 sigma)", "deg", spread="theta_noise"),
        Quantity("theta_drift_rate", "angle drift rate over the window", "deg/s"),
        Quantity("theta_noise_k", "drift allowed beyond steady_tol, in units of theta_noise", ""),
        Quantity("theta_start", "static angle of the start", "deg"),
        Quantity("v_t", "contact-line speed v_t (+- std)", "m/s", spread="v_t_std"),
        Quantity("Ca", "capillary number eta v_t / gamma", ""),
        Quantity("direction", "substrate motion"),
        Quantity("speed", "substrate speed", "m/s"),
        Quantity("eta_star", "interfacial viscosity eta* as given", "Pa s"),
        Quantity("eta_star_applied", "eta* applied at this L0", "Pa s"),
        Quantity("eta_model", "bulk shear viscosity of the model's liquid", "Pa s"),
        Quantity("steady", "steady (the angle does not drift over the window)"),
        Quantity("steady_curvature_tol", "curvature tolerance of the steady window", "1/m"),
        Quantity("window_start", "steady window start", "s"),
        Quantity("window_end", "steady window end", "s"),
        Quantity("n_steady", "samples in the steady window"),
        Quantity("samples", "meniscus samples"),
        Quantity("theta_left_final", "left-wall angle, last sample", "deg"),
        Quantity("theta_right_final", "right-wall angle, last sample", "deg"),
    )

    def assess(self, solver, measured: dict) -> tuple[bool, list[str]]:
        """Settled when the meniscus reached a steady window (its curvature stops changing and its angle does not
        drift, :meth:`measure`)."""
        if "theta_drift" not in measured:
            return False, ["fewer than 5 meniscus samples with both contact angles: no dynamic angle; run longer "
                           "(t_end, travel) or sample more often (sample_dt)"]
        if measured.get("steady"):
            return True, []
        drift, noise = measured["theta_drift"], measured.get("theta_noise")
        ts = measured.get("steady_t") or []
        span = f"[{ts[0]:.4g}, {ts[-1]:.4g}] s" if ts else "(empty)"
        todo = "theta and Ca are not reported; run longer (travel) or loosen steady_tol"
        if drift is None or not np.isfinite(drift):
            return False, [f"NOT STEADY: {len(ts)} samples in the window {span}, too few to tell a drift of the "
                           f"angle from its noise: {todo}"]
        text = (f"the angle drifts by {drift:+.3g} deg over the window (noise {noise:.2g} deg; "
                f"{measured.get('theta_drift_rate'):+.3g} deg/s over {span}, allowed steady_tol = "
                f"{self.p.steady_tol:g} deg + {measured.get('theta_noise_k') or 0:g} noise)")
        if measured.get("window_start") is None:     # the curvature never settled: the samples after t_min
            text = f"the meniscus curvature kept changing (no steady window; the last half of the run): {text}"
        return False, [f"NOT STEADY: {text}: {todo}"]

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
        wm.check_wall_pair(p)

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

        ``eta_star`` as given, unless ``eta_star_scaling="slip_length"`` asks for the rescaling: Eq. 19's
        friction per unit wall area is ≈ 2η*/L0 and Eq. 18 keeps the slip length independent of L0, so
        ``eta_star`` is then the value at ``L0_ref``, applied as its slip length L_s = L0_ref (η/η* − 1)/2:
        η* = η L0/(L0 + 2 L_s). An η* ≥ η (no slip length) scales by L0/L0_ref. The record keeps both.
        """
        p = self.p
        es = self.eta_star
        if p.slip_length >= 0 or p.eta_star_scaling != "slip_length" or es <= 0 or p.L0 == p.L0_ref:
            return es
        if es < p.eta:
            return slip_to_eta_star(p.eta, p.L0, eta_star_to_slip(p.eta, es, p.L0_ref))
        return es * p.L0 / p.L0_ref

    @property
    def scale(self) -> float:
        """L0 / L0_ref when similarity scaling is on, else 1."""
        return self.p.L0 / self.p.L0_ref if self.p.similarity else 1.0

    @property
    def alphas(self) -> tuple[float, float]:
        """(α1, α2) in J at this resolution, α2 as the liquid–solid pairs run it
        (:func:`~sphlab.scenes.wetting_model.wall_alpha`)."""
        return self.p.alpha1 * self.scale, wm.wall_alpha(self.p, self.p.alpha2) * self.scale

    @property
    def av_alpha(self) -> float:
        """Artificial-viscosity α: ``av_alpha``, or with ``av_from_eta`` the α = 16 η/(ρ0 h c) whose shear
        viscosity (the switched AV's ρ0 α h c/16, docs/model.md §6d) is η
        (:func:`~sphlab.forces.viscosity.av_alpha_for_viscosity`)."""
        p = self.p
        if p.av_from_eta:
            return av_alpha_for_viscosity(p.eta, p.h_factor * p.L0, self.c0, p.rho0)
        return p.av_alpha

    @property
    def eta_model(self) -> float:
        """The model liquid's bulk shear viscosity (Pa·s), the AV's ρ0 α h c/16 (docs/model.md §6d); ``Ca`` uses
        ``eta`` (the paper's definition), equal to it with ``av_from_eta``."""
        p = self.p
        return av_shear_viscosity(self.av_alpha, p.h_factor * p.L0, self.c0, p.rho0)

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
        from ..forces.wall_repulsion import WallRepulsion
        p = self.p
        model = wm.defaults(p.L0, kernel.h, self.c0)
        model["wall"]["beta"] = 1.0 / p.wall_spacing
        a1, a2 = self.alphas
        smooth = p.wall_model == "smooth"
        pair = wm.pair_force(p, kernel.h, a1, 0.0 if smooth else a2)
        out = [PressureGradient(solids=wm.WALL_PRESSURE), ArtificialViscosity(self.av_alpha), Gravity([0.0, -p.g]),
               pair]
        if smooth:
            out += self._smooth_walls(a2, pair.potential, model["wall"])
        else:
            out.append(WallRepulsion(**model["wall"]))
        if not relax:
            out.append(InterfacialViscosity(self.eta_star_applied, p.L0))
            # forces added with add_force act on the moving run only: every run starts from the one static
            # meniscus (relaxation and quasi-static step), which they would otherwise have to re-make
            out += self.added_forces
        return out + wm.core_forces(p) + wm.thermostat_forces(p)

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

    def _solver(self, P: Particles, kernel, forces: list, boundaries: list, name: str) -> Solver:
        """A solver of this scene's model (integrator, density, time step) over ``P``."""
        p = self.p
        return Solver(P, kernel, forces, self._eos(), boundaries=boundaries, integrator=p.integrator,
                      density="summation_solids" if wm.WALL_DENSITY else "summation", timestep=self.timestep(),
                      name=name)

    def relax(self) -> Solver:
        """The tube's column relaxed to its static meniscus for ``relax_time`` (damped over its first 60 %): a
        solver that has run, its liquid at rest."""
        from ..forces.damping import RelaxationDamping
        p = self.p
        P = self.geometry()
        kernel = self._kernel()
        forces = self.forces(kernel, relax=True)
        if p.relax_time > 0 and p.damping > 0:
            forces.append(RelaxationDamping(p.damping, 0.6 * p.relax_time))
        solver = self._solver(P, kernel, forces, [], "capillary-relax")
        if p.relax_time > 0:
            solver.run(t_end=p.relax_time)
        solver.particles.v[solver.particles.is_fluid] = 0.0
        return solver

    def start_state(self) -> Particles:
        """The state the moving run starts from: the relaxed column (:meth:`relax`)."""
        return self.relax().particles

    def build(self) -> Solver:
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

    def probes(self) -> dict:
        """What the run records every ``sample_dt``: name -> function of the solver."""
        return {"meniscus": self.meniscus,
                "substrate": lambda s: float(np.mean(s.particles.x[s.particles.fields["tag"] == SUBSTRATE_TAG, 1]))}

    def observers(self, solver) -> list:
        self._series = TimeSeries(self.probes(), interval=self.p.sample_dt)
        return [self._series]

    def run(self, *args, **kwargs):
        kwargs.setdefault("t_end", self.duration)
        return super().run(*args, **kwargs)

    def measure(self, solver) -> dict:
        """The run's dynamic angle from its meniscus series (:func:`~sphlab.measure.dynamic_angle_samples`).

        ``steady``: θ drifts over the window (from where the curvature settled, else the second half of the
        run) by no more than ``steady_tol`` + 2 σ;
        only then ``theta`` (deg) and ``Ca``, else None. Always ``theta_drift`` (deg over the window),
        ``theta_drift_rate`` (deg/s), ``theta_noise`` (deg, 1 σ of the drift), window (s) and samples.
        """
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
               "eta_star_applied": self.eta_star_applied,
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
                                      rel_tol=0.0, abs_tol=curv_tol, t_min=0.5 * tg[-1], angle_tol=p.steady_tol)
            out["steady"] = s.steady
            out["steady_curvature_tol"] = curv_tol
            # not steady: theta and Ca stay None (no mean of a drifting angle); the drift (deg, deg/s) and its
            # noise (deg) say why, and the samples stay for plots
            out.update({"theta": s.summary.get("theta_mean"), "theta_std": s.summary.get("theta_std"),
                        "theta_drift": s.summary.get("theta_drift"),
                        "theta_drift_rate": s.summary.get("theta_drift_rate"),
                        "theta_noise": s.summary.get("theta_noise"), "theta_noise_k": s.summary.get("noise_k"),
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
