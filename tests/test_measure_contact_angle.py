"""Contact angles from fitted circles (sphlab.measure.contact_angle)."""
import numpy as np
import pytest

from sphlab.errors import ParameterError
from sphlab.measure import (CircleFit, capillary_contact_angles, contact_angle_from_circle, meniscus_profile,
                            sessile_contact_angle)

L0 = 25e-6                      # particle spacing of the paper (m)
NOISE = 0.05 * L0               # positional noise of the synthetic arcs (m)


# ----------------------------------------------------------------- helpers
def sessile_arc(theta, R, n=200, rng=None, noise=NOISE, wall_y=0.0):
    """Points on the cap of a drop of angle theta (deg) on y = wall_y, above 3 L0."""
    yc = wall_y - R * np.cos(np.radians(theta))
    s_min = (wall_y + 3 * L0 - yc) / R
    a = np.arcsin(s_min)
    phi = np.linspace(a, np.pi - a, n)
    p = np.column_stack([R * np.cos(phi), yc + R * np.sin(phi)])
    span = np.degrees(np.pi - 2 * a)
    return p + rng.normal(0.0, noise, p.shape), span


def lattice_drop(theta, R):
    """Square-lattice particles (spacing L0) inside a circle segment above y = 0, plus a wall."""
    yc = -R * np.cos(np.radians(theta))
    n = int(R / L0) + 3
    gx = (np.arange(-n, n) + 0.5) * L0
    gy = (np.arange(0, 2 * n) + 0.5) * L0
    X, Y = np.meshgrid(gx, gy)
    p = np.column_stack([X.ravel(), Y.ravel()])
    p = p[np.hypot(p[:, 0], p[:, 1] - yc) < R]
    wx, wy = np.meshgrid((np.arange(-n - 4, n + 4) + 0.5) * L0, -(np.arange(4) + 0.5) * L0)
    return p, np.column_stack([wx.ravel(), wy.ravel()])


W = 40 * L0                      # channel width (m)
XL, XR = -W / 2, W / 2
YW = 1e-3                        # contact-line height (m)


def meniscus_y(x, theta):
    """Meniscus between x = ±W/2 meeting both walls at YW with angle theta (deg)."""
    c = np.cos(np.radians(theta))
    if abs(c) < 1e-12:
        return np.full_like(x, YW)
    R = W / (2 * abs(c))
    yc = YW + (W / 2) * np.tan(np.radians(theta))
    return yc - np.sign(c) * np.sqrt(R * R - x * x)


# ----------------------------------------------------------------- general intersection
def test_contact_angle_from_circle_hand_geometry():
    R = 1e-3
    wall = [0.0, 0.0]
    up = [0.0, 1.0]
    # centre R/2 below the wall: cos θ = (y_w − y_c)/R = 0.5 -> 60°, contacts at x = ±R sin60
    c = CircleFit.from_center_radius([0.0, -R / 2], R)
    ang, p = contact_angle_from_circle(c, wall, up, [0.0, 0.1e-3], near=[-1e-3, 0.0])
    assert ang == pytest.approx(60.0, abs=1e-9)
    np.testing.assert_allclose(p, [-R * np.sin(np.pi / 3), 0.0], atol=1e-15)
    ang, p = contact_angle_from_circle(c, wall, [0.0, -5.0], [0.0, 0.1e-3], near=[1e-3, 0.0])
    assert ang == pytest.approx(60.0, abs=1e-9) and p[0] > 0      # normal sign is irrelevant
    # centre above the wall -> > 90°
    c2 = CircleFit.from_center_radius([0.0, R / 2], R)
    assert contact_angle_from_circle(c2, wall, up, [0.0, 0.5e-3], near=[1e-3, 0])[0] == \
        pytest.approx(120.0, abs=1e-9)
    # same circle, liquid outside it (a bubble on the wall): the supplement
    assert contact_angle_from_circle(c, wall, up, [0.0, 2e-3], near=[1e-3, 0])[0] == \
        pytest.approx(120.0, abs=1e-9)
    # a tilted wall: rotate everything by 30°; the angle is invariant
    rot = np.array([[np.cos(0.5), -np.sin(0.5)], [np.sin(0.5), np.cos(0.5)]])
    cr = CircleFit.from_center_radius(rot @ [0.0, -R / 2], R)
    ang, p = contact_angle_from_circle(cr, [0, 0], rot @ up, rot @ [0.0, 0.1e-3], near=rot @ [-1e-3, 0])
    assert ang == pytest.approx(60.0, abs=1e-9)
    np.testing.assert_allclose(p, rot @ [-R * np.sin(np.pi / 3), 0.0], atol=1e-15)


def test_contact_angle_from_circle_errors():
    c = CircleFit.from_center_radius([0.0, 5e-3], 1e-3)          # does not reach y = 0
    with pytest.raises(ParameterError, match="does not intersect"):
        contact_angle_from_circle(c, [0, 0], [0, 1], [0, 4e-3])
    c = CircleFit.from_center_radius([0.0, 0.0], 1e-3)
    with pytest.raises(ParameterError, match="liquid_side_point"):
        contact_angle_from_circle(c, [0, 0], [0, 1], [5.0, 0.0])
    with pytest.raises(ParameterError, match="wall_normal"):
        contact_angle_from_circle(c, [0, 0], [0, 0], [0, 1e-4])
    with pytest.raises(ParameterError, match="wall_point"):
        contact_angle_from_circle(c, [0, np.nan], [0, 1], [0, 1e-4])
    with pytest.raises(ParameterError, match="circle"):
        contact_angle_from_circle((0, 0, 1), [0, 0], [0, 1], [0, 1e-4])


# ----------------------------------------------------------------- sessile drop
# R per angle: the cap must rise well above the 3 L0 exclusion zone. A 20° cap
# of R = 40 L0 is only 2.4 L0 high, so it gets R = 100 L0 (arc of 28°).
SESSILE_R = {20: 100 * L0, 40: 40 * L0}


@pytest.mark.parametrize("theta", [20, 40, 60, 80, 90, 100, 120, 140, 160])
def test_sessile_synthetic_arcs_within_one_degree(theta):
    R = SESSILE_R.get(theta, 30 * L0)
    p, span = sessile_arc(theta, R, rng=np.random.default_rng(theta))
    assert span > 25
    res = sessile_contact_angle(p, L0, 0.0, surface_mask=np.ones(len(p), bool))
    assert abs(res.angle - theta) < 1.0          # measured worst: 0.09° (40°)
    assert res.left == pytest.approx(res.right, abs=1e-9)
    half = R * np.sin(np.radians(theta))
    assert res.contact_left[0] == pytest.approx(-half, abs=0.5 * L0)
    assert res.contact_right[0] == pytest.approx(half, abs=0.5 * L0)
    assert res.base_width == pytest.approx(2 * half, abs=L0)
    assert 190 <= res.n <= 200 and res.rms < 2 * NOISE   # end points may dip into the 3 L0 zone
    # cos θ = (y_w − y_c)/R: centre above the wall iff θ > 90°
    if theta != 90:
        assert (res.circle.center[1] > 0) == (theta > 90)
    assert np.cos(np.radians(res.angle)) == pytest.approx(-res.circle.center[1] / res.circle.radius)


def test_sessile_exclusion_fit_height_and_side():
    rng = np.random.default_rng(7)
    p, _ = sessile_arc(70, 30 * L0, rng=rng, wall_y=2e-3, noise=0.0)
    low = p.copy()
    low[:, 1] -= 2.5 * L0                          # shift down: the lowest points fall in the 3 L0 zone
    mask = np.ones(len(p), bool)
    full = sessile_contact_angle(p, L0, 2e-3, surface_mask=mask)
    cut = sessile_contact_angle(low, L0, 2e-3, surface_mask=mask)
    assert cut.n < full.n                         # points within 3 L0 of the wall were excluded
    assert full.angle == pytest.approx(70.0, abs=1e-6)
    fh = sessile_contact_angle(p, L0, 2e-3, surface_mask=mask, fit_height=10 * L0)
    assert fh.n < full.n and fh.angle == pytest.approx(70.0, abs=1e-6)
    for side in ("left", "right"):
        r = sessile_contact_angle(p, L0, 2e-3, surface_mask=mask, side=side)
        assert r.n < full.n and r.angle == pytest.approx(70.0, abs=1e-6)
    # surface_offset grows the circle: a 0.5 L0 larger drop on the same wall
    off = sessile_contact_angle(p, L0, 2e-3, surface_mask=mask, surface_offset=0.5 * L0)
    assert off.circle.radius == pytest.approx(full.circle.radius + 0.5 * L0)
    assert off.angle > full.angle


@pytest.mark.parametrize("theta", [45, 60, 75, 90, 105, 120, 135, 150])
def test_sessile_lattice_drop_within_three_degrees(theta):
    """Particles of a square lattice inside a circle segment, wall particles below.

    The free surface of a lattice is a staircase (particle centres lie 0 to
    ~1 L0 inside the true circle and the set of surface particles changes in
    steps), so the fitted angle carries a discreteness error of order
    L0/R rad ≈ 2° at R = 30 L0: measured worst 2.3° at 150°, tolerance 3°.
    """
    p, wall = lattice_drop(theta, 30 * L0)
    res = sessile_contact_angle(p, L0, 0.0, others=wall)
    assert abs(res.angle - theta) < 3.0
    assert res.n > 40
    assert res.rms < 0.6 * L0


# ----------------------------------------------------------------- capillary meniscus
@pytest.mark.parametrize("theta", [20, 40, 60, 80, 90, 100, 120, 140, 160])
def test_capillary_synthetic_meniscus_within_one_degree(theta):
    rng = np.random.default_rng(100 + theta)
    x = np.linspace(XL + 3.2 * L0, XR - 3.2 * L0, 150)
    p = np.column_stack([x, meniscus_y(x, theta)]) + rng.normal(0, NOISE, (150, 2))
    res = capillary_contact_angles(p, L0, XL, XR, surface_mask=np.ones(len(p), bool))
    assert abs(res.left - theta) < 1.0            # measured worst: 0.22°
    assert abs(res.right - theta) < 1.0
    assert res.angle == pytest.approx(0.5 * (res.left + res.right))
    assert res.contact_y_left == pytest.approx(YW, abs=0.2 * L0)
    assert res.contact_y_right == pytest.approx(YW, abs=0.2 * L0)
    assert res.apex_y == pytest.approx(meniscus_y(np.array([0.0]), theta)[0], abs=0.1 * L0)
    if theta != 90:
        assert (res.apex_y < res.contact_y_left) == (theta < 90)     # wetting: liquid climbs the walls
    assert res.n == 150


def test_capillary_exactly_flat_meniscus_is_90_degrees():
    x = np.linspace(XL + 3.5 * L0, XR - 3.5 * L0, 30)
    p = np.column_stack([x, np.full_like(x, YW)])
    res = capillary_contact_angles(p, L0, XL, XR, surface_mask=np.ones(len(p), bool))
    assert res.left == pytest.approx(90.0, abs=1e-6) and res.right == pytest.approx(90.0, abs=1e-6)
    assert res.apex_y == pytest.approx(YW, abs=1e-12)


def lattice_column(theta, wall_layers=4):
    gx = (np.arange(-20, 20) + 0.5) * L0
    gy = YW - 60 * L0 + np.arange(0, 100) * L0
    X, Y = np.meshgrid(gx, gy)
    X, Y = X.ravel(), Y.ravel()
    keep = Y < meniscus_y(X, theta)
    liquid = np.column_stack([X[keep], Y[keep]])
    k = np.arange(wall_layers) + 0.5
    side = [np.column_stack([np.full_like(gy, x0), gy]) for x0 in np.concatenate([XL - k * L0, XR + k * L0])]
    bx, by = np.meshgrid((np.arange(-24, 24) + 0.5) * L0, gy[0] - (k + 0.5) * L0)
    wall = np.vstack(side + [np.column_stack([bx.ravel(), by.ravel()])])
    return liquid, wall


@pytest.mark.parametrize("theta", [60, 90, 120])
def test_capillary_lattice_column_within_three_degrees(theta):
    """A lattice column under a circular meniscus, walls on three sides; free
    surface found automatically (bottom and side particles not flagged).
    Lattice discreteness as for the sessile drop: measured worst 2.1°."""
    liquid, wall = lattice_column(theta)
    res = capillary_contact_angles(liquid, L0, XL, XR, others=wall)
    assert abs(res.left - theta) < 3.0 and abs(res.right - theta) < 3.0
    assert res.circle.rms < 0.6 * L0


def test_capillary_meniscus_selection_ignores_lower_surface():
    """Without walls in `others` the bottom row is free surface too; the
    per-column 'top within depth' selection keeps only the meniscus."""
    liquid, _ = lattice_column(90)
    res = capillary_contact_angles(liquid, L0, XL, XR)
    assert res.left == pytest.approx(90.0, abs=1e-6)
    assert res.apex_y == pytest.approx(liquid[:, 1].max(), abs=1e-12)


def test_meniscus_profile_follows_the_lattice_column_under_its_arc():
    """Every L0-wide column's highest particle lies on or at most one spacing under the arc it was cut by."""
    theta = 60
    liquid, _ = lattice_column(theta)
    x, top = meniscus_profile(liquid, L0, XL, XR)
    assert x.size == round((XR - XL) / L0) and x[0] == pytest.approx(XL + 0.5 * L0)
    gap = meniscus_y(x, theta) - top
    assert np.all(gap >= -1e-12) and np.all(gap < L0)
    assert top[0] > top[x.size // 2]                               # a wetting meniscus climbs the walls
    with pytest.raises(ParameterError, match="x_right"):
        meniscus_profile(liquid, L0, XR, XL)


# ----------------------------------------------------------------- bad input
def test_contact_angle_functions_bad_input():
    p, _ = sessile_arc(90, 30 * L0, rng=np.random.default_rng(0))
    m = np.ones(len(p), bool)
    with pytest.raises(ParameterError, match="spacing"):
        sessile_contact_angle(p, -L0, 0.0, surface_mask=m)
    with pytest.raises(ParameterError, match="positions"):
        sessile_contact_angle(p[:, :1], L0, 0.0)
    with pytest.raises(ParameterError, match="positions"):
        sessile_contact_angle(np.vstack([p, [[np.nan, 0.0]]]), L0, 0.0)
    with pytest.raises(ParameterError, match="surface_mask"):
        sessile_contact_angle(p, L0, 0.0, surface_mask=m[:-1])
    with pytest.raises(ParameterError, match="side"):
        sessile_contact_angle(p, L0, 0.0, surface_mask=m, side="top")
    with pytest.raises(ParameterError, match="exclude_layers"):
        sessile_contact_angle(p, L0, 0.0, surface_mask=m, exclude_layers=-1)
    with pytest.raises(ParameterError, match="fit_height"):
        sessile_contact_angle(p, L0, 0.0, surface_mask=m, fit_height=0.0)
    with pytest.raises(ParameterError, match="free-surface particles"):
        sessile_contact_angle(p, L0, 1.0, surface_mask=m)        # everything below the wall zone
    with pytest.raises(ParameterError, match="x_right"):
        capillary_contact_angles(p, L0, 1e-3, 0.0, surface_mask=m)
    with pytest.raises(ParameterError, match="exclude_layers"):
        capillary_contact_angles(p, L0, 0.0, 4 * L0, surface_mask=m)
    with pytest.raises(ParameterError, match="depth"):
        capillary_contact_angles(p, L0, XL, XR, surface_mask=m, depth=-1.0)


@pytest.mark.parametrize("theta", [60, 85, 120])
def test_sessile_outer_only_drops_bulk_particles_flagged_as_surface(theta):
    # a disordered drop's surface detector also flags bulk particles a few spacings inside; one-sided
    # outliers pull the fit inwards, the outermost-per-sector filter removes them
    rng = np.random.default_rng(theta)
    R = 50 * L0
    p, _ = sessile_arc(theta, R, n=600, rng=rng)
    yc = -R * np.cos(np.radians(theta))
    r_in = R - rng.uniform(1.0, 4.0, 150) * L0
    phi = rng.uniform(0.0, np.pi, 150)
    inner = np.column_stack([r_in * np.cos(phi), yc + r_in * np.sin(phi)])
    inner = inner[inner[:, 1] > 3.5 * L0]
    pts = np.vstack([p, inner])
    mask = np.ones(len(pts), bool)
    plain = sessile_contact_angle(pts, L0, 0.0, surface_mask=mask)
    outer = sessile_contact_angle(pts, L0, 0.0, surface_mask=mask, outer_only=True)
    assert abs(outer.angle - theta) < 1.0
    assert outer.rms < 0.2 * L0 < plain.rms
    assert outer.n < plain.n


def test_an_interface_parallel_to_the_wall_has_no_contact_angle():
    """A straight interface along the wall gave 0° with a contact point 1.6e16 m away (rounding defeated the
    exact parallel test)."""
    from sphlab.measure import fit_circle
    from sphlab.measure.contact_angle import contact_angle_from_circle
    flat = fit_circle([[0.0, 1.0], [1.0, 1.0], [2.0, 1.0]])
    with pytest.raises(ParameterError, match="parallel"):
        contact_angle_from_circle(flat, [0.0, 0.0], [0.0, 1.0], [0.0, 0.5])
