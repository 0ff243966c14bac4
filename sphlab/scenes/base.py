"""Scenes: a named, parameterised experiment that builds a :class:`~sphlab.Solver`.

Every parameter is self-describing (:class:`Param`: name, default, unit,
valid range, one-line description). The CLI's ``--help``/``sphlab list``, the
``--set name=value`` parser, validation errors and the docs all read the same
table.
"""
from __future__ import annotations

import math
import os
import re
import time as _time
import warnings
from abc import ABC, abstractmethod
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..errors import ParameterError, ParameterTypeError
from ..kernels import KERNELS
from ..integrators import INTEGRATORS


#: a plain decimal number as the command line takes it (no "_" separators, ASCII digits), or inf/nan
_NUMBER = re.compile(r"^[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|inf|infinity|nan)$", re.IGNORECASE | re.ASCII)


@dataclass(frozen=True)
class Param:
    """One scene parameter.

    ``kind`` is ``"float"``, ``"int"``, ``"str"`` or ``"bool"``; ``lo``/``hi``
    bound numbers (``lo_open``/``hi_open`` make the ends exclusive);
    ``choices`` lists valid strings.
    """

    name: str
    default: Any
    unit: str = ""
    doc: str = ""
    kind: str = "float"
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple | None = None
    #: what depends on it: "all" (every cached start state), "start" (the start protocol, the run), "run" (the run)
    affects: str = "all"

    def variant(self, **changes) -> "Param":
        """This parameter with some fields changed (a scene's own default, range or description)."""
        return replace(self, **changes)

    def range_text(self) -> str:
        if self.choices:
            return "{" + ", ".join(map(str, self.choices)) + "}"
        if self.kind == "bool":
            return "{true, false}"
        if self.lo is None and self.hi is None:
            return "any"
        left = "(" if self.lo_open or self.lo is None else "["
        right = ")" if self.hi_open or self.hi is None else "]"
        lo = "-inf" if self.lo is None else f"{self.lo:g}"
        hi = "inf" if self.hi is None else f"{self.hi:g}"
        return f"{left}{lo}, {hi}{right}"

    def parse(self, text: str):
        """Convert a ``--set`` string to this parameter's type, then validate."""
        if not isinstance(text, str):
            return self.validate(text)
        t = text.strip()
        try:
            if self.kind in ("float", "int") and not _NUMBER.match(t):
                # Python's float()/int() also read "1_0" (as 10) and non-ASCII digits: refuse what is no plain number
                raise ValueError(t)
            if self.kind == "float":
                value = float(t)
            elif self.kind == "int":
                value = int(t)
            elif self.kind == "bool":
                low = t.lower()
                if low not in ("1", "0", "true", "false", "yes", "no", "on", "off"):
                    raise ValueError(t)
                value = low in ("1", "true", "yes", "on")
            else:
                value = t
        except ValueError:
            raise ParameterError(f"parameter {self.name!r}: cannot read {text!r} as {self.kind}; "
                                 f"valid range: {self.range_text()} {self.unit}".rstrip()) from None
        return self.validate(value)

    def validate(self, value):
        """Check type and range; return the (converted) value."""
        unit = f" {self.unit}" if self.unit else ""
        if self.kind in ("float", "int"):
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ParameterTypeError(f"parameter {self.name!r} must be a number{unit}, got {value!r}")
            if not math.isfinite(float(value)):   # before int(): int(nan) / int(inf) raise bare errors
                raise ParameterError(f"parameter {self.name!r} must be finite, got {value}; "
                                     f"valid range: {self.range_text()}{unit}")
            if self.kind == "int":
                if float(value) != int(value):
                    raise ParameterTypeError(f"parameter {self.name!r} must be an integer, got {value!r}")
                value = int(value)
            else:
                value = float(value)
            bad = (self.lo is not None and (value < self.lo or (self.lo_open and value == self.lo))) or \
                  (self.hi is not None and (value > self.hi or (self.hi_open and value == self.hi)))
            if bad:
                raise ParameterError(f"parameter {self.name!r} = {value:g}{unit} is out of range; "
                                     f"valid range: {self.range_text()}{unit}")
            return value
        if self.kind == "bool":
            if not isinstance(value, (bool, np.bool_)):
                raise ParameterTypeError(f"parameter {self.name!r} must be true or false, got {value!r}")
            return bool(value)
        if not isinstance(value, str):
            raise ParameterTypeError(f"parameter {self.name!r} must be a string, got {value!r}")
        if self.choices and value not in self.choices:
            raise ParameterError(f"parameter {self.name!r}: unknown value {value!r}; valid: {self.range_text()}")
        return value


#: parameters every scene has
COMMON_PARAMS = (
    Param("kernel", "gaussian", "", "smoothing kernel", kind="str", choices=tuple(KERNELS)),
    Param("integrator", "kdk", "", "time integrator", kind="str", choices=tuple(INTEGRATORS)),
    Param("dt", 0.0, "s", "fixed time step; 0 = adaptive (CFL/force/viscous limits)", lo=0.0, hi=1.0),
    Param("dt_safety", 1.0, "", "safety factor on the adaptive time step", lo=0.0, hi=2.0, lo_open=True),
    Param("seed", 1, "", "seed of the numpy Generator used for initial disorder", kind="int", lo=0),
)


#: renamed parameters (old -> new name): a scene with the new name takes the old one, with a FutureWarning
RENAMED = {"alpha": "av_alpha", "alpha_av": "av_alpha", "relax_damping": "damping"}


def _renamed(table: dict, name: str) -> str:
    """``name``, or (with a FutureWarning) the new name it was renamed to when the scene has that."""
    new = RENAMED.get(name)
    if new is None or name in table or new not in table:
        return name
    warnings.warn(f"scene parameter {name!r} is renamed {new!r}; {name!r} will be removed", FutureWarning,
                  stacklevel=3)
    return new


class Params(dict):
    """Resolved parameters with attribute access (``p.L0``)."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None


@dataclass(frozen=True)
class Quantity:
    """How a person reads one measured quantity: its label, SI unit and the paper's value where it has one.

    Parameters
    ----------
    key : str
        The key in :attr:`RunResult.measured` (the JSON field).
    label : str
        A short description ("surface tension γ by Young–Laplace").
    unit : str
        SI unit of the stored value ("" for a pure number).
    spread : str, optional
        Key of the ± figure printed beside the value (same unit).
    paper : float, optional
        The paper's (or the reference's) value, in ``unit``.
    source : str
        Where that value comes from ("Table 1").
    when : tuple of (str, float)
        Scene parameters at which ``paper`` holds (e.g. ``(("alpha1", 5.42e-4),)``); elsewhere it is not shown.
    scale, shown_unit : float, str
        The printed value is ``value * scale`` in ``shown_unit`` (e.g. 1e3 and "mm" for a length in m);
        the JSON keeps the SI value.
    reference : str
        What ``paper`` is, as printed before it: "paper" (default), "exact" (an analytic solution) or
        "experiment".
    """

    key: str
    label: str
    unit: str = ""
    spread: str | None = None
    paper: float | None = None
    source: str = ""
    when: tuple = ()
    scale: float = 1.0
    shown_unit: str | None = None
    reference: str = "paper"

    def paper_value(self, params: dict) -> float | None:
        """The paper's value at these scene parameters, or None (no value, or other parameters)."""
        if self.paper is None:
            return None
        for name, value in self.when:
            have = params.get(name)
            if isinstance(value, str) or isinstance(have, str):
                if have != value:
                    return None
            elif have is None or not math.isclose(float(have), float(value), rel_tol=1e-9, abs_tol=0.0):
                return None
        return self.paper


def settling_check(t, values, window: tuple[float, float], label: str, unit: str = "", *,
                   rel: float | None = None, abs_tol: float | None = None, min_samples: int = 5) -> list[str]:
    """Why the samples of a measurement window do not make a settled result (``[]`` when they do).

    Parameters
    ----------
    t, values : array-like
        Sample times (s) and values (``unit``), the samples taken in the window.
    window : (float, float)
        The measurement window ``[start, end]`` (s) the run was asked for.
    label, unit : str
        Name and SI unit of the quantity, for the messages.
    rel, abs_tol : float, optional
        Tolerance: ``max(rel * |mean|, abs_tol)`` (``unit``). The result is not settled when the error of the
        mean of the samples (block averages: they are correlated) exceeds it, or when the means of the window's
        two halves differ by more than it (a drift).
    min_samples : int
        Fewer samples than this in the window cannot show either.

    Returns
    -------
    list of str
        One sentence per failed criterion, each saying what to change.
    """
    from ..measure.stats import block_sem
    t = np.asarray(t, dtype=float)
    v = np.asarray(values, dtype=float)
    ok = np.isfinite(v)
    t, v = t[ok], v[ok]
    start, end = window
    u = f" {unit}" if unit else ""
    if v.size == 0 or t.max() < start * (1 - 1e-12):
        return [f"the run ended before its measurement window [{start:.4g}, {end:.4g}] s: {label} is read from "
                "its last state, not averaged; run to t_end > measure_start"]
    if v.size < min_samples:
        return [f"only {v.size} sample(s) of {label} in the window [{start:.4g}, {end:.4g}] s (at least "
                f"{min_samples} are needed to see whether it settled): lengthen the window or sample more often"]
    mean = float(v.mean())
    tol = max(rel * abs(mean) if rel else 0.0, abs_tol or 0.0)
    out = []
    sem = block_sem(v) if v.size >= 16 else float(v.std(ddof=1) / math.sqrt(v.size))
    if sem > tol:
        out.append(f"{label} = {mean:.4g}{u} is uncertain by ± {sem:.2g}{u} (error of the mean over "
                   f"{v.size} samples; tolerance {tol:.2g}{u}): lengthen the window (measure_start, t_end)")
    half = v.size // 2
    drift = float(v[v.size - half:].mean() - v[:half].mean())
    if abs(drift) > tol:
        out.append(f"{label} drifts by {drift:+.2g}{u} between the halves of the window [{t[0]:.4g}, "
                   f"{t[-1]:.4g}] s (tolerance {tol:.2g}{u}): the run has not settled; start the window later "
                   "and run longer")
    return out


def format_measured(measured: dict, quantities, params: dict) -> str:
    """The measured quantities as a person reads them: one line each with label, value, unit and the paper's value.

    Quantities of ``quantities`` (a sequence of :class:`Quantity`) missing from ``measured`` are skipped;
    measured fields without a :class:`Quantity` are named in one closing line (they are in the JSON output).
    ``measured["warnings"]`` become ``WARNING`` lines and a result that is not ``settled`` says so first.
    """
    rows = []
    shown = {"settled", "warnings"}
    chosen: dict[str, Quantity] = {}
    for q in quantities:           # one row a key: the first entry whose paper value holds here, else the first
        if q.key not in chosen or (chosen[q.key].paper_value(params) is None and q.paper_value(params) is not None):
            chosen[q.key] = q
    for q in chosen.values():
        if q.key not in measured:
            continue
        v = measured[q.key]
        shown.add(q.key)
        if q.spread:
            shown.add(q.spread)
        unit = q.unit if q.shown_unit is None else q.shown_unit
        text = _fmt_value(v, q.scale)
        s = measured.get(q.spread) if q.spread else None
        if isinstance(s, (int, float)) and not isinstance(s, bool) and math.isfinite(s):
            text += f" ± {_fmt_value(s, q.scale, spread=True)}"
        if unit and not isinstance(v, (bool, str)) and v is not None:
            text += f" {unit}"
        ref = q.paper_value(params)
        if ref is not None:
            note = f"{q.reference} {_fmt_value(ref, q.scale)}{' ' + unit if unit else ''}"
            if q.source:
                note += f" ({q.source})"
            if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and ref != 0:
                note += f", {100.0 * (v - ref) / abs(ref):+.1f} %"
            text += f"    [{note}]"
        rows.append((q.label, text))
    width = max([len(lab) for lab, _ in rows] + [10])
    lines = []
    warn = list(measured.get("warnings") or [])
    if measured.get("settled") is False:
        lines.append("  NOT SETTLED: these values are not a converged measurement (see the warnings below)")
    lines += [f"  {lab:<{width}}  {text}" for lab, text in rows]
    lines += [f"  WARNING: {w}" for w in warn]
    rest = [k for k in measured if k not in shown]
    if rest:
        lines.append(f"  more fields with --json: {', '.join(rest)}")
    return "\n".join(lines)


def _fmt_value(v, scale: float = 1.0, spread: bool = False) -> str:
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return {True: "yes", False: "no", None: "-"}.get(v, v) if not isinstance(v, str) else v
    if isinstance(v, (int, np.integer)) and scale == 1.0:
        return str(int(v))
    if isinstance(v, (float, int, np.floating)):
        x = float(v) * scale
        if not math.isfinite(x):
            return "not measurable" if math.isnan(x) else str(x)
        return f"{x:.2g}" if spread else f"{x:.4g}"
    if isinstance(v, (list, tuple)):
        if len(v) == 2 and all(isinstance(a, (int, float)) for a in v):
            return f"[{_fmt_value(v[0], scale)}, {_fmt_value(v[1], scale)}]"
        return f"[{len(v)} values]"
    return str(v)


@dataclass
class RunResult:
    """What a scene run measured.

    ``measured`` holds the scene's quantities (SI units; :attr:`Scene.quantities` labels them) plus
    ``settled`` (False: the run did not reach or settle in its measurement window; None: the scene has none)
    and ``warnings`` (sentences a reader must see). :meth:`report` formats them for a person.
    """

    scene: str
    params: dict
    n_particles: int
    steps: int
    t_end: float
    wall_seconds: float
    measured: dict = field(default_factory=dict)
    out_dir: str | None = None
    #: the :class:`Quantity` table of the scene that ran (default: the registered scene's)
    quantities: tuple | None = None

    def to_dict(self) -> dict:
        d = {"scene": self.scene, "n_particles": self.n_particles, "steps": self.steps, "t_end": self.t_end,
             "wall_seconds": round(self.wall_seconds, 3)}
        d.update(self.measured)
        d["params"] = self.params
        if self.out_dir:
            d["out_dir"] = self.out_dir
        return d

    def to_json(self) -> str:
        from .._json import dumps
        return dumps(self.to_dict())

    @property
    def settled(self) -> bool | None:
        """False when the run did not reach or settle in its measurement window; None for a scene without one."""
        return self.measured.get("settled")

    def report(self) -> str:
        """The measured quantities for a person (:func:`format_measured` with the scene's :attr:`Scene.quantities`)."""
        table = self.quantities
        if table is None:
            cls = REGISTRY.get(self.scene)
            table = cls.quantities if cls is not None else ()
        return format_measured(self.measured, table, self.params)


class Scene(ABC):
    """A parameterised experiment.

    Subclasses set ``name``, ``description``, ``params`` (tuple of
    :class:`Param`, including a ``t_end``), and implement :meth:`build` and
    :meth:`measure`.
    """

    name: str = "scene"
    description: str = ""
    params: tuple = ()
    #: how a person reads the measured quantities (:class:`Quantity`; printed by :meth:`RunResult.report`)
    quantities: tuple = ()
    #: other names ``sphlab sweep`` takes for a parameter (``--speeds`` for ``speed``; the renamed ones)
    sweep_aliases: dict = RENAMED
    #: named parameter sets ``(parameter, {name: values}, default name)``: the chosen set's values unless given
    named_sets: tuple = ()

    def __init__(self, **overrides) -> None:
        table = self.param_table()
        renamed = {_renamed(table, k): k for k in overrides}
        if len(renamed) < len(overrides):
            raise ParameterError(f"scene {self.name!r}: one parameter under its old and new name {sorted(overrides)}")
        overrides = {new: overrides[old] for new, old in renamed.items()}
        for param, sets, default in self.named_sets:
            overrides = with_named_set(type(self), overrides, param, sets, default)
        unknown = set(overrides) - set(table)
        if unknown:
            raise ParameterError(f"scene {self.name!r} has no parameter(s) {sorted(unknown)}; "
                                 f"valid: {', '.join(sorted(table))}")
        values = {}
        for name, prm in table.items():
            values[name] = prm.validate(overrides[name]) if name in overrides else prm.default
        self.p = Params(values)
        self._added_forces: list = []
        self.check()

    # --- forces added by the user -----------------------------------------------------------------
    def add_force(self, force) -> "Scene":
        """Add ``force`` (a :class:`~sphlab.forces.base.Force`) to the forces of every solver :meth:`build` returns.

        The force joins the scene's own force list (after it) in :meth:`build`, so it shows in
        ``solver.describe()`` and acts through the whole run; ``forces()`` overrides in subclasses keep working
        beside it. Returns the scene (``Droplet().add_force(f).run()``). A force the scene cannot take is refused
        with a :class:`~sphlab.errors.ParameterError` naming why (:meth:`check_force`).
        """
        from ..errors import ParameterTypeError
        from ..forces.base import Force
        if not isinstance(force, Force):
            raise ParameterTypeError(f"add_force expects a sphlab.forces.base.Force instance, got "
                                     f"{type(force).__name__} {force!r}")
        if any(f is force for f in self._added_forces):
            raise ParameterError(f"add_force: {force!r} was already added to scene {self.name!r}; add a second "
                                 "instance for a second copy")
        self.check_force(force)
        self._added_forces.append(force)
        return self

    @property
    def added_forces(self) -> tuple:
        """The forces added with :meth:`add_force`, in order."""
        return tuple(getattr(self, "_added_forces", ()))

    def check_force(self, force) -> None:
        """Raise :class:`~sphlab.errors.ParameterError` when this scene cannot take ``force`` (override)."""

    def with_added_forces(self, forces) -> list:
        """``forces`` (the scene's own) followed by the :attr:`added_forces`: what :meth:`build` hands the solver."""
        return list(forces) + list(getattr(self, "_added_forces", ()))

    @classmethod
    def param_table(cls) -> dict[str, Param]:
        table = {p.name: p for p in COMMON_PARAMS}
        table.update({p.name: p for p in cls.params})
        return table

    @classmethod
    def parse_assignments(cls, assignments, reserved: dict[str, str] | None = None) -> dict:
        """``["name=value", ...]`` (the CLI's ``--set``) as typed, validated parameter values.

        ``reserved`` maps parameters a command sets itself to the option that
        sets them (e.g. ``{"speed": "--speeds"}``): a ``--set`` of one is an error
        naming that option.
        """
        table = cls.param_table()
        out = {}
        for a in assignments or []:
            if not isinstance(a, str) or "=" not in a:
                raise ParameterError(f"--set expects name=value, got {a!r}")
            k, v = a.split("=", 1)
            k = _renamed(table, k.strip())
            if k not in table:
                raise ParameterError(f"scene {cls.name!r} has no parameter {k!r}; valid: {', '.join(sorted(table))}")
            if k in out:     # the last one winning silently would hide a typo in a long command line
                raise ParameterError(f"--set {k} given twice ({k}={out[k]!r} and {a.strip()!r}); give it once")
            if reserved and k in reserved:
                raise ParameterError(f"--set {k}: this command sets {k!r} itself; use {reserved[k]}")
            out[k] = table[k].parse(v)
        return out

    @classmethod
    def from_strings(cls, assignments: list[str]) -> "Scene":
        """Build from ``["name=value", ...]`` (the CLI's ``--set``)."""
        return cls(**cls.parse_assignments(assignments))

    def check(self) -> None:
        """Cross-parameter validation (override)."""

    def rng(self) -> np.random.Generator:
        return np.random.default_rng(self.p.seed)

    @property
    def effective(self) -> Params:
        """The parameters the physics runs with: ``p`` itself, unless a scene rescales some (droplet's ``c0_rule``)."""
        return self.p

    def timestep(self):
        from ..timestep import TimeStep
        e = self.effective
        return TimeStep(safety=e.dt_safety, fixed=e.dt if e.dt > 0 else None)

    @abstractmethod
    def build(self):
        """Return a ready :class:`~sphlab.Solver`."""

    @abstractmethod
    def measure(self, solver) -> dict:
        """Measured quantities (JSON-serialisable) of a finished run."""

    def observers(self, solver) -> list:
        """Observers the scene needs for its measurement (time series …)."""
        return []

    def assess(self, solver, measured: dict) -> tuple[bool | None, list[str]]:
        """Whether the run settled in its measurement window, and what a reader must be warned about.

        Returns ``(settled, warnings)``: ``settled`` is None for a scene without a measurement window.
        Scenes with one override it (usually with :func:`settling_check` over their window's samples).
        """
        return None, []

    def run(self, out_dir: str | None = None, progress: bool | None = False, snapshots: int = 0,
            vtk: bool = False, checkpoint_every: int | None = None, resume: bool = False,
            t_end: float | None = None, handle_signals: bool = False) -> RunResult:
        """Build, run to ``t_end`` and measure.

        Parameters
        ----------
        out_dir : str, optional
            Where snapshots, checkpoints, ``result.json`` and figures go.
        snapshots : int
            Number of evenly spaced snapshots (npz, plus VTK frames with ``vtk``).
        checkpoint_every : int, optional
            Steps between checkpoints (needs ``out_dir``).
        resume : bool
            Continue from ``out_dir/checkpoint.npz``, with what the scene's
            observers had recorded up to it (so the measurement covers the whole run).
        t_end : float, optional
            Simulated end time (s) of the run as it is integrated, i.e. in the units of
            :attr:`effective` (the scene's ``t_end`` as rescaled by a ``c0_rule``); default its ``t_end``.
        """
        from ..io import load_checkpoint, save_snapshot
        from ..observers import Checkpointer, SnapshotWriter, restore_observers
        solver = self.build()
        self.solver = solver          # reachable for inspection even when the run diverges
        t_end = self.effective.t_end if t_end is None else t_end
        obs = list(self.observers(solver))
        measuring = list(obs)            # the scene's own observers: their records travel with checkpoints
        if out_dir:
            os.makedirs(out_dir, exist_ok=True)
            solver.output_dir = out_dir
            if resume:
                meta = load_checkpoint(os.path.join(out_dir, "checkpoint.npz"), solver)
                restore_observers(measuring, meta)
            if snapshots:
                formats = ("npz", "vtk") if vtk else ("npz",)
                obs.append(SnapshotWriter(os.path.join(out_dir, "snapshots"), interval=t_end / snapshots,
                                          formats=formats, name=self.name))
            if checkpoint_every or handle_signals:
                obs.append(Checkpointer(out_dir, every=checkpoint_every, meta={"scene": self.name,
                                                                               "params": dict(self.p)},
                                        keep=measuring))
        t0 = _time.perf_counter()
        solver.run(t_end=t_end, callbacks=obs, progress=progress, handle_signals=handle_signals)
        wall = _time.perf_counter() - t0
        measured = self.measure(solver)
        settled, warns = self.assess(solver, measured)
        measured["settled"] = settled
        measured["warnings"] = list(measured.get("warnings") or []) + list(warns)
        res = RunResult(self.name, dict(self.p), solver.particles.n, solver.step_count, solver.t, wall,
                        measured, out_dir, quantities=tuple(self.quantities))
        if out_dir:
            from ..io import write_text_atomic
            save_snapshot(os.path.join(out_dir, "final.npz"), solver, meta={"scene": self.name})
            write_text_atomic(os.path.join(out_dir, "result.json"), res.to_json() + "\n")
        return res


REGISTRY: dict[str, type[Scene]] = {}


def with_named_set(scene_cls: type[Scene], overrides: dict, param: str, sets: dict, default: str) -> dict:
    """``overrides`` completed with the values of the named set ``overrides[param]`` (e.g. a preset) that the scene
    has; the user's own values win, and an unknown name adds nothing (``param``'s choices then reject it)."""
    name = overrides.get(param, default)
    values = sets.get(name, {}) if isinstance(name, str) else {}
    table = scene_cls.param_table()
    return {**{k: v for k, v in values.items() if k in table}, **overrides}


def register(cls: type[Scene]) -> type[Scene]:
    """Class decorator adding a scene to :data:`REGISTRY`."""
    REGISTRY[cls.name] = cls
    return cls


def get_scene(name: str) -> type[Scene]:
    """The scene class ``name``; a clear error listing the valid names otherwise."""
    from . import _load_all  # noqa: F401  (imports every scene module)
    if name not in REGISTRY:
        raise ParameterError(f"unknown scene {name!r}; valid: {', '.join(sorted(REGISTRY))}")
    return REGISTRY[name]
