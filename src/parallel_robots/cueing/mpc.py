"""MPC (optimal) washout on the robot's real workspace (beyond the book: motion simulators, issue 19).

The classical washout (`cueing.washout`) shapes the cue with fixed filters and fixed soft limits.  The MPC
washout instead chooses, at every telemetry sample, the platform accelerations over a short horizon that
minimise what the pilot would *perceive* as wrong, subject to the robot's own actuator limits, and applies the
first of them (receding horizon; Dagdelen et al. 2009, Telban & Cardullo 2005 for the human-centred cost).

Model (linear, decoupled per axis, small angles, discretised exactly — zero-order hold — at the telemetry
period dt)
----------------------------------------------------------------------------------------------------------
* platform, per kept cue component c ∈ (x, y, z, roll, pitch, yaw) of `cueing.clamp` (a family keeps its pose
  space's, `cue_pose_components`): a double integrator, state (X_c, Ẋ_c), input its acceleration u_c
  (translation d in {A}, m; Euler angles roll φ, pitch θ, yaw ψ, rad, ᴬR_B = R_z(ψ) R_y(θ) R_x(φ) ᴬR_B,home);
* platform cues (the linearisation of `cueing.pipeline.platform_cues` at the neutral pose):
  f_p − g e_z = d̈ + g (−θ, φ, 0) (the tilt coordination: gravity along the tilted cockpit) and ω_p = (φ̇, θ̇, ψ̇);
* vestibular model in the cost: the perception errors e_f = f_vehicle − f_p and e_ω = ω_vehicle − ω_p go
  through the otolith and canal transfer functions of `cueing.vestibular` (`otolith`, `canal`: Young & Meiry
  1968, Young & Oman 1969, as tabulated by Telban & Cardullo 2005), per axis; being linear, the perceived
  error equals perceived(vehicle) − perceived(platform), the quantity `perception_metrics` reports;
* the vehicle's f and ω of the current sample are predicted to fade over the horizon, w(t) = w_k e^(−t/τ_ref)
  (no preview: the update is causal, as the classical washout is).  Holding them constant instead makes the
  optimum move the wrong way first (it pre-positions for a demand it cannot sustain), a false cue;
* the small-angle model misses part of gravity's cue at the current attitude (R_cᵀ g e_z − g (−θ, φ, 1)); that
  part is added to the vehicle's signal as a known offset at each update.

State: 2 per cue component of the platform (12), 2 per otolith axis and 3 per canal axis (27), plus the 6
fading vehicle signals in the prediction.

Cost (per sample of the horizon, times dt): Σ_axes w_f ê_f² + w_ω ê_ω² (perceived errors) + w_p X² + w_v Ẋ²
(return to neutral) + w_u u² (inputs).

Horizon and move blocking: the inputs are held over blocks of ``block_durations_s`` (rounded to whole samples,
at least one), so the decision vector has k × (number of blocks) entries (k kept components); the Hessian is
constant and built once.

Constraints from the real robot, not a box: at every update the actuated joints are linearised about the
current pose X0, q(X) ≈ q(X0) + J_c (X − X0), with J_c = J_q⁻¹ J_x Sᵀ blkdiag(I, E(φ, θ, ψ)) from the protocol's
``jacobians_at`` (J_x Ẋ = J_q q̇, Taghirad §4.3 eq. 25; S the pose-space selection; E maps Euler-angle rates to
the angular velocity in {A}: ω = φ̇ R_z R_y e_x + θ̇ R_z e_y + ψ̇ e_z).  At the end of every block:

* stroke / crank range: q_lo' ≤ q(X0) + J_c (X_j − X0) ≤ q_hi', where q_lo', q_hi' are the range shrunk about
  the home set-point q_h to ρ = (1 − margin) ρ_w of the ``workspace_fraction`` ρ_w: q_h − ρ (q_h − q_lo),
  q_h + ρ (q_hi − q_h) (so the workspace use (max q − min q)/(q_hi − q_lo) of `perception_metrics` stays
  ≤ ρ_w up to the linearisation error);
* actuator speed: |J_c Ẋ_j| ≤ (1 − margin) q̇_max (where ``rate_limits`` is finite; Ẋ is piecewise linear in
  time, so its extremes are at block ends);
* actuator force, where the family has dynamics and finite ``effort_limits``: in each block
  τ = J_qᵀ J_x⁻ᵀ (M T u_j + h) within (1 − margin) of the effort range (M V̇ + h = J_xᵀ J_q⁻ᵀ τ, §5, with M, h from
  ``dynamics_at`` at the current state and V̇ ≈ T u, T = Sᵀ blkdiag(I, E)).

The QP (½ xᵀ H x + gᵀ x, l ≤ A x ≤ u; variables scaled to unit Hessian diagonal, rows to unit norm) is solved
by the compiled ADMM kernel `cueing._qp.admm_qp`, warm-started from the last solution.  The stroke rows are
soft (an exact L1 penalty, 10³ in the scaled problem, far above the multipliers of feasible updates), the speed
and force rows nearly hard (10⁶): when the rows conflict — the platform moving too fast towards the budget's
edge to stop within the force range — the workspace budget gives way first, and the update is reported
`relaxed`.  The status (solved / max_iterations / numerical / relaxed) is recorded per sample and counted.
An update whose QP is not solved (max_iterations, numerical) does not apply the unconverged iterate: it applies
a critically damped return to neutral (`cueing._mpc_kernel.FALLBACK_OMEGA`) and the next QP starts cold.
The linearisation and the ADMM tolerance make the constraints approximate, and the stroke rows are soft, so
every emitted pose still goes through the exact feasibility clamp
(`cueing.clamp.clamp_poses`, in `cueing.pipeline.run_cue`), which reports how many samples it had to clamp.

Parameters (`MPCParams`, the ``[mpc]`` table of a TOML file, `load_mpc`)
--------------------------------------------------------------------------
Every key is optional; a vector key takes one number (all three axes) or three (x, y, z).

=============================  ===========================  ===============================================
key                            default                      meaning
=============================  ===========================  ===============================================
``weight_force``               [1, 3, 4]                    on the perceived specific-force error
                                                            ((m/s²)⁻² s⁻¹)
``weight_rate``                [1000, 300, 1000]            on the perceived angular-rate error
                                                            ((rad/s)⁻² s⁻¹)
``weight_position``            [4, 4, 8]                    on the translation d (m⁻² s⁻¹)
``weight_velocity``            [2, 2, 4]                    on ḋ ((m/s)⁻² s⁻¹)
``weight_angle``               [1, 1, 4]                    on roll, pitch, yaw (rad⁻² s⁻¹)
``weight_angular_rate``        0.5                          on the Euler-angle rates ((rad/s)⁻² s⁻¹)
``weight_input``               0.001                        on the accelerations u ((m/s²)⁻² s⁻¹,
                                                            (rad/s²)⁻² s⁻¹)
``reference_time_constant_s``  0.5                          τ_ref (s): the vehicle's f, ω are predicted to
                                                            fade as e^(−t/τ_ref) over the horizon
``block_durations_s``          [0.05, 0.1, 0.2, 0.4, 0.75]  move blocking: the horizon's input blocks (s;
                                                            1 to 20 blocks, at most 10 s in all)
``workspace_fraction``         0.9                          share ρ_w of each actuator's range about home,
                                                            (0, 1]
``margin``                     0.05                         share of the stroke budget, speed and force
                                                            limits kept free, [0, 0.5)
``max_iterations``             500                          of the ADMM per update
``eps_abs``, ``eps_rel``       1e-3, 1e-3                   ADMM tolerances (scaled problem)
``rho``                        0.1                          initial ADMM step (rebalanced)
``gravity``                    9.80665                      g (m/s²)
=============================  ===========================  ===============================================

The default weights were chosen on the two example telemetries (`example_telemetry("drive")` and
``"flight"``) with the classical washout at its own defaults: with the workspace budget set to what the
classical washout used (``workspace_fraction`` = its ``workspace_use.max``), the MPC's RMS perception error
is lower on both the specific force and the angular rate (tests/cueing/test_mpc.py; numbers in
docs/cueing.md).  The rate weights are high because the canals sense the tilt of the tilt coordination: the
pitch weight is lower than roll and yaw so that sustained longitudinal force can be tilted in.

References
----------
Dagdelen, M., Reymond, G., Kemeny, A., Bordier, M. & Maïzi, N. (2009), *Model-based predictive motion cueing
strategy for vehicle driving simulators*, Control Engineering Practice 17(9), 995-1003 (linear MPC on a
vestibular model with actuator constraints, receding horizon).  Telban, R. J. & Cardullo, F. M. (2005),
*Motion cueing algorithm development: human-centered linear and nonlinear approaches*, NASA/CR-2005-213747
(vestibular models and the perception-error cost of optimal washout).  Stellato, B. et al. (2020), *OSQP*
(the ADMM of `cueing._qp`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .._schema import Fields, read_single_table
from ..exceptions import InvalidInputError
from ._mpc_kernel import MPCLin, MPCModel, MPCState, mpc_update
from ._qp import QP_STATUS, QPProblem, QPSettings, qp_work
from .clamp import cue_pose_components, cue_rotation

__all__ = ["MPCError", "MPCParams", "MPCOutput", "MPCWashout", "mpc_from_dict", "load_mpc", "MPC_KEYS",
           "cue_jacobian"]


class MPCError(InvalidInputError):
    """An MPC parameter is wrong; the message names the key, what was wrong and what is allowed."""


@dataclass(frozen=True)
class MPCParams:
    """Validated parameters of the MPC washout (see the module docstring for each key)."""

    weight_force: np.ndarray
    weight_rate: np.ndarray
    weight_position: np.ndarray
    weight_velocity: np.ndarray
    weight_angle: np.ndarray
    weight_angular_rate: np.ndarray
    weight_input: float
    reference_time_constant_s: float
    block_durations_s: tuple
    workspace_fraction: float
    margin: float
    max_iterations: int
    eps_abs: float
    eps_rel: float
    rho: float
    gravity: float

    def to_dict(self) -> dict:
        """The parameters as plain numbers and lists (JSON)."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = v.tolist() if isinstance(v, np.ndarray) else list(v) if isinstance(v, tuple) else v
        return out


_DEFAULTS = {"weight_force": [1.0, 3.0, 4.0], "weight_rate": [1000.0, 300.0, 1000.0],
             "weight_position": [4.0, 4.0, 8.0], "weight_velocity": [2.0, 2.0, 4.0], "weight_angle": [1.0, 1.0, 4.0],
             "weight_angular_rate": 0.5, "weight_input": 1e-3, "reference_time_constant_s": 0.5,
             "block_durations_s": [0.05, 0.1, 0.2, 0.4, 0.75], "workspace_fraction": 0.9, "margin": 0.05,
             "max_iterations": 500, "eps_abs": 1e-3, "eps_rel": 1e-3, "rho": 0.1, "gravity": 9.80665}
#: The keys of an ``[mpc]`` table.
MPC_KEYS = tuple(_DEFAULTS)
_MAX_BLOCKS = 20
# penalties of the soft rows in the scaled QP (rows of unit norm, variables of unit Hessian diagonal): the
# multipliers of solved updates on the example telemetry stay below 30, so both are exact penalties there
_SOFT_STROKE = 1e3
_SOFT_SPEED = 1e4
_SOFT_FORCE = 1e6


def mpc_from_dict(table: dict | None = None, *, source: str = "<mpc>") -> MPCParams:
    """`MPCParams` from the ``[mpc]`` table (a dict); missing keys take the defaults.

    Raises
    ------
    MPCError
        An unknown key, or a value of the wrong type, shape or range (the message names the key).
    """
    F = Fields(source, MPCError)
    t = F.table({} if table is None else table, "mpc", allowed=set(_DEFAULTS))
    v = {**_DEFAULTS, **t}

    def w3(key):
        return F.vector(v[key], f"mpc.{key}", 3, lo=0.0, scalar_ok=True)

    def pos(key, unit="", hi=None):
        return F.number(v[key], f"mpc.{key}", lo=0.0, lo_open=True, hi=hi, unit=unit)

    blocks = v["block_durations_s"]
    what = f"a list of 1 to {_MAX_BLOCKS} positive durations (s)"
    if not isinstance(blocks, list) or not 1 <= len(blocks) <= _MAX_BLOCKS:
        raise F.err("mpc.block_durations_s", f"must be {what}; got {blocks!r}")
    blocks = tuple(float(b) for b in F.vector(blocks, "mpc.block_durations_s", len(blocks), lo=0.0, lo_open=True,
                                              what=what))
    if sum(blocks) > 10.0:
        raise F.err("mpc.block_durations_s", f"the horizon (their sum) must be at most 10 s; got {sum(blocks):g} s")
    return MPCParams(
        w3("weight_force"), w3("weight_rate"), w3("weight_position"), w3("weight_velocity"), w3("weight_angle"),
        w3("weight_angular_rate"), F.number(v["weight_input"], "mpc.weight_input", lo=0.0, lo_open=True),
        pos("reference_time_constant_s", "s"),
        blocks, pos("workspace_fraction", hi=1.0),
        F.number(v["margin"], "mpc.margin", lo=0.0, hi=0.5, hi_open=True),
        F.integer(v["max_iterations"], "mpc.max_iterations", lo=1, hi=100000),
        pos("eps_abs"), pos("eps_rel"), pos("rho"), pos("gravity", "m/s²"))


def load_mpc(path) -> MPCParams:
    """The `MPCParams` of the ``[mpc]`` table of TOML file ``path`` (other tables are errors)."""
    return mpc_from_dict(read_single_table(path, "mpc", MPCError, "MPC file"), source=str(path))


@dataclass(frozen=True)
class MPCOutput:
    """The platform motion commanded by the MPC washout, T samples (before the feasibility clamp).

    Attributes
    ----------
    t : (T,) s
    translation, velocity, acceleration : (T, 3) d (m), ḋ (m/s), d̈ (m/s²) in {A}, from the home position
    attitude : (T, 3) roll, pitch, yaw (rad)
    status : (T,) int, the QP status of each update (index into `cueing._qp.QP_STATUS`)
    iterations : (T,) int, ADMM iterations of each update
    """

    t: np.ndarray
    translation: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    attitude: np.ndarray
    status: np.ndarray
    iterations: np.ndarray

    def qp_summary(self) -> dict:
        """Counts of the QP statuses and the iteration median and maximum (JSON)."""
        return {**{name: int(np.sum(self.status == i)) for i, name in enumerate(QP_STATUS)},
                "iterations_median": float(np.median(self.iterations)), "iterations_max": int(self.iterations.max())}


def _euler_rate_map(att) -> np.ndarray:
    """E (3, 3): ω in {A} = E (φ̇, θ̇, ψ̇) for ᴬR = R_z(ψ) R_y(θ) R_x(φ) ᴬR_home."""
    _, th, ps = att
    cz, sz = math.cos(ps), math.sin(ps)
    cy, sy = math.cos(th), math.sin(th)
    return np.array([[cz * cy, -sz, 0.0], [sz * cy, cz, 0.0], [-sy, 0.0, 1.0]])


def _cue_pose(mech, X):
    """Embedded (p, R) of the cue pose X (6,) (dropped components zero: `clamp.requested_poses`)."""
    p0, R0 = mech.home_embedded
    return p0 + X[:3], cue_rotation(X[3:]) @ R0


def cue_jacobian(mech, X):
    """(q (n,), J_c (n, 6), T (m, 6)) at the cue pose X (6,) = (d (m), roll, pitch, yaw (rad)); None if no IK.

    q̇ = J_c Ẋ for cue-coordinate rates Ẋ, from the protocol: J_c = J_q⁻¹ J_x T with T = Sᵀ blkdiag(I, E)
    (eq. 25, `Mechanism.jacobians_at`; E of `_euler_rate_map`); the columns of the components the pose space
    drops are those of a motion it cannot make.
    """
    p, R = _cue_pose(mech, np.asarray(X, dtype=float))
    q, ok = mech.joints_at(p, R)
    jac = mech.jacobians_at(p, R) if ok else None
    if jac is None:
        return None
    Jx, Jq = jac
    B = np.zeros((6, 6))
    B[:3, :3] = np.eye(3)
    B[3:, 3:] = _euler_rate_map(X[3:])
    T = mech.pose_space.selection.T @ B
    return q, np.linalg.solve(Jq, Jx @ T), T


def _c2d(Ac, Bc, dt):
    """Exact zero-order-hold discretisation (A_d, B_d) of ẋ = A x + B u."""
    from scipy.linalg import expm

    n, m = Bc.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = Ac
    M[:n, n:] = Bc
    E = expm(M * dt)
    return E[:n, :n], E[:n, n:]


class MPCWashout:
    """The MPC washout of ``robot`` at telemetry period ``dt`` (module docstring).

    Parameters
    ----------
    robot : model or Mechanism (any family; default hexapod if None)
    params : MPCParams or dict (an ``[mpc]`` table) or None (defaults)
    dt : float
        Telemetry sample period (s).

    Attributes
    ----------
    mech : the Mechanism; kept : the cue components (names) it moves; ns, nv, nc : model states, decision
    variables, constraint rows; Ad (ns, ns), Bu (ns, k), Bw (ns, 6) : the discrete model (inputs u: the kept
    components' accelerations; w: [f − g e_z, ω] of the vehicle).
    """

    def __init__(self, robot=None, params=None, dt: float = 0.01):
        from ..mechanism import as_mechanism
        from .vestibular import canal, otolith

        if robot is None:
            from ..model import default_hexapod

            robot = default_hexapod()
        self.mech = mech = as_mechanism(robot)
        if not isinstance(params, MPCParams):
            params = mpc_from_dict(params)
        self.params = P = params
        dt = float(dt) if isinstance(dt, int | float) and not isinstance(dt, bool) else math.nan
        if not (math.isfinite(dt) and dt > 0):
            raise MPCError(f"dt: the sample period must be a positive number of seconds; got {dt!r}")
        self.dt = dt
        self.kept, self.dropped = cue_pose_components(mech)
        idx = list(mech.pose_space.indices)
        self._idx = idx
        k = len(idx)
        g = P.gravity
        # ---------------------------------------------------------------- continuous model
        from scipy import signal

        Ao, Bo, Co, _ = signal.tf2ss(otolith().num, otolith().den)
        Ak, Bk, Ck, _ = signal.tf2ss(canal().num, canal().den)
        no, nk = Ao.shape[0], Ak.shape[0]
        ns = 12 + 3 * no + 3 * nk
        A = np.zeros((ns, ns))
        Bu6 = np.zeros((ns, 6))
        Bw = np.zeros((ns, 6))
        for c in range(6):  # platform: X_c (c), Ẋ_c (6 + c)
            A[c, 6 + c] = 1.0
            Bu6[6 + c, c] = 1.0
        # perceived-error states: e_f = (f_v − g e_z) − d̈ − g (−θ, φ, 0); e_ω = ω_v − (φ̇, θ̇, ψ̇)
        tilt = {0: (4, g), 1: (3, -g)}  # e_f,x gets +g θ, e_f,y gets −g φ
        Cy_o = np.zeros((3, ns))
        Cy_k = np.zeros((3, ns))
        for i in range(3):
            s = 12 + no * i
            A[s:s + no, s:s + no] = Ao
            Bu6[s:s + no, i] = -Bo[:, 0]
            Bw[s:s + no, i] = Bo[:, 0]
            if i in tilt:
                c, gain = tilt[i]
                A[s:s + no, c] += gain * Bo[:, 0]
            Cy_o[i, s:s + no] = Co[0]
            s = 12 + 3 * no + nk * i
            A[s:s + nk, s:s + nk] = Ak
            A[s:s + nk, 9 + i] -= Bk[:, 0]
            Bw[s:s + nk, 3 + i] = Bk[:, 0]
            Cy_k[i, s:s + nk] = Ck[0]
        Bu = Bu6[:, idx]
        Ad, Bd = _c2d(A, np.hstack([Bu, Bw]), dt)
        self.Ad, self.Bu, self.Bw = Ad, Bd[:, :k], Bd[:, k:]
        self.ns = ns
        # the prediction model: the vehicle's signal w as 6 more states that fade, ẇ = −w/τ_ref
        Ap = np.zeros((ns + 6, ns + 6))
        Ap[:ns, :ns] = A
        Ap[:ns, ns:] = Bw
        Ap[ns:, ns:] = -np.eye(6) / P.reference_time_constant_s
        Apd, Bpd = _c2d(Ap, np.vstack([Bu, np.zeros((6, k))]), dt)
        # ---------------------------------------------------------------- cost and lifting over the horizon
        lens = [max(1, int(round(b / dt))) for b in P.block_durations_s]
        self.block_lengths = tuple(lens)
        nb = len(lens)
        nv = self.nv = k * nb
        wpos = np.concatenate([P.weight_position, P.weight_angle])
        wvel = np.concatenate([P.weight_velocity, P.weight_angular_rate])
        Q = dt * (Cy_o.T @ np.diag(P.weight_force) @ Cy_o + Cy_k.T @ np.diag(P.weight_rate) @ Cy_k)
        Q[np.arange(6), np.arange(6)] += dt * wpos
        Q[np.arange(6, 12), np.arange(6, 12)] += dt * wvel
        H = np.zeros((nv, nv))
        Qp = np.zeros((ns + 6, ns + 6))
        Qp[:ns, :ns] = Q
        Fs = np.zeros((nv, ns + 6))
        Ps, Gs = np.eye(ns + 6), np.zeros((ns + 6, nv))
        checks = []
        for b, L in enumerate(lens):
            Eb = np.zeros((k, nv))
            Eb[:, b * k:(b + 1) * k] = np.eye(k)
            for _ in range(L):
                Ps, Gs = Apd @ Ps, Apd @ Gs + Bpd @ Eb
                GQ = Gs.T @ Qp
                H += 2.0 * GQ @ Gs
                Fs += 2.0 * GQ @ Ps
            H[b * k:(b + 1) * k, b * k:(b + 1) * k] += 2.0 * dt * L * P.weight_input * np.eye(k)
            rows = idx + [6 + c for c in idx]  # kept poses, then their rates, at the end of block b
            checks.append((Ps[rows], Gs[rows]))
        self._Fs = Fs
        # variables scaled to unit Hessian diagonal
        self._D = 1.0 / np.sqrt(np.diag(H))
        self._Hs = np.ascontiguousarray(H * np.outer(self._D, self._D))
        self._LH = np.ascontiguousarray(np.linalg.cholesky(self._Hs))
        # ---------------------------------------------------------------- the robot's limits
        n = mech.n_actuators
        self._home = np.zeros(6)
        home = cue_jacobian(mech, self._home)
        if home is None:
            raise MPCError(f"robot: the home pose of the {mech.architecture} is not reachable: nothing can be cued")
        qh = home[0]
        lim = np.asarray(mech.q_limits, dtype=float)
        fr = P.workspace_fraction
        fr = fr * (1.0 - P.margin)
        self.q_lo = np.where(np.isfinite(lim[:, 0]), qh - fr * (qh - lim[:, 0]), -np.inf)
        self.q_hi = np.where(np.isfinite(lim[:, 1]), qh + fr * (lim[:, 1] - qh), np.inf)
        rate = np.asarray(mech.rate_limits, dtype=float)
        self._rate = np.where(np.isfinite(rate) & (rate > 0), (1.0 - P.margin) * rate, np.inf)
        eff = np.asarray(mech.effort_limits, dtype=float)
        self._force = bool(mech.has_dynamics and mech.m == n and np.all(np.isfinite(eff)))
        self._eff = (1.0 - P.margin) * eff
        self._n = n
        rows = 2 * n * nb + (n * nb if self._force else 0)
        self.nc = rows
        self._cfg = QPSettings(float(P.rho), 1e-6, 1.6, float(P.eps_abs), float(P.eps_rel), int(P.max_iterations),
                               10, 1)
        c = np.ascontiguousarray
        self._mdl = MPCModel(c(self.Ad), c(self.Bu), c(self.Bw), c(Fs), c(np.stack([ck[0] for ck in checks])),
                             c(np.stack([ck[1] for ck in checks])), c(self._D), np.array(idx, dtype=np.int64),
                             c(self.q_lo), c(self.q_hi), c(self._rate), c(self._eff[:, 0]), c(self._eff[:, 1]),
                             float(g), 1 if self._force else 0)
        # row penalties: the stroke budget is soft (it gives way first when the rows conflict; the exact clamp
        # still holds the real range), the speed and force rows are hard in practice
        per_block = [_SOFT_STROKE] * n + [_SOFT_SPEED] * n + ([_SOFT_FORCE] * n if self._force else [])
        self._qp = QPProblem(self._Hs, np.zeros(nv), np.zeros((rows, nv)), np.zeros(rows), np.zeros(rows), self._LH,
                             np.array(per_block * nb, dtype=float))
        self._lin = MPCLin(np.zeros(n), np.zeros((n, k)), np.zeros((n, k)), np.zeros(n), np.zeros(2))
        self._st = MPCState(np.zeros(ns), np.zeros(ns + 6), np.zeros(6), np.zeros(nv), np.zeros(rows))
        self._out = np.zeros(18)
        self._p_home, self._R_home = mech.home_embedded
        self._S_T = np.ascontiguousarray(mech.pose_space.selection.T)
        self._B = np.eye(6)
        self.reset()

    # ---------------------------------------------------------------------------------------------- state
    def reset(self) -> None:
        """At rest at home, vehicle at rest (zero perceived error), cold QP."""
        self._st.s[:] = 0.0
        self._wk = qp_work(self.nv, self.nc)
        self._lin.ok[:] = 0.0

    @property
    def pose(self) -> np.ndarray:
        """The current cue pose (6,): d (m), roll, pitch, yaw (rad); dropped components 0."""
        return self._st.s[:6].copy()

    def _linearise(self):
        """Fill ``self._lin`` at the model's current pose X0 (protocol calls; module docstring): q(X0), J_c, and
        where the family has dynamics the force map τ ≈ J_qᵀ J_x⁻ᵀ (M T u + h)."""
        L = self._lin
        X0 = self._st.s[:6]
        att = X0[3:6]
        p = self._p_home + X0[:3]
        R = cue_rotation(att) @ self._R_home
        q0, ok = self.mech.joints_at(p, R)
        jac = self.mech.jacobians_at(p, R) if ok else None
        if jac is None:  # a limb cannot close at the model's pose: keep the last linearisation
            return
        Jx, Jq = jac
        B = self._B
        B[3:, 3:] = _euler_rate_map(att)
        T = self._S_T @ B
        Tk = T[:, self._idx]
        try:
            Jc = np.linalg.solve(Jq, Jx @ Tk)
        except np.linalg.LinAlgError:
            return
        L.q0[:] = q0
        L.Jc[:] = Jc
        L.ok[0] = 1.0
        L.ok[1] = 0.0
        if self._force:
            dyn = self.mech.dynamics_at(p, R, T @ self._st.s[6:12])
            if dyn is None:
                return
            M, h = dyn
            try:  # τ = J_qᵀ J_x⁻ᵀ (M V̇ + h), V̇ ≈ T u
                Y = np.linalg.solve(Jx.T, np.column_stack([M @ Tk, h]))
            except np.linalg.LinAlgError:
                return
            Y = Jq.T @ Y
            L.KMT[:] = Y[:, :-1]
            L.Kh[:] = Y[:, -1]
            L.ok[1] = 1.0

    @property
    def qp(self):
        """The QP of the last update (`cueing._qp.QPProblem`, scaled variables x̃ = x / D) and its work arrays
        (``x``, ``y``: the solution and multipliers; ``info``)."""
        return self._qp, self._wk

    def step(self, f, w):
        """One update: vehicle specific force f (3,) m/s² and angular rate ω (3,) rad/s (vehicle frame) →
        (pose (6,) = d (m), roll, pitch, yaw (rad), rates (6,), accelerations (6,), QP status, iterations).

        Raises
        ------
        MPCError
            f or ω is not a finite (3,) vector.
        """
        f = np.ascontiguousarray(f, dtype=float)
        w = np.ascontiguousarray(w, dtype=float)
        if f.shape != (3,) or w.shape != (3,) or not (np.all(np.isfinite(f)) and np.all(np.isfinite(w))):
            raise MPCError(f"f and w must be finite vectors of shape (3,); got {f.shape} and {w.shape}")
        self._linearise()
        out = self._out
        status = mpc_update(self._mdl, self._lin, self._st, self._qp, self._cfg, self._wk, f, w, out)
        return out[:6].copy(), out[6:12].copy(), out[12:18].copy(), int(status), int(self._wk.info[0])

    def run(self, f, w) -> MPCOutput:
        """The platform motion for the vehicle's f (T, 3) (m/s²) and ω (T, 3) (rad/s) sampled at ``dt``, from rest
        (`reset` first; one `step` per sample)."""
        f = np.asarray(f, dtype=float)
        w = np.asarray(w, dtype=float)
        if f.ndim != 2 or f.shape[1] != 3 or w.shape != f.shape:
            raise MPCError(f"f and w must both have shape (T, 3); got {f.shape} and {w.shape}")
        if not (np.all(np.isfinite(f)) and np.all(np.isfinite(w))):
            raise MPCError("f and w must be finite (the telemetry holds NaN or inf)")
        self.reset()
        T = f.shape[0]
        X, V, U = np.empty((T, 6)), np.empty((T, 6)), np.empty((T, 6))
        st, it = np.empty(T, dtype=np.int64), np.empty(T, dtype=np.int64)
        for j in range(T):
            X[j], V[j], U[j], st[j], it[j] = self.step(f[j], w[j])
        return MPCOutput(np.arange(T) * self.dt, X[:, :3], V[:, :3], U[:, :3], X[:, 3:], st, it)
