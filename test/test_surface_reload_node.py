"""Live surface reload across processes: a running ``wind_warning`` (its own process, simulated
time) fed in lockstep by this process takes a regenerated surface announced on
``/crosswind/surface_updates`` within one heartbeat, and refuses a corrupt one and one of the
wrong class while keeping the old.  The expected decision after the reload is that of an engine
started from scratch with the new surface, in this process."""

import math

import pytest
import yaml

from cw_ros.messages import NONE, as_received, statistics_fields
from cw_ros.surfaces import save_surface
from cw_ros.warning.engine import DecisionEngine
from cw_ros.warning.site import load_site
from cw_ros.warning.surface_reload import file_sha256

from ros_helpers.chain import start, stop
from ros_helpers.graph import RosPeer
from test_engine import make_surface, site_dict, snap
from test_surface_reload import SAFE, UNSAFE

pytestmark = pytest.mark.ros
T0 = 1_800_000_000.0


class Feeder:
    """/clock, WindStatistics and SurfaceUpdate out; WindWarning and diagnostics in."""

    def __init__(self, peer):
        from cw_msgs.msg import SurfaceUpdate, WindStatistics, WindWarning
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        node = peer.node
        self.peer, self.Clock, self.Statistics, self.Update = peer, Clock, WindStatistics, \
            SurfaceUpdate
        reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.clock = node.create_publisher(Clock, "/clock", 10)
        self.statistics = node.create_publisher(WindStatistics, "wind_statistics", reliable)
        self.updates = node.create_publisher(SurfaceUpdate, "/crosswind/surface_updates",
                                             latched)
        self.warnings, self.diagnostics = [], []
        node.create_subscription(WindWarning, "wind_warning", self.warnings.append, latched)
        node.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, 100)

    def step(self, t, mean=20.0):
        """Clock and one statistics message at ``t``; wait for the warning stamped ``t``."""
        from cw_ros.nodes.common import fill_rclpy
        msg = self.Clock()
        msg.clock.sec, msg.clock.nanosec = int(t), 0
        self.clock.publish(msg)
        self.statistics.publish(fill_rclpy(self.Statistics(), statistics_fields(
            "test_site", "a10", snap(mean, t), t)))
        assert self.peer.spin_until(lambda: self.warnings and self.stamp(-1) >= t, 30), \
            f"no warning stamped {t}"

    def stamp(self, i):
        return self.warnings[i].header.stamp.sec + self.warnings[i].header.stamp.nanosec * 1e-9

    def car(self, i=-1):
        return next(v for v in self.warnings[i].vehicles if v.vehicle_class == "car")

    def announce(self, path, vehicle_class="car", sha=None):
        m = self.Update(vehicle_class=vehicle_class, path=str(path),
                        sha256=file_sha256(path) if sha is None else sha, model="dynamic")
        self.updates.publish(m)

    def diagnostic(self, key):
        for d in reversed(self.diagnostics):
            for s in d.status:
                if s.name.startswith("wind_warning"):
                    return {kv.key: kv.value for kv in s.values}.get(key), s
        return None, None


def test_a_running_wind_warning_reloads_a_regenerated_surface_and_refuses_bad_ones(
        tmp_path, ros_workspace):
    d = site_dict()
    d["classes"] = {"car": {"reference_speed_kmh": 72.0, "surface": str(tmp_path / "car.npz")}}
    d["road_conditions"] = ["dry", "wet"]
    d["fail_safe_recovery"] = 0.0   # no start-up hold: the levels follow the surface at once
    save_surface(make_surface("car", SAFE), tmp_path / "car.npz")
    (tmp_path / "site.yaml").write_text(yaml.safe_dump(d))
    params = {"wind_warning": {"ros__parameters": {
        "site_file": str(tmp_path / "site.yaml"), "use_sim_time": True,
        "heartbeat_period": 1.0}}}
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    proc = start("wind_warning", "--ros-args", "--params-file", tmp_path / "params.yaml",
                 env=ros_workspace)
    try:
        with RosPeer("reload_feeder") as peer:
            f = Feeder(peer)
            assert peer.spin_until(lambda: proc.poll() is not None or (
                f.statistics.get_subscription_count() > 0
                and f.updates.get_subscription_count() > 0
                and peer.node.count_publishers("wind_warning") > 0), 30), "node not up"
            assert proc.poll() is None, stop(proc)
            peer.spin_for(0.5)
            for k in range(4):
                f.step(T0 + k)
            assert f.car().level == NONE
            # the regenerated surface: announced, the clock held at T0 + 3
            new = tmp_path / "regenerated" / "car.npz"
            new.parent.mkdir()
            save_surface(make_surface("car", UNSAFE), new)
            n = len(f.warnings)
            f.announce(new)
            assert peer.spin_until(lambda: len(f.warnings) > n and f.car().level > NONE, 30)
            assert f.stamp(-1) <= T0 + 3 + 1.0      # before the next heartbeat (1 s)
            f.step(T0 + 4)
            site = load_site(tmp_path / "site.yaml")
            fresh = DecisionEngine(site, {"car": make_surface("car", UNSAFE)})
            wire = as_received(snap(20.0, T0 + 4), T0 + 4)
            want = next(v for v in fresh.update(T0 + 4, {"a10": wire}).vehicles)
            assert f.car().level == want.level > NONE
            assert math.isclose(f.car().failure_probability_upper,
                                want.failure_probability_upper, rel_tol=1e-6)
            reloaded = f.car().level
            # a corrupt file, then a surface of the wrong class: refused, the old one kept
            corrupt = tmp_path / "corrupt.npz"
            corrupt.write_bytes(new.read_bytes()[:200])
            f.announce(corrupt)
            wrong = tmp_path / "van.npz"
            save_surface(make_surface("van", SAFE), wrong)
            f.announce(wrong)
            t = T0 + 5
            while f.diagnostic("surface_refusals")[0] != "2" and t < T0 + 60:
                f.step(t)
                peer.spin_for(0.05)
                t += 1
            count, status = f.diagnostic("surface_refusals")
            assert count == "2", count
            last = {kv.key: kv.value for kv in status.values}["surface_last_refusal"]
            assert "class 'van'" in last and "old one kept" in last
            assert status.level == status.WARN and "refused" in status.message
            assert {kv.key: kv.value for kv in status.values}["surface_reloads"] == "1"
            f.step(t)
            assert f.car().level == reloaded      # still the regenerated surface's decision
    finally:
        out, err = stop(proc)
    assert "surface reloaded from" in err + out and "corrupt" in err + out
    assert file_sha256(new)[:12] in err + out
