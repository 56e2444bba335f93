"""``record``: write topics of the live graph to a rosbag2 MCAP bag.

``ros2 bag record`` is not on PyPI; this is the project's own recorder.
``record OUT --topics T [T ...] [--duration S] [--ros-args ...]``: subscribes to each topic
once it appears (its type taken from the graph), stores the received CDR bytes unchanged at
the receive time of the node clock (sim time under ``use_sim_time``), and writes the bag
atomically when stopped (Ctrl-C / SIGINT / SIGTERM, or after ``--duration`` wall seconds).
While it runs the bag is ``OUT.part/`` and what was received is flushed to its file every
``--flush-period`` wall seconds, so a crash or SIGKILL loses at most that much: the folder
reads with ``crosswind bags info OUT.part`` and ``crosswind bags recover OUT.part`` makes it
the bag ``OUT``.
The warning topic is subscribed TRANSIENT_LOCAL so its current state is recorded even when
the recorder starts late.
"""

import argparse
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from cw_ros.bags.writer import BagWriter, qos
from cw_ros.nodes.common import clock_seconds, init_rclpy, stop_signals
from cw_ros.nodes.replay import message_type


def build_parser():
    """The parser of ``record``'s own options (``test/test_docs.py`` checks the docs by it)."""
    parser = argparse.ArgumentParser(prog="record", description=__doc__.split("\n\n")[0])
    parser.add_argument("out", help="bag folder to write")
    parser.add_argument("--topics", nargs="+", required=True)
    parser.add_argument("--duration", type=float, default=None, help="stop after S wall s")
    parser.add_argument("--overwrite", action="store_true")
    parser.add_argument("--flush-period", type=float, default=1.0, metavar="S",
                        help="write what was received to the file every S wall seconds "
                             "(a crash loses at most that much; default 1)")
    return parser


def main(args=None):
    """Run ``record``; return an exit status."""
    argv = list(sys.argv if args is None else args)
    own = argv[1:argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    parser = build_parser()
    cli = parser.parse_args(own)
    if not cli.flush_period > 0:
        parser.error(f"--flush-period: must be > 0 s, got {cli.flush_period}")
    try:
        bag = BagWriter(cli.out, overwrite=cli.overwrite, visible=True)
    except FileExistsError as exc:
        print(f"record: error: {exc}", file=sys.stderr, flush=True)
        return 2
    init_rclpy([argv[0], *argv[1 + len(own):]])
    with stop_signals() as stop:
        return _record(cli, bag, rclpy.create_node("record"), stop)


def _record(cli, bag, node, stop):
    """Record until ``stop``, ``--duration`` or shutdown; close the bag whatever happens."""
    wanted = {"/" + t.lstrip("/") for t in cli.topics}
    subscribed = {}

    def discover():
        for name, types in node.get_topic_names_and_types():
            if name in wanted and name not in subscribed and types:
                cls = message_type(types[0])
                if cls is None:
                    continue
                latched = node.get_publishers_info_by_topic(name)
                transient = any(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                for i in latched)
                profile = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_LAST,
                                     reliability=ReliabilityPolicy.RELIABLE,
                                     durability=DurabilityPolicy.TRANSIENT_LOCAL if transient
                                     else DurabilityPolicy.VOLATILE)
                bag.add_topic(name, types[0], qos(transient_local=transient, depth=100))
                subscribed[name] = node.create_subscription(
                    cls, name, lambda data, n=name, t=types[0]: bag.write_raw(
                        n, t, int(clock_seconds(node) * 1e9), data), profile, raw=True)
                node.get_logger().info(f"recording {name} ({types[0]})")

    start = last_flush = time.monotonic()
    try:
        while rclpy.ok() and not stop.is_set():
            now = time.monotonic()
            if cli.duration is not None and now - start > cli.duration:
                break
            if now - last_flush >= cli.flush_period:
                bag.flush()
                last_flush = now
            discover()
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        bag.close()
        print(f"record: {bag.count} messages on {len(subscribed)} topic(s) -> {cli.out}",
              flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
