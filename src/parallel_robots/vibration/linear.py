"""Linear model of the platform on flexible struts about a static pose, on the mechanism protocol (issue 17).

Every family of the protocol gives, at an embedded pose (p, R), the Jacobians of J_x Ẋ = J_q q̇ (Taghirad §4.3,
eq. 25) and the task-space dynamics M(X) V̇ + h(X, V) = J_xᵀ J_q⁻ᵀ τ + F (§5).  With flexible struts
(`flexibility`) the actuated joints carry the strut forces f instead of the rigid actuators' τ:

    M(X) V̇ + h(X, V) = Jᵀ(X) f + F,        J = J_q⁻¹ J_x  (q̇ = J V),     Jᵀ f = J_xᵀ J_q⁻ᵀ f.

**The static pose.**  At the pose X₀ the struts carry the preload f₀ that holds the platform against gravity,
Jᵀ(X₀) f₀ = G(X₀) with G(X) = h(X, 0) (the rest lengths of the springs, or an actuator bias, are set so);
f₀ = J_qᵀ J_x⁻ᵀ G is the rigid model's static actuator effort (§4.7, eq. 35).

**The linearisation.**  The pose deviation x (m,) is the pose-space part of [δp; δθ], with p = p₀ + δp and
R = exp([δθ]×) R₀ (δθ a rotation vector in {A}, the spatial angular velocity's coordinates, so ẋ = V to first
order).  To first order in x and V (the velocity terms C(X, V) V of h are quadratic in V and vanish at V = 0):

    M₀ ẍ + K_g x = Jᵀ δf + F,      δq = J x,      δf = the strut forces of `flexibility` about f₀,

    K_g = −∂/∂x [Jᵀ(X) f₀ − G(X)] at x = 0,

the loaded (geometric) stiffness of §4.8 (errata 4.8: K = Jᵀ𝒦J − Σ τᵢ Gᵢ) plus the gravity stiffness.  With
k_s = inf the struts add Jᵀ diag(k) J and Jᵀ diag(c) J; the total static stiffness is K = Jᵀ𝒦J + K_g with
𝒦 = diag(k k_s/(k + k_s)) (eq. 45 with the loaded term).

**Where each term comes from.**  M₀ = M(X₀) is the protocol's dynamics kernel at V = 0 (`Mechanism.dynamics_at`).
K_g: for the Stewart-Gough platform the loaded term −Σ f₀ᵢ Gᵢ is the closed form of `stiffness.stiffness_matrix`
(§4.8, errata 4.8) and only the gravity term −∂G/∂x is a central finite difference of the protocol's G; for the
other families (no closed form on the protocol) the whole of K_g is a central finite difference of the
protocol's static balance Jᵀ(X) f₀ − G(X) (steps 1e-6 L_c m and 1e-6 rad; on the Stewart-Gough platform the
two routes agree to ~5e-11 of max |K_g|).  K_g is symmetric at a static equilibrium (it is the Hessian of a
potential); the small finite-difference asymmetry is reported (`LinearModel.asymmetry`) and K_g is
symmetrised.

**A moving base** (``linearize(..., base=True)``, the Stewart-Gough platform; `dynamics.moving_base`).  At rest
the base frame {A} is the world {W}; the base then makes a small rigid motion, described *at the platform's static
origin* p₀ (so that a platform carried rigidly has the world pose deviation x_w = x_b):

    x_b = [δp; δθ] (m, rad, in {W}): δθ the base's rotation vector, δp the displacement of its point at p₀
    (O_A moves by δp − δθ × p₀);          a_b = ẍ_b = [ä at p₀; α] (m/s², rad/s²).

The relative motion x (the pose of {B} in {A}) obeys, to first order (the base velocity enters only through
quadratic Coriolis and centrifugal terms, and a uniform base velocity not at all),

    M₀ ẍ + K_g x = Jᵀ δf + F − H_a a_b − H_θ x_b,

with H_a = ∂h/∂a_b (the inertia the base's acceleration drags: the moving-base h is affine in the base's
acceleration, so its columns are exact differences of `dynamics.moving_base`'s kernel; H_a = M₀ for massless legs)
and H_θ = ∂h/∂x_b = −(∂h/∂a₀) [g]× on δθ (gravity turning in {A}: g_A = exp(−[δθ]×) g, and h depends on g_A − a₀).
The state stays [x; ẋ; u]; the inputs ``xb[j]`` and ``ab[j]`` enter the velocity rows and the world-frame outputs
``xw[j]`` = x + x_b (D = I from x_b).  A physical base motion drives both inputs, ab = d²xb/dt²: that is a proper
state space with the base's displacement *and* acceleration as inputs (the choice of this module: no state of the
base, exact, and the acceleration is what the dynamics feel).  `response.frf` ties them (H_xb − ω² H_ab) whenever
``xb`` is asked without ``ab``: the transmissibility x_w ← x_b of `response.transmissibility`.

References
----------
Taghirad §4.3 (eq. 25), §4.7 (eq. 35), §4.8 (eqs. 40-45, errata 4.8), §5 (the task-space dynamics); Preumont,
*Vibration Control of Active Structures* (the second-order structural model M ẍ + C ẋ + K x = B f).
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from ..exceptions import InvalidInputError, SingularityError
from ..mechanism.registry import as_mechanism
from .flexibility import StrutFlexibility

__all__ = ["LinearModel", "linearize", "base_terms", "require_control", "CONTROL_HINT"]

CONTROL_HINT = "pip install 'parallel-robots[control]'"

#: Relative finite-difference step of K_g (of L_c for translations, rad for rotations).
FD_STEP = 1e-6


def require_control():
    """The python-control module (imported here, on first use); `MissingDependencyError` if it is not installed."""
    try:
        import control
    except ImportError:
        from ..exceptions import MissingDependencyError

        raise MissingDependencyError(f"this needs python-control (the control extra): {CONTROL_HINT}") from None
    return control


def _embed(space, p0, R0, x):
    from ..spatial import so3

    d6 = space.twist_to_spatial(x)
    return p0 + d6[:3], so3.exp(d6[3:]) @ R0


def _jacobian(mech, p, R):
    JJ = mech.jacobians_at(p, R)
    if JJ is None:
        raise InvalidInputError(f"the {mech.architecture} cannot reach this pose (a limb does not close)")
    Jx, Jq = JJ
    try:
        return np.linalg.solve(Jq, Jx)
    except np.linalg.LinAlgError:
        raise SingularityError("J_q is singular at this pose (an inverse-kinematic singularity, §4.6)") from None


def _gravity(mech, p, R):
    MH = mech.dynamics_at(p, R, np.zeros(mech.m))
    if MH is None:
        raise InvalidInputError(f"the {mech.architecture} cannot reach this pose (a limb does not close)")
    return MH


def balance_stiffness_fd(mech, p0, R0, f0, *, gravity_only=False) -> np.ndarray:
    """−∂/∂x [Jᵀ(X) f₀ − G(X)] (m, m) by central differences of the protocol's kernels (module docstring).

    ``gravity_only``: just ∂G/∂x (the gravity part, used with the Stewart-Gough closed-form loaded term).
    """
    m = mech.m
    L = float(mech.length_scale)
    space = mech.pose_space
    out = np.empty((m, m))
    for j in range(m):
        h = FD_STEP * (L if space.indices[j] < 3 else 1.0)
        w = []
        for sgn in (1.0, -1.0):
            e = np.zeros(m)
            e[j] = sgn * h
            p, R = _embed(space, p0, R0, e)
            G = _gravity(mech, p, R)[1]
            w.append(-G if gravity_only else _jacobian(mech, p, R).T @ f0 - G)
        out[:, j] = -(w[0] - w[1]) / (2 * h)
    return out


class LinearModel:
    """The platform on its flexible struts, linearised about a static pose (module docstring).

    Attributes
    ----------
    mech : Mechanism
    p, R : ndarray (3,), (3, 3)
        The static pose, embedded: O_B in {A} (m) and ᴬR_B.
    flexibility : StrutFlexibility
    M : ndarray (m, m)
        M(X₀), the protocol's task-space mass matrix (kg, kg·m, kg·m²).
    J : ndarray (n, m)
        J = J_q⁻¹ J_x at X₀ (δq = J x).
    f0 : ndarray (n,)
        Strut preload that balances gravity at X₀ (N or N·m; > 0 pushes).
    K_geometric : ndarray (m, m)
        K_g (loaded + gravity stiffness), symmetrised.
    K_struts : ndarray (m, m)
        Jᵀ 𝒦 J with 𝒦 = diag(k k_s/(k + k_s)) (static strut stiffness, eq. 45).
    K : ndarray (m, m)
        The static stiffness K_struts + K_geometric: a static wrench F gives x = K⁻¹ F.
    asymmetry : float
        ‖K_g − K_gᵀ‖ / ‖K‖ before symmetrisation (finite-difference noise; ~1e-9).
    H_base_acc, H_base_tilt : ndarray (m, 6) or None
        With ``base=True``: H_a = ∂h/∂a_b and H_θ = ∂h/∂x_b of the moving base (module docstring), else None.
    stiffness_source : str
        How K_g was obtained: ``"closed form (stiffness_matrix) + finite-difference gravity"`` or
        ``"finite differences of the static balance"``.
    """

    def __init__(self, mech, p, R, flexibility, M, J, f0, K_geometric, asymmetry, stiffness_source, base=None):
        self.mech = mech
        self.p = p
        self.R = R
        self.flexibility = flexibility
        self.M = M
        self.J = J
        self.f0 = f0
        self.K_geometric = K_geometric
        self.K_struts = J.T @ (flexibility.static_stiffness[:, None] * J)
        self.K = self.K_struts + K_geometric
        self.asymmetry = asymmetry
        self.stiffness_source = stiffness_source
        self.H_base_acc, self.H_base_tilt = (None, None) if base is None else base

    @property
    def has_base(self) -> bool:
        """Whether the model has the base-motion inputs ``xb``, ``ab`` and the world-frame outputs ``xw``."""
        return self.H_base_acc is not None

    @property
    def m(self) -> int:
        return self.mech.m

    @property
    def n(self) -> int:
        return self.mech.n_actuators

    @property
    def coordinates(self) -> tuple:
        """Names of the pose components of x: ``("x", "y", "z", "rx", "ry", "rz")`` restricted to the pose space."""
        names = ("x", "y", "z", "rx", "ry", "rz")
        return tuple(names[i] for i in self.mech.pose_space.indices)

    @property
    def internal(self) -> np.ndarray:
        """Indices of the struts with an internal state u (finite k_s and c > 0)."""
        f = self.flexibility
        return np.flatnonzero(np.isfinite(f.k_s) & (f.c > 0))

    # ------------------------------------------------------------------ the state-space matrices
    @cached_property
    def matrices(self):
        """(A, B, C, D) of the state space (see `state_space`), as numpy arrays."""
        f, J, m, n = self.flexibility, self.J, self.m, self.n
        iu = self.internal
        nu = iu.size
        ns = 2 * m + nu
        # strut force f = Fx x + Fv v + Fu u + Ft τ
        Fx = np.zeros((n, m))
        Fv = np.zeros((n, m))
        Fu = np.zeros((n, nu))
        Ft = np.zeros((n, n))
        # internal states: u̇ = Ux x + Uu u + Ut τ
        Ux = np.zeros((nu, m))
        Uu = np.zeros((nu, nu))
        Ut = np.zeros((nu, n))
        slot = {int(i): j for j, i in enumerate(iu)}
        for i in range(n):
            k, c, ks = f.k[i], f.c[i], f.k_s[i]
            if not np.isfinite(ks):
                Fx[i] = -k * J[i]
                Fv[i] = -c * J[i]
                Ft[i, i] = 1.0
            elif i in slot:
                j = slot[i]
                Fx[i] = -ks * J[i]
                Fu[i, j] = ks
                Ux[j] = ks / c * J[i]
                Uu[j, j] = -(k + ks) / c
                Ut[j, i] = 1.0 / c
            else:  # massless, undamped node: u = (τ + k_s δq)/(k + k_s)
                Fx[i] = -J[i] / (1.0 / k + 1.0 / ks)
                Ft[i, i] = 1.0 / (1.0 + k / ks)
        Minv = np.linalg.inv(self.M)
        A = np.zeros((ns, ns))
        A[:m, m:2 * m] = np.eye(m)
        A[m:2 * m, :m] = Minv @ (J.T @ Fx - self.K_geometric)
        A[m:2 * m, m:2 * m] = Minv @ J.T @ Fv
        A[m:2 * m, 2 * m:] = Minv @ J.T @ Fu
        A[2 * m:, :m] = Ux
        A[2 * m:, 2 * m:] = Uu
        B = np.zeros((ns, n + m))
        B[m:2 * m, :n] = Minv @ J.T @ Ft
        B[m:2 * m, n:] = Minv
        B[2 * m:, :n] = Ut
        # outputs: x (m), dq (n), fs (n), dqdot (n)
        C = np.zeros((m + 3 * n, ns))
        D = np.zeros((m + 3 * n, n + m))
        C[:m, :m] = np.eye(m)
        C[m:m + n, :m] = J
        C[m + n:m + 2 * n, :m] = Fx
        C[m + n:m + 2 * n, m:2 * m] = Fv
        C[m + n:m + 2 * n, 2 * m:] = Fu
        D[m + n:m + 2 * n, :n] = Ft
        C[m + 2 * n:, m:2 * m] = J
        if self.has_base:  # inputs xb, ab (6 each) into the velocity rows; outputs xw = x + xb
            B = np.hstack([B, np.zeros((ns, 12))])
            B[m:2 * m, n + m:n + m + 6] = -Minv @ self.H_base_tilt
            B[m:2 * m, n + m + 6:] = -Minv @ self.H_base_acc
            D = np.hstack([D, np.zeros((D.shape[0], 12))])
            Cw = np.zeros((m, ns))
            Cw[:, :m] = np.eye(m)
            Dw = np.zeros((m, n + m + 12))
            Dw[:, n + m:n + m + 6] = np.eye(m)
            C = np.vstack([C, Cw])
            D = np.vstack([D, Dw])
        return A, B, C, D

    @property
    def input_names(self) -> list:
        """``tau[i]`` (strut actuator forces, N or N·m) then ``F[j]`` (external wrench on the platform, pose-space
        components: N, N·m); with the base, ``xb[j]`` (base displacement at p₀, m, rad) and ``ab[j]`` (its
        acceleration, m/s², rad/s²), in {W}."""
        base = [f"xb[{j}]" for j in range(6)] + [f"ab[{j}]" for j in range(6)] if self.has_base else []
        return [f"tau[{i}]" for i in range(self.n)] + [f"F[{j}]" for j in range(self.m)] + base

    @property
    def output_names(self) -> list:
        """``x[j]`` (pose deviation in the base frame {A}, m or rad), ``dq[i]`` (strut elongation), ``fs[i]``
        (force sensor) and ``dqdot[i]`` (strut relative velocity); with the base, ``xw[j]`` (the platform's pose
        deviation in the world frame {W}, x + x_b)."""
        n, m = self.n, self.m
        return ([f"x[{j}]" for j in range(m)] + [f"dq[{i}]" for i in range(n)] + [f"fs[{i}]" for i in range(n)]
                + [f"dqdot[{i}]" for i in range(n)] + ([f"xw[{j}]" for j in range(m)] if self.has_base else []))

    @property
    def state_names(self) -> list:
        return ([f"pos[{j}]" for j in range(self.m)] + [f"vel[{j}]" for j in range(self.m)]
                + [f"u[{int(i)}]" for i in self.internal])

    @cached_property
    def sys(self):
        """The `control.StateSpace` of the model, with named signals for `control.interconnect`.

        States: ``pos[j]`` = x, ``vel[j]`` = ẋ (= V to first order), ``u[i]`` (the active part's elongation of
        the struts with a series sensor and a damper).  Inputs `input_names`, outputs `output_names`; the
        system is named ``"plant"``.
        """
        control = require_control()
        A, B, C, D = self.matrices
        return control.ss(A, B, C, D, inputs=self.input_names, outputs=self.output_names, states=self.state_names,
                          name="plant")

    def state_space(self):
        """`sys` (the `control.StateSpace`)."""
        return self.sys


def _preload(J, G):
    try:
        return np.linalg.solve(J.T, G)
    except np.linalg.LinAlgError:
        raise SingularityError("J_x is singular at this pose (a direct-kinematic singularity, §4.6): the struts "
                               "cannot hold the platform") from None


def base_terms(mech, p0, R0) -> tuple:
    """(H_a, H_θ) (6, 6) of a moving base at the static pose (module docstring), from `dynamics.moving_base`.

    h of the moving base is affine in the base's acceleration [a₀; α] (at V = 0 and Ω = 0), so the columns of
    ∂h/∂[a₀; α] are exact differences of the compiled kernel; a₀ = ä − α × p₀ moves the linear acceleration to
    p₀ (a_b's point), and H_θ = −(∂h/∂a₀) [g]× is the gravity that turns with the base.
    """
    from ..dynamics._moving_base_kernels import sg_moving_base_dynamics
    from ..spatial import so3

    if mech.architecture != "stewart-gough":
        raise InvalidInputError(f"base=True (the moving base) is written for the Stewart-Gough platform (issue 17 "
                                f"starts there); got the {mech.architecture}")
    desc = mech.kernel_description()
    I3, z6 = np.eye(3), np.zeros(6)
    p0 = np.ascontiguousarray(p0, dtype=float)
    R0 = np.ascontiguousarray(R0, dtype=float)
    M = np.empty((6, 6))

    def h_of(acc):
        h = np.empty(6)
        sg_moving_base_dynamics(desc, I3, z6, np.ascontiguousarray(acc, dtype=float), p0, R0, z6, M, h)
        return h

    h0 = h_of(z6)
    Hp = np.column_stack([h_of(e) - h0 for e in np.eye(6)])  # ∂h/∂[a₀; α]
    S = np.eye(6)
    S[:3, 3:] = so3.hat(p0)  # a₀ = ä(p₀) − α × p₀ = ä(p₀) + [p₀]× α
    Ha = Hp @ S
    Ht = np.zeros((6, 6))
    Ht[:, 3:] = -Hp[:, :3] @ so3.hat(np.asarray(mech.model.gravity, dtype=float))
    return Ha, Ht


def linearize(robot, flexibility=None, pose=None, *, stiffness=None, damping=0.0, series_stiffness=np.inf,
              geometric="auto", base=False) -> LinearModel:
    """Linearise the platform on its flexible struts about a static pose (module docstring).

    Parameters
    ----------
    robot : model of any registered family with dynamics, or Mechanism
    flexibility : StrutFlexibility, optional
        The struts; or give ``stiffness`` (and ``damping``, ``series_stiffness``) instead.
    pose : native pose, optional
        Of the robot's pose space (`mechanism.PoseSpace`); default home.
    stiffness, damping, series_stiffness : float or array_like (n,), keyword-only
        Build the `StrutFlexibility` from these (k > 0, c ≥ 0, k_s > 0 or inf).
    geometric : {"auto", "fd"}
        How K_g is computed: ``"auto"`` uses the Stewart-Gough closed-form loaded term where it exists,
        ``"fd"`` finite differences of the static balance for every family.
    base : bool, keyword-only
        Add the moving base's inputs ``xb[j]``, ``ab[j]`` and the world-frame outputs ``xw[j]`` (module
        docstring; the Stewart-Gough platform).

    Returns
    -------
    LinearModel
        Its ``sys`` is the `control.StateSpace` (python-control, imported on first use).

    Raises
    ------
    InvalidInputError
        No flexibility (the rigid model has no suspension modes), a model without dynamics, a pose the
        robot cannot reach, a bad argument.
    SingularityError
        J_q or J_x singular at the pose.
    """
    mech = as_mechanism(robot)
    if not mech.has_dynamics:
        raise InvalidInputError(f"the {mech.architecture} model has no inertial data: the linear model needs the "
                                "dynamics (§5); add an [inertia] table")
    if flexibility is None:
        if stiffness is None:
            raise InvalidInputError("no strut flexibility: the rigid model (k → inf) has no suspension modes; give "
                                    "flexibility=StrutFlexibility(...) or stiffness=..., or a [flexibility] table in "
                                    "the robot file")
        flexibility = StrutFlexibility(stiffness, damping, series_stiffness, n=mech.n_actuators)
    elif not isinstance(flexibility, StrutFlexibility):
        raise InvalidInputError(f"flexibility must be a StrutFlexibility; got {type(flexibility).__name__}")
    flexibility = flexibility.for_actuators(mech.n_actuators)
    if not isinstance(base, bool):
        raise InvalidInputError(f"base must be True or False; got {base!r}")
    if base and mech.architecture != "stewart-gough":
        raise InvalidInputError(f"base=True (the moving base) is written for the Stewart-Gough platform (issue 17 "
                                f"starts there); got the {mech.architecture}")
    if geometric not in ("auto", "fd"):
        raise InvalidInputError(f"geometric must be 'auto' or 'fd'; got {geometric!r}")
    if pose is None:
        p0, R0 = mech.home_embedded
    else:
        p0, R0 = mech.pose_space.to_embedded(pose)
        if p0.shape != (3,):
            raise InvalidInputError(f"pose must be one pose of the {mech.pose_space.label}; got shape {p0.shape}")
        p0 = np.ascontiguousarray(p0, dtype=float)
        R0 = np.ascontiguousarray(R0, dtype=float)
    J = _jacobian(mech, p0, R0)
    M, G = _gravity(mech, p0, R0)
    f0 = _preload(J, G)
    if geometric == "auto" and mech.architecture == "stewart-gough":
        from ..stiffness import stiffness_matrix

        loaded = stiffness_matrix(mech.model, p0, R0, tau=f0) - stiffness_matrix(mech.model, p0, R0)
        Kg = loaded + balance_stiffness_fd(mech, p0, R0, f0, gravity_only=True)
        source = "closed form (stiffness_matrix, errata 4.8) + finite-difference gravity"
    else:
        Kg = balance_stiffness_fd(mech, p0, R0, f0)
        source = "finite differences of the static balance"
    Kt = J.T @ (flexibility.static_stiffness[:, None] * J) + Kg
    asym = float(np.linalg.norm(Kg - Kg.T) / max(np.linalg.norm(Kt), 1e-300))
    Kg = 0.5 * (Kg + Kg.T)
    terms = base_terms(mech, p0, R0) if base else None
    return LinearModel(mech, p0, R0, flexibility, 0.5 * (M + M.T), J, f0, Kg, asym, source, base=terms)
