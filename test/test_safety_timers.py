"""A flood of messages cannot hold the heartbeat back (``cw_ros.nodes.safety_timers``).

rclpy's ``EventsExecutor`` serves its events first in, first out: when messages arrive faster
than the process takes them, a timer's event waits behind all of them.  Here a subscriber that
takes 20 ms per message (at most 50 messages/s) gets 500 samples/s from a sensor in another
process, so its queue grows by about 450 events/s: without the safety timers' check the timer
is held back for seconds (the control run shows it: none or one run in 4 s where 16 were
due, in the runs here), with it the timer keeps its period.  The outcome rests on that
tenfold overload, not on the machine's speed: first in, first out, a tenfold overload leaves
at most a tenth of the runs due plus one.
"""

import subprocess
import sys
import threading
import time

import pytest

from test_shutdown import FLOOD
from ros_helpers.chain import write_site

pytestmark = pytest.mark.ros

PERIOD = 0.25         # s, the timer under test
FLOOD_S = 4.0         # s of samples at 500/s
SLOW = 0.020          # s the subscriber takes per sample


@pytest.fixture
def default_context(ros_workspace):
    """The default context (``spin_until_stopped`` checks ``rclpy.ok()``), shut down after."""
    import rclpy
    rclpy.init()
    yield
    rclpy.try_shutdown()


def _flooded(extra_nodes, catch_up, ros_workspace):
    """Spin a slow subscriber (and ``extra_nodes``) on an EventsExecutor through the flood.

    Returns the monotonic times of the probe timer's runs, from the first sample on, and the
    probe timer.
    """
    import rclpy.node
    from cw_msgs.msg import WindSample
    from rclpy.experimental import EventsExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from cw_ros.nodes.common import spin_until_stopped
    from cw_ros.nodes.safety_timers import SafetyTimer
    runs, first = [], []

    def take(msg):
        if not first:
            first.append(time.monotonic())
        time.sleep(SLOW)

    node = rclpy.node.Node("slow_subscriber")
    node.create_subscription(WindSample, "/t/wind", take,
                             QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    probe = SafetyTimer(node, PERIOD, lambda: runs.append(time.monotonic()))
    nodes = [node, *extra_nodes]
    executor = EventsExecutor()
    for n in nodes:
        executor.add_node(n)
    sensor = subprocess.Popen([sys.executable, "-c", FLOOD, str(FLOOD_S), "500"],
                              env=ros_workspace)
    stop = threading.Event()
    # the flood's length after the first sample, then stop (a spin that never ends fails)
    watch = threading.Thread(target=lambda: (
        _wait(lambda: first, 60), time.sleep(FLOOD_S), stop.set()), daemon=True)
    watch.start()
    try:
        spin_until_stopped(executor, stop, nodes=nodes if catch_up else ())
    finally:
        sensor.kill()
        sensor.wait()
        executor.shutdown()
        for n in nodes:
            n.destroy_node()
    assert first, "no sample arrived from the flooding sensor"
    return [t - first[0] for t in runs if t >= first[0]], probe


def _wait(condition, timeout):
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.05)


def _largest_gap(runs, until):
    edges = [0.0, *runs, until]
    return max(b - a for a, b in zip(edges, edges[1:]))


def test_without_the_check_the_flood_holds_the_timer_back(default_context, ros_workspace):
    """The control: the same flood and timer, the spin loop not checking."""
    runs, _ = _flooded([], catch_up=False, ros_workspace=ros_workspace)
    assert len(runs) <= 0.25 * FLOOD_S / PERIOD, runs   # 4 of the 16 due, at most


def test_the_spin_loop_keeps_a_flooded_timer_on_its_period(default_context, ros_workspace):
    runs, probe = _flooded([], catch_up=True, ros_workspace=ros_workspace)
    # due every PERIOD, overdue after 1.1 PERIOD; a spin returns after each 20-ms callback
    assert _largest_gap(runs, FLOOD_S) < 4 * PERIOD, runs
    assert len(runs) >= 0.5 * FLOOD_S / PERIOD, runs
    assert probe.caught_up >= 0.5 * len(runs)       # made by the spin loop, not the executor
    # a held-back event of the executor's is skipped, not run as a burst: never two runs
    # within half a period
    assert min(b - a for a, b in zip(runs, runs[1:])) >= 0.5 * PERIOD - 0.02, runs


def test_wind_warning_keeps_its_heartbeat_in_a_flooded_process(tmp_path, default_context,
                                                               ros_workspace):
    """The node: ``wind_warning`` (heartbeat 0.5 s) on the flooded executor publishes its
    warning about every period through the flood and says so in its diagnostics' count."""
    from rclpy.parameter import Parameter

    from cw_ros.nodes.wind_warning import WindWarningNode
    site = write_site(tmp_path / "site.yaml", topic="/t/other")   # not the flooded topic
    warning = WindWarningNode(parameter_overrides=[
        Parameter("site_file", value=str(site)), Parameter("heartbeat_period", value=0.5)])
    warning.start()
    published = []
    real = warning._publish

    def counted(decision, stamp):
        published.append(time.monotonic())
        real(decision, stamp)
    warning._publish = counted
    _flooded([warning], catch_up=True, ros_workspace=ros_workspace)
    assert len(published) >= 0.5 * FLOOD_S / 0.5, published
    assert warning.heartbeat_timer.caught_up > 0


def test_a_destroyed_timer_is_never_run_by_the_check(tmp_path, default_context):
    """Lifecycle deactivate destroys the heartbeat's timer: the check forgets it."""
    from rclpy.parameter import Parameter

    from cw_ros.nodes.safety_timers import catch_up
    from cw_ros.nodes.wind_warning import WindWarningNode
    site = write_site(tmp_path / "site.yaml")
    warning = WindWarningNode(parameter_overrides=[Parameter("site_file", value=str(site))])
    try:
        warning.start()
        heartbeat = warning.heartbeat_timer
        assert warning.safety_timers == [heartbeat]
        assert heartbeat.run_if_overdue(time.monotonic() + 100.0)      # alive: it ran
        published = warning.published
        warning.trigger_deactivate()
        catch_up([warning], wall=time.monotonic() + 100.0)
        assert warning.published == published and warning.safety_timers == []
    finally:
        warning.destroy_node()
