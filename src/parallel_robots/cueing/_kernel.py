"""The one compiled kernel of the classical washout (see `cueing.washout` for the model and conventions)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Columns of the kernel's output: translation d (m), its rate (m/s) and acceleration (m/s²) in {A}, the
#: attitude (roll, pitch, yaw; rad) = high-passed angle + tilt, and the tilt-coordination angles (roll, pitch).
N_OUT = 14


@njit(cache=True)
def washout_kernel(Ad, Bd, Cd, Dd, u, g, tilt_rate, sin_tilt_max, d_max, a_max, out):
    """Run the discrete washout over T samples (per-sample update; `cueing.washout.ClassicalWashout.run`).

    Parameters
    ----------
    Ad (N, N), Bd (N, 6), Cd (14, N), Dd (14, 6) : the bilinear (Tustin) discretisation of the linear part.
        Outputs of the linear part: d (3), ḋ (3), d̈ (3), high-passed angles (3), low-passed scaled
        specific force f_x, f_y (2).
    u : (T, 6) scaled inputs [f_x, f_y, f_z − g, ω_x, ω_y, ω_z] (m/s², rad/s).
    g : gravity (m/s²).
    tilt_rate : largest tilt rate per sample (rad), i.e. the rate limit × the sample period.
    sin_tilt_max : sine of the largest tilt angle (the clip of f/g).
    d_max (3,), a_max (3,) : translation (m) and attitude (rad) limits of the washout output.
    out : (T, N_OUT) written in place (columns: see `N_OUT`).
    """
    n = Ad.shape[0]
    ny = Cd.shape[0]
    x = np.zeros(n)
    xn = np.empty(n)
    y = np.empty(ny)
    tilt_r = 0.0
    tilt_p = 0.0
    for k in range(u.shape[0]):
        for i in range(ny):
            s = 0.0
            for j in range(n):
                s += Cd[i, j] * x[j]
            for j in range(6):
                s += Dd[i, j] * u[k, j]
            y[i] = s
        for i in range(n):
            s = 0.0
            for j in range(n):
                s += Ad[i, j] * x[j]
            for j in range(6):
                s += Bd[i, j] * u[k, j]
            xn[i] = s
        for i in range(n):
            x[i] = xn[i]
        # tilt coordination: roll = asin(f_y/g), pitch = −asin(f_x/g) (z up, y left), rate limited
        sr = min(max(y[13] / g, -sin_tilt_max), sin_tilt_max)
        sp = min(max(y[12] / g, -sin_tilt_max), sin_tilt_max)
        cr = math.asin(sr)
        cp = -math.asin(sp)
        tilt_r += min(max(cr - tilt_r, -tilt_rate), tilt_rate)
        tilt_p += min(max(cp - tilt_p, -tilt_rate), tilt_rate)
        for i in range(3):
            out[k, i] = min(max(y[i], -d_max[i]), d_max[i])
            out[k, 3 + i] = y[3 + i]
            out[k, 6 + i] = y[6 + i]
        out[k, 9] = min(max(y[9] + tilt_r, -a_max[0]), a_max[0])
        out[k, 10] = min(max(y[10] + tilt_p, -a_max[1]), a_max[1])
        out[k, 11] = min(max(y[11], -a_max[2]), a_max[2])
        out[k, 12] = tilt_r
        out[k, 13] = tilt_p
