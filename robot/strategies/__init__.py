"""Acquisition strategies: which platform to touch next (see :mod:`robot.strategies.base`).

Every module of this folder is imported here (:func:`~robot.strategies.base.discover_strategies`),
and each registers its strategy, so the registry holds the built-ins as soon as the
package is imported; a strategy defined elsewhere registers with
:func:`~robot.strategies.base.register_strategy`.

Examples
--------
>>> strategy_names()
('variance', 'entropy', 'random', 'yoto', 'toptwo', 'eig', 'balanced', 'policy', 'human')
>>> default_strategies()
['variance', 'entropy', 'random', 'yoto']
>>> make_strategy({"name": "toptwo", "beta": 0.6}).beta
0.6
"""

from robot.strategies.base import *  # noqa: F403
from robot.strategies.base import __all__, discover_strategies  # noqa: F401

discover_strategies()
