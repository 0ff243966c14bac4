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

Units SI: Pa; per-particle virials in J (J/m per unit depth in 2D).
"""
from __future__ import annotations

import warnings

import numpy as np

from .._scatter import scatter_scalar
from ..context import StepContext
from ..errors import ParameterError
from ..neighbours import NeighbourSearch

__all__ = ["force_virials", "kinetic_pressure", "mechanical_pressure"]

def force_virials(solver) -> dict[str, np.ndarray]:
    """Per-particle virial ``½ Σ_j r_ij·F_ij`` of each liquid–liquid pair force at the solver's current state.

    Every active force that reads fluid–fluid pairs gives its own pair terms
    (:meth:`sphlab.forces.base.Force.pair_virial`) over the pair geometry of
    the solver's last evaluation, which all integrators make at the current
    positions (no neighbour search is repeated); densities, pressures and sound
    speeds are those of that evaluation, velocities the current ones. A force
    that reads fluid–fluid pairs but declares no pair virial is left out with
    a warning naming it. If the solver's state has moved since its last
    evaluation, the pairs are searched afresh at the current positions.

    Parameters
    ----------
    solver : Solver
        A solver that has taken at least one step (ρ and P are set).

    Returns
    -------
    dict[str, numpy.ndarray]
        Force class name → virial (J; J/m in 2D) of the liquid particles,
        shape ``(n_fluid,)``, for each force whose pair terms were summed.
    """
    nf = solver.n_fluid
    if nf < 2:
        raise ParameterError(f"force_virials needs at least 2 liquid particles, got {nf}")
    ctx = solver.ctx
    if ctx is None:
        raise ParameterError("force_virials needs a solver that has evaluated its forces (take a step first)")
    forces = [f for f in solver.forces if "ff" in f.groups and f.active]
    if not forces:
        return {}
    if ctx.t != solver.t:
        ctx = _fresh_context(solver, forces)
    pg = ctx.group("ff")
    if pg is None or len(pg) == 0:
        return {}
    # the virials read the current velocities, not those the last evaluation cached (kdk: the half-step ones)
    ctx.velocities_changed()
    i, j = np.asarray(pg.i), np.asarray(pg.j)
    out: dict[str, np.ndarray] = {}
    omitted = []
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
        scatter_scalar(vir, ii, 0.5 * w)
        scatter_scalar(vir, jj, 0.5 * w)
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
    ctx = StepContext(P, {"ff": search.geometry(x, kernel, "ff")}, kernel, solver.eos, float(solver.t), nf)
    ctx.c = solver.eos.sound_speed(P.rho)
    return ctx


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
