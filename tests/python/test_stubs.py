"""The type stubs of the extension (trical/_trical.pyi) name exactly what the module holds, with
the module's kinds (functions, constants of their type, the Error class) and its parameters."""

import ast
import inspect
from pathlib import Path

import trical
from trical import _trical

STUB = Path(trical.__file__).with_name("_trical.pyi")


def stub_names():
    tree = ast.parse(STUB.read_text())
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    constants = {n.target.id: n.annotation.id for n in tree.body
                 if isinstance(n, ast.AnnAssign) and not n.target.id.startswith("_")}
    classes = {n.name for n in tree.body if isinstance(n, ast.ClassDef)}
    return functions, constants, classes


def test_stubs_shipped():
    assert STUB.is_file() and STUB.with_name("py.typed").is_file()


def test_stubs_match_the_module():
    functions, constants, classes = stub_names()
    public = {n for n in dir(_trical) if not n.startswith("_")}
    assert set(functions) | set(constants) | classes == public
    for name in functions:
        assert callable(getattr(_trical, name)), name
    for name, kind in constants.items():
        assert type(getattr(_trical, name)).__name__ == kind, name
    assert classes == {"Error"} and issubclass(_trical.Error, Exception)


def test_parameters_match_the_docstrings():
    # each docstring's first line is "name(arg, ...) -> ...": the stub has those parameters in order
    functions, _, _ = stub_names()
    for name, node in functions.items():
        first = inspect.getdoc(getattr(_trical, name)).splitlines()[0]
        args = first[first.index("(") + 1:first.index(")")]
        documented = [a.split("=")[0].strip() for a in args.split(",") if a.strip()]
        stubbed = [a.arg for a in node.args.posonlyargs + node.args.args]
        assert stubbed == documented, (name, first)
