"""Static hysteresis and the receding stick-slip of the capillary tube's lattice walls, against their spacing.

    python benchmarks/wall_spacing.py --pairs 0.72:5.0e-4,0.74:5.3e-4,0.76:5.69e-4 [--seeds 1,2,3]
        [--dip 0.02] [--workers 2] [--out runs/wall_spacing] [--set KEY=VALUE ...]

Each pair ``S:A`` is a wall lattice spacing S (units of L0, the scene's ``wall_spacing``) and the liquid-solid
strength A (J, ``alpha2``; a denser lattice wets more per α2, so each spacing needs its own). Per pair and seed
(the start's disorder) it reports the static advancing and receding angles the scene's quasi-static step leaves
(``theta_start`` of a ``direction=advance`` and a ``direction=recede`` run: the two ends of the hysteresis
window, docs/dynamic_contact_angle.md, *Method*) and, with ``--dip V``, θ − θs of the receding run
at substrate speed V (m/s) without the interfacial force: on the 0.76 L0 lattice the receding line sticks and
slips at 5–20 mm/s and its angle falls below the static one (*Wall models compared* there), which the Fig. 6
criterion "without F_vis within ±4°" does not allow.

The cases run as a :class:`sphlab.studies.sweep.Sweep` in ``--out`` (finished ones are skipped on a re-run); the table is
printed and written to ``OUT/wall_spacing.json``.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics

from sphlab.errors import ParameterError
from sphlab.scenes import get_scene
from sphlab.studies.sweep import Sweep
from sphlab.validation import check_positive, split_list

PROBE = {"speed": 0.7, "ramp": 5e-4, "eta_star": 0.0}      # a 1.7 ms run: only its start's angle is read


def parse_pairs(text: str) -> list[tuple[float, float]]:
    """``"0.74:5.3e-4,0.76:5.69e-4"`` → [(0.74, 5.3e-4), (0.76, 5.69e-4)]; refuses anything else by name."""
    out = []
    for item in split_list(text):
        try:
            s, a = (float(v) for v in item.split(":"))
            pair = (check_positive("--pairs spacing", s, "L0"), check_positive("--pairs alpha2", a, "J"))
        except (ValueError, ParameterError) as exc:
            raise SystemExit(f"--pairs: each item must be SPACING:ALPHA2 (L0:J), both > 0, got {item!r}"
                             f" ({exc})") from None
        if pair in out:
            raise SystemExit(f"--pairs: {item!r} is given twice")
        out.append(pair)
    if not out:
        raise SystemExit("--pairs: give at least one SPACING:ALPHA2")
    return out


def cases(pairs, seeds, dip: float | None) -> list[dict]:
    """The sweep's cases: per pair and seed an advancing and a receding probe, plus the receding dip run."""
    out = []
    for s, a in pairs:
        for seed in seeds:
            common = {"wall_spacing": s, "alpha2": a, "seed": seed}
            out += [{**common, **PROBE, "direction": d} for d in ("advance", "recede")]
            if dip:
                out.append({**common, **PROBE, "direction": "recede", "speed": dip})
    return out


def table(records: list[dict]) -> list[dict]:
    """One row per (spacing, alpha2, seed): θs,a, θs,r, their difference and the dip run's θ − θs."""
    rows: dict[tuple, dict] = {}
    for rec in records:
        p, m = rec["params"], rec.get("measured") or {}
        key = (p["wall_spacing"], p["alpha2"], p["seed"])
        row = rows.setdefault(key, {"wall_spacing": key[0], "alpha2": key[1], "seed": key[2]})
        if rec.get("status") != "ok" or m.get("theta_start") is None:
            row.setdefault("errors", []).append(rec.get("error", "no angle measured"))
            continue
        if p["speed"] != PROBE["speed"]:                  # the dip run: a probe is at PROBE's speed
            if m.get("theta") is None:
                row.setdefault("errors", []).append("dip run: no steady angle")
            else:
                row["dip"] = m["theta"] - m["theta_start"]
        else:
            row[f"theta_{p['direction']}"] = m["theta_start"]
    for row in rows.values():
        if "theta_advance" in row and "theta_recede" in row:
            row["hysteresis"] = row["theta_advance"] - row["theta_recede"]
    return list(rows.values())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pairs", required=True, help="SPACING:ALPHA2 items (L0:J), comma-separated")
    ap.add_argument("--seeds", default="2", help="comma-separated seeds of the start's disorder")
    ap.add_argument("--dip", type=float, default=0.0, help="also run the receding case at this substrate speed "
                                                            "(m/s) without F_vis (0: not)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/wall_spacing")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="capillary scene parameter")
    args = ap.parse_args(argv)
    pairs = parse_pairs(args.pairs)
    try:
        seeds = [int(v) for v in split_list(args.seeds)]
    except ValueError:
        raise SystemExit(f"--seeds: comma-separated integers, got {args.seeds!r}") from None
    if args.dip < 0 or args.dip == PROBE["speed"]:
        raise SystemExit(f"--dip must be >= 0 m/s and not the probes' {PROBE['speed']} m/s, got {args.dip}")
    reserved = {"wall_spacing": "--pairs", "alpha2": "--pairs", "seed": "--seeds", "speed": "--dip",
                "direction": "--dip", "eta_star": "--dip", "ramp": "--dip"}
    try:
        base = get_scene("capillary").parse_assignments(args.set, reserved=reserved)
    except ParameterError as exc:
        raise SystemExit(f"--set: {exc}") from None
    recs = Sweep("capillary", cases(pairs, seeds, args.dip or None), args.out, base=base,
                 workers=args.workers).run()
    rows = table(recs)
    with open(os.path.join(args.out, "wall_spacing.json"), "w") as fh:
        json.dump(rows, fh, indent=1)
    fmt = lambda v: f"{v:8.2f}" if isinstance(v, float) else f"{'—':>8s}"   # noqa: E731
    dip = f"dip {args.dip * 1e3:g} mm/s" if args.dip else ""
    print(f"{'S (L0)':>7s} {'alpha2 (J)':>11s} {'seed':>4s} {'θs,a':>8s} {'θs,r':>8s} {'a − r':>8s} {dip:>14s}")
    for r in rows:
        print(f"{r['wall_spacing']:7.3g} {r['alpha2']:11.3g} {r['seed']:4d} {fmt(r.get('theta_advance'))} "
              f"{fmt(r.get('theta_recede'))} {fmt(r.get('hysteresis'))} {fmt(r.get('dip')) if args.dip else '':>14s}"
              + (f"  failed: {r['errors']}" if r.get("errors") else ""))
    by_pair: dict[tuple, list] = {}
    for r in rows:
        by_pair.setdefault((r["wall_spacing"], r["alpha2"]), []).append(r)
    if len(seeds) > 1:
        print("mean over seeds:")
        for (s, a), rs in by_pair.items():
            vals = {k: [r[k] for r in rs if k in r] for k in ("theta_advance", "theta_recede", "hysteresis", "dip")}
            print(f"{s:7.3g} {a:11.3g}      " + " ".join(fmt(statistics.fmean(v)) if v else fmt(None)
                                                          for v in vals.values()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
