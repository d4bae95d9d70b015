"""Closed-loop motion-control benchmark: 10 s of task-space IDC at 1 kHz (issue 4 target ≤ 0.1 s).

Ours: `parallel_robots.control.run_motion_control` (one compiled loop: sensors, controller,
ZOH, RKMK4 plant).  Baseline measured in the same run: the same closed loop written as a
Python loop over the public library calls (controller terms by `dynamics_terms`, force
distribution by `force_distribution`, plant by `simulate` one control period at a time) —
what a user would write without the compiled loop — on the first 0.5 s, per step.
"""

from __future__ import annotations

import numpy as np

CL_DURATION = 10.0  # s
CL_PERIOD = 1e-3  # s, control period = plant step
CL_TARGET_WALL = 0.1  # s of wall time for the 10 s run
CL_BASE_DURATION = 0.5  # s simulated by the slow baseline


class ControlBenchmarks:
    def bench_closed_loop(self) -> None:
        import parallel_robots as pr
        from parallel_robots.control import run_motion_control
        from parallel_robots.control.scenario import build_trajectory, scenario_from_dict
        from parallel_robots.dynamics import dynamics_terms, simulate

        robot = self.robot
        scn = scenario_from_dict({"trajectory": {"duration": CL_DURATION}, "controller": {"period": CL_PERIOD},
                                  "plant": {"dt": CL_PERIOD}})
        traj = build_trajectory(scn, robot)
        K = traj.t.size

        def run():
            return run_motion_control(robot, traj, controller="task_idc", Kp=400.0, Kd=40.0, period=CL_PERIOD)

        res = run()
        if not (res.status.name == "COMPLETED" and res.t.size == K):
            raise RuntimeError(f"closed loop stopped early: {res.message}")
        if not res.metrics["max_position"] < 1e-4:
            raise RuntimeError(f"closed-loop IDC tracking error {res.metrics['max_position']:.3g} m: not a valid run")

        kb = int(round(CL_BASE_DURATION / CL_PERIOD))

        def baseline():
            p, R, V = traj.p[0].copy(), traj.R[0].copy(), traj.V[0].copy()
            P = [p]
            for k in range(kb):
                e = np.concatenate([traj.p[k] - p, pr.spatial.so3.log(traj.R[k] @ R.T)])
                ed = traj.V[k] - V
                t = dynamics_terms(robot, p, R, V)
                F = t.M @ (traj.V_dot[k] + 40.0 * ed + 400.0 * e) + t.C @ V + t.G
                tau = pr.force_distribution(robot, p, R, F)
                tau = tau + robot.leg_inertia.viscous_friction * pr.leg_rates(robot, p, R, V)
                tau = np.clip(tau, robot.force_min, robot.force_max)
                s = simulate(robot, CL_PERIOD, dt=CL_PERIOD, p0=p, R0=R, V0=V, tau=tau)
                p, R, V = s.p[-1], s.R[-1], s.V[-1]
                P.append(p)
            return np.array(P)

        Pb = baseline()
        err = float(np.max(np.abs(Pb[: kb + 1] - res.p[: kb + 1])))
        if err > 1e-9:
            raise RuntimeError(f"the Python-loop baseline differs from the compiled loop by {err:.3g} m")
        base = self._time_reps(baseline, 3)
        st = self._time(run)
        self._row(name="CTL task IDC 10 s @ 1 kHz closed loop (public)", key="closed_loop_idc", stats=st,
                  n=K, poses_per_call=K, baseline=base, baseline_name="Python loop of public calls, per step",
                  baseline_n=kb, baseline_poses_per_call=kb, target=("max_per_call", CL_TARGET_WALL),
                  checks={"max_position_error_m": res.metrics["max_position"], "baseline_vs_ours_m": err},
                  table="dynamics")
