"""Meta-test of the package's import structure (issue 14: no import cycles, no private names across packages).

Every module of ``src/parallel_robots`` is parsed with :mod:`ast` (nothing is imported), and its
``import`` statements are resolved to the modules they load:

* ``import parallel_robots.a.b`` and ``from .a import b`` (``b`` a submodule) load ``a.b``;
* ``from .a import name`` where ``a`` is a lazy package (``_lazy.attach``) loads the submodule that
  ``a``'s ``_LAZY`` table names for ``name``, because reading the attribute imports it at once;
* any other ``from .a import name`` loads ``a`` itself.

An import is **module level** when it runs while the module is being imported: at the top, or in
a class body, ``if``/``try``/``with`` block at the top.  It is **lazy** when it sits inside a
function (it runs at the first call).  Imports under ``if TYPE_CHECKING:`` never run and are
ignored; imports by string (``importlib.import_module``, the registry's dotted names) are dynamic
and not part of the graph.

Rules checked:

1. **No cycle of module-level imports** between the package's modules (a strongly connected
   component of more than one module in the module-level graph).  Such a cycle makes the result
   of ``import`` depend on which module is imported first.
2. **No import cycle at all, lazy imports included** (a strongly connected component of the graph
   of all imports).  A function-level import that only hides a cycle is still a cycle of the design.
3. **No private name across top-level subpackages.**  A name is private when it starts with an
   underscore (``from ..dynamics.simulate import _limits``, ``kernels_module._rk4_core``); a module is
   private when a part of its dotted path below ``parallel_robots`` does (``kinematics._common``).
   Private names and private modules may be used only inside their own top-level subpackage
   (``control._kernels`` by ``control.motion``), with two exceptions:

   * modules at the package root (``parallel_robots._validation``, ``_files``, ``_progress``,
     ``_schema``, ``_lazy``, ``_robotfile``) and the root package itself: they are the shared
     infrastructure of every layer, private to the distribution but not to one subpackage;
   * **compiled-kernel modules** (``_kernels``, ``_force_kernels``, ``_family_kernels``, ...: a private
     module that imports numba at module level) are the compiled layer of their subpackage.  A numba kernel
     can call only other compiled functions, so the kernels of a higher layer must import those of a
     lower one: the *public* names of a kernel module (``spatial._kernels.so3_log_into``) are its
     subpackage's compiled API and may be imported anywhere; its underscore names may not.

   Dunder names (``__version__``) are not private.  Access through a module alias
   (``from ..kinematics import _kernels as K``; ``K._jacobian_rows``) counts the same as a direct import.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import parallel_robots

ROOT = Path(parallel_robots.__file__).resolve().parent
PKG = "parallel_robots"


@dataclass(frozen=True)
class Import:
    """One resolved import: ``source`` loads ``target``, reading ``names`` from module ``origin``.

    ``origin`` is the module written in the statement; it differs from ``target`` for a name read
    from a lazy package's namespace (``from ..mechanism import register_kernels``): the graph
    follows ``target``, privacy is judged on ``origin`` (the package's public namespace).
    """

    source: str
    target: str
    names: tuple[str, ...]
    lazy: bool
    line: int
    origin: str = ""

    @property
    def via(self) -> str:
        return self.origin or self.target


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}


MODULES = _modules()
TREES = {name: ast.parse(path.read_text(encoding="utf-8"), str(path)) for name, path in MODULES.items()}


def _is_package(name: str) -> bool:
    return MODULES.get(name, Path()).name == "__init__.py"


def _lazy_table(package: str) -> dict[str, str]:
    """The ``_LAZY`` name → submodule table of a lazy package's ``__init__`` (empty if none)."""
    for node in TREES[package].body:
        if isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "_LAZY" for t in node.targets):
            table = ast.literal_eval(node.value)
            return {k: package + v if v.startswith(".") else v for k, v in table.items()}
    return {}


LAZY = {name: _lazy_table(name) for name in MODULES if _is_package(name)}


def _resolve_from(module: str, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if _is_package(module) else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _walk(module: str, body, lazy: bool, out: list[Import], aliases: dict[str, str]):
    for node in body:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            _walk(module, node.orelse, lazy, out, aliases)
            continue
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith(PKG):
                    out.append(Import(module, a.name, (), lazy, node.lineno))
                    if a.asname:
                        aliases[a.asname] = a.name
        elif isinstance(node, ast.ImportFrom):
            base = _resolve_from(module, node)
            if not base.startswith(PKG):
                continue
            for a in node.names:
                sub = f"{base}.{a.name}"
                if sub in MODULES:
                    out.append(Import(module, sub, (), lazy, node.lineno))
                    aliases[a.asname or a.name] = sub
                elif a.name in LAZY.get(base, {}):
                    out.append(Import(module, LAZY[base][a.name], (a.name,), lazy, node.lineno, base))
                else:
                    out.append(Import(module, base, (a.name,), lazy, node.lineno))
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            _walk(module, node.body if isinstance(node.body, list) else [], True, out, aliases)
        else:
            for field in ("body", "orelse", "finalbody", "handlers"):
                sub = getattr(node, field, None)
                if isinstance(sub, list):
                    _walk(module, sub, lazy, out, aliases)
            for case in getattr(node, "cases", ()):
                _walk(module, case.body, lazy, out, aliases)


def _imports() -> tuple[list[Import], dict[str, dict[str, str]]]:
    found, aliases = [], {}
    for module, tree in TREES.items():
        aliases[module] = {}
        _walk(module, tree.body, False, found, aliases[module])
    return found, aliases


IMPORTS, ALIASES = _imports()


def _top(module: str) -> str:
    """The top-level subpackage (or root module) of ``parallel_robots`` that ``module`` belongs to."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def _is_root_infrastructure(module: str) -> bool:
    parts = module.split(".")
    return len(parts) == 2 and parts[1].startswith("_")


def _is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def _is_kernel_module(module: str) -> bool:
    """A compiled-kernel module: it imports numba at module level (``from numba import njit``)."""
    for node in TREES.get(module, ast.Module(body=[])).body:
        if isinstance(node, ast.Import) and any(a.name.split(".")[0] == "numba" for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").split(".")[0] == "numba":
            return True
    return False


def _private_path(module: str) -> bool:
    """A private module other subpackages may not import (kernel modules are their package's compiled API)."""
    parts = module.split(".")[1:]
    private = [i for i, p in enumerate(parts) if _is_private(p)]
    if not private:
        return False
    return not (private == [len(parts) - 1] and _is_kernel_module(module))


def _shared(source: str, target: str) -> bool:
    """True when ``source`` may use private names of ``target``: same subpackage, or root infrastructure."""
    return _top(source) == _top(target) or _is_root_infrastructure(target) or target == PKG


def private_imports() -> list[str]:
    """Every private name or private module used outside its own top-level subpackage."""
    bad = []
    for imp in IMPORTS:
        if _shared(imp.source, imp.via):
            continue
        names = [n for n in imp.names if _is_private(n)]
        if _private_path(imp.via) or names:
            what = f"{imp.via}" + (f" import {', '.join(names)}" if names else "")
            bad.append(f"{imp.source}:{imp.line} uses {what}")
    for module, tree in TREES.items():
        alias = ALIASES[module]
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and _is_private(node.attr)
                    and isinstance(node.value, ast.Name) and node.value.id in alias):
                target = alias[node.value.id]
                if not _shared(module, target):
                    bad.append(f"{module}:{node.lineno} uses {target}.{node.attr}")
    return sorted(set(bad))


def _graph(include_lazy: bool) -> dict[str, set[str]]:
    g: dict[str, set[str]] = {m: set() for m in MODULES}
    for imp in IMPORTS:
        if imp.target in MODULES and imp.target != imp.source and (include_lazy or not imp.lazy):
            g[imp.source].add(imp.target)
    return g


def _sccs(g: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one node (Tarjan, iterative)."""
    index, low, on, stack, out, counter = {}, {}, set(), [], [], [0]
    for root in sorted(g):
        if root in index:
            continue
        work = [(root, iter(sorted(g[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(g[w]))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return sorted(out)


def module_level_cycles() -> list[list[str]]:
    """Groups of modules that import each other, directly or through others, at import time."""
    return _sccs(_graph(include_lazy=False))


def all_cycles() -> list[str]:
    """Import cycles counting function-level (lazy) imports, each listed with its edges."""
    g = _graph(include_lazy=True)
    lazy = {(i.source, i.target) for i in IMPORTS if i.lazy} - {(i.source, i.target) for i in IMPORTS if not i.lazy}
    out = []
    for comp in _sccs(g):
        edges = [f"{a} -> {b}" + (" (lazy)" if (a, b) in lazy else "") for a in comp for b in sorted(g[a])
                 if b in comp]
        out.append("; ".join(edges))
    return out


def test_the_parser_sees_the_package():
    # the graph is built from real files: a known module-level and a known lazy import are found
    assert len(MODULES) > 80
    assert any(i.source == f"{PKG}.kinematics.forward" and i.target == f"{PKG}.model.robot" and not i.lazy
               for i in IMPORTS)
    assert any(i.lazy for i in IMPORTS)
    # the lazy table of a package is read, so `from ..dynamics import simulate` resolves to the module
    assert LAZY[f"{PKG}.dynamics"]["simulate"] == f"{PKG}.dynamics.simulate"


def test_cycle_finder_finds_a_known_cycle():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": {"e"}}
    assert _sccs(g) == [["a", "b", "c"]]


def test_privacy_rule():
    assert _private_path(f"{PKG}.kinematics._common") and not _private_path(f"{PKG}.spatial._kernels")
    assert _is_kernel_module(f"{PKG}.dynamics._kernels") and not _is_kernel_module(f"{PKG}.kinematics._common")
    assert _shared(f"{PKG}.control.motion", f"{PKG}.control._kernels")
    assert _shared(f"{PKG}.report.html", f"{PKG}._validation") and _shared(f"{PKG}.cli", PKG)
    assert not _shared(f"{PKG}.control.motion", f"{PKG}.dynamics.simulate")
    assert not _is_private("__version__") and _is_private("_limits")


def test_no_module_level_import_cycles():
    cycles = module_level_cycles()
    assert not cycles, "module-level import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_no_import_cycles_even_lazy():
    cycles = all_cycles()
    assert not cycles, "import cycles (lazy imports included):\n" + "\n".join(cycles)


def test_no_private_names_across_subpackages():
    bad = private_imports()
    assert not bad, "private names used outside their subpackage:\n" + "\n".join(bad)


def test_import_and_info_load_no_numba():
    # issue 15: `import parallel_robots`, the spatial and validation modules and `parallel-robots info` on a
    # Stewart-Gough robot import neither numba nor scipy (their import alone costs more than the 0.5 s target);
    # an eager `from numba import njit` or `from . import _kernels` at module level on that path fails here
    import subprocess
    import sys

    examples = Path(__file__).resolve().parents[2] / "examples"  # the checkout's, also when installed
    script = (
        "import contextlib, io, sys\n"
        "import parallel_robots\n"
        "import parallel_robots._validation, parallel_robots.spatial.so3, parallel_robots.spatial.se3\n"
        "import parallel_robots.spatial.euler, parallel_robots.spatial.quaternion\n"
        "heavy = lambda: sorted(m for m in ('numba', 'scipy') if m in sys.modules)\n"
        "assert not heavy(), ('import', heavy())\n"
        "from parallel_robots.cli import main\n"
        "for argv in (['info'], ['info', '--json'], ['info', sys.argv[1]]):\n"
        "    with contextlib.redirect_stdout(io.StringIO()) as out:\n"
        "        assert main(argv) == 0, argv\n"
        "    assert not heavy(), (argv, heavy())\n"
        "assert 'pitch-roll-yaw' in out.getvalue()\n"
        # the kernels still load when a function needs them, and rebind the stand-in to the module
        "from parallel_robots.spatial import so3\n"
        "assert abs(so3.log(so3.rot_z(0.5))[2] - 0.5) < 1e-15 and 'numba' in sys.modules\n"
        "assert so3._kernels is sys.modules['parallel_robots.spatial._kernels']\n"
    )
    r = subprocess.run([sys.executable, "-c", script, str(examples / "three_six.toml")], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr


def test_family_files_load_only_the_kernels_their_checks_call():
    # issue 15, family robot files: the architectures import no numba and no scipy; loading a 6-RUS, spherical
    # 3-RUS or 3-RPR file calls the family's IK and Jacobian kernels (its home-pose checks, §3.2, §4.5: the
    # kernels are their one implementation, so numba loads), but imports none of the layers it does not use
    # (the Stewart-Gough simulation and FK kernels, the assembly-mode solvers, the mechanism layer), and
    # `info` on every family file (Delta included) loads none of the FK or dynamics kernels.  An eager
    # `from ..dynamics.simulate import ...`, `from . import _kernels` or `from ._rus_fk_all import ...` at
    # module level fails here.
    import subprocess
    import sys

    examples = Path(__file__).resolve().parents[2] / "examples"
    script = (
        "import contextlib, io, json, sys\n"
        "import parallel_robots.architectures, parallel_robots.architectures.io, parallel_robots.architectures.delta\n"
        "import parallel_robots.architectures.mjcf\n"
        "loaded = lambda *names: sorted(m for m in names if m in sys.modules)\n"
        "assert not loaded('numba', 'scipy'), ('import', loaded('numba', 'scipy'))\n"
        "P = 'parallel_robots.'\n"
        "solvers = [P + m for m in ('kinematics.assembly', 'architectures._rus_fk_all',\n"
        "                           'architectures._spherical_fk')]\n"
        "unused = solvers + [P + m for m in ('dynamics.simulate', 'dynamics._kernels', 'kinematics.forward',\n"
        "                                   'mechanism', 'architectures._delta_kernels')]\n"
        "from parallel_robots.model import load_robot\n"
        "files = {n: f'{sys.argv[1]}/{n}.toml' for n in ('rus_hexapod', 'spherical_3rus', 'planar_3rpr', 'delta')}\n"
        "robots = {n: load_robot(files[n]) for n in ('rus_hexapod', 'spherical_3rus', 'planar_3rpr')}\n"
        "assert 'numba' in sys.modules and not loaded(*unused), ('load', loaded(*unused))\n"
        "from parallel_robots.cli import main\n"
        "for n, f in files.items():\n"
        "    with contextlib.redirect_stdout(io.StringIO()) as out:\n"
        "        assert main(['info', '--json', f]) == 0, n\n"
        "    d = json.loads(out.getvalue())\n"
        "    if n in robots:  # the table shows the model's own home joint values\n"
        "        r = robots[n]\n"
        "        home = r.home_leg_lengths if n == 'planar_3rpr' else r.home_crank_angles\n"
        "        assert d.get('home_leg_lengths', d.get('home_crank_angles')) == home.tolist(), n\n"
        "    assert not loaded(*solvers), (n, loaded(*solvers))\n"
        "from parallel_robots.architectures import _delta_kernels as DK, _kernels as K\n"
        "assert K.rus_ik_batch.overloads and K.rpr_jacobians_batch.overloads and DK.delta_ik_batch.overloads\n"
        "never = [getattr(K, k) for k in ('rus_fk_newton', 'rus_fk_track', 'rus_dynamics_batch', 'rpr_fk_newton',\n"
        "         'rpr_fk_track', 'rpr_dynamics_batch')]\n"
        "never += [getattr(DK, k) for k in ('delta_fk_newton', 'delta_fk_track', 'delta_dynamics_batch')]\n"
        "assert not [k.__name__ for k in never if k.overloads], [k.__name__ for k in never if k.overloads]\n"
    )
    r = subprocess.run([sys.executable, "-c", script, str(examples)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
