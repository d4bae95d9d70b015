"""One batch-consistency test over every public batched function (STYLE B9.7).

For a stack of inputs with batch shape ``B``: ``f(stacked)[i] == f(x_i)`` (bit for bit),
and every output has shape ``B + core``.
"""

from __future__ import annotations

import dataclasses
import zlib

import numpy as np
import pytest

import parallel_robots as pr
from conftest import poses_near

ROBOT = pr.default_hexapod()
N = ROBOT.n_legs


def _fields(out):
    """name → value of a function's output (array, tuple, dataclass or NamedTuple)."""
    if isinstance(out, np.ndarray):
        return {"": out}
    if hasattr(out, "_asdict"):
        return dict(out._asdict())
    if dataclasses.is_dataclass(out):
        return {f.name: getattr(out, f.name) for f in dataclasses.fields(out)}
    if isinstance(out, tuple):
        return {str(i): x for i, x in enumerate(out)}
    raise TypeError(type(out))


# name: (f(p, R, *extras), core shapes of the extra arguments, {output field: core shape or None (not batched)})
CASES = {
    "leg_lengths": (lambda p, R: pr.leg_lengths(ROBOT, p, R), [], {"": (N,)}),
    "inverse_kinematics": (lambda p, R: pr.inverse_kinematics(ROBOT, p, R), [],
                           {"d": (N, 3), "l": (N,), "s_hat": (N, 3), "b_A": (N, 3)}),
    "feasibility": (lambda p, R: pr.feasibility(ROBOT, p, R), [],
                    {"feasible": (), "leg_lengths": (N,), "stroke_excess": (N,), "base_joint_angle": (N,),
                     "platform_joint_angle": (N,), "base_joint_excess": (N,), "platform_joint_excess": (N,),
                     "leg_clearance": (15,), "pairs": None, "l_min": None, "l_max": None}),
    "forward_kinematics": (lambda p, R: pr.forward_kinematics(ROBOT, pr.leg_lengths(ROBOT, p, R)), [],
                           {"position": (3,), "rotation": (3, 3), "status": (), "iterations": (), "residual": (),
                            "pivot_ratio": ()}),
    "jacobian": (lambda p, R: pr.jacobian(ROBOT, p, R), [], {"": (N, 6)}),
    "jacobian_split": (lambda p, R: pr.jacobian_split(ROBOT, p, R), [], {"0": (N, 6), "1": (N, N)}),
    "jacobian_derivative": (lambda p, R, V: pr.jacobian_derivative(ROBOT, p, R, V), [(6,)], {"": (N, 6)}),
    "leg_rates": (lambda p, R, V: pr.leg_rates(ROBOT, p, R, V), [(6,)], {"": (N,)}),
    "leg_accelerations": (lambda p, R, V, A: pr.leg_accelerations(ROBOT, p, R, V, A), [(6,), (6,)], {"": (N,)}),
    "twist_from_leg_rates": (lambda p, R, ld: pr.twist_from_leg_rates(ROBOT, p, R, ld), [(N,)], {"": (6,)}),
    "limb_angular_velocities": (lambda p, R, V: pr.limb_angular_velocities(ROBOT, p, R, V), [(6,)],
                                {"": (N, 3)}),
    "singularity_measures": (lambda p, R: pr.singularity_measures(ROBOT, p, R), [],
                             {"det_J": (), "det_J_scaled": (), "singular_values": (6,), "sigma_min": (),
                              "condition_number": (), "dexterity": (), "length_scale": None, "near_singular": (),
                              "kind": ()}),
    "wrench_from_forces": (lambda p, R, t: pr.wrench_from_forces(ROBOT, p, R, 1e3 * t), [(N,)], {"": (6,)}),
    "force_distribution": (lambda p, R, F: pr.force_distribution(ROBOT, p, R, 1e3 * F), [(6,)], {"": (N,)}),
    "check_force_limits": (lambda p, R, t: pr.check_force_limits(ROBOT, 7e3 * t), [(N,)],
                           {"within": (), "excess": (N,), "utilisation": (N,)}),
    "max_wrench": (lambda p, R, d: pr.max_wrench(ROBOT, p, R, d), [(6,)],
                   {"scale": (), "wrench": (6,), "tau": (N,), "limiting_leg": ()}),
    "stiffness_matrix": (lambda p, R: pr.stiffness_matrix(ROBOT, p, R), [], {"": (6, 6)}),
    "stiffness_matrix tau": (lambda p, R, t: pr.stiffness_matrix(ROBOT, p, R, tau=1e3 * t), [(N,)], {"": (6, 6)}),
    "compliance_matrix": (lambda p, R: pr.compliance_matrix(ROBOT, p, R), [], {"": (6, 6)}),
    "compliance_matrix tau": (lambda p, R, t: pr.compliance_matrix(ROBOT, p, R, tau=1e3 * t), [(N,)],
                              {"": (6, 6)}),
    "stiffness_analysis": (lambda p, R: pr.stiffness_analysis(ROBOT, p, R), [],
                           {"K": (6, 6), "eigenvalues": (6,), "eigenvectors": (6, 6), "translational": (3,),
                            "translational_directions": (3, 3), "rotational": (3,), "rotational_directions": (3, 3),
                            "min_translational": (), "singular": ()}),
    "velocity_ellipsoid": (lambda p, R: pr.velocity_ellipsoid(ROBOT, p, R), [],
                           {"semi_axes": (6,), "directions": (6, 6)}),
    "force_ellipsoid": (lambda p, R: pr.force_ellipsoid(ROBOT, p, R), [], {"semi_axes": (6,), "directions": (6, 6)}),
    "dexterity": (lambda p, R: pr.dexterity(ROBOT, p, R), [], {"": ()}),
    "pose_distance": (lambda p, R: pr.kinematics.pose_distance(p, R, ROBOT.home_position, ROBOT.home_rotation,
                                                                ROBOT.characteristic_length), [], {"": ()}),
}


@pytest.mark.parametrize("batch", [(4,), (2, 3)], ids=str)
@pytest.mark.parametrize("name", sorted(CASES))
def test_batch_consistency(name, batch):
    f, extra_cores, out_cores = CASES[name]
    rng = np.random.default_rng(zlib.crc32(f"{name}{batch}".encode()))
    n = int(np.prod(batch))
    p, R = poses_near(ROBOT, rng, n, max_trans=0.1, max_angle_deg=10)
    args = [p.reshape(batch + (3,)), R.reshape(batch + (3, 3))]
    args += [rng.uniform(-1.0, 1.0, batch + core) for core in extra_cores]
    out = _fields(f(*args))
    assert set(out) == set(out_cores), f"output fields changed: {sorted(out)}"
    for field, core in out_cores.items():
        if core is not None:
            assert np.shape(out[field]) == batch + core, (field, np.shape(out[field]))
    for idx in np.ndindex(batch):
        one = _fields(f(*(a[idx] for a in args)))
        for field, core in out_cores.items():
            if core is None:
                np.testing.assert_array_equal(one[field], out[field], err_msg=field)
                continue
            got = np.asarray(one[field])
            assert got.shape == core, (field, got.shape)
            np.testing.assert_array_equal(np.asarray(out[field])[idx], got, err_msg=f"{field} at {idx}")


def test_every_public_batched_function_is_covered():
    # A new public function of these subpackages must be added to CASES (or listed here as not batched).
    not_batched = {"classify_singularity", "track_forward_kinematics"}  # (tested elsewhere)
    # all-assembly-modes solver and its tools: one problem per call, variable-size results
    # (tests/kinematics/test_assembly_modes.py)
    not_batched |= {"forward_kinematics_all", "assembly_modes_of_points", "nearest_assembly_mode", "same_branch",
                    "track_assembly_mode", "mode_switches"}
    names = set()
    for mod in (pr.kinematics, pr.differential, pr.statics, pr.stiffness):
        names |= {n for n in mod.__all__ if callable(getattr(mod, n)) and not isinstance(getattr(mod, n), type)}
    helpers = {"scaled_jacobian"}  # takes a Jacobian, not a pose
    covered = {c.split()[0] for c in CASES}
    assert names - covered - not_batched - helpers == set()
