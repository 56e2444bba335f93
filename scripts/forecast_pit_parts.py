"""PIT of the structural model's two forecasts alone: ln u0 and the direction at T + h.

``python scripts/forecast_pit_parts.py OUT_DIR BAG [BAG ...] [--every N] [--plain]``:
analyses each bag with the demo viaduct site, feeds the statistics to a forecaster as the
node does, and at every ``N``-th forecast time (default 2) draws the structural model's paths
of ``ln u0`` and of the unwrapped direction at each valid anemometer exactly as a forecast
does (same fits, same seeded draws), then prints per horizon the PIT histogram (deciles) of
the realised ``ln u0`` and direction at ``T + h`` among the paths, and the mean forecast and
realised changes.  ``--plain``: without the rolling mean's window exit; ``--model
passage``: the storm passage model (:mod:`cw_ros.wind.passage`) instead of the damped
trends.  No reach is evaluated: what the PIT of the margin (scripts/forecast_pit.py) shows
is split into its parts.
"""

import argparse
import dataclasses
import math
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"


def main(argv=None):
    """Draw the speed and direction paths at the forecast times; print their PIT."""
    from cw_ros.batch.analyze import analyze
    from cw_ros.batch.forecast import realised_forecaster, statistics_of_analysis
    from cw_ros.warning.forecast import ForecastSettings, WarningForecaster

    from cw_ros.warning.site import load_site

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out")
    parser.add_argument("bags", nargs="+")
    parser.add_argument("--every", type=int, default=2)
    parser.add_argument("--plain", action="store_true")
    parser.add_argument("--model", default="structural", choices=("structural", "passage"))
    args = parser.parse_args(argv)
    site = load_site(SITE)
    st = dataclasses.replace(ForecastSettings(), window_exit=not args.plain, model=args.model)
    steps = [int(round(h / st.step)) for h in st.horizons]
    rows = {h: [] for h in st.horizons}
    for bag in args.bags:
        work = pathlib.Path(args.out) / f"an_{pathlib.Path(bag).name}"
        analyze(bag, site, out=work, plot=False)
        statistics = statistics_of_analysis(work)
        realised = realised_forecaster(site, {}, "risk", st, statistics)
        f = WarningForecaster(site, {}, settings=st)
        stamps = [float(s.stamp) for _, s in statistics]
        t0 = math.ceil(min(stamps) / st.period) * st.period
        times = np.arange(t0, max(stamps), st.period)[::args.every]
        i = 0
        for now in times:
            while i < len(statistics) and float(statistics[i][1].stamp) <= now:
                f.add_statistics(*statistics[i])
                i += 1
            k_now = math.floor(now / st.step)
            counts = {"fits": 0, "short": 0, "rho": []}
            _, paths = f._structural(f._valid(now), k_now, f._draws(now), counts)
            for a_id, (log_u, direction) in paths.items():
                bins = realised._series[a_id].bins
                e0 = bins.get(k_now)
                if e0 is None:
                    continue
                for h, n in zip(st.horizons, steps):
                    e1 = bins.get(k_now + n)
                    if e1 is None:
                        continue
                    pu = float((log_u[:, n - 1] < e1[0]).mean())
                    du = e1[0] - e0[0]
                    mu = float(log_u[:, n - 1].mean()) - e0[0]
                    if direction is None or not math.isfinite(e1[2]):
                        rows[h].append((pu, du, mu, math.nan, math.nan, math.nan))
                        continue
                    # the realised direction unwrapped to the nearest turn of the paths' start
                    d_now = f._series[a_id].bins[k_now][2]
                    start = float(np.median(direction[:, 0]))
                    d1 = e1[2] + 2 * math.pi * round((start + (e1[2] - d_now) * 0 - e1[2])
                                                     / (2 * math.pi))
                    d1 += 2 * math.pi * round((start - d1) / (2 * math.pi))
                    dd = d1 - start
                    if abs(dd) > math.pi:
                        dd -= 2 * math.pi * round(dd / (2 * math.pi))
                    d1 = start + dd
                    pd = float((direction[:, n - 1] < d1).mean())
                    md = float(direction[:, n - 1].mean()) - start
                    rows[h].append((pu, du, mu, pd, dd, md))
        print(f"{bag} done", flush=True)
    print(f"bags: {' '.join(args.bags)}; model {args.model}, window exit "
          f"{'off' if args.plain else 'on'}")
    for h, v in rows.items():
        v = np.array(v)
        for j, name in ((0, "ln u0"), (3, "direction")):
            x = v[:, j][np.isfinite(v[:, j])]
            hist = np.histogram(x, bins=10, range=(0, 1))[0] / max(x.size, 1)
            ch = v[:, j + 1][np.isfinite(v[:, j + 1])]
            fc = v[:, j + 2][np.isfinite(v[:, j + 2])]
            unit = 1.0 if j == 0 else 180 / math.pi
            print(f"PIT {name:>9} at {h / 60:3.0f} min (n {x.size:5d}): "
                  + " ".join(f"{b:.3f}" for b in hist)
                  + f"; realised change {ch.mean() * unit:+.3f}, forecast mean change "
                  f"{fc.mean() * unit:+.3f}{'' if j == 0 else ' deg'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
