"""MuJoCo as the plant of the protocol's closed loop, for every family (Taghirad §6.2 Fig. 15; issue 14).

`run_closed_loop_mujoco` runs any registered law (`mechanism.laws.LAWS`) exactly as
`mechanism.motion.run_closed_loop` does, but with the family's exported MJCF model integrated by
MuJoCo as the plant instead of the protocol's RKMK4 on M V̇ + h = J_xᵀ J_q⁻ᵀ τ (§5).  The law, its
gains, the reference and the sample semantics are the compiled loop's, so the two runs differ
only by their plants.

Timing (control sample k at t_k = k·period): (1) MuJoCo's platform body gives the pose (p, R)
and its spatial twist [v; ω], mapped to the pose space (V = Sᵀ [v; ω], `pose_space`; p and R
projected on the subgroup, e.g. R ≡ I for the Delta); (2) the law computes τ_k from them and the
desired motion at t_k with the controller's model (one compiled call, `law_once`); (3) τ_k is
saturated to the effort limits; (4) MuJoCo advances ``substeps`` steps of ``period/substeps``
with τ_k held (zero-order hold; τ_{k−1} with ``delay``).

The integrator is MuJoCo's RK4: like the protocol's RKMK4 it is fourth order, so the two plants
integrate the same ODE and what separates them is the yield of MuJoCo's soft loop-closure
constraints (solref (2·timestep, 1)), whose gap falls as timestep².  Measured on the 6-RUS, 1 s
of task-space IDC on its default motion at 1 kHz, against `run_closed_loop`: with 1, 2, 4, 8 RK4
substeps the trajectories differ by 7.7e-9, 2.2e-9, 8.0e-10, 3.8e-10 m (8.4e-9 ... 6.0e-10 rad)
and the efforts by 5.8e-6 ... 1.5e-7 of their peak (loop gap 4.9e-8 ... 7.6e-10 m).  MuJoCo's
Euler, implicit and implicitfast integrators are first order in the step (their damping serves
stiff actuators and contacts, absent here): at 4 substeps 2.4e-6 m, 1.2e-5 rad and 1.4e-4 of the
peak effort.  Hence RK4 and 4 substeps by default.  MuJoCo's own joint ranges
and control clamps are switched off: the loop checks the actuated joints' ranges itself and
stops (as the compiled loop does) and saturation is the loop's ``saturate``.

``mujoco`` is imported when a run starts (the ``mujoco`` extra: ``pip install -e .[mujoco]``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._validation import as_positive_scalar
from ..dynamics.simulate import SimulationStatus
from ..exceptions import InvalidInputError
from . import _loop
from ._compiled import mech_ik, mech_jacobians, mech_law
from .laws import LAWS, prepare
from .motion import ClosedLoopResult, MotionReference, _metrics, loop_inputs, status_message
from .registry import as_mechanism, family_of, hook

__all__ = ["run_closed_loop_mujoco", "simulate_mujoco", "law_once", "mujoco_plant_model", "require_mujoco",
           "MujocoNotInstalledError", "INSTALL_HINT"]

#: The ``mujoco`` extra of the package.
INSTALL_HINT = "pip install -e .[mujoco]   (or: pip install mujoco)"


class MujocoNotInstalledError(InvalidInputError):
    """The MuJoCo plant was asked for but the ``mujoco`` package is not importable."""


def require_mujoco():
    """The ``mujoco`` module, or `MujocoNotInstalledError` naming the install command (the ``mujoco`` extra)."""
    try:
        import mujoco
    except ImportError as exc:
        raise MujocoNotInstalledError(f"the MuJoCo plant needs the 'mujoco' package ({exc}); install it with: "
                                      f"{INSTALL_HINT}") from None
    return mujoco


# ----------------------------------------------------------------------------- compiled single calls
@njit(cache=True)
def law_once(gains, desc, idx, p, R, V, pd, Rd, Vd, Ad, z, tau_out):
    """One call of the law selected by ``gains`` (`mechanism._compiled.mech_law`), as the compiled loop makes it.

    Parameters
    ----------
    gains : named tuple of a registered law (`mechanism.laws`)
    desc : the controller model's kernel description
    idx : ndarray (m,) int64
        Pose-space indices into [v; ω] (`PoseSpace.indices`).
    p, R : ndarray (3,), (3, 3)
        Measured embedded pose (m; ᴬR_B).
    V : ndarray (m,)
        Measured pose-space twist (m/s, rad/s).
    pd, Rd, Vd, Ad : desired pose, twist and its derivative at the sample.
    z : ndarray (nz,)
        The law's state (`mechanism.laws.prepare`), advanced in place by one sample.
    tau_out : ndarray (n,)
        Actuator efforts written here (N or N·m), before saturation.

    Returns
    -------
    float
        Pivot ratio of the Jacobian the law inverted (0: singular).

    References
    ----------
    Taghirad §6.3-6.5; errata C-11 (e = Sᵀ[p_d − p; log(R_d Rᵀ)^∨], ė = V_d − V).
    """
    m = V.shape[0]
    e = np.empty(m)
    ed = np.empty(m)
    _loop.pose_error(idx, p, R, pd, Rd, e)
    for i in range(m):
        ed[i] = Vd[i] - V[i]
    return mech_law(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out)


@njit(cache=True)
def _det_jx_at(desc, p, R, n):
    """det J_x (n × n: every family is non-redundant, n = m) at an embedded pose; NaN if a limb cannot close."""
    q = np.empty(n)
    if not mech_ik(desc, p, R, q):
        return np.nan
    Jx = np.empty((n, n))
    Jq = np.empty((n, n))
    mech_jacobians(desc, p, R, q, Jx, Jq)
    return _loop.det_jx(Jx)


# ----------------------------------------------------------------------------- the MuJoCo model of a family
def _rot_from_to(a, b):
    """Smallest rotation taking unit a onto unit b (Rodrigues)."""
    v = np.cross(a, b)
    c = float(a @ b)
    s = float(np.linalg.norm(v))
    if s < 1e-15:
        if c > 0:
            return np.eye(3)
        axis = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        return 2.0 * np.outer(axis, axis) - np.eye(3)
    k = v / s
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * K + (1.0 - c) * K @ K


def _quat(R):
    from ..spatial.quaternion import quat_from_matrix

    return quat_from_matrix(R, scalar_first=True)


def _delta_state(mj, mjm, mech, p, V):
    """MuJoCo (qpos, qvel) of a Delta at platform position p (m) and velocity V (m/s), loops closed.

    Crank angles θ from the library's IK and θ̇ = J_q⁻¹ J_x v (§4.3); each rod's ball quaternion turns
    its crank-fixed home frame by the smallest rotation onto its forearm direction ŝ, its relative
    angular velocity is the spin-free ŝ × ṡ − θ̇ ŵ in the rod frame; the platform is at p with R = I
    and [v; 0].
    """
    model = mech.model
    d = mj.MjData(mjm)
    q, ok = mech.joints_at(p, np.eye(3))
    if not ok:
        raise InvalidInputError("the Delta cannot reach the initial platform position (a limb cannot close)")
    Jx, Jq = mech.jacobians_at(p, np.eye(3))
    thd = np.linalg.solve(Jq, Jx @ V)
    qpos = np.array(mjm.qpos0, dtype=float)
    qvel = np.zeros(mjm.nv)
    fq = mjm.jnt_qposadr[mjm.joint("platform").id]
    fv = mjm.jnt_dofadr[mjm.joint("platform").id]
    for i in range(3):
        qpos[mjm.jnt_qposadr[mjm.joint(f"crank{i}").id]] = q[i]
        qvel[mjm.jnt_dofadr[mjm.joint(f"crank{i}").id]] = thd[i]
    qpos[fq:fq + 3] = p
    qpos[fq + 3:fq + 7] = (1.0, 0.0, 0.0, 0.0)
    qvel[fv:fv + 3] = V
    d.qpos[:] = qpos
    mj.mj_kinematics(mjm, d)  # rods at their home orientation on the turned cranks
    for i in range(3):
        w = np.asarray(model.crank_axes[i], dtype=float)
        pivot = d.xpos[mjm.body(f"arm{i}").id]
        for j in range(2):
            b = mjm.body(f"rod{i}{j}").id
            base = d.xmat[b].reshape(3, 3).copy()
            C = d.xpos[b].copy()
            B = d.site_xpos[mjm.site(f"plat{i}{j}").id]
            s = (B - C) / np.linalg.norm(B - C)
            Rrod = _rot_from_to(base[:, 2], s) @ base
            vC = thd[i] * np.cross(w, C - pivot)
            sd = (V - vC) / float(model.forearm_lengths[i])
            w_rod = np.cross(s, sd)
            k = mjm.jnt_qposadr[mjm.joint(f"ball{i}{j}").id]
            kv = mjm.jnt_dofadr[mjm.joint(f"ball{i}{j}").id]
            qpos[k:k + 4] = _quat(base.T @ Rrod)
            qvel[kv:kv + 3] = Rrod.T @ (w_rod - thd[i] * w)
    return qpos, qvel


def _arch_state(mj, mjm, mech, p, R, V):
    from ..architectures import mjcf

    return mjcf.mujoco_state(mjm, mech.model, p, R, V)


def _sg_state(mj, mjm, mech, p, R, V):
    from ..mujoco_io import mujoco_state

    return mujoco_state(mjm, mech.model, p, R, V)


def _sg_export(model, timestep):
    from ..mujoco_io import export_mjcf

    return export_mjcf(model, timestep=timestep, integrator="RK4")


#: architecture → (qpos, qvel) of a protocol state in the family's exported model.
_STATE_MAPS = {"6-RUS": _arch_state, "spherical-3-RUS": _arch_state, "3-RPR": _arch_state,
               "Delta": lambda mj, mjm, mech, p, R, V: _delta_state(mj, mjm, mech, p, V),
               "stewart-gough": _sg_state}


def mujoco_plant_model(mech, timestep):
    """The family's exported MJCF model, set up as a plant of the closed loop (beyond the book).

    Exported by the family's ``to_mjcf`` hook (`mechanism.registry`; `mujoco_io.export_mjcf` for
    Stewart-Gough), then: RK4 at ``timestep``; loop-closure ``connect`` constraints at solref
    (2·timestep, 1) and `mujoco_io.DEFAULT_SOLIMP` (the stiffest the step allows); joint ranges,
    control clamps and contacts off (the loop checks the ranges and saturates itself).

    Parameters
    ----------
    mech : model or Mechanism
        With inertia data.
    timestep : float
        MuJoCo step, s.

    Returns
    -------
    mujoco.MjModel
        Its ``platform`` body is the moving platform (frame {B} at O_B).

    Raises
    ------
    MujocoNotInstalledError
        Without the ``mujoco`` package.
    InvalidInputError
        For a family without an MJCF export.
    """
    mj = require_mujoco()
    from ..mujoco_io import DEFAULT_SOLIMP

    mech = as_mechanism(mech)
    timestep = as_positive_scalar(timestep, "dt")
    if mech.architecture == "stewart-gough":
        xml = _sg_export(mech.model, timestep)
    else:
        _name, entry = family_of(mech.model)
        export = hook(entry, "to_mjcf") if entry is not None else None
        if export is None or mech.architecture not in _STATE_MAPS:
            raise InvalidInputError(f"the {mech.architecture} has no MuJoCo export: the MuJoCo plant supports "
                                    f"{sorted(_STATE_MAPS)}")
        xml = export(mech.model, timestep=timestep)
    mjm = mj.MjModel.from_xml_string(xml)
    mjm.opt.timestep = timestep
    mjm.opt.integrator = int(mj.mjtIntegrator.mjINT_RK4)
    mjm.opt.disableflags |= int(mj.mjtDisableBit.mjDSBL_CONTACT)
    connect = mjm.eq_type == int(mj.mjtEq.mjEQ_CONNECT)
    mjm.eq_solref[connect] = (2.0 * timestep, 1.0)
    mjm.eq_solimp[connect] = DEFAULT_SOLIMP
    mjm.jnt_limited[:] = 0
    mjm.actuator_ctrllimited[:] = 0
    return mjm


class _Plant:
    """A MuJoCo model and data of one run, read in the protocol's embedded form."""

    def __init__(self, mj, mech, timestep):
        self.mj = mj
        self.mech = mech
        self.model = mujoco_plant_model(mech, timestep)
        self.data = mj.MjData(self.model)
        m = self.model
        if m.nu != mech.n_actuators:
            raise InvalidInputError(f"the exported model has {m.nu} actuators; the {mech.architecture} has "
                                    f"{mech.n_actuators}")
        if np.any(m.actuator_trntype != int(mj.mjtTrn.mjTRN_JOINT)) or np.any(m.actuator_gear[:, 0] != 1.0):
            raise InvalidInputError("the exported model's actuators must drive the actuated joints with gear 1")
        jid = m.actuator_trnid[:, 0]
        self.qadr = np.asarray(m.jnt_qposadr[jid], dtype=np.int64)
        self.body = m.body("platform").id
        self.idx = np.asarray(mech.pose_space.indices, dtype=np.int64)
        self.label = mech.pose_space.label
        self._vel = np.zeros(6)
        self._bad = np.array([int(w) for w in (mj.mjtWarning.mjWARN_BADQACC, mj.mjtWarning.mjWARN_BADQPOS,
                                               mj.mjtWarning.mjWARN_BADQVEL)])
        # the loop-closure constraints (eq. 13): connect between two sites, or two body-fixed anchors
        con = np.nonzero(m.eq_type == int(mj.mjtEq.mjEQ_CONNECT))[0]
        site = m.eq_objtype[con] == int(mj.mjtObj.mjOBJ_SITE)
        self._sites = (con[site], m.eq_obj1id[con[site]], m.eq_obj2id[con[site]])
        self._bodies = (con[~site], m.eq_obj1id[con[~site]], m.eq_obj2id[con[~site]],
                        np.array(m.eq_data[con[~site], 0:3]), np.array(m.eq_data[con[~site], 3:6]))

    def loop_gap(self):
        """Largest gap (m) of the active ``connect`` constraints in the current kinematics (eq. 13)."""
        d = self.data
        gap = 0.0
        e, a, b = self._sites
        if e.size:
            g = np.linalg.norm(d.site_xpos[a] - d.site_xpos[b], axis=1)
            gap = max(gap, float(np.max(np.where(d.eq_active[e] != 0, g, 0.0))))
        e, a, b, ra, rb = self._bodies
        if e.size:
            xa = d.xpos[a] + np.einsum("kij,kj->ki", d.xmat[a].reshape(-1, 3, 3), ra)
            xb = d.xpos[b] + np.einsum("kij,kj->ki", d.xmat[b].reshape(-1, 3, 3), rb)
            g = np.linalg.norm(xa - xb, axis=1)
            gap = max(gap, float(np.max(np.where(d.eq_active[e] != 0, g, 0.0))))
        return gap

    def set_state(self, p, R, V):
        mj, m, d = self.mj, self.model, self.data
        qpos, qvel = _STATE_MAPS[self.mech.architecture](mj, m, self.mech, p, R, V)
        mj.mj_resetData(m, d)
        d.qpos[:] = qpos
        d.qvel[:] = qvel
        mj.mj_forward(m, d)

    def read(self):
        """(p, R, V, q, loop gap, off-space distance) of the current MuJoCo state."""
        mj, m, d = self.mj, self.model, self.data
        mj.mj_kinematics(m, d)
        mj.mj_comPos(m, d)
        mj.mj_comVel(m, d)
        b = self.body
        p = np.array(d.xpos[b])
        R = np.array(d.xmat[b]).reshape(3, 3)
        mj.mj_objectVelocity(m, d, mj.mjtObj.mjOBJ_XBODY, b, self._vel, 0)  # [ω; v] at O_B (body frame), world axes
        v6 = np.concatenate([self._vel[3:], self._vel[:3]])
        off = 0.0
        if self.label == "R3":
            off = _angle(R)
            R = np.eye(3)
        elif self.label == "SO(3)":
            off = float(np.linalg.norm(p))
            p = np.zeros(3)
        elif self.label == "SE(2)":
            phi = math.atan2(R[1, 0], R[0, 0])
            c, s = math.cos(phi), math.sin(phi)
            Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            off = max(abs(float(p[2])), _angle(R @ Rz.T))
            p[2] = 0.0
            R = Rz
        return p, R, np.ascontiguousarray(v6[self.idx]), d.qpos[self.qadr].copy(), self.loop_gap(), off

    def step(self, tau, n):
        """n MuJoCo steps with ctrl = τ held; False if MuJoCo flagged a bad state (it then resets itself)."""
        mj, m, d = self.mj, self.model, self.data
        before = d.warning.number[self._bad].copy()
        d.ctrl[:] = tau
        for _ in range(n):
            mj.mj_step(m, d)
        return bool(np.array_equal(d.warning.number[self._bad], before) and np.isfinite(d.qpos).all()
                    and np.isfinite(d.qvel).all())


def _event(desc, n, det0, p, R, V, q, gap, loop_tol, check_limits, qlim):
    """(status, detail) of a state read from MuJoCo, the compiled loop's events plus the loop-closure gap."""
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(R)) and np.all(np.isfinite(V))):
        return SimulationStatus.NON_FINITE, ""
    if gap > loop_tol:
        return SimulationStatus.LIMB_OPEN, (f"MuJoCo's loop-closure gap reached {gap:.3g} m "
                                            f"(loop_tolerance {loop_tol:g} m)")
    det = _det_jx_at(desc, p, R, n)
    if not np.isfinite(det):
        return SimulationStatus.LIMB_OPEN, ""
    if det == 0.0 or (det > 0.0) != (det0 > 0.0):
        return SimulationStatus.SINGULARITY, ""
    if check_limits and np.any((q < qlim[:, 0]) | (q > qlim[:, 1])):
        return SimulationStatus.STROKE_LIMIT, ""
    return SimulationStatus.COMPLETED, ""


def _angle(R):
    """Rotation angle (rad) of R."""
    s = 0.5 * math.sqrt((R[2, 1] - R[1, 2]) ** 2 + (R[0, 2] - R[2, 0]) ** 2 + (R[1, 0] - R[0, 1]) ** 2)
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    return math.atan2(s, c)


# ----------------------------------------------------------------------------- the closed loop
def _substeps(period, dt, substeps):
    if dt is None:
        sub = 4 if substeps is None else substeps
        if isinstance(sub, bool) or not isinstance(sub, int | np.integer) or sub < 1:
            raise InvalidInputError(f"substeps must be an integer ≥ 1; got {substeps!r}")
        return period / int(sub), int(sub)
    dt = as_positive_scalar(dt, "dt")
    sub = int(round(period / dt))
    if sub < 1 or abs(sub * dt - period) > 1e-9 * period:
        raise InvalidInputError(f"the control period ({period:g} s) must be an integer multiple of dt ({dt:g} s)")
    if substeps is not None and substeps != sub:
        raise InvalidInputError(f"substeps ({substeps!r}) disagrees with period/dt = {sub}; give one of them")
    return dt, sub


def run_closed_loop_mujoco(mech, reference: MotionReference, *, controller="task_idc", Kp=None, Kd=None,
                           options=None, model=None, dt=None, substeps=None, delay=False, saturate=True, noise=None,
                           check_limits=True, loop_tolerance=1e-4, pose0=None, V0=None, seed=0):
    """A registered control law on any family with MuJoCo as the plant (Taghirad §6.2 Fig. 15, §6.3-6.5).

    Same law, gains, sampling, saturation, delay and sensor noise as `mechanism.run_closed_loop`
    (the noise draws are identical for the same ``seed``); the plant is the family's exported MJCF
    model integrated by MuJoCo RK4 (module docstring).

    Parameters
    ----------
    mech : model or Mechanism
        The plant (with inertia data): 6-RUS, spherical 3-RUS, planar 3-RPR, Delta or Stewart-Gough.
    reference : MotionReference
        Desired motion at the control samples (control period = its spacing).
    controller : str
        A name of `mechanism.laws.LAWS`.
    Kp, Kd : float, (s,) or (s, s), optional
        Gains (s = m task space, n joint space); defaults those of `run_closed_loop`.
    options : dict, optional
        The law's own options, as `run_closed_loop` (`mechanism.laws.prepare`).
    model : same family as ``mech``, optional
        The controller's model (default: the plant).
    dt : float, optional
        MuJoCo timestep (s); the control period must be an integer multiple.
    substeps : int, optional
        MuJoCo steps per control period (default 4; give ``dt`` or ``substeps``).
    delay, saturate, check_limits : bool
        As `run_closed_loop` (``check_limits``: stop when an actuated joint leaves its range).
    noise : dict, optional
        ``position`` (m), ``orientation`` (rad), ``twist`` standard deviations, seeded by ``seed``.
    loop_tolerance : float
        Largest loop-closure gap of MuJoCo's ``connect`` constraints (m) before the run stops.
    pose0, V0 : optional
        Initial plant state (native pose, (m,) twist); default the reference's first sample.

    Returns
    -------
    ClosedLoopResult
        ``p, R, V`` read from MuJoCo's platform at the samples (projected on the pose space),
        ``q`` MuJoCo's actuated joints; ``metrics`` adds ``max_loop_gap`` (m) and
        ``max_off_space`` (m or rad: how far MuJoCo's platform left the pose space, e.g. the
        Delta's rotation) and ``plant`` = ``"mujoco"``.  Status: COMPLETED, STROKE_LIMIT,
        SINGULARITY (det J_x changed sign or the law's Jacobian was singular), NON_FINITE (or
        MuJoCo flagged a bad state), LIMB_OPEN (the IK failed at MuJoCo's pose, or the loop
        gap exceeded ``loop_tolerance``; the message says which).

    Raises
    ------
    MujocoNotInstalledError
        Without the ``mujoco`` package (the message gives the install command).
    InvalidInputError
        For bad arguments (named).

    References
    ----------
    Taghirad §6.2, Fig. 15; §6.3-6.5, eqs. (106)-(113); errata 6.2-6.15, C-11.
    """
    mj = require_mujoco()
    mech, ctl, K = loop_inputs(mech, model, reference, controller, LAWS)
    period = reference.period
    step, sub = _substeps(period, dt, substeps)
    loop_tol = as_positive_scalar(loop_tolerance, "loop_tolerance")
    n, m = mech.n_actuators, mech.m
    gains, z = prepare(ctl, controller, Kp=Kp, Kd=Kd, options=options, period=period)
    noise = dict(noise or {})
    unknown = set(noise) - {"position", "orientation", "twist"}
    if unknown:
        raise InvalidInputError(f"noise has unknown keys {sorted(unknown)}; allowed: position, orientation, twist")
    sig = {}
    for key in ("position", "orientation", "twist"):
        s = float(noise.get(key, 0.0))
        if not (math.isfinite(s) and s >= 0):
            raise InvalidInputError(f"noise['{key}'] must be a finite standard deviation ≥ 0; got {s!r}")
        sig[key] = s
    rng = np.random.default_rng(seed)  # the draws of run_closed_loop, in its order
    n_p = rng.normal(0, 1, (K, 3)) * sig["position"]
    n_th = rng.normal(0, 1, (K, 3)) * sig["orientation"]
    n_v = rng.normal(0, 1, (K, m)) * sig["twist"]
    if pose0 is None and V0 is None:
        p0, R0, V0 = reference.p[0].copy(), reference.R[0].copy(), reference.V[0].copy()
    else:
        from .motion import _start

        p0, R0, V0 = _start(mech, pose0 if pose0 is not None else mech.pose_space.from_embedded(reference.p[0],
                                                                                                   reference.R[0]), V0)
    lim = mech.effort_limits
    tmin, tmax = np.asarray(lim[:, 0], dtype=float), np.asarray(lim[:, 1], dtype=float)
    qlim = mech.q_limits
    plant = _Plant(mj, mech, step)
    plant.set_state(p0, R0, V0)
    desc, cdesc, idx = mech._desc, ctl._desc, plant.idx
    P = np.full((K + 1, 3), np.nan)
    RR = np.full((K + 1, 3, 3), np.nan)
    VV = np.full((K + 1, m), np.nan)
    Q = np.full((K + 1, n), np.nan)
    TAU = np.full((K, n), np.nan)
    E = np.full((K, m), np.nan)
    Z = np.full((K, z.size), np.nan)
    tau = np.zeros(n)
    tau_prev = np.zeros(n)
    e = np.empty(m)
    pm = np.empty(3)
    Rm = np.empty((3, 3))
    status, why, gap_max, off_max = SimulationStatus.COMPLETED, "", 0.0, 0.0
    det0 = _det_jx_at(desc, p0, R0, n)
    singular_law = False
    done = K
    for k in range(K + 1):
        p, R, V, q, gap, off = plant.read()
        P[k], RR[k], VV[k], Q[k] = p, R, V, q
        gap_max, off_max = max(gap_max, gap), max(off_max, off)
        if k > 0:  # events after the period [t_{k−1}, t_k] (the compiled loop's order)
            status, why = _event(desc, n, det0, p, R, V, q, gap, loop_tol, check_limits, qlim)
            if status != SimulationStatus.COMPLETED:
                done = k - 1
                break
        if k == K:
            break
        pm[:] = p + n_p[k]
        Rm[:] = _exp_left(n_th[k], R)
        Vm = np.ascontiguousarray(V + n_v[k])
        piv = law_once(gains, cdesc, idx, pm, Rm, Vm, reference.p[k], reference.R[k], reference.V[k],
                       reference.A[k], z, tau)
        Z[k] = z
        singular_law = singular_law or piv == 0.0
        if saturate:
            np.clip(tau, tmin, tmax, out=tau)
        _loop.pose_error(idx, p, R, reference.p[k], reference.R[k], e)
        E[k] = e
        TAU[k] = tau_prev if delay else tau
        tau_prev[:] = tau
        if not plant.step(TAU[k], sub):
            status, done = SimulationStatus.NON_FINITE, k
            why = "MuJoCo flagged a non-finite or diverging state"
            break
    k = int(done)
    if status == SimulationStatus.COMPLETED and singular_law:  # as run_closed_loop: the law met a singular J
        status = SimulationStatus.SINGULARITY
    tau_out, err = TAU[:k], E[:k]
    metrics = _metrics(mech, err, tau_out, period)
    metrics.update(max_loop_gap=float(gap_max), max_off_space=float(off_max), plant="mujoco",
                   mujoco_timestep=float(step), substeps=int(sub))
    msg = why or status_message(status, mech)
    msg += "" if k == K else f" at t = {k * period:.3f} s"
    return ClosedLoopResult(reference.t[:k], P[:k], RR[:k], VV[:k], Q[:k], tau_out, err, reference, status, msg,
                            metrics, controller, mech.pose_space, Z[:k])


def simulate_mujoco(mech, duration, *, dt=1e-3, substeps=4, pose0=None, V0=None, tau=None, check_limits=True,
                    loop_tolerance=1e-4):
    """Forward dynamics of the family's MuJoCo model under a sampled τ (the open-loop twin of `mechanism.simulate`).

    τ_k is held over [t_k, t_{k+1}) (zero-order hold) while MuJoCo RK4 takes ``substeps`` steps
    of dt/substeps; the state is read from the platform body at the samples, as in
    `run_closed_loop_mujoco`.

    Parameters
    ----------
    mech : model or Mechanism
        With inertia data.
    duration, dt : float
        s (dt: the sample period of τ and of the output).
    substeps : int
        MuJoCo steps per sample.
    pose0 : native pose, optional
        Default home.
    V0 : array_like (m,), optional
        Pose-space twist (default 0).
    tau : array_like (n,) or (K, n), optional
        Actuator efforts (N or N·m), K = round(duration/dt); default 0.
    check_limits : bool
        Stop when an actuated joint leaves its range.
    loop_tolerance : float
        Largest loop-closure gap (m) before the run stops (LIMB_OPEN).

    Returns
    -------
    dynamics.SimulationResult
        K + 1 samples up to the stopping event (``q``: MuJoCo's actuated joints).

    References
    ----------
    Taghirad §5 (the dynamics MuJoCo integrates, M V̇ + h = J_xᵀ J_q⁻ᵀ τ); beyond the book: MuJoCo RK4.
    """
    from ..dynamics.simulate import SimulationResult
    from .motion import _seq, _start, held_efforts

    mj = require_mujoco()
    mech = as_mechanism(mech)
    if not mech.has_dynamics:
        raise InvalidInputError(f"the plant '{getattr(mech.model, 'name', '')}' has no inertia data")
    duration = as_positive_scalar(duration, "duration")
    dt = as_positive_scalar(dt, "dt")
    K = int(round(duration / dt))
    if K < 1:
        raise InvalidInputError(f"duration ({duration:g} s) must be at least one step dt ({dt:g} s)")
    step, sub = _substeps(dt, None, substeps)
    loop_tol = as_positive_scalar(loop_tolerance, "loop_tolerance")
    p0, R0, V0 = _start(mech, pose0, V0)
    n, m = mech.n_actuators, mech.m
    tau_seq = _seq(tau, K, n, "tau")
    plant = _Plant(mj, mech, step)
    plant.set_state(p0, R0, V0)
    desc, qlim = mech._desc, mech.q_limits
    det0 = _det_jx_at(desc, p0, R0, n)
    P = np.full((K + 1, 3), np.nan)
    RR = np.full((K + 1, 3, 3), np.nan)
    VV = np.full((K + 1, m), np.nan)
    Q = np.full((K + 1, n), np.nan)
    status, why, last = SimulationStatus.COMPLETED, "", K
    for k in range(K + 1):
        p, R, V, q, gap, _ = plant.read()
        P[k], RR[k], VV[k], Q[k] = p, R, V, q
        if k > 0:
            status, why = _event(desc, n, det0, p, R, V, q, gap, loop_tol, check_limits, qlim)
            if status != SimulationStatus.COMPLETED:
                last = k
                break
        if k == K:
            break
        if not plant.step(tau_seq[k], sub):
            status, why, last = SimulationStatus.NON_FINITE, "MuJoCo flagged a non-finite or diverging state", k
            break
    msg = why or status_message(status, mech)
    return SimulationResult(np.arange(last + 1) * dt, P[:last + 1], RR[:last + 1], VV[:last + 1], None,
                            held_efforts(tau_seq, last + 1), status, msg, Q[:last + 1], mech.pose_space)


def _exp_left(th, R):
    """exp([θ]×) R (the sensor's orientation noise, as the compiled loop applies it)."""
    if not np.any(th):
        return R
    from ..spatial._kernels import so3_exp_left_update_into

    out = np.empty((3, 3))
    so3_exp_left_update_into(float(th[0]), float(th[1]), float(th[2]), np.ascontiguousarray(R), out)
    return out
