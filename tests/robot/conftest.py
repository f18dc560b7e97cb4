"""Shared fixtures of the robot tests (the touch cache every test uses is the root
conftest.py's)."""
