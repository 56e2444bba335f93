"""Subset simulation (section 5.4.3, eq. 5.17) with the modified Metropolis-Hastings sampler.

``pf = P(F_1) prod_i P(F_i | F_(i-1))`` (eq. 5.17) over nested domains ``F_i = {g <= b_i}``
whose thresholds ``b_i`` are the ``p0`` quantiles of ``g`` among the samples of the previous
level, so each conditional probability is about ``p0``.  The samples of a level are Markov
chains started from the ``p0 N`` points below the threshold (seeds) and grown by the modified
(component-wise) Metropolis-Hastings algorithm of Au & Beck (2001): each coordinate of a
candidate is accepted against the standard normal density on its own, then the candidate as a
whole only if it stays in the current domain.  All chains advance together, one call of ``g``
per step on the batch of chains whose candidate moved.  There is no numba kernel: the Python
loops run over levels and chain steps (about 10 per level), each step is one vectorised numpy
operation over all chains, and the cost lies in ``g``.
"""

import warnings

import numpy as np

from cw_ros.reliability.result import (
    ReliabilityResult, check_confidence, generalised_beta, lognormal_ci,
)
from cw_ros.reliability.variables import as_model, limit_state_in_standard_space


def chain_correlation_factor(indicator, probability):
    """Correlation factor ``gamma`` of a level's estimate (Au & Beck 2001, eq. 29-32).

    Parameters
    ----------
    indicator : numpy.ndarray of bool, shape (n_s, n_c)
        ``I(g <= b)`` along ``n_c`` chains of ``n_s`` states each.
    probability : float
        Estimated conditional probability of the level.

    Returns
    -------
    float
        ``gamma = 2 sum_k (1 - k n_c / N) rho(k)`` with ``rho(k) = R(k) / R(0)``,
        ``R(k) = 1/(N - k n_c) sum_chains sum_l I_l I_(l+k) - p^2`` and ``R(0) = p (1 - p)``.
    """
    n_s, n_c = indicator.shape
    n = n_s * n_c
    r0 = probability * (1.0 - probability)
    if n_s < 2 or r0 <= 0.0:
        return 0.0
    ind = indicator.astype(float)
    gamma = 0.0
    for k in range(1, n_s):
        r_k = np.sum(ind[:-k] * ind[k:]) / (n - k * n_c) - probability ** 2
        gamma += 2.0 * (1.0 - k * n_c / n) * r_k / r0
    return float(gamma)


def _level_cov2(probability, n, gamma):
    """Squared cov of one level's estimate, ``(1 - P) / (N P) (1 + gamma)`` (Au & Beck eq. 28)."""
    return (1.0 - probability) / (n * probability) * (1.0 + gamma)


def _mmh_chains(G, seeds, g_seeds, threshold, n_s, rng, proposal_std):
    """Grow one chain of ``n_s`` states from each seed by modified Metropolis-Hastings."""
    n_c, d = seeds.shape
    chain_u = np.empty((n_s, n_c, d))
    chain_g = np.empty((n_s, n_c))
    chain_u[0], chain_g[0] = seeds, g_seeds
    accepted = 0
    for k in range(1, n_s):
        current = chain_u[k - 1]
        candidate = current + proposal_std * rng.standard_normal((n_c, d))
        # Component-wise acceptance against the standard normal density (symmetric proposal).
        log_ratio = 0.5 * (current * current - candidate * candidate)
        take = np.log(rng.random((n_c, d))) < log_ratio
        xi = np.where(take, candidate, current)
        moved = np.flatnonzero(take.any(axis=1))
        chain_u[k], chain_g[k] = current, chain_g[k - 1]
        if moved.size:
            g_xi = G(xi[moved])
            inside = g_xi <= threshold
            rows = moved[inside]
            chain_u[k, rows], chain_g[k, rows] = xi[rows], g_xi[inside]
            accepted += rows.size
    return chain_u, chain_g, accepted / max(1, (n_s - 1) * n_c)


def subset_simulation(g, variables, n_per_level, rng, p0=0.1, *, max_levels=20,
                      proposal_std=1.0, confidence=0.95, return_samples=False, stop_below=0.0):
    """Failure probability by subset simulation (eq. 5.17), Au & Beck (2001).

    Parameters
    ----------
    g : callable
        Limit state ``g(x) -> values`` for a batch ``x`` (n, d); failure where ``g <= 0``.
    variables : sequence or StochasticModel
        The random inputs.
    n_per_level : int
        Samples per level ``N``; ``p0 N`` must be a whole number of chains and ``1 / p0`` a
        whole number of states per chain.
    rng : numpy.random.Generator or int
        Random generator or seed.
    p0 : float
        Intermediate conditional probability (0.1 by default, Au & Beck's recommendation).
    max_levels : int
        Maximum number of levels; with ``p0 = 0.1`` 20 levels reach 1e-20.
    proposal_std : float
        Standard deviation of the Gaussian component-wise proposal (Au & Beck find the
        efficiency insensitive to it near 1 in standard normal space).
    confidence : float
        Level of the confidence interval (lognormal approximation).
    return_samples : bool
        Return the last level's samples (physical) and their ``g`` values.
    stop_below : float
        Stop, before the failure domain is reached, once the levels' probability times the
        zero-failure bound of one level's ``N`` samples, ``-ln(1 - confidence) / N``, is at
        most this: ``pf`` is then known to be below it (the caller does not resolve smaller
        values) and is estimated from the last level's samples as at ``max_levels``, without
        the warning; ``details["stopped_below"]`` says so.  0 (default): never.

    Returns
    -------
    ReliabilityResult
        ``cov^2 = sum_i (1 - P_i) / (N P_i) (1 + gamma_i)`` with the chain correlation factors
        ``gamma_i`` (Au & Beck 2001, eq. 28-32; ``gamma_0 = 0`` for the independent first
        level).  ``details`` holds the thresholds, level probabilities, ``gamma_i``, the
        acceptance rates and ``cov_fully_correlated`` = ``sum_i delta_i``, the bound for
        fully correlated levels (Au & Beck 2001, eq. 33).

    Notes
    -----
    Assumptions: ``g`` continuous in distribution (no ties at the thresholds), failure domain
    reachable by a chain of nested domains, every failure region reached by some seed (a
    region the chains never enter is missed without warning: multi-branch problems need
    ``N`` large enough that each branch is among the seeds of every level).

    The reported cov ignores the correlation between levels (their seeds are the previous
    level's samples).  Measured over 400-4000 seeds on the benchmark problems of
    ``cw_ros.reliability.problems`` the true spread is 1.0-1.25 times the reported cov at
    ``N = 1000`` (RP8 the worst: 1.24 at ``N = 1000``, 1.33 at ``N = 5000``);
    ``cov_fully_correlated`` is an upper bound.  The estimator is skewed to the
    low side and has a bias of order ``1 / N`` (within 2 % here).  Works in any dimension: the
    component-wise proposal keeps the acceptance rate up in 100 and more.

    References
    ----------
    Au & Beck (2001), Prob. Eng. Mech. 16:263-277 (eq. 28-32 there).
    """
    model = as_model(variables)
    n = int(n_per_level)
    p0 = float(p0)
    if not 0.0 < p0 < 1.0:
        raise ValueError(f"p0 must lie in (0, 1), got {p0!r}")
    n_c = int(round(p0 * n))
    if n_c < 1 or n_c * round(1.0 / p0) != n or abs(n_c - p0 * n) > 1e-9 * n:
        raise ValueError(f"n_per_level * p0 and 1 / p0 must be whole numbers, got "
                         f"n_per_level={n_per_level!r}, p0={p0!r}")
    n_s = n // n_c
    if n_s < 2:
        raise ValueError(f"p0 must be at most 0.5, got {p0!r}")
    if not proposal_std > 0:
        raise ValueError(f"proposal_std must be positive, got {proposal_std!r}")
    confidence = check_confidence(confidence)
    rng = np.random.default_rng(rng)
    G = limit_state_in_standard_space(g, model)

    u = rng.standard_normal((n, model.dim))
    values = G(u)
    chains = None  # (n_s, n_c) layout of the current level's samples, None for level 0
    pf, cov2, cov_sum = 1.0, 0.0, 0.0
    thresholds, probabilities, gammas, acceptance = [], [], [], []
    reached = stopped = False
    zero_failure_bound = -np.log1p(-confidence) / n
    for level in range(max_levels):
        n_fail = int(np.count_nonzero(values <= 0.0))
        order = np.argsort(values, kind="stable")
        if n_fail >= n_c:
            threshold, probability = 0.0, n_fail / n
            reached = True
        else:
            threshold = values[order[n_c - 1]]
            probability = np.count_nonzero(values <= threshold) / n
        indicator = values <= threshold
        gamma = 0.0 if chains is None else chain_correlation_factor(
            indicator.reshape(chains), probability)
        thresholds.append(float(threshold))
        probabilities.append(probability)
        gammas.append(gamma)
        pf *= probability
        cov2 += _level_cov2(probability, n, gamma)
        cov_sum += np.sqrt(_level_cov2(probability, n, gamma))
        if reached:
            break
        if thresholds[-1] >= (thresholds[-2] if level else np.inf):
            warnings.warn("subset simulation stagnated: the threshold did not decrease",
                          RuntimeWarning, stacklevel=2)
            break
        seeds = order[:n_c]
        chain_u, chain_g, rate = _mmh_chains(G, u[seeds], values[seeds], threshold, n_s, rng,
                                             proposal_std)
        acceptance.append(rate)
        u, values = chain_u.reshape(n, model.dim), chain_g.reshape(n)
        chains = (n_s, n_c)
        if pf * zero_failure_bound <= stop_below:
            stopped = True
            break
    if not reached:
        # The failure domain was not reached: the last level's count gives pf (maybe 0).
        n_fail = int(np.count_nonzero(values <= 0.0))
        if not stopped:
            warnings.warn(f"subset simulation stopped after {len(thresholds)} levels above "
                          "the failure threshold; pf is a poor estimate", RuntimeWarning,
                          stacklevel=2)
        last = n_fail / n
        pf *= last
        cov2 = cov2 + _level_cov2(last, n, 0.0) if last > 0 else float("inf")
        cov_sum = cov_sum + np.sqrt(_level_cov2(last, n, 0.0)) if last > 0 else float("inf")

    cov = float(np.sqrt(cov2)) if pf > 0 else float("inf")
    return ReliabilityResult(
        pf=float(pf), cov=cov, ci=lognormal_ci(pf, cov, confidence), n_calls=G.n_calls,
        beta=generalised_beta(pf), method="subset_simulation", confidence=confidence,
        samples=model.to_physical(u) if return_samples else None,
        g_values=values.copy() if return_samples else None,
        details={"thresholds": thresholds, "level_probabilities": probabilities,
                 "gammas": gammas, "acceptance_rates": acceptance, "reached_failure": reached,
                 "stopped_below": stopped,
                 "cov_fully_correlated": float(cov_sum) if pf > 0 else float("inf")})
