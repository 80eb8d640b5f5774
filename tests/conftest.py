"""Shared helpers: short runs of the simulation with parameter overrides."""

from __future__ import annotations

import os

import pytest

from gear_vib_node.config.params import Params
from gear_vib_node.numerics.simulation import Chunk, Simulation

# pytest-xdist runs two workers at once: each gets its own ROS domain (inherited by the
# nodes it starts), so one worker's node never answers the other's subscribers
_WORKER = os.environ.get("PYTEST_XDIST_WORKER", "")
if _WORKER.startswith("gw"):
    os.environ["ROS_DOMAIN_ID"] = str(10 + int(_WORKER[2:]))


def run(overrides: dict | None = None, duration: float = 0.1, transient: float = 0.0,
        preset: str | None = None) -> tuple[Simulation, Chunk]:
    """Simulate ``duration`` s of output after ``transient`` s; returns (sim, chunk)."""
    sim = Simulation(Params.resolve(preset, overrides=overrides or {}))
    if transient:
        sim.skip(transient)
    return sim, sim.run_for(duration)


@pytest.fixture(scope="module")
def ros():
    """rclpy, initialised in this (test) process; skips outside a loopback-only netns."""
    from ros_support import require_loopback_only

    require_loopback_only()
    import rclpy

    rclpy.init()
    yield rclpy
    rclpy.shutdown()


@pytest.fixture
def listener(ros):
    """A subscriber node in this process (ros_support.Listener), spun in a thread."""
    from ros_support import Listener

    lis = Listener()
    yield lis
    lis.close()


@pytest.fixture(scope="session")
def default_run() -> tuple[Simulation, Chunk]:
    """The default preset (present model, friction and fractal on, 1000 rpm), 0.2 s after
    a 0.1 s transient."""
    return run(duration=0.2, transient=0.1)


def pytest_collection_modifyitems(config, items):
    """The real-install tests (tests/test_install.py, one xdist group) first. Their worker
    builds a venv and compiles the installed package's kernels in a process of its own
    (2-3 minutes) while the other worker compiles the tree's kernels for the tests that
    follow: started in file order instead, both workers compiled the tree's kernels at
    once, a minute of the suite's two cores spent twice on the same work."""
    items.sort(key=lambda item: item.get_closest_marker("xdist_group") is None)
