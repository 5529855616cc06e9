"""The type stubs (python/compliant/_compliant.pyi) match the native module: every function,
method and property the module has is in the stubs and the other way round, with the same
parameter names and defaults as the compiled signatures (pyo3's ``__text_signature__``)."""

import ast
import inspect
import types

import pytest

import compliant
from compliant import _compliant
from conftest import ROOT

STUB = ROOT / "crates" / "compliant-py" / "python" / "compliant" / "_compliant.pyi"


def params(fn: ast.FunctionDef):
    """(name, default source or None) of a def, without self."""
    a = fn.args
    pos = a.posonlyargs + a.args
    defaults = [None] * (len(pos) - len(a.defaults)) + [ast.unparse(d) for d in a.defaults]
    out = list(zip([p.arg for p in pos], defaults))
    out += [(p.arg, None if d is None else ast.unparse(d)) for p, d in zip(a.kwonlyargs, a.kw_defaults)]
    return [p for p in out if p[0] not in ("self", "cls")]


def runtime_params(obj):
    ts = obj.__text_signature__
    assert ts, f"{obj!r} has no compiled signature"
    fn = ast.parse(f"def f{ts.replace('$self', 'self').replace('$type', 'cls')}: pass").body[0]
    return params(fn)


def stub_tree():
    tree = ast.parse(STUB.read_text())
    funcs = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    return funcs, classes


def test_functions_match():
    funcs, _ = stub_tree()
    runtime = {n for n, v in vars(_compliant).items() if callable(v) and not isinstance(v, type)}
    assert set(funcs) == runtime, (set(funcs) ^ runtime)
    for name, fn in funcs.items():
        assert params(fn) == runtime_params(getattr(_compliant, name)), name


@pytest.mark.parametrize("cls", ["Model", "Demonstration", "Skill", "SkillDB", "Law"])
def test_classes_match(cls):
    _, classes = stub_tree()
    rt = getattr(_compliant, cls)
    body = {n.name: n for n in classes[cls].body if isinstance(n, ast.FunctionDef)}
    public = {n for n in vars(rt) if not n.startswith("_")}
    stubbed = {n for n in body if not n.startswith("_")}
    assert stubbed == public, (cls, stubbed ^ public)
    for name, fn in body.items():
        decorators = {ast.unparse(d) for d in fn.decorator_list}
        if name == "__init__":
            fake = types.SimpleNamespace(__text_signature__=rt.__text_signature__)
            assert params(fn) == runtime_params(fake), (cls, name)
        elif name.startswith("__"):
            assert hasattr(rt, name), (cls, name)
        elif "property" in decorators:
            assert inspect.isgetsetdescriptor(vars(rt)[name]), (cls, name)
        else:
            assert params(fn) == runtime_params(getattr(rt, name)), (cls, name)
            if "staticmethod" in decorators:
                assert isinstance(inspect.getattr_static(rt, name), staticmethod), (cls, name)


def test_every_public_name_is_documented():
    for name in compliant.__all__:
        obj = getattr(compliant, name)
        if name != "__version__":
            assert (obj.__doc__ or "").strip(), f"compliant.{name} has no docstring"
    for cls in (compliant.Model, compliant.Demonstration, compliant.Skill, compliant.SkillDB, compliant.Law):
        for n, v in vars(cls).items():
            if not n.startswith("_"):
                assert (getattr(v, "__doc__", None) or "").strip(), f"{cls.__name__}.{n} has no docstring"
