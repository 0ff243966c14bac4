"""Engines: who evaluates the pair terms of one solver step.

Every pair term of the method — the density sum, each :class:`PairForce
<sphlab.forces.base.PairForce>` (built-in or a user's), each pair-reduced
time-step limit — is written once, as an elementwise pair function. The
engines are two ways of running those same functions:

``"numpy"`` (:mod:`sphlab.engines.numpy_engine`)
    Arrays of pairs, one call of each pair function, a segment sum. The
    readable path.
``"numba"`` (:mod:`sphlab.engines.numba_engine`)
    One loop generated per pair group and evaluation from the same pair
    functions (their source is copied into the generated module), compiled
    once and cached on disk, parallel over fixed chunks of particles with
    one accumulator each: race-free, and the same result for any thread count.
    Optional: needs numba (installed with sphlab; ``pip install numba``).
``"auto"`` (default)
    ``"numba"`` when numba imports, else ``"numpy"``. The environment
    variable ``SPHLAB_BACKEND`` (``numpy`` or ``numba``) overrides what
    ``"auto"`` picks; an explicit ``backend=`` wins.

Per-particle forces (:class:`~sphlab.forces.base.Force`) and boundaries run
their NumPy methods with either engine; a boundary's sums over the fluid
neighbours of its solids are pair functions
(:meth:`~sphlab.boundaries.Boundary.pair_sums`) that the engine runs.
"""
from __future__ import annotations

import os

from ..errors import ParameterError

#: valid values of ``Solver(backend=...)``
BACKENDS = ("auto", "numpy", "numba")


def numba_available() -> bool:
    """True when numba can be imported."""
    try:
        import numba  # noqa: F401
    except Exception:  # ImportError, or a numba/numpy version clash
        return False
    return True


def available_backends() -> tuple[str, ...]:
    """Backends usable in this environment (always ``"numpy"``)."""
    return ("numpy", "numba") if numba_available() else ("numpy",)


def resolve_backend(name: str = "auto") -> str:
    """The concrete backend for ``name`` (``"auto"`` → fastest available).

    Raises
    ------
    ParameterError
        Unknown name, or ``"numba"`` asked for but not importable.
    """
    if not isinstance(name, str) or name not in BACKENDS:
        raise ParameterError(f"backend must be one of {', '.join(BACKENDS)}, got {name!r}")
    if name == "auto":
        env = os.environ.get("SPHLAB_BACKEND", "").strip()
        if env and env != "auto":
            if env not in BACKENDS:
                raise ParameterError(f"environment variable SPHLAB_BACKEND must be one of {', '.join(BACKENDS)}, "
                                     f"got {env!r}")
            return resolve_backend(env)
        return "numba" if numba_available() else "numpy"
    if name == "numba" and not numba_available():
        raise ParameterError("backend 'numba' needs numba (pip install numba) or use backend='numpy'")
    return name


def make_engine(solver, name: str = "auto"):
    """The engine object for ``solver`` (``engine.name`` is ``"numpy"`` or ``"numba"``)."""
    backend = resolve_backend(name)
    if backend == "numpy":
        from .numpy_engine import NumpyEngine
        return NumpyEngine(solver)
    from .numba_engine import NumbaEngine
    return NumbaEngine(solver)


__all__ = ["BACKENDS", "numba_available", "available_backends", "resolve_backend", "make_engine"]
