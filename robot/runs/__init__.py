"""One robot run's pieces: the run protocol (YAML), the run plan (layouts, seeds, budgets) and the
trial loop that writes records.
"""
