"""The Examples in the model, strategy and loop modules run and give what they show."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["robot.model.inception", "robot.model.mc_dropout", "robot.strategies",
           "robot.model.learner", "robot.runs.trial", "robot.execution.driver",
           "robot.arm.interface", "robot.runs.run_protocol"]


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
