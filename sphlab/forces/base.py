"""The :class:`Force` interface.

A force adds its contribution to the acceleration (m/s²) of the fluid
particles. It declares the pair groups it needs (``"ff"``, ``"fs"``) and the
radius it reads them to; the solver builds only what some force asks for, and
drops forces whose coefficients make them vanish (:attr:`Force.active`).

Writing your own force takes a few lines::

    class Drag(Force):
        groups = ()                      # needs no pairs
        def __init__(self, k): self.k = k
        @property
        def active(self): return self.k != 0
        def accelerate(self, ctx, acc):
            f = ctx.fluid
            acc[f] -= self.k * ctx.particles.v[f]
"""
from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class Force(ABC):
    """Abstract force term of the momentum equation (paper Eq. 20)."""

    #: pair groups this force reads (subset of ``("ff", "fs")``)
    groups: tuple = ("ff",)

    @property
    def name(self) -> str:
        return type(self).__name__

    @property
    def active(self) -> bool:
        """False when the force is identically zero; the solver then drops it."""
        return True

    def cutoff(self, kernel) -> float:
        """Largest pair distance (m) this force reads; the kernel support by default."""
        return kernel.support

    def setup(self, particles, kernel, eos) -> None:
        """Called once by the solver before the run (validate against the scene)."""

    @abstractmethod
    def accelerate(self, ctx, acc: np.ndarray) -> None:
        """Add this force's acceleration (m/s²) to ``acc`` (n, d), fluid rows only."""

    def timestep_limit(self, ctx) -> float | None:
        """A stability limit on Δt (s) this force imposes, or ``None``."""
        return None

    def pair_virial(self, ctx, pg) -> tuple[np.ndarray | None, np.ndarray] | None:
        """This force's pair virials ``r_ij·F_ij`` (J; J/m per unit depth in 2D) over the fluid–fluid pairs ``pg``.

        Read by :func:`sphlab.measure.virial.force_virials` (the mechanical
        pressure). Returns ``(k, w)``: ``k`` the indices into ``pg`` of the
        pairs the force acts on (``None``: every pair of ``pg``) and ``w`` their
        ``r_ij·F_ij``, ``F_ij`` the force of ``j`` on ``i`` (N; N/m in 2D). The
        default ``None`` declares no pair term — right for body forces and
        walls; a fluid–fluid pair force that keeps it is left out of the
        mechanical pressure with a warning.
        """
        return None

    def penetrating(self, solver) -> np.ndarray | None:
        """Fluid particles inside the solid this force stands for, or ``None`` (the force is not a wall).

        Read by :class:`~sphlab.solver.DivergenceCheck`; a wall made of solid
        particles is checked through its fluid–solid pairs instead.
        """
        return None

    def __repr__(self) -> str:
        return f"{self.name}()"


class GradientForce(Force):
    """A force of the symmetric kernel-gradient form ``a_i = −Σ_j m_j s_ij ∇_i W_ij``.

    The pressure gradient (paper Eq. 9, ``s = P_i/ρ_i² + P_j/ρ_j²``) and the
    artificial viscosity (Eqs. 10–12, ``s = Π_ij``) share this form; a
    subclass gives only :meth:`coefficient`. Over fluid–fluid pairs the
    reaction ``a_j += m_i s_ij ∇_i W_ij`` conserves momentum; solids are not
    pushed. The NumPy solver adds the coefficients of all gradient forces of
    a group and scatters them once (``Solver.fuse_gradient_forces``).
    """

    @abstractmethod
    def coefficient(self, ctx, group: str, pg) -> np.ndarray:
        """``s_ij`` for the pairs of ``pg`` (units of P/ρ²: m⁵ kg⁻¹ s⁻² per unit depth in 2D)."""

    def pair_virial(self, ctx, pg):
        # r_ij·F_ij = −m_i m_j s_ij r_ij·∇_i W_ij = −m_i m_j s_ij F r² (F = W'/r), inside the kernel's support
        mi, mj = ctx.pair_masses(pg)
        within = pg.r2 < ctx.kernel.support ** 2
        return None, -np.asarray(mi) * np.asarray(mj) * self.coefficient(ctx, "ff", pg) * pg.F * pg.r2 * within

    def accelerate(self, ctx, acc: np.ndarray) -> None:
        from .._scatter import scatter_gradient
        for g, pg in ctx.groups(self.groups):
            mi, mj = ctx.pair_masses(pg)
            scatter_gradient(acc, pg, self.coefficient(ctx, g, pg), mi, mj, symmetric=g == "ff")
