"""Summaries of the robot's rounds records (one row per trial and round)."""
