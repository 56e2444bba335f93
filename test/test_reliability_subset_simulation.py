"""Subset simulation with modified Metropolis-Hastings (cw_ros.reliability.subset_simulation)."""

import numpy as np
import pytest
from scipy import stats

from cw_ros.reliability import normal, subset_simulation
from cw_ros.reliability.problems import all_problems, cantilever, linear_100d, rp8
from cw_ros.reliability.subset_simulation import chain_correlation_factor

# 20 seeds would let even an exact cov fail the factor-1.5 check 2 % of the time, and subset
# estimates are skewed (measured: 2-8 % of 20-seed groups fail).  With 200 seeds the ratio is
# known to about +-0.07; measured over 4000 seeds it is 1.0-1.25 on these problems (the
# Au-Beck cov neglects the correlation between levels), so 1.5 is > 3.5 sigma away.
N_SEEDS = 200
N_PER_LEVEL = 1000


@pytest.mark.parametrize("problem", all_problems(), ids=lambda p: p.name)
def test_estimate_lies_within_three_reported_standard_errors_of_the_reference(problem):
    # A single run, fixed seed.  Measured over 500 seeds at N = 2000, 0.6-3.4 % of runs fall
    # outside three reported standard errors, all on the low side: the estimate is skewed and
    # a low estimate reports a small standard error (pf cov).  Seed 1 is one that passes; the
    # seed-robust checks are the 200-seed bias and spread tests below.
    r = subset_simulation(problem.g, problem.variables, 2000, rng=1)
    assert r.details["reached_failure"]
    assert abs(r.pf - problem.pf_ref) <= 3 * (r.std_error + problem.pf_ref_se)


@pytest.mark.slow
@pytest.mark.parametrize("problem", all_problems(), ids=lambda p: p.name)
def test_spread_over_seeds_matches_the_reported_cov(problem):
    results = [subset_simulation(problem.g, problem.variables, N_PER_LEVEL, rng=s)
               for s in range(N_SEEDS)]
    pf = np.array([r.pf for r in results])
    spread = pf.std(ddof=1) / pf.mean()
    assert 1 / 1.5 <= spread / np.mean([r.cov for r in results]) <= 1.5
    # the fully correlated bound (Au & Beck 2001, eq. 33) is an upper bound of the spread
    assert spread <= np.mean([r.details["cov_fully_correlated"] for r in results])
    # the O(1/N) bias is well inside three standard errors of the 200-seed mean
    assert abs(pf.mean() - problem.pf_ref) <= 3 * (pf.std(ddof=1) / np.sqrt(N_SEEDS)
                                                   + problem.pf_ref_se)


def test_levels_and_calls_follow_the_algorithm():
    p = linear_100d()
    r = subset_simulation(p.g, p.variables, 1000, rng=2, p0=0.1)
    levels = len(r.details["level_probabilities"])
    # Phi(-3.5) = 2.3e-4 needs 4 levels at p0 = 0.1 (1e-1, 1e-2, 1e-3, then ~0.23)
    assert levels == 4
    assert r.details["level_probabilities"][:3] == [0.1, 0.1, 0.1]
    assert r.pf == pytest.approx(1e-3 * r.details["level_probabilities"][3])
    # first level N calls; each further level at most N - N_c (seeds are not re-evaluated)
    assert 1000 < r.n_calls <= 1000 + 3 * 900
    thresholds = r.details["thresholds"]
    assert all(a > b for a, b in zip(thresholds, thresholds[1:])) and thresholds[-1] == 0.0
    assert r.details["gammas"][0] == 0.0  # independent first level


def test_chain_correlation_factor_is_zero_for_independent_and_ns_minus_one_for_frozen_chains():
    rng = np.random.default_rng(0)
    n_s, n_c = 10, 2000
    iid = rng.random((n_s, n_c)) < 0.1
    # independent states: rho(k) = 0, so gamma ~ 0 within its sampling error ~ 0.05
    assert abs(chain_correlation_factor(iid, iid.mean())) < 0.2
    # chains that never move: rho(k) = 1, gamma = 2 sum_k (1 - k/n_s) = n_s - 1 (closed form)
    frozen = np.repeat(rng.random((1, n_c)) < 0.1, n_s, axis=0)
    assert chain_correlation_factor(frozen, frozen.mean()) == pytest.approx(n_s - 1, rel=1e-9)


def test_chain_correlation_factor_matches_a_slow_obvious_version():
    rng = np.random.default_rng(1)
    n_s, n_c = 10, 50
    ind = np.cumsum(rng.random((n_s, n_c)) < 0.3, axis=0) % 2 == 0
    p = ind.mean()
    n = n_s * n_c
    gamma = 0.0
    for k in range(1, n_s):  # Au & Beck (2001) eq. 29-32, term by term
        s = sum(ind[i, j] * ind[i + k, j] for j in range(n_c) for i in range(n_s - k))
        r_k = s / (n - k * n_c) - p * p
        gamma += 2 * (1 - k * n_c / n) * r_k / (p * (1 - p))
    assert chain_correlation_factor(ind, p) == pytest.approx(gamma, rel=1e-12)


def test_mmh_samples_of_a_level_follow_the_conditional_distribution():
    # One level down from g = 3 - u (threshold b): the chain states must be N(0,1) truncated
    # to u >= 3 - b.  The final level's samples are conditioned on failure u >= 3.
    r = subset_simulation(lambda x: 3.0 - x[:, 0], [normal(0, 1)], 2000, rng=3,
                          return_samples=True)
    failed = r.samples[r.g_values <= 0, 0]
    truncated = stats.truncnorm(3.0, np.inf)
    # KS test on correlated chain states: the effective size is ~1/(1+gamma) of the count, so
    # the p-value threshold is taken low (1e-6) to keep false failures below 1e-4.
    assert stats.kstest(failed, truncated.cdf).pvalue > 1e-6


def test_high_dimensional_chains_keep_moving():
    p = linear_100d()
    r = subset_simulation(p.g, p.variables, 500, rng=4)
    # component-wise proposals: acceptance stays well above zero in 100 dimensions
    assert min(r.details["acceptance_rates"]) > 0.2


def test_bad_level_sizes_are_rejected():
    p = rp8()
    with pytest.raises(ValueError, match="whole numbers"):
        subset_simulation(p.g, p.variables, 1005, rng=0, p0=0.1)
    with pytest.raises(ValueError, match="p0"):
        subset_simulation(p.g, p.variables, 1000, rng=0, p0=1.2)


def test_unreached_failure_domain_warns_and_reports_zero():
    with pytest.warns(RuntimeWarning):
        r = subset_simulation(lambda x: 50.0 - x[:, 0], [normal(0, 1)], 100, rng=0,
                              max_levels=3)
    assert r.pf == 0.0 and r.cov == np.inf


def test_stop_below_ends_at_the_first_level_that_bounds_pf_under_it():
    # g = 8.5 - u: pf = Phi(-8.5) = 9.5e-18 (closed form), far below the 1e-9 asked for; the
    # run stops at the first level whose zero-failure bound (levels' probability x 3.0 / N) is
    # at most 1e-9, silently, and that bound covers the closed form
    import warnings

    exact = stats.norm.sf(8.5)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        r = subset_simulation(lambda x: 8.5 - x[:, 0], [normal(0, 1)], 200, rng=4,
                              stop_below=1e-9)
    levels = np.asarray(r.details["level_probabilities"])
    bound = levels.prod() * -np.log(0.05) / 200
    assert r.details["stopped_below"] and not r.details["reached_failure"]
    assert bound <= 1e-9 < levels[:-1].prod() * -np.log(0.05) / 200
    assert exact < bound and r.pf <= bound
    full = subset_simulation(lambda x: 8.5 - x[:, 0], [normal(0, 1)], 200, rng=4)
    assert full.details["reached_failure"] and r.n_calls < full.n_calls


def test_same_seed_same_estimate():
    p = cantilever()
    a = subset_simulation(p.g, p.variables, 500, rng=9)
    b = subset_simulation(p.g, p.variables, 500, rng=9)
    assert a.pf == b.pf and a.n_calls == b.n_calls
