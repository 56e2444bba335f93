"""``replay --lockstep`` across processes, per anemometer (issue 11 item 5): a bag of two
anemometers played into the real ``wind_stats`` (sim time, another process) whose statistics
reach the player through a relay in this process.

- The relay holds back one anemometer's statistics after a stamp: the player must not let the
  clock run past that stamp + lag, although the other anemometer's statistics are up to date
  (the single newest stamp over all anemometers, the old rule, ran to the end of the bag).  The
  bound is exact, whatever the machine's speed; released, the replay plays to the end.
- One anemometer falls silent in the bag, and a ``--loop`` (whose repeated stamps
  ``wind_stats`` rejects): neither stalls the replay (a rule that waited for every anemometer to
  reach the clock would wait the whole --lockstep-timeout at every message).
The rule itself, case by case: ``test_lockstep.py``.
"""

import math

import pytest

from cw_ros.bags.writer import BagWriter, qos
from cw_ros.messages import sample_fields

from ros_helpers.chain import start, stop, write_site
from ros_helpers.graph import RosPeer
from test_replay import run_replay

pytestmark = pytest.mark.ros

T0 = 1_700_000_000.0
A, B = "mast_a", "mast_b"
DT = 0.1            # s between samples (10 Hz per anemometer)
LAG = 2.0           # --lockstep-lag (the default)
CHAIN, RELAYED = "/chain/statistics", "/relayed/statistics"


def _stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def write_bag(path, seconds, silent_after=None):
    """Samples of A and B every DT s for ``seconds``; B none after ``silent_after`` s."""
    with BagWriter(path) as bag:
        for name in (A, B):
            bag.add_topic(f"/t/wind/{name}", "cw_msgs/msg/WindSample", qos(reliable=True))
        for k in range(1, int(round(seconds / DT)) + 1):
            t = T0 + k * DT
            for name in (A, B):
                if name == B and silent_after is not None and k * DT > silent_after:
                    continue
                bag.write(f"/t/wind/{name}", "cw_msgs/msg/WindSample", int(round(t * 1e9)),
                          sample_fields(t, name, 12.0 + (k % 7)))
    return path


def start_wind_stats(tmp_path, env):
    anemometers = [{"id": n, "topic": f"/t/wind/{n}", "height": 10.0, "roughness_length": 0.05}
                   for n in (A, B)]
    site = write_site(tmp_path / "site.yaml", stale_after=10.0,
                      extra={"anemometers": anemometers})
    return start("wind_stats", "--ros-args", "-p", f"site_file:={site}", "-p",
                 "use_sim_time:=true", "-p", f"statistics_topic:={CHAIN}", env=env)


class Relay:
    """Forwards the chain's statistics to the player; can hold back B's after a stamp."""

    def __init__(self, peer, hold_after=None):
        from cw_msgs.msg import WindStatistics
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.peer, self.hold_after = peer, hold_after
        self.out = peer.node.create_publisher(WindStatistics, RELAYED, reliable)
        self.held, self.newest = [], {}
        self.clock = -math.inf
        peer.node.create_subscription(WindStatistics, CHAIN, self._on_statistics, reliable)
        peer.node.create_subscription(Clock, "/clock", self._on_clock, 100)

    def _on_clock(self, msg):
        self.clock = max(self.clock, msg.clock.sec + msg.clock.nanosec * 1e-9)

    def _on_statistics(self, msg):
        name, t = msg.header.frame_id, _stamp(msg)
        self.newest[name] = max(self.newest.get(name, -math.inf), t)
        if name == B and self.hold_after is not None and t > self.hold_after:
            self.held.append(msg)
        else:
            self.out.publish(msg)

    def release(self):
        self.hold_after = None
        for msg in self.held:
            self.out.publish(msg)
        self.held.clear()

    def connected(self, chain, timeout=30):
        node = self.peer.node
        ok = self.peer.spin_until(lambda: chain.poll() is not None or (
            node.count_publishers(CHAIN) > 0 and node.count_subscribers("/t/wind/" + A) > 0
            and node.count_subscribers("/t/wind/" + B) > 0), timeout)
        assert chain.poll() is None, stop(chain)[1][-3000:]
        assert ok, "wind_stats did not come up"
        self.peer.spin_for(0.5)   # let the matched readers finish their handshake


def test_the_clock_waits_for_the_lagging_anemometer_not_the_fastest(ros_workspace, tmp_path):
    bag = write_bag(tmp_path / "two", seconds=60.0)
    hold = T0 + 20.0             # B's statistics stamped after this are held back
    chain = start_wind_stats(tmp_path, ros_workspace)
    try:
        with RosPeer("lockstep_relay") as peer:
            relay = Relay(peer, hold_after=hold)
            relay.connected(chain)
            # a timeout far beyond the test: a wait here never ends by it
            replay = run_replay(ros_workspace, bag, "--rate", 20, "--lockstep", RELAYED,
                                "--lockstep-lag", LAG, "--lockstep-timeout", 600)
            try:
                # the chain has processed A to 1 s past the hold: the old rule (newest stamp
                # of any anemometer) lets the clock go on from here, to the end of the bag
                if not peer.spin_until(lambda: relay.newest.get(A, -math.inf) >= hold + 1.0
                                       or replay.poll() is not None, 120):
                    pytest.fail(f"no statistics of A past {hold + 1.0 - T0:.0f} s: "
                                f"{ {k: v - T0 for k, v in relay.newest.items()} }, clock "
                                f"{relay.clock - T0:.1f}; replay: {stop(replay)[1][-1500:]}; "
                                f"wind_stats: {stop(chain)[1][-1500:]}")
                peer.spin_for(3.0)
                # B fed to clock t needs B's statistics >= t - LAG; they stop at `hold`, so no
                # message after hold + LAG is let out but the one right after it (its clock)
                held_clock = relay.clock
                assert held_clock <= hold + LAG + DT + 1e-3, (
                    f"the clock ran to {held_clock - T0:.1f} s past B's statistics held at "
                    f"{hold - T0:.0f} s")
                assert replay.poll() is None, replay.communicate()[1][-2000:]
                assert relay.held, "no statistics of B held back"
                assert held_clock >= hold + LAG - 1.0, held_clock - T0   # not stuck earlier
                assert relay.newest[A] <= hold + LAG + DT, relay.newest[A] - T0
                relay.release()
                assert peer.spin_until(lambda: replay.poll() is not None, 120), "replay hung"
            finally:
                out, err = stop(replay)
        assert replay.returncode == 0, err[-2000:]
        assert relay.clock >= T0 + 60.0 - 1e-3
        assert "lockstep waits timed out" not in err, err[-2000:]
    finally:
        stop(chain)


@pytest.mark.parametrize("case", ["silent", "loop"])
def test_a_silent_anemometer_or_a_loop_does_not_stall_the_replay(ros_workspace, tmp_path, case):
    # silent: B stops at 10 s of 40; loop: 15 s of both, played again and again (wind_stats
    # rejects the repeated stamps, both turn STALE) until the clock is 40 s past the start
    bag = write_bag(tmp_path / case, seconds=40.0 if case == "silent" else 15.0,
                    silent_after=10.0 if case == "silent" else None)
    chain = start_wind_stats(tmp_path, ros_workspace)
    try:
        with RosPeer("lockstep_relay") as peer:
            relay = Relay(peer)
            relay.connected(chain)
            extra = ("--loop",) if case == "loop" else ()
            replay = run_replay(ros_workspace, bag, "--rate", 20, "--lockstep", RELAYED,
                                "--lockstep-timeout", 600, *extra)
            try:
                # 40 s of bag at rate 20 take 2 s; one timed-out wait would take 600 s
                done = peer.spin_until(lambda: replay.poll() is not None
                                       or relay.clock >= T0 + 40.0, 120)
                assert done, ("replay stalled", relay.clock - T0, relay.newest)
                if case == "loop":
                    assert replay.poll() is None
                    stop(replay)
                else:
                    assert peer.spin_until(lambda: replay.poll() is not None, 60)
            finally:
                out, err = stop(replay)
        if case == "silent":
            assert replay.returncode == 0, err[-2000:]
            assert "lockstep waits timed out" not in err, err[-2000:]
        assert "lockstep: waited" not in err, err[-2000:]
        # the chain went on: B, silent, was reported STALE at the clock beyond its silence
        # (beyond the 15 s of the loop's first pass)
        silent_since = 10.0 if case == "silent" else 15.0
        assert relay.newest[B] > T0 + silent_since + 10.0, relay.newest
    finally:
        stop(chain)


@pytest.mark.parametrize("option, value", [("--lockstep-lag", "-1"), ("--lockstep-lag", "nan"),
                                           ("--lockstep-timeout", "0")])
def test_a_bad_lockstep_option_is_refused_by_name(ros_workspace, capsys, option, value):
    from cw_ros.nodes.replay import parse_args
    with pytest.raises(SystemExit):
        parse_args(["bag", "--lockstep", "/s", option, value])
    assert f"{option}: must be" in capsys.readouterr().err
