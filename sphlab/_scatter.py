"""Scatter-add helpers: pair contributions summed onto particles.

``np.bincount`` with weights is several times faster than ``np.add.at``.
When the index is a pair group's sorted ``i`` (a
:class:`~sphlab.neighbours.SortedIndex`), each particle's pairs are one
contiguous run and ``np.add.reduceat`` sums them ≈ 5× faster still
(bincount's consecutive updates of one bin wait on each other).
Vector values are scattered one component at a time, without (n_pairs, d)
temporaries.
"""
from __future__ import annotations

import numpy as np


def _sum_into(out: np.ndarray, idx: np.ndarray, values: np.ndarray, sign: float = 1.0,
              scale: float = 1.0) -> None:
    """``out[idx] += sign * scale * values`` for a 1D ``out`` (or a 1D column view).

    ``scale`` is a scalar applied to the per-particle sums (cheaper than
    scaling every pair value).
    """
    f = sign * scale
    if getattr(idx, "_sorted", False) and values.shape[0] == idx.shape[0]:
        starts, rows = idx.segments
        sums = np.add.reduceat(values, starts)
        if f != 1.0:
            sums *= f
        out[rows] += sums
        return
    sums = np.bincount(idx, weights=values, minlength=out.shape[0])
    if f != 1.0:
        sums *= f
    out += sums


def scatter_scalar(out: np.ndarray, idx: np.ndarray, values: np.ndarray) -> None:
    """out[idx] += values, summing repeated indices."""
    if idx.size:
        _sum_into(out, idx, np.asarray(values))


def scatter_vector(out: np.ndarray, idx: np.ndarray, values: np.ndarray) -> None:
    """out[idx, :] += values (rows), summing repeated indices."""
    if idx.size:
        for k in range(out.shape[1]):
            _sum_into(out[:, k], idx, values[:, k])


def scatter_pair_vector(out: np.ndarray, i: np.ndarray, j: np.ndarray, f_ij: np.ndarray,
                        wi, wj) -> None:
    """Antisymmetric pair update: ``out[i] += wi f_ij`` and ``out[j] -= wj f_ij``.

    ``wi``/``wj`` are per-pair weights (or ``None`` to skip that side, e.g.
    a solid ``j`` that is not moved by the force).
    """
    if i.size == 0:
        return
    wi = None if wi is None else np.asarray(wi)
    wj = None if wj is None else np.asarray(wj)
    for k in range(out.shape[1]):
        fk = f_ij[:, k]
        if wi is not None:
            _sum_into(out[:, k], i, fk * wi)
        if wj is not None:
            _sum_into(out[:, k], j, fk * wj, sign=-1.0)


def scatter_weighted(out: np.ndarray, idx: np.ndarray, values: np.ndarray, weight, sign: float) -> None:
    """``out[idx] += sign * weight * values`` with ``weight`` a scalar or per-pair array."""
    if np.ndim(weight) == 0:
        _sum_into(out, idx, values, sign, float(weight))
    else:
        _sum_into(out, idx, values * weight, sign)


def scatter_gradient(out: np.ndarray, pg, s: np.ndarray, mi, mj, symmetric: bool) -> None:
    """The kernel-gradient form of paper Eqs. 9–10: ``a_i −= Σ_j m_j s_ij ∇_i W_ij``.

    With ``symmetric`` (fluid–fluid pairs) also ``a_j += m_i s_ij ∇_i W_ij``.
    ``mi``/``mj`` are scalars or per-pair arrays (:meth:`StepContext.pair_masses`).
    """
    if len(pg) == 0:
        return
    # ∇W not needed on its own: s·F once, then one product per component (one temporary at a time)
    sf, g = (s, pg.gradW) if pg.has_gradW else (s * pg.F, pg.dx)
    for k in range(out.shape[1]):
        fk = sf * g[:, k]
        scatter_weighted(out[:, k], pg.i, fk, mj, -1.0)
        if symmetric:
            scatter_weighted(out[:, k], pg.j, fk, mi, 1.0)


def scatter_pair_weighted(out: np.ndarray, pg, f_ij: np.ndarray, mi, mj, symmetric: bool) -> None:
    """``out[i] += m_j f_ij`` and, with ``symmetric``, ``out[j] −= m_i f_ij`` (f_ij: (n_pairs, d))."""
    if len(pg) == 0:
        return
    for k in range(out.shape[1]):
        fk = f_ij[:, k]
        scatter_weighted(out[:, k], pg.i, fk, mj, 1.0)
        if symmetric:
            scatter_weighted(out[:, k], pg.j, fk, mi, -1.0)
