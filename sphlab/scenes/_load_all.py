"""Import every scene module of this package (each registers its scene class with ``@register``)."""
import importlib
import os
import pkgutil

for _info in pkgutil.iter_modules([os.path.dirname(__file__)]):
    if not _info.name.startswith("_") and _info.name not in ("base", "wetting_model"):
        importlib.import_module(f"sphlab.scenes.{_info.name}")
