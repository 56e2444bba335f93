"""cw_ros.warning.forecast_pool: the pooled forecast against the exponential weights computed
here from the members' own forecasts and the published levels."""

import dataclasses
import math
import pathlib

import numpy as np
import pytest

from cw_ros.warning.forecast import ForecastSettings, WarningForecaster
from cw_ros.warning.forecast_pool import (LEARNING_RATE, MEMBERS, PooledForecaster,
                                          make_forecaster)
from cw_ros.warning.site import load_site
from cw_ros.wind.statistics import WindSnapshot

ROOT = pathlib.Path(__file__).resolve().parents[1]
SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"
SETTINGS = ForecastSettings(period=600.0, step=600.0, horizons=(600.0, 1800.0),
                            max_horizon=1800.0, history=600.0 * 40, min_points=30, n_paths=200,
                            seed=5, model="pool")
THRESHOLD = 13.4      # wyoming ADVISORY above 13.4 m/s (cw_ros.warning.policies)


def snapshot(stamp, mean, direction=math.radians(152.0)):
    return WindSnapshot(0, 600.0, 600, 0, mean, 0.15 * mean, 0.15, mean * 1.5, 1.5, direction,
                        0.0, 2.0, mean, 0.3, 2.0, 3.0, stamp)


def _site():
    return dataclasses.replace(load_site(SITE), policy="wyoming")


def _record(n=90, seed=2):
    """ln u0 oscillating about the threshold (a 2-h period, amplitude 0.15, noise 0.03), so
    that the class rises and lifts and the two members differ (the damped trend carries the
    slope past each turn; the bootstrap does not); and the levels the test publishes: 1 above
    the threshold, else 0, for every class."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    y = (math.log(THRESHOLD) - 0.05 + 0.15 * np.sin(2 * np.pi * k / 12)
         + 0.03 * rng.standard_normal(n))
    u = np.exp(y)
    return u, (u > THRESHOLD).astype(int)


def _drive(forecasters, u, levels, site):
    """Feed every forecaster the same inputs; their forecasts at every step from the 35th."""
    out = []
    for k in range(len(u)):
        t = k * SETTINGS.period
        for f in forecasters:
            for a in site.anemometers:
                f.add_statistics(a.id, snapshot(t, u[k]))
            for c in site.class_names:
                f.set_level(c, int(levels[k]))
        if k >= 35:
            out.append([f.forecast(t) for f in forecasters])
    return out


def test_the_pool_is_the_exponentially_weighted_mean_of_its_members():
    """Rise probabilities per horizon and lifting times (with the longest horizon's weights).
    Reference: each member run alone on the same inputs; outcomes from the published
    levels (a rise above the level at T within (T, T + h]); losses (p - y)^2 period / h of the
    forecasts whose window closed; weights exp(-eta L) normalised (Cesa-Bianchi & Lugosi 2006,
    section 3.3)."""
    site = _site()
    u, levels = _record()
    pool = PooledForecaster(site, {}, settings=SETTINGS)
    alone = [WarningForecaster(site, {}, settings=dataclasses.replace(SETTINGS, model=m))
             for m in MEMBERS]
    made = _drive([pool, *alone], u, levels, site)
    start = 35
    moved = lifted = 0
    for i, (pooled, *members) in enumerate(made):
        k = start + i
        for j, c in enumerate(site.class_names):
            for hj, h in enumerate(SETTINGS.horizons):
                steps = int(h / SETTINGS.period)
                loss = np.zeros(len(MEMBERS))
                for i2 in range(i):
                    k2 = start + i2
                    if k2 + steps > k:
                        continue
                    p = [made[i2][1 + m].classes[j].rise_probability[hj]
                         for m in range(len(MEMBERS))]
                    if any(math.isnan(x) for x in p):
                        continue
                    y = float(levels[k2 + 1:k2 + steps + 1].max() > levels[k2])
                    loss += (np.array(p) - y) ** 2 * SETTINGS.period / h
                w = np.exp(-LEARNING_RATE * (loss - loss.min()))
                w /= w.sum()
                p_now = np.array([m.classes[j].rise_probability[hj] for m in members])
                expected = float(w @ p_now)
                assert pooled.classes[j].rise_probability[hj] == pytest.approx(
                    expected, abs=1e-12), (k, c, h)
                if i == len(made) - 1:
                    weights = pool.weights(c, h)
                    assert [weights[m] for m in MEMBERS] == pytest.approx(w.tolist(), abs=1e-12)
                    moved += abs(w[0] - 0.5) > 0.01
            # lifting: the members' quantiles averaged with the longest horizon's weights
            # (the last w), inf wherever a member says inf
            for field in ("lift_time", "lift_time_lower", "lift_time_upper",
                          "lift_probability"):
                values = np.array([getattr(m.classes[j], field) for m in members])
                got = getattr(pooled.classes[j], field)
                if np.isnan(values).any():
                    continue
                if np.isinf(values).any():
                    assert math.isinf(got)
                else:
                    assert got == pytest.approx(float(w @ values), abs=1e-9), (k, c, field)
                    lifted += 1
    assert moved > 0, "the weights never left 1/2: the test did not test the weighting"
    assert lifted > 0, "no finite lifting time was pooled"
    assert levels[start:].min() == 0 and levels[start:].max() == 1   # rises and lifts


def test_make_forecaster_and_the_plain_forecaster_refuse_to_mix_up_the_pool():
    site = _site()
    assert isinstance(make_forecaster(site, {}, settings=SETTINGS), PooledForecaster)
    assert isinstance(make_forecaster(site, {}, settings=dataclasses.replace(
        SETTINGS, model="bootstrap")), WarningForecaster)
    with pytest.raises(ValueError, match="model pool"):
        WarningForecaster(site, {}, settings=SETTINGS)
    u, levels = _record(40)
    forecast = _drive([make_forecaster(site, {}, settings=SETTINGS)], u, levels, site)[0][0]
    assert forecast.model.startswith("pool of structural, bootstrap weighted by their Brier")
    assert "mean weights 10 min 0.50/0.50; 30 min 0.50/0.50" in forecast.model
