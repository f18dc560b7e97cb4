"""The report's sections, one module each, in the order they register (10, 20, ...).

Each module registers its builder with :func:`analysis.report.items.section`;
:func:`load_sections` imports them all, so a section added here (a new file) is in
every report without an edit elsewhere.
"""

from __future__ import annotations

import importlib
import pkgutil

from analysis.report.items import SectionSpec, registered

__all__ = ["load_sections"]


def load_sections() -> list[SectionSpec]:
    """Import every section module of this package; return the sections in report order."""
    for info in pkgutil.iter_modules(__path__):
        importlib.import_module(f"{__name__}.{info.name}")
    return registered()
