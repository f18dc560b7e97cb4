"""The probabilistic model: the registry of model kinds (:mod:`robot.model.registry`, where a
model is added), Inception networks, MC dropout, the filter-bank trunk, packaged trunks and the
trial's learner.
"""
