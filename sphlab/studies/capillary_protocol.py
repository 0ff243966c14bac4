"""The capillary experiment's protocols (paper §3.2): cached starts and the F_vis force balance.

:class:`Capillary`, the ``capillary`` scene, is the tube of :mod:`sphlab.scenes.capillary` started from a cached
relaxed meniscus or quasi-static step (:meth:`Capillary.state_key` hashes the parameters they depend on), with
Eq. 19's force on each wall recorded (:meth:`Capillary.wall_shear`) and set against the unbalanced Young force
(:func:`shear_balance`).
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import warnings

import numpy as np

from ..boundaries import MovingWall
from ..errors import ParameterError
from ..observers import TimeSeries
from ..particles import Particles
from ..scenes import Param, Quantity, register
from ..scenes import wetting_model as wm
from ..scenes.capillary import SUBSTRATE_TAG, CapillaryTube
from ..solver import Solver

#: further parameter sets of the tube (pass them as parameters: ``Capillary(**PARAMETER_SETS["coarse_w74"])``,
#: ``--set wall_spacing=0.74 --set alpha2=5.3e-4``); docs/dynamic_contact_angle.md
PARAMETER_SETS = {
    # smooth walls (Eq. 19 the only tangential wall force), alpha2 for a static meniscus amid the paper's hysteresis
    # window (57.7-67.3 deg from seeds 1-5; paper 59.8 / 69.5): docs/dynamic_contact_angle.md, *Wall models compared*
    # (both sets read eta_star at Table 1's L0 and run it with its slip length, as the Fig. 6 experiment does)
    "coarse_smooth": {"preset": "coarse", "wall_model": "smooth", "alpha2": 6.4e-4, "eta_star_scaling": "slip_length"},
    # the wall lattice at 0.74 L0 (substrate at W/32 = 0.75 L0) and its alpha2: a static hysteresis of 4-8 deg and
    # without F_vis a receding dip <= 2.9 deg where 0.76 L0 sticks and slips (docs/dynamic_contact_angle.md, Fig. 6)
    "coarse_w74": {"preset": "coarse", "wall_spacing": 0.74, "alpha2": 5.3e-4, "eta_star_scaling": "slip_length"},
}

#: raised when the geometry or a protocol changes in a way the parameters do not show (no older state is reused)
STATE_VERSION = 2
#: the same for the quasi-static start alone (3: its file keeps the angles sampled over the rest)
START_VERSION = 3


@contextlib.contextmanager
def state_lock(path: str | None):
    """Hold an exclusive lock on ``path + ".lock"`` (Unix ``flock``) while a cached state is read or made.

    A second process asking for the same state waits until the first has saved it, then reads it. Where no lock
    can be taken (no ``fcntl``, a read-only cache folder) the state is made without one: at worst twice, each
    copy written atomically.
    """
    try:
        import fcntl
    except ImportError:                     # not Unix
        fcntl = None
    fd = None
    if path and fcntl is not None:
        try:
            os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
            fd = os.open(path + ".lock", os.O_RDWR | os.O_CREAT, 0o644)
            fcntl.flock(fd, fcntl.LOCK_EX)
        except OSError:
            if fd is not None:
                os.close(fd)
            fd = None
    try:
        yield
    finally:
        if fd is not None:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)


@register
class Capillary(CapillaryTube):
    """The capillary tube (paper Fig. 1c, Table 1) with the experiment's cached starts and F_vis diagnostics."""

    params = CapillaryTube.params + (
        Param("start", "quasi_static", "", "relaxed: every run starts from the one relaxed meniscus; quasi_static: "
              "from the static meniscus a slow step of the substrate in the run's direction leaves (one per "
              "direction, cached; its angle is the static advancing/receding angle)", kind="str",
              choices=("relaxed", "quasi_static"), affects="run"),
        Param("qs_travel", 4.0, "L0", "substrate travel of the quasi-static step (units of L0)", lo=0.5, hi=8.0,
              affects="start"),
        Param("qs_speed", 1.0e-2, "m/s", "substrate speed of the quasi-static step", lo=1e-5, hi=0.1,
              affects="start"),
        Param("qs_rest", 0.015, "s", "rest after the quasi-static step (damped over its first half)", lo=0.0, hi=1.0,
              affects="start"),
        Param("qs_window", 0.5, "", "the start's angle theta_start is the mean of the meniscus sampled every "
              "sample_dt over this last fraction of the rest (0.5: its undamped half; 0: the final state alone)",
              lo=0.0, hi=1.0, affects="start"),
        Param("shear_band", 6.0, "L0", "F_vis diagnostic: the contact-line part is the force on liquid particles "
              "within this height below the wall's highest wetting particle", lo=0.0, lo_open=True, hi=200.0,
              affects="run"),
        Param("cache", "auto", "", "relaxed-state cache directory ('auto': ~/.cache/sphlab; 'none': off)",
              kind="str", affects="run"),
    )
    quantities = CapillaryTube.quantities[:1] + (
        Quantity("theta_start", "static angle of the start (quasi-static advancing)", "deg", paper=69.53,
                 source="3.2, quasi-static advancing", when=(("start", "quasi_static"), ("direction", "advance"),
                                                             ("alpha2", 5.69e-4))),
        Quantity("theta_start", "static angle of the start (quasi-static receding)", "deg", paper=59.82,
                 source="3.2, quasi-static receding", when=(("start", "quasi_static"), ("direction", "recede"),
                                                            ("alpha2", 5.69e-4))),
        Quantity("theta_start_sd", "scatter (1 sigma) of the start's angle over the rest window", "deg"),
        Quantity("theta_start_samples", "meniscus samples behind the start's angle", ""),
        Quantity("theta_start_end", "angle of the start's final state alone", "deg"),
    ) + CapillaryTube.quantities[1:] + (
        Quantity("start", "start state"),
        Quantity("fvis_wall", "F_vis on the wetted wall (per wall, along the motion)", "N/m"),
        Quantity("fvis_contact", "F_vis on the contact-line region", "N/m"),
        Quantity("fvis_drag", "F_vis drag magnitude", "N/m"),
        Quantity("fvis_slip", "F_vis share against the slip", ""),
        Quantity("wall_slip", "slip speed of the wall layer / substrate speed", ""),
        Quantity("young_imbalance", "gamma (cos theta_s - cos theta_d), along the motion", "N/m"),
    )

    def check(self):
        super().check()
        p = self.p
        if p.cache not in ("auto", "none"):
            if not p.cache.strip():
                raise ParameterError("cache must be 'auto', 'none' or a directory, got ''")
            if os.path.exists(p.cache) and not os.path.isdir(p.cache):
                raise ParameterError(f"cache must be 'auto', 'none' or a directory; {p.cache!r} is a file")

    # --- cached starts -----------------------------------------------------------
    def state_key(self, stage: str = "all") -> str:
        """Hash (12 hex digits) of every parameter a cached start state depends on.

        ``stage="all"``: the relaxed meniscus, i.e. the parameters declared with ``affects="all"``;
        ``"start"``: the quasi-static start, those and the ``affects="start"`` ones. The artificial viscosity
        enters as the α the relaxation runs with (``av_from_eta`` derives it from ``eta``), and the thermostat's
        rate and range, and the repulsive core, only when they are on.
        """
        p = self.p
        stages = ("all",) if stage == "all" else ("all", "start")
        d = {name: p[name] for name, prm in self.param_table().items() if prm.affects in stages}
        d["av_alpha"] = self.av_alpha
        for name in wm.idle_params(p):             # an optional component that is off: the keys stay as without it
            d.pop(name, None)
        d["version"] = STATE_VERSION
        if stage != "all":
            d["start_version"] = START_VERSION
        return hashlib.sha1(json.dumps(d, sort_keys=True).encode()).hexdigest()[:12]

    def _cache_file(self, name: str) -> str | None:
        """Path of a cached state file ``name`` (None with ``cache="none"``)."""
        p = self.p
        if p.cache == "none":
            return None
        base = os.path.expanduser("~/.cache/sphlab/capillary") if p.cache == "auto" else p.cache
        return os.path.join(base, name)

    def _cached_state(self, name: str, meta: dict, make) -> tuple[Particles, dict]:
        """Particles and metadata of the cached state file ``name``, or of ``make()`` (a solver that has run and
        the metadata it adds), saved there. Processes that need the same state at once (a sweep's workers) make
        it once: the others wait for it (:func:`state_lock`)."""
        path = self._cache_file(name)
        with state_lock(path):
            return self._cached_state_locked(path, meta, make)

    def _cached_state_locked(self, path: str | None, meta: dict, make) -> tuple[Particles, dict]:
        from ..errors import SnapshotError
        from ..io import load_snapshot, save_snapshot
        if path and os.path.isfile(path):
            try:
                P, _, _, saved = load_snapshot(path)
                return P, saved
            except SnapshotError as exc:
                raise SnapshotError(f"the capillary start cache file {path} is unreadable ({exc}); it is a cache: "
                                    f"delete it (rm {path}) to have the start recomputed, or run with "
                                    "--set cache=none") from None
        solver, extra = make()
        meta = {"scene": "capillary", **meta, **extra}
        if path:
            try:
                save_snapshot(path, solver, meta=meta)
            except OSError as exc:              # the state is computed: use it, uncached, rather than lose it
                warnings.warn(f"could not cache the capillary start in {path}: {exc}; continuing without the "
                              f"cache", stacklevel=2)
        return solver.particles, meta

    def relaxed_state(self) -> Particles:
        """The static meniscus every run starts from (:meth:`relax`, cached on disk)."""
        key = self.state_key()
        return self._cached_state(f"relaxed_{key}.npz", {"relax_key": key}, lambda: (self.relax(), {}))[0]

    def start_state(self) -> Particles:
        """The relaxed meniscus, or (``start="quasi_static"``) the static one after a slow step of the substrate
        in the run's direction (cached on disk): ``qs_travel`` L0 at ``qs_speed`` without F_vis (every η* of a
        sweep shares it), then ``qs_rest`` (damped over its first half). The line has advanced or receded and
        pinned: this state's angle is the static advancing or receding angle (the model's hysteresis), measured
        as the mean over the last ``qs_window`` of the rest (:func:`rest_angle`)."""
        p = self.p
        P = self.relaxed_state()
        self._rest_angles = None
        if p.start == "relaxed":
            return P
        key = self.state_key("start")
        P, meta = self._cached_state(f"static_{p.direction}_{key}.npz", {"start": "quasi_static", "key": key},
                                     lambda: self._quasi_static_step(P))
        self._rest_angles = meta.get("rest_angles")
        return P

    def _quasi_static_step(self, P: Particles) -> tuple[Solver, dict]:
        from ..forces.damping import RelaxationDamping
        p = self.p
        kernel = self._kernel()
        t_move = p.qs_travel * p.L0 / p.qs_speed
        forces = self.forces(kernel, relax=True)
        if p.qs_rest > 0 and p.damping > 0:
            forces.append(RelaxationDamping(p.damping, t_move + 0.5 * p.qs_rest, t_start=t_move))
        solver = self._solver(P, kernel, forces,
                              [MovingWall(SUBSTRATE_TAG, self._substrate_velocity(p.qs_speed), t_stop=t_move)],
                              "capillary-quasi-static-step")
        t_end = t_move + p.qs_rest
        self.walls_x = (0.0, self.tube_width)
        rest = TimeSeries({"meniscus": self.meniscus}, interval=p.sample_dt)
        solver.run(t_end=t_end, callbacks=[rest] if p.qs_window > 0 else ())
        solver.particles.v[:] = 0.0
        t_window = t_end - p.qs_window * p.qs_rest - 1e-9 * t_end
        angles = [[t, m["left"], m["right"]] for t, m in zip(rest.data["t"], rest.data["meniscus"]) if t >= t_window]
        if not angles or angles[-1][0] < solver.t:       # the final state is always one of the samples
            m = self.meniscus(solver)
            angles.append([solver.t, m["left"], m["right"]])
        return solver, {"rest_angles": _json_floats(angles)}

    def build(self) -> Solver:
        solver = super().build()
        self.theta_start_end = self.theta_start
        self.theta_start_sd, self.theta_start_samples = float("nan"), int(np.isfinite(self.theta_start))
        if self._rest_angles is not None:
            self.theta_start, self.theta_start_sd, self.theta_start_samples = rest_angle(self._rest_angles)
        return solver

    # --- force-balance diagnostics ---------------------------------------------
    def wall_shear(self, solver) -> dict:
        """The interfacial viscous force (Eq. 19) on the liquid and the wall layer's slip, per wall, now.

        ``left``/``right``: its along-wall component (N/m, + = up) summed over the liquid of the wall's Eq. 19
        pairs (r <= L0); ``*_cl``: the part within ``shear_band`` L0 below the highest of them (the contact-line
        region); ``*_drag``: the pairs' summed drag coefficients (N·s/m², 0 without F_vis); ``*_slip``: their
        contact-weighted relative velocity along the wall (m/s; NaN without such pairs: smooth walls search them
        only for F_vis). Read from the solver's last pair geometry: one pair pass per sample, not per step.
        """
        out = {k: 0.0 for k in ("left", "right", "left_cl", "right_cl", "left_drag", "right_drag",
                                "left_slip", "right_slip")}
        fv = self._eq19(solver)
        pairs = fv.slip_pairs(solver.ctx) if solver.ctx is not None else None
        if pairs is None:                 # no wall-layer pairs (e.g. smooth walls at eta* = 0 search none)
            out["left_slip"] = out["right_slip"] = float("nan")
            return out
        i, j, dvt = pairs
        P = solver.particles
        coef = fv.drag_coefficients(j, P)
        w = fv.contact_weights(j, P)
        nx = P.fields["normal"][j, 0]
        band = self.p.shear_band * self.p.L0
        for side, on in (("left", nx > 0.5), ("right", nx < -0.5)):   # the left wall's normal points to +x
            if not on.any():
                continue
            y = P.x[i[on], 1]
            F = -coef[on] * dvt[on, 1]
            out[side] = float(F.sum())
            out[side + "_drag"] = float(coef[on].sum())
            out[side + "_cl"] = float(F[y >= y.max() - band].sum())
            out[side + "_slip"] = float(np.sum(w[on] * dvt[on, 1]) / np.sum(w[on]))
        return out

    def _eq19(self, solver):
        """This run's Eq. 19 set up on ``solver``'s particles for :meth:`wall_shear` (not the solver's own, which
        drops it at η* = 0: the diagnostic reads its pairs and contact weights with or without F_vis)."""
        from ..forces.interfacial_viscosity import InterfacialViscosity
        cached = getattr(self, "_eq19_for", None)
        if cached is None or cached[0] is not solver:
            fv = InterfacialViscosity(self.eta_star_applied, self.p.L0)
            fv.setup(solver.particles, solver.kernel, solver.eos)
            self._eq19_for = (solver, fv)
        return self._eq19_for[1]

    def probes(self) -> dict:
        return {**super().probes(), "wall_shear": self.wall_shear}

    def measure(self, solver) -> dict:
        out = super().measure(solver)
        out["start"] = self.p.start
        out.update(theta_start_end=self.theta_start_end, theta_start_sd=self.theta_start_sd,
                   theta_start_samples=self.theta_start_samples)
        if "steady_t" in out:
            out.update(shear_balance(self._series.data["t"], self._series.data["wall_shear"], out["steady_t"],
                                     out["theta"], out["theta_start"], self.p.direction, self.p.gamma))
        return out


def _json_floats(rows: list) -> list:
    """``rows`` with NaN as None (the snapshot's metadata is JSON)."""
    return [[None if not np.isfinite(v) else float(v) for v in r] for r in rows]


def rest_angle(rows) -> tuple[float, float, int]:
    """The static angle of a quasi-static start from its rest samples: ``(mean, sd, n)`` in deg.

    ``rows``: ``[t, left, right]`` per sample (s, deg, deg; None or NaN where a wall's angle could not be fitted).
    Each sample's angle is the mean of its finite walls; the start's angle is the mean over the samples (NaN
    and n = 0 when none has one) and sd their scatter (1 σ, NaN below two samples): a pinned line gives the
    angle of its final state, a liquid whose meniscus fluctuates the middle of its scatter.
    """
    a = np.array([[np.nan if v is None else v for v in r[1:]] for r in rows], dtype=float).reshape(-1, 2)
    ok = np.isfinite(a)
    per = np.where(ok.any(axis=1), np.nansum(np.where(ok, a, 0.0), axis=1) / np.maximum(ok.sum(axis=1), 1), np.nan)
    per = per[np.isfinite(per)]
    if per.size == 0:
        return float("nan"), float("nan"), 0
    return float(per.mean()), float(per.std(ddof=1)) if per.size > 1 else float("nan"), int(per.size)


def shear_balance(t, shear, t_steady, theta, theta_s, direction: str, gamma: float) -> dict:
    """Mean F_vis per wall over the measured samples, against the unbalanced Young force.

    ``t``, ``shear``: a run's sample times (s) and :meth:`Capillary.wall_shear` records; ``t_steady``: the times
    of its steady-window samples; ``theta``, ``theta_s``: its dynamic and start angle (deg); ``gamma`` (N/m).
    ``fvis_wall`` / ``fvis_contact`` (N/m): the mean over both walls and those samples of the along-wall F_vis on
    the wetted wall / the contact-line region, signed along the liquid's motion (negative: it resists);
    ``young_imbalance`` (N/m): γ (cos θs − cos θd), signed the same way. A line held back by F_vis alone would
    have ``young_imbalance + fvis_contact = 0``.
    """
    sgn = 1.0 if direction == "advance" else -1.0
    keep = np.isin(np.asarray(t), np.asarray(t_steady))

    def walls(k):                   # per sample, the mean of both walls
        return 0.5 * (np.array([r["left" + k] for r in shear], dtype=float)
                      + np.array([r["right" + k] for r in shear], dtype=float))
    series = walls("")
    wall = series[keep] * sgn
    cl = walls("_cl")[keep] * sgn
    drag = walls("_drag")[keep]
    slip = walls("_slip")[keep] * sgn
    out = {"fvis_wall": float(wall.mean()) if wall.size else None,
           "fvis_drag": float(drag.mean()) if drag.size else None,
           "fvis_slip": float(-wall.mean() / drag.mean()) if drag.size and drag.mean() > 0 else 0.0,
           "wall_slip": float(np.nanmean(slip)) if np.isfinite(slip).any() else None,
           "fvis_contact": float(cl.mean()) if cl.size else None,
           "series_fvis_wall": series.tolist()}
    ok = theta is not None and np.isfinite(theta_s)
    out["young_imbalance"] = (float(sgn * gamma * (np.cos(np.radians(theta_s)) - np.cos(np.radians(theta))))
                              if ok else None)
    return out
