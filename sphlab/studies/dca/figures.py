"""The paper's figures of a capillary sweep (Figs. 6-8, 10-13) as PNG; angles in degrees, η* in Pa·s."""
from __future__ import annotations

import numpy as np

from ..._mpl import pyplot
from ...errors import ParameterError
from ...measure import power_law_angle
from ...measure.powerlaw import bracke_1989, jiang_1979, seebergh_berg_1992
from ...validation import check_choice
from .analysis import CaseSamples, _eq2_points, _own_starts, ensemble_table, power_law


def _legend(ax, **kw) -> None:
    """A legend, when the panel has labelled artists (matplotlib warns on an empty one)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**{"fontsize": 7, **kw})


def _finish(fig, ax, path, xlabel: str, ylabel: str, which: str = "both"):
    """Labels, legend and grid of one panel; save the figure as PNG when ``path`` is given."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    _legend(ax)
    ax.grid(alpha=0.3, which=which)
    if path:
        fig.savefig(path, dpi=130, bbox_inches="tight")
    return fig, ax


def fig_theta_vs_ca(cases: list[CaseSamples], path: str | None = None, ax=None, reference: str = "pooled"):
    """θd (deg) against Ca (log axis) for every direction and η* (paper Figs. 6 and 8);
    ``reference="start"`` draws θd − θs of each run's own start with, per speed, the mean over the starts and its
    standard error (the form for runs from several starts).
    """
    check_choice("reference", reference, ("pooled", "start"))
    plt = pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 4.2))
    else:
        fig = ax.figure
    stars = sorted({c.eta_star for c in cases})
    cmap = plt.get_cmap("viridis")
    own = reference == "start"
    for k, es in enumerate(stars):
        col = cmap(k / max(len(stars) - 1, 1))
        for direction, marker in (("advance", "o"), ("recede", "s")):
            sel = [c for c in cases if c.direction == direction and c.eta_star == es]
            if not sel:
                continue
            shift = _own_starts(sel)[0] if own else np.zeros(len(sel))
            ca = np.concatenate([c.ca for c in sel])
            th = np.concatenate([c.theta - d for c, d in zip(sel, shift)])
            ok = ca > 0
            ax.scatter(ca[ok], th[ok], s=6, alpha=0.25, color=col, marker=marker)
            label = f"{direction}, η* = {es:g} Pa·s"
            if not own:
                means = sorted((c.ca_mean, c.theta_mean) for c in sel)
                ax.plot([m[0] for m in means], [m[1] for m in means], marker=marker, color=col, lw=1, label=label)
                continue
            pts = ensemble_table(sel)
            n_starts = len({c.start_key for c in sel})
            fewest = min(r["runs"] for r in pts)
            of = f"{n_starts}" if fewest == n_starts else f"{fewest}-{n_starts}"
            ax.errorbar([r["Ca"] for r in pts], [r["dtheta"] for r in pts], yerr=[r["dtheta_se"] for r in pts],
                        marker=marker, color=col, lw=1, capsize=2, label=label + f" (mean of {of} starts)")
    if own:
        ax.axhspan(-4.0, 4.0, color="0.92", zorder=0, label="±4° of the static angle")
        ax.axhline(0.0, color="0.5", lw=0.6)
    ax.set_xscale("log")
    # a sample caught with the contact line at rest has Ca ~ 1e-8: the axis spans the runs' means (a decade to
    # spare below, half one above) and such samples fall outside rather than squeeze every run to one side
    means = [c.ca_mean for c in cases if c.ca_mean > 0]
    if means:
        ax.set_xlim(min(means) / 10.0, max(means) * 3.0)
    ylabel = ("θd − θs of the run's own start (deg)" if own else "dynamic contact angle θd (deg)")
    return _finish(fig, ax, path, "Ca = η v_t / γ", ylabel)


def fig_force_balance(rows: list[dict], path: str | None = None):
    """Change of the unbalanced Young force against the wall's F_vis (:func:`force_balance`)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.2, 4.2))
    speeds = sorted({r["speed"] for r in rows})
    cmap = plt.get_cmap("plasma")
    for direction, marker in (("advance", "o"), ("recede", "s")):
        for k, v in enumerate(speeds):
            sel = [r for r in rows if r["direction"] == direction and r["speed"] == v]
            if sel:
                ax.plot([-1e3 * r["fvis_wall"] for r in sel], [1e3 * r["d_young"] for r in sel], marker=marker,
                        ls="-", lw=0.8, color=cmap(0.8 * k / max(len(speeds) - 1, 1)),
                        label=f"{direction}, {1e3 * v:g} mm/s")
    top = max([1.0] + [-1e3 * r["fvis_wall"] for r in rows] + [1e3 * r["d_young"] for r in rows])
    ax.plot([0, top], [0, top], "k--", lw=0.8, label="Δ(Young) = F_vis of one wall")
    return _finish(fig, ax, path, "F_vis on one wetted wall (mN/m, resisting)",
                   "Δ γ(cos θs − cos θd) vs η* = 0 (mN/m)", which="major")


def fig_power_law_density(cases: list[CaseSamples], direction: str, eta_star: float, path: str | None = None,
                          reference: str = "pooled"):
    """2D density histogram of (Ca, |cos θd − cos θs|) with the fitted power law (paper Figs. 7, 10);
    ``reference`` as in :func:`power_law` (``"start"``: each run's samples against its own start's angle)."""
    plt = pyplot()
    fit, theta_s, method = power_law(cases, direction, eta_star, reference=reference)
    sel = [c for c in cases if c.direction == direction and np.isclose(c.eta_star, eta_star)]
    ts = _own_starts(sel)[0] if reference == "start" else np.full(len(sel), theta_s)
    ca, dc = _eq2_points(sel, ts)
    ok = (ca > 0) & (dc > 0)
    fig, ax = plt.subplots(figsize=(5.5, 4.2))
    if ok.sum() > 2:
        h = ax.hist2d(np.log10(ca[ok]), np.log10(dc[ok]), bins=30, cmap="magma_r")
        fig.colorbar(h[3], ax=ax, label="samples")
        x = np.linspace(np.log10(ca[ok]).min(), np.log10(ca[ok]).max(), 50)
        ax.plot(x, np.log10(fit.A) + fit.B * x, "c-", lw=2,
                label=f"A = {fit.A:.3g} ± {fit.A_err:.2g}, B = {fit.B:.3f} ± {fit.B_err:.3f}")
        ax.legend(fontsize=8)
    ax.set_xlabel("log10 Ca")
    ax.set_ylabel("log10 |cos θd − cos θs|")
    ax.set_title(f"{direction}, η* = {eta_star:g} Pa·s, θs = {theta_s:.1f}°"
                 + (" (mean of the runs' own starts)" if reference == "start" else ""), fontsize=9)
    if path:
        fig.savefig(path, dpi=130, bbox_inches="tight")
    return fig, ax


def fig_correlations(cases: list[CaseSamples], eta_stars, path: str | None = None):
    """Normalised advancing data f = (cos θs − cos θd)/(1 + cos θs) vs Ca with the correlations (Fig. 11)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.2))
    ca_line = np.logspace(-6, -1, 100)
    for name, fn in (("Jiang et al. 1979", jiang_1979), ("Bracke et al. 1989", bracke_1989),
                     ("Seebergh & Berg 1992", seebergh_berg_1992)):
        th_s = 60.0
        thd = fn(ca_line, th_s)
        f = (np.cos(np.radians(th_s)) - np.cos(np.radians(thd))) / (1 + np.cos(np.radians(th_s)))
        ax.plot(ca_line, f, lw=1.5, label=name)
    for es in eta_stars:
        try:
            fit, theta_s, _ = power_law(cases, "advance", es)
        except ParameterError:
            continue
        sel = [c for c in cases if c.direction == "advance" and np.isclose(c.eta_star, es)]
        ca = np.concatenate([c.ca for c in sel])
        th = np.concatenate([c.theta for c in sel])
        f = (np.cos(np.radians(theta_s)) - np.cos(np.radians(th))) / (1 + np.cos(np.radians(theta_s)))
        ax.scatter(ca, f, s=5, alpha=0.3, label=f"sphlab η* = {es:g} Pa·s")
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=1e-3)
    return _finish(fig, ax, path, "Ca", "(cos θs − cos θd)/(1 + cos θs)")


def fig_ab_vs_eta_star(rows: list[dict], path: str | None = None):
    """Fitted A and B against η* (paper Fig. 12): every sample (filled), one point a run (open);
    error bars the fit's error or, where larger, the spread from resampling ≥ 3 starts.
    """
    plt = pyplot()

    def err(r, key):
        e, b = r[f"{key}_err"], r.get(f"{key}_start_err")
        return e if b is None else max(e, b)

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8, 3.4))
    for direction, m in (("advance", "o-"), ("recede", "s--")):
        for tag, style, label in (("", {}, direction), ("_case", {"mfc": "none", "alpha": 0.8}, f"{direction}, per run")):
            rr = [r for r in rows if r["direction"] == direction and r["eta_star"] > 0 and r.get(f"A{tag}") is not None]
            if not rr:
                continue
            es = [r["eta_star"] * (1.04 if tag else 1.0) for r in rr]      # per-run points a little to the right
            a1.errorbar(es, [r[f"A{tag}"] for r in rr], yerr=[err(r, f"A{tag}") for r in rr], fmt=m, capsize=2,
                        label=label, **style)
            a2.errorbar(es, [r[f"B{tag}"] for r in rr], yerr=[err(r, f"B{tag}") for r in rr], fmt=m, capsize=2,
                        label=label, **style)
    a1.set_xlabel("η* (Pa·s)")
    a1.set_ylabel("A")
    a2.set_xlabel("η* (Pa·s)")
    a2.set_ylabel("B")
    a2.axhspan(0.2, 1.0, color="0.9", zorder=0, label="B range of experiments")
    if not a1.get_legend_handles_labels()[0]:
        a1.text(0.5, 0.5, "no power-law fit with η* > 0", transform=a1.transAxes, ha="center", va="center")
    for a in (a1, a2):
        _legend(a)
        a.grid(alpha=0.3)
    if path:
        fig.savefig(path, dpi=130, bbox_inches="tight")
    return fig, (a1, a2)


def fig_collapse(cases: list[CaseSamples], ratio: float, reference_eta: float | None = None,
                 theta_s: dict | None = None, path: str | None = None, reference: str = "pooled"):
    """θd vs Ca at one η*/η for several bulk viscosities η, with the reference fit (paper Fig. 13).

    The reference curve is Eq. 2 fitted to the cases of ``reference_eta`` (default: the middle η): one law for
    every η if η*/η controls the angle (§3.3). ``theta_s`` (``{"advance": deg, "recede": deg}``) defaults to
    :func:`quasi_static`; ``reference="start"`` draws θd − θs of each run's own start (:func:`ensemble_table`).
    """
    check_choice("reference", reference, ("pooled", "start"))
    own = reference == "start"
    plt = pyplot()
    sel = [c for c in cases if c.eta_star > 0 and c.eta > 0 and np.isclose(c.eta_star / c.eta, ratio)]
    etas = sorted({c.eta for c in sel})
    if len(etas) < 2:
        raise ParameterError(f"fig_collapse needs cases at >= 2 bulk viscosities with eta*/eta = {ratio:g}; "
                             f"found {etas}")
    ref = reference_eta if reference_eta is not None else etas[len(etas) // 2]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    cmap = plt.get_cmap("plasma")
    for ax, direction in zip(axes, ("advance", "recede")):
        for k, eta in enumerate(etas):
            cs = [c for c in sel if c.direction == direction and np.isclose(c.eta, eta)]
            if not cs:
                continue
            col = cmap(k / max(len(etas) - 1, 1))
            shift = _own_starts(cs)[0] if own else np.zeros(len(cs))
            ca = np.concatenate([c.ca for c in cs])
            th = np.concatenate([c.theta - d for c, d in zip(cs, shift)])
            ok = ca > 0
            ax.scatter(ca[ok], th[ok], s=6, alpha=0.35, color=col,
                       label=f"η = {eta:g} Pa·s, η* = {ratio * eta:.3g} Pa·s")
            if own:
                pts = ensemble_table(cs)
                ax.errorbar([r["Ca"] for r in pts], [r["dtheta"] for r in pts],
                            yerr=[r["dtheta_se"] for r in pts], marker="o", ms=4, color=col, lw=1, capsize=2)
        ref_cases = [c for c in sel if c.direction == direction and np.isclose(c.eta, ref)]
        if ref_cases:
            try:
                fit, ts, _ = power_law(ref_cases, direction, ref_cases[0].eta_star,
                                       None if theta_s is None or own else theta_s.get(direction),
                                       per="case" if own else "sample", reference=reference)
                # solid over the reference runs' own Ca, dashed where it is extrapolated to the other η's;
                # beyond |cos θ| = 1 the law has no angle and is not drawn
                ca_all = [c.ca_mean for c in sel if c.ca_mean > 0]
                ca_ref = [c.ca_mean for c in ref_cases if c.ca_mean > 0]
                for lo, hi, style, label in (
                        (min(ca_all) / 3.0, max(ca_all) * 2.0, "k--", None),
                        (min(ca_ref) / 1.5, max(ca_ref) * 1.5, "k-",
                         f"fit at η = {ref:g}: A = {fit.A:.3g}, B = {fit.B:.3g}")):
                    grid = np.logspace(np.log10(lo), np.log10(hi), 100)
                    ang = power_law_angle(grid, float(ts), fit.A, fit.B, direction)
                    ax.plot(grid, ang - (ts if own else 0.0), style, lw=1.2 if label else 0.8, label=label)
            except (ParameterError, ValueError):
                pass
        ax.set_xscale("log")
        ax.set_xlabel("Ca = η v_t / γ")
        ax.set_ylabel(f"θd − θs of the run's own start ({direction}, deg)" if own else f"θd ({direction}, deg)")
        ax.set_title(f"η*/η = {ratio:g}")
        _legend(ax)
        ax.grid(alpha=0.3, which="both")
    if path:
        fig.savefig(path, dpi=130, bbox_inches="tight")
    return fig, axes


def _close(figure_and_axes) -> None:
    """Close a figure that :func:`analyse` has saved (pyplot keeps every open figure alive)."""
    pyplot().close(figure_and_axes[0])
