"""The import layers of ``feasibility`` and ``controllers``, read from the source.

Every module of both packages is parsed with :mod:`ast` and every ``import``
statement in it is collected, at module level and inside functions and
classes alike (an import inside a function is a dependency all the same; it
only hides from a module-level graph). Each module belongs to a layer:

0. the core (robot, box, dynamics, bounds, certified, interval, tbg,
   conditions, viable_set, errors, the private helpers, native);
1. :mod:`controllers` (control law, plant, simulator);
2. the simulated checks (:mod:`feasibility.verification`,
   :mod:`feasibility.scenarios`);
3. the paper's own material (:mod:`feasibility.paper`, :mod:`feasibility.table2`);
4. the commands (report, verify, cli, plotting, ``main`` of
   :mod:`feasibility.bounds`, and every ``if __name__ == "__main__":`` block).

A module may import its own layer and the layers below it; below the
commands, an import of the other package sits at module level. The modules
must not import each other in a cycle. The checker is run on small synthetic
sources too, so that it can be seen to fail.
"""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("feasibility", "controllers")

CORE, CONTROLLERS, SIMULATED, PAPER, COMMANDS = range(5)
LAYER_NAMES = {CORE: "core", CONTROLLERS: "controllers", SIMULATED: "simulated checks", PAPER: "paper",
               COMMANDS: "commands"}

#: Module (or package: it covers its submodules) -> layer. The longest entry
#: that is the module's name or a dotted prefix of it wins.
LAYERS: dict[str, int] = {
    "feasibility": CORE,  # the package's __init__ only: its submodules are listed below
    "feasibility._arrays": CORE,
    "feasibility._json": CORE,
    "feasibility._signals": CORE,
    "feasibility.errors": CORE,
    "feasibility.box": CORE,
    "feasibility.robot": CORE,
    "feasibility.native": CORE,
    "feasibility.cache": CORE,
    "feasibility.dynamics": CORE,
    "feasibility.bounds": CORE,
    "feasibility.interval": CORE,
    "feasibility.certified": CORE,
    "feasibility.symmetry": CORE,
    "feasibility.tbg": CORE,
    "feasibility.problem": CORE,
    "feasibility.conditions": CORE,
    "feasibility.diagnosis": CORE,
    "feasibility.output": CORE,
    "feasibility.chattering": CORE,
    "feasibility.viable_set": CORE,
    "controllers": CONTROLLERS,
    "feasibility.verification": SIMULATED,
    "feasibility.scenarios": SIMULATED,
    "feasibility.yecao_authors": SIMULATED,
    "feasibility.campaign": SIMULATED,
    "feasibility.campaign.cli": COMMANDS,
    "feasibility.campaign.__main__": COMMANDS,
    "feasibility.paper": PAPER,
    "feasibility.cli": COMMANDS,
    "feasibility.report": COMMANDS,
    "feasibility.verify": COMMANDS,
    "feasibility.plotting": COMMANDS,
}

#: (module, top-level function) -> layer, for a command that lives beside the
#: code it runs.
FUNCTION_LAYERS: dict[tuple[str, str], int] = {
    ("feasibility.bounds", "main"): COMMANDS,
    ("feasibility.native", "main"): COMMANDS,
}

#: Stands for the ``if __name__ == "__main__":`` block of a module: it runs only
#: when the module is a command, so it belongs to the commands' layer.
MAIN_GUARD = "<__main__>"

#: Modules whose violations are known and owned elsewhere (module -> reason).
KNOWN_VIOLATIONS: dict[str, str] = {}


@dataclass(frozen=True)
class Import:
    """One import statement: who imports what, where."""

    module: str
    target: str
    line: int
    function: str | None


def layer_of(module: str, function: str | None = None) -> int | None:
    """The layer of ``module`` (of its top-level ``function`` if that has its own), ``None`` if unmapped."""
    if function == MAIN_GUARD:
        return COMMANDS
    if function is not None and (module, function) in FUNCTION_LAYERS:
        return FUNCTION_LAYERS[(module, function)]
    best: str | None = None
    for name in LAYERS:
        if name == "feasibility" and module != "feasibility":
            continue  # the package entry does not cover unlisted submodules
        if (module == name or module.startswith(name + ".")) and (best is None or len(name) > len(best)):
            best = name
    return None if best is None else LAYERS[best]


def modules_in(root: Path) -> dict[str, Path]:
    """Every module of :data:`PACKAGES` under ``root``: dotted name -> file."""
    found: dict[str, Path] = {}
    for pkg in PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(parts)] = path
    return found


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    if node.level > 1:
        base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _is_main_guard(node: ast.AST) -> bool:
    """``if __name__ == "__main__":`` (the code that runs a module as a script)."""
    return (
        isinstance(node, ast.If) and isinstance(node.test, ast.Compare) and isinstance(node.test.left, ast.Name)
        and node.test.left.id == "__name__" and len(node.test.comparators) == 1
        and isinstance(node.test.comparators[0], ast.Constant) and node.test.comparators[0].value == "__main__"
    )


def imports_of(module: str, source: str, known: set[str], is_package: bool = False) -> list[Import]:
    """The imports of one module's source that name a module of :data:`PACKAGES`.

    ``from pkg import name`` counts as an import of ``pkg.name`` when that is a
    module in ``known``, else of ``pkg``.
    """
    found: list[Import] = []

    def visit(node: ast.AST, function: str | None) -> None:
        for child in ast.iter_child_nodes(node):
            inner = function
            if function is None and isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                inner = child.name
            elif function is None and _is_main_guard(child):
                inner = MAIN_GUARD
            if isinstance(child, ast.Import):
                for alias in child.names:
                    found.append(Import(module, alias.name, child.lineno, function))
            elif isinstance(child, ast.ImportFrom):
                base = _resolve(module, is_package, child)
                for alias in child.names:
                    sub = f"{base}.{alias.name}"
                    found.append(Import(module, sub if sub in known else base, child.lineno, function))
            visit(child, inner)

    visit(ast.parse(source), None)
    return [imp for imp in found if imp.target.split(".")[0] in PACKAGES]


def layer_violations(imports: list[Import]) -> list[str]:
    """One line per import against the layers.

    That is an import of a higher layer, an import of or from a module without
    a layer, and an import of the other package inside a function outside the
    commands (the dependency between the packages is stated at module level,
    where it can be seen; commands may defer what only one option needs).
    """
    out = []
    for imp in imports:
        src, dst = layer_of(imp.module, imp.function), layer_of(imp.target)
        where = f"{imp.module}:{imp.line}" + (f" (in {imp.function})" if imp.function else "")
        if src is None:
            out.append(f"{where}: {imp.module} has no layer; add it to LAYERS in tests/test_layers.py")
        elif dst is None:
            out.append(f"{where}: imports {imp.target}, which has no layer; add it to LAYERS")
        elif dst > src:
            out.append(f"{where}: {LAYER_NAMES[src]} imports {imp.target} ({LAYER_NAMES[dst]}), a higher layer")
        elif (imp.function is not None and src != COMMANDS
              and imp.module.split(".")[0] != imp.target.split(".")[0]):
            out.append(f"{where}: imports {imp.target} inside a function; import the other package at module level")
    return list(dict.fromkeys(out))  # one line per statement, not per imported name


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module, or with a self-import (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    result: list[list[str]] = []
    counter = [0]

    def strongconnect(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                strongconnect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in edges.get(v, ()):
                result.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            strongconnect(v)
    return result


def _all_imports(root: Path = ROOT) -> dict[str, list[Import]]:
    mods = modules_in(root)
    known = set(mods)
    return {
        name: imports_of(name, path.read_text(), known, is_package=path.name == "__init__.py")
        for name, path in mods.items()
    }


ALL = _all_imports()


# ---------------------------------------------------------------------------
# The checker on synthetic sources (it can fail)
# ---------------------------------------------------------------------------


def test_checker_sees_an_upward_import_inside_a_function() -> None:
    src = textwrap.dedent("""
        from .box import ConstraintBox

        def solve():
            from controllers import Simulator
            return Simulator
    """)
    imps = imports_of("feasibility.conditions", src, {"feasibility.box", "controllers"})
    assert [(i.target, i.function) for i in imps] == [("feasibility.box", None), ("controllers", "solve")]
    found = layer_violations(imps)
    assert len(found) == 1 and "feasibility.conditions:5 (in solve)" in found[0] and "controllers" in found[0]


def test_checker_wants_the_other_package_at_module_level() -> None:
    src = "def run():\n    from controllers import Simulator\n"
    inside = imports_of("feasibility.scenarios", src, {"controllers"})
    found = layer_violations(inside)
    assert len(found) == 1 and "inside a function" in found[0]
    # the same import at module level, or inside a command, is in order
    assert not layer_violations(imports_of("feasibility.scenarios", "from controllers import Simulator\n", {"controllers"}))
    assert not layer_violations(imports_of("feasibility.verify", src, {"controllers"}))


def test_checker_resolves_relative_imports_and_submodules() -> None:
    src = "from . import conditions, paper\nfrom ..feasibility import box\nfrom .errors import InputError\n"
    known = {"feasibility.conditions", "feasibility.box", "feasibility.errors"}
    targets = [i.target for i in imports_of("feasibility.report", src, known)]
    # "paper" is no module in `known`, so it names an attribute of the package
    assert targets == ["feasibility.conditions", "feasibility", "feasibility.box", "feasibility.errors"]
    pkg = [i.target for i in imports_of("controllers", "from .abf import X\n", {"controllers.abf"}, is_package=True)]
    assert pkg == ["controllers.abf"]


def test_checker_maps_a_command_function_and_unknown_modules() -> None:
    assert layer_of("feasibility.bounds") == CORE
    assert layer_of("feasibility.bounds", "main") == COMMANDS
    guarded = imports_of("feasibility.tbg", 'if __name__ == "__main__":\n    from .cli import run_cli\n', {"feasibility.cli"})
    assert [i.function for i in guarded] == [MAIN_GUARD] and not layer_violations(guarded)
    assert layer_of("feasibility.paper.audit") == PAPER
    assert layer_of("controllers.simulator") == CONTROLLERS
    assert layer_of("feasibility.something_new") is None
    found = layer_violations([Import("feasibility.something_new", "feasibility.box", 1, None)])
    assert len(found) == 1 and "has no layer" in found[0]


def test_cycle_finder_on_a_small_graph() -> None:
    # a -> b -> c -> a is one cycle, d -> d a self-import, e alone is none
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a", "e"}, "d": {"d"}, "e": set()}
    assert cycles(edges) == [["a", "b", "c"], ["d"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


# ---------------------------------------------------------------------------
# The packages themselves
# ---------------------------------------------------------------------------


def test_every_module_has_a_layer() -> None:
    missing = sorted(m for m in ALL if layer_of(m) is None)
    assert not missing, f"modules without a layer (add them to LAYERS): {missing}"


@pytest.mark.parametrize("module", sorted(ALL))
def test_imports_follow_the_layers(module: str) -> None:
    if module in KNOWN_VIOLATIONS:
        pytest.xfail(KNOWN_VIOLATIONS[module])
    found = layer_violations(ALL[module])
    assert not found, "\n".join(found)


def test_no_import_cycle_between_modules() -> None:
    # a command that lives beside the code it runs (FUNCTION_LAYERS, a __main__ block) runs only as a
    # command, after every module it names has loaded: its imports are the commands layer's, not the module's
    edges: dict[str, set[str]] = {m: set() for m in ALL}
    for m, imps in ALL.items():
        edges[m] |= {i.target for i in imps if i.target in ALL
                     and (i.function is None or layer_of(m, i.function) == layer_of(m))}
    found = cycles(edges)
    assert not found, f"import cycles: {found}"


def _fresh(code: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)


def test_import_controllers_in_a_fresh_interpreter() -> None:
    res = _fresh("import controllers; print(controllers.Simulator.__module__)")
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "controllers.simulator"


def test_the_core_does_not_import_controllers() -> None:
    core = sorted(m for m in ALL if layer_of(m) == CORE)
    code = (
        "import importlib, sys\n"
        f"for m in {core!r}:\n"
        "    importlib.import_module(m)\n"
        "    assert 'controllers' not in sys.modules, m\n"
        "print(len(sys.modules))\n"
    )
    res = _fresh(code)
    assert res.returncode == 0, res.stderr


def test_package_exports_come_from_the_core() -> None:
    import feasibility

    exports = feasibility._EXPORTS
    assert set(feasibility.__all__) == {"__version__"} | set(exports)
    for name, mod in exports.items():
        assert layer_of(f"feasibility.{mod}") == CORE, (name, mod)
        obj = getattr(feasibility, name)
        # the object is the one its module defines (not a copy, not a wrapper)
        assert obj is getattr(__import__(f"feasibility.{mod}", fromlist=[name]), name)
    with pytest.raises(AttributeError, match="no attribute 'Simulator'"):
        feasibility.Simulator  # noqa: B018
