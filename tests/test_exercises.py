"""Exercise checks: a right answer passes, a wrong one fails with a hint (answers from formulas)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import sphlab.exercises as ex
from sphlab.exercises import (CheckResult, check_cfl_time_step, check_dam_break_front, check_dam_break_scaling,
                              check_gaussian_2d_factor, check_hydrostatic_pressure, check_kernel_derivative,
                              check_kernel_normalisation, check_kernel_support, check_neighbour_count)

H = 7.5e-5          # the paper's smoothing length (m)


def assert_right(res: CheckResult):
    assert isinstance(res, CheckResult)
    assert res.ok and bool(res), str(res)
    assert str(res).startswith("right: ")


def assert_wrong(res: CheckResult, hint_contains: str):
    assert isinstance(res, CheckResult)
    assert not res.ok and not bool(res), str(res)
    assert str(res).startswith("wrong: ")
    assert res.hint, "a wrong answer must come with a hint"
    assert hint_contains.lower() in (res.message + " " + res.hint).lower(), str(res)


# --------------------------------------------------------------------------- CheckResult
def test_check_result_text_html_and_truth():
    good = CheckResult(True, "fine.", "unused", "01_kernels.x")
    bad = CheckResult(False, "not <quite>.", "try 'this' & that", "01_kernels.y")
    assert str(good) == "right: fine." and repr(good) == str(good)
    assert str(bad) == "wrong: not <quite>. Hint: try 'this' & that"
    html = bad._repr_html_()
    assert "&lt;quite&gt;" in html and "&amp; that" in html and "wrong" in html and "Hint" in html
    assert "Hint" not in good._repr_html_()


def test_registry_lists_present_modules_and_skips_missing_ones():
    checks = ex.list_checks()
    assert checks["kernels"][:2] == ["check_kernel_normalisation", "check_gaussian_2d_factor"]
    assert "check_dam_break_front" in checks["first_simulation"]
    assert set(checks) <= set(ex.MODULES)
    for names in checks.values():
        for name in names:
            assert callable(getattr(ex, name)) and name in ex.__all__


@pytest.mark.parametrize("placeholder", [None, ..., "0.3", float("nan"), [1.0, 2.0]])
def test_missing_answer_is_wrong_not_an_error(placeholder):
    res = check_gaussian_2d_factor(placeholder, H)
    assert_wrong(res, "placeholder")


# --------------------------------------------------------------------------- 01 kernels
def test_gaussian_2d_factor():
    assert_right(check_gaussian_2d_factor(1.0 / (math.pi * H * H), H))
    assert_wrong(check_gaussian_2d_factor(1.0 / (math.sqrt(math.pi) * H), H), "1D factor")
    assert_wrong(check_gaussian_2d_factor(1.0 / (math.pi ** 1.5 * H ** 3), H), "3D")
    assert_wrong(check_gaussian_2d_factor(2.0 / (math.pi * H * H), H), "solve")


def test_kernel_normalisation():
    # the Gaussian cut at q = 3 holds 1 − e^-9 of its mass in 2D; the splines hold all of it
    assert_right(check_kernel_normalisation(1.0 - math.exp(-9.0)))
    assert_right(check_kernel_normalisation(1.0, kernel="cubic", dim=2))
    assert_right(check_kernel_normalisation(1.0, kernel="gaussian", dim=3))
    # the paper's 1D factor integrated over the plane gives √π h
    assert_wrong(check_kernel_normalisation(math.sqrt(math.pi) * H, h=H), "1D factor")
    assert_wrong(check_kernel_normalisation(0.5), "too small")
    assert_wrong(check_kernel_normalisation(1.5), "too large")


def test_kernel_support():
    assert_right(check_kernel_support(3 * H, H, "quintic"))
    assert_right(check_kernel_support(2 * H, H, "cubic"))
    assert_wrong(check_kernel_support(2 * H, H, "gaussian"), "q_max")
    assert_wrong(check_kernel_support(3.0, H, "gaussian"), "dimensionless")


def test_neighbour_count_against_the_gauss_circle_problem():
    # lattice points with a² + b² <= n: N(81) = 253 (OEIS A000328), N(15) = 45, N(6) = 21 (A057655).
    # h = 3 L0, Gaussian: support 9 L0; 4 points lie exactly on it → 253 − 1 − 4 = 248 inside, 252 with the ring
    assert_right(check_neighbour_count(248, 3.0))
    assert_right(check_neighbour_count(252, 3.0))
    assert_right(check_neighbour_count(45 - 1, 1.3))                  # support 3.9 L0
    assert_right(check_neighbour_count(21 - 1, 1.3, kernel="cubic"))  # support 2.6 L0
    assert_wrong(check_neighbour_count(249, 3.0), "own neighbour")
    assert_wrong(check_neighbour_count(math.pi * 81, 3.0), "area estimate")
    assert_wrong(check_neighbour_count(100, 3.0), "support radius")


def test_kernel_derivative():
    # W = exp(−r²/h²)/(π h²) → dW/dr = −2 r exp(−r²/h²)/(π h⁴); at r = h: −2/(e π h³)
    exact = -2.0 / (math.e * math.pi * H ** 3)
    assert_right(check_kernel_derivative(exact, r=H, h=H))
    assert_wrong(check_kernel_derivative(-exact, r=H, h=H), "sign")
    assert_wrong(check_kernel_derivative(exact * H, r=H, h=H), "chain rule")
    assert_wrong(check_kernel_derivative(2 * exact, r=H, h=H), "finite difference")


# --------------------------------------------------------------------------- 02 first simulation
def test_hydrostatic_pressure():
    assert_right(check_hydrostatic_pressure(1000.0 * 9.81 * 0.1143, 1000.0, 9.81, 0.1143))
    assert_wrong(check_hydrostatic_pressure(-1121.3, 1000.0, 9.81, 0.1143), "sign")
    assert_wrong(check_hydrostatic_pressure(1000.0 * 0.1143, 1000.0, 9.81, 0.1143), "factor g")
    assert_wrong(check_hydrostatic_pressure(1.1213, 1000.0, 9.81, 0.1143), "SI units")
    assert_wrong(check_hydrostatic_pressure(500.0, 1000.0, 9.81, 0.1143), "weight")
    # an SPH pressure 3 % off passes with a wider tolerance only
    p = 1.03 * 1000.0 * 9.81 * 0.1
    assert not check_hydrostatic_pressure(p, 1000.0, 9.81, 0.1)
    assert_right(check_hydrostatic_pressure(p, 1000.0, 9.81, 0.1, rtol=0.05))


def test_cfl_time_step():
    h, c0 = 0.0124, 14.98
    assert_right(check_cfl_time_step(0.25 * h / c0, h, c0))
    assert_right(check_cfl_time_step(0.25 * h / (c0 + 2.0), h, c0, v_max=2.0))
    assert_wrong(check_cfl_time_step(h / c0, h, c0), "Courant")
    assert_wrong(check_cfl_time_step(0.25 * h / c0, h, c0, v_max=2.0), "flow speed")
    assert_wrong(check_cfl_time_step(0.1 * h / c0, h, c0), "C_cfl")


def test_dam_break_scaling():
    a, g = 0.05715, 9.81
    t, z = np.array([0.05, 0.1]), np.array([0.08, 0.2])
    assert_right(check_dam_break_scaling(t * math.sqrt(2 * g / a), z / a, t, z, a, g))
    assert_right(check_dam_break_scaling(0.1 * math.sqrt(2 * g / a), 0.2 / a, 0.1, 0.2, a, g))
    assert_wrong(check_dam_break_scaling(t * math.sqrt(g / a), z / a, t, z, a, g), "√2")
    assert_wrong(check_dam_break_scaling(t, z / a, t, z, a, g), "dimensionless time")
    assert_wrong(check_dam_break_scaling(t * math.sqrt(2 * g / a), z, t, z, a, g), "column width")
    assert_wrong(check_dam_break_scaling([1.0], [1.0, 2.0], t, z, a, g), "one value per")


def test_martin_moyce_data_matches_the_packaged_file():
    """The exercises' data are the packaged CSV's (read here on its own: ``martin_moyce`` falls back to its
    built-in copy when the file is missing, so comparing with that copy alone would pass without the file)."""
    from importlib.resources import files
    from sphlab.exercises import _solutions
    T, Z = _solutions.martin_moyce()
    assert T.shape == Z.shape == (15,)
    assert (T[0], Z[0], T[-1], Z[-1]) == (0.832, 1.217, 9.237, 13.970)     # first/last published points
    res = files("sphlab").joinpath("data", "martin_moyce_1952.csv")
    assert res.is_file()
    rows = [ln.split(",")[:2] for ln in res.read_text().splitlines() if ln.strip() and not ln.startswith("#")][1:]
    csv = np.array(rows, dtype=float)
    assert np.array_equal(T, csv[:, 0]) and np.array_equal(Z, csv[:, 1])
    assert np.allclose(_solutions._MARTIN_MOYCE, csv)                      # and the fallback is the same data


def test_dam_break_front():
    from sphlab.exercises._solutions import martin_moyce
    Tm, Zm = martin_moyce()
    T = np.linspace(0.0, 3.0, 61)
    Z = np.interp(T, np.r_[0.0, Tm], np.r_[1.0, Zm])          # the front starts at Z = 1
    assert_right(check_dam_break_front(T, Z))                   # the experiment itself
    assert_right(check_dam_break_front(T, 1.10 * Z))            # ahead, as a sudden release is
    assert_wrong(check_dam_break_front(T, 1.25 * Z), "gravity")
    assert_wrong(check_dam_break_front(T, 0.90 * Z), "dissipation")
    assert_wrong(check_dam_break_front(T, Z * 0.05715 * 1e3), "column width a")     # z in mm
    assert_wrong(check_dam_break_front(T, Z * 0.05715), "column width a")           # z in m
    assert_wrong(check_dam_break_front(T[::-1], Z[::-1]), "time order")
    assert_wrong(check_dam_break_front(T[T < 0.5], Z[T < 0.5]), "run until")
    assert_wrong(check_dam_break_front(None, Z), "placeholder")
