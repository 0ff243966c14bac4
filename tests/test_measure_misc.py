"""Free surface, Young–Laplace/virial, power law and correlations, statistics."""
import numpy as np
import pytest

from sphlab.errors import ParameterError, ParameterTypeError
from sphlab.measure import (bootstrap, bracke_1989, bulk_mask, cos_difference, cox_1986,
                            fit_power_law, free_surface, jiang_1979, laplace_slope,
                            seebergh_berg_1992, surface_indicators, virial_pressure, windowed,
                            young_laplace_surface_tension)

L0 = 25e-6


# ----------------------------------------------------------------- free surface
def square_lattice(nx, ny, x0=0.0, y0=0.0):
    X, Y = np.meshgrid(x0 + (np.arange(nx) + 0.5) * L0, y0 + (np.arange(ny) + 0.5) * L0)
    return np.column_stack([X.ravel(), Y.ravel()])


def test_free_surface_lattice_disk_flags_only_the_outer_ring():
    R = 15.3 * L0
    g = np.arange(-20, 21) * L0
    X, Y = np.meshgrid(g, g)
    p = np.column_stack([X.ravel(), Y.ravel()])
    r = np.hypot(p[:, 0], p[:, 1])
    p, r = p[r < R], r[r < R]
    m = free_surface(p, L0)
    assert not m[r < R - 2 * L0].any()                    # interior clean
    assert m[r > R - 0.5 * L0].all()                      # outermost particles flagged
    ang = np.arctan2(p[:, 1], p[:, 0])
    for k in range(36):                                   # closed ring: outermost of every sector
        s = np.flatnonzero((ang >= -np.pi + k * np.pi / 18) & (ang < -np.pi + (k + 1) * np.pi / 18))
        assert m[s[np.argmax(r[s])]]
    assert 90 < m.sum() < 140                             # about one ring of 2πR/L0 ≈ 96 (+ staircase)


def test_free_surface_block_on_a_wall():
    nx, ny = 20, 10
    block = square_lattice(nx, ny)
    wall = square_lattice(nx + 8, 4, x0=-4 * L0, y0=-4 * L0)
    m = free_surface(block, L0, others=wall).reshape(ny, nx)
    m0 = free_surface(block, L0).reshape(ny, nx)
    assert m[-1].all()                                    # top row
    assert m[:, 0].all() and m[:, -1].all()               # side columns
    assert not m[0, 1:-1].any()                           # bottom row touches the wall: not surface
    assert m0[0].all()                                    # ... but is without the wall
    assert not m[1:-2, 1:-1].any()                        # interior
    off, cnt = surface_indicators(block, L0, others=wall)
    off = off.reshape(ny, nx)
    assert off[-1, 10] == pytest.approx(5 / 8)            # flat edge: Σ dy = 5 L0 over 8 neighbours
    assert off[-2, 10] == pytest.approx(2 / 11)
    assert cnt.reshape(ny, nx)[4, 10] == 12               # bulk of a square lattice, r = 2 L0


def test_free_surface_3d_cube_and_isolated_particles():
    g = (np.arange(8) + 0.5) * L0
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    cube = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    m = free_surface(cube, L0)
    assert m.sum() == 8**3 - 6**3                         # exactly the outer layer
    lone = np.vstack([square_lattice(10, 10), [[1e-2, 1e-2]], np.column_stack([np.arange(10) * L0, np.full(10, 5e-3)])])
    m = free_surface(lone, L0)
    assert m[100] and m[101:].all()                       # an isolated particle and a filament


def test_free_surface_bad_input():
    p = square_lattice(3, 3)
    with pytest.raises(ParameterError, match="spacing"):
        free_surface(p, -L0)
    with pytest.raises(ParameterError, match="positions"):
        free_surface(np.ones((4, 4)), L0)
    with pytest.raises(ParameterError, match="others"):
        free_surface(p, L0, others=np.ones((3, 3)))
    with pytest.raises(ParameterError, match="radius_factor"):
        free_surface(p, L0, radius_factor=0.5)
    with pytest.raises(ParameterError, match="threshold"):
        free_surface(p, L0, threshold=0.0)


# ----------------------------------------------------------------- virial & Young–Laplace
def test_virial_pressure_hand_checked():
    dx = [[1e-5, 0.0], [0.0, 2e-5], [1e-5, 1e-5]]
    f = [[2e-3, 0.0], [0.0, 1e-3], [1e-3, -1e-3]]         # r·F = 2e-8, 2e-8, 0
    assert virial_pressure(dx, f, volume=1e-8, dim=2) == pytest.approx(4e-8 / (2 * 1e-8))
    # 3D: one repulsive pair, r·F = 3e-9 N·m, V = 1e-12 m³ -> 1000 Pa
    assert virial_pressure([[1e-6, 1e-6, 1e-6]], [[1e-3, 1e-3, 1e-3]], 1e-12, 3) == pytest.approx(1000.0)
    assert virial_pressure(np.empty((0, 2)), np.empty((0, 2)), 1.0, 2) == 0.0
    with pytest.raises(ParameterError, match="force_pairs"):
        virial_pressure(dx, np.ones((3, 3)), 1e-8, 2)
    with pytest.raises(ParameterError, match="volume"):
        virial_pressure(dx, f, 0.0, 2)
    with pytest.raises(ParameterError, match="dim"):
        virial_pressure(dx, f, 1.0, 4)


def test_bulk_mask():
    p = np.array([[0.0, 0.0], [0.5e-3, 0.0], [0.8e-3, 0.0], [0.0, 1.1e-3]])
    np.testing.assert_array_equal(bulk_mask(p, [0, 0], 1e-3, 0.3e-3), [True, True, False, False])
    with pytest.raises(ParameterError, match="margin"):
        bulk_mask(p, [0, 0], 1e-3, 2e-3)
    with pytest.raises(ParameterError, match="center"):
        bulk_mask(p, [0, 0, 0], 1e-3, 0.0)


def test_young_laplace_and_slope():
    assert young_laplace_surface_tension(280.0, 1e-3, 2) == pytest.approx(0.28)
    assert young_laplace_surface_tension(560.0, 1e-3, 3) == pytest.approx(0.28)
    np.testing.assert_allclose(young_laplace_surface_tension([280.0, 560.0], [1e-3, 5e-4], 2), [0.28, 0.28])
    radii = np.array([0.3, 0.5, 0.8, 1.0, 1.5]) * 1e-3
    for dim in (2, 3):
        p = 0.28 * (dim - 1) / radii + 101325.0           # exact data with an outside pressure
        fit = laplace_slope(p, radii, dim)
        assert fit.gamma == pytest.approx(0.28, rel=1e-10)
        assert fit.intercept == pytest.approx(101325.0, rel=1e-12)
        assert fit.r2 == pytest.approx(1.0) and fit.gamma_std_err < 1e-8
    rng = np.random.default_rng(5)
    radii = np.linspace(0.3, 1.5, 12) * 1e-3              # 12 drops: 10 dof for the t-interval
    p = 0.28 / radii + rng.normal(0, 20.0, radii.size)    # homoscedastic noise, 20 Pa
    gamma, se, icpt, r2 = laplace_slope(p, radii, 2)
    assert abs(gamma - 0.28) < 3 * se and se > 0 and r2 > 0.95
    with pytest.raises(ParameterError, match="radius"):
        young_laplace_surface_tension(1.0, -1e-3, 2)
    with pytest.raises(ParameterError, match="at least 3"):
        laplace_slope([1.0, 2.0], [1e-3, 2e-3], 2)
    with pytest.raises(ParameterError, match="radii"):
        laplace_slope([1.0, 2.0, 3.0], [1e-3, 1e-3, 1e-3], 2)


# ----------------------------------------------------------------- power law & correlations
def test_power_law_recovers_paper_like_constants_within_uncertainty():
    A, B = 1.8, 0.531                                     # B of the paper's advancing case
    ca = np.logspace(-5, -2, 40)
    hits = 0
    for seed in range(10):
        rng = np.random.default_rng(seed)
        y = A * ca**B * np.exp(rng.normal(0, 0.1, ca.size))
        fit = fit_power_law(ca, y)
        assert abs(fit.B - B) < 3 * fit.B_err and abs(fit.A - A) < 3 * fit.A_err
        hits += abs(fit.B - B) < fit.B_err
        assert fit.n == 40 and fit.n_ignored == 0 and fit.r2 > 0.95
    assert hits >= 4                                      # ~68 % expected within 1σ
    y = A * ca**B
    y[[3, 7]] = 0.0
    y[10] = -0.1
    fit = fit_power_law(np.concatenate([ca, [0.0]]), np.concatenate([y, [0.5]]), method="nonlinear")
    assert fit.n_ignored == 4 and fit.n == 37
    assert fit.A == pytest.approx(A, rel=1e-6) and fit.B == pytest.approx(B, rel=1e-6)
    with pytest.raises(ParameterError, match="at least 3"):
        fit_power_law([1e-3, 0.0, -1.0], [0.1, 0.1, 0.1])
    with pytest.raises(ParameterError, match="method"):
        fit_power_law(ca, y, method="linear")
    with pytest.raises(ParameterError, match="dcos"):
        fit_power_law(ca, y[:-1])
    with pytest.raises(ParameterError, match="all be equal"):           # gave B_err = nan
        fit_power_law([1e-3, 1e-3, 1e-3 + 1e-18], [0.1, 0.2, 0.3])


def test_correlations_known_values():
    c60 = 0.5
    # Bracke: cos θd = cos60 − 2·√0.01·(1 + cos60) = 0.2
    assert np.cos(np.radians(bracke_1989(0.01, 60.0))) == pytest.approx(0.5 - 0.2 * 1.5)
    assert bracke_1989(0.01, 60.0) == pytest.approx(np.degrees(np.arccos(0.2)))
    f = np.tanh(4.96 * 0.01**0.702)
    assert np.cos(np.radians(jiang_1979(0.01, 60.0))) == pytest.approx(c60 - f * (1 + c60))
    f = 2.24 * 1e-3**0.54
    assert np.cos(np.radians(seebergh_berg_1992(1e-3, 60.0))) == pytest.approx(c60 - f * (1 + c60))
    f = 4.47 * 1e-3**0.42
    assert np.cos(np.radians(seebergh_berg_1992(1e-3, 60.0, regime="alternative"))) == \
        pytest.approx(c60 - f * (1 + c60))
    for corr in (jiang_1979, bracke_1989, seebergh_berg_1992):
        assert corr(0.0, 69.53) == pytest.approx(69.53)               # Ca = 0: static angle
        assert np.all(np.diff(corr(np.logspace(-6, -2, 5), 60.0)) > 0)   # advancing: increases
    assert np.isnan(bracke_1989(0.5, 60.0))                            # f = 1.41 > 1: out of range
    assert cox_1986(60.0, 0.01, 10.0) == pytest.approx(np.degrees(np.cbrt((np.pi / 3) ** 3 + 0.9)))
    assert cox_1986(60.0, 0.0, 10.0) == pytest.approx(60.0)
    assert np.isnan(cox_1986(10.0, -0.01, 10.0))
    assert cos_difference(90.0, 60.0) == pytest.approx(0.5)
    with pytest.raises(ParameterError, match="ca"):
        bracke_1989(-1e-3, 60.0)
    with pytest.raises(ParameterError, match="theta_s"):
        jiang_1979(1e-3, 200.0)
    with pytest.raises(ParameterError, match="regime"):
        seebergh_berg_1992(1e-3, 60.0, regime="high")


# ----------------------------------------------------------------- statistics
def test_windowed_and_bootstrap():
    t = np.arange(10) * 1e-3
    v = np.arange(10.0)
    m = windowed(t, v, t_min=2e-3, t_max=5e-3)
    assert (m.value, m.n) == (3.5, 4)
    assert m.std == pytest.approx(np.std([2, 3, 4, 5], ddof=1))
    assert m.sem == pytest.approx(m.std / 2)
    assert "±" in str(m)
    assert windowed(t, v).n == 10
    one = windowed(t, v, t_min=9e-3)
    assert one.value == 9.0 and np.isnan(one.std)
    with pytest.raises(ParameterError, match="no samples"):
        windowed(t, v, t_min=1.0)
    with pytest.raises(ParameterError, match="values"):
        windowed(t, v[:-1])
    rng = np.random.default_rng(11)
    x = rng.normal(2.0, 1.0, 400)
    val, sd = bootstrap(x, rng=np.random.default_rng(0))
    assert val == pytest.approx(x.mean())
    assert sd == pytest.approx(1.0 / np.sqrt(400), rel=0.15)
    val2, sd2 = bootstrap(x, stat=lambda s: float(np.median(s)), n_boot=300, rng=np.random.default_rng(0))
    assert val2 == pytest.approx(np.median(x)) and 0.5 / 20 < sd2 < 2.5 / 20
    assert bootstrap(x, rng=np.random.default_rng(0)) == (val, sd)      # reproducible
    with pytest.raises(ParameterError, match="rng"):
        bootstrap(x, rng=np.random.RandomState(0))
    with pytest.raises(ParameterError, match="n_boot"):
        bootstrap(x, n_boot=1, rng=np.random.default_rng(0))


def test_block_sem_of_a_correlated_series():
    """AR(1) with φ = 0.9: the error of the mean is σ/√n·√((1+φ)/(1−φ)) = 4.36 × the naive σ/√n."""
    from sphlab.measure import block_sem
    rng = np.random.default_rng(7)
    phi, n, reps = 0.9, 4000, 200
    e = rng.standard_normal((reps, n))
    x = np.empty_like(e)
    x[:, 0] = e[:, 0] / np.sqrt(1 - phi ** 2)
    for k in range(1, n):
        x[:, k] = phi * x[:, k - 1] + e[:, k]
    sigma = 1 / np.sqrt(1 - phi ** 2)
    true_sem = sigma / np.sqrt(n) * np.sqrt((1 + phi) / (1 - phi))
    est = np.array([block_sem(xi, 8) for xi in x])
    # the mean over 200 series of an 8-block estimate: within 10 % of the exact value (its own spread is ≈ 27 %/√200)
    assert np.mean(est) == pytest.approx(true_sem, rel=0.10)
    assert np.std(x.mean(axis=1)) == pytest.approx(true_sem, rel=0.15)     # the estimate estimates the real scatter
    with pytest.raises(ParameterError, match="n_blocks"):
        block_sem(np.ones(10), 8)


def test_boundary_ring_and_young_laplace_check_their_shapes():
    from sphlab.measure import young_laplace_surface_tension
    from sphlab.measure.surface import boundary_ring
    for x, center, what in ((np.empty((0, 2)), [0.0, 0.0], "at least one"), (np.ones(4), [0.0, 0.0], "shape"),
                            (np.ones((3, 3)), [0.0, 0.0], "shape"), (np.ones((3, 2)), [np.nan, 0.0], "center")):
        with pytest.raises(ParameterError, match=what):
            boundary_ring(x, center, 8)
    with pytest.raises(ParameterError, match="equal shape"):
        young_laplace_surface_tension([1.0, 2.0], [1.0, 2.0, 3.0], 2)
    assert young_laplace_surface_tension([100.0, 200.0], 1e-3, 2) == pytest.approx([0.1, 0.2])


def test_power_law_angle_inverts_eq2_and_has_no_angle_beyond_its_range():
    """θd of Eq. 2 (used to draw fitted laws as angles) gives back A Ca^B through cos_difference, both ways."""
    from sphlab.measure import power_law_angle
    ca = np.logspace(-4, -1, 7)
    for direction in ("advance", "recede"):
        th = power_law_angle(ca, 65.0, 1.2, 0.5, direction)
        assert (th > 65.0).all() if direction == "advance" else (th < 65.0).all()
        assert cos_difference(th, 65.0) == pytest.approx(1.2 * ca ** 0.5, rel=1e-10)
    assert np.isnan(power_law_angle(10.0, 65.0, 1.2, 0.5, "advance"))        # cos θd < -1
    with pytest.raises(ParameterError, match="direction"):
        power_law_angle(ca, 65.0, 1.2, 0.5, "sideways")
    for bad, what in (((-1e-3,), "ca"), ((ca, 190.0), "theta_s"), ((ca, 65.0, -0.1), "A"),
                      ((ca, 65.0, 1.2, float("nan")), "B"), ((ca, 65.0, 1.2, "half"), "B")):
        args = (*bad, *(ca, 65.0, 1.2, 0.5)[len(bad):])
        with pytest.raises((ParameterError, ParameterTypeError), match=what):
            power_law_angle(*args)
