"""src/ebcage/_core.pyi against the compiled extension: every bound name and signature, nothing extra.

The extension's side is read from nanobind's own signatures (``__nb_signature__``), the stub's with
``ast``; parameter names, kinds of types (NumPy dtypes of arrays), defaults and return types must agree.
"""

import ast
import re
from pathlib import Path

import ebcage
from ebcage import _core

STUB = Path(ebcage.__file__).with_name("_core.pyi")


def _split_top(text, sep=","):
    """``text`` split at ``sep`` outside brackets and quotes."""
    parts, depth, quote, cur = [], 0, None, ""
    for ch in text:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        elif ch == sep and depth == 0:
            parts.append(cur.strip())
            cur = ""
            continue
        cur += ch
    return parts + ([cur.strip()] if cur.strip() else [])


def _kind(annotation):
    """A type as the comparison sees it: ``ndarray[float64]``, ``int``, ``DualGraph``, ``list``..."""
    a = annotation.strip()
    if a.endswith("| None"):     # an optional argument: the kind of what it takes, or None
        return _kind(a[:-len("| None")]) + " | None"
    m = re.fullmatch(r"(?:numpy\.)?ndarray\[dtype=(\w+).*\]", a) or re.fullmatch(r"NDArray\[numpy\.(\w+)\]", a)
    if m:
        return f"ndarray[{m.group(1)}]"
    return re.sub(r"\[.*\]$", "", a).rsplit(".", 1)[-1]


def _nb_signature(func):
    """(name, [(parameter, kind, default)], return kind) from nanobind's signature of ``func``."""
    (text, _doc, defaults), = func.__nb_signature__
    m = re.fullmatch(r"def (\w*)\((.*)\) -> (.+)", text, flags=re.S)
    assert m, text
    params = []
    for p in _split_top(m.group(2)):
        if p == "self":
            continue
        name, rest = p.split(":", 1)
        annot, _, default = rest.partition(" = ")
        value = defaults[int(default.strip().lstrip("\\"))] if default else inspect_empty
        params.append((name.strip(), _kind(annot), value))
    return m.group(1), params, _kind(m.group(3))


inspect_empty = object()  # "no default"


class _Stub:
    """The stub's module-level names, classes and signatures, type aliases resolved."""

    def __init__(self, path):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        self.aliases = {}
        self.values, self.functions, self.classes = {}, {}, {}
        for node in tree.body:
            if isinstance(node, ast.AnnAssign) and node.value is not None:  # _F64: TypeAlias = NDArray[...]
                self.aliases[node.target.id] = ast.unparse(node.value)
            elif isinstance(node, ast.AnnAssign):
                self.values[node.target.id] = ast.unparse(node.annotation)
            elif isinstance(node, ast.FunctionDef):
                self.functions[node.name] = self._signature(node)
            elif isinstance(node, ast.ClassDef):
                members = {}
                for item in node.body:
                    if isinstance(item, ast.FunctionDef):
                        prop = any(isinstance(d, ast.Name) and d.id == "property" for d in item.decorator_list)
                        members[item.name] = ("property" if prop else "method", self._signature(item))
                self.classes[node.name] = members
            elif isinstance(node, (ast.Import, ast.ImportFrom, ast.Expr)):
                continue
            else:
                raise AssertionError(f"unexpected statement in the stub: {ast.unparse(node)}")

    def _kind(self, node):
        text = ast.unparse(node)
        if text.endswith(" | None"):
            base = text[:-len(" | None")]
            return _kind(self.aliases.get(base, base)) + " | None"
        return _kind(self.aliases.get(text, text))

    def _signature(self, fn):
        args = [a for a in fn.args.args if a.arg != "self"]
        defaults = [inspect_empty] * (len(args) - len(fn.args.defaults)) + [ast.literal_eval(d)
                                                                            for d in fn.args.defaults]
        assert not fn.args.kwonlyargs and not fn.args.vararg and not fn.args.kwarg
        return (fn.name, [(a.arg, self._kind(a.annotation), d) for a, d in zip(args, defaults)],
                self._kind(fn.returns))


def _public(names):
    return {n for n in names if not n.startswith("_")}


def test_stub_has_every_bound_name_and_nothing_else():
    stub = _Stub(STUB)
    assert _public(stub.aliases) == set()
    assert set(stub.values) | set(stub.functions) | set(stub.classes) == _public(dir(_core))
    for name, annotation in stub.values.items():
        assert type(getattr(_core, name)).__name__ == annotation, name
    for name in stub.classes:
        cls = getattr(_core, name)
        assert isinstance(cls, type)
        assert set(stub.classes[name]) == _public(vars(cls)), name


def test_stub_signatures_equal_the_extension_s():
    stub = _Stub(STUB)
    for name, signature in stub.functions.items():
        assert _nb_signature(getattr(_core, name)) == signature, name
    for cname, members in stub.classes.items():
        cls = getattr(_core, cname)
        for name, (kind, (_n, params, returns)) in members.items():
            bound = vars(cls)[name]
            if kind == "property":
                assert isinstance(bound, property) and bound.fset is None and params == [], (cname, name)
                assert _nb_signature(bound.fget)[2] == returns, (cname, name)
            else:
                assert not isinstance(bound, property), (cname, name)
                assert _nb_signature(bound) == (name, params, returns), (cname, name)


def test_the_comparison_sees_a_difference():
    # a stub that lost a default, renamed a parameter or changed a dtype no longer matches
    name, params, returns = _nb_signature(_core.triangle_values_cone)
    assert ("max_level", "int", 6) in params and returns == "ndarray[float64]"
    assert ("faces", "ndarray[int32]", inspect_empty) in params
    assert _kind("NDArray[numpy.int32]") != _kind("ndarray[dtype=int64, order='C']")
