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
from .movies import PyVistaRender, animate, export_pvd, ffmpeg_available, pyvista_can_render, render_pyvista
from .overlays import draw_circle_fit, draw_contact_angle, sphere_section
from .particles import FIELD_UNITS, FLUID_COLOUR, WALL_COLOUR, as_particles, field_values, plot_particles, \
    plot_timeseries, save_figure, slice_particles, spacing_of


__all__ = [
    "FIELD_UNITS", "field_values", "as_particles", "spacing_of", "plot_particles", "draw_circle_fit",
    "draw_contact_angle", "plot_timeseries", "animate", "render_pyvista", "PyVistaRender", "pyvista_can_render",
    "export_pvd", "save_figure", "ffmpeg_available", "slice_particles", "sphere_section", "FLUID_COLOUR", "WALL_COLOUR",
]
