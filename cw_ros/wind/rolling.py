"""Add/evict estimators over a trailing time window: the parts of ``RollingWindStatistics``.

:class:`cw_ros.wind.statistics.RollingWindStatistics` keeps the accepted samples of its
averaging window as entries in :class:`Sample`'s layout in one deque and hands each entry to the
estimators below as it enters (``add``) and as it leaves (``evict``); the estimators that
keep their own, shorter or event-keyed, memory (the 3-s moving mean, the window maximum of the
gust candidates, the crossings and gusts, the rejections) are trimmed with ``evict_until`` or
slide to the window's cutoff in their own ``add``.
Each costs O(1) amortised per sample.  The definitions (what a pair, a gust, a candidate is)
are in :mod:`cw_ros.wind.statistics`.

Running float sums drift by rounding as values are added and taken back; the estimators that
keep them re-sum exactly (``math.fsum``) from the entries they hold when the owner calls
``resum`` -- after as many evictions as the window holds entries, so the cost stays O(1)
amortised and the drift bounded.
"""

import math
from collections import deque
from typing import NamedTuple

import numpy as np

# Log-spaced bins of sample intervals, for the expected sample count in O(1): 8 bins per octave
# from 1 ms; a ~9 % resolution is ample to tell a full window from a half-empty one.
INTERVAL_BASE = 1e-3
INTERVAL_BINS_PER_OCTAVE = 8
INTERVAL_NBINS = 8 * 28  # up to ~2.7e5 s


class Sample(NamedTuple):
    """One accepted sample in the averaging window, with what its eviction must take back."""

    stamp: float           # s
    speed: float           # m/s
    has_direction: bool    # the sample carried a direction
    sin_part: float        # u sin(direction) (0 without a direction): the vector mean
    cos_part: float        # u cos(direction)
    interval_bin: int      # coverage histogram bin of the interval before it (-1: none)
    pair_dt: float         # interval to its predecessor if they form a pair (else 0), s


# The window holds plain tuples in Sample's layout, read by these indices (a Sample instance
# reads the same).  Not Sample instances: CPython's cyclic GC untracks a plain tuple of numbers
# at its first collection, never an instance of a tuple subclass, and 20 anemometers' 10-min
# windows at 50 Hz hold 600 000 entries.  As Sample instances they stayed tracked and while the
# windows filled the live process stopped for six full collections of up to 0.24 s, the
# warnings waiting behind them; as plain tuples for two of up to 0.07 s (bench/bench_gc.py).
STAMP, SPEED, HAS_DIRECTION, SIN_PART, COS_PART, INTERVAL_BIN, PAIR_DT = range(7)


def interval_bin(dt):
    """Bin of a sample interval ``dt`` (s) in the coverage histogram (8 per octave from 1 ms)."""
    octaves = math.log2(max(dt, INTERVAL_BASE) / INTERVAL_BASE)
    return min(int(octaves * INTERVAL_BINS_PER_OCTAVE), INTERVAL_NBINS - 1)


def interval_bin_centre(idx):
    """Geometric centre of coverage bin ``idx``, s."""
    return INTERVAL_BASE * 2.0 ** ((idx + 0.5) / INTERVAL_BINS_PER_OCTAVE)


class SpeedMoments:
    """Mean and sample standard deviation of the window's speeds (eq. 2.5-2.6).

    Running sums of ``u - ref`` and ``(u - ref)^2`` with ``ref`` the first speed after the
    window was empty (or the oldest speed at the last re-sum): shifting by a speed of the
    window keeps ``sum d^2 - (sum d)^2 / n`` free of the cancellation of raw sums at high
    mean speeds.
    """

    __slots__ = ("n", "ref", "sum", "sum_sq")

    def __init__(self):
        self.n = 0
        self.ref = 0.0
        self.sum = self.sum_sq = 0.0

    def add(self, entry):
        """Add a :class:`Sample` entering the window; return its deviation ``u'`` from the mean.

        ``u' = u - u0`` with ``u0`` the mean of the window that now ends at this sample.
        """
        u = entry[SPEED]
        if self.n == 0:
            self.ref = u
        self.n += 1
        d = u - self.ref
        self.sum += d
        self.sum_sq += d * d
        return u - (self.ref + self.sum / self.n)

    def evict(self, entry):
        """Take back a :class:`Sample` leaving the window."""
        self.n -= 1
        d = entry[SPEED] - self.ref
        self.sum -= d
        self.sum_sq -= d * d

    def resum(self, window):
        """Recompute the sums exactly from the window's entries, shifted by its oldest speed."""
        self.ref = window[0][SPEED] if window else 0.0
        d = [e[SPEED] - self.ref for e in window]
        self.sum = math.fsum(d)
        self.sum_sq = math.fsum(x * x for x in d)

    def mean(self):
        """Mean speed (eq. 2.5), m/s; the window must not be empty."""
        return self.ref + self.sum / self.n

    def std(self):
        """Sample standard deviation (eq. 2.6, ``N - 1``), m/s; NaN below two samples."""
        n = self.n
        if n < 2:
            return math.nan
        var = (self.sum_sq - self.sum * self.sum / n) / (n - 1)
        return math.sqrt(max(var, 0.0))


class DirectionSums:
    """The speed-weighted vector mean direction of the samples that carry a direction.

    ``atan2(sum u sin d, sum u cos d)``: the direction of the mean wind vector, which is what
    loads a vehicle; calm spells with a wandering vane then do not pull it around.
    """

    __slots__ = ("n", "sin_sum", "cos_sum", "speed_sum")

    def __init__(self):
        self.n = 0
        self.sin_sum = self.cos_sum = self.speed_sum = 0.0

    def add(self, entry):
        """Add a :class:`Sample` entering the window."""
        if entry[HAS_DIRECTION]:
            self.n += 1
            self.sin_sum += entry[SIN_PART]
            self.cos_sum += entry[COS_PART]
            self.speed_sum += entry[SPEED]

    def evict(self, entry):
        """Take back a :class:`Sample` leaving the window."""
        if entry[HAS_DIRECTION]:
            self.n -= 1
            self.sin_sum -= entry[SIN_PART]
            self.cos_sum -= entry[COS_PART]
            self.speed_sum -= entry[SPEED]

    def resum(self, window):
        """Recompute the sums exactly from the window's entries."""
        self.sin_sum = math.fsum(e[SIN_PART] for e in window)
        self.cos_sum = math.fsum(e[COS_PART] for e in window)
        self.speed_sum = math.fsum(e[SPEED] for e in window if e[HAS_DIRECTION])

    def mean_direction(self):
        """Direction FROM, rad in ``[0, 2 pi)``; NaN without directions or in a calm."""
        if self.n and self.speed_sum > 1e-9 * self.n:  # not calm
            return math.atan2(self.sin_sum, self.cos_sum) % (2.0 * math.pi)
        return math.nan


class Coverage:
    """How well the window's samples cover it: their intervals and the time spanned by pairs.

    - A histogram of the sample intervals: the median interval ``dt_med`` gives the count a
      full window would hold, ``window / dt_med``, in O(number of bins) without sorting.
    - The total duration of the window's pairs (two consecutive samples, the later one fast):
      a pair's interval is carried by its later sample (its ``pair_dt``) and leaves the
      window with its earlier sample, so :meth:`evict` also takes the window's new oldest
      entry, whose pair with the evicted one has gone.
    """

    __slots__ = ("counts", "n", "pair_time")

    def __init__(self):
        self.counts = np.zeros(INTERVAL_NBINS, dtype=np.int64)
        self.n = 0                # intervals in the histogram
        self.pair_time = 0.0      # s

    def add(self, entry):
        """Add a :class:`Sample` entering the window (its interval, and its pair if any)."""
        if entry[INTERVAL_BIN] >= 0:
            self.counts[entry[INTERVAL_BIN]] += 1
            self.n += 1
        self.pair_time += entry[PAIR_DT]

    def evict(self, entry, new_oldest):
        """Take back ``entry``, leaving the window, and its pair with ``new_oldest`` (or None)."""
        if entry[INTERVAL_BIN] >= 0:
            self.counts[entry[INTERVAL_BIN]] -= 1
            self.n -= 1
        if new_oldest is not None:
            self.pair_time -= new_oldest[PAIR_DT]

    def resum(self, window):
        """Recompute the pair time exactly from the window (the oldest entry has no pair)."""
        self.pair_time = math.fsum(e[PAIR_DT] for e in list(window)[1:])

    def median_interval(self):
        """Centre of the bin that holds the median interval, s; the histogram must not be empty."""
        half = (self.n + 1) // 2
        return interval_bin_centre(int(np.searchsorted(np.cumsum(self.counts), half)))


class MovingMean:
    """Moving mean over ``duration`` seconds ending at the newest value (the WMO 3-s gust).

    Holds the values with ``t_i - duration < t <= t_newest``; a running sum, re-summed after
    as many evictions as it holds values.
    """

    __slots__ = ("duration", "_stamps", "_values", "_sum", "_evictions")

    def __init__(self, duration):
        self.duration = duration
        self._stamps = deque()
        self._values = deque()
        self._sum = 0.0
        self._evictions = 0

    def add(self, t, value):
        """Add ``value`` at ``t`` (newer than the last), evict the old ones; return the mean."""
        stamps, values = self._stamps, self._values
        stamps.append(t)
        values.append(value)
        self._sum += value
        cutoff = t - self.duration
        while stamps[0] <= cutoff:
            stamps.popleft()
            self._sum -= values.popleft()
            self._evictions += 1
            if self._evictions >= len(values):
                self._sum = math.fsum(values)
                self._evictions = 0
        return self._sum / len(values)


class WindowMaximum:
    """Maximum of values over a trailing time window: a monotonic deque (values decreasing)."""

    __slots__ = ("_stamps", "_values")

    def __init__(self):
        self._stamps = deque()
        self._values = deque()

    def add(self, t, value, cutoff=-math.inf):
        """Drop the values stamped at or before ``cutoff``, then add ``value`` at ``t``.

        ``t`` is newer than the last stamp; the smaller values before it go.  NaN adds nothing
        (a sample that offers no candidate still slides the window).
        """
        stamps, values = self._stamps, self._values
        while stamps and stamps[0] <= cutoff:
            stamps.popleft()
            values.popleft()
        if value == value:   # not NaN
            while values and values[-1] <= value:
                values.pop()
                stamps.pop()
            stamps.append(t)
            values.append(value)

    def evict_until(self, cutoff):
        """Drop the values stamped at or before ``cutoff``."""
        stamps = self._stamps
        while stamps and stamps[0] <= cutoff:
            stamps.popleft()
            self._values.popleft()

    def maximum(self):
        """The largest value in the window; NaN when there is none."""
        return self._values[0] if self._values else math.nan


class CrossingsAndGusts:
    """Zero up-crossings of ``u'`` and the gusts between up- and down-crossings (section 2.4).

    :meth:`add` takes each accepted sample's deviation ``u'`` and whether it closes a pair with
    the previous accepted sample: crossings are only counted, and excursions only followed,
    across pairs; a gap or a slow sample ends the open excursion without a gust.  Crossings
    and gusts are keyed by the stamp of the up-crossing pair's earlier sample and leave with it
    (:meth:`evict_until`).  The amplitude sum is re-summed by the owner (:meth:`resum`) with
    the window's other sums.  A completed gust is its key (s; it belongs to the window while
    that stamp does) and its amplitude (the largest ``u'`` of the excursion, eq. 2.75's A, m/s),
    kept in two deques of floats (untracked by the GC; see ``STAMP``).
    """

    __slots__ = ("_prev_stamp", "_prev_dev", "_open_key", "_open_amplitude", "_ups",
                 "_gust_keys", "_gust_amplitudes", "_amplitude_sum")

    def __init__(self):
        self._prev_stamp = self._prev_dev = math.nan   # the previous accepted sample's (t, u')
        self._open_key = None        # key of the open excursion (None: none open)
        self._open_amplitude = 0.0   # its largest u' so far
        self._ups = deque()          # keys of the up-crossings
        self._gust_keys = deque()         # the completed gusts' keys, oldest first
        self._gust_amplitudes = deque()   # and their amplitudes
        self._amplitude_sum = 0.0

    def add(self, t, deviation, paired, cutoff):
        """Slide the window to ``t - window = cutoff`` and follow ``u'`` to the sample at ``t``.

        Crossings and gusts keyed at or before ``cutoff`` are dropped first; a gust that
        completes now counts only if its key is after ``cutoff``.
        """
        self.evict_until(cutoff)
        if paired:
            t0, d0 = self._prev_stamp, self._prev_dev
            if d0 < 0.0 <= deviation:
                self._ups.append(t0)
                self._open_key, self._open_amplitude = t0, deviation
            elif self._open_key is not None:
                if d0 >= 0.0 > deviation:
                    key, amplitude = self._open_key, self._open_amplitude
                    self._open_key = None
                    if key > cutoff:
                        self._gust_keys.append(key)
                        self._gust_amplitudes.append(amplitude)
                        self._amplitude_sum += amplitude
                else:
                    self._open_amplitude = max(self._open_amplitude, deviation)
        else:
            self._open_key = None   # a gap or a slow sample breaks the excursion
        self._prev_stamp, self._prev_dev = t, deviation

    def evict_until(self, cutoff):
        """Drop the crossings and gusts keyed at or before ``cutoff``."""
        ups, keys = self._ups, self._gust_keys
        while ups and ups[0] <= cutoff:
            ups.popleft()
        while keys and keys[0] <= cutoff:
            keys.popleft()
            self._amplitude_sum -= self._gust_amplitudes.popleft()
        if not keys:
            self._amplitude_sum = 0.0

    def resum(self):
        """Recompute the amplitude sum exactly from the window's gusts."""
        self._amplitude_sum = math.fsum(self._gust_amplitudes)

    def up_crossings(self):
        """Number of zero up-crossings in the window."""
        return len(self._ups)

    def mean_amplitude(self):
        """Mean amplitude of the window's completed gusts, m/s; NaN without one."""
        keys = self._gust_keys
        return self._amplitude_sum / len(keys) if keys else math.nan


class RejectionLog:
    """Rejected samples: counts per reason since start and the recent ones over a window.

    Each rejection is stamped with a reference time that never goes back (the newest accepted
    stamp or ``now``, whichever is later, and at least the previous reference), so the recent
    count needs no sorting; it is trimmed to ``window`` on every rejection (bounded memory)
    and by :meth:`evict_until`.
    """

    __slots__ = ("window", "counts", "total", "last_message", "_refs", "_ref")

    def __init__(self, window, reasons):
        self.window = window
        self.counts = dict.fromkeys(reasons, 0)
        self.total = 0
        self.last_message = ""
        self._refs = deque()
        self._ref = -math.inf

    def add(self, reason, message, ref):
        """Count a rejection for ``reason`` at reference time ``ref`` (s; -inf: none known)."""
        self.counts[reason] += 1
        self.total += 1
        self.last_message = message
        self._ref = max(self._ref, ref)
        self._refs.append(self._ref)
        self.evict_until(self._ref - self.window)

    def evict_until(self, cutoff):
        """Forget the rejections referenced at or before ``cutoff``."""
        refs = self._refs
        while refs and refs[0] <= cutoff:
            refs.popleft()

    def __len__(self):
        return len(self._refs)
