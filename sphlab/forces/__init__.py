"""Force terms of the momentum equation (paper Eq. 20), one class per term."""
from .base import Force
from .damping import RelaxationDamping
from .gravity import Gravity
from .kolmogorov import KolmogorovForcing
from .interfacial_viscosity import InterfacialViscosity, eta_star_to_slip, slip_to_eta_star
from .pairwise import PairPotential, PairwiseForce, Potential, QuarticPairForce, QuarticPotential, RepulsiveCore
from .planar_wall import PlanarWall
from .pressure import PressureGradient
from .thermostat import DPDThermostat
from .viscosity import ArtificialViscosity, LaminarViscosity, av_alpha_for_viscosity, av_shear_viscosity
from .wall_repulsion import WallRepulsion

__all__ = ["Force", "Gravity", "PressureGradient", "ArtificialViscosity", "LaminarViscosity",
           "PairwiseForce", "PairPotential", "Potential", "QuarticPairForce", "QuarticPotential", "RepulsiveCore",
           "WallRepulsion", "PlanarWall", "InterfacialViscosity", "slip_to_eta_star",
           "eta_star_to_slip", "RelaxationDamping", "KolmogorovForcing", "DPDThermostat", "av_shear_viscosity", "av_alpha_for_viscosity"]
