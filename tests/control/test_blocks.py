"""Tests of the primitive blocks (parallel_robots.control.blocks; STYLE B8, B9.8)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from parallel_robots.control.blocks import (
    Block,
    Constant,
    DiagramError,
    FunctionBlock,
    Gain,
    Integrator,
    PortSpec,
    Quantizer,
    Saturation,
    Sum,
    WhiteNoise,
    ZeroOrderHold,
)
from parallel_robots.exceptions import DimensionError, InvalidInputError


def test_portspec_is_frozen_and_normalises_shape():
    p = PortSpec([6], units="N", frame="{A}")
    assert p.shape == (6,) and p.size == 6
    assert PortSpec(3).shape == (3,) and PortSpec(()).size == 1
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.shape = (5,)
    with pytest.raises(InvalidInputError, match="PortSpec.shape"):
        PortSpec((-1,))
    with pytest.raises(InvalidInputError, match="PortSpec.shape"):
        PortSpec("ab")


def test_blocks_are_immutable_and_parameters_read_only():
    g = Gain(np.eye(2))
    with pytest.raises(AttributeError, match="immutable"):
        g.K = np.zeros((2, 2))
    with pytest.raises(ValueError):
        g.K[0, 0] = 5.0
    with pytest.raises(TypeError):
        g.inputs["v"] = PortSpec((2,))
    K = np.eye(2)
    g2 = Gain(K)
    K[0, 0] = 7.0  # the block copied its parameter
    assert g2.K[0, 0] == 1.0


def test_constant_gain_sum_saturation_quantizer():
    assert Constant(3.0).outputs["y"].shape == ()
    np.testing.assert_array_equal(Constant([1, 2]).output(0, None, None, {})["y"], [1.0, 2.0])
    g = Gain([[1.0, 2.0], [0.0, -1.0], [3.0, 0.0]])
    assert g.inputs["u"].shape == (2,) and g.outputs["y"].shape == (3,)
    np.testing.assert_array_equal(g.output(0, None, None, {"u": np.array([1.0, 1.0])})["y"], [3.0, -1.0, 3.0])
    ge = Gain([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(ge.output(0, None, None, {"u": np.ones(3)})["y"], [1.0, 2.0, 3.0])
    assert Gain(2.0, shape=(4,)).inputs["u"].shape == (4,)
    with pytest.raises(DimensionError, match="does not broadcast"):
        Gain([1.0, 2.0], shape=(3,))
    s = Sum("+-+", shape=(2,))
    assert list(s.inputs) == ["u0", "u1", "u2"]
    np.testing.assert_array_equal(s.output(0, None, None, {"u0": [1, 1], "u1": [2, 0], "u2": [0, 5]})["y"], [-1, 6])
    with pytest.raises(InvalidInputError, match="signs"):
        Sum("+*")
    sat = Saturation([-1.0, 0.0], [1.0, 0.5])
    np.testing.assert_array_equal(sat.output(0, None, None, {"u": [-3.0, 3.0]})["y"], [-1.0, 0.5])
    with pytest.raises(InvalidInputError, match="lower must be <= upper"):
        Saturation(1.0, -1.0)
    q = Quantizer(0.25, shape=(3,))
    np.testing.assert_array_equal(q.output(0, None, None, {"u": [0.3, -0.4, 1.0]})["y"], [0.25, -0.5, 1.0])
    with pytest.raises(InvalidInputError, match="step must be > 0"):
        Quantizer(0.0)


def test_feedthrough_declarations():
    assert Gain(1.0).feedthrough_pairs() == {("u", "y")}
    assert Integrator((2,)).feedthrough_pairs() == frozenset()
    assert ZeroOrderHold(0.1, (2,)).feedthrough_pairs() == frozenset()
    fb = FunctionBlock(lambda u: {"y": u["a"], "z": u["b"]}, {"a": (1,), "b": (1,)}, {"y": (1,), "z": (1,)},
                       direct_feedthrough={("a", "y"), ("b", "z")})
    assert fb.feedthrough_pairs() == {("a", "y"), ("b", "z")}
    bad = FunctionBlock(lambda u: {"y": u["a"]}, {"a": (1,)}, {"y": (1,)}, direct_feedthrough={("q", "y")})
    with pytest.raises(DiagramError, match="not an \\(input, output\\) pair"):
        bad.feedthrough_pairs()


def test_integrator():
    it = Integrator((2, 2), x0=1.0)
    assert it.state_size == 4
    np.testing.assert_array_equal(it.initial_state(), np.ones(4))
    np.testing.assert_array_equal(it.output(0, np.arange(4.0), None, {})["y"], [[0.0, 1.0], [2.0, 3.0]])
    np.testing.assert_array_equal(it.derivative(0, np.zeros(4), None, {"u": np.eye(2)}), [1.0, 0.0, 0.0, 1.0])
    with pytest.raises(DimensionError, match="x0"):
        Integrator((2,), x0=[1.0, 2.0, 3.0])


def test_zoh_update_and_delay_state():
    z = ZeroOrderHold(0.1, (2,), initial=[9.0, 9.0])
    xd = z.initial_discrete_state()
    np.testing.assert_array_equal(z.output(0, None, xd, {})["y"], [9.0, 9.0])
    xd = z.update(0, None, xd, {"u": np.array([1.0, 2.0])})
    np.testing.assert_array_equal(z.output(0, None, xd, {})["y"], [1.0, 2.0])
    zd = ZeroOrderHold(0.1, (2,), delay=True)
    xd = zd.initial_discrete_state()
    xd = zd.update(0, None, xd, {"u": np.array([1.0, 2.0])})
    np.testing.assert_array_equal(zd.output(0, None, xd, {})["y"], [0.0, 0.0])  # one sample late
    xd = zd.update(0.1, None, xd, {"u": np.array([3.0, 4.0])})
    np.testing.assert_array_equal(zd.output(0, None, xd, {})["y"], [1.0, 2.0])
    with pytest.raises(InvalidInputError, match="period"):
        ZeroOrderHold(0.0)


def test_white_noise_is_a_pure_function_of_seed_and_index():
    w = WhiteNoise(2.0, seed=7, period=0.01, shape=(3,))
    np.testing.assert_array_equal(w.sample(5), WhiteNoise(2.0, seed=7, period=0.5, shape=(3,)).sample(5))
    assert not np.array_equal(w.sample(5), WhiteNoise(2.0, seed=8, period=0.01, shape=(3,)).sample(5))
    assert not np.array_equal(w.sample(5), w.sample(6))
    xd = w.initial_discrete_state()
    np.testing.assert_array_equal(w.output(0, None, xd, {})["y"], np.zeros(3))  # before the first sample
    xd = w.update(0, None, xd, {})
    np.testing.assert_array_equal(w.output(0, None, xd, {})["y"], w.sample(0))
    many = np.stack([w.sample(k) for k in range(2000)])
    assert abs(many.mean()) < 0.15 and abs(many.std() - 2.0) < 0.1  # 6000 draws: ~3 sigma bounds
    with pytest.raises(InvalidInputError, match="seed"):
        WhiteNoise(1.0, seed=-1, period=0.1)


def test_function_block_continuous_and_discrete():
    fb = FunctionBlock(lambda u: {"F": -2.0 * u["x"]}, {"x": (2,)}, {"F": PortSpec((2,), "N")})
    assert fb.period is None and fb.direct_feedthrough is True
    np.testing.assert_array_equal(fb.output(0, None, None, {"x": np.array([1.0, -1.0])})["F"], [-2.0, 2.0])
    fd = FunctionBlock(lambda u: {"F": -2.0 * u["x"]}, {"x": (2,)}, {"F": (2,)}, period=0.01,
                       initial_output={"F": [5.0, 5.0]})
    assert fd.feedthrough_pairs() == frozenset() and fd.discrete_state_size == 2
    xd = fd.initial_discrete_state()
    np.testing.assert_array_equal(fd.output(0, None, xd, {})["F"], [5.0, 5.0])
    xd = fd.update(0, None, xd, {"x": np.array([1.0, 2.0])})
    np.testing.assert_array_equal(fd.output(0, None, xd, {})["F"], [-2.0, -4.0])
    wrong = FunctionBlock(lambda u: {"F": np.zeros(5)}, {"x": (6,)}, {"F": (6,)}, period=0.01)
    with pytest.raises(DimensionError, match=r"output 'F' must have shape \(6,\); got \(5,\)"):
        wrong.update(0, None, wrong.initial_discrete_state(), {"x": np.zeros(6)})
    keys = FunctionBlock(lambda u: {"G": 1.0}, {}, {"F": ()}, period=0.01)
    with pytest.raises(InvalidInputError, match="keys"):
        keys.update(0, None, keys.initial_discrete_state(), {})
    with pytest.raises(InvalidInputError, match="callable"):
        FunctionBlock(3, {}, {})
    with pytest.raises(InvalidInputError, match="identifier"):
        FunctionBlock(lambda u: u, {"a.b": (1,)}, {})


def test_custom_block_subclass_with_class_attributes():
    class Doubler(Block):
        """Ports: u (1,), y (1,)."""

        inputs = {"u": PortSpec((1,))}
        outputs = {"y": PortSpec((1,))}
        direct_feedthrough = True

        def output(self, t, x, xd, u):
            return {"y": 2 * u["u"]}

    d = Doubler()
    assert d.feedthrough_pairs() == {("u", "y")}
    np.testing.assert_array_equal(d.derivative(0, np.zeros(0), np.zeros(0), {}), np.zeros(0))
    with pytest.raises(DiagramError, match="does not implement output"):
        Block().output(0, None, None, {})
