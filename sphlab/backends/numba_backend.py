"""The numba backend: built-in forces fused into compiled, parallel pair loops.

Per evaluation (one :meth:`Solver.derivatives`):

1. **geometry** — one pass over the Verlet *candidate* pairs (``cutoff +
   skin``) keeps those inside the group's cut-off and evaluates the kernel
   once for them (∇W factor ``F`` with ∇_i W_ij = F·(x_i − x_j), and W
   where a density sum or a wall needs it). Later passes of the same
   evaluation, and ``density_rate()`` of the next leapfrog kick, reuse it;
2. summation density (paper Eq. 8) — or dρ/dt (Eq. 3) for the density kick
   of the leapfrog;
3. the dummy-wall extrapolation of :class:`~sphlab.boundaries.DummyWall`
   (Adami et al. 2012) over fluid–solid pairs;
4. every accelerated force at once — pressure gradient (Eq. 9), Monaghan
   artificial viscosity (Eqs. 10–12), Morris laminar viscosity, the pairwise
   cohesion/adhesion force (Eqs. 13–15) with its virial, the Monaghan–Kajtar
   wall repulsion, the interfacial viscosity (Eq. 19) — and the continuity
   dρ/dt (Eq. 3).

Parallelism without write races: the pair list (sorted by ``i``) is cut into
chunks (:func:`chunk_count`, by length only), each chunk adds into its own
accumulator, and the accumulators are summed in order afterwards — the
result is the same for any thread count. :class:`ThreadPolicy` runs each
pass on one thread or on all of them, whichever its timings say is faster
(on a loaded machine a parallel region can wait tens of ms for its threads).

The formulas are those of the NumPy classes, term for term: the classes stay
the readable reference, and ``tests/test_backend.py`` checks agreement to
1e-10 relative. Built-in classes are matched by exact type. Anything else —
a user's :class:`~sphlab.forces.base.Force`, per-particle terms such as
:class:`~sphlab.forces.gravity.Gravity` or relaxation damping (cheap in
NumPy), a second instance of an accelerated class, a custom boundary or
density model — runs its NumPy method on ``ctx.pairs``, which then builds
the NumPy pair geometry on first access (:class:`~sphlab.backends.LazyPairs`).
The two wall forces' time-step limits read what their ``accelerate`` would
have stored (closest wall distance, largest drag rate); the engine stores
the same values.
"""
from __future__ import annotations

import math
import time

import numba
import numpy as np
from numba import njit, prange

from ..boundaries import Boundary, DummyWall
from ..context import StepContext
from ..density import ContinuityDensity, DensityModel, SummationDensity
from ..forces.pressure import PressureGradient
from ..forces.viscosity import ArtificialViscosity, LaminarViscosity
from ..kernels import CubicSpline, Gaussian, QuinticSpline, WendlandC2, WendlandC4
from . import LazyPairs

#: kernel classes with a compiled shape function, and their ids in the kernels below
KERNEL_IDS = {Gaussian: 0, CubicSpline: 1, QuinticSpline: 2, WendlandC2: 3, WendlandC4: 4}

# flag and parameter slots of the fused force pass
F_P, F_AV, F_LV, F_CD, F_PW, F_VIR, F_WR, F_IV, N_FLAGS = range(9)
(P_ALPHA, P_BETA, P_EPS_AV, P_ETA, P_EPS_LV, P_PW_ALPHA, P_PW_A1, P_PW_A2, P_PW_H1, P_PW_H2,
 P_PW_RANGE, P_WR_K, P_WR_H, P_IV_COEF, P_IV_L0, N_PARAMS) = range(16)


# --- compiled building blocks -------------------------------------------------------------------

@njit(cache=True, inline="always")
def _shape(kid, dim, q):
    """Un-normalised kernel shape w(q) and dw/dq (formulas of :mod:`sphlab.kernels`)."""
    if kid == 0:  # Gaussian, truncated at q = 3
        if q < 3.0:
            e = math.exp(-q * q)
            return e, -2.0 * q * e
        return 0.0, 0.0
    if kid == 1:  # cubic spline
        if q <= 1.0:
            return 1.0 - 1.5 * q * q + 0.75 * q ** 3, -3.0 * q + 2.25 * q * q
        t = max(2.0 - q, 0.0)
        return 0.25 * t ** 3, -0.75 * t * t
    if kid == 2:  # quintic spline
        a = max(3.0 - q, 0.0)
        b = max(2.0 - q, 0.0)
        c = max(1.0 - q, 0.0)
        return (a ** 5 - 6.0 * b ** 5 + 15.0 * c ** 5,
                -5.0 * (a ** 4 - 6.0 * b ** 4 + 15.0 * c ** 4))
    t = max(1.0 - 0.5 * q, 0.0)
    if kid == 3:  # Wendland C2
        if dim == 1:
            return t ** 3 * (1.5 * q + 1.0), -1.5 * t * t * (1.5 * q + 1.0) + 1.5 * t ** 3
        return t ** 4 * (2.0 * q + 1.0), -5.0 * q * t ** 3
    # Wendland C4
    if dim == 1:
        return (t ** 5 * (2.0 * q * q + 2.5 * q + 1.0),
                -2.5 * t ** 4 * (2.0 * q * q + 2.5 * q + 1.0) + t ** 5 * (4.0 * q + 2.5))
    return (t ** 6 * (35.0 / 12.0 * q * q + 3.0 * q + 1.0),
            -3.0 * t ** 5 * (35.0 / 12.0 * q * q + 3.0 * q + 1.0) + t ** 6 * (35.0 / 6.0 * q + 3.0))


@njit(cache=True, inline="always")
def _spline_dwdq(q):
    """dw/dq of the un-normalised cubic spline of paper Eq. 15 (``w(0) = 1``)."""
    if q <= 1.0:
        return -3.0 * q + 2.25 * q * q
    t = max(2.0 - q, 0.0)
    return -0.75 * t * t


@njit(cache=True, inline="always")
def _separation(x, i, j, d, per, L, iL):
    """x_i − x_j as (dx0, dx1, dx2) (zeros beyond ``d``); nearest periodic image if ``per``.

    ``L`` holds the periods and ``iL`` their inverses (0 on open axes, which
    leaves those components unchanged). The branch on ``per`` is hoisted by
    the caller's constant: a per-pair test on ``L[k]`` was 4× slower.
    """
    dx0 = x[i, 0] - x[j, 0]
    dx1 = 0.0
    dx2 = 0.0
    if d > 1:
        dx1 = x[i, 1] - x[j, 1]
    if d > 2:
        dx2 = x[i, 2] - x[j, 2]
    if per:
        dx0 -= L[0] * np.rint(dx0 * iL[0])
        if d > 1:
            dx1 -= L[1] * np.rint(dx1 * iL[1])
        if d > 2:
            dx2 -= L[2] * np.rint(dx2 * iL[2])
    return dx0, dx1, dx2


@njit(parallel=True, cache=True)
def _geometry_pass(I, J, bounds, x, per, L, iL, c2, kid, h, sigma, want_w, Ic, Jc, F, W, counts):
    """Keep the candidate pairs with r² < c2 and evaluate the kernel once for them.

    Chunk ``t`` writes its kept pairs to ``[bounds[t], bounds[t] + counts[t])``
    of ``Ic, Jc`` (indices), ``F`` (∇_i W_ij = F·(x_i − x_j), m^-(d+2)) and,
    when ``want_w``, ``W`` (m^-d). Later passes of the same evaluation read
    these instead of recomputing square roots and exponentials. For the
    Gaussian (``kid = 0``) ``F`` receives −r²/h² (−inf beyond 3h) and the
    caller finishes with a vectorised exponential.
    """
    nt = bounds.size - 1
    d = x.shape[1]
    sh = sigma / h
    ih = 1.0 / h
    h2 = h * h
    ih2 = 1.0 / h2
    for t in prange(nt):
        o = bounds[t]
        for p in range(bounds[t], bounds[t + 1]):
            i = I[p]
            j = J[p]
            dx0, dx1, dx2 = _separation(x, i, j, d, per, L, iL)
            r2 = dx0 * dx0 + dx1 * dx1 + dx2 * dx2
            if r2 >= c2:
                continue
            Ic[o] = i
            Jc[o] = j
            if kid == 0:
                # Gaussian: ∇W = −2σ/h² e^{−r²/h²} dx needs neither √ nor a division. Only −r²/h²
                # is stored here; the caller takes the exponential with NumPy's vectorised exp
                # (several times faster than a scalar exp per pair).
                F[o] = -r2 * ih2 if r2 < 9.0 * h2 else -np.inf
            else:
                r = math.sqrt(r2)
                w, dw = _shape(kid, d, r * ih)
                F[o] = (sh * dw) / r if r > 0.0 else 0.0
                if want_w:
                    W[o] = sigma * w
            o += 1
        counts[t] = o - bounds[t]


@njit(parallel=True, cache=True)
def _force_pass(I, J, F, bounds, counts, x, per, L, iL, m, rho, pr, c, v, vw, nrm, wiv, h, sym, fl, fp,
                acc_t, drho_t, vir_t, rate_t, rmin_t):
    """All accelerated pair terms of one group on the kept pairs; see the module notes.

    ``sym = 1`` for fluid–fluid pairs (``j`` gets the reaction), 0 for
    fluid–solid pairs. ``v`` are the velocities (continuity, interfacial
    viscosity), ``vw`` the velocities viscous terms see at ``j`` (the no-slip
    ghost velocity of a wall); ``nrm`` the solids' unit normals and ``wiv``
    the per-particle area weights of the interfacial viscosity. Besides the
    sums it returns, per thread, the interfacial drag rate per particle
    (``rate_t``) and the smallest wall-repulsion distance (``rmin_t``), which
    the two forces' time-step limits read. Pairs are sorted by ``i``: the i-particle's data and sums stay in
    registers over its run of pairs.
    """
    nt = bounds.size - 1
    d = x.shape[1]
    doP = fl[0] != 0
    doAV = fl[1] != 0
    doLV = fl[2] != 0
    doCD = fl[3] != 0
    doPW = fl[4] != 0
    doVIR = fl[5] != 0
    doAcc = doP or doAV or doLV or doPW
    doU = doAV or doLV
    alpha = fp[0]
    beta = fp[1]
    eps_av = fp[2] * h * h
    eta2 = 2.0 * fp[3]
    eps_lv = fp[4] * h * h
    pw_alpha = fp[5]
    a1h = fp[6] / fp[8] if doPW else 0.0
    a2h = fp[7] / fp[9] if doPW else 0.0
    h1 = fp[8]
    h2 = fp[9]
    pw_range2 = fp[10] * fp[10]
    doWR = fl[6] != 0
    doIV = fl[7] != 0
    wr_k = fp[11]
    wr_h = fp[12]
    wr_range = 2.0 * fp[12]
    iv_coef = fp[13]
    iv_l0 = fp[14]
    doAcc = doAcc or doWR or doIV
    for t in prange(nt):
        acc = acc_t[t]
        drho = drho_t[t]
        vir = vir_t[t]
        if doAcc:
            acc[:, :] = 0.0
        if doCD:
            drho[:] = 0.0
        if doVIR:
            vir[:] = 0.0
        rate = rate_t[t]
        if doIV:
            rate[:] = 0.0
        rmin = np.inf
        ip = -1
        xi0 = xi1 = xi2 = 0.0
        vi0 = vi1 = vi2 = 0.0
        mi = pri = ci = rhoi = 0.0
        ai0 = ai1 = ai2 = 0.0
        dri = 0.0
        viri = 0.0
        for p in range(bounds[t], bounds[t] + counts[t] + 1):
            last = p == bounds[t] + counts[t]
            i = -2 if last else I[p]
            if i != ip:
                if ip >= 0:                # flush the previous i
                    if doAcc:
                        acc[ip, 0] += ai0
                        if d > 1:
                            acc[ip, 1] += ai1
                        if d > 2:
                            acc[ip, 2] += ai2
                    if doCD:
                        drho[ip] += dri
                    if doVIR:
                        vir[ip] += viri
                if last:
                    break
                ip = i
                xi0 = x[i, 0]
                vi0 = v[i, 0]
                if d > 1:
                    xi1 = x[i, 1]
                    vi1 = v[i, 1]
                if d > 2:
                    xi2 = x[i, 2]
                    vi2 = v[i, 2]
                mi = m[i]
                pri = pr[i] if doP else 0.0
                ci = c[i] if doAV else 0.0
                rhoi = rho[i] if doU else 0.0
                ai0 = ai1 = ai2 = 0.0
                dri = 0.0
                viri = 0.0
            j = J[p]
            Fp = F[p]
            dx0 = xi0 - x[j, 0]
            dx1 = 0.0
            dx2 = 0.0
            if d > 1:
                dx1 = xi1 - x[j, 1]
            if d > 2:
                dx2 = xi2 - x[j, 2]
            if per:
                dx0 -= L[0] * np.rint(dx0 * iL[0])
                if d > 1:
                    dx1 -= L[1] * np.rint(dx1 * iL[1])
                if d > 2:
                    dx2 -= L[2] * np.rint(dx2 * iL[2])
            r2 = dx0 * dx0 + dx1 * dx1 + dx2 * dx2
            if r2 == 0.0:
                continue                   # coincident particles: ∇W = 0 and no pair direction
            mj = m[j]
            if doCD:
                vdw = (vi0 - v[j, 0]) * dx0
                if d > 1:
                    vdw += (vi1 - v[j, 1]) * dx1
                if d > 2:
                    vdw += (vi2 - v[j, 2]) * dx2
                vdw *= Fp
                dri += mj * vdw
                if sym:
                    drho[j] += mi * vdw
            if not doAcc:
                continue
            s = 0.0                        # a_i −= m_j s ∇W, a_j += m_i s ∇W
            if doP:
                s += pri + pr[j]
            u0 = 0.0                       # v_i − v_j as viscous terms see it
            u1 = 0.0
            u2 = 0.0
            if doU:
                u0 = vi0 - vw[j, 0]
                if d > 1:
                    u1 = vi1 - vw[j, 1]
                if d > 2:
                    u2 = vi2 - vw[j, 2]
            if doAV:
                # Π = (−α c̄ μ + β μ²)/ρ̄ with μ = h v·r/(r² + εh²) for v·r < 0, else 0; written
                # branch-free (v·r < 0 is a coin toss per pair) with one division
                vn = min(u0 * dx0 + u1 * dx1 + u2 * dx2, 0.0)
                den = r2 + eps_av
                s += (h * vn * (-alpha * 0.5 * (ci + c[j]) * den + beta * h * vn)
                      / (den * den * 0.5 * (rhoi + rho[j])))
            lam = 0.0                      # a_i += m_j lam v_ij, a_j −= m_i lam v_ij
            if doLV:
                lam = eta2 / (rhoi * rho[j]) * (r2 * Fp) / (r2 + eps_lv)
            sp = 0.0                       # pair force F_ij = sp · dx (N)
            if doPW and r2 < pw_range2:
                r = math.sqrt(r2)
                du = a1h * _spline_dwdq(r / h1) - a2h * _spline_dwdq(r / h2)
                sp = -pw_alpha * du / r
                if doVIR:
                    wv = 0.5 * r2 * sp
                    viri += wv
                    vir[j] += wv
            if doWR or doIV:
                r = math.sqrt(r2)
                if doWR and r < wr_range:
                    # Monaghan–Kajtar: (K/β) W(q)/r² · 2 m_j/(m_i + m_j), W = (1 + 2.5q + 2q²)(2 − q)⁵
                    q = r / wr_h
                    tq = max(2.0 - q, 0.0)
                    sp += (wr_k * ((1.0 + 2.5 * q + 2.0 * q * q) * tq ** 5) / (r * r)) * (2.0 * mj / (mi + mj)) * mi
                    rmin = min(rmin, r)
                if doIV and r <= iv_l0:
                    # paper Eq. 19: F = −w_j S η*/(L0/2) (Δv − (Δv·n) n), Δv = v_i − v_j
                    ci_ = wiv[j] * iv_coef
                    w0 = vi0 - v[j, 0]
                    w1 = 0.0
                    w2 = 0.0
                    if d > 1:
                        w1 = vi1 - v[j, 1]
                    if d > 2:
                        w2 = vi2 - v[j, 2]
                    dvn = w0 * nrm[j, 0]
                    if d > 1:
                        dvn += w1 * nrm[j, 1]
                    if d > 2:
                        dvn += w2 * nrm[j, 2]
                    g_ = -ci_ / mi
                    ai0 += g_ * (w0 - dvn * nrm[j, 0])
                    if d > 1:
                        ai1 += g_ * (w1 - dvn * nrm[j, 1])
                    if d > 2:
                        ai2 += g_ * (w2 - dvn * nrm[j, 2])
                    rate[i] += ci_ / mi
            gi = -mj * s * Fp + sp / mi
            li = mj * lam
            ai0 += gi * dx0 + li * u0
            ai1 += gi * dx1 + li * u1
            ai2 += gi * dx2 + li * u2
            if sym:
                gj = mi * s * Fp - sp / mj
                lj = mi * lam
                acc[j, 0] += gj * dx0 - lj * u0
                if d > 1:
                    acc[j, 1] += gj * dx1 - lj * u1
                if d > 2:
                    acc[j, 2] += gj * dx2 - lj * u2
        rmin_t[t] = rmin


@njit(parallel=True, cache=True)
def _wcsph_pass_2d(I, J, F, bounds, counts, x, m, rho, pr, c, v, h, fl, fp, acc_t, drho_t):
    """:func:`_force_pass` specialised to the weakly-compressible core: 2D, fluid–fluid, not periodic,
    pressure gradient (Eq. 9) and/or artificial viscosity (Eqs. 10–12) and/or continuity (Eq. 3) only.

    The same expressions in the same order as the general pass (results agree
    to round-off; tested), without its per-pair tests of flags, dimension and
    periodicity: ≈ 15 % faster on the reference block.
    """
    nt = bounds.size - 1
    doP = fl[0] != 0
    doAV = fl[1] != 0
    doCD = fl[3] != 0
    doAcc = doP or doAV
    alpha = fp[0]
    beta = fp[1]
    eps_av = fp[2] * h * h
    for t in prange(nt):
        acc = acc_t[t]
        drho = drho_t[t]
        if doAcc:
            acc[:, :] = 0.0
        if doCD:
            drho[:] = 0.0
        ip = -1
        xi0 = xi1 = vi0 = vi1 = 0.0
        mi = pri = ci = rhoi = 0.0
        ai0 = ai1 = dri = 0.0
        end = bounds[t] + counts[t]
        for p in range(bounds[t], end):
            i = I[p]
            if i != ip:
                if ip >= 0:
                    if doAcc:
                        acc[ip, 0] += ai0
                        acc[ip, 1] += ai1
                    if doCD:
                        drho[ip] += dri
                ip = i
                xi0 = x[i, 0]
                xi1 = x[i, 1]
                vi0 = v[i, 0]
                vi1 = v[i, 1]
                mi = m[i]
                pri = pr[i] if doP else 0.0
                ci = c[i] if doAV else 0.0
                rhoi = rho[i] if doAV else 0.0
                ai0 = ai1 = dri = 0.0
            j = J[p]
            Fp = F[p]
            dx0 = xi0 - x[j, 0]
            dx1 = xi1 - x[j, 1]
            r2 = dx0 * dx0 + dx1 * dx1
            if r2 == 0.0:
                continue
            mj = m[j]
            u0 = vi0 - v[j, 0]
            u1 = vi1 - v[j, 1]
            if doCD:
                vdw = (u0 * dx0 + u1 * dx1) * Fp
                dri += mj * vdw
                drho[j] += mi * vdw
            if not doAcc:
                continue
            sc = 0.0
            if doP:
                sc += pri + pr[j]
            if doAV:
                vn = min(u0 * dx0 + u1 * dx1, 0.0)
                den = r2 + eps_av
                sc += (h * vn * (-alpha * 0.5 * (ci + c[j]) * den + beta * h * vn)
                       / (den * den * 0.5 * (rhoi + rho[j])))
            gi = -mj * sc * Fp
            ai0 += gi * dx0
            ai1 += gi * dx1
            gj = mi * sc * Fp
            acc[j, 0] += gj * dx0
            acc[j, 1] += gj * dx1
        if ip >= 0:
            if doAcc:
                acc[ip, 0] += ai0
                acc[ip, 1] += ai1
            if doCD:
                drho[ip] += dri


@njit(parallel=True, cache=True)
def _summation_pass(I, J, W, bounds, counts, m, sym, rho_t):
    """Σ_j m_j W_ij onto i (and onto j for fluid–fluid pairs)."""
    nt = bounds.size - 1
    for t in prange(nt):
        rho = rho_t[t]
        rho[:] = 0.0
        for p in range(bounds[t], bounds[t] + counts[t]):
            i = I[p]
            j = J[p]
            rho[i] += m[j] * W[p]
            if sym:
                rho[j] += m[i] * W[p]


@njit(parallel=True, cache=True)
def _dummy_wall_pass(I, J, W, bounds, counts, x, per, L, iL, p, rho, v, g, nf, sw_t, sp_t, sv_t):
    """Adami sums over fluid–solid pairs onto the solid j: Σ W, Σ (p + ρ g·(x_w − x_f)) W, Σ v W."""
    nt = bounds.size - 1
    d = x.shape[1]
    for t in prange(nt):
        sw = sw_t[t]
        spp = sp_t[t]
        sv = sv_t[t]
        sw[:] = 0.0
        spp[:] = 0.0
        sv[:, :] = 0.0
        for q in range(bounds[t], bounds[t] + counts[t]):
            i = I[q]
            j = J[q]
            Wq = W[q]
            dx0, dx1, dx2 = _separation(x, i, j, d, per, L, iL)
            gdx = -(dx0 * g[0] + dx1 * g[1] + dx2 * g[2])
            k = j - nf
            sw[k] += Wq
            spp[k] += (p[i] + rho[i] * gdx) * Wq
            for a in range(d):
                sv[k, a] += v[i, a] * Wq


# --- configuration of the fused pass per force class --------------------------------------------

def _cfg_pressure(f: PressureGradient, ff, fs) -> bool:
    ff["flags"][F_P] = 1
    if f.solids and fs is not None:
        fs["flags"][F_P] = 1
    return True


def _cfg_artificial(f: ArtificialViscosity, ff, fs) -> bool:
    for grp in (ff, fs) if f.solids else (ff,):
        if grp is None:
            continue
        grp["flags"][F_AV] = 1
        grp["params"][[P_ALPHA, P_BETA, P_EPS_AV]] = (f.alpha, f.beta, f.eps)
        grp["wall_velocity"] = grp["wall_velocity"] or grp is fs
    return True


def _cfg_laminar(f: LaminarViscosity, ff, fs) -> bool:
    for grp in (ff, fs) if f.solids else (ff,):
        if grp is None:
            continue
        grp["flags"][F_LV] = 1
        grp["params"][[P_ETA, P_EPS_LV]] = (f.eta, f.eps)
        grp["wall_velocity"] = grp["wall_velocity"] or grp is fs
    return True


def _cfg_pairwise(f, ff, fs) -> bool:
    pot = f.potential
    common = (pot._a1, pot._a2, pot.h1, pot.h2, pot.range)
    if f.alpha1 > 0:
        ff["flags"][F_PW] = 1
        ff["flags"][F_VIR] = 1 if f.store_virial else 0
        ff["params"][[P_PW_ALPHA, P_PW_A1, P_PW_A2, P_PW_H1, P_PW_H2, P_PW_RANGE]] = (f.alpha1, *common)
    if "fs" in f.groups and fs is not None:
        fs["flags"][F_PW] = 1
        fs["params"][[P_PW_ALPHA, P_PW_A1, P_PW_A2, P_PW_H1, P_PW_H2, P_PW_RANGE]] = (f.alpha2, *common)
    return True


def _cfg_wall_repulsion(f, ff, fs) -> bool:
    if fs is None:
        return True                        # no solids: nothing to repel from
    fs["flags"][F_WR] = 1
    fs["params"][[P_WR_K, P_WR_H]] = (f.K / f.beta, f.h_mk)
    fs["wall_repulsion"] = f
    return True


def _cfg_interfacial(f, ff, fs) -> bool:
    if fs is None:
        return True
    if f._weights is None:                 # setup found no solids
        return False
    d = f._dim
    fs["flags"][F_IV] = 1
    # the NumPy force's cut (Eq. 19's r <= L0, a hair above L0 so that lattice pairs at r = L0 count)
    fs["params"][[P_IV_COEF, P_IV_L0]] = (f.unit_coefficient(d), f.pair_cut)
    fs["interfacial"] = f
    return True


#: force class -> (terms it uses, configurator); looked up by exact type. A configurator
#: returning False leaves the force to its NumPy method.
FORCE_TERMS: dict[type, tuple[tuple[int, ...], object]] = {
    PressureGradient: ((F_P,), _cfg_pressure),
    ArtificialViscosity: ((F_AV,), _cfg_artificial),
    LaminarViscosity: ((F_LV,), _cfg_laminar),
}

# the paper's forces (Eqs. 13–19), registered when their modules exist
try:
    from ..forces.pairwise import CACHE_KEY as _PW_KEY, PairwiseForce
    FORCE_TERMS[PairwiseForce] = ((F_PW,), _cfg_pairwise)
except ImportError:  # pragma: no cover - module not written yet
    PairwiseForce = None
    _PW_KEY = "pairwise"
try:
    from ..forces.wall_repulsion import WallRepulsion
    FORCE_TERMS[WallRepulsion] = ((F_WR,), _cfg_wall_repulsion)
except ImportError:  # pragma: no cover
    WallRepulsion = None
try:
    from ..forces.interfacial_viscosity import InterfacialViscosity
    FORCE_TERMS[InterfacialViscosity] = ((F_IV,), _cfg_interfacial)
except ImportError:  # pragma: no cover
    InterfacialViscosity = None


def unsupported(solver) -> str | None:
    """Why the numba engine cannot run ``solver`` (``None`` when it can)."""
    if type(solver.kernel) not in KERNEL_IDS:
        return f"no compiled kernel for {type(solver.kernel).__name__}"
    return None


# --- the engine ---------------------------------------------------------------------------------

def chunk_count(n_pairs: int) -> int:
    """Chunks a pair list is cut into: by its length only, never by the thread count.

    Each chunk has its own accumulator and the chunks are summed in order, so
    a result does not depend on how many threads ran (restarts stay
    bit-identical on a machine under a different load).
    """
    if n_pairs < 20_000:
        return 1
    return 4 if n_pairs < 400_000 else 8


class ThreadPolicy:
    """Picks the threads of each compiled pass: all of them, or one when that is faster.

    On a machine whose cores are busy with other work a parallel region waits
    for its threads to be scheduled (tens of ms per pass on an oversubscribed
    2-core machine), far longer than the pass itself. The policy keeps the
    median cost per pair of the last five runs of each pass with each choice
    (three of each to start with), re-tries the other choice every
    ``probe_every`` runs, and uses all threads only when they take less than
    ``margin`` times the single-thread cost. Results do not depend
    on the choice (see :func:`chunk_count`).

    Parameters
    ----------
    threads : int or "auto"
        A fixed count, or ``"auto"``: 1 or ``numba.config.NUMBA_NUM_THREADS``.
    """

    def __init__(self, threads="auto", probe_every: int = 40, margin: float = 0.85) -> None:
        top = int(numba.config.NUMBA_NUM_THREADS)
        if threads == "auto":
            self.options = sorted({1, top})
        else:
            from ..validation import check_int
            self.options = [check_int("threads", threads, 1, top)]
        self.probe_every = probe_every
        self.margin = margin
        #: cost (s per pair, median of the last five runs) of each (pass, threads)
        self.cost: dict = {}
        self._n: dict = {}
        self._hist: dict = {}

    def choose(self, key="pass") -> int:
        """Threads for the next run of pass ``key``."""
        if len(self.options) == 1:
            return self.options[0]
        n = self._n[key] = self._n.get(key, 0) + 1
        fewest = min((len(self._hist.get((key, k), ())), k) for k in self.options)
        if fewest[0] < 3:                  # warm-up: three timings of each choice, alternating
            return self.options[n % len(self.options)] if fewest[0] else fewest[1]
        # more threads only when clearly faster (a busy machine makes them erratic)
        best = min(self.options, key=lambda k: self.cost[key, k] * (1.0 if k == 1 else 1.0 / self.margin))
        if n % self.probe_every == 0:
            return next(k for k in self.options if k != best)
        return best

    def record(self, key, threads: int, seconds: float, pairs: int) -> None:
        """Add a timing of pass ``key`` run with ``threads`` over ``pairs`` pairs (median of the last 5)."""
        if len(self.options) == 1:
            return
        hist = self._hist.setdefault((key, threads), [])
        hist.append(seconds / max(pairs, 1))
        del hist[:-5]
        self.cost[key, threads] = float(np.median(hist))

    def __repr__(self) -> str:
        return f"ThreadPolicy(options={self.options}, ns_per_pair=" + str(
            {f"{_key_name(k)}/{t}": round(1e9 * v, 2) for (k, t), v in self.cost.items()}) + ")"


def _key_name(key) -> str:
    """A pass key as text: a kernel's name, or ``force:GROUP:[active flags]`` for the fused force pass."""
    if isinstance(key, tuple):
        flags = np.frombuffer(key[2], np.int64).nonzero()[0].tolist() if len(key) > 2 else []
        return f"{key[0]}:{key[1]}:{flags}"
    return getattr(key, "__name__", str(key))


class _PairwiseCache(dict):
    """``ctx.cache["pairwise"]`` of an accelerated step: ``virial`` computed, pair arrays on demand."""

    def __init__(self, virial, force, ctx) -> None:
        super().__init__(virial=virial)
        self._force = force
        self._ctx = ctx

    def _fill(self) -> None:
        ff = self._ctx.group("ff")
        k, f = self._force.pair_forces(ff, self._force.alpha1)
        self.update(i=ff.i[k], j=ff.j[k], dx=ff.dx[k], f=f)

    def __missing__(self, key):
        if key in ("i", "j", "dx", "f"):
            self._fill()
            return dict.__getitem__(self, key)
        raise KeyError(key)

    def get(self, key, default=None):
        try:
            return self[key]
        except KeyError:
            return default

    def __contains__(self, key) -> bool:
        return key in ("virial", "i", "j", "dx", "f")


class AcceleratedDensity(DensityModel):
    """A built-in density model evaluated by the engine (wraps the reference instance).

    ``update(ctx)`` of the engine's last context runs the compiled pass;
    attribute access (``solids``, ``groups`` …) goes to the wrapped model,
    available as :attr:`model`.
    """

    def __init__(self, model: DensityModel, engine: "NumbaEngine") -> None:
        self.model = model
        self.groups = model.groups
        self.evolves = model.evolves
        self._engine = engine

    def update(self, ctx):
        return self._engine.density_update(ctx)

    def __getattr__(self, name):
        if name in ("model", "_engine"):
            raise AttributeError(name)
        return getattr(self.model, name)

    def __repr__(self) -> str:
        return repr(self.model)


class NumbaEngine:
    """Runs :meth:`Solver.derivatives` with compiled kernels (see the module notes).

    Attributes
    ----------
    accelerated : list
        Forces evaluated in the fused pass.
    fallback : list
        Forces that run their own NumPy ``accelerate``.
    """

    name = "numba"

    def __init__(self, solver, threads="auto") -> None:
        self.solver = solver
        k = solver.kernel
        self.kid = KERNEL_IDS[type(k)]
        self.h = float(k.h)
        self.sigma = float(k.sigma)
        self.w0 = float(k.w0())
        nb = solver.neighbours
        self._groups = {}
        for g in nb.groups:
            self._groups[g] = {"flags": np.zeros(N_FLAGS, np.int64), "params": np.zeros(N_PARAMS),
                               "wall_velocity": False, "c2": float(nb.cutoffs[g]) ** 2}
        ff = self._groups.get("ff")
        fs = self._groups.get("fs")
        self.accelerated, self.fallback = [], []
        used: set = set()
        self._pairwise = None
        for f in solver.forces:
            entry = FORCE_TERMS.get(type(f))
            if entry is None or ff is None or used & set(entry[0]):
                self.fallback.append(f)
                continue
            if not entry[1](f, ff, fs):
                self.fallback.append(f)
                continue
            used |= set(entry[0])
            self.accelerated.append(f)
            if PairwiseForce is not None and type(f) is PairwiseForce and f.store_virial and f.alpha1 > 0:
                self._pairwise = f
        dens = solver.density
        self._density_kind = None
        if type(dens) is SummationDensity:
            self._density_kind = "summation"
        elif type(dens) is ContinuityDensity:
            self._density_kind = "continuity"
        self._density_solids = bool(getattr(dens, "solids", False))
        self.density_model = dens
        if self._density_kind is not None:
            solver.density = AcceleratedDensity(dens, self)
        # boundaries: DummyWall compiled, no-op prepares skipped, others in NumPy
        self._boundaries = []
        for b in solver.boundaries:
            if type(b) is DummyWall:
                self._boundaries.append(("dummy", b))
            elif type(b).prepare is not Boundary.prepare:
                self._boundaries.append(("numpy", b))
        #: how many threads each compiled pass uses (see :class:`ThreadPolicy`)
        self.threads = ThreadPolicy(threads)
        #: use the lean 2D pass for the weakly-compressible core (pressure, AV, continuity) when it applies
        self.specialise = True
        #: how often each compiled pass ran (by name, e.g. ``"wcsph2d:ff:[0, 1, 3]"``)
        self.calls: dict[str, int] = {}
        self._cand_src: dict = {}
        self._cand: dict = {}
        self._geo: dict = {}
        self._geo_buf: dict = {}
        self._eval = 0
        self._x = None
        self._ctx = None
        # which groups need kernel values W (not only gradients)
        self._need_w = {g: False for g in self._groups}
        if "ff" in self._need_w:
            self._need_w["ff"] = self._density_kind == "summation"
        if "fs" in self._need_w:
            self._need_w["fs"] = ((self._density_kind == "summation" and self._density_solids)
                                  or any(k == "dummy" for k, _ in self._boundaries))

    # --- pair lists ----------------------------------------------------------------------------
    def _candidates(self, g: str):
        """int32 candidate lists and per-thread chunk bounds of group g (refreshed after a rebuild)."""
        i, j = self.solver.neighbours.candidates(g)
        nt = chunk_count(i.size)
        src = self._cand_src.get(g)
        if src is None or src[0] is not i or src[1] is not j or src[2] != nt:
            idx_t = np.int32 if self.solver.particles.n < 2 ** 31 - 1 else np.int64
            bounds = np.linspace(0, i.size, nt + 1).round().astype(np.int64)
            self._cand[g] = (np.ascontiguousarray(i, dtype=idx_t), np.ascontiguousarray(j, dtype=idx_t), bounds)
            self._cand_src[g] = (i, j, nt)
        return self._cand[g]

    def _call(self, kernel, bounds, *args, key=None) -> None:
        """Run a compiled pass over the chunks ``bounds`` with the policy's thread count; time it.

        ``key`` names the pass for the thread policy (default: the kernel);
        passes of one kernel whose cost per pair differs (the fused force pass
        with and without forces) need their own keys, or their timings mix.
        """
        chunks = bounds.size - 1
        n_pairs = int(bounds[-1])
        key = kernel if key is None else key
        self.calls[_key_name(key)] = self.calls.get(_key_name(key), 0) + 1
        nt = min(self.threads.choose(key), chunks) if chunks > 1 else 1
        numba.set_num_threads(nt)
        t0 = time.perf_counter()
        kernel(*args)
        if chunks > 1:
            self.threads.record(key, nt, time.perf_counter() - t0, n_pairs)

    def _periods(self, d: int):
        """``(periodic?, L, 1/L)`` with three entries (0 on open axes)."""
        L = np.zeros(3)
        L[:d] = self.solver.domain.lengths(d)
        iL = np.where(L > 0, 1.0 / np.where(L > 0, L, 1.0), 0.0)
        return bool(np.any(L > 0)), L, iL

    def _geometry(self, g: str):
        """Kept pairs of group g and their kernel values at this evaluation's positions (cached).

        Returns ``(I, J, F, W, bounds, counts)``; see :func:`_geometry_pass`.
        """
        geo = self._geo.get(g)
        if geo is not None and geo[0] == self._eval:
            return geo[1]
        I, J, bounds = self._candidates(g)
        n = I.size
        buf = self._geo_buf.get(g)
        if buf is None or buf[0].size != n or buf[0].dtype != I.dtype:
            want_w = self._need_w[g]
            buf = (np.empty(n, I.dtype), np.empty(n, I.dtype), np.empty(n), np.empty(n if want_w else 0))
            self._geo_buf[g] = buf
        Ic, Jc, F, W = buf
        counts = np.zeros(bounds.size - 1, np.int64)
        d = self._x.shape[1]
        self._call(_geometry_pass, bounds, I, J, bounds, self._x, *self._periods(d), self._groups[g]["c2"],
                   self.kid, self.h, self.sigma, self._need_w[g], Ic, Jc, F, W, counts)
        if self.kid == 0:                  # Gaussian: F holds −r²/h²
            f_g = -2.0 * self.sigma / (self.h * self.h)
            for b, c in zip(bounds[:-1], counts):
                seg = F[b:b + c]
                np.exp(seg, out=seg)
                if self._need_w[g]:
                    np.multiply(seg, self.sigma, out=W[b:b + c])
                seg *= f_g
        out = (Ic, Jc, F, W, bounds, counts)
        self._geo[g] = (self._eval, out)
        return out

    # --- passes ----------------------------------------------------------------------------------
    def _summation(self) -> None:
        s = self.solver
        P, nf = s.particles, s.n_fluid
        n = P.n
        rho = np.zeros(n)
        rho[:nf] = P.m[:nf] * self.w0
        for g, sym in (("ff", 1), ("fs", 0)):
            if g not in self._groups or (g == "fs" and not self._density_solids):
                continue
            I, J, F, W, bounds, counts = self._geometry(g)
            buf = np.empty((bounds.size - 1, n))
            self._call(_summation_pass, bounds, I, J, W, bounds, counts, P.m, sym, buf)
            rho += buf.sum(axis=0)
        P.rho[:nf] = rho[:nf]

    def _pass(self, v, g: str, flags, params, c, pr, vw, acc, drho, vir) -> None:
        s = self.solver
        P = s.particles
        x = self._x
        n, d = x.shape
        I, J, F, W, bounds, counts = self._geometry(g)
        nt = bounds.size - 1
        grp = self._groups[g]
        forces_acc = flags[[F_P, F_AV, F_LV, F_PW, F_WR, F_IV]].any()
        acc_t = np.empty((nt, n, d) if forces_acc else (nt, 0, d))
        drho_t = np.empty((nt, n) if flags[F_CD] else (nt, 0))
        vir_t = np.empty((nt, n) if flags[F_VIR] else (nt, 0))
        rate_t = np.empty((nt, n) if flags[F_IV] else (nt, 0))
        rmin_t = np.empty(nt)
        if flags[F_IV]:
            iv = grp["interfacial"]
            nrm = np.ascontiguousarray(P.fields["normal"], dtype=np.float64)
            wiv = np.ascontiguousarray(iv._weights, dtype=np.float64)
        else:
            nrm, wiv = np.zeros((0, d)), np.zeros(0)
        periodic = self._periods(d)
        if (self.specialise and g == "ff" and d == 2 and not periodic[0]
                and not flags[[F_LV, F_PW, F_VIR, F_WR, F_IV]].any()):
            # the weakly-compressible core alone (pressure, AV, continuity): the lean 2D pass
            self._call(_wcsph_pass_2d, bounds, I, J, F, bounds, counts, x, P.m, P.rho, pr, c, v, self.h, flags,
                       params, acc_t, drho_t, key=("wcsph2d", g, flags.tobytes()))
            rmin_t[:] = np.inf
        else:
            self._call(_force_pass, bounds, I, J, F, bounds, counts, x, *periodic, P.m, P.rho, pr, c, v, vw,
                       nrm, wiv, self.h, 1 if g == "ff" else 0, flags, params, acc_t, drho_t, vir_t, rate_t, rmin_t,
                       key=("force", g, flags.tobytes()))
        if forces_acc:
            acc += acc_t.sum(axis=0)
        if flags[F_CD]:
            drho += drho_t.sum(axis=0)
        if flags[F_VIR]:
            vir += vir_t.sum(axis=0)
        # what the forces' time-step limits read (they set it in their own accelerate)
        if flags[F_WR]:
            rmin = float(rmin_t.min()) if nt else np.inf
            grp["wall_repulsion"]._closest = rmin if np.isfinite(rmin) else None
        if flags[F_IV]:
            rate = rate_t.sum(axis=0)
            hit = rate > 0
            grp["interfacial"]._kmax = float(rate.max()) if hit.any() else None

    def _continuity(self, v) -> np.ndarray:
        """dρ/dt (Eq. 3) at this evaluation's positions with velocities v."""
        s = self.solver
        n, d = self._x.shape
        drho = np.zeros(n)
        empty = np.zeros(0)
        for g in ("ff", "fs"):
            if g not in self._groups or (g == "fs" and not self._density_solids):
                continue
            flags = np.zeros(N_FLAGS, np.int64)
            flags[F_CD] = 1
            self._pass(v, g, flags, self._groups[g]["params"], empty, empty, v, None, drho, None)
        drho[s.n_fluid:] = 0.0
        return drho

    def _dummy_wall(self, b: DummyWall, ctx) -> None:
        """DummyWall.prepare with the fluid–solid sums compiled (same formulas)."""
        s = self.solver
        P, nf = s.particles, s.n_fluid
        n, d = P.x.shape
        ns = n - nf
        sw = np.zeros(ns)
        sp = np.zeros(ns)
        sv = np.zeros((ns, d))
        if "fs" in self._groups:
            I, J, F, W, bounds, counts = self._geometry("fs")
            nt = bounds.size - 1
            sw_t = np.empty((nt, ns))
            sp_t = np.empty((nt, ns))
            sv_t = np.empty((nt, ns, d))
            g3 = np.zeros(3)
            g3[:d] = b._g
            self._call(_dummy_wall_pass, bounds, I, J, W, bounds, counts, self._x, *self._periods(d), P.p, P.rho,
                       np.ascontiguousarray(P.v), g3, nf, sw_t, sp_t, sv_t)
            sw, sp, sv = sw_t.sum(axis=0), sp_t.sum(axis=0), sv_t.sum(axis=0)
        solid = slice(nf, n)
        has = sw > 0
        ps = np.where(has, sp / np.where(has, sw, 1.0), 0.0)
        if b.clamp_negative:
            ps = np.maximum(ps, 0.0)
        P.p[solid] = ps
        P.rho[solid] = ctx.eos.density(ps)
        if b.no_slip:
            vt = np.where(has[:, None], sv / np.where(has, sw, 1.0)[:, None], P.v[solid])
            P.fields["u_wall"][solid] = 2.0 * P.v[solid] - vt
            P.fields["u_wall"][:nf] = P.v[:nf]

    # --- the solver hooks ----------------------------------------------------------------------------
    def density_update(self, ctx):
        """The wrapped density model's ``update(ctx)``, compiled for the engine's own context."""
        if ctx is not self._ctx:
            return self.density_model.update(ctx)
        if self._density_kind == "summation":
            self._summation()
            return None
        return self._continuity(np.ascontiguousarray(self.solver.particles.v))

    def derivatives(self, rho_kick: float = 0.0):
        """Accelerations (n, d) and dρ/dt (or None): :meth:`Solver.derivatives` compiled."""
        s = self.solver
        P, nf = s.particles, s.n_fluid
        nb = s.neighbours
        nb.refresh(P.x, nf)
        x = np.array(P.x, dtype=np.float64, order="C")   # positions of this evaluation
        self._x = x
        self._eval += 1
        ctx = StepContext(P, LazyPairs(nb, x, s.kernel), s.kernel, s.eos, s.t, nf)
        self._ctx = ctx
        dens = s.density
        f = slice(0, nf)
        drho = None
        if not dens.evolves:
            dens.update(ctx)
        elif rho_kick:
            drho = dens.update(ctx)
            P.rho[f] += rho_kick * drho[f]
        P.p[f] = s.eos.pressure(P.rho[f])
        ctx.c = s.eos.sound_speed(P.rho)
        for kind, b in self._boundaries:
            if kind == "dummy":
                self._dummy_wall(b, ctx)
            else:
                b.prepare(ctx)
        n, d = x.shape
        acc = np.zeros((n, d))
        fused_cd = dens.evolves and drho is None and self._density_kind == "continuity"
        drho_f = np.zeros(n) if fused_cd else None
        vir = np.zeros(n)
        v = np.ascontiguousarray(P.v)
        pr = P.p / P.rho ** 2
        c = np.ascontiguousarray(ctx.c, dtype=np.float64)
        for g, grp in self._groups.items():
            flags = grp["flags"].copy()
            if fused_cd and (g == "ff" or self._density_solids):
                flags[F_CD] = 1
            if not flags.any():
                continue
            vw = np.ascontiguousarray(ctx.wall_velocity()) if grp["wall_velocity"] else v
            self._pass(v, g, flags, grp["params"], c, pr, vw, acc, drho_f if flags[F_CD] else None, vir)
        if self._pairwise is not None:
            ctx.cache[_PW_KEY] = _PairwiseCache(vir, self._pairwise, ctx)
        for fo in self.fallback:
            fo.accelerate(ctx, acc)
        if dens.evolves and drho is None:
            if fused_cd:
                drho_f[nf:] = 0.0
                drho = drho_f
            else:
                drho = dens.update(ctx)
        acc[nf:] = 0.0
        s.ctx = ctx
        return acc, drho

    def describe(self) -> str:
        acc = ", ".join(type(f).__name__ for f in self.accelerated) or "none"
        fb = ", ".join(type(f).__name__ for f in self.fallback) or "none"
        return (f"numba (threads {'/'.join(map(str, self.threads.options))}): compiled {acc}"
                f"{', ' + type(self.density_model).__name__ if self._density_kind else ''}; NumPy: {fb}")

    def __repr__(self) -> str:
        return f"NumbaEngine({self.describe()})"
