"""Dynamics sections of the benchmark runner (a mixin of ``run.Runner``).

* ``dyn-terms``: M, C, G (``dynamics_terms``, ``_kernels.terms_batch``) and the forward-dynamics
  right-hand side (``forward_dynamics``, ``_kernels.forward_dynamics_batch``) against the plain-numpy
  closed form of ``_baseline.py`` (errata §C5/§C6).
* ``simulate``: 10 s of free motion at 1 ms with RKMK4 (``dynamics.simulate``, ``_kernels.simulate_rk4``)
  against MuJoCo's ``mj_step`` (Python loop) and ``mujoco.rollout`` on the exported model.
* ``inverse-dynamics``: ``inverse_dynamics`` / ``_kernels.inverse_dynamics_batch`` along a smooth
  trajectory against numpy, MuJoCo ``mj_inverse`` and ``mj_inverse`` + the hard-constraint leg-force
  solve ``mujoco_io.mujoco_inverse_leg_forces``.

Same conventions as the kinematics sections: correctness checks first (a failed check drops the
section's rows), warm-up call, median over repeats, baselines measured in the same run.
"""

from __future__ import annotations

import numpy as np

import _baseline as NB
from _harness import CheckError, Stats, fmt_time, measure
from _workload import multisine_motion, random_poses, random_twists

try:  # the MuJoCo rows are optional
    import mujoco
except ImportError:  # pragma: no cover - depends on the environment
    mujoco = None

# Targets of the project issue (reported, not asserted).
SIM_DURATION = 10.0  # s of simulated time
SIM_DT = 1e-3  # s
SIM_TARGET_WALL = 0.065  # s of wall time for the 10 s run
SIM_TARGET_RATIO = 2.0  # at least this many times faster than MuJoCo's mj_step loop
ID_TARGET = 2e-6  # s per trajectory sample, batched
# Acceptance of the correctness checks.
DYN_RTOL = 1e-10  # ours vs the numpy closed form, relative (per state: max|Δ| / max|ref|)
MJ_TAU_RTOL = 1e-6  # inverse dynamics vs MuJoCo's leg-force solve, relative per sample
SIM_ENERGY_RTOL = 1e-9  # kinetic-energy drift of the free motion, relative
MJ_POSE_ATOL = 1e-6  # end pose, ours vs MuJoCo (m, rotation-matrix entries): soft loop constraints
MJ_LOOP_ATOL = 1e-6  # m, MuJoCo's loop-closure error at the end of the run
MOTION_FD_RTOL = 1e-6  # the trajectory's V, V̇ vs central differences of p, R, V

SIM_V0 = (0.0, 0.0, 0.0, 0.0, 0.0, 1e-3)  # initial twist: 1 mrad/s about z


def _check(cond: bool, msg: str) -> None:
    if not cond:
        raise CheckError(msg)


def rel_err(x, ref) -> float:
    """max over items k of max|x_k − ref_k| / max|ref_k| (items along axis 0)."""
    x = np.asarray(x, dtype=float)
    ref = np.asarray(ref, dtype=float)
    ax = tuple(range(1, ref.ndim))
    den = np.max(np.abs(ref), axis=ax) if ax else np.abs(ref)
    num = np.max(np.abs(x - ref), axis=ax) if ax else np.abs(x - ref)
    return float(np.max(num / np.where(den > 0, den, 1.0)))


def _chunked(fn, n, chunk, *arrays):
    """fn on consecutive slices of the arrays (numpy baselines at large N without huge temporaries)."""
    outs = []
    for k0 in range(0, n, chunk):
        r = fn(*(None if x is None else x[k0:k0 + chunk] for x in arrays))
        outs.append(r if isinstance(r, tuple) else (r,))
    res = tuple(np.concatenate(parts) for parts in zip(*outs, strict=True))
    return res if len(res) > 1 else res[0]


def _motion_fd_error(home, speed) -> float:
    """Largest relative error of the trajectory's closed-form V, V̇ against central differences."""
    h = 1e-5
    worst = 0.0
    for t0 in (0.37, 4.1, 23.9):
        _, p, R, V, Vd = multisine_motion(home, 3, dt=h, speed=speed, t0=t0 - h)
        W = (R[2] - R[0]) / (2 * h) @ R[1].T
        fd = np.concatenate([(p[2] - p[0]) / (2 * h), [W[2, 1], W[0, 2], W[1, 0]]])
        worst = max(worst, float(np.max(np.abs(fd - V[1])) / np.max(np.abs(V[1]))),
                    float(np.max(np.abs((V[2] - V[0]) / (2 * h) - Vd[1])) / np.max(np.abs(Vd[1]))))
    return worst


class DynamicsBenchmarks:
    """Mixin: needs ``cfg``, ``robot``, ``use_mujoco``, ``_row``, ``_time``, ``_diag``, ``notes``."""

    def _time_reps(self, fn, reps, calls=1) -> Stats:
        fn()  # warm-up
        return measure(fn, reps, calls)

    def _mujoco_available(self, what: str) -> bool:
        if mujoco is None:
            self.notes[f"mujoco_{what}"] = f"{what}: mujoco not installed -- MuJoCo baselines skipped"
            print(f"  {what}: mujoco not installed -- MuJoCo baselines skipped", flush=True)
            return False
        if not self.use_mujoco:
            self.notes[f"mujoco_{what}"] = f"{what}: MuJoCo baselines skipped (--skip mujoco)"
            return False
        return True

    # ------------------------------------------------------------------ M, C, G and the forward-dynamics RHS
    def bench_dyn_terms(self) -> None:
        from parallel_robots.dynamics import _kernels as DK
        from parallel_robots.dynamics import dynamics_terms, forward_dynamics
        from parallel_robots.dynamics.closed_form import pack_parameters

        cfg, robot = self.cfg, self.robot
        a, b = robot.a_A, robot.b_B
        dp = NB.dyn_params(robot)
        par = pack_parameters(robot)
        N = cfg["dyn_n"]
        Nb = min(N, cfg["dyn_base_n"])
        ch = cfg["dyn_base_n"]
        P, R = random_poses(robot.home_position, N, seed=11)
        V = random_twists(N, seed=12)
        Vd_ref = random_twists(N, seed=13, v_range=5.0, w_range=10.0)
        Fd = random_twists(N, seed=14, v_range=50.0, w_range=10.0)

        # ---- correctness before timing: every state, kernel and public, against numpy
        rM, rC, rG = _chunked(lambda p, r, v: NB.dynamics_terms_batch(a, b, dp, p, r, v), N, ch, P, R, V)
        Mo, Co, Go = np.empty((N, 6, 6)), np.empty((N, 6, 6)), np.empty((N, 6))
        DK.terms_batch(a, b, par, P, R, V, Mo, Co, Go)
        chk_k = {"M_rel_err": rel_err(Mo, rM), "C_rel_err": rel_err(Co, rC), "G_rel_err": rel_err(Go, rG)}
        pub = dynamics_terms(robot, P, R, V)
        chk_p = {"M_rel_err": rel_err(pub.M, rM), "C_rel_err": rel_err(pub.C, rC), "G_rel_err": rel_err(pub.G, rG)}
        for nm, chk in (("terms_batch", chk_k), ("dynamics_terms", chk_p)):
            for k, e in chk.items():
                _check(e <= DYN_RTOL, f"{nm} {k[0]} differs from the numpy closed form by {e:.3g} (relative)")
        sym = float(np.max(np.abs(Mo - np.swapaxes(Mo, 1, 2))))
        _check(sym <= 1e-12 * float(np.max(np.abs(Mo))), f"M not symmetric ({sym:.3g})")
        chk_k["M_asymmetry"] = sym
        # forward dynamics: τ from the numpy inverse dynamics of V̇_ref, so V̇ must come back
        tau = _chunked(lambda p, r, v, vd, f: NB.inverse_dynamics_batch(a, b, dp, p, r, v, vd, f), N, ch,
                       P, R, V, Vd_ref, Fd)
        rVd = _chunked(lambda p, r, v, t, f: NB.forward_dynamics_batch(a, b, dp, p, r, v, t, f), N, ch,
                       P, R, V, tau, Fd)
        e_base = rel_err(rVd, Vd_ref)
        _check(e_base <= DYN_RTOL, f"numpy forward(inverse(V̇)) differs from V̇ by {e_base:.3g}")
        Vdo = np.empty((N, 6))
        stf = np.empty(N, dtype=np.int64)
        DK.forward_dynamics_batch(a, b, par, P, R, V, tau, Fd, Vdo, stf)
        _check(not np.any(stf), f"forward_dynamics_batch: {np.count_nonzero(stf)} non-SPD mass matrices")
        e_fk = rel_err(Vdo, rVd)
        e_fp = rel_err(forward_dynamics(robot, P, R, V, tau, F_d=Fd), rVd)
        _check(e_fk <= DYN_RTOL, f"forward_dynamics_batch differs from numpy by {e_fk:.3g} (relative)")
        _check(e_fp <= DYN_RTOL, f"forward_dynamics differs from numpy by {e_fp:.3g} (relative)")
        # single state from Python
        M1 = cfg["dyn_calls"]
        Mb1 = min(M1, cfg["dyn_base_calls"])
        items = [(P[k], R[k], V[k]) for k in range(M1)]
        singles = [dynamics_terms(robot, p, r, v) for p, r, v in items]
        chk_s = {"M_rel_err": rel_err([t.M for t in singles], rM[:M1]),
                 "C_rel_err": rel_err([t.C for t in singles], rC[:M1]),
                 "G_rel_err": rel_err([t.G for t in singles], rG[:M1])}
        for k, e in chk_s.items():
            _check(e <= DYN_RTOL, f"dynamics_terms (1 state) {k[0]} differs from numpy by {e:.3g}")

        # ---- timing
        def base_single():
            f = NB.dynamics_terms_batch
            for p, r, v in items[:Mb1]:
                f(a, b, dp, p[None], r[None], v[None])

        def pub_single():
            for p, r, v in items:
                dynamics_terms(robot, p, r, v)

        base1 = self._time(base_single, calls=Mb1, base=True)
        st_s = self._time(pub_single, calls=M1)
        self._row(name="DYN dynamics_terms (public, 1 state)", key="dyn_terms_single_public", n=M1, poses_per_call=1,
                  stats=st_s, baseline=base1, baseline_name="numpy closed form, 1 state", baseline_n=Mb1,
                  baseline_poses_per_call=1, checks=chk_s, table="dynamics")
        Pb, Rb, Vb = P[:Nb], R[:Nb], V[:Nb]
        base = self._time(lambda: NB.dynamics_terms_batch(a, b, dp, Pb, Rb, Vb), base=True)
        common = dict(n=N, poses_per_call=N, baseline=base, baseline_name="numpy closed form, batch",
                      baseline_n=Nb, baseline_poses_per_call=Nb, table="dynamics")
        st_bp = self._time(lambda: dynamics_terms(robot, P, R, V))
        self._row(name="DYN dynamics_terms (public, batch)", key="dyn_terms_batch_public", stats=st_bp,
                  checks=chk_p, **common)
        st_k = self._time(lambda: DK.terms_batch(a, b, par, P, R, V, Mo, Co, Go))
        self._row(name="DYN terms_batch (raw kernel, prealloc)", key="dyn_terms_kernel", stats=st_k, checks=chk_k,
                  **common)
        _check(np.array_equal(Mo, pub.M) and np.array_equal(Co, pub.C) and np.array_equal(Go, pub.G),
               "timed terms_batch output changed")
        Tb, Fb = tau[:Nb], Fd[:Nb]
        fbase = self._time(lambda: NB.forward_dynamics_batch(a, b, dp, Pb, Rb, Vb, Tb, Fb), base=True)
        fcommon = dict(common, baseline=fbase, baseline_name="numpy M,C,G + solve, batch")
        st_fp = self._time(lambda: forward_dynamics(robot, P, R, V, tau, F_d=Fd))
        self._row(name="DYN forward_dynamics (public, batch)", key="dyn_fwd_public", stats=st_fp,
                  checks={"Vdot_rel_err": e_fp, "baseline_roundtrip_rel_err": e_base}, **fcommon)
        st_fk = self._time(lambda: DK.forward_dynamics_batch(a, b, par, P, R, V, tau, Fd, Vdo, stf))
        self._row(name="DYN forward_dynamics_batch (raw kernel)", key="dyn_fwd_kernel", stats=st_fk,
                  checks={"Vdot_rel_err": e_fk}, **fcommon)

        # ---- where the single-state call spends its time
        sec = "Dynamics terms M, C, G: one state from Python"
        M1o, C1o, G1o = np.empty((1, 6, 6)), np.empty((1, 6, 6)), np.empty((1, 6))
        items1 = [(P[k:k + 1], R[k:k + 1], V[k:k + 1]) for k in range(M1)]

        def raw1():
            f = DK.terms_batch
            for p, r, v in items1:
                f(a, b, par, p, r, v, M1o, C1o, G1o)

        s_raw1 = self._time(raw1, calls=M1)
        self._diag(sec, "A  terms_batch compute only (batch / N)", N, Stats([x / N for x in st_k.samples]),
                   f"{st_k.median / N * 1e9:.0f} ns/state, no Python")
        self._diag(sec, "B  raw terms_batch on a 1-state batch, from Python", M1, s_raw1,
                   f"numba dispatch of 9 arguments ~ B - A = {fmt_time(s_raw1.median - st_k.median / N)}")
        self._diag(sec, "C  public dynamics_terms (1 state)", M1, st_s,
                   f"wrapper C - B = {fmt_time(st_s.median - s_raw1.median)} "
                   f"({(st_s.median - s_raw1.median) / st_s.median:.0%} of the call)")
        try:
            from parallel_robots.dynamics.closed_form import DynamicsTerms, _state
            from parallel_robots.kinematics._common import unflatten

            def v_pack():
                for _ in range(M1):
                    pack_parameters(robot)

            p0, R0, V0 = P[0], R[0], V[0]

            def v_state():
                for _ in range(M1):
                    _state(robot, p0, R0, V0)

            def v_out():
                for _ in range(M1):
                    DynamicsTerms(unflatten(np.empty((1, 6, 6)), ()), unflatten(np.empty((1, 6, 6)), ()),
                                  unflatten(np.empty((1, 6)), ()))

            parts = [("  part of C-B: pack_parameters(robot)", self._time(v_pack, calls=M1),
                      "np.stack + concatenate of the inertial parameters, every call"),
                     ("  part of C-B: _state (validation: as_vectors, as_rotations, flatten)",
                      self._time(v_state, calls=M1), "flat_poses + as_vectors(V)"),
                     ("  part of C-B: 3 output allocations + unflatten + DynamicsTerms",
                      self._time(v_out, calls=M1), "")]
            for nm, st, note in parts:
                self._diag(sec, nm, M1, st, note)
            rest = (st_s.median - s_raw1.median) - sum(st.median for _, st, _ in parts)
            self._diag(sec, "  rest of C-B (derived)", M1, None, f"{fmt_time(rest)}: call, attribute lookups")
        except ImportError as exc:
            self._diag(sec, f"wrapper breakdown skipped ({exc})", M1, None)
        sec = f"Dynamics terms, batch N={N:,}"
        self._diag(sec, "raw terms_batch (M, C, G)", N, st_k, f"{st_k.median / N * 1e9:.0f} ns/state")
        self._diag(sec, "public dynamics_terms (batch)", N, st_bp,
                   f"overhead {(st_bp.median - st_k.median) / N * 1e9:.0f} ns/state (validation, pack, allocation "
                   f"of {N * 78 * 8 / 1e6:.0f} MB of output)")
        self._diag(sec, "raw forward_dynamics_batch (C V only + Cholesky)", N, st_fk,
                   f"{st_fk.median / N * 1e9:.0f} ns/state")
        self._diag(sec, "public forward_dynamics (batch)", N, st_fp,
                   f"overhead {(st_fp.median - st_fk.median) / N * 1e9:.0f} ns/state")

    # ------------------------------------------------------------------ 10 s of forward dynamics
    def bench_simulate(self) -> None:
        from parallel_robots.dynamics import _kernels as DK
        from parallel_robots.dynamics import mechanical_energy, simulate
        from parallel_robots.dynamics.closed_form import pack_parameters

        cfg = self.cfg
        robot = self.robot.replace(gravity=(0.0, 0.0, 0.0))
        a, b = robot.a_A, robot.b_B
        par = pack_parameters(robot)
        n_steps = int(round(SIM_DURATION / SIM_DT))
        V0 = np.array(SIM_V0)
        p0 = np.array(robot.home_position, dtype=float)
        R0 = np.array(robot.home_rotation, dtype=float)
        tau = np.zeros(robot.n_legs)

        def run_public():
            return simulate(robot, SIM_DURATION, dt=SIM_DT, V0=V0, tau=tau)

        # ---- correctness before timing
        res = run_public()
        _check(res.completed, f"simulate stopped early: {res.message} at t = {res.t[-1]:g} s")
        _check(len(res.t) == n_steps + 1 and abs(res.t[-1] - SIM_DURATION) < 1e-9, "simulate: wrong sample count")
        T, U = mechanical_energy(robot, res.p, res.R, res.V)
        drift = float(np.max(np.abs(T - T[0])) / T[0])
        _check(drift <= SIM_ENERGY_RTOL, f"kinetic energy drift {drift:.3g} (relative) > {SIM_ENERGY_RTOL:g}")
        _check(float(np.max(np.abs(U))) == 0.0, "potential energy not zero in zero gravity")
        Rrel = res.R[-1] @ R0.T
        angle = float(np.arccos(np.clip((np.trace(Rrel) - 1.0) / 2.0, -1.0, 1.0)))
        chk = {"completed": True, "steps": n_steps, "kinetic_energy_J": float(T[0]),
               "max_rel_energy_drift": drift, "rotation_angle_rad": angle,
               "max_platform_displacement_m": float(np.max(np.abs(res.p - p0)))}
        # raw kernel with preallocated outputs, same arguments as simulate() passes
        cb = np.where(np.isinf(robot.base_joint_max_angle), -2.0, np.cos(np.minimum(robot.base_joint_max_angle,
                                                                                     np.pi)))
        cp = np.where(np.isinf(robot.platform_joint_max_angle), -2.0,
                      np.cos(np.minimum(robot.platform_joint_max_angle, np.pi)))
        tau_s = np.ascontiguousarray(tau[None, :])
        Fd_s = np.zeros((1, 6))
        Po, Ro = np.empty((n_steps + 1, 3)), np.empty((n_steps + 1, 3, 3))
        Vo, Vdo = np.empty((n_steps + 1, 6)), np.empty((n_steps + 1, 6))
        lim = (robot.l_min, robot.l_max, robot.base_joint_axis_A, robot.platform_joint_axis_B, cb, cp)

        def run_raw(check_limits=True):
            return DK.simulate_rk4(a, b, par, p0, R0, V0, tau_s, Fd_s, SIM_DT, n_steps, *lim, check_limits,
                                   Po, Ro, Vo, Vdo)

        st, k = run_raw()
        _check(st == 0 and k == n_steps, f"simulate_rk4 returned status {st} after {k} steps")
        _check(np.array_equal(Po, res.p) and np.array_equal(Ro, res.R) and np.array_equal(Vo, res.V),
               "simulate_rk4 differs from simulate")

        # ---- MuJoCo on the exported model, same initial state, zero gravity
        mj = None
        if self._mujoco_available("simulate"):
            from parallel_robots import mujoco_io as mio

            xml = mio.export_mjcf(robot, timestep=SIM_DT, integrator="RK4")
            model = mujoco.MjModel.from_xml_string(xml)
            model.opt.gravity[:] = 0.0
            data = mujoco.MjData(model)
            qpos, qvel = mio.mujoco_state(model, robot, p0, R0, V0)

            def mj_reset(d):
                mujoco.mj_resetData(model, d)
                d.qpos[:] = qpos
                d.qvel[:] = qvel

            def run_mj():
                mj_reset(data)
                step = mujoco.mj_step
                for _ in range(n_steps):
                    step(model, data)

            run_mj()
            pm, Rm, Vm = mio.our_state(model, data, robot)
            loop = mio.loop_closure_error(model, data)
            mchk = {"time_s": float(data.time), "loop_closure_error_m": loop,
                    "platform_position_diff_m": float(np.max(np.abs(pm - res.p[-1]))),
                    "platform_rotation_diff": float(np.max(np.abs(Rm - res.R[-1]))),
                    "twist_diff": float(np.max(np.abs(Vm - res.V[-1]))),
                    "solver_iterations_last_step": int(data.solver_niter[0])}
            _check(abs(data.time - SIM_DURATION) < 1e-9, f"MuJoCo time {data.time} != {SIM_DURATION}")
            _check(loop <= MJ_LOOP_ATOL, f"MuJoCo loop-closure error {loop:.3g} m > {MJ_LOOP_ATOL:g}")
            _check(mchk["platform_position_diff_m"] <= MJ_POSE_ATOL and mchk["platform_rotation_diff"] <= MJ_POSE_ATOL,
                   f"MuJoCo end pose differs from ours by {mchk['platform_position_diff_m']:.3g} m / "
                   f"{mchk['platform_rotation_diff']:.3g}")
            chk["mujoco"] = mchk
            kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
            nstate = mujoco.mj_stateSize(model, kind)
            s_end = np.empty(nstate)
            mujoco.mj_getState(model, data, s_end, kind)
            mj = dict(model=model, data=data, run=run_mj, reset=mj_reset)
            try:
                from mujoco import rollout as mj_rollout
            except ImportError:
                mj_rollout = None
            if mj_rollout is not None:
                d0 = mujoco.MjData(model)
                mj_reset(d0)
                s0 = np.empty(nstate)
                mujoco.mj_getState(model, d0, s0, kind)
                s0 = s0[None, :]
                d_ro = mujoco.MjData(model)
                st_out = np.empty((1, n_steps, nstate))

                def run_ro():
                    mj_rollout.rollout(model, d_ro, s0, nstep=n_steps, state=st_out)

                run_ro()
                e_ro = float(np.max(np.abs(st_out[0, -1] - s_end)))
                _check(e_ro <= 1e-12, f"mujoco.rollout end state differs from the mj_step loop by {e_ro:.3g}")
                mchk["rollout_vs_mj_step_end_state_diff"] = e_ro
                mj["rollout"] = run_ro
            else:
                self.notes["mujoco_rollout"] = "simulate: mujoco.rollout not available in this MuJoCo version"

        # ---- timing
        reps = cfg["mj_repeats"]
        base = base_ro = None
        if mj is not None:
            base = self._time_reps(mj["run"], reps)
            if "rollout" in mj:
                base_ro = self._time_reps(mj["rollout"], reps)
        common = dict(n=n_steps, poses_per_call=n_steps, baseline=base, baseline_name="MuJoCo mj_step, Python loop",
                      baseline_n=n_steps, baseline_poses_per_call=n_steps,
                      target=("max_per_call", SIM_TARGET_WALL), min_ratio=SIM_TARGET_RATIO, table="dynamics")
        st_pub = self._time(run_public)
        self._row(name="SIM simulate 10 s @ 1 ms, RKMK4 (public)", key="sim_public", stats=st_pub, checks=chk,
                  **common)
        st_raw = self._time(run_raw)
        self._row(name="SIM simulate_rk4 (raw kernel, prealloc)", key="sim_kernel", stats=st_raw, checks=chk,
                  **common)
        _check(np.array_equal(Po, res.p) and np.array_equal(Ro, res.R), "timed simulate_rk4 output changed")
        if base_ro is not None:
            self._row(name="SIM simulate 10 s (public) vs mujoco.rollout", key="sim_public_vs_rollout", n=n_steps,
                      poses_per_call=n_steps, stats=st_pub, baseline=base_ro,
                      baseline_name="mujoco.rollout (C++ loop, 1 thread)", baseline_n=n_steps,
                      baseline_poses_per_call=n_steps, checks={"same_timing_as": "sim_public"}, table="dynamics")

        # ---- where a step's time goes
        sec = f"simulate {SIM_DURATION:g} s at {SIM_DT * 1e3:g} ms ({n_steps:,} RKMK4 steps, zero gravity, τ = 0)"
        Nf = 10_000
        Pf, Rf = random_poses(robot.home_position, Nf, seed=21, pos_range=0.01, rot_range=0.02)
        Vf = random_twists(Nf, seed=22, v_range=0.01, w_range=0.01)
        tf, Fdf = np.zeros((Nf, robot.n_legs)), np.zeros((Nf, 6))
        Vdf, stf = np.empty((Nf, 6)), np.empty(Nf, dtype=np.int64)
        s_rhs = self._time(lambda: DK.forward_dynamics_batch(a, b, par, Pf, Rf, Vf, tf, Fdf, Vdf, stf))
        rhs = s_rhs.median / Nf
        s_nolim = self._time(lambda: run_raw(False))
        self._diag(sec, "raw simulate_rk4, per step", n_steps, Stats([x / n_steps for x in st_raw.samples]),
                   f"{st_raw.median * 1e3:.1f} ms per run")
        self._diag(sec, "  RHS evaluations: 5 per step x forward_dynamics_batch/state", Nf,
                   Stats([5 * x / Nf for x in s_rhs.samples]),
                   f"{5 * rhs / (st_raw.median / n_steps):.0%} of a step ({rhs * 1e9:.0f} ns each: 4 RK stages + "
                   "V̇ at the new state, which the next step's stage 1 recomputes)")
        self._diag(sec, "  estimate: with stage 1 reusing that V̇ (4 RHS per step)", n_steps, None,
                   f"~{fmt_time(st_raw.median - n_steps * rhs)} per run ({rhs * n_steps * 1e3:.1f} ms less)")
        lim_cost = (st_raw.median - s_nolim.median) / n_steps
        self._diag(sec, "  stroke + joint-cone checks (run without check_limits)", n_steps,
                   Stats([x / n_steps for x in s_nolim.samples]),
                   f"limit checks cost {lim_cost * 1e9:.0f} ns/step")
        rest = st_raw.median / n_steps - 5 * rhs - lim_cost
        self._diag(sec, "  rest (derived): det J, 5 SO(3) exp + 4 J_l⁻¹, stage sums, copies", n_steps, None,
                   f"{rest * 1e9:.0f} ns/step")
        self._diag(sec, "public simulate", 1, st_pub,
                   f"overhead over the kernel {fmt_time(st_pub.median - st_raw.median)} per run (validation, "
                   f"{(n_steps + 1) * 24 * 8 / 1e6:.1f} MB of outputs, τ expansion, SimulationResult)")
        if mj is not None:
            model, data = mj["model"], mj["data"]
            self._diag(sec, "MuJoCo mj_step (RK4), Python loop, per step", n_steps,
                       Stats([x / n_steps for x in base.samples]),
                       f"{base.median:.3g} s per run; nv = {model.nv}, {model.neq} connect constraints "
                       f"({3 * model.neq} rows), Newton solver, {chk['mujoco']['solver_iterations_last_step']} "
                       "iteration(s) at the last step")
            if base_ro is not None:
                self._diag(sec, "mujoco.rollout, per step", n_steps, Stats([x / n_steps for x in base_ro.samples]),
                           f"Python-loop overhead of mj_step ~ {(base.median - base_ro.median) / n_steps * 1e9:.0f} "
                           "ns/step")
            mj["reset"](data)
            nf = 2000

            def fwd():
                f = mujoco.mj_forward
                for _ in range(nf):
                    f(model, data)

            s_fwd = self._time_reps(fwd, reps, calls=nf)
            self._diag(sec, "  MuJoCo mj_forward, per call", nf, s_fwd,
                       f"mj_step with RK4 makes ~4 forward passes: 4 x mj_forward = "
                       f"{4 * s_fwd.median / (base.median / n_steps):.0%} of mj_step")

    # ------------------------------------------------------------------ inverse dynamics
    def bench_inverse_dynamics(self) -> None:
        from parallel_robots.dynamics import _kernels as DK
        from parallel_robots.dynamics import inverse_dynamics
        from parallel_robots.dynamics.closed_form import pack_parameters

        cfg, robot = self.cfg, self.robot
        a, b = robot.a_A, robot.b_B
        dp = NB.dyn_params(robot)
        par = pack_parameters(robot)
        N = cfg["id_n"]
        Nb = min(N, cfg["dyn_base_n"])
        speed = 2.0
        _, P, R, V, Vd = multisine_motion(robot.home_position, N, speed=speed)
        Fd = np.zeros((N, 6))

        # ---- correctness before timing
        e_fd = _motion_fd_error(robot.home_position, speed)
        _check(e_fd <= MOTION_FD_RTOL, f"trajectory V, V̇ disagree with central differences by {e_fd:.3g}")
        ref = _chunked(lambda p, r, v, vd: NB.inverse_dynamics_batch(a, b, dp, p, r, v, vd), N, cfg["dyn_base_n"],
                       P, R, V, Vd)
        tau_p = inverse_dynamics(robot, P, R, V, Vd)
        tau_k, st_k = np.empty((N, robot.n_legs)), np.empty(N, dtype=np.int64)
        DK.inverse_dynamics_batch(a, b, par, P, R, V, Vd, Fd, tau_k, st_k)
        _check(not np.any(st_k), f"inverse_dynamics_batch: {np.count_nonzero(st_k)} singular states")
        e_p, e_k = rel_err(tau_p, ref), rel_err(tau_k, ref)
        _check(e_p <= DYN_RTOL, f"inverse_dynamics differs from numpy by {e_p:.3g} (relative)")
        _check(e_k <= DYN_RTOL, f"inverse_dynamics_batch differs from numpy by {e_k:.3g} (relative)")
        chk = {"tau_rel_err_vs_numpy": e_p, "motion_fd_rel_err": e_fd, "max_abs_tau_N": float(np.max(np.abs(ref))),
               "max_abs_acc": float(np.max(np.abs(Vd)))}

        mj = None
        if self._mujoco_available("inverse dynamics"):
            import time

            from parallel_robots import mujoco_io as mio

            model = mujoco.MjModel.from_xml_string(mio.export_mjcf(robot, timestep=SIM_DT, integrator="RK4"))
            model.opt.gravity[:] = robot.gravity
            data = mujoco.MjData(model)
            K = min(N, cfg["mj_id_n"])
            t0 = time.perf_counter()
            Q, QV, QA = np.empty((K, model.nq)), np.empty((K, model.nv)), np.empty((K, model.nv))
            for k in range(K):
                Q[k], QV[k] = mio.mujoco_state(model, robot, P[k], R[k], V[k])
                QA[k] = mio.mujoco_acceleration(model, robot, P[k], R[k], V[k], Vd[k])
            prep = (time.perf_counter() - t0) / K
            tau_m, resid = np.empty((K, model.nu)), np.empty(K)
            qfrc = np.empty((K, model.nv))

            def run_legs():
                f = mio.mujoco_inverse_leg_forces
                for k in range(K):
                    data.qpos[:] = Q[k]
                    data.qvel[:] = QV[k]
                    o = f(model, data, qacc=QA[k])
                    tau_m[k] = o.tau
                    resid[k] = o.residual

            def run_inv():
                f = mujoco.mj_inverse
                for k in range(K):
                    data.qpos[:] = Q[k]
                    data.qvel[:] = QV[k]
                    data.qacc[:] = QA[k]
                    f(model, data)
                    qfrc[k] = data.qfrc_inverse

            run_legs()
            e_m = rel_err(tau_p[:K], tau_m)
            _check(e_m <= MJ_TAU_RTOL, f"inverse_dynamics differs from MuJoCo's leg-force solve by {e_m:.3g}")
            run_inv()
            _check(bool(np.all(np.isfinite(qfrc))), "mj_inverse returned non-finite forces")
            chk["mujoco"] = {"samples": K, "tau_rel_err_vs_mujoco_leg_forces": e_m,
                             "max_leg_force_solve_residual_N": float(np.max(resid)),
                             "state_conversion_s_per_sample": prep}
            mj = dict(K=K, model=model, data=data, legs=run_legs, inv=run_inv, Q=Q, QV=QV, QA=QA, prep=prep)

        # ---- timing
        Pb, Rb, Vb, Vdb = P[:Nb], R[:Nb], V[:Nb], Vd[:Nb]
        base = self._time(lambda: NB.inverse_dynamics_batch(a, b, dp, Pb, Rb, Vb, Vdb), base=True)
        common = dict(n=N, poses_per_call=N, baseline=base, baseline_name="numpy closed form + solve, batch",
                      baseline_n=Nb, baseline_poses_per_call=Nb, target=("max_per_pose", ID_TARGET),
                      table="dynamics")
        st_p = self._time(lambda: inverse_dynamics(robot, P, R, V, Vd))
        self._row(name="ID  inverse_dynamics (public, batch)", key="id_public", stats=st_p, checks=chk, **common)
        st_r = self._time(lambda: DK.inverse_dynamics_batch(a, b, par, P, R, V, Vd, Fd, tau_k, st_k))
        self._row(name="ID  inverse_dynamics_batch (raw kernel)", key="id_kernel", stats=st_r,
                  checks={"tau_rel_err_vs_numpy": e_k}, **common)
        _check(np.array_equal(tau_k, tau_p), "timed inverse_dynamics_batch output changed")
        if mj is not None:
            K, reps = mj["K"], cfg["mj_repeats"]
            b_inv = self._time_reps(mj["inv"], reps, calls=K)
            b_legs = self._time_reps(mj["legs"], reps, calls=K)
            mcommon = dict(n=N, poses_per_call=N, stats=st_p, baseline_n=K, baseline_poses_per_call=1,
                           table="dynamics", checks={"same_timing_as": "id_public"})
            self._row(name="ID  inverse_dynamics (public) vs mj_inverse", key="id_public_vs_mj_inverse",
                      baseline=b_inv, baseline_name="MuJoCo mj_inverse per sample (soft loops)", **mcommon)
            self._row(name="ID  inverse_dynamics (public) vs mj_inverse + legs",
                      key="id_public_vs_mj_leg_forces", baseline=b_legs,
                      baseline_name="mujoco_inverse_leg_forces per sample", **mcommon)

        # ---- breakdown
        sec = (f"inverse dynamics along the trajectory, N={N:,} (multi-sine x{speed:g}, |V̇| up to "
               f"{chk['max_abs_acc']:.3g})")
        self._diag(sec, "raw inverse_dynamics_batch", N, st_r, f"{st_r.median / N * 1e9:.0f} ns/sample")
        self._diag(sec, "public inverse_dynamics", N, st_p,
                   f"overhead {(st_p.median - st_r.median) / N * 1e9:.0f} ns/sample")
        try:
            from parallel_robots._validation import as_rotations

            s = self._time(lambda: as_rotations(R, "R"))
            self._diag(sec, "  part of it: as_rotations(R) on (N,3,3)", N, s, f"{s.median / N * 1e9:.0f} ns/sample")
        except ImportError as exc:
            self._diag(sec, f"validation breakdown skipped ({exc})", N, None)
        if mj is not None:
            K, model, data = mj["K"], mj["model"], mj["data"]
            self._diag(sec, "MuJoCo mj_inverse per sample (state copy + call)", K, b_inv,
                       "soft loop constraints: qfrc_inverse, not the leg forces")
            self._diag(sec, "MuJoCo mujoco_inverse_leg_forces per sample", K, b_legs,
                       "mj_inverse without constraints + connect Jacobians + least squares")
            try:
                from parallel_robots.mujoco_io import _actuator_matrix, _connect_jacobians

                Q, QV, QA = mj["Q"], mj["QV"], mj["QA"]
                Kp = min(K, 300)
                old = model.opt.disableflags

                def inv_nc():
                    f = mujoco.mj_inverse
                    model.opt.disableflags = old | int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
                    try:
                        for k in range(Kp):
                            data.qpos[:] = Q[k]
                            data.qvel[:] = QV[k]
                            data.qacc[:] = QA[k]
                            f(model, data)
                    finally:
                        model.opt.disableflags = old

                def jac():
                    for _ in range(Kp):
                        _connect_jacobians(model, data)

                Bm = _actuator_matrix(model)
                A = np.hstack([Bm, _connect_jacobians(model, data).T])
                rhs = np.array(data.qfrc_inverse)

                def act():
                    for _ in range(Kp):
                        _actuator_matrix(model)

                def lsq():
                    for _ in range(Kp):
                        np.linalg.lstsq(A, rhs, rcond=None)

                for nm, fn, note in (("  part: mj_inverse with constraints disabled", inv_nc, ""),
                                     ("  part: _connect_jacobians (2 mj_jac per loop, Python)", jac,
                                      f"{model.neq} loops"),
                                     ("  part: _actuator_matrix (Python loop over actuators)", act, ""),
                                     (f"  part: np.linalg.lstsq on the {A.shape[0]}x{A.shape[1]} system", lsq, "")):
                    self._diag(sec, nm, Kp, self._time_reps(fn, cfg["mj_repeats"], calls=Kp), note)
            except ImportError as exc:
                self._diag(sec, f"MuJoCo leg-force breakdown skipped ({exc})", K, None)
            self._diag(sec, "not in the MuJoCo rows: mujoco_state + mujoco_acceleration", K, None,
                       f"{fmt_time(mj['prep'])} per sample (Python), to build qpos, qvel, qacc from (p, R, V, V̇)")
