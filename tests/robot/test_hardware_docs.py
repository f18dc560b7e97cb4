"""The Examples in the hardware modules' docstrings run and give what they show."""

from __future__ import annotations

import doctest
import importlib
import importlib.util

import pytest

MODULES = ["robot.calibration", "robot.franka", "robot.arm", "robot.hardware_cli"]
if importlib.util.find_spec("cv2") is not None:
    MODULES.append("robot.gelsight")


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


@pytest.mark.parametrize("name", MODULES)
def test_public_functions_have_docstrings(name):
    module = importlib.import_module(name)
    missing = [n for n in getattr(module, "__all__", [])
               if callable(getattr(module, n)) and not (getattr(module, n).__doc__ or "").strip()]
    assert not missing
