"""Kolmogorov flow: the Newtonian analytic mode, the artificial viscosity's shear viscosity, the yield stress."""
import math

import numpy as np
import pytest

from sphlab.errors import ParameterError
from sphlab.forces import KolmogorovForcing, av_alpha_for_viscosity, av_shear_viscosity
from sphlab.studies.rheology import flow_curve, yield_bracket
from sphlab.scenes import get_scene
from sphlab.scenes.kolmogorov import fourier_mode

Kolmogorov = get_scene("kolmogorov")
#: a Newtonian run: its analytic mode carries the transient, so a short window is exact
SHORT = dict(t_end=1.5e-3, measure_start=1.0e-3)
#: a 24 L0 box (8 h): its elastic oscillation and its flow show within 1.2 ms
SMALL = dict(n=24, t_end=1.2e-3, measure_start=0.8e-3)


def _ratio(**kw) -> dict:
    return Kolmogorov(**kw).run().measured


def test_fourier_mode_of_a_sampled_profile():
    rng = np.random.default_rng(3)
    y = rng.uniform(0.0, 2.0, 20000)
    x = np.column_stack([rng.uniform(0, 1, y.size), y])
    k = 2 * math.pi / 2.0
    v = np.column_stack([0.3 * np.sin(k * y) - 0.1 * np.cos(k * y) + 0.02, np.zeros_like(y)])
    us, uc = fourier_mode(x, v, k)
    assert us == pytest.approx(0.3, abs=0.01) and uc == pytest.approx(-0.1, abs=0.01)


def test_newtonian_liquid_follows_the_analytic_mode():
    """Morris viscosity alone (no AV, no pair force): U(t) = τ0/(η k)(1 − exp(−η k² t/ρ0)) within 5 %."""
    m = _ratio(alpha1=0.0, av_alpha=0.0, eta=0.05, stress=30.0, **SHORT)
    assert m["eta_av"] == 0.0 and m["eta_expected"] == 0.05
    assert m["U_over_newtonian"] == pytest.approx(1.0, abs=0.05)          # measured 1.03
    assert abs(m["U_cos"]) < 0.01 * m["U"] and abs(m["mean_vx"]) < 0.01 * m["U"]


def test_artificial_viscosity_shears_with_half_of_monaghans_viscosity():
    """Eq. 10 damps approaching pairs only: η_AV = ρ0 α h c/16 in 2D, not α h c/8 (Kolmogorov flow vs Morris)."""
    morris = _ratio(alpha1=0.0, av_alpha=0.0, eta=0.05, stress=30.0, **SHORT)["U_over_newtonian"]
    m = _ratio(alpha1=0.0, stress=30.0, **SHORT)
    sc = Kolmogorov()
    assert m["eta_av"] == pytest.approx(1000.0 * 1.0 * sc.h * 12.5 / 16.0)
    # the same discretisation error as the Morris run: the ratio of the two within 3 % (measured 1.00)
    assert m["U_over_newtonian"] / morris == pytest.approx(1.0, abs=0.03)
    # Monaghan's α h c/8 would predict half the measured shear rate
    assert m["shear_rate"] / (30.0 / (2 * m["eta_av"])) == pytest.approx(2.0, rel=0.05)


def test_sph_liquid_is_linear_in_the_stress():
    a = _ratio(alpha1=0.0, stress=30.0, **SMALL)
    b = _ratio(alpha1=0.0, stress=90.0, **SMALL)
    assert b["U"] / a["U"] == pytest.approx(3.0, rel=0.02)


def test_wetting_model_liquid_has_a_yield_stress():
    """The standard model's liquid (Eq. 13 on) is an elastic solid at 30 Pa and flows at 300 Pa (docs/model.md §6d)."""
    res = flow_curve([30.0, 300.0], **SMALL)
    assert res["flowing"] == [False, True] and res["yield_stress"] == [30.0, 300.0] and res["monotone"]
    assert res["shear_rate"][0] < 0.2 * 30.0 / res["eta_expected"]
    assert res["shear_rate"][1] > 0.5 * 300.0 / res["eta_expected"]


def test_quartic_model_liquid_flows_at_5_pa_with_the_viscosity_of_its_viscous_terms():
    """wetting_model=quartic (docs/model.md §6g): no yield stress at the rheometer's resolution, Newtonian η.

    Measured on the default 40 L0 box, seed 1; here another box (32 L0), another seed and two stresses.
    """
    res = flow_curve([5.0, 20.0], wetting_model="quartic", n=32, seed=2, t_end=2.5e-3, measure_start=1.0e-3)
    assert res["flowing"] == [True, True] and res["yield_stress"] == [0.0, 5.0]      # τ_y below 5 Pa
    for eta in res["eta_apparent"]:
        assert eta == pytest.approx(res["eta_expected"], rel=0.1)           # measured 0.054, 0.057 (AV 0.0586)


def test_solid_box_reports_its_strain_and_shear_modulus():
    """Below the yield stress the strain amplitude k∫U dt settles; G = τ0/strain is the box's shear modulus."""
    sc = Kolmogorov(stress=30.0, **SMALL)
    m = sc.run().measured
    S = sc.recorder.samples
    t = np.array([s["t"] for s in S])
    U = np.array([s["U"] for s in S])
    X = np.concatenate([[S[0]["U"] * S[0]["t"] / 2], S[0]["U"] * S[0]["t"] / 2 + np.cumsum(0.5 * (U[1:] + U[:-1]) * np.diff(t))])
    np.testing.assert_allclose([s["X"] for s in S], X, rtol=1e-12, atol=1e-15)
    # it settles: over the measuring window (0.8-1.2 ms) the displacement amplitude varies by 6.7 % of its mean
    # (measured); a liquid creeping at a constant rate would add a third of it
    late = np.array([s["X"] for s in S if s["t"] >= SMALL["measure_start"]])
    assert late.size >= 10 and np.ptp(late) < 0.1 * late.mean()
    assert 0.0 < m["strain"] < 0.5
    # a solid: its strain is far below what the Newtonian AV liquid would accumulate over the run
    assert m["strain"] < 0.2 * sc.k * m["U_newtonian"] * 1.2e-3


def test_rheology_cli_compares_curves(tmp_path, capsys):
    from sphlab.cli import main
    a = tmp_path / "a"
    assert main(["rheology", "--stresses", "10,30", "--set", "alpha1=0", "--set", "n=20", "--set", "t_end=4e-4",
                 "--set", "measure_start=3e-4", "--out", str(a)]) == 0
    b = tmp_path / "b"
    assert main(["rheology", "--stresses", "10", "20", "--set", "alpha1=0", "--set", "n=20", "--set", "t_end=4e-4",
                 "--set", "measure_start=3e-4", "--set", "av_alpha=0.5", "--out", str(b),
                 "--compare", str(a / "flow_curve.json")]) == 0
    out = capsys.readouterr().out
    assert "yield stress in [0, 10] Pa" in out and (b / "flow_curve_compare.png").stat().st_size > 1000
    assert main(["rheology", "--stresses", "10,20", "--set", "alpha1=0", "--set", "n=20", "--set", "t_end=4e-4",
                 "--set", "measure_start=3e-4", "--out", str(b), "--compare", str(tmp_path / "missing.json")]) != 0
    assert "--compare: cannot read" in capsys.readouterr().err


def test_rheology_cli_refuses_compare_without_out(tmp_path, capsys, monkeypatch):
    """``--compare`` writes its figure into ``--out``: without it the command stops before any run."""
    from sphlab.studies import rheology
    from sphlab.cli import main
    monkeypatch.setattr(rheology, "flow_curve", lambda *a, **k: pytest.fail("ran the flow curve"))
    assert main(["rheology", "--stresses", "10", "--compare", str(tmp_path / "a.json")]) != 0
    assert "--compare needs --out" in capsys.readouterr().err


@pytest.mark.parametrize("text, said", [('{"a": 1}', "missing"), ("[1, 2]", "a JSON list"),
                                        ('{"stress": [1, 2], "shear_rate": [1], "flowing": [true, true], '
                                         '"eta_expected": 0.1, "yield_stress": [0, 1]}', "equal")])
def test_rheology_cli_refuses_a_compare_file_that_is_no_flow_curve_before_any_run(tmp_path, capsys, monkeypatch,
                                                                                   text, said):
    from sphlab.studies import rheology
    from sphlab.cli import main
    monkeypatch.setattr(rheology, "flow_curve", lambda *a, **k: pytest.fail("ran the flow curve"))
    (tmp_path / "fc.json").write_text(text)
    assert main(["rheology", "--stresses", "10", "--out", str(tmp_path / "o"), "--compare",
                 str(tmp_path / "fc.json")]) == 2
    err = capsys.readouterr().err
    assert "--compare" in err and said in err


def test_rheology_cli_refuses_a_set_of_the_swept_stress(capsys, monkeypatch):
    from sphlab.studies import rheology
    from sphlab.cli import main
    monkeypatch.setattr(rheology, "flow_curve", lambda *a, **k: pytest.fail("ran the flow curve"))
    assert main(["rheology", "--stresses", "1", "2", "--set", "stress=5"]) == 2
    err = capsys.readouterr().err
    assert "--set stress" in err and "--stresses" in err


def test_flow_curve_writes_table_and_figure(tmp_path):
    res = flow_curve([10.0, 30.0], out_dir=str(tmp_path), alpha1=0.0, n=20, t_end=4e-4, measure_start=3e-4)
    assert res["flowing"] == [True, True] and res["yield_stress"] == [0.0, 10.0]
    assert (tmp_path / "flow_curve.json").exists() and (tmp_path / "flow_curve.png").stat().st_size > 1000
    assert res["params"]["alpha1"] == 0.0 and "stress" not in res["params"]


def test_yield_bracket_cases():
    assert yield_bracket([10, 30, 100], [False, False, True]) == (30.0, 100.0)
    assert yield_bracket([10, 30], [True, True]) == (0.0, 10.0)
    assert yield_bracket([10, 30], [False, False]) == (30.0, math.inf)
    with pytest.raises(ParameterError, match="one length"):
        yield_bracket([10, 30], [True])


def test_av_viscosity_helpers_invert_each_other():
    eta = av_shear_viscosity(0.7, 7.5e-5, 12.5, 1000.0)
    assert eta == pytest.approx(1000.0 * 0.7 * 7.5e-5 * 12.5 / 16.0)
    assert av_alpha_for_viscosity(eta, 7.5e-5, 12.5, 1000.0) == pytest.approx(0.7)
    assert av_shear_viscosity(1.0, 1.0, 1.0, 1.0, dim=3) == pytest.approx(1.0 / 20.0)
    with pytest.raises(ParameterError, match="eta"):
        av_alpha_for_viscosity(-1.0, 7.5e-5, 12.5, 1000.0)


def test_bad_input_names_the_parameter():
    with pytest.raises(ParameterError, match="'n'"):
        Kolmogorov(n=12)
    with pytest.raises(ParameterError, match="measure_start"):
        Kolmogorov(measure_start=2e-3, t_end=1e-3)
    with pytest.raises(ParameterError, match="stress"):
        Kolmogorov(stress=-1.0)
    with pytest.raises(ParameterError, match="wavelength"):
        KolmogorovForcing(1.0, 0.0)
    with pytest.raises(ParameterError, match="differ"):
        KolmogorovForcing(1.0, 1e-3, axis=1, across=1)
    with pytest.raises(ParameterError, match=">= 2 stresses"):
        flow_curve([10.0])


def test_av_shear_viscosity_law_holds_for_another_kernel():
    """ρ0 α h c/16 is kernel-independent in the continuum limit: the cubic spline against its own Morris control."""
    morris = _ratio(kernel="cubic", alpha1=0.0, av_alpha=0.0, eta=0.05, stress=30.0, **SHORT)["U_over_newtonian"]
    av = _ratio(kernel="cubic", alpha1=0.0, stress=30.0, **SHORT)["U_over_newtonian"]
    assert av / morris == pytest.approx(1.0, abs=0.03)                 # measured 1.028 / 1.023


def test_an_unforced_box_reports_no_modulus_or_viscosity():
    """At stress = 0 (a thermostat check) there is nothing to divide by: None, not inf (was inf / inf / nan)."""
    m = Kolmogorov(stress=0.0, alpha1=0.0, n=20, t_end=2e-4, measure_start=1e-4).run().measured
    assert m["G_apparent"] is None and m["eta_apparent"] is None and m["U_over_newtonian"] is None
    assert np.isfinite(m["strain"])


def _record(U, U_err, stress=5.0, eta=0.1, k=6283.0, early=None, late=None):
    return {"stress": stress, "U": U, "U_err": U_err, "shear_rate": k * U, "eta_expected": eta, "k": k,
            "U_early": U if early is None else early, "U_late": U if late is None else late}


def test_flow_state_tells_flowing_solid_and_unresolved_apart():
    from sphlab.studies.rheology import flow_state, is_flowing
    u_n = 5.0 / (0.1 * 6283.0)                  # the Newtonian mode; the threshold is 0.2 of it
    assert flow_state(_record(0.9 * u_n, 0.05 * u_n)) == "flowing"
    assert flow_state(_record(0.01 * u_n, 0.02 * u_n)) == "solid"
    # a thermostat's noise: the mean is below the threshold, but within two standard errors of it
    assert flow_state(_record(0.1 * u_n, 0.4 * u_n)) == "unresolved" and not is_flowing(_record(0.1 * u_n, 0.4 * u_n))
    assert flow_state(_record(0.9 * u_n, 0.4 * u_n)) == "unresolved"
    # resolved above the threshold but creeping to a stop: a soft solid
    assert flow_state(_record(0.9 * u_n, 0.05 * u_n, early=1.2 * u_n, late=0.5 * u_n)) == "solid"
    # ... but a decay within the noise of the window's thirds is no decay
    assert flow_state(_record(0.9 * u_n, 0.05 * u_n, early=1.0 * u_n, late=0.6 * u_n)) == "flowing"
    # an earlier record without U_err is judged on its mean
    old = _record(0.9 * u_n, 0.0)
    del old["U_err"]
    assert flow_state(old) == "flowing"


def test_yield_bracket_leaves_unresolved_stresses_out():
    from sphlab.studies.rheology import yield_bracket
    # 5 Pa unresolved: the bracket is closed by the resolved 2 and 10 Pa, not by 5
    assert yield_bracket([2, 5, 10], [False, False, True], [True, False, True]) == (2.0, 10.0)
    assert yield_bracket([2, 5, 10], [False, False, False], [True, True, False]) == (5.0, math.inf)
    with pytest.raises(ParameterError):
        yield_bracket([2, 5], [False, True], [True])


def test_flow_curve_figure_draws_unresolved_stresses_and_reads_older_curves(tmp_path):
    from sphlab.studies.rheology import plot_flow_curve
    new = {"stress": [5.0, 10.0], "shear_rate": [30.0, 130.0], "U": [0.005, 0.02], "U_err": [0.002, 0.002],
           "flowing": [False, True], "state": ["unresolved", "flowing"], "eta_expected": 0.094,
           "yield_stress": [0.0, 10.0]}
    old = {k: v for k, v in new.items() if k not in ("state", "U_err")}       # a curve from before U_err existed
    old["flowing"] = [False, True]
    path = plot_flow_curve([new, old], str(tmp_path / "fc.png"), labels=["new", "old"])
    import matplotlib.image as mpimg
    img = mpimg.imread(path)
    assert img.shape[0] > 300 and img.shape[1] > 500


def test_yield_stress_benchmark_walk_stops_at_an_unresolved_stress(load_benchmark, monkeypatch):
    ys = load_benchmark("yield_stress")
    u_n = lambda s: s / (0.1 * 6283.0)              # noqa: E731  the Newtonian mode at stress s
    verdicts = {40.0: (0.9, 0.05), 20.0: (0.9, 0.05), 10.0: (0.1, 0.4)}   # flows, flows, then noise
    runs = []

    def fake(scene, params):
        s = params["stress"]
        runs.append(s)
        frac, err = verdicts[s]
        return _record(frac * u_n(s), err * u_n(s), stress=s)

    monkeypatch.setattr(ys, "run_scene", fake)
    lo, hi, seen = ys.bracket({})
    assert runs == [40.0, 20.0, 10.0]                 # the walk went down while it flowed and stopped at 10 Pa
    assert (lo, hi) == (0.0, 20.0) and seen == {10.0: "unresolved", 20.0: "flowing", 40.0: "flowing"}


def test_the_rheometer_and_the_droplet_build_the_equation_of_state_they_are_given():
    # one declaration of the eos parameter: the rheometer measures the liquid a drop is made of
    from sphlab.eos import LinearEOS, TaitEOS
    droplet = get_scene("droplet")
    for name, cls, floor in (("tait", TaitEOS, None), ("tait_clamped", TaitEOS, 0.0), ("linear", LinearEOS, None)):
        for scene in (Kolmogorov(eos=name, n=24), droplet(eos=name)):
            eos = scene.build().eos
            assert type(eos) is cls and getattr(eos, "p_min", None) == floor, (scene.name, name, eos)
            assert eos.c0 == scene.p.c0
    with pytest.raises(ParameterError, match="eos"):
        Kolmogorov(eos="stiffened")
