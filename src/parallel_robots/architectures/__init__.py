"""Architectures beyond the Stewart-Gough platform, on one limb model (Taghirad §3.1, §4.3-4.8, §5).

Models (immutable, validated once):

* `RUSHexapod` — 6-RUS rotary hexapod (crank + rod limbs), pose ``(p, R)``, twist [v; ω];
* `SphericalRUS` — spherical 3-RUS with a passive central spherical joint, pose ``R``, twist ω;
* `PlanarRPR` — planar 3-RPR, pose ``X = [x, y, φ]``, twist ``[v_x, v_y, ω]``.

The 3-6 and 6-3 Stewart-Gough variants are `parallel_robots.model.ParallelRobot`
presets (`model.presets.three_six`, `six_three` here).

Every model has the same protocol, reached through the free functions below (which
dispatch on the model): `inverse_kinematics` (batched, with branch selection),
`jacobians` (``J_x``, ``J_q`` **separately**, eq. 25), `classify_singularity`
(inverse / forward / combined, §4.5), `forward_kinematics` (Newton, with a status),
`track_forward_kinematics`, `forward_kinematics_all` (all assembly modes: 3-RPR, spherical 3-RUS, 6-RUS),
`platform_wrench` / `actuator_efforts` (statics with J = J_q⁻¹ J_x, q̇ = J V), `stiffness`,
and — with inertia data — `dynamics_terms`, `energy` and `simulate`.
The pose argument is in the architecture's own coordinates: ``(p, R)`` for the hexapod,
``R`` for the spherical robot, ``X`` for the planar one.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach
from .base import (
    ArchFKResult,
    ArchFKTrack,
    ArchIK,
    SingularityReport,
    efforts_from_wrench,
    singularity_report,
    stiffness_from_jacobians,
    wrench_from_efforts,
)
from .planar import PlanarRPR, PlanarRPRInertia, PlanarWorkspace, planar_3rpr
from .rus import (
    OrientationWorkspace,
    RUSHexapod,
    RUSInertia,
    RUSLimbs,
    SpatialWorkspace,
    SphericalRUS,
    rus_hexapod,
    spherical_rus,
)
from .six_three import six_three

if TYPE_CHECKING:  # read on first use (issue 15: `dynamics.simulate` and `kinematics.assembly` load kernels)
    from ..dynamics.simulate import SimulationResult
    from ._rus_fk_all import RUSAssemblyModes
    from .base import ArchStatus
    from .rus import ArchSimulation

__all__ = [
    "RUSLimbs", "RUSInertia", "RUSHexapod", "SphericalRUS", "PlanarRPR", "PlanarRPRInertia",
    "ArchIK", "ArchFKResult", "ArchFKTrack", "ArchStatus", "ArchSimulation", "SingularityReport", "PlanarWorkspace",
    "RUSAssemblyModes",
    "SpatialWorkspace", "OrientationWorkspace", "constant_orientation_workspace",
    "rus_hexapod", "spherical_rus", "planar_3rpr", "six_three",
    "inverse_kinematics", "jacobians", "classify_singularity", "forward_kinematics", "track_forward_kinematics",
    "forward_kinematics_all", "platform_wrench", "actuator_efforts", "stiffness", "dynamics_terms", "energy",
    "simulate", "planar_workspace", "singularity_report", "wrench_from_efforts", "efforts_from_wrench",
    "stiffness_from_jacobians", "is_architecture",
]

_LAZY = {"RUSAssemblyModes": "._rus_fk_all", "ArchSimulation": ".rus", "ArchStatus": ".base",
         "SimulationResult": "parallel_robots.dynamics.simulate"}
__getattr__, __dir__ = attach(__name__, _LAZY)

_MODELS = (RUSHexapod, SphericalRUS, PlanarRPR)


def is_architecture(model) -> bool:
    """True for the models of this subpackage (not a Stewart-Gough `ParallelRobot`).

    Parameters
    ----------
    model : object

    Returns
    -------
    bool

    References
    ----------
    Taghirad §3.1 (the three families of fully parallel robots).
    """
    return isinstance(model, _MODELS) or _registered(model)


def _registered(model) -> bool:
    """A model of a family registered in `mechanism.registry` (other than Stewart-Gough)."""
    from ..model.robot import ParallelRobot

    if isinstance(model, ParallelRobot) or model is None:  # the common case, without importing the protocol layer
        return False
    from ..mechanism.registry import family_of

    name, _entry = family_of(model)
    return name is not None and name != "stewart-gough"


def _m(model, what="model"):
    if not (isinstance(model, _MODELS) or _registered(model)):
        from ..exceptions import InvalidInputError

        raise InvalidInputError(f"{what} must be RUSHexapod, SphericalRUS or PlanarRPR; got {type(model).__name__} "
                                "(Stewart-Gough robots use parallel_robots.kinematics / differential)")
    return model


def _need(model, name):
    if not hasattr(model, name):
        from ..exceptions import InvalidInputError

        raise InvalidInputError(f"{name} is not available for {type(model).__name__}")
    return getattr(model, name)


def inverse_kinematics(model, pose, *, branch=None, strict=False) -> ArchIK:
    """Actuated joint variables at a platform pose (inverse kinematics, §3.2, eq. 11).

    Maps a pose (or a batch) to the crank angles (RUS, rad) or leg lengths (RPR, m) and
    checks the model's joint limits.

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR
    pose : tuple or array_like
        ``(p (..., 3), R (..., 3, 3))`` (hexapod), ``R (..., 3, 3)`` (spherical) or
        ``X (..., 3)`` = [x, y, φ] (planar); in {A}, m and rad.
    branch : array_like (n,) of ±1, optional
        RUS only: the crank branch per limb, σ = sign(J_q,ii); default the model's
        (home) branch.
    strict : bool
        Raise `UnreachablePoseError` when a limit is violated.

    Returns
    -------
    ArchIK
        ``q (..., n)``, ``reachable``, ``within_limits`` and the violations.

    References
    ----------
    Taghirad §3.2, eq. (11) (loop closure); errata 3.6 (feasibility is checked, not implied).

    Examples
    --------
    >>> from parallel_robots.architectures import planar_3rpr, inverse_kinematics
    >>> r = planar_3rpr()  # a_1 = (0, 1), b_1 = 0.4 (cos 150°, sin 150°): ρ = √0.76
    >>> inverse_kinematics(r, [0.0, 0.0, 0.0]).q.round(4)
    array([0.8718, 0.8718, 0.8718])
    """
    return _m(model).inverse_kinematics(pose, branch=branch, strict=strict)


def jacobians(model, pose, *, q=None):
    """The Jacobians J_x = ∂f/∂X and J_q = −∂f/∂q, separately (§4.3, eqs. 24-26).

    They satisfy ``J_x V = J_q q̇`` (eq. 25) for the platform twist V (ordered [v; ω],
    or ω for the spherical robot, or [v_x, v_y, ω] for the planar one) and the actuated
    joint rates q̇; the general Jacobian is ``J = J_q⁻¹ J_x`` with q̇ = J V (errata 4.3).

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR
    pose : tuple or array_like
        As in `inverse_kinematics` (batched).
    q : array_like (..., n), optional
        Joint variables consistent with the pose; default from the IK on the model's
        branch.

    Returns
    -------
    J_x : ndarray (..., n, n)
        Rows ``[d_iᵀ, (b_i × d_i)ᵀ]`` (RUS: d from crank tip to B_i; RPR: from A_i).
    J_q : ndarray (..., n, n)
        Diagonal: ``d_i · t_i`` (RUS) or ``ρ_i`` (RPR).

    References
    ----------
    Taghirad §4.3, eqs. (24)-(28); §4.4 eq. (29); errata 4.3.
    """
    return _m(model).jacobians(pose, q=q)


def classify_singularity(model, pose, *, tol=None) -> SingularityReport:
    """Inverse / forward / combined singularity at a pose (§4.5).

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR
    pose : tuple or array_like
        As in `inverse_kinematics` (batched).
    tol : float, optional
        Threshold on the normalised measures (default `base.SINGULARITY_TOL`).

    Returns
    -------
    SingularityReport

    References
    ----------
    Taghirad §4.5a-b; errata 4.4.
    """
    return _m(model).classify_singularity(pose, tol=tol)


def forward_kinematics(model, q, *, guess=None, tol=1e-12, max_iter=50, raise_on_failure=False) -> ArchFKResult:
    """Platform pose from the actuated joints, by Newton from a guess (§3.3d; errata 3.7).

    Solves ``f(q, X) = 0`` with ``J_x δX = −f`` and X ← X ⊕ δX (R ← exp([δω]×) R), with
    step halving.  Only ``status == CONVERGED`` is a solution (the assembly mode the
    iteration is attracted to).

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR
    q : array_like (n,)
        Crank angles (rad) or leg lengths (m).
    guess : pose, optional
        Start; default the home pose.
    tol : float
        On max |f_i| / ρ_i².
    max_iter : int
    raise_on_failure : bool
        Raise `ConvergenceError` instead of a `ConvergenceWarning`.

    Returns
    -------
    ArchFKResult

    References
    ----------
    Taghirad §3.3d; errata 3.7 (Newton-Raphson on the twist).
    """
    return _m(model).forward_kinematics(q, guess=guess, tol=tol, max_iter=max_iter,
                                        raise_on_failure=raise_on_failure)


def track_forward_kinematics(model, Q, *, guess=None, tol=1e-12, max_iter=50, raise_on_failure=False) -> ArchFKTrack:
    """Forward kinematics along a sequence, each sample warm-started by the previous (errata 3.7).

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR
    Q : array_like (T, n)
        Joint variables at successive samples.
    guess : pose, optional
        Start of the first sample (default home).
    tol, max_iter, raise_on_failure
        As in `forward_kinematics`.

    Returns
    -------
    ArchFKTrack
        With det J_x per sample and a mode-jump flag (sign change of det J_x).

    References
    ----------
    Taghirad §3.3d, §4.5b (assembly modes meet at forward singularities); errata 3.7.
    """
    return _m(model).track_forward_kinematics(Q, guess=guess, tol=tol, max_iter=max_iter,
                                              raise_on_failure=raise_on_failure)


def forward_kinematics_all(model, q, *, tol=1e-10, seed=None, max_attempts=3, warn=True):
    """All assembly modes: planar 3-RPR (up to six), spherical 3-RUS (up to eight), 6-RUS (up to 40).

    3-RPR: eliminates (x, y) from the three loop closures (two differences are linear
    in them), leaving one trigonometric polynomial in φ whose roots on the unit circle
    are found as the roots of a polynomial in z = e^{iφ}.

    Spherical 3-RUS: with the crank tips C_i known, limb i is the bilinear equation
    C_iᵀ R b_i = k_i; in quaternion coordinates the three limbs are three homogeneous
    quadrics on P³, which meet in at most 8 points (Bézout).  They are found all at once
    as the eigenvalues of a multiplication matrix built from the null space of the
    degree-4 Macaulay matrix (see `architectures._spherical_fk`): finite linear algebra
    with no grid and no starting point, so no isolated solution can be missed.  The
    guarantee has two stated limits: a configuration whose solution set is not isolated
    (a self-motion, or a degenerate geometry) raises `ConvergenceError`; two modes closer
    than ~1e-6 (max |ΔR_ij|) — a numerically double root at a forward singularity — are
    reported once.

    Each root is polished by Newton and kept only if every limb closes to ``tol``.

    6-RUS: with the crank angles fixed, the crank tips C_i(q_i) are fixed base points and
    the rods fixed-length legs, i.e. the general 6-6 Gough-Stewart forward problem (up to
    40 complex solutions), solved completely by the parameter homotopy of
    `kinematics.assembly_modes_of_points` (`kinematics.forward_kinematics_all` on bare
    points).  Each pose is kept only if the RUS loops close to ``tol`` and the 6-RUS IK of
    the pose, on the branch σ_i = sign(J_q,ii) of each limb in that mode, gives back q;
    the crank branch, joint-limit feasibility (not a filter), det J_x and the §4.5
    measures are reported per mode.  Cost: the crank tips (the 6-6 "base") depend on q: the
    first solve at a new crank configuration tracks the 40 stored generic paths in one direct
    pass to that geometry (`kinematics.assembly_modes_of_points`), a repeated q only the
    per-call tracking from the kept start system.  Same limits as the
    Stewart-Gough solver: status ``INCOMPLETE`` when paths still fail after the retries
    (the returned modes are verified, some may be missing).

    Parameters
    ----------
    model : PlanarRPR, SphericalRUS or RUSHexapod
    q : array_like (3,) or (6,)
        Leg lengths (m) or crank angles (rad).
    tol : float
        Relative constraint tolerance of the verification (max |f_i| / ρ_i²).
    seed : int or numpy Generator, optional
        6-RUS only: seed of the homotopy's random γ.
    max_attempts : int
        6-RUS only: homotopy runs at most.
    warn : bool
        6-RUS only: warn on ill-conditioned / incomplete solves (the status says it too).

    Returns
    -------
    X : ndarray (k, 3) or (k, 3, 3), or RUSAssemblyModes
        The solutions: [x, y, φ] sorted by φ (planar), rotation matrices (spherical); for
        the 6-RUS a `RUSAssemblyModes` record (``pose = (position (k, 3), rotation
        (k, 3, 3))``, sorted by decreasing height of O_B, then x, y) with per-mode
        ``crank_branch``, ``feasible``, ``det_Jx``, measures and the solve ``status``.

    Raises
    ------
    ConvergenceError
        Spherical: the solution set is not a finite set of points (see above).
    GeometryError
        6-RUS: the crank tips and platform points form an architecturally singular 6-6
        geometry at these crank angles (no isolated solutions).

    References
    ----------
    Taghirad §3.1 (forward kinematics has several solutions), §3.3d.  The degree-6
    univariate polynomial of the general planar 3-RPR is classical (several independent
    derivations around 1990; see the survey in Gosselin & Merlet, "On the direct
    kinematics of planar parallel manipulators: special architectures and number of
    solutions", manuscript of July 1993 submitted to Mech. Mach. Theory, whose abstract
    states this reduction for the general case).  6-RUS: parameter homotopy as in
    `kinematics.forward_kinematics_all` (Sommese & Wampler 2005, ch. 7; 40 solutions of
    the general 6-6 platform, Husty 1996 / Raghavan 1993).
    """
    m = _m(model)
    if isinstance(m, RUSHexapod):
        return m.forward_kinematics_all(q, tol=tol, seed=seed, max_attempts=max_attempts, warn=warn)
    given = [k for k, changed in (("seed", seed is not None), ("max_attempts", max_attempts != 3),
                                  ("warn", warn is not True)) if changed]
    if given:
        from ..exceptions import InvalidInputError

        raise InvalidInputError(f"{', '.join(given)}: only the 6-RUS solver (a homotopy) takes these; "
                                f"the {type(m).__name__} solver is deterministic")
    return _need(m, "forward_kinematics_all")(q, tol=tol)


def platform_wrench(model, pose, tau):
    """Wrench produced by actuator efforts, F = J_xᵀ J_q⁻ᵀ τ (§4.7, eq. 35).

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR
    pose : tuple or array_like
        As in `inverse_kinematics` (batched).
    tau : array_like (..., n)
        Crank torques (N·m) or leg forces (N), positive along +q.

    Returns
    -------
    F : ndarray (..., n)
        Applied to the environment (errata C-12): [f; n] at O_B, n (spherical) or
        [f_x, f_y, n_z] (planar); τ·q̇ = F·V.

    References
    ----------
    Taghirad §4.7a, eqs. (34)-(35); errata 4.3, 4.7.
    """
    return _m(model).platform_wrench(pose, tau)


def actuator_efforts(model, pose, F, *, on_singular="raise"):
    """Actuator efforts for a platform wrench, τ = J_qᵀ J_x⁻ᵀ F (§4.7, eq. 35 inverted).

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR
    pose : tuple or array_like
    F : array_like (..., n)
    on_singular : {"raise", "ignore"}
        At an inverse, forward or combined singularity raise `SingularityError`.

    Returns
    -------
    tau : ndarray (..., n)

    References
    ----------
    Taghirad §4.7a, eq. (35); errata 4.3.
    """
    return _m(model).actuator_efforts(pose, F, on_singular=on_singular)


def stiffness(model, pose, *, tau=None):
    """Task-space stiffness K = Jᵀ 𝒦 J, J = J_q⁻¹ J_x (§4.8, eq. 45), optionally loaded.

    With ``tau`` the geometric term of errata 4.8 is added, ``K = Jᵀ𝒦J − Σ τ_i G_i``
    with ``G_i = ∂J_iᵀ/∂X`` the derivative of row i of J along the twist coordinates:
    for the 3-RPR the Hessian of ρ_i(X) in X = [x, y, φ]; for the RUS robots the
    derivative of J_x,i / J_q,ii with the crank angle following the IK.  It is
    ``K = −∂F/∂X`` for elastic actuators τ = τ₀ − 𝒦 Δq (a compressive load softens).

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR
    pose : tuple or array_like
    tau : array_like (..., n), optional
        Actuator efforts (N or N·m, > 0 along +q) for the loaded stiffness.

    Returns
    -------
    K : ndarray (..., n, n)
        Symmetric when unloaded; loaded: symmetric for the 3-RPR (X is a true coordinate
        vector), in general not for the RUS robots (small rotations in spatial
        coordinates, errata 4.8).

    References
    ----------
    Taghirad §4.8a, eq. (45); errata 4.8 (loaded / geometric stiffness).
    """
    if tau is None:
        return _m(model).stiffness(pose)
    return _m(model).stiffness(pose, tau=tau)


def dynamics_terms(model, pose, V):
    """Mass matrix and bias of M(X) V̇ + h(X, V) = Jᵀτ + F_d (§5; errata C-10).

    Virtual-work (Kane / d'Alembert) assembly over the bodies: for each body its
    velocity Jacobian A_b (V → body velocity) and its velocity-product acceleration
    give ``M = Σ A_bᵀ M_b A_b`` and ``h = Σ A_bᵀ (M_b a_b,bias + gyroscopic − gravity)``.
    The twist V is a quasi-velocity on SE(3) (hexapod) or a true coordinate rate (planar).

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR
        With inertia data (the spherical robot: the angular rows, V = ω).
    pose : tuple or array_like
        As in `inverse_kinematics` (batched).
    V : array_like (..., n)
        Platform twist.

    Returns
    -------
    M : ndarray (..., n, n)
        Symmetric positive definite (kinetic energy ½ Vᵀ M V).
    h : ndarray (..., n)
        Velocity-product and gravity terms (C V + G).

    References
    ----------
    Taghirad §5.4 (virtual work, TODO in the text) and errata C8 (virtual-work
    inverse dynamics), C5 (platform with CoM offset), C-10 (sign of F_d).
    """
    return _need(_m(model), "dynamics_terms")(pose, V)


def energy(model, pose, V):
    """Kinetic and potential energy of the whole mechanism at a state (§5.2c).

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR
    pose : tuple or array_like
    V : array_like (..., n)

    Returns
    -------
    T, U : ndarray (...)
        J; U = −Σ m g·p_c (gravity in {A}, errata C-9).

    References
    ----------
    Taghirad §5.2c (kinetic energy, eq. 65 as corrected by errata 5.8).
    """
    return _need(_m(model), "energy")(pose, V)


def simulate(model, duration, *, dt=1e-3, pose0=None, V0=None, tau=None, F=None) -> SimulationResult:
    """Forward dynamics by the protocol's one integrator, RKMK4 on R³ × SO(3) (errata 5.28).

    Every family runs `mechanism.motion.simulate` (the integrator of the closed loops too),
    without joint-range stops.

    Parameters
    ----------
    model : RUSHexapod, SphericalRUS or PlanarRPR
    duration, dt : float
        s.
    pose0 : pose, optional
        Initial pose (default home).
    V0 : array_like (n,), optional
        Initial twist (default 0).
    tau : array_like (n,) or (steps, n), optional
        Actuator efforts held over each step (default 0: free motion).
    F : array_like (n,) or (steps, n), optional
        External wrench on the platform (errata C-10).

    Returns
    -------
    dynamics.SimulationResult

    References
    ----------
    Taghirad §5 (forward dynamics); errata C7 (forward-dynamics algorithm).
    """
    return _need(_m(model), "simulate")(duration, dt=dt, pose0=pose0, V0=V0, tau=tau, F=F)


def planar_workspace(model, phi=None, *, resolution=100, bounds=None, singularity_margin=0.0) -> PlanarWorkspace:
    """Constant-orientation workspace of the planar 3-RPR on an x-y grid.

    Parameters
    ----------
    model : PlanarRPR
    phi : float, optional
        Orientation, rad (default home).
    resolution : int
        Cells per axis.
    bounds : array_like (2, 2), optional
        [[x_min, x_max], [y_min, y_max]], m; default a box containing every reachable point.
    singularity_margin : float
        Also exclude poses whose inverse or forward measure is below this.

    Returns
    -------
    PlanarWorkspace

    References
    ----------
    Taghirad §4.5a (workspace boundaries are inverse singularities); errata 3.6.
    """
    return _need(_m(model), "workspace")(phi, resolution=resolution, bounds=bounds,
                                         singularity_margin=singularity_margin)


def constant_orientation_workspace(model, orientation=None, *, resolution=None, bounds=None, singularity_margin=0.0):
    """Constant-orientation workspace of the 6-RUS (x-y-z grid) or the 3-RPR (x-y grid).

    A cell is feasible when every limb closes and every limit holds (crank range, rod
    joint cones / stroke), and optionally when both singularity measures exceed
    ``singularity_margin``; each infeasible cell records the first failing limit.

    Parameters
    ----------
    model : RUSHexapod or PlanarRPR
    orientation : array_like (3, 3) or float, optional
        R (hexapod) or φ in rad (planar); default the home orientation.
    resolution : int, optional
        Cells per axis (default 40 for the hexapod, 100 for the planar robot).
    bounds : array_like (3, 2) or (2, 2), optional
        Box [[min, max], ...] in m; default a box containing every reachable point.
    singularity_margin : float
        Exclude cells whose inverse or forward measure is below this.

    Returns
    -------
    SpatialWorkspace or PlanarWorkspace

    References
    ----------
    Taghirad §4.5a (inverse singularities bound the workspace); errata 3.6 (limits are
    checked explicitly).
    """
    m = _m(model)
    if isinstance(m, SphericalRUS):
        from ..exceptions import InvalidInputError

        raise InvalidInputError("constant_orientation_workspace is not available for a spherical robot (it has no "
                                "translations); its workspace is the set of orientations: SphericalRUS.workspace()")
    if isinstance(m, PlanarRPR):
        return m.workspace(orientation, resolution=100 if resolution is None else resolution, bounds=bounds,
                           singularity_margin=singularity_margin)
    return _need(m, "workspace")(orientation, resolution=40 if resolution is None else resolution, bounds=bounds,
                                 singularity_margin=singularity_margin)
