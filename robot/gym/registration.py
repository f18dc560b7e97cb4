"""Registering the task's two Gymnasium ids, cheaply: names and entry-point strings only.

``tart/FabricMatch-v0`` (:mod:`robot.gym.env`, plain Gymnasium) and
``tart/ActiveFabricMatch-v0`` (:mod:`robot.gym.active`, ap_gym; its ``vector_entry_point``
is the ap_gym vector version). Gymnasium 1.x loads no plugins from entry points, so
``import tart`` (and ``import robot.gym``) call :func:`register_environments`; nothing
here imports torch, ap_gym or the environments' modules, which load on ``make``.

Examples
--------
>>> register_environments()  # doctest: +SKIP
>>> import gymnasium
>>> sorted(i for i in gymnasium.registry if i.startswith("tart/"))  # doctest: +SKIP
['tart/ActiveFabricMatch-v0', 'tart/FabricMatch-v0']
"""

from __future__ import annotations

__all__ = ["ACTIVE_ENV_ID", "ENV_ID", "register_environments"]

ENV_ID = "tart/FabricMatch-v0"
"""The plain Gymnasium face (touch, then answer)."""

ACTIVE_ENV_ID = "tart/ActiveFabricMatch-v0"
"""The ap_gym face (touch and predict every step)."""


def register_environments() -> bool:
    """Register both ids with Gymnasium (once); ``False`` when Gymnasium is not installed
    (the ``rl`` extra), which leaves ``import tart`` working without it."""
    try:
        from gymnasium.envs.registration import register, registry
    except ImportError:
        return False
    if ENV_ID not in registry:
        register(id=ENV_ID, entry_point="robot.gym.env:FabricMatchEnv")
    if ACTIVE_ENV_ID not in registry:
        register(id=ACTIVE_ENV_ID, entry_point="robot.gym.active:make_active_env",
                 vector_entry_point="robot.gym.active:make_active_vector_env")
    return True
