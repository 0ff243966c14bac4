"""Kolmogorov flow in a doubly periodic box: the viscosity and the yield stress of the model's liquid.

A box of liquid, periodic along x and y, is driven by ``a_x = F sin(k y)``, ``k = 2π/L``
(:class:`~sphlab.forces.kolmogorov.KolmogorovForcing`): whatever the liquid, the steady shear stress is
``τ0 cos(k y)`` with ``τ0 = ρ0 F/k`` (Pa, the ``stress`` parameter), and a Newtonian liquid of viscosity η
answers with ``u_x = τ0/(η k) (1 − exp(−η k² t/ρ0)) sin(k y)``. The scene reports the first Fourier mode ``U``
of ``v_x`` over a late window (``U_early``/``U_late`` over its first and last thirds: a solid creeping to rest
has ``U_late`` well below ``U_early``), ``k U``, ``η_app = τ0/(k U)`` and the strain amplitude ``k X``
(``X = ∫ U dt``) with ``G_apparent = τ0/(k X)`` (Pa), the shear modulus of a box that does not flow.

Uses: (1) with the pair force off (``alpha1 = 0``) the liquid is Newtonian with the artificial viscosity's
``η_AV = ρ0 α h c0/16`` in 2D (:func:`~sphlab.forces.viscosity.av_shear_viscosity`, half Monaghan's α h c/8:
Eq. 10 damps only approaching pairs), reported as ``eta_av``; (2) the flow curve ``k U(τ0)`` (:func:`flow_curve`)
of the wetting model's liquid says whether it flows at any stress, and its yield stress against a drop's γ/R
which drops reach their equilibrium shape (docs/model.md §6d).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..forces import ArtificialViscosity, LaminarViscosity, PressureGradient
from ..forces.viscosity import av_shear_viscosity
from ..forces.kolmogorov import KolmogorovForcing
from ..kernels import make_kernel
from ..measure.stats import block_sem
from ..observers import SampleRecorder
from ..particles import Particles, jitter, lattice
from ..solver import DivergenceCheck, Solver
from ..boundaries import Periodic
from . import wetting_model as wm
from . import params as P
from .base import Param, Quantity, Scene, register, settling_check


def fourier_mode(x: np.ndarray, v: np.ndarray, k: float, axis: int = 0, across: int = 1) -> tuple[float, float]:
    """The sine and cosine amplitudes (m/s) of ``v[:, axis]`` along ``x[:, across]`` at wavenumber ``k`` (1/m).

    ``v_x ≈ U_s sin(k y) + U_c cos(k y)`` for particles spread uniformly over
    whole wavelengths: ``U_s = 2⟨v_x sin(k y)⟩``, ``U_c = 2⟨v_x cos(k y)⟩``.
    """
    y = x[:, across]
    u = v[:, axis]
    return float(2.0 * np.mean(u * np.sin(k * y))), float(2.0 * np.mean(u * np.cos(k * y)))


class ModeRecorder(SampleRecorder):
    """Samples the forced velocity mode (and the box's state) every ``every`` steps."""

    def __init__(self, k: float, every: int) -> None:
        super().__init__(every=every)
        self.k = k
        self.samples: list[dict] = []

    def __call__(self, solver):
        P, nf = solver.particles, solver.n_fluid
        us, uc = fourier_mode(P.x[:nf], P.v[:nf], self.k)
        # displacement amplitude of the forced mode, X = ∫ U dt (trapezoid over the samples)
        last = self.samples[-1] if self.samples else {"t": 0.0, "U": 0.0, "X": 0.0}
        X = last["X"] + 0.5 * (us + last["U"]) * (float(solver.t) - last["t"])
        self.samples.append({"t": float(solver.t), "U": us, "X": X, "U_cos": uc, "mean_vx": float(np.mean(P.v[:nf, 0])),
                             "mean_vy": float(np.mean(P.v[:nf, 1])), "rho": float(np.mean(P.rho[:nf])),
                             "p_eos": float(np.mean(P.p[:nf]))})


@register
class Kolmogorov(Scene):
    """Doubly periodic Kolmogorov flow: the flow curve of the model's liquid (viscosity, yield stress).

    Defaults: the standard wetting model's liquid (c0 = 12.5 m/s, Eq. 13 with
    α1 = 5.42e-4 J, D = 0.009) in a 1 mm box at L0 = 25 µm (1600 particles),
    a stress amplitude of 300 Pa, averaged over 2–3 ms (4.6–7 viscous times
    ρ0/(η_AV k²) of the artificial viscosity at this box size: the Newtonian
    transient is below 1 %).
    """

    name = "kolmogorov"
    description = "doubly periodic Kolmogorov flow: viscosity and yield stress of the model's liquid"
    named_sets = (wm.MODEL_SET,)
    params = (
        P.L0,
        P.H_FACTOR,
        Param("n", 40, "", "particles per side of the periodic box (box side n L0 = the forcing wavelength)",
              kind="int", lo=8, hi=400),
        Param("stress", 300.0, "Pa", "shear-stress amplitude tau0 = rho0 F / k of the forcing", lo=0.0),
        P.RHO0,
        P.C0,
        P.CHI,
        P.EOS,
        P.ALPHA1.variant(doc="liquid-liquid pair strength (Table 1: 5.42e-4; 0 = SPH liquid only)"),
        *wm.PAIR_PARAMS,
        wm.MODEL_PARAM,
        P.AV_ALPHA,
        Param("eta", 0.0, "Pa s", "a physical (Morris) viscosity added to the artificial one; 0 = none", lo=0.0),
        P.JITTER,
        P.JITTER_GAP,
        *wm.CORE_PARAMS,
        *wm.THERMOSTAT_PARAMS,
        P.MEASURE_START,
        P.SAMPLE_EVERY.variant(doc="steps between samples of the velocity mode"),
        P.T_END.variant(default=3.0e-3),
    )

    quantities = (
        Quantity("U", "forced velocity mode U (window mean +- std)", "m/s", spread="U_std"),
        Quantity("U_err", "standard error of the window mean of U (block means)", "m/s"),
        Quantity("U_early", "U over the first third of the window", "m/s"),
        Quantity("U_late", "U over the last third of the window", "m/s"),
        Quantity("U_newtonian", "U of a Newtonian liquid of viscosity eta_expected", "m/s"),
        Quantity("U_over_newtonian", "U / U_newtonian (1: Newtonian with eta_expected)", ""),
        Quantity("eta_apparent", "apparent viscosity tau0 / (k U)", "Pa s"),
        Quantity("eta_av", "shear viscosity of the artificial viscosity", "Pa s"),
        Quantity("eta_expected", "expected viscosity (artificial + eta)", "Pa s"),
        Quantity("stress", "shear-stress amplitude tau0", "Pa"),
        Quantity("shear_rate", "shear-rate amplitude k U", "1/s"),
        Quantity("strain", "shear-strain amplitude k X (window mean)", ""),
        Quantity("G_apparent", "apparent shear modulus tau0 / (k X)", "Pa"),
        Quantity("U_cos", "cosine mode of v_x (0 when in phase)", "m/s"),
        Quantity("mean_vx", "mean v_x (0: no net drift)", "m/s"),
        Quantity("rho_mean", "mean density", "kg/m^3"),
        Quantity("p_eos_mean", "mean EOS pressure", "Pa"),
        Quantity("k", "forcing wavenumber", "1/m"),
        Quantity("side", "box side", "m"),
        Quantity("n_particles", "particles"),
        Quantity("window", "measurement window", "s", scale=1e3, shown_unit="ms"),
        Quantity("n_samples", "samples in the window"),
    )

    def assess(self, solver, measured: dict) -> tuple[bool, list[str]]:
        """Settled when the mode U over ``[measure_start, t_end]`` has an error of the mean and a drift within
        10 % of U (a liquid still accelerating, or a solid creeping to rest, drifts)."""
        p = self.p
        S = [s for s in self.recorder.samples if s["t"] >= p.measure_start * (1 - 1e-12)]
        warns = settling_check([s["t"] for s in S], [s["U"] for s in S], (p.measure_start, p.t_end),
                               "the velocity mode U", "m/s", rel=0.1)
        return not warns, warns

    def check(self):
        p = self.p
        if p.measure_start >= p.t_end:
            raise ParameterError(f"measure_start ({p.measure_start:g} s) must be < t_end ({p.t_end:g} s)")
        kernel = make_kernel(p.kernel, self.h, 2)
        if self.side < 2.0 * kernel.support:
            need = int(math.ceil(2.0 * kernel.support / p.L0))
            raise ParameterError(f"parameter 'n' = {p.n} is too small for the periodic box: needs >= {need} "
                                 f"(two kernel supports) at kernel={p.kernel}, h_factor={p.h_factor:g}")

    @property
    def h(self) -> float:
        return self.p.h_factor * self.p.L0

    @property
    def side(self) -> float:
        """Box side = forcing wavelength (m)."""
        return self.p.n * self.p.L0

    @property
    def k(self) -> float:
        """Forcing wavenumber 2π/side (1/m)."""
        return 2.0 * math.pi / self.side

    @property
    def eta_av(self) -> float:
        """Shear viscosity of the artificial viscosity, ρ0 α h c0/16 in 2D (Pa·s; :func:`av_shear_viscosity`)."""
        p = self.p
        return av_shear_viscosity(p.av_alpha, self.h, p.c0, p.rho0)

    def newtonian_mode(self, t, eta: float | None = None) -> np.ndarray:
        """Forced-mode amplitude (m/s) of a Newtonian liquid of viscosity ``eta`` (Pa·s) at time(s) ``t`` (s)."""
        p = self.p
        eta = self.eta_av + p.eta if eta is None else eta
        t = np.asarray(t, dtype=float)
        if eta <= 0:                       # inviscid: the forcing accelerates the mode freely
            return p.stress * self.k * t / p.rho0
        return p.stress / (eta * self.k) * -np.expm1(-eta * self.k ** 2 * t / p.rho0)

    def forces(self) -> list:
        """SPH pressure and artificial viscosity, the pair force (Eq. 13), the forcing, and an optional viscosity
        and thermostat."""
        p = self.p
        out = [PressureGradient(), ArtificialViscosity(p.av_alpha),
               wm.pair_force(p, self.h, p.alpha1),
               KolmogorovForcing(p.stress * self.k / p.rho0, self.side)]
        if p.eta > 0:
            out.append(LaminarViscosity(p.eta))
        return out + wm.core_forces(p) + wm.thermostat_forces(p)

    def build(self) -> Solver:
        p = self.p
        L = self.side
        kernel = make_kernel(p.kernel, self.h, 2)
        x = lattice([0.0, 0.0], [L, L], p.L0)
        if p.jitter > 0:
            x = jitter(x, p.jitter * p.L0, self.rng(), min_gap=p.jitter_gap * p.L0, boxsize=L)
        fluid = Particles.create(x, mass=p.rho0 * p.L0 ** 2, rho0=p.rho0)
        return Solver(fluid, kernel, self.with_added_forces(self.forces()), P.make_eos(p),
                      boundaries=[Periodic(0, 0.0, L), Periodic(1, 0.0, L)], density="summation",
                      timestep=self.timestep(), checks=DivergenceCheck(rho_ratio=(0.5, 2.0), max_mach=1.0),
                      name=self.name)

    def observers(self, solver):
        self.recorder = ModeRecorder(self.k, self.p.sample_every)
        return [self.recorder]

    def measure(self, solver) -> dict:
        p = self.p
        S = [s for s in self.recorder.samples if s["t"] >= p.measure_start * (1 - 1e-12)]
        if not S:
            self.recorder(solver)
            S = self.recorder.samples[-1:]
        U = np.array([s["U"] for s in S])
        u_mean = float(U.mean())
        eta_exp = self.eta_av + p.eta
        u_newt = float(np.mean(self.newtonian_mode([s["t"] for s in S], eta_exp)))
        P, nf = solver.particles, solver.n_fluid
        y = P.x[:nf, 1]
        nb = max(4, min(20, p.n // 2))
        b = np.minimum((y / self.side * nb).astype(int), nb - 1)
        cnt = np.bincount(b, minlength=nb)
        prof = np.bincount(b, weights=P.v[:nf, 0], minlength=nb) / np.maximum(cnt, 1)
        third = max(1, U.size // 3)
        # shear-strain amplitude k X over the window: a solid's settles at τ0/G, a liquid's grows
        strain = float(self.k * np.mean([s["X"] for s in S]))
        u_std = float(U.std(ddof=1)) if U.size > 1 else 0.0
        # the samples are correlated (a thermostat's noise, a solid's oscillation): the error from block means
        u_err = block_sem(U, min(8, U.size // 2)) if U.size >= 4 else u_std
        return {"stress": p.stress, "U": u_mean, "U_std": u_std, "U_err": u_err,
                "U_early": float(U[:third].mean()), "U_late": float(U[-third:].mean()),
                # without forcing (stress = 0, e.g. a thermostat check) there is no modulus or viscosity to read
                "strain": strain,
                "G_apparent": None if p.stress == 0 else (p.stress / strain if strain > 0 else float("inf")),
                "shear_rate": self.k * u_mean,
                "eta_apparent": None if p.stress == 0 else (p.stress / (self.k * u_mean) if u_mean > 0
                                                            else float("inf")),
                "eta_av": self.eta_av, "eta_expected": eta_exp, "U_newtonian": u_newt,
                "U_over_newtonian": u_mean / u_newt if u_newt > 0 else None,
                "U_cos": float(np.mean([s["U_cos"] for s in S])),
                "mean_vx": float(np.mean([s["mean_vx"] for s in S])),
                "rho_mean": float(np.mean([s["rho"] for s in S])), "p_eos_mean": float(np.mean([s["p_eos"] for s in S])),
                "profile_y": ((np.arange(nb) + 0.5) * self.side / nb).tolist(), "profile_vx": prof.tolist(),
                "window": [S[0]["t"], S[-1]["t"]], "n_samples": len(S), "k": self.k, "side": self.side,
                "n_particles": int(nf)}
