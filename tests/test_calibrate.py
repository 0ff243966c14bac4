"""Calibration helpers: fits, shipped tables and their inverses, the CLI."""
import json
import os

import numpy as np
import pytest

from sphlab.studies import calibrate as cal
from sphlab.cli import main
from sphlab.errors import ParameterError

L0, H = 2.5e-5, 7.5e-5


def test_linear_fit_exact_line():
    x = np.array([1.0, 2.0, 4.0, 7.0])
    f = cal.linear_fit(x, 3.0 * x - 0.5)
    assert f["k"] == pytest.approx(3.0) and f["b"] == pytest.approx(-0.5) and f["r2"] == pytest.approx(1.0)
    g = cal.linear_fit(x, x ** 2)
    assert g["r2"] < 0.99


def test_shipped_tables_cover_the_paper_values():
    st = cal.load_table(cal.SURFACE_TENSION_TABLE)
    ca = cal.load_table(cal.CONTACT_ANGLE_TABLE)
    t = next(t for t in st["tables"] if np.isclose(t["L0"], L0) and np.isclose(t["h"], H))
    assert len(t["alpha1"]) >= 7 and min(t["alpha1"]) <= 2e-5 and max(t["alpha1"]) >= 5.42e-4
    u = next(t for t in ca["tables"] if np.isclose(t["L0"], L0) and np.isclose(t["h"], H))
    assert len(u["alpha2"]) >= 5


def test_inverse_helpers_reproduce_table_points():
    t = next(t for t in cal.load_table(cal.SURFACE_TENSION_TABLE)["tables"] if np.isclose(t["L0"], L0))
    for a, g in zip(t["alpha1"], t["gamma"]):
        assert cal.alpha1_for_gamma(g, L0, H) == pytest.approx(a, rel=1e-9)
    u = next(t for t in cal.load_table(cal.CONTACT_ANGLE_TABLE)["tables"] if np.isclose(t["L0"], L0))
    for a, th in zip(u["alpha2"], u["theta"]):
        assert cal.alpha2_for_theta(th, L0, H) == pytest.approx(a, rel=1e-9)
    # every shipped entry, of every wetting model, is what its model's inverse reads
    models = set()
    for name, x, y, inv in ((cal.SURFACE_TENSION_TABLE, "alpha1", "gamma", cal.alpha1_for_gamma),
                            (cal.CONTACT_ANGLE_TABLE, "alpha2", "theta", cal.alpha2_for_theta)):
        for e in cal.load_table(name)["tables"]:
            models.add(cal._model_of(e))
            rule = {"c0_rule": cal._rule_of(e)} if inv is cal.alpha1_for_gamma else {}
            for a, v in zip(e[x], e[y]):
                assert inv(v, e["L0"], e["h"], model=cal._model_of(e), **rule) == pytest.approx(a, rel=1e-9)
    assert {"standard", "thermal"} <= models
    # between points: monotone interpolation stays between the neighbours
    a = cal.alpha1_for_gamma(0.5 * (t["gamma"][1] + t["gamma"][2]), L0, H)
    assert t["alpha1"][1] < a < t["alpha1"][2]


def test_inverse_helpers_reject_out_of_range_and_unknown_resolution():
    with pytest.raises(ParameterError, match="outside the calibrated range"):
        cal.alpha1_for_gamma(5.0, L0, H)
    with pytest.raises(ParameterError, match="outside the calibrated range"):
        cal.alpha2_for_theta(179.0, L0, H)
    with pytest.raises(ParameterError, match="no calibration for L0"):
        cal.alpha1_for_gamma(0.28, 1e-4, 3e-4)
    with pytest.raises(ParameterError, match="L0"):
        cal.alpha1_for_gamma(0.28, -1.0, H)
    with pytest.raises(ParameterError, match="model.*valid: standard, fluid, thermal"):
        cal.alpha2_for_theta(60.0, L0, H, model="warm")
    with pytest.raises(ParameterError, match="wetting model 'fluid'"):
        cal.alpha2_for_theta(60.0, L0, H, model="fluid")
    with pytest.raises(ParameterError, match="model"):
        cal.alpha2_for_theta(60.0, L0, H, model=["thermal"])          # not a name: refused, not a TypeError
    with pytest.raises(ParameterError, match="c0_rule.*valid: fixed, cohesion"):
        cal.alpha1_for_gamma(0.2, L0, H, c0_rule="adaptive")
    with pytest.raises(ParameterError, match="c0_rule 'cohesion'"):   # no standard table under the rule is shipped
        cal.alpha1_for_gamma(0.2, L0, H, c0_rule="cohesion")


def test_calibrate_bad_input_names_alpha():
    with pytest.raises(ParameterError, match="alpha1"):
        cal.calibrate_surface_tension([1e-4, -1e-4])
    with pytest.raises(ParameterError, match="alpha2"):
        cal.calibrate_contact_angle([-1e-4, 1e-4])
    with pytest.raises(ParameterError, match=">= 2"):
        cal.calibrate_surface_tension([1e-4])


def test_cli_surface_tension_small_run(tmp_path, capsys):
    # two tiny circle drops: a smoke test of the pipeline (table, fit, PNG, JSON), not a calibration
    out = tmp_path / "st"
    rc = main(["calibrate", "surface-tension", "--alphas", "2e-4,5.42e-4", "--out", str(out), "--json",  # README form
               "--set", "side=5e-4", "--set", "t_end=2.5e-4", "--set", "damp_end=1.5e-4",
               "--set", "measure_start=1.8e-4", "--set", "bulk_depth=1"])
    assert rc == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert res["alpha1"] == [2e-4, 5.42e-4] and len(res["gamma"]) == 2
    assert res["gamma"][1] > res["gamma"][0] > 0
    assert os.path.isfile(out / "surface_tension.png") and os.path.isfile(out / "surface_tension.json")
    with open(out / "surface_tension.json") as fh:
        assert json.load(fh)["fit"]["k"] > 0
    # the swept alpha1 is no parameter of the table (it was recorded as the first drop's value); the seed is one
    assert "alpha1" not in res["params"] and res["params"]["seed"] == 1


def test_cli_surface_tension_compare_draws_earlier_results_and_refuses_bad_files(tmp_path, capsys, monkeypatch):
    earlier = tmp_path / "fixed.json"
    earlier.write_text(json.dumps({"alpha1": [2e-4, 5.42e-4], "gamma": [0.18, 0.29], "gamma_sem": [0.01, 0.01],
                                   "fit": {"k": 405.0, "b": 0.1, "r2": 0.93}, "params": {"c0": 12.5}}))
    small = ["--set", "side=5e-4", "--set", "t_end=2.5e-4", "--set", "damp_end=1.5e-4", "--set",
             "measure_start=1.8e-4", "--set", "bulk_depth=1"]
    out = tmp_path / "st"
    rc = main(["calibrate", "surface-tension", "--alphas", "2e-4,5.42e-4", "--out", str(out), "--compare",
               str(earlier), "--set", "c0_rule=cohesion", *small])
    assert rc == 0
    text = capsys.readouterr().out
    png = out / "surface_tension_compare.png"
    assert f"comparison figure: {png}" in text and png.stat().st_size > 0
    assert cal.fit_line({"k": 532.4, "b": -3.885e-13, "r2": 1.0}) == \
        "fit: gamma = 532.4 * alpha1 - 3.885e-13  (R^2 = 1.0000)"              # not "+ -3.885e-13"
    assert cal.fit_line({"k": 405.15, "b": 0.081, "r2": 0.935}).endswith("alpha1 + 0.081  (R^2 = 0.9350)")
    assert any(line.startswith("fit: gamma = ") for line in text.splitlines())
    assert cal.surface_tension_label({"params": {"c0": 12.5}}) == "standard, c0 = 12.5 m/s"
    assert "∝ √α1 (12.5 m/s at 0.000542 J)" in cal.surface_tension_label({"params": {"c0": 12.5,
                                                                                       "c0_rule": "cohesion"}})
    # bad files are refused before any drop runs (a typo must not cost the calibration)
    def no_run(*a, **k):
        raise AssertionError("a drop ran before --compare was checked")
    monkeypatch.setattr(cal, "calibrate_surface_tension", no_run)
    good = json.loads(earlier.read_text())
    bads = [{"alpha1": [1e-4], "gamma": [0.1]}, {**good, "alpha1": ["2e-4", "5.42e-4"]},
            {**good, "fit": {"k": "x", "b": 0.1, "r2": 0.9}}, {**good, "params": [1, 2]},
            {**good, "params": {"c0": "fast"}}, {**good, "gamma_sem": [0.01]}, [1, 2]]
    for i, b in enumerate(bads):
        bad = tmp_path / f"bad{i}.json"
        bad.write_text(json.dumps(b))
        assert main(["calibrate", "surface-tension", "--alphas", "2e-4,5.42e-4", "--compare", str(bad), "--out",
                     str(out), *small]) == 2, b
        assert "not a surface_tension.json" in capsys.readouterr().err
    for args, msg in ((["--compare", str(tmp_path / "none.json"), "--out", str(out)], "cannot read"),
                      (["--compare", str(earlier)], "needs --out")):
        assert main(["calibrate", "surface-tension", "--alphas", "2e-4,5.42e-4", *args, *small]) == 2
        assert msg in capsys.readouterr().err
    with pytest.raises(ParameterError, match="labels"):
        cal.plot_surface_tension([json.loads(earlier.read_text())], str(tmp_path / "x.png"), labels=["a", "b"])


def test_seed_ensemble_is_the_mean_of_its_seeds_with_the_spread_as_its_error(capsys):
    # three tiny drops per seed set: the ensemble's arithmetic, not a calibration
    small = dict(side=5e-4, t_end=2.5e-4, damp_end=1.5e-4, measure_start=1.8e-4, bulk_depth=1.0)
    one = {sd: cal.calibrate_surface_tension([2e-4, 5.42e-4], plot=False, seed=sd, **small) for sd in (1, 2)}
    ens = cal.calibrate_surface_tension([2e-4, 5.42e-4], plot=False, seeds=[1, 2], **small)
    g = np.array([one[1]["gamma"], one[2]["gamma"]])
    np.testing.assert_allclose(ens["gamma_seeds"], g, rtol=1e-12)            # each seed is its own drop
    assert not np.allclose(g[0], g[1])                                        # the starts differ
    np.testing.assert_allclose(ens["gamma"], g.mean(axis=0), rtol=1e-12)
    np.testing.assert_allclose(ens["gamma_sem"], g.std(axis=0, ddof=1) / np.sqrt(2), rtol=1e-12)
    assert [f["r2"] for f in ens["fit_seeds"]] == [one[1]["fit"]["r2"], one[2]["fit"]["r2"]]
    assert ens["fit"] == cal.linear_fit([2e-4, 5.42e-4], ens["gamma"]) and ens["seeds"] == [1, 2]
    assert "seed" not in ens["params"] and "alpha1" not in ens["params"]
    for bad in ([1], [1, 1]):
        with pytest.raises(ParameterError, match="seeds"):
            cal.calibrate_surface_tension([2e-4, 5.42e-4], seeds=bad)
    assert main(["calibrate", "surface-tension", "--alphas", "1e-4,2e-4", "--seeds", "1,x"]) == 2
    assert "seeds" in capsys.readouterr().err


def test_cli_rejects_unknown_scene_parameter(capsys):
    assert main(["calibrate", "surface-tension", "--alphas", "1e-4", "2e-4", "--set", "nonsense=1"]) == 2
    assert "nonsense" in capsys.readouterr().err


@pytest.mark.parametrize("argv, said", [
    (["laplace", "--alpha1", "5.42e-4", "--set", "alpha1=1e-3"], "--set alpha1"),
    (["laplace", "--alpha1", "5.42e-4", "--set", "side=1e-3"], "--set side"),
    (["surface-tension", "--alphas", "1e-4", "2e-4", "--set", "alpha1=5e-4"], "--set alpha1"),
    (["surface-tension", "--alphas", "1e-4", "2e-4", "--seeds", "1", "2", "--set", "seed=3"], "--set seed"),
    (["contact-angle", "--alphas", "1e-4", "2e-4", "--set", "alpha2=5e-4"], "--set alpha2"),
    (["surface-tension", "--alphas", "1e-4", "1e-4"], "distinct"),
    (["contact-angle", "--alphas", "1e-4,1e-4"], "distinct"),
    (["laplace", "--sides", "1e-3", "1e-3", "2e-3"], "distinct")])
def test_cli_refuses_a_set_of_what_the_command_sweeps_and_repeated_values_before_any_run(argv, said, capsys,
                                                                                         monkeypatch):
    """A --set of the swept parameter was silently overridden (or clashed: a raw TypeError for laplace's
    alpha1), and two equal alphas gave a "fit" through one point; both stop before a drop is run."""
    from sphlab.studies import calibrate
    monkeypatch.setattr(calibrate, "run_scene", lambda *a, **k: pytest.fail("ran a drop"))
    assert main(["calibrate", *argv]) == 2
    assert said in capsys.readouterr().err


def test_cli_malformed_alpha_names_the_parameter(capsys):
    assert main(["calibrate", "surface-tension", "--alphas", "1e-4,abc"]) == 2
    assert "alphas" in capsys.readouterr().err


def test_cli_laplace_small_run(capsys, tmp_path):
    # three small drops, short protocol: the pipeline (runs, dP-vs-1/R fit, JSON, table and figure), not a measurement
    rc = main(["calibrate", "laplace", "--alpha1", "5.42e-4", "--sides", "5e-4,6e-4", "7e-4", "--json",
               "--set", "t_end=2.5e-4", "--set", "damp_end=1.5e-4", "--set", "measure_start=1.8e-4",
               "--set", "bulk_depth=1", "--out", str(tmp_path)])
    assert rc == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert res["sides"] == [5e-4, 6e-4, 7e-4] and len(res["pressure"]) == 3
    saved = json.loads((tmp_path / "laplace.json").read_text())
    assert saved["pressure"] == res["pressure"] and len(saved["runs"]) == 3
    assert (tmp_path / "laplace.png").stat().st_size > 0 and res["png"].endswith("laplace.png")
    from sphlab.measure import laplace_slope
    import numpy as np
    fit = laplace_slope(np.array(res["pressure"]), np.array(res["radius"]), 2)
    assert res["slope_gamma"] == pytest.approx(fit.gamma) and res["r2"] == pytest.approx(fit.r2)
    assert res["slope_std_err"] == pytest.approx(fit.gamma_std_err)
    assert res["intercept_share"] == pytest.approx(abs(fit.intercept) / res["pressure"][0])
    assert main(["calibrate", "laplace", "--sides", "1e-3", "2e-3"]) == 2
    assert "sides" in capsys.readouterr().err


def test_laplace_pools_the_drops_of_an_earlier_set_of_the_same_model(capsys, tmp_path, monkeypatch):
    """``--pool``: an earlier laplace.json's drops join the fit without being run again; a set of another alpha1,
    other droplet parameters, no parameter record or a repeated size is refused before any run."""
    import numpy as np
    from sphlab.measure import laplace_slope
    from sphlab.studies import calibrate
    ran = []

    def drop(name, params, progress=False):           # an exact Young-Laplace drop: dP = 0.28 / R + 5 Pa
        ran.append(params["side"])
        R = params["side"] / np.sqrt(np.pi)
        return {"pressure": 0.28 / R + 5.0, "radius": R, "gamma": 0.28 + 5.0 * R, "gamma_std": 1e-3,
                "gamma_sem": 1e-4, "pressure_std": 1.0, "circularity": 1.0}
    monkeypatch.setattr(calibrate, "run_scene", drop)
    first = calibrate.laplace_consistency(5.42e-4, (1e-3, 1.2e-3, 1.4e-3), out_dir=str(tmp_path / "a"), plot=False,
                                          t_end=1e-3)
    assert first["params"] == {"t_end": 1e-3} and first["pooled"] == []
    a = str(tmp_path / "a" / "laplace.json")
    ran.clear()
    assert main(["calibrate", "laplace", "--pool", a, "--sides", "1.6e-3", "--set", "t_end=1e-3", "--json",
                 "--out", str(tmp_path / "b")]) == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert ran == [1.6e-3] and res["sides"] == [1e-3, 1.2e-3, 1.4e-3, 1.6e-3] and res["pooled"] == [a]
    fit = laplace_slope(np.array(res["pressure"]), np.array(res["radius"]), 2)
    assert res["slope_gamma"] == pytest.approx(fit.gamma) == pytest.approx(0.28)
    assert res["intercept"] == pytest.approx(5.0)
    b = str(tmp_path / "b" / "laplace.json")
    assert len(json.loads(open(b).read())["runs"]) == 4
    ran.clear()
    assert main(["calibrate", "laplace", "--pool", b, "--set", "t_end=1e-3"]) == 0     # pooled only: nothing run
    assert ran == [] and "the first 4 drops are those of" in capsys.readouterr().out
    old = {k: v for k, v in json.loads(open(a).read()).items() if k != "params"}
    (tmp_path / "old.json").write_text(json.dumps(old))
    for argv, said in [(["--pool", a, "--sides", "1.6e-3"], "other droplet parameters (t_end=0.001 there, (default) here)"),
                       (["--pool", a, "--alpha1", "3e-4", "--set", "t_end=1e-3"], "alpha1"),
                       (["--pool", str(tmp_path / "old.json"), "--set", "t_end=1e-3"], "does not record"),
                       (["--pool", a, "--sides", "1.2e-3", "--set", "t_end=1e-3"], "each once"),
                       (["--pool", str(tmp_path / "none.json")], "--pool: cannot read")]:
        assert main(["calibrate", "laplace", *argv]) == 2
        assert said in capsys.readouterr().err
    assert ran == []


def test_laplace_criteria_of_an_exact_set_and_of_an_offset_one():
    """ΔP = γ/R exactly: every drop's ΔP·R is γ, the slope is γ, no intercept. With a pressure offset b the single
    drops spread by b R about b R̄, the slope stays γ, and |b| is read against the smallest drop's ΔP."""
    import numpy as np
    from sphlab.measure import laplace_slope
    R = np.array([0.8e-3, 1.0e-3, 1.4e-3, 1.8e-3])
    exact = cal.laplace_criteria(0.28 / R * R, laplace_slope(0.28 / R, R, 2), 0.28 / R[0])
    assert exact["gamma_mean"] == pytest.approx(0.28) and exact["gamma_spread"] < 1e-12
    assert abs(exact["slope_offset"]) < 1e-12 and exact["intercept_share"] < 1e-9
    P = 0.28 / R - 10.0
    off = cal.laplace_criteria(P * R, laplace_slope(P, R, 2), P[0])
    mean = float(np.mean(0.28 - 10.0 * R))
    assert off["gamma_mean"] == pytest.approx(mean)
    assert off["slope_offset"] == pytest.approx(0.28 / mean - 1.0)
    assert off["gamma_spread"] == pytest.approx(max(abs((0.28 - 10.0 * R) / mean - 1.0)))
    assert off["intercept_share"] == pytest.approx(10.0 / P[0])


@pytest.mark.parametrize("name", [cal.SURFACE_TENSION_TABLE, cal.CONTACT_ANGLE_TABLE])
def test_shipped_tables_record_what_their_command_runs_today(name):
    """Each shipped table's recorded command, under today's scene defaults, runs the parameters it records.

    A changed scene default (the sessile scene's dt_safety went from 1.0 to
    1.5 after its table was made) makes a table no longer reproducible; this
    catches it. Re-make the table with the recorded command and ``--ship``.
    """
    import shlex

    from sphlab.cli import build_parser
    from sphlab.scenes import get_scene
    from sphlab.scenes import wetting_model as wm
    for t in cal.load_table(name)["tables"]:
        argv = shlex.split(t["command"])
        assert argv[:2] == ["sphlab", "calibrate"]
        args = build_parser().parse_args(argv[1:])
        _, scene, preset, x, _ = cal._SHIPPED["surface_tension" if name == cal.SURFACE_TENSION_TABLE
                                              else "contact_angle"]
        assert t["scene"] == scene
        alphas = cal._floats(args.alphas, "alphas", "J")
        assert alphas == t[x]
        params = {**preset, **get_scene(scene).parse_assignments(args.set)}
        p = get_scene(scene)(**{**params, x: alphas[0]}).p
        # a parameter added since the table was made is left out while it acts on nothing (an optional component
        # that is off), as the runs of the table had it
        idle = set(wm.idle_params(p))
        today = json.loads(json.dumps({k: v for k, v in p.items() if k != x and (k in t["params"] or k not in idle)}))
        assert today == t["params"], {k: (t["params"].get(k), v) for k, v in today.items() if t["params"].get(k) != v}


def test_ship_table_replaces_the_entry_of_its_resolution(tmp_path):
    path = tmp_path / "ca.json"
    other = {"L0": 5e-5, "h": 1.5e-4, "alpha2": [1e-4, 2e-4], "theta": [120.0, 90.0]}
    old = {"L0": L0, "h": H, "alpha2": [1e-4, 2e-4], "theta": [1.0, 2.0]}
    path.write_text(json.dumps({"version": 1, "tables": [other, old]}))
    res = {"quantity": "contact_angle", "L0": L0, "h": H, "alpha2": [1e-4, 3e-4], "theta": [130.12345, 80.0],
           "theta_std": [0.5, 0.25], "base_width": [1e-3, 2e-3], "params": {"seed": 1}, "wall_seconds": 12.345}
    cal.ship_table(res, "sphlab calibrate contact-angle --alphas 1e-4 3e-4", str(path))
    data = json.loads(path.read_text())
    assert data["version"] == 1 and len(data["tables"]) == 2
    new = next(t for t in data["tables"] if t["L0"] == L0)
    assert new["theta"] == [130.123, 80.0] and new["alpha2"] == [1e-4, 3e-4] and new["scene"] == "sessile"
    assert new["params"] == {"seed": 1} and new["command"].endswith("1e-4 3e-4") and new["wall_seconds"] == 12.3
    assert next(t for t in data["tables"] if t["L0"] == 5e-5) == other
    with pytest.raises(ParameterError, match="quantity"):
        cal.shipped_entry({**res, "quantity": "laplace"}, "x")
    # an entry of another wetting model at the same resolution is kept beside it, and replaced by its own
    hot = {**res, "params": {"seed": 1, "wetting_model": "thermal"}, "theta": [150.0, 60.0]}
    cal.ship_table(hot, "sphlab calibrate contact-angle --alphas 1e-4 3e-4 --set wetting_model=thermal", str(path))
    cal.ship_table({**hot, "theta": [149.0, 61.0]}, "sphlab calibrate contact-angle --alphas 1e-4 3e-4 --set "
                   "wetting_model=thermal", str(path))
    tabs = json.loads(path.read_text())["tables"]
    assert [(t["L0"], cal._model_of(t)) for t in tabs] == [(L0, "standard"), (L0, "thermal"), (5e-5, "standard")]
    assert tabs[0]["theta"] == [130.123, 80.0] and tabs[1]["theta"] == [149.0, 61.0]
    # and a table of another sound-speed rule: a standard table under c0_rule=cohesion keeps the fixed-c0 one
    st = tmp_path / "st.json"
    fixed = {"L0": L0, "h": H, "alpha1": [1e-4, 5e-4], "gamma": [0.14, 0.28], "params": {"c0_rule": "fixed"}}
    st.write_text(json.dumps({"version": 1, "tables": [fixed]}))
    res_st = {"quantity": "surface_tension", "L0": L0, "h": H, "alpha1": [1e-4, 5e-4], "gamma": [0.05, 0.27],
              "gamma_std": [0.0, 0.0], "radius": [1e-3, 1e-3], "params": {"c0_rule": "cohesion"}, "wall_seconds": 1.0}
    cal.ship_table(res_st, "sphlab calibrate surface-tension --alphas 1e-4 5e-4 --set c0_rule=cohesion", str(st))
    tabs = json.loads(st.read_text())["tables"]
    assert [cal._key_of(t) for t in tabs] == [("standard", "fixed"), ("standard", "cohesion")]
    assert tabs[0] == fixed


@pytest.mark.slow
def test_quartic_model_gamma_is_linear_in_alpha1_at_one_sound_speed():
    """wetting_model=quartic (docs/model.md §6g): γ(α1) over the paper's seven α1 at the one c0 = 12.5 m/s is a line
    (R² ≥ 0.99), on another start than the measured one (seed 1: R² 0.9991, γ = 430.7 α1 + 0.054 N/m; seed 2:
    R² 0.9995, γ = 413.5 α1 + 0.057 N/m); ≈ 1 min."""
    res = cal.calibrate_surface_tension([2e-5, 1e-4, 2e-4, 3e-4, 4e-4, 5.42e-4, 5.5e-4], plot=False,
                                        wetting_model="quartic", seed=2)
    print(res["gamma"], res["fit"])
    assert res["fit"]["r2"] >= 0.99
    assert res["fit"]["k"] > 0
