"""Contact angle and base width of a sessile run's snapshots, one line per run (docs/model.md §6c).

    sphlab run sessile --set ... --out DIR --snapshots N
    python benchmarks/sessile_history.py DIR [DIR ...] [--spacing 2.5e-5]

For every snapshot of ``DIR/snapshots`` it prints ``t angle/base`` (ms, deg,
mm): the scene's measurement (circle through the free-surface particles
above three layers, ``y = 0`` the substrate face) with ``outer_only=True``,
and, with ``--both``, the paper's all-surface fit beside it. This is how the
"static after 2 ms" and "creeping to a stop" statements of §6c were read.
"""
from __future__ import annotations

import argparse
import glob
import os

from sphlab.errors import ParameterError
from sphlab.io import load_snapshot
from sphlab.measure import sessile_contact_angle
from sphlab.particles import FLUID
from sphlab.scenes.sessile import surface_mask


def history(run_dir: str, spacing: float, both: bool = False) -> list[str]:
    """``"t angle/base"`` strings for the snapshots of one run directory."""
    out = []
    for f in sorted(glob.glob(os.path.join(run_dir, "snapshots", "*.npz"))):
        P, t, _, _ = load_snapshot(f)
        liquid = P.kind == FLUID
        x, xs = P.x[liquid], P.x[~liquid]
        try:
            mask = surface_mask(x, spacing, others=xs[xs[:, 1] > -4 * spacing])
            r = sessile_contact_angle(x, spacing, 0.0, surface_mask=mask, outer_only=True)
            s = f"{t * 1e3:.0f}ms {r.angle:.1f}/{r.base_width * 1e3:.2f}"
            if both:
                s += f" (all {sessile_contact_angle(x, spacing, 0.0, surface_mask=mask).angle:.1f})"
        except ParameterError:
            s = f"{t * 1e3:.0f}ms -"                 # no cap to fit yet (e.g. the rectangle start)
        out.append(s)
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="output directories of `sphlab run sessile --out DIR --snapshots N`")
    ap.add_argument("--spacing", type=float, default=2.5e-5, help="liquid particle spacing L0 (m)")
    ap.add_argument("--both", action="store_true", help="also the paper's all-surface fit")
    a = ap.parse_args(argv)
    for d in a.runs:
        print(os.path.basename(os.path.normpath(d)), " ".join(history(d, a.spacing, a.both)))


if __name__ == "__main__":
    main()
