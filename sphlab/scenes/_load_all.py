"""Import every scene module so that the registry is complete."""
import importlib

for _mod in ("hydrostatic", "poiseuille", "dambreak", "droplet", "sessile", "sessile3d", "capillary", "kolmogorov"):
    try:
        importlib.import_module(f"sphlab.scenes.{_mod}")
    except ModuleNotFoundError as exc:  # a scene module not written yet
        if exc.name != f"sphlab.scenes.{_mod}":
            raise
