"""Scenes: a named, parameterised experiment that builds a :class:`~sphlab.Solver`.

Every parameter is self-describing (:class:`Param`: name, default, unit,
valid range, one-line description). The CLI's ``--help``/``sphlab list``, the
``--set name=value`` parser, validation errors and the docs all read the same
table.
"""
from __future__ import annotations

import json
import math
import os
import re
import time as _time
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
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


class Params(dict):
    """Resolved parameters with attribute access (``p.L0``)."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError:
            raise AttributeError(name) from None


@dataclass
class RunResult:
    """What a scene run measured."""

    scene: str
    params: dict
    n_particles: int
    steps: int
    t_end: float
    wall_seconds: float
    measured: dict = field(default_factory=dict)
    out_dir: str | None = None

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


class Scene(ABC):
    """A parameterised experiment.

    Subclasses set ``name``, ``description``, ``params`` (tuple of
    :class:`Param`, including a ``t_end``), and implement :meth:`build` and
    :meth:`measure`.
    """

    name: str = "scene"
    description: str = ""
    params: tuple = ()

    def __init__(self, **overrides) -> None:
        table = self.param_table()
        unknown = set(overrides) - set(table)
        if unknown:
            raise ParameterError(f"scene {self.name!r} has no parameter(s) {sorted(unknown)}; "
                                 f"valid: {', '.join(sorted(table))}")
        values = {}
        for name, prm in table.items():
            values[name] = prm.validate(overrides[name]) if name in overrides else prm.default
        self.p = Params(values)
        self.check()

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
            k = k.strip()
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
        res = RunResult(self.name, dict(self.p), solver.particles.n, solver.step_count, solver.t, wall,
                        measured, out_dir)
        if out_dir:
            from ..io import write_text_atomic
            save_snapshot(os.path.join(out_dir, "final.npz"), solver, meta={"scene": self.name})
            write_text_atomic(os.path.join(out_dir, "result.json"), res.to_json() + "\n")
        return res


REGISTRY: dict[str, type[Scene]] = {}


def with_named_set(scene_cls: type[Scene], overrides: dict, param: str, sets: dict, default: str) -> dict:
    """``overrides`` completed with the values of the named parameter set ``overrides[param]`` (e.g. a preset).

    Only parameters the scene class has are set, and the user's own values
    win. An unknown name adds nothing: the scene's ``param`` (a ``Param`` with
    ``choices``) then rejects it with the valid names.
    """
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
