"""Line sampling (section 5.4.3, eq. 5.15-5.16).

Each random standard normal point is split into its component along the important unit
direction ``e_alpha`` and the component perpendicular to it (eq. 5.15); along the line
``u_perp + c e_alpha`` the failure probability is one-dimensional and exact once the crossing
``c_i`` is known: ``Phi(-c_i)`` for failure beyond it (eq. 5.16).  The estimate is the mean of
the line probabilities and its standard error their between-line spread.

Root finding runs on all lines together: each iteration is one call of ``g`` on the batch of
lines still open.  Two strategies:

``roots="single"``
    One crossing per line, failure on the far side (the usual case near a FORM design point).
    Batched secant steps from the FORM index, then a batched Illinois (regula falsi) search on
    the bracket, then ``scipy.optimize.brentq`` for any line still open.  A line with no
    crossing within ``|c| <= c_max`` contributes 0 if it is safe there and 1 if it fails there.
``roots="all"``
    Scans each line on a grid over ``[-c_max, c_max]``, refines every sign change and sums the
    standard normal mass of every failing stretch.  Needed for series systems whose failure
    domains lie on both sides of the origin (e.g. the four-branch problem); misses two
    crossings closer together than the grid step.
"""

import numpy as np
from scipy import optimize, stats

from cw_ros.reliability.form import form
from cw_ros.reliability.result import (
    ReliabilityResult, check_confidence, generalised_beta, lognormal_ci,
)
from cw_ros.reliability.variables import as_model, limit_state_in_standard_space


def _normal_mass(a, b):
    """``Phi(b) - Phi(a)`` for ``a <= b``, precise in both tails."""
    return np.where(a > 0.0, stats.norm.sf(a) - stats.norm.sf(b),
                    stats.norm.cdf(b) - stats.norm.cdf(a))


def _illinois(F, a, b, fa, fb, xtol, max_iter):
    """Batched Illinois regula falsi on brackets ``[a, b]`` with ``fa, fb`` of opposite sign.

    Returns the roots and a mask of brackets that did not converge.
    """
    a, b, fa, fb = (np.array(v, dtype=float) for v in (a, b, fa, fb))
    root = 0.5 * (a + b)
    open_ = np.ones(a.shape, dtype=bool)
    side = np.zeros(a.shape, dtype=int)  # which end was kept last (Illinois halving)
    for _ in range(max_iter):
        idx = np.flatnonzero(open_)
        if idx.size == 0:
            break
        ai, bi = a[idx], b[idx]
        c = bi - fb[idx] * (bi - ai) / (fb[idx] - fa[idx])
        bad = ~np.isfinite(c) | (c <= np.minimum(ai, bi)) | (c >= np.maximum(ai, bi))
        c[bad] = 0.5 * (ai + bi)[bad]
        fc = F(idx, c)
        root[idx] = c
        same_as_b = np.sign(fc) == np.sign(fb[idx])
        # Replace the end with the same sign; halve the other end's value when it is kept twice.
        keep_a = same_as_b
        ia, ib = idx[keep_a], idx[~keep_a]
        b[ia], fb[ia] = c[keep_a], fc[keep_a]
        fa[ia] = np.where(side[ia] == 1, 0.5 * fa[ia], fa[ia])
        side[ia] = 1
        a[ib], fa[ib] = c[~keep_a], fc[~keep_a]
        fb[ib] = np.where(side[ib] == -1, 0.5 * fb[ib], fb[ib])
        side[ib] = -1
        done = (np.abs(b[idx] - a[idx]) <= xtol) | (fc == 0.0)
        open_[idx[done]] = False
    return root, open_


def _refine(F, lines, a, b, fa, fb, xtol):
    """Crossings of ``lines`` inside brackets ``[a, b]``: batched Illinois, then Brent.

    Brent's method (``scipy.optimize.brentq``) guarantees convergence on any sign change,
    including a pole of ``g`` (a physically meaningless region such as a negative beam
    depth), where regula falsi crawls.
    """
    root, still_open = _illinois(lambda j, c: F(lines[j], c), a, b, fa, fb, xtol, 40)
    for j in np.flatnonzero(still_open):
        lo, hi = sorted((a[j], b[j]))
        root[j] = optimize.brentq(lambda c: F(lines[j:j + 1], np.array([c]))[0], lo, hi,
                                  xtol=xtol)
    return root


def _single_roots(F, n, c_start, slope, c_max, xtol, max_iter):
    """Line probabilities assuming one crossing per line (see module notes).

    Returns the probabilities, roots, the counts of lines never and always failing, and the
    masks ``beyond`` (failure on the far side of the root), ``never`` and ``always``.
    """
    c0 = np.full(n, c_start, dtype=float)
    g0 = F(np.arange(n), c0)
    step = g0 / slope if slope > 0 else np.ones(n)
    c1 = np.clip(c0 + step, -c_max, c_max)
    c1 = np.where(c1 == c0, c0 + 0.5, c1)
    g1 = F(np.arange(n), c1)

    root = np.full(n, np.nan)
    beyond = np.ones(n, dtype=bool)
    # Bracket ends: lo has g > 0, hi has g <= 0 (not ordered in c).
    safe_c = np.where(g0 > 0, c0, np.where(g1 > 0, c1, np.nan))
    safe_g = np.where(g0 > 0, g0, np.where(g1 > 0, g1, np.nan))
    fail_c = np.where(g0 <= 0, c0, np.where(g1 <= 0, c1, np.nan))
    fail_g = np.where(g0 <= 0, g0, np.where(g1 <= 0, g1, np.nan))
    c_prev, g_prev, c_cur, g_cur = c0, g0, c1, g1
    open_ = np.ones(n, dtype=bool)
    for _ in range(max_iter):
        idx = np.flatnonzero(open_)
        if idx.size == 0:
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            slope_here = (g_cur[idx] - g_prev[idx]) / (c_cur[idx] - c_prev[idx])
            c_new = c_cur[idx] - g_cur[idx] / slope_here  # secant step
        converged = np.abs(c_new - c_cur[idx]) <= xtol
        root[idx[converged]] = c_new[converged]
        beyond[idx[converged]] = slope_here[converged] < 0
        open_[idx[converged]] = False
        # Lines that already have a bracket leave the secant phase for regula falsi.
        bracketed = np.isfinite(safe_c[idx]) & np.isfinite(fail_c[idx]) & ~converged
        open_[idx[bracketed]] = False
        move = ~converged & ~bracketed
        idx, c_new = idx[move], c_new[move]
        if idx.size == 0:
            break
        c_new = np.where(np.isfinite(c_new), c_new, c_cur[idx] + 1.0)
        c_new = np.clip(c_new, c_cur[idx] - 3.0, c_cur[idx] + 3.0)  # no wild extrapolation
        c_new = np.clip(c_new, -c_max, c_max)
        stuck = c_new == c_cur[idx]  # at +-c_max and pushed further: no crossing in range
        open_[idx[stuck]] = False
        idx, c_new = idx[~stuck], c_new[~stuck]
        g_new = F(idx, c_new)
        c_prev[idx], g_prev[idx] = c_cur[idx], g_cur[idx]
        c_cur[idx], g_cur[idx] = c_new, g_new
        is_safe = g_new > 0
        safe_c[idx[is_safe]], safe_g[idx[is_safe]] = c_new[is_safe], g_new[is_safe]
        fail_c[idx[~is_safe]], fail_g[idx[~is_safe]] = c_new[~is_safe], g_new[~is_safe]

    # Lines still without a root: look at both ends of the range, so that a slow line is not
    # taken for one that never crosses, then search every bracket.
    idx = np.flatnonzero(np.isnan(root) & ~(np.isfinite(safe_c) & np.isfinite(fail_c)))
    if idx.size:
        ends = np.concatenate([np.full(idx.size, -c_max), np.full(idx.size, c_max)])
        both = np.concatenate([idx, idx])
        g_ends = F(both, ends)
        for j, c, gv in zip(both, ends, g_ends):
            if gv > 0 and not np.isfinite(safe_c[j]):
                safe_c[j], safe_g[j] = c, gv
            elif gv <= 0 and not np.isfinite(fail_c[j]):
                fail_c[j], fail_g[j] = c, gv
    idx = np.flatnonzero(np.isnan(root) & np.isfinite(safe_c) & np.isfinite(fail_c))
    if idx.size:
        root[idx] = _refine(F, idx, safe_c[idx], fail_c[idx], safe_g[idx], fail_g[idx], xtol)
        beyond[idx] = fail_c[idx] > safe_c[idx]

    # No crossing found: classify by the sign at the end of the range the search went to.
    lost = np.isnan(root)
    never_fails = lost & ~np.isfinite(fail_c)
    always_fails = lost & ~np.isfinite(safe_c)
    probability = np.where(beyond, stats.norm.sf(root), stats.norm.cdf(root))
    probability[never_fails] = 0.0
    probability[always_fails] = 1.0
    return (probability, root, int(never_fails.sum()), int(always_fails.sum()), beyond,
            never_fails, always_fails)


def _all_roots(F, n, c_max, n_grid, xtol):
    """Line probabilities summing every failing stretch found on a grid (see module notes)."""
    grid = np.linspace(-c_max, c_max, n_grid)
    lines = np.repeat(np.arange(n), n_grid)
    values = F(lines, np.tile(grid, n)).reshape(n, n_grid)
    failing = values <= 0.0
    change = failing[:, 1:] != failing[:, :-1]
    line_idx, cell = np.nonzero(change)
    roots = np.empty(0)
    if line_idx.size:
        roots = _refine(F, line_idx, grid[cell], grid[cell + 1], values[line_idx, cell],
                        values[line_idx, cell + 1], xtol)
    # Normal mass of the failing part of each grid cell, the outer cells extended to +-inf.
    lower = np.concatenate([[-np.inf], grid[1:-1]])
    upper = np.concatenate([grid[1:-1], [np.inf]])
    lower_b = np.broadcast_to(lower, (n, n_grid - 1)).copy()
    upper_b = np.broadcast_to(upper, (n, n_grid - 1)).copy()
    whole = failing[:, :-1] & failing[:, 1:]
    mass = np.where(whole, _normal_mass(lower_b, upper_b), 0.0)
    left_fails = failing[line_idx, cell]
    part = np.where(left_fails, _normal_mass(lower_b[line_idx, cell], roots),
                    _normal_mass(roots, upper_b[line_idx, cell]))
    np.add.at(mass, (line_idx, cell), part)
    probability = np.minimum(mass.sum(axis=1), 1.0)
    return probability, line_idx.size


def _multiple_crossings(F, n, root, beyond, never, always, c_max, check_points, xtol):
    """Lines whose sign pattern on a check grid contradicts their single crossing.

    A line with one crossing ``c_i`` fails on one side of it only: every check point beyond
    ``c_i`` (``beyond``) or before it must fail and every other must be safe; a line without a
    crossing must have the sign it was classified with everywhere.  A contradiction is a
    second crossing (a second branch of the failure domain, or a safe island inside it).
    Check points within ``100 xtol`` of the root are skipped.
    """
    grid = np.linspace(-c_max, c_max, int(check_points))
    lines = np.repeat(np.arange(n), grid.size)
    c = np.tile(grid, n)
    values = F(lines, c).reshape(n, grid.size)
    fails = values <= 0.0
    r = np.where(np.isfinite(root), root, 0.0)[:, None]
    expected = np.where(beyond[:, None], grid[None, :] > r, grid[None, :] < r)
    expected = np.where(never[:, None], False, np.where(always[:, None], True, expected))
    near = np.isfinite(root)[:, None] & (np.abs(grid[None, :] - r) <= 100.0 * xtol)
    return np.any((fails != expected) & ~near, axis=1)


def line_sampling(g, variables, n_lines, rng, direction=None, *, roots="single", c_max=8.0,
                  n_grid=17, xtol=1e-7, max_iter=20, form_options=None, confidence=0.95,
                  return_samples=False, check_points=0, start=None):
    """Failure probability by line sampling (eq. 5.15-5.16).

    Parameters
    ----------
    g : callable
        Limit state ``g(x) -> values`` for a batch ``x`` (n, d); failure where ``g <= 0``.
    variables : sequence or StochasticModel
        The random inputs.
    n_lines : int
        Number of lines (at least 2, for the between-line spread).
    rng : numpy.random.Generator or int
        Random generator or seed.
    direction : array_like, optional
        Important direction in standard normal space, pointing towards failure.  Default: the
        FORM design-point direction (its calls are counted in ``n_calls``).
    roots : {"single", "all"}
        Root-finding strategy (module notes).
    c_max : float
        Search range ``|c| <= c_max`` along each line; mass beyond is ``Phi(-8) = 6e-16``.
    n_grid : int
        Grid points per line for ``roots="all"``.
    xtol : float
        Tolerance on the crossing ``c_i``; ``pf_i`` then has relative error ``c_i xtol``.
    max_iter : int
        Secant iterations before switching to the bracketing search.
    form_options : dict, optional
        Keyword arguments for :func:`~cw_ros.reliability.form.form`.
    confidence : float
        Level of the confidence interval (lognormal approximation).
    return_samples : bool
        Return the physical points where the lines cross the limit state (``"single"``).
    check_points : int
        With ``roots="single"``: evaluate every line also on this many evenly spaced points of
        ``[-c_max, c_max]`` (0: no check).  A line whose signs there contradict its single
        crossing (``_multiple_crossings``: a sign change of ``g`` between the root and the
        far end, or failure on the near side) has a second crossing: it is solved again with
        ``roots="all"`` on ``n_grid`` points, so no branch the check sees is left out of the
        estimate or of its cov.  ``details["lines_multiple_crossings"]`` counts them.  A
        branch narrower than the check grid's spacing can still be missed.
    start : tuple, optional
        ``(c_start, slope)`` for the secant search of ``roots="single"`` with a given
        ``direction``: the crossing expected, one value or one per line (e.g. a neighbouring
        grid point's index, or its roots on the same lines), and ``|grad G|`` there (0:
        unknown, the second point is then ``c_start + 1``); default ``(0, 0)`` (or FORM's
        beta and gradient norm).

    Returns
    -------
    ReliabilityResult
        ``cov`` from the spread of the line probabilities, ``std(pf_i) / (sqrt(N) pf)``.
        ``details`` holds the direction, the line probabilities and how many lines had no
        crossing.

    Notes
    -----
    Unbiased for any limit state as long as each line's failure set is found (one crossing
    with ``"single"``; crossings a grid step apart with ``"all"``).  Its variance is small
    when the limit state is nearly flat perpendicular to the direction; for a linear limit
    state in normal variables every line gives the exact answer.

    References
    ----------
    Koutsourelakis, Pradlwarter & Schueller (2004), Prob. Eng. Mech. 19:409-417;
    de Angelis, Patelli & Beer (2015), Struct. Saf. 52:170-182.
    """
    model = as_model(variables)
    n_lines = int(n_lines)
    if n_lines < 2:
        raise ValueError(f"n_lines must be at least 2, got {n_lines!r}")
    if roots not in ("single", "all"):
        raise ValueError(f"roots must be 'single' or 'all', got {roots!r}")
    if not c_max > 0:
        raise ValueError(f"c_max must be positive, got {c_max!r}")
    if int(n_grid) < 3:
        raise ValueError(f"n_grid must be at least 3, got {n_grid!r}")
    confidence = check_confidence(confidence)
    rng = np.random.default_rng(rng)
    G = limit_state_in_standard_space(g, model)

    c_start, slope = 0.0, 0.0
    if direction is None:
        design = form(g, model, **(form_options or {}))
        G.n_calls += design.n_calls
        alpha = design.alpha
        c_start, slope = design.beta, design.details["gradient_norm"]
    else:
        alpha = np.asarray(direction, dtype=float).reshape(-1)
        if alpha.size != model.dim or not np.all(np.isfinite(alpha)) or not alpha.any():
            raise ValueError(f"direction must be a nonzero finite vector of {model.dim} "
                             f"components, got {direction!r}")
        alpha = alpha / np.linalg.norm(alpha)
        if start is not None:
            c_start = np.asarray(start[0], dtype=float)
            slope = float(start[1])
            if c_start.ndim == 1 and c_start.size != n_lines:
                raise ValueError(f"start: {c_start.size} crossings for {n_lines} lines")
            if not (np.all(np.isfinite(c_start)) and c_start.ndim <= 1 and np.isfinite(slope)
                    and slope >= 0.0):
                raise ValueError(f"start must be (finite c or one c per line, slope >= 0), "
                                 f"got {start!r}")

    u = rng.standard_normal((n_lines, model.dim))
    u_perp = u - np.outer(u @ alpha, alpha)  # eq. 5.15

    def F(lines, c):
        return G(u_perp[lines] + np.multiply.outer(c, alpha))

    details = {"direction": alpha}
    samples = None
    if roots == "single":
        p_line, root, n_safe, n_fail, beyond, never, always = _single_roots(
            F, n_lines, c_start, slope, float(c_max), xtol, int(max_iter))
        details.update(roots=root, lines_never_failing=n_safe, lines_always_failing=n_fail,
                       lines_multiple_crossings=0)
        if int(check_points) >= 2:
            multi = _multiple_crossings(F, n_lines, root, beyond, never, always,
                                        float(c_max), int(check_points), xtol)
            idx = np.flatnonzero(multi)
            if idx.size:
                p_multi, _ = _all_roots(lambda j, c: F(idx[j], c), idx.size, float(c_max),
                                        int(n_grid), xtol)
                p_line = p_line.copy()
                p_line[idx] = p_multi
            details["lines_multiple_crossings"] = int(idx.size)
        # where each line crosses (standard space; NaN without a root): adaptive directions
        details["crossings"] = u_perp + np.outer(root, alpha)
        if return_samples:
            ok = np.isfinite(root)
            samples = model.to_physical(u_perp[ok] + np.outer(root[ok], alpha))
    else:
        p_line, n_crossings = _all_roots(F, n_lines, float(c_max), int(n_grid), xtol)
        details.update(crossings=n_crossings)
    details["line_probabilities"] = p_line

    pf = float(p_line.mean())  # eq. 5.16
    std_error = float(p_line.std(ddof=1) / np.sqrt(n_lines))
    cov = std_error / pf if pf > 0 else float("inf")
    return ReliabilityResult(
        pf=pf, cov=cov, ci=lognormal_ci(pf, cov, confidence), n_calls=G.n_calls,
        beta=generalised_beta(pf), method="line_sampling", confidence=confidence,
        samples=samples, details=details)
