"""Write examples/calibration_measurements.csv: synthetic tracker data of the default hexapod as built (issue 18).

The "as built" robot: every base and platform joint centre and every leg-length offset off by up to 0.5 mm
(uniform, seed 2026).  It is commanded to 40 poses planned by `plan_poses` (index O1, seed 2026) with the
drawing's leg lengths, and the tracker measures the pose of {B} in {A} with 10 µm and
20 µrad noise (seed 7).  ``python tools/make_calibration_example.py [OUT.csv]``; the truth θ is printed.
"""

from __future__ import annotations

import sys

import numpy as np

from parallel_robots import calibration as C
from parallel_robots.calibration.measurements import write_measurements
from parallel_robots.model.presets import default_hexapod


def main(out: str = "examples/calibration_measurements.csv") -> None:
    robot = default_hexapod()
    pm = C.parameter_model(robot)
    rng = np.random.default_rng(2026)
    theta = np.array(pm.nominal) + rng.uniform(-5e-4, 5e-4, pm.size)
    plan = C.plan_poses(pm, 40, rng=2026)  # as `parallel-robots calibration-poses -n 40 --seed 2026`
    ms = C.synthetic_measurements(pm, theta, plan.position, plan.rotation, noise=C.Noise(10e-6, 20e-6), rng=7)
    header = ("synthetic measurements of the embedded default hexapod as built: every joint centre and leg offset\n"
              "off by up to 0.5 mm (uniform, seed 2026); 40 planned poses (calibration-poses, O1, seed 2026);\n"
              "tracker noise 10 um and 20 urad (seed 7); the measured poses are of {B} in {A}.\n"
              "Made by tools/make_calibration_example.py.")
    write_measurements(out, ms.readings, ms.position, ms.rotation, labels=[f"P{k + 1:02d}" for k in range(40)],
                       header_comment=header, overwrite=True)
    print(" ".join(repr(float(x)) for x in theta))


if __name__ == "__main__":
    main(*sys.argv[1:])
