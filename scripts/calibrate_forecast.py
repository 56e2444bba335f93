"""Fit the forecast's recalibration on training storms that no test scores.

``python scripts/calibrate_forecast.py OUT_DIR``: makes ``TRAIN`` 2-h storms with
``crosswind bags synth-storm`` (seeds 11-16; tracks and intensities drawn from a seeded
generator over the ranges of the test storms), backtests the *raw* forecast
(``ForecastSettings(calibration=())``) on them with the demo viaduct site, and fits, per
horizon, the logistic recalibration ``p' = 1 / (1 + exp(-(a + b logit p)))`` by maximum
likelihood (Platt scaling: Platt 1999, "Probabilistic outputs for support vector machines";
for probability forecasts Wilks, *Statistical methods in the atmospheric sciences*, 3rd ed.,
section 8.4).  Prints the coefficients to copy into ``cw_ros.warning.forecast.CALIBRATION``
and writes them with the training scores to ``OUT_DIR/calibration.txt``.

Held out (never used here): the shipped storm ``data/demo_storm`` and the test storms of
``test/test_forecast.py`` (seeds 1-3), on which the calibrated forecast is scored.
"""

import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"
ANEMOMETERS = ["pier4_mast:/demo_viaduct/wind/pier4_mast:0:0:10",
               "abutment_west:/demo_viaduct/wind/abutment_west:-400:0:6"]
TRAIN = (11, 12, 13, 14, 15, 16)



def storm(seed):
    """(closest approach km, central pressure hPa, translation m/s) of a training seed."""
    rng = np.random.default_rng(seed)
    return (float(rng.uniform(20.0, 80.0)), float(rng.uniform(965.0, 985.0)),
            float(rng.uniform(15.0, 30.0)))


def synth(path, seed, duration=7200.0):
    """A 2-h training storm of ``seed`` at 1 Hz with the site's two anemometers.

    Two hours: the 60-min horizon is scored from the first forecast (after 30 min of history)
    to an hour before the end.
    """
    from cw_ros.commands import main
    approach, pressure, speed = storm(seed)
    args = ["bags", "synth-storm", str(path), "--duration", str(duration), "--sample-rate",
            "1", "--seed", str(seed), "--closest-approach", f"{approach:.1f}",
            "--central-pressure", f"{pressure:.1f}", "--translation-speed", f"{speed:.1f}"]
    for a in ANEMOMETERS:
        args += ["--anemometer", a]
    if main(args) != 0:
        raise SystemExit(f"synth-storm failed for seed {seed}")
    return path


def main():
    """Make the training storms, backtest the raw forecast, fit and write the coefficients."""
    from cw_ros.batch.forecast import backtest, pooled_pairs, run_backtest
    from cw_ros.batch.recalibration import MIN_RISES, fit_calibration
    from cw_ros.warning.forecast import ForecastSettings
    out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "calibration")
    out.mkdir(parents=True, exist_ok=True)
    bags = [synth(out / f"train_{s}", s) for s in TRAIN]
    raw = ForecastSettings(calibration=())
    _, records = run_backtest(bags, SITE, out / "bt", settings=raw)
    scored = pooled_pairs(records)
    lines = ["training storms (seed: approach km, pressure hPa, speed m/s): "
             + "; ".join(f"{s}: {', '.join(f'{v:.1f}' for v in storm(s))}" for s in TRAIN)]
    coefficients, fitted = fit_calibration(scored, raw.horizons)
    lines += fitted
    lines.append("raw training scores:\n" + backtest(records, raw.horizons).summary())
    calibrated = ForecastSettings(calibration=tuple(coefficients))
    lines.append(f"CALIBRATION = {calibrated.calibration!r}")
    text = "\n".join(lines) + "\n"
    tmp = out / ".calibration.txt.tmp"
    tmp.write_text(text)
    tmp.replace(out / "calibration.txt")
    print(text)
    # a horizon with enough rises whose fit failed (fit_calibration leaves it raw): status 1
    enough = [h for h in raw.horizons if h in scored and scored[h][:, 1].sum() >= MIN_RISES]
    return 0 if len(coefficients) == len(enough) else 1


if __name__ == "__main__":
    raise SystemExit(main())
