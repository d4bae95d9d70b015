"""Streaming cueing step: washout → IK → feasibility clamp, one compiled call per sample (issue 19).

The real-time server (`cueing.server`) cannot run the offline pipeline (`cueing.pipeline.run_cue`: the
whole telemetry at once).  `CueStream` carries the classical washout's filter state from sample to sample
and, in **one compiled call per sample** (`cue_step`),

1. updates the washout (the same discrete state-space system, tilt coordination, rate limit and output
   limits as `cueing._kernel.washout_kernel`; parameters and conventions: `cueing.washout`);
2. forms the cue pose on the family's pose space (components it drops set to zero;
   ᴬR_B = R_z(ψ) R_y(θ) R_x(φ) ᴬR_B,home, p = p_home + d), exactly as `cueing.clamp.requested_poses`;
3. checks it with the family's compiled feasibility test (`pose_feasible`: the IK, the actuated joint
   range, and the joint cones and leg collision where the family has them) and the actuator speed limit
   |q_k − q_{k−1}| ≤ q̇_max dt, and an optional acceleration limit
   |q_k − 2 q_{k−1} + q_{k−2}| ≤ q̈_max dt²;
4. if the request fails, searches the segment from the last emitted pose towards it (p linear, R along
   the geodesic) with the 16-ary search of `cueing.clamp._search` (⌈steps/4⌉ levels of 16 poses; the
   emitted pose is the last feasible one before the first failure), so the poses in between are checked.

With no acceleration limit (the default) this is the offline clamp's semantics sample by sample: on the
same telemetry the emitted poses and set-points equal `run_cue`'s to round-off (tests/cueing/test_stream.py).
The acceleration limit is an addition of the stream: it is enforced whenever some point of the segment
satisfies it; when none does, the pose is held (s = 0), which keeps the position and speed limits and may
exceed the acceleration limit — the position limits come first.  A non-finite cue leaves the filter state
and the pose unchanged (status `HELD`).

Compiled families (`stream_limits`): Stewart–Gough (stroke, base and platform joint cones, leg collision:
`kinematics._kernels.feasibility_batch`), 6-RUS and spherical 3-RUS (crank range, both rod-joint cones:
`architectures._kernels.rus_ik_batch`), planar 3-RPR (stroke: `rpr_ik_batch`).  The Delta's joint-cone test
exists only in Python (`DeltaRobot._cone_cosines`), so a stream on a Delta is refused with a named error.
Actuator force limits are not checked (as offline: they need the inverse dynamics along the motion).

Arguments of the kernels are named tuples (`WashoutModel`, `StreamConfig`, `StreamState`, `StreamScratch`
and a family's limits tuple), as in `mechanism._loop`.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import njit, types
from numba.extending import overload

from ..architectures._kernels import rpr_ik_batch, rus_ik_batch
from ..exceptions import InvalidInputError
from ..kinematics._kernels import feasibility_batch
from ..spatial._kernels import so3_exp_into, so3_log_into

__all__ = ["CueStream", "StreamResult", "WashoutModel", "StreamConfig", "StreamState", "StreamScratch", "SGLimits",
           "RUSLimits", "PlanarLimits", "stream_limits", "cue_step", "pose_step", "run_stream", "pose_feasible",
           "PASSED", "CLAMPED", "HELD"]

#: statuses of one step: the request passed as it was / was clamped along the segment / the input was not finite
PASSED, CLAMPED, HELD = 0, 1, 2

#: The washout's discrete linear part (``cueing.washout.ClassicalWashout``: Ad, Bd, Cd, Dd), its input gains
#: force_scale (3,), rate_scale (3,), g (m/s²), the tilt rate per sample (rad), sin of the largest tilt, and the
#: output limits d_max (3,) m and a_max (3,) rad.
WashoutModel = namedtuple("WashoutModel", ["Ad", "Bd", "Cd", "Dd", "force_scale", "rate_scale", "g", "tilt_rate",
                                           "sin_tilt_max", "d_max", "a_max"])
#: keep (6,) 1.0 for the cue components (x, y, z, roll, pitch, yaw) the pose space keeps, else 0.0; p_home (3,) m,
#: R_home (3, 3) the home pose; step (n,) = q̇_max dt and acc_step (n,) = q̈_max dt² (inf: no limit); levels of the
#: segment search (⌈steps/4⌉); dt the sample period (s).
StreamConfig = namedtuple("StreamConfig", ["keep", "p_home", "R_home", "step", "acc_step", "levels", "dt"])
#: x (N,) washout state, tilt (2,) tilt roll and pitch (rad); p (3,), R (3, 3), q (n,) the last emitted pose and
#: set-point; q_prev (n,) the one before (for the acceleration limit); frac (1,) how far along its segment the
#: last emitted pose is (1: the request).
StreamState = namedtuple("StreamState", ["x", "tilt", "p", "R", "q", "q_prev", "frac"])
#: Work arrays of one step (allocated once per stream).
StreamScratch = namedtuple("StreamScratch", ["xn", "y", "u", "att", "p_req", "R_req", "Rc", "w", "Rrel", "Re", "ps",
                                             "Rs", "qs", "p_best", "R_best", "q_best"])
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


def _fwd(f):
    # forward to the dispatcher (not its py_func), as `mechanism._compiled` does, so caching stays sound
    def call(lim, p, R, q_out):
        return f(lim, p, R, q_out)

    return call


_CHECKS = {SGLimits: _fwd(sg_feasible), RUSLimits: _fwd(rus_feasible), PlanarLimits: _fwd(planar_feasible)}


def pose_feasible(lim, p, R, q_out):  # pragma: no cover - resolved by numba
    """Compiled: q (n,) at (p, R) and whether every limit of the family of ``lim`` holds."""
    raise TypeError("pose_feasible is only callable from compiled code")


@overload(pose_feasible)
def _ov_feasible(lim, p, R, q_out):
    if isinstance(lim, types.BaseNamedTuple) and lim.instance_class in _CHECKS:
        return _CHECKS[lim.instance_class]
    return None


# ----------------------------------------------------------------------------- the step
@njit(cache=True, inline="always")
def _washout_update(wm, st, sc, f, w, d, att):
    """One sample of the classical washout (the body of `cueing._kernel.washout_kernel`, state carried in ``st``)."""
    n = wm.Ad.shape[0]
    ny = wm.Cd.shape[0]
    u = sc.u
    x = st.x
    for i in range(3):
        u[i] = f[i] * wm.force_scale[i]
        u[3 + i] = w[i] * wm.rate_scale[i]
    u[2] = (f[2] - wm.g) * wm.force_scale[2]
    for i in range(ny):
        s = 0.0
        for j in range(n):
            s += wm.Cd[i, j] * x[j]
        for j in range(6):
            s += wm.Dd[i, j] * u[j]
        sc.y[i] = s
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += wm.Ad[i, j] * x[j]
        for j in range(6):
            s += wm.Bd[i, j] * u[j]
        sc.xn[i] = s
    for i in range(n):
        x[i] = sc.xn[i]
    y = sc.y
    sr = min(max(y[13] / wm.g, -wm.sin_tilt_max), wm.sin_tilt_max)
    sp = min(max(y[12] / wm.g, -wm.sin_tilt_max), wm.sin_tilt_max)
    cr = math.asin(sr)
    cp = -math.asin(sp)
    st.tilt[0] += min(max(cr - st.tilt[0], -wm.tilt_rate), wm.tilt_rate)
    st.tilt[1] += min(max(cp - st.tilt[1], -wm.tilt_rate), wm.tilt_rate)
    for i in range(3):
        d[i] = min(max(y[i], -wm.d_max[i]), wm.d_max[i])
    att[0] = min(max(y[9] + st.tilt[0], -wm.a_max[0]), wm.a_max[0])
    att[1] = min(max(y[10] + st.tilt[1], -wm.a_max[1]), wm.a_max[1])
    att[2] = min(max(y[11], -wm.a_max[2]), wm.a_max[2])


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
def _admissible(cfg, lim, st, p, R, q):
    """The pose is feasible and q is within the speed (and acceleration) limit of the last emitted set-point."""
    if not _finite_pose(p, R):
        return False
    if not pose_feasible(lim, p, R, q):
        return False
    for i in range(q.shape[0]):
        if not math.isfinite(q[i]):
            return False
        dq = q[i] - st.q[i]
        if not abs(dq) <= cfg.step[i]:
            return False
        if not abs(dq - (st.q[i] - st.q_prev[i])) <= cfg.acc_step[i]:
            return False
    return True


@njit(cache=True)
def _clamp(cfg, lim, st, sc, p1, R1, q_out, qd_out):
    """Emit (p1, R1) if admissible, else the last admissible pose of the segment to it; updates ``st``."""
    n = st.q.shape[0]
    status = PASSED
    frac = 1.0
    if _admissible(cfg, lim, st, p1, R1, sc.qs):
        for r in range(3):
            sc.p_best[r] = p1[r]
            for c in range(3):
                sc.R_best[r, c] = R1[r, c]
        for i in range(n):
            sc.q_best[i] = sc.qs[i]
    else:
        status = CLAMPED
        # 16-ary search of `cueing.clamp._search`; s = 0 keeps the last emitted pose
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
                    for r in range(3):
                        sc.ps[r] = st.p[r] + s * (p1[r] - st.p[r])
                    so3_exp_into(s * sc.w[0], s * sc.w[1], s * sc.w[2], sc.Re)
                    for r in range(3):
                        for c in range(3):
                            sc.Rs[r, c] = st.R[r, 0] * sc.Re[0, c] + st.R[r, 1] * sc.Re[1, c] + st.R[r, 2] * sc.Re[2, c]
                    if not _admissible(cfg, lim, st, sc.ps, sc.Rs, sc.qs):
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
        frac = lo
    for i in range(n):
        qd_out[i] = (sc.q_best[i] - st.q[i]) / cfg.dt
        q_out[i] = sc.q_best[i]
        st.q_prev[i] = st.q[i]
        st.q[i] = sc.q_best[i]
    for r in range(3):
        st.p[r] = sc.p_best[r]
        for c in range(3):
            st.R[r, c] = sc.R_best[r, c]
    st.frac[0] = frac
    return status


@njit(cache=True, inline="always")
def cue_step(wm, cfg, lim, st, sc, f, w, q_out, qd_out):
    """One sample: washout of the vehicle's f (3,) m/s² and ω (3,) rad/s → cue pose → clamp → q, q̇ (n,).

    Returns `PASSED`, `CLAMPED` or `HELD` (f or ω not finite: filter and pose unchanged, q̇ = 0).
    """
    for i in range(3):
        if not (math.isfinite(f[i]) and math.isfinite(w[i])):
            for j in range(st.q.shape[0]):
                q_out[j] = st.q[j]
                qd_out[j] = 0.0
                st.q_prev[j] = st.q[j]
            return HELD
    _washout_update(wm, st, sc, f, w, sc.ps, sc.att)
    _request(cfg, sc, sc.ps, sc.att)
    return _clamp(cfg, lim, st, sc, sc.p_req, sc.R_req, q_out, qd_out)


@njit(cache=True)
def pose_step(cfg, lim, st, sc, p, R, q_out, qd_out):
    """One sample of a pose request (embedded p (3,) m, R (3, 3)) through the clamp (no washout)."""
    return _clamp(cfg, lim, st, sc, p, R, q_out, qd_out)


@njit(cache=True)
def run_stream(wm, cfg, lim, st, sc, F, W, Q, QD, P, RR, status):
    """`cue_step` over T samples: F, W (T, 3) in; Q, QD (T, n), P (T, 3), RR (T, 3, 3), status (T,) out."""
    for k in range(F.shape[0]):
        status[k] = cue_step(wm, cfg, lim, st, sc, F[k], W[k], Q[k], QD[k])
        for r in range(3):
            P[k, r] = st.p[r]
            for c in range(3):
                RR[k, r, c] = st.R[r, c]


# ----------------------------------------------------------------------------- Python side
def _c(x, dtype=float):
    return np.array(x, dtype=dtype, order="C")


def stream_limits(mech):
    """The compiled limits tuple of a Mechanism (`SGLimits`, `RUSLimits` or `PlanarLimits`).

    Raises
    ------
    InvalidInputError
        The family has no compiled feasibility test (the Delta: its joint-cone test is Python only).
    """
    from ..architectures import PlanarRPR, RUSHexapod, SphericalRUS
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
    raise InvalidInputError(f"robot: the streaming clamp has no compiled feasibility test for the {mech.architecture} "
                            "(allowed: stewart-gough, 6-RUS, spherical-3-RUS, 3-RPR); use the offline `cue` command")


@dataclass(frozen=True)
class StreamResult:
    """`CueStream.run` over T samples: p (T, 3) m, R (T, 3, 3), q, qd (T, n), status (T,) (`PASSED`, ...)."""

    p: np.ndarray
    R: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    status: np.ndarray


class CueStream:
    """The streaming classical washout + IK + feasibility clamp on one robot (module docstring).

    Parameters
    ----------
    robot : model or Mechanism
        Any family with a compiled feasibility test (`stream_limits`).
    params : WashoutParams or dict (a ``[washout]`` table) or None (defaults)
    dt : float
        Sample period (s) of the cue stream (the washout's discretisation and the speed limit).
    accel_limits : None, float or array (n,), keyword-only
        Largest |q̈| per actuator (m/s² or rad/s²); None: no acceleration limit (the offline semantics).
    steps : int, keyword-only
        Halvings of the segment search (as `cueing.clamp.clamp_poses`).

    Attributes
    ----------
    mech : the Mechanism; n : actuators; q_home (n,) : the set-point at home.
    """

    def __init__(self, robot, params=None, dt: float = 1e-3, *, accel_limits=None, steps: int = 20):
        from ..mechanism import as_mechanism
        from .washout import ClassicalWashout

        self.mech = mech = as_mechanism(robot)
        if not (isinstance(steps, int) and 1 <= steps <= 60):
            raise InvalidInputError(f"steps: the segment search takes 1 to 60 halvings; got {steps!r}")
        self.washout = wo = ClassicalWashout(params, dt)
        self.dt = dt = wo.dt
        P = wo.params
        self._wm = WashoutModel(wo.Ad, wo.Bd, wo.Cd, wo.Dd, _c(P.force_scale), _c(P.rate_scale), float(P.gravity),
                                math.radians(P.tilt_rate_limit_deg_s) * dt, math.sin(math.radians(P.tilt_max_deg)),
                                _c(P.translation_limit), _c(np.radians(P.rotation_limit_deg)))
        self._lim = stream_limits(mech)
        n = self.n = mech.n_actuators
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
        self._cfg = StreamConfig(keep, _c(ph), _c(Rh), _c(step), _c(acc), int(-(-steps // 4)), float(dt))
        N = wo.Ad.shape[0]
        self._sc = StreamScratch(np.empty(N), np.empty(wo.Cd.shape[0]), np.empty(6), np.empty(3), np.empty(3),
                                 np.empty((3, 3)), np.empty((3, 3)), np.empty(3), np.empty((3, 3)), np.empty((3, 3)),
                                 np.empty(3), np.empty((3, 3)), np.empty(n), np.empty(3), np.empty((3, 3)),
                                 np.empty(n))
        self.state = StreamState(np.zeros(N), np.zeros(2), _c(ph), _c(Rh), np.zeros(n), np.zeros(n), np.ones(1))
        q = np.empty(n)
        if not _home_ok(self._lim, self._cfg, q):
            raise InvalidInputError(f"robot: the home pose of the {mech.architecture} is not feasible: nothing can be "
                                    "cued")
        self.q_home = q
        self.reset()
        self._q = np.empty(n)
        self._qd = np.empty(n)
        # the compiled entry points of this stream's argument types: a per-sample call from Python then skips
        # the dispatcher's type resolution of ~60 arrays (≈ 20 µs -> ≈ 6 µs a call; benchmarks/server.py)
        from numba import typeof

        v3, m3 = typeof(np.empty(3)), typeof(np.empty((3, 3)))
        head = tuple(typeof(x) for x in (self._cfg, self._lim, self.state, self._sc))
        tail = (typeof(self._q), typeof(self._qd))
        self._cue_call = cue_step.compile((typeof(self._wm),) + head + (v3, v3) + tail)
        self._pose_call = pose_step.compile(head + (v3, m3) + tail)

    def reset(self, *, to_home: bool = True) -> None:
        """Washout at rest; with ``to_home`` the pose and set-point at home, at rest."""
        st = self.state
        st.x[:] = 0.0
        st.tilt[:] = 0.0
        if to_home:
            st.p[:] = self._cfg.p_home
            st.R[:] = self._cfg.R_home
            st.q[:] = self.q_home
            st.q_prev[:] = self.q_home
        st.frac[0] = 1.0

    def step_cue(self, f, w):
        """One cue sample: f (3,) m/s², ω (3,) rad/s in the vehicle frame → (q (n,), q̇ (n,), status)."""
        f = np.ascontiguousarray(f, dtype=float)
        w = np.ascontiguousarray(w, dtype=float)
        if f.shape != (3,) or w.shape != (3,):
            raise InvalidInputError(f"f and w must both have shape (3,); got {f.shape} and {w.shape}")
        s = self._cue_call(self._wm, self._cfg, self._lim, self.state, self._sc, f, w, self._q, self._qd)
        return self._q.copy(), self._qd.copy(), int(s)

    def step_pose(self, p, R):
        """One pose request, embedded p (3,) m in {A} and ᴬR_B (3, 3), through the clamp → (q, q̇, status)."""
        p = np.ascontiguousarray(p, dtype=float)
        R = np.ascontiguousarray(R, dtype=float)
        if p.shape != (3,) or R.shape != (3, 3):
            raise InvalidInputError(f"p and R must have shapes (3,) and (3, 3); got {p.shape} and {R.shape}")
        s = self._pose_call(self._cfg, self._lim, self.state, self._sc, p, R, self._q, self._qd)
        return self._q.copy(), self._qd.copy(), int(s)

    def hold(self):
        """Keep the last set-point (q̇ = 0): (q, q̇)."""
        st = self.state
        st.q_prev[:] = st.q
        return st.q.copy(), np.zeros(self.n)

    def run(self, f, w) -> StreamResult:
        """`cue_step` over a whole telemetry f, ω (T, 3), from the current state (compiled loop)."""
        F = np.ascontiguousarray(f, dtype=float)
        W = np.ascontiguousarray(w, dtype=float)
        if F.ndim != 2 or F.shape[1] != 3 or W.shape != F.shape:
            raise InvalidInputError(f"f and w must both have shape (T, 3); got {F.shape} and {W.shape}")
        T = F.shape[0]
        out = StreamResult(np.empty((T, 3)), np.empty((T, 3, 3)), np.empty((T, self.n)), np.empty((T, self.n)),
                           np.empty(T, dtype=np.int64))
        run_stream(self._wm, self._cfg, self._lim, self.state, self._sc, F, W, out.q, out.qd, out.p, out.R,
                   out.status)
        return out


@njit(cache=True)
def _home_ok(lim, cfg, q):
    return pose_feasible(lim, cfg.p_home, cfg.R_home, q)
