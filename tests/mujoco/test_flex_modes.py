"""The exported flexible model against the linear model (issue 17: modal frequencies against MuJoCo's
``mjd_transitionFD`` of the exported flexible model, within 0.5 %).

The isolation hexapod of examples/isolation_hexapod.toml is exported with its ``[flexibility]`` table
(`mujoco_io.export_mjcf` ``flexibility``) at its home pose, with the implicit integrator at a 1e-4 s step and
the default loop constraints (solref (2·timestep, 1), solimp dmax 0.9999; the export docstring has the error
against these settings).  MuJoCo's centred finite-difference transition matrix A of one step is mapped to
continuous time, s = log λ / timestep.  Of its 48 eigenvalues (24 DOFs: 6 legs × 3 joints + the free
platform, minus 18 loop constraints), the platform's suspension modes are picked by their mode shape, not by
their frequency: an oscillatory eigenvalue (Im s > 0) whose eigenvector puts at least half of its kinetic
energy (½ wᵀ M w, MuJoCo's joint-space M) in the platform.  The 36 other eigenvalues are the loop
constraints' stabilisation poles (their eigenvectors open the loops: the anchor gap of the connect constraints
is as large as the anchors' motion, against < 1e-4 for the platform's modes).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from parallel_robots import mujoco_io as mio  # noqa: E402
from parallel_robots.dynamics import inverse_dynamics  # noqa: E402
from parallel_robots.exceptions import InvalidInputError  # noqa: E402
from parallel_robots.kinematics import inverse_kinematics  # noqa: E402
from parallel_robots.model import load_robot  # noqa: E402
from parallel_robots.spatial import rot_x, rot_y  # noqa: E402
from parallel_robots.vibration import StrutFlexibility, load_flexibility, modal_analysis  # noqa: E402

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "isolation_hexapod.toml"
DT = 1e-4


@pytest.fixture(scope="module")
def robot():
    return load_robot(EXAMPLE)


@pytest.fixture(scope="module")
def flex(robot):
    return load_flexibility(EXAMPLE, 6)  # k = 1e5 N/m, c = 20 N·s/m, k_s = 5e7 N/m


def _model(robot, flexibility, **kw):
    xml = mio.export_mjcf(robot, flexibility=flexibility, timestep=DT, integrator="implicit", visual=False, **kw)
    m = mujoco.MjModel.from_xml_string(xml)
    return m, mujoco.MjData(m)


def _suspension_modes(m, d, R):
    """(s, share, gap, x) of every eigenvalue of the FD transition matrix at qpos0 (module docstring); x (6, 48)
    the platform's part of each eigenvector as a pose deviation [δp; δθ in {A}] (ᴬR_B = R at qpos0)."""
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    A = np.zeros((2 * m.nv, 2 * m.nv))
    mujoco.mjd_transitionFD(m, d, 1e-6, True, A, None, None, None)
    lam, W = np.linalg.eig(A)
    s = np.log(lam.astype(complex)) / m.opt.timestep
    wq = W[:m.nv]  # the position (tangent) part of each eigenvector
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    fv = int(m.jnt_dofadr[m.joint("platform_free").id])
    P = np.zeros_like(M)
    P[fv:fv + 6, fv:fv + 6] = M[fv:fv + 6, fv:fv + 6]
    ke = np.einsum("ai,ab,bi->i", wq.conj(), M, wq).real
    share = np.einsum("ai,ab,bi->i", wq.conj(), P, wq).real / ke
    Jc = mio._connect_jacobians(m, d)  # rows: J(leg tip) − J(platform point), 3 per loop
    Jb = np.vstack([_site_jac(m, d, f"platform_b{i + 1}") for i in range(6)])
    gap = np.linalg.norm(Jc @ wq, axis=0) / np.linalg.norm(Jb @ wq, axis=0)
    x = np.vstack([wq[fv:fv + 3], R @ wq[fv + 3:fv + 6]])  # MuJoCo's free-joint rotation tangent is in {B}
    return s, share, gap, x


def _site_jac(m, d, name):
    J = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, J, None, m.site(name).id)
    return J


@pytest.mark.parametrize("case", ["file, home", "rigid sensor, tilted"])
def test_modes_against_modal_analysis(robot, flex, case):
    """Frequencies within 0.5 % (measured 9.6e-5), damping ratios within 0.2 % (measured 1.3e-4); at the tilted
    pose (distinct frequencies) the platform's mode shapes too."""
    if case == "file, home":  # the robot file's struts (k_s = 5e7 N/m, lumped) at the home pose
        f, pose = flex, (robot.home_position, robot.home_rotation)
    else:  # k_s = inf (exact) off the home pose: no repeated frequency
        f, pose = StrutFlexibility(flex.k, flex.c), (robot.home_position + [0.01, -0.005, 0.008],
                                                     rot_x(0.05) @ rot_y(-0.03))
    m, d = _model(robot, f, lump_series=case == "file, home", pose=pose)
    s, share, gap, x = _suspension_modes(m, d, pose[1])
    shaped = share >= 0.5
    platform = shaped & (s.imag > 0)
    assert platform.sum() == 6 and shaped.sum() == 12  # six suspension modes (pole pairs), and only six
    assert share[shaped].min() > 0.9 and share[~shaped].max() < 0.2  # well separated (0.97 against 0.08)
    assert gap[shaped].max() < 1e-3 and gap[~shaped].min() > 1.0  # the platform's modes keep the loops closed
    assert np.all(s[~shaped].real < -1e3)  # the rest: the loops' stabilisation poles, fast and decaying
    order = np.argsort(np.abs(s[platform]))
    sp = s[platform][order]
    ma = modal_analysis(robot, f, pose=pose)  # k_s = 5e7 N/m in series (the file's struts), or inf
    np.testing.assert_allclose(np.abs(sp) / (2 * np.pi), ma.frequencies, rtol=5e-3)
    np.testing.assert_allclose(np.abs(sp) / (2 * np.pi), ma.frequencies, rtol=3e-4)  # what is measured: 9.6e-5
    assert ma.damping_ratios.min() > 5e-3  # c > 0 damps every mode ...
    np.testing.assert_allclose(-sp.real / np.abs(sp), ma.damping_ratios, rtol=2e-3)  # ... as MuJoCo's
    if case != "file, home":  # MAC of each MuJoCo mode with the linear model's shapes: the identity (to 1e-6)
        xp, M = x[:, platform][:, order], ma.linear.M
        mac = np.abs(ma.shapes.T @ M @ xp) ** 2 / np.einsum("ai,ab,bi->i", xp.conj(), M, xp).real
        np.testing.assert_allclose(mac, np.eye(6), atol=1e-4)


def test_springs_hold_the_static_pose(robot, flex):
    """The slide joints carry k k_s/(k + k_s), c (k_s/(k + k_s))² and springref l + f₀/k: at qpos0 the springs hold
    the platform (the actuator forces of the static pose, with hard loops, are 0); without the preload they do not."""
    m, d = _model(robot, flex, lump_series=True)
    ik = inverse_kinematics(robot, robot.home_position, robot.home_rotation)
    f0 = inverse_dynamics(robot, robot.home_position, robot.home_rotation, np.zeros(6), np.zeros(6))
    r = 5e7 / (1e5 + 5e7)
    for i in range(6):
        j = m.joint(f"leg{i + 1}_slide")
        assert j.stiffness[0] == pytest.approx(1e5 * r, rel=1e-15)
        assert j.damping[0] == pytest.approx(20.0 * r**2, rel=1e-15)
        assert m.qpos_spring[j.qposadr[0]] == pytest.approx(ik.l[i] + f0[i] / (1e5 * r), rel=1e-15)
        assert m.actuator(f"leg{i + 1}_force").gear[0] == pytest.approx(r, rel=1e-15)
    mujoco.mj_resetData(m, d)
    held = mio.mujoco_inverse_leg_forces(m, d, qacc=np.zeros(m.nv))
    assert held.residual < 1e-9 and np.abs(held.tau).max() < 1e-9 * f0.max()  # N (f₀ = 38.3 N)
    m.qpos_spring[m.jnt_qposadr[m.joint("leg1_slide").id]] = ik.l[0]  # leg 1 without its preload
    unheld = mio.mujoco_inverse_leg_forces(m, d, qacc=np.zeros(m.nv))
    np.testing.assert_allclose(unheld.tau, np.eye(6)[0] * f0[0] / r, rtol=1e-9, atol=1e-9)
    # the lumped strut against the series one, in the linear model: same frequencies, ζ to (ωc/(k+k_s))² k_s/k
    series, lumped = modal_analysis(robot, flex), modal_analysis(robot, StrutFlexibility(1e5 * r, 20.0 * r**2))
    np.testing.assert_allclose(lumped.frequencies, series.frequencies, rtol=1e-12)
    np.testing.assert_allclose(lumped.damping_ratios, series.damping_ratios, rtol=3e-6)  # measured 9.0e-7


def test_series_stiffness_refused_without_lumping(robot, flex, tmp_path, capsys):
    """A finite k_s is a named error unless lumped (Python and CLI); the CLI takes the table from the file."""
    from parallel_robots.cli import main

    with pytest.raises(InvalidInputError, match=r"series_stiffness.*lump_series=True"):
        mio.export_mjcf(robot, flexibility=flex)
    with pytest.raises(InvalidInputError, match="robot has 6 actuators"):
        mio.export_mjcf(robot, flexibility=StrutFlexibility([1e5, 2e5]))
    assert main(["export", "mjcf", str(EXAMPLE)]) == 2
    assert "--lump-series" in capsys.readouterr().err
    out = tmp_path / "flex.xml"
    assert main(["export", "mjcf", str(EXAMPLE), "--lump-series", "-o", str(out)]) == 0
    assert "flexible struts" in capsys.readouterr().out
    assert mujoco.MjModel.from_xml_path(str(out)).joint("leg1_slide").stiffness[0] > 0
    assert main(["export", "mjcf", str(EXAMPLE), "--rigid"]) == 0
    assert 'stiffness="' not in capsys.readouterr().out
    family = tmp_path / "rpr.toml"  # a family whose MJCF writer has no flexible joints
    family.write_text((EXAMPLE.parent / "planar_3rpr.toml").read_text() + "\n[flexibility]\nstiffness = 1.0e5\n")
    assert main(["export", "mjcf", str(family)]) == 2
    assert "--rigid" in capsys.readouterr().err
    assert main(["export", "mjcf", str(family), "--rigid"]) == 0
