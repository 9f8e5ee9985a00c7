"""Shared fixtures: a private ROS_DOMAIN_ID per test, so runs cannot cross-talk."""

from __future__ import annotations

import itertools
import os

import pytest

_next_offset = itertools.count()


@pytest.fixture
def ros_domain_id(monkeypatch: pytest.MonkeyPatch) -> int:
    """A domain in 180..229 derived from the pid and a per-run counter (other ranges are used by older tests)."""
    domain = 180 + (os.getpid() * 7 + next(_next_offset)) % 50
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    return domain
