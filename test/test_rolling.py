"""Tests of cw_ros.wind.rolling: each add/evict estimator against a slow recomputation.

References: numpy over the entries a plain list holds (mean, ``std(ddof=1)``, ``arctan2`` of
the summed vector, medians, maxima), and hand-made deviation sequences for the crossings.
"""

import math

import numpy as np
import pytest

from cw_ros.wind.rolling import (INTERVAL_NBINS, Coverage, CrossingsAndGusts, DirectionSums,
                                 MovingMean, RejectionLog, Sample, SpeedMoments, WindowMaximum,
                                 interval_bin, interval_bin_centre)


def entry(t, u, direction=math.nan, dt=math.nan, pair_dt=0.0):
    has = not math.isnan(direction)
    return Sample(t, u, has, u * math.sin(direction) if has else 0.0,
                  u * math.cos(direction) if has else 0.0,
                  interval_bin(dt) if math.isfinite(dt) else -1, pair_dt)


def slide(estimators, entries, width, resum_every=None):
    """Feed ``entries`` through a window of ``width`` entries; yield the window after each."""
    window = []
    evictions = 0
    for e in entries:
        if len(window) == width:
            old = window.pop(0)
            for est in estimators:
                est.evict(old)
            evictions += 1
            if resum_every and evictions % resum_every == 0:
                for est in estimators:
                    est.resum(window)
        for est in estimators:
            est.add(e)
        window.append(e)
        yield window


def test_speed_moments_equal_numpy_over_a_sliding_window_at_a_high_mean():
    rng = np.random.default_rng(1)
    # a 1e-3 m/s spread on a 100 m/s mean: raw sums of u^2 would lose ~7 digits
    u = 100.0 + 1e-3 * rng.standard_normal(3000)
    m = SpeedMoments()
    for window in slide([m], [entry(i, x) for i, x in enumerate(u)], 200, resum_every=150):
        w = np.array([e.speed for e in window])
        assert m.n == w.size
        assert m.mean() == pytest.approx(w.mean(), rel=1e-14)
        if w.size > 1:
            assert m.std() == pytest.approx(w.std(ddof=1), rel=1e-7)
    one = SpeedMoments()
    one.add(entry(0.0, 5.0))
    assert math.isnan(one.std())


def test_speed_moments_add_returns_the_deviation_from_the_new_mean():
    m = SpeedMoments()
    assert m.add(entry(0.0, 4.0)) == 0.0
    assert m.add(entry(1.0, 8.0)) == pytest.approx(2.0)   # mean of 4 and 8 is 6
    assert m.add(entry(2.0, 0.0)) == pytest.approx(-4.0)  # mean 4


def test_direction_sums_give_the_direction_of_the_mean_vector():
    rng = np.random.default_rng(2)
    d = (5.5 + 0.8 * rng.standard_normal(500)) % (2 * math.pi)   # across north
    d[rng.random(500) < 0.2] = math.nan
    u = rng.uniform(0.0, 20.0, 500)
    est = DirectionSums()
    for window in slide([est], [entry(i, a, b) for i, (a, b) in enumerate(zip(u, d))], 60,
                        resum_every=40):
        with_d = [e for e in window if e.has_direction]
        if not with_d:
            assert math.isnan(est.mean_direction())
            continue
        uu = np.array([e.speed for e in with_d])
        dd = np.array([d[int(e.stamp)] for e in with_d])
        want = math.atan2(np.sum(uu * np.sin(dd)), np.sum(uu * np.cos(dd))) % (2 * math.pi)
        got = est.mean_direction()
        assert abs((got - want + math.pi) % (2 * math.pi) - math.pi) < 1e-9


def test_direction_is_nan_in_a_calm_and_without_a_vane():
    calm, blind = DirectionSums(), DirectionSums()
    for i in range(5):
        calm.add(entry(i, 0.0, 1.0))
        blind.add(entry(i, 7.0))
    assert math.isnan(calm.mean_direction()) and math.isnan(blind.mean_direction())


def test_coverage_finds_the_bin_of_the_median_interval_and_sums_the_pairs():
    rng = np.random.default_rng(3)
    dts = np.exp(rng.uniform(math.log(0.05), math.log(30.0), 2000))
    entries = [entry(float(i), 1.0, dt=float(dt), pair_dt=float(dt) if dt <= 3.0 and i else 0.0)
               for i, dt in enumerate(dts)]   # the first has no predecessor, so no pair
    cov = Coverage()
    window = []
    for e in entries:
        if len(window) == 150:
            old = window.pop(0)
            cov.evict(old, window[0])
        cov.add(e)
        window.append(e)
        bins = sorted(x.interval_bin for x in window)
        lower_median = bins[(len(bins) + 1) // 2 - 1]
        assert cov.median_interval() == interval_bin_centre(lower_median)
        # the oldest entry's pair left with its predecessor
        assert cov.pair_time == pytest.approx(sum(x.pair_dt for x in window[1:]), rel=1e-12)
    cov.resum(window)
    assert cov.pair_time == math.fsum(x.pair_dt for x in window[1:])


@pytest.mark.parametrize("dt", [0.001, 0.01, 0.1, 0.5, 1.0, 3.0, 600.0, 86400.0])
def test_interval_bins_are_eighth_octaves_from_one_millisecond(dt):
    idx = interval_bin(dt)
    assert 0 <= idx < INTERVAL_NBINS
    # the centre of an eighth of an octave is within a sixteenth of an octave of dt
    assert abs(math.log2(interval_bin_centre(idx) / dt)) <= 1 / 16 + 1e-12
    assert interval_bin(1e-6) == 0 and interval_bin(1e9) == INTERVAL_NBINS - 1


def test_moving_mean_is_the_mean_over_the_trailing_duration():
    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.01, 1.5, 3000))
    u = rng.uniform(0.0, 30.0, t.size)
    mm = MovingMean(3.0)
    for i in range(t.size):
        got = mm.add(float(t[i]), float(u[i]))
        inside = (t[: i + 1] > t[i] - 3.0)
        assert got == pytest.approx(u[: i + 1][inside].mean(), rel=1e-12)


def test_window_maximum_is_the_largest_value_stamped_after_the_cutoff():
    rng = np.random.default_rng(5)
    t = np.cumsum(rng.uniform(0.1, 2.0, 2000))
    v = rng.uniform(0.0, 10.0, t.size).round(1)   # ties
    v[rng.random(t.size) < 0.3] = math.nan        # samples that offer no candidate
    wm, apart = WindowMaximum(), WindowMaximum()
    assert math.isnan(wm.maximum())
    for i in range(t.size):
        cutoff = float(t[i]) - 20.0
        wm.add(float(t[i]), float(v[i]), cutoff)   # slides, then adds
        apart.evict_until(cutoff)
        if not math.isnan(v[i]):
            apart.add(float(t[i]), float(v[i]))
        inside = v[: i + 1][(t[: i + 1] > cutoff) & ~np.isnan(v[: i + 1])]
        want = inside.max() if inside.size else math.nan
        for est in (wm, apart):
            assert est.maximum() == want or (math.isnan(want) and math.isnan(est.maximum()))


def test_crossings_count_up_crossings_and_gusts_with_their_amplitudes():
    c = CrossingsAndGusts()
    devs = [-1.0, 1.0, 2.5, 0.5, -1.0, 0.0, 0.7, -0.2, -0.3]
    for i, d in enumerate(devs):
        c.add(float(i), d, paired=i > 0, cutoff=-100.0)
    # up-crossings at (0,1) and (4,5): 0 <= u' counts as above; gusts 2.5 and 0.7
    assert c.up_crossings() == 2
    assert c.mean_amplitude() == pytest.approx((2.5 + 0.7) / 2)
    c.add(9.0, 1.0, paired=True, cutoff=-100.0)   # a third up-crossing, the excursion open
    assert c.up_crossings() == 3 and c.mean_amplitude() == pytest.approx(1.6)
    c.add(10.0, -1.0, paired=False, cutoff=-100.0)  # a gap ends it without a gust
    c.add(11.0, 1.0, paired=True, cutoff=-100.0)
    c.add(12.0, -1.0, paired=True, cutoff=-100.0)
    assert c.mean_amplitude() == pytest.approx((2.5 + 0.7 + 1.0) / 3)
    # the first gust (keyed t = 0) and crossing leave the window with their earlier sample
    c.evict_until(0.0)
    assert c.up_crossings() == 3 and c.mean_amplitude() == pytest.approx((0.7 + 1.0) / 2)
    c.evict_until(100.0)
    assert c.up_crossings() == 0 and math.isnan(c.mean_amplitude())


def test_a_gust_whose_up_crossing_left_the_window_does_not_count():
    c = CrossingsAndGusts()
    c.add(0.0, -1.0, paired=False, cutoff=-10.0)
    c.add(1.0, 3.0, paired=True, cutoff=-9.0)      # up-crossing keyed t = 0
    c.add(20.0, -1.0, paired=True, cutoff=10.0)    # completes after its key left
    assert c.up_crossings() == 0 and math.isnan(c.mean_amplitude())


def test_rejection_log_counts_per_reason_and_keeps_a_window_of_recent_ones():
    log = RejectionLog(60.0, ("a", "b"))
    log.add("a", "first", -math.inf)   # before any time is known: counted, not recent
    assert log.total == 1 and len(log) == 0
    log.add("b", "second", 10.0)
    log.add("a", "third", 5.0)         # a reference never goes back
    assert log.counts == {"a": 2, "b": 1} and log.last_message == "third" and len(log) == 2
    log.add("b", "fourth", 71.0)       # the two at 10 s are more than 60 s old
    assert len(log) == 1
    log.evict_until(71.0)
    assert len(log) == 0 and log.total == 4
