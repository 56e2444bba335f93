"""The Weibull refit's Newton iteration is scipy's ``root_scalar(method="newton")``, bit for bit.

``cw_ros.wind.weibull.newton`` replaced the scipy call (its wrapper cost ~0.3 ms per refit, the
largest part of a statistics snapshot); the rolling statistics' ``weibull_shape`` must not move
by one ulp, so the reference here is scipy itself on the same function, exact equality.
"""

import math

import numpy as np
import pytest
from scipy import optimize, stats

from cw_ros.wind.weibull import _weibull_mle, newton, weibull_fit


def _eq_2_18(values, counts):
    """g(k) = 1/k - sum w l / sum w and its derivative, as the fit builds it (eq. 2.18)."""
    n = counts.sum()
    ln_u = np.log(values)
    centred = ln_u - float(np.dot(counts, ln_u) / n)
    top = centred.max()

    def g(k):
        w = counts * np.exp(k * (centred - top))
        s0 = w.sum()
        m1 = np.dot(w, centred) / s0
        m2 = np.dot(w, centred * centred) / s0
        return 1.0 / k - m1, -1.0 / (k * k) - (m2 - m1 * m1)
    return g, math.pi / math.sqrt(6.0 * float(np.dot(counts, centred * centred) / n))


def _scipy(g, x0, xtol, maxiter):
    sol = optimize.root_scalar(g, x0=x0, fprime=True, method="newton", xtol=xtol,
                               maxiter=maxiter)
    return sol.root if sol.converged else math.nan


@pytest.mark.parametrize("seed", range(40))
def test_newton_equals_scipy_root_scalar_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    shape = rng.uniform(0.8, 4.0)
    speeds = np.round(rng.weibull(shape, rng.integers(30, 5000)) * rng.uniform(2, 15), 2)
    values, counts = np.unique(np.maximum(speeds, 0.001), return_counts=True)
    g, k0 = _eq_2_18(values, counts.astype(float))
    for start in (k0, 0.5 * k0, 3.0 * k0):       # near and far starts: 3 to ~20 iterations
        for maxiter in (100, 3):                 # 3: scipy stops unconverged on the far starts
            ours, ref = newton(g, start, 1e-13, maxiter), _scipy(g, start, 1e-13, maxiter)
            assert (ours == ref) or (math.isnan(ours) and math.isnan(ref)), (start, maxiter)


def test_newton_reports_no_root_where_scipy_reports_no_convergence():
    flat = lambda k: (1.0, 0.0)            # noqa: E731  f' = 0 at the start
    assert math.isnan(newton(flat, 1.0, 1e-13, 100)) and math.isnan(_scipy(flat, 1.0, 1e-13, 100))
    root = lambda k: (0.0, 1.0)            # noqa: E731  f = 0 at the start: the start is the root
    assert newton(root, 2.5, 1e-13, 100) == _scipy(root, 2.5, 1e-13, 100) == 2.5


def test_fit_still_matches_scipy_weibull_min_fit():
    # the whole fit against scipy's own MLE (an independent optimiser: its tolerance, not ours)
    speeds = np.random.default_rng(3).weibull(2.1, 4000) * 8.0
    k, b = weibull_fit(speeds)
    k_ref, _, b_ref = stats.weibull_min.fit(speeds, floc=0)
    assert k == pytest.approx(k_ref, rel=1e-4) and b == pytest.approx(b_ref, rel=1e-4)
    values, counts = np.unique(speeds, return_counts=True)
    assert _weibull_mle(values, counts) == (k, b)
