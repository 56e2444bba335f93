"""The compiled Weibull fit (eq. 2.18-2.19) against independent solutions of the same equations.

``cw_ros.wind.weibull._weibull_mle`` is one numba loop for the live statistics
(``RollingHistogram.fit``) and the batch analysis (``RecordStatistics.weibull`` and
``window_fits``).  The references: eq. 2.18 solved by scipy's ``brentq`` on a numpy
transcription of the equation, to 1e-15 (the root is a plain number: any correct solver gives
it to its own tolerance), and ``scipy.stats.weibull_min.fit`` (an independent optimiser, at its
own tolerance).
"""

import math
import pathlib

import numpy as np
import pytest
from scipy import optimize, stats

from cw_ros.wind.weibull import (RollingHistogram, _weibull_mle, histogram_fit, weibull_fit,
                                 window_fits)


def _reference(values, counts):
    """Eq. 2.18 by brentq and eq. 2.19 in numpy (float64), for distinct values with counts."""
    ln_u = np.log(values)
    n = counts.sum()

    def g(k):                                   # eq. 2.18: 1/k + mean ln u - sum u^k ln u / sum u^k
        w = counts * np.exp(k * (ln_u - ln_u.max()))
        return 1.0 / k + np.dot(counts, ln_u) / n - np.dot(w, ln_u) / w.sum()
    k = optimize.brentq(g, 1e-3, 1e3, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    b = (np.dot(counts, np.exp(k * (ln_u - ln_u.max()))) / n) ** (1.0 / k) * values.max()
    return k, b


def _sample(seed):
    rng = np.random.default_rng(seed)
    shape = rng.uniform(0.7, 4.5)
    speeds = rng.weibull(shape, int(rng.integers(30, 8000))) * rng.uniform(2, 15)
    speeds = np.round(speeds, int(rng.integers(0, 3)))
    return np.unique(np.maximum(speeds, 0.001), return_counts=True)


@pytest.mark.parametrize("seed", range(40))
def test_fit_solves_eq_2_18_and_2_19(seed):
    values, counts = _sample(seed)
    k, b = _weibull_mle(values, counts.astype(float))
    k_ref, b_ref = _reference(values, counts.astype(float))
    # measured: at most 2e-14 apart over 3000 such samples; the rest is the equation's condition
    assert k == pytest.approx(k_ref, rel=1e-12) and b == pytest.approx(b_ref, rel=1e-12)


@pytest.mark.parametrize("seed", range(10))
def test_bisection_fallback_finds_the_same_root(seed):
    # one Newton step cannot converge: the bracket and bisection take over
    values, counts = _sample(seed)
    newton = _weibull_mle(values, counts.astype(float))
    fallback = _weibull_mle(values, counts.astype(float), 1)
    assert fallback == pytest.approx(newton, rel=1e-13)


def test_fewer_than_two_distinct_values_give_nan():
    assert all(math.isnan(x) for x in _weibull_mle(np.array([5.0]), np.array([40.0])))
    assert all(math.isnan(x) for x in _weibull_mle(np.array([5.0, 6.0]), np.array([1.0, 0.0])))
    with pytest.raises(ValueError, match="two distinct"):
        weibull_fit([3.0, 3.0, 3.0])


def test_fit_matches_scipy_weibull_min_fit():
    # the whole fit against scipy's own MLE (an independent optimiser: its tolerance, not ours)
    speeds = np.random.default_rng(3).weibull(2.1, 4000) * 8.0
    k, b = weibull_fit(speeds)
    k_ref, _, b_ref = stats.weibull_min.fit(speeds, floc=0)
    assert k == pytest.approx(k_ref, rel=1e-4) and b == pytest.approx(b_ref, rel=1e-4)


def test_window_fits_equal_the_rolling_histogram_bit_for_bit():
    # a record with a 600-s window that empties over a gap; calms in the zero bin
    rng = np.random.default_rng(7)
    t = np.cumsum(rng.uniform(0.5, 1.5, 5000))
    t[2500:] += 900.0
    u = np.clip(np.round(rng.weibull(2.0, t.size) * 9.0, 1), 0.0, None)
    u[100:160] = 0.0
    hist = RollingHistogram(600.0, 0.1, 60.0)
    bins = np.minimum((u / 0.1 + 0.5).astype(np.int64), hist.nbins - 1)
    first = np.searchsorted(t, t - 600.0, side="right")   # samples older than the window left
    rows = np.sort(rng.choice(t.size, 700, replace=False))
    shape, scale = window_fits(bins, first, rows, hist.nbins, 0.1, 20)
    want = {}
    for i in range(t.size):
        hist.add(t[i], u[i])
        want[i] = hist.fit() if len(hist) >= 20 else (math.nan, math.nan)
    got = {int(r): (s, c) for r, s, c in zip(rows, shape, scale)}
    for r, (s, c) in got.items():
        k, b = want[r]
        assert (s, c) == (k, b) or (math.isnan(s) and math.isnan(k)), r
    assert histogram_fit(hist.counts, 0.1) == hist.fit()


WARM_UP_CHECK = """
import math
from cw_ros.wind import weibull
from cw_ros.wind.statistics import RollingWindStatistics
assert not weibull.histogram_fit.signatures
shape, scale = weibull.warm_up()
assert math.isfinite(shape) and math.isfinite(scale)
signatures = list(weibull.histogram_fit.signatures)
assert len(signatures) == 1, signatures
stats = RollingWindStatistics(window=600.0)
for i in range(400):     # past weibull_min_samples, across a refit boundary
    stats.update(60.0 * 1000 + 0.5 * i, 5.0 + math.sin(i), 1.0, math.nan)
assert math.isfinite(stats.weibull()[0])
assert list(weibull.histogram_fit.signatures) == signatures, weibull.histogram_fit.signatures
"""


def test_warm_up_compiles_the_signature_the_live_statistics_fit_with():
    """A node's start-up compiles the fit (weibull.warm_up) so its first minute of samples does
    not wait 0.3-0.7 s for numba: useless unless it is the specialisation the live statistics
    call.  In a fresh interpreter: nothing compiled before, one signature after the warm-up,
    and a fit by RollingWindStatistics adds none."""
    import subprocess
    import sys

    root = pathlib.Path(__file__).resolve().parents[1]
    done = subprocess.run([sys.executable, "-c", WARM_UP_CHECK], cwd=root, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
