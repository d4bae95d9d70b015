"""``parallel-robots calibrate``: kinematic calibration from measured poses → a calibrated robot file (issue 18)."""

from __future__ import annotations

import hashlib
from pathlib import Path

from ._common import CLIError, Result, check_output_file, floats, output_folder, robot_of

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``calibrate`` sub-parser."""
    p = sub.add_parser("calibrate", help="identify the geometric parameters from measured poses and write the "
                                         "calibrated robot file")
    p.add_argument("robot", metavar="ROBOT.toml", help="the nominal robot file (any architecture with a calibration "
                                                       "parameter model)")
    p.add_argument("measurements", metavar="MEASUREMENTS.csv",
                   help="joint readings and measured tool poses (see docs/calibration.md)")
    p.add_argument("-o", "--output", required=True, metavar="CALIBRATED.toml",
                   help="the calibrated robot file to write (never replaced without --overwrite)")
    p.add_argument("--report", metavar="DIR", help="folder of the residual and identifiability report (default: "
                                                   "CALIBRATED-report beside the output)")
    p.add_argument("--method", choices=("inverse", "forward"), default="inverse",
                   help="inverse (leg-length residuals, default) or forward (pose residuals through FK)")
    p.add_argument("--noise", metavar="POS[,ROT[,JOINT]]",
                   help="measurement noise σ: position (m), orientation (rad), joint readings (m or rad); default: "
                        "unknown, estimated from the residuals")
    p.add_argument("--frames", metavar="LIST", default="",
                   help="frames to identify too: tracker, tool or tracker,tool (the frames' nominal poses come "
                        "from the robot file's [calibration] table, else identity)")
    p.add_argument("--fix", metavar="NAMES", default="",
                   help="comma-separated parameters to keep at their nominal values (e.g. a1.x,a1.y or a* for "
                        "every base joint)")
    p.add_argument("--loss", choices=("linear", "huber", "cauchy"), default="linear",
                   help="robust weighting of the measurements (default linear)")
    p.add_argument("--outlier-alpha", type=float, default=1e-3, metavar="A",
                   help="drop measurements beyond the chi-square quantile 1 - A (default 1e-3); 0 disables")
    p.add_argument("--min-norm", action="store_true",
                   help="with redundant parameter combinations, solve for the least change instead of failing")
    p.add_argument("--overwrite", action="store_true", help="replace the output file and the report's files")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def _noise(text):
    from ..calibration import Noise

    if text is None:
        return None
    v = floats(text, "--noise")
    if not 1 <= v.size <= 3 or (v < 0).any():
        raise CLIError(f"--noise: give 1 to 3 numbers ≥ 0 (position m, rotation rad, joint); got {text!r}")
    return Noise(*(float(x) for x in v))


def _free(pm, fix: str):
    import fnmatch

    import numpy as np

    if not fix.strip():
        return pm
    free = np.array(pm.free)
    for pat in (s.strip() for s in fix.split(",")):
        if not pat:
            continue
        hits = [i for i, nm in enumerate(pm.names) if fnmatch.fnmatchcase(nm, pat)]
        if not hits:
            raise CLIError(f"--fix: {pat!r} matches no parameter; the parameters are named like "
                           f"{', '.join(pm.names[:3])}, ..., {pm.names[-1]}")
        free[hits] = False
    return pm.with_free(free)


#: feasible workspace poses (seeded) at which the calibrated model's accuracy is predicted
PREDICTION_POSES = 200


def _predicted(res) -> dict:
    """The predicted standard error of the calibrated tool pose over random feasible workspace poses."""
    import numpy as np

    from ..calibration import sample_feasible_poses

    p, R, _ = sample_feasible_poses(res.parameters.mechanism, PREDICTION_POSES, rng=0)
    acc = res.predicted_accuracy(p, R)
    return {"poses": int(p.shape[0]), "sampling": "calibration.sample_feasible_poses(default bounds, seed 0)",
            "position_rms_m": float(np.sqrt(np.mean(acc[:, 0] ** 2))), "position_max_m": float(acc[:, 0].max()),
            "rotation_rms_rad": float(np.sqrt(np.mean(acc[:, 1] ** 2))), "rotation_max_rad": float(acc[:, 1].max())}


def run(args) -> Result:
    """Check every input and both outputs (exit 2 before computing), calibrate, write the report and the file."""
    from ..calibration import calibrate, parameter_model
    from ..calibration.measurements import load_measurements
    from ..calibration.report import REPORT_FILES, write_report
    from ..calibration.robotfile import load_calibration, save_calibrated
    from ..mechanism import as_mechanism

    robot = robot_of(args.robot)
    mech = as_mechanism(robot)
    prior = load_calibration(args.robot, n=mech.n_actuators)
    frames = tuple(f.strip() for f in args.frames.split(",") if f.strip())
    try:
        pm = parameter_model(mech, frames=frames,
                             tracker=None if prior is None else prior.tracker_frame,
                             tool=None if prior is None else prior.tool_frame,
                             offsets=None if prior is None else prior.joint_offset)
    except ValueError as exc:
        raise CLIError(str(exc)) from None
    pm = _free(pm, args.fix)
    meas = load_measurements(args.measurements, n_joints=mech.n_actuators, pose_space=mech.pose_space)
    noise = _noise(args.noise)
    if not (0.0 <= args.outlier_alpha < 1.0):
        raise CLIError(f"--outlier-alpha: must be in [0, 1) (0 disables); got {args.outlier_alpha!r}")
    out = Path(args.output)
    check_output_file(out, args.overwrite)
    report = Path(args.report) if args.report else out.with_name(out.stem + "-report")
    of = output_folder(report, names=REPORT_FILES, overwrite=args.overwrite, marker="summary.json")
    with of:
        res = calibrate(pm, meas, method=args.method, noise=noise, loss=args.loss,
                        outlier_alpha=args.outlier_alpha or None,
                        redundancy="min-norm" if args.min_norm else "error")
        digest = hashlib.sha256(Path(args.measurements).read_bytes()).hexdigest()
        extra = {"robot": str(args.robot), "measurement_file": str(args.measurements), "sha256": digest,
                 "output": str(out) if res.converged else None,
                 "predicted_accuracy": _predicted(res) if res.converged else None}
        paths = write_report(res, of.staging, extra=extra)
        if res.converged:
            import datetime

            table = res.table(measurements=Path(args.measurements).name, sha256=digest,
                              poses_used=int(res.used.sum()), poses_dropped=len(res.dropped),
                              rms_residual=float(res.residual_rms_after),
                              date=datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"))
            save_calibrated(res.model(), table, out, overwrite=args.overwrite)
        of.commit()
    data = res.summary()
    data.update(extra)
    data["report"] = [str(of.path / p.name) for p in paths]
    if not res.converged:
        return Result(data, 1, f"calibration {res.status}: {res.message} (report in {of.path})",
                      view={"report": str(of.path)})
    return Result(data, view={"report": str(of.path)})


def render_text(r: Result) -> str:
    """Residuals and pose errors before/after, what was dropped, the observability and the outputs."""
    d = r.data
    pe = d["pose_error"]
    lines = [f"calibration ({d['method']} method): {d['status']} after {d['iterations']} iterations; "
             f"{d['used']} of {d['measurements']} measurements used", d["message"], ""]
    rows = [["position error RMS (m)", f"{pe['before']['position_rms_m']:.3e}", f"{pe['after']['position_rms_m']:.3e}"],
            ["position error max (m)", f"{pe['before']['position_max_m']:.3e}", f"{pe['after']['position_max_m']:.3e}"],
            ["rotation error RMS (rad)", f"{pe['before']['rotation_rms_rad']:.3e}",
             f"{pe['after']['rotation_rms_rad']:.3e}"]]
    from ._common import table

    lines.append(table(rows, ["at the measurements", "before", "after"]))
    obs = d["observability"]
    idx = obs["indices"]
    lines += ["", f"identifiable: {obs['rank']} of {obs['free']} free parameters; O1 = {idx['O1']:.3g}, "
                  f"condition = {idx['condition']:.3g}"]
    for c in obs["redundant_combinations"]:
        lines.append("  redundant: " + ", ".join(c["parameters"]))
    for dr in d["dropped"]:
        lines.append(f"  dropped: {dr['label']} (line {dr['line']}), "
                     f"d² = {dr['distance2']:.3g} > {dr['threshold']:.3g}")
    pa = d.get("predicted_accuracy")
    if pa:
        lines.append(f"predicted accuracy of the calibrated model over {pa['poses']} workspace poses (1σ): position "
                     f"RMS {pa['position_rms_m']:.3g} m (max {pa['position_max_m']:.3g}), orientation RMS "
                     f"{pa['rotation_rms_rad']:.3g} rad (max {pa['rotation_max_rad']:.3g})")
    if d.get("output"):
        lines.append(f"calibrated robot file: {d['output']}")
    lines.append(f"report in {r.view.get('report', '')}")
    return "\n".join(lines)
