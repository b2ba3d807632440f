"""The checks break when the property they guard breaks: a cut that loses
light, a bound that is too small, a NaN in the radiance. Each test breaks
the renderer on purpose (monkeypatch) and expects the shared checks of
the lightcut and stability tests to fail."""
import numpy as np
import pytest

import mdlc_core as m
from mdlc_core.cuts import arrays
from mdlc_core.settings import CutSettings
from checks import assert_within_bound, relative_errors, render_pair
from scenes import corner_scene, many_lights_scene


def stability_checks(scene, method):
    """What test_stability asserts of a scene: the two-sided bound and 99%
    of the pixels within twice the error ratio."""
    cuts, exact = render_pair(scene, method, cut=CutSettings(max_cut=4000))
    assert_within_bound(cuts, exact)
    assert np.quantile(relative_errors(cuts, exact), 0.99) <= 2 * CutSettings().error_ratio


@pytest.mark.parametrize("method", ["LIGHTCUTS", "MDLC"])
def test_checks_pass_unbroken(method):
    stability_checks(corner_scene(), method)


@pytest.mark.parametrize("method", ["LIGHTCUTS", "MDLC"])
def test_a_cut_dropping_10_percent_of_a_child_fails(method, monkeypatch):
    """The light tree the cuts refine carries 10% less light in the leaves
    of odd light points (about half the children a split creates) than the
    light points the exact sum adds up."""
    nodes = arrays.light_nodes

    def lossy(tree):
        out = nodes(tree)
        odd = (out.child[:, 0] < 0) & (out.rep[:, 0] % 2 == 1)  # a leaf's rep is its light
        out.node[odd, arrays.N_INTENSITY:arrays.N_INTENSITY + 3] *= 0.9
        return out

    monkeypatch.setattr(arrays, "light_nodes", lossy)
    with pytest.raises(AssertionError):
        stability_checks(corner_scene(), method)


def test_a_bound_too_small_fails(monkeypatch):
    """Bounds at a hundredth of their value (the gather nodes' luminance
    weights, which only the bounds read): the cuts stop early and the Error
    Bound pass no longer bounds the error. (At a tenth it still does on
    this scene: the bounds, with visibility taken as 1, are that loose.)"""
    weight = arrays.gather_weight
    monkeypatch.setattr(arrays, "gather_weight", lambda gather: 0.01 * weight(gather))
    cuts, exact = render_pair(many_lights_scene(1000, 16, 12), "MDLC", 4)
    with pytest.raises(AssertionError, match="outside their bound"):
        assert_within_bound(cuts, exact)


def test_an_injected_nan_is_counted(monkeypatch):
    """A NaN in one pixel's radiance stays in the core's output (nothing
    hides it) and is counted per pass in the statistics."""
    band = m.Renderer._band

    def poisoned(self, px, py):
        out = band(self, px, py)
        if len(px) and px[0] == 0 and py[0] == 0:
            out.rgb[0] = np.nan
        return out

    monkeypatch.setattr(m.Renderer, "_band", poisoned)
    cuts, exact = render_pair(corner_scene(), "MDLC")
    assert cuts.stats.nonfinite == {"combined": 3}
    assert np.isnan(cuts.combined[0, 0, :3]).all()
    with pytest.raises(AssertionError):
        assert_within_bound(cuts, exact)
