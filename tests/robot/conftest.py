"""Shared fixtures of the robot tests."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    """Never read or write the user's touch cache from a test."""
    monkeypatch.setenv("TART_CACHE_DIR", str(tmp_path_factory.mktemp("touch-cache")))
