"""Shared test fixtures."""

import pytest

from sitl.mavlink_endpoints import free_local_port


@pytest.fixture
def free_tcp_port():
    """A TCP port on 127.0.0.1 that was free a moment ago."""
    return free_local_port()
