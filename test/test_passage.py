"""cw_ros.wind.passage: the fitted storm passage against the storm model's own geometry, the
window's turbulence against a direct loop, and the predictive distribution of a correctly
specified passage against the realised values (PIT)."""

import math

import numpy as np
import pytest

from cw_ros.wind.passage import StormPassage, _moving_noise
from cw_ros.wind.storm import fixed_site_history


def test_fit_finds_the_closest_approach_of_a_holland_storm():
    """Reference: cw_ros.wind.storm (eq. 6.1-6.7): a storm 40 km north of the site moving
    east at 20 m/s passes at t = 3600 s, tau = d / v = 2000 s; the direction at the site turns
    as atan((t - t_c) / tau).  The fit to 60 min of the mean direction with 0.02 rad of noise,
    made at t = 4200 s, puts the posterior's t_c within two grid steps (120 s) of -600 s and
    tau within 10 % of 2000 s; the side is the storm's (+1 here: the direction turns
    clockwise, the bearing from the centre anticlockwise in the north)."""
    t = np.arange(0.0, 7200.0, 60.0)
    u, direction = fixed_site_history(t, (0.0, 0.0), (-20.0 * 3600.0, 40e3), (20.0, 0.0))
    rng = np.random.default_rng(1)
    now, n = 70, 60
    log_u = np.log(u[now - n:now + 1]) + 0.02 * rng.standard_normal(n + 1)
    theta = np.unwrap(direction)[now - n:now + 1] + 0.02 * rng.standard_normal(n + 1)
    model = StormPassage.fit(60.0 * np.arange(-n, 1), log_u, theta, 0.0, 30)
    tc = float(model.weights @ model.t_c)
    tau = math.exp(float(model.weights @ np.log(model.tau)))
    assert abs(tc - (-600.0)) <= 120.0, tc
    assert tau == pytest.approx(2000.0, rel=0.1)
    assert float(model.weights @ model.side) > 0.99


def test_fit_refuses_a_short_history_or_no_value_now():
    x = 60.0 * np.arange(-20, 1)
    assert StormPassage.fit(x, np.zeros(21), np.zeros(21), 600.0, 30) is None
    x = 60.0 * np.arange(-100, 1)
    y = np.zeros(101)
    y[-1] = math.nan
    assert StormPassage.fit(x, y, np.zeros(101), 600.0, 30) is None


def test_moving_noise_is_the_mean_of_the_window_by_a_direct_loop():
    """The value at future step t is the mean of the last m period values: the m - 1 still in
    the window at T (each the last residual) and the new ones, scale sqrt(m) N."""
    rng = np.random.default_rng(3)
    m, paths, steps = 10, 4, 25
    last, scale = rng.standard_normal(paths), rng.uniform(0.5, 2.0, paths)
    normals = rng.standard_normal((paths, steps))
    got = _moving_noise(last, scale, normals, m)
    for p in range(paths):
        window = [last[p]] * (m - 1)
        for t in range(steps):
            window.append(scale[p] * math.sqrt(m) * normals[p, t])
            assert got[p, t] == pytest.approx(np.mean(window[-m:]), rel=1e-12, abs=1e-12)


def test_pit_of_a_correctly_specified_passage_is_flat():
    """Series that are what the model assumes: the direction and ln u of a passage (t_c, tau
    drawn for each case) plus the 10-min mean of independent 60-s period values.  The PIT of
    the realised values at +10, +30 and +60 min among the paths is uniform (Dawid 1984):
    each fifth of [0, 1] holds 0.2 of 150 cases within +-0.1."""
    rng = np.random.default_rng(7)
    m, n, paths = 10, 120, 400
    pits = {10: [], 30: [], 60: []}
    for case in range(150):
        tc, tau = rng.uniform(-1800.0, 2400.0), math.exp(rng.uniform(math.log(1200.0),
                                                                     math.log(6000.0)))
        side = 1.0 if case % 2 else -1.0
        x = 60.0 * np.arange(-n, 61)
        centre = x - 300.0
        q = (centre - tc) / tau
        s_u, s_d = 0.03, 0.04
        periods = rng.standard_normal((2, x.size + m - 1))
        noise = [np.convolve(p, np.ones(m) / m, mode="valid") * math.sqrt(m) for p in periods]
        log_u = 3.0 - 0.3 * np.log1p(q * q) + s_u * noise[0]
        theta = 1.0 + side * np.arctan(q) + s_d * noise[1]
        model = StormPassage.fit(x[:n + 1], log_u[:n + 1], theta[:n + 1], 600.0, 30)
        r = np.random.default_rng(case)
        u_p, d_p = model.simulate(60, 60.0, r.standard_normal((paths, 60)),
                                  r.standard_normal((paths, 60)),
                                  r.uniform(1e-12, 1.0, (paths, 3)),
                                  r.standard_normal((paths, 3)))
        for h in pits:
            pits[h].append(((u_p[:, h - 1] < log_u[n + h]).mean(),
                            (d_p[:, h - 1] < theta[n + h]).mean()))
    for h, v in pits.items():
        v = np.array(v)
        for j in (0, 1):
            hist = np.histogram(v[:, j], bins=5, range=(0.0, 1.0))[0] / len(v)
            assert np.all(np.abs(hist - 0.2) <= 0.1), (h, j, hist)


@pytest.mark.parametrize("k_now, rises", [(35, True), (85, False)])
def test_the_passage_forecaster_sees_a_storm_coming_and_going(k_now, rises):
    """``model="passage"`` through the forecaster: the storm of the fit test above, scaled by
    0.45 so that its mean (both anemometers, 1 % noise) crosses the wyoming scheme's 13.4 m/s
    at t = 3000 s.  At t = 2100 s (11.9 m/s, rising) the rise within 30 min is what happens:
    forecast above 0.8; at t = 5100 s (11.9 m/s again, falling) nothing rises: below 0.05."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).parent))
    from test_forecast import _wyoming_forecaster, snapshot

    from cw_ros.warning.forecast import ForecastSettings
    t = np.arange(0.0, 4 * 3600.0, 60.0)
    u, direction = fixed_site_history(t, (0.0, 0.0), (-20.0 * 3600.0, 40e3), (20.0, 0.0))
    u = 0.45 * u
    assert (np.max(u[k_now + 1:k_now + 31]) > 13.4) == rises and u[k_now] < 13.4
    f = _wyoming_forecaster(ForecastSettings(model="passage", n_paths=2000, seed=4))
    rng = np.random.default_rng(2)
    for k in range(k_now + 1):
        m = u[k] * math.exp(0.01 * rng.standard_normal())
        for a in ("pier4_mast", "abutment_west"):
            f.add_statistics(a, snapshot(t[k], m, direction=float(direction[k])))
    for c in f.site.class_names:
        f.set_level(c, 0)
    forecast = f.forecast(t[k_now])
    p30 = forecast.classes[0].rise_probability[forecast.horizons.index(1800.0)]
    assert (p30 > 0.8) if rises else (p30 < 0.05), p30
