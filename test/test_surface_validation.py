"""The build's estimate at a warning-level grid point against crude Monte Carlo.

The CI-sized version of ``bench/validate_dynamic_points.py``: one point of the default grid
where crude Monte Carlo is cheap (the train, 1 ms a call: u0 20 m/s, 160 km/h, alpha_w 0,
straight track; P_G near 2e-2, between the advisory and the closure levels), estimated as the
build estimates a column's first point (``dynamic.estimate_point`` with the default settings:
amplitude axis, screen, adaptive lines below 1e-2, hand-over) with several seeds, and by crude
Monte Carlo (eq. 5.12-5.14) on the same limit state with a seed of its own.  Crude Monte Carlo
is the reference: it depends on no direction, root or Markov chain of the build's methods.
"""

import math

import numpy as np
import pytest
from scipy import stats

from cw_ros.reliability import monte_carlo
from cw_ros.reliability.result import lognormal_ci
from cw_ros.surfaces import dynamic
from cw_ros.vehicles.rail_vehicle import RailVehicle

POINT = (20.0, 160.0 / 3.6, 0.0, "straight")   # u0 m/s, v0 m/s, alpha_w rad, track
MC_SAMPLES = 10_000                             # about 190 failures: cov 0.07
SEEDS = 4                                       # estimates by the build's method


@pytest.mark.slow
def test_build_estimates_at_a_warning_level_point_agree_with_crude_monte_carlo(catalogue):
    vehicle = catalogue["train"]
    model = RailVehicle.from_vehicle(vehicle)
    settings = dynamic.preset_for(vehicle, "default")["settings"]

    def limit_state():
        return dynamic.make_limit_state("rail", model, *POINT, 0.05, settings)

    ls = limit_state()
    mc = monte_carlo(ls, ls.variables, MC_SAMPLES, rng=7, chunk_size=500)
    k = mc.details["n_failures"]
    wilson = stats.binomtest(k, MC_SAMPLES).proportion_ci(0.95, method="wilson")
    # the point lies in the band of the warning levels, where the check matters
    assert 5e-3 < mc.pf < 5e-2, mc.pf
    records = [dynamic.estimate_point(limit_state(), np.random.default_rng(
        dynamic.point_seed(20150101, "train", (8, 6, 0, s))), settings) for s in range(SEEDS)]
    for rec in records:
        assert rec["method"] in ("line_sampling", "subset_simulation")
        if rec["method"] == "line_sampling":
            assert rec["cov"] <= settings.target_cov
        # each estimate's 95 % interval overlaps crude Monte Carlo's (Wilson)
        low, high = lognormal_ci(rec["pf"], rec["cov"], 0.95)
        assert low <= wilson.high and wilson.low <= high, (rec, k, wilson)
    # their mean is not biased against crude Monte Carlo: within 3 standard errors of the
    # difference (the spread of the estimates and the binomial error)
    p = np.array([r["pf"] for r in records])
    se = math.sqrt(p.var(ddof=1) / p.size + mc.pf * (1.0 - mc.pf) / MC_SAMPLES)
    assert abs(p.mean() - mc.pf) <= 3.0 * se, (p, mc.pf, se)
