"""The pieces of the fast ``analyze`` path against the slow ones they replace.

- ``cw_ros.bags.samples.decode_wind_samples`` against rosbags' deserialisation (the reader);
- ``analyze`` with the one-pass statistics against the streaming statistics: the analysis
  bag byte for byte, on the shipped storm and on bags that must take the streaming path
  (a rejected sample, a stranger's frame_id), where the rejections must be counted;
- the skipping monitor's speed-limit proof against ``Surface.max_vehicle_speed``.

(test_skipping.py compares the whole fast path, these pieces included, with the step-by-step
emulation of the nodes on storms, archives and the rail site.)
"""

import math

import numpy as np
import pytest

from cw_ros.bags.reader import read_messages
from cw_ros.bags.samples import decode_wind_samples
from cw_ros.bags.synth import write_bag
from cw_ros.bags.writer import BagWriter, qos
from cw_ros.batch import analyze as analyze_module
from cw_ros.batch.analyze import analyze
from cw_ros.messages import sample_fields, stamp_seconds
from cw_ros.surfaces.io import load_surface
from cw_ros.warning.chain import build_scheduler
from cw_ros.warning.site import load_site
from cw_ros.warning.skipping import _LevelBound, _SpeedLimitBound

from ros_helpers.chain import ROOT

STORM = ROOT / "data" / "demo_storm"
SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"


def test_vectorised_decode_equals_rosbags_on_the_shipped_storm():
    by_topic = {}
    for m in read_messages(STORM):
        s = m.message
        by_topic.setdefault(m.topic, []).append(
            (s.header.frame_id, stamp_seconds(s.header.stamp), float(s.speed),
             float(s.direction), float(s.gust)))
    raws = {}
    for m in read_messages(STORM, deserialize=False):
        raws.setdefault(m.topic, []).append(m.message)
    assert set(raws) == set(by_topic)
    for topic, rows in by_topic.items():
        frame_id = rows[0][0]
        decoded = decode_wind_samples(raws[topic], frame_id)
        expected = np.array([r[1:] for r in rows]).T
        for got, want in zip(decoded, expected):
            np.testing.assert_array_equal(got, want)   # NaN gusts compare equal here
        assert decode_wind_samples(raws[topic], frame_id + "x") is None   # another length
        assert decode_wind_samples(raws[topic], frame_id[:-1] + "?") is None   # other name


def _bag_bytes(folder):
    return (folder / "analysis" / "analysis.mcap").read_bytes()


def test_one_pass_statistics_write_the_same_analysis_bag(tmp_path):
    scheduler = build_scheduler(load_site(SITE))
    assert analyze_module._batch_records(STORM, {
        a.topic: a.id for a in load_site(SITE).anemometers}, scheduler, True) is not None
    fast = analyze(STORM, SITE, policies=("risk", "wyoming"), out=tmp_path / "fast",
                   plot=False)
    slow = analyze(STORM, SITE, policies=("risk", "wyoming"), out=tmp_path / "slow",
                   plot=False, batch_statistics=False)
    assert fast.samples == slow.samples == 28380 and fast.rejected == 0
    assert _bag_bytes(tmp_path / "fast") == _bag_bytes(tmp_path / "slow")
    assert (tmp_path / "fast" / "timeline.txt").read_text() == \
        (tmp_path / "slow" / "timeline.txt").read_text()


def _site(tmp_path):
    import yaml
    site = yaml.safe_load(SITE.read_text())
    site["anemometers"] = [{"id": "mast", "topic": "/t/wind", "height": 10.0,
                            "roughness_length": 0.05}]
    for c in site["classes"].values():
        c["surface"] = str((SITE.parent / c["surface"]).resolve())
    path = tmp_path / "site.yaml"
    path.write_text(yaml.safe_dump(site))
    return path


@pytest.mark.parametrize("fault", ["duplicate_stamp", "negative_speed", "stranger"])
def test_a_bag_with_rejections_takes_the_streaming_path_and_counts_them(tmp_path, fault):
    t = 1.7e9 + np.arange(0.0, 1800.0, 1.0)
    u = 12.0 + 3.0 * np.sin(t / 60.0)
    d = np.full(t.size, np.radians(150.0))
    bag = tmp_path / "bag"
    with BagWriter(bag) as writer:
        writer.add_topic("/t/wind", "cw_msgs/msg/WindSample", qos(reliable=True))
        for i in range(t.size):
            stamp, speed, frame = t[i], u[i], "mast"
            if i == 700:
                if fault == "duplicate_stamp":
                    stamp = t[i - 1]
                elif fault == "negative_speed":
                    speed = -1.0
                else:
                    frame = "someone_else"
            writer.write("/t/wind", "cw_msgs/msg/WindSample", int(round(t[i] * 1e9)),
                         sample_fields(stamp, frame, speed, d[i]))
    site = _site(tmp_path)
    assert analyze_module._batch_records(bag, {"/t/wind": "mast"}, build_scheduler(
        load_site(site)), True) is None
    fast = analyze(bag, site, out=tmp_path / "fast", plot=False)
    slow = analyze(bag, site, out=tmp_path / "slow", plot=False, fast=False)
    assert fast.rejected == slow.rejected == 1
    assert _bag_bytes(tmp_path / "fast") == _bag_bytes(tmp_path / "slow")


def test_a_clean_synthetic_bag_takes_the_one_pass_path(tmp_path, monkeypatch):
    t = 1.7e9 + np.arange(0.0, 900.0, 0.5)
    u = 15.0 + 2.0 * np.sin(t / 30.0)
    write_bag(tmp_path / "bag", {"mast": (t, u, np.full(t.size, 2.0), np.full(t.size, math.nan))},
              {"mast": "/t/wind"})
    site = _site(tmp_path)
    assert analyze_module._batch_records(tmp_path / "bag", {"/t/wind": "mast"}, build_scheduler(
        load_site(site)), False) is not None
    fast = analyze(tmp_path / "bag", site, out=tmp_path / "fast", plot=False)
    slow = analyze(tmp_path / "bag", site, out=tmp_path / "slow", plot=False,
                   batch_statistics=False)
    assert fast.samples == slow.samples == t.size
    monkeypatch.setattr(analyze_module, "MAX_BATCH_SAMPLES", t.size - 1)   # too many: streams
    assert analyze_module._batch_records(tmp_path / "bag", {"/t/wind": "mast"}, build_scheduler(
        load_site(site)), False) is None
    assert _bag_bytes(tmp_path / "fast") == _bag_bytes(tmp_path / "slow")


@pytest.mark.parametrize("vehicle_class", ["van", "truck", "car_trailer"])
def test_speed_limit_proof_equals_the_surface_scan(vehicle_class):
    # a random walk of (u0, alpha_w) through the range where the class is restricted: every
    # answer, proved or scanned, must be the surface's own
    site = load_site(SITE)
    surface = load_surface(ROOT / "config" / "surfaces" / f"{vehicle_class}.npz")
    cls = next(c for c in site.classes if c.name == vehicle_class)
    bound = _LevelBound(surface, site, "dry", cls.reference_speed)
    limit = _SpeedLimitBound(surface, bound)
    rng = np.random.default_rng(5)
    p = site.thresholds.restricted
    u_axis, _, a_axis = surface._axes_list
    alpha = 0.1
    # from where the class becomes restricted at its reference speed to 1.5 times that
    u_lo = surface.critical_wind_speed(p, cls.reference_speed, alpha, "dry",
                                       upper=site.use_upper_bound)
    u0, u_hi = u_lo, min(1.5 * u_lo, u_axis[-1] * 1.02)
    answers = set()
    for _ in range(1500):
        u0 = float(np.clip(u0 + rng.normal(0.0, 0.01), u_lo, u_hi))
        alpha = float(np.clip(alpha + rng.normal(0.0, 0.001), a_axis[0], a_axis[-1]))
        got = limit.max_vehicle_speed(p, u0, alpha, "dry", upper=site.use_upper_bound)
        want = surface.max_vehicle_speed(p, u0, alpha, "dry", upper=site.use_upper_bound)
        assert got == want or (math.isnan(got) and math.isnan(want)), (u0, alpha, got, want)
        answers.add(want)
    assert limit.proved > 50 and limit.computed > 50   # both ways taken
    assert len(answers) > 2    # the walk crossed several limits


def test_the_bounds_conversion_to_the_surface_speed_is_the_policys():
    import dataclasses

    from cw_ros.warning.chain import build_monitor
    from cw_ros.warning.policies import Inputs
    from cw_ros.wind.statistics import WindSnapshot

    site, monitor = build_monitor(SITE)
    engine = monitor.engine
    rng = np.random.default_rng(8)
    base = WindSnapshot(0, 600.0, 600, 0, *([math.nan] * 13))
    checked = 0
    for c in site.classes:
        surface = engine.surfaces[c.name]
        bound = _LevelBound(surface, site, "dry", c.reference_speed)
        for anem in site.anemometers:
            for _ in range(200):
                ti = float(rng.choice([math.nan, 0.0, rng.uniform(0.01, 0.4)]))
                snap = dataclasses.replace(base, mean_speed=float(rng.uniform(0.0, 40.0)),
                                           turbulence_intensity=ti)
                inputs = Inputs(c.name, c.reference_speed, anem, snap, (0.1,), "dry", surface)
                want = engine.policy._to_surface_speed(inputs, surface)[0]
                got = bound._surface_speed(engine.policy, inputs)
                assert got == pytest.approx(want, rel=1e-14, abs=0.0)
                checked += 1
    assert checked == 200 * len(site.classes) * len(site.anemometers)


def test_the_raw_reads_shortcut_check_only_passes_payloads_rosbags_decodes():
    # the damage check of a raw read skips rosbags' decode for a payload laid out as a
    # WindSample to the byte; random corruptions of real payloads: whatever the shortcut
    # passes must deserialise (the rest is decoded as before)
    from cw_ros.bags.reader import _wind_sample_decodes
    from cw_ros.bags.types import typestore

    store = typestore()
    sample, header = store.types["cw_msgs/msg/WindSample"], store.types["std_msgs/msg/Header"]
    stamp = store.types["builtin_interfaces/msg/Time"]
    rng = np.random.default_rng(1)
    passed = 0
    for name in ["", "a", "abc", "abcd", "abutment_west", "pier4_mast", "\u00fcmlaut", "x" * 40]:
        raw = bytes(store.serialize_cdr(sample(header(stamp(sec=5, nanosec=7), name), speed=1.5,
                                               direction=math.nan, gust=2.0),
                                        "cw_msgs/msg/WindSample"))
        assert _wind_sample_decodes(raw), name
        for _ in range(2000):
            b = bytearray(raw)
            kind = rng.integers(0, 3)
            if kind == 0:
                b[rng.integers(0, len(b))] = rng.integers(0, 256)
            elif kind == 1:
                b = b[:rng.integers(0, len(b))]
            else:
                b += bytes(rng.integers(0, 256, rng.integers(1, 8)).astype(np.uint8))
            if _wind_sample_decodes(bytes(b)):
                store.deserialize_cdr(bytes(b), "cw_msgs/msg/WindSample")
                passed += 1
    assert passed > 1000      # the corruptions that keep the layout (a float, padding)
    assert not _wind_sample_decodes(b"\x00\x00\x00\x00" + raw[4:])   # big-endian: decoded
