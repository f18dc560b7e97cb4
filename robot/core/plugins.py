"""Extension points find their built-in modules themselves: each package's modules imported once.

A registry (sensors, arms, strategies, fabric structures) calls
:func:`import_package_modules` with its own package the first time it is asked for a
name, so every module of that folder registers itself and no list elsewhere names
them; adding an extension is adding one file there.
"""

from __future__ import annotations

import importlib
import pkgutil

__all__ = ["import_package_modules"]

_IMPORTED: set[str] = set()


def import_package_modules(package: str) -> None:
    """Import every module of ``package`` (not the ``_private`` ones) once per process.

    Examples
    --------
    >>> import_package_modules("robot.strategies")
    >>> import sys; "robot.strategies.variance" in sys.modules
    True
    """
    if package in _IMPORTED:
        return
    _IMPORTED.add(package)  # first: a module imported below may read its registry
    for info in pkgutil.iter_modules(importlib.import_module(package).__path__):
        if not info.name.startswith("_"):
            importlib.import_module(f"{package}.{info.name}")
