"""Block diagrams: build, nest, order, simulate (Taghirad §6.2 controller topologies; STYLE B8).

`DiagramBuilder` wires named blocks (``connect("ctrl.F", "plant.F")``), exports ports, and
`DiagramBuilder.build` returns an immutable `Diagram`, itself a `~parallel_robots.control.blocks.Block`
(so diagrams nest).  `simulate_diagram` runs a diagram with a fixed step and returns a frozen
`DiagramResult` of labelled time series.

Build-time checks
-----------------
* ``connect``: both ports exist, shapes are equal, units (and frames) agree when both ends
  declare them; an input is connected (or exported) at most once.
* ``build``: every input that is not exported is connected; no algebraic loop, i.e. no cycle of
  output ports linked through direct-feedthrough ``(input, output)`` pairs (the message names
  the cycle).  A discrete block (``period`` set) must not have direct feedthrough, so a
  `ZeroOrderHold` or any discrete block, like an `Integrator`, breaks a loop.
* An evaluation order of the (flattened) blocks is computed once.

Simulation semantics (exact)
----------------------------
Nested diagrams are flattened into their primitive blocks.  The time grid is ``t_n = n·dt``,
``n = 0..N`` with ``N = t_final / dt`` (must be an integer).  Every block's ``period`` must be
an integer multiple ``m·dt``; the block samples at the steps ``n`` with ``n % m == 0`` (the first
sample is at ``t = 0``).  At every grid time ``t_n``:

1. **Sample.**  All outputs are evaluated in order with the current states ``x(t_n)`` and the
   discrete states held so far (sensors sample the plant at ``t_n``).
2. **Update.**  Every discrete block due at ``t_n`` computes its new discrete state from the
   inputs of step 1.  The updates are simultaneous: a discrete block sees the *previous* held
   output of any other discrete block updating at the same instant (so a chain of two same-rate
   discrete blocks adds one sample of latency; a discrete block samples its inputs itself and
   needs no `ZeroOrderHold` in front).
3. **Hold and log.**  The new held outputs take effect *at* ``t_n`` (right-continuous): the output
   of a discrete block at ``t_n`` is the *new* value, computed from inputs sampled at ``t_n``, and
   it is held on ``[t_n, t_n + period)``.  Outputs are re-evaluated and logged at ``t_n``; logged
   values are therefore those valid on ``[t_n, t_n+1)``.  For one full sample of latency use
   ``ZeroOrderHold(..., delay=True)``.
4. **Integrate.**  If ``n < N``, the continuous states are advanced over ``[t_n, t_n + dt]`` by one
   classical RK4 step, with all discrete states (hence discrete outputs) constant.  Continuous
   blocks and external input functions are evaluated at the RK4 stage times.

Blocks receive read-only state arrays; every block output is checked against its port shape
("block 'ctrl' output 'F' must have shape (6,); got (5,)").

Functions: `simulate_diagram`.  Classes: `DiagramBuilder`, `Diagram`, `DiagramResult`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import heapq
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from .._files import atomic_write
from ..exceptions import DimensionError, InvalidInputError
from .blocks import Block, DiagramError, PortSpec

__all__ = ["DiagramBuilder", "Diagram", "DiagramResult", "simulate_diagram"]

_REFS = "STYLE B8 (Drake DiagramBuilder, python-control interconnect); Taghirad §6.2 (controller topologies)."


class _Src(NamedTuple):
    """Source of a signal: output ``port`` of flat leaf ``leaf``, or exported input ``port`` (leaf None)."""

    leaf: int | None
    port: str


@dataclass(frozen=True)
class _Leaf:
    """A primitive block inside a flattened diagram, with its snapshot of declarations."""

    path: str
    block: Block
    inputs: Mapping[str, PortSpec]
    outputs: Mapping[str, PortSpec]
    nx: int
    nxd: int
    period: float | None
    feedthrough: frozenset
    ft_inputs: tuple[str, ...]
    xs: slice | None = None  # set by Diagram._create
    xds: slice | None = None


def _leaf_of(name: str, block: Block) -> _Leaf:
    """Validate a primitive block's declarations once and snapshot them."""
    inputs, outputs = dict(block.inputs), dict(block.outputs)
    for kind, ports in (("inputs", inputs), ("outputs", outputs)):
        for port, spec in ports.items():
            if not isinstance(spec, PortSpec):
                raise DiagramError(f"block '{name}' {kind}[{port!r}] must be a PortSpec; got {type(spec).__name__}")
    nx, nxd = int(block.state_size), int(block.discrete_state_size)
    if nx < 0 or nxd < 0:
        raise DiagramError(f"block '{name}': state sizes must be >= 0; got {nx}, {nxd}")
    period = block.period
    if period is not None and not (math.isfinite(period) and period > 0):
        raise DiagramError(f"block '{name}': period must be a positive number of seconds or None; got {period!r}")
    if nxd and period is None:
        raise DiagramError(f"block '{name}' has discrete state but no period")
    try:
        ft = block.feedthrough_pairs()
    except DiagramError as exc:
        raise DiagramError(f"block '{name}': {exc}") from None
    if period is not None and ft:
        raise DiagramError(f"block '{name}' is discrete (period {period}) and must not have direct feedthrough; "
                           f"its outputs are held between samples")
    ft_inputs = tuple(p for p in inputs if any(i == p for i, _ in ft))
    return _Leaf(name, block, MappingProxyType(inputs), MappingProxyType(outputs), nx, nxd, period, ft, ft_inputs)


def _split(ref: str, what: str) -> tuple[str, str]:
    if not isinstance(ref, str) or "." not in ref:
        raise DiagramError(f"{what} must be 'block.port'; got {ref!r}")
    blk, port = ref.split(".", 1)
    return blk, port


def _find_cycle(succ: dict) -> list | None:
    """A cycle of the directed graph ``succ`` (node -> list of nodes), or None (iterative DFS)."""
    color = dict.fromkeys(succ, 0)  # 0 new, 1 on stack, 2 done
    for root in succ:
        if color[root]:
            continue
        stack, path = [(root, iter(succ[root]))], [root]
        color[root] = 1
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                stack.pop()
                path.pop()
                color[node] = 2
            elif color[nxt] == 1:
                return path[path.index(nxt):] + [nxt]
            elif color[nxt] == 0:
                color[nxt] = 1
                stack.append((nxt, iter(succ[nxt])))
                path.append(nxt)
    return None


class DiagramBuilder:
    """Mutable builder of an immutable `Diagram` (Drake's ``DiagramBuilder``).

    Parameters
    ----------
    None.

    Notes
    -----
    Names of blocks and exported ports are Python identifiers (no dots); a port is referred to
    as ``"block.port"``.  Each input is connected, or exported, at most once; an exported input
    name may be exported to several internal inputs (fan-out) if their shapes agree.  The builder
    may be built several times; each `Diagram` is independent of later builder changes.

    References
    ----------
    STYLE B8 (DiagramBuilder, export_input/export_output, build); Taghirad §6.2 (controller topologies).

    Examples
    --------
    >>> from parallel_robots.control.blocks import Gain, Integrator
    >>> b = DiagramBuilder()
    >>> b.add("k", Gain(2.0, shape=(1,)))
    >>> b.add("int", Integrator((1,)))
    >>> b.connect("k.y", "int.u")
    >>> b.export_input("r", "k.u")
    >>> b.export_output("x", "int.y")
    >>> d = b.build()
    >>> sorted(d.inputs), sorted(d.outputs), d.state_size
    (['r'], ['x'], 1)
    """

    def __init__(self):
        self._blocks: dict[str, Block] = {}
        self._in_src: dict[tuple[str, str], tuple[str, str] | str] = {}  # (blk, in) -> (blk, out) | exported name
        self._ext_in: dict[str, list[tuple[str, str]]] = {}
        self._ext_out: dict[str, tuple[str, str]] = {}

    def add(self, name: str, block: Block) -> None:
        """Add ``block`` under ``name`` (an identifier, unique in this builder)."""
        if not (isinstance(name, str) and name.isidentifier()):
            raise DiagramError(f"block name must be a Python identifier (no dots); got {name!r}")
        if name in self._blocks:
            raise DiagramError(f"a block named '{name}' was already added")
        if not isinstance(block, Block):
            raise DiagramError(f"block '{name}' must be a Block; got {type(block).__name__}")
        if not isinstance(block, Diagram):
            _leaf_of(name, block)  # validate declarations early, with the block's name
        self._blocks[name] = block

    def _port(self, ref: str, kind: str, what: str) -> tuple[str, str, PortSpec]:
        blk, port = _split(ref, what)
        if blk not in self._blocks:
            raise DiagramError(f"{what} {ref!r}: no block named '{blk}' (blocks: {list(self._blocks)})")
        ports = getattr(self._blocks[blk], kind)
        if port not in ports:
            raise DiagramError(f"{what} {ref!r}: block '{blk}' has no {kind[:-1]} '{port}' ({kind}: {list(ports)})")
        return blk, port, ports[port]

    def _claim_input(self, blk: str, port: str, source) -> None:
        if (blk, port) in self._in_src:
            prev = self._in_src[(blk, port)]
            prev = f"'{prev[0]}.{prev[1]}'" if isinstance(prev, tuple) else f"exported input '{prev}'"
            raise DiagramError(f"input '{blk}.{port}' is already connected to {prev}")
        self._in_src[(blk, port)] = source

    def connect(self, src: str, dst: str) -> None:
        """Connect output ``src`` (``"block.out"``) to input ``dst`` (``"block.in"``).

        Raises `DimensionError` if the shapes differ and `DiagramError` if units or frames
        differ (when both are given) or ``dst`` is already connected.
        """
        sb, sp, sspec = self._port(src, "outputs", "connect source")
        db, dp, dspec = self._port(dst, "inputs", "connect destination")
        if sspec.shape != dspec.shape:
            raise DimensionError(f"cannot connect '{sb}.{sp}' (shape {sspec.shape}) to '{db}.{dp}' "
                                 f"(shape {dspec.shape}): shapes differ")
        for attr in ("units", "frame"):
            a, b = getattr(sspec, attr), getattr(dspec, attr)
            if a and b and a != b:
                raise DiagramError(f"cannot connect '{sb}.{sp}' ({attr} {a!r}) to '{db}.{dp}' ({attr} {b!r})")
        self._claim_input(db, dp, (sb, sp))

    def export_input(self, name: str, dst: str) -> None:
        """Expose input ``dst`` as the diagram input ``name`` (repeat ``name`` to fan out)."""
        if not (isinstance(name, str) and name.isidentifier()):
            raise DiagramError(f"exported input name must be an identifier; got {name!r}")
        db, dp, dspec = self._port(dst, "inputs", "export_input target")
        if name in self._ext_in:
            b0, p0 = self._ext_in[name][0]
            s0 = self._blocks[b0].inputs[p0]
            if s0.shape != dspec.shape:
                raise DimensionError(f"exported input '{name}' fans out to '{b0}.{p0}' (shape {s0.shape}) and "
                                     f"'{db}.{dp}' (shape {dspec.shape}): shapes differ")
        self._claim_input(db, dp, name)
        self._ext_in.setdefault(name, []).append((db, dp))

    def export_output(self, name: str, src: str) -> None:
        """Expose output ``src`` as the diagram output ``name``."""
        if not (isinstance(name, str) and name.isidentifier()):
            raise DiagramError(f"exported output name must be an identifier; got {name!r}")
        if name in self._ext_out:
            raise DiagramError(f"an output named '{name}' was already exported")
        sb, sp, _ = self._port(src, "outputs", "export_output source")
        self._ext_out[name] = (sb, sp)

    def build(self) -> Diagram:
        """Check the wiring and return the immutable `Diagram`.

        Raises `DiagramError` for an unconnected input or an algebraic loop.
        """
        leaves: list[_Leaf] = []
        sources: list[dict] = []
        offsets: dict[str, int] = {}
        pending = object()
        for name, blk in self._blocks.items():
            off = offsets[name] = len(leaves)
            if isinstance(blk, Diagram):
                for lf, src in zip(blk._leaves, blk._sources, strict=True):
                    leaves.append(dataclasses.replace(lf, path=f"{name}.{lf.path}"))
                    sources.append({p: (_Src(s.leaf + off, s.port) if s.leaf is not None else (pending, name, s.port))
                                    for p, s in src.items()})
            else:
                leaves.append(_leaf_of(name, blk))
                sources.append({p: (pending, name, p) for p in blk.inputs})

        def resolve_out(blk: str, port: str) -> _Src:
            b = self._blocks[blk]
            if isinstance(b, Diagram):
                s = b._ext_outputs[port]
                return _Src(s.leaf + offsets[blk], s.port)
            return _Src(offsets[blk], port)

        for src in sources:
            for p, s in src.items():
                if isinstance(s, tuple) and s and s[0] is pending:
                    key = (s[1], s[2])
                    if key not in self._in_src:
                        raise DiagramError(f"input '{s[1]}.{s[2]}' is not connected (connect it or export it)")
                    origin = self._in_src[key]
                    src[p] = _Src(None, origin) if isinstance(origin, str) else resolve_out(*origin)
        ext_in = {n: self._blocks[t[0][0]].inputs[t[0][1]] for n, t in self._ext_in.items()}
        ext_out = {n: resolve_out(*s) for n, s in self._ext_out.items()}
        return Diagram._create(leaves, sources, ext_in, ext_out, dict(self._blocks), dict(self._in_src), offsets)


class Diagram(Block):
    """An immutable, checked block diagram; a `Block` whose ports are the exported ones.

    Created by `DiagramBuilder.build`.  The diagram is flattened into its primitive blocks
    (nested diagrams included); the continuous state ``x`` and discrete state ``xd`` are the
    concatenations of the primitive blocks' states in ``leaf_paths`` order.

    Ports
    -----
    Inputs and outputs: the exported ones (`DiagramBuilder.export_input` / ``export_output``).

    State
    -----
    ``state_size`` continuous and ``discrete_state_size`` discrete states, laid out by
    `Diagram.state_layout`.

    Parameters
    ----------
    None (use `DiagramBuilder`).

    Notes
    -----
    ``direct_feedthrough`` is the set of (exported input, exported output) pairs joined by a
    feedthrough path.  ``period`` is ``None``: each primitive block keeps its own period and
    `simulate_diagram` schedules it; `Diagram.update` updates *every* discrete block (use it
    when they all share one period and are due).

    References
    ----------
    STYLE B8 (diagrams are blocks, so they nest); Taghirad §6.2 (controller topologies).
    """

    def __init__(self, *args, **kwargs):
        raise TypeError("Diagram is created by DiagramBuilder.build()")

    @classmethod
    def _create(cls, leaves, sources, ext_in, ext_out, children, in_src, offsets) -> Diagram:
        self = object.__new__(cls)
        nx = nxd = 0
        flat = []
        for lf in leaves:
            flat.append(dataclasses.replace(lf, xs=slice(nx, nx + lf.nx), xds=slice(nxd, nxd + lf.nxd)))
            nx, nxd = nx + lf.nx, nxd + lf.nxd
        leaves = tuple(flat)
        sources = tuple(MappingProxyType(dict(s)) for s in sources)
        # Port graph: output port (leaf, out) -> output ports that depend on it without delay.
        succ: dict[tuple[int, str], list] = {(i, o): [] for i, lf in enumerate(leaves) for o in lf.outputs}
        for j, lf in enumerate(leaves):
            for i_port, o_port in sorted(lf.feedthrough):
                s = sources[j][i_port]
                if s.leaf is not None:
                    succ[(s.leaf, s.port)].append((j, o_port))
        cycle = _find_cycle(succ)
        if cycle:
            names = " -> ".join(f"{leaves[i].path}.{o}" for i, o in cycle)
            raise DiagramError(f"algebraic loop (cycle of direct-feedthrough paths): {names}; break it with a "
                               f"discrete block (e.g. ZeroOrderHold) or an Integrator")
        # Block-level evaluation order (Kahn; ties broken by insertion order, so it is deterministic).
        deps = [set() for _ in leaves]
        for j, lf in enumerate(leaves):
            for p in lf.ft_inputs:
                s = sources[j][p]
                if s.leaf is not None:
                    deps[j].add(s.leaf)
        users = [[] for _ in leaves]
        for j, d in enumerate(deps):
            for i in d:
                users[i].append(j)
        count = [len(d) for d in deps]
        heap = [j for j, c in enumerate(count) if c == 0]
        heapq.heapify(heap)
        order = []
        while heap:
            i = heapq.heappop(heap)
            order.append(i)
            for j in users[i]:
                count[j] -= 1
                if count[j] == 0:
                    heapq.heappush(heap, j)
        if len(order) != len(leaves):
            stuck = [leaves[j].path for j in range(len(leaves)) if count[j] > 0]
            raise DiagramError(f"no block evaluation order exists although there is no port-level algebraic loop "
                               f"(partial feedthrough within {stuck}); split those blocks so that each block's "
                               f"outputs can be computed in one call")
        # Feedthrough of the diagram as a block: exported input -> exported output reachable.
        pairs = set()
        for e in ext_in:
            seen, todo = set(), []
            for j, lf in enumerate(leaves):
                for i_port, o_port in lf.feedthrough:
                    if sources[j][i_port] == _Src(None, e):
                        todo.append((j, o_port))
            while todo:
                node = todo.pop()
                if node not in seen:
                    seen.add(node)
                    todo.extend(succ[node])
            pairs.update((e, o) for o, s in ext_out.items() if (s.leaf, s.port) in seen)
        set_ = object.__setattr__
        set_(self, "inputs", MappingProxyType(dict(ext_in)))
        set_(self, "outputs", MappingProxyType({n: leaves[s.leaf].outputs[s.port] for n, s in ext_out.items()}))
        set_(self, "state_size", nx)
        set_(self, "discrete_state_size", nxd)
        set_(self, "period", None)
        set_(self, "direct_feedthrough", frozenset(pairs))
        set_(self, "_leaves", leaves)
        set_(self, "_sources", sources)
        set_(self, "_ext_outputs", MappingProxyType(dict(ext_out)))
        set_(self, "_order", tuple(order))
        set_(self, "_children", MappingProxyType(children))
        set_(self, "_in_src", MappingProxyType(in_src))
        set_(self, "_offsets", MappingProxyType(offsets))
        return self

    # -- introspection --------------------------------------------------------------------------
    @property
    def leaf_paths(self) -> tuple[str, ...]:
        """Dotted paths of the primitive blocks (``"outer.inner.blk"``), in state-layout order."""
        return tuple(lf.path for lf in self._leaves)

    @property
    def evaluation_order(self) -> tuple[str, ...]:
        """Primitive-block paths in the order their outputs are evaluated."""
        return tuple(self._leaves[i].path for i in self._order)

    @property
    def children(self) -> Mapping[str, Block]:
        """The blocks added to the builder, by name (read-only)."""
        return self._children

    def state_layout(self) -> dict[str, tuple[slice, slice]]:
        """Primitive-block path → (slice of ``x``, slice of ``xd``)."""
        return {lf.path: (lf.xs, lf.xds) for lf in self._leaves}

    def initial_state(self) -> np.ndarray:
        return np.concatenate([np.zeros(0)] + [_vec(lf, lf.block.initial_state(), lf.nx, "initial_state")
                                               for lf in self._leaves])

    def initial_discrete_state(self) -> np.ndarray:
        return np.concatenate([np.zeros(0)] + [_vec(lf, lf.block.initial_discrete_state(), lf.nxd,
                                                    "initial_discrete_state") for lf in self._leaves])

    def _resolve(self, key: str) -> _Src:
        """Flat source of ``"out"`` (exported), ``"blk.out"`` or ``"sub.blk.out"``."""
        if "." not in key:
            if key not in self._ext_outputs:
                raise DiagramError(f"{key!r} is neither an exported output ({list(self._ext_outputs)}) nor "
                                   f"'block.port'")
            return self._ext_outputs[key]
        blk, rest = key.split(".", 1)
        if blk not in self._children:
            raise DiagramError(f"{key!r}: no block named '{blk}' (blocks: {list(self._children)})")
        child, off = self._children[blk], self._offsets[blk]
        if isinstance(child, Diagram):
            s = child._resolve(rest)
            return _Src(s.leaf + off, s.port)
        if rest not in child.outputs:
            raise DiagramError(f"{key!r}: block '{blk}' has no output '{rest}' (outputs: {list(child.outputs)}; "
                               f"only outputs can be logged)")
        return _Src(off, rest)

    # -- evaluation (pure) ----------------------------------------------------------------------
    def _eval(self, t, x, xd, u_ext) -> list:
        ys = [None] * len(self._leaves)
        for i in self._order:
            lf = self._leaves[i]
            src = self._sources[i]
            u = {p: _get(ys, u_ext, src[p]) for p in lf.ft_inputs}
            with _named(lf):
                y = lf.block.output(t, x[lf.xs], xd[lf.xds], u)
            ys[i] = _check_outputs(lf, y)
        return ys

    def _full_inputs(self, i, ys, u_ext) -> dict:
        return {p: _get(ys, u_ext, s) for p, s in self._sources[i].items()}

    def _derivative(self, t, x, xd, u_ext, ys=None) -> np.ndarray:
        if ys is None:
            ys = self._eval(t, x, xd, u_ext)
        dx = np.empty(self.state_size)
        for i, lf in enumerate(self._leaves):
            if lf.nx:
                with _named(lf):
                    d = lf.block.derivative(t, x[lf.xs], xd[lf.xds], self._full_inputs(i, ys, u_ext))
                dx[lf.xs] = _vec(lf, d, lf.nx, "derivative")
        return dx

    def _update(self, t, x, xd, u_ext, ys, due) -> np.ndarray:
        new = xd.copy()
        for i in due:
            lf = self._leaves[i]
            with _named(lf):
                d = lf.block.update(t, x[lf.xs], xd[lf.xds], self._full_inputs(i, ys, u_ext))
            new[lf.xds] = _vec(lf, d, lf.nxd, "update")
        new.setflags(write=False)
        return new

    def _check_u(self, u) -> dict:
        if not isinstance(u, Mapping):
            raise InvalidInputError(f"u must be a dict of exported input name -> array; got {type(u).__name__}")
        unknown = set(u) - set(self.inputs)
        if unknown:
            raise DiagramError(f"unknown diagram inputs {sorted(unknown)} (inputs: {list(self.inputs)})")
        return {k: _checked(v, self.inputs[k].shape, f"diagram input '{k}'") for k, v in u.items()}

    def output(self, t, x, xd, u):
        """Exported outputs at ``t`` (pure; ``u``: exported input name → array).

        Every primitive block is evaluated, so ``u`` must hold each exported input that some block
        uses with direct feedthrough (else `DiagramError`).
        """
        x, xd = _ro(x, self.state_size, "x"), _ro(xd, self.discrete_state_size, "xd")
        ys = self._eval(t, x, xd, self._check_u(u))
        return {n: ys[s.leaf][s.port] for n, s in self._ext_outputs.items()}

    def derivative(self, t, x, xd, u):
        """Derivative of the whole continuous state (pure)."""
        x, xd = _ro(x, self.state_size, "x"), _ro(xd, self.discrete_state_size, "xd")
        return self._derivative(t, x, xd, self._check_u(u))

    def update(self, t, x, xd, u):
        """New discrete state with *every* discrete block updated at ``t`` (pure)."""
        x, xd = _ro(x, self.state_size, "x"), _ro(xd, self.discrete_state_size, "xd")
        u = self._check_u(u)
        ys = self._eval(t, x, xd, u)
        return self._update(t, x, xd, u, ys, [i for i, lf in enumerate(self._leaves) if lf.period is not None])

    # -- drawing --------------------------------------------------------------------------------
    def to_dot(self, name: str = "diagram") -> str:
        """Graphviz ``digraph`` text of the top-level blocks, connections and exported ports.

        Parameters
        ----------
        name : str, optional
            Graph name.

        Returns
        -------
        str
            DOT source (render with ``dot -Tsvg``).

        References
        ----------
        STYLE B8 (``to_dot`` draws the topology figures); Taghirad §6.2 (controller topologies).
        """
        def q(s):
            return '"' + str(s).replace('"', r'\"') + '"'

        lines = [f"digraph {q(name)} {{", "  rankdir=LR;", "  node [shape=box];"]
        for blk, b in self._children.items():
            kind = type(b).__name__
            extra = f"\\nT={b.period:g} s" if b.period is not None else ""
            lines.append(f"  {q(blk)} [label={q(blk + chr(92) + 'n' + kind + extra)}"
                         f"{', style=rounded' if isinstance(b, Diagram) else ''}];")
        for n in self.inputs:
            lines.append(f"  {q('in:' + n)} [label={q(n)}, shape=plaintext];")
        for n in self._ext_outputs:
            lines.append(f"  {q('out:' + n)} [label={q(n)}, shape=plaintext];")
        for (db, dp), origin in self._in_src.items():
            if isinstance(origin, str):
                lines.append(f"  {q('in:' + origin)} -> {q(db)} [headlabel={q(dp)}];")
            else:
                lines.append(f"  {q(origin[0])} -> {q(db)} [label={q(origin[1] + ' -> ' + dp)}];")
        for n in self._ext_outputs:
            s = self._ext_outputs[n]
            path = self._leaves[s.leaf].path
            top = path.split(".", 1)[0]
            lines.append(f"  {q(top)} -> {q('out:' + n)};")
        lines.append("}")
        return "\n".join(lines) + "\n"


@contextlib.contextmanager
def _named(lf: _Leaf):
    """Prefix a shape error raised inside a block's method with the block's path."""
    try:
        yield
    except DimensionError as exc:
        if str(exc).startswith("block '"):
            raise
        raise DimensionError(f"block '{lf.path}' {exc}") from exc


def _get(ys, u_ext, s: _Src):
    if s.leaf is None:
        if s.port not in u_ext:
            raise DiagramError(f"diagram input '{s.port}' is needed but was not given")
        return u_ext[s.port]
    return ys[s.leaf][s.port]


def _checked(v, shape, what: str) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{what} must be numeric; got {type(v).__name__}: {exc}") from None
    if a.shape != shape:
        raise DimensionError(f"{what} must have shape {shape}; got {a.shape}")
    return a


def _check_outputs(lf: _Leaf, y) -> dict:
    if not isinstance(y, Mapping):
        raise DiagramError(f"block '{lf.path}' output() must return a dict; got {type(y).__name__}")
    if y.keys() != lf.outputs.keys():
        raise DiagramError(f"block '{lf.path}' output() must return the ports {list(lf.outputs)}; got {list(y)}")
    return {p: _checked(y[p], spec.shape, f"block '{lf.path}' output '{p}'") for p, spec in lf.outputs.items()}


def _vec(lf: _Leaf, v, n: int, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (n,):
        raise DimensionError(f"block '{lf.path}' {what}() must have shape ({n},); got {a.shape}")
    return a


def _ro(v, n: int, what: str) -> np.ndarray:
    a = np.array(v if v is not None else np.zeros(0), dtype=np.float64)
    if a.shape != (n,):
        raise DimensionError(f"{what} must have shape ({n},); got {a.shape}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class DiagramResult:
    """Frozen record of logged time series from `simulate_diagram`.

    Parameters
    ----------
    t : ndarray, shape (K,)
        Sample times in s.
    signals : dict
        Signal name (``"blk.port"`` or an exported output name) → array of shape ``(K, *port_shape)``.

    Notes
    -----
    ``result["ctrl.F"]`` returns the series; arrays are read-only copies.  `save_npz` and
    `save_csv` write atomically (a temporary file in the target folder, then ``os.replace``), so
    a reader never sees a partial file.

    References
    ----------
    STYLE B8 (SimResult indexed by port name, after python-control ``TimeResponseData`` and Drake
    ``LogVectorOutput``); Taghirad §6.2 (controller topologies).
    """

    t: np.ndarray
    signals: Mapping[str, np.ndarray]

    def __post_init__(self):
        t = np.array(self.t, dtype=np.float64)
        if t.ndim != 1:
            raise DimensionError(f"t must have shape (K,); got {t.shape}")
        t.setflags(write=False)
        sig = {}
        for k, v in self.signals.items():
            if k == "t":
                raise InvalidInputError("'t' is reserved for the time axis")
            a = np.array(v, dtype=np.float64)
            if a.ndim < 1 or a.shape[0] != t.shape[0]:
                raise DimensionError(f"signal {k!r} must have shape ({t.shape[0]}, ...); got {a.shape}")
            a.setflags(write=False)
            sig[k] = a
        object.__setattr__(self, "t", t)
        object.__setattr__(self, "signals", MappingProxyType(sig))

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in self.signals:
            raise KeyError(f"{key!r} was not logged (logged: {list(self.signals)})")
        return self.signals[key]

    def keys(self):
        """Names of the logged signals."""
        return self.signals.keys()

    def to_dict(self) -> dict[str, np.ndarray]:
        """``{"t": t, name: series, ...}`` with writable copies."""
        return {"t": self.t.copy(), **{k: v.copy() for k, v in self.signals.items()}}

    def save_npz(self, path) -> None:
        """Write all series to an ``.npz`` file (keys as in `to_dict`), atomically.

        Parameters
        ----------
        path : str or os.PathLike
            Target file (written exactly there, no suffix added).
        """
        _atomic_write(path, lambda f: np.savez(f, **self.to_dict()))

    @classmethod
    def load_npz(cls, path) -> DiagramResult:
        """Read a file written by `save_npz`.

        Parameters
        ----------
        path : str or os.PathLike
            The ``.npz`` file.
        """
        with np.load(path) as data:
            d = {k: data[k] for k in data.files}
        t = d.pop("t")
        return cls(t, d)

    def csv_columns(self) -> list[str]:
        """Column names of `save_csv`: ``t`` then ``name`` or ``name[i,j]`` per scalar."""
        cols = ["t"]
        for k, v in self.signals.items():
            if v.ndim == 1:
                cols.append(k)
            else:
                cols.extend(f"{k}[{','.join(map(str, idx))}]" for idx in np.ndindex(*v.shape[1:]))
        return cols

    def save_csv(self, path) -> None:
        """Write one header line (`csv_columns`) and one row per time, atomically.

        Numbers use ``%.17g`` so the file reads back bit-exactly.

        Parameters
        ----------
        path : str or os.PathLike
            Target file.
        """
        table = np.column_stack([self.t] + [v.reshape(len(self.t), -1) for v in self.signals.values()])
        header = ",".join(c if "," not in c else f'"{c}"' for c in self.csv_columns())

        def write(f):
            np.savetxt(f, table, delimiter=",", fmt="%.17g", header=header, comments="")

        _atomic_write(path, write)


def _atomic_write(path, writer: Callable) -> None:
    atomic_write(path, writer)


def _input_function(name: str, value, spec: PortSpec) -> Callable:
    if callable(value):
        def f(t):
            return _checked(value(t), spec.shape, f"inputs[{name!r}](t={t!r})")
        return f
    const = _checked(value, spec.shape, f"inputs[{name!r}]")
    const.setflags(write=False)
    return lambda t: const


def simulate_diagram(diagram: Diagram, t_final: float, *, dt: float, x0=None, inputs=None,
                     log=()) -> DiagramResult:
    """Simulate a diagram on the grid ``t_n = n·dt`` (fixed-step RK4 + sampled discrete blocks).

    Maps initial states and exported-input signals to the logged output series; the exact
    sample/update/hold/integrate semantics are in the module docstring.

    Parameters
    ----------
    diagram : Diagram
        The system (every exported input must be given in ``inputs``).
    t_final : float
        End time in s; ``t_final / dt`` must be an integer.
    dt : float
        Integration step in s; every block period must be an integer multiple of it.
    x0 : array_like, shape (diagram.state_size,), optional
        Initial continuous state (default `Diagram.initial_state`).
    inputs : dict, optional
        Exported input name → constant array or callable ``f(t)`` returning one.
    log : sequence of str, optional
        Outputs to record, as ``"blk.port"`` (or ``"sub.blk.port"`` / ``"sub.out"`` inside nested
        diagrams).  The diagram's exported outputs are always recorded under their names.

    Returns
    -------
    DiagramResult
        ``t`` of shape (N + 1,) and each series of shape ``(N + 1, *port_shape)``.

    Raises
    ------
    InvalidInputError
        Bad ``dt``/``t_final``, a period that is not a multiple of ``dt``, unknown or missing inputs.
    DimensionError
        Wrong shapes of ``x0``, inputs or block results.

    Notes
    -----
    RK4 integrates polynomials of degree <= 4 in ``t`` exactly, so an `Integrator` of a
    constant gives an exact ramp (up to rounding).  Cost: ``2 + 4`` evaluations of every block
    output per step.

    References
    ----------
    STYLE B8 (explicit simulation semantics, after MuJoCo step1/step2 and Drake discrete updates);
    Taghirad §6.2 (controller topologies).

    Examples
    --------
    >>> from parallel_robots.control.blocks import Constant, Integrator
    >>> b = DiagramBuilder()
    >>> b.add("c", Constant([2.0]))
    >>> b.add("int", Integrator((1,)))
    >>> b.connect("c.y", "int.u")
    >>> res = simulate_diagram(b.build(), 1.0, dt=0.25, log=("int.y",))
    >>> res["int.y"][:, 0]
    array([0. , 0.5, 1. , 1.5, 2. ])
    """
    if not isinstance(diagram, Diagram):
        raise InvalidInputError(f"diagram must be a Diagram (DiagramBuilder.build()); got {type(diagram).__name__}")
    try:
        dt, t_final = float(dt), float(t_final)
    except (TypeError, ValueError):
        raise InvalidInputError(f"dt and t_final must be numbers; got {dt!r}, {t_final!r}") from None
    if not (math.isfinite(dt) and dt > 0):
        raise InvalidInputError(f"dt must be a positive number of seconds; got {dt!r}")
    if not (math.isfinite(t_final) and t_final >= 0):
        raise InvalidInputError(f"t_final must be a non-negative number of seconds; got {t_final!r}")
    # 1e-9 relative: periods/durations typed as decimals (1e-3, 0.3) are multiples of dt up to
    # ~1e-16 rounding; anything further off is a real mismatch.
    n_steps = round(t_final / dt)
    if abs(t_final / dt - n_steps) > 1e-9 * max(1.0, n_steps):
        raise InvalidInputError(f"t_final={t_final!r} is not an integer multiple of dt={dt!r}")
    every = {}
    for i, lf in enumerate(diagram._leaves):
        if lf.period is not None:
            m = round(lf.period / dt)
            if m < 1 or abs(lf.period / dt - m) > 1e-9 * m:
                raise InvalidInputError(f"block '{lf.path}' period {lf.period!r} is not an integer multiple of "
                                        f"dt={dt!r}")
            every[i] = m
    inputs = {} if inputs is None else inputs
    if not isinstance(inputs, Mapping):
        raise InvalidInputError(f"inputs must be a dict of exported input name -> value; got {type(inputs).__name__}")
    unknown = set(inputs) - set(diagram.inputs)
    if unknown:
        raise DiagramError(f"unknown diagram inputs {sorted(unknown)} (inputs: {list(diagram.inputs)})")
    missing = [n for n in diagram.inputs if n not in inputs]
    if missing:
        raise DiagramError(f"diagram inputs {missing} are not given in inputs")
    ufun = {n: _input_function(n, v, diagram.inputs[n]) for n, v in inputs.items()}
    if isinstance(log, str):
        log = (log,)
    keys = list(diagram._ext_outputs) + [k for k in log if k not in diagram._ext_outputs]
    srcs = {k: diagram._resolve(k) for k in keys}

    x = _ro(diagram.initial_state() if x0 is None else x0, diagram.state_size, "x0")
    xd = _ro(diagram.initial_discrete_state(), diagram.discrete_state_size, "initial discrete state")
    deriv, evaluate = diagram._derivative, diagram._eval

    def u_at(t):
        return {n: f(t) for n, f in ufun.items()}

    ts = np.arange(n_steps + 1) * dt
    rec = {k: [] for k in keys}
    for n in range(n_steps + 1):
        t = float(ts[n])
        u = u_at(t)
        due = [i for i, m in every.items() if n % m == 0]
        if due:
            ys = evaluate(t, x, xd, u)                     # 1. sample
            xd = diagram._update(t, x, xd, u, ys, due)     # 2. simultaneous discrete updates
        ys = evaluate(t, x, xd, u)                         # 3. hold (new values from t_n) and log
        for k, s in srcs.items():
            rec[k].append(ys[s.leaf][s.port])
        if n < n_steps and diagram.state_size:            # 4. RK4 over [t_n, t_n + dt], xd held
            h = dt
            k1 = deriv(t, x, xd, u, ys)
            u_mid = u_at(t + h / 2)
            k2 = deriv(t + h / 2, _ro(x + h / 2 * k1, x.size, "x"), xd, u_mid)
            k3 = deriv(t + h / 2, _ro(x + h / 2 * k2, x.size, "x"), xd, u_mid)
            k4 = deriv(t + h, _ro(x + h * k3, x.size, "x"), xd, u_at(t + h))
            x = _ro(x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), x.size, "x")
    return DiagramResult(ts, {k: np.stack(v) if v else np.zeros((0,)) for k, v in rec.items()})
