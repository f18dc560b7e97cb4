"""The front door of TART: the ``tart`` command and the end-to-end pipeline.

Importing it registers the task's Gymnasium ids, ``tart/FabricMatch-v0`` and
``tart/ActiveFabricMatch-v0``, where Gymnasium is installed (the ``rl`` extra), so
``import gymnasium, tart; gymnasium.make("tart/FabricMatch-v0")`` works; only names are
registered (no torch until ``make``).
"""

from protocols import __version__
from robot.gym.registration import register_environments

__all__ = ["__version__"]

register_environments()
