"""``parallel-robots forces``: inverse dynamics along a trajectory CSV, actuator forces, speeds and powers
(any architecture)."""

from __future__ import annotations

import numpy as np

from ._common import (
    EXIT_FAILURE,
    CLIAborted,
    CLIError,
    Result,
    check_output_file,
    failed,
    is_family,
    robot_of,
    table,
)

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``forces`` sub-parser."""
    p = sub.add_parser("forces", help="inverse dynamics along a trajectory: actuator forces, speeds, powers")
    p.add_argument("files", nargs="+", metavar="[ROBOT.toml] TRAJECTORY.csv",
                   help="optional robot file, then the trajectory CSV (columns t,x,y,z,rx,ry,rz[,vx..wz[,ax..dwz]])")
    p.add_argument("-o", "--output", metavar="OUT.csv", help="write t, τ, l, l̇ and power per leg to this CSV")
    p.add_argument("--overwrite", action="store_true", help="replace OUT.csv if it exists")
    p.add_argument("--json", action="store_true", help="machine-readable JSON summary")


def _limits_error(violations) -> str:
    return "actuator limits exceeded: " + "; ".join(list(violations)[:3])


def run(args) -> Result:
    """The actuator forces along the trajectory (inverse dynamics, §5.4-5.6): exit 1 when a force or speed limit
    is exceeded or a pose is unreachable."""
    if len(args.files) > 2:
        raise CLIError("forces takes at most two files: [ROBOT.toml] TRAJECTORY.csv")
    robot = robot_of(args.files[0] if len(args.files) == 2 else None)
    if is_family(robot):
        return _run_family(args, robot)
    from ..dynamics.trajectory import actuator_forces, load_trajectory_csv, write_actuator_csv
    from ..kinematics import feasibility

    traj = load_trajectory_csv(args.files[-1])
    if args.output:
        check_output_file(args.output, args.overwrite)  # before the work, not after
    reach = feasibility(robot, traj.p, traj.R)
    if not np.all(reach.feasible):  # a result about the robot, like ik on an unreachable pose: exit 1
        k = int(np.argmin(reach.feasible))
        where = f"line {traj.lines[k]}" if traj.lines else f"sample {k + 1}"
        why = f"{args.files[-1]}: {where} (t = {traj.t[k]:g} s): " + "; ".join(reach.violations((k,))[:3])
        d = {"robot": robot.name, "trajectory": str(args.files[-1]), "samples": int(traj.t.size),
             "reachable": False, "within_limits": False, "violations": [f"pose unreachable: {why}"],
             "output": None}
        return Result(d, EXIT_FAILURE, f"the trajectory leaves the reachable poses: {why}", kind="unreachable",
                      view={"why": why})
    rep = actuator_forces(robot, traj)
    if args.output:
        try:
            write_actuator_csv(rep, args.output, overwrite=args.overwrite)
        except FileExistsError:  # appeared while computing
            raise CLIAborted(f"{args.output} appeared while computing; nothing was replaced "
                             "(use --overwrite or another -o file)") from None
    d = {
        "robot": robot.name,
        "trajectory": str(args.files[-1]),
        "samples": int(rep.t.size),
        "duration": float(rep.t[-1] - rep.t[0]),
        "peak_force": rep.peak_force.tolist(),
        "rms_force": rep.rms_force.tolist(),
        "peak_speed": rep.peak_speed.tolist(),
        "peak_power": rep.peak_power.tolist(),
        "force_utilisation": rep.force_utilisation.tolist(),
        "speed_utilisation": rep.speed_utilisation.tolist(),
        "reachable": True,
        "within_limits": rep.within_limits,
        "violations": rep.violations,
        "output": args.output,
    }
    return failed(d, rep.within_limits, _limits_error(d["violations"]),
                  view={"rep": rep, "force_max": robot.force_max, "n": robot.n_legs})


def _run_family(args, robot) -> Result:
    """`forces` on any other family: its trajectory CSV in its pose coordinates (`mechanism.forces`)."""
    from pathlib import Path

    from ..mechanism import as_mechanism
    from ..mechanism.forces import actuator_efforts, load_motion_csv, write_effort_csv

    mech = as_mechanism(robot)
    if args.output and Path(args.output).exists() and not args.overwrite:
        raise CLIError(f"-o {args.output} exists; use --overwrite or another -o file")
    rep = actuator_efforts(mech, load_motion_csv(mech, args.files[-1]))
    if args.output:
        write_effort_csv(rep, args.output, overwrite=args.overwrite)
    unit = "N·m" if mech.actuator_kind == "revolute" else "N"
    d = {"robot": robot.name, "architecture": mech.architecture, "trajectory": str(args.files[-1]),
         "samples": int(rep.t.size), "duration": float(rep.t[-1] - rep.t[0]), "unit": unit,
         "peak_effort": rep.peak_effort.tolist(), "rms_effort": rep.rms_effort.tolist(),
         "peak_rate": rep.peak_rate.tolist(), "peak_power": rep.peak_power.tolist(),
         "effort_utilisation": rep.effort_utilisation.tolist(), "rate_utilisation": rep.rate_utilisation.tolist(),
         "within_limits": rep.within_limits, "violations": rep.violations, "output": args.output}
    view = {"rep": rep, "limits": mech.effort_limits, "n": mech.n_actuators,
            "rate_unit": "rad/s" if mech.actuator_kind == "revolute" else "m/s"}
    return failed(d, rep.within_limits, _limits_error(d["violations"]), kind="family", view=view)


def render_text(r: Result) -> str:
    """The table of `run`'s result."""
    d, v = r.data, r.view
    if r.kind == "unreachable":
        return (f"robot: {d['robot']}; trajectory: {d['trajectory']}\n\nreachable: NO\n  {v['why']}\n"
                "(no actuator forces: the trajectory leaves the robot's reachable poses)")
    rep = v["rep"]
    if r.kind == "family":
        unit, runit, lim = d["unit"], v["rate_unit"], v["limits"]
        rows = [[i + 1, f"{rep.peak_effort[i]:.4g}", f"{rep.rms_effort[i]:.4g}",
                 f"{max(abs(lim[i, 0]), lim[i, 1]):g}", f"{100 * rep.effort_utilisation[i]:.1f}",
                 f"{rep.peak_rate[i]:.4g}", f"{100 * rep.rate_utilisation[i]:.1f}", f"{rep.peak_power[i]:.4g}"]
                for i in range(v["n"])]
        txt = [f"robot: {d['robot']} ({d['architecture']}); trajectory: {d['trajectory']} ({rep.t.size} samples, "
               f"{rep.t[-1] - rep.t[0]:g} s)", "",
               table(rows, ["actuator", f"peak |τ| [{unit}]", f"RMS τ [{unit}]", f"limit [{unit}]",
                            "effort use [%]", f"peak |q̇| [{runit}]", "rate use [%]", "peak power [W]"]), ""]
    else:
        fmax = v["force_max"]
        rows = [[i + 1, f"{rep.peak_force[i]:.1f}", f"{rep.rms_force[i]:.1f}", f"{fmax[i]:g}",
                 f"{100 * rep.force_utilisation[i]:.1f}", f"{rep.peak_speed[i]:.4f}",
                 f"{100 * rep.speed_utilisation[i]:.1f}", f"{rep.peak_power[i]:.1f}"] for i in range(v["n"])]
        txt = [f"robot: {d['robot']}; trajectory: {d['trajectory']} ({rep.t.size} samples, "
               f"{rep.t[-1] - rep.t[0]:g} s)", "",
               table(rows, ["leg", "peak |τ| [N]", "RMS τ [N]", "limit [N]", "force use [%]", "peak |l̇| [m/s]",
                            "speed use [%]", "peak power [W]"]), ""]
    txt.append("within actuator limits: yes" if d["within_limits"] else
               "within actuator limits: NO\n  " + "\n  ".join(d["violations"]))
    if d["output"]:
        txt.append(f"time series written to {d['output']}")
    return "\n".join(txt)
