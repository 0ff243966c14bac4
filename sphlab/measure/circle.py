"""Circle (2D) and sphere (3D) fits to scattered points.

Algebraic fits
    * ``"kasa"`` (Kåsa 1976): linear least squares on
      ``x² + y² + D x + E y + F = 0``. Cheap but **biased on short arcs**: it
      minimises ``(ρ² − R²)²`` rather than ``(ρ − R)²`` and so favours smaller
      circles; on an arc of a few tens of degrees with noise the radius (and a
      contact angle derived from it) is visibly too small.
    * ``"taubin"`` (Taubin 1991, SVD form of Chernov): nearly unbiased, robust,
      and it degrades gracefully to a straight line for collinear points.

Geometric fit
    ``"geometric"`` / ``"taubin+geometric"`` (the default; the two names are
    synonyms): :func:`scipy.optimize.least_squares` on the orthogonal distances,
    started from Taubin. The 2D circle is parametrised by a point on the curve
    near the data (offset ``δ`` along the normal), the normal direction ``φ``
    and the *signed curvature* ``κ`` (Karimäki 1991 / Chernov & Lesort 2005),
    which stays well conditioned for nearly flat arcs (``κ → 0``, a flat
    meniscus) as well as for full circles.

All lengths are in the units of the input (SI: metres).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..errors import ParameterError
from ..validation import check_array, check_choice, check_positive

__all__ = ["CircleFit", "SphereFit", "fit_circle", "fit_sphere", "circle_distances"]

_METHODS = ("kasa", "taubin", "geometric", "taubin+geometric")
_LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")


@dataclass(frozen=True, eq=False)
class CircleFit:
    """A circle (or, in the limit ``curvature = 0``, a straight line) in 2D.

    Attributes
    ----------
    center : numpy.ndarray, shape (2,)
        Centre (m). ``nan`` when the fit is an exact straight line.
    radius : float
        Radius (m); ``inf`` for a straight line.
    rms : float
        Root-mean-square orthogonal distance of the fitted points (m).
    n : int
        Number of points used.
    method : str
        Fit method that produced it.
    anchor : numpy.ndarray, shape (2,)
        A point on the circle near the data (m): the projection of the data
        centroid for algebraic fits, refined by the geometric fit.
    normal : numpy.ndarray, shape (2,)
        Unit normal at ``anchor`` pointing towards the centre.
    curvature : float
        ``1/radius`` (1/m), ``>= 0``.

    Notes
    -----
    The circle is the zero set of
    ``G(x) = (κ/2)|x − a|² − n·(x − a)`` (``a`` anchor, ``n`` normal,
    ``κ`` curvature), negative inside the circle; this form is valid for
    ``κ = 0`` too and is what the contact-angle code uses.
    """

    center: np.ndarray
    radius: float
    rms: float
    n: int
    method: str
    anchor: np.ndarray
    normal: np.ndarray
    curvature: float

    @classmethod
    def from_center_radius(cls, center, radius: float, *, rms: float = 0.0, n: int = 0,
                           method: str = "exact") -> "CircleFit":
        """Build a circle from its centre (m) and radius (m) (e.g. an exact reference)."""
        c = check_array("center", center, shape=(2,))
        r = check_positive("radius", radius, "m")
        normal = np.array([0.0, -1.0])
        anchor = c - r * normal          # the top point of the circle
        return cls(center=c.copy(), radius=r, rms=float(rms), n=int(n), method=method,
                   anchor=anchor, normal=normal, curvature=1.0 / r)

    def offset(self, distance: float) -> "CircleFit":
        """The parallel curve moved by ``distance`` (m) away from the centre.

        ``distance > 0`` grows the radius (``R + distance``), ``< 0`` shrinks
        it; a straight line moves by ``distance`` against ``normal``. Used to
        shift a circle fitted to particle centres onto the liquid boundary.
        """
        d = float(distance)
        if not np.isfinite(d):
            raise ParameterError(f"distance must be finite (m), got {d}")
        if self.curvature > 0.0 and d <= -self.radius:
            raise ParameterError(f"distance must be > -radius = {-self.radius:g} m, got {d:g}")
        anchor = self.anchor - d * self.normal
        if self.curvature > 0.0:
            radius = self.radius + d
            return CircleFit(center=self.center.copy(), radius=radius, rms=self.rms, n=self.n,
                             method=self.method, anchor=anchor, normal=self.normal.copy(),
                             curvature=1.0 / radius)
        return CircleFit(center=self.center.copy(), radius=self.radius, rms=self.rms, n=self.n,
                         method=self.method, anchor=anchor, normal=self.normal.copy(), curvature=0.0)

    def implicit(self, points) -> np.ndarray:
        """``G(x)`` of the class notes at ``points`` (shape (m, 2)): < 0 inside, > 0 outside (m)."""
        d = np.asarray(points, dtype=float) - self.anchor
        return 0.5 * self.curvature * np.einsum("...i,...i->...", d, d) - d @ self.normal

    def distance(self, points) -> np.ndarray:
        """Signed orthogonal distance of ``points`` to the circle (m), > 0 outside."""
        return circle_distances(points, self)


@dataclass(frozen=True, eq=False)
class SphereFit:
    """A sphere fitted to 3D points.

    Attributes
    ----------
    center : numpy.ndarray, shape (3,)
        Centre (m).
    radius : float
        Radius (m).
    rms : float
        RMS orthogonal distance of the points to the sphere (m).
    n : int
        Number of points used.
    method : str
        Fit method.
    """

    center: np.ndarray
    radius: float
    rms: float
    n: int
    method: str


# --------------------------------------------------------------------------- helpers
def _check_points(points, dim: int, n_min: int) -> np.ndarray:
    p = check_array("points", points, shape=(-1, dim))
    if p.shape[0] < n_min:
        raise ParameterError(f"points must contain at least {n_min} points (valid range: n >= {n_min}), "
                             f"got {p.shape[0]}")
    distinct = _distinct_up_to(p, n_min)
    if distinct < n_min:
        raise ParameterError(f"points must contain at least {n_min} distinct points (valid range: n >= {n_min}), "
                             f"got {distinct} distinct of {p.shape[0]}")
    return p


def _distinct_up_to(p: np.ndarray, k: int) -> int:
    """How many distinct rows ``p`` has, counted up to ``k``: O(k n) (a full ``np.unique`` sorts every fit's
    points, 7 % of a 200-point circle fit)."""
    head = p[:k]
    if len({tuple(r) for r in head.tolist()}) == k:     # the usual case: the first k rows already differ
        return k
    seen = np.zeros(p.shape[0], bool)
    for n in range(k):
        rest = np.flatnonzero(~seen)
        if rest.size == 0:
            return n
        seen |= np.all(p == p[rest[0]], axis=1)
    return k


def _normalise(p: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Centre on the centroid and scale to unit RMS radius (for conditioning)."""
    origin = p.mean(axis=0)
    u = p - origin
    peak = float(np.max(np.abs(u)))              # scaled first: |u|² of 1e200 m overflows, of 1e-200 m underflows
    if not np.isfinite(peak) or peak == 0.0:
        raise ParameterError("points must not all coincide (their spread is zero)")
    u = u / peak
    scale = peak * float(np.sqrt(np.mean(np.sum(u * u, axis=1))))
    return u * (peak / scale), origin, scale


def _algebraic(u: np.ndarray, method: str) -> np.ndarray:
    """Coefficients ``(A, B..., D)`` of ``A|u|² + B·u + D = 0`` in normalised coordinates."""
    z = np.sum(u * u, axis=1)
    if method == "kasa":
        m = np.column_stack([u, np.ones(len(u))])
        sol, _, rank, _ = np.linalg.lstsq(m, -z, rcond=None)
        if rank < m.shape[1]:            # Kåsa's A = 1 has no line: collinear points gave a spurious circle
            raise ParameterError("points are collinear: the Kasa fit cannot represent a straight line; use "
                                 "method='taubin' or 'taubin+geometric'")
        return np.concatenate([[1.0], sol])
    # Taubin via SVD (Chernov, "Circular and linear regression", 2010, TaubinSVD).
    zm = z.mean()
    z0 = (z - zm) / (2.0 * np.sqrt(zm))
    _, _, vt = np.linalg.svd(np.column_stack([z0, u]), full_matrices=False)
    a = vt[-1].copy()
    a[0] = a[0] / (2.0 * np.sqrt(zm))
    return np.concatenate([a, [-zm * a[0]]])


def _natural_from_algebraic(coef: np.ndarray, u: np.ndarray) -> tuple[float, float, float]:
    """``(κ, φ, δ)`` of a 2D algebraic circle: signed curvature, normal angle, anchor offset.

    The anchor, the projection of the origin (the data centroid) on the curve,
    is ``δ·(cos φ, sin φ)``; the centre is at ``anchor + (cos φ, sin φ)/κ``.
    """
    A, B, C, D = coef
    norm2 = B * B + C * C - 4.0 * A * D
    if not np.isfinite(norm2) or norm2 <= 0.0:
        raise ParameterError("points do not define a circle (degenerate algebraic fit)")
    A, B, C, D = np.array([A, B, C, D]) / np.sqrt(norm2)
    if A < 0.0:
        A, B, C, D = -A, -B, -C, -D
    g = np.hypot(B, C)                               # = sqrt(1 + 4AD) = |∇P(0)|
    if g < 1e-12:                                    # centroid at the centre: pick a direction
        m_out = u[0] / np.linalg.norm(u[0])
    else:
        m_out = np.array([B, C]) / g                 # ∇P direction (outward for A > 0)
    d0 = 2.0 * D / (1.0 + np.sqrt(max(1.0 + 4.0 * A * D, 0.0)))   # signed distance of origin
    # anchor = -d0 * m_out ; normal towards centre m = -m_out ; signed curvature k = 2A
    m = -m_out
    return 2.0 * A, float(np.arctan2(m[1], m[0])), float(d0)


def _distances_natural(params: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Signed orthogonal distances for the (κ, φ, δ) parametrisation (normalised units)."""
    k, phi, delta = params
    m = np.array([np.cos(phi), np.sin(phi)])
    w = u - delta * m
    g = 0.5 * k * np.sum(w * w, axis=1) - w @ m
    return 2.0 * g / (1.0 + np.sqrt(np.maximum(1.0 + 2.0 * k * g, 0.0)))


def circle_distances(points, circle: CircleFit) -> np.ndarray:
    """Signed orthogonal distances (m) of ``points`` (shape (m, 2)) to ``circle``, > 0 outside."""
    p = check_array("points", points, shape=(-1, 2))
    w = p - circle.anchor
    k = circle.curvature
    g = 0.5 * k * np.sum(w * w, axis=1) - w @ circle.normal
    return 2.0 * g / (1.0 + np.sqrt(np.maximum(1.0 + 2.0 * k * g, 0.0)))


def _robust_scale(res: np.ndarray) -> float:
    mad = 1.4826 * float(np.median(np.abs(res - np.median(res))))
    return max(mad, 1e-9)


def _check_loss(loss: str, f_scale):
    check_choice("loss", loss, _LOSSES)
    if f_scale is not None:
        check_positive("f_scale", f_scale, "m")


# --------------------------------------------------------------------------- public
def fit_circle(points, method: str = "taubin+geometric", loss: str = "linear",
               f_scale: float | None = None) -> CircleFit:
    """Fit a circle to 2D points.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Point coordinates (m), ``n >= 3``, finite.
    method : {"taubin+geometric", "geometric", "taubin", "kasa"}
        Fit method (see the module docstring). ``"geometric"`` and
        ``"taubin+geometric"`` are the same: geometric least squares started
        from Taubin.
    loss : {"linear", "soft_l1", "huber", "cauchy", "arctan"}
        Loss of the geometric stage, passed to
        :func:`scipy.optimize.least_squares`; use ``"soft_l1"`` to down-weight
        outliers (stray particles). Ignored by the algebraic methods.
    f_scale : float, optional
        Residual scale (m) of a robust loss; by default the robust spread
        (1.4826 × MAD) of the Taubin residuals.

    Returns
    -------
    CircleFit
        Centre (m), radius (m), RMS orthogonal residual (m), number of points.

    Raises
    ------
    ParameterError
        Fewer than 3 points, non-finite values, wrong shape, coincident points,
        unknown method or loss.
    """
    p = _check_points(points, 2, 3)
    check_choice("method", method, _METHODS)
    _check_loss(loss, f_scale)
    u, origin, scale = _normalise(p)
    coef = _algebraic(u, "kasa" if method == "kasa" else "taubin")
    k, phi, delta = _natural_from_algebraic(coef, u)
    params = np.array([k, phi, delta])
    if method in ("geometric", "taubin+geometric"):
        fs = 1.0
        if loss != "linear":
            fs = (f_scale / scale) if f_scale is not None else _robust_scale(_distances_natural(params, u))
        sol = least_squares(_distances_natural, params, args=(u,), loss=loss, f_scale=fs,
                            method="trf" if loss != "linear" else "lm", xtol=1e-12, ftol=1e-12,
                            gtol=1e-12)
        if np.all(np.isfinite(sol.x)):
            params = sol.x
    res = _distances_natural(params, u)
    k, phi, delta = (float(v) for v in params)
    m = np.array([np.cos(phi), np.sin(phi)])
    anchor_u = delta * m
    if k < 0.0:                          # make the normal point at the centre
        k, m = -k, -m
    anchor = origin + scale * anchor_u
    curvature = k / scale
    if curvature > 0.0:
        radius = 1.0 / curvature
        center = anchor + m * radius
    else:
        radius = float("inf")
        center = np.full(2, np.nan)
    return CircleFit(center=center, radius=radius, rms=float(scale * np.sqrt(np.mean(res * res))),
                     n=int(p.shape[0]), method=method, anchor=anchor, normal=m, curvature=curvature)


def fit_sphere(points, method: str = "taubin+geometric", loss: str = "linear",
               f_scale: float | None = None) -> SphereFit:
    """Fit a sphere to 3D points.

    Parameters
    ----------
    points : array_like, shape (n, 3)
        Point coordinates (m), ``n >= 4``, finite, not coplanar.
    method : {"taubin+geometric", "geometric", "taubin", "kasa"}
        Algebraic fit (``"kasa"``, ``"taubin"``) or algebraic (Taubin) then
        geometric least squares on the centre and radius.
    loss : str
        Loss of the geometric stage (see :func:`fit_circle`).
    f_scale : float, optional
        Residual scale (m) for a robust loss.

    Returns
    -------
    SphereFit
        Centre (m), radius (m), RMS orthogonal residual (m), number of points.

    Raises
    ------
    ParameterError
        Fewer than 4 points, non-finite values, wrong shape, degenerate
        (coplanar) points, unknown method or loss.
    """
    p = _check_points(points, 3, 4)
    check_choice("method", method, _METHODS)
    _check_loss(loss, f_scale)
    u, origin, scale = _normalise(p)
    coef = _algebraic(u, "kasa" if method == "kasa" else "taubin")
    A, b, D = coef[0], coef[1:4], coef[4]
    if not np.isfinite(A) or abs(A) < 1e-10 * max(np.linalg.norm(b), 1e-300):
        raise ParameterError("points do not define a sphere (coplanar or degenerate)")
    c = -b / (2.0 * A)
    r2 = float(c @ c - D / A)
    if r2 <= 0.0:
        raise ParameterError("points do not define a sphere (degenerate algebraic fit)")
    params = np.concatenate([c, [np.sqrt(r2)]])

    def resid(q):
        return np.linalg.norm(u - q[:3], axis=1) - q[3]

    if method in ("geometric", "taubin+geometric"):
        fs = 1.0
        if loss != "linear":
            fs = (f_scale / scale) if f_scale is not None else _robust_scale(resid(params))
        sol = least_squares(resid, params, loss=loss, f_scale=fs,
                            method="trf" if loss != "linear" else "lm", xtol=1e-12, ftol=1e-12,
                            gtol=1e-12)
        if np.all(np.isfinite(sol.x)):
            params = sol.x
    res = resid(params)
    return SphereFit(center=origin + scale * params[:3], radius=float(scale * abs(params[3])),
                     rms=float(scale * np.sqrt(np.mean(res * res))), n=int(p.shape[0]), method=method)
