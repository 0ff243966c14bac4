"""Where between the walls does the capillary meniscus bend? Profiles and the angle against the fit region.

    python benchmarks/meniscus_shape.py --out runs/meniscus [--speeds 0.02,0.3] [--eta-star 0,0.003]

For each case (coarse preset, both directions, each speed and η*) the script runs the capillary scene,
records the meniscus profile (:func:`sphlab.measure.meniscus_profile`: the highest liquid particle of each
L0-wide column) at every meniscus sample, and averages it over the run's steady window and over the first
0.5 ms (the static start). From each averaged profile it re-measures the contact angle by the scene's own
circle fit (:func:`sphlab.measure.capillary_contact_angles`) leaving out 0 … 6 layers next to the walls (a
meniscus that is a circular arc gives one angle whatever the exclusion; a meniscus bent near its walls gives
angles that change with it), and gives the fit-free *rise*: the height of the columns next to the walls above
the mid-channel one, in L0, with the angle of the circular arc of that rise, 90° − 2 atan(rise / (W/2)). (At
θ ≈ 80° in the 1.2 mm tube the whole meniscus rises ≈ 1 L0 at the coarse 50 µm: one degree is 0.1 L0 of
height.) Prints one row per case and writes ``meniscus_shape.json`` and
``meniscus_shape.png`` (profiles relative to the mid-channel height; angle against exclusion).
"""
from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from _rows import replot, save  # noqa: E402

from sphlab.measure import capillary_contact_angles, meniscus_profile  # noqa: E402
from sphlab.observers import TimeSeries  # noqa: E402
from sphlab.scenes import get_scene  # noqa: E402
from sphlab.validation import split_list  # noqa: E402

EXCLUDE = (0.0, 1.0, 2.0, 3.0, 4.0, 6.0)
START_WINDOW = 5e-4


def angles_of_profile(x: np.ndarray, top: np.ndarray, L0: float, xl: float, xr: float) -> list:
    """Mean of the two walls' circle-fit angles (deg) of a profile, per exclusion in :data:`EXCLUDE`."""
    ok = np.isfinite(top)
    pts = np.column_stack([x[ok], top[ok]])
    out = []
    for ex in EXCLUDE:
        r = capillary_contact_angles(pts, L0, xl, xr, exclude_layers=ex, surface_mask=np.ones(len(pts), bool),
                                     depth=1.0)
        out.append(float(r.angle))
    return out


def rise(x: np.ndarray, top: np.ndarray, L0: float, xl: float, xr: float) -> tuple[float, float]:
    """Height (L0) of the wall columns above the mid-channel column, and the angle (deg) of the arc that rises so."""
    mid = top[len(top) // 2 - 1: len(top) // 2 + 1].mean()
    r = 0.5 * (top[0] + top[-1]) - mid
    return float(r / L0), float(90.0 - 2.0 * np.degrees(np.arctan(r / (0.5 * (xr - xl)))))


def run_case(direction: str, speed: float, eta_star: float, preset: str, travel: float,
             extra: dict | None = None) -> dict:
    sc = get_scene("capillary")(**(extra or {}), direction=direction, speed=speed, eta_star=eta_star, preset=preset,
                                travel=travel)
    solver = sc.build()
    obs = sc.observers(solver)
    xl, xr = sc.walls_x
    L0 = sc.p.L0
    prof = TimeSeries({"top": lambda s: meniscus_profile(s.particles.x[:s.n_fluid], L0, xl, xr)[1]},
                      interval=sc.p.sample_dt)
    t0 = time.perf_counter()
    solver.run(t_end=solver.t + sc.duration, callbacks=[*obs, prof])
    m = sc.measure(solver)
    t = np.asarray(prof.data["t"])
    tops = np.array(prof.data["top"])
    x = meniscus_profile(solver.particles.x[:solver.n_fluid], L0, xl, xr)[0]
    t_first = t[0]
    # the static start: the first 0.5 ms, or the first eighth of a shorter run
    start = tops[t <= t_first + min(START_WINDOW, sc.duration / 8)].mean(axis=0)
    if m.get("window_start") is not None:
        sel = (t >= m["window_start"] - 1e-12) & (t <= m["window_end"] + 1e-12)
    else:
        sel = t >= t[0] + 0.5 * (t[-1] - t[0])
    moving = tops[sel].mean(axis=0)
    return {"direction": direction, "speed": speed, "eta_star": eta_star, "theta": m.get("theta"),
            "theta_start": m.get("theta_start"), "Ca": m.get("Ca"), "L0": L0, "walls": [xl, xr],
            "x": x.tolist(), "profile_start": start.tolist(), "profile": moving.tolist(),
            "samples": int(sel.sum()), "exclude_layers": list(EXCLUDE),
            "angles_start": angles_of_profile(x, start, L0, xl, xr),
            "angles": angles_of_profile(x, moving, L0, xl, xr),
            "rise_start": rise(x, start, L0, xl, xr), "rise": rise(x, moving, L0, xl, xr),
            "seconds": time.perf_counter() - t0}


def plot(rows: list, path: str) -> str:
    from sphlab._mpl import pyplot
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.0, 5.0))
    colors = {"advance": "tab:blue", "recede": "tab:red"}
    drawn_start = set()
    lo, hi = np.log10(min(r["speed"] for r in rows)), np.log10(max(r["speed"] for r in rows))
    shade = lambda v: 0.3 + 0.7 * ((np.log10(v) - lo) / (hi - lo) if hi > lo else 1.0)     # noqa: E731
    stars = sorted({r["eta_star"] for r in rows if r["eta_star"] > 0})
    width = lambda e: 1.5 if e == 0 else 1.5 + stars.index(e)          # noqa: E731  (thicker: larger η*)
    for r in rows:
        L0, (xl, xr) = r["L0"], r["walls"]
        d = (np.asarray(r["x"]) - xl) / L0
        mid = len(d) // 2
        ls = ":" if r["eta_star"] == 0 else "-"            # dotted: without F_vis
        lab = f"{r['direction']} {1e3 * r['speed']:g} mm/s, η* = {r['eta_star']:g}"
        y = (np.asarray(r["profile"]) - r["profile"][mid]) / L0
        a1.plot(d, y, ls=ls, color=colors[r["direction"]], alpha=shade(r["speed"]), lw=width(r["eta_star"]),
                label=lab)
        a2.plot(r["exclude_layers"], r["angles"], ls=ls, marker="o", ms=3, color=colors[r["direction"]],
                alpha=shade(r["speed"]), lw=width(r["eta_star"]), label=lab)
        if r["direction"] not in drawn_start:
            drawn_start.add(r["direction"])
            y = (np.asarray(r["profile_start"]) - r["profile_start"][mid]) / L0
            a1.plot(d, y, color="k", lw=2.0 if r["direction"] == "advance" else 1.0, alpha=0.6,
                    label=f"static start ({r['direction']})")
            a2.plot(r["exclude_layers"], r["angles_start"], color="k", marker="s", ms=3,
                    lw=2.0 if r["direction"] == "advance" else 1.0, alpha=0.6, label=f"static start ({r['direction']})")
    a1.set_xlabel("distance from the left wall ($L_0$)")
    a1.set_ylabel("meniscus height − mid-channel height ($L_0$)")
    a1.set_title("mean meniscus profile (steady window)", fontsize=9)
    a2.set_xlabel("layers next to each wall left out of the circle fit")
    a2.set_ylabel("contact angle of the mean profile (deg)")
    a2.set_title("angle against the fit region (paper: 3 layers)", fontsize=9)
    a2.axvline(3.0, color="k", lw=0.6, ls="--")
    handles, labels = a2.get_legend_handles_labels()
    fig.tight_layout(rect=(0.0, 0.17, 1.0, 1.0))
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=7, frameon=False)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", help="directory for meniscus_shape.json and .png")
    ap.add_argument("--speeds", default="0.02,0.3", help="substrate speeds (m/s)")
    ap.add_argument("--eta-star", default="0,0.003", help="interfacial viscosities (Pa s)")
    ap.add_argument("--directions", default="advance,recede")
    ap.add_argument("--preset", default="coarse")
    ap.add_argument("--travel", type=float, default=1.2e-3, help="substrate travel (m)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="scene parameter for every case (repeatable), e.g. --set ramp=5e-4 --set seed=2")
    ap.add_argument("--replot", metavar="JSON", help="only redraw the figure of an earlier run's meniscus_shape.json "
                    "(into --out, or beside it)")
    args = ap.parse_args(argv)
    if args.replot:
        print("figure:", replot(args.replot, args.out, plot, "meniscus_shape.png"))
        return 0
    extra = get_scene("capillary").parse_assignments(args.set, reserved={
        "direction": "--directions", "speed": "--speeds", "eta_star": "--eta-star", "preset": "--preset",
        "travel": "--travel"})
    rows = []
    head = " ".join(f"ex{e:g}" for e in EXCLUDE)
    print(f"{'direction':9s} {'speed':>7s} {'eta*':>7s} {'theta':>6s} | rise (L0), its arc's angle | mean profile's "
          f"angle by layers left out: {head}")
    for direction in split_list(args.directions):
        for speed in (float(v) for v in split_list(args.speeds)):
            for es in (float(v) for v in split_list(args.eta_star)):
                r = run_case(direction, speed, es, args.preset, args.travel, extra)
                rows.append(r)
                th = float("nan") if r["theta"] is None else r["theta"]
                print(f"{direction:9s} {speed:7.3g} {es:7.4g} {th:6.1f} | {r['rise'][0]:5.2f} {r['rise'][1]:5.1f} "
                      f"(start {r['rise_start'][0]:5.2f} {r['rise_start'][1]:5.1f}) | moving: "
                      + " ".join(f"{a:5.1f}" for a in r["angles"]) + " | start: "
                      + " ".join(f"{a:5.1f}" for a in r["angles_start"]) + f" ({r['seconds']:.0f} s)", flush=True)
    if args.out:
        print("figure:", save(rows, args.out, plot, "meniscus_shape"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
