"""Droplet in vacuum (paper §3.1, Fig. 3): the liquid is a liquid, and γ by Young–Laplace.

CI-sized runs at the paper's resolution (L0 = 25 µm, h = 3 L0, Gaussian
kernel): a 30 x 30 square for the shape, circle starts of radius 29–45 L0
(the Young–Laplace bulk must lie deeper than ~5 h below the surface) with
the short damped protocol of :data:`sphlab.studies.calibrate.DROPLET_PRESET`.
"""
import math
import warnings

import numpy as np
import pytest

from sphlab.studies.calibrate import (DROPLET_PRESET, LINEARITY_PRESET, PAPER_ALPHA1, SQUARE_PRESET, droplet_protocol,
                              laplace_consistency, linear_fit)
from sphlab.measure import laplace_slope
from sphlab.scenes.droplet import Droplet, drop_shape

L0 = 2.5e-5


def _drop(**kw):
    return Droplet(**{**DROPLET_PRESET, **kw}).run().measured


def test_the_default_drop_is_the_calibration_drop():
    """The scene's defaults are the shipped gamma table's protocol: `sphlab run droplet` prints the calibrated gamma."""
    p = Droplet().p
    assert {k: p[k] for k in DROPLET_PRESET} == DROPLET_PRESET


def test_sphlab_run_droplet_prints_gamma_within_five_percent_of_the_paper(capsys):
    import re

    from sphlab.cli import main
    assert main(["run", "droplet", "--no-progress"]) == 0
    out = capsys.readouterr().out
    row = [ln for ln in out.splitlines() if ln.strip().startswith("surface tension")]
    assert len(row) == 1, out
    m = re.search(r"\s(\d\.\d+) ± \S+ N/m\s+\[paper 0\.28 N/m \(Table 1", row[0])
    assert m, row[0]
    assert 0.266 <= float(m.group(1)) <= 0.294                       # 0.28 N/m ± 5 %
    assert "NOT SETTLED" not in out and "WARNING" not in out


@pytest.fixture(scope="module")
def quartic_drop():
    """The default drop under wetting_model=quartic (docs/model.md §6g), another start than the measured one."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # its liquid check fails: the xfail below
        return _drop(wetting_model="quartic", seed=2)


def test_quartic_model_drop_has_the_papers_gamma(quartic_drop):
    """γ(5.42e-4 J) = 0.28 N/m ± 5 % (seed 1: 0.2891, seed 2: 0.2809 N/m), round, pairs within tolerance."""
    from sphlab.measure.surface import LIQUID_PAIR_TOL
    m = quartic_drop
    assert m["gamma"] == pytest.approx(0.28, rel=0.05)
    assert m["paired_share"] <= LIQUID_PAIR_TOL and m["circularity"] > 0.999


@pytest.mark.xfail(strict=True, reason="measured (docs/model.md §6g): the quartic drop's surface layer comes off the "
                   "liquid below it, a dense shell over an empty ring 1.5-2.5 L0 below the edge")
def test_quartic_model_drop_is_a_liquid(quartic_drop):
    assert quartic_drop["surface_ring_min"] >= 0.25 and quartic_drop["liquid"]


@pytest.mark.filterwarnings("ignore:droplet. a drop of radius")        # a small drop: gamma is not read
def test_the_pair_count_holds_over_the_lag_or_falls_back_to_one_state():
    """The droplet counts held pairs from its positions ``LIQUID_PAIR_LAG`` before the end; a window shorter than
    that has no such state and counts the close pairs of the end alone (``paired_lag`` None)."""
    from sphlab.measure.surface import LIQUID_PAIR_LAG
    common = dict(side=4.5e-4, damping=0.0, measure_start=0.0, sample_every=5)
    short = Droplet(**common, t_end=0.5 * LIQUID_PAIR_LAG).run().measured
    assert short["paired_lag"] is None and short["paired_share"] == short["paired_share_state"]
    long = Droplet(**common, t_end=1.5 * LIQUID_PAIR_LAG).run().measured
    assert LIQUID_PAIR_LAG <= long["paired_lag"] < 1.2 * LIQUID_PAIR_LAG
    assert long["paired_share"] <= long["paired_share_state"]


def test_square_relaxes_to_a_circle():
    sc = Droplet(**SQUARE_PRESET)
    x0 = sc.positions()
    s0 = drop_shape(x0, L0)
    assert s0["circularity"] < 0.85 and s0["spread"] > 5.0          # it starts as a square
    m = sc.run().measured
    assert m["circularity"] >= 0.97
    assert m["spread_L0"] < 1.5                                      # no lattice facets left
    assert m["radius_final"] == pytest.approx(m["radius_area"], rel=0.05)



@pytest.mark.filterwarnings("ignore:droplet. a drop of radius")        # a 30 x 30 square: gamma is not read
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_thermal_model_square_relaxes_to_a_circle_from_every_start(seed):
    """The `thermal` wetting model's liquid rounds the 30 × 30 square (measured: spread 0.82 / 0.50 /
    0.70 L0, circularity 0.996 from seeds 1–3; `sphlab run droplet --set wetting_model=thermal --set side=7.5e-4
    --set start=square --set damping=0 --set measure_start=7e-4 --set t_end=8e-4 --set sample_every=20 --set
    seed=N --json`, 6–7 s)."""
    m = Droplet(**SQUARE_PRESET, wetting_model="thermal", seed=seed).run().measured
    assert m["circularity"] >= 0.97 and m["spread_L0"] < 1.5


def test_fluid_model_relaxes_and_its_gamma_is_depth_converged():
    """The wetting model for paper-size sessile drops (docs/model.md §6c) is a liquid; its Young–Laplace bulk lies
    8 h deep (the model's bulk_depth), where single drops and the ΔP-vs-1/R slope agree: γ(5.42e-4 J) = 0.253 N/m
    (`sphlab calibrate laplace --alpha1 5.42e-4 --sides 1.6e-3 1.9e-3 2.4e-3 --set wetting_model=fluid`: 0.2531,
    0.2518, 0.2532, slope 0.2528, intercept −0.13 Pa; §6e). At the 6.5 h of the standard model the same drops
    read 0.276–0.263, falling with size (intercept −44.5 Pa): the depth matters at c0 = 20 m/s."""
    sq = Droplet(**SQUARE_PRESET, wetting_model="fluid").run().measured
    assert sq["circularity"] >= 0.97 and sq["spread_L0"] < 1.5
    m = Droplet(**droplet_protocol(1.6e-3), wetting_model="fluid").run().measured
    print(f"fluid model: gamma = {m['gamma']:.4f} ± {m['gamma_sem']:.4f} N/m")
    assert Droplet(wetting_model="fluid").p.bulk_depth == 8.0
    assert m["gamma"] == pytest.approx(0.2528, rel=0.02)          # the slope of the three converged drops
    # without a thermostat its close pairs hold (measured 17.2 % over 0.1 ms, 17.5 % at the end; the default drop
    # 21.1 / 21.3 %): the liquid check's held-pair count sees them (benchmarks/pair_persistence.py, docs/model.md §6f)
    print(f"paired {m['paired_share']:.3f} held over {m['paired_lag'] * 1e3:.3f} ms, {m['paired_share_state']:.3f} "
          "at the end")
    assert m["paired_lag"] >= 1e-4 and m["paired_share"] >= 0.9 * m["paired_share_state"] > 0.1


SIDES = (1.325e-3, 1.6e-3, 1.9e-3)


@pytest.fixture(scope="module")
def laplace_set():
    """α1 = 5.42e-4 J drops of three radii (≈ 29, 35, 42 L0), :func:`sphlab.studies.calibrate.laplace_consistency`."""
    return laplace_consistency(5.42e-4, SIDES)


@pytest.fixture(scope="module")
def laplace_runs(laplace_set):
    return dict(zip(SIDES, laplace_set["runs"]))


def test_young_laplace_consistency(laplace_set, laplace_runs):
    runs = list(laplace_runs.values())
    P = np.array([r["pressure"] for r in runs])
    R = np.array([r["radius"] for r in runs])
    fit = laplace_slope(P, R, 2)
    print(f"dP = {P.round(1).tolist()} Pa, R = {R.round(7).tolist()} m, single gamma = "
          f"{[round(r['gamma'], 4) for r in runs]}, slope {fit.gamma:.4f} N/m, intercept {fit.intercept:.1f} Pa")
    assert (laplace_set["slope_gamma"], laplace_set["intercept"], laplace_set["r2"]) == (fit.gamma, fit.intercept,
                                                                                          fit.r2)
    assert fit.r2 >= 0.99                                            # ΔP linear in 1/R
    for r in runs:
        assert fit.gamma == pytest.approx(r["gamma"], rel=0.05)      # slope = single-drop γ
    assert abs(fit.intercept) < 0.05 * P.min()


def test_droplet_protocol_stretches_with_size():
    q = droplet_protocol(2 * DROPLET_PRESET["side"])
    assert q["damp_end"] == pytest.approx(2 * DROPLET_PRESET["damp_end"])
    assert q["t_end"] - q["damp_end"] == pytest.approx(2.5e-4) and q["start"] == "circle"
    from sphlab.errors import ParameterError
    with pytest.raises(ParameterError, match="sides"):
        laplace_consistency(5.42e-4, [1e-3, 1.2e-3])
    with pytest.raises(ParameterError, match="side"):
        droplet_protocol(-1e-3)


def test_drops_are_round_and_static(laplace_runs):
    for r in laplace_runs.values():
        assert r["circularity"] > 0.99 and r["spread_L0"] < 1.5
        assert r["gamma_std"] < 0.02 * r["gamma"]                    # a steady window
        assert r["bulk_particles"] >= 250                               # enough bulk to average over


@pytest.mark.xfail(strict=True, reason="known departure (docs/model.md): in the fluid regime a large part of "
                   "gamma is carried by the SPH pressure at the summation-density surface (0.056 N/m with no pair "
                   "force at all) and grows like alpha1^0.4 at small alpha1; gamma(alpha1) is monotone over the "
                   "paper's range and tabulated, but not linear")
def test_gamma_linear_in_alpha1(laplace_runs):
    alphas = [2e-5, 2.7e-4, 5.42e-4]
    g = [_drop(alpha1=a)["gamma"] for a in alphas[:2]] + [laplace_runs[1.325e-3]["gamma"]]
    assert g[0] < g[1] < g[2]
    assert linear_fit(alphas, g)["r2"] >= 0.99


def test_drop_without_pair_force_has_eos_pressure_only():
    # alpha1 = 0 removes the pair force (no virial is cached): the bulk pressure is the EOS pressure and the
    # kinetic term of the still-moving start alone
    r = Droplet(side=12 * L0, damping=0.0, alpha1=0.0, measure_start=5e-5, t_end=1e-4).run().measured
    assert r["p_virial"] == 0.0 and r["p_kinetic"] >= 0.0
    assert r["pressure"] == pytest.approx(r["p_eos"] + r["p_kinetic"], rel=1e-12) and math.isfinite(r["gamma"])


def test_a_drop_too_small_for_its_bulk_depth_says_so():
    """R ≈ 6.8 L0 < 6.5 h: the pressure is read over the inner half radius, flagged and warned about."""
    sc = Droplet(side=12 * L0, damping=0.0, measure_start=5e-5, t_end=1e-4)
    with pytest.warns(UserWarning, match="bulk_depth"):
        r = sc.run().measured
    assert r["bulk_shallow"] is True and r["bulk_particles"] > 0
    deep = Droplet(**{**DROPLET_PRESET, "t_end": DROPLET_PRESET["measure_start"] + 2e-5}).run().measured
    assert deep["bulk_shallow"] is False


def test_bad_input_names_the_parameter():
    from sphlab.errors import ParameterError
    with pytest.raises(ParameterError, match="alpha1"):
        Droplet(alpha1=-1.0)
    with pytest.raises(ParameterError, match="pair_k1"):
        Droplet(pair_k1=0.6)
    with pytest.raises(ParameterError, match="side"):
        Droplet(side=2 * L0)


@pytest.mark.slow
def test_paper_resolution_surface_tension():
    """α1 = 5.42e-4 J (Table 1) gives γ = 0.28 N/m within 5 % (a 40 L0 drop, full protocol)."""
    m = Droplet(start="circle", side=1.8e-3, damp_start=2e-4, damp_end=1.0e-3, measure_start=1.05e-3,
                t_end=1.5e-3).run().measured
    print(f"gamma = {m['gamma']:.4f} ± {m['gamma_std']:.4f} N/m, R = {m['radius']:.4g} m")
    assert m["gamma"] == pytest.approx(0.28, rel=0.05)
    assert not math.isnan(m["gamma_std"])


def test_a_thermal_wetting_model_averages_the_drop_until_3_ms():
    """Under the thermal sets the default drop's window reaches to 3 ms (its γ samples scatter by ±0.25 N/m); the
    standard model keeps 0.55–0.75 ms, and the user's own t_end wins."""
    from sphlab.scenes.droplet import THERMAL_WINDOW
    assert Droplet().p.t_end == 7.5e-4
    for model in ("thermal", "thermal_core"):
        d = Droplet(wetting_model=model)
        assert d.p.t_end == THERMAL_WINDOW["t_end"] == 3e-3 and d.p.measure_start == Droplet().p.measure_start
        assert d.p.thermal_speed > 0
        assert Droplet(wetting_model=model, t_end=1e-3).p.t_end == 1e-3
    assert Droplet(wetting_model="quartic").p.t_end == 7.5e-4


@pytest.mark.slow
def test_the_default_drop_of_the_cored_thermal_model_reads_the_papers_gamma():
    """``sphlab run droplet --set wetting_model=thermal_core``: γ(5.42e-4 J) = 0.28 N/m within 5 %, to ± 0.01 N/m
    (measured 0.2883 ± 0.0033 N/m, settled; ≈ 3.5 min), and no pair that holds over 0.1 ms (measured none; 1.6 % of
    the particles within 0.35 L0 of another at the end, passing). Not asserted: the ring test (a ring 35 % off the
    mean, tolerance 30 %)."""
    from sphlab.measure.surface import LIQUID_PAIR_TOL
    m = Droplet(wetting_model="thermal_core").run().measured
    print(f"gamma = {m['gamma']:.4f} ± {m['gamma_sem']:.4f} N/m, paired {m['paired_share']:.3f} "
          f"(one state {m['paired_share_state']:.3f})")
    assert m["gamma"] == pytest.approx(0.28, rel=0.05)
    assert m["gamma_sem"] < 0.01 and m["settled"]
    assert m["paired_lag"] == pytest.approx(1e-4, rel=0.2) and m["paired_share"] <= LIQUID_PAIR_TOL


@pytest.mark.slow
def test_paper_resolution_surface_tension_of_the_thermal_model():
    """The `thermal` wetting model: γ(5.42e-4 J) = 0.28 N/m within 5 % by the mechanical pressure of a bulk 8 h deep,
    read as the forces were exerted (measured 0.2855 ± 0.0038 N/m; docs/model.md §6f; a 1.6 mm drop with a
    2.35 ms window, ≈ 4 min)."""
    m = Droplet(**{**droplet_protocol(1.6e-3), "wetting_model": "thermal", "t_end": 3e-3}).run().measured
    print(f"gamma = {m['gamma']:.4f} ± {m['gamma_sem']:.4f} N/m (p_av {m['p_av']:.0f} Pa)")
    assert m["pressure_method"] == "mechanical"
    assert m["gamma"] == pytest.approx(0.28, rel=0.05)
    assert m["gamma_sem"] < 0.01


@pytest.mark.slow
def test_the_thermal_drops_close_pairs_do_not_hold():
    """The thermal model's 1.6 mm drop (seed 2): about 5 % of its particles are within 0.35 L0 of another at the
    end (one state; 5.0-5.9 % over seeds 1-3), but at most 1 % kept that neighbour over 0.1 ms (measured 0.7 %):
    under the thermostat particles pass that close, they do not pair (docs/model.md §6f; ≈ 2 min)."""
    from sphlab.measure.surface import LIQUID_PAIR_TOL
    m = Droplet(**{**droplet_protocol(1.6e-3), "wetting_model": "thermal", "t_end": 3e-3, "seed": 2}).run().measured
    print(f"paired share {m['paired_share']:.3f} (one state {m['paired_share_state']:.3f}), rings "
          f"{m['density_ring_min']:.2f}-{m['density_ring_max']:.2f}")
    assert m["paired_share_state"] > 0.03
    assert m["paired_share"] <= LIQUID_PAIR_TOL


@pytest.mark.slow
def test_a_repulsive_core_keeps_the_thermal_drop_from_pairing():
    """With ``pair_core`` = 0.1 N/m (r_c = 1.3 L0) at most 1 % of the thermal drop's particles are paired (measured
    0.49 % with the rounded times of docs/model.md §6f, against 5.9 % without the core); ≈ 2.5 min."""
    m = Droplet(**{**droplet_protocol(1.6e-3), "wetting_model": "thermal", "t_end": 3e-3, "pair_core": 0.1}).run().measured
    print(f"paired share {m['paired_share']:.4f}, gamma {m['gamma']:.4f} N/m")
    assert m["paired_share"] <= 0.01


@pytest.mark.slow
def test_thermal_model_is_young_laplace_consistent():
    """Under the thermostat too, ΔP against 1/R over four drops (1.6, 1.9, 2.4, 3.2 mm; R = 35–71 L0) is a line whose
    slope is every single drop's γ within 5 % (docs/model.md §6f; ≈ 30 min). Measured: single drops 0.2855, 0.2807,
    0.2773, 0.2823 N/m, slope 0.2890 ± 0.0073 N/m, intercept −6.2 Pa, R² 0.9987 (the three smaller drops alone:
    slope 0.301, 5–8 % above them — within the noise of that shorter lever arm). Read at the end-of-step velocities
    the drops fell 11 % with size (intercept −69 Pa)."""
    res = laplace_consistency(5.42e-4, (1.6e-3, 1.9e-3, 2.4e-3, 3.2e-3), wetting_model="thermal", t_end=3e-3)
    print(res["gamma"], res["slope_gamma"], res["intercept"])
    assert res["r2"] >= 0.99
    for g in res["gamma"]:
        assert g == pytest.approx(res["slope_gamma"], rel=0.05)
        assert g == pytest.approx(0.28, rel=0.05)


@pytest.mark.slow
def test_cored_thermal_model_drops_agree_on_one_gamma():
    """The cored thermal model (`pair_core=0.1`, `pair_D=0.002`, docs/model.md §6f) over four drops (1.6–3.2 mm,
    R = 35–71 L0; ≈ 28 min): every single-drop γ within 3 % of their mean and 5 % of 0.28 N/m, |intercept| within
    3 % of the smallest drop's ΔP. Measured: 0.2892, 0.2845, 0.2801, 0.2846 N/m (spread 1.6 %), intercept 2.4 %.
    The slope criterion (within 3 % of the mean) is not asserted: measured +3.4 ± 2.6 %, not met."""
    res = laplace_consistency(5.42e-4, (1.6e-3, 1.9e-3, 2.4e-3, 3.2e-3), wetting_model="thermal", pair_core=0.1,
                              pair_D=0.002, t_end=3e-3)
    print(res["gamma"], res["slope_gamma"], res["slope_offset"], res["intercept_share"])
    assert res["gamma_spread"] <= 0.03 and res["intercept_share"] <= 0.03
    for g in res["gamma"]:
        assert g == pytest.approx(0.28, rel=0.05)


SEVEN = {"c0": 7.0, "pair_D": 0.02}
SEEDS = (1, 2, 3, 4)


@pytest.mark.slow
def test_below_six_metres_per_second_gamma_is_linear_from_every_start():
    """The concavity of γ(α1) is the summation-density skin's, whose share falls with c0 (docs/model.md §4): at
    c0 = 5 m/s, D = 0.028, a ±0.3 L0 start with no pair closer than 0.7 L0, each of three starts gives R² ≥ 0.99
    over the paper's seven α1 (measured 0.9975, 0.9922, 0.9960; the standard c0 = 12.5 m/s: 0.930). ≈ 6 min."""
    from sphlab.studies.calibrate import calibrate_surface_tension
    cal = calibrate_surface_tension(PAPER_ALPHA1, plot=False, seeds=(1, 2, 3), **LINEARITY_PRESET,
                                    c0=5.0, pair_D=0.028, jitter=0.3, jitter_gap=0.7)
    print(cal["gamma"], [f["r2"] for f in cal["fit_seeds"]])
    assert np.all(np.diff(cal["gamma"][:6]) > 0)
    assert all(f["r2"] >= 0.99 for f in cal["fit_seeds"])


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:droplet. a drop of radius")        # the square's own γ is not read
def test_at_seven_metres_per_second_the_square_rounds_from_every_start():
    """c0 = 7 m/s, D = 0.02: the 30 × 30 square rounds from each of four starts (spread 0.75, 0.54, 0.84, 1.03 L0;
    at c0 = 5 m/s two of three keep facets, 1.75 and 1.71 L0). ≈ 30 s."""
    for seed in SEEDS:
        sq = Droplet(**SQUARE_PRESET, **SEVEN, seed=seed).run().measured
        assert sq["circularity"] >= 0.97 and sq["spread_L0"] < 1.5, seed


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured (docs/model.md §4): at c0 = 7 m/s, D = 0.02 the "
                   "square rounds but gamma(alpha1) is linear only from the luckiest start: R^2 = 0.9913, 0.9730, "
                   "0.9836, 0.9854 for seeds 1-4, 0.9848 for their mean: a single start's 0.9913 is seed 1's")
def test_at_seven_metres_per_second_gamma_is_linear_from_every_start():
    """Both droplet criteria at once (a linear γ(α1) and a square that rounds) would need R² ≥ 0.99 where the
    square rounds. ≈ 4 min."""
    from sphlab.studies.calibrate import calibrate_surface_tension
    cal = calibrate_surface_tension(PAPER_ALPHA1, plot=False, seeds=SEEDS, **LINEARITY_PRESET, **SEVEN)
    print(cal["gamma"], cal["fit"], [f["r2"] for f in cal["fit_seeds"]])
    assert cal["fit"]["r2"] >= 0.99 and all(f["r2"] >= 0.99 for f in cal["fit_seeds"])


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="measured (docs/model.md §6f): under the thermostat, with the core, gamma(alpha1) "
                   "at c0 = 20 m/s is concave beyond its errors: R^2 = 0.9891 for the mean of seeds 1-3 (0.9951, "
                   "0.9761, 0.9886 each), residuals up to 0.008 N/m against errors of the mean of 0.001-0.003")
def test_the_cored_thermal_liquid_has_a_linear_gamma_at_one_sound_speed():
    """The `thermal_core` set over the paper's seven α1 on the 1.6 mm drop averaged until 3 ms, three starts: R² ≥
    0.99 of the seeds' mean (≈ 50 min on an idle core)."""
    from sphlab.studies.calibrate import calibrate_surface_tension
    cal = calibrate_surface_tension(PAPER_ALPHA1, plot=False, seeds=(1, 2, 3), wetting_model="thermal_core",
                                    **{**LINEARITY_PRESET, "damp_start": 5e-5, "t_end": 3e-3})
    print(cal["gamma"], cal["fit"], [f["r2"] for f in cal["fit_seeds"]])
    assert cal["fit"]["r2"] >= 0.99


def test_eos_choices_of_the_drop():
    """The EOS lever of docs/model.md: a clamped Tait law has no tension, the linear law follows c0² (ρ − ρ0)."""
    from sphlab.eos import TaitEOS
    from sphlab.errors import ParameterError
    e = TaitEOS(1000.0, 12.5, p_min=0.0)
    rho = np.array([600.0, 1000.0, 1010.0])
    assert e.pressure(rho).tolist() == [0.0, 0.0, TaitEOS(1000.0, 12.5).pressure(1010.0)]
    with pytest.raises(ParameterError, match="p_min"):
        TaitEOS(1000.0, 12.5, p_min=float("nan"))
    with pytest.raises(ParameterError, match="eos"):
        Droplet(eos="ideal_gas")
    for eos, check in (("tait_clamped", lambda p, rho: np.all(p >= 0.0) and np.any(rho < 1000.0)),
                       ("linear", lambda p, rho: np.allclose(p, 12.5 ** 2 * (rho - 1000.0)))):
        sc = Droplet(side=14 * L0, start="circle", damping=0.0, eos=eos, measure_start=2e-5, t_end=5e-5)
        s = sc.build()
        s.run(t_end=5e-5)
        P = s.particles
        assert check(P.p, P.rho), eos


@pytest.mark.filterwarnings("ignore:droplet. a drop of radius")        # a 30 x 30 square: gamma is not read
def test_a_gap_in_the_start_disorder_lets_a_stiff_liquid_start():
    """At c0 = 5 m/s and D = 0.028 a plain ±0.3 L0 disorder puts pairs 0.4 L0 apart whose pair repulsion throws them
    past c0 at step 2; the same disorder drawn with no pair closer than 0.7 L0 (``jitter_gap``) starts (docs/model.md
    §4)."""
    from sphlab.errors import SimulationDiverged
    kw = dict(side=7.5e-4, start="square", damping=0.0, measure_start=5e-5, t_end=1e-4, c0=5.0, pair_D=0.028,
              jitter=0.3)
    with pytest.raises(SimulationDiverged, match="speed"):
        Droplet(**kw).run()
    m = Droplet(**kw, jitter_gap=0.7).run().measured
    assert m["max_speed"] < 0.5 * 5.0 and m["circularity"] > 0.9


def test_under_the_cohesion_rule_gamma_is_linear_in_alpha1(laplace_runs):
    """``c0_rule=cohesion`` (docs/model.md §4g): c0 ∝ √α1 — the paper's c > 10 V_max at a fixed margin, the capillary
    V_max ∝ √α1 — keeps Λ = α1·D/(m0·c0²) at its 5.42e-4 J value, and every drop is the reference drop in other
    units: γ ∝ α1 through the origin. The paper's seven α1 would only repeat the run; three span the range."""
    ref = laplace_runs[1.325e-3]                      # the fixed-c0 drop at alpha1_ref: the rule's reference
    alphas = [2e-5, 2.7e-4]
    rows = [_drop(alpha1=a, c0_rule="cohesion") for a in alphas]
    g = [r["gamma"] for r in rows] + [ref["gamma"]]
    fit = linear_fit(alphas + [5.42e-4], g)
    print(f"cohesion rule: gamma = {[round(x, 5) for x in g]} N/m, fit {fit}")
    assert fit["r2"] >= 0.99 and abs(fit["b"]) < 1e-3 * ref["gamma"]
    for a, r in zip(alphas, rows):
        s = math.sqrt(a / 5.42e-4)
        assert r["c0_effective"] == pytest.approx(12.5 * s, rel=1e-12)
        assert r["time_scale"] == pytest.approx(1 / s, rel=1e-12)
        assert r["window"][0] == pytest.approx(DROPLET_PRESET["measure_start"] / s, rel=1e-12)
        assert r["gamma"] / a == pytest.approx(ref["gamma"] / 5.42e-4, rel=1e-6)
        assert r["circularity"] == pytest.approx(ref["circularity"], rel=1e-6)
    # at a fixed c0 the same small drop is not on that line: the rule is what makes it linear
    fixed = _drop(alpha1=2e-5)["gamma"]
    assert fixed > 3 * g[0]


@pytest.mark.filterwarnings("ignore:droplet. a drop of radius")        # a 7 L0 drop: gamma is not read
def test_the_cohesion_rule_rescales_the_thermostat_too():
    """Under the rule the thermostat's speed and rate scale with c0: a drop of the `thermal` wetting model at
    α1 = 1e-4 J retraces the 5.42e-4 J one, its positions equal and its velocities ∝ √α1 (a speed left unscaled
    would break this: without thermostat_rate in the list, 99 against 117 steps) — so its γ(α1), like every
    model's, is linear under the rule."""
    kw = dict(side=14 * L0, start="circle", wetting_model="thermal", damp_start=2e-5, damp_end=6e-5,
              measure_start=8e-5, t_end=1e-4, c0_rule="cohesion")
    runs = {}
    for a in (5.42e-4, 1e-4):
        sc = Droplet(alpha1=a, **kw)
        r = sc.run()
        runs[a] = (sc.solver.particles.x.copy(), sc.solver.particles.v.copy(), r.steps, sc.solver.t)
    (x0, v0, n0, t0), (x1, v1, n1, t1) = runs[5.42e-4], runs[1e-4]
    s = math.sqrt(1e-4 / 5.42e-4)
    assert n0 == n1 and t1 == pytest.approx(t0 / s, rel=1e-9)
    assert np.max(np.abs(x1 - x0)) < 1e-6 * L0
    assert np.allclose(v1, s * v0, rtol=1e-6, atol=1e-9 * np.abs(v0).max())
    assert np.abs(v0).max() > 0.1                      # a thermal drop: the check compares motion, not rest


def test_the_cohesion_rule_needs_a_cohesion(monkeypatch):
    from sphlab.errors import ParameterError
    with pytest.raises(ParameterError, match="alpha1 > 0"):
        Droplet(alpha1=0.0, c0_rule="cohesion")
    # a rescaled value must stay in its parameter's range: alpha1 = 1e3 J would run at c0 = 1.7e4 m/s
    with pytest.raises(ParameterError, match=r"c0_rule = 'cohesion'.*c0 becomes 16978.9.*valid range"):
        Droplet(alpha1=1e3, c0_rule="cohesion")
    with pytest.raises(ParameterError, match=r"dt becomes.*parameter 'dt'"):
        Droplet(alpha1=1e-12, dt=1e-3, c0_rule="cohesion")
    # in a calibration every drop is checked before any of them runs
    from sphlab.studies import calibrate
    ran = []
    monkeypatch.setattr(calibrate, "run_scene", lambda *a, **k: ran.append(a))
    with pytest.raises(ParameterError, match="alpha1 > 0"):
        calibrate.calibrate_surface_tension([1e-4, 0.0], c0_rule="cohesion")
    assert ran == []
    with pytest.raises(ParameterError, match="c0_rule"):
        Droplet(c0_rule="adaptive")
    sc = Droplet(alpha1=5.42e-4, c0_rule="cohesion")
    assert sc.effective == sc.p                      # at alpha1_ref the rule changes nothing
    d = Droplet()
    assert d.p.c0_rule == "fixed" and d.effective is d.p
    sc = Droplet(alpha1=1e-4, c0_rule="cohesion")
    assert sc.effective.c0 == pytest.approx(12.5 * math.sqrt(1e-4 / 5.42e-4))
    sc.p["alpha1"] = 5.42e-4                         # the effective values follow p; they are no stale copy
    assert sc.effective.c0 == 12.5
