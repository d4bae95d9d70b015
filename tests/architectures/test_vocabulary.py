"""One result vocabulary (issue 14): the architectures' FK status is `kinematics.SolveStatus`, and their
FK result has the fields of `kinematics.FKResult` (position, rotation of the embedded pose).
"""

from __future__ import annotations

import numpy as np
import pytest

import parallel_robots.architectures as A
from parallel_robots.architectures import _kernels as AK
from parallel_robots.kinematics import SolveStatus


def test_arch_status_is_the_solve_status():
    assert A.ArchStatus is SolveStatus
    # the codes the architecture kernels write mean the same outcome in both vocabularies
    assert [AK.ST_OK, AK.ST_MAX_ITER, AK.ST_SINGULAR, AK.ST_STALLED] == [
        SolveStatus.CONVERGED, SolveStatus.MAX_ITERATIONS, SolveStatus.SINGULAR_JACOBIAN, SolveStatus.STALLED]


def test_architecture_fk_reports_a_solve_status():
    m = A.planar_3rpr()
    X = np.array([0.02, -0.01, 0.1])
    q = A.inverse_kinematics(m, X).q
    fk = A.forward_kinematics(m, q, guess=X + 0.01)
    assert isinstance(fk.status, SolveStatus) and fk.status is SolveStatus.CONVERGED and fk.converged
    np.testing.assert_allclose(fk.pose, X, rtol=0, atol=1e-9)


def test_architecture_fk_result_has_the_fk_result_fields():
    # position and rotation of the embedded pose (the protocol's (p, R)), as `kinematics.FKResult` has them
    m = A.planar_3rpr()
    X = np.array([0.02, -0.01, 0.3])
    fk = A.forward_kinematics(m, A.inverse_kinematics(m, X).q, guess=X + 0.01)
    c, s = np.cos(X[2]), np.sin(X[2])
    np.testing.assert_allclose(fk.position, [X[0], X[1], 0.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(fk.rotation, [[c, -s, 0], [s, c, 0], [0, 0, 1]], rtol=0, atol=1e-9)
    assert fk.iterations >= 1 and fk.residual <= 1e-12


def test_fk_result_embedding_of_each_pose_space():
    from parallel_robots.exceptions import InvalidInputError
    from parallel_robots.spatial import rot_x

    p, R = np.array([0.1, 0.2, 0.3]), rot_x(0.4)
    ok = SolveStatus.CONVERGED
    se3 = A.ArchFKResult((p, R), ok, 3, 0.0)  # 6-RUS: inferred from the tuple
    np.testing.assert_array_equal(se3.position, p)
    np.testing.assert_array_equal(se3.rotation, R)
    so3 = A.ArchFKResult(R, ok, 3, 0.0)  # spherical 3-RUS: inferred from the matrix
    np.testing.assert_array_equal(so3.position, np.zeros(3))
    np.testing.assert_array_equal(so3.rotation, R)
    r3 = A.ArchFKResult(p, ok, 3, 0.0, "R3")  # Delta
    np.testing.assert_array_equal(r3.position, p)
    np.testing.assert_array_equal(r3.rotation, np.eye(3))
    with pytest.raises(InvalidInputError, match="does not name its pose space"):
        _ = A.ArchFKResult(p, ok, 3, 0.0).position
