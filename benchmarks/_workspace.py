"""Workspace benchmarks (issue 7): the full feasibility check and 10⁶-pose sweeps, local and on Dask.

Rows (all with every limit on: stroke, joint cones, leg-leg collision, singularity
margin 1/κ_F ≥ 0.05, actuator forces ±3 kN holding a 300 kg payload plus the platform
and leg weights):

* full check per core, on the 10⁶ cells of the library's default constant-orientation
  grid (the realistic mix: infeasible cells exit early), and on feasible poses only
  (every check runs); baseline: the same checks written with numpy, vectorised over the
  poses, measured in the same run on a subset (its verdicts are the correctness check);
* the 10⁶-pose constant-orientation workspace with `LocalExecutor` on all cores;
  baseline: the same sweep with the serial kernel in this process;
* the same call on a Dask ``LocalCluster`` (2 worker processes × 1 thread, the
  default ``LocalCluster()`` of a 2-core machine); baseline: the local parallel sweep
  (target: Dask within 1.5x of local).  Both use the library's default chunking
  (`workspace.sweep.auto_chunk_size`: 4 chunks locally, one per worker thread on
  the cluster).  The two are timed in one subprocess (the runner pins numba to one
  thread before import), their calls alternated so that both see the same machine
  (its speed drifts by up to 2x within seconds to minutes; rounds of blocks of calls
  gave per-round ratios from 1.04 to 2.39, adjacent calls cancel the drift).  The cost
  of that: the local calls run beside the idle cluster's processes (measured +3-5 %).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

WS_TARGET_RATE = 2e6  # poses/s per core, full check
WS_SWEEP_TARGET = 1.0  # s, 10⁶-pose workspace on this machine
WS_DASK_RATIO = 1.5  # Dask wall time / local wall time
WS_RES = 100  # cells per axis: 10⁶ poses
WS_MARGIN = 0.05
WS_PAYLOAD = 300.0  # kg
WS_FORCE = 3000.0  # N

_SUBPROCESS = r"""
import json, logging, sys, time, warnings
import numpy as np
sys.path[:0] = {path!r}
from parallel_robots import default_hexapod
from parallel_robots.executors import DaskExecutor, LocalExecutor
from parallel_robots.model.robot import Actuators
from parallel_robots.workspace import StaticLoad, constant_orientation_workspace
import distributed
import numba


def main():
    r = default_hexapod()
    r = r.replace(actuators=Actuators(stiffness=r.stiffness, force=(-{force}, {force})))
    kw = dict(bounds=np.array({box!r}), resolution={res}, load=StaticLoad({payload}), singularity_margin={margin})
    local = LocalExecutor(parallel_kernels=True)
    ws = constant_orientation_workspace(r, executor=local, **kw)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # dashboard-port notices of the worker processes
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                           worker_dashboard_address=None, silence_logs=logging.ERROR)
        client = distributed.Client(cluster)
    try:
        dask = DaskExecutor(client=client)
        wd = constant_orientation_workspace(r, executor=dask, **kw)  # warm-up: workers load the compiled kernels
        same = bool(np.array_equal(wd.codes, ws.codes) and np.array_equal(wd.index, ws.index))
        t_local, t_dask = [], []
        for _ in range({repeats}):  # alternated, so both see the same machine (its speed drifts over minutes)
            for ex, ts in ((local, t_local), (dask, t_dask)):
                t0 = time.perf_counter()
                constant_orientation_workspace(r, executor=ex, **kw)
                ts.append(time.perf_counter() - t0)
    finally:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            client.close()
            cluster.close()
    print(json.dumps(dict(local=t_local, dask=t_dask, threads=numba.get_num_threads(), same=same,
                          n_feasible=int(ws.feasible.sum()))))


if __name__ == "__main__":
    main()
"""


def numpy_full_check(robot, p, R, margin, load_arr):
    """The kernel's checks and their order, written with numpy over a batch of poses (baseline)."""
    n = robot.n_legs
    bA = np.einsum("kij,nj->kni", R, robot.b_B)
    B = p[:, None, :] + bA
    d = B - robot.a_A
    l = np.linalg.norm(d, axis=-1)
    s = d / l[..., None]
    N = p.shape[0]
    code = np.zeros(N, dtype=np.int8)
    undecided = np.ones(N, dtype=bool)

    def first(viol, c):
        hit = undecided & viol.any(axis=-1)
        code[hit] = c
        undecided[hit] = False

    first((l < robot.l_min) | (l > robot.l_max), 1)
    cb = np.where(robot.base_joint_max_angle >= np.pi, -np.inf, np.cos(np.minimum(robot.base_joint_max_angle, np.pi)))
    cp = np.where(robot.platform_joint_max_angle >= np.pi, -np.inf,
                  np.cos(np.minimum(robot.platform_joint_max_angle, np.pi)))
    first(np.einsum("kni,ni->kn", s, robot.base_joint_axis_A) < cb, 2)
    first(np.einsum("kni,kij,nj->kn", s, R, robot.platform_joint_axis_B) < cp, 3)
    # segment distances of the collision pairs (clamped closest points, as the kernel)
    i, j = robot.collision_pairs[:, 0], robot.collision_pairs[:, 1]
    P0, P1, Q0, Q1 = robot.a_A[i][None], B[:, i], robot.a_A[j][None], B[:, j]
    u, v, w = P1 - P0, Q1 - Q0, P0 - Q0
    A_, B_, C_ = (u * u).sum(-1), (u * v).sum(-1), (v * v).sum(-1)
    D_, E_ = (u * w).sum(-1), (v * w).sum(-1)
    den = A_ * C_ - B_ * B_
    with np.errstate(divide="ignore", invalid="ignore"):
        sc = np.where(den > 1e-14 * A_ * C_, np.clip((B_ * E_ - C_ * D_) / den, 0, 1), 0.0)
        tc = (B_ * sc + E_) / C_
        lo, hi = tc < 0, tc > 1
        sc = np.where(lo, np.clip(-D_ / A_, 0, 1), np.where(hi, np.clip((B_ - D_) / A_, 0, 1), sc))
        tc = np.clip(tc, 0, 1)
    dist = np.linalg.norm(w + sc[..., None] * u - tc[..., None] * v, axis=-1)
    first(dist < robot.leg_diameter, 4)
    J = np.concatenate([s, np.cross(bA, s)], axis=-1)
    L = robot.characteristic_length
    Js = J.copy()
    Js[..., 3:] /= L
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        dexF = 1.0 / (np.linalg.norm(Js, axis=(-2, -1)) * np.linalg.norm(np.linalg.inv(Js), axis=(-2, -1)))
    first((dexF < margin)[:, None], 5)
    # holding forces: Jᵀτ = G − F_d (platform + payload and legs, errata C6)
    m, mc, g, Fd = load_arr[0], load_arr[1:4], load_arr[4:7], load_arr[7:13]
    legs = load_arr[13:].reshape(n, 4)
    c = R @ mc
    w6 = np.concatenate([np.broadcast_to(-m * g, (N, 3)), -np.cross(c, g)], axis=-1) - Fd
    m1, c1, m2, c2 = legs.T
    mge = (m1 * c1 + m2 * (l - c2)) / l
    sg = s @ g
    Gi = -mge[..., None] * (g - sg[..., None] * s) - (m2 * sg)[..., None] * s
    w6 = w6 + np.concatenate([Gi.sum(1), np.cross(bA, Gi).sum(1)], axis=-1)
    tau = np.linalg.solve(np.swapaxes(J, -1, -2), w6[..., None])[..., 0]
    first((tau < robot.force_min) | (tau > robot.force_max), 6)
    return code


class WorkspaceBenchmarks:
    def bench_workspace(self) -> None:
        from parallel_robots.executors import LocalExecutor
        from parallel_robots.model.robot import Actuators
        from parallel_robots.workspace import StaticLoad, constant_orientation_workspace, limit_codes
        from parallel_robots.workspace import _kernels as WK
        from parallel_robots.workspace.analysis import _kernel_args

        r0 = self.robot
        robot = r0.replace(actuators=Actuators(stiffness=r0.stiffness, force=(-WS_FORCE, WS_FORCE)))
        load = StaticLoad(WS_PAYLOAD)
        kw = dict(load=load, singularity_margin=WS_MARGIN)
        box = constant_orientation_workspace(robot, resolution=24, **kw).bounds  # the library's default box
        ws = constant_orientation_workspace(robot, bounds=box, resolution=WS_RES, **kw)
        P = ws.points().reshape(-1, 3)
        Ntot = P.shape[0]
        args = _kernel_args(robot, WS_MARGIN, None, "frobenius", load)
        a, b, *rest = args
        x, y, z = ws.axes
        Rs = np.ascontiguousarray(robot.home_rotation[None])
        out = [np.empty(Ntot, np.int8), np.empty(Ntot, np.int64), np.empty(Ntot, np.int64), np.empty(Ntot)]

        def grid_serial():
            WK.classify_range(a, b, WK.MODE_CONSTANT, np.zeros((1, 3)), x, y, z, Rs, 0, Ntot, 1, 1, *rest, *out)

        # correctness: numpy baseline verdicts on a subset, and the feasible poses
        rng = np.random.default_rng(0)
        Nb = 20_000 if self.cfg["repeats"] > 7 else 5_000
        sub = rng.choice(Ntot, Nb, replace=False)
        Rb = np.broadcast_to(robot.home_rotation, (Nb, 3, 3))
        load_arr = args[13]
        ref = numpy_full_check(robot, P[sub], Rb, WS_MARGIN, load_arr)
        grid_serial()
        agree = float(np.mean(ref == out[0][sub]))
        if agree < 0.9999:
            raise AssertionError(f"numpy baseline and kernel verdicts agree on only {100 * agree:.3f} % of poses")
        feas = P[ws.feasible.ravel()]
        nf = min(feas.shape[0], 200_000 if self.cfg["repeats"] > 7 else 50_000)
        Pf = np.ascontiguousarray(feas[:nf])
        Rf = np.ascontiguousarray(np.broadcast_to(robot.home_rotation, (nf, 3, 3)))
        lc = limit_codes(robot, Pf, Rf, **kw)
        if not lc.feasible.all():
            raise AssertionError("feasible cells re-classified as infeasible")
        outf = [np.empty(nf, np.int8), np.empty(nf, np.int64), np.empty(nf, np.int64), np.empty(nf)]

        def list_serial():
            WK.classify_range(a, b, WK.MODE_LIST, Pf, x, y, z, Rf, 0, nf, 1, 1, *rest, *outf)

        nbf = min(nf, Nb)
        ref_f = numpy_full_check(robot, Pf[:nbf], Rf[:nbf], WS_MARGIN, load_arr)
        if not np.all(ref_f == 0):
            raise AssertionError("numpy baseline rejects feasible poses")
        base_mix = self._time(lambda: numpy_full_check(robot, P[sub], Rb, WS_MARGIN, load_arr), base=True)
        base_feas = self._time(lambda: numpy_full_check(robot, Pf[:nbf], Rf[:nbf], WS_MARGIN, load_arr), base=True)
        st = self._time(grid_serial)
        frac = float(ws.feasible.mean())
        self._row(name=f"WS  full check, 10^6 grid ({100 * frac:.0f} % feasible), 1 core", key="ws_full_grid",
                  stats=st, n=Ntot, poses_per_call=Ntot, baseline=base_mix, baseline_name="numpy, same checks",
                  baseline_n=Nb, baseline_poses_per_call=Nb, target=("min_rate", WS_TARGET_RATE),
                  checks={"numpy_agreement": agree, "feasible_fraction": frac})
        st_f = self._time(list_serial)
        self._row(name="WS  full check, feasible poses only, 1 core", key="ws_full_feasible", stats=st_f, n=nf,
                  poses_per_call=nf, baseline=base_feas, baseline_name="numpy, same checks", baseline_n=nbf,
                  baseline_poses_per_call=nbf, target=("min_rate", WS_TARGET_RATE))

        # the 10⁶-pose sweep through the public API: serial here, parallel in a subprocess
        serial_ex = LocalExecutor(parallel_kernels=False)

        def sweep_serial():
            return constant_orientation_workspace(robot, bounds=box, resolution=WS_RES, executor=serial_ex, **kw)

        st_ser = self._time(sweep_serial, base=True)
        # the two sweep rows whose ratio is a target: 3x the usual repeats, local and Dask calls alternated
        # in one subprocess (a 50 ms call on this shared 2-vCPU machine varies by ±20 % from call to call,
        # and the machine's speed drifts by up to 2x over minutes)
        sweep_reps = 3 * self.cfg["repeats"]
        env = dict(os.environ)
        env["NUMBA_NUM_THREADS"] = str(os.cpu_count() or 1)
        code = _SUBPROCESS.format(path=sys.path, force=WS_FORCE, box=box.tolist(), res=WS_RES, payload=WS_PAYLOAD,
                                  margin=WS_MARGIN, repeats=sweep_reps)
        script = Path(tempfile.mkdtemp()) / "ws_sweeps.py"  # a file, not -c: Dask's worker processes re-import it
        script.write_text(code)
        try:
            proc = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=900)
        finally:
            shutil.rmtree(script.parent, ignore_errors=True)
        if proc.returncode != 0:
            raise RuntimeError(f"sweep subprocess failed: {proc.stderr.strip().splitlines()[-1:]}")
        res = json.loads(proc.stdout.strip().splitlines()[-1])
        if res["n_feasible"] != int(ws.feasible.sum()):
            raise AssertionError("parallel sweep and serial kernel disagree")
        if not res["same"]:
            raise AssertionError("Dask and local sweeps differ")
        from _harness import Stats
        from parallel_robots.workspace.sweep import auto_chunk_size

        st_par = Stats(res["local"])
        st_d = Stats(res["dask"])
        # Dask/local of each adjacent pair of calls: the machine's drift (seconds to minutes) cancels in a pair
        pr = np.asarray(res["dask"]) / np.asarray(res["local"])
        paired = [round(float(v), 3) for v in np.percentile(pr, [25, 50, 75])]
        self._row(name=f"WS  10^6-pose workspace, LocalExecutor ({res['threads']} threads)", key="ws_sweep_local",
                  stats=st_par, n=Ntot, poses_per_call=Ntot, baseline=st_ser, baseline_name="same sweep, 1 core",
                  baseline_n=Ntot, baseline_poses_per_call=Ntot, target=("max_per_call", WS_SWEEP_TARGET),
                  checks={"n_feasible": res["n_feasible"]})
        nch = -(-Ntot // auto_chunk_size(Ntot, 2))
        self._row(name=f"WS  10^6-pose workspace, Dask LocalCluster 2x1 ({nch} chunks)", key="ws_sweep_dask",
                  stats=st_d, n=Ntot, poses_per_call=Ntot, baseline=st_par, baseline_name="LocalExecutor (all cores)",
                  baseline_n=Ntot, baseline_poses_per_call=Ntot,
                  target=("max_per_call", WS_DASK_RATIO * st_par.median), min_ratio=1.0 / WS_DASK_RATIO,
                  checks={"identical_to_local": True, "paired_ratio_q1_median_q3": paired})
        self.notes["workspace"] = (
            "WS: full check = stroke, cones, collision, 1/κ_F ≥ 0.05, forces ±3 kN holding 300 kg; the grid row is "
            "the library's default 10^6 box (infeasible cells exit early); Dask target: <= 1.5x the local sweep "
            f"(ratio of the medians; Dask/local of adjacent calls: median {paired[1]:.2f}, IQR {paired[0]:.2f}-"
            f"{paired[2]:.2f}).")
