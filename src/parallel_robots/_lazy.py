"""Lazy package namespaces (issue 15: a command imports only what it uses).

A package ``__init__`` lists its public names and the submodule each lives in; nothing
is imported until a name is first read (PEP 562 module ``__getattr__``), and the value
is then stored in the package so later reads cost nothing.  ``import parallel_robots``
therefore loads neither numba nor scipy, and ``parallel-robots info`` compiles nothing.

A public function named like the submodule that defines it (``dynamics.simulate``,
``differential.jacobian``) stays the function, as with eager imports: the import system
binds the submodule on its package after loading it, and the package's module class
replaces that binding by the function.

`KernelModule` does the same for a compiled-kernel module that a numpy-level module calls:
``_kernels = KernelModule(load)`` stands in for it until the first attribute read, when ``load``
imports the kernels (and numba) and rebinds the module's global name to the real module, so later
reads cost a plain global lookup.

`compile_once` gives a kernel the behaviour of ``njit([signature])`` (one compiled version, to which
every array a caller passes converts) at its first use rather than at import, so that a command
compiles only the explicit-signature kernels it calls.
"""

from __future__ import annotations

import importlib
import sys
import threading
import types

__all__ = ["attach", "KernelModule", "compile_once"]


class _LazyPackage(types.ModuleType):
    """Module class of a lazy package: keeps ``pkg.name`` the function when ``pkg/name.py`` defines ``name``."""

    def __setattr__(self, name, value):
        clash = self.__dict__.get("_lazy_clash", ())
        if name in clash and isinstance(value, types.ModuleType) and value.__name__ == f"{self.__name__}.{name}":
            value = getattr(value, name)
        super().__setattr__(name, value)


def attach(package: str, names: dict[str, str], submodules: tuple[str, ...] = ()):
    """Make ``package`` lazy: ``names`` maps a public name to its submodule (relative, e.g. ``".forward"``).

    ``submodules`` are the submodules the package exports by name (``pkg.rigid_body``); any other
    submodule is importable as an attribute too, as it was after the eager imports.  Returns the
    module's ``__getattr__`` and ``__dir__``.
    """
    mod = sys.modules[package]
    clash = frozenset(n for n, src in names.items() if src.lstrip(".") == n)
    mod.__dict__["_lazy_clash"] = clash
    if clash:
        mod.__class__ = _LazyPackage
    subs = frozenset(submodules)

    def __getattr__(name: str):
        src = names.get(name)
        if src is not None:
            value = getattr(importlib.import_module(src, package), name)
        elif name in subs or not name.startswith("__"):
            # any submodule, as after the eager imports (``pr.kinematics``, ``pr.stiffness``)
            try:
                value = importlib.import_module(f".{name}", package)
            except ModuleNotFoundError as exc:
                if exc.name != f"{package}.{name}":
                    raise
                raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        mod.__dict__[name] = value
        return value

    def __dir__():
        return sorted(set(mod.__dict__) | set(names) | subs)

    return __getattr__, __dir__


class KernelModule:
    """Stand-in for a compiled-kernel module until its first use (see the module docstring).

    ``load()`` imports the module, binds it to the caller's global name (``global _kernels;
    from . import _kernels``) and returns it; every attribute read of the stand-in goes through it.
    """

    __slots__ = ("_load",)

    def __init__(self, load):
        self._load = load

    def __getattr__(self, name: str):
        return getattr(self._load(), name)


def compile_once(kernel, signature):
    """Compile ``kernel`` (a numba dispatcher) for ``signature`` only, or load it from numba's cache; return it.

    Afterwards the dispatcher compiles nothing more: arguments of other array layouts or write
    flags convert to the signature's types, as with ``njit([signature])``.
    """
    with _COMPILE_ONCE:  # two threads' first calls: the second finds it compiled
        if tuple(signature.args) not in kernel.overloads:
            kernel.compile(signature)
        kernel.disable_compile()
    return kernel


_COMPILE_ONCE = threading.Lock()
