"""Screen levers that could make the pair-force liquid Newtonian: rheometer first, γ on request.

For each configuration (``kolmogorov`` scene parameters, e.g. ``c0=25`` or
``h_factor=4,pair_C_over_D=2.9``; ``""`` is the standard model) the script runs
Kolmogorov flow in a 24 L0 box (window 2–4 ms; a configuration may set its own
``n``, ``t_end``, ``measure_start``) at each stress amplitude of
``--stresses`` (Pa) and prints, per stress, whether it flows
(:func:`sphlab.studies.rheology.is_flowing`), the forced mode over the Newtonian mode
of the viscous terms ``U/U_N``, the apparent viscosity ``τ0/(k U)`` (Pa·s) and
the apparent shear modulus ``τ0/(k X)`` (Pa) of a box that does not flow.
A configuration flowing at 5 Pa has τ_y ≤ 5 Pa (the order of the stress F_vis exerts at Table 1's η*).
``density_ratio=R`` fills the box at R·ρ0 (:class:`DenseKolmogorov`): a pair
force with an attractive lattice virial compresses a drop's bulk above ρ0, and
the box should hold the liquid at that density, not under tension at ρ0.
With ``--gamma`` it also runs the shipped droplet protocol
(:data:`sphlab.studies.calibrate.DROPLET_PRESET`: a circle of the area of a 1.325 mm square) at
α1 = 5.42e-4 J and prints γ (N/m), the drop's bulk density and the nearest-neighbour
distances in its inner half (a median well below L0: the particles paired up,
and γ is no liquid's); ``--sides`` runs circle drops of other sides (m)
under the same protocol (without ``--gamma``: only those). The dimensionless pair strength
Λ = α1·D/(m0·c0²) (m0 = ρ0 L0², per unit depth) is printed for each::

    python benchmarks/liquid_levers.py "" "c0=25" "h_factor=4" --stresses 5,20 --gamma --out runs/levers

``--gamma`` with ``--stresses ""`` measures γ only. ``--cosine s,h_tm/L0,s_core,r_core/L0`` replaces Eq. 13's
pair force in the box and the drops by :class:`CoreCosineForce` (tutorial 06's Tartakovsky–Meakin force with a
repulsive core; the drops then read the mechanical bulk pressure)::

    python benchmarks/liquid_levers.py "" --cosine 5e-4,9,0.05,1.3 --stresses 5 --gamma --sides 1.7e-3

``--poly s,H/L0[,r0/L0[,s_core,r_core/L0]]`` does the same with :class:`PolynomialForce`, Whebell et al. (2025)'s
quartic profile (range H, zero crossing r0; r0 = 1.1 L0 and H = 4 L0 are the authors' fluid–fluid choice;
s_core, r_core an optional repulsive core)::

    python benchmarks/liquid_levers.py "" --poly 0.04,4 --stresses "" --gamma

``--shift DS`` moves the liquid particles by a Fickian shift δr = −D_s h² ∇C after each drift (Lind et al. 2012;
capped at ``--shift-cap`` L0, velocities unchanged or, with ``--taylor``, corrected by (δr·∇)v); ``--tvf PB_OVER_B``
advects them with Adami et al. (2013)'s transport velocity of a background pressure p_b = PB_OVER_B × B
(:class:`ShiftedKDK`; in the drops the shift leaves the surface layer alone). Every box run also prints the
forced mode of the particles' displacement, which a shift decouples from the velocity mode. ``--release T``
switches the forcing off at T (s), a stress-relaxation run::

    python benchmarks/liquid_levers.py "" --stresses 5,20,80 --shift 0.5
    python benchmarks/liquid_levers.py "" --stresses 20 --tvf 5 --release 2e-3
"""
from __future__ import annotations

import argparse
import json
import os
import time

import math

import numpy as np

from scipy.spatial import cKDTree

from sphlab.boundaries import Periodic
from sphlab.studies.calibrate import DROPLET_PRESET
from sphlab.errors import ParameterError
from sphlab.forces.base import PairForce
from sphlab.forces.kolmogorov import KolmogorovForcing
from sphlab.forces.pairwise import PairwiseForce, quartic_profile
from sphlab.measure.surface import LIQUID_PAIR_GAP
from sphlab.integrators import LeapfrogKDK
from sphlab.kernels import make_kernel
from sphlab.observers import Observer
from sphlab.particles import Particles, jitter
from sphlab.studies.rheology import flow_state, is_flowing
from sphlab.scenes import get_scene
from sphlab.scenes.base import Param
from sphlab.scenes.params import make_eos
from sphlab.scenes.kolmogorov import Kolmogorov
from sphlab.solver import DivergenceCheck, Solver
from sphlab.validation import split_list


class CoreCosineForce(PairForce):
    """Tartakovsky–Meakin cosine pair force with a repulsive core (tutorial 06), between liquid particles.

    ``F_ij = [s cos(1.5π r/h_tm) + s_core max(0, 1 − r/r_core)²] x_ij/r`` for r ≤ h_tm; s, s_core in N/m
    (2D: per unit depth), h_tm, r_core in m.
    """

    groups = ("ff",)
    along = ("x",)

    def __init__(self, s: float, h_tm: float, s_core: float, r_core: float) -> None:
        self.s, self.h_tm, self.s_core, self.r_core = s, h_tm, s_core, r_core

    def cutoff(self, kernel) -> float:
        return self.h_tm * (1 + 1e-12)     # pairs at exactly r = h_tm count too

    @staticmethod
    def pair(m_i, r, s, h_tm, s_core, r_core):
        core = s_core * np.maximum(0.0, 1.0 - r / r_core) ** 2
        return (s * np.cos(1.5 * np.pi * r / h_tm) + core) / (r * m_i)


def parse_cosine(spec: str) -> tuple[float, float, float, float]:
    """``"s,h_tm/L0,s_core,r_core/L0"`` (N/m, L0, N/m, L0) as four floats; a ParameterError otherwise."""
    try:
        vals = tuple(float(v) for v in split_list(spec))
    except ValueError:
        vals = ()
    if len(vals) != 4 or not all(math.isfinite(v) for v in vals) or vals[0] < 0 or vals[2] < 0 \
            or vals[1] <= 0 or vals[3] <= 0:
        raise ParameterError(f"--cosine must be four numbers s,h_tm_over_L0,s_core,r_core_over_L0 (s, s_core >= 0 "
                             f"N/m; h_tm/L0, r_core/L0 > 0), got {spec!r}")
    return vals


class PolynomialForce(PairForce):
    """Whebell et al. (2025)'s quartic pair-force profile with an optional core, between liquid particles (2D: per unit
    depth); the package's :class:`~sphlab.forces.pairwise.QuarticPairForce` is the same profile in α units.

    ``F_ij = [s P(r/H) + s_core max(0, 1 − r/r_core)²] x_ij/r`` for r < H (positive: repulsive), with
    ``P(q) = (1 − q)² (1 + 2q − (1 + 2q0) q²/q0²)``: the quartic with P(0) = 1, P'(0) = P(1) = P'(1) = 0 and its one
    zero inside the range at q0 = r0/H (repulsive below r0, attractive above). The authors' fluid–fluid profile is
    q0 = 1.1/4 (``1 − 23.5q² + 43q³ − 20.5q⁴``, range H = the Wendland support 4Δx); their fluid–solid one q0 = 1/2.
    The optional core is the cosine rows' (tutorial 06), not the authors'. s, s_core in N/m; H, r0, r_core in m.
    """

    groups = ("ff",)
    along = ("x",)

    def __init__(self, s: float, H: float, r0: float, s_core: float = 0.0, r_core: float | None = None) -> None:
        if not 0 < r0 < H:
            raise ParameterError(f"the zero crossing r0 must lie in (0, H) = (0, {H:g}) m, got {r0:g} m")
        self.s, self.H = s, H
        self.k = (1.0 + 2.0 * r0 / H) * (H / r0) ** 2          # the q² coefficient of the second factor
        self.s_core, self.r_core = s_core, (r0 if r_core is None else r_core)

    def cutoff(self, kernel) -> float:
        return max(self.H, self.r_core)

    profile = staticmethod(quartic_profile)

    @staticmethod
    def pair(m_i, r, s, H, k, s_core, r_core):
        core = s_core * np.maximum(0.0, 1.0 - r / r_core) ** 2
        return (s * quartic_profile(r / H, k) + core) / (r * m_i)

    def gamma_continuum(self, L0: float) -> float:
        """γ (N/m) of a flat surface of the uniform 2D liquid (number density 1/L0², g = 1): −(n²/3) ∫ r³ F dr."""
        q = np.linspace(0.0, 1.0, 20001)
        integral = np.trapezoid(q ** 3 * self.profile(q, self.k), q) * self.s * self.H ** 4
        rc = np.linspace(0.0, self.r_core, 20001)
        integral += np.trapezoid(rc ** 3 * self.s_core * (1.0 - rc / self.r_core) ** 2, rc)
        return -integral / (3.0 * L0 ** 4)


def parse_poly(spec: str) -> tuple[float, float, float, float, float]:
    """``"s,H/L0[,r0/L0[,s_core,r_core/L0]]"`` (N/m, L0, L0, N/m, L0; r0 = 1.1 L0, no core by default) as five
    floats; a ParameterError otherwise."""
    try:
        vals = tuple(float(v) for v in split_list(spec))
    except ValueError:
        vals = ()
    if len(vals) == 2:
        vals = (*vals, 1.1)
    if len(vals) == 3:
        vals = (*vals, 0.0, 1.0)
    if len(vals) != 5 or not all(math.isfinite(v) for v in vals) or vals[0] < 0 or not 0 < vals[2] < vals[1] \
            or vals[3] < 0 or vals[4] <= 0:
        raise ParameterError(f"--poly must be s,H_over_L0[,r0_over_L0[,s_core,r_core_over_L0]] (s, s_core >= 0 N/m; "
                             f"0 < r0/L0 < H/L0, r0 = 1.1 by default; r_core/L0 > 0), got {spec!r}")
    return vals


def custom_force(cosine: tuple | None, poly: tuple | None):
    """The pair force replacing Eq. 13, as a function of L0 (m): a :class:`CoreCosineForce` of :func:`parse_cosine`'s
    numbers, a :class:`PolynomialForce` of :func:`parse_poly`'s, or None (Eq. 13 stays)."""
    if cosine is not None:
        s, h_tm, s_core, r_core = cosine
        return lambda L0: CoreCosineForce(s, h_tm * L0, s_core, r_core * L0)
    if poly is not None:
        s, H, r0, s_core, r_core = poly
        return lambda L0: PolynomialForce(s, H * L0, r0 * L0, s_core, r_core * L0)
    return None


class CustomPair:
    """Scene mixin: the scene's :class:`PairwiseForce` replaced by ``custom(L0)`` (:func:`custom_force`'s function,
    set on the instance) where that is not None."""

    custom = None

    def forces(self) -> list:
        out = super().forces()
        if self.custom is None:
            return out
        force = self.custom(self.p.L0)
        return [force if isinstance(f, PairwiseForce) else f for f in out]


def bond_order(x: np.ndarray, L: float) -> dict:
    """Bond-orientational order of 2D positions ``x`` (m) in a periodic square box of side ``L`` (m).

    ``psi4`` / ``psi6``: the mean over the particles of |(1/m) Σ exp(i m θ)| over each one's m nearest neighbours
    (1 on a square / hexagonal lattice, ≈ 0.4 in the liquid without the pair force); ``psi4_global``: |mean of the
    particles' ψ4| (1 for one square crystal spanning the box).
    """
    idx = cKDTree(x, boxsize=L).query(x, k=7)[1]
    out = {}
    for m in (4, 6):
        v = x[idx[:, 1:m + 1]] - x[:, None, :]
        v -= L * np.round(v / L)
        psi = np.exp(1j * m * np.arctan2(v[..., 1], v[..., 0])).mean(axis=1)
        out[f"psi{m}"] = float(np.abs(psi).mean())
        out[f"psi{m}_global"] = float(np.abs(psi.mean()))
    return out


def _gradient_sum(pg, w_i: np.ndarray, w_j: np.ndarray, n: int) -> np.ndarray:
    """``Σ_j w ∇_i W_ij`` per particle, shape (n, d), from a half pair list ``pg`` (each pair once, i < j): a pair
    adds ``w_i ∇_i W_ij`` to i and ``w_j ∇_j W_ji = −w_j ∇_i W_ij`` to j (``w_i``, ``w_j`` per pair)."""
    g = pg.gradW
    out = np.empty((n, g.shape[1]))
    for k in range(g.shape[1]):
        out[:, k] = (np.bincount(pg.i, weights=w_i * g[:, k], minlength=n)
                     - np.bincount(pg.j, weights=w_j * g[:, k], minlength=n))
    return out


def concentration_gradient(pg, volume: np.ndarray, n: int) -> np.ndarray:
    """``∇C_i = Σ_j V_j ∇_i W_ij`` (1/m), shape (n, d), from a half pair list ``pg``.

    ``volume``: V = m/ρ per particle (m², per unit depth in 2D). On a uniform lattice it vanishes by symmetry;
    it points up the concentration gradient (towards crowded neighbours).
    """
    return _gradient_sum(pg, volume[pg.j], volume[pg.i], n)


def background_acceleration(pg, mass: np.ndarray, volume: np.ndarray, p_b: float, n: int) -> np.ndarray:
    """Adami et al. (2013)'s background-pressure acceleration ``−(p_b/m_i) Σ_j (V_i² + V_j²) ∇_i W_ij`` (m/s²)."""
    w = volume[pg.i] ** 2 + volume[pg.j] ** 2
    return -p_b / mass[:n, None] * _gradient_sum(pg, w, w, n)


def velocity_gradient_along(pg, volume: np.ndarray, v: np.ndarray, dr: np.ndarray, n: int) -> np.ndarray:
    """The Taylor correction ``(δr_i·∇)v_i = Σ_j V_j (v_j − v_i)(δr_i·∇_i W_ij)`` (m/s) of a shift ``dr`` (m)."""
    g = pg.gradW
    i, j = pg.i, pg.j
    dvij = v[j] - v[i]
    di = np.einsum("pk,pk->p", dr[i], g)            # δr_i·∇_i W_ij
    dj = -np.einsum("pk,pk->p", dr[j], g)           # δr_j·∇_j W_ji, ∇_j W_ji = −∇_i W_ij
    out = np.empty((n, v.shape[1]))
    for k in range(v.shape[1]):
        out[:, k] = (np.bincount(i, weights=volume[j] * dvij[:, k] * di, minlength=n)
                     + np.bincount(j, weights=-volume[i] * dvij[:, k] * dj, minlength=n))
    return out


def cap_shift(dr: np.ndarray, cap: float) -> np.ndarray:
    """``dr`` (m) with each row's length limited to ``cap`` (m), its direction kept."""
    size = np.linalg.norm(dr, axis=1)
    scale = np.minimum(1.0, cap / np.maximum(size, 1e-300))
    return dr * scale[:, None]


def truncated_support(pg, volume: np.ndarray, n: int, threshold: float) -> np.ndarray:
    """Particles whose kernel sum Σ_j V_j W_ij (self included) is below ``threshold`` (a truncated support).

    ``volume``: nominal volumes (m/ρ0, m²): with m/ρ of the summation density the sum stays ≈ 1 up to the surface.
    """
    s = volume[:n] * pg.kernel.value(0.0) + np.bincount(pg.i, weights=volume[pg.j] * pg.W, minlength=n) \
        + np.bincount(pg.j, weights=volume[pg.i] * pg.W, minlength=n)
    return s < threshold


class ShiftedKDK(LeapfrogKDK):
    """Leapfrog KDK with a Fickian particle shift (Lind et al. 2012) and/or a transport velocity (Adami et al. 2013).

    Each step: ``v½ = v + dt/2 a``; on the geometry of ``x_n`` (the last evaluation's pair list) ∇C and the
    background-pressure acceleration ``a_b``; ``x_{n+1} = x_n + dt ṽ`` with ``ṽ = v½ + dt/2 a_b`` (Adami's form,
    without his ``A = ρ v(ṽ − v)`` stress term); then the shift ``δr = −D_s h² ∇C``, each ``|δr|`` capped at
    ``cap`` (m), added to ``x_{n+1}``; the forces are evaluated there and ``v_{n+1} = v½ + dt/2 a_{n+1}``.
    Velocities are unchanged by the shift, or, with ``taylor``, corrected by ``(δr·∇)v``. With ``surface`` a
    particle whose kernel sum ``Σ (m_j/ρ0) W_ij`` is below ``surface_threshold`` (a truncated support: the free
    surface) is not shifted, so the shift never pushes the surface outwards.

    Parameters
    ----------
    ds : float
        D_s, dimensionless, per step (0: no shift).
    h : float
        Smoothing length (m).
    cap : float
        Largest shift per particle and step (m).
    p_b : float
        Background pressure (Pa) of the transport velocity (0: none).
    taylor : bool
        Correct the velocities by ``(δr·∇)v``.
    surface : bool
        Leave particles with a truncated kernel support unshifted (a free surface).
    surface_threshold : float
        The kernel sum below which a support counts as truncated (1 in the bulk).
    """

    name = "kdk-shift"

    def __init__(self, ds: float, h: float, cap: float, p_b: float = 0.0, taylor: bool = False,
                 surface: bool = False, surface_threshold: float = 0.9) -> None:
        self.ds, self.h, self.cap, self.p_b, self.taylor = ds, h, cap, p_b, taylor
        self.surface, self.surface_threshold = surface, surface_threshold
        self.max_shift = 0.0          # largest |δr| of the run (m)
        self.max_tvf = 0.0            # largest |dt²/2 a_b| of the run (m)

    def step(self, system, dt):
        P, nf = system.particles, system.n_fluid
        f = slice(0, nf)
        P.v[f] += 0.5 * dt * system.acc[f]
        evolves = system.drho is not None
        if evolves:
            P.rho[f] += 0.5 * dt * system.density_rate()[f]
        pg = system.ctx.group("ff")                      # the pair geometry of x_n
        volume = P.m / P.rho
        dr = None
        if self.ds > 0:
            dr = cap_shift(-self.ds * self.h ** 2 * concentration_gradient(pg, volume, P.n)[f], self.cap)
            if self.surface:
                # nominal volumes m/ρ0: with m/ρ (summation density) the kernel sum is ≈ 1 up to the surface
                dr[truncated_support(pg, P.m / system.eos.rho0, nf, self.surface_threshold)[:nf]] = 0.0
        x_step = dt * P.v[f]
        if self.p_b > 0:
            tvf = 0.5 * dt * dt * background_acceleration(pg, P.m, volume, self.p_b, P.n)[f]
            self.max_tvf = max(self.max_tvf, float(np.linalg.norm(tvf, axis=1).max()))
            x_step += tvf
        if dr is not None:
            self.max_shift = max(self.max_shift, float(np.linalg.norm(dr, axis=1).max()))
            if self.taylor:
                P.v[f] += velocity_gradient_along(pg, volume, P.v, np.vstack([dr, np.zeros((P.n - nf, dr.shape[1]))]),
                                                  P.n)[f]
            x_step += dr
        P.x[f] += x_step
        system.advance_solids(system.t, system.t + dt)
        system.t += dt
        system.acc, system.drho = system.derivatives(rho_kick=0.5 * dt if evolves else 0.0)
        P.v[f] += 0.5 * dt * system.acc[f]


class Shifting:
    """Scene mixin: the solver's integrator replaced by :class:`ShiftedKDK` where ``shift`` (a dict of its
    keyword arguments besides ``h``, set on the instance) is not None; ``release`` (s, set on the instance) switches
    the Kolmogorov forcing off from that time on (a stress-relaxation run).

    Both act through :meth:`observers`, which a scene's ``run`` calls on the built solver before stepping (the
    scenes here define their own ``build``).
    """

    shift: dict | None = None
    release: float | None = None

    def observers(self, solver):
        if self.shift is not None:
            solver.integrator = ShiftedKDK(h=self.p.h_factor * self.p.L0, **self.shift)
        obs = list(super().observers(solver))
        if self.release is not None:
            def release(s, t=self.release):
                if s.t >= t:
                    for force in s.forces:
                        if isinstance(force, KolmogorovForcing):
                            force.amplitude = 0.0
            obs.insert(0, release)
        return obs


class DisplacementRecorder(Observer):
    """The forced mode of the particles' displacement, ``X_pos = 2⟨Δx sin(k y0)⟩`` (m), every ``every`` steps.

    ``Δx`` is each particle's unwrapped displacement from its start, ``y0`` its start height. Without a shift it
    follows ``X = ∫ U dt`` of the velocity mode; a shift moves the particles without changing their
    velocities, and only this mode says whether the material moved.
    """

    def __init__(self, k: float, every: int) -> None:
        super().__init__(every=every)
        self.k = k
        self.samples: list[tuple[float, float]] = []
        self._x = self._y0 = self._d = None

    def __call__(self, solver):
        x = solver.particles.x[:solver.n_fluid]
        if self._x is None:
            self._x, self._y0, self._d = x.copy(), x[:, 1].copy(), np.zeros_like(x)
        step = x - self._x
        solver.domain.minimum_image(step)
        self._d += step
        self._x = x.copy()
        self.samples.append((float(solver.t), float(2.0 * np.mean(self._d[:, 0] * np.sin(self.k * self._y0)))))


def displacement_flow(samples, start: float, stress: float, k: float, u_newtonian: float) -> dict:
    """The flow read from the displacement mode over the window ``t >= start`` (s): its mean strain, the mode's
    rate over the window and its thirds (m/s; a straight-line fit each), over ``u_newtonian``, and τ0/strain (Pa)."""
    t, X = (np.array(v) for v in zip(*[q for q in samples if q[0] >= start * (1 - 1e-12)]))
    third = max(2, t.size // 3)
    rate = float(np.polyfit(t, X, 1)[0])
    early, late = (float(np.polyfit(t[sl], X[sl], 1)[0]) for sl in (slice(0, third), slice(-third, None)))
    strain = float(k * X.mean())
    return {"strain_pos": strain, "U_pos": rate, "U_pos_early": early, "U_pos_late": late,
            "U_pos_over_newtonian": rate / u_newtonian, "G_pos": stress / strain if strain > 0 else float("nan"),
            "strain_pos_end": float(k * X[-1])}


class DenseKolmogorov(Shifting, CustomPair, Kolmogorov):
    """The ``kolmogorov`` box filled at a density ``density_ratio``·ρ0 (particle mass ρ0 L0² kept).

    A pair force whose lattice virial is attractive holds a drop's bulk above ρ0 (the EOS balances it); the
    plain box, filled at ρ0, holds that liquid under the pair force's tension instead. This box starts at the
    drop's bulk density: nx·ny ≈ density_ratio·n² particles in the same n L0 box (the density it runs at is
    ``dense_ratio``).
    """

    name = "kolmogorov_dense"
    params = (*Kolmogorov.params,
              Param("density_ratio", 1.0, "", "fill density / rho0 (the drop's bulk density)", lo=0.5, hi=2.0))

    @property
    def grid(self) -> tuple[int, int]:
        """Particles along x and y: a near-square pair whose count is close to density_ratio·n² (the count's
        relative error and a tenth of the aspect's are traded; the ±jitter start hides what anisotropy is left)."""
        n, target = self.p.n, self.p.density_ratio * self.p.n ** 2
        side = n * math.sqrt(self.p.density_ratio)
        pairs = [(nx, max(1, round(target / nx))) for nx in range(max(1, int(side) - 1), int(math.ceil(side)) + 2)]
        return min(pairs, key=lambda g: abs(g[0] * g[1] - target) / target + 0.1 * abs(g[0] / g[1] - 1.0))

    @property
    def dense_ratio(self) -> float:
        """The fill density / ρ0 the box runs at (the lattice rounds ``density_ratio``)."""
        nx, ny = self.grid
        return nx * ny / self.p.n ** 2

    def observers(self, solver):
        self.displacement = DisplacementRecorder(self.k, self.p.sample_every)
        return [*super().observers(solver), self.displacement]

    def build(self) -> Solver:
        p = self.p
        L = self.side
        nx, ny = self.grid
        gx, gy = np.meshgrid((np.arange(nx) + 0.5) * L / nx, (np.arange(ny) + 0.5) * L / ny, indexing="ij")
        x = np.column_stack([gx.ravel(), gy.ravel()])
        dx = L / math.sqrt(nx * ny)
        kernel = make_kernel(p.kernel, self.h, 2)
        if p.jitter > 0:
            x = jitter(x, p.jitter * dx, self.rng(), min_gap=p.jitter_gap * dx, boxsize=L)
        fluid = Particles.create(x, mass=p.rho0 * p.L0 ** 2, rho0=p.rho0)
        return Solver(fluid, kernel, self.with_added_forces(self.forces()), make_eos(p),
                      boundaries=[Periodic(0, 0.0, L), Periodic(1, 0.0, L)], density="summation",
                      timestep=self.timestep(), checks=DivergenceCheck(rho_ratio=(0.5, 2.0), max_mach=1.0),
                      name=self.name)


class CustomDroplet(Shifting, CustomPair, get_scene("droplet")):
    """The ``droplet`` scene, its pair force replaceable by :class:`CustomPair`."""


BOX = dict(n=24, t_end=4e-3, measure_start=2e-3)
#: the droplet scene's share of a configuration (the kolmogorov box's physical viscosity has no droplet twin)
DROPLET_KEYS = ("c0", "pair_D", "pair_C_over_D", "pair_k1", "pair_k2", "jitter", "jitter_gap", "wetting_model",
                "chi", "av_alpha", "alpha1", "seed", "h_factor", "kernel", "L0", "thermal_speed", "eos")


def parse(cfg: str) -> dict:
    """``"c0=20,pair_D=0.0025"`` as typed kolmogorov parameters (plus the dense box's ``density_ratio``)."""
    return DenseKolmogorov.parse_assignments(split_list(cfg))


def strength(p: dict) -> float:
    """Λ = α1·D/(m0·c0²) of the resolved kolmogorov parameters (dimensionless)."""
    q = DenseKolmogorov(**p).p
    return q.alpha1 * q.pair_D / (q.rho0 * q.L0 ** 2 * q.c0 ** 2)


def rheometer(p: dict, stress: float, custom=None, shift: dict | None = None,
              release: float | None = None) -> dict:
    """One Kolmogorov run of configuration ``p`` at amplitude ``stress`` (Pa), with its ``flows`` verdict.

    ``custom``: :func:`custom_force`'s function of L0, to run a :class:`CoreCosineForce` or a
    :class:`PolynomialForce` in place of Eq. 13.
    ``shift``: :class:`ShiftedKDK`'s keyword arguments (besides ``h``), to shift the particles / advect them with
    a transport velocity. ``release`` (s): switch the forcing off then (stress relaxation); the result adds the
    strain amplitude k X at the release and at the end (``strain_release``, ``strain_end``) and the mode U there.
    """
    scene = DenseKolmogorov(**{**BOX, **p, "stress": stress})
    scene.custom = custom
    scene.shift = shift
    scene.release = release
    res = scene.run()
    m = dict(res.measured)
    m["flows"] = is_flowing(m)
    m["flow_state"] = flow_state(m)
    m["density_ratio"] = scene.dense_ratio
    # the drops' pairing check, on the periodic box at t_end: a paired-up box is no test of the liquid
    L = scene.side
    x = np.mod(scene.solver.particles.x[:scene.solver.n_fluid], L)
    nn = cKDTree(x, boxsize=L).query(x, k=2)[0][:, 1] / scene.p.L0
    m.update(box_nn_median_L0=float(np.median(nn)), box_nn_min_L0=float(nn.min()),
             box_paired_share=float(np.mean(nn < LIQUID_PAIR_GAP)), **bond_order(x, L))
    if stress > 0:
        m.update(displacement_flow(scene.displacement.samples, scene.p.measure_start, stress, scene.k,
                                   m["U_newtonian"]))
    integ = scene.solver.integrator
    if isinstance(integ, ShiftedKDK):
        m["max_shift_L0"] = integ.max_shift / scene.p.L0
        m["max_tvf_L0"] = integ.max_tvf / scene.p.L0
    if release is not None:
        S = scene.recorder.samples
        at = min(S, key=lambda q: abs(q["t"] - release))
        k = scene.k
        D = scene.displacement.samples
        at_pos = min(D, key=lambda q: abs(q[0] - release))
        m.update(strain_release=k * at["X"], strain_end=k * S[-1]["X"], U_release=at["U"], U_end=S[-1]["U"],
                 strain_min_after=min(k * q["X"] for q in S if q["t"] >= release),
                 strain_pos_release=k * at_pos[1], strain_pos_final=k * D[-1][1],
                 relaxation=[(q["t"], k * q["X"], q["U"]) for q in S if q["t"] >= release],
                 relaxation_pos=[(t, k * X) for t, X in D if t >= release])
    return m


def droplet_gamma(p: dict, side: float | None = None, extra: dict | None = None,
                  custom=None, shift: dict | None = None) -> dict:
    """The droplet protocol's γ (N/m), bulk density / ρ0, pressures (Pa) and liquid check of configuration ``p``.

    Optionally a circle of another ``side`` (m).

    ``extra``: droplet-only parameters (e.g. ``bulk_depth``, in h) that win over the protocol's.
    ``custom``: as in :func:`rheometer`; the bulk pressure is then the mechanical one (every pair force's
    virial: the ``eos`` method reads only Eq. 13's), unless ``extra`` sets ``pressure``.
    ``shift``: as in :func:`rheometer`, with particles of a truncated kernel support (the surface) left unshifted.
    """
    drop = {**DROPLET_PRESET, **({"pressure": "mechanical"} if custom else {}),
            **{k: v for k, v in p.items() if k in DROPLET_KEYS}, **(extra or {})}
    if side is not None:
        drop["side"] = side
    scene = CustomDroplet(**{k: v for k, v in drop.items() if k != "density_ratio"})
    scene.custom = custom
    scene.shift = None if shift is None else {**shift, "surface": True}
    m = scene.run().measured
    solver = scene.solver
    x = solver.particles.x[:solver.n_fluid]
    # pairing check: particles of a pair force without enough short-range repulsion collapse onto each other
    r = np.hypot(*(x - x.mean(axis=0)).T)
    inner = x[r < 0.5 * r.max()]
    nn = cKDTree(inner).query(inner, k=2)[0][:, 1] / scene.p.L0
    return {"gamma": float(m["gamma"]), "bulk_density_ratio": float(m["bulk_density"]) / scene.p.rho0,
            "nn_median_L0": float(np.median(nn)), "nn_min_L0": float(nn.min()),
            "pressure": float(m["pressure"]), "radius": float(m["radius"]),
            "liquid": m.get("liquid"), "paired_share": m.get("paired_share")}


def _positive(x) -> float:
    """``x`` where it is a positive number, NaN otherwise (a box that rings has no shear modulus)."""
    return x if x is not None and x > 0 else float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="+", help='comma-separated NAME=VALUE lists; "" is the standard model')
    ap.add_argument("--stresses", default="5,20", help="shear-stress amplitudes (Pa), comma-separated")
    ap.add_argument("--gamma", action="store_true", help="also measure γ (at the configuration's alpha1, default "
                    "5.42e-4 J) on the shipped droplet protocol")
    ap.add_argument("--sides", default="", help="droplet sides (m) for γ, comma-separated (with --gamma: besides "
                    "the protocol's 1.325e-3 m)")
    ap.add_argument("--drop", default="", help="droplet-only NAME=VALUE assignments for every γ run, comma-separated "
                    "(e.g. bulk_depth=4.9: the bulk read 19.5 L0 deep at h_factor = 4)")
    ap.add_argument("--cosine", default="", metavar="S,HTM,SCORE,RCORE",
                    help="replace Eq. 13's pair force in the box and the drops by the cosine force with a repulsive "
                    "core (CoreCosineForce): strength s (N/m), range h_tm / L0, core strength s_core (N/m), core "
                    "radius r_core / L0, e.g. 5e-4,9,0.05,1.3; alpha1 and the pair_* parameters then do nothing, "
                    "and the drops' bulk pressure is the mechanical one")
    ap.add_argument("--poly", default="", metavar="S,H[,R0[,SCORE,RCORE]]",
                    help="replace Eq. 13's pair force in the box and the drops by Whebell et al. (2025)'s quartic "
                    "profile (PolynomialForce): strength s (N/m), range H / L0, zero crossing r0 / L0 (default 1.1: "
                    "the authors' fluid-fluid profile at H = 4), optionally the cosine rows' repulsive core s_core "
                    "(N/m), r_core / L0; e.g. 0.02,4 or 0.02,4,1.1,0.05,1.3; as --cosine otherwise")
    ap.add_argument("--shift", type=float, default=0.0, metavar="DS",
                    help="Fickian particle shift dr = -DS h^2 grad C after each drift (Lind et al. 2012), DS "
                    "dimensionless per step (0.01-0.5), |dr| capped at --shift-cap; velocities unchanged unless --taylor")
    ap.add_argument("--shift-cap", type=float, default=0.1, metavar="CAP", help="largest shift per step, in L0")
    ap.add_argument("--taylor", action="store_true", help="correct the shifted velocities by (dr . grad) v")
    ap.add_argument("--tvf", type=float, default=0.0, metavar="PB_OVER_B",
                    help="transport velocity (Adami et al. 2013): advect with v + dt/2 a_b, a_b the acceleration "
                    "of a background pressure p_b = PB_OVER_B x the EOS's B = rho0 c0^2 / chi")
    ap.add_argument("--release", type=float, default=None, metavar="T",
                    help="switch the forcing off at T (s) and report the strain k X then and at t_end (stress "
                    "relaxation: an elastic solid springs back, a liquid keeps its strain)")
    ap.add_argument("--out", help="directory for one JSON per configuration")
    args = ap.parse_args(argv)
    try:
        cosine = parse_cosine(args.cosine) if args.cosine else None
        poly = parse_poly(args.poly) if args.poly else None
    except ParameterError as exc:
        ap.error(str(exc))
    if cosine and poly:
        ap.error("--cosine and --poly each replace Eq. 13's pair force: give one of them")
    custom = custom_force(cosine, poly)
    if not 0 <= args.shift <= 1:
        ap.error(f"--shift must be in [0, 1] (D_s, dimensionless per step), got {args.shift:g}")
    if not 0 < args.shift_cap <= 1:
        ap.error(f"--shift-cap must be in (0, 1] (L0), got {args.shift_cap:g}")
    if not 0 <= args.tvf <= 100:
        ap.error(f"--tvf must be in [0, 100] (p_b / B), got {args.tvf:g}")
    if args.release is not None and not args.release > 0:
        ap.error(f"--release must be > 0 s, got {args.release:g}")
    stresses = [float(s) for s in split_list(args.stresses)] if args.stresses else []
    sides = [float(s) for s in split_list(args.sides)] if args.sides else []
    extra = get_scene("droplet").parse_assignments(split_list(args.drop)) if args.drop else {}
    force = (f"cosine s = {cosine[0]:g} N/m, h_tm = {cosine[1]:g} L0, s_core = {cosine[2]:g} N/m, "
             f"r_core = {cosine[3]:g} L0" if cosine else
             f"polynomial s = {poly[0]:g} N/m, H = {poly[1]:g} L0, r0 = {poly[2]:g} L0"
             + (f", s_core = {poly[3]:g} N/m, r_core = {poly[4]:g} L0" if poly[3] else "") if poly else None)
    if force:
        print(f"pair force: {force} (Lambda: Eq. 13's, not defined)")
    if poly:
        L0 = DenseKolmogorov().p.L0
        print(f"polynomial force: continuum gamma of a flat surface at 1/L0^2 (g = 1) "
              f"{custom(L0).gamma_continuum(L0):.4f} N/m, L0 = {L0:g} m")
    print(f"{'configuration':36s} {'Lambda':>8s} {'rho/rho0':>8s} {'tau0 (Pa)':>9s} {'flows':>5s} {'U/U_N':>7s} "
          f"{'late/early':>10s} {'eta_app (Pa s)':>14s} {'G_app (Pa)':>10s} {'s':>5s}")
    for cfg in args.configs:
        p = parse(cfg)
        lam = float("nan") if custom else strength(p)
        q = DenseKolmogorov(**p).p
        alpha1 = q.alpha1
        shift = None
        if args.shift or args.tvf:
            p_b = args.tvf * q.rho0 * q.c0 ** 2 / q.chi
            shift = {"ds": args.shift, "cap": args.shift_cap * q.L0, "p_b": p_b, "taylor": args.taylor}
            print(f"shift D_s = {args.shift:g} (cap {args.shift_cap:g} L0, velocities "
                  f"{'Taylor-corrected' if args.taylor else 'unchanged'}); transport velocity p_b = {p_b:g} Pa "
                  f"({args.tvf:g} B)", flush=True)
        label = cfg or "(standard)"
        cause = force or f"alpha1 = {alpha1:g} J"
        row = {"config": cfg, "cosine": args.cosine, "poly": args.poly, "Lambda": lam, "shift": args.shift,
               "taylor": args.taylor,
               "tvf": args.tvf, "release": args.release, "runs": []}
        for s in stresses:
            t0 = time.perf_counter()
            m = rheometer(p, s, custom, shift, args.release)
            row["runs"].append({k: m[k] for k in ("stress", "flows", "U", "U_early", "U_late", "U_over_newtonian",
                                                   "eta_apparent", "G_apparent", "eta_expected", "shear_rate",
                                                   "density_ratio", "p_eos_mean", "max_shift_L0", "max_tvf_L0",
                                                   "strain_release", "strain_end", "strain_min_after", "U_release",
                                                   "U_end", "relaxation", "strain_pos", "U_pos", "U_pos_early",
                                                   "U_pos_late", "U_pos_over_newtonian", "G_pos", "strain_pos_end",
                                                   "box_nn_median_L0", "box_nn_min_L0", "box_paired_share", "psi4", "psi4_global",
                                                   "psi6", "psi6_global",
                                                   "strain_pos_release", "strain_pos_final", "relaxation_pos")
                                if k in m})
            late = m["U_late"] / m["U_early"] if m.get("U_early") else float("nan")
            print(f"{label:36s} {lam:8.4f} {m['density_ratio']:8.4f} {s:9.3g} "
                  f"{'yes' if m['flows'] else 'no':>5s} {m['U_over_newtonian']:7.3f} {late:10.3f} "
                  f"{_positive(m['eta_apparent']):14.4g} {_positive(m['G_apparent']):10.4g} "
                  f"{time.perf_counter() - t0:5.0f}", flush=True)
            if "U_pos" in m:
                lp = m["U_pos_late"] / m["U_pos_early"] if m["U_pos_early"] else float("nan")
                print(f"{'':36s} displacement mode: rate/U_N {m['U_pos_over_newtonian']:.3f}, late/early {lp:.3f}, "
                      f"strain {m['strain_pos']:.4f} (end {m['strain_pos_end']:.4f}), tau0/strain "
                      f"{m['G_pos']:.4g} Pa", flush=True)
            print(f"{'':36s} box at t_end: nearest neighbour median {m['box_nn_median_L0']:.3f} L0, min "
                  f"{m['box_nn_min_L0']:.3f} L0, paired share {m['box_paired_share']:.4f} (closer than "
                  f"{LIQUID_PAIR_GAP:g} L0); bond order psi4 {m['psi4']:.3f} (global {m['psi4_global']:.3f}), "
                  f"psi6 {m['psi6']:.3f}", flush=True)
            if shift:
                print(f"{'':36s} largest shift per step {m['max_shift_L0']:.4f} L0, transport offset per step "
                      f"{m['max_tvf_L0']:.4f} L0", flush=True)
            if args.release is not None:
                print(f"{'':36s} released at {args.release * 1e3:g} ms: strain k X {m['strain_release']:.4f} -> "
                      f"{m['strain_end']:.4f} at t_end (min {m['strain_min_after']:.4f}); U {m['U_release']:.3e} -> "
                      f"{m['U_end']:.3e} m/s; displacement strain {m['strain_pos_release']:.4f} -> "
                      f"{m['strain_pos_final']:.4f}", flush=True)
        if args.gamma or sides:
            t0 = time.perf_counter()
            row.update(drop=args.drop)
            drops = ([None] if args.gamma else []) + sides
            row["gamma_sides"] = {}
            for sd in drops:
                g = droplet_gamma(p, sd, extra, custom, shift)
                if sd is None:
                    row.update(gamma=g["gamma"], drop_bulk_density_ratio=g["bulk_density_ratio"], radius=g["radius"],
                               nn_median_L0=g["nn_median_L0"], nn_min_L0=g["nn_min_L0"], liquid=g["liquid"],
                               paired_share=g["paired_share"])
                else:
                    row["gamma_sides"][str(sd)] = g
                paired = "n/a" if g["paired_share"] is None else f"{g['paired_share']:.4f}"
                print(f"{label:36s} gamma({cause}) = {g['gamma']:.4f} N/m (side "
                      f"{DROPLET_PRESET['side'] if sd is None else sd:g} m, R {g['radius'] * 1e3:.4f} mm, bulk "
                      f"{g['bulk_density_ratio']:.4f} rho0, dP = gamma/R = {g['gamma'] / g['radius']:.1f} Pa; liquid "
                      f"{g['liquid']}, paired share {paired}; nearest neighbour in the inner half: median "
                      f"{g['nn_median_L0']:.3f} L0, min {g['nn_min_L0']:.3f} L0)", flush=True)
            print(f"{'':36s} [{time.perf_counter() - t0:.0f} s]", flush=True)
        if args.out:
            os.makedirs(args.out, exist_ok=True)
            name = (cfg or "standard").replace(",", "_").replace("=", "-")
            if cosine:
                name += "_cosine-" + args.cosine.replace(",", "_")
            if poly:
                name += "_poly-" + args.poly.replace(",", "_")
            if shift:
                name += f"_shift-{args.shift:g}{'_taylor' if args.taylor else ''}_tvf-{args.tvf:g}"
            if args.release is not None:
                name += f"_release-{args.release:g}"
            with open(os.path.join(args.out, f"{name}.json"), "w") as fh:
                json.dump(row, fh, indent=1, default=float)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
