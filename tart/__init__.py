"""The front door of TART: the ``tart`` command and the end-to-end pipeline."""

from protocols import __version__

__all__ = ["__version__"]
