"""Measurement pose planning for kinematic calibration (beyond the book: issue 18; Taghirad §3.3 eq. 13).

A calibration is only as good as its measurement poses: the identified parameters θ̂ have the
covariance (Aᵀ A)⁻¹ of the whitened scaled identification Jacobian A of the chosen poses
(`identify.identification_jacobian`, `observability.observability`), so the poses should make A
"large" in the sense of one of the observability indices O1–O5 (Sun & Hollerbach 2008).
`plan_poses` chooses ``n`` poses among random *feasible* candidates:

1. **candidates** — poses around the home pose drawn uniformly in a box of offsets (`default_bounds`:
   ±half the smallest actuator stroke in x, y and z for prismatic actuators, else ±half the home
   distance, shrunk until a quarter of the box is feasible, and ±15° per component of the rotation
   vector), kept only where `Mechanism.inverse_kinematics(pose).within_limits`
   holds (for the Stewart–Gough platform `kinematics.feasibility`: stroke, passive-joint cones, leg
   collisions);
2. **blocks** — for every candidate k, the whitened scaled rows Bₖ = Wₖ Aₖ diag(scale) (r × F) of the
   noiseless measurement at the nominal θ₀ (the measured pose is the commanded one), computed once;
3. **greedy forward pass** — D-optimal: add the candidate that maximises log det(H + Bₖᵀ Bₖ), H = ε I +
   Σ_chosen Bᵀ B (the small ridge ε only matters until H has full rank), by the determinant lemma
   det(H + BᵀB) = det H · det(I_r + B H⁻¹ Bᵀ) on r × r matrices;
4. **exchange pass** (DETMAX-like, Mitchell 1974) — on the chosen index: try adding one of a short
   list of candidates (the best by the D increment and by the gain along H's weakest direction) and
   removing the chosen pose whose removal hurts least; a swap is kept only when the index improves,
   so the result is never worse than the greedy pass.

The index is evaluated on the F × F information matrix H = AᵀA (σᵢ² = eigenvalues of H); the reported
values come from the engine's `observability` (SVD of the stacked A).  `write_plan` writes the plan as
a measurement CSV ready for the tracker.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..exceptions import InvalidInputError
from ..mechanism.pose_space import PoseSpace
from .identify import MeasurementSet, Noise, identification_jacobian, predicted_poses
from .observability import INDICES, indices_of, observability
from .parameters import ParameterModel, parameter_model

__all__ = ["PosePlan", "plan_poses", "write_plan", "default_bounds", "sample_feasible_poses",
           "nominal_measurements", "candidate_blocks", "RANDOM_DRAWS"]

#: random subsets of the candidates whose median index is the plan's comparison (`PosePlan.random_value`)
RANDOM_DRAWS = 20
#: H counts as full rank when λ_min > FULL_RANK λ_max (σ_min / σ_max > 3e-8; the eigenvalues of H are
#: accurate to ~1e-16 λ_max); the plan itself is checked by the engine's SVD (`observability`)
FULL_RANK = 1e-15
#: the largest candidate pool (its blocks take r · F · 8 bytes each: 100 MB at 50 000 for the hexapod)
MAX_CANDIDATES = 50_000
#: `default_bounds` shrinks its box until this fraction of random poses in it is feasible
FEASIBLE_FRACTION = 0.25
_ROT_DEFAULT = math.radians(15.0)  # rad, default half-width of each rotation-vector component


@dataclasses.dataclass(frozen=True, eq=False)
class PosePlan:
    """Result record of `plan_poses`.

    Attributes
    ----------
    parameters : ParameterModel
        The parameters the plan identifies (its free mask).
    position : ndarray (n, 3)
        O_B in {A} of the planned poses, m.
    rotation : ndarray (n, 3, 3)
        ᴬR_B of the planned poses.
    readings : ndarray (n, n_joints)
        Commanded actuated-joint readings: the nominal inverse kinematics (m or rad).
    index : str
        The criterion, one of O1–O5.
    value : float
        Its value for the planned poses (whitened scaled Jacobian of the noiseless measurements at θ₀).
    greedy_value : float
        Its value after the greedy pass alone (``value ≥ greedy_value``).
    random_value : float
        The median of its value over `RANDOM_DRAWS` random subsets of n feasible candidates.
    indices, random_indices : dict
        All of O1–O5 and the condition number for the plan and for the median random subset.
    candidates : int
        Feasible candidates the plan chose from.
    draws : int
        Random poses drawn to find them.
    bounds : ndarray (k, 2)
        The sampling box of offsets from home (x, y, z in m, then rx, ry, rz in rad on SE(3)).
    chosen : ndarray (n,) int
        Positions of the planned poses among the candidates.
    exchanges : int
        Swaps accepted by the exchange pass.
    method : str
    noise : Noise or None
    """

    parameters: ParameterModel
    position: np.ndarray
    rotation: np.ndarray
    readings: np.ndarray
    index: str
    value: float
    greedy_value: float
    random_value: float
    indices: dict
    random_indices: dict
    candidates: int
    draws: int
    bounds: np.ndarray
    chosen: np.ndarray
    exchanges: int
    method: str
    noise: Noise | None

    def __len__(self):
        return self.position.shape[0]

    def measurements(self) -> MeasurementSet:
        """The noiseless measurements of the nominal robot at the planned poses (`nominal_measurements`)."""
        return nominal_measurements(self.parameters, self.position, self.rotation)

    def summary(self) -> dict:
        """JSON-ready summary: the criterion, its value against random poses, the counts."""
        return {"poses": len(self), "index": self.index, "value": self.value, "greedy_value": self.greedy_value,
                "random_value": self.random_value,
                "ratio_to_random": self.value / self.random_value if self.random_value > 0 else None,
                "indices": dict(self.indices), "random_indices": dict(self.random_indices),
                "candidates": self.candidates, "draws": self.draws, "exchanges": self.exchanges,
                "method": self.method, "noise": None if self.noise is None else dataclasses.asdict(self.noise),
                "free_parameters": int(np.sum(self.parameters.free)),
                "bounds": self.bounds.tolist()}


# ----------------------------------------------------------------------------- candidates
def default_bounds(mech) -> np.ndarray:
    """The default sampling box of `plan_poses`: (k, 2) offsets [lo, hi] from the home pose.

    x, y, z: ± h, starting from half the smallest actuator stroke (prismatic actuators; m) or half the
    distance of the home position from O_A (revolute; at least L = `Mechanism.length_scale`), halved
    (at most 6 times) until at least `FEASIBLE_FRACTION` of 256 seeded random poses of the box are
    feasible; on SE(3) also rx, ry, rz: ± 15° (rad) per rotation-vector component.
    """
    L = mech.length_scale
    p0 = np.asarray(mech.home_embedded[0], dtype=float)
    h = max(0.5 * float(np.linalg.norm(p0)), L)
    if mech.actuator_kind == "prismatic":
        ql = np.asarray(mech.q_limits, dtype=float)
        stroke = ql[:, 1] - ql[:, 0]
        if np.all(np.isfinite(stroke)):
            h = 0.5 * float(np.min(stroke))
    rot = [[-_ROT_DEFAULT, _ROT_DEFAULT]] * 3 if mech.pose_space is PoseSpace.SE3 else []
    for _ in range(7):
        box = np.array([[-h, h]] * 3 + rot, dtype=float)
        _, _, ok = _feasible_draws(mech, box, 256, np.random.default_rng(0))
        if ok.mean() >= FEASIBLE_FRACTION:
            break
        h *= 0.5
    return box


def _feasible_draws(mech, b, m, rng):
    """m uniform poses of the box b (offsets from home) and their feasibility: (p, R, ok)."""
    from ..spatial import so3

    p0, R0 = mech.home_embedded
    u = rng.uniform(b[:, 0], b[:, 1], (m, b.shape[0]))
    p = p0 + u[:, :3]
    R = so3.exp(u[:, 3:]) @ R0 if b.shape[0] == 6 else np.broadcast_to(R0, (m, 3, 3)).copy()
    native = (p, R) if mech.pose_space is PoseSpace.SE3 else p
    ik = mech.inverse_kinematics(native)
    ok = np.asarray(ik.within_limits, dtype=bool).reshape(m, -1).all(axis=1)
    ok &= np.asarray(ik.reachable, dtype=bool).reshape(m, -1).all(axis=1)
    return p, R, ok


def _check_bounds(mech, bounds) -> np.ndarray:
    k = 6 if mech.pose_space is PoseSpace.SE3 else 3
    if bounds is None:
        return default_bounds(mech)
    try:
        b = np.array(bounds, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"bounds must be a ({k}, 2) array of [lo, hi] offsets from home; got {bounds!r}") \
            from None
    if b.shape != (k, 2) or not np.all(np.isfinite(b)) or np.any(b[:, 0] > b[:, 1]):
        raise InvalidInputError(f"bounds must be a ({k}, 2) array of finite [lo, hi] offsets from home with lo ≤ hi "
                                f"(x, y, z in m{', rx, ry, rz in rad' if k == 6 else ''}); got shape {b.shape}")
    return b


def sample_feasible_poses(mech, count: int, *, bounds=None, rng=None, max_draws: int | None = None):
    """Random feasible poses around home: uniform offsets in ``bounds``, rejected where a limit is violated.

    Parameters
    ----------
    mech : Mechanism (SE(3) or R³ pose space) or a family model
    count : int
        Feasible poses wanted.
    bounds : array_like (k, 2), optional
        Offsets [lo, hi] from the home pose: x, y, z (m) and, on SE(3), rx, ry, rz (rad; the rotation
        exp([r]×) is applied on the left of the home rotation, in {A}).  Default `default_bounds`.
    rng : numpy Generator or seed, optional
    max_draws : int, optional
        Stop after this many draws (default 50 · count + 1000).

    Returns
    -------
    p : ndarray (N, 3)
        O_B in {A}, m (N ≤ count: fewer when the draws ran out).
    R : ndarray (N, 3, 3)
        ᴬR_B.
    draws : int
        Poses drawn.
    """
    from ..mechanism import Mechanism, as_mechanism

    mech = mech if isinstance(mech, Mechanism) else as_mechanism(mech)
    if mech.pose_space not in (PoseSpace.SE3, PoseSpace.R3):
        raise InvalidInputError(f"pose sampling for calibration needs an SE(3) or R³ pose space; the "
                                f"{mech.architecture} moves on {mech.pose_space.label}")
    if isinstance(count, bool) or not isinstance(count, int | np.integer) or count < 0:
        raise InvalidInputError(f"count must be an integer ≥ 0; got {count!r}")
    b = _check_bounds(mech, bounds)
    rng = np.random.default_rng(rng)
    limit = 50 * int(count) + 1000 if max_draws is None else int(max_draws)
    ps, Rs, got, draws = [], [], 0, 0
    while got < count and draws < limit:
        m = min(max(2 * (count - got), 64), limit - draws)
        p, R, ok = _feasible_draws(mech, b, m, rng)
        draws += m
        ps.append(p[ok])
        Rs.append(R[ok])
        got += int(ok.sum())
    p = np.concatenate(ps)[:count] if ps else np.zeros((0, 3))
    R = np.concatenate(Rs)[:count] if Rs else np.zeros((0, 3, 3))
    return np.ascontiguousarray(p), np.ascontiguousarray(R), draws


def nominal_measurements(pm: ParameterModel, p, R) -> MeasurementSet:
    """Noiseless measurements of the nominal robot θ₀ at platform poses (p (N, 3), R (N, 3, 3)) in {A}.

    The readings are the nominal inverse kinematics (eq. 13 for the Stewart–Gough legs) minus the
    nominal joint offsets, the measured tool pose is ᵂG_A ᴬG_B ᴮG_T of θ₀ (`identify.predicted_poses`).
    """
    from .identify import _ik

    p = np.ascontiguousarray(p, dtype=float)
    R = np.ascontiguousarray(R, dtype=float)
    Q, ok = _ik(pm, pm.nominal, p, R)
    if not ok.all():
        raise InvalidInputError(f"a limb cannot close at pose {int(np.flatnonzero(~ok)[0])}")
    pos, rot = predicted_poses(pm, pm.nominal, p, R)
    se3 = pm.mechanism.pose_space is PoseSpace.SE3
    N = p.shape[0]
    return MeasurementSet(Q - pm.offsets(pm.nominal), pos, rot if se3 else None,
                          tuple(f"pose{k + 1}" for k in range(N)), np.zeros(N, int))


def candidate_blocks(pm: ParameterModel, p, R, *, method: str = "inverse", noise: Noise | None = None):
    """Whitened scaled identification rows per pose, (N, r, F): Bₖ = Wₖ Aₖ[:, free] diag(scale[free]).

    A and W are `identify.identification_jacobian` of the noiseless measurements at θ₀
    (`nominal_measurements`); stacking Bₖ over the chosen poses gives the Jacobian whose SVD
    `observability` analyses.
    """
    ms = nominal_measurements(pm, p, R)
    kw = {"p_AB": np.ascontiguousarray(p, float), "R_AB": np.ascontiguousarray(R, float)} \
        if method == "forward" else {}
    _, A, W = identification_jacobian(pm, pm.nominal, ms, method=method, noise=noise, **kw)
    free = np.flatnonzero(pm.free)
    return np.einsum("kij,kjp->kip", W, A[:, :, free] * pm.scale[free])


# ----------------------------------------------------------------------------- indices on H = AᵀA
def _index_of_H(H, index: str, M: int):
    """The index ``index`` (O1–O5) of information matrices H (..., F, F) of M rows; 0 where H is not full rank."""
    lam = np.linalg.eigvalsh(H)
    lmax = lam[..., -1]
    full = lam[..., 0] > FULL_RANK * lmax
    s = np.sqrt(np.maximum(lam, 1e-300))
    smin, smax = s[..., 0], s[..., -1]
    if index == "O1":
        v = np.exp(np.mean(np.log(s), axis=-1)) / math.sqrt(M)
    elif index == "O2":
        v = smin / smax
    elif index == "O3":
        v = smin
    elif index == "O4":
        v = smin * smin / smax
    else:
        v = 1.0 / np.sum(1.0 / s, axis=-1)
    return np.where(full, v, 0.0)


def _logdet_gain(B, Hinv):
    """log det(I_r + Bₖ H⁻¹ Bₖᵀ) for every candidate (K,)."""
    K, r, F = B.shape
    T = (B.reshape(K * r, F) @ Hinv).reshape(K, r, F)
    G = T @ B.transpose(0, 2, 1)
    G = G + np.eye(r)
    sign, ld = np.linalg.slogdet(G)
    return np.where(sign > 0, ld, -np.inf)


def _greedy(B, n, ridge):
    K, r, F = B.shape
    H = ridge * np.eye(F)
    chosen = []
    avail = np.ones(K, dtype=bool)
    for _ in range(n):
        g = _logdet_gain(B, np.linalg.inv(H))
        g[~avail] = -np.inf
        k = int(np.argmax(g))
        chosen.append(k)
        avail[k] = False
        H = H + B[k].T @ B[k]
    return np.array(chosen)


def _info(B, idx):
    Bs = B[idx]
    return np.einsum("kri,krj->ij", Bs, Bs)


def _exchange(B, chosen, index, M, *, shortlist=8, removals=3, max_swaps=None):
    """DETMAX-like exchange on ``index``: (chosen, swaps), never worse than the start.

    Each round adds a candidate j from a short list (the best ``shortlist`` by the D increment and by
    the gain along H's weakest eigenvector) and removes a chosen pose from a short list (the ``removals``
    least costly by the D decrement and by the loss along the weakest eigenvector of H + Bⱼᵀ Bⱼ); the
    swap is made when the exact index (eigenvalues of the new H) improves.
    """
    K, r, F = B.shape
    chosen = np.array(chosen)
    n = chosen.size
    max_swaps = 2 * n if max_swaps is None else max_swaps
    H = _info(B, chosen)
    f = float(_index_of_H(H, index, M))
    swaps = 0
    while swaps < max_swaps:
        avail = np.ones(K, dtype=bool)
        avail[chosen] = False
        lam, V = np.linalg.eigh(H)
        if not lam[0] > FULL_RANK * lam[-1]:
            break
        g = _logdet_gain(B, np.linalg.inv(H))
        weak = np.sum((B @ V[:, 0]) ** 2, axis=1)  # gain along H's weakest direction
        g[~avail] = -np.inf
        weak[~avail] = -np.inf
        short = dict.fromkeys([*np.argsort(-g)[:shortlist].tolist(), *np.argsort(-weak)[:shortlist].tolist()])
        done = False
        Bc = B[chosen]
        for j in short:
            Hj = H + B[j].T @ B[j]
            lj, Vj = np.linalg.eigh(Hj)
            Gi = Bc @ np.linalg.inv(Hj) @ Bc.transpose(0, 2, 1)  # (n, r, r)
            sign, ld = np.linalg.slogdet(np.eye(r) - Gi)
            dloss = np.where(sign > 0, -ld, np.inf)  # D decrement of removing i
            wloss = np.sum((Bc @ Vj[:, 0]) ** 2, axis=1)
            rem = np.array(list(dict.fromkeys([*np.argsort(dloss)[:removals].tolist(),
                                                *np.argsort(wloss)[:removals].tolist()])))
            Hji = Hj[None] - np.einsum("kri,krj->kij", Bc[rem], Bc[rem])
            vals = _index_of_H(Hji, index, M)
            t = int(np.argmax(vals))
            if vals[t] > f * (1.0 + 1e-9):
                chosen[rem[t]] = j
                done = True
                break
        if not done:
            break
        H = _info(B, chosen)  # recomputed: no drift from the rank updates
        f = float(_index_of_H(H, index, M))
        swaps += 1
    return chosen, swaps


def _stacked_indices(pm, B, idx):
    obs = observability(pm, B[idx].reshape(-1, B.shape[2]))
    return obs


def plan_poses(robot_or_pm, n: int, *, candidates: int = 2000, index: str = "O1", method: str = "inverse",
               noise: Noise | None = None, rng=None, bounds=None) -> PosePlan:
    """Choose ``n`` feasible measurement poses that maximise an observability index (module docstring).

    Parameters
    ----------
    robot_or_pm : family model, `Mechanism` or `ParameterModel`
        The nominal robot; a `ParameterModel` fixes the frames and the free parameters (default: all
        limb parameters of `parameter_model`).
    n : int
        Measurement poses to plan; n · r ≥ F (r residuals per pose: n_joints for the inverse method,
        the pose-space dimension for the forward method; F free parameters).
    candidates : int, keyword-only
        Feasible candidate poses to choose from (drawn until this many are found, at most 50×
        as many draws; at most `MAX_CANDIDATES`).
    index : {"O1", "O2", "O3", "O4", "O5"}, keyword-only
        The criterion (`observability` docstring; O1 is D-optimality).
    method : {"inverse", "forward"}, keyword-only
        The identification method whose Jacobian is planned for.
    noise : Noise, optional, keyword-only
        The measurement noise that whitens the rows (default: unit weights, 1 m ↔ 1/L rad).
    rng : numpy Generator or seed, optional, keyword-only
    bounds : array_like (k, 2), optional, keyword-only
        The sampling box (`sample_feasible_poses`; default `default_bounds`).

    Returns
    -------
    PosePlan

    Raises
    ------
    InvalidInputError
        A bad argument; fewer feasible candidates than n; n too small for the free parameters; free
        parameters that no pose can identify (named: a redundant selection).

    References
    ----------
    Taghirad §3.3 eq. (13) (the inverse kinematics behind the identification Jacobian); Sun & Hollerbach,
    ICRA 2008 (indices O1–O5); Mitchell, Technometrics 16 (1974) (DETMAX exchange); beyond the book: issue 18.
    """
    pm = robot_or_pm if isinstance(robot_or_pm, ParameterModel) else parameter_model(robot_or_pm)
    if index not in INDICES:
        raise InvalidInputError(f"index must be one of {', '.join(INDICES)}; got {index!r}")
    if method not in ("inverse", "forward"):
        raise InvalidInputError(f"method must be 'inverse' or 'forward'; got {method!r}")
    for nm, v in (("n", n), ("candidates", candidates)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 1:
            raise InvalidInputError(f"{nm} must be an integer ≥ 1; got {v!r}")
    if noise is not None and not isinstance(noise, Noise):
        raise InvalidInputError(f"noise must be a calibration.Noise or None; got {type(noise).__name__}")
    mech = pm.mechanism
    r = pm.n_limbs if method == "inverse" else mech.m
    F = int(np.sum(pm.free))
    if F == 0:
        raise InvalidInputError("no free parameter to identify: free selects none")
    if n * r < F:
        raise InvalidInputError(f"n = {n} poses give {n * r} equations ({r} per pose, {method} method) for {F} free "
                                f"parameters: plan at least {math.ceil(F / r)} poses")
    if candidates < n:
        raise InvalidInputError(f"candidates = {candidates} is fewer than n = {n}")
    if candidates > MAX_CANDIDATES:
        raise InvalidInputError(f"candidates = {candidates} exceeds {MAX_CANDIDATES} (the per-candidate blocks are "
                                "kept in memory); a few thousand are plenty")
    rng = np.random.default_rng(rng)
    b = _check_bounds(mech, bounds)
    p, R, draws = sample_feasible_poses(mech, int(candidates), bounds=b, rng=rng)
    K = p.shape[0]
    if K < n:
        raise InvalidInputError(f"only {K} of {draws} random poses in the sampling box are feasible, fewer than "
                                f"n = {n}: widen bounds or lower n")
    B = candidate_blocks(pm, p, R, method=method, noise=noise)
    M = n * r
    Hpool = np.einsum("kri,krj->ij", B, B)
    pool = observability(pm, B.reshape(-1, F))
    if pool.redundant:
        obs = pool
        raise InvalidInputError("the free parameters cannot all be identified from any of the candidate poses: "
                                f"{obs.redundancy_text()}; leave those out of the free parameters")
    ridge = 1e-6 * float(np.trace(Hpool)) / (F * K)
    chosen = _greedy(B, n, ridge)
    greedy_obs = _stacked_indices(pm, B, chosen)
    chosen_x, swaps = _exchange(B, chosen, index, M)
    obs = _stacked_indices(pm, B, chosen_x)
    if obs.redundant:
        raise InvalidInputError(f"the {n} planned poses cannot identify every free parameter "
                                f"({obs.redundancy_text()}): plan more poses")
    g_val = _obs_value(greedy_obs, index)
    val = _obs_value(obs, index)
    if val < g_val:  # the exchange only accepts improvements of the H-based index; keep the better by the SVD
        chosen_x, obs, val, swaps = chosen, greedy_obs, g_val, 0
    rand = []
    for _ in range(RANDOM_DRAWS):  # the engine's indices on σ = √eig(AᵀA) of random subsets
        lam_r = np.clip(np.linalg.eigvalsh(_info(B, rng.choice(K, n, replace=False))), 0.0, None)
        full = lam_r[0] > FULL_RANK * lam_r[-1]
        ir = indices_of(np.sqrt(lam_r), M) if full else dict.fromkeys(INDICES, 0.0)
        ir["condition"] = float(np.sqrt(lam_r[-1] / lam_r[0])) if full else float("inf")
        rand.append((float(ir[index]), ir))
    rand.sort(key=lambda t: t[0])
    med = rand[len(rand) // 2]
    ms = nominal_measurements(pm, p[chosen_x], R[chosen_x])
    return PosePlan(pm, p[chosen_x].copy(), R[chosen_x].copy(), ms.readings.copy(), index, val, g_val,
                    float(med[0]), dict(obs.indices), dict(med[1]), K, draws, b, chosen_x.copy(), swaps, method,
                    noise)


def _obs_value(obs, index):
    return float(obs.indices[index]) if not obs.redundant else 0.0


# ----------------------------------------------------------------------------- output
def write_plan(plan: PosePlan, path, overwrite: bool = False):
    """Write ``plan`` as a measurement CSV ready for the tracker (`measurements.write_measurements`).

    Columns: a label, the commanded readings (the nominal inverse kinematics, m or rad) and the nominal
    tool pose in the tracker's frame {W} (position m, rotation vector rad) — to be replaced with the
    measured pose at each commanded reading.  Returns the path written; never replaces a file unless
    ``overwrite`` (`_files.OutputError`).

    References
    ----------
    Beyond the book: issue 18 (the measurement file of docs/calibration.md).
    """
    from .measurements import write_measurements

    ms = plan.measurements()
    pm = plan.parameters
    joints = "leg lengths (m)" if pm.mechanism.actuator_kind == "prismatic" else "joint angles (rad)"
    comment = (f"calibration poses planned by parallel-robots ({len(plan)} poses, index {plan.index} = "
               f"{plan.value:.6g}; random feasible poses: {plan.random_value:.6g}).\n"
               f"The reading columns are the commanded {joints}: command them as they are.\n"
               "The pose columns hold the NOMINAL tool pose in the tracker frame {W} (position m, rotation vector "
               "rad): replace them with the measured pose at each commanded reading before calibrating.")
    return write_measurements(path, ms.readings, ms.position, ms.rotation, labels=list(ms.labels),
                              orientation="rotvec", overwrite=overwrite, header_comment=comment)
