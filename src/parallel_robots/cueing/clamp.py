"""Feasibility clamp of the cue poses, on the mechanism protocol (Taghirad §3 IK, §4.3, §5; issue 19).

Every pose the washout asks for goes through the robot's compiled feasibility test (the limb closes, the
actuated joint ranges — stroke or crank range — and the family's joint cones and leg collision where it has
them), the actuator speed limit |q_k − q_{k−1}| ≤ q̇_max dt and the **actuator force limits**: the efforts
τ = J_qᵀ J_x⁻ᵀ (M(X) Ẍ + h(X, Ẋ)) that make the platform follow the emitted motion (the protocol's
task-space dynamics, §5; Ẋ, Ẍ the backward differences of the emitted poses at dt, from rest at home)
must lie within ``Mechanism.effort_limits``.  A pose that fails is replaced by a pose of the segment from
the last emitted pose towards the request: the last one before the first that fails a position limit
(``steps`` halvings, four per level of 16 poses), moved back along the segment if the forces there are
out of range; so no emitted set-point violates a limit.  When no pose of the segment meets the force limits
(the platform is moving too fast to stop within them), the position limits come first: the pose of least
force excess is emitted and flagged (`ClampResult.exceeded`).  The first sample starts from the home pose
at rest, which must be feasible and within the force limits (gravity).  A non-finite request keeps the
last pose.

This is the compiled clamp of the real-time stream (`cueing.stream._clamp`, module docstring there), one
implementation for both (called here one request at a time through the stream's `pose_step`), so the
offline set-points equal the streamed ones.  What is checked per family: the Stewart–Gough stroke, both
joint cones and leg collision (`kinematics.feasibility`); the 6-RUS and spherical 3-RUS the crank range and
the rod-joint cones; the 3-RPR the stroke; the Delta the crank range and both ball-joint cones.  The force
limits are checked when the model has inertia data and a finite effort limit (`ClampResult.force_check`
says whether, and why not).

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


@dataclass(frozen=True)
class ClampResult:
    """The emitted platform poses and set-points, T samples at period dt.

    Attributes
    ----------
    p : (T, 3) O_B in {A} (m); R : (T, 3, 3) ᴬR_B — embedded poses (on the family's subgroup)
    pose : the native poses (`PoseSpace.from_embedded`)
    q : (T, n) actuated joints (m or rad); qd : (T, n) their rates (q_k − q_{k−1})/dt (q_{−1} = q at home)
    clamped : (T,) bool, the request was infeasible and the emitted pose is short of it on its segment
    fraction : (T,) how far along the segment the emitted pose is (1 = the request)
    kept, dropped : names of the cue components the pose space keeps / drops
    tau : (T, n) actuator efforts τ = J_qᵀ J_x⁻ᵀ (M Ẍ + h) of the emitted motion (N or N·m; NaN when not checked)
    exceeded : (T,) bool, no pose of the segment met the force limits: the pose of least excess was emitted
    force_check : str, whether the force limits were checked ("checked: ...") or why not ("skipped: ...")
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
    tau: np.ndarray
    exceeded: np.ndarray
    force_check: str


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
    mech : model or Mechanism (a family with a compiled feasibility test: `cueing.stream.stream_limits`)
    translation : (T, 3) d in {A} from the home position (m)
    attitude : (T, 3) roll, pitch, yaw (rad)
    dt : sample period (s), for the actuator speed limit and the backward differences of the force check
    steps : halvings of the segment search (the emitted pose is within about 2^−steps of the segment's length
        from its first infeasible point)

    Returns
    -------
    ClampResult

    Raises
    ------
    InvalidInputError
        Shapes differ, dt is not positive, the family has no compiled feasibility test, or the home pose itself
        is infeasible or needs efforts outside the limits at rest.
    """
    from ..mechanism import as_mechanism
    from .stream import _Clamp

    mech = as_mechanism(mech)
    translation = np.asarray(translation, dtype=float)
    attitude = np.asarray(attitude, dtype=float)
    if translation.ndim != 2 or translation.shape[1] != 3 or attitude.shape != translation.shape:
        raise InvalidInputError(f"translation and attitude must both be (T, 3); got {translation.shape}, "
                                f"{attitude.shape}")
    if not (isinstance(dt, int | float | np.floating) and np.isfinite(dt) and dt > 0):
        raise InvalidInputError(f"dt must be a positive sample period (s); got {dt!r}")
    kept, dropped = cue_pose_components(mech)
    T = translation.shape[0]
    n = mech.n_actuators
    pr, Rr = requested_poses(mech, translation, attitude)
    cl = _Clamp(mech, float(dt), steps, None, 0)
    p_out, R_out, q_out, qd = np.empty((T, 3)), np.empty((T, 3, 3)), np.empty((T, n)), np.empty((T, n))
    tau, status, frac, exc = np.empty((T, n)), np.empty(T, dtype=np.int64), np.empty(T), np.empty(T)
    pr, Rr = np.ascontiguousarray(pr), np.ascontiguousarray(Rr)
    st, call, args = cl.state, cl.pose_call, (cl.cfg, cl.lim, cl.force, cl.state, cl.sc)
    for k in range(T):  # the stream's compiled step, one request at a time (its entry point: no new compile)
        status[k] = call(*args, pr[k], Rr[k], q_out[k], qd[k])
        p_out[k], R_out[k], tau[k], frac[k], exc[k] = st.p, st.R, st.tau, st.frac[0], st.exceeded[0]
    return ClampResult(p_out, R_out, _native(mech, p_out, R_out), q_out, qd, status != 0, frac, kept, dropped, tau,
                       exc > 0.0, cl.force_check)
