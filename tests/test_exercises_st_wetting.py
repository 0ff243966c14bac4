"""Exercise checks of tutorials 03 (surface tension), 04 (wetting) and 06 (write your own force).

A right answer (computed here from the formula, not from the checks' reference
code) passes; each typical mistake fails with a hint; a missing answer is
"wrong", never an exception.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import sphlab.exercises as ex
from sphlab.exercises import (CheckResult, check_alpha2_direction, check_cap_angle, check_contact_angle_from_circle,
                              check_cosine_force, check_force_units, check_gamma_slope, check_virial_pressure,
                              check_young_laplace_gamma, check_zero_crossing)
from sphlab.exercises.surface_tension import gamma_table, virial_exercise_data
from sphlab.forces.base import Force


def assert_right(res: CheckResult):
    assert isinstance(res, CheckResult)
    assert res.ok and bool(res), str(res)
    assert str(res).startswith("right: ")


def assert_wrong(res: CheckResult, hint_contains: str = ""):
    assert isinstance(res, CheckResult)
    assert not res.ok and not bool(res), str(res)
    assert str(res).startswith("wrong: ")
    assert res.hint, "a wrong answer must come with a hint"
    assert hint_contains.lower() in (res.message + " " + res.hint).lower(), str(res)


def test_registry_lists_the_three_modules():
    checks = ex.list_checks()
    assert checks["surface_tension"] == ["check_young_laplace_gamma", "check_virial_pressure", "check_gamma_slope"]
    assert checks["wetting"] == ["check_contact_angle_from_circle", "check_alpha2_direction", "check_cap_angle"]
    assert checks["own_force"] == ["check_cosine_force", "check_zero_crossing", "check_force_units"]


# --------------------------------------------------------------------------- 03
def test_young_laplace_gamma():
    dp, R = 317.2, 0.912e-3
    assert_right(check_young_laplace_gamma(dp * R, dp, R, dim=2))            # 0.2893 N/m
    assert_right(check_young_laplace_gamma(dp * R / 2, dp, R, dim=3))
    assert_wrong(check_young_laplace_gamma(dp / R, dp, R), "ΔP·R")
    assert_wrong(check_young_laplace_gamma(dp * R / 2, dp, R, dim=2), "one curvature")
    assert_wrong(check_young_laplace_gamma(dp * R * 1e3, dp, R), "power of ten")
    assert_wrong(check_young_laplace_gamma(None, dp, R), "placeholder")
    assert_wrong(check_young_laplace_gamma("0.29", dp, R), "placeholder")


def test_virial_pressure_of_three_pairs():
    d = virial_exercise_data()
    dx = np.array([d["x"][i] - d["x"][j] for i, j in d["pairs"]])
    # central forces: r·F = (signed magnitude) · |r|; 1/(d V) with d = 2
    mags = np.einsum("ij,ij->i", d["force"], dx / np.linalg.norm(dx, axis=1)[:, None])
    assert np.allclose(np.abs(mags), [4.0e-3, 2.5e-3, 1.5e-3])
    expected = float(np.sum(mags * np.linalg.norm(dx, axis=1)) / (2 * d["volume"]))
    assert_right(check_virial_pressure(expected, dx, d["force"], d["volume"], dim=2))
    assert_wrong(check_virial_pressure(-expected, dx, d["force"], d["volume"]), "sign")
    assert_wrong(check_virial_pressure(2 * expected, dx, d["force"], d["volume"]), "1/d")
    assert_wrong(check_virial_pressure(expected * d["volume"], dx, d["force"], d["volume"]), "area")
    assert_wrong(check_virial_pressure(None, dx, d["force"], d["volume"]))


def test_gamma_slope_least_squares():
    tab = gamma_table()
    a, g = tab["alpha1"], tab["gamma"]
    A = np.vstack([a, np.ones_like(a)]).T
    k = float(np.linalg.lstsq(A, g, rcond=None)[0][0])
    assert k == pytest.approx(405.1, abs=0.5)                                # docs/model.md §4: 405·α1 + 0.081
    assert_right(check_gamma_slope(k, a, g))
    ends = (g[-1] - g[0]) / (a[-1] - a[0])
    assert_wrong(check_gamma_slope(ends, a, g), "end points")
    assert_wrong(check_gamma_slope(1 / k, a, g), "upside down")
    assert_wrong(check_gamma_slope(k * 1e-4, a, g), "power of ten")
    assert_wrong(check_gamma_slope(None, a, g))
    assert_wrong(check_gamma_slope(k, a[:3], g), "equal-length")


# --------------------------------------------------------------------------- 04
def test_contact_angle_from_circle():
    yc, R = -0.15e-3, 0.62e-3
    theta = math.degrees(math.acos(0.15 / 0.62))                           # 76.0 deg, centre below the wall
    assert theta == pytest.approx(76.0, abs=0.05)
    assert_right(check_contact_angle_from_circle(theta, yc, R, 0.0))
    assert_right(check_contact_angle_from_circle(180 - theta, -yc, R, 0.0))  # centre above: hydrophobic
    assert_wrong(check_contact_angle_from_circle(math.radians(theta), yc, R, 0.0), "radians")
    assert_wrong(check_contact_angle_from_circle(180 - theta, yc, R, 0.0), "through the liquid")
    assert_wrong(check_contact_angle_from_circle(45.0, yc, R, 0.0))
    assert_wrong(check_contact_angle_from_circle(90.0, -1e-3, R, 0.0), "does not reach")
    assert_right(check_contact_angle_from_circle(90.0, 0.0, R, 0.0))           # a semicircle


def test_alpha2_direction():
    assert_right(check_alpha2_direction("increase", change="decrease"))      # weaker adhesion: larger angle
    assert_right(check_alpha2_direction("decrease", change="increase"))
    assert_right(check_alpha2_direction(-1, change="increase"))
    assert_wrong(check_alpha2_direction("decrease", change="decrease"), "other way")
    assert_wrong(check_alpha2_direction("sideways"), "increase")
    assert_wrong(check_alpha2_direction(None))


def test_cap_angle():
    b = 1.3e-3
    assert_right(check_cap_angle(90.0, math.pi * (b / 2) ** 2 / 2, b))     # a half disc
    t = math.radians(60.0)
    R = (b / 2) / math.sin(t)
    area = R * R * (t - math.sin(t) * math.cos(t))
    assert_right(check_cap_angle(60.0, area, b))
    assert_wrong(check_cap_angle(math.radians(60.0), area, b), "radians")
    assert_wrong(check_cap_angle(120.0, area, b), "180")
    assert_wrong(check_cap_angle(70.0, area, b), "brentq")
    assert_wrong(check_cap_angle(None, area, b))


# --------------------------------------------------------------------------- 06
class _Cosine(Force):
    """A student's cosine force (np.add.at), with switches for the typical mistakes."""
    groups = ("ff",)

    def __init__(self, s, h_tm, sign=1.0, newton3=True, cut=True, fancy=False):
        self.s, self.h_tm, self.sign, self.newton3, self.cut, self.fancy = s, h_tm, sign, newton3, cut, fancy

    def accelerate(self, ctx, acc):
        P, ff = ctx.particles, ctx.group("ff")
        keep = ff.r <= self.h_tm if self.cut else np.ones(len(ff), bool)
        i, j, r, dx = ff.i[keep], ff.j[keep], ff.r[keep], ff.dx[keep]
        f = self.sign * self.s * np.cos(1.5 * np.pi * r / self.h_tm)[:, None] * dx / r[:, None]
        if self.fancy:                           # the repeated-index bug: one pair per particle survives
            acc[i] += f / P.m[i][:, None]
            if self.newton3:
                acc[j] -= f / P.m[j][:, None]
            return
        np.add.at(acc, i, f / P.m[i][:, None])
        if self.newton3:
            np.add.at(acc, j, -f / P.m[j][:, None])


class _Broken(_Cosine):
    def accelerate(self, ctx, acc):
        raise KeyError("rr")


def test_cosine_force_check():
    s, h = 1e-3, 1e-4
    assert_right(check_cosine_force(_Cosine(s, h), s, h))
    assert_wrong(check_cosine_force(_Cosine(s, h, sign=-1), s, h), "sign")
    assert_wrong(check_cosine_force(_Cosine(2 * s, h), s, h), "twice")
    assert_wrong(check_cosine_force(_Cosine(s, h, newton3=False), s, h), "third law")
    assert_wrong(check_cosine_force(_Cosine(s, h, fancy=True), s, h), "np.add.at")
    assert_wrong(check_cosine_force(_Cosine(s, h, fancy=True, newton3=False), s, h), "repeated indices")
    assert_wrong(check_cosine_force(_Cosine(s, h, cut=False), s, h), "beyond h_tm")
    assert_wrong(check_cosine_force(_Cosine(s, 0.5 * h), s, h))
    assert_wrong(check_cosine_force(_Cosine, s, h), "instance")
    assert_wrong(check_cosine_force(_Broken(s, h), s, h), "KeyError")
    assert_wrong(check_cosine_force(None, s, h))


class _Empty(Force):
    def accelerate(self, ctx, acc):
        pass


def test_cosine_force_check_empty_accelerate():
    assert_wrong(check_cosine_force(_Empty(), 1e-3, 1e-4), "added nothing")


def test_zero_crossing():
    h = 1e-4
    assert_right(check_zero_crossing(h / 3, h))                             # 1.5 π r/h = π/2
    assert math.cos(1.5 * math.pi * (h / 3) / h) == pytest.approx(0.0, abs=1e-12)
    assert_wrong(check_zero_crossing(h, h), "second zero")
    assert_wrong(check_zero_crossing(2 * h / 3, h), "most attractive")
    assert_wrong(check_zero_crossing(h / 2, h))
    assert_wrong(check_zero_crossing(None, h))


def test_force_units():
    assert_right(check_force_units("N/m", dim=2))
    assert_right(check_force_units("kg s^-2", dim=2))
    assert_right(check_force_units("N", dim=3))
    assert_wrong(check_force_units("N", dim=2), "per unit depth")
    assert_wrong(check_force_units("J", dim=2), "α")
    assert_wrong(check_force_units("furlong", dim=2), "cannot read")
    assert_wrong(check_force_units(None))


@pytest.mark.parametrize("placeholder", [None, ..., float("nan"), [1.0, 2.0]])
def test_placeholders_are_wrong_not_errors(placeholder):
    d = virial_exercise_data()
    dx = np.array([d["x"][i] - d["x"][j] for i, j in d["pairs"]])
    tab = gamma_table()
    for res in (check_young_laplace_gamma(placeholder, 300.0, 1e-3),
                check_virial_pressure(placeholder, dx, d["force"], d["volume"]),
                check_gamma_slope(placeholder, tab["alpha1"], tab["gamma"]),
                check_contact_angle_from_circle(placeholder, -1e-4, 6e-4, 0.0),
                check_alpha2_direction(placeholder),
                check_cap_angle(placeholder, 6e-7, 1.3e-3),
                check_cosine_force(placeholder, 1e-3, 1e-4),
                check_zero_crossing(placeholder, 1e-4),
                check_force_units(placeholder)):
        assert_wrong(res)
