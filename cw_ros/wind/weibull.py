"""The two-parameter Weibull fit of wind speeds by maximum likelihood (section 2.2).

- :func:`weibull_fit`: the batch fit of a sample of speeds (eq. 2.18-2.19), equal to
  ``scipy.stats.weibull_min.fit(speeds, floc=0)`` but solved to machine precision;
- :class:`RollingHistogram`: the speeds of a trailing time window as a histogram at the
  sensor's resolution, kept in O(1) per sample, and its fit -- what
  :class:`cw_ros.wind.statistics.RollingWindStatistics` reports as ``weibull_shape`` and
  ``weibull_scale`` over its 24-h window.

Zero speeds are replaced by 0.001 m/s before logarithms are taken (section 2.2).
"""

import math

import numpy as np
from scipy import optimize

ZERO_SPEED_REPLACEMENT = 0.001  # m/s; zero speeds are replaced by this before ln (section 2.2)


def _weibull_mle(values, counts):
    """Weibull MLE (eq. 2.18-2.19) from distinct positive values and their counts.

    Newton's method on eq. 2.18 written as ``g(k) = 1/k - sum w l / sum w = 0`` with
    ``l = ln u - mean(ln u)`` and weights ``w = c u^k`` (scaled by the largest value so that
    ``u^k`` cannot overflow).  ``g`` falls strictly, so the root is unique; Brent's method on a
    bracket takes over if Newton fails.  Returns ``(nan, nan)`` for fewer than two distinct values.
    """
    counts = np.asarray(counts, dtype=float)
    n = counts.sum()
    if values.size < 2 or n < 2:
        return math.nan, math.nan
    ln_u = np.log(values)
    mean_ln = float(np.dot(counts, ln_u) / n)
    centred = ln_u - mean_ln
    top = centred.max()
    var_ln = float(np.dot(counts, centred * centred) / n)
    if var_ln <= 0.0:
        return math.nan, math.nan

    def g(k):
        w = counts * np.exp(k * (centred - top))
        s0 = w.sum()
        m1 = np.dot(w, centred) / s0
        m2 = np.dot(w, centred * centred) / s0
        return 1.0 / k - m1, -1.0 / (k * k) - (m2 - m1 * m1)

    k0 = math.pi / math.sqrt(6.0 * var_ln)  # std of ln u is pi / (k sqrt 6) for a Weibull
    try:
        k = newton(g, k0, xtol=1e-13, maxiter=100)
        k = k if k > 0 else math.nan
    except (ArithmeticError, RuntimeError):
        k = math.nan
    if not math.isfinite(k):
        lo, hi = k0, k0
        while g(lo)[0] < 0:
            lo /= 2.0
        while g(hi)[0] > 0:
            hi *= 2.0
        k = optimize.brentq(lambda x: g(x)[0], lo, hi, xtol=1e-14, rtol=4 * np.finfo(float).eps)
    # eq. 2.19, b = (mean u^k)^(1/k), computed as exp(mean_ln + top + ln(mean x^k) / k)
    w = np.dot(counts, np.exp(k * (centred - top))) / n
    b = math.exp(mean_ln + top + math.log(w) / k)
    return float(k), float(b)


def newton(g, x0, xtol, maxiter):
    """The root of ``g`` by Newton's method, iterated exactly as scipy's ``root_scalar``.

    ``root_scalar(g, x0=x0, fprime=True, method="newton", xtol=xtol, maxiter=maxiter)``;
    NaN where that call reports no convergence.  ``g(x)`` returns ``(f(x), f'(x))``.  The
    same iterates in the same floating-point operations, so the root is bit-identical to
    scipy's (a test compares them), without the ~0.3 ms of wrapper overhead per call that
    made the Weibull refit the largest cost of a statistics snapshot.  Stops when ``f == 0``
    (root ``x``), when ``f' == 0`` (no convergence), or when a step moves less than ``xtol``
    (scipy's ``np.isclose(x_new, x, rtol=0, atol=xtol)``; root ``x_new``).
    """
    p0 = float(x0)
    for _ in range(maxiter):
        f, fprime = g(p0)
        if f == 0:
            return p0
        if fprime == 0:
            return math.nan
        p = p0 - f / fprime
        if p == p0 or abs(p - p0) <= xtol:   # np.isclose also calls equal infinities close
            return float(p)
        p0 = p
    return math.nan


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
    return _weibull_mle(values, counts)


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
        self.version = 0  # changes whenever the histogram does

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
        self.version += 1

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
        nonzero = np.flatnonzero(self.counts)
        values = nonzero * self.resolution
        values[values == 0.0] = ZERO_SPEED_REPLACEMENT  # section 2.2
        return _weibull_mle(values, self.counts[nonzero])
