"""The cross-process tests with both cores kept busy by other processes (issue 11 item 5).

Tests whose outcome depended on the machine's speed failed CI at random: a false STALE when
the chain fell behind an accelerated clock, a wall-clock spacing bound in the replay test.
They now drive simulated time in lockstep with what the chain has processed and assert only
order, counts and durations, so they must pass on a machine whose cores are all taken.  This
test shows it: it keeps every core busy with a spinning process (killed at the end) and runs
the most exposed of them in a child pytest.
"""

import os
import subprocess
import sys

import pytest

from ros_helpers.chain import ROOT

pytestmark = [pytest.mark.ros, pytest.mark.slow]

EXPOSED = [
    "test/test_nodes.py::test_storm_raises_classes_in_order_and_lowers_only_after_hold_time",
    "test/test_nodes.py::test_stale_input_sets_fail_safe_and_the_chain_keeps_running",
    "test/test_replay.py::test_rate_10_plays_every_message_in_order_and_never_faster_than_recorded",
    # two anemometers: the clock must wait for the slower one's statistics (per anemometer)
    "test/test_replay_lockstep.py::test_the_clock_waits_for_the_lagging_anemometer_not_the_fastest",
    "test/test_sections_nodes.py::test_one_sensor_lost_is_covered_and_flagged_both_lost_is_fail_safe",
]


def test_the_exposed_cross_process_tests_pass_with_every_core_busy(ros_workspace):
    spinners = [subprocess.Popen([sys.executable, "-c", "import time\nend = time.time() + 900\n"
                                  "while time.time() < end:\n    pass\n"])
                for _ in range(os.cpu_count() or 2)]
    try:
        env = dict(ros_workspace)
        env.pop("ROS_DOMAIN_ID", None)   # the child claims its own domain
        child = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                                *EXPOSED], cwd=ROOT, env=env, capture_output=True, text=True,
                               timeout=900)
    finally:
        for p in spinners:
            p.kill()
            p.wait()
    assert child.returncode == 0, child.stdout[-4000:] + child.stderr[-2000:]
    assert f"{len(EXPOSED)} passed" in child.stdout
