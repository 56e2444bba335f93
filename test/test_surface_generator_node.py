"""The surface_generator node in its own process: declared parameters, progress published as
cw_msgs/SurfaceBuildProgress, the written surface announced as cw_msgs/SurfaceUpdate (sha256 of
the file's bytes), the MCAP build log written; a bad parameter stops it at start-up."""

import hashlib

import pytest
import yaml

from cw_ros.surfaces.io import load_surface

from ros_helpers.chain import start, stop
from ros_helpers.graph import RosPeer

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def _params(path, **values):
    path.write_text(yaml.safe_dump({"surface_generator": {"ros__parameters": values}}))
    return path


def test_the_node_builds_publishes_progress_and_announces_the_surface(tmp_path, ros_workspace):
    from cw_msgs.msg import SurfaceBuildProgress, SurfaceUpdate
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    params = _params(tmp_path / "params.yaml", classes=["truck"], preset="ci",
                     out_dir=str(tmp_path / "out"), seed=3, exit_when_done=True,
                     mean_speed=[20.0, 28.0], vehicle_speed_kmh=[60.0, 100.0],
                     wind_angle_deg=[0.0, 30.0], conditions=["wet"])
    with RosPeer("generator_listener") as peer:
        progress, updates = [], []
        peer.node.create_subscription(SurfaceBuildProgress, "/crosswind/surface_build_progress",
                                      progress.append, QoSProfile(
                                          depth=100, reliability=ReliabilityPolicy.RELIABLE))
        peer.node.create_subscription(SurfaceUpdate, "/crosswind/surface_updates",
                                      updates.append, QoSProfile(
                                          depth=10, reliability=ReliabilityPolicy.RELIABLE,
                                          durability=DurabilityPolicy.TRANSIENT_LOCAL))
        proc = start("surface_generator", "--ros-args", "--params-file", params,
                     env=ros_workspace)
        try:
            assert peer.spin_until(lambda: updates or proc.poll() is not None, 400)
            peer.spin_until(lambda: proc.poll() is not None, 30)
            peer.spin_for(0.5)
        finally:
            out, err = stop(proc)
    assert proc.returncode == 0, err[-3000:]
    assert len(updates) == 1, err[-3000:]
    u = updates[0]
    path = tmp_path / "out" / "truck.npz"
    assert u.vehicle_class == "truck" and u.path == str(path.resolve())
    assert u.sha256 == hashlib.sha256(path.read_bytes()).hexdigest()
    assert u.model == "dynamic" and u.preset == "ci" and u.seed == 3
    s = load_surface(path)
    assert s.metadata["model"] == "dynamic" and s.probability_table.shape == (2, 2, 2, 1)
    assert s.metadata["provenance"]["node"].endswith("surface_generator")
    assert not (tmp_path / "out" / "truck.npz.progress").exists()
    assert (tmp_path / "out" / "build_logs" / "truck" / "metadata.yaml").exists()
    running = [p for p in progress if p.state == "running"]
    assert [p.points_done for p in running] == list(range(9))   # 8 points, one worker
    assert all(p.points_total == 8 and p.vehicle_class == "truck" for p in running)
    assert running[-1].u0 in (20.0, 28.0) and running[-1].condition == "wet"
    assert running[-1].eta >= 0.0 and running[-1].elapsed > 0.0
    assert progress[-1].state == "finished" and progress[-1].classes_done == 1


@pytest.mark.parametrize("bad, expect", [
    ({"preset": "huge"}, "parameter preset"),
    ({"classes": ["airship"]}, "airship"),
    ({"workers": 0}, "parameter workers"),
])
def test_a_bad_parameter_stops_the_node_at_start_up(tmp_path, ros_workspace, bad, expect):
    # exit_on_error: a lifecycle node would otherwise stay unconfigured, alive, for a retry
    values = dict(classes=["truck"], out_dir=str(tmp_path / "out"), exit_on_error=True)
    values.update(bad)
    proc = start("surface_generator", "--ros-args", "--params-file",
                 _params(tmp_path / "p.yaml", **values), env=ros_workspace)
    try:
        proc.wait(timeout=60)
    finally:
        out, err = stop(proc)
    assert proc.returncode == 2, err[-2000:]
    assert expect in err
