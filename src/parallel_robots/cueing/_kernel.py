"""The one compiled implementation of the classical washout (see `cueing.washout` for the model and conventions).

`washout_update` is the per-sample update (linear step, tilt coordination with its rate limit, output
limits); the offline kernel `washout_kernel` loops over it, and the streaming step (`cueing.stream.washout_request`)
calls it once per sample with the filter state it carries.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

__all__ = ["N_OUT", "WashoutModel", "washout_update", "washout_kernel"]

#: Columns of the kernel's output: translation d (m), its rate (m/s) and acceleration (m/s²) in {A}, the
#: attitude (roll, pitch, yaw; rad) = high-passed angle + tilt, and the tilt-coordination angles (roll, pitch).
N_OUT = 14

#: The washout's discrete linear part (``cueing.washout.ClassicalWashout``: Ad (N, N), Bd (N, 6), Cd (14, N),
#: Dd (14, 6), the bilinear (Tustin) discretisation; outputs d (3), ḋ (3), d̈ (3), high-passed angles (3),
#: low-passed scaled specific force f_x, f_y (2)), its input gains force_scale (3,), rate_scale (3,), g (m/s²),
#: the tilt rate per sample (rad: the rate limit × the sample period), sin of the largest tilt (the clip of
#: f/g), and the output limits d_max (3,) m and a_max (3,) rad.
WashoutModel = namedtuple("WashoutModel", ["Ad", "Bd", "Cd", "Dd", "force_scale", "rate_scale", "g", "tilt_rate",
                                           "sin_tilt_max", "d_max", "a_max"])


@njit(cache=True, inline="always")
def washout_update(wm, x, tilt, u, xn, y, out):
    """One sample of the classical washout (Reid & Nahon 1985; `cueing.washout`), in place.

    Parameters
    ----------
    wm : WashoutModel
    x : (N,) the filter state, advanced in place; tilt : (2,) tilt roll and pitch (rad), advanced in place.
    u : (6,) scaled input [f_x, f_y, f_z − g, ω_x, ω_y, ω_z] (m/s², rad/s; `ClassicalWashout.inputs`).
    xn : (N,), y : (14,) work arrays.
    out : (N_OUT,) written: d (3) m, ḋ (3) m/s, d̈ (3) m/s² in {A}, attitude (roll, pitch, yaw) rad, tilt (2) rad.
    """
    n = wm.Ad.shape[0]
    ny = wm.Cd.shape[0]
    for i in range(ny):
        s = 0.0
        for j in range(n):
            s += wm.Cd[i, j] * x[j]
        for j in range(6):
            s += wm.Dd[i, j] * u[j]
        y[i] = s
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += wm.Ad[i, j] * x[j]
        for j in range(6):
            s += wm.Bd[i, j] * u[j]
        xn[i] = s
    for i in range(n):
        x[i] = xn[i]
    # tilt coordination: roll = asin(f_y/g), pitch = −asin(f_x/g) (z up, y left), rate limited
    sr = min(max(y[13] / wm.g, -wm.sin_tilt_max), wm.sin_tilt_max)
    sp = min(max(y[12] / wm.g, -wm.sin_tilt_max), wm.sin_tilt_max)
    cr = math.asin(sr)
    cp = -math.asin(sp)
    tilt[0] += min(max(cr - tilt[0], -wm.tilt_rate), wm.tilt_rate)
    tilt[1] += min(max(cp - tilt[1], -wm.tilt_rate), wm.tilt_rate)
    for i in range(3):
        out[i] = min(max(y[i], -wm.d_max[i]), wm.d_max[i])
        out[3 + i] = y[3 + i]
        out[6 + i] = y[6 + i]
    out[9] = min(max(y[9] + tilt[0], -wm.a_max[0]), wm.a_max[0])
    out[10] = min(max(y[10] + tilt[1], -wm.a_max[1]), wm.a_max[1])
    out[11] = min(max(y[11], -wm.a_max[2]), wm.a_max[2])
    out[12] = tilt[0]
    out[13] = tilt[1]


@njit(cache=True)
def washout_kernel(wm, u, out):
    """Run the discrete washout over T samples from rest (`cueing.washout.ClassicalWashout.run`).

    Parameters
    ----------
    wm : WashoutModel
    u : (T, 6) scaled inputs [f_x, f_y, f_z − g, ω_x, ω_y, ω_z] (m/s², rad/s).
    out : (T, N_OUT) written in place (columns: see `N_OUT`), one `washout_update` per row.
    """
    n = wm.Ad.shape[0]
    x = np.zeros(n)
    xn = np.empty(n)
    y = np.empty(wm.Cd.shape[0])
    tilt = np.zeros(2)
    for k in range(u.shape[0]):
        washout_update(wm, x, tilt, u[k], xn, y, out[k])
