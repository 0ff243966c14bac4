"""The two kinds of force: per-particle terms and pair terms.

A :class:`Force` adds its acceleration (m/s²) to the fluid particles in one
vectorised NumPy method, :meth:`Force.accelerate` — right for body forces
(gravity, damping, a forcing) that read no neighbours.

A :class:`PairForce` is written **once**, as an elementwise *pair function*
``pair(...)`` beside its equation. Both engines run that same function: the
NumPy engine on arrays of pairs (summed with a segment sum), the numba engine
on scalars inside one generated, fused, compiled loop
(:mod:`sphlab.engines`). A user's pair force gets the compiled path too.

The pair function
-----------------
Its **argument names declare what it reads**:

* ``<q>_i`` and ``<q>_j`` — a per-particle quantity of particle ``i`` (the
  fluid particle the acceleration is for) or of its neighbour ``j``:
  ``m`` (kg), ``rho`` (kg/m^d), ``p`` (Pa), ``c`` (local sound speed, m/s),
  ``id`` (the particle's index, as a float), ``v0``, ``v1``, ``v2`` (the
  velocity's components, m/s; 0 beyond the dimension), or any scalar field of
  :attr:`Particles.fields <sphlab.particles.Particles.fields>`;
* pair quantities — ``r`` (m), ``r2`` (m²), ``W`` (m^-d), ``dWdr``
  (m^-(d+1)), ``F`` (m^-(d+2), with ∇_i W_ij = F·x_ij), ``vx`` = v_ij·x_ij
  (m²/s), ``vn`` = v_ij·n_j and ``xn`` = x_ij·n_j (``n_j`` the unit
  ``normal`` field of ``j``), ``h`` (the kernel's smoothing length, m),
  ``dx0``, ``dx1``, ``dx2`` (the components of x_ij, m; 0 beyond the dimension);
* ``<q>_i`` and ``<q>_j`` where ``q`` is a key of :attr:`PairForce.particle_terms`
  — a per-particle quantity of the force's own, computed once per particle
  and evaluation instead of once per pair (Eq. 9's P/ρ²);
* any other name — a number, read from the force's attribute of that name
  (its parameters: ``alpha``, ``eta_star``…) at every evaluation, so a
  parameter changed between steps takes effect.

Here ``x_ij = x_i − x_j`` and ``v_ij = v_i − v_j``. It **returns** the
acceleration of ``i`` due to ``j`` as coefficients of the directions named
in :attr:`PairForce.along` (``"x"``: x_ij, ``"v"``: v_ij, ``"n"``: n_j), one
per direction, in m/s² per unit length (per unit speed for ``"v"``)::

    a_ij = A·x_ij + B·v_ij + C·n_j

Over fluid–fluid pairs ``j`` receives the reaction ``−(m_i/m_j)·a_ij``
(momentum is conserved); solids are never moved. Write the body with
arithmetic and the NumPy functions that act elementwise (``np.sqrt``,
``np.exp``, ``np.minimum``, ``np.maximum``, ``np.where``, ``np.abs`` …) and
plain helper functions written the same way: that is the subset both
engines run.

Example (a drag between neighbours, ``a_i = −k Σ_j m_j W_ij v_ij``)::

    class NeighbourDrag(PairForce):
        along = ("v",)

        def __init__(self, k):
            self.k = k            # 1/(kg m^-d s): a parameter the pair function reads as ``k``

        @staticmethod
        def pair(k, m_j, W):
            return -k * m_j * W

Time-step limits
----------------
A limit that depends only on the parameters and the state is
:meth:`Force.timestep_limit`. One that needs a reduction over the pairs
declares it: a pair function :meth:`PairForce.dt_pair` and
:attr:`PairForce.dt_reduce` (:data:`MIN`: the smallest value over the pairs;
:data:`SUM_MAX`: summed per particle, then the largest sum). The engine
evaluates it in the same pass and hands the reduced number to
:meth:`PairForce.timestep_limit` through ``ctx.reduced(self)``.
"""
from __future__ import annotations

import enum
import inspect
from abc import ABC, abstractmethod

import numpy as np


class Reduce(enum.Enum):
    """How :meth:`PairForce.dt_pair` values are reduced over the pairs."""

    #: the smallest value over all pairs of the force
    MIN = "min"
    #: summed per particle ``i``, then the largest sum over the particles
    SUM_MAX = "sum_max"


MIN = Reduce.MIN
SUM_MAX = Reduce.SUM_MAX

#: directions a pair function may return coefficients of
DIRECTIONS = ("x", "v", "n")


class Force(ABC):
    """A term of the momentum equation (paper Eq. 20) that reads no neighbours.

    Subclasses implement :meth:`accelerate` with vectorised NumPy on the
    fluid rows. Pair terms subclass :class:`PairForce` instead.
    """

    #: pair groups this force reads (subset of ``("ff", "fs")``, through ``ctx.group``); ``()`` for a body force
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

    def prepare(self, ctx) -> None:
        """Called at the start of every evaluation, before any pair loop: per-evaluation state (a noise key)."""

    @abstractmethod
    def accelerate(self, ctx, acc: np.ndarray) -> None:
        """Add this force's acceleration (m/s²) to ``acc`` (n, d), fluid rows only."""

    def timestep_limit(self, ctx) -> float | None:
        """A stability limit on Δt (s) this force imposes, or ``None``."""
        return None

    def pair_virial(self, ctx, pg) -> tuple[np.ndarray | None, np.ndarray] | None:
        """This force's pair virials ``r_ij·F_ij`` (J; J/m in 2D) over the fluid–fluid pairs ``pg``.

        Read by :func:`sphlab.measure.virial.force_virials` (the mechanical
        pressure). Returns ``(k, w)``: ``k`` the indices into ``pg`` of the
        pairs the force acts on (``None``: every pair) and ``w`` their
        ``r_ij·F_ij``, ``F_ij`` the force of ``j`` on ``i`` (N; N/m in 2D).
        ``None`` declares no pair term (body forces, walls).
        """
        return None

    def penetrating(self, solver) -> np.ndarray | None:
        """Fluid particles inside the solid this force stands for, or ``None`` (the force is not a wall)."""
        return None

    def __repr__(self) -> str:
        return f"{self.name}()"


class PairForce(Force):
    """A pair term ``a_i = Σ_j a_ij`` written as one elementwise :meth:`pair` function (see the module notes).

    Class attributes
    ----------------
    groups : tuple
        Pair groups the term acts on: ``"ff"`` (fluid–fluid) and/or ``"fs"``
        (fluid–solid). An instance may narrow it (e.g. ``solids=False``).
    along : tuple
        The directions :meth:`pair` returns coefficients of, from ``("x", "v", "n")``.
    ghost_velocity : bool
        Over fluid–solid pairs read ``v_j`` from the solids' ``u_wall`` field
        (the no-slip ghost velocity a :class:`~sphlab.boundaries.DummyWall`
        sets) in ``vx`` and ``"v"``, where that field exists.
    dt_reduce : Reduce or None
        How :meth:`dt_pair` is reduced (``None``: no pair-reduced limit).
    particle_terms : dict
        Per-particle quantities the pair function reads as ``<name>_i`` and
        ``<name>_j``: name → an elementwise function whose argument names are
        per-particle quantities (``m``, ``rho``, ``p``, ``c``, scalar fields)
        or parameters; both engines evaluate it once per particle, on arrays.
    """

    groups: tuple = ("ff",)
    along: tuple = ("x",)
    ghost_velocity: bool = False
    dt_reduce: Reduce | None = None
    particle_terms: dict = {}

    @staticmethod
    def pair(*args):  # pragma: no cover - every subclass defines it
        """The acceleration of ``i`` due to ``j``: one coefficient per entry of :attr:`along`."""
        raise NotImplementedError

    @staticmethod
    def dt_pair(*args):  # pragma: no cover - optional
        """A per-pair value reduced by :attr:`dt_reduce` for :meth:`timestep_limit`."""
        raise NotImplementedError

    def accelerate(self, ctx, acc: np.ndarray) -> None:
        """Evaluate :meth:`pair` with the NumPy engine on ``ctx``'s pair geometry and add it to ``acc``."""
        from ..engines.numpy_engine import add_pair_force
        add_pair_force(ctx, self, acc)

    def pair_virial(self, ctx, pg):
        # r_ij·F_ij = m_i a_ij·x_ij = m_i (A r² + B v_ij·x_ij + C n_j·x_ij)
        from ..engines.numpy_engine import pair_virial
        return pair_virial(ctx, self, pg)


def pair_arguments(fn) -> tuple[str, ...]:
    """The argument names of a pair function (what it reads), in order."""
    params = inspect.signature(fn).parameters.values()
    bad = [p.name for p in params if p.kind not in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    if bad:
        raise TypeError(f"{getattr(fn, '__qualname__', fn)}: a pair function takes plain named arguments, "
                        f"not {bad}")
    return tuple(p.name for p in params)


__all__ = ["Force", "PairForce", "Reduce", "MIN", "SUM_MAX", "DIRECTIONS", "pair_arguments"]
