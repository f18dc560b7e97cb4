"""Executing run plans: in this process, on a local process pool or on Ray, the run driver (`tart
robot run`) and sweeps.
"""
