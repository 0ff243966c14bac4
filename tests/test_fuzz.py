"""Input-validation fuzz (hypothesis): bad configurations raise sphlab's own errors, never a bare traceback.

Every generated bad input to a scene, kernel, force, particle generator or the
CLI must raise a :class:`~sphlab.errors.SphlabError` that is a ``ValueError``
or ``TypeError`` and has a non-empty message — or, for the CLI, exit with
status 2. No run is ever started: scene ``build`` is patched to fail the test
if validation lets a bad value through. ≥ 200 examples in all (see
``MAX_EXAMPLES``), well under 30 s.
"""
from __future__ import annotations

import importlib
import inspect
import math
import pkgutil
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import sphlab.forces
from sphlab import particles as sp
from sphlab.errors import SphlabError
from sphlab.forces.base import Force
from sphlab.kernels import KERNELS, make_kernel
from sphlab.scenes import REGISTRY, get_scene

MAX_EXAMPLES = 60
FUZZ = settings(max_examples=MAX_EXAMPLES, deadline=2000, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])

get_scene("hydrostatic")                       # loads every scene module
SCENES = sorted(REGISTRY)


def assert_clean_error(fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` must raise a SphlabError that is a ValueError/TypeError, with a message."""
    try:
        fn(*args, **kwargs)
    except SphlabError as exc:
        assert isinstance(exc, (ValueError, TypeError)), f"{type(exc).__name__} is neither ValueError nor TypeError"
        assert str(exc).strip(), "empty error message"
        return exc
    except Exception as exc:  # a bare NumPy/SciPy/Python error: a validation gap
        raise AssertionError(f"{fn.__name__}{args!r}{kwargs!r} raised a bare {type(exc).__name__}: {exc}") from exc
    raise AssertionError(f"{fn.__name__}{args!r}{kwargs!r} accepted a bad value")


# --- bad values per parameter kind --------------------------------------------------------------

NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
WRONG_TYPE = st.sampled_from(["abc", None, [1.0], {"a": 1}, 1 + 2j, b"1", object()])
BOGUS_TEXT = st.text(min_size=1, max_size=12).filter(lambda s: s not in KERNELS)


def bad_number(lo=None, hi=None, lo_open=False, hi_open=False, integer=False):
    """Values outside ``[lo, hi]`` (open ends included), non-finite, wrong type, or non-integral."""
    options = [NON_FINITE, WRONG_TYPE, st.just(True)]
    if lo is not None:
        below = st.floats(max_value=lo, exclude_max=not lo_open, allow_nan=False, allow_infinity=False,
                          min_value=lo - 1e6)
        options.append(below.map(lambda v: int(math.floor(v)) - (1 if math.floor(v) == lo and not lo_open else 0)
                                 if integer else v))
    if hi is not None:
        above = st.floats(min_value=hi, exclude_min=not hi_open, allow_nan=False, allow_infinity=False,
                          max_value=hi + 1e6)
        options.append(above.map(lambda v: int(math.ceil(v)) + (1 if math.ceil(v) == hi and not hi_open else 0)
                                 if integer else v))
    if integer:
        options.append(st.floats(0.1, 0.9).map(lambda f: 3 + f))
    return st.one_of(*options)


def bad_param_value(p):
    if p.kind in ("float", "int"):
        return bad_number(p.lo, p.hi, p.lo_open, p.hi_open, integer=p.kind == "int")
    if p.kind == "bool":
        return st.sampled_from(["yes", 1, 0.0, None, "true"])
    return st.one_of(st.text(max_size=10).filter(lambda s: not p.choices or s not in p.choices),
                     st.sampled_from([5, None, 1.5])) if p.choices else st.sampled_from([5, None, 1.5, ["x"]])


# --- scenes ---------------------------------------------------------------------------------------

@FUZZ
@given(data=st.data())
def test_scene_parameters(data):
    name = data.draw(st.sampled_from(SCENES), label="scene")
    cls = REGISTRY[name]
    table = cls.param_table()
    pname = data.draw(st.sampled_from(sorted(table)), label="parameter")
    value = data.draw(bad_param_value(table[pname]), label="value")
    exc = assert_clean_error(cls, **{pname: value})
    assert pname in str(exc)


@FUZZ
@given(name=st.sampled_from(SCENES), key=st.text(min_size=1, max_size=8))
def test_scene_unknown_parameter(name, key):
    if key in REGISTRY[name].param_table():
        return
    assert_clean_error(REGISTRY[name], **{key: 1.0})


# --- kernels --------------------------------------------------------------------------------------

@FUZZ
@given(data=st.data())
def test_kernels(data):
    which = data.draw(st.sampled_from(["name", "h", "dim"]), label="bad")
    name = data.draw(st.sampled_from(sorted(KERNELS)))
    h, dim = 0.01, 2
    if which == "name":
        name = data.draw(st.one_of(BOGUS_TEXT, WRONG_TYPE), label="name")
    elif which == "h":
        h = data.draw(bad_number(lo=0.0, lo_open=True), label="h")
    else:
        dim = data.draw(bad_number(lo=1, hi=3, integer=True), label="dim")
    assert_clean_error(make_kernel, name, h, dim)


# --- forces ---------------------------------------------------------------------------------------

def _force_classes():
    for m in pkgutil.iter_modules(sphlab.forces.__path__):
        importlib.import_module(f"sphlab.forces.{m.name}")
    seen, out = set(), []

    def walk(c):
        for s in c.__subclasses__():
            if s not in seen and s.__module__.startswith("sphlab.forces") and not inspect.isabstract(s):
                seen.add(s)
                out.append(s)
            walk(s)
    walk(Force)
    return sorted(out, key=lambda c: c.__name__)


def _numeric_params(cls):
    """``(name, required)`` of constructor parameters that take a real number."""
    out = []
    for p in inspect.signature(cls.__init__).parameters.values():
        if p.name == "self" or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue
        ann = str(p.annotation)
        numeric_default = isinstance(p.default, (int, float)) and not isinstance(p.default, bool)
        if numeric_default or (p.default is p.empty and "float" in ann):
            out.append(p.name)
    return out


#: coefficients that must be >= 0 (negative values must be refused)
NONNEGATIVE = {"ArtificialViscosity": ("alpha", "beta", "eps"), "LaminarViscosity": ("eta", "eps"),
               "PairwiseForce": ("alpha1", "alpha2", "C", "D", "h1", "h2"), "PairPotential": ("C", "D", "h1", "h2")}
FORCES = [c for c in _force_classes() if _numeric_params(c) or c.__name__ == "Gravity"]


def _baseline(cls) -> dict:
    """Valid required arguments of a force class: 1.0 for a number, with the exceptions that are not numbers."""
    from sphlab.forces.pairwise import PairPotential
    special = {"g": [0.0, -9.81], "point": [0.0, 0.0], "normal": [0.0, 1.0],
               "potential": PairPotential(2.8, 1.0, 0.9, 1.5), "layers": 3}
    kw = {}
    for p in inspect.signature(cls.__init__).parameters.values():
        if p.name != "self" and p.default is p.empty and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            kw[p.name] = special.get(p.name, 1.0)
    return kw


@FUZZ
@given(data=st.data())
def test_force_constructors(data):
    cls = data.draw(st.sampled_from(FORCES), label="force")
    kw = _baseline(cls)
    if cls.__name__ == "Gravity":
        kw["g"] = data.draw(st.one_of(NON_FINITE.map(lambda v: [0.0, v]), st.just("down"), st.just([[1.0, 2.0]]),
                                      st.just([1.0, "x"]), st.just(None)), label="g")
    else:
        pname = data.draw(st.sampled_from(_numeric_params(cls)), label="parameter")
        lo = 0.0 if pname in NONNEGATIVE.get(cls.__name__, ()) else None
        bad = bad_number(lo=lo) if lo is not None else st.one_of(NON_FINITE, WRONG_TYPE)
        if lo is not None:
            bad = st.one_of(bad, st.floats(-1e6, -1e-12))
        kw[pname] = data.draw(bad.filter(lambda v: v is not None), label="value")
        exc = assert_clean_error(cls, **kw)
        assert pname in str(exc), f"{cls.__name__}({pname}=...) raised an error that does not name it: {exc}"
        return
    assert_clean_error(cls, **kw)


def test_force_baselines_are_valid():
    """The fuzz above only means something if the untouched baseline constructs: every class builds from it."""
    for cls in FORCES:
        cls(**_baseline(cls))


# --- particles and generators ------------------------------------------------------------------------

def _gen_cases():
    good = dict(lo=[0.0, 0.0], hi=[0.1, 0.1], spacing=0.01, rho0=1000.0)
    rng = np.random.default_rng(0)
    x = sp.lattice([0, 0], [0.05, 0.05], 0.01)
    n = x.shape[0]
    P = dict(x=x, v=np.zeros((n, 2)), m=np.ones(n), rho=np.ones(n), p=np.zeros(n), kind=np.zeros(n, np.int8))
    cases = []
    for v in (-0.01, 0.0, math.nan, math.inf, "a", None, 1e-9):
        cases.append((sp.box, {**good, "spacing": v}))
        cases.append((sp.lattice, {"lo": good["lo"], "hi": good["hi"], "spacing": v}))
        cases.append((sp.circle, {"center": [0, 0], "radius": 0.05, "spacing": v, "rho0": 1000.0}))
    for v in (-1.0, 0.0, math.nan, "x", None):
        cases.append((sp.box, {**good, "rho0": v}))
        cases.append((sp.circle, {"center": [0, 0], "radius": v, "spacing": 0.01, "rho0": 1000.0}))
    for lo, hi in (([0, math.nan], [1, 1]), ([0, 0], [1]), ([1, 1], [0, 0]), ("ab", [1, 1]), ([[0, 0]], [[1, 1]]),
                   ([0, 0, 0, 0], [1, 1, 1, 1]), ([0, 0], [math.inf, 1]), (None, [1, 1])):
        cases.append((sp.box, {**good, "lo": lo, "hi": hi}))
    for normal in ([0, 0.5], [1, 1], [0, 0, 1], [math.nan, 1], "up", [0]):
        cases.append((sp.wall_layers, {**good, "normal": normal, "layers": 3}))
    for layers in (0, -1, 1.5, "3", None, 100):
        cases.append((sp.wall_layers, {**good, "normal": [0, 1], "layers": layers}))
    for amp in (math.nan, math.inf, -0.01, "a", None):
        cases.append((sp.jitter, {"x": x, "amplitude": amp, "rng": rng}))
    cases.append((sp.jitter, {"x": x, "amplitude": 0.001, "rng": 42}))
    cases.append((sp.jitter, {"x": "not positions", "amplitude": 0.001, "rng": rng}))
    bad_x = x.copy()
    bad_x[2, 1] = math.nan
    for key, val in (("x", bad_x), ("x", x[:, :1].ravel()), ("x", np.zeros((n, 4))), ("v", np.zeros((n, 3))),
                     ("v", np.full((n, 2), math.inf)), ("m", -np.ones(n)), ("m", np.ones(n + 1)),
                     ("rho", np.zeros(n)), ("p", np.full(n, math.nan)), ("kind", np.full(n, 2)),
                     ("kind", np.zeros(n + 1)), ("x", "positions"), ("m", None)):
        cases.append((sp.Particles, {**P, key: val}))
    cases.append((sp.Particles, {**P, "fields": {"normal": np.zeros((n + 1, 2))}}))
    for kw in ({"mass": np.ones(n + 3)}, {"mass": -1.0}, {"mass": math.nan}, {"mass": "m"},
               {"mass": 1.0, "v": np.zeros((n + 1, 2))}, {"mass": 1.0, "kind": 7}, {"mass": 1.0, "kind": [0, 1]}):
        cases.append((sp.Particles.create, {"x": x, "rho0": 1000.0, **kw}))
    cases.append((sp.Particles.create, {"x": bad_x, "mass": 1.0, "rho0": 1000.0}))
    cases.append((sp.Particles.create, {"x": x, "mass": 1.0, "rho0": -5.0}))
    return cases


GEN_CASES = _gen_cases()


@pytest.mark.parametrize("k", range(len(GEN_CASES)))
def test_particles_and_generators(k):
    fn, kw = GEN_CASES[k]
    assert_clean_error(fn, **kw)


# --- the CLI ----------------------------------------------------------------------------------------

def _as_text(v) -> str:
    if isinstance(v, float) and math.isnan(v):
        return "nan"
    return str(v)


@FUZZ
@given(data=st.data())
def test_cli_bad_set_exits_2(data):
    from sphlab.cli import main
    name = data.draw(st.sampled_from(SCENES), label="scene")
    cls = REGISTRY[name]
    table = cls.param_table()
    form = data.draw(st.sampled_from(["value", "value", "value", "noequals", "unknown", "option"]), label="form")
    if form == "value":
        pname = data.draw(st.sampled_from(sorted(table)), label="parameter")
        p = table[pname]
        value = data.draw(bad_param_value(p).filter(lambda v: not (p.kind == "str" and isinstance(v, str) and
                                                                   v.strip() in (p.choices or ()))), label="value")
        text = _as_text(value)
        if p.kind == "bool" and text.lower() in ("1", "0", "true", "false", "yes", "no", "on", "off"):
            text = "maybe"
        if p.kind == "str" and text.strip() in (p.choices or ()):
            return
        argv = ["run", name, "--set", f"{pname}={text}"]
    elif form == "noequals":
        argv = ["run", name, "--set", data.draw(st.text(min_size=1, max_size=8).filter(lambda s: "=" not in s))]
    elif form == "unknown":
        key = data.draw(st.from_regex(r"[a-z_]{1,8}", fullmatch=True).filter(lambda s: s not in table))
        argv = ["run", name, "--set", f"{key}=1"]
    else:
        argv = ["run", name, *data.draw(st.sampled_from([["--checkpoint-every", "x"], ["--snapshots", "1.5"],
                                                         ["--checkpoint-every", "0", "--out", "/nonexistent/x"],
                                                         ["--bogus-flag"], ["--resume"]]))]
    with mock.patch.object(cls, "build", side_effect=AssertionError(f"validation let {argv} through")):
        try:
            rc = main(argv)
        except SystemExit as exc:                 # argparse's own usage errors
            rc = exc.code
    assert rc == 2, argv
