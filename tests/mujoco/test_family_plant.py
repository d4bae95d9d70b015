"""The MuJoCo plant in the protocol's closed loop (mechanism.mujoco_plant, issue 14; Taghirad §6.2 Fig. 15, §6.3c).

For the 6-RUS (SE(3), revolute cranks) and the Delta (R³, three crank arms with parallelograms), over 1 s of the
family's default periodic motion at 1 kHz:

(1) task-space IDC with MuJoCo as the plant tracks (the book's IDC claim: with an exact model the error dynamics
    ë + K_d ė + K_p e = 0 start at e = 0, so only the zero-order hold leaves an error);
(2) its trajectory and efforts agree with the compiled protocol plant (`run_closed_loop`, RKMK4).  Both integrators
    are fourth order at 0.25 ms (RKMK4 at 1 ms vs 0.5 ms differ by 4e-11 rad over 1 s, tests/mujoco/test_arch_mjcf.py);
    what separates the plants is the yield of MuJoCo's soft loop constraints (∝ timestep², 3e-9 m of loop gap here),
    which costs 4e-8 m / 1.4e-7 rad in the 6-RUS *open* loop over 1 s (test_arch_mjcf) and is corrected by the
    feedback in closed loop.  Tolerance 1e-7 m and rad (measured ≤ 1.3e-9) and 2e-5 of the peak effort (measured
    ≤ 1.1e-6: the twist differs by ≤ 3.4e-7 m/s, times K_d = 40 s⁻¹ in the IDC acceleration);
(3) open loop: the same τ sequence into both plants gives the same motion.  For the 6-RUS, spherical 3-RUS and
    3-RPR that is test_arch_mjcf.py::test_forward_motion_agrees_with_simulate (the same exporter and state maps the
    plant uses); the Delta's state map is this module's own, so its open loop is checked here.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from parallel_robots import architectures as arch  # noqa: E402
from parallel_robots import mechanism as mm  # noqa: E402
from parallel_robots.architectures.delta import delta_robot  # noqa: E402
from parallel_robots.dynamics.simulate import SimulationStatus  # noqa: E402
from parallel_robots.exceptions import InvalidInputError  # noqa: E402
from parallel_robots.mechanism import mujoco_plant as mp  # noqa: E402

_T, _DT = 1.0, 1e-3
_CACHE: dict = {}


def _case(name):
    """(mechanism, 1 s default motion, compiled-plant IDC run, MuJoCo-plant IDC run) per family."""
    if name not in _CACHE:
        mech = mm.as_mechanism(arch.rus_hexapod() if name == "6-RUS" else delta_robot())
        ref, chk = mm.periodic_motion(mech, duration=_T, period=_DT)
        assert chk.ok
        _CACHE[name] = (mech, ref, mm.run_closed_loop(mech, ref), mp.run_closed_loop_mujoco(mech, ref, substeps=4))
    return _CACHE[name]


def _angle(Ra, Rb):
    """Rotation angle (rad) of Ra Rbᵀ per sample (atan2 of sine and cosine: accurate when small)."""
    A = np.einsum("kij,klj->kil", Ra, Rb)
    s = 0.5 * np.linalg.norm(np.stack([A[:, 2, 1] - A[:, 1, 2], A[:, 0, 2] - A[:, 2, 0], A[:, 1, 0] - A[:, 0, 1]],
                                      axis=1), axis=1)
    return np.arctan2(s, 0.5 * (np.trace(A, axis1=1, axis2=2) - 1.0))


@pytest.fixture(params=["6-RUS", "Delta"])
def family(request):
    return request.param


def test_idc_on_the_mujoco_plant_tracks(family):
    mech, ref, _, res = _case(family)
    assert res.status == SimulationStatus.COMPLETED, res.message
    assert res.t.size == ref.t.size and res.metrics["plant"] == "mujoco"
    motion = np.abs(ref.p - ref.p[0]).max() + _angle(ref.R, ref.R[:1]).max()
    assert motion > 5e-3  # the reference does move (7 mm for the Delta in its 1 s ramp; 6-RUS more)
    # IDC (§6.3c): only the ZOH is left; measured 4.1e-6 m / 1.7e-5 rad (6-RUS), 4.7e-7 m (Delta)
    assert res.metrics["max_position"] < 1e-4 and res.metrics["max_orientation"] < 1e-4
    # the true error column is Sᵀ[p_d − p; log(R_d Rᵀ)] of MuJoCo's platform
    k = 700
    assert np.abs(res.error[k, :3] - (ref.p[k] - res.p[k])[list(mech.pose_space.indices)[:3]]).max() < 1e-15
    # MuJoCo's loops stay closed, its actuated joints are the IK of its platform, and the Delta's platform
    # keeps its orientation (the parallelograms; R³ pose space)
    assert res.metrics["max_loop_gap"] < 1e-8  # m; measured 3.1e-9 (6-RUS), 5.6e-10 (Delta)
    assert res.metrics["max_off_space"] < 1e-7  # rad; measured 0 (6-RUS: SE(3)), 2.4e-9 (Delta)
    q_ik = np.array([mech.joints_at(res.p[j], res.R[j])[0] for j in (0, 350, 999)])
    np.testing.assert_allclose(res.q[[0, 350, 999]], q_ik, rtol=0, atol=1e-7)


def test_trajectory_and_efforts_agree_with_the_compiled_plant(family):
    mech, ref, ours, theirs = _case(family)
    assert ours.status == theirs.status == SimulationStatus.COMPLETED
    dp = float(np.linalg.norm(theirs.p - ours.p, axis=1).max())
    dR = float(_angle(theirs.R, ours.R).max())
    dtau = float(np.abs(theirs.tau - ours.tau).max() / np.abs(ours.tau).max())
    # module docstring: measured 8.0e-10 m / 1.3e-9 rad / 1.1e-6 (6-RUS), 2.7e-10 m / 0 / 6.7e-7 (Delta)
    assert dp <= 1e-7 and dR <= 1e-7
    assert dtau <= 2e-5
    # the agreement is far finer than the tracking error itself (1e-6 .. 1e-5), so it is not the trivial one of two
    # runs that both sit on the reference (see also test_model_mismatch_shows_in_the_mujoco_plant)
    assert np.abs(ours.error).max() > 1e2 * max(dp, dR)


def test_model_mismatch_shows_in_the_mujoco_plant():
    """A controller model with 20 % platform mass error: the MuJoCo run departs from the exact-model one."""
    import dataclasses

    mech, ref, _, exact = _case("Delta")
    robot = mech.model
    light = dataclasses.replace(robot, inertia=dataclasses.replace(robot.inertia,
                                                                   platform_mass=0.8 * robot.inertia.platform_mass))
    res = mp.run_closed_loop_mujoco(mech, ref, model=light)
    comp = mm.run_closed_loop(mech, ref, model=light)
    assert res.status == comp.status == SimulationStatus.COMPLETED
    assert np.linalg.norm(res.p - exact.p, axis=1).max() > 1e-4  # the mismatch is seen (measured 9.8e-4 m) ...
    assert np.linalg.norm(res.p - comp.p, axis=1).max() <= 1e-7  # ... identically by both plants (2.6e-10 m)


def test_delta_open_loop_agrees_with_simulate():
    """1 s under the inverse-dynamics efforts of the Delta's motion, held per 1 ms: MuJoCo RK4 at 0.25 ms against
    mechanism.simulate (RKMK4 at 1 ms); the same bound as the other families' forward-motion test."""
    mech, ref, _, _ = _case("Delta")
    K = int(round(_T / _DT))
    tau = mm.inverse_dynamics_along(mech, ref)[:K]
    sim = mm.simulate(mech, _T, dt=_DT, tau=tau)
    mjs = mp.simulate_mujoco(mech, _T, dt=_DT, substeps=4, tau=tau)
    assert sim.completed and mjs.completed, (sim.message, mjs.message)
    assert np.linalg.norm(sim.p - sim.p[0], axis=1).max() > 5e-3  # it moves (7 mm)
    dp = float(np.linalg.norm(mjs.p - sim.p, axis=1).max())
    assert dp <= 1e-6  # m; measured 7.6e-10 (q: 4.4e-9 rad)
    np.testing.assert_allclose(mjs.q, sim.q, rtol=0, atol=1e-6)


def test_the_run_stops_with_a_named_status():
    mech, ref, _, _ = _case("Delta")
    short = mm.MotionReference(ref.t[:50], ref.p[:50], ref.R[:50], ref.V[:50], ref.A[:50])
    res = mp.run_closed_loop_mujoco(mech, short, loop_tolerance=1e-13)  # the soft loops yield ~1e-10 m per step
    assert res.status == SimulationStatus.LIMB_OPEN and res.message.startswith("MuJoCo's loop-closure gap reached")
    assert res.t.size < 50 and np.all(np.isfinite(res.tau))
    # a plant driven off its range by a constant torque: the crank range stops it (as the compiled plant)
    lim = mech.effort_limits[:, 1]
    sim = mp.simulate_mujoco(mech, 0.5, tau=0.5 * lim)
    comp = mm.simulate(mech, 0.5, tau=0.5 * lim)
    assert sim.status == comp.status == SimulationStatus.STROKE_LIMIT  # measured: both at t = 72 ms
    assert abs(sim.t.size - comp.t.size) <= 1


def test_bad_input_is_named(monkeypatch):
    mech, ref, _, _ = _case("Delta")
    with pytest.raises(InvalidInputError, match="controller must be one of"):
        mp.run_closed_loop_mujoco(mech, ref, controller="magic")
    with pytest.raises(InvalidInputError, match="integer multiple of dt"):
        mp.run_closed_loop_mujoco(mech, ref, dt=3e-4)
    with pytest.raises(InvalidInputError, match="substeps"):
        mp.run_closed_loop_mujoco(mech, ref, dt=2.5e-4, substeps=2)
    with pytest.raises(InvalidInputError, match="substeps must be an integer"):
        mp.run_closed_loop_mujoco(mech, ref, substeps=0)
    with pytest.raises(InvalidInputError, match="loop_tolerance"):
        mp.run_closed_loop_mujoco(mech, ref, loop_tolerance=-1.0)
    with pytest.raises(InvalidInputError, match="MotionReference"):
        mp.run_closed_loop_mujoco(mech, ref.p)
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco → ImportError
    with pytest.raises(mp.MujocoNotInstalledError, match=r"pip install -e \.\[mujoco\]"):
        mp.run_closed_loop_mujoco(mech, ref)


def test_cli_plant_option(tmp_path, capsys, monkeypatch):
    """`simulate ROBOT.toml --plant mujoco` selects this plant; a scenario file or a missing extra is a named error."""
    from pathlib import Path

    from parallel_robots.cli import main

    examples = Path(__file__).resolve().parents[2] / "examples"
    assert main(["simulate", str(examples / "scenario_payload_mismatch.toml"), "--plant", "mujoco",
                 "-o", str(tmp_path / "a")]) == 2
    assert "--plant mujoco" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "mujoco", None)
    assert main(["simulate", str(examples / "delta.toml"), "--plant", "mujoco", "--no-report",
                 "-o", str(tmp_path / "b")]) == 2
    assert "pip install -e .[mujoco]" in capsys.readouterr().err
    assert not (tmp_path / "b" / "summary.json").exists()


def test_noise_delay_and_start_follow_the_compiled_loop():
    """Same seed → the same sensor-noise draws; delay = one sample of latency; pose0/V0 start off the reference."""
    mech, ref, _, _ = _case("Delta")
    K = 300
    short = mm.MotionReference(ref.t[:K], ref.p[:K], ref.R[:K], ref.V[:K], ref.A[:K])
    kw = dict(noise={"position": 2e-5, "twist": 1e-3}, delay=True, seed=7, pose0=ref.p[0] + [1e-3, 0.0, -1e-3],
              V0=np.array([0.0, 0.01, 0.0]))
    ours, theirs = mm.run_closed_loop(mech, short, **kw), mp.run_closed_loop_mujoco(mech, short, **kw)
    assert ours.status == theirs.status == SimulationStatus.COMPLETED
    np.testing.assert_array_equal(theirs.tau[0], 0.0)  # the delayed loop applies τ = 0 over the first period
    np.testing.assert_allclose(theirs.p[0], ref.p[0] + [1e-3, 0.0, -1e-3], rtol=0, atol=1e-15)
    assert np.abs(theirs.error).max() > 5e-4  # the start offset is seen (1.1e-3 m) ...
    assert np.linalg.norm(theirs.p - ours.p, axis=1).max() <= 1e-7  # ... and the plants agree (3.2e-10 m)
    other = mp.run_closed_loop_mujoco(mech, short, **{**kw, "seed": 8})
    assert np.linalg.norm(other.p - ours.p, axis=1).max() > 1e-6  # another seed: another run (1.3e-5 m)
