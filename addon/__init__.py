"""MDLC: a Blender render engine implementing Multidimensional Lightcuts.

Installed as an extension, its core (`mdlc_core`) comes from a bundled wheel.
From a checkout: `import sys; sys.path.insert(0, REPO); import addon;
addon.register()` (the core is then found beside this folder).
"""
import os
import sys

import bpy

# The core's compiled kernels (numba) are cached in the extension's user
# directory, so only the first render on a machine compiles them; from a
# checkout (not an extension) the core's own default applies.
if "MDLC_CACHE_DIR" not in os.environ:
    try:
        os.environ["MDLC_CACHE_DIR"] = bpy.utils.extension_path_user(
            __package__, path="kernel_cache", create=True)
    except (ValueError, AttributeError):
        pass

try:
    import mdlc_core  # noqa: F401
except ImportError:  # running from a checkout: use ../core
    _core = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "core")
    if os.path.isdir(os.path.join(_core, "mdlc_core")):
        sys.path.insert(0, _core)

from . import engine, properties, ui  # noqa: E402

_modules = (properties, engine, ui)


def register():
    for m in _modules:
        m.register()


def unregister():
    for m in reversed(_modules):
        m.unregister()
