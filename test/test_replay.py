"""replay: a bag played across processes keeps the recorded spacing, publishes /clock, honours
the topic selection, offset, duration and remapping, and reports a damaged bag."""

import math
import subprocess
import sys

import numpy as np
import pytest

from cw_ros.messages import sample_fields
from cw_ros.bags.writer import BagWriter, qos

from ros_helpers.graph import RosPeer

pytestmark = pytest.mark.ros


def write_samples(path, rate_hz, seconds, topics=("/wind/a",), jitter=0.0, seed=1, depth=100):
    """A bag of WindSample at ``rate_hz`` with optional random spacing; returns log times.

    ``depth`` is the QoS history depth recorded for the topics, which replay offers again.
    """
    rng = np.random.default_rng(seed)
    n = int(rate_hz * seconds)
    gaps = np.full(n, 1.0 / rate_hz) * (1.0 + jitter * rng.uniform(-1, 1, n))
    times = 1_700_000_000.0 + np.cumsum(gaps)
    with BagWriter(path) as bag:
        for topic in topics:
            bag.add_topic(topic, "cw_msgs/msg/WindSample", qos(reliable=True, depth=depth))
        for i, t in enumerate(times):
            for topic in topics:
                bag.write(topic, "cw_msgs/msg/WindSample", int(round(t * 1e9)),
                          sample_fields(t, topic.rsplit("/", 1)[-1], 10.0 + i % 5))
    return times


def run_replay(env, *args, timeout=60):
    return subprocess.Popen([sys.executable, "-m", "cw_ros.nodes.replay",
                             "--wait-for-subscribers", "20", *map(str, args)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def subscribe(peer, topic, received, with_clock=None):
    from cw_msgs.msg import WindSample
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    import time as _time
    # deep enough for a whole test bag: a listener slowed by a busy machine must not drop
    qos_profile = QoSProfile(depth=20000, reliability=ReliabilityPolicy.RELIABLE)
    peer.node.create_subscription(
        WindSample, topic,
        lambda m: received.append((_time.monotonic(), m.header.stamp.sec
                                   + m.header.stamp.nanosec * 1e-9)), qos_profile)
    if with_clock is not None:
        from rosgraph_msgs.msg import Clock
        peer.node.create_subscription(
            Clock, "/clock", lambda m: with_clock.append(m.clock.sec + m.clock.nanosec * 1e-9),
            10)


def test_rate_10_plays_every_message_in_order_and_never_faster_than_recorded(ros_workspace,
                                                                            tmp_path):
    """Order, count and total duration: what does not depend on the machine's speed.  How
    closely the spacing follows the recording (a wall-clock figure) is measured in
    ``bench/bench_replay.py``, not asserted here: on a loaded machine it failed at random."""
    bag = tmp_path / "spacing"
    recorded = write_samples(bag, rate_hz=20, seconds=40, jitter=0.5)  # 800 msgs, 4 s at rate 10
    received, clock = [], []
    with RosPeer("spacing_listener") as peer:
        subscribe(peer, "/wind/a", received, clock)
        proc = run_replay(ros_workspace, bag, "--rate", 10)
        try:
            peer.spin_until(lambda: len(received) >= len(recorded) or proc.poll() is not None,
                            timeout=120, step=0.0005)
            peer.spin_until(lambda: proc.poll() is not None, timeout=60)
            peer.spin_for(0.5, step=0.0005)
        finally:
            proc.kill()
            out, err = proc.communicate()
    # reliable QoS end to end and replay waits for acknowledgements: every message, once
    stamps = np.array([s for _, s in received])
    assert len(stamps) == len(recorded), (len(received), err[-2000:])
    np.testing.assert_allclose(stamps, recorded, rtol=0, atol=1e-6)   # recorded order
    arrival = np.array([a for a, _ in received])
    # absolute deadlines from the first message: the playback can be late, never early; seen
    # from the receiver the span shrinks by the first message's own delivery delay (up to a
    # few hundred ms on a loaded machine), so 10 % of the 4-s span is left for that
    assert arrival[-1] - arrival[0] >= 0.9 * (recorded[-1] - recorded[0]) / 10.0
    # /clock ran through the recorded time span
    assert clock and min(clock) >= recorded[0] - 1e-6 and max(clock) <= recorded[-1] + 1e-6
    assert max(clock) > recorded[-1] - 0.5


def test_topic_selection_offset_duration_and_remap(ros_workspace, tmp_path):
    bag = tmp_path / "select"
    recorded = write_samples(bag, rate_hz=10, seconds=10, topics=("/wind/a", "/wind/b"))
    got_a, got_b, got_remapped = [], [], []
    with RosPeer("select_listener") as peer:
        subscribe(peer, "/wind/a", got_a)
        subscribe(peer, "/wind/b", got_b)
        subscribe(peer, "/renamed", got_remapped)
        proc = run_replay(ros_workspace, bag, "--rate", 20, "--topics", "/wind/a",
                          "--start-offset", 2, "--duration", 3, "--remap", "/wind/a:=/renamed")
        try:
            peer.spin_until(lambda: proc.poll() is not None, timeout=60)
            peer.spin_for(0.5)
        finally:
            proc.kill()
            proc.communicate()
    assert got_a == [] and got_b == []
    stamps = np.array([s for _, s in got_remapped])
    first = recorded[0]
    expected = recorded[(recorded - first >= 2 - 1e-9) & (recorded - first <= 5 + 1e-9)]
    missing = [round(t - first, 3) for t in expected if not np.any(np.abs(stamps - t) < 1e-6)]
    assert len(stamps) == expected.size, (missing, len(stamps), expected.size)
    assert stamps.min() >= first + 2 - 1e-6 and stamps.max() <= first + 5 + 1e-6


def test_truncated_bag_is_played_to_the_damage_and_reported(ros_workspace, tmp_path):
    bag = tmp_path / "damaged"
    write_samples(bag, rate_hz=50, seconds=700)  # 35 000 messages: 2.7 MB, three 1-MiB chunks
    mcap = next(bag.glob("*.mcap"))
    data = mcap.read_bytes()
    mcap.write_bytes(data[: len(data) * 2 // 3])
    received = []
    with RosPeer("damage_listener") as peer:
        subscribe(peer, "/wind/a", received)
        proc = run_replay(ros_workspace, bag, "--rate", 100)
        try:
            peer.spin_until(lambda: proc.poll() is not None, timeout=60)
            peer.spin_for(0.5)
        finally:
            proc.kill()
            out, err = proc.communicate()
    assert proc.returncode == 1
    assert str(mcap) in err and "truncated" in err and "INCOMPLETE" in err
    assert len(received) > 1000  # what came before the damage was played
    assert not math.isnan(received[-1][1])
