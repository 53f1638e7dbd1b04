"""The installed package: type stub, docstrings and signatures for help() and editors."""

import ast
import inspect
import pathlib

import wlsub

PUBLIC = [
    "Scheme", "refine", "refine_net", "read_points", "write_obj", "write_csv",
    "refine_mesh", "read_obj_mesh", "write_obj_mesh", "analyze_mesh", "mesh_mask",
]


def stub():
    path = pathlib.Path(wlsub.__file__).with_name("__init__.pyi")
    assert path.exists(), "the type stub is not installed"
    assert path.with_name("py.typed").exists()
    return ast.parse(path.read_text())


def test_the_stub_declares_every_public_name_with_the_runtime_signature():
    tree = stub()
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    assert set(PUBLIC) <= set(functions) | set(classes)
    for name in PUBLIC[1:]:
        runtime = list(inspect.signature(getattr(wlsub, name)).parameters)
        assert [a.arg for a in functions[name].args.args] == runtime, name
    methods = {n.name for n in classes["Scheme"].body if isinstance(n, ast.FunctionDef)}
    runtime = {m for m in dir(wlsub.Scheme) if not m.startswith("_")}
    assert runtime <= methods, runtime - methods


def test_help_shows_signatures_and_docs():
    sig = inspect.signature(wlsub.refine)
    assert sig.parameters["levels"].default == 5 and sig.parameters["closed"].default is False
    assert inspect.signature(wlsub.refine_net).parameters["fit"].default == "total"
    for name in PUBLIC:
        doc = getattr(wlsub, name).__doc__
        assert doc and len(doc.splitlines()[0]) > 10, name
    assert "ValueError" in wlsub.Scheme.__doc__
    assert wlsub.Scheme.rules.__doc__.startswith("``rules(level=0)``")

