"""The package as a stack (issue 35): no import cycle and no private name imported across
modules, function-level imports included (import-linter's layers contract, run by `.ci/run`,
checks the order of the layers); plotting chooses no backend on import."""

import ast
import subprocess
import sys
from pathlib import Path


SRC = Path(__file__).resolve().parents[1] / "src"


def _modules():
    out = {}
    for f in sorted((SRC / "gearwalk").rglob("*.py")):
        parts = list(f.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def _from_module(name, f, node):
    """The module an ``ast.ImportFrom`` in module ``name`` (file ``f``) imports from."""
    if not node.level:
        return node.module or ""
    pkg = name.split(".") if f.name == "__init__.py" else name.split(".")[:-1]
    base = pkg[:len(pkg) - node.level + 1]  # relative: from the module's package up
    return ".".join(base + ([node.module] if node.module else []))


def _imports(mods):
    """``{module: [(imported module, name, line)]}`` of every import of a gearwalk module,
    at any depth of the code (function-level imports included)."""
    out = {}
    for name, f in mods.items():
        found = []
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom):
                module = _from_module(name, f, node)
                if not module.startswith("gearwalk"):
                    continue
                for a in node.names:
                    sub = f"{module}.{a.name}"
                    found.append((sub if sub in mods else module, a.name, node.lineno))
            elif isinstance(node, ast.Import):
                found += [(a.name, None, node.lineno) for a in node.names
                          if a.name.startswith("gearwalk")]
        out[name] = found
    return out


def test_no_private_name_is_imported_across_modules():
    mods = _modules()
    bad = [f"{m} l.{line}: {name} from {target}" for m, imps in _imports(mods).items()
           for target, name, line in imps
           if name and name.startswith("_") and not name.startswith("__") and target != m]
    assert bad == []


def test_no_private_name_of_another_module_is_used():
    """``module._name`` on a gearwalk module imported by name (``from .. import sets``;
    ``sets._folder()`` was one) is a private cross-import too."""
    mods = _modules()
    bad = []
    for m, f in mods.items():
        tree = ast.parse(f.read_text())
        names = {}  # local name -> the gearwalk module it is
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                base = _from_module(m, f, node)
                for a in node.names:
                    if f"{base}.{a.name}" in mods:
                        names[a.asname or a.name] = f"{base}.{a.name}"
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name in mods and a.asname:
                        names[a.asname] = a.name
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in names and node.attr.startswith("_")
                    and not node.attr.startswith("__") and names[node.value.id] != m):
                bad.append(f"{m} l.{node.lineno}: {node.value.id}.{node.attr}")
    assert bad == []


def test_the_import_graph_has_no_cycle():
    mods = _modules()
    graph = {m: {t for t, _, _ in imps if t in mods and t != m}
             for m, imps in _imports(mods).items()}
    # a package's __init__ re-exporting its own modules is not a cycle of the stack
    for m in graph:
        graph[m] = {t for t in graph[m] if not (m in mods and t.startswith(m + "."))}
    seen, stack, cycles = {}, [], []

    def visit(m):
        seen[m] = 1
        stack.append(m)
        for t in sorted(graph[m]):
            if seen.get(t) == 1:
                cycles.append(stack[stack.index(t):] + [t])
            elif t not in seen:
                visit(t)
        stack.pop()
        seen[m] = 2

    for m in sorted(graph):
        if m not in seen:
            visit(m)
    assert cycles == []


def test_importing_the_figures_leaves_matplotlibs_backend_alone():
    code = ("import matplotlib; before = matplotlib.get_backend(); "
            "import gearwalk.presentation.plotting, gearwalk.runplots, gearwalk; "
            "gearwalk.simulate; print(before == matplotlib.get_backend(), "
            "matplotlib.rcParams['backend'])")
    env = {"MPLBACKEND": "svg", "PATH": "/usr/bin:/bin"}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["True", "svg"]
