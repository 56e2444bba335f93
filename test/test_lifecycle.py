"""wind_stats and wind_warning as managed (lifecycle) nodes, across processes (issue 13 item 1).

The nodes run in a child process; this process drives them only through the standard lifecycle
interface (``~/change_state``, ``~/get_state`` with ``lifecycle_msgs``, ``~/transition_event``)
and ``~/set_parameters``, as ``ros2 lifecycle`` and ``ros2 param`` would: a bad file or
parameter leaves a node unconfigured with the reason logged, and fixing it and configuring
again brings it to active without a restart.
"""

import math

import numpy as np
import pytest

from ros_helpers.chain import start, stop, write_params, write_site
from ros_helpers.graph import RosPeer

pytestmark = pytest.mark.ros


class Lifecycle:
    """Client of one managed node's standard lifecycle services and transition events."""

    def __init__(self, peer, node_name):
        from lifecycle_msgs.msg import TransitionEvent
        from lifecycle_msgs.srv import ChangeState, GetState
        self.peer, self.name = peer, node_name
        self.ChangeState, self.GetState = ChangeState, GetState
        self.events = []
        self.subscription = peer.node.create_subscription(
            TransitionEvent, f"/{node_name}/transition_event", self.events.append, 10)
        self.change = peer.node.create_client(ChangeState, f"/{node_name}/change_state")
        self.get = peer.node.create_client(GetState, f"/{node_name}/get_state")

    def wait_ready(self, proc, timeout=60):
        """Until the services answer and the transition events reach this process."""
        ok = self.peer.spin_until(lambda: proc.poll() is not None or (
            self.change.service_is_ready() and self.get.service_is_ready()
            and self.subscription.get_publisher_count() > 0), timeout)
        assert proc.poll() is None, f"{self.name} exited: {stop(proc)[1][-3000:]}"
        assert ok, f"{self.name}: lifecycle services did not come up"
        self.peer.spin_for(0.3)

    def _call(self, client, request, timeout=60):
        future = client.call_async(request)
        assert self.peer.spin_until(future.done, timeout), f"{self.name}: no answer"
        return future.result()

    def state(self):
        """The label of the node's current state (``~/get_state``)."""
        return self._call(self.get, self.GetState.Request()).current_state.label

    def transition(self, label):
        """Request a transition by label (``configure``, ``activate``, ...); its success.

        Returns once the transition events of the request arrived here (their count is known:
        a transition publishes one event into its transition state and one out of it).
        """
        from lifecycle_msgs.msg import Transition
        ids = {"configure": Transition.TRANSITION_CONFIGURE,
               "activate": Transition.TRANSITION_ACTIVATE,
               "deactivate": Transition.TRANSITION_DEACTIVATE,
               "cleanup": Transition.TRANSITION_CLEANUP}
        request = self.ChangeState.Request()
        request.transition.id = ids[label]
        seen = len(self.events)
        success = self._call(self.change, request).success
        assert self.peer.spin_until(lambda: len(self.events) >= seen + 2, 10), self.events
        return success

    def steps(self, first=0):
        """(start, goal) state labels of the transition events received since ``first``."""
        return [(e.start_state.label, e.goal_state.label) for e in self.events[first:]]


CONFIGURE_FAILED = [("unconfigured", "configuring"), ("configuring", "unconfigured")]
CONFIGURED = [("unconfigured", "configuring"), ("configuring", "inactive")]
ACTIVATED = [("inactive", "activating"), ("activating", "active")]


def _bad_site(path):
    site = write_site(path)
    good = site.read_text()
    site.write_text(good.replace("hold_time:", "hold_tme:"))
    return site, good


def _warnings(peer):
    from cw_msgs.msg import WindWarning
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    received = []
    peer.node.create_subscription(WindWarning, "/wind_warning", received.append, QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL))
    return received


def test_a_bad_site_file_leaves_wind_warning_unconfigured_and_fixing_it_brings_it_up(
        tmp_path, ros_workspace):
    site, good = _bad_site(tmp_path / "site.yaml")
    with RosPeer("lifecycle_manager") as peer:
        node = Lifecycle(peer, "wind_warning")
        warnings = _warnings(peer)
        proc = start("wind_warning", "--ros-args", "-p", f"site_file:={site}",
                     "-p", "heartbeat_period:=0.2", env=ros_workspace)
        try:
            node.wait_ready(proc)           # alive: it did not exit on the bad file
            assert node.state() == "unconfigured"
            assert peer.node.count_publishers("/wind_warning") == 0
            # configuring again with the file still bad fails the same way, still alive
            first = len(node.events)
            assert node.transition("configure") is False
            assert node.steps(first) == CONFIGURE_FAILED
            assert node.state() == "unconfigured"
            site.write_text(good)           # the fix, then configure without a restart
            first = len(node.events)
            assert node.transition("configure") is True
            assert node.steps(first) == CONFIGURED
            assert node.state() == "inactive"
            peer.spin_until(lambda: peer.node.count_publishers("/wind_warning") > 0, 10)
            peer.spin_for(1.0)              # five heartbeat periods: nothing while inactive
            assert warnings == []
            first = len(node.events)
            assert node.transition("activate") is True
            assert node.steps(first) == ACTIVATED
            assert node.state() == "active"
            assert peer.spin_until(lambda: warnings, 20), "no warning once active"
            assert warnings[-1].site_id == "test_site" and warnings[-1].fail_safe
            # deactivate and cleanup undo it: no more warnings, then no publisher at all
            assert node.transition("deactivate") is True and node.state() == "inactive"
            peer.spin_for(0.5)
            count = len(warnings)
            peer.spin_for(1.0)
            assert len(warnings) == count
            assert node.transition("cleanup") is True and node.state() == "unconfigured"
            assert peer.spin_until(lambda: peer.node.count_publishers("/wind_warning") == 0,
                                   10)
        finally:
            out, err = stop(proc)
    assert proc.returncode == 0, err[-3000:]
    failed = [line for line in err.splitlines() if "lifecycle: configure failed" in line]
    assert len(failed) == 2 and all("staying unconfigured" in line and "hold_tme" in line
                                    for line in failed), err[-3000:]
    for step in ("configure: unconfigured -> inactive", "activate: inactive -> active",
                 "deactivate: active -> inactive", "cleanup: inactive -> unconfigured"):
        assert f"lifecycle: {step}" in err, err[-3000:]
    assert "[FATAL]" not in err and "Traceback" not in err


@pytest.mark.parametrize("problem", ["parameter", "site"])
def test_a_bad_parameter_or_site_leaves_wind_stats_unconfigured_until_fixed(
        tmp_path, ros_workspace, problem):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters
    site, good = _bad_site(tmp_path / "site.yaml")
    args = ["--ros-args", "-p", f"site_file:={site}"]
    if problem == "parameter":
        site.write_text(good)
        args += ["-p", "window:=5.0"]       # below the range [10, 86400] s
        expect = "parameter window: expected a float in [10.0, 86400.0]"
    else:
        expect = "hold_tme"

    def set_window(value):
        request = SetParameters.Request(parameters=[Parameter(name="window", value=ParameterValue(
            type=ParameterType.PARAMETER_DOUBLE, double_value=value))])
        future = setter.call_async(request)
        assert peer.spin_until(future.done, 30)
        return future.result().results[0]

    with RosPeer("lifecycle_manager") as peer:
        node = Lifecycle(peer, "wind_stats")
        setter = peer.node.create_client(SetParameters, "/wind_stats/set_parameters")
        proc = start("wind_stats", *args, env=ros_workspace)
        try:
            node.wait_ready(proc)
            assert peer.spin_until(setter.service_is_ready, 30)
            assert node.state() == "unconfigured"
            assert peer.node.count_subscribers("/t/wind") == 0      # not listening yet
            if problem == "parameter":      # the standard ~/set_parameters, while unconfigured
                assert set_window(600.0).successful
            else:
                site.write_text(good)
            first = len(node.events)
            assert node.transition("configure") is True, stop(proc)[1][-3000:]
            assert node.transition("activate") is True
            assert node.steps(first) == CONFIGURED + ACTIVATED
            assert node.state() == "active"
            assert peer.spin_until(lambda: peer.node.count_subscribers("/t/wind") > 0, 10)
            refused = set_window(900.0)     # read at configure: refused while active
            assert not refused.successful and "deactivate and clean up first" in refused.reason
        finally:
            out, err = stop(proc)
    assert proc.returncode == 0, err[-3000:]
    failed = [line for line in err.splitlines() if "lifecycle: configure failed" in line]
    assert len(failed) == 1 and expect in failed[0] and "staying unconfigured" in failed[0], err
    assert "lifecycle: activate: inactive -> active" in err


def test_autostart_false_waits_unconfigured_for_a_manager(tmp_path, ros_workspace):
    site = write_site(tmp_path / "site.yaml")
    with RosPeer("lifecycle_manager") as peer:
        node = Lifecycle(peer, "wind_warning")
        proc = start("wind_warning", "--ros-args", "-p", f"site_file:={site}",
                     "-p", "autostart:=false", env=ros_workspace)
        try:
            node.wait_ready(proc)
            assert node.state() == "unconfigured"       # a good file, but nobody asked
            assert node.transition("configure") is True and node.state() == "inactive"
            assert node.transition("activate") is True and node.state() == "active"
        finally:
            out, err = stop(proc)
    assert proc.returncode == 0, err[-3000:]
    assert "autostart is false" in err
    assert err.index("autostart is false") < err.index("lifecycle: configure: unconfigured")


def test_bringup_keeps_serving_after_a_bad_site_and_the_fixed_chain_decides(
        tmp_path, ros_workspace):
    """Both nodes of bringup unconfigured by one bad site file; after the fix, configured and
    activated through their services (wind_stats first), the chain turns wind into warnings."""
    from test_nodes import Driver
    site, good = _bad_site(tmp_path / "site.yaml")
    params = write_params(tmp_path / "params.yaml", site)
    with RosPeer("lifecycle_manager") as peer:
        stats, warning = Lifecycle(peer, "wind_stats"), Lifecycle(peer, "wind_warning")
        drv = Driver(peer)
        proc = start("bringup", params, env=ros_workspace)
        try:
            stats.wait_ready(proc)
            warning.wait_ready(proc)
            assert (stats.state(), warning.state()) == ("unconfigured", "unconfigured")
            site.write_text(good)
            for node in (stats, warning):
                assert node.transition("configure") is True
                assert node.transition("activate") is True
                assert node.state() == "active"
            drv.connected(proc)
            times = 1_800_000_000.0 + np.arange(0.0, 120.0)
            drv.play(times, np.full(times.size, 25.0), math.radians(90.0))
            assert peer.spin_until(lambda: drv.warnings and drv.levels()[-1][0] >= times[-1] - 6,
                                   30)
            assert drv.statistics and abs(drv.statistics[-1].mean_speed - 25.0) < 1e-3
            assert abs(drv.warnings[-1].mean_speed - 25.0) < 1e-3     # decided on the data
        finally:
            out, err = stop(proc)
    assert proc.returncode == 0, err[-3000:]
    assert err.count("lifecycle: configure failed, staying unconfigured") == 2, err[-3000:]
    # configured before wind_warning was activated: the statistics go straight across
    assert "statistics taken directly from wind_stats" in err


@pytest.fixture
def context(ros_workspace):
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx)
    yield ctx
    ctx.try_shutdown()


def _entities(node):
    return (sorted(p.topic_name for p in node.publishers), len(list(node.subscriptions)),
            len(list(node.timers)))


def test_a_programming_error_under_a_manager_returns_to_unconfigured_and_can_retry(
        tmp_path, context, monkeypatch):
    """In process, autostart false (a manager drives it): a bug in configure is an ERROR
    transition (rclpy's error processing), the node ends unconfigured with nothing left
    behind, and a later configure works; every step leaves exactly the entities it should."""
    from rclpy.parameter import Parameter
    import cw_ros.nodes.wind_warning as wind_warning
    real = wind_warning.build_monitor

    def broken(*args, **kwargs):
        raise RuntimeError("a bug in the engine")
    site = write_site(tmp_path / "site.yaml")
    node = wind_warning.WindWarningNode(context=context, parameter_overrides=[
        Parameter("site_file", value=str(site)), Parameter("autostart", value=False)])
    try:
        bare = _entities(node)
        assert node.state_label() == "unconfigured" and bare[1:] == (0, 0)
        monkeypatch.setattr(wind_warning, "build_monitor", broken)
        node.trigger_configure()
        assert node.state_label() == "unconfigured"
        assert isinstance(node.unexpected_error, RuntimeError)
        assert "RuntimeError: a bug in the engine" in node.last_error
        assert _entities(node) == bare
        monkeypatch.setattr(wind_warning, "build_monitor", real)
        node.trigger_configure()
        assert node.state_label() == "inactive" and node.unexpected_error is None
        configured = _entities(node)
        assert set(configured[0]) - set(bare[0]) == {"/wind_warning", "/diagnostics"}
        assert configured[1:] == (0, 0)                     # nothing live while inactive
        node.trigger_activate()
        assert node.state_label() == "active"
        # statistics, road condition, surface updates; the heartbeat
        assert _entities(node)[1:] == (3, 1)
        node.trigger_deactivate()
        assert node.state_label() == "inactive" and _entities(node) == configured
        node.trigger_cleanup()
        assert node.state_label() == "unconfigured" and _entities(node) == bare
    finally:
        node.destroy_node()


def test_parameters_are_writable_only_while_unconfigured(tmp_path, context):
    from rclpy.parameter import Parameter
    from cw_ros.nodes.wind_stats import WindStatsNode
    site = write_site(tmp_path / "site.yaml")
    node = WindStatsNode(context=context, parameter_overrides=[
        Parameter("site_file", value=str(site)), Parameter("autostart", value=False),
        Parameter("gust_window", value="fast")])
    try:
        node.trigger_configure()
        assert node.state_label() == "unconfigured"
        assert "parameter gust_window: expected a float" in node.last_error
        refused, = node.set_parameters([Parameter("gust_window", value=0.1)])  # range [0.25, 60]
        assert not refused.successful and "gust_window" in node.parameter_errors
        accepted, = node.set_parameters([Parameter("gust_window", value=3.0)])
        assert accepted.successful and not node.parameter_errors
        node.trigger_configure()
        assert node.state_label() == "inactive" and node.last_error == ""
        mast = node.scheduler.statistics["mast"]
        assert (mast.window, mast.gust_window) == (600.0, 3.0)
        locked, = node.set_parameters([Parameter("window", value=900.0)])
        assert not locked.successful and "inactive: deactivate and clean up first" in locked.reason
        own, = node.set_parameters([Parameter("autostart", value=True)])
        assert not own.successful                            # read-only
        node.trigger_cleanup()
        again, = node.set_parameters([Parameter("window", value=900.0)])
        assert again.successful
        node.trigger_configure()
        assert node.state_label() == "inactive"
        assert node.scheduler.statistics["mast"].window == 900.0     # read again at configure
    finally:
        node.destroy_node()
