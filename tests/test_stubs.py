"""``python/gaitbo/_core.pyi`` states the compiled module's API exactly.

Every function, class, method, static method and property of ``gaitbo._core`` is compared with
the stub: the same names, and for every callable the same parameters in the same order, of the
same kind (positional or keyword-only) with the same defaults. The compiled side is read from
PyO3's ``__text_signature__`` (``inspect.signature``), the stub with ``ast``; a binding that
gains, loses or renames a parameter, or changes a default, fails here until the stub follows.
"""

from __future__ import annotations

import ast
import inspect
import pathlib
from typing import Any

import gaitbo._core as core
import pytest

STUB = pathlib.Path(core.__file__).with_name("_core.pyi")
_NO_DEFAULT = inspect.Parameter.empty
#: Dunder methods the stub may declare for what the compiled class does another way:
#: ``Config`` answers settings as attributes in ``__getattribute__``; a stub says that with
#: ``__getattr__``.
_DUNDER_ALIASES = {"__getattr__": ("__getattr__", "__getattribute__")}


def _stub_params(fn: ast.FunctionDef) -> list[tuple[str, str, Any]]:
    """``(name, kind, default)`` of a stub function, ``self`` dropped."""
    a = fn.args
    positional = [*a.posonlyargs, *a.args]
    defaults = [_NO_DEFAULT] * (len(positional) - len(a.defaults)) + list(a.defaults)
    out = []
    for i, (arg, d) in enumerate(zip(positional, defaults)):
        kind = "positional-only" if i < len(a.posonlyargs) else "positional"
        out.append((arg.arg, kind, d))
    if a.vararg is not None:
        out.append((a.vararg.arg, "*args", _NO_DEFAULT))
    for arg, d in zip(a.kwonlyargs, a.kw_defaults):
        out.append((arg.arg, "keyword-only", _NO_DEFAULT if d is None else d))
    if a.kwarg is not None:
        out.append((a.kwarg.arg, "**kwargs", _NO_DEFAULT))
    out = [
        (n, k, d if d is _NO_DEFAULT else ast.literal_eval(d))
        for n, k, d in out
        if n not in ("self", "cls")
    ]
    return out


_KINDS = {
    inspect.Parameter.POSITIONAL_ONLY: "positional-only",
    inspect.Parameter.POSITIONAL_OR_KEYWORD: "positional",
    inspect.Parameter.VAR_POSITIONAL: "*args",
    inspect.Parameter.KEYWORD_ONLY: "keyword-only",
    inspect.Parameter.VAR_KEYWORD: "**kwargs",
}


def _compiled_params(sig: inspect.Signature) -> list[tuple[str, str, Any]]:
    """``(name, kind, default)`` of a compiled signature, ``self``/``$type`` dropped."""
    return [
        (p.name, _KINDS[p.kind], p.default)
        for p in sig.parameters.values()
        if p.name not in ("self", "cls", "type")
    ]


def _same(a: Any, b: Any) -> bool:
    return a is b or (type(a) is type(b) and a == b)


def compare(where: str, stub: ast.FunctionDef, sig: inspect.Signature) -> list[str]:
    """What differs between a stub function and a compiled signature (empty: nothing)."""
    s, c = _stub_params(stub), _compiled_params(sig)
    if [(n, k) for n, k, _ in s] != [(n, k) for n, k, _ in c]:
        return [f"{where}: stub ({_show(s)}), compiled ({_show(c)})"]
    return [
        f"{where}: `{n}` defaults to {dc!r} in the binding, {ds!r} in the stub"
        for (n, _, ds), (_, _, dc) in zip(s, c)
        if not _same(ds, dc)
    ]


def _show(params: list[tuple[str, str, Any]]) -> str:
    return ", ".join(f"{n} [{k}]" + ("" if d is _NO_DEFAULT else f"={d!r}") for n, k, d in params)


def _decorators(fn: ast.FunctionDef) -> set[str]:
    return {d.id for d in fn.decorator_list if isinstance(d, ast.Name)}


def _stub_tree() -> tuple[dict[str, ast.FunctionDef], dict[str, ast.ClassDef], set[str]]:
    tree = ast.parse(STUB.read_text(encoding="utf-8"))
    funcs = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    attrs = {t.target.id for t in tree.body if isinstance(t, ast.AnnAssign)}
    return funcs, classes, attrs


def _public() -> dict[str, Any]:
    return {n: getattr(core, n) for n in dir(core) if not n.startswith("_")}


def test_stub_has_every_name_of_the_module_and_no_other():
    funcs, classes, attrs = _stub_tree()
    public = _public()
    assert set(funcs) == {n for n, o in public.items() if not inspect.isclass(o)}
    assert set(classes) == {n for n, o in public.items() if inspect.isclass(o)}
    assert attrs == {"__version__"} and isinstance(core.__version__, str)


def test_every_function_matches_its_stub():
    funcs, _, _ = _stub_tree()
    drift = []
    for name, fn in sorted(funcs.items()):
        drift += compare(name, fn, inspect.signature(getattr(core, name)))
    assert not drift, "\n".join(drift)


def _members(cls: type) -> dict[str, str]:
    """The compiled class's own members: name -> method, staticmethod, property or dunder."""
    out = {}
    for name, v in vars(cls).items():
        if name.startswith("__"):
            if name == "__call__":
                out[name] = "dunder"
            continue
        if isinstance(v, staticmethod):
            out[name] = "staticmethod"
        elif inspect.isgetsetdescriptor(v) or isinstance(v, property):
            out[name] = "property"
        else:
            out[name] = "method"
    return out


@pytest.mark.parametrize("name", sorted(n for n, o in _public().items() if inspect.isclass(o)))
def test_every_class_matches_its_stub(name):
    _, classes, _ = _stub_tree()
    cls = getattr(core, name)
    body = {n.name: n for n in classes[name].body if isinstance(n, ast.FunctionDef)}
    drift = []
    init = body.pop("__init__", None)
    sig = inspect.signature(cls)
    if name == "Config":
        # The binding takes **settings; the stub spells out each setting with its default,
        # checked against the Rust defaults in tests/test_run_state.py.
        assert _compiled_params(sig) == [("settings", "**kwargs", _NO_DEFAULT)]
        assert init is not None and all(k == "keyword-only" for _, k, _ in _stub_params(init))
    elif init is None:
        drift.append(f"{name}.__init__: missing from the stub, compiled {sig}")
    else:
        drift += compare(f"{name}.__init__", init, sig)
    members = _members(cls)
    for m, fn in sorted(body.items()):
        if m.startswith("__"):
            if not any(a in vars(cls) for a in _DUNDER_ALIASES.get(m, (m,))):
                drift.append(f"{name}.{m}: in the stub, not in the binding")
            members.pop(m, None)
            continue
        kind = members.pop(m, None)
        decorators = _decorators(fn)
        stub_kind = (
            "property"
            if "property" in decorators
            else "staticmethod"
            if "staticmethod" in decorators
            else "method"
        )
        if kind is None:
            drift.append(f"{name}.{m}: in the stub, not in the binding")
        elif kind != stub_kind:
            drift.append(f"{name}.{m}: a {kind} in the binding, a {stub_kind} in the stub")
        elif kind != "property":
            drift += compare(f"{name}.{m}", fn, inspect.signature(getattr(cls, m)))
    drift += [
        f"{name}.{m}: a {k} of the binding, missing from the stub" for m, k in members.items()
    ]
    assert not drift, "\n".join(drift)


# ---------------------------------------------------------------------- the comparison itself
def _fn(src: str) -> ast.FunctionDef:
    node = ast.parse(src).body[0]
    assert isinstance(node, ast.FunctionDef)
    return node


def test_the_comparison_sees_a_renamed_a_lost_and_a_new_parameter_and_a_changed_default():
    def binding(x, y, reason=None, *, tol=1e-4): ...

    sig = inspect.signature(binding)
    assert compare("f", _fn("def f(self, x, y, reason=None, *, tol=1e-4): ..."), sig) == []
    for stub in (
        "def f(x, z, reason=None, *, tol=1e-4): ...",  # renamed
        "def f(x, reason=None, *, tol=1e-4): ...",  # lost
        "def f(x, y, reason=None, extra=0, *, tol=1e-4): ...",  # gained
        "def f(x, y, reason=None, tol=1e-4): ...",  # keyword-only no longer
    ):
        assert len(compare("f", _fn(stub), sig)) == 1, stub
    (msg,) = compare("f", _fn("def f(x, y, reason=None, *, tol=1e-3): ..."), sig)
    assert "`tol` defaults to 0.0001 in the binding, 0.001 in the stub" in msg
    (msg,) = compare("f", _fn("def f(x, y, reason='', *, tol=1e-4): ..."), sig)
    assert "`reason`" in msg
    # 1 and 1.0 are different defaults for a stub reader (int against float).
    assert compare("g", _fn("def g(n=1): ..."), inspect.signature(lambda n=1.0: n)) != []
