"""``parallel-robots cue``: offline motion cueing of a vehicle telemetry on any robot (classical or MPC washout).

Issue 19.

``--algorithm classical`` (the default) takes its parameters from ``--washout FILE`` (a ``[washout]`` table,
`cueing.washout`); ``--algorithm mpc`` from ``--mpc FILE`` (an ``[mpc]`` table, `cueing.mpc`).  Giving the other
algorithm's file is a usage error (it would be ignored).
"""

from __future__ import annotations

from ._common import Result, add_cueing_options, cueing_params, output_folder, robot_of, table

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``cue`` sub-parser."""
    p = sub.add_parser("cue", help="motion cueing: vehicle telemetry -> platform trajectory and actuator set-points")
    p.add_argument("telemetry", metavar="TELEMETRY.csv",
                   help="vehicle telemetry: columns t, fx, fy, fz (specific force, m/s^2), wx, wy, wz (rad/s), vehicle "
                        "frame x forward, y left, z up, uniform t; or a vehicle pose trajectory t, x, y, z (m), roll, "
                        "pitch, yaw (rad) in a z-up world frame (see parallel_robots.cueing.telemetry)")
    p.add_argument("robot", nargs="?", metavar="ROBOT.toml",
                   help="robot file of any architecture (default: the embedded hexapod)")
    add_cueing_options(p, "cueing algorithm: the classical washout (Reid & Nahon) or the MPC washout on the robot's "
                          "linearised actuator limits (default: classical)")
    p.add_argument("-o", "--output", required=True, metavar="OUTDIR",
                   help="folder for platform.csv, setpoints.csv, perception.png, report.html and summary.json")
    p.add_argument("--overwrite", action="store_true", help="replace output files in OUTDIR")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def run(args) -> Result:
    """Read the telemetry, the algorithm's parameters and the robot (bad input: exit 2 before anything is
    written), run the washout (classical or MPC), the feasibility clamp and the vestibular metrics, and write the
    output folder."""
    from ..cueing.mpc import MPCWashout
    from ..cueing.pipeline import CUE_FILES, run_cue, write_cue
    from ..cueing.telemetry import load_telemetry
    from ..cueing.washout import ClassicalWashout

    algo, params = cueing_params(args)
    tel = load_telemetry(args.telemetry)
    robot = robot_of(args.robot)
    if algo == "mpc":
        MPCWashout(robot, params, tel.dt)  # the home pose and the model, before anything is written
    else:
        ClassicalWashout(params, tel.dt)  # the break frequencies against the telemetry's Nyquist frequency
    of = output_folder(args.output, names=CUE_FILES, overwrite=args.overwrite, marker="summary.json")
    with of:
        res = run_cue(tel, robot, params, algorithm=algo)
        paths = write_cue(res, of.staging)
        of.commit()
    data = res.summary()
    data["outputs"] = [str(of.path / p.name) for p in paths]
    return Result(data, view={"outdir": str(of.path)})


def render_text(r: Result) -> str:
    """A short table: errors and false cues per axis, the clamp and the workspace use."""
    d = r.data
    met = d["metrics"]
    sf, ar = met["specific_force"], met["angular_rate"]
    rows = []
    for i, ax in enumerate("xyz"):
        rows.append([f"f_{ax} (m/s²)", f"{sf['rms'][i]:.3f}", f"{sf['peak'][i]:.3f}",
                     f"{100 * sf['false_cues']['fraction'][i]:.1f} %"])
    for i, ax in enumerate("xyz"):
        rows.append([f"ω_{ax} (deg/s)", f"{57.29577951308232 * ar['rms'][i]:.3f}",
                     f"{57.29577951308232 * ar['peak'][i]:.3f}", f"{100 * ar['false_cues']['fraction'][i]:.1f} %"])
    tel, cl = d["telemetry"], d["clamp"]
    use = met.get("workspace_use", {})
    drop = ", ".join(d["dropped_components"]) or "none"
    txt = [f"telemetry: {tel['source']} ({tel['samples']} samples at {tel['rate_hz']:g} Hz, {tel['duration_s']:g} s)",
           f"robot: {d['robot']} ({d['architecture']}, pose space {d['pose_space']}); cue components: "
           f"{', '.join(d['cue_components'])}; dropped: {drop}",
           f"algorithm: {d.get('algorithm', 'classical')}"
           + (f" (QP: {d['qp']['solved']} solved, {d['qp']['max_iterations']} at the iteration limit, "
              f"{d['qp']['relaxed']} with the stroke budget relaxed, {d['qp']['numerical']} numerical failures)"
              if "qp" in d else ""),
           f"feasibility clamp: {cl['clamped_samples']} samples clamped ({100 * cl['clamped_fraction']:.1f} %)",
           "workspace use: " + (f"{100 * use['max']:.1f} % of the largest actuator range used" if use.get("max")
                                is not None else "n/a (unbounded actuator ranges)"), "",
           "perception error, vehicle vs platform (otoliths, canals):",
           table(rows, ["signal", "RMS", "peak", "false cues"]), "",
           f"outputs in {r.view.get('outdir', '')}: " + ", ".join(p.rsplit("/", 1)[-1] for p in d["outputs"])]
    return "\n".join(txt)
