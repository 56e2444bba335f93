"""Shared fixtures: a per-run DDS domain on loopback, the ROS workspace check, the vehicle
catalogue."""

import os

import pytest
from hypothesis import settings

from ros_helpers import domains

# Hypothesis: derandomised on CI (the same examples every run, so a failure reproduces and a
# green run means the same thing each time); random locally, where it explores.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("dev", deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else os.environ.get("HYPOTHESIS_PROFILE",
                                                                        "dev"))


# One DDS domain per pytest run, so that parallel runs on one machine do not hear each other;
# under pytest-xdist (``make test`` runs the suite with ``-n``) one per worker process: a worker
# inherits the controller's environment, so without this every worker would share one domain.
# Claimed ids are locked exclusively, an id set by hand shared (``ros_helpers/domains.py``).
if "ROS_DOMAIN_ID" not in os.environ or "PYTEST_XDIST_WORKER" in os.environ:
    os.environ["ROS_DOMAIN_ID"] = domains.claim()
else:
    domains.hold(os.environ["ROS_DOMAIN_ID"])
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


@pytest.fixture(scope="module")
def catalogue():
    """The shipped vehicle catalogue (``config/vehicles``), loaded once per test module."""
    from cw_ros.vehicles.catalogue import default_vehicle_directory, load_catalogue
    return load_catalogue(default_vehicle_directory())
