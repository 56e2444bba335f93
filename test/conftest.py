"""Shared fixtures: a per-run DDS domain on loopback and the ROS workspace check."""

import fcntl
import os
import random
import tempfile

import pytest
from hypothesis import settings

# Hypothesis: derandomised on CI (the same examples every run, so a failure reproduces and a
# green run means the same thing each time); random locally, where it explores.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("dev", deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else os.environ.get("HYPOTHESIS_PROFILE",
                                                                        "dev"))


def _claim_domain_id():
    """A ROS_DOMAIN_ID that no other pytest run on this machine holds (1..101: safe with Fast
    DDS's default port mapping).  A random draw collided between concurrent runs; here each
    run holds an exclusive lock on ``cw_ros_ros_domain_<id>.lock`` for its lifetime (the
    kernel drops it when the process ends, so a killed run frees its id)."""
    ids = list(range(1, 102))
    random.Random(os.getpid()).shuffle(ids)
    for domain in ids:
        path = os.path.join(tempfile.gettempdir(), f"cw_ros_ros_domain_{domain}.lock")
        fd = os.open(path, os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        _HELD.append(fd)           # held (open) until the process ends
        return str(domain)
    raise RuntimeError("no free ROS_DOMAIN_ID in 1..101 (101 concurrent test runs?)")


_HELD = []
# One DDS domain per pytest run, so that parallel runs on one machine do not hear each other;
# under pytest-xdist (``make test`` runs the suite with ``-n``) one per worker process: a worker
# inherits the controller's environment, so without this every worker would share one domain.
if "ROS_DOMAIN_ID" not in os.environ or "PYTEST_XDIST_WORKER" in os.environ:
    os.environ["ROS_DOMAIN_ID"] = _claim_domain_id()
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")


@pytest.fixture(scope="session")
def ros_workspace():
    """Fail (not skip) with a clear message when the colcon workspace is not sourced."""
    try:
        import cw_msgs.msg  # noqa: F401
        import rclpy  # noqa: F401
    except ImportError as exc:  # pragma: no cover - only when run outside `make test`
        pytest.fail(
            f"the ROS workspace is not sourced ({exc}); run the tests with `make test`, or "
            "`source .venv/bin/activate && source install/setup.bash` first"
        )
    return os.environ.copy()
