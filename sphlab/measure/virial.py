"""Mechanical (virial) pressure of a region from every liquid–liquid pair force of a solver.

The pressure a wall or a Young–Laplace balance feels is the momentum flux
through a surface (Irving & Kirkwood 1950). Averaged over a region of volume V
(area in 2D) holding particles of mass m_i and velocity v_i it is ::

    P = [Σ_i m_i |v_i − v̄|² + Σ_{i<j} r_ij·F_ij] / (d V)

with F_ij the total force of j on i over every pair interaction (formulas.md,
"Pressure of a pairwise-force fluid (virial)"). For the SPH pressure force
(Eq. 9) alone the pair sum returns the EOS pressure in a uniform bulk, so
"EOS pressure + pair-force virial" (:func:`sphlab.scenes.droplet.bulk_pressure`)
is this measurement for a liquid at rest. Under a thermostat it is not: the
artificial viscosity (Eq. 10) damps the approaching pairs of the thermal motion
only, which is a repulsion on average — a pressure of its own that the EOS
does not see. This module sums each force's pair term explicitly.

Which forces count
    Every active force reading fluid–fluid pairs, through its own
    :meth:`~sphlab.forces.base.Force.pair_virial`: each
    :class:`~sphlab.forces.base.GradientForce` (the pressure gradient and the
    artificial viscosity: ``F_ij = −m_i m_j s_ij ∇_i W_ij``), the
    :class:`~sphlab.forces.pairwise.PairwiseForce` (Eq. 14), the laminar
    viscosity, and the DPD thermostat's dissipative pairs (its random pairs'
    virial has zero mean exactly: the noise is drawn independently of the
    configuration; the dissipative part has zero mean in a steady state,
    Groot & Warren 1997, and measures 0.1 ± 2 Pa in the ``thermal`` drop).
    Forces that are not pair forces (gravity, damping, a body force) have no
    virial. Fluid–solid forces are external to the liquid and are not
    counted.

Which velocities
    Those of the solver's last force evaluation (:func:`evaluation_velocity`;
    kdk: v_{n+½}), for the kinetic term and the velocity-dependent forces
    alike: a force is read as it was exerted, and the leapfrog drifts with
    v_{n+½}. Read at the end-of-step v_{n+1} instead, which carries half of
    the next kick, the thermostatted ``thermal`` drop's artificial-viscosity
    pressure came out 62 Pa (4 %) and its kinetic term 7 Pa (8 %) low — the
    whole −69 Pa intercept of its Young–Laplace fit (docs/model.md §6f).

Units SI: Pa; per-particle virials in J (J/m per unit depth in 2D).
"""
from __future__ import annotations

import warnings

import numpy as np

from ..context import StepContext
from ..errors import ParameterError
from ..neighbours import NeighbourSearch
from ..observers import Observer

__all__ = ["evaluation_velocity", "force_virials", "kinetic_pressure", "mechanical_pressure", "PressureProfile"]

#: the velocities a mechanical pressure can read (see :func:`force_virials`)
VELOCITIES = ("evaluation", "current")


def force_virials(solver, velocities: str = "evaluation", only=None) -> dict[str, np.ndarray]:
    """Per-particle virial ``½ Σ_j r_ij·F_ij`` of each liquid–liquid pair force at the solver's current state.

    Every active force that reads fluid–fluid pairs gives its own pair terms
    (:meth:`sphlab.forces.base.Force.pair_virial`) over the pair geometry of
    the solver's last evaluation, which all integrators make at the current
    positions (no neighbour search is repeated); densities, pressures, sound
    speeds and velocities are those of that evaluation (``ctx.velocity``), so
    that each force is read as it was exerted. A force that reads fluid–fluid
    pairs but declares no pair virial is left out with a warning naming it. If
    the solver's state has moved since its last evaluation, the pairs are
    searched afresh at the current positions (and the current velocities read).

    Parameters
    ----------
    solver : Solver
        A solver that has taken at least one step (ρ and P are set).
    velocities : {"evaluation", "current"}
        Read the velocity-dependent forces with the velocities of the last
        evaluation (default: as exerted) or with the current ``particles.v``
        (the end-of-step velocities; biased under a thermostat, for comparison).
    only : iterable of Force, optional
        Sum only these of the solver's forces (default: every one).

    Returns
    -------
    dict[str, numpy.ndarray]
        Force class name → virial (J; J/m in 2D) of the liquid particles,
        shape ``(n_fluid,)``, for each force whose pair terms were summed.
    """
    from ..engines.numpy_engine import segment_sum
    from ..validation import check_choice
    check_choice("velocities", velocities, VELOCITIES)
    nf = solver.n_fluid
    if nf < 2:
        raise ParameterError(f"force_virials needs at least 2 liquid particles, got {nf}")
    ctx = solver.ctx
    if ctx is None:
        raise ParameterError("force_virials needs a solver that has evaluated its forces (take a step first)")
    forces = [f for f in solver.forces if "ff" in f.groups and f.active
              and (only is None or any(f is g for g in only))]
    if not forces:
        return {}
    if ctx.t != solver.t:
        ctx = _fresh_context(solver, forces)
    pg = ctx.group("ff")
    if pg is None or len(pg) == 0:
        return {}
    i, j = np.asarray(pg.i), np.asarray(pg.j)
    out: dict[str, np.ndarray] = {}
    omitted = []
    # the velocity-dependent forces (artificial viscosity, thermostat) are read with the velocities the
    # evaluation saw, i.e. as they were exerted: the step's last half-kick has changed particles.v since
    P = solver.particles
    now = P.v.copy()
    P.v[...] = evaluation_velocity(solver) if ctx is solver.ctx and velocities == "evaluation" else now
    ctx.velocities_changed()
    try:
        for f in forces:
            term = f.pair_virial(ctx, pg)
            if term is None:
                omitted.append(f.name)
                continue
            k, w = term
            ii, jj = (i, j) if k is None else (i[k], j[k])
            vir = out.get(f.name)
            if vir is None:
                vir = out[f.name] = np.zeros(nf)
            vir += segment_sum(ii, 0.5 * w, nf) + segment_sum(jj, 0.5 * w, nf)
    finally:
        P.v[...] = now
        ctx.velocities_changed()
    if omitted:
        warnings.warn(f"force_virials: {', '.join(omitted)} read(s) fluid-fluid pairs but declare(s) no pair virial "
                      "(Force.pair_virial); left out of the mechanical pressure", stacklevel=2)
    return out


def _fresh_context(solver, forces) -> StepContext:
    """A context at the current positions, the pairs searched afresh to the largest fluid–fluid cutoff."""
    P, nf, kernel = solver.particles, solver.n_fluid, solver.kernel
    radius = max([kernel.support] + [f.cutoff(kernel) for f in forces])
    search = NeighbourSearch({"ff": radius}, 0.0, solver.domain)
    x = np.array(P.x[:nf], dtype=float)
    search.build(x, nf)
    ctx = StepContext(P, kernel, solver.eos, float(solver.t), nf, neighbours=search)
    ctx.c = solver.eos.sound_speed(P.rho)
    return ctx


def evaluation_velocity(solver) -> np.ndarray:
    """The velocities (m/s) of the solver's last force evaluation, or the current ones if its state moved since.

    With the kdk leapfrog they are v_{n+½}: the velocities the forces were
    evaluated with and the particles drifted with. The end-of-step v_{n+1}
    carries half of the next kick; under a thermostat that half-kick's noise
    and damping make an artificial-viscosity pressure read at v_{n+1} 4 % low
    (docs/model.md §6f).
    """
    ctx = solver.ctx
    v = solver.particles.v
    if ctx is not None and ctx.t == solver.t and ctx.velocity is not None and ctx.velocity.shape == v.shape:
        return ctx.velocity
    return v


def kinetic_pressure(particles, mask, volume: float, velocity: np.ndarray | None = None) -> float:
    """The virial's kinetic term ``Σ m_i |v_i − v̄|² / (d V)`` (Pa) over the liquid particles in ``mask``.

    ``v̄`` is their mean velocity: ≈ 0 for a liquid at rest, the thermal pressure under a thermostat.
    ``volume`` (m^d) is the region's ``Σ m_i/ρ_i``. ``velocity`` (m/s, shape of ``particles.v``) replaces
    ``particles.v``: the mechanical pressure passes the last evaluation's, with which the leapfrog drifts.
    """
    n = mask.shape[0]
    v = (particles.v if velocity is None else np.asarray(velocity))[:n][mask]
    dv = v - v.mean(axis=0)
    return float(np.sum(particles.m[:n][mask] * np.einsum("ij,ij->i", dv, dv)) / (particles.dim * volume))


def mechanical_pressure(solver, mask, velocities: str = "evaluation") -> dict:
    """Mechanical pressure ``[Σ m|v − v̄|² + Σ ½ r·F] / (d V)`` (Pa) of the liquid particles in ``mask``.

    Parameters
    ----------
    solver : Solver
        After at least one step.
    mask : array_like of bool, shape (n_fluid,)
        The region's liquid particles; V = Σ m_i/ρ_i over them.
    velocities : {"evaluation", "current"}
        As in :func:`force_virials`; also for the kinetic term.

    Returns
    -------
    dict
        ``p`` (Pa, the total), ``p_kinetic`` (Pa), and ``p_<Force>`` (Pa) for
        each pair force of :func:`force_virials`; ``n`` (particles).
    """
    P = solver.particles
    nf = solver.n_fluid
    m = np.asarray(mask, dtype=bool)
    if m.shape != (nf,):
        raise ParameterError(f"mask must have shape (n_fluid,) = ({nf},), got {m.shape}")
    if not m.any():
        raise ParameterError("mask selects no liquid particle")
    d = P.dim
    V = float(np.sum(P.m[:nf][m] / P.rho[:nf][m]))
    v = evaluation_velocity(solver) if velocities == "evaluation" else None
    out = {"p_kinetic": kinetic_pressure(P, m, V, v)}
    for name, vir in force_virials(solver, velocities).items():
        out[f"p_{name}"] = float(vir[m].sum() / (d * V))
    out["p"] = float(sum(out.values()))
    out["n"] = int(m.sum())
    return out


class PressureProfile(Observer):
    """Mechanical pressure of a drop against depth below its surface, averaged over the samples of a window.

    Every ``every`` steps from ``t_start`` (s) the liquid particles are binned by their depth
    ``R − |x − c|`` below the drop's fitted boundary (:func:`sphlab.measure.surface.drop_shape`), in bins
    ``spacing`` (m) wide, and each bin's kinetic term and pair virials are summed; :meth:`profile` divides
    by the bins' summed volumes ``Σ m/ρ``. Shows how deep the surface's pressure ripple reaches (where
    a Young–Laplace bulk may start, docs/model.md §4, §6f) and that the bulk is flat.

    Parameters
    ----------
    spacing : float
        Bin width (m), > 0; the particle spacing L0 is the natural one.
    t_start : float
        First sample time (s), >= 0.
    every : int
        Steps between samples, >= 1.
    n_bins : int
        Bins from the surface inwards, >= 1 (deeper particles go to the last).
    velocities : {"evaluation", "current"}
        As in :func:`force_virials`.
    """

    def __init__(self, spacing: float, t_start: float = 0.0, every: int = 10, n_bins: int = 80,
                 velocities: str = "evaluation") -> None:
        from ..validation import check_choice, check_int, check_nonnegative, check_positive
        super().__init__(every=every)
        self.spacing = check_positive("spacing", spacing, "m")
        self.t_start = check_nonnegative("t_start", t_start, "s")
        self.n_bins = check_int("n_bins", n_bins, 1)
        self.velocities = check_choice("velocities", velocities, VELOCITIES)
        self.samples = 0
        self.dim = 2
        self._sums: dict[str, np.ndarray] = {}

    def _add(self, key: str, bins: np.ndarray, values: np.ndarray) -> None:
        acc = self._sums.setdefault(key, np.zeros(self.n_bins))
        acc += np.bincount(bins, weights=values, minlength=self.n_bins)

    def __call__(self, solver) -> None:
        if solver.t < self.t_start * (1 - 1e-12):
            return
        from .surface import drop_shape
        P, nf = solver.particles, solver.n_fluid
        self.dim = P.dim
        x = P.x[:nf]
        shape = drop_shape(x, self.spacing)
        depth = shape["radius"] - np.linalg.norm(x - shape["center"], axis=1)
        bins = np.clip((depth / self.spacing).astype(int), 0, self.n_bins - 1)
        v = (evaluation_velocity(solver) if self.velocities == "evaluation" else P.v)[:nf]
        dv = v - v.mean(axis=0)
        m = P.m[:nf]
        self._add("n", bins, np.ones(nf))
        self._add("volume", bins, m / P.rho[:nf])
        self._add("rho", bins, P.rho[:nf])
        self._add("kinetic", bins, m * np.einsum("ij,ij->i", dv, dv))
        for name, vir in force_virials(solver, self.velocities).items():
            self._add(f"virial_{name}", bins, vir)
        self.samples += 1

    def profile(self) -> dict:
        """``depth`` (m, bin centres), ``n`` (particles per sample), ``rho`` (kg/m^d), ``p`` and ``p_kinetic``,
        ``p_<Force>`` (Pa) per bin; NaN where a bin stayed empty."""
        if not self.samples:
            raise ParameterError("PressureProfile has no samples (did the run reach t_start?)")
        S = self._sums
        with np.errstate(invalid="ignore", divide="ignore"):
            dV = S["volume"] * self.dim
            out = {"depth": (np.arange(self.n_bins) + 0.5) * self.spacing, "n": S["n"] / self.samples,
                   "rho": S["rho"] / S["n"], "p_kinetic": S["kinetic"] / dV}
            total = S["kinetic"].copy()
            for k, a in S.items():
                if k.startswith("virial_"):
                    out["p_" + k[len("virial_"):]] = a / dV
                    total += a
            out["p"] = total / dV
        return out
