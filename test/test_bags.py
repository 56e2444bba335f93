"""Bags without a ROS graph: synthesis, the writers read back by independent readers
(mcap-ros2-support field by field, rosbags' AnyReader with type hashes), the batch analysis,
damaged input, the audit log, and a real measured storm."""

import csv
import datetime
import math
import pathlib

import numpy as np
import pytest
from mcap_ros2.reader import read_ros2_messages
from rosbags.highlevel import AnyReader

from cw_ros.batch.analyze import analyze, format_timeline
from cw_ros.bags.audit import AuditLog
from cw_ros.messages import sample_fields
from cw_ros.batch.csv_import import find_dataset, read_csv_record
from cw_ros.bags.reader import BagError, read_messages
from cw_ros.bags.synth import Anemometer, Faults, StormScenario, synthesize, write_bag
from cw_ros.bags.types import typestore
from cw_ros.bags.writer import BagWriter
from cw_ros.warning.site import load_site
from cw_ros.wind.storm import fixed_site_history

from ros_helpers.chain import write_site

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHORT = StormScenario(anemometers=(Anemometer("mast", "/t/wind"),), duration=1800.0,
                      sample_rate=2.0, closest_approach=40e3, seed=11)


@pytest.fixture(scope="module")
def short_storm(tmp_path_factory):
    path = tmp_path_factory.mktemp("storm") / "storm"
    records = synthesize(SHORT)
    write_bag(path, records, {"mast": "/t/wind"})
    return path, records


def test_synthesis_is_deterministic_for_a_seed_and_follows_the_storm_mean():
    a, b = synthesize(SHORT), synthesize(SHORT)
    c = synthesize(StormScenario(**{**SHORT.__dict__, "seed": 12}))
    for x, y in zip(a["mast"], b["mast"]):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a["mast"][1], c["mast"][1])
    t, speed, direction, gust = a["mast"]
    assert np.all(np.isnan(gust)) and np.all((direction >= 0) & (direction < 2 * np.pi))
    # 10-min block means follow the storm model's mean (eq. 6.1-6.6) within turbulence noise:
    # sigma_u ~ 0.19 u0 at 10 m over z0 = 0.05 (eq. 2.76); a 600-s mean of turbulence with an
    # integral time of a few s scatters by ~0.1 sigma_u
    rel = t - t[0]
    u0, _ = fixed_site_history(rel, (0.0, 0.0), (-SHORT.translation_speed * 900.0, 40e3),
                               (SHORT.translation_speed, 0.0), z=10.0, z0=0.05)
    for k in range(3):
        block = (rel >= 600 * k) & (rel < 600 * (k + 1))
        assert abs(speed[block].mean() - u0[block].mean()) < 0.05 * u0[block].mean() + 0.5


def test_the_default_track_is_the_eastward_one_bit_for_bit():
    explicit = synthesize(StormScenario(**{**SHORT.__dict__, "track_bearing": 90.0}))
    for x, y in zip(synthesize(SHORT)["mast"], explicit["mast"]):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("bearing", [152.0, 332.0, 17.5])
def test_a_turned_track_is_the_eastward_one_turned(bearing):
    """Turning the track and every anemometer's position about the site by the same angle
    turns the record's directions by that angle and changes nothing else (the Holland field
    is axisymmetric); the reference is the eastward track with the positions unturned."""
    turn = math.radians(bearing - 90.0)      # clockwise, as bearings are
    places = [(0.0, 0.0), (-400.0, -200.0)]
    def turned(x, y):   # a clockwise rotation of (east, north)
        return (x * math.cos(turn) + y * math.sin(turn), -x * math.sin(turn) + y * math.cos(turn))
    base = dict(SHORT.__dict__, duration=1200.0)
    east = synthesize(StormScenario(**{**base, "anemometers": tuple(
        Anemometer(f"a{i}", f"/t/a{i}", x, y) for i, (x, y) in enumerate(places))}))
    rotated = synthesize(StormScenario(**{**base, "track_bearing": bearing, "anemometers": tuple(
        Anemometer(f"a{i}", f"/t/a{i}", *turned(x, y)) for i, (x, y) in enumerate(places))}))
    for key in east:
        np.testing.assert_array_equal(east[key][0], rotated[key][0])
        np.testing.assert_allclose(rotated[key][1], east[key][1], rtol=1e-9)
        shift = np.angle(np.exp(1j * (rotated[key][2] - east[key][2] - turn)))
        np.testing.assert_allclose(shift, 0.0, atol=1e-9)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_at_the_closest_approach_the_wind_blows_along_the_track(side):
    """Northern hemisphere, tangential (anticlockwise) wind: on the track's right the wind at
    the closest approach blows the way the storm moves, from ``bearing + 180``; on its left
    against it, from ``bearing``.  The speed is eq. 6.1's gradient wind at that radius on the
    log law, with only the turbulence on top."""
    from cw_ros.wind.storm import HollandStorm, gradient_wind_speed, speed_at_height
    scenario = StormScenario(anemometers=(Anemometer("mast", "/t/wind"),), duration=600.0,
                             sample_rate=2.0, closest_approach=side * 45e3, seed=3,
                             track_bearing=152.0)
    t, speed, direction, _ = synthesize(scenario)["mast"]
    mid = np.abs(t - t[0] - 300.0) < 30.0
    expected = 332.0 if side > 0 else 152.0
    mean_direction = math.degrees(np.angle(np.mean(np.exp(1j * direction[mid])))) % 360.0
    assert abs((mean_direction - expected + 180.0) % 360.0 - 180.0) < 10.0   # turbulence
    u0 = float(speed_at_height(gradient_wind_speed(45e3, HollandStorm()), 10.0, 0.05))
    assert abs(speed[mid].mean() - u0) < 0.15 * u0


def test_faults_remove_freeze_and_spike_samples():
    clean = synthesize(SHORT)["mast"]
    faulty = synthesize(StormScenario(**{**SHORT.__dict__, "faults": Faults(
        dropouts_per_hour=4, dropout_seconds=20, stuck_per_hour=4, spikes_per_hour=10)}))["mast"]
    assert faulty[0].size < clean[0].size                     # dropouts
    runs = np.diff(faulty[1]) == 0
    assert runs.sum() >= 20                                  # a stuck sensor repeats itself
    assert faulty[1].max() > 1.5 * clean[1].max()            # spikes


def test_bag_reads_back_field_by_field_with_an_independent_reader(short_storm):
    path, records = short_storm
    t, speed, direction, gust = records["mast"]
    mcap_file = next(path.glob("*.mcap"))
    got = list(read_ros2_messages(str(mcap_file)))
    assert len(got) == t.size
    for i in (0, 1, t.size // 2, t.size - 1):
        m = got[i].ros_msg
        assert got[i].channel.topic == "/t/wind"
        assert got[i].schema.name == "cw_msgs/msg/WindSample"
        assert m.header.frame_id == "mast"
        assert m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 == pytest.approx(t[i], abs=1e-9)
        assert got[i].log_time_ns == round(t[i] * 1e9)
        assert m.speed == pytest.approx(float(np.float32(speed[i])), rel=0, abs=0)
        assert m.direction == pytest.approx(float(np.float32(direction[i])), rel=0, abs=0)
        assert math.isnan(m.gust)


def test_bag_opens_in_rosbags_anyreader_with_the_registered_type_hash(short_storm):
    path, records = short_storm
    store = typestore()
    with AnyReader([path], default_typestore=store) as reader:
        (connection,) = reader.connections
        assert connection.msgtype == "cw_msgs/msg/WindSample"
        assert connection.digest == store.hash_rihs01("cw_msgs/msg/WindSample")
        assert connection.ext.offered_qos_profiles  # QoS recorded for replay
        first = next(reader.messages())
        msg = reader.deserialize(first[2], connection.msgtype)
        assert msg.speed == pytest.approx(records["mast"][1][0], rel=1e-6)


def test_analysis_writes_statistics_warnings_timeline_and_plot(short_storm, tmp_path):
    path, _ = short_storm
    site = write_site(tmp_path / "site.yaml", hold_time=300.0)
    result = analyze(path, site, policies=("risk", "wyoming"), out=tmp_path / "out")
    assert not result.error and result.samples == 3600 and result.rejected == 0
    assert set(result.outputs) == {"bag", "timeline", "plot"}
    assert result.outputs["plot"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = result.outputs["timeline"].read_text()
    assert text == format_timeline(result) and "policy risk" in text and "policy wyoming" in text
    # the analysis bag, read back independently: statistics per period and warnings per policy
    topics = {}
    for m in read_ros2_messages(str(next(result.outputs["bag"].glob("*.mcap")))):
        topics.setdefault(m.channel.topic, []).append(m.ros_msg)
    assert set(topics) == {"/wind_statistics", "/wind_warning/risk", "/wind_warning/wyoming"}
    stats = topics["/wind_statistics"]
    # one per 1-s boundary crossed (1799) plus the first clock tick's, before any data (STALE)
    assert len(stats) == 1800 and all(s.site_id == "test_site" for s in stats)
    assert stats[0].quality == 2 and stats[0].sample_count == 0
    assert stats[-1].sample_count == 1200 and stats[-1].window == 600.0
    assert {w.policy for w in topics["/wind_warning/wyoming"]} == {"wyoming"}
    # the warnings in the bag are exactly the published decisions (on every change)
    assert len(topics["/wind_warning/risk"]) == len(result.series["decision_time"]["risk"])


def test_truncated_bag_reports_file_and_position_and_keeps_partial_results(tmp_path):
    records = synthesize(StormScenario(anemometers=(Anemometer("mast", "/t/wind"),),
                                       duration=5400.0, sample_rate=4.0, seed=3))
    path = tmp_path / "storm"
    write_bag(path, records, {"mast": "/t/wind"})
    mcap_file = next(path.glob("*.mcap"))
    data = mcap_file.read_bytes()
    mcap_file.write_bytes(data[: int(len(data) * 0.6)])
    with pytest.raises(BagError) as error:
        sum(1 for _ in read_messages(path))
    assert str(mcap_file) in str(error.value) and "byte" in str(error.value)
    result = analyze(path, write_site(tmp_path / "site.yaml"), out=tmp_path / "out")
    assert str(mcap_file) in result.error and "truncated" in result.error
    assert 0.3 * 21600 < result.samples < 0.8 * 21600        # what came before the damage
    assert "INCOMPLETE" in result.outputs["timeline"].read_text()
    stats = [m for m in read_messages(result.outputs["bag"])
             if m.topic == "/wind_statistics"]
    assert len(stats) > 1000                                 # written, not lost


def test_corrupt_bytes_inside_a_bag_give_a_clear_error(tmp_path):
    path = tmp_path / "bag"
    with BagWriter(path) as bag:
        for i in range(40000):
            bag.write("/t/wind", "cw_msgs/msg/WindSample", i * 10**8,
                      sample_fields(i * 0.1, "mast", 10.0))
    mcap_file = next(path.glob("*.mcap"))
    data = bytearray(mcap_file.read_bytes())
    data[len(data) // 2: len(data) // 2 + 64] = b"\xff" * 64
    mcap_file.write_bytes(bytes(data))
    with pytest.raises(BagError, match=r"bytes \d+-\d+: damaged chunk .* lost \d+ message"):
        for _ in read_messages(path):
            pass


def test_audit_log_rotates_and_every_file_reads_back(tmp_path, short_storm):
    site = load_site(write_site(tmp_path / "site.yaml"))
    from cw_ros.warning.chain import build_monitor, build_scheduler
    from cw_ros.messages import as_received
    scheduler = build_scheduler(site)
    _, monitor = build_monitor(site)
    log = AuditLog(tmp_path / "audit", 64 * 1024, site)
    decisions = 0
    for m in read_messages(short_storm[0]):
        s = m.message
        _, emitted = scheduler.add_sample("mast", s.header.stamp.sec + s.header.stamp.nanosec
                                          * 1e-9, s.speed, s.direction, s.gust,
                                          now=m.log_time * 1e-9)
        for anemometer, time, snapshot in emitted:
            received = as_received(snapshot, time)
            decision, _ = monitor.on_snapshot(anemometer, received, time)
            log.record(time, anemometer, received, decision)
            decisions += 1
    log.close()
    files = sorted((tmp_path / "audit").glob("*.mcap"))
    assert len(files) >= 2 and files == log.files            # rotated at 64 kB
    assert not list((tmp_path / "audit").glob("*.part"))
    warnings = [m.ros_msg for f in files for m in read_ros2_messages(str(f))
                if m.channel.topic == "/audit/warning"]
    stats = [m.ros_msg for f in files for m in read_ros2_messages(str(f))
             if m.channel.topic == "/audit/statistics"]
    assert len(warnings) == len(stats) == decisions
    assert all(len(w.vehicles) == 6 for w in warnings)
    assert stats[-1].mean_speed == pytest.approx(float(np.float32(stats[-1].mean_speed)))


def test_real_storm_sand_point_april_2005(tmp_path):
    """The NREL TMY3 record of Sand Point, Alaska (pvlib 0.16.1), April 2005: the Wyoming
    scheme on hourly observations closes trucks exactly in the hours above 20.1 m/s."""
    record = read_csv_record(find_dataset("sand-point-tmy3"), skip_rows=1,
                             date_column="Date (MM/DD/YYYY)", time_column="Time (HH:MM)",
                             time_format="%m/%d/%Y %H:%M", utc_offset=-9.0,
                             speed_column="Wspd (m/s)", direction_column="Wdir (degrees)",
                             anemometer_id="mast", missing=("-9900", ""))
    t, speed, direction, gust = record.records["mast"]
    april = (t >= 1112313600 + 9 * 3600) & (t < 1114905600 + 9 * 3600)  # April 2005, AKST
    bag = tmp_path / "april"
    write_bag(bag, {"mast": tuple(x[april] for x in (t, speed, direction, gust))},
              {"mast": "/t/wind"})
    # independent expectation straight from the file
    hourly = {}
    with open(find_dataset("sand-point-tmy3"), newline="") as f:
        rows = csv.reader(f)
        next(rows)
        header = next(rows)
        for row in rows:
            if row[header.index("Date (MM/DD/YYYY)")].startswith("04/"):
                day = int(row[0].split("/")[1])
                hour = int(row[header.index("Time (HH:MM)")].split(":")[0])
                hourly[(day, hour)] = float(row[header.index("Wspd (m/s)")])
    assert max(hourly.values()) == 23.7 and len(hourly) == 720
    site = write_site(tmp_path / "site.yaml", hold_time=0.0, stale_after=5400.0,
                      extra={"policy": "wyoming"})
    from cw_ros.warning.chain import StatisticsSettings
    settings = StatisticsSettings(publish_period=3600.0, window=3600.0, gust_window=3.0)
    result = analyze(bag, site, out=tmp_path / "out", settings=settings)
    assert not result.error and result.samples == int(april.sum())
    closed = sorted(c.time for c in result.changes["wyoming"]
                    if c.vehicle_class == "truck" and c.level_to == 3)
    above = sorted(k for k, u in hourly.items() if u > 20.1)
    assert above and closed                 # the storm of 21 April closes trucks
    # Each hourly sample is decided at the next period boundary (the statistics of the hour
    # before it); the truck's level in force there is the level of that sample's hour.
    truck = [c for c in result.changes["wyoming"] if c.vehicle_class == "truck"]

    def level_at(time):
        return max((c for c in truck if c.time <= time), key=lambda c: c.time).level_to

    def file_hour(stamp):                   # back to the file's (day, hour), hour-ending 1..24
        local = datetime.datetime.fromtimestamp(stamp - 9 * 3600, datetime.timezone.utc)
        if local.hour == 0:
            local -= datetime.timedelta(hours=1)
            return local.day, 24
        return local.day, local.hour
    closed_hours = sorted(file_hour(ts) for ts in t[april][:-1] if level_at(ts + 3600.0) == 3)
    # exactly the hours above 20.1 m/s: not 17:00 and 21:00 of 21 April, whose mean is
    # exactly 20.1 and which float32 rounding used to close (issue 15 item 7)
    assert closed_hours == above
    assert (21, 17) not in closed_hours and hourly[(21, 17)] == hourly[(21, 21)] == 20.1
    sequences = result.level_sequences("wyoming")
    assert 3 in sequences["truck"] and 3 not in sequences["car"]  # cars are only warned
