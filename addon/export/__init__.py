"""Blender depsgraph -> mdlc_core.Scene. One module per datablock kind, as in
Cycles' intern/cycles/blender: camera, mesh, material (with images), light,
and objects (instances and visibility), tied together here."""
from .objects import export_scene  # noqa: F401
from .report import ExportError, Report  # noqa: F401
