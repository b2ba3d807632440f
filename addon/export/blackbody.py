"""Blackbody colour as Cycles computes it for the Principled Volume
(kernel/svm/math_util.h svm_math_blackbody_color_rec709, coefficients of
kernel/tables.h): a piecewise fit in temperature (kelvin), Rec.709 linear
RGB of about unit luminance; r and g are a / T + b T + c, b a cubic in T.
Below 800 K the fit's value at 800 K, from 12,000 K its value there.
Negative channels (the fit leaves Rec.709 at low temperatures) are
clamped to 0, as emission cannot be negative.
"""
from __future__ import annotations

import numpy as np

_BOUNDS = (965.0, 1167.0, 1449.0, 1902.0, 3315.0, 6365.0)
_R = ((1.61919106e+03, -2.05010916e-03, 5.02995757e+00),
      (2.48845471e+03, -1.11330907e-03, 3.22621544e+00),
      (3.34143193e+03, -4.86551192e-04, 1.76486769e+00),
      (4.09461742e+03, -1.27446582e-04, 7.25731635e-01),
      (4.67028036e+03, 2.91258199e-05, 1.26703442e-01),
      (4.59509185e+03, 2.87495649e-05, 1.50345020e-01),
      (3.78717450e+03, 9.35907826e-06, 3.99075871e-01))
_G = ((-4.88999748e+02, 6.04330754e-04, -7.55807526e-02),
      (-7.55994277e+02, 3.16730098e-04, 4.78306139e-01),
      (-1.02363977e+03, 1.20223470e-04, 9.36662319e-01),
      (-1.26571316e+03, 4.87340896e-06, 1.27054498e+00),
      (-1.42529332e+03, -4.01150431e-05, 1.43972784e+00),
      (-1.17554822e+03, -2.16378048e-05, 1.30408023e+00),
      (-5.00799571e+02, -4.59832026e-06, 1.09098763e+00))
_B = ((5.96945309e-11, -4.85742887e-08, -9.70622247e-05, -4.07936148e-03),
      (2.40430366e-11, 5.55021075e-08, -1.98503712e-04, 2.89312858e-02),
      (-1.40949732e-11, 1.89878968e-07, -3.56632824e-04, 9.10767778e-02),
      (-3.61460868e-11, 2.84822009e-07, -4.93211319e-04, 1.56723440e-01),
      (-1.97075738e-11, 1.75359352e-07, -2.50542825e-04, -2.22783266e-02),
      (-1.61997957e-13, -1.64216008e-08, 3.86216271e-04, -7.38077418e-01),
      (6.72650283e-13, -2.73078809e-08, 4.24098264e-04, -7.52335691e-01))
_HOT = np.array([0.8262954810464208, 0.9945080501520986, 1.566307710274283])
_COLD = np.array([5.413294490189271, -0.20319390035873933, -0.0822535242887164])

STEFAN_BOLTZMANN = 5.670373e-8  # W / (m^2 K^4)


def blackbody_rgb(kelvin: float) -> np.ndarray:
    """Rec.709 linear RGB (3,) of a blackbody at `kelvin`, Cycles' fit."""
    t = float(kelvin)
    if t >= 12000.0:
        rgb = _HOT
    elif t < 800.0:
        rgb = _COLD
    else:
        i = int(np.searchsorted(_BOUNDS, t, side="right"))
        r, g, b = _R[i], _G[i], _B[i]
        rgb = np.array([r[0] / t + r[1] * t + r[2], g[0] / t + g[1] * t + g[2],
                        ((b[0] * t + b[1]) * t + b[2]) * t + b[3]])
    return np.maximum(rgb, 0.0)


def volume_blackbody(kelvin: float, intensity: float, tint) -> np.ndarray:
    """The Principled Volume's blackbody emission, W/(m^3 sr) RGB: tint x
    sigma x mix(1, T^4, intensity) x blackbody_rgb(T), sigma the
    Stefan-Boltzmann constant x 1e-6 / pi (Cycles' svm_node_principled_volume)."""
    t = max(float(kelvin), 0.0)
    power = STEFAN_BOLTZMANN * 1e-6 / np.pi * (1.0 + intensity * (t ** 4 - 1.0))
    return np.maximum(np.asarray(tint, np.float64), 0.0) * max(power, 0.0) * blackbody_rgb(t)
