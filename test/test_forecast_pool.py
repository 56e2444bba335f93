"""cw_ros.warning.forecast_pool: the pooled forecast against the exponential weights computed
here from the members' own forecasts and the published levels."""

import dataclasses
import json
import math
import pathlib

import numpy as np
import pytest

from cw_ros.warning.forecast import ForecastSettings, WarningForecaster
from cw_ros.warning.forecast_pool import (LEARNING_RATE, LOSSES_FORMAT, MEMBERS,
                                          PooledForecaster, add_losses, make_forecaster,
                                          read_losses, write_losses)
from cw_ros.warning.site import load_site, load_site_surfaces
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


def test_a_losses_file_round_trips_and_starts_the_weights_where_it_left_them(tmp_path):
    site = _site()
    u, levels = _record()
    pool = PooledForecaster(site, {}, settings=SETTINGS)
    _drive([pool], u, levels, site)
    path = tmp_path / "losses.json"
    write_losses(path, pool.losses, site.site_id, SETTINGS.period)
    doc = json.loads(path.read_text())
    assert doc["format"] == LOSSES_FORMAT and doc["members"] == list(MEMBERS)
    back = read_losses(path, site, SETTINGS.horizons)
    assert back == pool.losses
    again = PooledForecaster(site, {}, settings=SETTINGS, losses=back)
    for (c, h), row in back.items():
        w = np.exp(-LEARNING_RATE * np.array([row[m] for m in MEMBERS]))
        assert [again.weights(c, h)[m] for m in MEMBERS] == pytest.approx(list(w / w.sum()))
    assert add_losses(back, back)[("van", 600.0)]["bootstrap"] == pytest.approx(
        2 * back[("van", 600.0)]["bootstrap"])


@pytest.mark.parametrize("change, field", [
    (lambda d: d.update(format="something else"), "format"),
    (lambda d: d.update(site_id="another_site"), "site_id"),
    (lambda d: d.update(members=["structural"]), "members"),
    (lambda d: d["losses"].update(tram={}), "losses: expected a class of the site"),
    (lambda d: d["losses"]["van"].update({"42": d["losses"]["van"]["600"]}),
     "losses.van: expected a horizon"),
    (lambda d: d["losses"]["van"]["600"].update(bootstrap=-1.0), "losses.van.600.bootstrap"),
    (lambda d: d["losses"]["van"]["600"].update(bootstrap="NaN"), "losses.van.600.bootstrap"),
    (lambda d: d["losses"]["van"]["600"].update(bootstrap=True), "losses.van.600.bootstrap"),
    (lambda d: d["losses"]["van"]["600"].pop("bootstrap"), "losses.van.600:"),
])
def test_a_bad_losses_file_is_refused_naming_the_field(tmp_path, change, field):
    site = _site()
    path = tmp_path / "losses.json"
    losses = {(c, h): dict.fromkeys(MEMBERS, 1.0) for c in site.class_names
              for h in SETTINGS.horizons}
    write_losses(path, losses, site.site_id, SETTINGS.period)
    doc = json.loads(path.read_text())
    change(doc)
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=field.replace(".", r"\.")) as info:
        read_losses(path, site, SETTINGS.horizons)
    assert str(path) in str(info.value)
    path.write_text('{"format": [')                        # truncated
    with pytest.raises(ValueError, match="not a losses file"):
        read_losses(path, site, SETTINGS.horizons)


@pytest.mark.ros
def test_the_warning_forecast_node_builds_the_pool_from_its_parameters(ros_workspace,
                                                                       tmp_path):
    """``model: pool`` gives a pool; ``pool_losses_file`` starts it from the file; a bad file
    stops the node at start naming the field."""
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter

    from cw_ros.nodes.common import StartupError
    from cw_ros.nodes.warning_forecast import WarningForecastNode
    site = load_site(SITE)
    path = tmp_path / "losses.json"
    losses = {(c, h): {"structural": 0.0, "bootstrap": 4.0} for c in site.class_names
              for h in ForecastSettings().horizons}
    write_losses(path, losses, site.site_id, 60.0)
    context = Context()
    rclpy.init(context=context)

    def node(**extra):
        return WarningForecastNode(context=context, parameter_overrides=[
            Parameter("site_file", value=str(SITE)), Parameter("model", value="pool"),
            *[Parameter(k, value=v) for k, v in extra.items()]])
    try:
        plain = node()
        learnt = node(pool_losses_file=str(path))
        try:
            assert isinstance(plain.forecaster, PooledForecaster)
            assert list(plain.forecaster.members) == list(MEMBERS)
            assert plain.forecaster.weights("van", 600.0)["bootstrap"] == 0.5
            assert learnt.forecaster.weights("van", 600.0)["bootstrap"] == pytest.approx(
                math.exp(-2.0) / (1 + math.exp(-2.0)))
        finally:
            plain.destroy_node()
            learnt.destroy_node()
        doc = json.loads(path.read_text())
        doc["losses"]["van"]["600"]["bootstrap"] = -3.0
        path.write_text(json.dumps(doc))
        with pytest.raises(StartupError, match=r"losses\.van\.600\.bootstrap"):
            node(pool_losses_file=str(path))
    finally:
        rclpy.shutdown(context=context)


@pytest.mark.slow
def test_a_pool_backtest_starts_each_record_from_the_file_and_writes_what_they_taught(
        tmp_path):
    """Reference: each record forecast on its own by a pool built here from the same file;
    the file written is the file's losses plus each record's increase."""
    from test_forecast import synth

    from cw_ros.batch.analyze import analyze
    from cw_ros.batch.forecast import forecasts_from_analysis, run_backtest, statistics_of_analysis
    from cw_ros.commands import main
    site = load_site(SITE)
    settings = ForecastSettings(model="pool", n_paths=100, period=300.0)
    bags = [synth(tmp_path / f"s{k}", k, 30.0, 970.0, 20.0, duration=2700.0, rate=0.5)
            for k in (6, 7)]
    start = tmp_path / "start.json"
    write_losses(start, {("van", 600.0): {"structural": 1.0, "bootstrap": 2.5}}, site.site_id,
                 60.0)
    _, records = run_backtest(bags, SITE, tmp_path / "bt", settings=settings,
                              pool_losses=start)
    expected = read_losses(start, site, settings.horizons)
    for k, (bag, (forecasts, _)) in enumerate(zip(bags, records)):
        result = analyze(bag, site, out=tmp_path / f"a{k}", plot=False)
        first = read_losses(start, site, settings.horizons)
        pool = PooledForecaster(site, load_site_surfaces(site), policy=result.policies[0],
                                settings=settings, losses=first)
        mine = forecasts_from_analysis(site, result, statistics_of_analysis(tmp_path / f"a{k}"),
                                       settings=settings, forecaster=pool)
        assert mine == forecasts
        for key, row in pool.losses.items():
            for m, v in row.items():
                expected.setdefault(key, {}).setdefault(m, 0.0)
                expected[key][m] += v - first.get(key, {}).get(m, 0.0)
    written = read_losses(tmp_path / "bt" / "pool_losses.json", site, settings.horizons)
    assert written.keys() == expected.keys()
    for key in written:
        assert written[key] == pytest.approx(expected[key], abs=1e-12)
    taught = [key for key, row in written.items() if key != ("van", 600.0)
              and row["structural"] != row["bootstrap"]]
    assert taught, "the records taught nothing: the test did not test the sum"
    assert all(len(forecasts) > 0 for forecasts, _ in records)
    with pytest.raises(SystemExit, match="only with --model pool"):
        main(["bags", "backtest", str(bags[0]), "--site", str(SITE), "--pool-losses",
              str(start)])
