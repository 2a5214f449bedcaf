"""Fixtures of the SITL MAVLink tests: a lock-step simulator and a ground-station client."""

import pytest
from mavlink_client import Client, make_sim


@pytest.fixture
def sim(free_tcp_port):
    """A lock-step Simulator on a free GCS port (a test module may override it with other params)."""
    s = make_sim(free_tcp_port)
    yield s
    s.stop()


@pytest.fixture
def gcs(sim):
    """A ground-station client (sysid 255) connected to the simulator's GCS port."""
    c = Client(sim.ports["gcs"])
    yield c
    c.close()
