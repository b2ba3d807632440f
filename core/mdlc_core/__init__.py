"""mdlc_core: a Multidimensional Lightcuts renderer that knows nothing of
Blender. Build a `scene.Scene`, then `mdlc_core.render(scene, settings)`.

One sub-package per stage of the pipeline: scene -> camera -> trace ->
gather -> lights -> bsdf -> volume -> cuts -> renderer (docs/architecture.md)."""
from .renderer.film import RenderOutput  # noqa: F401
from .renderer.schedule import Cancelled, Renderer, render  # noqa: F401
from .scene import (Camera, DensityGrid, Instance, Light, Material, Medium, Mesh,  # noqa: F401
                    Scene, Texture)
from .settings import RenderSettings  # noqa: F401

__version__ = "0.1.0"
