"""Tests of DiagramBuilder / Diagram / simulate_diagram (parallel_robots.control.diagram; STYLE B8, B9.11).

The sampled-data reference for the mass-spring-damper is the exact zero-order-hold
discretisation (matrix exponential of the augmented system), independent of the framework.
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from parallel_robots.control.blocks import (
    Block,
    Constant,
    DiagramError,
    FunctionBlock,
    Gain,
    Integrator,
    PortSpec,
    Sum,
    WhiteNoise,
    ZeroOrderHold,
)
from parallel_robots.control.diagram import Diagram, DiagramBuilder, DiagramResult, simulate_diagram
from parallel_robots.exceptions import DimensionError, InvalidInputError

# Mass-spring-damper m ẍ + c ẋ + k x = F under a discrete PD F = Kp (r − x) − Kd ẋ.
M, C, K = 2.0, 0.5, 8.0            # kg, N·s/m, N/m
KP, KD, R = 60.0, 6.0, 0.1         # N/m, N·s/m, m
PERIOD = 1e-3                      # s


def _dynamics():
    return FunctionBlock(lambda u: {"a": (u["F"] - C * u["v"] - K * u["x"]) / M},
                         {"F": PortSpec((1,), "N"), "x": (1,), "v": (1,)}, {"a": (1,)})


def _pd(period=PERIOD):
    return FunctionBlock(lambda u: {"F": KP * (u["r"] - u["x"]) - KD * u["v"]},
                         {"r": (1,), "x": (1,), "v": (1,)}, {"F": PortSpec((1,), "N")}, period=period)


def _add_plant(b, prefix=""):
    b.add(prefix + "dyn", _dynamics())
    b.add(prefix + "vel", Integrator((1,)))
    b.add(prefix + "pos", Integrator((1,)))
    b.connect(prefix + "dyn.a", prefix + "vel.u")
    b.connect(prefix + "vel.y", prefix + "pos.u")
    b.connect(prefix + "pos.y", prefix + "dyn.x")
    b.connect(prefix + "vel.y", prefix + "dyn.v")


def _plant_diagram():
    b = DiagramBuilder()
    _add_plant(b)
    b.export_input("F", "dyn.F")
    b.export_output("x", "pos.y")
    b.export_output("v", "vel.y")
    return b.build()


def _closed_loop_flat(ctrl=None, r=R):
    b = DiagramBuilder()
    _add_plant(b)
    b.add("ref", Constant([r]))
    b.add("ctrl", ctrl or _pd())
    b.connect("ref.y", "ctrl.r")
    b.connect("pos.y", "ctrl.x")
    b.connect("vel.y", "ctrl.v")
    b.connect("ctrl.F", "dyn.F")
    return b.build()


def _closed_loop_nested():
    b = DiagramBuilder()
    b.add("plant", _plant_diagram())
    b.add("ref", Constant([R]))
    b.add("ctrl", _pd())
    b.connect("ref.y", "ctrl.r")
    b.connect("plant.x", "ctrl.x")
    b.connect("plant.v", "ctrl.v")
    b.connect("ctrl.F", "plant.F")
    return b.build()


def _sampled_data_reference(t_grid, dt):
    """Exact ZOH solution on the grid: F_k from the state at t_k, held over the period."""
    A = np.array([[0.0, 1.0], [-K / M, -C / M]])
    B = np.array([0.0, 1.0 / M])
    aug = np.zeros((3, 3))
    aug[:2, :2], aug[:2, 2] = A, B
    E = expm(aug * dt)  # one grid step with F constant
    m = round(PERIOD / dt)
    z, F = np.zeros(2), 0.0
    xs, Fs = [], []
    for n in range(len(t_grid)):
        if n % m == 0:
            F = KP * (R - z[0]) - KD * z[1]
        xs.append(z.copy())
        Fs.append(F)
        z = E[:2, :2] @ z + E[:2, 2] * F
    return np.array(xs), np.array(Fs)


# ---------------------------------------------------------------- build-time checks


def test_connect_checks_shapes_units_and_names():
    b = DiagramBuilder()
    b.add("src", Constant(np.zeros(5)))
    b.add("g", Gain(np.eye(6)))
    with pytest.raises(DimensionError, match=r"'src.y' \(shape \(5,\)\) to 'g.u' \(shape \(6,\)\)"):
        b.connect("src.y", "g.u")
    with pytest.raises(DiagramError, match="no block named 'nope'"):
        b.connect("nope.y", "g.u")
    with pytest.raises(DiagramError, match="has no output 'z'"):
        b.connect("src.z", "g.u")
    with pytest.raises(DiagramError, match="has no input 'y'"):
        b.connect("src.y", "src.y")
    with pytest.raises(DiagramError, match="block.port"):
        b.connect("src", "g.u")
    with pytest.raises(DiagramError, match="already added"):
        b.add("g", Gain(1.0))
    with pytest.raises(DiagramError, match="identifier"):
        b.add("a.b", Gain(1.0))
    b.add("n", Constant([1.0], units="N"))
    b.add("m", Integrator((1,), units="m"))
    b.add("i", Integrator((1,)))
    b.add("fm", FunctionBlock(lambda u: {"y": u["u"]}, {"u": PortSpec((1,), "m")}, {"y": (1,)}))
    with pytest.raises(DiagramError, match="units 'N'.*units 'm'"):
        b.connect("n.y", "fm.u")
    b.connect("m.y", "fm.u")  # same units
    b.connect("n.y", "i.u")   # no units on one side: not checked


def test_double_and_missing_connections():
    b = DiagramBuilder()
    b.add("c1", Constant(1.0))
    b.add("c2", Constant(2.0))
    b.add("s", Sum("++"))
    b.connect("c1.y", "s.u0")
    with pytest.raises(DiagramError, match=r"input 's.u0' is already connected to 'c1.y'"):
        b.connect("c2.y", "s.u0")
    with pytest.raises(DiagramError, match="already connected"):
        b.export_input("r", "s.u0")
    with pytest.raises(DiagramError, match=r"input 's.u1' is not connected"):
        b.build()
    b.export_input("r", "s.u1")
    d = b.build()
    assert list(d.inputs) == ["r"]
    with pytest.raises(DiagramError, match="already exported"):
        b.export_output("y", "s.y") or b.export_output("y", "c1.y")


def test_missing_connection_inside_nested_diagram_input():
    b = DiagramBuilder()
    b.add("plant", _plant_diagram())
    with pytest.raises(DiagramError, match=r"input 'plant.F' is not connected"):
        b.build()


def _loop(breaker):
    b = DiagramBuilder()
    b.add("c", Constant([1.0]))
    b.add("sum", Sum("+-", shape=(1,)))
    b.add("gain", Gain(0.5, shape=(1,)))
    b.connect("c.y", "sum.u0")
    b.connect("sum.y", "gain.u")
    if breaker is None:
        b.connect("gain.y", "sum.u1")
    else:
        b.add("brk", breaker)
        b.connect("gain.y", "brk.u")
        b.connect("brk.y", "sum.u1")
    return b.build()


def test_algebraic_loop_detection():
    with pytest.raises(DiagramError, match=r"algebraic loop.*sum\.y -> gain\.y -> sum\.y"):
        _loop(None)
    for brk in (ZeroOrderHold(0.01, (1,)), Integrator((1,)), ZeroOrderHold(0.01, (1,), delay=True)):
        d = _loop(brk)
        assert d.evaluation_order.index("sum") < d.evaluation_order.index("gain")
    b = DiagramBuilder()
    b.add("g", Gain(1.0, shape=(1,)))
    b.connect("g.y", "g.u")
    with pytest.raises(DiagramError, match=r"algebraic loop.*g\.y -> g\.y"):
        b.build()


def test_algebraic_loop_through_nested_diagram_and_feedthrough_pairs():
    inner = DiagramBuilder()
    inner.add("k", Gain(2.0, shape=(1,)))
    inner.add("i", Integrator((1,)))
    inner.export_input("u", "k.u")
    inner.export_input("w", "i.u")
    inner.export_output("y", "k.y")
    inner.export_output("z", "i.y")
    sub = inner.build()
    assert sub.direct_feedthrough == {("u", "y")}
    ok = DiagramBuilder()
    ok.add("sub", sub)
    ok.connect("sub.z", "sub.u")   # through the integrator: no loop
    ok.connect("sub.y", "sub.w")
    ok.build()
    bad = DiagramBuilder()
    bad.add("sub", sub)
    bad.add("c", Constant([0.0]))
    bad.connect("sub.y", "sub.u")
    bad.connect("c.y", "sub.w")
    with pytest.raises(DiagramError, match=r"algebraic loop.*sub\.k\.y"):
        bad.build()


def test_discrete_block_with_feedthrough_is_rejected():
    class Bad(Block):
        inputs = {"u": PortSpec((1,))}
        outputs = {"y": PortSpec((1,))}
        period = 0.1
        direct_feedthrough = True

    with pytest.raises(DiagramError, match="must not have direct feedthrough"):
        DiagramBuilder().add("bad", Bad())


def test_diagram_is_immutable_and_independent_of_builder():
    b = DiagramBuilder()
    b.add("c", Constant([1.0]))
    b.export_output("y", "c.y")
    d = b.build()
    b.add("c2", Constant([2.0]))
    assert list(d.children) == ["c"]
    with pytest.raises(AttributeError, match="immutable"):
        d.period = 0.1
    with pytest.raises(TypeError):
        Diagram()


def test_to_dot():
    dot = _closed_loop_nested().to_dot()
    assert dot.startswith('digraph "diagram" {')
    for text in ('"ctrl" -> "plant" [label="F -> F"]', '"plant" -> "ctrl" [label="x -> x"]', "T=0.001 s",
                 "style=rounded"):
        assert text in dot


def test_output_shape_checked_at_run_time():
    class Wrong(Block):
        outputs = {"F": PortSpec((6,))}

        def output(self, t, x, xd, u):
            return {"F": np.zeros(5)}

    b = DiagramBuilder()
    b.add("ctrl", Wrong())
    b.export_output("F", "ctrl.F")
    with pytest.raises(DimensionError, match=r"block 'ctrl' output 'F' must have shape \(6,\); got \(5,\)"):
        simulate_diagram(b.build(), 0.1, dt=0.1)
    b = DiagramBuilder()
    b.add("ctrl", FunctionBlock(lambda u: {"F": np.zeros(5)}, {}, {"F": (6,)}, period=0.1))
    with pytest.raises(DimensionError, match=r"block 'ctrl' output 'F' must have shape \(6,\); got \(5,\)"):
        simulate_diagram(b.build(), 0.1, dt=0.1)


def test_simulate_argument_validation():
    d = _closed_loop_flat()
    with pytest.raises(InvalidInputError, match="period 0.001 is not an integer multiple of dt=0.0003"):
        simulate_diagram(d, 0.003, dt=3e-4)
    with pytest.raises(InvalidInputError, match="t_final"):
        simulate_diagram(d, 0.0105, dt=1e-3)
    with pytest.raises(DiagramError, match="was not logged|no block named"):
        simulate_diagram(d, 0.01, dt=1e-3, log=("nope.y",))
    with pytest.raises(DiagramError, match="only outputs can be logged"):
        simulate_diagram(d, 0.01, dt=1e-3, log=("ctrl.r",))
    with pytest.raises(DimensionError, match="x0"):
        simulate_diagram(d, 0.01, dt=1e-3, x0=np.zeros(3))
    p = _plant_diagram()
    with pytest.raises(DiagramError, match=r"\['F'\] are not given"):
        simulate_diagram(p, 0.01, dt=1e-3)
    with pytest.raises(DiagramError, match="unknown diagram inputs"):
        simulate_diagram(p, 0.01, dt=1e-3, inputs={"F": [0.0], "G": 1.0})
    with pytest.raises(DimensionError, match=r"inputs\['F'\] must have shape \(1,\)"):
        simulate_diagram(p, 0.01, dt=1e-3, inputs={"F": [0.0, 1.0]})


# ---------------------------------------------------------------- simulation semantics


def _zoh_of_input(period, delay):
    b = DiagramBuilder()
    b.add("zoh", ZeroOrderHold(period, (1,), delay=delay, initial=[-5.0]))
    b.export_input("u", "zoh.u")
    b.export_output("y", "zoh.y")
    return b.build()


def test_zoh_holds_sample_values_exactly():
    T, dt = 0.1, 0.01
    m = round(T / dt)

    def f(t):
        return np.array([np.sin(3.0 * t)])

    res = simulate_diagram(_zoh_of_input(T, False), 1.0, dt=dt, inputs={"u": f})
    t, y = res.t, res["y"][:, 0]
    assert t.shape == (101,) and y.shape == (101,)
    k = np.arange(len(t)) // m                  # the sample holding on [kT, (k+1)T)
    np.testing.assert_array_equal(y, np.sin(3.0 * t[k * m]))
    np.testing.assert_allclose(y, np.sin(3.0 * k * T), rtol=0, atol=1e-15)
    assert len(np.unique(y[:m])) == 1 and y[m] != y[m - 1]
    delayed = simulate_diagram(_zoh_of_input(T, True), 1.0, dt=dt, inputs={"u": f})["y"][:, 0]
    np.testing.assert_array_equal(delayed[:m], -5.0)    # `initial` during the first period
    np.testing.assert_array_equal(delayed[m:], y[:-m])  # exactly one sample later


@settings(max_examples=25, deadline=None)
@given(m=st.integers(1, 6), delay=st.booleans(), n_periods=st.integers(1, 5))
def test_zoh_property_output_is_sample_at_floor(m, delay, n_periods):
    """y(t_n) = u(t_{m·floor(n/m)}) (minus one period with delay), for any period = m·dt."""
    dt = 0.01
    res = simulate_diagram(_zoh_of_input(m * dt, delay), n_periods * m * dt, dt=dt,
                           inputs={"u": lambda t: np.array([np.exp(t)])})
    n = np.arange(len(res.t))
    k = n // m - (1 if delay else 0)
    expect = np.where(k >= 0, np.exp(res.t[np.maximum(k, 0) * m]), -5.0)
    np.testing.assert_array_equal(res["y"][:, 0], expect)


def test_same_rate_discrete_updates_are_simultaneous():
    b = DiagramBuilder()
    b.add("z1", ZeroOrderHold(0.1, (1,)))
    b.add("z2", ZeroOrderHold(0.1, (1,)))
    b.connect("z1.y", "z2.u")
    b.export_input("u", "z1.u")
    b.export_output("y1", "z1.y")
    b.export_output("y2", "z2.y")
    res = simulate_diagram(b.build(), 1.0, dt=0.05, inputs={"u": lambda t: np.array([t])})
    np.testing.assert_array_equal(res["y2"][2:], res["y1"][:-2])  # z2 sees z1's previous held value


def test_integrator_of_constant_is_an_exact_ramp_and_double_integral_exact():
    b = DiagramBuilder()
    b.add("c", Constant([3.0, -1.0]))
    b.add("i1", Integrator((2,), x0=[1.0, 0.0]))
    b.add("i2", Integrator((2,)))
    b.connect("c.y", "i1.u")
    b.connect("i1.y", "i2.u")
    res = simulate_diagram(b.build(), 2.0, dt=0.1, log=("i1.y", "i2.y"))
    t = res.t[:, None]
    # RK4 is exact for polynomials of degree <= 4; only float rounding (~20 steps * eps) remains.
    np.testing.assert_allclose(res["i1.y"], [1.0, 0.0] + t * [3.0, -1.0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(res["i2.y"], t * [1.0, 0.0] + t**2 / 2 * [3.0, -1.0], rtol=0, atol=1e-13)


def test_mass_spring_damper_under_discrete_pd_matches_sampled_data_reference():
    dt = PERIOD / 2
    res = simulate_diagram(_closed_loop_flat(), 0.5, dt=dt, log=("pos.y", "vel.y", "ctrl.F"))
    z_ref, F_ref = _sampled_data_reference(res.t, dt)
    # RK4 local error ~ (ω dt)^5 with ω ≈ 6 rad/s, dt = 5e-4: far below 1e-10 m over 1000 steps.
    np.testing.assert_allclose(res["pos.y"][:, 0], z_ref[:, 0], rtol=0, atol=1e-10)
    np.testing.assert_allclose(res["vel.y"][:, 0], z_ref[:, 1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(res["ctrl.F"][:, 0], F_ref, rtol=0, atol=1e-8)
    # The controller output at t_k is computed from the plant sampled at t_k (no delay) ...
    x, v, F = res["pos.y"][::2, 0], res["vel.y"][::2, 0], res["ctrl.F"][::2, 0]
    np.testing.assert_array_equal(F, KP * (R - x) - KD * v)
    # ... and held over the period.
    np.testing.assert_array_equal(res["ctrl.F"][1::2, 0], F[: len(res.t[1::2])])
    # The closed loop settles to the static equilibrium x = Kp r / (k + Kp).
    # Decay rate (C + KD) / (2 M) = 1.6 /s, so after 10 s the transient is ~1e-7 of the step.
    long = simulate_diagram(_closed_loop_flat(), 10.0, dt=PERIOD, log=("pos.y",))
    assert abs(long["pos.y"][-1, 0] - KP * R / (K + KP)) < 1e-6


def test_mass_spring_damper_piecewise_solve_ivp_reference():
    """Independent check with scipy solve_ivp integrated sample period by sample period."""
    res = simulate_diagram(_closed_loop_flat(), 0.05, dt=PERIOD, log=("pos.y", "vel.y"))
    z = np.zeros(2)
    xs = [z[0]]
    for _ in range(len(res.t) - 1):
        F = KP * (R - z[0]) - KD * z[1]
        sol = solve_ivp(lambda t, s, F=F: [s[1], (F - C * s[1] - K * s[0]) / M], (0.0, PERIOD), z,
                        rtol=1e-12, atol=1e-14)
        z = sol.y[:, -1]
        xs.append(z[0])
    np.testing.assert_allclose(res["pos.y"][:, 0], xs, rtol=0, atol=1e-11)


def test_nested_diagram_gives_identical_results():
    flat = simulate_diagram(_closed_loop_flat(), 0.2, dt=PERIOD / 2, log=("pos.y", "ctrl.F"))
    nested_d = _closed_loop_nested()
    assert nested_d.leaf_paths == ("plant.dyn", "plant.vel", "plant.pos", "ref", "ctrl")
    nested = simulate_diagram(nested_d, 0.2, dt=PERIOD / 2, log=("plant.pos.y", "plant.x", "ctrl.F"))
    np.testing.assert_array_equal(nested["plant.pos.y"], flat["pos.y"])
    np.testing.assert_array_equal(nested["plant.x"], flat["pos.y"])
    np.testing.assert_array_equal(nested["ctrl.F"], flat["ctrl.F"])


def test_diagram_block_methods_direct_call():
    p = _plant_diagram()
    x = np.array([1.0, 2.0])  # state layout: vel then pos (leaf order)
    assert p.state_layout()["vel"][0] == slice(0, 1)
    np.testing.assert_allclose(p.derivative(0.0, x, [], {"F": [4.0]}), [(4.0 - C * 1.0 - K * 2.0) / M, 1.0])
    out = p.output(0.0, x, [], {"F": [0.0]})
    assert out["x"][0] == 2.0 and out["v"][0] == 1.0
    assert p.direct_feedthrough == frozenset()
    z = _zoh_of_input(0.1, True)
    xd = z.update(0.0, [], z.initial_discrete_state(), {"u": [2.0]})
    np.testing.assert_array_equal(xd, [-5.0, 2.0])  # held value, pending sample
    np.testing.assert_array_equal(z.output(0.0, [], xd, {"u": [0.0]})["y"], [-5.0])


def test_same_controller_instance_used_twice():
    ctrl = _pd()
    b = DiagramBuilder()
    for name, r in (("a_", 0.1), ("b_", -0.3)):
        _add_plant(b, name)
        b.add(name + "ref", Constant([r]))
        b.add(name + "ctrl", ctrl)
        b.connect(name + "ref.y", name + "ctrl.r")
        b.connect(name + "pos.y", name + "ctrl.x")
        b.connect(name + "vel.y", name + "ctrl.v")
        b.connect(name + "ctrl.F", name + "dyn.F")
    both = simulate_diagram(b.build(), 0.1, dt=PERIOD, log=("a_pos.y", "b_pos.y"))
    one_a = simulate_diagram(_closed_loop_flat(ctrl, 0.1), 0.1, dt=PERIOD, log=("pos.y",))
    one_b = simulate_diagram(_closed_loop_flat(ctrl, -0.3), 0.1, dt=PERIOD, log=("pos.y",))
    np.testing.assert_array_equal(both["a_pos.y"], one_a["pos.y"])
    np.testing.assert_array_equal(both["b_pos.y"], one_b["pos.y"])
    again = simulate_diagram(_closed_loop_flat(ctrl, 0.1), 0.1, dt=PERIOD, log=("pos.y",))
    np.testing.assert_array_equal(again["pos.y"], one_a["pos.y"])


def _noisy(seed):
    b = DiagramBuilder()
    b.add("noise", WhiteNoise(0.5, seed=seed, period=0.01, shape=(2,)))
    b.export_output("n", "noise.y")
    return b.build()


def test_noise_reproducible_and_seed_dependent():
    r1 = simulate_diagram(_noisy(3), 0.5, dt=0.005)["n"]
    r2 = simulate_diagram(_noisy(3), 0.5, dt=0.005)["n"]
    r3 = simulate_diagram(_noisy(4), 0.5, dt=0.005)["n"]
    np.testing.assert_array_equal(r1, r2)
    assert not np.allclose(r1, r3)
    np.testing.assert_array_equal(r1[1::2], r1[0::2][: len(r1[1::2])])  # held for 2 steps
    w = WhiteNoise(0.5, seed=3, period=0.01, shape=(2,))
    np.testing.assert_array_equal(r1[2 * 7], w.sample(7))


def test_result_is_frozen_and_save_round_trips(tmp_path):
    b = DiagramBuilder()
    b.add("c", Constant([[1.0, 2.0], [3.0, 4.0]]))
    b.add("i", Integrator((2, 2)))
    b.add("n", WhiteNoise(1.0, seed=1, period=0.1))
    b.connect("c.y", "i.u")
    b.export_output("noise", "n.y")
    res = simulate_diagram(b.build(), 1.0, dt=0.1, log=("i.y",))
    assert res["i.y"].shape == (11, 2, 2) and res["noise"].shape == (11,)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.t = np.zeros(3)
    with pytest.raises(ValueError):
        res["i.y"][0, 0, 0] = 1.0
    with pytest.raises(KeyError, match="was not logged"):
        res["c.y"]
    d = res.to_dict()
    assert list(d) == ["t", "noise", "i.y"]
    d["t"][0] = 99.0  # a copy
    assert res.t[0] == 0.0

    npz = tmp_path / "run.npz"
    npz.write_text("old")  # replaced atomically
    res.save_npz(npz)
    back = DiagramResult.load_npz(npz)
    np.testing.assert_array_equal(back.t, res.t)
    for k in res.keys():
        np.testing.assert_array_equal(back[k], res[k])

    csv = tmp_path / "run.csv"
    res.save_csv(csv)
    header = csv.read_text().splitlines()[0]
    assert header == 't,noise,"i.y[0,0]","i.y[0,1]","i.y[1,0]","i.y[1,1]"'
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(table[:, 0], res.t)
    np.testing.assert_array_equal(table[:, 1], res["noise"])
    np.testing.assert_array_equal(table[:, 2:].reshape(-1, 2, 2), res["i.y"])
    assert sorted(os.listdir(tmp_path)) == ["run.csv", "run.npz"]  # no temporary files left


def test_failed_save_leaves_no_partial_file(tmp_path):
    res = DiagramResult(np.arange(3.0), {"a": np.zeros(3)})
    with pytest.raises(OSError, match=r"cannot write .*x\.csv: No such file") as e:  # names the output
        res.save_csv(tmp_path / "missing_dir" / "x.csv")
    assert ".tmp" not in str(e.value)
    assert os.listdir(tmp_path) == []
    with pytest.raises(DimensionError, match="signal 'b'"):
        DiagramResult(np.arange(3.0), {"b": np.zeros(4)})
