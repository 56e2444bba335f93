"""Deterministic scheduling of statistics and decisions, shared by the live nodes and the batch.

The live chain (``wind_stats`` -> ``wind_warning``) and the batch analysis of a bag must make
exactly the same decisions for the same input.  Wall-clock timers would make that impossible
(which samples a timer sees depends on scheduling jitter), so both sides are driven by the
data's own time axis:

- :class:`StatisticsScheduler` emits a snapshot of an anemometer each time one of its sample
  stamps crosses a multiple of ``period`` (``now`` = that boundary; the snapshot holds the
  samples before it).  Only when an anemometer falls silent does a clock tick emit snapshots
  (they turn STALE), and that happens only in a data gap, where a tick's jitter is harmless.

Silence must be seen at two consecutive clock ticks (heartbeats) before it counts.  rclpy runs
an overdue timer before the subscriptions queued behind it, so after a stall of the process
(seconds of sim time in an accelerated replay) the first tick sees the clock ahead of samples
that are already waiting; by the next tick they have been taken.  Live at rate 1 this delays
the detection of a dead sensor by one period; the batch analysis applies the same rule.
- :class:`WarningMonitor` evaluates the decision engine on every snapshot at
  ``now = the newest snapshot stamp`` (data time) and reports whether the decision changed; a
  heartbeat re-evaluates on the clock only when no snapshot arrived for ``stale_after``
  seconds, and its clock time never becomes the data time of later snapshots.

Both classes are plain Python; the nodes own one each, the batch analysis runs them on the
recorded time axis.
"""

import math

from cw_ros.wind.statistics import QUALITY_STALE


class StatisticsScheduler:
    """Feed samples of several anemometers; emit snapshots at fixed sample-time boundaries.

    Parameters
    ----------
    statistics : dict
        Anemometer id -> :class:`cw_ros.wind.statistics.RollingWindStatistics`.
    period : float
        Publication period of the statistics, s (> 0).
    """

    def __init__(self, statistics, period):
        if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
            raise ValueError(f"period: must be a finite number > 0, got {period!r}")
        self.statistics = dict(statistics)
        self.period = float(period)
        self._next_boundary = dict.fromkeys(self.statistics, math.nan)
        self._last_emitted = dict.fromkeys(self.statistics, -math.inf)
        self._silent_ticks = dict.fromkeys(self.statistics, 0)

    def add_sample(self, anemometer_id, t, speed, direction=math.nan, gust=math.nan, now=None,
                   frame_id=None):
        """Add one sample; return ``(accepted, emitted)``.

        ``emitted`` lists ``(anemometer_id, time, snapshot)`` for the boundaries this sample's
        stamp crossed, computed *before* the sample is added.  A stamp that is not finite, not
        newer than the anemometer's newest accepted sample or too far in the future of ``now``
        crosses no boundary (it is rejected by the statistics anyway).  ``frame_id`` is the
        sample's ``header.frame_id`` (None: not checked): a sample on this anemometer's topic
        that names another (or no) sensor is rejected as ``frame_id_mismatch`` and its stamp
        is not trusted either.
        """
        stats = self.statistics[anemometer_id]
        if frame_id is not None and frame_id != anemometer_id:
            return stats.reject_identity(str(frame_id), anemometer_id, now), []
        emitted = []
        plausible = (isinstance(t, (int, float)) and math.isfinite(t)
                     and not (t <= stats.stamp)
                     and (now is None or t <= now + stats.future_tolerance))
        if plausible:
            boundary = self._next_boundary[anemometer_id]
            if math.isnan(boundary):
                self._next_boundary[anemometer_id] = self._boundary_after(t)
            elif t >= boundary:
                now_b = math.floor(t / self.period) * self.period
                emitted.append((anemometer_id, now_b, stats.snapshot(now=now_b)))
                self._last_emitted[anemometer_id] = now_b
                self._next_boundary[anemometer_id] = self._boundary_after(t)
        accepted = stats.update(t, speed, direction, gust, now=now)
        return accepted, emitted

    def tick(self, now):
        """Clock tick: a snapshot of every anemometer silent for longer than its stale limit.

        Only real silence counts: an anemometer is silent when its newest sample is more than
        ``stale_after`` before ``now``, at this tick and the one before (module docstring), or
        when it never sent one.  A shorter lag of the data behind the clock -- processing
        latency times the rate of an accelerated replay -- must not produce snapshots stamped
        ahead of the data.  Repeated at most once per period.
        """
        emitted = []
        for anemometer_id, stats in self.statistics.items():
            never = math.isnan(stats.stamp)
            silent = never or now - stats.stamp > stats.stale_after
            self._silent_ticks[anemometer_id] = self._silent_ticks[anemometer_id] + 1 \
                if silent else 0
            # (1 - 1e-9): consecutive ticks k p and (k - 1) p may differ by a rounding less
            if (never or self._silent_ticks[anemometer_id] >= 2) and \
                    now - self._last_emitted[anemometer_id] >= self.period * (1 - 1e-9):
                emitted.append((anemometer_id, now, stats.snapshot(now=now)))
                self._last_emitted[anemometer_id] = now
        return emitted

    def quiet_until(self):
        """Ticks up to this time do nothing; ``-inf``: the next tick may do something.

        Nothing is silent and no silence is being counted; lets the batch analysis jump.
        """
        until = math.inf
        for anemometer_id, stats in self.statistics.items():
            if math.isnan(stats.stamp) or self._silent_ticks[anemometer_id]:
                return -math.inf
            until = min(until, stats.stamp + stats.stale_after)
        return until

    def repeats_until(self, t):
        """The time up to which ticks from ``t`` on only repeat STALE snapshots, else ``-inf``.

        That is when some anemometers are reported silent (a STALE snapshot at every tick) and
        the others stay quiet until then (see :meth:`repeat_silent`).  An anemometer counted
        silent by the last tick run but with a sample since (not silent at ``t``) is no
        repeat: the tick at ``t`` resets its count and emits nothing, so that tick must run.
        """
        until, silent = math.inf, False
        for anemometer_id, stats in self.statistics.items():
            ticks = self._silent_ticks[anemometer_id]
            if ticks >= 2 and math.isfinite(stats.stamp) and \
                    not t - stats.stamp > stats.stale_after:
                return -math.inf
            if math.isnan(stats.stamp) or ticks >= 2:
                silent = True
            elif ticks:
                return -math.inf
            else:
                until = min(until, stats.stamp + stats.stale_after)
        return until if silent else -math.inf

    def repeat_silent(self, now):
        """Advance as if every tick up to ``now`` ran, when they only repeat STALE snapshots.

        ``now`` is before :meth:`repeats_until`.  Returns the emissions of the tick at ``now``,
        the only ones that can matter downstream (the monitor ignores a STALE repeat).
        """
        emitted = []
        for anemometer_id, stats in self.statistics.items():
            if math.isnan(stats.stamp) or self._silent_ticks[anemometer_id] >= 2:
                self._silent_ticks[anemometer_id] += 1
                self._last_emitted[anemometer_id] = now
                emitted.append((anemometer_id, now, stats.snapshot(now=now)))
        return emitted

    def _boundary_after(self, t):
        return (math.floor(t / self.period) + 1.0) * self.period


class WarningMonitor:
    """Run the decision engine on snapshots; decide what the warning node publishes.

    Parameters
    ----------
    engine : cw_ros.warning.engine.DecisionEngine
        The engine (site, surfaces, policy).
    stale_after : float
        A heartbeat re-evaluates the engine on the clock when no snapshot arrived for this long.
    """

    def __init__(self, engine, stale_after):
        self.engine = engine
        self.stale_after = float(stale_after)
        self.snapshots = {}
        self.decision = None
        self._data_now = -math.inf   # newest snapshot stamp: the time decisions refer to
        self._silent_beats = 0
        self._deadline = -math.inf   # the engine's next_change after the last evaluation
        self.missing_surfaces = {}   # class -> surface path not found (fail-safe classes)
        self._last_now = -math.inf   # time of the last evaluation

    def on_snapshot(self, anemometer_id, snapshot, now):
        """Take one anemometer's snapshot (stamped ``now``); return ``(decision, changed)``.

        A STALE snapshot that follows a STALE one of the same anemometer says nothing new (the
        engine ignores a STALE anemometer's values), so before the engine's next deadline
        (:meth:`DecisionEngine.next_change`) it is stored without re-evaluating: the state is
        known to be the same.  This is what keeps the cost of a long outage, or of a long gap
        in a 10-min archive, proportional to what changes rather than to its duration.
        """
        previous = self.snapshots.get(anemometer_id)
        self.snapshots[anemometer_id] = snapshot
        self._data_now = max(self._data_now, now)
        self._silent_beats = 0
        if (self.decision is not None and previous is not None
                and int(previous.quality) == int(snapshot.quality) == QUALITY_STALE
                and self._data_now < self._deadline):
            return self.decision, False
        return self._evaluate(self._data_now)

    def on_heartbeat(self, now):
        """Clock tick: return ``(decision, changed)``.

        Re-evaluated only when the inputs went silent, at this heartbeat and the one before
        (module docstring).
        """
        silent = now - self._data_now > self.stale_after
        self._silent_beats = self._silent_beats + 1 if silent else 0
        if self.decision is None or (self._silent_beats >= 2 and (
                now >= self._deadline or self._silent_beats == 2)):
            return self._evaluate(now)
        return self.decision, False

    def quiet_until(self):
        """Heartbeats up to this time change nothing (``-inf``: the next one may).

        Lets the batch analysis jump over them.
        """
        if self.decision is None or self._silent_beats == 1:
            return -math.inf
        if self._silent_beats >= 2:     # silent: each beat before the deadline is a no-op
            return math.nextafter(self._deadline, -math.inf)
        return self._data_now + self.stale_after

    @property
    def deadline(self):
        """The engine's next deadline after the last evaluation (see ``next_change``)."""
        return self._deadline

    def set_road_condition(self, condition):
        """Change the road condition (validated by the engine); takes effect at the next input."""
        self.engine.set_road_condition(condition)

    def reevaluate(self):
        """Evaluate again, at the time of the last evaluation, after the engine's surfaces changed.

        Returns ``(decision, changed)``; ``(None, False)`` before the first evaluation (the
        first snapshot or heartbeat evaluates anyway).
        """
        if self.decision is None:
            return None, False
        return self._evaluate(self._last_now)

    def _evaluate(self, now):
        self._last_now = now
        decision = self.engine.update(now, dict(self.snapshots))
        changed = self.decision is None or decision.changed
        self.decision = decision
        self._deadline = self.engine.next_change(now, self.snapshots)
        return decision, changed
