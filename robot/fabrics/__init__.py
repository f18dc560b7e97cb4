"""Synthetic fabrics: the woven catalogue and the other families (knits, piles, nonwovens), their
shared textile geometry, and the fabric sampler.
"""
