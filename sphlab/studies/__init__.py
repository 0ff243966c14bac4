"""Studies built on the method: calibration, dynamic-contact-angle analysis, rheology, sweeps."""
