"""Command-line interface: ``sphlab run | list | ...``.

Every sub-command shares one style: ``--set name=value`` for scene
parameters (units and ranges in ``sphlab list SCENE``), ``--out DIR``,
``--json`` (one JSON object as the last line of stdout).

Exit status of ``sphlab run``: 0 the run finished and its results were
written; 2 the input was refused (one line; nothing ran: bad parameters, an
``--out`` that cannot be written, a fixed ``dt`` above 1.5 × the computed
limit, a run too large for this machine, a ``--resume`` past its ``t_end``);
3 the run diverged (``last_good.npz``/``diverged.npz`` in ``--out``); 4 an
output could not be written after the run started (the message names what
was kept on disk); 128 + N a signal N stopped it (130 SIGINT, 143 SIGTERM)
after its checkpoint was written, or after the results were completed when
the signal came while they were being written.
"""
from __future__ import annotations

import argparse
import importlib
import json
import os
import signal
import sys
import warnings

from .errors import SimulationDiverged, SphlabError

def plugin_modules() -> tuple[str, ...]:
    """The modules of ``sphlab.studies`` and ``sphlab.tools``: each may add sub-commands through
    ``register_cli(subparsers)`` (found, not listed)."""
    import pkgutil
    from . import studies, tools
    return tuple(f"{pkg.__name__}.{m.name}" for pkg in (studies, tools)
                 for m in pkgutil.iter_modules(pkg.__path__) if not m.name.startswith("_"))


#: modules that may add sub-commands through ``register_cli(subparsers)``
PLUGIN_MODULES = plugin_modules()


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no traceback
        self.print_usage(sys.stderr)
        sys.stderr.write(f"sphlab: error: {message}\n")
        sys.exit(2)


def _scene_help(cls) -> str:
    rows = [f"{cls.name}: {cls.description}", "", f"{'parameter':<16}{'default':>14}  {'unit':<8} {'range':<22} description"]
    for name, p in cls.param_table().items():
        rows.append(f"{name:<16}{str(p.default):>14}  {p.unit:<8} {p.range_text():<22} {p.doc}")
    return "\n".join(rows)


def cmd_list(args) -> int:
    from .scenes import REGISTRY, get_scene
    if args.scene:
        cls = get_scene(args.scene)
        if args.json:
            print(json.dumps({n: {"default": p.default, "unit": p.unit, "range": p.range_text(), "doc": p.doc}
                              for n, p in cls.param_table().items()}))
        else:
            print(_scene_help(cls))
        return 0
    get_scene("hydrostatic")  # loads every scene module
    if args.json:
        print(json.dumps({n: c.description for n, c in sorted(REGISTRY.items())}))
        return 0
    for n, c in sorted(REGISTRY.items()):
        import textwrap
        print(textwrap.fill(c.description, width=100, initial_indent=f"{n:<14} ", subsequent_indent=" " * 15))
    print("\n`sphlab list SCENE` shows its parameters with units, defaults and valid ranges.")
    return 0


def _resume_scene(cls, args):
    """The scene to continue from ``args.resume``: the checkpoint's parameters, then ``--set`` on top.

    Refuses (SnapshotError, exit 2) a missing/corrupted checkpoint or one of another scene.
    """
    from .errors import SnapshotError
    from .io import checkpoint_path, read_checkpoint_meta
    if args.out and os.path.abspath(args.out) != os.path.abspath(args.resume):
        raise SnapshotError(f"--resume {args.resume} continues in that directory; drop --out {args.out}")
    if not os.path.isdir(args.resume):
        raise SnapshotError(f"--resume: no such directory {args.resume}")
    meta = read_checkpoint_meta(checkpoint_path(args.resume))
    if meta.get("scene") not in (None, cls.name):
        raise SnapshotError(f"{checkpoint_path(args.resume)} belongs to scene {meta.get('scene')!r}, "
                            f"not {cls.name!r}")
    table = cls.param_table()
    saved = {k: v for k, v in (meta.get("params") or {}).items() if k in table}
    given = cls.parse_assignments(args.set or [])
    params = {**saved, **given}
    changed = sorted(k for k in given if k in saved and saved[k] != given[k] and k != "t_end")
    if changed:
        print("sphlab: warning: resuming with changed parameter(s) " +
              ", ".join(f"{k}: {saved[k]!r} -> {given[k]!r}" for k in changed) +
              " (the continued run is not the uninterrupted one)", file=sys.stderr)
    args.out = args.resume
    return cls(**params)


#: the most snapshots ``--snapshots`` may ask for
MAX_SNAPSHOTS = 100_000
#: exit status when an output could not be written after the run started
EXIT_OUTPUT = 4


class _Stop(BaseException):
    """A signal that stops ``sphlab run`` outside the solver's own handling (building, or a second signal)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _kept(out_dir: str, scene_name: str) -> str:
    """What the checkpoint on disk in ``out_dir`` holds, read from the file itself (never from what was meant)."""
    from .errors import SnapshotError
    from .io import checkpoint_path, read_checkpoint_clock
    ck = checkpoint_path(out_dir)
    if not os.path.isfile(ck):
        return f"no checkpoint was kept in {out_dir} (nothing to resume: rerun the command)"
    try:
        step, t = read_checkpoint_clock(ck)
    except SnapshotError as exc:
        return f"{ck} is unreadable ({exc}); nothing to resume"
    return f"kept {ck} at step {step} (t = {t:.6g} s); continue with: sphlab run {scene_name} --resume {out_dir}"


def _check_run_options(args) -> None:
    """The options of ``sphlab run`` that need no scene: one line, exit 2, before anything is built."""
    from .errors import ParameterError
    if args.out is not None and not args.out.strip():
        raise ParameterError(f"--out must be a directory path, got {args.out!r} (an empty name)")
    if args.snapshots < 0 or args.snapshots > MAX_SNAPSHOTS:
        raise ParameterError(f"--snapshots must be an integer in [0, {MAX_SNAPSHOTS}], got {args.snapshots}")
    if args.vtk and not args.snapshots:
        raise ParameterError("--vtk writes the --snapshots frames as VTK files too: give --snapshots N (N >= 1)")
    if args.checkpoint_every is not None and args.checkpoint_every < 1:
        raise ParameterError(f"--checkpoint-every must be an integer >= 1 (steps), got {args.checkpoint_every}")
    if not (args.out or args.resume) and (args.checkpoint_every or args.snapshots or args.vtk):
        raise ParameterError("--checkpoint-every, --snapshots and --vtk need --out DIR")


def _check_resume_end(scene, out_dir: str) -> None:
    """Refuse a ``--resume`` whose checkpoint is already at or past the scene's ``t_end``."""
    from .errors import ParameterError
    from .io import checkpoint_path, read_checkpoint_clock
    step, t = read_checkpoint_clock(checkpoint_path(out_dir))
    t_end = scene.effective.t_end
    if t >= t_end * (1 - 1e-12):
        raise ParameterError(f"--resume {out_dir}: its checkpoint is at t = {t:.6g} s (step {step}), at or past "
                             f"t_end = {t_end:.6g} s: nothing to run; give a later end with --set t_end=...")


def cmd_run(args) -> int:
    from .errors import RunInterrupted
    from .io import OutputError, check_output_dir, clean_orphan_temps
    from .scenes import get_scene
    cls = get_scene(args.scene)
    _check_run_options(args)

    def one_line_warning(message, category, filename, lineno, file=None, line=None):
        print(f"sphlab: warning: {message}", file=sys.stderr)

    with warnings.catch_warnings():          # e.g. a renamed parameter given under its old name
        warnings.showwarning = one_line_warning
        scene = _resume_scene(cls, args) if args.resume else cls.from_strings(args.set or [])
    if args.out:
        check_output_dir(args.out)
        for d in (args.out, os.path.join(args.out, "snapshots")):
            clean_orphan_temps(d)            # temporaries of writers killed mid-write (SIGKILL)
    if args.resume:
        _check_resume_end(scene, args.out)
    progress = None if args.progress is None else args.progress

    deferred: list[int] = []

    def stop_or_defer(signum, frame):
        s = getattr(scene, "solver", None)
        if s is not None and getattr(s, "run_finished", False) and not deferred:
            deferred.append(signum)          # the results are being measured and written: complete them first
            return
        raise _Stop(signum)
    old = {}
    if args.out:
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                old[sig] = signal.signal(sig, stop_or_defer)
            except ValueError:   # not the main thread
                pass
    try:
        with warnings.catch_warnings():
            warnings.showwarning = one_line_warning
            res = scene.run(out_dir=args.out, progress=progress, snapshots=args.snapshots, vtk=args.vtk,
                            checkpoint_every=args.checkpoint_every, resume=bool(args.resume),
                            handle_signals=bool(args.out))
    except SimulationDiverged as exc:
        msg = f"sphlab: {exc}"
        if exc.snapshot:
            msg += f" (last good snapshot: {exc.snapshot})"
        print(msg, file=sys.stderr)
        if args.json:
            print(json.dumps({"scene": scene.name, "diverged": True, "step": exc.step, "time": exc.time,
                              "quantity": exc.quantity, "suggestion": exc.suggestion, "snapshot": exc.snapshot}))
        return 3
    except RunInterrupted as exc:
        kept = _kept(args.out, scene.name)
        err = getattr(exc, "output_error", None)
        if err is not None:
            print(f"sphlab: {exc}; the final checkpoint could not be written ({err}); {kept}", file=sys.stderr)
        else:
            print(f"sphlab: {exc}; {kept}", file=sys.stderr)
        if args.json:
            from .io import checkpoint_path
            ck = checkpoint_path(args.out)
            print(json.dumps({"scene": scene.name, "interrupted": True, "signal": exc.signum, "step": exc.step,
                              "time": exc.time, "checkpoint": ck if os.path.isfile(ck) else None,
                              "output_error": None if err is None else str(err)}))
        return EXIT_OUTPUT if err is not None else 128 + int(exc.signum)
    except (OutputError, OSError) as exc:
        if not args.out:
            raise
        print(f"sphlab: error: an output could not be written ({exc}); {_kept(args.out, scene.name)}",
              file=sys.stderr)
        return EXIT_OUTPUT
    except _Stop as exc:
        name = signal.Signals(exc.signum).name
        where = ("while the results were written (each file is complete or absent: writes are atomic)"
                 if deferred else "before the run started; nothing was written")
        print(f"sphlab: stopped by {name} {where}", file=sys.stderr)
        return 128 + int(exc.signum)
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)
    if deferred:
        name = signal.Signals(deferred[0]).name
        print(f"sphlab: {name} received while the results were written; they were completed first "
              f"(result.json, final.npz in {args.out})", file=sys.stderr)
    d = res.to_dict()
    if not args.json:
        print(f"scene {res.scene}: {res.n_particles} particles, {res.steps} steps to t = {res.t_end:.4g} s "
              f"in {res.wall_seconds:.1f} s wall ({1e3 * res.wall_seconds / max(res.steps, 1):.2f} ms/step)")
        print(res.report())
        if res.out_dir:
            print(f"  output in {res.out_dir}")
    else:
        print(res.to_json())
    return 128 + int(deferred[0]) if deferred else 0


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)) and len(v) > 8:
        return f"[{len(v)} values]"
    return str(v)


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="sphlab", description="sphlab: educational weakly-compressible SPH (SI units throughout)")
    ap.add_argument("--version", action="version", version="sphlab " + __import__("sphlab").__version__)
    sub = ap.add_subparsers(dest="command", parser_class=_Parser)

    p = sub.add_parser("list", help="list scenes, or one scene's parameters")
    p.add_argument("scene", nargs="?", help="scene name")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("run", help="run a scene and print what it measured",
                       description="Run a scene. Parameters: `sphlab list SCENE`. A fixed dt may exceed the "
                                   "computed stability limit by at most 1.5 x (refused before the run above it).",
                       epilog="exit status: 0 done; 2 input refused (nothing ran); 3 diverged; 4 an output could "
                              "not be written (the message names what was kept); 128+N stopped by signal N")
    p.add_argument("scene", help="scene name (see `sphlab list`)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="set a scene parameter (SI units); repeatable")
    p.add_argument("--out", metavar="DIR", help="output directory (snapshots, checkpoint, result.json)")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line of stdout")
    p.add_argument("--snapshots", type=int, default=0, metavar="N",
                   help=f"write N evenly spaced snapshots (needs --out; N <= {MAX_SNAPSHOTS})")
    p.add_argument("--vtk", action="store_true", help="write the --snapshots frames also as VTK with a .pvd index "
                                                      "for ParaView (needs --snapshots)")
    p.add_argument("--checkpoint-every", type=int, default=None, metavar="STEPS", help="checkpoint interval (steps)")
    p.add_argument("--resume", metavar="DIR", help="continue the run in DIR from DIR/checkpoint.npz (its parameters; --set overrides)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--progress", dest="progress", action="store_true", default=None, help="show a progress bar")
    g.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    p.set_defaults(func=cmd_run)

    for mod in PLUGIN_MODULES:
        try:
            m = importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name == mod:
                continue
            raise
        if hasattr(m, "register_cli"):
            m.register_cli(sub)
    return ap


def main(argv=None) -> int:
    ap = build_parser()
    args, extra = ap.parse_known_args(argv)
    if extra and not getattr(args, "sweep", False):
        ap.error(f"unrecognized arguments: {' '.join(extra)}")
    if getattr(args, "sweep", False):
        from .studies.sweep import cmd_sweep
        func = lambda a: cmd_sweep(a, extra)  # noqa: E731
    else:
        func = getattr(args, "func", None)
    if not func:
        ap.print_help()
        return 2
    try:
        return int(func(args) or 0)
    except SphlabError as exc:
        print(f"sphlab: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sphlab: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
