"""Checks for tutorial 06 (write your own force: a Tartakovsky–Meakin cosine pair force).

Units: the strength s in N/m (2D, per unit depth) or N (3D), lengths in m,
accelerations in m/s².
"""
from __future__ import annotations

import numpy as np

from . import _solutions_force as _sol
from ._core import CheckResult, as_number, close, no_answer, right, wrong

__all__ = ["check_cosine_force", "check_zero_crossing", "check_force_units"]

_NB = "06_write_your_own_force"


def _pair_returns_nothing(force) -> bool:
    """True when the pair function of a PairForce returns None (its body still empty)."""
    from ..forces.base import pair_arguments
    try:
        names = pair_arguments(force.pair)
        args = {a: 1.0 if a.endswith(("_i", "_j")) else getattr(force, a, 1.0) for a in names}
        return force.pair(**args) is None
    except Exception:  # noqa: BLE001 - an error is reported by the engine's run below
        return False


def check_cosine_force(force, s: float, h_tm: float) -> CheckResult:
    """Does ``force``, built with strength ``s`` (N/m) and range ``h_tm`` (m), give the cosine pair force
    ``F = s cos(1.5 π r/h_tm) x_ij/r`` (``r <= h_tm``)?

    ``force`` is a :class:`sphlab.forces.base.PairForce` (its ``pair`` function, run by the NumPy
    engine) or a plain :class:`sphlab.forces.base.Force` with its own ``accelerate``. The check calls
    ``force.accelerate(ctx, acc)`` on a small jittered block of liquid (masses varied by ±25 %, pairs
    reaching beyond ``h_tm``) and compares the accelerations (m/s²) with the reference.
    """
    from ..forces.base import PairForce
    ex = f"{_NB}.cosine_force"
    if force is None:
        return no_answer(ex, "the force", "an instance of your PairForce subclass")
    if isinstance(force, type):
        return wrong(ex, "that is the class, not a force.", f"pass an instance, e.g. MyForce(s={s:g}, h_tm={h_tm:g}).")
    if not callable(getattr(force, "accelerate", None)):
        return wrong(ex, "this object is not a force.", "subclass sphlab.forces.base.PairForce and write its pair "
                     "function.")
    pair_form = isinstance(force, PairForce)
    if pair_form and _pair_returns_nothing(force):
        return wrong(ex, "pair returns nothing (None).", "return the acceleration of i due to j along x_ij: "
                     "s*np.cos(1.5*np.pi*r/h_tm)/(r*m_i).")
    ctx = _sol.test_context(h_tm)
    acc = np.zeros_like(ctx.particles.x)
    try:
        force.accelerate(ctx, acc)
    except Exception as exc:  # noqa: BLE001 - any error of student code is reported, not raised
        hint = ("pair gets arrays of pairs: use np.cos (not math.cos), and name its arguments after what it reads "
                "(m_i, r) and after the force's attributes (s, h_tm)." if pair_form else
                "read the pairs with ff = ctx.group('ff'); ff.i, ff.j, ff.r, ff.dx (= x_i − x_j) are arrays.")
        return wrong(ex, f"accelerate raised {type(exc).__name__}: {exc}", hint)
    ref = _sol.reference_acceleration(s, h_tm, ctx)
    scale = float(np.abs(ref).max())

    def same(a, b, rtol=1e-6):
        return np.allclose(a, b, rtol=rtol, atol=1e-9 * scale)

    if not np.all(np.isfinite(acc)):
        return wrong(ex, "the acceleration has NaN or inf.",
                     "every pair has r > 0: divide by r and m_i, nothing else." if pair_form else
                     "divide dx by r only where r > 0.")
    if same(acc, ref):
        return right(ex, "the cosine force matches the reference on a 16-particle block.")
    if np.abs(acc).max() == 0.0:
        return wrong(ex, "the force added nothing.", "pair returns the coefficient of x_ij: s*np.cos(1.5*np.pi*r/h_tm)"
                     "/(r*m_i)." if pair_form else "add into acc in place (acc += ... or scatter), do not rebind it.")
    if same(acc, -ref):
        return wrong(ex, "the sign is off.", "x_ij = x_i − x_j points from j to i: a positive coefficient pushes i away "
                     "from j, as s cos(...) > 0 must for r < h_tm/3.")
    if same(acc, 2 * ref):
        return wrong(ex, "twice too strong.", "return the acceleration of i only; the engine gives j its reaction "
                     "itself." if pair_form else "each 'ff' pair appears once (i < j): add F/m_i to i and −F/m_j to "
                     "j once.")
    buffered = [_sol.buffered_acceleration(s, h_tm, ctx, newton3_first=first, newton3=n3)
                for first, n3 in ((False, True), (True, True), (False, False))]
    if any(np.allclose(acc, b, rtol=1e-6, atol=1e-9 * scale) for b in buffered):
        return wrong(ex, "each particle got the force of only one of its pairs.",
                     "acc[i] += v with repeated indices in i adds once per distinct index (NumPy buffers "
                     "fancy-index +=, the last pair wins): sum them with np.add.at(acc, i, v) or np.bincount "
                     "per column.")
    if abs(float(np.sum(acc * ctx.particles.m[:, None]))) > 1e-6 * scale * float(ctx.particles.m.sum()):
        return wrong(ex, "momentum is not conserved.", "Newton's third law: 'ff' pairs are stored once, so also "
                     "subtract F_ij/m_j from particle j.")
    for variant, what, hint in (
            ("no_inverse_r", "the direction is not a unit vector.",
             "the coefficient multiplies x_ij, whose length is r: divide by r."),
            ("no_mass", "that is a force, not an acceleration.", "a = F/m_i: divide by the mass m_i of particle i."),
            ("mass_j", "divided by the wrong mass.", "a_i = F_ij/m_i: the mass of the particle that is accelerated "
             "(m_i, not m_j).")):
        if same(acc, _sol.reference_acceleration(s, h_tm, ctx, variant=variant), rtol=1e-3):
            return wrong(ex, what, hint)
    far = _sol.reference_acceleration(s, h_tm, ctx, r_cut=np.inf)
    if same(acc, far, rtol=1e-3):
        return wrong(ex, "the force acts beyond h_tm.",
                     "give it def cutoff(self, kernel): return self.h_tm — by default a force reaches the kernel's "
                     "support." if pair_form else "keep only pairs with r <= h_tm: k = ff.within(h_tm).")
    return wrong(ex, "the accelerations do not match the reference.",
                 "return s*np.cos(1.5*np.pi*r/h_tm)/(r*m_i) (np.cos takes radians)." if pair_form else
                 "F_ij = s cos(1.5 π r/h_tm) (x_i − x_j)/r, and a = F/m (np.cos takes radians).")


def check_zero_crossing(r0, h_tm: float) -> CheckResult:
    """Is ``r0`` (m) the distance where the cosine force changes from repulsive to attractive?"""
    ex = f"{_NB}.zero_crossing"
    val = as_number(r0)
    if val is None:
        return no_answer(ex, "the zero crossing", "a distance in m")
    expected = _sol.zero_crossing(h_tm)
    if close(val, expected, 1e-6):
        return right(ex, f"cos(1.5 π r/h_tm) = 0 first at r = {val:.4g} m: repulsive inside, attractive outside.")
    if close(val, h_tm, 1e-6):
        return wrong(ex, "that is the second zero, at the cutoff.", "the first zero of cos(x) is x = π/2.")
    if close(val, 2.0 * expected, 1e-6):
        return wrong(ex, "there the force is most attractive (cos = −1).", "look for cos(1.5 π r/h_tm) = 0.")
    return wrong(ex, f"at r = {val:.4g} m the force is not zero.", "solve 1.5 π r/h_tm = π/2 for r.")


def check_force_units(unit, dim: int = 2) -> CheckResult:
    """Is ``unit`` (a string such as ``"N"``, ``"N/m"``, ``"J"``) the SI unit of the strength s in ``dim`` D?

    In sphlab's 2D everything is per unit depth: particle masses are kg/m and
    pair forces N/m.
    """
    ex = f"{_NB}.force_units"
    if unit is None:
        return no_answer(ex, "the unit", 'a string such as "N", "N/m" or "J"')
    key = str(unit).replace(" ", "").replace("·", "").replace("*", "").replace("^", "")
    norm = {"N/m": "N/m", "Nm-1": "N/m", "kg/s2": "N/m", "kgs-2": "N/m", "J/m2": "N/m",
            "N": "N", "kgm/s2": "N", "kgms-2": "N", "J/m": "N",
            "J": "J", "Nm": "J", "Pa": "Pa", "N/m2": "Pa", "J/m3": "Pa"}.get(key)
    expected = _sol.UNITS.get(int(dim))
    if norm is None:
        return wrong(ex, f"cannot read {unit!r} as a unit.", 'write it like "N", "N/m", "J" or "Pa".')
    if norm == expected:
        return right(ex, f"s is in {expected} in {dim}D ({'a force per unit depth' if dim == 2 else 'a force'}).")
    if dim == 2 and norm == "N":
        return wrong(ex, "that is the 3D unit.", "a 2D simulation is per unit depth: its masses are kg/m, "
                     "so a = F/m needs F in N/m.")
    if norm == "J":
        return wrong(ex, "that is the unit of α in the paper's potential.", "s multiplies r̂ directly: it is a force.")
    return wrong(ex, f"{unit} is not the unit of s in {dim}D.", "a = F/m must come out in m/s².")
