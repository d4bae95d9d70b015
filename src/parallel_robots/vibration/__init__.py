"""Vibration of the platform on flexible struts, on the mechanism protocol (issue 17).

* `StrutFlexibility`, `load_flexibility` — per strut a spring k, a damper c and a series force sensor k_s (the
  optional ``[flexibility]`` table of a robot file);
* `linearize` → `LinearModel` — M(X₀) of §5 and K = Jᵀ𝒦J + K_g of §4.8 (with the loaded term) at a static pose,
  and its `control.StateSpace` with named signals (``tau[i]``, ``F[j]`` → ``x[j]``, ``dq[i]``, ``fs[i]``,
  ``dqdot[i]``);
* `modal_analysis` → `ModalAnalysis` — natural frequencies, damping ratios, mass-normalised mode shapes;
* `frf`, `compliance`, `strut_plant` → `FRF` — frequency responses by python-control, `write_frf_csv`, `bode_png`;
* `active_damping`, `stability_margins`, `root_locus`, `root_locus_png` — decentralised IFF and DVF;
* `modal_map` → `ModalMap` — the modes (lowest frequency, its damping) at every pose of a grid or batch, one
  compiled kernel per chunk on the protocol's descriptions, chunked on an executor; `write_map_csv`, `map_png`;
* `simulate_flexible` → `FlexibleSimulation` — the nonlinear model on its struts in the compiled closed loop
  (the struts an environment of the integrator, IFF and DVF the registered laws ``strut_iff``, ``strut_dvf``).

python-control is imported on first use (the ``control`` extra: ``pip install 'parallel-robots[control]'``);
`import parallel_robots.vibration` imports neither it nor the kernels.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

if TYPE_CHECKING:  # imported on first use (issue 15: `_lazy`)
    from .damping import ActiveDamping, active_damping, root_locus, root_locus_png, stability_margins
    from .flexibility import StrutFlexibility, load_flexibility
    from .linear import LinearModel, linearize
    from .map import ModalMap, map_png, modal_map, write_map_csv
    from .modal import ModalAnalysis, modal_analysis
    from .nonlinear import FlexibleSimulation, simulate_flexible
    from .response import FRF, bode_png, compliance, frf, strut_plant, write_frf_csv

__all__ = ["StrutFlexibility", "load_flexibility", "LinearModel", "linearize", "ModalAnalysis", "modal_analysis",
           "FRF", "frf", "compliance", "strut_plant", "write_frf_csv", "bode_png", "ActiveDamping", "active_damping",
           "stability_margins", "root_locus", "root_locus_png", "ModalMap", "modal_map", "write_map_csv", "map_png",
           "FlexibleSimulation", "simulate_flexible"]

_LAZY = {
    "StrutFlexibility": ".flexibility", "load_flexibility": ".flexibility",
    "LinearModel": ".linear", "linearize": ".linear",
    "ModalAnalysis": ".modal", "modal_analysis": ".modal",
    "FRF": ".response", "frf": ".response", "compliance": ".response", "strut_plant": ".response",
    "write_frf_csv": ".response", "bode_png": ".response",
    "ActiveDamping": ".damping", "active_damping": ".damping", "stability_margins": ".damping",
    "root_locus": ".damping", "root_locus_png": ".damping",
    "ModalMap": ".map", "modal_map": ".map", "write_map_csv": ".map", "map_png": ".map",
    "FlexibleSimulation": ".nonlinear", "simulate_flexible": ".nonlinear",
}
__getattr__, __dir__ = attach(__name__, _LAZY, ())
