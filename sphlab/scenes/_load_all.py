"""Import every module that defines a scene, each registering its class with ``@register``: the modules of this
package, and the experiment protocols of the studies (``sphlab/studies/*_protocol.py``), which build a scene
of this package into the experiment a study runs (found by that name, not listed)."""
import importlib
import os
import pkgutil

_HERE = os.path.dirname(__file__)
for _info in pkgutil.iter_modules([_HERE]):
    if not _info.name.startswith("_"):
        importlib.import_module(f"sphlab.scenes.{_info.name}")
for _info in pkgutil.iter_modules([os.path.join(os.path.dirname(_HERE), "studies")]):
    if _info.name.endswith("_protocol"):
        importlib.import_module(f"sphlab.studies.{_info.name}")
