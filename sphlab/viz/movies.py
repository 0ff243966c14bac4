"""Animations (GIF, MP4), off-screen PyVista renders and ParaView series of particle frames."""
from __future__ import annotations

import os
import shutil
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError
from ..particles import Particles
from .particles import FLUID_COLOUR, WALL_COLOUR, _field_label, _time_of, as_particles, field_values, \
    plot_particles, spacing_of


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
            from ..io import load_snapshot
            P, t, _, _ = load_snapshot(os.fspath(f))
            out.append((P, t))
        else:
            out.append((as_particles(f), _time_of(f)))
    return out


def animate(frames, path, field: str = "kind", fps: int = 10, dpi: int = 100, walls: bool = True,
            cmap: str = "viridis", size: float | None = None, figsize=(6.4, 4.8), vmin=None, vmax=None):
    """Save an animation of particle frames as GIF (Pillow) or MP4 (needs ffmpeg).

    Parameters
    ----------
    frames : list
        Snapshot files (``.npz``), Particles or ``(t, Particles)`` tuples, in time order.
    path : str
        ``.gif`` or ``.mp4``.
    field : str
        As in :func:`~sphlab.viz.plot_particles`; colour scale and axis limits fixed over the frames.
    fps, dpi : int
        Frames per second and resolution.

    Returns
    -------
    matplotlib.figure.Figure
        The last frame's figure; ``fig.sphlab_path`` is the file written.

    Raises
    ------
    ParameterError
        No frames, or an extension other than .gif/.mp4.
    RuntimeError
        ``.mp4`` without ffmpeg (write a ``.gif`` instead).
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


@dataclass
class PyVistaRender:
    """What :func:`render_pyvista` drew: the PNG ``path``, the RGB ``image`` (height, width, 3) and
    the closed ``plotter``.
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

    Without an OpenGL/OSMesa/EGL-capable VTK it cannot; the render runs in this process, so call it in a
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
    """Render particles (2D at z = 0, viewed from +z, or 3D) with PyVista to a PNG.

    Parameters
    ----------
    particles : Particles, Solver, scene or str
        :func:`~sphlab.viz.as_particles`.
    path : str
        PNG file to write.
    field : str
        As in :func:`~sphlab.viz.plot_particles`; walls grey.
    off_screen : bool
        Render without a window (servers, CI).
    point_size : float, optional
        Sphere size in pixels; default from the particle count and window.
    window_size : (int, int)
        Image size in pixels.
    clim : (float, float), optional
        Colour limits (units of ``field``).

    Returns
    -------
    PyVistaRender

    Raises
    ------
    ImportError
        pyvista is not installed.
    RuntimeError
        VTK cannot render here (no OpenGL/OSMesa/EGL); the message names the cause.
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
    """Write frames (snapshot files, Particles or ``(t, Particles)``; a frame without a time gets its
    index) as ``.vtp`` files in ``<stem>_frames/`` and the ParaView index ``path`` (``.pvd``); returns ``path``.
    """
    from ..io import write_pvd, write_vtp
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

