"""Scene registry: ``get_scene(name)``, ``REGISTRY``; one module per scene."""
from .base import REGISTRY, Param, Quantity, RunResult, Scene, get_scene, register

__all__ = ["REGISTRY", "Param", "Quantity", "RunResult", "Scene", "get_scene", "register"]
