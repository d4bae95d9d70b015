"""Motion control of parallel robots (Taghirad Ch. 6, errata §6).

`motion` runs the book's task-space and joint-space controllers in a compiled sampled-data
closed loop on the platform dynamics.
"""

from .motion import CONTROLLERS, MotionControlResult, SensorNoise, robust_lyapunov, run_motion_control

__all__ = ["CONTROLLERS", "MotionControlResult", "SensorNoise", "robust_lyapunov", "run_motion_control"]
