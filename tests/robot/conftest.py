"""Shared fixtures of the robot tests."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def _session_touch_cache(tmp_path_factory):
    """One touch cache for the test process: a touch is one image whoever renders it
    (tests/robot/test_same_seed.py), so sharing it changes no record, only saves renders.
    Tests that need an empty cache name their own folder."""
    return str(tmp_path_factory.mktemp("touch-cache"))


@pytest.fixture(autouse=True)
def _private_cache(_session_touch_cache, monkeypatch):
    """Never read or write the user's touch cache from a test."""
    monkeypatch.setenv("TART_CACHE_DIR", _session_touch_cache)
