"""The offline cueing pipeline of ``parallel-robots cue``: telemetry → washout → clamp → perception (issue 19).

Two cueing algorithms (``algorithm``): ``"classical"`` (`cueing.washout.ClassicalWashout`, a ``[washout]`` table)
and ``"mpc"`` (`cueing.mpc.MPCWashout`, an ``[mpc]`` table).  Either way every emitted pose goes through the
exact feasibility clamp (`cueing.clamp.clamp_poses`) and the perception metrics are computed on what was emitted.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .clamp import ClampResult, clamp_poses
from .telemetry import Telemetry
from .vestibular import perception_metrics
from .washout import ClassicalWashout, WashoutOutput, WashoutParams

__all__ = ["CueResult", "run_cue", "platform_cues", "write_cue", "CUE_FILES", "ALGORITHMS"]

#: The cueing algorithms of `run_cue`.
ALGORITHMS = ("classical", "mpc")

#: The files of a ``cue`` output folder (``summary.json`` last: it marks a complete set).
CUE_FILES = ("platform.csv", "setpoints.csv", "perception.png", "report.html", "summary.json")
_G = np.array([0.0, 0.0, -9.80665])


@dataclass(frozen=True)
class CueResult:
    """One offline cueing run: the washout's request, the clamped set-points, the perception metrics.

    ``params`` and ``washout`` are the algorithm's: `WashoutParams` and `WashoutOutput` for ``"classical"``,
    `cueing.mpc.MPCParams` and `cueing.mpc.MPCOutput` for ``"mpc"``.
    """

    telemetry: Telemetry
    params: WashoutParams
    washout: WashoutOutput
    clamp: ClampResult
    f_platform: np.ndarray
    w_platform: np.ndarray
    metrics: dict
    mech: object
    algorithm: str = "classical"

    def summary(self) -> dict:
        """The JSON summary (settings, clamp, metrics; no arrays)."""
        m = self.mech
        met = {k: v for k, v in self.metrics.items() if k != "perceived"}
        tel = self.telemetry
        return {"telemetry": {"source": tel.source, "format": tel.kind, "samples": int(tel.t.size),
                              "rate_hz": 1.0 / tel.dt,
                              "duration_s": float(tel.t[-1] - tel.t[0])},
                "robot": str(getattr(m.model, "name", "")), "architecture": m.architecture,
                "pose_space": m.pose_space.label, "cue_components": list(self.clamp.kept),
                "dropped_components": list(self.clamp.dropped), "algorithm": self.algorithm,
                ("mpc" if self.algorithm == "mpc" else "washout"): self.params.to_dict(),
                **({"qp": self.washout.qp_summary()} if self.algorithm == "mpc" else {}),
                "clamp": {"clamped_samples": int(self.clamp.clamped.sum()),
                          "clamped_fraction": float(self.clamp.clamped.mean()),
                          "smallest_fraction": float(self.clamp.fraction.min())},
                "metrics": met}


def platform_cues(p, R, R_home, dt):
    """Specific force f_p (T, 3) (m/s²) and angular velocity ω_p (T, 3) (rad/s) in the cockpit frame.

    The cockpit frame is {B} turned back by the home rotation (ᴬR_C = ᴬR_B ᴬR_B,homeᵀ, aligned with {A} at
    home).  The platform starts at rest (the sample before the first is the first) and the motion is extended
    past the last sample at its last velocity; a = central second differences of p, ω = log(R_{k+1} R_{k−1}ᵀ)
    /(2 dt) in {A}; f_p = ᴬR_Cᵀ (a − g), ω_p = ᴬR_Cᵀ ω.
    """
    from ..spatial import so3

    pp = np.vstack([p[:1], p, 2.0 * p[-1:] - p[-2:-1]])
    a = (pp[2:] - 2.0 * pp[1:-1] + pp[:-2]) / dt**2
    RR = np.concatenate([R[:1], R, (R[-1] @ R[-2].T @ R[-1])[None]])
    Rc = R @ np.asarray(R_home).T
    wA = np.array([so3.log(RR[k + 2] @ RR[k].T) for k in range(R.shape[0])]) / (2.0 * dt)
    f = np.einsum("kji,kj->ki", Rc, a - _G)
    w = np.einsum("kji,kj->ki", Rc, wA)
    return f, w


def run_cue(telemetry: Telemetry, robot=None, params=None, *, steps: int = 20,
            algorithm: str = "classical") -> CueResult:
    """Cue ``telemetry`` on ``robot`` (any family; default hexapod) with the washout ``algorithm``.

    Parameters
    ----------
    telemetry : Telemetry
    robot : model or Mechanism, optional
    params : the algorithm's parameters or None (defaults): `WashoutParams` or a ``[washout]`` dict for
        ``"classical"``, `cueing.mpc.MPCParams` or an ``[mpc]`` dict for ``"mpc"``
    steps : bisection steps of the feasibility clamp
    algorithm : ``"classical"`` (Reid & Nahon, `cueing.washout`) or ``"mpc"`` (`cueing.mpc`), keyword-only

    Returns
    -------
    CueResult

    Raises
    ------
    InvalidInputError
        An unknown ``algorithm``.
    """
    from ..exceptions import InvalidInputError
    from ..mechanism import as_mechanism

    if algorithm not in ALGORITHMS:
        raise InvalidInputError(f"algorithm: must be one of {', '.join(map(repr, ALGORITHMS))}; got {algorithm!r}")
    if robot is None:
        from ..model import default_hexapod

        robot = default_hexapod()
    mech = as_mechanism(robot)
    if algorithm == "mpc":
        from .mpc import MPCWashout

        wo = MPCWashout(mech, params, telemetry.dt)
    else:
        wo = ClassicalWashout(params, telemetry.dt)
    out = wo.run(telemetry.f, telemetry.w)
    cl = clamp_poses(mech, out.translation, out.attitude, telemetry.dt, steps=steps)
    _, Rh = mech.home_embedded
    fp, wp = platform_cues(cl.p, cl.R, Rh, telemetry.dt)
    met = perception_metrics(telemetry.dt, telemetry.f, telemetry.w, fp, wp, q=cl.q, q_limits=mech.q_limits)
    return CueResult(telemetry, wo.params, out, cl, fp, wp, met, mech, algorithm)


def _csv(path, header, cols):
    data = np.column_stack(cols)
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(",".join(header) + "\n")
        for row in data:
            fh.write(",".join(f"{x:.10g}" for x in row) + "\n")
    return Path(path)


def _plot(res: CueResult, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = res.telemetry.t
    per = res.metrics["perceived"]
    fig, ax = plt.subplots(3, 2, figsize=(11, 8), sharex=True)
    for i, c in enumerate("xyz"):
        ax[i, 0].plot(t, per["f_vehicle"][:, i], label="vehicle")
        ax[i, 0].plot(t, per["f_platform"][:, i], label="platform")
        ax[i, 0].set_ylabel(f"perceived f_{c} (m/s²)")
        ax[i, 1].plot(t, np.degrees(per["w_vehicle"][:, i]), label="vehicle")
        ax[i, 1].plot(t, np.degrees(per["w_platform"][:, i]), label="platform")
        ax[i, 1].set_ylabel(f"perceived ω_{c} (deg/s)")
    ax[0, 0].legend(loc="best")
    ax[2, 0].set_xlabel("t (s)")
    ax[2, 1].set_xlabel("t (s)")
    fig.suptitle(f"perception (otoliths, canals): {res.mech.architecture} '{getattr(res.mech.model, 'name', '')}'"
                 + (f"; dropped: {', '.join(res.clamp.dropped)}" if res.clamp.dropped else ""))
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return Path(path)


def write_cue(res: CueResult, folder) -> list[Path]:
    """Write `CUE_FILES` into ``folder``: the platform trajectory (t and the family's native pose coordinates,
    `mechanism.forces.POSE_COLUMNS`; rotations as rotation vectors in {A}, rad), the set-points (t, q_i, qd_i
    in m or rad and m/s or rad/s), the perception plot, ``report.html`` (`cueing.report.cue_report`) and
    ``summary.json`` (last)."""
    from ..mechanism.forces import POSE_COLUMNS
    from ..spatial import so3

    folder = Path(folder)
    m = res.mech
    t = res.telemetry.t
    cols = POSE_COLUMNS[m.pose_space.label]
    rv = np.array([so3.log(R) for R in res.clamp.R])
    space = m.pose_space.label
    if space == "SE(3)":
        X = np.column_stack([res.clamp.p, rv])
    elif space == "SO(3)":
        X = rv
    elif space == "SE(2)":
        X = np.asarray(res.clamp.pose)
    else:
        X = res.clamp.p
    n = m.n_actuators
    paths = [_csv(folder / "platform.csv", ("t",) + tuple(cols), [t, X]),
             _csv(folder / "setpoints.csv", ("t",) + tuple(f"q{i + 1}" for i in range(n))
                  + tuple(f"qd{i + 1}" for i in range(n)), [t, res.clamp.q, res.clamp.qd]),
             _plot(res, folder / "perception.png")]
    from .report import cue_report

    paths.append(cue_report(res, folder / "report.html"))
    s = folder / "summary.json"
    s.write_text(json.dumps(res.summary(), indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return paths + [s]
