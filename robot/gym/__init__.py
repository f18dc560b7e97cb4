"""The task as a Gymnasium environment (``tart/FabricMatch-v0``) and the suite's strategies
as policies on it (see ``docs/robot-gym.md``).

Importing this package registers the environment with Gymnasium. Gymnasium 1.x loads
no plugins by itself (``gymnasium.envs`` entry points were dropped in 1.0), so either
import it first or name the module in the id::

    import gymnasium
    env = gymnasium.make("robot.gym:tart/FabricMatch-v0", budget=9)

Needs the ``rl`` extra (``pip install -e ".[rl]"``).
"""

from gymnasium.envs.registration import register, registry

from robot.gym.env import ENV_ID, OBSERVATIONS, FabricMatchEnv

__all__ = ["ENV_ID", "OBSERVATIONS", "FabricMatchEnv"]

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="robot.gym.env:FabricMatchEnv", disable_env_checker=False)
