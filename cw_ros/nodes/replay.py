"""``replay``: publish a recorded bag on its topics with the recorded timing, and ``/clock``.

``replay BAG [--rate R] [--start-offset S] [--duration D] [--loop] [--topics T ...]
[--remap FROM:=TO ...] [--clock-hz HZ | --no-clock] [--ros-args ...]``

``BAG`` is a rosbag2 folder, a single ``.mcap`` or a single ``.db3`` file.  Messages go out as
the recorded CDR bytes (no re-encoding) with the QoS recorded in the bag's metadata (reliable,
volatile, depth 100 where none was recorded).  ``/clock`` (``rosgraph_msgs/Clock``) carries the
log time of the message about to be published and ticks ``--clock-hz`` times per wall second in
between, so nodes run with ``use_sim_time:=true`` see the recorded time.  ``ros2 bag`` is not on
PyPI; this is the project's own player.  It logs the type of each topic it plays and warns for
a topic whose type it cannot decode.  A damaged bag is played around the damage (every message
the reader can trust), then what was lost (byte ranges, counts) is reported and the exit
status is 1; a bag that is missing or empty is an error (exit 1) before anything is played.
"""

import argparse
import importlib
import sys
import threading
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock

from cw_ros.bags.lockstep import Lockstep
from cw_ros.bags.reader import BagDamaged, BagError, read_messages, topics
from cw_ros.bags.replay import Pacer, ReplayOptions, select
from cw_ros.messages import stamp_seconds
from cw_ros.nodes.common import init_rclpy, seconds_to_stamp, stop_signals

_RELIABILITY = {"reliable": ReliabilityPolicy.RELIABLE,
                "best_effort": ReliabilityPolicy.BEST_EFFORT,
                1: ReliabilityPolicy.RELIABLE, 2: ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {"transient_local": DurabilityPolicy.TRANSIENT_LOCAL,
               "volatile": DurabilityPolicy.VOLATILE,
               1: DurabilityPolicy.TRANSIENT_LOCAL, 2: DurabilityPolicy.VOLATILE}


def recorded_qos(profiles):
    """The rclpy QoS of a rosbag2 ``offered_qos_profiles`` entry (list of dicts or YAML text)."""
    import yaml
    if isinstance(profiles, str):
        profiles = yaml.safe_load(profiles) if profiles.strip() else []
    qos = QoSProfile(depth=100, history=HistoryPolicy.KEEP_LAST,
                     reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
    if profiles:
        first = profiles[0]
        qos.reliability = _RELIABILITY.get(first.get("reliability"), qos.reliability)
        qos.durability = _DURABILITY.get(first.get("durability"), qos.durability)
        depth = first.get("depth") or 0
        qos.depth = max(int(depth), 100)
    return qos


def build_parser():
    """The parser of ``replay``'s own options (``test/test_docs.py`` checks the docs by it)."""
    parser = argparse.ArgumentParser(prog="replay", description=__doc__.split("\n\n")[0])
    parser.add_argument("bag", help="rosbag2 folder, .mcap or .db3 file")
    parser.add_argument("--rate", type=float, default=1.0, help="speed-up factor (default 1)")
    parser.add_argument("--start-offset", type=float, default=0.0, metavar="S",
                        help="skip the first S seconds of the bag")
    parser.add_argument("--duration", type=float, default=None, metavar="D",
                        help="play D seconds of bag time")
    parser.add_argument("--loop", action="store_true", help="start again at the end")
    parser.add_argument("--topics", nargs="+", default=None, help="play only these topics")
    parser.add_argument("--remap", nargs="+", default=[], metavar="FROM:=TO",
                        help="publish bag topic FROM on TO")
    parser.add_argument("--clock-hz", type=float, default=100.0,
                        help="/clock ticks per wall second between messages (default 100)")
    parser.add_argument("--no-clock", action="store_true", help="do not publish /clock")
    parser.add_argument("--wait-for-subscribers", type=float, default=0.0, metavar="S",
                        help="before playing, wait up to S seconds until every topic has a "
                             "subscriber and, with --lockstep, TOPIC a publisher (messages sent "
                             "before discovery would be lost)")
    parser.add_argument("--lockstep", default=None, metavar="TOPIC",
                        help="pace by what the chain has processed: before each message, wait "
                             "until the cw_msgs/WindStatistics on TOPIC of EVERY anemometer "
                             "(header.frame_id) are stamped within --lockstep-lag of the "
                             "previous message, or of that anemometer's newest sample played "
                             "when it fell silent; an anemometer counts once replay has played "
                             "its samples and the chain has reported on it, before that any "
                             "statistics count (tests, and replays as fast as the chain keeps "
                             "up, whatever the machine's speed)")
    parser.add_argument("--lockstep-lag", type=float, default=2.0, metavar="S",
                        help="s of bag time the clock may lead the chain's statistics "
                             "(default 2; below the site's stale_after)")
    parser.add_argument("--lockstep-timeout", type=float, default=10.0, metavar="S",
                        help="wall seconds to wait at most per message (a dead chain does not "
                             "stall the replay); an anemometer whose statistics did not move "
                             "during a wait that timed out is not waited for again until they "
                             "catch up (default 10)")
    return parser


def parse_args(argv):
    """Command-line options (ROS arguments removed)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    remap = {}
    for entry in args.remap:
        source, sep, target = entry.partition(":=")
        if not sep or not source or not target:
            parser.error(f"--remap: expected FROM:=TO, got {entry!r}")
        remap[source] = target
    try:
        options = ReplayOptions(args.rate, args.start_offset, args.duration, args.loop,
                                tuple(args.topics) if args.topics else None, remap)
    except ValueError as exc:
        parser.error(str(exc))
    if not args.clock_hz > 0:
        parser.error(f"--clock-hz: must be > 0, got {args.clock_hz}")
    if not 0 <= args.lockstep_lag < float("inf"):
        parser.error(f"--lockstep-lag: must be a finite number >= 0 s, got {args.lockstep_lag}")
    if not args.lockstep_timeout > 0:
        parser.error(f"--lockstep-timeout: must be > 0 s, got {args.lockstep_timeout}")
    return args, options


class Player:
    """Publishes the selected messages of a bag on time; owns the node and its publishers."""

    def __init__(self, node, bag, options, clock_hz=100.0, publish_clock=True, lockstep=None,
                 lockstep_lag=2.0, lockstep_timeout=10.0):
        self.node, self.bag, self.options = node, bag, options
        self.lockstep_timeout = float(lockstep_timeout)
        self.publish_retries = 0         # publishes refused by the middleware and retried
        self.lockstep = None             # the per-anemometer rule (cw_ros.bags.lockstep)
        self._samples = {}               # bag topic -> WindSample class, when in lockstep
        if lockstep:
            from cw_msgs.msg import WindStatistics
            self.lockstep = Lockstep(lockstep_lag)
            self._lockstep_topic = node.resolve_topic_name(lockstep)
            self._lockstep_subscription = node.create_subscription(
                WindStatistics, lockstep, self._on_processed,
                QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE))
        self.publishers = {}
        infos = topics(bag)
        for name in sorted(set(options.topics or ()) - {info.name for info in infos}):
            node.get_logger().warn(f"{name}: asked to play it, but the bag has no such topic")
        for info in infos:
            if options.topics is not None and info.name not in options.topics:
                continue
            cls = message_type(info.msgtype)
            if cls is None:
                node.get_logger().warn(
                    f"{info.name}: type {info.msgtype or '(none recorded)'} cannot be decoded "
                    "here (not built); topic skipped")
                continue
            node.get_logger().info(f"{info.name}: {info.msgtype}")
            self.publishers[info.name] = node.create_publisher(
                cls, options.target(info.name), recorded_qos(info.offered_qos_profiles))
            if self.lockstep is not None and info.msgtype == "cw_msgs/msg/WindSample":
                self._samples[info.name] = cls
        self.clock = node.create_publisher(Clock, "/clock", 10) if publish_clock else None
        self.clock_period = 1.0 / clock_hz
        self.published = 0
        self._stop = threading.Event()

    def wait_for_subscribers(self, timeout):
        """Wait up to ``timeout`` s until every publisher has at least one subscription."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not self._stop.is_set():
            # in lockstep the statistics too: the chain's first ones, sent before the player's
            # subscription matched, would be lost and the start wait for them until the timeout
            if all(p.get_subscription_count() > 0 for p in self.publishers.values()) and (
                    self.lockstep is None or self.node.count_publishers(self._lockstep_topic)):
                time.sleep(0.2)  # let the matched readers finish their handshake
                return True
            time.sleep(0.02)
        return False

    def flush(self, timeout=5.0):
        """Wait until reliable subscribers acknowledged everything.

        Otherwise the last messages would be lost when the process ends right after them.
        """
        from rclpy.duration import Duration
        for publisher in self.publishers.values():
            publisher.wait_for_all_acked(Duration(seconds=timeout))

    def stop(self):
        """Stop at the next message."""
        self._stop.set()

    def _on_processed(self, msg):
        self.lockstep.on_statistics(msg.header.frame_id, stamp_seconds(msg.header.stamp))

    def _fed(self, message):
        """Lockstep: note the anemometer and stamp of a WindSample about to be published."""
        cls = self._samples.get(message.topic)
        if cls is not None:
            try:   # the recorded CDR bytes; about 40 us a message, only in lockstep
                header = deserialize_message(message.message, cls).header
            except Exception:   # not decodable: the chain cannot use it either
                return
            self.lockstep.on_sample(header.frame_id, stamp_seconds(header.stamp))

    def _wait_for_chain(self, log_time_ns):
        """Lockstep: spin until every known anemometer's statistics reached its target.

        The rule is :class:`cw_ros.bags.lockstep.Lockstep`'s; at most ``lockstep_timeout`` wall
        seconds, after which the anemometers whose statistics did not move are excused.
        """
        clock = log_time_ns * 1e-9
        late = self.lockstep.behind(clock)
        if not late:
            return
        before = dict(self.lockstep.processed)
        deadline = time.monotonic() + self.lockstep_timeout
        while late and not self._stop.is_set():
            if time.monotonic() >= deadline:
                excused = self.lockstep.timed_out(late, before)
                self.node.get_logger().warn(
                    f"lockstep: waited {self.lockstep_timeout:g} s for the statistics of "
                    f"{', '.join(late)} to reach the clock {clock:.3f} (newest: "
                    + ", ".join(f"{a} {self.lockstep.processed.get(a, float('nan')):.3f}"
                                for a in late) + ") "
                    + (f"; {', '.join(excused)} did not move and are not waited for until they "
                       "catch up" if excused else "(chain slow or dead)"),
                    throttle_duration_sec=5.0)
                return
            rclpy.spin_once(self.node, timeout_sec=0.005)
            late = self.lockstep.behind(clock)

    def _publish_clock(self, log_time_ns):
        if self.clock is not None:
            msg = Clock()
            seconds_to_stamp(msg.clock, log_time_ns * 1e-9)
            self.clock.publish(msg)

    def run(self):
        """Play (and loop) until the end or :meth:`stop`; raises BagError on a damaged bag."""
        pacer = Pacer(self.options.rate)
        loop_offset = 0
        while not self._stop.is_set():
            first = last = None
            for message in select(read_messages(self.bag, deserialize=False), self.options):
                publisher = self.publishers.get(message.topic)
                if publisher is None:
                    continue
                log_time = message.log_time + loop_offset
                first = log_time if first is None else first
                if self.lockstep is not None and last is not None:
                    self._wait_for_chain(last)
                self._wait(pacer, log_time)
                if self._stop.is_set():
                    return
                self._publish_clock(log_time)
                if self.lockstep is not None:
                    self._fed(message)
                self._publish(publisher, message)  # the recorded CDR bytes
                self.published += 1
                last = log_time
            if not self.options.loop or first is None:
                return
            loop_offset += (last - first) + int(1e9 * self.clock_period * self.options.rate)

    def _publish(self, publisher, message, tries=200, pause=0.01):
        """Publish, retrying while the middleware refuses (its reliable history is full).

        Fast DDS refuses a reliable sample ("cannot publish data") when the history is full of
        unacknowledged ones and a slow subscriber (a loaded machine) has not caught up within
        its blocking time; waiting lets the acknowledgements arrive.  After ``tries`` refusals
        (2 s) the error is raised: a subscriber that stalled that long is not a transient.
        """
        from rclpy._rclpy_pybind11 import RCLError
        for attempt in range(tries):
            try:
                return publisher.publish(message.message)
            except RCLError:
                if attempt == tries - 1:
                    raise
                self.publish_retries += 1
                time.sleep(pause)

    def _wait(self, pacer, log_time):
        """Wait for the message's deadline, ticking /clock in between."""
        if self.clock is None or pacer.anchor_wall is None:
            pacer.wait(log_time, self._stop.is_set)
            return
        due = pacer.deadline(log_time)
        while not self._stop.is_set():
            now = pacer.clock()
            if now >= due - self.clock_period:
                break
            pacer.sleep(self.clock_period)
            elapsed = pacer.clock() - pacer.anchor_wall
            tick = pacer.anchor_log + int(elapsed * self.options.rate * 1e9)
            self._publish_clock(min(tick, log_time))
        pacer.wait(log_time, self._stop.is_set)


def message_type(typename):
    """The rclpy class of ``pkg/msg/Type``, or None when it is not built."""
    package, _, name = typename.partition("/msg/")
    if not (package and name):
        return None
    try:
        return getattr(importlib.import_module(f"{package}.msg"), name)
    except (ImportError, AttributeError):
        return None


def main(args=None):
    """Run ``replay``; return an exit status."""
    argv = list(sys.argv if args is None else args)
    # own options end at --ros-args (remove_ros_args would also eat FROM:=TO remappings)
    own = argv[1:argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    cli, options = parse_args(own)
    init_rclpy([argv[0], *argv[1 + len(own):]])
    node = rclpy.create_node("replay")
    status, player = 0, None
    # Ctrl-C or SIGTERM stops at the next message; what was played is flushed as at the end
    with stop_signals(on_stop=lambda: player is not None and player.stop()):
        try:
            player = Player(node, cli.bag, options, cli.clock_hz, not cli.no_clock,
                            cli.lockstep, cli.lockstep_lag, cli.lockstep_timeout)
            node.get_logger().info(f"playing {cli.bag} at rate {options.rate}: "
                                   f"{', '.join(sorted(player.publishers)) or 'no topics'}")
            if cli.wait_for_subscribers > 0:
                player.wait_for_subscribers(cli.wait_for_subscribers)
            player.run()
            player.flush()
            timeouts = player.lockstep.timeouts if player.lockstep is not None else 0
            retried = (f" ({player.publish_retries} publishes retried after the middleware "
                       "refused them)" if player.publish_retries else "")
            timed_out = f" ({timeouts} lockstep waits timed out)" if timeouts else ""
            node.get_logger().info(f"done: {player.published} messages{retried}{timed_out}")
        except BagDamaged as exc:
            if player is not None:
                player.flush()   # what was played reaches the subscribers before the exit
            played = player.published if player is not None else 0
            print(f"replay: INCOMPLETE: {played} messages played, but {exc}",
                  file=sys.stderr, flush=True)
            status = 1
        except BagError as exc:
            print(f"replay: error: {exc}", file=sys.stderr, flush=True)
            status = 1
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
    return status


if __name__ == "__main__":
    raise SystemExit(main())
