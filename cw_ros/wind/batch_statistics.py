"""The rolling statistics of a whole record in one numba pass (sections 2.1-2.2, 2.4).

:class:`cw_ros.wind.statistics.RollingWindStatistics` takes one sample per Python call; a batch
analysis of a recorded storm (``crosswind bags analyze``) pays that call, its deques and its
per-sample bookkeeping for every sample.  :func:`record_statistics` runs the very same
recurrences over the arrays of a record at once and returns, for every sample ``i``, what a
snapshot taken right after sample ``i`` holds; :class:`RecordStatistics` then stands in for a
``RollingWindStatistics`` behind :class:`cw_ros.warning.monitor.StatisticsScheduler`, so the
scheduler, the timers and the monitor run unchanged on top of it.

Exactness.  The kernel is a transcription of ``RollingWindStatistics._accept``, ``_evict``,
``_resum``, ``snapshot`` and ``quality``: the same running sums about the same reference speed,
subtracted and added in the same order, re-summed at the same evictions with a correctly
rounded sum (Shewchuk's partials, as ``math.fsum``: a correctly rounded sum has one value, so
the port gives the same bits), the same monotonic queue for the peak gust, the same crossings
and gusts.  ``math.sin``, ``cos``, ``log2``, ``atan2`` and ``**`` are libm calls on both sides.
So every field is bit-identical to the streaming class (``test/test_batch_statistics.py``
compares every field of every snapshot on the shipped storm and on random records with gaps,
dropouts, averaged 10-min reports and calms).  Two fields are left to the Python side to keep
their numpy evaluation order: ``wind_angle`` (numpy's ``arctan2``/``sin``/``cos``, computed per
snapshot by the same :func:`~cw_ros.wind.statistics.wind_angle` call) and the Weibull fit of
the 24-h histogram (the same compiled fit on the same counts at the same refit samples,
:func:`~cw_ros.wind.weibull.window_fits`; only when asked for, since no decision reads it).

Validity.  Only records in which every sample would be accepted: finite stamps strictly
increasing, speeds finite in ``[0, max_speed]``, directions NaN or in ``[0, 2 pi)``, gusts NaN
or finite and ``>= 0``, no stamp beyond ``now + future_tolerance`` (:func:`all_accepted` checks
it).  A record with any rejection (whose count and share enter ``quality``) belongs to the
streaming class; the batch analysis falls back to it.
"""

import math

import numpy as np
from numba import njit

from cw_ros.wind.rolling import (INTERVAL_BASE, INTERVAL_BINS_PER_OCTAVE, INTERVAL_NBINS,
                                 interval_bin_centre)
from cw_ros.wind.statistics import (MAX_PLAUSIBLE_SPEED, QUALITY_DEGRADED, QUALITY_OK,
                                    QUALITY_STALE, WindSnapshot, wind_angle)
from cw_ros.wind.weibull import window_fits

# columns of the per-sample output of record_statistics
(MEAN, STD, TI, MAX_GUST, GUST_FACTOR, DIRECTION, RATE, DURATION, AMPLITUDE,
 EXPECTED) = range(10)
_NCOLS = 10


@njit(cache=True)
def _fsum(x, lo, hi, partials):
    """``math.fsum(x[lo:hi])``: Shewchuk's exact partials, CPython's final rounding."""
    n = 0
    for k in range(lo, hi):
        v = x[k]
        i = 0
        for j in range(n):
            y = partials[j]
            if abs(v) < abs(y):
                v, y = y, v
            s = v + y
            low = y - (s - v)
            if low != 0.0:
                partials[i] = low
                i += 1
            v = s
        partials[i] = v
        n = i + 1
    total = 0.0
    if n > 0:
        n -= 1
        total = partials[n]
        low = 0.0
        while n > 0:
            v = total
            n -= 1
            y = partials[n]
            total = v + y
            yr = total - v
            low = y - yr
            if low != 0.0:
                break
        if n > 0 and ((low < 0.0 and partials[n - 1] < 0.0)
                      or (low > 0.0 and partials[n - 1] > 0.0)):
            y = low * 2.0
            v = total + y
            yr = v - total
            if y == yr:
                total = v
    return total


@njit(cache=True)
def _kernel(t, u, direction, gust, window, gust_window, weibull_window, resolution, nbins,
            centres, out, count, hist_lo, hist_bin):
    """The streaming recurrences over a whole record (module docstring); fills ``out``."""
    n_samples = t.size
    partials = np.empty(256)
    scratch = np.empty(n_samples)
    has_dir = np.empty(n_samples, dtype=np.bool_)
    sin_part = np.empty(n_samples)
    cos_part = np.empty(n_samples)
    ibin = np.empty(n_samples, dtype=np.int64)
    pair_dt = np.empty(n_samples)
    cand = np.empty(n_samples)
    interval_counts = np.zeros(INTERVAL_NBINS, dtype=np.int64)
    q = np.empty(n_samples, dtype=np.int64)           # max_q: sample indices
    q_head = q_tail = 0
    ups = np.empty(n_samples)                         # stamps of up-crossing pairs
    ups_head = ups_tail = 0
    gust_key = np.empty(n_samples)
    gust_amp = np.empty(n_samples)
    g_head = g_tail = 0
    lo = 0           # oldest sample in the window
    glo = 0          # oldest sample in the 3-s buffer
    hlo = 0          # oldest sample in the Weibull histogram
    ref = su = su2 = sx = sy = sdir_u = 0.0
    n_dir = 0
    pair_time = 0.0
    n_intervals = 0
    evictions = 0
    gust_sum = 0.0
    gust_evictions = 0
    gust_amp_sum = 0.0
    open_gust = False
    open_key = open_amp = 0.0
    prev_t = math.nan
    prev_dev = 0.0
    for i in range(n_samples):
        ti = t[i]
        ui = u[i]
        dt = ti - prev_t if math.isfinite(prev_t) else math.nan
        fast = dt <= gust_window
        cutoff = ti - window
        prev_t = ti
        # _evict(cutoff): the window is lo .. i-1
        while lo < i and t[lo] <= cutoff:
            d = u[lo] - ref
            su -= d
            su2 -= d * d
            if has_dir[lo]:
                n_dir -= 1
                sx -= sin_part[lo]
                sy -= cos_part[lo]
                sdir_u -= u[lo]
            if ibin[lo] >= 0:
                interval_counts[ibin[lo]] -= 1
                n_intervals -= 1
            lo += 1
            if lo < i:
                pair_time -= pair_dt[lo]
            evictions += 1
        if evictions and evictions >= i - lo:
            # _resum over the window lo .. i-1
            evictions = 0
            ref = u[lo] if lo < i else 0.0
            for k in range(lo, i):
                scratch[k] = u[k] - ref
            su = _fsum(scratch, lo, i, partials)
            for k in range(lo, i):
                scratch[k] = scratch[k] * scratch[k]
            su2 = _fsum(scratch, lo, i, partials)
            sx = _fsum(sin_part, lo, i, partials)
            sy = _fsum(cos_part, lo, i, partials)
            m = 0
            for k in range(lo, i):
                if has_dir[k]:
                    scratch[lo + m] = u[k]
                    m += 1
            sdir_u = _fsum(scratch, lo, lo + m, partials)
            pair_time = _fsum(pair_dt, lo + 1, i, partials)
            gust_amp_sum = _fsum(gust_amp, g_head, g_tail, partials)
        while q_head < q_tail and t[q[q_head]] <= cutoff:
            q_head += 1
        while ups_head < ups_tail and ups[ups_head] <= cutoff:
            ups_head += 1
        while g_head < g_tail and gust_key[g_head] <= cutoff:
            gust_amp_sum -= gust_amp[g_head]
            g_head += 1
        if g_head == g_tail:
            gust_amp_sum = 0.0
        # 3-s moving mean ending at this sample: the buffer is glo .. i
        gust_sum += ui
        while t[glo] <= ti - gust_window:
            gust_sum -= u[glo]
            glo += 1
            gust_evictions += 1
            if gust_evictions >= i - glo + 1:
                gust_sum = _fsum(u, glo, i + 1, partials)
                gust_evictions = 0
        g = gust[i]
        if math.isfinite(g):
            c = ui if ui > g else g
        elif fast:
            c = gust_sum / (i - glo + 1)
        else:
            c = math.nan
        cand[i] = c
        if not math.isnan(c):
            while q_head < q_tail and cand[q[q_tail - 1]] <= c:
                q_tail -= 1
            q[q_tail] = i
            q_tail += 1
        di = direction[i]
        hd = not math.isnan(di)
        has_dir[i] = hd
        sin_part[i] = ui * math.sin(di) if hd else 0.0
        cos_part[i] = ui * math.cos(di) if hd else 0.0
        if math.isfinite(dt):
            x = dt if not (INTERVAL_BASE > dt) else INTERVAL_BASE
            octaves = math.log2(x / INTERVAL_BASE)
            b = int(octaves * INTERVAL_BINS_PER_OCTAVE)
            ibin[i] = b if b < INTERVAL_NBINS - 1 else INTERVAL_NBINS - 1
        else:
            ibin[i] = -1
        pair_dt[i] = dt if (fast and lo < i) else 0.0
        if lo == i:
            ref = ui
            evictions = 0
        d = ui - ref
        su += d
        su2 += d * d
        if hd:
            n_dir += 1
            sx += sin_part[i]
            sy += cos_part[i]
            sdir_u += ui
        if ibin[i] >= 0:
            interval_counts[ibin[i]] += 1
            n_intervals += 1
        pair_time += pair_dt[i]
        n = i - lo + 1
        u_dev = ui - (ref + su / n)
        if pair_dt[i] > 0.0:
            t0 = t[i - 1]
            d0 = prev_dev
            if d0 < 0.0 <= u_dev:
                ups[ups_tail] = t0
                ups_tail += 1
                open_gust = True
                open_key = t0
                open_amp = u_dev
            elif open_gust:
                if d0 >= 0.0 > u_dev:
                    open_gust = False
                    if open_key > cutoff:
                        gust_key[g_tail] = open_key
                        gust_amp[g_tail] = open_amp
                        g_tail += 1
                        gust_amp_sum += open_amp
                elif u_dev > open_amp:
                    open_amp = u_dev
        else:
            open_gust = False
        prev_dev = u_dev
        # the Weibull histogram (RollingHistogram.add): bin, then evict t <= t_i - W
        b = int(ui / resolution + 0.5)
        hist_bin[i] = b if b < nbins - 1 else nbins - 1
        while t[hlo] <= ti - weibull_window:
            hlo += 1
        hist_lo[i] = hlo
        # snapshot fields after sample i
        mean = ref + su / n
        std = math.nan
        if n >= 2:
            var = (su2 - su * su / n) / (n - 1)
            std = math.sqrt(0.0 if 0.0 > var else var)
        span = t[i] - t[lo]
        fast_enough = pair_time > 0.0 and pair_time >= 0.5 * span
        count[i] = n
        out[i, MEAN] = mean
        out[i, STD] = std
        out[i, TI] = std / mean if (fast_enough and mean > 0) else math.nan
        mg = cand[q[q_head]] if q_head < q_tail else math.nan
        out[i, MAX_GUST] = mg
        out[i, GUST_FACTOR] = mg / mean if mean > 0 else math.nan
        dirn = math.nan
        if n_dir and sdir_u > 1e-9 * n_dir:
            dirn = math.atan2(sx, sy) % (2.0 * math.pi)
        out[i, DIRECTION] = dirn
        rate = duration = math.nan
        if fast_enough:
            rate = (ups_tail - ups_head) / pair_time
            duration = 1.0 / (2.0 * rate) if rate > 0 else math.nan
        out[i, RATE] = rate
        out[i, DURATION] = duration
        ng = g_tail - g_head
        out[i, AMPLITUDE] = gust_amp_sum / ng if ng else math.nan
        # quality's coverage test: the expected count (NaN: one sample, no interval yet)
        if n_intervals == 0:
            out[i, EXPECTED] = math.nan
        else:
            half = (n_intervals + 1) // 2
            acc = 0
            idx = 0
            while True:    # np.searchsorted(np.cumsum(counts), half), side left
                acc += interval_counts[idx]
                if acc >= half:
                    break
                idx += 1
            out[i, EXPECTED] = window / centres[idx]


_CENTRES = np.array([interval_bin_centre(k) for k in range(INTERVAL_NBINS)])


def all_accepted(t, speed, direction, gust, now=None, *, future_tolerance=1.0,
                 max_speed=MAX_PLAUSIBLE_SPEED):
    """True when ``RollingWindStatistics.update`` would accept every sample of the record.

    The same tests in the same terms (module docstring); ``now`` (array, optional) is the
    time each sample is added at.
    """
    t, speed, direction, gust = (np.asarray(x, dtype=float) for x in (t, speed, direction, gust))
    ok = bool(np.all(np.isfinite(t)) and np.all(t[1:] > t[:-1]))
    if ok and now is not None:
        ok = bool(np.all(t <= np.asarray(now, dtype=float) + future_tolerance))
    with np.errstate(invalid="ignore"):
        ok = ok and bool(np.all(np.isfinite(speed)) and np.all(speed >= 0)
                         and np.all(speed <= max_speed))
        ok = ok and bool(np.all(np.isnan(direction)
                                | ((direction >= 0.0) & (direction < 2.0 * math.pi))))
        ok = ok and bool(np.all(np.isnan(gust) | (np.isfinite(gust) & (gust >= 0))))
    return ok


def record_statistics(t, speed, direction, gust, *, window=600.0, weibull_window=86400.0,
                      gust_window=3.0, speed_resolution=0.01, max_speed=MAX_PLAUSIBLE_SPEED):
    """The statistics after every sample of one anemometer's record, in one numba pass.

    Parameters
    ----------
    t, speed, direction, gust : array_like
        Stamps (s), speeds (m/s), directions FROM (rad, NaN unknown) and reported gusts (m/s,
        NaN for raw sensors) of a record that :func:`all_accepted` accepts.
    window, weibull_window, gust_window, speed_resolution, max_speed : float
        As :class:`~cw_ros.wind.statistics.RollingWindStatistics` (the same defaults).

    Returns
    -------
    out : ndarray, shape (n, 10)
        Per sample the columns ``MEAN`` .. ``AMPLITUDE`` of the snapshot right after it and
        ``EXPECTED`` (the coverage test's expected count; NaN while there is no interval).
    count : ndarray of int64
        Samples in the averaging window after each sample.
    hist_lo, hist_bin : ndarray of int64
        Oldest sample in the Weibull window after each sample, and each sample's histogram bin.

    Raises
    ------
    ValueError
        A record that is not all accepted (the streaming class counts those rejections).
    """
    t, speed, direction, gust = (np.ascontiguousarray(x, dtype=float)
                                 for x in (t, speed, direction, gust))
    if not (t.shape == speed.shape == direction.shape == gust.shape and t.ndim == 1):
        raise ValueError(f"t, speed, direction, gust: need four 1-D arrays of one length, got "
                         f"{t.shape}, {speed.shape}, {direction.shape}, {gust.shape}")
    if not all_accepted(t, speed, direction, gust, max_speed=max_speed):
        raise ValueError("record: some sample would be rejected (stamps not strictly "
                         "increasing, or a speed, direction or gust out of range)")
    nbins = int(math.ceil(max_speed / speed_resolution)) + 1   # as RollingHistogram
    out = np.empty((t.size, _NCOLS))
    count = np.empty(t.size, dtype=np.int64)
    hist_lo = np.empty(t.size, dtype=np.int64)
    hist_bin = np.empty(t.size, dtype=np.int64)
    _kernel(t, speed, direction, gust, float(window), float(gust_window),
            float(weibull_window), float(speed_resolution), nbins, _CENTRES, out, count,
            hist_lo, hist_bin)
    return out, count, hist_lo, hist_bin


class RecordStatistics:
    """A whole record's statistics that stand in for one ``RollingWindStatistics``.

    Built from the streaming object it replaces (its settings) and the record's arrays; the
    scheduler then calls :meth:`update` with the record's samples in order and
    :meth:`snapshot` as it would on the streaming object, and gets the same snapshots.
    ``weibull=False`` leaves ``weibull_shape`` and ``weibull_scale`` NaN (no decision reads
    them; the batch analysis fits them only when it writes the statistics messages).
    """

    def __init__(self, like, t, speed, direction, gust, weibull=True):
        self.window = like.window
        self.bearing = like.bearing
        self.stale_after = like.stale_after
        self.future_tolerance = like.future_tolerance
        self.min_coverage = like.min_coverage
        self.weibull_min_samples = like.weibull_min_samples
        self.rejected_count = 0
        self.stamp = math.nan
        self._resolution = like._hist.resolution
        self._t = np.ascontiguousarray(t, dtype=float)
        self._out, self._count, self._hist_lo, self._hist_bin = record_statistics(
            self._t, speed, direction, gust, window=like.window,
            weibull_window=like.weibull_window, gust_window=like.gust_window,
            speed_resolution=self._resolution, max_speed=like.max_speed)
        self._weibull = weibull
        self.weibull_refit = like.weibull_refit
        self._refit_rows = np.zeros(0, dtype=np.int64)
        self._refits = (np.zeros(0), np.zeros(0))
        if weibull and self._t.size:
            # RollingWindStatistics.weibull: a fit at the first sample of each refit interval
            interval = np.floor(self._t / like.weibull_refit)
            self._refit_rows = np.flatnonzero(np.concatenate(
                ([True], interval[1:] != interval[:-1])))
            self._refits = window_fits(self._hist_bin, self._hist_lo, self._refit_rows,
                                       like._hist.nbins, self._resolution,
                                       self.weibull_min_samples)
        self._angle = (math.nan, math.nan)   # (direction, wind angle) of the last snapshot
        self._i = -1
        self.last_row = -1

    def rows(self):
        """Per sample the snapshot fields after it: ``(n, 10)`` columns ``MEAN`` .. ``EXPECTED``."""
        return self._out

    def update(self, t, speed, direction=math.nan, gust=math.nan, now=None):
        """Take the record's next sample (it must be ``t``); always accepted."""
        i = self._i + 1
        if not (i < self._t.size and self._t[i] == t):
            raise ValueError(f"t: {t!r} is not the record's next sample stamp")
        self._i = i
        self.stamp = float(t)
        return True

    def reject_identity(self, frame_id, expected, now=None):
        """Never called: the batch analysis checks every frame_id before it builds a record."""
        raise ValueError(f"frame_id: {frame_id!r} in a record checked to carry {expected!r}")

    def weibull(self):
        """Weibull ``(shape, scale)`` after the current sample, as ``RollingWindStatistics``'."""
        shape, scale = self.weibull_at(np.array([self._i]))
        return float(shape[0]), float(scale[0])

    def weibull_at(self, rows):
        """Weibull ``(shape, scale)`` arrays after each of ``rows`` (-1: before any sample).

        The fit of the last refit interval's first sample at or before each row (the fits
        are made once, when the record is read).
        """
        rows = np.asarray(rows, dtype=np.int64)
        at = np.searchsorted(self._refit_rows, rows, side="right") - 1
        found = (rows >= 0) & (at >= 0)
        at = np.maximum(at, 0)
        shape, scale = self._refits
        nan = np.full(rows.shape, math.nan)
        if not shape.size:
            return nan, nan.copy()
        return np.where(found, shape[at], nan), np.where(found, scale[at], nan)

    def snapshot(self, now=None):
        """The :class:`~cw_ros.wind.statistics.WindSnapshot` after the current sample."""
        self.last_row = self._i   # the row of the arrays this snapshot holds (-1: none)
        shape, scale = self.weibull() if self._weibull else (math.nan, math.nan)
        return self.snapshot_at(self._i, now, shape, scale)

    def advance_to(self, i):
        """Take the record's samples up to row ``i`` at once (as :meth:`update` one by one)."""
        if not (self._i <= i < self._t.size):
            raise ValueError(f"i: {i!r} is before the current row {self._i} or past the record")
        self._i = i
        self.stamp = float(self._t[i]) if i >= 0 else math.nan

    def quality_at(self, rows, now):
        """The snapshots' ``quality`` after each of ``rows`` (>= 0) taken at ``now`` (arrays)."""
        n = self._count[rows]
        expected = self._out[rows, EXPECTED]
        with np.errstate(invalid="ignore"):
            degraded = np.isnan(expected) | (n < self.min_coverage * expected)
            stale = ~(now - self._t[rows] <= self.stale_after)
        return np.where(stale, QUALITY_STALE, np.where(degraded, QUALITY_DEGRADED, QUALITY_OK))

    def snapshot_at(self, i, now=None, shape=math.nan, scale=math.nan):
        """The snapshot after row ``i`` (``-1``: before any sample), Weibull fields given."""
        nan = math.nan
        if i < 0:
            return WindSnapshot(QUALITY_STALE, self.window, 0, 0, nan, nan, nan, nan, nan, nan,
                                nan, shape, scale, nan, nan, nan, math.nan)
        stamp = float(self._t[i])
        row = self._out[i]
        n = int(self._count[i])
        expected = row[EXPECTED]
        if now is not None and not now - stamp <= self.stale_after:
            quality = QUALITY_STALE
        elif math.isnan(expected) or n < self.min_coverage * expected:
            quality = QUALITY_DEGRADED
        else:
            quality = QUALITY_OK
        direction = float(row[DIRECTION])
        if not (direction == self._angle[0]):
            self._angle = (direction, float(wind_angle(direction, self.bearing)))
        return WindSnapshot(quality, self.window, n, 0, float(row[MEAN]), float(row[STD]),
                            float(row[TI]), float(row[MAX_GUST]), float(row[GUST_FACTOR]),
                            direction, self._angle[1], shape, scale, float(row[RATE]),
                            float(row[DURATION]), float(row[AMPLITUDE]), stamp)
