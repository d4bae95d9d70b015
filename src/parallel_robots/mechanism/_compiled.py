"""Compiled dispatch of the mechanism protocol (beyond the book: how the kernels reach every family).

A family describes itself to compiled code by **one named tuple of arrays** (its *kernel
description*, a `collections.namedtuple` class of its own) and three numba kernels::

    ik(desc, p, R, q_out) -> bool                       # actuated joints q (n,) at (p, R)
    jacobians(desc, p, R, q, Jx_out, Jq_out) -> None     # J_x (n, m), J_q (n, n): J_x V = J_q q̇ (§4.3 eq. 25)
    dynamics(desc, p, R, V, M_out, h_out) -> bool        # M (m, m), h (m,): M V̇ + h = J_xᵀ J_q⁻ᵀ τ + F (§5)

(``(p, R)`` the embedded pose and ``V`` the pose-space twist of `pose_space`).  Two optional
declarations make the integrator cheaper without changing its results:

* a fused kernel ``state(desc, p, R, V, q, Jx_out, Jq_out, M_out, h_out) -> bool`` that computes
  q, J_x, J_q, M and h in one pass, sharing the limb geometry (default: ``ik``, ``jacobians`` and
  ``dynamics`` in turn; False if a limb cannot close or the dynamics fail);
* the structure of J_q: ``"identity"`` (Stewart-Gough legs), ``"diagonal"`` (one actuated joint
  per limb constraint: RUS, RPR, Delta) or ``"full"`` (default), so that J_q⁻ᵀ τ is skipped or
  O(n) instead of an LU (`mech_jq_solve`, bit-for-bit the LU's result on such a J_q).

`register_kernels` binds them to the description's class; the generic kernels (integrator,
closed loop, laws) call `mech_ik`, `mech_jacobians`, `mech_dynamics`, `mech_state` and
`mech_jq_solve`, which numba resolves at compile time from the description's type.  The
generic kernels are therefore compiled once per family and cached on disk like any other
kernel (dispatcher objects passed as arguments would not be cacheable).

Caveat (numba's cache tracks a function's own file only): after editing a family's kernels
in a source checkout, clear the ``__pycache__`` of `parallel_robots.mechanism` too.
"""

from __future__ import annotations

import numpy as np
from numba import types
from numba.extending import overload

from ..kinematics._kernels import solve_inplace as _solve_inplace

__all__ = ["register_kernels", "registered", "mech_ik", "mech_jacobians", "mech_dynamics", "mech_state",
           "mech_jq_solve", "JQ_STRUCTURES", "register_law", "mech_law"]

#: the structures of J_q a family may declare (`register_kernels`)
JQ_STRUCTURES = ("identity", "diagonal", "full")

_KERNELS: dict = {}


def register_kernels(desc_class, *, ik, jacobians, dynamics, state=None, jq="full") -> None:
    """Bind a family's compiled kernels to its description class (see the module docstring).

    Parameters
    ----------
    desc_class : type
        A `collections.namedtuple` class used by this family only.
    ik, jacobians, dynamics : numba dispatchers (``@njit``) with the signatures above.
    state : numba dispatcher, optional
        The fused ``state(desc, p, R, V, q, Jx_out, Jq_out, M_out, h_out) -> bool``; it must give
        what ``ik``, ``jacobians`` and ``dynamics`` give (default: those three in turn).
    jq : {"identity", "diagonal", "full"}
        The structure of every J_q the ``jacobians`` kernel writes (default "full": no assumption).
    """
    if not (isinstance(desc_class, type) and issubclass(desc_class, tuple) and hasattr(desc_class, "_fields")):
        raise TypeError("desc_class must be a namedtuple class")
    for name, f in (("ik", ik), ("jacobians", jacobians), ("dynamics", dynamics), ("state", state)):
        if not (hasattr(f, "py_func") or (name == "state" and f is None)):
            raise TypeError(f"{name} must be a numba @njit function")
    if jq not in JQ_STRUCTURES:
        raise ValueError(f"jq must be one of {', '.join(JQ_STRUCTURES)}; got {jq!r}")
    _KERNELS[desc_class] = {"ik": _fwd_ik(ik), "jacobians": _fwd_jac(jacobians), "dynamics": _fwd_dyn(dynamics),
                            "state": _fwd_state(state) if state is not None else _composed_state(ik, jacobians,
                                                                                                 dynamics),
                            "jq_solve": _JQ_SOLVE[jq]}


# The overloads return small forwarding functions that *call* the family's dispatcher, not its
# ``py_func``: compiling ``py_func`` inside an overload would write a wrapper-less copy into the
# family kernel's own cache file, which a later call from Python would load and crash on.
def _fwd_ik(f):
    def call(desc, p, R, q_out):
        return f(desc, p, R, q_out)

    return call


def _fwd_jac(f):
    def call(desc, p, R, q, Jx_out, Jq_out):
        return f(desc, p, R, q, Jx_out, Jq_out)

    return call


def _fwd_dyn(f):
    def call(desc, p, R, V, M_out, h_out):
        return f(desc, p, R, V, M_out, h_out)

    return call


def _fwd_state(f):
    def call(desc, p, R, V, q, Jx_out, Jq_out, M_out, h_out):
        return f(desc, p, R, V, q, Jx_out, Jq_out, M_out, h_out)

    return call


def _composed_state(ik, jacobians, dynamics):
    def call(desc, p, R, V, q, Jx_out, Jq_out, M_out, h_out):
        if not ik(desc, p, R, q):
            return False
        jacobians(desc, p, R, q, Jx_out, Jq_out)
        return dynamics(desc, p, R, V, M_out, h_out)

    return call


# y ← J_q⁻ᵀ y in place; the pivot ratio of `kinematics._kernels.solve_inplace` (0: singular), whose
# result they equal bit for bit on a J_q of the declared structure (no swaps, zero eliminations).
def _jq_identity(desc, Jq, y, W):
    return 1.0


def _jq_diagonal(desc, Jq, y, W):
    n = y.shape[0]
    amax = 0.0
    amin = np.inf
    for i in range(n):
        v = abs(Jq[i, i])
        amax = max(amax, v)
        amin = min(amin, v)
    if amin == 0.0:
        return 0.0
    for i in range(n):
        y[i] = y[i] / Jq[i, i]
    return amin / amax


def _jq_full(desc, Jq, y, W):
    n = y.shape[0]
    for i in range(n):
        for j in range(n):
            W[i, j] = Jq[j, i]
    return _solve_inplace(W, y, n)


_JQ_SOLVE = {"identity": _jq_identity, "diagonal": _jq_diagonal, "full": _jq_full}


def _fwd_law(f):
    def call(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
        return f(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out)

    return call


def registered(desc_class) -> bool:
    """True if `register_kernels` was called for this description class."""
    return desc_class in _KERNELS


def _impl(desc, what):
    if isinstance(desc, types.BaseNamedTuple) and desc.instance_class in _KERNELS:
        return _KERNELS[desc.instance_class][what]
    return None


def mech_ik(desc, p, R, q_out):  # pragma: no cover - resolved by numba
    """Compiled: actuated joints of the family of ``desc`` (see the module docstring)."""
    raise TypeError("mech_ik is only callable from compiled code")


def mech_jacobians(desc, p, R, q, Jx_out, Jq_out):  # pragma: no cover - resolved by numba
    """Compiled: J_x and J_q of the family of ``desc``."""
    raise TypeError("mech_jacobians is only callable from compiled code")


def mech_dynamics(desc, p, R, V, M_out, h_out):  # pragma: no cover - resolved by numba
    """Compiled: M and h of the family of ``desc``."""
    raise TypeError("mech_dynamics is only callable from compiled code")


def mech_state(desc, p, R, V, q, Jx_out, Jq_out, M_out, h_out):  # pragma: no cover - resolved by numba
    """Compiled: q, J_x, J_q, M and h of the family of ``desc`` at one state; False if a limb cannot close."""
    raise TypeError("mech_state is only callable from compiled code")


def mech_jq_solve(desc, Jq, y, W):  # pragma: no cover - resolved by numba
    """Compiled: y ← J_q⁻ᵀ y in place by the family's J_q structure (W (n, n) scratch); returns the pivot ratio."""
    raise TypeError("mech_jq_solve is only callable from compiled code")


@overload(mech_ik)
def _ov_ik(desc, p, R, q_out):
    return _impl(desc, "ik")


@overload(mech_jacobians)
def _ov_jac(desc, p, R, q, Jx_out, Jq_out):
    return _impl(desc, "jacobians")


@overload(mech_dynamics)
def _ov_dyn(desc, p, R, V, M_out, h_out):
    return _impl(desc, "dynamics")


@overload(mech_state)
def _ov_state(desc, p, R, V, q, Jx_out, Jq_out, M_out, h_out):
    return _impl(desc, "state")


@overload(mech_jq_solve)
def _ov_jq_solve(desc, Jq, y, W):
    return _impl(desc, "jq_solve")


# ----------------------------------------------------------------------------- control laws
_LAWS: dict = {}


def register_law(gains_class, law) -> None:
    """Bind a compiled control law to its gains class (see `mechanism.laws`).

    Parameters
    ----------
    gains_class : type
        A `collections.namedtuple` class used by this law only (its fields are the law's gains).
    law : numba dispatcher with the signature
        ``law(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out) -> float`` (see `mechanism.laws`;
        ``z`` is the law's state vector, updated in place, empty for a stateless law).
    """
    if not (isinstance(gains_class, type) and issubclass(gains_class, tuple) and hasattr(gains_class, "_fields")):
        raise TypeError("gains_class must be a namedtuple class")
    if not hasattr(law, "py_func"):
        raise TypeError("law must be a numba @njit function")
    _LAWS[gains_class] = _fwd_law(law)


def mech_law(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):  # pragma: no cover - resolved by numba
    """Compiled: the control law selected by the type of ``gains``."""
    raise TypeError("mech_law is only callable from compiled code")


@overload(mech_law)
def _ov_law(gains, desc, p, R, V, pd, Rd, Vd, Ad, e, ed, z, tau_out):
    if isinstance(gains, types.BaseNamedTuple) and gains.instance_class in _LAWS:
        return _LAWS[gains.instance_class]
    return None


# ----------------------------------------------------------------------------- environments
_ENVIRONMENTS: dict = {}


def _fwd_env(f):
    def call(env, idx, p, R, V, F, F_out):
        return f(env, idx, p, R, V, F, F_out)

    return call


def register_environment(env_class, wrench) -> None:
    """Bind a compiled environment to its description class (see `mechanism._force_loop`).

    Parameters
    ----------
    env_class : type
        A `collections.namedtuple` class used by this environment only.
    wrench : numba dispatcher with the signature ``wrench(env, idx, p, R, V, F, F_out) -> None``
        that writes F_out (m,) = F (m,) plus the environment's wrench on the platform at the
        embedded state (p, R, V), in the pose space's components.
    """
    if not (isinstance(env_class, type) and issubclass(env_class, tuple) and hasattr(env_class, "_fields")):
        raise TypeError("env_class must be a namedtuple class")
    if not hasattr(wrench, "py_func"):
        raise TypeError("wrench must be a numba @njit function")
    _ENVIRONMENTS[env_class] = _fwd_env(wrench)


def mech_env_wrench(env, idx, p, R, V, F, F_out):  # pragma: no cover - resolved by numba
    """Compiled: F_out = F + the wrench of ``env`` (None: no environment, F_out = F)."""
    raise TypeError("mech_env_wrench is only callable from compiled code")


def _no_env(env, idx, p, R, V, F, F_out):
    for i in range(F.shape[0]):
        F_out[i] = F[i]


@overload(mech_env_wrench)
def _ov_env(env, idx, p, R, V, F, F_out):
    if isinstance(env, types.NoneType):
        return _no_env
    if isinstance(env, types.BaseNamedTuple) and env.instance_class in _ENVIRONMENTS:
        return _ENVIRONMENTS[env.instance_class]
    return None
