"""The live chain on real time, where it spins on rclpy's ``EventsExecutor`` (issue 11 item 5).

``test_nodes.py`` drives the chain under simulated time, where it keeps the single-threaded
executor; this runs ``bringup`` on the wall clock (``use_sim_time`` false), as the anemometers
of a site feed it, so the executor the live chain uses is tested too: the decisions on each
statistics boundary equal those of the same samples through the same scheduler and monitor
offline (from the first decision out of the start-up fail-safe), and the bad samples among
them are rejected and counted.  Wall-clock pacing only
spaces the samples; the outcome depends on their stamps, not on the machine's speed.
"""

import math
import os
import time

import pytest

from ros_helpers.chain import start, stop, write_params, write_site
from ros_helpers.graph import RosPeer

pytestmark = pytest.mark.ros

RATE, STORM, CALM = 50.0, 30.0, 6.0     # Hz, m/s, m/s


def offline(site_file, samples):
    """Decision levels per boundary of ``samples`` through the scheduler and monitor."""
    from cw_ros.messages import snapshot_from_statistics, statistics_fields
    from cw_ros.nodes.common import fill_rclpy
    from cw_ros.warning.chain import StatisticsSettings, build_monitor, build_scheduler
    from cw_ros.warning.site import load_site
    from cw_ros.wind.statistics import WindSnapshot
    from cw_msgs.msg import WindStatistics
    site = load_site(site_file)
    scheduler = build_scheduler(site, StatisticsSettings(0.5, 10.0))
    _, monitor = build_monitor(site)
    decisions = {}
    for t, speed in samples:
        for aid, boundary, snap in scheduler.add_sample("mast", t, speed, math.pi / 2,
                                                        math.nan, now=t)[1]:
            # what bringup's wind_warning takes: the message wind_stats publishes
            msg = fill_rclpy(WindStatistics(), statistics_fields(site.site_id, aid, snap,
                                                                 boundary))
            snapshot = snapshot_from_statistics(msg, WindSnapshot)
            decision, _ = monitor.on_snapshot(aid, snapshot, snapshot.stamp)
            decisions[(msg.header.stamp.sec, msg.header.stamp.nanosec)] = (
                [int(v.level) for v in decision.vehicles], bool(decision.fail_safe))
    return decisions, scheduler.statistics["mast"].rejected_count


def test_real_time_bringup_spins_on_the_events_executor_and_decides_as_offline(tmp_path):
    from cw_msgs.msg import WindSample, WindStatistics, WindWarning
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    site = write_site(tmp_path / "site.yaml", hold_time=0.0,
                      extra={"fail_safe_recovery": 0.0})
    params = write_params(tmp_path / "params.yaml", site, sim_time=False,
                          stats__publish_period=0.5, stats__window=10.0)
    env = {k: v for k, v in os.environ.items() if k != "CW_ROS_EXECUTOR"}
    proc = start("bringup", params, env=env)
    reliable = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
    sent, bad = [], 0
    with RosPeer("executor_driver") as peer:
        warnings, statistics, diagnostics = [], [], []
        peer.node.create_subscription(DiagnosticArray, "/diagnostics", diagnostics.append, 100)
        pub = peer.node.create_publisher(WindSample, "/t/wind", reliable)
        peer.node.create_subscription(WindWarning, "wind_warning", warnings.append, reliable)
        peer.node.create_subscription(WindStatistics, "wind_statistics", statistics.append,
                                      reliable)
        ok = peer.spin_until(lambda: proc.poll() is not None or (
            pub.get_subscription_count() and peer.node.count_publishers("wind_warning")), 60)
        assert proc.poll() is None and ok, stop(proc)[1][-3000:]
        peer.spin_for(0.5)
        msg = WindSample()
        msg.header.frame_id, msg.direction, msg.gust = "mast", math.pi / 2, math.nan
        start_time = time.time()
        for k in range(int(24 * RATE)):      # 12 s of storm, then 12 s of calm
            now = time.time()
            speed = STORM if now - start_time < 12.0 else CALM
            if k % 97 == 50:                 # a bad one now and then: negative, then NaN
                speed, bad = (-1.0 if bad % 2 else math.nan), bad + 1
            msg.header.stamp.sec, msg.header.stamp.nanosec = int(now), int(now % 1 * 1e9)
            msg.speed = speed
            pub.publish(msg)
            sent.append((msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, speed))
            peer.spin_until(lambda: False, max(0.0, start_time + (k + 1) / RATE - time.time()),
                            step=0.005)
        peer.spin_until(lambda: statistics and statistics[-1].rejected_count >= bad, 10)
        peer.spin_for(2.5)       # a diagnostics period (1 s) after the last sample
    _, err = stop(proc)
    assert "executor: EventsExecutor" in err, err[-3000:]
    expected, rejected = offline(site, sent)
    assert rejected == bad == statistics[-1].rejected_count
    # the timers run too: diagnostics (1 s) count every sample, heartbeats (1 s) repeat
    status = [st for d in diagnostics for st in d.status if st.name == "wind_stats: mast"][-1]
    values = {kv.key: kv.value for kv in status.values}
    assert values["rejected"] == str(bad) and values["accepted_samples"] == str(len(sent) - bad)
    assert sum(w.header.stamp.nanosec not in (0, 500_000_000) for w in warnings) >= 10
    on_boundary = [w for w in warnings
                   if w.header.stamp.nanosec in (0, 500_000_000)
                   and (w.header.stamp.sec, w.header.stamp.nanosec) in expected]
    # the start-up fail-safe: until the first statistics the heartbeat (wall clock) decides,
    # which the offline run has no counterpart for; from the first decision out of it, equal
    first = next(i for i, w in enumerate(on_boundary) if not w.fail_safe)
    compared = on_boundary[first:]
    levels = {tuple(int(v.level) for v in w.vehicles) for w in compared}
    assert len(compared) >= 8 and len(levels) >= 5, levels   # raised, then lowered
    for w in compared:
        key = (w.header.stamp.sec, w.header.stamp.nanosec)
        assert ([int(v.level) for v in w.vehicles], bool(w.fail_safe)) == expected[key], key


def test_single_threaded_executor_under_sim_time_or_when_asked(tmp_path):
    site = write_site(tmp_path / "site.yaml")
    for sim_time, variable in ((True, None), (False, "single")):
        params = write_params(tmp_path / "params.yaml", site, sim_time=sim_time)
        env = {k: v for k, v in os.environ.items() if k != "CW_ROS_EXECUTOR"}
        if variable:
            env["CW_ROS_EXECUTOR"] = variable
        proc = start("bringup", params, env=env)
        with RosPeer("executor_probe") as peer:
            peer.spin_until(lambda: proc.poll() is not None
                            or peer.node.count_publishers("wind_warning"), 60)
            peer.spin_for(0.5)
        _, err = stop(proc)
        assert "executor: SingleThreadedExecutor" in err, err[-3000:]
