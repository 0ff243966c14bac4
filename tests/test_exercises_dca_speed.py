"""Exercise checks of tutorials 05 (dynamic contact angle) and 07 (speed vs accuracy).

A right answer (computed here from the formula, not from the checks' own
reference code) passes; each typical mistake fails with a hint.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import sphlab.exercises as ex
from sphlab.errors import ParameterError
from sphlab.exercises import (CheckResult, check_angle_change, check_capillary_number, check_cheaper_kernel,
                              check_convergence_order, check_eta_star, check_neighbour_estimate,
                              check_power_law_exponent, check_run_time_scaling, check_slip_length)
from sphlab.exercises.dynamic_contact_angle import power_law_exercise_data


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


def test_registry_lists_both_modules():
    checks = ex.list_checks()
    assert checks["dynamic_contact_angle"] == ["check_capillary_number", "check_eta_star", "check_slip_length",
                                               "check_angle_change", "check_power_law_exponent"]
    assert checks["speed_accuracy"] == ["check_neighbour_estimate", "check_convergence_order",
                                        "check_run_time_scaling", "check_cheaper_kernel"]


@pytest.mark.parametrize("check, args", [
    (check_capillary_number, dict(eta=0.04, v=0.01, gamma=0.28)),
    (check_eta_star, dict(eta=0.04, L0=2.5e-5, Ls=1e-4)),
    (check_slip_length, dict(eta=0.04, eta_star=0.003, L0=2.5e-5)),
    (check_neighbour_estimate, dict(h_over_L0=1.3)),
    (check_convergence_order, dict(L0=(1e-4, 5e-5), errors=(0.02, 0.005))),
    (check_run_time_scaling, dict(refine=2)),
])
@pytest.mark.parametrize("placeholder", [None, ..., "0.3", float("nan")])
def test_missing_answer_is_wrong_not_an_error(check, args, placeholder):
    assert_wrong(check(placeholder, **args), "placeholder")


def test_missing_answers_of_the_non_numeric_checks():
    assert_wrong(check_angle_change(None, None), "placeholder")
    data = power_law_exercise_data()
    assert_wrong(check_power_law_exponent(None, data["ca"], data["theta_d"], data["theta_s"]), "placeholder")
    assert_wrong(check_cheaper_kernel(None, TABLE, 3e-3), "placeholder")


# --------------------------------------------------------------------------- 05: Ca, Eq. 18
def test_capillary_number():
    # Table 1: eta = 0.04 Pa s, gamma = 0.28 N/m; a contact line at 10 mm/s
    ca = 0.04 * 0.01 / 0.28
    assert ca == pytest.approx(1.4286e-3, rel=1e-4)
    assert_right(check_capillary_number(ca, eta=0.04, v=0.01, gamma=0.28))
    assert_right(check_capillary_number(ca, eta=0.04, v=-0.01, gamma=0.28))     # receding: the speed counts
    assert_wrong(check_capillary_number(-ca, eta=0.04, v=-0.01, gamma=0.28), "|v_t|")
    assert_wrong(check_capillary_number(0.04 * 10 / 0.28, eta=0.04, v=0.01, gamma=0.28), "mm/s")
    assert_wrong(check_capillary_number(1 / ca, eta=0.04, v=0.01, gamma=0.28), "1/Ca")
    assert_wrong(check_capillary_number(0.04 * 0.01 * 0.28, eta=0.04, v=0.01, gamma=0.28), "divide")


def test_eta_star_from_slip_length():
    eta, L0, Ls = 0.04, 2.5e-5, 1e-4
    expected = eta * L0 / (L0 + 2 * Ls)                 # Eq. 18
    assert expected == pytest.approx(0.04 / 9)
    assert_right(check_eta_star(expected, eta=eta, L0=L0, Ls=Ls))
    assert_right(check_eta_star(eta, eta=eta, L0=L0, Ls=0.0))                  # no slip: eta* = eta
    assert_wrong(check_eta_star(eta * L0 / (L0 + Ls), eta=eta, L0=L0, Ls=Ls), "factor 2")
    assert_wrong(check_eta_star(eta * (L0 + 2 * Ls) / L0, eta=eta, L0=L0, Ls=Ls), "upside down")
    assert_wrong(check_eta_star(eta * L0 / (L0 + 2 * 100.0), eta=eta, L0=L0, Ls=Ls), "units")   # Ls in um
    assert_wrong(check_eta_star(0.5 * expected, eta=eta, L0=L0, Ls=Ls), "Eq. 18")


def test_slip_length_from_eta_star():
    eta, eta_star, L0 = 0.04, 0.003, 2.5e-5
    expected = 0.5 * L0 * (eta / eta_star - 1)          # 154 um, inside Table 1's 100 ... 1000 um
    assert 1e-4 < expected < 1e-3
    assert_right(check_slip_length(expected, eta=eta, eta_star=eta_star, L0=L0))
    assert_wrong(check_slip_length(2 * expected, eta=eta, eta_star=eta_star, L0=L0), "2 L_s")
    assert_wrong(check_slip_length(expected * 1e6, eta=eta, eta_star=eta_star, L0=L0), "µm")
    assert_wrong(check_slip_length(-expected / 3, eta=eta, eta_star=eta_star, L0=L0), "negative")
    assert_wrong(check_slip_length(expected / 3, eta=eta, eta_star=eta_star, L0=L0), "solve")


# --------------------------------------------------------------------------- 05: angle trend
@pytest.mark.parametrize("adv, rec", [(1, -1), ("increase", "decrease"), ("+", "-"), (0.5, -2), ("larger", "smaller")])
def test_angle_change_right(adv, rec):
    assert_right(check_angle_change(adv, rec))


def test_angle_change_wrong():
    assert_wrong(check_angle_change(-1, 1), "bulk")
    assert_wrong(check_angle_change(0, 0), "η* = 0")
    assert_wrong(check_angle_change(1, 1), "receding")
    assert_wrong(check_angle_change(-1, -1), "advancing")
    assert_wrong(check_angle_change("sideways", -1), "placeholder")


# --------------------------------------------------------------------------- 05: power law
def _ln_fit(ca, theta_d, theta_s):
    y = np.abs(np.cos(np.radians(theta_d)) - np.cos(np.radians(theta_s)))
    B, lnA = np.polyfit(np.log(ca), np.log(y), 1)
    return B, math.exp(lnA)


def test_power_law_exercise_data_is_reproducible_and_advancing():
    a, b = power_law_exercise_data(), power_law_exercise_data()
    assert np.array_equal(a["ca"], b["ca"]) and np.array_equal(a["theta_d"], b["theta_d"])
    assert a["ca"].size == 40 and np.all(a["ca"] > 0)
    assert np.all(a["theta_d"] > a["theta_s"])              # advancing: dynamic above static
    assert not np.array_equal(power_law_exercise_data(seed=7)["ca"], a["ca"])


def test_power_law_exponent_right_answers():
    d = power_law_exercise_data()
    B, A = _ln_fit(d["ca"], d["theta_d"], d["theta_s"])
    assert 0.2 < B < 1.0                                    # inside the experiments' range (paper §3.2)
    assert_right(check_power_law_exponent(B, d["ca"], d["theta_d"], d["theta_s"]))
    assert_right(check_power_law_exponent(B, d["ca"], d["theta_d"], d["theta_s"], A=A))
    # log10 gives the same slope
    y = np.abs(np.cos(np.radians(d["theta_d"])) - np.cos(np.radians(d["theta_s"])))
    B10 = np.polyfit(np.log10(d["ca"]), np.log10(y), 1)[0]
    assert_right(check_power_law_exponent(B10, d["ca"], d["theta_d"], d["theta_s"]))
    # a nonlinear least-squares fit in y lands close enough
    from scipy.optimize import curve_fit
    (_, Bn), _ = curve_fit(lambda c, a, b: a * c ** b, d["ca"], y, p0=(A, B))
    assert_right(check_power_law_exponent(Bn, d["ca"], d["theta_d"], d["theta_s"]))


def test_power_law_exponent_typical_mistakes():
    d = power_law_exercise_data()
    ca, th, ts = d["ca"], d["theta_d"], d["theta_s"]
    B, A = _ln_fit(ca, th, ts)
    no_s = np.polyfit(np.log(ca), np.log(np.abs(np.cos(np.radians(th)))), 1)[0]
    assert_wrong(check_power_law_exponent(no_s, ca, th, ts), "subtract cos θs")
    deg = np.polyfit(np.log(ca), np.log(np.abs(np.cos(th) - np.cos(ts))), 1)[0]
    assert_wrong(check_power_law_exponent(deg, ca, th, ts), "radians")
    y = np.abs(np.cos(np.radians(th)) - np.cos(np.radians(ts)))
    swapped = np.polyfit(np.log(y), np.log(ca), 1)[0]
    assert_wrong(check_power_law_exponent(swapped, ca, th, ts), "abscissa")
    assert_wrong(check_power_law_exponent(A, ca, th, ts), "amplitude")
    assert_wrong(check_power_law_exponent(-B, ca, th, ts), "positive")
    assert_wrong(check_power_law_exponent(B + 0.3, ca, th, ts), "straight line")
    # B right, A wrong
    assert_wrong(check_power_law_exponent(B, ca, th, ts, A=math.log(A)), "intercept")
    assert_wrong(check_power_law_exponent(B, ca, th, ts, A=math.exp(math.log10(A))), "10**")
    assert_wrong(check_power_law_exponent(B, ca, th, ts, A=3 * A), "Ca = 1")


# --------------------------------------------------------------------------- 07: neighbours
def test_neighbour_estimate():
    # Gaussian, support 3h, h = 1.3 L0: pi (3.9)^2 - 1 = 46.8; the lattice has 44 sites inside
    est = math.pi * (3 * 1.3) ** 2 - 1
    assert est == pytest.approx(46.78, abs=0.01)
    assert_right(check_neighbour_estimate(est, h_over_L0=1.3))
    assert_right(check_neighbour_estimate(round(est), h_over_L0=1.3))
    assert_right(check_neighbour_estimate(44, h_over_L0=1.3))                  # the exact lattice count
    assert_right(check_neighbour_estimate(math.pi * (2 * 1.3) ** 2 - 1, h_over_L0=1.3, kernel="cubic"))
    assert_right(check_neighbour_estimate(4 * math.pi / 3 * (3 * 1.3) ** 3 - 1, h_over_L0=1.3, dim=3))
    assert_wrong(check_neighbour_estimate(est + 1, h_over_L0=1.3), "subtract 1")
    assert_wrong(check_neighbour_estimate(math.pi * 1.3 ** 2 - 1, h_over_L0=1.3), "q_max")
    assert_wrong(check_neighbour_estimate(4 * math.pi / 3 * 3.9 ** 3 - 1, h_over_L0=1.3), "3D")
    assert_wrong(check_neighbour_estimate(2 * math.pi * 3.9, h_over_L0=1.3), "circumference")
    assert_wrong(check_neighbour_estimate(100, h_over_L0=1.3), "π (q_max h / L0)²")
    with pytest.raises(ParameterError, match="kernel"):
        check_neighbour_estimate(10, 1.3, kernel="gauss")


def test_convergence_order():
    # second order: halving L0 quarters the error
    assert_right(check_convergence_order(2.0, L0=(1e-4, 5e-5), errors=(0.02, 0.005)))
    p = math.log(0.0189 / 0.00707) / math.log(16 / 10)                # spacings L/10 and L/16
    assert_right(check_convergence_order(p, L0=(1e-3 / 10, 1e-3 / 16), errors=(0.0189, 0.00707)))
    assert_right(check_convergence_order(round(p, 2), L0=(1e-3 / 10, 1e-3 / 16), errors=(0.0189, 0.00707)))
    assert_wrong(check_convergence_order(-2.0, L0=(1e-4, 5e-5), errors=(0.02, 0.005)), "sign")
    assert_wrong(check_convergence_order(4.0, L0=(1e-4, 5e-5), errors=(0.02, 0.005)), "logarithms")
    assert_wrong(check_convergence_order(math.log(4.0), L0=(1e-4, 5e-5), errors=(0.02, 0.005)), "spacing ratio")
    assert_wrong(check_convergence_order(1.0, L0=(1e-4, 5e-5), errors=(0.02, 0.005)), "solve for p")
    assert_wrong(check_convergence_order(2.0, L0=(1e-4,), errors=(0.02, 0.005)), "two spacings")


def test_run_time_scaling():
    assert_right(check_run_time_scaling(8, refine=2, dim=2, limit="cfl"))       # 4x particles, 2x steps
    assert_right(check_run_time_scaling(16, refine=2, dim=2, limit="viscous"))  # 4x particles, 4x steps
    assert_right(check_run_time_scaling(81, refine=3, dim=3, limit="force"))
    assert_wrong(check_run_time_scaling(4, refine=2), "time step")
    assert_wrong(check_run_time_scaling(16, refine=2, limit="cfl"), "∝ h²")
    assert_wrong(check_run_time_scaling(8, refine=2, limit="viscous"), "∝ h;")
    assert_wrong(check_run_time_scaling(32, refine=2, limit="viscous"), "neighbours")
    assert_wrong(check_run_time_scaling(2, refine=2, limit="cfl"), "particles")
    assert_wrong(check_run_time_scaling(5, refine=2), "run time ∝")
    with pytest.raises(ParameterError, match="limit"):
        check_run_time_scaling(8, limit="sound")


# --------------------------------------------------------------------------- 07: kernel choice
# (run time s, error) in resolution order; the numbers are made up so that the three answers differ:
# cubic has the fastest runs but stalls above the target, quintic reaches the smallest error,
# wendland_c2 is the cheapest at 3e-3 (interpolated 0.98 s against quintic's 1.49 s).
TABLE = {"cubic": [(0.10, 0.012), (0.40, 0.0045), (1.5, 0.0040)],
         "quintic": [(0.20, 0.020), (0.70, 0.0070), (2.6, 0.0016)],
         "wendland_c2": [(0.12, 0.018), (0.45, 0.0050), (1.7, 0.0021)]}


def test_cost_at_error_interpolates_log_log():
    from sphlab.exercises._solutions_speed import cost_at_error
    frac = math.log(0.003 / 0.005) / math.log(0.0021 / 0.005)
    assert cost_at_error(TABLE["wendland_c2"], 3e-3) == pytest.approx(0.45 * (1.7 / 0.45) ** frac)
    assert cost_at_error(TABLE["cubic"], 3e-3) == math.inf
    assert cost_at_error(TABLE["cubic"], 0.02) == pytest.approx(0.10)


def test_cheaper_kernel():
    assert_right(check_cheaper_kernel("wendland_c2", TABLE, 3e-3))
    assert_wrong(check_cheaper_kernel("cubic", TABLE, 3e-3), "never gets down")
    assert_wrong(check_cheaper_kernel("quintic", TABLE, 3e-3), "smallest error overall")
    assert_wrong(check_cheaper_kernel("gauss", TABLE, 3e-3), "one of")
    # at a loose target the fastest kernel is also the cheapest
    assert_right(check_cheaper_kernel("cubic", TABLE, 0.01))
    fast = {"a": [(0.1, 0.05), (0.4, 0.02)], "b": [(0.3, 0.03), (0.6, 0.008)], "c": [(0.2, 0.004), (0.9, 0.001)]}
    # a reaches 0.025 at ~0.3 s, b only at ~0.34 s; c meets it at once (0.2 s)
    assert_right(check_cheaper_kernel("c", fast, 0.025))
    assert_wrong(check_cheaper_kernel("b", fast, 0.025), "left")
    assert_wrong(check_cheaper_kernel("a", fast, 0.025), "fastest single run")
