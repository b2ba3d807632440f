"""Eye-sample patterns (gather/eye.py): time instants stratified per pixel
and not paired with the sub-pixel positions the same way in every pixel."""
import numpy as np

from mdlc_core.camera.pixel_filter import PixelFilter
from mdlc_core.gather.eye import pixel_sample_positions, time_samples


def test_time_instants_are_stratified_and_unpaired():
    spp, instants = 16, 8
    px, py = np.meshgrid(np.arange(40), np.arange(30))
    px, py = px.ravel(), py.ravel()
    when = time_samples(px, py, spp, instants, seed=3).reshape(-1, spp)
    # Every pixel sees every instant equally often (16 samples over 8 instants).
    counts = np.apply_along_axis(np.bincount, 1, when, minlength=instants)
    assert (counts == spp // instants).all()
    # Which instant the k-th sample gets varies from pixel to pixel: no
    # instant is tied to a sub-pixel position everywhere.
    x, y, _, _ = pixel_sample_positions(px, py, spp, PixelFilter("BOX", 1.0), seed=3)
    sub_x = (x - np.repeat(px, spp)).reshape(-1, spp)
    share_same = (when == when[0]).all(axis=0).mean()
    assert share_same < 0.2
    corr = np.corrcoef(sub_x.ravel(), when.ravel())[0, 1]
    assert abs(corr) < 0.05
    # Deterministic: the same pixels give the same instants in any order.
    again = time_samples(px[::-1], py[::-1], spp, instants, seed=3).reshape(-1, spp)[::-1]
    assert (again == when).all()
