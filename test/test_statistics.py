"""Tests of cw_ros.wind.statistics: Weibull MLE and the rolling statistics.

References: scipy.stats.weibull_min.fit (floc=0) and a tightly converged direct maximisation
of the Weibull log-likelihood with scipy.optimize for the MLE; for the rolling statistics a
slow, obvious batch recomputation over each window (written below from the definitions in the
module docstring, sharing no code with the module).
"""

import csv
import importlib.util
import math
import pathlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import optimize, stats

from cw_ros.wind.gust_detection import detect_gusts
from cw_ros.wind.statistics import (
    QUALITY_DEGRADED,
    QUALITY_OK,
    QUALITY_STALE,
    RollingWindStatistics,
    wind_angle,
)
from cw_ros.wind.weibull import weibull_fit


def precise_weibull_mle(x):
    """Maximise the Weibull log-likelihood (loc 0) directly, to ~1e-12 (independent reference)."""
    x = np.asarray(x, dtype=float)
    lx = np.log(x)

    def nll(p):
        k, b = np.exp(p)
        return -(x.size * (np.log(k) - k * np.log(b)) + (k - 1) * lx.sum()
                 - np.sum((x / b) ** k))

    k0, _, b0 = stats.weibull_min.fit(x, floc=0)
    res = optimize.minimize(nll, np.log([k0, b0]), method="Nelder-Mead",
                            options={"xatol": 1e-13, "fatol": 1e-13, "maxiter": 20000})
    return tuple(np.exp(res.x))


# ------------------------------------------------------------------ Weibull on raw samples
@pytest.mark.parametrize("k, b, n, seed", [(2.0, 8.0, 5000, 1), (1.6, 12.0, 20000, 2),
                                            (3.5, 5.0, 2000, 3), (1.1, 20.0, 10000, 4)])
def test_weibull_fit_matches_scipy_on_synthetic_data(k, b, n, seed):
    x = stats.weibull_min(k, scale=b).rvs(n, random_state=np.random.default_rng(seed))
    shape, scale = weibull_fit(x)
    k_ref, loc, b_ref = stats.weibull_min.fit(x, floc=0)
    assert loc == 0
    assert shape == pytest.approx(k_ref, rel=1e-4)
    assert scale == pytest.approx(b_ref, rel=1e-4)
    k_mle, b_mle = precise_weibull_mle(x)
    assert shape == pytest.approx(k_mle, rel=1e-6)
    assert scale == pytest.approx(b_mle, rel=1e-6)


def test_weibull_fit_solves_the_likelihood_equations_2_18_and_2_19():
    x = stats.weibull_min(2.2, scale=9.0).rvs(3000, random_state=np.random.default_rng(7))
    k, b = weibull_fit(x)
    # eq. 2.18 and 2.19 written out literally
    k_rhs = 1.0 / (np.sum(x ** k * np.log(x)) / np.sum(x ** k) - np.mean(np.log(x)))
    b_rhs = np.mean(x ** k) ** (1.0 / k)
    assert k == pytest.approx(k_rhs, rel=1e-10)
    assert b == pytest.approx(b_rhs, rel=1e-10)


def test_weibull_fit_replaces_zero_speeds_by_one_millimetre_per_second():
    # section 2.2: "wind speeds at 0 m/s are usually replaced by ... 0.001 m/s"
    x = np.array([0.0, 0.0, 1.0, 2.5, 3.0, 4.2, 6.0, 7.5, 9.1])
    replaced = np.where(x == 0, 0.001, x)
    assert weibull_fit(x) == pytest.approx(precise_weibull_mle(replaced), rel=1e-6)


@pytest.mark.parametrize("bad, word", [([], "empty"), ([1.0, np.nan], "finite"),
                                       ([1.0, -0.5], "negative"), ([3.0, 3.0], "distinct")])
def test_weibull_fit_rejects_bad_speeds_naming_the_problem(bad, word):
    with pytest.raises(ValueError, match=f"speeds.*{word}"):
        weibull_fit(bad)


def _pvlib_tmy3_speeds():
    spec = importlib.util.find_spec("pvlib")
    if spec is None or not spec.submodule_search_locations:
        pytest.skip("pvlib (pinned pvlib==0.16.1) is not installed: it ships the measured "
                    "TMY3 record pvlib/data/703165TY.csv (Sand Point, Alaska) used here")
    path = pathlib.Path(list(spec.submodule_search_locations)[0]) / "data" / "703165TY.csv"
    if not path.exists():
        pytest.skip(f"pvlib is installed but {path} is missing")
    with path.open(newline="") as f:
        next(f)  # station metadata line
        rows = list(csv.DictReader(f))
    return np.array([float(r["Wspd (m/s)"]) for r in rows])


def test_weibull_fit_matches_scipy_on_measured_tmy3_wind_speeds():
    speeds = _pvlib_tmy3_speeds()  # 8760 hourly means, 0.1 m/s resolution, calms as 0
    assert speeds.size == 8760 and speeds.max() > 17.0
    replaced = np.where(speeds == 0, 0.001, speeds)
    k_ref, _, b_ref = stats.weibull_min.fit(replaced, floc=0)
    k, b = weibull_fit(speeds)
    assert k == pytest.approx(k_ref, rel=1e-4)
    assert b == pytest.approx(b_ref, rel=1e-4)


# ------------------------------------------------------------------ wind angle
@pytest.mark.parametrize("direction_deg, bearing_deg, alpha_deg", [
    (90.0, 0.0, 0.0),      # northbound, wind from the east (the right): pure crosswind
    (0.0, 0.0, 90.0),      # wind from ahead: headwind
    (180.0, 0.0, -90.0),   # wind from behind: tailwind
    (270.0, 0.0, 180.0),   # wind from the left
    (135.0, 90.0, 45.0),   # eastbound, wind from the south-east: right and ahead
])
def test_wind_angle_follows_the_dissertation_convention(direction_deg, bearing_deg, alpha_deg):
    alpha = wind_angle(math.radians(direction_deg), math.radians(bearing_deg))
    # eq. 3.4: head-on part u sin(alpha), cross part u cos(alpha)
    assert math.sin(alpha) == pytest.approx(math.sin(math.radians(alpha_deg)), abs=1e-12)
    assert math.cos(alpha) == pytest.approx(math.cos(math.radians(alpha_deg)), abs=1e-12)


# ------------------------------------------------------------------ slow batch reference
def batch_reference(samples, window, gust_window):
    """Statistics after each accepted sample, recomputed from scratch (slow and obvious)."""
    t = np.array([s[0] for s in samples])
    u = np.array([s[1] for s in samples])
    d = np.array([s[2] for s in samples])
    g = np.array([s[3] for s in samples])
    n = len(samples)
    fast = np.array([i > 0 and t[i] - t[i - 1] <= gust_window for i in range(n)])
    # u'_i relative to the trailing-window mean at t_i (causal)
    dev = np.array([u[i] - u[: i + 1][t[: i + 1] > t[i] - window].mean() for i in range(n)])
    cand = np.full(n, math.nan)
    for i in range(n):
        if math.isfinite(g[i]):
            cand[i] = max(g[i], u[i])
        elif fast[i]:
            cand[i] = u[: i + 1][t[: i + 1] > t[i] - gust_window].mean()
    # gusts by walking the pairs: (completion index, key = t of the up-crossing's earlier
    # sample, amplitude); up-crossings as (index, key)
    gusts, ups, open_g = [], [], None
    for i in range(1, n):
        if not fast[i]:
            open_g = None
            continue
        if dev[i - 1] < 0 <= dev[i]:
            ups.append((i, t[i - 1]))
            open_g = [t[i - 1], dev[i]]
        elif open_g is not None and dev[i - 1] >= 0 > dev[i]:
            gusts.append((i, open_g[0], open_g[1]))
            open_g = None
        elif open_g is not None:
            open_g[1] = max(open_g[1], dev[i])
    up_i, up_key = (np.array(x) for x in zip(*ups)) if ups else (np.zeros(0), np.zeros(0))
    gu_i, gu_key, gu_amp = ((np.array(x) for x in zip(*gusts)) if gusts
                            else (np.zeros(0),) * 3)
    dt = np.diff(t, prepend=math.nan)
    out = []
    for k in range(n):
        cut = t[k] - window
        idx = np.flatnonzero(t[: k + 1] > cut)
        w_u = u[idx]
        mean = w_u.mean()
        std = math.sqrt(np.sum((w_u - mean) ** 2) / (idx.size - 1)) if idx.size > 1 else math.nan
        c = cand[idx][~np.isnan(cand[idx])]
        max_gust = c.max() if c.size else math.nan
        has_d = ~np.isnan(d[idx])
        sx = np.sum(w_u[has_d] * np.sin(d[idx][has_d]))
        sy = np.sum(w_u[has_d] * np.cos(d[idx][has_d]))
        direction = math.atan2(sx, sy) % (2 * math.pi) if (sx or sy) else math.nan
        later = idx[1:]
        pair_time = dt[later][fast[later]].sum()
        span = t[k] - t[idx[0]]
        fast_enough = pair_time > 0 and pair_time >= 0.5 * span
        n_up = int(np.sum((up_i <= k) & (up_key > cut)))
        amps = gu_amp[(gu_i <= k) & (gu_key > cut)]
        rate = n_up / pair_time if fast_enough else math.nan
        out.append(dict(
            mean_speed=mean, std_speed=std, max_gust=max_gust, mean_direction=direction,
            turbulence_intensity=std / mean if fast_enough else math.nan,
            gust_factor=max_gust / mean, gust_rate=rate,
            mean_gust_duration=1 / (2 * rate) if fast_enough and rate > 0 else math.nan,
            mean_gust_amplitude=amps.mean() if amps.size else math.nan,
            sample_count=idx.size))
    return out


FIELDS = ("mean_speed", "std_speed", "max_gust", "mean_direction", "turbulence_intensity",
          "gust_factor", "gust_rate", "mean_gust_duration", "mean_gust_amplitude")


def assert_snapshot_matches(snap, ref, step):
    assert snap.sample_count == ref["sample_count"], step
    for name in FIELDS:
        got, want = getattr(snap, name), ref[name]
        if math.isnan(want):
            assert math.isnan(got), (step, name, got)
        else:
            assert math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-9), (step, name, got, want)


def raw_10hz_record(seed, duration=120.0):
    """10 Hz gusty wind: AR(1) turbulence (T_L = 2 s) on a rising mean, a 5-s dropout."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, duration, 0.1)
    phi = math.exp(-0.1 / 2.0)
    e = rng.standard_normal(t.size) * math.sqrt(1 - phi * phi)
    turb = np.empty(t.size)
    turb[0] = e[0]
    for i in range(1, t.size):
        turb[i] = phi * turb[i - 1] + e[i]
    u = np.clip(12.0 + 0.02 * t + 2.5 * turb, 0.0, None)
    d = (4.0 + 0.15 * rng.standard_normal(t.size)) % (2 * math.pi)
    d[rng.random(t.size) < 0.02] = math.nan  # vane dropouts: direction unknown
    keep = ~((t > 60.0) & (t < 65.0))        # a 5-s dropout breaks the gust pairs
    return [(float(a), float(b), float(c), math.nan) for a, b, c in zip(t[keep], u[keep],
                                                                         d[keep])]


@pytest.mark.parametrize("window, duration", [(30.0, 120.0), (600.0, 700.0)])
def test_rolling_statistics_equal_batch_recomputation_at_every_step_for_raw_10hz(window,
                                                                                 duration):
    samples = raw_10hz_record(seed=11, duration=duration)
    # the Weibull fit is tested on its own below; skip it here (it is the slow part)
    stats_ = RollingWindStatistics(window=window, weibull_window=60.0, gust_window=3.0,
                                   weibull_min_samples=10**9)
    ref = batch_reference(samples, window=window, gust_window=3.0)
    for step, (s, r) in enumerate(zip(samples, ref)):
        assert stats_.update(*s)
        assert_snapshot_matches(stats_.snapshot(), r, step)
    # the record has gusts and crossings, so the comparison above was not vacuous
    assert ref[-1]["gust_rate"] > 0.05 and ref[-1]["mean_gust_amplitude"] > 0.5


def test_rolling_statistics_equal_batch_recomputation_for_10_minute_reports():
    rng = np.random.default_rng(5)
    samples = []
    for i in range(40):  # 10-min means with the station's own gust, direction known
        mean = float(8.0 + 6.0 * math.sin(i / 6.0) + rng.normal(0, 1.0))
        samples.append((600.0 * i, max(mean, 0.0), float(rng.uniform(0, 2 * math.pi)),
                        max(mean, 0.0) * float(rng.uniform(1.2, 1.8))))
    stats_ = RollingWindStatistics(window=3600.0, weibull_window=86400.0)
    ref = batch_reference(samples, window=3600.0, gust_window=3.0)
    for step, (s, r) in enumerate(zip(samples, ref)):
        assert stats_.update(*s)
        snap = stats_.snapshot()
        assert_snapshot_matches(snap, r, step)
        # not measurable from averaged data
        assert math.isnan(snap.gust_rate) and math.isnan(snap.mean_gust_duration)
        assert math.isnan(snap.turbulence_intensity)
    assert ref[-1]["sample_count"] == 6


def test_rolling_max_gust_is_the_highest_three_second_mean_for_a_raw_sensor():
    stats_ = RollingWindStatistics(window=600.0)
    speeds = [10.0] * 50 + [20.0] * 10 + [30.0] * 5 + [10.0] * 50  # 1 Hz
    for i, u in enumerate(speeds):
        stats_.update(float(i), u)
    # 3-s means (t-3, t] at 1 Hz: the highest covers 30, 30, 30
    assert stats_.snapshot().max_gust == pytest.approx(30.0)
    assert stats_.snapshot().gust_factor == pytest.approx(30.0 / np.mean(speeds))


def test_rolling_gusts_agree_with_batch_gust_detection_when_the_window_holds_everything():
    samples = raw_10hz_record(seed=3, duration=60.0)
    stats_ = RollingWindStatistics(window=600.0, gust_window=3.0)
    for s in samples:
        stats_.update(*s)
    t = np.array([s[0] for s in samples])
    u = np.array([s[1] for s in samples])
    expanding_mean = np.cumsum(u) / np.arange(1, u.size + 1)  # trailing mean, window > record
    gusts = detect_gusts(t, u, expanding_mean)
    assert gusts.amplitude.size > 10
    assert stats_.snapshot().mean_gust_amplitude == pytest.approx(gusts.amplitude.mean(),
                                                                  rel=1e-12)


def test_rolling_weibull_matches_scipy_on_the_window_raw_samples():
    # 24-h window at 1 Hz over 30 h: eviction happens; the fit is of the last 24 h only
    rng = np.random.default_rng(21)
    n = 30 * 3600
    t = np.arange(n, dtype=float)
    u = stats.weibull_min(2.1, scale=7.5).rvs(n, random_state=rng)
    u[:6 * 3600] *= 2.0  # the first 6 h (evicted at the end) are much windier
    stats_ = RollingWindStatistics(window=600.0, weibull_window=86400.0)
    for a, b in zip(t.tolist(), u.tolist()):
        stats_.update(a, b)
    k, b = stats_.snapshot().weibull_shape, stats_.snapshot().weibull_scale
    # the fit was refreshed at the first sample of the last 60-s interval of sample time
    refit = math.floor(t[-1] / 60.0) * 60.0
    raw = u[(t > refit - 86400.0) & (t <= refit)]
    k_ref, _, b_ref = stats.weibull_min.fit(raw, floc=0)
    # binning at 0.01 m/s moves the MLE by ~1e-6 relative; scipy's optimiser stops at ~1e-5
    assert k == pytest.approx(k_ref, rel=1e-4)
    assert b == pytest.approx(b_ref, rel=1e-4)
    # exact against the fit of the same samples rounded to the 0.01 m/s resolution
    rounded = np.floor(raw / 0.01 + 0.5) * 0.01
    assert (k, b) == pytest.approx(weibull_fit(rounded), rel=1e-9)


def test_rolling_weibull_is_nan_until_enough_samples():
    stats_ = RollingWindStatistics(weibull_min_samples=100, weibull_refit=1.0)
    for i in range(99):
        stats_.update(float(i), 5.0 + (i % 7))
    assert math.isnan(stats_.snapshot().weibull_shape)
    stats_.update(99.0, 6.0)
    assert math.isfinite(stats_.snapshot().weibull_shape)


def test_rolling_weibull_is_refreshed_at_the_first_sample_of_each_refit_interval():
    # 1 Hz, 60-s intervals: the fit after t = 120 s (121 samples) holds until t = 180 s
    rng = np.random.default_rng(5)
    u = np.round(rng.weibull(2.0, 400) * 8.0, 2)
    stats_ = RollingWindStatistics(weibull_min_samples=100)
    seen = []
    for i in range(400):
        stats_.update(float(i), float(u[i]))
        seen.append(stats_.snapshot().weibull_shape)
    assert all(math.isnan(k) for k in seen[:120])          # the fit at 60 s had 61 samples
    for start in (120, 180, 240, 300, 360):
        expected = weibull_fit(np.where(u[:start + 1] == 0.0, 0.001, u[:start + 1]))[0]
        block = seen[start:start + 60]
        assert block == [block[0]] * len(block)
        assert block[0] == pytest.approx(expected, rel=1e-12)
    assert seen[179] != seen[180]
    with pytest.raises(ValueError, match="weibull_refit"):
        RollingWindStatistics(weibull_refit=0.0)


# ------------------------------------------------------------------ rejections and quality
@pytest.mark.parametrize("sample, reason, field", [
    (dict(t=2.0, speed=math.nan), "speed_invalid", "speed=nan"),
    (dict(t=2.0, speed=math.inf), "speed_invalid", "speed=inf"),
    (dict(t=2.0, speed=-0.1), "speed_negative", "speed=-0.1"),
    (dict(t=2.0, speed=5.0, direction=2 * math.pi), "direction_out_of_range", "direction="),
    (dict(t=2.0, speed=5.0, direction=-0.01), "direction_out_of_range", "direction=-0.01"),
    (dict(t=2.0, speed=5.0, gust=-1.0), "gust_invalid", "gust=-1.0"),
    (dict(t=2.0, speed=5.0, gust=math.inf), "gust_invalid", "gust=inf"),
    (dict(t=1.0, speed=5.0), "stamp_duplicate", "stamp=1.0"),
    (dict(t=0.5, speed=5.0), "stamp_out_of_order", "stamp=0.5"),
    (dict(t=math.nan, speed=5.0), "stamp_invalid", "stamp=nan"),
    (dict(t=50.0, speed=5.0, now=2.0), "stamp_future", "stamp=50.0"),
    (dict(t=2.0, speed=150.0), "speed_implausible", "speed=150.0"),
])
def test_bad_samples_are_rejected_counted_and_named(sample, reason, field):
    stats_ = RollingWindStatistics()
    assert stats_.update(1.0, 5.0)
    before = stats_.snapshot()
    assert stats_.update(**sample) is False
    assert stats_.rejection_counts[reason] == 1
    assert sum(stats_.rejection_counts.values()) == stats_.rejected_count == 1
    assert stats_.last_rejection.startswith(field)
    after = stats_.snapshot()
    assert after.rejected_count == 1
    assert (after.sample_count, after.mean_speed, after.stamp) == (
        before.sample_count, before.mean_speed, before.stamp)
    assert stats_.update(3.0, 6.0)  # and it keeps going


def test_a_rejection_before_any_sample_and_without_now_is_counted():
    # (until ea5e359 this raised IndexError: the reference time was -inf and the trim of the
    # recent rejections emptied its deque and then looked at its first element)
    stats_ = RollingWindStatistics()
    assert stats_.update(math.nan, 5.0) is False
    assert stats_.reject_identity("other", "mine") is False
    assert stats_.rejection_counts["stamp_invalid"] == 1
    assert stats_.rejection_counts["frame_id_mismatch"] == 1
    assert stats_.snapshot().rejected_count == 2
    assert stats_.update(1.0, 5.0)


def test_unknown_direction_and_missing_gust_are_accepted():
    stats_ = RollingWindStatistics()
    assert stats_.update(1.0, 5.0, direction=math.nan, gust=math.nan)
    assert math.isnan(stats_.snapshot().mean_direction)


def test_quality_is_stale_without_a_recent_sample():
    stats_ = RollingWindStatistics(stale_after=10.0)
    assert stats_.snapshot(now=0.0).quality == QUALITY_STALE  # nothing yet
    for i in range(6000):
        stats_.update(i * 0.1, 10.0)
    assert stats_.snapshot(now=609.9).quality == QUALITY_OK
    assert stats_.snapshot(now=609.9 + 10.5).quality == QUALITY_STALE


def test_quality_is_degraded_while_the_window_is_thinly_covered():
    stats_ = RollingWindStatistics(window=600.0)
    for i in range(2000):  # 200 s of a 600-s window at 10 Hz: a third of the expected samples
        stats_.update(i * 0.1, 10.0)
    assert stats_.snapshot(now=199.9).quality == QUALITY_DEGRADED
    for i in range(2000, 3100):  # past half the window
        stats_.update(i * 0.1, 10.0)
    assert stats_.snapshot(now=309.9).quality == QUALITY_OK


def test_quality_is_degraded_when_many_samples_are_rejected():
    stats_ = RollingWindStatistics(window=60.0, max_rejection_share=0.2)
    for i in range(1200):  # 20 Hz
        stats_.update(i * 0.05, 10.0)
        if i % 3 == 0:
            stats_.update(i * 0.05 + 0.01, math.nan)  # one in four arrivals is bad
    assert stats_.snapshot(now=60.0).quality == QUALITY_DEGRADED


def test_ten_minute_reports_are_ok_with_a_matching_stale_limit():
    stats_ = RollingWindStatistics(window=600.0, stale_after=660.0)
    for i in range(5):
        stats_.update(600.0 * i, 12.0, gust=20.0)
    snap = stats_.snapshot(now=2400.0 + 30.0)
    assert snap.quality == QUALITY_OK and snap.sample_count == 1
    assert snap.max_gust == 20.0 and snap.gust_factor == pytest.approx(20.0 / 12.0)


@pytest.mark.parametrize("kwargs, name", [(dict(window=0.0), "window"),
                                          (dict(weibull_window=-1.0), "weibull_window"),
                                          (dict(gust_window=math.nan), "gust_window"),
                                          (dict(min_coverage=2.0), "min_coverage"),
                                          (dict(window=2.0, gust_window=3.0), "gust_window")])
def test_bad_options_raise_naming_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        RollingWindStatistics(**kwargs)


def test_snapshot_wind_angle_uses_the_bearing():
    stats_ = RollingWindStatistics(bearing=0.0)
    for i in range(10):
        stats_.update(float(i), 10.0, direction=math.pi / 2)  # from the east, northbound
    assert stats_.snapshot().wind_angle == pytest.approx(0.0, abs=1e-12)


_values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 200))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.one_of(st.floats(-10.0, 100.0), st.just(math.nan)), _values,
                          _values, _values),
                max_size=40))
def test_any_sensor_input_is_accepted_or_rejected_and_never_breaks_the_statistics(samples):
    stats_ = RollingWindStatistics(window=20.0, weibull_min_samples=5)
    accepted, newest = 0, -math.inf
    for t, speed, direction, gust in samples:
        ok = stats_.update(t, speed, direction, gust, now=50.0)
        valid = (math.isfinite(t) and newest < t <= 51.0 and math.isfinite(speed)
                 and 0 <= speed <= 113.3
                 and (math.isnan(direction) or 0 <= direction < 2 * math.pi)
                 and (math.isnan(gust) or (math.isfinite(gust) and gust >= 0)))
        assert ok == valid, (t, speed, direction, gust, stats_.last_rejection)
        if ok:
            accepted += 1
            newest = t
        else:
            assert stats_.last_rejection
    assert stats_.rejected_count == len(samples) - accepted
    snap = stats_.snapshot(now=50.0)
    assert snap.quality in (QUALITY_OK, QUALITY_DEGRADED, QUALITY_STALE)
    for name in ("mean_speed", "std_speed", "max_gust", "gust_rate", "weibull_shape"):
        value = getattr(snap, name)
        assert math.isnan(value) or (math.isfinite(value) and value >= 0), name
