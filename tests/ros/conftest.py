"""ROS 2 bridge tests: one DDS domain per test, discovery kept on this host.

Every test gets its own ``ROS_DOMAIN_ID`` (derived from the pid and a counter,
so concurrent test runs on one machine do not hear each other) and
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, which makes Fast DDS discovery
fast and local. The tests really run (no skip); ``-m "not ros"`` leaves them out.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterator

import pytest

_COUNTER = itertools.count()


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "ros: starts ROS 2 nodes (rclpy, Fast DDS) on a private domain")


def next_domain_id() -> int:
    """A ROS domain id (10-209) unlikely to be shared with another test or test run on this host."""
    return 10 + (os.getpid() * 7 + next(_COUNTER) * 31) % 200


def ros_environment() -> dict[str, str]:
    """Environment of a ROS test: a private domain, host-only discovery, Fast DDS."""
    return {
        "ROS_DOMAIN_ID": str(next_domain_id()),
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
        "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
    }


@pytest.fixture
def ros_env(monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    """:func:`ros_environment` set for this test (and the processes it starts)."""
    values = ros_environment()
    for key, value in values.items():
        monkeypatch.setenv(key, value)
    return values


@pytest.fixture(scope="module")
def ros_env_module() -> Iterator[dict[str, str]]:
    """:func:`ros_environment` set for a whole test module."""
    values = ros_environment()
    with pytest.MonkeyPatch.context() as mp:
        for key, value in values.items():
            mp.setenv(key, value)
        yield values
