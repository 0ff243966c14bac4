"""Screen levers that could make the pair-force liquid Newtonian: rheometer first, γ on request.

For each configuration (``kolmogorov`` scene parameters, e.g. ``c0=25`` or
``h_factor=4,pair_C_over_D=2.9``; ``""`` is the standard model) the script runs
Kolmogorov flow in a 24 L0 box (window 2–4 ms; a configuration may set its own n, t_end, measure_start) at each stress amplitude of
``--stresses`` (Pa) and prints, per stress, whether it flows
(:func:`sphlab.rheology.is_flowing`), the forced mode over the Newtonian mode
of the viscous terms ``U/U_N``, the apparent viscosity ``τ0/(k U)`` (Pa·s) and
the apparent shear modulus ``τ0/(k X)`` (Pa) of a box that does not flow.
A configuration flowing at 5 Pa has τ_y ≤ 5 Pa (the issue's resolution).
With ``--gamma`` it also runs the shipped droplet protocol
(:data:`sphlab.calibrate.DROPLET_PRESET`, 1.325 mm square → circle) at
α1 = 5.42e-4 J and prints γ (N/m); ``--sides`` adds circle drops of other
sides (m) under the same protocol. The dimensionless pair strength
Λ = α1·D/(m0·c0²) (m0 = ρ0 L0², per unit depth) is printed for each::

    python benchmarks/liquid_levers.py "" "c0=25" "h_factor=4" --stresses 5,20 --gamma --out runs/levers

``--gamma`` with ``--stresses ""`` measures γ only.
"""
from __future__ import annotations

import argparse
import json
import os
import time

from sphlab.calibrate import DROPLET_PRESET, run_scene
from sphlab.rheology import is_flowing
from sphlab.scenes import get_scene
from sphlab.validation import split_list

BOX = dict(n=24, t_end=4e-3, measure_start=2e-3)
#: the droplet scene's share of a configuration (the kolmogorov box's physical viscosity has no droplet twin)
DROPLET_KEYS = ("c0", "pair_D", "pair_C_over_D", "pair_k1", "pair_k2", "jitter", "jitter_gap", "wetting_model",
                "chi", "av_alpha", "alpha1", "seed", "h_factor", "kernel", "L0", "thermal_speed")


def parse(cfg: str) -> dict:
    """``"c0=20,pair_D=0.0025"`` as typed kolmogorov parameters."""
    return get_scene("kolmogorov").parse_assignments(split_list(cfg))


def strength(p: dict) -> float:
    """Λ = α1·D/(m0·c0²) of the resolved kolmogorov parameters (dimensionless)."""
    q = get_scene("kolmogorov")(**p).p
    return q.alpha1 * q.pair_D / (q.rho0 * q.L0 ** 2 * q.c0 ** 2)


def rheometer(p: dict, stress: float) -> dict:
    """One Kolmogorov run of configuration ``p`` at amplitude ``stress`` (Pa), with its ``flows`` verdict."""
    m = run_scene("kolmogorov", {**BOX, **p, "stress": stress})
    m["flows"] = is_flowing(m)
    return m


def droplet_gamma(p: dict, side: float | None = None, extra: dict | None = None) -> float:
    """γ (N/m) of configuration ``p`` by the shipped droplet protocol, optionally a circle of another side (m).

    ``extra``: droplet-only parameters (e.g. ``bulk_depth``, in h) that win over the protocol's.
    """
    drop = {**DROPLET_PRESET, **{k: v for k, v in p.items() if k in DROPLET_KEYS}, **(extra or {})}
    if side is not None:
        drop["side"] = side
    return float(run_scene("droplet", drop)["gamma"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("configs", nargs="+", help='comma-separated NAME=VALUE lists; "" is the standard model')
    ap.add_argument("--stresses", default="5,20", help="shear-stress amplitudes (Pa), comma-separated")
    ap.add_argument("--gamma", action="store_true", help="also measure γ(5.42e-4 J) on the shipped droplet protocol")
    ap.add_argument("--sides", default="", help="extra droplet sides (m) for γ, comma-separated (implies --gamma)")
    ap.add_argument("--drop", default="", help="droplet-only NAME=VALUE assignments for every γ run, comma-separated "
                    "(e.g. bulk_depth=4.9: the bulk read 19.5 L0 deep at h_factor = 4)")
    ap.add_argument("--out", help="directory for one JSON per configuration")
    args = ap.parse_args(argv)
    stresses = [float(s) for s in split_list(args.stresses)] if args.stresses else []
    sides = [float(s) for s in split_list(args.sides)] if args.sides else []
    extra = get_scene("droplet").parse_assignments(split_list(args.drop)) if args.drop else {}
    print(f"{'configuration':36s} {'Lambda':>8s} {'tau0 (Pa)':>9s} {'flows':>5s} {'U/U_N':>7s} "
          f"{'eta_app (Pa s)':>14s} {'G_app (Pa)':>10s} {'s':>5s}")
    for cfg in args.configs:
        p = parse(cfg)
        lam = strength(p)
        row = {"config": cfg, "Lambda": lam, "runs": []}
        for s in stresses:
            t0 = time.perf_counter()
            m = rheometer(p, s)
            row["runs"].append({k: m[k] for k in ("stress", "flows", "U", "U_early", "U_late", "U_over_newtonian",
                                                   "eta_apparent", "G_apparent", "eta_expected", "shear_rate")})
            eta = m["eta_apparent"]
            print(f"{cfg or '(standard)':36s} {lam:8.4f} {s:9.3g} {'yes' if m['flows'] else 'no':>5s} "
                  f"{m['U_over_newtonian']:7.3f} {eta if eta and eta > 0 else float('nan'):14.4g} "
                  f"{m['G_apparent'] if m['G_apparent'] and m['G_apparent'] > 0 else float('nan'):10.4g} "
                  f"{time.perf_counter() - t0:5.0f}", flush=True)
        if args.gamma or sides:
            t0 = time.perf_counter()
            row["gamma"] = droplet_gamma(p, None, extra)
            row["gamma_sides"] = {str(sd): droplet_gamma(p, sd, extra) for sd in sides}
            row["drop"] = args.drop
            more = "".join(f", side {sd:g} m: {g:.4f}" for sd, g in zip(sides, row["gamma_sides"].values()))
            print(f"{cfg or '(standard)':36s} gamma(5.42e-4 J) = {row['gamma']:.4f} N/m (side 1.325e-3 m){more} "
                  f"[{time.perf_counter() - t0:.0f} s]", flush=True)
        if args.out:
            os.makedirs(args.out, exist_ok=True)
            name = (cfg or "standard").replace(",", "_").replace("=", "-")
            with open(os.path.join(args.out, f"{name}.json"), "w") as fh:
                json.dump(row, fh, indent=1, default=float)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
