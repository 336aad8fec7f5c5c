"""The examples in the docstrings run and say what they claim.

Modules are found by walking the package, so a new module's examples are run without
anyone adding it to a list."""
import doctest
import importlib
import pkgutil

import pytest

import ebcage

# the CLI and examples are exercised by their own tests; their docstrings hold no examples
SKIP = ("ebcage.cli", "ebcage.examples")
MODULES = sorted(m.name for m in pkgutil.walk_packages(ebcage.__path__, "ebcage.")
                 if not m.name.startswith(SKIP) and m.name != "ebcage._core")


def test_modules_found():
    assert {"ebcage.synthesis", "ebcage.options", "ebcage.library.scenes"} <= set(MODULES)


@pytest.mark.parametrize("name", ["ebcage", *MODULES])
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    assert res.failed == 0
