"""The probabilistic model: Inception networks, MC dropout, the filter-bank trunk, packaged trunks
and the trial's learner.
"""
