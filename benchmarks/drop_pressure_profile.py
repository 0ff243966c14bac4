"""Pressure against depth in a drop, read as exerted and at the end-of-step velocities (docs/model.md §6f).

Runs one ``droplet`` (the Young–Laplace protocol of
:func:`sphlab.studies.calibrate.droplet_protocol` for the given side, any scene
parameters on top) with two :class:`sphlab.measure.virial.PressureProfile`
observers over its averaging window: one reads the velocity-dependent forces
and the kinetic term with the velocities of the force evaluation (what the
solver exerted; the library's reading), the other with the end-of-step
velocities. Prints the mechanical pressure and its parts per depth bin (2 L0
wide), the bulk means below ``bulk_depth`` h, and γ = ΔP·R of each reading::

    python benchmarks/drop_pressure_profile.py --side 1.6e-3 --set wetting_model=thermal --set t_end=3e-3

Under the DPD thermostat the two readings differ by the half-kick the step
ends with (its noise and damping): the artificial viscosity's pressure and the
kinetic term read low at the end-of-step velocities.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from sphlab.studies.calibrate import droplet_protocol
from sphlab.measure.virial import PressureProfile
from sphlab.scenes import get_scene
from sphlab.scenes.droplet import Droplet


class ProfiledDroplet(Droplet):
    """The droplet scene with a pressure profile per velocity reading over its window."""

    def observers(self, solver):
        obs = super().observers(solver)
        e = self.effective                      # the window as run (c0_rule=cohesion rescales it)
        self.profiles = {v: PressureProfile(e.L0, e.measure_start, e.sample_every, n_bins=120,
                                            velocities=v) for v in ("evaluation", "current")}
        return obs + list(self.profiles.values())


def bulk_mean(prof: dict, key: str, depth: float) -> float:
    """Volume-weighted mean of ``prof[key]`` over the bins deeper than ``depth`` (m)."""
    m = (prof["depth"] > depth) & (prof["n"] > 0)
    w = prof["n"][m]
    return float(np.sum(prof[key][m] * w) / np.sum(w))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--side", type=float, default=1.6e-3, help="initial side of the drop (m)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="a droplet parameter")
    ap.add_argument("--json", action="store_true", help="print the profiles as one JSON object")
    args = ap.parse_args(argv)
    params = {**droplet_protocol(args.side), **get_scene("droplet").parse_assignments(args.set)}
    t0 = time.perf_counter()
    sc = ProfiledDroplet(**params)
    m = sc.run().measured
    wall = time.perf_counter() - t0
    L0, h = sc.p.L0, sc.h
    profs = {k: p.profile() for k, p in sc.profiles.items()}
    keys = [k for k in profs["evaluation"] if k.startswith("p")]
    if args.json:
        lists = {k: {q: np.asarray(a).tolist() for q, a in p.items()} for k, p in profs.items()}
        print(json.dumps({"measured": m, "wall_seconds": wall, "profiles": lists}))
        return 0
    ev = profs["evaluation"]
    print(f"drop: R = {m['radius'] * 1e3:.4f} mm, gamma = {m['gamma']:.4f} +- {m['gamma_sem']:.4f} N/m "
          f"({m['pressure_method']} pressure), {sc.profiles['evaluation'].samples} samples, {wall:.0f} s")
    print("depth (L0)  " + "  ".join(f"{k:>22s}" for k in keys))
    depth_bins = ev["depth"] / L0
    for lo in range(0, int(depth_bins[ev["n"] > 0].max()) + 1, 2):
        sel = (depth_bins >= lo) & (depth_bins < lo + 2) & (ev["n"] > 0)
        if not sel.any():
            continue
        w = ev["n"][sel]
        print(f"{lo:4d}-{lo + 2:<5d}  " + "  ".join(f"{np.sum(ev[k][sel] * w) / np.sum(w):22.1f}" for k in keys))
    depth = sc.p.bulk_depth * h
    print(f"\nbulk (deeper than {sc.p.bulk_depth:g} h = {depth / L0:g} L0), Pa:")
    print(f"{'reading':12s} " + " ".join(f"{k:>22s}" for k in keys) + f" {'gamma = p R (N/m)':>18s}")
    for name, p in profs.items():
        b = {k: bulk_mean(p, k, depth) for k in keys}
        print(f"{name:12s} " + " ".join(f"{b[k]:22.1f}" for k in keys) + f" {b['p'] * m['radius']:18.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
