"""Every module's docstring Examples run and give what they show; public functions have docs.

One test for the whole suite: modules are discovered, so a new module is
covered without being listed. A module whose optional dependency is missing
(PsychoPy, OpenCV, franky) is skipped, not failed.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import pytest

PACKAGES = ["protocols", "study", "robot", "analysis", "tart"]
SKIP = {"tart.__main__"}


def project_modules() -> list[str]:
    names = []
    for package in PACKAGES:
        module = importlib.import_module(package)
        names.append(package)
        for info in pkgutil.walk_packages(module.__path__, prefix=f"{package}."):
            if info.name not in SKIP:
                names.append(info.name)
    return sorted(names)


def import_or_skip(name: str):
    try:
        return importlib.import_module(name)
    except ImportError as exc:  # an optional extra is not installed
        pytest.skip(f"{name}: {exc}")


@pytest.mark.parametrize("name", project_modules())
def test_docstring_examples(name):
    module = import_or_skip(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0


@pytest.mark.parametrize("name", project_modules())
def test_public_functions_have_docstrings(name):
    module = import_or_skip(name)
    missing = [n for n in getattr(module, "__all__", [])
               if callable(getattr(module, n, None)) and not isinstance(getattr(module, n), type)
               and not (getattr(module, n).__doc__ or "").strip()]
    assert not missing, f"{name}: no docstring on {missing}"


def test_package_exports_resolve():
    import analysis

    for name in analysis.__all__:
        assert callable(getattr(analysis, name)), name
