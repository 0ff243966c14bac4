"""Circle and sphere fits (sphlab.measure.circle)."""
import numpy as np
import pytest

from sphlab.errors import ParameterError
from sphlab.measure import CircleFit, circle_distances, fit_circle, fit_sphere

L0 = 25e-6          # particle spacing of the paper (m)


def arc_points(center, radius, deg_from, deg_to, n, noise, rng):
    phi = np.radians(np.linspace(deg_from, deg_to, n))
    p = np.asarray(center) + radius * np.column_stack([np.cos(phi), np.sin(phi)])
    return p + rng.normal(0.0, noise, p.shape)


@pytest.mark.parametrize("method", ["taubin+geometric", "geometric", "taubin", "kasa"])
def test_full_circle_with_noise_radius_within_half_percent(method):
    rng = np.random.default_rng(1)
    R = 30 * L0
    c = np.array([1.2e-3, 0.4e-3])
    p = arc_points(c, R, 0, 360, 300, 0.05 * L0, rng)[:-1]
    fit = fit_circle(p, method=method)
    assert abs(fit.radius / R - 1) < 0.005
    assert np.linalg.norm(fit.center - c) < 0.05 * L0
    assert fit.rms == pytest.approx(0.05 * L0, rel=0.15)
    assert fit.n == 299 and fit.method == method
    assert fit.curvature == pytest.approx(1 / fit.radius)
    assert np.linalg.norm(fit.anchor - fit.center) == pytest.approx(fit.radius, rel=1e-9)


def test_three_points_give_the_circumcircle():
    p = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]) * 1e-3 + [2e-3, 3e-3]
    for method in ("kasa", "taubin", "taubin+geometric"):
        fit = fit_circle(p, method=method)
        assert fit.radius == pytest.approx(1e-3, rel=1e-9)
        np.testing.assert_allclose(fit.center, [2e-3, 3e-3], atol=1e-12)
        assert fit.rms < 1e-12


def test_kasa_short_arc_bias_versus_taubin_geometric():
    """Kåsa minimises (ρ²−R²)² and shrinks circles fitted to short noisy arcs.

    30° arc, R = 30 L0, noise 0.2 L0, 20 seeds: Kåsa's radius is ~27 % too
    small on average; Taubin + geometric is 3.2 ± 1.3 % too large (measured; the geometric fit's known
    small positive bias on short noisy arcs), an eighth of Kåsa's error.
    """
    R = 30 * L0
    err = {"kasa": [], "taubin+geometric": []}
    for seed in range(20):
        p = arc_points([0, 0], R, 75, 105, 100, 0.2 * L0, np.random.default_rng(seed))
        for m in err:
            err[m].append(fit_circle(p, method=m).radius / R - 1)
    kasa, tg = np.mean(err["kasa"]), np.mean(err["taubin+geometric"])
    assert kasa == pytest.approx(-0.27, abs=0.04)
    sem = np.std(err["taubin+geometric"], ddof=1) / np.sqrt(20)
    assert 0.0 < tg < 0.05 and sem < 0.02
    assert abs(tg) < abs(kasa) / 6


def test_collinear_points_fit_a_straight_line():
    x = np.linspace(0, 1e-3, 50)
    p = np.column_stack([x, np.full_like(x, 2e-3)])
    fit = fit_circle(p)
    assert fit.curvature * 1e-3 < 1e-9          # flat to rounding
    assert fit.anchor[1] == pytest.approx(2e-3, abs=1e-15)
    assert abs(fit.normal[1]) == pytest.approx(1.0)
    assert np.max(np.abs(circle_distances(p, fit))) < 1e-15


def test_robust_loss_ignores_outliers():
    rng = np.random.default_rng(3)
    R = 30 * L0
    p = arc_points([0, 0], R, 20, 160, 120, 0.05 * L0, rng)
    p[::20] += [0.0, 6 * L0]                      # 6 stray particles, 6 L0 off the surface
    lin = fit_circle(p, loss="linear")
    rob = fit_circle(p, loss="soft_l1")
    assert abs(rob.radius / R - 1) < 0.005
    assert abs(lin.radius / R - 1) > 2 * abs(rob.radius / R - 1)
    rob2 = fit_circle(p, loss="huber", f_scale=0.1 * L0)
    assert abs(rob2.radius / R - 1) < 0.005


def test_offset_implicit_and_distances():
    c = CircleFit.from_center_radius([1e-3, 2e-3], 5e-4)
    assert c.implicit([[1e-3, 2e-3]])[0] < 0 < c.implicit([[2e-3, 2e-3]])[0]
    np.testing.assert_allclose(c.distance([[1e-3, 2.7e-3], [1e-3, 2.2e-3]]), [2e-4, -3e-4], atol=1e-15)
    big = c.offset(1e-4)
    assert big.radius == pytest.approx(6e-4) and np.allclose(big.center, c.center)
    np.testing.assert_allclose(big.distance([[1e-3, 2.6e-3]]), [0.0], atol=1e-15)
    with pytest.raises(ParameterError, match="distance"):
        c.offset(-1e-3)


def test_sphere_fit():
    rng = np.random.default_rng(4)
    R = 30 * L0
    c = np.array([1e-3, 2e-3, 3e-3])
    u = rng.normal(size=(500, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    p = c + R * u + rng.normal(0, 0.05 * L0, (500, 3))
    for method in ("taubin+geometric", "taubin", "kasa"):
        fit = fit_sphere(p, method=method)
        assert abs(fit.radius / R - 1) < 0.005
        assert np.linalg.norm(fit.center - c) < 0.05 * L0
    cap = p[u[:, 2] > 0.3]                       # a cap (as a 3D sessile drop)
    fit = fit_sphere(cap)
    assert abs(fit.radius / R - 1) < 0.005
    assert fit.n == len(cap)


@pytest.mark.parametrize("points, match", [
    (np.zeros((2, 2)) + [[0, 0], [1, 1]], "at least 3"),
    ([[0.0, 0.0], [1.0, np.nan], [2.0, 0.0]], "finite"),
    (np.ones((5, 3)), "shape"),
    (np.ones(6), "shape"),
    (np.ones((5, 2)), "distinct"),
    ([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]], "3 distinct points"),        # gave a radius of 5e16
])
def test_fit_circle_bad_input(points, match):
    with pytest.raises(ParameterError, match="points"):
        fit_circle(points)
    with pytest.raises(ParameterError, match=match):
        fit_circle(points)


def test_kasa_refuses_collinear_points_and_fits_do_not_depend_on_the_units():
    """Kåsa's algebraic form has no straight line: collinear points gave a circle of radius 1.1 (Taubin returns
    the line); points in units of 1e-200 or 1e200 m were "coincident" by under- or overflow."""
    line = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]
    with pytest.raises(ParameterError, match="collinear"):
        fit_circle(line, method="kasa")
    assert fit_circle(line).curvature == pytest.approx(0.0, abs=1e-9)
    t = np.linspace(0.0, 1.0, 20)
    arc = np.c_[np.cos(t), np.sin(t)]
    for unit in (1e-200, 1e200):
        assert fit_circle(arc * unit).radius / unit == pytest.approx(1.0, rel=1e-9)


def test_fit_circle_bad_options_and_sphere_inputs():
    p = arc_points([0, 0], 1.0, 0, 90, 10, 0.0, np.random.default_rng(0))
    with pytest.raises(ParameterError, match="method"):
        fit_circle(p, method="pratt")
    with pytest.raises(ParameterError, match="loss"):
        fit_circle(p, loss="l2")
    with pytest.raises(ParameterError, match="f_scale"):
        fit_circle(p, loss="soft_l1", f_scale=-1.0)
    with pytest.raises(ParameterError, match="at least 4"):
        fit_sphere(np.eye(3))
    with pytest.raises(ParameterError, match="points"):
        fit_sphere(np.ones((5, 2)))
    plane = np.column_stack([np.random.default_rng(1).normal(size=(20, 2)), np.zeros(20)])
    with pytest.raises(ParameterError, match="sphere"):
        fit_sphere(plane)
