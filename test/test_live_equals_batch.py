"""The shipped storm through the live nodes (replay -> bringup, three processes, sim time)
makes exactly the decisions that `crosswind bags analyze` makes on the same bag."""

import pathlib

import pytest
from mcap_ros2.reader import read_ros2_messages

from cw_ros.batch.analyze import analyze

from ros_helpers.chain import ROOT, start, stop

pytestmark = [pytest.mark.ros, pytest.mark.slow]

STORM = ROOT / "data" / "demo_storm"
SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"
RATE = 100  # the two-hour storm in 72 s


def audit_decisions(folder):
    """(time, {class: (level, fail_safe)}) of every decision the live node logged."""
    out = []
    for path in sorted(pathlib.Path(folder).glob("*.mcap")):
        for m in read_ros2_messages(str(path), topics=["/audit/warning"]):
            w = m.ros_msg
            t = w.header.stamp.sec + w.header.stamp.nanosec * 1e-9
            out.append((t, {v.vehicle_class: (v.level, w.fail_safe) for v in w.vehicles}))
    return out


def changes(decisions):
    """Per class, the (time, level, fail_safe) at which it changed."""
    last, out = {}, {}
    for t, state in decisions:
        for name, value in state.items():
            if last.get(name) != value:
                out.setdefault(name, []).append((round(t, 6), *value))
                last[name] = value
    return out


def test_replayed_storm_gives_the_batch_decisions(tmp_path, ros_workspace):
    batch = analyze(STORM, SITE, out=tmp_path / "batch", plot=False)
    assert not batch.error
    audit = tmp_path / "audit"
    chain = start("bringup", ROOT / "config" / "bringup.yaml", "--ros-args", "-p",
                  "use_sim_time:=true", "-p", f"wind_warning:audit_log_dir:={audit}",
                  env=ros_workspace)
    # (the lockstep timeout only guards against a dead chain: with the default 10 s a chain
    # slowed by a load of 12-15 fell behind and the clock led it by 16-24 s)
    # lockstep: the replay never lets the clock lead the chain's statistics by more than 2 s
    # of storm time, so a busy machine cannot produce a false STALE (at rate 100 the 10-s
    # stale limit was 100 ms of wall time); rate 100 stays the upper bound of the pace
    replay = start("replay", STORM, "--rate", RATE, "--wait-for-subscribers", "30",
                   "--lockstep", "/wind_statistics", "--lockstep-timeout", "300",
                   env=ros_workspace)
    try:
        replay.wait(timeout=7200 / RATE + 600)
    finally:
        _, replay_err = stop(replay)
        _, chain_err = stop(chain)
    assert replay.returncode == 0, replay_err[-2000:]
    live = audit_decisions(audit)
    assert live, chain_err[-3000:]
    # batch: the same decisions, from the analysis bag written by analyze
    batch_decisions = []
    for m in read_ros2_messages(str(next((tmp_path / "batch/analysis").glob("*.mcap"))),
                                topics=["/wind_warning"]):
        w = m.ros_msg
        t = w.header.stamp.sec + w.header.stamp.nanosec * 1e-9
        batch_decisions.append((t, {v.vehicle_class: (v.level, w.fail_safe)
                                    for v in w.vehicles}))
    live_changes, batch_changes = changes(live), changes(batch_decisions)
    for name in batch.classes:
        live_levels = [lv for _, lv, _ in live_changes[name]]
        batch_levels = [lv for _, lv, _ in batch_changes[name]]
        # level_sequences starts from NONE, the state before the first decision
        assert _dedupe([0] + live_levels) == batch.level_sequences("risk")[name], name
        assert _dedupe(live_levels) == _dedupe(batch_levels), name
    assert live_changes == batch_changes


def _dedupe(levels):
    out = []
    for x in levels:
        if not out or out[-1] != x:
            out.append(x)
    return out
