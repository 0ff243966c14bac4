"""Parameters several scenes have, each declared once (name, unit, range, description): a scene lists one as it
is (``params.RHO0``) or with its own default, range or text (``params.C0.variant(default=0.0, doc=...)``)."""
from __future__ import annotations

from . import wetting_model as wm
from .base import Param

L0 = Param("L0", 2.5e-5, "m", "particle spacing", lo=0.0, lo_open=True, hi=1.0)
H_FACTOR = Param("h_factor", 3.0, "", "smoothing length h / L0 (Table 1: 3)", lo=1.0, hi=5.0)
RHO0 = Param("rho0", 1000.0, "kg/m^3", "reference density", lo=1.0, hi=1e5)
C0 = Param("c0", wm.C0, "m/s", "artificial sound speed (Table 1: 3; see docs/model.md)", lo=0.0, lo_open=True,
           hi=1e4)
CHI = Param("chi", 7.0, "", "Tait exponent", lo=1.0, hi=10.0)
EOS = Param("eos", "tait", "", "equation of state: tait (Eq. 5), tait_clamped (Tait with p >= 0: no tension) or "
            "linear (p = c0^2 (rho - rho0)); the levers of docs/model.md §3-4", kind="str",
            choices=("tait", "tait_clamped", "linear"))
G = Param("g", 9.8, "m/s^2", "gravity (downwards)", lo=0.0, hi=100.0)
AV_ALPHA = Param("av_alpha", 1.0, "", "artificial viscosity alpha (paper: 1)", lo=0.0, hi=10.0)
ALPHA1 = Param("alpha1", 5.42e-4, "J", "liquid-liquid pair strength (Table 1: 5.42e-4)", lo=0.0)
ALPHA2 = Param("alpha2", 5.69e-4, "J", "liquid-solid pair strength (Table 1: 5.69e-4)", lo=0.0)
ETA_STAR = Param("eta_star", 0.0, "Pa s", "interfacial viscosity (Eq. 19); 0 = off", lo=0.0)
WALL_SPACING = Param("wall_spacing", wm.WALL_SPACING, "L0", "solid particle spacing in units of L0", lo=0.2, hi=1.0)
WALL_MODEL = Param("wall_model", "particles", "", "how the solids act on the liquid: 'particles' (pair sums over the "
                   "solid lattice) or 'smooth' (their lateral average, PlanarWall: no corrugation)", kind="str",
                   choices=("particles", "smooth"))
MK_FACTOR = Param("mk_factor", wm.KMK, "", "Monaghan-Kajtar strength K = mk_factor c0^2", lo=0.0)
MK_RANGE = Param("mk_range", wm.HMK, "L0", "Monaghan-Kajtar range h_mk in units of L0", lo=0.05, hi=3.0)
JITTER = Param("jitter", wm.JITTER, "L0", "initial disorder: uniform displacement up to +-jitter*L0", lo=0.0,
               hi=0.45)
JITTER_GAP = Param("jitter_gap", 0.0, "L0", "smallest start distance of two liquid particles / L0 (0: the plain "
                   "uniform disorder; > 0 re-draws the displacements of closer pairs)", lo=0.0, hi=0.95)
DAMPING = Param("damping", 3.0e4, "1/s", "relaxation damping rate during [0, damp_end]", lo=0.0)
DAMP_END = Param("damp_end", 1.0e-3, "s", "end of the relaxation damping", lo=0.0)
EXCLUDE_LAYERS = Param("exclude_layers", 3.0, "L0", "liquid layers next to the wall left out of the fit (paper: 3)",
                       lo=0.0, hi=20.0)
MEASURE_START = Param("measure_start", 2.0e-3, "s", "start of the averaging window", lo=0.0)
SAMPLE_EVERY = Param("sample_every", 10, "", "steps between samples in the averaging window", kind="int", lo=1)
T_END = Param("t_end", 1.0, "s", "simulated time", lo=0.0, lo_open=True)


def make_eos(p):
    """The equation of state that the parameters ``p`` (``eos``, ``rho0``, ``c0``, ``chi``) name."""
    from ..eos import LinearEOS, TaitEOS
    if p.eos == "linear":
        return LinearEOS(p.rho0, p.c0)
    return TaitEOS(p.rho0, p.c0, p.chi, p_min=0.0 if p.eos == "tait_clamped" else None)
