"""Are a drop's "paired" particles bound pairs or passing collisions? (docs/model.md §6f)

:func:`sphlab.measure.liquid_check` counts a particle as paired when its
nearest neighbour is closer than ``LIQUID_PAIR_GAP`` spacings in one state.
A pairing instability binds two particles for good; in a thermal liquid two
particles also come that close for a moment as they pass. This script tells
the two apart over the snapshots of a run::

    sphlab run droplet --set wetting_model=thermal_core --out DIR --snapshots 60
    python benchmarks/pair_persistence.py DIR

It prints, over the frames from the droplet's ``measure_start`` on, the share
of particles paired per frame and, for each lag, the share of them still
paired *with the same partner* that many frames later — beside how often any
particle's nearest neighbour is the same one after that lag (the liquid's own
neighbour turnover). Bound pairs stay paired at every lag; collisions part
faster than neighbours change.
"""
from __future__ import annotations

import argparse
import glob
import json
import os

import numpy as np

from sphlab.io import read_arrays
from sphlab.measure.surface import LIQUID_PAIR_GAP, _nearest
from sphlab.particles import FLUID

LAGS = (1, 2, 3, 5, 10)


def persistence(frames: list, spacing: float, gap: float = LIQUID_PAIR_GAP, lags=LAGS) -> dict:
    """Paired share per frame and the share of pairs kept after each lag (frames: ``(t, x)``, same particles)."""
    near = [_nearest(x) for _, x in frames]          # the liquid check's own neighbour query
    paired = [d < gap * spacing for d, _ in near]
    out = {"frames": len(frames), "dt_frame": float(frames[1][0] - frames[0][0]) if len(frames) > 1 else None,
           "paired_share_median": float(np.median([np.mean(p) for p in paired])),
           "paired_share_max": float(np.max([np.mean(p) for p in paired])), "lags": {}}
    for lag in (lag for lag in lags if lag < len(frames)):
        kept = total = 0
        same = []
        for k in range(len(frames) - lag):
            p = np.flatnonzero(paired[k])
            total += p.size
            kept += int(np.sum(paired[k + lag][p] & (near[k + lag][1][p] == near[k][1][p])))
            same.append(np.mean(near[k + lag][1] == near[k][1]))
        out["lags"][lag] = {"pairs_kept": kept / total if total else float("nan"),
                            "nearest_unchanged": float(np.mean(same))}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run_dir", help="output of `sphlab run droplet --out DIR --snapshots N`")
    ap.add_argument("--from", dest="t_from", type=float, default=None,
                    help="first time read (s); default the run's measure_start")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    with open(os.path.join(args.run_dir, "result.json")) as f:
        params = json.load(f)["params"]
    t_from = params.get("measure_start", 0.0) if args.t_from is None else args.t_from
    frames = []
    for path in sorted(glob.glob(os.path.join(args.run_dir, "snapshots", "*.npz"))):
        a, _ = read_arrays(path)
        fluid = a["kind"] == FLUID
        if float(a["t"]) >= t_from:
            frames.append((float(a["t"]), a["x"][fluid]))
    if len(frames) < 2:
        ap.error(f"{args.run_dir}: fewer than two snapshots from t = {t_from:g} s on (run with --snapshots N)")
    res = persistence(frames, params["L0"])
    if args.json:
        print(json.dumps(res))
        return 0
    print(f"{res['frames']} frames from {frames[0][0] * 1e3:.2f} ms, {res['dt_frame'] * 1e6:.0f} us apart; "
          f"paired (nearest < {LIQUID_PAIR_GAP:g} L0): median {res['paired_share_median']:.2%} of the particles, "
          f"largest {res['paired_share_max']:.2%}")
    print(f"{'lag (us)':>9}{'pairs kept':>12}{'nearest unchanged':>19}")
    for lag, r in res["lags"].items():
        print(f"{lag * res['dt_frame'] * 1e6:>9.0f}{r['pairs_kept']:>12.2f}{r['nearest_unchanged']:>19.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
