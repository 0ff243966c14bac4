"""Yield stress and surface tension of wetting-model variants (docs/model.md §6d).

For each configuration (scene parameters shared by the ``kolmogorov`` and
``droplet`` scenes, e.g. ``c0=20,pair_D=0.0025``) the script brackets the yield
stress of the liquid on a ladder of stress amplitudes (Kolmogorov flow in a
24 L0 box, window 2–5 ms; a stress flows, is solid or is unresolved by
:func:`sphlab.studies.rheology.flow_state`; the walk stops at an unresolved stress, which the table names)
and measures γ(α1 = 5.42e-4 J) with the shipped calibration protocol
(:data:`sphlab.studies.calibrate.DROPLET_PRESET`). It prints a table with the figure of
merit τ_lo·R/γ for the paper's sessile drop (R = 1.26 mm)::

    python benchmarks/yield_stress.py "" "wetting_model=fluid" "c0=30,pair_D=0.0015" "jitter=0.45"
"""
from __future__ import annotations

import argparse
import math
import time

from sphlab.studies.calibrate import DROPLET_PRESET, run_scene
from sphlab.studies.rheology import flow_state
from sphlab.scenes import get_scene
from sphlab.validation import split_list

LADDER = (5.0, 10.0, 20.0, 40.0, 80.0, 160.0, 320.0, 640.0)
BOX = dict(n=24, t_end=5e-3, measure_start=2e-3)
#: the droplet scene's share of a configuration
DROPLET_KEYS = ("c0", "pair_D", "pair_C_over_D", "pair_k1", "pair_k2", "jitter", "jitter_gap", "wetting_model", "chi",
                "av_alpha", "alpha1", "seed")
R_PAPER = 1.26e-3


def parse(cfg: str) -> dict:
    """``"c0=20,pair_D=0.0025"`` as typed kolmogorov parameters."""
    return get_scene("kolmogorov").parse_assignments(split_list(cfg))


def bracket(params: dict, start: int = 3) -> tuple[float, float, dict]:
    """Walk the ladder from LADDER[start] down while it flows, up while it is solid; stop where the noise cannot
    tell. Returns ``(lo, hi, {stress: "flowing" | "solid" | "unresolved"})``; lo and hi from the resolved stresses."""
    seen: dict[int, str] = {}
    i = start
    while 0 <= i < len(LADDER) and i not in seen:
        m = run_scene("kolmogorov", {**params, **BOX, "stress": LADDER[i]})
        seen[i] = flow_state(m)
        if seen[i] == "unresolved":
            break
        i = i - 1 if seen[i] == "flowing" else i + 1
    lo = max((LADDER[j] for j, f in seen.items() if f == "solid"), default=0.0)
    hi = min((LADDER[j] for j, f in seen.items() if f == "flowing"), default=math.inf)
    return lo, hi, {LADDER[j]: f for j, f in sorted(seen.items())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="+", help='comma-separated NAME=VALUE lists; "" is the standard model')
    args = ap.parse_args(argv)
    print(f"{'configuration':40s} {'yield stress (Pa)':>18s} {'gamma (N/m)':>12s} {'tau_lo R/gamma':>15s} {'s':>5s}")
    for cfg in args.configs:
        t0 = time.perf_counter()
        p = parse(cfg)
        lo, hi, seen = bracket(p)
        g = run_scene("droplet", {**DROPLET_PRESET, **{k: v for k, v in p.items() if k in DROPLET_KEYS}})["gamma"]
        unresolved = [f"{t:g}" for t, f in seen.items() if f == "unresolved"]
        print(f"{cfg or '(standard)':40s} {f'[{lo:g}, {hi:g}]':>18s} {g:12.4f} {lo * R_PAPER / g:15.3f} "
              f"{time.perf_counter() - t0:5.0f}" + (f"  unresolved at {', '.join(unresolved)} Pa" if unresolved else ""),
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
