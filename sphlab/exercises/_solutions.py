"""Reference answers of the exercises, computed with sphlab itself.

Kept out of the check messages: a check says right or wrong and gives a hint,
never the number. Teachers can call these functions directly.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..kernels import Gaussian, make_kernel
from ..timestep import TimeStep

#: surface measure of the unit sphere in d dimensions (the "2" of 1D counts both sides)
_SPHERE = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}


def kernel_integral(kernel: str = "gaussian", dim: int = 2, h: float = 1.0, sigma: float | None = None) -> float:
    """``∫ W dV`` of a kernel over its support (dimensionless), by radial quadrature.

    ``sigma`` replaces the kernel's normalisation constant (e.g. the 1D
    factor ``1/(√π h)`` used in 2D), in m^-d.
    """
    from scipy.integrate import quad
    k = make_kernel(kernel, h, dim)
    s = k.sigma if sigma is None else float(sigma)
    val, _ = quad(lambda r: s * float(k.w(np.array([r / h]))[0]) * _SPHERE[dim] * r ** (dim - 1),
                  0.0, k.support, limit=200, epsabs=1e-14, epsrel=1e-12)
    return float(val)


def gaussian_sigma(h: float, dim: int) -> float:
    """Normalisation factor of the Gaussian kernel in ``dim`` dimensions (m^-dim)."""
    return Gaussian(h, dim).sigma


def kernel_derivative(r: float, h: float, kernel: str = "gaussian", dim: int = 2) -> float:
    """dW/dr (m^-(d+1)) at distance ``r`` (m)."""
    return float(make_kernel(kernel, h, dim).derivative(r))


def kernel_support(h: float, kernel: str = "gaussian") -> float:
    """Support radius q_max·h (m)."""
    return make_kernel(kernel, h, 1).support


@lru_cache(maxsize=64)
def lattice_neighbour_counts(h_over_L0: float, kernel: str = "gaussian", dim: int = 2) -> tuple[int, int]:
    """Neighbours of a bulk particle on a square/cubic lattice: ``(r < support, r <= support)``.

    Counts the other lattice points (self excluded) inside the kernel support
    ``q_max·h``; the two numbers differ when lattice points lie exactly on the
    support circle (there ``W = 0``, so both counts are defensible).
    """
    R = make_kernel(kernel, float(h_over_L0), dim).support      # in units of L0
    n = int(math.ceil(R)) + 1
    axes = np.arange(-n, n + 1)
    grid = np.stack(np.meshgrid(*([axes] * dim), indexing="ij"), axis=-1).reshape(-1, dim)
    r2 = np.sum(grid * grid, axis=1).astype(float)
    r2 = r2[r2 > 0]
    tol = 1e-9 * R * R
    return int(np.count_nonzero(r2 < R * R - tol)), int(np.count_nonzero(r2 <= R * R + tol))


def hydrostatic_pressure(rho: float, g: float, depth: float) -> float:
    """``p = ρ g d`` (Pa) at depth ``d`` (m) below a free surface at zero pressure."""
    return float(rho) * float(g) * float(depth)


def cfl_time_step(h: float, c0: float, v_max: float = 0.0) -> float:
    """The CFL limit ``C_cfl h/(c0 + v_max)`` (s) with sphlab's default Courant number."""
    return TimeStep().cfl * float(h) / (float(c0) + float(v_max))


def dam_break_scaling(t, z, a: float, g: float) -> tuple[np.ndarray, np.ndarray]:
    """Martin & Moyce's dimensionless time ``T = t √(2g/a)`` and front ``Z = z/a``."""
    t = np.asarray(t, dtype=float)
    z = np.asarray(z, dtype=float)
    return t * math.sqrt(2.0 * g / a), z / a


#: Martin & Moyce (1952), surge front of a collapsing column with n² = 2
#: (PySPH's transcription, pysph/examples/db_exp_data.py); used when the
#: package data file is absent.
_MARTIN_MOYCE = np.array([
    [0.832, 1.217], [1.219, 1.474], [1.997, 2.292], [2.547, 2.995], [3.345, 4.134],
    [4.034, 4.944], [4.418, 5.881], [5.091, 6.980], [5.685, 7.945], [6.306, 8.966],
    [6.822, 9.986], [7.439, 10.963], [8.031, 11.977], [8.633, 13.005], [9.237, 13.970]])


def martin_moyce() -> tuple[np.ndarray, np.ndarray]:
    """Martin & Moyce (1952) front data ``(T, Z)``: ``sphlab/data/martin_moyce_1952.csv`` if present."""
    try:
        from importlib.resources import files
        res = files("sphlab").joinpath("data", "martin_moyce_1952.csv")
        if res.is_file():
            rows = [ln for ln in res.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
            data = np.array([[float(v) for v in ln.split(",")[:2]] for ln in rows[1:]])
            if data.ndim == 2 and data.shape[0] >= 3:
                return data[:, 0], data[:, 1]
    except (ModuleNotFoundError, ValueError, OSError):
        pass
    return _MARTIN_MOYCE[:, 0].copy(), _MARTIN_MOYCE[:, 1].copy()
