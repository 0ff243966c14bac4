"""Small validators shared by every public constructor.

Each raises :class:`~sphlab.errors.ParameterError` (a ``ValueError``) or
:class:`~sphlab.errors.ParameterTypeError` (a ``TypeError``) whose message names
the parameter, the value received and the valid range.
"""
from __future__ import annotations

import math
from numbers import Real

import numpy as np

from .errors import ParameterError, ParameterTypeError


def _fmt(unit: str) -> str:
    return f" {unit}" if unit else ""


def check_real(name: str, value, unit: str = "") -> float:
    """Return ``value`` as a finite float or raise naming ``name``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (Real, np.floating, np.integer)):
        raise ParameterTypeError(f"{name} must be a real number{_fmt(unit)}, got {value!r} ({type(value).__name__})")
    v = float(value)
    if not math.isfinite(v):
        raise ParameterError(f"{name} must be finite{_fmt(unit)}, got {v}")
    return v


def check_positive(name: str, value, unit: str = "") -> float:
    """A finite real number > 0."""
    v = check_real(name, value, unit)
    if v <= 0.0:
        raise ParameterError(f"{name} must be > 0{_fmt(unit)} (valid range: (0, inf)), got {v}")
    return v


def check_nonnegative(name: str, value, unit: str = "") -> float:
    """A finite real number >= 0."""
    v = check_real(name, value, unit)
    if v < 0.0:
        raise ParameterError(f"{name} must be >= 0{_fmt(unit)} (valid range: [0, inf)), got {v}")
    return v


def check_range(name: str, value, lo: float | None = None, hi: float | None = None, unit: str = "",
                lo_open: bool = False, hi_open: bool = False) -> float:
    """A finite real number inside ``[lo, hi]`` (ends open when asked)."""
    v = check_real(name, value, unit)
    bad = (lo is not None and (v < lo or (lo_open and v == lo))) or \
          (hi is not None and (v > hi or (hi_open and v == hi)))
    if bad:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        lo_s = "-inf" if lo is None else f"{lo:g}"
        hi_s = "inf" if hi is None else f"{hi:g}"
        raise ParameterError(f"{name} must lie in {left}{lo_s}, {hi_s}{right}{_fmt(unit)}, got {v:g}")
    return v


def check_int(name: str, value, lo: int | None = None, hi: int | None = None) -> int:
    """An integer inside ``[lo, hi]``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ParameterTypeError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ParameterError(f"{name} must be an integer in [{lo if lo is not None else '-inf'}, "
                             f"{hi if hi is not None else 'inf'}], got {v}")
    return v


def check_choice(name: str, value, choices) -> str:
    """A string among ``choices``."""
    choices = tuple(choices)
    if not isinstance(value, str) or value not in choices:
        raise ParameterError(f"unknown {name} {value!r}; valid: {', '.join(map(str, choices))}")
    return value


def check_array(name: str, value, shape: tuple | None = None, dtype=float, finite: bool = True) -> np.ndarray:
    """Convert to an array of ``dtype``; check ``shape`` (``-1`` = any) and finiteness.

    For a floating ``dtype``, booleans, complex numbers and strings are
    refused rather than converted (``True`` is no coordinate; the imaginary
    part would be dropped).
    """
    if np.dtype(dtype).kind == "f":
        try:
            raw_kind = np.asarray(value).dtype.kind
        except (TypeError, ValueError):
            raw_kind = "O"
        if raw_kind in "bcUSV":
            what = {"b": "booleans", "c": "complex numbers", "U": "strings", "S": "bytes", "V": "records"}[raw_kind]
            raise ParameterTypeError(f"{name} must be real numbers, got {what}")
    try:
        arr = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ParameterTypeError(f"{name} must be array-like of {np.dtype(dtype).name}: {exc}") from None
    if shape is not None:
        ok = arr.ndim == len(shape) and all(s == -1 or s == a for s, a in zip(shape, arr.shape))
        if not ok:
            want = "(" + ", ".join("any" if s == -1 else str(s) for s in shape) + ")"
            raise ParameterError(f"{name} must have shape {want}, got {arr.shape}")
    if finite and arr.dtype.kind == "f" and not np.all(np.isfinite(arr)):
        bad = np.flatnonzero((~np.isfinite(arr.reshape(arr.shape[0], -1))).any(axis=-1) if arr.ndim > 1
                            else ~np.isfinite(arr.reshape(-1)))
        raise ParameterError(f"{name} must be finite (no NaN/inf); bad entries at index {bad[:10].tolist()}")
    return arr


def check_vector(name: str, value, dim: int, unit: str = "") -> np.ndarray:
    """A finite vector of length ``dim``."""
    arr = check_array(name, value, shape=(dim,))
    return arr


def split_list(text: str) -> list[str]:
    """The items of a comma-separated command-line list, stripped, empty items dropped (``"a, b,,c"`` → 3)."""
    return [t.strip() for t in str(text).split(",") if t.strip()]


#: the most particles one :class:`~sphlab.solver.Solver` accepts
MAX_PARTICLES = 10_000_000
#: bytes a neighbour pair costs, an estimate: its indices (2 × int64), separation and distance, kernel value and
#: gradient (float64), doubled for the temporaries of a search
PAIR_BYTES = 96


def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (``MemAvailable`` of /proc/meminfo), None if unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        import os
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def neighbour_memory(particles, radius: float, n_groups: int = 1) -> float:
    """Estimated bytes of the neighbour lists of ``particles`` within ``radius`` (m).

    Each particle has about ``V_d(radius) / v`` neighbours, ``v = m/ρ`` its
    volume (m^d); a pair is stored once per group at :data:`PAIR_BYTES`.
    """
    import math as _m
    d = particles.dim
    vol = float(np.median(particles.m / particles.rho))
    ball = {1: 2.0 * radius, 2: _m.pi * radius ** 2, 3: 4.0 / 3.0 * _m.pi * radius ** 3}[d]
    per = min(ball / vol, particles.n - 1) if vol > 0 and _m.isfinite(vol) else 0.0
    return 0.5 * particles.n * per * PAIR_BYTES * n_groups


def check_cost(particles, radius: float, n_groups: int = 1, memory: int | None = None) -> float:
    """Refuse, before anything runs, a particle set too large to simulate here; return the memory estimate (bytes).

    Raises :class:`~sphlab.errors.ParameterError` when there are more than
    :data:`MAX_PARTICLES` particles, or when the neighbour lists
    (:func:`neighbour_memory`) would need more than the available memory
    (``memory`` bytes; default :func:`available_memory`).
    """
    n = particles.n
    if n > MAX_PARTICLES:
        raise ParameterError(f"{n} particles: a run holds at most {MAX_PARTICLES:.0e} (use a larger spacing L0 or a "
                             "smaller domain)")
    need = neighbour_memory(particles, radius, n_groups)
    have = available_memory() if memory is None else memory
    if have is not None and need > have:
        raise ParameterError(f"{n} particles need about {need / 1e9:.3g} GB for their neighbour lists (pairs within "
                             f"{radius:.3g} m), more than the {have / 1e9:.3g} GB available: use a larger spacing L0 "
                             "or a smaller domain")
    return need
