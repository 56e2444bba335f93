"""The audit log on a full or failing disk (issue 15, item 4).

A real tmpfs of 200 kB is the full disk (``mount -t tmpfs``; the tests that need it skip with
the reason where mounting is not allowed).  What counts as written is what the independent
readers find in the files afterwards, never the log's own counter.
"""

import os
import pathlib
import signal
import subprocess
import sys

import numpy as np
import pytest
from mcap.reader import make_reader

from cw_ros.bags.audit import STATISTICS_TOPIC, WARNING_TOPIC, AuditLog
from cw_ros.bags.reader import BagDamaged, read_messages
from cw_ros.bags.recover import recover
from cw_ros.commands import main as crosswind
from cw_ros.messages import as_received
from cw_ros.warning.chain import build_monitor, build_scheduler
from cw_ros.warning.site import load_site

from ros_helpers.chain import start, stop, write_params, write_site


@pytest.fixture
def tmpfs(tmp_path):
    """A 200 kB tmpfs (a disk that fills up), unmounted afterwards."""
    mount = tmp_path / "disk"
    mount.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=200k", "tmpfs", str(mount)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({proc.stderr.strip() or proc.returncode}); "
                    "the disk-full case needs one")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], capture_output=True)


def count_in(files):
    """Messages per topic that the reader trusts in ``files`` (damage tolerated)."""
    counts = {STATISTICS_TOPIC: 0, WARNING_TOPIC: 0}
    for file in files:
        try:
            for m in read_messages(file, deserialize=False):
                counts[m.topic] += 1
        except BagDamaged:
            pass
    return counts


def decisions(site, n):
    """``n`` (time, snapshot, decision) of the live chain's objects under a rising wind."""
    scheduler = build_scheduler(site)
    _, monitor = build_monitor(site)
    rng = np.random.default_rng(7)
    t, made = 1_800_000_000.0, 0
    while made < n:
        t += 0.5
        mean = 5.0 + 25.0 * made / n
        _, emitted = scheduler.add_sample("mast", t, mean * (1 + 0.1 * rng.standard_normal()),
                                          1.2, float("nan"), now=t)
        for anemometer, time, snap in emitted:
            received = as_received(snap, time)
            decision, _ = monitor.on_snapshot(anemometer, received, time)
            yield time, received, decision
            made += 1
            if made == n:
                return


def test_full_disk_every_lost_record_is_counted_and_the_files_read_back(tmpfs, tmp_path):
    site = load_site(write_site(tmp_path / "site.yaml"))
    log = AuditLog(tmpfs / "audit", 64 * 1024, site)
    attempted, failing_seen = 0, False
    for t, snap, decision in decisions(site, 3000):
        log.record(t, "mast", snap, decision)   # never raises on a full disk
        attempted += 2
        failing_seen |= log.failing
    log.close()                                 # nor here
    files = sorted((tmpfs / "audit").iterdir())
    counts = count_in(files)
    read = sum(counts.values())
    assert failing_seen and log.lost > 0, (log.lost, log.last_error)
    assert "No space left" in log.last_error or "ENOSPC" in log.last_error
    assert read == log.written and attempted - read == log.lost
    assert counts[STATISTICS_TOPIC] > 0 and counts[WARNING_TOPIC] > 0
    # a .part left by the failure reads (up to its last complete chunk) and recovers
    parts = [f for f in files if f.name.endswith(".mcap.part")]
    assert parts, files
    copy = tmp_path / parts[0].name
    copy.write_bytes(parts[0].read_bytes())
    in_part = sum(count_in([copy]).values())
    assert crosswind(["bags", "info", str(copy)]) in (0, 1)
    recovered = recover(copy)
    assert recovered.target == tmp_path / parts[0].name.removesuffix(".part")
    with open(recovered.target, "rb") as f:   # the independent reader reads it whole
        n = sum(1 for _ in make_reader(f).iter_messages())
    assert n == in_part == recovered.messages and not copy.exists()


def test_killed_writer_leaves_a_part_file_readable_to_its_last_flush(tmp_path, capsys):
    # a child writes records, reports how many were flushed, then is SIGKILLed
    script = (
        "import os, sys\n"
        "from cw_ros.bags.audit import AuditLog\n"
        "from cw_ros.warning.site import load_site\n"
        "sys.path.insert(0, sys.argv[3])\n"
        "from test_audit import decisions\n"
        "site = load_site(sys.argv[1]); log = AuditLog(sys.argv[2], 2**30, site)\n"
        "for t, s, d in decisions(site, 205):\n"
        "    log.record(t, 'mast', s, d)\n"
        "print(log.written, flush=True)\n"
        "os.kill(os.getpid(), 9)\n")
    site = write_site(tmp_path / "site.yaml")
    proc = subprocess.run([sys.executable, "-c", script, str(site), str(tmp_path / "audit"),
                           str(pathlib.Path(__file__).parent)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    flushed = int(proc.stdout.split()[-1])
    part, = (tmp_path / "audit").glob("*.mcap.part")
    # 205 records, 410 messages, a flush every 2 s = 0.4 records: nearly all were flushed
    assert 400 <= flushed < 410
    assert sum(count_in([part]).values()) == flushed
    assert crosswind(["bags", "info", str(part)]) == 1      # the unflushed tail: INCOMPLETE
    assert "INCOMPLETE" in capsys.readouterr().err
    assert crosswind(["bags", "recover", str(part)]) == 0
    final = part.with_name(part.name.removesuffix(".part"))
    assert crosswind(["bags", "info", str(final)]) == 0      # complete now
    assert sum(count_in([final]).values()) == flushed


@pytest.mark.ros
def test_node_on_a_full_disk_warns_in_diagnostics_and_stops_cleanly(tmpfs, tmp_path,
                                                                    ros_workspace):
    from test_nodes import Driver, storm
    from diagnostic_msgs.msg import DiagnosticStatus
    from ros_helpers.graph import RosPeer

    site = write_site(tmp_path / "site.yaml")
    params = write_params(tmp_path / "params.yaml", site,
                          warning__audit_log_dir=str(tmpfs / "audit"),
                          warning__audit_log_max_bytes=64 * 1024)
    proc = start("bringup", params, env=ros_workspace)
    try:
        with RosPeer("audit_driver") as peer:
            drv = Driver(peer)
            drv.connected(proc)
            t, u = storm(np.random.default_rng(4), minutes_up=60, minutes_peak=20)
            warned = []

            def losing():
                for d in drv.diagnostics:
                    for s in d.status:
                        values = {kv.key: kv.value for kv in s.values}
                        if s.name.startswith("wind_warning") and \
                                s.level >= DiagnosticStatus.WARN and \
                                int(values.get("audit_lost", "0")) > 0:
                            warned.append((s.message, values))
                return bool(warned)
            drv.play(1_800_000_000.0 + t, u, 1.2)
            assert peer.spin_until(losing, timeout=120), [
                (s.level, s.message) for d in drv.diagnostics[-3:] for s in d.status]
        assert "audit log losing records" in warned[0][0]
    finally:
        out, err = stop(proc)
    assert proc.returncode == 0, err[-3000:]
    assert "Traceback" not in err, err[-3000:]
    assert "audit log" in err   # the lost total is logged at shutdown


@pytest.mark.ros
def test_audit_log_dir_that_cannot_be_created_is_fatal(tmp_path, ros_workspace):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder\n")
    params = write_params(tmp_path / "params.yaml", write_site(tmp_path / "site.yaml"),
                          warning__audit_log_dir=str(blocker / "audit"))
    # --exit-on-error: by default a bad audit_log_dir leaves wind_warning unconfigured
    proc = start("bringup", params, "--exit-on-error", env=ros_workspace)
    try:
        out, err = proc.communicate(timeout=120)
    finally:
        stop(proc)
    assert proc.returncode == 2, (out, err)
    assert "[FATAL]" in err and "audit_log_dir" in err and str(blocker) in err, err
    assert "Traceback" not in err


def test_audit_files_are_written_whole_or_not_at_all(tmp_path):
    # os.write of a whole flush: a file on disk always ends after a complete chunk
    site = load_site(write_site(tmp_path / "site.yaml"))
    log = AuditLog(tmp_path / "audit", 2**30, site, flush_period=10.0)
    for t, snap, decision in decisions(site, 50):
        log.record(t, "mast", snap, decision)
    part, = (tmp_path / "audit").glob("*.part")
    assert os.path.getsize(part) > 0
    log.close()
    assert log.lost == 0 and log.written == 100 == sum(count_in(log.files).values())
