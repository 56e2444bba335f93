"""cw_ros.warning.forecast and cw_ros.batch.forecast: the fitted model against known
coefficients and a closed-form one-step probability, the scores against their formulas, the
forecast's skill and calibration on the shipped and synthetic storms (issue 12, item 3 and 4),
and the live node's forecasts equal to the offline ones across processes."""

import dataclasses
import math
import pathlib

import numpy as np
import pytest
from scipy import stats

from cw_ros.batch.forecast import backtest, score, wilson
from cw_ros.warning.forecast import (DAMPED_ALPHAS, DAMPED_BETA_FRACTIONS, DAMPED_PHIS,
                                     ARModel, DampedTrend, ForecastScheduler, ForecastSettings,
                                     WarningForecaster, innovation_correlation, raw_levels)
from cw_ros.warning.site import load_site
from cw_ros.wind.statistics import WindSnapshot

ROOT = pathlib.Path(__file__).resolve().parents[1]
SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"
STORM = ROOT / "data" / "demo_storm"


def snapshot(stamp, mean, gust_factor=1.5, direction=math.radians(152.0)):
    return WindSnapshot(0, 600.0, 600, 0, mean, 0.15 * mean, 0.15, mean * gust_factor,
                        gust_factor, direction, 0.0, 2.0, mean, 0.3, 2.0, 3.0, stamp)


def test_fit_recovers_the_coefficients_of_a_simulated_arima_2_1_0():
    """Reference: the generating coefficients; tolerance four standard errors of the fit."""
    rng = np.random.default_rng(7)
    a, s, n = np.array([0.5, 0.2]), 0.01, 4000
    d = np.zeros(n)
    for t in range(2, n):
        d[t] = a[0] * d[t - 1] + a[1] * d[t - 2] + s * rng.standard_normal()
    y = math.log(15.0) + np.cumsum(d)
    model = ARModel.fit(y, 2, 30)
    se = np.sqrt(np.diag(model.covariance))
    assert np.all(np.abs(model.coefficients - a) < 4 * se), (model.coefficients, se)
    assert model.sigma == pytest.approx(s, rel=0.05)


def test_fit_refuses_a_short_or_gappy_history():
    assert ARModel.fit(np.log(np.linspace(10, 12, 20)), 2, 30) is None
    y = np.log(np.linspace(10, 20, 200))
    y[-1] = math.nan
    assert ARModel.fit(y, 2, 30) is None


def test_raw_levels_take_the_highest_level_reached():
    reach = (math.nan, 13.4, math.nan, 17.9)
    assert raw_levels(np.array([10.0, 13.4, 15.0, 18.0]), reach).tolist() == [0, 1, 1, 3]


def _wyoming_forecaster(settings):
    site = dataclasses.replace(load_site(SITE), policy="wyoming")
    return WarningForecaster(site, {}, settings=settings)


def test_one_step_rise_probability_of_the_arima_model_equals_the_closed_form():
    """With one grid step the rise is one step of the posterior predictive of a linear
    regression under the flat prior p(a, s^2) ~ 1/s^2: Student's t with the fit's residual
    degrees of freedom, centre m (the fitted one-step mean) and scale^2 = s^2 + x' Cov(a) x
    (innovation plus the coefficients' sampling spread; Gelman et al., Bayesian data analysis,
    3rd ed., section 14.2), so P = 1 - T_dof((ln r - m) / scale).  Reference: scipy.stats.t;
    tolerance four Monte Carlo errors.  A short history (40 rows, 38 degrees of freedom) so
    that t and normal differ in the tail."""
    # calibration=(): the raw Monte Carlo probability is what the closed form gives (the
    # recalibration on top is checked by its own test below)
    settings = ForecastSettings(period=600.0, step=600.0, horizons=(600.0,), max_horizon=600.0,
                                history=600.0 * 42, min_points=30, n_paths=40000, seed=3,
                                calibration=(), model="arima", correlation=1.0)
    f = _wyoming_forecaster(settings)
    rng = np.random.default_rng(11)
    dy = [0.0, 0.0]
    for k in range(200):
        dy.append(0.4 * dy[-1] + 0.1 * dy[-2] + 0.05 * rng.standard_normal())
    # the last mean 0.06 below the threshold in ln u (about one innovation): the tail
    # where Student's t and the normal differ by several Monte Carlo errors
    y = np.cumsum(dy[2:])
    y += math.log(13.4) - 0.06 - y[-1]
    for k in range(200):
        for a in ("pier4_mast", "abutment_west"):
            f.add_statistics(a, snapshot(k * 600.0, math.exp(y[k])))
    for c in f.site.class_names:
        f.set_level(c, 0)
    forecast = f.forecast(199 * 600.0)
    grid = np.array([f._series["pier4_mast"].bins[k][0] for k in range(199 - 42, 200)])
    model = ARModel.fit(grid, 2, 30)
    assert model.dof == 38
    x = model.last[1]
    mean = grid[-1] + model.coefficients @ x
    scale = math.sqrt(model.sigma ** 2 + x @ model.covariance @ x)
    threshold = (math.log(13.4) - mean) / scale            # wyoming ADVISORY > 13.4 m/s
    exact = 1 - stats.t.cdf(threshold, model.dof)
    normal = 1 - stats.norm.cdf(threshold)
    p = forecast.classes[0].rise_probability[0]
    tolerance = 4 * math.sqrt(exact * (1 - exact) / settings.n_paths) + 1e-9
    assert abs(p - exact) < tolerance, (p, exact, normal)


def _damped_reference(y):
    """The damped trend's one-step errors, final state and SSE per (alpha, beta, phi), by
    plain loops (the slow obvious version of DampedTrend.fit: Hyndman et al. 2008, table 2.3,
    start from the least-squares line through the first ten values, scipy.stats.linregress)."""
    line = stats.linregress(np.arange(10), y[:10])
    out = []
    for alpha in DAMPED_ALPHAS:
        for fraction in DAMPED_BETA_FRACTIONS:
            for phi in DAMPED_PHIS:
                beta = alpha * fraction
                level, slope, sse = line.intercept, line.slope, 0.0
                for value in y[1:]:
                    e = value - (level + phi * slope)
                    sse += e * e
                    level, slope = level + phi * slope + alpha * e, phi * slope + beta * e
                out.append((alpha, beta, phi, level, slope, sse))
    return out


def test_damped_trend_fit_equals_the_plain_recursion():
    rng = np.random.default_rng(4)
    y = np.cumsum(0.01 + 0.02 * rng.standard_normal(120))
    model = DampedTrend.fit(y, 30)
    reference = np.array(_damped_reference(y))
    order = np.lexsort((model.phi, model.beta, model.alpha))
    mine = np.column_stack([model.alpha, model.beta, model.phi, model.level, model.slope,
                            model.sse])[order]
    ref = reference[np.lexsort((reference[:, 2], reference[:, 1], reference[:, 0]))]
    np.testing.assert_allclose(mine, ref, rtol=1e-9, atol=1e-12)
    assert model.errors == 119 and model.dof == 116


def test_damped_trend_recovers_its_generating_parameters():
    """A long series simulated from ETS(A,Ad,N) with (alpha, beta, phi) on the grid: the
    posterior puts most of its weight within one grid step of each generating value."""
    rng = np.random.default_rng(8)
    alpha, beta, phi, s = 0.6, 0.06, 0.9, 0.01
    level, slope, y = 0.0, 0.01, []
    for _ in range(3000):
        e = s * rng.standard_normal()
        y.append(level + phi * slope + e)
        level, slope = level + phi * slope + alpha * e, phi * slope + beta * e
    model = DampedTrend.fit(np.array(y), 30)
    near = (np.abs(model.alpha - alpha) <= 0.05 + 1e-9) & (
        np.abs(model.beta / model.alpha - beta / alpha) <= 0.1 + 1e-9) & (
        np.abs(model.phi - phi) <= 0.05 + 1e-9)
    assert model.weights[near].sum() > 0.9, model.weights[near].sum()
    best = int(np.argmax(model.weights))
    assert math.sqrt(model.sse[best] / model.dof) == pytest.approx(s, rel=0.05)


@pytest.mark.parametrize("model", ["damped_trend", "structural"])
def test_one_step_rise_probability_of_the_damped_trend_equals_the_closed_form(model):
    """One grid step ahead the damped trend's predictive is a mixture over the grid of
    (alpha, beta, phi), weights SSE^(-n/2) (the flat-prior posterior with s^2 integrated out),
    of Student's t with n - 3 degrees of freedom, centre l + phi b and scale^2 SSE / (n - 3)
    (Gelman et al., Bayesian data analysis, 3rd ed., section 14.2).  Reference: the plain
    recursion above and scipy.stats.t; tolerance four Monte Carlo errors.  Two anemometers with
    independent series and correlation 0: P(either rises) = 1 - (1 - P1)(1 - P2).  The
    wyoming scheme's reach does not depend on the direction, so the structural model (a
    damped trend of ln u0, the reach at each path's direction) gives the same probability as
    the damped trend of the margin ln u0 - ln 13.4."""
    settings = ForecastSettings(period=600.0, step=600.0, horizons=(600.0,), max_horizon=600.0,
                                history=600.0 * 42, min_points=30, n_paths=40000, seed=3,
                                calibration=(), correlation=0.0, model=model)
    f = _wyoming_forecaster(settings)
    rng = np.random.default_rng(12)
    ys = {}
    for a in ("pier4_mast", "abutment_west"):
        y = np.cumsum(0.01 + 0.05 * rng.standard_normal(200))
        ys[a] = y + math.log(13.4) - 0.05 - y[-1]
        for k in range(200):
            f.add_statistics(a, snapshot(k * 600.0, math.exp(ys[a][k])))
    for c in f.site.class_names:
        f.set_level(c, 0)
    forecast = f.forecast(199 * 600.0)
    probabilities = []
    for a in ("pier4_mast", "abutment_west"):
        grid = np.array([f._series[a].bins[k][0] for k in range(199 - 42, 200)])
        margin = grid - math.log(13.4)             # wyoming ADVISORY > 13.4 m/s
        reference = np.array(_damped_reference(margin))
        n = margin.size - 1
        logw = -0.5 * n * np.log(reference[:, 5])
        w = np.exp(logw - logw.max())
        w /= w.sum()
        centre = reference[:, 3] + reference[:, 2] * reference[:, 4]
        scale = np.sqrt(reference[:, 5] / (n - 3))
        probabilities.append(float(w @ (1 - stats.t.cdf(-centre / scale, n - 3))))
    exact = 1 - (1 - probabilities[0]) * (1 - probabilities[1])
    p = forecast.classes[0].rise_probability[0]
    tolerance = 4 * math.sqrt(exact * (1 - exact) / settings.n_paths) + 1e-9
    assert 0.05 < exact < 0.95 and abs(p - exact) < tolerance, (p, exact, probabilities)


def test_innovation_correlation_is_the_mean_pairwise_correlation_clipped():
    """Reference: numpy.corrcoef on the common points."""
    rng = np.random.default_rng(5)
    x = rng.standard_normal(300)
    y = 0.6 * x + 0.8 * rng.standard_normal(300)
    z = rng.standard_normal(300)
    y[:40] = np.nan
    ok = np.isfinite(y)
    want = np.mean([np.corrcoef(x[ok], y[ok])[0, 1], np.corrcoef(x, z)[0, 1],
                    np.corrcoef(y[ok], z[ok])[0, 1]])
    assert innovation_correlation([x, y, z], 30) == pytest.approx(max(want, 0.0))
    assert innovation_correlation([x, -x], 30) == 0.0          # clipped at 0
    assert innovation_correlation([x, x], 30) == pytest.approx(1.0)
    assert innovation_correlation([x[:20], x[:20]], 30) == 0.0  # too few common points
    with pytest.raises(ValueError, match="correlation"):
        ForecastSettings(correlation=1.5)
    with pytest.raises(ValueError, match="model"):
        ForecastSettings(model="holt")


def test_lifting_needs_the_hold_time_below_the_level():
    """A steady wind far below every threshold lifts a CLOSED class after exactly hold_time."""
    # calibration=(): the raw model, whose rise probability far below every threshold is 0
    settings = ForecastSettings(n_paths=50, min_points=30, calibration=())
    f = _wyoming_forecaster(settings)
    rng = np.random.default_rng(2)
    for k in range(120):
        for a in ("pier4_mast", "abutment_west"):
            f.add_statistics(a, snapshot(k * 60.0, 5.0 * math.exp(1e-3 * rng.standard_normal())))
    for c in f.site.class_names:
        f.set_level(c, 3)
    van = next(c for c in f.forecast(119 * 60.0).classes if c.vehicle_class == "van")
    assert van.rise_probability == (0.0, 0.0, 0.0)
    assert van.lift_time == van.lift_time_lower == van.lift_time_upper == f.site.hold_time
    assert van.lift_probability == 1.0


def test_recalibration_is_the_stated_logistic_map_and_keeps_a_certain_zero():
    """p' = expit(a + b logit p) (reference: scipy.special), p clipped to [1e-3, 1 - 1e-3];
    a horizon without coefficients is left as it is; a class that cannot rise keeps 0."""
    from scipy.special import expit, logit
    settings = ForecastSettings(calibration=((600.0, -0.7, 0.6), (1800.0, 0.2, 0.8)))
    for p in (0.0, 1e-4, 0.03, 0.5, 0.9, 1.0):
        q = min(max(p, 1e-3), 1 - 1e-3)
        assert settings.recalibrate(600.0, p) == pytest.approx(expit(-0.7 + 0.6 * logit(q)))
        assert settings.recalibrate(1800.0, p) == pytest.approx(expit(0.2 + 0.8 * logit(q)))
        assert settings.recalibrate(3600.0, p) == p
    with pytest.raises(ValueError, match="calibration"):
        ForecastSettings(calibration=((600.0, 0.0, -1.0),))
    f = _wyoming_forecaster(ForecastSettings(n_paths=50, min_points=30,
                                             calibration=((600.0, 3.0, 0.5),)))
    for k in range(120):
        for a in ("pier4_mast", "abutment_west"):
            f.add_statistics(a, snapshot(k * 60.0, 30.0 + 0.01 * (k % 3)))
    for c in f.site.class_names:
        f.set_level(c, 3)
    assert all(c.rise_probability == (0.0, 0.0, 0.0) for c in f.forecast(119 * 60.0).classes)


def test_forecasts_wait_for_the_inputs_of_their_time_and_ignore_arrival_order():
    settings = ForecastSettings(period=60.0, n_paths=50, min_points=10)
    events = [(k, a, snapshot(float(k), 12.0 + 3 * math.sin(k / 900.0) + 0.01 * (k % 7)))
              for k in range(0, 3000, 5) for a in ("pier4_mast", "abutment_west")]
    results = []
    for order in (1, -1):
        f = _wyoming_forecaster(settings)
        scheduler = ForecastScheduler(f)
        out = []
        for k, a, s in events[::order] if order == 1 else sorted(events, key=lambda e: e[1]):
            out += scheduler.on_statistics(a, s)
        out += scheduler.on_warning(0.0, {c: 0 for c in f.site.class_names})
        out += scheduler.advance(2990.0)
        results.append(out)
    assert len(results[0]) > 10 and results[0] == results[1]


def test_brier_scores_and_skills_follow_their_formulas():
    p = np.array([0.9, 0.1, 0.2, 0.7, 0.0])
    o = np.array([1.0, 0.0, 1.0, 1.0, 0.0])
    brier, bp, bc, sp, sc, events, _, _ = score({600.0: np.column_stack([p, o])}, (600.0,))
    bs = ((0.1 ** 2) + 0.1 ** 2 + 0.8 ** 2 + 0.3 ** 2 + 0) / 5
    assert brier[600.0] == pytest.approx(bs)
    assert bp[600.0] == pytest.approx(0.6)                      # p = 0: the event frequency
    assert bc[600.0] == pytest.approx(0.6 * 0.4)                # p = 0.6: base rate variance
    assert sp[600.0] == pytest.approx(1 - bs / 0.6)
    assert sc[600.0] == pytest.approx(1 - bs / 0.24)
    assert events[600.0] == (3, 5)


@pytest.mark.parametrize("k, n", [(0, 10), (3, 10), (37, 50), (50, 50)])
def test_wilson_interval_equals_scipy(k, n):
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert wilson(k, n) == pytest.approx((ci.low, ci.high), abs=1e-6)


@pytest.mark.parametrize("model", ["arima", "damped_trend", "structural", "bootstrap",
                                   "trend_bootstrap"])
def test_pit_of_a_correctly_specified_model_is_flat(model):
    """The PIT diagnostic on a series that is what the model assumes (ln u0 an ARIMA(2,1,0)
    or an ETS(A,Ad,N) with parameters on the grid -- for the structural model too, whose
    direction here is constant --, for the bootstraps a random walk, whose independent changes
    any block of the history represents and whose damped trend has no slope to carry on; the
    wyoming scheme's fixed reach): the
    fraction of PIT values in each fifth of [0, 1] is 0.2 (reference: the PIT of a correct
    predictive distribution is uniform, Dawid 1984), here within +-0.1 (about 300 forecasts
    at each horizon, neighbours correlated where their horizons overlap)."""
    import types

    from cw_ros.batch.forecast import pit
    settings = ForecastSettings(period=1200.0, n_paths=200, min_points=30, seed=5, model=model)
    site = dataclasses.replace(load_site(SITE), policy="wyoming")
    rng = np.random.default_rng(21)
    y, dy, statistics = math.log(12.0), [0.0, 0.0], []
    level, slope = y, 0.0
    for k in range(6000):
        if model == "arima":
            d = 0.5 * dy[-1] + 0.2 * dy[-2] + 0.004 * rng.standard_normal()
            dy.append(d)
            y += d
        elif model in ("bootstrap", "trend_bootstrap"):
            y += 0.004 * rng.standard_normal()
        else:            # alpha 0.5, beta 0.05, phi 0.9, s 0.004
            e = 0.004 * rng.standard_normal()
            y = level + 0.9 * slope + e
            level, slope = level + 0.9 * slope + 0.5 * e, 0.9 * slope + 0.05 * e
        statistics.append(("pier4_mast", snapshot(k * 60.0, math.exp(y))))
    result = types.SimpleNamespace(policies=("wyoming",), states={"wyoming": {
        c: [(0.0, 0, False)] for c in site.class_names}})
    values = pit(site, result, statistics, settings=settings, surfaces={})
    for h, v in values.items():
        assert len(v) > 250, (h, len(v))
        for j in (0, 1):
            hist = np.histogram(v[:, j], bins=5, range=(0.0, 1.0))[0] / len(v)
            assert np.all(np.abs(hist - 0.2) <= 0.1), (h, j, hist)


# ----------------------------------------------------------------------------- must show
SYNTH = [  # (seed, closest approach km, central pressure hPa, translation m/s)
    (1, 40.0, 965.0, 15.0), (2, 80.0, 975.0, 25.0), (3, 20.0, 985.0, 20.0)]
ANEMOMETERS = ["pier4_mast:/demo_viaduct/wind/pier4_mast:0:0:10",
               "abutment_west:/demo_viaduct/wind/abutment_west:-400:0:6"]


def synth(path, seed, approach, pressure, speed, duration=5400.0, rate=1.0):
    from cw_ros.commands import main
    args = ["bags", "synth-storm", str(path), "--duration", str(duration), "--sample-rate",
            str(rate), "--seed", str(seed), "--closest-approach", str(approach),
            "--central-pressure", str(pressure), "--translation-speed", str(speed)]
    for a in ANEMOMETERS:
        args += ["--anemometer", a]
    assert main(args) == 0
    return path


@pytest.fixture(scope="module")
def storm_backtest(tmp_path_factory):
    """The shipped storm plus three synthetic ones (seeds, tracks, intensities), backtested
    with the defaults of ForecastSettings (not tuned)."""
    from cw_ros.batch.forecast import run_backtest
    tmp = tmp_path_factory.mktemp("storms")
    bags = [STORM] + [synth(tmp / f"s{s}", s, a, p, v) for s, a, p, v in SYNTH]
    scores, records = run_backtest(bags, SITE, tmp / "bt")
    print(scores.summary())
    return tmp, scores, records


@pytest.mark.slow
def test_forecast_beats_persistence_at_30_min_pooled_and_on_each_synthetic_storm(
        storm_backtest):
    """Brier skill against persistence > 0 at 30 min, pooled and for S1-S3 alone."""
    tmp, scores, records = storm_backtest
    assert (tmp / "bt" / "reliability.png").stat().st_size > 10_000
    assert scores.events[1800.0][0] > 0
    assert scores.skill_persistence[1800.0] > 0, scores.summary()
    for i, record in enumerate(records[1:], start=1):
        alone = backtest([record])
        assert alone.skill_persistence[1800.0] > 0, (i, alone.summary())


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "known forecast bias (docs/engineer.md, Forecast, diagnosis (d)): on the shipped storm, "
    "with the shipped surfaces built by simulation, the truck's and the light trailer's reach "
    "sits just above the storm's plateau; the damped trend carries the veer on with the "
    "speed held while the real speed falls, so their rise within 30 min is over-forecast "
    "(p 0.9 at the peak, no rise): BSS -0.25 at 30 min (0.46 with the quasi-static set)"))
def test_forecast_beats_persistence_at_30_min_on_the_shipped_storm(storm_backtest):
    _, _, records = storm_backtest
    alone = backtest([records[0]])
    assert alone.skill_persistence[1800.0] > 0, alone.summary()


@pytest.mark.slow
# Was a strict xfail with the first model (ARIMA(2,1,0) of the margin, shared innovations):
# rises under-forecast at p < 0.2 (0.018 said, 0.149 observed) and over-forecast at p > 0.9
# (0.95 said, 0.70 observed), from a bias of the margin's predictive distribution that came
# from the reach moving as the wind veers (docs/engineer.md, Forecast).  The structural model
# (speed and direction forecast, the policy's reach at each path's direction) is calibrated
# in the band at 10 and 30 min on these storms, with the quasi-static road set as with the
# surfaces built by simulation; at 60 min it is not (bins of p 0.25-0.55).
# On the six training storms of scripts/calibrate_forecast.py (seeds 11-16) it is not
# calibrated at any horizon (30 min: p >= 0.55 over-forecast), so this test passing is a
# property of these four storms, not yet of every storm set (docs/engineer.md, Forecast:
# the cause diagnosed there -- the damped trend has no curvature through the closest
# approach -- and the two candidates measured, the window exit and the storm passage model,
# neither of which calibrates the training storms).
def test_forecast_is_calibrated_at_30_min(storm_backtest):
    """Every reliability bin with >= 20 forecasts within the Wilson 95 % interval +- 0.1."""
    _, scores, _ = storm_backtest
    assert scores.calibrated[1800.0], scores.summary()


# ----------------------------------------------------------------------------- live = offline
LIVE = dict(period=10.0, step=10.0, history=1200.0, min_points=10, n_paths=100,
            max_horizon=3600.0)


@pytest.mark.ros
@pytest.mark.slow
# Was a non-strict xfail ("known race", about half the runs failed).  The cause found: the
# node subscribed to wind_warning with the topic's depth 1, so a level change followed by a
# heartbeat before the executor took it (a forecast computes for a while; at rate 100 a second
# of sim time is 10 ms) was lost and the level applied at the later stamp.  The node now keeps
# its inputs in full (cw_ros.nodes.warning_forecast.INPUT_QOS); 3 runs of 3 passed after it
# with the machine at a load of 11-14 on 2 cores.
def test_live_forecasts_equal_the_offline_ones(tmp_path, ros_workspace):
    """A 25-min synthetic storm replayed through bringup and warning_forecast (three
    processes, sim time): every WarningForecast received equals the offline forecast of the
    same time, field by field at float32."""
    import cw_msgs.msg
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from cw_ros.batch.analyze import analyze
    from cw_ros.batch.forecast import forecasts_from_analysis, statistics_of_analysis
    from cw_ros.warning.forecast import forecast_fields
    from ros_helpers.chain import start, stop
    from ros_helpers.graph import RosPeer

    bag = synth(tmp_path / "storm", 5, 40.0, 970.0, 20.0, duration=1500.0, rate=1.0)
    site = load_site(SITE)
    result = analyze(bag, site, out=tmp_path / "batch", plot=False)
    offline = forecasts_from_analysis(site, result, statistics_of_analysis(tmp_path / "batch"),
                                      settings=ForecastSettings(**LIVE))
    assert len(offline) > 50
    received = []
    with RosPeer("forecast_listener") as peer:
        peer.node.create_subscription(
            cw_msgs.msg.WarningForecast, "/warning_forecast", received.append,
            QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        params = [x for k, v in LIVE.items() for x in ("-p", f"{k}:={v}")]
        fc = start("warning_forecast", "--ros-args", "-p", f"site_file:={SITE}",
                   "-p", "use_sim_time:=true", *params, env=ros_workspace)
        # the statistics are volatile: the forecaster must hear them from the first one on
        assert peer.spin_until(lambda: peer.node.count_subscribers("/wind_statistics") >= 1,
                               timeout=60), "warning_forecast did not subscribe"
        chain = start("bringup", ROOT / "config" / "bringup.yaml", "--ros-args", "-p",
                      "use_sim_time:=true", env=ros_workspace)
        # and the forecaster must have matched bringup's statistics publisher before the
        # first statistics exist: wait for the publisher, then give discovery a margin
        assert peer.spin_until(lambda: peer.node.count_publishers("/wind_statistics") >= 1
                               and peer.node.count_publishers("/wind_warning") >= 1,
                               timeout=60), "bringup did not come up"
        peer.spin_for(3.0)
        # (the lockstep timeout only guards against a dead chain: with the default 10 s a
        # chain slowed by a load of 12-15 fell behind and the clock led it by 16-24 s)
        # lockstep: the clock never leads the chain's statistics (no false STALE on a busy
        # machine, which would make the live statistics, and so the forecasts, differ)
        replay = start("replay", bag, "--rate", 50, "--wait-for-subscribers", "30",
                       "--lockstep", "/wind_statistics", "--lockstep-timeout", "300",
                       env=ros_workspace)
        try:
            while replay.poll() is None:
                peer.spin_for(0.5)
            # the forecaster computes slower than the replay at rate 50 (the structural model
            # evaluates the policy's reach at each direction its paths reach; 0.45 s of CPU
            # per forecast here): it has every input buffered (INPUT_QOS), so wait until it
            # has caught up -- no new forecast for 20 s -- instead of a fixed time
            idle, seen = 0.0, -1
            while idle < 20.0 and len(received) < len(offline):
                peer.spin_for(1.0)
                idle = 0.0 if len(received) != seen else idle + 1.0
                seen = len(received)
        finally:
            _, replay_err = stop(replay)
            _, chain_err = stop(chain)
            _, fc_err = stop(fc)
    assert replay.returncode == 0, replay_err[-2000:]
    assert len(received) > 50, fc_err[-3000:] + chain_err[-2000:]
    by_time = {f.time: f for f in offline}
    f32 = np.float32
    for msg in received:
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        want = forecast_fields(site.site_id, by_time[round(t, 6)])
        assert msg.model == want["model"], (t, msg.model[-45:], want["model"][-45:],
                                            sorted(by_time)[:3], len(received))
        for v, w in zip(msg.vehicles, want["vehicles"], strict=True):
            assert v.vehicle_class == w["vehicle_class"] and v.level == w["level"]
            got = [*v.rise_probability, v.lift_time, v.lift_time_lower, v.lift_time_upper,
                   v.lift_probability]
            exp = [*w["rise_probability"], w["lift_time"], w["lift_time_lower"],
                   w["lift_time_upper"], w["lift_probability"]]
            np.testing.assert_array_equal(np.array(got, f32), np.array(exp, f32))


@pytest.mark.slow
def test_backtest_command_writes_the_report_and_the_diagram(tmp_path, capsys):
    from cw_ros.commands import main
    bag = synth(tmp_path / "storm", 6, 30.0, 970.0, 20.0, duration=2700.0, rate=0.5)
    out = tmp_path / "bt"
    assert main(["bags", "backtest", str(bag), "--site", str(SITE), "--out", str(out),
                 "--paths", "100"]) == 0
    printed = capsys.readouterr().out
    assert "BSS pers" in printed and "reliability diagram" in printed
    assert (out / "reliability.png").stat().st_size > 10_000
    assert (out / "backtest.txt").read_text().startswith(" horizon")
    # --period: a forecast every 120 s, half as many as the node's every 60 s
    every_60 = int(printed.split(" forecasts over")[0].split()[-1])
    assert main(["bags", "backtest", str(bag), "--site", str(SITE), "--out", str(out),
                 "--paths", "100", "--period", "120", "--model", "damped_trend"]) == 0
    every_120 = int(capsys.readouterr().out.split(" forecasts over")[0].split()[-1])
    assert abs(every_120 - every_60 / 2) <= 1, (every_60, every_120)
    with pytest.raises(SystemExit):
        main(["bags", "backtest", str(bag), "--site", str(SITE), "--model", "persistence"])


def test_window_exit_fit_equals_the_plain_recursion():
    """The damped trend with the rolling mean's window exit (m = 10 steps): the one-step
    errors, final state and SSE at a sample of (alpha, beta, phi, gamma) of the grid equal a
    plain loop of y_t = l + phi b + gamma (e_{t-1} + ... + e_{t-9}) + e_t (DampedTrend's
    docstring), with a gap (a NaN enters no error and holds 0 in the window)."""
    rng = np.random.default_rng(6)
    y = np.cumsum(0.01 + 0.02 * rng.standard_normal(150))
    y[70] = math.nan
    model = DampedTrend.fit(y, 30, window_steps=10)
    assert model.dof == model.errors - 4
    line = stats.linregress(np.arange(10), y[:10])
    for i in rng.choice(model.alpha.size, 25, replace=False):
        alpha, beta, phi, gamma = (float(v[i]) for v in (model.alpha, model.beta, model.phi,
                                                         model.gamma))
        level, slope, sse, window = line.intercept, line.slope, 0.0, [0.0] * 9
        for value in y[1:]:
            forecast = level + phi * slope
            if math.isfinite(value):
                e = value - forecast - gamma * sum(window)
                sse += e * e
                level, slope = forecast + alpha * e, phi * slope + beta * e
            else:
                e = 0.0
                level, slope = forecast, phi * slope
            window = window[1:] + [e]
        assert model.level[i] == pytest.approx(level, rel=1e-9, abs=1e-12)
        assert model.slope[i] == pytest.approx(slope, rel=1e-9, abs=1e-12)
        assert model.sse[i] == pytest.approx(sse, rel=1e-9)
        np.testing.assert_allclose(model.recent[:, i], window, rtol=1e-9, atol=1e-12)
    assert set(np.round(model.gamma, 6)) == {0.0, 0.2, 0.4, 0.6, 0.8}
    assert np.all(model.alpha + model.gamma <= 1.0 + 1e-9)
