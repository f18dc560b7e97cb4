"""The robot's ground floor: typed errors, the touch budget rule, trial seeds, the touch cache.
Imports no other robot package.
"""
