"""Architecture benchmarks (issue 8): IK and J_x/J_q throughput of the 6-RUS, spherical 3-RUS and
planar 3-RPR kernels, the 6-RUS / 3-RPR dynamics terms and the spherical and 6-RUS all-modes FK.

Ours: the public batched calls of `parallel_robots.architectures` (validation + numba kernel).
Baseline measured in the same run: the same formulas written in vectorised numpy here
(einsum / arctan2 / arccos over the whole batch) — what a user would write without the
kernels.  Outputs are checked against the baseline before timing.  FK: one Newton solve from
the home pose, against `scipy.optimize.least_squares` on the same constraints.  No dynamics baseline:
the dynamics rows only report the throughput (the kernels' correctness is tested in
tests/architectures by an independent d'Alembert / Lagrange formulation).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

ARCH_ATOL = 1e-10  # rad / m / Jacobian entries, kernel vs numpy


def _np_rus_ik(L, P, R, branch):
    B = P[:, None, :] + np.einsum("kij,nj->kni", R, L.platform_points)
    g = B - L.crank_pivots
    r = L.crank_length
    A = 2 * r * np.sum(g * L.crank_zero, -1)
    Bc = 2 * r * np.sum(g * L.w, -1)
    C = np.sum(g * g, -1) + r ** 2 - L.rod_length ** 2
    m = np.hypot(A, Bc)
    th = np.arctan2(Bc, A) - branch * np.arccos(np.clip(C / m, -1, 1))
    return (th + np.pi) % (2 * np.pi) - np.pi


def _np_rus_jac(L, P, R, th):
    bA = np.einsum("kij,nj->kni", R, L.platform_points)
    c, s = np.cos(th)[..., None], np.sin(th)[..., None]
    rv = L.crank_length[:, None] * (c * L.crank_zero + s * L.w)
    d = P[:, None, :] + bA - L.crank_pivots - rv
    t = np.cross(L.crank_axes, rv)
    return np.concatenate([d, np.cross(bA, d)], -1), np.sum(d * t, -1)


def _np_rpr_ik(rob, X):
    c, s = np.cos(X[:, 2:3]), np.sin(X[:, 2:3])
    b = rob.platform_points
    bx = c * b[:, 0] - s * b[:, 1]
    by = s * b[:, 0] + c * b[:, 1]
    return np.hypot(X[:, :1] + bx - rob.base_points[:, 0], X[:, 1:2] + by - rob.base_points[:, 1])


class ArchitectureBenchmarks:
    def bench_architectures(self) -> None:
        import parallel_robots.architectures as A

        N = max(self.cfg["jac_batch_n"] // 10, 1000)
        rng = np.random.default_rng(7)
        hexa = A.rus_hexapod()
        sph = A.spherical_rus()
        rpr = A.planar_3rpr()
        p0, R0 = hexa.home_pose
        P = p0 + rng.uniform(-0.02, 0.02, (N, 3))
        R = Rotation.from_rotvec(rng.uniform(-0.05, 0.05, (N, 3))).as_matrix()
        Rs = Rotation.from_rotvec(rng.uniform(-0.1, 0.1, (N, 3))).as_matrix()
        X = np.column_stack([rng.uniform(-0.2, 0.2, (N, 2)), rng.uniform(-0.4, 0.4, N)])

        def check(name, ours, ref):
            err = float(np.max(np.abs(ours - ref)))
            if not err <= ARCH_ATOL:
                raise AssertionError(f"{name}: kernel differs from numpy by {err:.3g}")
            return {"max_abs_diff_vs_numpy": err}

        for label, key, model, pose, Pk, Rk in (("6-RUS", "rus", hexa, (P, R), P, R),
                                               ("spherical 3-RUS", "sph", sph, Rs, np.zeros((N, 3)), Rs)):
            L = model.limbs
            th = A.inverse_kinematics(model, pose).q
            ch = check(f"{label} IK", th, _np_rus_ik(L, Pk, Rk, L.branch))
            base = self._time(lambda L=L, Pk=Pk, Rk=Rk: _np_rus_ik(L, Pk, Rk, L.branch), base=True)
            st = self._time(lambda model=model, pose=pose: A.inverse_kinematics(model, pose))
            self._row(name=f"ARCH {label} inverse_kinematics (public, batched)", key=f"arch_{key}_ik", n=N,
                      poses_per_call=N, stats=st, baseline=base, baseline_name="numpy arctan2/arccos",
                      baseline_n=N, baseline_poses_per_call=N, checks=ch)
            Jx, Jq = A.jacobians(model, pose, q=th)
            Jx_ref, jq_ref = _np_rus_jac(L, Pk, Rk, th)
            if model.spherical:
                Jx_ref = Jx_ref[..., 3:]
            ch = check(f"{label} J_x", Jx, Jx_ref)
            ch.update(check(f"{label} J_q", np.diagonal(Jq, axis1=1, axis2=2), jq_ref))
            base = self._time(lambda L=L, Pk=Pk, Rk=Rk, th=th: _np_rus_jac(L, Pk, Rk, th), base=True)
            st = self._time(lambda model=model, pose=pose, th=th: A.jacobians(model, pose, q=th))
            self._row(name=f"ARCH {label} jacobians J_x, J_q (public)", key=f"arch_{key}_jac", n=N,
                      poses_per_call=N, stats=st, baseline=base, baseline_name="numpy einsum/cross",
                      baseline_n=N, baseline_poses_per_call=N, checks=ch)

        q = A.inverse_kinematics(rpr, X).q
        ch = check("3-RPR IK", q, _np_rpr_ik(rpr, X))
        base = self._time(lambda: _np_rpr_ik(rpr, X), base=True)
        st = self._time(lambda: A.inverse_kinematics(rpr, X))
        self._row(name="ARCH 3-RPR inverse_kinematics (public, batched)", key="arch_rpr_ik", n=N, poses_per_call=N,
                  stats=st, baseline=base, baseline_name="numpy hypot", baseline_n=N, baseline_poses_per_call=N,
                  checks=ch)

        def np_rpr_jac():
            c, s = np.cos(X[:, 2:3]), np.sin(X[:, 2:3])
            b = rpr.platform_points
            bx, by = c * b[:, 0] - s * b[:, 1], s * b[:, 0] + c * b[:, 1]
            dx = X[:, :1] + bx - rpr.base_points[:, 0]
            dy = X[:, 1:2] + by - rpr.base_points[:, 1]
            return np.stack([dx, dy, bx * dy - by * dx], -1)

        Jx, _ = A.jacobians(rpr, X, q=q)
        ch = check("3-RPR J_x", Jx, np_rpr_jac())
        base = self._time(np_rpr_jac, base=True)
        st = self._time(lambda: A.jacobians(rpr, X, q=q))
        self._row(name="ARCH 3-RPR jacobians J_x, J_q (public)", key="arch_rpr_jac", n=N, poses_per_call=N,
                  stats=st, baseline=base, baseline_name="numpy stack", baseline_n=N, baseline_poses_per_call=N,
                  checks=ch)

        Nd = max(N // 10, 100)
        V = rng.normal(size=(Nd, 6)) * 0.1
        st = self._time(lambda: A.dynamics_terms(hexa, (P[:Nd], R[:Nd]), V))
        self._row(name="ARCH 6-RUS dynamics_terms M, h (public, batched)", key="arch_rus_dyn", n=Nd,
                  poses_per_call=Nd, stats=st)
        st = self._time(lambda: A.dynamics_terms(rpr, X[:Nd], V[:, :3]))
        self._row(name="ARCH 3-RPR dynamics_terms M, h (public, batched)", key="arch_rpr_dyn", n=Nd,
                  poses_per_call=Nd, stats=st)

        # forward kinematics, single calls from the home guess (the usual warm start is closer)
        from scipy.optimize import least_squares

        calls = max(self.cfg["fk_base_calls"] // 3, 20)
        for label, key, model, pose_k in (("6-RUS", "rus", hexa, lambda k: (P[k], R[k])),
                                          ("3-RPR", "rpr", rpr, lambda k: X[k])):
            Q = A.inverse_kinematics(model, pose_k(slice(0, calls))).q
            res = [A.forward_kinematics(model, Q[k]) for k in range(calls)]
            if not all(r.converged for r in res):
                raise AssertionError(f"{label} FK did not converge on reachable poses")
            st = self._time(lambda model=model, Q=Q: [A.forward_kinematics(model, Q[k]) for k in range(calls)],
                            calls=calls)
            if key == "rpr":
                def base_fk(Q=Q):
                    for k in range(calls):
                        least_squares(lambda x, q=Q[k]: _np_rpr_ik(rpr, x[None])[0] - q, rpr.home_pose,
                                      xtol=1e-14, ftol=1e-14)
            else:
                from scipy.spatial.transform import Rotation as Rot

                def base_fk(Q=Q):
                    for k in range(calls):
                        least_squares(lambda x, q=Q[k]: np.angle(np.exp(1j * (_np_rus_ik(
                            hexa.limbs, x[None, :3], Rot.from_rotvec(x[3:]).as_matrix()[None], hexa.limbs.branch)[0]
                            - q))), np.concatenate([p0, np.zeros(3)]), xtol=1e-14, ftol=1e-14)
            base = self._time(base_fk, calls=calls, base=True)
            self._row(name=f"ARCH {label} forward_kinematics (Newton, single calls)", key=f"arch_{key}_fk",
                      n=calls, poses_per_call=1, stats=st, baseline=base, baseline_name="scipy least_squares",
                      baseline_n=calls, baseline_poses_per_call=1)

        # all assembly modes of the spherical 3-RUS (Macaulay eigenvalue method) against what one would do
        # without it: Newton from 300 random starts, deduplicated (which is not even guaranteed complete)
        import warnings

        calls_all = max(calls // 4, 5)
        Qs = A.inverse_kinematics(sph, Rs[:calls_all]).q
        starts = Rotation.random(300, random_state=3).as_matrix()

        def scan(q):
            found = []
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                for G in starts:
                    r_ = A.forward_kinematics(sph, q, guess=G)
                    if r_.converged and not any(np.max(np.abs(r_.pose - F)) < 1e-7 for F in found):
                        found.append(r_.pose)
            return found

        n_modes = []
        for k in range(calls_all):
            sols = A.forward_kinematics_all(sph, Qs[k])
            for F in scan(Qs[k]):
                if not min(np.max(np.abs(F - S)) for S in sols) < 1e-8:
                    raise AssertionError("spherical FK-all misses a mode the Newton scan found")
            n_modes.append(len(sols))
        st = self._time(lambda: [A.forward_kinematics_all(sph, Qs[k]) for k in range(calls_all)], calls=calls_all)
        base = self._time(lambda: [scan(Qs[k]) for k in range(calls_all)], calls=calls_all, base=True)
        self._row(name="ARCH spherical 3-RUS forward_kinematics_all (eigenvalues)", key="arch_sph_fk_all",
                  n=calls_all, poses_per_call=1, stats=st, baseline=base,
                  baseline_name="Newton from 300 random starts", baseline_n=calls_all, baseline_poses_per_call=1,
                  checks={"modes_per_call": n_modes})

        # all assembly modes of the 6-RUS: the 6-6 homotopy on the crank tips.  The start system
        # depends on the crank tips, i.e. on q: "new q" clears the start-system cache before every
        # call (each call pays the direct pass from the stored generic system), "repeated q" reuses it.
        # Baseline: Newton (the kernel behind forward_kinematics) from 300 random starts, deduplicated.
        from parallel_robots.architectures import _kernels as AKR
        from parallel_robots.kinematics import AssemblyStatus
        from parallel_robots.kinematics import assembly as AS

        Qh = A.inverse_kinematics(hexa, (P[:calls_all], R[:calls_all])).q
        a_, u_, e_, w_, r_, rho_, b_ = hexa.limbs.kernel_args()
        hstarts = [(p0 + np.random.default_rng(k).uniform(-0.4, 0.4, 3), Rotation.random(random_state=k).as_matrix())
                   for k in range(300)]

        def hscan(q):
            found = []
            pp, RR = np.empty(3), np.empty((3, 3))
            for ps, Rst in hstarts:
                st_, _, _ = AKR.rus_fk_newton(a_, u_, e_, w_, r_, rho_, b_, q, ps, Rst, 1e-12, 50, False, pp, RR)
                if st_ == AKR.ST_OK and not any(np.max(np.abs(pp - F[0])) + np.max(np.abs(RR - F[1])) < 1e-7
                                                for F in found):
                    found.append((pp.copy(), RR.copy()))
            return found

        n_modes_h, n_scan = [], []
        for k in range(calls_all):
            sols = A.forward_kinematics_all(hexa, Qh[k], seed=k, warn=False)
            if sols.status == AssemblyStatus.INCOMPLETE or sols.n_rejected:
                raise AssertionError(f"6-RUS FK-all: {sols.status.name}, {sols.n_rejected} rejected")
            found = hscan(Qh[k])
            for F in found:
                d = np.max(np.abs(sols.position - F[0]), axis=1) + np.max(np.abs(sols.rotation - F[1]), axis=(1, 2))
                if not d.min() < 1e-8:
                    raise AssertionError("6-RUS FK-all misses a mode the Newton scan found")
            n_modes_h.append(sols.count)
            n_scan.append(len(found))

        def fk_all_new_q():
            for k in range(calls_all):
                AS._ROBOT_CACHE.clear()
                A.forward_kinematics_all(hexa, Qh[k], seed=k, warn=False)

        st_new = self._time(fk_all_new_q, calls=calls_all)
        st_rep = self._time(lambda: [A.forward_kinematics_all(hexa, Qh[k], seed=k, warn=False)
                                     for k in range(calls_all)], calls=calls_all)
        base = self._time(lambda: [hscan(Qh[k]) for k in range(calls_all)], calls=calls_all, base=True)
        for label, key, st_ in (("new q: direct pass from the generic system", "new", st_new),
                                ("repeated q: cached start system", "rep", st_rep)):
            self._row(name=f"ARCH 6-RUS forward_kinematics_all ({label})", key=f"arch_rus_fk_all_{key}",
                      n=calls_all, poses_per_call=1, stats=st_, baseline=base,
                      baseline_name="Newton from 300 random starts", baseline_n=calls_all, baseline_poses_per_call=1,
                      checks={"modes_per_call": n_modes_h, "modes_found_by_scan": n_scan})
