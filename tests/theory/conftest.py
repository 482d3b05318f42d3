"""Shared fixtures of the theory tests."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    # One on-disk W cache for the whole session, outside the user's home.
    monkeypatch.setenv("NASCH_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "nasch-cache"))
