"""Capillary scene: the dynamic-contact-angle machinery end to end, at a tiny size.

Physics of Fig. 6 is a benchmark (benchmarks/fig6_capillary.py), not a CI test;
here two speeds with a short travel check that every stage runs and produces
consistent numbers.
"""
import json

import numpy as np
import pytest

from sphlab.errors import ParameterError
from sphlab.measure import smoothed_derivative
from sphlab.scenes import get_scene
from sphlab.scenes import wetting_model as wm
from sphlab.studies.capillary_protocol import PARAMETER_SETS, rest_angle

TINY = {"preset": "tiny", "relax_time": 0.003, "t_end": 0.003, "sample_dt": 1.5e-4}


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory):
    from sphlab.studies.sweep import Sweep, grid
    out = tmp_path_factory.mktemp("capsweep")
    cache = str(out / "cache")
    Sweep("capillary", grid(speed=[0.005, 0.02]), str(out), base={**TINY, "cache": cache},
          scheduler="serial").run(log=None)
    return out


def test_sweep_cases_measure_angles(sweep_dir):
    recs = json.load(open(sweep_dir / "results.json"))
    assert [r["status"] for r in recs] == ["ok", "ok"]
    for r in recs:
        m = r["measured"]
        # 3 ms at 5 or 20 mm/s moves the meniscus little: the angle stays near its start's
        th = float(np.mean(m["steady_theta"]))
        assert abs(th - m["theta_start"]) < 10.0, (th, m["theta_start"])
        # a mean angle and Ca only where the window is steady
        assert (m["theta"] is None) == (m["Ca"] is None) == (not m["steady"])
        assert m["samples"] >= 15
        # Ca follows Eq. 1 from the recorded contact-line height: recompute it from the series
        t = np.asarray(m["series_t"], float)
        y = np.asarray(m["series_contact_y"], float)
        th = np.asarray(m["series_theta"], float)
        good = np.isfinite(y) & np.isfinite(th)
        v = smoothed_derivative(t[good], y[good], 20 * TINY["sample_dt"])
        steady = t[good] >= m["steady_t"][0] - 1e-15
        assert np.mean(m["steady_ca"]) == pytest.approx(np.mean(0.04 * np.abs(v[steady]) / 0.28), rel=1e-9)
        # the steady window is the detector's verdict on the recorded curvature, and the samples start there
        # and of the angle's drift over them (steady_tol = 1 deg)
        from sphlab.measure import steady_window
        from sphlab.measure.triple_line import window_drift
        curv = np.asarray(m["series_curvature"], float)
        ok = good & np.isfinite(curv)
        win = steady_window(t[ok], curv[ok], 0.25 * (t[ok][-1] - t[ok][0]), rel_tol=0.0,
                            abs_tol=m["steady_curvature_tol"])
        drift = window_drift(m["steady_t"], m["steady_theta"], tol=1.0, noise_k=3.0)
        assert m["theta_drift"] == pytest.approx(drift.drift, rel=1e-9)
        assert m["steady"] == (win is not None and drift.steady)
        if win is None:
            assert m["window_start"] is None and m["steady_t"][0] >= 0.5 * t[ok][-1] - 1e-15
        else:
            assert m["window_start"] == pytest.approx(win[0]) == pytest.approx(m["steady_t"][0])
    # the same relaxed meniscus was reused: one cache file for both speeds
    assert len(list((sweep_dir / "cache").glob("relaxed_*.npz"))) == 1


def test_faster_substrate_moves_contact_line_faster(sweep_dir):
    recs = json.load(open(sweep_dir / "results.json"))
    # in 3 ms the slow case moves its contact line by 0.2 L0, less than one particle's jump of the highest wetting
    # particle, so the smoothed v_t of its short steady window is noise; the net rise over the run is resolved
    rise = {}
    for r in recs:
        m = r["measured"]
        t, y = np.asarray(m["series_t"], float), np.asarray(m["series_contact_y"], float)
        good = np.isfinite(y)
        rise[r["params"]["speed"]] = (y[good][-1] - y[good][0]) / (t[good][-1] - t[good][0])
    assert rise[0.02] > 2.0 * rise[0.005] > 0.0
    assert rise[0.02] == pytest.approx(0.02, rel=0.25)           # the column rises with the substrate


def test_dca_analysis_writes_tables_and_figures(sweep_dir, tmp_path):
    from sphlab.studies.dca import analyse
    res = analyse(str(sweep_dir), str(tmp_path))
    recs = {(r["measured"]["speed"]): r["measured"]["steady"] for r in json.load(open(sweep_dir / "results.json"))}
    # the steady runs are the cases, the others are listed apart (3 ms leaves the slow run's meniscus unsettled)
    assert {r["speed"]: r["steady"] for r in res["cases"]} == {v: True for v, st in recs.items() if st}
    assert {u["speed"] for u in res["unsteady"]} == {v for v, st in recs.items() if not st}
    fv = {r["measured"]["speed"]: r["measured"]["fvis_wall"] for r in json.load(open(sweep_dir / "results.json"))}
    assert {r["speed"]: r["fvis_wall"] for r in res["cases"]} == {v: fv[v] for v, st in recs.items() if st}
    assert (tmp_path / "theta_vs_ca.png").stat().st_size > 1000
    assert (tmp_path / "dca_analysis.json").exists()
    # each run against its own start: both runs left the one cached quasi-static start, so the fit is the pooled one
    from sphlab.cli import main
    assert main(["dca", str(sweep_dir), "--out", str(tmp_path / "own"), "--reference", "start", "--json"]) == 0
    with open(tmp_path / "own" / "dca_analysis.json") as fh:
        own = json.load(fh)
    (a,), (b,) = res["fits"], own["fits"]
    assert own["reference"] == "start" and "own start" in b["theta_s_method"]
    for k in ("theta_s", "A", "B", "span", "max_dev"):
        assert b[k] == (None if a[k] is None else pytest.approx(a[k], rel=1e-9)), k
    assert (a["A"] is None) == (a["note"] is not None) == (a["speeds"] < 2)    # no fit: the row says why


def test_slip_length_sets_eta_star():
    sc = get_scene("capillary")(preset="tiny", L0=1e-4, slip_length=1e-4, eta=0.04)
    # Eq. 18: eta* = eta L0 / (L0 + 2 Ls) with L0 = 1e-4 m
    assert sc.eta_star == pytest.approx(0.04 * 1e-4 / 3e-4)


def test_similarity_scaling_of_the_calibrated_model():
    sc = get_scene("capillary")(preset="coarse")          # L0 = 2 L0_ref
    assert sc.alphas[0] == pytest.approx(2 * 5.42e-4)
    assert sc.c0 == pytest.approx(sc.p.c0 / np.sqrt(2.0))
    # gamma/(rho c^2 L0) and alpha D/(m c^2) are unchanged by the scaling
    m, m_ref = sc.p.rho0 * sc.p.L0 ** 2, sc.p.rho0 * sc.p.L0_ref ** 2
    assert sc.alphas[0] / (m * sc.c0 ** 2) == pytest.approx(5.42e-4 / (m_ref * sc.p.c0 ** 2))
    paper = get_scene("capillary")(preset="paper")
    assert (paper.c0, paper.alphas, paper.p.dt) == (3.0, (5.42e-4, 5.69e-4), 4.15e-7)


def test_eta_star_zero_drops_interfacial_force():
    sc = get_scene("capillary")(**{**TINY, "relax_time": 0.0}, eta_star=0.0, cache="none")
    solver = sc.build()
    assert "InterfacialViscosity" in [f.name for f in solver.dropped_forces]
    assert "InterfacialViscosity" not in [f.name for f in solver.forces]


def test_cli_run_capillary_json_reports_angles_speed_ca_and_window(tmp_path, capsys):
    from sphlab.cli import main
    sets = [f"{k}={v}" for k, v in {**TINY, "start": "relaxed", "cache": str(tmp_path)}.items()]
    assert main(["run", "capillary", *sum((["--set", a] for a in sets), []), "--no-progress", "--json"]) == 0
    m = json.loads(capsys.readouterr().out.strip().splitlines()[-1])      # the measured values, flat
    for k in ("theta", "theta_left_final", "theta_right_final", "v_t", "Ca", "steady", "window_start",
              "window_end", "n_steady"):
        assert k in m, k
    # the reported angle is the mean of the window's samples (None where the window is not steady), each a
    # contact angle, and both walls' final angles lie within the samples' spread of it (a symmetric meniscus;
    # 3 ms of a barely relaxed start)
    th = np.asarray(m["steady_theta"], float)
    assert th.size == m["n_steady"] and np.all((th > 0) & (th < 180))
    assert m["theta"] == (pytest.approx(th.mean(), rel=1e-12) if m["steady"] else None)
    for side in ("theta_left_final", "theta_right_final"):
        assert abs(m[side] - th.mean()) < max(5.0, 4 * th.std()), (side, m[side], th.mean())
    # Ca is the mean of eta |v| / gamma over the samples, v_t the mean of v: mean |v| >= |mean v|
    ca = np.mean(m["steady_ca"])
    assert ca >= 0.04 * abs(m["v_t"]) / 0.28 * (1 - 1e-12) and ca > 0
    assert m["Ca"] == (pytest.approx(ca, rel=1e-12) if m["steady"] else None)
    assert np.isfinite([m["theta_drift"], m["theta_drift_rate"], m["theta_noise"]]).all()
    # the window starts where the curvature settled, if it did; whether it is steady is the angle's drift
    assert m["theta_noise_k"] == 2.0
    assert m["steady"] == (abs(m["theta_drift"]) <= 1.0 + m["theta_noise_k"] * m["theta_noise"])
    assert m["window_end"] is None or m["window_start"] < m["window_end"] <= m["t_end"]


def test_meniscus_fit_leaves_out_exclude_layers(monkeypatch):
    import sphlab.measure as meas
    seen = []
    real = meas.capillary_contact_angles

    def spy(*args, **kw):
        seen.append(kw["exclude_layers"])
        return real(*args, **kw)
    monkeypatch.setattr(meas, "capillary_contact_angles", spy)
    sc = get_scene("capillary")(**{**TINY, "relax_time": 0.0}, start="relaxed", exclude_layers=1.5, cache="none")
    sc.build()                                       # measures the start's meniscus
    assert seen == [1.5]
    with pytest.raises(ParameterError, match="exclude_layers"):
        get_scene("capillary")(exclude_layers=-1.0)


def test_bad_capillary_parameters():
    cls = get_scene("capillary")
    with pytest.raises(ParameterError, match="speed"):
        cls(speed=-1.0)
    with pytest.raises(ParameterError, match="preset"):
        cls(preset="huge")
    with pytest.raises(ParameterError, match="inner_width"):
        cls(inner_width=2e-4, L0=1e-4)
    with pytest.raises(ParameterError, match="direction"):
        cls(direction="sideways")
    with pytest.raises(ParameterError, match="travel must be > 0"):
        cls(travel=0.0, speed=0.01)
    cls(travel=0.0, speed=0.01, t_end=1e-3)                    # a run of given length with the substrate at rest


def test_a_cache_that_is_a_file_is_refused_and_an_unwritable_one_costs_no_work(tmp_path, monkeypatch):
    """A file as the cache is refused before any work; a cache that cannot be written after the relaxation
    (full disk, read-only) warns and hands back the computed start (it raised and lost it)."""
    import sphlab.io
    cls = get_scene("capillary")
    (tmp_path / "afile").write_text("")
    for bad in (str(tmp_path / "afile"), " "):
        with pytest.raises(ParameterError, match="cache"):
            cls(**TINY, cache=bad)
    sc = cls(**{**TINY, "relax_time": 2e-5}, cache=str(tmp_path / "ro"))

    def refuse(*a, **k):
        raise OSError("read-only file system")
    monkeypatch.setattr(sphlab.io, "save_snapshot", refuse)
    with pytest.warns(UserWarning, match="could not cache"):
        P = sc.relaxed_state()
    assert P.n_fluid > 0 and np.isfinite(P.x).all()


def _case(direction, ca, theta):
    from sphlab.studies.dca import CaseSamples
    return CaseSamples(direction, ca * 0.28 / 0.04, 0.003, 0.04, np.array([ca]), np.array([theta]), theta, ca)


def test_quasi_static_extrapolates_only_an_expected_trend():
    from sphlab.studies.dca import quasi_static
    # advancing angle rising with Ca: extrapolated along log10 Ca to Ca = 1e-6
    th, method = quasi_static([_case("advance", 1e-3, 72.0), _case("advance", 1e-2, 80.0)], "advance")
    assert th == pytest.approx(72.0 - 8.0 * 3.0) and "extrapolated" in method
    # a falling advancing angle is no rate dependence to extrapolate: the slowest run's angle is used
    th, method = quasi_static([_case("advance", 1e-3, 84.0), _case("advance", 1e-2, 77.0)], "advance")
    assert th == 84.0 and "slowest" in method


def _synthetic_law(direction, eta, ratio, A, B, theta_s, rng):
    """Cases whose angles follow Eq. 2 with (A, B) at eta* = ratio * eta (a few Ca per case)."""
    from sphlab.studies.dca import CaseSamples
    out = []
    sign = 1.0 if direction == "advance" else -1.0
    for speed in (1e-4, 1e-3, 1e-2):
        ca = speed * eta / 0.28 * (1 + 0.05 * rng.standard_normal(20))
        th = np.degrees(np.arccos(np.cos(np.radians(theta_s)) - sign * A * ca ** B))
        out.append(CaseSamples(direction, speed, ratio * eta, eta, ca, th, float(th.mean()), float(ca.mean())))
    return out


def test_collapse_figure_at_equal_eta_star_over_eta(tmp_path):
    """Paper Fig. 13: cases at three bulk viscosities with the same eta*/eta are grouped and drawn."""
    from sphlab.studies.dca import collapse_groups, fig_collapse
    rng = np.random.default_rng(2)
    cases = []
    for eta in (0.013, 0.04, 0.185):
        for d in ("advance", "recede"):
            cases += _synthetic_law(d, eta, 0.075, 1.2, 0.5, 70.0 if d == "advance" else 60.0, rng)
    cases += _synthetic_law("advance", 0.04, 0.2, 1.0, 0.5, 70.0, rng)       # a ratio at one eta only
    groups = collapse_groups(cases)
    assert list(groups) == [0.075] and groups[0.075] == [0.013, 0.04, 0.185]
    path = tmp_path / "collapse.png"
    fig, axes = fig_collapse(cases, 0.075, theta_s={"advance": 70.0, "recede": 60.0}, path=str(path))
    assert path.stat().st_size > 10_000
    # the reference fit (eta = 0.04) recovers the law the cases were drawn from
    import re
    line = [ln for ln in axes[0].get_lines() if ln.get_label().startswith("fit at")][0]
    A, B = (float(v) for v in re.search(r"A = ([-\d.e+]+), B = ([-\d.e+]+)", line.get_label()).groups())
    assert A == pytest.approx(1.2, abs=0.005) and B == pytest.approx(0.5, abs=0.0005)   # exact law, 3 digits
    with pytest.raises(ParameterError, match="bulk viscosities"):
        fig_collapse(cases, 0.2)


def test_collapse_figure_against_each_runs_own_start_fits_the_law_whatever_the_starts():
    """Two starts 8° apart whose runs follow one Eq. 2 law from their own static angle: read against each run's
    own start the reference fit recovers (A, B) and every η's points lie on the same Δθ curve."""
    import re
    from sphlab.studies.dca import CaseSamples, fig_collapse
    A, B, cases = 1.2, 0.5, []
    for eta in (0.013, 0.04, 0.185):
        for seed, ts in ((1, 62.0), (2, 70.0)):
            for speed in (0.1, 0.3, 0.7):
                ca = np.full(8, speed * eta / 0.28)
                th = np.degrees(np.arccos(np.cos(np.radians(ts)) - A * ca ** B))
                cases.append(CaseSamples("advance", speed, 0.075 * eta, eta, ca, th, float(th.mean()),
                                         float(ca.mean()), theta_start=ts, start="quasi_static", seed=seed))
    fig, axes = fig_collapse(cases, 0.075, reference="start")
    line = [ln for ln in axes[0].get_lines() if ln.get_label().startswith("fit at")][0]
    a, b = (float(v) for v in re.search(r"A = ([-\d.e+]+), B = ([-\d.e+]+)", line.get_label()).groups())
    assert a == pytest.approx(A, abs=0.005) and b == pytest.approx(B, abs=0.0005)
    assert "own start" in axes[0].get_ylabel() and len(axes[0].containers) == 3     # one mean curve per eta
    import matplotlib.pyplot as plt
    plt.close("all")


def _another_value(cls, base: dict, name: str):
    """A valid value of parameter ``name`` other than the one ``cls(**base)`` has (None if there is none)."""
    prm = cls.param_table()[name]
    have = cls(**base).p[name]
    if prm.choices:
        cands = [c for c in prm.choices if c != have]
    elif prm.kind == "bool":
        cands = [not have]
    elif prm.kind == "str":
        cands = ["none" if have != "none" else "auto"]
    elif prm.kind == "int":
        cands = [have + 1, have - 1]
    else:
        cands = [have * 1.25, have * 0.8, have + 1e-3, have - 1e-3]
    for v in cands:
        if v == have:
            continue
        try:
            cls(**{**base, name: v})
            return v
        except ParameterError:
            continue
    return None


def test_start_state_keys_are_derived_from_every_parameter_they_depend_on():
    """The cached starts' key hashes every parameter declared ``affects="all"`` (relaxed meniscus) or ``"start"``
    (quasi-static step too): changing any of them changes the key, changing a run-only one (speed, t_end, eta*,
    the measurement's settings) changes neither, and a run-only parameter leaves the relaxation's particles and
    forces as they were."""
    from sphlab.kernels import make_kernel
    cls = get_scene("capillary")
    base = {"preset": "tiny", "thermal_speed": 0.1, "pair_core": 0.05}   # thermostat and core on: their ranges act
    ref = cls(**base)
    k = make_kernel("gaussian", ref.p.h_factor * ref.p.L0, 2)
    ref_x, ref_forces = ref.geometry().x, repr(ref.forces(k, relax=True))
    quartic = {**base, "pair_profile": "quartic"}     # the quartic profile's own parameters act under it only
    ref_q = cls(**quartic)
    seen = set()
    for name, prm in cls.param_table().items():
        if name in {param for param, _, _ in cls.named_sets}:    # a named set acts through the values it sets
            continue
        b, r = (quartic, ref_q) if name in wm.PROFILE_PARAMS["quartic"] else (base, ref)
        value = _another_value(cls, b, name)
        assert value is not None, name
        sc = cls(**{**b, name: value})
        seen.add(prm.affects)
        relaxed, start = sc.state_key() != r.state_key(), sc.state_key("start") != r.state_key("start")
        assert (relaxed, start) == {"all": (True, True), "start": (False, True), "run": (False, False)}[prm.affects], \
            (name, value)
        if prm.affects == "run":
            assert np.array_equal(sc.geometry().x, ref_x) and repr(sc.forces(k, relax=True)) == ref_forces, name
    assert seen == {"all", "start", "run"}
    assert cls(**base, t_end=0.01).state_key() == ref.state_key()                    # the run's duration
    assert cls(**base, L0=8e-5).state_key() != ref.state_key()                       # its resolution
    # without a thermostat and a core (and under the spline profile) their settings do not enter: the states
    # relaxed without them keep their key
    plain = cls(preset="tiny")
    for name, value in (("thermostat_rate", 2e5), ("thermostat_range", 3.0), ("pair_core_range", 2.0),
                        ("pair_range", 2.0), ("pair_zero", 0.4)):
        assert cls(preset="tiny", **{name: value}).state_key() == plain.state_key(), name


def test_a_cached_state_is_made_once_when_two_workers_need_it_at_once(tmp_path):
    """Two workers asking for the same cached start at the same time: one makes it, the other waits for its file and
    reads it (the lock is per file: another state is not held up)."""
    import threading
    import time

    from sphlab.studies.capillary_protocol import state_lock
    from sphlab.tools.bench.cases import block_solver
    sc = get_scene("capillary")(preset="tiny", cache=str(tmp_path))
    made = []

    def make():
        made.append(threading.get_ident())
        time.sleep(0.5)                                  # long enough for the other worker to be waiting
        return block_solver(n_side=4, backend="numpy"), {"made": len(made)}

    out = []
    workers = [threading.Thread(target=lambda: out.append(sc._cached_state("s.npz", {}, make))) for _ in range(2)]
    for w in workers:
        w.start()
    time.sleep(0.1)
    t0 = time.perf_counter()
    with state_lock(str(tmp_path / "other.npz")):          # another state's lock is free meanwhile
        waited = time.perf_counter() - t0
    for w in workers:
        w.join(timeout=60)
    assert len(made) == 1 and len(out) == 2 and waited < 0.4
    assert [meta["made"] for _, meta in out] == [1, 1]
    np.testing.assert_array_equal(out[0][0].x, out[1][0].x)


def test_wetting_model_is_the_values_it_sets():
    """``wetting_model`` selects the same named set as in the drop scenes; the tube it builds, and its cached starts'
    keys, are those of the values written out, and an explicit value wins."""
    cls = get_scene("capillary")
    named = cls(preset="tiny", wetting_model="thermal", pair_core=0.1, pair_D=0.002, pair_D_wall=0.0026)
    explicit = cls(preset="tiny", c0=20.0, pair_D=0.002, pair_core=0.1, pair_D_wall=0.0026, wall_spacing=0.51,
                   wall_model="smooth", thermal_speed=0.5)
    for k, v in wm.MODELS["thermal"].items():
        if k in named.p and k != "pair_D":
            assert named.p[k] == v, k
    assert named.p.pair_D == 0.002
    assert (named.state_key(), named.state_key("start")) == (explicit.state_key(), explicit.state_key("start"))
    assert cls(preset="tiny").state_key("start") == cls(preset="tiny", wetting_model="standard").state_key("start")
    assert named.alphas[1] == pytest.approx(explicit.p.alpha2 * 1.3 * named.scale, rel=1e-14)
    with pytest.raises(ParameterError, match="pair_D_wall.*pair_D > 0"):     # refused as the tube is made
        cls(preset="tiny", pair_D=0.0, pair_D_wall=0.0026)


def test_av_from_eta_gives_the_liquid_the_bulk_viscosity():
    """alpha = 16 eta/(rho0 h c): the switched AV's shear viscosity rho0 alpha h c/16 is eta (Fig. 13 needs three etas).

    The factor itself is measured by Kolmogorov flow (tests/test_kolmogorov.py).
    """
    from sphlab.forces import ArtificialViscosity
    from sphlab.kernels import make_kernel
    cls = get_scene("capillary")
    for eta in (0.013, 0.04, 0.185):
        sc = cls(preset="tiny", av_from_eta=True, eta=eta)
        h = sc.p.h_factor * sc.p.L0
        assert sc.p.rho0 * sc.av_alpha * h * sc.c0 / 16.0 == pytest.approx(eta, rel=1e-12)
        av = [f for f in sc.forces(make_kernel("gaussian", h, 2)) if isinstance(f, ArtificialViscosity)]
        assert av[0].alpha == pytest.approx(sc.av_alpha)
    # the relaxed start depends on eta only when eta sets the AV
    assert cls(preset="tiny", eta=0.013).state_key() == cls(preset="tiny", eta=0.185).state_key()
    assert (cls(preset="tiny", eta=0.013, av_from_eta=True).state_key()
            != cls(preset="tiny", eta=0.185, av_from_eta=True).state_key())
    assert cls(preset="tiny").av_alpha == 1.0
    # the bulk viscosity the liquid has: eta itself with av_from_eta, the AV's rho0 alpha h c/16 without
    assert cls(preset="tiny", av_from_eta=True, eta=0.04).eta_model == pytest.approx(0.04, rel=1e-12)
    sc = cls(preset="tiny")
    assert sc.eta_model == pytest.approx(sc.p.rho0 * sc.p.h_factor * sc.p.L0 * sc.c0 / 16.0, rel=1e-12)


def test_quasi_static_averages_runs_at_one_speed():
    """Two eta* at the slowest speed are one point (not a line to extrapolate along)."""
    from sphlab.studies.dca import CaseSamples, quasi_static
    mk = lambda es, speed, ca, th: CaseSamples("advance", speed, es, 0.04, np.array([ca]), np.array([th]), th, ca)  # noqa: E731
    cases = [mk(0.0, 2e-4, 1.3746e-4, 84.082), mk(0.003, 2e-4, 1.3745e-4, 84.081), mk(0.0, 2e-3, 3.4e-4, 77.0)]
    th, method = quasi_static(cases, "advance")
    assert th == pytest.approx(84.0815) and "2 runs" in method


def test_load_records_merges_sweeps_run_into_one_directory(tmp_path):
    """A second sweep into the same directory (e.g. more eta* values) rewrites results.json with its own
    grid; the analysis still sees every finished case file."""
    from sphlab.studies.dca import load_records
    (tmp_path / "cases").mkdir()
    a = {"id": "a", "scene": "capillary", "status": "ok"}
    b = {"id": "b", "scene": "capillary", "status": "ok"}
    (tmp_path / "results.json").write_text(json.dumps([b]))
    for r in (a, b):
        (tmp_path / "cases" / f"{r['id']}.json").write_text(json.dumps(r))
    (tmp_path / "cases" / "partial.json").write_text("{")            # being written: skipped
    assert sorted(r["id"] for r in load_records(str(tmp_path))) == ["a", "b"]
    # the table holds an older record of b (it failed then); its case file, written when it finished, wins
    (tmp_path / "results.json").write_text(json.dumps([{**b, "status": "error"}]))
    assert {r["id"]: r["status"] for r in load_records(str(tmp_path))} == {"a": "ok", "b": "ok"}
    with pytest.raises(ParameterError, match="no sweep results"):
        load_records(str(tmp_path / "nothing"))


def test_power_law_takes_theta_s_from_its_own_bulk_viscosity():
    """With av_from_eta the relaxed meniscus depends on eta: each eta's fit uses its own slow run."""
    from sphlab.studies.dca import CaseSamples, power_law
    spread = np.linspace(0.9, 1.1, 5)
    mk = lambda eta, speed, th: CaseSamples("advance", speed, 0.075 * eta, eta, spread * speed * eta / 0.28,  # noqa: E731
                                            th + spread - 1.0, th, speed * eta / 0.28)
    cases = [mk(0.013, 1e-4, 71.4), mk(0.013, 2e-2, 80.3), mk(0.185, 1e-4, 78.2), mk(0.185, 2e-2, 83.0)]
    _, ts_low, _ = power_law(cases, "advance", 0.075 * 0.013)
    _, ts_high, _ = power_law(cases, "advance", 0.075 * 0.185)
    assert (ts_low, ts_high) == (71.4, 78.2)


def test_eta_star_is_applied_with_its_slip_length_at_L0_ref():
    """Eq. 19's wall friction is ~2 eta*/L0 per unit area; Eq. 18's slip length is what stays put."""
    from sphlab.forces.interfacial_viscosity import InterfacialViscosity, eta_star_to_slip, slip_to_eta_star
    cls = get_scene("capillary")
    # the eta* the user sets is the one that runs, unless the rescaling is asked for by name
    assert cls(preset="coarse", eta_star=0.003).eta_star_applied == 0.003
    coarse = cls(preset="coarse", eta_star=0.003, eta_star_scaling="slip_length")   # L0 = 2 L0_ref
    Ls = eta_star_to_slip(0.04, 0.003, 2.5e-5)                      # 154 um at Table 1's L0
    assert coarse.eta_star == 0.003
    assert coarse.eta_star_applied == pytest.approx(slip_to_eta_star(0.04, 5e-5, Ls))
    assert 0.0055 < coarse.eta_star_applied < 0.006                  # ~ 2 x 0.003 (Ls >> L0)
    k = coarse._kernel()
    (f,) = [f for f in coarse.forces(k) if isinstance(f, InterfacialViscosity)]
    assert f.eta_star == coarse.eta_star_applied
    # at the reference spacing or with an explicit slip length nothing is rescaled; similarity alone does not
    rescaled = {"eta_star_scaling": "slip_length"}
    assert cls(preset="model", eta_star=0.003, **rescaled).eta_star_applied == 0.003
    assert cls(preset="paper", **rescaled).eta_star_applied == 0.003
    assert cls(preset="coarse", eta_star=0.003, similarity=True).eta_star_applied == 0.003
    s = cls(preset="coarse", slip_length=Ls, **rescaled)
    assert s.eta_star_applied == s.eta_star == pytest.approx(slip_to_eta_star(0.04, 5e-5, Ls))
    # eta* >= eta has no slip length: the same 2 eta*/L0, i.e. scaled by L0/L0_ref
    assert cls(preset="coarse", eta_star=0.1, **rescaled).eta_star_applied == pytest.approx(0.2)
    assert cls(preset="coarse", eta_star=0.0, **rescaled).eta_star_applied == 0.0
    with pytest.raises(ParameterError, match="eta_star_scaling"):
        cls(preset="coarse", eta_star_scaling="similar")
    # the record says both
    m = cls(preset="coarse", eta_star=0.003, **rescaled)
    assert {"eta_star", "eta_star_applied"} <= {q.key for q in m.quantities}


def test_rest_angle_is_the_mean_over_the_rest_samples():
    assert rest_angle([[0.0, 70.0, 72.0], [1.0, 70.0, 72.0]]) == (71.0, 0.0, 2)          # a pinned line
    th, sd, n = rest_angle([[0.0, 60.0, None], [1.0, float("nan"), 80.0], [2.0, 70.0, 70.0]])
    assert (th, n) == (pytest.approx(70.0), 3) and sd == pytest.approx(10.0)             # a wall without a fit
    th, sd, n = rest_angle([[0.0, None, None], [1.0, 75.0, 77.0]])
    assert (th, n) == (76.0, 1) and np.isnan(sd)
    th, sd, n = rest_angle([[0.0, None, float("nan")]])
    assert np.isnan(th) and n == 0


def test_start_angle_without_a_window_is_the_final_state(tmp_path):
    cls = get_scene("capillary")
    sc = cls(preset="tiny", relax_time=0.003, cache=str(tmp_path), qs_travel=1.0, qs_rest=0.002, qs_window=0.0)
    sc.build()
    assert sc.theta_start_samples == 1 and sc.theta_start == sc.theta_start_end
    # the window is part of the start's key: another window is another cached start, the relaxed state is shared
    other = cls(preset="tiny", relax_time=0.003, cache=str(tmp_path), qs_travel=1.0, qs_rest=0.002)
    assert other.state_key("start") != sc.state_key("start") and other.state_key() == sc.state_key()


def test_quasi_static_start_is_a_static_meniscus_past_a_step(tmp_path):
    cls = get_scene("capillary")
    base = {"preset": "tiny", "relax_time": 0.003, "cache": str(tmp_path), "qs_travel": 1.0, "qs_rest": 0.002}
    relaxed = cls(**base, start="relaxed").relaxed_state()
    sub = lambda P: P.x[P.fields["tag"] == 2, 1].mean()              # noqa: E731  (substrate tag)
    for direction, sign in (("recede", -1.0), ("advance", 1.0)):
        sc = cls(**base, direction=direction)
        P = sc.start_state()
        L0 = sc.p.L0
        assert sub(P) - sub(relaxed) == pytest.approx(sign * L0, rel=1e-6)   # moved by qs_travel L0, then stopped
        assert np.all(P.v == 0.0)
        assert len(list(tmp_path.glob(f"static_{direction}_*.npz"))) == 1
        again = cls(**base, direction=direction).start_state()              # from the cache
        assert np.array_equal(again.x, P.x)
        s = sc.build()
        assert 0.0 < sc.theta_start < 180.0
        assert np.array_equal(s.particles.x[:s.n_fluid], P.x[:s.n_fluid])
        # the start's angle: the mean over the rest's undamped half (sampled every sample_dt), not one snapshot
        window = sc.p.qs_window * sc.p.qs_rest
        assert sc.theta_start_samples >= int(window / sc.p.sample_dt)
        rows = sc._rest_angles
        assert rows[-1][0] >= rows[0][0] + window - 1.5 * sc.p.sample_dt
        assert sc.theta_start == pytest.approx(rest_angle(rows)[0], abs=1e-12)
        m = sc.meniscus(s)
        assert sc.theta_start_end == pytest.approx(np.nanmean([m["left"], m["right"]]), abs=1e-9)
        cached = cls(**base, direction=direction)
        cached.build()
        assert cached.theta_start == sc.theta_start and cached.theta_start_sd == sc.theta_start_sd
    # every eta* of a sweep shares the start: F_vis is off during the step
    a = cls(**base, direction="recede", eta_star=0.0).start_state()
    b = cls(**base, direction="recede", eta_star=0.009).start_state()
    assert np.array_equal(a.x, b.x)


def test_quasi_static_angle_is_the_static_start_when_every_run_has_one():
    from sphlab.studies.dca import CaseSamples, fit_table, quasi_static
    mk = lambda speed, th, ts, start="quasi_static": CaseSamples(  # noqa: E731
        "recede", speed, 0.003, 0.04, np.array([speed * 0.04 / 0.28] * 3), np.array([th - 0.5, th, th + 0.5]),
        th, speed * 0.04 / 0.28, ts, start)
    cases = [mk(2e-4, 70.0, 71.4), mk(2e-3, 66.0, 71.4), mk(2e-2, 60.0, 71.4)]
    th, method = quasi_static(cases, "recede")
    assert th == pytest.approx(71.4) and "quasi-static step" in method
    # one run from the relaxed meniscus: back to the slowest-run rule
    th, method = quasi_static(cases[:2] + [mk(2e-2, 60.0, float("nan"), "relaxed")], "recede")
    assert th == 70.0 and "slowest" in method
    (row,) = fit_table(cases)
    assert row["span"] == pytest.approx(-10.0) and row["max_dev"] == pytest.approx(11.4)
    assert row["speeds"] == 3 and row["B"] is not None


@pytest.mark.parametrize("eta_star", [0.003, 0.0])
def test_wall_shear_is_eq19_on_each_wall(tmp_path, eta_star):
    """The F_vis diagnostic sums Eq. 19 over each wall's pairs: checked against a brute-force pair loop
    (without F_vis: zero force, and the same pairs' slip)."""
    # at the tiny preset's default wall spacing (0.76 L0) the first liquid layer sits 1.1 L0 from the wall particles,
    # beyond F_vis's r <= L0 (0-2 pairs a wall); at 0.6 L0 it sits at 0.92 L0 (as at the coarse preset): ~20 pairs
    sc = get_scene("capillary")(**{**TINY, "t_end": 5e-4, "speed": 0.02, "cache": str(tmp_path),
                                   "eta_star": eta_star, "wall_spacing": 0.6})
    s = sc.build()
    s.run(t_end=s.t + 5e-4)
    s.derivatives()                                   # the diagnostic reads the last evaluation: make it now
    got = sc.wall_shear(s)
    P, nf = s.particles, s.n_fluid
    L0, es = sc.p.L0, sc.eta_star_applied
    xs, vs, ns = P.x[nf:], P.v[nf:], P.fields["normal"][nf:]
    w = np.sqrt(P.m[nf:] / sc.p.rho0) / L0            # contact area of each solid, S_j = s_j (2D)
    want = {"left": 0.0, "right": 0.0}
    drag = {"left": 0.0, "right": 0.0}
    top = {"left": -np.inf, "right": -np.inf}
    per = {"left": [], "right": []}
    slip = {"left": [0.0, 0.0], "right": [0.0, 0.0]}
    for i in range(nf):
        r = np.linalg.norm(xs - P.x[i], axis=1)
        for j in np.flatnonzero(r <= L0 * (1 + 1e-9)):
            side = "left" if ns[j, 0] > 0.5 else "right" if ns[j, 0] < -0.5 else None
            if side is None:
                continue
            dv = P.v[i] - vs[j]
            dvt = dv - (dv @ ns[j]) * ns[j]
            fy = -w[j] * L0 * es / (0.5 * L0) * dvt[1]
            want[side] += fy
            drag[side] += w[j] * L0 * es / (0.5 * L0)
            slip[side][0] += w[j] * dvt[1]
            slip[side][1] += w[j]
            per[side].append((P.x[i, 1], fy))
            top[side] = max(top[side], P.x[i, 1])
    for side in ("left", "right"):
        assert len(per[side]) >= 10, side
        assert got[side] == pytest.approx(want[side], rel=1e-9, abs=1e-15)
        band = sum(f for y, f in per[side] if y >= top[side] - sc.p.shear_band * L0)
        assert got[side + "_cl"] == pytest.approx(band, rel=1e-9, abs=1e-15)
        assert got[side + "_drag"] == pytest.approx(drag[side], rel=1e-12)
        assert got[side + "_slip"] == pytest.approx(slip[side][0] / slip[side][1], rel=1e-9)
    # the liquid moves up past still walls: it slides up, and the drag on it points down
    assert got["left_slip"] > 0 and got["right_slip"] > 0
    if eta_star > 0:
        assert got["left"] < 0 and got["right"] < 0
    else:
        assert got["left"] == got["right"] == got["left_drag"] == 0.0


def test_wall_shear_recorded_and_zero_without_fvis(sweep_dir, tmp_path):
    recs = json.load(open(sweep_dir / "results.json"))
    fast = next(r["measured"] for r in recs if r["params"]["speed"] == 0.02)
    assert fast["fvis_wall"] < 0 and fast["fvis_contact"] <= 0        # resists the motion
    assert abs(fast["fvis_contact"]) <= abs(fast["fvis_wall"]) + 1e-15
    assert len(fast["series_fvis_wall"]) == fast["samples"]
    # the wall layer slides along the motion (drag-weighted mean slip speed)
    assert fast["fvis_slip"] > 0
    assert fast["fvis_slip"] == pytest.approx(-fast["fvis_wall"] / fast["fvis_drag"], rel=1e-12)
    th, ts = fast["theta"], fast["theta_start"]
    assert fast["young_imbalance"] == pytest.approx(0.28 * (np.cos(np.radians(ts)) - np.cos(np.radians(th))))
    assert fast["wall_slip"] > 0
    m = get_scene("capillary")(**{**TINY, "t_end": 1e-3, "eta_star": 0.0, "cache": str(tmp_path)}).run().measured
    assert m["fvis_wall"] == 0.0 and m["fvis_contact"] == 0.0 and m["fvis_drag"] == 0.0
    assert np.isfinite(m["wall_slip"])                                # the slip is measured without F_vis too


def test_force_balance_pairs_each_case_with_its_eta_star_zero_run(tmp_path):
    from sphlab.studies.dca import CaseSamples, fig_force_balance, force_balance

    def case(es, shear, speed=0.02, direction="recede"):
        return CaseSamples(direction, speed, es, 0.04, np.array([1e-3]), np.array([70.0]), 70.0, 1e-3,
                           79.0, "quasi_static", True, shear)
    z = {"fvis_wall": 0.0, "fvis_contact": 0.0, "young_imbalance": 0.002}
    a = {"fvis_wall": -0.01, "fvis_contact": -0.004, "young_imbalance": 0.032, "fvis_slip": 0.015}
    rows = force_balance([case(0.0, z), case(0.03, a), case(0.03, a, speed=0.005),   # no partner at 5 mm/s
                          case(0.009, None)])                                         # an old record
    assert len(rows) == 1
    r = rows[0]
    assert (r["eta_star"], r["fvis_wall"], r["fvis_slip"]) == (0.03, -0.01, 0.015)
    assert r["d_young"] == pytest.approx(0.030) and r["ratio"] == pytest.approx(3.0)
    fig_force_balance(rows, str(tmp_path / "fb.png"))
    assert (tmp_path / "fb.png").stat().st_size > 1000


def test_ab_figure_without_fvis_fits_draws_quietly(tmp_path):
    import warnings
    from sphlab.studies.dca import fig_ab_vs_eta_star
    rows = [{"direction": "recede", "eta_star": 0.0, "A": 0.02, "A_err": 0.01, "B": 0.1, "B_err": 0.05}]
    with warnings.catch_warnings():
        warnings.simplefilter("error")                       # matplotlib's "no artists with labels" warning
        fig_ab_vs_eta_star(rows, str(tmp_path / "ab.png"))
    assert (tmp_path / "ab.png").stat().st_size > 1000


def test_power_law_per_case_is_not_flattened_by_the_noise_of_slow_runs():
    """Many slow-run samples whose |θ − θs| is noise pull a per-sample B towards 0; the per-run fit (one mean point
    a run) recovers the B the run means follow."""
    from sphlab.studies.dca import CaseSamples, fit_table, power_law
    rng = np.random.default_rng(3)
    theta_s, A, B = 80.0, 2.0, 0.5
    cases = []
    for speed, ca in ((2e-4, 1e-5), (1e-3, 1e-4), (5e-3, 1e-3), (2e-2, 1e-2), (1e-1, 1e-1)):
        th_mean = float(np.degrees(np.arccos(np.cos(np.radians(theta_s)) - A * ca ** B)))
        n = 400 if speed < 5e-3 else 40                     # slow runs: long windows, many samples
        th = th_mean + rng.normal(0.0, 2.0, n)              # 2° of angle noise
        cases.append(CaseSamples("advance", speed, 0.003, 0.04, np.full(n, ca), th, th_mean, ca,
                                 theta_start=theta_s, start="quasi_static"))
    per_sample, _, _ = power_law(cases, "advance", 0.003, theta_s=theta_s)
    per_case, _, _ = power_law(cases, "advance", 0.003, theta_s=theta_s, per="case")
    assert per_case.B == pytest.approx(B, abs=0.02) and per_case.n == 5
    assert per_sample.B < 0.8 * B                            # the noise floor flattens it
    (row,) = fit_table(cases)
    assert row["B_case"] == pytest.approx(per_case.B) and row["n_case"] == 5 and row["B"] == pytest.approx(per_sample.B)
    with pytest.raises(ParameterError, match="per"):
        power_law(cases, "advance", 0.003, per="run")


def test_power_law_against_each_runs_own_start_recovers_a_b_across_realizations():
    """Three realizations of the static start sit at 76, 80 and 88°, and each run follows Eq. 2 about its own start:
    ``reference="start"`` recovers A and B exactly; one pooled θs fits the starts' spread as rate dependence."""
    from sphlab.studies.dca import CaseSamples, fit_table, power_law
    A, B = 1.5, 0.5
    cases = []
    for start in (76.0, 80.0, 88.0):
        for speed, ca in ((2e-2, 3e-3), (1e-1, 1.4e-2), (3e-1, 4.2e-2)):
            th = float(np.degrees(np.arccos(np.cos(np.radians(start)) - A * ca ** B)))
            cases.append(CaseSamples("advance", speed, 0.003, 0.04, np.full(5, ca), np.full(5, th), th, ca,
                                     theta_start=start, start="quasi_static"))
    own, ts, method = power_law(cases, "advance", 0.003, per="case", reference="start")
    assert own.A == pytest.approx(A, rel=1e-9) and own.B == pytest.approx(B, rel=1e-9) and own.n == 9
    assert ts == pytest.approx(np.mean([76.0, 80.0, 88.0])) and "own start" in method
    pooled, _, _ = power_law(cases, "advance", 0.003, per="case")
    assert abs(pooled.B - B) > 0.05 or pooled.r2 < 0.9
    (row,) = fit_table(cases, reference="start")
    assert row["B_case"] == pytest.approx(B, rel=1e-9) and row["B"] == pytest.approx(B, rel=1e-9)
    assert row["runs"] == 9 and row["span"] > 0 and row["max_dev"] > 0
    with pytest.raises(ParameterError, match="not both"):
        power_law(cases, "advance", 0.003, theta_s=80.0, reference="start")
    relaxed = [CaseSamples("advance", 0.02, 0.003, 0.04, np.full(5, 3e-3), np.full(5, 80.0), 80.0, 3e-3)] * 3
    with pytest.raises(ParameterError, match="quasi-static start"):
        power_law(relaxed, "advance", 0.003, reference="start")
    with pytest.raises(ParameterError, match="2 speeds or more, got 1"):     # one speed: no rate dependence
        power_law(relaxed, "advance", 0.003, theta_s=70.0)
    with pytest.raises(ParameterError, match="reference"):
        fit_table(cases, reference="own")
    # the density figure fits and draws the samples against the same references
    from sphlab.studies.dca import fig_power_law_density
    fig, ax = fig_power_law_density(cases, "advance", 0.003, reference="start")
    assert "own starts" in ax.get_title() and f"B = {B:.3f}" in ax.get_legend().get_texts()[0].get_text()


def test_ramp_accelerates_the_substrate_and_keeps_its_travel(tmp_path):
    cls = get_scene("capillary")
    base = {**TINY, "cache": str(tmp_path), "start": "relaxed", "speed": 0.1, "t_end": 0.003, "sample_dt": 1e-4}
    travel = cls(**base).p.travel
    sc = cls(**base, ramp=1e-3)
    assert sc.t_stop == pytest.approx(travel / 0.1 + 0.5e-3, rel=1e-12)     # a linear ramp covers v t_ramp / 2
    v = sc.velocity
    assert v(0.0)[1] == 0.0 and v(0.25e-3)[1] == pytest.approx(0.025) and v(2e-3)[1] == pytest.approx(0.1)
    P0 = sc.start_state()
    y0 = P0.x[P0.fields["tag"] == 2, 1].mean()
    rec = sc.run().measured
    d = sc._series.data
    t, y = np.asarray(d["t"]), np.asarray(d["substrate"]) - y0
    assert y[-1] == pytest.approx(travel, rel=1e-9)                        # the whole travel, then at rest
    early = (t > 0) & (t <= 1e-3)
    assert y[early] == pytest.approx(0.5 * 0.1 / 1e-3 * t[early] ** 2, rel=1e-6, abs=1e-12)
    assert rec["window_start"] is None or rec["window_start"] >= 1e-3     # no steady sample inside the ramp
    assert min(rec["steady_t"]) >= 1e-3
    with pytest.raises(ParameterError, match="ramp"):
        cls(**base, ramp=0.01)                                             # longer than 2 travel / speed


def test_fig6_benchmark_cases_cover_the_ramp_and_sample_fast_runs_finely(load_benchmark):
    mod = load_benchmark("fig6_capillary")
    base = {"preset": "coarse", "ramp": 5e-4}
    cases = {c["speed"]: c for c in mod.fig6_cases([2e-4, 0.3, 0.7], [0.003], ["advance"], base, 0.06, 40)}
    assert cases[2e-4]["t_end"] == 0.06 and "sample_dt" not in cases[2e-4]          # capped; default sampling
    assert cases[0.7]["t_end"] == pytest.approx(1.2e-3 / 0.7 + 2.5e-4, rel=1e-12)   # travel + half the ramp
    assert cases[0.7]["sample_dt"] == pytest.approx(cases[0.7]["t_end"] / 40, rel=1e-12)
    old = mod.fig6_cases([0.3], [0.0], ["recede"], {"preset": "coarse"}, 0.06)        # no ramp: as before
    assert old == [{"speed": 0.3, "eta_star": 0.0, "direction": "recede", "t_end": 1.2e-3 / 0.3}]
    seeded = mod.fig6_cases([0.3], [0.0], ["recede"], {"preset": "coarse"}, 0.06, seeds=[1, 2])
    assert [c["seed"] for c in seeded] == [1, 2] and all(c["t_end"] == old[0]["t_end"] for c in seeded)


def test_wall_spacing_benchmark_pairs_cases_and_table(load_benchmark):
    """benchmarks/wall_spacing.py: each (spacing, alpha2, seed) gets an advancing and a receding probe and the
    receding dip run; the table takes the starts' angles from the probes and θ − θs from the dip run."""
    mod = load_benchmark("wall_spacing")
    assert mod.parse_pairs("0.74:5.3e-4, 0.76:5.69e-4") == [(0.74, 5.3e-4), (0.76, 5.69e-4)]
    for bad in ("0.74", "0.74:x", "0.74:1:2", "", "0:5e-4", "nan:5e-4", "0.74:-1e-4", "0.74:5e-4,0.74:5e-4"):
        with pytest.raises(SystemExit, match="--pairs"):
            mod.parse_pairs(bad)
    cases = mod.cases([(0.74, 5.3e-4)], [1, 2], 0.02)
    assert len(cases) == 6 and {c["seed"] for c in cases} == {1, 2}
    assert [c["direction"] for c in cases[:3]] == ["advance", "recede", "recede"] and cases[2]["speed"] == 0.02
    for c in cases:
        get_scene("capillary")(**c)                                    # every case is a valid scene
    m = {0: (81.0, 80.5), 1: (73.0, 72.0), 2: (73.0, 58.0)}
    recs = [{"status": "ok", "params": c, "measured": {"theta_start": m[i % 3][0], "theta": m[i % 3][1]}}
            for i, c in enumerate(cases[:3])]
    recs.append({"status": "failed", "params": cases[3], "error": "RuntimeError: x"})
    recs.append({"status": "ok", "params": cases[4], "measured": {"theta_start": None}})
    rows = mod.table(recs)
    assert rows[0] == {"wall_spacing": 0.74, "alpha2": 5.3e-4, "seed": 1, "theta_advance": 81.0,
                       "theta_recede": 73.0, "dip": -15.0, "hysteresis": 8.0}
    assert rows[1]["errors"] == ["RuntimeError: x", "no angle measured"] and "hysteresis" not in rows[1]
    # a dip run at any speed but the probes' is read as the dip, never as a start's angle
    fast = mod.cases([(0.74, 5.3e-4)], [1], 0.3)
    rows = mod.table([{"status": "ok", "params": c, "measured": {"theta_start": 80.0 - 5 * i, "theta": 70.0}}
                      for i, c in enumerate(fast)])
    assert (rows[0]["theta_advance"], rows[0]["theta_recede"], rows[0]["dip"]) == (80.0, 75.0, 70.0 - 70.0)
    for argv, what in ((["--pairs", "0.74:5.3e-4", "--set", "seed=3"], "--seeds"),
                       (["--pairs", "0.74:5.3e-4", "--set", "alpha2=1e-4"], "--pairs"),
                       (["--pairs", "0.74:5.3e-4", "--dip", "0.7"], "--dip")):
        with pytest.raises(SystemExit, match=what):
            mod.main(argv)


def test_theta_ca_figure_against_each_runs_own_start_draws_the_mean_over_starts():
    """Three starts at 76, 80 and 88° that each rise by 2, 4 and 6° at a speed: the figure's points are those
    rises (mean and standard error over starts), not the starts' spread."""
    from sphlab.studies.dca import CaseSamples, fig_theta_vs_ca
    cases = []
    for start, extra in ((76.0, -1.0), (80.0, 0.0), (88.0, 1.0)):
        for speed, ca, rise in ((2e-2, 3e-3, 2.0), (1e-1, 1.4e-2, 4.0), (3e-1, 4.2e-2, 6.0)):
            th = start + rise + extra
            cases.append(CaseSamples("advance", speed, 0.003, 0.04, np.full(5, ca), np.full(5, th), th, ca,
                                     theta_start=start, start="quasi_static"))
    fig, ax = fig_theta_vs_ca(cases, reference="start")
    (bars,) = ax.containers                                            # one errorbar: advance, η* = 0.003
    line = bars.lines[0]
    assert line.get_ydata() == pytest.approx([2.0, 4.0, 6.0], abs=1e-12)
    assert line.get_xdata() == pytest.approx([3e-3, 1.4e-2, 4.2e-2], rel=1e-12)
    (seg,) = bars.lines[2]                                             # the error bars: the starts' standard error
    assert [0.5 * (s[1, 1] - s[0, 1]) for s in seg.get_segments()] == pytest.approx([1 / np.sqrt(3)] * 3)
    assert "own start" in ax.get_ylabel() and "mean of 3 starts" in ax.get_legend().get_texts()[-1].get_text()
    # the label counts the starts, not runs per speed: a fourth start with one speed only
    extra = CaseSamples("advance", 2e-2, 0.003, 0.04, np.full(5, 3e-3), np.full(5, 72.0), 72.0, 3e-3,
                        theta_start=70.0, start="quasi_static")
    fig4, ax4 = fig_theta_vs_ca(cases + [extra], reference="start")
    assert "mean of 3-4 starts" in ax4.get_legend().get_texts()[-1].get_text()
    fig, ax = fig_theta_vs_ca(cases)                                     # pooled: the angles themselves
    assert max(max(ln.get_ydata()) for ln in ax.get_lines()) == pytest.approx(95.0)
    # a sample at Ca = 1e-9 (the contact line caught at rest) does not stretch the axis beyond the runs' means
    still = CaseSamples("advance", 2e-2, 0.003, 0.04, np.r_[np.full(4, 3e-3), 1e-9], np.full(5, 80.0), 80.0, 3e-3,
                        theta_start=78.0, start="quasi_static")
    fig5, ax5 = fig_theta_vs_ca(cases + [still])
    assert ax5.get_xlim() == pytest.approx((3e-4, 4.2e-2 * 3.0))
    with pytest.raises(ParameterError, match="reference"):
        fig_theta_vs_ca(cases, reference="own")
    import matplotlib.pyplot as plt
    plt.close("all")


def test_fit_table_errors_from_resampling_the_starts():
    """Four starts that all follow one law give no start-to-start spread; four that follow different B give a
    spread of B of the order of their differences, far above the fit's own standard error."""
    from sphlab.studies.dca import CaseSamples, fit_table

    def runs(laws):
        out = []
        for start, (A, B) in zip((76.0, 80.0, 84.0, 88.0), laws):
            for speed, ca in ((2e-2, 3e-3), (1e-1, 1.4e-2), (3e-1, 4.2e-2), (7e-1, 0.11)):
                th = float(np.degrees(np.arccos(np.cos(np.radians(start)) - A * ca ** B)))
                out.append(CaseSamples("advance", speed, 0.003, 0.04, np.full(5, ca), np.full(5, th), th, ca,
                                       theta_start=start, start="quasi_static"))
        return out

    (same,) = fit_table(runs([(1.5, 0.5)] * 4), reference="start")
    assert same["starts"] == 4 and same["B_case"] == pytest.approx(0.5, rel=1e-9)
    assert same["B_case_start_err"] == pytest.approx(0.0, abs=1e-9) and same["B_start_err"] == pytest.approx(0.0, abs=1e-9)
    (mixed,) = fit_table(runs([(1.5, 0.2), (1.5, 0.4), (1.5, 0.6), (1.5, 0.8)]), reference="start")
    assert 0.05 < mixed["B_case_start_err"] < 0.3
    (again,) = fit_table(runs([(1.5, 0.2), (1.5, 0.4), (1.5, 0.6), (1.5, 0.8)]), reference="start")
    assert again["B_case_start_err"] == mixed["B_case_start_err"]                 # seeded: reproducible
    # the acceptance figures per start: span slowest -> fastest, the ensemble's largest deviation, runs > 4 deg
    rise = lambda start, ca: float(np.degrees(np.arccos(np.cos(np.radians(start)) - 1.5 * ca ** 0.5))) - start  # noqa: E731
    assert same["span_starts"] == pytest.approx([rise(s0, 0.11) - rise(s0, 3e-3) for s0 in (76.0, 80.0, 84.0, 88.0)],
                                                rel=1e-9)
    assert same["max_dev_mean"] == pytest.approx(np.mean([rise(s0, 0.11) for s0 in (76.0, 80.0, 84.0, 88.0)]),
                                                 rel=1e-9)
    assert same["runs_beyond_4"] == sum(rise(s0, ca) > 4.0 for s0 in (76.0, 80.0, 84.0, 88.0)
                                        for ca in (3e-3, 1.4e-2, 4.2e-2, 0.11))
    (pooled,) = fit_table(runs([(1.5, 0.5)] * 4))
    assert "starts" not in pooled and "span_starts" not in pooled
    from sphlab.studies.dca import fig_ab_vs_eta_star
    fig, (a1, a2) = fig_ab_vs_eta_star([mixed])
    (bars,) = [c for c in a2.containers if c.get_label() == "advance, per run"]
    (seg,) = bars.lines[2]
    assert 0.5 * np.ptp(seg.get_segments()[0][:, 1]) == pytest.approx(
        max(mixed["B_case_err"], mixed["B_case_start_err"]), rel=1e-9)
    import matplotlib.pyplot as plt
    plt.close(fig)


def test_resampled_starts_with_an_unbounded_amplitude_give_an_infinite_spread_without_a_warning(monkeypatch):
    """A resample whose runs span little Ca can fit A = e^intercept beyond 1e154, where its spread overflows: the
    table then reads inf for A's spread (B's stays finite), and no NumPy overflow warning reaches the user."""
    import dataclasses
    import warnings
    from sphlab.studies.dca import CaseSamples, analysis, fit_table
    real = analysis.fit_power_law
    calls = {"n": 0}

    def wild(ca, dcos, *a, **k):
        fit = real(ca, dcos, *a, **k)
        calls["n"] += 1
        return dataclasses.replace(fit, A=1e200) if calls["n"] % 2 else fit

    monkeypatch.setattr(analysis, "fit_power_law", wild)
    cases = [CaseSamples("advance", speed, 0.003, 0.04, np.full(5, ca), np.full(5, start + 8 * ca ** 0.5),
                         start + 8 * ca ** 0.5, ca, theta_start=start, start="quasi_static")
             for start in (76.0, 80.0, 84.0) for speed, ca in ((2e-2, 3e-3), (3e-1, 4.2e-2), (7e-1, 0.11))]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (row,) = fit_table(cases, reference="start")
    assert row["A_case_start_err"] == np.inf and np.isfinite(row["B_case_start_err"])


def test_analyse_warns_when_pooling_runs_from_different_starts(tmp_path):
    """A sweep over two seeds has two static starts per direction: analysed with one pooled θs it warns and
    names the remedy; analysed against each run's own start it does not."""
    import warnings
    import matplotlib.pyplot as plt
    from sphlab.studies.dca import analyse
    plt.close("all")
    (tmp_path / "cases").mkdir()
    k = 0
    for start in (76.0, 84.0):
        for speed, ca, rise in ((2e-2, 3e-3, 1.0), (1e-1, 1.4e-2, 3.0), (3e-1, 4.2e-2, 6.0)):
            th = start + rise
            m = {"direction": "advance", "speed": speed, "eta_star": 0.003, "theta": th, "Ca": ca,
                 "steady_ca": [ca] * 4, "steady_theta": [th] * 4, "theta_start": start, "start": "quasi_static",
                 "steady": True}
            rec = {"id": f"c{k}", "scene": "capillary", "status": "ok", "params": {"eta": 0.04}, "measured": m}
            (tmp_path / "cases" / f"c{k}.json").write_text(json.dumps(rec))
            k += 1
    with pytest.warns(UserWarning, match="2 different static starts.*reference='start'"):
        analyse(str(tmp_path), str(tmp_path / "pooled"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        res = analyse(str(tmp_path), str(tmp_path / "own"), reference="start")
    assert res["reference"] == "start" and res["fits"][0]["span"] == pytest.approx(5.0)
    assert not plt.get_fignums()                                     # analyse closes the figures it saved


def test_ensemble_table_averages_over_starts_and_pairs_each_run_with_its_eta_star_zero_run():
    from sphlab.studies.dca import CaseSamples, ensemble_table
    cases = []
    for start, extra in ((76.0, -1.0), (80.0, 0.0), (88.0, 1.0)):
        for es, rise in ((0.0, 0.5), (0.003, 4.0)):
            th = start + rise + extra
            cases.append(CaseSamples("advance", 0.3, es, 0.04, np.full(5, 0.04), np.full(5, th), th, 0.04,
                                     theta_start=start, start="quasi_static"))
    zero, fvis = ensemble_table(cases)
    assert zero["dtheta"] == pytest.approx(0.5) and zero["dtheta_se"] == pytest.approx(1 / np.sqrt(3))
    assert zero["paired"] is None and zero["runs"] == 3
    assert fvis["dtheta"] == pytest.approx(4.0) and fvis["paired"] == pytest.approx(3.5)
    assert fvis["paired_se"] == pytest.approx(0.0, abs=1e-12) and fvis["pairs"] == 3      # the starts' offsets cancel


def test_ensemble_table_and_force_balance_average_and_pair_the_force_balance_per_start():
    """The ensemble rows carry the force balance's means over starts (slip over speed, Young imbalance, F_vis on
    the contact band) with their standard errors, and `force_balance` pairs each F_vis run with the η* = 0 run
    of its own start, not with whichever start came last."""
    from sphlab.studies.dca import CaseSamples, ensemble_table, force_balance
    cases = []
    for seed, (young0, slip) in ((1, (0.001, 0.29)), (2, (0.005, 0.31))):
        for es in (0.0, 0.003):
            shear = ({"fvis_wall": 0.0, "fvis_contact": 0.0, "young_imbalance": young0, "wall_slip": None}
                     if es == 0 else {"fvis_wall": -0.03, "fvis_contact": -0.01 * seed,
                                      "young_imbalance": young0 + 0.01 * seed, "wall_slip": slip})
            cases.append(CaseSamples("advance", 0.3, es, 0.04, np.full(5, 0.04), np.full(5, 80.0), 80.0, 0.04,
                                     theta_start=80.0, start="quasi_static", shear=shear, seed=seed))
    zero, fvis = ensemble_table(cases)
    assert zero["slip_ratio"] is None and zero["slip_ratio_se"] is None      # no wall pairs at η* = 0
    assert zero["young_imbalance"] == pytest.approx(0.003) and zero["young_imbalance_se"] == pytest.approx(0.002)
    assert fvis["slip_ratio"] == pytest.approx(1.0) and fvis["slip_ratio_se"] == pytest.approx(0.1 / 3)
    assert fvis["fvis_contact"] == pytest.approx(-0.015) and fvis["young_imbalance"] == pytest.approx(0.018)
    rows = force_balance(cases)
    assert [r["d_young"] for r in rows] == pytest.approx([0.01, 0.02])       # each against its own start's zero


def test_dca_refuses_a_corrupt_sweep_table_and_skips_malformed_records_naming_them(tmp_path):
    import json
    from sphlab.studies.dca import load_records, samples
    for text in ("{not json", '{"a": 1}', "[1, 2]"):
        (tmp_path / "results.json").write_text(text)
        with pytest.raises(ParameterError, match="results.json"):
            load_records(str(tmp_path))
    (tmp_path / "results.json").unlink()
    good = {"id": "good", "scene": "capillary", "status": "ok", "params": {"eta": 0.04, "seed": 1},
            "measured": {"direction": "advance", "speed": 0.02, "eta_star": 0.003, "theta": 80.0, "Ca": 3e-3,
                         "steady_ca": [3e-3, 3e-3], "steady_theta": [80.0, 80.0], "theta_start": 78.0}}
    bad = {"no_direction": {"direction": None}, "sideways": {"direction": "sideways"},
           "ca_null": {"Ca": None}, "speed_text": {"speed": "fast"}, "short": {"steady_theta": [80.0]},
           "nan": {"steady_theta": [80.0, float("nan")]}}
    (tmp_path / "cases").mkdir()
    (tmp_path / "cases" / "good.json").write_text(json.dumps(good))
    (tmp_path / "cases" / "list.json").write_text("[1]")
    for name, change in bad.items():
        rec = {**good, "id": name, "measured": {**good["measured"], **change}}
        (tmp_path / "cases" / f"{name}.json").write_text(json.dumps(rec))
    with pytest.warns(UserWarning) as record:
        cases = samples(load_records(str(tmp_path)))
    assert [c.theta_mean for c in cases] == [80.0]
    said = " ".join(str(w.message) for w in record)
    assert "list.json" in said and all(f"case {name}:" in said for name in bad)
    assert "'Ca' = None is not a number" in said and "'direction' = 'sideways'" in said


def test_fit_table_fits_no_power_law_to_a_single_speed():
    """The samples of one speed scatter in Ca by the contact line's noise: fitting Eq. 2 to them reported a B
    (-0.06 +- 0.58 on a real run) that describes no rate dependence."""
    from sphlab.studies.dca import CaseSamples, fit_table
    rng = np.random.default_rng(3)
    ca = 3e-3 * np.exp(rng.normal(0, 0.3, 50))
    c = CaseSamples("advance", 0.02, 0.003, 0.04, ca, 80.0 + rng.normal(0, 1.0, 50), 80.0, float(ca.mean()),
                    theta_start=78.0, start="quasi_static")
    row, = fit_table([c], reference="start")
    assert row["speeds"] == 1 and row["B"] is None and row["B_case"] is None


def test_a_start_is_its_seed_and_angle_so_equal_angles_from_two_seeds_stay_two_starts():
    """Two seeds whose starts happen to share a static angle are two starts: each F_vis run is paired with the
    η* = 0 run of its own seed, and the records' ``params["seed"]`` is what tells them apart."""
    from sphlab.studies.dca import CaseSamples, _start_groups, ensemble_table, samples
    cases = []
    for seed, offset in ((1, 0.0), (2, 2.0)):
        for es, rise in ((0.0, 0.0), (0.003, 4.0)):
            th = 80.0 + rise + offset
            cases.append(CaseSamples("advance", 0.3, es, 0.04, np.full(5, 0.04), np.full(5, th), th, 0.04,
                                     theta_start=80.0, start="quasi_static", seed=seed))
    zero, fvis = ensemble_table(cases)
    assert fvis["paired"] == pytest.approx(4.0) and fvis["paired_se"] == pytest.approx(0.0, abs=1e-12)
    assert fvis["pairs"] == 2
    assert [g.tolist() for g in _start_groups(cases)] == [[0, 1], [2, 3]]
    m = {"direction": "advance", "speed": 0.3, "eta_star": 0.0, "theta": 80.0, "Ca": 0.04, "steady_ca": [0.04],
         "steady_theta": [80.0], "theta_start": 80.0, "start": "quasi_static"}
    recs = [{"scene": "capillary", "status": "ok", "params": {"eta": 0.04, "seed": s}, "measured": m} for s in (3, 4)]
    assert [c.start_key for c in samples(recs)] == [(3, 80.0), (4, 80.0)]


@pytest.mark.parametrize("preset", ["tiny", "coarse", "model"])
def test_substrate_fills_the_tube_from_wall_to_wall(preset):
    """The substrate leaves the same clearance at both walls as the walls' own spacing, at every preset.

    A substrate laid at the wall spacing from the left wall left W mod spacing uncovered at the right one
    (0.44 L0 at the coarse preset), where a fast substrate squeezed a liquid particle into the clearance.
    """
    sc = get_scene("capillary")(preset=preset)
    P = sc.geometry()
    L0, W = sc.p.L0, sc.walls_x[1]
    tag = P.fields["tag"]
    sub, wall = P.x[tag == 2], P.x[tag == 1]
    left_wall = wall[wall[:, 0] < 0, 0].max()
    right_wall = wall[wall[:, 0] > W, 0].min()
    row = np.sort(sub[np.isclose(sub[:, 1], sub[:, 1].max()), 0])
    gaps = np.diff(np.concatenate([[left_wall], row, [right_wall]]))
    assert row[0] == pytest.approx(W - row[-1], abs=1e-9 * L0)              # symmetric about the tube's axis
    assert gaps.max() - gaps.min() < 0.03 * L0                              # no wider gap at either wall
    assert gaps.max() <= 1.01 * sc.p.wall_spacing * L0
    vol = P.m[tag == 2].sum() / sc.p.rho0
    assert vol == pytest.approx(W * sub.shape[0] / row.size * sc.p.wall_spacing * L0, rel=1e-9)


def test_eta_star_trend_weighs_each_fit_by_its_error_and_ranks_them():
    """A = 100 η* exactly: the weighted slope is 100 with Spearman 1; a point with a large error barely moves the
    slope but does move the ranks; too few fits give no trend."""
    from sphlab.studies.dca import eta_star_trend
    stars = [0.0006, 0.0015, 0.003, 0.006, 0.009]
    rows = [{"direction": "advance", "eta_star": es, "A": 100 * es, "A_err": 0.01, "B": 0.4, "B_err": 0.1,
             "A_case": None, "A_case_err": None, "B_case": None, "B_case_err": None} for es in stars]
    t = eta_star_trend(rows)
    assert t["A"]["slope"] == pytest.approx(100.0, rel=1e-9) and t["A"]["spearman"] == pytest.approx(1.0)
    assert t["A"]["eta_stars"] == 5 and "A_case" not in t
    assert t["B"]["slope"] == pytest.approx(0.0, abs=1e-9) and np.isnan(t["B"]["spearman"])
    rows[2] = {**rows[2], "A": 5.0, "A_start_err": 100.0}          # an outlier the starts make uncertain
    t = eta_star_trend(rows)
    assert t["A"]["slope"] == pytest.approx(100.0, rel=1e-3) and t["A"]["spearman"] < 1.0
    assert t["A"]["sigma"] > 10
    assert eta_star_trend(rows[:2]) == {} and eta_star_trend(rows, "recede") == {}


def test_smooth_walls_act_only_along_their_normals_and_search_solids_only_for_fvis(tmp_path):
    """``wall_model="smooth"``: α2 and the wall repulsion come from three PlanarWalls (the substrate's face
    follows its particles), the pair force is liquid-liquid only, and without F_vis no liquid-solid pair is
    searched. The column then moves as a plug — the liquid next to the walls keeps up with the bulk — while
    the lattice walls hold their wall layer back (their corrugation is a tangential force of its own)."""
    from sphlab.forces import PairwiseForce, WallRepulsion
    from sphlab.forces.planar_wall import PlanarWall
    from sphlab.solver import DivergenceCheck
    travel = {}
    for model in ("smooth", "particles"):
        sc = get_scene("capillary")(preset="tiny", speed=0.02, eta_star=0.0, wall_model=model, start="relaxed",
                                    cache=str(tmp_path))
        s = sc.build()
        P, nf = s.particles, s.n_fluid
        walls = [f for f in s.forces if isinstance(f, PlanarWall)]
        if model == "smooth":
            assert len(walls) == 3 and not any(isinstance(f, WallRepulsion) for f in s.forces)
            assert [f for f in s.forces if isinstance(f, PairwiseForce)][0].groups == ("ff",)
            assert "fs" not in s.neighbours.groups
        y0 = P.x[:nf, 1].copy()
        near = (P.x[:nf, 0] < 2 * sc.p.L0) | (P.x[:nf, 0] > sc.walls_x[1] - 2 * sc.p.L0)
        s.run(t_end=s.t + 3e-3)
        dy = (P.x[:nf, 1] - y0) / (0.02 * 3e-3)
        travel[model] = (dy[near].mean(), dy[~near].mean())
        if model == "smooth":
            top = P.x[nf:][P.fields["tag"][nf:] == 2, 1].max()
            assert walls[2].point[1] == pytest.approx(top + 0.5 * sc.p.wall_spacing * sc.p.L0, rel=1e-12)
            assert DivergenceCheck.wall_penetration(s).size == 0              # nobody behind a wall face
    near, bulk = travel["smooth"]
    assert near == pytest.approx(bulk, rel=0.02) and bulk == pytest.approx(1.0, rel=0.03)
    near, bulk = travel["particles"]                                         # measured: 0.87 against 1.05
    assert near < 0.9 * bulk
    with_fvis = get_scene("capillary")(preset="tiny", eta_star=0.003, wall_model="smooth", start="relaxed",
                                       cache=str(tmp_path)).build()
    assert "fs" in with_fvis.neighbours.groups                       # Eq. 19's pairs, only for F_vis


def _coarse_smooth_fig6(tmp_path, direction, eta_star, travel=1.2e-3, samples=40):
    """The ``coarse_smooth`` parameter set at 700 mm/s (Ca ≈ 0.11), one start (seed 2), as the Fig. 6 case runs it
    (benchmarks/fig6_capillary.py --min-samples 40: travel / speed + ramp / 2)."""
    t_end = travel / 0.7 + 2.5e-4
    return get_scene("capillary")(**PARAMETER_SETS["coarse_smooth"], seed=2, direction=direction, speed=0.7,
                                  eta_star=eta_star, ramp=5e-4, t_end=t_end, sample_dt=t_end / samples,
                                  cache=str(tmp_path)).run().measured


@pytest.mark.slow
def test_coarse_smooth_tube_without_fvis_keeps_the_static_angle(tmp_path):
    """Without F_vis both angles are steady (the meniscus sloshes by ±5°, its mean does not drift) within 4° of
    the static one, and the frictionless quasi-static step moves the column rigidly: the advancing and receding
    starts coincide. ≈ 1 min."""
    got = {d: _coarse_smooth_fig6(tmp_path, d, 0.0) for d in ("advance", "recede")}
    assert got["advance"]["theta_start"] == pytest.approx(got["recede"]["theta_start"], abs=1.0)
    for m in got.values():
        assert m["steady"] and abs(m["theta"] - m["theta_start"]) <= 4.0


@pytest.mark.slow
@pytest.mark.xfail(reason="not steady: at 700 mm/s with Table 1's eta* the advancing angle is still falling at the "
                          "end of the run (twice the Fig. 6 travel: 84 -> 70 deg over its window, drift -9.6 +- 2.0 "
                          "deg), so the >= 10 deg rise of the short run is not a steady measurement", strict=True)
def test_coarse_smooth_tube_fvis_moves_the_steady_angles_by_10_degrees(tmp_path):
    """Table 1's η* raises the advancing and lowers the receding angle by ≥ 10° from the static one, each in a
    steady window. ≈ 2 min."""
    for direction, sign in (("advance", 1.0), ("recede", -1.0)):
        m = _coarse_smooth_fig6(tmp_path, direction, 0.003, travel=2.4e-3, samples=60)
        assert m["steady"], (direction, m["theta_drift"], m["theta_noise"])
        assert sign * (m["theta"] - m["theta_start"]) >= 10.0


def test_coarse_w74_set_is_the_coarse_tube_with_its_wall_lattice_at_074_L0():
    cls = get_scene("capillary")
    sc = cls(**PARAMETER_SETS["coarse_w74"])
    assert (sc.p.L0, sc.p.h_factor, sc.p.wall_model, sc.p.wall_spacing, sc.p.alpha2) == \
        (5e-5, 3.0, "particles", 0.74, 5.3e-4)
    same = cls(preset="coarse", wall_spacing=0.74, alpha2=5.3e-4)          # the documented --set values
    assert sc.state_key() == same.state_key() and sc.state_key() != cls(preset="coarse").state_key()
    P = sc.geometry()
    from sphlab.scenes.capillary import SUBSTRATE_TAG, WALL_TAG
    walls = P.x[P.fields["tag"] == WALL_TAG]
    dy = np.diff(np.unique(np.round(walls[:, 1] / sc.p.L0, 6)))
    assert dy == pytest.approx(0.74, abs=1e-6)                            # the side walls' lattice
    sub = P.x[P.fields["tag"] == SUBSTRATE_TAG]
    assert np.diff(np.unique(np.round(sub[:, 0] / sc.p.L0, 6))) == pytest.approx(24 / 32, abs=1e-6)


@pytest.mark.slow
def test_coarse_w74_receding_line_slides_where_the_076_lattice_sticks(tmp_path):
    """Receding at 20 mm/s without F_vis, one start (seed 2), 60 ms: on the 0.76 L0 lattice (the ``coarse``
    preset) the line sticks and the angle falls 15.75° below its start; on the 0.74 L0 lattice (``coarse_w74``)
    it stays within 2° (measured: −0.33°). And that wall keeps a static hysteresis: its advancing start lies
    more than 4° above its receding one (81.35° against 73.42°). ≈ 6 min."""
    got = {}
    for preset, direction, speed in (("coarse", "recede", 0.02), ("coarse_w74", "recede", 0.02),
                                     ("coarse_w74", "advance", 0.7)):
        m = get_scene("capillary")(**PARAMETER_SETS.get(preset, {"preset": preset}), seed=2, direction=direction, speed=speed, eta_star=0.0,
                                   ramp=5e-4, cache=str(tmp_path)).run().measured
        got[preset, direction] = (m["theta"], m["theta_start"])
    th, ts = got["coarse", "recede"]
    assert th - ts < -10.0
    th, ts = got["coarse_w74", "recede"]
    assert abs(th - ts) < 2.0
    assert got["coarse_w74", "advance"][1] - ts > 4.0


def test_coarse_smooth_set_is_the_coarse_tube_with_smooth_walls_and_its_alpha2():
    cls = get_scene("capillary")
    sc = cls(**PARAMETER_SETS["coarse_smooth"])
    assert (sc.p.L0, sc.p.h_factor, sc.p.wall_model, sc.p.alpha2) == (5e-5, 3.0, "smooth", 6.4e-4)
    same = cls(preset="coarse", wall_model="smooth", alpha2=6.4e-4)
    assert sc.state_key() == same.state_key()                                    # one cached start for both
    assert sc.state_key() != cls(preset="coarse", alpha2=6.4e-4).state_key()     # the wall model is in the key
    with pytest.raises(ParameterError, match="preset"):                          # a parameter set, not a preset
        cls(preset="coarse_smooth")


def _measured_from_series(theta, seed=0):
    """CapillaryTube.measure and assess on a synthetic meniscus series (no simulation): both walls at ``theta``
    (deg, per sample) plus 1 deg of noise each, a contact line rising at 5 mm/s, a settled curvature (1/m);
    returns the measured dict as Scene.run completes it (settled, warnings)."""
    from types import SimpleNamespace
    from sphlab.scenes.capillary import CapillaryTube
    sc = CapillaryTube(preset="tiny")
    sc.walls_x, sc.theta_start = (0.0, sc.tube_width), 80.0
    t = np.arange(200) * sc.p.sample_dt
    rng = np.random.default_rng(seed)
    men = [{"left": th + rng.normal(0.0, 1.0), "right": th + rng.normal(0.0, 1.0), "angle": th,
            "contact_left": 1e-3 + 0.005 * ti, "contact_right": 1e-3 + 0.005 * ti, "apex": 1.2e-3, "curvature": 300.0}
           for ti, th in zip(t, theta(t))]
    sc._series = SimpleNamespace(data={"t": t.tolist(), "meniscus": men})
    m = sc.measure(None)
    m["settled"], m["warnings"] = sc.assess(None, m)
    return sc, m


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_measure_reports_no_angle_but_its_drift_when_the_angle_drifts(seed):
    """The angle rises 82 -> 98 deg over the run while the curvature has settled: not steady, no theta or Ca,
    the drift (deg, deg/s) and its noise recorded, and the printed result says so instead of a mean."""
    from sphlab.scenes.base import format_measured
    sc, m = _measured_from_series(lambda t: 82.0 + 16.0 * t / t[-1], seed)
    assert m["steady"] is False and m["theta"] is None and m["Ca"] is None and m["settled"] is False
    T = 199 * sc.p.sample_dt
    span = m["steady_t"][-1] - m["steady_t"][0]
    # both walls' noise averaged: 1/sqrt(2) deg a sample, the drift's noise ~ sqrt(12 / n) of that
    assert m["theta_noise"] == pytest.approx(np.sqrt(12.0 / m["n_steady"] / 2.0), rel=0.3)
    assert m["theta_drift"] == pytest.approx(16.0 * span / T, abs=4 * m["theta_noise"])
    assert m["theta_drift_rate"] == pytest.approx(16.0 / T, rel=0.1)
    assert len(m["steady_theta"]) == m["n_steady"] > 0                      # the samples stay for plots
    text = format_measured(m, sc.quantities, dict(sc.p))
    said = f"NOT STEADY: the angle drifts by {m['theta_drift']:+.3g} deg over the window (noise {m['theta_noise']:.2g} deg"
    assert said in text and "NOT SETTLED" in text
    assert f"allowed steady_tol = {sc.p.steady_tol:g} deg + {m['theta_noise_k']:g} noise)" in text
    assert f"{np.mean(m['steady_theta']):.4g} ±" not in text               # no mean of the drifting samples


def test_measure_reports_the_mean_angle_of_a_steady_window():
    _, m = _measured_from_series(lambda t: np.full(t.size, 75.0))
    assert m["steady"] is True and m["settled"] is True and m["warnings"] == []
    assert m["theta"] == pytest.approx(np.mean(m["steady_theta"]), rel=1e-12)
    assert m["Ca"] == pytest.approx(0.04 * 0.005 / 0.28, rel=1e-6)
    assert abs(m["theta_drift"]) < 4 * m["theta_noise"]


def test_dca_leaves_unsteady_runs_out_of_the_fits_and_says_what_to_do(tmp_path, capsys):
    """Runs that are not steady (a drifting angle: no theta; or an older record's fallback mean) are listed with
    their drift and fitted nowhere; a direction and eta* left with too few steady speeds says so in one line."""
    from sphlab.cli import main
    from sphlab.studies.dca import analyse
    (tmp_path / "cases").mkdir()

    def case(name, eta_star, speed, ca, th, steady=True, **extra):
        m = {"direction": "advance", "speed": speed, "eta_star": eta_star, "theta": th if steady else None,
             "Ca": ca if steady else None, "steady_ca": [ca] * 4, "steady_theta": [th] * 4, "theta_start": 78.0,
             "start": "quasi_static", "steady": steady, **extra}
        rec = {"id": name, "scene": "capillary", "status": "ok", "params": {"eta": 0.04, "seed": 7}, "measured": m}
        (tmp_path / "cases" / f"{name}.json").write_text(json.dumps(rec))

    drift = {"theta_drift": 16.0, "theta_drift_rate": 320.0, "theta_noise": 0.35}
    case("slow", 0.003, 0.02, 3e-3, 80.0)
    case("mid", 0.003, 0.1, 1.4e-2, 84.0)
    case("fast", 0.003, 0.3, 4.2e-2, 95.0, steady=False, **drift)
    case("old", 0.003, 0.2, 3e-2, 120.0, steady=False, theta=120.0, Ca=3e-2)   # an older record: a mean anyway
    case("one_a", 0.01, 0.02, 3e-3, 81.0)
    case("one_b", 0.01, 0.1, 1.4e-2, 90.0, steady=False, **drift)
    case("none", 0.0, 0.1, 1.4e-2, 79.0, steady=False, **drift)
    res = analyse(str(tmp_path), str(tmp_path / "out"))
    assert sorted(r["speed"] for r in res["cases"] if r["eta_star"] == 0.003) == [0.02, 0.1]
    assert {u["id"] for u in res["unsteady"]} == {"fast", "old", "one_b", "none"}
    row = next(r for r in res["fits"] if r["eta_star"] == 0.003)
    assert row["speeds"] == 2 and row["unsteady"] == 2 and row["note"] is None and row["B"] is not None
    json.dumps(res["fits"])                          # plain numbers: what the Fig. 6 script prints as JSON
    assert row["max_dev"] == pytest.approx(6.0) and row["span"] == pytest.approx(4.0)     # 80, 84 against 78
    one = next(r for r in res["fits"] if r["eta_star"] == 0.01)
    assert one["B"] is None and "1 run not steady left out" in one["note"] and "steady_tol" in one["note"]
    assert [n for n in res["notes"] if n.startswith("advance eta*=0: no power-law fit")] == res["notes"]
    assert main(["dca", str(tmp_path), "--out", str(tmp_path / "cli")]) == 0
    out = capsys.readouterr().out
    assert "NOT STEADY: the angle drifts by +16 deg over the window (noise 0.35 deg): left out of the fits" in out
    rows = [ln.split() for ln in out.splitlines() if ln.startswith("advance ") and ln.split()[7:8] == ["steady"]]
    assert len(rows) == 3
    assert all(r[5:8] == ["78.00", "7", "steady"] for r in rows)    # each run's start angle and seed
    assert all(" 7  NOT STEADY" in ln for ln in out.splitlines() if "NOT STEADY" in ln)
    lines = [ln for ln in out.splitlines() if "no power-law fit" in ln]
    assert len(lines) == 2 and all("run the unsteady ones longer (travel) or loosen steady_tol" in ln for ln in lines)
    # no steady run at all: the error says how many were not steady and what to do
    for f in ("slow", "mid", "one_a"):
        (tmp_path / "cases" / f"{f}.json").unlink()
    with pytest.raises(ParameterError, match="4 runs not steady.*loosen steady_tol"):
        analyse(str(tmp_path), str(tmp_path / "out"))
