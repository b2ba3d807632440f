"""Checks of a cut render against the exact sum over the same gather and
light points, shared by the lightcut, MDLC and stability tests (and by
the tests that break them on purpose, test_checks_fail.py)."""
import numpy as np

import mdlc_core as m
from mdlc_core.scene import LUMINANCE
from mdlc_core.settings import CutSettings


def luminance(out) -> np.ndarray:
    """(H, W) luminance of a RenderOutput's Combined pass, float64."""
    return out.combined[..., :3].astype(np.float64) @ LUMINANCE


def render_pair(scene, method="LIGHTCUTS", spp=4, **settings):
    """(cut, exact) RenderOutputs of the same scene, gather and light points
    (exact_below=0: the method cuts however few light points there are)."""
    cut = m.render(scene, m.RenderSettings(method=method, eye_samples=spp, exact_below=0,
                                           **settings))
    exact = m.render(scene, m.RenderSettings(method="EXACT", eye_samples=spp, **settings))
    return cut, exact


def assert_within_bound(cut, exact, floor=CutSettings().floor):
    """Both sides of the Error Bound pass's promise in every pixel:
    |cut - exact| <= bound, where the pass holds the bound relative to
    max(pixel luminance, floor); and every pass finite (the core's own
    count of NaN and Inf is empty)."""
    for out in (cut, exact):
        assert not out.stats.nonfinite, out.stats.nonfinite
        assert np.isfinite(out.combined).all() and np.isfinite(out.error_bound).all()
    la, lb = luminance(cut), luminance(exact)
    bound = cut.error_bound[..., 0].astype(np.float64) * np.maximum(la, floor)
    slack = 1e-6 * np.maximum(la, lb) + 1e-9  # float32 passes
    over = np.abs(la - lb) - bound - slack
    assert (over <= 0).all(), (f"{int((over > 0).sum())} pixels outside their bound, worst "
                               f"{float(over.max()):.3g} over it (cut {la.sum():.4g}, "
                               f"exact {lb.sum():.4g})")


def relative_errors(cut, exact, floor=1e-3) -> np.ndarray:
    """|cut - exact| / exact in luminance over the pixels brighter than floor."""
    la, lb = luminance(cut), luminance(exact)
    keep = lb > floor
    return np.abs(la - lb)[keep] / lb[keep]
