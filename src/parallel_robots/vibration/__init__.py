"""Vibration of the platform on flexible struts, on the mechanism protocol (issue 17).

* `StrutFlexibility`, `load_flexibility` — per strut a spring k, a damper c and a series force sensor k_s (the
  optional ``[flexibility]`` table of a robot file);
* `linearize` → `LinearModel` — M(X₀) of §5 and K = Jᵀ𝒦J + K_g of §4.8 (with the loaded term) at a static pose,
  and its `control.StateSpace` with named signals (``tau[i]``, ``F[j]`` → ``x[j]``, ``dq[i]``, ``fs[i]``,
  ``dqdot[i]``);
* `modal_analysis` → `ModalAnalysis` — natural frequencies, damping ratios, mass-normalised mode shapes;
* `frf`, `compliance`, `strut_plant`, `transmissibility` → `FRF` — frequency responses by python-control,
  `write_frf_csv`, `bode_png`;
* `active_damping`, `stability_margins`, `root_locus`, `root_locus_png` — decentralised IFF and DVF;
  `iff_optimal_gain` → `IFFOptimum` — the IFF gain of maximum damping of the suspension modes;
* `decoupling_frame` → `DecouplingFrame`, `decoupled_plant` → `DecoupledPlant` — decoupling by the Jacobian at
  the centre of mass, the centre of stiffness or a point (`centre_of_mass`, `centre_of_stiffness`), and the
  coupling across frequency (`coupling_ratio`, `coupling_comparison`, `coupling_png`);
* `hac_lac` → `HACLAC`, `hac_controller`, `hac_root_locus` (+ `hac_bode_png`, `hac_sensitivity_png`,
  `hac_root_locus_png`) — a decoupled lead + integrator position loop over the IFF-damped struts;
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
    from .damping import (
        HACLAC,
        ActiveDamping,
        IFFOptimum,
        active_damping,
        hac_bode_png,
        hac_controller,
        hac_lac,
        hac_root_locus,
        hac_root_locus_png,
        hac_sensitivity_png,
        iff_optimal_gain,
        root_locus,
        root_locus_png,
        stability_margins,
    )
    from .decoupling import (
        DecoupledPlant,
        DecouplingFrame,
        centre_of_mass,
        centre_of_stiffness,
        coupling_comparison,
        coupling_png,
        coupling_ratio,
        decoupled_plant,
        decoupling_frame,
    )
    from .flexibility import StrutFlexibility, load_flexibility
    from .linear import LinearModel, linearize
    from .map import ModalMap, map_png, modal_map, write_map_csv
    from .modal import ModalAnalysis, modal_analysis
    from .nonlinear import FlexibleSimulation, simulate_flexible
    from .response import FRF, bode_png, compliance, frf, strut_plant, transmissibility, write_frf_csv

__all__ = ["StrutFlexibility", "load_flexibility", "LinearModel", "linearize", "ModalAnalysis", "modal_analysis",
           "FRF", "frf", "compliance", "strut_plant", "transmissibility", "write_frf_csv", "bode_png",
           "ActiveDamping", "active_damping",
           "stability_margins", "root_locus", "root_locus_png", "ModalMap", "modal_map", "write_map_csv", "map_png",
           "IFFOptimum", "iff_optimal_gain", "HACLAC", "hac_lac", "hac_controller", "hac_root_locus", "hac_bode_png",
           "hac_sensitivity_png", "hac_root_locus_png", "DecouplingFrame", "DecoupledPlant", "decoupling_frame",
           "decoupled_plant", "centre_of_mass", "centre_of_stiffness", "coupling_ratio", "coupling_comparison",
           "coupling_png", "FlexibleSimulation", "simulate_flexible"]

_LAZY = {
    "StrutFlexibility": ".flexibility", "load_flexibility": ".flexibility",
    "LinearModel": ".linear", "linearize": ".linear",
    "ModalAnalysis": ".modal", "modal_analysis": ".modal",
    "FRF": ".response", "frf": ".response", "compliance": ".response", "strut_plant": ".response",
    "transmissibility": ".response", "write_frf_csv": ".response", "bode_png": ".response",
    "ActiveDamping": ".damping", "active_damping": ".damping", "stability_margins": ".damping",
    "root_locus": ".damping", "root_locus_png": ".damping",
    "IFFOptimum": ".damping", "iff_optimal_gain": ".damping", "HACLAC": ".damping", "hac_lac": ".damping",
    "hac_controller": ".damping", "hac_root_locus": ".damping", "hac_bode_png": ".damping",
    "hac_sensitivity_png": ".damping", "hac_root_locus_png": ".damping",
    "DecouplingFrame": ".decoupling", "DecoupledPlant": ".decoupling", "decoupling_frame": ".decoupling",
    "decoupled_plant": ".decoupling", "centre_of_mass": ".decoupling", "centre_of_stiffness": ".decoupling",
    "coupling_ratio": ".decoupling", "coupling_comparison": ".decoupling", "coupling_png": ".decoupling",
    "ModalMap": ".map", "modal_map": ".map", "write_map_csv": ".map", "map_png": ".map",
    "FlexibleSimulation": ".nonlinear", "simulate_flexible": ".nonlinear",
}
__getattr__, __dir__ = attach(__name__, _LAZY, ())
