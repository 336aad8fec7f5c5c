"""The examples in the docstrings run and say what they claim."""
import doctest
import importlib

import pytest

MODULES = ["ebcage", "ebcage.geometry", "ebcage.scene", "ebcage.scenes", "ebcage.sampling",
           "ebcage.lifting", "ebcage.synthesis", "ebcage.pushing", "ebcage.analysis", "ebcage.library"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    assert res.failed == 0
