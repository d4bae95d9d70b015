"""Velocity and acceleration analysis of the limbs (Taghirad §5.3a, eqs. 66-75; errata 5.10-5.15).

For leg i with unit vector ŝᵢ, length lᵢ and platform point bᵢ (in {A}):

* vᵦᵢ = v + ω × bᵢ, l̇ᵢ = vᵦᵢ·ŝᵢ, ωᵢ = ŝᵢ × vᵦᵢ / lᵢ (eqs. 66-68; no spin: ωᵢ·ŝᵢ = 0);
* aᵦᵢ = a_p + ω̇ × bᵢ + ω × (ω × bᵢ) (eq. 75);
* l̈ᵢ = aᵦᵢ·ŝᵢ + lᵢ‖ωᵢ‖² (eq. 71 corrected: a dot product, errata 5.13);
* ω̇ᵢ = (ŝᵢ × aᵦᵢ − 2 l̇ᵢ ωᵢ) / lᵢ (eq. 72);
* cylinder CoM aᵢ₁ = c_i1 s̈ᵢ, piston CoM aᵢ₂ = l̈ᵢ ŝᵢ + 2 l̇ᵢ ṡᵢ + (lᵢ − c_i2) s̈ᵢ with
  ṡᵢ = ωᵢ × ŝᵢ and s̈ᵢ = ω̇ᵢ × ŝᵢ + ωᵢ × (ωᵢ × ŝᵢ) (eqs. 73-74, errata C-14 for c_i2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validation import as_vectors
from ..kinematics import _kernels as KK
from ..kinematics.checks import check_robot, flat_poses, unflatten

__all__ = ["LimbMotion", "limb_motion"]


@dataclass(frozen=True)
class LimbMotion:
    """Velocities and accelerations of every limb (all vectors in {A}).

    Attributes
    ----------
    l, l_dot, l_ddot : ndarray (..., n)
        Leg length (m), rate (m/s), acceleration (m/s²).
    s_hat : ndarray (..., n, 3)
        Unit leg directions.
    omega, omega_dot : ndarray (..., n, 3)
        Limb angular velocity (rad/s) and acceleration (rad/s²).
    v_b, a_b : ndarray (..., n, 3)
        Velocity and acceleration of the platform joint Bᵢ.
    a_cylinder, a_piston : ndarray (..., n, 3)
        Accelerations of the cylinder and piston centres of mass (m/s²).
    """

    l: np.ndarray
    l_dot: np.ndarray
    l_ddot: np.ndarray
    s_hat: np.ndarray
    omega: np.ndarray
    omega_dot: np.ndarray
    v_b: np.ndarray
    a_b: np.ndarray
    a_cylinder: np.ndarray
    a_piston: np.ndarray


def limb_motion(robot, p, R, V, V_dot) -> LimbMotion:
    """Limb velocities and accelerations from the platform motion (eqs. 66-75, corrected).

    Parameters
    ----------
    robot : ParallelRobot
        Its ``leg_inertia`` gives c_i1 and c_i2 for the centre-of-mass accelerations.
    p : array_like (..., 3)
        O_B in {A}, m.
    R : array_like (..., 3, 3)
        ᴬR_B.
    V : array_like (..., 6)
        Twist [v; ω].
    V_dot : array_like (..., 6)
        Twist derivative [a_p; ω̇].

    Returns
    -------
    LimbMotion

    References
    ----------
    Taghirad §5.3a, eqs. (66)-(75); errata 5.10-5.15, C-14.
    """
    check_robot(robot)
    V = as_vectors(V, "V", 6)
    Vd = as_vectors(V_dot, "V_dot", 6)
    batch, pf, Rf, (Vf, Vdf) = flat_poses(robot, p, R, (V, 1, "V"), (Vd, 1, "V_dot"))
    N, n = pf.shape[0], robot.n_legs
    d = np.empty((N, n, 3))
    l = np.empty((N, n))
    s = np.empty((N, n, 3))
    b = np.empty((N, n, 3))
    KK.leg_kinematics_batch(robot.a_A, robot.b_B, pf, Rf, d, l, s, b)
    v, w = Vf[:, None, :3], Vf[:, None, 3:]
    a, wd = Vdf[:, None, :3], Vdf[:, None, 3:]
    vb = v + np.cross(w, b)
    ld = np.einsum("kij,kij->ki", vb, s)
    wi = np.cross(s, vb) / l[..., None]
    ab = a + np.cross(wd, b) + np.cross(w, np.cross(w, b))
    ldd = np.einsum("kij,kij->ki", ab, s) + l * np.einsum("kij,kij->ki", wi, wi)
    wid = (np.cross(s, ab) - 2.0 * ld[..., None] * wi) / l[..., None]
    sd = np.cross(wi, s)
    sdd = np.cross(wid, s) + np.cross(wi, sd)
    c1 = robot.leg_inertia.cylinder_com
    c2 = robot.leg_inertia.piston_com
    a1 = c1[:, None] * sdd
    a2 = ldd[..., None] * s + 2.0 * ld[..., None] * sd + (l - c2)[..., None] * sdd
    u = lambda x: unflatten(x, batch)  # noqa: E731
    return LimbMotion(u(l), u(ld), u(ldd), u(s), u(wi), u(wid), u(vb), u(ab), u(a1), u(a2))
