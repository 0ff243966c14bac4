"""Reference answers of tutorial 03 (surface tension), computed with sphlab itself.

Kept out of the check messages: a check says right or wrong and gives a hint,
never the number. Teachers can call these functions directly.

Units: pressures in Pa, lengths in m, forces in N (N/m per unit depth in 2D),
γ in N/m, α1 in J.
"""
from __future__ import annotations

import numpy as np

from ..studies.calibrate import PAPER_ALPHA1
from ..measure import virial_pressure as _virial_pressure
from ..measure import young_laplace_surface_tension


def gamma_young_laplace(delta_p: float, radius: float, dim: int = 2) -> float:
    """``γ = ΔP·R`` (2D) or ``ΔP·R/2`` (3D), N/m (paper Eq. 21)."""
    return float(young_laplace_surface_tension(float(delta_p), float(radius), int(dim)))


def virial_pair_data() -> dict:
    """The tiny pair set of the virial exercise: three particles in a 2D box.

    Returns ``{"x": (3, 2) positions (m), "pairs": [(i, j), ...] with i < j,
    "force": (3, 2) force on i from j for each pair (N/m), "volume": box area (m²)}``.
    The forces are central (along ``x_i − x_j``): the first pair repels, the
    others attract.
    """
    L0 = 2.5e-5
    x = np.array([[0.0, 0.0], [1.2 * L0, 0.0], [0.3 * L0, 1.1 * L0]])
    pairs = [(0, 1), (0, 2), (1, 2)]
    mags = [+4.0e-3, -2.5e-3, -1.5e-3]          # N/m along r̂_ij; > 0 repulsive
    f = []
    for (i, j), s in zip(pairs, mags):
        d = x[i] - x[j]
        f.append(s * d / np.linalg.norm(d))
    return {"x": x, "pairs": pairs, "force": np.array(f), "volume": (3.0 * L0) ** 2}


def virial_pressure(dx_pairs, force_pairs, volume: float, dim: int = 2) -> float:
    """``P_vir = (1/(d V)) Σ_{i<j} r_ij·F_ij`` (Pa)."""
    return float(_virial_pressure(np.asarray(dx_pairs, float), np.asarray(force_pairs, float),
                                  float(volume), int(dim)))


def gamma_alpha_slope(alpha1, gamma) -> float:
    """Least-squares slope dγ/dα1 of a γ(α1) table (N/(m·J))."""
    k, _ = np.polyfit(np.asarray(alpha1, float), np.asarray(gamma, float), 1)
    return float(k)


#: γ(α1) table of docs/model.md §4 (L0 = 25 µm, h = 3 L0, R ≈ 29 L0 drops): α1 (J), γ (N/m)
TABLE_ALPHA1 = PAPER_ALPHA1
TABLE_GAMMA = (0.049, 0.143, 0.182, 0.218, 0.249, 0.289, 0.293)
