"""The modules form no circle of imports, each layer imports only from those below it, no module but the CLI imports
another of ghgg inside a function, and README's Layout lists the modules in an order that each imports only above.

Every `from ghgg... import` / `import ghgg...` counts, at module level or inside a function (a lazy import does
not make a circle harmless); imports under `if TYPE_CHECKING:` do not run and are left out.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "ghgg"


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


# bottom to top; the package itself (ghgg/__init__.py: the version, Gymnasium registration) and the CLI sit on top
LAYERS = ("ghgg.core", "ghgg.envs", "ghgg.training", "ghgg.runs", "ghgg.analysis")


def layer(module: str) -> int:
    return next((i for i, name in enumerate(LAYERS) if module == name or module.startswith(name + ".")), len(LAYERS))


def import_graph(inside_functions_only: bool = False) -> dict[str, set[str]]:
    """{module: the ghgg modules it imports}; `from ghgg.x import y` counts as ghgg.x.y where that is a module."""
    modules = {module_name(p): p for p in PACKAGE.rglob("*.py")}

    def resolve(name: str) -> str | None:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text())
        skipped = {id(node) for block in ast.walk(tree) if isinstance(block, ast.If)
                   and "TYPE_CHECKING" in ast.unparse(block.test) for node in ast.walk(block)}
        if inside_functions_only:
            skipped |= {id(statement) for statement in tree.body}  # module-level statements themselves
            skipped |= {id(node) for block in tree.body if not isinstance(block, (ast.FunctionDef, ast.ClassDef))
                        for node in ast.walk(block)}
        targets = set()
        for node in ast.walk(tree):
            if id(node) in skipped:
                continue
            if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").split(".")[0] == "ghgg":
                targets |= {resolve(f"{node.module}.{alias.name}") for alias in node.names}
            elif isinstance(node, ast.Import):
                targets |= {resolve(alias.name) for alias in node.names if alias.name.split(".")[0] == "ghgg"}
        graph[name] = {t for t in targets if t and t != name}
    return graph


def test_no_module_imports_itself_through_others():
    graph = import_graph()
    assert "ghgg.training.loop" in graph["ghgg.cli"]  # the analysis sees function-level imports

    def circle_from(start: str) -> list[str] | None:
        stack = [(start, [start])]
        seen = set()
        while stack:
            here, path = stack.pop()
            for other in graph[here]:
                if other == start:
                    return path + [start]
                if other not in seen:
                    seen.add(other)
                    stack.append((other, path + [other]))
        return None

    circles = [circle for module in sorted(graph) if (circle := circle_from(module))]
    assert not circles, " ; ".join(" -> ".join(circle) for circle in circles)


def test_readme_layout_lists_every_module_once_each_below_what_it_imports():
    layout = (ROOT / "README.md").read_text().split("## Layout", 1)[1].split("```")[1]
    listed = [line.split()[0] for line in layout.splitlines() if line.startswith("src/ghgg/")]
    order = ["ghgg." + entry[len("src/ghgg/"):-len(".py")].replace("/", ".") for entry in listed]
    graph = import_graph()
    packages = {module_name(path) for path in PACKAGE.rglob("__init__.py")}
    assert sorted(order) == sorted(set(graph) - packages)  # the packages' __init__ files aside
    position = {name: i for i, name in enumerate(order)}
    above = [(module, other) for module in order for other in graph[module]
             if other in position and position[other] > position[module]]
    assert not above, f"imports of modules listed below: {above}"


def test_each_layer_imports_only_from_the_layers_below_it():
    graph = import_graph()
    assert layer("ghgg.core.agent") == 0 and layer("ghgg.cli") == len(LAYERS)
    upward = [(module, other) for module, imported in sorted(graph.items()) for other in sorted(imported)
              if layer(other) > layer(module) and other != "ghgg"]  # `from ghgg import __version__` is the version
    assert not upward, f"imports from a higher layer: {upward}"


def test_only_the_edges_import_ghgg_modules_inside_functions():
    """A function-level import hides a dependency from the reader. The edges' are there to keep them fast: the CLI's
    (`--help`) and `ghgg.register_scene`'s (`import ghgg` reads no scene file and imports no scipy)."""
    lazy = {module: imported for module, imported in import_graph(inside_functions_only=True).items()
            if imported and module not in ("ghgg.cli", "ghgg")}
    assert import_graph(inside_functions_only=True)["ghgg.cli"]  # the analysis sees the CLI's lazy imports
    assert not lazy, f"imports inside functions: {lazy}"
