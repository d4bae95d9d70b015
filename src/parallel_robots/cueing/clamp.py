"""Feasibility clamp of the cue poses, on the mechanism protocol (Taghirad §3 IK, §4.3; issue 19).

Every pose the washout asks for goes through the robot's own inverse kinematics and limits
(`Mechanism.inverse_kinematics`: the limb closes, the actuated joint ranges — stroke or crank range —
and the family's joint cones and leg collision where it has them) and the actuator speed limit
|q_k − q_{k−1}| ≤ q̇_max dt.  A pose that fails is replaced by the last emitted pose moved along
the segment towards the request, up to the first infeasible point that a search of the segment finds
(``steps`` halvings, four per batched IK call), so no emitted set-point violates a limit.  The first
sample starts from the home pose, which must be feasible.  A non-finite request keeps the last pose.

What is checked is what the family's IK reports: the Stewart–Gough checks stroke, both joint cones and
leg collision (`kinematics.feasibility`); the 6-RUS and spherical 3-RUS the crank range and the rod-joint
cones; the 3-RPR and the Delta their joint ranges.  Actuator force limits are not checked here (they need
the platform's inertia and the motion's acceleration; see what is left in issue 19).

The cue pose has six components (translation d in {A}, m; roll, pitch, yaw, rad: ᴬR_B =
R_z(ψ) R_y(θ) R_x(φ) ᴬR_B,home).  A family keeps those of its pose space (`cue_pose_components`):
SE(3) all six, SO(3) (spherical) the three rotations, SE(2) (planar 3-RPR) x, y and yaw, R³ (Delta)
x, y, z; the others are dropped and named.  The segment between two poses is interpolated
linearly in p and along the geodesic in R.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidInputError

__all__ = ["CUE_COMPONENTS", "cue_pose_components", "ClampResult", "clamp_poses", "feasible_poses", "cue_rotation"]

_WINDOW = 512  # requests checked at once for the speed limit (bounds the work after each clamped sample)

#: The six components of a cue pose.
CUE_COMPONENTS = ("x", "y", "z", "roll", "pitch", "yaw")


def cue_pose_components(mech) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(kept, dropped) names of `CUE_COMPONENTS` for the pose space of ``mech`` (a Mechanism)."""
    keep = tuple(CUE_COMPONENTS[i] for i in mech.pose_space.indices)
    return keep, tuple(c for c in CUE_COMPONENTS if c not in keep)


def cue_rotation(angles) -> np.ndarray:
    """R_z(ψ) R_y(θ) R_x(φ) (..., 3, 3) of angles (..., 3) = (roll φ, pitch θ, yaw ψ), rad."""
    a = np.asarray(angles, dtype=float)
    cr, sr = np.cos(a[..., 0]), np.sin(a[..., 0])
    cp, sp = np.cos(a[..., 1]), np.sin(a[..., 1])
    cy, sy = np.cos(a[..., 2]), np.sin(a[..., 2])
    R = np.empty(a.shape[:-1] + (3, 3))
    R[..., 0, 0] = cy * cp
    R[..., 0, 1] = cy * sp * sr - sy * cr
    R[..., 0, 2] = cy * sp * cr + sy * sr
    R[..., 1, 0] = sy * cp
    R[..., 1, 1] = sy * sp * sr + cy * cr
    R[..., 1, 2] = sy * sp * cr - cy * sr
    R[..., 2, 0] = -sp
    R[..., 2, 1] = cp * sr
    R[..., 2, 2] = cp * cr
    return R


def _native(mech, p, R):
    """Native pose(s) of embedded (p, R) on the family's subgroup."""
    return mech.pose_space.from_embedded(p, R)


def feasible_poses(mech, p, R):
    """(q (T, n), ok (T,)) of embedded poses: the limbs close and every family limit holds (no rate check)."""
    p = np.asarray(p, dtype=float)
    R = np.asarray(R, dtype=float)
    finite = np.all(np.isfinite(p), axis=-1) & np.all(np.isfinite(R), axis=(-2, -1))
    p = np.where(finite[..., None], p, 0.0)
    R = np.where(finite[..., None, None], R, np.eye(3))
    ik = mech.inverse_kinematics(_native(mech, p, R))
    q = np.asarray(ik.q, dtype=float).reshape(p.shape[:-1] + (mech.n_actuators,))
    ok = np.asarray(ik.within_limits, dtype=bool)
    reach = np.asarray(ik.reachable, dtype=bool)
    if reach.shape != ok.shape:
        reach = reach.all(axis=-1)
    if ok.shape != finite.shape:
        ok = ok.all(axis=-1)
    lim = mech.q_limits
    inside = np.all(np.isfinite(q) & (q >= lim[:, 0]) & (q <= lim[:, 1]), axis=-1)
    return q, ok & reach & inside & finite


def _search(mech, p0, R0, q0, p1, R1, step, steps):
    """Largest s ≤ 1 such that every sampled pose of the segment from (p0, R0) to (p1, R1) up to s is feasible.

    A 16-ary search: each level checks 16 evenly spaced poses of the current bracket in one batched IK
    call and keeps the bracket before the first failure, so ``steps`` halvings take ⌈steps/4⌉ calls,
    and the poses between the last emitted one and the new one are checked too (a plain bisection can
    step over an infeasible stretch).  Returns (s, (p, R, q) at s); s = 0 keeps the last emitted pose.
    """
    from ..spatial import so3

    if not (np.isfinite(p1).all() and np.isfinite(R1).all()):
        return 0.0, (p0, R0, q0)
    w = so3.log(R0.T @ R1)
    lo, width = 0.0, 1.0
    best = (p0, R0, q0)
    for _ in range(-(-steps // 4)):
        s = lo + width * np.arange(1, 17) / 16.0
        ps = p0 + s[:, None] * (p1 - p0)
        Rs = R0 @ so3.exp(s[:, None] * w)
        qs, oks = feasible_poses(mech, ps, Rs)
        # speed: each sample within the limit of the last emitted pose (the emitted pose is one of them)
        oks &= np.all(np.abs(qs - q0) <= step, axis=1)
        i = int(np.argmin(oks)) if not oks.all() else 16
        if i > 0:
            lo = s[i - 1]
            best = (ps[i - 1], Rs[i - 1], qs[i - 1])
        if i == 16:
            break
        width /= 16.0
    return float(lo), best


@dataclass(frozen=True)
class ClampResult:
    """The emitted platform poses and set-points, T samples at period dt.

    Attributes
    ----------
    p : (T, 3) O_B in {A} (m); R : (T, 3, 3) ᴬR_B — embedded poses (on the family's subgroup)
    pose : the native poses (`PoseSpace.from_embedded`)
    q : (T, n) actuated joints (m or rad); qd : (T, n) their rates (q_k − q_{k−1})/dt (q_{−1} = q at home)
    clamped : (T,) bool, the request was infeasible and moved towards the last emitted pose
    fraction : (T,) how far along the segment the emitted pose is (1 = the request)
    kept, dropped : names of the cue components the pose space keeps / drops
    """

    p: np.ndarray
    R: np.ndarray
    pose: object
    q: np.ndarray
    qd: np.ndarray
    clamped: np.ndarray
    fraction: np.ndarray
    kept: tuple
    dropped: tuple


def requested_poses(mech, translation, attitude):
    """Embedded (p (T, 3), R (T, 3, 3)) of cue poses, with the components the pose space drops set to zero."""
    d = np.array(translation, dtype=float)
    a = np.array(attitude, dtype=float)
    idx = mech.pose_space.indices
    for i in range(3):
        if i not in idx:
            d[:, i] = 0.0
        if 3 + i not in idx:
            a[:, i] = 0.0
    p0, R0 = mech.home_embedded
    return p0 + d, cue_rotation(a) @ R0


def clamp_poses(mech, translation, attitude, dt: float, *, steps: int = 20) -> ClampResult:
    """Clamp the cue poses to the robot's limits (module docstring).

    Parameters
    ----------
    mech : model or Mechanism (any registered family)
    translation : (T, 3) d in {A} from the home position (m)
    attitude : (T, 3) roll, pitch, yaw (rad)
    dt : sample period (s), for the actuator speed limit
    steps : halvings of the segment search (the emitted pose is within about 2^−steps of the segment's length
        from its first infeasible point; `_search`)

    Returns
    -------
    ClampResult

    Raises
    ------
    InvalidInputError
        Shapes differ, dt is not positive, or the home pose itself is infeasible.
    """
    from ..mechanism import as_mechanism

    mech = as_mechanism(mech)
    translation = np.asarray(translation, dtype=float)
    attitude = np.asarray(attitude, dtype=float)
    if translation.ndim != 2 or translation.shape[1] != 3 or attitude.shape != translation.shape:
        raise InvalidInputError(f"translation and attitude must both be (T, 3); got {translation.shape}, "
                                f"{attitude.shape}")
    if not (np.isfinite(dt) and dt > 0):
        raise InvalidInputError(f"dt must be a positive sample period (s); got {dt!r}")
    kept, dropped = cue_pose_components(mech)
    T = translation.shape[0]
    n = mech.n_actuators
    pr, Rr = requested_poses(mech, translation, attitude)
    q_req, ok_req = feasible_poses(mech, pr, Rr)
    ph, Rh = mech.home_embedded
    qh, okh = feasible_poses(mech, ph[None], Rh[None])
    if not okh[0]:
        raise InvalidInputError(f"the home pose of the {mech.architecture} is not feasible: nothing can be cued")
    step = np.asarray(mech.rate_limits, dtype=float) * dt
    step = np.where(np.isfinite(step) & (step > 0), step, np.inf)
    p_out, R_out, q_out = np.empty((T, 3)), np.empty((T, 3, 3)), np.empty((T, n))
    clamped = np.zeros(T, dtype=bool)
    frac = np.ones(T)
    p_prev, R_prev, q_prev = ph.copy(), Rh.copy(), qh[0].copy()
    k = 0
    while k < T:
        # the run of requests that pass as they are: feasible, and each within the speed limit of the one
        # before (the first of the run: of the last emitted pose), found a window at a time
        e = min(T, k + _WINDOW)
        dq = np.abs(np.diff(np.vstack([q_prev[None], q_req[k:e]]), axis=0))
        good = ok_req[k:e] & np.all(dq <= step, axis=1)
        j = k + (int(np.argmin(good)) if not good.all() else good.size)
        if j > k:
            p_out[k:j], R_out[k:j], q_out[k:j] = pr[k:j], Rr[k:j], q_req[k:j]
            p_prev, R_prev, q_prev = pr[j - 1], Rr[j - 1], q_req[j - 1]
        if j == T:
            break
        if j == e:  # the whole window passed
            k = j
            continue
        # request j fails: search the segment from the last emitted pose towards it
        clamped[j] = True
        lo, best = _search(mech, p_prev, R_prev, q_prev, pr[j], Rr[j], step, steps)
        frac[j] = lo
        p_prev, R_prev, q_prev = best
        p_out[j], R_out[j], q_out[j] = p_prev, R_prev, q_prev
        k = j + 1
    qd = np.diff(np.vstack([qh, q_out]), axis=0) / dt
    return ClampResult(p_out, R_out, _native(mech, p_out, R_out), q_out, qd, clamped, frac, kept, dropped)
