"""The benchmark's tables, CSV files and run-time-vs-error (Pareto) figure."""
from __future__ import annotations

import math
import os
import platform
import textwrap
from dataclasses import asdict

import numpy as np

from .cases import NOT_MEASURABLE, SCENE_SPECS, Row

COLUMNS = [("scene", "{}"), ("resolution", "{}"), ("kernel", "{}"), ("backend", "{}"), ("precision", "{}"),
           ("n_particles", "{:d}"), ("ms_per_step", "{:.2f}"), ("ms_per_step_min", "{:.2f}"),
           ("us_per_fluid_particle_step", "{:.2f}"),
           ("neighbours_per_particle", "{:.0f}"), ("rebuild_fraction", "{:.3f}"), ("peak_mem_mb", "{:.1f}"),
           ("error_name", "{}"), ("error", "{:.3g}"), ("run_s", "{:.1f}")]


def format_table(rows: list[Row]) -> str:
    head = ["scene", "resolution", "kernel", "backend", "prec", "n", "ms/step", "min", "us/p-step", "nb/p",
            "rebuild", "MB", "error", "value", "run s", "note"]
    cells = []
    for r in rows:
        d = asdict(r)
        line = []
        for (k, fmt) in COLUMNS:
            v = d[k]
            if isinstance(v, float) and not math.isfinite(v):
                line.append("-")
            else:
                line.append(fmt.format(v) if v != "" else "-")
        if r.note.startswith(NOT_MEASURABLE):
            line[-2] = NOT_MEASURABLE
        line.append(r.note[len(NOT_MEASURABLE) + 2:] if r.note.startswith(NOT_MEASURABLE) else r.note)
        line[-1] = line[-1][:90]
        cells.append(line)
    widths = [max(len(h), *(len(c[i]) for c in cells)) if cells else len(h) for i, h in enumerate(head)]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    out = [fmt.format(*head), fmt.format(*["-" * w for w in widths])]
    out += [fmt.format(*c) for c in cells]
    return "\n".join(out)


def format_work(rows: list[dict]) -> str:
    out = [f"{'case':<28}{'backend':<9}{'ms/step':>9}{'median':>9}{'ratio':>8}  {'groups':<7}{'forces':>7}"
           f"{'dropped':>8}  why"]
    for r in rows:
        out.append(f"{r['case']:<28}{r['backend']:<9}{r['ms_per_step']:>9.2f}{r['ms_per_step_median']:>9.2f}"
                   f"{r['ratio_to_reference']:>8.2f}  {r['groups']:<7}{r['forces']:>7}{r['dropped']:>8}  {r['why']}")
    return "\n".join(out)


def pareto_png(path: str, rows: list[Row]) -> bool:
    """Run time (s) of the error runs against their error: one panel per scene with error runs.

    One line per kernel/backend through its resolutions (labelled beside each point); a linear axis where the
    values span less than a decade (a log axis over a narrow range labels every tick alike); a panel whose runs
    have no defined error says why instead of staying empty; timing-only scenes are named below the panels.
    """
    runs = [r for r in rows if r.error_name and math.isfinite(r.run_s)]
    if not runs:
        return False
    from ..._mpl import pyplot
    plt = pyplot()
    scenes = list(dict.fromkeys(r.scene for r in runs))
    timing_only = sorted({r.scene for r in rows if r.scene not in scenes and r.scene != "block" and not r.note})
    ncol = min(3, len(scenes))
    nrow = -(-len(scenes) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.0 * ncol, 4.0 * nrow + 0.6), squeeze=False)
    for ax in axes.flat[len(scenes):]:
        ax.set_visible(False)
    for ax, sc in zip(axes.flat, scenes):
        mine = [r for r in runs if r.scene == sc]
        pts = [r for r in mine if math.isfinite(r.error) and r.error > 0]
        param = mine[0].resolution.split("=")[0]
        unit, ylabel = _axis_words(sc, param, mine[0].error_name)
        ax.set_title(f"{sc} (labels: {param}{f' in {unit}' if unit else ''})")
        ax.set_xlabel("run time (s)")
        ax.set_ylabel(_wrap(ylabel, 45), fontsize=8)
        if not pts:
            why = sorted({r.note for r in mine if r.note}) or ["no finite error"]
            ax.text(0.5, 0.5, "\n".join(_wrap(w, 40) for w in why), ha="center", va="center", fontsize=8,
                    transform=ax.transAxes, wrap=True)
            ax.set_xticks([])
            ax.set_yticks([])
            continue
        groups: dict = {}
        for r in pts:
            groups.setdefault((r.kernel, r.backend), []).append(r)
        for n, ((kname, backend), rs) in enumerate(sorted(groups.items())):
            rs = sorted(rs, key=lambda r: r.run_s)
            ax.plot([r.run_s for r in rs], [r.error for r in rs], marker="o" if backend == "numba" else "s",
                    color=f"C{n}", ms=6, ls=("-" if backend == "numba" else "--") if len(rs) > 1 else "none",
                    label=f"{kname}, {backend}")
            for r in rs:                  # one group's labels above its points, the next one's below
                ax.annotate(r.resolution.split("=")[-1], (r.run_s, r.error), fontsize=7, color=f"C{n}",
                            textcoords="offset points", xytext=(5, 5 if n % 2 == 0 else -11))
        for set_scale, set_lim, vals in ((ax.set_xscale, ax.set_xlim, [r.run_s for r in pts]),
                                         (ax.set_yscale, ax.set_ylim, [r.error for r in pts])):
            scale, lim = axis_scale(vals)
            set_scale(scale)
            set_lim(*lim)
        missing = [r.resolution for r in mine if r not in pts]
        if missing:
            ax.text(0.02, 0.02, f"{NOT_MEASURABLE}: {', '.join(missing)}", fontsize=7, transform=ax.transAxes)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    foot = "run time and error of each scene's own error run (lower left is better)"
    if timing_only:
        foot += f"; timing only (no error run): {', '.join(timing_only)}"
    fig.suptitle(foot, fontsize=9, y=0.995)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return True


def _axis_words(scene: str, param: str, error_name: str) -> tuple[str, str]:
    """The unit of a scene's resolution parameter and the words for its error (its spec's, its quantity's)."""
    from ...scenes import REGISTRY
    cls = REGISTRY.get(scene)
    spec = SCENE_SPECS.get(scene, {})
    if cls is None:
        return "", error_name
    prm = cls.param_table().get(param)
    label = spec.get("error_label") or next((q.label for q in cls.quantities if q.key == error_name), error_name)
    return (prm.unit if prm is not None else ""), label


def axis_scale(values) -> tuple[str, tuple[float, float]]:
    """``("log", limits)`` for positive values spanning more than a decade, else ``("linear", limits)``.

    A log axis over less than a decade has at most one major tick and labels its minor ticks alike.
    """
    lo, hi = float(min(values)), float(max(values))
    if lo > 0 and hi / lo > 10:
        return "log", (lo / 1.6, hi * 1.6)
    pad = 0.15 * (hi - lo) if hi > lo else (0.15 * abs(hi) or 1.0)
    return "linear", (max(0.0, lo - pad) if lo >= 0 else lo - pad, hi + pad)


def _wrap(text: str, width: int) -> str:
    return "\n".join(textwrap.wrap(text, width))


def machine() -> str:
    try:
        import numba
        nb = f"numba {numba.__version__} ({numba.config.NUMBA_NUM_THREADS} threads)"
    except ImportError:
        nb = "numba not installed"
    return (f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
            f"numpy {np.__version__}, {nb}")
