"""A site's own recalibration of the rise probabilities (``cw_ros.batch.recalibration``).

References: outcomes drawn from a known logistic map (the fit must recover it), the maximum
likelihood's first-order conditions written out here, ``scipy.special.expit``/``logit`` for
the map a calibrated forecast must be of the raw one.
"""

import json
import math
import pathlib

import numpy as np
import pytest
from scipy.special import expit, logit

from cw_ros.batch.recalibration import (CALIBRATION_FORMAT, fit_calibration, fit_logistic,
                                        read_calibration, write_calibration)
from cw_ros.warning.forecast import CALIBRATION_EPS, ForecastSettings
from cw_ros.warning.site import load_site

ROOT = pathlib.Path(__file__).resolve().parents[1]
SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"
HORIZONS = ForecastSettings().horizons


def draws(a, b, n, seed=0):
    rng = np.random.default_rng(seed)
    p = rng.beta(0.6, 1.8, n)                     # many small probabilities, as forecasts
    o = (rng.random(n) < expit(a + b * logit(np.clip(p, CALIBRATION_EPS,
                                                        1 - CALIBRATION_EPS)))).astype(float)
    return p, o


@pytest.mark.parametrize("a, b", [(-0.8, 0.7), (0.3, 1.4), (0.0, 1.0)])
def test_the_fit_recovers_the_map_the_outcomes_were_drawn_from(a, b):
    p, o = draws(a, b, 40_000)
    fa, fb = fit_logistic(p, o)
    assert fa == pytest.approx(a, abs=0.06) and fb == pytest.approx(b, abs=0.04)
    # the maximum likelihood's first-order conditions: sum (o - q) = 0, sum (o - q) x = 0
    x = logit(np.clip(p, CALIBRATION_EPS, 1 - CALIBRATION_EPS))
    q = expit(fa + fb * x)
    assert abs(np.sum(o - q)) < 1e-3 * o.size and abs(np.sum((o - q) * x)) < 1e-3 * o.size


def test_a_horizon_with_too_few_rises_is_left_raw():
    p, o = draws(-0.5, 0.8, 5000)
    few = np.column_stack([p[:200], np.where(np.arange(200) < 5, 1.0, 0.0)])
    fitted, lines = fit_calibration({600.0: np.column_stack([p, o]), 1800.0: few},
                                    HORIZONS)
    assert [h for h, _, _ in fitted] == [600.0]
    assert "30 min: 5 rises (< 10): left raw" in lines
    assert "60 min: 0 rises (< 10): left raw" in lines


def test_the_file_round_trips_and_a_bad_one_is_refused_naming_the_field(tmp_path):
    site = load_site(SITE)
    path = tmp_path / "calibration.json"
    fitted = ((600.0, -0.5, 0.8), (3600.0, 0.25, 1.1))
    write_calibration(path, fitted, site.site_id, "structural", ["a_bag"])
    assert read_calibration(path, site, HORIZONS, "structural") == fitted
    doc = json.loads(path.read_text())
    assert doc["format"] == CALIBRATION_FORMAT and doc["records"] == ["a_bag"]

    def refused(change, match, model="structural"):
        bad = json.loads(json.dumps(doc))
        change(bad)
        path.write_text(json.dumps(bad))
        with pytest.raises(ValueError, match=match):
            read_calibration(path, site, HORIZONS, model)
    refused(lambda d: d.update(format="other"), "format")
    refused(lambda d: d.update(site_id="elsewhere"), "site_id: 'elsewhere'")
    refused(lambda d: None, "model: fitted for 'structural'", model="bootstrap")
    refused(lambda d: d["calibration"][0].update(horizon_s=900), r"calibration\[0\]"
            r"\.horizon_s: 900 s is not a forecast horizon")
    refused(lambda d: d["calibration"][1].update(b=0.0), r"calibration\[1\]\.b: 0\.0")
    refused(lambda d: d["calibration"][1].update(a="x"), r"calibration\[1\]: .* finite")
    refused(lambda d: d["calibration"][1].update(a=True), r"calibration\[1\]: .* finite")
    refused(lambda d: d["calibration"][1].update(horizon_s=600.0), "600 s twice")
    refused(lambda d: d["calibration"][0].pop("b"), r"calibration\[0\]: expected")
    refused(lambda d: d.update(calibration={}), "calibration: expected a list")
    path.write_text(json.dumps(doc)[:40])                                   # truncated
    with pytest.raises(ValueError, match="not a calibration file"):
        read_calibration(path, site, HORIZONS, "structural")


@pytest.mark.slow
def test_a_calibrated_backtest_forecasts_the_map_of_the_raw_one(tmp_path):
    """The shipped storm backtested raw and with a calibration file through the command:
    every calibrated rise probability is expit(a + b logit p) of the raw one at the same
    forecast (the same seed draws the same paths), a horizon not in the file keeps p, and a
    raw 0 is either a certain 0 (kept) or a Monte Carlo 0 (mapped as 1/1000)."""
    from cw_ros.batch.forecast import run_backtest
    site = load_site(SITE)
    fitted = ((600.0, -0.6, 0.7), (1800.0, 0.4, 1.3))
    path = tmp_path / "calibration.json"
    write_calibration(path, fitted, site.site_id, "structural", [])
    raw = ForecastSettings(period=600.0, n_paths=50)
    calibrated = ForecastSettings(period=600.0, n_paths=50,
                                  calibration=read_calibration(path, site, HORIZONS,
                                                               "structural"))
    bag = ROOT / "data" / "demo_storm"
    _, raw_records = run_backtest([bag], SITE, tmp_path / "raw", settings=raw)
    _, cal_records = run_backtest([bag], SITE, tmp_path / "cal", settings=calibrated)
    coefficients = {h: (a, b) for h, a, b in fitted}
    compared = mapped = 0
    for f_raw, f_cal in zip(raw_records[0][0], cal_records[0][0], strict=True):
        assert f_raw.time == f_cal.time
        for c_raw, c_cal in zip(f_raw.classes, f_cal.classes, strict=True):
            for h, p, q in zip(f_raw.horizons, c_raw.rise_probability,
                               c_cal.rise_probability):
                if not math.isfinite(p):
                    assert not math.isfinite(q)
                    continue
                compared += 1
                if h not in coefficients:
                    assert q == p
                    continue
                a, b = coefficients[h]
                expected = expit(a + b * logit(min(max(p, CALIBRATION_EPS),
                                                   1 - CALIBRATION_EPS)))
                if p == 0.0:
                    assert q == 0.0 or q == pytest.approx(expected, rel=1e-9)
                else:
                    assert q == pytest.approx(expected, rel=1e-9), (f_raw.time, h, p, q)
                    mapped += 1
    assert compared > 100 and mapped > 20
    # the report says which recalibration its figures are of
    assert (tmp_path / "cal" / "backtest.txt").read_text().splitlines()[-1].endswith(
        "recalibration: 10 min a -0.6 b 0.7, 30 min a 0.4 b 1.3")
    assert (tmp_path / "raw" / "backtest.txt").read_text().splitlines()[-1].endswith(
        "recalibration: none")


def test_the_command_refuses_what_it_cannot_apply(tmp_path, capsys):
    from cw_ros.commands import main
    site = load_site(SITE)
    path = tmp_path / "calibration.json"
    write_calibration(path, ((600.0, 0.0, 1.0),), "elsewhere", "structural", [])
    bag = str(ROOT / "data" / "demo_storm")
    base = ["bags", "backtest", bag, "--site", str(SITE), "--out", str(tmp_path / "bt")]
    with pytest.raises(SystemExit, match="--calibration: .*site_id: 'elsewhere'"):
        main([*base, "--calibration", str(path)])
    write_calibration(path, ((600.0, 0.0, 1.0),), site.site_id, "structural", [])
    with pytest.raises(SystemExit, match="not with --model pool"):
        main([*base, "--model", "pool", "--calibration", str(path)])
    with pytest.raises(SystemExit, match="not with --calibration"):
        main([*base, "--fit-calibration", "--calibration", str(path)])


@pytest.mark.ros
def test_the_warning_forecast_node_applies_its_calibration_file(ros_workspace, tmp_path):
    """``calibration_file`` sets the node's recalibration; a bad file or model pool stops the
    node at start, naming the field."""
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter

    from cw_ros.nodes.common import StartupError
    from cw_ros.nodes.warning_forecast import WarningForecastNode
    site = load_site(SITE)
    path = tmp_path / "calibration.json"
    fitted = ((1800.0, -0.25, 0.9),)
    write_calibration(path, fitted, site.site_id, "structural", [])
    context = Context()
    rclpy.init(context=context)

    def node(**extra):
        return WarningForecastNode(context=context, parameter_overrides=[
            Parameter("site_file", value=str(SITE)),
            *[Parameter(k, value=v) for k, v in extra.items()]])
    try:
        plain, calibrated = node(), node(calibration_file=str(path))
        try:
            assert plain.forecaster.settings.calibration == ()
            assert calibrated.forecaster.settings.calibration == fitted
        finally:
            plain.destroy_node()
            calibrated.destroy_node()
        with pytest.raises(StartupError, match="calibration_file: not with model pool"):
            node(calibration_file=str(path), model="pool")
        with pytest.raises(StartupError, match="model: fitted for 'structural'"):
            node(calibration_file=str(path), model="bootstrap")
    finally:
        rclpy.shutdown(context=context)
