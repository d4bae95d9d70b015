"""One status vocabulary (issue 14): the architectures' FK status is `kinematics.SolveStatus`."""

from __future__ import annotations

import numpy as np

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
