"""``parallel-robots modes``: natural frequencies, damping ratios and mode shapes of the platform on its flexible
struts at a pose (any architecture with dynamics; `parallel_robots.vibration`)."""

from __future__ import annotations

import math

import numpy as np

from ._common import CLIError, Result, add_pose, family_pose, family_pose_json, is_family, num, pose, pose_json, table

__all__ = ["register", "run", "render_text", "add_damping", "linear_model", "clean"]


def add_damping(p) -> None:
    """The decentralised active-damping options (``--iff``/``--dvf`` GAIN, ``--cutoff`` HZ)."""
    g = p.add_argument_group("decentralised active damping (Preumont; Dehaeze's TDH)")
    o = g.add_mutually_exclusive_group()
    o.add_argument("--iff", type=float, metavar="GAIN",
                   help="close integral force feedback τᵢ = −GAIN/(s + 2π·cutoff) fsᵢ on every strut (1/s)")
    o.add_argument("--dvf", type=float, metavar="GAIN",
                   help="close direct velocity feedback τᵢ = −GAIN dq̇ᵢ on every strut (N·s/m or N·m·s/rad)")
    g.add_argument("--cutoff", type=float, default=0.0, metavar="HZ",
                   help="high-pass cut-off of the IFF integrator, Hz (default 0: a pure integrator)")


def register(sub) -> None:
    """The ``modes`` sub-parser."""
    p = sub.add_parser("modes", help="natural frequencies, damping ratios and mode shapes on flexible struts")
    p.add_argument("robot", metavar="ROBOT.toml", help="robot file with a [flexibility] table (any architecture)")
    p.add_argument("--json", action="store_true", help="machine-readable JSON output")
    add_pose(p, "pose")
    add_damping(p)


def clean(x):
    """``x`` for JSON: non-finite floats as ``"inf"``/``"-inf"``/None, recursively."""
    if isinstance(x, dict):
        return {k: clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [clean(v) for v in x]
    if isinstance(x, float | np.floating) and not math.isfinite(float(x)):
        return num(x)
    return x


def linear_model(args):
    """(robot, LinearModel, pose JSON) from the robot file's [flexibility] table and the pose options (exit 2 on
    a file without one, a bad table or an unusable pose)."""
    from ..mechanism import as_mechanism
    from ..model import load_robot
    from ..vibration import linearize, load_flexibility
    from ._common import load

    robot = load("robot", args.robot, load_robot)
    mech = as_mechanism(robot)
    flex = load_flexibility(args.robot, mech.n_actuators)
    if flex is None:
        raise CLIError(f"{args.robot} has no [flexibility] table: the rigid model (k → inf) has no vibration modes; "
                       "add one with stiffness (and damping, series_stiffness), see parallel_robots.model.io")
    if not mech.has_dynamics:
        raise CLIError(f"{args.robot}: the robot has no inertial data ([inertia]); modes need the dynamics (§5)")
    if is_family(robot):
        native = family_pose(args, robot)
        pj = family_pose_json(native, robot)
    else:
        native = pose(args, robot)
        pj = pose_json(*native)
    ik = mech.inverse_kinematics(native)
    if not (np.all(ik.reachable) and np.all(ik.within_limits)):
        raise CLIError(f"the pose is outside the {mech.architecture}'s joint ranges (see `parallel-robots analyze` "
                       "at this pose); the modes need a pose the robot can hold")
    for opt in ("iff", "dvf"):
        v = getattr(args, opt, None)
        if v is not None and not (math.isfinite(v) and v >= 0):
            raise CLIError(f"--{opt} must be a finite gain ≥ 0; got {v}")
    if not (math.isfinite(args.cutoff) and args.cutoff >= 0):
        raise CLIError(f"--cutoff must be finite and ≥ 0 (Hz); got {args.cutoff}")
    if args.cutoff and args.iff is None:
        raise CLIError("--cutoff applies to --iff (it is not used otherwise)")
    return robot, linearize(mech, flex, native), pj


def damping_of(args, lin):
    """``(law, ActiveDamping, margins)`` of ``--iff``/``--dvf``, or None."""
    from ..vibration import active_damping, stability_margins

    law = "iff" if args.iff is not None else "dvf" if args.dvf is not None else None
    if law is None:
        return None
    gain = args.iff if law == "iff" else args.dvf
    ad = active_damping(lin, law, gain, cutoff_hz=args.cutoff)
    return law, ad, stability_margins(lin, law, gain, cutoff_hz=args.cutoff)


def run(args) -> Result:
    """The modes at the pose (K φ = ω² M φ with M of §5 and K = Jᵀ𝒦J + K_g of §4.8), and with ``--iff``/``--dvf``
    the damping ratios and stability margins of the closed loop."""
    from ..vibration import modal_analysis

    robot, lin, pj = linear_model(args)
    ma = modal_analysis(lin)
    mech = lin.mech
    d = {"robot": getattr(robot, "name", ""), "architecture": mech.architecture, "pose_space": mech.pose_space.label,
         "pose": pj, "flexibility": lin.flexibility.to_dict(), "units": _units(mech),
         "preload": lin.f0.tolist(), "stiffness_source": lin.stiffness_source, **ma.to_dict()}
    ad = damping_of(args, lin)
    if ad is not None:
        law, res, margins = ad
        d["active_damping"] = {**res.to_dict(), "cutoff_hz": args.cutoff, "margins": margins}
    return Result(clean(d), view={"ma": ma})


def _units(mech) -> dict:
    rev = mech.actuator_kind == "revolute"
    return {"stiffness": "N·m/rad" if rev else "N/m", "damping": "N·m·s/rad" if rev else "N·s/m",
            "effort": "N·m" if rev else "N", "shape": "mass-normalised (Φᵀ M Φ = I), pose components in m and rad"}


def render_text(r: Result) -> str:
    """The modes table (and the closed-loop table with ``--iff``/``--dvf``)."""
    d = r.data
    coords = d["coordinates"]
    rows = [[m["mode"], f"{m['frequency_hz']:.4g}", f"{num_txt(m['damping_ratio'])}",
             f"{num_txt(m['damped_frequency_hz'])}", "" if m["stable"] else "UNSTABLE",
             _shape(coords, m["shape"])] for m in d["modes"]]
    txt = [f"robot: {d['robot']} ({d['architecture']}, pose space {d['pose_space']}); struts: k = "
           f"{_rng(d['flexibility']['stiffness'])} {d['units']['stiffness']}, c = {_rng(d['flexibility']['damping'])} "
           f"{d['units']['damping']}, k_s = {_rng(d['flexibility']['series_stiffness'])}",
           f"geometric stiffness: {d['stiffness_source']}", "",
           table(rows, ["mode", "f [Hz]", "ζ", "f_d [Hz]", "", "shape (mass-normalised)"])]
    if "active_damping" in d:
        a = d["active_damping"]
        rows = [[m["mode"], f"{m['frequency_hz']:.4g}", num_txt(m["open_damping_ratio"]),
                 num_txt(m["closed_damping_ratio"]), num_txt(m["closed_frequency_hz"])] for m in a["modes"]]
        gm = min(float("inf") if isinstance(x["gain_margin"], str) else x["gain_margin"] for x in a["margins"])
        pm = min(float("inf") if isinstance(x["phase_margin_deg"], str) else x["phase_margin_deg"]
                 for x in a["margins"])
        txt += ["", f"{a['law'].upper()}: {a['description']}, gain {_rng(a['gain'])}"
                + (f", cut-off {a['cutoff_hz']:g} Hz" if a["law"] == "iff" else "")
                + f"; closed loop {'stable' if a['stable'] else 'UNSTABLE'}",
                table(rows, ["mode", "f [Hz]", "ζ open", "ζ closed", "f closed [Hz]"]),
                f"margins (loop broken at one strut, the others closed): gain ≥ {gm:.3g}, phase ≥ {pm:.3g}°"]
    return "\n".join(txt)


def _shape(coords, v) -> str:
    """The shape's components, those below 1e-9 of the largest shown as 0."""
    big = max(abs(x) for x in v)
    return "  ".join(f"{c}={(x if abs(x) > 1e-9 * big else 0.0):+.3g}" for c, x in zip(coords, v, strict=True))


def num_txt(x) -> str:
    return "—" if x is None else str(x) if isinstance(x, str) else f"{x:.4g}"


def _rng(v) -> str:
    vals = [float(x) for x in v]
    return f"{vals[0]:g}" if all(x == vals[0] for x in vals) else f"{min(vals):g}..{max(vals):g}"
