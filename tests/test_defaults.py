"""Defaults have one source: the option definitions (signatures, ComplexOptions' fields, argparse).

Every default a docstring or a ``--help`` text names ("(default 90)", ``"cone"`` (default), "default
reach") must be the value the code really uses; the CLI's options of the complex default to
ComplexOptions' own fields.
"""

import argparse
import ast
import dataclasses
import importlib
import inspect
import math
import pkgutil
import re

import pytest

import ebcage
from ebcage.cli import build_parser
from ebcage.options import ComplexOptions

# a stated default: "(default 90)", "default: 1e-9", "``"cone"`` (default)", "reach (default)"
_STATED = [re.compile(r"\bdefault:?\s+(``[^`]+``|(?:[^),;]|,(?=\S))+)"),  # 0.005,0.005,0.04 is one value
           re.compile(r"(``[^`]+``|[\w.\"'-]+)\s+\((?:the\s+)?default[),]"),
           re.compile(r"(``[^`]+``|[\w.\"'-]+),?\s+the default\b")]
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?(?:\s+s)?")
_OPTION_FIELDS = {f.name: f.default for f in dataclasses.fields(ComplexOptions)}


def _stated_value(text, choices=()):
    """The value a stated default names, or None when it describes one in words ("all cores")."""
    text = text.strip().strip("`")
    if _NUMBER.fullmatch(text):
        return float(text.split()[0])
    try:
        value = ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text if text in choices else None
    return value if isinstance(value, (str, int, float, bool)) else None


def _same(stated, actual):
    if isinstance(stated, bool) or isinstance(actual, bool):
        return stated is actual
    if isinstance(stated, (int, float)) and isinstance(actual, (int, float)):
        return math.isclose(stated, actual, rel_tol=1e-12)
    return stated == actual


def _mismatches(text, actual, choices=(), allowed=None):
    """The defaults ``text`` names that differ from ``actual`` (None: computed, any words allowed)."""
    bad = []
    for pattern in _STATED:
        for m in pattern.finditer(text):
            stated = _stated_value(m.group(1), choices)
            if stated is None or stated == "None" or isinstance(stated, str) and stated.lower() == "none":
                continue
            if allowed is not None:
                if not any(_same(stated, a) for a in allowed):
                    bad.append((m.group(0), stated))
            elif actual is None and isinstance(stated, str):  # a computed default, described
                continue
            elif actual is None or not _same(stated, actual):
                bad.append((m.group(0), stated, actual))
    return bad


def _actions(parser, path=()):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _actions(sub, (*path, name))
        else:
            yield path, action


def test_cli_options_of_the_complex_default_to_complex_options():
    commands = {}
    for path, action in _actions(build_parser()):
        commands.setdefault(path, []).append(action)
    checked = set()
    for path, actions in commands.items():
        if "filtration" not in {a.dest for a in actions}:  # a command without the complex's options
            continue
        for action in actions:
            if action.dest in _OPTION_FIELDS and action.dest not in ("samples", "max_memory"):  # per command; GB
                assert action.default == _OPTION_FIELDS[action.dest], (path, action.option_strings)
                checked.add(action.dest)
    assert {"seed", "copies", "lam", "nu", "filtration", "region", "slices", "threads"} <= checked


def test_help_states_the_defaults_the_parser_uses():
    bad, stated = [], 0
    for path, action in _actions(build_parser()):
        if not action.help or action.help == argparse.SUPPRESS:
            continue
        text = action.help % {"default": action.default, "prog": "ebcage"} if "%" in action.help else action.help
        stated += sum(len(p.findall(text)) for p in _STATED)
        for m in _mismatches(text, action.default, action.choices or ()):
            bad.append((" ".join(path), action.option_strings, *m))
    assert stated > 50 and not bad, bad


def _documented_parameters(doc):
    """{name: description} of a NumPy docstring's Parameters section."""
    doc = inspect.cleandoc(doc or "")
    m = re.search(r"^Parameters\n-+\n(.*?)(?=\n\n\S[^\n]*\n-+\n|\Z)", doc, flags=re.S | re.M)
    out, names = {}, []
    for line in (m.group(1).split("\n") if m else []):
        if line and not line.startswith(" "):
            names = [n.strip().lstrip("*") for n in line.split(":")[0].split(",")]
            out.update({n: "" for n in names})
        else:
            out.update({n: out[n] + " " + line.strip() for n in names})
    return out


def _defaults_of(obj):
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        return {f.name: f.default for f in dataclasses.fields(obj) if f.default is not dataclasses.MISSING}
    sig = inspect.signature(obj)
    return {k: p.default for k, p in sig.parameters.items() if p.default is not p.empty}


def _public_callables():
    for info in pkgutil.walk_packages(ebcage.__path__, "ebcage."):
        if info.name.startswith("ebcage.cli") or info.name.endswith("__main__"):
            continue
        try:
            module = importlib.import_module(info.name)
        except ImportError as e:  # an optional extra that is not installed
            pytest.skip(f"{info.name}: {e}")
        for name, obj in vars(module).items():
            if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
                continue
            if inspect.isfunction(obj) or inspect.isclass(obj):
                yield f"{module.__name__}.{name}", obj
            if inspect.isclass(obj):
                for mname, member in vars(obj).items():
                    if inspect.isfunction(member) and (not mname.startswith("_") or mname == "__init__"):
                        yield f"{module.__name__}.{name}.{mname}", member


def _docstring_mismatches(qualname, obj):
    bad = []
    params = _documented_parameters(obj.__doc__)
    if not params:
        return bad
    try:
        defaults = _defaults_of(obj)
    except (TypeError, ValueError):
        return bad
    for name, text in params.items():
        if name == "options":  # the defaults of ComplexOptions' fields, named in passing
            bad += [(qualname, name, *m) for m in _mismatches(text, None, allowed=_OPTION_FIELDS.values())]
        elif name in defaults:
            bad += [(qualname, name, *m) for m in _mismatches(text, defaults[name])]
    return bad


def test_docstrings_state_the_defaults_the_signatures_have():
    bad, seen = [], 0
    for qualname, obj in _public_callables():
        seen += 1
        bad += _docstring_mismatches(qualname, obj)
    assert seen > 200 and not bad, bad


def test_a_wrong_default_in_a_docstring_or_help_is_found():
    def run(scene, filtration="cone", slices=90, options=None):
        """Run.

        Parameters
        ----------
        scene : Scene
        filtration : str
            ``"sharp"`` (default) or ``"cone"``.
        slices : int
            Slabs (default 60).
        options : ComplexOptions
            ``filtration``: ``"spiky"`` (default).
        """
    found = _docstring_mismatches("run", run)
    assert {(name, stated) for _q, name, _t, stated, *_ in found} == {("filtration", "sharp"), ("slices", 60),
                                                                      ("options", "spiky")}
    assert _mismatches("threads (default: all cores)", 0) == []
    assert _mismatches("triangle values (default cone)", "sharp", ("cone", "sharp"))
    assert not _mismatches("time limit (default 60 s)", 60.0)
