"""The per-evaluation context handed to densities, boundaries and forces."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .engines.terms import sum_key
from .eos import EquationOfState
from .kernels import Kernel
from .neighbours import NeighbourSearch, PairGroup
from .particles import Particles


@dataclass
class StepContext:
    """Everything a force may read during one evaluation.

    Attributes
    ----------
    particles : Particles
        Current state (fluids first, then solids).
    kernel, eos : Kernel, EquationOfState
    t : float
        Simulated time (s) of this evaluation.
    n_fluid : int
        Fluid particles are ``0 .. n_fluid-1``.
    neighbours : NeighbourSearch
        The solver's Verlet lists; :meth:`group` computes a group's pair
        geometry from them on first use (the numba engine never needs it;
        a NumPy ``accelerate`` or a measurement may).
    c : ndarray (n,)
        Local sound speed (m/s).
    cache : dict
        Scratch space valid for this evaluation.
    velocity : ndarray (n, d)
        The velocities (m/s) this evaluation saw, copied when the context is
        made: the integrator changes ``particles.v`` after the evaluation
        (kdk: the forces see v_{n+½}), and a measurement of the exerted
        forces (the mechanical pressure) needs them.
    reductions : dict
        Time-step reductions of the pair forces (see :meth:`reduced`).
    sums : dict
        The boundaries' pair sums onto the solids of this evaluation (see :meth:`pair_sum`).
    """

    particles: Particles
    kernel: Kernel
    eos: EquationOfState
    t: float
    n_fluid: int
    neighbours: NeighbourSearch | None = None
    c: np.ndarray | None = None
    cache: dict = field(default_factory=dict)
    velocity: np.ndarray | None = None
    reductions: dict = field(default_factory=dict)
    sums: dict = field(default_factory=dict)
    _groups: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.velocity is None:
            self.velocity = np.array(self.particles.v, copy=True)

    def group(self, name: str) -> PairGroup | None:
        """The pair geometry of group ``name`` (``"ff"``, ``"fs"``), or ``None`` when the solver builds no such group."""
        pg = self._groups.get(name)
        if pg is None:
            nb = self.neighbours
            if nb is None or name not in nb.groups:
                return None
            pg = self._groups[name] = nb.geometry(self.particles.x, self.kernel, name)
        return pg

    def groups(self, names):
        """Yield ``(name, PairGroup)`` for each of ``names`` that is built and holds pairs."""
        for g in names:
            pg = self.group(g)
            if pg is not None and len(pg):
                yield g, pg

    @property
    def pairs(self) -> dict[str, PairGroup]:
        """Every pair group of the solver, computed now if not yet."""
        names = self.neighbours.groups if self.neighbours is not None else ()
        return {g: self.group(g) for g in names}

    @property
    def fluid(self) -> slice:
        return slice(0, self.n_fluid)

    def reduced(self, force) -> float | None:
        """The reduced :meth:`~sphlab.forces.base.PairForce.dt_pair` of ``force`` at this evaluation (None: no pairs)."""
        return self.reductions.get(force)

    def pair_sum(self, owner, fn) -> np.ndarray:
        """The per-particle sum of ``owner``'s pair function ``fn`` at this evaluation (zeros: no pairs)."""
        out = self.sums.get(sum_key(owner, fn))
        return np.zeros(self.particles.n) if out is None else out

    def velocities_changed(self) -> None:
        """Nothing to do: what the engines keep of the velocities is checked against them before it is reused
        (kept for callers that change ``particles.v`` and re-read)."""

