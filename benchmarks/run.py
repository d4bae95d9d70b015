#!/usr/bin/env python
"""Benchmark runner of parallel-robots: IK, FK (single, batch, tracking), Jacobian, dynamics.

    python benchmarks/run.py            # full sizes, < ~3 min
    python benchmarks/run.py --quick    # small sizes, < ~40 s
    python benchmarks/run.py --json results.json
    python benchmarks/run.py --only dynamics --skip mujoco

Every figure is single-threaded (numba and BLAS limited to one thread), measured
after a warm-up call, as the median over several repeats with ``time.perf_counter``,
next to a baseline measured in the same run (plain numpy; MuJoCo for the simulation and
inverse dynamics, if installed).  Each benchmark first checks
its result against an independent reference (numpy baseline / true pose); a benchmark
whose check fails is not timed, and the runner exits with status 1.

The speed targets of the project issue are reported, not asserted.  See README.md.
"""

from __future__ import annotations

import os

# One thread everywhere, before numpy / numba are imported (the user may override).
# OPENBLAS_CORETYPE is deliberately left as it is.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import traceback  # noqa: E402
import warnings  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numba  # noqa: E402
import numpy as np  # noqa: E402
import scipy  # noqa: E402

import _baseline as NB  # noqa: E402
import _dynamics  # noqa: E402
import parallel_robots as pr  # noqa: E402
from _architectures import ArchitectureBenchmarks  # noqa: E402
from _assembly import AssemblyBenchmarks  # noqa: E402
from _control import ControlBenchmarks  # noqa: E402
from _dynamics import DynamicsBenchmarks  # noqa: E402
from _force import ForceBenchmarks  # noqa: E402
from _harness import (  # noqa: E402
    CheckError,
    Row,
    Stats,
    fmt_time,
    measure,
    render_diagnostics,
    render_table,
    write_json_atomic,
)
from _overhead import OverheadBenchmarks  # noqa: E402
from _report import ReportBenchmarks  # noqa: E402
from _workload import TRAJ_DT, multisine_trajectory, random_poses  # noqa: E402
from _workspace import WorkspaceBenchmarks  # noqa: E402
from parallel_robots.kinematics import _kernels as K  # noqa: E402

# Targets of the project issue.
IK_TARGET_RATE = 40e6  # poses/s, single-threaded
FK_SINGLE_TARGET = 3e-6  # s per call from Python, warm start, tol 1e-12
FK_BATCH_TARGET = 1.2e-6  # s per pose, batch / tracking
FK_TOL = 1e-12
FK_MAX_ITER = 50
# Acceptance of the correctness checks.
IK_ATOL = 1e-12  # m, kernel vs numpy
JAC_ATOL = 1e-12  # kernel vs numpy
FK_POSE_ATOL = 1e-10  # m and (rotation-matrix entries), FK vs true pose

SIZES = {
    "full": dict(repeats=11, base_repeats=7, ik_n=1_000_000, ik_cache_n=10_000, fk_calls=2000, fk_base_calls=300,
                 fk_batch_n=100_000, track_base_n=1000, jac_calls=2000, jac_base_calls=2000, jac_batch_n=100_000,
                 diag_calls=5000, dyn_n=100_000, dyn_base_n=10_000, dyn_calls=2000, dyn_base_calls=300,
                 id_n=100_000, mj_id_n=1000, mj_repeats=5),
    "quick": dict(repeats=7, base_repeats=5, ik_n=100_000, ik_cache_n=10_000, fk_calls=500, fk_base_calls=100,
                  fk_batch_n=10_000, track_base_n=200, jac_calls=500, jac_base_calls=500, jac_batch_n=10_000,
                  diag_calls=1000, dyn_n=10_000, dyn_base_n=5_000, dyn_calls=500, dyn_base_calls=100,
                  id_n=10_000, mj_id_n=200, mj_repeats=3),
}

# Sections: (key, title, method name, groups).  --only / --skip take keys or group names.
SECTIONS = (
    ("ik", "IK", "bench_ik", ("kinematics",)),
    ("fk-single", "FK single", "bench_fk_single", ("kinematics", "fk")),
    ("fk-batch", "FK batch/track", "bench_fk_batch", ("kinematics", "fk")),
    ("jacobian", "Jacobian", "bench_jacobian", ("kinematics",)),
    ("dyn-terms", "Dynamics terms", "bench_dyn_terms", ("dynamics",)),
    ("simulate", "Simulation", "bench_simulate", ("dynamics", "mujoco")),
    ("inverse-dynamics", "Inverse dynamics", "bench_inverse_dynamics", ("dynamics", "mujoco")),
    ("closed-loop", "Closed-loop control", "bench_closed_loop", ("control",)),
    ("force", "Closed-loop force control", "bench_force_loop", ("control", "force")),
    ("architectures", "Architectures (6-RUS, spherical 3-RUS, 3-RPR)", "bench_architectures", ("architectures",)),
    ("workspace", "Workspace", "bench_workspace", ("workspace",)),
    ("report", "HTML report", "bench_report", ("report",)),
    ("assembly", "FK all assembly modes", "bench_assembly", ("kinematics",)),
    ("overhead", "Public API overhead", "bench_overhead", ()),
)
SELECTABLE = sorted({k for k, *_ in SECTIONS} | {g for *_, gs in SECTIONS for g in gs})


def _check(cond: bool, msg: str) -> None:
    if not cond:
        raise CheckError(msg)


class Runner(DynamicsBenchmarks, ControlBenchmarks, AssemblyBenchmarks, ForceBenchmarks, ArchitectureBenchmarks,
             WorkspaceBenchmarks, ReportBenchmarks, OverheadBenchmarks):
    def __init__(self, cfg: dict, sections=None, use_mujoco: bool = True):
        self.cfg = cfg
        self.sections = [k for k, *_ in SECTIONS] if sections is None else list(sections)
        self.use_mujoco = use_mujoco
        self.robot = pr.default_hexapod()
        self.a = self.robot.a_A
        self.b = self.robot.b_B
        self.rows: list[Row] = []
        self.diag: dict[str, list[dict]] = {}
        self.notes: dict[str, str] = {}
        self.extra_tables: dict[str, str] = {}  # title -> rendered table (sections with their own layout)
        self.overhead_results: dict[str, dict] = {}
        self.failed: list[str] = []

    # ------------------------------------------------------------------ helpers
    def _row(self, **kw) -> Row:
        r = Row(**kw)
        self.rows.append(r)
        return r

    def _diag(self, section: str, name: str, n: int, stats: Stats | None, note: str = "", **extra) -> None:
        self.diag.setdefault(section, []).append(dict(name=name, n=n, stats=stats, note=note, **extra))

    def _time(self, fn, calls=1, base=False) -> Stats:
        reps = self.cfg["base_repeats"] if base else self.cfg["repeats"]
        fn()  # warm-up (JIT compile / cache load, first-touch of the output pages)
        return measure(fn, reps, calls)

    def _section(self, name: str, fn, table: str = "kinematics") -> None:
        """Run one section; on a failed check drop all its rows (nothing wrong is reported)."""
        t0 = time.perf_counter()
        n_rows = len(self.rows)
        diag_keys = set(self.diag)
        try:
            with warnings.catch_warnings():
                # the library's warnings (ConvergenceWarning, AssemblyModeWarning, SingularityWarning...
                # all UserWarning) and numpy's RuntimeWarning (NaN, overflow) are failed checks
                warnings.simplefilter("error", UserWarning)
                warnings.simplefilter("error", RuntimeWarning)
                fn()
        except Exception as exc:  # CheckError, a warning turned error (ConvergenceWarning...), or a crash
            msg = f"{type(exc).__name__}: {exc}"
            if not isinstance(exc, CheckError | Warning):  # a crash, not a failed check: show where
                traceback.print_exc()
            del self.rows[n_rows:]
            for k in set(self.diag) - diag_keys:
                del self.diag[k]
            self.rows.append(Row(name=f"{name}: NOT REPORTED", key=name, n=0, poses_per_call=1, error=msg,
                                 table=table))
            self.failed.append(f"{name}: {msg}")
            print(f"  CHECK FAILED in {name}: {msg}", flush=True)
        print(f"  [{name} done in {time.perf_counter() - t0:.1f} s]", flush=True)

    def _fk_errors(self, P, R, P_true, R_true, status=None, ok=None):
        """Max position / rotation error vs the true poses; raise CheckError beyond tolerance."""
        ep = float(np.max(np.abs(np.asarray(P) - P_true)))
        er = float(np.max(np.abs(np.asarray(R) - R_true)))
        bad = 0
        if status is not None:
            bad = int(np.count_nonzero(np.asarray(status) != K.ST_CONVERGED))
        if ok is not None:
            bad = int(np.count_nonzero(~np.asarray(ok, dtype=bool)))
        _check(bad == 0, f"{bad} solve(s) did not converge")
        _check(ep <= FK_POSE_ATOL, f"position error {ep:.3g} m > {FK_POSE_ATOL:g}")
        _check(er <= FK_POSE_ATOL, f"rotation error {er:.3g} > {FK_POSE_ATOL:g}")
        return {"max_position_error_m": ep, "max_rotation_entry_error": er, "not_converged": bad}

    # ------------------------------------------------------------------ IK
    def bench_ik(self) -> None:
        cfg, a, b, robot = self.cfg, self.a, self.b, self.robot
        N = cfg["ik_n"]
        p, R = random_poses(robot.home_position, N, seed=1)
        out = np.empty((N, robot.n_legs))

        # correctness before timing
        ref = NB.ik_batch(a, b, p, R)
        K.leg_lengths_batch(a, b, p, R, out)
        err_k = float(np.max(np.abs(out - ref)))
        pub = pr.leg_lengths(robot, p, R)
        err_p = float(np.max(np.abs(pub - ref)))
        _check(err_k <= IK_ATOL, f"leg_lengths_batch differs from numpy by {err_k:.3g} m")
        _check(err_p <= IK_ATOL, f"leg_lengths differs from numpy by {err_p:.3g} m")
        checks = {"max_abs_diff_vs_numpy_m": err_k}

        base = self._time(lambda: NB.ik_batch(a, b, p, R), base=True)
        common = dict(n=N, poses_per_call=N, baseline=base, baseline_name="numpy tensordot+einsum+sqrt",
                      baseline_n=N, baseline_poses_per_call=N, target=("min_rate", IK_TARGET_RATE))
        st_pub = self._time(lambda: pr.leg_lengths(robot, p, R))
        self._row(name="IK  leg_lengths (public, checked)", key="ik_public", stats=st_pub,
                  checks={"max_abs_diff_vs_numpy_m": err_p}, **common)
        out_pub = np.empty((N, robot.n_legs))
        st_pub_out = self._time(lambda: pr.leg_lengths(robot, p, R, out=out_pub))
        _check(np.array_equal(out_pub, pr.leg_lengths(robot, p, R)), "leg_lengths(out=) differs")
        self._row(name="IK  leg_lengths (public, checked, out=)", key="ik_public_out", stats=st_pub_out,
                  checks={"max_abs_diff_vs_numpy_m": err_p}, **common)
        st_raw = self._time(lambda: K.leg_lengths_batch(a, b, p, R, out))
        self._row(name="IK  leg_lengths_batch (raw kernel, prealloc out)", key="ik_kernel", stats=st_raw,
                  checks=checks, **common)
        _check(np.array_equal(out, pr.leg_lengths(robot, p, R)), "timed kernel output changed")

        # where the public path spends its time
        sec = f"IK leg_lengths, N={N:,}"
        self._diag(sec, "raw kernel leg_lengths_batch", N, st_raw,
                   f"{st_raw.median / N * 1e9:.1f} ns/pose, {N / st_raw.median / 1e6:.1f} M/s")
        self._diag(sec, "public leg_lengths", N, st_pub,
                   f"overhead over the kernel {fmt_time(st_pub.median - st_raw.median)}"
                   f" ({(st_pub.median - st_raw.median) / st_pub.median:.0%} of the call)")
        try:
            from parallel_robots._validation import as_rotations, as_vectors
            from parallel_robots.kinematics._common import flat_poses

            s = self._time(lambda: flat_poses(robot, p, R), base=True)
            self._diag(sec, "  flat_poses (all validation + flatten)", N, s, "part of the public call")
            s = self._time(lambda: as_rotations(R, "R"), base=True)
            self._diag(sec, "    as_rotations(R): RᵀR, det, finiteness", N, s,
                       f"part of flat_poses; {s.median / N * 1e9:.0f} ns/pose")
            s = self._time(lambda: as_vectors(p, "p"))
            self._diag(sec, "    as_vectors(p): finiteness", N, s, "part of flat_poses")
            s = self._time(lambda: np.empty((N, robot.n_legs)))
            self._diag(sec, "  np.empty output (N, 6)", N, s, "the public call allocates its output")
        except ImportError as exc:  # internal names moved: skip the breakdown, keep the rows
            self._diag(sec, f"validation breakdown skipped ({exc})", N, None)
        import _probes
        from parallel_robots._validation import ROTATION_TOL

        _check(_probes.rotation_check_batch(R, ROTATION_TOL) == 0, "probe rejected a valid rotation")
        s = self._time(lambda: _probes.rotation_check_batch(R, ROTATION_TOL))
        self._diag(sec, "  probe: the same rotation check compiled (numba)", N, s,
                   f"{s.median / N * 1e9:.1f} ns/pose: what as_rotations could cost fused/compiled")
        fm = _probes.recompiled(K.leg_lengths_batch, fastmath=True)
        if fm is not None:
            out_fm = np.empty_like(out)
            fm(a, b, p, R, out_fm)
            e_fm = float(np.max(np.abs(out_fm - ref)))
            _check(e_fm <= IK_ATOL, f"fastmath probe differs from numpy by {e_fm:.3g}")
            s = self._time(lambda: fm(a, b, p, R, out_fm))
            self._diag(sec, "probe: the library kernel recompiled with fastmath=True", N, s,
                       f"{s.median / N * 1e9:.1f} ns/pose, {N / s.median / 1e6:.1f} M/s; "
                       f"max diff vs numpy {e_fm:.1g} m")
        s = self._time(lambda: _probes.stream_floor(p, R, out))
        self._diag(sec, "probe: memory floor (read p, R, write out)", N, s,
                   f"{s.median / N * 1e9:.1f} ns/pose = {N * (12 + robot.n_legs) * 8 / s.median / 1e9:.1f} GB/s "
                   f"({N / s.median / 1e6:.0f} M/s upper bound for this memory traffic)")
        # memory vs compute: the same kernel on a batch that fits in L2
        Nc = cfg["ik_cache_n"]
        pc, Rc = np.ascontiguousarray(p[:Nc]), np.ascontiguousarray(R[:Nc])
        outc = np.empty((Nc, robot.n_legs))
        inner = max(1, N // Nc // 10)

        def cached():
            for _ in range(inner):
                K.leg_lengths_batch(a, b, pc, Rc, outc)

        s = self._time(cached, calls=inner)
        self._diag(sec, "raw kernel, in-cache batch", Nc, s,
                   f"{s.median / Nc * 1e9:.1f} ns/pose, {Nc / s.median / 1e6:.1f} M/s (data {Nc * 144 / 1e6:.2g} MB)")

    # ------------------------------------------------------------------ FK
    def _trajectory(self, n):
        _, P, R = multisine_trajectory(self.robot.home_position, n + 1)
        L = NB.ik_batch(self.a, self.b, P, R)
        return P, R, L

    def bench_fk_single(self) -> None:
        cfg, a, b, robot = self.cfg, self.a, self.b, self.robot
        M = cfg["fk_calls"]
        P, R, L = self._trajectory(max(M, cfg["diag_calls"]))
        # sample k is solved from the true pose of sample k-1
        items = [(L[k], P[k - 1], R[k - 1]) for k in range(1, M + 1)]
        fk = pr.forward_kinematics
        fks = K.fk_single
        tol, mi = FK_TOL, FK_MAX_ITER

        # correctness before timing (all M calls, both layers)
        res = [fk(robot, l, p0=p, R0=Rg) for l, p, Rg in items]
        chk = self._fk_errors([r.position for r in res], [r.rotation for r in res], P[1:M + 1], R[1:M + 1],
                              status=[int(r.status) for r in res])
        chk["mean_iterations"] = float(np.mean([r.iterations for r in res]))
        chk["max_iterations"] = int(np.max([r.iterations for r in res]))
        chk["max_residual"] = float(np.max([r.residual for r in res]))
        ab = robot._kernel_ab  # fk_single takes [a, b] as one (n, 6) array
        raw = [fks(ab, l, p, Rg, tol, mi) for l, p, Rg in items]
        # fk_single returns (X (4, 3): row 0 = p, rows 1-3 = R, status, iterations, residual, pivot ratio)
        chk_raw = self._fk_errors([x[0][0] for x in raw], [x[0][1:] for x in raw], P[1:M + 1], R[1:M + 1],
                                  status=[x[1] for x in raw])
        Mb = cfg["fk_base_calls"]
        bres = [NB.fk_newton_single(a, b, l, p, Rg, tol, mi) for l, p, Rg in items[:Mb]]
        chk_b = self._fk_errors([x[0] for x in bres], [x[1] for x in bres], P[1:Mb + 1], R[1:Mb + 1],
                                ok=[x[2] for x in bres])
        chk["baseline"] = chk_b | {"mean_iterations": float(np.mean([x[3] for x in bres]))}

        def run_base():
            f = NB.fk_newton_single
            for l, p, Rg in items[:Mb]:
                f(a, b, l, p, Rg, tol, mi)

        def run_public():
            for l, p, Rg in items:
                fk(robot, l, p0=p, R0=Rg)

        def run_raw():
            for l, p, Rg in items:
                fks(ab, l, p, Rg, tol, mi)

        base = self._time(run_base, calls=Mb, base=True)
        common = dict(n=M, poses_per_call=1, baseline=base, baseline_name="numpy Newton per pose (solve+Rodrigues)",
                      baseline_n=Mb, baseline_poses_per_call=1, target=("max_per_pose", FK_SINGLE_TARGET))
        st_pub = self._time(run_public, calls=M)
        self._row(name="FK  single forward_kinematics (public)", key="fk_single_public", stats=st_pub, checks=chk,
                  **common)
        st_raw = self._time(run_raw, calls=M)
        self._row(name="FK  single fk_single (raw kernel call)", key="fk_single_kernel", stats=st_raw,
                  checks=chk_raw, **common)

        # ---- layer breakdown of one call
        sec = f"FK single call (warm start, tol {FK_TOL:g}, {chk['mean_iterations']:.2f} Newton iterations/call)"
        D = cfg["diag_calls"]
        ditems = [(L[k], P[k - 1], R[k - 1]) for k in range(1, D + 1)]
        Ld = np.ascontiguousarray(L[1:D + 1])
        Pg = np.ascontiguousarray(P[:D])
        Rg = np.ascontiguousarray(R[:D])
        Po, Ro = np.empty((D, 3)), np.empty((D, 3, 3))
        sto, ito = np.empty(D, dtype=np.int64), np.empty(D, dtype=np.int64)
        reso, pvo = np.empty(D), np.empty(D)
        K.fk_newton_batch(a, b, Ld, Pg, Rg, tol, mi, Po, Ro, sto, ito, reso, pvo)
        self._fk_errors(Po, Ro, P[1:D + 1], R[1:D + 1], status=sto)
        s_comp = self._time(lambda: K.fk_newton_batch(a, b, Ld, Pg, Rg, tol, mi, Po, Ro, sto, ito, reso, pvo),
                            calls=D)
        it_mean = float(np.mean(ito))

        def pyfloor():
            def f(robot, l, p0=None, R0=None):
                return None

            for l, p, Rr in ditems:
                f(robot, l, p0=p, R0=Rr)

        s_floor = self._time(pyfloor, calls=D)
        import _probes

        nd, na = _probes.noop_dispatch, _probes.noop_alloc_return

        def disp():
            for l, p, Rr in ditems:
                nd(ab, l, p, Rr, tol, mi)

        def alloc():
            for l, p, Rr in ditems:
                na(ab, l, p, Rr, tol, mi)

        n1 = _probes.noop_alloc_one

        def alloc1():
            for l, p, Rr in ditems:
                n1(ab, l, p, Rr, tol, mi)

        s_disp = self._time(disp, calls=D)
        s_alloc = self._time(alloc, calls=D)
        s_alloc1 = self._time(alloc1, calls=D)
        self._diag(sec, "A  Newton solve compute only (fk_newton_batch / N)", D, s_comp,
                   f"no Python, no dispatch; {s_comp.median / it_mean * 1e9:.0f} ns per Newton iteration")
        self._diag(sec, "B  Python loop + empty Python function call", D, s_floor, "floor of any call from Python")
        self._diag(sec, "C  numba dispatch of a no-op with fk_single's arguments", D, s_disp,
                   "type-check + unbox 4 arrays, 2 scalars")
        self._diag(sec, "D  ... + allocate & return fk_single's outputs", D, s_alloc,
                   "+ NRT alloc of p (3,), R (3,3) + boxing a 6-tuple")
        self._diag(sec, "D' ... same but p, R packed in one (12,) array", D, s_alloc1,
                   f"saves {fmt_time(s_alloc.median - s_alloc1.median)} per call vs D")
        self._diag(sec, "E  raw fk_single call (measured)", M, st_raw,
                   f"~ D + A = {fmt_time(s_alloc.median + s_comp.median)}")
        self._diag(sec, "F  public forward_kinematics (measured)", M, st_pub,
                   f"wrapper overhead F - E = {fmt_time(st_pub.median - st_raw.median)} "
                   f"({(st_pub.median - st_raw.median) / st_pub.median:.0%} of the call)")
        try:
            from parallel_robots._validation import as_vectors
            from parallel_robots.kinematics._common import check_robot
            from parallel_robots.kinematics.forward import FKResult, SolveStatus

            p0 = P[0]

            def v_p0():
                for _ in range(D):
                    as_vectors(p0, "p0", finite=False)

            def v_robot():
                for _ in range(D):
                    check_robot(robot)

            x0 = raw[0]
            conv = SolveStatus.CONVERGED

            def v_result():
                for _ in range(D):
                    FKResult(x0[0][0], x0[0][1:], conv, x0[2], x0[3], x0[4])

            parts = [("  part of F-E: as_vectors(p0, finite=False)", self._time(v_p0, calls=D)),
                     ("  part of F-E: check_robot(robot)", self._time(v_robot, calls=D)),
                     ("  part of F-E: FKResult(...) construction", self._time(v_result, calls=D))]
            for nm, st in parts:
                self._diag(sec, nm, D, st)
            rest = (st_pub.median - st_raw.median) - sum(st.median for _, st in parts)
            self._diag(sec, "  rest of F-E (derived)", D, None,
                       f"{fmt_time(rest)}: the call with keywords, the tol/max_iter/l/R0 fast-path "
                       "checks, status lookup")
        except ImportError as exc:
            self._diag(sec, f"wrapper breakdown skipped ({exc})", D, None)
        self.notes["fk_single_layers"] = (
            "A: the solve itself; C, D: numba call overhead (part of E); F - E: the Python wrapper "
            "(validation, FKResult)."
        )

    def bench_fk_batch(self) -> None:
        import _probes

        cfg, a, b, robot = self.cfg, self.a, self.b, self.robot
        N = cfg["fk_batch_n"]
        P, R, L = self._trajectory(N)
        Lt = np.ascontiguousarray(L[1:])
        Pt, Rt = P[1:], R[1:]
        Pg = np.ascontiguousarray(P[:-1])
        Rg = np.ascontiguousarray(R[:-1])
        tol, mi = FK_TOL, FK_MAX_ITER
        fk = pr.forward_kinematics

        res = fk(robot, Lt, p0=Pg, R0=Rg)
        trk = pr.track_forward_kinematics(robot, Lt, p0=P[0], R0=R[0])
        chk = self._fk_errors(res.position, res.rotation, Pt, Rt, status=res.status)
        chk["mean_iterations"] = float(np.mean(res.iterations))
        chk_t = self._fk_errors(trk.position, trk.rotation, Pt, Rt, status=trk.status)
        chk_t["mean_iterations"] = float(np.mean(trk.iterations))
        _check(not np.any(trk.mode_jump), "track flagged an assembly-mode jump on a smooth path")

        Po, Ro = np.empty((N, 3)), np.empty((N, 3, 3))
        sto, ito = np.empty(N, dtype=np.int64), np.empty(N, dtype=np.int64)
        reso, pvo = np.empty(N), np.empty(N)
        K.fk_newton_batch(a, b, Lt, Pg, Rg, tol, mi, Po, Ro, sto, ito, reso, pvo)
        chk_k = self._fk_errors(Po, Ro, Pt, Rt, status=sto)
        Pto, Rto = np.empty((N, 3)), np.empty((N, 3, 3))
        stt, itt = np.empty(N, dtype=np.int64), np.empty(N, dtype=np.int64)
        rest, dett = np.empty(N), np.empty(N)
        p0c, R0c = np.ascontiguousarray(P[0]), np.ascontiguousarray(R[0])
        jmp = np.zeros(N, dtype=np.bool_)
        K.fk_track(a, b, Lt, p0c, R0c, tol, mi, float(robot.characteristic_length), 0.5, Pto, Rto, stt, itt, rest,
                   dett, jmp)
        chk_kt = self._fk_errors(Pto, Rto, Pt, Rt, status=stt)

        bP, bR, bok, bit, _ = NB.fk_newton_batch(a, b, Lt, Pg, Rg, tol, mi)
        chk_b = self._fk_errors(bP, bR, Pt, Rt, ok=bok) | {"mean_iterations": float(np.mean(bit))}
        chk["baseline"] = chk_b
        Nt = min(cfg["track_base_n"], N)

        def base_track():
            f = NB.fk_newton_single
            p, Rr = P[0], R[0]
            for k in range(Nt):
                p, Rr, ok, _, _ = f(a, b, Lt[k], p, Rr, tol, mi)
            return p, Rr

        bp, bRr = base_track()
        self._fk_errors(bp, bRr, Pt[Nt - 1], Rt[Nt - 1])

        base = self._time(lambda: NB.fk_newton_batch(a, b, Lt, Pg, Rg, tol, mi), base=True)
        common = dict(n=N, poses_per_call=N, baseline=base, baseline_name="numpy Newton vectorised over the batch",
                      baseline_n=N, baseline_poses_per_call=N, target=("max_per_pose", FK_BATCH_TARGET))
        st_pub = self._time(lambda: fk(robot, Lt, p0=Pg, R0=Rg))
        self._row(name="FK  batch forward_kinematics (public)", key="fk_batch_public", stats=st_pub, checks=chk,
                  **common)
        st_raw = self._time(lambda: K.fk_newton_batch(a, b, Lt, Pg, Rg, tol, mi, Po, Ro, sto, ito, reso, pvo))
        self._row(name="FK  batch fk_newton_batch (raw kernel)", key="fk_batch_kernel", stats=st_raw,
                  checks=chk_k, **common)
        _check(np.array_equal(Po, res.position) and np.array_equal(Ro, res.rotation), "timed kernel output changed")

        tbase = self._time(base_track, base=True)
        tcommon = dict(n=N, poses_per_call=N, baseline=tbase, baseline_name="numpy Newton per pose, sequential",
                       baseline_n=Nt, baseline_poses_per_call=Nt, target=("max_per_pose", FK_BATCH_TARGET))
        st_tp = self._time(lambda: pr.track_forward_kinematics(robot, Lt, p0=P[0], R0=R[0]))
        self._row(name="FK  track track_forward_kinematics (public)", key="fk_track_public", stats=st_tp,
                  checks=chk_t, **tcommon)
        Lc = float(robot.characteristic_length)
        st_tr = self._time(lambda: K.fk_track(a, b, Lt, p0c, R0c, tol, mi, Lc, 0.5, Pto, Rto, stt, itt, rest, dett,
                                              jmp))
        self._row(name="FK  track fk_track (raw kernel)", key="fk_track_kernel", stats=st_tr, checks=chk_kt,
                  **tcommon)

        sec = f"FK batch / track, N={N:,} ({chk['mean_iterations']:.2f} Newton iterations/pose)"
        self._diag(sec, "raw fk_newton_batch", N, st_raw, f"{st_raw.median / N * 1e9:.0f} ns/pose")
        self._diag(sec, "public forward_kinematics (batch)", N, st_pub,
                   f"overhead {fmt_time(st_pub.median - st_raw.median)} = "
                   f"{(st_pub.median - st_raw.median) / N * 1e9:.0f} ns/pose")
        try:
            from parallel_robots._validation import as_rotations

            s = self._time(lambda: as_rotations(Rg, "R0"))
            self._diag(sec, "  part of it: as_rotations(R0) on (N,3,3)", N, s, f"{s.median / N * 1e9:.0f} ns/pose")
        except ImportError as exc:
            self._diag(sec, f"validation breakdown skipped ({exc})", N, None)
        Jt = np.empty((N, robot.n_legs, 6))
        s_jac = self._time(lambda: K.jacobian_batch(a, b, Pto, Rto, Jt))
        dets = np.empty(N)
        s_det = self._time(lambda: _probes.det_batch(Jt, dets))
        _check(np.allclose(dets, dett, rtol=1e-10, atol=0.0), "det probe disagrees with fk_track's det J")
        dets2 = np.empty(N)
        _probes.det_elim_batch(Jt, dets2)
        _check(np.allclose(dets2, dets, rtol=1e-10, atol=0.0), "elimination det probe disagrees with np.linalg.det")
        s_det2 = self._time(lambda: _probes.det_elim_batch(Jt, dets2))
        self._diag(sec, "raw fk_track (solve + det J per sample)", N, st_tr,
                   f"{st_tr.median / N * 1e9:.0f} ns/pose, {(st_tr.median - st_raw.median) / N * 1e9:.0f} ns/pose "
                   "more than fk_newton_batch")
        self._diag(sec, "  inside fk_track: np.linalg.det(J) per sample (numba)", N, s_det,
                   f"{s_det.median / N * 1e9:.0f} ns/pose (+ one more J build, ~{s_jac.median / N * 1e9:.0f} ns)")
        self._diag(sec, "  probe: det by in-kernel elimination instead", N, s_det2,
                   f"{s_det2.median / N * 1e9:.0f} ns/pose (no LAPACK call, no allocation)")
        self._diag(sec, "public track_forward_kinematics", N, st_tp,
                   f"overhead {fmt_time(st_tp.median - st_tr.median)} = "
                   f"{(st_tp.median - st_tr.median) / N * 1e9:.0f} ns/pose (validation + mode-jump test)")
        self._diag(sec, "  part of it: jacobian_batch at the solutions", N, s_jac,
                   f"{s_jac.median / N * 1e9:.0f} ns/pose")
        dL = (Lt[1:] - Lt[:-1])[..., None]
        s = self._time(lambda: np.linalg.solve(Jt[:-1], dL))
        self._diag(sec, "  part of it: np.linalg.solve(J, ΔL) batched", N, s, f"{s.median / N * 1e9:.0f} ns/pose")
        try:
            from parallel_robots.spatial import so3

            s = self._time(lambda: so3.log(Rto[1:] @ np.swapaxes(Rto[:-1], -1, -2)))
            self._diag(sec, "  part of it: so3.log(R_k R_{k-1}ᵀ) batched", N, s,
                       f"{s.median / N * 1e9:.0f} ns/pose")
        except ImportError:
            pass

    # ------------------------------------------------------------------ Jacobian
    def bench_jacobian(self) -> None:
        cfg, a, b, robot = self.cfg, self.a, self.b, self.robot
        jac = pr.jacobian
        # single pose, from Python
        M = cfg["jac_calls"]
        p, R = random_poses(robot.home_position, max(M, cfg["jac_batch_n"]), seed=2)
        items = [(p[k], R[k]) for k in range(M)]
        items1 = [(p[k:k + 1], R[k:k + 1]) for k in range(M)]
        J1 = np.empty((1, robot.n_legs, 6))
        ref = NB.jacobian_batch(a, b, p[:M], R[:M])
        pub = np.array([jac(robot, pp, RR) for pp, RR in items])
        e_pub = float(np.max(np.abs(pub - ref)))
        e_single_base = float(np.max(np.abs(np.array([NB.jacobian_single(a, b, pp, RR) for pp, RR in items]) - ref)))
        raw = np.empty_like(ref)
        for k, (pp, RR) in enumerate(items1):
            K.jacobian_batch(a, b, pp, RR, J1)
            raw[k] = J1[0]
        e_raw = float(np.max(np.abs(raw - ref)))
        _check(e_pub <= JAC_ATOL, f"jacobian differs from numpy by {e_pub:.3g}")
        _check(e_raw <= JAC_ATOL, f"jacobian_batch differs from numpy by {e_raw:.3g}")
        _check(e_single_base <= JAC_ATOL, f"numpy single-pose J differs from numpy batch J by {e_single_base:.3g}")

        Mb = cfg["jac_base_calls"]

        def run_base():
            f = NB.jacobian_single
            for pp, RR in items[:Mb]:
                f(a, b, pp, RR)

        def run_public():
            for pp, RR in items:
                jac(robot, pp, RR)

        def run_raw():
            f = K.jacobian_batch
            for pp, RR in items1:
                f(a, b, pp, RR, J1)

        base = self._time(run_base, calls=Mb, base=True)
        common = dict(n=M, poses_per_call=1, baseline=base, baseline_name="numpy J at one pose (vectorised over legs)",
                      baseline_n=Mb, baseline_poses_per_call=1)
        st_pub = self._time(run_public, calls=M)
        self._row(name="J   single jacobian (public)", key="jac_single_public", stats=st_pub,
                  checks={"max_abs_diff_vs_numpy": e_pub}, **common)
        st_raw = self._time(run_raw, calls=M)
        self._row(name="J   single jacobian_batch (raw, 1 pose, prealloc)", key="jac_single_kernel", stats=st_raw,
                  checks={"max_abs_diff_vs_numpy": e_raw}, **common)

        # batch
        N = cfg["jac_batch_n"]
        pb, Rb = p[:N], R[:N]
        Jb = np.empty((N, robot.n_legs, 6))
        refb = NB.jacobian_batch(a, b, pb, Rb)
        K.jacobian_batch(a, b, pb, Rb, Jb)
        e_b = float(np.max(np.abs(Jb - refb)))
        e_bp = float(np.max(np.abs(jac(robot, pb, Rb) - refb)))
        _check(e_b <= JAC_ATOL, f"jacobian_batch differs from numpy by {e_b:.3g}")
        _check(e_bp <= JAC_ATOL, f"jacobian (batch) differs from numpy by {e_bp:.3g}")
        base = self._time(lambda: NB.jacobian_batch(a, b, pb, Rb), base=True)
        common = dict(n=N, poses_per_call=N, baseline=base, baseline_name="numpy J vectorised over the batch",
                      baseline_n=N, baseline_poses_per_call=N)
        st_bp = self._time(lambda: jac(robot, pb, Rb))
        self._row(name="J   batch jacobian (public)", key="jac_batch_public", stats=st_bp,
                  checks={"max_abs_diff_vs_numpy": e_bp}, **common)
        st_br = self._time(lambda: K.jacobian_batch(a, b, pb, Rb, Jb))
        self._row(name="J   batch jacobian_batch (raw kernel, prealloc)", key="jac_batch_kernel", stats=st_br,
                  checks={"max_abs_diff_vs_numpy": e_b}, **common)

        sec = "Jacobian single pose"
        self._diag(sec, "raw jacobian_batch, 1 pose", M, st_raw, "numba dispatch dominates")
        self._diag(sec, "public jacobian", M, st_pub,
                   f"wrapper overhead {fmt_time(st_pub.median - st_raw.median)} "
                   f"({(st_pub.median - st_raw.median) / st_pub.median:.0%} of the call)")
        try:
            from parallel_robots._validation import as_rotations

            R0 = R[0]

            def v_rot():
                for _ in range(M):
                    as_rotations(R0, "R")

            from parallel_robots.kinematics._common import flat_poses

            p0 = p[0]

            def v_flat():
                for _ in range(M):
                    flat_poses(robot, p0, R0)

            self._diag(sec, "  part of it: flat_poses(robot, p, R), one pose", M, self._time(v_flat, calls=M),
                       "all validation + broadcast + flatten")
            self._diag(sec, "    part of that: as_rotations(R) on one (3,3)", M, self._time(v_rot, calls=M),
                       "RᵀR, det, finiteness with numpy on one matrix")
        except ImportError:
            pass

    # ------------------------------------------------------------------ driver
    def run(self) -> None:
        for key, title, meth, groups in SECTIONS:
            if key in self.sections:
                self._section(title, getattr(self, meth), "dynamics" if "dynamics" in groups else "kinematics")


def _environment() -> dict:
    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        "cpu": cpu,
        "cpu_count": os.cpu_count(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "parallel_robots": getattr(pr, "__version__", "?"),
        "mujoco": getattr(_dynamics.mujoco, "__version__", None),
        "numba_threads": numba.get_num_threads(),
        "env": {k: os.environ.get(k) for k in ("OPENBLAS_CORETYPE", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                               "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")},
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes (< ~40 s)")
    ap.add_argument("--json", metavar="PATH", help="also write the results as JSON (atomically)")
    ap.add_argument("--only", metavar="LIST", default="",
                    help="run only these comma-separated sections or groups: " + ", ".join(SELECTABLE))
    ap.add_argument("--skip", metavar="LIST", default="",
                    help="skip these sections or groups; 'mujoco' skips only the MuJoCo baselines")
    args = ap.parse_args(argv)
    only = {x.strip() for x in args.only.split(",") if x.strip()}
    skip = {x.strip() for x in args.skip.split(",") if x.strip()}
    bad = (only | skip) - set(SELECTABLE)
    if bad:
        ap.error(f"unknown section(s) {', '.join(sorted(bad))}; choose from {', '.join(SELECTABLE)}")
    sections = [k for k, _, _, gs in SECTIONS
                if (not only or k in only or only & set(gs)) and k not in skip and not (skip - {"mujoco"}) & set(gs)]

    numba.set_num_threads(1)
    mode = "quick" if args.quick else "full"
    cfg = SIZES[mode]
    env = _environment()
    print(f"parallel-robots benchmarks ({mode}): {env['cpu']}, {env['cpu_count']} CPUs; python {env['python']}, "
          f"numpy {env['numpy']}, numba {env['numba']} ({env['numba_threads']} thread), "
          f"OPENBLAS_CORETYPE={env['env']['OPENBLAS_CORETYPE']}")
    print(f"single-threaded; median of {cfg['repeats']} repeats (numpy baselines {cfg['base_repeats']}, MuJoCo "
          f"{cfg['mj_repeats']}) after a warm-up call; FK tol {FK_TOL:g}, trajectory step {TRAJ_DT * 1e3:g} ms",
          flush=True)
    mj_ver = env["mujoco"]
    print(f"sections: {', '.join(sections) or '(none)'}; MuJoCo: "
          + ("mujoco not installed" if mj_ver is None else f"{mj_ver}" + (" (baselines skipped: --skip mujoco)"
                                                                          if "mujoco" in skip else "")), flush=True)
    load0 = os.getloadavg()
    print(f"load average at start: {load0[0]:.2f} (1 min)" + (
        "  -- other processes are using the CPU: expect noisy numbers" if load0[0] > 0.5 else ""), flush=True)
    t0 = time.perf_counter()
    runner = Runner(cfg, sections, use_mujoco="mujoco" not in skip)
    runner.run()
    wall = time.perf_counter() - t0
    load1 = os.getloadavg()

    kin = [r for r in runner.rows if r.table == "kinematics"]
    dyn = [r for r in runner.rows if r.table == "dynamics"]
    if kin:
        print()
        print("Kinematics")
        print(render_table(kin))
        print("  N: poses per repeat (one batch call, or N consecutive single-pose calls); per pose = median/call "
              "divided by poses per call;")
        print("  numpy base/pose: the plain-numpy baseline's median per pose (* measured on fewer poses, see JSON); "
              "base/ours = speed-up over it.")
    if dyn:
        print()
        print("Dynamics")
        print(render_table(dyn, baseline_column=True, per="sample"))
        print("  N: samples per repeat: states (DYN), RKMK4 steps of one 10 s run (SIM), trajectory samples (ID), or "
              "N consecutive single-state calls;")
        print("  per sample = median/call / samples per call; base/sample: the baseline's median per sample (* "
              "measured on fewer samples); base/ours = speed-up over it.")
        print(f"  SIM target: <= {_dynamics.SIM_TARGET_WALL * 1e3:g} ms wall for the whole 10 s run AND >= "
              f"{_dynamics.SIM_TARGET_RATIO:g}x faster than MuJoCo mj_step (base/ours).")
    for sec, items in runner.diag.items():
        print()
        print(f"Breakdown - {sec}")
        print(render_diagnostics(items))
    for title, text in runner.extra_tables.items():
        print()
        print(title)
        print(text)
    for v in runner.notes.values():
        print("  " + v)
    print()
    with_target = [r for r in runner.rows if r.target is not None and r.stats is not None]
    targeted = [r for r in with_target if r.target_met is not None]
    unjudged = [r.key for r in with_target if r.target_met is None]
    met = [r for r in targeted if r.target_met]
    print(f"targets (judged on the median): {len(met)} of {len(targeted)} rows meet theirs"
          + ("" if len(met) == len(targeted) else "; missed: " + ", ".join(r.key for r in targeted
                                                                          if not r.target_met))
          + (f"; not judged (ratio to MuJoCo not measured): {', '.join(unjudged)}" if unjudged else ""))
    if runner.failed:
        print("CORRECTNESS CHECKS FAILED (those benchmarks were not timed):")
        for f in runner.failed:
            print("  " + f)
    print(f"total wall time {wall:.1f} s; load average at end {load1[0]:.2f} (1 min, includes this run)")

    if args.json:
        payload = {
            "mode": mode,
            "config": cfg,
            "environment": env,
            "sections": sections,
            "targets": {"ik_rate_poses_per_s": IK_TARGET_RATE, "fk_single_s": FK_SINGLE_TARGET,
                        "fk_batch_per_pose_s": FK_BATCH_TARGET, "sim_10s_wall_s": _dynamics.SIM_TARGET_WALL,
                        "sim_min_ratio_vs_mj_step": _dynamics.SIM_TARGET_RATIO,
                        "inverse_dynamics_per_sample_s": _dynamics.ID_TARGET},
            "tolerances": {"fk_tol": FK_TOL, "ik_atol": IK_ATOL, "jac_atol": JAC_ATOL, "fk_pose_atol": FK_POSE_ATOL,
                           "dyn_rtol": _dynamics.DYN_RTOL, "mujoco_tau_rtol": _dynamics.MJ_TAU_RTOL,
                           "sim_energy_rtol": _dynamics.SIM_ENERGY_RTOL, "mujoco_pose_atol": _dynamics.MJ_POSE_ATOL,
                           "mujoco_loop_atol": _dynamics.MJ_LOOP_ATOL, "motion_fd_rtol": _dynamics.MOTION_FD_RTOL},
            "rows": [r.as_dict() for r in runner.rows],
            "diagnostics": {sec: [{k: (v.as_dict() if isinstance(v, Stats) else v) for k, v in d.items()}
                                  for d in items] for sec, items in runner.diag.items()},
            "overhead": runner.overhead_results,
            "check_failures": runner.failed,
            "wall_time_s": wall,
            "load_average_1min": {"start": load0[0], "end": load1[0]},
        }
        write_json_atomic(args.json, payload)
        print(f"wrote {args.json}")
    return 1 if runner.failed else 0


if __name__ == "__main__":
    sys.exit(main())
