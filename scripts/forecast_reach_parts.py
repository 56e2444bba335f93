"""How much of the reach's change the structural model leaves out: direction against the rest.

``python scripts/forecast_reach_parts.py OUT_DIR BAG [BAG ...] [--every N]``: analyses each
bag with the demo viaduct site (risk policy) and, at every ``N``-th 60-s grid point ``T``
(default 5) of each anemometer, for every class and level 1-3 and every horizon ``h``, splits
the realised change of ``ln u_reach`` from ``T`` to ``T + h`` into

- the *direction* part: the reach at the direction of ``T + h`` with every other statistic
  of ``T`` (turbulence intensity, gust factor, gust rate: what the structural model holds)
  minus the reach at ``T``;
- the *rest*: the realised reach at ``T + h`` minus that (what holding the turbulence
  intensity and gust factor over the horizon leaves out);

and prints their means, mean absolute values and standard deviations (finite reaches only).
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
    """Split the realised changes of the reach and print the two parts' sizes."""
    from cw_ros.batch.analyze import analyze
    from cw_ros.batch.forecast import statistics_of_analysis
    from cw_ros.warning.forecast import ForecastSettings, WarningForecaster
    from cw_ros.warning.site import load_site, load_site_surfaces
    from cw_ros.wind.statistics import QUALITY_STALE

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out")
    parser.add_argument("bags", nargs="+")
    parser.add_argument("--every", type=int, default=5)
    args = parser.parse_args(argv)
    site = load_site(SITE)
    surfaces = load_site_surfaces(site, missing_ok=True)
    st = ForecastSettings()
    f = WarningForecaster(site, surfaces, settings=st)
    parts = {h: [] for h in st.horizons}
    for bag in args.bags:
        work = pathlib.Path(args.out) / f"an_{pathlib.Path(bag).name}"
        analyze(bag, site, out=work, plot=False)
        grid = {}
        for a_id, s in statistics_of_analysis(work):      # first valid snapshot per bin
            if int(s.quality) == QUALITY_STALE or not (math.isfinite(s.mean_speed)
                                                       and s.mean_speed > 0):
                continue
            grid.setdefault(a_id, {}).setdefault(math.floor(float(s.stamp) / st.step), s)
        for a in site.anemometers:
            bins = grid.get(a.id, {})
            for k in sorted(bins)[::args.every]:
                s0 = bins[k]
                for h in st.horizons:
                    s1 = bins.get(k + int(round(h / st.step)))
                    if s1 is None:
                        continue
                    turned = dataclasses.replace(s0, mean_direction=s1.mean_direction)
                    for c in site.classes:
                        r0, rd, r1 = (f._log_reach(a, s, c, 1) for s in (s0, turned, s1))
                        if r0 is None or rd is None or r1 is None:
                            continue
                        for level in range(3):
                            x = (r0[level], rd[level], r1[level])
                            if all(math.isfinite(v) for v in x):
                                parts[h].append((x[1] - x[0], x[2] - x[1]))
    print(f"bags: {' '.join(args.bags)}; every {args.every} grid points")
    for h, v in parts.items():
        v = np.array(v)
        if not len(v):
            continue
        d, rest = v.T
        print(f"{h / 60:3.0f} min, n {len(v):6d}: change of ln u_reach by the direction mean "
              f"{d.mean():+.4f}, mean |.| {np.abs(d).mean():.4f}, sd {d.std():.4f}; by the "
              f"rest (turbulence, gust factor) mean {rest.mean():+.4f}, mean |.| "
              f"{np.abs(rest).mean():.4f}, sd {rest.std():.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
