"""With MDLC selected, the Properties editor offers what an artist edits:
the panels that draw the settings MDLC reads accept the engine."""
import bpy
import pytest

import harness
from addon import ui


def mdlc_panels() -> set:
    harness.ensure_addon()
    return {n for n in dir(bpy.types)
            if "MDLC" in (getattr(getattr(bpy.types, n), "COMPAT_ENGINES", None) or ())}


def test_every_tab_has_its_panels():
    """Material slots and surface, light settings, world surface, depth of
    field, object visibility and shadow terminator, and the generic render
    and output panels."""
    panels = mdlc_panels()
    assert not ui.missing_panels(panels), ui.missing_panels(panels)
    for generic in ("RENDER_PT_format", "RENDER_PT_color_management", "DATA_PT_lens",
                    "DATA_PT_context_light", "WORLD_PT_context_world", "OBJECT_PT_visibility"):
        assert generic in panels, generic
    # MDLC's light panel (the settings it reads) replaces Blender's and
    # Cycles' (else the type row shows twice, and Cycles' own options).
    assert "MDLC_LIGHT_PT_light" in panels
    assert not {"DATA_PT_light", "DATA_PT_spot", "CYCLES_LIGHT_PT_light"} & panels


def test_panels_of_other_engines_stay_closed():
    """EEVEE's and Workbench's own panels are not offered for MDLC, and of
    Cycles' only the listed ones (Cycles' panels share one COMPAT_ENGINES
    set: adding the engine to it would open them all, sampling included)."""
    panels = mdlc_panels()
    assert not any("EEVEE" in n or "WORKBENCH" in n.upper() for n in panels)
    cycles = {n for n in panels if n.startswith("CYCLES")}
    assert cycles == {n for n in ui.SHARED_NAMES if n.startswith("CYCLES") and n in dir(bpy.types)}
    assert "MDLC" not in bpy.types.CYCLES_RENDER_PT_sampling.COMPAT_ENGINES


def test_sampling_presets():
    """Preview loosens the settings; Final is exactly the defaults."""
    scene = harness.factory_scene()
    bpy.ops.mdlc.sampling_preset(preset="PREVIEW")
    s = scene.mdlc
    assert s.eye_samples == 4 and s.error_ratio == pytest.approx(0.05)
    assert s.indirect_paths < s.bl_rna.properties["indirect_paths"].default
    bpy.ops.mdlc.sampling_preset(preset="FINAL")
    for name in ui.PREVIEW:
        assert getattr(s, name) == pytest.approx(s.bl_rna.properties[name].default), name
    assert s.eye_samples == 16 and s.error_ratio == pytest.approx(0.02)


def test_sampling_sub_panels():
    harness.ensure_addon()
    for name in ("MDLC_PT_sampling_cuts", "MDLC_PT_sampling_lights",
                 "MDLC_PT_sampling_indirect", "MDLC_PT_pixel_filter"):
        assert getattr(bpy.types, name).bl_parent_id == "MDLC_PT_sampling"
