"""Contact environments, the tool frame and wrench sensors (Taghirad §7.1-7.2, errata §7, C-12).

Records (immutable, validated once):

* `ToolFrame` — the tool point T and the tool (sensor) frame {T} on the platform, given in {B}.
* `PlaneEnvironment` — a stiff plane or wall: unilateral spring–damper with optional
  regularised Coulomb friction.
* `LinearEnvironment` — a general linear 6-DOF environment (K_e, C_e) at the tool point.
* `ExternalWrench` — a prescribed interaction wrench (an external agent pushing on the tool).
* `WrenchSensors` — the 6-axis F/T sensor at the tool (task space) and the leg load cells
  (joint space): noise and first-order bandwidth.

`environment_wrench` evaluates F_e for poses and twists (the same compiled kernel the closed
loop uses); `tool_pose` gives the tool point and frame.

**F_e is the wrench the robot applies to the environment** (errata C-12), expressed at the tool
point T: ``F_e = [f_e; n_e]`` with f_e in N and n_e the moment about T in N·m, both in {A}.  The
platform receives −F_e, i.e. the wrench ``[−f_e; −(n_e + r × f_e)]`` about O_B, r = R ᴮr_T.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._arrays import kernel_array
from .._validation import as_float_array, as_rotations, check_finite
from ..exceptions import DimensionError, InvalidInputError
from . import _force_kernels as FK

__all__ = ["ToolFrame", "PlaneEnvironment", "LinearEnvironment", "ExternalWrench", "WrenchSensors",
           "environment_wrench", "tool_pose"]


def _vec(x, name, n=3):
    a = np.array(as_float_array(x, name), dtype=float)
    if a.shape != (n,):
        raise DimensionError(f"{name} must have shape ({n},); got {a.shape}")
    check_finite(a, name)
    a.setflags(write=False)
    return a


def _mat(x, name, n=6):
    a = np.array(as_float_array(x, name), dtype=float)
    if a.ndim == 0:
        a = a * np.eye(n)
    elif a.shape == (n,):
        a = np.diag(a)
    if a.shape != (n, n):
        raise DimensionError(f"{name} must be a number, {n} numbers or a {n}×{n} matrix; got shape {a.shape}")
    check_finite(a, name)
    a.setflags(write=False)
    return a


def _nonneg(x, name):
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a number >= 0; got {x!r}") from None
    if not (np.isfinite(v) and v >= 0):
        raise InvalidInputError(f"{name} must be a finite number >= 0; got {x!r}")
    return v


@dataclass(frozen=True)
class ToolFrame:
    """Tool point T and tool frame {T} fixed to the platform (vendors' "tool centre point").

    Parameters
    ----------
    r_B : array_like, shape (3,)
        Position of T relative to O_B, in {B}, m.
    R_BT : array_like, shape (3, 3), optional
        Orientation of {T} in {B} (the F/T sensor's axes); default identity.

    References
    ----------
    Taghirad §7.1 (wrench sensors at the moving platform); errata C-3, C-12.
    """

    r_B: np.ndarray = field(default_factory=lambda: np.zeros(3))
    R_BT: np.ndarray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self):
        object.__setattr__(self, "r_B", _vec(self.r_B, "r_B"))
        R = np.array(as_rotations(self.R_BT, "R_BT"), dtype=float)
        if R.shape != (3, 3):
            raise DimensionError(f"R_BT must have shape (3, 3); got {R.shape}")
        R.setflags(write=False)
        object.__setattr__(self, "R_BT", R)


@dataclass(frozen=True)
class PlaneEnvironment:
    """A stiff plane (wall, table): unilateral spring–damper with regularised Coulomb friction.

    Parameters
    ----------
    point : array_like, shape (3,)
        A point of the undeformed surface, {A}, m.
    normal : array_like, shape (3,)
        Outward normal (from the environment towards free space), {A}; normalised here.
    stiffness : float
        k_e, N/m (> 0).
    damping : float
        c_e, N·s/m (>= 0).
    friction : float
        Coulomb coefficient μ (>= 0).
    slip_velocity : float
        v_s of the regularisation tanh(‖v_t‖/v_s), m/s (> 0).  The friction force then has a
        finite slope μ f_n / v_s at zero slip, so the dynamics stay Lipschitz (well-posed); the
        explicit coupling needs dt ≲ m v_s/(μ f_n).

    Notes
    -----
    Penetration δ = −n̂·(x_T − x_e); in contact (δ > 0) the normal force the robot applies is
    f_n = max(0, k_e δ − c_e n̂·v_T) (the damper never pulls), and
    F_e = [−f_n n̂ + μ f_n tanh(‖v_t‖/v_s) v_t/‖v_t‖; 0] at T, v_t the tangential tool velocity.

    References
    ----------
    Taghirad §7.1, §7.5a (a stiff environment as a capacitive impedance); errata 7.3 (wall model), C-12.
    """

    point: np.ndarray
    normal: np.ndarray
    stiffness: float
    damping: float = 0.0
    friction: float = 0.0
    slip_velocity: float = 1e-3

    def __post_init__(self):
        object.__setattr__(self, "point", _vec(self.point, "point"))
        nrm = np.array(_vec(self.normal, "normal"))
        ln = np.linalg.norm(nrm)
        if not ln > 1e-12:
            raise InvalidInputError(f"normal must be a non-zero vector; got {self.normal!r}")
        nrm = nrm / ln
        nrm.setflags(write=False)
        object.__setattr__(self, "normal", nrm)
        k = _nonneg(self.stiffness, "stiffness")
        if k == 0:
            raise InvalidInputError("stiffness must be > 0")
        object.__setattr__(self, "stiffness", k)
        object.__setattr__(self, "damping", _nonneg(self.damping, "damping"))
        object.__setattr__(self, "friction", _nonneg(self.friction, "friction"))
        vs = _nonneg(self.slip_velocity, "slip_velocity")
        if vs == 0:
            raise InvalidInputError("slip_velocity must be > 0 (the friction regularisation)")
        object.__setattr__(self, "slip_velocity", vs)

    def _pack(self):
        return (FK.ENV_PLANE, np.concatenate([self.normal, self.point,
                                              [self.stiffness, self.damping, self.friction, self.slip_velocity]]),
                np.zeros((6, 6)), np.zeros((6, 6)))


@dataclass(frozen=True)
class LinearEnvironment:
    """General linear 6-DOF environment at the tool point: F_e = K_e Δx_T + C_e V_T.

    Parameters
    ----------
    K_e : float, (6,) or (6, 6)
        Stiffness, [N/m, N/rad] blocks, acting on Δx_T = [x_T − x_e; log(R_AT R_eᵀ)^∨].
    C_e : float, (6,) or (6, 6)
        Damping on the tool twist V_T = [v + ω × r; ω].
    p_e : array_like, shape (3,)
        Rest position of the tool point, {A}, m.
    R_e : array_like, shape (3, 3), optional
        Rest orientation of {T} in {A}; default identity.

    References
    ----------
    Taghirad §7.5a (environment impedance); errata 7.3 (F_e = K_e(x − x_e)), C-12.
    """

    K_e: np.ndarray
    C_e: np.ndarray
    p_e: np.ndarray
    R_e: np.ndarray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self):
        object.__setattr__(self, "K_e", _mat(self.K_e, "K_e"))
        object.__setattr__(self, "C_e", _mat(self.C_e, "C_e"))
        object.__setattr__(self, "p_e", _vec(self.p_e, "p_e"))
        R = np.array(as_rotations(self.R_e, "R_e"), dtype=float)
        R.setflags(write=False)
        object.__setattr__(self, "R_e", R)

    def _pack(self):
        envp = np.zeros(12)
        envp[:3] = self.p_e
        envp[3:12] = self.R_e.ravel()
        return FK.ENV_LINEAR, envp, kernel_array(self.K_e), kernel_array(self.C_e)


@dataclass(frozen=True)
class ExternalWrench:
    """A prescribed interaction wrench F_e(t) at the tool (steps): an agent pushing on the tool.

    F_e is the wrench the *robot* applies to the agent (C-12); the robot is pushed by −F_e.

    Parameters
    ----------
    wrench : array_like, shape (6,)
        F_e while active, [N; N·m] at T, {A}.
    t_on : float
        Start time, s.
    t_off : float
        End time, s (default: never).

    References
    ----------
    Taghirad §7.5c (the interacting wrench F_e); errata 7.6, C-12.
    """

    wrench: np.ndarray
    t_on: float = 0.0
    t_off: float = np.inf

    def __post_init__(self):
        object.__setattr__(self, "wrench", _vec(self.wrench, "wrench", 6))
        object.__setattr__(self, "t_on", float(self.t_on))
        object.__setattr__(self, "t_off", float(self.t_off))
        if not self.t_off > self.t_on:
            raise InvalidInputError(f"t_off ({self.t_off}) must be after t_on ({self.t_on})")

    def samples(self, t):
        """F_e at the times ``t`` (K,) → (K, 6)."""
        on = (t >= self.t_on - 1e-12) & (t < self.t_off - 1e-12)
        return np.where(on[:, None], self.wrench[None, :], 0.0)

    def _pack(self):
        return FK.ENV_WRENCH, np.zeros(12), np.zeros((6, 6)), np.zeros((6, 6))


@dataclass(frozen=True)
class WrenchSensors:
    """Noise and bandwidth of the F/T sensor (task space) and of the leg load cells (joint space).

    Parameters
    ----------
    ft_noise : float or (6,)
        Standard deviation of the F/T reading, [N; N·m] per axis of {T}.
    ft_bandwidth : float
        First-order bandwidth of the F/T sensor, rad/s (``inf``: unfiltered).
    load_cell_noise : float
        Standard deviation of each leg force reading, N.
    load_cell_bandwidth : float
        rad/s (``inf``: unfiltered).
    seed : int
        Seed of the noise sequences.
    ft_sign : {1, -1}
        Reading convention of the F/T sensor: +1 reports F_e, the wrench the robot applies to the
        environment (errata C-12, what the controllers expect); −1 reports the wrench applied to the
        robot (the book text's wording of §7.5c) — a mis-configured sensor, for sign tests.

    References
    ----------
    Taghirad §7.2 (wrench measurement in task space or by the actuators' embedded force sensors);
    errata 7.1 (F = Jᵀτ_m quasi-static).
    """

    ft_noise: float = 0.0
    ft_bandwidth: float = np.inf
    load_cell_noise: float = 0.0
    load_cell_bandwidth: float = np.inf
    seed: int = 0
    ft_sign: int = 1

    def __post_init__(self):
        if self.ft_sign not in (1, -1):
            raise InvalidInputError(f"ft_sign must be 1 or -1; got {self.ft_sign!r}")
        fn = np.broadcast_to(np.asarray(self.ft_noise, float), (6,)).copy()
        if not np.all(np.isfinite(fn)) or np.any(fn < 0):
            raise InvalidInputError(f"ft_noise must be >= 0; got {self.ft_noise!r}")
        fn.setflags(write=False)
        object.__setattr__(self, "ft_noise", fn)
        object.__setattr__(self, "load_cell_noise", _nonneg(self.load_cell_noise, "load_cell_noise"))
        for k in ("ft_bandwidth", "load_cell_bandwidth"):
            v = float(getattr(self, k))
            if not v > 0:
                raise InvalidInputError(f"{k} must be > 0 rad/s (inf = unfiltered); got {v!r}")
            object.__setattr__(self, k, v)


def _as_env(env):
    if env is None:
        return FK.ENV_NONE, np.zeros(12), np.zeros((6, 6)), np.zeros((6, 6))
    if not isinstance(env, (PlaneEnvironment, LinearEnvironment, ExternalWrench)):
        raise InvalidInputError("environment must be a PlaneEnvironment, LinearEnvironment, ExternalWrench or None; "
                                f"got {type(env).__name__}")
    return env._pack()


def tool_pose(tool, p, R, V=None):
    """Tool point x_T = p + R ᴮr_T, tool frame R_AT = R R_BT and tool twist V_T = [v + ω × r; ω].

    Parameters
    ----------
    tool : ToolFrame
    p : array_like, shape (3,)
        Position of O_B in {A}, m.
    R : array_like, shape (3, 3)
        ᴬR_B.
    V : array_like, shape (6,), optional
        Twist [v; ω] of O_B, {A}; default zero.

    Returns
    -------
    x_T : ndarray (3,)
    R_AT : ndarray (3, 3)
    V_T : ndarray (6,)

    References
    ----------
    Taghirad §4.2b (velocity of a point of a rigid body); errata C-3, C-5.
    """
    if not isinstance(tool, ToolFrame):
        raise InvalidInputError(f"tool must be a ToolFrame; got {type(tool).__name__}")
    p = _vec(p, "p")
    R = kernel_array(as_rotations(R, "R"), dtype=float).reshape(3, 3)
    V = np.zeros(6) if V is None else _vec(V, "V", 6)
    xT, RT, VT = np.empty(3), np.empty((3, 3)), np.empty(6)
    FK.tool_state(kernel_array(p), R, kernel_array(V), kernel_array(tool.r_B),
                  kernel_array(tool.R_BT), xT, RT, VT)
    return xT, RT, VT


def environment_wrench(env, tool, p, R, V=None, *, at="tool"):
    """Interaction wrench F_e the robot applies to the environment at a platform state.

    Parameters
    ----------
    env : PlaneEnvironment or LinearEnvironment
    tool : ToolFrame
    p : array_like, shape (3,)
        O_B in {A}, m.
    R : array_like, shape (3, 3)
        ᴬR_B.
    V : array_like, shape (6,), optional
        Platform twist [v; ω], {A}.
    at : {"tool", "origin"}
        Express the moment about the tool point T (default) or about O_B.

    Returns
    -------
    F_e : ndarray (6,)
        [f; n] in N, N·m, components in {A}.

    References
    ----------
    Taghirad §7.1; errata 7.3 (wall F_e = K_e(x − x_e)), C-12 (F_e = wrench the robot applies).

    Examples
    --------
    >>> import numpy as np
    >>> wall = PlaneEnvironment(point=[0, 0, 1.1], normal=[0, 0, -1], stiffness=2e4)
    >>> round(float(environment_wrench(wall, ToolFrame([0, 0, 0.105]), [0, 0, 1.0], np.eye(3))[2]), 6)  # k_e·5 mm
    100.0
    """
    if isinstance(env, ExternalWrench):
        raise InvalidInputError("environment_wrench: an ExternalWrench is a function of time, not of the state; "
                                "use env.samples(t)")
    kind, envp, Ke, Ce = _as_env(env)
    xT, RT, VT = tool_pose(tool, p, R, V)
    Fe = np.empty(6)
    FK.env_wrench(kind, envp, Ke, Ce, np.zeros(6), xT, RT, VT, Fe)
    if at == "origin":
        out = np.empty(6)
        FK.wrench_tool_to_origin(kernel_array(as_rotations(R, "R"), dtype=float).reshape(3, 3),
                                 kernel_array(tool.r_B), Fe, out)
        return out
    if at != "tool":
        raise InvalidInputError(f"at must be 'tool' or 'origin'; got {at!r}")
    return Fe
