"""Motion cueing for motion simulators (issue 19): classical washout, feasibility clamp, vestibular fidelity.

* `washout` — the classical washout filter of Reid & Nahon (1985) with tilt coordination;
* `mpc` — the MPC washout: a linear MPC on the vestibular perception error with the robot's linearised
  stroke, speed and force limits, its QP solved by the compiled ADMM of `_qp` (Dagdelen et al. 2009);
* `clamp` — every commanded pose through the robot's IK and limits (any family, `mechanism.as_mechanism`);
* `vestibular` — otolith and semicircular-canal models and the perception metrics;
* `telemetry` — the telemetry CSV (t, f_x, f_y, f_z, ω_x, ω_y, ω_z) and the example drive and flight;
* `run_cue` — the whole offline pipeline of ``parallel-robots cue``.
"""

from __future__ import annotations

from .clamp import ClampResult, clamp_poses, cue_pose_components
from .mpc import MPCError, MPCOutput, MPCParams, MPCWashout, load_mpc, mpc_from_dict
from .pipeline import CueResult, run_cue
from .telemetry import Telemetry, TelemetryError, example_telemetry, load_telemetry, write_telemetry
from .vestibular import perception_metrics
from .washout import ClassicalWashout, WashoutError, WashoutOutput, WashoutParams, load_washout, washout_from_dict

__all__ = ["ClassicalWashout", "WashoutParams", "WashoutOutput", "WashoutError", "washout_from_dict", "load_washout",
           "clamp_poses", "ClampResult", "cue_pose_components", "perception_metrics", "Telemetry", "TelemetryError",
           "load_telemetry", "write_telemetry", "example_telemetry", "run_cue", "CueResult", "MPCWashout", "MPCParams",
           "MPCOutput", "MPCError", "mpc_from_dict", "load_mpc"]
