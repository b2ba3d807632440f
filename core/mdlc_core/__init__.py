"""mdlc_core: a Multidimensional Lightcuts renderer that knows nothing of
Blender. Build a `scene.Scene`, then `render.render(scene, settings)`."""
from .render import Cancelled, RenderOutput, RenderSettings, Renderer, render  # noqa: F401
from .scene import Camera, Instance, Light, Material, Mesh, Scene, Texture  # noqa: F401

__version__ = "0.1.0"
