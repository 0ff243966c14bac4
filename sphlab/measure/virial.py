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
    Every :class:`~sphlab.forces.base.GradientForce` (the pressure gradient
    and the artificial viscosity: ``F_ij = −m_i m_j s_ij ∇_i W_ij``) and the
    :class:`~sphlab.forces.pairwise.PairwiseForce` (Eq. 14). The DPD
    thermostat's dissipative and random pair forces are left out: their
    virial has zero mean in a thermostatted steady state (the relative
    velocity of a pair is as likely to approach as to recede, and the noise
    is uncorrelated with the geometry; Groot & Warren 1997, §II) and only adds
    noise. Forces that are not pair forces (gravity, damping, a body force)
    have no virial. Fluid–solid forces are external to the liquid and are not
    counted.

Units SI: Pa; per-particle virials in J (J/m per unit depth in 2D).
"""
from __future__ import annotations

import numpy as np

from .._scatter import scatter_scalar
from ..context import StepContext
from ..errors import ParameterError
from ..neighbours import NeighbourSearch

__all__ = ["force_virials", "kinetic_pressure", "mechanical_pressure"]

def force_virials(solver) -> dict[str, np.ndarray]:
    """Per-particle virial ``½ Σ_j r_ij·F_ij`` of each liquid–liquid pair force at the solver's current state.

    The pairs are searched afresh at the current positions (the solver's own
    neighbour lists are not touched); densities, pressures and sound speeds
    are those of the last evaluation, which for summation density is the
    current configuration.

    Parameters
    ----------
    solver : Solver
        A solver that has taken at least one step (ρ and P are set).

    Returns
    -------
    dict[str, numpy.ndarray]
        Force class name → virial (J; J/m in 2D) of the liquid particles,
        shape ``(n_fluid,)``. Names of forces whose pair terms are summed:
        every ``GradientForce`` and ``PairwiseForce`` in ``solver.forces``.
    """
    from ..forces.base import GradientForce
    from ..forces.pairwise import PairwiseForce
    P = solver.particles
    nf = solver.n_fluid
    if nf < 2:
        raise ParameterError(f"force_virials needs at least 2 liquid particles, got {nf}")
    kernel, eos = solver.kernel, solver.eos
    grads = [f for f in solver.forces if isinstance(f, GradientForce) and "ff" in f.groups and f.active]
    pairs = [f for f in solver.forces if isinstance(f, PairwiseForce) and f.active and f.alpha1 > 0]
    out: dict[str, np.ndarray] = {}
    if not grads and not pairs:
        return out
    radius = max([kernel.support] + [f.cutoff(kernel) for f in pairs])
    search = NeighbourSearch({"ff": radius}, 0.0, solver.domain)
    x = np.array(P.x[:nf], dtype=float)
    search.build(x, nf)
    pg = search.geometry(x, kernel, "ff")
    ctx = StepContext(P, {"ff": pg}, kernel, eos, float(solver.t), nf)
    ctx.c = eos.sound_speed(P.rho)
    i, j = np.asarray(pg.i), np.asarray(pg.j)

    def per_particle(w, ii, jj):
        vir = np.zeros(nf)
        scatter_scalar(vir, ii, 0.5 * w)
        scatter_scalar(vir, jj, 0.5 * w)
        return vir

    if grads:
        within = pg.r2 < kernel.support ** 2
        mi, mj = ctx.pair_masses(pg)
        # r_ij·F_ij = −m_i m_j s_ij r_ij·∇_i W_ij = −m_i m_j s_ij (W'/r) r²
        geom = -np.asarray(mi) * np.asarray(mj) * pg.F * pg.r2 * within
        for f in grads:
            s = f.coefficient(ctx, "ff", pg)
            out[f.name] = out.get(f.name, 0.0) + per_particle(geom * s, i, j)
    for f in pairs:
        k, fk = f.pair_forces(pg, f.alpha1)
        w = np.einsum("ij,ij->i", pg.dx[k], fk)
        out[f.name] = out.get(f.name, 0.0) + per_particle(w, i[k], j[k])
    return out


def kinetic_pressure(particles, mask, volume: float) -> float:
    """The virial's kinetic term ``Σ m_i |v_i − v̄|² / (d V)`` (Pa) over the liquid particles in ``mask``.

    ``v̄`` is their mean velocity: ≈ 0 for a liquid at rest, the thermal pressure under a thermostat.
    ``volume`` (m^d) is the region's ``Σ m_i/ρ_i``.
    """
    n = mask.shape[0]
    v = particles.v[:n][mask]
    dv = v - v.mean(axis=0)
    return float(np.sum(particles.m[:n][mask] * np.einsum("ij,ij->i", dv, dv)) / (particles.dim * volume))


def mechanical_pressure(solver, mask) -> dict:
    """Mechanical pressure ``[Σ m|v − v̄|² + Σ ½ r·F] / (d V)`` (Pa) of the liquid particles in ``mask``.

    Parameters
    ----------
    solver : Solver
        After at least one step.
    mask : array_like of bool, shape (n_fluid,)
        The region's liquid particles; V = Σ m_i/ρ_i over them.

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
    out = {"p_kinetic": kinetic_pressure(P, m, V)}
    for name, vir in force_virials(solver).items():
        out[f"p_{name}"] = float(vir[m].sum() / (d * V))
    out["p"] = float(sum(out.values()))
    out["n"] = int(m.sum())
    return out
