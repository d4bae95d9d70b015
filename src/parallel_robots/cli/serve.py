"""``parallel-robots serve``: the real-time set-point server of a motion simulator (issue 19; `cueing.server`)."""

from __future__ import annotations

import math
import sys

from ._common import CLIError, Result, add_cueing_options, cueing_params, robot_of

__all__ = ["register", "run", "render_text"]


def register(sub) -> None:
    """The ``serve`` sub-parser."""
    p = sub.add_parser("serve", help="real-time set-point server: UDP cues or poses in, actuator set-points out at a "
                                     "fixed rate (washout, IK, feasibility clamp, watchdog park)")
    p.add_argument("robot", nargs="?", metavar="ROBOT.toml",
                   help="robot file of a Stewart-Gough, 6-RUS, spherical 3-RUS or 3-RPR (default: the embedded "
                        "hexapod)")
    p.add_argument("--listen", default="127.0.0.1:9870", metavar="HOST:PORT",
                   help="input address (default 127.0.0.1:9870; port 0: any free port, printed on stderr); loopback "
                        "only unless --allow-remote")
    p.add_argument("--send", default="127.0.0.1:9871", metavar="HOST:PORT",
                   help="where the set-points go (default 127.0.0.1:9871)")
    p.add_argument("--rate", type=float, default=1000.0, metavar="HZ",
                   help="output rate and washout sample rate, Hz (default 1000)")
    add_cueing_options(p, "cueing of cue datagrams: the classical washout (default) or the MPC washout, whose pose "
                          "goes through the same feasibility clamp (cue input only)")
    p.add_argument("--input", choices=("cue", "pose"), default="cue",
                   help="input datagrams: cue (specific force and angular velocity, vehicle frame; default) or pose "
                        "(the family's native pose coordinates)")
    p.add_argument("--watchdog", type=float, default=0.5, metavar="S",
                   help="seconds without a valid input before the platform parks (default 0.5)")
    p.add_argument("--status", type=int, metavar="PORT",
                   help="UDP status port on the listen host: any datagram gets the status JSON (0: any free port)")
    p.add_argument("--duration", type=float, metavar="S", help="stop (after parking) after S seconds")
    p.add_argument("--max-age", type=float, default=0.5, metavar="S",
                   help="drop datagrams whose timestamp is more than S seconds from the wall clock (default 0.5)")
    p.add_argument("--allow-remote", action="store_true", help="allow a non-loopback --listen address")
    p.add_argument("--quiet", action="store_true", help="no status lines on stderr")
    p.add_argument("--json", action="store_true", help="print the final status as JSON")


def _check(args):
    for name, v, lo in (("--rate", args.rate, 1.0), ("--watchdog", args.watchdog, 1e-3),
                        ("--max-age", args.max_age, 1e-3)):
        if not (math.isfinite(v) and v >= lo):
            raise CLIError(f"{name}: must be a finite number ≥ {lo:g}; got {v:g}")
    if args.rate > 20000:
        raise CLIError(f"--rate: at most 20000 Hz; got {args.rate:g}")
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise CLIError(f"--duration: a positive number of seconds; got {args.duration:g}")
    if args.status is not None and not 0 <= args.status <= 65535:
        raise CLIError(f"--status: a port in 0..65535; got {args.status}")


def run(args) -> Result:
    """Check every option (exit 2 before anything starts), open the sockets, serve until the duration ends or
    SIGINT/SIGTERM, park, and return the final status."""
    import signal

    from ..cueing.server import ServerError, SetpointServer

    _check(args)
    algo, params = cueing_params(args)
    if algo == "mpc" and args.input != "cue":
        raise CLIError("--algorithm mpc: the MPC washout cues cue datagrams; --input pose has no washout")
    washout, mpc = (None, params) if algo == "mpc" else (params, None)
    robot = robot_of(args.robot)

    def log(msg):
        if not args.quiet:
            print(f"serve: {msg}", file=sys.stderr, flush=True)

    try:
        srv = SetpointServer(robot, listen=args.listen, send=args.send, rate=args.rate, washout=washout,
                             input=args.input, algorithm=args.algorithm, mpc=mpc, watchdog=args.watchdog,
                             status=args.status, max_age=args.max_age, allow_remote=args.allow_remote, log=log)
        srv.open()
    except ServerError as exc:
        raise CLIError(str(exc)) from None
    old = {}

    def stop(signum, frame):
        srv.request_stop()

    try:
        for s in (signal.SIGINT, signal.SIGTERM):
            old[s] = signal.signal(s, stop)
        h, p = srv.listen_address
        st = srv.status_address
        log(f"listening on {h}:{p} ({args.input} datagrams, binary or JSON); set-points to "
            f"{srv.send_to[0]}:{srv.send_to[1]} at {args.rate:g} Hz" + (f"; status on {st[0]}:{st[1]}" if st else ""))
        status = srv.serve(args.duration)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        srv.close()
    if status["state"] != "parked":
        return Result(status, 1, "the platform did not reach its park pose before exit (the park ramp was clamped)")
    log("stopped, parked")
    return Result(status)


def render_text(r: Result) -> str:
    """The counters and latency of the run."""
    d = r.data
    c = d["counters"]
    drop = ", ".join(f"{k} {v}" for k, v in c["dropped"].items() if v) or "none"
    lat = d["latency_us"]
    per = d["period_us"]
    lines = [f"serve: {d['architecture']} '{d['robot']}', {d['input']} input ({d['algorithm']}), {d['rate_hz']:g} Hz; "
             f"final state {d['state']}",
             f"datagrams: {c['received']} received, {c['accepted']} accepted, dropped: {drop}; {c['sent']} set-points "
             f"sent, {c['clamped']} clamped, {c['watchdog_trips']} watchdog trips"]
    if "qp" in c:
        lines.append("MPC QP statuses: " + ", ".join(f"{k} {v}" for k, v in c["qp"].items()))
    if lat["n"]:
        lines.append(f"latency datagram in -> set-point out: p50 {lat['p50']:.1f} us, p99 {lat['p99']:.1f} us")
    if per["n"]:
        lines.append(f"output period: p50 {per['p50']:.1f} us, jitter p99 - p50 {per['jitter_p99_minus_p50']:.1f} us")
    return "\n".join(lines)
