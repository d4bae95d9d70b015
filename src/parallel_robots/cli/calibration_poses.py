"""``parallel-robots calibration-poses``: plan the measurement poses of a kinematic calibration (issue 18)."""

from __future__ import annotations

from ._common import CLIError, Result, check_output_file, robot_of, table

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``calibration-poses`` sub-parser."""
    p = sub.add_parser("calibration-poses",
                       help="plan N feasible measurement poses that maximise an observability index; write them as "
                            "a measurement CSV for the tracker")
    p.add_argument("robot", nargs="?", metavar="ROBOT.toml", help="robot file (default: the embedded hexapod)")
    p.add_argument("-n", "--poses", type=int, default=40, metavar="N", help="measurement poses to plan (default 40)")
    p.add_argument("-o", "--output", default="calibration-poses.csv", metavar="POSES.csv",
                   help="measurement CSV to write (default calibration-poses.csv; never replaced without --overwrite)")
    p.add_argument("--candidates", type=int, default=2000, metavar="K",
                   help="random feasible candidate poses to choose from (default 2000)")
    p.add_argument("--index", choices=("O1", "O2", "O3", "O4", "O5"), default="O1",
                   help="observability index to maximise (default O1, D-optimal)")
    p.add_argument("--method", choices=("inverse", "forward"), default="inverse",
                   help="identification method the poses are planned for (default inverse)")
    p.add_argument("--fix", metavar="NAMES", default="",
                   help="comma-separated parameters not to plan for (kept nominal; e.g. e* for a Delta's platform "
                        "joints, whose full set is redundant)")
    p.add_argument("--seed", type=int, default=0, metavar="S", help="random seed of the candidates (default 0)")
    p.add_argument("--overwrite", action="store_true", help="replace POSES.csv")
    p.add_argument("--json", action="store_true", help="machine-readable JSON output")


def run(args) -> Result:
    """Check the options, the robot and the output file (exit 2 before any work), plan the poses
    (`calibration.planning.plan_poses`), write the CSV (`calibration.planning.write_plan`)."""
    if args.poses < 1:
        raise CLIError(f"-n must be ≥ 1; got {args.poses}")
    if args.candidates < args.poses:
        raise CLIError(f"--candidates ({args.candidates}) must be at least -n ({args.poses})")
    if args.seed < 0:
        raise CLIError(f"--seed must be ≥ 0; got {args.seed}")
    robot = robot_of(args.robot)
    from ..calibration import parameter_model
    from ..calibration.planning import plan_poses, write_plan
    from ..spatial import so3
    from .calibrate import _free

    pm = _free(parameter_model(robot), args.fix)
    check_output_file(args.output, args.overwrite)
    plan = plan_poses(pm, args.poses, candidates=args.candidates, index=args.index, method=args.method,
                      rng=args.seed)
    path = write_plan(plan, args.output, overwrite=args.overwrite)
    d = plan.summary()
    d.update(robot=getattr(robot, "name", "") or "", architecture=plan.parameters.mechanism.architecture,
             seed=args.seed, output=str(path),
             poses_planned=[{"position": p.tolist(), "rotvec": so3.log(R).tolist(), "readings": q.tolist()}
                            for p, R, q in zip(plan.position, plan.rotation, plan.readings, strict=True)])
    return Result(d)


def render_text(r: Result) -> str:
    """The planned index against random feasible poses, all indices, and the file written."""
    d = r.data
    rows = [[k, f"{d['indices'][k]:.6g}", f"{d['random_indices'][k]:.6g}"]
            for k in ("O1", "O2", "O3", "O4", "O5", "condition")]
    ratio = d["ratio_to_random"]
    return "\n".join([
        f"{d['poses']} measurement poses for {d['free_parameters']} free parameters of the {d['architecture']} "
        f"({d['method']} method), chosen from {d['candidates']} feasible candidates ({d['draws']} draws, seed "
        f"{d['seed']})",
        f"index {d['index']}: planned {d['value']:.6g} vs random feasible poses {d['random_value']:.6g}"
        + (f" (×{ratio:.3g})" if ratio is not None else "")
        + f"; greedy pass {d['greedy_value']:.6g}, {d['exchanges']} exchanges", "",
        table(rows, ["index", "planned", "random (median)"]), "",
        f"written to {d['output']}: the commanded readings and the nominal tool poses; replace the pose columns "
        "with the measured ones"])
