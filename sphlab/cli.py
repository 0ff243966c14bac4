"""Command-line interface: ``sphlab run | list | ...``.

Every sub-command shares one style: ``--set name=value`` for scene
parameters (units and ranges in ``sphlab list SCENE``), ``--out DIR``,
``--json`` (one JSON object as the last line of stdout). Errors in the input
print one line and exit with status 2; a diverged run exits with status 3.
"""
from __future__ import annotations

import argparse
import importlib
import json
import sys
import warnings

from .errors import SimulationDiverged, SphlabError

#: modules that may add sub-commands through ``register_cli(subparsers)``
PLUGIN_MODULES = ("sphlab.calibrate", "sphlab.rheology", "sphlab.sweep", "sphlab.dca", "sphlab.bench", "sphlab.stress")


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
        print(f"{n:<14} {c.description}")
    print("\n`sphlab list SCENE` shows its parameters with units, defaults and valid ranges.")
    return 0


def _resume_scene(cls, args):
    """The scene to continue from ``args.resume``: the checkpoint's parameters, then ``--set`` on top.

    Refuses (SnapshotError, exit 2) a missing/corrupted checkpoint or one of another scene.
    """
    import os
    from .errors import ParameterError, SnapshotError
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
    given = {}
    for a in args.set or []:
        if "=" not in a:
            raise ParameterError(f"--set expects name=value, got {a!r}")
        k, v = (t.strip() for t in a.split("=", 1))
        if k not in table:
            raise ParameterError(f"scene {cls.name!r} has no parameter {k!r}; valid: {', '.join(sorted(table))}")
        given[k] = table[k].parse(v)
    params = {**saved, **given}
    changed = sorted(k for k in given if k in saved and saved[k] != given[k] and k != "t_end")
    if changed:
        print("sphlab: warning: resuming with changed parameter(s) " +
              ", ".join(f"{k}: {saved[k]!r} -> {given[k]!r}" for k in changed) +
              " (the continued run is not the uninterrupted one)", file=sys.stderr)
    args.out = args.resume
    return cls(**params)


def cmd_run(args) -> int:
    from .errors import ParameterError, RunInterrupted
    from .scenes import get_scene
    cls = get_scene(args.scene)
    if args.resume:
        scene = _resume_scene(cls, args)
    else:
        scene = cls.from_strings(args.set or [])
    if not args.out and (args.checkpoint_every or args.snapshots or args.vtk):
        raise ParameterError("--checkpoint-every, --snapshots and --vtk need --out DIR")
    if args.checkpoint_every is not None and args.checkpoint_every < 1:
        raise ParameterError(f"--checkpoint-every must be an integer >= 1 (steps), got {args.checkpoint_every}")
    if args.snapshots < 0:
        raise ParameterError(f"--snapshots must be >= 0, got {args.snapshots}")
    progress = None if args.progress is None else args.progress

    def one_line_warning(message, category, filename, lineno, file=None, line=None):
        print(f"sphlab: warning: {message}", file=sys.stderr)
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
        from .io import checkpoint_path
        ck = checkpoint_path(args.out)
        print(f"sphlab: {exc}; checkpoint {ck}; continue with: sphlab run {scene.name} --resume {args.out}",
              file=sys.stderr)
        if args.json:
            print(json.dumps({"scene": scene.name, "interrupted": True, "signal": exc.signum, "step": exc.step,
                              "time": exc.time, "checkpoint": ck}))
        return 128 + int(exc.signum)
    d = res.to_dict()
    if not args.json:
        print(f"scene {res.scene}: {res.n_particles} particles, {res.steps} steps to t = {res.t_end:.4g} s "
              f"in {res.wall_seconds:.1f} s wall ({1e3 * res.wall_seconds / max(res.steps, 1):.2f} ms/step)")
        print(res.report())
        if res.out_dir:
            print(f"  output in {res.out_dir}")
    else:
        print(res.to_json())
    return 0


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
                       description="Run a scene. Parameters: `sphlab list SCENE`.")
    p.add_argument("scene", help="scene name (see `sphlab list`)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="set a scene parameter (SI units); repeatable")
    p.add_argument("--out", metavar="DIR", help="output directory (snapshots, checkpoint, result.json)")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line of stdout")
    p.add_argument("--snapshots", type=int, default=0, metavar="N", help="write N evenly spaced snapshots (needs --out)")
    p.add_argument("--vtk", action="store_true", help="also write VTK frames and a .pvd index for ParaView")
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
        from .sweep import cmd_sweep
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
