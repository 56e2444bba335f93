"""The two-parameter Weibull fit of wind speeds by maximum likelihood (section 2.2).

- :func:`weibull_fit`: the batch fit of a sample of speeds (eq. 2.18-2.19), equal to
  ``scipy.stats.weibull_min.fit(speeds, floc=0)`` but solved to machine precision;
- :class:`RollingHistogram`: the speeds of a trailing time window as a histogram at the
  sensor's resolution, kept in O(1) per sample, and its fit -- what
  :class:`cw_ros.wind.statistics.RollingWindStatistics` reports as ``weibull_shape`` and
  ``weibull_scale`` over its 24-h window;
- :func:`window_fits`: the same fits along a whole record at given samples (the batch
  analysis), carrying the histogram from one to the next.

All of them solve eq. 2.18-2.19 in one compiled loop (:func:`_weibull_mle`), so the live
statistics and the batch analysis give the same bits.  Zero speeds are replaced by 0.001 m/s
before logarithms are taken (section 2.2).
"""

import math

import numpy as np
from numba import njit

ZERO_SPEED_REPLACEMENT = 0.001  # m/s; zero speeds are replaced by this before ln (section 2.2)


_NEWTON_XTOL = 1e-13       # step below which Newton's iteration has converged, shape units
_NEWTON_MAXITER = 100
_BISECTION_XTOL = 1e-14


@njit(cache=True)
def _eq_2_18(k, counts, centred, top):
    """``g(k) = 1/k - sum w l / sum w`` (eq. 2.18) and ``g'(k)``, weights ``w = c u^k``."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    for j in range(centred.size):
        w = counts[j] * math.exp(k * (centred[j] - top))
        s0 += w
        s1 += w * centred[j]
        s2 += w * centred[j] * centred[j]
    m1 = s1 / s0
    m2 = s2 / s0
    return 1.0 / k - m1, -1.0 / (k * k) - (m2 - m1 * m1)


@njit(cache=True)
def _weibull_mle(values, counts, maxiter=_NEWTON_MAXITER):
    """Weibull MLE (eq. 2.18-2.19) from distinct positive values and their counts.

    Newton's method on eq. 2.18 written as ``g(k) = 1/k - sum w l / sum w = 0`` with
    ``l = ln u - mean(ln u)`` and weights ``w = c u^k`` (scaled by the largest value so that
    ``u^k`` cannot overflow), from the moment estimate ``k0 = pi / (std(ln u) sqrt 6)``; it
    stops when a step moves less than 1e-13.  ``g`` falls strictly, so the root is unique;
    bisection on a bracket takes over where Newton does not converge in ``maxiter`` steps.
    Returns ``(nan, nan)`` for fewer than two distinct values.

    One compiled loop for the live statistics and the batch analysis alike, so the two give
    the same bits.
    """
    m = values.size
    n = 0.0
    for j in range(m):
        n += counts[j]
    if m < 2 or n < 2:
        return math.nan, math.nan
    ln_u = np.log(values)
    s = 0.0
    for j in range(m):
        s += counts[j] * ln_u[j]
    mean_ln = s / n
    centred = ln_u - mean_ln
    top = centred.max()
    s = 0.0
    for j in range(m):
        s += counts[j] * centred[j] * centred[j]
    var_ln = s / n
    if not var_ln > 0.0:
        return math.nan, math.nan
    k0 = math.pi / math.sqrt(6.0 * var_ln)  # std of ln u is pi / (k sqrt 6) for a Weibull
    k = math.nan
    p0 = k0
    for _ in range(maxiter):
        f, fprime = _eq_2_18(p0, counts, centred, top)
        if f == 0.0:
            k = p0
            break
        if fprime == 0.0:
            break
        p = p0 - f / fprime
        if abs(p - p0) <= _NEWTON_XTOL:
            k = p
            break
        if not (p > 0.0 and math.isfinite(p)):
            break
        p0 = p
    if not (math.isfinite(k) and k > 0.0):
        lo, hi = k0, k0
        while _eq_2_18(lo, counts, centred, top)[0] < 0.0:
            lo *= 0.5
        while _eq_2_18(hi, counts, centred, top)[0] > 0.0:
            hi *= 2.0
        while hi - lo > _BISECTION_XTOL + 4e-16 * hi:
            mid = 0.5 * (lo + hi)
            if _eq_2_18(mid, counts, centred, top)[0] > 0.0:
                lo = mid
            else:
                hi = mid
        k = 0.5 * (lo + hi)
    # eq. 2.19, b = (mean u^k)^(1/k), computed as exp(mean_ln + top + ln(mean x^k) / k)
    s = 0.0
    for j in range(m):
        s += counts[j] * math.exp(k * (centred[j] - top))
    b = math.exp(mean_ln + top + math.log(s / n) / k)
    return k, b


@njit(cache=True)
def histogram_fit(counts, resolution):
    """Weibull ``(shape, scale)`` of a speed histogram whose bin ``j`` holds ``j * resolution``.

    Empty bins are dropped; the zero-speed bin stands for 0.001 m/s (section 2.2).
    """
    m = 0
    for j in range(counts.size):
        if counts[j] > 0:
            m += 1
    values = np.empty(m)
    weights = np.empty(m)
    i = 0
    for j in range(counts.size):
        if counts[j] > 0:
            v = j * resolution
            values[i] = v if v != 0.0 else ZERO_SPEED_REPLACEMENT
            weights[i] = counts[j]
            i += 1
    return _weibull_mle(values, weights)


@njit(cache=True)
def window_fits(bins, first, rows, nbins, resolution, min_samples):
    """Weibull fits of a record's trailing-window histograms after each of ``rows``.

    ``bins[i]``: sample ``i``'s histogram bin; ``first[i]``: the first sample still in the
    window after sample ``i``; ``rows``: ascending, ``-1`` for none.  The histogram is carried
    from row to row (samples added and evicted), so the cost is one pass over the record plus
    one fit per row; NaN where the window holds fewer than ``min_samples`` samples.
    """
    counts = np.zeros(nbins, dtype=np.int64)
    shape = np.full(rows.size, math.nan)
    scale = np.full(rows.size, math.nan)
    lo = 0
    hi = 0
    for r in range(rows.size):
        i = rows[r]
        if i < 0:
            continue
        new_lo, new_hi = first[i], i + 1
        if new_lo >= hi:
            counts[:] = 0
            lo = new_lo
            hi = new_lo
        for j in range(hi, new_hi):
            counts[bins[j]] += 1
        for j in range(lo, new_lo):
            counts[bins[j]] -= 1
        lo, hi = new_lo, new_hi
        if new_hi - new_lo >= min_samples:
            shape[r], scale[r] = histogram_fit(counts, resolution)
    return shape, scale


def weibull_fit(speeds):
    """Fit a two-parameter Weibull distribution to wind speeds by maximum likelihood.

    Parameters
    ----------
    speeds : array_like
        Wind speeds in m/s, finite and >= 0, at least two distinct values.

    Returns
    -------
    shape : float
        Weibull shape ``k`` (eq. 2.18).
    scale : float
        Weibull scale ``b`` in m/s (eq. 2.19).

    Raises
    ------
    ValueError
        If ``speeds`` is empty, not finite, negative, or has fewer than two distinct values.

    Notes
    -----
    Zero speeds are replaced by 0.001 m/s before taking logarithms (section 2.2).  The
    location is fixed at 0 (eq. 2.11), so the result equals
    ``scipy.stats.weibull_min.fit(speeds, floc=0)`` up to that optimiser's own tolerance;
    here eq. 2.18 is solved to machine precision.

    References
    ----------
    X. Zhang, *Crosswind stability of vehicles under nonstationary wind excitation*,
    KIT 2015, section 2.2; J. V. Seguro, T. W. Lambert, J. Wind Eng. Ind. Aerodyn. 85 (2000)
    75-84 (the dissertation's ref. [177]).
    """
    u = np.asarray(speeds, dtype=float).ravel()
    if u.size == 0:
        raise ValueError("speeds: empty")
    if not np.all(np.isfinite(u)):
        raise ValueError(f"speeds: not finite at index {int(np.argmin(np.isfinite(u)))}")
    if np.any(u < 0):
        raise ValueError(f"speeds: negative value {float(u.min())}")
    u = np.where(u == 0.0, ZERO_SPEED_REPLACEMENT, u)
    values, counts = np.unique(u, return_counts=True)
    if values.size < 2:
        raise ValueError(f"speeds: need at least two distinct values, got {values.size}")
    return _weibull_mle(values, counts.astype(float))


class RollingHistogram:
    """Speed histogram over a trailing time window, for the Weibull fit in O(1) per sample.

    Speeds are rounded to the nearest multiple of ``resolution``; a ring buffer of (stamp, bin)
    evicts old samples.  Memory: 8 + 2 bytes per sample in the window (uint16 bins while there
    are fewer than 65536 of them), plus the counts.
    """

    def __init__(self, window, resolution, max_speed):
        self.window = window
        self.resolution = resolution
        self.nbins = int(math.ceil(max_speed / resolution)) + 1
        dtype = np.uint16 if self.nbins <= np.iinfo(np.uint16).max else np.uint32
        self.counts = np.zeros(self.nbins, dtype=np.int64)
        self._t = np.empty(1024)
        self._bin = np.empty(1024, dtype=dtype)
        self._head = 0  # index of the oldest sample in the ring
        self._size = 0

    def add(self, t, speed):
        """Add a speed measured at ``t`` and evict the samples older than the window."""
        if self._size == self._t.size:
            self._grow()
        idx = min(int(speed / self.resolution + 0.5), self.nbins - 1)
        pos = (self._head + self._size) % self._t.size
        self._t[pos] = t
        self._bin[pos] = idx
        self._size += 1
        self.counts[idx] += 1
        cutoff = t - self.window
        cap = self._t.size
        while self._size and self._t[self._head] <= cutoff:
            self.counts[self._bin[self._head]] -= 1
            self._head = (self._head + 1) % cap
            self._size -= 1

    def _grow(self):
        order = (self._head + np.arange(self._size)) % self._t.size
        self._t = np.concatenate([self._t[order], np.empty(self._t.size)])
        self._bin = np.concatenate([self._bin[order], np.empty(self._bin.size, self._bin.dtype)])
        self._head = 0

    def __len__(self):
        return self._size

    def nbytes(self):
        """Bytes held by the ring buffer and the counts."""
        return self._t.nbytes + self._bin.nbytes + self.counts.nbytes

    def fit(self):
        """Weibull ``(shape, scale)`` of the window's histogram (eq. 2.18-2.19)."""
        return histogram_fit(self.counts, self.resolution)


def warm_up():
    """Compile (or load from numba's cache) the live fit now.

    For a node's start-up: otherwise the first fit of a running node, within its first minute,
    stops the process for 0.3-0.7 s (measured on this project's 2-core machine) while samples
    and warnings wait.  The same argument types as :meth:`RollingHistogram.fit`.
    """
    histogram = RollingHistogram(60.0, 0.01, 1.0)
    for i in range(3):
        histogram.add(float(i), 0.25 * (i + 1))
    return histogram.fit()

