"""The examples in the docstrings run and print what they say."""

import doctest
import importlib
import pkgutil

import pytest

import roadform

MODULES = sorted(m.name for m in pkgutil.iter_modules(roadform.__path__, "roadform.")
                 if not m.name.endswith("_core") and m.name != "roadform.__main__")


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


def test_some_modules_have_examples():
    total = sum(doctest.testmod(importlib.import_module(n), report=False).attempted for n in MODULES)
    assert total >= 5
