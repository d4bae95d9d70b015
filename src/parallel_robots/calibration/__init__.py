"""Kinematic calibration and tolerance analysis on the mechanism protocol (beyond the book: issue 18).

* `parameter_model` — the geometric parameters θ of a robot (limb blocks, joint offsets, tracker
  and tool frames) and what each means;
* `calibrate` — identification from measured poses by the inverse (leg-length residual) or forward
  (pose residual) method, with robust weighting, outlier rejection, covariance and the
  identifiability report;
* `observability` — SVD of the identification Jacobian, the indices O1–O5, the redundant
  combinations;
* `synthetic_measurements`, `pose_sensitivity` — simulated data and first-order pose errors;
* `plan_poses`, `write_plan` — measurement poses that maximise an observability index;
* `tolerance_analysis` — Monte Carlo over manufacturing tolerances, before and after calibration;
* `measurements` (the measurement CSV), `robotfile` (the robot file's ``[calibration]`` table).

See docs/calibration.md.
"""

from __future__ import annotations

from ._family_hooks import default_free  # (importing it registers the 6-RUS and Delta hooks)
from .identify import (
    CalibrationResult,
    CalibrationStatus,
    DroppedMeasurement,
    MeasurementSet,
    Noise,
    calibrate,
    derived_poses,
    identification_jacobian,
    pose_sensitivity,
    predicted_poses,
    synthetic_measurements,
)
from .observability import INDICES, Observability, indices_of, observability
from .parameters import FRAME_SLOTS, ParameterModel, parameter_model, register_parameter_family
from .planning import PosePlan, default_bounds, plan_poses, sample_feasible_poses, write_plan
from .tolerance import (
    TOLERANCE_FILES,
    ExactComparison,
    ToleranceResult,
    ToleranceSpec,
    ToleranceSpecError,
    load_tolerance_spec,
    tolerance_analysis,
    tolerance_spec_from_dict,
    write_tolerance,
)

__all__ = ["parameter_model", "ParameterModel", "FRAME_SLOTS", "register_parameter_family", "calibrate",
           "CalibrationResult", "CalibrationStatus", "DroppedMeasurement", "MeasurementSet", "Noise",
           "identification_jacobian", "pose_sensitivity", "synthetic_measurements", "derived_poses",
           "predicted_poses", "observability", "Observability", "INDICES", "indices_of", "default_free", "PosePlan",
           "plan_poses", "write_plan", "sample_feasible_poses", "default_bounds", "ToleranceSpec", "ToleranceSpecError",
           "ToleranceResult", "ExactComparison", "load_tolerance_spec", "tolerance_spec_from_dict",
           "tolerance_analysis", "write_tolerance", "TOLERANCE_FILES"]
