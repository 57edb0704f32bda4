"""The package's layout (issue 22): no import cycles, no module importing another's private
names, and each optional dependency imported by the one module its extra is for."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "python" / "trical"

#: the optional dependencies (pyproject's extras) and the one module that may import each
EXTRAS = {"matplotlib": "report.py", "PIL": "report.py", "serial": "capture.py",
          "pymavlink": "flightlog.py", "pyulog": "flightlog.py"}


def modules():
    """{dotted name: (path, is a package)} of every module of the package."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        package = parts[-1] == "__init__"
        out[".".join(parts[:-1] if package else parts)] = (path, package)
    return out


def runtime_imports(tree):
    """The import statements that run (those under ``if TYPE_CHECKING:`` do not)."""
    def walk(nodes):
        for node in nodes:
            if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
                continue
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                yield node
            yield from walk([n for n in ast.iter_child_nodes(node) if isinstance(n, ast.stmt)])
    yield from walk(tree.body)


def graph():
    """{module: (the package's modules it imports, [(module imported from, name)])}."""
    mods = modules()
    out = {}
    for name, (path, package) in mods.items():
        here = name if package else name.rsplit(".", 1)[0]
        deps, names = set(), []
        for node in runtime_imports(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name in mods)
                continue
            base = node.module or ""
            if node.level:
                base = ".".join(here.split(".")[:len(here.split(".")) - node.level + 1] + ([base] if base else []))
            for a in node.names:
                if base == "trical" and a.name == "_trical":  # the C extension: it imports nothing of ours
                    continue
                if f"{base}.{a.name}" in mods:
                    deps.add(f"{base}.{a.name}")
                elif base in mods:
                    deps.add(base)
                    names.append((base, a.name))
        deps.discard(name)
        out[name] = (deps, names)
    return out


def test_no_import_cycles():
    g = {k: deps for k, (deps, _) in graph().items()}
    done, path = set(), []

    def visit(m):
        if m in path:
            raise AssertionError("import cycle: " + " -> ".join(path[path.index(m):] + [m]))
        if m in done:
            return
        path.append(m)
        for d in sorted(g[m]):
            visit(d)
        path.pop()
        done.add(m)

    for m in sorted(g):
        visit(m)


def test_no_private_name_of_another_module():
    private = [(m, base, n) for m, (_, names) in graph().items() for base, n in names
               if n.startswith("_") and n != "__version__"]
    assert not private, private


def test_each_extra_is_imported_by_its_module_only():
    wrong = []
    for name, (path, _) in modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            tops = ([a.name.split(".")[0] for a in node.names] if isinstance(node, ast.Import) else
                    [node.module.split(".")[0]] if isinstance(node, ast.ImportFrom) and node.module and not node.level
                    else [])
            wrong += [(path.name, t) for t in tops if t in EXTRAS and EXTRAS[t] != path.relative_to(PACKAGE).as_posix()]
    assert not wrong, wrong
