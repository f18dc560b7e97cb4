"""Acquisition strategies: which platform to touch next (see :mod:`robot.strategies.base`)."""

from robot.strategies.base import *  # noqa: F403
from robot.strategies.base import __all__  # noqa: F401
