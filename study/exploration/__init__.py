"""The exploration model fitted to participants' touches (``tart fit exploration``).

:mod:`~study.exploration.sequences` turns trials and touches into visit sequences (one
touch source per trial); :mod:`~study.exploration.likelihood` holds the model's three
likelihood parts and the profile-likelihood intervals; :mod:`~study.exploration.models`
compares the next-visit models by held-out log-likelihood; :mod:`~study.exploration.fit`
fits each participant and writes the fit file (schema: :mod:`protocols.exploration`);
:mod:`~study.exploration.recovery` is the parameter-recovery check;
:mod:`~study.exploration.command` the command line.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["fit_folder", "fit_visits", "write_fit"]


def __getattr__(name: str) -> Any:
    # lazily, as analysis/ does: `tart`'s parser imports the command module of this
    # package, and the fit's scipy.stats is no part of building it (nor of the session
    # window's environment)
    if name in __all__:
        return getattr(importlib.import_module("study.exploration.fit"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
