"""3D sessile drop: the sphere-fit contact angle and the wetting model in three dimensions.

CI-sized: a hemisphere of radius 8 L0 (≈ 1 100 liquid particles, L0 = 25 µm,
Wendland C2 with h = 3 L0) and a flat box of the same volume, 2.5 ms, angles
averaged over 2–2.5 ms, one liquid layer left out of the sphere fit (the
scene's default; the paper's three would leave only the top 2 L0 of this
5 L0-tall drop).
"""
import math

import numpy as np
import pytest

from sphlab.errors import ParameterError
from sphlab.measure import sessile_contact_angle_3d
from sphlab.scenes import get_scene
from sphlab.scenes.sessile3d import ALPHA1_3D, Sessile3D, zero_virial_ratio

L0 = 2.5e-5


def cap_points(theta_deg, R, n, rng, noise=0.0, wall_z=0.0):
    """Points on the spherical cap of radius R meeting z = wall_z at theta (through the liquid)."""
    t = math.radians(theta_deg)
    zc = wall_z - R * math.cos(t)
    # uniform on the sphere, keep the part above the wall
    v = rng.normal(size=(8 * n, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    p = np.array([0.0, 0.0, zc]) + R * v
    p = p[p[:, 2] > wall_z][:n]
    return p + noise * rng.normal(size=p.shape)


@pytest.mark.parametrize("theta", [25.0, 45.0, 70.0, 90.0, 120.0, 150.0])
def test_sphere_fit_angle_of_synthetic_caps(theta):
    rng = np.random.default_rng(int(theta))
    R = max(20 * L0, 8 * L0 / (1 - math.cos(math.radians(theta))))   # a cap at least 8 L0 high
    p = cap_points(theta, R, 1500, rng, noise=0.05 * L0, wall_z=1e-4)
    res = sessile_contact_angle_3d(p, L0, 1e-4, exclude_layers=3, surface_mask=np.ones(len(p), bool))
    assert abs(res.angle - theta) < 1.0
    assert abs(res.sphere.radius - R) < 0.01 * R
    assert abs(res.base_radius - R * math.sin(math.radians(theta))) < 0.02 * R
    assert res.n == int(np.sum(p[:, 2] - 1e-4 > 3 * L0))


def test_sphere_fit_bad_input():
    rng = np.random.default_rng(0)
    p = cap_points(60.0, 10 * L0, 300, rng)
    with pytest.raises(ParameterError, match="positions"):
        sessile_contact_angle_3d(p[:, :2], L0, 0.0)
    with pytest.raises(ParameterError, match="spacing"):
        sessile_contact_angle_3d(p, -L0, 0.0)
    with pytest.raises(ParameterError, match="exclude_layers"):
        sessile_contact_angle_3d(p, L0, 0.0, exclude_layers=-1)
    with pytest.raises(ParameterError, match="free-surface particles"):
        sessile_contact_angle_3d(p, L0, 0.0, exclude_layers=100, surface_mask=np.ones(len(p), bool))


def test_zero_virial_ratio_reproduces_the_2d_choice():
    assert zero_virial_ratio(0.3, 0.5, 3.0, 2) == pytest.approx(2.85, abs=0.01)   # sphlab's C/D = 2.8
    assert zero_virial_ratio(0.3, 0.5, 3.0, 3) == pytest.approx(4.857, abs=0.01)


def test_scene_validation():
    assert get_scene("sessile3d") is Sessile3D
    with pytest.raises(ParameterError, match="radius"):
        Sessile3D(radius=3 * L0)
    with pytest.raises(ParameterError, match="alpha2"):
        Sessile3D(alpha2=-1.0)
    with pytest.raises(ParameterError, match="pair_k2"):
        Sessile3D(pair_k2=0.6)
    with pytest.raises(ParameterError, match="damp_end"):
        Sessile3D(damp_end=2.2e-3, measure_start=2e-3)
    with pytest.raises(ParameterError, match="substrate_width"):          # narrower than the drop on it
        Sessile3D(substrate_width=1e-4)
    Sessile3D(start="box")                                                # the automatic width fits both starts


def test_box_start_has_the_hemisphere_volume():
    a = Sessile3D(start="hemisphere").liquid_positions()
    b = Sessile3D(start="box").liquid_positions()
    assert abs(len(a) - len(b)) < 0.08 * len(a)


class Penetration:
    """Every step: the lowest liquid particle and the closest liquid–solid distance (m)."""

    def __init__(self):
        self.min_z = np.inf
        self.min_dist = np.inf

    def __call__(self, solver):
        self.min_z = min(self.min_z, float(solver.particles.x[: solver.n_fluid, 2].min()))
        fs = solver.ctx.pairs.get("fs")
        if fs is not None and len(fs):
            self.min_dist = min(self.min_dist, float(fs.r.min()))


def _run(**kw):
    sc = Sessile3D(**kw)
    solver = sc.build()
    watch = Penetration()
    solver.run(t_end=sc.p.t_end, callbacks=[*sc.observers(solver), watch])
    m = sc.measure(solver)
    m["min_z"] = watch.min_z
    m["min_dist"] = watch.min_dist
    m["solid_spacing"] = sc.p.wall_spacing * sc.p.L0
    return m


@pytest.fixture(scope="module")
def hemisphere():
    return _run(start="hemisphere")


def _settled_cap(m, angle):
    """A settled drop (small spread in the window) at ``angle`` ± 3° (the value docs/model.md §6b records; the
    θs(α2/α1) table there moves by 5–6° per 0.05 of α2/α1, so a drifted wetting strength fails here)."""
    assert m["angle"] == pytest.approx(angle, abs=3.0)
    assert m["n_samples"] >= 5
    assert m["angle_std"] < 1.0
    assert m["fit_rms_L0"] < 0.6            # a cap, not a faceted crystal
    # the fitted sphere meets the wall where the drop does: it describes the contact line
    assert abs(m["base_radius"] - m["contact_radius"]) < 1.5 * L0


def _stays_out_of_the_substrate(m):
    """The top solid layer sits at z = −s/2. Over the hollow sites of its square lattice the first liquid layer
    dips below the nominal face z = 0 (measured −0.17 L0; in 2D it stays above), but it never reaches the solid
    layer nor comes close to a solid particle."""
    s = m["solid_spacing"]
    assert m["min_z"] > -0.5 * s
    assert m["min_dist"] > 0.4 * s


def test_3d_drop_settles_to_a_physical_angle(hemisphere):
    """The hemisphere start settles at 62.4 ± 0.1° (docs/model.md §6b); the box start and the hysteresis
    between the two are the slow test below."""
    _settled_cap(hemisphere, 62.4)


def test_3d_drop_no_liquid_enters_the_substrate(hemisphere):
    _stays_out_of_the_substrate(hemisphere)


@pytest.mark.slow
def test_3d_drop_from_a_box_settles_within_the_hysteresis_of_the_hemisphere(hemisphere):
    """The box start of the same volume settles at 65.5 ± 0.5° (docs/model.md §6b), within the model's
    hysteresis (≤ 12°) of the hemisphere's, and stays out of the substrate too."""
    box = _run(start="box")
    _settled_cap(box, 65.5)
    _stays_out_of_the_substrate(box)
    assert abs(hemisphere["angle"] - box["angle"]) <= 12.0


@pytest.mark.slow
def test_3d_angle_decreases_with_alpha2():
    # the box start (its contact line recedes): from the hemisphere, alpha2 = 0.4 alpha1 stays pinned near 85 deg
    angles = [_run(start="box", alpha2=r * ALPHA1_3D, t_end=4e-3, measure_start=3.5e-3)["angle"]
              for r in (0.4, 0.45, 0.55)]
    assert angles[0] > angles[1] > angles[2]
    assert angles[0] - angles[2] > 10.0
