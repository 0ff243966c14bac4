"""Smoothing kernels (sphlab.kernels): normalisation, derivatives, support, lattice sums, bad input."""
import math

import numpy as np
import pytest
from scipy import integrate
from scipy.special import erfc

from sphlab import Particles, Periodic, Solver, TaitEOS, lattice
from sphlab.errors import ParameterError
from sphlab.kernels import KERNELS, Gaussian, Kernel, make_kernel

NAMES = sorted(KERNELS)
DIMS = (1, 2, 3)
H = 7.5e-5                       # the paper's h = 3 L0 (m)
#: expected support q_max = support / h
Q_MAX = {"gaussian": 3.0, "cubic": 2.0, "quintic": 3.0, "wendland_c2": 2.0, "wendland_c4": 2.0}


def radial_integral(k: Kernel) -> float:
    """∫ W dV over R^d by adaptive quadrature in r (W is radial), split at the spline knots."""
    shell = {1: lambda r: 2.0, 2: lambda r: 2.0 * math.pi * r, 3: lambda r: 4.0 * math.pi * r * r}[k.dim]
    knots = [0.0] + [q * k.h for q in (1.0, 2.0) if q < k.q_max] + [k.support]
    total = 0.0
    for a, b in zip(knots[:-1], knots[1:]):
        val, err = integrate.quad(lambda r: shell(r) * float(k.value(r)), a, b, epsabs=0.0, epsrel=1e-13,
                                  limit=200)
        total += val
    return total


def gaussian_truncation_deficit(dim: int) -> float:
    """Mass of the untruncated Gaussian beyond q = 3 (analytic)."""
    return {1: erfc(3.0),
            2: math.exp(-9.0),
            3: erfc(3.0) + 6.0 / math.sqrt(math.pi) * math.exp(-9.0)}[dim]


@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("name", NAMES)
def test_normalisation_by_quadrature(name, dim):
    k = make_kernel(name, H, dim)
    integral = radial_integral(k)
    if name == "gaussian":
        # truncated at 3h: the missing mass is known exactly
        assert abs(integral - 1.0) < 1e-3
        assert integral == pytest.approx(1.0 - gaussian_truncation_deficit(dim), abs=1e-10)
    else:
        assert integral == pytest.approx(1.0, abs=1e-10)      # the quadrature gives 1 to ~1e-15


@pytest.mark.parametrize("name", NAMES)
def test_normalisation_2d_cartesian_midpoint_sum(name):
    """Independent of the radial formula: a fine Cartesian midpoint sum of W(|x|) over the support square."""
    k = make_kernel(name, 1.0, 2)
    n = 1200
    s = np.linspace(-k.support, k.support, n + 1)
    c = 0.5 * (s[1:] + s[:-1])
    X, Y = np.meshgrid(c, c, indexing="ij")
    total = k.value(np.hypot(X, Y)).sum() * (s[1] - s[0]) ** 2
    expected = 1.0 - (math.exp(-9.0) if name == "gaussian" else 0.0)
    assert total == pytest.approx(expected, abs=2e-5)


@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("name", NAMES)
def test_derivative_matches_central_difference(name, dim):
    k = make_kernel(name, H, dim)
    # avoid the knots q = 1, 2 and the support edge, where one-sided shapes differ
    q = np.concatenate([np.linspace(0.02, 0.98, 25), np.linspace(1.02, 1.98, 25),
                        np.linspace(2.02, k.q_max - 0.02, 25) if k.q_max > 2 else np.zeros(0)])
    r = q * k.h
    d = 1e-6 * k.h
    fd = (k.value(r + d) - k.value(r - d)) / (2.0 * d)
    ana = k.derivative(r)
    scale = np.max(np.abs(ana))
    assert np.max(np.abs(ana - fd)) < 1e-7 * scale
    assert np.all(ana <= 0.0)            # monotonically decreasing shapes


@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("name", [n for n in NAMES if make_kernel(n, H).f_over_w is not None])
def test_declared_f_over_w_holds(name, dim):
    # the engines take F = (dW/dr)/r from W with this constant: it must be the kernel's own relation
    k = make_kernel(name, H, dim)
    q = np.linspace(1e-3, k.q_max * 1.2, 400)
    w, dwdq = k.shape_functions
    assert np.allclose(dwdq(q) / q, k.f_over_w * w(q), rtol=1e-13, atol=0.0)


@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("name", NAMES)
def test_zero_beyond_support(name, dim):
    k = make_kernel(name, H, dim)
    assert k.support == pytest.approx(Q_MAX[name] * H, rel=1e-15)
    r_out = np.linspace(k.support, 3.0 * k.support, 200)
    assert np.all(k.value(r_out) == 0.0)
    assert np.all(k.derivative(r_out) == 0.0)
    r_in = k.support * (1.0 - 1e-3)
    assert float(k.value(r_in)) > 0.0
    assert k.w0() == pytest.approx(float(k.value(0.0)))
    assert k.w0() > 0.0


@pytest.mark.parametrize("dim", (2, 3))
@pytest.mark.parametrize("name", NAMES)
def test_gradient_vector(name, dim):
    k = make_kernel(name, H, dim)
    rng = np.random.default_rng(7)
    dx = rng.uniform(-1.1 * k.support, 1.1 * k.support, size=(500, dim))
    r = np.linalg.norm(dx, axis=1)
    g = k.gradient(dx)
    expected = (k.derivative(r) / r)[:, None] * dx
    np.testing.assert_allclose(g, expected, rtol=1e-12, atol=1e-14 * np.max(np.abs(expected)))  # round-off
    np.testing.assert_allclose(k.gradient(-dx), -g, rtol=1e-12)           # antisymmetric (to round-off)
    np.testing.assert_allclose(k.gradient(dx, r), g, rtol=1e-12)          # r passed in
    assert np.all(k.gradient(np.zeros((3, dim))) == 0.0)                  # zero, not NaN, at r = 0


def _periodic_lattice_density(name: str, n: int = 30, L0: float = 2.5e-5, rho0: float = 1000.0):
    """Summation density on an n × n periodic square lattice, h = 3 L0, m = ρ0 L0² (via the solver)."""
    x = lattice([0.0, 0.0], [n * L0, n * L0], L0)
    P = Particles.create(x, mass=rho0 * L0 ** 2, rho0=rho0)
    k = make_kernel(name, 3.0 * L0, 2)
    s = Solver(P, k, [], TaitEOS(rho0, 3.0), boundaries=[Periodic(0, 0.0, n * L0), Periodic(1, 0.0, n * L0)],
               density="summation", checks=None)
    s.derivatives()
    return s.particles.rho, s


@pytest.mark.parametrize("name", NAMES)
def test_lattice_summation_density_reproduces_rho0(name):
    rho, s = _periodic_lattice_density(name)
    assert np.all(np.abs(rho / 1000.0 - 1.0) < 5e-3)
    k = s.kernel
    m = 1000.0 * (2.5e-5) ** 2
    if name == "gaussian":
        # Σ m W ≈ 999.85 kg/m³ with the 2D factor and the 3h cut-off (formulas.md, ≈ 248 neighbours).
        assert np.all(np.abs(rho - 999.85) < 0.01 + 4 * m * k.sigma * math.exp(-9.0))
        # The cut-off 3h = 9 L0 is itself a lattice distance: the 4 neighbours at exactly r = 3h,
        # where the truncated Gaussian jumps by σ e^-9, fall in or out by round-off. That is the only
        # spread a periodic lattice allows.
        assert np.ptp(rho) <= 4 * m * k.sigma * math.exp(-9.0) * (1 + 1e-6)
        n_nb = 2 * len(s.ctx.pairs["ff"]) / s.particles.n
        assert 244 <= n_nb <= 252
    else:
        # continuous at the support: every particle of a periodic lattice has the same sum
        assert np.ptp(rho) < 1e-9 * 1000.0


def test_unknown_kernel_name_lists_valid_names():
    with pytest.raises(ParameterError) as exc:
        make_kernel("gausian", H, 2)
    msg = str(exc.value)
    assert "kernel" in msg and "gausian" in msg
    for name in NAMES:
        assert name in msg


@pytest.mark.parametrize("h", [0.0, -1e-5, float("nan"), float("inf")])
@pytest.mark.parametrize("name", NAMES)
def test_bad_smoothing_length_names_h(name, h):
    with pytest.raises(ParameterError) as exc:
        make_kernel(name, h, 2)
    assert str(exc.value).startswith("h ")


@pytest.mark.parametrize("dim", [0, 4])
def test_bad_dimension(dim):
    with pytest.raises(ParameterError, match="dim"):
        Gaussian(H, dim)
