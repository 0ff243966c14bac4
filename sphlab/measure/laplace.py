"""Surface tension from drop pressures (Young–Laplace) and the virial pressure.

Young–Laplace: ``ΔP = γ/R`` in 2D (a cylinder, per unit depth) and
``ΔP = 2γ/R`` in 3D. In a pairwise-force fluid the interior pressure is
``P = ⟨P_EOS⟩ + P_vir`` with ``P_vir = (1/(d V)) Σ_{i<j} r_ij·F_ij``
(formulas.md, "Pressure of a pairwise-force fluid (virial)").

Units SI: m, N (N/m per unit depth in 2D), Pa, N/m.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import ParameterError
from ..validation import check_array, check_int, check_nonnegative, check_positive

__all__ = ["virial_pressure", "bulk_mask", "young_laplace_surface_tension", "laplace_slope",
           "LaplaceFit"]


def _check_dim(dim) -> int:
    return check_int("dim", dim, 2, 3)


def virial_pressure(dx_pairs, force_pairs, volume: float, dim: int) -> float:
    """Virial (pair-force) pressure ``(1/(d V)) Σ r_ij·F_ij`` of a region.

    Parameters
    ----------
    dx_pairs : array_like, shape (m, dim)
        ``x_i − x_j`` (m) of every pair ``i < j`` counted once, both
        particles inside the region (chosen by the caller).
    force_pairs : array_like, shape (m, dim)
        Pair force on ``i`` from ``j`` (N; in 2D per unit depth, N/m).
        Repulsion (force along ``x_i − x_j``) gives a positive pressure.
    volume : float
        Region volume (m³; in 2D its area, m²), > 0.
    dim : int
        Dimension, 2 or 3.

    Returns
    -------
    float
        Virial pressure (Pa).
    """
    d = _check_dim(dim)
    dx = check_array("dx_pairs", dx_pairs, shape=(-1, d))
    f = check_array("force_pairs", force_pairs, shape=(-1, d))
    if dx.shape != f.shape:
        raise ParameterError(f"dx_pairs and force_pairs must have the same shape, got {dx.shape} "
                             f"and {f.shape}")
    v = check_positive("volume", volume, "m^dim")
    return float(np.einsum("ij,ij->", dx, f) / (d * v))


def bulk_mask(positions, center, radius: float, margin: float) -> np.ndarray:
    """Particles at least ``margin`` inside a circular/spherical drop.

    Parameters
    ----------
    positions : array_like, shape (n, d), d in {2, 3}
        Particle positions (m).
    center : array_like, shape (d,)
        Drop centre (m).
    radius : float
        Drop radius (m), > 0.
    margin : float
        Distance from the surface (m), in [0, radius).

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
        ``|x − center| <= radius − margin``.
    """
    pos = check_array("positions", positions, shape=(-1, -1))
    if pos.shape[1] not in (2, 3):
        raise ParameterError(f"positions must have shape (n, 2) or (n, 3), got {pos.shape}")
    c = check_array("center", center, shape=(pos.shape[1],))
    r = check_positive("radius", radius, "m")
    m = check_nonnegative("margin", margin, "m")
    if m >= r:
        raise ParameterError(f"margin must lie in [0, radius) = [0, {r:g}) m, got {m:g}")
    return np.linalg.norm(pos - c, axis=1) <= r - m


def young_laplace_surface_tension(delta_p, radius, dim: int):
    """Surface tension from a drop's pressure jump: ``γ = ΔP R`` (2D) or ``ΔP R/2`` (3D).

    Parameters
    ----------
    delta_p : float or array_like
        Inside minus outside pressure (Pa).
    radius : float or array_like
        Drop radius (m), > 0.
    dim : int
        2 or 3.

    Returns
    -------
    float or numpy.ndarray
        Surface tension (N/m).
    """
    d = _check_dim(dim)
    dp = np.asarray(check_array("delta_p", delta_p), dtype=float)
    r = np.asarray(check_array("radius", radius), dtype=float)
    if np.any(r <= 0.0):
        raise ParameterError(f"radius must be > 0 m (valid range: (0, inf)), got {r.min():g}")
    if dp.shape != r.shape and dp.ndim and r.ndim:
        raise ParameterError(f"delta_p and radius must be scalars or of equal shape, got {dp.shape} and {r.shape}")
    g = dp * r / (d - 1)
    return float(g) if g.ndim == 0 else g


class LaplaceFit(NamedTuple):
    """Least-squares fit of ``P = γ · (d−1)/R + P0``.

    Attributes
    ----------
    gamma : float
        Slope, the surface tension (N/m).
    gamma_std_err : float
        Its standard error (N/m).
    intercept : float
        ``P0`` (Pa): the outside pressure when absolute pressures are given, ~0 for ΔP.
    r2 : float
        Coefficient of determination.
    """

    gamma: float
    gamma_std_err: float
    intercept: float
    r2: float


def laplace_slope(pressures, radii, dim: int) -> LaplaceFit:
    """Surface tension as the slope of pressure against curvature.

    Fits ``P = γ x + P0`` with ``x = 1/R`` (2D) or ``x = 2/R`` (3D) by ordinary
    least squares.

    Parameters
    ----------
    pressures : array_like, shape (n,)
        ``ΔP`` or interior pressures (Pa) of ``n >= 3`` drops.
    radii : array_like, shape (n,)
        Their radii (m), > 0, not all equal.
    dim : int
        2 or 3.

    Returns
    -------
    LaplaceFit
        ``(gamma, gamma_std_err, intercept, r2)``.
    """
    d = _check_dim(dim)
    p = check_array("pressures", pressures, shape=(-1,))
    r = check_array("radii", radii, shape=(-1,))
    if p.shape != r.shape:
        raise ParameterError(f"pressures and radii must have the same length, got {p.size} and {r.size}")
    if p.size < 3:
        raise ParameterError(f"laplace_slope needs at least 3 drops (valid range: n >= 3), got {p.size}")
    if np.any(r <= 0.0):
        raise ParameterError(f"radii must be > 0 m (valid range: (0, inf)), got min {r.min():g}")
    x = (d - 1) / r
    xm = x.mean()
    sxx = float(np.sum((x - xm) ** 2))
    if sxx <= 1e-24 * float(np.sum(x * x)):
        raise ParameterError("radii must not all be equal")
    slope = float(np.sum((x - xm) * (p - p.mean())) / sxx)
    icpt = float(p.mean() - slope * xm)
    res = p - (slope * x + icpt)
    ss_res = float(res @ res)
    ss_tot = float(np.sum((p - p.mean()) ** 2))
    se = float(np.sqrt(ss_res / (p.size - 2) / sxx))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    return LaplaceFit(gamma=slope, gamma_std_err=se, intercept=icpt, r2=r2)
