"""The one-pass record statistics against the streaming RollingWindStatistics, field for field.

The reference is the streaming class itself (independently tested against slow recomputations
from the raw samples in test_statistics.py): every snapshot after every sample must be equal,
bit for bit, NaN where it is NaN.
"""

import math

import numpy as np
import pytest

from cw_ros.bags.reader import read_messages
from cw_ros.messages import stamp_seconds
from cw_ros.wind.batch_statistics import RecordStatistics, all_accepted, record_statistics
from cw_ros.wind.statistics import RollingWindStatistics

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


def _differences(t, u, d, g, lags, **settings):
    """Snapshots (at ``t_i + lags_i``) where the two disagree: [(i, {field: (ref, batch)})]."""
    ref = RollingWindStatistics(**settings)
    rec = RecordStatistics(RollingWindStatistics(**settings), t, u, d, g)
    found = []
    empty_ref, empty_rec = ref.snapshot(now=0.0), rec.snapshot(now=0.0)
    assert (empty_rec.quality, empty_rec.sample_count) == (empty_ref.quality, 0)
    for i in range(t.size):
        assert ref.update(t[i], u[i], d[i], g[i], now=t[i])
        assert rec.update(t[i], u[i], d[i], g[i], now=t[i])
        a = ref.snapshot(now=t[i] + lags[i]).__dict__
        b = rec.snapshot(now=t[i] + lags[i]).__dict__
        diff = {k: (a[k], b[k]) for k in a
                if not (a[k] == b[k] and math.copysign(1, a[k]) == math.copysign(1, b[k])
                        or (math.isnan(a[k]) and math.isnan(b[k])))}
        if diff:
            found.append((i, diff))
    return found


def _storm_records():
    records = {}
    for m in read_messages(ROOT / "data" / "demo_storm"):
        s = m.message
        records.setdefault(m.topic, []).append(
            (stamp_seconds(s.header.stamp), float(s.speed), float(s.direction), float(s.gust)))
    return {k: np.array(v).T for k, v in records.items()}


def test_shipped_storm_snapshots_are_bit_identical_to_the_streaming_class():
    records = _storm_records()
    assert len(records) == 2
    for topic, (t, u, d, g) in records.items():
        lags = np.where(np.arange(t.size) % 7 == 0, 20.0, 0.4)   # some STALE queries too
        assert _differences(t, u, d, g, lags, bearing=math.radians(62.0),
                            stale_after=10.0) == [], topic


def _random_record(rng, n, dt, gaps, averaged=False, calm=False):
    steps = np.full(n, dt) * rng.uniform(0.5, 1.5, n)
    gap_at = rng.random(n) < gaps
    steps[gap_at] += rng.choice([5.0, 40.0, 700.0, 4000.0], gap_at.sum())
    t = 1.7e9 + np.cumsum(steps)
    u = np.abs(10.0 + 4.0 * np.cumsum(rng.standard_normal(n)) / math.sqrt(n)
               + rng.standard_normal(n))
    if calm:
        u[rng.random(n) < 0.3] = 0.0
    d = rng.uniform(0.0, 2.0 * math.pi, n)
    d[rng.random(n) < 0.1] = math.nan            # dropouts of the vane
    g = 1.4 * u + rng.random(n) if averaged else np.full(n, math.nan)
    if averaged:
        g[rng.random(n) < 0.1] = math.nan
    return t, u, d, g


@pytest.mark.parametrize("case", [
    dict(n=6000, dt=0.1, gaps=0.002, settings=dict(window=30.0, weibull_window=300.0)),
    dict(n=4000, dt=1.0, gaps=0.01, settings=dict(window=120.0, weibull_window=900.0,
                                                   weibull_min_samples=20)),
    dict(n=3000, dt=2.5, gaps=0.02, calm=True,
         settings=dict(window=60.0, weibull_window=600.0, gust_window=3.0)),
    dict(n=2000, dt=600.0, gaps=0.01, averaged=True,
         settings=dict(stale_after=900.0, weibull_min_samples=10)),   # a 10-min archive
    dict(n=5000, dt=0.05, gaps=0.0005, settings=dict(window=10.0, weibull_window=60.0,
                                                      gust_window=1.0)),
])
def test_random_records_with_gaps_dropouts_and_calms_are_bit_identical(case):
    rng = np.random.default_rng(case["n"])
    t, u, d, g = _random_record(rng, case["n"], case["dt"], case["gaps"],
                                averaged=case.get("averaged", False), calm=case.get("calm"))
    lags = rng.choice([0.0, 0.5, 9.0, 30.0, 1000.0], t.size)
    assert _differences(t, u, d, g, lags, bearing=0.7, **case["settings"]) == []


def test_window_evictions_and_resums_are_exercised():
    # a 10-s window over 20 Hz data evicts every sample: the re-sum paths run thousands of
    # times; means must also agree with a direct mean of the window (independent check)
    rng = np.random.default_rng(3)
    t, u, d, g = _random_record(rng, 4000, 0.05, 0.0)
    out, count, _, _ = record_statistics(t, u, d, g, window=10.0, weibull_window=60.0,
                                         gust_window=1.0)
    i = 3000
    inside = (t > t[i] - 10.0) & (t <= t[i])
    assert count[i] == inside.sum()
    assert out[i, 0] == pytest.approx(u[inside].mean(), rel=1e-12)
    assert out[i, 1] == pytest.approx(u[inside].std(ddof=1), rel=1e-9)


def test_a_record_with_a_rejection_is_refused():
    t = np.array([1.0, 2.0, 2.0])
    u = np.array([1.0, 2.0, 3.0])
    nan = np.full(3, math.nan)
    assert not all_accepted(t, u, nan, nan)
    with pytest.raises(ValueError, match="rejected"):
        record_statistics(t, u, nan, nan)
    assert not all_accepted([1.0, 2.0], [1.0, -1.0], [math.nan] * 2, [math.nan] * 2)
    assert not all_accepted([1.0, 2.0], [1.0, 1.0], [0.0, 7.0], [math.nan] * 2)
    assert not all_accepted([1.0, 2.0], [1.0, 1.0], [0.0, 1.0], [math.nan, -2.0])
    assert not all_accepted([1.0, 5.0], [1.0, 1.0], [0.0, 1.0], [math.nan] * 2, now=[1.0, 3.0])
    assert all_accepted([1.0, 5.0], [1.0, 0.0], [0.0, math.nan], [math.nan, 0.0],
                        now=[1.0, 4.5])


def test_update_out_of_record_order_is_an_error():
    t = np.array([1.0, 2.0])
    rec = RecordStatistics(RollingWindStatistics(), t, t, t * 0, t * math.nan)
    with pytest.raises(ValueError, match="t: 2.0"):
        rec.update(2.0, 1.0)
