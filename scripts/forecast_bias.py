"""Where the forecast's bias comes from: the realised change of the margin split into its parts.

``python scripts/forecast_bias.py OUT_DIR [--variant NAME] BAG [BAG ...]`` (variants as in
``scripts/forecast_pit.py``; ``arima-shared`` is the first model): analyses each bag with the
demo viaduct site (risk policy), makes the forecasts, and prints

- per horizon, the realised change of the margin ``ln u0 - ln u_reach`` to the next level
  from ``T`` to ``T + h`` at each anemometer, split into the change of ``ln u0`` and of
  ``-ln u_reach``, against the forecast's mean change and the PIT tails (per bag too);
- the grid oracle: whether the realised grid margin's first passage (some anemometer's margin
  >= 0 within the horizon) equals the published rise (the conversion from a path to a level);
- per bag, the correlation between the two anemometers of the differences of ``ln u0`` on
  the grid and of their ARIMA(2,1,0) residuals, and the lag-10 and lag-1 autocorrelations of
  the differences (the innovations' dependence across anemometers, the moving mean's memory).
"""

import argparse
import dataclasses
import math
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))
from cw_ros.batch.analyze import analyze  # noqa: E402
from cw_ros.batch.forecast import (  # noqa: E402
    _feed, realised_forecaster, statistics_of_analysis,
)
from cw_ros.messages import CLOSED  # noqa: E402
from cw_ros.warning.forecast import (ForecastScheduler, ForecastSettings,  # noqa: E402
                                     WarningForecaster, _margin)
from cw_ros.warning.site import load_site, load_site_surfaces  # noqa: E402
from forecast_pit import VARIANTS  # noqa: E402

SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"
parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
parser.add_argument("out")
parser.add_argument("bags", nargs="+")
parser.add_argument("--variant", choices=sorted(VARIANTS), default="shipped")
args = parser.parse_args()
out, bags = pathlib.Path(args.out), args.bags
changes, options = VARIANTS[args.variant]
if options:
    raise SystemExit(f"variant {args.variant}: only the variants without ARModel.fit options")
site = load_site(SITE)
surfaces = load_site_surfaces(site, missing_ok=True)
st = dataclasses.replace(ForecastSettings(), **changes)


def main():
    """Analyse, forecast and print the decomposition, the oracle and the correlations."""
    rows, oracle, correlations = [], [], []
    for bag in bags:
        work = out / f"an_{pathlib.Path(bag).name}"
        result = analyze(bag, site, out=work, plot=False)
        statistics = statistics_of_analysis(work)
        correlations.append((pathlib.Path(bag).name, *_correlations(statistics)))
        _record(bag, result, statistics, rows, oracle)
    print("per bag: correlation between the anemometers of d ln u0 and of ARIMA(2,1,0) "
          "residuals; lag-10 and lag-1 autocorrelation of d ln u0 per anemometer")
    for name, *values in correlations:
        print(f"  {name}: " + " ".join(f"{x:.3f}" for x in values))
    for h in st.horizons:
        _decomposition(h, [r for r in rows if r[3] == h])
    print("oracle: the realised grid margin's first passage against the published rise")
    for h in st.horizons:
        g = np.array([x[4] for x in oracle if x[3] == h], dtype=bool)
        a = np.array([x[5] for x in oracle if x[3] == h], dtype=bool)
        print(f"  {h / 60:.0f} min, n {g.size}: grid {g.sum()}, published {a.sum()}, both "
              f"{np.sum(g & a)}, grid only {np.sum(g & ~a)}, published only {np.sum(~g & a)}")
    return 0


def _correlations(statistics):
    realised = realised_forecaster(site, surfaces, None, st, statistics)
    ids = [a.id for a in site.anemometers][:2]
    ks = sorted(set(realised._series[ids[0]].bins) & set(realised._series[ids[1]].bins))
    ds = [np.diff([realised._series[i].bins[k][0] for k in ks]) for i in ids]
    residuals = []
    for d in ds:
        x = np.column_stack([d[1:-1], d[:-2]])
        residuals.append(d[2:] - x @ np.linalg.lstsq(x, d[2:], rcond=None)[0])
    return (np.corrcoef(ds[0], ds[1])[0, 1], np.corrcoef(*residuals)[0, 1],
            *[np.corrcoef(d[:-10], d[10:])[0, 1] for d in ds],
            *[np.corrcoef(d[:-1], d[1:])[0, 1] for d in ds])


def _record(bag, result, statistics, rows, oracle):
    realised = realised_forecaster(site, surfaces, result.policies[0], st, statistics)
    steps = [int(round(h / st.step)) for h in st.horizons]
    states = result.states[result.policies[0]]

    class Recording(WarningForecaster):
        """Records the forecast margins and what the grid later held."""

        def forecast(self, now):
            """The forecast at ``now``, recorded."""
            made = super().forecast(now)
            k_now = math.floor(now / st.step)
            for c in self.site.classes:
                level = self._levels[c.name]
                if level >= CLOSED:
                    continue
                event = {h: False for h in st.horizons}
                known = {h: True for h in st.horizons}
                for a, _ in self._valid(now):
                    z = self.margin_paths(a.id, c.name, level + 1, now, max(steps))
                    bins = realised._series[a.id].bins
                    for h, n in zip(st.horizons, steps):
                        real = np.array([_margin(bins.get(k), c.name, level + 1)
                                         for k in range(k_now + 1, k_now + n + 1)])
                        if not (real.size and np.all(np.isfinite(real))):
                            known[h] = False
                            continue
                        event[h] |= bool(real.max() >= 0)
                        if z is None:
                            continue
                        e0, e1 = bins.get(k_now), bins.get(k_now + n)
                        z0 = _margin(e0, c.name, level + 1)
                        rows.append((bag, now, c.name, h, a.id, z0, real[-1] - z0,
                                     e1[0] - e0[0],
                                     e1[1][c.name][level] - e0[1][c.name][level],
                                     float(np.mean(z[:, n - 1])) - z0,
                                     float((z[:, n - 1] < real[-1]).mean())))
                for h in st.horizons:
                    if known[h] and now + h <= result.end:
                        rose = any(now < t <= now + h and lv > level
                                   for t, lv, _ in states[c.name])
                        oracle.append((bag, now, c.name, h, event[h], rose))
            return made

    forecaster = Recording(site, surfaces, policy=result.policies[0], settings=st)
    _feed(ForecastScheduler(forecaster), result, statistics, result.policies[0])


def _decomposition(h, selected):
    if not selected:
        return
    for bag in [None, *bags]:
        a = np.array([r[5:] for r in selected if bag is None or r[0] == bag], float)
        if not len(a):
            continue
        _, dz, dlnu, dlnr, mean, pit = a.T
        print(f"{h / 60:3.0f} min {'pooled' if bag is None else pathlib.Path(bag).name:>12} "
              f"n {len(a):5d}: realised change of the margin {dz.mean():+.4f} (ln u0 "
              f"{dlnu.mean():+.4f}, -ln u_reach {-dlnr.mean():+.4f}); forecast mean change "
              f"{mean.mean():+.4f}; PIT above 0.9 {np.mean(pit > 0.9):.2f}, below 0.1 "
              f"{np.mean(pit < 0.1):.2f}")


if __name__ == "__main__":
    raise SystemExit(main())
