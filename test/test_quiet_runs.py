"""The bulk paths of ``analyze`` against the per-sample paths they stand in for.

- ``analyze`` (quiet stretches in bulk, ``cw_ros.batch.quiet``) against ``bulk=False`` (every
  sample through the timers, the scheduler and the skipping monitor) and against
  ``skip_repeats=False`` (no skipping monitor, no raw tables, no bulk: the engine evaluated on
  every snapshot the timers deliver), on the shipped storm for every policy and on random
  storms with dropouts (Hypothesis): every change with its numbers and reason, the per-class
  states, the decision times and the plot series;
- the files ``analyze`` writes (the analysis bag with its statistics messages encoded and
  appended in bulk, and the timeline) byte for byte against the per-sample path and against
  the streaming statistics (``batch_statistics=False``: the live nodes' own classes);
- the raw table (``cw_ros.warning.raw_table``) against ``RiskPolicy.raw`` at random snapshots:
  every entry it calls certain has the policy's level and speed limit;
- the bulk MCAP read (``cw_ros.bags.mcap_bulk``) against the damage-tolerant scanner, and its
  refusal of a damaged file;
- ``messages.stamp_round_trip`` against ``stamp_seconds(stamp_fields(...))``.

(test_skipping.py compares the per-sample skipping path with the step-by-step emulation of the
nodes; with these comparisons the bulk path is tied to it.)
"""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cw_ros.bags.mcap_bulk import read_wind_samples
from cw_ros.bags.reader import bag_files, read_messages
from cw_ros.bags.synth import Anemometer, Faults, StormScenario, synthesize, write_bag
from cw_ros.batch.analyze import analyze
from cw_ros.messages import stamp_fields, stamp_round_trip, stamp_seconds
from cw_ros.warning.chain import build_monitor
from cw_ros.warning.policies import POLICY_NAMES, Inputs
from cw_ros.warning.raw_table import risk_raw_table
from cw_ros.warning.site import load_site

from ros_helpers.chain import ROOT, write_site

STORM = ROOT / "data" / "demo_storm"
SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"
ROAD_POLICIES = tuple(p for p in POLICY_NAMES if p != "jr_east")


def _everything(result):
    # repr: NaN fields (no P_G while fail-safe) compare equal as text, not as floats
    series = {k: result.series[k] for k in ("time", "mean_speed", "max_gust", "anemometer",
                                            "decision_time", "levels")}
    return repr(({p: [dataclasses.astuple(c) for c in cs] for p, cs in result.changes.items()},
                 result.states, series, result.samples, result.rejected, result.start,
                 result.end, result.error))


def _written(out, bag, site, **options):
    result = analyze(bag, site, plot=False, out=out, **options)
    return result, {f: (out / f).read_bytes() for f in (
        "analysis/analysis.mcap", "analysis/metadata.yaml", "timeline.txt")}


def test_shipped_storm_written_bulk_equals_per_sample_and_streaming_byte_for_byte(tmp_path):
    bulk, files = _written(tmp_path / "bulk", STORM, SITE)
    assert bulk.bulk_samples > 0.95 * bulk.samples
    for options in (dict(bulk=False), dict(batch_statistics=False)):
        _, other = _written(tmp_path / "other", STORM, SITE, **options)
        assert files == other, options
    # the bag holds a statistics message per snapshot, Weibull fits among them
    stats = [m.message for m in read_messages(tmp_path / "bulk" / "analysis")
             if m.topic == "/wind_statistics"]
    assert len(stats) == len(bulk.series["time"]) > 10_000
    assert sum(math.isfinite(m.weibull_shape) for m in stats) > 0.9 * len(stats)


def test_shipped_storm_every_policy_bulk_equals_per_sample():
    bulk = analyze(STORM, SITE, policies=ROAD_POLICIES, plot=False)
    per_sample = analyze(STORM, SITE, policies=ROAD_POLICIES, plot=False, bulk=False)
    plain = analyze(STORM, SITE, policies=ROAD_POLICIES, plot=False, skip_repeats=False)
    assert _everything(bulk) == _everything(per_sample) == _everything(plain)
    assert bulk.evaluations == per_sample.evaluations
    # several policies: only risk has raw tables, so the whole record goes sample by sample
    assert bulk.bulk_samples == 0
    risk = analyze(STORM, SITE, plot=False)
    risk_per_sample = analyze(STORM, SITE, plot=False, bulk=False)
    risk_plain = analyze(STORM, SITE, plot=False, skip_repeats=False)
    assert _everything(risk) == _everything(risk_per_sample) == _everything(risk_plain)
    assert risk.evaluations == risk_per_sample.evaluations
    assert sum(len(c) for c in risk.changes.values()) > 5
    # the comparison says something about the bulk path only if it took most of the record
    assert risk.bulk_samples > 0.95 * risk.samples


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), dropouts=st.floats(0.0, 12.0),
       approach=st.floats(10e3, 40e3), hold=st.sampled_from([60.0, 300.0]),
       two=st.booleans())
def test_random_storms_bulk_equals_per_sample(tmp_path_factory, seed, dropouts, approach,
                                              hold, two):
    tmp_path = tmp_path_factory.mktemp("storm")
    anemometers = (Anemometer("mast", "/t/wind"),) + \
        ((Anemometer("pier", "/t/pier", x=300.0),) if two else ())
    scenario = StormScenario(anemometers=anemometers, duration=1800.0, sample_rate=2.0,
                             closest_approach=approach, seed=seed,
                             faults=Faults(dropouts_per_hour=dropouts, dropout_seconds=40.0))
    bag = tmp_path / "storm"
    write_bag(bag, synthesize(scenario), {a.id: a.topic for a in anemometers})
    site = write_site(tmp_path / "site.yaml", hold_time=hold, stale_after=10.0, extra={
        "anemometers": [{"id": a.id, "topic": a.topic, "height": 10.0,
                         "roughness_length": 0.05} for a in anemometers]})
    bulk = analyze(bag, site, plot=False)
    per_sample = analyze(bag, site, plot=False, bulk=False)
    plain = analyze(bag, site, plot=False, skip_repeats=False)
    assert _everything(bulk) == _everything(per_sample) == _everything(plain)
    assert bulk.evaluations == per_sample.evaluations
    assert bulk.bulk_samples > 0
    written, files = _written(tmp_path / "bulk", bag, site)
    assert _everything(written) == _everything(bulk)
    assert files == _written(tmp_path / "per_sample", bag, site, bulk=False)[1]


def test_raw_table_equals_the_policy_where_certain():
    site = load_site(SITE)
    _, monitor = build_monitor(site)
    engine = monitor.engine
    rng = np.random.default_rng(11)
    n = 3000
    # the storm's range and beyond: calm to above the grid, every direction, some TI NaN
    mean = rng.uniform(0.0, 45.0, n).astype(np.float32).astype(float)
    ti = np.where(rng.random(n) < 0.1, np.nan, rng.uniform(0.05, 0.4, n))
    direction = rng.uniform(0.0, 2 * math.pi, n)
    checked = 0
    for a in site.anemometers:
        table = risk_raw_table(engine.policy, site, engine.surfaces, engine.road_condition, a,
                               mean, ti, direction)
        assert set(table.certain) == set(site.class_names)
        snapshots = [_Snap(m, t, d) for m, t, d in zip(mean, ti, direction)]
        for c in site.classes:
            certain = table.certain[c.name]
            assert certain.mean() > 0.9, (c.name, certain.mean())
            for i in np.flatnonzero(certain)[::7]:
                s = snapshots[i]
                raw = engine.policy.raw(Inputs(c.name, c.reference_speed, a, s,
                                               engine._angles(s)[0], engine.road_condition,
                                               engine.surfaces[c.name]))
                level, limit, severity = table.entry(c.name, i)
                assert (raw.level, raw.fail_safe) == (level, False), (c.name, i)
                assert raw.speed_limit == limit or (math.isnan(raw.speed_limit)
                                                    and math.isnan(limit))
                assert severity == pytest.approx(raw.severity, rel=1e-9)
                checked += 1
    assert checked > 1000


@dataclasses.dataclass
class _Snap:
    mean_speed: float
    turbulence_intensity: float
    mean_direction: float


def test_bulk_read_equals_the_scanner_on_the_shipped_storm():
    site = load_site(SITE)
    topics = {a.topic: a.id for a in site.anemometers}
    _, files = bag_files(STORM)
    order, columns = read_wind_samples(files, topics, metadata_count=28380)
    names = list(topics)
    expected = {t: [] for t in names}
    sequence = []
    for m in read_messages(STORM):
        expected[m.topic].append((m.log_time, stamp_seconds(m.message.header.stamp),
                                  float(m.message.speed), float(m.message.direction),
                                  float(m.message.gust)))
        sequence.append(names.index(m.topic))
    assert order.tolist() == sequence
    for t in names:
        got = list(zip(*(x.tolist() for x in columns[t])))
        assert repr(got) == repr(expected[t])     # NaN gusts compare as text


def test_bulk_read_refuses_a_damaged_or_miscounted_file(tmp_path):
    site = load_site(SITE)
    topics = {a.topic: a.id for a in site.anemometers}
    _, files = bag_files(STORM)
    data = bytearray(files[0].read_bytes())
    assert read_wind_samples(files, topics, metadata_count=28381) is None  # metadata count
    for where in (len(data) // 3, len(data) // 2 + 17):     # inside the chunks: CRC, records
        damaged = bytearray(data)
        damaged[where] ^= 0x5A
        path = tmp_path / f"damaged_{where}.mcap"
        path.write_bytes(bytes(damaged))
        assert read_wind_samples([path], topics) is None
    truncated = tmp_path / "truncated.mcap"
    truncated.write_bytes(bytes(data[:len(data) - 100]))
    assert read_wind_samples([truncated], topics) is None


@given(st.lists(st.floats(0.0, 4e9, allow_nan=False), min_size=1, max_size=50))
def test_stamp_round_trip_equals_the_scalar_path(seconds):
    expected = [stamp_seconds(_Stamp(**stamp_fields(s))) for s in seconds]
    assert stamp_round_trip(np.array(seconds)).tolist() == expected


@dataclasses.dataclass
class _Stamp:
    sec: int
    nanosec: int
