"""sphlab — an object-oriented, educational weakly-compressible SPH framework.

Implements the model of Bao et al., "A modified SPH approach for modelling
dynamic contact angle hysteresis": Tait EOS, summation density, symmetric
pressure gradient, Monaghan artificial viscosity, Gaussian kernel, pairwise
surface-tension/wetting forces, a repulsive wall force and the interfacial
viscous force. All quantities are SI.
"""
from ._lazy import lazy_attributes

from .errors import ParameterError, SimulationDiverged, SnapshotError, SphlabError

#: public name -> the module that defines it; imported on first use, so that ``import sphlab`` (and the CLI's
#: ``--help``) does not load SciPy and every scene before they are needed
_LAZY = {
    **dict.fromkeys(("FLUID", "SOLID", "Particles", "box", "circle", "lattice", "wall_layers", "jitter"), "particles"),
    **dict.fromkeys(("KERNELS", "Kernel", "make_kernel", "Gaussian", "CubicSpline", "QuinticSpline", "WendlandC2",
                     "WendlandC4"), "kernels"),
    **dict.fromkeys(("TaitEOS", "LinearEOS"), "eos"),
    **dict.fromkeys(("SummationDensity", "ContinuityDensity"), "density"),
    **dict.fromkeys(("Domain", "NeighbourSearch"), "neighbours"),
    **dict.fromkeys(("SymplecticEuler", "LeapfrogKDK", "PredictorCorrector", "make_integrator"), "integrators"),
    "TimeStep": "timestep",
    **dict.fromkeys(("Boundary", "MovingWall", "DummyWall", "Periodic"), "boundaries"),
    **dict.fromkeys(("Solver", "DivergenceCheck"), "solver"),
    **dict.fromkeys(("Observer", "TimeSeries", "SnapshotWriter", "Checkpointer"), "observers"),
}


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, ("forces", "engines", "measure", "scenes", "studies", "tools",
                                                        "exercises"))


__version__ = "0.1.0"

__all__ = [
    "ParameterError", "SimulationDiverged", "SnapshotError", "SphlabError",
    "FLUID", "SOLID", "Particles", "box", "circle", "lattice", "wall_layers", "jitter",
    "KERNELS", "Kernel", "make_kernel", "Gaussian", "CubicSpline", "QuinticSpline", "WendlandC2", "WendlandC4",
    "TaitEOS", "LinearEOS", "SummationDensity", "ContinuityDensity", "Domain", "NeighbourSearch",
    "SymplecticEuler", "LeapfrogKDK", "PredictorCorrector", "make_integrator", "TimeStep",
    "Boundary", "MovingWall", "DummyWall", "Periodic", "Solver", "DivergenceCheck",
    "Observer", "TimeSeries", "SnapshotWriter", "Checkpointer", "forces",
]
