"""PIT histograms and backtest of the level forecast, for the shipped model and its variants.

``python scripts/forecast_pit.py OUT_DIR [--variant NAME] [--site SITE] [--period S] BAG ...``:
analyses each bag with the site (default the demo viaduct; risk policy), makes the forecasts
``warning_forecast`` would make (a forecast every ``--period`` s, default the node's),
and prints (and writes to ``OUT_DIR/pit_<variant>.txt``) the PIT histograms of the forecast
margin at each horizon (:func:`cw_ros.batch.forecast.pit`) and the pooled backtest
(:func:`cw_ros.batch.forecast.backtest`); ``OUT_DIR/reliability_<variant>.png`` is the
reliability diagram.

Variants (the time-series model of the margin; everything else as shipped):

- ``shipped``: the structural model: damped trends ETS(A,Ad,N) of ``ln u0`` and of the
  direction, the policy's reach at each path's direction, the innovations' correlation
  between the anemometers estimated (``ForecastSettings()``); ``plain`` is the same
  (``window_exit=False`` named);
- ``window``: the same with the rolling mean's window exit (``window_exit=True``,
  :class:`cw_ros.warning.forecast.DampedTrend`);
- ``passage``: a storm passage fitted to ``ln u0`` and the direction
  (``model="passage"``, :mod:`cw_ros.wind.passage`), the policy's reach at each path's
  direction;
- ``structural-shared``: the structural model with fully shared innovations
  (``correlation=1``);
- ``damped``: one damped trend of the margin ``ln u0 - ln u_reach`` itself
  (``model="damped_trend"``), correlation estimated;
- ``damped-shared``: the same with shared innovations;
- ``arima``: ARIMA(2, 1, 0), no constant, innovations' correlation estimated
  (``model="arima"``);
- ``arima-shared``: the same with shared innovations (the first shipped model);
- ``drift``: ARIMA(2, 1, 0) with a constant in the differences (the storm's trend goes on);
- ``order10``: ARIMA(10, 1, 0): ten lags of 60 s span one 10-min averaging window, the memory
  of the moving mean;
- ``order10-drift``: both;
- ``d2``: ARIMA(2, 2, 0): the slope of ``ln u0`` goes on (a local linear trend);
  ``drift``, ``order10``, ``order10-drift`` and ``d2`` with shared innovations, as they were
  measured.

The variants replace settings (and for the last four :meth:`ARModel.fit`) in this process
only; the node and ``crosswind bags backtest`` run what ``ForecastSettings()`` says.
"""

import argparse
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"
ARIMA = {"model": "arima", "correlation": 1.0}
#: variant -> (settings, options of ARModel.fit)
VARIANTS = {"shipped": ({}, {}), "plain": ({"window_exit": False}, {}),
            "window": ({"window_exit": True}, {}),
            "passage": ({"model": "passage"}, {}),
            "structural-shared": ({"correlation": 1.0}, {}),
            "damped": ({"model": "damped_trend"}, {}),
            "damped-shared": ({"model": "damped_trend", "correlation": 1.0}, {}),
            "arima": ({"model": "arima"}, {}), "arima-shared": (ARIMA, {}),
            "drift": (ARIMA, {"drift": True}), "order10": ({**ARIMA, "order": 10}, {}),
            "order10-drift": ({**ARIMA, "order": 10}, {"drift": True}),
            "d2": (ARIMA, {"differences": 2})}


def main(argv=None):
    """Analyse, forecast, print the PIT histograms and the backtest of one variant."""
    import dataclasses

    import numpy as np

    from cw_ros.batch.analyze import analyze
    from cw_ros.batch.forecast import (backtest, pit, pit_summary, plot_reliability,
                                       statistics_of_analysis)
    from cw_ros.warning import forecast as model
    from cw_ros.warning.site import load_site, load_site_surfaces

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out")
    parser.add_argument("bags", nargs="+")
    parser.add_argument("--variant", choices=sorted(VARIANTS), default="shipped")
    parser.add_argument("--site", default=str(SITE), help="site YAML (default the demo viaduct)")
    parser.add_argument("--period", type=float, default=None,
                        help="a forecast every S seconds (default the node's)")
    args = parser.parse_args(argv)
    changes, options = VARIANTS[args.variant]
    if options:
        fit = model.ARModel.fit.__func__
        model.ARModel.fit = classmethod(lambda cls, y, o, m: fit(cls, y, o, m, **options))
    settings = dataclasses.replace(model.ForecastSettings(), **changes)
    if args.period is not None:
        settings = dataclasses.replace(settings, period=args.period)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    site = load_site(args.site)
    surfaces = load_site_surfaces(site, missing_ok=True)
    records, values = [], {}
    for bag in args.bags:
        work = out / f"analysis_{args.variant}_{pathlib.Path(bag).name}"
        result = analyze(bag, site, out=work, plot=False)
        statistics = statistics_of_analysis(work)
        forecasts = []      # pit() makes the forecasts forecasts_from_analysis() makes
        for h, v in pit(site, result, statistics, settings=settings, surfaces=surfaces,
                        forecasts=forecasts).items():
            values.setdefault(h, []).append(v)
        records.append((forecasts, result))
    values = {h: np.vstack(v) for h, v in values.items()}
    scores = backtest(records, settings.horizons)
    plot_reliability(scores, out / f"reliability_{args.variant}.png")
    text = (f"variant {args.variant}: {changes or 'as shipped'} {options or ''}; "
            f"bags: {' '.join(args.bags)}\n"
            + pit_summary(values) + scores.summary())
    tmp = out / f".pit_{args.variant}.txt.tmp"
    tmp.write_text(text)
    tmp.replace(out / f"pit_{args.variant}.txt")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
