"""All-assembly-modes forward kinematics benchmark (issue 6 target: ≤ 2 ms median per general 6-6 solve on a
known geometry; issue 15 target: ≤ 3 ms on a new geometry).

Ours: `parallel_robots.kinematics.forward_kinematics_all` on random general (non-planar)
6-6 geometries at random reachable poses, every real solution included.

* "same geometry": the robot's start system is already kept (its first call solved it); the first
  call on each geometry is reported separately.  Each solve is timed on its own, so the spread
  (q1-q3, p10-p90) is over problems.  Stage split (same problems): homotopy tracking (the compiled
  kernel), real Newton refinement of the candidates, and the rest (Study → pose, dedup, det J / SVD
  conditioning, result record).  Baseline measured in the same run: the existing Newton kernel
  (`fk_newton_batch`) from ``BASE_STARTS`` random starts per problem — the "many random guesses" way
  of looking for all modes — with the fraction of the homotopy's solutions it finds.
* "new geometry each call": the solver's cache is emptied before every call, so each solve tracks
  the generic system's 40 paths straight to the problem.  Baseline, alternately on the same problems
  in the same run: the previous release's two-level solver (`assembly._solve_legacy`), which re-solves
  a complex start system for each new geometry; both must return the same modes.  The repeat-call
  cost of both ("same geometry, new legs") is in the diagnostics.
"""

from __future__ import annotations

import time

import numpy as np

ASSEMBLY_TARGET = 2e-3  # s, median per general 6-6 solve
NEW_GEOMETRY_TARGET = 3e-3  # s, median per general 6-6 solve on a geometry not seen before (issue 15)
BASE_STARTS = 200
REPEATS = 3  # timed solves per problem (new random γ each)


def _general_robot(pr, g):
    from parallel_robots.exceptions import GeometryError

    while True:
        a = g.uniform(-1, 1, (6, 3)) * [1.0, 1.0, 0.3]
        b = g.uniform(-1, 1, (6, 3)) * [0.6, 0.6, 0.3]
        p0 = np.array([0.0, 0.0, 1.2])
        lh = np.linalg.norm(p0 + b - a, axis=1)
        try:
            return pr.from_points(a, b, leg_length=(0.2 * lh.min(), 3 * lh.max()), home_position=p0)
        except GeometryError:
            continue


class AssemblyBenchmarks:
    def bench_assembly(self) -> None:
        import parallel_robots as pr
        from _harness import CheckError, Stats
        from parallel_robots.kinematics import _assembly_kernels as AK
        from parallel_robots.kinematics import _kernels as K
        from parallel_robots.kinematics import assembly as AS
        from parallel_robots.spatial import so3

        quick = self.cfg["repeats"] < 11
        n_geom, n_legs = (4, 10) if quick else (10, 20)
        g = np.random.default_rng(6)
        problems = []
        cold = []
        for _ in range(n_geom):
            robot = _general_robot(pr, g)
            AS._ROBOT_CACHE.pop(np.ascontiguousarray(np.hstack([robot.a_A, robot.b_B])).tobytes(), None)
            p = robot.home_position + g.uniform(-0.15, 0.15, 3)
            l0 = pr.leg_lengths(robot, p, so3.exp(g.uniform(-0.3, 0.3, 3)))
            t0 = time.perf_counter()
            pr.kinematics.forward_kinematics_all(robot, l0, seed=0)  # first call: new geometry, start kept
            cold.append(time.perf_counter() - t0)
            for _ in range(n_legs):
                p = robot.home_position + g.uniform(-0.15, 0.15, 3)
                R = so3.exp(g.uniform(-0.3, 0.3, 3))
                problems.append((robot, pr.leg_lengths(robot, p, R), p, R))
        # warm-up (compilation / cache load) and correctness check: generating pose found, residuals
        counts = []
        for k, (robot, l, p, R) in enumerate(problems):
            res = pr.kinematics.forward_kinematics_all(robot, l, seed=k)
            d = (np.max(np.abs(res.position - p), axis=1) + np.max(np.abs(res.rotation - R), axis=(1, 2))
                 if res.count else np.array([np.inf]))
            if not (d.min() < 1e-9 and np.all(res.residual <= 1e-12) and res.n_paths == 40):
                raise CheckError(f"problem {k}: generating pose missing or residual too large ({res.status.name})")
            counts.append(res.count)
        times = []  # every timed solve
        best = []  # per problem, the best of REPEATS solves (robust to other processes' load)
        for k, (robot, l, _, _) in enumerate(problems):
            tk = []
            for r in range(REPEATS):
                t0 = time.perf_counter()
                pr.kinematics.forward_kinematics_all(robot, l, seed=1000 * r + k)
                tk.append(time.perf_counter() - t0)
            times += tk
            best.append(min(tk))
        # stage split on the same problems
        _, _, _, c, _ = AS._generic_start()
        t_track, t_ref, steps, lus = [], [], [], []
        zero = np.zeros((6, 3), complex)
        for robot, l, _, _ in problems:
            rs = AS._robot_start(robot)
            s_T = np.sum(rs.A * rs.A, axis=1) + np.sum(rs.B * rs.B, axis=1) - (l / rs.L) ** 2
            gamma = AS._random_gamma(g)
            tk = []
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                Zo, st, ns, _ = AS._track(rs.Z, rs.A, rs.B, s_T, zero, zero, rs.s_start - s_T, False, c, gamma,
                                          rs.Am, rs.Mm)
                tk.append(time.perf_counter() - t0)
            t_track.append(min(tk))
            steps.append(float(np.mean(ns[:, 0])))
            lus.append(float(np.mean(ns[:, 1])))
            P, RR = AS._poses_from_study(rs, Zo[st == AK.PATH_OK])
            im = np.maximum(np.abs(P.imag).max(axis=1) / rs.L, np.abs(RR.imag).max(axis=(1, 2))) <= AS._REAL_TOL
            tk = []
            for _ in range(REPEATS):
                t0 = time.perf_counter()
                AS._refine(robot.a_A, robot.b_B, l, P[im].real, RR[im].real, rs.L, 1e-6)
                tk.append(time.perf_counter() - t0)
            t_ref.append(min(tk))
        # baseline: random-start Newton with the existing kernel
        base_t, frac = [], []
        nb = min(len(problems), 20)
        for k in range(nb):
            robot, l, _, _ = problems[k]
            Lc = robot.characteristic_length
            P0 = robot.home_position + g.normal(0, 1.5 * Lc, (BASE_STARTS, 3))
            R0 = np.array([so3.exp(w) for w in g.uniform(-np.pi, np.pi, (BASE_STARTS, 3))])
            out = [np.empty((BASE_STARTS, 3)), np.empty((BASE_STARTS, 3, 3)), np.empty(BASE_STARTS, np.int64),
                   np.empty(BASE_STARTS, np.int64), np.empty(BASE_STARTS), np.empty(BASE_STARTS)]
            Lm = np.ascontiguousarray(np.broadcast_to(l, (BASE_STARTS, 6)))
            K.fk_newton_batch(robot.a_A, robot.b_B, Lm, P0, R0, 1e-12, 50, *out)  # warm
            t0 = time.perf_counter()
            K.fk_newton_batch(robot.a_A, robot.b_B, Lm, P0, R0, 1e-12, 50, *out)
            base_t.append(time.perf_counter() - t0)
            res = pr.kinematics.forward_kinematics_all(robot, l, seed=k)
            ok = out[2] == K.ST_CONVERGED
            hit = set()
            for j in np.nonzero(ok)[0]:
                dd = np.max(np.abs(res.position - out[0][j]), axis=1)
                if dd.min() < 1e-7:
                    hit.add(int(np.argmin(dd)))
            frac.append(len(hit) / max(1, res.count))
        st = Stats(times)
        self._row(name="FK all modes, general 6-6, same geometry (cached start)", key="fk_all_modes", n=1,
                  poses_per_call=1, stats=st, baseline=Stats(base_t),
                  baseline_name=f"{BASE_STARTS} random-start Newton solves (fk_newton_batch)",
                  target=("max_per_call", ASSEMBLY_TARGET),
                  checks={"problems": len(problems), "mean_real_solutions": float(np.mean(counts)),
                          "baseline_fraction_of_modes_found": float(np.mean(frac))},
                  extra={"p10": float(np.percentile(times, 10)), "p90": float(np.percentile(times, 90)),
                         "best_of_3_median_s": float(np.median(best)),
                         "mean_lu_per_path": float(np.mean(lus)),
                         "first_call_new_geometry_median_s": float(np.median(cold)),
                         "stage_tracking_median_s": float(np.median(t_track)),
                         "stage_refinement_median_s": float(np.median(t_ref)),
                         "mean_steps_per_path": float(np.mean(steps))})
        self._bench_new_geometry(pr, AS, so3, g, quick)
        # Dietmaier's 40-real geometry (data and citation: `assembly.DIETMAIER_1998`)
        D = AS.DIETMAIER_1998
        dp = np.array(D["position"])
        U, _, Vt = np.linalg.svd(np.array(D["rotation"]))
        diet = pr.from_points(D["base_points"], D["platform_points"], leg_length=(0.1, 3.0), home_position=dp,
                              home_rotation=U @ Vt)
        dl = np.array(D["leg_lengths"])
        dt = []
        for k in range(31):
            t0 = time.perf_counter()
            res = pr.kinematics.forward_kinematics_all(diet, dl, seed=k)
            dt.append(time.perf_counter() - t0)
            if res.count != 40:
                raise CheckError(f"Dietmaier geometry: {res.count} of 40 real postures")
        dt = dt[1:]  # the first call builds the start system
        P0 = dp + g.normal(0, 1.0, (BASE_STARTS * 5, 3))
        R0 = np.array([so3.exp(w) for w in g.uniform(-np.pi, np.pi, (BASE_STARTS * 5, 3))])
        n5 = BASE_STARTS * 5
        out = [np.empty((n5, 3)), np.empty((n5, 3, 3)), np.empty(n5, np.int64), np.empty(n5, np.int64),
               np.empty(n5), np.empty(n5)]
        K.fk_newton_batch(diet.a_A, diet.b_B, np.ascontiguousarray(np.broadcast_to(dl, (n5, 6))), P0, R0, 1e-12, 50,
                          *out)
        hit = set()
        for j in np.nonzero(out[2] == K.ST_CONVERGED)[0]:
            dd = np.max(np.abs(res.position - out[0][j]), axis=1)
            if dd.min() < 1e-7:
                hit.add(int(np.argmin(dd)))
        self._row(name="FK all modes, Dietmaier 40-real geometry, per solve", key="fk_all_modes_dietmaier", n=1,
                  poses_per_call=1, stats=Stats(dt), target=("max_per_call", ASSEMBLY_TARGET),
                  checks={"real_solutions": 40, f"random_start_newton_found_of_40_with_{n5}_starts": len(hit)})
        sec = "FK all assembly modes"
        self._diag(sec, f"  Dietmaier: random-start Newton ({n5} starts) finds {len(hit)} of 40", len(dt), Stats(dt),
                   "ours finds 40 in every call")
        self._diag(sec, "  per solve, best of 3 per problem (robust to load)", len(problems), Stats(best),
                   "median over problems of each problem's fastest solve")
        self._diag(sec, "  stage: homotopy tracking of 40 paths (track_all), best of 3", len(problems), Stats(t_track),
                   f"mean {np.mean(steps):.1f} steps, {np.mean(lus):.1f} LU of 8x8 complex per path")
        self._diag(sec, "  stage: Newton refinement of the real candidates, best of 3", len(problems), Stats(t_ref),
                   "fk_newton_batch from each real endpoint")
        rest = np.maximum(np.array(best) - np.array(t_track) - np.array(t_ref), 0.0)
        self._diag(sec, "  stage: rest (Study -> pose, dedup, det J, 1/κ, record)", len(problems), Stats(list(rest)),
                   "best total minus the two best stages above")
        self._diag(sec, "  p10 / p90 of the per-solve time (all solves)", len(times), Stats(times),
                   f"p10 {np.percentile(times, 10) * 1e3:.2f} ms, p90 {np.percentile(times, 90) * 1e3:.2f} ms")
        self._diag(sec, "  first call on each benchmark geometry (new geometry, start kept)", n_geom, Stats(cold),
                   "its 40 endpoints become the start system of the calls above")
        self._diag(sec, "  baseline: fraction of the modes the random-start Newton finds", nb, Stats(base_t),
                   f"{np.mean(frac) * 100:.0f} % on average with {BASE_STARTS} starts")

    def _bench_new_geometry(self, pr, AS, so3, g, quick) -> None:
        """Row "new geometry each call": every solve is on a geometry the solver has not seen (the cache is
        emptied before each call), against the previous release's two-level solver (`assembly._solve_legacy`:
        complex start system re-solved for the geometry, then the legs homotopy) on the same problem,
        alternately in the same run.  The repeat-call cost of both is measured too ("same geometry")."""
        from _harness import CheckError, Stats

        n_prob = 10 if quick else 30
        t_new, t_old, t_rep, t_rep_old, attempts = [], [], [], [], []
        for k in range(n_prob + 1):
            robot = _general_robot(pr, g)
            p = robot.home_position + g.uniform(-0.15, 0.15, 3)
            R = so3.exp(g.uniform(-0.3, 0.3, 3))
            l = pr.leg_lengths(robot, p, R)
            l2 = pr.leg_lengths(robot, p + g.uniform(-0.05, 0.05, 3), R @ so3.exp(g.uniform(-0.1, 0.1, 3)))
            t0 = time.perf_counter()
            old = AS._solve_legacy(robot, l, seed=k)
            t1 = time.perf_counter()
            AS._ROBOT_CACHE.clear()
            t2 = time.perf_counter()
            new = pr.kinematics.forward_kinematics_all(robot, l, seed=k)
            t3 = time.perf_counter()
            rep = pr.kinematics.forward_kinematics_all(robot, l2, seed=k)  # same geometry, new legs
            t4 = time.perf_counter()
            rs_old = AS._build_start(robot.a_A, robot.b_B, robot.home_leg_lengths, tracker=AS._track_legacy)
            t5 = time.perf_counter()
            rep_old = AS._solve_legacy(robot, l2, seed=k, rs=rs_old)
            t6 = time.perf_counter()
            for a_, b_ in ((new, old), (rep, rep_old)):
                if a_.count != b_.count or (a_.count and not np.allclose(a_.position, b_.position, atol=1e-9)):
                    raise CheckError(f"new-geometry problem {k}: {a_.count} modes against {b_.count} from the"
                                     " previous solver")
            d = np.max(np.abs(new.position - p), axis=1) + np.max(np.abs(new.rotation - R), axis=(1, 2))
            if not (d.min() < 1e-9 and np.all(new.residual <= 1e-12) and new.n_paths == 40):
                raise CheckError(f"new-geometry problem {k}: generating pose missing or residual too large")
            if k == 0:  # warm-up (compilation / cache load)
                continue
            t_old.append(t1 - t0)
            t_new.append(t3 - t2)
            t_rep.append(t4 - t3)
            t_rep_old.append(t6 - t5)
            attempts.append(new.attempts)
        ratio_adj = np.array(t_old) / np.array(t_new)
        self._row(name="FK all modes, general 6-6, new geometry each call", key="fk_all_modes_new_geometry", n=1,
                  poses_per_call=1, stats=Stats(t_new), baseline=Stats(t_old),
                  baseline_name="previous two-level solver (start system re-solved per geometry)",
                  target=("max_per_call", NEW_GEOMETRY_TARGET),
                  checks={"problems": n_prob, "same_modes_as_previous_solver": True},
                  extra={"ratio_of_adjacent_calls_median": float(np.median(ratio_adj)),
                         "same_geometry_median_s": float(np.median(t_rep)),
                         "same_geometry_previous_solver_median_s": float(np.median(t_rep_old)),
                         "calls_with_a_retry": int(np.sum(np.array(attempts) > 1))})
        sec = "FK all assembly modes"
        self._diag(sec, "  new geometry: previous/new of adjacent calls on the same problem", n_prob, Stats(t_new),
                   f"median ratio {np.median(ratio_adj):.2f}x; {int(np.sum(np.array(attempts) > 1))} call(s) retried")
        # calibration-like: every call a new geometry, 0.2 % (of the point spread) away from the one before
        robot = _general_robot(pr, g)
        p = robot.home_position + g.uniform(-0.15, 0.15, 3)
        R = so3.exp(g.uniform(-0.3, 0.3, 3))
        a, b = robot.a_A.copy(), robot.b_B.copy()
        AS._ROBOT_CACHE.clear()
        t_cal, t_cal_old = [], []
        for k in range(n_prob + 1):
            a = a + 0.002 * g.standard_normal((6, 3))
            b = b + 0.002 * g.standard_normal((6, 3))
            l = np.linalg.norm(p + b @ R.T - a, axis=1)
            rob = pr.from_points(a, b, leg_length=(0.01, 10.0), home_position=robot.home_position)
            t0 = time.perf_counter()
            new = pr.kinematics.forward_kinematics_all(rob, l, seed=k)
            t1 = time.perf_counter()
            old = AS._solve_legacy(rob, l, seed=k)
            t2 = time.perf_counter()
            if new.count != old.count or (new.count and not np.allclose(new.position, old.position, atol=1e-9)):
                raise CheckError(f"calibration-like problem {k}: {new.count} modes against {old.count}")
            if k:
                t_cal.append(t1 - t0)
                t_cal_old.append(t2 - t1)
        self._diag(sec, "  new geometry near the previous one (calibration-like, 0.2 % steps)", n_prob, Stats(t_cal),
                   f"starts from the kept neighbour; previous solver {np.median(t_cal_old) * 1e3:.2f} ms median, "
                   f"ratio {np.median(t_cal_old) / np.median(t_cal):.1f}x")
        # special geometries, new each call: planar symmetric hexapods (28 finite solutions, 12 paths to infinity)
        t_sp, t_sp_old = [], []
        for k in range(min(n_prob, 10) + 1):
            rob = pr.symmetric_6_6(g.uniform(0.8, 1.2), g.uniform(0.4, 0.7), g.uniform(5.0, 25.0),
                                   g.uniform(35.0, 55.0), g.uniform(0.8, 1.2), degrees=True)
            l = pr.leg_lengths(rob, rob.home_position + g.uniform(-0.1, 0.1, 3), so3.exp(g.uniform(-0.2, 0.2, 3)))
            AS._ROBOT_CACHE.clear()
            t0 = time.perf_counter()
            new = pr.kinematics.forward_kinematics_all(rob, l, seed=k)
            t1 = time.perf_counter()
            old = AS._solve_legacy(rob, l, seed=k)
            t2 = time.perf_counter()
            if new.count != old.count or (new.count and not np.allclose(new.position, old.position, atol=1e-9)):
                raise CheckError(f"planar symmetric problem {k}: {new.count} modes against {old.count}")
            if k:
                t_sp.append(t1 - t0)
                t_sp_old.append(t2 - t1)
        self._diag(sec, "  planar symmetric hexapod, new geometry each call (28 modes max)", len(t_sp), Stats(t_sp),
                   f"direct pass + own start system; previous solver {np.median(t_sp_old) * 1e3:.2f} ms median, "
                   f"ratio {np.median(t_sp_old) / np.median(t_sp):.2f}x")
        self._diag(sec, "  same geometry, new legs (start kept from the call before)", n_prob, Stats(t_rep),
                   f"previous solver with its cached start: {np.median(t_rep_old) * 1e3:.2f} ms median, ratio "
                   f"{np.median(t_rep_old) / np.median(t_rep):.2f}x")
