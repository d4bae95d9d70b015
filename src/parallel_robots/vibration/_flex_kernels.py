"""Compiled kernels of the nonlinear flexible-strut model: the struts as an environment, IFF and DVF (issue 17).

**The struts** (`FlexStruts`, registered by `mechanism._compiled.register_environment`).  Each strut is the
actuator in parallel with a spring k and a damper c (`vibration.flexibility`, k_s = inf).  At every RKMK4 stage
of the one integrator (`mechanism._loop.rkmk4_step`) `strut_wrench` evaluates, at the stage's state (p, R, V),

    q = IK(p, R),    q̇ = J_q⁻¹ J_x V                         (Taghirad §4.3, eq. 25),
    f = f₀ − k (q − q₀) − c q̇                                 (the passive strut force, N or N·m; > 0 pushes),

and adds its platform wrench J_xᵀ J_q⁻ᵀ f to the external wrench, exactly as the protocol maps the actuator
efforts (`_loop.accel_of_state`: M V̇ + h = J_xᵀ J_q⁻ᵀ (τ + f) + F).  The loop's τ (the law's output, held over
the control period) acts in parallel, so the plant is

    M(X) V̇ + h(X, V) = J_xᵀ J_q⁻ᵀ (τ + f₀ − k (q − q₀) − c q̇) + F.

q₀ = IK(X₀) are the springs' rest lengths and f₀ the preload J⁻ᵀ G(X₀) that holds the platform at the static
pose X₀ (`vibration.linear`): X₀ is an equilibrium with τ = 0, and the linearisation of this model about it is
exactly `linear.LinearModel` (M₀ ẍ + K_g x = Jᵀ δf + F, δf = τ − k J x − c J ẋ).  The spring is evaluated per
stage (continuous), not sampled.

**The laws** (sampled at the loop period T, zero-order hold).  `strut_feedback` is the decentralised loop
of every strut, registered in `mechanism.laws` by `vibration.nonlinear` under two names, ``strut_iff``
(g_v = 0) and ``strut_dvf`` (g_f = 0, no integrator): one compiled function for both, so the closed loop is
compiled once per family for the two laws and for the excitation alone.  It reads the strut state from the
sampled pose and twist (ideal sensors) and adds a sinusoidal command a sin(ω t_k), t_k = k T (the excitation of
a simulation; a = 0: none):

    τ_k = −g_f ξ_k − g_v q̇_k + a sin(ω t_k).

* IFF, integral force feedback with Preumont's leak ω_c (the "modified IFF" of `damping.controller`): the
  force sensor reads the force the strut transmits at t_k⁻, f_s = τ_{k−1} + f₀ − k (q − q₀) − c q̇ (τ_{k−1}
  the actuator force held up to t_k, kept in z); its integrator ż = (f_s − f₀) − ω_c z is discretised exactly
  for a sensor held over the period, ξ_k = e^{−ω_c T} ξ_{k−1} + b (f_s − f₀)_k, b = (1 − e^{−ω_c T})/ω_c
  (T when ω_c = 0).
* DVF, direct velocity feedback: −g_v q̇_k, q̇ = J_q⁻¹ J_x V the strut's relative velocity.

The law state is z = [ξ (n), τ_{k−1} (n), k].

References
----------
Taghirad §4.3 (eq. 25), §4.7 (eq. 35: τ ↦ J_xᵀ J_q⁻ᵀ τ), §5 (the dynamics); A. Preumont, *Vibration Control of
Active Structures* (IFF, its leaky form, DVF); T. Dehaeze's thesis (TDH: the Stewart-platform strut).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from ..mechanism._compiled import mech_jq_solve, register_environment
from ..mechanism._loop import joint_state

__all__ = ["FlexStruts", "StrutFeedback", "strut_wrench", "strut_feedback", "strut_states"]

#: plant: the family's kernel description; k (n,) N/m or N·m/rad; c (n,) N·s/m or N·m·s/rad; q0 (n,) rest
#: lengths (m or rad, IK at the static pose); f0 (n,) preload (N or N·m, > 0 pushes the platform).
FlexStruts = namedtuple("FlexStruts", ["plant", "k", "c", "q0", "f0"])
#: g_f (n,) IFF gains (1/s); g_v (n,) DVF gains (N·s/m or N·m·s/rad); a = e^{−ω_c T}, b (s) of the discrete
#: integrator (a = 1, b = 0: none); k, c, q0, f0 (n,) the strut model of the force sensor; amp (n,) excitation
#: amplitude (N or N·m); wT = ω T (rad per sample) of the excitation.
StrutFeedback = namedtuple("StrutFeedback", ["g_f", "g_v", "a", "b", "k", "c", "q0", "f0", "amp", "wT"])


@njit(cache=True)
def strut_wrench(env, idx, p, R, V, F, F_out):
    """F_out (m,) = F + J_xᵀ J_q⁻ᵀ f with f = f₀ − k (q − q₀) − c q̇ at the embedded state (p, R, V).

    Where a limb cannot close or J_q is singular F_out is NaN, and the stage's own `mech_state` /
    `accel_of_state` (or the events after the step) end the loop with a named status.
    """
    n = env.k.shape[0]
    m = V.shape[0]
    q = np.empty(n)
    qd = np.empty(n)
    Jx = np.empty((n, m))
    Jq = np.empty((n, n))
    if joint_state(env.plant, p, R, V, q, qd, Jx, Jq) == 0.0:
        for c in range(m):
            F_out[c] = np.nan
        return
    y = np.empty(n)
    for i in range(n):
        y[i] = env.f0[i] - env.k[i] * (q[i] - env.q0[i]) - env.c[i] * qd[i]
    W = np.empty((n, n))
    if mech_jq_solve(env.plant, Jq, y, W) == 0.0:  # y = J_q⁻ᵀ f
        for c in range(m):
            F_out[c] = np.nan
        return
    for c in range(m):
        s = F[c]
        for i in range(n):
            s += Jx[i, c] * y[i]
        F_out[c] = s


register_environment(FlexStruts, strut_wrench)


@njit(cache=True)
def strut_feedback(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
    """τ = −g_f ξ − g_v q̇ + a sin(ω t_k) on every strut (IFF and DVF, module docstring); returns the pivot ratio
    of J_q (0: a limb cannot close or J_q is singular; τ = 0 then)."""
    n = tau_out.shape[0]
    q = np.empty(n)
    qd = np.empty(n)
    Jx = np.empty((n, V.shape[0]))
    Jq = np.empty((n, n))
    piv = joint_state(desc, p, R, V, q, qd, Jx, Jq)
    s = math.sin(gains.wT * z[2 * n])
    for i in range(n):
        if piv == 0.0:
            tau_out[i] = 0.0
            continue
        dfs = z[n + i] - gains.k[i] * (q[i] - gains.q0[i]) - gains.c[i] * qd[i]  # f_s − f₀ at t_k⁻
        xi = gains.a * z[i] + gains.b * dfs
        z[i] = xi
        t = -gains.g_f[i] * xi - gains.g_v[i] * qd[i] + gains.amp[i] * s
        tau_out[i] = t
        z[n + i] = t
    z[2 * n] += 1.0
    return piv


@njit(cache=True)
def strut_states(env, P, R, V, qd_out, f_out):
    """At each recorded state k: q̇ (K, n) = J_q⁻¹ J_x V and the passive strut force f₀ − k (q − q₀) − c q̇ (K, n);
    NaN where a limb cannot close."""
    n = env.k.shape[0]
    m = V.shape[1]
    q = np.empty(n)
    qd = np.empty(n)
    Jx = np.empty((n, m))
    Jq = np.empty((n, n))
    for t in range(P.shape[0]):
        ok = joint_state(env.plant, P[t], R[t], V[t], q, qd, Jx, Jq) != 0.0
        for i in range(n):
            if ok:
                qd_out[t, i] = qd[i]
                f_out[t, i] = env.f0[i] - env.k[i] * (q[i] - env.q0[i]) - env.c[i] * qd[i]
            else:
                qd_out[t, i] = np.nan
                f_out[t, i] = np.nan
