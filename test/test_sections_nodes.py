"""Sensor loss on a sectioned site across processes: the real ``bringup`` (wind_stats and
wind_warning) on ``config/sites/demo_viaduct_sections.yaml``, fed by this process with both
anemometers' samples and /clock in lockstep with what the chain has processed (as
``test_nodes.Driver``): one anemometer going stale keeps the crossing assessed, flags the
sections it represented DEGRADED (reason and diagnostics) and lowers no level; both stale is
fail-safe, as on a site without sections."""

import math
import time

import numpy as np
import pytest
import yaml

from ros_helpers.chain import ROOT, start, stop, write_params
from ros_helpers.graph import RosPeer

pytestmark = pytest.mark.ros

T0 = 1_800_000_000.0
SITE = ROOT / "config" / "sites" / "demo_viaduct_sections.yaml"
WEST, PIER = "abutment_west", "pier4_mast"
CLASSES = ["car", "van", "truck"]
STALE = 15.0        # s: the longest stale limit of the shipped sectioned site


def _stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def write_sectioned_site(path):
    """The shipped sectioned demo site with absolute surface paths and test timings."""
    site = yaml.safe_load(SITE.read_text())
    site["classes"] = {n: {"reference_speed_kmh": site["classes"][n]["reference_speed_kmh"],
                           "surface": str(ROOT / "config" / "surfaces" / f"{n}.npz")}
                       for n in CLASSES}
    for a in site["anemometers"]:
        a["topic"] = f"/t/wind/{a['id']}"
    # the shipped stale limits (10 s, the western sensor 15 s): the driver keeps the clock
    # within lag + 1 = 8 s of EVERY played sensor's statistics (it once gated on one sensor
    # only, and with 10 s the other was seen STALE about 1 run in 10; 60 s hid that)
    assert site["stale_after"] == 10.0 and STALE >= max(
        a.get("stale_after", 0.0) for a in site["anemometers"])
    site.update(hold_time=300.0, fail_safe_recovery=0.0)
    path.write_text(yaml.safe_dump(site, sort_keys=False))
    return path


class TwoSensorDriver:
    """Samples of both anemometers and /clock, in lockstep with the chain's statistics."""

    def __init__(self, peer):
        from cw_msgs.msg import WindSample, WindStatistics, WindWarning
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        self.peer, self.WindSample, self.Clock = peer, WindSample, Clock
        node = peer.node
        reliable = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
        self.clock = node.create_publisher(Clock, "/clock", 10)
        self.pubs = {a: node.create_publisher(WindSample, f"/t/wind/{a}", reliable)
                     for a in (WEST, PIER)}
        self.warnings, self.diagnostics = [], []
        self.latest = {}   # anemometer -> stamp of its newest statistics
        self.first = self.previous = None   # first and newest sample time played
        node.create_subscription(WindWarning, "wind_warning", self.warnings.append, reliable)
        node.create_subscription(WindStatistics, "wind_statistics", self._statistics, reliable)
        node.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, 100)

    def _statistics(self, msg):
        self.latest[msg.header.frame_id] = _stamp(msg)

    def connected(self, proc, timeout=30):
        ok = self.peer.spin_until(
            lambda: proc.poll() is not None or (
                all(p.get_subscription_count() > 0 for p in self.pubs.values())
                and self.peer.node.count_publishers("wind_warning") > 0), timeout)
        assert proc.poll() is None, stop(proc)[1][-3000:]
        assert ok, "the chain did not come up"
        self.peer.spin_for(0.5)

    def tick(self, t):
        msg = self.Clock()
        msg.clock.sec, msg.clock.nanosec = int(t), int(round((t % 1) * 1e9)) % 1_000_000_000
        self.clock.publish(msg)

    def slowest(self, sensors):
        """The oldest newest-statistics stamp among ``sensors``."""
        return min(self.latest.get(name, -math.inf) for name in sensors)

    def play(self, times, speeds, direction, sensors, lag=7.0, period=5.0, rate=400.0):
        """One sample per sensor in ``sensors`` per time; never more than ``lag`` s ahead of
        the statistics of ANY of ``sensors`` (per sensor, as ``replay --lockstep``; see
        ``test_nodes.Driver.play``).  A sensor not in ``sensors`` is silent: not waited for."""
        # statistics exist from one period after the first sample of the run (not of this call:
        # a later call is gated from its first sample on)
        self.first = times[0] if self.first is None else self.first
        begin, previous, first = time.monotonic(), self.previous, self.first
        for i, (t, u) in enumerate(zip(times, speeds)):
            if previous is not None and previous - lag >= first + period and \
                    self.slowest(sensors) < previous - lag:
                ok = self.peer.spin_until(
                    lambda p=previous: self.slowest(sensors) >= p - lag, 120.0)
                assert ok, (f"the chain did not process the samples up to {previous}",
                            self.latest)
            self.tick(t)
            for k, name in enumerate(sensors):
                msg = self.WindSample()
                msg.header.stamp.sec = int(math.floor(t))
                msg.header.stamp.nanosec = int(round((t - math.floor(t)) * 1e9)) % 1_000_000_000
                msg.header.frame_id = name
                msg.speed, msg.direction, msg.gust = float(u[k]), float(direction), math.nan
                self.pubs[name].publish(msg)
            previous = self.previous = t
            if i % 20 == 19:
                self.peer.spin_once_nowait()
            while time.monotonic() < begin + (i + 1) / rate:
                pass

    def warning_after(self, t, timeout=30.0):
        ok = self.peer.spin_until(lambda: self.warnings and _stamp(self.warnings[-1]) >= t,
                                  timeout)
        assert ok, f"no warning stamped at or after {t - T0:.0f} s"
        return self.warnings[-1]

    def wind_warning_status(self, since):
        return [s for d in self.diagnostics if _stamp(d) >= since for s in d.status
                if s.name.startswith("wind_warning")]


def test_one_sensor_lost_is_covered_and_flagged_both_lost_is_fail_safe(tmp_path,
                                                                         ros_workspace):
    from diagnostic_msgs.msg import DiagnosticStatus
    site = write_sectioned_site(tmp_path / "site.yaml")
    params = write_params(tmp_path / "params.yaml", site)
    proc = start("bringup", params, env=ros_workspace)
    try:
        with RosPeer("sections_driver") as peer:
            drv = TwoSensorDriver(peer)
            drv.connected(proc)
            rng = np.random.default_rng(33)
            direction = math.radians(62.0 + 90.0)   # from the right of the first carriageway
            # 1. both sensors: 700 s of a strong wind (past the start-up fail-safe)
            t1 = T0 + np.arange(0.0, 700.0)
            u = np.maximum(24.0 * (1 + 0.1 * rng.standard_normal((t1.size, 2))), 0.0)
            drv.play(t1, u, direction, (WEST, PIER))
            both = drv.warning_after(t1[-1] - 6)
            assert not both.fail_safe, both.vehicles[0].reason
            assert all("DEGRADED" not in v.reason for v in both.vehicles)
            # nor at any time once the 10-min window is full: a sensor whose statistics lagged
            # the clock by more than its stale limit would show here (DEGRADED or fail-safe)
            steady = [w for w in drv.warnings if T0 + 620.0 <= _stamp(w) <= t1[-1]]
            assert steady, "no warnings in the steady stretch"
            for w in steady:
                assert not w.fail_safe and all("DEGRADED" not in v.reason for v in w.vehicles), (
                    _stamp(w) - T0, w.vehicles[0].reason)
            before = {v.vehicle_class: v.level for v in both.vehicles}
            assert max(before.values()) >= 1, before   # a wind that sets some level
            # 2. the western sensor falls silent; the pier's keeps reporting the same wind
            t2 = t1[-1] + 1 + np.arange(0.0, STALE + 60.0)
            u = np.maximum(24.0 * (1 + 0.1 * rng.standard_normal((t2.size, 1))), 0.0)
            drv.play(t2, u, direction, (PIER,))
            one = drv.warning_after(t2[-1] - 6)
            assert not one.fail_safe, one.vehicles[0].reason
            for v in one.vehicles:
                assert v.level >= before[v.vehicle_class], (v.vehicle_class, v.reason)
                assert "DEGRADED west_approach covered by pier4_mast x1.2" in v.reason, v.reason
                assert "main_span covered by pier4_mast x1.2" in v.reason, v.reason
                assert "east_bend" not in v.reason.split("DEGRADED", 1)[1], v.reason
            peer.spin_until(lambda: drv.wind_warning_status(t2[-1] - 6), 10)
            statuses = drv.wind_warning_status(t2[-1] - 6)
            assert statuses, "no wind_warning diagnostics"
            last = statuses[-1]
            assert last.level == DiagnosticStatus.WARN, (last.level, last.message)
            assert "DEGRADED sections: main_span, west_approach" in last.message
            assert {k.key: k.value for k in last.values}["degraded_sections"] == \
                "main_span, west_approach"
            # 3. both silent: fail-safe, as on a site without sections
            for k in range(1, int(STALE) + 31):
                drv.tick(t2[-1] + k)
                peer.spin_for(0.02)
            peer.spin_until(lambda: drv.warnings[-1].fail_safe, 10)
            lost = drv.warnings[-1]
            assert lost.fail_safe
            for v in lost.vehicles:
                assert v.level >= max(2, one_level(one, v.vehicle_class)), v.reason
                assert v.reason.startswith("FAIL-SAFE (section west_approach: no valid "
                                           "anemometer"), v.reason
            peer.spin_until(lambda: any(s.level == DiagnosticStatus.ERROR for s in
                                        drv.wind_warning_status(t2[-1] + 1)), 10)
            assert any(s.level == DiagnosticStatus.ERROR
                       for s in drv.wind_warning_status(t2[-1] + 1))
        assert proc.poll() is None, "the chain died"
    finally:
        out, err = stop(proc)


def one_level(warning, name):
    return next(v.level for v in warning.vehicles if v.vehicle_class == name)
