"""Tests of sphlab.viz: particle plots, circle/contact-angle overlays, time series, animations, PyVista."""
from __future__ import annotations

import math
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from sphlab import Particles, box, wall_layers  # noqa: E402
from sphlab.errors import ParameterError  # noqa: E402
from sphlab.measure import CircleFit, SessileResult  # noqa: E402
from sphlab import viz  # noqa: E402

L0 = 0.01
RHO0 = 1000.0


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture
def tank() -> Particles:
    fluid = box([0.0, 0.0], [0.1, 0.05], L0, RHO0)
    fluid.p[:] = RHO0 * 9.81 * (0.05 - fluid.x[:, 1])
    fluid.v[:, 0] = 3.0
    fluid.v[:, 1] = 4.0
    floor = wall_layers([-0.03, -0.03], [0.13, 0.0], L0, [0, 1], 3, RHO0)
    return Particles.concatenate([fluid, floor])


def _png(path) -> bool:
    with open(path, "rb") as fh:
        return fh.read(8) == b"\x89PNG\r\n\x1a\n"


# --------------------------------------------------------------------------- fields
def test_field_values_builtin_and_custom(tank):
    assert np.allclose(viz.field_values(tank, "speed")[tank.is_fluid], 5.0)     # |(3, 4)| = 5
    assert np.array_equal(viz.field_values(tank, "p"), tank.p)
    assert np.array_equal(viz.field_values(tank, "vy"), tank.v[:, 1])
    assert np.array_equal(viz.field_values(tank, "kind"), tank.kind.astype(float))
    # a vector field is shown by its magnitude: the unit wall normals have |n| = 1 (fluid rows are 0)
    nrm = viz.field_values(tank, "normal")
    assert np.allclose(nrm[tank.is_solid], 1.0) and np.allclose(nrm[tank.is_fluid], 0.0)


def test_unknown_field_names_the_valid_ones(tank):
    with pytest.raises(ParameterError, match="unknown field 'temperature'.*valid: kind, p, rho"):
        viz.field_values(tank, "temperature")


def test_spacing_from_mass_and_density(tank):
    assert viz.spacing_of(tank) == pytest.approx(L0, rel=1e-12)


# --------------------------------------------------------------------------- plot_particles
def test_plot_particles_pressure_colourbar_and_grey_walls(tank):
    ax = viz.plot_particles(tank, field="p")
    fluid, walls, cbar = ax.sphlab_fluid, ax.sphlab_walls, ax.sphlab_colorbar
    assert len(fluid.get_offsets()) == tank.n_fluid
    assert len(walls.get_offsets()) == tank.n_solid
    # colour scale spans exactly the fluid's pressure range; walls are not colour-mapped
    assert fluid.get_clim() == pytest.approx((tank.p[tank.is_fluid].min(), tank.p[tank.is_fluid].max()))
    assert walls.get_array() is None
    assert np.allclose(walls.get_facecolor()[0][:3], matplotlib.colors.to_rgb(viz.WALL_COLOUR))
    assert cbar.ax.get_ylabel() == "pressure (Pa)"
    # discs have the particle spacing as diameter (data units)
    assert np.allclose(fluid._widths * 2, L0)
    # limits cover the particles plus half a disc
    assert ax.get_xlim() == pytest.approx((-0.03 + 0.5 * L0 - 0.5 * L0, 0.13 - 0.5 * L0 + 0.5 * L0))
    assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"


def test_plot_particles_kind_has_legend_and_no_colourbar(tank):
    ax = viz.plot_particles(tank)
    assert ax.sphlab_colorbar is None
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [f"fluid ({tank.n_fluid})", f"solid ({tank.n_solid})"]


def test_plot_particles_without_walls_and_on_given_axes(tank):
    fig, ax = plt.subplots()
    out = viz.plot_particles(tank, field="speed", ax=ax, walls=False, vmin=0.0, vmax=10.0, size=0.5 * L0)
    assert out is ax
    assert ax.sphlab_walls is None
    assert ax.sphlab_fluid.get_clim() == (0.0, 10.0)
    assert ax.sphlab_colorbar.ax.get_ylabel() == "speed |v| (m/s)"
    assert ax.get_ylim()[0] == pytest.approx(0.5 * L0 - 0.25 * L0)      # fluid only, half of size=0.5 L0


def test_plot_particles_accepts_solver_and_snapshot(tmp_path, tank):
    from sphlab.io import write_arrays
    arrays = {**tank.arrays(), "t": np.array(0.125), "step": np.array(7)}
    path = write_arrays(tmp_path / "snap.npz", arrays, kind="snapshot")
    ax = viz.plot_particles(path, field="rho")
    assert ax.get_title() == "t = 0.125 s"
    holder = SimpleNamespace(particles=tank, t=0.5)
    assert viz.plot_particles(holder).get_title() == "t = 0.5 s"
    with pytest.raises(TypeError, match="expected Particles"):
        viz.plot_particles(42)


# --------------------------------------------------------------------------- circles and angles
def _ray_angles(ax, point):
    """Included angles (deg) of consecutive pairs of 2-point lines starting at ``point``."""
    dirs = []
    for ln in ax.get_lines():
        x, y = ln.get_data()
        if len(x) == 2 and np.allclose([x[0], y[0]], point):
            d = np.array([x[1] - x[0], y[1] - y[0]])
            dirs.append(d / np.hypot(*d))
    assert len(dirs) == 2, "expected a wall ray and an interface ray"
    return math.degrees(math.acos(np.clip(dirs[0] @ dirs[1], -1, 1)))


def test_draw_circle_fit_circle_and_line():
    fig, ax = plt.subplots()
    viz.draw_circle_fit(ax, CircleFit.from_center_radius([0.1, -0.2], 0.3))
    (patch,) = ax.patches
    assert patch.center == pytest.approx((0.1, -0.2)) and patch.radius == pytest.approx(0.3)
    # any object with center/radius is accepted
    viz.draw_circle_fit(ax, SimpleNamespace(center=(1.0, 2.0), radius=0.5), label=None, center=False)
    assert ax.patches[-1].radius == 0.5
    # a straight "circle" (curvature 0) is drawn as a line through the anchor
    flat = SimpleNamespace(center=np.full(2, np.nan), radius=np.inf, anchor=np.array([0.0, 1.0]),
                           normal=np.array([0.0, -1.0]))
    n_lines = len(ax.get_lines())
    viz.draw_circle_fit(ax, flat)
    assert len(ax.get_lines()) == n_lines + 1
    with pytest.raises(TypeError):
        viz.draw_circle_fit(ax, object())


def test_draw_contact_angle_sessile_rays_match_the_angle():
    # circle centre 0.5 below the wall y = 0, R = 1: cos θ = (0 − (−0.5))/1 → θ = 60°
    circ = CircleFit.from_center_radius([0.0, -0.5], 1.0)
    xc = math.sqrt(1 - 0.25)
    res = SessileResult(angle=60.0, left=60.0, right=60.0, circle=circ, contact_left=np.array([-xc, 0.0]),
                        contact_right=np.array([xc, 0.0]), n=10, rms=0.0)
    fig, ax = plt.subplots()
    ax.set_xlim(-1.5, 1.5)
    ax.set_ylim(-0.2, 0.6)
    viz.draw_contact_angle(ax, res)
    assert _ray_angles(ax, (-xc, 0.0)) == pytest.approx(60.0, abs=1e-9)
    assert _ray_angles(ax, (xc, 0.0)) == pytest.approx(60.0, abs=1e-9)
    texts = sorted(t.get_text() for t in ax.texts)
    assert texts == ["60.0°", "60.0°"]
    assert len(ax.patches) == 3                       # the circle and two arcs


def test_draw_contact_angle_capillary_like_object():
    # meniscus: centre (0, 1), R = 0.5, walls at x = ±0.4 → contact at y = 0.7, θ = acos(0.8) = 36.87°
    theta = math.degrees(math.acos(0.8))
    res = SimpleNamespace(circle=CircleFit.from_center_radius([0.0, 1.0], 0.5), left=theta, right=theta,
                          angle=theta, contact_y_left=0.7, contact_y_right=0.7)
    fig, ax = plt.subplots()
    viz.draw_contact_angle(ax, res, length=0.1, circle=False)
    assert _ray_angles(ax, (-0.4, 0.7)) == pytest.approx(theta, abs=1e-9)
    assert _ray_angles(ax, (0.4, 0.7)) == pytest.approx(theta, abs=1e-9)


# --------------------------------------------------------------------------- time series
def test_plot_timeseries_scalars_and_vectors():
    from sphlab.observers import TimeSeries
    ts = TimeSeries({"E": lambda s: 0.0})
    ts.data = {"t": [0.0, 1.0, 2.0], "step": [0, 1, 2], "E": [1.0, 4.0, 9.0], "mom": [[0, 1], [1, 1], [2, 1]]}
    ax = viz.plot_timeseries(ts, units={"E": "J"}, time_scale=1e3, time_label="t (ms)")
    lines = ax.get_lines()
    assert [ln.get_label() for ln in lines] == ["E (J)", "mom[0]", "mom[1]"]
    assert np.allclose(lines[0].get_xdata(), [0.0, 1000.0, 2000.0])
    assert np.allclose(lines[2].get_ydata(), 1.0)
    ax = viz.plot_timeseries(ts.data, "E", units={"E": "J"})
    assert ax.get_ylabel() == "E (J)"
    with pytest.raises(ParameterError, match="unknown quantity 'F'"):
        viz.plot_timeseries(ts, ["F"])


# --------------------------------------------------------------------------- animations
def _frames(tank, n=3):
    out = []
    for k in range(n):
        P = tank.copy()
        P.x[P.is_fluid, 0] += 0.005 * k
        out.append((0.01 * k, P))
    return out


def test_animate_gif_has_one_frame_per_snapshot(tmp_path, tank):
    from PIL import Image
    path = tmp_path / "movie.gif"
    fig = viz.animate(_frames(tank), path, field="speed", fps=5, dpi=40)
    assert fig.sphlab_path == str(path)
    with Image.open(path) as im:
        assert im.n_frames == 3


def test_animate_from_snapshot_files(tmp_path, tank):
    from PIL import Image
    from sphlab.io import write_arrays
    files = [write_arrays(tmp_path / f"snap_{k}.npz", {**P.arrays(), "t": np.array(t), "step": np.array(k)})
             for k, (t, P) in enumerate(_frames(tank, 2))]
    viz.animate(files, tmp_path / "files.gif", field="p", dpi=40)
    with Image.open(tmp_path / "files.gif") as im:
        assert im.n_frames == 2


def test_animate_mp4(tmp_path, tank, monkeypatch):
    if not viz.ffmpeg_available():
        monkeypatch.setattr(viz, "ffmpeg_available", lambda: False)
        with pytest.raises(RuntimeError, match="needs ffmpeg"):
            viz.animate(_frames(tank, 2), tmp_path / "movie.mp4")
        pytest.skip("ffmpeg is not installed: mp4 writing raises a clear error (checked)")
    viz.animate(_frames(tank, 2), tmp_path / "movie.mp4", dpi=40)
    assert (tmp_path / "movie.mp4").stat().st_size > 0


def test_animate_rejects_bad_input(tmp_path, tank):
    with pytest.raises(ParameterError, match=".gif or .mp4"):
        viz.animate(_frames(tank, 1), tmp_path / "movie.avi")
    with pytest.raises(ParameterError, match="at least one frame"):
        viz.animate([], tmp_path / "movie.gif")


# --------------------------------------------------------------------------- files
def test_save_figure_png_from_figure_or_axes(tmp_path, tank):
    ax = viz.plot_particles(tank)
    fig = viz.save_figure(ax, tmp_path / "sub" / "particles")
    assert fig is ax.figure
    assert _png(tmp_path / "sub" / "particles.png")
    viz.save_figure(fig, tmp_path / "b.png")
    assert _png(tmp_path / "b.png")


def test_export_pvd_lists_every_frame(tmp_path, tank):
    pytest.importorskip("pyvista")
    pvd = viz.export_pvd(_frames(tank), tmp_path / "series.pvd")
    root = ET.parse(pvd).getroot()
    sets = root.findall("./Collection/DataSet")
    assert [float(s.get("timestep")) for s in sets] == [0.0, 0.01, 0.02]
    for s in sets:
        assert (tmp_path / s.get("file")).is_file()


# --------------------------------------------------------------------------- PyVista
def _pyvista_render_reason() -> str | None:
    """None when a PyVista off-screen render works here (probed in a subprocess: VTK may abort)."""
    try:
        import pyvista  # noqa: F401
    except ImportError:
        return "pyvista is not installed"
    code = "from sphlab.viz import pyvista_can_render as f; ok, why = f(); print(why); raise SystemExit(0 if ok else 3)"
    try:
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        return "pyvista render probe timed out"
    if r.returncode != 0:
        last = (r.stdout.strip().splitlines() or r.stderr.strip().splitlines() or ["?"])[-1]
        return f"pyvista cannot render off-screen here: {last}"
    return None


def test_render_pyvista_png(tmp_path, tank):
    reason = _pyvista_render_reason()
    if reason:
        pytest.skip(reason)
    out = viz.render_pyvista(tank, tmp_path / "cloud.png", field="p", window_size=(320, 240))
    assert out.path == str(tmp_path / "cloud.png") and _png(out.path)
    assert out.image.shape[:2] == (240, 320)
    # the fluid is coloured: the image is not just background and grey walls
    assert len(np.unique(out.image.reshape(-1, out.image.shape[2]), axis=0)) > 10
    # 3D particles render too
    cube = box([0, 0, 0], [0.03, 0.03, 0.03], L0, RHO0)
    viz.render_pyvista(cube, tmp_path / "cube.png", window_size=(160, 120))
    assert _png(tmp_path / "cube.png")


def test_render_pyvista_reports_failures_clearly(tmp_path, tank, monkeypatch):
    pv = pytest.importorskip("pyvista")

    class Broken:
        def __init__(self, *a, **k):
            raise OSError("no OpenGL context")

    monkeypatch.setattr(pv, "Plotter", Broken)
    with pytest.raises(RuntimeError, match="could not render off-screen.*no OpenGL context.*plot_particles"):
        viz.render_pyvista(tank, tmp_path / "x.png")
    assert viz.pyvista_can_render()[0] is False


def test_slice_particles_and_sphere_section(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from sphlab import Particles
    from sphlab.errors import ParameterError
    from sphlab.measure import fit_sphere
    from sphlab.viz import draw_circle_fit, plot_particles, slice_particles, sphere_section
    rng = np.random.default_rng(4)
    x = rng.uniform(-1e-3, 1e-3, (2000, 3))
    P = Particles.create(x, mass=1e-9, rho0=1000.0)
    sl = slice_particles(P, axis=1, at=0.0, half_width=1e-4)
    assert sl.n == int(np.sum(np.abs(x[:, 1]) <= 1e-4)) and np.all(np.abs(sl.x[:, 1]) <= 1e-4)
    v = rng.normal(size=(300, 3))
    pts = np.array([1e-4, 2e-4, -3e-4]) + 5e-4 * v / np.linalg.norm(v, axis=1)[:, None]
    sec = sphere_section(fit_sphere(pts), axis=1, at=0.0)
    assert np.allclose(sec.center, [1e-4, -3e-4], atol=1e-9)
    assert sec.radius == pytest.approx(np.sqrt(5e-4 ** 2 - 2e-4 ** 2), rel=1e-6)
    fig, ax = plt.subplots()
    plot_particles(sl, ax=ax, plane=(0, 2), colorbar=False)
    draw_circle_fit(ax, sec)
    fig.savefig(tmp_path / "slice.png")
    assert (tmp_path / "slice.png").stat().st_size > 1000
    with pytest.raises(ParameterError, match="does not cut"):
        sphere_section(fit_sphere(pts), axis=1, at=1e-3)
    with pytest.raises(ParameterError, match="axis"):
        slice_particles(P, axis=3)


def test_library_png_writers_keep_the_session_backend(tmp_path):
    """A notebook's backend (here: svg, already in use through pyplot) survives the library's PNG writers."""
    code = (
        "import matplotlib; matplotlib.use('svg'); import matplotlib.pyplot as plt\n"
        "from sphlab.studies.calibrate import _plot\n"
        f"p = _plot({str(tmp_path)!r}, 'a.png', [1.0, 2.0], [1.0, 2.1], None, 'x', 'y', None, 't')\n"
        "print(matplotlib.get_backend())\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "svg"
    assert (tmp_path / "a.png").stat().st_size > 1000
    # without pyplot in use the writers choose Agg (no display needed)
    code = ("import sys; from sphlab._mpl import pyplot; plt = pyplot(); import matplotlib\n"
            "print(matplotlib.get_backend())\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env={k: v for k, v in os.environ.items() if k != "MPLBACKEND"})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1].lower() == "agg"
