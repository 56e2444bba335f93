"""The skipping monitor decides exactly as the engine evaluated on every snapshot.

``analyze(fast=True)`` skips the engine evaluations that repeat the last state
(``cw_ros.warning.skipping``); ``skip_repeats=False`` is the same timer jumps without the
skips (the implementation before them), ``fast=False`` evaluates on every snapshot and runs
every timer firing (the step-by-step emulation of the nodes).  Compared here change for
change and number for number (time, class, from, to, fail-safe, the mean, gust and P_G
written with the change, the reason text), the per-class state series, and the warnings
written to the analysis bag, for every road policy on a storm with sensor dropouts and on a
10-min archive with gaps, and for the rail site.  Each case must also have skipped most
evaluations, or the comparison would say nothing about the skips.
"""

import dataclasses

import numpy as np
import pytest

from cw_ros.bags.reader import read_messages
from cw_ros.bags.synth import Anemometer, Faults, StormScenario, synthesize, write_bag
from cw_ros.batch.analyze import analyze
from cw_ros.warning.chain import build_monitor
from cw_ros.warning.policies import POLICY_NAMES
from cw_ros.warning.site import load_site
from cw_ros.warning.skipping import SkippingMonitor

from ros_helpers.chain import ROOT, write_site

ROAD_POLICIES = tuple(p for p in POLICY_NAMES if p != "jr_east")


def _everything(result):
    # repr: NaN fields (no P_G while fail-safe) compare equal as text, not as floats
    return repr(({p: [dataclasses.astuple(c) for c in cs] for p, cs in result.changes.items()},
                 result.states, result.series["decision_time"]))


def _warnings(folder):
    out = []
    for m in read_messages(folder / "analysis"):
        if m.msgtype.endswith("WindWarning"):
            w = m.message
            out.append((m.topic, m.log_time, w.level, w.fail_safe, w.mean_speed, w.max_gust,
                        tuple((v.vehicle_class, v.level, v.failure_probability,
                               v.failure_probability_upper, v.failure_rate, v.speed_limit,
                               v.critical_wind_speed, v.reason) for v in w.vehicles)))
    return repr(out)   # NaN fields compare equal as text


def _compare(bag, site, policies, tmp_path, step_by_step=True):
    """The skipping analysis against the same timers without skips, and (``step_by_step``)
    against every timer firing with the engine evaluated on every snapshot."""
    fast = analyze(bag, site, policies=policies, out=tmp_path / "fast", plot=False)
    plain = analyze(bag, site, policies=policies, out=tmp_path / "plain", plot=False,
                    skip_repeats=False)
    assert fast.samples == plain.samples > 0
    assert _everything(fast) == _everything(plain)
    assert _warnings(tmp_path / "fast") == _warnings(tmp_path / "plain")
    if step_by_step:
        slow = analyze(bag, site, policies=policies, out=tmp_path / "slow", plot=False,
                       fast=False)
        assert _everything(fast) == _everything(slow)
        assert _warnings(tmp_path / "fast") == _warnings(tmp_path / "slow")
    assert sum(len(c) for c in fast.changes.values()) > 0
    return fast


# with the shipped surfaces (built by simulation) and the quasi-static ones.  The record's raw
# table (cw_ros.warning.raw_table) decides every snapshot of this storm; without it (streaming
# statistics) the bounds of cw_ros.warning.skipping do.  The level proof (_LevelBound: a
# Lipschitz bound with the table's largest node-to-node slope of log P_G) never fires on the
# dynamic files, whose log P_G falls to the 1e-12 floor within one u0 or angle step; it is
# exercised on the quasi-static files
@pytest.mark.parametrize("surfaces", ["", "quasi_static"])
def test_storm_with_dropouts_every_road_policy(tmp_path, surfaces):
    scenario = StormScenario(anemometers=(Anemometer("mast", "/t/wind"),
                                          Anemometer("pier", "/t/pier", x=300.0)),
                             duration=1200.0, sample_rate=1.0, closest_approach=20e3, seed=7,
                             faults=Faults(dropouts_per_hour=8.0, dropout_seconds=60.0))
    bag = tmp_path / "storm"
    write_bag(bag, synthesize(scenario), {"mast": "/t/wind", "pier": "/t/pier"})
    site = write_site(tmp_path / "site.yaml", hold_time=300.0, stale_after=10.0,
                      surfaces=ROOT / "config" / "surfaces" / surfaces, extra={
                          "anemometers": [{"id": "mast", "topic": "/t/wind", "height": 10.0,
                                           "roughness_length": 0.05},
                                          {"id": "pier", "topic": "/t/pier", "height": 10.0,
                                           "roughness_length": 0.05}]})
    fast = _compare(bag, site, ROAD_POLICIES, tmp_path)
    assert any(c.fail_safe for cs in fast.changes.values() for c in cs)    # dropouts bit
    assert any(c.level_to == 2 for c in fast.changes["risk"])             # a speed limit
    counts = fast.evaluations["risk"]
    assert counts["skipped"] > 4 * counts["evaluated"]
    streamed = analyze(bag, site, policies=ROAD_POLICIES, out=tmp_path / "streamed", plot=False,
                       batch_statistics=False)
    assert _everything(streamed) == _everything(fast)
    assert _warnings(tmp_path / "streamed") == _warnings(tmp_path / "fast")
    counts = streamed.evaluations["risk"]
    assert counts["levels_computed"] > 0 and counts["limits_proved"] > 0
    if surfaces == "quasi_static":
        assert counts["levels_proved"] > 0                                 # both ways taken


# gaps beyond and within the limit; and the bench's site: the warning node's own stale limit
# (10 s) far below the 10-min station's (900 s), so every report interval is a silence that
# the heartbeats re-evaluate (and the skips must cover)
@pytest.mark.parametrize("stale_after,station_stale_after", [(300.0, None), (900.0, None),
                                                             (10.0, 900.0)])
def test_ten_minute_archive_with_gaps_every_road_policy(tmp_path, stale_after,
                                                        station_stale_after):
    rng = np.random.default_rng(4)
    t = 1.7e9 + np.arange(0.0, 3 * 86400.0, 600.0)
    t = np.delete(t, np.r_[100:104, 250:251, 330:335])       # gaps of 50, 20 and 60 min
    x = np.zeros(t.size)
    for i in range(1, t.size):
        x[i] = 0.995 * x[i - 1] + 0.07 * rng.standard_normal()
    u = 11.0 * np.exp(x)
    bag = tmp_path / "archive"
    write_bag(bag, {"mast": (t, u, np.full(t.size, np.radians(90.0)), 1.5 * u)},
              {"mast": "/t/wind"})
    extra = None if station_stale_after is None else {"anemometers": [
        {"id": "mast", "topic": "/t/wind", "height": 10.0, "roughness_length": 0.05,
         "stale_after": station_stale_after}]}
    site = write_site(tmp_path / "site.yaml", hold_time=1800.0, stale_after=stale_after,
                      extra=extra)
    # the (10 s, 900 s) case once differed from the step-by-step emulation: the timer jumps
    # repeated a snapshot at the tick before a recovery deadline for an anemometer counted
    # silent by an earlier tick but with a sample since, which moved one change from the
    # heartbeat on the deadline to the next snapshot (StatisticsScheduler.repeats_until now
    # refuses such a repeat)
    fast = _compare(bag, site, ROAD_POLICIES, tmp_path)
    assert sum(len(c) for c in fast.changes.values()) > 20
    if (station_stale_after or stale_after) > 600.0:   # else every report is stale on arrival
        for policy in ("wyoming", "risk"):
            counts = fast.evaluations[policy]
            assert counts["skipped"] > counts["evaluated"], (policy, counts)


def test_rail_site_risk_and_jr_east(tmp_path):
    site = ROOT / "config" / "sites" / "demo_rail_embankment.yaml"
    topic = load_site(site).anemometers[0].topic
    scenario = StormScenario(anemometers=(Anemometer("embankment_km12", topic),),
                             duration=1200.0, sample_rate=2.0, closest_approach=15e3, seed=3,
                             faults=Faults(dropouts_per_hour=4.0, dropout_seconds=40.0))
    bag = tmp_path / "rail"
    write_bag(bag, synthesize(scenario), {"embankment_km12": topic})
    _compare(bag, site, ("risk", "jr_east"), tmp_path)


def test_a_site_with_sections_takes_the_exact_engine_path():
    site = load_site(ROOT / "config" / "sites" / "demo_viaduct.yaml")
    _, plain = build_monitor(site)
    assert SkippingMonitor(plain.engine, plain.stale_after).enabled
    # a site of issue 12 (sections): its decision combines several anemometers in ways the
    # skip key does not cover, so no skip can be proven
    sectioned = load_site(ROOT / "config" / "sites" / "demo_viaduct_sections.yaml")
    assert sectioned.sections
    _, monitor = build_monitor(sectioned)
    assert not SkippingMonitor(monitor.engine, monitor.stale_after).enabled
