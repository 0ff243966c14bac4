"""The numbers of a capillary sweep: case samples, quasi-static angles θs (deg), Eq. 2 fits and their tables."""
from __future__ import annotations

import glob
import json
import os
import warnings
from dataclasses import dataclass

import numpy as np

from ...errors import ParameterError
from ...measure import cos_difference, fit_power_law
from ...validation import check_choice


@dataclass
class CaseSamples:
    """Steady-window samples of one capillary run."""

    direction: str
    speed: float
    eta_star: float
    eta: float
    ca: np.ndarray
    theta: np.ndarray
    theta_mean: float
    ca_mean: float
    #: the angle (deg) of the start state and how it was made ("quasi_static": a static advancing/receding angle)
    theta_start: float = float("nan")
    start: str = "relaxed"
    #: True: the samples come from a steady window; None: a record that does not say (runs that are not steady are
    #: no samples: :func:`unsteady_runs`)
    steady: bool | None = None
    #: the run's F_vis force balance (N/m, m/s; ``sphlab.studies.capillary_protocol.shear_balance``),
    #: None for older records
    shear: dict | None = None
    #: the seed of the start's initial disorder (the record's ``params["seed"]``), None where not recorded
    seed: int | None = None

    @property
    def start_key(self) -> tuple:
        """Which start the run left: its seed and the start's exact static angle (runs from one
        start share ``theta_start`` to the last digit; the seed keeps two starts apart should their angles coincide).
        """
        return (self.seed, self.theta_start)


def load_records(path: str) -> list[dict]:
    """Case records of a sweep directory (or a ``results.json``).

    A directory's finished case files under ``cases/`` are read too, so that sweeps run one after another into
    it are analysed together; a case is taken once, by its id, from its case file where there is one (newer than
    the table).
    """
    records: dict = {}
    if os.path.isdir(path):
        table = os.path.join(path, "results.json")
        cases_dir = os.path.join(path, "cases")
        files = sorted(glob.glob(os.path.join(cases_dir, "*.json"))) if os.path.isdir(cases_dir) else []
    else:
        table, files = path, []
    if not os.path.isfile(table) and not files:
        raise ParameterError(f"no sweep results at {path}")
    if os.path.isfile(table):
        try:
            with open(table) as fh:
                rows = json.load(fh)
        except (OSError, ValueError) as exc:
            raise ParameterError(f"{table}: unreadable sweep table ({exc})") from None
        except RecursionError:
            raise ParameterError(f"{table}: unreadable sweep table (JSON nested too deeply to be a table of "
                                 "case records)") from None
        if not isinstance(rows, list) or not all(isinstance(r, dict) for r in rows):
            raise ParameterError(f"{table}: a sweep table is a JSON list of case records (objects), got "
                                 f"{type(rows).__name__}")
        for k, r in enumerate(rows):
            records[r.get("id", k)] = r
    for f in files:
        try:
            with open(f) as fh:
                r = json.load(fh)
        except (OSError, ValueError, RecursionError):
            continue                      # damaged (or nested too deeply to be a record): skip it
        if not isinstance(r, dict):
            warnings.warn(f"{f}: not a case record (a JSON {type(r).__name__}); skipped", stacklevel=2)
            continue
        records[r.get("id", f)] = r       # a case file is written as its case finishes: newer than the table
    return list(records.values())


#: the force-balance fields of a capillary record (see ``sphlab.studies.capillary_protocol.shear_balance``)
SHEAR_KEYS = ("fvis_wall", "fvis_contact", "fvis_drag", "fvis_slip", "wall_slip", "young_imbalance")


def _finished(records: list[dict]):
    """(record, measured) of each finished capillary case."""
    for r in records:
        if isinstance(r, dict) and r.get("status") == "ok" and r.get("scene") == "capillary" \
                and isinstance(r.get("measured", {}), dict):
            yield r, r.get("measured", {})


def samples(records: list[dict]) -> list[CaseSamples]:
    """The finished capillary cases with steady-window samples; a run that is not steady (``steady`` False: its
    angle drifts, or its meniscus never settled) is left out (:func:`unsteady_runs` lists it), and a malformed
    record (a missing or non-numeric field, unequal or non-finite series, an unknown direction) is skipped with a
    warning naming it.
    """
    out = []
    for r, m in _finished(records):
        if m.get("steady") is False or m.get("theta") is None or not m.get("steady_ca"):
            continue
        try:
            out.append(_case_samples(r, m))
        except (KeyError, TypeError, ValueError) as exc:
            warnings.warn(f"case {r.get('id', '?')}: malformed record ({exc}); skipped", stacklevel=2)
    return out


def unsteady_runs(records: list[dict]) -> list[dict]:
    """The finished capillary runs that are not steady, left out of every fit: ``id``, ``seed`` (of the start),
    ``direction``, ``speed`` (m/s), ``eta_star`` (Pa·s) and the angle's ``theta_drift`` (deg over the window),
    ``theta_drift_rate`` (deg/s) and ``theta_noise`` (deg, 1 σ of the drift); None where the record does not carry
    them."""
    keys = ("direction", "speed", "eta_star", "theta_drift", "theta_drift_rate", "theta_noise")
    return [{"id": r.get("id"), "seed": (r.get("params") or {}).get("seed"), **{k: m.get(k) for k in keys}}
            for r, m in _finished(records) if m.get("steady") is False]


def too_few_steady(speeds: int, unsteady: int) -> str:
    """The one line for a power law not fitted: steady runs at ``speeds`` speeds (Eq. 2 needs 2), ``unsteady`` runs
    left out as not steady."""
    left = f", {unsteady} run{'s' if unsteady != 1 else ''} not steady left out" if unsteady else ""
    todo = "run the unsteady ones longer (travel) or loosen steady_tol" if unsteady else "sweep at least two speeds"
    return f"no power-law fit: steady runs at {speeds} speed(s){left}; Eq. 2 needs 2: {todo}"


def _in_group(run: dict, direction: str, eta_star: float) -> bool:
    """Whether a run (an :func:`unsteady_runs` entry or a :func:`fit_table` row) is of ``direction`` and η*."""
    return run["direction"] == direction and isinstance(run["eta_star"], (int, float)) \
        and bool(np.isclose(run["eta_star"], eta_star))


def unfitted_notes(rows: list[dict], unsteady: list[dict]) -> list[str]:
    """A line for each direction and η* (Pa·s) whose runs are all unsteady (:func:`unsteady_runs`), so that
    :func:`fit_table` has no row for it."""
    groups: dict = {}
    for u in unsteady:
        if isinstance(u["eta_star"], (int, float)):
            groups[(u["direction"], u["eta_star"])] = groups.get((u["direction"], u["eta_star"]), 0) + 1
    return [f"{d} eta*={es:g}: {too_few_steady(0, n)}" for (d, es), n in sorted(groups.items(), key=str)
            if not any(_in_group(r, d, es) for r in rows)]


def _case_samples(r: dict, m: dict) -> CaseSamples:
    def number(key: str, d: dict = m) -> float:
        if key not in d:
            raise KeyError(f"no {key!r}")
        try:
            return float(d[key])
        except (TypeError, ValueError):
            raise ValueError(f"{key!r} = {d[key]!r} is not a number") from None
    params = r.get("params", {})
    if not isinstance(params, dict):
        raise TypeError("'params' is not a mapping")
    direction = m.get("direction")
    if direction not in ("advance", "recede"):
        raise ValueError(f"'direction' = {direction!r}, valid: advance, recede")
    ca, theta = (np.asarray(m.get(k), dtype=float) for k in ("steady_ca", "steady_theta"))
    if ca.ndim != 1 or ca.shape != theta.shape:
        raise ValueError(f"'steady_ca' and 'steady_theta' must be series of equal length, got shapes {ca.shape} "
                         f"and {theta.shape}")
    if not (np.isfinite(ca).all() and np.isfinite(theta).all()):
        raise ValueError("'steady_ca' / 'steady_theta' hold non-finite samples")
    ts, seed = m.get("theta_start"), params.get("seed")
    return CaseSamples(direction, number("speed"), number("eta_star"),
                       number("eta", params) if "eta" in params else 0.04, ca, theta, number("theta"),
                       number("Ca"), float("nan") if ts is None else number("theta_start"), m.get("start", "relaxed"),
                       m.get("steady"),
                       {k: m[k] for k in SHEAR_KEYS if m.get(k) is not None} if "fvis_wall" in m else None,
                       None if seed is None else int(seed))


@dataclass
class _Point:
    speed: float
    ca_mean: float
    theta_mean: float
    n: int


def quasi_static(cases: list[CaseSamples], direction: str, eta_star: float | None = None,
                 eta: float | None = None) -> tuple[float, str]:
    """θs (deg) for ``direction`` and the method used (a string).

    Where every selected case started from a quasi-static step (``start="quasi_static"``), θs is that measured
    static angle (their mean). Otherwise the mean angle at the slowest substrate speed (runs at one speed
    averaged into one point) of that direction (and η*, η where given); where its Ca is above 1e-4 and the two
    slowest speeds, ≥ 0.3 decades of Ca apart, show the expected trend (θ rising with Ca when advancing, falling
    when receding), extrapolated to Ca = 1e-6 along a straight line in log10 Ca.
    """
    sel = [c for c in cases if c.direction == direction and (eta_star is None or np.isclose(c.eta_star, eta_star))
           and (eta is None or np.isclose(c.eta, eta))]
    if not sel:
        raise ParameterError(f"no {direction} cases" + (f" with eta*={eta_star}" if eta_star is not None else "")
                             + (f" with eta={eta}" if eta is not None else ""))
    static = [c.theta_start for c in sel if c.start == "quasi_static" and np.isfinite(c.theta_start)]
    if static and len(static) == len(sel):
        return float(np.mean(static)), (f"static {direction} angle after a quasi-static step of the substrate "
                                        f"(start='quasi_static', {len(static)} runs)")
    # one point per substrate speed (runs at one speed with several eta* are averaged): two runs at
    # the same speed differ in Ca only by noise, and a line through them would extrapolate noise
    speeds = sorted({c.speed for c in sel})
    pts = []
    for v in speeds:
        cs = [c for c in sel if c.speed == v]
        pts.append(_Point(v, float(np.mean([c.ca_mean for c in cs])), float(np.mean([c.theta_mean for c in cs])),
                          len(cs)))
    pts.sort(key=lambda q: q.ca_mean)
    slow = pts[0]
    runs = f"{slow.n} run{'s' if slow.n > 1 else ''}"
    if slow.ca_mean <= 1e-4 or len(pts) == 1:
        return slow.theta_mean, (f"mean angle of the slowest speed ({slow.speed:g} m/s, Ca {slow.ca_mean:.2g}, "
                                 f"{runs})")
    a, b = pts[0], pts[1]
    la, lb = np.log10(max(a.ca_mean, 1e-12)), np.log10(max(b.ca_mean, 1e-12))
    if lb - la < 0.3:
        return a.theta_mean, f"mean angle of the slowest speed ({a.speed:g} m/s, {runs}); too close to the next to extrapolate"
    slope = (b.theta_mean - a.theta_mean) / (lb - la)
    if (direction == "advance" and slope <= 0) or (direction == "recede" and slope >= 0):
        # no rate dependence of the expected sign: extrapolating would invent one
        return slow.theta_mean, (f"mean angle of the slowest speed ({slow.speed:g} m/s, Ca {slow.ca_mean:.2g}, "
                                 f"{runs}); "
                                 f"the two slowest speeds show no {direction} trend to extrapolate")
    # extrapolate to Ca = 1e-6 (the paper's rate-independent regime)
    th = a.theta_mean + slope * (-6.0 - la)
    return float(th), (f"extrapolated to Ca = 1e-6 along log10 Ca through the two slowest speeds "
                       f"(Ca {a.ca_mean:.2g}, {b.ca_mean:.2g})")


def _theta_s_of(cases: list[CaseSamples], direction: str, sel: list[CaseSamples]) -> tuple[float, str]:
    """θs for the cases ``sel`` of one η*: :func:`quasi_static` over every η* at their bulk viscosity η."""
    etas = {c.eta for c in sel}
    return quasi_static(cases, direction, eta=etas.pop() if len(etas) == 1 else None)


def power_law(cases: list[CaseSamples], direction: str, eta_star: float, theta_s: float | None = None,
              per: str = "sample", reference: str = "pooled"):
    """Fit Eq. 2 to the steady samples of ``direction`` at ``eta_star``; return (fit, θs, method).

    ``per="sample"`` fits every steady sample (Fig. 7); ``per="case"`` one point a run (mean Ca, mean θ), so the
    many slow-run samples whose |θ − θs| is noise do not flatten B. ``reference="start"`` measures every run
    against its own quasi-static start's angle (starts differ by more than the rate dependence,
    docs/dynamic_contact_angle.md); θs is then their mean. θs defaults to :func:`quasi_static` over that direction
    and bulk viscosity η at every η* (a static property: one slow run serves all η*, not other η).
    """
    check_choice("per", per, ("sample", "case"))
    check_choice("reference", reference, ("pooled", "start"))
    sel = [c for c in cases if c.direction == direction and np.isclose(c.eta_star, eta_star)]
    if not sel:
        raise ParameterError(f"no {direction} cases with eta* = {eta_star}")
    if reference == "start":
        if theta_s is not None:
            raise ParameterError("give theta_s or reference='start' (each run's own static angle), not both")
        ts, theta_s, method = _own_starts(sel)
    elif theta_s is None:
        theta_s, method = _theta_s_of(cases, direction, sel)
        ts = np.full(len(sel), theta_s)
    else:
        method, ts = "given", np.full(len(sel), theta_s)
    speeds = len({c.speed for c in sel})
    if speeds < 2:        # one speed: its samples' Ca spread is noise, not a rate dependence
        raise ParameterError(f"{direction} at eta* = {eta_star:g}: Eq. 2 needs steady runs at 2 speeds or more, got "
                             f"{speeds} (runs that are not steady are left out: run them longer or loosen steady_tol)")
    return fit_power_law(*_eq2_points(sel, ts, per)), theta_s, method


def _eq2_points(sel: list[CaseSamples], ts, per: str = "sample") -> tuple[np.ndarray, np.ndarray]:
    """Eq. 2's (Ca, |cos θd − cos θs|) of the runs ``sel`` against their static angles ``ts`` (deg, one a run):
    every steady sample (``per="sample"``) or one point a run, its mean Ca and mean θ (``per="case"``)."""
    if per == "case":
        return (np.array([c.ca_mean for c in sel]),
                np.abs(cos_difference(np.array([c.theta_mean for c in sel]), np.asarray(ts))))
    return (np.concatenate([c.ca for c in sel]),
            np.concatenate([np.abs(cos_difference(c.theta, t)) for c, t in zip(sel, ts)]))


def _own_starts(sel: list[CaseSamples]) -> tuple[np.ndarray, float, str]:
    """The static angle (deg) of each run's own quasi-static start, their mean, and the method string."""
    bad = [c for c in sel if c.start != "quasi_static" or not np.isfinite(c.theta_start)]
    if bad:
        raise ParameterError(f"reference='start' needs runs from a quasi-static start (start='quasi_static'); "
                             f"{len(bad)} of {len(sel)} runs have none")
    ts = np.array([c.theta_start for c in sel])
    return ts, float(ts.mean()), (f"each run against the static angle of its own start ({len(sel)} runs, starts "
                                  f"{ts.min():.1f}-{ts.max():.1f} deg)")


def summary_table(cases: list[CaseSamples]) -> list[dict]:
    """One row per case: direction, η* (Pa·s), speed (m/s), Ca, θ and its start's angle (deg), the start's seed,
    samples, whether a steady window was found, and the force balance where recorded (:data:`SHEAR_KEYS`, N/m and
    m/s).
    """
    return [{"direction": c.direction, "eta_star": c.eta_star, "speed": c.speed, "Ca": c.ca_mean, "seed": c.seed,
             "theta": c.theta_mean, "theta_start": c.theta_start, "n": int(c.ca.size), "steady": c.steady,
             **(c.shear or {})}
            for c in sorted(cases, key=lambda c: (c.direction, c.eta_star, c.speed))]


def ensemble_table(cases: list[CaseSamples]) -> list[dict]:
    """Runs from several starts, per direction, η* and speed: θ − θs of each run's own start, averaged.

    Each row: ``direction``, ``eta_star``, ``speed`` (m/s), ``Ca``, ``dtheta`` (deg, mean θ − θ_start),
    ``dtheta_se`` (its standard error; 0 for one run), ``runs``; where the same start and speed
    (:attr:`CaseSamples.start_key`) have an η* = 0 run, the paired F_vis effect ``paired`` (deg), ``paired_se``,
    ``pairs``; and the force balance's means with ``_se``: ``slip_ratio`` (``wall_slip``/speed),
    ``young_imbalance``, ``fvis_contact`` (N/m), None where no run has it.
    """
    def se(v: np.ndarray) -> float:
        return float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else 0.0

    def balance(at: list[CaseSamples], v: float) -> dict:
        out = {}
        for key, get in (("slip_ratio", lambda sh: None if sh.get("wall_slip") is None else sh["wall_slip"] / v),
                         ("young_imbalance", lambda sh: sh.get("young_imbalance")),
                         ("fvis_contact", lambda sh: sh.get("fvis_contact"))):
            x = np.array([y for c in at if c.shear and (y := get(c.shear)) is not None and np.isfinite(y)])
            out[key], out[f"{key}_se"] = (float(x.mean()), se(x)) if x.size else (None, None)
        return out

    rows = []
    for direction in ("advance", "recede"):
        zero = {(c.start_key, c.speed): c.theta_mean for c in cases if c.direction == direction and c.eta_star == 0}
        for es in sorted({c.eta_star for c in cases if c.direction == direction}):
            sel = [c for c in cases if c.direction == direction and c.eta_star == es]
            shift = _own_starts(sel)[0]
            for v in sorted({c.speed for c in sel}):
                at = [(c, d) for c, d in zip(sel, shift) if c.speed == v]
                dev = np.array([c.theta_mean - d for c, d in at])
                row = {"direction": direction, "eta_star": es, "speed": v,
                       "Ca": float(np.mean([c.ca_mean for c, _ in at])), "dtheta": float(dev.mean()),
                       "dtheta_se": se(dev), "runs": len(at), "paired": None, "paired_se": None, "pairs": 0,
                       **balance([c for c, _ in at], v)}
                if es > 0:
                    pair = np.array([c.theta_mean - zero[(c.start_key, v)] for c, _ in at
                                     if (c.start_key, v) in zero])
                    if pair.size:
                        row.update(paired=float(pair.mean()), paired_se=se(pair), pairs=int(pair.size))
                rows.append(row)
    return rows


def force_balance(cases: list[CaseSamples]) -> list[dict]:
    """F_vis against the change of the unbalanced Young force it causes, per case with F_vis.

    Each case with η* > 0 and its η* = 0 partner (same direction, speed and start): ``fvis_wall`` (N/m, one wetted
    wall, negative: resisting), ``d_young`` (N/m, the rise of γ (cos θs − cos θd) over the partner's) and
    ``ratio`` = d_young / −fvis_wall.
    """
    zero = {(c.direction, c.speed, c.start_key): c.shear for c in cases if c.eta_star == 0 and c.shear}
    rows = []
    for c in sorted(cases, key=lambda c: (c.direction, c.speed, c.eta_star)):
        z = zero.get((c.direction, c.speed, c.start_key))
        if c.eta_star <= 0 or not c.shear or z is None or c.shear.get("young_imbalance") is None \
                or z.get("young_imbalance") is None:
            continue
        f = c.shear["fvis_wall"]
        dy = c.shear["young_imbalance"] - z["young_imbalance"]
        rows.append({"direction": c.direction, "speed": c.speed, "eta_star": c.eta_star, "fvis_wall": f,
                     "fvis_contact": c.shear.get("fvis_contact"), "fvis_slip": c.shear.get("fvis_slip"),
                     "wall_slip": c.shear.get("wall_slip"),
                     "d_young": dy, "ratio": dy / -f if f < 0 else None})
    return rows


def _start_groups(sel: list[CaseSamples]) -> list[np.ndarray]:
    """Indices into ``sel`` of the runs of each start (:attr:`CaseSamples.start_key`), by the starts' angles."""
    keys = sorted({c.start_key for c in sel}, key=lambda k: (k[1], -1 if k[0] is None else k[0]))
    where = {k: n for n, k in enumerate(keys)}
    label = np.array([where[c.start_key] for c in sel], dtype=int)
    return [np.flatnonzero(label == n) for n in range(len(keys))]


def _start_bootstrap(sel: list[CaseSamples], ts: np.ndarray, n_boot: int = 200, seed: int = 0) -> dict:
    """Spread of A and B when the starts (:attr:`CaseSamples.start_key`) are resampled.

    ``ts``: each run's θs (deg). Returns ``starts`` and, with ≥ 3 of them, ``A_start_err``, ``B_start_err``
    (every sample) and ``A_case_start_err``, ``B_case_start_err`` (one point a run): the standard deviation over
    ``n_boot`` resamples (``default_rng(seed)``), the error of A, B where a start moves a run by more than noise.
    """
    groups = _start_groups(sel)
    out: dict = {"starts": len(groups)}
    for tag in ("", "_case"):
        out[f"A{tag}_start_err"] = out[f"B{tag}_start_err"] = None
    if len(groups) < 3:
        return out
    case_ca, case_dc = _eq2_points(sel, ts, "case")                       # each run's points, computed once
    runs = [_eq2_points([c], [t]) for c, t in zip(sel, ts)]
    rng = np.random.default_rng(seed)
    fits: dict = {"": [], "_case": []}
    for _ in range(n_boot):
        idx = np.concatenate([groups[g] for g in rng.integers(0, len(groups), len(groups))])
        points = {"_case": (case_ca[idx], case_dc[idx]),
                  "": (np.concatenate([runs[i][0] for i in idx]), np.concatenate([runs[i][1] for i in idx]))}
        for tag, (ca, dcos) in points.items():
            try:
                fit = fit_power_law(ca, dcos)
            except (ParameterError, ValueError, FloatingPointError):
                continue
            fits[tag].append((fit.A, fit.B))
    for tag, v in fits.items():
        if len(v) >= n_boot // 2:
            v = np.asarray(v)
            # a resample whose runs span little Ca leaves A (= e^intercept) unbounded: its spread is then inf
            with np.errstate(over="ignore", invalid="ignore"):
                out[f"A{tag}_start_err"] = float(v[:, 0].std(ddof=1))
                out[f"B{tag}_start_err"] = float(v[:, 1].std(ddof=1))
    return out


def fit_table(cases: list[CaseSamples], reference: str = "pooled", unsteady: list[dict] = ()) -> list[dict]:
    """A, B (± standard errors) per direction and η* (paper Fig. 12), with the runs' rate dependence.

    Each row: ``theta_s`` and its method; ``span`` = mean θ − θs at the fastest minus the slowest speed and
    ``max_dev`` = the largest |θ − θs| (deg), the Fig. 6 acceptance figures (≥ 10° with F_vis, ±4° without);
    ``A``, ``B``, ``r2``, ``n`` (with ``*_err``) fit every sample, ``A_case`` ... one point a run (None where no
    law fits, e.g. a single speed). ``reference="start"`` (:func:`power_law`) adds ``starts``, the errors from
    resampling the starts (:func:`_start_bootstrap`) and :func:`_start_rate_dependence`. ``unsteady``
    (:func:`unsteady_runs`) counts each row's runs left out as not steady (``unsteady``); a row fitted no law for
    want of steady speeds says so in ``note`` (:func:`too_few_steady`), else None.
    """
    check_choice("reference", reference, ("pooled", "start"))
    rows = []
    for direction in ("advance", "recede"):
        for es in sorted({c.eta_star for c in cases if c.direction == direction}):
            sel = sorted((c for c in cases if c.direction == direction and np.isclose(c.eta_star, es)),
                         key=lambda c: c.speed)
            try:
                if reference == "start":
                    ts, theta_s, method = _own_starts(sel)
                else:
                    theta_s, method = _theta_s_of(cases, direction, sel)
                    ts = np.full(len(sel), theta_s)
            except ParameterError:
                continue
            dev = np.array([c.theta_mean for c in sel]) - ts
            speed = np.array([c.speed for c in sel])
            row = {"direction": direction, "eta_star": es, "theta_s": theta_s, "theta_s_method": method,
                   "span": float(dev[speed == speed.max()].mean() - dev[speed == speed.min()].mean()),
                   "max_dev": float(np.abs(dev).max()), "speeds": len(set(speed.tolist())), "runs": len(sel),
                   "unsteady": sum(_in_group(u, direction, es) for u in unsteady), "note": None}
            if row["speeds"] < 2:
                row["note"] = too_few_steady(row["speeds"], row["unsteady"])
            for per, tag in (("sample", ""), ("case", "_case")):
                row.update({f"A{tag}": None, f"A{tag}_err": None, f"B{tag}": None, f"B{tag}_err": None,
                            f"r2{tag}": None, f"n{tag}": 0})
                if row["speeds"] < 2:       # one speed: its samples' Ca spread is noise, not a rate dependence
                    continue
                try:
                    fit, _, _ = power_law(cases, direction, es, per=per, reference=reference,
                                          theta_s=None if reference == "start" else theta_s)
                    row.update({f"A{tag}": fit.A, f"A{tag}_err": fit.A_err, f"B{tag}": fit.B,
                                f"B{tag}_err": fit.B_err, f"r2{tag}": fit.r2, f"n{tag}": fit.n})
                except (ParameterError, ValueError, FloatingPointError):
                    pass
            if reference == "start":
                row.update(_start_bootstrap(sel, ts))
                row.update(_start_rate_dependence(sel, dev, speed))
            rows.append(row)
    return rows


def _start_rate_dependence(sel: list[CaseSamples], dev: np.ndarray, speed: np.ndarray) -> dict:
    """The Fig. 6 figures start by start (deg): ``span_starts`` (fastest minus slowest
    speed, per start that ran both), ``max_dev_mean`` (largest |mean over starts of θ − θs|), ``runs_beyond_4``.
    """
    lo, hi = speed.min(), speed.max()
    spans = []
    for group in _start_groups(sel):
        slow, fast = group[speed[group] == lo], group[speed[group] == hi]
        if slow.size and fast.size:
            spans.append(float(dev[fast].mean() - dev[slow].mean()))
    means = [float(dev[speed == v].mean()) for v in np.unique(speed)]
    return {"span_starts": spans, "max_dev_mean": float(np.max(np.abs(means))),
            "runs_beyond_4": int(np.sum(np.abs(dev) > 4.0))}


def eta_star_trend(rows: list[dict], direction: str = "advance") -> dict:
    """Do A and B grow with η* (paper Fig. 12)? Per fitted quantity of :func:`fit_table`'s rows.

    For ``A``, ``B``, ``A_case``, ``B_case`` over ≥ 3 η* of ``direction``: the slope of a straight line in η*
    weighted by 1/err² (err: the fit's error, or the larger start-resampling spread), its error, ``sigma`` =
    slope/error, Spearman's ``spearman`` and ``spearman_p``.
    """
    from scipy.stats import spearmanr
    out: dict = {}
    sel = sorted((r for r in rows if r["direction"] == direction), key=lambda r: r["eta_star"])
    for key in ("A", "B", "A_case", "B_case"):
        rr = [r for r in sel if r.get(key) is not None and r.get(f"{key}_err") is not None]
        if len(rr) < 3:
            continue
        x = np.array([r["eta_star"] for r in rr])
        y = np.array([r[key] for r in rr])
        e = np.array([max(r[f"{key}_err"], r.get(f"{key}_start_err") or 0.0) for r in rr])
        (slope, _), cov = np.polyfit(x, y, 1, w=1.0 / np.maximum(e, 1e-12), cov="unscaled")   # w: 1/sigma
        slope, err = float(slope), float(np.sqrt(cov[0, 0]))
        rho, p = spearmanr(x, y) if np.ptp(y) > 0 else (float("nan"), float("nan"))   # constant: no ranking
        out[key] = {"slope": slope, "slope_err": err, "sigma": slope / err, "spearman": float(rho),
                    "spearman_p": float(p), "eta_stars": len(rr)}
    return out


def collapse_groups(cases: list[CaseSamples]) -> dict[float, list[float]]:
    """η*/η ratios run at two or more bulk viscosities η: ``{ratio: [η, ...]}`` (paper Fig. 13)."""
    by_ratio: dict[float, set] = {}
    for c in cases:
        if c.eta_star > 0 and c.eta > 0:
            by_ratio.setdefault(round(c.eta_star / c.eta, 12), set()).add(c.eta)
    return {r: sorted(etas) for r, etas in sorted(by_ratio.items()) if len(etas) > 1}
