"""Particles as discs of their true size, coloured by a field; time series; figure files."""
from __future__ import annotations

import os
from typing import Sequence

import numpy as np

from ..errors import ParameterError, ParameterTypeError
from ..particles import FLUID, SOLID, Particles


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


def as_particles(obj) -> Particles:
    """The :class:`~sphlab.particles.Particles` behind ``obj``: Particles, a Solver (``.particles``), a
    scene that has run (``.solver``) or the path of a snapshot/checkpoint ``.npz``.
    """
    if isinstance(obj, Particles):
        return obj
    if isinstance(obj, (str, os.PathLike)):
        from ..io import load_snapshot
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
        from ..io import load_snapshot
        return load_snapshot(os.fspath(obj))[1]
    t = getattr(obj, "t", None)
    if t is None and getattr(obj, "solver", None) is not None:
        t = getattr(obj.solver, "t", None)
    return None if t is None else float(t)


def field_values(particles: Particles, field: str) -> np.ndarray:
    """Per-particle scalar values of ``field`` (the fields of :mod:`sphlab.viz`); ParameterError
    naming the valid ones for an unknown name.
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
        What to draw (:func:`as_particles`).
    field : str
        ``"kind"`` (fluid blue, walls grey), ``"p"`` (Pa), ``"rho"`` (kg/m³), ``"speed"`` (m/s), ``"vx"``, ...,
        or any ``particles.fields`` key.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure otherwise.
    walls, colorbar : bool
        Draw the solid particles; add a colour bar labelled with the field and its unit.
    size : float, optional
        Disc diameter (m); default :func:`spacing_of`.
    vmin, vmax : float, optional
        Colour-scale limits (units of ``field``); default the fluid's range.
    plane : (int, int)
        Axes shown for 3D particles (default x–y).
    title : str, optional
        Default: the simulated time when it is known.
    limits : ((x0, x1), (y0, y1)), optional
        Axis limits (m); default the particles' extent.

    Returns
    -------
    matplotlib.axes.Axes
        With ``ax.sphlab_fluid`` (the fluid collection), ``ax.sphlab_walls`` and ``ax.sphlab_colorbar``.
    """
    if isinstance(particles_or_solver, (str, os.PathLike)):
        from ..io import load_snapshot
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


def slice_particles(particles_or_solver, axis: int = 1, at: float = 0.0, half_width: float | None = None) -> Particles:
    """The particles of a 3D scene within ``half_width`` (m, default one spacing) of the plane
    ``x[axis] = at`` (m): a slab to draw with :func:`plot_particles` (``plane`` = the two other axes).
    """
    P = as_particles(particles_or_solver)
    if not 0 <= int(axis) < P.dim:
        raise ParameterError(f"axis must be < dim = {P.dim}, got {axis}")
    w = spacing_of(P) if half_width is None else float(half_width)
    if not w > 0:
        raise ParameterError(f"half_width must be > 0 m, got {half_width}")
    return P.take(np.flatnonzero(np.abs(P.x[:, int(axis)] - at) <= w))


def plot_timeseries(series, names: str | Sequence[str] | None = None, ax=None, units: dict | None = None,
                    time_scale: float = 1.0, time_label: str = "t (s)", **style):
    """Plot recorded quantities against time.

    Parameters
    ----------
    series : TimeSeries or dict
        A :class:`sphlab.observers.TimeSeries` or a mapping with a ``"t"`` entry (s) and one per quantity.
    names : str or list of str, optional
        Quantities to plot (default: all but ``t`` and ``step``); a vector gets one line per component.
    units : dict, optional
        ``{name: unit}`` for the labels.
    time_scale, time_label
        The time axis is ``t * time_scale`` (e.g. ``1e3`` with ``"t (ms)"``).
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


def save_figure(fig, path, dpi: int = 150, **kw):
    """Save a Figure (or an Axes' figure) at ``path`` (``.png`` appended without an extension), making
    folders; ``**kw`` go to ``savefig`` (``bbox_inches="tight"`` by default). Returns the figure.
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
