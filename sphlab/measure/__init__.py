"""Measurements on particle snapshots: circle fits, contact angles, surface tension.

Units are SI throughout (m, s, Pa, N/m); angles in degrees.

Circle and sphere fits (:mod:`.circle`)
    :func:`fit_circle`, :func:`fit_sphere`, :class:`CircleFit`, :class:`SphereFit`,
    :func:`circle_distances`
Free surface (:mod:`.surface`)
    :func:`free_surface`, :func:`surface_indicators`, :func:`boundary_ring`
Contact angles (:mod:`.contact_angle`)
    :func:`contact_angle_from_circle`, :func:`sessile_contact_angle`,
    :func:`capillary_contact_angles`, :func:`meniscus_profile`, :func:`sessile_contact_angle_3d` (sphere fit),
    :class:`SessileResult`, :class:`SessileResult3D`, :class:`CapillaryResult`
Young–Laplace and virial pressure (:mod:`.laplace`)
    :func:`virial_pressure`, :func:`bulk_mask`, :func:`young_laplace_surface_tension`,
    :func:`laplace_slope`, :class:`LaplaceFit`
Dynamic contact angle (:mod:`.powerlaw`)
    :func:`fit_power_law`, :class:`PowerLawFit`, :func:`cos_difference`,
    :func:`jiang_1979`, :func:`bracke_1989`, :func:`seebergh_berg_1992`, :func:`cox_1986`
Statistics (:mod:`.stats`)
    :func:`windowed`, :func:`bootstrap`, :func:`block_sem`, :class:`Measured`
Mechanical pressure (:mod:`.virial`)
    :func:`force_virials`, :func:`mechanical_pressure`, :func:`evaluation_velocity`
Triple line (:mod:`.triple_line`)
    :func:`capillary_number`, :func:`smoothed_derivative`, :func:`steady_window`,
    :func:`meniscus_curvature_drift`,
    :func:`dynamic_angle_samples`, :class:`DynamicAngleSamples`
"""
from .circle import CircleFit, SphereFit, circle_distances, fit_circle, fit_sphere
from .contact_angle import (CapillaryResult, SessileResult, SessileResult3D, capillary_contact_angles,
                            contact_angle_from_circle, meniscus_profile, sessile_contact_angle,
                            sessile_contact_angle_3d)
from .laplace import (LaplaceFit, bulk_mask, laplace_slope, virial_pressure,
                      young_laplace_surface_tension)
from .powerlaw import (PowerLawFit, bracke_1989, cos_difference, cox_1986, fit_power_law,
                       jiang_1979, power_law_angle, seebergh_berg_1992)
from .stats import Measured, block_sem, bootstrap, windowed
from .surface import boundary_ring, drop_shape, free_surface, surface_indicators
from .virial import evaluation_velocity, force_virials, mechanical_pressure
from .triple_line import (DynamicAngleSamples, capillary_number, dynamic_angle_samples,
                          meniscus_curvature_drift, smoothed_derivative, steady_window)

__all__ = [
    "CircleFit", "SphereFit", "fit_circle", "fit_sphere", "circle_distances",
    "free_surface", "surface_indicators", "boundary_ring", "drop_shape",
    "contact_angle_from_circle", "sessile_contact_angle", "capillary_contact_angles", "meniscus_profile",
    "sessile_contact_angle_3d", "SessileResult3D",
    "SessileResult", "CapillaryResult",
    "virial_pressure", "bulk_mask", "young_laplace_surface_tension", "laplace_slope", "LaplaceFit",
    "fit_power_law", "PowerLawFit", "cos_difference", "power_law_angle", "jiang_1979", "bracke_1989",
    "seebergh_berg_1992", "cox_1986",
    "windowed", "bootstrap", "block_sem", "Measured", "force_virials", "mechanical_pressure", "evaluation_velocity",
    "capillary_number", "smoothed_derivative", "steady_window", "meniscus_curvature_drift",
    "dynamic_angle_samples",
    "DynamicAngleSamples",
]
