"""Ctrl-C and SIGTERM end the nodes cleanly while messages keep arriving, across processes.

Before ``cw_ros.nodes.common.stop_signals``, Python's SIGINT handler raised
``KeyboardInterrupt`` wherever the main thread was; inside rclpy's ``take_message`` pybind11
turned it into ``RuntimeError: Unable to convert call argument '0'``, and ``bringup`` ended as a
FATAL error with status 1 in 11 of 12 Ctrl-Cs under a flood of samples.  On SIGTERM (what
``ros2 launch`` sends after SIGINT) rclpy's handler shut the context down under ``replay``,
which died with a traceback at its next publish.
"""

import os
import signal
import subprocess
import sys
import time

import pytest

from ros_helpers.chain import ROOT, start, stop, write_params, write_site
from ros_helpers.graph import RosPeer

pytestmark = pytest.mark.ros

#: A sensor that publishes ``rate`` samples per second of the wall clock on the anemometer
#: topic, in bursts of ten, for ``seconds`` (argv: seconds, rate).  1000/s is the live chain's
#: benchmark load (bench/bench_nodes.py), within what it keeps up with, so the heartbeat keeps
#: going and the signal lands while samples are being taken.
FLOOD = (
    "import sys, time, rclpy\nfrom cw_msgs.msg import WindSample\n"
    "from rclpy.qos import QoSProfile, ReliabilityPolicy\nrclpy.init()\n"
    "node = rclpy.create_node('busy_sensor')\n"
    "pub = node.create_publisher(WindSample, '/t/wind',\n"
    "    QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))\n"
    "msg = WindSample(); msg.header.frame_id = 'mast'; msg.speed = 12.0\n"
    "seconds, rate = float(sys.argv[1]), float(sys.argv[2]); start = time.time(); sent = 0\n"
    "while time.time() - start < seconds:\n"
    "    while sent < (time.time() - start) * rate:\n"
    "        t = time.time(); msg.header.stamp.sec = int(t)\n"
    "        msg.header.stamp.nanosec = int((t % 1) * 1e9); pub.publish(msg); sent += 1\n"
    "    time.sleep(10 / rate)\n")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_in_the_middle_of_a_callback_lets_it_finish_and_ends_with_status_0(
        ros_workspace, sig):
    """The mechanism, in this process: a timer callback signals its own process halfway and
    then goes on.  Python's handler used to raise KeyboardInterrupt inside it (the second half
    never ran); now the callback finishes, no other callback starts, and ``spin_nodes``
    returns 0 with the node destroyed and the previous handlers back."""
    import rclpy.node

    from cw_ros.nodes.common import spin_nodes
    events = []

    class Signalling(rclpy.node.Node):
        def __init__(self):
            super().__init__("signalling")
            self.create_timer(0.05, self.tick)

        def tick(self):
            events.append("started")
            os.kill(os.getpid(), sig)
            total = 0
            for k in range(200_000):      # bytecode boundaries where Python runs handlers
                total += k
            events.append("finished")

        def destroy_node(self):
            events.append("destroyed")
            super().destroy_node()

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    status = spin_nodes([Signalling], args=["signalling"])
    assert status == 0
    assert events == ["started", "finished", "destroyed"]
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


@pytest.mark.parametrize("sim_time, sig", [
    (False, signal.SIGINT),      # EventsExecutor
    (True, signal.SIGTERM)])     # SingleThreadedExecutor
def test_bringup_taking_a_stream_of_samples_stops_cleanly_on_a_signal(
        tmp_path, ros_workspace, sim_time, sig):
    """Across processes, while a sensor publishes 1000 samples/s: status 0, no FATAL."""
    from test_nodes import Driver
    site = write_site(tmp_path / "site.yaml")
    params = write_params(tmp_path / "params.yaml", site, sim_time=sim_time)
    busy = subprocess.Popen([sys.executable, "-c", FLOOD, "120", "1000"], env=ros_workspace)
    try:
        with RosPeer("shutdown_watch") as peer:
            drv = Driver(peer)
            proc = start("bringup", params, env=ros_workspace)
            try:
                drv.connected(proc)
                time.sleep(1.5)                    # the stream is being taken
                proc.send_signal(sig)
                out, err = proc.communicate(timeout=20)
            finally:
                stop(proc)
    finally:
        busy.kill()
        busy.wait()
    assert proc.returncode == 0 and "FATAL" not in err, err[-3000:]


def test_replay_stops_on_sigterm_and_reports_what_it_played(tmp_path, ros_workspace):
    """A replay told to stop by SIGTERM stops at the next message, flushes and exits 0."""
    replay = start("replay", ROOT / "data" / "demo_storm", "--rate", "5", env=ros_workspace)
    try:
        with RosPeer("replay_watch") as peer:
            assert peer.spin_until(lambda: replay.poll() is not None
                                   or peer.node.count_publishers("/clock") > 0, 30)
            peer.spin_for(2.0)
        replay.send_signal(signal.SIGTERM)
        out, err = replay.communicate(timeout=20)
    finally:
        stop(replay)
    assert replay.returncode == 0, err[-3000:]
    assert "done:" in err and "Traceback" not in err, err[-3000:]
