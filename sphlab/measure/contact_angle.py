"""Contact angles from a circle fitted to free-surface particles (2D).

Following Bao et al., the liquid particles of the first ``exclude_layers``
(default 3) layers next to a wall are left out of the fit (they reorganise
constantly under the wall forces); a circle is fitted to the remaining
free-surface particles of the interface and intersected with the wall line.
The angle is measured **through the liquid** (formulas.md, "Contact angle
from a fitted circle"): ``θ = arccos(t_w · t_i)`` with ``t_w`` the wall
direction under the liquid and ``t_i`` the interface tangent at the contact
point, oriented away from the wall into the fluid side.

Lengths in metres, angles in degrees.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..validation import (check_array, check_choice, check_nonnegative, check_positive,
                          check_real, check_vector)
from .circle import CircleFit, SphereFit, fit_circle, fit_sphere
from .surface import boundary_ring, free_surface

__all__ = ["contact_angle_from_circle", "sessile_contact_angle", "capillary_contact_angles",
           "sessile_contact_angle_3d", "SessileResult", "SessileResult3D", "CapillaryResult"]


def _unit(name: str, v) -> np.ndarray:
    v = check_vector(name, v, 2)
    n = float(np.hypot(*v))
    if n == 0.0:
        raise ParameterError(f"{name} must be a non-zero vector, got {v.tolist()}")
    return v / n


def _intersect_line(circle: CircleFit, point: np.ndarray, tangent: np.ndarray,
                    near: np.ndarray) -> np.ndarray:
    """Intersection of ``circle`` with the line ``point + t·tangent`` nearest to ``near``."""
    q = point - circle.anchor
    k = circle.curvature
    # a straight (or all but straight) interface parallel to the wall: the roots below would be rounding
    # noise (a contact point 1e16 m away, an angle of 0) rather than the exact zeros they test for
    if abs(circle.normal @ tangent) < 1e-9 and abs(k) * (np.linalg.norm(q) + 1e-300) < 1e-9:
        raise ParameterError("the fitted interface is (nearly) parallel to the wall line; "
                             "the contact angle is undefined")
    a = 0.5 * k
    b = k * (q @ tangent) - circle.normal @ tangent
    c = 0.5 * k * (q @ q) - circle.normal @ q
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        raise ParameterError("the fitted circle does not intersect the wall line "
                             f"(through {point.tolist()} m, direction {tangent.tolist()}); "
                             "the contact angle is undefined")
    sq = np.sqrt(disc)
    qq = -0.5 * (b + np.copysign(sq, b))         # numerically stable roots
    roots = []
    if qq != 0.0:
        roots.append(c / qq)
    if a != 0.0:
        roots.append(qq / a)
    if not roots:                                  # a line parallel to the wall
        raise ParameterError("the fitted interface is parallel to the wall line; "
                             "the contact angle is undefined")
    pts = [point + t * tangent for t in roots]
    return min(pts, key=lambda x: float(np.sum((x - near) ** 2)))


def contact_angle_from_circle(circle: CircleFit, wall_point, wall_normal, liquid_side_point,
                              near=None) -> tuple[float, np.ndarray]:
    """Contact angle, through the liquid, of a fitted circle meeting a straight wall.

    Parameters
    ----------
    circle : CircleFit
        The interface (a circle, or a straight line when ``curvature == 0``).
    wall_point : array_like, shape (2,)
        Any point of the wall's liquid-side surface line (m).
    wall_normal : array_like, shape (2,)
        Normal of the wall line; its sign is irrelevant (it is oriented
        towards ``liquid_side_point``).
    liquid_side_point : array_like, shape (2,)
        A point in the liquid close to the interface: it tells on which side
        of the wall and of the circle (inside or outside) the liquid lies.
    near : array_like, shape (2,), optional
        Of the two intersections, the one nearest to this point (m) is used;
        default ``circle.anchor`` (a point of the circle near the data).

    Returns
    -------
    angle : float
        Contact angle through the liquid (degrees, in [0, 180]).
    contact_point : numpy.ndarray, shape (2,)
        Intersection of the circle and the wall line (m).

    Raises
    ------
    ParameterError
        Bad vectors, the liquid point on the wall line or on the circle, or a
        circle that does not reach the wall line.
    """
    if not isinstance(circle, CircleFit):
        raise ParameterError(f"circle must be a CircleFit, got {type(circle).__name__}")
    w = check_vector("wall_point", wall_point, 2)
    nw = _unit("wall_normal", wall_normal)
    lp = check_vector("liquid_side_point", liquid_side_point, 2)
    nr = circle.anchor if near is None else check_vector("near", near, 2)
    side = float((lp - w) @ nw)
    if side == 0.0:
        raise ParameterError("liquid_side_point must not lie on the wall line")
    if side < 0.0:
        nw = -nw                                            # normal into the fluid
    tw = np.array([-nw[1], nw[0]])                          # wall tangent
    p = _intersect_line(circle, w, tw, nr)
    s_liq = float(circle.implicit(lp))                      # < 0: liquid inside the circle
    if s_liq == 0.0:
        raise ParameterError("liquid_side_point must not lie on the fitted circle")
    grad = circle.curvature * (p - circle.anchor) - circle.normal   # ∇G, points outwards
    nu = np.sign(s_liq) * grad                              # across the interface into the liquid
    t_wall = tw if float(tw @ nu) >= 0.0 else -tw           # wall ray under the liquid
    ti = np.array([-grad[1], grad[0]])
    ti /= np.hypot(*ti)
    t_int = ti if float(ti @ nw) >= 0.0 else -ti            # interface ray into the fluid side
    cos_t = float(np.clip(t_wall @ t_int, -1.0, 1.0))
    return float(np.degrees(np.arccos(cos_t))), p


@dataclass(frozen=True, eq=False)
class SessileResult:
    """Contact angle of a 2D sessile drop.

    Attributes
    ----------
    angle : float
        Reported angle (degrees): mean of left and right for ``side="both"``,
        else that side's angle.
    left, right : float
        Angles at the left and right contact points (degrees).
    circle : CircleFit
        The interface circle used for the angles (m): the fit to the particle
        centres, moved by ``surface_offset``.
    contact_left, contact_right : numpy.ndarray, shape (2,)
        Contact points on the line ``y = wall_y`` (m).
    n : int
        Number of free-surface particles used in the fit.
    rms : float
        RMS orthogonal fit residual (m).
    """

    angle: float
    left: float
    right: float
    circle: CircleFit
    contact_left: np.ndarray
    contact_right: np.ndarray
    n: int
    rms: float

    @property
    def base_width(self) -> float:
        """Distance between the contact points (m)."""
        return float(self.contact_right[0] - self.contact_left[0])


@dataclass(frozen=True, eq=False)
class CapillaryResult:
    """Contact angles of a 2D meniscus between two vertical walls.

    Attributes
    ----------
    left, right : float
        Contact angles through the liquid at the left and right walls (degrees).
    angle : float
        Their mean (degrees).
    apex_y : float
        Height of the fitted meniscus on the channel mid-line (m).
    contact_y_left, contact_y_right : float
        Contact-line heights on the walls (m).
    circle : CircleFit
        The interface circle used for the angles (m): the fit to the particle
        centres, moved by ``surface_offset``.
    n : int
        Number of free-surface particles used in the fit.
    rms : float
        RMS orthogonal fit residual (m).
    """

    left: float
    right: float
    angle: float
    apex_y: float
    contact_y_left: float
    contact_y_right: float
    circle: CircleFit
    n: int
    rms: float


def _positions_2d(positions) -> np.ndarray:
    return check_array("positions", positions, shape=(-1, 2))


def _surface(pos: np.ndarray, spacing: float, surface_mask, others) -> np.ndarray:
    if surface_mask is None:
        return free_surface(pos, spacing, others=others)
    m = np.asarray(surface_mask)
    if m.dtype != bool or m.shape != (pos.shape[0],):
        raise ParameterError(f"surface_mask must be a boolean array of shape ({pos.shape[0]},), "
                             f"got dtype {m.dtype} shape {m.shape}")
    return m


def _need_points(sel: np.ndarray, what: str, n_min: int = 3) -> None:
    if int(sel.sum()) < n_min:
        raise ParameterError(f"only {int(sel.sum())} free-surface particles are left for the {what} "
                             f"fit (need >= {n_min}); check spacing, exclude_layers, fit_height or the "
                             "surface mask")


def sessile_contact_angle(positions, spacing: float, wall_y: float, exclude_layers: float = 3,
                          surface_mask=None, others=None, fit_height: float | None = None,
                          side: str = "both", surface_offset: float = 0.0,
                          method: str = "taubin+geometric", loss: str = "linear",
                          outer_only: bool = False) -> SessileResult:
    """Contact angle of a 2D drop resting on the substrate surface ``y = wall_y``.

    Parameters
    ----------
    positions : array_like, shape (n, 2)
        Liquid particle positions (m); the drop is above the wall (``y > wall_y``).
    spacing : float
        Particle spacing ``L0`` (m), > 0.
    wall_y : float
        Height of the substrate's liquid-side surface (m).
    exclude_layers : float
        Particles with ``y − wall_y <= exclude_layers · spacing`` are left out
        (default 3, as in the paper), >= 0.
    surface_mask : array_like of bool, shape (n,), optional
        Precomputed free-surface mask; by default :func:`free_surface`
        (with ``others``) is called.
    others : array_like, shape (m, 2), optional
        Wall particles (m), passed to :func:`free_surface`.
    fit_height : float, optional
        Use only particles with ``y − wall_y < fit_height`` (m), > 0: a cap
        near the contact line for drops flattened by gravity.
    side : {"both", "left", "right"}
        ``"both"`` fits all selected points and reports the mean angle;
        ``"left"``/``"right"`` fit only the points on that side of the centre
        of a first all-point fit (asymmetric drops) and report that side.
    surface_offset : float
        Distance (m, >= 0) from the free-surface particle centres to the
        liquid boundary; the fitted circle is moved outwards by it before it
        is intersected with the wall (e.g. ``0.5 * spacing``). Default 0: the
        paper's measurement, a circle through the particle centres.
    method, loss : str
        Passed to :func:`~sphlab.measure.circle.fit_circle`.
    outer_only : bool
        Keep only the outermost selected particle of each angular sector (one
        spacing of arc wide) about the centre of a first fit, then fit again:
        drops the bulk particles a surface detector flags in a disordered
        liquid (they pull the circle inwards). Default False: all flagged
        particles, the paper's measurement.

    Returns
    -------
    SessileResult

    Notes
    -----
    With one circle and a flat wall ``cos θ = (wall_y − y_c)/R`` and the left
    and right angles are equal; they differ only through numerical noise.
    """
    pos = _positions_2d(positions)
    h = check_positive("spacing", spacing, "m")
    wy = check_real("wall_y", wall_y, "m")
    ex = check_nonnegative("exclude_layers", exclude_layers)
    side = check_choice("side", side, ("both", "left", "right"))
    if fit_height is not None:
        fit_height = check_positive("fit_height", fit_height, "m")
    off = check_nonnegative("surface_offset", surface_offset, "m")
    surf = _surface(pos, h, surface_mask, others)
    dy = pos[:, 1] - wy
    sel = surf & (dy > ex * h)
    if fit_height is not None:
        sel &= dy < fit_height
    _need_points(sel, "sessile-drop")
    pts = pos[sel]
    circle = fit_circle(pts, method=method, loss=loss)
    if outer_only and np.isfinite(circle.radius):
        ring, _ = boundary_ring(pts, circle.center, max(8, int(2.0 * math.pi * circle.radius / h)))
        _need_points(np.ones(ring.size, bool), "outer-ring")
        pts = pts[ring]
        circle = fit_circle(pts, method=method, loss=loss)
    if side != "both":
        xc = circle.center[0] if np.isfinite(circle.radius) else circle.anchor[0]
        half = pts[:, 0] < xc if side == "left" else pts[:, 0] > xc
        _need_points(half, f"{side}-side")
        pts = pts[half]
        circle = fit_circle(pts, method=method, loss=loss)
    # the drop lies inside its circle: a point just inside the anchor is liquid
    eps = 1e-3 * min(h, circle.radius)
    liquid = circle.anchor + eps * circle.normal
    if liquid[1] <= wy:
        raise ParameterError("the fitted circle is not above the wall: check wall_y and the positions")
    if off > 0.0:
        circle = circle.offset(off)
    wall_point = np.array([0.0, wy])
    nrm = np.array([0.0, 1.0])
    xmin, xmax = pts[:, 0].min(), pts[:, 0].max()
    left, cl = contact_angle_from_circle(circle, wall_point, nrm, liquid, near=[xmin, wy])
    right, cr = contact_angle_from_circle(circle, wall_point, nrm, liquid, near=[xmax, wy])
    if cl[0] > cr[0]:
        raise ParameterError("could not separate the left and right contact points "
                             "(the fitted points lie on one side of the drop only)")
    angle = 0.5 * (left + right) if side == "both" else (left if side == "left" else right)
    return SessileResult(angle=angle, left=left, right=right, circle=circle, contact_left=cl,
                         contact_right=cr, n=int(pts.shape[0]), rms=circle.rms)


def _channel(positions, spacing, x_left, x_right) -> tuple[np.ndarray, float, float, float]:
    """Checked 2D positions, spacing and the two wall surfaces of a channel (m)."""
    xl = check_real("x_left", x_left, "m")
    xr = check_real("x_right", x_right, "m")
    if not xr > xl:
        raise ParameterError(f"x_right must be > x_left (m), got x_left={xl:g}, x_right={xr:g}")
    return _positions_2d(positions), check_positive("spacing", spacing, "m"), xl, xr


def _column_tops(pos: np.ndarray, h: float, xl: float, xr: float) -> tuple[np.ndarray, np.ndarray]:
    """Each particle's ``h``-wide column between the walls, and the highest liquid particle of each (m)."""
    x, y = pos[:, 0], pos[:, 1]
    inside = (x > xl) & (x < xr)
    nbin = int(np.ceil((xr - xl) / h))
    b = np.clip(((x - xl) / h).astype(np.int64), 0, nbin - 1)
    top = np.full(nbin, -np.inf)
    np.maximum.at(top, b[inside], y[inside])
    return b, top


def meniscus_profile(positions, spacing: float, x_left: float, x_right: float) -> tuple[np.ndarray, np.ndarray]:
    """Height of the meniscus across a channel: the highest liquid particle of each ``spacing``-wide column.

    Parameters
    ----------
    positions : array_like, shape (n, 2)
        Liquid particle positions (m).
    spacing : float
        Particle spacing ``L0`` (m), > 0: the column width.
    x_left, x_right : float
        Liquid-side surfaces of the two walls (m), ``x_left < x_right``.

    Returns
    -------
    x, height : ndarray
        Column centres (m) and the height of their highest particle (m; ``-inf`` for an empty
        column). Averaged over a steady window (and against the distance from a wall) it shows
        where between the walls a meniscus bends — what the circle fit of
        :func:`capillary_contact_angles` summarises by one angle per wall.
    """
    pos, h, xl, xr = _channel(positions, spacing, x_left, x_right)
    _, top = _column_tops(pos, h, xl, xr)
    return xl + h * (np.arange(top.size) + 0.5), top


def capillary_contact_angles(positions, spacing: float, x_left: float, x_right: float,
                             exclude_layers: float = 3, surface_mask=None, others=None,
                             depth: float | None = None, surface_offset: float = 0.0,
                             method: str = "taubin+geometric",
                             loss: str = "linear") -> CapillaryResult:
    """Contact angles of the meniscus on top of a liquid column between two vertical walls.

    Parameters
    ----------
    positions : array_like, shape (n, 2)
        Liquid particle positions (m); the liquid fills ``x_left < x < x_right``
        below the meniscus.
    spacing : float
        Particle spacing ``L0`` (m), > 0.
    x_left, x_right : float
        Liquid-side surfaces of the left and right walls (m), ``x_left < x_right``.
    exclude_layers : float
        Particles within ``exclude_layers · spacing`` of either wall are left
        out of the fit (default 3, as in the paper), >= 0.
    surface_mask : array_like of bool, shape (n,), optional
        Precomputed free-surface mask; else :func:`free_surface` with ``others``.
    others : array_like, shape (m, 2), optional
        Wall particles (m), passed to :func:`free_surface`.
    depth : float, optional
        A free-surface particle belongs to the meniscus when it is within
        ``depth`` (m) of the highest liquid particle of its ``spacing``-wide
        column (default ``2 · spacing``); this drops surface particles at the
        bottom of the column or around bubbles.
    surface_offset : float
        Distance (m, >= 0) from the free-surface particle centres to the
        liquid boundary; the fitted circle is moved towards the vapour by it
        before the intersection (e.g. ``0.5 * spacing``). Default 0 (the
        paper's measurement).
    method, loss : str
        Passed to :func:`~sphlab.measure.circle.fit_circle`.

    Returns
    -------
    CapillaryResult
        A flat meniscus gives 90°; a meniscus concave up (liquid climbing the
        walls, wetting) gives < 90°, convex up (non-wetting) > 90°.
    """
    pos, h, xl, xr = _channel(positions, spacing, x_left, x_right)
    ex = check_nonnegative("exclude_layers", exclude_layers)
    if 2.0 * ex * h >= xr - xl:
        raise ParameterError(f"exclude_layers*spacing ({ex * h:g} m) must be less than half the "
                             f"channel width ({0.5 * (xr - xl):g} m)")
    dep = 2.0 * h if depth is None else check_positive("depth", depth, "m")
    off = check_nonnegative("surface_offset", surface_offset, "m")
    surf = _surface(pos, h, surface_mask, others)
    x, y = pos[:, 0], pos[:, 1]
    inside = (x > xl) & (x < xr)
    b, top = _column_tops(pos, h, xl, xr)
    sel = surf & inside & (x > xl + ex * h) & (x < xr - ex * h) & (y >= top[b] - dep)
    _need_points(sel, "meniscus")
    pts = pos[sel]
    circle = fit_circle(pts, method=method, loss=loss)
    # liquid is below the meniscus: a point just under the anchor (mid-meniscus)
    eps = 1e-3 * min(h, circle.radius, xr - xl)
    liquid = circle.anchor - np.array([0.0, eps])
    if off > 0.0:
        circle = circle.offset(off if circle.implicit(liquid) < 0.0 else -off)
    nrm = np.array([1.0, 0.0])
    i_l, i_r = np.argmin(pts[:, 0]), np.argmax(pts[:, 0])
    left, cl = contact_angle_from_circle(circle, [xl, 0.0], nrm, liquid, near=[xl, pts[i_l, 1]])
    right, cr = contact_angle_from_circle(circle, [xr, 0.0], nrm, liquid, near=[xr, pts[i_r, 1]])
    xm = 0.5 * (xl + xr)
    apex = _intersect_line(circle, np.array([xm, 0.0]), np.array([0.0, 1.0]),
                           np.array([xm, circle.anchor[1]]))
    return CapillaryResult(left=left, right=right, angle=0.5 * (left + right), apex_y=float(apex[1]),
                           contact_y_left=float(cl[1]), contact_y_right=float(cr[1]), circle=circle,
                           n=int(pts.shape[0]), rms=circle.rms)


@dataclass
class SessileResult3D:
    """Contact angle of a 3D sessile drop from a fitted sphere.

    Attributes
    ----------
    angle : float
        Contact angle through the liquid (degrees): ``cos θ = (z_w − z_c)/R``.
    sphere : SphereFit
        The sphere fitted to the free-surface particles (m).
    base_radius : float
        Radius of the circle where the sphere meets the wall plane (m).
    n : int
        Number of free-surface particles used in the fit.
    rms : float
        RMS orthogonal fit residual (m).
    """

    angle: float
    sphere: SphereFit
    base_radius: float
    n: int
    rms: float


def sessile_contact_angle_3d(positions, spacing: float, wall_z: float, exclude_layers: float = 3,
                             surface_mask=None, others=None, method: str = "taubin+geometric",
                             loss: str = "linear") -> SessileResult3D:
    """Contact angle of a 3D drop resting on the plane ``z = wall_z``: a sphere fit (paper §3.2 in 3D).

    Parameters
    ----------
    positions : array_like, shape (n, 3)
        Liquid particle positions (m); the drop is above the wall (``z > wall_z``).
    spacing : float
        Particle spacing ``L0`` (m), > 0.
    wall_z : float
        Height of the substrate's liquid-side surface (m).
    exclude_layers : float
        Particles with ``z − wall_z <= exclude_layers · spacing`` are left out
        of the fit (default 3, as in the paper), >= 0.
    surface_mask : array_like of bool, shape (n,), optional
        Precomputed free-surface mask; by default :func:`free_surface` (with ``others``).
    others : array_like, shape (m, 3), optional
        Wall particles (m), passed to :func:`free_surface`.
    method, loss : str
        Passed to :func:`~sphlab.measure.circle.fit_sphere`.

    Returns
    -------
    SessileResult3D

    Notes
    -----
    A spherical cap of radius R whose centre is at height ``z_c`` meets the
    plane ``z = z_w`` at the angle ``θ = arccos((z_w − z_c)/R)`` measured
    through the liquid (90° for a hemisphere, < 90° when the centre is below
    the plane).
    """
    pos = check_array("positions", positions, shape=(-1, 3))
    h = check_positive("spacing", spacing, "m")
    wz = check_real("wall_z", wall_z, "m")
    ex = check_nonnegative("exclude_layers", exclude_layers)
    surf = _surface(pos, h, surface_mask, others)
    sel = surf & (pos[:, 2] - wz > ex * h)
    _need_points(sel, "sphere", n_min=4)
    sphere = fit_sphere(pos[sel], method=method, loss=loss)
    c = (wz - float(sphere.center[2])) / sphere.radius
    if c <= -1.0:
        raise ParameterError("the fitted sphere does not reach the wall plane: check wall_z and the positions")
    c = min(c, 1.0)
    base = sphere.radius * float(np.sqrt(max(0.0, 1.0 - c * c)))
    return SessileResult3D(angle=float(np.degrees(np.arccos(c))), sphere=sphere, base_radius=base,
                           n=int(sel.sum()), rms=sphere.rms)
