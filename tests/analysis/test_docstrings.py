"""The Examples in the analysis docstrings run and give what they show."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["analysis.load", "analysis.accuracy", "analysis.touches", "analysis.dwell",
           "analysis.most_touched", "analysis.confusion", "analysis.learning", "analysis.stats",
           "analysis.tables", "analysis.synthetic"]


@pytest.mark.parametrize("name", MODULES)
def test_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0


@pytest.mark.parametrize("name", MODULES)
def test_public_functions_have_docstrings(name):
    module = importlib.import_module(name)
    for public in getattr(module, "__all__", []):
        obj = getattr(module, public)
        if callable(obj) and not isinstance(obj, type):
            assert obj.__doc__, f"{name}.{public} has no docstring"


def test_package_exports_resolve_to_functions():
    import analysis

    for name in analysis.__all__:
        assert callable(getattr(analysis, name)), name
