"""Blocks with named ports: the elements of a control block diagram (Taghirad §6.2; STYLE B8).

A `Block` declares its ports (`PortSpec`: shape, units, frame) and provides *pure* methods in
python-control order ``(t, x, xd, u)``:

* ``output(t, x, xd, u) -> dict``: the output ports as a function of time, the continuous state
  ``x``, the discrete state ``xd`` and the inputs ``u`` (a dict, port name → array).  ``u`` holds
  only the inputs the block declares as *direct feedthrough* (all of them when
  ``direct_feedthrough is True``, none when it is ``False``).
* ``derivative(t, x, xd, u) -> array``: dx/dt of the continuous state, shape ``(state_size,)``.
* ``update(t, x, xd, u) -> array``: the new discrete state at a sample instant of a block with
  ``period`` set, shape ``(discrete_state_size,)``.
* ``initial_state()``, ``initial_discrete_state()``.

Blocks hold no mutable state (assigning an attribute raises): every state lives in the
simulation's state vectors (Drake's Context), so one block instance can appear several times in a
diagram, in parallel runs and in sweeps.  The timing semantics are those of
`parallel_robots.control.diagram` (see its module docstring).

Primitive blocks: `Constant`, `Gain`, `Sum`, `Saturation`, `Quantizer`, `Integrator`,
`ZeroOrderHold`, `WhiteNoise`, `FunctionBlock`.  Errors: `DiagramError` (topology, naming);
`parallel_robots.exceptions.DimensionError` (shapes).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from ..exceptions import DimensionError, InvalidInputError

__all__ = [
    "DiagramError",
    "PortSpec",
    "Block",
    "Constant",
    "Gain",
    "Sum",
    "Saturation",
    "Quantizer",
    "Integrator",
    "ZeroOrderHold",
    "WhiteNoise",
    "FunctionBlock",
]


class DiagramError(InvalidInputError):
    """A block diagram is ill-formed: unknown name, double or missing connection, algebraic loop."""


def _as_shape(shape, name: str) -> tuple[int, ...]:
    if isinstance(shape, (int, np.integer)):
        shape = (int(shape),)
    try:
        if isinstance(shape, str):
            raise TypeError
        out = tuple(int(s) for s in shape)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a tuple of non-negative ints; got {shape!r}") from None
    if any(s < 0 for s in out) or any(int(s) != s for s in shape):
        raise InvalidInputError(f"{name} must be a tuple of non-negative ints; got {shape!r}")
    return out


def _frozen_array(value, name: str) -> np.ndarray:
    try:
        arr = np.array(value, dtype=np.float64)  # copy: the caller's array may change later
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be numeric (array_like of floats); got {type(value).__name__}: {exc}") \
            from None
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be finite; got {value!r}")
    arr.setflags(write=False)
    return arr


def _broadcasts_to(shape: tuple[int, ...], *shapes: tuple[int, ...]) -> bool:
    """True if arrays of ``shapes`` broadcast to exactly ``shape``."""
    try:
        return np.broadcast_shapes(shape, *shapes) == shape
    except ValueError:
        return False


def _positive_period(period, name: str = "period") -> float:
    try:
        p = float(period)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be a positive number of seconds; got {period!r}") from None
    if not (math.isfinite(p) and p > 0.0):
        raise InvalidInputError(f"{name} must be a positive number of seconds; got {period!r}")
    return p


@dataclass(frozen=True, slots=True)
class PortSpec:
    """Description of one block port: array shape, units, frame.

    Parameters
    ----------
    shape : tuple of int
        Shape of the signal carried by the port (``()`` for a scalar).
    units : str, optional
        Units, e.g. ``"N"`` or ``"m/s"``; checked at connect time when both ends give one.
    frame : str, optional
        Frame the signal is expressed in, e.g. ``"{A}"``; checked like ``units``.
    description : str, optional
        Free text.

    References
    ----------
    STYLE B8 (ports carry shape, units and frame); Taghirad §6.2 (controller topologies).
    """

    shape: tuple[int, ...]
    units: str = ""
    frame: str = ""
    description: str = ""

    def __post_init__(self):
        object.__setattr__(self, "shape", _as_shape(self.shape, "PortSpec.shape"))
        for field in ("units", "frame", "description"):
            if not isinstance(getattr(self, field), str):
                raise InvalidInputError(f"PortSpec.{field} must be a str; got {getattr(self, field)!r}")

    @property
    def size(self) -> int:
        """Number of scalars in the signal (``prod(shape)``)."""
        return math.prod(self.shape)


def _as_ports(ports, name: str) -> Mapping[str, PortSpec]:
    """Normalise ``{name: PortSpec | shape}`` into a read-only mapping of `PortSpec`."""
    if not isinstance(ports, Mapping):
        raise InvalidInputError(f"{name} must be a dict of port name -> PortSpec; got {type(ports).__name__}")
    out = {}
    for key, spec in ports.items():
        if not (isinstance(key, str) and key.isidentifier()):
            raise InvalidInputError(f"{name}: port name {key!r} must be a Python identifier (no dots)")
        out[key] = spec if isinstance(spec, PortSpec) else PortSpec(_as_shape(spec, f"{name}[{key!r}]"))
    return MappingProxyType(out)


class Block:
    """Base class of every block: named ports and pure output/derivative/update methods.

    Subclasses set the port and state declarations in ``__init__`` through `Block._declare`
    (or as class attributes) and override the methods they need.  Instances are immutable:
    assigning an attribute after construction raises ``AttributeError``.

    Ports
    -----
    Declared by each subclass in ``inputs`` and ``outputs`` (``dict[str, PortSpec]``).

    State
    -----
    ``state_size`` continuous states (integrated by the simulator) and ``discrete_state_size``
    discrete states (replaced by ``update`` every ``period`` seconds).

    Parameters
    ----------
    None; see the subclasses.

    Notes
    -----
    ``direct_feedthrough`` is ``True`` (every output may depend on every input at the same
    instant), ``False`` (no output depends on any input: the outputs are functions of
    ``t, x, xd`` only), or a set of ``(input, output)`` pairs.  It drives algebraic-loop detection
    and evaluation order, and ``output`` receives only the feedthrough inputs in ``u``.

    A block with ``period`` set is *discrete*: its outputs must depend on ``(t, x, xd)`` only
    (``direct_feedthrough`` false), which makes them piecewise constant between its samples
    (zero-order hold).

    References
    ----------
    STYLE B8 (Block protocol, no mutable state); Taghirad §6.2 (controller topologies).
    """

    inputs: Mapping[str, PortSpec] = MappingProxyType({})
    outputs: Mapping[str, PortSpec] = MappingProxyType({})
    state_size: int = 0
    discrete_state_size: int = 0
    period: float | None = None
    direct_feedthrough: bool | frozenset = False

    def __setattr__(self, name, value):
        raise AttributeError(f"{type(self).__name__} is immutable (cannot set {name!r}); build a new block instead")

    def __delattr__(self, name):
        raise AttributeError(f"{type(self).__name__} is immutable (cannot delete {name!r})")

    def _declare(self, *, inputs=None, outputs=None, state_size=0, discrete_state_size=0, period=None,
                 direct_feedthrough=False, **params):
        """Set the declarations (and read-only parameters) once, from a subclass ``__init__``."""
        set_ = object.__setattr__
        set_(self, "inputs", _as_ports(inputs or {}, "inputs"))
        set_(self, "outputs", _as_ports(outputs or {}, "outputs"))
        set_(self, "state_size", int(state_size))
        set_(self, "discrete_state_size", int(discrete_state_size))
        set_(self, "period", None if period is None else _positive_period(period))
        if not isinstance(direct_feedthrough, bool):
            direct_feedthrough = frozenset(tuple(p) for p in direct_feedthrough)
        set_(self, "direct_feedthrough", direct_feedthrough)
        for key, value in params.items():
            set_(self, key, value)

    def feedthrough_pairs(self) -> frozenset[tuple[str, str]]:
        """The ``(input, output)`` pairs with direct feedthrough, validated against the ports."""
        ft = self.direct_feedthrough
        if ft is True:
            return frozenset((i, o) for i in self.inputs for o in self.outputs)
        if ft is False or ft is None:
            return frozenset()
        pairs = frozenset(tuple(p) for p in ft)
        for pair in pairs:
            if len(pair) != 2 or pair[0] not in self.inputs or pair[1] not in self.outputs:
                raise DiagramError(f"{type(self).__name__}.direct_feedthrough: {pair!r} is not an (input, output) "
                                   f"pair of its ports (inputs {list(self.inputs)}, outputs {list(self.outputs)})")
        return pairs

    def output(self, t, x, xd, u) -> dict:
        """Output ports at time ``t`` (pure); see the class Notes for what ``u`` holds."""
        raise DiagramError(f"block {type(self).__name__} defines outputs but does not implement output()")

    def derivative(self, t, x, xd, u) -> np.ndarray:
        """Time derivative of the continuous state, shape ``(state_size,)`` (pure)."""
        if self.state_size == 0:
            return np.zeros(0)
        raise DiagramError(f"block {type(self).__name__} has continuous state but does not implement derivative()")

    def update(self, t, x, xd, u) -> np.ndarray:
        """New discrete state at a sample instant, shape ``(discrete_state_size,)`` (pure)."""
        if self.discrete_state_size == 0:
            return np.zeros(0)
        raise DiagramError(f"block {type(self).__name__} has discrete state but does not implement update()")

    def initial_state(self) -> np.ndarray:
        """Default initial continuous state (zeros unless the block says otherwise)."""
        return np.zeros(self.state_size)

    def initial_discrete_state(self) -> np.ndarray:
        """Default initial discrete state (zeros unless the block says otherwise)."""
        return np.zeros(self.discrete_state_size)

    def __repr__(self):
        return (f"{type(self).__name__}(inputs={dict(self.inputs)}, outputs={dict(self.outputs)}, "
                f"state_size={self.state_size}, discrete_state_size={self.discrete_state_size}, period={self.period})")


class Constant(Block):
    """Constant signal source.

    Ports
    -----
    y : output, shape ``value.shape``.

    Parameters
    ----------
    value : array_like
        The constant (copied, read-only).
    units : str, optional
        Units of ``y``.

    References
    ----------
    STYLE B8; Taghirad §6.2 (controller topologies: set points).

    Examples
    --------
    >>> Constant([1.0, 2.0]).output(0.0, None, None, {})["y"]
    array([1., 2.])
    """

    def __init__(self, value, *, units: str = ""):
        v = _frozen_array(value, "value")
        self._declare(outputs={"y": PortSpec(v.shape, units)}, value=v)

    def output(self, t, x, xd, u):
        return {"y": self.value}


class Gain(Block):
    """Matrix or element-wise gain ``y = K u``.

    Ports
    -----
    u : input, shape ``(n,)`` for a matrix ``K`` of shape (m, n), else ``shape``.
    y : output, shape ``(m,)`` for a matrix ``K``, else ``shape``.

    Parameters
    ----------
    K : array_like
        A 2-D array (matrix product ``K @ u``), or a scalar / array multiplied element-wise.
    shape : tuple of int, optional
        Port shape for an element-wise ``K``; defaults to ``K.shape``.

    References
    ----------
    STYLE B8; Taghirad §6.2 (controller topologies).

    Examples
    --------
    >>> Gain([[1.0, 2.0]]).output(0.0, None, None, {"u": [3.0, 4.0]})["y"]
    array([11.])
    """

    def __init__(self, K, *, shape=None):
        k = _frozen_array(K, "K")
        if k.ndim == 2 and shape is None:
            ins, outs, matrix = (k.shape[1],), (k.shape[0],), True
        else:
            s = k.shape if shape is None else _as_shape(shape, "shape")
            if not _broadcasts_to(s, k.shape):
                raise DimensionError(f"K of shape {k.shape} does not broadcast to the port shape {s}")
            ins = outs = s
            matrix = False
        self._declare(inputs={"u": ins}, outputs={"y": outs}, direct_feedthrough=True, K=k, _matrix=matrix)

    def output(self, t, x, xd, u):
        v = np.asarray(u["u"], dtype=np.float64)
        return {"y": self.K @ v if self._matrix else self.K * v}


class Sum(Block):
    """Signed sum ``y = Σ_i sign_i u_i`` (e.g. an error ``r - y`` with ``signs="+-"``).

    Ports
    -----
    u0, u1, ... : inputs, one per character of ``signs``, each of shape ``shape``.
    y : output, shape ``shape``.

    Parameters
    ----------
    signs : str, optional
        One ``+`` or ``-`` per input.
    shape : tuple of int, optional
        Shape of every port (default scalar ``()``).
    units : str, optional
        Units of every port.

    References
    ----------
    STYLE B8; Taghirad §6.2 (controller topologies: the error junction).

    Examples
    --------
    >>> Sum("+-").output(0.0, None, None, {"u0": 5.0, "u1": 2.0})["y"]
    array(3.)
    """

    def __init__(self, signs: str = "+-", *, shape=(), units: str = ""):
        if not isinstance(signs, str) or not signs or set(signs) - {"+", "-"}:
            raise InvalidInputError(f"signs must be a non-empty string of '+' and '-'; got {signs!r}")
        s = _as_shape(shape, "shape")
        self._declare(inputs={f"u{i}": PortSpec(s, units) for i in range(len(signs))},
                      outputs={"y": PortSpec(s, units)}, direct_feedthrough=True,
                      signs=signs)

    def output(self, t, x, xd, u):
        y = np.zeros(self.outputs["y"].shape)
        for i, sg in enumerate(self.signs):
            v = np.asarray(u[f"u{i}"], dtype=np.float64)
            y = y + v if sg == "+" else y - v
        return {"y": np.asarray(y)}


class Saturation(Block):
    """Element-wise clipping ``y = clip(u, lower, upper)``.

    Ports
    -----
    u : input, shape ``shape``.
    y : output, shape ``shape``.

    Parameters
    ----------
    lower, upper : array_like
        Bounds (broadcast to ``shape``); ``lower <= upper`` is required.
    shape : tuple of int, optional
        Port shape; defaults to the broadcast shape of the bounds.

    References
    ----------
    STYLE B8; Taghirad §6.2 (controller topologies: actuator limits).

    Examples
    --------
    >>> Saturation(-1.0, 1.0, shape=(3,)).output(0.0, None, None, {"u": [-2.0, 0.5, 3.0]})["y"]
    array([-1. ,  0.5,  1. ])
    """

    def __init__(self, lower, upper, *, shape=None):
        lo, hi = _frozen_array(lower, "lower"), _frozen_array(upper, "upper")
        try:
            both = np.broadcast_shapes(lo.shape, hi.shape)
        except ValueError:
            raise DimensionError(f"lower {lo.shape} and upper {hi.shape} do not broadcast together") from None
        s = both if shape is None else _as_shape(shape, "shape")
        if not _broadcasts_to(s, lo.shape, hi.shape):
            raise DimensionError(f"lower {lo.shape} / upper {hi.shape} do not broadcast to the port shape {s}")
        if np.any(lo > hi):
            raise InvalidInputError(f"lower must be <= upper; got lower={lower!r}, upper={upper!r}")
        self._declare(inputs={"u": s}, outputs={"y": s}, direct_feedthrough=True, lower=lo, upper=hi)

    def output(self, t, x, xd, u):
        return {"y": np.clip(np.asarray(u["u"], dtype=np.float64), self.lower, self.upper)}


class Quantizer(Block):
    """Uniform quantizer ``y = step · round(u / step)`` (an encoder's resolution).

    Ports
    -----
    u : input, shape ``shape``.
    y : output, shape ``shape``.

    Parameters
    ----------
    step : float or array_like
        Quantization step (> 0), broadcast to ``shape``.
    shape : tuple of int, optional
        Port shape; defaults to ``step``'s shape.

    Notes
    -----
    Ties round to even (``numpy.round``).

    References
    ----------
    STYLE B8; Taghirad §6.2 (controller topologies: sensors).

    Examples
    --------
    >>> Quantizer(0.5, shape=(2,)).output(0.0, None, None, {"u": [0.7, -1.3]})["y"]
    array([ 0.5, -1.5])
    """

    def __init__(self, step, *, shape=None):
        q = _frozen_array(step, "step")
        if np.any(q <= 0):
            raise InvalidInputError(f"step must be > 0; got {step!r}")
        s = q.shape if shape is None else _as_shape(shape, "shape")
        if not _broadcasts_to(s, q.shape):
            raise DimensionError(f"step of shape {q.shape} does not broadcast to the port shape {s}")
        self._declare(inputs={"u": s}, outputs={"y": s}, direct_feedthrough=True, step=q)

    def output(self, t, x, xd, u):
        return {"y": self.step * np.round(np.asarray(u["u"], dtype=np.float64) / self.step)}


class Integrator(Block):
    """Continuous integrator ``dx/dt = u``, ``y = x``.

    Ports
    -----
    u : input, shape ``shape``.
    y : output, shape ``shape`` (the state; no direct feedthrough).

    State
    -----
    ``prod(shape)`` continuous states (``y`` flattened, C order).

    Parameters
    ----------
    shape : tuple of int, optional
        Signal shape (default scalar).
    x0 : array_like, optional
        Initial value, broadcast to ``shape`` (default zeros).
    units : str, optional
        Units of ``y`` (``u`` is in units per second; not checked).

    References
    ----------
    STYLE B8 (state kept in the simulation, not the block); Taghirad §6.2 (controller topologies).

    Examples
    --------
    >>> Integrator((2,), x0=[1.0, 2.0]).initial_state()
    array([1., 2.])
    """

    def __init__(self, shape=(), *, x0=None, units: str = ""):
        s = _as_shape(shape, "shape")
        init = np.zeros(s) if x0 is None else _frozen_array(x0, "x0")
        try:
            init = np.broadcast_to(init, s).reshape(-1).copy()
        except ValueError:
            raise DimensionError(f"x0 of shape {np.shape(init)} does not broadcast to shape {s}") from None
        init.setflags(write=False)
        self._declare(inputs={"u": s}, outputs={"y": PortSpec(s, units)}, state_size=math.prod(s), x0=init)

    def output(self, t, x, xd, u):
        return {"y": np.reshape(x, self.outputs["y"].shape)}

    def derivative(self, t, x, xd, u):
        return np.reshape(np.asarray(u["u"], dtype=np.float64), -1)

    def initial_state(self):
        return self.x0.copy()


class ZeroOrderHold(Block):
    """Sampler with zero-order hold; optionally a one-sample delay.

    At each sample instant ``t_k = k·period`` the input is sampled.  With ``delay=False`` the
    output is ``u(t_k)`` on ``[t_k, t_k+1)``; with ``delay=True`` it is ``u(t_{k-1})`` (one full
    sample of latency; ``initial`` on ``[t_0, t_1)``).

    Ports
    -----
    u : input, shape ``shape`` (sampled at ``t_k``).
    y : output, shape ``shape`` (held between samples; no direct feedthrough).

    State
    -----
    Discrete: the held output (and, with ``delay``, the pending sample).

    Parameters
    ----------
    period : float
        Sample period in s.
    shape : tuple of int, optional
        Signal shape (default scalar).
    delay : bool, optional
        Output the previous sample instead of the current one.
    initial : array_like, optional
        Output before the first sample (and during the first period when ``delay``); zeros.
    units : str, optional
        Units of both ports.

    References
    ----------
    STYLE B8 (explicit sampling semantics); Taghirad §6.2 (controller topologies).
    """

    def __init__(self, period, shape=(), *, delay: bool = False, initial=None, units: str = ""):
        s = _as_shape(shape, "shape")
        n = math.prod(s)
        init = np.zeros(n) if initial is None else _frozen_array(initial, "initial")
        try:
            init = np.broadcast_to(init.reshape(s) if init.size == n else init, s).reshape(-1).copy()
        except ValueError:
            raise DimensionError(f"initial of shape {np.shape(initial)} does not broadcast to shape {s}") from None
        init.setflags(write=False)
        self._declare(inputs={"u": PortSpec(s, units)}, outputs={"y": PortSpec(s, units)}, period=period,
                      discrete_state_size=2 * n if delay else n, delay=bool(delay), initial=init, _n=n)

    def output(self, t, x, xd, u):
        return {"y": np.reshape(xd[: self._n], self.outputs["y"].shape)}

    def update(self, t, x, xd, u):
        sample = np.reshape(np.asarray(u["u"], dtype=np.float64), -1)
        if self.delay:
            return np.concatenate([xd[self._n:], sample])
        return sample.copy()

    def initial_discrete_state(self):
        return np.tile(self.initial, 2 if self.delay else 1)


class WhiteNoise(Block):
    """Reproducible discrete-time Gaussian white noise, held between samples.

    Sample ``k`` (held on ``[k·period, (k+1)·period)``) is ``std * N_k`` with ``N_k`` drawn from
    ``numpy.random.default_rng(SeedSequence([seed, k]))``: a pure function of ``(seed, k)``, so
    reruns reproduce and the block holds no generator.  The discrete state is the sample index.

    Ports
    -----
    y : output, shape ``shape`` (zeros before the first sample).

    State
    -----
    Discrete: one entry, the index ``k`` of the current sample (−1 before the first).

    Parameters
    ----------
    std : float or array_like
        Standard deviation (>= 0), broadcast to ``shape``.
    seed : int
        Non-negative seed.
    period : float
        Sample period in s.
    shape : tuple of int, optional
        Signal shape; defaults to ``std``'s shape.
    units : str, optional
        Units of ``y``.

    References
    ----------
    STYLE B8 (no hidden state; seeded reproducibility, B9); Taghirad §6.2 (controller topologies:
    measurement noise).
    """

    def __init__(self, std, seed: int, period, *, shape=None, units: str = ""):
        sd = _frozen_array(std, "std")
        if np.any(sd < 0):
            raise InvalidInputError(f"std must be >= 0; got {std!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise InvalidInputError(f"seed must be a non-negative int; got {seed!r}")
        s = sd.shape if shape is None else _as_shape(shape, "shape")
        if not _broadcasts_to(s, sd.shape):
            raise DimensionError(f"std of shape {sd.shape} does not broadcast to the port shape {s}")
        self._declare(outputs={"y": PortSpec(s, units)}, period=period, discrete_state_size=1, std=sd,
                      seed=int(seed))

    def sample(self, k: int) -> np.ndarray:
        """Noise sample ``k`` (pure function of ``seed`` and ``k``)."""
        rng = np.random.default_rng(np.random.SeedSequence([self.seed, int(k)]))
        return self.std * rng.standard_normal(self.outputs["y"].shape)

    def output(self, t, x, xd, u):
        k = int(round(xd[0]))
        return {"y": self.sample(k) if k >= 0 else np.zeros(self.outputs["y"].shape)}

    def update(self, t, x, xd, u):
        return np.array([xd[0] + 1.0])

    def initial_discrete_state(self):
        return np.array([-1.0])


class FunctionBlock(Block):
    """Block wrapping a pure function ``fn(u: dict) -> dict`` of its inputs.

    With ``period=None`` the block is memoryless with direct feedthrough: ``y = fn(u)`` at every
    instant.  With a ``period`` it is a sampled (discrete) block: at each sample instant ``t_k`` it
    computes ``fn(u(t_k))`` and holds the result on ``[t_k, t_k+1)`` (zero-order hold; the held
    outputs are its discrete state), e.g. a digital controller.

    Ports
    -----
    As given by ``inputs`` and ``outputs``.

    State
    -----
    Discrete (only with ``period``): the held outputs, flattened and concatenated in the order of
    ``outputs``.

    Parameters
    ----------
    fn : callable
        Pure function taking a dict of input arrays and returning a dict of output arrays
        (exactly the declared output names and shapes).
    inputs, outputs : dict
        Port name → `PortSpec` (or a shape tuple).
    period : float, optional
        Sample period in s; ``None`` for a continuous-time memoryless block.
    direct_feedthrough : bool or set of (str, str), optional
        For ``period=None`` only (default ``True``): which inputs ``fn`` uses for which outputs.
    initial_output : dict, optional
        With ``period``: held outputs before the first sample (default zeros).

    References
    ----------
    STYLE B8 (python-control's nonlinear I/O system, kept pure); Taghirad §6.2 (controller topologies).

    Examples
    --------
    >>> pd = FunctionBlock(lambda u: {"F": -2.0 * u["x"]}, {"x": (1,)}, {"F": (1,)})
    >>> pd.output(0.0, None, None, {"x": np.array([0.5])})["F"]
    array([-1.])
    """

    def __init__(self, fn: Callable, inputs, outputs, period=None, *, direct_feedthrough=True,
                 initial_output=None):
        if not callable(fn):
            raise InvalidInputError(f"fn must be callable; got {type(fn).__name__}")
        outs = _as_ports(outputs, "outputs")
        slices, off = {}, 0
        for name, spec in outs.items():
            slices[name] = slice(off, off + spec.size)
            off += spec.size
        init = np.zeros(off)
        if period is not None:
            direct_feedthrough = False
            for name, value in (initial_output or {}).items():
                if name not in outs:
                    raise InvalidInputError(f"initial_output: {name!r} is not an output (outputs: {list(outs)})")
                v = _frozen_array(value, f"initial_output[{name!r}]")
                if v.shape != outs[name].shape:
                    raise DimensionError(f"initial_output[{name!r}] must have shape {outs[name].shape}; got {v.shape}")
                init[slices[name]] = v.reshape(-1)
        elif initial_output is not None:
            raise InvalidInputError("initial_output is only meaningful with a period")
        init.setflags(write=False)
        self._declare(inputs=inputs, outputs=outs, period=period, discrete_state_size=off if period else 0,
                      direct_feedthrough=direct_feedthrough, fn=fn, _slices=MappingProxyType(slices),
                      _init=init)

    def _call(self, u) -> dict:
        y = self.fn(u)
        if not isinstance(y, Mapping) or set(y) != set(self.outputs):
            got = list(y) if isinstance(y, Mapping) else type(y).__name__
            raise InvalidInputError(f"fn must return a dict with keys {list(self.outputs)}; got {got}")
        out = {}
        for name, spec in self.outputs.items():
            v = np.asarray(y[name], dtype=np.float64)
            if v.shape != spec.shape:
                raise DimensionError(f"output '{name}' must have shape {spec.shape}; got {v.shape}")
            out[name] = v
        return out

    def output(self, t, x, xd, u):
        if self.period is None:
            return self._call(u)
        return {name: np.reshape(xd[sl], self.outputs[name].shape) for name, sl in self._slices.items()}

    def update(self, t, x, xd, u):
        if self.period is None:
            return np.zeros(0)
        y = self._call(u)
        return np.concatenate([y[name].reshape(-1) for name in self.outputs]) if self.outputs else np.zeros(0)

    def initial_discrete_state(self):
        return self._init.copy() if self.period is not None else np.zeros(0)
