"""The DPD thermostat: equipartition, momentum conservation, input checks."""
import numpy as np
import pytest

from sphlab.errors import ParameterError
from sphlab.forces.thermostat import DPDThermostat
from sphlab.scenes import get_scene

Kolmogorov = get_scene("kolmogorov")


def test_thermostat_holds_the_liquid_at_its_temperature_and_conserves_momentum():
    """SPH liquid without AV (conservative forces only): the velocity variance per component reaches u²."""
    sc = Kolmogorov(stress=0.0, alpha1=0.0, av_alpha=0.0, thermal_speed=0.5, n=24, t_end=1e-3, measure_start=5e-4)
    sc.run()
    P = sc.solver.particles
    v = P.v[:sc.solver.n_fluid]
    assert np.sqrt(np.mean(v ** 2)) == pytest.approx(0.5, rel=0.08)          # measured 0.519
    # central pair forces: the total momentum stays at its start value (zero) to round-off
    assert np.abs((P.m[:sc.solver.n_fluid, None] * v).sum(axis=0)).max() < 1e-10 * P.m[0] * v.shape[0]


def test_thermostat_is_inactive_at_zero_speed_and_checks_input():
    assert not DPDThermostat(0.0, 1e5, 5e-5).active
    with pytest.raises(ParameterError, match="rate"):
        DPDThermostat(0.5, 0.0, 5e-5)
    with pytest.raises(ParameterError, match="cutoff"):
        DPDThermostat(0.5, 1e5, -1.0)
    with pytest.raises(ParameterError, match="speed"):
        DPDThermostat(-0.5, 1e5, 5e-5)
    with pytest.raises(ParameterError, match="thermal_speed"):
        Kolmogorov(thermal_speed=-1.0)
