"""The task as Gymnasium environments (``tart/FabricMatch-v0``, and the ap_gym face
``tart/ActiveFabricMatch-v0``) and the suite's strategies as policies on them (see
``docs/robot-gym.md``).

``import tart`` or ``import robot.gym`` registers both ids (:mod:`robot.gym.registration`)
without importing torch or ap_gym; the classes load when first used::

    import gymnasium, tart
    env = gymnasium.make("tart/FabricMatch-v0", budget=9)

Needs the ``rl`` extra (``pip install -e ".[rl]"``).
"""

from __future__ import annotations

import importlib
from typing import Any

from robot.gym.registration import ACTIVE_ENV_ID, ENV_ID, register_environments

__all__ = ["ACTIVE_ENV_ID", "ENV_ID", "OBSERVATIONS", "FabricMatchActiveEnv",
           "FabricMatchActiveVectorEnv", "FabricMatchEnv", "FabricMatchTask"]

_LAZY = {"FabricMatchEnv": "robot.gym.env", "FabricMatchTask": "robot.gym.task",
         "OBSERVATIONS": "robot.gym.task", "FabricMatchActiveEnv": "robot.gym.active",
         "FabricMatchActiveVectorEnv": "robot.gym.active"}

register_environments()


def __getattr__(name: str) -> Any:
    """The environments load on first use (torch with them; ap_gym with the active face)."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'robot.gym' has no attribute {name!r}")
