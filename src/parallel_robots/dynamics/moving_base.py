"""Dynamics of the Stewart-Gough platform on a base with a prescribed 6-DOF motion (issue 17).

The base frame {A} moves in the world {W} (a ship, a vehicle, a vibrating floor).  Its pose is p_A (O_A in {W})
and R_A = ᵂR_A, its twist V_A = [ṗ_A; ω_A] and twist derivative A_A = [p̈_A; ω̇_A], all in {W}, with ω_A
spatial (Ṙ_A = [ω_A]× R_A, the library's twist convention, errata C-5).  The platform's pose (p, R), twist
V = [v; ω] and twist derivative V̇ stay those *relative to the base*, in {A}, as on a fixed base; the model's
``gravity`` is the world's gravity g (in {W}).

**The equations.**  In {A} coordinates let a₀ = R_Aᵀ p̈_A, Ω = R_Aᵀ ω_A, α = R_Aᵀ ω̇_A and g_A = R_Aᵀ g.  A
point of a body at r (from O_A) with relative velocity v_r and relative acceleration a_r has the absolute
acceleration

    a = a₀ + α × r + Ω × (Ω × r) + 2 Ω × v_r + a_r

(base translation, Euler, centrifugal and Coriolis terms), and a body with relative angular velocity ω_r has
W = Ω + ω_r and Ẇ = α + Ω × ω_r + ω̇_r (the inertial derivative, in {A}).  Newton-Euler of each body,
f = m (a − g_A) at its CoM and n = I Ẇ + W × I W about it, projected by virtual work on the relative
displacements (the base's motion is prescribed, so the virtual displacements are those of a fixed base) gives

    M(X) V̇ + h(X, V; base) = Jᵀ τ + F,       h = Σ_bodies J_bᵀ [f; n]|_{V̇=0} + Jᵀ (c ⊙ l̇),

with J_b the map from V to the body's CoM velocity and angular velocity (platform: [I, −[r_c]×; 0, I]; legs:
the cylinder and piston of errata C-14, rotating with ωᵢ = ŝᵢ × ṡᵢ; their inertia about ŝᵢ is zero, so
dH/dt = I_xx [(I − ŝŝᵀ) Ẇ − (W·ŝ) W × ŝ]).  M is the fixed-base closed form's (§5.3b, errata C5-C6): the
relative acceleration enters every absolute acceleration exactly as on a fixed base.  With R_A = I and
A_A = 0, h is the fixed-base h = C V + G + Jᵀ(c ⊙ l̇) for any base velocity (the Galilean check); a pure base
translation with acceleration a₀ is the fixed base under the gravity g − a₀.

Functions and records
---------------------
BaseMotion
    The base's prescribed motion: `BaseMotion.multisine` (analytic) or `BaseMotion.from_samples` /
    `BaseMotion.from_csv` (a C² cubic spline through the sampled pose); ``at(t)`` → `BaseState`.
BaseState
    The base's pose, twist and twist derivative at one time (or a batch of times).
moving_base_dynamics
    M (6, 6) and h (6,) at one state.
moving_base_inverse_dynamics
    The actuator forces τ = J⁻ᵀ (M V̇ + h − F).
platform_in_world
    The platform's pose, twist and twist derivative in {W} from the base's and the relative ones.
relative_motion
    The inverse: the relative reference of a platform kept still (or moving) in {W}.

Compiled use (the closed loop): `_moving_base_kernels.sg_moving_base_dynamics(desc, R_A, V_A, A_A, p, R, V,
M_out, h_out)` has the protocol's ``dynamics`` signature plus the base state; `BaseMotion.kernel_table`
samples the base at the RKMK4 stage times t₀ + k dt/2 (k = 0 … 2 n_steps) as `BaseTable`.

References
----------
Taghirad §5.3a (Newton-Euler of the limbs and the platform, eqs. 66-83), §5.3b (closed form, eqs. 96-101),
§5.4 (virtual work); errata C-5, C-8, C-14, 5.13; the kinematics of relative motion (Coriolis' theorem).
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._validation import as_rotations, as_vectors
from ..exceptions import DimensionError, InvalidInputError
from ..spatial import so3

__all__ = ["BaseMotion", "BaseState", "BaseTable", "moving_base_dynamics", "moving_base_inverse_dynamics",
           "platform_in_world", "relative_motion"]

#: Base states at the stage times t₀ + k·half_step of a fixed-step RKMK4 loop (`BaseMotion.kernel_table`):
#: R (N, 3, 3) = ᵂR_A, V (N, 6) = [ṗ_A; ω_A] and A (N, 6) = [p̈_A; ω̇_A] in {W}.
BaseTable = namedtuple("BaseTable", ["t0", "half_step", "R", "V", "A"])


@dataclass(frozen=True)
class BaseState:
    """The base's pose, twist and twist derivative in {W} at time(s) ``t``.

    Attributes
    ----------
    t : float or ndarray (N,)
        Time, s.
    p : ndarray (..., 3)
        O_A in {W}, m.
    R : ndarray (..., 3, 3)
        ᵂR_A.
    V : ndarray (..., 6)
        Twist [ṗ_A; ω_A] in {W} (ω_A spatial: Ṙ_A = [ω_A]× R_A), m/s and rad/s.
    A : ndarray (..., 6)
        Its time derivative [p̈_A; ω̇_A], m/s² and rad/s².
    """

    t: object
    p: np.ndarray
    R: np.ndarray
    V: np.ndarray
    A: np.ndarray

    @classmethod
    def at_rest(cls, p=(0.0, 0.0, 0.0), R=None) -> BaseState:
        """A base fixed at (p, R) (default the world frame itself)."""
        p = as_vectors(p, "p", 3)
        R = np.eye(3) if R is None else as_rotations(R, "R")
        if p.shape != (3,) or R.shape != (3, 3):
            raise DimensionError(f"p must have shape (3,) and R (3, 3); got {p.shape}, {R.shape}")
        return cls(0.0, p, R, np.zeros(6), np.zeros(6))


def _scalar_times(t, name="t"):
    arr = np.asarray(t, dtype=float)
    if arr.ndim > 1:
        raise DimensionError(f"{name} must be a number or a 1-D array of times (s); got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be finite (s)")
    return arr


@dataclass(frozen=True)
class BaseMotion:
    """A prescribed base motion t ↦ (p_A, R_A, V_A, A_A) in {W}, consistent by construction.

    Build it with `multisine` or `from_samples` / `from_csv`; evaluate with `at`.  The twist and its derivative
    are the exact derivatives of the pose: p_A(t) is given with ṗ_A, p̈_A, and R_A(t) = exp([θ(t)]×) R_c with
    ω_A = J_l(θ) θ̇ and ω̇_A = J_l(θ) θ̈ + (d/dt J_l(θ)) θ̇ (errata C-8, `spatial.so3.angular_motion`).

    Attributes
    ----------
    kind : str
        ``"multisine"`` or ``"samples"``.
    t_min, t_max : float
        Where `at` may be evaluated, s (±inf for a multi-sine).
    source : str
        Where the motion came from (a file name, or ``"multisine"``).
    """

    kind: str
    t_min: float
    t_max: float
    source: str
    _data: dict = field(repr=False, compare=False)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def multisine(cls, amplitudes, frequencies, phases=None, *, center_p=(0.0, 0.0, 0.0), center_R=None):
        """x_j(t) = A_j sin(2π f_j t + φ_j), p_A = p_c + x_{1:3}, R_A = exp([x_{4:6}]×) R_c (j = 1..6).

        Parameters
        ----------
        amplitudes : array_like (6,)
            A_j: three in m (x, y, z of {W}), three in rad (rotation-vector components in {W}).
        frequencies : array_like (6,)
            f_j ≥ 0, Hz.
        phases : array_like (6,), optional
            φ_j, rad (default 0).
        center_p : array_like (3,)
            p_c, m (default the world origin).
        center_R : array_like (3, 3), optional
            R_c (default I).

        Returns
        -------
        BaseMotion
        """
        from .trajectory import multisine_parameters

        A, f, ph = multisine_parameters(amplitudes, frequencies, phases)
        pc = as_vectors(center_p, "center_p", 3)
        if pc.shape != (3,):
            raise DimensionError(f"center_p must have shape (3,); got shape {pc.shape}")
        Rc = np.eye(3) if center_R is None else as_rotations(center_R, "center_R")
        if Rc.shape != (3, 3):
            raise DimensionError(f"center_R must have shape (3, 3); got shape {Rc.shape}")
        data = {"A": A, "w": 2 * np.pi * f, "ph": ph, "pc": pc, "Rc": Rc}
        return cls("multisine", -np.inf, np.inf, "multisine", data)

    @classmethod
    def from_samples(cls, t, p, rotvec, *, source="<arrays>"):
        """A base motion through sampled poses: not-a-knot cubic splines (C²) of p_A(t) and of θ(t).

        Parameters
        ----------
        t : array_like (N,)
            Strictly increasing times, s (N ≥ 4).
        p : array_like (N, 3)
            O_A in {W}, m.
        rotvec : array_like (N, 3)
            Orientation of {A} as rotation vectors in {W}, R_A = exp([θ]×), rad (made continuous across the
            ±π wrap, `spatial.so3.unwrap_rotvec`).
        source : str
            A name for messages.

        Returns
        -------
        BaseMotion
            Defined on [t₀, t_{N−1}]; `at` outside it raises.
        """
        from scipy.interpolate import CubicSpline

        t = np.asarray(t, dtype=float)
        if t.ndim != 1:
            raise DimensionError(f"{source}: t must be 1-D; got shape {t.shape}")
        if t.size < 4:
            raise InvalidInputError(f"{source}: a base motion needs at least 4 samples (a cubic spline); got {t.size}")
        if not np.all(np.isfinite(t)):
            raise InvalidInputError(f"{source}: t must be finite")
        bad = np.nonzero(np.diff(t) <= 0)[0]
        if bad.size:
            k = int(bad[0]) + 1
            raise InvalidInputError(f"{source}: sample {k}: time must increase strictly ({t[k]!r} after {t[k - 1]!r})")
        p = as_vectors(p, "p", 3)
        th = as_vectors(rotvec, "rotvec", 3)
        if p.shape != (t.size, 3) or th.shape != (t.size, 3):
            raise DimensionError(f"{source}: p and rotvec must have shape ({t.size}, 3); got {p.shape}, {th.shape}")
        th = so3.unwrap_rotvec(th)
        data = {"sp": CubicSpline(t, p, axis=0), "st": CubicSpline(t, th, axis=0)}
        return cls("samples", float(t[0]), float(t[-1]), str(source), data)

    @classmethod
    def from_csv(cls, path):
        """Read a base motion from a CSV with the columns ``t, x, y, z, rx, ry, rz`` (header row, any order).

        The pose of {A} in {W}: O_A (m) and the rotation vector of ᵂR_A (rad); the file rules (comments, finite
        numbers, increasing time, one-line errors naming the file, the line and the column) are those of
        `dynamics.load_trajectory_csv`.  The twist and acceleration come from the splines of `from_samples`,
        so twist or acceleration columns are refused rather than ignored.

        Returns
        -------
        BaseMotion
        """
        from .trajectory import ACCEL_COLUMNS, TWIST_COLUMNS, TrajectoryError, load_trajectory_csv

        traj = load_trajectory_csv(path)  # validates the file; its header is checked below
        header = []
        for line in Path(path).read_text(encoding="utf-8-sig").splitlines():
            if line.strip() and not line.lstrip().startswith("#"):
                header = [h.strip() for h in line.split(",")]
                break
        extra = [h for h in header if h in TWIST_COLUMNS + ACCEL_COLUMNS]
        if extra:
            raise TrajectoryError(f"{path}: column {extra[0]!r}: a base-motion file has the pose columns only "
                                  "(t, x, y, z, rx, ry, rz); its twist and acceleration are the spline's derivatives")
        return cls.from_samples(traj.t, traj.p, so3.log(traj.R), source=str(path))

    # ------------------------------------------------------------------ evaluation
    def at(self, t) -> BaseState:
        """The base's pose, twist and twist derivative at ``t`` (s; a number or a 1-D array).

        Raises
        ------
        InvalidInputError
            ``t`` outside [t_min, t_max] of a sampled motion, or not finite.
        """
        tt = _scalar_times(t)
        if self.kind == "samples" and (np.any(tt < self.t_min) or np.any(tt > self.t_max)):
            raise InvalidInputError(f"t must lie in [{self.t_min:g}, {self.t_max:g}] s (the samples of "
                                    f"{self.source}); got {tt.min():g}..{tt.max():g}")
        d = self._data
        if self.kind == "multisine":
            arg = tt[..., None] * d["w"] + d["ph"]
            x, xd = d["A"] * np.sin(arg), d["A"] * d["w"] * np.cos(arg)
            xdd = -d["A"] * d["w"] ** 2 * np.sin(arg)
            p, v, a = d["pc"] + x[..., :3], xd[..., :3], xdd[..., :3]
            th, thd, thdd = x[..., 3:], xd[..., 3:], xdd[..., 3:]
            R = so3.exp(th) @ d["Rc"]
        else:
            sp, st = d["sp"], d["st"]
            p, v, a = sp(tt), sp(tt, 1), sp(tt, 2)
            th, thd, thdd = st(tt), st(tt, 1), st(tt, 2)
            R = so3.exp(th)
        w, wd = so3.angular_motion(th, thd, thdd)
        t_out = float(tt) if tt.ndim == 0 else tt
        return BaseState(t_out, p, R, np.concatenate([v, w], axis=-1), np.concatenate([a, wd], axis=-1))

    def kernel_table(self, t0, dt, n_steps) -> BaseTable:
        """The base at t₀ + k dt/2, k = 0 … 2 n_steps (every RKMK4 stage time of a fixed-step loop), C-contiguous."""
        if not (np.isfinite(dt) and dt > 0):
            raise InvalidInputError(f"dt must be a finite time step > 0 (s); got {dt!r}")
        n = int(n_steps)
        if n < 1:
            raise InvalidInputError(f"n_steps must be ≥ 1; got {n_steps!r}")
        s = self.at(float(t0) + 0.5 * float(dt) * np.arange(2 * n + 1))
        c = np.ascontiguousarray
        return BaseTable(float(t0), 0.5 * float(dt), c(s.R), c(s.V), c(s.A))


# ---------------------------------------------------------------------------------------------- dynamics
def _stewart(robot):
    from ..mechanism.registry import as_mechanism

    mech = as_mechanism(robot)
    if mech.architecture != "stewart-gough":
        raise InvalidInputError(f"the moving-base dynamics are written for the Stewart-Gough platform (issue 17 "
                                f"starts there); got the {mech.architecture}")
    if not mech.has_dynamics:
        raise InvalidInputError("the robot has no inertial data: the moving-base dynamics need [inertia] (§5)")
    return mech


def _base_arrays(base):
    if not isinstance(base, BaseState):
        raise InvalidInputError(f"base must be a BaseState (BaseMotion.at(t) or BaseState.at_rest()); "
                                f"got {type(base).__name__}")
    RA = as_rotations(base.R, "base.R")
    VA = as_vectors(base.V, "base.V", 6)
    AA = as_vectors(base.A, "base.A", 6)
    if RA.shape != (3, 3) or VA.shape != (6,) or AA.shape != (6,):
        raise DimensionError(f"base must be one state: R (3, 3), V (6,), A (6,); got {RA.shape}, {VA.shape}, "
                             f"{AA.shape} (evaluate BaseMotion.at at one time)")
    c = np.ascontiguousarray
    return c(RA), c(VA), c(AA)


def _relative_state(p, R, V):
    p = as_vectors(p, "p", 3)
    R = as_rotations(R, "R")
    V = as_vectors(V, "V", 6)
    if p.shape != (3,) or R.shape != (3, 3) or V.shape != (6,):
        raise DimensionError(f"p, R, V must have shapes (3,), (3, 3), (6,); got {p.shape}, {R.shape}, {V.shape}")
    c = np.ascontiguousarray
    return c(p), c(R), c(V)


def moving_base_dynamics(robot, base, p, R, V):
    """M and h of M V̇ + h = Jᵀ τ + F on a moving base (module docstring).

    Parameters
    ----------
    robot : ParallelRobot or its Mechanism
        A Stewart-Gough platform with inertial data; its ``gravity`` is the world's (in {W}).
    base : BaseState
        The base's pose, twist and twist derivative in {W} at this instant (`BaseMotion.at`).
    p : array_like (3,)
        O_B in {A}, m.
    R : array_like (3, 3)
        ᴬR_B.
    V : array_like (6,)
        Relative twist [v; ω] in {A} (v of O_B, ω spatial in {A}), m/s and rad/s.

    Returns
    -------
    M : ndarray (6, 6)
        The fixed-base mass matrix M(X) (kg, kg·m, kg·m²).
    h : ndarray (6,)
        Velocity, gravity, friction and base terms (N, N·m), in {A}, moments about O_B.

    References
    ----------
    Taghirad §5.3a-b (eqs. 66-101), §5.4; errata C5-C6, C-14.
    """
    from ._moving_base_kernels import sg_moving_base_dynamics

    mech = _stewart(robot)
    RA, VA, AA = _base_arrays(base)
    p, R, V = _relative_state(p, R, V)
    M = np.empty((6, 6))
    h = np.empty(6)
    sg_moving_base_dynamics(mech.kernel_description(), RA, VA, AA, p, R, V, M, h)
    return M, h


def moving_base_inverse_dynamics(robot, base, p, R, V, V_dot, F=None):
    """Actuator forces τ = J⁻ᵀ (M V̇ + h − F) of a relative motion on a moving base (module docstring).

    Parameters
    ----------
    robot, base, p, R, V
        As `moving_base_dynamics`.
    V_dot : array_like (6,)
        Relative twist derivative [a_p; ω̇] in {A} (the derivative of V's {A} coordinates), m/s², rad/s².
    F : array_like (6,), optional
        Wrench [f; n] applied on the platform (n about O_B), in {A}, N and N·m; default 0.

    Returns
    -------
    tau : ndarray (6,)
        Leg forces, N (> 0 extends the leg), friction compensation c l̇ included.

    References
    ----------
    Taghirad §5.3b, eq. (101) (corrected); errata C-10.

    Examples
    --------
    Holding the default hexapod at home on a base that accelerates upwards at g: the legs carry twice the
    weight they carry on a fixed base (274.15 N each, `newton_euler_inverse_dynamics`):

    >>> import numpy as np
    >>> from parallel_robots import default_hexapod
    >>> r = default_hexapod()
    >>> up = BaseState(0.0, np.zeros(3), np.eye(3), np.zeros(6), np.array([0.0, 0.0, 9.81, 0.0, 0.0, 0.0]))
    >>> moving_base_inverse_dynamics(r, up, r.home_position, r.home_rotation, np.zeros(6), np.zeros(6)).round(1)
    array([548.3, 548.3, 548.3, 548.3, 548.3, 548.3])
    """
    M, h = moving_base_dynamics(robot, base, p, R, V)
    Vd = as_vectors(V_dot, "V_dot", 6)
    Fe = np.zeros(6) if F is None else as_vectors(F, "F", 6)
    if Vd.shape != (6,) or Fe.shape != (6,):
        raise DimensionError(f"V_dot and F must have shape (6,); got {Vd.shape}, {Fe.shape}")
    Jx, _ = _stewart(robot).jacobians_at(*_relative_state(p, R, V)[:2])  # J_q = I (Stewart-Gough)
    return np.linalg.solve(Jx.T, M @ Vd + h - Fe)


def _vec(x, name, n):
    v = as_vectors(x, name, n)
    if v.shape != (n,):
        raise DimensionError(f"{name} must have shape ({n},); got shape {v.shape}")
    return v


def platform_in_world(base, p, R, V=None, V_dot=None):
    """The platform's pose, twist and twist derivative in {W} from the relative ones (Coriolis' theorem).

    Parameters
    ----------
    base : BaseState
        One base state.
    p, R : array_like (3,), (3, 3)
        The relative pose of {B} in {A}: O_B in {A} (m) and ᴬR_B.
    V : array_like (6,), optional
        The relative twist [v; ω] in {A}.
    V_dot : array_like (6,), optional
        Its derivative (of the {A} coordinates); needs V.

    Returns
    -------
    p_W : ndarray (3,)
        p_A + R_A p.
    R_W : ndarray (3, 3)
        R_A R.
    V_W : ndarray (6,)
        Only if V is given: ṗ_W = ṗ_A + ω_A × r + R_A v (r = R_A p) and ω_W = ω_A + R_A ω (spatial, in {W}).
    A_W : ndarray (6,)
        Only if V_dot is given: p̈_W = p̈_A + ω̇_A × r + ω_A × (ω_A × r) + 2 ω_A × R_A v + R_A a and
        ω̇_W = ω̇_A + ω_A × R_A ω + R_A ω̇.

    References
    ----------
    Taghirad §4.2 (angular velocity), §5.2a (acceleration of a point of a moving body); errata C-5.
    """
    RA, VA, AA = _base_arrays(base)
    pA = _vec(base.p, "base.p", 3)
    pr = _vec(p, "p", 3)
    Rr = as_rotations(R, "R")
    r = RA @ pr
    pW, RW = pA + r, RA @ Rr
    if V is None:
        if V_dot is not None:
            raise InvalidInputError("V_dot needs V (the relative twist)")
        return pW, RW
    Vr = _vec(V, "V", 6)
    wA, vr, wr = VA[3:], RA @ Vr[:3], RA @ Vr[3:]
    VW = np.concatenate([VA[:3] + np.cross(wA, r) + vr, wA + wr])
    if V_dot is None:
        return pW, RW, VW
    Ar = _vec(V_dot, "V_dot", 6)
    aW = AA[:3] + np.cross(AA[3:], r) + np.cross(wA, np.cross(wA, r)) + 2 * np.cross(wA, vr) + RA @ Ar[:3]
    return pW, RW, VW, np.concatenate([aW, AA[3:] + np.cross(wA, wr) + RA @ Ar[3:]])


def relative_motion(base, p_W, R_W, V_W=None, A_W=None):
    """The platform's motion relative to the base from its motion in {W} (the inverse of `platform_in_world`).

    The reference of a platform kept still in the world while the base moves (ship-motion compensation): its
    relative pose, twist and twist derivative, the inputs of the relative dynamics and of the motion laws.

    Parameters
    ----------
    base : BaseState
        One base state.
    p_W, R_W : array_like (3,), (3, 3)
        O_B in {W} (m) and ᵂR_B.
    V_W : array_like (6,), optional
        The world twist [ṗ_W; ω_W] (ω_W spatial).
    A_W : array_like (6,), optional
        Its derivative; needs V_W.

    Returns
    -------
    p, R : ndarray (3,), (3, 3)
        R_Aᵀ (p_W − p_A), R_Aᵀ R_W.
    V : ndarray (6,)
        Only with V_W: v = R_Aᵀ (ṗ_W − ṗ_A − ω_A × r), ω = R_Aᵀ (ω_W − ω_A), r = p_W − p_A.
    V_dot : ndarray (6,)
        Only with A_W: a = R_Aᵀ (p̈_W − p̈_A − ω̇_A × r − ω_A × (ω_A × r) − 2 ω_A × R_A v),
        ω̇ = R_Aᵀ (ω̇_W − ω̇_A − ω_A × R_A ω).

    References
    ----------
    Taghirad §4.2, §5.2a; errata C-5.
    """
    RA, VA, AA = _base_arrays(base)
    r = _vec(p_W, "p_W", 3) - _vec(base.p, "base.p", 3)
    RW = as_rotations(R_W, "R_W")
    p, R = RA.T @ r, RA.T @ RW
    if V_W is None:
        if A_W is not None:
            raise InvalidInputError("A_W needs V_W (the world twist)")
        return p, R
    VW = _vec(V_W, "V_W", 6)
    wA = VA[3:]
    vr, wr = VW[:3] - VA[:3] - np.cross(wA, r), VW[3:] - wA  # relative velocities, {W} coordinates
    V = np.concatenate([RA.T @ vr, RA.T @ wr])
    if A_W is None:
        return p, R, V
    AWv = _vec(A_W, "A_W", 6)
    a = AWv[:3] - AA[:3] - np.cross(AA[3:], r) - np.cross(wA, np.cross(wA, r)) - 2 * np.cross(wA, vr)
    return p, R, V, np.concatenate([RA.T @ a, RA.T @ (AWv[3:] - AA[3:] - np.cross(wA, wr))])
