"""Shadow rays of smooth-shaded coarse meshes (Cycles' shadow-terminator
geometry offset, mdlc_core.trace.shadow)."""
import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.scene import LUMINANCE
from scenes import icosphere, look_at


def sphere_under_sun(terminator, casts_shadow=True):
    """A coarse smooth sphere (80 facets) lit by a sun from the side, its
    terminator facing the orthographic camera; luminance (H, W)."""
    cam = m.Camera(matrix=look_at((0, -5, 0), (0, 0, 0)), width=48, height=48, kind="ORTHO",
                   ortho_scale=2.4)
    sc = m.Scene(camera=cam)
    sc.meshes.append(icosphere(1))
    sc.instances.append(m.Instance(0, np.eye(4), np.array([0]), visible_shadow=casts_shadow,
                                   shadow_terminator=terminator))
    sc.materials.append(m.Material("white", np.full(3, 0.8, np.float32)))
    to_sun = np.array([1.0, -0.3, 0.2]) / np.linalg.norm([1.0, -0.3, 0.2])
    sc.lights.append(m.Light("sun", "SUN", np.ones(3), 3.0, look_at(10 * to_sun, (0, 0, 0))))
    out = m.render(sc, m.RenderSettings(method="EXACT", eye_samples=16))
    return out.combined[..., :3] @ LUMINANCE


@pytest.mark.parametrize("terminator", [0.0, 0.1])
def test_smooth_sphere_does_not_shadow_itself(terminator):
    """A convex sphere cannot shadow itself where its round surface faces
    the light. With Cycles' default offset (0.1) the render equals the one
    in which the sphere casts no shadow at all; without it (0) facets that
    turn from the light while their smooth normals face it go dark."""
    free = sphere_under_sun(0.1, casts_shadow=False)
    lit = sphere_under_sun(terminator)
    mask = free > 0.05 * free.max()
    dark = (lit[mask] < 0.5 * free[mask]).mean()
    if terminator > 0:
        assert np.abs(lit[mask] - free[mask]).max() <= 1e-6 * free.max()
    else:
        assert dark > 0.01  # the artefact the offset removes: this scene shows it
