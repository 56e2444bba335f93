"""``crosswind bags backtest BAG... --site SITE``: score the level forecasts against a record.

Registered under ``crosswind bags`` (a small hook in :mod:`cw_ros.commands.bags`).  Each bag is
analysed as ``crosswind bags analyze`` does, the forecasts the ``warning_forecast`` node would
publish are computed from the analysis, and they are scored (several bags: pooled):
Brier score and skill against persistence and climatology per horizon, the reliability
diagram (``reliability.png``), the lead time of each rise and the lifting time error
(``backtest.txt``); see :mod:`cw_ros.batch.forecast`.  ``--fit-calibration`` fits the site's
own recalibration of the rise probabilities on the raw forecasts and writes it to
``calibration.json``; ``--calibration FILE`` applies one (:mod:`cw_ros.batch.recalibration`).
"""

import pathlib

from cw_ros.warning.forecast import MODELS, ForecastSettings


def add_backtest_parser(sub):
    """Add ``backtest`` to the ``crosswind bags`` subparsers."""
    p = sub.add_parser("backtest", help="score the level forecasts against what happened",
                       description=__doc__.split("\n\n")[1])
    p.add_argument("bag", type=pathlib.Path, nargs="+", help="rosbag2 folder(s) or .mcap")
    p.add_argument("--site", type=pathlib.Path, required=True, help="site YAML file")
    p.add_argument("--policy", default=None, help="policy (default: the site's)")
    p.add_argument("--out", type=pathlib.Path, default=None,
                   help="output folder (default: BAG-backtest beside the first bag)")
    p.add_argument("--seed", type=int, default=0, help="seed of the Monte Carlo paths")
    p.add_argument("--paths", type=int, default=ForecastSettings.n_paths,
                   help="Monte Carlo paths per forecast")
    p.add_argument("--period", type=float, default=ForecastSettings.period, metavar="S",
                   help="a forecast every S seconds (default the node's, 60; a multiple of "
                        "60): longer makes a long record cheaper to score")
    p.add_argument("--model", default=ForecastSettings.model, choices=MODELS,
                   help="the forecast's time-series model (default the node's, structural)")
    p.add_argument("--pool-losses", type=pathlib.Path, default=None, metavar="FILE",
                   help="model pool: start every record from the losses in FILE (a "
                        "pool_losses.json an earlier backtest wrote; default equal weights)")
    p.add_argument("--calibration", type=pathlib.Path, default=None, metavar="FILE",
                   help="recalibrate the rise probabilities with FILE (a calibration.json "
                        "that --fit-calibration wrote for this site and model)")
    p.add_argument("--fit-calibration", action="store_true",
                   help="fit the site's recalibration on these records' raw forecasts and "
                        "write it to OUT/calibration.json")
    p.set_defaults(func=run_backtest_command)


def run_backtest_command(args):
    """``crosswind bags backtest``."""
    from cw_ros.batch.forecast import pooled_pairs, run_backtest
    from cw_ros.batch.recalibration import fit_calibration, read_calibration, write_calibration
    from cw_ros.warning.site import load_site

    first = args.bag[0]
    out = args.out or first.with_name(first.name.removesuffix(".mcap") + "-backtest")
    if args.pool_losses is not None and args.model != "pool":
        raise SystemExit(f"--pool-losses: only with --model pool, not {args.model}")
    if (args.calibration is not None or args.fit_calibration) and args.model == "pool":
        raise SystemExit("--calibration, --fit-calibration: not with --model pool (its members "
                         "would be recalibrated, not the pooled probability)")
    if args.calibration is not None and args.fit_calibration:
        raise SystemExit("--fit-calibration fits on the raw forecasts: not with --calibration")
    site = load_site(args.site)
    calibration = ()
    if args.calibration is not None:
        try:
            calibration = read_calibration(args.calibration, site,
                                           ForecastSettings.horizons, args.model)
        except (OSError, ValueError) as exc:
            raise SystemExit(f"--calibration: {exc}") from None
    settings = ForecastSettings(seed=args.seed, n_paths=args.paths, period=args.period,
                                model=args.model, calibration=calibration)
    scores, records = run_backtest(args.bag, site, out, policy=args.policy,
                                   settings=settings, pool_losses=args.pool_losses)
    print(f"{sum(len(f) for f, _ in records)} forecasts over {len(records)} record(s)")
    print(scores.summary(), end="")
    print(f"reliability diagram: {out / 'reliability.png'}")
    print(f"report: {out / 'backtest.txt'}")
    if args.model == "pool":
        print(f"pool losses: {out / 'pool_losses.json'}")
    if args.fit_calibration:
        fitted, lines = fit_calibration(pooled_pairs(records), settings.horizons)
        write_calibration(out / "calibration.json", fitted, site.site_id, args.model, args.bag)
        print("recalibration fitted on the raw forecasts:\n  " + "\n  ".join(lines))
        print(f"calibration: {out / 'calibration.json'}")
    return 0
