"""Training outside a trial: trunk pretraining, the supervised experiment (Fig. 2), touch sets and
the representation probe.
"""
