"""The one-step errors of the structural model's fits: their memory and their dependence.

``python scripts/forecast_residuals.py OUT_DIR BAG [BAG ...] [--every N]``: analyses each bag
with the demo viaduct site, builds each anemometer's 60-s grid as the forecaster does, and
fits the damped trends of ``ln u0`` and of the unwrapped direction
(:class:`cw_ros.warning.forecast.DampedTrend`) to the last ``history`` at every ``N``-th grid
point (default 10) with and without the rolling mean's window exit; prints

- the median over the fits of the autocorrelation of the one-step errors (at the most
  probable smoothing parameters) at lags 1-12: the 10-min mean on the 60-s grid is a moving
  average over ten steps, whose trace is a negative correlation at lag ten;
- the median and 10-90 % range of the correlation between the errors of ``ln u0`` and of the
  direction at the same grid points (the structural model takes them as independent);
- the posterior mean of the window-exit share ``gamma``.
"""

import argparse
import math
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
SITE = ROOT / "config" / "sites" / "demo_viaduct.yaml"


def autocorrelation(r, lags=12):
    """Sample autocorrelation of the finite values of ``r`` at lags 1..``lags`` (gaps: 0)."""
    r = np.where(np.isfinite(r), r, np.nan)
    r = r - np.nanmean(r)
    r = np.where(np.isfinite(r), r, 0.0)
    return [float(r[k:] @ r[:-k] / (r @ r)) for k in range(1, lags + 1)]


def main(argv=None):
    """Fit at every N-th grid point and print the errors' memory and dependence."""
    from cw_ros.batch.analyze import analyze
    from cw_ros.batch.forecast import realised_forecaster, statistics_of_analysis
    from cw_ros.warning.forecast import DampedTrend, ForecastSettings
    from cw_ros.warning.site import load_site

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out")
    parser.add_argument("bags", nargs="+")
    parser.add_argument("--every", type=int, default=10)
    args = parser.parse_args(argv)
    site = load_site(SITE)
    st = ForecastSettings()
    n = int(st.history / st.step)
    rows = {m: {"u": [], "d": [], "cross": [], "gamma_u": [], "gamma_d": []} for m in (1, 10)}
    for bag in args.bags:
        work = pathlib.Path(args.out) / f"an_{pathlib.Path(bag).name}"
        analyze(bag, site, out=work, plot=False)
        statistics = statistics_of_analysis(work)
        grid = realised_forecaster(site, {}, "risk", st, statistics)
        window = {a: float(s.window) for a, s in statistics}
        for a in site.anemometers:
            bins = grid._series[a.id].bins
            if not bins:
                continue
            steps = max(int(round(window[a.id] / st.step)), 1)
            first, last = min(bins), max(bins)
            for k_now in range(first + 3 * st.min_points, last + 1, args.every):
                entries = [bins.get(k) for k in range(k_now - n, k_now + 1)]
                u = np.array([math.nan if e is None else e[0] for e in entries])
                d = np.array([math.nan if e is None else e[2] for e in entries])
                ok = np.isfinite(d)
                d[ok] = np.unwrap(d[ok])
                if not (math.isfinite(u[-1]) and math.isfinite(d[-1])):
                    continue
                for m in (1, steps):
                    fu = DampedTrend.fit(u, st.min_points, m)
                    fd = DampedTrend.fit(d, st.min_points, m)
                    if fu is None or fd is None:
                        continue
                    r = rows[1 if m == 1 else 10]
                    r["u"].append(autocorrelation(fu.residuals))
                    r["d"].append(autocorrelation(fd.residuals))
                    both = np.isfinite(fu.residuals) & np.isfinite(fd.residuals)
                    r["cross"].append(np.corrcoef(fu.residuals[both], fd.residuals[both])[0, 1])
                    r["gamma_u"].append(float(fu.weights @ fu.gamma))
                    r["gamma_d"].append(float(fd.weights @ fd.gamma))
    lines = [f"bags: {' '.join(args.bags)}; fits every {args.every} grid points"]
    for m, r in rows.items():
        if not r["u"]:
            continue
        label = "plain ETS" if m == 1 else "with the window exit"
        for name, key in (("ln u0", "u"), ("direction", "d")):
            ac = np.median(np.array(r[key]), axis=0)
            lines.append(f"{label}, {name}: one-step error autocorrelation at lags 1-12, "
                         f"median of {len(r[key])} fits: " + " ".join(f"{x:+.2f}" for x in ac))
        c = np.array(r["cross"])
        lines.append(f"{label}: correlation of the errors of ln u0 and direction: median "
                     f"{np.median(c):+.3f}, 10-90 % {np.quantile(c, 0.1):+.3f} .. "
                     f"{np.quantile(c, 0.9):+.3f}")
        if m > 1:
            lines.append(f"{label}: posterior mean gamma, median over the fits: ln u0 "
                         f"{np.median(r['gamma_u']):.2f}, direction "
                         f"{np.median(r['gamma_d']):.2f}")
    text = "\n".join(lines) + "\n"
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
