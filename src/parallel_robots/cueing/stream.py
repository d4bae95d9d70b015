"""Streaming cueing step: washout → IK → feasibility clamp, one compiled call per sample (issue 19).

The real-time server (`cueing.server`) cannot run the offline pipeline (`cueing.pipeline.run_cue`: the
whole telemetry at once).  `CueStream` carries the classical washout's filter state from sample to sample
and, per sample, in compiled code (`cue_step`, looped by `run_stream`; from Python, `CueStream.step_cue` makes
its two compiled calls: the family-independent `washout_request`, then the family's `pose_step`),

1. updates the washout (`cueing._kernel.washout_update`: the one implementation, which the offline
   `washout_kernel` loops over; parameters and conventions: `cueing.washout`);
2. forms the cue pose on the family's pose space (components it drops set to zero;
   ᴬR_B = R_z(ψ) R_y(θ) R_x(φ) ᴬR_B,home, p = p_home + d), exactly as `cueing.clamp.requested_poses`;
3. checks it (`_clamp`, the one clamp: the offline `cueing.clamp.clamp_poses` runs it too) against

   * the **position limits**: the family's compiled feasibility test (`pose_feasible`: the IK, the actuated
     joint range, and the joint cones and leg collision where the family has them) and the actuator speed
     limit |q_k − q_{k−1}| ≤ q̇_max dt;
   * the **dynamic limits**: the optional acceleration limit |q_k − 2 q_{k−1} + q_{k−2}| ≤ q̈_max dt², and
     the **actuator force limits** τ_min ≤ τ ≤ τ_max, with τ the efforts that make the platform follow the
     emitted motion: J_xᵀ J_q⁻ᵀ τ = M(X) Ẍ + h(X, Ẋ) (Taghirad §5, the protocol's task-space dynamics
     M V̇ + h = J_xᵀ J_q⁻ᵀ τ + F with F = 0; τ = J_qᵀ J_x⁻ᵀ (M Ẍ + h), `mechanism._loop.inverse_dynamics_into`,
     the compiled dynamics of the closed loops), where Ẋ, Ẍ are the backward differences of the emitted
     poses at the sample period: Ẋ_k = Sᵀ[(p_k − p_{k−1})/dt; log(R_k R_{k−1}ᵀ)^∨/dt] (ω in {A}) and
     Ẍ_k = (Ẋ_k − Ẋ_{k−1})/dt (the platform starts at rest at home);
4. if the request fails, moves along the segment from the last emitted pose towards it (p linear, R along
   the geodesic), in two phases:

   * *position*: the 16-ary search of ⌈steps/4⌉ levels of 16 poses finds s_pos, the last pose before the
     first that fails a position limit (so the poses in between are checked too);
   * *dynamics*: if the pose at s_pos fails a dynamic limit, 16 evenly spaced poses of [0, s_pos] are
     checked from s_pos down; the largest that passes is refined upwards (16-ary, ⌈steps/4⌉ − 1 levels) to
     the last passing pose before the first failure.  If **none** passes (the platform is moving too fast
     to stop within the forces, or the acceleration limit cannot be met), the position limits come first:
     the sample of [0, s_pos] with the smallest normalised excess is emitted — max over actuators of
     (|Δ²q| − q̈_max dt²)/(q̈_max dt²) and of the force beyond its limit over the largest finite |limit| —
     and the sample is flagged (``StreamState.exceeded``, `StreamResult.exceeded`,
     `cueing.clamp.ClampResult.exceeded`): its position limits hold, a dynamic limit does not.

A non-finite cue leaves the filter state and the pose unchanged (status `HELD`; the hold is checked for
the dynamic limits like any other sample, and flagged if it exceeds them).

Compiled families (`stream_limits`): Stewart–Gough (stroke, base and platform joint cones, leg collision:
`kinematics._kernels.feasibility_batch`), 6-RUS and spherical 3-RUS (crank range, both rod-joint cones:
`architectures._kernels.rus_ik_batch`), planar 3-RPR (stroke: `rpr_ik_batch`), Delta (crank range and both
ball-joint cones: `architectures._delta_kernels.delta_ik`, `delta_cone_cosines`, the same functions as
`DeltaRobot.inverse_kinematics`).  The force limits are checked when the model has inertia data and some
effort limit is finite (`stream_forces`; `CueStream.force_check` says whether, and why not).

Arguments of the kernels are named tuples (`WashoutModel`, `StreamConfig`, a family's limits tuple,
`ForceLimits` or None, `StreamState`, `StreamScratch`), as in `mechanism._loop`.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit, types
from numba.extending import overload

from ..architectures._delta_kernels import delta_cone_cosines, delta_ik
from ..architectures._kernels import rpr_ik_batch, rus_ik_batch
from ..exceptions import InvalidInputError
from ..kinematics._kernels import feasibility_batch
from ..mechanism._loop import inverse_dynamics_into
from ..spatial._kernels import so3_exp_into, so3_log_into
from ._kernel import N_OUT, WashoutModel, washout_update

__all__ = ["CueStream", "StreamResult", "WashoutModel", "StreamConfig", "StreamState", "StreamScratch", "SGLimits",
           "RUSLimits", "PlanarLimits", "DeltaLimits", "ForceLimits", "stream_limits", "stream_forces", "cue_step",
           "washout_request", "pose_step", "run_stream", "pose_feasible", "PASSED", "CLAMPED", "HELD"]

#: statuses of one step: the request was emitted as it was / the emitted pose is short of it on its segment / the
#: input was not finite (whether the emitted pose meets the dynamic limits is `StreamState.exceeded`)
PASSED, CLAMPED, HELD = 0, 1, 2

#: keep (6,) 1.0 for the cue components (x, y, z, roll, pitch, yaw) the pose space keeps, else 0.0; p_home (3,) m,
#: R_home (3, 3) the home pose; step (n,) = q̇_max dt and acc_step (n,) = q̈_max dt² (inf: no limit); levels of the
#: segment search (⌈steps/4⌉); dt the sample period (s).
StreamConfig = namedtuple("StreamConfig", ["keep", "p_home", "R_home", "step", "acc_step", "levels", "dt"])
#: x (N,) washout state, tilt (2,) tilt roll and pitch (rad); p (3,), R (3, 3), q (n,) the last emitted pose and
#: set-point; q_prev (n,) the one before (for the acceleration limit); frac (1,) how far along its segment the
#: last emitted pose is (1: the request); V (m,) the emitted pose-space twist (backward difference), tau (n,) the
#: actuator efforts of the emitted motion (NaN: not checked); exceeded (1,) the normalised excess of the dynamic
#: limits at the emitted pose (> 0: no pose of the segment met them; module docstring).
StreamState = namedtuple("StreamState", ["x", "tilt", "p", "R", "q", "q_prev", "frac", "V", "tau", "exceeded"])
#: Work arrays of one step (allocated once per stream).
StreamScratch = namedtuple("StreamScratch", ["xn", "y", "u", "wo", "p_req", "R_req", "Rc", "w", "Rrel", "Re", "ps",
                                             "Rs", "qs", "p_best", "R_best", "q_best", "Vs", "As", "taus", "V_best",
                                             "tau_best", "Rf", "wf", "v6"])
#: Stewart–Gough: a (n, 3) {A}, b (n, 3) {B}, stroke l_min, l_max (n,) m, cone axes (n, 3) ({A} base, {B}
#: platform), cone half-angles (n,) rad (inf: none), pairs (k, 2) int64, leg diameter (m; 0: no collision test);
#: then the work arrays of `feasibility_batch` for one pose.
SGLimits = namedtuple("SGLimits", ["a", "b", "l_min", "l_max", "ax_base", "ax_plat", "max_base", "max_plat", "pairs",
                                   "diameter", "P1", "R1", "l1", "ba1", "pa1", "cl1"])
#: 6-RUS / spherical 3-RUS: the `RUSLimbs` kernel arrays, branch, θ_home, cone axes, crank range lo, hi (n,) rad,
#: cosines of the cone half-angles (−inf: none), spherical (1.0: p ≡ 0), then work arrays of `rus_ik_batch`.
RUSLimits = namedtuple("RUSLimits", ["a", "u", "e", "w", "r", "rho", "b", "branch", "th_home", "ax_c", "ax_p", "lo",
                                     "hi", "cmin_c", "cmin_p", "spherical", "P1", "R1", "th1", "ok1", "cc1", "cp1"])
#: planar 3-RPR: base and platform points (3, 2) m, stroke lo, hi (3,) m, work arrays of `rpr_ik_batch`.
PlanarLimits = namedtuple("PlanarLimits", ["base", "plat", "lo", "hi", "X1", "rho1"])
#: Delta: the `DeltaDesc` (arms (3, 20), glob (5,)), the home forearm directions (3, 3) and crank angles (3,) rad,
#: crank range lo, hi (3,) rad, the cosine of the ball-joint half-angle (−inf: none), work arrays cc1, cp1 (3,).
DeltaLimits = namedtuple("DeltaLimits", ["desc", "cone_axis", "th_home", "lo", "hi", "cmin", "cc1", "cp1"])
#: Actuator force limits: the family's compiled description (`Mechanism.kernel_description`), idx (m,) int64 the
#: pose space's twist components in [v; ω], tau_min, tau_max (n,) N or N·m (±inf: none), scale (n,) the largest
#: finite |limit| of each actuator (the normaliser of the excess); then the work arrays of
#: `mechanism._loop.inverse_dynamics_into`: q (n,), Jx (n, m), Jq (n, n), M (m, m), h (m,), F (m,), JT (m, n), y (m,).
ForceLimits = namedtuple("ForceLimits", ["desc", "idx", "tau_min", "tau_max", "scale", "q", "Jx", "Jq", "M", "h",
                                         "F", "JT", "y"])


# ----------------------------------------------------------------------------- per-family feasibility
@njit(cache=True, inline="always")
def sg_feasible(lim, p, R, q_out):
    """Stewart–Gough: stroke, both joint cones and leg collision at (p, R) (errata 3.6; `kinematics.feasibility`)."""
    for r in range(3):
        lim.P1[0, r] = p[r]
        for c in range(3):
            lim.R1[0, r, c] = R[r, c]
    feasibility_batch(lim.a, lim.b, lim.P1, lim.R1, lim.ax_base, lim.ax_plat, lim.pairs, lim.diameter, lim.l1,
                      lim.ba1, lim.pa1, lim.cl1)
    ok = True
    for i in range(lim.a.shape[0]):
        li = lim.l1[0, i]
        q_out[i] = li
        if not (li >= lim.l_min[i] and li <= lim.l_max[i]):
            ok = False
        if not (math.isinf(lim.max_base[i]) or lim.ba1[0, i] - lim.max_base[i] <= 0.0):
            ok = False
        if not (math.isinf(lim.max_plat[i]) or lim.pa1[0, i] - lim.max_plat[i] <= 0.0):
            ok = False
    if lim.diameter != 0.0:
        for m in range(lim.cl1.shape[1]):
            if not lim.cl1[0, m] >= 0.0:
                ok = False
    return ok


@njit(cache=True, inline="always")
def rus_feasible(lim, p, R, q_out):
    """6-RUS, spherical 3-RUS: limbs close, crank range, both rod-joint cones (`RUSHexapod.inverse_kinematics`)."""
    for r in range(3):
        lim.P1[0, r] = 0.0 if lim.spherical != 0.0 else p[r]
        for c in range(3):
            lim.R1[0, r, c] = R[r, c]
    rus_ik_batch(lim.a, lim.u, lim.e, lim.w, lim.r, lim.rho, lim.b, lim.branch, lim.th_home, lim.ax_c, lim.ax_p,
                 lim.P1, lim.R1, lim.th1, lim.ok1, lim.cc1, lim.cp1)
    ok = True
    for i in range(lim.a.shape[0]):
        th = lim.th1[0, i]
        q_out[i] = th
        if not (lim.ok1[0, i] and th >= lim.lo[i] and th <= lim.hi[i] and lim.cc1[0, i] >= lim.cmin_c
                and lim.cp1[0, i] >= lim.cmin_p):
            ok = False
    return ok


@njit(cache=True, inline="always")
def planar_feasible(lim, p, R, q_out):
    """Planar 3-RPR: stroke of the three legs at X = (x, y, φ = atan2(R₁₀, R₀₀)) (`PlanarRPR.inverse_kinematics`)."""
    lim.X1[0, 0] = p[0]
    lim.X1[0, 1] = p[1]
    lim.X1[0, 2] = math.atan2(R[1, 0], R[0, 0])
    rpr_ik_batch(lim.base, lim.plat, lim.X1, lim.rho1)
    ok = True
    for i in range(3):
        rho = lim.rho1[0, i]
        q_out[i] = rho
        if not (rho >= lim.lo[i] and rho <= lim.hi[i]):
            ok = False
    return ok


@njit(cache=True, inline="always")
def delta_feasible(lim, p, R, q_out):
    """Delta: the arms close, crank range, both ball-joint cones at the platform centre p (`DeltaRobot.
    inverse_kinematics`: the same `delta_ik` and `delta_cone_cosines`); R is ignored (the platform does not turn)."""
    ok = delta_ik(lim.desc, p, R, q_out)
    if not ok:
        return False
    delta_cone_cosines(lim.desc.arms, lim.cone_axis, lim.th_home, p, q_out, lim.cc1, lim.cp1)
    for i in range(3):
        th = q_out[i]
        if not (th >= lim.lo[i] and th <= lim.hi[i] and lim.cc1[i] >= lim.cmin and lim.cp1[i] >= lim.cmin):
            ok = False
    return ok


def _fwd(f):
    # forward to the dispatcher (not its py_func), as `mechanism._compiled` does, so caching stays sound
    def call(lim, p, R, q_out):
        return f(lim, p, R, q_out)

    return call


_CHECKS = {SGLimits: _fwd(sg_feasible), RUSLimits: _fwd(rus_feasible), PlanarLimits: _fwd(planar_feasible),
           DeltaLimits: _fwd(delta_feasible)}


def pose_feasible(lim, p, R, q_out):  # pragma: no cover - resolved by numba
    """Compiled: q (n,) at (p, R) and whether every limit of the family of ``lim`` holds."""
    raise TypeError("pose_feasible is only callable from compiled code")


@overload(pose_feasible)
def _ov_feasible(lim, p, R, q_out):
    if isinstance(lim, types.BaseNamedTuple) and lim.instance_class in _CHECKS:
        return _CHECKS[lim.instance_class]
    return None


# ----------------------------------------------------------------------------- actuator forces
@njit(cache=True, inline="always")
def _force_excess(fl, cfg, st, sc, p, R):
    """Normalised excess of the force limits (≤ 0: within) of the motion that ends at (p, R); sc.Vs, sc.taus."""
    n = sc.taus.shape[0]
    m = sc.Vs.shape[0]
    dt = cfg.dt
    for r in range(3):
        sc.v6[r] = (p[r] - st.p[r]) / dt
        for c in range(3):
            sc.Rf[r, c] = R[r, 0] * st.R[c, 0] + R[r, 1] * st.R[c, 1] + R[r, 2] * st.R[c, 2]
    so3_log_into(sc.Rf, sc.wf)
    for r in range(3):
        sc.v6[3 + r] = sc.wf[r] / dt
    for j in range(m):
        sc.Vs[j] = sc.v6[fl.idx[j]]
        sc.As[j] = (sc.Vs[j] - st.V[j]) / dt
    if inverse_dynamics_into(fl.desc, p, R, sc.Vs, sc.As, sc.taus, fl.q, fl.Jx, fl.Jq, fl.M, fl.h, fl.F, fl.JT,
                             fl.y) == 0.0:
        return math.inf
    e = -math.inf
    for i in range(n):
        t = sc.taus[i]
        if not math.isfinite(t):
            return math.inf
        e = max(e, max((t - fl.tau_max[i]) / fl.scale[i], (fl.tau_min[i] - t) / fl.scale[i]))
    return e


def _no_force_excess(fl, cfg, st, sc, p, R):  # the overload's implementation for ``fl`` None (compiled inline)
    for i in range(sc.taus.shape[0]):
        sc.taus[i] = math.nan
    for j in range(sc.Vs.shape[0]):
        sc.Vs[j] = 0.0
    return -math.inf


def force_excess(fl, cfg, st, sc, p, R):  # pragma: no cover - resolved by numba
    """Compiled: the force limits' excess of `_force_excess`, or −inf with ``fl`` None (not checked)."""
    raise TypeError("force_excess is only callable from compiled code")


@overload(force_excess)
def _ov_force(fl, cfg, st, sc, p, R):
    if isinstance(fl, types.NoneType):
        return _no_force_excess
    if isinstance(fl, types.BaseNamedTuple) and fl.instance_class is ForceLimits:
        def call(fl, cfg, st, sc, p, R):
            return _force_excess(fl, cfg, st, sc, p, R)

        return call
    return None


# ----------------------------------------------------------------------------- the step
@njit(cache=True, inline="always")
def _request(cfg, sc, d, att):
    """The embedded cue pose (sc.p_req, sc.R_req) of d (3,) and (roll, pitch, yaw) (3,) (`clamp.requested_poses`)."""
    a0 = att[0] * cfg.keep[3]
    a1 = att[1] * cfg.keep[4]
    a2 = att[2] * cfg.keep[5]
    cr, sr = math.cos(a0), math.sin(a0)
    cp, sp = math.cos(a1), math.sin(a1)
    cy, sy = math.cos(a2), math.sin(a2)
    C = sc.Rc
    C[0, 0] = cy * cp
    C[0, 1] = cy * sp * sr - sy * cr
    C[0, 2] = cy * sp * cr + sy * sr
    C[1, 0] = sy * cp
    C[1, 1] = sy * sp * sr + cy * cr
    C[1, 2] = sy * sp * cr - cy * sr
    C[2, 0] = -sp
    C[2, 1] = cp * sr
    C[2, 2] = cp * cr
    for r in range(3):
        sc.p_req[r] = cfg.p_home[r] + d[r] * cfg.keep[r]
        for c in range(3):
            sc.R_req[r, c] = C[r, 0] * cfg.R_home[0, c] + C[r, 1] * cfg.R_home[1, c] + C[r, 2] * cfg.R_home[2, c]


@njit(cache=True, inline="always")
def _finite_pose(p, R):
    for r in range(3):
        if not math.isfinite(p[r]):
            return False
        for c in range(3):
            if not math.isfinite(R[r, c]):
                return False
    return True


@njit(cache=True, inline="always")
def _position_ok(cfg, lim, st, p, R, q):
    """The pose is feasible and q is within the speed limit of the last emitted set-point."""
    if not _finite_pose(p, R):
        return False
    if not pose_feasible(lim, p, R, q):
        return False
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return False
        if not abs(q[i] - st.q[i]) <= cfg.step[i]:
            return False
    return True


@njit(cache=True, inline="always")
def _dynamic_excess(cfg, fl, st, sc, p, R, q):
    """Normalised excess (≤ 0: within) of the acceleration and force limits at the pose (p, R), joints q."""
    e = force_excess(fl, cfg, st, sc, p, R)
    for i in range(q.shape[0]):
        a = cfg.acc_step[i]
        if not math.isinf(a):
            e = max(e, (abs(q[i] - 2.0 * st.q[i] + st.q_prev[i]) - a) / a)
    return e


@njit(cache=True, inline="always")
def _take(sc, p, R, q):
    """The candidate (p, R, q) with its twist and efforts (sc.Vs, sc.taus) becomes the pose to emit."""
    for r in range(3):
        sc.p_best[r] = p[r]
        for c in range(3):
            sc.R_best[r, c] = R[r, c]
    for i in range(q.shape[0]):
        sc.q_best[i] = q[i]
        sc.tau_best[i] = sc.taus[i]
    for j in range(sc.Vs.shape[0]):
        sc.V_best[j] = sc.Vs[j]


@njit(cache=True, inline="always")
def _on_segment(st, sc, p1, s):
    """The pose at s ∈ [0, 1] of the segment from the last emitted pose to (p1, ·) into sc.ps, sc.Rs (sc.w = the
    segment's rotation vector log(R0ᵀ R1))."""
    for r in range(3):
        sc.ps[r] = st.p[r] + s * (p1[r] - st.p[r])
    so3_exp_into(s * sc.w[0], s * sc.w[1], s * sc.w[2], sc.Re)
    for r in range(3):
        for c in range(3):
            sc.Rs[r, c] = st.R[r, 0] * sc.Re[0, c] + st.R[r, 1] * sc.Re[1, c] + st.R[r, 2] * sc.Re[2, c]


@njit(cache=True)
def _clamp(cfg, lim, fl, st, sc, p1, R1, q_out, qd_out):
    """Emit (p1, R1) if admissible, else the pose of the segment to it chosen as in the module docstring (step 4);
    updates ``st``; returns `PASSED` (the request itself was emitted) or `CLAMPED` (a pose short of it)."""
    n = st.q.shape[0]
    status = PASSED
    frac = 1.0
    excess = -math.inf
    if _position_ok(cfg, lim, st, p1, R1, sc.qs) and _dynamic_excess(cfg, fl, st, sc, p1, R1, sc.qs) <= 0.0:
        _take(sc, p1, R1, sc.qs)
    else:
        status = CLAMPED
        # phase 1, position limits: the 16-ary search of the segment; s = 0 keeps the last emitted pose
        for r in range(3):
            sc.p_best[r] = st.p[r]
            for c in range(3):
                sc.R_best[r, c] = st.R[r, c]
        for i in range(n):
            sc.q_best[i] = st.q[i]
        lo = 0.0
        if _finite_pose(p1, R1):
            for r in range(3):
                for c in range(3):
                    sc.Rrel[r, c] = st.R[0, r] * R1[0, c] + st.R[1, r] * R1[1, c] + st.R[2, r] * R1[2, c]
            so3_log_into(sc.Rrel, sc.w)
            width = 1.0
            for _ in range(cfg.levels):
                nok = 16
                for k in range(1, 17):
                    s = lo + width * k / 16.0
                    _on_segment(st, sc, p1, s)
                    if not _position_ok(cfg, lim, st, sc.ps, sc.Rs, sc.qs):
                        nok = k - 1
                        break
                    for r in range(3):
                        sc.p_best[r] = sc.ps[r]
                        for c in range(3):
                            sc.R_best[r, c] = sc.Rs[r, c]
                    for i in range(n):
                        sc.q_best[i] = sc.qs[i]
                if nok > 0:
                    lo = lo + width * nok / 16.0
                if nok == 16:
                    break
                width /= 16.0
        # phase 2, dynamic limits at the position-feasible end s_pos = lo, else on [0, s_pos]
        for r in range(3):
            sc.ps[r] = sc.p_best[r]
            for c in range(3):
                sc.Rs[r, c] = sc.R_best[r, c]
        for i in range(n):
            sc.qs[i] = sc.q_best[i]
        e = _dynamic_excess(cfg, fl, st, sc, sc.ps, sc.Rs, sc.qs)
        _take(sc, sc.ps, sc.Rs, sc.qs)
        frac = lo
        excess = e
        if e > 0.0 and lo > 0.0:
            s_pos = lo
            found = -1
            for j in range(15, -1, -1):
                s = s_pos * j / 16.0
                _on_segment(st, sc, p1, s)
                if not _position_ok(cfg, lim, st, sc.ps, sc.Rs, sc.qs):
                    continue
                ej = _dynamic_excess(cfg, fl, st, sc, sc.ps, sc.Rs, sc.qs)
                if ej <= 0.0 or ej < excess:
                    _take(sc, sc.ps, sc.Rs, sc.qs)
                    frac = s
                    excess = ej
                if ej <= 0.0:
                    found = j
                    break
            if found >= 0:
                # refine upwards from the passing sample: the last pose before the first that fails either limit
                lo2 = s_pos * found / 16.0
                width = s_pos / 16.0
                for _ in range(cfg.levels - 1):
                    nok = 16
                    for k in range(1, 17):
                        s = lo2 + width * k / 16.0
                        _on_segment(st, sc, p1, s)
                        if not (_position_ok(cfg, lim, st, sc.ps, sc.Rs, sc.qs)
                                and _dynamic_excess(cfg, fl, st, sc, sc.ps, sc.Rs, sc.qs) <= 0.0):
                            nok = k - 1
                            break
                        _take(sc, sc.ps, sc.Rs, sc.qs)
                        frac = s
                    if nok > 0:
                        lo2 = lo2 + width * nok / 16.0
                    if nok == 16:
                        break
                    width /= 16.0
                excess = -math.inf
    for i in range(n):
        qd_out[i] = (sc.q_best[i] - st.q[i]) / cfg.dt
        q_out[i] = sc.q_best[i]
        st.q_prev[i] = st.q[i]
        st.q[i] = sc.q_best[i]
        st.tau[i] = sc.tau_best[i]
    for j in range(st.V.shape[0]):
        st.V[j] = sc.V_best[j]
    for r in range(3):
        st.p[r] = sc.p_best[r]
        for c in range(3):
            st.R[r, c] = sc.R_best[r, c]
    st.frac[0] = frac
    st.exceeded[0] = excess
    if frac >= 1.0:  # the request itself was emitted (no pose of its segment met the dynamic limits better)
        status = PASSED
    return status


@njit(cache=True)
def washout_request(wm, cfg, st, sc, f, w):
    """The washout update of the vehicle's f (3,) m/s² and ω (3,) rad/s and its cue pose into (sc.p_req,
    sc.R_req) (steps 1-2 of the module docstring); returns False, leaving the filter state unchanged and the
    last emitted pose as the request, if f or ω is not finite.  Family-independent: one compiled version
    serves every robot (the clamp, `pose_step`, is the family's)."""
    for i in range(3):
        if not (math.isfinite(f[i]) and math.isfinite(w[i])):
            for r in range(3):
                sc.p_req[r] = st.p[r]
                for c in range(3):
                    sc.R_req[r, c] = st.R[r, c]
            return False
    u = sc.u
    for i in range(3):
        u[i] = f[i] * wm.force_scale[i]
        u[3 + i] = w[i] * wm.rate_scale[i]
    u[2] = (f[2] - wm.g) * wm.force_scale[2]
    washout_update(wm, st.x, st.tilt, u, sc.xn, sc.y, sc.wo)
    _request(cfg, sc, sc.wo[0:3], sc.wo[9:12])
    return True


@njit(cache=True, inline="always")
def cue_step(wm, cfg, lim, fl, st, sc, f, w, q_out, qd_out):
    """One sample: washout of the vehicle's f (3,) m/s² and ω (3,) rad/s → cue pose → clamp → q, q̇ (n,).

    Returns `PASSED`, `CLAMPED` or `HELD` (f or ω not finite: filter and pose unchanged, q̇ = 0).
    `CueStream.step_cue` makes the same two calls (`washout_request`, then `pose_step`) from Python.
    """
    if not washout_request(wm, cfg, st, sc, f, w):
        _clamp(cfg, lim, fl, st, sc, sc.p_req, sc.R_req, q_out, qd_out)
        return HELD
    return _clamp(cfg, lim, fl, st, sc, sc.p_req, sc.R_req, q_out, qd_out)


@njit(cache=True)
def pose_step(cfg, lim, fl, st, sc, p, R, q_out, qd_out):
    """One sample of a pose request (embedded p (3,) m, R (3, 3)) through the clamp (no washout)."""
    return _clamp(cfg, lim, fl, st, sc, p, R, q_out, qd_out)


@njit(cache=True)
def _record(st, k, P, RR, TAU, frac, exceeded):
    for r in range(3):
        P[k, r] = st.p[r]
        for c in range(3):
            RR[k, r, c] = st.R[r, c]
    for i in range(st.tau.shape[0]):
        TAU[k, i] = st.tau[i]
    frac[k] = st.frac[0]
    exceeded[k] = st.exceeded[0]


@njit(cache=True)
def run_stream(wm, cfg, lim, fl, st, sc, F, W, Q, QD, P, RR, TAU, status, frac, exceeded):
    """`cue_step` over T samples: F, W (T, 3) in; Q, QD, TAU (T, n), P (T, 3), RR (T, 3, 3), status, frac,
    exceeded (T,) out (the state after each sample)."""
    for k in range(F.shape[0]):
        status[k] = cue_step(wm, cfg, lim, fl, st, sc, F[k], W[k], Q[k], QD[k])
        _record(st, k, P, RR, TAU, frac, exceeded)


# ----------------------------------------------------------------------------- Python side
def _c(x, dtype=float):
    return np.array(x, dtype=dtype, order="C")


def stream_limits(mech):
    """The compiled limits tuple of a Mechanism (`SGLimits`, `RUSLimits`, `PlanarLimits` or `DeltaLimits`).

    Raises
    ------
    InvalidInputError
        The family has no compiled feasibility test.
    """
    from ..architectures import PlanarRPR, RUSHexapod, SphericalRUS
    from ..architectures.delta import DeltaRobot
    from ..model.robot import ParallelRobot

    m = mech.model
    if isinstance(m, ParallelRobot):
        n = m.n_legs
        pairs = _c(np.asarray(m.collision_pairs).reshape(-1, 2), np.int64)
        return SGLimits(_c(m.a_A), _c(m.b_B), _c(m.l_min), _c(m.l_max), _c(m.base_joint_axis_A),
                        _c(m.platform_joint_axis_B), _c(m.base_joint_max_angle), _c(m.platform_joint_max_angle),
                        pairs, float(m.leg_diameter), np.zeros((1, 3)), np.zeros((1, 3, 3)), np.zeros((1, n)),
                        np.zeros((1, n)), np.zeros((1, n)), np.zeros((1, pairs.shape[0])))
    if isinstance(m, RUSHexapod | SphericalRUS):
        L = m.limbs
        n = L.n
        a, u, e, w, r, rho, b = L.kernel_args()

        def cmin(angle):
            return -math.inf if angle >= math.pi else math.cos(angle)

        return RUSLimits(_c(a), _c(u), _c(e), _c(w), _c(r), _c(rho), _c(b), _c(L.branch), _c(m._home_theta),
                         _c(m._cone_axis_crank), _c(m._cone_axis_platform), _c(L.crank_range[:, 0]),
                         _c(L.crank_range[:, 1]), cmin(L.crank_joint_max_angle), cmin(L.platform_joint_max_angle),
                         1.0 if m.spherical else 0.0, np.zeros((1, 3)), np.zeros((1, 3, 3)), np.zeros((1, n)),
                         np.zeros((1, n), dtype=np.bool_), np.zeros((1, n)), np.zeros((1, n)))
    if isinstance(m, PlanarRPR):
        return PlanarLimits(_c(m.base_points), _c(m.platform_points), _c(m.leg_length[:, 0]),
                            _c(m.leg_length[:, 1]), np.zeros((1, 3)), np.zeros((1, 3)))
    if isinstance(m, DeltaRobot):
        cmin = -math.inf if m.joint_max_angle >= math.pi else math.cos(m.joint_max_angle)
        return DeltaLimits(m.kernel_description(), _c(m._cone_axis), _c(m.home_crank_angles),
                           _c(m.crank_range[:, 0]), _c(m.crank_range[:, 1]), cmin, np.zeros(3), np.zeros(3))
    raise InvalidInputError(f"robot: the cueing clamp has no compiled feasibility test for the {mech.architecture} "
                            "(allowed: stewart-gough, 6-RUS, spherical-3-RUS, 3-RPR, Delta)")


def stream_forces(mech):
    """(`ForceLimits` or None, note): the compiled force check of a Mechanism and what it checks.

    None when the model has no inertia data (``has_dynamics``) or no finite effort limit; the note says
    which (e.g. ``"skipped: the model has no inertia data"``).
    """
    lim = np.asarray(mech.effort_limits, dtype=float).reshape(mech.n_actuators, 2)
    if not mech.has_dynamics:
        return None, "skipped: the model has no inertia data (its dynamics are unknown)"
    if not np.any(np.isfinite(lim)):
        return None, "skipped: no finite actuator effort limit"
    fin = np.where(np.isfinite(lim), np.abs(lim), 0.0).max(axis=1)
    scale = np.where(fin > 0, fin, 1.0)
    unit = "N" if mech.actuator_kind == "prismatic" else "N·m"
    n, m = mech.n_actuators, mech.m
    return (ForceLimits(mech.kernel_description(), np.array(mech.pose_space.indices, dtype=np.int64),
                        _c(lim[:, 0]), _c(lim[:, 1]), _c(scale), np.empty(n), np.empty((n, m)), np.empty((n, n)),
                        np.empty((m, m)), np.empty(m), np.empty(m), np.empty((m, n)), np.empty(m)),
            f"checked: τ = J_qᵀ J_x⁻ᵀ (M Ẍ + h) within the effort limits ({unit})")


class _Clamp:
    """The compiled clamp's arguments and `pose_step` entry point for one robot at sample period dt (shared by
    `CueStream` and `cueing.clamp.clamp_poses`); raises if the home pose at rest is infeasible or needs forces
    beyond the limits."""

    def __init__(self, mech, dt, steps, accel_limits, N):
        if not (isinstance(steps, int) and not isinstance(steps, bool) and 1 <= steps <= 60):
            raise InvalidInputError(f"steps: the segment search takes 1 to 60 halvings; got {steps!r}")
        self.lim = stream_limits(mech)
        self.force, self.force_check = stream_forces(mech)
        n = self.n = mech.n_actuators
        m = mech.m
        step = np.asarray(mech.rate_limits, dtype=float) * dt
        step = np.where(np.isfinite(step) & (step > 0), step, np.inf)
        if accel_limits is None:
            acc = np.full(n, np.inf)
        else:
            try:
                acc = np.asarray(accel_limits, dtype=float)
                acc = np.full(n, float(acc)) if acc.ndim == 0 else acc
            except (TypeError, ValueError):
                acc = None
            if acc is None or acc.shape != (n,) or not np.all(acc > 0):
                raise InvalidInputError(f"accel_limits: a positive number or {n} of them (m/s² or rad/s²); got "
                                        f"{accel_limits!r}")
            acc = acc * dt * dt
        keep = np.zeros(6)
        keep[list(mech.pose_space.indices)] = 1.0
        ph, Rh = mech.home_embedded
        self.cfg = StreamConfig(keep, _c(ph), _c(Rh), _c(step), _c(acc), int(-(-steps // 4)), float(dt))
        self.sc = StreamScratch(np.empty(N), np.empty(14), np.empty(6), np.empty(N_OUT), np.empty(3),
                                np.empty((3, 3)), np.empty((3, 3)), np.empty(3), np.empty((3, 3)), np.empty((3, 3)),
                                np.empty(3), np.empty((3, 3)), np.empty(n), np.empty(3), np.empty((3, 3)),
                                np.empty(n), np.empty(m), np.empty(m), np.empty(n), np.empty(m), np.empty(n),
                                np.empty((3, 3)), np.empty(3), np.empty(6))
        self.state = StreamState(np.zeros(N), np.zeros(2), _c(ph), _c(Rh), np.zeros(n), np.zeros(n), np.ones(1),
                                 np.zeros(m), np.full(n, np.nan), np.full(1, -np.inf))
        # the home pose: the family's Python IK, then one compiled step from home at rest to home (the compiled
        # limits, and the efforts that hold the platform there against gravity)
        from numba import typeof

        q0 = np.asarray(mech.inverse_kinematics(mech.home_pose).q, dtype=float).reshape(n)
        infeasible = f"robot: the home pose of the {mech.architecture} is not feasible: nothing can be cued"
        st = self.state
        st.q[:] = q0  # NaN where a limb cannot close: the step below then fails
        st.q_prev[:] = q0
        q, qd = np.empty(n), np.empty(n)
        v3, m3 = typeof(np.empty(3)), typeof(np.empty((3, 3)))
        self.head = tuple(typeof(x) for x in (self.cfg, self.lim, self.force, self.state, self.sc))
        #: the compiled entry point of `pose_step` for these argument types (a per-sample call from Python
        #: then skips the dispatcher's type resolution of ~80 arrays; benchmarks/server.py)
        self.pose_call = pose_step.compile(self.head + (v3, m3, typeof(q), typeof(qd)))
        status = self.pose_call(self.cfg, self.lim, self.force, st, self.sc, _c(ph), _c(Rh), q, qd)
        if status != PASSED or not np.all(np.isfinite(q)):
            raise InvalidInputError(infeasible)
        tau = st.tau.copy()
        if st.exceeded[0] > 0.0:
            lim = mech.effort_limits
            i = int(np.argmax(np.maximum(tau - lim[:, 1], lim[:, 0] - tau) / self.force.scale))
            raise InvalidInputError(f"robot: at the home pose at rest (gravity) actuator {i + 1} of the "
                                    f"{mech.architecture} needs {tau[i]:.6g}, outside its effort limits "
                                    f"[{lim[i, 0]:g}, {lim[i, 1]:g}]: nothing can be cued (raise the limits or "
                                    "change the home pose)")
        self.q_home = q
        self.tau_home = tau
        self.reset()

    def reset(self, *, to_home: bool = True) -> None:
        st = self.state
        st.x[:] = 0.0
        st.tilt[:] = 0.0
        if to_home:
            st.p[:] = self.cfg.p_home
            st.R[:] = self.cfg.R_home
            st.q[:] = self.q_home
            st.q_prev[:] = self.q_home
            st.V[:] = 0.0
            st.tau[:] = self.tau_home
        st.frac[0] = 1.0
        st.exceeded[0] = -np.inf


@dataclass(frozen=True)
class StreamResult:
    """`CueStream.run` over T samples.

    Attributes
    ----------
    p : (T, 3) m, R : (T, 3, 3) the emitted embedded poses; q, qd : (T, n) set-points and their rates;
    status : (T,) `PASSED`, `CLAMPED` or `HELD`; tau : (T, n) the actuator efforts of the emitted motion
    (N or N·m; NaN when the force check is skipped); fraction : (T,) how far along its segment each emitted
    pose is; exceeded : (T,) bool, no pose of the segment met the dynamic limits (module docstring).
    """

    p: np.ndarray
    R: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    status: np.ndarray
    tau: np.ndarray
    fraction: np.ndarray
    exceeded: np.ndarray


class CueStream:
    """The streaming classical washout + IK + feasibility clamp on one robot (module docstring).

    Parameters
    ----------
    robot : model or Mechanism
        Any family with a compiled feasibility test (`stream_limits`).
    params : WashoutParams or dict (a ``[washout]`` table) or None (defaults)
    dt : float
        Sample period (s) of the cue stream (the washout's discretisation, the speed limit and the backward
        differences of the force check).
    accel_limits : None, float or array (n,), keyword-only
        Largest |q̈| per actuator (m/s² or rad/s²); None: no acceleration limit.
    steps : int, keyword-only
        Halvings of the segment search (as `cueing.clamp.clamp_poses`).

    Attributes
    ----------
    mech : the Mechanism; n : actuators; q_home (n,) : the set-point at home; force_check : str, whether the
    actuator force limits are checked (and why not).

    Raises
    ------
    InvalidInputError
        No compiled feasibility test for the family, a bad ``steps`` or ``accel_limits``, an infeasible home
        pose, or a home pose whose forces at rest (gravity) are outside the effort limits.
    """

    def __init__(self, robot, params=None, dt: float = 1e-3, *, accel_limits=None, steps: int = 20):
        from ..mechanism import as_mechanism
        from .washout import ClassicalWashout

        self.mech = mech = as_mechanism(robot)
        self.washout = wo = ClassicalWashout(params, dt)
        self.dt = dt = wo.dt
        self._wm = wo.kernel_model()
        self._clamp = cl = _Clamp(mech, dt, steps, accel_limits, wo.Ad.shape[0])
        self._cfg, self._lim, self._fl, self._sc, self.state = cl.cfg, cl.lim, cl.force, cl.sc, cl.state
        self.n = cl.n
        self.q_home = cl.q_home
        self.force_check = cl.force_check
        self._q = np.empty(self.n)
        self._qd = np.empty(self.n)
        # the compiled entry points of this stream's argument types: a per-sample call from Python then skips
        # the dispatcher's type resolution of ~80 arrays (≈ 20 µs -> ≈ 6 µs a call; benchmarks/server.py)
        from numba import typeof

        # The per-sample cue call is two compiled calls: the family-independent washout (compiled once for every
        # robot) and the family's clamp; one entry point per family instead of two halves the first-run
        # compilation (each entry point re-optimises the whole clamp below it; benchmarks/cold_start.py).
        v3 = typeof(np.empty(3))
        self._wash_call = washout_request.compile((typeof(self._wm), typeof(cl.cfg), typeof(cl.state),
                                                   typeof(cl.sc), v3, v3))
        self._pose_call = cl.pose_call

    def reset(self, *, to_home: bool = True) -> None:
        """Washout at rest; with ``to_home`` the pose and set-point at home, at rest."""
        self._clamp.reset(to_home=to_home)

    def step_cue(self, f, w):
        """One cue sample: f (3,) m/s², ω (3,) rad/s in the vehicle frame → (q (n,), q̇ (n,), status)."""
        f = np.ascontiguousarray(f, dtype=float)
        w = np.ascontiguousarray(w, dtype=float)
        if f.shape != (3,) or w.shape != (3,):
            raise InvalidInputError(f"f and w must both have shape (3,); got {f.shape} and {w.shape}")
        ok = self._wash_call(self._wm, self._cfg, self.state, self._sc, f, w)
        s = self._pose_call(self._cfg, self._lim, self._fl, self.state, self._sc, self._sc.p_req, self._sc.R_req,
                            self._q, self._qd)
        return self._q.copy(), self._qd.copy(), int(s) if ok else HELD

    def step_pose(self, p, R):
        """One pose request, embedded p (3,) m in {A} and ᴬR_B (3, 3), through the clamp → (q, q̇, status)."""
        p = np.ascontiguousarray(p, dtype=float)
        R = np.ascontiguousarray(R, dtype=float)
        if p.shape != (3,) or R.shape != (3, 3):
            raise InvalidInputError(f"p and R must have shapes (3,) and (3, 3); got {p.shape} and {R.shape}")
        s = self._pose_call(self._cfg, self._lim, self._fl, self.state, self._sc, p, R, self._q, self._qd)
        return self._q.copy(), self._qd.copy(), int(s)

    def hold(self):
        """Keep the last set-point (q̇ = 0, the platform stops there): (q, q̇).

        The stop goes through the clamp as a request of the last pose (its segment has one pose), so its
        efforts are computed and a stop beyond the force or acceleration limits is flagged in ``state.exceeded``.
        """
        st = self.state
        self._pose_call(self._cfg, self._lim, self._fl, st, self._sc, st.p.copy(), st.R.copy(), self._q, self._qd)
        return self._q.copy(), self._qd.copy()

    def run(self, f, w) -> StreamResult:
        """`cue_step` over a whole telemetry f, ω (T, 3), from the current state (compiled loop)."""
        F = np.ascontiguousarray(f, dtype=float)
        W = np.ascontiguousarray(w, dtype=float)
        if F.ndim != 2 or F.shape[1] != 3 or W.shape != F.shape:
            raise InvalidInputError(f"f and w must both have shape (T, 3); got {F.shape} and {W.shape}")
        T = F.shape[0]
        n = self.n
        out = StreamResult(np.empty((T, 3)), np.empty((T, 3, 3)), np.empty((T, n)), np.empty((T, n)),
                           np.empty(T, dtype=np.int64), np.empty((T, n)), np.empty(T), np.empty(T))
        run_stream(self._wm, self._cfg, self._lim, self._fl, self.state, self._sc, F, W, out.q, out.qd, out.p,
                   out.R, out.tau, out.status, out.fraction, out.exceeded)
        return StreamResult(out.p, out.R, out.q, out.qd, out.status, out.tau, out.fraction, out.exceeded > 0.0)
