"""The Examples in the model, strategy and loop modules run and give what they show."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["robot.inception", "robot.mc_dropout", "robot.strategies", "robot.learner",
           "robot.trial", "robot.run", "robot.arm", "robot.protocol"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


@pytest.mark.parametrize("name", MODULES)
def test_public_names_have_docstrings(name):
    module = importlib.import_module(name)
    missing = [n for n in getattr(module, "__all__", [])
               if callable(getattr(module, n)) and not (getattr(module, n).__doc__ or "").strip()]
    assert not missing
