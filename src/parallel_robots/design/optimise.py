"""Global design optimisation of a symmetric 6-6 hexapod against a `DesignSpec` (Taghirad §3.1, §4.8b).

Each candidate design x (the spec's variables) is evaluated by `evaluate_design`:

1. the robot is built (`model.presets.symmetric_6_6`, stroke [l_min, l_min + stroke],
   actuator forces ±force_max, the fixed joint cones, leg diameter, stiffness and mass);
2. the *required poses* — a grid of the required box (``resolution`` points per axis,
   faces included) × `workspace.orientation_set` of the tilt/torsion range — are
   classified by the fused kernel with every limit, including the actuator forces that
   hold the payload (and the platform and leg weights);
3. over the required poses: the worst dexterity 1/κ₂(J_s) (`singularity_measures`) and
   the worst eigen-stiffness λ_min(D Jᵀ𝒦J D) (N/m; D = diag(1, 1, 1, 1/L_c, ...));
4. for a design that meets the spec, the constant-orientation workspace volume at the
   home orientation, with the load.

The three *objectives*, all maximised, are the worst dexterity (``"dexterity"``), the
volume (``"volume"``) and the worst eigen-stiffness (``"stiffness"``).

**Other families** (``spec.family``, e.g. the 6-RUS or the Delta): step 1 is the model's
``from_design`` hook, steps 2-4 run on the mechanism protocol (`pose_checks`: IK and its
limits, J = J_q⁻¹ J_x scaled, holding efforts τ = J_qᵀ J_x⁻ᵀ (G − W) within the effort limits)
and the volume counts feasible cells of ``spec.search_box`` (`family_volume`; on SO(3) the
fraction of SO(3) of the orientation workspace, on SE(2) the area of the constant-orientation
workspace); there is no stiffness objective.  Everything below (violation, runs, front, executors) is shared.

Constraints are handled explicitly, not by a tuned penalty (Deb's feasibility rules
expressed as one number): the *violation* v ≥ 0 sums normalised shortfalls — the
fraction of required poses that are infeasible, (min_dexterity − worst)/min_dexterity,
(min_stiffness − worst)/min_stiffness, (stroke − stroke_max)/stroke_max, and a large
graded term when the geometry cannot be built (home leg length outside the stroke, or
a singular home pose).  A run that maximises objective g, optionally subject to a floor
h ≥ ε on another objective h, minimises with scipy's `differential_evolution`

    f = −g                 if v = 0 and h ≥ ε,
    f = 1 + v + s          otherwise, s = min(1, max(0, (ε − h)/ε)) (s = 1 if h is unknown),

so every admissible design beats every other one, admissible designs are ranked by g
and the others by how far they are from admissibility.  `DesignEvaluation.objective`
is this f for the spec's objective without a floor.

**Pareto front (ε-constraint method, Haimes, Lasdon & Wismer 1971).**  For the front
objectives (primary g₁, secondary g₂; default volume vs dexterity) `optimise_design`

1. runs one single-objective optimisation per objective among the spec's objective,
   g₁ and g₂ (the [optimiser] budget; the run of the spec's objective is exactly the
   single-objective run: its best design is `DesignResult.best`);
2. takes ε_lo = g₂ of the feasible design of largest g₁ and ε_hi = the largest feasible
   g₂ found, and for k = 1..K (``front.levels``) runs max g₁ subject to g₂ ≥ ε_k,
   ε_k = ε_lo + k (ε_hi − ε_lo)/(K + 1), with the [front] budget.  Each ε run starts
   from a population whose first half is the best designs evaluated so far for its
   own f (so it starts admissible) and whose second half is a Latin hypercube sample;
3. reports as the front the non-dominated set of *all feasible evaluations* of all
   runs (`pareto_front`), each design tagged with the run that found it.

The runs of a step are independent and run concurrently: each is a seeded
differential-evolution thread whose population requests are gathered, generation by
generation, into one batch that is evaluated through the one `Executor` (local, or a
Dask cluster that gets K populations at a time); designs already evaluated are not
evaluated again.  Evaluation is a pure function of x, the batches are formed in a
fixed order and each run has its own seed, so a result is reproducible with the seed
and identical on every executor.

References
----------
Taghirad §3.1 (workspace), §4.8b (dexterity); Storn & Price 1997 (differential
evolution); Deb 2000 (feasibility rules for constraints); Haimes, Lasdon & Wismer 1971,
"On a bicriterion formulation of the problems of integrated system identification and
system optimization", IEEE Trans. SMC 1(3) (the ε-constraint method).
"""

from __future__ import annotations

import io
import json
import math
import threading
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

import numpy as np

from .._files import atomic_write
from ..exceptions import GeometryError, InvalidInputError
from .spec import DESIGN_QUANTITIES, OBJECTIVES, SG_FAMILY, DesignSpec, design_family

__all__ = ["DesignEvaluation", "DesignRun", "DesignResult", "PoseChecks", "build_robot", "required_poses",
           "pose_checks", "family_volume", "volume_unit", "evaluate_design",
           "objective_value", "optimise_design", "pareto_front", "summary_table", "write_design_report"]


@dataclass(frozen=True)
class DesignEvaluation:
    """One evaluated design (`evaluate_design`).

    Attributes
    ----------
    values : dict
        Every design quantity (variables and fixed), in the spec's units (m, degrees).
    built : bool
        The geometry is a valid robot.
    feasible : bool
        It meets every requirement (violation = 0).
    violation : float
        Sum of the normalised shortfalls (module docstring).
    infeasible_fraction : float
        Of the required poses.
    worst_dexterity : float
        min 1/κ₂(J_s) over the required poses (NaN if not built).
    worst_stiffness : float
        min λ_min of the length-scaled stiffness over the required poses, N/m.
    volume : float
        Constant-orientation workspace volume at the home orientation with the load, m³
        (NaN if the design does not meet the spec: it is then not computed).
    objective : float
        The scalar f of the spec's objective (module docstring).
    message : str
        Why the design is infeasible ("" if feasible).
    run : str
        Label of the optimisation run that evaluated it first (`DesignRun.label`).
    effort_ratio : float
        Families other than the Stewart–Gough: the worst actuator effort holding the payload
        over the required poses, as a fraction of its limit (≤ 1 where feasible; NaN for the
        Stewart–Gough, whose force limits enter ``infeasible_fraction``).
    volume_unit : str
        Of ``volume`` (`family_volume`): ``"m3"``, ``"m2"`` (SE(2): the area) or ``"SO3_fraction"``
        (SO(3): the fraction of SO(3) by the Haar measure); ``to_dict`` names the value
        ``volume_<unit>``.
    """

    values: dict
    built: bool
    feasible: bool
    violation: float
    infeasible_fraction: float
    worst_dexterity: float
    worst_stiffness: float
    volume: float
    objective: float
    message: str = ""
    run: str = ""
    effort_ratio: float = math.nan
    volume_unit: str = "m3"

    def to_dict(self) -> dict:
        return {"values": self.values, "built": self.built, "feasible": self.feasible, "violation": self.violation,
                "infeasible_fraction": self.infeasible_fraction, "worst_dexterity": self.worst_dexterity,
                "worst_stiffness_N_per_m": self.worst_stiffness, f"volume_{self.volume_unit}": self.volume,
                "worst_effort_ratio": self.effort_ratio, "objective": self.objective, "message": self.message,
                "run": self.run}


@dataclass(frozen=True)
class DesignRun:
    """One differential-evolution run of `optimise_design`.

    Attributes
    ----------
    label : str
        The objective's name for a single-objective run, ``"eps-k"`` for the k-th ε run.
    objective : str
        The maximised objective (`spec.OBJECTIVES`).
    floor : str or None
        The objective floored by ε (None for a single-objective run).
    epsilon : float
        The floor, in the floored objective's units (NaN without a floor).
    n_evaluations : int
        Designs this run asked for (including ones another run had evaluated).
    n_generations : int
    message : str
        The optimiser's termination message.
    best : DesignEvaluation or None
        The run's best design for its own f (module docstring).
    """

    label: str
    objective: str
    floor: str | None
    epsilon: float
    n_evaluations: int
    n_generations: int
    message: str
    best: DesignEvaluation | None

    def to_dict(self) -> dict:
        return {"label": self.label, "objective": self.objective, "floor": self.floor, "epsilon": self.epsilon,
                "n_evaluations": self.n_evaluations, "n_generations": self.n_generations, "message": self.message,
                "best_values": None if self.best is None else self.best.values}


@dataclass(frozen=True)
class DesignResult:
    """Outcome of `optimise_design`.

    Attributes
    ----------
    spec : DesignSpec
    evaluations : list of DesignEvaluation
        Every design evaluated (once each), in evaluation order, tagged with its run.
    best : DesignEvaluation
        Lowest `DesignEvaluation.objective` (the spec's objective) of all evaluations
        (feasible if any design was).
    pareto : list of DesignEvaluation
        Non-dominated feasible designs for ``spec.front_objectives``, by increasing
        primary objective.
    n_generations : int
        Of the run of the spec's objective.
    message : str
        That run's termination message.
    runs : list of DesignRun
        The single-objective runs, then the ε runs.
    levels : tuple of float
        The ε levels (floors of the secondary front objective), ascending.
    """

    spec: DesignSpec
    evaluations: list
    best: DesignEvaluation
    pareto: list = field(default_factory=list)
    n_generations: int = 0
    message: str = ""
    runs: list = field(default_factory=list)
    levels: tuple = ()


def _values(spec: DesignSpec, x) -> dict:
    if spec.family != SG_FAMILY:
        from ..architectures.design_hooks import merge_design_values

        cls = design_family(spec.family)[1]
        var = dict(zip(spec.variable_names, (float(v) for v in np.asarray(x, dtype=float)), strict=True))
        return merge_design_values(cls.design_quantities(), var, spec.fixed, spec.family)
    vals = {k: float(spec.fixed[k]) for k in DESIGN_QUANTITIES if k in spec.fixed}
    for k, xi in zip(spec.variable_names, np.asarray(x, dtype=float), strict=True):
        vals[k] = float(xi)
    return {k: vals[k] for k in DESIGN_QUANTITIES}


def build_robot(spec: DesignSpec, values: dict):
    """The robot of one design (raises `GeometryError` if the geometry is invalid).

    Parameters
    ----------
    spec : DesignSpec
        Fixed parameters, force budget and name.
    values : dict
        The seven design quantities (m and degrees), or every design quantity of the spec's
        family (its model's ``design_quantities()``).

    Returns
    -------
    ParallelRobot, or the family's model (``from_design``: `RUSHexapod`, `DeltaRobot`, ...)

    References
    ----------
    Taghirad §3.3 (symmetric 6-6 geometry, Fig. 6); the families' ``from_design`` hooks.
    """
    if spec.family != SG_FAMILY:
        return design_family(spec.family)[1].from_design(dict(values), name=f"{spec.name}-design")
    from ..model.inertia import PlatformInertia
    from ..model.presets import symmetric_6_6

    f = spec.fixed
    lmin = values["l_min"]
    fmax = spec.force_max
    r = symmetric_6_6(values["base_radius"], values["platform_radius"], math.radians(values["base_half_angle_deg"]),
                      math.radians(values["platform_half_angle_deg"]), values["home_height"],
                      leg_length=(lmin, lmin + values["stroke"]),
                      base_joint_max_angle=math.radians(float(f.get("base_joint_max_angle_deg", math.inf))),
                      platform_joint_max_angle=math.radians(float(f.get("platform_joint_max_angle_deg", math.inf))),
                      leg_diameter=float(f.get("leg_diameter", 0.0)), stiffness=float(f.get("stiffness", 1.0e7)),
                      force=(-fmax, fmax), name=f"{spec.name}-design")
    if "platform_mass" in f:
        com = f.get("platform_com", [0.0, 0.0, 0.0])
        inertia = f.get("platform_inertia", np.eye(3).tolist())
        r = r.replace(platform_inertia=PlatformInertia(float(f["platform_mass"]), com, inertia))
    return r


def required_poses(spec: DesignSpec):
    """The required poses of a spec: box grid × orientation set.

    Parameters
    ----------
    spec : DesignSpec

    Returns
    -------
    p : ndarray (N·m, 3)
    R : ndarray (N·m, 3, 3)
        SE(3), R3 and the Stewart–Gough: a ``resolution``³ grid of ``box`` (faces included)
        × `workspace.orientation_set` of the tilt / torsion range (8 azimuths, 2 tilts,
        3 torsions).  SO(3): p = 0 and `orientation_set` with 8 azimuths, ``resolution − 1``
        tilts (plus the untilted) and ``resolution`` torsions.  SE(2): a ``resolution``² grid of
        the (x, y) box in z = 0 × ``resolution`` angles φ about z over the torsion range.

    References
    ----------
    Taghirad §3.1 (dexterous workspace over an orientation range).
    """
    from ..workspace import orientation_set

    lo, hi = spec.torsion_range
    if spec.pose_space == "SO(3)":  # orientations only, about the home R = I; resolution values of tilt and torsion
        n = spec.resolution
        tilt = spec.tilt_max > 0
        Rs = orientation_set(spec.tilt_max, (lo, hi), n_azimuth=8 if tilt else 1, n_tilt=n - 1 if tilt else 1,
                             n_torsion=n if hi > lo else 1)
        return np.zeros((Rs.shape[0], 3)), Rs
    if spec.pose_space == "SE(2)":  # (x, y) grid × φ in the torsion range, each with resolution values
        n = spec.resolution
        axes = [np.linspace(spec.box[d, 0], spec.box[d, 1], n) for d in range(2)]
        phis = np.linspace(lo, hi, n) if hi > lo else np.array([lo])
        G = np.stack(np.meshgrid(*axes, phis, indexing="ij"), axis=-1).reshape(-1, 3)
        p = np.zeros((G.shape[0], 3))
        p[:, :2] = G[:, :2]
        c, s = np.cos(G[:, 2]), np.sin(G[:, 2])
        R = np.zeros((G.shape[0], 3, 3))
        R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
        return p, R
    axes = [np.linspace(spec.box[d, 0], spec.box[d, 1], spec.resolution) for d in range(3)]
    P = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    if spec.tilt_max == 0 and spec.torsion_range == (0.0, 0.0):  # positions only (always so for R3 families)
        return P, np.broadcast_to(np.eye(3), (P.shape[0], 3, 3)).copy()
    tilt = spec.tilt_max > 0
    Rs = orientation_set(spec.tilt_max, (lo, hi), n_azimuth=8 if tilt else 1, n_tilt=2 if tilt else 1,
                         n_torsion=3 if hi > lo else 1)
    p = np.repeat(P, Rs.shape[0], axis=0)
    R = np.tile(Rs, (P.shape[0], 1, 1))
    return p, R


def evaluate_design(spec: DesignSpec, x, parallel_kernels: bool = False) -> DesignEvaluation:
    """Evaluate one design: feasibility of the required poses, dexterity, stiffness, volume.

    Parameters
    ----------
    spec : DesignSpec
    x : array_like (n_variables,)
        Values of ``spec.variable_names``.
    parallel_kernels : bool
        Use the multi-threaded kernels for the volume (local runs).

    Returns
    -------
    DesignEvaluation
        ``volume`` is NaN unless the design meets the spec.

    Notes
    -----
    A spec of another family (``spec.family``) is evaluated on the mechanism protocol
    (`pose_checks`): the design's model is built by its ``from_design`` hook; the required
    poses must all be feasible (every limb closes, the family's joint limits and q limits,
    not singular, the efforts that hold the payload within the limits); the dexterity is the
    worst 1/κ₂ of the scaled J = J_q⁻¹ J_x; the volume counts the feasible cell centres of a
    ``workspace_resolution``³ grid of ``spec.search_box`` at the home orientation.  A design
    that cannot be built gets the violation 10 + the family's ``design_infeasibility``.

    References
    ----------
    Taghirad §3.1, §4.5, §4.7, §4.8 eqs. (45), (48); errata 4.10.
    """
    from ..differential.singularity import singularity_measures
    from ..executors import LocalExecutor
    from ..model.presets import symmetric_points
    from ..stiffness.stiffness import stiffness_matrix
    from ..workspace import StaticLoad, constant_orientation_workspace, limit_codes

    if spec.family != SG_FAMILY:
        return _evaluate_family(spec, x)
    vals = _values(spec, x)
    msgs = []
    v = 0.0
    if math.isfinite(spec.stroke_max) and vals["stroke"] > spec.stroke_max:
        v += (vals["stroke"] - spec.stroke_max) / spec.stroke_max
        msgs.append(f"stroke {vals['stroke']:.4g} m > budget {spec.stroke_max:.4g} m")
    try:
        robot = build_robot(spec, vals)
    except GeometryError as e:
        # graded: how far the home leg length is from the stroke (0 if the failure is another one)
        try:
            a, b = symmetric_points(vals["base_radius"], vals["platform_radius"], vals["base_half_angle_deg"],
                                    vals["platform_half_angle_deg"], degrees=True)
            lh = float(np.linalg.norm(np.array([0, 0, vals["home_height"]]) + b[0] - a[0]))
            gap = max(0.0, vals["l_min"] - lh, lh - vals["l_min"] - vals["stroke"])
        except GeometryError:  # radii or angles themselves out of range
            gap = 10.0
        v += 10.0 + gap
        return DesignEvaluation(vals, False, False, v, 1.0, math.nan, math.nan, math.nan, 1.0 + v,
                                "; ".join(msgs + [f"invalid geometry: {e}"]))
    load = StaticLoad(spec.payload_mass, tuple(spec.payload_com))
    p, R = required_poses(spec)
    lc = limit_codes(robot, p, R, load=load)
    frac = float(np.mean(~lc.feasible))
    if frac > 0:
        v += frac
        msgs.append(f"{100 * frac:.1f} % of the required poses are infeasible")
    dex = float(np.min(singularity_measures(robot, p, R).dexterity))
    if spec.min_dexterity > 0 and dex < spec.min_dexterity:
        v += (spec.min_dexterity - dex) / spec.min_dexterity
        msgs.append(f"worst dexterity {dex:.3g} < {spec.min_dexterity:.3g}")
    L = robot.characteristic_length
    D = np.array([1.0, 1.0, 1.0, 1.0 / L, 1.0 / L, 1.0 / L])
    kx = stiffness_matrix(robot, p, R)
    kmin = float(np.min(np.linalg.eigvalsh(kx * D[:, None] * D[None, :])[..., 0]))
    if spec.min_stiffness > 0 and kmin < spec.min_stiffness:
        v += (spec.min_stiffness - kmin) / spec.min_stiffness
        msgs.append(f"worst eigen-stiffness {kmin:.4g} N/m < {spec.min_stiffness:.4g}")
    feasible = v == 0.0
    vol = math.nan
    if feasible:  # the volume plays no part in ranking infeasible designs: not computed for them
        vol = constant_orientation_workspace(robot, resolution=spec.workspace_resolution, load=load,
                                             executor=LocalExecutor(parallel_kernels=parallel_kernels)).volume
    ev = DesignEvaluation(vals, True, feasible, v, frac, dex, kmin, vol, 0.0, "; ".join(msgs))
    return replace(ev, objective=_scalar(ev, spec.objective))


@dataclass(frozen=True)
class PoseChecks:
    """Per-pose checks of a mechanism on the protocol (`pose_checks`).

    Attributes
    ----------
    feasible : ndarray (N,) of bool
        Reachable, within the joint and q limits, regular (dexterity > 1e-8) and the holding
        efforts within ``effort_limits``.
    reachable, within_limits : ndarray (N,) of bool
        Every limb closes; the family's IK limits (q range, passive-joint cones) hold.
    dexterity : ndarray (N,)
        1/κ₂(J D) with J = J_q⁻¹ J_x and D = 1 on the linear and 1/L (L = `Mechanism.length_scale`)
        on the angular twist components (errata 4.10); 0 where unreachable or singular.
    tau : ndarray (N, n)
        Actuator efforts that hold the platform, limbs and payload at rest, N or N·m (NaN
        where unreachable or singular).
    effort_ratio : ndarray (N,)
        max_i |τ_i / τ_max,i| (τ_i ≥ 0) or |τ_i / τ_min,i| (τ_i < 0): ≤ 1 within the limits
        [τ_min, τ_max]; inf outside them, where unreachable or singular; 0 with unlimited efforts.
    """

    feasible: np.ndarray
    reachable: np.ndarray
    within_limits: np.ndarray
    dexterity: np.ndarray
    tau: np.ndarray
    effort_ratio: np.ndarray


#: Below this 1/κ₂ a pose counts as singular in `pose_checks` (as `DEFAULT_SINGULARITY_THRESHOLD`).
_SINGULAR = 1e-8


def pose_checks(mechanism, p, R, payload_mass=0.0, payload_com=(0.0, 0.0, 0.0)) -> PoseChecks:
    """Feasibility, dexterity and holding efforts of a mechanism at embedded poses, on the protocol.

    Parameters
    ----------
    mechanism : Mechanism or a registered model
    p : array_like (N, 3)
        O_B in {A}, m.
    R : array_like (N, 3, 3)
        ᴬR_B (ignored by R3 families, which must be given R = I).
    payload_mass : float
        kg, carried by the platform with its CoM at ``payload_com`` (m, in {B}).
    payload_com : array_like (3,)

    Returns
    -------
    PoseChecks

    Notes
    -----
    IK from `Mechanism.inverse_kinematics`, (J_x, J_q) from `Mechanism.jacobians` (eq. 25).
    At rest M V̇ + h = J_xᵀ J_q⁻ᵀ τ + F (§5) gives J_xᵀ J_q⁻ᵀ τ = G(X) − W with G = h(X, 0)
    (`Mechanism.dynamics_at`; 0 without inertia data) and W = Sᵀ [m g; (R c) × m g] the payload's
    weight on the platform, so τ = J_qᵀ J_x⁻ᵀ (G − W) (§4.7 eq. 35).

    References
    ----------
    Taghirad §4.3 eq. (25), §4.5, §4.7a eq. (35), §4.8b eq. (48); errata 4.3, 4.10.
    """
    from ..mechanism.registry import as_mechanism

    mech = as_mechanism(mechanism)
    p = np.ascontiguousarray(p, dtype=float).reshape(-1, 3)
    R = np.ascontiguousarray(R, dtype=float).reshape(-1, 3, 3)
    N, n, m = p.shape[0], mech.n_actuators, mech.m
    space = mech.pose_space
    ik = mech.inverse_kinematics(space.from_embedded(p, R))
    reach = np.all(np.asarray(ik.reachable).reshape(N, -1), axis=1)
    within = np.asarray(ik.within_limits).reshape(N) & reach
    dex = np.zeros(N)
    tau = np.full((N, n), np.nan)
    ratio = np.full(N, np.inf)
    idx = np.nonzero(reach)[0]
    if idx.size:
        Jx, Jq = mech.jacobians(space.from_embedded(p[idx], R[idx]))
        Jx = np.asarray(Jx).reshape(-1, n, m)
        Jq = np.asarray(Jq).reshape(-1, n, n)
        sq = np.linalg.svd(Jq, compute_uv=False)
        sx = np.linalg.svd(Jx, compute_uv=False)
        regular = (sq[:, -1] > 1e-12 * sq[:, 0]) & (sx[:, -1] > 1e-12 * sx[:, 0])
        idx, Jx, Jq = idx[regular], Jx[regular], Jq[regular]
    if idx.size:
        scale = np.array([1.0 if i < 3 else 1.0 / mech.length_scale for i in space.indices])
        J = np.linalg.solve(Jq, Jx) * scale
        s = np.linalg.svd(J, compute_uv=False)
        dex[idx] = s[:, -1] / s[:, 0]
        g = np.asarray(getattr(mech.model, "gravity", (0.0, 0.0, -9.81)), dtype=float)
        if g.shape == (2,):  # SE(2) models give their in-plane gravity (the normal part loads the structure)
            g = np.array([g[0], g[1], 0.0])
        f = payload_mass * g
        W6 = np.concatenate([np.broadcast_to(f, (idx.size, 3)),
                             np.cross(R[idx] @ np.asarray(payload_com, dtype=float), f)], axis=1)
        w = -space.twist_from_spatial(W6)
        if mech.has_dynamics:
            zero = np.zeros(m)
            for j, k in enumerate(idx):
                Mh = mech.dynamics_at(p[k], R[k], zero)
                w[j] += np.nan if Mh is None else Mh[1]
        t = np.einsum("nji,nj->ni", Jq, np.linalg.solve(np.swapaxes(Jx, 1, 2), w[..., None])[..., 0])
        tau[idx] = t
        lim = np.asarray(mech.effort_limits, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.abs(np.where(t >= 0, t / lim[:, 1], t / lim[:, 0]))
        r = np.where(np.isfinite(t) & (t >= lim[:, 0]) & (t <= lim[:, 1]), np.nan_to_num(r, nan=0.0), np.inf)
        ratio[idx] = np.max(r, axis=1)
    feasible = within & (dex > _SINGULAR) & (ratio <= 1.0)
    return PoseChecks(feasible, reach, within, dex, tau, ratio)


def volume_unit(spec: DesignSpec) -> str:
    """Unit of a spec's ``"volume"`` objective: ``"m3"``, ``"m2"`` (SE(2)) or ``"SO3_fraction"`` (SO(3)).

    Parameters
    ----------
    spec : DesignSpec

    Returns
    -------
    str
        ``"m3"`` for SE(3), R3 and the Stewart–Gough.

    References
    ----------
    Taghirad §3.1 (workspace size).
    """
    return {"SO(3)": "SO3_fraction", "SE(2)": "m2"}.get(spec.pose_space, "m3")


def _evaluate_family(spec: DesignSpec, x) -> DesignEvaluation:
    """`evaluate_design` of a family other than the Stewart–Gough (see its Notes)."""
    cls = design_family(spec.family)[1]
    vals = _values(spec, x)
    unit = volume_unit(spec)
    try:
        model = build_robot(spec, vals)
    except GeometryError as e:
        gap = float(cls.design_infeasibility(vals)) if hasattr(cls, "design_infeasibility") else 0.0
        v = 10.0 + gap
        return DesignEvaluation(vals, False, False, v, 1.0, math.nan, math.nan, math.nan, 1.0 + v,
                                f"invalid geometry: {e}", volume_unit=unit)
    msgs = []
    v = 0.0
    p, R = required_poses(spec)
    chk = pose_checks(model, p, R, spec.payload_mass, spec.payload_com)
    frac = float(np.mean(~chk.feasible))
    if frac > 0:
        v += frac
        why = [f"{int(np.sum(~chk.reachable))} unreachable",
               f"{int(np.sum(chk.reachable & ~chk.within_limits))} outside the joint limits",
               f"{int(np.sum(chk.within_limits & (chk.dexterity <= _SINGULAR)))} singular",
               f"{int(np.sum(chk.within_limits & (chk.dexterity > _SINGULAR) & (chk.effort_ratio > 1)))} "
               "over the effort limits"]
        msgs.append(f"{100 * frac:.1f} % of the required poses are infeasible ({', '.join(why)})")
    dex = float(np.min(chk.dexterity))
    if spec.min_dexterity > 0 and dex < spec.min_dexterity:
        v += (spec.min_dexterity - dex) / spec.min_dexterity
        msgs.append(f"worst dexterity {dex:.3g} < {spec.min_dexterity:.3g}")
    ratio = float(np.max(chk.effort_ratio))
    feasible = v == 0.0
    vol = math.nan
    if feasible:
        vol = family_volume(spec, model)
    ev = DesignEvaluation(vals, True, feasible, v, frac, dex, math.nan, vol, 0.0, "; ".join(msgs),
                          effort_ratio=ratio, volume_unit=unit)
    return replace(ev, objective=_scalar(ev, spec.objective))


def family_volume(spec: DesignSpec, model) -> float:
    """Workspace size of a family's model (the ``"volume"`` objective): m³, m² (SE(2)) or a fraction of SO(3).

    SE(3) and R3: ``spec.search_box`` is cut into ``spec.workspace_resolution``³ equal cells; the
    volume is the number of cell centres where `pose_checks` (with the spec's payload) is
    feasible, at the home orientation, times the cell volume.

    SE(2): the area of the constant-orientation workspace at the home φ over the (x, y)
    ``search_box``, from the model's own ``workspace`` (`PlanarRPR.workspace`,
    ``workspace_resolution``² cells; the stroke limits).

    SO(3): the fraction of SO(3), by the Haar measure, of the orientation workspace of the
    model's own ``workspace`` (`SphericalRUS.workspace`: ``workspace_resolution``³ cells of
    rotation vectors about home with half-width ``spec.search_angle``; crank range, rod-joint
    cones).  The SE(2) and SO(3) sizes are kinematic: no effort limits.

    Parameters
    ----------
    spec : DesignSpec
        Of a family other than the Stewart–Gough (``search_box``, ``workspace_resolution``,
        payload).
    model : a registered model or Mechanism

    Returns
    -------
    float
        m³, m² or a fraction in [0, 1] (`volume_unit`).

    References
    ----------
    Taghirad §3.1 (constant-orientation and orientation workspaces).
    """
    from ..mechanism.registry import as_mechanism

    mech = as_mechanism(model)
    if spec.pose_space == "SO(3)":
        return float(mech.model.workspace(resolution=spec.workspace_resolution, max_angle=spec.search_angle).fraction)
    if spec.pose_space == "SE(2)":
        return float(mech.model.workspace(resolution=spec.workspace_resolution, bounds=spec.search_box).area)
    n = spec.workspace_resolution
    sb = spec.search_box
    h = (sb[:, 1] - sb[:, 0]) / n
    axes = [sb[d, 0] + h[d] * (np.arange(n) + 0.5) for d in range(3)]
    P = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    R0 = mech.home_embedded[1]
    chk = pose_checks(mech, P, np.broadcast_to(R0, (P.shape[0], 3, 3)), spec.payload_mass, spec.payload_com)
    return float(np.sum(chk.feasible) * np.prod(h))


_ATTR = {"dexterity": "worst_dexterity", "volume": "volume", "stiffness": "worst_stiffness"}
#: axis label and scale of each objective in tables and plots
_SHOW = {"dexterity": ("worst-case dexterity 1/κ(J_s)", 1.0), "volume": ("workspace volume [litre]", 1e3),
         "stiffness": ("worst eigen-stiffness [N/µm]", 1e-6)}
#: (table column, axis label, scale) of the volume objective per pose space (default: m³ shown in litres)
_VOLUME_SHOW = {"SE(2)": ("area_dm2", "workspace area at home φ [dm²]", 1e2),
                "SO(3)": ("SO3_percent", "orientation workspace [% of SO(3)]", 1e2)}


def _show(spec, name):
    if name == "volume" and spec.pose_space in _VOLUME_SHOW:
        return _VOLUME_SHOW[spec.pose_space][1:]
    return _SHOW[name]


def objective_value(evaluation: DesignEvaluation, name: str) -> float:
    """The value of one objective of an evaluated design (larger is better).

    Parameters
    ----------
    evaluation : DesignEvaluation
    name : str
        ``"dexterity"`` (worst 1/κ₂(J_s), dimensionless), ``"volume"`` (m³) or
        ``"stiffness"`` (worst length-scaled eigen-stiffness, N/m).

    Returns
    -------
    float
        NaN when it was not computed (design not built; volume of an infeasible design).

    Raises
    ------
    InvalidInputError
        Unknown objective name.

    References
    ----------
    Taghirad §3.1 (workspace), §4.8b (dexterity), §4.7 (stiffness).
    """
    if name not in _ATTR:
        raise InvalidInputError(f"objective must be one of {OBJECTIVES}; got {name!r}")
    return float(getattr(evaluation, _ATTR[name]))


def _scalar(e: DesignEvaluation, objective: str, floor: str | None = None, eps: float = math.nan) -> float:
    """f of a run (module docstring): −objective if admissible, else 1 + violation + floor shortfall."""
    short = 0.0
    if floor is not None:
        h = objective_value(e, floor)
        short = min(1.0, max(0.0, (eps - h) / eps)) if math.isfinite(h) else 1.0
    if e.feasible and short == 0.0:
        return -objective_value(e, objective)
    return 1.0 + e.violation + short


def pareto_front(evaluations, objectives=("volume", "dexterity")) -> list:
    """Non-dominated feasible designs for two maximised objectives, sorted by the first.

    Parameters
    ----------
    evaluations : iterable of DesignEvaluation
    objectives : (str, str)
        Names of `objective_value` (default workspace volume and worst dexterity).

    Returns
    -------
    list of DesignEvaluation
        A feasible design is kept unless another feasible one is at least as good in
        both objectives and better in one; duplicates (same two values) are kept once.

    Raises
    ------
    InvalidInputError
        Not two different objective names.

    References
    ----------
    Taghirad §3.1, §4.8b (workspace size and dexterity as competing design indices);
    Pareto dominance as in Deb et al. 2002.
    """
    objectives = tuple(objectives)
    if len(objectives) != 2 or objectives[0] == objectives[1] or any(o not in _ATTR for o in objectives):
        raise InvalidInputError(f"objectives must be two different names of {OBJECTIVES}; got {objectives!r}")
    a, b = objectives
    pts = [(objective_value(e, a), objective_value(e, b), e) for e in evaluations if e.feasible]
    out, seen = [], set()
    for x, y, e in pts:
        if (x, y) in seen:
            continue
        if not any(u >= x and w >= y and (u > x or w > y) for u, w, _ in pts):
            out.append((x, y, e))
            seen.add((x, y))
    return [e for _, _, e in sorted(out, key=lambda t: (t[0], t[1]))]


class _Aborted(Exception):
    """Raised in the optimiser threads when the batch evaluation failed."""


class _Batcher:
    """Gathers the population requests of concurrent optimiser threads into one executor batch.

    A batch is evaluated when every active run is waiting for one; it holds the runs'
    requests in run order, minus the designs already evaluated (by exact x), so its
    content does not depend on thread timing.
    """

    def __init__(self, spec, executor, labels, cache, evaluations, tick):
        self.fn = partial(evaluate_design, spec, parallel_kernels=executor.parallel_kernels)
        self.executor = executor
        self.labels = labels
        self.cv = threading.Condition()
        self.pending: dict = {}
        self.results: dict = {}
        self.active = set(range(len(labels)))
        self.error = None
        self.cache = cache  # x.tobytes() -> DesignEvaluation, shared by the steps
        self.evaluations = evaluations  # new evaluations, in evaluation order
        self.tick = tick

    def request(self, i, xs):
        with self.cv:
            self.pending[i] = xs
            self.cv.notify_all()
            while i not in self.results and self.error is None:
                self.cv.wait()
            if self.error is not None:
                raise _Aborted
            return self.results.pop(i)

    def done(self, i):
        with self.cv:
            self.active.discard(i)
            self.pending.pop(i, None)
            self.cv.notify_all()

    def serve(self):
        try:
            while True:
                with self.cv:
                    while self.active and not self.active <= set(self.pending):
                        self.cv.wait()
                    if not self.active:
                        return
                    batch = sorted(self.pending.items())
                    self.pending.clear()
                todo, keys = [], set()
                for i, xs in batch:
                    for x in xs:
                        k = x.tobytes()
                        if k not in self.cache and k not in keys:
                            keys.add(k)
                            todo.append((i, k, x))
                for (i, k, _), e in zip(todo, self.executor.map(self.fn, [x for _, _, x in todo]), strict=True):
                    e = replace(e, run=self.labels[i])
                    self.cache[k] = e
                    self.evaluations.append(e)
                self.tick()
                with self.cv:
                    for i, xs in batch:
                        self.results[i] = [self.cache[x.tobytes()] for x in xs]
                    self.cv.notify_all()
        except BaseException as e:
            with self.cv:
                self.error = e
                self.cv.notify_all()
            raise


@dataclass
class _RunPlan:
    label: str
    objective: str
    floor: str | None
    eps: float
    rng: np.random.Generator
    maxiter: int
    popsize: int
    init: object = "latinhypercube"
    records: list = field(default_factory=list)
    generations: int = 0
    message: str = ""
    error: BaseException | None = None

    def f(self, e):
        return _scalar(e, self.objective, self.floor, self.eps)

    def result(self) -> DesignRun:
        best = min(self.records, key=self.f) if self.records else None
        return DesignRun(self.label, self.objective, self.floor, self.eps, len(self.records), self.generations,
                         self.message, best)


def _run_concurrently(spec, plans, executor, cache, evaluations, tick):
    """Run the plans' differential evolutions in threads, their evaluations batched through the executor."""
    from scipy.optimize import differential_evolution

    batcher = _Batcher(spec, executor, [pl.label for pl in plans], cache, evaluations, tick)

    def run(i, pl):
        def workers(func, xs):  # scipy's map-like ``workers``: f of each x from the shared batch
            evs = batcher.request(i, [np.asarray(x, dtype=float) for x in xs])
            pl.records.extend(evs)
            return [pl.f(e) for e in evs]

        def callback(intermediate_result):
            pl.generations += 1

        try:
            res = differential_evolution(_objective, spec.bounds, args=(spec,), maxiter=pl.maxiter,
                                         popsize=pl.popsize, rng=pl.rng, workers=workers, updating="deferred",
                                         polish=False, init=pl.init, callback=callback)
            pl.message = str(res.message)
        except BaseException as e:  # re-raised in the calling thread
            pl.error = e
        finally:
            batcher.done(i)

    threads = [threading.Thread(target=run, args=(i, pl), daemon=True, name=f"design-{pl.label}")
               for i, pl in enumerate(plans)]
    for t in threads:
        t.start()
    try:
        batcher.serve()
    finally:
        for t in threads:
            t.join()
    for pl in plans:
        if pl.error is not None and not isinstance(pl.error, _Aborted):
            raise pl.error


def _objective(x, spec):
    return evaluate_design(spec, x).objective


def _warm_start(spec, pl, evaluations):
    """Initial population of an ε run: the best half so far for its own f, then a Latin hypercube."""
    from scipy.stats import qmc

    n = len(spec.bounds)
    size = max(5, pl.popsize * n)
    n_best = (size + 1) // 2
    ranked = sorted(evaluations, key=pl.f)[:n_best]
    lo, hi = np.array(spec.bounds).T
    lhs = qmc.scale(qmc.LatinHypercube(d=n, rng=pl.rng).random(size - len(ranked)), lo, hi)
    own = np.array([[e.values[k] for k in spec.variable_names] for e in ranked]).reshape(-1, n)
    return np.vstack([own, lhs])


def optimise_design(spec: DesignSpec, *, executor=None, progress=None) -> DesignResult:
    """Best design and Pareto front by differential evolution and the ε-constraint method (seeded).

    Parameters
    ----------
    spec : DesignSpec
        Requirements, variables, the [optimiser] budget of the single-objective runs and
        the [front] objectives, levels and budget of the ε runs.
    executor : Executor, optional, keyword-only
        Evaluates every batch of designs of every run (default local).
    progress : callable, optional, keyword-only
        Called with the fraction of the planned generations done.

    Returns
    -------
    DesignResult
        ``best`` for the spec's objective, ``pareto`` for ``spec.front_objectives``,
        ``runs`` and ``levels`` (module docstring).

    Raises
    ------
    InvalidInputError
        ``spec`` is not a `DesignSpec`.

    References
    ----------
    Taghirad §3.1, §4.8b; scipy.optimize.differential_evolution (Storn & Price 1997);
    ε-constraint method: Haimes, Lasdon & Wismer 1971.
    """
    from ..executors import LocalExecutor

    if not isinstance(spec, DesignSpec):
        raise InvalidInputError(f"spec must be a DesignSpec; got {type(spec).__name__}")
    ex = LocalExecutor() if executor is None else executor
    g1, g2 = spec.front_objectives
    singles = list(dict.fromkeys((spec.objective, g1, g2)))
    # every single-objective run starts from the seed's Latin hypercube: the run of the
    # spec's objective is exactly the single-objective optimisation of that objective
    plans = [_RunPlan(o, o, None, math.nan, np.random.default_rng(spec.seed), spec.maxiter, spec.popsize)
             for o in singles]
    n_batches = spec.maxiter + 1 + (spec.front_maxiter + 1 if spec.front_levels else 0)
    done = [0]

    def tick():
        done[0] += 1
        if progress is not None:
            progress(min(1.0, done[0] / n_batches))

    cache, evaluations = {}, []
    _run_concurrently(spec, plans, ex, cache, evaluations, tick)
    feas = [e for e in evaluations if e.feasible]
    levels = ()
    if spec.front_levels and feas:
        top = max(feas, key=lambda e: (objective_value(e, g1), objective_value(e, g2)))
        lo, hi = objective_value(top, g2), max(objective_value(e, g2) for e in feas)
        if hi > lo:
            K = spec.front_levels
            levels = tuple(lo + (k + 1) * (hi - lo) / (K + 1) for k in range(K))
            seeds = np.random.SeedSequence(spec.seed).spawn(K)
            eps_plans = [_RunPlan(f"eps-{k + 1}", g1, g2, eps, np.random.default_rng(seeds[k]),
                                  spec.front_maxiter, spec.front_popsize) for k, eps in enumerate(levels)]
            for pl in eps_plans:
                pl.init = _warm_start(spec, pl, evaluations)
            _run_concurrently(spec, eps_plans, ex, cache, evaluations, tick)
            plans += eps_plans
    if progress is not None:
        progress(1.0)
    best = min(evaluations, key=lambda e: e.objective)
    main = plans[0]
    return DesignResult(spec, evaluations, best, pareto_front(evaluations, spec.front_objectives),
                        main.generations, main.message, [pl.result() for pl in plans], levels)


def _clean(o):
    if isinstance(o, float) and not math.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_clean(v) for v in o]
    return o


def write_design_report(result: DesignResult, output_dir, *, overwrite=False) -> list[Path]:
    """Write the best and the Pareto designs as robot TOML files, a summary and a Pareto plot.

    Parameters
    ----------
    result : DesignResult
    output_dir : path
        Created if missing.
    overwrite : bool, keyword-only
        Replace files of the same names (otherwise `FileExistsError`, nothing written).

    Returns
    -------
    list of Path
        ``best.toml`` (if the best design is built), ``pareto-NN.toml`` (the front by
        increasing primary objective), ``summary.json`` (runs, ε levels, every front
        design with its objectives and run), ``summary.txt``, ``pareto.png`` (feasible
        designs, the front coloured by run, the ε levels).

    References
    ----------
    Taghirad §3.1, §4.8b; Haimes, Lasdon & Wismer 1971 (ε-constraint front).
    """
    from ..model.io import save_robot

    out = Path(output_dir)
    names = (["best.toml"] if result.best.built else []) + [f"pareto-{i + 1:02d}.toml"
                                                             for i in range(len(result.pareto))]
    names += ["summary.json", "summary.txt", "pareto.png"]
    files = [out / n for n in names]
    if not overwrite:
        clash = [str(f) for f in files if f.exists()]
        if clash:
            raise FileExistsError(f"{', '.join(clash)} exist; pass overwrite=True (CLI --overwrite) or another -o")
    out.mkdir(parents=True, exist_ok=True)
    k = 0
    if result.best.built:
        save_robot(build_robot(result.spec, result.best.values), files[0], overwrite=True)
        k = 1
    for i, e in enumerate(result.pareto):
        save_robot(build_robot(result.spec, e.values), files[k + i], overwrite=True)
    spec = result.spec
    g1, g2 = spec.front_objectives
    eps_of = {r.label: r.epsilon for r in result.runs}

    def front_entry(i, e):
        return {"file": f"pareto-{i + 1:02d}.toml", g1: objective_value(e, g1), g2: objective_value(e, g2),
                "epsilon": eps_of.get(e.run, math.nan), **e.to_dict()}

    summary = {"spec": spec.name, "source": spec.source, "seed": spec.seed, "objective": spec.objective,
               "n_evaluations": len(result.evaluations),
               "n_feasible": sum(e.feasible for e in result.evaluations), "n_generations": result.n_generations,
               "optimiser_message": result.message, "best": result.best.to_dict(),
               "top_feasible": [e.to_dict() for e in sorted((e for e in result.evaluations if e.feasible),
                                                            key=lambda e: e.objective)[:5]],
               "front": {"method": "epsilon-constraint (Haimes, Lasdon & Wismer 1971)", "objectives": [g1, g2],
                         "maximised": g1, "floored": g2, "levels": list(result.levels),
                         "runs": [r.to_dict() for r in result.runs]},
               "pareto": [front_entry(i, e) for i, e in enumerate(result.pareto)]}
    atomic_write(files[-3], lambda fh: fh.write(json.dumps(_clean(summary), indent=2) + "\n"), text=True)
    atomic_write(files[-2], lambda fh: fh.write(summary_table(result) + "\n"), text=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    (lx, sx), (ly, sy) = _show(spec, g1), _show(spec, g2)
    fig, ax = plt.subplots(figsize=(7.0, 5.0))
    fe = [e for e in result.evaluations if e.feasible]
    ax.scatter([objective_value(e, g1) * sx for e in fe], [objective_value(e, g2) * sy for e in fe], s=10, c="0.7",
               label=f"feasible designs ({len(fe)})")
    ax.plot([objective_value(e, g1) * sx for e in result.pareto], [objective_value(e, g2) * sy for e in result.pareto],
            "-", color="0.2", lw=1.0, label=f"Pareto front ({len(result.pareto)})")
    for j, r in enumerate(result.runs):
        pts = [e for e in result.pareto if e.run == r.label]
        if pts:
            name = f"from {r.label}" + ("" if r.floor is None else f" ({g2} ≥ {r.epsilon * sy:.3g})")
            ax.scatter([objective_value(e, g1) * sx for e in pts], [objective_value(e, g2) * sy for e in pts],
                       s=36, color=f"C{j % 10}", edgecolors="k", linewidths=0.5, zorder=3, label=name)
    for k, eps in enumerate(result.levels):
        ax.axhline(eps * sy, color="0.4", ls=":", lw=0.8)
        ax.annotate(f"ε{k + 1}", (1.0, eps * sy), xycoords=("axes fraction", "data"), xytext=(2, 0),
                    textcoords="offset points", va="center", fontsize=8, color="0.3")
    ax.set_xlabel(lx)
    ax.set_ylabel(ly)
    ax.set_title(f"{spec.name}: {len(result.evaluations)} designs, {len(result.levels)} ε levels")
    ax.legend(fontsize=7)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    atomic_write(files[-1], lambda fh: fh.write(buf.getvalue()))
    return files


def summary_table(result: DesignResult) -> str:
    """A plain-text table of the best design, the Pareto front (with each design's run) and the runs.

    Parameters
    ----------
    result : DesignResult

    Returns
    -------
    str

    References
    ----------
    Taghirad §3.1, §4.8b; Haimes, Lasdon & Wismer 1971 (ε-constraint front).
    """
    sg = result.spec.family == SG_FAMILY
    cols = list(DESIGN_QUANTITIES) if sg else list(result.spec.variable_names)
    vcol, _, vscale = _VOLUME_SHOW.get(result.spec.pose_space, ("volume_L", "", 1e3))
    head = ["design", "run", *cols, vcol, "worst_dex", "worst_k_N/µm" if sg else "max_effort/limit"]
    rows = []
    for name, e in [("best", result.best)] + [(f"pareto-{i + 1:02d}", e) for i, e in enumerate(result.pareto)]:
        last = e.worst_stiffness / 1e6 if sg else e.effort_ratio
        rows.append([name, e.run, *(f"{e.values[c]:.4g}" for c in cols), f"{vscale * e.volume:.4g}",
                     f"{e.worst_dexterity:.4g}", f"{last:.4g}"])
    w = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w[i]) for i, h in enumerate(head))]
    lines += ["  ".join(c.ljust(w[i]) for i, c in enumerate(r)) for r in rows]
    g1, g2 = result.spec.front_objectives
    lines.append("")
    lines.append(f"Pareto front: {len(result.pareto)} designs, max {g1} vs max {g2} (ε-constraint); runs:")
    for r in result.runs:
        what = f"max {r.objective}" + ("" if r.floor is None else f" s.t. {r.floor} ≥ {r.epsilon:.4g}")
        lines.append(f"  {r.label:<10} {what}: {r.n_evaluations} designs, {r.n_generations} generations")
    if result.spec.front_levels and not result.levels:
        lines.append(f"  no ε runs: the single-objective runs found no feasible trade-off between {g1} and {g2}")
    status = "meets the spec" if result.best.feasible else f"does NOT meet the spec: {result.best.message}"
    return "\n".join(lines) + f"\n\nbest design {status}"
