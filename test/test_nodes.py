"""The live chain across processes: wind_stats + wind_warning (bringup) in one process, the
anemometer and the sign controller in this one, real rclpy over Fast DDS on loopback, time
driven by /clock (use_sim_time) so a storm of an hour runs in seconds."""

import math

import numpy as np
import pytest

from cw_ros.surfaces import load_surface

from ros_helpers.chain import ROOT, start, stop, write_params, write_site
from ros_helpers.graph import RosPeer

pytestmark = pytest.mark.ros

CLASSES = ["car", "van", "bus", "truck", "car_trailer", "car_light_trailer"]
T0 = 1_800_000_000.0  # sim time of the first sample


class Driver:
    """Plays anemometer samples and /clock into the graph; records what the chain publishes."""

    def __init__(self, peer, topic="/t/wind"):
        from cw_msgs.msg import WindSample, WindStatistics, WindWarning
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock
        self.peer, self.WindSample, self.Clock = peer, WindSample, Clock
        node = peer.node
        reliable = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
        self.clock = node.create_publisher(Clock, "/clock", 10)
        self.samples = node.create_publisher(WindSample, topic, reliable)
        self.warnings, self.statistics, self.diagnostics = [], [], []
        node.create_subscription(WindWarning, "wind_warning", self.warnings.append, reliable)
        node.create_subscription(WindStatistics, "wind_statistics", self.statistics.append,
                                 reliable)
        node.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, 100)

    def connected(self, proc, timeout=30):
        ok = self.peer.spin_until(
            lambda: proc.poll() is not None or (
                self.samples.get_subscription_count() > 0
                and self.peer.node.count_publishers("wind_warning") > 0), timeout)
        assert proc.poll() is None, stop(proc)[1][-3000:]
        assert ok, "the chain did not come up"
        self.peer.spin_for(0.5)

    def tick(self, t):
        msg = self.Clock()
        msg.clock.sec, msg.clock.nanosec = int(t), int(round((t % 1) * 1e9)) % 1_000_000_000
        self.clock.publish(msg)

    def sample(self, t, speed, direction=math.nan, gust=math.nan, stamp=None, clock=True,
               frame_id="mast"):
        if clock:
            self.tick(t)
        msg = self.WindSample()
        s = t if stamp is None else stamp
        msg.header.stamp.sec = int(math.floor(s)) if math.isfinite(s) else 0
        msg.header.stamp.nanosec = int(round((s - math.floor(s)) * 1e9)) % 1_000_000_000 \
            if math.isfinite(s) else 0
        msg.header.frame_id = frame_id
        msg.speed, msg.direction, msg.gust = float(speed), float(direction), float(gust)
        self.samples.publish(msg)

    def play(self, times, speeds, direction, rate=400.0, lag=7.0, timeout=120.0, period=5.0):
        """Publish samples (and the clock with them) in lockstep with the chain.

        Simulated time runs far faster than wall time here, so a chain that falls behind on a
        busy machine would see the clock run ahead of the samples it has not yet processed and
        call the anemometer STALE.  The driver therefore never lets the clock lead what the
        chain has published by more than ``lag`` s of simulated time: before each sample it
        waits (up to ``timeout`` s of wall time) until a ``WindStatistics`` stamped within
        ``lag`` of the previous sample has arrived.  ``lag`` must exceed the statistics period
        plus one sample interval (5 s + 1 s here: statistics only appear at period
        boundaries) and stay below the stale limit (10 s).  The outcome then depends on the
        data, not on the machine's speed; ``rate`` only bounds how fast samples are offered.
        """
        import time
        start = time.monotonic()
        previous, first = None, times[0]
        for i, (t, u) in enumerate(zip(times, speeds)):
            # statistics exist only from the first period boundary after the first sample on
            if previous is not None and previous - lag >= first + period and not (
                    self.statistics and _stamp(self.statistics[-1]) >= previous - lag):
                caught_up = self.peer.spin_until(
                    lambda p=previous: self.statistics
                    and _stamp(self.statistics[-1]) >= p - lag, timeout)
                assert caught_up, f"the chain did not process the samples up to {previous}"
            self.sample(t, u, direction)
            previous = t
            if i % 20 == 19:
                self.peer.spin_once_nowait()
            while time.monotonic() < start + (i + 1) / rate:
                pass

    def levels(self):
        """(time, {class: level}, fail_safe) of every warning received, in order."""
        out = []
        for w in self.warnings:
            t = w.header.stamp.sec + w.header.stamp.nanosec * 1e-9
            out.append((t, {v.vehicle_class: v.level for v in w.vehicles}, w.fail_safe))
        return out


def _stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


@pytest.fixture
def chain(tmp_path, ros_workspace):
    def launch(**site_options):
        site = write_site(tmp_path / "site.yaml", **site_options)
        params = write_params(tmp_path / "params.yaml", site)
        proc = start("bringup", params, env=ros_workspace)
        launched.append(proc)
        return proc
    launched = []
    yield launch
    for proc in launched:
        stop(proc)


def storm(rng, minutes_up=40, minutes_peak=10, peak=30.0, base=8.0, rate=1.0, minutes_calm=0):
    """Mean wind at base for ``minutes_calm``, ramping from base to peak, holding; noisy
    samples (the caller drops it to calm)."""
    t_calm, t_up, t_peak = minutes_calm * 60, minutes_up * 60, minutes_peak * 60
    t = np.arange(0, t_calm + t_up + t_peak, 1.0 / rate)
    ramp = np.clip((t - t_calm) / t_up, 0.0, 1.0)
    u0 = base + (peak - base) * ramp
    return t, np.maximum(u0 * (1 + 0.12 * rng.standard_normal(t.size)), 0.0)


def test_storm_raises_classes_in_order_and_lowers_only_after_hold_time(chain):
    hold = 300.0
    # sim time runs ~400x faster than wall time here, so the 10-s default stale limit would be
    # 25 ms of wall time (executor latency); this test is about levels, the next about staleness
    proc = chain(hold_time=hold, stale_after=60.0)
    with RosPeer("storm_driver") as peer:
        drv = Driver(peer)
        drv.connected(proc)
        rng = np.random.default_rng(5)
        direction = math.radians(90.0)  # from the east across a north-bound road: alpha_w = 0
        # a calm quarter hour first: the start-up fail-safe lifts (ten minutes of good data)
        # while every class is still at NONE, so that each one's rise is seen (the van of the
        # shipped surfaces is advised near 12.7 m/s at 10 m, reached 8.5 min into the ramp)
        t, u = storm(rng, minutes_calm=15)
        drv.play(T0 + t, u, direction)
        t_drop = T0 + t[-1] + 1
        calm = np.arange(0, 1500.0) + t_drop
        drv.play(calm, np.maximum(3.0 + 0.3 * rng.standard_normal(calm.size), 0), direction)
        peer.spin_until(lambda: drv.warnings and drv.levels()[-1][0] >= calm[-1] - 5, 90)
    assert proc.poll() is None, "the chain died"
    history = drv.levels()
    assert history, "no warning received"
    # onset: the first rise from NONE once the start-up fail-safe is over
    onset, calm_seen = {}, set()
    for time, levels, fail_safe in history:
        for name, level in levels.items():
            if not fail_safe and level == 0:
                calm_seen.add(name)
            elif level >= 1 and name in calm_seen and name not in onset and not fail_safe:
                onset[name] = time
    fail_safe_later = [t - T0 for t, _, fs in history if fs and t - T0 > 1500]
    reasons = [w.vehicles[0].reason for w in drv.warnings
               if w.fail_safe and w.header.stamp.sec - T0 > 1500][:1]
    assert not fail_safe_later, (f"fail-safe at {fail_safe_later[:5]} s", reasons)
    # the order implied by the shipped surfaces at the advisory threshold (alpha_w = 0, dry,
    # upper bound), each class's critical u0 brought from its reference height to the 10-m
    # anemometer by the log law (z0 0.05 m)
    surfaces = {n: load_surface(ROOT / "config/surfaces" / f"{n}.npz") for n in CLASSES}
    critical = {}
    for n in CLASSES:
        u_ref = float(surfaces[n].critical_wind_speed(5e-3, 80 / 3.6, 0.0, "dry", upper=True))
        z_ref = surfaces[n].metadata["reference_height"]
        critical[n] = u_ref * math.log(10.0 / 0.05) / math.log(z_ref / 0.05)
    # Every class rises in this storm: the four whose critical 10-m mean (above, no turbulence
    # adjustment) lies below the 30 m/s peak, and car and bus too, because the measured
    # turbulence intensity of the noisy samples raises u0 (RiskPolicy, peak-factor match).
    # With the driver in lockstep the run is deterministic, so all six must be there.
    assert set(onset) == set(CLASSES), (onset, critical)
    critical = {n: critical[n] for n in onset}
    by_onset = sorted(onset, key=onset.get)
    by_surface = sorted(onset, key=critical.get)
    assert by_onset == by_surface, (onset, critical)
    # the passenger car is far less sensitive than vans, trucks and cars with trailers
    # (dissertation section 7.4.2, figs. 7.8-7.9); the bus is left out of that comparison:
    # the quasi-static bus surface ranks it below the car (test_surface_build's strict xfail)
    assert all(onset["car"] > onset[n] for n in onset if n not in ("car", "bus")), onset
    # a level never falls within the hold time of its last rise (a fall needs the raw level
    # below it for hold_time, and the raw level was at or above it when it rose)
    for name in CLASSES:
        last_rise, previous = None, 0
        for time, levels, fail_safe in history:
            level = levels[name]
            if level > previous:
                last_rise = time
            elif level < previous and not fail_safe:
                assert time - last_rise >= hold - 1e-6, (name, time - T0, last_rise - T0)
            previous = level
    final_time, final, fail_safe = history[-1]
    assert not fail_safe
    assert all(level == 0 for level in final.values()), (final_time - t_drop, final)
    # and the storm's levels were lifted only after the wind dropped and the hold passed
    peak_level = {n: max(lv[n] for _, lv, _ in history) for n in CLASSES}
    lowered = min(time for time, levels, _ in history if time > t_drop
                  and all(levels[n] < peak_level[n] for n in onset))
    assert lowered >= t_drop + hold


def test_stale_input_sets_fail_safe_and_the_chain_keeps_running(chain):
    proc = chain(stale_after=10.0, extra={"fail_safe_recovery": 0.0})
    with RosPeer("stale_driver") as peer:
        drv = Driver(peer)
        drv.connected(proc)
        times = T0 + np.arange(0, 400.0)  # a half-full window: statistics no longer DEGRADED
        drv.play(times, np.full(times.size, 6.0), math.radians(90.0))
        peer.spin_until(lambda: drv.warnings and not drv.warnings[-1].fail_safe
                        and drv.levels()[-1][0] >= times[-1] - 6, 20)
        assert not drv.warnings[-1].fail_safe
        for k in range(1, 31):  # the sensor falls silent; time goes on
            drv.tick(times[-1] + k)
            peer.spin_for(0.02)
        peer.spin_until(lambda: drv.warnings[-1].fail_safe, 10)
        assert drv.warnings[-1].fail_safe
        assert drv.warnings[-1].level >= 2  # fail_safe_level: restricted
        assert all(v.level >= 2 for v in drv.warnings[-1].vehicles)
        assert "FAIL-SAFE" in drv.warnings[-1].vehicles[0].reason
    assert proc.poll() is None


def test_bad_samples_are_rejected_counted_and_diagnosed(chain):
    proc = chain()
    with RosPeer("bad_driver") as peer:
        drv = Driver(peer)
        drv.connected(proc)
        t = T0
        for k in range(30):
            t = T0 + k
            drv.sample(t, 7.0, 1.0)
            peer.spin_for(0.01)
        bad = [
            dict(speed=math.nan), dict(speed=math.inf), dict(speed=-1.0),
            dict(speed=5.0, direction=7.0), dict(speed=5.0, direction=-0.5),
            dict(speed=5.0, gust=-3.0), dict(speed=5.0, stamp=t + 3600.0),
            dict(speed=5.0, stamp=t), dict(speed=5.0, stamp=t - 10.0),
            # issue 15 item 5: another, no, an unknown or a huge sensor id on mast's topic
            dict(speed=40.0, frame_id=""), dict(speed=40.0, frame_id="unknown"),
            dict(speed=40.0, frame_id="x" * 10_000), dict(speed=40.0, frame_id="mast2"),
        ]
        for k, fields in enumerate(bad):
            drv.tick(t + 0.1 * (k + 1))
            drv.sample(t + 0.1 * (k + 1), clock=False, **fields)
            peer.spin_for(0.05)
        for k in range(1, 20):  # good samples again
            drv.sample(t + k + 1, 7.0, 1.0)
            peer.spin_for(0.01)
        peer.spin_until(lambda: drv.statistics and drv.statistics[-1].rejected_count
                        >= len(bad), 10)
        peer.spin_for(1.5)
    assert proc.poll() is None, "a bad sample killed the chain"
    last = drv.statistics[-1]
    assert last.rejected_count == len(bad)
    assert math.isfinite(last.mean_speed) and abs(last.mean_speed - 7.0) < 1e-3
    statuses = [s for d in drv.diagnostics for s in d.status if s.name == "wind_stats: mast"]
    assert statuses
    values = {kv.key: kv.value for kv in statuses[-1].values}
    assert values["rejected"] == str(len(bad))
    counts = {k[len("rejected_"):]: int(v) for k, v in values.items()
              if k.startswith("rejected_") and v.isdigit()}
    assert counts["speed_invalid"] == 2 and counts["speed_negative"] == 1
    assert counts["direction_out_of_range"] == 2 and counts["gust_invalid"] == 1
    assert counts["stamp_future"] == 1 and counts["stamp_duplicate"] == 1
    assert counts["stamp_out_of_order"] == 1
    assert counts["frame_id_mismatch"] == 4           # shown at once in the diagnostics


@pytest.mark.parametrize("override, expect", [
    ("wind_stats:gust_window:=fast", "parameter gust_window: expected a float"),
    ("wind_stats:window:=5.0", "parameter window: expected a float in [10.0, 86400.0]"),
    ("wind_warning:heartbeat_period:=true", "parameter heartbeat_period"),
])
def test_a_parameter_of_the_wrong_type_or_range_stops_the_node(tmp_path, ros_workspace,
                                                               override, expect):
    params = write_params(tmp_path / "params.yaml", write_site(tmp_path / "site.yaml"))
    # exit_on_error: by default a bad parameter leaves the node unconfigured (test_lifecycle.py)
    proc = start("bringup", params, "--ros-args", "-p", override, "-p", "exit_on_error:=true",
                 env=ros_workspace)
    try:
        out, err = proc.communicate(timeout=60)
    finally:
        stop(proc)  # never leave a chain running when the node did not stop by itself
    assert proc.returncode == 2, (out, err)
    assert "[FATAL]" in err and expect in err, err


def test_road_condition_changes_at_run_time_and_a_bad_one_is_refused(chain):
    from std_msgs.msg import String
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    proc = chain()
    with RosPeer("condition_driver") as peer:
        drv = Driver(peer)
        condition = peer.node.create_publisher(String, "road_condition", QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        drv.connected(proc)
        times = T0 + np.arange(0, 60.0)
        drv.play(times, np.full(times.size, 12.0), math.radians(90.0))
        peer.spin_until(lambda: drv.warnings and drv.levels()[-1][0] >= times[-1] - 6, 20)
        assert ", dry;" in drv.warnings[-1].vehicles[0].reason
        condition.publish(String(data="snowy"))          # not a condition of this site
        peer.spin_for(0.5)
        condition.publish(String(data="wet"))
        peer.spin_for(0.5)
        later = T0 + np.arange(60.0, 80.0)
        drv.play(later, np.full(later.size, 12.0), math.radians(90.0))
        peer.spin_until(lambda: ", wet;" in drv.warnings[-1].vehicles[0].reason, 20)
        assert ", wet;" in drv.warnings[-1].vehicles[0].reason
        peer.spin_until(lambda: any(
            kv.key == "last_rejection" and "snowy" in kv.value
            for d in drv.diagnostics for s in d.status if s.name.startswith("wind_warning")
            for kv in s.values), 10)
    statuses = [s for d in drv.diagnostics for s in d.status if s.name.startswith("wind_warning")]
    values = {kv.key: kv.value for kv in statuses[-1].values}
    assert values["road_condition"] == "wet" and "snowy" in values["last_rejection"]
    assert proc.poll() is None


@pytest.mark.parametrize("problem", ["site_key", "site_yaml", "surface_corrupt", "alias_bomb"])
def test_bad_site_or_surface_file_stops_the_node_at_start_up(tmp_path, ros_workspace, problem):
    site = write_site(tmp_path / "site.yaml")
    text = site.read_text()
    if problem == "alias_bomb":   # issue 15 item 3: refused at once, not 3.5 GB and MemoryError
        from test_site import alias_bomb
        site.write_text(text + "description:\n" + alias_bomb())
        expect = "alias *l0 refused"
    elif problem == "site_key":
        site.write_text(text.replace("hold_time:", "hold_tme:"))
        expect = "hold_tme"
    elif problem == "site_yaml":
        site.write_text(text + "\n  : : [unbalanced\n")
        expect = "not valid YAML"
    else:
        surfaces = tmp_path / "surfaces"
        surfaces.mkdir()
        for n in CLASSES:
            (surfaces / f"{n}.npz").write_bytes((ROOT / f"config/surfaces/{n}.npz").read_bytes())
        data = (surfaces / "truck.npz").read_bytes()
        (surfaces / "truck.npz").write_bytes(data[: len(data) // 2])
        site = write_site(tmp_path / "site.yaml", surfaces=surfaces)
        expect = "truck.npz"
    params = write_params(tmp_path / "params.yaml", site)
    # --exit-on-error: by default a bad file leaves the node unconfigured (test_lifecycle.py)
    proc = start("bringup", params, "--exit-on-error", env=ros_workspace)
    try:
        out, err = proc.communicate(timeout=60)
    finally:
        stop(proc)
    assert proc.returncode == 2, (out, err)
    assert "[FATAL]" in err and expect in err, err


def test_an_unexpected_error_in_a_constructor_is_reported_and_shuts_down_cleanly(
        tmp_path, ros_workspace, monkeypatch, capsys):
    """Issue 15 item 3: an exception the constructor does not expect used to end in an unrelated
    ``AttributeError: ... no attribute 'audit'`` from ``destroy_node`` (rclpy destroys every
    node of the context, the half-built one included).  Now the real error is reported."""
    import cw_ros.nodes.wind_warning as wind_warning

    def broken(*args, **kwargs):
        raise RuntimeError("a bug in the engine")
    monkeypatch.setattr(wind_warning, "build_monitor", broken)
    site = write_site(tmp_path / "site.yaml")
    status = wind_warning.main(["wind_warning", "--ros-args", "-p", f"site_file:={site}"])
    err = capsys.readouterr().err
    assert status == 1
    assert "[FATAL] unexpected error while starting: RuntimeError: a bug in the engine" in err
    assert "AttributeError" not in err


def test_a_missing_surface_file_is_logged_at_start_up_and_the_class_is_fail_safe(
        tmp_path, ros_workspace):
    """Issue 15 item 8: the class is fail-safe (right) but the operator is told why at once."""
    surfaces = tmp_path / "surfaces"
    surfaces.mkdir()
    for n in CLASSES:
        if n != "bus":
            (surfaces / f"{n}.npz").write_bytes((ROOT / f"config/surfaces/{n}.npz").read_bytes())
    site = write_site(tmp_path / "site.yaml", surfaces=surfaces)
    proc = start("wind_warning", "--ros-args", "-p", f"site_file:={site}", env=ros_workspace)
    with RosPeer("missing_surface_watch") as peer:
        from cw_msgs.msg import WindWarning
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        got = []
        peer.node.create_subscription(WindWarning, "wind_warning", got.append, QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        peer.spin_until(lambda: got or proc.poll() is not None, 60)
    out, err = stop(proc)
    assert got, err[-2000:]
    bus = next(v for v in got[-1].vehicles if v.vehicle_class == "bus")
    assert bus.level >= 2 and "FAIL-SAFE" in bus.reason
    assert f"class bus: surface file {surfaces / 'bus.npz'} not found" in err + out


def test_samples_that_never_arrive_show_in_the_diagnostics(chain):
    """Issue 15 item 8: samples lost on the way (a burst that overflows the sensor queue,
    transport, the sensor) did not show.  Gaps in a sensor's stamps beyond its typical
    interval are counted as missing samples, with the sensor's diagnostics at WARN: here a
    20-Hz stream from which the test withholds two runs of 50 and 137 samples."""
    proc = chain(stale_after=3600.0)
    withheld = set(range(300, 350)) | set(range(500, 637))
    with RosPeer("gap_driver") as peer:
        drv = Driver(peer)
        drv.connected(proc)
        sent = 0
        for k in range(800):
            if k in withheld:
                continue
            drv.sample(T0 + 0.05 * k, 8.0, 1.0)
            sent += 1
            peer.spin_for(0.002)

        def values():
            for d in reversed(drv.diagnostics):
                for st in d.status:
                    if st.name == "wind_stats: mast":
                        return {kv.key: kv.value for kv in st.values}
            return {}
        for k in range(1, 6):   # diagnostics run on the (simulated) clock: move it on
            drv.tick(T0 + 40.0 + k)
            peer.spin_for(0.3)
        peer.spin_until(lambda: values().get("accepted_samples") == str(sent), 30)
        got = values()
        from diagnostic_msgs.msg import DiagnosticStatus
        warned = [st.message for d in drv.diagnostics for st in d.status
                  if st.name == "wind_stats: mast" and st.level == DiagnosticStatus.WARN]
    assert got["accepted_samples"] == str(sent)
    assert got["missing_samples"] == str(len(withheld)), got
    assert any("samples missing" in m for m in warned), warned
    assert float(got["expected_rate_hz"]) == pytest.approx(20.0, rel=0.1)
    assert got["lost_in_transport"] == "0" and got["wrong_type_publishers"] == "0"


def test_a_publisher_of_another_type_on_an_anemometer_topic_shows_in_the_diagnostics(
        chain, ros_workspace):
    """Issue 15 item 6: a wrong message type on an anemometer topic was silent in wind_stats."""
    import subprocess
    import sys

    from diagnostic_msgs.msg import DiagnosticStatus
    proc = chain()
    alien = subprocess.Popen([sys.executable, "-c", (
        "import time, rclpy\nfrom std_msgs.msg import String\nrclpy.init()\n"
        "node = rclpy.create_node('miswired_sensor')\n"
        "pub = node.create_publisher(String, '/t/wind', 10)\n"
        "end = time.time() + 60\nwhile time.time() < end:\n"
        "    pub.publish(String(data='not a sample'))\n"
        "    rclpy.spin_once(node, timeout_sec=0.1)\n")], env=ros_workspace)
    try:
        with RosPeer("type_watch") as peer:
            drv = Driver(peer)
            drv.connected(proc)

            def warned():
                return [st for d in drv.diagnostics for st in d.status
                        if st.name == "wind_stats: mast" and st.level != DiagnosticStatus.OK
                        and {kv.key: kv.value for kv in st.values}.get(
                            "wrong_type_publishers") == "1"]
            for k in range(120):      # the diagnostics run on the simulated clock
                drv.tick(T0 + k)
                if peer.spin_until(warned, 0.25):
                    break
            found = warned()
    finally:
        alien.kill()
        alien.wait()
    out, err = stop(proc)
    assert found, "no diagnostics with wrong_type_publishers = 1"
    # no sample ever arrives, so the sensor is also stale: the message says why
    assert found[-1].message == "stale; another message type on the topic"
    assert "has 1 publisher(s) of std_msgs/msg/String" in err + out
