"""replay of single ``.mcap`` files (issue 15, items 2 and 6): the shipped storm and a plain
MCAP log play, an empty file is a clear error, and a topic whose type cannot be decoded is
named in a warning while the others play."""

import random
import shutil
import subprocess
import sys

import pytest
from mcap.writer import Writer as McapWriter

from cw_ros.bags.reader import BagDamaged, read_messages
from cw_ros.bags.writer import RotatingMcapLog, mcap_schema
from cw_ros.messages import sample_fields

from ros_helpers.chain import ROOT
from ros_helpers.graph import RosPeer
from test_replay import subscribe, write_samples

ROOT_STORM = ROOT / "data" / "demo_storm"

pytestmark = pytest.mark.ros


def replay(env, *args):
    return subprocess.Popen([sys.executable, "-m", "cw_ros.nodes.replay",
                             "--wait-for-subscribers", "20", *map(str, args)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def play_and_count(env, path, topic, *args):
    received = []
    with RosPeer("file_listener") as peer:
        subscribe(peer, topic, received)
        proc = replay(env, path, *args)
        try:
            peer.spin_until(lambda: proc.poll() is not None, timeout=120)
            peer.spin_for(0.5)
        finally:
            proc.kill()
            out, err = proc.communicate()
    return proc.returncode, received, err


def test_replay_of_the_shipped_storm_as_a_single_mcap_file(ros_workspace, tmp_path):
    file = tmp_path / "demo_storm.mcap"
    shutil.copyfile(ROOT_STORM / "demo_storm.mcap", file)
    topic = "/demo_viaduct/wind/pier4_mast"
    first = next(read_messages(file)).log_time
    expected = sum(1 for m in read_messages(file, deserialize=False)
                   if m.topic == topic and m.log_time - first <= 119.75e9)  # off the 0.5-s grid
    status, received, err = play_and_count(ros_workspace, file, topic, "--rate", "200",
                                           "--duration", "119.75")
    assert status == 0, err[-3000:]
    assert "TypeError" not in err and "Traceback" not in err
    assert f"{topic}: cw_msgs/msg/WindSample" in err      # the type of each topic is logged
    assert len(received) == expected > 100


def test_replay_of_a_plain_mcap_log_file(ros_workspace, tmp_path):
    log = RotatingMcapLog(tmp_path, 2**30, prefix="plain")
    for i in range(300):
        log.write("/wind/a", "cw_msgs/msg/WindSample", 1_700_000_000 * 10**9 + i * 10**8,
                  sample_fields(1_700_000_000 + i * 0.1, "a", 10.0))
    log.close()
    file, = log.files
    status, received, err = play_and_count(ros_workspace, file, "/wind/a", "--rate", "50")
    assert status == 0, err[-3000:]
    assert len(received) == 300


def test_replay_of_an_empty_mcap_file_is_a_clear_error(ros_workspace, tmp_path):
    file = tmp_path / "empty.mcap"
    file.write_bytes(b"")
    proc = replay(ros_workspace, file)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert "replay: error:" in err and str(file) in err and "empty" in err
    assert "Traceback" not in err


def test_replay_warns_for_a_topic_it_cannot_decode_and_plays_the_others(ros_workspace,
                                                                        tmp_path):
    file = tmp_path / "mixed.mcap"
    log = RotatingMcapLog(tmp_path / "parts", 2**30, prefix="m")
    for i in range(50):
        log.write("/wind/a", "cw_msgs/msg/WindSample", 1_700_000_000 * 10**9 + i * 10**8,
                  sample_fields(1_700_000_000 + i * 0.1, "a", 10.0))
    log.close()
    # the same messages plus a topic of a type no one here has built
    with open(file, "wb") as stream:
        writer = McapWriter(stream)
        writer.start(profile="ros2", library="test")
        known = writer.register_schema(*mcap_schema("cw_msgs/msg/WindSample")[:1], "ros2msg",
                                       mcap_schema("cw_msgs/msg/WindSample")[1])
        alien = writer.register_schema("alien_msgs/msg/Saucer", "ros2msg", b"float64 x\n")
        a = writer.register_channel("/wind/a", "cdr", known)
        b = writer.register_channel("/alien", "cdr", alien)
        for m in read_messages(log.files[0], deserialize=False):
            writer.add_message(a, m.log_time, m.message, m.log_time)
            writer.add_message(b, m.log_time + 1, b"\x00\x01\x00\x00" + bytes(8), m.log_time)
        writer.finish()
    status, received, err = play_and_count(ros_workspace, file, "/wind/a", "--rate", "50")
    assert status == 0, err[-3000:]
    assert "/alien: type alien_msgs/msg/Saucer cannot be decoded" in err
    assert len(received) == 50


def test_replay_plays_around_a_damaged_stretch_and_says_incomplete(ros_workspace, tmp_path):
    bag = tmp_path / "damaged"
    # 10 000 messages in one 1-MiB chunk, recorded with a history as deep as the bag (replay
    # offers the recorded depth) and played at 500 messages/s: at 5 000/s on a machine at load
    # 15 the listener lost 2 200-2 700 of them, with depth 100 or 10 000 alike.
    write_samples(bag, rate_hz=50, seconds=200, depth=10000)
    file = next(bag.glob("*.mcap"))
    data = bytearray(file.read_bytes())
    rng = random.Random(3)
    middle = len(data) // 2
    data[middle:middle + 4096] = bytes(rng.getrandbits(8) for _ in range(4096))
    file.write_bytes(bytes(data))
    trusted, lost = [], 0
    try:
        for m in read_messages(bag):
            trusted.append(m.log_time)
    except BagDamaged as exc:   # what the reader trusts, and how many were lost
        lost = exc.report.lost
    assert lost and len(trusted) + lost == 10000
    status, received, err = play_and_count(ros_workspace, bag, "/wind/a", "--rate", "10")
    assert status == 1 and "INCOMPLETE" in err and f"{lost} lost" in err, err[-3000:]
    assert len(received) == len(trusted)                # after the damage too
    assert max(s for _, s in received) == pytest.approx(max(trusted) * 1e-9, abs=1e-6)
