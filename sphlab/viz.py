"""Visualisation: particles, fitted circles, contact angles, time series, animations.

Matplotlib does the 2D figures; PyVista (optional, ``pip install 'sphlab[viz]'``)
renders 2D/3D particle clouds off-screen to PNG. Every function returns the
Matplotlib ``Axes`` or ``Figure`` (or the PyVista ``Plotter``) it drew on, so a
notebook or a script can adjust labels, limits or colours afterwards.

Particles are drawn as discs of their true size (diameter = particle spacing
``(m/ρ)^(1/d)`` unless ``size`` is given, in m), so a fluid looks like a
continuum at any zoom. Solid (wall) particles are drawn in grey; the colour
scale and colour bar belong to the fluid.

Fields accepted by ``field=``:

``"kind"``
    fluid (blue) / solid (grey), no colour bar.
``"p"``, ``"rho"``, ``"m"``
    pressure (Pa), density (kg/m³; per unit depth in 2D), mass (kg).
``"speed"``, ``"vx"``, ``"vy"``, ``"vz"``
    velocity magnitude and components (m/s).
``"x"``, ``"y"``, ``"z"``
    coordinates (m).
any key of ``particles.fields``
    vector fields are shown by their magnitude.

Example
-------
>>> import matplotlib
>>> matplotlib.use("Agg")
>>> from sphlab import box
>>> from sphlab.viz import plot_particles
>>> ax = plot_particles(box([0, 0], [0.1, 0.05], 0.005, 1000.0), field="rho")
"""
from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .errors import ParameterError, ParameterTypeError
from .particles import FLUID, SOLID, Particles

__all__ = [
    "FIELD_UNITS", "field_values", "as_particles", "spacing_of", "plot_particles", "draw_circle_fit",
    "draw_contact_angle", "plot_timeseries", "animate", "render_pyvista", "PyVistaRender", "pyvista_can_render",
    "export_pvd", "save_figure", "ffmpeg_available", "slice_particles", "sphere_section",
]

#: colour of fluid particles in ``field="kind"`` plots, and of walls in every plot
FLUID_COLOUR = "#3b75af"
WALL_COLOUR = "#9a9a9a"

#: label and SI unit of the built-in fields
FIELD_UNITS: dict[str, tuple[str, str]] = {
    "p": ("pressure", "Pa"),
    "rho": ("density", "kg/m³"),
    "m": ("mass", "kg"),
    "speed": ("speed |v|", "m/s"),
    "vx": ("velocity x", "m/s"),
    "vy": ("velocity y", "m/s"),
    "vz": ("velocity z", "m/s"),
    "x": ("x", "m"),
    "y": ("y", "m"),
    "z": ("z", "m"),
    "kind": ("kind", ""),
}


# --------------------------------------------------------------------------- inputs
def as_particles(obj) -> Particles:
    """The :class:`~sphlab.particles.Particles` behind ``obj``.

    Accepts a ``Particles``, anything with a ``.particles`` attribute (a
    :class:`~sphlab.solver.Solver`), an object with a ``.solver`` (a scene
    after :meth:`~sphlab.scenes.base.Scene.run`), or the path of a snapshot
    or checkpoint ``.npz`` (read with :func:`sphlab.io.load_snapshot`).
    """
    if isinstance(obj, Particles):
        return obj
    if isinstance(obj, (str, os.PathLike)):
        from .io import load_snapshot
        return load_snapshot(os.fspath(obj))[0]
    inner = getattr(obj, "particles", None)
    if isinstance(inner, Particles):
        return inner
    solver = getattr(obj, "solver", None)
    if solver is not None and isinstance(getattr(solver, "particles", None), Particles):
        return solver.particles
    raise ParameterTypeError("expected Particles, a Solver, a scene that has run, or a snapshot path; "
                             f"got {type(obj).__name__}")


def _time_of(obj) -> float | None:
    if isinstance(obj, (str, os.PathLike)):
        from .io import load_snapshot
        return load_snapshot(os.fspath(obj))[1]
    t = getattr(obj, "t", None)
    if t is None and getattr(obj, "solver", None) is not None:
        t = getattr(obj.solver, "t", None)
    return None if t is None else float(t)


def field_values(particles: Particles, field: str) -> np.ndarray:
    """Per-particle scalar values of ``field`` (see the module docstring).

    Raises
    ------
    ParameterError
        Unknown field name; the message lists the valid ones.
    """
    P = particles
    if not isinstance(field, str):
        raise ParameterTypeError(f"field must be a string, got {field!r}")
    if field == "kind":
        return P.kind.astype(float)
    if field in ("p", "rho", "m"):
        return np.asarray(getattr(P, field), dtype=float)
    if field == "speed":
        return np.sqrt(np.einsum("ij,ij->i", P.v, P.v))
    comp = {"x": 0, "y": 1, "z": 2}
    if len(field) == 2 and field[0] == "v" and field[1] in comp and comp[field[1]] < P.dim:
        return P.v[:, comp[field[1]]].astype(float)
    if field in comp and comp[field] < P.dim:
        return P.x[:, comp[field]].astype(float)
    if field in P.fields:
        a = np.asarray(P.fields[field], dtype=float)
        if a.ndim == 1:
            return a
        return np.sqrt(np.sum(a.reshape(a.shape[0], -1) ** 2, axis=1))
    valid = ["kind", "p", "rho", "m", "speed"] + [f"v{c}" for c in "xyz"[:P.dim]] + list("xyz"[:P.dim])
    valid += sorted(P.fields)
    raise ParameterError(f"unknown field {field!r}; valid: {', '.join(valid)}")


def _field_label(field: str) -> str:
    name, unit = FIELD_UNITS.get(field, (field, ""))
    return f"{name} ({unit})" if unit else name


def spacing_of(particles: Particles) -> float:
    """Typical particle spacing (m): the median of ``(m/ρ)^(1/d)``."""
    vol = particles.m / particles.rho
    return float(np.median(vol ** (1.0 / particles.dim)))


def _plane(particles: Particles, plane) -> tuple[int, int]:
    if particles.dim == 1:
        raise ParameterError("plot_particles needs 2D or 3D particles")
    a, b = (int(plane[0]), int(plane[1]))
    if not (0 <= a < particles.dim and 0 <= b < particles.dim and a != b):
        raise ParameterError(f"plane must be two different axes < dim = {particles.dim}, got {tuple(plane)}")
    return a, b


def _new_axes(ax, figsize=(6.4, 4.8)):
    import matplotlib.pyplot as plt
    if ax is None:
        fig, ax = plt.subplots(figsize=figsize)
    return ax


# --------------------------------------------------------------------------- particles
def _disc_collection(ax, xy: np.ndarray, diameter: float, **kw):
    from matplotlib.collections import EllipseCollection
    n = xy.shape[0]
    d = np.full(n, diameter)
    coll = EllipseCollection(d, d, np.zeros(n), units="xy", offsets=xy, offset_transform=ax.transData, **kw)
    ax.add_collection(coll)
    return coll


def plot_particles(particles_or_solver, field: str = "kind", ax=None, walls: bool = True,
                   cmap: str = "viridis", size: float | None = None, vmin: float | None = None,
                   vmax: float | None = None, colorbar: bool = True, plane=(0, 1), title: str | None = None,
                   limits=None):
    """Draw particles as discs coloured by ``field``; walls in grey.

    Parameters
    ----------
    particles_or_solver : Particles, Solver, scene or str
        What to draw (see :func:`as_particles`).
    field : str
        ``"kind"`` (fluid blue, walls grey), ``"p"`` (Pa), ``"rho"`` (kg/m³),
        ``"speed"`` (m/s), ``"vx"``/``"vy"``, or any ``particles.fields`` key.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure is made otherwise.
    walls : bool
        Draw the solid particles (always grey).
    cmap : str
        Matplotlib colour map for the fluid values.
    size : float, optional
        Disc diameter (m); default the particle spacing :func:`spacing_of`.
    vmin, vmax : float, optional
        Colour-scale limits (units of ``field``); default the fluid's range.
    colorbar : bool
        Add a colour bar labelled with the field and its unit.
    plane : (int, int)
        Axes shown for 3D particles (default x–y).
    title : str, optional
        Axes title; by default the simulated time when it is known.
    limits : ((x0, x1), (y0, y1)), optional
        Axis limits (m); default the particles' extent.

    Returns
    -------
    matplotlib.axes.Axes
        The axes (``ax.figure`` is the figure). The fluid collection is
        ``ax.sphlab_fluid`` and the colour bar (if any) ``ax.sphlab_colorbar``.
    """
    if isinstance(particles_or_solver, (str, os.PathLike)):
        from .io import load_snapshot
        P, t_known, _, _ = load_snapshot(os.fspath(particles_or_solver))
    else:
        P, t_known = as_particles(particles_or_solver), _time_of(particles_or_solver)
    a, b = _plane(P, plane)
    vals = field_values(P, field)            # validates the name early
    ax = _new_axes(ax)
    d = spacing_of(P) if size is None else float(size)
    if not np.isfinite(d) or d <= 0:
        raise ParameterError(f"size must be > 0 m, got {size}")
    xy = P.x[:, [a, b]]
    fl = P.kind == FLUID
    so = P.kind == SOLID
    wall_coll = None
    if walls and so.any():
        wall_coll = _disc_collection(ax, xy[so], d, facecolors=WALL_COLOUR, edgecolors="none", alpha=0.6)
    if field == "kind":
        coll = _disc_collection(ax, xy[fl], d, facecolors=FLUID_COLOUR, edgecolors="none")
        from matplotlib.patches import Patch
        handles = [Patch(color=FLUID_COLOUR, label=f"fluid ({int(fl.sum())})")]
        if wall_coll is not None:
            handles.append(Patch(color=WALL_COLOUR, alpha=0.6, label=f"solid ({int(so.sum())})"))
        ax.legend(handles=handles, loc="upper right", fontsize="small")
        cbar = None
    else:
        fv = vals[fl]
        lo = float(np.min(fv)) if vmin is None and fv.size else vmin
        hi = float(np.max(fv)) if vmax is None and fv.size else vmax
        if lo is not None and hi is not None and hi <= lo:
            hi = lo + (abs(lo) * 1e-6 or 1e-12)
        coll = _disc_collection(ax, xy[fl], d, cmap=cmap, edgecolors="none")
        coll.set_array(fv)
        coll.set_clim(lo, hi)
        cbar = ax.figure.colorbar(coll, ax=ax, label=_field_label(field)) if colorbar else None
    axis_names = "xyz"
    ax.set_xlabel(f"{axis_names[a]} (m)")
    ax.set_ylabel(f"{axis_names[b]} (m)")
    ax.set_aspect("equal")
    if limits is None:
        shown = xy if (walls or not so.any()) else xy[fl]
        pad = 0.5 * d
        lim = (shown.min(axis=0) - pad, shown.max(axis=0) + pad)
        ax.set_xlim(lim[0][0], lim[1][0])
        ax.set_ylim(lim[0][1], lim[1][1])
    else:
        ax.set_xlim(*limits[0])
        ax.set_ylim(*limits[1])
    if title is None:
        title = f"t = {t_known:.4g} s" if t_known is not None else None
    if title:
        ax.set_title(title)
    ax.sphlab_fluid = coll
    ax.sphlab_walls = wall_coll
    ax.sphlab_colorbar = cbar
    return ax


# --------------------------------------------------------------------------- fits and angles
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


def slice_particles(particles_or_solver, axis: int = 1, at: float = 0.0, half_width: float | None = None) -> Particles:
    """The particles of a 3D scene within ``half_width`` (m) of the plane ``x[axis] = at`` (m).

    A slab to draw with :func:`plot_particles` (``plane`` = the two other
    axes); ``half_width`` defaults to one particle spacing.
    """
    P = as_particles(particles_or_solver)
    if not 0 <= int(axis) < P.dim:
        raise ParameterError(f"axis must be < dim = {P.dim}, got {axis}")
    w = spacing_of(P) if half_width is None else float(half_width)
    if not w > 0:
        raise ParameterError(f"half_width must be > 0 m, got {half_width}")
    return P.take(np.flatnonzero(np.abs(P.x[:, int(axis)] - at) <= w))


@dataclass
class _Section:
    center: np.ndarray
    radius: float


def sphere_section(sphere, axis: int = 1, at: float = 0.0):
    """The circle (for :func:`draw_circle_fit`) where a fitted sphere meets the plane ``x[axis] = at`` (m).

    ``sphere`` is a :class:`~sphlab.measure.SphereFit` or a result holding one
    as ``.sphere``; the circle's centre is given in the two remaining axes, in
    order (for ``axis = 1``: x and z).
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
    """Overlay a fitted circle (or straight line) on ``ax``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    fit : CircleFit, SessileResult, CapillaryResult or any object with ``center``/``radius``
        A :class:`sphlab.measure.CircleFit`, a result holding one as
        ``.circle``, or any object with ``center`` (m) and ``radius`` (m). An
        infinite radius with ``anchor``/``normal`` draws the straight line.
    color, lw, ls : matplotlib style of the curve.
    label : str or None
        Legend label (the radius in mm is appended).
    center : bool
        Mark the centre with a cross.

    Returns
    -------
    matplotlib.axes.Axes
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
    """Mark the contact points and angles of a contact-angle measurement.

    Draws, at each contact point, the wall ray under the liquid and the
    interface tangent, an arc between them and the angle in degrees.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    result : SessileResult or CapillaryResult
        From :func:`sphlab.measure.sessile_contact_angle` (angles ``left``,
        ``right`` in degrees, ``contact_left``/``contact_right`` in m) or
        :func:`sphlab.measure.capillary_contact_angles` (contact heights
        ``contact_y_left``/``contact_y_right``); each needs ``.circle``.
    length : float, optional
        Length of the drawn rays (m); default 0.35 × the radius, at most a
        quarter of the axes' width.
    color : str
    circle : bool
        Also draw the fitted circle (:func:`draw_circle_fit`).

    Returns
    -------
    matplotlib.axes.Axes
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


# --------------------------------------------------------------------------- time series
def plot_timeseries(series, names: str | Sequence[str] | None = None, ax=None, units: dict | None = None,
                    time_scale: float = 1.0, time_label: str = "t (s)", **style):
    """Plot recorded quantities against time.

    Parameters
    ----------
    series : TimeSeries or dict
        A :class:`sphlab.observers.TimeSeries` (``series.data["t"]`` in s) or a
        mapping with a ``"t"`` entry and one entry per quantity.
    names : str or list of str, optional
        Quantities to plot (default: all but ``t`` and ``step``). Vector
        quantities get one line per component.
    ax : matplotlib.axes.Axes, optional
    units : dict, optional
        ``{name: unit}`` for the legend labels.
    time_scale : float
        Multiply the time by this (e.g. ``1e3`` with ``time_label="t (ms)"``,
        or √(2g/a) for a dimensionless time).
    time_label : str
    **style
        Passed to ``ax.plot``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    data = getattr(series, "data", series)
    if not hasattr(data, "keys") or "t" not in data:
        raise ParameterTypeError("series must be a TimeSeries or a mapping with a 't' entry")
    if names is None:
        names = [k for k in data if k not in ("t", "step")]
    elif isinstance(names, str):
        names = [names]
    missing = [n for n in names if n not in data]
    if missing:
        raise ParameterError(f"unknown quantity {missing[0]!r}; recorded: "
                             f"{', '.join(k for k in data if k not in ('t', 'step'))}")
    units = units or {}
    ax = _new_axes(ax)
    t = np.asarray(data["t"], dtype=float) * time_scale
    for n in names:
        y = np.asarray(data[n], dtype=float)
        unit = units.get(n, "")
        lab = f"{n} ({unit})" if unit else n
        if y.ndim == 1:
            ax.plot(t, y, label=lab, **style)
        else:
            y2 = y.reshape(y.shape[0], -1)
            for k in range(y2.shape[1]):
                ax.plot(t, y2[:, k], label=f"{lab}[{k}]", **style)
    ax.set_xlabel(time_label)
    if len(names) == 1:
        unit = units.get(names[0], "")
        ax.set_ylabel(f"{names[0]} ({unit})" if unit else names[0])
    ax.legend(fontsize="small")
    return ax


# --------------------------------------------------------------------------- animations
def ffmpeg_available() -> bool:
    """True when Matplotlib can write MP4 (an ``ffmpeg`` executable is found)."""
    from matplotlib.animation import writers
    return writers.is_available("ffmpeg") or shutil.which("ffmpeg") is not None


def _frames(frames) -> list:
    if isinstance(frames, (Particles, str, os.PathLike)):
        frames = [frames]
    frames = list(frames)
    if not frames:
        raise ParameterError("animate needs at least one frame (Particles or snapshot file)")
    out = []
    for f in frames:
        if isinstance(f, tuple) and len(f) == 2 and isinstance(f[1], Particles):
            out.append((f[1], float(f[0])))
        elif isinstance(f, (str, os.PathLike)):
            from .io import load_snapshot
            P, t, _, _ = load_snapshot(os.fspath(f))
            out.append((P, t))
        else:
            out.append((as_particles(f), _time_of(f)))
    return out


def animate(frames, path, field: str = "kind", fps: int = 10, dpi: int = 100, walls: bool = True,
            cmap: str = "viridis", size: float | None = None, figsize=(6.4, 4.8), vmin=None, vmax=None):
    """Save an animation of particle frames as GIF (Pillow) or MP4 (ffmpeg).

    Parameters
    ----------
    frames : list
        Snapshot files (``.npz``), :class:`~sphlab.particles.Particles`, or
        ``(t, Particles)`` tuples, in time order.
    path : str
        Output file; ``.gif`` uses Pillow, ``.mp4`` needs ``ffmpeg`` on the PATH.
    field : str
        As in :func:`plot_particles`; the colour scale and the axis limits are
        fixed over all frames.
    fps, dpi : int
        Frames per second and resolution.

    Returns
    -------
    matplotlib.figure.Figure
        The figure of the last frame (``fig.sphlab_path`` is the file written).

    Raises
    ------
    ParameterError
        Empty frame list or an extension other than .gif/.mp4.
    RuntimeError
        ``.mp4`` asked for but ffmpeg is not installed (write a ``.gif`` instead).
    """
    import matplotlib.pyplot as plt
    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower()
    if ext not in (".gif", ".mp4"):
        raise ParameterError(f"animation path must end in .gif or .mp4, got {path!r}")
    if ext == ".mp4" and not ffmpeg_available():
        raise RuntimeError("writing .mp4 needs ffmpeg, which was not found on the PATH; "
                           "install it (e.g. apt install ffmpeg / conda install ffmpeg) or save a .gif")
    data = _frames(frames)
    allx = np.concatenate([P.x[:, :2] if walls else P.x[P.is_fluid, :2] for P, _ in data])
    d = spacing_of(data[0][0]) if size is None else float(size)
    limits = ((allx[:, 0].min() - d, allx[:, 0].max() + d), (allx[:, 1].min() - d, allx[:, 1].max() + d))
    if field != "kind" and (vmin is None or vmax is None):
        fv = np.concatenate([field_values(P, field)[P.is_fluid] for P, _ in data])
        vmin = float(fv.min()) if vmin is None else vmin
        vmax = float(fv.max()) if vmax is None else vmax
    fig, ax = plt.subplots(figsize=figsize)
    state = {"cbar": None}

    def draw(k):
        P, t = data[k]
        if state["cbar"] is not None:
            state["cbar"].remove()
        ax.clear()
        plot_particles(P, field=field, ax=ax, walls=walls, cmap=cmap, size=d, vmin=vmin, vmax=vmax,
                       limits=limits, title=f"t = {t:.4g} s" if t is not None else f"frame {k}")
        state["cbar"] = ax.sphlab_colorbar
        return []

    draw(0)
    anim = FuncAnimation(fig, draw, frames=len(data), blit=False, repeat=False)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    writer = PillowWriter(fps=fps) if ext == ".gif" else FFMpegWriter(fps=fps)
    anim.save(path, writer=writer, dpi=dpi)
    fig.sphlab_path = path
    fig.sphlab_animation = anim
    return fig


# --------------------------------------------------------------------------- PyVista / ParaView
@dataclass
class PyVistaRender:
    """What :func:`render_pyvista` drew.

    Attributes
    ----------
    path : str
        The PNG file written.
    image : numpy.ndarray
        The rendered RGB image, shape (height, width, 3).
    plotter : pyvista.Plotter
        The (closed) plotter.
    """

    path: str
    image: np.ndarray
    plotter: object


def _import_pyvista():
    try:
        import pyvista as pv
    except ImportError as exc:  # pragma: no cover - optional dependency
        raise ImportError("render_pyvista needs pyvista: pip install 'sphlab[viz]'") from exc
    return pv


def pyvista_can_render() -> tuple[bool, str]:
    """Try a tiny off-screen PyVista render; return ``(ok, reason)``.

    A headless machine without an OpenGL/OSMesa/EGL-capable VTK cannot render;
    the reason names the error. Rendering runs in this process: call it in a
    subprocess where a crashing VTK must not take the caller down.
    """
    try:
        pv = _import_pyvista()
    except ImportError as exc:
        return False, str(exc)
    try:
        pl = pv.Plotter(off_screen=True, window_size=(32, 32))
        pl.add_points(np.zeros((1, 3)))
        img = pl.screenshot(return_img=True)
        pl.close()
    except Exception as exc:  # noqa: BLE001 - any VTK/GL failure means "cannot render"
        return False, f"{type(exc).__name__}: {exc}"
    if img is None or np.asarray(img).size == 0:
        return False, "the render returned an empty image"
    return True, "ok"


def render_pyvista(particles, path, field: str = "kind", off_screen: bool = True, walls: bool = True,
                   cmap: str = "viridis", point_size: float | None = None, window_size=(800, 600),
                   clim=None, background: str = "white"):
    """Render particles (2D or 3D) with PyVista and save a PNG.

    Parameters
    ----------
    particles : Particles, Solver, scene or str
        See :func:`as_particles`; 2D particles are placed at z = 0 and viewed
        from +z.
    path : str
        PNG file to write.
    field : str
        As in :func:`plot_particles`; walls are grey.
    off_screen : bool
        Render without a window (needed on servers and in CI).
    point_size : float, optional
        Sphere size in pixels; default from the particle count and window.
    window_size : (int, int)
        Image size in pixels.
    clim : (float, float), optional
        Colour limits (units of ``field``).

    Returns
    -------
    PyVistaRender
        The file written (``path``), the RGB ``image`` (height, width, 3)
        and the closed ``plotter``.

    Raises
    ------
    ImportError
        pyvista is not installed.
    RuntimeError
        VTK cannot render here (e.g. no OpenGL/OSMesa/EGL on a headless
        machine): the message names the cause; use :func:`plot_particles`.
    """
    pv = _import_pyvista()
    P = as_particles(particles)
    vals = field_values(P, field)
    pts = np.zeros((P.n, 3))
    pts[:, : P.dim] = P.x
    fl = P.is_fluid
    if point_size is None:
        # roughly touching spheres for a square patch of particles filling the window
        point_size = float(np.clip(0.9 * min(window_size) / np.sqrt(max(P.n, 1)), 2.0, 30.0))
    try:
        pl = pv.Plotter(off_screen=off_screen, window_size=list(window_size))
        pl.set_background(background)
        if walls and P.n_solid:
            pl.add_points(pts[~fl], color=WALL_COLOUR, point_size=point_size, render_points_as_spheres=True,
                          opacity=0.6)
        if field == "kind":
            pl.add_points(pts[fl], color=FLUID_COLOUR, point_size=point_size, render_points_as_spheres=True)
        else:
            cloud = pv.PolyData(pts[fl])
            label = _field_label(field)
            cloud.point_data[label] = vals[fl]
            pl.add_points(cloud, scalars=label, cmap=cmap, clim=clim, point_size=point_size,
                          render_points_as_spheres=True, scalar_bar_args={"title": label, "color": "black"})
        if P.dim == 2:
            pl.view_xy()
        else:
            pl.view_isometric()
        t = _time_of(particles)
        if t is not None:
            pl.add_text(f"t = {t:.4g} s", font_size=10, color="black")
        os.makedirs(os.path.dirname(os.path.abspath(os.fspath(path))), exist_ok=True)
        img = pl.screenshot(os.fspath(path), return_img=True)
        pl.close()
    except Exception as exc:  # noqa: BLE001 - report any VTK/GL failure clearly
        raise RuntimeError(f"pyvista could not render off-screen here ({type(exc).__name__}: {exc}); "
                           "a VTK build with OSMesa/EGL or a display is needed - use plot_particles "
                           "(matplotlib) instead") from exc
    return PyVistaRender(path=os.fspath(path), image=np.asarray(img), plotter=pl)


def export_pvd(frames, path) -> str:
    """Write frames as VTK ``.vtp`` files plus a ParaView ``.pvd`` index.

    Parameters
    ----------
    frames : list
        Snapshot files, Particles or ``(t, Particles)`` tuples; frames
        without a time get their index as time.
    path : str
        The ``.pvd`` file; the ``.vtp`` frames go beside it in ``<stem>_frames/``.

    Returns
    -------
    str
        The ``.pvd`` path (open it in ParaView: File → Open).
    """
    from .io import write_pvd, write_vtp
    path = os.fspath(path)
    if not path.endswith(".pvd"):
        raise ParameterError(f"path must end in .pvd, got {path!r}")
    stem = os.path.splitext(path)[0]
    out = []
    for k, (P, t) in enumerate(_frames(frames)):
        t = float(k) if t is None else t
        f = write_vtp(os.path.join(f"{stem}_frames", f"frame_{k:06d}.vtp"), P, t)
        out.append((t, f))
    return write_pvd(path, out)


# --------------------------------------------------------------------------- files
def save_figure(fig, path, dpi: int = 150, **kw):
    """Save a Matplotlib figure (or the figure of an Axes) as PNG, creating folders.

    Parameters
    ----------
    fig : matplotlib.figure.Figure or matplotlib.axes.Axes
    path : str
        Output file; ``.png`` is appended when it has no extension.
    dpi : int
    **kw
        Passed to ``Figure.savefig`` (``bbox_inches="tight"`` by default).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = getattr(fig, "figure", fig) if not hasattr(fig, "savefig") else fig
    if not hasattr(fig, "savefig"):
        raise ParameterTypeError(f"fig must be a matplotlib Figure or Axes, got {type(fig).__name__}")
    path = os.fspath(path)
    if not os.path.splitext(path)[1]:
        path += ".png"
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    kw.setdefault("bbox_inches", "tight")
    fig.savefig(path, dpi=dpi, **kw)
    return fig
