"""Rolling wind statistics of one anemometer (sections 2.1-2.2 and 2.4, eq. 2.5-2.19, 2.79).

One :class:`RollingWindStatistics` per anemometer keeps, over a trailing time window (default
600 s, the 10-min mean of wind engineering), the mean and standard deviation of the speed
(eq. 2.5-2.6), the turbulence intensity, the peak gust, the gust factor, the circular mean
direction, the wind angle against a road or track, the zero up-crossing rate ``N+(0)`` of
``u'(t)``, the mean gust duration (eq. 2.79) and the mean gust amplitude (section 2.4), and
over a longer window (default 24 h) a two-parameter Weibull fit by maximum likelihood
(eq. 2.18-2.19), refit once a minute of sample time.  Every update costs amortised O(1),
independent of both window lengths (the refit: a few Newton steps over the histogram's
occupied bins, once a minute).

Definitions (the tests recompute each of them slowly from the raw samples):

- A sample is *accepted* if it passes :meth:`RollingWindStatistics.update`'s checks; the window
  at time ``t_n`` (the newest accepted stamp) holds the accepted samples with
  ``t_n - window < t <= t_n``.
- ``u'_i = u_i - u0(t_i)``: the deviation of each sample from the trailing-window mean *at that
  sample's own time* (causal, so it never changes after the sample has arrived).
- A sample is *fast* when it follows the previous accepted sample by at most ``gust_window``
  seconds; a *pair* is two consecutive accepted samples, the later one fast.  Zero up-crossings
  of ``u'`` and gusts are only taken from pairs, and a pair belongs to the window while its
  earlier sample does.
- A *gust* is the maximal positive excursion of ``u'`` between an up-crossing and the next
  down-crossing (section 2.4); it counts once complete, if its up-crossing pair is still in
  the window.  Its amplitude is the largest ``u'`` in the excursion (eq. 2.75's ``A``).
- Gust candidates: a sample with a finite ``gust`` field (a station that reports averaged
  values) offers ``max(gust, speed)``; a fast sample without one (a raw 1-20 Hz sensor) offers
  the ``gust_window`` (3-s) moving mean ending at it (mean of the accepted samples with
  ``t_i - gust_window < t <= t_i``, the WMO peak-gust definition); a slow sample without a gust
  field offers nothing.  ``max_gust`` is the largest candidate in the window.
- Gust rate, gust duration and turbulence intensity need fast data: they are NaN unless the
  window's pairs cover at least half of the window's observed span.  Averaged reports give
  NaN there (the std of 10-min means is not turbulence).
"""

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from cw_ros.wind.rolling import (PAIR_DT, STAMP, Coverage, CrossingsAndGusts, DirectionSums,
                                 MovingMean, RejectionLog, SpeedMoments, WindowMaximum,
                                 interval_bin)
from cw_ros.wind.weibull import RollingHistogram

QUALITY_OK = 0
QUALITY_DEGRADED = 1
QUALITY_STALE = 2

MAX_PLAUSIBLE_SPEED = 113.3     # m/s; highest gust ever measured (Barrow Island, 1996, WMO)

REJECTION_REASONS = (
    "stamp_invalid", "stamp_duplicate", "stamp_out_of_order", "stamp_future",
    "speed_invalid", "speed_negative", "speed_implausible", "direction_out_of_range",
    "gust_invalid", "frame_id_mismatch",
)


@dataclass(frozen=True)
class WindSnapshot:
    """Statistics of one anemometer at one instant; fields named like ``cw_msgs/WindStatistics``.

    Speeds in m/s, angles in rad, times in s, rates in 1/s; NaN where a value is undefined.
    ``stamp`` is the time of the newest accepted sample (NaN if none).
    """

    quality: int
    window: float
    sample_count: int
    rejected_count: int
    mean_speed: float
    std_speed: float
    turbulence_intensity: float
    max_gust: float
    gust_factor: float
    mean_direction: float
    wind_angle: float
    weibull_shape: float
    weibull_scale: float
    gust_rate: float
    mean_gust_duration: float
    mean_gust_amplitude: float
    stamp: float


def wind_angle(direction_from, bearing):
    """Wind angle ``alpha_w`` from a meteorological direction and a road or track bearing.

    Parameters
    ----------
    direction_from : array_like
        Direction the wind blows FROM, clockwise from north, rad.
    bearing : array_like
        Direction of travel, clockwise from north, rad.

    Returns
    -------
    ndarray
        ``alpha_w`` in ``(-pi, pi]``: 0 wind from the right of the vehicle (perpendicular),
        ``+pi/2`` headwind, ``-pi/2`` tailwind, ``pi`` wind from the left.

    Notes
    -----
    Eq. 3.4 splits the wind into a head-on part ``u sin(alpha_w)`` and a cross part
    ``u cos(alpha_w)``.  With ``delta = direction_from - bearing`` the head-on part is
    ``u cos(delta)`` and the part from the right ``u sin(delta)``, so
    ``alpha_w = atan2(cos delta, sin delta)``.  NaN in, NaN out.
    """
    delta = np.asarray(direction_from, dtype=float) - np.asarray(bearing, dtype=float)
    return np.arctan2(np.cos(delta), np.sin(delta))


#: s of sample time between refits of the Weibull distribution (RollingWindStatistics.weibull)
WEIBULL_REFIT = 60.0


class RollingWindStatistics:
    """Rolling statistics of one anemometer; amortised O(1) per sample for any window length.

    Parameters
    ----------
    window : float
        Averaging window of the mean, std, gust and direction statistics, s (default 600 s,
        the 10-min mean of the dissertation's u0 and of most warning schemes).
    weibull_window : float
        Window of the Weibull fit, s (default 24 h: a day's speeds; eq. 2.18 needs many).
    gust_window : float
        Moving-mean duration of the peak gust, s (default 3 s, WMO and JMA practice).
    bearing : float
        Road or track bearing (direction of travel, clockwise from north), rad, for
        ``wind_angle``; NaN leaves ``wind_angle`` NaN.
    stale_after : float
        ``quality`` is STALE when ``now`` is more than this many seconds after the newest
        accepted sample (default 10 s for raw sensors; set it above the report interval, e.g.
        660 s, for 10-min stations).
    future_tolerance : float
        Stamps more than this many seconds after ``now`` are rejected (default 1 s of clock skew).
    speed_resolution : float
        Bin width of the Weibull histogram, m/s (default 0.01 m/s, at or below the resolution
        of cup and sonic anemometers, 0.01-0.1 m/s).  The rolling fit equals the fit of the
        samples rounded to this resolution.
    max_speed : float
        Speeds above this are rejected as implausible (default 113.3 m/s, the highest gust
        ever recorded, WMO).
    min_coverage : float
        DEGRADED below this fraction of the expected sample count (default 0.5).  The expected
        count is ``window / dt_med`` with ``dt_med`` the median sample interval in the window.
    max_rejection_share : float
        DEGRADED above this share of rejected samples among those that arrived during the
        window (default 0.2).
    weibull_min_samples : int
        Weibull parameters are NaN below this many samples (default 100; the MLE of ``k``
        has a relative standard error of about ``0.78 / sqrt(n)``).
    weibull_refit : float
        The Weibull fit is refreshed at the first sample of each interval of this many seconds
        of sample time (default 60 s; :meth:`weibull`).

    Notes
    -----
    The statistics are composed of small add/evict estimators (:mod:`cw_ros.wind.rolling`),
    each over the window's :class:`~cw_ros.wind.rolling.Sample` entries or its own memory:
    :class:`~cw_ros.wind.rolling.SpeedMoments` (mean and std, eq. 2.5-2.6 with ``N - 1``,
    running sums of ``u - c`` with ``c`` a speed of the window, against cancellation),
    :class:`~cw_ros.wind.rolling.DirectionSums` (the *speed-weighted* vector mean direction,
    ``atan2(sum u sin d, sum u cos d)``: the direction of the mean wind vector, which is what
    loads a vehicle, so calm spells with wandering vanes do not pull it around; NaN when no
    sample has a direction or the summed speeds are zero),
    :class:`~cw_ros.wind.rolling.Coverage` (sample intervals and pair time),
    :class:`~cw_ros.wind.rolling.MovingMean` (the 3-s gust),
    :class:`~cw_ros.wind.rolling.WindowMaximum` (its window maximum, a monotonic deque),
    :class:`~cw_ros.wind.rolling.CrossingsAndGusts`, :class:`~cw_ros.wind.rolling.RejectionLog`
    and, over ``weibull_window``, :class:`~cw_ros.wind.weibull.RollingHistogram`.  The running
    sums are recomputed exactly from the window after every ``len(window)`` evictions, which
    bounds rounding drift at O(1) amortised cost.  See the module docstring for the exact
    definitions.
    """

    def __init__(self, window=600.0, weibull_window=86400.0, gust_window=3.0, *,
                 bearing=math.nan, stale_after=10.0, future_tolerance=1.0,
                 speed_resolution=0.01, max_speed=MAX_PLAUSIBLE_SPEED, min_coverage=0.5,
                 max_rejection_share=0.2, weibull_min_samples=100, weibull_refit=WEIBULL_REFIT):
        for name, value in (("window", window), ("weibull_window", weibull_window),
                            ("weibull_refit", weibull_refit),
                            ("gust_window", gust_window), ("stale_after", stale_after),
                            ("speed_resolution", speed_resolution), ("max_speed", max_speed)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
        if not (math.isfinite(future_tolerance) and future_tolerance >= 0):
            raise ValueError(f"future_tolerance: must be finite and >= 0, got {future_tolerance!r}")
        if not 0.0 <= min_coverage <= 1.0:
            raise ValueError(f"min_coverage: must be in [0, 1], got {min_coverage!r}")
        if not 0.0 <= max_rejection_share <= 1.0:
            raise ValueError(f"max_rejection_share: must be in [0, 1], got {max_rejection_share!r}")
        if not (isinstance(weibull_min_samples, int) and weibull_min_samples >= 2):
            raise ValueError(f"weibull_min_samples: must be an int >= 2, got "
                             f"{weibull_min_samples!r}")
        if gust_window > window:
            raise ValueError(f"gust_window: {gust_window} s exceeds window {window} s")
        if not (isinstance(bearing, (int, float))):
            raise ValueError(f"bearing: must be a number in rad, got {bearing!r}")
        self.window = float(window)
        self.weibull_window = float(weibull_window)
        self.gust_window = float(gust_window)
        self.bearing = float(bearing)
        self.stale_after = float(stale_after)
        self.future_tolerance = float(future_tolerance)
        self.max_speed = float(max_speed)
        self.min_coverage = float(min_coverage)
        self.max_rejection_share = float(max_rejection_share)
        self.weibull_min_samples = weibull_min_samples
        self.weibull_refit = float(weibull_refit)

        self._win = deque()            # Sample entries of the averaging window, oldest first
        self._evictions = 0            # evictions since the running sums were last re-summed
        self._moments = SpeedMoments()
        self._directions = DirectionSums()
        self._coverage = Coverage()
        self._gust_mean = MovingMean(self.gust_window)
        self._gust_max = WindowMaximum()
        self._crossings = CrossingsAndGusts()
        self._hist = RollingHistogram(self.weibull_window, float(speed_resolution),
                                       self.max_speed)
        self._refit_interval = None     # index of the weibull_refit interval of the last fit
        self._weibull = (math.nan, math.nan)
        self._rejections = RejectionLog(self.window, REJECTION_REASONS)
        self.stamp = math.nan

    # ------------------------------------------------------------------ input checks
    @property
    def rejected_count(self):
        """Rejected samples since start."""
        return self._rejections.total

    @property
    def last_rejection(self):
        """What was wrong with the last rejected sample ("" if none was)."""
        return self._rejections.last_message

    @property
    def rejection_counts(self):
        """Rejections since start, per reason (a copy; keys in ``REJECTION_REASONS``)."""
        return dict(self._rejections.counts)

    def _reject(self, reason, message, now):
        # reference time: the newest accepted stamp or now, whichever is later (-inf: neither)
        ref = self.stamp if math.isfinite(self.stamp) else -math.inf
        if now is not None and math.isfinite(now):
            ref = max(ref, now)
        self._rejections.add(reason, message, ref)
        return False

    def reject_identity(self, frame_id, expected, now=None):
        """Count a sample whose ``header.frame_id`` is not this anemometer's id; return False.

        A miswired or misconfigured sensor on this anemometer's topic.
        """
        shown = frame_id if len(frame_id) <= 40 else f"{frame_id[:40]}... ({len(frame_id)} chars)"
        return self._reject("frame_id_mismatch",
                            f"header.frame_id={shown!r} (expected {expected!r})", now)

    def update(self, t, speed, direction=math.nan, gust=math.nan, now=None):
        """Add one sample; return False (and count the reason) if it is rejected.

        Parameters
        ----------
        t : float
            Measurement time, s; must be strictly after the previous accepted sample.
        speed : float
            Horizontal wind speed, m/s, finite, in ``[0, max_speed]``.
        direction : float
            Direction the wind comes FROM, rad in ``[0, 2 pi)``; NaN if unknown.
        gust : float
            The sensor's own peak gust for its interval, m/s, >= 0; NaN for raw sensors.
        now : float, optional
            Current time, s; stamps more than ``future_tolerance`` after it are rejected.

        Returns
        -------
        bool
            True if accepted.
        """
        t, speed, direction, gust = float(t), float(speed), float(direction), float(gust)
        if not math.isfinite(t):
            return self._reject("stamp_invalid", f"stamp={t!r} (not finite)", now)
        if now is not None and t > now + self.future_tolerance:
            return self._reject("stamp_future", f"stamp={t!r} (in the future of now={now!r})",
                                now)
        if t == self.stamp:
            return self._reject("stamp_duplicate", f"stamp={t!r} (duplicate)", now)
        if t < self.stamp:
            return self._reject("stamp_out_of_order",
                                f"stamp={t!r} (before the previous {self.stamp!r})", now)
        if not math.isfinite(speed):
            return self._reject("speed_invalid", f"speed={speed!r} (not finite)", now)
        if speed < 0:
            return self._reject("speed_negative", f"speed={speed!r} (negative)", now)
        if speed > self.max_speed:
            return self._reject("speed_implausible",
                                f"speed={speed!r} (above max_speed={self.max_speed})", now)
        if not (math.isnan(direction) or 0.0 <= direction < 2.0 * math.pi):
            return self._reject("direction_out_of_range",
                                f"direction={direction!r} (outside [0, 2 pi))", now)
        if not (math.isnan(gust) or (math.isfinite(gust) and gust >= 0)):
            return self._reject("gust_invalid", f"gust={gust!r} (negative or infinite)", now)
        self._accept(t, speed, direction, gust)
        return True

    # ------------------------------------------------------------------ window bookkeeping
    def _accept(self, t, u, direction, gust):
        prev_t = self.stamp
        dt = t - prev_t if math.isfinite(prev_t) else math.nan
        fast = dt <= self.gust_window  # False for NaN
        cutoff = t - self.window
        self.stamp = t
        self._evict(cutoff)

        gust_mean = self._gust_mean.add(t, u)   # 3-s moving mean ending at this sample
        # the gust candidate (module docstring); the window maximum slides to the cutoff
        self._gust_max.add(t, max(gust, u) if math.isfinite(gust) else
                           gust_mean if fast else math.nan, cutoff)

        win = self._win
        has_dir = not math.isnan(direction)
        entry = (t, u, has_dir,            # a plain tuple in Sample's layout (rolling.py)
                 u * math.sin(direction) if has_dir else 0.0,
                 u * math.cos(direction) if has_dir else 0.0,
                 interval_bin(dt) if math.isfinite(dt) else -1,
                 dt if (fast and win) else 0.0)  # a pair: its predecessor is in the window
        win.append(entry)
        deviation = self._moments.add(entry)   # u' against the trailing mean at this time
        self._directions.add(entry)
        self._coverage.add(entry)
        self._crossings.add(t, deviation, entry[PAIR_DT] > 0.0, cutoff)
        self._hist.add(t, u)
        interval = math.floor(t / self.weibull_refit)
        if interval != self._refit_interval:   # the first sample of an interval: refit
            self._refit_interval = interval
            self._weibull = (self._hist.fit() if len(self._hist) >= self.weibull_min_samples
                             else (math.nan, math.nan))

    def _evict(self, cutoff):
        win = self._win
        if win and win[0][STAMP] <= cutoff:
            moments, directions, coverage = self._moments, self._directions, self._coverage
            while win and win[0][STAMP] <= cutoff:
                entry = win.popleft()
                moments.evict(entry)
                directions.evict(entry)
                # the pair (evicted, new oldest) leaves with its earlier sample
                coverage.evict(entry, win[0] if win else None)
                self._evictions += 1
            if self._evictions >= len(win):
                self._resum()
        # (the gust maximum and the crossings slide to the cutoff in their own add)

    def _resum(self):
        """Recompute the running sums from the window (bounds rounding drift; O(1) amortised)."""
        win = self._win
        self._evictions = 0
        self._moments.resum(win)
        self._directions.resum(win)
        self._coverage.resum(win)
        self._crossings.resum()

    # ------------------------------------------------------------------ results
    def weibull(self):
        """Weibull ``(shape, scale)`` over ``weibull_window`` (eq. 2.18-2.19); NaN if too few.

        The fit of the window's histogram right after the first accepted sample of the current
        ``weibull_refit`` interval of sample time (``floor(t / weibull_refit)``): a day's
        distribution does not move in a minute, and a refit per snapshot cost more than every
        other statistic together.  A function of the record alone, so the batch analysis
        (``RecordStatistics``) reports the same fits.
        """
        return self._weibull

    def quality(self, now=None):
        """0 OK, 1 DEGRADED (thin window or many rejections), 2 STALE (no recent sample)."""
        n = len(self._win)
        if n == 0 or (now is not None and not now - self.stamp <= self.stale_after):
            return QUALITY_STALE
        if self._coverage.n == 0:
            return QUALITY_DEGRADED  # one sample: no rate to judge the coverage by
        expected = self.window / self._coverage.median_interval()
        if n < self.min_coverage * expected:
            return QUALITY_DEGRADED
        ref = self.stamp if now is None else max(self.stamp, now)
        self._rejections.evict_until(ref - self.window)
        n_rej = len(self._rejections)
        if n_rej > self.max_rejection_share * (n + n_rej):
            return QUALITY_DEGRADED
        return QUALITY_OK

    def snapshot(self, now=None):
        """Statistics of the current window as a :class:`WindSnapshot`.

        Parameters
        ----------
        now : float, optional
            Current time, s, for the staleness check; without it only an empty window is STALE.
        """
        nan = math.nan
        n = len(self._win)
        shape, scale = self.weibull()
        if n == 0:
            return WindSnapshot(QUALITY_STALE, self.window, 0, self.rejected_count, nan, nan,
                                nan, nan, nan, nan, nan, shape, scale, nan, nan, nan,
                                self.stamp)
        mean = self._moments.mean()
        std = self._moments.std()
        span = self._win[-1][STAMP] - self._win[0][STAMP]
        pair_time = self._coverage.pair_time
        fast_enough = pair_time > 0.0 and pair_time >= 0.5 * span
        ti = std / mean if (fast_enough and mean > 0) else nan
        max_gust = self._gust_max.maximum()
        gust_factor = max_gust / mean if mean > 0 else nan
        direction = self._directions.mean_direction()
        angle = float(wind_angle(direction, self.bearing))
        rate = duration = nan
        if fast_enough:
            rate = self._crossings.up_crossings() / pair_time
            duration = 1.0 / (2.0 * rate) if rate > 0 else nan  # eq. 2.79
        amplitude = self._crossings.mean_amplitude()
        return WindSnapshot(self.quality(now), self.window, n, self.rejected_count, mean, std,
                            ti, max_gust, gust_factor, direction, angle, shape, scale, rate,
                            duration, amplitude, self.stamp)
