"""Overlays on a particle plot: fitted circles, sphere sections, contact points and angles."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, ParameterTypeError


def _circle_of(obj):
    """(center, radius, anchor, normal) of a CircleFit-like object or a result holding one."""
    c = obj
    if not hasattr(c, "radius") and hasattr(c, "circle"):
        c = c.circle
    if not hasattr(c, "radius"):
        raise ParameterTypeError(f"expected a circle fit (an object with center and radius), got {type(obj).__name__}")
    r = float(c.radius)
    center = np.asarray(getattr(c, "center", np.full(2, np.nan)), dtype=float)[:2]
    anchor = getattr(c, "anchor", None)
    normal = getattr(c, "normal", None)
    anchor = None if anchor is None else np.asarray(anchor, dtype=float)[:2]
    normal = None if normal is None else np.asarray(normal, dtype=float)[:2]
    return center, r, anchor, normal


@dataclass
class _Section:
    center: np.ndarray
    radius: float


def sphere_section(sphere, axis: int = 1, at: float = 0.0):
    """The circle (for :func:`draw_circle_fit`) where a fitted sphere (a
    :class:`~sphlab.measure.SphereFit` or a result's ``.sphere``) meets the plane ``x[axis] = at`` (m); its centre in
    the two other axes, in order.
    """
    sp = getattr(sphere, "sphere", sphere)
    c = np.asarray(sp.center, dtype=float)
    d = float(at) - c[int(axis)]
    if abs(d) >= sp.radius:
        raise ParameterError(f"the plane x[{axis}] = {at:g} m does not cut the sphere (radius {sp.radius:g} m)")
    rest = [k for k in range(3) if k != int(axis)]
    return _Section(center=c[rest], radius=float(np.sqrt(sp.radius ** 2 - d * d)))


def draw_circle_fit(ax, fit, color: str = "crimson", lw: float = 1.5, ls: str = "--",
                    label: str | None = "fitted circle", center: bool = True):
    """Overlay a fitted circle, or the straight line of an infinite radius, on ``ax``.

    ``fit`` is a :class:`sphlab.measure.CircleFit`, a result holding one as ``.circle``, or any object with
    ``center`` and ``radius`` (m) (``anchor``/``normal`` for a line). ``label`` (None: no legend entry) gets the
    radius in mm; ``center`` marks the centre. Returns ``ax``.
    """
    from matplotlib.patches import Circle
    c, r, anchor, normal = _circle_of(fit)
    if np.isfinite(r) and r > 0 and np.all(np.isfinite(c)):
        lab = None if label is None else f"{label} (R = {r * 1e3:.3g} mm)"
        ax.add_patch(Circle(tuple(c), r, fill=False, color=color, lw=lw, ls=ls, label=lab))
        if center:
            ax.plot([c[0]], [c[1]], marker="+", color=color, ms=8, ls="none")
    elif anchor is not None and normal is not None:
        tangent = np.array([-normal[1], normal[0]])
        ax.axline(tuple(anchor), tuple(anchor + tangent), color=color, lw=lw, ls=ls,
                  label=None if label is None else f"{label} (straight)")
    else:
        raise ParameterError("the fit has no finite centre and radius and no anchor/normal to draw a line")
    return ax


def _contact_points(result, circle):
    """[(point, wall_normal_into_liquid, angle_deg, side)] of a contact-angle result."""
    c, r, anchor, normal = circle
    out = []
    if hasattr(result, "contact_left") and hasattr(result, "contact_right"):
        # sessile drop on a horizontal wall: liquid above
        for side in ("left", "right"):
            pt = np.asarray(getattr(result, f"contact_{side}"), dtype=float)[:2]
            out.append((pt, np.array([0.0, 1.0]), float(getattr(result, side)), side))
        return out
    if hasattr(result, "contact_y_left") and hasattr(result, "contact_y_right"):
        # meniscus between two vertical walls: the contact x follows from the circle
        for side, sgn in (("left", -1.0), ("right", 1.0)):
            y = float(getattr(result, f"contact_y_{side}"))
            if np.isfinite(r) and np.all(np.isfinite(c)):
                dx = np.sqrt(max(r * r - (y - c[1]) ** 2, 0.0))
                x = c[0] + sgn * dx
            elif anchor is not None and normal is not None and abs(normal[0]) < 1.0:
                # straight line n·(p − a) = 0 solved for x
                x = anchor[0] - normal[1] * (y - anchor[1]) / normal[0] if abs(normal[0]) > 1e-12 else anchor[0]
            else:
                raise ParameterError("cannot locate the contact points of this result")
            out.append((np.array([x, y]), np.array([-sgn, 0.0]), float(getattr(result, side)), side))
        return out
    raise ParameterTypeError("result must have contact_left/contact_right (SessileResult) or "
                             "contact_y_left/contact_y_right (CapillaryResult)")


def _rays(point, circle, nw, theta):
    """Unit wall ray and interface ray at a contact point, their included angle closest to ``theta``."""
    c, r, anchor, normal = circle
    if np.isfinite(r) and np.all(np.isfinite(c)):
        radial = point - c
        ti = np.array([-radial[1], radial[0]])
    else:
        ti = np.array([-normal[1], normal[0]])
    ti = ti / np.hypot(*ti)
    if ti @ nw < 0:
        ti = -ti
    tw = np.array([-nw[1], nw[0]])
    best = min((tw, -tw), key=lambda w: abs(np.degrees(np.arccos(np.clip(w @ ti, -1, 1))) - theta))
    return best, ti


def draw_contact_angle(ax, result, length: float | None = None, color: str = "black",
                       circle: bool = True, fontsize: str = "small"):
    """Mark the contact points and angles (deg) of a contact-angle result on ``ax``.

    At each contact point: the wall ray under the liquid, the interface tangent, an arc and the angle.
    ``result`` is a :class:`~sphlab.measure.SessileResult` (``contact_left``/``contact_right``, m) or a
    :class:`~sphlab.measure.CapillaryResult` (``contact_y_left``/``contact_y_right``), each with ``.circle``;
    ``length`` (m) of the rays defaults to 0.35 × the radius, at most a quarter of the axes' width; ``circle``
    draws the fit too (:func:`draw_circle_fit`). Returns ``ax``.
    """
    from matplotlib.patches import Arc
    circ = _circle_of(result)
    if circle:
        draw_circle_fit(ax, result)
    x0, x1 = ax.get_xlim()
    width = abs(x1 - x0) if ax.has_data() else np.inf
    if length is None:
        r = circ[1]
        length = 0.35 * r if np.isfinite(r) else 0.1 * width
        if np.isfinite(width) and width > 0:
            length = min(length, 0.25 * width)
        if not np.isfinite(length) or length <= 0:
            length = 1e-3
    for pt, nw, theta, side in _contact_points(result, circ):
        tw, ti = _rays(pt, circ, nw, theta)
        for ray in (tw, ti):
            ax.plot([pt[0], pt[0] + length * ray[0]], [pt[1], pt[1] + length * ray[1]], color=color, lw=1.2)
        a_w = np.degrees(np.arctan2(tw[1], tw[0]))
        a_i = np.degrees(np.arctan2(ti[1], ti[0]))
        ccw = (a_i - a_w) % 360.0
        t1, t2 = (a_w, a_i) if ccw <= 180.0 else (a_i, a_w)
        ax.add_patch(Arc(tuple(pt), length, length, theta1=t1, theta2=t2, color=color, lw=1.0))
        mid = np.radians(t1 + 0.5 * ((t2 - t1) % 360.0))
        lab = pt + 0.75 * length * np.array([np.cos(mid), np.sin(mid)])
        ax.annotate(f"{theta:.1f}°", xy=tuple(lab), ha="center", va="center", color=color, fontsize=fontsize,
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.7})
        ax.plot([pt[0]], [pt[1]], marker="o", ms=4, color=color, ls="none")
    return ax

